//! The slot arrays the tree walks: every particle (partners included) in tree order, predicted
//! to the current tick, rebuilt in full after a tree rebuild and drifted incrementally from
//! their kick states otherwise.

use super::Simulation;
use crate::hydro::Slot;
use crate::prediction::{self, Clock, Kin};
use rayon::prelude::*;

impl Simulation {
    /// Full positions (partners included) in the inertial frame.
    pub(super) fn full_positions(&self) -> Vec<[f64; 2]> {
        let mut v = self.p.pos.clone();
        if self.config.point_symmetry {
            v.extend(self.p.pos.iter().map(|q| [-q[0], -q[1]]));
        }
        v
    }

    pub(super) fn sort_tree(&mut self) {
        let pos = self.full_positions();
        self.tree.sort(&pos);
        self.kin_valid = false;
    }

    /// Fill the slot arrays (and their kick states) from the particles and refit the tree. `all`
    /// marks every particle active (initialisation).
    pub(super) fn prepare_step(&mut self, all: bool) {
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
    pub(super) fn advance_slots(&mut self, dt: f64) {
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
    pub(super) fn mark_stale(&mut self, particles: impl Iterator<Item = usize>) {
        let n = self.p.len();
        let ps = self.config.point_symmetry;
        for i in particles {
            self.kin[self.tree.slot_of[i] as usize].stale = true;
            if ps {
                self.kin[self.tree.slot_of[i + n] as usize].stale = true;
            }
        }
    }
}
