//! Snapshots: HDF5 in the GADGET/SWIFT layout, written atomically, read back for restarts and
//! analysis. (API agreed between the simulator and the analysis.)
//!
//! # File layout
//!
//! ```text
//! /Header       attributes: NumPart_ThisFile, NumPart_Total, NumPart_Total_HighWord, MassTable,
//!               Time [Gyr], Redshift = 0, NumFilesPerSnapshot = 1, BoxSize [kpc], Dimension = 2,
//!               Omega0 = 0, OmegaLambda = 0, HubbleParam = 1, Flag_* (GADGET), Code = "barflow",
//!               Barflow_FormatVersion, Barflow_ParameterOrder, Barflow_ExtraDatasets
//! /PartType0/   Coordinates (N×3 f64, z = 0), Velocities (N×3 f64, v_z = 0), Masses, SmoothingLength,
//!               Density (surface density), ParticleIDs (u64), and one 1-D f64 dataset per `extra`
//! /Parameters   one attribute per flat `parameters` entry, plus `run_toml` and `model_toml` (strings)
//! /Units        SWIFT-style cgs factors plus plain-text unit names
//! ```
//!
//! Units: lengths kpc, velocities km/s, masses M☉, `Density` is the surface density Σ in M☉/kpc²,
//! `Time` is in Gyr (not in the code time unit U_t = kpc/(km/s) ≈ 0.978 Gyr). Coordinates are
//! centred on the galaxy (the origin), not shifted into `[0, BoxSize)`; `BoxSize` is the side of a
//! square centred on the origin that holds every particle.
//!
//! `ParamValue` maps to HDF5 as: `Float` → f64, `Int` → i64, `Bool` → u8 (0/1; HDF5 has no bool),
//! `Str` → variable-length UTF-8 string. The order of `parameters` and of `extra` is kept in the
//! `Barflow_*` Header attributes, so `read_snapshot(write_snapshot(s)) == s` exactly, f64 values
//! bit for bit.
//!
//! # Crate evaluation (pure-Rust HDF5, no libhdf5)
//!
//! Looked at with `cargo info` and their sources (crates.io, 2026):
//! - **`hdf5-pure` 0.47 — chosen.** Reads and writes; superblock v0–v3 on read; nested groups,
//!   contiguous N-D datasets of f64/u64/i64, scalar and array attributes of every integer and float
//!   width, fixed and variable-length string attributes, dense attribute storage (>8 attributes
//!   or attributes >64 KiB); only `byteorder` as a dependency with the default features off.
//!   Verified here: its files are read back bit-exactly by itself (`snapshot/tests.rs`) and by h5py
//!   (`.ci/h5py-check`, `tests/python/check_snapshot.py`); the output is deterministic (the same
//!   snapshot gives the same bytes, no timestamps).
//! - `hdf5-rust` 1.1.2 (zero dependencies; the 2.0 README lists no more): writes only *string*
//!   attributes, so the GADGET `/Header` (integer and float arrays) cannot be written; it also
//!   stamps a `created` attribute, which would break bitwise-identical snapshots. Rejected.
//! - Also verified with h5py: barflow reads back a copy of a snapshot that h5py (libhdf5 2.0,
//!   superblock v0, symbol-table groups) wrote; the check is in `.ci/h5py-check`.
//! - Costs seen: each variable-length string attribute takes a 4 KiB global-heap collection,
//!   about 60 KiB per file, negligible beside the particle data.
//! - `rustyhdf5` 1.93: the format code `hdf5-pure` grew out of (`rustyhdf5-format`), split over
//!   four crates, with mmap/rayon extras we do not need. Not preferred over `hdf5-pure`.
//! - `hdf5-pure-rust` 0.3 (a translation of the C library): several releases yanked, described by
//!   its authors as under construction. Not chosen.
//! - `hdf5` / `hdf5-metno`: bindings to the C libhdf5, excluded by the no-system-library rule.
//!
//! Reading is defensive on top of the crate: the signature and the superblock's end-of-file
//! address are checked by hand first (so a truncated file is reported as truncated, not as some
//! parse error deep inside), and the crate's parsing runs under `catch_unwind`, so no input bytes
//! can make `read_snapshot` panic. Reading and writing both refuse values no snapshot can hold
//! (no particles, a NaN time, a negative mass, h = 0, ...; see `check_values`), naming the
//! dataset and the first bad row.

use std::path::{Path, PathBuf};

use thiserror::Error;

mod read;
mod write;

pub use read::read_snapshot;
pub(crate) use write::write_atomic;
pub use write::write_snapshot;

#[cfg(test)]
mod tests;

/// A value in `/Parameters`.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Float(f64),
    Int(i64),
    Bool(bool),
    Str(String),
}

/// The value as TOML writes it: 0.5, 3, true, "text".
impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Float(x) => write!(f, "{x:?}"),
            ParamValue::Int(i) => write!(f, "{i}"),
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Str(t) => write!(f, "{t:?}"),
        }
    }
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

