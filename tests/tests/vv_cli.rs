//! End-to-end tests of `vv` as a user runs it: the shipped MMS case through
//! `vv run`, every kind of bad input, determinism, and `vv list`.

use serde_json::Value;
use tavi_solver::mesh::generate::unit_box;
use tavi_solver::mesh::gmsh::write_msh22;
use tavi_tests::{case, repo_root, results, vv, vv_run, write};

/// Least-squares slope of ln e against ln h, recomputed here from the
/// levels in results.json, independently of the harness's own fit.
fn slope(levels: &[Value], norm: &str) -> f64 {
    let pts: Vec<(f64, f64)> = levels
        .iter()
        .map(|l| {
            (
                l["h"].as_f64().unwrap().ln(),
                l["errors"][norm].as_f64().unwrap().ln(),
            )
        })
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// The README's main job on the shipped case: L2 order 2 ± 0.1 and H1
/// order 1 ± 0.1 (the project's criterion), a report with the table, the
/// plot, the VTU and the Parquet tables.
#[test]
fn shipped_mms_case_converges_at_the_theoretical_orders() {
    let out = tempfile::tempdir().unwrap();
    let case_file = repo_root().join("cases/verification/mms-linear-elastic.toml");
    let code = vv_run(&[&case_file], out.path());
    let r = results(out.path());
    assert_eq!(code, 0, "{r:#}");
    let c = case(&r, "mms-linear-elastic");
    assert_eq!(c["status"], "passed");
    let levels = c["studies"][0]["levels"].as_array().unwrap();
    assert!(levels.len() >= 4);
    assert_eq!(levels.last().unwrap()["elements"], 6 * 32 * 32 * 32);
    assert!(
        (slope(levels, "L2") - 2.0).abs() <= 0.1,
        "L2 order {}",
        slope(levels, "L2")
    );
    assert!(
        (slope(levels, "H1") - 1.0).abs() <= 0.1,
        "H1 order {}",
        slope(levels, "H1")
    );
    // The harness's fit agrees with the independent one.
    let fitted = c["studies"][0]["orders"].as_array().unwrap();
    let l2 = fitted.iter().find(|o| o["norm"] == "L2").unwrap();
    assert!((l2["least_squares"].as_f64().unwrap() - slope(levels, "L2")).abs() < 1e-12);
    // Every level was solved to the direct solver's accuracy.
    for level in levels {
        assert!(
            level["effort"]["relative_residual"].as_f64().unwrap() < 1e-10,
            "{level:#}"
        );
    }
    let index = std::fs::read_to_string(out.path().join("index.html")).unwrap();
    assert!(index.contains("mms-linear-elastic") && index.contains("32x32x32"));
    for artifact in [
        "fields/mms-linear-elastic-finest.vtu",
        "levels.parquet",
        "quantities.parquet",
    ] {
        assert!(out.path().join(artifact).is_file(), "{artifact} missing");
    }
    let figures: Vec<_> = std::fs::read_dir(out.path().join("figures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(
        figures
            .iter()
            .any(|p| p.extension().is_some_and(|e| e == "svg"))
    );
    assert!(
        figures
            .iter()
            .any(|p| p.extension().is_some_and(|e| e == "png"))
    );
}

/// A small MMS case (three coarse levels) used by the tests below.
fn small_case(mesh: &str) -> String {
    format!(
        r#"name = "small"
description = "three coarse levels"
kind = "linear-elastic-mms"
[mesh]
{mesh}
[material]
model = "linear-elastic"
youngs_modulus = "1 MPa"
poissons_ratio = 0.25
[manufactured]
ux = "1e-3*sin(x)*y"
uy = "1e-3*cos(y)*z^2"
uz = "1e-3*exp(x*z)"
[[boundary]]
tags = ["x0", "x1", "y0", "y1", "z0", "z1"]
condition = "dirichlet"
[[expect]]
quantity = "error.L2.finest"
reference = 0.0
source = "exact solution"
abs_tolerance = 1e-3
why = "coarse levels; only checks the pipeline"
"#
    )
}

const BOX_LEVELS: &str =
    "generator = \"box\"\nsize = [\"1 m\", \"1 m\", \"1 m\"]\ndivisions = [2, 3, 4]";

/// Each kind of bad input becomes an errored case whose message names the
/// file and the line, field or element; the good case beside them still
/// runs and passes, and the exit status says something failed.
#[test]
fn bad_inputs_are_reported_and_do_not_stop_the_others() {
    let dir = tempfile::tempdir().unwrap();
    let cases = dir.path().join("cases");
    std::fs::create_dir(&cases).unwrap();
    let good = small_case(BOX_LEVELS);
    write(&cases, "a-good.toml", &good);
    write(
        &cases,
        "unknown-key.toml",
        &good.replace(
            "poissons_ratio = 0.25",
            "poissons_ratio = 0.25\nstiffness = 3",
        ),
    );
    write(
        &cases,
        "missing-field.toml",
        &good.replace("model = \"linear-elastic\"\n", ""),
    );
    write(
        &cases,
        "wrong-unit.toml",
        &good.replace("\"1 MPa\"", "\"1 mm\""),
    );
    write(
        &cases,
        "bad-expression.toml",
        &good.replace("1e-3*cos(y)*z^2", "1e-3*cos(y*z^2"),
    );

    // Meshes: a valid one written by our Gmsh writer, then spoiled copies.
    let mesh_path = dir.path().join("cube.msh");
    write_msh22(&unit_box(2), &mesh_path).unwrap();
    let text = std::fs::read_to_string(&mesh_path).unwrap();
    let truncated: String = text.lines().take(20).collect::<Vec<_>>().join("\n");
    write(dir.path(), "truncated.msh", &truncated);
    // Swap two nodes of the first tetrahedron (element type 4) to invert it.
    let mut inverted_line = 0;
    let inverted: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, line)| {
            let f: Vec<&str> = line.split_whitespace().collect();
            if inverted_line == 0 && f.len() == 9 && f[1] == "4" {
                inverted_line = i + 1;
                format!(
                    "{} {} {} {} {} {} {} {} {}",
                    f[0], f[1], f[2], f[3], f[4], f[6], f[5], f[7], f[8]
                )
            } else {
                line.to_string()
            }
        })
        .collect();
    assert!(
        inverted_line > 0,
        "no tetrahedron line found in the written mesh"
    );
    write(dir.path(), "inverted.msh", &inverted.join("\n"));
    write(
        &cases,
        "truncated-mesh.toml",
        &small_case("files = [\"../truncated.msh\"]"),
    );
    write(
        &cases,
        "inverted-mesh.toml",
        &small_case("files = [\"../inverted.msh\"]"),
    );
    // Cases of one run need distinct names: each bad case is named after its file.
    for entry in std::fs::read_dir(&cases).unwrap() {
        let path = entry.unwrap().path();
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        if stem != "a-good" {
            let text = std::fs::read_to_string(&path).unwrap();
            std::fs::write(
                &path,
                text.replacen("name = \"small\"", &format!("name = \"{stem}\""), 1),
            )
            .unwrap();
        }
    }

    let out = dir.path().join("out");
    let code = vv_run(&[&cases], &out);
    assert_eq!(code, 1);
    let r = results(&out);
    assert_eq!(case(&r, "small")["status"], "passed", "{r:#}");
    let inverted_at = format!("inverted.msh:{inverted_line}:");
    let expect = [
        (
            "unknown-key",
            vec!["unknown-key.toml:12:", "unknown field `stiffness`"],
        ),
        (
            "missing-field",
            vec!["missing-field.toml:", "missing field `model`"],
        ),
        (
            "wrong-unit",
            vec![
                "wrong-unit.toml:10:",
                "material.youngs_modulus",
                "a length",
                "pressure",
            ],
        ),
        (
            "bad-expression",
            vec!["bad-expression.toml:14:", "manufactured.uy", "column"],
        ),
        ("truncated-mesh", vec!["truncated.msh", "ends"]),
        ("inverted-mesh", vec![inverted_at.as_str(), "inverted"]),
    ];
    for (name, needles) in expect {
        let c = case(&r, name);
        assert_eq!(c["status"], "errored", "{name}: {c:#}");
        let message = c["error"].as_str().unwrap();
        for needle in needles {
            assert!(
                message.contains(needle),
                "{name}: {needle:?} not in {message:?}"
            );
        }
    }
    assert_eq!(r["cases"].as_array().unwrap().len(), 7);
    // The report renders errored cases too.
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains("unknown field"));
}

