//! `barflow critical MODEL [--lo 10 --hi 30 --tol 1]`: the critical sound speed dividing the
//! off-axis from the on-axis flow (Section 4.2), by bisection on c_s, each step a full run plus
//! `classify`.
//!
//! Each step is decided by `classify`: off-axis, or not (on-axis or unsettled). How abruptly
//! the x2 occupation f of the inner region falls across the final bracket is measured by its
//! local power of c_s, n = ln(f_lo / f_hi) / ln(c_hi / c_lo) (f ∝ c_s^−n): the transition is
//! called *sharp* when n > [`SHARP_POWER`] and *gradual* otherwise (the paper's SPH found the
//! transition "more or less continuous"; Athanassoula's grid code a sharp step at 16.4 km/s
//! for Model A). As the bracket shrinks, n of a step grows without bound while n of a
//! continuous decline tends to its local slope c|f′|/f; a wide final bracket can hide a step.
//!
//! Every step starts cold, from gas on circular orbits, as the paper's Table 1 runs do. The flow
//! has a memory: once a central disc has formed it keeps its mode over a range of c_s (README,
//! "Hysteresis"), so c_s,crit is the sound speed that divides the modes a cold start reaches.

use super::classify::name_of;
use super::sim_error;
use crate::analysis::classify::{Confidence, Mode};
use crate::analysis::report::{analyse, FlowReport, ModelContext};
use crate::error::{input_error, load_model};
use orbits::Model;
use serde::Serialize;
use sim::config::{short, RunConfig};
use sim::run::Simulation;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Model file (TOML).
    pub model: PathBuf,
    /// Lower end of the c_s bracket, km/s (expected off-axis).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub lo: f64,
    /// Upper end, km/s (expected on-axis).
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub hi: f64,
    /// Stop when the bracket is this narrow, km/s.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub tol: f64,
    /// Run file whose parameters every step uses (its model and sound_speed are replaced);
    /// default: Table 1's standard run (20000 particles, point symmetry, ζ = 1.2, 0.6 Gyr, no recycling).
    #[arg(long)]
    pub base: Option<PathBuf>,
    /// Further overrides for every step (repeatable), e.g. --set particles=8000.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Where the runs go; default out/critical/MODEL-NAME, with the base run file's name, the
    /// grid size and the --set overrides appended, so that different bisections never share a
    /// folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Classify a step's finished run of the same parameters, left in its folder by an earlier
    /// bisection, instead of running it again: narrowing a bracket then costs only the new
    /// midpoints.
    #[arg(long)]
    pub reuse: bool,
    /// Print the result as JSON (the bracket, n, every step's report, the grid) instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub grid: super::grid_choice::GridChoice,
    #[command(flatten)]
    pub orbit_match: super::classify::MatchArgs,
}

/// Above this local power n (f ∝ c_s^−n across the final bracket) the transition is sharp. The
/// paper's S sequence would, if continuous, take f from about 0.9 at 10 km/s to about 0.1 at
/// 30 km/s, n ≈ 2 on average; a full step (0.6 → 0.1) inside a 1 km/s bracket at 25 km/s gives
/// n ≈ 45. 10 lies between.
pub const SHARP_POWER: f64 = 10.0;

/// x2 fractions below this count as this in n (an empty x2 region would make n infinite).
const F_FLOOR: f64 = 0.01;

/// The local power n = ln(f_lo / f_hi) / ln(c_hi / c_lo) of the x2 fraction f across a bracket.
pub fn local_power(c_lo: f64, f_lo: f64, c_hi: f64, f_hi: f64) -> f64 {
    (f_lo.max(F_FLOOR) / f_hi.max(F_FLOOR)).ln() / (c_hi / c_lo).ln()
}

/// The standard run of Table 1 (as S-2 without its model and sound speed).
const STANDARD_RUN: &str =
    "zeta = 1.2\nparticles = 20000\npoint_symmetry = true\nt_end = 0.6\nr_disk = 6.0\n[output]\nevery = 0.05\n";

#[derive(Clone, Debug, Serialize)]
pub struct Step {
    pub sound_speed: f64,
    pub off_axis: bool,
    pub clear: bool,
    pub x2_mass_fraction: f64,
    pub x1_inner_mass_fraction: f64,
    pub report: FlowReport,
}

