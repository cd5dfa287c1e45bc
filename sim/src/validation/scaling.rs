//! Units: a galaxy scaled in size runs the scaled flow.

use super::{config, model};
use crate::run::Simulation;
use crate::snapshot::Snapshot;

#[test]
fn a_galaxy_an_eighth_the_size_runs_the_same_flow_scaled() {
    // Model S with every length an eighth at the same densities has speeds an eighth, and the
    // same Ω_p and times. With r_disk and c_s scaled too, the run's equations are the
    // original's in scaled units, and a factor 2^-3 is exact in floating point: the gas must
    // follow the full-size run to rounding, particle for particle and step for step. A length,
    // mass or speed anywhere in the scheme (potential, the bar's m = 0 table, kernel,
    // viscosity, time steps, initial disc) with the wrong dimension breaks this: with the
    // table's nodes every 2.5 pc whatever the bar's size, the particles were 3.8e-7 kpc apart
    // after 0.1 Gyr (scaled) and the forming shocks amplified that to 1% in kinetic energy by
    // 0.4 Gyr. Measured now: no difference at all, bit for bit.
    let over = |c_s: &str, r_disk: &str| config(&["particles=2000", "t_end=0.1", "output.every=0.1", c_s, r_disk]);
    let run = |cfg, m| -> (u64, Snapshot) {
        let mut sim = Simulation::with_model(cfg, m).unwrap();
        sim.advance_to(0.1).unwrap();
        (sim.steps(), sim.snapshot())
    };
    let s = model("S");
    let (steps, full) = run(over("sound_speed=15", "r_disk=6"), s.clone());
    let (steps_small, small) = run(over("sound_speed=1.875", "r_disk=0.75"), s.scaled(0.125, 1.0));
    assert_eq!(steps, steps_small);
    assert_eq!(full.pos.len(), small.pos.len());
    let worst = |f: &dyn Fn(usize) -> f64| (0..full.pos.len()).map(f).fold(0.0, f64::max);
    let dx = worst(&|i| (8.0 * small.pos[i][0] - full.pos[i][0]).hypot(8.0 * small.pos[i][1] - full.pos[i][1]));
    let dv = worst(&|i| (8.0 * small.vel[i][0] - full.vel[i][0]).hypot(8.0 * small.vel[i][1] - full.vel[i][1]));
    let dh = worst(&|i| (8.0 * small.h[i] - full.h[i]).abs() / full.h[i]);
    // Σ0 is the run file's, so Σ is the same and each particle's mass is 1/64 of the original's.
    let ds = worst(&|i| (small.density[i] - full.density[i]).abs() / full.density[i]);
    let dm = worst(&|i| (64.0 * small.mass[i] - full.mass[i]).abs() / full.mass[i]);
    eprintln!("an eighth of S against S after 0.1 Gyr: |Δx| {dx:.1e} kpc, |Δv| {dv:.1e} km/s, h {dh:.1e}, Σ {ds:.1e}, m {dm:.1e}");
    assert!(dx == 0.0 && dv == 0.0 && dh == 0.0 && ds == 0.0 && dm == 0.0, "{dx:e} {dv:e} {dh:e} {ds:e} {dm:e}");
}
