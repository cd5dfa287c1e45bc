//! The m = 0 component: the azimuthal average of the whole model in the plane z = 0, bar
//! included (paper Section 2.1). The circular speed, Ω and κ all come from it.

use crate::model::{Component, Model};
use crate::potential::{FerrersBar, Potential};
use std::f64::consts::FRAC_PI_2;
use std::sync::OnceLock;

/// Azimuthally averaged Φ and its first two radial derivatives at one radius.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct M0 {
    /// ⟨Φ⟩, (km/s)².
    pub phi: f64,
    /// ⟨∂Φ/∂R⟩, (km/s)²/kpc: v_c²/R.
    pub dphi_dr: f64,
    /// ⟨∂²Φ/∂R²⟩, (km/s)²/kpc².
    pub d2phi_dr2: f64,
}

impl std::ops::Add for M0 {
    type Output = M0;
    fn add(self, o: M0) -> M0 {
        M0 { phi: self.phi + o.phi, dphi_dr: self.dphi_dr + o.dphi_dr, d2phi_dr2: self.d2phi_dr2 + o.d2phi_dr2 }
    }
}

/// Φ, ∂Φ/∂R and ∂²Φ/∂R² of any potential at (R cos φ, R sin φ, 0).
fn radial_derivatives(p: &dyn Potential, r: f64, phi: f64) -> M0 {
    let (s, c) = phi.sin_cos();
    let x = [r * c, r * s, 0.0];
    let a = p.acceleration(x);
    let h = p.hessian(x);
    M0 {
        phi: p.potential(x),
        dphi_dr: -(a[0] * c + a[1] * s),
        d2phi_dr2: h[0][0] * c * c + 2.0 * h[0][1] * s * c + h[1][1] * s * s,
    }
}

const GL_POINTS: usize = 24;

/// Gauss–Legendre nodes and weights on [−1, 1], by Newton on P_n.
fn gauss_legendre() -> &'static [(f64, f64); GL_POINTS] {
    static NODES: OnceLock<[(f64, f64); GL_POINTS]> = OnceLock::new();
    NODES.get_or_init(|| {
        let n = GL_POINTS;
        let mut out = [(0.0, 0.0); GL_POINTS];
        for (i, o) in out.iter_mut().enumerate() {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-15 {
                    break;
                }
            }
            *o = (x, 2.0 / ((1.0 - x * x) * dp * dp));
        }
        out
    })
}

/// Mean of `f` over [lo, hi] by Gauss–Legendre.
fn mean_gl(f: impl Fn(f64) -> M0, lo: f64, hi: f64) -> M0 {
    let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let mut acc = M0::default();
    for &(x, w) in gauss_legendre() {
        let v = f(mid + half * x);
        acc.phi += w * v.phi;
        acc.dphi_dr += w * v.dphi_dr;
        acc.d2phi_dr2 += w * v.d2phi_dr2;
    }
    M0 { phi: acc.phi * 0.5, dphi_dr: acc.dphi_dr * 0.5, d2phi_dr2: acc.d2phi_dr2 * 0.5 }
}

/// The bar's azimuthal average at radius r. The bar is symmetric under x → −x and y → −y, so a
/// quarter circle suffices; it is split where the circle crosses the bar surface (where the
/// third derivatives jump), so each piece is smooth and Gauss–Legendre converges spectrally.
pub fn bar_m0(bar: &FerrersBar, r: f64) -> M0 {
    let f = |phi: f64| radial_derivatives(bar, r, phi);
    if r > bar.b && r < bar.a {
        let (ia2, ib2) = (1.0 / (bar.a * bar.a), 1.0 / (bar.b * bar.b));
        let cos2 = ((1.0 / (r * r) - ib2) / (ia2 - ib2)).clamp(0.0, 1.0);
        let phi_c = cos2.sqrt().acos();
        let (m1, m2) = (mean_gl(f, 0.0, phi_c), mean_gl(f, phi_c, FRAC_PI_2));
        let (w1, w2) = (phi_c / FRAC_PI_2, 1.0 - phi_c / FRAC_PI_2);
        M0 {
            phi: w1 * m1.phi + w2 * m2.phi,
            dphi_dr: w1 * m1.dphi_dr + w2 * m2.dphi_dr,
            d2phi_dr2: w1 * m1.d2phi_dr2 + w2 * m2.d2phi_dr2,
        }
    } else {
        mean_gl(f, 0.0, FRAC_PI_2)
    }
}

impl Model {
    /// The m = 0 part of one component at radius r (zero where the component is absent).
    pub fn component_m0(&self, c: Component, r: f64) -> M0 {
        match (c, &self.bar) {
            (Component::Bar, Some(bar)) => bar_m0(bar, r),
            _ => self.component(c).map(|p| radial_derivatives(p, r, 0.0)).unwrap_or_default(),
        }
    }

