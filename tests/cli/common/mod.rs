//! Helpers the end-to-end tests share: run the binary, read its JSON, make scratch folders.
#![allow(dead_code)] // each test file uses its own subset

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Run `barflow` with `args` from the repository root.
pub fn barflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_barflow"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run barflow")
}

/// Require that a call of `barflow` succeeded, with its stderr in the failure message; the output.
#[track_caller]
pub fn succeeded(out: Output) -> Output {
    assert!(out.status.success(), "barflow failed ({}): {}", out.status, String::from_utf8_lossy(&out.stderr));
    out
}

/// Run `barflow` with `args` and require success; its output.
#[track_caller]
pub fn barflow_ok(args: &[&str]) -> Output {
    let out = barflow(args);
    assert!(out.status.success(), "barflow {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    out
}

/// Run `barflow`, require success, and parse its stdout as JSON.
#[track_caller]
pub fn json_of(args: &[&str]) -> Value {
    serde_json::from_slice(&barflow_ok(args).stdout).expect("valid JSON")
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

/// `barflow run` with `start` (a run file, or `--restart SNAPSHOT`) and `--set` overrides such
/// as `"particles=500"`, quietly into the fresh scratch folder `name`; its folder.
pub fn run_from(name: &str, start: &[&str], set: &[&str]) -> PathBuf {
    let dir = fresh_scratch(name);
    let mut args = [&["run"][..], start, &["--out", dir.to_str().unwrap(), "--quiet"]].concat();
    for s in set {
        args.extend(["--set", s]);
    }
    barflow_ok(&args);
    dir
}

/// A short S-2 run into the fresh scratch folder `name`, with `--set` overrides; its folder.
pub fn small_run(name: &str, set: &[&str]) -> PathBuf {
    run_from(name, &["data/runs/S-2.toml"], set)
}

/// Model S's m = 0 rotation curve from `barflow model --json`, (R, v_c) in 0.25 kpc steps,
/// and its pattern speed Ω_p.
pub fn model_s_rotation_curve() -> (Vec<(f64, f64)>, f64) {
    let m = json_of(&["model", "data/models/S.toml", "--json"]);
    let curve = m["rotation_curve"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["r"].as_f64().unwrap(), p["v_total"].as_f64().unwrap()))
        .collect();
    (curve, m["pattern_speed"].as_f64().unwrap())
}

/// v_c at `r`, interpolated linearly in a rotation curve (good to ~0.5 km/s at 0.25 kpc steps).
pub fn interpolate(curve: &[(f64, f64)], r: f64) -> f64 {
    let k = curve.windows(2).position(|w| w[0].0 <= r && r <= w[1].0).expect("R inside the curve");
    let ((r0, v0), (r1, v1)) = (curve[k], curve[k + 1]);
    v0 + (v1 - v0) * (r - r0) / (r1 - r0)
}

/// Run `barflow` and kill it after `limit`: `None` if it was still running then.
pub fn barflow_within(args: &[&str], limit: Duration) -> Option<Output> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_barflow"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run barflow");
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if child.try_wait().expect("wait for barflow").is_some() {
            return Some(child.wait_with_output().expect("barflow's output"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

/// Columns `names` of the run log `dir/log.csv`, one Vec per row, read as numbers.
pub fn log_columns(dir: &std::path::Path, names: &[&str]) -> Vec<Vec<f64>> {
    let log = std::fs::read_to_string(dir.join("log.csv")).unwrap();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = names
        .iter()
        .map(|n| header.iter().position(|c| c == n).unwrap_or_else(|| panic!("no log column {n}")))
        .collect();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            cols.iter().map(|&c| f[c].parse().unwrap()).collect()
        })
        .collect()
}
