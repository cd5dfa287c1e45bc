//! Resonance radii of the m = 0 component: corotation (Ω = Ω_p), the inner Lindblad
//! resonances (Ω − κ/2 = Ω_p), the inner 4:1 or ultraharmonic resonance (Ω − κ/4 = Ω_p) and
//! the outer Lindblad resonance (Ω + κ/2 = Ω_p). Every root is returned, ascending.

use crate::model::Model;
use crate::roots::all_roots_log;

/// Resonance radii in kpc.
#[derive(Clone, Debug, PartialEq)]
pub struct Resonances {
    /// The outermost root of Ω = Ω_p, if any.
    pub corotation: Option<f64>,
    pub ilr: Vec<f64>,
    pub uhr: Vec<f64>,
    pub olr: Vec<f64>,
}

/// The radii are searched on [R_MIN, R_MAX] kpc.
pub const R_MIN: f64 = 1e-3;
pub const R_MAX: f64 = 200.0;
/// Bracketing grid points (0.6% apart in R); a pair of roots closer than that, a barely
/// existing ILR pair, is found from the dip between them (`all_roots_log`).
const SCAN_POINTS: usize = 2000;
const TOL: f64 = 1e-9;

/// Every R in [R_MIN, R_MAX] with Ω + s κ/m = Ω_p: `s/m` = 0 (corotation), −1/2 (ILR), −1/4 (UHR), +1/2 (OLR).
pub fn resonance_radii(model: &Model, s_over_m: f64) -> Vec<f64> {
    let f = |r: f64| {
        let (om, ka) = model.omega_kappa(r);
        om + s_over_m * ka - model.pattern_speed
    };
    all_roots_log(f, R_MIN, R_MAX, SCAN_POINTS, TOL)
}

impl Resonances {
    pub fn of(model: &Model) -> Self {
        Self {
            corotation: resonance_radii(model, 0.0).last().copied(),
            ilr: resonance_radii(model, -0.5),
            uhr: resonance_radii(model, -0.25),
            olr: resonance_radii(model, 0.5),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::potential::Potential;

    fn model(name: &str) -> Model {
        Model::from_file(format!("{}/../data/models/{name}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap()
    }

    /// Ω² from a plain trapezoid average of the radial force (no Hessian, no Gauss–Legendre).
    fn omega2_trapezoid(m: &Model, r: f64) -> f64 {
        let n = 4000;
        let mut s = 0.0;
        for i in 0..n {
            let phi = 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / n as f64;
            let (sn, cs) = phi.sin_cos();
            let a = m.acceleration([r * cs, r * sn, 0.0]);
            s += -(a[0] * cs + a[1] * sn);
        }
        s / n as f64 / r
    }

    /// κ² = R dΩ²/dR + 4Ω², with dΩ²/dR by central differences.
    fn kappa2_fd(m: &Model, r: f64) -> f64 {
        let h = 1e-4 * r;
        r * (omega2_trapezoid(m, r + h) - omega2_trapezoid(m, r - h)) / (2.0 * h) + 4.0 * omega2_trapezoid(m, r)
    }

    fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
        let fa = f(a);
        for _ in 0..40 {
            let c = 0.5 * (a + b);
            if (f(c) > 0.0) == (fa > 0.0) {
                a = c;
            } else {
                b = c;
            }
        }
        0.5 * (a + b)
    }

    #[test]
    fn resonance_radii_agree_with_an_independent_method_to_1e_4_kpc() {
        for name in ["S", "A"] {
            let m = model(name);
            let res = Resonances::of(&m);
            let op = m.pattern_speed;
            let checks: Vec<(f64, f64)> = res
                .ilr
                .iter()
                .map(|&r| (r, -0.5))
                .chain(res.uhr.iter().map(|&r| (r, -0.25)))
                .chain(res.olr.iter().map(|&r| (r, 0.5)))
                .chain(res.corotation.map(|r| (r, 0.0)))
                .collect();
            assert!(checks.len() >= 5, "{name}: {res:?}");
            for (r, s) in checks {
                let f = |x: f64| omega2_trapezoid(&m, x).sqrt() + s * kappa2_fd(&m, x).sqrt() - op;
                let indep = bisect(f, r * 0.97, r * 1.03);
                assert!((indep - r).abs() < 1e-4, "{name}: s/m = {s}: {r} vs independent {indep}");
            }
        }
    }
}
