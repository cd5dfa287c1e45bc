//! `barflow figures --out DIR`: the paper's figures regenerated as PNG from barflow's own runs.
//! The runs are those of `barflow table1` (same folder layout; finished runs are reused).

use super::table1::run_to_end;
use super::{load_run, run_folder, sim_error};
use crate::analysis::fields::GridField;
use crate::analysis::report::{analyse, FlowReport, ModelContext};
use crate::analysis::slits::{with_inertial_velocities, Slit};
use crate::analysis::smoothing::Smoother;
use crate::error::input_error;
use crate::plots::style::{write_png_atomic, FONT, TITLE_SIZE};
use crate::plots::{orbit_panel, particles, slit, velocity_field};
use orbits::families::Families;
use orbits::Model;
use plotters::prelude::*;
use sim::config::RunConfig;
use sim::snapshot::Snapshot;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    /// Output folder for fig1.png … fig9.png (and fig6-S.png, Fig. 6's experiment in Model S).
    #[arg(long, default_value = "out/figures")]
    pub out: PathBuf,
    /// Folder of the Table 1 runs (reused when finished, run otherwise); default that of
    /// `barflow table1` with the same --set overrides: out/table1[-KEY=VALUE...].
    #[arg(long)]
    pub runs: Option<PathBuf>,
    /// Folder holding the run files [default: data/runs]; read when a figure needs a run, or
    /// when this or --set is given (so a bad one is refused with Fig. 1 alone too).
    #[arg(long)]
    pub runfiles: Option<PathBuf>,
    /// Folder holding the model files.
    #[arg(long, default_value = "data/models")]
    pub models: PathBuf,
    /// Override for every run (repeatable), e.g. --set particles=4000 for a quick look.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Only these figures (repeatable): 1, 2, 3, 4, 5, 6 (fig6.png and fig6-S.png), 7, 8, 9.
    #[arg(long)]
    pub only: Vec<u32>,
}

impl Args {
    fn runfile(&self, run: &str) -> anyhow::Result<PathBuf> {
        super::run_file_in("--runfiles", self.runfiles.as_deref().unwrap_or(Path::new("data/runs")), run)
    }
}

struct Runs<'a> {
    args: &'a Args,
    /// Where the Table 1 runs are, or go.
    dir: PathBuf,
}

impl Runs<'_> {
    /// The final snapshot of a Table 1 run, running it first if needed.
    fn final_snapshot(&self, run: &str) -> anyhow::Result<(Snapshot, Model, RunConfig)> {
        let file = self.args.runfile(run)?;
        let (config, model) = load_run(&file, &self.args.set)?;
        let (path, _) = run_to_end(config, model, &file.display().to_string(), &self.dir.join(run), true)?;
        super::classify::load(&path)
    }
}

/// A panel's caption: the run, its c_s and time, and barflow's verdict on the snapshot, so that
/// a figure shows barflow's mode where it differs from the paper's.
fn caption(run: &str, snap: &Snapshot, config: &RunConfig, report: &FlowReport) -> String {
    let verdict = super::classify::mode_label(report);
    format!("{run}, {} km/s, {:.2} Gyr: {verdict}", config.sound_speed, snap.time_gyr)
}

