//! The driver: the simulation state, initial conditions and the block-step kick–drift–kick loop.
//! The update of the active particles is in `run/active.rs`, the slot arrays the tree walks in
//! `run/slots.rs`, the CSV log in `run/log.rs`, snapshots and restarts in `run/restart.rs`.
//!
//! One step ("sync point") of the loop:
//! 1. the next time is the earliest step end over all particles; every particle drifts to it
//!    with its kick velocity (x += v_kick dt);
//! 2. the active particles (whose step ends now) get Σ from eq. (7) (neighbours at their
//!    current positions and h), then the force eq. (13) plus the external force, using the
//!    predicted velocities and the latest Σ of all neighbours;
//! 3. each active particle closes its step (v += a dt/2), recycles mass (eq. 18), updates h
//!    (eq. 12), picks a new bin, is limited by its neighbours' bins and opens its next step
//!    (v += a dt'/2); inactive neighbours with too large a bin are woken up.
//!
//! Point symmetry: only particles 0..n are integrated; the partner of particle i is at −r_i with
//! −v_i and the same h, Σ and mass, and appears in every neighbour list like any particle.
//! Partners are mirrored exactly (negation is exact), so the centre of mass stays at the origin
//! to the last bit.
//!
//! Determinism: the density and force loops run in parallel over fixed chunks of active
//! particles; each particle's sums run over its neighbours in tree-slot order; everything that
//! combines particles (limiter, log sums) is serial. Results are bitwise independent of the
//! number of threads. A snapshot holds the full integration state (`extra` datasets), and a run
//! restarted from it continues bit for bit as the uninterrupted run would.

use crate::config::{BarGrowth, ConfigError, RunConfig};
use crate::external::External;
use crate::hydro::{self, ForceOut, HydroParams, Slots};
use crate::ic;
use crate::neighbours::Tree;
use crate::particles::{ParticleState, Particles};
use crate::prediction::{Clock, Kin};
use crate::recycling;
use crate::snapshot;
use crate::timestep::TimeLine;
use orbits::units::{GYR_PER_TIME_UNIT, MSUN_PER_PC2};
use orbits::Model;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

mod active;
pub(crate) mod log;
pub(crate) mod restart;
mod slots;

use active::density_of;
pub use log::{inflow_columns, inflow_columns_named};
pub use restart::{model_and_config, require_before_t_end};

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A bad run file, override or model file.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Something the user can fix (e.g. a restart that does not fit the parameters).
    #[error("{0}")]
    Input(String),
    #[error("non-finite {quantity} of particle {id} at t = {time_gyr:.6} Gyr; the run stops; the snapshots it wrote before then are kept")]
    NonFinite { id: u64, time_gyr: f64, quantity: String },
    #[error(
        "time step collapsed: particle {id} at t = {time_gyr:.6} Gyr (R = {r:.4} kpc, h = {h:.3e} kpc) needs \
         dt = {dt_gyr:.3e} Gyr, below the smallest bin; set h_min or sink_radius"
    )]
    Collapse { id: u64, time_gyr: f64, r: f64, h: f64, dt_gyr: f64 },
    #[error(transparent)]
    Snapshot(#[from] snapshot::SnapshotError),
    #[error("{path}: {err}")]
    Io { path: String, err: std::io::Error },
}

impl SimError {
    /// True for errors in the user's input (the CLI exits with code 2).
    pub fn is_input(&self) -> bool {
        matches!(self, SimError::Config(_) | SimError::Input(_))
    }
}

/// What a progress callback sees after each step.
#[derive(Clone, Debug)]
pub struct Progress {
    pub time_gyr: f64,
    pub t_end_gyr: f64,
    pub steps: u64,
    /// Particles active in the last step (integrated ones, partners not counted).
    pub active: usize,
    /// The smallest step in use, Gyr.
    pub min_dt_gyr: f64,
    /// Density + force updates so far (integrated particles).
    pub updates: u64,
    pub snapshots: usize,
}

