//! Off-axis or on-axis: the paper's two flow modes (Sections 4.1–4.2), decided from physical
//! evidence only, with no per-model thresholds.
//!
//! - **off-axis**: gas has settled on x2 orbits, so the central disc is elongated perpendicular
//!   to the bar, fed through offset cusped-orbit shocks on the leading edges of the bar.
//! - **on-axis**: no gas on x2 orbits; the central disc is made of x1 orbits, elongated along
//!   the bar, and the shocks lie near the major axis.
//! - **unsettled**: the run is too young, too little gas sits in the centre, or the two
//!   independent pieces of evidence (orbit occupation and disc orientation) disagree.
//!
//! The inner region is the disc inside the outer ILR of the run's own model (where x2 orbits
//! can exist); where the model has no ILR there can be no x2 orbits and the flow can only be
//! on-axis or unsettled.

use serde::Serialize;

/// The measurements `decide` weighs.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Evidence {
    /// Time of the snapshot, Gyr.
    pub t_gyr: f64,
    /// Time at which the bar reached full strength, Gyr.
    pub bar_full_at_gyr: f64,
    /// The bar rotation period, Gyr.
    pub bar_period_gyr: f64,
    /// Radius of the inner region (the outermost ILR), kpc; None without an ILR.
    pub inner_radius_kpc: Option<f64>,
    /// Number of particles in the inner region.
    pub inner_particles: usize,
    /// Fraction of the inner gas mass whose phase-space point lies on (near) an x2 orbit.
    pub x2_mass_fraction: f64,
    /// Fraction of the inner gas mass on x1 orbits.
    pub x1_inner_mass_fraction: f64,
    /// Position angle of the inner gas disc's major axis from the bar's, degrees in [0, 90].
    pub inner_disk_orientation_deg: f64,
    /// Median distance of the shocked gas from the bar major axis inside the bar, kpc.
    pub shock_offset_kpc: Option<f64>,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    OffAxis,
    OnAxis,
    Unsettled,
}

#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Confidence {
    /// Occupation and orientation agree, each far from its dividing line.
    Clear,
    /// They agree, but at least one is near its dividing line.
    Marginal,
    /// Not judged (unsettled).
    None,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Verdict {
    pub mode: Mode,
    pub confidence: Confidence,
    /// Why, in words: one line per piece of evidence.
    pub reasons: Vec<String>,
}

/// Bar periods after full strength before a flow is judged: gas needs about one rotation of
/// the bar to reach the centre and settle (Section 2.2: quasi-stationary after a few rotations).
pub const SETTLING_PERIODS: f64 = 1.0;
/// Fewest inner particles for the occupation and orientation to mean anything.
pub const MIN_INNER_PARTICLES: usize = 50;

/// Decide the mode. The two votes are physical dividing lines:
/// - occupation: the majority of the inner gas is on x2 (off-axis) or on x1 (on-axis) orbits;
/// - orientation: the inner disc's long axis is nearer the minor (> 45°) or the major (< 45°) axis.
///
/// "Clear" needs a two-thirds majority and an angle at least 15° from 45°.
pub fn decide(e: &Evidence) -> Verdict {
    let mut reasons = Vec::new();
    let settled_at = e.bar_full_at_gyr + SETTLING_PERIODS * e.bar_period_gyr;
    if e.t_gyr < settled_at {
        reasons.push(format!(
            "too young: t = {:.3} Gyr, but the bar is at full strength only from {:.3} Gyr and the gas needs {} more bar period(s) ({:.3} Gyr) to settle",
            e.t_gyr, e.bar_full_at_gyr, SETTLING_PERIODS, settled_at
        ));
        return Verdict { mode: Mode::Unsettled, confidence: Confidence::None, reasons };
    }
    let Some(r_in) = e.inner_radius_kpc else {
        reasons.push("the model has no ILR, hence no x2 orbits".into());
        return if e.inner_disk_orientation_deg < 45.0 && e.inner_particles >= MIN_INNER_PARTICLES {
            reasons.push(format!("the central disc lies along the bar ({:.0}°)", e.inner_disk_orientation_deg));
            Verdict { mode: Mode::OnAxis, confidence: Confidence::Clear, reasons }
        } else {
            reasons.push("and no central disc along the bar either".into());
            Verdict { mode: Mode::Unsettled, confidence: Confidence::None, reasons }
        };
    };
    if e.inner_particles < MIN_INNER_PARTICLES {
        reasons.push(format!(
            "only {} particles inside the outer ILR ({r_in:.2} kpc): too few to judge (need {MIN_INNER_PARTICLES})",
            e.inner_particles
        ));
        return Verdict { mode: Mode::Unsettled, confidence: Confidence::None, reasons };
    }
    let (x2, x1, ang) = (e.x2_mass_fraction, e.x1_inner_mass_fraction, e.inner_disk_orientation_deg);
    let occupation_vote = if x2 > x1 { Mode::OffAxis } else { Mode::OnAxis };
    let orientation_vote = if ang > 45.0 { Mode::OffAxis } else { Mode::OnAxis };
    reasons.push(format!(
        "inside the outer ILR ({r_in:.2} kpc): {:.0}% of the gas mass on x2 orbits, {:.0}% on x1",
        100.0 * x2,
        100.0 * x1
    ));
    reasons.push(format!(
        "the central disc's long axis is {ang:.0}° from the bar's ({})",
        if ang > 45.0 { "perpendicular: x2-like" } else { "along it: x1-like" }
    ));
    if let Some(off) = e.shock_offset_kpc {
        reasons.push(format!("shocked gas in the bar lies a median {off:.2} kpc from the major axis"));
    }
    if occupation_vote != orientation_vote {
        reasons.push("occupation and orientation disagree".into());
        return Verdict { mode: Mode::Unsettled, confidence: Confidence::None, reasons };
    }
    let total = (x1 + x2).max(1e-12);
    let majority = x1.max(x2) / total;
    let confidence =
        if majority >= 2.0 / 3.0 && (ang - 45.0).abs() >= 15.0 { Confidence::Clear } else { Confidence::Marginal };
    Verdict { mode: occupation_vote, confidence, reasons }
}

