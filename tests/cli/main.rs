//! The end-to-end tests of the `barflow` binary, one file per command or concern, built as one
//! test binary: one link instead of ten, and one pool of test threads, so that a file's longest
//! test no longer runs alone at its end. `cargo test --release --test cli grid_cli::` runs one file.

mod common;

mod bad_input_cli;
mod classify_cli;
mod critical_cli;
mod figures_cli;
mod foundation_cli;
mod grid_cli;
mod nuclear_cli;
mod orbits_cli;
mod plot_cli;
mod run_cli;
