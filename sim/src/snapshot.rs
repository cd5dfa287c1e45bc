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
//!   Verified here: its files are read back bit-exactly by itself (tests below) and by h5py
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

use std::collections::HashMap;
use std::fs;
use std::io::Write;
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use hdf5_pure::{AttrValue, DType, FileBuilder};
use thiserror::Error;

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
    #[error("{}: {object} is {value}, expected {expected}", path.display())]
    BadValue { path: PathBuf, object: String, value: f64, expected: &'static str },
}

/// `dir/snapshot_NNNN.hdf5`, numbered in time order from 0 (four digits, more past 9999).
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

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

/// Writes `snap` to `path` atomically: the file is built in memory, written to a hidden
/// temporary file in the same directory, fsynced, renamed over `path` and the directory fsynced.
/// On any failure the temporary file is removed and whatever stood at `path` stands unchanged.
pub fn write_snapshot(path: &Path, snap: &Snapshot) -> Result<(), SnapshotError> {
    write_snapshot_impl(path, snap, false)
}

fn write_snapshot_impl(path: &Path, snap: &Snapshot, fail_before_rename: bool) -> Result<(), SnapshotError> {
    validate(path, snap)?;
    let bytes = encode(path, snap)?;

    if path.file_name().is_none() {
        return Err(SnapshotError::Invalid { path: path.to_path_buf(), detail: "path has no file name".into() });
    }
    write_atomic(path, &bytes, fail_before_rename).map_err(|(op, source)| SnapshotError::Io {
        path: path.to_path_buf(),
        op,
        source,
    })
}

/// Writes `bytes` to `path` (which has a file name) atomically: to a hidden temporary file in the
/// same directory, fsynced, renamed over `path`, and the directory fsynced. On any failure the
/// temporary file is removed, whatever stood at `path` stands, and the error says which
/// operation failed. Used for snapshots and for the start of a run's log.
pub(crate) fn write_atomic(
    path: &Path,
    bytes: &[u8],
    fail_before_rename: bool,
) -> Result<(), (&'static str, std::io::Error)> {
    let io = |op: &'static str| move |e| (op, e);
    let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    remove_stale_temps(&dir, &file_name);

    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let tmp = dir.join(format!(
        "{}{}-{}",
        temp_stem(&file_name),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut f =
            fs::OpenOptions::new().write(true).create_new(true).open(&tmp).map_err(io("create temporary file"))?;
        f.write_all(bytes).map_err(io("write temporary file"))?;
        f.sync_all().map_err(io("fsync temporary file"))?;
        drop(f);
        if fail_before_rename {
            return Err(("rename (injected test failure)", std::io::Error::other("injected")));
        }
        fs::rename(&tmp, path).map_err(io("rename temporary file over"))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
        return result;
    }
    // Make the rename itself durable. Some filesystems refuse fsync on a directory; the data is
    // already safe then as far as that filesystem allows, so this is best effort.
    if let Ok(d) = fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Temporary files are `.<file name>.tmp-<pid>-<n>`: hidden, and never matching `snapshot_*.hdf5`.
const TMP_PREFIX: &str = ".";
const TMP_INFIX: &str = ".tmp-";

fn temp_stem(file_name: &str) -> String {
    format!("{TMP_PREFIX}{file_name}{TMP_INFIX}")
}

/// Removes temporary files for the same target left by a process that was killed mid-write.
fn remove_stale_temps(dir: &Path, file_name: &str) {
    let stem = temp_stem(file_name);
    if let Ok(entries) = fs::read_dir(dir) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(&stem) {
                let _ = fs::remove_file(e.path());
            }
        }
    }
}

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

/// What every snapshot holds, written or read: at least one particle, a finite time ≥ 0, finite
/// coordinates and velocities, masses and surface densities finite and ≥ 0, smoothing lengths
/// finite and > 0. The analysis divides by h and weighs by mass and a restart starts from these,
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
    if !(s.time_gyr.is_finite() && s.time_gyr >= 0.0) {
        return Err(bad("/Header attribute Time".into(), s.time_gyr, "a finite time >= 0 (Gyr)"));
    }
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
    // IDs follow particles through a run (inflow by ID, partners, restarts): each once.
    let mut ids: Vec<(u64, usize)> = s.ids.iter().copied().zip(0..).collect();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0].0 == w[1].0) {
        let (a, b) = (w[0].1.min(w[1].1), w[0].1.max(w[1].1));
        return Err(invalid(path, format!("/PartType0/ParticleIDs rows {a} and {b} share the ID {}", w[0].0)));
    }
    Ok(())
}

/// The side of the smallest square centred on the origin that holds every particle, rounded up to
/// a whole kpc (at least 1 kpc).
fn box_size(pos: &[[f64; 2]]) -> f64 {
    let m = pos.iter().flat_map(|p| p.iter()).filter(|x| x.is_finite()).fold(0.0_f64, |m, x| m.max(x.abs()));
    (2.0 * m).ceil().max(1.0)
}

