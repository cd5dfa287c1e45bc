//! `barflow orbit MODEL`: integrate one orbit in the bar frame from (x, y, vx, vy) for T Gyr,
//! or give the closed orbit of a family at one E_J (`--family x2 --ej -190000`).

use crate::error::{input_error, load_model};
use crate::plots::style::{check_output_file, write_atomic};
use orbits::families::{FamilyName, FamilyOptions};
use orbits::frame::State;
use orbits::integrate::{sample_orbit, IntegrationError, DEFAULT_TOL};
use orbits::units::{from_gyr, to_gyr};
use orbits::{Families, Frame};
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The most samples along one orbit. Each sample becomes a JSON object of ~650 bytes in memory
/// with --json (1e6 samples peak near 650 MB), so 1e7 would already need gigabytes; 1e11
/// aborted on allocation.
pub const MAX_SAMPLES: usize = 1_000_000;
/// The largest |x|, |y| of a start, kpc: a thousand bar lengths, far outside any model's mass.
pub const MAX_POSITION_KPC: f64 = 1e4;
/// The largest |vx|, |vy| of a start, km/s: a third of the speed of light, 500 v_c.
pub const MAX_SPEED_KM_S: f64 = 1e5;
/// The longest integration, Gyr: seven Hubble times, ~500 bar periods of Model S.
pub const MAX_T_GYR: f64 = 100.0;
/// The tightest tolerance: a few ulps of 1, below which DOP853's steps underflow.
pub const MIN_TOL: f64 = 1e-15;

#[derive(clap::Args)]
pub struct Args {
    /// Model file (TOML).
    pub model: PathBuf,
    /// Start x in the bar frame, kpc (with --y, --vx, --vy and --t: the orbit from that point).
    #[arg(long, allow_hyphen_values = true)]
    pub x: Option<f64>,
    /// Start y, kpc (with --x, --vx, --vy).
    #[arg(long, allow_hyphen_values = true)]
    pub y: Option<f64>,
    /// Start velocity along x in the bar frame, km/s.
    #[arg(long, allow_hyphen_values = true)]
    pub vx: Option<f64>,
    /// Start velocity along y in the bar frame, km/s.
    #[arg(long, allow_hyphen_values = true)]
    pub vy: Option<f64>,
    /// Integration time, Gyr (at most 100).
    #[arg(long, allow_hyphen_values = true)]
    pub t: Option<f64>,
    /// A family (x1, x2, x3, x4, 4/1): give its closed orbit at --ej instead.
    #[arg(long, conflicts_with_all = ["x", "y", "vx", "vy", "t"])]
    pub family: Option<String>,
    /// Jacobi energy of the closed orbit, (km/s)².
    #[arg(long, allow_hyphen_values = true)]
    pub ej: Option<f64>,
    /// Sample intervals along the orbit (1 to 1e6): N + 1 rows, from the start to the end of
    /// --t (or of one period of the closed orbit, where the start comes round again).
    #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
    pub samples: usize,
    /// Integrator tolerance (relative and absolute), in [1e-15, 1).
    #[arg(long, default_value_t = DEFAULT_TOL, allow_hyphen_values = true)]
    pub tol: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the samples as CSV (t_gyr,x,y,vx,vy,ej): Gyr, kpc, km/s and E_J in (km/s)^2.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Every numeric option in its range, before any work: a NaN or infinite start never reaches
/// the integrator (it ran with no error control), nor a tolerance that gives none.
fn check_args(a: &Args) -> anyhow::Result<()> {
    if !(1..=MAX_SAMPLES).contains(&a.samples) {
        return Err(input_error(format!("--samples {}: must be between 1 and {MAX_SAMPLES}", a.samples)));
    }
    let starts = [("x", a.x, MAX_POSITION_KPC, "kpc"), ("y", a.y, MAX_POSITION_KPC, "kpc")];
    let speeds = [("vx", a.vx, MAX_SPEED_KM_S, "km/s"), ("vy", a.vy, MAX_SPEED_KM_S, "km/s")];
    for (name, value, max, unit) in starts.into_iter().chain(speeds) {
        if let Some(v) = value.filter(|v| !v.is_finite() || v.abs() > max) {
            return Err(input_error(format!("--{name} {v:?}: must be finite, with |{name}| <= {max:e} {unit}")));
        }
    }
    if let Some(t) = a.t.filter(|t| !(*t > 0.0 && *t <= MAX_T_GYR)) {
        return Err(input_error(format!("--t {t:?}: must be a time in Gyr, > 0 and <= {MAX_T_GYR}")));
    }
    if !(a.tol >= MIN_TOL && a.tol < 1.0) {
        return Err(input_error(format!("--tol {:?}: must be a tolerance >= {MIN_TOL:e} and < 1", a.tol)));
    }
    // clap's `requires` is waived when the required option conflicts with one given (as
    // --family does with --x), so an --ej beside a start state is refused here.
    if let (Some(ej), None) = (a.ej, &a.family) {
        return Err(input_error(format!(
            "--ej {ej:?}: only with --family (the closed orbit of a family at this E_J); a start \
             state (--x, --y, --vx, --vy) sets its own E_J"
        )));
    }
    if let Some(ej) = a.ej.filter(|e| !e.is_finite()) {
        return Err(input_error(format!("--ej {ej:?}: must be a finite Jacobi energy, (km/s)^2")));
    }
    Ok(())
}

/// An integration that ran out of steps or of step size is not bad input as such (exit 1),
/// but the user can usually fix it: say how.
fn explain(e: IntegrationError, tol: f64) -> anyhow::Error {
    let hint = match e {
        IntegrationError::TooManySteps { .. } => format!("; shorten --t or loosen --tol (now {tol:e})"),
        IntegrationError::StepUnderflow { .. } => {
            format!("; loosen --tol (now {tol:e}) or start farther from the centre")
        }
        _ => String::new(),
    };
    anyhow::anyhow!("orbit integration stopped: {e}{hint}")
}

/// The samples as CSV (t_gyr,x,y,vx,vy,ej) into `path`, flushed and synced so that the rename
/// in [`write_atomic`] publishes a complete file.
fn write_csv(path: &Path, fr: &Frame, samples: &[(f64, State)]) -> anyhow::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "t_gyr,x,y,vx,vy,ej")?;
    for (t, z) in samples {
        writeln!(w, "{},{},{},{},{},{}", to_gyr(*t), z[0], z[1], z[2], z[3], fr.jacobi(z))?;
    }
    w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    Ok(())
}

