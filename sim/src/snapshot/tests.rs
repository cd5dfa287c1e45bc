//! Round trips, atomicity and the refusal of bad files.

use super::write::write_snapshot_impl;
use super::*;
use hdf5_pure::{AttrValue, FileBuilder};
use std::fs;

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

    // A run's folder given for one of its snapshots is named as a folder.
    let e = read_err(&d.0);
    assert!(matches!(e, SnapshotError::Folder { .. }), "{e}");
    assert!(e.to_string().contains("a folder, not a snapshot"), "{e}");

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
    assert!(matches!(read_err(&p), SnapshotError::MissingDataset { ref dataset, .. } if dataset.ends_with("Density")));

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
        ("Time", 0, 1e300, "/Header attribute Time is 1e300, expected a time in [0, 100]"),
        ("Coordinates", 7, f64::NAN, "/PartType0/Coordinates row 2 (particle ID 12) is NaN"),
        ("Velocities", 3, f64::NEG_INFINITY, "/PartType0/Velocities row 1 (particle ID 11) is -inf"),
        ("Masses", 3, -1.0, "/PartType0/Masses row 3 (particle ID 13) is -1"),
        ("Masses", 0, f64::INFINITY, "/PartType0/Masses row 0 (particle ID 10) is inf"),
        ("SmoothingLength", 1, 0.0, "/PartType0/SmoothingLength row 1 (particle ID 11) is 0"),
        ("SmoothingLength", 2, -1e-3, "/PartType0/SmoothingLength row 2 (particle ID 12) is -0.001"),
        ("Density", 0, f64::NAN, "/PartType0/Density row 0 (particle ID 10) is NaN"),
        ("Density", 2, 0.0, "/PartType0/Density row 2 (particle ID 12) is 0, expected > 0 where the mass is"),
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
    // The same file with valid values reads; zero density is valid where the mass is zero.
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
