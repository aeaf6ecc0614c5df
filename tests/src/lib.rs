//! Helpers shared by the integration tests in `tests/`: `vv` as a user
//! calls it, and reading what it wrote.

use serde_json::Value;
use std::path::{Path, PathBuf};

pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the repository")
        .to_path_buf()
}

pub fn vv(args: &[&str]) -> u8 {
    let mut full = vec!["vv"];
    full.extend_from_slice(args);
    tavi_vv::cli::main_with_args(full)
}

/// `vv run FILES... --out OUT --quiet`, as every run test calls it.
pub fn vv_run(files: &[&Path], out: &Path) -> u8 {
    let mut args: Vec<&str> = vec!["run"];
    args.extend(files.iter().map(|f| f.to_str().unwrap()));
    args.extend(["--out", out.to_str().unwrap(), "--quiet"]);
    vv(&args)
}

pub fn results(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("results.json")).expect("results.json written");
    serde_json::from_str(&text).expect("results.json is JSON")
}

pub fn case<'a>(results: &'a Value, name: &str) -> &'a Value {
    results["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no case {name} in {results:#}"))
}

pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}