pub fn run(a: Args) -> anyhow::Result<()> {
    check_args(&a)?;
    let model = load_model(&a.model)?;
    if let Some(path) = &a.out {
        check_output_file("--out", path, &["csv"])?;
    }
    let fr = Frame::new(&model);
    let (samples, extra) = if let Some(fname) = &a.family {
        let name = FamilyName::parse(fname)
            .ok_or_else(|| input_error(format!("--family {fname}: unknown family (x1, x2, x3, x4, 4/1)")))?;
        let ej = a.ej.ok_or_else(|| input_error("--family needs --ej (Jacobi energy, (km/s)^2)"))?;
        // As `families` traces them, so that the two agree on each family's span (at 60 points
        // x2 ended at E_J -136847 here and at -136827 there).
        let fams = Families::trace(&model, &FamilyOptions::default());
        let orbits = match fams.at_energy(name, ej) {
            Ok(o) => o,
            Err(Some((lo, hi))) if (lo..=hi).contains(&ej) => {
                let mut branches: Vec<(f64, f64)> =
                    fams.get(name).map(|f| f.branches.iter().map(|b| b.ej_range()).collect()).unwrap_or_default();
                branches.sort_by(|a, b| a.0.total_cmp(&b.0));
                if !branches.iter().any(|&(l, h)| (l..=h).contains(&ej)) {
                    let spans: Vec<String> = branches.iter().map(|&(l, h)| format!("{l:.1} to {h:.1}")).collect();
                    return Err(input_error(format!(
                        "family {name} of model {} has no member at E_J = {ej:?}: it lies in a gap between the \
                         family's branches, which span E_J = {} (km/s)^2",
                        model.name,
                        spans.join(", ")
                    )));
                }
                return Err(input_error(format!(
                    "family {name} of model {}: no member could be refined at E_J = {ej:?}, inside its traced span \
                     E_J = {lo:.1} to {hi:.1} (km/s)^2; try an E_J nearby",
                    model.name
                )));
            }
            Err(Some((lo, hi))) => {
                return Err(input_error(format!(
                    "family {name} of model {} has no member at E_J = {ej:?}: it spans E_J = {} (km/s)^2",
                    model.name,
                    span_outside(lo, hi, ej)
                )))
            }
            Err(None) if !model.has_bar() => {
                return Err(input_error(format!(
                    "model {}: {}, hence no {name} family: its closed orbits are circles and resonant orbits of any \
                     orientation",
                    model.name,
                    model.no_bar_reason().unwrap_or_default()
                )))
            }
            Err(None) => {
                let top = match fams.ej_l1 {
                    Some(ej) => format!("and L1, E_J = {ej:.1}"),
                    None => "and no L1, which bounds the search: none traced".to_string(),
                };
                return Err(input_error(format!(
                    "model {} has no {name} family (between the centre, E_J = {:.1}, {top})",
                    model.name, fams.ej_centre
                )));
            }
        };
        let po = &orbits[0];
        let s = po.sample(&fr, a.samples, a.tol).map_err(|e| explain(e, a.tol))?;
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
        // The bar frame's own rotation counts: a star standing still at 1e4 kpc in the frame of
        // Model S moves at 3e5 km/s, as models refuse a bar whose end outruns light.
        let (c, om) = (orbits::units::SPEED_OF_LIGHT_KMS, fr.omega);
        let inertial = (z0[2] - om * z0[1]).hypot(z0[3] + om * z0[0]);
        if inertial >= c {
            return Err(input_error(format!(
                "start (--x {:?}, --y {:?}, --vx {:?}, --vy {:?}): moves at {inertial:.6e} km/s in the inertial frame \
                 (the bar frame turns at {om:?} km/s/kpc), faster than light ({c} km/s)",
                z0[0], z0[1], z0[2], z0[3]
            )));
        }
        (sample_orbit(&fr, &z0, from_gyr(t), a.samples, a.tol).map_err(|e| explain(e, a.tol))?, None)
    };
    let e0 = fr.jacobi(&samples[0].1);
    let drift = samples.iter().map(|(_, z)| ((fr.jacobi(z) - e0) / e0).abs()).fold(0.0, f64::max);
    if let Some(path) = &a.out {
        write_atomic(path, |tmp| write_csv(tmp, &fr, &samples))?;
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
            let f = |k: &str| info[k].as_f64().unwrap_or(f64::NAN);
            crate::outln!(
                "closed {} orbit at E_J = {:.1} (km/s)^2: x0 = {:.4} kpc, vy0 = {:.2} km/s; y0 = {:.4} kpc, u0 = {:.2} km/s; \
                 period {:.5} Gyr; stability index {:.4} ({}); {} member(s) of the family at this E_J",
                info["family"].as_str().unwrap_or(""),
                f("ej"),
                f("x0"),
                f("vy0"),
                f("y0"),
                f("u0"),
                f("period"),
                f("stability"),
                if info["stable"].as_bool() == Some(true) { "stable" } else { "unstable" },
                info["members_at_this_ej"]
            );
        }
        crate::outln!("{:>12} {:>12} {:>12} {:>12} {:>12}", "t [Gyr]", "x [kpc]", "y [kpc]", "vx [km/s]", "vy [km/s]");
        for (t, z) in &samples {
            crate::outln!("{:12.6} {:12.6} {:12.6} {:12.4} {:12.4}", to_gyr(*t), z[0], z[1], z[2], z[3]);
        }
        crate::outln!("E_J = {e0:.4} (km/s)^2, max relative drift {drift:.2e}");
    } else {
        crate::outln!("wrote {} samples; E_J = {e0:.4} (km/s)^2, max relative drift {drift:.2e}", samples.len());
    }
    Ok(())
}

