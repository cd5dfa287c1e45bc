//! `barflow run RUNFILE --out DIR [--set key=value ...]` and
//! `barflow run --restart SNAPSHOT --out DIR [--set key=value ...]`: the SPH simulation.
//! `barflow run --from-grid SNAPSHOT --out DIR` starts SPH from a grid run's snapshot, the
//! converse of `barflow grid --from-sph`.

use super::{run_folder, sim_error};
use crate::error::input_error;
use sim::config::{short, short_gyr};
use sim::run::{Progress, Simulation};
use sim::snapshot::list_snapshots;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Run file (TOML), e.g. data/runs/S-2.toml.
    #[arg(required_unless_present_any = ["restart", "from_grid"], conflicts_with_all = ["restart", "from_grid"])]
    pub runfile: Option<PathBuf>,
    /// Continue from a snapshot written by `barflow run` (parameters may change with --set).
    #[arg(long, value_name = "SNAPSHOT", conflicts_with = "from_grid")]
    pub restart: Option<PathBuf>,
    /// Start from a snapshot written by `barflow grid`, at its time: equal-mass particles drawn
    /// from its cells inside r_disk, each with its cell's velocity (positions random within the
    /// cell, seeded by ic_seed). The run file is the snapshot's, with particles = 20000 and
    /// point_symmetry = true (the Table 1 runs') unless --set says otherwise.
    #[arg(long, value_name = "SNAPSHOT")]
    pub from_grid: Option<PathBuf>,
    /// Output folder for snapshot_NNNN.hdf5 and log.csv.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Override a run-file key, e.g. --set sound_speed=25 or --set recycling.alpha=3 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Replace the run already in --out (its snapshots and log.csv; for a restart in its own
    /// folder, the snapshots after the restart). Without it such a folder is refused.
    #[arg(long)]
    pub overwrite: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    for note in super::repeated_set_notes(&args.set) {
        crate::errln!("{note}");
    }
    // Where the run starts, said once its folder is locked and ready (a refused one says nothing).
    let mut start_note = None;
    let mut sim = if let Some(path) = &args.from_grid {
        let sim = from_grid(path, &args.set, &args.out)?;
        start_note = Some(format!(
            "# started from the grid snapshot {} at t = {} Gyr",
            path.display(),
            short_gyr(sim.time_gyr())
        ));
        sim
    } else if let Some(snap_path) = &args.restart {
        let snap = sim::snapshot::read_snapshot(snap_path).map_err(|e| input_error(e.to_string()))?;
        let sim = Simulation::from_snapshot(&snap, &args.set)
            .map_err(|e| input_error(format!("{}: {e}", snap_path.display())))?;
        sim::run::require_before_t_end(sim.time_gyr(), sim.t_end_gyr())
            .map_err(|e| input_error(format!("{}: {e}", snap_path.display())))?;
        start_note = Some(format!("# restart from {} at t = {} Gyr", snap_path.display(), short_gyr(sim.time_gyr())));
        sim
    } else {
        let file = args.runfile.as_ref().expect("clap requires RUNFILE or --restart");
        let (config, model) = super::load_run(file, &args.set)?;
        Simulation::with_model(config, model).map_err(|e| sim_error(e, &super::runfile_label(file, &args.set)))?
    };
    // Held until the run ends: no other command reads, clears or writes --out meanwhile.
    let (_lock, stale) = make_room(&args, &sim)?;
    if let Some(note) = start_note {
        crate::outln!("{note}");
    }
    for note in super::start_notes(&sim.config, &sim.model, Some(sim.config.sink_radius)) {
        crate::errln!("{note}");
    }
    // Printed before the old run's files go, so that an unwritable stdout (which ends the
    // process) costs none of them.
    print_parameters(&sim);
    run_folder::remove(&stale)?;
    let terminal = std::io::stderr().is_terminal() && !args.quiet;
    let bar = if terminal {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {percent:>3}% {msg} [{elapsed_precise} eta {eta}]")
                .expect("valid template"),
        );
        Some(b)
    } else {
        None
    };
    let t_start = sim.time_gyr();
    let started = Instant::now();
    let mut last_line = Instant::now();
    let quiet = args.quiet;
    let mut on_progress = |p: &Progress| {
        let frac = ((p.time_gyr - t_start) / (p.t_end_gyr - t_start)).clamp(0.0, 1.0);
        let msg = format!(
            "t = {:.4} Gyr, steps {}, active {}, min dt {:.2e} Gyr, updates {:.3e}",
            p.time_gyr, p.steps, p.active, p.min_dt_gyr, p.updates as f64
        );
        if let Some(b) = &bar {
            b.set_position((frac * 1000.0) as u64);
            b.set_message(msg);
        } else if !quiet && (last_line.elapsed().as_secs_f64() > 10.0 || frac >= 1.0) {
            crate::errln!("[{:6.1} s] {:5.1}% {msg}", started.elapsed().as_secs_f64(), 100.0 * frac);
            last_line = Instant::now();
        }
    };
    let summary = sim.run(&args.out, &mut on_progress);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let summary = summary.map_err(|e| sim_error(e, ""))?;
    crate::outln!(
        "done: t = {:.4} Gyr, {} steps, {:.3e} particle updates ({:.1} neighbours each) in {:.1} s ({:.3e} updates/s); \
         {} snapshot{}, log {}",
        sim.time_gyr(),
        summary.steps,
        summary.updates as f64,
        sim.mean_neighbours(),
        summary.wall_seconds,
        summary.updates as f64 / summary.wall_seconds.max(1e-9),
        summary.snapshots.len(),
        if summary.snapshots.len() == 1 { "" } else { "s" },
        summary.log.display()
    );
    if summary.sink_mass > 0.0 {
        crate::outln!("central sink accreted {:.4e} Msun", summary.sink_mass);
    }
    Ok(())
}

