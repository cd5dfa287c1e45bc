//! `barflow bench WHAT`: timed micro-benchmarks of the hot paths, single-threaded unless noted.

use crate::error::load_model;
use orbits::Potential;
use serde_json::json;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: Bench,
}

#[derive(clap::Subcommand)]
pub enum Bench {
    /// ns per in-plane acceleration of the full model (bulge + disc + Ferrers bar), one core.
    Accel {
        #[arg(default_value = "data/models/S.toml")]
        model: PathBuf,
        /// Evaluations to time.
        #[arg(long, default_value_t = 20_000_000)]
        n: usize,
        #[arg(long)]
        json: bool,
    },
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.what {
        Bench::Accel { model, n, json } => accel(&model, n, json),
    }
}

fn accel(model: &std::path::Path, n: usize, json: bool) -> anyhow::Result<()> {
    let m = load_model(model)?;
    // A fixed pseudo-random cloud over |x|, |y| < 8 kpc: about 20% of points inside the bar.
    let pts: Vec<[f64; 2]> = (0..4096u64)
        .map(|i| {
            let h = |s: u64| {
                ((i.wrapping_mul(0x9E3779B97F4A7C15).wrapping_add(s) >> 11) as f64 / (1u64 << 53) as f64) * 16.0 - 8.0
            };
            [h(0x1234), h(0xBEEF_0000)]
        })
        .collect();
    let time = |f: &dyn Fn(f64, f64) -> [f64; 2]| {
        let t0 = Instant::now();
        let mut acc = 0.0;
        for i in 0..n {
            let p = pts[i & 4095];
            let a = f(black_box(p[0]), black_box(p[1]));
            acc += a[0] + a[1];
        }
        black_box(acc);
        t0.elapsed().as_secs_f64() * 1e9 / n as f64
    };
    let full = time(&|x, y| m.acceleration_plane(x, y));
    let bar_only = m.bar.as_ref().map(|b| time(&|x, y| b.acceleration_plane(x, y)));
    let full3d = time(&|x, y| {
        let a = m.acceleration([x, y, 0.0]);
        [a[0], a[1]]
    });
    if json {
        println!(
            "{}",
            json!({"model": m.name, "evaluations": n, "ns_per_acceleration": full, "ns_per_acceleration_3d": full3d, "ns_per_bar_acceleration": bar_only})
        );
    } else {
        println!("model {}: {n} evaluations on one core", m.name);
        println!("  full model, in-plane acceleration   {full:7.1} ns");
        println!("  full model, 3D acceleration         {full3d:7.1} ns");
        if let Some(b) = bar_only {
            println!("  Ferrers bar alone, in-plane         {b:7.1} ns");
        }
    }
    Ok(())
}
