//! The `[external]` comparison as a user meets it: the shipped Lamé case
//! agrees with the committed FEniCSx outputs to rounding, and outputs that
//! do not belong to the case's meshes are refused with the file and line.

use flate2::Compression;
use flate2::read::GzDecoder;
use flate2::write::GzEncoder;
use std::io::{Read, Write};
use std::path::Path;
use tavi_tests::{case, repo_root, results, vv_run, write};

/// The Lamé case on its two coarsest levels (tests/data/lame-small.toml),
/// against `outputs`.
fn lame_case(outputs: &Path) -> String {
    let script = repo_root().join("reference/fenicsx/lame_cylinder.py");
    std::fs::read_to_string(repo_root().join("tests/data/lame-small.toml"))
        .unwrap()
        .replace("@OUTPUTS@", outputs.to_str().unwrap())
        .replace("@SCRIPT@", script.to_str().unwrap())
}

fn read_gz(path: &Path) -> String {
    let mut text = String::new();
    GzDecoder::new(std::fs::File::open(path).unwrap())
        .read_to_string(&mut text)
        .unwrap();
    text
}

fn write_gz(path: &Path, text: &str) {
    let mut e = GzEncoder::new(std::fs::File::create(path).unwrap(), Compression::fast());
    e.write_all(text.as_bytes()).unwrap();
    e.finish().unwrap();
}

/// The error message of the errored case of the run in `out`.
fn error_of(out: &Path) -> String {
    let r = results(out);
    case(&r, "lame-small")["error"]
        .as_str()
        .unwrap_or_else(|| panic!("not errored: {r:#}"))
        .to_string()
}

/// A copy of the committed Lamé outputs, to tamper with.
fn copy_outputs(to: &Path) {
    let from = repo_root().join("reference/fenicsx/lame-cylinder");
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(&from).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() {
            std::fs::copy(&path, to.join(path.file_name().unwrap())).unwrap();
        }
    }
}

#[test]
fn committed_outputs_agree_to_rounding() {
    let dir = tempfile::tempdir().unwrap();
    let outputs = repo_root().join("reference/fenicsx/lame-cylinder");
    let file = write(dir.path(), "lame.toml", &lame_case(&outputs));
    let out = dir.path().join("out");
    assert_eq!(vv_run(&[&file], &out), 0, "{:#}", results(&out));
    let r = results(&out);
    let external = &case(&r, "lame-small")["external"];
    assert_eq!(external["code"], "FEniCSx");
    assert_eq!(external["versions"]["dolfinx"], "0.5.2");
    let levels = external["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 2);
    for level in levels {
        // Same system, both factorised directly: rounding only, while the
        // discretisation error is ten orders larger.
        assert!(level["rel_l2"].as_f64().unwrap() < 1e-12, "{level:#}");
        assert!(level["exact_rel_l2"].as_f64().unwrap() > 1e-3, "{level:#}");
        let hoop = level["scalars"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["name"] == "inner_hoop_stress")
            .unwrap();
        assert!(hoop["rel_diff"].as_f64().unwrap() < 1e-12, "{hoop:#}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Agreement with FEniCSx"), "{report}");
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains("Agreement with FEniCSx"));
}

#[test]
fn outputs_of_another_mesh_are_refused_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let outputs = dir.path().join("outputs");
    copy_outputs(&outputs);
    // Move one node of the coarsest level by a metre.
    let gz = outputs.join("displacement-32x4x2.csv.gz");
    let text = read_gz(&gz);
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut fields: Vec<String> = lines[5].split(',').map(String::from).collect();
    fields[0] = format!("{}", fields[0].parse::<f64>().unwrap() + 1.0);
    lines[5] = fields.join(",");
    write_gz(&gz, &(lines.join("\n") + "\n"));
    let file = write(dir.path(), "lame.toml", &lame_case(&outputs));
    let out = dir.path().join("out");
    assert_eq!(vv_run(&[&file], &out), 1);
    let r = results(&out);
    let c = case(&r, "lame-small");
    assert_eq!(c["status"], "errored");
    let error = c["error"].as_str().unwrap();
    assert!(
        error.contains("displacement-32x4x2.csv.gz:6:") && error.contains("not a node of our mesh"),
        "{error}"
    );

    // A level the outputs do not have is listed, not compared; outputs
    // sharing no level with the case are an error.
    copy_outputs(&outputs);
    let case_text = lame_case(&outputs).replace("[48, 6, 3]", "[40, 5, 3]");
    let file = write(dir.path(), "lame.toml", &case_text);
    assert_eq!(vv_run(&[&file], &out), 0);
    let r = results(&out);
    let external = &case(&r, "lame-small")["external"];
    assert_eq!(external["levels"].as_array().unwrap().len(), 1);
    assert_eq!(external["not_in_outputs"][0], "40x5x3");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Not compared (no FEniCSx output): 40x5x3"));
    let case_text = lame_case(&outputs).replace("[[32, 4, 2], [48, 6, 3]]", "[[40, 5, 3]]");
    let file = write(dir.path(), "lame.toml", &case_text);
    assert_eq!(vv_run(&[&file], &out), 1);
    let error = error_of(&out);
    assert!(
        error.contains("results.json") && error.contains("none of the case's levels (40x5x3)"),
        "{error}"
    );

    // No outputs at all.
    let case_text = lame_case(&dir.path().join("nowhere"));
    let file = write(dir.path(), "lame.toml", &case_text);
    assert_eq!(vv_run(&[&file], &out), 1);
    let error = error_of(&out);
    assert!(
        error.contains("nowhere/results.json") && error.contains("regenerate"),
        "{error}"
    );
}