/// "lo to hi" with one decimal, or as many more as it takes for `ej`, just outside the span,
/// to read as outside it (−136847.3 was said to lie outside a span that printed as ending at
/// −136847.3).
fn span_outside(lo: f64, hi: f64, ej: f64) -> String {
    let printed = |d: usize| (format!("{lo:.d$}"), format!("{hi:.d$}"));
    let outside = |(l, h): &(String, String)| {
        let (l, h): (f64, f64) = (l.parse().unwrap_or(lo), h.parse().unwrap_or(hi));
        ej < l || ej > h
    };
    let (l, h) = (1..=9).map(printed).find(outside).unwrap_or_else(|| (format!("{lo:?}"), format!("{hi:?}")));
    format!("{l} to {h}")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One decimal where it tells an E_J outside the span apart, more where rounding hid it.
    #[test]
    fn the_span_is_printed_so_that_an_energy_outside_reads_outside() {
        assert_eq!(span_outside(-215377.44, -136847.347, -100000.0), "-215377.4 to -136847.3");
        assert_eq!(span_outside(-215377.44, -136847.347, -136847.3), "-215377.44 to -136847.35");
        assert_eq!(span_outside(-215377.44, -136847.3438, -136847.3437), "-215377.440 to -136847.344");
        assert_eq!(span_outside(-2.0, -1.0, -2.00000000001), "-2.0 to -1.0");
    }

    #[test]
    fn a_step_budget_error_says_what_to_change() {
        let e = explain(IntegrationError::TooManySteps { t: 1.0, max: 1_000_000 }, 1e-12).to_string();
        assert!(e.contains("more than 1000000 steps") && e.contains("shorten --t or loosen --tol (now 1e-12)"), "{e}");
        let e = explain(IntegrationError::StepUnderflow { t: 0.0 }, 1e-15).to_string();
        assert!(e.contains("loosen --tol (now 1e-15)"), "{e}");
    }
}
