//! The square bar-frame axes every map-like panel shares (particles, velocity field, closed
//! orbits), and the bar outline drawn on them.

use super::style::{tick_formatter, BAR_COLOUR, FONT, LABEL_SIZE, TICK_SIZE};
use orbits::Model;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::Pos;

pub type BarChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn err<E: std::error::Error + Send + Sync + 'static>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow::anyhow!("{e}")
}

/// Axes over [−extent, extent]² in kpc with a caption.
pub fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    extent: f64,
    caption: &str,
) -> anyhow::Result<BarChart<'a, DB>>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, LABEL_SIZE))
        .margin(8)
        // Room for half of the right-most x tick label, centred on the axis end.
        .margin_right(24)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-extent..extent, -extent..extent)
        .map_err(err)?;
    let ticks = tick_formatter(-extent..extent);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_label_formatter(&ticks)
        .y_label_formatter(&ticks)
        .x_desc("x [kpc]")
        .y_desc("y [kpc]")
        .label_style((FONT, TICK_SIZE))
        .axis_desc_style((FONT, TICK_SIZE))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// The bar's outline in the plane: the ellipse x²/a² + y²/b² = 1, in [`BAR_COLOUR`] (no
/// family's colour, so it is never taken for an orbit).
pub fn bar_outline<DB: DrawingBackend>(chart: &mut BarChart<DB>, model: &Model) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    if let Some(bar) = &model.bar {
        let outline: Vec<(f64, f64)> = (0..=200)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / 200.0;
                (bar.a * t.cos(), bar.b * t.sin())
            })
            .collect();
        chart.draw_series(LineSeries::new(outline, BAR_COLOUR.stroke_width(2))).map_err(err)?;
    }
    Ok(())
}

/// `text` at the point `at` (kpc) moved by `offset` pixels, its anchor `pos`, in `colour` on a
/// white halo (the text drawn white a pixel or two around it first), so that it reads over
/// particles or arrows.
pub fn haloed_label<DB: DrawingBackend>(
    chart: &mut BarChart<DB>,
    text: &str,
    at: (f64, f64),
    offset: (i32, i32),
    pos: Pos,
    size: u32,
    colour: &'static RGBColor,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let label = |colour: &'static RGBColor, (dx, dy): (i32, i32)| {
        let style = TextStyle::from((FONT, size).into_font()).color(colour).pos(pos);
        EmptyElement::at(at) + Text::new(text.to_string(), (offset.0 + dx, offset.1 + dy), style)
    };
    let halo = (-2..=2).flat_map(|dx| (-2..=2).map(move |dy| (dx, dy))).filter(|&d| d != (0, 0));
    chart.draw_series(halo.map(|d| label(&WHITE, d))).map_err(err)?;
    chart.draw_series([label(colour, (0, 0))]).map_err(err)?;
    Ok(())
}
