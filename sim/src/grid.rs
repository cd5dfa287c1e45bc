//! A second hydrodynamic method for the same problem: the isothermal Euler equations, eq. (4),
//! on a uniform Cartesian grid in the bar frame, as grid codes solve it (Athanassoula 1992 used
//! one for Model A). It exists to tell what in a result is the flow's and what is SPH's.
//!
//! **Scheme.** Finite volumes, second order in space and time: piecewise-linear primitive
//! variables (Σ, u, v) with the monotonized-central limiter, an HLL flux for the mass and the normal momentum, the
//! transverse momentum carried upwind with the HLL mass flux (so a shear layer is not smeared as
//! plain HLL smears it), and two-stage SSP Runge–Kutta (Heun) steps at CFL number `cfl` on
//! max(|u| + c_s, |v| + c_s). The sources of the rotating frame are added in both stages:
//! −∇Φ + Ω_p² r − 2 Ω_p ẑ × v.
//!
//! **Recycling**, eq. (5), dΣ/dt = α (Σ0² − Σ²) with the velocity kept (as eq. 18 keeps the
//! particles' velocities), when the run file turns it on: split from the hydro step (Strang:
//! half a step of the source, the Runge–Kutta step, half a step of the source), each half step
//! the exact solution of eq. (5) in every cell, Σ → Σ0 (Σ + Σ0 τ)/(Σ0 + Σ τ) with
//! τ = tanh(α Σ0 dt/2). It is positive and stable however dense the cell, so the grid needs no
//! counterpart of the particles' mass floor.
//!
//! **Set-up**, as the SPH runs (Section 2.2): Σ0 everywhere on the grid (the paper's r_cut,
//! beyond which pressure gradients vanish, is the whole grid here), on circular orbits of the
//! potential at t = 0, the bar's non-axisymmetric part (or the whole bar) grown by the same
//! ramp A(t) as [`External`]. Two ghost layers on each side hold the initial state, so gas
//! flows in and out of the box as the undisturbed disc would.
//!
//! Units are the simulator's: kpc, km/s, M☉/kpc², time in kpc/(km/s).

use crate::config::RunConfig;
use crate::external::External;
use crate::recycling;
use crate::run::{model_and_config, SimError};
use crate::snapshot::{ParamValue, Snapshot};
use orbits::units::{GYR_PER_TIME_UNIT, MSUN_PER_PC2};
use orbits::Model;
use rayon::prelude::*;

const GHOSTS: usize = 2;
/// The smallest half-width, kpc: the time step shrinks with the cells, so a grid of 1e-6 kpc ran
/// for hours and one of 1e-300 stopped at once with "the flow blew up".
pub const MIN_HALF_WIDTH: f64 = 0.1;
/// The smallest CFL number, as the SPH `courant`'s: below it the step collapses (1e-9 stopped at
/// t = 0 with "the flow blew up").
pub const MIN_CFL: f64 = 1e-3;
/// Σ/Σ0 inside r_inner at the start.
pub const INNER_FLOOR: f64 = 1e-4;

/// The grid's state and the fixed parts of the force.
pub struct Grid {
    /// Cells per side (without ghosts).
    pub n: usize,
    /// Half-width of the square box, kpc; cell k spans −L + k dx … −L + (k + 1) dx.
    pub half_width: f64,
    pub dx: f64,
    pub cs: f64,
    pub omega_p: f64,
    pub cfl: f64,
    /// Internal time.
    pub t: f64,
    /// Conserved variables (Σ, Σu, Σv) per padded cell, row-major with (n + 4)² cells.
    u: Vec<[f64; 3]>,
    /// The initial state, which the ghost cells keep.
    u0: Vec<[f64; 3]>,
    /// −∇Φ at ramp 0 and its change at ramp 1, per padded cell (the force is linear in A(t)).
    a_fixed: Vec<[f64; 2]>,
    a_ramped: Vec<[f64; 2]>,
    ext: External,
    /// 1e-8 of the largest initial Σ: no cell goes below it.
    sigma_floor: f64,
    /// Eq. (5)'s α (M☉⁻¹ kpc² per internal time) and Σ0 (M☉/kpc²), when recycling is on.
    recycling: Option<(f64, f64)>,
}

/// One cell of the grid, in the bar frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    pub pos: [f64; 2],
    /// Σ, M☉/kpc².
    pub sigma: f64,
    /// Bar-frame velocity, km/s.
    pub vel: [f64; 2],
}

