//! The driver: initial conditions and the block-step kick–drift–kick loop; the CSV log is in
//! `run/log.rs`, snapshots and restarts in `run/restart.rs`.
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
use crate::hydro::{self, DensityOut, ForceOut, HydroParams, Slot, Slots};
use crate::ic;
use crate::neighbours::Tree;
use crate::particles::Particles;
use crate::prediction::{self, Clock, Kin};
use crate::recycling;
use crate::snapshot;
use crate::timestep::{self, TimeLine, MAX_BIN};
use orbits::units::{GYR_PER_TIME_UNIT, MSUN_PER_PC2};
use orbits::Model;
use rayon::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

mod log;
pub(crate) mod restart;

pub use log::rows_continued;
pub use restart::model_and_config;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A bad run file, override or model file.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Something the user can fix (e.g. a restart that does not fit the parameters).
    #[error("{0}")]
    Input(String),
    #[error("non-finite {quantity} of particle {id} at t = {time_gyr:.6} Gyr; the run stops and the last good snapshot stands")]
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
    // Log state: which particles were inside 1 kpc at the last log row, and when that was.
    inside: Vec<bool>,
    log_tick: u64,
}

const ACTIVE_CHUNK: usize = 32;
/// Parallel loops over the active particles split into pieces of at least this many chunks:
/// below that, waking a second thread costs more than it saves (many steps move only the few
/// particles of the smallest time bins).
const MIN_CHUNKS: usize = 4;