/// A run started from the grid snapshot at `path` (see `Args::from_grid`).
fn from_grid(path: &Path, set: &[String], out: &Path) -> anyhow::Result<Simulation> {
    // Its own folder holds the grid run, which --overwrite would delete.
    if run_folder::holds(out, path) {
        return Err(input_error(format!(
            "--from-grid {}: --out is the folder of the grid run it starts from; give another --out",
            path.display()
        )));
    }
    let snap = sim::snapshot::read_snapshot(path).map_err(|e| input_error(e.to_string()))?;
    Simulation::from_grid_snapshot(&snap, set).map_err(|e| sim_error(e, &format!("--from-grid {}", path.display())))
}

/// Keep one run per folder: refuse an --out that holds another run, unless --overwrite. A
/// restart in its own folder continues there (its log is kept up to the restart time) if no
/// snapshot of the old run lies beyond the restart. Returns the old run's files that are to go
/// (with --overwrite), which the caller removes.
fn make_room(args: &Args, sim: &Simulation) -> anyhow::Result<(run_folder::FolderLock, Vec<PathBuf>)> {
    let out = &args.out;
    let lock = run_folder::lock("--out", out)?;
    let in_place = args.restart.as_ref().is_some_and(|s| run_folder::holds(out, s));
    let number = |p: &Path| {
        let name = p.file_name()?.to_str()?.strip_prefix("snapshot_")?.strip_suffix(".hdf5")?;
        name.parse::<usize>().ok()
    };
    let stale: Vec<PathBuf> = if in_place {
        // Snapshots are numbered by t / output.every: in place, that numbering must not change,
        // or the new run's files would take the old run's names.
        let index = sim.config.output_number(sim.time_gyr());
        // By its real name: a link to a snapshot here is that snapshot; a file here under
        // another name is none of the run's, and its numbering cannot be checked.
        let restart = args.restart.as_deref().and_then(|s| std::fs::canonicalize(s).ok());
        let Some(own) = restart.as_deref().and_then(number) else {
            return Err(input_error(format!(
                "{}: a restart in its own folder starts from one of the folder's snapshots \
                 (snapshot_NNNN.hdf5); restart into another --out",
                args.restart.as_deref().unwrap_or(out).display()
            )));
        };
        if own != index {
            return Err(input_error(format!(
                "{}: a restart in its own folder keeps the folder's snapshot numbering, so output.every cannot \
                 change ({} Gyr now); restart into another --out",
                out.display(),
                sim.config.output.every
            )));
        }
        // Nor the inflow radius its log's columns are named by (with --overwrite too: the
        // folder's earlier snapshots and rows would be at another radius than the new ones).
        let now = sim.config.inflow_radius();
        if let Some(logged) = logged_inflow_radius(&out.join("log.csv")).filter(|&r| r != now) {
            return Err(input_error(format!(
                "{}: a restart in its own folder continues its log, whose inflow columns are at R = {} kpc, so \
                 inflow_radius cannot change ({} kpc now); restart into another --out",
                out.join("log.csv").display(),
                short(logged),
                short(now)
            )));
        }
        list_snapshots(out).into_iter().filter(|p| number(p).is_some_and(|k| k > index)).collect()
    } else {
        run_folder::run_files(out)
    };
    run_folder::check_log_slot(out)?;
    let log = out.join("log.csv");
    // In place the log is continued from the restart time; one without that row would be lost.
    if in_place && log.is_file() && sim.continued_log_rows(&log).is_empty() && !args.overwrite {
        return Err(input_error(format!(
            "{}: has no row at the restart time {} Gyr, so it cannot be continued; pass --overwrite to start a new log",
            log.display(),
            sim.time_gyr()
        )));
    }
    let what = if in_place { "snapshots after the restart" } else { "a run" };
    run_folder::refuse_unless_overwrite(out, &stale, what, args.overwrite)?;
    if in_place && !log.exists() {
        crate::errln!(
            "note: {} is missing; the log starts anew at the restart time, {} Gyr",
            log.display(),
            sim.time_gyr()
        );
    }
    Ok((lock, stale))
}

