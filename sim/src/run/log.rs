//! The run's CSV log (`log.csv`): one row per largest step with the energies, the angular
//! momentum and the mass that crossed the inflow radius (the run file's `inflow_radius`, 1 kpc
//! unless set) since the last row.

use super::Simulation;
use crate::config::short;
use std::fs::File;
use std::path::Path;

/// The log's inflow columns at `radius_kpc`: the mass inside, the net inflow and (the grid's)
/// the mass recycling added inside, named by the radius, `mass_in_1kpc` at the paper's 1 kpc and
/// `mass_in_0.125kpc` at 0.125 kpc, so a log says its radius and `barflow inflow` reads it.
pub fn inflow_columns(radius_kpc: f64) -> [String; 3] {
    inflow_columns_named(&short(radius_kpc))
}

/// The inflow columns for a radius written `r` (kpc), as a log's header may hold it.
pub fn inflow_columns_named(r: &str) -> [String; 3] {
    [format!("mass_in_{r}kpc"), format!("mdot_in_{r}kpc_msun_per_gyr"), format!("recycling_in_{r}kpc_msun_per_gyr")]
}

impl Simulation {
    /// Log columns at the current (synchronous) time.
    pub fn log_header(&self) -> String {
        let [mass_in, mdot_in, _] = inflow_columns(self.config.inflow_radius());
        format!(
            "time_gyr,steps,updates,active,min_dt_gyr,e_kin,e_pot,e_jacobi,l_z,mass_gas,{mass_in},{mdot_in},\
             h_min,h_max,sink_mass,wall_s"
        )
    }

    /// The rows of an existing log that a restart of this run continues: those up to and
    /// including the present time, if the log has this run's header and a row at exactly that
    /// time (so it is the log of the run being continued); otherwise none, and the restart
    /// starts a new log.
    pub fn continued_log_rows(&self, path: &Path) -> Vec<String> {
        rows_continued(path, self.time_gyr(), &self.log_header())
    }

    /// Start counting crossings of the inflow radius from the current state.
    pub(super) fn reset_log_state(&mut self) {
        let r = self.config.inflow_radius();
        self.inside = self.p.pos.iter().map(|q| q[0].hypot(q[1]) < r).collect();
        self.log_tick = self.tick;
    }

    pub(super) fn log_row(&mut self, wall: f64) -> String {
        let f = self.ext.frame(self.tl.time(self.tick));
        let w = if self.config.point_symmetry { 2.0 } else { 1.0 };
        let (mut ek, mut ep, mut ej, mut lz, mut mg, mut min1) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut hmin, mut hmax) = (f64::INFINITY, 0.0f64);
        let mut crossed = 0.0;
        let r_in = self.config.inflow_radius();
        for i in 0..self.p.len() {
            let m = self.p.mass[i];
            let x = self.p.pos[i];
            let v = self.v_now(i);
            let xb = f.to_bar(x);
            let vb = f.velocity_to_bar(x, v);
            let phi = self.ext.potential_bar(xb, f.ramp);
            ek += 0.5 * m * (v[0] * v[0] + v[1] * v[1]);
            ep += m * phi;
            ej += m
                * (0.5 * (vb[0] * vb[0] + vb[1] * vb[1]) + phi
                    - 0.5 * f.omega_p * f.omega_p * (xb[0] * xb[0] + xb[1] * xb[1]));
            lz += m * (x[0] * v[1] - x[1] * v[0]);
            mg += m;
            let inside = x[0].hypot(x[1]) < r_in;
            if inside {
                min1 += m;
            }
            if inside != self.inside[i] {
                crossed += if inside { m } else { -m };
                self.inside[i] = inside;
            }
            hmin = hmin.min(self.p.h[i]);
            hmax = hmax.max(self.p.h[i]);
        }
        let dt = self.tl.gyr(self.tick - self.log_tick);
        let mdot = if dt > 0.0 { w * crossed / dt } else { 0.0 };
        self.log_tick = self.tick;
        format!(
            "{:.9},{},{},{},{:.4e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.4e},{:.4e},{:.4e},{:.3}",
            self.time_gyr(),
            self.steps,
            self.updates,
            self.last_active,
            self.min_dt_gyr(),
            w * ek,
            w * ep,
            w * ej,
            w * lz,
            w * mg,
            w * min1,
            mdot,
            hmin,
            hmax,
            self.sink_mass,
            wall
        )
    }
}

/// The rows of the log at `path` up to and including `t_gyr`, if it starts with `header` and has
/// a row at exactly `t_gyr`; otherwise none.
fn rows_continued(path: &Path, t_gyr: f64, header: &str) -> Vec<String> {
    let Ok(text) = std::fs::read_to_string(path) else { return Vec::new() };
    let mut lines = text.lines();
    if lines.next() != Some(header) {
        return Vec::new();
    }
    let time = |row: &str| row.split(',').next().and_then(|t| t.parse::<f64>().ok());
    let rows: Vec<String> =
        lines.take_while(|row| time(row).is_some_and(|t| t <= t_gyr + 1e-9)).map(str::to_string).collect();
    match rows.last().and_then(|r| time(r)) {
        Some(t) if (t - t_gyr).abs() <= 1e-9 => rows,
        _ => Vec::new(),
    }
}

/// Start `log.csv` with `header` and the `continued` rows, and open it for appending. The
/// start is atomic (see [`crate::snapshot::write_atomic`]), so a run killed at any moment leaves
/// either the old log or the new one, never the old one cut short.
pub(crate) fn start(path: &Path, header: &str, continued: &[String]) -> std::io::Result<File> {
    let mut text = format!("{header}\n");
    for row in continued {
        text += row;
        text.push('\n');
    }
    crate::snapshot::write_atomic(path, text.as_bytes(), false)
        .map_err(|(op, e)| std::io::Error::new(e.kind(), format!("{op}: {e}")))?;
    std::fs::OpenOptions::new().append(true).open(path)
}
