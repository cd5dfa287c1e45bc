//! Shocked gas: particles compressed supersonically, −h∇·v > c_s (Section 4.1, Fig. 3), and the
//! loci they trace in the bar: the cusped-orbit (dust-lane) shock inside the bar and the 4/1
//! spiral shock near its end.
//!
//! The flow is point-symmetric, so particles are folded onto x ≥ 0 by (x, y) → (−x, −y).
//! Both shocks start on the major axis where the x1 family meets the 4/1 family (Section 4.1),
//! at R_41 = the smallest major-axis crossing of the model's 4/1 orbits (the inner 4:1
//! resonance if the model has no 4/1 family). The cusped-orbit shock is the shocked gas between
//! the outer ILR and R_41, running inward from the axis; the 4/1 spiral shock is the shocked gas
//! between R_41 and corotation, running outward. Each is summarised by where it meets the major
//! axis (the outermost, resp. innermost, folded x of its gas near the axis) and its distance
//! from the axis (median |y| of its gas).

use serde::Serialize;
use sim::snapshot::Snapshot;

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ShockLocus {
    /// Shocked particles in the locus.
    pub particles: usize,
    /// Their mass, M☉.
    pub mass: f64,
    /// Where the locus meets the bar major axis, kpc (largest |x| of its particles within
    /// `AXIS_BAND` of the axis); None if none lies near the axis.
    pub start_on_major_axis_kpc: Option<f64>,
    /// Median distance from the major axis, kpc.
    pub median_offset_kpc: f64,
    /// Median smoothing length of its particles, kpc: the resolution the offset is judged by.
    pub median_h_kpc: f64,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Shocks {
    /// Flag per particle: −h∇·v > c_s.
    #[serde(skip)]
    pub shocked: Vec<bool>,
    pub shocked_fraction: f64,
    pub cusped: Option<ShockLocus>,
    pub four_one: Option<ShockLocus>,
}

/// Distance from the major axis within which shocked gas counts as "on the axis", kpc: the
/// paper's Fig. 2 resolution scale (h ≲ 0.1 kpc) times a few.
pub const AXIS_BAND: f64 = 0.3;

/// Shocked flags and the two loci. `div` is ∇·v per particle; radii are from the run's model.
pub fn find_shocks(snap: &Snapshot, div: &[f64], c_s: f64, r_ilr: f64, r_41: f64, r_cr: f64) -> Shocks {
    let shocked: Vec<bool> = (0..snap.pos.len()).map(|i| -snap.h[i] * div[i] > c_s).collect();
    let n_shocked = shocked.iter().filter(|s| **s).count();
    let locus = |lo: f64, hi: f64, outermost: bool| {
        let mut pts: Vec<([f64; 2], f64)> = Vec::new();
        let mut hs: Vec<f64> = Vec::new();
        for (i, &[x, y]) in snap.pos.iter().enumerate() {
            let r = x.hypot(y);
            if shocked[i] && r >= lo && r < hi {
                let p = if x < 0.0 { [-x, -y] } else { [x, y] };
                pts.push((p, snap.mass[i]));
                hs.push(snap.h[i]);
            }
        }
        if pts.is_empty() {
            return None;
        }
        let mut offs: Vec<f64> = pts.iter().map(|(p, _)| p[1].abs()).collect();
        offs.sort_by(f64::total_cmp);
        let start = pts
            .iter()
            .filter(|(p, _)| p[1].abs() < AXIS_BAND)
            .map(|(p, _)| p[0])
            .fold(None, |a: Option<f64>, x| Some(a.map_or(x, |a| if outermost { a.max(x) } else { a.min(x) })));
        Some(ShockLocus {
            particles: pts.len(),
            mass: pts.iter().map(|(_, m)| m).sum(),
            start_on_major_axis_kpc: start,
            median_offset_kpc: offs[offs.len() / 2],
            median_h_kpc: {
                hs.sort_by(f64::total_cmp);
                hs[hs.len() / 2]
            },
        })
    };
    Shocks {
        shocked_fraction: n_shocked as f64 / snap.pos.len().max(1) as f64,
        cusped: locus(r_ilr, r_41, true),
        four_one: locus(r_41, r_cr, false),
        shocked,
    }
}
