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
}

pub fn run(cmd: PlotCommand) -> anyhow::Result<()> {
    match cmd {
        PlotCommand::RotationCurve { models, out } => {
            let ms = models.iter().map(|p| load_model(p)).collect::<anyhow::Result<Vec<_>>>()?;
            crate::plots::rotation_curve::draw(&ms, &out)?;
            eprintln!("wrote {}", out.display());
            Ok(())
        }
    }
}
