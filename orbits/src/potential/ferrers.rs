//! The Ferrers n = 1 bar of the paper, eq. (3): ρ = ρ_F (1 − g²) for g² < 1, with
//! g² = X²/a² + (Y² + Z²)/b², in closed form for the prolate case b = c.
//!
//! For a Ferrers ellipsoid (Binney & Tremaine 2008, §2.5.3; Pfenniger 1984)
//! Φ = −πG a b c ρ_F/(n+1) ∫_λ^∞ (1 − m²(u))^(n+1) du/Δ(u), with m²(u) = Σ x_i²/(a_i² + u),
//! Δ(u) = √Π(a_i² + u), λ = 0 inside and m²(λ) = 1 outside. For n = 1 expanding the square
//! gives the index symbols W = ∫_λ^∞ du / [Δ (a_i²+u)(a_j²+u)…]:
//! Φ = −πG a b² ρ_F/2 [W₀ − 2 Σ x_i² W_i + Σ x_i² x_j² W_ij].
//! Because (1 − m²)² has a double zero at u = λ, the force and the Hessian follow by
//! differentiating the bracket with the W held fixed, even outside.
//!
//! With b = c and w = √(a² + u), e² = a² − b², every W is ∫_{w₀}^∞ 2 dw / [w^{2p} (w² − e²)^q],
//! and with x = e/w this is 2 w₀^{−(2n+1)} S(n, q, k), n = p + q − 1, k = e/w₀, where
//! S(n, q, k) = k^{−(2n+1)} ∫₀^k x^{2n} (1 − x²)^{−q} dx is elementary (atanh and rationals).

use super::{Mat3, Potential, Vec3};
use crate::units::G;
use std::f64::consts::PI;

/// Prolate Ferrers n = 1 bar with its long axis along x; semi-axes a ≥ b = c.
#[derive(Clone, Debug, PartialEq)]
pub struct FerrersBar {
    /// Central density ρ_F, M☉/kpc³.
    pub rho0: f64,
    /// Semi-major axis a (along x), kpc.
    pub a: f64,
    /// Semi-minor axes b = c, kpc.
    pub b: f64,
    /// −πG a b² ρ_F / 2.
    c0: f64,
    /// Index symbols at λ = 0, used everywhere inside the bar.
    inside: IndexSymbols,
}

/// The six distinct index symbols of a prolate ellipsoid.
#[derive(Clone, Copy, Debug, PartialEq)]
struct IndexSymbols {
    w0: f64,
    wa: f64,
    wb: f64,
    waa: f64,
    wab: f64,
    wbb: f64,
}

impl FerrersBar {
    /// `rho0` in M☉/kpc³, semi-axes in kpc with a ≥ b > 0.
    pub fn new(rho0: f64, a: f64, b: f64) -> Self {
        assert!(a >= b && b > 0.0, "Ferrers bar needs a >= b > 0 (got a = {a}, b = {b})");
        let mut bar = Self { rho0, a, b, c0: -PI * G * a * b * b * rho0 / 2.0, inside: IndexSymbols::ZERO };
        bar.inside = bar.index_symbols(0.0);
        bar
    }

    /// Total mass, M☉: (8π/15) ρ_F a b c for n = 1, eq. (3) integrated over its ellipsoid.
    pub fn mass(&self) -> f64 {
        8.0 * PI / 15.0 * self.rho0 * self.a * self.b * self.b
    }

    /// Quadrupole moment Q = ∫ρ (x² − y²) d³x = M (a² − b²)/7 for n = 1, M☉ kpc².
    pub fn quadrupole_moment(&self) -> f64 {
        self.mass() * (self.a * self.a - self.b * self.b) / 7.0
    }

    /// m²(0) = x²/a² + (y² + z²)/b²: below 1 inside the bar.
    #[inline]
    fn m2(&self, x2: f64, rho2: f64) -> f64 {
        x2 / (self.a * self.a) + rho2 / (self.b * self.b)
    }

