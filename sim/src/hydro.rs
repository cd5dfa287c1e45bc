//! The SPH equations of the scheme, all in one place (Section 3): surface density eq. (7) with the
//! symmetrized kernel eq. (11), smoothing lengths eqs. (10) and (12), the isothermal momentum
//! equation eq. (13) with the Monaghan–Gingold viscosity eqs. (14)–(15) and the optional Balsara
//! switch eqs. (16)–(17).
//!
//! Every function works on one particle ("slot" s of the neighbour tree) and its neighbour list,
//! reading neighbours from slot-ordered arrays; the caller runs them in parallel over the active
//! particles. Each result depends only on its inputs, in a fixed neighbour order, so results do
//! not depend on the number of threads.

use crate::float::fmin;
use crate::kernel::w_sym_and_grad;

/// One slot of the neighbour tree: what a neighbour contributes, in one 64-byte cache line
/// (point-symmetric partners have their own slots).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct Slot {
    pub pos: [f64; 2],
    /// Velocity predicted to the current time.
    pub vel: [f64; 2],
    pub h: f64,
    /// 1/h.
    pub hinv: f64,
    pub mass: f64,
    pub sigma: f64,
}

impl Slot {
    pub fn new(pos: [f64; 2], vel: [f64; 2], h: f64, mass: f64, sigma: f64) -> Self {
        Slot { pos, vel, h, hinv: 1.0 / h, mass, sigma }
    }
}

/// Slot-ordered neighbour data.
pub type Slots = Vec<Slot>;

/// Constants of the momentum equation.
#[derive(Clone, Copy, Debug)]
pub struct HydroParams {
    /// Sound speed c_s, km/s.
    pub cs: f64,
    /// α and β of eq. (14).
    pub alpha: f64,
    pub beta: f64,
    /// η/h_ij of eq. (15).
    pub eta: f64,
    pub balsara: bool,
    pub pressure: bool,
    /// Beyond r_cut the pressure force is zero (Section 2.2), kpc.
    pub r_cut: f64,
}

/// Density-pass results for one particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DensityOut {
    /// Σ_i, M☉/kpc².
    pub sigma: f64,
    /// Neighbours within 2h_i, the particle itself included (N_i of eq. 12).
    pub n_ngb: u32,
    /// ⟨∇·v⟩_i, km/s/kpc.
    pub divv: f64,
    /// |⟨∇×v⟩_i|, km/s/kpc.
    pub curlv: f64,
}

/// Running sums of [`density`] over neighbours.
#[derive(Clone, Copy, Debug, Default)]
pub struct DensityAcc {
    sigma: f64,
    n: u32,
    div: f64,
    curl: f64,
}

impl DensityAcc {
    /// Add neighbour `o` of particle `me`, with dx = x_me − x_o and r² = |dx|².
    #[inline(always)]
    pub fn add(&mut self, me: &Slot, o: &Slot, dx: f64, dy: f64, r2: f64) {
        self.add_grad(me, o, dx, dy, r2);
    }

    /// As [`DensityAcc::add`], returning the pair's gradient factor g (∇_i W̄_ij = g (r_i − r_j)).
    /// One term of eq. (7) with the symmetrized kernel of eq. (11), of the neighbour count N_i
    /// of eq. (12) (within 2h_i), and of the ∇·v and ∇×v sums behind eq. (17) (and the shock flag and the time step).
    #[inline(always)]
    pub fn add_grad(&mut self, me: &Slot, o: &Slot, dx: f64, dy: f64, r2: f64) -> f64 {
        let r = r2.sqrt();
        let (w, g) = w_sym_and_grad(r, me.hinv, o.hinv);
        self.sigma += o.mass * w;
        if r2 < 4.0 * me.h * me.h {
            self.n += 1;
        }
        let gm = o.mass * g;
        let dvx = o.vel[0] - me.vel[0];
        let dvy = o.vel[1] - me.vel[1];
        self.div += gm * (dvx * dx + dvy * dy);
        self.curl += gm * (dvx * dy - dvy * dx);
        g
    }

    pub fn finish(self) -> DensityOut {
        DensityOut {
            sigma: self.sigma,
            n_ngb: self.n,
            divv: self.div / self.sigma,
            curlv: (self.curl / self.sigma).abs(),
        }
    }
}

