//! `barflow plot FIGURE ...`: single figures, of any model or snapshot; the analysed data of
//! the velocity field and of a slit can be written as JSON beside the PNG.

use crate::analysis::fields::GridField;
use crate::analysis::slits::{with_inertial_velocities, Slit};
use crate::analysis::smoothing::Smoother;
use crate::error::{input_error, load_model};
use crate::plots::style::{check_output_name, prepare_output_folder, write_png_atomic};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// The largest panel half-width, kpc: far beyond any galaxy (the gas discs are 6 kpc), and
/// finite, since plotters hangs laying out ticks on an infinite range.
pub const MAX_EXTENT: f64 = 1e4;
/// The smallest, kpc: 1 pc; a smaller panel shows nothing a run resolves.
pub const MIN_EXTENT: f64 = 1e-3;

#[derive(clap::Subcommand)]
pub enum PlotCommand {
    /// The paper's Fig. 1: m=0 circular speed, total and components, for one or more models.
    RotationCurve {
        /// Model files (TOML).
        #[arg(required = true)]
        models: Vec<PathBuf>,
        /// Output PNG.
        #[arg(long, default_value = "fig1.png")]
        out: PathBuf,
    },
    /// Particles of a snapshot in the bar frame with the bar outline (as the paper's Fig. 2a).
    Particles {
        /// Snapshot (snapshot_NNNN.hdf5).
        snapshot: PathBuf,
        /// Half-width of the panel, kpc (at most 1e4) [default: the run's r_disk, the SPH gas
        /// disc's radius at the start, 6 kpc in S and A; a grid's gas fills its box beyond].
        #[arg(long, allow_hyphen_values = true)]
        extent: Option<f64>,
        /// Output PNG.
        #[arg(long, default_value = "particles.png")]
        out: PathBuf,
    },
    /// The SPH-smoothed velocity field of a snapshot on a regular grid in the bar frame, with
    /// the bar outline (as the paper's Figs. 2b and 8b).
    VelocityField {
        /// Snapshot (snapshot_NNNN.hdf5).
        snapshot: PathBuf,
        /// Half-width of the grid, kpc (at most 1e4) [default: the run's r_disk, the gas disc's
        /// radius at the start, 6 kpc in S and A].
        #[arg(long, allow_hyphen_values = true)]
        extent: Option<f64>,
        /// Grid cells along each axis (2 to 400).
        #[arg(long, default_value_t = 30)]
        cells: usize,
        /// Speed drawn as an arrow one cell long, km/s [default: 2 times the model's unit of
        /// speed, 200 km/s in S and A].
        #[arg(long, allow_hyphen_values = true)]
        v_ref: Option<f64>,
        /// Output PNG.
        #[arg(long, default_value = "velocity_field.png")]
        out: PathBuf,
        /// Also write the grid as JSON: cell centres (kpc), Σ (M☉/pc²), bar-frame velocity
        /// (km/s) and coverage per cell, row-major.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// A slit through a snapshot's gas (as the paper's Figs. 3, 4 and 9): Σ_i, v∥ and v⊥ of the
    /// particles near a line segment, the smoothed Σ along it, and the supersonically
    /// compressed particles (−h∇·v > c_s) filled.
    Slit {
        /// Snapshot (snapshot_NNNN.hdf5).
        snapshot: PathBuf,
        /// Start of the slit, "x,y" in kpc, bar frame (bar along x).
        #[arg(long, allow_hyphen_values = true)]
        from: String,
        /// End of the slit, "x,y" in kpc.
        #[arg(long, allow_hyphen_values = true)]
        to: String,
        /// Particles within this many of their own smoothing lengths of the slit: 1 as in
        /// Figs. 3 and 4, 2 for Fig. 9's slit 4h wide.
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        width: f64,
        /// Velocities in the inertial frame (as Fig. 9) instead of the bar frame.
        #[arg(long)]
        inertial: bool,
        /// Output PNG.
        #[arg(long, default_value = "slit.png")]
        out: PathBuf,
        /// Also write the profile as JSON: each particle's s, offset, h (kpc), Σ (M☉/pc²),
        /// v∥, v⊥ (km/s) and shock flag, and the smoothed Σ along the slit.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

pub fn run(cmd: PlotCommand) -> anyhow::Result<()> {
    match cmd {
        PlotCommand::RotationCurve { models, out } => {
            check_image_file(&out)?;
            let ms = models.iter().map(|p| load_model(p)).collect::<anyhow::Result<Vec<_>>>()?;
            // The legend names the curves by the models' names.
            for (j, m) in ms.iter().enumerate() {
                if let Some(i) = ms[..j].iter().position(|o| o.name == m.name) {
                    crate::errln!(
                        "note: {} and {} are both named {:?}: their curves' legend entries read alike",
                        models[i].display(),
                        models[j].display(),
                        m.name
                    );
                }
            }
            crate::plots::rotation_curve::draw(&ms, &out)?;
            crate::errln!("wrote {}", out.display());
            Ok(())
        }
        PlotCommand::Particles { snapshot, extent, out } => {
            extent.map(check_extent).transpose()?;
            check_image_file(&out)?;
            let (snap, model, config) = super::classify::load(&snapshot)?;
            let extent = extent.unwrap_or(config.r_disk);
            let caption = format!("{}  c_s = {} km/s  t = {:.3} Gyr", model.name, config.sound_speed, snap.time_gyr);
            crate::plots::particles::draw(&snap, &model, extent, &caption, &out)?;
            crate::errln!("wrote {}", out.display());
            Ok(())
        }
        PlotCommand::VelocityField { snapshot, extent, cells, v_ref, out, json } => {
            extent.map(check_extent).transpose()?;
            if !(2..=400).contains(&cells) {
                return Err(input_error(format!("--cells {cells}: must be 2 to 400")));
            }
            if let Some(v_ref) = v_ref.filter(|v| !(*v > 0.0 && v.is_finite())) {
                return Err(input_error(format!("--v-ref {v_ref:?}: must be a speed in km/s, > 0")));
            }
            check_outputs(&out, json.as_deref())?;
            let (snap, model, config) = super::classify::load(&snapshot)?;
            let extent = extent.unwrap_or(config.r_disk);
            let v_ref = v_ref.unwrap_or_else(|| 2.0 * orbits::integrate::search_units(&model).1);
            let field = GridField::compute(&Smoother::new(&snap), extent, cells);
            let caption = format!(
                "{}  c_s = {} km/s  t = {:.3} Gyr: velocity field, bar frame ({v_ref} km/s per cell)",
                model.name, config.sound_speed, snap.time_gyr
            );
            write_png_atomic(&out, (900, 900), |path, size| {
                let root = BitMapBackend::new(path, size).into_drawing_area();
                root.fill(&WHITE)?;
                crate::plots::velocity_field::panel(&root, &field, &model, v_ref, &caption)?;
                root.present()?;
                Ok(())
            })?;
            crate::errln!("wrote {}", out.display());
            write_json(json.as_deref(), &field)
        }
        PlotCommand::Slit { snapshot, from, to, width, inertial, out, json } => {
            let Some(slit) = Slit::new(parse_point("--from", &from)?, parse_point("--to", &to)?) else {
                return Err(input_error(format!("--from {from} --to {to}: the slit has no length")));
            };
            if !(width > 0.0 && width.is_finite()) {
                return Err(input_error(format!("--width {width:?}: must be a number of smoothing lengths, > 0")));
            }
            check_outputs(&out, json.as_deref())?;
            let (snap, model, config) = super::classify::load(&snapshot)?;
            let snap = if inertial { with_inertial_velocities(&snap, model.pattern_speed) } else { snap };
            let smoother = Smoother::new(&snap);
            let div = smoother.divergence_at_particles();
            let profile = slit.profile(&snap, &smoother, &div, config.sound_speed, width);
            let shocked = profile.particles.iter().filter(|p| p.shocked).count();
            let what = crate::plots::slit::points_of(&snap);
            crate::outln!(
                "{} {what} within {} h of the slit, {shocked} compressed supersonically (-h div v > c_s = {} km/s)",
                profile.particles.len(),
                sim::config::short(width),
                config.sound_speed
            );
            if profile.particles.is_empty() {
                // Still drawn (the smoothed Σ may reach it), but say why its points are missing.
                crate::errln!("note: no particle (on a grid, no cell) lies within {} h of the slit: it misses the gas; move it, or widen it with --width", sim::config::short(width));
            }
            let frame = if inertial { "inertial velocities" } else { "bar frame" };
            let title = format!(
                "{}  c_s = {} km/s  t = {:.3} Gyr: slit ({from}) to ({to}) kpc, {frame}",
                model.name, config.sound_speed, snap.time_gyr
            );
            crate::plots::slit::draw(&profile, what, &title, &out)?;
            crate::errln!("wrote {}", out.display());
            write_json(json.as_deref(), &profile)
        }
    }
}

/// "x,y" in kpc, both finite and within [`MAX_EXTENT`] of the centre: a slit from -1e308 to
/// 1e308 has an infinite length, and plotters hangs laying out ticks on an infinite range.
fn parse_point(option: &str, text: &str) -> anyhow::Result<[f64; 2]> {
    let bad = || {
        input_error(format!(
            "{option} {text:?}: must be a point \"x,y\" in kpc, e.g. 2.5,-1, with |x|, |y| <= {MAX_EXTENT}"
        ))
    };
    let (x, y) = text.split_once(',').ok_or_else(bad)?;
    let x: f64 = x.trim().parse().map_err(|_| bad())?;
    let y: f64 = y.trim().parse().map_err(|_| bad())?;
    if !(x.abs() <= MAX_EXTENT && y.abs() <= MAX_EXTENT) {
        return Err(bad());
    }
    Ok([x, y])
}

/// The endings plotters' bitmap backend can encode (it picks the format from the name).
const IMAGE_ENDINGS: [&str; 4] = ["png", "jpg", "jpeg", "bmp"];

/// `--out` must be a writable image file whose name says a format plotters can encode: any
/// other ending (.svg, .txt, none) failed only after the work, with exit code 1.
fn check_image_file(path: &Path) -> anyhow::Result<()> {
    check_image_name(path)?;
    prepare_output_folder("--out", path)
}

/// [`check_image_file`] but for its folder, which is left untouched.
fn check_image_name(path: &Path) -> anyhow::Result<()> {
    check_output_name("--out", path, &IMAGE_ENDINGS)?;
    let ending = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !ending.is_some_and(|e| IMAGE_ENDINGS.contains(&e.as_str())) {
        return Err(input_error(format!(
            "--out {}: must end in .png (or .jpg, .jpeg, .bmp): the image format is taken from the file name",
            path.display()
        )));
    }
    Ok(())
}

/// Both output files are checked before the snapshot is read, so a bad path costs nothing, and
/// both names before either folder is made, so a refused one leaves no folder behind.
fn check_outputs(png: &Path, json: Option<&Path>) -> anyhow::Result<()> {
    check_image_name(png)?;
    if let Some(j) = json {
        check_output_name("--json", j, &["json"])?;
        if j == png {
            return Err(input_error(format!("--json {}: is the same file as --out", j.display())));
        }
    }
    prepare_output_folder("--out", png)?;
    json.map_or(Ok(()), |j| prepare_output_folder("--json", j))
}

fn write_json(path: Option<&Path>, value: &impl serde::Serialize) -> anyhow::Result<()> {
    let Some(path) = path else { return Ok(()) };
    super::write_json_file(path, value)?;
    crate::errln!("wrote {}", path.display());
    Ok(())
}

/// `--extent` must be a positive, finite half-width: plotters panics on NaN, hangs on inf and
/// draws an empty or mirrored panel for zero or negative values, and a broken one for a width
/// its tick labels cannot resolve (1e-300 kpc).
fn check_extent(extent: f64) -> anyhow::Result<()> {
    if !(MIN_EXTENT..=MAX_EXTENT).contains(&extent) {
        return Err(input_error(format!(
            "--extent {extent:?}: must be a half-width in kpc, {MIN_EXTENT} to {MAX_EXTENT}"
        )));
    }
    Ok(())
}
