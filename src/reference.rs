//! The paper's published numbers, read from `data/reference/englmaier_gerhard.toml` (embedded
//! at build time, so the binary works from any directory). Nothing else repeats them.

use std::sync::OnceLock;

/// The reference file's text.
pub const TEXT: &str = include_str!("../data/reference/englmaier_gerhard.toml");

/// The parsed reference table.
pub fn table() -> &'static toml::Table {
    static T: OnceLock<toml::Table> = OnceLock::new();
    T.get_or_init(|| TEXT.parse().expect("data/reference/englmaier_gerhard.toml is valid TOML"))
}

/// `section.key.field` as a number, e.g. `number("section_2_1", "r_l1", "value")`.
pub fn number(section: &str, key: &str, field: &str) -> f64 {
    let v = &table()[section][key][field];
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .unwrap_or_else(|| panic!("reference {section}.{key}.{field} is not a number"))
}

#[cfg(test)]
mod tests {
    use super::{number, table};
    use sim::config::RunConfig;
    use std::path::Path;

    /// The Table 1 run files hold the parameters of the reference's rows, so `table1` runs the
    /// paper's runs: a run file edited away from the paper fails here.
    #[test]
    fn every_table1_run_file_holds_the_papers_parameters() {
        let runs = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/runs");
        let rows = table()["table1"].as_array().unwrap();
        assert_eq!(rows.len(), 10, "Table 1 has ten rows");
        for row in rows {
            let run = row["run"].as_str().unwrap();
            let c = RunConfig::from_file(runs.join(format!("{run}.toml")), &[]).unwrap_or_else(|e| panic!("{e}"));
            let model = orbits::Model::from_file(&c.model).unwrap();
            // The run's letter is its model's name.
            assert_eq!(model.name, run[..1], "{run}: model {}", c.model);
            let want = |k: &str| row[k].as_float().unwrap();
            assert_eq!((c.sound_speed, c.zeta, c.t_end), (want("sound_speed"), want("zeta"), want("t")), "{run}");
            assert_eq!(c.recycling.enabled, row["recycling"].as_bool().unwrap(), "{run}");
            if c.recycling.enabled {
                assert_eq!(c.recycling.alpha, number("section_2_4", "recycling_alpha", "value"), "{run}");
            }
            assert_eq!(c.r_disk, number("section_2_2", "r_disk", "value"), "{run}");
            assert!(c.point_symmetry, "{run}: Table 1's caption imposes point symmetry");
        }
    }

    /// Section 2.4: Σ0 = 1 M☉/pc² puts 1.06e8 M☉ of gas inside corotation (Σ0 π R_CR² with the
    /// paper's R_CR = 5.8 kpc). The initial disc of a standard run holds that inside 5.8 kpc, to
    /// the paper's rounding and the lattice's ring spacing Δ (a ring straddling the circle puts
    /// up to Δ/R of the mass on one side).
    #[test]
    fn the_initial_disc_holds_the_papers_gas_mass_inside_corotation() {
        let runs = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/runs");
        for run in ["S-2", "A-1"] {
            let c = RunConfig::from_file(runs.join(format!("{run}.toml")), &[]).unwrap();
            let model = orbits::Model::from_file(&c.model).unwrap();
            let spacing = (std::f64::consts::PI * c.r_disk * c.r_disk / c.particles as f64).sqrt();
            let snap = sim::run::Simulation::with_model(c, model).unwrap().snapshot();
            let r_cr = number("section_2_1", "r_cr", "value");
            let inside: f64 =
                snap.pos.iter().zip(&snap.mass).filter(|(p, _)| p[0].hypot(p[1]) < r_cr).map(|(_, m)| m).sum();
            let want = number("section_2_4", "gas_mass_inside_cr", "value");
            let tol = 0.005 / 1.06 + spacing / r_cr;
            assert!((inside / want - 1.0).abs() <= tol, "{run}: {inside:.4e} M☉ inside {r_cr} kpc, paper {want:.3e}");
        }
    }

    /// A run file that leaves a parameter out gets the paper's value (Sections 2.2 and 3).
    #[test]
    fn the_run_defaults_are_the_papers_set_up() {
        let d = RunConfig::default();
        let s = |k: &str| number("section_2_2", k, "value");
        assert_eq!((d.sigma0, d.r_disk, d.zeta), (s("sigma0"), s("r_disk"), s("zeta")));
        assert_eq!(d.particles as f64, s("particles"));
        let v = &d.viscosity;
        assert_eq!((v.alpha, v.beta, v.eta), (s("viscosity_alpha"), s("viscosity_beta"), s("viscosity_eta_over_h")));
        // The paper does not use Balsara's switch (Section 3) and turns recycling on only where
        // Table 1 says so.
        assert!(!v.balsara && !d.recycling.enabled && d.point_symmetry);
        assert_eq!(d.recycling.alpha, number("section_2_4", "recycling_alpha", "value"));
        let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/models");
        for (name, period) in [("S", "bar_period_S"), ("A", "bar_period_A")] {
            let m = orbits::Model::from_file(models.join(format!("{name}.toml"))).unwrap();
            let want = s("tau_on_bar_periods") * number("section_2_1", period, "value");
            let tol = s("tau_on_bar_periods") * number("section_2_1", period, "tol");
            assert!((d.tau_on_gyr(&m) - want).abs() <= tol, "{name}: τ_on {} Gyr", d.tau_on_gyr(&m));
        }
    }

    /// Section 4.1: S-2's 4/1 spiral shock starts on the major axis at ≈ 3.7 kpc, "where the x1
    /// family meets the 4/1 family". Model S's 4/1 orbits cross the major axis on both sides of
    /// that point (to the paper's rounding of 0.05 kpc), 3.40–4.16 kpc. (Where barflow's x1
    /// branch turns into 4/1, 3.97 kpc, is not held to 3.7 here: the README compares them.)
    #[test]
    fn the_4_1_family_spans_where_the_papers_s2_shock_starts() {
        use orbits::families::{Families, FamilyName, FamilyOptions};
        let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/models");
        let m = orbits::Model::from_file(models.join("S.toml")).unwrap();
        let f = Families::trace(&m, &FamilyOptions { min_points: 40, ..FamilyOptions::default() });
        let meet = number("section_4", "shock_start_S2", "value");
        let span = |name| {
            let fam = f.get(name).unwrap_or_else(|| panic!("Model S has {name}"));
            fam.orbits().map(|o| o.x0).fold((f64::INFINITY, 0.0_f64), |(lo, hi), x| (lo.min(x), hi.max(x)))
        };
        let (four_lo, four_hi) = span(FamilyName::FourOne);
        assert!(
            four_lo <= meet + 0.05 && four_hi >= meet - 0.05,
            "4/1 crosses the major axis at {four_lo:.2}–{four_hi:.2} kpc"
        );
    }
}