/// What a finished run did.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Steps and density + force updates of this run (a restart counts from its snapshot).
    pub steps: u64,
    pub updates: u64,
    pub wall_seconds: f64,
    pub snapshots: Vec<PathBuf>,
    pub log: PathBuf,
    /// Mass taken by the central sink (whole disc), M☉.
    pub sink_mass: f64,
}

#[derive(Clone)]
pub struct Simulation {
    pub config: RunConfig,
    pub model: Model,
    ext: External,
    tl: TimeLine,
    p: Particles,
    /// Pairs offset for partner ids (the initial number of integrated particles).
    id_offset: u64,
    tick: u64,
    end_tick: u64,
    tree: Tree,
    slots: Slots,
    /// Kick state of each slot's particle; valid unless the tree was rebuilt or the particles
    /// were changed from outside since the last full gather.
    kin: Vec<Kin>,
    kin_valid: bool,
    /// Balsara factors by slot (only with the switch on).
    slot_fbal: Vec<f64>,
    hp: HydroParams,
    n0: f64,
    sigma0: f64,
    alpha_rec: f64,
    steps: u64,
    updates: u64,
    /// Neighbour-list entries summed over all updates.
    pairs: u64,
    sink_mass: f64,
    last_active: usize,
    /// Wall time per part of the step (see [`Simulation::profile`]).
    prof: [f64; 7],
    // Log state: which particles were inside the inflow radius at the last log row, and when.
    inside: Vec<bool>,
    log_tick: u64,
    /// A new run, not a restart: its start is written as a snapshot (at t = 0, or at the time
    /// `with_state_at` started it).
    fresh: bool,
}

/// Fewest largest steps per bar period: the step must sample the rotating bar's force. The
/// orbital criterion (dt = orbit_factor/Ω) follows the particles' own rotation only, and a fast
/// bar outruns it; the paper's bars get 111 (A) and 123 (S) at the default dt_max.
pub const MIN_STEPS_PER_BAR_PERIOD: f64 = 20.0;

/// Refuse a largest step longer than the bar period over [`MIN_STEPS_PER_BAR_PERIOD`].
fn check_bar_sampling(tl: &TimeLine, model: &Model) -> Result<(), SimError> {
    if model.bar.is_none() {
        return Ok(());
    }
    let (dt, period) = (tl.gyr(tl.dt_max_ticks()), model.bar_period_gyr());
    let limit = period / MIN_STEPS_PER_BAR_PERIOD;
    if dt > limit {
        let printed = orbits::toml_reader::bound_to_read(limit, false);
        return Err(SimError::Input(format!(
            "the largest step {dt:.4e} Gyr (from dt_max and output.every) is more than 1/{MIN_STEPS_PER_BAR_PERIOD} \
             of the bar period {period:.4e} Gyr: the rotating bar's force would be sampled too coarsely; set dt_max <= {printed}"
        )));
    }
    Ok(())
}

/// Eq. (12) drives every h towards N0 = 4πζ² neighbours; with no more particles than that no
/// h reaches N0. Checked where an SPH run makes or takes its particles (a new run, a restart
/// with another ζ, a start from a grid), and by `table1` and `critical` before any of their
/// SPH runs, not in the run file: a grid's run file and a snapshot's own have no use for the
/// count.
pub fn check_neighbour_number(config: &RunConfig) -> Result<(), SimError> {
    let n0 = hydro::n0(config.zeta);
    if config.particles as f64 <= n0 {
        return Err(SimError::Input(format!(
            "key `particles` = {}: must be more than eq. (12)'s neighbour number N0 = 4 pi zeta^2 = {n0:.1} (zeta = {}), \
             or no particle can have N0 neighbours",
            config.particles,
            crate::config::short(config.zeta)
        )));
    }
    Ok(())
}

impl Simulation {
    /// A new run from its configuration; the model is read from `config.model`.
    pub fn new(config: RunConfig) -> Result<Self, SimError> {
        let model = Model::from_file(&config.model)?;
        Self::with_model(config, model)
    }

