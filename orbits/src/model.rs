//! The galaxy model file (TOML), its validation, and `Model`: the components plus Ω_p.
//!
//! ```toml
//! name = "S"
//! pattern_speed = 32.0      # km/s/kpc
//! [bulge]                   # modified Hubble, eq. (1)
//! rho0 = 23.6               # Msun/pc^3
//! r_core = 0.33             # kpc
//! [disk]                    # Kuzmin-Toomre, eq. (2)
//! mass = 2.3e11             # Msun
//! scale = 14.1              # kpc
//! [bar]                     # Ferrers n=1, eq. (3), b = c
//! rho0 = 0.2238             # Msun/pc^3
//! a = 5.0                   # kpc
//! b = 2.0                   # kpc
//! ```
//! Every component is optional. Errors name the file, the key and the value.

use crate::potential::{FerrersBar, HubbleBulge, KuzminDisk, Mat3, Potential, Vec3};
use crate::toml_reader::TomlReader;
use crate::units::{GYR_PER_TIME_UNIT, MSUN_PER_PC3};
use std::f64::consts::PI;
use std::fmt;
use std::path::Path;

/// A bad model file: which file, which key, what value, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    pub file: String,
    pub key: Option<String>,
    pub value: Option<String>,
    pub message: String,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(k) = &self.key {
            write!(f, ": key `{k}`")?;
        }
        if let Some(v) = &self.value {
            write!(f, " = {v}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ModelError {}

/// A barred galaxy: optional bulge, disc and bar, and the bar's pattern speed.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub name: String,
    /// Ω_p in km/s/kpc, counterclockwise about +z.
    pub pattern_speed: f64,
    pub bulge: Option<HubbleBulge>,
    pub disk: Option<KuzminDisk>,
    pub bar: Option<FerrersBar>,
}

/// Which component of a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    Bulge,
    Disk,
    Bar,
}

impl Component {
    pub const ALL: [Component; 3] = [Component::Bulge, Component::Disk, Component::Bar];
    pub fn name(self) -> &'static str {
        match self {
            Component::Bulge => "bulge",
            Component::Disk => "disk",
            Component::Bar => "bar",
        }
    }
}

const TOP_KEYS: &[&str] = &["name", "pattern_speed", "bulge", "disk", "bar"];
const BULGE_KEYS: &[&str] = &["rho0", "r_core"];
const DISK_KEYS: &[&str] = &["mass", "scale"];
const BAR_KEYS: &[&str] = &["rho0", "a", "b"];

impl Model {
    /// Read and validate a model file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = TomlReader::new(&file).read(path, "model file")?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        Self::from_toml_str(&text, &file, &stem)
    }

    /// Parse a model from TOML text; `file` names the source in errors and `default_name`
    /// is used when the text has no `name`.
    pub fn from_toml_str(text: &str, file: &str, default_name: &str) -> Result<Self, ModelError> {
        let r = TomlReader::new(file);
        let table = r.parse(text)?;
        r.check_keys(&table, "", TOP_KEYS)?;
        let name = match table.get("name") {
            None => default_name.to_string(),
            Some(toml::Value::String(s)) => s.clone(),
            Some(v) => return Err(r.err("name", Some(v), "must be a string")),
        };
        let pattern_speed = r.required_positive(&table, "", "pattern_speed")?;
        let bulge = match r.section(&table, "bulge", BULGE_KEYS)? {
            None => None,
            Some(t) => Some(HubbleBulge::new(
                r.required_positive(t, "bulge.", "rho0")? * MSUN_PER_PC3,
                r.required_positive(t, "bulge.", "r_core")?,
            )),
        };
        let disk = match r.section(&table, "disk", DISK_KEYS)? {
            None => None,
            Some(t) => Some(KuzminDisk::new(
                r.required_positive(t, "disk.", "mass")?,
                r.required_positive(t, "disk.", "scale")?,
            )),
        };
        let bar = match r.section(&table, "bar", BAR_KEYS)? {
            None => None,
            Some(t) => {
                let rho0 = r.required_positive(t, "bar.", "rho0")?;
                let a = r.required_positive(t, "bar.", "a")?;
                let b = r.required_positive(t, "bar.", "b")?;
                if b > a {
                    return Err(r.err(
                        "bar.b",
                        t.get("b"),
                        &format!("must not exceed bar.a = {a} (the bar lies along x)"),
                    ));
                }
                Some(FerrersBar::new(rho0 * MSUN_PER_PC3, a, b))
            }
        };
        Ok(Model { name, pattern_speed, bulge, disk, bar })
    }

    /// The model as TOML in the file schema, so a snapshot can carry it whole.
    pub fn to_toml_string(&self) -> String {
        let mut s = format!("name = {:?}\npattern_speed = {:?}\n", self.name, self.pattern_speed);
        if let Some(b) = &self.bulge {
            s += &format!("[bulge]\nrho0 = {:?}\nr_core = {:?}\n", b.rho0 / MSUN_PER_PC3, b.r_core);
        }
        if let Some(d) = &self.disk {
            s += &format!("[disk]\nmass = {:?}\nscale = {:?}\n", d.mass, d.scale);
        }
        if let Some(b) = &self.bar {
            s += &format!("[bar]\nrho0 = {:?}\na = {:?}\nb = {:?}\n", b.rho0 / MSUN_PER_PC3, b.a, b.b);
        }
        s
    }

    /// The same model without its bar (Ω_p kept): the axisymmetric background.
    pub fn without_bar(&self) -> Model {
        Model { bar: None, ..self.clone() }
    }

    /// One component as a potential, if present.
    pub fn component(&self, c: Component) -> Option<&dyn Potential> {
        match c {
            Component::Bulge => self.bulge.as_ref().map(|p| p as &dyn Potential),
            Component::Disk => self.disk.as_ref().map(|p| p as &dyn Potential),
            Component::Bar => self.bar.as_ref().map(|p| p as &dyn Potential),
        }
    }

    /// The components present, in bulge, disk, bar order.
    pub fn components(&self) -> impl Iterator<Item = (Component, &dyn Potential)> {
        Component::ALL.into_iter().filter_map(|c| self.component(c).map(|p| (c, p)))
    }

    /// Bar rotation period 2π/Ω_p, in Gyr.
    pub fn bar_period_gyr(&self) -> f64 {
        2.0 * PI / self.pattern_speed * GYR_PER_TIME_UNIT
    }

    /// Effective potential in the bar frame, Φ_eff = Φ − ½Ω_p²R², in (km/s)².
    pub fn effective_potential(&self, x: f64, y: f64) -> f64 {
        self.potential([x, y, 0.0]) - 0.5 * self.pattern_speed.powi(2) * (x * x + y * y)
    }

    /// Jacobi energy E_J = ½v² + Φ − ½Ω_p²R² of a bar-frame state, in (km/s)².
    pub fn jacobi_energy(&self, x: f64, y: f64, vx: f64, vy: f64) -> f64 {
        0.5 * (vx * vx + vy * vy) + self.effective_potential(x, y)
    }
}

