//! Symmetric periodic orbits of the bar frame: the Newton finder and linear stability.
//!
//! The potential is symmetric under x → −x and y → −y, so the bar-frame flow has two reversing
//! symmetries, (x, y, ẋ, ẏ, t) → (x, −y, −ẋ, ẏ, −t) and (−x, y, ẋ, −ẏ, −t) (Hénon 1965;
//! Contopoulos & Papayannopoulos 1980). An orbit that crosses an axis perpendicularly twice is
//! periodic and symmetric about that axis. We launch from the positive minor axis,
//! z₀ = (0, y₀, u₀, 0), and integrate to the first crossing of x = 0 at y < 0 moving the
//! opposite way; the orbit is periodic when that crossing is perpendicular too, ẏ_c = 0, and
//! its period is twice the crossing time. Launching from the minor axis keeps the shooting
//! regular for the cusped and looped x1 orbits, whose major-axis ends have zero or reversed
//! velocity; each orbit is still recorded by its perpendicular crossing of the positive x axis.
//!
//! Newton's method acts on (y₀, u₀) with the two equations ẏ_c(y₀, u₀) = 0 and either
//! E_J(y₀, u₀) = E_J* (an orbit at given energy) or a pseudo-arclength plane (continuation).
//! The Jacobian of ẏ_c comes from the variational equations, corrected for the moving crossing
//! time: δz_c = (I − f(z_c) e_xᵀ / ẋ_c) Φ(t_c) δz₀ (e.g. Parker & Chua 1989, §4.2).
//!
//! Stability: with the reversing symmetry R = diag(−1, 1, 1, −1) of the minor axis, the
//! monodromy over the full period is M = R Φ_h⁻¹ R Φ_h, Φ_h the state transition matrix over
//! the half period. Its eigenvalues are {1, 1, λ, 1/λ}. The 2×2 monodromy of the section x = 0
//! in coordinates (y, ẏ) at fixed E_J has trace λ + 1/λ; the stability index is
//! k = ½ tr (Hénon 1965), stable for |k| < 1.

use crate::frame::{stm, with_identity, Frame, State, VarState};
use crate::integrate::{find_crossing, integrate, sample_orbit, IntegrationError, SearchOptions, Section};
use nalgebra::{Matrix2, Matrix4, Vector2};
use thiserror::Error;

/// Convergence: |ẏ_c| / |u₀| below this, i.e. the return map closes to 1e-10 relative.
pub const RESIDUAL_TOL: f64 = 1e-10;
/// Convergence of the E_J or plane constraint, in the scaled variables (y₀/L, u₀/V) of the
/// search's units L and V ([`SearchOptions::length`], [`SearchOptions::speed`]).
pub const CONSTRAINT_TOL: f64 = 1e-12;

/// Why no periodic orbit was found.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FindError {
    #[error("integration failed: {0}")]
    Integration(#[from] IntegrationError),
    /// `residual` is ẏ_c at the last iterate, `tolerance` what it had to fall below
    /// ([`RESIDUAL_TOL`] of max(|u₀|, V/100), V the search's unit of speed: 1 km/s in S); `constraint` the E_J or continuation-plane
    /// constraint's residual there (scaled, to fall below [`CONSTRAINT_TOL`]).
    #[error(
        "Newton did not converge in {iterations} iterations (ẏ_c = {residual:.2e} km/s against a tolerance of \
         {tolerance:.2e} km/s; the E_J or plane constraint {constraint:.2e} against {CONSTRAINT_TOL:.0e})"
    )]
    NoConvergence { residual: f64, tolerance: f64, constraint: f64, iterations: usize },
    #[error("Newton's Jacobian is singular after {iterations} iterations (ẏ_c = {residual:.2e} km/s)")]
    Singular { residual: f64, iterations: usize },
    #[error("the launch point lies outside the zero-velocity curve")]
    Forbidden,
    #[error("Newton left the positive minor axis (y₀ = {y0:.3e} kpc after {iterations} iterations)")]
    LeftTheAxis { y0: f64, iterations: usize },
}

