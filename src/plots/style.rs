//! One small style shared by every figure: the embedded DejaVu font, sizes and colours.
//! Fonts come from the `dejavu` crate, so no system fonts are needed. Also the atomic write
//! and output-path checks every output file (figure, JSON, CSV) goes through.

use crate::error::input_error;
use orbits::toml_reader::HDF5_SIGNATURE;
use orbits::FamilyName;
use plotters::backend::{BitMapBackend, DrawingBackend};
use plotters::chart::{ChartContext, SeriesLabelPosition};
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::CoordTranslate;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::style::{register_font, Color, FontStyle, RGBColor, BLACK, WHITE};
use plotters_backend::DrawingErrorKind;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Once;

/// Register DejaVu Sans as "sans-serif" (once per process). Call before drawing any text.
pub fn init_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
        let _ = register_font("sans-serif", FontStyle::Italic, dejavu::sans::oblique());
        let _ = register_font("sans-serif", FontStyle::Oblique, dejavu::sans::oblique());
    });
}

pub const FONT: &str = "sans-serif";
pub const TITLE_SIZE: u32 = 26;
pub const LABEL_SIZE: u32 = 20;
pub const TICK_SIZE: u32 = 16;

/// A colour-blind-safe palette (Okabe–Ito).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(204, 121, 167),
    RGBColor(120, 120, 120),
];

/// The one colour of each orbit family, in every figure (characteristic diagram, closed-orbit
/// panels): x1 black, x2 vermillion, x3 bluish green, x4 reddish purple, 4/1 blue. Orange is
/// left for the bar's outline ([`BAR_COLOUR`]).
pub fn family_colour(name: FamilyName) -> RGBColor {
    match name {
        FamilyName::X1 => PALETTE[0],
        FamilyName::X2 => PALETTE[4],
        FamilyName::X3 => PALETTE[3],
        FamilyName::X4 => PALETTE[6],
        FamilyName::FourOne => PALETTE[5],
    }
}

/// The bar's outline on every bar-frame panel: orange, a colour no family has.
pub const BAR_COLOUR: RGBColor = PALETTE[1];

/// Length of a legend's line sample, pixels.
pub const LEGEND_SAMPLE: i32 = 30;

/// Draw `chart`'s legend at `position` in the one style every figure shares: a framed, nearly
/// opaque box with tick-sized labels.
pub fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, TICK_SIZE))
        .legend_area_size(LEGEND_SAMPLE + 10)
        .position(position)
        .draw()
}

/// Tick labels with only the decimals the tick step needs (−220000, 150, 0.2, 2.5), for a
/// plotters axis over `range` with its default 11 labels; `-0` is shown as `0`.
pub fn tick_formatter(range: Range<f64>) -> impl Fn(&f64) -> String {
    let ticks = RangedCoordf64::from(range).key_points(TICKS);
    // The fewest decimals that show every tick exactly (up to rounding noise in the ticks).
    let fits = |t: f64, d: i32| {
        let x = t * 10f64.powi(d);
        (x - x.round()).abs() <= 1e-6 * x.abs().max(1.0)
    };
    let decimals = (0..=6).find(|&d| ticks.iter().all(|&t| fits(t, d as i32))).unwrap_or(6);
    move |v: &f64| {
        let s = format!("{v:.decimals$}");
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            _ => s,
        }
    }
}

/// The number of labels plotters puts on an axis by default.
const TICKS: usize = 11;

/// Write a PNG atomically with [`write_atomic`]: `draw` renders into the temporary file, whose
/// name keeps the `.png` ending because plotters picks the image format from it.
pub fn write_png_atomic(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Path, (u32, u32)) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    init_fonts();
    write_atomic(path, |tmp| draw(tmp, size))
}

