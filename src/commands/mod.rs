//! One file per subcommand. Each has an `Args` (clap) and a `run(Args) -> anyhow::Result<()>`.

pub mod bench;
pub mod classify;
pub mod critical;
pub mod families;
pub mod figures;
pub mod grid;
pub mod grid_choice;
pub mod inflow;
pub mod model;
pub mod nuclear;
pub mod orbit;
pub mod plot;
pub mod resonances;
pub mod run;
pub mod run_folder;
pub mod table1;

/// Print a value as pretty JSON on stdout.
pub fn print_json(v: &impl serde::Serialize) -> anyhow::Result<()> {
    crate::outln!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

/// Write a value as pretty JSON to a file, atomically.
pub fn write_json_file(path: &std::path::Path, v: &impl serde::Serialize) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(v)?;
    crate::plots::style::write_atomic(path, |tmp| Ok(std::fs::write(tmp, &text)?))
}

/// " with --set a=1 b=2" for a command's messages, or "" without overrides.
pub fn with_overrides(set: &[String]) -> String {
    if set.is_empty() {
        String::new()
    } else {
        format!(" with --set {}", set.join(" "))
    }
}

/// A note for each key given more than once in `--set`: the last value is taken, as a run
/// file's later line would not be (TOML refuses a key twice), so say which.
pub fn repeated_set_notes(set: &[String]) -> Vec<String> {
    let key = |o: &String| set_key(o).to_string();
    let mut notes = Vec::new();
    for (i, o) in set.iter().enumerate() {
        let k = key(o);
        let later = set[i + 1..].iter().any(|p| key(p) == k);
        let earlier = set[..i].iter().any(|p| key(p) == k);
        if earlier && !later {
            let values: Vec<&str> =
                set.iter().filter(|p| key(p) == k).map(|p| p.split_once('=').map_or("", |(_, v)| v.trim())).collect();
            notes.push(format!(
                "note: --set {k} given {} times ({}): the last, {}, is taken",
                values.len(),
                values.join(", "),
                values[values.len() - 1]
            ));
        }
    }
    notes
}

/// The key of a `--set key=value` as the run file reads it (`recycling.alpha`, trimmed).
pub fn set_key(o: &str) -> &str {
    o.split('=').next().unwrap_or("").trim()
}

/// A note naming the `--set` keys a grid run does not read (`sim::config::SPH_ONLY_KEYS`), for
/// `grid` from a run file and `table1`/`critical` with `--grid` (a grid restart refuses them).
pub fn grid_unread_set_note(set: &[String]) -> Option<String> {
    let mut keys: Vec<&str> = Vec::new();
    for key in set.iter().map(|o| set_key(o)) {
        if sim::config::is_sph_only_key(key) && !keys.contains(&key) {
            keys.push(key);
        }
    }
    (!keys.is_empty()).then(|| {
        format!("note: --set {}: SPH keys, which a grid does not read ({})", keys.join(", "), sim::config::SPH_ONLY_WHY)
    })
}

/// A note when the run ends before its gas can be called settled (the bar's growth and a bar
/// period): `classify` then calls every snapshot unsettled (too young).
pub fn settling_note(config: &sim::config::RunConfig, model: &orbits::Model) -> Option<String> {
    let settled_at = crate::analysis::classify::settled_from_gyr(config.tau_on_gyr(model), model.bar_period_gyr());
    (model.has_bar() && config.t_end < settled_at).then(|| {
        format!(
            "note: t_end = {} Gyr ends before the flow can settle, at {settled_at:.3} Gyr (the bar's growth and a bar \
             period): `classify` will call its snapshots unsettled (too young)",
            sim::config::short(config.t_end)
        )
    })
}

/// The notes a run or grid run prints on stderr before it starts: what `resonances` notes of its
/// model (no bar, a bar beyond corotation, no corotation or Lagrange points), where it measures
/// its inflow ([`inflow_radius_notes`]) and whether it ends before its gas can settle
/// ([`settling_note`]).
pub fn start_notes(config: &sim::config::RunConfig, model: &orbits::Model, sink_radius: Option<f64>) -> Vec<String> {
    let (res, lp) = (orbits::Resonances::of(model), orbits::LagrangePoints::of(model));
    let mut notes: Vec<String> = resonances::notes(model, &res, lp.as_ref())
        .into_iter()
        .map(|n| format!("note: model {}: {n}", model.name))
        .collect();
    notes.extend(inflow_radius_notes(config, model, res.corotation, sink_radius));
    notes.extend(settling_note(config, model));
    notes
}

