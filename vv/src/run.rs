//! The suite runner: finds cases, runs each in turn, and writes every
//! outcome into the run folder as it goes.
//!
//! A case that fails to load or to run becomes an `errored` result with its
//! message; it never stops the other cases, and a panic inside a case is
//! caught and reported the same way. `results.json` is rewritten after each
//! case, through a temporary file and a rename, so an interrupted run leaves
//! a valid record of the cases it finished. Cases run one after another;
//! each uses every core inside its own assembly and solve.

use crate::case::{self, CaseError, CaseKind, Tier};
use crate::clinical_comparison;
use crate::report;
use crate::results::{
    Artifact, CaseResult, Comparison, Quantity, RunResults, SCHEMA_VERSION, Status, Study,
};
use crate::verification::linear_elastic_mms;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime};

/// Case files under `inputs` (files as given, folders searched recursively
/// for `*.toml`), sorted within each folder so runs are reproducible.
pub fn discover(inputs: &[PathBuf]) -> std::io::Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let mut list = Vec::new();
            walk(input, &mut list)?;
            list.sort();
            found.extend(list);
        } else if input.exists() {
            found.push(input.clone());
        } else {
            return Err(std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("{}: no such case file or folder", input.display()),
            ));
        }
    }
    Ok(found)
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            walk(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "toml") {
            out.push(path);
        }
    }
    Ok(())
}

/// How a run reports its progress.
pub enum Progress {
    /// A progress bar on standard error (hidden when it is not a terminal).
    Bar,
    /// Nothing (tests, library use).
    Quiet,
}

