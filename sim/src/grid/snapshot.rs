//! A grid run's snapshots: what a grid writes in `/Parameters` ([`describe`]), how a snapshot
//! tells which grid wrote it ([`written_by`]), and the runs that start from one: a grid run
//! continued ([`restart`]) or an SPH run carried on by the grid ([`sph_start`]).

use super::{
    cell_centre, for_run, slower_than_light, Grid, GridSpec, Limiter, Mesh, GHOSTS, MAX_CFL, MIN_CFL, MIN_HALF_WIDTH,
};
use crate::config::{changed_sph_only_keys, RunConfig, SPH_ONLY_WHY};
use crate::external::External;
use crate::run::{model_and_config, SimError};
use crate::snapshot::{ParamValue, Snapshot};
use orbits::units::GYR_PER_TIME_UNIT;
use orbits::Model;

/// Whether a snapshot was written by the grid code (/Parameters solver = "grid").
pub fn is_grid_snapshot(snap: &Snapshot) -> bool {
    snap.parameters.iter().any(|(k, v)| k == "solver" && *v == ParamValue::Str("grid".into()))
}

/// The grid a snapshot was written by, from its /Parameters: its mesh (`grid.mesh`, absent for
/// a Cartesian grid), size, half-width, CFL number, limiter (a snapshot without `grid.limiter`
/// was written before the limiter could be chosen, with the monotonized-central one) and bar
/// angle; refused for a snapshot that is not a grid's, or whose cells are not its mesh's.
pub fn written_by(snap: &Snapshot) -> Result<(Mesh, GridSpec), SimError> {
    let bad = |m: String| SimError::Input(m);
    let param = |key: &str| snap.parameters.iter().find(|(k, _)| k == key).map(|(_, v)| v);
    // A value as the file holds it, for the messages below.
    let shown = |v: Option<&ParamValue>| v.map_or("absent".to_string(), |v| v.to_string());
    if !is_grid_snapshot(snap) {
        return Err(bad("not a grid snapshot (no /Parameters solver = \"grid\"); restart SPH snapshots with `barflow run --restart`".into()));
    }
    let mesh = named(param("grid.mesh"), "grid.mesh", Mesh::Cartesian, Mesh::from_name, &Mesh::names())?;
    let cells = match param("grid.cells") {
        Some(ParamValue::Int(n)) if (16..=4096).contains(n) => *n as usize,
        v => return Err(bad(format!("/Parameters grid.cells = {}: must be a whole number 16 to 4096", shown(v)))),
    };
    let half_width = match param("grid.half_width_kpc") {
        Some(ParamValue::Float(x)) if (MIN_HALF_WIDTH..=1e3).contains(x) => *x,
        v => {
            return Err(bad(format!(
                "/Parameters grid.half_width_kpc = {}: must be a number in [{MIN_HALF_WIDTH}, 1000]",
                shown(v)
            )))
        }
    };
    let cfl = match param("grid.cfl") {
        Some(ParamValue::Float(x)) if (MIN_CFL..=MAX_CFL).contains(x) => *x,
        v => {
            return Err(bad(format!("/Parameters grid.cfl = {}: must be a number in [{MIN_CFL}, {MAX_CFL}]", shown(v))))
        }
    };
    let limiter = named(
        param("grid.limiter"),
        "grid.limiter",
        Limiter::MonotonizedCentral,
        Limiter::from_name,
        &Limiter::names(),
    )?;
    // Absent in snapshots written before the bar could be turned against the grid.
    let bar_angle_deg = match param("grid.bar_angle_deg") {
        None => 0.0,
        Some(ParamValue::Float(x)) if x.is_finite() && x.abs() <= 360.0 => *x,
        v => {
            return Err(bad(format!("/Parameters grid.bar_angle_deg = {}: must be a number in [-360, 360]", shown(v))))
        }
    };
    let spec = GridSpec { cells, half_width, cfl, limiter, bar_angle_deg };
    let count = mesh.cell_count(&spec);
    if snap.pos.len() != count {
        return Err(bad(format!(
            "snapshot has {} cells, not the {count} of its {} mesh (grid.cells = {cells})",
            snap.pos.len(),
            mesh.name()
        )));
    }
    Ok((mesh, spec))
}