/// eq. (7) with the symmetrized kernel eq. (11): Σ_i = Σ_j m_j W̄(r_i − r_j, h_i, h_j), the
/// particle itself included; and the SPH velocity divergence and curl used by eq. (17) and the
/// time step: ⟨∇·v⟩_i = Σ_j m_j (v_j − v_i)·∇_i W̄_ij / Σ_i, likewise for the curl.
#[inline]
pub fn density(sl: &[Slot], s: usize, ngb: &[u32]) -> DensityOut {
    let me = sl[s];
    let mut acc = DensityAcc::default();
    for &j in ngb {
        let o = &sl[j as usize];
        let dx = me.pos[0] - o.pos[0];
        let dy = me.pos[1] - o.pos[1];
        acc.add(&me, o, dx, dy, dx * dx + dy * dy);
    }
    acc.finish()
}

/// eq. (10): h_i = ζ √(m_i / Σ_i).
#[inline]
pub fn h_from_density(zeta: f64, m: f64, sigma: f64) -> f64 {
    zeta * (m / sigma).sqrt()
}

/// eq. (12): h^(n+1) = √(N0 / N^(n)) h^(n), with N0 = 4πζ². The factor is kept within
/// [1/2, 2] so that one step with an unusual count cannot move h far.
#[inline]
pub fn h_update(h: f64, n0: f64, n_ngb: u32) -> f64 {
    h * (n0 / f64::from(n_ngb.max(1))).sqrt().clamp(0.5, 2.0)
}

/// The desired neighbour number N0 = 4πζ² of eq. (12).
pub fn n0(zeta: f64) -> f64 {
    4.0 * std::f64::consts::PI * zeta * zeta
}

/// eq. (17): f_i = |∇·v| / (|∇·v| + |∇×v| + 0.0001 c_s/h).
#[inline]
pub fn balsara_f(divv: f64, curlv: f64, cs: f64, h: f64) -> f64 {
    let d = divv.abs();
    d / (d + curlv.abs() + 1e-4 * cs / h)
}

/// Force-pass results for one particle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceOut {
    /// Hydrodynamic acceleration, (km/s)²/kpc.
    pub acc: [f64; 2],
    /// max_j |μ_ij| over approaching neighbours (for the signal speed), km/s.
    pub mu_max: f64,
}

