//! `barflow nuclear` end to end: the budget of a run's start against its circular orbits, and
//! bad input refused.

use crate::common::{barflow, interpolate, json_of, model_s_rotation_curve, small_run};

/// At t = 0 the gas is on circular orbits of the m = 0 potential and the bar has not begun to
/// grow: each narrow ring carries L = R v_c(R), the rings are axisymmetric to the lattice's
/// noise, and the torque is zero. One snapshot later, once the bar has begun to grow, it is not.
#[test]
fn a_run_starts_on_circular_orbits_without_torque() {
    // 20000 particles: the start lattice (75 pc apart) fills a 0.1 kpc ring evenly enough that
    // its mean radius is its middle to 0.5%.
    let dir = small_run("nuclear-start", &["particles=20000", "t_end=0.05"]);
    let rings = "1,1.1,2,2.1,3,3.1";
    let v = json_of(&["nuclear", dir.to_str().unwrap(), "--rings", rings, "--json"]);
    let series = v.as_array().expect("a folder gives a list");
    assert_eq!(series.len(), 2, "{v}");
    let (curve, _) = model_s_rotation_curve();
    let start = &series[0];
    assert_eq!(start["time_gyr"], 0.0);
    // Rounding only: a radial force has no torque.
    assert!(start["torque_rate_per_gyr"].as_f64().unwrap().abs() < 1e-12, "{start}");
    for ring in start["rings"].as_array().unwrap().iter().step_by(2) {
        let (a, b) = (ring["r_in_kpc"].as_f64().unwrap(), ring["r_out_kpc"].as_f64().unwrap());
        let r = 0.5 * (a + b);
        let expect = r * interpolate(&curve, r);
        let l = ring["mean_angular_momentum"].as_f64().unwrap();
        assert!((l - expect).abs() < 0.01 * expect, "ring {a}–{b}: ⟨L⟩ = {l}, R v_c = {expect}");
        assert!(ring["m2_amplitude"].as_f64().unwrap() < 0.05, "{ring}");
    }
    let later = &series[1];
    assert!(later["torque_rate_per_gyr"].as_f64().unwrap().abs() > 1e-6, "{later}");
}

/// The bar's torque on all the gas is the rate its angular momentum changes (the gas's own
/// forces are pairwise and central, the disc and bulge axisymmetric): `nuclear`'s torque, from one
/// snapshot's positions and the bar's strength at that time, against the centred difference of
/// the log's L_z either side of it, which the simulator integrated. At 0.06 Gyr, halfway through
/// the bar's growth, a full bar from the start, a wrong sign or a wrong factor fails by far more
/// than the 2% allowed (measured 0.5%; at 0.03 Gyr, where the torque is 25 times weaker, the
/// particles' individual time steps leave 10% in L_z's change).
#[test]
fn the_bar_torque_is_the_rate_of_change_of_the_gas_angular_momentum() {
    let dir = small_run("nuclear-torque", &["particles=4000", "t_end=0.09", "output.every=0.03"]);
    let v = json_of(&["nuclear", dir.join("snapshot_0002.hdf5").to_str().unwrap(), "--rings", "0,50", "--json"]);
    assert_eq!(v["time_gyr"], 0.06, "{v}");
    assert_eq!(v["rings"][0]["particles"], 4000, "every particle inside 50 kpc: {v}");
    let torque = v["bar_torque"].as_f64().unwrap();
    let rows: Vec<(f64, f64)> =
        crate::common::log_columns(&dir, &["time_gyr", "l_z"]).into_iter().map(|r| (r[0], r[1])).collect();
    let i = rows.iter().position(|r| (r.0 - 0.06).abs() < 1e-9).expect("a log row at the snapshot");
    let dl_dt = (rows[i + 1].1 - rows[i - 1].1) / (rows[i + 1].0 - rows[i - 1].0);
    assert!(torque < 0.0, "the growing bar takes angular momentum from the gas: {torque:e}");
    assert!((torque / dl_dt - 1.0).abs() < 0.02, "bar torque {torque:e}, dL_z/dt from the log {dl_dt:e}");
}

#[test]
fn bad_rings_and_missing_snapshots_are_refused() {
    for (rings, what) in
        [("1,0.5", "must increase"), ("1", "a ring needs"), ("-1,2", "at least 0"), ("0,x", "invalid value 'x'")]
    {
        let out = barflow(&["nuclear", "tests", &format!("--rings={rings}")]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--rings {rings}: {err}");
        assert!(err.contains(what), "--rings {rings}: {err}");
    }
    let out = barflow(&["nuclear", "no/such/snapshot_0000.hdf5"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no/such/snapshot_0000.hdf5"), "{err}");
    let out = barflow(&["nuclear", "README.md"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("README.md") && err.contains("not an HDF5 file"), "{err}");
    let out = barflow(&["nuclear", "data"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no snapshot_NNNN.hdf5"), "{err}");
}
