//! Closed orbits of each family in the bar frame with the bar outline: the paper's Fig. 2c
//! (Model S) and Fig. 8c (Model A), as the `orbits.png` of `barflow families --out`.

use super::orbit_panel;
use super::style::write_png_atomic;
use orbits::{Families, FamilyName};
use plotters::prelude::*;
use std::path::Path;

pub fn draw(f: &Families, out: &Path) -> anyhow::Result<()> {
    let lim = extent(f);
    write_png_atomic(out, (900, 900), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        let caption = format!("Closed orbits in the bar frame, model {}", f.model.name);
        orbit_panel::panel(&root, f, &FamilyName::ALL, lim, &caption)?;
        root.present()?;
        Ok(())
    })
}

/// Half the panel's width, kpc: 1.2 bar lengths (the paper's Figs. 2c and 8c show Model S to 6
/// kpc), widened to hold every orbit drawn, with a twentieth to spare (the x1 orbits of a long
/// bar, and the 4/1 orbits of a slow one, reach out to corotation); with no bar, and so no
/// orbits, 6 of the model's units of length.
fn extent(f: &Families) -> f64 {
    let Some(bar) = f.model.bar.as_ref() else { return 6.0 * orbits::integrate::search_units(&f.model).0 };
    let reach = FamilyName::ALL
        .iter()
        .filter_map(|&n| f.get(n))
        .flat_map(|fam| orbit_panel::drawn_members(fam).0)
        .map(|o| o.max_abs_x.max(o.max_abs_y))
        .fold(0.0, f64::max);
    (1.2 * bar.a).max(1.05 * reach)
}
