//! A panel of closed orbits in the bar frame (the paper's Figs. 2c, 5 lower right, 8c): a few
//! members of each family, evenly spread in E_J, with the bar outline.

use super::style::{FONT, LABEL_SIZE, PALETTE, TICK_SIZE};
use orbits::families::{Families, FamilyName};
use orbits::frame::Frame;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Members drawn per family.
const PER_FAMILY: usize = 6;

pub fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    families: &Families,
    extent: f64,
    caption: &str,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{x}");
    let model = &families.model;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, LABEL_SIZE))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-extent..extent, -extent..extent)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x [kpc]")
        .y_desc("y [kpc]")
        .label_style((FONT, TICK_SIZE))
        .axis_desc_style((FONT, TICK_SIZE))
        .draw()
        .map_err(err)?;
    let frame = Frame::new(model);
    // The families the gas follows (Section 4.1): x1, x2 and the 4/1 family.
    for (k, name) in [FamilyName::X1, FamilyName::X2, FamilyName::FourOne].into_iter().enumerate() {
        let Some(fam) = families.get(name) else { continue };
        let members: Vec<_> = fam.orbits().collect();
        if members.is_empty() {
            continue;
        }
        let color = PALETTE[[0, 4, 5][k]];
        let step = (members.len() / PER_FAMILY).max(1);
        let mut first = true;
        for o in members.iter().step_by(step) {
            let Ok(samples) = o.sample(&frame, 400, 1e-9) else { continue };
            let mut pts: Vec<(f64, f64)> = samples.iter().map(|(_, z)| (z[0], z[1])).collect();
            pts.push(pts[0]);
            let s = chart.draw_series(LineSeries::new(pts, color.stroke_width(1))).map_err(err)?;
            if first {
                s.label(name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
                first = false;
            }
        }
    }
    if let Some(bar) = &model.bar {
        let outline: Vec<(f64, f64)> = (0..=200)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / 200.0;
                (bar.a * t.cos(), bar.b * t.sin())
            })
            .collect();
        chart.draw_series(LineSeries::new(outline, RGBColor(120, 120, 120).stroke_width(1))).map_err(err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font((FONT, TICK_SIZE))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    Ok(())
}
