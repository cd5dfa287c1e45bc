//! Fig. 1: circular rotation curves in the equatorial plane from the m=0 force, total and
//! bulge, disc and bar contributions, for each model. A component two models share (the same
//! parameters) is drawn once and labelled so, e.g. "bulge (both)".

use super::style::{
    draw_legend, tick_formatter, write_png_atomic, FONT, LABEL_SIZE, LEGEND_SAMPLE, PALETTE, TICK_SIZE, TITLE_SIZE,
};
use orbits::{Component, Model};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::path::Path;

/// The radius the curves are drawn to, in the largest of the models' units of length (the
/// paper's 12 kpc for S and A; `orbits::integrate::search_units`).
const R_MAX_UNITS: f64 = 12.0;

pub fn draw(models: &[Model], out: &Path) -> anyhow::Result<()> {
    let unit = models.iter().map(|m| orbits::integrate::search_units(m).0).fold(0.0, f64::max);
    let r_max = R_MAX_UNITS * unit;
    let radii: Vec<f64> = (1..=240).map(|i| r_max * i as f64 / 240.0).collect();
    // Headroom above the curves for the legend (upper right), in steps of 50 km/s: 300 for S, A.
    let v_peak = models.iter().flat_map(|m| radii.iter().map(|&r| m.circular_speed(r))).fold(0.0, f64::max);
    let v_max = (1.3 * v_peak / 50.0).ceil().max(1.0) * 50.0;
    let (x_ticks, y_ticks) = (tick_formatter(0.0..r_max), tick_formatter(0.0..v_max));
    write_png_atomic(out, (1000, 720), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        let names: Vec<&str> = models.iter().map(|m| m.name.as_str()).collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("Circular rotation curves (m=0), models {}", names.join(", ")), (FONT, TITLE_SIZE))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..r_max, 0.0..v_max)?;
        chart
            .configure_mesh()
            .x_desc("R [kpc]")
            .y_desc("v_c [km/s]")
            .x_label_formatter(&x_ticks)
            .y_label_formatter(&y_ticks)
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, LABEL_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for (k, m) in models.iter().enumerate() {
            let base = if models.len() > 1 { format!("{}: ", m.name) } else { String::new() };
            let total: Vec<(f64, f64)> = radii.iter().map(|&r| (r, m.circular_speed(r))).collect();
            let color = PALETTE[k % PALETTE.len()];
            let width = 3 - k.min(1) as u32;
            chart.draw_series(LineSeries::new(total, color.stroke_width(width)))?.label(format!("{base}total")).legend(
                move |(x, y)| PathElement::new(vec![(x, y), (x + LEGEND_SAMPLE, y)], color.stroke_width(width)),
            );
            for (j, c) in Component::ALL.into_iter().enumerate() {
                if m.component(c).is_none() {
                    continue;
                }
                // A component an earlier model has too was drawn with it: draw it once.
                if models[..k].iter().any(|o| same_component(o, m, c)) {
                    continue;
                }
                let sharing: Vec<&str> =
                    models.iter().filter(|o| same_component(o, m, c)).map(|o| o.name.as_str()).collect();
                let label = match sharing.len() {
                    _ if models.len() == 1 => c.name().to_string(),
                    1 => format!("{base}{}", c.name()),
                    2 if models.len() == 2 => format!("{} (both)", c.name()),
                    n if n == models.len() => format!("{} (all)", c.name()),
                    _ => format!("{}: {}", sharing.join(", "), c.name()),
                };
                let pts: Vec<(f64, f64)> = radii.iter().map(|&r| (r, m.component_circular_speed(c, r))).collect();
                let cc = PALETTE[(2 + j + 3 * k) % PALETTE.len()];
                let dash = 8 + 4 * j as u32;
                chart.draw_series(DashedLineSeries::new(pts, dash, 5, cc.stroke_width(2)))?.label(label).legend(
                    move |(x, y)| {
                        DashedPathElement::new(vec![(x, y), (x + LEGEND_SAMPLE, y)], dash, 5, cc.stroke_width(2))
                    },
                );
            }
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present()?;
        Ok(())
    })
}

/// Do models `a` and `b` both have component `c`, with the same parameters?
fn same_component(a: &Model, b: &Model, c: Component) -> bool {
    match c {
        Component::Bulge => a.bulge.is_some() && a.bulge == b.bulge,
        Component::Disk => a.disk.is_some() && a.disk == b.disk,
        Component::Bar => a.bar.is_some() && a.bar == b.bar,
    }
}
