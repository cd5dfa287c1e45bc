//! Fig. 1: circular rotation curves in the equatorial plane from the m=0 force, total and
//! bulge, disc and bar contributions, for each model.

use super::style::{write_png_atomic, FONT, LABEL_SIZE, PALETTE, TICK_SIZE, TITLE_SIZE};
use orbits::{Component, Model};
use plotters::prelude::*;
use std::path::Path;

const R_MAX: f64 = 12.0;

pub fn draw(models: &[Model], out: &Path) -> anyhow::Result<()> {
    let radii: Vec<f64> = (1..=240).map(|i| R_MAX * i as f64 / 240.0).collect();
    write_png_atomic(out, (1000, 720), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        let names: Vec<&str> = models.iter().map(|m| m.name.as_str()).collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("Circular rotation curves (m=0), models {}", names.join(", ")), (FONT, TITLE_SIZE))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..R_MAX, 0.0..260.0)?;
        chart
            .configure_mesh()
            .x_desc("R [kpc]")
            .y_desc("v_c [km/s]")
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, LABEL_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for (k, m) in models.iter().enumerate() {
            let base = if models.len() > 1 { format!("{}: ", m.name) } else { String::new() };
            let total: Vec<(f64, f64)> = radii.iter().map(|&r| (r, m.circular_speed(r))).collect();
            let color = PALETTE[k % PALETTE.len()];
            let width = 3 - k.min(1) as u32;
            chart
                .draw_series(LineSeries::new(total, color.stroke_width(width)))?
                .label(format!("{base}total"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(width)));
            for (j, c) in Component::ALL.into_iter().enumerate() {
                if m.component(c).is_none() {
                    continue;
                }
                // The bulge and disc are the same in every model: draw them once.
                if k > 0
                    && c != Component::Bar
                    && models[..k].iter().any(|o| o.component(c).is_some() && same_component(o, m, c))
                {
                    continue;
                }
                let pts: Vec<(f64, f64)> = radii.iter().map(|&r| (r, m.component_circular_speed(c, r))).collect();
                let cc = PALETTE[(2 + j + 3 * k) % PALETTE.len()];
                chart
                    .draw_series(DashedLineSeries::new(pts, 8 + 4 * j as u32, 5, cc.stroke_width(2)))?
                    .label(format!("{base}{}", c.name()))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], cc.stroke_width(2)));
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, TICK_SIZE))
            .position(SeriesLabelPosition::LowerRight)
            .draw()?;
        root.present()?;
        Ok(())
    })
}

fn same_component(a: &Model, b: &Model, c: Component) -> bool {
    match c {
        Component::Bulge => a.bulge == b.bulge,
        Component::Disk => a.disk == b.disk,
        Component::Bar => a.bar == b.bar,
    }
}
