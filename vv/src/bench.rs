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
        let mut runs: [Vec<(WorkerReport, f64)>; 2] = [vec![], vec![]];
        for rep in 0..=repetitions {
            progress(&format!(
                "{label}: {}",
                if rep == 0 {
                    "warm-up".to_string()
                } else {
                    format!("repetition {rep}/{repetitions}")
                }
            ));
            // In turns first, so that neither always runs on a machine the
            // other has just warmed (or heated).
            let sides = if rep % 2 == 0 { [0, 1] } else { [1, 0] };
            for side in sides {
                let run = run_worker(if side == 0 { ours() } else { theirs() })?;
                // A worker that solved another level would time the wrong thing.
                if run.0.label != label {
                    return Err(format!(
                        "a worker asked for level {label:?} reported level {:?}",
                        run.0.label
                    ));
                }
                if rep > 0 {
                    runs[side].push(run);
                }
            }
        }
        let [ours, theirs] = runs;
        let solve_ratios = ours
            .iter()
            .zip(&theirs)
            .map(|(o, t)| t.0.solve_s / o.0.solve_s)
            .collect();
        levels.push(BenchLevel {
            label,
            dofs: ours[0].0.dofs,
            external_dofs: theirs[0].0.dofs,
            steps: crate::verification::sph::lammps::bench_steps(case),
            ours: medians(&ours),
            theirs: medians(&theirs),
            solve_ratios,
        });
    }
    Ok(levels)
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
fn run_worker(mut command: Command) -> Result<(WorkerReport, f64), String> {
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

/// Cores and CPU model, e.g. `2 cores, Intel(R) Xeon(R) …`.
fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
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
    if matches!(
        case.file.kind,
        crate::case::CaseKind::SphPoiseuille | crate::case::CaseKind::SphDamBreak
    ) {
        let (particles, setup_s, solve_s) =
            crate::verification::sph::lammps::bench_level(case, label)?;
        return Ok(WorkerReport {
            label: label.to_string(),
            dofs: particles,
            setup_s,
            assembly_s: 0.0,
            solve_s,
            total_s: setup_s + solve_s,
            peak_rss_mib: peak_rss_mib()?,
        });
    }
    if case.file.kind == crate::case::CaseKind::HertzContact {
        let (dofs, setup_s, solve_s) =
            crate::verification::contact::hertz::bench_level(case, folder, label)?;
        return Ok(WorkerReport {
            label: label.to_string(),
            dofs,
            setup_s,
            assembly_s: 0.0,
            solve_s,
            total_s: setup_s + solve_s,
            peak_rss_mib: peak_rss_mib()?,
        });
    }
    let start = Instant::now();
    if !case.levels.iter().any(|l| l.label() == label) {
        return Err(format!("{}: no level {label:?}", case.path.display()));
    }
    let file: PathBuf = folder.join(crate::export::mesh_file(label));
    let mesh = tavi_solver::mesh::gmsh::read_msh(&file).map_err(|e| e.to_string())?;
    let setup_s = start.elapsed().as_secs_f64();
    let (level, _) =
        crate::verification::solve_case_level(case, &mesh, label).map_err(|e| e.to_string())?;
    Ok(WorkerReport {
        label: label.to_string(),
        dofs: level.dofs,
        setup_s,
        assembly_s: level.effort.assembly_s,
        solve_s: level.effort.solve_s,
        total_s: setup_s + level.effort.total_s,
        peak_rss_mib: peak_rss_mib()?,
    })
}