/// Write any output file atomically: `write` fills a hidden temporary file beside `path`
/// (`.NAME.tmp-PID-N.EXT`: per process and call, so parallel writers never share one), which is
/// then renamed over `path`. A crash, an error or a panic in `write`, or a failed rename never
/// leaves a half-written `path`; on an error, a panic or a failed rename the temporary file is
/// removed too (a process killed mid-write leaves it behind, hidden).
///
/// A file system refusal (the temporary file cannot be created or written, or the rename fails,
/// e.g. `--out /proc/p.png`) is an input error, "cannot write PATH: REASON"; any other failure
/// of `write` (a drawing bug) stays an ordinary error. A `path` that is a device, FIFO, socket
/// or symbolic link is refused, not replaced.
pub fn write_atomic(path: &Path, write: impl FnOnce(&Path) -> anyhow::Result<()>) -> anyhow::Result<()> {
    let cannot = |e: &dyn std::fmt::Display| input_error(format!("cannot write {}: {e}", path.display()));
    if is_special(path) {
        return Err(cannot(&NOT_REGULAR));
    }
    let mut tmp = TempFile { path: temp_path(path), renamed: false };
    // Create it first, so an unwritable place is reported as such before any drawing.
    std::fs::File::create(&tmp.path).map_err(|e| cannot(&e))?;
    if let Err(e) = write(&tmp.path) {
        return Err(match io_error(&e) {
            Some(io) => cannot(io),
            None => e.context(format!("writing {}", path.display())),
        });
    }
    std::fs::rename(&tmp.path, path).map_err(|e| cannot(&e))?;
    tmp.renamed = true;
    Ok(())
}

/// The I/O error behind a failed write: one in the error's chain, or the one inside a bitmap
/// backend's failure to save its image (plotters' errors do not expose it as a source).
fn io_error(e: &anyhow::Error) -> Option<&std::io::Error> {
    type BitmapError = <BitMapBackend<'static> as DrawingBackend>::ErrorType;
    if let Some(io) = e.chain().find_map(|c| c.downcast_ref::<std::io::Error>()) {
        return Some(io);
    }
    match e.downcast_ref::<DrawingAreaErrorKind<BitmapError>>()? {
        DrawingAreaErrorKind::BackendError(DrawingErrorKind::DrawingError(b)) => match b {
            BitmapError::IOError(io) => Some(io),
            BitmapError::ImageError(image::ImageError::IoError(io)) => Some(io),
            _ => None,
        },
        _ => None,
    }
}

/// The temporary file of [`write_atomic`], removed when dropped unless it was renamed: on an
/// error and also on a panic (unwinding runs the drop).
struct TempFile {
    path: PathBuf,
    renamed: bool,
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.renamed {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

const NOT_REGULAR: &str =
    "not a regular file (a device, FIFO, socket or symbolic link), which the write would replace; give a file's path";

/// Does `path` exist as something other than a regular file or a directory (a device, FIFO,
/// socket or symbolic link)? The rename of an atomic write would replace that node itself:
/// `--out /dev/null` run as root would leave a CSV file there.
fn is_special(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| !m.file_type().is_file() && !m.file_type().is_dir())
}

/// `.NAME.tmp-PID-N.EXT` in the folder of `path`.
fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| format!(".{}", e.to_string_lossy())).unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}-{n}{ext}", std::process::id()))
}

/// Check an output file before the work that fills it: `path` must not be a directory, and its
/// folder must be one (it is created if missing) that takes files. An existing file is replaced
/// only if its name ends in one of `endings` (what is written: "csv", "json", "png" ...) and it
/// holds no run's data (an HDF5 snapshot or a run's log, whatever their names), so a slip of the
/// option never destroys an input; nor is anything that is not a regular file (a device, FIFO,
/// socket or symbolic link) replaced. Each problem is an input error naming `option` and the
/// path, so a long computation never ends in an unwritable file.
pub fn check_output_file(option: &str, path: &Path, endings: &[&str]) -> anyhow::Result<()> {
    check_output_name(option, path, endings)?;
    prepare_output_folder(option, path)
}