/// Centre of padded cell index k (ghosts included) along either axis, kpc.
fn cell_centre(k: usize, half_width: f64, dx: f64) -> f64 {
    -half_width + (k as f64 - GHOSTS as f64 + 0.5) * dx
}

/// The monotonized-central slope limiter (van Leer 1977): the central difference, bounded by
/// twice each one-sided difference, zero at extrema.
fn mc_slope(a: f64, b: f64) -> f64 {
    if a * b <= 0.0 {
        0.0
    } else {
        let m = (2.0 * a.abs()).min(2.0 * b.abs()).min(0.5 * (a + b).abs());
        m.copysign(a)
    }
}

/// Primitive (Σ, normal velocity, transverse velocity) of a conserved state, for a sweep along
/// axis `d` (0: x, 1: y).
#[inline]
fn primitive(q: [f64; 3], d: usize) -> [f64; 3] {
    let s = q[0];
    [s, q[1 + d] / s, q[2 - d] / s]
}

/// The flux through an interface normal to axis `d` between left and right primitive states
/// (Σ, u_n, u_t): HLL for Σ and Σu_n, Σu_t carried upwind with the mass flux. Returned in the
/// order (Σ, Σu_n, Σu_t).
#[inline]
fn interface_flux(l: [f64; 3], r: [f64; 3], c: f64) -> [f64; 3] {
    let c2 = c * c;
    let fl = [l[0] * l[1], l[0] * (l[1] * l[1] + c2)];
    let fr = [r[0] * r[1], r[0] * (r[1] * r[1] + c2)];
    let sl = (l[1] - c).min(r[1] - c);
    let sr = (l[1] + c).max(r[1] + c);
    let (mass, mom) = if sl >= 0.0 {
        (fl[0], fl[1])
    } else if sr <= 0.0 {
        (fr[0], fr[1])
    } else {
        let k = 1.0 / (sr - sl);
        let ul = [l[0], l[0] * l[1]];
        let ur = [r[0], r[0] * r[1]];
        (
            (sr * fl[0] - sl * fr[0] + sl * sr * (ur[0] - ul[0])) * k,
            (sr * fl[1] - sl * fr[1] + sl * sr * (ur[1] - ul[1])) * k,
        )
    };
    let ut = if mass >= 0.0 { l[2] } else { r[2] };
    [mass, mom, mass * ut]
}

/// [`Grid::snapshot_config`] for an n × n grid.
pub fn snapshot_config(config: &RunConfig, n: usize) -> RunConfig {
    let mut c = config.clone();
    c.particles = n * n;
    c.point_symmetry = false;
    c
}

/// The grid a run file asks for at t = 0: its disc on `n` × `n` cells over ±`half_width` kpc,
/// the model's bar grown as the run file says, and its recycling if it has any.
pub fn for_run(config: &RunConfig, model: &Model, n: usize, half_width: f64, cfl: f64) -> Grid {
    let tau_on = config.tau_on_gyr(model) / GYR_PER_TIME_UNIT;
    let ext = External::new(model, tau_on, config.bar_growth);
    let sigma0 = config.sigma0 * MSUN_PER_PC2;
    let grid = Grid::new(ext, n, half_width, config.sound_speed, sigma0, config.r_inner, cfl);
    if config.recycling.enabled {
        grid.with_recycling(recycling::alpha_internal(config.recycling.alpha), sigma0)
    } else {
        grid
    }
}

