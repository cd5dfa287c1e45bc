//! End-to-end checks of `barflow critical`: the bisection keeps an off-axis run below the bracket
//! and an on-axis one above it, a model without an ILR has nothing to bracket, and bad options
//! are refused with exit code 2 before any run.

use crate::common::{barflow, barflow_ok, fresh_scratch, json_of};
use serde_json::Value;

/// Small, fast steps: 8000 particles to 0.4 Gyr (past the bar's full strength plus one period).
const SMALL: [&str; 4] = ["--set", "particles=8000", "--set", "t_end=0.4"];

fn critical(model: &str, out: &str, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = ["critical", model, "--out", out].iter().map(|s| s.to_string()).collect();
    args.extend(SMALL.iter().chain(extra).map(|s| s.to_string()));
    args
}

fn steps(v: &Value) -> Vec<(f64, bool)> {
    v["steps"].as_array().unwrap().iter().map(|s| (s["sound_speed"].as_f64().unwrap(), s["off_axis"] == true)).collect()
}

/// Model A in the standard run (ζ = 1.2, no recycling: not A-1's ζ = 1.8 nor A-3's recycling)
/// between A-1's 10 km/s and 30 km/s: off-axis at 10, on-axis at 30 and at the midpoint 20 km/s
/// (A-3's c_s), so the bracket [10, 20] lies below Model S's 20–25 km/s (Section 4.4: the
/// stronger bar has the lower critical sound speed). (These small
/// runs say nothing sharper: at 15 km/s, 8000 particles and 0.4 Gyr the evidence is split, x2
/// 0.87 against a round central disc and a shock near the axis.)
#[test]
fn bisection_keeps_off_axis_below_and_on_axis_above() {
    let out = fresh_scratch("critical/A");
    let args =
        critical("data/models/A.toml", out.to_str().unwrap(), &["--lo", "10", "--hi", "30", "--tol", "10", "--json"]);
    let v = json_of(&args.iter().map(String::as_str).collect::<Vec<_>>());
    let s = steps(&v);
    assert_eq!(s.len(), 3, "two ends and one bisection step for tol = half the range: {v}");
    assert!(v["grid"].is_null(), "SPH steps: {v}");
    assert_eq!(s[0], (10.0, true), "A at 10 km/s (A-1's c_s) is off-axis: {v}");
    assert_eq!(s[1], (30.0, false), "A at 30 km/s is on-axis: {v}");
    assert_eq!(s[2], (20.0, false), "A at 20 km/s (A-3's c_s) is on-axis: {v}");
    let c = v["critical_sound_speed"].as_f64().unwrap();
    let [lo, hi] = [v["bracket"][0].as_f64().unwrap(), v["bracket"][1].as_f64().unwrap()];
    // [10, 20]: at or below Model S's transition (the paper's 20–25 km/s, Fig. 5).
    assert_eq!([lo, hi], [10.0, 20.0], "{v}");
    // The power n is read across the final bracket, from the x2 shares of its two ends' runs
    // (not of --lo and --hi): n = ln(f(10) / f(20)) / ln 2, each share floored at 0.01.
    let x2 = |k: usize| v["steps"][k]["x2_mass_fraction"].as_f64().unwrap().max(0.01);
    let n = v["x2_power"].as_f64().unwrap();
    assert!((n - (x2(0) / x2(2)).ln() / 2f64.ln()).abs() < 1e-9, "n = {n}: {v}");
    // Narrowed with --reuse: the finished steps are classified from their folders, as the
    // runs themselves reported them, untouched; only the new midpoint runs.
    let last_snapshot = |cs: f64| out.join(format!("cs{cs:.3}")).join("snapshot_0008.hdf5");
    let stamp = |cs: f64| std::fs::metadata(last_snapshot(cs)).unwrap().modified().unwrap();
    let before: Vec<_> = s.iter().map(|(cs, _)| stamp(*cs)).collect();
    let narrow = critical(
        "data/models/A.toml",
        out.to_str().unwrap(),
        &["--lo", "10", "--hi", "30", "--tol", "5", "--reuse", "--json"],
    );
    let w = json_of(&narrow.iter().map(String::as_str).collect::<Vec<_>>());
    let (old, new) = (v["steps"].as_array().unwrap(), w["steps"].as_array().unwrap());
    assert_eq!(new.len(), 4, "one more midpoint for half the tolerance: {w}");
    assert_eq!(new[..3], old[..], "reused steps report as their runs did");
    for ((cs, _), t) in s.iter().zip(&before) {
        assert_eq!(stamp(*cs), *t, "the run at {cs} km/s was run again");
    }
    let [lo2, hi2] = [w["bracket"][0].as_f64().unwrap(), w["bracket"][1].as_f64().unwrap()];
    assert!(lo <= lo2 && hi2 <= hi && hi2 - lo2 <= 5.0, "the narrower bracket lies in the first: {w}");
    // The first bisection again, every step reused: its table reports the same bracket.
    let again: Vec<&str> = args[..args.len() - 1].iter().map(String::as_str).chain(["--reuse"]).collect();
    let line = String::from_utf8_lossy(&barflow_ok(&again).stdout).to_string();
    assert!(line.contains(&format!("c_s,crit = {c:.2} km/s, bracket [{lo:.2}, {hi:.2}]")), "{line}");
    // Beside it, what the paper reports for Model A (Section 4.2), as data/reference has it.
    let grid = |f: &str| barflow::reference::number("section_4", "cs_critical_A_grid", f);
    assert!(
        line.contains(&format!(
            "Athanassoula's grid code switches sharply at {} ± {} km/s",
            grid("value"),
            grid("tol")
        )),
        "{line}"
    );
    assert_eq!(w["paper"], v["paper"]);
    assert!(v["paper"].as_str().unwrap().contains("Athanassoula"), "{v}");
    // A bracket whose top is unsettled, not on-axis, says so: on-axis at 20 km/s, none; the
    // narrower bisection's top (15 km/s, split in these small runs) has one exactly when its
    // step is unsettled.
    assert!(!line.contains("note:"), "{line}");
    let narrow_text: Vec<&str> = narrow[..narrow.len() - 1].iter().map(String::as_str).collect();
    let text = String::from_utf8_lossy(&barflow_ok(&narrow_text).stdout).to_string();
    let top = new.iter().find(|s| s["sound_speed"].as_f64() == Some(hi2)).unwrap();
    let unsettled = top["report"]["mode"] == "unsettled";
    assert!(unsettled, "the note's case needs the 15 km/s step unsettled, as measured: {top}");
    let note = format!(
        "note: at {hi2:.2} km/s the flow is unsettled ({}",
        top["report"]["unsettled_because"].as_str().unwrap_or("")
    );
    assert_eq!(text.contains(&note), unsettled, "{text}\n{top}");
}