    /// A new run with an explicit model: a uniform disc on circular orbits of the axisymmetric
    /// potential at t = 0 (Section 2.2): bulge + disc + the bar's m = 0 part, or bulge + disc
    /// alone if the whole bar is grown ([`BarGrowth::Whole`]) over a τ_on > 0.
    pub fn with_model(config: RunConfig, model: Model) -> Result<Self, SimError> {
        check_neighbour_number(&config)?;
        let sigma0 = config.sigma0 * MSUN_PER_PC2;
        let lat = ic::ring_lattice(
            config.particles,
            config.r_inner,
            config.r_disk,
            sigma0,
            config.point_symmetry,
            config.ic_seed,
        );
        let n = if config.point_symmetry { config.particles / 2 } else { config.particles };
        // The potential of t = 0: without the bar while its whole mass is still to grow.
        let mut at_start = model.clone();
        if config.bar_growth == BarGrowth::Whole && config.tau_on_gyr(&model) > 0.0 {
            at_start.bar = None;
        }
        let mut vel = Vec::with_capacity(n);
        for &[x, y] in &lat.pos[..n] {
            let r = x.hypot(y);
            let vc = at_start.circular_speed(r);
            vel.push([-vc * y / r, vc * x / r]);
        }
        let pos = lat.pos[..n].to_vec();
        let mass = lat.mass[..n].to_vec();
        Self::with_state(config, model, pos, vel, mass)
    }

    /// A new run from given particles at t = 0 (where the bar and inertial frames coincide):
    /// positions (kpc), inertial velocities (km/s) and masses (M☉) of the integrated particles;
    /// with point symmetry their partners are added at −r, −v. `config.particles` is ignored.
    pub fn with_state(
        config: RunConfig,
        model: Model,
        pos: Vec<[f64; 2]>,
        vel: Vec<[f64; 2]>,
        mass: Vec<f64>,
    ) -> Result<Self, SimError> {
        let sigma = vec![config.sigma0 * MSUN_PER_PC2; pos.len()];
        let ext = External::for_run(&model, &config);
        Self::from_particles(config, model, ext, 0, ParticleState { pos, vel, mass, sigma })
    }

    /// A new run from given particles at time `t_gyr` (a multiple of the run's largest step):
    /// their bar-frame state (positions in kpc, velocities in km/s), turned into the inertial
    /// frame of that time; with point symmetry their partners are added at −r, −v.
    /// `barflow run --from-grid` starts SPH from a grid snapshot with this.
    pub fn with_state_at(
        config: RunConfig,
        model: Model,
        t_gyr: f64,
        bar_frame: ParticleState,
    ) -> Result<Self, SimError> {
        let tl = TimeLine::new(config.output.every, config.dt_max);
        let tick = tl.sync_ticks_of_gyr(t_gyr).ok_or_else(|| {
            SimError::Input(format!(
                "start time {} Gyr is not a multiple of the largest step {} Gyr",
                crate::config::short_gyr(t_gyr),
                tl.gyr(tl.dt_max_ticks())
            ))
        })?;
        if t_gyr > config.t_end * (1.0 + 1e-9) {
            return Err(SimError::Input(format!(
                "start time {} Gyr is after t_end = {} Gyr",
                crate::config::short_gyr(t_gyr),
                config.t_end
            )));
        }
        let ext = External::for_run(&model, &config);
        let frame = ext.frame(t_gyr / GYR_PER_TIME_UNIT);
        let mut state = bar_frame;
        for (x, v) in state.pos.iter_mut().zip(&mut state.vel) {
            (*x, *v) = frame.state_to_inertial(*x, *v);
        }
        Self::from_particles(config, model, ext, tick, state)
    }