/// The half orbit from the minor axis to its next opposite crossing, with what we learn on the way.
#[derive(Clone, Debug)]
pub struct HalfOrbit {
    /// Crossing time, kpc/(km/s).
    pub t: f64,
    /// State and state transition matrix at the crossing.
    pub end: VarState,
    /// Apocentres (maxima of R) over the full period.
    pub apocentres: usize,
    pub max_abs_x: f64,
    pub max_abs_y: f64,
    /// Crossings of x = 0 up to and including the returning one.
    pub crossings: usize,
    /// The azimuth turned about the centre on the way, rad: π for a prograde half orbit, −π for a
    /// retrograde one (summed over the integrator's steps by [`step_turn`]).
    pub turn: f64,
}

/// The angle from `a` to `b`, in (−π, π].
fn angle_step(a: f64, b: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let d = (b - a).rem_euclid(TAU);
    if d > PI {
        d - TAU
    } else {
        d
    }
}

/// The azimuth turned about the centre in one integrator step of length `dt` from state `a`
/// (x, y, ẋ, ẏ) to state `b`, rad. The two positions alone give it only modulo 2π, so a step
/// that turns by more than π (one passing close by the centre) would read as a turn the other
/// way. Where they are more than π/2 apart the step is followed along the cubic Hermite curve
/// through its end states, halved until each piece turns by less than π/2; a step whose end
/// positions lie less than π/2 apart is taken as it reads, so one step turning by more than 3π/2
/// would read wrongly (no step of the search turns so far). (Neither end's angular
/// momentum tells the sense: in the bar frame a prograde pass by the centre has x ẏ − y ẋ < 0
/// at both ends, −Ω_p R² outweighing the small inertial one.)
pub fn step_turn(a: &[f64], b: &[f64], dt: f64) -> f64 {
    let at = |s: f64| {
        // Hermite basis on [0, 1]: positions at the ends, velocities × dt as the slopes.
        let (s2, s3) = (s * s, s * s * s);
        let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, 3.0 * s2 - 2.0 * s3, s3 - s2);
        let c = |k: usize| h00 * a[k] + h10 * dt * a[k + 2] + h01 * b[k] + h11 * dt * b[k + 2];
        c(1).atan2(c(0))
    };
    fn along(at: &dyn Fn(f64) -> f64, (s0, phi0): (f64, f64), (s1, phi1): (f64, f64), depth: u32) -> f64 {
        let d = angle_step(phi0, phi1);
        // A NaN, which no halving would resolve, is returned as it is.
        if !d.is_finite() || d.abs() <= std::f64::consts::FRAC_PI_2 || depth == 0 {
            return d;
        }
        let mid = 0.5 * (s0 + s1);
        let phi_mid = at(mid);
        along(at, (s0, phi0), (mid, phi_mid), depth - 1) + along(at, (mid, phi_mid), (s1, phi1), depth - 1)
    }
    along(&at, (0.0, a[1].atan2(a[0])), (1.0, b[1].atan2(b[0])), 40)
}

/// Integrate the variational system from (0, y₀, u₀, 0) to the returning crossing.
pub fn half_orbit(frame: &Frame, y0: f64, u0: f64, opts: &SearchOptions) -> Result<HalfOrbit, IntegrationError> {
    let z0 = with_identity(&[0.0, y0, u0, 0.0]);
    let (mut interior_max, mut first_sign, mut last_rdot) = (0usize, 0.0f64, 0.0f64);
    let (mut mx, mut my) = (0.0f64, y0.abs());
    let (mut turn, mut last, mut t_last) = (0.0f64, [0.0, y0, u0, 0.0], 0.0f64);
    let cr = find_crossing(
        |s| frame.rhs_var(s),
        &z0,
        Section::MinorAxis,
        opts,
        |c| c.z[1] < 0.0 && (c.z[2] > 0.0) != (u0 > 0.0),
        |t, z| {
            let rdot = z[0] * z[2] + z[1] * z[3];
            if first_sign == 0.0 {
                first_sign = rdot.signum();
            } else if last_rdot > 0.0 && rdot <= 0.0 {
                interior_max += 1;
            }
            last_rdot = rdot;
            mx = mx.max(z[0].abs());
            my = my.max(z[1].abs());
            turn += step_turn(&last, &z[..4], t - t_last);
            (last, t_last) = ([z[0], z[1], z[2], z[3]], t);
        },
    )?;
    turn += step_turn(&last, &cr.z.as_slice()[..4], cr.t - t_last);
    // The launch and return points are both apocentres when R first decreases.
    let ends = if first_sign < 0.0 { 1 } else { 0 };
    Ok(HalfOrbit {
        t: cr.t,
        end: cr.z,
        apocentres: 2 * (interior_max + ends),
        max_abs_x: mx,
        max_abs_y: my,
        crossings: cr.count,
        turn,
    })
}

