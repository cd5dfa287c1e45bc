//! 2D isothermal SPH of gas in a fixed rotating bar potential (Englmaier & Gerhard, Section 3).

pub mod config;
pub mod external;
pub mod field;
mod float;
pub mod grid;
pub mod hydro;
pub mod ic;
pub mod kernel;
pub mod neighbours;
pub mod particles;
pub mod prediction;
pub mod recycling;
pub mod run;
pub mod snapshot;
pub mod timestep;
#[cfg(test)]
mod validation;
