//! Gaseous discs in equilibrium: cold and pressure-supported discs stay put, each bar growth
//! starts in equilibrium, recycling relaxes Σ as eq. (5) says.

use super::{config, free_config, model};
use crate::config::RunConfig;
use crate::run::Simulation;
use crate::snapshot::Snapshot;

/// Mean Σ of particles in radial bins of width dr.
fn sigma_profile(s: &Snapshot, dr: f64, n: usize) -> Vec<f64> {
    let mut sum = vec![0.0f64; n];
    let mut cnt = vec![0.0f64; n];
    for i in 0..s.pos.len() {
        let k = (s.pos[i][0].hypot(s.pos[i][1]) / dr) as usize;
        if k < n {
            sum[k] += s.density[i];
            cnt[k] += 1.0;
        }
    }
    sum.iter().zip(&cnt).map(|(a, b)| a / b.max(1.0)).collect()
}

#[test]
fn axisymmetric_gas_disc_stays_near_equilibrium() {
    // No bar: a uniform isothermal disc on circular orbits is in equilibrium inside r_cut.
    let m = model("S").without_bar();
    let cfg = config(&["particles=4000", "t_end=0.3", "output.every=0.1", "sound_speed=15"]);
    let mut sim = Simulation::with_model(cfg, m).unwrap();
    let s0 = sim.snapshot();
    sim.advance_to(0.3).unwrap();
    let s1 = sim.snapshot();
    let (p0, p1) = (sigma_profile(&s0, 0.5, 12), sigma_profile(&s1, 0.5, 12));
    let drift: Vec<f64> = p0.iter().zip(&p1).map(|(a, b)| b / a - 1.0).collect();
    eprintln!(
        "Σ(R) drift after 0.3 Gyr in 0.5 kpc bins (4000 particles): {:?}",
        drift.iter().map(|d| format!("{d:+.3}")).collect::<Vec<_>>()
    );
    // Between 0.5 and 5 kpc (away from the centre and from the disc edge) Σ stays within 10%.
    for (k, d) in drift.iter().enumerate().take(10).skip(1) {
        assert!(d.abs() < 0.10, "bin {k}: Σ drifted by {d}");
    }
    // The artificial viscosity of eq. (14) acts on the shear flow and drives a slow inflow
    // (the shear-viscosity problem of Section 3): measured +30% inside 1 kpc at 4000
    // particles, +29% at 8000 and +16% at 20000 after 0.3 Gyr. Bound it: an inflow, and
    // not a third more than measured here.
    let inner =
        |s: &Snapshot| s.pos.iter().zip(&s.mass).filter(|(p, _)| p[0].hypot(p[1]) < 1.0).map(|(_, m)| m).sum::<f64>();
    let grow = inner(&s1) / inner(&s0) - 1.0;
    eprintln!("mass inside 1 kpc grew by {grow:+.3}");
    assert!(grow > 0.0 && grow < 0.4, "viscous inflow {grow}, measured +0.30");
    // The initial lattice is uniform to 1% inside the disc (eq. 7 with eq. 10).
    let worst0 = p0.iter().take(11).skip(1).map(|p| (p / 1e6 - 1.0).abs()).fold(0.0, f64::max);
    eprintln!("initial ring lattice: worst |⟨Σ⟩/Σ0 − 1| over 0.5 kpc bins in 0.5–5.5 kpc = {worst0:.2e}");
    for (k, &p) in p0.iter().enumerate().take(11).skip(1) {
        assert!((p / 1e6 - 1.0).abs() < 0.01, "initial Σ bin {k}: {p}");
    }
}

