//! The `vv` command line: `vv run`, `vv list`, `vv report`.

use crate::case::{self, Tier};
use crate::report;
use crate::results::Status;
use crate::run::{self, Progress};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "vv",
    version,
    about = "Verification and validation of TAVI simulations: run cases, hold them to references, report."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum TierArg {
    Quick,
    Nightly,
}

impl From<TierArg> for Tier {
    fn from(t: TierArg) -> Self {
        match t {
            TierArg::Quick => Tier::Quick,
            TierArg::Nightly => Tier::Nightly,
        }
    }
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run cases and write results and a report. Exits non-zero when any
    /// verdict fails or any case errors; the other cases still run.
    Run {
        /// Case files or folders (default: `cases/`).
        paths: Vec<PathBuf>,
        /// Run folder.
        #[arg(long, default_value = "reports/latest")]
        out: PathBuf,
        /// `quick` (default, minutes on 2 cores) or `nightly` (adds fine levels).
        #[arg(long, value_enum, default_value = "quick")]
        tier: TierArg,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Credibility files to hold against the run (default: every
        /// `credibility/*.toml`, when that folder exists).
        #[arg(long)]
        credibility: Vec<PathBuf>,
        /// Also time each case that names an external code against it, side
        /// by side on the same meshes (see `vv bench`).
        #[arg(long)]
        bench: bool,
        /// Repetitions per level for --bench (medians are reported).
        #[arg(long, default_value_t = 3)]
        repetitions: usize,
    },
    /// Time our solver and the case's external code (FEniCSx, LAMMPS) on the same
    /// mesh files in one run: per level, a warm-up and --repetitions runs of
    /// each, interleaved (LAMMPS's on all cores and again on one core each);
    /// prints medians, ratios and peak memory, and writes bench.json,
    /// bench.md and a scaling plot under --out.
    Bench {
        cases: Vec<PathBuf>,
        #[arg(long, default_value = "reports/bench")]
        out: PathBuf,
        #[arg(long, default_value_t = 3)]
        repetitions: usize,
        #[arg(long, value_enum, default_value = "quick")]
        tier: TierArg,
    },
    /// Solve one level from an exported mesh and print its timings as JSON
    /// (the process `vv bench` times).
    #[command(hide = true)]
    BenchWorker {
        case: PathBuf,
        #[arg(long)]
        folder: PathBuf,
        #[arg(long)]
        level: String,
    },
    /// List the cases that would run, with their kind, tier and levels.
    List {
        paths: Vec<PathBuf>,
        #[arg(long, value_enum, default_value = "quick")]
        tier: TierArg,
    },
    /// Write a case's meshes (Gmsh MSH 2.2, one per level) and its problem in
    /// SI (`problem.json`) for an external code to solve the same problem.
    Export {
        case: PathBuf,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value = "quick")]
        tier: TierArg,
    },
    /// Render the report of an existing run folder from its results.json.
    Report { dir: PathBuf },
    /// Reproduce a published table from `reference/`: writes NAME.md and
    /// NAME.json under --out, with a verdict per cell, and prints the Markdown.
    Reproduce {
        /// deployment-table1, deployment-table2 or sph-cohort.
        name: String,
        #[arg(long, default_value = "reports/reproduce")]
        out: PathBuf,
        /// Folder holding the published data.
        #[arg(long, default_value = "reference")]
        reference: PathBuf,
    },
}

fn inputs(paths: Vec<PathBuf>) -> Vec<PathBuf> {
    if paths.is_empty() {
        vec![PathBuf::from("cases")]
    } else {
        paths
    }
}

/// Runs the command line `args` (the first being the program name) and
/// returns the process exit status (0 all passed, 1 a verdict failed or a
/// case errored, 2 the command itself could not run); output goes to stdout
/// and stderr.
pub fn main_with_args<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    match execute(cli) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("vv: {message}");
            2
        }
    }
}

