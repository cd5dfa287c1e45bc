//! Properties of whole runs: the time-step conditions, restarts, imposed point symmetry, thread
//! counts, the central sink, the neighbour number, h_min and conservation by the hydro forces.

use super::{config, model};
use crate::config::RunConfig;
use crate::run::Simulation;
use crate::snapshot::Snapshot;
use orbits::units::GYR_PER_TIME_UNIT;

fn short_barred_config() -> RunConfig {
    config(&["particles=2000", "t_end=0.04", "output.every=0.02", "tau_on=0.01", "sound_speed=15"])
}

#[test]
fn every_gas_step_obeys_its_three_time_step_conditions() {
    // At a sync point every particle has just chosen its step: it may not exceed the Courant
    // condition C h / (c_s + 1.2 (α c_s + β max_j |μ_ij|)) (Monaghan 1992, μ of eq. 15), the
    // acceleration condition f_a √(h/|a|) or the orbital one f_o/Ω, Ω² = |a_ext|/R, and block
    // steps are the largest power of two below the smallest, so mostly within a factor 2 of
    // it. With the default factors the orbital condition binds almost everywhere in so small
    // a run; relaxed, at 30 km/s, the Courant condition does, and with f_a = 0.03 the
    // acceleration condition.
    let base = ["particles=2000", "t_end=0.04", "output.every=0.02", "tau_on=0.01"];
    for (extra, binding) in [
        (["sound_speed=15", "orbit_factor=0.05", "accel_factor=0.3"], 2),
        (["sound_speed=30", "orbit_factor=0.5", "accel_factor=3"], 0),
        (["sound_speed=15", "orbit_factor=0.5", "accel_factor=0.03"], 1),
    ] {
        let mut sim = Simulation::with_model(config(&[&base[..], &extra[..]].concat()), model("S")).unwrap();
        sim.advance_to(0.02).unwrap();
        let c = sim.config.clone();
        let tick = crate::timestep::TimeLine::new(c.output.every, c.dt_max).tick;
        let (a, b, cs) = (c.viscosity.alpha, c.viscosity.beta, c.sound_speed);
        let frame = sim.external().frame(sim.time_gyr() / GYR_PER_TIME_UNIT);
        let p = sim.particles();
        let (mut near, mut bound_by) = (0, [0; 3]);
        for i in 0..p.len() {
            let step = (p.t_end[i] - p.t_begin[i]) as f64 * tick;
            let ext = sim.external().accel(&frame, p.pos[i]);
            let omega = (ext[0].hypot(ext[1]) / p.pos[i][0].hypot(p.pos[i][1])).sqrt();
            let limits = [
                c.courant * p.h[i] / (cs + 1.2 * (a * cs + b * p.mu_max[i])),
                c.accel_factor * (p.h[i] / p.acc[i][0].hypot(p.acc[i][1])).sqrt(),
                c.orbit_factor / omega,
            ];
            let (k, &dt) = limits.iter().enumerate().min_by(|x, y| x.1.total_cmp(y.1)).unwrap();
            assert!(step <= dt * (1.0 + 1e-12), "{extra:?}, particle {i}: step {step:e} above {limits:?}");
            if step > 0.5 * dt {
                near += 1;
            }
            bound_by[k] += 1;
        }
        eprintln!(
            "{extra:?}: {near} of {} steps within a factor 2 of the smallest condition; it is the Courant, acceleration, orbital one for {bound_by:?}",
            p.len()
        );
        assert!(near > p.len() / 2 && bound_by[binding] > p.len() / 2, "{extra:?}: {near}, {bound_by:?}");
    }
}

