//! End-to-end tests of the `sphere-contact-ring` kind as a user runs it:
//! the shipped case through `vv run`, its control ring's radius solved
//! again here from the radial balance of its springs, and bad rings named
//! in errors.

use tavi_tests::{case, repo_root, results, vv_run, write};

const SHIPPED: &str = "cases/contact/sphere-contact-ring.toml";

fn shipped() -> String {
    std::fs::read_to_string(repo_root().join(SHIPPED)).unwrap()
}

/// The shipped case passes. Without contact its ring is a regular N-gon
/// whose vertices balance their tether against their two struts,
/// k_sm (r1 − R) = 2 k_st (2 R sin(π/N) − ℓ0) sin(π/N), ℓ0 = 2 r0 sin(π/N);
/// solved here by bisection on that balance (not the kind's closed form),
/// with the file's r0 = 8 mm, r1 = 13.5 mm, N = 48, k_sm = 10 N/m,
/// k_st = 30 N/m, it matches the run to Newton's tolerance. With contact
/// every radius keeps every vertex inside the wall, and the mean clearance
/// grows with the radius.
#[test]
fn the_spheres_hold_the_ring_and_the_free_ring_balances_its_springs() {
    let out = tempfile::tempdir().unwrap();
    let code = vv_run(&[&repo_root().join(SHIPPED)], out.path());
    let r = results(out.path());
    assert_eq!(code, 0, "{r:#}");
    let c = case(&r, "sphere-contact-ring");
    assert_eq!(c["status"], "passed", "{c:#}");
    let levels = c["studies"][0]["levels"].as_array().unwrap();
    let scalar = |label: &str, name: &str| {
        let level = levels
            .iter()
            .find(|l| l["label"] == label)
            .unwrap_or_else(|| panic!("no level {label} in {c:#}"));
        level["scalars"][name].as_f64().unwrap()
    };

    let (r0, r1, n, k_sm, k_st) = (8e-3, 13.5e-3, 48.0, 10.0, 30.0);
    let sin = (std::f64::consts::PI / n).sin();
    let l0 = 2.0 * r0 * sin;
    let balance = |radius: f64| k_sm * (r1 - radius) - 2.0 * k_st * (2.0 * radius * sin - l0) * sin;
    let (mut low, mut high) = (r0, r1);
    assert!(balance(low) > 0.0 && balance(high) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (low + high);
        if balance(mid) > 0.0 {
            low = mid
        } else {
            high = mid
        }
    }
    let free = 0.5 * (low + high);
    let run = scalar("no contact", "ring_radius_mean");
    assert!((run / free - 1.0).abs() <= 1e-9, "{run} vs {free}");
    assert!(
        free > 12e-3,
        "the free ring ends inside the wall (a = 12 mm)"
    );

    let mut last = 0.0;
    for label in ["r = 1 mm", "r = 1.25 mm", "r = 1.5 mm", "r = 2 mm"] {
        assert!(scalar(label, "clearance_min") > 0.0, "{label}");
        let mean = scalar(label, "clearance_mean");
        assert!(mean > last, "{label}: {mean} after {last}");
        last = mean;
    }
}

/// A ring that would not expand, a negative sphere radius and one small
/// enough for a vertex to pass between two spheres are errors naming the
/// file and the field.
#[test]
fn bad_rings_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let radii = "sphere_radii = [\"1 mm\", \"1.25 mm\", \"1.5 mm\", \"2 mm\"]";
    let cases = [
        (
            "not-expanding",
            shipped().replace(
                "deployed_radius = \"13.5 mm\"",
                "deployed_radius = \"8 mm\"",
            ),
            "ring.deployed_radius: expected a deployed radius above the crimped one",
        ),
        (
            "negative-sphere",
            shipped().replace(radii, "sphere_radii = [\"-1 mm\", \"1.5 mm\", \"2 mm\"]"),
            "ring.sphere_radii: expected a positive",
        ),
        (
            "sphere-gap",
            shipped().replace(radii, "sphere_radii = [\"0.5 mm\", \"1.5 mm\", \"2 mm\"]"),
            "ring.sphere_radii: expected three or more increasing radii above half",
        ),
    ];
    let files: Vec<_> = cases
        .iter()
        .map(|(name, text, _)| {
            assert_ne!(text, &shipped(), "{name}: the replacement found nothing");
            let text = text.replace(
                "name = \"sphere-contact-ring\"",
                &format!("name = \"{name}\""),
            );
            write(dir.path(), &format!("{name}.toml"), &text)
        })
        .collect();
    let paths: Vec<&std::path::Path> = files.iter().map(|p| p.as_path()).collect();
    let out = dir.path().join("run");
    vv_run(&paths, &out);
    let r = results(&out);
    for (name, _, expect) in &cases {
        let c = case(&r, name);
        let message = c["error"].as_str().unwrap_or_default();
        assert_eq!(c["status"], "errored", "{name}: {c:#}");
        assert!(message.contains(expect), "{name}: {message}");
        assert!(
            message.contains(&format!("{name}.toml")),
            "{name}: {message}"
        );
    }
}
