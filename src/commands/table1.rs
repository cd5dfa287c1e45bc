//! `barflow table1 [--out DIR]`: all ten runs of the paper's Table 1 in parallel, each
//! classified at its final time, beside the mode the paper reports.

use super::classify::{kpc_or_dash, name_of};
use super::grid_choice::{Loaded, Prepared};
use super::{run_folder, sim_error};
use crate::analysis::report::{analyse, FlowReport, ModelContext};
use crate::error::input_error;
use anyhow::Context;
use orbits::Model;
use rayon::prelude::*;
use serde::Serialize;
use sim::config::RunConfig;
use sim::run::Simulation;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Folder holding the run files S-1.toml … A-3.toml.
    #[arg(long, default_value = "data/runs")]
    pub runs: PathBuf,
    /// Output folder: one sub-folder of snapshots per run, and table1.json; default out/table1,
    /// with the --set overrides appended (out/table1-KEY=VALUE...), so that runs of other
    /// parameters never meet the standard table's.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Override applied to every run, e.g. --set particles=4000 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Only these runs (repeatable), e.g. --only S-2 --only S-5.
    #[arg(long)]
    pub only: Vec<String>,
    /// Classify the final snapshots already in OUT instead of running again.
    #[arg(long)]
    pub reuse: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub grid: super::grid_choice::GridChoice,
    #[command(flatten)]
    pub orbit_match: super::classify::MatchArgs,
}

/// A row's run, finished (or reused, its last snapshot already read), waiting to be classified.
struct Finished {
    run: String,
    paper_mode: String,
    snapshot: PathBuf,
    loaded: Option<Loaded>,
    wall_seconds: f64,
}

/// One row: the paper's parameters and mode, and what barflow measured.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub run: String,
    pub paper_mode: String,
    pub agrees: bool,
    pub wall_seconds: f64,
    pub snapshot: PathBuf,
    /// The grid of `--grid`; None for SPH runs.
    pub grid: Option<super::grid_choice::GridUsed>,
    /// Mass accretion rate through the inflow radius (`report.inflow_radius_kpc`, the paper's
    /// 1 kpc unless set), M☉/Gyr, averaged over the second half of the run from its log (the
    /// single-snapshot estimate in `report` is noisier).
    pub mean_accretion_rate_msun_per_gyr: Option<f64>,
    #[serde(flatten)]
    pub report: FlowReport,
}

/// The paper's rows from data/reference (run name and mode).
pub fn paper_rows() -> Vec<(String, String)> {
    crate::reference::table()["table1"]
        .as_array()
        .expect("reference table1")
        .iter()
        .map(|r| (r["run"].as_str().unwrap().to_string(), r["mode"].as_str().unwrap().to_string()))
        .collect()
}

/// Run `config` to its end in `out`, or with `reuse` take the final snapshot of the same run
/// finished there before; returns that snapshot and the wall time. `label` names the run in
/// errors. A folder holding another run is refused (see `run_folder`).
pub fn run_to_end(
    config: RunConfig,
    model: Model,
    label: &str,
    out: &Path,
    reuse: bool,
) -> anyhow::Result<(PathBuf, f64)> {
    match run_folder::make_ready("--runs", out, &config, &model, reuse)? {
        Some(last) => Ok((last, 0.0)),
        None => {
            crate::errln!("  {label}: no finished run in {}; it runs", out.display());
            let (last, seconds) = run_in(config, model, label, out)?;
            crate::errln!("  {label}: done in {seconds:.0} s");
            Ok((last, seconds))
        }
    }
}

/// Run `config` to its end in `out`, a folder made ready for it.
fn run_in(config: RunConfig, model: Model, label: &str, out: &Path) -> anyhow::Result<(PathBuf, f64)> {
    let t0 = Instant::now();
    let mut sim = Simulation::with_model(config, model).map_err(|e| sim_error(e, label))?;
    let summary = sim.run(out, &mut |_| {}).map_err(|e| sim_error(e, label))?;
    let last = summary.snapshots.last().cloned().ok_or_else(|| anyhow::anyhow!("{label}: no snapshot written"))?;
    Ok((last, t0.elapsed().as_secs_f64()))
}

