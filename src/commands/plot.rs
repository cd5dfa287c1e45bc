//! `barflow plot FIGURE ...`: single figures.

use crate::error::load_model;
use std::path::PathBuf;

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
        /// Half-width of the panel, kpc.
        #[arg(long, default_value_t = 6.0)]
        extent: f64,
        /// Output PNG.
        #[arg(long, default_value = "particles.png")]
        out: PathBuf,
    },
}

pub fn run(cmd: PlotCommand) -> anyhow::Result<()> {
    match cmd {
        PlotCommand::RotationCurve { models, out } => {
            let ms = models.iter().map(|p| load_model(p)).collect::<anyhow::Result<Vec<_>>>()?;
            crate::plots::rotation_curve::draw(&ms, &out)?;
            eprintln!("wrote {}", out.display());
            Ok(())
        }
        PlotCommand::Particles { snapshot, extent, out } => {
            let (snap, model, config) = super::classify::load(&snapshot)?;
            let caption = format!("{}  c_s = {} km/s  t = {:.3} Gyr", model.name, config.sound_speed, snap.time_gyr);
            crate::plots::particles::draw(&snap, &model, extent, &caption, &out)?;
            eprintln!("wrote {}", out.display());
            Ok(())
        }
    }
}
