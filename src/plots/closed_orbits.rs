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
/// bar, and the 4/1 orbits of a slow one, reach out to corotation).
fn extent(f: &Families) -> f64 {
    let bar = f.model.bar.as_ref().map_or(0.0, |b| 1.2 * b.a);
    let reach = FamilyName::ALL
        .iter()
        .filter_map(|&n| f.get(n))
        .flat_map(|fam| fam.orbits())
        .map(|o| o.max_abs_x.max(o.max_abs_y))
        .fold(0.0, f64::max);
    bar.max(1.05 * reach)
}
