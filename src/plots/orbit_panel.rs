//! A panel of closed orbits in the bar frame (the paper's Figs. 2c, 5 lower right, 8c): a few
//! members of each family, evenly spread in E_J, with the bar outline.

use super::bar_frame;
use super::style::{draw_legend, family_colour, LEGEND_SAMPLE};
use orbits::families::{Families, FamilyName};
use orbits::frame::Frame;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Members drawn per family.
const PER_FAMILY: usize = 6;

/// The families the gas follows (Section 4.1): x1, x2 and the 4/1 family.
pub const GAS_FAMILIES: [FamilyName; 3] = [FamilyName::X1, FamilyName::X2, FamilyName::FourOne];

/// Draw `which` families of `families` on `area`.
/// The members a panel draws: the stable ones where the family has any (x3 has none: it is
/// drawn whole, labelled so); and whether they are the unstable ones.
pub fn drawn_members(fam: &orbits::Family) -> (Vec<&orbits::PeriodicOrbit>, bool) {
    let stable: Vec<_> = fam.orbits().filter(|o| o.stable).collect();
    if stable.is_empty() {
        (fam.orbits().collect(), true)
    } else {
        (stable, false)
    }
}

pub fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    families: &Families,
    which: &[FamilyName],
    extent: f64,
    caption: &str,
) -> anyhow::Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |x: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{x}");
    let model = &families.model;
    let mut chart = bar_frame::chart(area, extent, caption)?;
    let frame = Frame::new(model);
    let mut drawn_any = false;
    for &name in which {
        let Some(fam) = families.get(name) else { continue };
        let (members, unstable) = drawn_members(fam);
        if members.is_empty() {
            continue;
        }
        drawn_any = true;
        let color = family_colour(name);
        let label = if unstable { format!("{name} (unstable)") } else { name.to_string() };
        let step = (members.len() / PER_FAMILY).max(1);
        let mut first = true;
        for o in members.iter().step_by(step) {
            let Ok(samples) = o.sample(&frame, 400, 1e-9) else { continue };
            let mut pts: Vec<(f64, f64)> = samples.iter().map(|(_, z)| (z[0], z[1])).collect();
            pts.push(pts[0]);
            let s = chart.draw_series(LineSeries::new(pts, color.stroke_width(1))).map_err(err)?;
            if first {
                s.label(label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + LEGEND_SAMPLE, y)], color.stroke_width(2))
                });
                first = false;
            }
        }
    }
    bar_frame::bar_outline(&mut chart, model)?;
    // No family drawn (a model without a bar): no legend, rather than an empty box.
    if drawn_any {
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(err)?;
    }
    Ok(())
}