    /// The particles of a new run at `tick` in the inertial frame, with the run's force `ext`.
    fn from_particles(
        mut config: RunConfig,
        model: Model,
        ext: External,
        tick: u64,
        state: ParticleState,
    ) -> Result<Self, SimError> {
        let ParticleState { pos, vel, mass, sigma } = state;
        // The run file bounds an explicit tau_on; the default, half the bar period, is the
        // model's, and a near-static pattern (pattern_speed = 1e-300) would put it at 1e300 Gyr.
        let tau_on = config.tau_on_gyr(&model);
        if config.tau_on.is_none() && (tau_on.is_nan() || tau_on > crate::config::MAX_GYR) {
            return Err(SimError::Input(format!(
                "tau_on (half the bar period of model {}, pattern_speed = {:?} km/s/kpc) would be {tau_on:?} Gyr, \
                 beyond {} Gyr; set tau_on in the run file",
                model.name,
                model.pattern_speed,
                crate::config::MAX_GYR
            )));
        }
        let n = pos.len();
        if vel.len() != n || mass.len() != n || sigma.len() != n || n == 0 {
            return Err(SimError::Input(
                "with_state: positions, velocities, masses and Σ must have one equal length".into(),
            ));
        }
        config.particles = if config.point_symmetry { 2 * n } else { n };
        let p = Particles {
            id: (1..=n as u64).collect(),
            h: mass
                .iter()
                .zip(&sigma)
                .map(|(&m, &s)| config.bounded_h(hydro::h_from_density(config.zeta, m, s)))
                .collect(),
            pos,
            vel,
            acc: vec![[0.0; 2]; n],
            m_init: mass.clone(),
            mass,
            sigma,
            divv: vec![0.0; n],
            curlv: vec![0.0; n],
            fbal: vec![1.0; n],
            mu_max: vec![0.0; n],
            n_ngb: vec![0; n],
            t_begin: vec![tick; n],
            t_end: vec![tick; n],
        };
        let mut sim = Self::assemble(config, model, ext, p, n as u64, tick)?;
        // eq. (10): h_i = ζ √(m_i/Σ_i), iterated with the density of the initial state.
        for _ in 0..4 {
            sim.prepare_step(true);
            let all: Vec<(usize, usize)> = sim.active_in_slot_order();
            let dens = sim.density_pass(&all);
            for (k, &(i, _)) in all.iter().enumerate() {
                let d = density_of(&dens, k);
                sim.p.h[i] = sim.config.bounded_h(hydro::h_from_density(sim.config.zeta, sim.p.mass[i], d.sigma));
            }
        }
        sim.prepare_step(true);
        sim.compute(true)?;
        sim.reset_log_state();
        Ok(sim)
    }

    /// The run of `config` with force `ext` (the run's own, `External::for_run`) and particles `p`.
    fn assemble(
        config: RunConfig,
        model: Model,
        ext: External,
        p: Particles,
        id_offset: u64,
        tick: u64,
    ) -> Result<Self, SimError> {
        let tl = TimeLine::new(config.output.every, config.dt_max);
        check_bar_sampling(&tl, &model)?;
        let end_tick = tl.every_ticks * config.output_number(config.t_end) as u64;
        let hp = HydroParams {
            cs: config.sound_speed,
            alpha: config.viscosity.alpha,
            beta: config.viscosity.beta,
            eta: config.viscosity.eta,
            balsara: config.viscosity.balsara,
            pressure: config.pressure,
            r_cut: config.r_cut(),
        };
        let n0 = hydro::n0(config.zeta);
        let sigma0 = config.sigma0 * MSUN_PER_PC2;
        let alpha_rec = if config.recycling.enabled { recycling::alpha_internal(config.recycling.alpha) } else { 0.0 };
        let mut sim = Simulation {
            config,
            model,
            ext,
            tl,
            p,
            id_offset,
            tick,
            end_tick,
            tree: Tree::default(),
            slots: Slots::default(),
            kin: Vec::new(),
            kin_valid: false,
            slot_fbal: Vec::new(),
            hp,
            n0,
            sigma0,
            alpha_rec,
            steps: 0,
            updates: 0,
            pairs: 0,
            sink_mass: 0.0,
            last_active: 0,
            inside: Vec::new(),
            log_tick: tick,
            fresh: true,
            prof: [0.0; 7],
        };
        sim.sort_tree();
        Ok(sim)
    }

