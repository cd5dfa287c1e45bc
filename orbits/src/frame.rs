//! Equations of motion in the plane z = 0 of the frame that rotates with the bar at Ω_p about +z.
//!
//! With Ω = Ω_p e_z the bar-frame equation of motion is r̈ = −∇Φ − 2Ω×ṙ − Ω×(Ω×r)
//! (Binney & Tremaine 2008, eq. 3.116), which in the plane reads
//!
//! ẍ = −Φ_x + Ω_p² x + 2Ω_p ẏ,   ÿ = −Φ_y + Ω_p² y − 2Ω_p ẋ,
//!
//! and conserves the Jacobi integral E_J = ½(ẋ² + ẏ²) + Φ − ½Ω_p²R² (B&T eq. 3.112).
//! The variational equations δż = J δz with
//!
//! J = [[0, 0, 1, 0], [0, 0, 0, 1], [Ω_p² − Φ_xx, −Φ_xy, 0, 2Ω_p], [−Φ_xy, Ω_p² − Φ_yy, −2Ω_p, 0]]
//!
//! carry the 4×4 state transition matrix Φ(t) = ∂z(t)/∂z(0) (Φ(0) = I) alongside the orbit.
//! States are `[x, y, vx, vy]` (kpc, km/s), time is kpc/(km/s).

use crate::model::Model;
use crate::potential::Potential;

/// A bar-frame phase-space point `[x, y, vx, vy]`.
pub type State = [f64; 4];
/// A state followed by its row-major 4×4 state transition matrix.
pub type VarState = [f64; 20];

/// The bar frame of one model.
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    pub model: &'a Model,
    /// Ω_p, km/s/kpc.
    pub omega: f64,
    /// The model's units of length (kpc) and speed (km/s) for tolerances and search steps
    /// ([`crate::integrate::search_units`]: 1 kpc and 100 km/s for S, A and A-no-ILR).
    pub length_unit: f64,
    pub speed_unit: f64,
}

impl<'a> Frame<'a> {
    /// The frame of `model`, with its units (a Lagrange-point search: make one frame per model,
    /// not one per orbit).
    pub fn new(model: &'a Model) -> Self {
        let (length_unit, speed_unit) = crate::integrate::search_units(model);
        Self { model, omega: model.pattern_speed, length_unit, speed_unit }
    }

    /// Weights of the integrator's absolute tolerance for an N-component state (4: an orbit;
    /// 20: with its state transition matrix, row-major), in the model's units over S's (1 kpc,
    /// 100 km/s): positions by the length's ratio, velocities by the speed's, Φ_ij = ∂z_i/∂z_j
    /// by the ratio of i's to j's. All 1 in S, A and A-no-ILR; with them the orbits of a model
    /// scaled by 2^k are integrated with exactly scaled steps.
    pub fn atol_scale<const N: usize>(&self) -> [f64; N] {
        atol_scale(self.length_unit, self.speed_unit)
    }

    /// ż for the orbit alone.
    #[inline]
    pub fn rhs(&self, z: &State) -> State {
        let [x, y, vx, vy] = *z;
        let a = self.model.acceleration_plane(x, y);
        let (o, o2) = (self.omega, self.omega * self.omega);
        [vx, vy, a[0] + o2 * x + 2.0 * o * vy, a[1] + o2 * y - 2.0 * o * vx]
    }

    /// ż and Φ̇ = J Φ together.
    #[inline]
    pub fn rhs_var(&self, s: &VarState) -> VarState {
        let (x, y, vx, vy) = (s[0], s[1], s[2], s[3]);
        let a = self.model.acceleration_plane(x, y);
        let h = self.model.hessian([x, y, 0.0]);
        let (o, o2) = (self.omega, self.omega * self.omega);
        let mut out = [0.0; 20];
        out[0] = vx;
        out[1] = vy;
        out[2] = a[0] + o2 * x + 2.0 * o * vy;
        out[3] = a[1] + o2 * y - 2.0 * o * vx;
        let (jxx, jxy, jyy) = (o2 - h[0][0], -h[0][1], o2 - h[1][1]);
        // Rows of Φ: r0..r3 at offsets 4, 8, 12, 16.
        for c in 0..4 {
            let (p0, p1, p2, p3) = (s[4 + c], s[8 + c], s[12 + c], s[16 + c]);
            out[4 + c] = p2;
            out[8 + c] = p3;
            out[12 + c] = jxx * p0 + jxy * p1 + 2.0 * o * p3;
            out[16 + c] = jxy * p0 + jyy * p1 - 2.0 * o * p2;
        }
        out
    }

    /// E_J of a state, (km/s)².
    pub fn jacobi(&self, z: &State) -> f64 {
        self.model.jacobi_energy(z[0], z[1], z[2], z[3])
    }