#[derive(Clone, Debug, Serialize)]
pub struct Critical {
    pub model: String,
    /// The `--set` overrides every step ran with.
    pub overrides: Vec<String>,
    /// The grid of `--grid`; None for SPH steps.
    pub grid: Option<super::grid_choice::GridUsed>,
    /// Midpoint of the final bracket, km/s; None when [lo, hi] did not bracket a transition.
    pub critical_sound_speed: Option<f64>,
    pub bracket: [f64; 2],
    pub transition: &'static str,
    /// n of [`local_power`] across the final bracket; None when not bracketed.
    pub x2_power: Option<f64>,
    /// What the paper reports for its Model S or A (recognised by content), from data/reference.
    pub paper: Option<String>,
    pub steps: Vec<Step>,
}

/// Which of the paper's models `model` is, by its content (its `name` aside): "S", "A" or None.
pub fn papers_model(model: &Model) -> Option<&'static str> {
    let same = |text: &str| {
        orbits::Model::from_toml_str(text, "data/models", "")
            .is_ok_and(|m| orbits::Model { name: model.name.clone(), ..m } == *model)
    };
    if same(include_str!("../../data/models/S.toml")) {
        Some("S")
    } else if same(include_str!("../../data/models/A.toml")) {
        Some("A")
    } else {
        None
    }
}

/// The paper's statements on the switch of its Model S or A, for the report; None for others.
pub fn paper_statement(model: &Model) -> Option<String> {
    use crate::reference::{number, table};
    let where_ = |key: &str| table()["section_4"][key]["where"].as_str().unwrap_or_default().to_string();
    match papers_model(model)? {
        "S" => Some(format!(
            "the paper's Model S changes between {} and {} km/s (Fig. 5, Table 1), has its x2 orbits empty at \
             {}–{} km/s (Section 4.2's text) and calls the change {}",
            number("section_4", "cs_transition_S", "lo"),
            number("section_4", "cs_transition_S", "hi"),
            number("section_4", "cs_on_axis_S", "lo"),
            number("section_4", "cs_on_axis_S", "hi"),
            table()["section_4"]["transition_S"]["value"].as_str().unwrap_or_default(),
        )),
        "A" => Some(format!(
            "for the paper's Model A, Athanassoula's grid code switches sharply at {} ± {} km/s ({})",
            number("section_4", "cs_critical_A_grid", "value"),
            number("section_4", "cs_critical_A_grid", "tol"),
            where_("cs_critical_A_grid").split(':').next().unwrap_or_default(),
        )),
        _ => None,
    }
}

/// The narrowest bracket: the ends and bisection steps then differ by at least 0.005 km/s, so
/// the runs' folders (named by c_s to 0.001) never coincide.
const MIN_TOL: f64 = 0.01;

/// Whether the ends lie at least MIN_TOL apart (so that their folders differ too), up to the
/// rounding of the difference: 5.01 − 5 is 0.00999… in floating point.
fn ends_apart(lo: f64, hi: f64) -> bool {
    hi - lo >= MIN_TOL * (1.0 - 1e-9)
}

