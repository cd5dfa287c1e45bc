//! Σ and velocity on a regular grid in the bar frame: the velocity field of the paper's Fig. 2b.

use super::smoothing::Smoother;
use rayon::prelude::*;
use serde::Serialize;

/// A square grid of n × n cell centres over [−extent, extent]².
#[derive(Clone, Debug, Serialize)]
pub struct GridField {
    pub extent: f64,
    pub n: usize,
    /// Cell-centre coordinates along each axis, kpc.
    pub axis: Vec<f64>,
    /// Row-major (iy * n + ix): surface density, M☉/pc².
    pub sigma: Vec<f64>,
    /// Row-major bar-frame velocity, km/s; zero where no particle covers the cell.
    pub vel: Vec<[f64; 2]>,
    /// Row-major Σ_j (m_j/Σ_j) W_j: below ~0.5 the cell is outside the gas.
    pub coverage: Vec<f64>,
}

impl GridField {
    pub fn compute(smoother: &Smoother, extent: f64, n: usize) -> Self {
        let axis: Vec<f64> = (0..n).map(|i| -extent + (i as f64 + 0.5) * 2.0 * extent / n as f64).collect();
        let samples: Vec<_> = (0..n * n).into_par_iter().map(|k| smoother.sample([axis[k % n], axis[k / n]])).collect();
        Self {
            extent,
            n,
            sigma: samples.iter().map(|s| s.sigma / orbits::units::MSUN_PER_PC2).collect(),
            vel: samples.iter().map(|s| s.vel).collect(),
            coverage: samples.iter().map(|s| s.coverage).collect(),
            axis,
        }
    }
}
