//! The run file (TOML): keys, defaults, validation and `--set key=value` overrides.
//!
//! ```toml
//! model = "../models/S.toml"   # relative to this file
//! sound_speed = 15.0           # km/s
//! zeta = 1.2
//! particles = 20000            # all particles, point-symmetric partners included
//! point_symmetry = true
//! t_end = 0.6                  # Gyr
//! [recycling]                  # leave out for no recycling
//! alpha = 0.3                  # Msun^-1 pc^2 Gyr^-1
//! [output]
//! every = 0.05                 # Gyr between snapshots
//! ```
//! Every other key has a default (see [`RunConfig::default`] and the README). Errors name the
//! file, the key and the value.

use crate::snapshot::ParamValue;
use orbits::TomlReader;
use std::path::{Path, PathBuf};

/// A bad run file or override: which file, which key, what value, and why. The same error as
/// a bad model file's, so both read alike.
pub type ConfigError = orbits::ModelError;

/// Artificial viscosity, eqs. (14)–(17).
#[derive(Clone, Debug, PartialEq)]
pub struct ViscosityConfig {
    /// Bulk term α of eq. (14).
    pub alpha: f64,
    /// von Neumann–Richtmyer term β of eq. (14).
    pub beta: f64,
    /// η / h_ij of eq. (15).
    pub eta: f64,
    /// Balsara switch, eqs. (16)–(17).
    pub balsara: bool,
}

/// Gas recycling, eqs. (5) and (18).
#[derive(Clone, Debug, PartialEq)]
pub struct RecyclingConfig {
    pub enabled: bool,
    /// α of eq. (5), M☉⁻¹ pc² Gyr⁻¹.
    pub alpha: f64,
    /// A particle's mass never drops below `mass_floor` × its initial mass.
    pub mass_floor: f64,
}

/// How the bar is turned on over τ_on (Section 2.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BarGrowth {
    /// The paper's words, "the non-axisymmetric part of the potential is turned on": the bar's
    /// m = 0 part is there from t = 0 and the gas starts circular in bulge + disc + ⟨Φ_bar⟩.
    NonAxisymmetric,
    /// The whole bar is turned on, its mass with it: the gas starts circular in bulge + disc.
    Whole,
}

impl BarGrowth {
    pub fn name(self) -> &'static str {
        match self {
            BarGrowth::NonAxisymmetric => "non-axisymmetric",
            BarGrowth::Whole => "whole",
        }
    }
}

/// Snapshot cadence.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputConfig {
    /// Gyr between snapshots; also a multiple of the largest time step.
    pub every: f64,
}

/// Everything a run needs besides the galaxy model. Lengths kpc, speeds km/s, times Gyr.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    /// The model file (resolved against the run file's folder by [`RunConfig::from_file`]).
    pub model: String,
    /// Isothermal sound speed c_s, km/s (eq. 4).
    pub sound_speed: f64,
    /// ζ of eq. (10); N0 = 4πζ² neighbours within 2h (eq. 12).
    pub zeta: f64,
    /// All particles at the start, point-symmetric partners included (a sink may take some later).
    pub particles: usize,
    /// Every particle has a partner at −r with −v (Section 2.2).
    pub point_symmetry: bool,
    /// End time, Gyr.
    pub t_end: f64,
    /// Initial disc radius, kpc.
    pub r_disk: f64,
    /// Inner radius of the initial disc, kpc: 0 (the paper) fills the centre; more leaves the
    /// gas an annulus r_inner < R < r_disk.
    pub r_inner: f64,
    /// 0 (the default): the initial disc is the ring lattice; n > 0: each particle is placed at
    /// random within its lattice cell, one noise realization per n (see `ic.rs`).
    pub ic_seed: u64,
    /// Beyond r_cut the pressure force is zero (Section 2.2); default r_disk.
    pub r_cut: Option<f64>,
    /// Radius of the logged and reported inflow, kpc; default [`INFLOW_RADIUS_KPC`], the
    /// paper's 1 kpc (Section 2.4). A galaxy of another size sets its own.
    pub inflow_radius: Option<f64>,
    /// Initial surface density Σ0, M☉/pc².
    pub sigma0: f64,
    /// Bar turn-on time τ_on, Gyr; default half a bar period.
    pub tau_on: Option<f64>,
    /// What is turned on over τ_on.
    pub bar_growth: BarGrowth,
    /// Courant factor on the viscous signal speed.
    pub courant: f64,
    /// Acceleration criterion dt = accel_factor √(h/|a|).
    pub accel_factor: f64,
    /// Orbital criterion dt = orbit_factor / Ω (Ω² = |a_ext|/R).
    pub orbit_factor: f64,
    /// Upper bound on the largest time step, Gyr (the step used is output.every / 2^k).
    pub dt_max: f64,
    /// Saitoh–Makino limiter: neighbours at most this many bins apart.
    pub max_bin_diff: u32,
    /// Smallest smoothing length, kpc (0 = none): the central pile-up remedy.
    pub h_min: f64,
    /// Radius of an accreting central sink, kpc (0 = none).
    pub sink_radius: f64,
    /// Pressure forces on (off turns the gas into free particles, with `viscosity` alpha = beta = 0).
    pub pressure: bool,
    pub viscosity: ViscosityConfig,
    pub recycling: RecyclingConfig,
    pub output: OutputConfig,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            model: String::new(),
            sound_speed: 15.0,
            zeta: 1.2,
            particles: 20000,
            point_symmetry: true,
            t_end: 0.6,
            r_disk: 6.0,
            r_inner: 0.0,
            ic_seed: 0,
            r_cut: None,
            inflow_radius: None,
            sigma0: 1.0,
            tau_on: None,
            bar_growth: BarGrowth::NonAxisymmetric,
            courant: 0.3,
            accel_factor: 0.3,
            orbit_factor: 0.05,
            dt_max: 0.002,
            max_bin_diff: 2,
            h_min: 0.0,
            sink_radius: 0.0,
            pressure: true,
            viscosity: ViscosityConfig { alpha: 1.0, beta: 2.0, eta: 0.1, balsara: false },
            recycling: RecyclingConfig { enabled: false, alpha: 0.3, mass_floor: 0.01 },
            output: OutputConfig { every: 0.05 },
        }
    }
}

