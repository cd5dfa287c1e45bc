//! Pseudo-arclength continuation of the solution curves ẏ_c(y₀, u₀) = 0 in the scaled launch
//! plane (y₀/L, u₀/V), stepping over symmetry-breaking branch points, and the resampling of a
//! traced curve evenly in arclength (steps 2 and 3 of the module docs).

use crate::frame::Frame;
use crate::integrate::{integrate, SearchOptions, DEFAULT_TOL};
use crate::periodic::{correct, Constraint, PeriodicOrbit, Solution};

/// A point of a traced curve.
#[derive(Clone, Debug)]
pub(super) struct CurvePoint {
    pub(super) p: [f64; 2],
    pub(super) ej: f64,
    pub(super) grad: [f64; 2],
}

#[derive(Clone, Debug)]
pub(super) struct Curve {
    pub(super) points: Vec<CurvePoint>,
    pub(super) start: String,
    pub(super) end: String,
    /// The curve is a closed loop (its last point repeats the first).
    pub(super) closed: bool,
}

/// A launch point (y₀, u₀) in kpc and km/s from the scaled plane (y₀/L, u₀/V).
pub(super) fn from_plane(p: [f64; 2], opts: &SearchOptions) -> [f64; 2] {
    [p[0] * opts.length, p[1] * opts.speed]
}

/// The scaled plane's point of a launch (y₀, u₀).
pub(super) fn to_plane(y0: f64, u0: f64, opts: &SearchOptions) -> [f64; 2] {
    [y0 / opts.length, u0 / opts.speed]
}

/// Energy of a launch point in scaled coordinates.
fn ej_of(fr: &Frame, p: [f64; 2], opts: &SearchOptions) -> f64 {
    let [y0, u0] = from_plane(p, opts);
    fr.model.jacobi_energy(0.0, y0, u0, 0.0)
}

/// Within this distance of a traced curve in the scaled launch plane (y₀/L, u₀/V), a point is
/// on it: 10 pc or 1 km/s in S.
const ON_CURVE: f64 = 1e-2;

/// Distance from `q` to the segment from `a` to `b`.
fn segment_distance(a: [f64; 2], b: [f64; 2], q: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 { (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0) } else { 0.0 };
    let r = [a[0] + t * d[0] - q[0], a[1] + t * d[1] - q[1]];
    (r[0] * r[0] + r[1] * r[1]).sqrt()
}

/// Is the seed already on this curve (its launch within [`ON_CURVE`] of it)?
pub(super) fn covers(c: &Curve, s: &CurvePoint) -> bool {
    c.points.windows(2).any(|w| segment_distance(w[0].p, w[1].p, s.p) < ON_CURVE)
}

/// Do most probe points of `b` lie on `a`?
pub(super) fn same_curve(a: &Curve, b: &Curve) -> bool {
    let n = b.points.len();
    [n / 4, n / 2, (3 * n) / 4].iter().filter(|&&k| covers(a, &b.points[k])).count() >= 2
}

pub(super) fn arclength(c: &Curve) -> Vec<f64> {
    arclength_along(&c.points.iter().map(|c| c.p).collect::<Vec<_>>())
}

/// Arclength at each point of a polyline, from 0 at its first.
fn arclength_along(p: &[[f64; 2]]) -> Vec<f64> {
    let mut s = vec![0.0];
    for w in p.windows(2) {
        s.push(s[s.len() - 1] + ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt());
    }
    s
}

/// The orbit at arclength `s` along a traced curve: linear predictor between the two
/// bracketing points, corrected on the plane normal to their chord.
pub(super) fn resample_at(fr: &Frame, c: &Curve, s: f64, opts: &SearchOptions) -> Option<PeriodicOrbit> {
    let sl = arclength(c);
    // On a closed curve the arclength may run on past its length.
    let s = if c.closed && s > sl[sl.len() - 1] { s - sl[sl.len() - 1] } else { s };
    let i = sl.partition_point(|&v| v < s).clamp(1, sl.len().max(2) - 1);
    if c.points.len() < 2 {
        let p = c.points.first()?.p;
        let sol = correct(fr, from_plane(p, opts), Constraint::Energy(c.points[0].ej), opts, 20).ok()?;
        return PeriodicOrbit::from_solution(fr, &sol, opts).ok();
    }
    let seg = sl[i] - sl[i - 1];
    let t = if seg > 0.0 { ((s - sl[i - 1]) / seg).clamp(0.0, 1.0) } else { 0.0 };
    on_chord(fr, c.points[i - 1].p, c.points[i].p, t, opts)
}

