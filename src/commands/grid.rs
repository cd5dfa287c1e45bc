//! `barflow grid RUNFILE --out DIR [--cells N] [--half-width L] [--cfl C] [--set key=value ...]`:
//! the same run with the grid code of `sim::grid` instead of SPH, as an independent check. It
//! writes snapshots that `classify` and the plots read, and prints each one's verdict.

use super::classify::{kpc_or_dash, mode_label};
use super::{load_run, run_folder};
use crate::analysis::report::{analyse, FlowReport, ModelContext};
use crate::error::input_error;
use orbits::units::GYR_PER_TIME_UNIT;
use orbits::Model;
use sim::config::RunConfig;
use sim::external::External;
use sim::grid::Grid;
use sim::snapshot::{snapshot_path, write_snapshot};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Run file (TOML), e.g. data/runs/S-4.toml: model, sound speed, τ_on, bar growth, Σ0,
    /// t_end and output.every are used; the SPH keys (particles, viscosity, time-step factors)
    /// have no meaning here.
    pub runfile: PathBuf,
    /// Output folder for snapshot_NNNN.hdf5.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Cells along each side (16 to 4096).
    #[arg(long, default_value_t = 256)]
    pub cells: usize,
    /// Half-width of the square grid, kpc (0.1 to 1000).
    #[arg(long, default_value_t = 8.0, allow_hyphen_values = true)]
    pub half_width: f64,
    /// CFL number of the time step (1e-3 to 0.5).
    #[arg(long, default_value_t = 0.4, allow_hyphen_values = true)]
    pub cfl: f64,
    /// Override a run-file key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Replace the snapshots already in --out.
    #[arg(long)]
    pub overwrite: bool,
}

/// The smallest half-width, kpc: the time step shrinks with the cells, so a grid of 1e-6 kpc ran
/// for hours and one of 1e-300 stopped at once with "the flow blew up".
pub const MIN_HALF_WIDTH: f64 = 0.1;
/// The smallest CFL number, as the SPH `courant`'s: below it the step collapses (1e-9 stopped at
/// t = 0 with "the flow blew up").
pub const MIN_CFL: f64 = 1e-3;

/// The grid's size and time step.
#[derive(Clone, Copy, Debug)]
pub struct GridOptions {
    pub cells: usize,
    pub half_width: f64,
    pub cfl: f64,
}

impl GridOptions {
    pub fn check(&self) -> anyhow::Result<()> {
        self.check_named("--cells", "--half-width")
    }

    /// [`check`](Self::check) for a command whose options for the cells and the half-width
    /// have other names (`critical --grid`, `--grid-half-width`).
    pub fn check_named(&self, cells: &str, half_width: &str) -> anyhow::Result<()> {
        if !(16..=4096).contains(&self.cells) {
            return Err(input_error(format!("{cells} {}: must be 16 to 4096", self.cells)));
        }
        if !(self.half_width >= MIN_HALF_WIDTH && self.half_width <= 1e3) {
            return Err(input_error(format!(
                "{half_width} {:?}: must be a length in kpc, >= {MIN_HALF_WIDTH} and <= 1000",
                self.half_width
            )));
        }
        if !(self.cfl >= MIN_CFL && self.cfl <= 0.5) {
            return Err(input_error(format!("--cfl {:?}: must be >= {MIN_CFL} and <= 0.5", self.cfl)));
        }
        Ok(())
    }
}

/// Run `config` on the grid into `out` (which must hold no run), writing a snapshot every
/// output.every and calling `each` with it and its report; the last report is returned.
pub fn run_grid(
    config: &RunConfig,
    model: &Model,
    ctx: &ModelContext,
    opts: &GridOptions,
    out: &Path,
    mut each: impl FnMut(&FlowReport),
) -> anyhow::Result<FlowReport> {
    let tau_on = config.tau_on_gyr(model) / GYR_PER_TIME_UNIT;
    let ext = External::new(model, tau_on, config.bar_growth);
    let sigma0 = config.sigma0 * orbits::units::MSUN_PER_PC2;
    let mut grid = Grid::new(ext, opts.cells, opts.half_width, config.sound_speed, sigma0, config.r_inner, opts.cfl);
    if config.recycling.enabled {
        grid = grid.with_recycling(sim::recycling::alpha_internal(config.recycling.alpha), sigma0);
    }
    let n_out = (config.t_end / config.output.every).round() as usize;
    let mut last = None;
    for k in 0..=n_out {
        grid.advance_to(k as f64 * config.output.every / GYR_PER_TIME_UNIT).map_err(|e| anyhow::anyhow!("{e}"))?;
        let snap = grid.snapshot(config, model);
        write_snapshot(&snapshot_path(out, k), &snap).map_err(|e| anyhow::anyhow!("{e}"))?;
        // As `classify` will read the file: with the snapshot's own run file (no partners).
        let r = analyse(&snap, &grid.snapshot_config(config), ctx);
        each(&r);
        last = Some(r);
    }
    Ok(last.expect("at least the snapshot at t = 0"))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let opts = GridOptions { cells: args.cells, half_width: args.half_width, cfl: args.cfl };
    opts.check()?;
    let (config, model) = load_run(&args.runfile, &args.set)?;
    run_folder::prepare(&args.out)?;
    run_folder::replace_or_refuse(&args.out, &run_folder::run_files(&args.out), "a run", args.overwrite)?;
    let started = Instant::now();
    let ctx = ModelContext::new(&model);
    println!(
        "# grid: {0} x {0} cells of {1:.4} kpc over ±{2} kpc, CFL {3}; model {4}, c_s = {5} km/s, t_end = {6} Gyr",
        opts.cells,
        2.0 * opts.half_width / opts.cells as f64,
        opts.half_width,
        opts.cfl,
        model.name,
        config.sound_speed,
        config.t_end
    );
    println!(
        "{:>7}  {:<21} {:>5} {:>5} {:>6} {:>6} {:>6} {:>8}",
        "t [Gyr]", "mode", "x2", "x1", "angle", "offset", "start", "wall [s]"
    );
    run_grid(&config, &model, &ctx, &opts, &args.out, |r| {
        println!(
            "{:>7.3}  {:<21} {:>5.2} {:>5.2} {:>5.0}° {:>6} {:>6} {:>8.1}",
            r.time_gyr,
            mode_label(r),
            r.x2_mass_fraction,
            r.x1_inner_mass_fraction,
            r.inner_disk_orientation_deg,
            kpc_or_dash(r.shock_offset_kpc),
            kpc_or_dash(r.shocks.major_axis_start_kpc),
            started.elapsed().as_secs_f64()
        );
    })?;
    println!("done in {:.1} s; snapshots in {}", started.elapsed().as_secs_f64(), args.out.display());
    Ok(())
}
