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
        input_error(format!("{}: key `model`: {e}{hint}", runfile.display()))
    })?;
    Ok((config, model))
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