#[test]
fn a_pressure_supported_exponential_disc_stays_in_equilibrium() {
    // No bar, Σ ∝ exp(−R/R_s) at c_s = 60 km/s: the pressure gradient c_s² dlnΣ/dR of
    // eq. (13) supports the gas, so it is in equilibrium on circles at
    // v_φ² = v_c² − c_s² R/R_s (30% below v_c² at 3 kpc). The control starts the same disc
    // at v_c, out of balance by the pressure's c_s²/R_s: it swings in radial epicycles of
    // about (c_s²/R_s)/κ ≈ 40 km/s (measured: rms v_R up to 32 km/s over 1.5–4 kpc). The
    // supported disc stays within a fifth of that (measured 4 km/s, a slow outflow of 2–4
    // km/s at 2.5–4 kpc, the same at 16000 particles); with the pressure force 20% too
    // strong it moves at 12 km/s against its control's 36, 20% too weak at 5.9 against 26
    // (both fail, the second by 13%).
    let (r_s, cs) = (1.0, 60.0);
    let m = model("S").without_bar();
    let cfg = config(&["particles=4000", "t_end=0.12", "output.every=0.02", "sound_speed=60"]);
    let lat = crate::ic::ring_lattice(cfg.particles, 0.0, cfg.r_disk, 1e6, true, 0);
    let n = cfg.particles / 2;
    let pos = lat.pos[..n].to_vec();
    let mass: Vec<f64> = pos.iter().zip(&lat.mass).map(|(p, m)| m * (1.0 - p[0].hypot(p[1]) / r_s).exp()).collect();
    let start = |supported: bool| {
        let vel = pos
            .iter()
            .map(|&[x, y]| {
                let r = x.hypot(y);
                let vc2 = m.circular_speed(r).powi(2);
                let v = if supported { (vc2 - cs * cs * r / r_s).max(0.0).sqrt() } else { vc2.sqrt() };
                [-v * y / r, v * x / r]
            })
            .collect();
        Simulation::with_state(cfg.clone(), m.clone(), pos.clone(), vel, mass.clone()).unwrap()
    };
    // Mass-weighted rms radial velocity over 1.5–4 kpc.
    let ring = |s: &Snapshot| {
        let (mut w, mut v2) = (0.0, 0.0);
        for ((p, v), m) in s.pos.iter().zip(&s.vel).zip(&s.mass) {
            let r = p[0].hypot(p[1]);
            if (1.5..4.0).contains(&r) {
                let vr = (p[0] * v[0] + p[1] * v[1]) / r;
                (w, v2) = (w + m, v2 + m * vr * vr);
            }
        }
        (v2 / w).sqrt()
    };
    let (mut eq, mut control) = (start(true), start(false));
    let (mut eq_worst, mut control_worst) = (0.0f64, 0.0f64);
    for k in 1..=6 {
        let t = 0.02 * k as f64;
        eq.advance_to(t).unwrap();
        control.advance_to(t).unwrap();
        eq_worst = eq_worst.max(ring(&eq.snapshot()));
        control_worst = control_worst.max(ring(&control.snapshot()));
    }
    eprintln!("rms v_R over 1.5–4 kpc, worst of 6 snapshots: supported {eq_worst:.2} km/s, at v_c {control_worst:.2}");
    assert!(control_worst > 25.0, "the unsupported disc swings by only {control_worst} km/s");
    assert!(eq_worst < 0.2 * control_worst, "the supported disc moves radially at {eq_worst} km/s");
}