    /// Number of integrated particles (partners not counted).
    pub fn n_integrated(&self) -> usize {
        self.p.len()
    }

    /// All particles now, partners included.
    pub fn n_all(&self) -> usize {
        if self.config.point_symmetry {
            2 * self.p.len()
        } else {
            self.p.len()
        }
    }

    /// Current time, Gyr.
    pub fn time_gyr(&self) -> f64 {
        self.tl.gyr(self.tick)
    }

    /// End time, Gyr.
    pub fn t_end_gyr(&self) -> f64 {
        self.tl.gyr(self.end_tick)
    }

    /// Density + force updates so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Mean neighbour-list length per update (the particle itself included).
    pub fn mean_neighbours(&self) -> f64 {
        self.pairs as f64 / (self.updates.max(1)) as f64
    }

    /// Read-only view of the integrated particles (inertial frame, kick velocities).
    pub fn particles(&self) -> &Particles {
        &self.p
    }

    /// Mutable access to the integrated particles, for experiments that change the state by hand
    /// (e.g. removing the central disc, Section 4.3). Partners follow automatically.
    pub fn particles_mut(&mut self) -> &mut Particles {
        self.kin_valid = false;
        &mut self.p
    }

    /// Mass taken by the central sink so far (whole disc), M☉.
    pub fn sink_mass(&self) -> f64 {
        self.sink_mass
    }

    /// Every particle's state is finite (checked before each snapshot is written).
    pub fn check_state(&self) -> Result<(), SimError> {
        for i in 0..self.p.len() {
            let f = ForceOut { acc: self.p.acc[i], mu_max: 0.0 };
            self.check_finite(i, &f)?;
        }
        Ok(())
    }

    /// The external force field (frame, ramp).
    pub fn external(&self) -> &External {
        &self.ext
    }

    /// Wall time spent so far in each part of the step loop, seconds.
    pub fn profile(&self) -> Vec<(&'static str, f64)> {
        let names = ["drift", "tree build", "slots + refit", "density pass", "force pass", "kicks + bins", "wake-up"];
        names.iter().copied().zip(self.prof.iter().copied()).collect()
    }

    /// Drift every particle to the next tick at which a step ends, and make it the current one;
    /// returns the drift time. Serial: for the 1e4 particles of a Table 1 run a parallel loop
    /// costs more in start-up than it saves.
    fn drift_to_next_sync(&mut self) -> f64 {
        let next = self.p.t_end.iter().copied().min().unwrap_or(self.end_tick);
        let dt = self.tl.time(next - self.tick);
        for (q, v) in self.p.pos.iter_mut().zip(&self.p.vel) {
            q[0] += v[0] * dt;
            q[1] += v[1] * dt;
        }
        self.tick = next;
        dt
    }

    /// Advance to the next sync point. Returns the number of particles that were active.
    pub fn step(&mut self) -> Result<usize, SimError> {
        let t0 = Instant::now();
        let dt = self.drift_to_next_sync();
        let t1 = Instant::now();
        self.prof[0] += (t1 - t0).as_secs_f64();
        // Rebuild the tree at every largest step (a function of the tick alone, so restarts, which
        // happen at multiples of it, rebuild at the same times); refit it at every step.
        if self.tick.is_multiple_of(self.tl.dt_max_ticks()) {
            self.sort_tree();
        }
        let t2 = Instant::now();
        self.prof[1] += (t2 - t1).as_secs_f64();
        self.advance_slots(dt);
        self.prof[2] += t2.elapsed().as_secs_f64();
        self.compute(false)?;
        self.steps += 1;
        if self.tick.is_multiple_of(self.tl.dt_max_ticks()) && self.config.sink_radius > 0.0 {
            self.accrete();
            if self.p.len() < 2 {
                return Err(SimError::Input(format!(
                    "sink_radius = {} kpc: the sink has taken the gas (all but {} particles) by t = {:.4} Gyr; \
                     choose a smaller sink_radius",
                    self.config.sink_radius,
                    self.p.len(),
                    self.time_gyr()
                )));
            }
        }
        Ok(self.last_active)
    }