/// A choice by name in /Parameters `key` (`value`): `absent` where the key is missing (a snapshot
/// written before the choice existed), refused naming the names where it is none of them.
fn named<T>(
    value: Option<&ParamValue>,
    key: &str,
    absent: T,
    from_name: impl Fn(&str) -> Option<T>,
    names: &str,
) -> Result<T, SimError> {
    let Some(v) = value else { return Ok(absent) };
    let found = if let ParamValue::Str(name) = v { from_name(name) } else { None };
    found.ok_or_else(|| SimError::Input(format!("/Parameters {key} = {v}: must be one of {names}")))
}

/// The Cartesian grid a snapshot was written by ([`written_by`]); a polar grid's is refused,
/// for its cells are not a square grid's.
pub fn spec_of(snap: &Snapshot) -> Result<GridSpec, SimError> {
    match written_by(snap)? {
        (Mesh::Cartesian, spec) => Ok(spec),
        (Mesh::Polar, _) => Err(SimError::Input(
            "/Parameters grid.mesh = \"polar\": a polar grid's snapshot, whose cells are not a square grid's".into(),
        )),
    }
}

/// A grid run continued from one of its snapshots, with `--set` overrides of the run file it
/// carries (e.g. `sound_speed=10`, `recycling.alpha=3`, `t_end=1.3`): the grid's size, CFL
/// number and limiter are the snapshot's (a snapshot without `grid.limiter` was written before
/// the limiter could be chosen, with the monotonized-central one), the ghost cells hold the
/// run's initial disc again, and the interior cells the snapshot's Σ and velocity (the momentum Σv is rebuilt from them, so the
/// continuation equals the uninterrupted run to rounding, not bit for bit). The keys that made
/// the initial disc, and `bar_growth`, which sets the ghosts' orbits, cannot change.
pub fn restart(snap: &Snapshot, overrides: &[String]) -> Result<(Grid, RunConfig, Model), SimError> {
    let bad = |m: String| SimError::Input(m);
    let spec = spec_of(snap)?;
    let (n, half_width) = (spec.cells, spec.half_width);
    let (model, config) = restart_run(snap, overrides)?;
    let mut grid = for_run(&config, &model, &spec);
    let np = grid.np();
    for (k, ((p, v), &sigma)) in snap.pos.iter().zip(&snap.vel).zip(&snap.density).enumerate() {
        let (ix, iy) = (k % n + GHOSTS, k / n + GHOSTS);
        let (p, v) = (grid.axes.to_grid(*p), grid.axes.to_grid(*v));
        let centre = [cell_centre(ix, half_width, grid.dx), cell_centre(iy, half_width, grid.dx)];
        if (p[0] - centre[0]).abs() > 1e-9 * half_width || (p[1] - centre[1]).abs() > 1e-9 * half_width {
            return Err(bad(format!("snapshot row {k} at {p:?} is not the centre {centre:?} of grid cell {k}")));
        }
        check_row(k, sigma, v)?;
        grid.u[iy * np + ix] = [sigma, sigma * v[0], sigma * v[1]];
    }
    grid.t = snap.time_gyr / GYR_PER_TIME_UNIT;
    Ok((grid, config, model))
}

/// The model and run file a grid snapshot continues with (`--set` overrides applied), checked
/// for a restart of either mesh: the keys that made the initial disc, and `bar_growth`, which
/// sets the edge's orbits, unchanged; t_end not before the snapshot.
pub(super) fn restart_run(snap: &Snapshot, overrides: &[String]) -> Result<(Model, RunConfig), SimError> {
    let (model, config) = model_and_config(snap, overrides)?;
    let (_, old) = model_and_config(snap, &[])?;
    // SPH's keys name nothing on a grid: said so, rather than "cannot change".
    refuse_sph_only_changes(&old, &config, "restart", &[])?;
    crate::run::restart::check_fixed_keys(&old, &config)?;
    crate::run::restart::check_time_and_growth(snap.time_gyr, &old, &config, &model)?;
    // The edge cells keep the start's orbits, which bar_growth sets, after the growth too.
    if config.bar_growth != old.bar_growth {
        return Err(SimError::Input(format!(
            "bar_growth cannot change on a grid restart (the snapshot's value is {}; the edge cells keep its orbits)",
            old.bar_growth.name()
        )));
    }
    Ok((model, config))
}