    /// The index symbols at the point: constant inside, at λ(x) outside.
    #[inline]
    fn symbols_at(&self, x2: f64, rho2: f64) -> IndexSymbols {
        if self.m2(x2, rho2) <= 1.0 {
            self.inside
        } else {
            self.index_symbols(self.lambda(x2, rho2))
        }
    }

    /// Outside the bar, the λ > 0 with x²/(a²+λ) + ρ²/(b²+λ) = 1: the positive root of
    /// λ² + (a² + b² − x² − ρ²) λ + (a²b² − x²b² − ρ²a²) = 0.
    #[inline]
    fn lambda(&self, x2: f64, rho2: f64) -> f64 {
        let (a2, b2) = (self.a * self.a, self.b * self.b);
        let p = a2 + b2 - x2 - rho2;
        let q = a2 * b2 - x2 * b2 - rho2 * a2; // < 0 outside
        let disc = (p * p - 4.0 * q).sqrt();
        if p >= 0.0 {
            -2.0 * q / (p + disc)
        } else {
            (disc - p) / 2.0
        }
    }

    fn index_symbols(&self, lambda: f64) -> IndexSymbols {
        let w = (self.a * self.a + lambda).sqrt();
        let e = (self.a * self.a - self.b * self.b).max(0.0).sqrt();
        let k = e / w;
        let s = SSeries::new(k);
        let iw = 1.0 / w;
        let iw2 = iw * iw;
        let (w1, w3, w5) = (iw, iw * iw2, iw * iw2 * iw2);
        IndexSymbols {
            w0: 2.0 * w1 * s.s01,
            wa: 2.0 * w3 * s.s11,
            wb: 2.0 * w3 * s.s12,
            waa: 2.0 * w5 * s.s21,
            wab: 2.0 * w5 * s.s22,
            wbb: 2.0 * w5 * s.s23,
        }
    }
}

impl IndexSymbols {
    const ZERO: Self = Self { w0: 0.0, wa: 0.0, wb: 0.0, waa: 0.0, wab: 0.0, wbb: 0.0 };
}

/// S(n, q, k) for the (n, q) pairs the n = 1 Ferrers bar needs.
struct SSeries {
    s01: f64,
    s11: f64,
    s12: f64,
    s21: f64,
    s22: f64,
    s23: f64,
}

impl SSeries {
    /// Below this k the elementary forms cancel (they lose ~5/k⁴ ulps); use the power series.
    const SERIES_BELOW: f64 = 0.35;

    fn new(k: f64) -> Self {
        if k < Self::SERIES_BELOW {
            Self::series(k)
        } else {
            Self::closed(k)
        }
    }

    /// J(n, q) = ∫₀^k x^{2n} (1 − x²)^{−q} dx from its q-bases and J(n,q) = J(n−1,q) − J(n−1,q−1).
    fn closed(k: f64) -> Self {
        let t = k.atanh();
        let u = 1.0 / (1.0 - k * k);
        let j00 = k;
        let j01 = t;
        let j02 = 0.5 * k * u + 0.5 * t;
        let j03 = 0.25 * k * u * u + 0.375 * k * u + 0.375 * t;
        let j10 = k * k * k / 3.0;
        let j11 = j01 - j00;
        let j12 = j02 - j01;
        let j13 = j03 - j02;
        let j21 = j11 - j10;
        let j22 = j12 - j11;
        let j23 = j13 - j12;
        let k3 = k * k * k;
        let k5 = k3 * k * k;
        Self { s01: j01 / k, s11: j11 / k3, s12: j12 / k3, s21: j21 / k5, s22: j22 / k5, s23: j23 / k5 }
    }