#[test]
fn a_restart_cannot_switch_bar_growth_or_tau_on_while_the_bar_grows() {
    // τ_on = 0.01 Gyr: at t = 0 the ramp is still to come, at 0.02 Gyr it is over and the
    // two growth modes give the same potential.
    let mut sim = Simulation::with_model(short_barred_config(), model("S")).unwrap();
    let young = sim.snapshot();
    let err = Simulation::from_snapshot(&young, &["bar_growth=whole".into()]).err().expect("refused");
    assert!(err.to_string().contains("bar_growth"), "{err}");
    // Nor how long it grows: the amplitude A(t) would jump at the restart.
    let err = Simulation::from_snapshot(&young, &["tau_on=0.005".into()]).err().expect("refused");
    assert!(err.to_string().contains("tau_on"), "{err}");
    let hotter = Simulation::from_snapshot(&young, &["sound_speed=20".into()]).unwrap();
    assert_eq!(hotter.config.sound_speed, 20.0);
    sim.advance_to(0.02).unwrap();
    let mut whole = Simulation::from_snapshot(&sim.snapshot(), &["bar_growth=whole".into()]).unwrap();
    assert_eq!(whole.config.bar_growth, crate::config::BarGrowth::Whole);
    // A grown bar cannot be made to grow again (a τ_on past t: A(t) would fall from 1), but
    // a τ_on that also ended before t changes nothing and is taken.
    let grown = sim.snapshot();
    let err = Simulation::from_snapshot(&grown, &["tau_on=0.05".into()]).err().expect("refused");
    assert!(err.to_string().contains("tau_on"), "{err}");
    assert!(Simulation::from_snapshot(&grown, &["tau_on=0.015".into()]).is_ok());
    // Past τ_on both modes apply the full model's force (ramp A = 1: the bar whole, no m = 0
    // table), so the run with the switched mode goes on exactly as the uninterrupted one.
    sim.advance_to(0.04).unwrap();
    whole.advance_to(0.04).unwrap();
    let (a, b) = (sim.snapshot(), whole.snapshot());
    assert_eq!((a.time_gyr, a.pos.len()), (b.time_gyr, b.pos.len()));
    assert!(a.pos == b.pos && a.vel == b.vel, "the switched growth mode changed the evolution after τ_on");
}

#[test]
fn restart_equals_uninterrupted_run_bitwise() {
    let m = model("S");
    let mut a = Simulation::with_model(short_barred_config(), m.clone()).unwrap();
    a.advance_to(0.02).unwrap();
    let mid = a.snapshot();
    a.advance_to(0.04).unwrap();
    let end_a = a.snapshot();
    // Through the HDF5 file, as the command line does.
    let dir = std::env::temp_dir().join(format!("sim-restart-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mid.hdf5");
    crate::snapshot::write_snapshot(&path, &mid).unwrap();
    let back = crate::snapshot::read_snapshot(&path).unwrap();
    let mut b = Simulation::from_snapshot(&back, &[]).unwrap();
    b.advance_to(0.04).unwrap();
    let end_b = b.snapshot();
    std::fs::remove_dir_all(&dir).ok();
    assert!(end_a.pos.len() == 2000 && end_a.time_gyr == end_b.time_gyr);
    assert_eq!(end_a.pos, end_b.pos);
    assert_eq!(end_a.vel, end_b.vel);
    assert_eq!(end_a.extra, end_b.extra);
    assert_eq!(end_a, end_b);
    // A restart with a changed parameter runs and takes it.
    let c = Simulation::from_snapshot(&back, &["sound_speed=10".into()]).unwrap();
    assert_eq!(c.config.sound_speed, 10.0);
}

#[test]
fn imposed_point_symmetry_equals_integrating_every_particle() {
    // Section 2.2 imposes point symmetry: only half the particles are integrated, each
    // partner sitting at −r, −v. From a point-symmetric start, integrating all particles
    // (point_symmetry = false) must give the same flow, each particle where its half-run
    // twin is. The two runs sum neighbours in different orders, so they agree to rounding
    // (3e-14 kpc after 0.02 Gyr), not bitwise; a partner placed, moved or weighted wrongly
    // (in the density, the forces or the time steps) shows far above that: a partner's Σ
    // off by 1e-6 of itself fails.
    let m = model("S");
    let cfg = short_barred_config();
    let start = Simulation::with_model(cfg.clone(), m.clone()).unwrap();
    let p = start.particles();
    let n = p.len();
    let mirrored =
        |v: &[[f64; 2]]| v.iter().chain(v).enumerate().map(|(i, x)| if i < n { *x } else { [-x[0], -x[1]] }).collect();
    let mut sym = Simulation::with_state(cfg.clone(), m.clone(), p.pos.clone(), p.vel.clone(), p.mass.clone()).unwrap();
    let full_cfg = RunConfig { point_symmetry: false, ..cfg };
    let mass = p.mass.iter().chain(&p.mass).copied().collect();
    let mut full = Simulation::with_state(full_cfg, m, mirrored(&p.pos), mirrored(&p.vel), mass).unwrap();
    sym.advance_to(0.02).unwrap();
    full.advance_to(0.02).unwrap();
    let (a, b) = (sym.snapshot(), full.snapshot());
    assert_eq!(a.ids.len(), 2 * n);
    assert_eq!(a.ids, b.ids, "partners have ids i + n in both runs");
    let moved =
        a.pos.iter().zip(&start.snapshot().pos).map(|(x, y)| (x[0] - y[0]).hypot(x[1] - y[1])).fold(0.0, f64::max);
    let worst = a.pos.iter().zip(&b.pos).map(|(x, y)| (x[0] - y[0]).hypot(x[1] - y[1])).fold(0.0, f64::max);
    assert!(moved > 0.1, "the flow moved the gas (at most {moved} kpc)");
    assert!(worst < 1e-10, "a particle differs by {worst:e} kpc between the imposed and the integrated symmetry");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let m = model("S");
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut s = Simulation::with_model(short_barred_config(), m.clone()).unwrap();
            s.advance_to(0.04).unwrap();
            s.snapshot()
        })
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one, two);
}

