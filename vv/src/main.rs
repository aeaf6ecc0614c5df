fn main() -> std::process::ExitCode {
    // The main thread works in the thread pool: the parallel work it
    // starts (an SPH step's team, the assemblies' loops) then runs there
    // with it instead of being handed over to the pool while it waits.
    if let Err(e) = rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global()
    {
        eprintln!("vv: the thread pool: {e}");
    }
    std::process::ExitCode::from(tavi_vv::cli::main_with_args(std::env::args_os()))
}
