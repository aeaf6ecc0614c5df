//! LAMMPS itself, where it is installed: the driver still reproduces the
//! committed Poiseuille outputs on the coarsest level, from particles
//! freshly written by `vv export`, and `vv bench` times both codes on the
//! same particles and steps.
//!
//! These tests need LAMMPS with its SPH package in `reference/lammps/.venv`
//! (`reference/lammps/regenerate.sh` installs it from PyPI). Without it they
//! say so and pass, unless `VV_REQUIRE_LAMMPS=1` is set, as `.ci/run` sets
//! it after installing LAMMPS: there a missing or broken LAMMPS fails the
//! build.

mod common;

use common::{available, json, root, vv};
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

fn venv() -> PathBuf {
    root().join("reference/lammps/.venv")
}

fn lammps() -> bool {
    let ok = venv().join("bin/lmp").is_file() && venv().join("bin/python").is_file();
    available(
        ok,
        "VV_REQUIRE_LAMMPS",
        "reference/lammps/.venv has no LAMMPS (run reference/lammps/regenerate.sh)",
    )
}

fn profiles(results: &Value, label: &str) -> Vec<Vec<f64>> {
    results["levels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["label"] == label)
        .unwrap()["profiles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            p["value"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        })
        .collect()
}

/// The driver on Poiseuille's N = 8 particles, exported afresh, gives the
/// committed profiles to 1e-9 of the velocity scale U = 1.25e-5 m/s (2 MPI
/// ranks sum forces in a fixed order; the tolerance admits a different
/// rank split's rounding, and fails any change of input or physics, which
/// moves the profiles by percents).
#[test]
fn the_driver_reproduces_the_committed_poiseuille_outputs() {
    if !lammps() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let export = vv(&["export", "cases/sph/poiseuille.toml", "--out", out]);
    assert!(
        export.status.success(),
        "{}",
        String::from_utf8_lossy(&export.stderr)
    );
    let run = Command::new(venv().join("bin/python"))
        .current_dir(root())
        .args(["reference/lammps/sph_lammps.py", out, "--level", "8"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let fresh = profiles(&json(&dir.path().join("results.json")), "8");
    let committed = profiles(
        &json(&root().join("reference/lammps/poiseuille/results.json")),
        "8",
    );
    assert_eq!(fresh.len(), committed.len());
    for (a, b) in fresh.iter().zip(&committed) {
        for (u, v) in a.iter().zip(b) {
            assert!((u - v).abs() < 1e-9 * 1.25e-5, "{u} against {v}");
        }
    }
}

/// `vv bench` on the dam break: both codes run every bench level on the
/// same particles for the same steps, and the report gives particle-steps
/// per second for both and their ratio, with the range of the
/// repetitions' ratios. With two repetitions the ratio of the median solve
/// times is a weighted mean of the two repetitions' ratios, so it lies
/// between them: a ratio taken from other runs than the medians' would
/// not. On a machine of more than one core both codes also run each level
/// on one core (vv on one thread, LAMMPS on one rank, which each worker
/// reports and the bench checks), with the same two repetitions.
#[test]
fn bench_times_both_codes_on_the_same_particles() {
    if !lammps() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let bench = vv(&[
        "bench",
        "cases/sph/dam-break.toml",
        "--repetitions",
        "2",
        "--out",
        out,
    ]);
    assert!(
        bench.status.success(),
        "{}",
        String::from_utf8_lossy(&bench.stderr)
    );
    let report = std::fs::read_to_string(dir.path().join("bench.md")).unwrap();
    assert!(report.contains("particle-steps per second"), "{report}");
    let results = json(&dir.path().join("bench.json"));
    let levels = results[0]["bench"]["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 3, "{results:#}");
    assert!(report.contains("(range)"), "{report}");
    let several_cores = std::thread::available_parallelism().map_or(1, |n| n.get()) > 1;
    assert_eq!(
        report.contains("**On one core each**"),
        several_cores,
        "{report}"
    );
    for l in levels {
        assert_eq!(l["dofs"], l["external_dofs"], "same particles: {l:#}");
        assert_eq!(l["steps"], 200);
        assert_median_ratio_within_repetitions(l);
        if several_cores {
            assert_median_ratio_within_repetitions(&l["one_core"]);
        } else {
            assert!(l["one_core"].is_null(), "{l:#}");
        }
    }
}

/// The ratio of the median solves of `timed` (a bench level, or its
/// one-core runs) lies within its two repetitions' ratios.
fn assert_median_ratio_within_repetitions(timed: &Value) {
    let solve = |side: &str| timed[side]["solve_s"].as_f64().unwrap();
    assert!(solve("theirs") > 0.0 && solve("ours") > 0.0, "{timed:#}");
    let ratios: Vec<f64> = timed["solve_ratios"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_f64().unwrap())
        .collect();
    assert_eq!(ratios.len(), 2, "{timed:#}");
    let ratio = solve("theirs") / solve("ours");
    let (lo, hi) = (ratios[0].min(ratios[1]), ratios[0].max(ratios[1]));
    assert!(
        lo * (1.0 - 1e-12) <= ratio && ratio <= hi * (1.0 + 1e-12),
        "{ratio} outside the repetitions' {ratios:?}"
    );
}

/// `vv run --bench` on Poiseuille sets each code's error beside its solve
/// time for the whole run. Our walls mirror the velocity and LAMMPS's
/// slip, so our coarsest level (N = 8) is already more accurate than
/// LAMMPS's finest (N = 32), and the report meets LAMMPS's N = 32 with our
/// N = 8, at the ratio of those runs' times: each the bench's median solve
/// for its 200 steps, scaled to the run's steps. The ratio's cell is
/// rounded to three digits, hence 0.5 %.
#[test]
fn the_report_compares_the_codes_at_equal_accuracy() {
    if !lammps() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let run = vv(&[
        "run",
        "cases/sph/poiseuille.toml",
        "--bench",
        "--repetitions",
        "1",
        "--out",
        out,
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let results = json(&dir.path().join("results.json"));
    let case = &results["cases"][0];
    let study = case["studies"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == "ours and LAMMPS against the series")
        .unwrap();
    let level = |label: &str| {
        study["levels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["label"] == label)
            .unwrap()
    };
    let error = |label: &str, code: &str| level(label)["errors"][code].as_f64().unwrap();
    assert!(
        error("8", "ours") < error("32", "LAMMPS"),
        "ours at N = 8 against LAMMPS at N = 32: {study:#}"
    );
    let run_time = |label: &str, side: &str| {
        let timed = case["bench"]["levels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|l| l["label"] == label)
            .unwrap();
        let steps = level(label)["effort"]["iterations"].as_f64().unwrap();
        timed[side]["solve_s"].as_f64().unwrap() * steps / timed["steps"].as_f64().unwrap()
    };
    let expected = run_time("32", "theirs") / run_time("8", "ours");
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    let row = report
        .lines()
        .skip_while(|l| !l.starts_with("**Work and precision against LAMMPS**"))
        .find(|l| l.starts_with("| 32 |"))
        .unwrap_or_else(|| panic!("no row for LAMMPS's N = 32: {report}"));
    let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
    assert_eq!(cells[3], "8", "our cheapest level as accurate: {row}");
    let ratio: f64 = cells[6].trim_end_matches('×').parse().unwrap();
    assert!(
        (ratio / expected - 1.0).abs() < 5e-3,
        "{ratio} against {expected}: {row}"
    );
    for ext in ["svg", "png"] {
        let figure = dir
            .path()
            .join(format!("figures/sph-poiseuille-work-precision.{ext}"));
        assert!(figure.is_file(), "{}", figure.display());
    }
}
