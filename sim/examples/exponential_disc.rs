//! Your own initial gas: the library calls behind `barflow run`, with the paper's uniform disc
//! (Section 2.2) replaced by an exponential one of the same mass.
//!
//! ```sh
//! cargo run --release -p sim --example exponential_disc -- data/runs/S-2.toml 2.0 out/S-2-exp
//! barflow classify out/S-2-exp
//! ```
//!
//! Arguments: a run file (model, c_s, ζ, t_end, outputs: everything but the initial disc), the
//! disc's scale length R_d in kpc, a new output folder, and any `KEY=VALUE` overrides of the
//! run file (as `barflow run --set`, e.g. `particles=4000 t_end=0.3`). The gas, M = πΣ0(r_disk² − r_inner²)
//! as in the run file, follows Σ ∝ exp(−R/R_d) out to r_disk, in equal-mass particles on a
//! sunflower (Vogel) spiral: the k-th at the radius enclosing the mass fraction (k + ½)/n and
//! k golden angles round. Each starts on the circular orbit of the m = 0 potential, as the run
//! file's lattice does. The snapshots carry the run file's parameters, so `classify` and the
//! plots read them as any run's (their `/Parameters` still name the uniform disc's Σ0).

use sim::config::RunConfig;
use sim::run::Simulation;
use std::f64::consts::PI;
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [run_file, scale, out, overrides @ ..] = args.as_slice() else {
        return Err("usage: exponential_disc RUN.toml SCALE_LENGTH_KPC OUT_DIR [KEY=VALUE ...]".into());
    };
    let out = PathBuf::from(out);
    if std::fs::read_dir(&out).is_ok_and(|mut d| d.next().is_some()) {
        return Err(format!("{}: not empty; give a new folder (nothing is replaced)", out.display()));
    }
    let r_d: f64 = match scale.parse() {
        Ok(r) if r > 0.0 && f64::is_finite(r) => r,
        _ => return Err(format!("scale length {scale:?}: must be a positive number of kpc")),
    };
    let config = RunConfig::from_file(run_file, overrides).map_err(|e| e.to_string())?;
    let model = orbits::Model::from_file(&config.model).map_err(|e| e.to_string())?;

    // With point symmetry the run integrates half the particles; the library adds their
    // partners at −r, −v.
    let n = if config.point_symmetry { config.particles / 2 } else { config.particles };
    let (r0, r1) = (config.r_inner, config.r_disk);
    let total = PI * config.sigma0 * orbits::units::MSUN_PER_PC2 * (r1 * r1 - r0 * r0);
    // Mass inside R of Σ ∝ exp(−R/R_d), up to a constant factor.
    let enclosed = |r: f64| 1.0 - (1.0 + r / r_d) * (-r / r_d).exp();
    let (m0, m1) = (enclosed(r0), enclosed(r1));
    let golden = PI * (3.0 - 5f64.sqrt());
    let (mut pos, mut vel) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for k in 0..n {
        let target = m0 + (m1 - m0) * (k as f64 + 0.5) / n as f64;
        let r = bisect(|r| enclosed(r) - target, r0, r1);
        let phi = golden * k as f64;
        let (x, y) = (r * phi.cos(), r * phi.sin());
        let vc = model.circular_speed(r);
        pos.push([x, y]);
        vel.push([-vc * y / r, vc * x / r]);
    }
    let all = if config.point_symmetry { 2 * n } else { n };
    let mass = vec![total / all as f64; n];

    let mut sim = Simulation::with_state(config, model, pos, vel, mass).map_err(|e| e.to_string())?;
    let summary = sim.run(&out, &mut |_: &sim::run::Progress| {}).map_err(|e| format!("{}: {e}", out.display()))?;
    println!(
        "{} snapshots and {} in {:.1} s; next: barflow classify {}",
        summary.snapshots.len(),
        summary.log.display(),
        summary.wall_seconds,
        out.display()
    );
    Ok(())
}

/// The root of an increasing `f` in [lo, hi], to 1e-12 kpc.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    while hi - lo > 1e-12 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