/// Per-chunk neighbour lists and density results.
struct DensityChunk {
    offsets: Vec<u32>,
    ngb: Vec<u32>,
    /// Kernel gradient factor of each neighbour entry, reused by the force pass.
    grad: Vec<f64>,
    out: Vec<DensityOut>,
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
        mut config: RunConfig,
        model: Model,
        pos: Vec<[f64; 2]>,
        vel: Vec<[f64; 2]>,
        mass: Vec<f64>,
    ) -> Result<Self, SimError> {
        let n = pos.len();
        if vel.len() != n || mass.len() != n || n == 0 {
            return Err(SimError::Input(
                "with_state: positions, velocities and masses must have one equal length".into(),
            ));
        }
        config.particles = if config.point_symmetry { 2 * n } else { n };
        let sigma0 = config.sigma0 * MSUN_PER_PC2;
        let p = Particles {
            id: (1..=n as u64).collect(),
            h: mass.iter().map(|&m| hydro::h_from_density(config.zeta, m, sigma0).max(config.h_min)).collect(),
            pos,
            vel,
            acc: vec![[0.0; 2]; n],
            m_init: mass.clone(),
            mass,
            sigma: vec![sigma0; n],
            divv: vec![0.0; n],
            curlv: vec![0.0; n],
            fbal: vec![1.0; n],
            mu_max: vec![0.0; n],
            n_ngb: vec![0; n],
            t_begin: vec![0; n],
            t_end: vec![0; n],
        };
        let mut sim = Self::assemble(config, model, p, n as u64, 0)?;
        // eq. (10): h_i = ζ √(m_i/Σ_i), iterated with the density of the initial state.
        for _ in 0..4 {
            sim.prepare_step(true);
            let all: Vec<(usize, usize)> = sim.active_in_slot_order();
            let dens = sim.density_pass(&all);
            for (k, &(i, _)) in all.iter().enumerate() {
                let d = density_of(&dens, k);
                sim.p.h[i] = hydro::h_from_density(sim.config.zeta, sim.p.mass[i], d.sigma).max(sim.config.h_min);
            }
        }
        sim.prepare_step(true);
        sim.compute(true)?;
        sim.reset_log_state();
        Ok(sim)
    }

    fn assemble(config: RunConfig, model: Model, p: Particles, id_offset: u64, tick: u64) -> Result<Self, SimError> {
        let tl = TimeLine::new(config.output.every, config.dt_max);
        let end_tick = tl.every_ticks * (config.t_end / config.output.every).round() as u64;
        let tau_on_gyr = config.tau_on_gyr(&model);
        let ext = External::new(&model, tau_on_gyr / GYR_PER_TIME_UNIT, config.bar_growth);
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

    /// Full positions (partners included) in the inertial frame.
    fn full_positions(&self) -> Vec<[f64; 2]> {
        let mut v = self.p.pos.clone();
        if self.config.point_symmetry {
            v.extend(self.p.pos.iter().map(|q| [-q[0], -q[1]]));
        }
        v
    }

    fn sort_tree(&mut self) {
        let pos = self.full_positions();
        self.tree.sort(&pos);
        self.kin_valid = false;
    }

    /// Fill the slot arrays (and their kick states) from the particles and refit the tree. `all`
    /// marks every particle active (initialisation).
    fn prepare_step(&mut self, all: bool) {
        if all {
            for i in 0..self.p.len() {
                self.p.t_end[i] = self.tick;
            }
        }
        let n = self.p.len();
        let n_all = self.n_all();
        self.slots.resize(n_all, Slot::default());
        self.kin.resize(n_all, Kin::default());
        let (p, order) = (&self.p, &self.tree.order);
        let clock = Clock { tick: self.tick as f64, tick_time: self.tl.tick };
        self.slots.par_chunks_mut(1024).zip(self.kin.par_chunks_mut(1024)).enumerate().for_each(|(c, (sl, kn))| {
            for (k, (slot, kin)) in sl.iter_mut().zip(kn.iter_mut()).enumerate() {
                let kk = order[c * 1024 + k] as usize;
                let (i, sg) = if kk >= n { (kk - n, -1.0) } else { (kk, 1.0) };
                *kin = Kin::of(p, i, sg);
                *slot = prediction::slot_of_particle(p, i, sg, kin, clock);
            }
        });
        if self.hp.balsara {
            self.slot_fbal.resize(n_all, 1.0);
            for (f, &k) in self.slot_fbal.iter_mut().zip(order.iter()) {
                *f = self.p.fbal[k as usize % n];
            }
        }
        self.tree.refit(&mut self.slots);
        self.kin_valid = true;
    }

    /// Drift the slots by `dt` to the current tick and refit the tree: one pass in slot order
    /// (parallel over groups of leaves) from the kick states the slots keep; a full
    /// [`Simulation::prepare_step`] after a rebuild.
    fn advance_slots(&mut self, dt: f64) {
        if !self.kin_valid {
            return self.prepare_step(false);
        }
        let (p, n) = (&self.p, self.p.len());
        let clock = Clock { tick: self.tick as f64, tick_time: self.tl.tick };
        self.tree.update_and_refit(&mut self.slots, &mut self.kin, |kk, slot, kin| {
            let (i, sg) = if kk >= n { (kk - n, -1.0) } else { (kk, 1.0) };
            prediction::advance_slot(slot, kin, p, i, sg, dt, clock);
        });
    }

    /// Mark the slots (partners included) of particles whose kick state, h, mass or position
    /// changed in this step, for [`Simulation::advance_slots`] to rebuild.
    fn mark_stale(&mut self, particles: impl Iterator<Item = usize>) {
        let n = self.p.len();
        let ps = self.config.point_symmetry;
        for i in particles {
            self.kin[self.tree.slot_of[i] as usize].stale = true;
            if ps {
                self.kin[self.tree.slot_of[i + n] as usize].stale = true;
            }
        }
    }

    /// Active particles (index, slot) in slot order.
    fn active_in_slot_order(&self) -> Vec<(usize, usize)> {
        let n = self.p.len();
        let (t_end, tick) = (&self.p.t_end, self.tick);
        // Order-preserving parallel filter: the list stays in slot order.
        self.tree
            .order
            .par_iter()
            .enumerate()
            .with_min_len(4096)
            .filter_map(|(s, &k)| {
                let k = k as usize;
                (k < n && t_end[k] == tick).then_some((k, s))
            })
            .collect()
    }

    fn density_pass(&self, active: &[(usize, usize)]) -> Vec<DensityChunk> {
        let (tree, sl) = (&self.tree, &self.slots);
        active
            .par_chunks(ACTIVE_CHUNK)
            .with_min_len(MIN_CHUNKS)
            .map(|chunk| {
                let mut c = DensityChunk {
                    offsets: vec![0],
                    ngb: Vec::with_capacity(32 * chunk.len()),
                    grad: Vec::with_capacity(32 * chunk.len()),
                    out: Vec::with_capacity(chunk.len()),
                };
                // Active particles of one leaf share a tree walk (they are consecutive in slot
                // order); each then scans the candidate leaves, which gives exactly the neighbours,
                // in the same order, as its own walk would.
                let mut leaves = Vec::new();
                let mut g0 = 0;
                while g0 < chunk.len() {
                    let leaf = tree.leaf_of(chunk[g0].1);
                    let mut g1 = g0 + 1;
                    while g1 < chunk.len() && tree.leaf_of(chunk[g1].1) == leaf {
                        g1 += 1;
                    }
                    let (mut lo, mut hi, mut hm) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2], 0.0f64);
                    for &(_, s) in &chunk[g0..g1] {
                        for d in 0..2 {
                            lo[d] = lo[d].min(sl[s].pos[d]);
                            hi[d] = hi[d].max(sl[s].pos[d]);
                        }
                        hm = hm.max(sl[s].h);
                    }
                    leaves.clear();
                    tree.candidate_leaves(lo, hi, hm, &mut leaves);
                    for &(_, s) in &chunk[g0..g1] {
                        let me = sl[s];
                        let mut acc = hydro::DensityAcc::default();
                        tree.for_each_in_leaves(&leaves, me.pos, me.h, |j, dx, dy, r2| {
                            c.ngb.push(j as u32);
                            c.grad.push(acc.add_grad(&me, &sl[j], dx, dy, r2));
                        });
                        c.out.push(acc.finish());
                        c.offsets.push(c.ngb.len() as u32);
                    }
                    g0 = g1;
                }
                c
            })
            .collect()
    }

    /// Density, forces, kicks, recycling, h and time bins for the active particles: the stages
    /// 2 and 3 of the step (module docs), each a method below.
    fn compute(&mut self, init: bool) -> Result<(), SimError> {
        let active = self.active_in_slot_order();
        self.last_active = active.len();
        let t0 = Instant::now();
        let dens = self.density_pass(&active);
        let t1 = Instant::now();
        self.prof[3] += (t1 - t0).as_secs_f64();
        self.store_density(&active, &dens);
        let forces = self.force_pass(&active, &dens);
        let t2 = Instant::now();
        self.prof[4] += (t2 - t1).as_secs_f64();
        self.updates += active.len() as u64;
        self.pairs += dens.iter().map(|c| c.ngb.len() as u64).sum::<u64>();
        let want = self.close_steps(&active, &forces, init)?;
        let new_bin = self.limited_bins(&active, &dens, &want);
        self.open_steps(&active, &new_bin);
        let t3 = Instant::now();
        self.prof[5] += (t3 - t2).as_secs_f64();
        let woken = self.wake_neighbours(&dens, &new_bin);
        self.mark_stale(active.iter().map(|&(i, _)| i).chain(woken));
        self.prof[6] += t3.elapsed().as_secs_f64();
        Ok(())
    }

    /// Store the new Σ, neighbour counts, ∇·v, ∇×v (and Balsara factors) of the active
    /// particles, in the particles and in their and their partners' slots.
    fn store_density(&mut self, active: &[(usize, usize)], dens: &[DensityChunk]) {
        let n = self.p.len();
        let ps = self.config.point_symmetry;
        for (k, &(i, s)) in active.iter().enumerate() {
            let d = density_of(dens, k);
            let f = if self.hp.balsara { hydro::balsara_f(d.divv, d.curlv, self.hp.cs, self.p.h[i]) } else { 1.0 };
            self.p.sigma[i] = d.sigma;
            self.p.n_ngb[i] = d.n_ngb;
            self.p.divv[i] = d.divv;
            self.p.curlv[i] = d.curlv;
            self.p.fbal[i] = f;
            self.slots[s].sigma = d.sigma;
            if ps {
                let s2 = self.tree.slot_of[i + n] as usize;
                self.slots[s2].sigma = d.sigma;
            }
            if self.hp.balsara {
                self.slot_fbal[s] = f;
                if ps {
                    self.slot_fbal[self.tree.slot_of[i + n] as usize] = f;
                }
            }
        }
    }

    /// The hydrodynamic plus external acceleration of each active particle, in the density
    /// pass's chunks, with the local orbital frequency Ω² = |a_ext|/R of the external field
    /// (for the orbit time-step criterion).
    fn force_pass(&self, active: &[(usize, usize)], dens: &[DensityChunk]) -> Vec<Vec<(ForceOut, f64)>> {
        let frame = self.ext.frame(self.tl.time(self.tick));
        let (sl, hp, ext) = (&self.slots, &self.hp, &self.ext);
        let fbal = if hp.balsara { Some(&self.slot_fbal[..]) } else { None };
        dens.par_iter()
            .zip(active.par_chunks(ACTIVE_CHUNK))
            .with_min_len(MIN_CHUNKS)
            .map(|(c, chunk)| {
                chunk
                    .iter()
                    .enumerate()
                    .map(|(k, &(_, s))| {
                        let range = c.offsets[k] as usize..c.offsets[k + 1] as usize;
                        let mut f = hydro::force(sl, fbal, s, &c.ngb[range.clone()], Some(&c.grad[range]), hp);
                        let x = sl[s].pos;
                        let a = ext.accel(&frame, x);
                        f.acc = [f.acc[0] + a[0], f.acc[1] + a[1]];
                        let om2 = (a[0] * a[0] + a[1] * a[1]).sqrt() / (x[0] * x[0] + x[1] * x[1]).sqrt().max(1e-12);
                        (f, om2)
                    })
                    .collect()
            })
            .collect()
    }

    /// Close the active particles' steps (v += a dt/2), recycle their mass (eq. 18), update h
    /// (eq. 12) and choose the bin each wants: per particle in parallel, then stored in order
    /// (the first failure in list order is reported). Returns the wanted bins.
    fn close_steps(
        &mut self,
        active: &[(usize, usize)],
        forces: &[Vec<(ForceOut, f64)>],
        init: bool,
    ) -> Result<Vec<u32>, SimError> {
        struct Closed {
            vel: [f64; 2],
            mass: f64,
            h: f64,
            want: u32,
        }
        let force_of = |k: usize| forces[k / ACTIVE_CHUNK][k % ACTIVE_CHUNK];
        let closed: Vec<Result<Closed, SimError>> = {
            let this = &*self;
            (0..active.len())
                .into_par_iter()
                .with_min_len(MIN_CHUNKS * ACTIVE_CHUNK)
                .map(|k| {
                    let i = active[k].0;
                    let p = &this.p;
                    let (f, om2) = force_of(k);
                    this.check_finite(i, &f)?;
                    let len = this.tl.time(p.t_end[i] - p.t_begin[i]);
                    let (mut vel, mut mass, mut h) = (p.vel[i], p.mass[i], p.h[i]);
                    if !init {
                        vel[0] += 0.5 * len * f.acc[0];
                        vel[1] += 0.5 * len * f.acc[1];
                        if this.alpha_rec > 0.0 {
                            let floor = this.config.recycling.mass_floor * p.m_init[i];
                            mass = recycling::recycle(
                                mass,
                                h,
                                this.config.zeta,
                                p.sigma[i],
                                this.sigma0,
                                this.alpha_rec,
                                len,
                                floor,
                            );
                        }
                        h = hydro::h_update(h, this.n0, p.n_ngb[i]).max(this.config.h_min);
                    }
                    let hp = &this.hp;
                    let dt_c = timestep::courant_dt(this.config.courant, h, hp.cs, hp.alpha, hp.beta, f.mu_max);
                    let dt_a = timestep::accel_dt(this.config.accel_factor, h, f.acc);
                    let dt_o = timestep::orbit_dt(this.config.orbit_factor, om2);
                    let dt = dt_c.min(dt_a).min(dt_o);
                    match this.tl.bin_for(dt) {
                        Some(want) => Ok(Closed { vel, mass, h, want }),
                        None => {
                            let q = p.pos[i];
                            Err(SimError::Collapse {
                                id: p.id[i],
                                time_gyr: this.time_gyr(),
                                r: q[0].hypot(q[1]),
                                h,
                                dt_gyr: dt * GYR_PER_TIME_UNIT,
                            })
                        }
                    }
                })
                .collect()
        };
        let mut want = vec![0u32; active.len()];
        for (k, c) in closed.into_iter().enumerate() {
            let c = c?;
            let i = active[k].0;
            let (f, _) = force_of(k);
            self.p.vel[i] = c.vel;
            self.p.mass[i] = c.mass;
            self.p.h[i] = c.h;
            self.p.acc[i] = f.acc;
            self.p.mu_max[i] = f.mu_max;
            want[k] = c.want;
        }
        Ok(want)
    }

    /// Saitoh–Makino limiter: each active particle's new bin from its wanted bin and, within
    /// `max_bin_diff`, the wanted bins of active neighbours and the current bins of inactive
    /// ones, read from the slot-ordered bins (active slots, partners included, carry their
    /// wanted bins for the moment).
    fn limited_bins(&mut self, active: &[(usize, usize)], dens: &[DensityChunk], want: &[u32]) -> Vec<u32> {
        let n = self.p.len();
        for (k, &(i, s)) in active.iter().enumerate() {
            self.kin[s].bin = want[k];
            if self.config.point_symmetry {
                self.kin[self.tree.slot_of[i + n] as usize].bin = want[k];
            }
        }
        let diff = self.config.max_bin_diff;
        let (kin, tick) = (&self.kin, self.tick);
        (0..active.len())
            .into_par_iter()
            .with_min_len(MIN_CHUNKS * ACTIVE_CHUNK)
            .map(|k| {
                let b = neighbours_of(dens, k).iter().fold(want[k], |b, &s| b.min(kin[s as usize].bin + diff));
                timestep::aligned_bin(tick, b.min(MAX_BIN))
            })
            .collect()
    }

    /// Open the active particles' new steps in their bins (v += a dt'/2).
    fn open_steps(&mut self, active: &[(usize, usize)], new_bin: &[u32]) {
        for (&(i, _), &b) in active.iter().zip(new_bin) {
            self.p.t_begin[i] = self.tick;
            self.p.t_end[i] = self.tick + (1u64 << b);
            let half = 0.5 * self.tl.time(1u64 << b);
            self.p.vel[i][0] += half * self.p.acc[i][0];
            self.p.vel[i][1] += half * self.p.acc[i][1];
        }
    }

    /// Wake up the inactive neighbours whose steps end too late for the limiter: their steps
    /// are shortened to end at the next sync point of bin `new_bin + max_bin_diff`, with the
    /// kick and drift corrected for the shorter step. Returns the woken particles.
    fn wake_neighbours(&mut self, dens: &[DensityChunk], new_bin: &[u32]) -> Vec<usize> {
        let n = self.p.len();
        let diff = self.config.max_bin_diff;
        let mut woken = Vec::new();
        for (k, &b) in new_bin.iter().enumerate() {
            let limit = b + diff;
            if limit >= MAX_BIN {
                continue;
            }
            for &s in neighbours_of(dens, k) {
                // The slot's bin is the one before this loop woke anything: waking only shortens
                // steps, so a bin within the limit there is within it now.
                if self.kin[s as usize].bin <= limit {
                    continue;
                }
                let j = real_index(self.tree.order[s as usize] as usize, n);
                if self.p.t_begin[j] == self.tick || self.bin_of(j) <= limit {
                    continue;
                }
                let end = ((self.tick >> limit) + 1) << limit;
                if end >= self.p.t_end[j] {
                    continue;
                }
                let old = self.tl.time(self.p.t_end[j] - self.p.t_begin[j]);
                let new = self.tl.time(end - self.p.t_begin[j]);
                let c = 0.5 * (new - old);
                let since = self.tl.time(self.tick - self.p.t_begin[j]);
                let a = self.p.acc[j];
                self.p.vel[j][0] += a[0] * c;
                self.p.vel[j][1] += a[1] * c;
                self.p.pos[j][0] += a[0] * c * since;
                self.p.pos[j][1] += a[1] * c * since;
                self.p.t_end[j] = end;
                woken.push(j);
            }
        }
        woken
    }

    /// Wall time spent so far in each part of the step loop, seconds.
    pub fn profile(&self) -> Vec<(&'static str, f64)> {
        let names = ["drift", "tree build", "slots + refit", "density pass", "force pass", "kicks + bins", "wake-up"];
        names.iter().copied().zip(self.prof.iter().copied()).collect()
    }

    /// The nominal bin of particle i's current step (floor of log2 of its length).
    fn bin_of(&self, i: usize) -> u32 {
        prediction::bin_of(&self.p, i)
    }

    fn check_finite(&self, i: usize, f: &ForceOut) -> Result<(), SimError> {
        let bad = |q: &str| SimError::NonFinite { id: self.p.id[i], time_gyr: self.time_gyr(), quantity: q.into() };
        if !(self.p.pos[i][0].is_finite() && self.p.pos[i][1].is_finite()) {
            return Err(bad("position"));
        }
        if !(self.p.vel[i][0].is_finite() && self.p.vel[i][1].is_finite()) {
            return Err(bad("velocity"));
        }
        if !(self.p.sigma[i].is_finite() && self.p.sigma[i] > 0.0) {
            return Err(bad("surface density"));
        }
        if !(self.p.h[i].is_finite() && self.p.h[i] > 0.0) {
            return Err(bad("smoothing length"));
        }
        if !(f.acc[0].is_finite() && f.acc[1].is_finite()) {
            return Err(bad("acceleration"));
        }
        if !self.p.mass[i].is_finite() {
            return Err(bad("mass"));
        }
        Ok(())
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
        let continued = if self.tick > 0 { log::rows_continued(&log_path, self.time_gyr()) } else { Vec::new() };
        let mut log = std::io::BufWriter::new(log::start(&log_path, &continued).map_err(io(&log_path))?);
        let t0 = Instant::now();
        let (steps0, updates0) = (self.steps, self.updates);
        let mut written = Vec::new();
        let index = |sim: &Simulation| (sim.tick / sim.tl.every_ticks) as usize;
        let row = self.log_row(0.0);
        if continued.is_empty() {
            writeln!(log, "{row}").map_err(io(&log_path))?;
        }
        self.check_state()?;
        if self.tick == 0 {
            let path = snapshot::snapshot_path(out_dir, 0);
            snapshot::write_snapshot(&path, &self.snapshot())?;
            written.push(path);
        }
        while self.tick < self.end_tick {
            let r = self.step();
            if let Err(e) = r {
                log.flush().map_err(io(&log_path))?;
                return Err(e);
            }
            if self.tick.is_multiple_of(self.tl.dt_max_ticks()) {
                let row = self.log_row(t0.elapsed().as_secs_f64());
                writeln!(log, "{row}").map_err(io(&log_path))?;
            }
            if self.tick.is_multiple_of(self.tl.every_ticks) {
                log.flush().map_err(io(&log_path))?;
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

/// The integrated particle behind full index k (partners follow the n integrated ones).
#[inline(always)]
fn real_index(k: usize, n: usize) -> usize {
    if k >= n {
        k - n
    } else {
        k
    }
}

/// The k-th active particle's density result.
fn density_of(d: &[DensityChunk], k: usize) -> DensityOut {
    d[k / ACTIVE_CHUNK].out[k % ACTIVE_CHUNK]
}

/// The k-th active particle's neighbour slots.
fn neighbours_of(d: &[DensityChunk], k: usize) -> &[u32] {
    let (c, i) = (&d[k / ACTIVE_CHUNK], k % ACTIVE_CHUNK);
    &c.ngb[c.offsets[i] as usize..c.offsets[i + 1] as usize]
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
}