/// eq. (13) for an isothermal gas, P = c_s²Σ so P/Σ² = c_s²/Σ:
/// dv_i/dt = −Σ_j m_j (c_s²/Σ_i + c_s²/Σ_j + Q_ij) ∇_i W̄(r_i − r_j, h_i, h_j),
/// with Q_ij of eq. (14), μ_ij of eq. (15) and, if on, the Balsara factor ½(f_i + f_j) of eqs. (16)–(17).
/// Beyond r_cut the pressure terms of particle i are zero (Section 2.2); viscosity stays.
#[inline]
/// `grads[k]`, if given, is the kernel gradient factor g of `ngb[k]` from the density pass
/// ([`DensityAcc::add_grad`]), so that the kernel is not evaluated twice.
pub fn force(
    sl: &[Slot],
    fbal: Option<&[f64]>,
    s: usize,
    ngb: &[u32],
    grads: Option<&[f64]>,
    p: &HydroParams,
) -> ForceOut {
    let me = &sl[s];
    let (xi, vi, hi, si) = (me.pos, me.vel, me.h, me.sigma);
    let fi = fbal.map(|f| f[s]).unwrap_or(1.0);
    let c2 = p.cs * p.cs;
    let press = p.pressure && xi[0] * xi[0] + xi[1] * xi[1] <= p.r_cut * p.r_cut;
    let pi = if press { c2 / si } else { 0.0 };
    let visc = p.alpha > 0.0 || p.beta > 0.0;
    let eta2 = p.eta * p.eta;
    let (mut ax, mut ay, mut mu_max) = (0.0, 0.0, 0.0f64);
    for (k, &j) in ngb.iter().enumerate() {
        if j as usize == s {
            continue;
        }
        let o = &sl[j as usize];
        let dx = xi[0] - o.pos[0];
        let dy = xi[1] - o.pos[1];
        let r2 = dx * dx + dy * dy;
        let hj = o.h;
        let sj = o.sigma;
        let mut term = if press { pi + c2 / sj } else { 0.0 };
        if visc {
            let dvx = vi[0] - o.vel[0];
            let dvy = vi[1] - o.vel[1];
            // eq. (14): viscosity only for approaching pairs, (r_i − r_j)·(v_i − v_j) ≤ 0; μ is
            // computed for every pair and clamped, as half of the pairs approach and a branch
            // would mispredict.
            let vr = fmin(dx * dvx + dy * dvy, 0.0);
            let hij = 0.5 * (hi + hj);
            // eq. (15): μ_ij = h_ij r_ij·v_ij / (r_ij² + η²), η = 0.1 h_ij.
            let mu = hij * vr / (r2 + eta2 * hij * hij);
            let sij = 0.5 * (si + sj);
            let mut q = (-p.alpha * p.cs * mu + p.beta * mu * mu) / sij;
            if let Some(f) = fbal {
                // eq. (16)
                q *= 0.5 * (fi + f[j as usize]);
            }
            term += q;
            mu_max = mu_max.max(-mu);
        }
        let gk = match grads {
            Some(g) => g[k],
            None => w_sym_and_grad(r2.sqrt(), me.hinv, o.hinv).1,
        };
        let g = o.mass * term * gk;
        ax -= g * dx;
        ay -= g * dy;
    }
    ForceOut { acc: [ax, ay], mu_max }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbours::Tree;

    /// A periodic-free square lattice patch: spacing d, mass Σ0 d², with random velocities.
    fn lattice(n: usize, d: f64, hex: bool) -> Slots {
        let mut sl = Slots::new();
        let m = if hex { d * d * 3f64.sqrt() / 2.0 } else { d * d };
        for i in 0..n {
            for j in 0..n {
                let x = if hex { (i as f64 + 0.5 * (j % 2) as f64) * d } else { i as f64 * d };
                let y = if hex { j as f64 * d * 3f64.sqrt() / 2.0 } else { j as f64 * d };
                let k = (i * 31 + j * 17) % 13;
                let vel = [k as f64 - 6.0, (k * 7 % 13) as f64 - 6.0];
                sl.push(Slot::new([x, y], vel, 1.2 * m.sqrt(), m * 1e6, 1e6));
            }
        }
        sl
    }

    fn neighbours(sl: &Slots) -> (Tree, Vec<Vec<u32>>) {
        let mut t = Tree::default();
        let pos: Vec<[f64; 2]> = sl.iter().map(|o| o.pos).collect();
        t.sort(&pos);
        // The tree works in slot order: a permuted copy.
        let mut ps: Slots = t.order.iter().map(|&i| sl[i as usize]).collect();
        t.refit(&mut ps);
        let lists = (0..sl.len())
            .map(|i| {
                let mut out = Vec::new();
                t.query(sl[i].pos, sl[i].h, &mut out);
                out.iter().map(|&s| t.order[s as usize]).collect()
            })
            .collect();
        (t, lists)
    }

    #[test]
    fn uniform_lattice_density_within_one_percent() {
        // Σ0 = 1 Msun/pc² on square and hexagonal lattices, h from eq. (10) with ζ = 1.2,
        // interior particles only (more than 2h from the edge).
        for hex in [false, true] {
            let sl = lattice(30, 0.1, hex);
            let (_, lists) = neighbours(&sl);
            let mut worst: f64 = 0.0;
            for i in 0..sl.len() {
                let p = sl[i].pos;
                let inner = p[0] > 0.6 && p[0] < 2.3 && p[1] > 0.6 && p[1] < 2.0;
                if inner {
                    let d = density(&sl, i, &lists[i]);
                    worst = worst.max((d.sigma / 1e6 - 1.0).abs());
                    // Eq. (10)'s h holds eq. (12)'s N0 = 4πζ² neighbours within 2h, up to
                    // the lattice's discreteness (a few points on the circle's rim).
                    let n = f64::from(d.n_ngb);
                    assert!((n - n0(1.2)).abs() <= 3.0, "hex {hex}: {n} neighbours, N0 = {}", n0(1.2));
                }
            }
            eprintln!("lattice (hex {hex}): worst |Σ/Σ0 − 1| = {worst:.2e}");
            assert!(worst < 0.01, "hex {hex}: worst relative density error {worst}");
        }
    }

    #[test]
    fn pair_forces_are_antisymmetric() {
        // Unequal masses, h, Σ and random velocities: Σ_i m_i a_i vanishes to rounding.
        let mut sl = lattice(16, 0.1, false);
        for (i, o) in sl.iter_mut().enumerate() {
            let k = ((i * 7919) % 101) as f64 / 101.0;
            o.pos[0] += 0.03 * (k - 0.5);
            o.mass *= 1.0 + 0.5 * k;
            o.h *= 0.8 + 0.5 * k;
            o.hinv = 1.0 / o.h;
        }
        let (_, lists) = neighbours(&sl);
        for i in 0..sl.len() {
            sl[i].sigma = density(&sl, i, &lists[i]).sigma;
        }
        let p = HydroParams { cs: 15.0, alpha: 1.0, beta: 2.0, eta: 0.1, balsara: false, pressure: true, r_cut: 1e9 };
        let (mut px, mut py, mut scale) = (0.0, 0.0, 0.0);
        for i in 0..sl.len() {
            let f = force(&sl, None, i, &lists[i], None, &p);
            px += sl[i].mass * f.acc[0];
            py += sl[i].mass * f.acc[1];
            scale += sl[i].mass * f.acc[0].hypot(f.acc[1]);
        }
        assert!(scale > 0.0);
        assert!(px.abs() < 1e-12 * scale && py.abs() < 1e-12 * scale, "net {px}, {py} of {scale}");
    }

    #[test]
    fn divergence_and_curl_of_linear_fields() {
        let mut sl = lattice(20, 0.1, true);
        for o in sl.iter_mut() {
            let [x, y] = o.pos;
            o.vel = [3.0 * x - 5.0 * y, 5.0 * x + 2.0 * y]; // div 5, curl 10
        }
        let (_, lists) = neighbours(&sl);
        let mut checked = 0;
        for i in 0..sl.len() {
            let p = sl[i].pos;
            if p[0] > 0.6 && p[0] < 1.4 && p[1] > 0.6 && p[1] < 1.0 {
                checked += 1;
                let d = density(&sl, i, &lists[i]);
                // For v = A r the SPH estimates are the lattice's kernel moments
                // M_ab = Σ_j m_j g_ij d_a d_b (d = r_i − r_j, ∇_i W̄_ij = g_ij d) contracted with A:
                // ∇·v = −(A_xx M_xx + A_yy M_yy + (A_xy + A_yx) M_xy)/Σ_i and
                // ∇×v = −(A_yx M_xx − A_xy M_yy + (A_yy − A_xx) M_xy)/Σ_i, here with A = [[3, −5],
                // [5, 2]]. On a lattice the moments are −Σ_i (1 + 2.7%) δ_ab (h = 1.12 d), so the
                // estimates are exact to that factor. The moments are summed here from the same
                // kernel and neighbours, so the 1e-10 check is of the velocity terms' contraction
                // (which difference, which component, which sign); the 3.5% bounds are of the kernel.
                let (mut mxx, mut myy, mut mxy) = (0.0, 0.0, 0.0);
                for &j in &lists[i] {
                    let o = &sl[j as usize];
                    let [dx, dy] = [p[0] - o.pos[0], p[1] - o.pos[1]];
                    let g = crate::kernel::w_sym_and_grad(dx.hypot(dy), sl[i].hinv, o.hinv).1;
                    (mxx, myy, mxy) =
                        (mxx + o.mass * g * dx * dx, myy + o.mass * g * dy * dy, mxy + o.mass * g * dx * dy);
                }
                let div = -(3.0 * mxx + 2.0 * myy) / d.sigma;
                let curl = -(5.0 * mxx + 5.0 * myy - mxy) / d.sigma;
                assert!((d.divv - div).abs() < 1e-10 * div.abs(), "div {} against {div}", d.divv);
                assert!(curl > 0.0 && (d.curlv - curl).abs() < 1e-10 * curl, "curl {} against {curl}", d.curlv);
                assert!((d.divv / 5.0 - 1.0).abs() < 0.035, "div {}", d.divv);
                assert!((d.curlv / 10.0 - 1.0).abs() < 0.035, "curl {}", d.curlv);
                assert!((d.divv / d.curlv - 0.5).abs() < 1e-4, "div/curl {}", d.divv / d.curlv);
                // eq. (17): f = 1/3 but for its 1e-4 c_s/h term, here −2.9e-4.
                let f = balsara_f(d.divv, d.curlv, 15.0, sl[i].h);
                assert!((f - 5.0 / 15.0).abs() < 1e-3, "f {f}");
            }
        }
        assert!(checked > 20, "only {checked} interior particles checked");
    }

    /// ∇_i W̄(r_i − r_j, h_i, h_j) of eq. (11) with W of eq. (8), from the kernel module's radial
    /// derivative (itself checked against finite differences of eq. 8).
    fn grad_sym(d: [f64; 2], hi: f64, hj: f64) -> [f64; 2] {
        let r = d[0].hypot(d[1]);
        let dw = 0.5 * (crate::kernel::dw_dr(r, hi) + crate::kernel::dw_dr(r, hj));
        [dw * d[0] / r, dw * d[1] / r]
    }

    #[test]
    fn one_pair_follows_eqs_7_and_11_to_15_written_out() {
        // Two particles with unequal m, h and Σ, 1.3 h_i apart (u_i and u_j in different branches
        // of eq. 8). Every term of eqs. (13)-(15) is written out here from the paper.
        let (hi, hj, si, sj, mi, mj, cs) = (0.1, 0.16, 2.0e6, 3.5e6, 1.0e4, 2.5e4, 15.0);
        let (alpha, beta) = (1.0, 2.0); // the paper's, after eq. (15)
        let d: [f64; 2] = [0.12, -0.05]; // r_i − r_j
        let r = d[0].hypot(d[1]);
        let k = |r: f64, h: f64| crate::kernel::w(r, h);
        for (vi, vj, r_cut, balsara) in [
            ([-30.0, 10.0], [20.0, -5.0], 1e9, None), // approaching: (r_i − r_j)·(v_i − v_j) < 0
            ([30.0, -10.0], [-20.0, 5.0], 1e9, None), // receding: Q_ij = 0
            ([-30.0, 10.0], [20.0, -5.0], 0.05, None), // particle i beyond r_cut: viscosity only
            ([-30.0, 10.0], [20.0, -5.0], 1e9, Some([0.3, 0.8])), // eq. (16)
        ] {
            let sl = vec![Slot::new([0.2 + d[0], 0.1 + d[1]], vi, hi, mi, si), Slot::new([0.2, 0.1], vj, hj, mj, sj)];
            let p = HydroParams { cs, alpha, beta, eta: 0.1, balsara: balsara.is_some(), pressure: true, r_cut };
            let fb: Option<Vec<f64>> = balsara.map(|f| f.to_vec());
            let out = force(&sl, fb.as_deref(), 0, &[0, 1], None, &p);
            let v = [vi[0] - vj[0], vi[1] - vj[1]];
            let rv = d[0] * v[0] + d[1] * v[1];
            let (hij, sij) = (0.5 * (hi + hj), 0.5 * (si + sj));
            // eq. (15) with η = 0.1 h_ij; eq. (14); eq. (16).
            let mu = hij * rv / (r * r + (0.1 * hij).powi(2));
            let mut q = if rv <= 0.0 { (-alpha * cs * mu + beta * mu * mu) / sij } else { 0.0 };
            if let Some(f) = balsara {
                q *= 0.5 * (f[0] + f[1]);
            }
            // eq. (13) with P = c_s² Σ; beyond r_cut (0.05 kpc here) the pressure of i is off.
            let pressure = if r_cut > 1.0 { cs * cs / si + cs * cs / sj } else { 0.0 };
            let g = grad_sym(d, hi, hj);
            let want = [-mj * (pressure + q) * g[0], -mj * (pressure + q) * g[1]];
            let scale = want[0].hypot(want[1]);
            assert!(
                (out.acc[0] - want[0]).hypot(out.acc[1] - want[1]) < 1e-12 * scale,
                "v_i {vi:?}, r_cut {r_cut}, Balsara {balsara:?}: {:?} vs eq. (13) {want:?}",
                out.acc
            );
            let mu_max = if rv <= 0.0 { -mu } else { 0.0 };
            assert!((out.mu_max - mu_max).abs() < 1e-12 * mu.abs(), "max |mu| {} vs {mu_max}", out.mu_max);
            // eq. (7) with eq. (11): the particle itself and its neighbour.
            let dens = density(&sl, 0, &[0, 1]);
            let sigma = mi * k(0.0, hi) + mj * 0.5 * (k(r, hi) + k(r, hj));
            assert!((dens.sigma - sigma).abs() < 1e-12 * sigma, "Σ_i {} vs eqs. (7), (11) {sigma}", dens.sigma);
            assert_eq!(dens.n_ngb, 2, "both within 2 h_i");
        }
    }
}