impl Potential for Model {
    fn potential(&self, p: Vec3) -> f64 {
        self.components().map(|(_, c)| c.potential(p)).sum()
    }

    fn acceleration(&self, p: Vec3) -> Vec3 {
        let mut a = [0.0; 3];
        for (_, c) in self.components() {
            let ac = c.acceleration(p);
            for i in 0..3 {
                a[i] += ac[i];
            }
        }
        a
    }

    /// Static dispatch over the concrete components: this is the hot path.
    #[inline]
    fn acceleration_plane(&self, x: f64, y: f64) -> [f64; 2] {
        let mut a = [0.0; 2];
        let mut add = |b: [f64; 2]| {
            a[0] += b[0];
            a[1] += b[1];
        };
        if let Some(c) = &self.bulge {
            add(c.acceleration_plane(x, y));
        }
        if let Some(c) = &self.disk {
            add(c.acceleration_plane(x, y));
        }
        if let Some(c) = &self.bar {
            add(c.acceleration_plane(x, y));
        }
        a
    }

    fn hessian(&self, p: Vec3) -> Mat3 {
        let mut h = [[0.0; 3]; 3];
        for (_, c) in self.components() {
            let hc = c.hessian(p);
            for i in 0..3 {
                for j in 0..3 {
                    h[i][j] += hc[i][j];
                }
            }
        }
        h
    }

    fn density(&self, p: Vec3) -> f64 {
        self.components().map(|(_, c)| c.density(p)).sum()
    }

    fn total_mass(&self) -> Option<f64> {
        self.components().map(|(_, c)| c.total_mass()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: &str = "name = \"S\"\npattern_speed = 32.0\n[bulge]\nrho0 = 23.6\nr_core = 0.33\n[disk]\nmass = 2.3e11\nscale = 14.1\n[bar]\nrho0 = 0.2238\na = 5.0\nb = 2.0\n";

    #[test]
    fn toml_round_trip_gives_the_same_model() {
        let m = Model::from_toml_str(S, "S.toml", "S").unwrap();
        let back = Model::from_toml_str(&m.to_toml_string(), "x", "x").unwrap();
        assert_eq!(m, back);
    }

    fn error_of(text: &str) -> ModelError {
        Model::from_toml_str(text, "bad.toml", "bad").unwrap_err()
    }

    #[test]
    fn errors_name_file_key_and_value() {
        let e = error_of(&S.replace("b = 2.0", "b = 2.0\nc = 2.0"));
        assert_eq!((e.key.as_deref(), e.value.as_deref()), (Some("bar.c"), Some("2.0")));
        let e = error_of(&S.replace("scale = 14.1\n", ""));
        assert_eq!(e.key.as_deref(), Some("disk.scale"));
        let e = error_of(&S.replace("a = 5.0", "a = -5.0"));
        assert_eq!((e.key.as_deref(), e.value.as_deref()), (Some("bar.a"), Some("-5.0")));
        let e = error_of(&S.replace("mass = 2.3e11", "mass = 0"));
        assert_eq!((e.key.as_deref(), e.value.as_deref()), (Some("disk.mass"), Some("0")));
        let e = error_of(&S.replace("b = 2.0", "b = 6.0"));
        assert_eq!((e.key.as_deref(), e.value.as_deref()), (Some("bar.b"), Some("6.0")));
        let e = error_of("pattern_speed = [");
        assert!(e.message.starts_with("not valid TOML"), "{e}");
        assert!(e.to_string().starts_with("bad.toml"));
    }
}
