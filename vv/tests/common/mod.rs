//! What the external-code tests share: the repository root, `vv` run from
//! it, JSON files, and skipping a code that is not installed unless its
//! `VV_REQUIRE_…` variable makes that a failure (as `.ci/run` sets it).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn vv(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_vv"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("vv runs")
}

pub fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Whether a code is `installed`; if not, says so and passes, unless
/// `require` is set, which fails. `missing` says what is missing.
pub fn available(installed: bool, require: &str, missing: &str) -> bool {
    if !installed {
        assert!(
            std::env::var_os(require).is_none(),
            "{require} is set but {missing}"
        );
        eprintln!("skipped: {missing} (set {require}=1 to make this an error)");
    }
    installed
}