/// The particle panels of the runs `names` with their captions, the orbit families traced once
/// per model (`ctx` holds the last model's after).
fn panels_of(
    runs: &Runs,
    names: &[&str],
    ctx: &mut Option<(String, ModelContext)>,
) -> anyhow::Result<Vec<(String, Snapshot, Model)>> {
    let mut panels = Vec::new();
    for &r in names {
        let (s, m, c) = runs.final_snapshot(r)?;
        let ctx = run_folder::cached(ctx, s.model_toml.clone(), || ModelContext::new(&m));
        panels.push((caption(r, &s, &c, &analyse(&s, &c, ctx)), s, m));
    }
    Ok(panels)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    for note in super::repeated_set_notes(&args.set) {
        crate::errln!("{note}");
    }
    if let Some(k) = args.only.iter().find(|k| !(1..=9).contains(*k)) {
        return Err(input_error(format!("--only {k}: the paper's figures are 1 to 9")));
    }
    let want = |k: u32| args.only.is_empty() || args.only.contains(&k);
    // Every run file with the overrides, before any figure, when a figure needs a run or the
    // run files are named: a bad --set or --runfiles is refused even for Fig. 1 alone, and Fig. 1
    // alone needs no run file otherwise (it failed outside the repository for want of one).
    if (2..=9).any(want) || args.runfiles.is_some() || !args.set.is_empty() {
        for (run, _) in super::table1::paper_rows() {
            let file = args.runfile(&run)?;
            let (config, _) = load_run(&file, &args.set)?;
            sim::run::check_neighbour_number(&config)
                .map_err(|e| sim_error(e, &super::runfile_label(&file, &args.set)))?;
        }
    }
    let runs =
        Runs { args: &args, dir: args.runs.clone().unwrap_or_else(|| super::table1::default_folder(&args.set, None)) };
    // Refused even when the figures asked for need no run.
    if runs.dir.exists() && !runs.dir.is_dir() {
        return Err(input_error(format!("--runs {}: is not a folder (of the Table 1 runs)", runs.dir.display())));
    }
    let model = |name: &str| crate::error::load_model(&args.models.join(format!("{name}.toml")));
    // Fig. 1's models before any folder is made: a bad --models leaves nothing behind.
    let fig1_models = if want(1) { Some([model("S")?, model("A")?]) } else { None };
    run_folder::prepare("--out", &args.out)?;
    // Each figure's file before any run: one that cannot be written fails now, not after them.
    for k in (1..=9).filter(|&k| want(k)) {
        let mut names = vec![format!("fig{k}.png")];
        if k == 6 {
            names.push("fig6-S.png".to_string());
        }
        for name in names {
            crate::plots::style::check_output_file("--out", &args.out.join(name), &["png"])?;
        }
    }
    // The runs' folder when a figure needs a run: one that cannot be written fails now, and
    // it is held to the end, so that no other command clears or writes the runs meanwhile.
    let _runs_lock = if (2..=9).any(want) { Some(run_folder::lock("--runs", &runs.dir)?) } else { None };
    if let Some(models) = &fig1_models {
        let out = args.out.join("fig1.png");
        crate::plots::rotation_curve::draw(models, &out)?;
        crate::errln!("wrote {}", out.display());
    }
    if want(2) || want(3) || want(4) {
        let (snap, m, c) = runs.final_snapshot("S-2")?;
        let ctx = ModelContext::new(&m);
        let report = analyse(&snap, &c, &ctx);
        let [slit1, slit2] = slit_positions(&report, &ctx, "S-2")?;
        if want(2) {
            let marks = [("slit 1", &slit1), ("slit 2", &slit2)];
            let title = caption("S-2", &snap, &c, &report);
            three_panel(&snap, &m, &ctx.families, &title, &marks, &args.out.join("fig2.png"))?;
        }
        let x1 = slit1.start()[0];
        let profiles = [
            (3, format!("S-2: slit 1 across the cusped-orbit shock, x = {x1:.2} kpc (bar frame)"), &slit1),
            (4, "S-2: slit 2 along the major axis through the 4/1 shock (bar frame)".to_string(), &slit2),
        ];
        let wanted: Vec<_> = profiles.into_iter().filter(|(k, _, _)| want(*k)).collect();
        slit_figures(&snap, &m, &c, &wanted, 1.0, false, &args.out)?;
    }
    if want(5) {
        let mut ctx = None;
        let panels = panels_of(&runs, &["S-1", "S-2", "S-3", "S-4", "S-5"], &mut ctx)?;
        let orbits = ctx.as_ref().map(|(_, c)| (&c.families, c.model.name.as_str()));
        grid(&panels, (2, 3), orbits, "Fig. 5: S-1 … S-5, increasing sound speed", &args.out.join("fig5.png"))?;
    }
    if want(6) {
        if args.set.iter().any(|o| super::set_key(o) == "t_end") {
            crate::errln!(
                "note: --set t_end ends Fig. 6's first phase only; the c_s = 10 km/s phase runs 0.3 Gyr on from it and \
                 the recycling phase 0.4 Gyr more (Section 4.3), and a first phase before the flow settles is not yet the \
                 on-axis flow its panel names"
            );
        }
        restart_experiment(&args, "A-3", &runs.dir.join("restart-experiment"), &args.out.join("fig6.png"))?;
        restart_experiment(&args, "S-5", &runs.dir.join("restart-experiment-S"), &args.out.join("fig6-S.png"))?;
    }
    if want(7) {
        let panels = panels_of(&runs, &["S-2", "S-3", "S-6", "S-7", "A-2", "A-3"], &mut None)?;
        grid(
            &panels,
            (3, 2),
            None,
            "Fig. 7: sound speed (columns), recycling and bar mass (rows)",
            &args.out.join("fig7.png"),
        )?;
    }
    if want(8) || want(9) {
        let (snap, m, c) = runs.final_snapshot("A-1")?;
        let ctx = ModelContext::new(&m);
        let report = analyse(&snap, &c, &ctx);
        let [slit, _] = slit_positions(&report, &ctx, "A-1")?;
        if want(8) {
            let marks = [("slit", &slit)];
            let title = caption("A-1", &snap, &c, &report);
            three_panel(&snap, &m, &ctx.families, &title, &marks, &args.out.join("fig8.png"))?;
        }
        if want(9) {
            // 4h wide and in inertial velocities, as the paper's Fig. 9 (for Athanassoula's Fig. 11).
            let x = slit.start()[0];
            let title = format!("A-1: slit across the cusped-orbit shock, x = {x:.2} kpc (inertial velocities)");
            slit_figures(&snap, &m, &c, &[(9, title, &slit)], 2.0, true, &args.out)?;
        }
    }
    Ok(())
}