    /// S(n, q, k) = Σ_m C(m+q−1, q−1) k^{2m} / (2n + 2m + 1).
    fn series(k: f64) -> Self {
        let k2 = k * k;
        let mut out = Self { s01: 0.0, s11: 0.0, s12: 0.0, s21: 0.0, s22: 0.0, s23: 0.0 };
        let mut pow = 1.0;
        for m in 0..64 {
            let mf = m as f64;
            let c2 = mf + 1.0;
            let c3 = (mf + 1.0) * (mf + 2.0) / 2.0;
            let d0 = 1.0 / (2.0 * mf + 1.0);
            let d1 = 1.0 / (2.0 * mf + 3.0);
            let d2 = 1.0 / (2.0 * mf + 5.0);
            out.s01 += pow * d0;
            out.s11 += pow * d1;
            out.s12 += pow * c2 * d1;
            out.s21 += pow * d2;
            out.s22 += pow * c2 * d2;
            out.s23 += pow * c3 * d2;
            pow *= k2;
            if pow * c3 < 1e-18 {
                break;
            }
        }
        out
    }
}

impl Potential for FerrersBar {
    fn potential(&self, p: Vec3) -> f64 {
        let (x2, rho2) = (p[0] * p[0], p[1] * p[1] + p[2] * p[2]);
        let w = self.symbols_at(x2, rho2);
        self.c0
            * (w.w0 - 2.0 * (x2 * w.wa + rho2 * w.wb) + x2 * x2 * w.waa + 2.0 * x2 * rho2 * w.wab + rho2 * rho2 * w.wbb)
    }

    fn acceleration(&self, p: Vec3) -> Vec3 {
        let (x2, rho2) = (p[0] * p[0], p[1] * p[1] + p[2] * p[2]);
        let w = self.symbols_at(x2, rho2);
        // ∂Φ/∂x_k = 4 c0 x_k G_k, G_k = −W_k + Σ_j x_j² W_kj.
        let gx = -w.wa + x2 * w.waa + rho2 * w.wab;
        let gy = -w.wb + x2 * w.wab + rho2 * w.wbb;
        let f = -4.0 * self.c0;
        [f * p[0] * gx, f * p[1] * gy, f * p[2] * gy]
    }

    #[inline]
    fn acceleration_plane(&self, x: f64, y: f64) -> [f64; 2] {
        let (x2, y2) = (x * x, y * y);
        let w = self.symbols_at(x2, y2);
        let gx = -w.wa + x2 * w.waa + y2 * w.wab;
        let gy = -w.wb + x2 * w.wab + y2 * w.wbb;
        let f = -4.0 * self.c0;
        [f * x * gx, f * y * gy]
    }

    fn hessian(&self, p: Vec3) -> Mat3 {
        let (x2, rho2) = (p[0] * p[0], p[1] * p[1] + p[2] * p[2]);
        let w = self.symbols_at(x2, rho2);
        let gx = -w.wa + x2 * w.waa + rho2 * w.wab;
        let gy = -w.wb + x2 * w.wab + rho2 * w.wbb;
        // H_kl = 4 c0 (δ_kl G_k + 2 x_k x_l W_kl).
        let g = [gx, gy, gy];
        let wkl = |k: usize, l: usize| match (k == 0, l == 0) {
            (true, true) => w.waa,
            (false, false) => w.wbb,
            _ => w.wab,
        };
        let mut h = [[0.0; 3]; 3];
        for k in 0..3 {
            for l in 0..3 {
                let diag = if k == l { g[k] } else { 0.0 };
                h[k][l] = 4.0 * self.c0 * (diag + 2.0 * p[k] * p[l] * wkl(k, l));
            }
        }
        h
    }

    /// eq. (3)
    fn density(&self, p: Vec3) -> f64 {
        let m2 = self.m2(p[0] * p[0], p[1] * p[1] + p[2] * p[2]);
        if m2 < 1.0 {
            self.rho0 * (1.0 - m2)
        } else {
            0.0
        }
    }