/// A grid run continued from one of its snapshots, with `--set` overrides of the run file it
/// carries (e.g. `sound_speed=10`, `recycling.alpha=3`, `t_end=1.3`): the grid's size and CFL
/// number are the snapshot's, the ghost cells hold the run's initial disc again, and the
/// interior cells the snapshot's Σ and velocity (the momentum Σv is rebuilt from them, so the
/// continuation equals the uninterrupted run to rounding, not bit for bit). The keys that made
/// the initial disc, and `bar_growth`, which sets the ghosts' orbits, cannot change.
pub fn restart(snap: &Snapshot, overrides: &[String]) -> Result<(Grid, RunConfig, Model), SimError> {
    let bad = |m: String| SimError::Input(m);
    let param = |key: &str| snap.parameters.iter().find(|(k, _)| k == key).map(|(_, v)| v);
    match param("solver") {
        Some(ParamValue::Str(s)) if s == "grid" => {}
        _ => return Err(bad("not a grid snapshot (no /Parameters solver = \"grid\"); restart SPH snapshots with `barflow run --restart`".into())),
    }
    let n = match param("grid.cells") {
        Some(ParamValue::Int(n)) if (16..=4096).contains(n) => *n as usize,
        v => return Err(bad(format!("/Parameters grid.cells = {v:?}: must be a whole number 16 to 4096"))),
    };
    let float = |key: &str, lo: f64, hi: f64| match param(key) {
        Some(ParamValue::Float(x)) if (lo..=hi).contains(x) => Ok(*x),
        v => Err(bad(format!("/Parameters {key} = {v:?}: must be a number in [{lo}, {hi}]"))),
    };
    let (half_width, cfl) = (float("grid.half_width_kpc", MIN_HALF_WIDTH, 1e3)?, float("grid.cfl", MIN_CFL, 0.5)?);
    let (model, config) = model_and_config(snap, overrides)?;
    let (_, old) = model_and_config(snap, &[])?;
    crate::run::restart::check_fixed_keys(&old, &config)?;
    crate::run::restart::check_time_and_growth(snap.time_gyr, &old, &config, &model)?;
    // The edge cells keep the start's orbits, which bar_growth sets, after the growth too.
    if config.bar_growth != old.bar_growth {
        return Err(bad(format!(
            "bar_growth cannot change on a grid restart (the snapshot's value is {}; the edge cells keep its orbits)",
            old.bar_growth.name()
        )));
    }
    if snap.pos.len() != n * n {
        return Err(bad(format!("snapshot has {} cells, not grid.cells² = {}", snap.pos.len(), n * n)));
    }
    let mut grid = for_run(&config, &model, n, half_width, cfl);
    let np = grid.np();
    for (k, ((p, v), &sigma)) in snap.pos.iter().zip(&snap.vel).zip(&snap.density).enumerate() {
        let (ix, iy) = (k % n + GHOSTS, k / n + GHOSTS);
        let centre = [cell_centre(ix, half_width, grid.dx), cell_centre(iy, half_width, grid.dx)];
        if (p[0] - centre[0]).abs() > 1e-9 * half_width || (p[1] - centre[1]).abs() > 1e-9 * half_width {
            return Err(bad(format!("snapshot row {k} at {p:?} is not the centre {centre:?} of grid cell {k}")));
        }
        if !(sigma.is_finite() && sigma > 0.0 && v[0].is_finite() && v[1].is_finite()) {
            return Err(bad(format!("snapshot row {k}: Σ = {sigma}, v = {v:?}; must be finite, Σ > 0")));
        }
        grid.u[iy * np + ix] = [sigma, sigma * v[0], sigma * v[1]];
    }
    grid.t = snap.time_gyr / GYR_PER_TIME_UNIT;
    Ok((grid, config, model))
}

impl Grid {
    /// A disc of uniform Σ0 (M☉/kpc²) on circular orbits of the potential at t = 0, on n × n
    /// cells over [−half_width, half_width]². Inside `r_inner` (the run file's key) Σ is
    /// `INNER_FLOOR` Σ0 instead: a grid cannot hold a vacuum, and gas that thin carries no weight.
    pub fn new(ext: External, n: usize, half_width: f64, cs: f64, sigma0: f64, r_inner: f64, cfl: f64) -> Self {
        let omega_p = ext.omega_p;
        Self::with_initial(ext, n, half_width, cs, cfl, |x, a0| {
            // Circular in the potential of t = 0, where the ramp is 0: v_c² = −R a·R̂.
            let r = x[0].hypot(x[1]);
            let sigma = if r < r_inner { INNER_FLOOR * sigma0 } else { sigma0 };
            if r == 0.0 {
                return (sigma, [0.0; 2]);
            }
            let vc = (-(a0[0] * x[0] + a0[1] * x[1])).max(0.0).sqrt();
            let vphi = vc - omega_p * r;
            (sigma, [-vphi * x[1] / r, vphi * x[0] / r])
        })
    }