fn print_parameters(sim: &Simulation) {
    crate::outln!(
        "# parameters in effect (`model` as given where the run began; each snapshot carries the model itself)"
    );
    crate::out!("{}", sim.config.to_toml_string());
    let m = &sim.model;
    crate::outln!(
        "# model {}: pattern speed {} km/s/kpc, bar period {:.4} Gyr",
        m.name,
        m.pattern_speed,
        m.bar_period_gyr()
    );
    let snap_params = sim.snapshot().parameters;
    for (k, v) in snap_params.iter().filter(|(k, _)| k.starts_with("derived.")) {
        crate::outln!("# {k} = {v}");
    }
    // The keys the TOML above leaves out at their defaults, as they are in effect.
    let (c, short) = (&sim.config, sim::config::short);
    let mut defaults = Vec::new();
    if c.r_cut.is_none() {
        defaults.push(format!("r_cut = {} kpc (r_disk)", short(c.r_cut())));
    }
    if c.inflow_radius.is_none() {
        defaults.push(format!("inflow_radius = {} kpc", short(c.inflow_radius())));
    }
    if c.ic_seed == 0 {
        defaults.push("ic_seed = 0".to_string());
    }
    if !defaults.is_empty() {
        crate::outln!("# by default: {}", defaults.join(", "));
    }
    crate::outln!(
        "# integrated particles {} (of {}), N0 = 4 pi zeta^2 = {:.2} neighbours (eq. 12)",
        sim.n_integrated(),
        sim.n_all(),
        sim::hydro::n0(sim.config.zeta)
    );
}

/// The inflow radius a log's first line names (kpc), if it is a regular file (a FIFO would
/// block the open) and a run's log.
fn logged_inflow_radius(log: &Path) -> Option<f64> {
    use std::io::BufRead;
    if !log.is_file() {
        return None;
    }
    let mut first = String::new();
    std::io::BufReader::new(std::fs::File::open(log).ok()?).read_line(&mut first).ok()?;
    let header: Vec<&str> = first.trim_end().split(',').collect();
    crate::analysis::inflow::inflow_columns_of(&header).ok().map(|c| c.radius_kpc)
}