/// ẏ at the returning crossing and its gradient with respect to (y₀, u₀).
pub fn residual(frame: &Frame, h: &HalfOrbit) -> (f64, [f64; 2]) {
    let z: State = [h.end[0], h.end[1], h.end[2], h.end[3]];
    let f = frame.rhs(&z);
    let phi = stm(&h.end);
    // Row ẏ of (I − f e_xᵀ/ẋ) Φ, columns y₀ (1) and u₀ (2).
    let g = |j: usize| phi[(3, j)] - f[3] / f[0] * phi[(0, j)];
    (z[3], [g(1), g(2)])
}

/// The second Newton equation.
#[derive(Clone, Copy, Debug)]
pub enum Constraint {
    /// E_J = value, (km/s)².
    Energy(f64),
    /// n · (p − p₀) = 0 in the scaled variables p = (y₀/L, u₀/V).
    Plane { p0: [f64; 2], n: [f64; 2] },
}

/// A converged launch point and its half orbit.
#[derive(Clone, Debug)]
pub struct Solution {
    pub y0: f64,
    pub u0: f64,
    pub half: HalfOrbit,
    /// ∇ẏ_c in the scaled variables (the continuation tangent is perpendicular to it).
    pub grad: [f64; 2],
    pub iterations: usize,
}

/// Newton's method on (y₀, u₀) from `guess`.
pub fn correct(
    frame: &Frame,
    guess: [f64; 2],
    constraint: Constraint,
    opts: &SearchOptions,
    max_iter: usize,
) -> Result<Solution, FindError> {
    let (mut y0, mut u0) = (guess[0], guess[1]);
    let (l_scale, v_scale) = (opts.length, opts.speed);
    let tolerance = |u0: f64| RESIDUAL_TOL * u0.abs().max(0.01 * v_scale);
    let mut it = 0;
    loop {
        if y0 <= 0.0 {
            return Err(FindError::LeftTheAxis { y0, iterations: it });
        }
        let half = half_orbit(frame, y0, u0, opts)?;
        let (r, g) = residual(frame, &half);
        let gs = [g[0] * l_scale / v_scale, g[1]];
        let (c, cg) = match constraint {
            Constraint::Energy(ej) => {
                let e = frame.model.jacobi_energy(0.0, y0, u0, 0.0);
                let ge = frame.grad_effective(0.0, y0);
                let v2 = v_scale * v_scale;
                ((e - ej) / v2, [ge[1] * l_scale / v2, u0 * v_scale / v2])
            }
            Constraint::Plane { p0, n } => (n[0] * (y0 / l_scale - p0[0]) + n[1] * (u0 / v_scale - p0[1]), n),
        };
        let done = r.abs() < tolerance(u0) && c.abs() < CONSTRAINT_TOL;
        if done {
            return Ok(Solution { y0, u0, half, grad: gs, iterations: it });
        }
        if it == max_iter || !r.is_finite() {
            return Err(FindError::NoConvergence {
                residual: r,
                tolerance: tolerance(u0),
                constraint: c,
                iterations: it,
            });
        }
        let jm = Matrix2::new(gs[0], gs[1], cg[0], cg[1]);
        let rhs = Vector2::new(-r / v_scale, -c);
        let Some(dp) = jm.lu().solve(&rhs) else {
            return Err(FindError::Singular { residual: r, iterations: it });
        };
        // Damp steps that would jump across the diagram.
        let len = dp.norm();
        let damp = if len > 0.2 { 0.2 / len } else { 1.0 };
        y0 += damp * dp[0] * l_scale;
        u0 += damp * dp[1] * v_scale;
        it += 1;
    }
}

