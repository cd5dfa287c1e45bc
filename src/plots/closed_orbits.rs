//! Closed orbits of each family in the bar frame with the bar outline: the paper's Fig. 2c
//! (Model S) and Fig. 8c (Model A).

use super::style::{write_png_atomic, FONT, LABEL_SIZE, PALETTE, TICK_SIZE, TITLE_SIZE};
use orbits::{Families, Frame};
use plotters::prelude::*;
use std::path::Path;

/// Orbits drawn per family.
const PER_FAMILY: usize = 6;

pub fn draw(f: &Families, out: &Path) -> anyhow::Result<()> {
    let fr = Frame::new(&f.model);
    let lim = f.model.bar.as_ref().map(|b| b.a * 1.2).unwrap_or(6.0);
    write_png_atomic(out, (900, 900), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("Closed orbits in the bar frame, model {}", f.model.name), (FONT, TITLE_SIZE))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(70)
            .build_cartesian_2d(-lim..lim, -lim..lim)?;
        chart
            .configure_mesh()
            .x_desc("x [kpc]")
            .y_desc("y [kpc]")
            .label_style((FONT, TICK_SIZE))
            .axis_desc_style((FONT, LABEL_SIZE))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        if let Some(bar) = &f.model.bar {
            let ell: Vec<(f64, f64)> = (0..=200)
                .map(|i| {
                    let t = 2.0 * std::f64::consts::PI * i as f64 / 200.0;
                    (bar.a * t.cos(), bar.b * t.sin())
                })
                .collect();
            chart
                .draw_series(LineSeries::new(ell, BLACK.stroke_width(2)))?
                .label("bar")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK));
        }
        for (k, fam) in f.families.iter().enumerate() {
            let color = PALETTE[(k + 1) % PALETTE.len()];
            // Stable members evenly spread over the family's E_J range (unstable x3 included).
            let members: Vec<_> = fam.orbits().filter(|o| o.stable || fam.name.as_str() == "x3").collect();
            if members.is_empty() {
                continue;
            }
            let step = (members.len() / PER_FAMILY).max(1);
            let mut first = true;
            for o in members.iter().step_by(step).take(PER_FAMILY) {
                let Ok(s) = o.sample(&fr, 400, 1e-10) else { continue };
                let pts: Vec<(f64, f64)> = s.iter().map(|(_, z)| (z[0], z[1])).collect();
                let series = chart.draw_series(LineSeries::new(pts, color.stroke_width(2)))?;
                if first {
                    series
                        .label(fam.name.as_str())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2)));
                    first = false;
                }
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, TICK_SIZE))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        root.present()?;
        Ok(())
    })
}
