//! End-to-end checks of `barflow plot velocity-field` and `barflow plot slit` on a snapshot at
//! t = 0, where the answer is known: gas of Σ0 = 1 M☉/pc² on circular orbits at the model's m = 0
//! circular speed v_c(R) (the bar's non-axisymmetric part is not yet on). In the bar frame,
//! rotating at Ω_p, its velocity is (v_c(R) − Ω_p R) φ̂; nothing is compressed.

use crate::common::{barflow, barflow_ok, fresh_scratch};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A 4000-particle Model S run's first snapshot (t = 0), made once for this file's tests.
fn start_snapshot() -> &'static PathBuf {
    static SNAP: OnceLock<PathBuf> = OnceLock::new();
    SNAP.get_or_init(|| {
        crate::common::small_run("plot/start", &["particles=4000", "t_end=0.05"]).join("snapshot_0000.hdf5")
    })
}

/// v_c(R) of Model S (its m = 0 curve, interpolated), and Ω_p.
fn circular_speed() -> (impl Fn(f64) -> f64, f64) {
    let (curve, omega_p) = crate::common::model_s_rotation_curve();
    (move |r: f64| crate::common::interpolate(&curve, r), omega_p)
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn the_velocity_field_of_circular_gas_is_circular_at_vc_in_the_bar_frame() {
    let dir = fresh_scratch("plot/field");
    let (png, json) = (dir.join("vf.png"), dir.join("vf.json"));
    let snap = start_snapshot().to_str().unwrap();
    barflow_ok(&[
        "plot",
        "velocity-field",
        snap,
        "--cells",
        "24",
        "--out",
        png.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    let g = read_json(&json);
    let (v_c, omega_p) = circular_speed();
    let axis: Vec<f64> = g["axis"].as_array().unwrap().iter().map(f).collect();
    assert_eq!((axis.len(), g["sigma"].as_array().unwrap().len()), (24, 24 * 24));
    let mut checked = 0;
    for (k, (sigma, vel)) in g["sigma"].as_array().unwrap().iter().zip(g["vel"].as_array().unwrap()).enumerate() {
        let (x, y) = (axis[k % 24], axis[k / 24]);
        let r = x.hypot(y);
        if !(1.0..5.0).contains(&r) {
            continue;
        }
        let (vx, vy) = (f(&vel[0]), f(&vel[1]));
        let v_r = (vx * x + vy * y) / r;
        let v_phi = (-vx * y + vy * x) / r;
        assert!((f(sigma) - 1.0).abs() < 0.03, "Σ at ({x}, {y}) = {sigma}");
        assert!(v_r.abs() < 0.5, "v_R at ({x}, {y}) = {v_r}");
        let want = v_c(r) - omega_p * r;
        assert!((v_phi - want).abs() < 2.0, "v_φ at R = {r:.2}: {v_phi:.2}, v_c − Ω_p R = {want:.2}");
        checked += 1;
    }
    assert!(checked > 200, "{checked} cells between 1 and 5 kpc");
}

/// A slit along the major axis: v∥ is the radial velocity (≈ 0 on the axis), v⊥ the circular
/// one. `--inertial` adds exactly Ω_p x to v⊥ of each particle and changes no v∥; no particle of
/// the circular flow is compressed; a wider slit holds more particles, each within its width.
#[test]
fn a_slit_along_the_major_axis_sees_circular_orbits_in_both_frames() {
    let dir = fresh_scratch("plot/slit");
    let snap = start_snapshot().to_str().unwrap();
    let slit = |width: &str, inertial: bool| {
        let (png, json) = (dir.join(format!("s{width}{inertial}.png")), dir.join(format!("s{width}{inertial}.json")));
        let mut args = vec!["plot", "slit", snap, "--from", "1,0", "--to", "5,0", "--width", width];
        args.extend(["--out", png.to_str().unwrap(), "--json", json.to_str().unwrap()]);
        if inertial {
            args.push("--inertial");
        }
        barflow_ok(&args);
        read_json(&json)
    };
    let (bar, inertial, wide) = (slit("1", false), slit("1", true), slit("2", false));
    let (v_c, omega_p) = circular_speed();
    let (pb, pi) = (bar["particles"].as_array().unwrap(), inertial["particles"].as_array().unwrap());
    assert_eq!(pb.len(), pi.len());
    assert!(pb.len() > 40, "{} particles", pb.len());
    assert!(wide["particles"].as_array().unwrap().len() > pb.len() * 3 / 2);
    for w in wide["particles"].as_array().unwrap() {
        assert!(f(&w["offset"]).abs() <= 2.0 * f(&w["h"]));
    }
    for (b, i) in pb.iter().zip(pi) {
        let (x, y) = (1.0 + f(&b["s"]), f(&b["offset"]));
        assert!(f(&b["offset"]).abs() <= f(&b["h"]));
        assert!(!b["shocked"].as_bool().unwrap() && !i["shocked"].as_bool().unwrap());
        assert!((f(&i["v_perp"]) - f(&b["v_perp"]) - omega_p * x).abs() < 1e-9);
        assert!((f(&i["v_par"]) - f(&b["v_par"]) + omega_p * y).abs() < 1e-9);
        // Inertial circular velocity v_c(R) φ̂ at (x, y): v⊥ = v_c x/R, v∥ = −v_c y/R.
        let r = x.hypot(y);
        assert!((f(&i["v_perp"]) - v_c(r) * x / r).abs() < 0.5, "x = {x:.2}: {} vs {:.2}", i["v_perp"], v_c(r) * x / r);
        assert!((f(&i["v_par"]) + v_c(r) * y / r).abs() < 0.5);
    }
    let smoothed = bar["smoothed"].as_array().unwrap();
    assert!(smoothed.iter().all(|p| (f(&p[1]) - 1.0).abs() < 0.03), "smoothed Σ = Σ0 along the slit");
    // A slit beyond the 6 kpc disc holds no particle, and the command says so (it drew an
    // empty figure in silence); one through the gas does not.
    let empty = dir.join("empty.png");
    for (from, to, noted) in [("20,-1.5", "20,1.5", true), ("1,0", "5,0", false)] {
        let o = barflow_ok(&["plot", "slit", snap, "--from", from, "--to", to, "--out", empty.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            err.contains("note: no particle (on a grid, no cell) lies within 1 h of the slit"),
            noted,
            "{from} to {to}: {err}"
        );
    }
}

#[test]
fn bad_slits_and_grids_are_refused_before_any_work() {
    let dir = fresh_scratch("plot/bad");
    let snap = start_snapshot().to_str().unwrap();
    let png = dir.join("x.png");
    let cases: [(&[&str], &str); 7] = [
        (&["slit", snap, "--from", "1,x", "--to", "2,0"], "--from \"1,x\""),
        (&["slit", snap, "--from", "1", "--to", "2,0"], "--from \"1\""),
        (&["slit", snap, "--from", "1,0", "--to", "1,0"], "no length"),
        (&["slit", snap, "--from", "1,0", "--to", "2,inf"], "--to"),
        (&["slit", snap, "--from", "1,0", "--to", "2,0", "--width", "0"], "--width"),
        (&["velocity-field", snap, "--cells", "1"], "--cells 1"),
        (&["velocity-field", snap, "--v-ref", "-5"], "--v-ref"),
    ];
    for (args, what) in cases {
        let mut all = vec!["plot"];
        all.extend_from_slice(args);
        all.extend(["--out", png.to_str().unwrap()]);
        let out = barflow(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(what) && !err.contains("panicked"), "{args:?}: {err}");
    }
    let missing = dir.join("missing.hdf5");
    let out = barflow(&[
        "plot",
        "slit",
        missing.to_str().unwrap(),
        "--from",
        "1,0",
        "--to",
        "2,0",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.hdf5"));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "nothing written");
}

#[test]
fn an_unwritable_png_is_an_input_error_named_by_its_path() {
    if !Path::new("/proc/self").is_dir() {
        return; // needs Linux's /proc, which takes no new files
    }
    let out = barflow(&["plot", "rotation-curve", "data/models/S.toml", "--out", "/proc/barflow-p.png"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("cannot write /proc/barflow-p.png: No such file or directory"), "{err}");
    assert!(!err.contains("backend error") && !err.contains("panicked"), "{err}");
}

/// The default panel follows the model's size: Model S an eighth the size (its disc too) gets
/// a velocity-field grid an eighth of S's, the same view of the same flow.
#[test]
fn the_default_velocity_field_follows_the_models_size() {
    let set = ["particles=2000", "t_end=0.05", "model=../models/S-eighth.toml", "r_disk=0.75", "sound_speed=1.875"];
    let eighth = crate::common::small_run("plot/eighth", &set).join("snapshot_0000.hdf5");
    let dir = fresh_scratch("plot/eighth-field");
    let axis = |snap: &Path, name: &str| -> Vec<f64> {
        let (png, json) = (dir.join(format!("{name}.png")), dir.join(format!("{name}.json")));
        let args = ["plot", "velocity-field", snap.to_str().unwrap(), "--out", png.to_str().unwrap()];
        barflow_ok(&[&args[..], &["--json", json.to_str().unwrap()]].concat());
        read_json(&json)["axis"].as_array().unwrap().iter().map(f).collect()
    };
    let (s, small) = (axis(start_snapshot(), "s"), axis(&eighth, "eighth"));
    assert_eq!(s.len(), small.len());
    for (a, b) in s.iter().zip(&small) {
        assert!((a - 8.0 * b).abs() < 1e-12, "cell centre {a} kpc in S, {b} in S/8");
    }
}
