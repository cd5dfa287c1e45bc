//! Reading a snapshot back, defensively: the signature and length are checked by hand, the
//! crate's parser runs under `catch_unwind`, and every dataset's shape and values are checked.

use super::*;
use hdf5_pure::{AttrValue, DType};
use std::collections::HashMap;
use std::fs;
use std::panic::{self, AssertUnwindSafe};

const SIGNATURE: [u8; 8] = [0x89, b'H', b'D', b'F', b'\r', b'\n', 0x1a, b'\n'];

/// Reads a snapshot written by [`write_snapshot`] back exactly (f64 bit for bit). Also reads
/// single-file GADGET/SWIFT-like files that have the required datasets; `/Parameters` and
/// `/Units` are optional then. Never panics, whatever the bytes.
pub fn read_snapshot(path: &Path) -> Result<Snapshot, SnapshotError> {
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => return Err(SnapshotError::Folder { path: path.to_path_buf() }),
        Ok(m) if !m.is_file() => return Err(SnapshotError::NotAFile { path: path.to_path_buf() }),
        _ => {} // a missing file: the read below names the OS's reason
    }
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