/// A symmetric periodic orbit with its stability.
#[derive(Clone, Debug)]
pub struct PeriodicOrbit {
    /// Jacobi energy, (km/s)².
    pub ej: f64,
    /// Launch on the positive minor axis: (0, y₀, u₀, 0), kpc and km/s (u₀ < 0 for a prograde
    /// orbit, except one with a loop at the minor axis, launched from the loop's tip).
    pub y0: f64,
    pub u0: f64,
    /// Perpendicular crossing of the positive x axis: (x₀, 0, 0, v₀); v₀ > 0 for prograde orbits
    /// except the looped members, whose crossing is the loop tip.
    pub x0: f64,
    pub vy0: f64,
    /// Period, kpc/(km/s) (use [`crate::units::to_gyr`] for Gyr).
    pub period: f64,
    /// Stability index k = ½ tr of the 2×2 section monodromy.
    pub stability: f64,
    pub stable: bool,
    /// Moduli of the four eigenvalues of the 4×4 monodromy, descending.
    pub eigen_moduli: [f64; 4],
    pub monodromy: Matrix4<f64>,
    /// |ẏ|/|u₀| at the half-period crossing: how closely the orbit closes (relative).
    pub residual: f64,
    /// Orbits symmetric about both axes cross the x axis perpendicularly a quarter period after
    /// the minor axis: the size of (y/L, ẋ/V) there, in the search's units L and V.
    pub double_symmetry_defect: f64,
    /// Shape: the sense of rotation (prograde: the half orbit turns by +π about the centre, the
    /// bar's sense; not the sign of u₀, which a loop at the minor axis reverses), extents and
    /// apocentres per period.
    pub prograde: bool,
    pub max_abs_x: f64,
    pub max_abs_y: f64,
    pub apocentres: usize,
    /// Crossings of the minor axis per half period.
    pub crossings: usize,
}

impl PeriodicOrbit {
    /// Assemble the orbit from a converged launch.
    /// The quarter period is integrated at `opts.tol`; the symmetry defect is in its units.
    pub fn from_solution(frame: &Frame, sol: &Solution, opts: &SearchOptions) -> Result<Self, IntegrationError> {
        let (y0, u0, h) = (sol.y0, sol.u0, &sol.half);
        let phi_h = stm(&h.end);
        let r = Matrix4::from_diagonal(&nalgebra::Vector4::new(-1.0, 1.0, 1.0, -1.0));
        // The flow keeps volume (det Φ = 1), so a singular Φ means the integration went wrong:
        // the index is then NaN (unstable, and said so), not the 0 a zero inverse would give.
        let m = match phi_h.try_inverse() {
            Some(inv) => r * inv * r * phi_h,
            None => Matrix4::from_element(f64::NAN),
        };
        let stability = 0.5 * section_monodromy(frame, &m, y0, u0).trace();
        let mut moduli: Vec<f64> = if m.iter().all(|x| x.is_finite()) {
            m.complex_eigenvalues().iter().map(|c| c.norm()).collect()
        } else {
            vec![f64::NAN; 4]
        };
        moduli.sort_by(|a, b| b.total_cmp(a));
        let period = 2.0 * h.t;
        let (q, _) = integrate(frame, &[0.0, y0, u0, 0.0], 0.25 * period, opts.tol)?;
        // The orbit is symmetric about both axes, so it is its own turn by 180°: where the
        // quarter period ends on the negative x axis, its crossing of the positive one is the
        // point turned. (By the sense at launch alone, a 4/1 orbit near corotation whose
        // quarter period ends on the other side was recorded at x₀ < 0.)
        let (x0, vy0) = if q[0] < 0.0 { (-q[0], -q[3]) } else { (q[0], q[3]) };
        Ok(Self {
            ej: frame.model.jacobi_energy(0.0, y0, u0, 0.0),
            y0,
            u0,
            x0,
            vy0,
            period,
            stability,
            stable: stability.abs() < 1.0,
            eigen_moduli: [moduli[0], moduli[1], moduli[2], moduli[3]],
            monodromy: m,
            residual: h.end[3].abs() / u0.abs(),
            double_symmetry_defect: q[1].abs() / opts.length + q[2].abs() / opts.speed,
            prograde: h.turn > 0.0,
            max_abs_x: h.max_abs_x.max(x0.abs()),
            max_abs_y: h.max_abs_y,
            apocentres: h.apocentres,
            crossings: h.crossings,
        })
    }

    /// The orbit at energy `ej` nearest a launch guess `y0` on the minor axis, launched with
    /// u₀ < 0 when `prograde` (the sense of every prograde orbit but those looped at the minor
    /// axis).
    pub fn at_energy(frame: &Frame, ej: f64, y0: f64, prograde: bool, opts: &SearchOptions) -> Result<Self, FindError> {
        let v = frame.speed_at(ej, 0.0, y0).ok_or(FindError::Forbidden)?;
        let u0 = if prograde { -v } else { v };
        let sol = correct(frame, [y0, u0], Constraint::Energy(ej), opts, 15)?;
        Ok(Self::from_solution(frame, &sol, opts)?)
    }

