//! `vv bench`: our solver and the external code on the same mesh files, in
//! one run, side by side.
//!
//! The case is exported once (`vv export`) into a scratch folder; then, per
//! level and repetition, `vv bench-worker` (this binary, solving one level
//! from its mesh file) and the case's FEniCSx script (`--bench`, same
//! folder, same level) run one after the other as child processes, so both
//! are measured on the same machine under the same load. Each reports its
//! own timer readings (set-up, assembly, solve, total from the mesh file to
//! the solution) and its peak resident memory (`VmHWM` of
//! `/proc/self/status`, which starts afresh at `exec`, unlike `ru_maxrss`,
//! which Linux carries over from the parent); the parent adds the process
//! wall time. One warm-up run of each per level is
//! discarded (it fills FEniCSx's JIT cache and the page cache). Medians of
//! the repetitions are reported, with the ratio FEniCSx / ours (above 1:
//! we are faster), and each repetition's ratio of the solve times: the two
//! codes of a repetition run back to back, in turns first, so that a
//! machine whose speed drifts (a shared or throttled one) moves both, and
//! the spread of those ratios shows how far the median can be trusted.
//!
//! An external code that runs on MPI ranks (LAMMPS) is given one rank per
//! core, and our pool as many threads, each worker reporting the cores it
//! ran on, which the bench checks. Both are then timed again in the same
//! way on one core each (our pool on one thread, LAMMPS on one rank): that
//! ratio is the codes' speed per core, and each code's ratio of its own
//! one-core and all-core solves is its parallel speed-up, so that a ratio
//! on all cores reads as speed per core times the ratio of the speed-ups.

use crate::case::Case;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The external code's interpreter: Debian's dolfinx is built for it.
pub const PYTHON: &str = "/usr/bin/python3";

/// A side-by-side measurement of one case.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Bench {
    /// e.g. `FEniCSx`.
    pub code: String,
    pub repetitions: usize,
    /// Cores and CPU model of the machine both ran on.
    pub machine: String,
    /// UTC time of the measurement, RFC 3339.
    pub date: String,
    pub levels: Vec<BenchLevel>,
    /// Why nothing was measured (the external code is not installed, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unavailable: Option<String>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct BenchLevel {
    pub label: String,
    /// Unknowns after Dirichlet conditions (ours) and all dofs (theirs,
    /// whose Dirichlet rows stay in the matrix).
    pub dofs: usize,
    pub external_dofs: usize,
    /// Time steps each code took, for time-stepping cases (SPH), whose
    /// speed is particle-steps per second of the solve.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    pub ours: Timing,
    pub theirs: Timing,
    /// Each repetition's solve time, theirs / ours.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub solve_ratios: Vec<f64>,
    /// The same level on one core each, where the external code runs on
    /// MPI ranks and the machine has more than one core.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub one_core: Option<OneCore>,
}

/// One level timed on one core each: ours on one thread of its pool,
/// theirs on one MPI rank; medians as in [`BenchLevel`].
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct OneCore {
    pub ours: Timing,
    pub theirs: Timing,
    /// Each repetition's solve time, theirs / ours.
    pub solve_ratios: Vec<f64>,
}

/// Medians over the repetitions [s], and peak memory [MiB].
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Timing {
    /// Mesh file read and set-up (for FEniCSx: function space, forms and
    /// their JIT lookup).
    pub setup_s: f64,
    pub assembly_s: f64,
    pub solve_s: f64,
    /// Mesh file to solution, by the code's own timer.
    pub total_s: f64,
    /// The whole process, start to exit, as the parent saw it.
    pub wall_s: f64,
    pub peak_rss_mib: f64,
}

/// What a worker prints: one JSON line of its own timer readings and
/// peak memory.
#[derive(Debug, Deserialize, Serialize)]
pub struct WorkerReport {
    pub label: String,
    pub dofs: usize,
    pub setup_s: f64,
    pub assembly_s: f64,
    pub solve_s: f64,
    pub total_s: f64,
    pub peak_rss_mib: f64,
    /// The cores the worker's solve could use: our thread pool's threads,
    /// LAMMPS's MPI ranks (FEniCSx's script does not say).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cores: Option<usize>,
}

/// This process's peak resident set size [MiB], from `VmHWM`.
pub fn peak_rss_mib() -> Result<f64, String> {
    let status = std::fs::read_to_string("/proc/self/status")
        .map_err(|e| format!("/proc/self/status: {e}"))?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().strip_suffix("kB"))
        .and_then(|kib| kib.trim().parse::<f64>().ok())
        .map(|kib| kib / 1024.0)
        .ok_or_else(|| "/proc/self/status has no VmHWM line".into())
}

