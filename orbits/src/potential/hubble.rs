//! The modified Hubble bulge of the paper, eq. (1): ρ(r) = ρ_b (1 + r²/r_b²)^(−3/2).

use super::{Mat3, Potential, Vec3};
use crate::units::G;
use std::f64::consts::PI;

/// Modified Hubble profile of eq. (1). Its mass grows like ln r, but its potential is finite and
/// vanishes at infinity: Φ(r) = −4πGρ_b r_b³ asinh(r/r_b)/r (Poisson's equation for eq. 1).
#[derive(Clone, Debug, PartialEq)]
pub struct HubbleBulge {
    /// Central density ρ_b, M☉/kpc³.
    pub rho0: f64,
    /// Core radius r_b, kpc.
    pub r_core: f64,
    /// 4πGρ_b r_b³, (km/s)² kpc.
    k: f64,
}

impl HubbleBulge {
    /// `rho0` in M☉/kpc³, `r_core` in kpc.
    pub fn new(rho0: f64, r_core: f64) -> Self {
        Self { rho0, r_core, k: 4.0 * PI * G * rho0 * r_core.powi(3) }
    }

    /// Mass inside radius r, M☉: 4πρ_b r_b³ [asinh s − s/√(1+s²)], s = r/r_b (eq. 1 integrated).
    pub fn enclosed_mass(&self, r: f64) -> f64 {
        self.k / G * mass_shape(r / self.r_core)
    }

    /// eq. (1)
    fn density_at(&self, r: f64) -> f64 {
        let s2 = (r / self.r_core).powi(2);
        self.rho0 / (1.0 + s2).powf(1.5)
    }

    /// g(r) = GM(r)/r³, so that a = −g r and dΦ/dr = g r.
    fn g_over_r(&self, r: f64) -> f64 {
        let s = r / self.r_core;
        if s < 1e-3 {
            // M(r) → (4π/3)ρ_b r³ (1 − 9s²/10 + …): the harmonic core.
            self.k / self.r_core.powi(3) * (1.0 / 3.0 - 0.3 * s * s)
        } else {
            self.k * mass_shape(s) / r.powi(3)
        }
    }
}

/// asinh s − s/√(1+s²), with its series at small s where the difference cancels.
fn mass_shape(s: f64) -> f64 {
    if s < 1e-2 {
        let s2 = s * s;
        s * s2 * (1.0 / 3.0 - 0.3 * s2 + 15.0 / 56.0 * s2 * s2)
    } else {
        s.asinh() - s / (1.0 + s * s).sqrt()
    }
}

impl Potential for HubbleBulge {
    fn potential(&self, p: Vec3) -> f64 {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        let s = r / self.r_core;
        if s < 1e-4 {
            -self.k / self.r_core * (1.0 - s * s / 6.0)
        } else {
            -self.k * s.asinh() / r
        }
    }

    fn acceleration(&self, p: Vec3) -> Vec3 {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        let g = self.g_over_r(r);
        [-g * p[0], -g * p[1], -g * p[2]]
    }

    #[inline]
    fn acceleration_plane(&self, x: f64, y: f64) -> [f64; 2] {
        let g = self.g_over_r((x * x + y * y).sqrt());
        [-g * x, -g * y]
    }

    fn hessian(&self, p: Vec3) -> Mat3 {
        // H = g δ + (4πGρ − 3g) x xᵀ / r², whose trace is 4πGρ.
        let r2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        let r = r2.sqrt();
        let g = self.g_over_r(r);
        let c = if r2 > 0.0 { (4.0 * PI * G * self.density_at(r) - 3.0 * g) / r2 } else { 0.0 };
        let mut h = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                h[i][j] = c * p[i] * p[j] + if i == j { g } else { 0.0 };
            }
        }
        h
    }

    fn density(&self, p: Vec3) -> f64 {
        self.density_at((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
    }

    fn total_mass(&self) -> Option<f64> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::MSUN_PER_PC3;

    /// M(r) = ∫₀^r 4π r'² ρ(r') dr' of eq. (1), by Simpson's rule: no asinh and no series.
    fn mass_by_quadrature(b: &HubbleBulge, r: f64) -> f64 {
        let n = 2000;
        let dr = r / n as f64;
        let f = |x: f64| 4.0 * PI * x * x * b.density_at(x);
        let inner: f64 = (1..n).map(|i| f(i as f64 * dr) * if i % 2 == 1 { 4.0 } else { 2.0 }).sum();
        (f(0.0) + inner + f(r)) * dr / 3.0
    }

    #[test]
    fn core_series_and_closed_forms_agree_with_eq1_by_quadrature() {
        // On both sides of each switch to a series (s = 1e-4 in Φ, 1e-3 in the force, 1e-2 in
        // M(r)) and out to 10 r_b: M(r) and a = −GM/r² from quadrature of eq. (1), and
        // Φ = −GM(r)/r − 4πG ∫_r^∞ ρ r' dr' = −GM(r)/r − 4πG ρ_b r_b² (1 + s²)^(−1/2).
        let b = HubbleBulge::new(23.6 * MSUN_PER_PC3, 0.33);
        let mut worst = [0.0f64; 3];
        for s in [5e-5, 9.9e-5, 1.01e-4, 5e-4, 9.9e-4, 1.01e-3, 5e-3, 9.9e-3, 1.01e-2, 0.1, 1.0, 10.0] {
            let r = s * b.r_core;
            let m = mass_by_quadrature(&b, r);
            let phi = -G * m / r - 4.0 * PI * G * b.rho0 * b.r_core * b.r_core / (1.0 + s * s).sqrt();
            let a = b.acceleration([0.0, r, 0.0])[1];
            let errs =
                [b.enclosed_mass(r) / m - 1.0, a / (-G * m / (r * r)) - 1.0, b.potential([r, 0.0, 0.0]) / phi - 1.0];
            for (w, e) in worst.iter_mut().zip(errs) {
                *w = w.max(e.abs());
            }
            assert!(errs.iter().all(|e| e.abs() < 1e-11), "s = {s:e}: relative errors (M, a, Phi) {errs:?}");
            assert_eq!(b.acceleration_plane(0.0, r)[1], a, "s = {s:e}: the plane's hot path");
        }
        eprintln!(
            "Hubble bulge vs quadrature of eq. (1): worst relative error M {:.1e}, a {:.1e}, Phi {:.1e}",
            worst[0], worst[1], worst[2]
        );
    }
}