    /// The launch state (0, y₀, u₀, 0).
    pub fn launch(&self) -> State {
        [0.0, self.y0, self.u0, 0.0]
    }

    /// `n + 1` samples over one period from the launch point; times in kpc/(km/s).
    pub fn sample(&self, frame: &Frame, n: usize, tol: f64) -> Result<Vec<(f64, State)>, IntegrationError> {
        sample_orbit(frame, &self.launch(), self.period, n, tol)
    }

    /// |z(T) − z(0)| after integrating one full period afresh, relative: positions over the
    /// orbit's size, velocities over its launch speed (the larger of the two).
    pub fn closure(&self, frame: &Frame, tol: f64) -> Result<f64, IntegrationError> {
        let (z, _) = integrate(frame, &self.launch(), self.period, tol)?;
        Ok(self.relative_distance(&z))
    }

    /// The relative distance of a state from the launch state (see [`Self::closure`]).
    pub fn relative_distance(&self, z: &State) -> f64 {
        let z0 = self.launch();
        let (l, v) = (self.max_abs_x.max(self.max_abs_y), self.u0.abs());
        let dr = ((z[0] - z0[0]).powi(2) + (z[1] - z0[1]).powi(2)).sqrt() / l;
        let dv = ((z[2] - z0[2]).powi(2) + (z[3] - z0[3]).powi(2)).sqrt() / v;
        dr.max(dv)
    }

    /// Period in Gyr.
    pub fn period_gyr(&self) -> f64 {
        crate::units::to_gyr(self.period)
    }
}

