//! SPH smoothing at arbitrary points with the original kernel of each particle, as the paper
//! does for its velocity fields and slits (Section 3, after eq. (11)):
//! ⟨A(r)⟩ = Σ_j (m_j/Σ_j) A_j W(r − r_j, h_j), eq. (6), and ⟨Σ(r)⟩ = Σ_j m_j W(r − r_j, h_j), eq. (7).
//!
//! Both use `sim::field`, the simulator's tree over the snapshot's particles.

use rayon::prelude::*;
use sim::kernel;
use sim::snapshot::Snapshot;

/// The smoothed state at one point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// ⟨Σ⟩, eq. (7), M☉/kpc².
    pub sigma: f64,
    /// Velocity, eq. (6) normalised by Σ_j (m_j/Σ_j) W_j (exact for a uniform velocity), km/s.
    pub vel: [f64; 2],
    /// Σ_j (m_j/Σ_j) W_j: ≈ 1 inside the gas, → 0 outside it.
    pub coverage: f64,
}

/// One snapshot's particles, ready for smoothing.
pub struct Smoother<'a> {
    snap: &'a Snapshot,
    field: sim::field::Field,
}

impl<'a> Smoother<'a> {
    pub fn new(snap: &'a Snapshot) -> Self {
        Self { snap, field: sim::field::Field::from_snapshot(snap) }
    }

    /// Σ, velocity and coverage at a point (sampled by `sim::field`, eqs. (6)–(7)).
    pub fn sample(&self, r: [f64; 2]) -> Sample {
        let v = self.field.sample(r);
        let vel = if v.weight > 0.0 { [v.vel[0] / v.weight, v.vel[1] / v.weight] } else { [0.0; 2] };
        Sample { sigma: v.sigma, vel, coverage: v.weight }
    }

    /// ∇·v at each particle, in km/s/kpc, from the eq. (6) interpolant with the original kernels
    /// W(r_i − r_j, h_j). With A = Σ_j V_j (v_j − v_i) ⊗ ∇_i W and B = Σ_j V_j (r_j − r_i) ⊗ ∇_i W,
    /// V_j = m_j/Σ_j, the plain SPH estimate of ∇v is A (B → 1 for a well-sampled kernel); we
    /// use ∇v = A B⁻¹, which is exact for any linear flow on any particle arrangement, so the
    /// shock flag −h∇·v > c_s does not depend on the lattice. Where B is singular (a lone
    /// particle) the plain estimate is used.
    pub fn divergence_at_particles(&self) -> Vec<f64> {
        let s = self.snap;
        (0..s.pos.len())
            .into_par_iter()
            .map(|i| {
                let ri = s.pos[i];
                let (mut a, mut b) = ([[0.0; 2]; 2], [[0.0; 2]; 2]);
                self.field.for_each_covering(ri, |j, dx0, dx1, r2| {
                    let (dx, d) = ([dx0, dx1], r2.sqrt());
                    if j == i || d == 0.0 {
                        return;
                    }
                    let dw = kernel::dw_dr(d, s.h[j]);
                    let vol = sim::field::particle_area(s.mass[j], s.density[j]);
                    let g = [vol * dw * dx[0] / d, vol * dw * dx[1] / d];
                    let dv = [s.vel[j][0] - s.vel[i][0], s.vel[j][1] - s.vel[i][1]];
                    for p in 0..2 {
                        for q in 0..2 {
                            a[p][q] += dv[p] * g[q];
                            b[p][q] -= dx[p] * g[q];
                        }
                    }
                });
                let det = b[0][0] * b[1][1] - b[0][1] * b[1][0];
                if det.abs() < 1e-3 {
                    return a[0][0] + a[1][1];
                }
                // tr(A B⁻¹) with B⁻¹ = adj(B)/det.
                (a[0][0] * b[1][1] - a[0][1] * b[1][0] - a[1][0] * b[0][1] + a[1][1] * b[0][0]) / det
            })
            .collect()
    }
}
