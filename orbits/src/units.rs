//! Units: kpc, km/s, M☉. Time is kpc/(km/s) internally and Gyr in files and output.

/// Gravitational constant in kpc (km/s)² / M☉.
pub const G: f64 = 4.300917e-6;

/// One kpc/(km/s) in Gyr (Julian years): 3.0856775814913673e16 km / 3.15576e16 s.
pub const GYR_PER_TIME_UNIT: f64 = 3.085_677_581_491_367e16 / 3.155_76e16;

/// The speed of light, km/s: no Newtonian galaxy's gas or stars come near it.
pub const SPEED_OF_LIGHT_KMS: f64 = 299_792.458;

/// One M☉/pc³ in M☉/kpc³.
pub const MSUN_PER_PC3: f64 = 1.0e9;

/// One M☉/pc² in M☉/kpc².
pub const MSUN_PER_PC2: f64 = 1.0e6;

/// Convert a time in kpc/(km/s) to Gyr.
pub fn to_gyr(t: f64) -> f64 {
    t * GYR_PER_TIME_UNIT
}

/// Convert a time in Gyr to kpc/(km/s).
pub fn from_gyr(t_gyr: f64) -> f64 {
    t_gyr / GYR_PER_TIME_UNIT
}