/// Everything that can go wrong writing or reading a snapshot. Every message names the file.
#[derive(Debug, Error)]
pub enum SnapshotError {
    /// The operating system refused something (open, write, fsync, rename, ...).
    #[error("{}: cannot {op}: {source}", path.display())]
    Io {
        path: PathBuf,
        op: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// A FIFO, device or socket: reading it could block or never end.
    #[error("{}: not a regular file (a FIFO or a device), not a snapshot", path.display())]
    NotAFile { path: PathBuf },
    /// A folder (a run's, say) where one snapshot file was wanted.
    #[error("{}: a folder, not a snapshot; give one of its snapshot files (snapshot_NNNN.hdf5)", path.display())]
    Folder { path: PathBuf },
    /// The file has zero bytes.
    #[error("{}: file is empty (0 bytes), not a snapshot", path.display())]
    Empty { path: PathBuf },
    /// No HDF5 signature anywhere it may stand.
    #[error("{}: not an HDF5 file (no HDF5 signature)", path.display())]
    NotHdf5 { path: PathBuf },
    /// An HDF5 file that ends before its superblock says it does.
    #[error("{}: truncated HDF5 file: {size} bytes, but the superblock needs {needed}", path.display())]
    Truncated { path: PathBuf, size: u64, needed: u64 },
    /// An HDF5 file of the right length whose structure cannot be parsed.
    #[error("{}: corrupt HDF5 file: {detail}", path.display())]
    Corrupt { path: PathBuf, detail: String },
    #[error("{}: missing group {group}", path.display())]
    MissingGroup { path: PathBuf, group: String },
    #[error("{}: missing dataset {dataset}", path.display())]
    MissingDataset { path: PathBuf, dataset: String },
    #[error("{}: missing attribute {attribute} on {object}", path.display())]
    MissingAttribute { path: PathBuf, object: String, attribute: String },
    #[error("{}: {object} has shape {found:?}, expected {expected}", path.display())]
    WrongShape { path: PathBuf, object: String, expected: String, found: Vec<u64> },
    #[error("{}: {object} has type {found}, expected {expected}", path.display())]
    WrongType { path: PathBuf, object: String, expected: String, found: String },
    /// The snapshot's contents are inconsistent (on write: before any file is touched).
    #[error("{}: invalid snapshot: {detail}", path.display())]
    Invalid { path: PathBuf, detail: String },
    /// A value no snapshot can hold: a NaN time, a negative mass, h = 0, ... (`object` names the
    /// dataset and the first bad row).
    #[error("{}: {object} is {}, expected {expected}", path.display(), crate::config::short(*value))]
    BadValue { path: PathBuf, object: String, value: f64, expected: &'static str },
}

/// `dir/snapshot_NNNN.hdf5`, snapshot number `index` (a run's t / output.every; four digits, more
/// past 9999).
pub fn snapshot_path(dir: &Path, index: usize) -> PathBuf {
    dir.join(format!("snapshot_{index:04}.hdf5"))
}

/// The `snapshot_NNNN.hdf5` files of a folder in time order (by their number, so that 10000
/// follows 9999); empty if the folder cannot be read.
pub fn list_snapshots(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut v: Vec<(u64, PathBuf)> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter_map(|p| {
            let name = p.file_name()?.to_str()?;
            let index = name.strip_prefix("snapshot_")?.strip_suffix(".hdf5")?.parse().ok()?;
            Some((index, p))
        })
        .collect();
    v.sort();
    v.into_iter().map(|(_, p)| p).collect()
}

/// Names of the fixed datasets in /PartType0; `extra` datasets may not use them.
const STANDARD_DATASETS: [&str; 6] =
    ["Coordinates", "Velocities", "Masses", "SmoothingLength", "Density", "ParticleIDs"];
const RUN_TOML: &str = "run_toml";
const MODEL_TOML: &str = "model_toml";
const PARAM_ORDER: &str = "Barflow_ParameterOrder";
const EXTRA_ORDER: &str = "Barflow_ExtraDatasets";
const FORMAT_VERSION: i64 = 1;

const KPC_CM: f64 = 3.085_677_581_491_367e21;
const MSUN_G: f64 = 1.988_41e33;
const KMS_CMS: f64 = 1.0e5;

fn invalid(path: &Path, detail: String) -> SnapshotError {
    SnapshotError::Invalid { path: path.to_path_buf(), detail }
}

fn validate(path: &Path, s: &Snapshot) -> Result<(), SnapshotError> {
    let n = s.pos.len();
    let lens = [
        ("vel", s.vel.len()),
        ("mass", s.mass.len()),
        ("h", s.h.len()),
        ("density", s.density.len()),
        ("ids", s.ids.len()),
    ];
    for (name, len) in lens {
        if len != n {
            return Err(invalid(path, format!("{name} has {len} entries but pos has {n}")));
        }
    }
    let mut seen: Vec<&str> = Vec::new();
    for (name, v) in &s.extra {
        if name.is_empty() || name.contains('/') || name == "." || name.contains('\0') {
            return Err(invalid(path, format!("extra dataset name {name:?} is not a valid HDF5 name")));
        }
        if STANDARD_DATASETS.contains(&name.as_str()) || seen.contains(&name.as_str()) {
            return Err(invalid(path, format!("extra dataset name {name:?} is used twice")));
        }
        if v.len() != n {
            return Err(invalid(path, format!("extra dataset {name:?} has {} entries, expected {n}", v.len())));
        }
        seen.push(name);
    }
    let mut seen: Vec<&str> = Vec::new();
    for (name, _) in &s.parameters {
        if name.is_empty() || name.contains('\0') {
            return Err(invalid(path, format!("parameter name {name:?} is not a valid HDF5 name")));
        }
        if name == RUN_TOML || name == MODEL_TOML || seen.contains(&name.as_str()) {
            return Err(invalid(path, format!("parameter name {name:?} is used twice or reserved")));
        }
        seen.push(name);
    }
    check_values(path, s)
}

/// What every snapshot holds, written or read: at least one particle, a time in [0, MAX_GYR],
/// finite coordinates and velocities, masses finite and ≥ 0, smoothing lengths finite and > 0,
/// surface densities finite and > 0 wherever the mass is (a particle's Σ holds its own mass, eq.
/// 7). The analysis divides by h and by Σ and weighs by mass and a restart starts from these,
/// so a bad value would otherwise surface far from its cause ("t = NaN Gyr", non-finite forces).
/// The error names the dataset, the first bad row and its particle ID.
fn check_values(path: &Path, s: &Snapshot) -> Result<(), SnapshotError> {
    type Rule = fn(f64) -> bool;
    if s.pos.is_empty() {
        return Err(invalid(path, "no particles (NumPart_ThisFile[0] = 0)".into()));
    }
    let bad = |object: String, value: f64, expected| SnapshotError::BadValue {
        path: path.to_path_buf(),
        object,
        value,
        expected,
    };
    // A run's last time comes from ticks and may exceed t_end = MAX_GYR by a rounding.
    if !(0.0..=crate::config::MAX_GYR * (1.0 + 1e-9)).contains(&s.time_gyr) {
        return Err(bad("/Header attribute Time".into(), s.time_gyr, "a time in [0, 100] (Gyr)"));
    }
    // The message above spells the bound out.
    const _: () = assert!(crate::config::MAX_GYR == 100.0);
    let finite: Rule = |x| x.is_finite();
    let non_negative: Rule = |x| x.is_finite() && x >= 0.0;
    let positive: Rule = |x| x.is_finite() && x > 0.0;
    // One value per row for the vectors: the first component if it is bad, else the second.
    let pairs = |v: &[[f64; 2]]| v.iter().map(|p| if finite(p[0]) { p[1] } else { p[0] }).collect::<Vec<f64>>();
    let (pos, vel) = (pairs(&s.pos), pairs(&s.vel));
    let columns: [(&str, &[f64], Rule, &str); 5] = [
        ("Coordinates", &pos, finite, "finite (kpc)"),
        ("Velocities", &vel, finite, "finite (km/s)"),
        ("Masses", &s.mass, non_negative, "finite and >= 0 (Msun)"),
        ("SmoothingLength", &s.h, positive, "finite and > 0 (kpc)"),
        ("Density", &s.density, non_negative, "finite and >= 0 (Msun/kpc^2)"),
    ];
    for (name, values, ok, expected) in columns {
        if let Some((i, &x)) = values.iter().enumerate().find(|(_, &x)| !ok(x)) {
            let id = s.ids.get(i).map_or(String::new(), |id| format!(" (particle ID {id})"));
            return Err(bad(format!("/PartType0/{name} row {i}{id}"), x, expected));
        }
    }
    if let Some(i) = (0..s.mass.len()).find(|&i| s.mass[i] > 0.0 && s.density.get(i) == Some(&0.0)) {
        let id = s.ids.get(i).map_or(String::new(), |id| format!(" (particle ID {id})"));
        return Err(bad(format!("/PartType0/Density row {i}{id}"), 0.0, "> 0 where the mass is > 0 (Msun/kpc^2)"));
    }
    // IDs follow particles through a run (inflow by ID, partners, restarts): each once.
    let mut ids: Vec<(u64, usize)> = s.ids.iter().copied().zip(0..).collect();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0].0 == w[1].0) {
        let (a, b) = (w[0].1.min(w[1].1), w[0].1.max(w[1].1));
        return Err(invalid(path, format!("/PartType0/ParticleIDs rows {a} and {b} share the ID {}", w[0].0)));
    }
    Ok(())
}