    /// Central sink: at full sync points, remove particles inside sink_radius (their mass,
    /// partners included, is added to the sink and logged).
    fn accrete(&mut self) {
        let r2 = self.config.sink_radius * self.config.sink_radius;
        let keep: Vec<bool> = self.p.pos.iter().map(|q| q[0] * q[0] + q[1] * q[1] >= r2).collect();
        if keep.iter().all(|&k| k) {
            return;
        }
        let w = if self.config.point_symmetry { 2.0 } else { 1.0 };
        for (i, &k) in keep.iter().enumerate() {
            if !k {
                self.sink_mass += w * self.p.mass[i];
            }
        }
        self.p.retain(&keep);
        let mut it = keep.iter();
        self.inside.retain(|_| *it.next().unwrap());
        self.sort_tree();
    }

    /// The smallest step in use, Gyr.
    pub fn min_dt_gyr(&self) -> f64 {
        let m = (0..self.p.len()).map(|i| self.p.t_end[i] - self.p.t_begin[i]).min().unwrap_or(0);
        self.tl.gyr(m)
    }

    /// Inertial velocity of particle i predicted to the current tick (its physical velocity at
    /// the sync points where logs and snapshots are written).
    fn v_now(&self, i: usize) -> [f64; 2] {
        Kin::of(&self.p, i, 1.0).predict(Clock { tick: self.tick as f64, tick_time: self.tl.tick })
    }

    /// Run to t_end, writing `snapshot_NNNN.hdf5` (NNNN = time / output.every) and `log.csv`
    /// into `out_dir`. The starting state is written too unless the run is a restart. A restart
    /// whose folder holds the log of the run it continues (a row at exactly the restart time)
    /// keeps that log's rows up to the restart and appends; any other log there is replaced.
    /// Whether the folder may be used is the caller's decision (the CLI keeps one run per folder).
    /// `progress` is called after every step.
    /// The loop runs on a rayon worker thread, so that the parallel loops of every step do not
    /// hand work between threads (which costs a context switch per loop on a busy machine).
    pub fn run(
        &mut self,
        out_dir: &Path,
        progress: &mut (dyn FnMut(&Progress) + Send),
    ) -> Result<RunSummary, SimError> {
        rayon::scope(|_| self.run_here(out_dir, progress))
    }

