//! The nearest closed orbit to a bar-frame point and velocity direction, over sampled members of
//! every family: how gas particles are matched to x1 and x2 orbits.

use super::FamilyName;

/// One sample of a closed orbit, for the classifier.
#[derive(Clone, Copy, Debug)]
pub(super) struct ClassPoint {
    pub(super) x: f64,
    pub(super) y: f64,
    pub(super) ux: f64,
    pub(super) uy: f64,
    /// The orbit's speed there, km/s.
    pub(super) speed: f64,
    pub(super) family: FamilyName,
    pub(super) orbit: usize,
    pub(super) ej: f64,
}

/// Which of the candidate samples [`Classifier::nearest`] takes: all lie within the distance
/// asked for, with the direction of motion within the angle asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MatchBy {
    /// The nearest in position. Where two families' orbits both pass near (x2 and x3 fill one
    /// region), the nearest *sample* decides, so the shares move with the orbits' sampling.
    Position,
    /// The one whose velocity vector (speed and direction) is nearest the query's: the orbit the
    /// gas moves along, converged in the sampling (README, "Flow analysis").
    #[default]
    Velocity,
}

impl MatchBy {
    pub const ALL: [MatchBy; 2] = [MatchBy::Position, MatchBy::Velocity];

    pub fn name(self) -> &'static str {
        match self {
            MatchBy::Position => "position",
            MatchBy::Velocity => "velocity",
        }
    }

    pub fn from_name(name: &str) -> Option<MatchBy> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// What [`Classifier::nearest`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    pub family: FamilyName,
    /// Distance from the query point to the orbit, kpc.
    pub distance: f64,
    /// cos of the angle between the query velocity and the orbit's direction there.
    pub alignment: f64,
    /// E_J of that closed orbit, (km/s)².
    pub ej: f64,
    /// Index of the orbit in the classifier's list (family order, branch order).
    pub orbit: usize,
}

/// Nearest closed orbit of any family to a bar-frame point, with a matching velocity direction.
/// Samples are binned on a uniform grid for fast queries.
#[derive(Clone, Debug)]
pub struct Classifier {
    cell: f64,
    x0: f64,
    y0: f64,
    nx: usize,
    ny: usize,
    bins: Vec<Vec<ClassPoint>>,
}

impl Classifier {
    pub(super) fn new(points: Vec<ClassPoint>, cell: f64) -> Self {
        let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for p in &points {
            x0 = x0.min(p.x);
            y0 = y0.min(p.y);
            x1 = x1.max(p.x);
            y1 = y1.max(p.y);
        }
        if points.is_empty() {
            (x0, y0, x1, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        let nx = ((x1 - x0) / cell).ceil() as usize + 1;
        let ny = ((y1 - y0) / cell).ceil() as usize + 1;
        let mut bins = vec![Vec::new(); nx * ny];
        for p in points {
            let i = ((p.x - x0) / cell) as usize;
            let j = ((p.y - y0) / cell) as usize;
            bins[j.min(ny - 1) * nx + i.min(nx - 1)].push(p);
        }
        Self { cell, x0, y0, nx, ny, bins }
    }

    /// Among the sampled orbit points within `max_distance` kpc of (x, y) whose direction of
    /// motion is within acos(`min_alignment`) of (vx, vy), the nearest `by` position or by
    /// velocity. None when no sampled orbit point qualifies.
    #[allow(clippy::too_many_arguments)]
    pub fn nearest(
        &self,
        x: f64,
        y: f64,
        vx: f64,
        vy: f64,
        min_alignment: f64,
        max_distance: f64,
        by: MatchBy,
    ) -> Option<Nearest> {
        let v = (vx * vx + vy * vy).sqrt().max(1e-30);
        let (ux, uy) = (vx / v, vy / v);
        let r = (max_distance / self.cell).ceil() as i64;
        let ci = ((x - self.x0) / self.cell).floor() as i64;
        let cj = ((y - self.y0) / self.cell).floor() as i64;
        let mut best: Option<(f64, Nearest)> = None;
        for j in (cj - r).max(0)..=(cj + r).min(self.ny as i64 - 1) {
            for i in (ci - r).max(0)..=(ci + r).min(self.nx as i64 - 1) {
                for p in &self.bins[j as usize * self.nx + i as usize] {
                    let al = p.ux * ux + p.uy * uy;
                    if al < min_alignment {
                        continue;
                    }
                    let d = ((p.x - x).powi(2) + (p.y - y).powi(2)).sqrt();
                    if d > max_distance {
                        continue;
                    }
                    let score = match by {
                        MatchBy::Position => d,
                        MatchBy::Velocity => (p.ux * p.speed - vx).hypot(p.uy * p.speed - vy),
                    };
                    if best.is_none_or(|(s, _)| score < s) {
                        let hit = Nearest { family: p.family, distance: d, alignment: al, ej: p.ej, orbit: p.orbit };
                        best = Some((score, hit));
                    }
                }
            }
        }
        best.map(|(_, hit)| hit)
    }
}
