//! Initial conditions (Section 2.2): a uniform disc of surface density Σ0 out to r_disk, laid out
//! as concentric rings of equal spacing Δ (a low-noise lattice, not random), on circular orbits.
//! The paper's disc is full (r_inner = 0); an inner radius r_inner > 0 leaves the centre empty,
//! for experiments on what the gas that starts there does to the flow.
//!
//! Ring k (k = 0..K−1) sits at R_k = r_inner + (k + ½)Δ with n_k ≈ 2πR_k/Δ particles equally
//! spaced in angle, each ring turned by the golden angle relative to the previous one so that no
//! radial spokes form. The particles of ring k share the annulus [R_k − Δ/2, R_k + Δ/2], so their
//! mass is m_k = 2πR_kΔ Σ0 / n_k and the ring-averaged density is exactly Σ0. With point
//! symmetry every n_k is even and the second half of a ring is the exact negation of the first.
//!
//! A seed > 0 moves every particle to a random point of its lattice cell (the annulus of its ring
//! and its share of the ring's angle, uniform in area): the same disc with the density noise of a
//! random start, one realization per seed, for checking that a result does not hang on the
//! lattice. Partners stay at the exact negation.

use crate::particles::ParticleState;
use std::f64::consts::PI;

/// Positions and masses of the ring lattice, `n` particles in all.
#[derive(Clone, Debug)]
pub struct Lattice {
    /// With point symmetry the first n/2 are the integrated particles and particle i + n/2 is
    /// at exactly −`pos[i]`.
    pub pos: Vec<[f64; 2]>,
    pub mass: Vec<f64>,
    /// Ring spacing Δ, kpc.
    pub spacing: f64,
}

/// The ring counts for K rings starting `inner` = r_inner/Δ spacings from the centre, adjusted
/// one ring at a time, from the outside in and round again, to total exactly `n`.
fn ring_counts(n: usize, k: usize, inner: f64, step: usize) -> Option<Vec<usize>> {
    let mut counts: Vec<usize> = (0..k)
        .map(|i| {
            let want = 2.0 * PI * (inner + i as f64 + 0.5) / step as f64;
            (want.round() as usize).max(1) * step
        })
        .collect();
    let mut total: isize = counts.iter().sum::<usize>() as isize;
    let mut ring = k;
    while total != n as isize {
        ring = if ring == 0 { k - 1 } else { ring - 1 };
        if total > n as isize {
            if counts[ring] > step {
                counts[ring] -= step;
                total -= step as isize;
            } else if counts.iter().all(|&c| c <= step) {
                return None;
            }
        } else {
            counts[ring] += step;
            total += step as isize;
        }
    }
    Some(counts)
}

/// SplitMix64 (Steele, Lea & Flood 2014): a small, well-mixed generator, so that a seed gives the
/// same initial disc on every machine.
struct SplitMix64(u64);

