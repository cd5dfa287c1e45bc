//! Validation of the scheme against exact solutions and conservation laws (tests only):
//! the isothermal shock tube against the exact Riemann solution with a convergence check, free
//! particles against an independent bar-frame integration of the `orbits` potential, a gaseous
//! disc in equilibrium, restarts and thread-count independence.

mod free_particles;
mod gas_disc;
mod runs;
mod scaling;
mod shock_tube;

use crate::config::RunConfig;
use orbits::Model;

fn model(name: &str) -> Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/models/");
    Model::from_file(format!("{path}{name}.toml")).unwrap()
}

fn config(over: &[&str]) -> RunConfig {
    let o: Vec<String> = over.iter().map(|s| s.to_string()).collect();
    RunConfig::from_toml_str("model = \"unused\"\n", "test", &o).unwrap()
}

/// A run of free particles: no pressure, no viscosity.
fn free_config(extra: &[&str]) -> RunConfig {
    let mut o = vec!["pressure=false", "viscosity.alpha=0", "viscosity.beta=0", "particles=2000", "t_end=0.2"];
    o.extend_from_slice(extra);
    config(&o)
}