/// Measures `case` against its external code, `repetitions` times per
/// level after one warm-up; `progress` is told each step.
pub fn bench(case: &Case, repetitions: usize, progress: &dyn Fn(&str)) -> Bench {
    let code = case
        .external
        .as_ref()
        .map_or("external code", |e| e.code.as_str())
        .to_string();
    let mut result = Bench {
        code,
        repetitions,
        machine: machine(),
        date: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
        levels: vec![],
        unavailable: None,
    };
    match measure(case, repetitions, progress) {
        Ok(levels) => result.levels = levels,
        Err(why) => result.unavailable = Some(why),
    }
    result
}

fn measure(
    case: &Case,
    repetitions: usize,
    progress: &dyn Fn(&str),
) -> Result<Vec<BenchLevel>, String> {
    let external = case
        .external
        .as_ref()
        .ok_or("the case names no [external] code to compare with")?;
    let python = interpreter(external)?;
    let scratch = tempfile::tempdir().map_err(|e| format!("scratch folder: {e}"))?;
    crate::export::export(case, scratch.path())?;
    let me = std::env::current_exe().map_err(|e| format!("cannot find vv itself: {e}"))?;
    let mut levels = Vec::new();
    let labels = crate::verification::level_labels(case).map_err(|e| e.to_string())?;
    // LAMMPS runs on as many MPI ranks as it is given.
    let ranked = external.code == crate::case::ExternalCode::Lammps;
    for label in labels {
        let ours = || {
            let mut c = Command::new(&me);
            c.arg("bench-worker")
                .arg(&case.path)
                .arg("--folder")
                .arg(scratch.path())
                .args(["--level", &label]);
            c
        };
        let theirs = || {
            let mut c = Command::new(&python);
            c.arg(&external.script)
                .arg(scratch.path())
                .args(["--level", &label, "--bench"]);
            c
        };
        // Both codes on `cores` cores, where the external code runs on
        // ranks; else each as it runs.
        let on = |cores: Option<usize>| {
            let (mut ours, mut theirs) = (ours(), theirs());
            if let Some(n) = cores {
                ours.env("RAYON_NUM_THREADS", n.to_string());
                theirs.args(["--ranks", &n.to_string()]);
            }
            [ours, theirs]
        };
        let all = ranked.then(cores);
        let [ours_runs, theirs_runs] =
            in_turns(on(all), &label, repetitions, all, &|what: &str| {
                progress(&format!("{label}: {what}"))
            })?;
        let one_core = if ranked && cores() > 1 {
            let [ours, theirs] =
                in_turns(on(Some(1)), &label, repetitions, Some(1), &|what: &str| {
                    progress(&format!("{label}, one core each: {what}"))
                })?;
            Some(OneCore {
                ours: medians(&ours),
                theirs: medians(&theirs),
                solve_ratios: solve_ratios(&ours, &theirs),
            })
        } else {
            None
        };
        levels.push(BenchLevel {
            label,
            dofs: ours_runs[0].0.dofs,
            external_dofs: theirs_runs[0].0.dofs,
            steps: crate::verification::sph::lammps::bench_steps(case),
            ours: medians(&ours_runs),
            theirs: medians(&theirs_runs),
            solve_ratios: solve_ratios(&ours_runs, &theirs_runs),
            one_core,
        });
    }
    Ok(levels)
}

/// Runs the commands `pair` (ours, theirs: each a worker for level
/// `label`, on `cores` cores if given) once to warm up and then
/// `repetitions` times, in turns first; returns each one's repetitions,
/// its reports and wall times.
fn in_turns(
    mut pair: [Command; 2],
    label: &str,
    repetitions: usize,
    cores: Option<usize>,
    progress: &dyn Fn(&str),
) -> Result<[Vec<(WorkerReport, f64)>; 2], String> {
    let mut runs: [Vec<(WorkerReport, f64)>; 2] = [vec![], vec![]];
    for rep in 0..=repetitions {
        progress(&if rep == 0 {
            "warm-up".to_string()
        } else {
            format!("repetition {rep}/{repetitions}")
        });
        // In turns first, so that neither always runs on a machine the
        // other has just warmed (or heated).
        let sides = if rep % 2 == 0 { [0, 1] } else { [1, 0] };
        for side in sides {
            let run = run_worker(&mut pair[side])?;
            // A worker that solved another level would time the wrong thing.
            if run.0.label != label {
                return Err(format!(
                    "a worker asked for level {label:?} reported level {:?}",
                    run.0.label
                ));
            }
            // Nor would one on other cores than asked.
            if let Some(n) = cores.filter(|&n| run.0.cores != Some(n)) {
                let on = |n: usize| format!("{n} core{}", if n == 1 { "" } else { "s" });
                return Err(format!(
                    "a worker asked to run level {label:?} on {} reported {}",
                    on(n),
                    run.0.cores.map_or("no core count".to_string(), on)
                ));
            }
            if rep > 0 {
                runs[side].push(run);
            }
        }
    }
    Ok(runs)
}