/// Without an ILR there are no x2 orbits and no off-axis flow to find: both ends are on-axis,
/// there is no critical sound speed, and the message says what each end gave.
#[test]
fn no_ilr_no_transition() {
    let out = fresh_scratch("critical/no-ilr");
    let args = critical("data/models/A-no-ILR.toml", out.to_str().unwrap(), &["--tol", "20", "--json"]);
    let v = json_of(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(v["critical_sound_speed"].is_null(), "{v}");
    assert_eq!(steps(&v), [(10.0, false), (30.0, false)], "{v}");
    // The table from the same two runs, reused.
    let text: Vec<&str> = args[..args.len() - 1].iter().map(String::as_str).chain(["--reuse"]).collect();
    let text = barflow(&text);
    let line = String::from_utf8_lossy(&text.stdout);
    assert!(line.contains("no transition bracketed in [10, 30] km/s: on-axis at 10 and on-axis at 30 km/s"), "{line}");
}

/// `--base RUNFILE` runs every step with that run file's keys, the model and c_s set by
/// `critical`: with A-1's run file (ζ = 1.8, not the standard run's 1.2) under Model S, each
/// step reports A-1's ζ, Model S and its own c_s. (Short steps: both ends are unsettled.)
#[test]
fn the_steps_run_with_the_base_run_files_keys() {
    let out = fresh_scratch("critical/base");
    let args = [
        "critical",
        "data/models/S.toml",
        "--base",
        "data/runs/A-1.toml",
        "--out",
        out.to_str().unwrap(),
        "--tol",
        "20",
        "--set",
        "particles=2000",
        "--set",
        "t_end=0.05",
        "--json",
    ];
    let v = json_of(&args);
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 2, "{v}");
    for (s, cs) in steps.iter().zip([10.0, 30.0]) {
        assert_eq!(s["report"]["zeta"], 1.8, "{s}");
        assert_eq!(s["report"]["model"], "S", "{s}");
        assert_eq!(s["report"]["sound_speed"], cs, "{s}");
        assert_eq!(s["report"]["particles"], 2000, "{s}");
    }
}

/// Bad options: exit 2, the option and its value named, and no run started.
#[test]
fn bad_options_are_refused_before_any_run() {
    let out = fresh_scratch("critical/bad");
    let dir = out.join("runs");
    let d = dir.to_str().unwrap();
    for (extra, named) in [
        (vec!["--tol", "0.001"], "--tol 0.001"),
        (vec!["--lo", "30", "--hi", "10"], "--lo 30 --hi 10"),
        (vec!["--lo", "1e9"], "--lo 1e9 --hi 30"),
        (vec!["--set", "sound_speed=20"], "--set sound_speed=20"),
        (vec!["--set", "model=S.toml"], "--set model=S.toml"),
        (vec!["--base", "data/runs"], "--base data/runs: cannot read run file: not a regular file"),
        // Too few particles for eq. (12)'s N0: refused before the first step (it was at it).
        (
            vec!["--set", "particles=10"],
            "(with --set): key `particles` = 10: must be more than eq. (12)'s neighbour number",
        ),
    ] {
        let mut args = vec!["critical", "data/models/A.toml", "--out", d];
        args.extend(&extra);
        let res = barflow(&args);
        let err = String::from_utf8_lossy(&res.stderr);
        assert_eq!(res.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(named), "{extra:?} names itself: {err}");
        assert!(!dir.exists(), "{extra:?}: nothing written");
    }
    let res = barflow(&["critical", "data/models/no-such-model.toml", "--out", d]);
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(2), "{err}");
    assert!(err.contains("data/models/no-such-model.toml"), "{err}");
    // A model without a bar (or a round one) has no transition: refused before any run (its two
    // ends ran, both unsettled).
    let text = std::fs::read_to_string("data/models/S.toml").unwrap();
    let round = out.join("S-round.toml");
    std::fs::write(&round, text.replace("b = 2.0 ", "b = 5.0 ")).unwrap();
    let res = barflow(&["critical", round.to_str().unwrap(), "--out", d]);
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(2), "{err}");
    assert!(err.contains("the bar is round (b = a = 5 kpc") && err.contains("no critical sound speed"), "{err}");
    assert!(!dir.exists(), "a model without a bar: nothing written");
}
