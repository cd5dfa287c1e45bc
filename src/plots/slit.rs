//! Slits through shocks (the paper's Figs. 3, 4 and 9): (a) Σ_i at the particles (diamonds) and
//! the smoothed Σ along the slit (line), (b) v∥ and (c) v⊥; filled symbols are shocked
//! particles, −h∇·v > c_s.

use super::style::{write_png_atomic, FONT, LABEL_SIZE, TICK_SIZE};
use crate::analysis::slits::SlitProfile;
use plotters::prelude::*;
use std::path::Path;

/// Three stacked panels of one slit profile.
pub fn draw(profile: &SlitProfile, title: &str, out: &Path) -> anyhow::Result<()> {
    let len = profile.slit.length();
    write_png_atomic(out, (800, 1100), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, (FONT, LABEL_SIZE))?;
        let panels = root.split_evenly((3, 1));
        let range = |vals: Vec<f64>| {
            let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() && hi > lo {
                let pad = 0.05 * (hi - lo);
                (lo - pad)..(hi + pad)
            } else {
                -1.0..1.0
            }
        };
        let ps = &profile.particles;
        let series: [(&str, Vec<f64>); 3] = [
            ("Σ [M☉/pc²]", ps.iter().map(|p| p.sigma).chain(profile.smoothed.iter().map(|s| s.1)).collect()),
            ("v∥ [km/s]", ps.iter().map(|p| p.v_par).collect()),
            ("v⊥ [km/s]", ps.iter().map(|p| p.v_perp).collect()),
        ];
        for (k, (label, vals)) in series.iter().enumerate() {
            let mut chart = ChartBuilder::on(&panels[k])
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..len, range(vals.clone()))?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("s [kpc]")
                .y_desc(*label)
                .label_style((FONT, TICK_SIZE))
                .axis_desc_style((FONT, LABEL_SIZE))
                .draw()?;
            let value = |p: &crate::analysis::slits::SlitParticle| match k {
                0 => p.sigma,
                1 => p.v_par,
                _ => p.v_perp,
            };
            chart.draw_series(ps.iter().map(|p| {
                let style = if p.shocked { BLACK.filled() } else { BLACK.stroke_width(1) };
                EmptyElement::at((p.s, value(p))) + Polygon::new(vec![(0, -4), (4, 0), (0, 4), (-4, 0)], style)
            }))?;
            if k == 0 {
                chart.draw_series(LineSeries::new(
                    profile.smoothed.iter().copied(),
                    RGBColor(0, 114, 178).stroke_width(2),
                ))?;
            }
        }
        root.present()?;
        Ok(())
    })
}
