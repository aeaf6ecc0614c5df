//! FEniCSx itself, where it is installed: the reference scripts still
//! reproduce the committed outputs (smallest level of each shared case), and
//! `vv bench` / `vv run --bench` time both codes side by side.
//!
//! These tests need `/usr/bin/python3` with dolfinx (`apt-get install -y
//! python3-dolfinx libopenblas0-openmp`). Without it they say so and pass,
//! unless `VV_REQUIRE_FENICSX=1` is set, as `.ci/run` sets it after
//! installing dolfinx: there a missing or broken FEniCSx fails the build.

mod common;

use common::{available, json, root, vv};
use std::path::Path;
use std::process::Command;

fn fenicsx() -> bool {
    let ok = Command::new("/usr/bin/python3")
        .args(["-c", "import dolfinx"])
        .status()
        .is_ok_and(|s| s.success());
    available(
        ok,
        "VV_REQUIRE_FENICSX",
        "/usr/bin/python3 cannot import dolfinx",
    )
}

fn gz_rows(path: &Path) -> Vec<Vec<f64>> {
    let mut text = String::new();
    std::io::Read::read_to_string(
        &mut flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap()),
        &mut text,
    )
    .unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// Re-running each script on the smallest level of its case, on a mesh
/// freshly written by `vv export`, gives the committed mesh hash, scalars
/// and displacements.
#[test]
fn scripts_reproduce_the_committed_outputs() {
    if !fenicsx() {
        return;
    }
    for (name, script, case_file) in [
        (
            "lame-cylinder",
            "lame_cylinder.py",
            "cases/verification/lame-cylinder.toml",
        ),
        (
            "mms-linear-elastic",
            "linear_elastic_mms.py",
            "cases/verification/mms-linear-elastic.toml",
        ),
        (
            "hertz-contact",
            "hertz_contact.py",
            "cases/contact/hertz-paraboloid-on-flat.toml",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().to_str().unwrap();
        let e = vv(&["export", case_file, "--out", out]);
        assert!(e.status.success(), "{}", String::from_utf8_lossy(&e.stderr));
        let committed = root().join("reference/fenicsx").join(name);
        let reference = json(&committed.join("results.json"));
        let first = &reference["levels"][0];
        let label = first["label"].as_str().unwrap();
        let run = Command::new("/usr/bin/python3")
            .arg(root().join("reference/fenicsx").join(script))
            .args([out, "--level", label])
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        // The same mesh file, byte for byte, as the outputs were made from.
        let provenance = std::fs::read_to_string(committed.join("PROVENANCE.toml")).unwrap();
        let mesh = dir.path().join(first["mesh"].as_str().unwrap());
        let hash = Command::new("sha256sum").arg(&mesh).output().unwrap();
        let hash = String::from_utf8_lossy(&hash.stdout);
        let hash = hash.split_whitespace().next().unwrap();
        assert!(
            provenance.contains(hash),
            "{name}: mesh hash {hash} not in PROVENANCE.toml"
        );
        let fresh = json(&dir.path().join("results.json"));
        let level = &fresh["levels"][0];
        for (key, value) in first["scalars"].as_object().unwrap() {
            let (a, b) = (
                value.as_f64().unwrap(),
                level["scalars"][key].as_f64().unwrap(),
            );
            // Same code, same mesh: rounding of the factorisation only.
            assert!((a - b).abs() <= 1e-10 * a.abs(), "{name} {key}: {a} vs {b}");
        }
        let old = gz_rows(&committed.join(first["displacement"].as_str().unwrap()));
        let new = gz_rows(&dir.path().join(level["displacement"].as_str().unwrap()));
        assert_eq!(old.len(), new.len());
        let scale = old
            .iter()
            .flat_map(|r| r[3..].iter())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in old.iter().zip(&new) {
            assert_eq!(a[..3], b[..3], "{name}: node coordinates changed");
            for k in 3..6 {
                assert!(
                    (a[k] - b[k]).abs() <= 1e-12 * scale,
                    "{name}: {a:?} vs {b:?}"
                );
            }
        }
    }
}

/// `vv run --bench` on two coarse levels of the Lamé case: both codes
/// timed on each level, medians and ratios in results.json, the table and
/// the scaling plot in the report; `vv bench` writes its own files.
#[test]
fn bench_times_both_codes_side_by_side() {
    if !fenicsx() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let reference = root().join("reference/fenicsx");
    let case_text = std::fs::read_to_string(root().join("tests/data/lame-small.toml"))
        .unwrap()
        .replace(
            "@OUTPUTS@",
            reference.join("lame-cylinder").to_str().unwrap(),
        )
        .replace(
            "@SCRIPT@",
            reference.join("lame_cylinder.py").to_str().unwrap(),
        );
    let case_file = dir.path().join("lame.toml");
    std::fs::write(&case_file, case_text).unwrap();
    let out = dir.path().join("run");
    let r = vv(&[
        "run",
        case_file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--bench",
        "--repetitions",
        "1",
    ]);
    let results = json(&out.join("results.json"));
    assert!(
        r.status.success(),
        "{}\n{results:#}",
        String::from_utf8_lossy(&r.stderr)
    );
    let bench = &results["cases"][0]["bench"];
    assert_eq!(bench["code"], "FEniCSx");
    assert!(bench.get("unavailable").is_none(), "{bench:#}");
    let levels = bench["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 2);
    for level in levels {
        for side in ["ours", "theirs"] {
            for phase in ["assembly_s", "solve_s", "total_s", "wall_s", "peak_rss_mib"] {
                let v = level[side][phase].as_f64().unwrap();
                assert!(v > 0.0 && v.is_finite(), "{side} {phase}: {level:#}");
            }
            // A process's wall time includes its own timed work.
            assert!(level[side]["wall_s"].as_f64() >= level[side]["total_s"].as_f64());
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Speed against FEniCSx"), "{report}");
    assert!(out.join("figures/lame-small-bench.svg").is_file());

    let standalone = dir.path().join("bench");
    let b = vv(&[
        "bench",
        case_file.to_str().unwrap(),
        "--out",
        standalone.to_str().unwrap(),
        "--repetitions",
        "1",
    ]);
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    assert!(String::from_utf8_lossy(&b.stdout).contains("FEniCSx/vv"));
    for file in ["bench.json", "bench.md", "figures/lame-small-bench.png"] {
        assert!(standalone.join(file).is_file(), "{file}");
    }
}

/// `vv run --bench` on the Hertz case's three coarsest levels: FEniCSx's
/// Newton solve of the same penalised problem is timed beside ours, level
/// by level, and the case still agrees with FEniCSx's committed outputs.
#[test]
fn the_hertz_contact_is_timed_beside_fenicsx() {
    if !fenicsx() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("cases/contact/hertz-paraboloid-on-flat.toml"))
        .unwrap()
        .replace("divisions = [8, 11, 16, 23]", "divisions = [8, 11, 16]")
        .replace(
            "../../reference/",
            &format!("{}/reference/", root().display()),
        );
    let case_file = dir.path().join("hertz.toml");
    std::fs::write(&case_file, text).unwrap();
    let out = dir.path().join("run");
    let r = vv(&[
        "run",
        case_file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--bench",
        "--repetitions",
        "1",
    ]);
    let results = json(&out.join("results.json"));
    let case = &results["cases"][0];
    assert!(
        case["error"].is_null(),
        "{}\n{case:#}",
        String::from_utf8_lossy(&r.stderr)
    );
    let bench = &case["bench"];
    assert!(bench.get("unavailable").is_none(), "{bench:#}");
    let levels = bench["levels"].as_array().unwrap();
    let labels: Vec<&str> = levels
        .iter()
        .map(|l| l["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels, ["8x8x8", "11x11x11", "16x16x16"]);
    for level in levels {
        for side in ["ours", "theirs"] {
            let wall = level[side]["wall_s"].as_f64().unwrap();
            assert!(wall > 0.0 && wall >= level[side]["total_s"].as_f64().unwrap());
        }
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Speed against FEniCSx"), "{report}");
}