/// Ṁ at the inflow radius `radius_kpc` (the snapshot's) from the run's log, averaged over the
/// second half of the run; None, said on stderr, when the log cannot be read or is at another
/// radius (the table then shows "-" for it).
pub fn mean_accretion_from_log(run_dir: &Path, radius_kpc: f64) -> Option<f64> {
    let log = crate::analysis::inflow::read_log(&run_dir.join("log.csv"))
        .map_err(|e| crate::errln!("  (no mean accretion rate: {e})"))
        .ok()?;
    if log.radius_kpc != radius_kpc {
        crate::errln!(
            "  (no mean accretion rate: {}'s log is at {} kpc, its snapshot's inflow_radius {} kpc)",
            run_dir.display(),
            sim::config::short(log.radius_kpc),
            sim::config::short(radius_kpc)
        );
        return None;
    }
    let t_end = log.rows.last()?.t_gyr;
    crate::analysis::inflow::mean_inflow(&log, 0.5 * t_end, t_end).map(|w| w.mdot_msun_per_gyr)
}

/// The wall time a finished run took, s, from the log in its folder `dir` (SPH and grid logs
/// alike), so that a reused row reports the run that made it: `wall_s` counts from the start of
/// each process, so a log continued by a restart in place sums its pieces (where it falls back).
fn logged_wall_seconds(dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("log.csv")).ok()?;
    let column = text.lines().next()?.split(',').position(|h| h == "wall_s")?;
    let walls = text.lines().skip(1).filter_map(|l| l.split(',').nth(column)?.trim().parse::<f64>().ok());
    let (mut done, mut last) = (0.0, None::<f64>);
    for w in walls {
        if last.is_some_and(|l| w < l) {
            done += last.unwrap_or(0.0);
        }
        last = Some(w);
    }
    last.map(|l| done + l)
}

/// The table to write to `path` (table1.json): the rows just made, and from the table already
/// there the rows of runs left out (`--only`), in Table 1's order, so that a partial table
/// does not delete the others. An earlier file that cannot be read is replaced.
fn merged_with_earlier(path: &Path, new: serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    let earlier: Vec<Value> = std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
        .and_then(|v| v.as_array().cloned())
        .unwrap_or_default();
    let Value::Array(mut rows) = new else { return new };
    let have = |rows: &[Value], run: &Value| rows.iter().any(|r| r["run"] == *run);
    let missing: Vec<Value> = earlier.iter().filter(|e| !have(&rows, &e["run"])).cloned().collect();
    if !missing.is_empty() {
        // They may be of other parameters (another --set into the same --out): say they stay.
        let names: Vec<&str> = missing.iter().filter_map(|r| r["run"].as_str()).collect();
        crate::errln!(
            "  ({} keeps its rows of {}, not run now; their parameters are those they were run with)",
            path.display(),
            names.join(", ")
        );
    }
    rows.extend(missing);
    let order: Vec<String> = paper_rows().into_iter().map(|(r, _)| r).collect();
    let rank = |r: &Value| r["run"].as_str().and_then(|n| order.iter().position(|o| o == n)).unwrap_or(order.len());
    rows.sort_by_key(rank);
    Value::Array(rows)
}

