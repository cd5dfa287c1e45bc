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
    /// All particles, point-symmetric partners included.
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

/// Apply `key=value` overrides (dotted keys for sections: `recycling.alpha=3`) to a table.
pub fn apply_overrides(table: &mut toml::Table, overrides: &[String]) -> Result<(), ConfigError> {
    for o in overrides {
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
                        value: Some(other.to_string()),
                        message: format!("`{}` is not a section", parts[0]),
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
            return Err(r.err("ic_seed", t.get("ic_seed"), "must be 0 (the lattice) or a positive seed"));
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
            alpha: r.non_negative(vt, "viscosity.", "alpha", d.viscosity.alpha)?,
            beta: r.non_negative(vt, "viscosity.", "beta", d.viscosity.beta)?,
            eta: r.positive(vt, "viscosity.", "eta", d.viscosity.eta)?,
            balsara: r.boolean(vt, "viscosity.", "balsara", d.viscosity.balsara)?,
        };
        let rs = r.section(t, "recycling", RECYC_KEYS)?;
        let recycling = match rs {
            None => d.recycling.clone(),
            Some(rt) => {
                let mass_floor = r.positive(rt, "recycling.", "mass_floor", d.recycling.mass_floor)?;
                if mass_floor >= 1.0 {
                    return Err(r.err("recycling.mass_floor", rt.get("mass_floor"), "must be below 1"));
                }
                RecyclingConfig {
                    enabled: r.boolean(rt, "recycling.", "enabled", true)?,
                    alpha: r.non_negative(rt, "recycling.", "alpha", d.recycling.alpha)?,
                    mass_floor,
                }
            }
        };
        let ot = r.section(t, "output", OUTPUT_KEYS)?.unwrap_or(&empty);
        let output = OutputConfig { every: r.positive(ot, "output.", "every", d.output.every)? };
        let cfg = RunConfig {
            model,
            sound_speed: r.positive(t, "", "sound_speed", d.sound_speed)?,
            zeta: r.positive(t, "", "zeta", d.zeta)?,
            particles: particles as usize,
            point_symmetry,
            t_end: r.positive(t, "", "t_end", d.t_end)?,
            r_disk: r.positive(t, "", "r_disk", d.r_disk)?,
            r_inner: r.non_negative(t, "", "r_inner", d.r_inner)?,
            ic_seed: ic_seed as u64,
            r_cut: r.opt_positive(t, "", "r_cut")?,
            sigma0: r.positive(t, "", "sigma0", d.sigma0)?,
            tau_on: match t.get("tau_on") {
                None => None,
                Some(_) => Some(r.non_negative(t, "", "tau_on", 0.0)?),
            },
            bar_growth,
            courant: r.positive(t, "", "courant", d.courant)?,
            accel_factor: r.positive(t, "", "accel_factor", d.accel_factor)?,
            orbit_factor: r.positive(t, "", "orbit_factor", d.orbit_factor)?,
            dt_max: r.positive(t, "", "dt_max", d.dt_max)?,
            max_bin_diff: max_bin_diff as u32,
            h_min: r.non_negative(t, "", "h_min", d.h_min)?,
            sink_radius: r.non_negative(t, "", "sink_radius", d.sink_radius)?,
            pressure: r.boolean(t, "", "pressure", d.pressure)?,
            viscosity,
            recycling,
            output,
        };
        if cfg.courant > 1.0 {
            return Err(r.err("courant", t.get("courant"), "must not exceed 1"));
        }
        if cfg.r_inner >= cfg.r_disk {
            return Err(r.err("r_inner", t.get("r_inner"), &format!("must be below r_disk = {}", cfg.r_disk)));
        }
        if cfg.zeta < 0.5 || cfg.zeta > 5.0 {
            return Err(r.err("zeta", t.get("zeta"), "must be between 0.5 and 5"));
        }
        let n_out = cfg.t_end / cfg.output.every;
        if (n_out - n_out.round()).abs() > 1e-6 || n_out.round() < 1.0 {
            return Err(r.err(
                "t_end",
                t.get("t_end"),
                &format!("must be a whole multiple of output.every = {}", cfg.output.every),
            ));
        }
        Ok(cfg)
    }

    /// τ_on in effect (Gyr): the run file's, or half the model's bar period.
    pub fn tau_on_gyr(&self, model: &orbits::Model) -> f64 {
        self.tau_on.unwrap_or(0.5 * model.bar_period_gyr())
    }

    /// r_cut in effect (kpc).
    pub fn r_cut(&self) -> f64 {
        self.r_cut.unwrap_or(self.r_disk)
    }

    /// The configuration as run-file TOML (every key, defaults included), e.g. for snapshots.
    pub fn to_toml_string(&self) -> String {
        let mut s = String::new();
        s += &format!("model = {:?}\n", self.model);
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
        s += &format!("sigma0 = {:?}\n", self.sigma0);
        if let Some(t) = self.tau_on {
            s += &format!("tau_on = {t:?}\n");
        }
        s += &format!("bar_growth = {:?}\n", self.bar_growth.name());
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
    fn defaults_and_round_trip() {
        let c = RunConfig::from_toml_str(BASE, "x.toml", &[]).unwrap();
        assert_eq!(c.particles, 20000);
        assert!(c.point_symmetry);
        assert_eq!(c.r_cut(), 6.0);
        assert!(!c.recycling.enabled);
        let again = RunConfig::from_toml_str(&c.to_toml_string(), "y.toml", &[]).unwrap();
        assert_eq!(c, again);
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
}
