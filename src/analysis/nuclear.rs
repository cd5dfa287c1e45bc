//! The nuclear disc's angular-momentum budget: how much gas sits inside a radius, how much
//! angular momentum it carries, how elongated it is and at what angle to the bar, and how fast
//! the bar's gravity takes that angular momentum away. An x2 disc perpendicular to the bar
//! feels no net torque and keeps its gas; a disc turned towards the bar, or an eccentric one
//! leading it, is torqued down onto x1 orbits (the step S-4 takes on fine grids, see the README).
//!
//! Standard dynamics, not from the paper: angular momentum is the inertial one, L = x v_y −
//! y v_x + Ω_p R² (bar-frame velocities plus the frame's rotation), and the torque the
//! gravitational one, τ = Σ m (x a_y − y a_x) with a = −∇Φ. Only the bar's non-axisymmetric
//! part contributes to τ; the gas's own pressure and viscosity move angular momentum between
//! radii but do not appear.

use orbits::units::GYR_PER_TIME_UNIT;
use serde::Serialize;
use sim::external::External;
use sim::snapshot::Snapshot;
use std::f64::consts::PI;

/// The rings `barflow nuclear` reports by default, in the model's unit of length (kpc for S and
/// A): inside Model S's inner ILR (0.18 kpc), the x2 disc (to about 0.8 kpc), and the ends of
/// the shocks that feed it (to 1.5 kpc).
pub const DEFAULT_EDGES: [f64; 6] = [0.0, 0.2, 0.5, 0.8, 1.1, 1.5];

/// One annulus r_in ≤ R < r_out.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Ring {
    pub r_in_kpc: f64,
    pub r_out_kpc: f64,
    /// Particles (cells, for a grid snapshot) in the ring: its m = 2 amplitude carries shot
    /// noise of about √(1/N), √(2/N) with point-symmetric pairs (a pair adds the same e^{2iθ}).
    pub particles: usize,
    /// Gas mass, M☉.
    pub mass: f64,
    /// Mass-weighted mean inertial specific angular momentum, kpc km/s (None without gas).
    pub mean_angular_momentum: Option<f64>,
    /// |Σ m e^{2iθ}| / Σ m: 0 for an axisymmetric ring, 1 for all mass on one diameter (None
    /// without gas).
    pub m2_amplitude: Option<f64>,
    /// Position angle of the m = 2 maximum from the bar's major axis in the sense of rotation,
    /// degrees in (−45, 135]: 0 along the bar, 90 across it (an x2 disc), 0–90 ahead of the
    /// bar's axis (leading), 90–135 and −45–0 behind it. The range is centred on the two axes so
    /// that neither a disc across the bar nor one along it jumps between ends as noise moves
    /// it. None where the ring has no m = 2 part at all.
    pub m2_phase_deg: Option<f64>,
}

/// The budget of the gas inside `radius_kpc` at one time.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct NuclearBudget {
    pub time_gyr: f64,
    pub radius_kpc: f64,
    pub mass: f64,
    /// Total inertial angular momentum, M☉ kpc km/s.
    pub angular_momentum: f64,
    /// angular_momentum / mass, kpc km/s (None without gas).
    pub mean_angular_momentum: Option<f64>,
    /// The bar's gravitational torque on this gas, M☉ kpc km/s per Gyr.
    pub bar_torque: f64,
    /// bar_torque / angular_momentum, per Gyr: negative where the bar drains the gas's angular
    /// momentum (−5 per Gyr: gone in 0.2 Gyr without resupply). None without angular momentum.
    pub torque_rate_per_gyr: Option<f64>,
    pub rings: Vec<Ring>,
}

/// Ring edges from a list of radii: increasing, finite, the first ≥ 0, at least two.
pub fn check_edges(edges: &[f64]) -> Result<(), String> {
    if edges.len() < 2 {
        return Err(format!("{} radii given; a ring needs an inner and an outer one", edges.len()));
    }
    if let Some(r) = edges.iter().find(|r| !r.is_finite() || **r < 0.0) {
        return Err(format!("radius {r}: must be a finite number of kpc, at least 0"));
    }
    if let Some(w) = edges.windows(2).find(|w| w[1] <= w[0]) {
        return Err(format!("radii {} then {}: must increase", w[0], w[1]));
    }
    Ok(())
}

