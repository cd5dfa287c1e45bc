//! The update of the active particles, stages 2 and 3 of a step (see `run.rs`): Σ (eq. 7)
//! and the force (eq. 13) in parallel over fixed chunks, then kicks, recycling, h and time bins
//! in list order. The SPH equations themselves are in `hydro.rs`.

use super::{SimError, Simulation};
use crate::hydro::{self, DensityOut, ForceOut};
use crate::prediction;
use crate::recycling;
use crate::timestep::{self, MAX_BIN};
use orbits::units::GYR_PER_TIME_UNIT;
use rayon::prelude::*;
use std::time::Instant;

const ACTIVE_CHUNK: usize = 32;
/// Parallel loops over the active particles split into pieces of at least this many chunks:
/// below that, waking a second thread costs more than it saves (many steps move only the few
/// particles of the smallest time bins).
const MIN_CHUNKS: usize = 4;

/// Per-chunk neighbour lists and density results.
pub(super) struct DensityChunk {
    offsets: Vec<u32>,
    ngb: Vec<u32>,
    /// Kernel gradient factor of each neighbour entry, reused by the force pass.
    grad: Vec<f64>,
    out: Vec<DensityOut>,
}

impl Simulation {
    /// Active particles (index, slot) in slot order.
    pub(super) fn active_in_slot_order(&self) -> Vec<(usize, usize)> {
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

    pub(super) fn density_pass(&self, active: &[(usize, usize)]) -> Vec<DensityChunk> {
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
    pub(super) fn compute(&mut self, init: bool) -> Result<(), SimError> {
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
    pub(super) fn store_density(&mut self, active: &[(usize, usize)], dens: &[DensityChunk]) {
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
    pub(super) fn force_pass(&self, active: &[(usize, usize)], dens: &[DensityChunk]) -> Vec<Vec<(ForceOut, f64)>> {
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
    pub(super) fn close_steps(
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
                        h = this.config.bounded_h(hydro::h_update(h, this.n0, p.n_ngb[i]));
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
    pub(super) fn limited_bins(&mut self, active: &[(usize, usize)], dens: &[DensityChunk], want: &[u32]) -> Vec<u32> {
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
    pub(super) fn open_steps(&mut self, active: &[(usize, usize)], new_bin: &[u32]) {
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
    pub(super) fn wake_neighbours(&mut self, dens: &[DensityChunk], new_bin: &[u32]) -> Vec<usize> {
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

    /// The nominal bin of particle i's current step (floor of log2 of its length).
    pub(super) fn bin_of(&self, i: usize) -> u32 {
        prediction::bin_of(&self.p, i)
    }

    pub(super) fn check_finite(&self, i: usize, f: &ForceOut) -> Result<(), SimError> {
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
pub(super) fn density_of(d: &[DensityChunk], k: usize) -> DensityOut {
    d[k / ACTIVE_CHUNK].out[k % ACTIVE_CHUNK]
}

/// The k-th active particle's neighbour slots.
fn neighbours_of(d: &[DensityChunk], k: usize) -> &[u32] {
    let (c, i) = (&d[k / ACTIVE_CHUNK], k % ACTIVE_CHUNK);
    &c.ngb[c.offsets[i] as usize..c.offsets[i + 1] as usize]
}
