//! Pull-off under a spring of finite stiffness (docs/physics.md, "Loading through a spring"):
//! its limits (C for a soft spring, H for a stiff one), the corner D, the jump inside C→D against
//! an independent solve of dF/dδ = −k on the closed-form slope of the contact branch, JKR
//! against its closed form, the dissipated energy against quadrature, stability along the
//! path, random stiffnesses, and the locus over k.

use std::f64::consts::PI;

use proptest::prelude::*;
use pulloff::models::jkr::JkrModel;
use pulloff::models::meniscus::MeniscusModel;
use pulloff::models::{Conditions, Control, Liquid, LocusPulloff, Model, PathRequest, Sweep};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// R = 50 nm, E = 1 GPa, ν = 0.3, water at 300 K, contact angle `theta`.
fn conditions(rh: f64, theta: f64) -> Conditions {
    Conditions {
        liquid: Liquid {
            contact_angle_deg: theta,
            ..Liquid::water()
        },
        ..Conditions::paper_sphere(rh)
    }
}

fn with_springs(springs: &[f64]) -> PathRequest {
    PathRequest {
        springs: springs.to_vec(),
        ..PathRequest::default()
    }
}

// ---- An independent reference: the contact branch in closed form (docs/physics.md (13), (14),
// (65)), solved by bisection, sharing nothing with the engine or the models.

/// H(t) = t − (1 − t²) arctan t, by its series for small t.
fn h(t: f64) -> f64 {
    if t < 0.1 {
        let s = t * t;
        t * s * (4.0 / 3.0 - s * (8.0 / 15.0 - s * (12.0 / 35.0 - s * 16.0 / 63.0)))
    } else {
        t - (1.0 - t * t) * t.atan()
    }
}

fn h_prime(t: f64) -> f64 {
    2.0 * t * t.atan() + 2.0 * t * t / (1.0 + t * t)
}

fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// T at contact radius A: λ A² H(T) = 2.
fn t_of(lambda: f64, a: f64) -> f64 {
    bisect(|t| lambda * a * a * h(t) - 2.0, 1e-12, 1e12)
}

/// P(A) on the contact branch.
fn force(lambda: f64, a: f64) -> f64 {
    let t = t_of(lambda, a);
    a * a * a - 0.5 * PI * lambda * a * a * t * t
}

/// dP/dΔ = (dP/dA)/(2A), dP/dA = 3A² − πλAT² + 2πλ A T H(T)/H′(T).
fn slope(lambda: f64, a: f64) -> f64 {
    let t = t_of(lambda, a);
    let dp = 3.0 * a * a - PI * lambda * a * t * t + 2.0 * PI * lambda * a * t * h(t) / h_prime(t);
    dp / (2.0 * a)
}

#[test]
fn the_jump_inside_c_d_satisfies_df_ddelta_equals_minus_k() {
    let c = conditions(0.05, 0.0);
    let springs = [10.0, 30.0, 45.0, 60.0];
    let run = MeniscusModel::default()
        .pulloff(&c, &with_springs(&springs))
        .unwrap();
    let d = run.derived;
    let u = d.units;
    let a_c = run.pulloffs.fixed_load.unwrap().contact_radius / u.length;
    // The check values of docs/physics.md (five digits).
    for (s, f) in run.springs.iter().zip([-5.7236e-8, -5.0388e-8, -4.6969e-8]) {
        assert!(rel(s.jump.unwrap().force, f) < 1e-4, "{:?}", s.jump);
    }
    for s in &run.springs {
        let kbar = s.stiffness * u.approach / u.force;
        let jump = s.jump.unwrap();
        assert_eq!(s.at.map(|a| a.to_string()).as_deref(), Some("C-D"));
        assert!(s.converged);
        // Independent: A where dP/dΔ = −k̄, between the point contact and C.
        let a = bisect(|a| slope(d.lambda, a) + kbar, 1e-4 * a_c, a_c);
        assert!(
            rel(jump.contact_radius, a * u.length) < 1e-10,
            "k = {}: a = {:e} vs {:e}",
            s.stiffness,
            jump.contact_radius,
            a * u.length
        );
        assert!(rel(jump.force, force(d.lambda, a) * u.force) < 1e-10);
        assert!(rel(jump.approach, a * a * u.approach) < 1e-10);
        // Z = δ + F/k, and the most tensile force on the stable part is F_C.
        assert!(rel(s.piezo.unwrap(), jump.approach + jump.force / s.stiffness) < 1e-15);
        let f_c = run.pulloffs.fixed_load.unwrap().force;
        assert!(rel(s.min_force.unwrap(), f_c) < 1e-15);
    }
}

