//! `barflow classify SNAPSHOT [--json]`: off-axis, on-axis or unsettled, with the evidence.
//! The snapshot alone suffices: its /Parameters hold the model and the run parameters.

use super::print_json;
use crate::analysis::report::{analyse, FlowReport, ModelContext};
use crate::error::input_error;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// A snapshot written by `barflow run` (snapshot_NNNN.hdf5).
    pub snapshot: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Read a snapshot and the model and run parameters it carries; errors are input errors.
pub fn load(path: &Path) -> anyhow::Result<(sim::snapshot::Snapshot, orbits::Model, sim::config::RunConfig)> {
    let snap = sim::snapshot::read_snapshot(path).map_err(|e| input_error(e.to_string()))?;
    let (model, config) =
        sim::run::model_and_config(&snap, &[]).map_err(|e| input_error(format!("{}: {e}", path.display())))?;
    Ok((snap, model, config))
}

pub fn classify_file(path: &Path) -> anyhow::Result<FlowReport> {
    let (snap, model, config) = load(path)?;
    Ok(analyse(&snap, &config, &ModelContext::new(&model)))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let rep = classify_file(&args.snapshot)?;
    if args.json {
        return print_json(&rep);
    }
    let mode = serde_json::to_value(rep.mode)?;
    let conf = serde_json::to_value(rep.confidence)?;
    println!(
        "{}: model {}, c_s = {} km/s, t = {:.3} Gyr: {} ({})",
        args.snapshot.display(),
        rep.model,
        rep.sound_speed,
        rep.time_gyr,
        mode.as_str().unwrap_or("?"),
        conf.as_str().unwrap_or("?")
    );
    for r in &rep.reasons {
        println!("  - {r}");
    }
    println!(
        "  accretion through 1 kpc: {:.3e} M☉/Gyr; gas inside 1 kpc: {:.3e} M☉",
        rep.accretion_rate_1kpc, rep.mass_inside_1kpc
    );
    Ok(())
}
