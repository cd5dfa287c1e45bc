//! The `barflow` command line: clap definitions only; each subcommand lives in `commands/`.

use barflow::commands;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "barflow", version, about = "Gas and stellar orbits in barred galaxies (Englmaier & Gerhard)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Components, masses, pattern speed and the m=0 rotation curve of a model file.
    Model(commands::model::Args),
    /// Corotation, Lindblad and 4:1 resonance radii and the five Lagrange points.
    Resonances(commands::resonances::Args),
    /// Draw a figure.
    #[command(subcommand)]
    Plot(commands::plot::PlotCommand),
    /// Integrate one orbit in the bar frame, or give one closed orbit of a family.
    Orbit(commands::orbit::Args),
    /// Trace the periodic-orbit families (characteristic diagram).
    Families(commands::families::Args),
    /// Run an SPH simulation from a run file (or restart from a snapshot).
    Run(commands::run::Args),
    /// Call a snapshot's flow off-axis, on-axis or unsettled, with the evidence.
    Classify(commands::classify::Args),
    /// Mass accretion rate through the run's inflow radius (1 kpc unless set) over time windows of a run (from its log).
    Inflow(commands::inflow::Args),
    /// The nuclear disc's angular-momentum budget: mass, m=2 shape and the bar's torque on it.
    Nuclear(commands::nuclear::Args),
    /// Run the ten runs of the paper's Table 1 and classify each.
    Table1(commands::table1::Args),
    /// Bisect on the sound speed for the off-axis / on-axis transition.
    Critical(commands::critical::Args),
    /// Regenerate the paper's figures as PNG.
    Figures(commands::figures::Args),
    /// The same run on a hydrodynamic grid instead of SPH: an independent check of a flow mode.
    Grid(commands::grid::Args),
    /// Micro-benchmarks of the hot paths.
    Bench(commands::bench::Args),
}

fn main() -> ExitCode {
    // Behave like a Unix tool when piped into `head`: end quietly instead of panicking.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // As Cli::parse(), but a help or version text that cannot be written is an error too.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if matches!(e.kind(), clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion) => {
            barflow::out!("{}", e.render());
            return ExitCode::SUCCESS;
        }
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        Command::Model(a) => commands::model::run(a),
        Command::Resonances(a) => commands::resonances::run(a),
        Command::Plot(a) => commands::plot::run(a),
        Command::Orbit(a) => commands::orbit::run(a),
        Command::Families(a) => commands::families::run(a),
        Command::Run(a) => commands::run::run(a),
        Command::Classify(a) => commands::classify::run(a),
        Command::Inflow(a) => commands::inflow::run(a),
        Command::Nuclear(a) => commands::nuclear::run(a),
        Command::Table1(a) => commands::table1::run(a),
        Command::Critical(a) => commands::critical::run(a),
        Command::Figures(a) => commands::figures::run(a),
        Command::Grid(a) => commands::grid::run(a),
        Command::Bench(a) => commands::bench::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            barflow::errln!("error: {e:#}");
            if barflow::error::is_input_error(&e) {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