fn encode(path: &Path, s: &Snapshot) -> Result<Vec<u8>, SnapshotError> {
    let n = s.pos.len() as u64;
    let mut b = FileBuilder::new();

    let mut header = b.create_group("Header");
    let mut npart = [0i64; 6];
    npart[0] = n as i64;
    let mut low = [0u32; 6];
    low[0] = (n & 0xffff_ffff) as u32;
    let mut high = [0u32; 6];
    high[0] = (n >> 32) as u32;
    header.set_attr("NumPart_ThisFile", AttrValue::I64Array(npart.to_vec()));
    header.set_attr("NumPart_Total", AttrValue::U32Array(low.to_vec()));
    header.set_attr("NumPart_Total_HighWord", AttrValue::U32Array(high.to_vec()));
    header.set_attr("MassTable", AttrValue::F64Array(vec![0.0; 6]));
    header.set_attr("Time", AttrValue::F64(s.time_gyr));
    header.set_attr("Redshift", AttrValue::F64(0.0));
    header.set_attr("NumFilesPerSnapshot", AttrValue::I32(1));
    header.set_attr("BoxSize", AttrValue::F64(box_size(&s.pos)));
    header.set_attr("Dimension", AttrValue::I32(2));
    header.set_attr("Omega0", AttrValue::F64(0.0));
    header.set_attr("OmegaLambda", AttrValue::F64(0.0));
    header.set_attr("HubbleParam", AttrValue::F64(1.0));
    for flag in ["Flag_Sfr", "Flag_Cooling", "Flag_StellarAge", "Flag_Metals", "Flag_Feedback", "Flag_Entropy_ICs"] {
        header.set_attr(flag, AttrValue::I32(0));
    }
    header.set_attr("Flag_DoublePrecision", AttrValue::I32(1));
    header.set_attr("Code", AttrValue::VarLenString("barflow".into()));
    header.set_attr("Barflow_FormatVersion", AttrValue::I64(FORMAT_VERSION));
    let param_names: Vec<String> = s.parameters.iter().map(|(k, _)| k.clone()).collect();
    if !param_names.is_empty() {
        header.set_attr(PARAM_ORDER, AttrValue::VarLenStringArray(param_names));
    }
    let extra_names: Vec<String> = s.extra.iter().map(|(k, _)| k.clone()).collect();
    if !extra_names.is_empty() {
        header.set_attr(EXTRA_ORDER, AttrValue::VarLenStringArray(extra_names));
    }
    b.add_group(header.finish());

    let mut gas = b.create_group("PartType0");
    let xyz = |v: &[[f64; 2]]| v.iter().flat_map(|p| [p[0], p[1], 0.0]).collect::<Vec<f64>>();
    gas.create_dataset("Coordinates").with_f64_data(&xyz(&s.pos)).with_shape(&[n, 3]);
    gas.create_dataset("Velocities").with_f64_data(&xyz(&s.vel)).with_shape(&[n, 3]);
    gas.create_dataset("Masses").with_f64_data(&s.mass).with_shape(&[n]);
    gas.create_dataset("SmoothingLength").with_f64_data(&s.h).with_shape(&[n]);
    gas.create_dataset("Density").with_f64_data(&s.density).with_shape(&[n]);
    gas.create_dataset("ParticleIDs").with_u64_data(&s.ids).with_shape(&[n]);
    for (name, v) in &s.extra {
        gas.create_dataset(name).with_f64_data(v).with_shape(&[n]);
    }
    b.add_group(gas.finish());

    let mut params = b.create_group("Parameters");
    params.set_attr(RUN_TOML, AttrValue::VarLenString(s.run_toml.clone()));
    params.set_attr(MODEL_TOML, AttrValue::VarLenString(s.model_toml.clone()));
    for (name, v) in &s.parameters {
        let a = match v {
            ParamValue::Float(x) => AttrValue::F64(*x),
            ParamValue::Int(i) => AttrValue::I64(*i),
            ParamValue::Bool(t) => AttrValue::U8(u8::from(*t)),
            ParamValue::Str(t) => AttrValue::VarLenString(t.clone()),
        };
        params.set_attr(name, a);
    }
    b.add_group(params.finish());

    let mut units = b.create_group("Units");
    units.set_attr("Unit length in cgs (U_L)", AttrValue::F64(KPC_CM));
    units.set_attr("Unit mass in cgs (U_M)", AttrValue::F64(MSUN_G));
    units.set_attr("Unit velocity in cgs (U_V)", AttrValue::F64(KMS_CMS));
    units.set_attr("Unit time in cgs (U_t)", AttrValue::F64(KPC_CM / KMS_CMS));
    units.set_attr("Unit current in cgs (U_I)", AttrValue::F64(1.0));
    units.set_attr("Unit temperature in cgs (U_T)", AttrValue::F64(1.0));
    let text = [
        ("Coordinates", "kpc"),
        ("Velocities", "km/s"),
        ("Masses", "Msun"),
        ("SmoothingLength", "kpc"),
        ("Density", "Msun/kpc^2 (surface density Sigma, 2D)"),
        ("Time", "Gyr (not U_t)"),
        ("BoxSize", "kpc"),
    ];
    for (k, v) in text {
        units.set_attr(k, AttrValue::VarLenString(v.into()));
    }
    b.add_group(units.finish());

    b.finish().map_err(|e| invalid(path, format!("HDF5 encoder refused the snapshot: {e}")))
}

// ---------------------------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------------------------

const SIGNATURE: [u8; 8] = [0x89, b'H', b'D', b'F', b'\r', b'\n', 0x1a, b'\n'];

/// Reads a snapshot written by [`write_snapshot`] back exactly (f64 bit for bit). Also reads
/// single-file GADGET/SWIFT-like files that have the required datasets; `/Parameters` and
/// `/Units` are optional then. Never panics, whatever the bytes.
pub fn read_snapshot(path: &Path) -> Result<Snapshot, SnapshotError> {
    let bytes = fs::read(path).map_err(|source| SnapshotError::Io { path: path.to_path_buf(), op: "read", source })?;
    precheck(path, &bytes)?;
    match panic::catch_unwind(AssertUnwindSafe(|| decode(path, bytes))) {
        Ok(r) => r,
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            Err(corrupt(path, format!("the HDF5 parser failed ({msg})")))
        }
    }
}

fn corrupt(path: &Path, detail: String) -> SnapshotError {
    SnapshotError::Corrupt { path: path.to_path_buf(), detail }
}

/// Signature and superblock checks before the crate parses anything: empty, not HDF5, truncated.
fn precheck(path: &Path, bytes: &[u8]) -> Result<(), SnapshotError> {
    let size = bytes.len() as u64;
    if bytes.is_empty() {
        return Err(SnapshotError::Empty { path: path.to_path_buf() });
    }
    let truncated = |needed: u64| SnapshotError::Truncated { path: path.to_path_buf(), size, needed };
    if bytes.len() < SIGNATURE.len() {
        return Err(if SIGNATURE.starts_with(bytes) { truncated(SIGNATURE.len() as u64) } else { not_hdf5(path) });
    }
    // The signature stands at 0, 512, 1024, 2048, ... (after a user block).
    let mut at = 0usize;
    let sb = loop {
        if bytes.len() >= at + 8 && bytes[at..at + 8] == SIGNATURE {
            break at;
        }
        at = if at == 0 { 512 } else { at * 2 };
        if at + 8 > bytes.len() {
            return Err(not_hdf5(path));
        }
    };
    let rest = &bytes[sb..];
    let need = |n: usize| if rest.len() < n { Err(truncated((sb + n) as u64)) } else { Ok(()) };
    need(9)?;
    let version = rest[8];
    // (size of offsets position, first address position) by superblock version.
    let (so_at, addr_at) = match version {
        0 => (13, 24),
        1 => (13, 28),
        2 | 3 => (9, 12),
        v => return Err(corrupt(path, format!("unknown superblock version {v}"))),
    };
    need(so_at + 1)?;
    let so = rest[so_at] as usize;
    if !matches!(so, 2 | 4 | 8) {
        return Err(corrupt(path, format!("size of offsets {so} in the superblock")));
    }
    // Base address, then (v0/1: free-space, v2/3: extension) address, then end-of-file address.
    need(addr_at + 3 * so)?;
    let read_addr = |pos: usize| rest[pos..pos + so].iter().rev().fold(0u64, |a, &b| (a << 8) | b as u64);
    let undefined = |v: u64| v == u64::MAX >> (64 - 8 * so as u32);
    let base = read_addr(addr_at);
    let eof = read_addr(addr_at + 2 * so);
    if !undefined(eof) {
        let base = if undefined(base) { 0 } else { base };
        let needed = base.saturating_add(eof);
        if needed > size {
            return Err(truncated(needed));
        }
    }
    Ok(())
}