/// The doubly symmetric orbit on the plane normal to the chord from `a` to `b` (points of a
/// traced curve, in its scaled (y₀, u₀)) through a + t (b − a). Next to a pitchfork the
/// corrector can land on the crossing branch of orbits symmetric about the minor axis only, and
/// it must stay near the chord (no jump to another curve): None then.
pub(super) fn on_chord(fr: &Frame, a: [f64; 2], b: [f64; 2], t: f64, opts: &SearchOptions) -> Option<PeriodicOrbit> {
    let p0 = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    let d = [b[0] - a[0], b[1] - a[1]];
    let nd = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let n = [d[0] / nd.max(1e-300), d[1] / nd.max(1e-300)];
    let sol = correct(fr, from_plane(p0, opts), Constraint::Plane { p0, n }, opts, 20).ok()?;
    let p = to_plane(sol.y0, sol.u0, opts);
    let q = [p[0] - p0[0], p[1] - p0[1]];
    if (q[0] * q[0] + q[1] * q[1]).sqrt() > nd.max(1e-3) {
        return None;
    }
    PeriodicOrbit::from_solution(fr, &sol, opts).ok().filter(|o| o.double_symmetry_defect < SYMMETRY_TOL)
}

/// Follow the solution curve through `seed` both ways.
pub(super) fn continue_curve(
    fr: &Frame,
    seed: &CurvePoint,
    ej_lo: f64,
    ej_hi: f64,
    opts: &SearchOptions,
) -> Option<Curve> {
    let sol = correct(fr, from_plane(seed.p, opts), Constraint::Energy(seed.ej), opts, 20).ok()?;
    let first = point_of(fr, &sol, opts);
    // The coarse trace runs at a looser tolerance; the resampled orbits use the full one.
    let coarse = SearchOptions { tol: opts.tol.max(1e-10), ..*opts };
    let ((fwd, end_f), (bwd, end_b)) = rayon::join(
        || march(fr, &first, 1.0, ej_lo, ej_hi, &coarse),
        || march(fr, &first, -1.0, ej_lo, ej_hi, &coarse),
    );
    // A closed curve (such as the x2/x3 loop) is traced whole by either march: keep one.
    // Start it at its lowest E_J, the saddle-node where such a pair is born, and close it there.
    for (march, end) in [(&fwd, &end_f), (&bwd, &end_b)] {
        if end == CLOSES {
            let mut points = vec![first];
            points.extend(march.iter().cloned());
            let lowest = (0..points.len()).min_by(|&i, &j| points[i].ej.total_cmp(&points[j].ej)).unwrap_or(0);
            points.rotate_left(lowest);
            points.push(points[0].clone());
            let why = "fold at an E_J minimum (saddle-node)";
            return Some(Curve { points, start: why.into(), end: why.into(), closed: true });
        }
    }
    let (fwd, end_f) = cut_where_retraced(&first, fwd, end_f);
    let (bwd, end_b) = cut_where_retraced(&first, bwd, end_b);
    let mut points: Vec<CurvePoint> = bwd.into_iter().rev().collect();
    points.push(first);
    points.extend(fwd);
    Some(Curve { points, start: end_b, end: end_f, closed: false })
}

/// Why a curve ends where it comes back onto its own trace.
const RETRACES: &str = "meets its own trace again (a branch point; beyond it the march retraces the curve)";

