//! The isothermal shock tube against the exact Riemann solution, with a convergence study.

use crate::hydro::{self, HydroParams, Slot};
use crate::neighbours::Tree;

/// The exact isothermal Riemann solution (sound speed c) for left/right states at rest,
/// Σ_L > Σ_R: a left rarefaction and a right shock. Returns (Σ, u) at x/t = xi.
struct Riemann {
    c: f64,
    sl: f64,
    sr: f64,
    s_star: f64,
    u_star: f64,
}

impl Riemann {
    fn new(c: f64, sl: f64, sr: f64) -> Self {
        // f_L(Σ) + f_R(Σ) = 0 with f(Σ; Σ_K) = c ln(Σ/Σ_K) (rarefaction) or
        // c (Σ − Σ_K)/√(Σ Σ_K) (shock); solved by bisection on ln Σ.
        let f = |s: f64, k: f64| if s <= k { c * (s / k).ln() } else { c * (s - k) / (s * k).sqrt() };
        let (mut lo, mut hi) = (sr, sl);
        for _ in 0..200 {
            let mid = (lo * hi).sqrt();
            if f(mid, sl) + f(mid, sr) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let s_star = (lo * hi).sqrt();
        let u_star = 0.5 * (f(s_star, sr) - f(s_star, sl));
        Riemann { c, sl, sr, s_star, u_star }
    }

    fn at(&self, xi: f64) -> (f64, f64) {
        let c = self.c;
        let shock = self.s_star * self.u_star / (self.s_star - self.sr);
        if xi <= -c {
            (self.sl, 0.0)
        } else if xi <= self.u_star - c {
            let u = xi + c;
            (self.sl * (-u / c).exp(), u)
        } else if xi <= shock {
            (self.s_star, self.u_star)
        } else {
            (self.sr, 0.0)
        }
    }
}

/// A 2D tube x ∈ [−½, ½], periodic in y with width `w`, Σ_L = 4 Σ_R, equal masses (left
/// spacing d, right 2d), c_s = 1. Particles beyond |x| > 0.42 are held fixed (walls). Runs
/// eqs. (7), (12), (13)–(15) with a global KDK step to t = 0.15 and returns the volume-weighted
/// L1 errors of Σ/Σ_L and u/c over |x| < 0.3.
fn shock_tube(d: f64) -> (f64, f64) {
    let (c, sl) = (1.0, 1.0);
    let w = 16.0 * d;
    let mut pos = Vec::new();
    let mut x = -0.5 + 0.5 * d;
    while x < 0.0 {
        for j in 0..16 {
            pos.push([x, (j as f64 + 0.5) * d]);
        }
        x += d;
    }
    let mut x = 0.5 * 2.0 * d;
    while x < 0.5 {
        for j in 0..8 {
            pos.push([x, (j as f64 + 0.5) * 2.0 * d + 0.5 * d * ((x / (2.0 * d)) as usize % 2) as f64]);
        }
        x += 2.0 * d;
    }
    let n = pos.len();
    let m = sl * d * d;
    let mut vel = vec![[0.0f64; 2]; n];
    let mut h: Vec<f64> = pos.iter().map(|p| if p[0] < 0.0 { 1.2 * d } else { 2.4 * d }).collect();
    let mut sigma = vec![0.0; n];
    let hp = HydroParams { cs: c, alpha: 1.0, beta: 2.0, eta: 0.1, balsara: false, pressure: true, r_cut: 1e9 };
    let n0 = hydro::n0(1.2);
    let fixed: Vec<bool> = pos.iter().map(|p| p[0].abs() > 0.42).collect();
    // Forces with periodic ghosts in y; returns (accelerations, Σ, neighbour counts).
    let forces = |pos: &[[f64; 2]], vel: &[[f64; 2]], h: &[f64], sigma_in: Option<&[f64]>| {
        let hmax = h.iter().cloned().fold(0.0, f64::max);
        let mut sl = Vec::new();
        let mut owner = Vec::new();
        for i in 0..pos.len() {
            for shift in [-w, 0.0, w] {
                let y = pos[i][1] + shift;
                if (-2.5 * hmax..w + 2.5 * hmax).contains(&y) {
                    let s = sigma_in.map(|s| s[i]).unwrap_or(1.0);
                    sl.push(Slot::new([pos[i][0], y], vel[i], h[i], m, s));
                    owner.push((i, shift == 0.0));
                }
            }
        }
        let mut tree = Tree::default();
        let p: Vec<[f64; 2]> = sl.iter().map(|o| o.pos).collect();
        tree.sort(&p);
        let mut slots: Vec<Slot> = tree.order.iter().map(|&k| sl[k as usize]).collect();
        tree.refit(&mut slots);
        let real: Vec<usize> = (0..slots.len()).filter(|&s| owner[tree.order[s] as usize].1).collect();
        let mut lists = vec![Vec::new(); slots.len()];
        let mut sig = vec![0.0; pos.len()];
        let mut nn = vec![0u32; pos.len()];
        for &s in &real {
            tree.query(slots[s].pos, slots[s].h, &mut lists[s]);
            let d = hydro::density(&slots, s, &lists[s]);
            let i = owner[tree.order[s] as usize].0;
            sig[i] = d.sigma;
            nn[i] = d.n_ngb;
        }
        for s in 0..slots.len() {
            slots[s].sigma = sig[owner[tree.order[s] as usize].0];
        }
        let mut acc = vec![[0.0; 2]; pos.len()];
        for &s in &real {
            let f = hydro::force(&slots, None, s, &lists[s], None, &hp);
            acc[owner[tree.order[s] as usize].0] = f.acc;
        }
        (acc, sig, nn)
    };
    // Settle h on the initial lattice with eq. (12) first.
    for _ in 0..3 {
        let (_, s, nn) = forces(&pos, &vel, &h, None);
        for i in 0..n {
            h[i] = hydro::h_update(h[i], n0, nn[i]);
        }
        sigma = s;
    }
    let dt = 0.25 * d / c;
    let steps = (0.15 / dt).round() as usize;
    let (mut acc, s, _) = forces(&pos, &vel, &h, Some(&sigma));
    sigma = s;
    for _ in 0..steps {
        for i in 0..n {
            if !fixed[i] {
                for k in 0..2 {
                    vel[i][k] += 0.5 * dt * acc[i][k];
                    pos[i][k] += dt * vel[i][k];
                }
                pos[i][1] = pos[i][1].rem_euclid(w);
            }
        }
        let pred: Vec<[f64; 2]> =
            (0..n).map(|i| [vel[i][0] + 0.5 * dt * acc[i][0], vel[i][1] + 0.5 * dt * acc[i][1]]).collect();
        let (a, s, nn) = forces(&pos, &pred, &h, Some(&sigma));
        acc = a;
        sigma = s;
        for i in 0..n {
            if !fixed[i] {
                for k in 0..2 {
                    vel[i][k] += 0.5 * dt * acc[i][k];
                }
            }
            h[i] = hydro::h_update(h[i], n0, nn[i]);
        }
    }
    let t = steps as f64 * dt;
    let exact = Riemann::new(c, sl, 0.25 * sl);
    let (mut e_s, mut e_u, mut vol) = (0.0, 0.0, 0.0);
    for i in 0..n {
        if pos[i][0].abs() < 0.3 {
            let (s_ex, u_ex) = exact.at(pos[i][0] / t);
            let dv = m / sigma[i];
            e_s += dv * (sigma[i] - s_ex).abs() / sl;
            e_u += dv * (vel[i][0] - u_ex).abs() / c;
            vol += dv;
        }
    }
    (e_s / vol, e_u / vol)
}

#[test]
fn isothermal_shock_tube_converges_to_the_exact_riemann_solution() {
    let exact = Riemann::new(1.0, 1.0, 0.25);
    // Self-check of the exact solution: the isothermal jump condition across the shock.
    let s = exact.s_star * exact.u_star / (exact.s_star - exact.sr);
    assert!(((s - exact.u_star) * s - 1.0).abs() < 1e-9, "(S − u*) S = c² for a right shock");
    let coarse = shock_tube(0.02);
    let fine = shock_tube(0.01);
    eprintln!(
        "shock tube L1 errors: d = 0.02: Σ {:.4}, u {:.4}; d = 0.01: Σ {:.4}, u {:.4} (Σ* = {:.4}, u* = {:.4})",
        coarse.0, coarse.1, fine.0, fine.1, exact.s_star, exact.u_star
    );
    // Thresholds from the convergence study (errors measured at d = 0.02, 0.01, 0.005 were
    // recorded in the README): the fine run must beat these, and refining must help.
    assert!(fine.0 < 0.025 && fine.1 < 0.05, "fine L1 errors {fine:?}");
    assert!(fine.0 < 0.8 * coarse.0 && fine.1 < 0.8 * coarse.1, "errors must fall: {coarse:?} -> {fine:?}");
}

/// The convergence study behind the thresholds above (slow: `--ignored`).
#[test]
#[ignore]
fn shock_tube_convergence_study() {
    for d in [0.02, 0.01, 0.005] {
        let (es, eu) = shock_tube(d);
        eprintln!("shock tube d = {d}: L1(Σ)/Σ_L = {es:.4}, L1(u)/c = {eu:.4}");
    }
}
