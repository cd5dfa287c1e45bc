//! 2D isothermal SPH of gas in a fixed rotating bar potential (Englmaier & Gerhard, Section 3).

pub mod snapshot;