impl SplitMix64 {
    /// A uniform number in the open interval (0, 1).
    fn open01(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
}

/// Particles drawn from square cells (centres `pos`, side `dx`, Σ `sigma` in M☉/kpc², bar-frame
/// velocities `vel`): about `n` of equal mass from the cells whose centre lies inside `radius`
/// (and, for a point-symmetric run, in the upper half plane, whose partners make the rest), each
/// cell given the whole number of particles its mass carries forward (error diffusion along the
/// cells, so the mass is kept to one particle's), each at a random point of its cell with the
/// cell's velocity and Σ. How `barflow run --from-grid` turns a grid snapshot into SPH particles.
#[allow(clippy::too_many_arguments)] // the cells, their size, and how many particles from where
pub fn particles_from_cells(
    pos: &[[f64; 2]],
    sigma: &[f64],
    vel: &[[f64; 2]],
    dx: f64,
    radius: f64,
    n: usize,
    upper_half: bool,
    seed: u64,
) -> ParticleState {
    // The part of each cell's height that is drawn from: with point symmetry only y > 0, so a
    // cell across the axis (odd cell counts) gives its upper part and its partners the rest.
    let rows = |k: usize| {
        let (lo, hi) = (pos[k][1] - 0.5 * dx, pos[k][1] + 0.5 * dx);
        if upper_half {
            (lo.max(0.0), hi)
        } else {
            (lo, hi)
        }
    };
    let take = |k: usize| pos[k][0].hypot(pos[k][1]) < radius && rows(k).1 > rows(k).0;
    let cell_mass = |k: usize| sigma[k] * dx * (rows(k).1 - rows(k).0);
    let total: f64 = (0..pos.len()).filter(|&k| take(k)).map(cell_mass).sum();
    let mut out = ParticleState::default();
    if !total.is_finite() || total <= 0.0 || n == 0 {
        return out;
    }
    let m = total / n as f64;
    let mut rng = SplitMix64(seed);
    let mut carried = 0.0;
    for k in (0..pos.len()).filter(|&k| take(k)) {
        carried += cell_mass(k) / m;
        let count = carried.round().max(0.0);
        carried -= count;
        let (lo, hi) = rows(k);
        for _ in 0..count as usize {
            let x = pos[k][0] + (rng.open01() - 0.5) * dx;
            let y = lo + rng.open01() * (hi - lo);
            out.pos.push([x, y]);
            out.vel.push(vel[k]);
            out.mass.push(m);
            out.sigma.push(sigma[k]);
        }
    }
    out
}

/// A uniform disc of `n` particles (even if `point_symmetric`) and surface density `sigma0`
/// (M☉/kpc²) between `r_inner` and `r_disk` (kpc; `r_inner` < `r_disk`); `seed` = 0 gives the
/// lattice itself, a seed > 0 one random placement within the lattice cells.
pub fn ring_lattice(n: usize, r_inner: f64, r_disk: f64, sigma0: f64, point_symmetric: bool, seed: u64) -> Lattice {
    let step = if point_symmetric { 2 } else { 1 };
    // n ≈ π(r_disk² − r_inner²)/Δ² particles in K = (r_disk − r_inner)/Δ rings.
    let width = r_disk - r_inner;
    let k_ideal = (n as f64 * width / (PI * (r_disk + r_inner))).sqrt();
    let k = (k_ideal.round() as usize).max(1);
    let spacing = width / k as f64;
    let counts = ring_counts(n, k, r_inner / spacing, step).expect("enough rings for the particle number");
    let golden = PI * (3.0 - 5f64.sqrt());
    let mut rng = (seed > 0).then_some(SplitMix64(seed));
    let mut first = Vec::with_capacity(n);
    let mut second = Vec::with_capacity(n / 2);
    let mut m_first = Vec::with_capacity(n);
    for (i, &c) in counts.iter().enumerate() {
        let r = r_inner + (i as f64 + 0.5) * spacing;
        // Σ0 π((j + 1)² − j²)Δ² / n_k with j = r_inner/Δ + k: the annulus area, written so that a
        // full disc gives bitwise the masses it always had.
        let m = sigma0 * PI * (2.0 * (r_inner / spacing + i as f64) + 1.0) * spacing * spacing / c as f64;
        let phase = golden * i as f64;
        let half = if point_symmetric { c / 2 } else { c };
        for j in 0..half {
            let mut phi = phase + 2.0 * PI * j as f64 / c as f64;
            let mut r = r;
            if let Some(g) = rng.as_mut() {
                // Uniform in area over the cell: r² uniform between the ring's edges.
                let (a, b) = (r - 0.5 * spacing, r + 0.5 * spacing);
                r = (a * a + g.open01() * (b * b - a * a)).sqrt();
                phi += (g.open01() - 0.5) * 2.0 * PI / c as f64;
            }
            let p = [r * phi.cos(), r * phi.sin()];
            first.push(p);
            m_first.push(m);
            if point_symmetric {
                second.push([-p[0], -p[1]]);
            }
        }
    }
    let mut mass = m_first.clone();
    if point_symmetric {
        mass.extend_from_slice(&m_first);
        first.extend_from_slice(&second);
    }
    Lattice { pos: first, mass, spacing }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_count_mass_and_partners() {
        for (n, ps) in [(20000, true), (4000, true), (1001, false)] {
            let l = ring_lattice(n, 0.0, 6.0, 1e6, ps, 0);
            assert_eq!(l.pos.len(), n);
            let m: f64 = l.mass.iter().sum();
            let want = 1e6 * PI * 36.0;
            assert!((m - want).abs() < 1e-9 * want, "{m} vs {want}");
            assert!(l.pos.iter().all(|p| p[0].hypot(p[1]) < 6.0));
            if ps {
                let h = n / 2;
                for i in 0..h {
                    assert_eq!(l.pos[i + h], [-l.pos[i][0], -l.pos[i][1]]);
                    assert_eq!(l.mass[i + h], l.mass[i]);
                }
            }
        }
    }

    #[test]
    fn an_annulus_holds_sigma0_between_its_radii() {
        // Σ0 on average in every ring, nothing inside r_inner, particles spaced by Δ along every
        // ring as across them, and point-symmetric partners; with and without point symmetry.
        for (n, r_in, r_d, ps) in [(20000, 2.0, 6.0, true), (20000, 2.04, 6.0, true), (3001, 1.0, 6.0, false)] {
            let l = ring_lattice(n, r_in, r_d, 1e6, ps, 0);
            assert_eq!(l.pos.len(), n);
            let m: f64 = l.mass.iter().sum();
            let want = 1e6 * PI * (r_d * r_d - r_in * r_in);
            assert!((m - want).abs() < 1e-9 * want, "{m} vs {want}");
            let r: Vec<f64> = l.pos.iter().map(|p| p[0].hypot(p[1])).collect();
            assert!(r.iter().all(|&r| r > r_in && r < r_d));
            let mut radii: Vec<f64> = r.clone();
            radii.sort_by(f64::total_cmp);
            radii.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            let step = if ps { 2.0 } else { 1.0 };
            for &rk in &radii {
                let on_ring = |x: &&f64| (**x - rk).abs() < 1e-9;
                // The mass in [R − Δ/2, R + Δ/2] is Σ0 times its area.
                let mk: f64 = r.iter().zip(&l.mass).filter(|(r, _)| on_ring(r)).map(|(_, m)| m).sum();
                let area = 2.0 * PI * rk * l.spacing;
                assert!((mk / (1e6 * area) - 1.0).abs() < 1e-9, "ring at {rk}: {mk} vs {}", 1e6 * area);
                // n_k ≈ 2πR_k/Δ: rounding K to a whole number changes the density by up to 1/K,
                // and the rings share the correction to exactly n.
                let nk = r.iter().filter(on_ring).count() as f64;
                let ideal = 2.0 * PI * rk / l.spacing;
                let k = (r_d - r_in) / l.spacing;
                let tol = ideal * 1.5 / k + 2.0 * step;
                assert!((nk - ideal).abs() <= tol, "ring at {rk}: {nk} particles, 2πR/Δ = {ideal:.1}");
            }
            if ps {
                let h = n / 2;
                assert!((0..h).all(|i| l.pos[i + h] == [-l.pos[i][0], -l.pos[i][1]] && l.mass[i + h] == l.mass[i]));
            }
        }
    }

    #[test]
    fn a_seed_moves_each_particle_within_its_lattice_cell() {
        for (n, r_in, ps) in [(4000, 0.0, true), (3001, 1.0, false)] {
            let lat = ring_lattice(n, r_in, 6.0, 1e6, ps, 0);
            let a = ring_lattice(n, r_in, 6.0, 1e6, ps, 1);
            let b = ring_lattice(n, r_in, 6.0, 1e6, ps, 2);
            assert_eq!(a.mass, lat.mass);
            assert_eq!(a.pos, ring_lattice(n, r_in, 6.0, 1e6, ps, 1).pos, "a seed gives one disc");
            assert!(a.pos.iter().zip(&b.pos).all(|(p, q)| p != q), "seeds give different discs");
            let d = lat.spacing;
            // Ring sizes, from the lattice's radii.
            let ring_r: Vec<f64> = lat.pos.iter().map(|p| p[0].hypot(p[1])).collect();
            for (k, (p, q)) in lat.pos.iter().zip(&a.pos).enumerate() {
                let rk = ring_r[k];
                let nk = ring_r.iter().filter(|&&r| (r - rk).abs() < 1e-9).count() as f64;
                let r = q[0].hypot(q[1]);
                assert!(r > rk - 0.5 * d && r < rk + 0.5 * d, "particle {k}: r = {r}, ring {rk} ± {}", 0.5 * d);
                let dphi = (q[1].atan2(q[0]) - p[1].atan2(p[0]) + 3.0 * PI).rem_euclid(2.0 * PI) - PI;
                assert!(dphi.abs() <= PI / nk + 1e-12, "particle {k}: moved {dphi} rad, cell ±{}", PI / nk);
            }
            if ps {
                let h = n / 2;
                assert!((0..h).all(|i| a.pos[i + h] == [-a.pos[i][0], -a.pos[i][1]]));
            }
        }
    }

    /// Cells of a known Σ(x, y) give particles whose number per cell follows the cell's mass
    /// and whose total mass is the cells' (to one particle's), all inside the radius and, for
    /// a point-symmetric run, in the upper half plane.
    #[test]
    fn particles_drawn_from_cells_carry_the_cells_mass() {
        let (nc, half) = (40, 4.0);
        let dx = 2.0 * half / nc as f64;
        let mut pos = Vec::new();
        let mut sigma = Vec::new();
        for j in 0..nc {
            for i in 0..nc {
                let c = |k: usize| -half + (k as f64 + 0.5) * dx;
                pos.push([c(i), c(j)]);
                sigma.push(1e6 * (1.0 + c(i).abs()));
            }
        }
        let vel: Vec<[f64; 2]> = pos.iter().map(|p| [-p[1], p[0]]).collect();
        for upper in [false, true] {
            let f = particles_from_cells(&pos, &sigma, &vel, dx, 3.0, 5000, upper, 7);
            let inside = |k: usize| pos[k][0].hypot(pos[k][1]) < 3.0 && (!upper || pos[k][1] > 0.0);
            let want: f64 = (0..pos.len()).filter(|&k| inside(k)).map(|k| sigma[k] * dx * dx).sum();
            let got: f64 = f.mass.iter().sum();
            assert!((got - want).abs() <= 1.0001 * f.mass[0], "{upper}: {got:e} against {want:e}");
            assert!((f.pos.len() as f64 - 5000.0).abs() <= 1.0, "{}", f.pos.len());
            for (p, v) in f.pos.iter().zip(&f.vel) {
                let k = pos
                    .iter()
                    .position(|c| (c[0] - p[0]).abs() <= 0.5 * dx && (c[1] - p[1]).abs() <= 0.5 * dx)
                    .unwrap();
                assert!(inside(k) && *v == vel[k], "{p:?} from cell {k}");
            }
            // The denser cells (|x| > 1.6, a cell edge, where Σ > 2.6e6) hold their share.
            let dense = f.pos.iter().filter(|p| p[0].abs() > 1.6).count() as f64;
            let dense_mass: f64 =
                (0..pos.len()).filter(|&k| inside(k) && pos[k][0].abs() > 1.6).map(|k| sigma[k] * dx * dx).sum();
            assert!((dense * f.mass[0] - dense_mass).abs() < 0.01 * dense_mass, "{dense} particles");
        }
    }

    /// With an odd number of cells a row lies across y = 0: for a point-symmetric run it gives
    /// its upper half, so the drawn particles hold half the mass inside the radius (their
    /// partners the other half), all strictly above the axis.
    #[test]
    fn a_row_across_the_axis_gives_its_upper_half() {
        let (nc, half) = (41, 4.1);
        let dx = 2.0 * half / nc as f64;
        let c = |k: usize| -half + (k as f64 + 0.5) * dx;
        let pos: Vec<[f64; 2]> = (0..nc * nc).map(|k| [c(k % nc), c(k / nc)]).collect();
        let sigma = vec![1e6; pos.len()];
        let vel = vec![[0.0; 2]; pos.len()];
        let f = particles_from_cells(&pos, &sigma, &vel, dx, 3.0, 3000, true, 3);
        let all: f64 = pos.iter().filter(|p| p[0].hypot(p[1]) < 3.0).count() as f64 * 1e6 * dx * dx;
        let got: f64 = f.mass.iter().sum();
        assert!((got - 0.5 * all).abs() <= 1.0001 * f.mass[0], "{got:e} against half of {all:e}");
        assert!(f.pos.iter().all(|p| p[1] > 0.0));
        // The row across the axis holds its share: half a row's particles.
        let middle = f.pos.iter().filter(|p| p[1] < 0.5 * dx).count() as f64;
        let want =
            pos.iter().filter(|p| p[1].abs() < 0.1 * dx && p[0].hypot(p[1]) < 3.0).count() as f64 * 0.5 * 1e6 * dx * dx
                / f.mass[0];
        assert!((middle - want).abs() <= 2.0, "{middle} particles in the middle row's upper half, want {want:.1}");
    }

    #[test]
    fn the_jitter_is_uniform_in_area() {
        // In the innermost ring, whose cell is the disc r < Δ, uniform area means ⟨(r/Δ)²⟩ = 1/2
        // (uniform in r would give 1/3). Over 300 seeds, about 1800 particles: σ ≈ 0.007.
        let (mut sum, mut count) = (0.0, 0.0);
        for seed in 1..=300 {
            let l = ring_lattice(2000, 0.0, 6.0, 1e6, false, seed);
            for p in &l.pos {
                let u = (p[0] * p[0] + p[1] * p[1]) / (l.spacing * l.spacing);
                if u < 1.0 {
                    sum += u;
                    count += 1.0;
                }
            }
        }
        let mean = sum / count;
        assert!(count > 1000.0 && (mean - 0.5).abs() < 0.03, "⟨(r/Δ)²⟩ = {mean} over {count} particles");
    }
}
