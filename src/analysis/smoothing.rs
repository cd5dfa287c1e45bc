//! SPH smoothing at arbitrary points with the original kernel of each particle, as the paper
//! does for its velocity fields and slits (Section 3, after eq. (11)):
//! ⟨A(r)⟩ = Σ_j (m_j/Σ_j) A_j W(r − r_j, h_j), eq. (6), and ⟨Σ(r)⟩ = Σ_j m_j W(r − r_j, h_j), eq. (7).
//!
//! Point values come from `sim::field` (the simulator's tree). The velocity divergence at the
//! particles, which needs each particle's neighbours with their vectors, uses a scatter grid:
//! particles are registered in every cell that their support (radius 2h_j) touches, so a query
//! point looks in exactly one cell and meets every particle whose kernel covers it, however
//! unequal the smoothing lengths.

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

/// A scatter grid over one snapshot's particles.
pub struct Smoother<'a> {
    snap: &'a Snapshot,
    field: sim::field::Field,
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    /// Compressed rows: particles registered in cell c are `entries[start[c]..start[c+1]]`.
    start: Vec<u32>,
    entries: Vec<u32>,
}

/// Largest grid side, to bound memory when a few particles fly far out.
const MAX_CELLS_PER_SIDE: usize = 2048;

impl<'a> Smoother<'a> {
    pub fn new(snap: &'a Snapshot) -> Self {
        let n = snap.pos.len();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (p, &h) in snap.pos.iter().zip(&snap.h) {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k] - 2.0 * h);
                hi[k] = hi[k].max(p[k] + 2.0 * h);
            }
        }
        if n == 0 {
            (lo, hi) = ([0.0; 2], [1.0; 2]);
        }
        let mut hs: Vec<f64> = snap.h.clone();
        hs.sort_by(f64::total_cmp);
        let median_h = hs.get(n / 2).copied().unwrap_or(1.0).max(1e-6);
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let cell = median_h.max(span / MAX_CELLS_PER_SIDE as f64);
        let nx = (((hi[0] - lo[0]) / cell).ceil() as usize).max(1);
        let ny = (((hi[1] - lo[1]) / cell).ceil() as usize).max(1);
        let mut counts = vec![0u32; nx * ny + 1];
        let range = |p: [f64; 2], h: f64| {
            let c = |v: f64, o: f64, m: usize| (((v - o) / cell).floor().max(0.0) as usize).min(m - 1);
            (
                c(p[0] - 2.0 * h, lo[0], nx),
                c(p[0] + 2.0 * h, lo[0], nx),
                c(p[1] - 2.0 * h, lo[1], ny),
                c(p[1] + 2.0 * h, lo[1], ny),
            )
        };
        for (p, &h) in snap.pos.iter().zip(&snap.h) {
            let (x0, x1, y0, y1) = range(*p, h);
            for iy in y0..=y1 {
                for ix in x0..=x1 {
                    counts[iy * nx + ix + 1] += 1;
                }
            }
        }
        for c in 1..counts.len() {
            counts[c] += counts[c - 1];
        }
        let start = counts.clone();
        let mut fill = counts;
        let mut entries = vec![0u32; *start.last().unwrap() as usize];
        for (j, (p, &h)) in snap.pos.iter().zip(&snap.h).enumerate() {
            let (x0, x1, y0, y1) = range(*p, h);
            for iy in y0..=y1 {
                for ix in x0..=x1 {
                    let c = iy * nx + ix;
                    entries[fill[c] as usize] = j as u32;
                    fill[c] += 1;
                }
            }
        }
        Self { snap, field: sim::field::Field::from_snapshot(snap), origin: lo, cell, nx, ny, start, entries }
    }

    /// The particles whose support may cover `r`.
    fn candidates(&self, r: [f64; 2]) -> &[u32] {
        let ix = (r[0] - self.origin[0]) / self.cell;
        let iy = (r[1] - self.origin[1]) / self.cell;
        if ix < 0.0 || iy < 0.0 || ix >= self.nx as f64 || iy >= self.ny as f64 {
            return &[];
        }
        let c = iy as usize * self.nx + ix as usize;
        &self.entries[self.start[c] as usize..self.start[c + 1] as usize]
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
                for &j in self.candidates(ri) {
                    let j = j as usize;
                    let dx = [ri[0] - s.pos[j][0], ri[1] - s.pos[j][1]];
                    let d = (dx[0] * dx[0] + dx[1] * dx[1]).sqrt();
                    if j == i || d == 0.0 {
                        continue;
                    }
                    let dw = kernel::dw_dr(d, s.h[j]);
                    if dw == 0.0 {
                        continue;
                    }
                    let vol = s.mass[j] / s.density[j];
                    let g = [vol * dw * dx[0] / d, vol * dw * dx[1] / d];
                    let dv = [s.vel[j][0] - s.vel[i][0], s.vel[j][1] - s.vel[i][1]];
                    for p in 0..2 {
                        for q in 0..2 {
                            a[p][q] += dv[p] * g[q];
                            b[p][q] -= dx[p] * g[q];
                        }
                    }
                }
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
