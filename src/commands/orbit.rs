//! `barflow orbit MODEL`: integrate one orbit in the bar frame from (x, y, vx, vy) for T Gyr,
//! or give the closed orbit of a family at one E_J (`--family x2 --ej -190000`).

use crate::error::{input_error, load_model};
use orbits::families::{FamilyName, FamilyOptions};
use orbits::integrate::{sample_orbit, DEFAULT_TOL};
use orbits::units::{from_gyr, to_gyr};
use orbits::{Families, Frame};
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Model file (TOML).
    pub model: PathBuf,
    /// Start position and velocity in the bar frame (kpc, km/s).
    #[arg(long, allow_hyphen_values = true)]
    pub x: Option<f64>,
    #[arg(long, allow_hyphen_values = true)]
    pub y: Option<f64>,
    #[arg(long, allow_hyphen_values = true)]
    pub vx: Option<f64>,
    #[arg(long, allow_hyphen_values = true)]
    pub vy: Option<f64>,
    /// Integration time, Gyr.
    #[arg(long)]
    pub t: Option<f64>,
    /// A family (x1, x2, x3, x4, 4/1): give its closed orbit at --ej instead.
    #[arg(long)]
    pub family: Option<String>,
    /// Jacobi energy of the closed orbit, (km/s)².
    #[arg(long, allow_hyphen_values = true)]
    pub ej: Option<f64>,
    /// Samples along the orbit.
    #[arg(long, default_value_t = 200)]
    pub samples: usize,
    /// Integrator tolerance (relative and absolute).
    #[arg(long, default_value_t = DEFAULT_TOL)]
    pub tol: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the samples as CSV (t_gyr,x,y,vx,vy,ej).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let model = load_model(&a.model)?;
    let fr = Frame::new(&model);
    if a.samples == 0 {
        return Err(input_error("--samples must be at least 1"));
    }
    let (samples, extra) = if let Some(fname) = &a.family {
        let name = FamilyName::parse(fname)
            .ok_or_else(|| input_error(format!("--family {fname}: unknown family (x1, x2, x3, x4, 4/1)")))?;
        let ej = a.ej.ok_or_else(|| input_error("--family needs --ej (Jacobi energy, (km/s)^2)"))?;
        let fams = Families::trace(&model, &FamilyOptions { min_points: 60, ..FamilyOptions::default() });
        let orbits = match fams.at_energy(name, ej) {
            Ok(o) => o,
            Err(Some((lo, hi))) => {
                return Err(input_error(format!(
                    "family {name} of model {} has no member at E_J = {ej}: it spans E_J = {lo:.1} to {hi:.1} (km/s)^2",
                    model.name
                )))
            }
            Err(None) => {
                return Err(input_error(format!(
                    "model {} has no {name} family (between the centre, E_J = {:.1}, and L1, E_J = {:.1})",
                    model.name, fams.ej_centre, fams.ej_l1
                )))
            }
        };
        let po = &orbits[0];
        let s = po.sample(&fr, a.samples, a.tol)?;
        let info = json!({
            "family": name.as_str(), "ej": po.ej, "x0": po.x0, "vy0": po.vy0, "y0": po.y0, "u0": po.u0,
            "period": po.period_gyr(), "stability": po.stability, "stable": po.stable,
            "eigen_moduli": po.eigen_moduli, "members_at_this_ej": orbits.len(),
        });
        (s, Some(info))
    } else {
        let need =
            |v: Option<f64>, n: &str| v.ok_or_else(|| input_error(format!("--{n} is required (or use --family)")));
        let z0 = [need(a.x, "x")?, need(a.y, "y")?, need(a.vx, "vx")?, need(a.vy, "vy")?];
        let t = need(a.t, "t")?;
        if !(t.is_finite() && t > 0.0) {
            return Err(input_error(format!("--t {t}: must be a positive time in Gyr")));
        }
        (sample_orbit(&fr, &z0, from_gyr(t), a.samples, a.tol)?, None)
    };
    let e0 = fr.jacobi(&samples[0].1);
    let drift = samples.iter().map(|(_, z)| ((fr.jacobi(z) - e0) / e0).abs()).fold(0.0, f64::max);
    if let Some(path) = &a.out {
        let mut w = std::io::BufWriter::new(
            std::fs::File::create(path).map_err(|e| input_error(format!("{}: {e}", path.display())))?,
        );
        writeln!(w, "t_gyr,x,y,vx,vy,ej")?;
        for (t, z) in &samples {
            writeln!(w, "{},{},{},{},{},{}", to_gyr(*t), z[0], z[1], z[2], z[3], fr.jacobi(z))?;
        }
    }
    if a.json {
        let pts: Vec<_> = samples
            .iter()
            .map(|(t, z)| json!({"t": to_gyr(*t), "x": z[0], "y": z[1], "vx": z[2], "vy": z[3]}))
            .collect();
        crate::commands::print_json(&json!({
            "model": model.name, "ej": e0, "ej_max_relative_drift": drift, "closed_orbit": extra, "samples": pts,
        }))?;
    } else if a.out.is_none() {
        if let Some(info) = &extra {
            println!("closed {} orbit: {}", info["family"].as_str().unwrap_or(""), info);
        }
        println!("{:>12} {:>12} {:>12} {:>12} {:>12}", "t [Gyr]", "x [kpc]", "y [kpc]", "vx [km/s]", "vy [km/s]");
        for (t, z) in &samples {
            println!("{:12.6} {:12.6} {:12.6} {:12.4} {:12.4}", to_gyr(*t), z[0], z[1], z[2], z[3]);
        }
        println!("E_J = {e0:.4} (km/s)^2, max relative drift {drift:.2e}");
    } else {
        println!("wrote {} samples; E_J = {e0:.4} (km/s)^2, max relative drift {drift:.2e}", samples.len());
    }
    Ok(())
}
