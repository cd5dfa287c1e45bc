//! Validation of the scheme against exact solutions and conservation laws (tests only):
//! the isothermal shock tube against the exact Riemann solution with a convergence check, free
//! particles against an independent bar-frame integration of the `orbits` potential, a gaseous
//! disc in equilibrium, restarts and thread-count independence.

#[cfg(test)]
mod tests {
    use crate::config::RunConfig;
    use crate::hydro::{self, HydroParams, Slot};
    use crate::neighbours::Tree;
    use crate::run::Simulation;
    use crate::snapshot::Snapshot;
    use orbits::units::GYR_PER_TIME_UNIT;
    use orbits::{Model, Potential};

    fn model(name: &str) -> Model {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/models/");
        Model::from_file(format!("{path}{name}.toml")).unwrap()
    }

    fn config(over: &[&str]) -> RunConfig {
        let o: Vec<String> = over.iter().map(|s| s.to_string()).collect();
        RunConfig::from_toml_str("model = \"unused\"\n", "test", &o).unwrap()
    }

    // ------------------------------------------------------------------------------------
    // Isothermal shock tube
    // ------------------------------------------------------------------------------------

    /// The exact isothermal Riemann solution (sound speed c) for left/right states at rest,
    /// Σ_L > Σ_R: a left rarefaction and a right shock. Returns (Σ, u) at x/t = xi.
    struct Riemann {
        c: f64,
        sl: f64,
        sr: f64,
        s_star: f64,
        u_star: f64,
    }

    impl Riemann {
        fn new(c: f64, sl: f64, sr: f64) -> Self {
            // f_L(Σ) + f_R(Σ) = 0 with f(Σ; Σ_K) = c ln(Σ/Σ_K) (rarefaction) or
            // c (Σ − Σ_K)/√(Σ Σ_K) (shock); solved by bisection on ln Σ.
            let f = |s: f64, k: f64| if s <= k { c * (s / k).ln() } else { c * (s - k) / (s * k).sqrt() };
            let (mut lo, mut hi) = (sr, sl);
            for _ in 0..200 {
                let mid = (lo * hi).sqrt();
                if f(mid, sl) + f(mid, sr) > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let s_star = (lo * hi).sqrt();
            let u_star = 0.5 * (f(s_star, sr) - f(s_star, sl));
            Riemann { c, sl, sr, s_star, u_star }
        }

        fn at(&self, xi: f64) -> (f64, f64) {
            let c = self.c;
            let shock = self.s_star * self.u_star / (self.s_star - self.sr);
            if xi <= -c {
                (self.sl, 0.0)
            } else if xi <= self.u_star - c {
                let u = xi + c;
                (self.sl * (-u / c).exp(), u)
            } else if xi <= shock {
                (self.s_star, self.u_star)
            } else {
                (self.sr, 0.0)
            }
        }
    }

    /// A 2D tube x ∈ [−½, ½], periodic in y with width `w`, Σ_L = 4 Σ_R, equal masses (left
    /// spacing d, right 2d), c_s = 1. Particles beyond |x| > 0.42 are held fixed (walls). Runs
    /// eqs. (7), (12), (13)–(15) with a global KDK step to t = 0.15 and returns the volume-weighted
    /// L1 errors of Σ/Σ_L and u/c over |x| < 0.3.
    fn shock_tube(d: f64) -> (f64, f64) {
        let (c, sl) = (1.0, 1.0);
        let w = 16.0 * d;
        let mut pos = Vec::new();
        let mut x = -0.5 + 0.5 * d;
        while x < 0.0 {
            for j in 0..16 {
                pos.push([x, (j as f64 + 0.5) * d]);
            }
            x += d;
        }
        let mut x = 0.5 * 2.0 * d;
        while x < 0.5 {
            for j in 0..8 {
                pos.push([x, (j as f64 + 0.5) * 2.0 * d + 0.5 * d * ((x / (2.0 * d)) as usize % 2) as f64]);
            }
            x += 2.0 * d;
        }
        let n = pos.len();
        let m = sl * d * d;
        let mut vel = vec![[0.0f64; 2]; n];
        let mut h: Vec<f64> = pos.iter().map(|p| if p[0] < 0.0 { 1.2 * d } else { 2.4 * d }).collect();
        let mut sigma = vec![0.0; n];
        let hp = HydroParams { cs: c, alpha: 1.0, beta: 2.0, eta: 0.1, balsara: false, pressure: true, r_cut: 1e9 };
        let n0 = hydro::n0(1.2);
        let fixed: Vec<bool> = pos.iter().map(|p| p[0].abs() > 0.42).collect();
        // Forces with periodic ghosts in y; returns (accelerations, Σ, neighbour counts).
        let forces = |pos: &[[f64; 2]], vel: &[[f64; 2]], h: &[f64], sigma_in: Option<&[f64]>| {
            let hmax = h.iter().cloned().fold(0.0, f64::max);
            let mut sl = Vec::new();
            let mut owner = Vec::new();
            for i in 0..pos.len() {
                for shift in [-w, 0.0, w] {
                    let y = pos[i][1] + shift;
                    if (-2.5 * hmax..w + 2.5 * hmax).contains(&y) {
                        let s = sigma_in.map(|s| s[i]).unwrap_or(1.0);
                        sl.push(Slot::new([pos[i][0], y], vel[i], h[i], m, s));
                        owner.push((i, shift == 0.0));
                    }
                }
            }
            let mut tree = Tree::default();
            let p: Vec<[f64; 2]> = sl.iter().map(|o| o.pos).collect();
            tree.sort(&p);
            let mut slots: Vec<Slot> = tree.order.iter().map(|&k| sl[k as usize]).collect();
            tree.refit(&mut slots);
            let real: Vec<usize> = (0..slots.len()).filter(|&s| owner[tree.order[s] as usize].1).collect();
            let mut lists = vec![Vec::new(); slots.len()];
            let mut sig = vec![0.0; pos.len()];
            let mut nn = vec![0u32; pos.len()];
            for &s in &real {
                tree.query(slots[s].pos, slots[s].h, &mut lists[s]);
                let d = hydro::density(&slots, s, &lists[s]);
                let i = owner[tree.order[s] as usize].0;
                sig[i] = d.sigma;
                nn[i] = d.n_ngb;
            }
            for s in 0..slots.len() {
                slots[s].sigma = sig[owner[tree.order[s] as usize].0];
            }
            let mut acc = vec![[0.0; 2]; pos.len()];
            for &s in &real {
                let f = hydro::force(&slots, None, s, &lists[s], None, &hp);
                acc[owner[tree.order[s] as usize].0] = f.acc;
            }
            (acc, sig, nn)
        };
        // Settle h on the initial lattice with eq. (12) first.
        for _ in 0..3 {
            let (_, s, nn) = forces(&pos, &vel, &h, None);
            for i in 0..n {
                h[i] = hydro::h_update(h[i], n0, nn[i]);
            }
            sigma = s;
        }
        let dt = 0.25 * d / c;
        let steps = (0.15 / dt).round() as usize;
        let (mut acc, s, _) = forces(&pos, &vel, &h, Some(&sigma));
        sigma = s;
        for _ in 0..steps {
            for i in 0..n {
                if !fixed[i] {
                    for k in 0..2 {
                        vel[i][k] += 0.5 * dt * acc[i][k];
                        pos[i][k] += dt * vel[i][k];
                    }
                    pos[i][1] = pos[i][1].rem_euclid(w);
                }
            }
            let pred: Vec<[f64; 2]> =
                (0..n).map(|i| [vel[i][0] + 0.5 * dt * acc[i][0], vel[i][1] + 0.5 * dt * acc[i][1]]).collect();
            let (a, s, nn) = forces(&pos, &pred, &h, Some(&sigma));
            acc = a;
            sigma = s;
            for i in 0..n {
                if !fixed[i] {
                    for k in 0..2 {
                        vel[i][k] += 0.5 * dt * acc[i][k];
                    }
                }
                h[i] = hydro::h_update(h[i], n0, nn[i]);
            }
        }
        let t = steps as f64 * dt;
        let exact = Riemann::new(c, sl, 0.25 * sl);
        let (mut e_s, mut e_u, mut vol) = (0.0, 0.0, 0.0);
        for i in 0..n {
            if pos[i][0].abs() < 0.3 {
                let (s_ex, u_ex) = exact.at(pos[i][0] / t);
                let dv = m / sigma[i];
                e_s += dv * (sigma[i] - s_ex).abs() / sl;
                e_u += dv * (vel[i][0] - u_ex).abs() / c;
                vol += dv;
            }
        }
        (e_s / vol, e_u / vol)
    }

