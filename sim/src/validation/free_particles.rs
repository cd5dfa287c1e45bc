//! Free particles (no gas forces) against an independent bar-frame integration of the
//! `orbits` potential: closed orbits stay closed, circular orbits stay circular.

use super::{free_config, model};
use crate::run::Simulation;
use orbits::units::GYR_PER_TIME_UNIT;
use orbits::{Model, Potential};

/// Bar-frame equations of motion (Coriolis and centrifugal terms), the reference integrator.
fn rk4_bar_frame(m: &Model, mut z: [f64; 4], t: f64, n: usize) -> [f64; 4] {
    let om = m.pattern_speed;
    let rhs = |z: [f64; 4]| {
        let a = m.acceleration_plane(z[0], z[1]);
        [z[2], z[3], a[0] + 2.0 * om * z[3] + om * om * z[0], a[1] - 2.0 * om * z[2] + om * om * z[1]]
    };
    let dt = t / n as f64;
    for _ in 0..n {
        let k1 = rhs(z);
        let k2 = rhs(std::array::from_fn(|i| z[i] + 0.5 * dt * k1[i]));
        let k3 = rhs(std::array::from_fn(|i| z[i] + 0.5 * dt * k2[i]));
        let k4 = rhs(std::array::from_fn(|i| z[i] + dt * k3[i]));
        z = std::array::from_fn(|i| z[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    z
}

/// A bar too fast for the largest step is refused, naming the step to use; with that step
/// the run starts. The paper's bars get 111 and 123 steps per period and pass.
#[test]
fn a_bar_faster_than_the_steps_is_refused() {
    let fast = Model { pattern_speed: 1e3, ..model("S") };
    let e = Simulation::with_model(free_config(&[]), fast.clone()).err().expect("refused");
    let msg = e.to_string();
    assert!(e.is_input() && msg.contains("of the bar period") && msg.contains("set dt_max <="), "{msg}");
    let limit = fast.bar_period_gyr() / crate::run::MIN_STEPS_PER_BAR_PERIOD;
    assert!(Simulation::with_model(free_config(&[&format!("dt_max={}", 0.9 * limit)]), fast.clone()).is_ok());
    // Just above the limit (the step used is output.every/2^k: 0.05/2^k > limit).
    let k = (0.05 / limit).log2().floor();
    let just_above = 0.05 / 2f64.powf(k);
    assert!(just_above > limit && just_above < 2.0 * limit);
    assert!(Simulation::with_model(free_config(&[&format!("dt_max={just_above}")]), fast.clone()).is_err());
    // The bound is on the bar, not on the orbital criterion's factor: smaller orbital steps
    // are no reason to refuse the paper's models, larger ones no licence for a fast bar.
    for m in [model("S"), model("A")] {
        assert!(Simulation::with_model(free_config(&["orbit_factor=0.005"]), m).is_ok());
    }
    assert!(Simulation::with_model(free_config(&["orbit_factor=5"]), fast).is_err());
}

#[test]
fn free_particles_follow_the_orbits_potential_in_the_bar_frame() {
    // Bar fully on from t = 0; one bar period (0.192 Gyr). E_J of every particle is conserved
    // and a sample of orbits agrees with an RK4 integration in the bar frame.
    let m = model("S");
    let cfg = free_config(&["tau_on=0", "output.every=0.192", "t_end=0.192", "orbit_factor=0.02"]);
    let mut sim = Simulation::with_model(cfg, m.clone()).unwrap();
    let s0 = sim.snapshot();
    sim.advance_to(0.192).unwrap();
    let s1 = sim.snapshot();
    let t = sim.time_gyr() / GYR_PER_TIME_UNIT;
    let mut worst_ej: f64 = 0.0;
    let mut worst_pos: f64 = 0.0;
    for i in 0..s0.pos.len() {
        let (a, b) = (s0.pos[i], s1.pos[i]);
        let (va, vb) = (s0.vel[i], s1.vel[i]);
        let e0 = m.jacobi_energy(a[0], a[1], va[0], va[1]);
        let e1 = m.jacobi_energy(b[0], b[1], vb[0], vb[1]);
        worst_ej = worst_ej.max(((e1 - e0) / e0).abs());
        if i % 50 == 0 {
            let z = rk4_bar_frame(&m, [a[0], a[1], va[0], va[1]], t, 20000);
            let r = a[0].hypot(a[1]);
            worst_pos = worst_pos.max((z[0] - b[0]).hypot(z[1] - b[1]) / r);
        }
    }
    eprintln!("free particles, one bar period: max |ΔE_J/E_J| = {worst_ej:.2e}, max |Δx|/R vs RK4 = {worst_pos:.2e}");
    assert!(worst_ej < 1e-4, "E_J drift {worst_ej}");
    assert!(worst_pos < 2e-3, "orbits disagree with the bar-frame RK4: {worst_pos}");
}

#[test]
fn a_closed_x2_orbit_of_the_orbits_crate_stays_closed_as_free_particles() {
    // The two crates must agree on the potential and the frame: a stable x2 orbit found by
    // `orbits::families`, launched as a free particle (and its point-symmetric partner) with
    // the bar fully on, stays on its closed curve for a period with E_J conserved.
    use orbits::families::{Families, FamilyName, FamilyOptions};
    let m = model("S");
    let fams = Families::trace(&m, &FamilyOptions::default());
    let stable: Vec<_> = fams.get(FamilyName::X2).expect("model S has x2").orbits().filter(|o| o.stable).collect();
    let o = stable[stable.len() / 2];
    let om = m.pattern_speed;
    let curve = o.sample(&orbits::Frame::new(&m), 4000, 1e-11).unwrap();
    // 100 particles spread along the orbit in time; at t = 0 the frames coincide, so the
    // inertial velocity is v_bar + Ω ẑ × r.
    let starts: Vec<[f64; 4]> = curve.iter().step_by(40).map(|(_, z)| *z).collect();
    let pos: Vec<[f64; 2]> = starts.iter().map(|z| [z[0], z[1]]).collect();
    let vel: Vec<[f64; 2]> = starts.iter().map(|z| [z[2] - om * z[1], z[3] + om * z[0]]).collect();
    let period = o.period_gyr();
    let cfg = free_config(&["tau_on=0", "output.every=0.05", "t_end=0.4", "orbit_factor=0.02"]);
    let n = pos.len();
    let mut sim = Simulation::with_state(cfg, m.clone(), pos, vel, vec![1.0; n]).unwrap();
    sim.advance_to(period).unwrap();
    let s1 = sim.snapshot();
    let size = curve.iter().fold(0.0f64, |a, (_, q)| a.max(q[0].hypot(q[1])));
    let (mut worst_off, mut worst_ej) = (0.0f64, 0.0f64);
    for (p, v) in s1.pos.iter().zip(&s1.vel) {
        let off = curve.iter().fold(f64::INFINITY, |a, (_, q)| a.min((q[0] - p[0]).hypot(q[1] - p[1])));
        worst_off = worst_off.max(off / size);
        let e1 = m.jacobi_energy(p[0], p[1], v[0], v[1]);
        worst_ej = worst_ej.max(((e1 - o.ej) / o.ej).abs());
    }
    eprintln!(
        "x2 orbit (E_J = {:.0}, period {period:.4} Gyr), {} free particles to t = {:.4} Gyr: at most {worst_off:.2e} of its size off the curve, |ΔE_J/E_J| ≤ {worst_ej:.2e}",
        o.ej,
        s1.pos.len(),
        s1.time_gyr
    );
    assert!((s1.time_gyr - period).abs() < 0.01 * period, "ran to {} for a period {period}", s1.time_gyr);
    assert!(worst_off < 1e-3, "particles left the closed orbit by {worst_off} of its size");
    assert!(worst_ej < 1e-4, "E_J drift {worst_ej}");
}

#[test]
fn free_particles_stay_on_circular_orbits_without_bar() {
    let m = model("S").without_bar();
    let cfg = free_config(&["output.every=0.1", "t_end=0.2", "orbit_factor=0.02"]);
    let mut sim = Simulation::with_model(cfg, m.clone()).unwrap();
    let s0 = sim.snapshot();
    sim.advance_to(0.2).unwrap();
    let s1 = sim.snapshot();
    let mut worst: f64 = 0.0;
    for i in 0..s0.pos.len() {
        let r0 = s0.pos[i][0].hypot(s0.pos[i][1]);
        let r1 = s1.pos[i][0].hypot(s1.pos[i][1]);
        worst = worst.max(((r1 - r0) / r0).abs());
    }
    eprintln!("circular orbits, 0.2 Gyr: max |ΔR/R| = {worst:.2e}");
    assert!(worst < 1e-4, "circular orbits drift: {worst}");
}