    /// The m = 0 part of the whole model at radius r.
    pub fn m0(&self, r: f64) -> M0 {
        Component::ALL.iter().map(|&c| self.component_m0(c, r)).fold(M0::default(), |a, b| a + b)
    }

    /// Circular speed of the m = 0 force, km/s.
    pub fn circular_speed(&self, r: f64) -> f64 {
        (r * self.m0(r).dphi_dr).max(0.0).sqrt()
    }

    /// One component's contribution to the circular speed, km/s (v_c² add in quadrature).
    pub fn component_circular_speed(&self, c: Component, r: f64) -> f64 {
        (r * self.component_m0(c, r).dphi_dr).max(0.0).sqrt()
    }

    /// Angular speed of circular orbits, Ω² = ⟨Φ_R⟩/R, km/s/kpc.
    pub fn omega(&self, r: f64) -> f64 {
        (self.m0(r).dphi_dr / r).sqrt()
    }

    /// Epicyclic frequency, κ² = ⟨Φ_RR⟩ + 3⟨Φ_R⟩/R, km/s/kpc.
    pub fn kappa(&self, r: f64) -> f64 {
        let m = self.m0(r);
        (m.d2phi_dr2 + 3.0 * m.dphi_dr / r).sqrt()
    }

    /// Ω and κ together (one m = 0 evaluation).
    pub fn omega_kappa(&self, r: f64) -> (f64, f64) {
        let m = self.m0(r);
        ((m.dphi_dr / r).sqrt(), (m.d2phi_dr2 + 3.0 * m.dphi_dr / r).sqrt())
    }
}

/// The bar's m = 0 radial force tabulated for hot paths (the SPH bar ramp): cubic Hermite
/// interpolation of ⟨Φ⟩ and ⟨∂Φ/∂R⟩ from their exact values and derivatives at the nodes.
#[derive(Clone, Debug)]
pub struct BarM0Table {
    dr: f64,
    nodes: Vec<M0>,
    bar: FerrersBar,
}

impl BarM0Table {
    /// Nodes every `dr` kpc out to `r_max`; beyond it the average is computed directly.
    pub fn new(bar: &FerrersBar, r_max: f64, dr: f64) -> Self {
        let n = (r_max / dr).ceil() as usize + 1;
        let nodes = (0..n).map(|i| bar_m0(bar, (i as f64 * dr).max(1e-9))).collect();
        Self { dr, nodes, bar: bar.clone() }
    }

    /// The table the simulator uses: nodes every a/2000 out to 12 a, a the bar's semi-major
    /// axis (every 2.5 pc out to 60 kpc for the 5 kpc bars of S and A), so that a bar of
    /// another size has the same table in its own units (with nodes every 2.5 pc, a bar an
    /// eighth of the size moved the SPH particles by 6e-8 of the disc radius in 0.1 Gyr).
    pub fn standard(bar: &FerrersBar) -> Self {
        Self::new(bar, 12.0 * bar.a, bar.a / 2000.0)
    }

    /// (⟨Φ⟩, ⟨∂Φ/∂R⟩) interpolated at r, or None off the table (beyond it, negative or NaN).
    fn hermite(&self, r: f64) -> Option<(f64, f64)> {
        let t = r / self.dr;
        // Compare before casting: `as usize` saturates a huge t (and maps NaN to 0), and i + 1
        // then wraps or indexes past the end.
        if !(t >= 0.0 && t < (self.nodes.len() - 1) as f64) {
            return None;
        }
        let i = t as usize;
        let (a, b) = (&self.nodes[i], &self.nodes[i + 1]);
        let s = t - i as f64;
        let h = self.dr;
        let (s2, s3) = (s * s, s * s * s);
        let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
        let phi = h00 * a.phi + h10 * h * a.dphi_dr + h01 * b.phi + h11 * h * b.dphi_dr;
        let dphi = h00 * a.dphi_dr + h10 * h * a.d2phi_dr2 + h01 * b.dphi_dr + h11 * h * b.d2phi_dr2;
        Some((phi, dphi))
    }

    /// ⟨Φ_bar⟩(r), (km/s)².
    pub fn potential(&self, r: f64) -> f64 {
        self.hermite(r).map(|v| v.0).unwrap_or_else(|| bar_m0(&self.bar, r).phi)
    }