fn not_hdf5(path: &Path) -> SnapshotError {
    SnapshotError::NotHdf5 { path: path.to_path_buf() }
}

struct Reader<'a> {
    path: &'a Path,
    file: hdf5_pure::File,
}

impl Reader<'_> {
    fn fmt_err(&self, what: &str, e: hdf5_pure::Error) -> SnapshotError {
        corrupt(self.path, format!("{what}: {e}"))
    }

    fn group(&self, name: &str) -> Result<Option<hdf5_pure::Group>, SnapshotError> {
        let names = self.file.root().groups().map_err(|e| self.fmt_err("listing groups of /", e))?;
        if !names.iter().any(|g| g == name) {
            return Ok(None);
        }
        self.file.group(name).map(Some).map_err(|e| self.fmt_err(&format!("opening /{name}"), e))
    }

    fn require_group(&self, name: &str) -> Result<hdf5_pure::Group, SnapshotError> {
        self.group(name)?
            .ok_or_else(|| SnapshotError::MissingGroup { path: self.path.to_path_buf(), group: format!("/{name}") })
    }

    fn attrs(&self, g: &hdf5_pure::Group, name: &str) -> Result<HashMap<String, AttrValue>, SnapshotError> {
        g.attrs().map_err(|e| self.fmt_err(&format!("reading the attributes of /{name}"), e))
    }

    fn missing_attr(&self, object: &str, attribute: &str) -> SnapshotError {
        SnapshotError::MissingAttribute {
            path: self.path.to_path_buf(),
            object: object.into(),
            attribute: attribute.into(),
        }
    }

    fn wrong_type(&self, object: String, expected: &str, found: String) -> SnapshotError {
        SnapshotError::WrongType { path: self.path.to_path_buf(), object, expected: expected.into(), found }
    }

    /// Opens `/PartType0/<name>`, checks its type class and returns (shape, dataset).
    fn dataset(
        &self,
        gas: &hdf5_pure::Group,
        names: &[String],
        name: &str,
        want_float: bool,
    ) -> Result<Option<(Vec<u64>, hdf5_pure::Dataset)>, SnapshotError> {
        let full = format!("/PartType0/{name}");
        if !names.iter().any(|d| d == name) {
            return Ok(None);
        }
        let ds = gas.dataset(name).map_err(|e| self.fmt_err(&format!("opening {full}"), e))?;
        let shape = ds.shape().map_err(|e| self.fmt_err(&format!("reading the shape of {full}"), e))?;
        let dt = ds.dtype().map_err(|e| self.fmt_err(&format!("reading the type of {full}"), e))?;
        let ok = if want_float {
            matches!(dt, DType::F64 | DType::F32)
        } else {
            matches!(dt, DType::U64 | DType::U32 | DType::I64 | DType::I32)
        };
        if !ok {
            let expected = if want_float { "a floating-point type (f64)" } else { "an integer type (u64)" };
            return Err(self.wrong_type(full, expected, dt.to_string()));
        }
        Ok(Some((shape, ds)))
    }

    fn read_f64(&self, ds: &hdf5_pure::Dataset, name: &str) -> Result<Vec<f64>, SnapshotError> {
        ds.read_f64().map_err(|e| self.fmt_err(&format!("reading /PartType0/{name}"), e))
    }
}

fn wrong_shape(path: &Path, name: &str, expected: String, found: Vec<u64>) -> SnapshotError {
    SnapshotError::WrongShape { path: path.to_path_buf(), object: format!("/PartType0/{name}"), expected, found }
}

