//! Slits through shocks (the paper's Figs. 3, 4 and 9): the particles within a distance of a
//! line segment, their Σ_i, their velocities along (v∥) and across (v⊥) the slit, and a flag
//! for supersonic compression, −h∇·v > c_s; and the smoothed Σ along the slit.

use super::smoothing::Smoother;
use serde::Serialize;
use sim::snapshot::Snapshot;

/// A line segment in the bar frame, kpc, with start ≠ end ([`Slit::new`]).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Slit {
    start: [f64; 2],
    end: [f64; 2],
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SlitParticle {
    /// Distance along the slit from its start, kpc.
    pub s: f64,
    /// Signed distance from the slit line (left of the direction of travel positive), kpc.
    pub offset: f64,
    /// Σ_i at the particle, M☉/pc².
    pub sigma: f64,
    /// Velocity along the slit direction, km/s.
    pub v_par: f64,
    /// Velocity perpendicular to it (the slit direction rotated by +90°), km/s.
    pub v_perp: f64,
    pub h: f64,
    /// −h∇·v > c_s: compressed supersonically (the paper's full symbols).
    pub shocked: bool,
}

#[derive(Clone, Debug, Serialize)]
pub struct SlitProfile {
    pub slit: Slit,
    pub particles: Vec<SlitParticle>,
    /// The particles taken lie within this many of their smoothing lengths of the slit.
    pub width_h: f64,
    /// (s, smoothed ⟨Σ⟩ in M☉/pc²) at evenly spaced points along the slit.
    pub smoothed: Vec<(f64, f64)>,
}

/// The snapshot with inertial-frame velocities, v + Ω_p ẑ × r (the paper's Fig. 9 measures
/// them so, to compare with Athanassoula's). ∇·v is the same in both frames: Ω_p ẑ × r is a
/// rigid rotation, divergence-free.
pub fn with_inertial_velocities(snap: &Snapshot, pattern_speed: f64) -> Snapshot {
    let mut inertial = snap.clone();
    for (v, p) in inertial.vel.iter_mut().zip(&inertial.pos) {
        v[0] -= pattern_speed * p[1];
        v[1] += pattern_speed * p[0];
    }
    inertial
}

impl Slit {
    /// The slit from `start` to `end`, kpc; None unless its length is finite and positive: a
    /// slit of zero length has no direction, and its profile would be NaN.
    pub fn new(start: [f64; 2], end: [f64; 2]) -> Option<Slit> {
        let slit = Slit { start, end };
        let l = slit.length();
        (l.is_finite() && l > 0.0).then_some(slit)
    }

    pub fn start(&self) -> [f64; 2] {
        self.start
    }

    pub fn end(&self) -> [f64; 2] {
        self.end
    }

    pub fn length(&self) -> f64 {
        (self.end[0] - self.start[0]).hypot(self.end[1] - self.start[1])
    }

    fn unit(&self) -> [f64; 2] {
        let l = self.length();
        [(self.end[0] - self.start[0]) / l, (self.end[1] - self.start[1]) / l]
    }

    /// Particles within `width_h` smoothing lengths of the segment (the paper uses 1 for Figs 3–4
    /// and a slit 4h wide, i.e. 2, for Fig. 9). `div` is ∇·v at every particle.
    pub fn profile(&self, snap: &Snapshot, smoother: &Smoother, div: &[f64], c_s: f64, width_h: f64) -> SlitProfile {
        let u = self.unit();
        let n = [-u[1], u[0]];
        let len = self.length();
        let mut particles: Vec<SlitParticle> = (0..snap.pos.len())
            .filter_map(|i| {
                let d = [snap.pos[i][0] - self.start[0], snap.pos[i][1] - self.start[1]];
                let s = d[0] * u[0] + d[1] * u[1];
                let offset = d[0] * n[0] + d[1] * n[1];
                let h = snap.h[i];
                if s < 0.0 || s > len || offset.abs() > width_h * h {
                    return None;
                }
                let v = snap.vel[i];
                Some(SlitParticle {
                    s,
                    offset,
                    sigma: snap.density[i] / orbits::units::MSUN_PER_PC2,
                    v_par: v[0] * u[0] + v[1] * u[1],
                    v_perp: v[0] * n[0] + v[1] * n[1],
                    h,
                    shocked: super::shocks::is_shocked(h, div[i], c_s),
                })
            })
            .collect();
        particles.sort_by(|a, b| a.s.total_cmp(&b.s));
        let samples = 200;
        let smoothed = (0..=samples)
            .map(|k| {
                let s = len * k as f64 / samples as f64;
                let p = [self.start[0] + s * u[0], self.start[1] + s * u[1]];
                (s, smoother.sample(p).sigma / orbits::units::MSUN_PER_PC2)
            })
            .collect();
        SlitProfile { slit: *self, particles, width_h, smoothed }
    }
}
