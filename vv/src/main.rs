fn main() -> std::process::ExitCode {
    // The main thread works in the thread pool: the parallel loops it
    // starts (every step of an SPH run starts several) then split there
    // instead of handing each over to the pool and waiting.
    if let Err(e) = rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global()
    {
        eprintln!("vv: the thread pool: {e}");
    }
    std::process::ExitCode::from(tavi_vv::cli::main_with_args(std::env::args_os()))
}
