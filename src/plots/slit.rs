//! Slits through shocks (the paper's Figs. 3, 4 and 9): (a) Σ_i at the particles (diamonds) and
//! the smoothed Σ along the slit (line), (b) v∥ and (c) v⊥; filled diamonds are shocked
//! particles, −h∇·v > c_s (the paper's full symbols), open ones the rest. A key under the title
//! says so and where the slit runs: s grows from its start to its end, v∥ > 0 points that way and
//! v⊥ > 0 to its left (the direction rotated by +90°).

use super::style::{tick_formatter, write_png_atomic, FONT, LABEL_SIZE, TICK_SIZE};
use crate::analysis::slits::{SlitParticle, SlitProfile};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Half the width of a diamond marker, pixels.
const R: i32 = 4;

/// The diamond's corners around its centre, closed (the first corner repeated).
fn diamond() -> Vec<(i32, i32)> {
    vec![(0, -R), (R, 0), (0, R), (-R, 0), (0, -R)]
}

/// What a snapshot's points are, as a slit's key and `plot slit` name them: a grid's "cells",
/// else "particles".
pub fn points_of(snap: &sim::snapshot::Snapshot) -> &'static str {
    if sim::grid::is_grid_snapshot(snap) {
        "cells"
    } else {
        "particles"
    }
}

/// Three stacked panels of one slit profile, under a key to the symbols, the slit's width and
/// its directions; `what` the profile's points are ("particles", or a grid's "cells").
pub fn draw(profile: &SlitProfile, what: &str, title: &str, out: &Path) -> anyhow::Result<()> {
    let len = profile.slit.length();
    let x_ticks = tick_formatter(0.0..len);
    write_png_atomic(out, (800, 1150), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, (FONT, LABEL_SIZE))?;
        let (key_area, body) = root.split_vertically(64);
        key(&key_area, profile, what)?;
        let panels = body.split_evenly((3, 1));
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
            ("v∥ [km/s] (+ = along s)", ps.iter().map(|p| p.v_par).collect()),
            ("v⊥ [km/s] (+ = left of s)", ps.iter().map(|p| p.v_perp).collect()),
        ];
        for (k, (label, vals)) in series.iter().enumerate() {
            // The paper's panel letters, in the corner above the y axis's tick labels.
            let letter = format!("({})", ["a", "b", "c"][k]);
            panels[k]
                .draw(&Text::new(letter, (6, 4), (FONT, LABEL_SIZE).into_font()))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            let y_range = range(vals.clone());
            let y_ticks = tick_formatter(y_range.clone());
            let mut chart = ChartBuilder::on(&panels[k])
                .margin(10)
                .margin_right(20)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..len, y_range)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("s [kpc]")
                .y_desc(*label)
                .x_label_formatter(&x_ticks)
                .y_label_formatter(&y_ticks)
                .label_style((FONT, TICK_SIZE))
                .axis_desc_style((FONT, LABEL_SIZE))
                .draw()?;
            let value = |p: &SlitParticle| match k {
                0 => p.sigma,
                1 => p.v_par,
                _ => p.v_perp,
            };
            if k == 0 {
                chart.draw_series(LineSeries::new(profile.smoothed.iter().copied(), SMOOTHED.stroke_width(2)))?;
            }
            // Open diamonds (outline only), then the shocked ones filled on top.
            let at = |p: &SlitParticle| EmptyElement::at((p.s, value(p)));
            let open = ps.iter().filter(|p| !p.shocked);
            chart.draw_series(open.map(|p| at(p) + PathElement::new(diamond(), BLACK.stroke_width(1))))?;
            chart.draw_series(
                ps.iter().filter(|p| p.shocked).map(|p| at(p) + Polygon::new(diamond(), BLACK.filled())),
            )?;
        }
        root.present()?;
        Ok(())
    })
}

/// The colour of the smoothed Σ along the slit.
const SMOOTHED: RGBColor = RGBColor(0, 114, 178);

/// Two lines under the title: the symbols, and where the slit runs with the signs of v∥, v⊥.
fn key<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, profile: &SlitProfile, what: &str) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e}");
    let font: TextStyle = (FONT, TICK_SIZE).into();
    let shocked = profile.particles.iter().filter(|p| p.shocked).count();
    let (a, b) = (profile.slit.start(), profile.slit.end());
    let mut x = 80;
    let y = 20;
    let items: [(Option<bool>, String); 3] = [
        (Some(true), format!("shocked, −h∇·v > c_s ({shocked})")),
        (Some(false), format!("not shocked ({})", profile.particles.len() - shocked)),
        (None, "smoothed Σ along the slit".to_string()),
    ];
    for (symbol, text) in items {
        let (centre, filled) = ((x + R, y), BLACK.filled());
        let drawn = match symbol {
            Some(true) => area.draw(&(EmptyElement::at(centre) + Polygon::new(diamond(), filled))),
            Some(false) => area.draw(&(EmptyElement::at(centre) + PathElement::new(diamond(), BLACK.stroke_width(1)))),
            None => area.draw(&PathElement::new(vec![(x - 6, y), (x + 14, y)], SMOOTHED.stroke_width(2))),
        };
        drawn.map_err(err)?;
        let at = (x + 2 * R + 10, y - 9);
        area.draw(&Text::new(text.clone(), at, font.clone())).map_err(err)?;
        x = at.0 + area.estimate_text_size(&text, &font).map_err(err)?.0 as i32 + 30;
    }
    let where_ = format!(
        "{what} within {}h of the slit from ({:.2}, {:.2}) to ({:.2}, {:.2}) kpc; v∥ > 0 along s, v⊥ > 0 to its left",
        sim::config::short(profile.width_h),
        a[0],
        a[1],
        b[0],
        b[1]
    );
    area.draw(&Text::new(where_, (80, y + 20), font)).map_err(err)?;
    Ok(())
}