fn execute(cli: Cli) -> Result<u8, String> {
    match cli.command {
        Command::Run {
            paths,
            out,
            tier,
            quiet,
            credibility,
            bench,
            repetitions,
        } => {
            if bench && repetitions == 0 {
                return Err("--repetitions: expected at least 1".into());
            }
            let files = run::discover(&inputs(paths)).map_err(|e| e.to_string())?;
            if files.is_empty() {
                return Err("no case files found".into());
            }
            let progress = if quiet {
                Progress::Quiet
            } else {
                Progress::Bar
            };
            let credibility = if credibility.is_empty() {
                let dir = PathBuf::from("credibility");
                if dir.is_dir() {
                    run::discover(&[dir]).map_err(|e| e.to_string())?
                } else {
                    vec![]
                }
            } else {
                credibility
            };
            let bench = bench.then_some(repetitions);
            let results = run::run(&files, tier.into(), &out, progress, &credibility, bench)
                .map_err(|e| format!("{}: {e}", out.display()))?;
            println!("{}", summary_table(&results));
            println!("report: {}", out.join("index.html").display());
            for e in &results.errors {
                eprintln!("error: {e}");
            }
            let all_passed = results.errors.is_empty()
                && results.cases.iter().all(|c| c.status == Status::Passed);
            Ok(if all_passed { 0 } else { 1 })
        }
        Command::List { paths, tier } => {
            let files = run::discover(&inputs(paths)).map_err(|e| e.to_string())?;
            let tier: Tier = tier.into();
            let mut broken = false;
            for file in files {
                match case::load(&file, tier) {
                    Ok(c) if c.file.tier <= tier => {
                        let labels = crate::verification::level_labels(&c).unwrap_or_default();
                        println!(
                            "{:<28} {:<20} {:<8} {}  [{}]",
                            c.file.name,
                            c.file.kind.as_str(),
                            c.file.tier.as_str(),
                            file.display(),
                            labels.join(", ")
                        );
                    }
                    Ok(_) => {}
                    Err(e) => {
                        broken = true;
                        println!("error: {e}");
                    }
                }
            }
            Ok(if broken { 1 } else { 0 })
        }
        Command::Reproduce {
            name,
            out,
            reference,
        } => {
            let r = crate::reproduce::run(&name, &reference, &out).map_err(|e| e.to_string())?;
            println!("{}", r.markdown);
            println!("written: {}", out.join(format!("{name}.md")).display());
            Ok(0)
        }
        Command::Bench {
            cases,
            out,
            repetitions,
            tier,
        } => {
            if repetitions == 0 {
                return Err("--repetitions: expected at least 1".into());
            }
            let files = run::discover(&inputs(cases)).map_err(|e| e.to_string())?;
            let mut measured = Vec::new();
            for file in files {
                let case = case::load(&file, tier.into()).map_err(|e| e.to_string())?;
                if case.external.is_none() {
                    continue;
                }
                eprintln!("bench {}", case.file.name);
                let b = crate::bench::bench(&case, repetitions, &|msg: &str| eprintln!("  {msg}"));
                measured.push((case.file.name.clone(), b));
            }
            if measured.is_empty() {
                return Err("no case names an [external] code to bench against".into());
            }
            let text = report::write_bench(&measured, &out).map_err(|e| e.to_string())?;
            println!("{text}");
            println!("written: {}", out.join("bench.md").display());
            Ok(if measured.iter().any(|(_, b)| b.unavailable.is_some()) {
                1
            } else {
                0
            })
        }
        Command::BenchWorker {
            case,
            folder,
            level,
        } => {
            let case = case::load(&case, Tier::Nightly).map_err(|e| e.to_string())?;
            let report = crate::bench::worker(&case, &folder, &level)?;
            println!(
                "{}",
                serde_json::to_string(&report).expect("a report serialises")
            );
            Ok(0)
        }
        Command::Export { case, out, tier } => {
            let case = case::load(&case, tier.into()).map_err(|e| e.to_string())?;
            crate::export::export(&case, &out)?;
            println!("written: {}", out.join("problem.json").display());
            Ok(0)
        }
        Command::Report { dir } => {
            report::render_from_dir(&dir).map_err(|e| e.to_string())?;
            println!("report: {}", dir.join("index.html").display());
            Ok(0)
        }
    }
}

/// One line per case: status, name, the quantities that failed, time.
pub fn summary_table(results: &crate::results::RunResults) -> String {
    let mut lines = vec![format!(
        "{:<8} {:<32} {:>9}  {}",
        "status", "case", "time [s]", "details"
    )];
    for c in &results.cases {
        let status = match c.status {
            Status::Passed => "passed",
            Status::Failed => "FAILED",
            Status::Errored => "ERRORED",
        };
        let details = match c.status {
            Status::Errored => c.error.clone().unwrap_or_default(),
            _ => {
                let failed: Vec<String> = c
                    .quantities
                    .iter()
                    .filter(|q| q.verdict == crate::results::Verdict::Fail)
                    .map(|q| {
                        let known = if q.known_failure.is_some() {
                            ", known failure"
                        } else {
                            ""
                        };
                        format!(
                            "{} = {} (reference {}{known})",
                            q.name,
                            number(q.value),
                            number(q.reference.value)
                        )
                    })
                    .collect();
                if failed.is_empty() {
                    format!("{} verdicts passed", c.quantities.len())
                } else {
                    failed.join("; ")
                }
            }
        };
        lines.push(format!(
            "{status:<8} {:<32} {:>9.2}  {details}",
            c.name, c.wall_time_s
        ));
    }
    let count = |s: Status| results.cases.iter().filter(|c| c.status == s).count();
    lines.push(format!(
        "{} passed, {} failed, {} errored",
        count(Status::Passed),
        count(Status::Failed),
        count(Status::Errored)
    ));
    lines.join("\n")
}

/// Five significant digits, fixed for ordinary magnitudes, scientific for
/// small or large ones (a residual of 2e-10 must not print as 0.0000).
fn number(x: f64) -> String {
    if x == 0.0 || (1e-3..1e5).contains(&x.abs()) {
        format!("{x:.4}")
    } else {
        format!("{x:.4e}")
    }
}