    fn total_mass(&self) -> Option<f64> {
        Some(self.mass())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::MSUN_PER_PC3;

    fn bar() -> FerrersBar {
        FerrersBar::new(0.4476 * MSUN_PER_PC3, 5.0, 2.0)
    }

    #[test]
    fn series_and_closed_forms_agree_where_both_hold() {
        for k in [0.3, 0.35, 0.4] {
            let (s, c) = (SSeries::series(k), SSeries::closed(k));
            for (a, b) in
                [(s.s01, c.s01), (s.s11, c.s11), (s.s12, c.s12), (s.s21, c.s21), (s.s22, c.s22), (s.s23, c.s23)]
            {
                assert!((a - b).abs() < 1e-12 * a.abs(), "k = {k}: series {a} vs closed {b}");
            }
        }
    }

    #[test]
    fn potential_and_force_are_continuous_across_the_surface() {
        let bar = bar();
        for t in [0.0f64, 0.3, 0.8, 1.2, 1.55] {
            let (cx, cy) = (bar.a * t.cos(), bar.b * t.sin());
            let (pin, pout) =
                ([cx * (1.0 - 1e-9), cy * (1.0 - 1e-9), 0.0], [cx * (1.0 + 1e-9), cy * (1.0 + 1e-9), 0.0]);
            let (phi_in, phi_out) = (bar.potential(pin), bar.potential(pout));
            assert!((phi_in - phi_out).abs() < 1e-8 * phi_in.abs(), "Phi jumps at t = {t}");
            let (a_in, a_out) = (bar.acceleration(pin), bar.acceleration(pout));
            let scale = a_in[0].hypot(a_in[1]);
            for i in 0..2 {
                assert!((a_in[i] - a_out[i]).abs() < 1e-7 * scale, "force jumps at t = {t}: {a_in:?} {a_out:?}");
            }
            let (h_in, h_out) = (bar.hessian(pin), bar.hessian(pout));
            let hs = h_in[0][0].abs() + h_in[1][1].abs();
            for i in 0..3 {
                for j in 0..3 {
                    assert!((h_in[i][j] - h_out[i][j]).abs() < 1e-6 * hs, "Hessian jumps at t = {t}");
                }
            }
        }
    }

    #[test]
    fn far_field_is_monopole_plus_quadrupole() {
        // Φ → −GM/r − G Q_ij x_i x_j/(2r⁵): the monopole first, to O(a²/r²).
        let bar = bar();
        let r = 400.0;
        let phi = bar.potential([r / 2f64.sqrt(), r / 2f64.sqrt(), 0.0]);
        let mono = -G * bar.mass() / r;
        assert!((phi / mono - 1.0).abs() < 1e-4, "phi {phi} mono {mono}");
        // Then Φ(r x̂) − Φ(r ŷ) = −G (Q_xx − Q_yy)/(2r³) = −(3/2) G ∫ρ(x² − y²) / r³.
        let (px, py) = (bar.potential([r, 0.0, 0.0]), bar.potential([0.0, r, 0.0]));
        let expected = -1.5 * G * bar.quadrupole_moment() / r.powi(3);
        assert!(((px - py) / expected - 1.0).abs() < 1e-3, "{} vs {expected}", px - py);
    }

    #[test]
    fn sphere_limit_matches_shell_theorem() {
        let sphere = FerrersBar::new(1e9, 2.0, 2.0);
        let r = 3.0;
        let phi = sphere.potential([r, 0.0, 0.0]);
        assert!((phi / (-G * sphere.mass() / r) - 1.0).abs() < 1e-12);
        // Inside: M(<r) = 4πρ0 (r³/3 − r⁵/(5a²)).
        let r: f64 = 1.3;
        let m_in = 4.0 * PI * 1e9 * (r.powi(3) / 3.0 - r.powi(5) / (5.0 * 4.0));
        let a = sphere.acceleration([0.0, r, 0.0]);
        assert!((a[1] / (-G * m_in / (r * r)) - 1.0).abs() < 1e-12);
    }
}