/// Runs `files` at `tier`, writing results, fields, figures and the report
/// under `out`. Cases whose tier is above `tier` are skipped (not listed).
/// Each credibility file in `credibility` is then held against the run; one
/// that does not load is recorded in `errors`. With `bench = Some(n)`, each
/// case that names an external code is also timed against it side by side
/// (`crate::bench`, n repetitions per level) after its verdicts.
pub fn run(
    files: &[PathBuf],
    tier: Tier,
    out: &Path,
    progress: Progress,
    credibility: &[PathBuf],
    bench: Option<usize>,
) -> std::io::Result<RunResults> {
    std::fs::create_dir_all(out)?;
    let bar = match progress {
        Progress::Bar => {
            ProgressBar::with_draw_target(Some(files.len() as u64), ProgressDrawTarget::stderr())
        }
        Progress::Quiet => ProgressBar::hidden(),
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} cases  {msg}")
            .expect("static template")
            .progress_chars("=> "),
    );
    let mut results = RunResults {
        schema_version: SCHEMA_VERSION,
        tool: format!("vv {}", env!("CARGO_PKG_VERSION")),
        started: humantime::format_rfc3339_seconds(SystemTime::now()).to_string(),
        tier: tier.as_str().into(),
        cases: Vec::new(),
        report: Vec::new(),
        credibility: Vec::new(),
        errors: Vec::new(),
    };
    for file in files {
        let stem = file.file_stem().map_or_else(
            || file.display().to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        bar.set_message(stem.clone());
        let start = Instant::now();
        let mut loaded = case::load(file, tier);
        if let Ok(c) = &loaded
            && c.file.tier > tier
        {
            bar.inc(1);
            continue;
        }
        // A case is named by its `name` once loaded (credibility evidence
        // and output files go by it), so two cases may not share one.
        let name = match &loaded {
            Ok(c) => c.file.name.clone(),
            Err(_) => stem,
        };
        if let Some(other) = results
            .cases
            .iter()
            .find(|r| r.name == name && loaded.is_ok())
        {
            loaded = Err(CaseError::new(
                file,
                "",
                None,
                format!("name: {name:?} is already the name of {}", other.file),
            ));
        }
        let report_progress = |msg: &str| bar.set_message(format!("{name}: {msg}"));
        let outcome = loaded.and_then(|c| {
            catch_unwind(AssertUnwindSafe(|| {
                let mut result = run_case(&c, out, &report_progress)?;
                if let (Some(repetitions), Some(_)) = (bench, &c.external) {
                    let measured = crate::bench::bench(&c, repetitions, &|msg: &str| {
                        report_progress(&format!("bench {msg}"))
                    });
                    if let Some(why) = &measured.unavailable {
                        bar.println(format!("warning: {name}: bench not measured: {why}"));
                    }
                    result.bench = Some(measured);
                }
                Ok(result)
            }))
            .unwrap_or_else(|panic| {
                let what = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown panic".into());
                Err(CaseError::new(
                    file,
                    "",
                    None,
                    format!("internal error (please report): {what}"),
                ))
            })
        });
        let result = match outcome {
            Ok(mut r) => {
                r.wall_time_s = start.elapsed().as_secs_f64();
                r
            }
            Err(e) => CaseResult {
                name,
                file: file.display().to_string(),
                description: String::new(),
                status: Status::Errored,
                error: Some(e.to_string()),
                wall_time_s: start.elapsed().as_secs_f64(),
                quantities: vec![],
                studies: vec![],
                artifacts: vec![],
                comparisons: vec![],
                external: None,
                bench: None,
                plots: vec![],
            },
        };
        if result.status == Status::Errored {
            bar.println(format!(
                "error: {}",
                result.error.as_deref().unwrap_or_default()
            ));
        }
        results.cases.push(result);
        write_json(&results, out)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    for path in credibility {
        match crate::credibility::load(path) {
            Ok(file) => {
                let assessment =
                    crate::credibility::assess(&file, &path.display().to_string(), &results);
                results.credibility.push(assessment);
            }
            Err(e) => results.errors.push(e.to_string()),
        }
    }
    results.report =
        report::render(&results, out).map_err(|e| std::io::Error::other(e.to_string()))?;
    write_json(&results, out)?;
    Ok(results)
}

/// What running one case produced, whatever its kind.
pub struct Outcome {
    pub quantities: Vec<Quantity>,
    pub studies: Vec<Study>,
    pub artifacts: Vec<Artifact>,
    pub comparisons: Vec<Comparison>,
    pub external: Option<crate::results::ExternalAgreement>,
    pub plots: Vec<crate::results::Plot>,
}

fn run_case(c: &case::Case, out: &Path, progress: &dyn Fn(&str)) -> Result<CaseResult, CaseError> {
    let outcome = match c.file.kind {
        CaseKind::LinearElasticMms | CaseKind::HyperelasticMms => {
            linear_elastic_mms::run(c, out, progress)?
        }
        CaseKind::ClinicalComparison => clinical_comparison::run(c)?,
        CaseKind::LameCylinder => crate::verification::lame::run(c, out, progress)?,
        CaseKind::VibratingBar => crate::verification::vibrating_bar::run(c, progress)?,
        CaseKind::UniaxialStretch => crate::verification::uniaxial::run(c, progress)?,
        CaseKind::RigidRotation => crate::verification::rigid_rotation::run(c, progress)?,
        CaseKind::HertzContact => crate::verification::contact::hertz::run(c, out, progress)?,
        CaseKind::SlidingBlock => crate::verification::contact::sliding::run(c, out, progress)?,
        CaseKind::ContactPatch => crate::verification::contact::patch::run(c, out, progress)?,
        CaseKind::SphereContactRing => {
            crate::verification::contact::sphere_ring::run(c, out, progress)?
        }
        CaseKind::CylinderExpansion => {
            crate::verification::contact::expansion::run(c, out, progress)?
        }
        CaseKind::SphPoiseuille | CaseKind::SphCouette => {
            crate::verification::sph::channel::run(c, out, progress)?
        }
        CaseKind::SphDamBreak => crate::verification::sph::dam_break::run(c, out, progress)?,
        CaseKind::SphTaylorGreen => crate::verification::sph::taylor_green::run(c, out, progress)?,
        CaseKind::SphHydrostatic => crate::verification::sph::hydrostatic::run(c, out, progress)?,
        CaseKind::PbdChain => crate::verification::pbd::chain::run(c, out, progress)?,
        CaseKind::PbdDeployment => crate::verification::pbd::deployment::run(c, out, progress)?,
        CaseKind::PbdBatch => crate::verification::pbd::batch::run(c, out, progress)?,
    };
    Ok(CaseResult {
        name: c.file.name.clone(),
        file: c.path.display().to_string(),
        description: c.file.description.clone(),
        status: CaseResult::status_from_verdicts(&outcome.quantities),
        error: None,
        wall_time_s: 0.0,
        quantities: outcome.quantities,
        studies: outcome.studies,
        artifacts: outcome.artifacts,
        comparisons: outcome.comparisons,
        external: outcome.external,
        bench: None,
        plots: outcome.plots,
    })
}

/// Writes `results.json` atomically.
pub fn write_json(results: &RunResults, out: &Path) -> std::io::Result<()> {
    let path = out.join("results.json");
    let tmp = out.join("results.json.tmp");
    let mut file = std::fs::File::create(&tmp)?;
    serde_json::to_writer_pretty(&mut file, results).map_err(std::io::Error::other)?;
    file.write_all(b"\n")?;
    file.sync_all()?;
    std::fs::rename(&tmp, &path)
}
