//! Naming arcs by orbit properties only (step 4 of the module docs): the shape class of each
//! orbit, cuts at E_J folds and class changes, and the family each arc's majority class names.
//! Two perpendicular arcs joined at a fold (the saddle-node where x2 and x3 are born together)
//! are told apart by shape, x3 being the more elongated; a perpendicular arc on its own, by
//! stability.

use super::continuation::SYMMETRY_TOL;
use super::{Branch, FamilyName};
use crate::periodic::PeriodicOrbit;

/// The shape class of one orbit: symmetric about both axes, sense, elongation and apocentres
/// per period.
type Class = (bool, bool, bool, usize);

fn class_of(o: &PeriodicOrbit) -> Class {
    (o.double_symmetry_defect < SYMMETRY_TOL, o.prograde, o.max_abs_x > o.max_abs_y, o.apocentres)
}

/// Median axis ratio (long over short extent) of an arc's orbits.
fn median_axis_ratio(orbits: &[PeriodicOrbit]) -> f64 {
    let mut r: Vec<f64> = orbits.iter().map(|o| o.max_abs_x.max(o.max_abs_y) / o.max_abs_x.min(o.max_abs_y)).collect();
    r.sort_by(f64::total_cmp);
    r[r.len() / 2]
}

fn name_of(class: Class, stable_fraction: f64, ratio: f64) -> Option<FamilyName> {
    let (symmetric, prograde, along, apocentres) = class;
    // The five families are symmetric about both axes; orbits symmetric about the minor axis
    // only (born at pitchfork bifurcations, e.g. near corotation) are none of them.
    if !symmetric {
        return None;
    }
    match (prograde, along, apocentres) {
        // x4: the retrograde family of near-circular orbits (not the plunging retrograde ones).
        (false, _, 2) if ratio < 2.0 => Some(FamilyName::X4),
        (false, _, _) => None,
        (true, _, 4) => Some(FamilyName::FourOne),
        (true, true, 2) => Some(FamilyName::X1),
        (true, false, 2) if stable_fraction >= 0.5 => Some(FamilyName::X2),
        (true, false, 2) => Some(FamilyName::X3),
        _ => None,
    }
}

/// Name a pair of perpendicular arcs that meet at a fold by shape: at a saddle-node the two
/// branches born together are x2 and x3 (Contopoulos & Papayannopoulos 1980), x3 the more
/// elongated, whatever their stability (in a strong bar x2 can be unstable over much of its
/// arc, and the stability rule would call both x3). A run of perpendicular arcs joined at folds
/// that is not a pair keeps the stability rule: which two of three were born together is not
/// known from shape alone.
fn name_fold_pairs_by_shape(arcs: &mut [(Branch, Option<FamilyName>, usize, usize)]) {
    let perpendicular =
        |a: &(Branch, Option<FamilyName>, usize, usize)| matches!(a.1, Some(FamilyName::X2 | FamilyName::X3));
    let at_fold = |a: &(Branch, Option<FamilyName>, usize, usize)| a.0.end.starts_with("fold at");
    let mut i = 0;
    while i < arcs.len() {
        let mut j = i;
        while j + 1 < arcs.len() && perpendicular(&arcs[j]) && perpendicular(&arcs[j + 1]) && at_fold(&arcs[j]) {
            j += 1;
        }
        if j == i + 1 {
            let (ri, rj) = (median_axis_ratio(&arcs[i].0.orbits), median_axis_ratio(&arcs[j].0.orbits));
            let (x2, x3) = if ri <= rj { (i, j) } else { (j, i) };
            arcs[x2].1 = Some(FamilyName::X2);
            arcs[x3].1 = Some(FamilyName::X3);
        }
        i = j + 1;
    }
}

/// Cut a resampled curve into arcs at E_J folds and class changes, and name each arc.
/// Each arc comes with the indices of its first and last orbit in `orbits`.
pub(super) fn label_arcs(
    orbits: Vec<PeriodicOrbit>,
    start: &str,
    end: &str,
) -> Vec<(Branch, Option<FamilyName>, usize, usize)> {
    if orbits.is_empty() {
        return Vec::new();
    }
    // Smooth the class: a class must hold for 3 consecutive orbits to start a new arc.
    let classes: Vec<Class> = orbits.iter().map(class_of).collect();
    let mut cuts: Vec<(usize, String)> = Vec::new();
    let mut cur = classes[0];
    let mut i = 1;
    while i < orbits.len() {
        let fold = i + 1 < orbits.len() && (orbits[i].ej - orbits[i - 1].ej) * (orbits[i + 1].ej - orbits[i].ej) < 0.0;
        if classes[i] != cur && (i..(i + 3).min(orbits.len())).all(|k| classes[k] == classes[i]) {
            cur = classes[i];
            cuts.push((i, "the orbit shape changes".into()));
        } else if fold {
            let kind =
                if orbits[i].ej < orbits[i - 1].ej { "E_J minimum (saddle-node)" } else { "E_J maximum (saddle-node)" };
            cuts.push((i, format!("fold at an {kind}")));
        }
        i += 1;
    }
    let mut out = Vec::new();
    let mut from = 0;
    let mut why_start = start.to_string();
    let bounds: Vec<(usize, String)> =
        cuts.into_iter().chain(std::iter::once((orbits.len() - 1, end.to_string()))).collect();
    for (to, why) in bounds {
        let last = to == orbits.len() - 1 && why == end;
        // A fold point belongs to both arcs.
        let slice: Vec<PeriodicOrbit> = orbits[from..=to].to_vec();
        if slice.len() >= 2 {
            let b = Branch { orbits: slice, start: why_start.clone(), end: why.clone() };
            let name = name_of(majority_class(&b.orbits), b.stable_fraction(), median_axis_ratio(&b.orbits));
            out.push((b, name, from, to));
        }
        from = to;
        why_start = why;
        if last {
            break;
        }
    }
    name_fold_pairs_by_shape(&mut out);
    out
}

fn majority_class(orbits: &[PeriodicOrbit]) -> Class {
    let mut counts: Vec<(Class, usize)> = Vec::new();
    for o in orbits {
        let c = class_of(o);
        match counts.iter_mut().find(|(k, _)| *k == c) {
            Some(e) => e.1 += 1,
            None => counts.push((c, 1)),
        }
    }
    counts.into_iter().max_by_key(|e| e.1).map(|e| e.0).unwrap_or((true, true, true, 2))
}
