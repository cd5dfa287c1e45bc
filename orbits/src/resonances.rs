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
/// Bracketing grid points; roots closer than ~1% in R could merge, far finer than any feature
/// these models have.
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
