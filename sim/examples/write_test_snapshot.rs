//! A small snapshot for the h5py check (`.ci/h5py-check`, `tests/python/check_snapshot.py`).
//!
//! `write_test_snapshot DIR` writes `DIR/snapshot_0000.hdf5` with barflow's writer and
//! `DIR/snapshot_0000.json`, a sidecar holding the same values (f64 printed round-trip exact).
//!
//! `write_test_snapshot --read FILE` reads FILE with barflow's reader and prints it as the same
//! JSON on stdout (so the check can hand barflow a file that h5py wrote). Errors go to stderr
//! with exit code 2.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde_json::{json, Value};
use sim::snapshot::{read_snapshot, snapshot_path, write_snapshot, ParamValue, Snapshot};

fn sample() -> Snapshot {
    // A point-symmetric disc of 2 × 150 particles on rings, with values that exercise every bit.
    let mut s = Snapshot { time_gyr: 0.15 + 1.0 / 3.0, ..Default::default() };
    let mut id = 1u64 << 60;
    for ring in 0..10 {
        let r = 0.3 + 0.55 * ring as f64;
        let k = 15;
        for j in 0..k {
            let phi = 2.0 * std::f64::consts::PI * (j as f64 + 0.5 * ring as f64) / k as f64;
            let p = [r * phi.cos(), r * phi.sin()];
            let vc = 220.0 * r / (r * r + 0.25).sqrt();
            let v = [-vc * phi.sin(), vc * phi.cos()];
            for sign in [1.0, -1.0] {
                s.pos.push([sign * p[0], sign * p[1]]);
                s.vel.push([sign * v[0], sign * v[1]]);
                s.mass.push(1.0e6 * std::f64::consts::PI * 36.0 / 300.0);
                s.h.push(0.1 * (1.0 + r).ln() + 1e-17 * j as f64);
                s.density.push(1.0e6 / (1.0 + r * r));
                s.ids.push(id);
                id += 1;
            }
        }
    }
    let n = s.pos.len();
    s.extra = vec![
        ("TimeBin".into(), (0..n).map(|i| (i % 7) as f64).collect()),
        ("AccelerationHalfStep".into(), (0..n).map(|i| (i as f64).sqrt() * -1.25e-3).collect()),
    ];
    s.run_toml = concat!(
        "model = \"../models/S.toml\"   # relative to this file\n",
        "sound_speed = 15.0\n",
        "zeta = 1.2\n",
        "particles = 20000\n",
        "point_symmetry = true\n",
        "t_end = 0.6\n",
        "title = 'single \"double\" quotes, tab\\t and ünïcödé M☉'\n",
        "[recycling]\n",
        "alpha = 0.3\n",
        "[output]\n",
        "every = 0.05\n",
    )
    .to_string();
    s.model_toml = "name = \"S\"\n[disk]\nkind = \"kuzmin\"\n\"quoted key\" = \"x\\ny\"\n".repeat(50);
    s.parameters = vec![
        ("sound_speed".into(), ParamValue::Float(15.0)),
        ("zeta".into(), ParamValue::Float(1.2)),
        ("particles".into(), ParamValue::Int(20000)),
        ("point_symmetry".into(), ParamValue::Bool(true)),
        ("balsara".into(), ParamValue::Bool(false)),
        ("model".into(), ParamValue::Str("../models/S.toml".into())),
        ("recycling.alpha".into(), ParamValue::Float(0.3)),
        ("output.every".into(), ParamValue::Float(0.05)),
    ];
    s
}

fn to_json(s: &Snapshot) -> Value {
    let params: Vec<Value> = s
        .parameters
        .iter()
        .map(|(k, v)| match v {
            ParamValue::Float(x) => json!([k, "float", x]),
            ParamValue::Int(i) => json!([k, "int", i]),
            ParamValue::Bool(b) => json!([k, "bool", b]),
            ParamValue::Str(t) => json!([k, "str", t]),
        })
        .collect();
    json!({
        "time_gyr": s.time_gyr,
        "pos": s.pos,
        "vel": s.vel,
        "mass": s.mass,
        "h": s.h,
        "density": s.density,
        "ids": s.ids,
        "extra": s.extra,
        "run_toml": s.run_toml,
        "model_toml": s.model_toml,
        "parameters": params,
    })
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.as_slice() {
        [flag, file] if flag == "--read" => {
            let s = read_snapshot(Path::new(file)).map_err(|e| e.to_string())?;
            println!("{}", to_json(&s));
            Ok(())
        }
        [dir] => {
            let dir = PathBuf::from(dir);
            std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            let s = sample();
            let path = snapshot_path(&dir, 0);
            write_snapshot(&path, &s).map_err(|e| e.to_string())?;
            let back = read_snapshot(&path).map_err(|e| e.to_string())?;
            if back != s {
                return Err(format!("{}: read back differs from what was written", path.display()));
            }
            let side = path.with_extension("json");
            std::fs::write(&side, to_json(&s).to_string()).map_err(|e| format!("{}: {e}", side.display()))?;
            println!("wrote {} and {}", path.display(), side.display());
            Ok(())
        }
        _ => Err("usage: write_test_snapshot DIR | write_test_snapshot --read FILE".into()),
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
