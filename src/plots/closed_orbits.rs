//! Closed orbits of each family in the bar frame with the bar outline: the paper's Fig. 2c
//! (Model S) and Fig. 8c (Model A), as the `orbits.png` of `barflow families --out`.

use super::orbit_panel;
use super::style::write_png_atomic;
use orbits::{Families, FamilyName};
use plotters::prelude::*;
use std::path::Path;

pub fn draw(f: &Families, out: &Path) -> anyhow::Result<()> {
    let lim = f.model.bar.as_ref().map(|b| b.a * 1.2).unwrap_or(6.0);
    write_png_atomic(out, (900, 900), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        let caption = format!("Closed orbits in the bar frame, model {}", f.model.name);
        orbit_panel::panel(&root, f, &FamilyName::ALL, lim, &caption)?;
        root.present()?;
        Ok(())
    })
}