    /// ∂Φ_eff/∂x and ∂Φ_eff/∂y at (x, y), (km/s)²/kpc.
    pub fn grad_effective(&self, x: f64, y: f64) -> [f64; 2] {
        let a = self.model.acceleration_plane(x, y);
        let o2 = self.omega * self.omega;
        [-a[0] - o2 * x, -a[1] - o2 * y]
    }

    /// The speed a star at (x, y) has at energy `ej`, or None outside the zero-velocity curve.
    pub fn speed_at(&self, ej: f64, x: f64, y: f64) -> Option<f64> {
        let k = 2.0 * (ej - self.model.effective_potential(x, y));
        (k >= 0.0).then(|| k.sqrt())
    }
}

/// A state with the identity appended as its state transition matrix.
pub fn with_identity(z: &State) -> VarState {
    let mut s = [0.0; 20];
    s[..4].copy_from_slice(z);
    for i in 0..4 {
        s[4 + 5 * i] = 1.0;
    }
    s
}

/// The 4×4 matrix carried in a [`VarState`].
pub fn stm(s: &VarState) -> nalgebra::Matrix4<f64> {
    nalgebra::Matrix4::from_row_slice(&s[4..20])
}

/// The state part of a [`VarState`].
pub fn state(s: &VarState) -> State {
    [s[0], s[1], s[2], s[3]]
}

/// [`Frame::atol_scale`] for the units `length` (kpc) and `speed` (km/s).
pub fn atol_scale<const N: usize>(length: f64, speed: f64) -> [f64; N] {
    let (l_s, v_s) = crate::integrate::S_UNITS;
    let unit = [length / l_s, length / l_s, speed / v_s, speed / v_s];
    std::array::from_fn(|k| if k < 4 { unit[k] } else { unit[(k - 4) / 4] / unit[(k - 4) % 4] })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> Model {
        Model::from_file(format!("{}/../data/models/S.toml", env!("CARGO_MANIFEST_DIR"))).unwrap()
    }

    #[test]
    fn jacobian_matches_finite_differences_of_the_equations_of_motion() {
        let m = model();
        let f = Frame::new(&m);
        let z = [1.3, -0.7, 40.0, 120.0];
        let s = f.rhs_var(&with_identity(&z));
        for j in 0..4 {
            let h = 1e-5 * if j < 2 { 1.0 } else { 100.0 };
            let (mut a, mut b) = (z, z);
            a[j] += h;
            b[j] -= h;
            let (fa, fb) = (f.rhs(&a), f.rhs(&b));
            for i in 0..4 {
                let num = (fa[i] - fb[i]) / (2.0 * h);
                let scale = 1.0 + num.abs();
                assert!((s[4 + 4 * i + j] - num).abs() < 1e-6 * scale, "J[{i}][{j}] = {}, fd {num}", s[4 + 4 * i + j]);
            }
        }
    }

    #[test]
    fn jacobi_energy_rate_vanishes_along_the_flow() {
        let m = model();
        let f = Frame::new(&m);
        for z in [[1.3, -0.7, 40.0, 120.0], [4.0, 2.0, -80.0, 10.0], [0.2, 0.1, 5.0, -30.0]] {
            let dz = f.rhs(&z);
            let g = f.grad_effective(z[0], z[1]);
            // dE_J/dt = v·v̇ + ∇Φ_eff·v: the Coriolis term does no work.
            let rate = z[2] * dz[2] + z[3] * dz[3] + g[0] * z[2] + g[1] * z[3];
            let scale = (z[2] * dz[2]).abs() + (z[3] * dz[3]).abs();
            assert!(rate.abs() < 1e-12 * scale, "dE_J/dt = {rate}");
        }
    }

    #[test]
    fn circular_orbits_without_the_bar_turn_at_omega_minus_omega_p() {
        // Analytic solution of the bar-frame equations (B&T eq. 3.116): in the axisymmetric part
        // alone a circular orbit of radius R turns at Ω(R) − Ω_p, prograde inside corotation and
        // retrograde outside. A wrong sign of the Coriolis or the centrifugal term breaks this,
        // though it leaves dE_J/dt = 0 and the Jacobian consistent.
        let m = model().without_bar();
        let f = Frame::new(&m);
        for r in [0.5, 3.0, 9.0] {
            let w = m.omega(r) - m.pattern_speed;
            let z0 = [r, 0.0, 0.0, w * r];
            for turn in [0.25, 1.0] {
                let t = turn * 2.0 * std::f64::consts::PI / w.abs();
                let (z, _) = crate::integrate::integrate(&f, &z0, t, 1e-13).unwrap();
                let (s, c) = (w * t).sin_cos();
                let want = [r * c, r * s, -w * r * s, w * r * c];
                let pos = (z[0] - want[0]).hypot(z[1] - want[1]) / r;
                let vel = (z[2] - want[2]).hypot(z[3] - want[3]) / (w * r).abs();
                assert!(pos < 1e-11 && vel < 1e-11, "R = {r}, {turn} turn: {z:?} vs {want:?} ({pos:e}, {vel:e})");
            }
        }
    }
}