    fn run_here(
        &mut self,
        out_dir: &Path,
        progress: &mut (dyn FnMut(&Progress) + Send),
    ) -> Result<RunSummary, SimError> {
        let io = |p: &Path| {
            let path = p.display().to_string();
            move |err| SimError::Io { path: path.clone(), err }
        };
        std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
        let log_path = out_dir.join("log.csv");
        // A restart in its own folder continues that run's log from the restart time.
        let continued = if self.tick > 0 && !self.fresh { self.continued_log_rows(&log_path) } else { Vec::new() };
        let mut log =
            std::io::BufWriter::new(log::start(&log_path, &self.log_header(), &continued).map_err(io(&log_path))?);
        let t0 = Instant::now();
        let (steps0, updates0) = (self.steps, self.updates);
        let mut written = Vec::new();
        let index = |sim: &Simulation| (sim.tick / sim.tl.every_ticks) as usize;
        let row = self.log_row(0.0);
        if continued.is_empty() {
            writeln!(log, "{row}").map_err(io(&log_path))?;
        }
        self.check_state()?;
        if self.fresh {
            let path = snapshot::snapshot_path(out_dir, index(self));
            snapshot::write_snapshot(&path, &self.snapshot())?;
            written.push(path);
            self.fresh = false;
        }
        while self.tick < self.end_tick {
            let r = self.step();
            if let Err(e) = r {
                // The step's error is the news; a log that cannot be flushed as well must not hide it.
                if let Err(flush) = log.flush() {
                    // Not eprintln!, which panics on a full stderr.
                    let _ = writeln!(std::io::stderr(), "warning: {}: {flush}", log_path.display());
                }
                return Err(e);
            }
            if self.tick.is_multiple_of(self.tl.dt_max_ticks()) {
                let row = self.log_row(t0.elapsed().as_secs_f64());
                writeln!(log, "{row}").map_err(io(&log_path))?;
            }
            if self.tick.is_multiple_of(self.tl.every_ticks) {
                // The log's rows on disk before the snapshot that a restart in place matches them to.
                log.flush().and_then(|_| log.get_ref().sync_data()).map_err(io(&log_path))?;
                self.check_state()?;
                let path = snapshot::snapshot_path(out_dir, index(self));
                snapshot::write_snapshot(&path, &self.snapshot())?;
                written.push(path);
            }
            progress(&Progress {
                time_gyr: self.time_gyr(),
                t_end_gyr: self.t_end_gyr(),
                steps: self.steps,
                active: self.last_active,
                min_dt_gyr: self.min_dt_gyr(),
                updates: self.updates,
                snapshots: written.len(),
            });
        }
        log.flush().map_err(io(&log_path))?;
        Ok(RunSummary {
            steps: self.steps - steps0,
            updates: self.updates - updates0,
            wall_seconds: t0.elapsed().as_secs_f64(),
            snapshots: written,
            log: log_path,
            sink_mass: self.sink_mass,
        })
    }

