//! One small style shared by every figure: the embedded DejaVu font, sizes and colours.
//! Fonts come from the `dejavu` crate, so no system fonts are needed.

use plotters::style::{register_font, FontStyle, RGBColor};
use std::sync::Once;

/// Register DejaVu Sans as "sans-serif" (once per process). Call before drawing any text.
pub fn init_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
        let _ = register_font("sans-serif", FontStyle::Italic, dejavu::sans::oblique());
        let _ = register_font("sans-serif", FontStyle::Oblique, dejavu::sans::oblique());
    });
}

pub const FONT: &str = "sans-serif";
pub const TITLE_SIZE: u32 = 26;
pub const LABEL_SIZE: u32 = 20;
pub const TICK_SIZE: u32 = 16;

/// A colour-blind-safe palette (Okabe–Ito).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(204, 121, 167),
    RGBColor(120, 120, 120),
];

/// Write a PNG atomically: draw into a hidden `.NAME.tmp.png` beside `path` via `draw`, then
/// rename it over `path`, so a crash never leaves a half-drawn figure.
pub fn write_png_atomic(
    path: &std::path::Path,
    size: (u32, u32),
    draw: impl FnOnce(&std::path::Path, (u32, u32)) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    init_fonts();
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp.png"));
    draw(&tmp, size)?;
    std::fs::rename(&tmp, path)?;
    Ok(())
}