    /// Any initial state: `init(x, a)` gives Σ and the bar-frame velocity at cell centre x, where
    /// the force at t = 0 is a.
    pub fn with_initial(
        ext: External,
        n: usize,
        half_width: f64,
        cs: f64,
        cfl: f64,
        init: impl Fn([f64; 2], [f64; 2]) -> (f64, [f64; 2]) + Sync,
    ) -> Self {
        let np = n + 2 * GHOSTS;
        let dx = 2.0 * half_width / n as f64;
        let centre = |k: usize| cell_centre(k, half_width, dx);
        let mut a_fixed = vec![[0.0; 2]; np * np];
        let mut a_ramped = vec![[0.0; 2]; np * np];
        let mut u0 = vec![[0.0; 3]; np * np];
        a_fixed.par_iter_mut().zip(a_ramped.par_iter_mut()).zip(u0.par_iter_mut()).enumerate().for_each(
            |(k, ((af, ar), q))| {
                let x = [centre(k % np), centre(k / np)];
                let (a0, a1) = (ext.accel_bar(x, 0.0), ext.accel_bar(x, 1.0));
                *af = a0;
                *ar = [a1[0] - a0[0], a1[1] - a0[1]];
                let (sigma, v) = init(x, a0);
                *q = [sigma, sigma * v[0], sigma * v[1]];
            },
        );
        let omega_p = ext.omega_p;
        let sigma_floor = 1e-8 * u0.iter().map(|q| q[0]).fold(0.0, f64::max);
        Grid {
            n,
            half_width,
            dx,
            cs,
            omega_p,
            cfl,
            t: 0.0,
            u: u0.clone(),
            u0,
            a_fixed,
            a_ramped,
            ext,
            sigma_floor,
            recycling: None,
        }
    }

    /// Turn on the recycling of eq. (5) with α in M☉⁻¹ kpc² per internal time unit (see
    /// `recycling::alpha_internal`) towards Σ0 in M☉/kpc².
    pub fn with_recycling(mut self, alpha: f64, sigma0: f64) -> Self {
        self.recycling = Some((alpha, sigma0));
        self
    }

    /// Advance eq. (5) by dt exactly in every interior cell, velocities kept.
    /// eq. (5): the Riccati equation dΣ/dt = α (Σ0² − Σ²) has Σ(dt) = Σ0 (Σ + Σ0 τ)/(Σ0 + Σ τ),
    /// τ = tanh(α Σ0 dt).
    fn recycle(&mut self, dt: f64) {
        let Some((alpha, sigma0)) = self.recycling else { return };
        let tau = (alpha * sigma0 * dt).tanh();
        let np = self.np();
        self.u.par_chunks_mut(np).enumerate().for_each(|(iy, row)| {
            if !(GHOSTS..np - GHOSTS).contains(&iy) {
                return;
            }
            for q in &mut row[GHOSTS..np - GHOSTS] {
                let s = q[0];
                let ratio = sigma0 * (s + sigma0 * tau) / (sigma0 + s * tau) / s;
                *q = [q[0] * ratio, q[1] * ratio, q[2] * ratio];
            }
        });
    }

    fn np(&self) -> usize {
        self.n + 2 * GHOSTS
    }

