//! `barflow plot FIGURE ...`: single figures.

use crate::error::{input_error, load_model};
use crate::plots::style::check_output_file;
use std::path::PathBuf;

/// The largest panel half-width, kpc: far beyond any galaxy (the gas discs are 6 kpc), and
/// finite, since plotters hangs laying out ticks on an infinite range.
pub const MAX_EXTENT: f64 = 1e4;

#[derive(clap::Subcommand)]
pub enum PlotCommand {
    /// The paper's Fig. 1: m=0 circular speed, total and components, for one or more models.
    RotationCurve {
        /// Model files (TOML).
        #[arg(required = true)]
        models: Vec<PathBuf>,
        /// Output PNG.
        #[arg(long, default_value = "fig1.png")]
        out: PathBuf,
    },
    /// Particles of a snapshot in the bar frame with the bar outline (as the paper's Fig. 2a).
    Particles {
        /// Snapshot (snapshot_NNNN.hdf5).
        snapshot: PathBuf,
        /// Half-width of the panel, kpc (at most 1e4).
        #[arg(long, default_value_t = 6.0, allow_hyphen_values = true)]
        extent: f64,
        /// Output PNG.
        #[arg(long, default_value = "particles.png")]
        out: PathBuf,
    },
}

pub fn run(cmd: PlotCommand) -> anyhow::Result<()> {
    match cmd {
        PlotCommand::RotationCurve { models, out } => {
            check_output_file("--out", &out)?;
            let ms = models.iter().map(|p| load_model(p)).collect::<anyhow::Result<Vec<_>>>()?;
            crate::plots::rotation_curve::draw(&ms, &out)?;
            eprintln!("wrote {}", out.display());
            Ok(())
        }
        PlotCommand::Particles { snapshot, extent, out } => {
            check_extent(extent)?;
            check_output_file("--out", &out)?;
            let (snap, model, config) = super::classify::load(&snapshot)?;
            let caption = format!("{}  c_s = {} km/s  t = {:.3} Gyr", model.name, config.sound_speed, snap.time_gyr);
            crate::plots::particles::draw(&snap, &model, extent, &caption, &out)?;
            eprintln!("wrote {}", out.display());
            Ok(())
        }
    }
}

/// `--extent` must be a positive, finite half-width: plotters panics on NaN, hangs on inf and
/// draws an empty or mirrored panel for zero or negative values.
fn check_extent(extent: f64) -> anyhow::Result<()> {
    if !(extent > 0.0 && extent <= MAX_EXTENT) {
        return Err(input_error(format!("--extent {extent:?}: must be a half-width in kpc, > 0 and <= {MAX_EXTENT}")));
    }
    Ok(())
}