    /// Advance without output until `t_gyr` (rounded to the step grid) or t_end.
    pub fn advance_to(&mut self, t_gyr: f64) -> Result<(), SimError> {
        let target = ((t_gyr / GYR_PER_TIME_UNIT / self.tl.tick).round() as u64).min(self.end_tick);
        // On a rayon worker thread, as in `run`.
        rayon::scope(|_| {
            while self.tick < target {
                self.step()?;
            }
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slots drifted incrementally from their kick states (with stale ones rebuilt) hold, at
    /// every step, exactly what a full gather from the particle arrays gives: through kicks,
    /// wake-ups, recycling, and after each tree rebuild. (To 0.15 Gyr, so that the limiter wakes
    /// particles up in about 160 steps; leaving woken particles unmarked fails this test.)
    #[test]
    fn incremental_slots_equal_a_full_gather_at_every_step() {
        let over: Vec<String> = [
            "particles=2000",
            "t_end=0.15",
            "output.every=0.05",
            "tau_on=0.01",
            "recycling.alpha=3",
            "viscosity.balsara=true",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let cfg = RunConfig::from_toml_str("model = \"unused\"\n[recycling]\n", "test", &over).unwrap();
        let model = Model::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../data/models/S.toml")).unwrap();
        let mut sim = Simulation::with_model(cfg, model).unwrap();
        let (mut passes, mut after_rebuild) = (0, 0);
        while sim.tick < sim.end_tick {
            sim.step().unwrap();
            if sim.tick.is_multiple_of(sim.tl.dt_max_ticks()) {
                after_rebuild += 1;
            }
            // What the next step's pass will see, both ways.
            let (mut a, mut b) = (sim.clone(), sim.clone());
            let dt = a.drift_to_next_sync();
            assert_eq!(b.drift_to_next_sync(), dt);
            assert!(a.kin_valid, "the emulated pass is the incremental one");
            passes += 1;
            a.advance_slots(dt);
            b.prepare_step(false);
            assert_eq!(a.slots, b.slots, "step {}", sim.steps);
            let bins: Vec<u32> = b.tree.order.iter().map(|&k| b.bin_of(k as usize % b.p.len())).collect();
            assert_eq!(a.kin.iter().map(|k| k.bin).collect::<Vec<_>>(), bins, "bins, step {}", sim.steps);
        }
        // Steps that ended on a multiple of dt_max rebuilt the tree inside `step`: the passes
        // after them start from a full gather.
        eprintln!("{passes} passes, {after_rebuild} after a tree rebuild");
        assert!(passes > 100 && after_rebuild >= 10, "{passes} passes, {after_rebuild} after a rebuild");
    }

    /// The gas's angular momentum changes only through the external torque: pair forces act
    /// along r_ij (`validation`'s instantaneous check), so over the bar's growth
    /// ΔL_z = ∫ Σ_i m_i (x_i a_y − y_i a_x)_ext dt, the torque integrated over every step's sync
    /// point (trapezoid rule). With block steps a pair's two kicks need not fall together, so
    /// this holds to the integration error, which is second order: with the steps 4 times
    /// shorter (orbit_factor, the binding condition here) the mismatch falls about 16-fold
    /// (measured 0.43% → 0.026% of ∫|τ| dt, here |∫τ dt| as the torque keeps its sign; asserted
    /// below 1% and at least 8-fold). (r_cut is lifted: the disc edge's per-particle pressure
    /// cut is not antisymmetric.)
    #[test]
    fn the_gas_angular_momentum_changes_only_by_the_bars_torque() {
        let model = Model::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../data/models/S.toml")).unwrap();
        // (ΔL_z − ∫τ dt, ∫|τ| dt, L_z at the start) for a run at `orbit_factor`.
        let mismatch = |orbit_factor: f64| {
            let over: Vec<String> = ["particles=2000", "t_end=0.04", "output.every=0.02", "tau_on=0.01", "r_cut=100"]
                .iter()
                .map(|s| s.to_string())
                .chain([format!("orbit_factor={orbit_factor}")])
                .collect();
            let cfg = RunConfig::from_toml_str("model = \"unused\"\n", "test", &over).unwrap();
            let mut sim = Simulation::with_model(cfg, model.clone()).unwrap();
            // (time, L_z, external torque) at the current sync point.
            let state = |sim: &Simulation| {
                let t = sim.tl.time(sim.tick);
                let f = sim.ext.frame(t);
                let (mut lz, mut torque) = (0.0, 0.0);
                for i in 0..sim.p.len() {
                    let (m, x, v) = (sim.p.mass[i], sim.p.pos[i], sim.v_now(i));
                    let a = sim.ext.accel(&f, x);
                    lz += m * (x[0] * v[1] - x[1] * v[0]);
                    torque += m * (x[0] * a[1] - x[1] * a[0]);
                }
                (t, lz, torque)
            };
            let mut rows = vec![state(&sim)];
            while sim.tick < sim.end_tick {
                sim.step().unwrap();
                rows.push(state(&sim));
            }
            let (integral, variation) = rows.windows(2).fold((0.0, 0.0), |(i, v), w| {
                let dt = w[1].0 - w[0].0;
                (i + 0.5 * (w[0].2 + w[1].2) * dt, v + 0.5 * (w[0].2.abs() + w[1].2.abs()) * dt)
            });
            let (l0, l1) = (rows[0].1, rows.last().unwrap().1);
            (l1 - l0 - integral, variation, l0)
        };
        let default_factor = RunConfig::default().orbit_factor;
        let (coarse, variation, l0) = mismatch(default_factor);
        let (fine, _, _) = mismatch(default_factor / 4.0);
        assert!(variation > 1e-3 * l0.abs(), "the bar hardly torqued the gas: ∫|τ| dt = {variation:e} of L = {l0:e}");
        assert!(coarse.abs() < 0.01 * variation, "ΔL_z − ∫τ dt = {coarse:e}, of ∫|τ| dt = {variation:e}");
        assert!(fine.abs() < coarse.abs() / 8.0, "not second order: {coarse:e} → {fine:e} at 4 times shorter steps");
    }
}