/// The budget of `snap` inside the last of `edges` (checked by [`check_edges`]), rings between
/// consecutive edges. `ext` is the run's potential; its bar is scaled by the run's turn-on ramp
/// at the snapshot's time.
pub fn nuclear_budget(snap: &Snapshot, ext: &External, edges: &[f64]) -> NuclearBudget {
    let radius = *edges.last().expect("checked edges");
    let ramp = ext.ramp(orbits::units::from_gyr(snap.time_gyr));
    let n_rings = edges.len() - 1;
    // Per ring: mass, Σ m L, Σ m cos 2θ, Σ m sin 2θ.
    let mut acc = vec![[0.0; 4]; n_rings];
    let mut counts = vec![0usize; n_rings];
    let (mut mass, mut ang, mut torque) = (0.0, 0.0, 0.0);
    for i in 0..snap.pos.len() {
        let [x, y] = snap.pos[i];
        let r = x.hypot(y);
        if r >= radius {
            continue;
        }
        let m = snap.mass[i];
        let [vx, vy] = snap.vel[i];
        let l = x * vy - y * vx + ext.omega_p * r * r;
        let a = ext.accel_bar([x, y], ramp);
        mass += m;
        ang += m * l;
        torque += m * (x * a[1] - y * a[0]);
        if let Some(k) = edges.windows(2).position(|w| w[0] <= r && r < w[1]) {
            let th = y.atan2(x);
            let s = &mut acc[k];
            counts[k] += 1;
            s[0] += m;
            s[1] += m * l;
            s[2] += m * (2.0 * th).cos();
            s[3] += m * (2.0 * th).sin();
        }
    }
    let rings = edges
        .windows(2)
        .zip(&acc)
        .zip(counts)
        .map(|((w, s), particles)| {
            let per = |v: f64| (s[0] > 0.0).then(|| v / s[0]);
            let phase = (s[2] != 0.0 || s[3] != 0.0).then(|| {
                let p = 0.5 * s[3].atan2(s[2]) * 180.0 / PI;
                // (−90, 90] → (−45, 135]; + 0.0 turns a −0 into 0.
                (if p <= -45.0 { p + 180.0 } else { p }) + 0.0
            });
            Ring {
                r_in_kpc: w[0],
                r_out_kpc: w[1],
                particles,
                mass: s[0],
                mean_angular_momentum: per(s[1]),
                m2_amplitude: per(s[2].hypot(s[3])),
                m2_phase_deg: phase,
            }
        })
        .collect();
    // τ is in M☉ (km/s)² = M☉ kpc km/s per internal time unit.
    let bar_torque = torque / GYR_PER_TIME_UNIT;
    NuclearBudget {
        time_gyr: snap.time_gyr,
        radius_kpc: radius,
        mass,
        angular_momentum: ang,
        mean_angular_momentum: (mass > 0.0).then(|| ang / mass),
        bar_torque,
        torque_rate_per_gyr: (ang != 0.0).then(|| bar_torque / ang),
        rings,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use orbits::Model;
    use sim::config::BarGrowth;

    fn model_s() -> Model {
        Model::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/data/models/S.toml")).unwrap()
    }

    /// `n` particles evenly around a circle of radius `r`, with masses `mass(θ)` and bar-frame
    /// velocities `vel(θ)`.
    fn ring(n: usize, r: f64, mass: impl Fn(f64) -> f64, vel: impl Fn(f64) -> [f64; 2]) -> Snapshot {
        let mut s = Snapshot::default();
        for k in 0..n {
            let th = 2.0 * PI * (k as f64 + 0.5) / n as f64;
            s.pos.push([r * th.cos(), r * th.sin()]);
            s.vel.push(vel(th));
            s.mass.push(mass(th));
            s.h.push(0.01);
            s.density.push(1.0);
            s.ids.push(k as u64);
        }
        s
    }

    /// Σ ∝ 1 + ε cos 2(θ − φ) has m = 2 amplitude ε/2 at phase φ (mod 180°, reported in
    /// (−45°, 135°]), exactly for a ring of more than four evenly spaced particles. A ring
    /// without gas has no amplitude, phase or angular momentum, rather than zeros.
    #[test]
    fn a_weighted_ring_has_the_m2_amplitude_and_phase_it_was_built_with() {
        let ext = External::new(&model_s(), 0.0, BarGrowth::NonAxisymmetric);
        for (eps, phi) in [(0.6, 35.0), (0.3, -80.0), (1.0, 90.0), (0.5, -30.0), (0.4, 130.0), (0.0, 0.0)] {
            let p: f64 = phi * PI / 180.0;
            let s = ring(64, 0.6, |th| 1.0 + eps * (2.0 * (th - p)).cos(), |_| [0.0, 0.0]);
            let b = nuclear_budget(&s, &ext, &[0.2, 0.5, 0.7]);
            let (empty, rg) = (&b.rings[0], &b.rings[1]);
            assert!(empty.mass == 0.0 && empty.m2_amplitude.is_none() && empty.m2_phase_deg.is_none());
            assert!(empty.mean_angular_momentum.is_none());
            let a2 = rg.m2_amplitude.unwrap();
            assert!((a2 - eps / 2.0).abs() < 1e-12, "ε = {eps}: A2 = {a2}");
            if eps > 0.0 {
                let got = rg.m2_phase_deg.unwrap();
                let off = (got - phi).rem_euclid(180.0);
                assert!(off.min(180.0 - off) < 1e-9, "φ = {phi}: {got}");
                assert!(got > -45.0 && got <= 135.0, "φ = {phi}: {got} outside (−45, 135]");
            }
            assert!((rg.mass - 64.0).abs() < 1e-9 && rg.mass == b.mass);
            assert_eq!((empty.particles, rg.particles), (0, 64));
        }
        let none = nuclear_budget(&Snapshot::default(), &ext, &DEFAULT_EDGES);
        assert!(none.mass == 0.0 && none.mean_angular_momentum.is_none() && none.torque_rate_per_gyr.is_none());
    }

    /// Gas in circular rotation at v in the inertial frame moves at (v − Ω_p R) in the bar frame;
    /// its inertial specific angular momentum is R v, in its ring and inside the radius.
    #[test]
    fn circular_rotation_carries_r_times_v() {
        let ext = External::new(&model_s(), 0.0, BarGrowth::NonAxisymmetric);
        let (r, v) = (0.9, 180.0);
        let w = v - ext.omega_p * r;
        let s = ring(50, r, |_| 2.0, |th| [-w * th.sin(), w * th.cos()]);
        let b = nuclear_budget(&s, &ext, &DEFAULT_EDGES);
        let mean = b.mean_angular_momentum.unwrap();
        assert!((mean - r * v).abs() < 1e-9 * r * v, "{mean}");
        assert!((b.angular_momentum - 100.0 * r * v).abs() < 1e-9 * 100.0 * r * v);
        let rg = b.rings.iter().find(|g| g.mass > 0.0).unwrap();
        assert_eq!((rg.r_in_kpc, rg.r_out_kpc), (0.8, 1.1));
        assert!((rg.mean_angular_momentum.unwrap() - r * v).abs() < 1e-9 * r * v);
        let a2 = rg.m2_amplitude.unwrap();
        assert!(a2 < 1e-12, "a uniform ring is axisymmetric: {a2}");
    }

    /// An elongated ring of gas at position angle `deg` from the bar.
    fn tilted_disc(deg: f64) -> Snapshot {
        let p = deg * PI / 180.0;
        ring(72, 0.7, |th| 1.0 + 0.8 * (2.0 * (th - p)).cos(), |_| [0.0, 0.0])
    }

    /// The torque is −dU/dψ, U(ψ) = Σ m Φ of the gas turned by ψ about the centre: an
    /// independent check of the force sum and its units. Gas leading the bar is pulled back
    /// (τ < 0), its mirror image trailing the bar pushed on by as much, and gas along or across
    /// the bar feels none.
    #[test]
    fn the_bar_torque_is_minus_the_derivative_of_the_potential_energy_under_rotation() {
        let ext = External::new(&model_s(), 0.0, BarGrowth::NonAxisymmetric);
        let energy = |s: &Snapshot, psi: f64| -> f64 {
            let (sn, cs) = psi.sin_cos();
            s.pos
                .iter()
                .zip(&s.mass)
                .map(|(&[x, y], m)| m * ext.potential_bar([cs * x - sn * y, sn * x + cs * y], 1.0))
                .sum()
        };
        let torque = |deg: f64| nuclear_budget(&tilted_disc(deg), &ext, &[0.0, 1.5]).bar_torque;
        let lead = torque(40.0);
        let d = 1e-5;
        let s = tilted_disc(40.0);
        let from_energy = -(energy(&s, d) - energy(&s, -d)) / (2.0 * d) / GYR_PER_TIME_UNIT;
        assert!((lead - from_energy).abs() < 1e-6 * lead.abs(), "τ = {lead:e}, −dU/dψ = {from_energy:e}");
        assert!(lead < 0.0, "gas leading the bar loses angular momentum: {lead:e}");
        assert!((torque(-40.0) + lead).abs() < 1e-9 * lead.abs());
        for deg in [0.0, 90.0] {
            assert!(torque(deg).abs() < 1e-9 * lead.abs(), "{deg}°: {:e}", torque(deg));
        }
    }

    /// The torque follows the bar's growth at the snapshot's time: none before it starts (the
    /// potential is axisymmetric at t = 0), half of the full bar's at τ_on/2, where the ramp
    /// sin²(π t / 2τ_on) is 1/2, and the full bar's after τ_on.
    #[test]
    fn the_torque_grows_with_the_bar() {
        let tau_on = 0.2;
        let growing = External::new(&model_s(), tau_on, BarGrowth::NonAxisymmetric);
        let on = External::new(&model_s(), 0.0, BarGrowth::NonAxisymmetric);
        let mut s = tilted_disc(40.0);
        let full = nuclear_budget(&s, &on, &[0.0, 1.5]).bar_torque;
        let at = |s: &mut Snapshot, t: f64| {
            s.time_gyr = orbits::units::to_gyr(t);
            nuclear_budget(s, &growing, &[0.0, 1.5]).bar_torque
        };
        let before = at(&mut s, 0.0);
        assert!(before.abs() < 1e-9 * full.abs(), "{before:e} against {full:e}");
        let half = at(&mut s, 0.5 * tau_on);
        assert!((half - 0.5 * full).abs() < 1e-9 * full.abs(), "{half:e} against {full:e} / 2");
        let after = at(&mut s, 1.5 * tau_on);
        assert!((after - full).abs() < 1e-12 * full.abs());
    }

    /// The budget's torque is the rate at which its angular momentum changes along the orbits:
    /// pressureless gas on a ring weighted in m = 2 leading the bar, each particle integrated in Model
    /// S's full potential over ±dt (orbits::integrate, in the bar frame), changes its inertial
    /// L = x v_y − y v_x + Ω_p R² at the τ of the middle state, with time taken in Gyr from the
    /// integration's own kpc/(km/s). This ties the L of the rotating frame, the sign of τ and
    /// its per-Gyr units to Newton's law, where the −dU/dψ check ties τ to the potential only.
    #[test]
    fn the_torque_is_the_rate_of_change_of_the_angular_momentum_along_the_orbits() {
        let model = model_s();
        let ext = External::new(&model, 0.0, BarGrowth::NonAxisymmetric);
        let frame = orbits::Frame::new(&model);
        // kpc/(km/s)
        let dt = 1e-5;
        // Leading the bar by 40°, weighted in m = 2, with a radial velocity: an orbit-crossing state.
        let start = ring(
            90,
            0.7,
            |th| 1.0 + 0.8 * (2.0 * (th - 40f64.to_radians())).cos(),
            |th| {
                let w = 150.0 - ext.omega_p * 0.7;
                [-w * th.sin() + 30.0 * th.cos(), w * th.cos() + 30.0 * th.sin()]
            },
        );
        let moved = |t: f64| {
            let mut s = start.clone();
            for i in 0..s.pos.len() {
                let z0 = [s.pos[i][0], s.pos[i][1], s.vel[i][0], s.vel[i][1]];
                let (z, _) = orbits::integrate::integrate(&frame, &z0, t, 1e-13).unwrap();
                (s.pos[i], s.vel[i]) = ([z[0], z[1]], [z[2], z[3]]);
            }
            nuclear_budget(&s, &ext, &[0.0, 1.5])
        };
        let (before, mid, after) = (nuclear_budget(&start, &ext, &[0.0, 1.5]), moved(dt), moved(2.0 * dt));
        let rate = (after.angular_momentum - before.angular_momentum) / (2.0 * dt * GYR_PER_TIME_UNIT);
        assert!(mid.bar_torque < 0.0, "gas leading the bar is pulled back: {:e}", mid.bar_torque);
        assert!(
            (rate - mid.bar_torque).abs() < 1e-5 * mid.bar_torque.abs(),
            "dL/dt = {rate:e}, τ = {:e}",
            mid.bar_torque
        );
    }

    #[test]
    fn ring_edges_must_increase_from_zero_or_more() {
        assert!(check_edges(&DEFAULT_EDGES).is_ok());
        for bad in [&[1.0][..], &[0.5, 0.5], &[1.0, 0.5], &[-0.1, 1.0], &[0.0, f64::NAN]] {
            assert!(check_edges(bad).is_err(), "{bad:?}");
        }
    }
}