#[test]
fn each_bar_growth_starts_the_gas_in_equilibrium() {
    // Section 2.2's circular orbits, in the potential the run has at t = 0: bulge + disc +
    // the bar's m = 0 part when only the non-axisymmetric part is grown, bulge + disc alone
    // when the whole bar is (unless it is on from the start, τ_on = 0). In Model S the bar's
    // m = 0 part adds 8–25 km/s at 1–4 kpc, so a start taken from the wrong potential, or a
    // force that does not match it, shows at once.
    let m = model("S");
    for r in [1.0, 2.0, 4.0] {
        let (with_bar, bare) = (m.circular_speed(r), m.without_bar().circular_speed(r));
        eprintln!("v_c({r} kpc): {with_bar:.1} km/s with the bar's m = 0 part, {bare:.1} without");
        assert!(with_bar - bare > 5.0, "the bar's m = 0 part at {r} kpc: {with_bar} vs {bare}");
    }
    let cases = [
        ("non-axisymmetric", "tau_on=100", m.clone()),
        ("whole", "tau_on=100", m.without_bar()),
        ("whole", "tau_on=0", m.clone()),
    ];
    for (growth, tau_on, potential) in cases {
        let growth_key = format!("bar_growth={growth}");
        // Free particles: with τ_on = 100 Gyr the bar's shape is 1e-6 of its final strength
        // after 0.05 Gyr, so every orbit stays circular if start and force agree.
        let cfg = free_config(&[&growth_key, tau_on, "output.every=0.05", "t_end=0.05", "orbit_factor=0.02"]);
        let mut sim = Simulation::with_model(cfg, m.clone()).unwrap();
        let s0 = sim.snapshot();
        let mut worst_v: f64 = 0.0;
        for (p, v) in s0.pos.iter().zip(&s0.vel) {
            let r = p[0].hypot(p[1]);
            // Bar frame → inertial at t = 0: v_φ gains Ω_p R.
            let (vr, vphi) = ((p[0] * v[0] + p[1] * v[1]) / r, (p[0] * v[1] - p[1] * v[0]) / r + m.pattern_speed * r);
            worst_v = worst_v.max(vr.abs()).max((vphi - potential.circular_speed(r)).abs());
        }
        assert!(worst_v < 1e-9, "{growth}, {tau_on}: worst velocity error {worst_v} km/s");
        if tau_on == "tau_on=0" {
            continue; // the bar is fully on: the orbits are not circular, only the start is checked
        }
        sim.advance_to(0.05).unwrap();
        let s1 = sim.snapshot();
        let worst_r = (0..s0.pos.len())
            .map(|i| {
                let (r0, r1) = (s0.pos[i][0].hypot(s0.pos[i][1]), s1.pos[i][0].hypot(s1.pos[i][1]));
                ((r1 - r0) / r0).abs()
            })
            .fold(0.0, f64::max);
        eprintln!("{growth}: circular orbits over 0.05 Gyr, max |ΔR/R| = {worst_r:.2e}");
        // Measured 1.0e-4 (the integrator, as without a bar); a 1% error in the m = 0 force
        // gives 2.8e-3, 0.3% 9e-4.
        assert!(worst_r < 3e-4, "{growth}: orbits drift by {worst_r}");
    }
}

