//! `barflow nuclear SNAPSHOT|RUN_DIR [--rings 0,0.2,0.5,0.8,1.1,1.5] [--json]`: the nuclear
//! disc's angular-momentum budget (`analysis::nuclear`) for one snapshot, or for every snapshot
//! of a run's folder in time order: whether the gas inside the x2 region keeps its angular
//! momentum or the bar's torque drains it. Reads SPH and grid snapshots alike.

use super::classify::load;
use super::print_json;
use crate::analysis::nuclear::{check_edges, nuclear_budget, NuclearBudget, DEFAULT_EDGES};
use crate::error::input_error;
use sim::config::short;
use sim::external::External;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// A snapshot (snapshot_NNNN.hdf5), or a run's output folder (every snapshot in it).
    pub snapshot: PathBuf,
    /// Ring edges in kpc, increasing; the budget covers the gas inside the last one. Default
    /// 0,0.2,0.5,0.8,1.1,1.5 times the model's unit of length, the power of two nearest its L1
    /// radius over Model S's (1 kpc for Models S and A and any model within a factor √2 of
    /// their size; an eighth of a kpc for S an eighth the size).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub rings: Option<Vec<f64>>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(rings) = &args.rings {
        check_edges(rings).map_err(|e| input_error(format!("--rings: {e}")))?;
    }
    let paths = if args.snapshot.is_dir() {
        super::run_folder::snapshots_in(&args.snapshot)?
    } else {
        vec![args.snapshot.clone()]
    };
    let mut budgets = Vec::with_capacity(paths.len());
    // A grid's cells carry no shot noise: its rings are not flagged for few of them.
    let mut grid = false;
    // The potential once per model and bar growth, as a run's snapshots share them.
    let mut ext: Option<(String, External)> = None;
    let mut order = super::run_folder::OneRun::default();
    for path in &paths {
        let (snap, model, config) = load(path)?;
        order.next(path, &snap)?;
        grid |= sim::grid::is_grid_snapshot(&snap);
        let key = format!("{}{:?}{}", snap.model_toml, config.tau_on_gyr(&model), config.bar_growth.name());
        let ext = super::run_folder::cached(&mut ext, key, || External::for_run(&model, &config));
        let rings = args.rings.clone().unwrap_or_else(|| default_rings(&model));
        budgets.push(nuclear_budget(&snap, ext, &rings));
    }
    if args.json {
        return if args.snapshot.is_dir() { print_json(&budgets) } else { print_json(&budgets[0]) };
    }
    print_table(&args.snapshot, &budgets, !grid);
    Ok(())
}

/// [`DEFAULT_EDGES`] in the model's unit of length (`orbits::integrate::search_units`), so that
/// a galaxy of another size gets its own nuclear rings; 1 kpc, and so the edges as they are,
/// for S, A and A-no-ILR.
pub fn default_rings(model: &orbits::Model) -> Vec<f64> {
    let unit = orbits::integrate::search_units(model).0;
    DEFAULT_EDGES.iter().map(|e| e * unit).collect()
}

/// The budgets as a table; `noisy`: particles, whose few-particle rings are flagged.
fn print_table(source: &std::path::Path, budgets: &[NuclearBudget], noisy: bool) {
    let b0 = &budgets[0];
    crate::outln!(
        "{}: gas inside {} kpc; ⟨L⟩ inertial, kpc km/s; τ/J the bar's torque over the gas's angular momentum, per Gyr",
        source.display(),
        short(b0.radius_kpc)
    );
    crate::outln!("each ring: m=2 amplitude @ position angle from the bar in the sense of rotation (0 along it, 90 across; 0-90 leading)");
    let mut head = format!("{:>7} {:>10} {:>7} {:>7}", "t [Gyr]", "M [M☉]", "⟨L⟩", "τ/J");
    for r in &b0.rings {
        head += &format!("  {:>13}", format!("{}–{}", short(r.r_in_kpc), short(r.r_out_kpc)));
    }
    crate::outln!("{head}");
    let or_dash = |v: Option<f64>, digits: usize| v.map_or("-".to_string(), |x| format!("{x:.digits$}"));
    for b in budgets {
        let mut line = format!(
            "{:>7.3} {:>10.3e} {:>7} {:>7}",
            b.time_gyr,
            b.mass,
            or_dash(b.mean_angular_momentum, 1),
            or_dash(b.torque_rate_per_gyr, 2)
        );
        for r in &b.rings {
            let few = if noisy && r.particles < FEW_PARTICLES { "†" } else { "" };
            let shape = match (r.m2_amplitude, r.m2_phase_deg) {
                // Rounded first, and + 0.0 turns −0 into 0 (it printed "-0°").
                (Some(a), Some(p)) => format!("{a:.2} @ {:.0}°{few}", p.round() + 0.0),
                (Some(a), None) => format!("{a:.2}{few}"),
                _ => "-".to_string(),
            };
            line += &format!("  {shape:>13}");
        }
        crate::outln!("{line}");
    }
    if noisy && budgets.iter().flat_map(|b| &b.rings).any(|r| r.particles > 0 && r.particles < FEW_PARTICLES) {
        crate::outln!(
            "† fewer than {FEW_PARTICLES} particles in the ring: the amplitude is mostly shot noise (about √(2/N) with point-symmetric pairs)"
        );
    }
}

/// Below this many particles a ring's m = 2 amplitude is flagged: √(2/50) = 0.2 of noise.
const FEW_PARTICLES: usize = 50;

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    /// The default rings are the library's edges in the model's unit of length: as they are in
    /// S, an eighth of them in S an eighth the size; the form the help shows parses.
    #[test]
    fn default_rings_follow_the_models_size() {
        let cli = Cli::try_parse_from(["nuclear", "snap.hdf5"]).unwrap();
        assert_eq!(cli.args.rings, None);
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/data/models");
        let s = orbits::Model::from_file(format!("{dir}/S.toml")).unwrap();
        let eighth = orbits::Model::from_file(format!("{dir}/S-eighth.toml")).unwrap();
        assert_eq!(default_rings(&s), DEFAULT_EDGES);
        assert_eq!(default_rings(&eighth), DEFAULT_EDGES.map(|e| e / 8.0));
        let cli = Cli::try_parse_from(["nuclear", "snap.hdf5", "--rings", "0,0.05,0.1"]).unwrap();
        assert_eq!(cli.args.rings.as_deref(), Some(&[0.0, 0.05, 0.1][..]));
        let help = <Cli as clap::CommandFactory>::command().render_long_help().to_string();
        assert!(help.contains("0,0.2,0.5,0.8,1.1,1.5 times the model's unit of length"), "{help}");
    }
}