/// The 2×2 monodromy of the section x = 0 in coordinates (y, ẏ) at fixed E_J, from the 4×4
/// monodromy `m` of the orbit launched at (0, y₀, u₀, 0).
pub fn section_monodromy(frame: &Frame, m: &Matrix4<f64>, y0: f64, u0: f64) -> Matrix2<f64> {
    let z0 = [0.0, y0, u0, 0.0];
    let f = frame.rhs(&z0);
    let gy = frame.grad_effective(0.0, y0)[1];
    let mut out = Matrix2::zeros();
    // Section perturbations (δy, δẏ) with δẋ from E_J: Φ_eff,y δy + ẋ δẋ + ẏ δẏ = 0 (ẏ = 0).
    for (col, dz0) in [[0.0, 1.0, -gy / u0, 0.0], [0.0, 0.0, 0.0, 1.0]].iter().enumerate() {
        let dz = m * nalgebra::Vector4::from_column_slice(dz0);
        // Back onto the section along the flow: remove the δx component.
        let s = dz[0] / f[0];
        out[(0, col)] = dz[1] - f[1] * s;
        out[(1, col)] = dz[3] - f[3] * s;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;

    fn model(name: &str) -> Model {
        Model::from_file(format!("{}/../data/models/{name}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap()
    }

    /// An x1-like orbit of S at a moderate energy, found from a circular-orbit guess.
    fn some_x1(m: &Model) -> PeriodicOrbit {
        let fr = Frame::new(m);
        let opts = SearchOptions::for_frame(&fr, 20.0);
        let r = 3.0;
        let ej = m.effective_potential(0.0, r) + 0.5 * (m.circular_speed(r) - m.pattern_speed * r).powi(2);
        PeriodicOrbit::at_energy(&fr, ej, r, true, &opts).unwrap()
    }

    #[test]
    fn monodromy_matches_finite_differences_of_the_flow() {
        let m = model("S");
        let fr = Frame::new(&m);
        let po = some_x1(&m);
        let z0 = po.launch();
        let units = SearchOptions::for_frame(&fr, 1.0);
        let scale = [units.length, units.length, units.speed, units.speed];
        // Centred differences at steps h and 2h, Richardson-extrapolated (the h² error cancels):
        // small steps would be swamped by the integrator's own rounding (~1e-9 kpc over the
        // period at tol 1e-14), large ones by the flow's curvature.
        let centred = |j: usize, h: f64| {
            let (mut a, mut b) = (z0, z0);
            a[j] += h;
            b[j] -= h;
            let (za, _) = integrate(&fr, &a, po.period, 1e-14).unwrap();
            let (zb, _) = integrate(&fr, &b, po.period, 1e-14).unwrap();
            [0, 1, 2, 3].map(|i| (za[i] - zb[i]) / (2.0 * h))
        };
        for j in 0..4 {
            let h = 1e-4 * scale[j];
            let (d1, d2) = (centred(j, h), centred(j, 2.0 * h));
            for i in 0..4 {
                let fd = (4.0 * d1[i] - d2[i]) / 3.0;
                let norm = scale[j] / scale[i];
                let err = (fd - po.monodromy[(i, j)]).abs() * norm;
                assert!(
                    err < 1e-6 * (1.0 + po.monodromy[(i, j)].abs() * norm),
                    "M[{i}][{j}] = {} vs fd {fd}",
                    po.monodromy[(i, j)]
                );
            }
        }
    }

    #[test]
    fn monodromy_has_the_unit_pair_and_the_index_matches_its_trace() {
        let m = model("S");
        let po = some_x1(&m);
        // Two eigenvalues 1 (along the flow and across energies), the other pair λ, 1/λ.
        let tr = po.monodromy.trace();
        assert!(
            (po.stability - 0.5 * (tr - 2.0)).abs() < 1e-6,
            "k = {} vs (tr M − 2)/2 = {}",
            po.stability,
            0.5 * (tr - 2.0)
        );
        // The flow is Hamiltonian: in canonical coordinates (x, y, p_x, p_y), p = v + Ω_p × r
        // of the rotating frame, one period is symplectic, Mᵀ J M = J (which det M = 1 alone,
        // true of M = R Φ⁻¹ R Φ for any Φ, does not show).
        let om = m.pattern_speed;
        let mut t = nalgebra::Matrix4::<f64>::identity();
        (t[(2, 1)], t[(3, 0)]) = (-om, om);
        let mc = t * po.monodromy * t.try_inverse().unwrap();
        let mut j = nalgebra::Matrix4::<f64>::zeros();
        (j[(0, 2)], j[(1, 3)], j[(2, 0)], j[(3, 1)]) = (1.0, 1.0, -1.0, -1.0);
        let defect = (mc.transpose() * j * mc - j).abs().max();
        assert!(defect < 1e-6 * mc.abs().max().powi(2), "Mᵀ J M − J: {defect:e}");
        let prod = po.eigen_moduli.iter().product::<f64>();
        assert!((prod - 1.0).abs() < 1e-8);
        // The unit pair itself: one period maps the flow direction at the launch point onto
        // itself (a displacement along the orbit stays one), M ż₀ = ż₀, and the energy direction
        // gives a second eigenvalue 1 (a Jordan block, so it is found only to ~√ε).
        let fr = Frame::new(&m);
        let f0 = nalgebra::Vector4::from(fr.rhs(&po.launch()));
        let mapped = po.monodromy * f0;
        assert!((mapped - f0).norm() < 1e-8 * f0.norm(), "M ż₀ = {mapped:?} vs ż₀ = {f0:?}");
        let eig = po.monodromy.complex_eigenvalues();
        let near_one = eig.iter().filter(|l| (*l - nalgebra::Complex::new(1.0, 0.0)).norm() < 1e-3).count();
        assert_eq!(near_one, 2, "eigenvalues {eig:?}");
    }

    /// A step's turn about the centre on circles and straight lines, past π where a step passes
    /// the centre: of either sense on the circle, and prograde on a line that passes the centre
    /// prograde in an inertial frame, seen from one rotating faster (its end states have
    /// x ẏ − y ẋ < 0: a sign-based guard had turned it the wrong way).
    #[test]
    fn a_step_past_the_centre_turns_the_way_it_goes() {
        use std::f64::consts::PI;
        // On the unit circle at unit speed, counter-clockwise or clockwise: one step of `turn`.
        let on_circle = |phi: f64, sense: f64| [phi.cos(), phi.sin(), -sense * phi.sin(), sense * phi.cos()];
        for (turn, sense) in [(0.3, 1.0), (2.0, 1.0), (3.5, 1.0), (4.6, 1.0), (0.3, -1.0), (3.5, -1.0), (4.6, -1.0)] {
            let got = step_turn(&on_circle(0.4, sense), &on_circle(0.4 + sense * turn, sense), turn);
            assert!((got - sense * turn).abs() < 1e-12, "turn {turn}, sense {sense}: {got}");
        }
        // A straight line y = 0.01 passing above the centre from x = −1 to x = 1 turns clockwise.
        let got = step_turn(&[-1.0, 0.01, 1.0, 0.0], &[1.0, 0.01, 1.0, 0.0], 2.0);
        assert!((got + PI - 0.02).abs() < 1e-4, "{got}");
        // The inertial line y = −0.0005 kpc at 200 km/s from x = −0.05 to 0.05 kpc turns by
        // π − 0.02 about the centre; in a frame turning at Ω = 50 km/s/kpc, by Ω t = 0.025 less.
        let (omega, t_end) = (50.0, 0.1 / 200.0);
        let in_frame = |t: f64| {
            // Positions turned back by Ω t; velocities too, less Ω × r.
            let (x, y, (sin, cos)) = (-0.05 + 200.0 * t, -0.0005, (omega * t).sin_cos());
            let (xr, yr) = (x * cos + y * sin, -x * sin + y * cos);
            [xr, yr, 200.0 * cos + omega * yr, -200.0 * sin - omega * xr]
        };
        let (a, b) = (in_frame(0.0), in_frame(t_end));
        assert!(a[0] * a[3] - a[1] * a[2] < 0.0 && b[0] * b[3] - b[1] * b[2] < 0.0, "L < 0 at both ends");
        let got = step_turn(&a, &b, t_end);
        assert!((got - (PI - 0.02 - omega * t_end)).abs() < 1e-3, "{got}");
    }

    /// A 4/1 orbit near corotation in a long, heavy bar with a small loop at the minor axis, so
    /// that it is launched from the loop's tip with u₀ > 0 (found by the families of this model,
    /// which had recorded it at x₀ = −7.24 kpc between members at +7.23 and +7.26, and as
    /// retrograde by the sign of u₀). It is prograde, turning by +π about the centre each half
    /// period; x₀ is the positive axis's crossing, and the turned point lies on the orbit: from
    /// (x₀, 0, 0, v₀) half a period leads to (−x₀, 0, 0, −v₀).
    #[test]
    fn x0_is_the_crossing_of_the_positive_x_axis() {
        let text = "pattern_speed = 26.0\n[bulge]\nrho0 = 15.0\nr_core = 0.4\n[disk]\nmass = 1.5e11\nscale = 10.0\n\
                    [bar]\nrho0 = 0.6\na = 6.0\nb = 1.5\n";
        let m = Model::from_toml_str(text, "long-bar.toml", "long bar").unwrap();
        let fr = Frame::new(&m);
        let opts = SearchOptions::for_frame(&fr, 20.0);
        let po = PeriodicOrbit::at_energy(&fr, -104703.53715600536, 6.5047834182791755, false, &opts).unwrap();
        assert_eq!(po.apocentres, 4, "{po:?}");
        assert!(po.u0 > 0.0 && po.prograde, "{po:?}");
        assert!((po.x0 - 7.244).abs() < 1e-3, "{po:?}");
        let start = [po.x0, 0.0, 0.0, po.vy0];
        let (z, _) = integrate(&fr, &start, 0.5 * po.period, 1e-13).unwrap();
        let turned = [-z[0], -z[1], -z[2], -z[3]];
        let off = (0..4).map(|i| (turned[i] - start[i]).abs()).fold(0.0, f64::max);
        assert!(off < 1e-6, "half a period from (x0, 0, 0, v0) = {start:?}: {z:?}");
    }

    #[test]
    fn found_orbit_closes_and_is_point_symmetric() {
        let m = model("S");
        let fr = Frame::new(&m);
        let po = some_x1(&m);
        assert!(po.residual < RESIDUAL_TOL);
        let c = po.closure(&fr, 1e-13).unwrap();
        assert!(c < 1e-9, "closure {c:e}");
        // Half a period later the orbit is at −z₀.
        let (z, _) = integrate(&fr, &po.launch(), 0.5 * po.period, 1e-13).unwrap();
        let minus = [-z[0], -z[1], -z[2], -z[3]];
        assert!(po.relative_distance(&minus) < 1e-8, "{z:?} vs −{:?}", po.launch());
        assert!(po.double_symmetry_defect < 1e-8);
        assert!(po.prograde && po.x0 > po.y0, "an x1 orbit is elongated along the bar: {po:?}");
    }
}