/// Each repetition's solve time, theirs / ours.
fn solve_ratios(ours: &[(WorkerReport, f64)], theirs: &[(WorkerReport, f64)]) -> Vec<f64> {
    ours.iter()
        .zip(theirs)
        .map(|(o, t)| t.0.solve_s / o.0.solve_s)
        .collect()
}

/// The interpreter of the external code's script, checked: Debian's
/// `/usr/bin/python3` with dolfinx for FEniCSx; for LAMMPS the Python of
/// the venv beside its script (`reference/lammps/.venv`), whose `lmp` the
/// script runs.
fn interpreter(external: &crate::case::External) -> Result<PathBuf, String> {
    match external.code {
        crate::case::ExternalCode::Fenicsx => {
            let probe = Command::new(PYTHON)
                .args(["-c", "import dolfinx"])
                .output()
                .map_err(|e| format!("cannot run {PYTHON}: {e}"))?;
            if probe.status.success() {
                Ok(PathBuf::from(PYTHON))
            } else {
                Err(format!(
                    "{PYTHON} cannot import dolfinx: install it with `apt-get install -y python3-dolfinx libopenblas0-openmp` (see reference/fenicsx/regenerate.sh)"
                ))
            }
        }
        crate::case::ExternalCode::Lammps => {
            let venv = external
                .script
                .parent()
                .unwrap_or(Path::new("."))
                .join(".venv");
            let python = venv.join("bin/python");
            if venv.join("bin/lmp").is_file() && python.is_file() {
                Ok(python)
            } else {
                Err(format!(
                    "LAMMPS is not installed in {}: run reference/lammps/regenerate.sh (or `python3 -m venv {0} && {0}/bin/pip install \"lammps[mpi]\"`)",
                    venv.display()
                ))
            }
        }
    }
}

/// Runs a worker, returning its report and its wall time [s].
fn run_worker(command: &mut Command) -> Result<(WorkerReport, f64), String> {
    let shown = format!(
        "{} {}",
        command.get_program().to_string_lossy(),
        command
            .get_args()
            .map(|a| a.to_string_lossy())
            .collect::<Vec<_>>()
            .join(" ")
    );
    let start = Instant::now();
    let output = command
        .output()
        .map_err(|e| format!("cannot run `{shown}`: {e}"))?;
    let wall = start.elapsed().as_secs_f64();
    if !output.status.success() {
        return Err(format!(
            "`{shown}` failed ({}): {}",
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        ));
    }
    let out = String::from_utf8_lossy(&output.stdout);
    let line = out.lines().last().unwrap_or_default();
    let report: WorkerReport = serde_json::from_str(line)
        .map_err(|e| format!("`{shown}` printed {line:?}, not a timing report: {e}"))?;
    Ok((report, wall))
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

fn medians(runs: &[(WorkerReport, f64)]) -> Timing {
    let of = |f: &dyn Fn(&(WorkerReport, f64)) -> f64| median(runs.iter().map(f).collect());
    Timing {
        setup_s: of(&|r| r.0.setup_s),
        assembly_s: of(&|r| r.0.assembly_s),
        solve_s: of(&|r| r.0.solve_s),
        total_s: of(&|r| r.0.total_s),
        wall_s: of(&|r| r.1),
        peak_rss_mib: of(&|r| r.0.peak_rss_mib),
    }
}

/// The cores this process may run on.
fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Cores and CPU model, e.g. `2 cores, Intel(R) Xeon(R) …`.
fn machine() -> String {
    let cores = cores();
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, m)| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!("{cores} cores, {model}")
}

