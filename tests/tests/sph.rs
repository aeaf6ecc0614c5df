//! The SPH cases as a user runs them, on coarse levels: the Couette
//! series recomputed here independently and held against the harness's
//! reported errors and order, the hydrostatic layer's pressure and
//! stillness, the same case twice giving the same numbers, and bad SPH
//! input named by file and field without taking the other cases down.

use serde_json::Value;
use tavi_tests::{case, repo_root, results, vv_run, write};

fn shipped(name: &str) -> String {
    std::fs::read_to_string(repo_root().join(format!("cases/sph/{name}.toml"))).unwrap()
}

fn levels(c: &Value) -> &Vec<Value> {
    c["studies"][0]["levels"].as_array().unwrap()
}

fn error(level: &Value, name: &str) -> f64 {
    level["errors"][name].as_f64().unwrap()
}

/// The Couette series of ANCHORS.md, summed here to 4000 terms.
fn couette(y: f64, t: f64) -> f64 {
    let (l, nu, v0) = (1e-3, 1e-6, 1.25e-5);
    let pi = std::f64::consts::PI;
    v0 * y / l
        + (1..=4000)
            .map(|n| {
                let n = n as f64;
                2.0 * v0 * (-1f64).powi(n as i32) / (n * pi)
                    * (n * pi * y / l).sin()
                    * (-n * n * pi * pi * nu * t / (l * l)).exp()
            })
            .sum::<f64>()
}

/// The shipped Couette case on 8, 12 and 16 particles across and two
/// times, its finest-level tolerance widened from N = 32's to N = 16's
/// (0.49 % observed).
fn coarse_couette() -> String {
    shipped("couette")
        .replace("resolutions = [8, 16, 32]", "resolutions = [8, 12, 16]")
        .replace("abs_tolerance = 0.003", "abs_tolerance = 0.006")
        .replace(
            "times = [\"0.0225 s\", \"0.045 s\", \"0.1125 s\", \"0.225 s\", \"0.5 s\"]",
            "times = [\"0.0225 s\", \"0.1125 s\"]",
        )
}

/// The profiles in the Couette figure are the rows' mean u_x; recomputing
/// the series here, the largest row error over the plotted times equals
/// the level error the harness reports, the errors fall with the spacing
/// at the reported order (recomputed as the least-squares slope), and the
/// wall row moves with the wall's series value to within that error: no
/// slip.
#[test]
fn couette_profiles_match_an_independent_series() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "couette.toml", &coarse_couette());
    let out = dir.path().join("run");
    vv_run(&[&file], &out);
    let r = results(&out);
    let c = case(&r, "sph-couette");
    assert_eq!(c["status"], "passed", "{c:#}");
    let finest = levels(c).last().unwrap();
    let reported = error(finest, "profile");
    let plot = c["plots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "profiles")
        .unwrap();
    let mut worst: f64 = 0.0;
    for s in plot["series"].as_array().unwrap() {
        let label = s["label"].as_str().unwrap();
        let Some(t) = label.strip_prefix("SPH (ours), t = ") else {
            continue;
        };
        let t: f64 = t.trim_end_matches(" s").parse().unwrap();
        let x = s["x"].as_array().unwrap();
        let y = s["y"].as_array().unwrap();
        for (u, y) in x.iter().zip(y) {
            let (u, y) = (u.as_f64().unwrap(), y.as_f64().unwrap());
            worst = worst.max((u - couette(y * 1e-3, t) / 1.25e-5).abs());
        }
    }
    // The plot labels round t to 4 decimals (exact for these times).
    assert!(
        (worst / reported - 1.0).abs() < 1e-6,
        "recomputed {worst}, reported {reported}"
    );
    let h: Vec<f64> = levels(c).iter().map(|l| l["h"].as_f64().unwrap()).collect();
    let e: Vec<f64> = levels(c).iter().map(|l| error(l, "profile")).collect();
    let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = e.iter().map(|v| v.ln()).collect();
    let (mx, my) = (x.iter().sum::<f64>() / 3.0, y.iter().sum::<f64>() / 3.0);
    let slope = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (a - mx) * (b - my))
        .sum::<f64>()
        / x.iter().map(|a| (a - mx).powi(2)).sum::<f64>();
    let order = c["studies"][0]["orders"][0]["least_squares"]
        .as_f64()
        .unwrap();
    assert!((slope - order).abs() < 1e-9, "{slope} against {order}");
    // Observed 1.9 on 8, 12, 16 (the shipped case: 1.75 on 8, 16, 32).
    assert!(order > 1.4, "order {order}, errors {e:?}");
}