    /// The largest stable step: cfl dx / max(|u| + c, |v| + c) over the cells.
    /// NaN if any cell is not finite (`f64::max` would drop a NaN).
    pub fn max_dt(&self) -> f64 {
        let speed = |q: &[f64; 3]| {
            if q.iter().all(|x| x.is_finite()) {
                (q[1].abs().max(q[2].abs()) / q[0]) + self.cs
            } else {
                f64::NAN
            }
        };
        let nan_max = |a: f64, b: f64| if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) };
        let s = self.u.par_iter().map(speed).reduce(|| 0.0, nan_max);
        self.cfl * self.dx / s
    }

    /// dU/dt of the state `u` at time t: flux divergence plus the rotating-frame sources. Ghost
    /// cells get zero.
    fn rate(&self, u: &[[f64; 3]], t: f64) -> Vec<[f64; 3]> {
        let np = self.np();
        let (c, om) = (self.cs, self.omega_p);
        let ramp = self.ext.ramp(t);
        let inv_dx = 1.0 / self.dx;
        // Fluxes through the low face of each interior cell and of the first ghost beyond the
        // high edge, along x (fx) and y (fy), from limited linear reconstructions.
        let face = |k: usize, stride: usize, d: usize| -> [f64; 3] {
            let p = |j: usize| primitive(u[j], d);
            let (a, b, cc, e) = (p(k - 2 * stride), p(k - stride), p(k), p(k + stride));
            let mut l = [0.0; 3];
            let mut r = [0.0; 3];
            for m in 0..3 {
                l[m] = b[m] + 0.5 * mc_slope(b[m] - a[m], cc[m] - b[m]);
                r[m] = cc[m] - 0.5 * mc_slope(cc[m] - b[m], e[m] - cc[m]);
            }
            interface_flux(l, r, c)
        };
        // The y-faces first, each once: fy[k] is the flux through the low y-face of cell k, for
        // the interior columns of rows GHOSTS ..= np − GHOSTS (the last is the high face of the
        // top interior row).
        let mut fy = vec![[0.0; 3]; np * np];
        fy.par_chunks_mut(np).enumerate().for_each(|(iy, row)| {
            if !(GHOSTS..=np - GHOSTS).contains(&iy) {
                return;
            }
            for (ix, f) in row.iter_mut().enumerate().take(np - GHOSTS).skip(GHOSTS) {
                *f = face(iy * np + ix, np, 1);
            }
        });
        let mut out = vec![[0.0; 3]; np * np];
        out.par_chunks_mut(np).enumerate().for_each(|(iy, row)| {
            if !(GHOSTS..np - GHOSTS).contains(&iy) {
                return;
            }
            let y = cell_centre(iy, self.half_width, self.dx);
            let mut fx_lo = face(iy * np + GHOSTS, 1, 0);
            for (ix, rate) in row.iter_mut().enumerate().take(np - GHOSTS).skip(GHOSTS) {
                let k = iy * np + ix;
                let fx_hi = face(k + 1, 1, 0);
                let (fy_lo, fy_hi) = (fy[k], fy[k + np]);
                // x-sweep fluxes are (Σ, Σu, Σv); y-sweep ones (Σ, Σv, Σu).
                let div = [
                    (fx_hi[0] - fx_lo[0] + fy_hi[0] - fy_lo[0]) * inv_dx,
                    (fx_hi[1] - fx_lo[1] + fy_hi[2] - fy_lo[2]) * inv_dx,
                    (fx_hi[2] - fx_lo[2] + fy_hi[1] - fy_lo[1]) * inv_dx,
                ];
                let x = cell_centre(ix, self.half_width, self.dx);
                let q = u[k];
                let (af, ar) = (self.a_fixed[k], self.a_ramped[k]);
                let gx = af[0] + ramp * ar[0] + om * om * x;
                let gy = af[1] + ramp * ar[1] + om * om * y;
                *rate = [-div[0], -div[1] + q[0] * gx + 2.0 * om * q[2], -div[2] + q[0] * gy - 2.0 * om * q[1]];
                fx_lo = fx_hi;
            }
        });
        out
    }

    /// Ghost cells back to the initial state; Σ kept positive.
    /// A cell that Σ would leave below the floor keeps its velocity at the floor density.
    fn fix(&self, u: &mut [[f64; 3]]) {
        let np = self.np();
        let floor = self.sigma_floor;
        u.par_chunks_mut(np).enumerate().for_each(|(iy, row)| {
            for (ix, q) in row.iter_mut().enumerate() {
                let ghost = !(GHOSTS..np - GHOSTS).contains(&iy) || !(GHOSTS..np - GHOSTS).contains(&ix);
                if ghost {
                    *q = self.u0[iy * np + ix];
                } else if q[0] < floor {
                    *q = if q[0] > 0.0 { [floor, q[1] * floor / q[0], q[2] * floor / q[0]] } else { [floor, 0.0, 0.0] };
                }
            }
        });
    }

    /// One step of length dt: a Heun (SSP-RK2) step of the hydrodynamics, between two half
    /// steps of the recycling source when it is on.
    pub fn step(&mut self, dt: f64) {
        self.recycle(0.5 * dt);
        self.hydro_step(dt);
        self.recycle(0.5 * dt);
    }

    /// One Heun (SSP-RK2) step of length dt of the flux divergence and the frame's sources.
    fn hydro_step(&mut self, dt: f64) {
        let l0 = self.rate(&self.u, self.t);
        let mut u1: Vec<[f64; 3]> =
            self.u.par_iter().zip(&l0).map(|(q, l)| [q[0] + dt * l[0], q[1] + dt * l[1], q[2] + dt * l[2]]).collect();
        self.fix(&mut u1);
        let l1 = self.rate(&u1, self.t + dt);
        let mut u2: Vec<[f64; 3]> = self
            .u
            .par_iter()
            .zip(u1.par_iter().zip(&l1))
            .map(|(q, (q1, l))| {
                [0.5 * (q[0] + q1[0] + dt * l[0]), 0.5 * (q[1] + q1[1] + dt * l[1]), 0.5 * (q[2] + q1[2] + dt * l[2])]
            })
            .collect();
        self.fix(&mut u2);
        self.u = u2;
        self.t += dt;
    }

    /// Steps of at most max_dt() until internal time t_end; returns the number of steps.
    /// Fails, naming the time, when the state stops being finite or the step collapses below
    /// 1e-9 of the time left (a blown-up flow), instead of running on or hanging.
    pub fn advance_to(&mut self, t_end: f64) -> Result<usize, String> {
        let mut steps = 0;
        while self.t < t_end * (1.0 - 1e-12) {
            let left = t_end - self.t;
            let dt = self.max_dt();
            if !(dt.is_finite() && dt > 1e-9 * left) {
                let t_gyr = self.t * GYR_PER_TIME_UNIT;
                return Err(format!("grid: the flow blew up at t = {t_gyr:.4} Gyr (time step {dt:e})"));
            }
            self.step(dt.min(left));
            steps += 1;
        }
        Ok(steps)
    }

    /// The interior cells, bar frame.
    pub fn cells(&self) -> Vec<Cell> {
        let np = self.np();
        let mut v = Vec::with_capacity(self.n * self.n);
        for iy in GHOSTS..np - GHOSTS {
            for ix in GHOSTS..np - GHOSTS {
                let q = self.u[iy * np + ix];
                let c = |k: usize| cell_centre(k, self.half_width, self.dx);
                v.push(Cell { pos: [c(ix), c(iy)], sigma: q[0], vel: [q[1] / q[0], q[2] / q[0]] });
            }
        }
        v
    }

    /// The grid as a snapshot that `classify` and the plots read like an SPH one: one particle
    /// per interior cell at its centre, with the cell's mass Σ dx², its Σ and velocity, and
    /// h = ζ dx, which is eq. (10)'s ζ √(m/Σ) for a cell. `/Parameters` hold the run file and
    /// model as for SPH (with `particles` = the number of cells and no point symmetry), plus
    /// `solver = "grid"` and the grid's size; the snapshot holds no SPH restart state, so
    /// `barflow run --restart` refuses it.
    pub fn snapshot(&self, config: &RunConfig, model: &Model) -> Snapshot {
        let cells = self.cells();
        let area = self.dx * self.dx;
        // The run file as it holds for this snapshot: one "particle" per cell, no partners.
        let config = self.snapshot_config(config);
        let mut s = Snapshot { time_gyr: self.t * GYR_PER_TIME_UNIT, ..Default::default() };
        for (k, c) in cells.iter().enumerate() {
            s.pos.push(c.pos);
            s.vel.push(c.vel);
            s.mass.push(c.sigma * area);
            s.h.push(config.zeta * self.dx);
            s.density.push(c.sigma);
            s.ids.push(k as u64);
        }
        s.run_toml = config.to_toml_string();
        s.model_toml = model.to_toml_string();
        s.parameters = config.flat_parameters();
        s.parameters.extend([
            ("model.name".to_string(), ParamValue::Str(model.name.clone())),
            ("model.pattern_speed".to_string(), ParamValue::Float(model.pattern_speed)),
            ("model.bar_period_gyr".to_string(), ParamValue::Float(model.bar_period_gyr())),
            ("derived.tau_on_gyr".to_string(), ParamValue::Float(self.ext.tau_on * GYR_PER_TIME_UNIT)),
            ("derived.bar_amplitude".to_string(), ParamValue::Float(self.ext.ramp(self.t))),
            ("solver".to_string(), ParamValue::Str("grid".into())),
            ("grid.cells".to_string(), ParamValue::Int(self.n as i64)),
            ("grid.half_width_kpc".to_string(), ParamValue::Float(self.half_width)),
            ("grid.cfl".to_string(), ParamValue::Float(self.cfl)),
        ]);
        s
    }

    /// The run file as it holds for this grid's snapshots: one "particle" per cell, no partners.
    /// Analyse a grid snapshot with this, as `classify` reading the file will.
    pub fn snapshot_config(&self, config: &RunConfig) -> RunConfig {
        snapshot_config(config, self.n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::BarGrowth;
    use orbits::Model;

    fn no_galaxy() -> External {
        let m = Model { name: "empty".into(), pattern_speed: 0.0, bulge: None, disk: None, bar: None };
        External::new(&m, 0.0, BarGrowth::NonAxisymmetric)
    }

    #[test]
    fn flux_of_a_uniform_state_is_the_exact_euler_flux() {
        let (s, u, v, c) = (2.0, 30.0, -7.0, 10.0);
        let f = interface_flux([s, u, v], [s, u, v], c);
        assert_eq!(f, [s * u, s * (u * u + c * c), s * u * v]);
        let f = interface_flux([s, -u, v], [s, -u, v], c);
        assert!((f[0] + s * u).abs() < 1e-12 && (f[1] - s * (u * u + c * c)).abs() < 1e-9);
    }

    /// Eq. (5) on a uniform flow with no galaxy and no rotation (so only the source acts far from
    /// the box's fixed edges): Σ follows the exact Riccati solution from above and from below
    /// Σ0, and the velocity stays (eq. 18 keeps it). The Strang halves must add up to the step
    /// and each be exact: a doubled or a first-order source would miss by far more than 1e-12.
    #[test]
    fn recycling_follows_the_exact_solution_of_eq_5_and_keeps_the_velocity() {
        let sigma0 = 1e6;
        let alpha = 20.0 / sigma0; // α Σ0 = 20 per time unit: Σ moves most of the way in 0.05
        let (n, t) = (64, 0.05);
        for start in [2.0 * sigma0, 0.25 * sigma0] {
            let g = Grid::with_initial(no_galaxy(), n, 100.0, 10.0, 0.4, |_, _| (start, [30.0, -7.0]));
            let mut g = g.with_recycling(alpha, sigma0);
            g.advance_to(t).unwrap();
            // The centre cell; the edges' influence travels (30 + 10) × 0.05 = 2 kpc, a cell.
            let c = g.cells()[(n / 2) * n + n / 2];
            let tau = (alpha * sigma0 * t).tanh();
            let exact = sigma0 * (start + sigma0 * tau) / (sigma0 + start * tau);
            assert!((c.sigma / exact - 1.0).abs() < 1e-12, "Σ {} vs eq. (5) {exact}", c.sigma);
            assert!((c.sigma - start).abs() > 0.5 * (sigma0 - start).abs(), "Σ hardly moved: {}", c.sigma);
            assert!((c.vel[0] - 30.0).abs() < 1e-10 && (c.vel[1] + 7.0).abs() < 1e-10, "v {:?}", c.vel);
        }
    }

    /// Model S without its bar: the uniform disc on circular orbits is a steady state of the
    /// rotating-frame equations (gravity, centrifugal and Coriolis forces balance the bar-frame
    /// rotation (v_c − Ω_p R)), so after a bar period on a coarse 128² grid (dx = 0.125 kpc) Σ and
    /// the velocity must still be those of the start, to the scheme's truncation error, outside
    /// 1 kpc (8 cells; nearer the centre the fast rotation is resolved by too few cells).
    #[test]
    fn the_axisymmetric_disc_stays_in_equilibrium_in_the_rotating_frame() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/models/S.toml");
        let mut m = Model::from_file(path).unwrap();
        m.bar = None;
        let ext = External::new(&m, 0.0, BarGrowth::NonAxisymmetric);
        let sigma0 = 1e6;
        let mut g = Grid::new(ext, 128, 8.0, 15.0, sigma0, 0.0, 0.4);
        let start = g.cells();
        g.advance_to(0.2).unwrap();
        let (mut ds, mut dv) = (0.0f64, 0.0f64);
        let end = g.cells();
        assert!(end.iter().all(|c| c.sigma.is_finite() && c.vel[0].is_finite() && c.vel[1].is_finite()));
        for (a, b) in start.iter().zip(end) {
            let r = a.pos[0].hypot(a.pos[1]);
            if (1.0..6.0).contains(&r) {
                ds = ds.max((b.sigma / a.sigma - 1.0).abs());
                dv = dv.max((b.vel[0] - a.vel[0]).hypot(b.vel[1] - a.vel[1]));
            }
        }
        eprintln!("max |ΔΣ/Σ| {ds:.2e}, max |Δv| {dv:.2e} km/s");
        assert!(ds < 0.015 && dv < 1.0, "max |ΔΣ/Σ| {ds}, max |Δv| {dv} km/s");
    }

    /// The force is exactly linear in the ramp A(t): the two precomputed parts give
    /// `External::accel_bar` at any A, with the bar on (Model S); and a state that stops being
    /// finite makes `advance_to` fail instead of running on.
    #[test]
    fn the_ramped_force_is_the_model_force_and_a_blown_up_state_is_refused() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/models/S.toml");
        let m = Model::from_file(path).unwrap();
        for growth in [BarGrowth::NonAxisymmetric, BarGrowth::Whole] {
            let g = Grid::new(External::new(&m, 0.1, growth), 32, 8.0, 15.0, 1e6, 0.0, 0.4);
            let np = g.np();
            for k in [np * 5 + 7, np * 17 + 20, np * 30 + 3] {
                let x = [-8.0 + ((k % np) as f64 - 1.5) * g.dx, -8.0 + ((k / np) as f64 - 1.5) * g.dx];
                for ramp in [0.0, 0.37, 1.0] {
                    let want = g.ext.accel_bar(x, ramp);
                    let got = [g.a_fixed[k][0] + ramp * g.a_ramped[k][0], g.a_fixed[k][1] + ramp * g.a_ramped[k][1]];
                    let scale = want[0].hypot(want[1]);
                    assert!((got[0] - want[0]).hypot(got[1] - want[1]) < 1e-12 * scale, "{growth:?} {x:?} {ramp}");
                }
            }
        }
        let mut g = Grid::new(External::new(&m, 0.1, BarGrowth::NonAxisymmetric), 32, 8.0, 15.0, 1e6, 0.0, 0.4);
        let k = g.np() * 10 + 10;
        g.u[k][1] = f64::NAN;
        let e = g.advance_to(0.01).unwrap_err();
        assert!(e.contains("blew up at t = 0.0000 Gyr"), "{e}");
    }

    /// The isothermal shock tube: Σ 4 : 1 at rest, c = 10. The exact solution has a rarefaction
    /// to the left and a shock to the right around a plateau (Σ*, u*) with
    /// c ln(Σ_L/Σ*) = (Σ* − Σ_R) c / √(Σ* Σ_R) = u*, the shock moving at c √(Σ*/Σ_R). A shear
    /// v = ±20 across the contact must stay a step carried at u* (not smeared as plain HLL does).
    #[test]
    fn shock_tube_matches_the_exact_isothermal_solution() {
        let c = 10.0;
        let (sl, sr) = (4.0, 1.0);
        // Σ* by bisection on the velocity balance.
        let mismatch = |s: f64| c * (sl / s).ln() - (s - sr) * c / (s * sr).sqrt();
        let (mut lo, mut hi) = (sr, sl);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if mismatch(mid) > 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let s_star = 0.5 * (lo + hi);
        let u_star = c * (sl / s_star).ln();
        let shock_speed = c * (s_star / sr).sqrt();
        let mut g = Grid::with_initial(no_galaxy(), 400, 1.0, c, 0.4, |x, _| {
            if x[0] < 0.0 {
                (sl, [0.0, 20.0])
            } else {
                (sr, [0.0, -20.0])
            }
        });
        let t = 0.025;
        g.advance_to(t).unwrap();
        let row: Vec<Cell> = g.cells().into_iter().filter(|cl| (cl.pos[1] - 0.0025).abs() < 1e-9).collect();
        assert_eq!(row.len(), 400);
        // The plateau: between the rarefaction's tail (u* − c) t and the contact u* t.
        let plateau: Vec<&Cell> =
            row.iter().filter(|cl| cl.pos[0] > (u_star - c) * t + 0.02 && cl.pos[0] < shock_speed * t - 0.02).collect();
        assert!(plateau.len() > 5);
        for cl in &plateau {
            assert!((cl.sigma - s_star).abs() < 0.01 * s_star, "Σ {} vs Σ* {s_star} at x {}", cl.sigma, cl.pos[0]);
            assert!((cl.vel[0] - u_star).abs() < 0.02 * u_star, "u {} vs u* {u_star}", cl.vel[0]);
            let v_side = if cl.pos[0] < u_star * t { 20.0 } else { -20.0 };
            if (cl.pos[0] - u_star * t).abs() > 7.0 * g.dx {
                assert!((cl.vel[1] - v_side).abs() < 0.1, "v {} at {}", cl.vel[1], cl.pos[0]);
            }
        }
        // The shear layer at the contact u* t: from 10% to 90% of the jump within 6 cells.
        let inside = row.iter().filter(|cl| cl.vel[1].abs() < 16.0).collect::<Vec<_>>();
        assert!(inside.len() <= 6, "shear layer {} cells wide", inside.len());
        assert!(inside.iter().all(|cl| (cl.pos[0] - u_star * t).abs() < 3.0 * g.dx));
        // The shock: where Σ falls through the middle of Σ* and Σ_R, within two cells.
        let mid = 0.5 * (s_star + sr);
        let w = row.windows(2).find(|w| w[0].sigma > mid && w[1].sigma <= mid).expect("a shock");
        let x_shock = 0.5 * (w[0].pos[0] + w[1].pos[0]);
        assert!((x_shock - shock_speed * t).abs() < 2.0 * g.dx, "shock at {x_shock}, exact {}", shock_speed * t);
        // Mass along the row: the waves have not reached the ends, and the y-fluxes of a flow
        // uniform in y cancel, so it is conserved to rounding.
        let row_mass: f64 = row.iter().map(|cl| cl.sigma).sum::<f64>() * g.dx;
        assert!((row_mass - (sl + sr)).abs() < 1e-12 * (sl + sr), "{row_mass}");
    }
}