/// A march from `first` cut where it comes back onto its own trace ([`first_retraced`]), and
/// why it now ends.
fn cut_where_retraced(first: &CurvePoint, mut march: Vec<CurvePoint>, end: String) -> (Vec<CurvePoint>, String) {
    let plane: Vec<[f64; 2]> = std::iter::once(first.p).chain(march.iter().map(|c| c.p)).collect();
    match first_retraced(&plane) {
        // Point k of the plane is the march's point k − 1: keep those before it.
        Some(k) => {
            march.truncate(k - 1);
            (march, RETRACES.into())
        }
        None => (march, end),
    }
}

/// Within this distance of its earlier trace a march retraces it: the returning points lie on
/// the same orbits, off the earlier trace's chords by their sagitta only (to 1.3e-3 in
/// A-no-ILR), where a crossing at θ stays this near for 2·RETRACE_TOL / sin θ only.
const RETRACE_TOL: f64 = 3e-3;

/// Arclength a march must run on its earlier trace to be retracing it: a crossing at more than
/// 3.4° leaves the trace sooner.
const RETRACE_RUN: f64 = 0.1;

/// The first point of a march (from its start, in the scaled launch plane) from which it runs
/// on an earlier part of itself, each point within [`RETRACE_TOL`] of the trace more than
/// [`RETRACE_RUN`] back along it, for at least [`RETRACE_RUN`] of arclength: where the march,
/// through a branch point, has come back onto the curve it traced and follows it again.
/// A-no-ILR's x1 curve did: out from the centre, round the 4/1 orbits near the 4:1 resonance,
/// and back down the same x1 orbits to the centre, so that every x1 orbit was traced twice. A
/// march that only crosses its trace (Model S's x1–4/1 curve does, within 1e-4, at two points)
/// or runs beside it is not cut. None for a march that never comes back onto itself.
fn first_retraced(p: &[[f64; 2]]) -> Option<usize> {
    let s = arclength_along(p);
    let on_earlier_trace = |k: usize| {
        // Segments i → i+1 ending more than RETRACE_RUN of arclength before point k.
        let earlier = s.partition_point(|&si| si < s[k] - RETRACE_RUN);
        (0..earlier.saturating_sub(1)).any(|i| segment_distance(p[i], p[i + 1], p[k]) < RETRACE_TOL)
    };
    let on: Vec<bool> = (0..p.len()).map(on_earlier_trace).collect();
    (1..p.len()).find(|&k| {
        // The run of points on the trace from k must reach RETRACE_RUN of arclength.
        let end = (k..p.len()).find(|&j| !on[j]).unwrap_or(p.len());
        end > k && s[end - 1] - s[k] >= RETRACE_RUN
    })
}

fn point_of(fr: &Frame, sol: &Solution, opts: &SearchOptions) -> CurvePoint {
    let p = to_plane(sol.y0, sol.u0, opts);
    CurvePoint { p, ej: ej_of(fr, p, opts), grad: sol.grad }
}

fn tangent(g: [f64; 2]) -> [f64; 2] {
    let n = (g[0] * g[0] + g[1] * g[1]).sqrt().max(1e-300);
    [-g[1] / n, g[0] / n]
}

/// Does the step from `a` to `b` pass within half its length `ds` of `start`? A loop's march
/// comes back past its start at some phase of its step; the step's end alone can miss it by up
/// to ds/2 and go round again.
fn passes_start(a: &[f64; 2], b: &[f64; 2], start: &[f64; 2], ds: f64) -> bool {
    segment_distance(*a, *b, *start) < 0.5 * ds
}

/// Is the march's step number `steps`, from `a` to `b` with the tangent `tb` at `b`, its return
/// to `start`? It passes the start ([`passes_start`]) heading the way the march set out
/// (`t_out`, unit vectors): a curve can pass its seed going the other way (A-no-ILR's x1 curve,
/// out to L1 and back to the centre, did) and is no loop. The first steps, still near the
/// start, never are.
fn returns_to_start(
    steps: usize,
    a: &[f64; 2],
    b: &[f64; 2],
    tb: [f64; 2],
    start: &[f64; 2],
    t_out: [f64; 2],
    ds: f64,
) -> bool {
    steps > 4 && passes_start(a, b, start, ds) && tb[0] * t_out[0] + tb[1] * t_out[1] > 0.5
}