/// The same case twice: bit-identical profiles (cell lists sorted, no
/// order-dependent sums across threads).
#[test]
fn the_same_sph_case_twice_gives_the_same_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let text = coarse_couette().replace("resolutions = [8, 12, 16]", "resolutions = [8, 10, 12]");
    let file = write(dir.path(), "couette.toml", &text);
    let runs: Vec<Value> = ["a", "b"]
        .iter()
        .map(|name| {
            let out = dir.path().join(name);
            vv_run(&[&file], &out);
            case(&results(&out), "sph-couette")["plots"].clone()
        })
        .collect();
    assert_eq!(runs[0], runs[1]);
}

/// A layer 10 and 20 particles deep over 0.1 s: the pressure along the
/// probe within 6 % and 3 % of ρ0 g H of hydrostatic (observed 5.6 % and
/// 2.5 %, first order: the floor and the free surface), and the largest
/// speed below 2e-3 √(gH) (observed 9e-4): the wall extrapolation holds
/// the liquid up.
#[test]
fn the_hydrostatic_layer_keeps_its_pressure_and_stays_still() {
    let dir = tempfile::tempdir().unwrap();
    let text = shipped("hydrostatic")
        .replace("resolutions = [10, 20, 40]", "resolutions = [10, 20]")
        .replace("end_time = \"0.2 s\"", "end_time = \"0.1 s\"");
    let file = write(dir.path(), "hydrostatic.toml", &text);
    let out = dir.path().join("run");
    vv_run(&[&file], &out);
    let r = results(&out);
    let c = case(&r, "sph-hydrostatic");
    let l = levels(c);
    assert!(error(&l[0], "pressure") < 0.06, "{c:#}");
    assert!(error(&l[1], "pressure") < 0.03, "{c:#}");
    for level in l {
        assert!(
            level["scalars"]["speed_max"].as_f64().unwrap() < 2e-3,
            "{level:#}"
        );
    }
}

/// Bad SPH input, each named by file and field, while a good case in the
/// same run still passes.
#[test]
fn bad_sph_input_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let good = coarse_couette();
    let bad = [
        (
            "kernel",
            good.replace(
                "viscosity = \"1e-3 Pa s\"",
                "viscosity = \"1e-3 Pa s\"\nkernel = \"gaussian\"",
            ),
            "fluid.kernel",
        ),
        (
            "resolutions",
            good.replace("resolutions = [8, 12, 16]", "resolutions = [8]"),
            "channel.resolutions",
        ),
        (
            "drive",
            good.replace("wall_velocity", "body_force"),
            "channel.wall_velocity",
        ),
        (
            "viscosity",
            good.replace("viscosity = \"1e-3 Pa s\"", "viscosity = \"-1 Pa s\""),
            "fluid.viscosity",
        ),
    ];
    let mut files = vec![write(
        dir.path(),
        "good.toml",
        &good.replace("name = \"sph-couette\"", "name = \"good\""),
    )];
    for (name, text, _) in &bad {
        files.push(write(
            dir.path(),
            &format!("{name}.toml"),
            &text.replace("name = \"sph-couette\"", &format!("name = \"{name}\"")),
        ));
    }
    let out = dir.path().join("run");
    let refs: Vec<&std::path::Path> = files.iter().map(|p| p.as_path()).collect();
    vv_run(&refs, &out);
    let r = results(&out);
    assert_eq!(case(&r, "good")["status"], "passed");
    for (name, _, field) in &bad {
        let c = r["cases"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| {
                c["file"]
                    .as_str()
                    .unwrap()
                    .ends_with(&format!("{name}.toml"))
            })
            .unwrap();
        assert_eq!(c["status"], "errored", "{name}: {c:#}");
        let message = c["error"].as_str().unwrap();
        assert!(
            message.contains(field) && message.contains(&format!("{name}.toml")),
            "{name}: {message}"
        );
    }
}