    #[test]
    fn isothermal_shock_tube_converges_to_the_exact_riemann_solution() {
        let exact = Riemann::new(1.0, 1.0, 0.25);
        // Self-check of the exact solution: the isothermal jump condition across the shock.
        let s = exact.s_star * exact.u_star / (exact.s_star - exact.sr);
        assert!(((s - exact.u_star) * s - 1.0).abs() < 1e-9, "(S − u*) S = c² for a right shock");
        let coarse = shock_tube(0.02);
        let fine = shock_tube(0.01);
        eprintln!(
            "shock tube L1 errors: d = 0.02: Σ {:.4}, u {:.4}; d = 0.01: Σ {:.4}, u {:.4} (Σ* = {:.4}, u* = {:.4})",
            coarse.0, coarse.1, fine.0, fine.1, exact.s_star, exact.u_star
        );
        // Thresholds from the convergence study (errors measured at d = 0.02, 0.01, 0.005 were
        // recorded in the README): the fine run must beat these, and refining must help.
        assert!(fine.0 < 0.025 && fine.1 < 0.05, "fine L1 errors {fine:?}");
        assert!(fine.0 < 0.8 * coarse.0 && fine.1 < 0.8 * coarse.1, "errors must fall: {coarse:?} -> {fine:?}");
    }

    /// The convergence study behind the thresholds above (slow: `--ignored`).
    #[test]
    #[ignore]
    fn shock_tube_convergence_study() {
        for d in [0.02, 0.01, 0.005] {
            let (es, eu) = shock_tube(d);
            eprintln!("shock tube d = {d}: L1(Σ)/Σ_L = {es:.4}, L1(u)/c = {eu:.4}");
        }
    }

    // ------------------------------------------------------------------------------------
    // Free particles in the fixed potential
    // ------------------------------------------------------------------------------------