/// An interval a run-file number must lie in. The error message quotes it and says why, so a
/// value that would only fail later (a run that never ends, forces that overflow at t = 0) is
/// refused while reading the file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    pub lo: f64,
    pub hi: f64,
    /// `lo` itself is excluded (a quantity that must be > 0 but has no natural floor).
    pub lo_open: bool,
    /// `hi` itself is excluded.
    pub hi_open: bool,
    pub unit: &'static str,
    pub why: &'static str,
}

impl Bound {
    const fn closed(lo: f64, hi: f64, unit: &'static str, why: &'static str) -> Self {
        Bound { lo, hi, lo_open: false, hi_open: false, unit, why }
    }

    const fn above(lo: f64, hi: f64, unit: &'static str, why: &'static str) -> Self {
        Bound { lo, hi, lo_open: true, hi_open: false, unit, why }
    }

    pub fn contains(&self, x: f64) -> bool {
        let lo_ok = if self.lo_open { x > self.lo } else { x >= self.lo };
        let hi_ok = if self.hi_open { x < self.hi } else { x <= self.hi };
        lo_ok && hi_ok
    }

    /// `in [0.1, 1000] km/s (why)`, for the error message.
    pub fn describe(&self) -> String {
        let (l, h) = (if self.lo_open { '(' } else { '[' }, if self.hi_open { ')' } else { ']' });
        let unit = if self.unit.is_empty() { String::new() } else { format!(" {}", self.unit) };
        format!("in {l}{}, {}{h}{unit} ({})", short(self.lo), short(self.hi), self.why)
    }
}

/// A number as short as it reads back (`1e-6`, `1e300`, `100`), for error messages and the
/// names of the inflow columns.
pub fn short(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e5).contains(&x.abs()) {
        return format!("{x:e}");
    }
    let s = format!("{x:?}");
    s.strip_suffix(".0").map_or(s.clone(), str::to_owned)
}

/// A time in Gyr as [`short`] gives it, to the year: a grid counts internal time units, so its
/// snapshot at 0.3 Gyr holds 0.30000000000000004.
pub fn short_gyr(t_gyr: f64) -> String {
    short((t_gyr * 1e9).round() / 1e9)
}

/// Shortest output.every and dt_max, Gyr (1000 yr). The smallest step is dt_max / 2^MAX_BIN
/// (see timestep.rs), 2e-16 Gyr at this floor; with every time at most [`MAX_GYR`],
/// output.every / dt_max ≤ 1e8 stays below 2^MAX_HALVINGS (so the run file's dt_max is always
/// honoured) and a run's tick count, below 2 t_end / dt_max · 2^MAX_BIN ≈ 8.6e17, fits a u64.
pub const MIN_STEP_GYR: f64 = 1e-6;
/// Longest t_end, τ_on, output.every and dt_max, Gyr: seven Hubble times.
pub const MAX_GYR: f64 = 100.0;
/// Most snapshots a run writes, t_end / output.every: a guard against runaway output (at
/// 20000 particles a snapshot is about 4.5 MB), not a recommendation.
pub const MAX_SNAPSHOTS: f64 = 10_000.0;

/// c_s, km/s: from colder than molecular gas to far hotter than any galaxy's potential holds.
pub const SOUND_SPEED: Bound =
    Bound::closed(0.1, 1000.0, "km/s", "0.1 is colder than molecular gas, 1000 hotter than any galaxy holds");
/// ζ: N0 = 4πζ² from 3 to 314 neighbours.
pub const ZETA: Bound = Bound::closed(0.5, 5.0, "", "N0 = 4 pi zeta^2 from 3 to 314 neighbours");
/// t_end, Gyr.
pub const T_END: Bound = Bound::above(0.0, MAX_GYR, "Gyr", "at most seven Hubble times");
/// output.every, Gyr (see [`MIN_STEP_GYR`]).
pub const OUTPUT_EVERY: Bound =
    Bound::closed(MIN_STEP_GYR, MAX_GYR, "Gyr", "1000 yr to 100 Gyr; shorter writes snapshots without end");
/// dt_max, Gyr (see [`MIN_STEP_GYR`]).
pub const DT_MAX: Bound = Bound::closed(MIN_STEP_GYR, MAX_GYR, "Gyr", "1000 yr to 100 Gyr; shorter steps never finish");
/// r_disk (and r_cut), kpc: from a 10 pc nuclear disc to 1 Mpc. The step length, and so the run
/// time, scales with r_disk (1e-6 kpc never finishes); beyond 1 Mpc is a unit mistake.
pub const R_DISK: Bound = Bound::closed(0.01, 1000.0, "kpc", "10 pc to 1 Mpc: smaller discs need ever shorter steps");
/// r_cut, kpc: as r_disk.
pub const R_CUT: Bound = Bound::closed(0.01, 1000.0, "kpc", "10 pc to 1 Mpc, as r_disk");
/// The inflow radius unless the run file sets one, kpc: Section 2.4 gives the rates at 1 kpc.
pub const INFLOW_RADIUS_KPC: f64 = 1.0;
/// inflow_radius, kpc: as r_disk (a radius beyond the disc is allowed: the gas may spread).
pub const INFLOW_RADIUS: Bound = Bound::closed(0.01, 1000.0, "kpc", "10 pc to 1 Mpc, as r_disk");
/// h_min, sink_radius and r_inner, kpc: also inside r_disk (checked apart).
pub const R_INSIDE: Bound = Bound::closed(0.0, 1000.0, "kpc", "0 for none; also inside r_disk");
/// h_min at most r_disk / H_MIN_DIVISOR (checked in `RunConfig::check_inside_disc`).
pub const H_MIN_DIVISOR: f64 = 10.0;
/// Σ0, M☉/pc²: from intergalactic gas to the densest nuclear discs.
pub const SIGMA0: Bound = Bound::closed(1e-6, 1e6, "Msun/pc^2", "intergalactic gas to the densest nuclear discs");
/// τ_on, Gyr: 0 (the bar on from the start) to [`MAX_GYR`] (the bar never grows in effect).
pub const TAU_ON: Bound = Bound::closed(0.0, MAX_GYR, "Gyr", "100 Gyr keeps the bar off in effect");
/// Courant factor: above 1 the Courant condition is broken, below 1e-3 the steps are a
/// thousandth of the stable one (and 1e-300 gives zero steps, non-finite forces at t = 0).
pub const COURANT: Bound = Bound::closed(1e-3, 1.0, "", "above 1 the step is unstable, below 1e-3 it collapses");
/// accel_factor and orbit_factor: below 1e-3 the steps collapse; above 10 the criterion limits
/// nothing any more (dt_max does), so a larger value is a typo.
pub const STEP_FACTOR: Bound =
    Bound::closed(1e-3, 10.0, "", "below 1e-3 the steps collapse, above 10 it limits nothing");