    /// ⟨∂Φ_bar/∂R⟩(r), (km/s)²/kpc.
    pub fn dphi_dr(&self, r: f64) -> f64 {
        self.hermite(r).map(|v| v.1).unwrap_or_else(|| bar_m0(&self.bar, r).dphi_dr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::MSUN_PER_PC3;

    fn bar() -> FerrersBar {
        FerrersBar::new(0.4476 * MSUN_PER_PC3, 5.0, 2.0)
    }

    /// Independent check: the plain trapezoid rule over the full circle, many points.
    fn trapezoid_m0(bar: &FerrersBar, r: f64, n: usize) -> M0 {
        let mut acc = M0::default();
        for i in 0..n {
            acc = acc + radial_derivatives(bar, r, 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / n as f64);
        }
        M0 { phi: acc.phi / n as f64, dphi_dr: acc.dphi_dr / n as f64, d2phi_dr2: acc.d2phi_dr2 / n as f64 }
    }

    #[test]
    fn split_gauss_legendre_matches_a_fine_trapezoid() {
        let bar = bar();
        for r in [0.3, 1.5, 2.5, 4.0, 4.99, 7.0] {
            let (gl, tr) = (bar_m0(&bar, r), trapezoid_m0(&bar, r, 20000));
            assert!((gl.dphi_dr - tr.dphi_dr).abs() < 1e-8 * tr.dphi_dr.abs(), "r = {r}");
            assert!((gl.phi - tr.phi).abs() < 1e-10 * tr.phi.abs(), "r = {r}");
            assert!((gl.d2phi_dr2 - tr.d2phi_dr2).abs() < 1e-6 * tr.dphi_dr.abs(), "r = {r}");
        }
    }

    #[test]
    fn m0_force_is_the_radial_derivative_of_m0_potential() {
        let bar = bar();
        for r in [0.5, 2.2, 3.3, 6.0] {
            let h = 1e-4;
            let num = (bar_m0(&bar, r + h).phi - bar_m0(&bar, r - h).phi) / (2.0 * h);
            let m = bar_m0(&bar, r);
            assert!((num - m.dphi_dr).abs() < 1e-7 * m.dphi_dr.abs(), "r = {r}");
            let num2 = (bar_m0(&bar, r + h).dphi_dr - bar_m0(&bar, r - h).dphi_dr) / (2.0 * h);
            assert!((num2 - m.d2phi_dr2).abs() < 1e-6 * m.dphi_dr.abs() / r, "r = {r}");
        }
    }

    #[test]
    fn table_falls_back_off_its_range_without_panicking() {
        let bar = bar();
        let table = BarM0Table::new(&bar, 10.0, 0.5);
        for r in [10.0, 10.2, 1e6, 1e100, f64::MAX, f64::INFINITY] {
            // The direct average, bit for bit (NaN too, where r is so large that its formulas overflow).
            assert_eq!(table.dphi_dr(r).to_bits(), bar_m0(&bar, r).dphi_dr.to_bits(), "r = {r:e}");
        }
        assert!(table.potential(f64::NAN).is_nan() && table.dphi_dr(-1.0).is_finite());
        // The last node is inside: interpolation runs right up to it.
        assert!(table.hermite(9.999).is_some() && table.hermite(10.0).is_none());
    }

    #[test]
    fn table_interpolates_to_high_accuracy() {
        let bar = bar();
        let table = BarM0Table::standard(&bar);
        for r in [0.01, 0.777, 1.9999, 2.0001, 4.321, 5.003, 9.87, 59.0, 70.0] {
            let exact = bar_m0(&bar, r);
            assert!((table.dphi_dr(r) - exact.dphi_dr).abs() < 1e-9 * exact.dphi_dr.abs().max(1.0), "r = {r}");
            assert!((table.potential(r) - exact.phi).abs() < 1e-10 * exact.phi.abs(), "r = {r}");
        }
    }

    #[test]
    fn omega_and_kappa_of_bulge_and_disc_are_analytic() {
        // Without the bar: Ω² = GM_b(R)/R³ + GM_d/(R² + R_d²)^(3/2), and from κ² = R dΩ²/dR + 4Ω²,
        // κ² = Ω_b² + 4πGρ_b(R) for the spherical bulge of eq. (1) and Ω_d² (4 − 3R²/(R² + R_d²))
        // for the Kuzmin disc of eq. (2).
        use crate::units::G;
        let m =
            Model::from_file(format!("{}/../data/models/S.toml", env!("CARGO_MANIFEST_DIR"))).unwrap().without_bar();
        let (b, d) = (m.bulge.clone().unwrap(), m.disk.clone().unwrap());
        for r in [0.05, 0.33, 1.0, 3.0, 5.8, 12.0, 40.0] {
            let ob2 = G * b.enclosed_mass(r) / r.powi(3);
            let s2 = r * r + d.scale * d.scale;
            let od2 = G * d.mass / s2.powf(1.5);
            let rho = b.density([r, 0.0, 0.0]);
            let kappa2 = ob2 + 4.0 * std::f64::consts::PI * G * rho + od2 * (4.0 - 3.0 * r * r / s2);
            let (om, ka) = m.omega_kappa(r);
            for (what, got, want) in [
                ("Omega", m.omega(r), (ob2 + od2).sqrt()),
                ("kappa", m.kappa(r), kappa2.sqrt()),
                ("Omega of omega_kappa", om, (ob2 + od2).sqrt()),
                ("kappa of omega_kappa", ka, kappa2.sqrt()),
            ] {
                assert!((got / want - 1.0).abs() < 1e-12, "R = {r}: {what} = {got}, analytic {want}");
            }
        }
    }
}