/// The checks of [`check_output_file`] that touch nothing: a command with several outputs makes
/// them for all before it creates any folder, so a refused one leaves none behind.
pub fn check_output_name(option: &str, path: &Path, endings: &[&str]) -> anyhow::Result<()> {
    let shown = path.display();
    if path.is_dir() {
        return Err(input_error(format!("{option} {shown}: is a directory; give a file name")));
    }
    if is_special(path) {
        return Err(input_error(format!("{option} {shown}: is {NOT_REGULAR}")));
    }
    if path.is_file() {
        check_replaceable(option, path, endings)?;
    }
    if path.file_name().is_none() {
        return Err(input_error(format!("{option} {shown}: has no file name")));
    }
    // An HDF5 name on a CSV or JSON would pass for a snapshot: `classify DIR` then stops at it.
    let ending = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if ending.as_deref().is_some_and(|e| ["hdf5", "h5"].contains(&e) && !endings.contains(&e)) {
        return Err(input_error(format!(
            "{option} {shown}: an HDF5 name for a .{} file, which would pass for a snapshot; give a .{} name",
            endings[0],
            endings.join(" or .")
        )));
    }
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(dir) if dir.exists() && !dir.is_dir() => {
            Err(input_error(format!("{option} {shown}: {} is not a directory", dir.display())))
        }
        _ => Ok(()),
    }
}

/// The rest of [`check_output_file`]: the output's folder made if missing, and found writable.
pub fn prepare_output_folder(option: &str, path: &Path) -> anyhow::Result<()> {
    let shown = path.display();
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| {
                input_error(format!("{option} {shown}: cannot create its directory {}: {e}", dir.display()))
            })?;
            check_writable(option, path, dir)
        }
        None => check_writable(option, path, Path::new(".")),
    }
}

/// The first bytes of a run's log.csv (an HDF5 file's are [`HDF5_SIGNATURE`]).
const LOG_HEADER: &[u8] = b"time_gyr,";

/// An existing file an output may replace: see [`check_output_file`].
fn check_replaceable(option: &str, path: &Path, endings: &[&str]) -> anyhow::Result<()> {
    let shown = path.display();
    let ending = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !ending.as_deref().is_some_and(|e| endings.contains(&e)) {
        return Err(input_error(format!(
            "{option} {shown}: the file exists and is not a .{} file; it is kept (give another name, or remove it)",
            endings.join(" or .")
        )));
    }
    let mut head = [0u8; 9];
    let n = std::fs::File::open(path).and_then(|mut f| std::io::Read::read(&mut f, &mut head)).unwrap_or(0);
    let what = if head[..n].starts_with(HDF5_SIGNATURE) {
        Some("an HDF5 file (a snapshot?)")
    } else if head[..n].starts_with(LOG_HEADER) {
        Some("a run's log")
    } else {
        None
    };
    match what {
        Some(what) => Err(input_error(format!("{option} {shown}: the file exists and holds {what}; it is kept"))),
        None => Ok(()),
    }
}

/// Check (and create if missing) an output folder that takes files before the work, as
/// [`check_output_file`].
pub fn check_output_dir(option: &str, dir: &Path) -> anyhow::Result<()> {
    let shown = dir.display();
    if dir.exists() && !dir.is_dir() {
        return Err(input_error(format!("{option} {shown}: is not a directory")));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| input_error(format!("{option} {shown}: cannot create the directory: {e}")))?;
    check_writable(option, dir, dir)
}