#[test]
fn a_non_finite_state_stops_the_run_naming_particle_time_and_quantity() {
    let m = model("S");
    let dir = std::env::temp_dir().join(format!("sim-nan-{}", std::process::id()));
    let mut sim = Simulation::with_model(short_barred_config(), m.clone()).unwrap();
    sim.advance_to(0.02).unwrap();
    sim.particles_mut().vel[41][1] = f64::NAN;
    let e = sim.run(&dir, &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("particle 42") && e.contains("velocity") && e.contains("0.02"), "{e}");
    // Nothing with the bad state was written.
    assert!(!dir.join("snapshot_0001.hdf5").exists() && !dir.join("snapshot_0002.hdf5").exists());
    // A good run into the same folder, then a failure: the good snapshots stand.
    let mut good = Simulation::with_model(short_barred_config(), m).unwrap();
    good.run(&dir, &mut |_| {}).unwrap();
    let before = std::fs::read(dir.join("snapshot_0002.hdf5")).unwrap();
    assert!(sim.run(&dir, &mut |_| {}).is_err());
    assert_eq!(std::fs::read(dir.join("snapshot_0002.hdf5")).unwrap(), before);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_central_sink_takes_the_gas_inside_its_radius_and_counts_it() {
    let m = model("S");
    let mut cfg = short_barred_config();
    cfg.sink_radius = 0.5;
    let mut sim = Simulation::with_model(cfg, m).unwrap();
    let s0 = sim.snapshot();
    let inside: f64 = s0.pos.iter().zip(&s0.mass).filter(|(p, _)| p[0].hypot(p[1]) < 0.5).map(|(_, m)| m).sum();
    assert!(inside > 0.0);
    sim.advance_to(0.002).unwrap();
    let s1 = sim.snapshot();
    // No gas is left inside the sink. The sink acts at the last full sync point before
    // 0.002 Gyr; since then the gas, on circular orbits (the bar at 10% of its strength),
    // moved radially by far less than 1 pc.
    let r_min = s1.pos.iter().map(|p| p[0].hypot(p[1])).fold(f64::INFINITY, f64::min);
    assert!(r_min >= 0.5 - 1e-3, "a particle at R = {r_min} kpc is left inside the 0.5 kpc sink");
    // Circular orbits: exactly the initial inner particles went (they stay inside 0.5 kpc),
    // by their IDs, and their mass is what the sink counts.
    let ids_out: Vec<u64> =
        s0.ids.iter().zip(&s0.pos).filter(|(_, p)| p[0].hypot(p[1]) >= 0.5).map(|(&id, _)| id).collect();
    let mut left = s1.ids.clone();
    left.sort_unstable();
    let mut want = ids_out.clone();
    want.sort_unstable();
    assert_eq!(left, want, "the particles left are those that started outside the sink");
    assert!((sim.sink_mass() - inside).abs() < 1e-9 * inside, "{} vs {inside}", sim.sink_mass());
    let total = |s: &Snapshot| s.mass.iter().sum::<f64>();
    assert!((total(&s0) - total(&s1) - inside).abs() < 1e-6 * total(&s0));
}

#[test]
fn the_neighbour_number_stays_near_n0_in_a_barred_flow() {
    // eq. (12) aims at N_i ≈ N0 = 4πζ² everywhere and at all times, in the bar's shocks too:
    // after the bar has grown and the gas has piled up in its shocks (the densest tenth at
    // about 2 Σ0), the median count and the median over the densest tenth of the gas both lie within two of
    // N0, for ζ = 1.2 and 1.8 (a count that did not follow ζ² would miss the second by 2.25×).
    let m = model("S");
    for zeta in [1.2, 1.8] {
        let mut cfg = short_barred_config();
        cfg.zeta = zeta;
        let mut sim = Simulation::with_model(cfg, m.clone()).unwrap();
        sim.advance_to(0.04).unwrap();
        let p = sim.particles();
        let n0 = crate::hydro::n0(zeta);
        let median = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let all = median(p.n_ngb.iter().map(|&n| f64::from(n)).collect());
        let mut by_density: Vec<usize> = (0..p.len()).collect();
        by_density.sort_by(|&a, &b| p.sigma[b].total_cmp(&p.sigma[a]));
        let densest = median(by_density[..p.len() / 10].iter().map(|&i| f64::from(p.n_ngb[i])).collect());
        let compressed = median(by_density[..p.len() / 10].iter().map(|&i| p.sigma[i]).collect());
        // Σ0 = 1 M☉/pc² = 1e6 M☉/kpc²; measured 2.0 and 1.9 Σ0.
        assert!(compressed > 1.5e6, "the bar has compressed the densest tenth to only Σ = {compressed:.3e}");
        // Within two of N0 (the counts are whole numbers; measured: 18 and 41, both ways).
        assert!((all - n0).abs() <= 2.0, "ζ = {zeta}: median N {all} against N0 = {n0:.1}");
        assert!((densest - n0).abs() <= 2.0, "ζ = {zeta}: densest tenth's median N {densest} against N0 = {n0:.1}");
    }
}

#[test]
fn no_smoothing_length_falls_below_h_min() {
    // Without a floor the gas compressing in the bar's first 0.04 Gyr gets h below the
    // median; with h_min at the median every h stays at or above it, at the start and later,
    // while the rest of the gas keeps its own (larger) h.
    let m = model("S");
    let mut free = Simulation::with_model(short_barred_config(), m.clone()).unwrap();
    free.advance_to(0.04).unwrap();
    let mut h = free.snapshot().h;
    h.sort_by(f64::total_cmp);
    let (median, smallest) = (h[h.len() / 2], h[0]);
    assert!(smallest < 0.9 * median, "the floor must bind: smallest h {smallest}, median {median}");
    let mut cfg = short_barred_config();
    cfg.h_min = median;
    let mut floored = Simulation::with_model(cfg, m).unwrap();
    assert!(floored.snapshot().h.iter().all(|&x| x >= median));
    floored.advance_to(0.04).unwrap();
    let h = floored.snapshot().h;
    assert!(h.iter().all(|&x| x >= median), "smallest {}", h.iter().cloned().fold(f64::INFINITY, f64::min));
    assert!(h.iter().any(|&x| x > 1.1 * median), "h above the floor is the particle's own");
}

#[test]
fn momentum_and_angular_momentum_change_from_hydro_forces_is_zero_without_point_symmetry() {
    // A barred run without point symmetry: the hydrodynamic part of the accelerations at a
    // full sync point sums to zero momentum change (pair antisymmetry of eq. 13) and zero
    // torque about the centre (each pair's force lies along r_ij, pressure and viscosity
    // alike), so the gas can change its angular momentum only through the bar.
    let m = model("S");
    let cfg = config(&[
        "particles=1500",
        "point_symmetry=false",
        "t_end=0.02",
        "output.every=0.01",
        "tau_on=0.005",
        "r_cut=100",
    ]);
    let mut sim = Simulation::with_model(cfg, m).unwrap();
    sim.advance_to(0.01).unwrap();
    let p = sim.particles();
    let f = sim.external().frame(sim.time_gyr() / GYR_PER_TIME_UNIT);
    let (mut px, mut py, mut scale) = (0.0, 0.0, 0.0);
    let (mut torque, mut torque_scale) = (0.0, 0.0);
    for i in 0..p.len() {
        let ext = sim.external().accel(&f, p.pos[i]);
        let (hx, hy) = (p.acc[i][0] - ext[0], p.acc[i][1] - ext[1]);
        let [x, y] = p.pos[i];
        px += p.mass[i] * hx;
        py += p.mass[i] * hy;
        scale += p.mass[i] * hx.hypot(hy);
        torque += p.mass[i] * (x * hy - y * hx);
        torque_scale += p.mass[i] * x.hypot(y) * hx.hypot(hy);
    }
    assert!(scale > 0.0);
    assert!(px.abs() < 1e-9 * scale && py.abs() < 1e-9 * scale, "net hydro force {px}, {py} of {scale}");
    assert!(torque.abs() < 1e-9 * torque_scale, "net hydro torque {torque} of {torque_scale}");
}