/// Same case, same numbers: every error norm and scalar is bit-for-bit
/// identical across two runs (assembly and reductions are ordered).
#[test]
fn runs_are_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "small.toml", &small_case(BOX_LEVELS));
    let mut runs = Vec::new();
    for k in 0..2 {
        let out = dir.path().join(format!("out{k}"));
        assert_eq!(vv_run(&[&file], &out), 0);
        let r = results(&out);
        let levels = case(&r, "small")["studies"][0]["levels"].clone();
        runs.push(
            levels
                .as_array()
                .unwrap()
                .iter()
                .map(|l| (l["errors"].clone(), l["scalars"].clone()))
                .collect::<Vec<_>>(),
        );
    }
    assert_eq!(runs[0], runs[1]);
}

#[test]
fn list_shows_the_shipped_cases() {
    let cases = repo_root().join("cases");
    assert_eq!(vv(&["list", cases.to_str().unwrap()]), 0);
    assert_eq!(vv(&["list", "/nonexistent/cases"]), 2);
}

/// The validation case and the credibility file as shipped: the comparisons
/// are drawn, the known failures (EOA, mean gradient) keep the case green,
/// and the credibility assessment refuses the output-comparison level they
/// were meant to support.
#[test]
fn validation_case_and_credibility_report() {
    let out = tempfile::tempdir().unwrap();
    let root = repo_root();
    let case_file = root.join("cases/validation/sph-cohort-validation.toml");
    let credibility = root.join("credibility/post-tavi-gradient.toml");
    let code = vv(&[
        "run",
        case_file.to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
        "--quiet",
        "--credibility",
        credibility.to_str().unwrap(),
    ]);
    let r = results(out.path());
    assert_eq!(code, 0, "{r:#}");
    let c = case(&r, "sph-cohort-validation");
    assert_eq!(c["status"], "passed");
    let known: Vec<&str> = c["quantities"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|q| q["known_failure"].is_string())
        .map(|q| q["name"].as_str().unwrap())
        .collect();
    assert_eq!(known, ["noise_ratio.eoa", "noise_ratio.mean_gradient"]);
    assert_eq!(c["comparisons"].as_array().unwrap().len(), 4);
    for q in ["peak_velocity", "eoa", "mean_gradient", "peak_gradient"] {
        let png = out
            .path()
            .join(format!("figures/sph-cohort-validation-cdf-{q}.png"));
        assert!(png.is_file(), "{} missing", png.display());
    }
    let assessment = &r["credibility"][0];
    assert_eq!(assessment["model_risk"], 4);
    let factor = |name: &str| {
        assessment["factors"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["factor"] == name)
            .unwrap()
            .clone()
    };
    let output = factor("output-comparison");
    assert_eq!(
        output["achieved"], 0,
        "a known failure supports no credibility: {output:#}"
    );
    // The verification cases were not part of this run: their evidence is missing.
    assert_eq!(
        factor("numerical-code-verification")["evidence"][0]["status"],
        "missing"
    );
    let md = std::fs::read_to_string(out.path().join("report.md")).unwrap();
    assert!(md.contains("## Credibility assessment") && md.contains("Not addressed:"));
}

