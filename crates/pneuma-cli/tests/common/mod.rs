//! Helpers for tests that run the real `pneuma` binary.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pneuma"))
}

/// The repository root (studies/, tests/data/).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh, empty folder under the system temp dir, unique per test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pneuma-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

pub fn run_ok(cmd: &mut Command) -> Output {
    let out = cmd.output().expect("run pneuma");
    assert!(
        out.status.success(),
        "pneuma failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
