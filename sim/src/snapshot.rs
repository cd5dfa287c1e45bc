//! Snapshots: HDF5 in the GADGET/SWIFT layout, written atomically, read back for restarts and
//! analysis. (API agreed between the simulator and the analysis; the writer is being built.)

use std::path::Path;

/// A value in `/Parameters`.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Float(f64),
    Int(i64),
    Bool(bool),
    Str(String),
}

/// One gas snapshot in the bar frame. Every particle is present, point-symmetric partners
/// included, so readers see the whole disc.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Snapshot {
    /// Time since the start of the run, Gyr.
    pub time_gyr: f64,
    /// Positions in the bar frame, kpc (written as N×3 with z = 0).
    pub pos: Vec<[f64; 2]>,
    /// Velocities in the bar frame, km/s (written as N×3 with v_z = 0).
    pub vel: Vec<[f64; 2]>,
    /// Masses, M☉.
    pub mass: Vec<f64>,
    /// Smoothing lengths h, kpc.
    pub h: Vec<f64>,
    /// Surface density Σ at each particle, M☉/kpc².
    pub density: Vec<f64>,
    pub ids: Vec<u64>,
    /// Further per-particle datasets under /PartType0 (e.g. what an exact restart needs).
    pub extra: Vec<(String, Vec<f64>)>,
    /// The run parameters in effect, as run-file TOML (stored whole in /Parameters).
    pub run_toml: String,
    /// The whole galaxy model, as model-file TOML (stored whole in /Parameters).
    pub model_toml: String,
    /// Flat key/value copies of the parameters, as /Parameters attributes for h5py users.
    pub parameters: Vec<(String, ParamValue)>,
}
