//! Particle plots in the bar frame (the paper's Figs. 2a, 5, 6, 7, 8a): one dot per particle
//! (a grid snapshot's cells as squares shaded by Σ), the bar outline as an ellipse, the bar
//! along x. barflow's bar rotates counterclockwise; the
//! paper's rotates clockwise, so its panels are ours mirrored in y.

use super::bar_frame;
use super::style::{write_png_atomic, LABEL_SIZE, PALETTE};
use crate::analysis::slits::Slit;
use orbits::Model;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use sim::snapshot::Snapshot;

/// The colour of a slit drawn on a particle panel: blue, dark enough against the black dots.
const SLIT_COLOUR: RGBColor = PALETTE[5];

/// Draw one particle panel on `area`: particles within |x|, |y| < extent, the bar outline, a
/// caption, and `slits` as labelled lines (the paper's 'Slit 1' and 'Slit 2' of Fig. 2a), each
/// label beside its slit's end.
pub fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    snap: &Snapshot,
    model: &Model,
    extent: f64,
    caption: &str,
    slits: &[(&str, &Slit)],
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let mut chart = bar_frame::chart(area, extent, caption)?;
    let inside = |p: &[f64; 2]| p[0].abs() < extent && p[1].abs() < extent;
    let err = |e| anyhow::anyhow!("{e}");
    if sim::grid::is_grid_snapshot(snap) {
        // A grid's cells are evenly spaced, so their dots would show no density: each cell is
        // a square shaded by its Σ against the run's Σ0 instead.
        let sigma0 = sim::run::model_and_config(snap, &[])?.1.sigma0 * orbits::units::MSUN_PER_PC2;
        chart.draw_series(cell_squares(snap, extent, sigma0)).map_err(err)?;
    } else {
        let pts = snap.pos.iter().filter(|p| inside(p));
        chart.draw_series(pts.map(|p| Pixel::new((p[0], p[1]), BLACK))).map_err(err)?;
    }
    bar_frame::bar_outline(&mut chart, model)?;
    for (label, slit) in slits {
        let (a, b) = (slit.start(), slit.end());
        chart
            .draw_series([PathElement::new([(a[0], a[1]), (b[0], b[1])], SLIT_COLOUR.stroke_width(3))])
            .map_err(err)?;
        // The label above the slit's end; to the end's left in the panel's right part, where it
        // could run past the axis (text is not clipped).
        let (h_pos, x_off) = if b[0] > 0.6 * extent { (HPos::Right, -6) } else { (HPos::Left, 6) };
        let pos = Pos::new(h_pos, VPos::Bottom);
        bar_frame::haloed_label(&mut chart, label, (b[0], b[1]), (x_off, -4), pos, LABEL_SIZE, &SLIT_COLOUR)?;
    }
    Ok(())
}

/// Grey squares for a grid snapshot's cells inside the panel: white at a tenth of the run's
/// Σ0 or less, black at 30 times it or more, evenly in log Σ between (Σ0 itself is 60% grey).
/// A square's side is 1.5 times the cell's (the side of its area, m/Σ), so that the polar
/// mesh's sectors (up to √2 longer than wide) and cells turned against the bar (`--bar-angle`)
/// leave no gaps, and at least two pixels (a pixel is about 2·extent/800 on a panel).
/// Cells whose square reaches into the panel are drawn (the chart clips them at its edge).
fn cell_squares(snap: &Snapshot, extent: f64, sigma0: f64) -> impl Iterator<Item = Rectangle<(f64, f64)>> + '_ {
    let half_pixel = extent / 400.0;
    let half_of = move |i: usize| (0.75 * (snap.mass[i] / snap.density[i]).sqrt()).max(half_pixel);
    let reaches = move |i: usize| snap.pos[i].iter().all(|c| c.abs() < extent + half_of(i));
    (0..snap.pos.len()).filter(move |&i| snap.density[i] > 0.0 && reaches(i)).map(move |i| {
        let [x, y] = snap.pos[i];
        let half = half_of(i);
        let darkness = ((snap.density[i] / sigma0).log10() + 1.0) / 2.5;
        let level = (255.0 * (1.0 - darkness.clamp(0.0, 1.0))).round() as u8;
        Rectangle::new([(x - half, y - half), (x + half, y + half)], RGBColor(level, level, level).filled())
    })
}

/// One particle panel as its own PNG.
pub fn draw(snap: &Snapshot, model: &Model, extent: f64, caption: &str, out: &std::path::Path) -> anyhow::Result<()> {
    write_png_atomic(out, (900, 900), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        panel(&root, snap, model, extent, caption, &[])?;
        root.present()?;
        Ok(())
    })
}
