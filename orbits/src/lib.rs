//! Mass models of barred galaxies (Englmaier & Gerhard: Hubble bulge, Kuzmin–Toomre disc,
//! Ferrers bar), their m = 0 rotation curves, resonance radii and Lagrange points.
//!
//! Units: kpc, km/s, M☉, G = 4.300917e-6 kpc (km/s)²/M☉; time in kpc/(km/s) (see [`units`]).
//! The bar lies along x and rotates counterclockwise at Ω_p about +z.

pub mod axisym;
pub mod families;
pub mod frame;
pub mod integrate;
pub mod lagrange;
pub mod model;
pub mod periodic;
pub mod potential;
pub mod resonances;
pub mod roots;
pub mod toml_reader;
pub mod units;

pub use families::{Families, Family, FamilyName};
pub use frame::Frame;
pub use lagrange::{LagrangePoint, LagrangePoints};
pub use model::{Component, Model, ModelError};
pub use periodic::PeriodicOrbit;
pub use potential::Potential;
pub use resonances::Resonances;
pub use toml_reader::TomlReader;