#[test]
fn soft_and_stiff_springs_reproduce_c_and_h_and_the_corner_is_d() {
    for theta in [0.0, 40.0] {
        let c = conditions(0.05, theta);
        let d = c.derive().unwrap();
        // πRp* and 2πRp*: cos θ does not enter (p* = γ/r_k).
        let (k1, k2) = (
            PI * d.radius * d.laplace_pressure,
            2.0 * PI * d.radius * d.laplace_pressure,
        );
        let springs = [
            1e-9,
            0.99 * k1,
            1.001 * k1,
            0.5 * (k1 + k2),
            0.999 * k2,
            1.001 * k2,
            1e9,
        ];
        let run = MeniscusModel::default()
            .pulloff(&c, &with_springs(&springs))
            .unwrap();
        let (cc, hh) = (
            run.pulloffs.fixed_load.unwrap(),
            run.pulloffs.fixed_grips.unwrap(),
        );
        let at: Vec<String> = run
            .springs
            .iter()
            .map(|s| s.at.unwrap().to_string())
            .collect();
        assert_eq!(at, ["C-D", "C-D", "D", "D", "D", "H", "H"], "theta {theta}");
        // k → 0: C to 1e-10.
        let soft = run.springs[0].jump.unwrap();
        assert!(rel(soft.force, cc.force) < 1e-10);
        assert!(rel(soft.contact_radius, cc.contact_radius) < 1e-10);
        assert!(rel(soft.approach, cc.approach) < 1e-10);
        // The corner: D itself, F = −4πRγ cos θ, a = δ = 0.
        for s in &run.springs[2..5] {
            let j = s.jump.unwrap();
            assert!(rel(j.force, -d.point_contact_force()) < 1e-12, "{:?}", j);
            assert_eq!((j.contact_radius, j.approach), (0.0, 0.0));
        }
        // k → ∞: H, δ = −z*, F = 0.
        for s in &run.springs[5..] {
            let j = s.jump.unwrap();
            assert!(
                rel(j.approach, hh.approach) < 1e-10 && rel(j.approach, -d.meniscus_height) < 1e-10
            );
            assert!(j.force.abs() < 1e-10 * d.point_contact_force());
        }
    }
}