#[test]
fn recycling_relaxes_a_doubled_disc_to_sigma0_as_eq5_says() {
    // Eq. (5), dΣ/dt = α (Σ0² − Σ²), for a uniform disc started at Σ = 2Σ0 (every mass
    // doubled) has the solution Σ/Σ0 = (1 + C e^(−2kt)) / (1 − C e^(−2kt)), C = 1/3, k = αΣ0.
    // Free particles on circular orbits without the bar keep the disc uniform, so the run's
    // per-particle law, eq. (18), must follow it. α = 10 M☉⁻¹ pc² Gyr⁻¹ (αΣ0 = 10/Gyr).
    // Eq. (18) gives each particle the area (h/ζ)², and h from eq. (12) makes that q ≈ 0.946
    // of m/Σ (measured below): the rate is k = q αΣ0, to 0.15%; with k = αΣ0 itself, Σ is
    // within 1.5% of eq. (5).
    let m = model("S").without_bar();
    let over: Vec<String> = [
        "pressure=false",
        "viscosity.alpha=0",
        "viscosity.beta=0",
        "particles=3000",
        "point_symmetry=false",
        "t_end=0.1",
        "output.every=0.025",
        "orbit_factor=0.02",
        "recycling.alpha=10",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let cfg = RunConfig::from_toml_str("model = \"unused\"\n[recycling]\n", "test", &over).unwrap();
    let zeta = cfg.zeta;
    let start = Simulation::with_model(cfg.clone(), m.clone()).unwrap().snapshot();
    let om = m.pattern_speed;
    // The snapshot is in the bar frame; at t = 0 the inertial velocity is v + Ω ẑ × r.
    let vel = start.pos.iter().zip(&start.vel).map(|(p, v)| [v[0] - om * p[1], v[1] + om * p[0]]).collect();
    let mass = start.mass.iter().map(|m| 2.0 * m).collect();
    let mut sim = Simulation::with_state(cfg, m, start.pos.clone(), vel, mass).unwrap();
    let eq5 = |k: f64, t: f64| {
        let e = (-2.0 * k * t).exp() / 3.0;
        (1.0 + e) / (1.0 - e)
    };
    let (mut worst, mut worst_q): (f64, f64) = (0.0, 0.0);
    for t in [0.025, 0.05, 0.1] {
        sim.advance_to(t).unwrap();
        let s = sim.snapshot();
        let (mut sigma, mut q, mut n) = (0.0, 0.0, 0.0);
        for i in 0..s.pos.len() {
            let r = s.pos[i][0].hypot(s.pos[i][1]);
            if r > 1.0 && r < 4.0 {
                sigma += s.density[i] / 1e6;
                q += (s.h[i] / zeta).powi(2) * s.density[i] / s.mass[i];
                n += 1.0;
            }
        }
        let (got, q) = (sigma / n, q / n);
        let (want, want_q) = (eq5(10.0, s.time_gyr), eq5(10.0 * q, s.time_gyr));
        eprintln!(
            "recycling: t = {:.3} Gyr, ⟨Σ⟩/Σ0 over 1-4 kpc = {got:.4}; eq. (5) {want:.4}, with k = q αΣ0 (q = {q:.4}) {want_q:.4}",
            s.time_gyr
        );
        worst = worst.max((got / want - 1.0).abs());
        worst_q = worst_q.max((got / want_q - 1.0).abs());
    }
    assert!(worst < 0.02, "Σ departs from eq. (5) by {worst}");
    assert!(worst_q < 3e-3, "Σ departs from eq. (5) with the particles' own area by {worst_q}");
}

/// A particle far outside the disc has no neighbour, so eq. (12) would double its h at every
/// step without end; h stays at r_disk, where its kernel's reach 2h spans the whole initial
/// disc, and the disc's own smoothing lengths are untouched by the bound.
#[test]
fn a_particle_far_from_the_gas_keeps_its_h_within_r_disk() {
    let m = model("S");
    let cfg = config(&["particles=2000", "point_symmetry=false", "t_end=0.05"]);
    let start = Simulation::with_model(cfg.clone(), m.clone()).unwrap().snapshot();
    let om = m.pattern_speed;
    let mut vel: Vec<[f64; 2]> =
        start.pos.iter().zip(&start.vel).map(|(p, v)| [v[0] - om * p[1], v[1] + om * p[0]]).collect();
    let (mut pos, mut mass) = (start.pos.clone(), start.mass.clone());
    let far = 4.0 * cfg.r_disk;
    pos.push([far, 0.0]);
    vel.push([0.0, m.circular_speed(far)]);
    mass.push(mass[0]);
    let mut sim = Simulation::with_state(cfg.clone(), m, pos, vel, mass).unwrap();
    sim.advance_to(0.05).unwrap();
    let s = sim.snapshot();
    let stray = s.ids.iter().position(|&id| id as usize == s.pos.len()).unwrap();
    let r = s.pos[stray][0].hypot(s.pos[stray][1]);
    assert!(r > 3.0 * cfg.r_disk, "the stray particle stays out of the disc's reach: r = {r}");
    assert_eq!(s.h[stray], cfg.r_disk, "the stray particle's h");
    let disc_max = (0..s.pos.len()).filter(|&i| i != stray).map(|i| s.h[i]).fold(0.0, f64::max);
    assert!(disc_max < 0.5 * cfg.r_disk, "the disc's largest h {disc_max}");
}

/// Eq. (12) needs more particles than its neighbour number N0 = 4πζ² (18.1 at ζ = 1.2, 21.2 at
/// 1.3, 3.1 at 0.5): 18 are refused at ζ = 1.2 with the key, the value and N0 named; 20 are
/// not, nor 4 at ζ = 0.5; 20 are at ζ = 1.3, and on a restart at ζ = 1.8 (N0 = 40.7).
#[test]
fn fewer_particles_than_n0_are_refused() {
    let start =
        |set: &[&str]| Simulation::with_model(config(&[&["point_symmetry=false"][..], set].concat()), model("S"));
    let e = start(&["particles=18"]).err().expect("refused");
    assert!(
        e.is_input()
            && e.to_string().contains(
                "key `particles` = 18: must be more than eq. (12)'s neighbour number N0 = 4 pi zeta^2 = 18.1"
            ),
        "{e}"
    );
    assert!(start(&["particles=20"]).is_ok());
    assert!(start(&["particles=4", "zeta=0.5"]).is_ok());
    assert!(start(&["particles=20", "zeta=1.3"]).is_err());
    // A restart that raises ζ past what the run's particles can hold is refused as a start is.
    let snap = start(&["particles=20"]).unwrap().snapshot();
    assert!(Simulation::from_snapshot(&snap, &["zeta=1.2".into()]).is_ok());
    let e = Simulation::from_snapshot(&snap, &["zeta=1.8".into()]).err().expect("refused");
    assert!(e.is_input() && e.to_string().contains("N0 = 4 pi zeta^2 = 40.7"), "{e}");
}
