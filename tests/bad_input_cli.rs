//! Bad input through the binary, case by case: each gives one error line naming the option or
//! file and its value, exit code 2, no panic and no hang, and destroys no existing output.

mod common;

use common::{barflow, fresh_scratch};
use std::process::Output;

/// A folder that exists but takes no files, whoever runs the tests (root included).
const UNWRITABLE: &str = "/proc/self";

/// Exit code 2, no panic, and a message holding every one of `want`.
fn assert_input_error(args: &[&str], out: &Output, want: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    for w in want {
        assert!(err.contains(w), "{args:?}: no {w:?} in {err}");
    }
}

fn expect_input_error(args: &[&str], want: &[&str]) {
    assert_input_error(args, &barflow(args), want);
}

/// An existing --out folder that takes no files: `run` and `grid` stopped with exit code 1 at
/// their first write, `figures` ran its SPH runs first and `families` traced first.
#[cfg(target_os = "linux")]
#[test]
fn an_unwritable_out_folder_is_refused_before_any_work() {
    let quick = ["--set", "particles=500", "--set", "t_end=0.02", "--set", "output.every=0.02"];
    let mut run = vec!["run", "data/runs/S-2.toml", "--out", UNWRITABLE, "--quiet"];
    run.extend_from_slice(&quick);
    expect_input_error(&run, &["--out", UNWRITABLE]);
    let mut grid = vec!["grid", "data/runs/S-2.toml", "--out", UNWRITABLE, "--cells", "16"];
    grid.extend_from_slice(&quick);
    expect_input_error(&grid, &["--out", UNWRITABLE]);
    expect_input_error(&["families", "data/models/S.toml", "--out", UNWRITABLE], &["--out", UNWRITABLE]);
    let runs = fresh_scratch("bad-input/figures-runs");
    let mut figures = vec!["figures", "--only", "2", "--runs", runs.to_str().unwrap(), "--out", UNWRITABLE];
    figures.extend_from_slice(&quick);
    expect_input_error(&figures, &["--out", UNWRITABLE]);
    assert_eq!(std::fs::read_dir(&runs).unwrap().count(), 0, "figures ran S-2 before finding --out unwritable");
}
