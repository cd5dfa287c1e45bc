//! `barflow resonances MODEL [--json]`: resonance radii of the m=0 part and the Lagrange points.

use super::print_json;
use crate::error::load_model;
use orbits::{LagrangePoints, Model, Resonances};
use serde_json::{json, Value};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Model file (TOML).
    pub model: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The JSON document of the command.
pub fn report(m: &Model) -> Value {
    let res = Resonances::of(m);
    let mut lag = serde_json::Map::new();
    if let Some(lp) = LagrangePoints::of(m) {
        for (name, p) in LagrangePoints::NAMES.iter().zip(lp.points) {
            lag.insert(name.to_string(), json!({"x": p.x, "y": p.y, "ej": p.ej, "stable": p.stable}));
        }
    }
    json!({
        "model": m.name,
        "pattern_speed": m.pattern_speed,
        "corotation": res.corotation,
        "ilr": res.ilr,
        "uhr": res.uhr,
        "olr": res.olr,
        "lagrange": lag,
    })
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let m = load_model(&args.model)?;
    let rep = report(&m);
    if args.json {
        return print_json(&rep);
    }
    let list = |k: &str| {
        let v: Vec<String> = rep[k].as_array().unwrap().iter().map(|x| format!("{:.4}", x.as_f64().unwrap())).collect();
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    println!("model {}  Ω_p = {} km/s/kpc   (radii in kpc, from the m=0 component)", m.name, m.pattern_speed);
    match rep["corotation"].as_f64() {
        Some(r) => println!("  corotation (Ω = Ω_p)          {r:.4}"),
        None => println!("  corotation (Ω = Ω_p)          none"),
    }
    println!("  ILR        (Ω − κ/2 = Ω_p)    {}", list("ilr"));
    println!("  inner 4:1  (Ω − κ/4 = Ω_p)    {}", list("uhr"));
    println!("  OLR        (Ω + κ/2 = Ω_p)    {}", list("olr"));
    println!("\n  Lagrange points (full rotating potential; E_J = Φ_eff in (km/s)²)");
    for (name, p) in rep["lagrange"].as_object().unwrap() {
        println!(
            "  {name}  x = {:8.4}  y = {:8.4}  E_J = {:12.1}  {}",
            p["x"].as_f64().unwrap(),
            p["y"].as_f64().unwrap(),
            p["ej"].as_f64().unwrap(),
            if p["stable"].as_bool().unwrap() { "stable" } else { "unstable" }
        );
    }
    Ok(())
}
