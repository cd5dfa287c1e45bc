//! The modified Hubble bulge of the paper, eq. (1): ρ(r) = ρ_b (1 + r²/r_b²)^(−3/2).

use super::{Mat3, Potential, Vec3};
use crate::units::G;
use std::f64::consts::PI;

/// Modified Hubble profile. Its mass grows like ln r, but its potential is finite and vanishes
/// at infinity: Φ(r) = −4πGρ_b r_b³ asinh(r/r_b)/r.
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

    /// Mass inside radius r, M☉: 4πρ_b r_b³ [asinh s − s/√(1+s²)], s = r/r_b.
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