#[test]
fn the_energy_dissipated_matches_quadrature_and_the_corner_closed_form() {
    let c = conditions(0.05, 0.0);
    let d = c.derive().unwrap();
    let u = d.units;
    let model = MeniscusModel::default();
    let kd = 1.5 * PI * d.radius * d.laplace_pressure;
    // A path study's steps (ds_max 0.04).
    let request = PathRequest {
        settings: pulloff::continuation::Settings {
            ds: 0.04,
            ds_max: 0.04,
            ..Default::default()
        },
        ..with_springs(&[30.0, kd])
    };
    let run = model.path(&c, &request).unwrap();
    let energy_unit = u.force * u.approach;
    let zbar = 2.0 / (PI * d.lambda);
    // At D (docs/physics.md (71)): W = z̄(1 − k̄/πλ) + k̄(2/k̄ − z̄)²/2, in units πwℓ².
    let corner = &run.springs[1];
    assert_eq!(corner.at.map(|a| a.to_string()).as_deref(), Some("D"));
    let kbar = kd * u.approach / u.force;
    let exact = zbar * (1.0 - kbar / (PI * d.lambda)) + 0.5 * kbar * (2.0 / kbar - zbar).powi(2);
    let got = corner.energy_dissipated.unwrap() / energy_unit;
    // Achieved 2.0e-16: the steps' nodes are exact points of the contact chart (six-point
    // Gauss in its angle θ) and of the bridge (in u), not Newton-corrected ones.
    assert!(rel(got, exact) < 1e-15, "{got} vs {exact}");
    // A pull-off run's longer steps (ds_max 0.2): the same, 2.0e-16 (with nodes corrected in
    // the step's pseudo-arclength it was ~1e-8).
    let quick = model.pulloff(&c, &with_springs(&[kd])).unwrap();
    let got = quick.springs[0].energy_dissipated.unwrap() / energy_unit;
    assert!(rel(got, exact) < 1e-15, "{got} vs {exact}");
    // Inside C→D: the contact branch by Gauss–Legendre in A, the bridge and free parts closed.
    let s = &run.springs[0];
    let kbar = s.stiffness * u.approach / u.force;
    let j = s.jump.unwrap();
    let (aj, z) = (j.contact_radius / u.length, s.piezo.unwrap() / u.approach);
    let nodes = [
        (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
        (-0.538_469_310_105_683, 0.478_628_670_499_366_5),
        (0.0, 0.568_888_888_888_888_9),
        (0.538_469_310_105_683, 0.478_628_670_499_366_5),
        (0.906_179_845_938_664, 0.236_926_885_056_189_1),
    ];
    let panels = 400;
    let mut contact = 0.0;
    for i in 0..panels {
        let (lo, hi) = (
            aj * i as f64 / panels as f64,
            aj * (i + 1) as f64 / panels as f64,
        );
        for (x, w) in nodes {
            let a = 0.5 * (lo + hi) + 0.5 * (hi - lo) * x;
            let f = force(d.lambda, a) - kbar * (z - a * a);
            contact += 0.5 * (hi - lo) * w * f * 2.0 * a;
        }
    }
    // Bridge: P = −πλ(Δ + z̄) from Δ = −z̄ to 0; then free from Z to −z̄.
    let bridge = -0.5 * PI * d.lambda * zbar * zbar - kbar * (z * zbar + 0.5 * zbar * zbar);
    let free = 0.5 * kbar * (-zbar - z).powi(2);
    let exact = contact + bridge + free;
    let got = s.energy_dissipated.unwrap() / energy_unit;
    // Achieved 1.5e-16.
    assert!(rel(got, exact) < 1e-15, "{got} vs {exact}");
    // The landing: free, F = 0 at δ = Z.
    let l = s.landing.unwrap();
    assert_eq!(s.landing_on.map(|l| l.name()), Some("free"));
    assert_eq!(l.force, 0.0);
    assert!(rel(l.approach, s.piezo.unwrap()) < 1e-15);
    assert!(rel(s.force_drop.unwrap(), -j.force) < 1e-15);
}

#[test]
fn jkr_under_a_spring_against_its_closed_form() {
    let c = conditions(0.3, 0.0);
    let u = c.derive().unwrap().units;
    let sqrt6 = 6f64.sqrt();
    // P = A³ − √6 A^(3/2), Δ = A² − (2/3)√6 A^(1/2): dP/dA + k̄ dΔ/dA = 0 between the folds.
    let p = |a: f64| a.powi(3) - sqrt6 * a.powf(1.5);
    let dp = |a: f64| 3.0 * a * a - 1.5 * sqrt6 * a.sqrt();
    let dd = |a: f64| 2.0 * a - sqrt6 / (3.0 * a.sqrt());
    let (a_grips, a_load) = (6f64.powf(-1.0 / 3.0), 1.5f64.cbrt());
    let springs = [0.01, 1.0, 10.0, 100.0, 1e4];
    let run = JkrModel.pulloff(&c, &with_springs(&springs)).unwrap();
    for s in &run.springs {
        let kbar = s.stiffness * u.approach / u.force;
        let a = bisect(|a| dp(a) + kbar * dd(a), a_grips * (1.0 + 1e-12), a_load);
        let j = s.jump.unwrap();
        let (pj, aj) = (j.force / u.force, j.contact_radius / u.length);
        assert!(rel(aj, a) < 1e-10, "k = {}: A {aj} vs {a}", s.stiffness);
        assert!(
            rel(pj, p(a)) < 1e-10,
            "k = {}: P {pj} vs {}",
            s.stiffness,
            p(a)
        );
        // Between the fixed-load −3/2 and the fixed-grips −5/6.
        assert!(pj > -1.5 && pj < -5.0 / 6.0, "{pj}");
        assert_eq!(s.at.map(|a| a.to_string()).as_deref(), Some("P-P'"));
        assert_eq!(s.landing_on.map(|l| l.name()), Some("free"));
    }
}

#[test]
fn stability_switches_at_c_under_fixed_load_and_at_h_under_fixed_grips() {
    for rh in [0.05, 0.5, 0.95] {
        let c = conditions(rh, 0.0);
        let run = MeniscusModel::default()
            .path(&c, &with_springs(&[20.0]))
            .unwrap();
        let s_c = run.landmarks.iter().find(|l| l.label == "C").unwrap().state;
        let i_c = run.points.iter().position(|p| p.state == s_c).unwrap();
        for (i, p) in run.points.iter().enumerate() {
            assert_eq!(
                p.stable_under(Control::FixedLoad),
                i <= i_c,
                "RH {rh}: point {i} of {} (C at {i_c})",
                run.points.len()
            );
            // Under fixed grips all the way to H, the last point.
            assert!(p.stable_under(Control::FixedGrips), "RH {rh}: point {i}");
        }
        // The spring loses stability exactly at its jump.
        let j = run.springs[0].jump.unwrap();
        let i_j = run
            .points
            .iter()
            .position(|p| p.state == j)
            .unwrap_or_else(|| panic!("RH {rh}: the jump {j:?} is not a stored point"));
        for (i, p) in run.points.iter().enumerate() {
            assert_eq!(p.stable_under(Control::Spring(0)), i <= i_j, "RH {rh}: {i}");
        }
        // dF/dδ along the path: −k at a jump inside C→D (at the corner D the contact chart's
        // rates both vanish: no slope there).
        if run.springs[0].at.map(|a| a.to_string()).as_deref() == Some("C-D") {
            let slope_at_jump = run.points[i_j].slope.unwrap();
            assert!(rel(slope_at_jump, -20.0) < 1e-10, "{slope_at_jump}");
        } else {
            let at = run.springs[0].at.map(|a| a.to_string());
            assert!(
                matches!(at.as_deref(), Some("D") | Some("H")),
                "RH {rh}: {at:?}"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn a_jump_lies_between_c_and_h(
        log_k in -3.0..4.0f64,
        rh in 0.02..0.98f64,
        theta in 0.0..60.0f64,
    ) {
        let k = 10f64.powf(log_k);
        let c = conditions(rh, theta);
        let run = MeniscusModel::default().path(&c, &with_springs(&[k])).unwrap();
        let s = &run.springs[0];
        let j = s.jump.unwrap();
        let f_c = run.pulloffs.fixed_load.unwrap().force;
        // Between F_C and 0 (H's force is zero to rounding).
        prop_assert!(
            j.force >= f_c * (1.0 + 1e-12) && j.force <= 1e-12 * f_c.abs(),
            "{} vs {f_c}",
            j.force
        );
        let arc = |label: &str| run.landmarks.iter().find(|l| l.label == label).unwrap();
        let s_j = run.points.iter().position(|p| p.state == j).unwrap();
        let s_c = run.points.iter().position(|p| p.state == arc("C").state).unwrap();
        prop_assert!(s_j >= s_c && s_j < run.points.len());
        prop_assert!(s.energy_dissipated.unwrap() >= 0.0);
        prop_assert!(s.jump_distance.unwrap() >= 0.0);
    }
}

#[test]
fn the_locus_over_stiffness_is_monotone_and_agrees_with_one_parameter_runs() {
    let c = conditions(0.05, 0.0);
    let model = MeniscusModel::default();
    let values: Vec<f64> = (0..20)
        .map(|i| 10f64.powf(-1.0 + 4.0 * i as f64 / 19.0))
        .collect();
    let locus = model
        .locus(&c, Sweep::Stiffness, &values, &Default::default())
        .unwrap();
    assert!(locus.continued);
    // The jump reaches D at πRp* (an event of the fold curve).
    let d = c.derive().unwrap();
    let reach = locus
        .events
        .iter()
        .find(|e| e.pulloff == LocusPulloff::Spring)
        .unwrap();
    assert!(
        rel(reach.value, PI * d.radius * d.laplace_pressure) < 1e-9,
        "{}",
        reach.value
    );
    // Monotone: the tension just before the jump falls as the spring stiffens.
    let forces: Vec<f64> = locus
        .points()
        .into_iter()
        .map(|(e, _)| e.spring.as_ref().unwrap().jump.unwrap().force)
        .collect();
    for w in forces.windows(2) {
        assert!(w[1] >= w[0], "{forces:?}");
    }
    // Against one-parameter runs at the 20 requested values.
    let runs = model.pulloff(&c, &with_springs(&values)).unwrap();
    for (k, s) in values.iter().zip(&runs.springs) {
        let e = locus.requested.iter().find(|e| e.value == *k).unwrap();
        let (a, b) = (e.spring.as_ref().unwrap().jump.unwrap(), s.jump.unwrap());
        assert!(
            (a.force - b.force).abs() <= 1e-10 * b.force.abs(),
            "k = {k}: {} vs {}",
            a.force,
            b.force
        );
        assert!((a.contact_radius - b.contact_radius).abs() <= 1e-9 * d.units.length);
        assert_eq!(e.spring.as_ref().unwrap().at, s.at);
    }
}

#[test]
fn the_softest_allowed_spring_reads_the_fixed_load_pull_off_on_every_sphere() {
    // k = 1e-12 N/m (the lower limit) on the spheres at the corners of the input limits: k̄ spans
    // about 1e-21 to 1e-6, and the jump must be C (k → 0) to rounding, never the underflowed
    // "jump at H with force 0" that k̄ = 0 in the watch's weights (1, 1/k̄) would give.
    let (k_min, _) = pulloff::models::STIFFNESS;
    for (radius, modulus) in [
        (1e-10, 1e3),
        (1e-10, 1e13),
        (1.0, 1e3),
        (1.0, 1e13),
        (5e-8, 1e9),
    ] {
        for rh in [0.05, 0.6] {
            let mut c = conditions(rh, 0.0);
            c.sphere.radius = radius;
            c.sphere.youngs_modulus = modulus;
            let run = MeniscusModel::default()
                .pulloff(&c, &with_springs(&[k_min]))
                .unwrap();
            let cc = run.pulloffs.fixed_load.unwrap();
            let s = &run.springs[0];
            let j = s.jump.unwrap();
            let e = rel(j.force, cc.force);
            assert!(e < 1e-12, "R {radius}, E {modulus}, RH {rh}: {e:e} {s:?}");
            assert!(s.piezo.unwrap().is_finite() && s.energy_dissipated.unwrap().is_finite());
        }
    }
}

#[test]
fn springs_outside_the_limits_are_refused_by_the_library_naming_the_spring() {
    let c = conditions(0.05, 0.0);
    let (k_min, k_max) = pulloff::models::STIFFNESS;
    for k in [
        -1.0,
        0.0,
        1e-153,
        f64::MIN_POSITIVE,
        k_min * (1.0 - f64::EPSILON),
        k_max * (1.0 + f64::EPSILON),
        f64::INFINITY,
        f64::NAN,
    ] {
        for model in [&MeniscusModel::default() as &dyn Model, &JkrModel] {
            let err = model.pulloff(&c, &with_springs(&[1.0, k])).unwrap_err();
            let text = err.to_string();
            assert!(
                text.starts_with(&format!("springs[1] = {k:?} is out of range"))
                    && text.contains("1e-12 <= k <= 1e12"),
                "k = {k:e}: {text}"
            );
            assert!(model.path(&c, &with_springs(&[k])).is_err());
            assert!(model
                .locus(&c, Sweep::Stiffness, &[1.0, k], &Default::default())
                .is_err());
        }
    }
}

#[test]
fn a_path_cut_short_before_the_jump_says_so_and_reports_no_reading() {
    let c = conditions(0.05, 0.0);
    for (name, settings) in [
        (
            "max_steps",
            pulloff::continuation::Settings {
                max_steps: 2,
                ..Default::default()
            },
        ),
        (
            "max_arclength",
            pulloff::continuation::Settings {
                max_arclength: 0.05,
                ..Default::default()
            },
        ),
    ] {
        let request = PathRequest {
            settings,
            springs: vec![1.0],
            ..PathRequest::default()
        };
        let run = MeniscusModel::default().pulloff(&c, &request).unwrap();
        let s = &run.springs[0];
        assert!(s.jump.is_none() && s.min_force.is_none(), "{name}: {s:?}");
        assert!(
            run.warnings
                .iter()
                .any(|w| w.contains(&format!("before the path was cut short by {name}"))),
            "{name}: {:?}",
            run.warnings
        );
        assert!(
            !run.warnings.iter().any(|w| w.contains("never separates")),
            "{name}: {:?}",
            run.warnings
        );
    }
}

#[test]
fn a_finite_range_force_separates_continuously_and_grobelny_says_it_has_no_jump() {
    use pulloff::models::grobelny::GrobelnyModel;
    use pulloff::models::lennard_jones::LennardJonesModel;
    let c = conditions(0.3, 0.0);
    let lj = LennardJonesModel::default();
    let run = lj.pulloff(&c, &with_springs(&[1000.0])).unwrap();
    assert!(run.springs[0].jump.is_none());
    assert!(
        run.warnings
            .iter()
            .any(|w| w.contains("separates continuously, without a jump")),
        "{:?}",
        run.warnings
    );
    let g = GrobelnyModel::default();
    let run = g.pulloff(&c, &with_springs(&[1.0, 10.0])).unwrap();
    assert_eq!(run.springs.len(), 2);
    assert!(run.springs.iter().all(|s| s.jump.is_none()));
    assert!(
        run.warnings
            .iter()
            .any(|w| w.contains("no jump under a spring")),
        "{:?}",
        run.warnings
    );
    assert!(g.pulloff(&c, &with_springs(&[0.0])).is_err());
}
