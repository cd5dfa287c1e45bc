//! The mass accretion rate through a circle (Section 2.4: about 7.6e6 M☉/Gyr at 1 kpc in S-1).

use orbits::units::GYR_PER_TIME_UNIT;
use sim::snapshot::Snapshot;

/// Inward mass flux through the circle R = `radius`, M☉/Gyr, from the particles in the annulus
/// |R_i − radius| < width/2: Ṁ = −(1/width) Σ m_i v_R,i. This is the flux of the smoothed
/// field −∮ Σ v_R R dφ averaged over the annulus; positive means inflow.
pub fn accretion_rate(snap: &Snapshot, radius: f64, width: f64) -> f64 {
    let mut flux = 0.0;
    for i in 0..snap.pos.len() {
        let [x, y] = snap.pos[i];
        let r = x.hypot(y);
        if (r - radius).abs() < 0.5 * width && r > 0.0 {
            let vr = (x * snap.vel[i][0] + y * snap.vel[i][1]) / r;
            flux -= snap.mass[i] * vr;
        }
    }
    // M☉ km/s / kpc = M☉ per kpc/(km/s); convert the time unit to Gyr.
    flux / width / GYR_PER_TIME_UNIT
}

/// Gas mass inside `radius`, M☉.
pub fn mass_inside(snap: &Snapshot, radius: f64) -> f64 {
    snap.pos.iter().zip(&snap.mass).filter(|(p, _)| p[0].hypot(p[1]) < radius).map(|(_, m)| m).sum()
}
