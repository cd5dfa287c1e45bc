//! The paper's figures as PNG, one file per figure, sharing [`style`].

pub mod bar_frame;
pub mod characteristic;
pub mod closed_orbits;
pub mod orbit_panel;
pub mod particles;
pub mod rotation_curve;
pub mod slit;
pub mod style;
pub mod velocity_field;