/// Viscosity α and β (1 and 2 usual): 100 times that damps every flow, and 1e300 overflows
/// the forces at t = 0.
pub const VISC: Bound = Bound::closed(0.0, 100.0, "", "1 and 2 are usual; 100 damps every flow");
/// η / h_ij of eq. (15): a softening of μ_ij, a fraction of h.
pub const VISC_ETA: Bound = Bound::above(0.0, 1.0, "", "a fraction of h");
/// Recycling α of eq. (5), M☉⁻¹ pc² Gyr⁻¹ (the paper: 0.3 and 3): dΣ/dt = α (Σ0² − Σ²) relaxes
/// gas of Σ ~ 1 M☉/pc² in 1/(α Σ), 1 Myr at 1e3.
pub const RECYC_ALPHA: Bound =
    Bound::closed(0.0, 1e3, "Msun^-1 pc^2 Gyr^-1", "the paper uses 0.3 and 3; 1e3 recycles in 1 Myr");
/// Mass floor, a fraction of the initial mass.
pub const MASS_FLOOR: Bound =
    Bound { lo: 0.0, hi: 1.0, lo_open: true, hi_open: true, unit: "", why: "a fraction of the initial mass" };

/// A number in `bound`, `default` if absent.
fn ranged(
    r: &TomlReader,
    t: &toml::Table,
    prefix: &str,
    key: &str,
    default: f64,
    bound: &Bound,
) -> Result<f64, ConfigError> {
    let x = r.float(t, prefix, key, default)?;
    if !bound.contains(x) {
        return Err(r.err(&format!("{prefix}{key}"), t.get(key), &format!("must be {}", bound.describe())));
    }
    Ok(x)
}

/// A number in `bound`, `None` if absent.
fn opt_ranged(r: &TomlReader, t: &toml::Table, key: &str, bound: &Bound) -> Result<Option<f64>, ConfigError> {
    match t.get(key) {
        None => Ok(None),
        Some(_) => ranged(r, t, "", key, 0.0, bound).map(Some),
    }
}

const TOP_KEYS: &[&str] = &[
    "model",
    "sound_speed",
    "zeta",
    "particles",
    "point_symmetry",
    "t_end",
    "r_disk",
    "r_inner",
    "ic_seed",
    "r_cut",
    "inflow_radius",
    "sigma0",
    "tau_on",
    "bar_growth",
    "courant",
    "accel_factor",
    "orbit_factor",
    "dt_max",
    "max_bin_diff",
    "h_min",
    "sink_radius",
    "pressure",
    "viscosity",
    "recycling",
    "output",
];
/// The run-file keys only SPH reads: the grid (`sim::grid`) has no particles, kernel, artificial
/// viscosity (`viscosity.*`), sink or particle time steps, and its disc fills the box. A grid
/// run notes them when `--set` gives them and refuses a change of them on a restart.
pub const SPH_ONLY_KEYS: &[&str] = &[
    "particles",
    "point_symmetry",
    "ic_seed",
    "r_disk",
    "r_cut",
    "courant",
    "accel_factor",
    "orbit_factor",
    "max_bin_diff",
    "h_min",
    "sink_radius",
    "pressure",
    "viscosity",
];

/// Why [`SPH_ONLY_KEYS`] mean nothing on a grid, for its notes and refusals.
pub const SPH_ONLY_WHY: &str =
    "a grid has no particles, kernel, artificial viscosity, sink or particle time steps, and its disc fills the box";

/// Whether `key` (`viscosity.alpha`, `particles`, …) is one of [`SPH_ONLY_KEYS`] or in its table.
pub fn is_sph_only_key(key: &str) -> bool {
    SPH_ONLY_KEYS.iter().any(|k| key == *k || key.strip_prefix(k).is_some_and(|rest| rest.starts_with('.')))
}

/// The SPH-only keys whose values differ between two run files, in run-file order.
pub fn changed_sph_only_keys(old: &RunConfig, new: &RunConfig) -> Vec<String> {
    let (a, b) = (old.flat_parameters(), new.flat_parameters());
    let value = |list: &[(String, ParamValue)], key: &str| list.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone());
    let mut changed: Vec<String> = Vec::new();
    for (k, _) in a.iter().chain(&b) {
        if is_sph_only_key(k) && !changed.contains(k) && value(&a, k) != value(&b, k) {
            changed.push(k.clone());
        }
    }
    changed
}

const VISC_KEYS: &[&str] = &["alpha", "beta", "eta", "balsara"];
const RECYC_KEYS: &[&str] = &["enabled", "alpha", "mass_floor"];
const OUTPUT_KEYS: &[&str] = &["every"];

/// Parse the value of a `--set key=value`: TOML if it parses as one, else a plain string.
fn parse_override_value(s: &str) -> toml::Value {
    let doc = format!("v = {s}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(s.to_string())),
        Err(_) => toml::Value::String(s.to_string()),
    }
}

/// One `--set` is one key and one value: a newline (or any control character) would let the
/// TOML parse of the value swallow or drop a second key (`sound_speed=3\nzeta=0` quietly lost
/// `zeta`), so it is refused, escaped in the message to keep it on one line.
fn reject_control_chars(o: &str) -> Result<(), ConfigError> {
    let Some(c) = o.chars().find(|c| c.is_control()) else { return Ok(()) };
    let (key, value) = o.split_once('=').unwrap_or((o, ""));
    Err(ConfigError {
        file: "--set".into(),
        key: Some(key.trim().escape_debug().to_string()),
        value: Some(format!("{value:?}")),
        message: format!(
            "contains the control character {:?} (U+{:04X}); give each key=value its own --set",
            c, c as u32
        ),
    })
}

