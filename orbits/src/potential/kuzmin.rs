//! The Kuzmin–Toomre disc of the paper, eq. (2): Σ_d(R) = R_d M_d/(2π) (R² + R_d²)^(−3/2).

use super::{Mat3, Potential, Vec3};
use crate::units::G;
use std::f64::consts::PI;

/// Razor-thin Kuzmin–Toomre disc of eq. (2) in z = 0. Off the plane its potential is that of a
/// point mass at z = ∓R_d: Φ = −GM_d / √(R² + (R_d + |z|)²), the potential of eq. (2)'s Σ_d.
#[derive(Clone, Debug, PartialEq)]
pub struct KuzminDisk {
    /// Total mass M_d, M☉.
    pub mass: f64,
    /// Scale length R_d, kpc.
    pub scale: f64,
    gm: f64,
}

impl KuzminDisk {
    pub fn new(mass: f64, scale: f64) -> Self {
        Self { mass, scale, gm: G * mass }
    }

    /// eq. (2), in M☉/kpc².
    pub fn surface_density(&self, r: f64) -> f64 {
        self.scale * self.mass / (2.0 * PI) * (r * r + self.scale * self.scale).powf(-1.5)
    }
}

impl Potential for KuzminDisk {
    fn potential(&self, p: Vec3) -> f64 {
        let zeta = self.scale + p[2].abs();
        -self.gm / (p[0] * p[0] + p[1] * p[1] + zeta * zeta).sqrt()
    }

    fn acceleration(&self, p: Vec3) -> Vec3 {
        let zeta = self.scale + p[2].abs();
        let s2 = p[0] * p[0] + p[1] * p[1] + zeta * zeta;
        let f = self.gm / (s2 * s2.sqrt());
        // At z = 0 the two sides pull equally: the vertical force is zero.
        [-f * p[0], -f * p[1], -f * zeta * p[2].signum() * (p[2] != 0.0) as i32 as f64]
    }

    #[inline]
    fn acceleration_plane(&self, x: f64, y: f64) -> [f64; 2] {
        let s2 = x * x + y * y + self.scale * self.scale;
        let f = self.gm / (s2 * s2.sqrt());
        [-f * x, -f * y]
    }

    fn hessian(&self, p: Vec3) -> Mat3 {
        // Φ = −GM/s with s² = x² + y² + ζ², ζ = R_d + |z|; at z = 0 the z-row is the limit
        // from above (the plane itself carries a delta function).
        let sz = if p[2] < 0.0 { -1.0 } else { 1.0 };
        let q = [p[0], p[1], (self.scale + p[2].abs()) * sz];
        let s2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
        let s3 = s2 * s2.sqrt();
        let mut h = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                h[i][j] = self.gm * ((i == j) as i32 as f64 / s3 - 3.0 * q[i] * q[j] / (s3 * s2));
            }
        }
        h
    }

    fn density(&self, _p: Vec3) -> f64 {
        0.0
    }

    fn total_mass(&self) -> Option<f64> {
        Some(self.mass)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn surface_density_of_eq2_is_the_jump_of_the_vertical_force() {
        // Gauss's law across the plane: Σ(R) = [a_z(z → 0−) − a_z(z → 0+)] / (4πG). With ∇²Φ = 0
        // off the plane (potential/mod.rs) and Φ → 0 at infinity this fixes the potential as that
        // of eq. (2). And ∫ Σ 2πR dR = M_d.
        let d = KuzminDisk::new(2.3e11, 14.1);
        for r in [0.0, 0.5, 3.0, 14.1, 40.0, 300.0] {
            let (below, above) = (d.acceleration([r, 0.0, -1e-12])[2], d.acceleration([0.0, r, 1e-12])[2]);
            let sigma = (below - above) / (4.0 * PI * G);
            assert!(
                (sigma / d.surface_density(r) - 1.0).abs() < 1e-9,
                "R = {r}: {sigma} vs eq. (2) {}",
                d.surface_density(r)
            );
        }
        // ∫₀^∞ Σ 2πR dR with R = R_d tan θ, by the midpoint rule in θ.
        let n = 20000;
        let dth = 0.5 * PI / n as f64;
        let mass: f64 = (0..n)
            .map(|i| {
                let th = (i as f64 + 0.5) * dth;
                let r = d.scale * th.tan();
                2.0 * PI * r * d.surface_density(r) * d.scale / th.cos().powi(2) * dth
            })
            .sum();
        assert!((mass / d.mass - 1.0).abs() < 1e-8, "∫ Σ dA = {mass:e}");
    }
}