/// Why a march ends when it comes back to its start.
const CLOSES: &str = "closes on itself";

/// Orbits whose quarter-period crossing of the x axis misses perpendicularity by more than this
/// (|y|/L + |ẋ|/V in the search's units) are not symmetric about both axes.
pub const SYMMETRY_TOL: f64 = 1e-7;

/// The double-symmetry defect of a converged launch (see [`PeriodicOrbit::double_symmetry_defect`]).
fn symmetry_defect(fr: &Frame, sol: &Solution, opts: &SearchOptions) -> f64 {
    match integrate(fr, &[0.0, sol.y0, sol.u0, 0.0], 0.5 * sol.half.t, opts.tol) {
        Ok((q, _)) => q[1].abs() / opts.length + q[2].abs() / opts.speed,
        Err(_) => f64::INFINITY,
    }
}

/// The stability index of a converged launch (for end-of-branch messages).
fn section_stability(fr: &Frame, sol: &Solution, opts: &SearchOptions) -> f64 {
    let full = SearchOptions { tol: DEFAULT_TOL, ..*opts };
    PeriodicOrbit::from_solution(fr, sol, &full).map(|o| o.stability).unwrap_or(f64::NAN)
}

/// Past a pitchfork the predictor-corrector may converge onto the crossing branch of singly
/// symmetric orbits. Retry with longer steps along the doubly symmetric tangent, on the
/// corrector plane and at the predicted E_J, and keep the first doubly symmetric solution.
fn step_over_branch_point(
    fr: &Frame,
    cur: &CurvePoint,
    t: [f64; 2],
    ds: f64,
    max_dej: f64,
    opts: &SearchOptions,
) -> Option<(CurvePoint, usize)> {
    let tries = [1.0, 2.0, 4.0, 8.0].into_iter().flat_map(|m| [(m, false), (m, true)]);
    tries.into_iter().find_map(|(m, at_energy)| {
        let dsb = ds * m;
        let p0 = [cur.p[0] + dsb * t[0], cur.p[1] + dsb * t[1]];
        // Either on the corrector plane or at the predicted energy, where the doubly symmetric
        // orbit is the solution nearest the prediction.
        let c = if at_energy { Constraint::Energy(ej_of(fr, p0, opts)) } else { Constraint::Plane { p0, n: t } };
        let sol = correct(fr, from_plane(p0, opts), c, opts, 12).ok()?;
        let np = point_of(fr, &sol, opts);
        let ok = matches!(sol.half.apocentres, 2 | 4)
            && (np.ej - cur.ej).abs() <= 2.0 * max_dej
            && symmetry_defect(fr, &sol, opts) < SYMMETRY_TOL;
        ok.then_some((np, sol.iterations))
    })
}