/// Figs. 2 and 8: (a) particles with the slits of Figs. 3, 4 and 9, (b) velocity field, (c)
/// closed orbits.
fn three_panel(
    snap: &Snapshot,
    model: &Model,
    families: &Families,
    caption: &str,
    slits: &[(&str, &Slit)],
    out: &Path,
) -> anyhow::Result<()> {
    let field = GridField::compute(&Smoother::new(snap), 6.0, 30);
    write_png_atomic(out, (1800, 640), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(caption, (FONT, TITLE_SIZE))?;
        let cols = root.split_evenly((1, 3));
        particles::panel(&cols[0], snap, model, 6.0, "(a) particles", slits)?;
        // An arrow one cell long is V_REF km/s, as `plot velocity-field`'s default says.
        const V_REF: f64 = 200.0;
        let title = format!("(b) velocity field, bar frame ({V_REF} km/s per cell)");
        velocity_field::panel(&cols[1], &field, model, V_REF, &title)?;
        orbit_panel::panel(&cols[2], families, &orbit_panel::GAS_FAMILIES, 6.0, "(c) closed orbits")?;
        root.present()?;
        Ok(())
    })?;
    crate::errln!("wrote {}", out.display());
    Ok(())
}

/// Particle panels on a grid (Figs. 5, 6, 7), and in the next free place the closed orbits of
/// `orbits` (families, model name) when given.
fn grid(
    panels: &[(String, Snapshot, Model)],
    shape: (usize, usize),
    orbits: Option<(&Families, &str)>,
    title: &str,
    out: &Path,
) -> anyhow::Result<()> {
    let (rows, cols) = shape;
    write_png_atomic(out, (600 * cols as u32, 600 * rows as u32 + 50), |path, size| {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(title, (FONT, TITLE_SIZE))?;
        let areas = root.split_evenly((rows, cols));
        for (k, (cap, s, m)) in panels.iter().enumerate() {
            particles::panel(&areas[k], s, m, 6.0, cap, &[])?;
        }
        if let (Some((families, name)), Some(area)) = (orbits, areas.get(panels.len())) {
            let caption = format!("closed orbits, Model {name}");
            orbit_panel::panel(area, families, &orbit_panel::GAS_FAMILIES, 6.0, &caption)?;
        }
        root.present()?;
        Ok(())
    })?;
    crate::errln!("wrote {}", out.display());
    Ok(())
}

/// Where the slits of Figs. 3/4 (S-2) and 9 lie, drawn on Figs. 2a and 8a. Slit 1
/// crosses the cusped-orbit shock where its gas lies (the median of the shocked gas, folded onto
/// x ≥ 0), perpendicular to the bar, ±1 kpc about it; without a detected shock, halfway between
/// the outer ILR and the UHR. Slit 2 runs along the major axis, ±1 kpc about the point where the
/// shocks start on it (the UHR without one).
fn slit_positions(rep: &FlowReport, ctx: &ModelContext, run: &str) -> anyhow::Result<[Slit; 2]> {
    let r_in = ctx.inner_radius().unwrap_or(1.0);
    let r_uhr = ctx.resonances.uhr.first().copied().unwrap_or(4.0);
    let [x1, y_shock] =
        rep.shocks.cusped.as_ref().map_or([0.5 * (r_in + r_uhr), 0.5], |c| c.median_folded_position_kpc);
    let x4 = rep.shocks.major_axis_start_kpc.unwrap_or(r_uhr);
    let slit_at = |a: [f64; 2], b: [f64; 2]| {
        Slit::new(a, b)
            .ok_or_else(|| anyhow::anyhow!("{run}: no slit from {a:?} to {b:?} kpc (a shock position not finite)"))
    };
    Ok([slit_at([x1, y_shock - 1.0], [x1, y_shock + 1.0])?, slit_at([x4 - 1.0, 0.0], [x4 + 1.0, 0.0])?])
}

