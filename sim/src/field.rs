//! Field values at arbitrary points (Section 3): eq. (6) with the *original* kernel eq. (8),
//! each particle smoothed with its own h_j, as the paper does for the velocity field on a grid
//! and the smoothed density along a slit (Figs. 2b, 3):
//!
//! ⟨Σ(r)⟩ = Σ_j m_j W(r − r_j, h_j)            (eq. 7)
//! ⟨A(r)⟩ = Σ_j (m_j/Σ_j) A_j W(r − r_j, h_j)   (eq. 6), e.g. A = v.

use crate::hydro::Slot;
use crate::kernel::w;
use crate::neighbours::Tree;
use crate::snapshot::Snapshot;
use rayon::prelude::*;

/// A particle's area m/Σ in the sums of eq. (6), kpc²: zero for a massless one, which a
/// snapshot may hold with Σ = 0 (0/0 would spread NaN through every sum it enters).
pub fn particle_area(mass: f64, sigma: f64) -> f64 {
    if mass == 0.0 {
        0.0
    } else {
        mass / sigma
    }
}

/// Smoothed values at one point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FieldValue {
    /// ⟨Σ⟩, M☉/kpc².
    pub sigma: f64,
    /// ⟨v⟩ by eq. (6), km/s (in the frame of the particle velocities given).
    pub vel: [f64; 2],
    /// Σ_j (m_j/Σ_j) W_j: the kernel sum, ≈ 1 inside the gas, → 0 outside it.
    pub weight: f64,
}

/// The particles of one snapshot, ready for sampling.
pub struct Field {
    tree: Tree,
    slots: Vec<Slot>,
}

impl Field {
    /// From particle arrays (positions kpc, velocities km/s, masses M☉, h kpc, Σ M☉/kpc²).
    pub fn new(pos: &[[f64; 2]], vel: &[[f64; 2]], mass: &[f64], h: &[f64], sigma: &[f64]) -> Self {
        let mut tree = Tree::default();
        tree.sort(pos);
        let mut slots: Vec<Slot> = tree
            .order
            .iter()
            .map(|&i| {
                let i = i as usize;
                Slot::new(pos[i], vel[i], h[i], mass[i], sigma[i])
            })
            .collect();
        tree.refit(&mut slots);
        Field { tree, slots }
    }

    /// From a snapshot (bar frame: positions and velocities as stored).
    pub fn from_snapshot(s: &Snapshot) -> Self {
        Self::new(&s.pos, &s.vel, &s.mass, &s.h, &s.density)
    }

    /// eqs. (6)–(7) at point p with the original kernel: every particle j with |p − r_j| < 2h_j.
    pub fn sample(&self, p: [f64; 2]) -> FieldValue {
        let mut v = FieldValue::default();
        self.tree.for_each_neighbour(p, 0.0, |j, _, _, r2| {
            let o = &self.slots[j];
            let wj = w(r2.sqrt(), o.h);
            v.sigma += o.mass * wj;
            let vol = particle_area(o.mass, o.sigma) * wj;
            v.weight += vol;
            v.vel[0] += vol * o.vel[0];
            v.vel[1] += vol * o.vel[1];
        });
        v
    }

    /// Call `f(i, dx, dy, r²)` for every particle i (its index in the arrays given to
    /// [`Field::new`]) whose kernel covers p, |p − r_i| < 2h_i, with (dx, dy) = p − r_i.
    pub fn for_each_covering(&self, p: [f64; 2], mut f: impl FnMut(usize, f64, f64, f64)) {
        self.tree.for_each_neighbour(p, 0.0, |j, dx, dy, r2| f(self.tree.order[j] as usize, dx, dy, r2));
    }

    /// [`Field::sample`] at many points, in parallel (results in the order of the points).
    pub fn sample_many(&self, points: &[[f64; 2]]) -> Vec<FieldValue> {
        points.par_iter().map(|&p| self.sample(p)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_lattice_and_linear_velocity_are_reproduced_between_particles() {
        // Hexagonal lattice, Σ0 = 1e6, v = (2x − y, x + 3y); sample off the particles.
        let d = 0.1;
        let (mut pos, mut vel) = (Vec::new(), Vec::new());
        for i in 0..40 {
            for j in 0..40 {
                let x = (i as f64 + 0.5 * (j % 2) as f64) * d;
                let y = j as f64 * d * 3f64.sqrt() / 2.0;
                pos.push([x, y]);
                vel.push([2.0 * x - y, x + 3.0 * y]);
            }
        }
        let m = 1e6 * d * d * 3f64.sqrt() / 2.0;
        let n = pos.len();
        let f = Field::new(&pos, &vel, &vec![m; n], &vec![1.2 * (m / 1e6).sqrt(); n], &vec![1e6; n]);
        let mut worst_s: f64 = 0.0;
        let mut worst_v: f64 = 0.0;
        for k in 0..200 {
            let p = [1.0 + 0.0137 * k as f64, 1.0 + 0.0091 * k as f64];
            let v = f.sample(p);
            worst_s = worst_s.max((v.sigma / 1e6 - 1.0).abs());
            let want = [2.0 * p[0] - p[1], p[0] + 3.0 * p[1]];
            worst_v = worst_v.max((v.vel[0] - want[0]).hypot(v.vel[1] - want[1]) / want[0].hypot(want[1]));
        }
        assert!(worst_s < 0.01, "Σ at arbitrary points: {worst_s}");
        assert!(worst_v < 0.01, "⟨v⟩ at arbitrary points: {worst_v}");
        // Far outside the gas everything vanishes.
        assert_eq!(f.sample([-5.0, -5.0]), FieldValue::default());
        let many = f.sample_many(&[[1.0, 1.0], [2.0, 2.0]]);
        assert_eq!(many[1], f.sample([2.0, 2.0]));
        // A massless particle with Σ = 0 (a snapshot may hold one) adds nothing, and no NaN.
        let (mut pos0, mut vel0) = (pos.clone(), vel.clone());
        pos0.push([2.0, 2.0]);
        vel0.push([1e3, 1e3]);
        let (mut mass0, mut sigma0) = (vec![m; n], vec![1e6; n]);
        mass0.push(0.0);
        sigma0.push(0.0);
        let f0 = Field::new(&pos0, &vel0, &mass0, &vec![1.2 * (m / 1e6).sqrt(); n + 1], &sigma0);
        let (with, without) = (f0.sample([2.01, 2.0]), f.sample([2.01, 2.0]));
        assert!((with.sigma - without.sigma).abs() < 1e-9 * without.sigma, "{with:?} vs {without:?}");
        assert!((with.vel[0] - without.vel[0]).abs() < 1e-9 && with.weight.is_finite(), "{with:?} vs {without:?}");
    }
}