/// A known failure that passes fails the case (strict), so a case file
/// cannot keep excusing a problem that is gone.
#[test]
fn a_known_failure_that_passes_fails_the_case() {
    let dir = tempfile::tempdir().unwrap();
    let root = repo_root();
    let text =
        std::fs::read_to_string(root.join("cases/validation/sph-cohort-validation.toml")).unwrap();
    let source = root.join("reference/literature/sph-sapien3-cohort.toml");
    let text = text
        .replace(
            "../../reference/literature/sph-sapien3-cohort.toml",
            source.to_str().unwrap(),
        )
        .replacen(
            "why = \"A ratio above 1",
            "known_failure = \"pretend\"\nwhy = \"A ratio above 1",
            1,
        );
    let file = write(dir.path(), "strict.toml", &text);
    let out = dir.path().join("out");
    assert_eq!(vv_run(&[&file], &out), 1);
    let r = results(&out);
    assert_eq!(case(&r, "sph-cohort-validation")["status"], "failed");
}

/// `vv reproduce` as a reviewer runs it: the deployment paper's summary row
/// is reproduced from its per-patient rows and the abstract's 1.74 mm is
/// flagged; an unknown name is refused with the list of known ones.
#[test]
fn reproduce_from_the_command_line() {
    let out = tempfile::tempdir().unwrap();
    let reference = repo_root().join("reference");
    let args = |name: &'static str| {
        vec![
            "reproduce",
            name,
            "--out",
            out.path().to_str().unwrap(),
            "--reference",
            reference.to_str().unwrap(),
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()
    };
    let run = |a: Vec<String>| {
        let mut full = vec!["vv".to_string()];
        full.extend(a);
        tavi_vv::cli::main_with_args(full)
    };
    assert_eq!(run(args("deployment-table1")), 0);
    let json: Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("deployment-table1.json")).unwrap(),
    )
    .unwrap();
    let cells = json["cells"].as_array().unwrap();
    let verdict = |row: &str, column: &str| {
        cells
            .iter()
            .find(|c| c["row"] == row && c["column"] == column)
            .map(|c| c["verdict"]["kind"].clone())
            .unwrap()
    };
    assert_eq!(
        verdict("Table 1 caption", "mean of the per-patient means"),
        "reproduced"
    );
    assert_eq!(
        verdict("Abstract", "mean of the per-patient means"),
        "differs"
    );
    assert_eq!(run(args("sph-cohort")), 0);
    assert_eq!(run(args("no-such-table")), 2);
}

