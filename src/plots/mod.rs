//! The paper's figures as PNG, one file per figure, sharing [`style`].

pub mod characteristic;
pub mod closed_orbits;
pub mod rotation_curve;
pub mod style;
