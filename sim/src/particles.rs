//! The integrated particles, structure of arrays. With point symmetry only one of each pair is
//! stored; its partner is at −r with −v and shares every scalar (see `run.rs`).
//!
//! Integration state (kick–drift–kick with block steps): a particle's step runs from tick
//! `t_begin` to `t_end`; `acc` is the acceleration computed at `t_begin`, and `vel` is the
//! *kick* velocity v(t_begin) + acc (t_end − t_begin)/2 that drifts the position over the step.
//! Its velocity predicted to time t is vel + acc (t − t_mid), with t_mid the middle of the step.

/// The particles a new run starts from: positions, velocities, masses (M☉) and a first guess
/// of Σ at each (M☉/kpc², for the first h of eq. 10), of the integrated particles only (with
/// point symmetry the run adds their partners). The frame is the caller's to say.
#[derive(Clone, Debug, Default)]
pub struct ParticleState {
    pub pos: Vec<[f64; 2]>,
    pub vel: Vec<[f64; 2]>,
    pub mass: Vec<f64>,
    pub sigma: Vec<f64>,
}

/// All per-particle state, indexed by particle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    /// ParticleIDs (1-based); a point-symmetric partner has id + the number of pairs.
    pub id: Vec<u64>,
    /// Inertial position, kpc.
    pub pos: Vec<[f64; 2]>,
    /// Inertial kick velocity, km/s.
    pub vel: Vec<[f64; 2]>,
    /// Inertial acceleration at t_begin, (km/s)²/kpc.
    pub acc: Vec<[f64; 2]>,
    /// Mass, M☉ (changes with recycling).
    pub mass: Vec<f64>,
    /// Initial mass, M☉ (sets the recycling floor).
    pub m_init: Vec<f64>,
    /// Smoothing length for the next density evaluation, kpc.
    pub h: Vec<f64>,
    /// Surface density Σ at the last evaluation, M☉/kpc².
    pub sigma: Vec<f64>,
    /// ⟨∇·v⟩, km/s/kpc.
    pub divv: Vec<f64>,
    /// |⟨∇×v⟩| (inertial), km/s/kpc.
    pub curlv: Vec<f64>,
    /// Balsara factor f of eq. (17) (1 when off).
    pub fbal: Vec<f64>,
    /// max |μ_ij| of the last force evaluation, km/s.
    pub mu_max: Vec<f64>,
    /// Neighbours within 2h at the last density evaluation.
    pub n_ngb: Vec<u32>,
    pub t_begin: Vec<u64>,
    pub t_end: Vec<u64>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Keep only the particles for which `keep` is true, in order.
    pub fn retain(&mut self, keep: &[bool]) {
        fn r<T: Clone>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap());
        }
        r(&mut self.id, keep);
        r(&mut self.pos, keep);
        r(&mut self.vel, keep);
        r(&mut self.acc, keep);
        r(&mut self.mass, keep);
        r(&mut self.m_init, keep);
        r(&mut self.h, keep);
        r(&mut self.sigma, keep);
        r(&mut self.divv, keep);
        r(&mut self.curlv, keep);
        r(&mut self.fbal, keep);
        r(&mut self.mu_max, keep);
        r(&mut self.n_ngb, keep);
        r(&mut self.t_begin, keep);
        r(&mut self.t_end, keep);
    }
}