/// Pseudo-arclength steps from `start` in direction `dir` until the curve ends; returns the
/// points (excluding `start`) and why it ended.
fn march(
    fr: &Frame,
    start: &CurvePoint,
    dir: f64,
    ej_lo: f64,
    ej_hi: f64,
    opts: &SearchOptions,
) -> (Vec<CurvePoint>, String) {
    const DS_MAX: f64 = 0.15;
    const DS_MIN: f64 = 1e-5;
    const MAX_POINTS: usize = 600;
    let range = ej_hi - ej_lo;
    let max_dej = range / 50.0;
    let mut out = Vec::new();
    let mut cur = start.clone();
    let t0 = tangent(cur.grad);
    let mut t = [dir * t0[0], dir * t0[1]];
    let mut ds: f64 = 0.02;
    let mut last_err = String::new();
    while out.len() < MAX_POINTS {
        let p0 = [cur.p[0] + ds * t[0], cur.p[1] + ds * t[1]];
        let attempt = correct(fr, from_plane(p0, opts), Constraint::Plane { p0, n: t }, opts, 8);
        let ok = match attempt {
            Ok(sol) if !matches!(sol.half.apocentres, 2 | 4) => {
                return (out, format!("turns into an orbit with {} apocentres per period", sol.half.apocentres));
            }
            Ok(sol) => {
                let np = point_of(fr, &sol, opts);
                let jump = (np.ej - cur.ej).abs();
                if jump > max_dej {
                    last_err = "E_J step too large".into();
                    None
                } else if symmetry_defect(fr, &sol, opts) > SYMMETRY_TOL {
                    // The step landed on a branch of orbits symmetric about the minor axis only:
                    // a symmetry-breaking (pitchfork) bifurcation of the doubly symmetric
                    // family. Step over the branch point along the doubly symmetric tangent.
                    match step_over_branch_point(fr, &cur, t, ds, max_dej, opts) {
                        Some(found) => Some(found),
                        None => {
                            return (
                                out,
                                format!(
                                    "symmetry-breaking bifurcation (k = {:+.3}): only orbits symmetric about the minor axis continue",
                                    section_stability(fr, &sol, opts)
                                ),
                            );
                        }
                    }
                } else {
                    Some((np, sol.iterations))
                }
            }
            Err(e) => {
                last_err = e.to_string();
                None
            }
        };
        match ok {
            None => {
                ds *= 0.5;
                if ds < DS_MIN {
                    return (out, format!("continuation failed: {last_err}"));
                }
            }
            Some((np, iters)) => {
                let mut tn = tangent(np.grad);
                if tn[0] * t[0] + tn[1] * t[1] < 0.0 {
                    tn = [-tn[0], -tn[1]];
                }
                if np.ej > ej_hi {
                    return (out, "reaches E_J(L1)".into());
                }
                // 5e-3 units of length: 5 pc in S.
                if np.p[0] < 5e-3 || np.ej < ej_lo {
                    return (out, "shrinks to the centre".into());
                }
                if returns_to_start(out.len(), &cur.p, &np.p, tn, &start.p, [dir * t0[0], dir * t0[1]], ds) {
                    return (out, CLOSES.into());
                }
                t = tn;
                cur = np.clone();
                out.push(np);
                ds = if iters <= 3 { (ds * 1.5).min(DS_MAX) } else { ds };
            }
        }
    }
    (out, "too many points".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A march that comes back onto its own trace is cut at the first point back on it; one
    /// that bends, loops wide, crosses itself, even at a shallow angle, or turns back beside
    /// itself is not.
    #[test]
    fn a_march_is_cut_where_it_comes_back_onto_its_own_trace() {
        let line = |from: [f64; 2], to: [f64; 2], n: usize| -> Vec<[f64; 2]> {
            (0..n)
                .map(|k| k as f64 / n as f64)
                .map(|t| [from[0] + t * (to[0] - from[0]), from[1] + t * (to[1] - from[1])])
                .collect()
        };
        // Out along y = 0 to x = 1, a small bubble above the line, and back down it: cut at
        // the first point back on the line, where the bubble returns to it.
        let mut p = line([0.0, 0.0], [1.0, 0.0], 50);
        let bubble: Vec<[f64; 2]> = (0..20)
            .map(|k| std::f64::consts::PI * k as f64 / 20.0)
            .map(|a| [0.95 + 0.05 * a.cos(), 0.05 * a.sin()])
            .collect();
        p.extend(&bubble);
        let back_from = p.len();
        p.extend(line([0.9, 0.0], [0.0, 0.0], 45));
        assert_eq!(first_retraced(&p), Some(back_from));
        // The same back down the line 1e-3 off it (the sagitta of a coarse earlier trace): cut.
        let mut near = p[..back_from].to_vec();
        near.extend(line([0.9, 1e-3], [0.0, 1e-3], 45));
        assert_eq!(first_retraced(&near), Some(back_from));
        // Coming back 5e-3 beside the line, a hairpin of two distinct curves: not on it.
        let mut q = line([0.0, 0.0], [1.0, 0.0], 50);
        q.extend(line([1.0, 5e-3], [0.0, 5e-3], 50));
        assert_eq!(first_retraced(&q), None);
        // A quarter circle, and a wide loop that ends near, but not on, its start: no cut.
        let arc: Vec<[f64; 2]> = (0..100).map(|k| 1.57 * k as f64 / 99.0).map(|a| [a.cos(), a.sin()]).collect();
        assert_eq!(first_retraced(&arc), None);
        let wide: Vec<[f64; 2]> = (0..100).map(|k| 6.0 * k as f64 / 99.0).map(|a| [a.cos(), a.sin()]).collect();
        assert_eq!(first_retraced(&wide), None);
        // Densely sampled points along one straight segment are never "earlier" than RETRACE_RUN.
        assert_eq!(first_retraced(&line([0.0, 0.0], [0.05, 0.0], 100)), None);
        // Crossing its own trace at right angles and at 10°, with the steps shortened to 1e-3
        // at the crossing: no cut.
        for deg in [90.0f64, 10.0] {
            let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
            let mut cross = line([-1.0, 0.0], [1.0, 0.0], 100);
            cross.extend([[1.0, 1.0], [-c, 1.0]]);
            // Back through the origin along (c, s)·t from t = 1 to −1, finely within ±0.05.
            cross.extend(line([c, s], [0.05 * c, 0.05 * s], 40));
            cross.extend(line([0.05 * c, 0.05 * s], [-0.05 * c, -0.05 * s], 100));
            cross.extend(line([-0.05 * c, -0.05 * s], [-c, -s], 40));
            assert_eq!(first_retraced(&cross), None, "a crossing at {deg}°");
        }
        // Coming back along it for less than RETRACE_RUN, then leaving: no cut either.
        let mut brief = line([0.0, 0.0], [1.0, 0.0], 100);
        brief.extend([[1.0, 0.3], [0.6, 0.3]]);
        brief.extend(line([0.6, 0.0], [0.52, 0.0], 8));
        brief.extend([[0.5, -0.3], [0.0, -0.3]]);
        assert_eq!(first_retraced(&brief), None);
    }

    /// The march's loop test on curves laid out by hand, marched both ways from a start at the
    /// origin: a loop (a circle through the start) closes when it comes round, in either
    /// direction; a hairpin that comes back through its start the other way does not, in
    /// either direction (the guard is tested on A-no-ILR's x1 curve in a backward march only).
    #[test]
    fn a_march_closes_when_it_comes_round_and_not_when_it_turns_back() {
        let ds = 0.1;
        // The step into the start from a point `ds`·0.6 before it along `along`, crossing it.
        let crossing = |along: [f64; 2]| {
            let a = [-0.6 * ds * along[0], -0.6 * ds * along[1]];
            let b = [0.4 * ds * along[0], 0.4 * ds * along[1]];
            (a, b)
        };
        for dir in [1.0, -1.0] {
            // The march sets out along +x times dir.
            let t_out = [dir, 0.0];
            // Round a loop: back at the start heading the same way.
            let (a, b) = crossing(t_out);
            assert!(returns_to_start(20, &a, &b, t_out, &[0.0; 2], t_out, ds), "dir {dir}: the loop closes");
            // A hairpin: back through the start heading the opposite way.
            let back = [-dir, 0.0];
            let (a, b) = crossing(back);
            assert!(!returns_to_start(20, &a, &b, back, &[0.0; 2], t_out, ds), "dir {dir}: a hairpin is no loop");
            // Across the start at right angles (a curve that crosses itself there): no loop.
            let across = [0.0, 1.0];
            let (a, b) = crossing(across);
            assert!(!returns_to_start(20, &a, &b, across, &[0.0; 2], t_out, ds), "dir {dir}: a crossing");
            // Passing the start a step's length to the side: not back at it.
            let (a, b) = crossing(t_out);
            let side = |p: [f64; 2]| [p[0], p[1] + ds];
            assert!(!returns_to_start(20, &side(a), &side(b), t_out, &[0.0; 2], t_out, ds), "dir {dir}: beside it");
            // The first steps, still at the start, never close.
            assert!(!returns_to_start(4, &a, &b, t_out, &[0.0; 2], t_out, ds), "dir {dir}: too soon");
        }
    }
}
