//! Gas recycling, eqs. (5) and (18): dΣ/dt = α (Σ0² − Σ²), realised by changing particle masses
//! at each particle's own step; velocities are kept.
//!
//! **Mass floor.** Eq. (18) is explicit: in a dense region a particle loses the fraction
//! α Σ dt of its mass per step, which for Σ dt > 1/α would make the mass negative. A particle's
//! mass is therefore never set below `mass_floor` × its initial mass (default 0.01): such a
//! particle still carries its momentum and is still a neighbour, but it no longer affects the flow.

use orbits::units::{GYR_PER_TIME_UNIT, MSUN_PER_PC2};

/// α of eq. (5) from M☉⁻¹ pc² Gyr⁻¹ to M☉⁻¹ kpc² per internal time unit.
pub fn alpha_internal(alpha_pc2_per_gyr: f64) -> f64 {
    alpha_pc2_per_gyr / MSUN_PER_PC2 * GYR_PER_TIME_UNIT
}

/// eq. (18): m^(n+1) = m^(n) + dt (h/ζ)² α (Σ0² − Σ²), not below `floor`.
/// Σ, Σ0 in M☉/kpc², h in kpc, dt in internal units, α from [`alpha_internal`].
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn recycle(m: f64, h: f64, zeta: f64, sigma: f64, sigma0: f64, alpha: f64, dt: f64, floor: f64) -> f64 {
    let area = (h / zeta) * (h / zeta);
    (m + dt * area * alpha * (sigma0 * sigma0 - sigma * sigma)).max(floor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equilibrium_and_rates() {
        let s0 = MSUN_PER_PC2;
        let a = alpha_internal(0.3);
        // At Σ = Σ0 nothing changes.
        assert_eq!(recycle(5000.0, 0.1, 1.2, s0, s0, a, 0.01, 50.0), 5000.0);
        // An empty region gains α Σ0² per unit area: 0.3 Msun/pc²/Gyr.
        let dt = 1.0 / GYR_PER_TIME_UNIT; // one Gyr
        let gain = recycle(0.0, 1.2e-3, 1.2, 0.0, s0, a, dt, 0.0);
        assert!((gain - 0.3).abs() < 1e-12, "{gain} Msun per pc² per Gyr");
        // Eq. (5) is quadratic in Σ: over one Gyr, 1 pc² at Σ = 2Σ0 loses α(4 − 1)Σ0² = 0.9 M☉ and
        // at Σ = Σ0/2 gains α(1 − 1/4)Σ0² = 0.225 M☉ (a law linear in Σ − Σ0 gives 0.3 for both).
        let dense = recycle(10.0, 1.2e-3, 1.2, 2.0 * s0, s0, a, dt, 0.0);
        assert!((dense - (10.0 - 0.9)).abs() < 1e-12, "{dense}");
        let thin = recycle(10.0, 1.2e-3, 1.2, 0.5 * s0, s0, a, dt, 0.0);
        assert!((thin - (10.0 + 0.225)).abs() < 1e-12, "{thin}");
        // The area is (h/ζ)²: twice h, four times the change.
        let wide = recycle(10.0, 2.4e-3, 1.2, 2.0 * s0, s0, a, dt, 0.0);
        assert!((wide - (10.0 - 3.6)).abs() < 1e-12, "{wide}");
        // A dense particle never drops below the floor.
        assert_eq!(recycle(5000.0, 0.01, 1.2, 1e4 * s0, s0, a, dt, 50.0), 50.0);
    }
}
