//! `barflow inflow RUN [--window 0.3] [--json]`: the mass accretion rate through the run's
//! inflow radius (the paper's R = 1 kpc unless its run file sets `inflow_radius`) over time
//! windows of a run, SPH or grid, from its log (Section 2.4). The rate of a run falls as its
//! inflow settles, so which window is compared with the paper's numbers matters (see the
//! README).

use super::print_json;
use crate::analysis::inflow::{inflow_windows, read_log};
use crate::error::input_error;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// A run's output folder (with log.csv) or the log file itself.
    pub run: PathBuf,
    /// Window length, Gyr.
    #[arg(long, default_value_t = 0.3, allow_negative_numbers = true)]
    pub window: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// More windows than this would print more lines than a log has rows.
const MAX_WINDOWS: f64 = 1e5;

/// Why `given` (a folder or a file) has no log to read, when the reason is not the log's own:
/// a snapshot passed for the run, or a run folder whose log is missing.
fn not_a_log(given: &std::path::Path, log: &std::path::Path) -> Option<String> {
    if given.extension().is_some_and(|e| e == "hdf5") {
        return Some("a snapshot; inflow reads a run's log.csv: pass the run's folder".into());
    }
    if !given.is_dir() || log.exists() {
        return None;
    }
    sim::snapshot::list_snapshots(given).into_iter().next()?;
    Some("no log.csv in this folder (its snapshots are there: was the log removed?)".into())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.window.is_finite() && args.window > 0.0) {
        return Err(input_error(format!("--window {:?}: must be a positive number of Gyr", args.window)));
    }
    let log = if args.run.is_dir() { args.run.join("log.csv") } else { args.run.clone() };
    if let Some(why) = not_a_log(&args.run, &log) {
        return Err(input_error(format!("{}: {why}", args.run.display())));
    }
    let inflow = read_log(&log).map_err(input_error)?;
    let rows = &inflow.rows;
    if rows.len() < 2 {
        return Err(input_error(format!("{}: fewer than two rows, no interval to measure", log.display())));
    }
    let span = rows[rows.len() - 1].t_gyr - rows[0].t_gyr;
    if span / args.window > MAX_WINDOWS {
        return Err(input_error(format!(
            "--window {:?}: {:.2e} windows over the log's {span} Gyr; at most {MAX_WINDOWS:.0e}",
            args.window,
            span / args.window
        )));
    }
    let windows = inflow_windows(&inflow, args.window);
    if args.json {
        return print_json(&windows);
    }
    let r = sim::config::short(inflow.radius_kpc);
    crate::outln!("{}: net inflow through R = {r} kpc", log.display());
    // The last window ends with the log; say so when it is shorter than asked.
    if let Some(w) = windows.last() {
        let length = w.t_to_gyr - w.t_from_gyr;
        if length < args.window * (1.0 - 1e-9) {
            crate::outln!(
                "(the last window is {length:.3} Gyr, shorter than --window {}: the log ends there)",
                sim::config::short(args.window)
            );
        }
    }
    // The mass column is as wide as its label, which names the radius, and a space more.
    let mass_label = format!("M(<{r} kpc) [M☉]");
    let width = 18.max(mass_label.chars().count() + 2);
    crate::outln!("{:>8} {:>8} {:>16} {mass_label:>width$}", "from", "to", "Ṁ [M☉/Gyr]");
    for w in &windows {
        crate::outln!(
            "{:>8.3} {:>8.3} {:>16.3e} {:>width$.3e}",
            w.t_from_gyr,
            w.t_to_gyr,
            w.mdot_msun_per_gyr,
            w.mass_inside_inflow_radius_msun
        );
    }
    Ok(())
}