/// The folder of Table 1's runs with overrides `set` when no --out or --runs names one (on a
/// grid, its `folder_tag` first).
pub fn default_folder(set: &[String], grid: Option<String>) -> PathBuf {
    let named: Vec<String> = grid.into_iter().chain(set.iter().cloned()).collect();
    run_folder::folder_named("out", "table1", &named)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    for note in super::repeated_set_notes(&args.set) {
        crate::errln!("{note}");
    }
    let grid = args.grid.spec()?;
    if let Some(note) = grid.as_ref().and_then(|_| super::grid_unread_set_note(&args.set)) {
        crate::errln!("{note}");
    }
    let orbit_match = args.orbit_match.get()?;
    let out = args.out.clone().unwrap_or_else(|| default_folder(&args.set, args.grid.folder_tag()));
    if out.exists() && !out.is_dir() {
        return Err(input_error(format!("--out {}: is not a folder", out.display())));
    }
    let all = paper_rows();
    if let Some(bad) = args.only.iter().find(|o| !all.iter().any(|(r, _)| r == *o)) {
        let names: Vec<&str> = all.iter().map(|(r, _)| r.as_str()).collect();
        return Err(input_error(format!("--only {bad}: not a Table 1 run (one of {})", names.join(", "))));
    }
    let rows: Vec<(String, String)> =
        all.into_iter().filter(|(r, _)| args.only.is_empty() || args.only.contains(r)).collect();
    // Every run file and model is read before any run starts, so a bad one costs no time.
    let mut loaded_runs = Vec::new();
    for (r, mode) in &rows {
        let f = super::run_file_in("--runs", &args.runs, r)?;
        let (config, model) = super::load_run(&f, &args.set)?;
        if let Some((mesh, spec)) = &grid {
            super::grid::check_inflow_radius(*mesh, spec, config.inflow_radius())
                .map_err(|e| input_error(format!("{}: {e}", f.display())))?;
        } else {
            sim::run::check_neighbour_number(&config)
                .map_err(|e| sim_error(e, &super::runfile_label(&f, &args.set)))?;
        }
        loaded_runs.push((r, mode, f, config, model));
    }
    // Then the folders, under locks held to the end (the table's and each row's, so that no
    // other command reads, clears or writes them meanwhile: two tables into one folder mixed
    // their snapshots, and a `run` into a row's folder wiped the table's run there).
    let _lock = run_folder::lock("--out", &out)?;
    let mut row_locks = Vec::new();
    let (mut runs, mut to_clear) = (Vec::new(), Vec::new());
    for (r, mode, f, config, model) in loaded_runs {
        // One that holds another run (or a run on another grid) stops the table before
        // anything runs or any folder is cleared.
        let dir = out.join(r);
        row_locks.push(run_folder::lock("--out", &dir)?);
        let reused = match super::grid_choice::check_or_reuse("--out", &grid, &config, &model, &dir, args.reuse)? {
            Prepared::Reused(last, loaded) => Some((last, *loaded)),
            Prepared::Run { replace } => {
                if replace {
                    to_clear.push(dir.clone());
                }
                if args.reuse {
                    crate::errln!("  {r}: no finished run to reuse in {}; it runs", dir.display());
                }
                None
            }
        };
        runs.push((r.clone(), mode.clone(), f.display().to_string(), config, model, reused));
    }
    for dir in &to_clear {
        run_folder::clear(dir)?;
    }
    // A grid run reports every snapshot it writes, with its model's orbit families.
    let mut contexts: BTreeMap<String, ModelContext> = BTreeMap::new();
    if grid.is_some() {
        for (_, _, _, _, model, reused) in &runs {
            if reused.is_none() {
                contexts.entry(model.to_toml_string()).or_insert_with(|| ModelContext::with_match(model, orbit_match));
            }
        }
    }
    let t0 = Instant::now();
    let with = args.grid.describe() + &super::with_overrides(&args.set) + &args.orbit_match.describe();
    let how_many = if rows.len() == 1 { "1 run".to_string() } else { format!("{} runs in parallel", rows.len()) };
    crate::errln!("table1: {how_many} into {}{with}", out.display());
    // A reused run's last snapshot, read once above, goes on to be classified.
    let results: Vec<anyhow::Result<Finished>> = runs
        .into_par_iter()
        .map(|(run, paper_mode, label, config, model, reused)| {
            let dir = out.join(&run);
            if let Some((snapshot, loaded)) = reused {
                crate::errln!("  {run}: reused {}", snapshot.display());
                let wall_seconds = snapshot.parent().and_then(logged_wall_seconds).unwrap_or(0.0);
                return Ok(Finished { run, paper_mode, snapshot, loaded: Some(loaded), wall_seconds });
            }
            let (snapshot, wall_seconds) = match &grid {
                None => run_in(config, model, &label, &dir)?,
                Some((mesh, spec)) => {
                    let t = Instant::now();
                    let ctx = &contexts[&model.to_toml_string()];
                    super::grid::run_grid(&config, &model, ctx, (*mesh, spec), &dir, |_| {})
                        .with_context(|| label.clone())?;
                    let last = run_folder::snapshots_in(&dir)?.pop();
                    (last.ok_or_else(|| anyhow::anyhow!("{label}: no snapshot written"))?, t.elapsed().as_secs_f64())
                }
            };
            crate::errln!("  {run}: done in {wall_seconds:.0} s");
            Ok(Finished { run, paper_mode, snapshot, loaded: None, wall_seconds })
        })
        .collect();
    let finished: Vec<_> = results.into_iter().collect::<anyhow::Result<_>>()?;
    // Classify, tracing each model's orbit families once.
    let mut table = Vec::new();
    for Finished { run, paper_mode, snapshot: snap_path, loaded, wall_seconds } in finished {
        let (snap, model, config) = match loaded {
            Some(loaded) => loaded,
            None => super::classify::load(&snap_path)?,
        };
        let key = model.to_toml_string();
        let ctx = contexts.entry(key).or_insert_with(|| ModelContext::with_match(&model, orbit_match));
        let report = analyse(&snap, &config, ctx);
        let mode = name_of(report.mode);
        let mean_accretion_rate_msun_per_gyr =
            snap_path.parent().and_then(|d| mean_accretion_from_log(d, report.inflow_radius_kpc));
        table.push(Row {
            agrees: mode == paper_mode,
            run,
            paper_mode,
            wall_seconds,
            snapshot: snap_path,
            grid: args.grid.used(),
            mean_accretion_rate_msun_per_gyr,
            report,
        });
    }
    run_folder::prepare("--out", &out)?;
    let json = merged_with_earlier(&out.join("table1.json"), serde_json::to_value(&table)?);
    super::write_json_file(&out.join("table1.json"), &json)?;
    if args.json {
        return super::print_json(&table);
    }
    print_table(&table);
    let agree = table.iter().filter(|r| r.agrees).count();
    crate::outln!(
        "\n{agree} of {} runs agree with the paper{with}; {:.0} s wall in all",
        table.len(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

pub fn print_table(table: &[Row]) {
    let rows: Vec<(f64, Option<f64>)> =
        table.iter().map(|r| (r.report.inflow_radius_kpc, r.mean_accretion_rate_msun_per_gyr)).collect();
    let (mdot, cells) = super::classify::inflow_column("Ṁ(", &rows);
    let w = cells.iter().chain([&mdot]).map(|c| c.chars().count()).max().unwrap_or(0).max(10);
    crate::outln!(
        "(c_s in km/s, t in Gyr; {}; {mdot}: mean inflow through the run's inflow radius over its second half, M☉/Gyr)",
        super::classify::COLUMNS
    );
    crate::outln!(
        "{:<5} {:>5} {:>6} {:>4} {:>5}  {:<10} {:<21} {:>5} {:>5} {:>6} {:>6} {:>6} {:>w$}",
        "run",
        "c_s",
        "recyc",
        "ζ",
        "t",
        "paper",
        "barflow",
        "x2",
        "x1",
        "angle",
        "offset",
        "start",
        mdot
    );
    for (r, cell) in table.iter().zip(&cells) {
        let p = &r.report;
        let mode = super::classify::mode_label(p);
        crate::outln!(
            "{:<5} {:>5.1} {:>6} {:>4.1} {:>5.2}  {:<10} {:<21} {:>5.2} {:>5.2} {:>5.0}° {:>6} {:>6} {:>w$}",
            r.run,
            p.sound_speed,
            if p.recycling { "yes" } else { "no" },
            p.zeta,
            p.time_gyr,
            r.paper_mode,
            mode,
            p.x2_mass_fraction,
            p.x1_inner_mass_fraction,
            p.inner_disk_orientation_deg,
            kpc_or_dash(p.shock_offset_kpc),
            kpc_or_dash(p.shocks.major_axis_start_kpc),
            // The log's mean or nothing: the one-snapshot estimate is a different quantity.
            cell
        );
    }
}

#[cfg(test)]
mod tests {
    /// A log continued by a restart in place counts `wall_s` from its own start: the run's time
    /// is the sum of the pieces' last values (3 s, then 1.5 s more), and one piece its last.
    #[test]
    fn a_continued_logs_wall_time_sums_its_pieces() {
        let dir = std::env::temp_dir().join(format!("barflow-table1-wall-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = |walls: &[&str]| {
            let rows: String = walls.iter().enumerate().map(|(k, w)| format!("{k},7,{w}\n")).collect();
            std::fs::write(dir.join("log.csv"), format!("time_gyr,steps,wall_s\n{rows}")).unwrap();
            super::logged_wall_seconds(&dir)
        };
        assert_eq!(log(&["0.0", "1.0", "2.0", "3.0", "0.5", "1.5"]), Some(4.5));
        assert_eq!(log(&["0.0", "1.0", "2.0"]), Some(2.0));
        assert_eq!(log(&[]), None);
        std::fs::remove_dir_all(&dir).ok();
    }
}