/// The worker: solves level `label` of `case` from the mesh file `vv
/// export` wrote under `folder`, and returns its timer readings.
pub fn worker(case: &Case, folder: &Path, label: &str) -> Result<WorkerReport, String> {
    use crate::case::CaseKind;
    // (unknowns, set-up, assembly, solve, total) [s]
    let (dofs, setup_s, assembly_s, solve_s, total_s) = match case.file.kind {
        CaseKind::SphPoiseuille | CaseKind::SphDamBreak => {
            let (particles, setup_s, solve_s) =
                crate::verification::sph::lammps::bench_level(case, label)?;
            (particles, setup_s, 0.0, solve_s, setup_s + solve_s)
        }
        CaseKind::HertzContact => {
            let (dofs, setup_s, solve_s) =
                crate::verification::contact::hertz::bench_level(case, folder, label)?;
            (dofs, setup_s, 0.0, solve_s, setup_s + solve_s)
        }
        _ => {
            let start = Instant::now();
            if !case.levels.iter().any(|l| l.label() == label) {
                return Err(format!("{}: no level {label:?}", case.path.display()));
            }
            let file: PathBuf = folder.join(crate::export::mesh_file(label));
            let mesh = tavi_solver::mesh::gmsh::read_msh(&file).map_err(|e| e.to_string())?;
            let setup_s = start.elapsed().as_secs_f64();
            let (level, _) = crate::verification::solve_case_level(case, &mesh, label)
                .map_err(|e| e.to_string())?;
            let effort = level.effort;
            (
                level.dofs,
                setup_s,
                effort.assembly_s,
                effort.solve_s,
                setup_s + effort.total_s,
            )
        }
    };
    Ok(WorkerReport {
        label: label.to_string(),
        dofs,
        setup_s,
        assembly_s,
        solve_s,
        total_s,
        peak_rss_mib: peak_rss_mib()?,
        cores: Some(rayon::current_num_threads()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stand-in worker: a shell that prints `report` as its last line.
    fn printing(report: &str) -> Command {
        let mut c = Command::new("sh");
        c.args(["-c", &format!("echo 'a line before'; echo '{report}'")]);
        c
    }

    fn report(label: &str, solve_s: f64, cores: &str) -> String {
        format!(
            r#"{{"label":"{label}","dofs":10,"setup_s":0,"assembly_s":0,"solve_s":{solve_s},"total_s":{solve_s},"peak_rss_mib":1{cores}}}"#
        )
    }

    /// Each side's repetitions come back without the warm-up, with their
    /// reports, and the ratios pair repetition k of ours with k of theirs.
    #[test]
    fn turns_keep_the_repetitions_and_pair_them() {
        let pair = [
            printing(&report("8", 2.0, r#","cores":2"#)),
            printing(&report("8", 3.0, r#","cores":2"#)),
        ];
        let [ours, theirs] = in_turns(pair, "8", 3, Some(2), &|_| {}).unwrap();
        assert_eq!((ours.len(), theirs.len()), (3, 3));
        assert_eq!(solve_ratios(&ours, &theirs), vec![1.5; 3]);
        assert_eq!(medians(&ours).solve_s, 2.0);
    }

    /// A worker that ran on other cores than asked, or did not say, stops
    /// the bench with the level and both counts: its time would be
    /// compared with the other code's on the wrong footing.
    #[test]
    fn a_worker_on_other_cores_than_asked_is_refused() {
        let pair = || {
            [
                printing(&report("8", 2.0, r#","cores":1"#)),
                printing(&report("8", 3.0, r#","cores":2"#)),
            ]
        };
        let err = in_turns(pair(), "8", 1, Some(1), &|_| {}).unwrap_err();
        assert!(
            err.contains(r#"level "8" on 1 core reported 2 cores"#),
            "{err}"
        );
        let silent = [
            printing(&report("8", 2.0, "")),
            printing(&report("8", 3.0, "")),
        ];
        let err = in_turns(silent, "8", 1, Some(1), &|_| {}).unwrap_err();
        assert!(err.contains("reported no core count"), "{err}");
        // Where no count is asked (FEniCSx's script gives none), none is
        // checked.
        assert!(in_turns(pair(), "8", 1, None, &|_| {}).is_ok());
    }

    /// A worker that solved another level is refused too.
    #[test]
    fn a_worker_on_another_level_is_refused() {
        let pair = [
            printing(&report("16", 2.0, "")),
            printing(&report("8", 3.0, "")),
        ];
        let err = in_turns(pair, "8", 1, None, &|_| {}).unwrap_err();
        assert!(
            err.contains(r#"asked for level "8" reported level "16""#),
            "{err}"
        );
    }
}