/// Refuse an output folder that exists but takes no new files (read-only, another user's, a
/// system folder such as /sys), before the work that would fill it: an input error naming
/// `option`, the path and the system's reason. A file is created and removed to find out.
fn check_writable(option: &str, shown: &Path, dir: &Path) -> anyhow::Result<()> {
    // A name of its own per call, created new: an existing file of that name (or a link planted
    // there) is never opened, let alone truncated.
    static PROBES: AtomicU64 = AtomicU64::new(0);
    let n = PROBES.fetch_add(1, Ordering::Relaxed);
    let probe = dir.join(format!(".barflow-write-test-{}-{n}", std::process::id()));
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(input_error(format!("{option}: cannot write {}: {e}", shown.display()))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::drawing::IntoDrawingArea;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("barflow-style-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn atomic_write_leaves_only_the_target_and_no_temporary_on_failure() {
        let d = scratch("atomic");
        let out = d.join("a.csv");
        write_atomic(&out, |tmp| {
            assert!(tmp.to_string_lossy().ends_with(".csv") && tmp.parent() == out.parent());
            Ok(std::fs::write(tmp, "x")?)
        })
        .unwrap();
        assert_eq!(entries(&d), ["a.csv"]);
        // The writer fails after writing something, or panics: the old file stays, no temporary.
        let e = write_atomic(&out, |tmp| {
            std::fs::write(tmp, "half")?;
            anyhow::bail!("disk full")
        });
        assert!(format!("{:#}", e.unwrap_err()).contains("a.csv: disk full"));
        let panicked = std::panic::catch_unwind(|| {
            write_atomic(&out, |tmp| {
                std::fs::write(tmp, "half").unwrap();
                panic!("plotters")
            })
        });
        assert!(panicked.is_err());
        assert_eq!((entries(&d), std::fs::read_to_string(&out).unwrap()), (vec!["a.csv".to_string()], "x".into()));
        // The rename fails (a directory stands at the target): the error names it, no temporary.
        std::fs::create_dir(d.join("dir.png")).unwrap();
        let e = write_png_atomic(&d.join("dir.png"), (10, 10), |tmp, _| Ok(std::fs::write(tmp, "png")?));
        let e = e.unwrap_err();
        assert!(crate::error::is_input_error(&e) && e.to_string().starts_with("cannot write "), "{e:#}");
        assert!(e.to_string().contains("dir.png"));
        assert_eq!(entries(&d), ["a.csv", "dir.png"]);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn an_unwritable_place_is_an_input_error_and_a_drawing_bug_is_not() {
        type BitmapError = <BitMapBackend<'static> as DrawingBackend>::ErrorType;
        let d = scratch("unwritable");
        let draw = |to: &Path| -> anyhow::Result<()> {
            let root = BitMapBackend::new(to, (4, 4)).into_drawing_area();
            root.fill(&plotters::style::WHITE)?;
            root.present()?;
            Ok(())
        };
        let input = |e: anyhow::Error| {
            assert!(crate::error::is_input_error(&e), "{e:#}");
            e.to_string()
        };
        // The temporary file cannot be created (/proc takes no new files).
        if Path::new("/proc/self").is_dir() {
            let m = input(write_png_atomic(Path::new("/proc/barflow-p.png"), (4, 4), |tmp, _| draw(tmp)).unwrap_err());
            assert_eq!(m, "cannot write /proc/barflow-p.png: No such file or directory (os error 2)");
        }
        // The image cannot be saved while drawing (as if the temporary file vanished): plotters'
        // error carries the I/O error, found inside it.
        let gone = d.join("no/such/dir/x.png");
        let m = input(write_png_atomic(&d.join("x.png"), (4, 4), |_, _| draw(&gone)).unwrap_err());
        assert!(m.starts_with("cannot write ") && m.contains("x.png: No such file or directory"), "{m}");
        // A failure of the drawing itself stays an ordinary error.
        let e = write_png_atomic(&d.join("x.png"), (4, 4), |_, _| {
            Err(DrawingAreaErrorKind::<BitmapError>::LayoutError.into())
        })
        .unwrap_err();
        assert!(!crate::error::is_input_error(&e) && format!("{e:#}").contains("x.png: Bad layout"), "{e:#}");
        assert!(entries(&d).is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn each_family_has_its_own_colour_and_none_is_the_bars() {
        let colours: Vec<RGBColor> = FamilyName::ALL.iter().map(|&f| family_colour(f)).collect();
        for (i, a) in colours.iter().enumerate() {
            assert_ne!(*a, BAR_COLOUR, "{}", FamilyName::ALL[i]);
            assert!(colours[i + 1..].iter().all(|b| b != a), "{} shares its colour", FamilyName::ALL[i]);
        }
    }

    #[test]
    fn tick_labels_carry_only_the_decimals_their_step_needs() {
        let labels = |r: Range<f64>| {
            let f = tick_formatter(r.clone());
            RangedCoordf64::from(r).key_points(TICKS).iter().map(f).collect::<Vec<_>>()
        };
        assert_eq!(labels(-6.0..6.0), ["-6", "-4", "-2", "0", "2", "4", "6"]);
        assert_eq!(labels(0.0..260.0)[..3], ["0", "50", "100"]);
        assert!(labels(-229711.0..-110000.0).contains(&"-220000".to_string()));
        assert_eq!(labels(0.0..2.0)[..3], ["0.0", "0.2", "0.4"]);
        assert_eq!(labels(0.4..2.3)[..2], ["0.4", "0.6"]);
        assert_eq!(labels(0.0..0.05)[..2], ["0.000", "0.005"]);
        assert_eq!(tick_formatter(-1.0..1.0)(&-1e-17), "0.0");
    }

    #[test]
    fn temporary_names_differ_per_call_and_carry_the_process() {
        let (a, b) = (temp_path(Path::new("d/x.png")), temp_path(Path::new("d/x.png")));
        assert_ne!(a, b);
        let name = a.file_name().unwrap().to_string_lossy().into_owned();
        assert!(name.starts_with(".x.png.tmp-") && name.contains(&std::process::id().to_string()), "{name}");
        assert!(name.ends_with(".png") && a.parent() == Some(Path::new("d")));
    }

    #[test]
    fn output_paths_are_checked_before_the_work() {
        let d = scratch("paths");
        std::fs::write(d.join("file"), "").unwrap();
        let msg = |r: anyhow::Result<()>| {
            let e = r.unwrap_err();
            assert!(crate::error::is_input_error(&e));
            e.to_string()
        };
        let png = &["png"];
        assert!(msg(check_output_file("--out", &d, png)).contains("is a directory"));
        let m = msg(check_output_file("--out", &d.join("file/x.png"), png));
        assert!(m.starts_with("--out ") && m.contains("file") && m.contains("not a directory"), "{m}");
        assert!(msg(check_output_dir("--out", &d.join("file/sub"))).contains("file/sub"));
        check_output_file("--out", &d.join("new/deeper/x.png"), png).unwrap();
        assert!(d.join("new/deeper").is_dir());
        check_output_file("--out", Path::new("x.png"), png).unwrap();
        // An existing file is replaced only if it ends as written and holds no run's data.
        let old = d.join("old.png");
        std::fs::write(&old, "a previous figure").unwrap();
        check_output_file("--out", &old, png).unwrap();
        assert!(msg(check_output_file("--out", &d.join("file"), png)).contains("not a .png file"));
        std::fs::write(&old, b"\x89HDF\r\n\x1a\n...").unwrap();
        assert!(msg(check_output_file("--out", &old, png)).contains("HDF5"));
        std::fs::write(&old, "time_gyr,steps\n0,0\n").unwrap();
        assert!(msg(check_output_file("--out", &old, png)).contains("a run's log"));
        // A new CSV or JSON under a snapshot's name would pass for one; refused, and none made.
        for name in ["snapshot_0009.hdf5", "x.H5"] {
            let m = msg(check_output_file("--out", &d.join(name), &["csv"]));
            assert!(m.contains("would pass for a snapshot") && m.contains("give a .csv name"), "{m}");
            assert!(!d.join(name).exists());
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}
