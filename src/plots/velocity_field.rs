//! The velocity field on a regular grid in the bar frame (the paper's Figs. 2b and 8b): one
//! arrow per cell where gas covers it, length proportional to speed.

use super::bar_frame;
use super::style::TICK_SIZE;
use crate::analysis::fields::GridField;
use orbits::Model;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Arrows of `field` on `area`; an arrow of one cell length is `v_ref` km/s.
pub fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    field: &GridField,
    model: &Model,
    v_ref: f64,
    caption: &str,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let e = field.extent;
    let err = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{x}");
    let mut chart = bar_frame::chart(area, e, caption)?;
    let cell = 2.0 * e / field.n as f64;
    let scale = cell / v_ref;
    let mut arrows = Vec::new();
    for iy in 0..field.n {
        for ix in 0..field.n {
            let k = iy * field.n + ix;
            if field.coverage[k] < 0.5 {
                continue;
            }
            let (x, y) = (field.axis[ix], field.axis[iy]);
            let v = field.vel[k];
            let (dx, dy) = (v[0] * scale, v[1] * scale);
            let tip = (x + dx, y + dy);
            let [h1, h2] = arrow_head((x, y), tip);
            // An arrow longer than the panel (a small `v_ref`) is cut at its edge, headless, not
            // drawn over the axes and labels.
            let inside = tip.0.abs() <= e && tip.1.abs() <= e;
            let strokes = if inside { vec![((x, y), tip), (h1, tip), (tip, h2)] } else { vec![((x, y), tip)] };
            for (a, b) in strokes {
                if let Some((a, b)) = clip_to_square(a, b, e) {
                    arrows.push(PathElement::new(vec![a, b], BLACK.stroke_width(1)));
                }
            }
        }
    }
    chart.draw_series(arrows).map_err(err)?;
    bar_frame::bar_outline(&mut chart, model)?;
    // The key in the upper right corner (beyond a disc that fills the panel's circle): an arrow
    // one cell long and its speed, v_ref.
    let (y, x1) = (e - 0.06 * e, e - 0.05 * e);
    let x0 = x1 - cell;
    let [h1, h2] = arrow_head((x0, y), (x1, y));
    let key = [((x0, y), (x1, y)), (h1, (x1, y)), ((x1, y), h2)];
    chart.draw_series(key.map(|(a, b)| PathElement::new(vec![a, b], BLACK.stroke_width(1)))).map_err(err)?;
    let text = format!("{} km/s", sim::config::short(v_ref));
    let pos = Pos::new(HPos::Right, VPos::Center);
    bar_frame::haloed_label(&mut chart, &text, (x0, y), (-6, 0), pos, TICK_SIZE, &BLACK)?;
    Ok(())
}

/// An arrow's small head: the ends of two strokes back from `tip` at ±25°, 0.3 of its length.
fn arrow_head(from: (f64, f64), tip: (f64, f64)) -> [(f64, f64); 2] {
    let (dx, dy) = (tip.0 - from.0, tip.1 - from.1);
    let (hl, ang) = (0.3 * dx.hypot(dy), dy.atan2(dx));
    [-0.45, 0.45].map(|t: f64| (tip.0 - hl * (ang + t).cos(), tip.1 - hl * (ang + t).sin()))
}

/// The part of the segment a–b inside the square |x|, |y| ≤ e (Liang–Barsky), or None.
fn clip_to_square(a: (f64, f64), b: (f64, f64), e: f64) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    // Each edge as p t ≤ q along the segment a + t (b − a).
    for (p, q) in [(-dx, a.0 + e), (dx, e - a.0), (-dy, a.1 + e), (dy, e - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    (t0 <= t1).then_some(((a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)))
}

#[cfg(test)]
mod tests {
    use super::clip_to_square;

    #[test]
    fn segments_are_cut_at_the_panel_edge_and_kept_inside_it() {
        // Inside: unchanged. Crossing the right edge: ends on it, along the same line.
        assert_eq!(clip_to_square((0.0, 0.0), (0.5, 0.5), 1.0), Some(((0.0, 0.0), (0.5, 0.5))));
        let ((x0, y0), (x1, y1)) = clip_to_square((0.0, 0.0), (4.0, 2.0), 1.0).unwrap();
        assert_eq!((x0, y0), (0.0, 0.0));
        assert!((x1 - 1.0).abs() < 1e-15 && (y1 - 0.5).abs() < 1e-15, "{x1} {y1}");
        // Through the whole square from corner to corner beyond it: the diagonal.
        let ((x0, y0), (x1, y1)) = clip_to_square((-3.0, -3.0), (3.0, 3.0), 1.0).unwrap();
        assert!(
            (x0 + 1.0).abs() < 1e-15
                && (y0 + 1.0).abs() < 1e-15
                && (x1 - 1.0).abs() < 1e-15
                && (y1 - 1.0).abs() < 1e-15
        );
        // Wholly outside, and parallel to an edge outside it: nothing.
        assert_eq!(clip_to_square((2.0, -3.0), (3.0, 3.0), 1.0), None);
        assert_eq!(clip_to_square((-3.0, 2.0), (3.0, 2.0), 1.0), None);
    }
}