/// Figs. 3, 4 and 9: the profile along each slit of `figs` (figure number, title, slit) for the
/// particles within `width_h` smoothing lengths of it, with velocities in the inertial frame
/// when `inertial`, else in the bar's.
fn slit_figures(
    snap: &Snapshot,
    model: &Model,
    config: &RunConfig,
    figs: &[(u32, String, &Slit)],
    width_h: f64,
    inertial: bool,
    out: &Path,
) -> anyhow::Result<()> {
    if figs.is_empty() {
        return Ok(());
    }
    let snap = if inertial { with_inertial_velocities(snap, model.pattern_speed) } else { snap.clone() };
    let sm = Smoother::new(&snap);
    let div = sm.divergence_at_particles();
    for (k, title, slit) in figs {
        let profile = slit.profile(&snap, &sm, &div, config.sound_speed, width_h);
        let file = out.join(format!("fig{k}.png"));
        slit::draw(&profile, slit::points_of(&snap), title, &file)?;
        crate::errln!("wrote {}", file.display());
    }
    Ok(())
}

/// Fig. 6, the restart experiment of Section 4.3: an on-axis flow (run `base`'s parameters
/// without recycling, to its t_end), then c_s dropped to 10 km/s for 0.3 Gyr, then recycling
/// with α = 3 M☉⁻¹ pc² Gyr⁻¹ for 0.4 Gyr more, its three runs in folder `dir`. The paper's is
/// Model A (its caption's bar period, 0.174 Gyr, is A's): `base` A-3. The same experiment in
/// Model S starts from S-5.
fn restart_experiment(args: &Args, base: &str, dir: &Path, out: &Path) -> anyhow::Result<()> {
    let base = args.runfile(base)?;
    let mut set = args.set.clone();
    set.push("recycling.enabled=false".into());
    let (config, model) = load_run(&base, &set)?;
    let (s1, _) = run_to_end(config, model, &base.display().to_string(), &dir.join("1-on-axis"), true)?;
    let phase = |from: &Path, sub: &str, extra: &[String]| -> anyhow::Result<PathBuf> {
        let d = dir.join(sub);
        let label = from.display().to_string();
        let snap = sim::snapshot::read_snapshot(from).map_err(|e| input_error(e.to_string()))?;
        let mut sim = sim::run::Simulation::from_snapshot(&snap, extra).map_err(|e| sim_error(e, &label))?;
        if let Some(last) = run_folder::make_ready("--runs", &d, &sim.config, &sim.model, true)? {
            return Ok(last);
        }
        let summary = sim.run(&d, &mut |_| {}).map_err(|e| sim_error(e, &label))?;
        summary.snapshots.last().cloned().ok_or_else(|| anyhow::anyhow!("no snapshot in {}", d.display()))
    };
    let t1 = sim::snapshot::read_snapshot(&s1).map_err(|e| input_error(e.to_string()))?.time_gyr;
    let s2 = phase(&s1, "2-cs10", &["sound_speed=10".into(), format!("t_end={}", t1 + 0.3)])?;
    let s3 = phase(
        &s2,
        "3-recycling",
        &["recycling.enabled=true".into(), "recycling.alpha=3".into(), format!("t_end={}", t1 + 0.7)],
    )?;
    let mut panels = Vec::new();
    let mut ctx: Option<(String, ModelContext)> = None;
    for (p, phase) in [(&s1, "phase 1"), (&s2, "phase 2"), (&s3, "phase 3")] {
        let (s, m, c) = super::classify::load(p)?;
        let ctx = run_folder::cached(&mut ctx, s.model_toml.clone(), || ModelContext::new(&m));
        panels.push((caption(phase, &s, &c, &analyse(&s, &c, ctx)), s, m));
    }
    let title = format!(
        "Fig. 6, Model {}: 1. an on-axis flow, 2. c_s dropped to 10 km/s, 3. then recycling, α = 3",
        panels[0].2.name
    );
    grid(&panels, (1, 3), None, &title, out)
}
