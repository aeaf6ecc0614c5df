//! The contact cases as a user runs them: Hertz, the expanding cylinder,
//! the patch test and the sliding block, with their numbers recomputed
//! here from `results.json` by independent closed forms, and bad contact
//! input named by file and field.

use serde_json::Value;
use tavi_tests::{case, repo_root, results, vv_run, write};

fn shipped(name: &str) -> String {
    std::fs::read_to_string(repo_root().join(format!("cases/contact/{name}.toml"))).unwrap()
}

fn levels(c: &Value) -> &Vec<Value> {
    c["studies"][0]["levels"].as_array().unwrap()
}

fn scalar(level: &Value, name: &str) -> f64 {
    level["scalars"][name].as_f64().unwrap()
}

fn quantity(c: &Value, name: &str) -> f64 {
    c["quantities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|q| q["name"] == name)
        .unwrap_or_else(|| panic!("{name} in {c:#}"))["value"]
        .as_f64()
        .unwrap()
}

/// Least-squares slope of ln e against ln h.
fn order(h: &[f64], e: &[f64]) -> f64 {
    let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = e.iter().map(|v| v.ln()).collect();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// Hertz on the three coarsest meshes: the harness's Hertz values are
/// a = (3FR/(4E*))^(1/3) and p0 = 3F/(2πa²) at each level's own force
/// (recomputed here), the peak pressure approaches Hertz's as the mesh
/// refines, and the reported order is the slope of the level errors.
#[test]
fn hertz_matches_an_independent_evaluation_of_hertz() {
    let dir = tempfile::tempdir().unwrap();
    let text = shipped("hertz-paraboloid-on-flat")
        .replace("divisions = [8, 11, 16, 23]", "divisions = [8, 11, 16]")
        .replace(
            "penalty_study = [\"1e10 Pa/m\", \"1e11 Pa/m\", \"1e12 Pa/m\", \"1e13 Pa/m\", \"1e14 Pa/m\"]",
            "penalty_study = [\"1e11 Pa/m\", \"1e12 Pa/m\", \"1e13 Pa/m\"]",
        )
        .replace("penalty_study_divisions = 11", "penalty_study_divisions = 8")
                .replace("../../reference/", &format!("{}/reference/", repo_root().display()));
    let file = write(dir.path(), "hertz.toml", &text);
    let out = dir.path().join("run");
    vv_run(&[&file], &out);
    let r = results(&out);
    let c = case(&r, "hertz-paraboloid-on-flat");
    assert!(c["error"].is_null(), "{c:#}");
    // E = 2 MPa, ν = 0.3, R = 50 mm, rigid flat.
    let e_star = 2e6 / (1.0 - 0.09);
    let mut errors = Vec::new();
    let mut h = Vec::new();
    for level in levels(c) {
        let f = scalar(level, "force");
        let a = (3.0 * f * 0.05 / (4.0 * e_star)).cbrt();
        let p0 = 3.0 * f / (2.0 * std::f64::consts::PI * a * a);
        assert!((scalar(level, "hertz_contact_radius") / a - 1.0).abs() < 1e-12);
        assert!((scalar(level, "hertz_peak_pressure") / p0 - 1.0).abs() < 1e-12);
        errors.push((scalar(level, "peak_pressure") / p0 - 1.0).abs());
        h.push(level["h"].as_f64().unwrap());
        // The contact radius is within 10 % of Hertz's on every mesh
        // (4.6 %, 6.7 %, 2.2 % observed on 8³, 11³, 16³).
        assert!((scalar(level, "contact_radius") / a - 1.0).abs() < 0.1);
    }
    // Tip pressure 15.2 %, 11.4 %, 6.9 % off on 8³, 11³, 16³ (first order).
    assert!(errors[2] < errors[0] && errors[2] < 0.08, "{errors:?}");
    let reported = quantity(c, "order.peak_pressure");
    assert!((order(&h, &errors) - reported).abs() < 1e-9, "{reported}");
    // FEniCSx on the same three meshes agrees to 2e-3 (the case's bound).
    for q in ["force", "contact_radius", "peak_pressure", "approach"] {
        let d = quantity(c, &format!("fenicsx.{q}.max_rel_difference"));
        assert!(d < 2e-3, "{q}: {d}");
    }
    let vtu =
        std::fs::read_to_string(out.join("fields/hertz-paraboloid-on-flat-finest.vtu")).unwrap();
    assert!(vtu.contains("Name=\"contact_pressure\""));
}

/// The expanding cylinder on three meshes: the interface pressure
/// approaches Δ/(C + 1/ε_N), with Lamé's compliance C recomputed here, at
/// second order.
#[test]
fn the_expanding_cylinder_meets_lames_pressure() {
    let dir = tempfile::tempdir().unwrap();
    let text = shipped("cylinder-expansion").replace(
        "divisions = [[32, 4, 2], [48, 6, 3], [64, 8, 4], [96, 12, 6]]",
        "divisions = [[32, 4, 2], [48, 6, 3], [64, 8, 4]]",
    );
    let file = write(dir.path(), "expansion.toml", &text);
    let out = dir.path().join("run");
    vv_run(&[&file], &out);
    let r = results(&out);
    let c = case(&r, "cylinder-expansion");
    assert!(c["error"].is_null(), "{c:#}");
    let (a, b, e, nu, delta, eps) = (0.01, 0.02, 2e6, 0.3, 1e-4, 1e12);
    let compliance = (1.0 + nu) * a * ((1.0 - 2.0 * nu) * a * a + b * b) / (e * (b * b - a * a));
    let p = delta / (compliance + 1.0 / eps);
    let errors: Vec<f64> = levels(c)
        .iter()
        .map(|l| (scalar(l, "interface_pressure") / p - 1.0).abs())
        .collect();
    let h: Vec<f64> = levels(c).iter().map(|l| l["h"].as_f64().unwrap()).collect();
    // 3.4 %, 1.5 %, 0.87 % observed on the three meshes (second order).
    assert!(errors[2] < 0.01, "{errors:?}");
    let slope = order(&h, &errors);
    assert!((slope - 2.0).abs() < 0.15, "{slope}");
}

/// The patch test and the sliding block as shipped pass, and their
/// headline numbers are what the theory says: one pass fails the patch
/// test by percents, two passes pass it; a sliding block carries μN.
#[test]
fn the_patch_test_and_the_sliding_block_as_shipped() {
    let dir = tempfile::tempdir().unwrap();
    let root = repo_root();
    let patch = root.join("cases/contact/contact-patch.toml");
    let sliding = root.join("cases/contact/sliding-block.toml");
    let out = dir.path().join("run");
    assert_eq!(vv_run(&[&patch, &sliding], &out), 0);
    let r = results(&out);
    let p = case(&r, "contact-patch");
    assert_eq!(p["status"], "passed", "{p:#}");
    assert!(quantity(p, "one_pass.stress_deviation") > 0.05);
    assert!(quantity(p, "two_pass.stress_deviation") < 3e-3);
    let s = case(&r, "sliding-block");
    assert_eq!(s["status"], "passed", "{s:#}");
    assert!((quantity(s, "slide.friction_ratio") - 0.1).abs() < 1e-6);
}

/// Bad contact input is an error naming the file and the field; the
/// other cases of the run still run.
#[test]
fn bad_contact_input_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "low-block",
            shipped("hertz-paraboloid-on-flat").replace("height = \"20 mm\"", "height = \"5 mm\""),
            "hertz.height",
        ),
        (
            "matching-meshes",
            shipped("contact-patch")
                .replace("upper_divisions = [4, 5, 2]", "upper_divisions = [3, 3, 2]"),
            "patch.upper_divisions",
        ),
        (
            "hyperelastic-block",
            shipped("sliding-block").replace(
                "model = \"linear-elastic\"\nyoungs_modulus = \"2 MPa\"\npoissons_ratio = 0.0",
                "model = \"neo-hookean\"\nyoungs_modulus = \"1 MPa\"\npoissons_ratio = 0.45",
            ),
            "material.model",
        ),
        (
            "odd-tube",
            shipped("cylinder-expansion")
                .replace("[32, 4, 2], [48, 6, 3]", "[30, 4, 2], [48, 6, 3]"),
            "expansion.divisions",
        ),
        (
            "penalty-as-pressure",
            shipped("sliding-block").replace("penalty = \"1e12 Pa/m\"", "penalty = \"1e12 Pa\""),
            "sliding.penalty",
        ),
    ];
    let files: Vec<_> = cases
        .iter()
        .map(|(name, text, _)| {
            let renamed = text
                .lines()
                .map(|l| {
                    if l.starts_with("name = ") {
                        format!("name = \"{name}\"")
                    } else {
                        l.to_string()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n");
            write(dir.path(), &format!("{name}.toml"), &renamed)
        })
        .collect();
    let good = repo_root().join("cases/contact/contact-patch.toml");
    let mut paths: Vec<&std::path::Path> = files.iter().map(|p| p.as_path()).collect();
    paths.push(&good);
    let out = dir.path().join("run");
    vv_run(&paths, &out);
    let r = results(&out);
    for (name, _, field) in &cases {
        let c = case(&r, name);
        let message = c["error"].as_str().unwrap_or_default();
        assert_eq!(c["status"], "errored", "{name}: {c:#}");
        assert!(message.contains(field), "{name}: {message}");
        assert!(
            message.contains(&format!("{name}.toml")),
            "{name}: {message}"
        );
    }
    assert_eq!(case(&r, "contact-patch")["status"], "passed");
}
