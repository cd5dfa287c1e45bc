//! The grid run's CSV log (`log.csv`), with the columns `barflow inflow` reads from an SPH log
//! (`run/log.rs`): a row at the first step that reaches each of the SPH run's largest steps
//! (the run file's output.every / 2^k ≤ dt_max, so the rows fall where an SPH run's would, to
//! within one grid step) and one at every snapshot time.
//!
//! The inflow through the inflow radius (the run file's `inflow_radius`, 1 kpc unless set) is
//! measured on the cells whose centres lie inside it: the scheme is conservative, so what their
//! mass gains between two rows, less what recycling (eq. 5) added to them, crossed the boundary
//! of that region. (The density floor, 1e-8 of the largest initial Σ, is not counted; the gas
//! at 1 kpc in the paper's runs is many orders above it.)

use super::GridSolver;
use crate::config::RunConfig;
use crate::timestep::TimeLine;
use orbits::units::GYR_PER_TIME_UNIT;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The log of one grid run, written as the run goes.
pub struct GridLog {
    file: BufWriter<std::fs::File>,
    path: PathBuf,
    /// Internal time between rows.
    every: f64,
    /// Internal time of the next row.
    next: f64,
    /// Time, mass inside the inflow radius and recycled mass there at the last row.
    last: (f64, f64, f64),
    started: Instant,
}

impl GridLog {
    /// The columns: time, steps since the grid was made, the gas mass on the grid and inside
    /// the inflow radius (M☉), the net inflow through it since the last row and what recycling
    /// added inside it since then (M☉/Gyr), and the wall time (s). The inflow columns are named
    /// as the SPH log's, by the radius ([`crate::run::inflow_columns`]).
    pub fn header(inflow_radius: f64) -> String {
        let [mass_in, mdot_in, recycling] = crate::run::inflow_columns(inflow_radius);
        format!("time_gyr,steps,mass_gas,{mass_in},{mdot_in},{recycling},wall_s")
    }

    /// Start `path` (atomically, replacing any log there) with the header and a row at the
    /// grid's present time.
    pub fn start(path: &Path, grid: &impl GridSolver, config: &RunConfig) -> Result<GridLog, String> {
        let file = crate::run::log::start(path, &Self::header(grid.inflow_radius()), &[])
            .map_err(|e| format!("{}: cannot write the log: {e}", path.display()))?;
        let tl = TimeLine::new(config.output.every, config.dt_max);
        let every = tl.time(tl.dt_max_ticks());
        let mut log = GridLog {
            file: BufWriter::new(file),
            path: path.to_path_buf(),
            every,
            next: 0.0,
            last: (f64::NAN, 0.0, 0.0),
            started: Instant::now(),
        };
        log.row(grid)?;
        Ok(log)
    }

    /// After a step: a row if the grid has reached the next row's time.
    pub fn after_step(&mut self, grid: &impl GridSolver) -> Result<(), String> {
        if grid.time() >= self.next * (1.0 - 1e-12) {
            self.row(grid)?;
        }
        Ok(())
    }

    /// A row at the grid's present time, unless the last row is at it already.
    pub fn row(&mut self, grid: &impl GridSolver) -> Result<(), String> {
        let (t_last, m_last, recycled_last) = self.last;
        if grid.time() == t_last {
            return Ok(());
        }
        let (mass_in, mass_gas) = (grid.mass_inside(grid.inflow_radius()), grid.mass_inside(f64::INFINITY));
        // A flow that has stopped being finite fails at the next step; its row would make the
        // log unreadable, so the log ends at the last finite row.
        if !(mass_in.is_finite() && mass_gas.is_finite()) {
            return Ok(());
        }
        let dt_gyr = (grid.time() - t_last) * GYR_PER_TIME_UNIT;
        // The first row has no interval: no rate, as the SPH log's first row.
        let (mdot, recycling) = if t_last.is_nan() {
            (0.0, 0.0)
        } else {
            let recycled = grid.recycled_inside() - recycled_last;
            ((mass_in - m_last - recycled) / dt_gyr, recycled / dt_gyr)
        };
        let row = format!(
            "{:.9},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.3}",
            grid.time() * GYR_PER_TIME_UNIT,
            grid.steps(),
            mass_gas,
            mass_in,
            mdot,
            recycling,
            self.started.elapsed().as_secs_f64()
        );
        writeln!(self.file, "{row}").map_err(|e| self.io_error(e))?;
        self.last = (grid.time(), mass_in, grid.recycled_inside());
        self.next = ((grid.time() / self.every + 1e-9).floor() + 1.0) * self.every;
        Ok(())
    }

    /// Write out what is buffered (at every snapshot, and before an error stops the run).
    pub fn flush(&mut self) -> Result<(), String> {
        self.file.flush().map_err(|e| self.io_error(e))
    }

    fn io_error(&self, e: std::io::Error) -> String {
        format!("{}: cannot write the log: {e}", self.path.display())
    }
}