/// A user's own per-patient cohorts (CSV) against each other: exact ECDF
/// area metric in SI, relative error of the means, MAVM present, the CDFs
/// drawn as steps; a malformed CSV line is an errored case naming the line.
#[test]
fn user_cohorts_compare_as_ecdfs() {
    let dir = tempfile::tempdir().unwrap();
    // The comparator is the simulated sample shifted by +1 mmHg, so the
    // area metric is exactly 1 mmHg = 133.322387415 Pa.
    let rows = |values: &[f64]| {
        let mut s = String::from("patient,quantity,value,unit\n");
        for (i, v) in values.iter().enumerate() {
            s.push_str(&format!("P{i:02},mean_gradient,{v},mmHg\n"));
        }
        s
    };
    write(
        dir.path(),
        "sim.csv",
        &rows(&[10.0, 12.0, 14.0, 16.0, 18.0]),
    );
    write(
        dir.path(),
        "echo.csv",
        &rows(&[11.0, 13.0, 15.0, 17.0, 19.0]),
    );
    write(
        dir.path(),
        "broken.csv",
        "patient,quantity,value,unit\nP01,mean_gradient,abc,mmHg\n",
    );
    let case_text = |comparator: &str| {
        format!(
            r#"name = "cohort"
description = "own cohorts"
kind = "clinical-comparison"
[comparison]
simulated_cohort = "sim.csv"
comparator_cohort = "{comparator}"
quantities = ["mean_gradient"]
noise_floor_draws = 2000
[[expect]]
quantity = "area_metric.mean_gradient"
reference = 133.322387415
source = "the comparator is the simulated sample shifted by 1 mmHg"
rel_tolerance = 1e-12
why = "the two-sample area metric is an exact sum of step areas"
[[expect]]
quantity = "relative_error.mean_gradient"
reference = 0.06666666666666667
source = "|14 − 15| / 15"
rel_tolerance = 1e-12
why = "means of exactly representable values"
"#
        )
    };
    let good = write(dir.path(), "good.toml", &case_text("echo.csv"));
    let bad = write(
        dir.path(),
        "bad.toml",
        &case_text("broken.csv").replace("name = \"cohort\"", "name = \"broken\""),
    );
    let out = dir.path().join("out");
    let code = vv_run(&[&good, &bad], &out);
    assert_eq!(code, 1);
    let r = results(&out);
    let c = case(&r, "cohort");
    assert_eq!(c["status"], "passed", "{c:#}");
    let comparison = &c["comparisons"][0];
    assert_eq!(comparison["simulated"]["kind"], "ecdf");
    assert!(comparison["mavm"]["d_plus"].as_f64().unwrap() > 0.0);
    let errored = &r["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["file"].as_str().unwrap().ends_with("bad.toml"))
        .unwrap();
    assert_eq!(errored["status"], "errored");
    let message = errored["error"].as_str().unwrap();
    assert!(
        message.contains("broken.csv:2") && message.contains("abc"),
        "{message}"
    );
}

/// Two cases of one run may not share a name (their evidence and output
/// files go by it): the second is an errored case naming the first's file.
/// A constant that shadows a variable is reported at the constants table.
#[test]
fn duplicate_names_and_bad_constants_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "a.toml", &small_case(BOX_LEVELS));
    let b = write(dir.path(), "b.toml", &small_case(BOX_LEVELS));
    let bad = small_case(BOX_LEVELS)
        .replace("name = \"small\"", "name = \"constants\"")
        .replace(
            "[manufactured]\n",
            "[manufactured]\nconstants = { x = 2.0 }\n",
        );
    let c = write(dir.path(), "c.toml", &bad);
    let out = dir.path().join("out");
    let code = vv_run(&[&a, &b, &c], &out);
    assert_eq!(code, 1);
    let r = results(&out);
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases[0]["status"], "passed");
    let duplicate = cases[1]["error"].as_str().unwrap();
    assert!(
        duplicate.contains("b.toml")
            && duplicate.contains("already the name of")
            && duplicate.contains("a.toml"),
        "{duplicate}"
    );
    let constants = cases[2]["error"].as_str().unwrap();
    assert!(
        constants.contains("c.toml:13:") && constants.contains("manufactured.constants"),
        "{constants}"
    );
}
