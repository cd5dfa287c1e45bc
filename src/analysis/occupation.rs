//! Which orbit family the gas occupies: each particle of the inner region is matched to a
//! closed orbit of the run's own model that passes within two of its smoothing lengths (the
//! resolution of the flow) with the same direction of motion (within 30°): by default the one
//! whose velocity there is nearest the particle's, or else the nearest (`MatchBy`).

use super::report::OrbitMatch;
use orbits::families::{Classifier, FamilyName};
use serde::Serialize;
use sim::snapshot::Snapshot;

/// cos 30°: the gas velocity must point along the orbit to within 30°.
pub const MIN_ALIGNMENT: f64 = 0.866_025_403_784_438_6;
/// A particle counts as on an orbit when the orbit passes within this many smoothing lengths.
pub const MAX_DISTANCE_H: f64 = 2.0;

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Occupation {
    /// The region examined, R < radius, kpc.
    pub radius: f64,
    pub particles: usize,
    /// Gas mass inside the radius, M☉.
    pub mass: f64,
    /// Mass fraction per family (of the whole inner mass), in FamilyName order.
    pub fractions: Vec<(String, f64)>,
    /// Mass fraction on no family's orbit.
    pub unmatched: f64,
    /// How the particles were matched to the orbits.
    #[serde(rename = "match")]
    pub orbit_match: OrbitMatch,
}

impl Occupation {
    pub fn fraction(&self, name: FamilyName) -> f64 {
        self.fractions.iter().find(|(n, _)| n == name.as_str()).map_or(0.0, |(_, f)| *f)
    }
}

/// The occupation of the families by the gas inside `radius`; `orbit_match.by` picks among the
/// orbit samples near a particle (the classifier holds `orbit_match.orbit_samples` per orbit).
pub fn occupation(snap: &Snapshot, classifier: &Classifier, radius: f64, orbit_match: OrbitMatch) -> Occupation {
    let mut per = vec![0.0; FamilyName::ALL.len()];
    let (mut mass, mut unmatched, mut n) = (0.0, 0.0, 0);
    for i in 0..snap.pos.len() {
        let [x, y] = snap.pos[i];
        if x.hypot(y) >= radius {
            continue;
        }
        n += 1;
        let m = snap.mass[i];
        mass += m;
        let [vx, vy] = snap.vel[i];
        match classifier.nearest(x, y, vx, vy, MIN_ALIGNMENT, MAX_DISTANCE_H * snap.h[i], orbit_match.by) {
            Some(hit) => per[FamilyName::ALL.iter().position(|f| *f == hit.family).unwrap()] += m,
            None => unmatched += m,
        }
    }
    let norm = if mass > 0.0 { 1.0 / mass } else { 0.0 };
    Occupation {
        radius,
        particles: n,
        mass,
        fractions: FamilyName::ALL.iter().zip(per).map(|(f, m)| (f.as_str().to_string(), m * norm)).collect(),
        unmatched: unmatched * norm,
        orbit_match,
    }
}