/// Refuse a change of SPH-only keys (`sim::config::SPH_ONLY_KEYS`, but `except`) when a grid
/// carries a run on (a `what`): it would change nothing, so it is said, not ignored.
fn refuse_sph_only_changes(old: &RunConfig, new: &RunConfig, what: &str, except: &[&str]) -> Result<(), SimError> {
    let changed: Vec<String> =
        changed_sph_only_keys(old, new).into_iter().filter(|k| !except.contains(&k.as_str())).collect();
    if changed.is_empty() {
        return Ok(());
    }
    let (verb, pronoun) = if changed.len() == 1 { ("has", "it") } else { ("have", "them") };
    Err(SimError::Input(format!(
        "{} {verb} no meaning on a grid {what} ({SPH_ONLY_WHY}): leave {pronoun} out",
        changed.join(", ")
    )))
}

/// A snapshot row a restart takes: Σ > 0 and finite, and a speed below light's (a finite 1e300
/// km/s passed, and blew the first step up naming no file).
pub(super) fn check_row(k: usize, sigma: f64, v: [f64; 2]) -> Result<(), SimError> {
    if sigma.is_finite() && sigma > 0.0 && slower_than_light(v) {
        Ok(())
    } else {
        Err(SimError::Input(format!(
            "snapshot row {k}: Σ = {sigma}, v = {v:?}; must be finite, Σ > 0, |v| below light's 299792 km/s"
        )))
    }
}

/// The model and run file with which a grid carries on an SPH run from its snapshot `snap`
/// (with `--set` overrides), checked as a restart's: not a grid snapshot (those continue with
/// [`restart`]), the keys that made the initial disc unchanged, t_end not before the
/// snapshot, and the bar's growth unchanged while it grows.
pub fn sph_start(snap: &Snapshot, overrides: &[String]) -> Result<(Model, RunConfig), SimError> {
    if is_grid_snapshot(snap) {
        return Err(SimError::Input(
            "a grid snapshot (/Parameters solver = \"grid\"); continue it with --restart".into(),
        ));
    }
    let (model, config) = model_and_config(snap, overrides)?;
    let (_, old) = model_and_config(snap, &[])?;
    // r_disk is the SPH disc's edge here (--within's default), fixed with the other disc keys.
    refuse_sph_only_changes(&old, &config, "run", &["r_disk"])?;
    // The disc outside the SPH state, and the ghosts, are the SPH run's own start.
    crate::run::restart::check_fixed_keys(&old, &config)?;
    crate::run::restart::check_time_and_growth(snap.time_gyr, &old, &config, &model)?;
    Ok((model, config))
}

/// A grid snapshot's run file, model and `/Parameters`: the run file and model as for SPH (with
/// `particles` = the number of cells and no point symmetry), plus `solver = "grid"` and the
/// grid's `spec`; the snapshot holds no SPH restart state, so `barflow run --restart` refuses it.
pub(super) fn describe(s: &mut Snapshot, config: &RunConfig, model: &Model, ext: &External, t: f64, spec: &GridSpec) {
    s.run_toml = config.to_toml_string();
    s.model_toml = model.to_toml_string();
    s.parameters = config.flat_parameters();
    s.parameters.extend([
        ("model.name".to_string(), ParamValue::Str(model.name.clone())),
        ("model.pattern_speed".to_string(), ParamValue::Float(model.pattern_speed)),
        ("model.bar_period_gyr".to_string(), ParamValue::Float(model.bar_period_gyr())),
        ("derived.tau_on_gyr".to_string(), ParamValue::Float(ext.tau_on * GYR_PER_TIME_UNIT)),
        ("derived.bar_amplitude".to_string(), ParamValue::Float(ext.ramp(t))),
        ("solver".to_string(), ParamValue::Str("grid".into())),
        ("grid.cells".to_string(), ParamValue::Int(spec.cells as i64)),
        ("grid.half_width_kpc".to_string(), ParamValue::Float(spec.half_width)),
        ("grid.cfl".to_string(), ParamValue::Float(spec.cfl)),
        ("grid.limiter".to_string(), ParamValue::Str(spec.limiter.name().into())),
        ("grid.bar_angle_deg".to_string(), ParamValue::Float(spec.bar_angle_deg)),
    ]);
}
