//! Particle plots in the bar frame (the paper's Figs. 2a, 5, 6, 7, 8a): one dot per particle,
//! the bar outline as an ellipse, the bar along x. barflow's bar rotates counterclockwise; the
//! paper's rotates clockwise, so its panels are ours mirrored in y.

use super::style::{write_png_atomic, FONT, LABEL_SIZE, TICK_SIZE};
use orbits::Model;
use plotters::coord::Shift;
use plotters::prelude::*;
use sim::snapshot::Snapshot;

/// Draw one particle panel on `area`: particles within |x|, |y| < extent, the bar outline, and a
/// caption.
pub fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    snap: &Snapshot,
    model: &Model,
    extent: f64,
    caption: &str,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, LABEL_SIZE))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-extent..extent, -extent..extent)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x [kpc]")
        .y_desc("y [kpc]")
        .label_style((FONT, TICK_SIZE))
        .axis_desc_style((FONT, TICK_SIZE))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let pts = snap.pos.iter().filter(|p| p[0].abs() < extent && p[1].abs() < extent);
    chart.draw_series(pts.map(|p| Pixel::new((p[0], p[1]), BLACK))).map_err(|e| anyhow::anyhow!("{e}"))?;
    if let Some(bar) = &model.bar {
        let outline: Vec<(f64, f64)> = (0..=200)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / 200.0;
                (bar.a * t.cos(), bar.b * t.sin())
            })
            .collect();
        chart
            .draw_series(LineSeries::new(outline, RGBColor(213, 94, 0).stroke_width(2)))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    Ok(())
}

/// One particle panel as its own PNG.
pub fn draw(snap: &Snapshot, model: &Model, extent: f64, caption: &str, out: &std::path::Path) -> anyhow::Result<()> {
    write_png_atomic(out, (900, 900), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        panel(&root, snap, model, extent, caption)?;
        root.present()?;
        Ok(())
    })
}