/// Apply `key=value` overrides (dotted keys for sections: `recycling.alpha=3`) to a table.
pub fn apply_overrides(table: &mut toml::Table, overrides: &[String]) -> Result<(), ConfigError> {
    for o in overrides {
        reject_control_chars(o)?;
        let Some((key, value)) = o.split_once('=') else {
            return Err(ConfigError {
                file: "--set".into(),
                key: Some(o.clone()),
                value: None,
                message: "expected key=value".into(),
            });
        };
        let key = key.trim();
        let value = parse_override_value(value.trim());
        let parts: Vec<&str> = key.split('.').collect();
        if parts.iter().any(|p| p.is_empty()) || parts.len() > 2 {
            return Err(ConfigError {
                file: "--set".into(),
                key: Some(key.into()),
                value: Some(value.to_string()),
                message: "expected `key` or `section.key`".into(),
            });
        }
        // A whole section would replace the run file's other keys of it, silently; any other key
        // holds a value, never a table.
        let sections = [("viscosity", VISC_KEYS), ("recycling", RECYC_KEYS), ("output", OUTPUT_KEYS)];
        let section = parts.len() == 1 && sections.iter().any(|(name, _)| *name == key);
        // An unknown key is left to be named as unknown by the run file's own check.
        let known = match parts[..] {
            [k] => TOP_KEYS.contains(&k),
            [s, k] => sections.iter().any(|(name, keys)| *name == s && keys.contains(&k)),
            _ => false,
        };
        if matches!(value, toml::Value::Table(_)) && !section && known {
            return Err(ConfigError {
                file: "--set".into(),
                key: Some(key.into()),
                value: Some(value.to_string()),
                message: "must be a value (a number, string or true/false), not a table".into(),
            });
        }
        if let (toml::Value::Table(given), true) = (&value, section) {
            let each: Vec<String> = given.iter().map(|(k, v)| format!("--set {key}.{k}={v}")).collect();
            return Err(ConfigError {
                file: "--set".into(),
                key: Some(key.into()),
                value: Some(value.to_string()),
                message: format!(
                    "a table would replace every key of `{key}` the run file sets; give each key its own --set ({})",
                    if each.is_empty() { format!("--set {key}.KEY=VALUE") } else { each.join(" ") }
                ),
            });
        }
        if parts.len() == 1 {
            table.insert(key.to_string(), value);
        } else {
            let sec = table.entry(parts[0].to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            match sec {
                toml::Value::Table(s) => {
                    s.insert(parts[1].to_string(), value);
                }
                other => {
                    return Err(ConfigError {
                        file: "--set".into(),
                        key: Some(key.into()),
                        value: Some(value.to_string()),
                        message: format!("`{}` is not a section (it holds {other})", parts[0]),
                    })
                }
            }
        }
    }
    Ok(())
}

impl RunConfig {
    /// Read a run file, apply `--set key=value` overrides and validate. The model path is
    /// resolved against the run file's folder.
    pub fn from_file(path: impl AsRef<Path>, overrides: &[String]) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = TomlReader::new(&file).read(path, "run file")?;
        let mut cfg = Self::from_toml_str(&text, &file, overrides)?;
        // An empty path would name the run file's own folder. (A snapshot's run_toml may hold an
        // empty model, the model being the snapshot's own text; only a run file must name one.)
        if cfg.model.trim().is_empty() {
            let label = if overrides.is_empty() { file.clone() } else { format!("{file} (with --set)") };
            let value = toml::Value::String(cfg.model.clone());
            return Err(TomlReader::new(&label).err("model", Some(&value), "is empty: give the galaxy model file"));
        }
        let m = PathBuf::from(&cfg.model);
        if m.is_relative() {
            let base = path.parent().unwrap_or(Path::new("."));
            cfg.model = base.join(m).display().to_string();
        }
        Ok(cfg)
    }

    /// Parse run-file TOML text (with overrides); `file` names the source in errors. The model
    /// path is kept as written.
    pub fn from_toml_str(text: &str, file: &str, overrides: &[String]) -> Result<Self, ConfigError> {
        let mut table = TomlReader::new(file).parse(text)?;
        apply_overrides(&mut table, overrides)?;
        let label = if overrides.is_empty() { file.to_string() } else { format!("{file} (with --set)") };
        Self::from_table(&table, &label)
    }

    fn from_table(t: &toml::Table, file: &str) -> Result<Self, ConfigError> {
        let r = TomlReader::new(file);
        let d = RunConfig::default();
        // A model file (its pattern speed, no `model`) given where a run file belongs.
        if let (Some(v), None) = (t.get("pattern_speed"), t.get("model")) {
            let why = "this looks like a model file, not a run file: give a run file whose `model` names it (as data/runs/*.toml do)";
            return Err(r.err("pattern_speed", Some(v), why));
        }
        r.check_keys(t, "", TOP_KEYS)?;
        let model = match t.get("model") {
            Some(toml::Value::String(s)) => s.clone(),
            Some(v) => return Err(r.err("model", Some(v), "must be a string (a model file path)")),
            None => return Err(r.err("model", None, "missing: the galaxy model file")),
        };
        let particles = r.integer(t, "", "particles", d.particles as i64)?;
        let point_symmetry = r.boolean(t, "", "point_symmetry", d.point_symmetry)?;
        if !(2..=100_000_000).contains(&particles) {
            return Err(r.err("particles", t.get("particles"), "must be between 2 and 1e8"));
        }
        if point_symmetry && particles % 2 != 0 {
            return Err(r.err("particles", t.get("particles"), "must be even with point_symmetry = true"));
        }
        let max_bin_diff = r.integer(t, "", "max_bin_diff", d.max_bin_diff as i64)?;
        if !(1..=10).contains(&max_bin_diff) {
            return Err(r.err("max_bin_diff", t.get("max_bin_diff"), "must be between 1 and 10"));
        }
        let ic_seed = r.integer(t, "", "ic_seed", d.ic_seed as i64)?;
        if ic_seed < 0 {
            return Err(r.err("ic_seed", t.get("ic_seed"), "must be 0 (the lattice) or a seed up to 2^63 - 1"));
        }
        let bar_growth = match t.get("bar_growth") {
            None => d.bar_growth,
            Some(toml::Value::String(s)) if s == "non-axisymmetric" => BarGrowth::NonAxisymmetric,
            Some(toml::Value::String(s)) if s == "whole" => BarGrowth::Whole,
            Some(v) => return Err(r.err("bar_growth", Some(v), "must be \"non-axisymmetric\" or \"whole\"")),
        };
        let v = r.section(t, "viscosity", VISC_KEYS)?;
        let empty = toml::Table::new();
        let vt = v.unwrap_or(&empty);
        let viscosity = ViscosityConfig {
            alpha: ranged(&r, vt, "viscosity.", "alpha", d.viscosity.alpha, &VISC)?,
            beta: ranged(&r, vt, "viscosity.", "beta", d.viscosity.beta, &VISC)?,
            eta: ranged(&r, vt, "viscosity.", "eta", d.viscosity.eta, &VISC_ETA)?,
            balsara: r.boolean(vt, "viscosity.", "balsara", d.viscosity.balsara)?,
        };
        let rs = r.section(t, "recycling", RECYC_KEYS)?;
        let recycling = match rs {
            None => d.recycling.clone(),
            Some(rt) => RecyclingConfig {
                enabled: r.boolean(rt, "recycling.", "enabled", true)?,
                alpha: ranged(&r, rt, "recycling.", "alpha", d.recycling.alpha, &RECYC_ALPHA)?,
                mass_floor: ranged(&r, rt, "recycling.", "mass_floor", d.recycling.mass_floor, &MASS_FLOOR)?,
            },
        };
        let ot = r.section(t, "output", OUTPUT_KEYS)?.unwrap_or(&empty);
        let output = OutputConfig { every: ranged(&r, ot, "output.", "every", d.output.every, &OUTPUT_EVERY)? };
        let cfg = RunConfig {
            model,
            sound_speed: ranged(&r, t, "", "sound_speed", d.sound_speed, &SOUND_SPEED)?,
            zeta: ranged(&r, t, "", "zeta", d.zeta, &ZETA)?,
            particles: particles as usize,
            point_symmetry,
            t_end: ranged(&r, t, "", "t_end", d.t_end, &T_END)?,
            r_disk: ranged(&r, t, "", "r_disk", d.r_disk, &R_DISK)?,
            r_inner: ranged(&r, t, "", "r_inner", d.r_inner, &R_INSIDE)?,
            ic_seed: ic_seed as u64,
            r_cut: opt_ranged(&r, t, "r_cut", &R_CUT)?,
            inflow_radius: opt_ranged(&r, t, "inflow_radius", &INFLOW_RADIUS)?,
            sigma0: ranged(&r, t, "", "sigma0", d.sigma0, &SIGMA0)?,
            tau_on: opt_ranged(&r, t, "tau_on", &TAU_ON)?,
            bar_growth,
            courant: ranged(&r, t, "", "courant", d.courant, &COURANT)?,
            accel_factor: ranged(&r, t, "", "accel_factor", d.accel_factor, &STEP_FACTOR)?,
            orbit_factor: ranged(&r, t, "", "orbit_factor", d.orbit_factor, &STEP_FACTOR)?,
            dt_max: ranged(&r, t, "", "dt_max", d.dt_max, &DT_MAX)?,
            max_bin_diff: max_bin_diff as u32,
            h_min: ranged(&r, t, "", "h_min", d.h_min, &R_INSIDE)?,
            sink_radius: ranged(&r, t, "", "sink_radius", d.sink_radius, &R_INSIDE)?,
            pressure: r.boolean(t, "", "pressure", d.pressure)?,
            viscosity,
            recycling,
            output,
        };
        cfg.check_inside_disc(&r, t)?;
        cfg.check_output_grid(&r, t, ot)?;
        Ok(cfg)
    }

    /// The bounds every smoothing length is kept within: `h_min` below, and r_disk above, where
    /// the kernel's reach 2h spans the whole initial disc, so a larger h finds no more gas (a
    /// particle thrown far out would otherwise double its h at every step).
    pub fn bounded_h(&self, h: f64) -> f64 {
        h.clamp(self.h_min, self.r_disk)
    }

    /// r_inner and sink_radius are radii inside the initial disc: an annulus or a sink as large
    /// as the disc leaves no gas to simulate. h_min is a remedy for the central pile-up (h
    /// itself stays near 0.01 kpc in the Table 1 runs); a floor above r_disk / [`H_MIN_DIVISOR`]
    /// smooths the whole flow away and makes every particle a neighbour of a good part of the
    /// disc (h_min = 5.9 kpc at 2000 particles: over 100 times the work per step).
    fn check_inside_disc(&self, r: &TomlReader, t: &toml::Table) -> Result<(), ConfigError> {
        let rd = short(self.r_disk);
        let h_max = self.r_disk / H_MIN_DIVISOR;
        let below = format!("must be below r_disk = {rd} kpc");
        let checks = [
            ("r_inner", self.r_inner < self.r_disk, below.clone()),
            ("sink_radius", self.sink_radius < self.r_disk, below),
            ("h_min", self.h_min <= h_max, format!("must be at most r_disk / {H_MIN_DIVISOR} = {} kpc", short(h_max))),
        ];
        for (key, ok, why) in checks {
            if !ok {
                return Err(r.err(key, t.get(key), &why));
            }
        }
        Ok(())
    }

    /// Does `t_gyr` fall on the output grid, a whole multiple of `every` (to 1e-6 of one, the
    /// rounding of decimal times: 0.6 / 0.05 is 11.999999999999998)? Snapshots are numbered
    /// t / output.every, so t_end and every restart's time must.
    pub fn on_output_grid(t_gyr: f64, every: f64) -> bool {
        let k = t_gyr / every;
        (k - k.round()).abs() <= 1e-6
    }

    /// The number of the snapshot at `t_gyr`, a time on the output grid ([`Self::on_output_grid`]):
    /// t / output.every, to the nearest whole number. The last snapshot's is `output_number(t_end)`.
    pub fn output_number(&self, t_gyr: f64) -> usize {
        (t_gyr / self.output.every).round() as usize
    }

    /// Snapshots fall on whole multiples of output.every, and at most [`MAX_SNAPSHOTS`] of them
    /// (the bounds of t_end and output.every alone still allow 1e8).
    fn check_output_grid(&self, r: &TomlReader, t: &toml::Table, ot: &toml::Table) -> Result<(), ConfigError> {
        let n_out = self.t_end / self.output.every;
        if n_out.round() > MAX_SNAPSHOTS {
            let why = format!(
                "t_end / output.every = {n_out:.3e} snapshots, more than {MAX_SNAPSHOTS}; \
                 raise output.every or lower t_end = {}",
                short(self.t_end)
            );
            return Err(r.err("output.every", ot.get("every"), &why));
        }
        if !Self::on_output_grid(self.t_end, self.output.every) || n_out.round() < 1.0 {
            return Err(r.err(
                "t_end",
                t.get("t_end"),
                &format!("must be a whole multiple of output.every = {}", self.output.every),
            ));
        }
        Ok(())
    }

    /// τ_on in effect (Gyr): the run file's, or half the model's bar period (Section 2.2:
    /// "approximately one half the rotation period of the bar").
    pub fn tau_on_gyr(&self, model: &orbits::Model) -> f64 {
        self.tau_on.unwrap_or(0.5 * model.bar_period_gyr())
    }

    /// r_cut in effect (kpc).
    pub fn r_cut(&self) -> f64 {
        self.r_cut.unwrap_or(self.r_disk)
    }

    /// Inflow radius in effect (kpc).
    pub fn inflow_radius(&self) -> f64 {
        self.inflow_radius.unwrap_or(INFLOW_RADIUS_KPC)
    }

    /// The configuration as run-file TOML (every key, defaults included), e.g. for snapshots.
    pub fn to_toml_string(&self) -> String {
        let mut s = String::new();
        s += &format!("model = {}\n", orbits::toml_reader::toml_string(&self.model));
        s += &format!("sound_speed = {:?}\n", self.sound_speed);
        s += &format!("zeta = {:?}\n", self.zeta);
        s += &format!("particles = {}\n", self.particles);
        s += &format!("point_symmetry = {}\n", self.point_symmetry);
        s += &format!("t_end = {:?}\n", self.t_end);
        s += &format!("r_disk = {:?}\n", self.r_disk);
        s += &format!("r_inner = {:?}\n", self.r_inner);
        if self.ic_seed != 0 {
            s += &format!("ic_seed = {}\n", self.ic_seed);
        }
        if let Some(r) = self.r_cut {
            s += &format!("r_cut = {r:?}\n");
        }
        if let Some(r) = self.inflow_radius {
            s += &format!("inflow_radius = {r:?}\n");
        }
        s += &format!("sigma0 = {:?}\n", self.sigma0);
        if let Some(t) = self.tau_on {
            s += &format!("tau_on = {t:?}\n");
        }
        s += &format!("bar_growth = {}\n", orbits::toml_reader::toml_string(self.bar_growth.name()));
        s += &format!("courant = {:?}\n", self.courant);
        s += &format!("accel_factor = {:?}\n", self.accel_factor);
        s += &format!("orbit_factor = {:?}\n", self.orbit_factor);
        s += &format!("dt_max = {:?}\n", self.dt_max);
        s += &format!("max_bin_diff = {}\n", self.max_bin_diff);
        s += &format!("h_min = {:?}\n", self.h_min);
        s += &format!("sink_radius = {:?}\n", self.sink_radius);
        s += &format!("pressure = {}\n", self.pressure);
        let v = &self.viscosity;
        s += &format!(
            "[viscosity]\nalpha = {:?}\nbeta = {:?}\neta = {:?}\nbalsara = {}\n",
            v.alpha, v.beta, v.eta, v.balsara
        );
        if self.recycling.enabled {
            let rc = &self.recycling;
            s += &format!("[recycling]\nalpha = {:?}\nmass_floor = {:?}\n", rc.alpha, rc.mass_floor);
        }
        s += &format!("[output]\nevery = {:?}\n", self.output.every);
        s
    }

    /// Flat `key = value` pairs (dotted for sections) for the snapshot's /Parameters attributes.
    pub fn flat_parameters(&self) -> Vec<(String, ParamValue)> {
        let table: toml::Table = self.to_toml_string().parse().expect("own TOML parses");
        let mut out = Vec::new();
        fn conv(v: &toml::Value) -> Option<ParamValue> {
            match v {
                toml::Value::Float(x) => Some(ParamValue::Float(*x)),
                toml::Value::Integer(i) => Some(ParamValue::Int(*i)),
                toml::Value::Boolean(b) => Some(ParamValue::Bool(*b)),
                toml::Value::String(s) => Some(ParamValue::Str(s.clone())),
                _ => None,
            }
        }
        for (k, v) in &table {
            if let toml::Value::Table(sub) = v {
                for (k2, v2) in sub {
                    if let Some(p) = conv(v2) {
                        out.push((format!("{k}.{k2}"), p));
                    }
                }
            } else if let Some(p) = conv(v) {
                out.push((k.clone(), p));
            }
        }
        if !self.recycling.enabled {
            out.push(("recycling.enabled".into(), ParamValue::Bool(false)));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "model = \"../models/S.toml\"\nsound_speed = 15.0\n[output]\nevery = 0.05\n";

    #[test]
    fn sph_only_keys_are_named_with_their_tables_and_only_their_changes_count() {
        assert!(is_sph_only_key("viscosity.alpha") && is_sph_only_key("particles") && is_sph_only_key("r_cut"));
        assert!(
            !is_sph_only_key("viscosityx") && !is_sph_only_key("sound_speed") && !is_sph_only_key("recycling.alpha")
        );
        let base = RunConfig::from_toml_str(BASE, "x.toml", &[]).unwrap();
        let set = |o: &[&str]| {
            let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
            RunConfig::from_toml_str(BASE, "x.toml", &o).unwrap()
        };
        assert!(changed_sph_only_keys(&base, &set(&["sound_speed=10", "particles=20000"])).is_empty());
        let mut changed = changed_sph_only_keys(&base, &set(&["viscosity.beta=1", "r_cut=3"]));
        changed.sort();
        assert_eq!(changed, ["r_cut", "viscosity.beta"]);
    }

    #[test]
    fn defaults_and_round_trip() {
        let c = RunConfig::from_toml_str(BASE, "x.toml", &[]).unwrap();
        assert_eq!(c.particles, 20000);
        assert!(c.point_symmetry);
        assert_eq!(c.r_cut(), 6.0);
        assert_eq!(c.inflow_radius(), 1.0);
        assert!(!c.recycling.enabled);
        let again = RunConfig::from_toml_str(&c.to_toml_string(), "y.toml", &[]).unwrap();
        assert_eq!(c, again);
        // A model path with what Rust's `{:?}` escapes but TOML does not read (a decomposed
        // accent, as folders copied from macOS have; a zero-width joiner) and a quote and
        // backslash round-trips, and gives the snapshot's /Parameters (this panicked).
        let odd = RunConfig { model: "/data/Cafe\u{301}/\u{200d}\"q\"\\S.toml".into(), ..c };
        let again = RunConfig::from_toml_str(&odd.to_toml_string(), "y.toml", &[]).unwrap();
        assert_eq!(again.model, odd.model);
        assert!(odd.flat_parameters().iter().any(|(k, v)| k == "model" && *v == ParamValue::Str(odd.model.clone())));
    }

    #[test]
    fn overrides_every_key_kind() {
        let o: Vec<String> = [
            "sound_speed=25",
            "recycling.alpha=3",
            "viscosity.balsara=true",
            "point_symmetry=false",
            "particles=1001",
            "bar_growth=whole",
            "r_inner=1.5",
            "ic_seed=7",
            "inflow_radius=0.25",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let c = RunConfig::from_toml_str(BASE, "x.toml", &o).unwrap();
        assert_eq!(c.sound_speed, 25.0);
        assert!(c.recycling.enabled && c.recycling.alpha == 3.0);
        assert!(c.viscosity.balsara);
        assert_eq!(c.particles, 1001);
        assert_eq!(c.bar_growth, BarGrowth::Whole);
        assert_eq!(c.r_inner, 1.5);
        assert_eq!(c.ic_seed, 7);
        assert_eq!(c.inflow_radius(), 0.25);
        let again = RunConfig::from_toml_str(&c.to_toml_string(), "y.toml", &[]).unwrap();
        assert_eq!(c, again);
    }

    #[test]
    fn errors_name_key_and_value() {
        let e = RunConfig::from_toml_str(BASE, "x.toml", &["sound_speed=-3".into()]).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("sound_speed"));
        assert!(e.to_string().contains("-3"), "{e}");
        let e = RunConfig::from_toml_str(BASE, "x.toml", &["sound_sped=3".into()]).unwrap_err();
        assert!(e.to_string().contains("sound_sped") && e.to_string().contains("unknown"), "{e}");
        let e = RunConfig::from_toml_str(BASE, "x.toml", &["particles=20001".into()]).unwrap_err();
        assert!(e.to_string().contains("even"), "{e}");
        let e = RunConfig::from_toml_str(BASE, "x.toml", &["t_end=0.33".into()]).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("t_end"));
        let e = RunConfig::from_toml_str(BASE, "x.toml", &["zeta=abc".into()]).unwrap_err();
        assert!(e.to_string().contains("\"abc\""), "{e}");
        let e = RunConfig::from_toml_str("sound_speed = 3\n", "x.toml", &[]).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("model"));
        // `--set model=` named the run file's folder as the model file ("not a regular file").
        let file = std::env::temp_dir().join(format!("barflow-empty-model-{}.toml", std::process::id()));
        std::fs::write(&file, BASE).unwrap();
        let e = RunConfig::from_file(&file, &["model=".into()]).unwrap_err();
        assert!(e.key.as_deref() == Some("model") && e.to_string().contains("is empty"), "{e}");
        assert!(e.to_string().contains("(with --set)"), "{e}");
        std::fs::remove_file(&file).ok();
        let e = RunConfig::from_toml_str(BASE, "x.toml", &["bar_growth=mass".into()]).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("bar_growth"));
        assert!(e.to_string().contains("mass") && e.to_string().contains("whole"), "{e}");
        let e = RunConfig::from_toml_str(BASE, "x.toml", &["r_inner=6".into()]).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("r_inner"));
        assert!(e.to_string().contains("r_disk"), "{e}");
        let e = RunConfig::from_toml_str(BASE, "x.toml", &["ic_seed=-1".into()]).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("ic_seed"));
        assert!(e.to_string().contains("-1"), "{e}");
    }

    fn set(o: &[&str]) -> Result<RunConfig, ConfigError> {
        let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
        RunConfig::from_toml_str(BASE, "x.toml", &o)
    }

    /// The numeric override is refused; the error names `key` and the value, on one short line.
    fn refused(o: &str, key: &str) -> ConfigError {
        let e = set(&[o]).expect_err(o);
        assert_eq!(e.key.as_deref(), Some(key), "{o}: {e}");
        let value: f64 = o.split_once('=').unwrap().1.parse().unwrap();
        assert_eq!(e.value.as_deref().and_then(|v| v.parse().ok()), Some(value), "{o}: {e}");
        assert!(e.to_string().len() < 200 && !e.to_string().contains('\n'), "{o}: {e}");
        e
    }

    #[test]
    fn runaway_output_and_steps_are_refused() {
        // Each of these passed and then wrote snapshots (or stepped) without end.
        for (o, key) in [("output.every=1e-300", "output.every"), ("t_end=1e300", "t_end"), ("dt_max=1e-300", "dt_max")]
        {
            let e = refused(o, key);
            assert!(e.message.contains("Gyr") && e.message.contains("100"), "{e}");
        }
        // Within the bounds one by one, but 1e5 snapshots.
        let e = set(&["t_end=100", "output.every=0.001"]).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("output.every"));
        assert!(e.message.contains("10000") && e.message.contains("t_end"), "{e}");
        // The limits themselves are fine.
        let c = set(&["t_end=100", "output.every=0.01", "dt_max=1e-6"]).unwrap();
        assert_eq!((c.t_end, c.output.every, c.dt_max), (100.0, 0.01, 1e-6));
        assert!(set(&["t_end=0.01", "output.every=1e-6"]).is_ok());
    }

    #[test]
    fn bounds_fit_the_tick_grid() {
        use crate::timestep::{TimeLine, MAX_BIN, MAX_HALVINGS};
        // The run file's dt_max is always honoured (TimeLine halves output.every at most
        // MAX_HALVINGS times) and t_end in ticks fits a u64, at every corner of the bounds.
        assert!(MAX_GYR / MIN_STEP_GYR < f64::from(1u32 << MAX_HALVINGS));
        for every in [MIN_STEP_GYR, 1e-3, 0.05, 1.0, MAX_GYR] {
            for dt_max in [MIN_STEP_GYR, 1e-3, 0.002, MAX_GYR] {
                let n_out = (MAX_GYR / every).min(MAX_SNAPSHOTS).round();
                let tl = TimeLine::new(every, dt_max);
                let dt = tl.gyr(tl.dt_max_ticks());
                assert!(dt <= dt_max * (1.0 + 1e-9) && dt <= every * (1.0 + 1e-9), "{every} {dt_max}: {dt}");
                let end = tl.every_ticks.checked_mul(n_out as u64).expect("t_end in ticks fits a u64");
                assert!(end >> MAX_BIN >= 1, "{every} {dt_max}");
                assert_eq!(tl.sync_ticks_of_gyr(n_out * every), Some(end), "{every} {dt_max}");
            }
        }
    }

    #[test]
    fn absurd_values_are_refused_naming_key_and_bound() {
        // Each of these was accepted and then failed at t = 0 (non-finite forces), hung or panicked.
        let cases = [
            ("sound_speed=1e300", "sound_speed"),
            ("sound_speed=0.01", "sound_speed"),
            ("zeta=6", "zeta"),
            ("h_min=1e300", "h_min"),
            ("h_min=6", "h_min"),
            ("sink_radius=6.5", "sink_radius"),
            ("r_inner=-1", "r_inner"),
            ("courant=1e-300", "courant"),
            ("courant=1.5", "courant"),
            ("accel_factor=0.0005", "accel_factor"),
            ("orbit_factor=1e300", "orbit_factor"),
            ("viscosity.alpha=101", "viscosity.alpha"),
            ("viscosity.beta=1e300", "viscosity.beta"),
            ("viscosity.eta=0", "viscosity.eta"),
            ("viscosity.eta=1.5", "viscosity.eta"),
            ("r_disk=1e100", "r_disk"),
            ("r_disk=1e-6", "r_disk"),
            ("r_cut=1e300", "r_cut"),
            ("inflow_radius=0", "inflow_radius"),
            ("inflow_radius=1e300", "inflow_radius"),
            ("sigma0=1e-7", "sigma0"),
            ("sigma0=1e7", "sigma0"),
            ("tau_on=101", "tau_on"),
            ("tau_on=-1", "tau_on"),
            ("recycling.alpha=1e9", "recycling.alpha"),
            ("recycling.mass_floor=1", "recycling.mass_floor"),
        ];
        for (o, key) in cases {
            let e = refused(o, key);
            assert!(e.message.starts_with("must be"), "{o}: {e}");
        }
        assert!(refused("h_min=0.61", "h_min").message.contains("r_disk / 10 = 0.6 kpc"));
        assert!(refused("sink_radius=6", "sink_radius").message.contains("r_disk = 6 kpc"));
        assert!(refused("sound_speed=1e300", "sound_speed").message.contains("[0.1, 1000] km/s"));
        // The ends of each range are accepted.
        let o = [
            "sound_speed=1000",
            "r_disk=0.01",
            "h_min=0.0005",
            "courant=1e-3",
            "accel_factor=10",
            "viscosity.alpha=100",
            "viscosity.eta=1",
            "tau_on=100",
            "sigma0=1e6",
            "recycling.alpha=1e3",
        ];
        let c = set(&o).unwrap();
        assert_eq!((c.sound_speed, c.r_disk, c.tau_on, c.recycling.alpha), (1000.0, 0.01, Some(100.0), 1e3));
    }

    /// A section key under a scalar names the value given, not the scalar's (it showed the
    /// model path for `model.pattern_speed=40`).
    #[test]
    fn a_section_key_under_a_scalar_names_the_value_given() {
        let e = refused("model.pattern_speed=40", "model.pattern_speed");
        assert!(e.to_string().contains("`model` is not a section"), "{e}");
    }

    #[test]
    fn every_run_file_in_data_runs_parses() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/runs");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let c = RunConfig::from_file(&path, &[]).unwrap_or_else(|e| panic!("{e}"));
                assert!(Path::new(&c.model).is_file(), "{}: model {}", path.display(), c.model);
                n += 1;
            }
        }
        assert!(n >= 10, "{n} run files in {}", dir.display());
    }

    #[test]
    fn set_with_a_control_character_is_refused() {
        // The newline used to end the value, and `zeta=0` after it was silently dropped.
        for o in ["sound_speed=3\nzeta=0", "sound_speed=3\r", "sound\u{7}speed=3", "model=a\tb.toml"] {
            let e = set(&[o]).expect_err(o);
            let text = e.to_string();
            assert_eq!(e.file, "--set", "{text}");
            assert!(text.contains("control character") && !text.contains(['\n', '\r', '\t', '\u{7}']), "{text}");
            assert!(text.contains(o.split_once(['=', '\u{7}']).unwrap().0), "{text}");
        }
        let e = set(&["sound_speed=3\nzeta=0"]).unwrap_err();
        assert!(e.to_string().contains(r#""3\nzeta=0""#), "{e}");
    }

    #[test]
    fn set_of_a_whole_section_is_refused_not_replacing_its_other_keys() {
        // `viscosity={beta=1}` had dropped the run file's viscosity.alpha for its default, silently.
        let toml = format!("{BASE}[viscosity]\nalpha = 0.5\n");
        let set_on = |o: &str| RunConfig::from_toml_str(&toml, "x.toml", &[o.to_string()]);
        for o in ["viscosity={beta=1}", "viscosity={}", "recycling = { alpha = 3 }"] {
            let text = set_on(o).expect_err(o).to_string();
            assert!(text.contains("give each key its own --set"), "{text}");
        }
        assert!(set_on("viscosity={beta=1}").unwrap_err().to_string().contains("--set viscosity.beta=1"));
        // A section's key, or a key outside one, holds a value: no `--set viscosity.alpha.a=1` or
        // `--set sound_speed.a=1` to suggest.
        for o in ["viscosity.alpha={a=1}", "sound_speed={a=1}"] {
            assert!(set_on(o).unwrap_err().to_string().contains("must be a value"), "{o}");
        }
        // An unknown key is named as unknown, table or not.
        for o in ["foo={a=1}", "viscosity.foo={a=1}"] {
            let text = set_on(o).unwrap_err().to_string();
            assert!(text.contains("unknown"), "{o}: {text}");
        }
        let c = set_on("viscosity.beta=1").unwrap();
        assert_eq!((c.viscosity.alpha, c.viscosity.beta), (0.5, 1.0));
    }
}
