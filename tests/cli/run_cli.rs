//! End-to-end checks of `barflow run`: a short run writes numbered snapshots and a log, bad input
//! exits with code 2 naming the key and value, and a restart from a snapshot reproduces the
//! uninterrupted run byte for byte.

use crate::common::{barflow, barflow_ok, succeeded};
use std::path::{Path, PathBuf};
use std::process::Output;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("barflow-run-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A small, short barred run: 2000 particles, the bar on within 10 Myr, snapshots every 20 Myr.
const SMALL: [&str; 8] =
    ["--set", "particles=2000", "--set", "t_end=0.04", "--set", "output.every=0.02", "--set", "tau_on=0.01"];

fn run_small(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", "data/runs/S-2.toml", "--out", out.to_str().unwrap()];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    barflow(&args)
}

#[test]
fn a_short_run_writes_snapshots_log_and_parameters() {
    let out = tmp("short");
    let o = succeeded(run_small(&out, &[]));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("sound_speed = 15.0") && stdout.contains("particles = 2000"), "{stdout}");
    for k in 0..3 {
        assert!(out.join(format!("snapshot_{k:04}.hdf5")).is_file(), "snapshot {k}");
    }
    assert!(!out.join("snapshot_0003.hdf5").exists());
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in ["time_gyr", "e_jacobi", "l_z", "mass_in_1kpc", "mdot_in_1kpc_msun_per_gyr", "h_min", "wall_s"] {
        assert!(header.contains(&col), "log column {col}");
    }
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert!(rows.len() > 10);
    let last = rows.last().unwrap();
    assert!((last[0] - 0.04).abs() < 1e-9);
    // Without recycling the gas mass is constant; the centre of the disc holds gas.
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let mass_col = col("mass_gas");
    assert!((last[mass_col] / rows[0][mass_col] - 1.0).abs() < 1e-12);
    // The log at t = 0 against the first snapshot's particles (every one, partners included, in
    // the bar frame) and against the uniform disc of Σ0 = 1 M☉/pc² out to r_disk = 6 kpc on
    // circular orbits: mass Σ0 π r_disk², and in the inertial frame v_φ = v_φ,bar + Ω_p R, so
    // L_z = Σ m R v_φ ≈ 2π Σ0 ∫ R² v_c(R) dR (the ring lattice is a midpoint rule of that).
    assert_eq!(rows[0][0], 0.0);
    let first = sim::snapshot::read_snapshot(&out.join("snapshot_0000.hdf5")).unwrap();
    let (curve, omega_p) = crate::common::model_s_rotation_curve();
    let (mut mass, mut inside, mut lz, mut ek) = (0.0, 0.0, 0.0, 0.0);
    for ((p, v), m) in first.pos.iter().zip(&first.vel).zip(&first.mass) {
        let r = p[0].hypot(p[1]);
        let vi = [v[0] - omega_p * p[1], v[1] + omega_p * p[0]];
        mass += m;
        inside += if r < 1.0 { *m } else { 0.0 };
        lz += m * (p[0] * vi[1] - p[1] * vi[0]);
        ek += 0.5 * m * (vi[0] * vi[0] + vi[1] * vi[1]);
    }
    // Σ0 (M☉/pc², so 1e6 per kpc²) and r_disk as the run file gives them.
    let run_file = sim::config::RunConfig::from_file("data/runs/S-2.toml", &[]).unwrap();
    let (sigma0, r_disk) = (run_file.sigma0 * 1e6, run_file.r_disk);
    let disc_mass = sigma0 * std::f64::consts::PI * r_disk * r_disk;
    assert!(
        (rows[0][mass_col] / disc_mass - 1.0).abs() < 1e-9,
        "gas mass {} vs Σ0 π r_disk² {disc_mass}",
        rows[0][mass_col]
    );
    for (name, want) in [("mass_gas", mass), ("mass_in_1kpc", inside), ("l_z", lz), ("e_kin", ek)] {
        let got = rows[0][col(name)];
        assert!(want > 0.0 && (got / want - 1.0).abs() < 1e-8, "log {name} at t = 0: {got}, from the snapshot {want}");
    }
    // 2π Σ0 ∫₀⁶ R² v_c dR by the trapezoid rule on the model's 0.25 kpc rotation curve (v_c(0) = 0);
    // the 2000-particle lattice gives it to 1.2e-3 (measured), 5e-3 allowed. The bar-frame L_z
    // would be 26% of it.
    let curve: Vec<(f64, f64)> = curve.into_iter().filter(|p| p.0 <= r_disk).collect();
    let integrand = |(r, v): (f64, f64)| r * r * v;
    let integral: f64 = std::iter::once((0.0, 0.0))
        .chain(curve.iter().copied())
        .collect::<Vec<_>>()
        .windows(2)
        .map(|w| 0.5 * (integrand(w[0]) + integrand(w[1])) * (w[1].0 - w[0].0))
        .sum();
    let lz_disc = 2.0 * std::f64::consts::PI * sigma0 * integral;
    assert!((lz / lz_disc - 1.0).abs() < 0.005, "L_z at t = 0: {lz:e}, uniform disc on circular orbits {lz_disc:e}");
    // The snapshot is in the bar frame with every particle, partners included.
    let snap = sim::snapshot::read_snapshot(&out.join("snapshot_0002.hdf5")).unwrap();
    assert_eq!(snap.pos.len(), 2000);
    assert!((snap.time_gyr - 0.04).abs() < 1e-12);
    let (model, config) = sim::run::model_and_config(&snap, &[]).unwrap();
    assert_eq!(model.name, "S");
    assert_eq!(config.particles, 2000);
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn bad_input_exits_with_code_2_naming_key_and_value() {
    let out = tmp("bad");
    for (set, want) in [
        ("sound_speed=-5", "sound_speed"),
        ("sound_sped=5", "sound_sped"),
        ("particles=2001", "particles"),
        ("t_end=0.033", "t_end"),
        ("recycling.alpha=abc", "abc"),
    ] {
        let o = barflow(&["run", "data/runs/S-2.toml", "--out", out.to_str().unwrap(), "--set", set]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--set {set}: {err}");
        assert!(err.contains(want) && err.contains("S-2.toml"), "--set {set}: {err}");
    }
    let o = barflow(&["run", "data/runs/nope.toml", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.toml"));
    let o = barflow(&["run", "--restart", "data/runs/nope.hdf5", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.join("snapshot_0000.hdf5").exists());
}

#[test]
fn restart_reproduces_the_uninterrupted_run_byte_for_byte() {
    let (a, b, c) = (tmp("full"), tmp("restart"), tmp("restart-cs"));
    succeeded(run_small(&a, &[]));
    let mid = a.join("snapshot_0001.hdf5");
    barflow_ok(&["run", "--restart", mid.to_str().unwrap(), "--out", b.to_str().unwrap()]);
    let (x, y) =
        (std::fs::read(a.join("snapshot_0002.hdf5")).unwrap(), std::fs::read(b.join("snapshot_0002.hdf5")).unwrap());
    assert!(x == y, "restarted snapshot differs from the uninterrupted one");
    // Section 4.3: restart with another sound speed; the parameters in effect say so.
    let o = barflow_ok(&[
        "run",
        "--restart",
        mid.to_str().unwrap(),
        "--out",
        c.to_str().unwrap(),
        "--set",
        "sound_speed=10",
        "--set",
        "t_end=0.06",
    ]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("sound_speed = 10.0"));
    assert!(c.join("snapshot_0003.hdf5").is_file());
    let s = sim::snapshot::read_snapshot(&c.join("snapshot_0003.hdf5")).unwrap();
    assert!(s.run_toml.contains("sound_speed = 10.0"));
    for d in [a, b, c] {
        std::fs::remove_dir_all(d).ok();
    }
}

/// One run per folder: a second run into a run's folder is refused and changes nothing, a
/// restart in its own folder continues the log and the snapshots exactly as the uninterrupted
/// run wrote them, and --overwrite replaces what it must.
#[test]
fn a_run_folder_keeps_one_run_and_a_restart_continues_it_in_place() {
    let (a, b) = (tmp("folder-full"), tmp("folder-in-place"));
    // The uninterrupted run to 0.04 Gyr, and the same run stopped at 0.02 Gyr.
    succeeded(run_small(&a, &[]));
    succeeded(run_small(&b, &["--set", "t_end=0.02"]));
    let files = |d: &Path| -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
            .collect();
        v.sort();
        v
    };
    let before = files(&b);
    let o = run_small(&b, &["--set", "sound_speed=30"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(b.to_str().unwrap()) && err.contains("--overwrite"), "{err}");
    assert!(files(&b) == before, "a refused run changed the folder");
    // Continue the stopped run in place to 0.04 Gyr: the same files as the uninterrupted run
    // (the log's wall-clock column aside).
    let last = b.join("snapshot_0001.hdf5");
    barflow_ok(&["run", "--restart", last.to_str().unwrap(), "--out", b.to_str().unwrap(), "--set", "t_end=0.04"]);
    let no_wall = |d: &Path| -> Vec<String> {
        let log = std::fs::read_to_string(d.join("log.csv")).unwrap();
        log.lines().map(|l| l.rsplit_once(',').unwrap().0.to_string()).collect()
    };
    assert_eq!(no_wall(&b), no_wall(&a), "the continued log differs from the uninterrupted one");
    // Into another folder the log starts at the snapshot with the uninterrupted run's rows, but
    // for the first row's Ṁ (the crossings before the snapshot are not in it: 0) and, until
    // 2026-12-24, its active count (0 for all of them).
    let elsewhere = tmp("folder-elsewhere");
    let mid = a.join("snapshot_0001.hdf5");
    barflow_ok(&["run", "--restart", mid.to_str().unwrap(), "--out", elsewhere.to_str().unwrap(), "--quiet"]);
    let (full, moved) = (no_wall(&a), no_wall(&elsewhere));
    let from = full.iter().position(|l| l.starts_with("0.020000000,")).expect("a row at 0.02 Gyr");
    assert_eq!((moved.len(), &moved[0]), (full.len() - from + 1, &full[0]));
    let without_mdot = |l: &str| -> Vec<String> {
        let mut c: Vec<String> = l.split(',').map(String::from).collect();
        c.remove(11); // mdot_in_1kpc_msun_per_gyr
        c
    };
    assert_eq!(without_mdot(&moved[1]), without_mdot(&full[from]), "the first row after the restart");
    assert_eq!(moved[2..], full[from + 1..], "the rows after it");
    assert!(
        std::fs::read(b.join("snapshot_0002.hdf5")).unwrap() == std::fs::read(a.join("snapshot_0002.hdf5")).unwrap()
    );
    // From its last snapshot with no later t_end there is nothing to run: refused, naming it.
    let last = b.join("snapshot_0002.hdf5");
    let o = barflow(&["run", "--restart", last.to_str().unwrap(), "--out", b.join("again").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("snapshot_0002.hdf5") && err.contains("not before t_end = 0.04"), "{err}");
    // A restart from the middle would leave a later snapshot of the old run behind: refused,
    // and with --overwrite that snapshot is replaced by the new run's.
    let mid = b.join("snapshot_0001.hdf5");
    let (mid, out) = (mid.to_str().unwrap(), b.to_str().unwrap());
    let args = ["run", "--restart", mid, "--out", out, "--set", "sound_speed=20", "--set", "t_end=0.04"];
    let o = barflow(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("snapshot_0002.hdf5"), "{err}");
    barflow_ok(&[&args[..], &["--overwrite"]].concat());
    let s = sim::snapshot::read_snapshot(&b.join("snapshot_0002.hdf5")).unwrap();
    assert!(s.run_toml.contains("sound_speed = 20.0"));
    // `classify` of the folder says where its c_s changes (it gave the first snapshot's alone).
    let table = String::from_utf8_lossy(&barflow_ok(&["classify", out]).stdout).to_string();
    let header = table.lines().next().unwrap();
    assert!(header.contains("c_s = 15 km/s (20 km/s from snapshot_0002.hdf5)"), "{header}");
    // In place, the inflow radius that names the log's columns cannot change either, not even
    // with --overwrite (it said the log had no row at the restart time, and --overwrite then
    // dropped the log's rows before it): refused, naming both, the folder unchanged.
    let log = b.join("log.csv");
    let state = |d: &Path| (std::fs::read_to_string(d.join("log.csv")).unwrap(), sim::snapshot::list_snapshots(d));
    let before = state(&b);
    let last = b.join("snapshot_0002.hdf5");
    let radius = ["--set", "t_end=0.06", "--set", "inflow_radius=0.5"];
    for extra in [&[][..], &["--overwrite"]] {
        let o = barflow(&[&["run", "--restart", last.to_str().unwrap(), "--out", out][..], &radius, extra].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("log.csv") && err.contains("at R = 1 kpc") && err.contains("(0.5 kpc now)"), "{err}");
        assert!(state(&b) == before, "the refused restart changed the folder");
    }
    // A log cut short before the restart time cannot be continued: refused, not replaced.
    let text = std::fs::read_to_string(&log).unwrap();
    let short: String = text.lines().take(5).map(|l| format!("{l}\n")).collect();
    std::fs::write(&log, &short).unwrap();
    let last = b.join("snapshot_0002.hdf5");
    let o = barflow(&["run", "--restart", last.to_str().unwrap(), "--out", out, "--set", "t_end=0.06"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("log.csv") && err.contains("--overwrite"), "{err}");
    assert_eq!(std::fs::read_to_string(&log).unwrap(), short, "the refused restart changed the log");
    // In place, the snapshot numbering (t / output.every) cannot change; and in any folder a
    // restart must lie on its output grid, or its own snapshot would share a number with the
    // next (0.02 Gyr with output.every = 0.04 rounds to 1, as 0.04 Gyr does).
    let before = files(&b);
    let elsewhere = b.join("elsewhere");
    let elsewhere = elsewhere.to_str().unwrap();
    for (every, to, what) in
        [("0.01", out, "snapshot numbering"), ("0.04", out, "not a multiple"), ("0.04", elsewhere, "not a multiple")]
    {
        let mut restart = args.to_vec();
        restart[4] = to;
        let o = barflow(&[&restart[..], &["--overwrite", "--set", &format!("output.every={every}")]].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "output.every={every} into {to}: {err}");
        assert!(err.contains(what) && err.contains("output.every"), "{err}");
        assert!(files(&b) == before, "a refused restart (output.every={every}) changed the folder");
    }
    // A link to a snapshot is that snapshot (its numbering is checked); a copy under another
    // name in the folder is none of the run's: refused, and --overwrite removes nothing.
    #[cfg(unix)]
    {
        let link = b.join("start-link.hdf5");
        std::os::unix::fs::symlink("snapshot_0001.hdf5", &link).unwrap();
        let copy = b.join("start-copy.hdf5");
        std::fs::copy(b.join("snapshot_0001.hdf5"), &copy).unwrap();
        let bak = b.join("snapshot_0001.bak");
        std::fs::copy(b.join("snapshot_0001.hdf5"), &bak).unwrap();
        let before = files(&b);
        for (start, what) in [
            (&link, "snapshot numbering"),
            (&copy, "one of the folder's snapshots"),
            (&bak, "one of the folder's snapshots"),
        ] {
            let mut restart = args.to_vec();
            restart[2] = start.to_str().unwrap();
            let o = barflow(&[&restart[..], &["--overwrite", "--set", "output.every=0.01"]].concat());
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "from {start:?}: {err}");
            assert!(err.contains(what), "{err}");
            assert!(files(&b) == before, "a refused restart from {start:?} changed the folder");
        }
        for f in [link, copy, bak] {
            std::fs::remove_file(f).unwrap();
        }
    }
    for d in [a, b] {
        std::fs::remove_dir_all(d).ok();
    }
}

/// `table1 --reuse` takes a finished run of the same parameters and refuses a folder that holds
/// a run of other parameters, naming the parameter, without touching it.
#[test]
fn table1_reuses_only_a_finished_run_of_the_same_parameters() {
    let out = tmp("table1-reuse");
    let table1 = |extra: &[&str]| {
        let mut args = vec!["table1", "--only", "S-2", "--out", out.to_str().unwrap(), "--reuse", "--json"];
        args.extend_from_slice(&["--set", "particles=2000", "--set", "t_end=0.05"]);
        args.extend_from_slice(extra);
        barflow(&args)
    };
    succeeded(table1(&[]));
    let snap = out.join("S-2").join("snapshot_0001.hdf5");
    let written = std::fs::metadata(&snap).unwrap().modified().unwrap();
    let saved = || -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("table1.json")).unwrap()).unwrap()
    };
    let ran_for = saved()[0]["wall_seconds"].as_f64().unwrap();
    assert!(ran_for > 0.0);
    succeeded(table1(&[]));
    assert_eq!(std::fs::metadata(&snap).unwrap().modified().unwrap(), written, "the finished run was run again");
    // The reused row has the wall time of the run that made it, its log's last wall_s (within
    // the run's time as table1 measured it, which adds the start), and a table of another run
    // adds its row beside it, in Table 1's order.
    let logged = crate::common::log_columns(&out.join("S-2"), &["wall_s"]).last().unwrap()[0];
    assert_eq!(saved()[0]["wall_seconds"].as_f64(), Some(logged));
    assert!(logged > 0.0 && logged <= ran_for + 1e-3, "{logged} s logged (to 1 ms), {ran_for} s run");
    let mut s1 = vec!["table1", "--only", "S-1", "--out", out.to_str().unwrap(), "--json"];
    s1.extend_from_slice(&["--set", "particles=2000", "--set", "t_end=0.05"]);
    succeeded(barflow(&s1));
    let runs: Vec<_> = saved().as_array().unwrap().iter().map(|r| r["run"].as_str().unwrap().to_string()).collect();
    assert_eq!(runs, ["S-1", "S-2"]);
    // The orbit match is analysis only: the same run reused, classified by velocity, and said.
    let o = succeeded(table1(&["--match", "velocity", "--orbit-samples", "512"]));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(rows[0]["occupation"]["match"], serde_json::json!({"orbit_samples": 512, "by": "velocity"}));
    assert!(String::from_utf8_lossy(&o.stderr).contains("orbits matched by velocity (512 samples per orbit)"));
    assert_eq!(std::fs::metadata(&snap).unwrap().modified().unwrap(), written, "a new match ran the run again");
    let o = table1(&["--set", "sound_speed=30"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("sound_speed = 15.0") && err.contains("sound_speed = 30.0"), "{err}");
    assert_eq!(std::fs::metadata(&snap).unwrap().modified().unwrap(), written, "the refused folder was changed");
    // A key the run file leaves out at its default is named as such, not paired with another.
    let o = table1(&["--set", "ic_seed=3"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("ic_seed = default (this one has ic_seed = 3)"), "{err}");
    std::fs::remove_dir_all(out).ok();
}

/// `table1` checks every row's folder before it clears any: a finished S-1 to be re-run is kept
/// when S-2's folder holds another run and the table is refused; an `--only` name that is no
/// Table 1 run is refused, naming it, even beside one that is.
#[test]
fn table1_refuses_before_it_clears_any_folder() {
    let out = tmp("table1-check-first");
    let o = out.to_str().unwrap();
    let small = ["--set", "particles=2000", "--set", "t_end=0.05"];
    let mut args = vec!["table1", "--only", "S-1", "--out", o, "--json"];
    args.extend_from_slice(&small);
    succeeded(barflow(&args));
    let snap = out.join("S-1").join("snapshot_0001.hdf5");
    let written = std::fs::read(&snap).unwrap();
    let s2 = out.join("S-2");
    let mut foreign = vec!["run", "data/runs/S-2.toml", "--quiet", "--out", s2.to_str().unwrap(), "--set", "ic_seed=7"];
    foreign.extend_from_slice(&small);
    succeeded(barflow(&foreign));
    let mut both = vec!["table1", "--only", "S-1", "--only", "S-2", "--out", o];
    both.extend_from_slice(&small);
    let r = barflow(&both);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("ic_seed") && err.contains("S-2"), "{err}");
    assert!(std::fs::read(&snap).unwrap() == written, "S-1's finished run was cleared by a refused table");
    let mut unknown = vec!["table1", "--only", "S-1", "--only", "S-9", "--out", o];
    unknown.extend_from_slice(&small);
    let r = barflow(&unknown);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("--only S-9: not a Table 1 run"), "{err}");
    assert!(std::fs::read(&snap).unwrap() == written, "S-1 was touched by a refused --only");
    // A --runs that is a file, or a folder without the run file, is named as such (a file was
    // reported as "README.md/S-1.toml: run file missing").
    for (runs, what) in [
        ("README.md", "--runs README.md: not a folder of run files"),
        ("data/models", "data/models/S-1.toml: run file missing (the folder --runs names"),
    ] {
        let r = barflow(&["table1", "--only", "S-1", "--out", o, "--runs", runs]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{err}");
        assert!(err.contains(what), "{err}");
    }
    assert!(std::fs::read(&snap).unwrap() == written, "S-1 was touched by a refused --runs");
    // A finished run reused writes no log, so a log slot it could not write does not stop it.
    let log = out.join("S-1").join("log.csv");
    std::fs::remove_file(&log).unwrap();
    std::fs::create_dir(&log).unwrap();
    let mut reuse = vec!["table1", "--only", "S-1", "--out", o, "--reuse"];
    reuse.extend_from_slice(&small);
    succeeded(barflow(&reuse));
    assert!(std::fs::read(&snap).unwrap() == written, "the reused run was run again");
    std::fs::remove_dir_all(out).ok();
}

/// A central sink that reaches the inflow radius takes the gas before it crosses, so the log's
/// inflow there means little: the run says so on stderr, and runs; with the radius outside the
/// sink it says nothing.
#[test]
fn a_sink_round_the_inflow_radius_is_noted() {
    for (extra, noted) in
        [(&["--set", "sink_radius=1"][..], true), (&["--set", "sink_radius=1", "--set", "inflow_radius=1.5"], false)]
    {
        let out = tmp(&format!("sink-note-{noted}"));
        let o = run_small(&out, extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{err}");
        assert_eq!(err.contains("note: sink_radius = 1 kpc reaches the inflow radius"), noted, "{extra:?}: {err}");
    }
}

/// The default inflow circle, the paper's 1 kpc, lies beyond the corotation (0.74 kpc) of Model S
/// an eighth the size, and so does one of 0.8 kpc: `run` says so on stderr, and runs, as `grid`
/// does at 0.8 kpc (its box, ±1 kpc here, refuses 1 kpc); at an eighth of a kpc, well inside
/// corotation, neither says anything, nor does Model S itself (corotation 5.9 kpc) at 1 kpc.
#[test]
fn an_inflow_circle_beyond_corotation_is_noted() {
    let note = "lies at or beyond model S-eighth's corotation, 0.737 kpc";
    // The note comes before the run, so the runs are as short as runs get.
    let eighth = [
        ["--set", "model=../models/S-eighth.toml"],
        ["--set", "sound_speed=1.875"],
        ["--set", "r_disk=0.75"],
        ["--set", "particles=200"],
        ["--set", "t_end=0.02"],
    ]
    .concat();
    for (radius, noted) in [(None, true), (Some("0.8"), true), (Some("0.125"), false)] {
        let set = radius.map(|r| format!("inflow_radius={r}"));
        let mut extra = eighth.to_vec();
        if let Some(s) = &set {
            extra.extend_from_slice(&["--set", s]);
        }
        let out = tmp(&format!("corotation-note-{radius:?}"));
        let o = run_small(&out, &extra);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{err}");
        assert_eq!(err.contains(note), noted, "run {radius:?}: {err}");
        if radius.is_none() {
            continue;
        }
        let mut args =
            vec!["grid", "data/runs/S-2.toml", "--cells", "32", "--out", out.to_str().unwrap(), "--overwrite"];
        args.extend_from_slice(&["--set", "t_end=0.01", "--set", "output.every=0.01"]);
        args.extend_from_slice(&extra);
        let o = barflow(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{err}");
        assert_eq!(err.contains(note), noted, "grid {radius:?}: {err}");
    }
    let o = run_small(&tmp("corotation-note-S"), &["--set", "particles=200", "--set", "t_end=0.02"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && !err.contains("corotation"), "{err}");
}

/// A run in a model whose bar reaches beyond corotation says so before it starts, as
/// `resonances` does (real bars end inside corotation): Model S with Ω_p = 80 km/s/kpc
/// corotates at 2.60 kpc, inside its 5 kpc bar. Model S itself is not noted (the test above).
#[test]
fn a_bar_beyond_corotation_is_noted_by_a_run() {
    let dir = tmp("fast-bar");
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("S-fast.toml");
    let s = std::fs::read_to_string("data/models/S.toml").unwrap();
    assert!(s.contains("pattern_speed = 32.0"), "{s}");
    std::fs::write(&model, s.replace("pattern_speed = 32.0", "pattern_speed = 80.0")).unwrap();
    let set = format!("model={}", model.display());
    let o = run_small(&dir.join("run"), &["--set", &set, "--set", "particles=200", "--set", "t_end=0.02"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let note = "the bar (semi-major axis 5 kpc) reaches beyond corotation (2.60 kpc)";
    assert!(err.contains(note), "{err}");
    let res = barflow(&["resonances", model.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&res.stdout).contains(note), "resonances notes the same: {res:?}");
}

/// While a run writes its folder, a second command into it is refused with exit code 2 before
/// it reads or removes anything, even with --overwrite (two `table1` into one folder mixed
/// their snapshots): the first run ends as it would alone, its snapshots all its own. Once it
/// has ended, the folder is free again (the operating system drops the lock with the process).
#[test]
fn a_folder_being_written_is_refused_to_a_second_command() {
    use std::process::{Command, Stdio};
    let out = tmp("locked");
    let first_args = ["run", "data/runs/S-2.toml", "--out", out.to_str().unwrap(), "--quiet"];
    let long = ["--set", "particles=2000", "--set", "t_end=0.3", "--set", "output.every=0.05"];
    let mut first = Command::new(env!("CARGO_BIN_EXE_barflow"))
        .args(first_args.iter().chain(&long))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Snapshot 0 is written after the lock is taken.
    let t0 = std::time::Instant::now();
    while !out.join("snapshot_0000.hdf5").exists() {
        assert!(t0.elapsed().as_secs() < 60, "the first run wrote no snapshot");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let mut refused = 0;
    for extra in [&["--overwrite"][..], &[]] {
        let mut args = vec!["run", "data/runs/S-5.toml", "--out", out.to_str().unwrap()];
        args.extend_from_slice(&SMALL);
        args.extend_from_slice(extra);
        let o = barflow(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        if first.try_wait().unwrap().is_some() {
            break; // the first ended before this one looked: nothing to test against
        }
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("another barflow command is writing this folder now"), "{err}");
        refused += 1;
    }
    assert!(refused > 0, "the first run ended before a second command could try its folder");
    let status = first.wait().unwrap();
    assert!(status.success());
    let snaps = sim::snapshot::list_snapshots(&out);
    assert_eq!(snaps.len(), 7, "{snaps:?}");
    for s in &snaps {
        let snap = sim::snapshot::read_snapshot(s).unwrap();
        assert!(snap.run_toml.contains("sound_speed = 15.0"), "{}: not the first run's", s.display());
    }
    // Free again: a run with --overwrite replaces it.
    succeeded(run_small(&out, &["--overwrite"]));
    // `table1` locks each row's folder too: a `run` into one while the table runs it is refused
    // (it wiped the table's run there, and the table printed the intruder's inflow).
    let table = tmp("locked-table");
    let mut t1 = Command::new(env!("CARGO_BIN_EXE_barflow"))
        .args(["table1", "--only", "S-2", "--out", table.to_str().unwrap()])
        .args(long)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let row = table.join("S-2");
    while !row.join("snapshot_0000.hdf5").exists() {
        assert!(t0.elapsed().as_secs() < 120, "table1 wrote no snapshot");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let o = run_small(&row, &["--overwrite"]);
    // The table still runs (its run, then the orbit families it classifies with, take seconds).
    assert!(t1.try_wait().unwrap().is_none(), "table1 ended before the run into its row tried");
    assert!(t1.wait().unwrap().success());
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(sim::snapshot::list_snapshots(&row).len(), 7, "the table's run is whole");
}

/// A run that ends before its gas can settle (the bar's growth and a bar period: 0.01 + 0.192
/// Gyr in Model S here) says so before it runs, as `classify` then finds: a run to 0.2 Gyr has
/// its last snapshot too young; one to 0.22 Gyr says nothing, and its last is not too young.
#[test]
fn a_run_too_short_to_settle_is_noted() {
    let note = "ends before the flow can settle, at 0.202 Gyr";
    for (t_end, last, noted) in [("0.2", "snapshot_0010.hdf5", true), ("0.22", "snapshot_0011.hdf5", false)] {
        let out = tmp(&format!("settling-note-{t_end}"));
        let o = run_small(&out, &["--set", "particles=200", "--set", &format!("t_end={t_end}")]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{err}");
        assert_eq!(err.contains(note), noted, "t_end = {t_end}: {err}");
        let v: serde_json::Value =
            serde_json::from_slice(&barflow_ok(&["classify", out.join(last).to_str().unwrap(), "--json"]).stdout)
                .unwrap();
        assert_eq!(v["unsettled_because"] == "too-young", noted, "t_end = {t_end}: {v}");
    }
}

/// A key given twice in `--set` takes the last value, and the run says so (it took it silently).
#[test]
fn a_key_set_twice_takes_the_last_value_and_says_so() {
    let out = tmp("set-twice");
    let set = ["--set", "particles=200", "--set", "sound_speed=10", "--set", "sound_speed=20"];
    let o = run_small(&out, &set);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("--set sound_speed given 2 times (10, 20): the last, 20, is taken"), "{err}");
    let s = sim::snapshot::read_snapshot(&out.join("snapshot_0001.hdf5")).unwrap();
    assert!(s.run_toml.contains("sound_speed = 20.0"), "{}", s.run_toml);
}

/// `table1` reads every run file before any run, and refuses too few particles for eq. (12)'s
/// N0 there too: nothing is made (it had made and locked the rows' folders and started them).
#[test]
fn table1_refuses_too_few_particles_before_any_run() {
    let out = tmp("table1-few");
    let o = barflow(&["table1", "--only", "S-2", "--out", out.to_str().unwrap(), "--set", "particles=10"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("S-2.toml (with --set): key `particles` = 10: must be more than eq. (12)'s neighbour number"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written: {err}");
}
