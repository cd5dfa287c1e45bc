//! Helpers the end-to-end tests share: run the binary, read its JSON, make scratch folders.
#![allow(dead_code)] // each test file uses its own subset

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

/// Run `barflow` with `args` from the repository root.
pub fn barflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_barflow"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run barflow")
}

/// Run `barflow`, require success, and parse its stdout as JSON.
pub fn json_of(args: &[&str]) -> Value {
    let out = barflow(args);
    assert!(out.status.success(), "barflow {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

/// A scratch folder under the target's temporary directory, created if missing and kept as it is
/// (tests running in parallel may share one).
pub fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A scratch folder emptied first, for one test's own output.
pub fn fresh_scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
