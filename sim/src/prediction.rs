//! Drift and velocity prediction of the neighbour slots, in slot order.
//!
//! With block steps only the active particles are kicked, but every particle is a neighbour at
//! its drifted position and predicted velocity (see `particles.rs`). Gathering those from the
//! particle arrays through the tree's permutation at every step costs a cache miss per slot;
//! instead each slot keeps the kick state of its particle ([`Kin`], signed like the slot for
//! point-symmetric partners), so the per-step update is one pass in slot order fused with the tree
//! refit. When a particle is kicked or woken up its slots are marked `stale`, and the next pass
//! rebuilds them from the particle arrays instead of drifting them.
//!
//! The arithmetic is that of the particle arrays: negation is exact, so a partner slot drifted by
//! −v dt holds exactly −(x + v dt), and the results are bitwise those of a full gather.

use crate::hydro::Slot;
use crate::particles::Particles;
use crate::timestep::MAX_BIN;

/// The current tick and the length of one tick (internal time units).
#[derive(Clone, Copy, Debug)]
pub struct Clock {
    pub tick: f64,
    pub tick_time: f64,
}

/// Kick state of a slot's particle, with the slot's sign.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Kin {
    /// Kick (drift) velocity, km/s.
    pub vel: [f64; 2],
    /// Acceleration at the start of the step, (km/s)²/kpc.
    pub acc: [f64; 2],
    /// Middle of the particle's step, ticks.
    pub mid: f64,
    /// Time bin of the step, ⌊log2(t_end − t_begin)⌋ (the limiter reads it by slot).
    pub bin: u32,
    /// The particle changed since this was written: rebuild the slot at the next pass.
    pub stale: bool,
}

impl Kin {
    /// The kick state of particle i, seen from a slot of sign `sg` (−1 for a partner).
    #[inline]
    pub fn of(p: &Particles, i: usize, sg: f64) -> Self {
        Kin {
            vel: [sg * p.vel[i][0], sg * p.vel[i][1]],
            acc: [sg * p.acc[i][0], sg * p.acc[i][1]],
            mid: 0.5 * (p.t_begin[i] as f64 + p.t_end[i] as f64),
            bin: bin_of(p, i),
            stale: false,
        }
    }

    /// Velocity predicted to the clock's tick.
    #[inline(always)]
    pub fn predict(&self, clock: Clock) -> [f64; 2] {
        let dt = (clock.tick - self.mid) * clock.tick_time;
        [self.vel[0] + self.acc[0] * dt, self.vel[1] + self.acc[1] * dt]
    }
}

/// The time bin of particle i's step, ⌊log2(t_end − t_begin)⌋ (MAX_BIN before the first step).
#[inline]
pub fn bin_of(p: &Particles, i: usize) -> u32 {
    match p.t_end[i] - p.t_begin[i] {
        0 => MAX_BIN,
        len => 63 - len.leading_zeros(),
    }
}

/// The slot of particle i with sign `sg`, its velocity predicted to the clock's tick.
#[inline]
pub fn slot_of_particle(p: &Particles, i: usize, sg: f64, kin: &Kin, clock: Clock) -> Slot {
    let v = kin.predict(clock);
    Slot::new([sg * p.pos[i][0], sg * p.pos[i][1]], v, p.h[i], p.mass[i], p.sigma[i])
}

/// Bring the slot of particle i (sign `sg`) to the clock's tick: drift it by `dt` with its kick velocity,
/// or, if stale, rebuild it and its kick state from the particle (already drifted to `tick`).
#[inline(always)]
pub fn advance_slot(slot: &mut Slot, kin: &mut Kin, p: &Particles, i: usize, sg: f64, dt: f64, clock: Clock) {
    if kin.stale {
        *kin = Kin::of(p, i, sg);
        *slot = slot_of_particle(p, i, sg, kin, clock);
    } else {
        slot.pos[0] += kin.vel[0] * dt;
        slot.pos[1] += kin.vel[1] * dt;
        slot.vel = kin.predict(clock);
    }
}