    /// Bar-frame equations of motion (Coriolis and centrifugal terms), the reference integrator.
    fn rk4_bar_frame(m: &Model, mut z: [f64; 4], t: f64, n: usize) -> [f64; 4] {
        let om = m.pattern_speed;
        let rhs = |z: [f64; 4]| {
            let a = m.acceleration_plane(z[0], z[1]);
            [z[2], z[3], a[0] + 2.0 * om * z[3] + om * om * z[0], a[1] - 2.0 * om * z[2] + om * om * z[1]]
        };
        let dt = t / n as f64;
        for _ in 0..n {
            let k1 = rhs(z);
            let k2 = rhs(std::array::from_fn(|i| z[i] + 0.5 * dt * k1[i]));
            let k3 = rhs(std::array::from_fn(|i| z[i] + 0.5 * dt * k2[i]));
            let k4 = rhs(std::array::from_fn(|i| z[i] + dt * k3[i]));
            z = std::array::from_fn(|i| z[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        z
    }

    fn free_config(extra: &[&str]) -> RunConfig {
        let mut o = vec!["pressure=false", "viscosity.alpha=0", "viscosity.beta=0", "particles=2000", "t_end=0.2"];
        o.extend_from_slice(extra);
        config(&o)
    }

    /// A bar too fast for the largest step is refused, naming the step to use; with that step
    /// the run starts. The paper's bars get 111 and 123 steps per period and pass.
    #[test]
    fn a_bar_faster_than_the_steps_is_refused() {
        let fast = Model { pattern_speed: 1e3, ..model("S") };
        let e = Simulation::with_model(free_config(&[]), fast.clone()).err().expect("refused");
        let msg = e.to_string();
        assert!(e.is_input() && msg.contains("of the bar period") && msg.contains("set dt_max <="), "{msg}");
        let limit = fast.bar_period_gyr() / crate::run::MIN_STEPS_PER_BAR_PERIOD;
        assert!(Simulation::with_model(free_config(&[&format!("dt_max={}", 0.9 * limit)]), fast.clone()).is_ok());
        // Just above the limit (the step used is output.every/2^k: 0.05/2^k > limit).
        let k = (0.05 / limit).log2().floor();
        let just_above = 0.05 / 2f64.powf(k);
        assert!(just_above > limit && just_above < 2.0 * limit);
        assert!(Simulation::with_model(free_config(&[&format!("dt_max={just_above}")]), fast.clone()).is_err());
        // The bound is on the bar, not on the orbital criterion's factor: smaller orbital steps
        // are no reason to refuse the paper's models, larger ones no licence for a fast bar.
        for m in [model("S"), model("A")] {
            assert!(Simulation::with_model(free_config(&["orbit_factor=0.005"]), m).is_ok());
        }
        assert!(Simulation::with_model(free_config(&["orbit_factor=5"]), fast).is_err());
    }

    #[test]
    fn free_particles_follow_the_orbits_potential_in_the_bar_frame() {
        // Bar fully on from t = 0; one bar period (0.192 Gyr). E_J of every particle is conserved
        // and a sample of orbits agrees with an RK4 integration in the bar frame.
        let m = model("S");
        let cfg = free_config(&["tau_on=0", "output.every=0.192", "t_end=0.192", "orbit_factor=0.02"]);
        let mut sim = Simulation::with_model(cfg, m.clone()).unwrap();
        let s0 = sim.snapshot();
        sim.advance_to(0.192).unwrap();
        let s1 = sim.snapshot();
        let t = sim.time_gyr() / GYR_PER_TIME_UNIT;
        let mut worst_ej: f64 = 0.0;
        let mut worst_pos: f64 = 0.0;
        for i in 0..s0.pos.len() {
            let (a, b) = (s0.pos[i], s1.pos[i]);
            let (va, vb) = (s0.vel[i], s1.vel[i]);
            let e0 = m.jacobi_energy(a[0], a[1], va[0], va[1]);
            let e1 = m.jacobi_energy(b[0], b[1], vb[0], vb[1]);
            worst_ej = worst_ej.max(((e1 - e0) / e0).abs());
            if i % 50 == 0 {
                let z = rk4_bar_frame(&m, [a[0], a[1], va[0], va[1]], t, 20000);
                let r = a[0].hypot(a[1]);
                worst_pos = worst_pos.max((z[0] - b[0]).hypot(z[1] - b[1]) / r);
            }
        }
        eprintln!(
            "free particles, one bar period: max |ΔE_J/E_J| = {worst_ej:.2e}, max |Δx|/R vs RK4 = {worst_pos:.2e}"
        );
        assert!(worst_ej < 1e-4, "E_J drift {worst_ej}");
        assert!(worst_pos < 2e-3, "orbits disagree with the bar-frame RK4: {worst_pos}");
    }

    #[test]
    fn a_closed_x2_orbit_of_the_orbits_crate_stays_closed_as_free_particles() {
        // The two crates must agree on the potential and the frame: a stable x2 orbit found by
        // `orbits::families`, launched as a free particle (and its point-symmetric partner) with
        // the bar fully on, stays on its closed curve for a period with E_J conserved.
        use orbits::families::{Families, FamilyName, FamilyOptions};
        let m = model("S");
        let fams = Families::trace(&m, &FamilyOptions::default());
        let stable: Vec<_> = fams.get(FamilyName::X2).expect("model S has x2").orbits().filter(|o| o.stable).collect();
        let o = stable[stable.len() / 2];
        let om = m.pattern_speed;
        let curve = o.sample(&orbits::Frame::new(&m), 4000, 1e-11).unwrap();
        // 100 particles spread along the orbit in time; at t = 0 the frames coincide, so the
        // inertial velocity is v_bar + Ω ẑ × r.
        let starts: Vec<[f64; 4]> = curve.iter().step_by(40).map(|(_, z)| *z).collect();
        let pos: Vec<[f64; 2]> = starts.iter().map(|z| [z[0], z[1]]).collect();
        let vel: Vec<[f64; 2]> = starts.iter().map(|z| [z[2] - om * z[1], z[3] + om * z[0]]).collect();
        let period = o.period_gyr();
        let cfg = free_config(&["tau_on=0", "output.every=0.05", "t_end=0.4", "orbit_factor=0.02"]);
        let n = pos.len();
        let mut sim = Simulation::with_state(cfg, m.clone(), pos, vel, vec![1.0; n]).unwrap();
        sim.advance_to(period).unwrap();
        let s1 = sim.snapshot();
        let size = curve.iter().fold(0.0f64, |a, (_, q)| a.max(q[0].hypot(q[1])));
        let (mut worst_off, mut worst_ej) = (0.0f64, 0.0f64);
        for (p, v) in s1.pos.iter().zip(&s1.vel) {
            let off = curve.iter().fold(f64::INFINITY, |a, (_, q)| a.min((q[0] - p[0]).hypot(q[1] - p[1])));
            worst_off = worst_off.max(off / size);
            let e1 = m.jacobi_energy(p[0], p[1], v[0], v[1]);
            worst_ej = worst_ej.max(((e1 - o.ej) / o.ej).abs());
        }
        eprintln!(
            "x2 orbit (E_J = {:.0}, period {period:.4} Gyr), {} free particles to t = {:.4} Gyr: at most {worst_off:.2e} of its size off the curve, |ΔE_J/E_J| ≤ {worst_ej:.2e}",
            o.ej,
            s1.pos.len(),
            s1.time_gyr
        );
        assert!((s1.time_gyr - period).abs() < 0.01 * period, "ran to {} for a period {period}", s1.time_gyr);
        assert!(worst_off < 1e-3, "particles left the closed orbit by {worst_off} of its size");
        assert!(worst_ej < 1e-4, "E_J drift {worst_ej}");
    }

    #[test]
    fn free_particles_stay_on_circular_orbits_without_bar() {
        let m = model("S").without_bar();
        let cfg = free_config(&["output.every=0.1", "t_end=0.2", "orbit_factor=0.02"]);
        let mut sim = Simulation::with_model(cfg, m.clone()).unwrap();
        let s0 = sim.snapshot();
        sim.advance_to(0.2).unwrap();
        let s1 = sim.snapshot();
        let mut worst: f64 = 0.0;
        for i in 0..s0.pos.len() {
            let r0 = s0.pos[i][0].hypot(s0.pos[i][1]);
            let r1 = s1.pos[i][0].hypot(s1.pos[i][1]);
            worst = worst.max(((r1 - r0) / r0).abs());
        }
        eprintln!("circular orbits, 0.2 Gyr: max |ΔR/R| = {worst:.2e}");
        assert!(worst < 1e-4, "circular orbits drift: {worst}");
    }

    // ------------------------------------------------------------------------------------
    // Gas
    // ------------------------------------------------------------------------------------

    /// Mean Σ of particles in radial bins of width dr.
    fn sigma_profile(s: &Snapshot, dr: f64, n: usize) -> Vec<f64> {
        let mut sum = vec![0.0f64; n];
        let mut cnt = vec![0.0f64; n];
        for i in 0..s.pos.len() {
            let k = (s.pos[i][0].hypot(s.pos[i][1]) / dr) as usize;
            if k < n {
                sum[k] += s.density[i];
                cnt[k] += 1.0;
            }
        }
        sum.iter().zip(&cnt).map(|(a, b)| a / b.max(1.0)).collect()
    }

    #[test]
    fn axisymmetric_gas_disc_stays_near_equilibrium() {
        // No bar: a uniform isothermal disc on circular orbits is in equilibrium inside r_cut.
        let m = model("S").without_bar();
        let cfg = config(&["particles=4000", "t_end=0.3", "output.every=0.1", "sound_speed=15"]);
        let mut sim = Simulation::with_model(cfg, m).unwrap();
        let s0 = sim.snapshot();
        sim.advance_to(0.3).unwrap();
        let s1 = sim.snapshot();
        let (p0, p1) = (sigma_profile(&s0, 0.5, 12), sigma_profile(&s1, 0.5, 12));
        let drift: Vec<f64> = p0.iter().zip(&p1).map(|(a, b)| b / a - 1.0).collect();
        eprintln!(
            "Σ(R) drift after 0.3 Gyr in 0.5 kpc bins (4000 particles): {:?}",
            drift.iter().map(|d| format!("{d:+.3}")).collect::<Vec<_>>()
        );
        // Between 0.5 and 5 kpc (away from the centre and from the disc edge) Σ stays within 10%.
        for (k, d) in drift.iter().enumerate().take(10).skip(1) {
            assert!(d.abs() < 0.10, "bin {k}: Σ drifted by {d}");
        }
        // The artificial viscosity of eq. (14) acts on the shear flow and drives a slow inflow
        // (the shear-viscosity problem of Section 3): measured +30% inside 1 kpc at 4000
        // particles, +29% at 8000 and +16% at 20000 after 0.3 Gyr. Bound it: an inflow, and
        // not a third more than measured here.
        let inner = |s: &Snapshot| {
            s.pos.iter().zip(&s.mass).filter(|(p, _)| p[0].hypot(p[1]) < 1.0).map(|(_, m)| m).sum::<f64>()
        };
        let grow = inner(&s1) / inner(&s0) - 1.0;
        eprintln!("mass inside 1 kpc grew by {grow:+.3}");
        assert!(grow > 0.0 && grow < 0.4, "viscous inflow {grow}, measured +0.30");
        // The initial lattice is uniform to 1% inside the disc (eq. 7 with eq. 10).
        let worst0 = p0.iter().take(11).skip(1).map(|p| (p / 1e6 - 1.0).abs()).fold(0.0, f64::max);
        eprintln!("initial ring lattice: worst |⟨Σ⟩/Σ0 − 1| over 0.5 kpc bins in 0.5–5.5 kpc = {worst0:.2e}");
        for (k, &p) in p0.iter().enumerate().take(11).skip(1) {
            assert!((p / 1e6 - 1.0).abs() < 0.01, "initial Σ bin {k}: {p}");
        }
    }

    #[test]
    fn a_pressure_supported_exponential_disc_stays_in_equilibrium() {
        // No bar, Σ ∝ exp(−R/R_s) at c_s = 60 km/s: the pressure gradient c_s² dlnΣ/dR of
        // eq. (13) supports the gas, so it is in equilibrium on circles at
        // v_φ² = v_c² − c_s² R/R_s (30% below v_c² at 3 kpc). The control starts the same disc
        // at v_c, out of balance by the pressure's c_s²/R_s: it swings in radial epicycles of
        // about (c_s²/R_s)/κ ≈ 40 km/s (measured: rms v_R up to 32 km/s over 1.5–4 kpc). The
        // supported disc stays within a fifth of that (measured 4 km/s, a slow outflow of 2–4
        // km/s at 2.5–4 kpc, the same at 16000 particles); with the pressure force 20% too
        // strong it moves at 12 km/s against its control's 36, 20% too weak at 5.9 against 26
        // (both fail, the second by 13%).
        let (r_s, cs) = (1.0, 60.0);
        let m = model("S").without_bar();
        let cfg = config(&["particles=4000", "t_end=0.12", "output.every=0.02", "sound_speed=60"]);
        let lat = crate::ic::ring_lattice(cfg.particles, 0.0, cfg.r_disk, 1e6, true, 0);
        let n = cfg.particles / 2;
        let pos = lat.pos[..n].to_vec();
        let mass: Vec<f64> = pos.iter().zip(&lat.mass).map(|(p, m)| m * (1.0 - p[0].hypot(p[1]) / r_s).exp()).collect();
        let start = |supported: bool| {
            let vel = pos
                .iter()
                .map(|&[x, y]| {
                    let r = x.hypot(y);
                    let vc2 = m.circular_speed(r).powi(2);
                    let v = if supported { (vc2 - cs * cs * r / r_s).max(0.0).sqrt() } else { vc2.sqrt() };
                    [-v * y / r, v * x / r]
                })
                .collect();
            Simulation::with_state(cfg.clone(), m.clone(), pos.clone(), vel, mass.clone()).unwrap()
        };
        // Mass-weighted rms radial velocity over 1.5–4 kpc.
        let ring = |s: &Snapshot| {
            let (mut w, mut v2) = (0.0, 0.0);
            for ((p, v), m) in s.pos.iter().zip(&s.vel).zip(&s.mass) {
                let r = p[0].hypot(p[1]);
                if (1.5..4.0).contains(&r) {
                    let vr = (p[0] * v[0] + p[1] * v[1]) / r;
                    (w, v2) = (w + m, v2 + m * vr * vr);
                }
            }
            (v2 / w).sqrt()
        };
        let (mut eq, mut control) = (start(true), start(false));
        let (mut eq_worst, mut control_worst) = (0.0f64, 0.0f64);
        for k in 1..=6 {
            let t = 0.02 * k as f64;
            eq.advance_to(t).unwrap();
            control.advance_to(t).unwrap();
            eq_worst = eq_worst.max(ring(&eq.snapshot()));
            control_worst = control_worst.max(ring(&control.snapshot()));
        }
        eprintln!(
            "rms v_R over 1.5–4 kpc, worst of 6 snapshots: supported {eq_worst:.2} km/s, at v_c {control_worst:.2}"
        );
        assert!(control_worst > 25.0, "the unsupported disc swings by only {control_worst} km/s");
        assert!(eq_worst < 0.2 * control_worst, "the supported disc moves radially at {eq_worst} km/s");
    }

    #[test]
    fn each_bar_growth_starts_the_gas_in_equilibrium() {
        // Section 2.2's circular orbits, in the potential the run has at t = 0: bulge + disc +
        // the bar's m = 0 part when only the non-axisymmetric part is grown, bulge + disc alone
        // when the whole bar is (unless it is on from the start, τ_on = 0). In Model S the bar's
        // m = 0 part adds 8–25 km/s at 1–4 kpc, so a start taken from the wrong potential, or a
        // force that does not match it, shows at once.
        let m = model("S");
        for r in [1.0, 2.0, 4.0] {
            let (with_bar, bare) = (m.circular_speed(r), m.without_bar().circular_speed(r));
            eprintln!("v_c({r} kpc): {with_bar:.1} km/s with the bar's m = 0 part, {bare:.1} without");
            assert!(with_bar - bare > 5.0, "the bar's m = 0 part at {r} kpc: {with_bar} vs {bare}");
        }
        let cases = [
            ("non-axisymmetric", "tau_on=100", m.clone()),
            ("whole", "tau_on=100", m.without_bar()),
            ("whole", "tau_on=0", m.clone()),
        ];
        for (growth, tau_on, potential) in cases {
            let growth_key = format!("bar_growth={growth}");
            // Free particles: with τ_on = 100 Gyr the bar's shape is 1e-6 of its final strength
            // after 0.05 Gyr, so every orbit stays circular if start and force agree.
            let cfg = free_config(&[&growth_key, tau_on, "output.every=0.05", "t_end=0.05", "orbit_factor=0.02"]);
            let mut sim = Simulation::with_model(cfg, m.clone()).unwrap();
            let s0 = sim.snapshot();
            let mut worst_v: f64 = 0.0;
            for (p, v) in s0.pos.iter().zip(&s0.vel) {
                let r = p[0].hypot(p[1]);
                // Bar frame → inertial at t = 0: v_φ gains Ω_p R.
                let (vr, vphi) =
                    ((p[0] * v[0] + p[1] * v[1]) / r, (p[0] * v[1] - p[1] * v[0]) / r + m.pattern_speed * r);
                worst_v = worst_v.max(vr.abs()).max((vphi - potential.circular_speed(r)).abs());
            }
            assert!(worst_v < 1e-9, "{growth}, {tau_on}: worst velocity error {worst_v} km/s");
            if tau_on == "tau_on=0" {
                continue; // the bar is fully on: the orbits are not circular, only the start is checked
            }
            sim.advance_to(0.05).unwrap();
            let s1 = sim.snapshot();
            let worst_r = (0..s0.pos.len())
                .map(|i| {
                    let (r0, r1) = (s0.pos[i][0].hypot(s0.pos[i][1]), s1.pos[i][0].hypot(s1.pos[i][1]));
                    ((r1 - r0) / r0).abs()
                })
                .fold(0.0, f64::max);
            eprintln!("{growth}: circular orbits over 0.05 Gyr, max |ΔR/R| = {worst_r:.2e}");
            // Measured 1.0e-4 (the integrator, as without a bar); a 1% error in the m = 0 force
            // gives 2.8e-3, 0.3% 9e-4.
            assert!(worst_r < 3e-4, "{growth}: orbits drift by {worst_r}");
        }
    }

    #[test]
    fn recycling_relaxes_a_doubled_disc_to_sigma0_as_eq5_says() {
        // Eq. (5), dΣ/dt = α (Σ0² − Σ²), for a uniform disc started at Σ = 2Σ0 (every mass
        // doubled) has the solution Σ/Σ0 = (1 + C e^(−2kt)) / (1 − C e^(−2kt)), C = 1/3, k = αΣ0.
        // Free particles on circular orbits without the bar keep the disc uniform, so the run's
        // per-particle law, eq. (18), must follow it. α = 10 M☉⁻¹ pc² Gyr⁻¹ (αΣ0 = 10/Gyr).
        // Eq. (18) gives each particle the area (h/ζ)², and h from eq. (12) makes that q ≈ 0.946
        // of m/Σ (measured below): the rate is k = q αΣ0, to 0.15%; with k = αΣ0 itself, Σ is
        // within 1.5% of eq. (5).
        let m = model("S").without_bar();
        let over: Vec<String> = [
            "pressure=false",
            "viscosity.alpha=0",
            "viscosity.beta=0",
            "particles=3000",
            "point_symmetry=false",
            "t_end=0.1",
            "output.every=0.025",
            "orbit_factor=0.02",
            "recycling.alpha=10",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let cfg = RunConfig::from_toml_str("model = \"unused\"\n[recycling]\n", "test", &over).unwrap();
        let zeta = cfg.zeta;
        let start = Simulation::with_model(cfg.clone(), m.clone()).unwrap().snapshot();
        let om = m.pattern_speed;
        // The snapshot is in the bar frame; at t = 0 the inertial velocity is v + Ω ẑ × r.
        let vel = start.pos.iter().zip(&start.vel).map(|(p, v)| [v[0] - om * p[1], v[1] + om * p[0]]).collect();
        let mass = start.mass.iter().map(|m| 2.0 * m).collect();
        let mut sim = Simulation::with_state(cfg, m, start.pos.clone(), vel, mass).unwrap();
        let eq5 = |k: f64, t: f64| {
            let e = (-2.0 * k * t).exp() / 3.0;
            (1.0 + e) / (1.0 - e)
        };
        let (mut worst, mut worst_q): (f64, f64) = (0.0, 0.0);
        for t in [0.025, 0.05, 0.1] {
            sim.advance_to(t).unwrap();
            let s = sim.snapshot();
            let (mut sigma, mut q, mut n) = (0.0, 0.0, 0.0);
            for i in 0..s.pos.len() {
                let r = s.pos[i][0].hypot(s.pos[i][1]);
                if r > 1.0 && r < 4.0 {
                    sigma += s.density[i] / 1e6;
                    q += (s.h[i] / zeta).powi(2) * s.density[i] / s.mass[i];
                    n += 1.0;
                }
            }
            let (got, q) = (sigma / n, q / n);
            let (want, want_q) = (eq5(10.0, s.time_gyr), eq5(10.0 * q, s.time_gyr));
            eprintln!(
                "recycling: t = {:.3} Gyr, ⟨Σ⟩/Σ0 over 1-4 kpc = {got:.4}; eq. (5) {want:.4}, with k = q αΣ0 (q = {q:.4}) {want_q:.4}",
                s.time_gyr
            );
            worst = worst.max((got / want - 1.0).abs());
            worst_q = worst_q.max((got / want_q - 1.0).abs());
        }
        assert!(worst < 0.02, "Σ departs from eq. (5) by {worst}");
        assert!(worst_q < 3e-3, "Σ departs from eq. (5) with the particles' own area by {worst_q}");
    }

    fn short_barred_config() -> RunConfig {
        config(&["particles=2000", "t_end=0.04", "output.every=0.02", "tau_on=0.01", "sound_speed=15"])
    }

    #[test]
    fn every_gas_step_obeys_its_three_time_step_conditions() {
        // At a sync point every particle has just chosen its step: it may not exceed the Courant
        // condition C h / (c_s + 1.2 (α c_s + β max_j |μ_ij|)) (Monaghan 1992, μ of eq. 15), the
        // acceleration condition f_a √(h/|a|) or the orbital one f_o/Ω, Ω² = |a_ext|/R, and block
        // steps are the largest power of two below the smallest, so mostly within a factor 2 of
        // it. With the default factors the orbital condition binds almost everywhere in so small
        // a run; relaxed, at 30 km/s, the Courant condition does, and with f_a = 0.03 the
        // acceleration condition.
        let base = ["particles=2000", "t_end=0.04", "output.every=0.02", "tau_on=0.01"];
        for (extra, binding) in [
            (["sound_speed=15", "orbit_factor=0.05", "accel_factor=0.3"], 2),
            (["sound_speed=30", "orbit_factor=0.5", "accel_factor=3"], 0),
            (["sound_speed=15", "orbit_factor=0.5", "accel_factor=0.03"], 1),
        ] {
            let mut sim = Simulation::with_model(config(&[&base[..], &extra[..]].concat()), model("S")).unwrap();
            sim.advance_to(0.02).unwrap();
            let c = sim.config.clone();
            let tick = crate::timestep::TimeLine::new(c.output.every, c.dt_max).tick;
            let (a, b, cs) = (c.viscosity.alpha, c.viscosity.beta, c.sound_speed);
            let frame = sim.external().frame(sim.time_gyr() / GYR_PER_TIME_UNIT);
            let p = sim.particles();
            let (mut near, mut bound_by) = (0, [0; 3]);
            for i in 0..p.len() {
                let step = (p.t_end[i] - p.t_begin[i]) as f64 * tick;
                let ext = sim.external().accel(&frame, p.pos[i]);
                let omega = (ext[0].hypot(ext[1]) / p.pos[i][0].hypot(p.pos[i][1])).sqrt();
                let limits = [
                    c.courant * p.h[i] / (cs + 1.2 * (a * cs + b * p.mu_max[i])),
                    c.accel_factor * (p.h[i] / p.acc[i][0].hypot(p.acc[i][1])).sqrt(),
                    c.orbit_factor / omega,
                ];
                let (k, &dt) = limits.iter().enumerate().min_by(|x, y| x.1.total_cmp(y.1)).unwrap();
                assert!(step <= dt * (1.0 + 1e-12), "{extra:?}, particle {i}: step {step:e} above {limits:?}");
                if step > 0.5 * dt {
                    near += 1;
                }
                bound_by[k] += 1;
            }
            eprintln!(
                "{extra:?}: {near} of {} steps within a factor 2 of the smallest condition; it is the Courant, acceleration, orbital one for {bound_by:?}",
                p.len()
            );
            assert!(near > p.len() / 2 && bound_by[binding] > p.len() / 2, "{extra:?}: {near}, {bound_by:?}");
        }
    }

    #[test]
    fn a_restart_cannot_switch_bar_growth_or_tau_on_while_the_bar_grows() {
        // τ_on = 0.01 Gyr: at t = 0 the ramp is still to come, at 0.02 Gyr it is over and the
        // two growth modes give the same potential.
        let mut sim = Simulation::with_model(short_barred_config(), model("S")).unwrap();
        let young = sim.snapshot();
        let err = Simulation::from_snapshot(&young, &["bar_growth=whole".into()]).err().expect("refused");
        assert!(err.to_string().contains("bar_growth"), "{err}");
        // Nor how long it grows: the amplitude A(t) would jump at the restart.
        let err = Simulation::from_snapshot(&young, &["tau_on=0.005".into()]).err().expect("refused");
        assert!(err.to_string().contains("tau_on"), "{err}");
        let hotter = Simulation::from_snapshot(&young, &["sound_speed=20".into()]).unwrap();
        assert_eq!(hotter.config.sound_speed, 20.0);
        sim.advance_to(0.02).unwrap();
        let mut whole = Simulation::from_snapshot(&sim.snapshot(), &["bar_growth=whole".into()]).unwrap();
        assert_eq!(whole.config.bar_growth, crate::config::BarGrowth::Whole);
        // A grown bar cannot be made to grow again (a τ_on past t: A(t) would fall from 1), but
        // a τ_on that also ended before t changes nothing and is taken.
        let grown = sim.snapshot();
        let err = Simulation::from_snapshot(&grown, &["tau_on=0.05".into()]).err().expect("refused");
        assert!(err.to_string().contains("tau_on"), "{err}");
        assert!(Simulation::from_snapshot(&grown, &["tau_on=0.015".into()]).is_ok());
        // Past τ_on both modes apply the full model's force (ramp A = 1: the bar whole, no m = 0
        // table), so the run with the switched mode goes on exactly as the uninterrupted one.
        sim.advance_to(0.04).unwrap();
        whole.advance_to(0.04).unwrap();
        let (a, b) = (sim.snapshot(), whole.snapshot());
        assert_eq!((a.time_gyr, a.pos.len()), (b.time_gyr, b.pos.len()));
        assert!(a.pos == b.pos && a.vel == b.vel, "the switched growth mode changed the evolution after τ_on");
    }

    #[test]
    fn restart_equals_uninterrupted_run_bitwise() {
        let m = model("S");
        let mut a = Simulation::with_model(short_barred_config(), m.clone()).unwrap();
        a.advance_to(0.02).unwrap();
        let mid = a.snapshot();
        a.advance_to(0.04).unwrap();
        let end_a = a.snapshot();
        // Through the HDF5 file, as the command line does.
        let dir = std::env::temp_dir().join(format!("sim-restart-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("mid.hdf5");
        crate::snapshot::write_snapshot(&path, &mid).unwrap();
        let back = crate::snapshot::read_snapshot(&path).unwrap();
        let mut b = Simulation::from_snapshot(&back, &[]).unwrap();
        b.advance_to(0.04).unwrap();
        let end_b = b.snapshot();
        std::fs::remove_dir_all(&dir).ok();
        assert!(end_a.pos.len() == 2000 && end_a.time_gyr == end_b.time_gyr);
        assert_eq!(end_a.pos, end_b.pos);
        assert_eq!(end_a.vel, end_b.vel);
        assert_eq!(end_a.extra, end_b.extra);
        assert_eq!(end_a, end_b);
        // A restart with a changed parameter runs and takes it.
        let c = Simulation::from_snapshot(&back, &["sound_speed=10".into()]).unwrap();
        assert_eq!(c.config.sound_speed, 10.0);
    }

    #[test]
    fn imposed_point_symmetry_equals_integrating_every_particle() {
        // Section 2.2 imposes point symmetry: only half the particles are integrated, each
        // partner sitting at −r, −v. From a point-symmetric start, integrating all particles
        // (point_symmetry = false) must give the same flow, each particle where its half-run
        // twin is. The two runs sum neighbours in different orders, so they agree to rounding
        // (3e-14 kpc after 0.02 Gyr), not bitwise; a partner placed, moved or weighted wrongly
        // (in the density, the forces or the time steps) shows far above that: a partner's Σ
        // off by 1e-6 of itself fails.
        let m = model("S");
        let cfg = short_barred_config();
        let start = Simulation::with_model(cfg.clone(), m.clone()).unwrap();
        let p = start.particles();
        let n = p.len();
        let mirrored = |v: &[[f64; 2]]| {
            v.iter().chain(v).enumerate().map(|(i, x)| if i < n { *x } else { [-x[0], -x[1]] }).collect()
        };
        let mut sym =
            Simulation::with_state(cfg.clone(), m.clone(), p.pos.clone(), p.vel.clone(), p.mass.clone()).unwrap();
        let full_cfg = RunConfig { point_symmetry: false, ..cfg };
        let mass = p.mass.iter().chain(&p.mass).copied().collect();
        let mut full = Simulation::with_state(full_cfg, m, mirrored(&p.pos), mirrored(&p.vel), mass).unwrap();
        sym.advance_to(0.02).unwrap();
        full.advance_to(0.02).unwrap();
        let (a, b) = (sym.snapshot(), full.snapshot());
        assert_eq!(a.ids.len(), 2 * n);
        assert_eq!(a.ids, b.ids, "partners have ids i + n in both runs");
        let moved =
            a.pos.iter().zip(&start.snapshot().pos).map(|(x, y)| (x[0] - y[0]).hypot(x[1] - y[1])).fold(0.0, f64::max);
        let worst = a.pos.iter().zip(&b.pos).map(|(x, y)| (x[0] - y[0]).hypot(x[1] - y[1])).fold(0.0, f64::max);
        assert!(moved > 0.1, "the flow moved the gas (at most {moved} kpc)");
        assert!(worst < 1e-10, "a particle differs by {worst:e} kpc between the imposed and the integrated symmetry");
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let m = model("S");
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut s = Simulation::with_model(short_barred_config(), m.clone()).unwrap();
                s.advance_to(0.04).unwrap();
                s.snapshot()
            })
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one, two);
    }

    #[test]
    fn a_non_finite_state_stops_the_run_naming_particle_time_and_quantity() {
        let m = model("S");
        let dir = std::env::temp_dir().join(format!("sim-nan-{}", std::process::id()));
        let mut sim = Simulation::with_model(short_barred_config(), m.clone()).unwrap();
        sim.advance_to(0.02).unwrap();
        sim.particles_mut().vel[41][1] = f64::NAN;
        let e = sim.run(&dir, &mut |_| {}).unwrap_err().to_string();
        assert!(e.contains("particle 42") && e.contains("velocity") && e.contains("0.02"), "{e}");
        // Nothing with the bad state was written.
        assert!(!dir.join("snapshot_0001.hdf5").exists() && !dir.join("snapshot_0002.hdf5").exists());
        // A good run into the same folder, then a failure: the good snapshots stand.
        let mut good = Simulation::with_model(short_barred_config(), m).unwrap();
        good.run(&dir, &mut |_| {}).unwrap();
        let before = std::fs::read(dir.join("snapshot_0002.hdf5")).unwrap();
        assert!(sim.run(&dir, &mut |_| {}).is_err());
        assert_eq!(std::fs::read(dir.join("snapshot_0002.hdf5")).unwrap(), before);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn the_central_sink_takes_the_gas_inside_its_radius_and_counts_it() {
        let m = model("S");
        let mut cfg = short_barred_config();
        cfg.sink_radius = 0.5;
        let mut sim = Simulation::with_model(cfg, m).unwrap();
        let s0 = sim.snapshot();
        let inside: f64 = s0.pos.iter().zip(&s0.mass).filter(|(p, _)| p[0].hypot(p[1]) < 0.5).map(|(_, m)| m).sum();
        assert!(inside > 0.0);
        sim.advance_to(0.002).unwrap();
        let s1 = sim.snapshot();
        // No gas is left inside the sink. The sink acts at the last full sync point before
        // 0.002 Gyr; since then the gas, on circular orbits (the bar at 10% of its strength),
        // moved radially by far less than 1 pc.
        let r_min = s1.pos.iter().map(|p| p[0].hypot(p[1])).fold(f64::INFINITY, f64::min);
        assert!(r_min >= 0.5 - 1e-3, "a particle at R = {r_min} kpc is left inside the 0.5 kpc sink");
        // Circular orbits: exactly the initial inner particles went (they stay inside 0.5 kpc),
        // by their IDs, and their mass is what the sink counts.
        let ids_out: Vec<u64> =
            s0.ids.iter().zip(&s0.pos).filter(|(_, p)| p[0].hypot(p[1]) >= 0.5).map(|(&id, _)| id).collect();
        let mut left = s1.ids.clone();
        left.sort_unstable();
        let mut want = ids_out.clone();
        want.sort_unstable();
        assert_eq!(left, want, "the particles left are those that started outside the sink");
        assert!((sim.sink_mass() - inside).abs() < 1e-9 * inside, "{} vs {inside}", sim.sink_mass());
        let total = |s: &Snapshot| s.mass.iter().sum::<f64>();
        assert!((total(&s0) - total(&s1) - inside).abs() < 1e-6 * total(&s0));
    }

    #[test]
    fn the_neighbour_number_stays_near_n0_in_a_barred_flow() {
        // eq. (12) aims at N_i ≈ N0 = 4πζ² everywhere and at all times, in the bar's shocks too:
        // after the bar has grown and the gas has piled up in its shocks (the densest tenth at
        // about 2 Σ0), the median count and the median over the densest tenth of the gas both lie within two of
        // N0, for ζ = 1.2 and 1.8 (a count that did not follow ζ² would miss the second by 2.25×).
        let m = model("S");
        for zeta in [1.2, 1.8] {
            let mut cfg = short_barred_config();
            cfg.zeta = zeta;
            let mut sim = Simulation::with_model(cfg, m.clone()).unwrap();
            sim.advance_to(0.04).unwrap();
            let p = sim.particles();
            let n0 = crate::hydro::n0(zeta);
            let median = |mut v: Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            };
            let all = median(p.n_ngb.iter().map(|&n| f64::from(n)).collect());
            let mut by_density: Vec<usize> = (0..p.len()).collect();
            by_density.sort_by(|&a, &b| p.sigma[b].total_cmp(&p.sigma[a]));
            let densest = median(by_density[..p.len() / 10].iter().map(|&i| f64::from(p.n_ngb[i])).collect());
            let compressed = median(by_density[..p.len() / 10].iter().map(|&i| p.sigma[i]).collect());
            // Σ0 = 1 M☉/pc² = 1e6 M☉/kpc²; measured 2.0 and 1.9 Σ0.
            assert!(compressed > 1.5e6, "the bar has compressed the densest tenth to only Σ = {compressed:.3e}");
            // Within two of N0 (the counts are whole numbers; measured: 18 and 41, both ways).
            assert!((all - n0).abs() <= 2.0, "ζ = {zeta}: median N {all} against N0 = {n0:.1}");
            assert!((densest - n0).abs() <= 2.0, "ζ = {zeta}: densest tenth's median N {densest} against N0 = {n0:.1}");
        }
    }

    #[test]
    fn no_smoothing_length_falls_below_h_min() {
        // Without a floor the gas compressing in the bar's first 0.04 Gyr gets h below the
        // median; with h_min at the median every h stays at or above it, at the start and later,
        // while the rest of the gas keeps its own (larger) h.
        let m = model("S");
        let mut free = Simulation::with_model(short_barred_config(), m.clone()).unwrap();
        free.advance_to(0.04).unwrap();
        let mut h = free.snapshot().h;
        h.sort_by(f64::total_cmp);
        let (median, smallest) = (h[h.len() / 2], h[0]);
        assert!(smallest < 0.9 * median, "the floor must bind: smallest h {smallest}, median {median}");
        let mut cfg = short_barred_config();
        cfg.h_min = median;
        let mut floored = Simulation::with_model(cfg, m).unwrap();
        assert!(floored.snapshot().h.iter().all(|&x| x >= median));
        floored.advance_to(0.04).unwrap();
        let h = floored.snapshot().h;
        assert!(h.iter().all(|&x| x >= median), "smallest {}", h.iter().cloned().fold(f64::INFINITY, f64::min));
        assert!(h.iter().any(|&x| x > 1.1 * median), "h above the floor is the particle's own");
    }

    #[test]
    fn momentum_and_angular_momentum_change_from_hydro_forces_is_zero_without_point_symmetry() {
        // A barred run without point symmetry: the hydrodynamic part of the accelerations at a
        // full sync point sums to zero momentum change (pair antisymmetry of eq. 13) and zero
        // torque about the centre (each pair's force lies along r_ij, pressure and viscosity
        // alike), so the gas can change its angular momentum only through the bar.
        let m = model("S");
        let cfg = config(&[
            "particles=1500",
            "point_symmetry=false",
            "t_end=0.02",
            "output.every=0.01",
            "tau_on=0.005",
            "r_cut=100",
        ]);
        let mut sim = Simulation::with_model(cfg, m).unwrap();
        sim.advance_to(0.01).unwrap();
        let p = sim.particles();
        let f = sim.external().frame(sim.time_gyr() / GYR_PER_TIME_UNIT);
        let (mut px, mut py, mut scale) = (0.0, 0.0, 0.0);
        let (mut torque, mut torque_scale) = (0.0, 0.0);
        for i in 0..p.len() {
            let ext = sim.external().accel(&f, p.pos[i]);
            let (hx, hy) = (p.acc[i][0] - ext[0], p.acc[i][1] - ext[1]);
            let [x, y] = p.pos[i];
            px += p.mass[i] * hx;
            py += p.mass[i] * hy;
            scale += p.mass[i] * hx.hypot(hy);
            torque += p.mass[i] * (x * hy - y * hx);
            torque_scale += p.mass[i] * x.hypot(y) * hx.hypot(hy);
        }
        assert!(scale > 0.0);
        assert!(px.abs() < 1e-9 * scale && py.abs() < 1e-9 * scale, "net hydro force {px}, {py} of {scale}");
        assert!(torque.abs() < 1e-9 * torque_scale, "net hydro torque {torque} of {torque_scale}");
    }
}