/// Position angle of the major axis of a mass distribution, from its second moments, folded to
/// [0°, 90°] from the x axis (the bar). Returns 0 for fewer than two points.
pub fn orientation_deg(points: impl Iterator<Item = ([f64; 2], f64)>) -> f64 {
    let (mut sxx, mut syy, mut sxy, mut n) = (0.0, 0.0, 0.0, 0);
    for (p, m) in points {
        sxx += m * p[0] * p[0];
        syy += m * p[1] * p[1];
        sxy += m * p[0] * p[1];
        n += 1;
    }
    if n < 2 {
        return 0.0;
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let deg = theta.to_degrees().abs();
    if deg > 90.0 {
        180.0 - deg
    } else {
        deg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settled() -> Evidence {
        Evidence {
            t_gyr: 0.6,
            bar_full_at_gyr: 0.096,
            bar_period_gyr: 0.192,
            inner_radius_kpc: Some(2.0),
            inner_particles: 3000,
            x2_mass_fraction: 0.8,
            x1_inner_mass_fraction: 0.1,
            inner_disk_orientation_deg: 85.0,
            shock_offset_kpc: Some(0.8),
        }
    }

    #[test]
    fn x2_disc_perpendicular_to_the_bar_is_off_axis() {
        let v = decide(&settled());
        assert_eq!((v.mode, v.confidence), (Mode::OffAxis, Confidence::Clear));
    }

    #[test]
    fn x1_disc_along_the_bar_is_on_axis() {
        let e = Evidence {
            x2_mass_fraction: 0.02,
            x1_inner_mass_fraction: 0.9,
            inner_disk_orientation_deg: 5.0,
            ..settled()
        };
        assert_eq!(decide(&e).mode, Mode::OnAxis);
    }

    #[test]
    fn disagreement_and_youth_are_unsettled() {
        let e = Evidence { inner_disk_orientation_deg: 10.0, ..settled() };
        assert_eq!(decide(&e).mode, Mode::Unsettled);
        let e = Evidence { t_gyr: 0.0, ..settled() };
        let v = decide(&e);
        assert_eq!(v.mode, Mode::Unsettled);
        assert!(v.reasons[0].contains("too young"));
        let e = Evidence { inner_particles: 3, ..settled() };
        assert_eq!(decide(&e).mode, Mode::Unsettled);
    }

    #[test]
    fn orientation_of_elongated_clouds() {
        let cloud = |angle: f64| {
            let (s, c) = angle.to_radians().sin_cos();
            (0..400).map(move |i| {
                let t = 2.0 * std::f64::consts::PI * i as f64 / 400.0;
                let (u, v) = (3.0 * t.cos(), 1.0 * t.sin());
                ([c * u - s * v, s * u + c * v], 1.0)
            })
        };
        for a in [0.0, 20.0, 70.0, 90.0, 110.0, 160.0] {
            let got = orientation_deg(cloud(a));
            let want = if a > 90.0 { 180.0 - a } else { a };
            assert!((got - want).abs() < 1e-6, "{a}: {got}");
        }
    }
}