/// Notes for stderr on where a run measures its inflow (`inflow_radius`), before it starts: a
/// sink that reaches the circle takes the gas before it crosses, so the log's inflow there
/// counts little or nothing; and a circle at or beyond corotation measures no feeding of the
/// centre by the bar (the paper's 1 kpc, the default, lies at a sixth of Model S's 5.9 kpc
/// corotation, but beyond corotation in a model a sixth of S's size). Neither is refused: both
/// runs are valid, only their inflow column means something else. `corotation`: the model's
/// corotation radius; `sink_radius`: the SPH run's (None on a grid, which has no sink).
fn inflow_radius_notes(
    config: &sim::config::RunConfig,
    model: &orbits::Model,
    corotation: Option<f64>,
    sink_radius: Option<f64>,
) -> Vec<String> {
    use sim::config::short;
    let r_in = config.inflow_radius();
    let mut notes = Vec::new();
    if let Some(sink) = sink_radius.filter(|&s| s >= r_in) {
        notes.push(format!(
            "note: sink_radius = {} kpc reaches the inflow radius, {} kpc: the log's inflow through it counts \
             little or nothing (the sink's mass is the log's sink_mass); set inflow_radius above the sink",
            short(sink),
            short(r_in)
        ));
    }
    if model.has_bar() {
        if let Some(cr) = corotation.filter(|&cr| r_in >= cr) {
            notes.push(format!(
                "note: inflow_radius = {} kpc lies at or beyond model {}'s corotation, {:.3} kpc: the inflow through it \
                 is not the bar's feeding of the centre; set inflow_radius inside corotation (the paper's 1 kpc is a \
                 sixth of Model S's)",
                short(r_in),
                model.name,
                cr
            ));
        }
    }
    notes
}

/// The run file `{run}.toml` in the folder `dir` that option `flag` named: a folder that is a
/// file or is missing is named as such, with the option, rather than as a missing run file.
pub fn run_file_in(flag: &str, dir: &std::path::Path, run: &str) -> anyhow::Result<std::path::PathBuf> {
    use crate::error::input_error;
    let file = dir.join(format!("{run}.toml"));
    match std::fs::metadata(dir) {
        Ok(m) if !m.is_dir() => Err(input_error(format!("{flag} {}: not a folder of run files", dir.display()))),
        Err(e) => Err(input_error(format!("{flag} {}: {e}", dir.display()))),
        Ok(_) if !file.exists() => Err(input_error(format!(
            "{}: run file missing (the folder {flag} names has no {run}.toml)",
            file.display()
        ))),
        Ok(_) => Ok(file),
    }
}

/// A run file with `--set` overrides, and its model; errors name the file and key.
pub fn load_run(runfile: &std::path::Path, set: &[String]) -> anyhow::Result<(sim::config::RunConfig, orbits::Model)> {
    use crate::error::input_error;
    let config = sim::config::RunConfig::from_file(runfile, set).map_err(|e| input_error(e.to_string()))?;
    let model = orbits::Model::from_file(&config.model).map_err(|e| {
        // A relative `model` was joined to the run file's folder; say so when that is not found.
        let dir = runfile.parent().filter(|d| !d.as_os_str().is_empty());
        let joined = dir.is_some_and(|d| std::path::Path::new(&config.model).starts_with(d));
        let missing = matches!(std::path::Path::new(&config.model).try_exists(), Ok(false));
        let hint = match dir {
            Some(d) if joined && missing => {
                format!(" (a relative model path is taken from the run file's folder, {})", d.display())
            }
            _ => String::new(),
        };
        input_error(format!("{}: key `model`: {e}{hint}", runfile_label(runfile, set)))
    })?;
    Ok((config, model))
}

/// A run file as errors name it: with " (with --set)" when overrides apply, as the run file's
/// own checks say it.
pub fn runfile_label(file: &std::path::Path, set: &[String]) -> String {
    if set.is_empty() {
        file.display().to_string()
    } else {
        format!("{} (with --set)", file.display())
    }
}

/// A simulation error as the binary reports it: exit code 2 if the user's input is at fault.
/// `context` (e.g. the run file) is put in front of the message unless empty.
pub fn sim_error(e: sim::run::SimError, context: &str) -> anyhow::Error {
    let msg = if context.is_empty() { e.to_string() } else { format!("{context}: {e}") };
    if e.is_input() {
        crate::error::input_error(msg)
    } else if context.is_empty() {
        anyhow::Error::new(e)
    } else {
        anyhow::anyhow!(msg)
    }
}
