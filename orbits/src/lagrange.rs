//! The five Lagrange points of the full rotating potential, Binney & Tremaine convention:
//! L1/L2 on the bar major axis (x), L3 at the centre, L4/L5 on the minor axis (y).

use crate::model::Model;
use crate::potential::Potential;
use crate::roots::all_roots_log;

/// An equilibrium of the bar frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LagrangePoint {
    pub x: f64,
    pub y: f64,
    /// Φ_eff = Φ − ½Ω_p²R² there, (km/s)².
    pub ej: f64,
    /// Linearly stable: all four eigenvalues of the linearised bar-frame motion imaginary.
    pub stable: bool,
}

/// L1 … L5 in order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LagrangePoints {
    pub points: [LagrangePoint; 5],
}

impl LagrangePoints {
    pub const NAMES: [&'static str; 5] = ["L1", "L2", "L3", "L4", "L5"];
}

/// Linear stability at an equilibrium. With A = Φ_xx − Ω², B = Φ_yy − Ω², C = Φ_xy, the
/// bar-frame motion has λ⁴ + (A + B + 4Ω²) λ² + (AB − C²) = 0; it is stable when both roots
/// λ² are real and negative.
pub fn linearly_stable(model: &Model, x: f64, y: f64) -> bool {
    let h = model.hessian([x, y, 0.0]);
    let om2 = model.pattern_speed.powi(2);
    let (a, b, c) = (h[0][0] - om2, h[1][1] - om2, h[0][1]);
    let p = a + b + 4.0 * om2;
    let q = a * b - c * c;
    p > 0.0 && q > 0.0 && p * p - 4.0 * q >= 0.0
}

/// The outermost zero of ∂Φ_eff/∂s along the unit direction `dir` (the corotation-scale one).
fn axis_equilibrium(model: &Model, dir: [f64; 2]) -> Option<f64> {
    let om2 = model.pattern_speed.powi(2);
    let f = |s: f64| {
        let a = model.acceleration_plane(s * dir[0], s * dir[1]);
        // ∂Φ_eff/∂s = −a·dir − Ω² s
        -(a[0] * dir[0] + a[1] * dir[1]) - om2 * s
    };
    all_roots_log(f, 1e-3, 200.0, 2000, 1e-10).last().copied()
}

fn point(model: &Model, x: f64, y: f64) -> LagrangePoint {
    LagrangePoint { x, y, ej: model.effective_potential(x, y), stable: linearly_stable(model, x, y) }
}

impl LagrangePoints {
    /// None when the rotating potential has no equilibrium on an axis within 200 kpc.
    pub fn of(model: &Model) -> Option<Self> {
        let l1 = axis_equilibrium(model, [1.0, 0.0])?;
        let l2 = axis_equilibrium(model, [-1.0, 0.0])?;
        let l4 = axis_equilibrium(model, [0.0, 1.0])?;
        let l5 = axis_equilibrium(model, [0.0, -1.0])?;
        Some(Self {
            points: [
                point(model, l1, 0.0),
                point(model, -l2, 0.0),
                point(model, 0.0, 0.0),
                point(model, 0.0, l4),
                point(model, 0.0, -l5),
            ],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix4;

    fn model(name: &str) -> Model {
        Model::from_file(format!("{}/../data/models/{name}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap()
    }

    /// The root finder is asked for 1e-10 kpc; 1e-8 leaves room for the Hessian's rounding. (L3
    /// is the centre by symmetry and passes trivially; L1, L2, L4 and L5 carry the test.)
    #[test]
    fn effective_force_vanishes_at_every_point_to_1e_8_kpc() {
        for name in ["S", "A"] {
            let m = model(name);
            let om2 = m.pattern_speed.powi(2);
            for p in LagrangePoints::of(&m).unwrap().points {
                let a = m.acceleration_plane(p.x, p.y);
                let g = [-a[0] - om2 * p.x, -a[1] - om2 * p.y];
                let h = m.hessian([p.x, p.y, 0.0]);
                // Newton step to the true equilibrium: its length bounds the position error.
                let (hxx, hyy) = (h[0][0] - om2, h[1][1] - om2);
                let step = ((g[0] / hxx).powi(2) + (g[1] / hyy).powi(2)).sqrt();
                assert!(step < 1e-8, "{name}: {p:?} is {step} kpc from equilibrium");
            }
        }
    }

    /// Stability from the eigenvalues of the 4×4 linearised bar-frame system, independently of
    /// the characteristic-polynomial test.
    fn stable_by_eigenvalues(m: &Model, x: f64, y: f64) -> bool {
        let om = m.pattern_speed;
        let h = m.hessian([x, y, 0.0]);
        let (a, b, c) = (h[0][0] - om * om, h[1][1] - om * om, h[0][1]);
        #[rustfmt::skip]
        let jac = Matrix4::new(
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            -a, -c, 0.0, 2.0 * om,
            -c, -b, -2.0 * om, 0.0,
        );
        jac.complex_eigenvalues().iter().all(|l| l.re.abs() < 1e-6 * om)
    }

    #[test]
    fn stability_agrees_with_the_eigenvalues_of_the_linearised_motion() {
        for name in ["S", "A"] {
            let m = model(name);
            let lp = LagrangePoints::of(&m).unwrap();
            for (n, p) in LagrangePoints::NAMES.iter().zip(lp.points) {
                assert_eq!(p.stable, stable_by_eigenvalues(&m, p.x, p.y), "{name} {n}");
            }
            // L1/L2 are saddles of Φ_eff; L3 is its minimum.
            assert!(!lp.points[0].stable && !lp.points[1].stable && lp.points[2].stable);
        }
    }
}