fn decode(path: &Path, bytes: Vec<u8>) -> Result<Snapshot, SnapshotError> {
    let file = hdf5_pure::File::from_bytes(bytes).map_err(|e| corrupt(path, e.to_string()))?;
    let r = Reader { path, file };

    // /Header
    let header = r.require_group("Header")?;
    let hattrs = r.attrs(&header, "Header")?;
    let get = |name: &str| hattrs.get(name).ok_or_else(|| r.missing_attr("/Header", name));
    let time_gyr = get("Time")?
        .as_f64()
        .ok_or_else(|| r.wrong_type("/Header attribute Time".into(), "a float", format!("{:?}", hattrs["Time"])))?;
    let npart = get("NumPart_ThisFile")?;
    let n_header = attr_ints(npart).and_then(|v| v.first().copied()).ok_or_else(|| {
        r.wrong_type("/Header attribute NumPart_ThisFile".into(), "an integer array", format!("{npart:?}"))
    })?;
    // A newer barflow may lay the file out otherwise; files of other codes carry no version.
    if let Some(v) = hattrs.get("Barflow_FormatVersion").and_then(|a| a.as_i64()) {
        if v > FORMAT_VERSION {
            return Err(invalid(
                path,
                format!(
                    "Barflow_FormatVersion = {v}: written by a newer barflow (this one reads up to {FORMAT_VERSION})"
                ),
            ));
        }
    }
    if let Some(files) = hattrs.get("NumFilesPerSnapshot").and_then(|a| a.as_i64()) {
        if files > 1 {
            return Err(invalid(path, format!("NumFilesPerSnapshot = {files}; only single-file snapshots are read")));
        }
    }
    let mass_table_gas = hattrs.get("MassTable").and_then(attr_floats).and_then(|v| v.first().copied());
    let strings = |name: &str| -> Result<Option<Vec<String>>, SnapshotError> {
        match hattrs.get(name) {
            None => Ok(None),
            Some(a) => a.as_strings().map(|s| Some(s.to_vec())).ok_or_else(|| {
                r.wrong_type(format!("/Header attribute {name}"), "an array of strings", format!("{a:?}"))
            }),
        }
    };
    let param_order = strings(PARAM_ORDER)?;
    let extra_order = strings(EXTRA_ORDER)?;

    // /PartType0
    let gas = r.require_group("PartType0")?;
    let names = gas.datasets().map_err(|e| r.fmt_err("listing the datasets of /PartType0", e))?;
    let missing =
        |name: &str| SnapshotError::MissingDataset { path: path.to_path_buf(), dataset: format!("/PartType0/{name}") };

    let (cshape, cds) = r.dataset(&gas, &names, "Coordinates", true)?.ok_or_else(|| missing("Coordinates"))?;
    if cshape.len() != 2 || !(cshape[1] == 2 || cshape[1] == 3) {
        return Err(wrong_shape(path, "Coordinates", "N×3 (or N×2)".into(), cshape));
    }
    let n = cshape[0];
    if u64::try_from(n_header).ok() != Some(n) {
        return Err(invalid(
            path,
            format!("/Header NumPart_ThisFile[0] = {n_header} but /PartType0/Coordinates has {n} rows"),
        ));
    }
    let n_us = usize::try_from(n).map_err(|_| invalid(path, format!("{n} particles do not fit in memory")))?;
    let pairs = |flat: Vec<f64>, cols: u64| -> Vec<[f64; 2]> {
        flat.chunks_exact(cols as usize).map(|c| [c[0], c[1]]).collect()
    };
    let pos = pairs(r.read_f64(&cds, "Coordinates")?, cshape[1]);

    let (vshape, vds) = r.dataset(&gas, &names, "Velocities", true)?.ok_or_else(|| missing("Velocities"))?;
    if vshape.len() != 2 || vshape[0] != n || !(vshape[1] == 2 || vshape[1] == 3) {
        return Err(wrong_shape(path, "Velocities", format!("{n}×3 (or {n}×2)"), vshape));
    }
    let vel = pairs(r.read_f64(&vds, "Velocities")?, vshape[1]);

    let column = |name: &str| -> Result<Option<Vec<f64>>, SnapshotError> {
        match r.dataset(&gas, &names, name, true)? {
            None => Ok(None),
            Some((shape, ds)) => {
                if !(shape == [n] || shape == [n, 1]) {
                    return Err(wrong_shape(path, name, format!("[{n}]"), shape));
                }
                r.read_f64(&ds, name).map(Some)
            }
        }
    };
    let mass = match column("Masses")? {
        Some(m) => m,
        None => match mass_table_gas {
            Some(m) if m > 0.0 => vec![m; n_us],
            _ => return Err(missing("Masses")),
        },
    };
    let h = column("SmoothingLength")?.ok_or_else(|| missing("SmoothingLength"))?;
    let density = column("Density")?.ok_or_else(|| missing("Density"))?;

    let (ishape, ids_ds) = r.dataset(&gas, &names, "ParticleIDs", false)?.ok_or_else(|| missing("ParticleIDs"))?;
    if ishape != [n] {
        return Err(wrong_shape(path, "ParticleIDs", format!("[{n}]"), ishape));
    }
    let ids = ids_ds.read_u64().map_err(|e| r.fmt_err("reading /PartType0/ParticleIDs", e))?;

    let extra_names: Vec<String> = match extra_order {
        Some(v) => v,
        None => {
            let mut v: Vec<String> =
                names.iter().filter(|d| !STANDARD_DATASETS.contains(&d.as_str())).cloned().collect();
            v.sort();
            v
        }
    };
    let mut extra = Vec::with_capacity(extra_names.len());
    for name in extra_names {
        let v = column(&name)?.ok_or_else(|| missing(&name))?;
        extra.push((name, v));
    }

    for (name, len) in [("Masses", mass.len()), ("SmoothingLength", h.len()), ("Density", density.len())] {
        if len != n_us {
            return Err(corrupt(path, format!("/PartType0/{name} gave {len} values, expected {n}")));
        }
    }
    if pos.len() != n_us || vel.len() != n_us || ids.len() != n_us {
        return Err(corrupt(path, "a /PartType0 dataset gave fewer values than its shape".into()));
    }

    // /Parameters (optional for files not written by barflow)
    let mut run_toml = String::new();
    let mut model_toml = String::new();
    let mut parameters = Vec::new();
    if let Some(pg) = r.group("Parameters")? {
        let mut pattrs = r.attrs(&pg, "Parameters")?;
        let take_str = |name: &str, pattrs: &mut HashMap<String, AttrValue>| match pattrs.remove(name) {
            None => Ok(String::new()),
            Some(a) => a
                .as_str()
                .map(str::to_owned)
                .ok_or_else(|| r.wrong_type(format!("/Parameters attribute {name}"), "a string", format!("{a:?}"))),
        };
        run_toml = take_str(RUN_TOML, &mut pattrs)?;
        model_toml = take_str(MODEL_TOML, &mut pattrs)?;
        let order = match param_order {
            Some(v) => v,
            None => {
                let mut v: Vec<String> = pattrs.keys().cloned().collect();
                v.sort();
                v
            }
        };
        for name in order {
            let a = pattrs.remove(&name).ok_or_else(|| r.missing_attr("/Parameters", &name))?;
            let v = param_value(&a).ok_or_else(|| {
                r.wrong_type(format!("/Parameters attribute {name}"), "a scalar or string", format!("{a:?}"))
            })?;
            parameters.push((name, v));
        }
    } else if param_order.is_some() {
        return Err(SnapshotError::MissingGroup { path: path.to_path_buf(), group: "/Parameters".into() });
    }

    let snap = Snapshot { time_gyr, pos, vel, mass, h, density, ids, extra, run_toml, model_toml, parameters };
    check_values(path, &snap)?;
    Ok(snap)
}

fn attr_ints(a: &AttrValue) -> Option<Vec<i64>> {
    Some(match a {
        AttrValue::I64Array(v) => v.clone(),
        AttrValue::I32Array(v) => v.iter().map(|&x| x as i64).collect(),
        AttrValue::U32Array(v) => v.iter().map(|&x| x as i64).collect(),
        AttrValue::U64Array(v) => v.iter().map(|&x| i64::try_from(x).ok()).collect::<Option<_>>()?,
        other => vec![other.as_i64()?],
    })
}

fn attr_floats(a: &AttrValue) -> Option<Vec<f64>> {
    Some(match a {
        AttrValue::F64Array(v) => v.clone(),
        AttrValue::F32Array(v) => v.iter().map(|&x| x as f64).collect(),
        other => vec![other.as_f64()?],
    })
}

