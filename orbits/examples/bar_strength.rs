//! The orbit structure of a model file, and how it changes with the bar's strength: the library
//! calls behind `barflow resonances` and `barflow families`, for a study of your own.
//!
//! ```sh
//! cargo run --release -p orbits --example bar_strength -- data/models/S.toml 1 2 4
//! ```
//!
//! For each factor the bar's central density ρ_F is scaled (its mass with it), and the example
//! prints the resonances, L1 and, per family, its E_J range, its extent along the axes and
//! the share of its orbits that are stable. At a fixed pattern speed a stronger bar moves
//! corotation out and shrinks the x2 orbits (Model S × 2: x2 reaches 0.80 kpc along the bar
//! instead of 1.02). The paper's Model A has twice S's bar mass, and a faster pattern speed
//! to keep L1 at 6 kpc.

use orbits::families::FamilyOptions;
use orbits::{Families, LagrangePoints, Model, Resonances};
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
    let path = args.first().ok_or("usage: bar_strength MODEL.toml [BAR_FACTOR ...]")?;
    let factors: Vec<f64> = if args.len() > 1 {
        args[1..]
            .iter()
            .map(|a| a.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("a bar factor is not a number: {e}"))?
    } else {
        vec![1.0]
    };
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    for factor in factors {
        // Scale the file's own [bar] rho0 and let the model reader validate the result, so a
        // factor that makes the model unphysical gets the reader's error.
        let mut table: toml::Table = text.parse().map_err(|e| format!("{path}: {e}"))?;
        if let Some(rho) = table.get_mut("bar").and_then(|b| b.get_mut("rho0")) {
            if let Some(v) = rho.as_float() {
                *rho = toml::Value::Float(v * factor);
            }
        }
        let model =
            Model::from_toml_str(&table.to_string(), path, "model").map_err(|e| format!("bar factor {factor}: {e}"))?;
        report(&model, factor);
    }
    Ok(())
}

fn report(model: &Model, factor: f64) {
    let res = Resonances::of(model);
    let list = |v: &[f64]| v.iter().map(|r| format!("{r:.2}")).collect::<Vec<_>>().join(", ");
    println!("\n{} with the bar's density × {factor}", model.name);
    println!(
        "  corotation {} kpc, ILR [{}], 4:1 [{}], OLR [{}] kpc",
        res.corotation.map_or("none".into(), |r| format!("{r:.2}")),
        list(&res.ilr),
        list(&res.uhr),
        list(&res.olr)
    );
    if let Some(lp) = LagrangePoints::of(model) {
        let l1 = lp.points[0];
        println!("  L1 at x = {:.2} kpc, E_J(L1) = {:.0} (km/s)²", l1.x, l1.ej);
    }
    let fam = Families::trace(model, &FamilyOptions::default());
    println!("  family  orbits  E_J range [(km/s)²]    max |x|  max |y| [kpc]  stable");
    for f in &fam.families {
        let (lo, hi) = f.ej_range();
        let (mut xm, mut ym, mut n, mut stable) = (0.0f64, 0.0f64, 0usize, 0usize);
        for o in f.orbits() {
            xm = xm.max(o.max_abs_x);
            ym = ym.max(o.max_abs_y);
            n += 1;
            stable += o.stable as usize;
        }
        println!(
            "  {:<6} {n:>7}  {lo:>9.0} … {hi:>9.0}  {xm:>8.2} {ym:>8.2}      {:>4.0}%",
            f.name.as_str(),
            100.0 * stable as f64 / n.max(1) as f64
        );
    }
}