/// out/critical/NAME[-BASE][-KEY=VALUE...] (see [`run_folder::folder_named`]).
fn default_out(model: &str, base: Option<&std::path::Path>, set: &[String]) -> PathBuf {
    let mut name = model.to_string();
    if let Some(stem) = base.and_then(|b| b.file_stem()) {
        name += &format!("-{}", stem.to_string_lossy());
    }
    super::run_folder::folder_named("out/critical", &name, set)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    for note in super::repeated_set_notes(&args.set) {
        crate::errln!("{note}");
    }
    let cs = sim::config::SOUND_SPEED;
    if !(cs.contains(args.lo) && cs.contains(args.hi) && ends_apart(args.lo, args.hi)) {
        return Err(input_error(format!(
            "--lo {} --hi {}: need --lo < --hi by at least {MIN_TOL} km/s, both in [{}, {}] km/s (the run file's \
             sound_speed range)",
            short(args.lo),
            short(args.hi),
            short(cs.lo),
            short(cs.hi)
        )));
    }
    if !(args.tol.is_finite() && args.tol >= MIN_TOL) {
        return Err(input_error(format!("--tol {:?}: must be at least {MIN_TOL} km/s and finite", args.tol)));
    }
    // Each step sets c_s and the model itself; an override of either would silently win.
    if let Some(o) = args.set.iter().find(|o| ["sound_speed", "model"].contains(&super::set_key(o))) {
        return Err(input_error(format!(
            "--set {o}: critical sets sound_speed and model itself; give the model as MODEL and the range as --lo/--hi"
        )));
    }
    let model = load_model(&args.model)?;
    if !model.has_bar() {
        // Every step would be unsettled (no-bar): nothing to bracket, so no run is spent on it.
        return Err(input_error(format!(
            "{}: model {}: {}, so its flow is neither mode and there is no critical sound speed to find",
            args.model.display(),
            model.name,
            model.no_bar_reason().unwrap_or_default()
        )));
    }
    let mut args = args;
    args.grid.size_for(&model);
    let grid = args.grid.spec()?;
    if let Some(note) = grid.as_ref().and_then(|_| super::grid_unread_set_note(&args.set)) {
        crate::errln!("{note}");
    }
    let model_path = std::fs::canonicalize(&args.model)?.display().to_string();
    let base_text = match &args.base {
        Some(p) => {
            let file = p.display().to_string();
            orbits::TomlReader::new(&file).read(p, "run file").map_err(|e| input_error(format!("--base {e}")))?
        }
        None => STANDARD_RUN.to_string(),
    };
    let mut named = args.set.clone();
    if let Some(tag) = args.grid.folder_tag() {
        named.insert(0, tag);
    }
    let out_dir = args.out.clone().unwrap_or_else(|| default_out(&model.name, args.base.as_deref(), &named));
    // The steps' run file, checked once before any run; a t_end before the flow can settle
    // makes every step unsettled, which is said now rather than after the runs.
    let label = args.base.as_ref().map_or("standard run".to_string(), |p| p.display().to_string());
    // A step's run file: the base with this model, this c_s and the --set overrides.
    let config_at = |cs: f64| -> anyhow::Result<RunConfig> {
        let mut set =
            vec![format!("model={}", orbits::toml_reader::toml_string(&model_path)), format!("sound_speed={cs}")];
        set.extend(args.set.iter().cloned());
        RunConfig::from_toml_str(&base_text, &label, &set).map_err(|e| input_error(e.to_string()))
    };
    let probe = config_at(args.lo)?;
    if let Some((mesh, spec)) = &grid {
        super::grid::check_inflow_radius(*mesh, spec, probe.inflow_radius())?;
    } else {
        // Every step has the same particles and ζ: refused once, before any run.
        // A step's model and c_s are overrides too, as its run file's own checks say.
        sim::run::check_neighbour_number(&probe).map_err(|e| sim_error(e, &format!("{label} (with --set)")))?;
    }
    if let Some(note) = super::settling_note(&probe, &model) {
        crate::errln!("{note}, every step");
    }
    let ctx = ModelContext::with_match(&model, args.orbit_match.get()?);
    // Held to the end: no other command reads, clears or writes the steps' folders meanwhile.
    let _lock = super::run_folder::lock("--out", &out_dir)?;
    // What the steps ran with, for the report's first and last lines.
    let on_grid = args.grid.describe();
    let with = on_grid + &super::with_overrides(&args.set) + &args.orbit_match.describe();
    crate::errln!(
        "critical: model {}, c_s from {} to {} km/s to within {} km/s, into {}{with}",
        model.name,
        args.lo,
        args.hi,
        args.tol,
        out_dir.display()
    );
    let mut steps: Vec<Step> = Vec::new();
    let mut eval = |cs: f64| -> anyhow::Result<bool> {
        let config = config_at(cs)?;
        let out = out_dir.join(format!("cs{cs:.3}"));
        let finished =
            super::grid_choice::check_or_reuse("--out", &grid, &config, &model, &out, args.reuse)?.cleared(&out)?;
        let t0 = std::time::Instant::now();
        let report = match (&finished, &grid) {
            // As `classify` reads it (with the snapshot's own run file), which is how a run's own
            // last report is made too; the model is this bisection's, so are its families.
            (Some((_, (snap, _, snap_config))), _) => analyse(snap, snap_config, &ctx),
            (None, Some((mesh, spec))) => super::grid::run_grid(&config, &model, &ctx, (*mesh, spec), &out, |_| {})?,
            (None, None) => {
                let mut sim =
                    Simulation::with_model(config.clone(), model.clone()).map_err(|e| sim_error(e, &label))?;
                sim.run(&out, &mut |_| {}).map_err(|e| sim_error(e, &label))?;
                analyse(&sim.snapshot(), &config, &ctx)
            }
        };
        let off = report.mode == Mode::OffAxis;
        let clear = report.confidence == Confidence::Clear;
        crate::errln!(
            "  c_s = {cs:6.3} km/s: {}, disc {:.0}° → {} ({})",
            match report.occupation {
                Some(_) => format!("x2 {:.2}, x1 {:.2}", report.x2_mass_fraction, report.x1_inner_mass_fraction),
                None => "no ILR".to_string(),
            },
            report.inner_disk_orientation_deg,
            super::classify::mode_label(&report),
            match finished {
                Some(_) => "reused".to_string(),
                None => format!("{:.0} s", t0.elapsed().as_secs_f64()),
            }
        );
        steps.push(Step {
            sound_speed: cs,
            off_axis: off,
            clear,
            x2_mass_fraction: report.x2_mass_fraction,
            x1_inner_mass_fraction: report.x1_inner_mass_fraction,
            report,
        });
        Ok(off)
    };
    let (mut lo, mut hi) = (args.lo, args.hi);
    let (off_lo, off_hi) = (eval(lo)?, eval(hi)?);
    let bracketed = off_lo && !off_hi;
    if bracketed {
        while hi - lo > args.tol {
            let mid = 0.5 * (lo + hi);
            if eval(mid)? {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    let x2_at = |cs: f64| steps.iter().find(|s| s.sound_speed == cs).map_or(0.0, |s| s.x2_mass_fraction);
    let (f_lo, f_hi) = (x2_at(lo), x2_at(hi));
    let power = bracketed.then(|| local_power(lo, f_lo, hi, f_hi));
    let transition = match power {
        None => "not bracketed",
        Some(n) if n > SHARP_POWER => "sharp",
        Some(_) => "gradual",
    };
    let result = Critical {
        model: model.name.clone(),
        overrides: args.set.clone(),
        grid: args.grid.used(),
        critical_sound_speed: bracketed.then_some(0.5 * (lo + hi)),
        bracket: [lo, hi],
        transition,
        x2_power: power,
        paper: paper_statement(&model),
        steps,
    };
    if args.json {
        return super::print_json(&result);
    }
    match result.critical_sound_speed {
        Some(c) => crate::outln!(
            "model {}{with}: c_s,crit = {c:.2} km/s, bracket [{lo:.2}, {hi:.2}] km/s; the transition is {transition} \
             (x2 {:.2} → {:.2} across the bracket: x2 ∝ c_s^-n with n = {:.0})",
            result.model,
            f_lo,
            f_hi,
            power.unwrap_or(0.0)
        ),
        None => crate::outln!(
            "model {}{with}: no transition bracketed in [{}, {}] km/s: {} at {} and {} at {} km/s \
             (bisection needs off-axis at --lo and on-axis at --hi)",
            result.model,
            args.lo,
            args.hi,
            name_of(result.steps[0].report.mode),
            args.lo,
            name_of(result.steps[1].report.mode),
            args.hi
        ),
    }
    if let Some(why) = unsettled_above(&result) {
        crate::outln!(
            "  note: at {hi:.2} km/s the flow is unsettled ({why}), not on-axis: this bracket divides off-axis \
             from not off-axis, and the on-axis mode, if the model reaches it, lies higher"
        );
    }
    if let Some(p) = &result.paper {
        crate::outln!("  ({p})");
    }
    Ok(())
}

/// Why the step at the top of a bracketed transition is unsettled, if it is: bisection divides
/// off-axis from the rest, so its c_s,crit is then no switch to the on-axis mode.
fn unsettled_above(result: &Critical) -> Option<String> {
    result.critical_sound_speed?;
    let top = result.steps.iter().find(|s| s.sound_speed == result.bracket[1])?;
    top.report.unsettled_because.map(name_of)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::{number, table};

    /// Ends exactly 0.01 km/s apart are accepted whatever their rounding; closer ones are not.
    #[test]
    fn ends_a_hundredth_apart_are_apart() {
        for lo in [0.1, 5.0, 10.1, 25.0, 99.99] {
            assert!(ends_apart(lo, lo + 0.01) && ends_apart(lo, format!("{:.2}", lo + 0.01).parse().unwrap()), "{lo}");
            assert!(!ends_apart(lo, lo + 0.0004), "{lo}");
        }
        assert!(ends_apart(5.0, 5.01) && ends_apart(10.1, 10.11) && ends_apart(0.1, 0.11));
    }

    /// The steps' run file is Table 1's standard run: S-2's with its model and c_s set, key
    /// for key (a drift in either would bisect another run than the table's).
    #[test]
    fn the_standard_run_is_table_1s() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/data/runs/S-2.toml");
        let s2 = RunConfig::from_file(dir, &[]).unwrap();
        let set = [
            format!("model={}", orbits::toml_reader::toml_string(&s2.model)),
            format!("sound_speed={}", s2.sound_speed),
        ];
        let standard = RunConfig::from_toml_str(STANDARD_RUN, "standard run", &set).unwrap();
        assert_eq!(standard.flat_parameters(), s2.flat_parameters());
    }

    /// The paper's statements come whole from data/reference, for its two models only.
    #[test]
    fn the_papers_statements_for_s_and_a() {
        let model =
            |name: &str| Model::from_file(format!("{}/data/models/{name}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let s = paper_statement(&model("S")).unwrap();
        let range = |key: &str| (number("section_4", key, "lo"), number("section_4", key, "hi"));
        let ((lo, hi), (on_lo, on_hi)) = (range("cs_transition_S"), range("cs_on_axis_S"));
        let gradual = table()["section_4"]["transition_S"]["value"].as_str().unwrap();
        for part in [format!("between {lo} and {hi} km/s"), format!("{on_lo}–{on_hi} km/s"), gradual.to_string()] {
            assert!(s.contains(&part), "{part:?} in {s}");
        }
        let a = paper_statement(&model("A")).unwrap();
        let grid = |f: &str| number("section_4", "cs_critical_A_grid", f);
        assert!(a.contains(&format!("{} ± {} km/s (Section 4.2)", grid("value"), grid("tol"))), "{a}");
        assert_eq!(paper_statement(&model("A-no-ILR")), None);
        // By content, not by name: Model S without its bar is not the paper's S.
        assert_eq!(paper_statement(&model("S").without_bar()), None);
        let renamed = Model { name: "mine".into(), ..model("A") };
        assert!(paper_statement(&renamed).is_some());
    }

    #[test]
    fn local_power_of_a_power_law_and_of_a_step() {
        // f = 40 c^-1.5 gives n = 1.5 over any bracket: gradual.
        let f = |c: f64| 40.0 * c.powf(-1.5);
        for (lo, hi) in [(10.0, 30.0), (25.0, 26.25), (25.6, 25.8)] {
            let n = local_power(lo, f(lo), hi, f(hi));
            assert!((n - 1.5).abs() < 1e-12, "[{lo}, {hi}]: {n}");
            assert!(n < SHARP_POWER);
        }
        // A step from 0.6 to 0.1 at 25.7 km/s: n grows as the bracket shrinks.
        let step = |c: f64| if c < 25.7 { 0.6 } else { 0.1 };
        let wide = local_power(20.0, step(20.0), 30.0, step(30.0));
        let narrow = local_power(25.6, step(25.6), 25.8, step(25.8));
        assert!(wide < SHARP_POWER && narrow > 10.0 * wide, "{wide} {narrow}");
        // An empty x2 region counts as 1 %, not as an infinite n: n = ln(0.5/0.01)/ln(26/25), and
        // the same on either side of the bracket (an empty lower end gives the negative).
        let want = (0.5f64 / 0.01).ln() / (26.0f64 / 25.0).ln();
        let empty_hi = local_power(25.0, 0.5, 26.0, 0.0);
        assert!((empty_hi / want - 1.0).abs() < 1e-12, "{empty_hi} vs {want}");
        assert!((local_power(25.0, 0.0, 26.0, 0.5) / want + 1.0).abs() < 1e-12);
        // Values above the floor are not touched by it: a fall from 2 % to 1.5 % stays itself.
        let small = local_power(25.0, 0.02, 26.0, 0.015);
        assert!((small - (0.02f64 / 0.015).ln() / (26.0f64 / 25.0).ln()).abs() < 1e-12, "{small}");
    }
}