fn param_value(a: &AttrValue) -> Option<ParamValue> {
    Some(match a {
        AttrValue::F64(x) => ParamValue::Float(*x),
        AttrValue::F32(x) => ParamValue::Float(*x as f64),
        AttrValue::U8(0) => ParamValue::Bool(false),
        AttrValue::U8(1) => ParamValue::Bool(true),
        AttrValue::I8(_)
        | AttrValue::I16(_)
        | AttrValue::I32(_)
        | AttrValue::I64(_)
        | AttrValue::U8(_)
        | AttrValue::U16(_)
        | AttrValue::U32(_)
        | AttrValue::U64(_) => ParamValue::Int(a.as_i64()?),
        other => ParamValue::Str(other.as_str()?.to_owned()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A per-test scratch directory under the target dir's tmp (removed at the end of the test).
    struct Scratch(PathBuf);
    impl Scratch {
        fn new(name: &str) -> Self {
            let d = std::env::temp_dir().join(format!("barflow-snap-{}-{name}", std::process::id()));
            let _ = fs::remove_dir_all(&d);
            fs::create_dir_all(&d).unwrap();
            Scratch(d)
        }
    }
    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn snapshots_are_listed_by_number() {
        let d = Scratch::new("list");
        for name in ["snapshot_10000.hdf5", "snapshot_9999.hdf5", "snapshot_0002.hdf5", "log.csv", "snapshot_x.hdf5"] {
            fs::write(d.0.join(name), "").unwrap();
        }
        let names: Vec<String> =
            list_snapshots(&d.0).iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
        assert_eq!(names, ["snapshot_0002.hdf5", "snapshot_9999.hdf5", "snapshot_10000.hdf5"]);
        assert_eq!(snapshot_path(&d.0, 10000), d.0.join("snapshot_10000.hdf5"));
        assert!(list_snapshots(&d.0.join("missing")).is_empty());
    }

    /// xorshift64*: reproducible random bits without a dependency.
    struct Rng(u64);
    impl Rng {
        fn bits(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }
        /// Any non-NaN f64, drawn from all bit patterns (subnormals, ±0, ±inf included).
        fn f64(&mut self) -> f64 {
            loop {
                let x = f64::from_bits(self.bits());
                if !x.is_nan() {
                    return x;
                }
            }
        }
        /// Any finite f64 (subnormals and ±0 included).
        fn finite(&mut self) -> f64 {
            loop {
                let x = self.f64();
                if x.is_finite() {
                    return x;
                }
            }
        }
    }

    /// `n` particles whose values exercise every bit a valid snapshot may hold: any finite
    /// coordinates and velocities, masses and densities any finite value ≥ 0 (+0 and subnormals
    /// included), h any finite value > 0; the extra datasets take any non-NaN value.
    fn sample(n: usize, seed: u64) -> Snapshot {
        let mut r = Rng(seed | 1);
        let mut pair = || [r.finite(), r.finite()];
        let pos: Vec<[f64; 2]> = (0..n).map(|_| pair()).collect();
        let vel: Vec<[f64; 2]> = (0..n).map(|_| pair()).collect();
        let mut r = Rng(seed.wrapping_mul(7) | 1);
        let col = |r: &mut Rng, f: fn(f64) -> f64| (0..n).map(|_| f(r.finite())).collect::<Vec<f64>>();
        let mass = col(&mut r, f64::abs);
        let h = col(&mut r, |x| if x == 0.0 { f64::MIN_POSITIVE } else { x.abs() });
        let density = col(&mut r, f64::abs);
        let ids = (0..n).map(|_| r.bits()).collect();
        let any = |r: &mut Rng| (0..n).map(|_| r.f64()).collect::<Vec<f64>>();
        let extra = vec![("InternalEnergy_dummy".to_string(), any(&mut r)), ("TimeBin".to_string(), any(&mut r))];
        let mut run_toml = String::from("model = \"../models/S.toml\"   # relative\nsound_speed = 15.0\n");
        run_toml.push_str("name = 'it''s \"quoted\"'\n[output]\nevery = 0.05\n\ttab = \"\\n not a newline\"\n");
        for i in 0..3000 {
            run_toml.push_str(&format!("key_{i} = \"value with ünïcödé ☉ {i}\"\n"));
        }
        let model_toml = "[bar]\nkind = \"ferrers\"\nomega_p = 40.0\n".repeat(2000);
        let parameters = vec![
            ("sound_speed".into(), ParamValue::Float(15.0)),
            ("particles".into(), ParamValue::Int(20000)),
            ("point_symmetry".into(), ParamValue::Bool(true)),
            ("balsara".into(), ParamValue::Bool(false)),
            ("model".into(), ParamValue::Str("../models/S.toml \"q\"\nline2".into())),
            ("recycling.alpha".into(), ParamValue::Float(-0.0)),
            ("big".into(), ParamValue::Int(i64::MIN)),
            ("empty".into(), ParamValue::Str(String::new())),
            ("a".into(), ParamValue::Float(f64::MIN_POSITIVE / 3.0)),
        ];
        Snapshot {
            time_gyr: 0.123_456_789_012_345_67,
            pos,
            vel,
            mass,
            h,
            density,
            ids,
            extra,
            run_toml,
            model_toml,
            parameters,
        }
    }

    fn assert_bit_exact(a: &Snapshot, b: &Snapshot) {
        assert_eq!(a.time_gyr.to_bits(), b.time_gyr.to_bits());
        let bits2 = |v: &[[f64; 2]]| v.iter().flat_map(|p| [p[0].to_bits(), p[1].to_bits()]).collect::<Vec<_>>();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits2(&a.pos), bits2(&b.pos));
        assert_eq!(bits2(&a.vel), bits2(&b.vel));
        assert_eq!(bits(&a.mass), bits(&b.mass));
        assert_eq!(bits(&a.h), bits(&b.h));
        assert_eq!(bits(&a.density), bits(&b.density));
        assert_eq!(a.extra.len(), b.extra.len());
        for ((na, va), (nb, vb)) in a.extra.iter().zip(&b.extra) {
            assert_eq!(na, nb);
            assert_eq!(bits(va), bits(vb));
        }
        assert_eq!(a.ids, b.ids);
        assert_eq!(a.run_toml, b.run_toml);
        assert_eq!(a.model_toml, b.model_toml);
        assert_eq!(a.parameters.len(), b.parameters.len());
        for ((ka, va), (kb, vb)) in a.parameters.iter().zip(&b.parameters) {
            assert_eq!(ka, kb);
            match (va, vb) {
                (ParamValue::Float(x), ParamValue::Float(y)) => assert_eq!(x.to_bits(), y.to_bits()),
                _ => assert_eq!(va, vb),
            }
        }
        assert_eq!(a, b);
    }

    #[test]
    fn path_numbering() {
        assert_eq!(snapshot_path(Path::new("out"), 0), Path::new("out/snapshot_0000.hdf5"));
        assert_eq!(snapshot_path(Path::new("out"), 42), Path::new("out/snapshot_0042.hdf5"));
        assert_eq!(snapshot_path(Path::new("/a/b"), 12345), Path::new("/a/b/snapshot_12345.hdf5"));
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let d = Scratch::new("roundtrip");
        for (n, seed) in [(1usize, 5u64), (2, 3), (20000, 11)] {
            let s = sample(n, seed);
            let p = snapshot_path(&d.0, n);
            write_snapshot(&p, &s).unwrap();
            let back = read_snapshot(&p).unwrap();
            assert_bit_exact(&s, &back);
        }
    }

    #[test]
    fn round_trip_point_symmetric_partners_and_no_extras() {
        let d = Scratch::new("partners");
        let mut s = Snapshot { time_gyr: 0.6, ..Default::default() };
        for i in 0..500u64 {
            let phi = i as f64 * 0.1;
            let r = 0.01 + i as f64 * 0.012;
            let p = [r * phi.cos(), r * phi.sin()];
            let v = [-200.0 * phi.sin(), 200.0 * phi.cos()];
            // the integrated particle and its partner at −r with −v
            s.pos.extend([p, [-p[0], -p[1]]]);
            s.vel.extend([v, [-v[0], -v[1]]]);
            s.mass.extend([1.0e4 / 3.0; 2]);
            s.h.extend([0.05 + r * 1e-3; 2]);
            s.density.extend([1.0e6 * (1.0 + r).recip(); 2]);
            s.ids.extend([2 * i, 2 * i + 1]);
        }
        let p = d.0.join("snapshot_0012.hdf5");
        write_snapshot(&p, &s).unwrap();
        let back = read_snapshot(&p).unwrap();
        assert_bit_exact(&s, &back);
        // deterministic: the same snapshot gives the same bytes
        let first = fs::read(&p).unwrap();
        write_snapshot(&p, &s).unwrap();
        assert_eq!(first, fs::read(&p).unwrap());
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn atomic_write_leaves_no_temp_and_keeps_the_good_snapshot() {
        let d = Scratch::new("atomic");
        let p = snapshot_path(&d.0, 3);
        let good = sample(100, 17);
        write_snapshot(&p, &good).unwrap();
        assert_eq!(leftovers(&d.0), ["snapshot_0003.hdf5"]);
        let good_bytes = fs::read(&p).unwrap();

        // Overwriting with a new snapshot replaces it whole.
        let newer = sample(50, 19);
        write_snapshot(&p, &newer).unwrap();
        assert_bit_exact(&newer, &read_snapshot(&p).unwrap());
        write_snapshot(&p, &good).unwrap();

        // A failure after the temporary file is complete but before the rename.
        let err = write_snapshot_impl(&p, &newer, true).unwrap_err();
        assert!(matches!(err, SnapshotError::Io { .. }), "{err}");
        assert_eq!(leftovers(&d.0), ["snapshot_0003.hdf5"]);
        assert_eq!(fs::read(&p).unwrap(), good_bytes);

        // An invalid snapshot is refused before any file is touched.
        let mut bad = newer.clone();
        bad.mass.pop();
        let err = write_snapshot(&p, &bad).unwrap_err();
        assert!(matches!(err, SnapshotError::Invalid { .. }), "{err}");
        assert!(err.to_string().contains("snapshot_0003.hdf5") && err.to_string().contains("mass"), "{err}");
        assert_eq!(fs::read(&p).unwrap(), good_bytes);

        // A target that cannot be replaced (a directory stands there): the rename fails for real.
        let blocked = snapshot_path(&d.0, 4);
        fs::create_dir(&blocked).unwrap();
        fs::write(blocked.join("keep"), b"x").unwrap();
        let err = write_snapshot(&blocked, &good).unwrap_err();
        assert!(matches!(err, SnapshotError::Io { .. }), "{err}");
        assert!(blocked.join("keep").exists());
        assert_eq!(leftovers(&d.0), ["snapshot_0003.hdf5", "snapshot_0004.hdf5"]);

        // A directory that does not exist.
        let err = write_snapshot(&d.0.join("no/such/dir/snapshot_0000.hdf5"), &good).unwrap_err();
        assert!(matches!(err, SnapshotError::Io { .. }), "{err}");

        // A stale temporary file from a killed writer is cleaned up by the next write.
        let stale = d.0.join(".snapshot_0003.hdf5.tmp-99999-0");
        fs::write(&stale, b"half a file").unwrap();
        write_snapshot(&p, &good).unwrap();
        assert!(!stale.exists());
        assert_eq!(fs::read(&p).unwrap(), good_bytes);
    }

    #[test]
    fn bad_names_are_refused() {
        let d = Scratch::new("names");
        let p = d.0.join("x.hdf5");
        let mut s = sample(3, 23);
        s.extra.push(("Masses".into(), vec![0.0; 3]));
        assert!(matches!(write_snapshot(&p, &s), Err(SnapshotError::Invalid { .. })));
        let mut s = sample(3, 23);
        s.extra.push(("a/b".into(), vec![0.0; 3]));
        assert!(matches!(write_snapshot(&p, &s), Err(SnapshotError::Invalid { .. })));
        let mut s = sample(3, 23);
        s.parameters.push(("run_toml".into(), ParamValue::Int(1)));
        assert!(matches!(write_snapshot(&p, &s), Err(SnapshotError::Invalid { .. })));
        assert!(!p.exists());
    }

    fn read_err(path: &Path) -> SnapshotError {
        read_snapshot(path).expect_err("expected an error")
    }

    #[test]
    fn empty_text_and_missing_files() {
        let d = Scratch::new("junk");
        let empty = d.0.join("empty.hdf5");
        fs::write(&empty, b"").unwrap();
        let e = read_err(&empty);
        assert!(matches!(e, SnapshotError::Empty { .. }), "{e}");
        assert!(e.to_string().contains("empty.hdf5"));

        let text = d.0.join("notes.hdf5");
        fs::write(&text, "this is a text file\nnot HDF5 at all\n".repeat(100)).unwrap();
        let e = read_err(&text);
        assert!(matches!(e, SnapshotError::NotHdf5 { .. }), "{e}");
        assert!(e.to_string().contains("notes.hdf5") && e.to_string().contains("not an HDF5 file"));

        let short = d.0.join("short.hdf5");
        fs::write(&short, b"hi").unwrap();
        assert!(matches!(read_err(&short), SnapshotError::NotHdf5 { .. }));

        let e = read_err(&d.0.join("absent.hdf5"));
        assert!(matches!(e, SnapshotError::Io { .. }), "{e}");
        assert!(e.to_string().contains("absent.hdf5"));

        // A directory is not a file either.
        assert!(matches!(read_err(&d.0), SnapshotError::Io { .. }));
    }

    #[test]
    fn truncated_copies_are_reported_as_truncated() {
        let d = Scratch::new("trunc");
        let p = d.0.join("good.hdf5");
        write_snapshot(&p, &sample(300, 29)).unwrap();
        let bytes = fs::read(&p).unwrap();
        let len = bytes.len();
        let cuts = [1, 4, 8, 9, 12, 20, 40, 47, 48, 100, 1000, len / 3, len / 2, len - 4096, len - 17, len - 1];
        for cut in cuts {
            let t = d.0.join(format!("cut_{cut}.hdf5"));
            fs::write(&t, &bytes[..cut]).unwrap();
            let e = read_err(&t);
            assert!(matches!(e, SnapshotError::Truncated { .. }), "cut at {cut} of {len}: {e}");
            assert!(e.to_string().contains(&format!("cut_{cut}.hdf5")), "{e}");
        }
    }

    #[test]
    fn corrupted_bytes_never_panic() {
        let d = Scratch::new("flip");
        let p = d.0.join("good.hdf5");
        write_snapshot(&p, &sample(40, 31)).unwrap();
        let bytes = fs::read(&p).unwrap();
        let t = d.0.join("flipped.hdf5");
        let mut r = Rng(12345);
        // Flip bytes all over the metadata (the first few KiB) and some in the data.
        for k in 0..300 {
            let mut b = bytes.clone();
            let at = if k % 3 == 0 { (r.bits() as usize) % b.len() } else { (r.bits() as usize) % b.len().min(4096) };
            b[at] ^= (r.bits() as u8) | 1;
            fs::write(&t, &b).unwrap();
            // Any Ok or Err is fine; a panic fails the test.
            let _ = read_snapshot(&t);
        }
    }

    /// Writes a valid HDF5 file shaped like a snapshot but with one thing removed or changed.
    fn write_variant(path: &Path, edit: impl FnOnce(&mut FileBuilder)) {
        let mut b = FileBuilder::new();
        edit(&mut b);
        fs::write(path, b.finish().unwrap()).unwrap();
    }

    fn header(b: &mut FileBuilder, n: i64, time: bool) {
        let mut h = b.create_group("Header");
        h.set_attr("NumPart_ThisFile", AttrValue::I64Array(vec![n, 0, 0, 0, 0, 0]));
        if time {
            h.set_attr("Time", AttrValue::F64(0.1));
        }
        b.add_group(h.finish());
    }

    fn gas(b: &mut FileBuilder, n: u64, coords: Option<u64>, skip: &str) {
        let mut g = b.create_group("PartType0");
        if let Some(cols) = coords {
            g.create_dataset("Coordinates").with_f64_data(&vec![0.5; (n * cols) as usize]).with_shape(&[n, cols]);
        }
        g.create_dataset("Velocities").with_f64_data(&vec![1.0; (n * 3) as usize]).with_shape(&[n, 3]);
        for name in ["Masses", "SmoothingLength", "Density"] {
            if name != skip {
                g.create_dataset(name).with_f64_data(&vec![2.0; n as usize]).with_shape(&[n]);
            }
        }
        g.create_dataset("ParticleIDs").with_u64_data(&(0..n).collect::<Vec<u64>>()).with_shape(&[n]);
        b.add_group(g.finish());
    }

    #[test]
    fn duplicate_ids_and_a_newer_format_are_refused() {
        let d = Scratch::new("ids-version");
        let p = d.0.join("v.hdf5");
        write_variant(&p, |b| {
            header(b, 4, true);
            gas(b, 4, Some(3), "");
        });
        assert!(read_snapshot(&p).is_ok(), "the variant itself is valid");
        let mut s = read_snapshot(&p).unwrap();
        s.ids[3] = s.ids[1];
        let e = write_snapshot(&d.0.join("dup.hdf5"), &s).unwrap_err().to_string();
        assert!(e.contains("rows 1 and 3 share the ID"), "{e}");
        write_variant(&p, |b| {
            let mut h = b.create_group("Header");
            h.set_attr("NumPart_ThisFile", AttrValue::I64Array(vec![4, 0, 0, 0, 0, 0]));
            h.set_attr("Time", AttrValue::F64(0.1));
            h.set_attr("Barflow_FormatVersion", AttrValue::I64(FORMAT_VERSION + 1));
            b.add_group(h.finish());
            gas(b, 4, Some(3), "");
        });
        let e = read_err(&p).to_string();
        assert!(e.contains("Barflow_FormatVersion = 2") && e.contains("newer"), "{e}");
    }

    #[test]
    fn valid_hdf5_with_wrong_contents() {
        let d = Scratch::new("variants");
        let p = d.0.join("v.hdf5");

        write_variant(&p, |b| {
            header(b, 4, true);
            gas(b, 4, None, "");
        });
        let e = read_err(&p);
        match &e {
            SnapshotError::MissingDataset { dataset, .. } => assert_eq!(dataset, "/PartType0/Coordinates"),
            _ => panic!("{e}"),
        }
        assert!(e.to_string().contains("v.hdf5") && e.to_string().contains("/PartType0/Coordinates"), "{e}");

        write_variant(&p, |b| {
            header(b, 4, true);
            gas(b, 4, Some(3), "Density");
        });
        assert!(
            matches!(read_err(&p), SnapshotError::MissingDataset { ref dataset, .. } if dataset.ends_with("Density"))
        );

        write_variant(&p, |b| {
            header(b, 4, true);
            gas(b, 4, Some(5), "");
        });
        let e = read_err(&p);
        assert!(matches!(e, SnapshotError::WrongShape { .. }), "{e}");
        assert!(e.to_string().contains("Coordinates") && e.to_string().contains("[4, 5]"), "{e}");

        write_variant(&p, |b| {
            header(b, 4, false);
            gas(b, 4, Some(3), "");
        });
        let e = read_err(&p);
        assert!(matches!(e, SnapshotError::MissingAttribute { ref attribute, .. } if attribute == "Time"), "{e}");
        assert!(e.to_string().contains("Time") && e.to_string().contains("/Header"), "{e}");

        write_variant(&p, |b| gas(b, 4, Some(3), ""));
        assert!(matches!(read_err(&p), SnapshotError::MissingGroup { ref group, .. } if group == "/Header"));

        write_variant(&p, |b| header(b, 4, true));
        assert!(matches!(read_err(&p), SnapshotError::MissingGroup { ref group, .. } if group == "/PartType0"));

        write_variant(&p, |b| {
            header(b, 7, true);
            gas(b, 4, Some(3), "");
        });
        assert!(matches!(read_err(&p), SnapshotError::Invalid { .. }));

        // A foreign-style file with only the required pieces reads, with 2-D coordinates too.
        write_variant(&p, |b| {
            header(b, 4, true);
            gas(b, 4, Some(2), "");
        });
        let s = read_snapshot(&p).unwrap();
        assert_eq!(s.pos, vec![[0.5, 0.5]; 4]);
        assert_eq!(s.ids, vec![0, 1, 2, 3]);
        assert!(s.parameters.is_empty() && s.run_toml.is_empty());

        // Integer coordinates are the wrong type.
        write_variant(&p, |b| {
            header(b, 2, true);
            let mut g = b.create_group("PartType0");
            g.create_dataset("Coordinates").with_i64_data(&[1, 2, 3, 4, 5, 6]).with_shape(&[2, 3]);
            b.add_group(g.finish());
        });
        assert!(matches!(read_err(&p), SnapshotError::WrongType { .. }));
    }

    /// A foreign-style file of 4 particles, all valid except where `edit` changes a column (by
    /// its dataset name; "Time" for the header time).
    fn write_values(path: &Path, edit: impl Fn(&str, &mut Vec<f64>)) {
        let n = 4u64;
        let mut time = vec![0.1];
        edit("Time", &mut time);
        write_variant(path, |b| {
            let mut h = b.create_group("Header");
            h.set_attr("NumPart_ThisFile", AttrValue::I64Array(vec![n as i64, 0, 0, 0, 0, 0]));
            h.set_attr("Time", AttrValue::F64(time[0]));
            b.add_group(h.finish());
            let mut g = b.create_group("PartType0");
            for (name, cols, x) in [("Coordinates", 3, 0.5), ("Velocities", 3, -1.0)] {
                let mut v = vec![x; (n * cols) as usize];
                edit(name, &mut v);
                g.create_dataset(name).with_f64_data(&v).with_shape(&[n, cols]);
            }
            for name in ["Masses", "SmoothingLength", "Density"] {
                let mut v = vec![2.0; n as usize];
                edit(name, &mut v);
                g.create_dataset(name).with_f64_data(&v).with_shape(&[n]);
            }
            g.create_dataset("ParticleIDs").with_u64_data(&[10, 11, 12, 13]).with_shape(&[n]);
            b.add_group(g.finish());
        });
    }

    #[test]
    fn nonsense_values_are_refused_naming_file_dataset_and_row() {
        let d = Scratch::new("values");
        let p = d.0.join("bad.hdf5");
        // (dataset, index into its flat data, value, what the message names)
        let cases = [
            ("Time", 0, f64::NAN, "/Header attribute Time is NaN"),
            ("Time", 0, -0.5, "/Header attribute Time is -0.5"),
            ("Time", 0, f64::INFINITY, "/Header attribute Time is inf"),
            ("Coordinates", 7, f64::NAN, "/PartType0/Coordinates row 2 (particle ID 12) is NaN"),
            ("Velocities", 3, f64::NEG_INFINITY, "/PartType0/Velocities row 1 (particle ID 11) is -inf"),
            ("Masses", 3, -1.0, "/PartType0/Masses row 3 (particle ID 13) is -1"),
            ("Masses", 0, f64::INFINITY, "/PartType0/Masses row 0 (particle ID 10) is inf"),
            ("SmoothingLength", 1, 0.0, "/PartType0/SmoothingLength row 1 (particle ID 11) is 0"),
            ("SmoothingLength", 2, -1e-3, "/PartType0/SmoothingLength row 2 (particle ID 12) is -0.001"),
            ("Density", 0, f64::NAN, "/PartType0/Density row 0 (particle ID 10) is NaN"),
        ];
        for (name, at, x, want) in cases {
            write_values(&p, |n, v| {
                if n == name {
                    v[at] = x;
                }
            });
            let e = read_err(&p);
            assert!(matches!(e, SnapshotError::BadValue { .. }), "{name}: {e}");
            assert!(e.to_string().starts_with(&p.display().to_string()) && e.to_string().contains(want), "{e}");
        }
        // The same file with valid values reads; zero mass and zero density are valid.
        write_values(&p, |n, v| {
            if n == "Masses" || n == "Density" {
                v[0] = 0.0;
            }
        });
        assert_eq!(read_snapshot(&p).unwrap().mass, [0.0, 2.0, 2.0, 2.0]);
        // A file with no particles.
        write_variant(&p, |b| {
            header(b, 0, true);
            gas(b, 0, Some(3), "");
        });
        let e = read_err(&p);
        assert!(matches!(e, SnapshotError::Invalid { .. }) && e.to_string().contains("no particles"), "{e}");
    }

    #[test]
    fn nonsense_values_are_not_written() {
        // What cannot be read back is not written either (and the good file stays).
        let d = Scratch::new("badwrite");
        let p = d.0.join("snapshot_0000.hdf5");
        let good = sample(10, 41);
        write_snapshot(&p, &good).unwrap();
        let bytes = fs::read(&p).unwrap();
        let mut bad = good.clone();
        bad.h[4] = 0.0;
        let e = write_snapshot(&p, &bad).unwrap_err();
        assert!(e.to_string().contains("/PartType0/SmoothingLength row 4"), "{e}");
        let mut bad = good.clone();
        bad.time_gyr = f64::NAN;
        assert!(matches!(write_snapshot(&p, &bad), Err(SnapshotError::BadValue { .. })));
        let e = write_snapshot(&p, &Snapshot::default()).unwrap_err();
        assert!(e.to_string().contains("no particles"), "{e}");
        assert_eq!(fs::read(&p).unwrap(), bytes);
    }
}
