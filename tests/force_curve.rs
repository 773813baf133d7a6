//! The whole force-curve cycle under a spring (docs/physics.md, "The whole force-curve cycle"):
//! the meniscus model's snap-in at H, its landing and both jumps' energies against an
//! independent closed-form solve and quadrature written here, the check values of an
//! independent mpmath solve, the loop ∮F dZ against the jumps, JKR against its closed forms,
//! the stiff-spring limits, every meniscus option, and random inputs.

use std::f64::consts::PI;

use proptest::prelude::*;
use pulloff::models::jkr::JkrModel;
use pulloff::models::meniscus::MeniscusModel;
use pulloff::models::{Conditions, ForceCurve, Liquid, Model, ModelRef, PathRequest};
use pulloff::scene::{default_path_settings, family};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn conditions(rh: f64, theta: f64) -> Conditions {
    Conditions {
        liquid: Liquid {
            contact_angle_deg: theta,
            ..Liquid::water()
        },
        ..Conditions::paper_sphere(rh)
    }
}

fn cycles(model: &dyn Model, c: &Conditions, springs: &[f64]) -> Vec<ForceCurve> {
    model
        .force_curve(c, springs, None, &default_path_settings())
        .unwrap()
        .force_curves
}

fn model(json: serde_json::Value) -> ModelRef {
    let kind = json["kind"].as_str().unwrap().to_string();
    family(&kind)
        .unwrap()
        .parse(json.as_object().unwrap(), "model")
        .unwrap()
}

// ---- An independent reference: the meniscus contact branch in closed form (docs/physics.md
// (13), (14)) and its slope, by bisection, and Gauss–Legendre quadrature; nothing shared with
// the engine.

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

fn t_of(lambda: f64, a: f64) -> f64 {
    bisect(|t| lambda * a * a * h(t) - 2.0, 1e-12, 1e12)
}

/// P(A) on the contact branch (Δ = A²).
fn force(lambda: f64, a: f64) -> f64 {
    let t = t_of(lambda, a);
    a * a * a - 0.5 * PI * lambda * a * a * t * t
}

/// dP/dΔ on the contact branch.
fn slope(lambda: f64, a: f64) -> f64 {
    let t = t_of(lambda, a);
    let dp = 3.0 * a * a - PI * lambda * a * t * t + 2.0 * PI * lambda * a * t * h(t) / h_prime(t);
    dp / (2.0 * a)
}

/// ∫ f over [a, b] by composite 8-point Gauss–Legendre on `panels` panels.
fn gauss(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    const X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let h = (b - a) / panels as f64;
    (0..panels)
        .map(|i| {
            let (lo, hi) = (a + i as f64 * h, a + (i + 1) as f64 * h);
            let (m, r) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            X.iter()
                .zip(W)
                .map(|(&x, w)| w * r * (f(m - r * x) + f(m + r * x)))
                .sum::<f64>()
        })
        .sum()
}

/// The meniscus model's snap-in under k̄ (Maugis units): from H (Δ = −z̄) to the first root of
/// g = P + k̄(Δ − Z̄) on the contact branch; (A_L, P_L, energy = −∫ g dΔ from H to it, and the
/// gross size of its two parts, bridge and contact, which can cancel).
fn meniscus_snap_in(lambda: f64, kbar: f64) -> (f64, f64, f64, f64) {
    let zbar = 2.0 / (PI * lambda);
    let g = |a: f64| force(lambda, a) + kbar * (a * a + zbar);
    // The first sign change on a fine log grid, then bisection.
    let mut lo = 1e-6;
    let mut hi = lo;
    while g(hi) < 0.0 {
        lo = hi;
        hi *= 1.01;
    }
    let a_l = bisect(g, lo, hi);
    let bridge = 0.5 * (kbar - PI * lambda) * zbar * zbar;
    let contact = |panels| gauss(|a| g(a) * 2.0 * a, 0.0, a_l, panels);
    let (c1, c2) = (contact(64), contact(128));
    assert!(rel(c1, c2) < 1e-13, "quadrature not converged: {c1} {c2}");
    (
        a_l,
        force(lambda, a_l),
        -(bridge + c2),
        bridge.abs() + c2.abs(),
    )
}

/// The snap-off inside C-D under k̄ < πλ/2: A_J where dP/dΔ = −k̄, Z̄ there, and the energy
/// ∫ g dΔ from the free landing δ = Z to the jump.
fn meniscus_snap_off(lambda: f64, kbar: f64, a_c: f64) -> (f64, f64, f64) {
    let zbar = 2.0 / (PI * lambda);
    let a_j = bisect(|a| slope(lambda, a) + kbar, 1e-4 * a_c, a_c);
    let z = a_j * a_j + force(lambda, a_j) / kbar;
    let g = |a: f64| force(lambda, a) + kbar * (a * a - z);
    let free = 0.5 * kbar * (-zbar - z).powi(2);
    let bridge = -0.5 * PI * lambda * zbar * zbar + 0.5 * kbar * (z * z - (zbar + z).powi(2));
    let contact = gauss(|a| g(a) * 2.0 * a, 0.0, a_j, 128);
    (a_j, z, free + bridge + contact)
}

/// ∮ F dZ over the cycle's points by the trapezoid rule, and the same on every other point of
/// each quasi-static stretch (the jumps' two points kept): the difference estimates its error.
fn trapezoid(f: &ForceCurve) -> (f64, f64) {
    let pts: Vec<(f64, f64)> = f
        .approach
        .iter()
        .chain(&f.retract)
        .map(|p| (p.piezo, p.state.force))
        .collect();
    let area = |p: &[(f64, f64)]| {
        p.windows(2)
            .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
            .sum::<f64>()
    };
    let coarse: Vec<(f64, f64)> = pts
        .iter()
        .enumerate()
        .filter(|(i, p)| {
            let vertical = |j: usize| pts.get(j).is_some_and(|q| q.0 == p.0);
            i % 2 == 0 || *i + 1 == pts.len() || vertical(i + 1) || (*i > 0 && vertical(i - 1))
        })
        .map(|(_, p)| *p)
        .collect();
    let fine = area(&pts);
    (fine, (fine - area(&coarse)).abs())
}

fn energy(j: &Option<pulloff::models::SiCycleJump>) -> f64 {
    j.as_ref().map_or(0.0, |j| j.energy_dissipated)
}

#[test]
fn the_check_values_of_the_independent_mpmath_solve() {
    // docs/physics.md, "The whole force-curve cycle": R = 50 nm, E = 1 GPa, ν = 0.3, RH 5 %.
    let c = conditions(0.05, 0.0);
    let f = cycles(&MeniscusModel::default(), &c, &[1.0, 10.0, 100.0, 200.0]);
    // Within half a unit of the last printed digit.
    let printed = |got: f64, text: &str| {
        let v: f64 = text.parse().unwrap();
        let mantissa = text.split('e').next().unwrap();
        let digits = mantissa.split('.').nth(1).map_or(0, str::len) as i32;
        let exponent = v.abs().log10().floor() as i32;
        let half_unit = 0.5 * 10f64.powi(exponent - digits);
        assert!((got - v).abs() <= half_unit, "{got:e} is not {text}");
    };
    let table = [
        (
            "-4.781994e-9",
            "4.433836e-9",
            "1.86165e-16",
            "C-D",
            "-5.929161e-8",
            "-5.837836e-8",
            "1.69931e-15",
            "1.88547e-15",
        ),
        (
            "-3.479879e-8",
            "3.131721e-9",
            "1.10334e-16",
            "C-D",
            "-5.723614e-8",
            "-5.214823e-9",
            "1.29045e-16",
            "2.39379e-16",
        ),
        (
            "-5.148284e-8",
            "1.666706e-10",
            "2.74985e-18",
            "D",
            "-4.523893e-8",
            "-4.523893e-10",
            "2.35766e-18",
            "5.10751e-18",
        ),
    ];
    for (curve, row) in f.iter().zip(table) {
        let (landing_f, landing_d, e_in, at, off_f, off_z, e_off, area) = row;
        let snap_in = curve.approach_jump.as_ref().unwrap();
        printed(snap_in.piezo, "-3.481579e-10");
        printed(snap_in.landing.force, landing_f);
        printed(snap_in.landing.approach, landing_d);
        printed(snap_in.energy_dissipated, e_in);
        assert_eq!(snap_in.landing_on, "contact");
        let off = curve.retract_jump.as_ref().unwrap();
        assert_eq!(off.at, at);
        printed(off.state.force, off_f);
        printed(off.piezo, off_z);
        printed(off.energy_dissipated, e_off);
        assert_eq!(off.landing_on, "free");
        assert_eq!(off.landing.force, 0.0);
        printed(curve.hysteresis_energy.unwrap(), area);
    }
    let stiff = &f[3];
    assert!(stiff.approach_jump.is_none());
    let off = stiff.retract_jump.as_ref().unwrap();
    assert_eq!(off.at, "H");
    printed(off.piezo, "-3.481579e-10");
    assert_eq!((off.state.force, off.energy_dissipated), (0.0, 0.0));
    assert_eq!(stiff.hysteresis_energy, Some(0.0));
}

#[test]
fn meniscus_snap_in_at_h_below_2_pi_r_p_and_none_above() {
    for theta in [0.0, 30.0] {
        let c = conditions(0.05, theta);
        let d = c.derive().unwrap();
        let k2 = 2.0 * PI * d.radius * d.laplace_pressure;
        let springs = [
            0.01,
            1.0,
            0.3 * k2,
            0.9 * k2,
            0.999 * k2,
            1.001 * k2,
            3.0 * k2,
            1e6,
        ];
        let f = cycles(&MeniscusModel::default(), &c, &springs);
        for (curve, &k) in f.iter().zip(&springs) {
            match &curve.approach_jump {
                Some(j) => {
                    assert!(k < k2, "k = {k}: a snap-in above 2πRp* = {k2}");
                    assert_eq!(j.at, "H");
                    assert!(rel(j.piezo, -d.meniscus_height) < 1e-12, "{}", j.piezo);
                    assert!(rel(j.state.approach, -d.meniscus_height) < 1e-12);
                    assert_eq!(j.landing_on, "contact");
                }
                None => assert!(k > k2, "k = {k}: no snap-in below 2πRp* = {k2}"),
            }
        }
    }
}

#[test]
fn meniscus_landing_and_energies_against_the_closed_form_and_quadrature() {
    let c = conditions(0.05, 0.0);
    let d = c.derive().unwrap();
    let u = d.units;
    let springs = [0.3, 1.0, 10.0, 30.0, 60.0, 100.0, 125.0];
    let model = MeniscusModel::default();
    let f = cycles(&model, &c, &springs);
    let energy_unit = u.force * u.approach;
    let a_c = model
        .pulloff(&c, &PathRequest::default())
        .unwrap()
        .pulloffs
        .fixed_load
        .unwrap()
        .contact_radius
        / u.length;
    // Today's jump under the same springs, from zero load.
    let today = model
        .pulloff(
            &c,
            &PathRequest {
                springs: springs.to_vec(),
                ..PathRequest::default()
            },
        )
        .unwrap();
    let (mut worst_landing, mut worst_in, mut worst_off, mut worst_loop) = (0f64, 0f64, 0f64, 0f64);
    for ((curve, &k), spring) in f.iter().zip(&springs).zip(&today.springs) {
        let kbar = k * u.approach / u.force;
        let (a_l, p_l, e_in, gross) = meniscus_snap_in(d.lambda, kbar);
        let j = curve.approach_jump.as_ref().unwrap();
        let landing = j.landing;
        worst_landing = worst_landing
            .max(rel(landing.contact_radius, a_l * u.length))
            .max(rel(landing.force, p_l * u.force))
            .max(rel(landing.approach, a_l * a_l * u.approach));
        // Against the gross size of the integral's parts: near k = 2πRp* the energy vanishes
        // (the landing nears H) while its parts do not, so its relative error grows as 1/E.
        worst_in =
            worst_in.max((j.energy_dissipated - e_in * energy_unit).abs() / (gross * energy_unit));
        // The landing is stable: dF/dδ + k > 0.
        assert!(slope(d.lambda, a_l) + kbar > 0.0);
        // The snap-off is today's spring jump.
        let off = curve.retract_jump.as_ref().unwrap();
        let jump = spring.jump.unwrap();
        assert!(rel(off.state.force, jump.force) < 1e-12, "k = {k}");
        assert!(rel(off.piezo, spring.piezo.unwrap()) < 1e-12, "k = {k}");
        assert_eq!(Some(off.at), spring.at);
        if k < PI * d.radius * d.laplace_pressure {
            let (a_j, z, e_off) = meniscus_snap_off(d.lambda, kbar, a_c);
            assert!(rel(jump.contact_radius, a_j * u.length) < 1e-10);
            assert!(rel(off.piezo, z * u.approach) < 1e-10);
            worst_off = worst_off.max(rel(off.energy_dissipated, e_off * energy_unit));
        }
        // The loop against the two jumps.
        let sum = energy(&curve.approach_jump) + energy(&curve.retract_jump);
        worst_loop = worst_loop.max(rel(curve.hysteresis_energy.unwrap(), sum));
        // And ∮F dZ on the points, to the trapezoid rule's own error.
        let (area, error) = trapezoid(curve);
        assert!(
            (area - sum).abs() <= error,
            "k = {k}: trapezoid {area:e} ± {error:e} vs {sum:e}"
        );
        // The most tensile force on the retract is F_C: C is passed stably under any spring.
        let f_c = today.pulloffs.fixed_load.unwrap().force;
        assert!(rel(curve.adhesion_force, f_c) < 1e-14);
    }
    // Agreement achieved (default path settings): the landing 2.3e-14, the energies 7.5e-16
    // and 9.5e-16 (the engine's six-point Gauss quadrature in the contact chart's angle θ and
    // the bridge's u on its steps), the loop against the jumps 2.0e-14 (the same steps,
    // another integrand: ∫P dΔ + ΔP²/2k̄, with cancellation).
    assert!(worst_landing < 1e-13, "landing {worst_landing:e}");
    assert!(worst_in < 4e-15, "snap-in energy {worst_in:e}");
    assert!(worst_off < 4e-15, "snap-off energy {worst_off:e}");
    assert!(worst_loop < 1e-13, "loop vs jumps {worst_loop:e}");
}

#[test]
fn jkr_snap_in_at_z_zero_against_its_polynomial_and_snap_off_against_the_closed_form() {
    let c = conditions(0.05, 0.0);
    let d = c.derive().unwrap();
    let u = d.units;
    let s6 = 6f64.sqrt();
    let springs = [0.3, 1.0, 10.0, 100.0, 1e4];
    let f = cycles(&JkrModel, &c, &springs);
    let energy_unit = u.force * u.approach;
    // JKR in b = √A: P = b⁶ − √6 b³, Δ = b⁴ − (2/3)√6 b, dΔ = (4b³ − (2/3)√6) db.
    let p = |b: f64| b.powi(6) - s6 * b.powi(3);
    let delta = |b: f64| b.powi(4) - 2.0 / 3.0 * s6 * b;
    let d_delta = |b: f64| 4.0 * b.powi(3) - 2.0 / 3.0 * s6;
    let (mut worst_root, mut worst_energy) = (0f64, 0f64);
    for (curve, &k) in f.iter().zip(&springs) {
        let kbar = k * u.approach / u.force;
        // Z̄ = 0: b(b⁵ + k̄b³ − √6b² − (2/3)√6k̄) = 0 has one positive root (one sign change).
        let poly = |b: f64| b.powi(5) + kbar * b.powi(3) - s6 * b * b - 2.0 / 3.0 * s6 * kbar;
        let b_l = bisect(poly, 0.0, 2.0 + kbar.sqrt() + 2.0);
        let j = curve.approach_jump.as_ref().unwrap();
        assert_eq!(j.at, "O");
        assert!(j.piezo.abs() < 1e-12 * u.approach);
        worst_root = worst_root
            .max(rel(j.landing.contact_radius, b_l * b_l * u.length))
            .max(rel(j.landing.force, p(b_l) * u.force));
        let g_in = |b: f64| (p(b) + kbar * delta(b)) * d_delta(b);
        let e_in = gauss(g_in, 0.0, b_l, 128).abs();
        worst_energy = worst_energy.max(rel(j.energy_dissipated, e_in * energy_unit));
        // The snap-off: dP/dΔ = −k̄ between the fixed-grips and the fixed-load folds, landing
        // free at Z̄ < 0.
        let slope =
            |b: f64| (6.0 * b.powi(5) - 3.0 * s6 * b * b) / (4.0 * b.powi(3) - 2.0 / 3.0 * s6);
        let (b_grips, b_load) = (6f64.powf(-1.0 / 6.0), 1.5f64.powf(1.0 / 6.0));
        let b_j = bisect(|b| slope(b) + kbar, b_grips * (1.0 + 1e-12), b_load);
        let z = delta(b_j) + p(b_j) / kbar;
        let off = curve.retract_jump.as_ref().unwrap();
        assert_eq!(
            (off.at.to_string(), off.landing_on.name()),
            ("P-P'".into(), "free")
        );
        assert!(rel(off.state.force, p(b_j) * u.force) < 1e-10, "k = {k}");
        assert!(rel(off.piezo, z * u.approach) < 1e-10);
        let g_off = |b: f64| (p(b) + kbar * (delta(b) - z)) * d_delta(b);
        let e_off = 0.5 * kbar * z * z + gauss(g_off, 0.0, b_j, 128);
        worst_energy = worst_energy.max(rel(off.energy_dissipated, e_off.abs() * energy_unit));
        let sum = energy(&curve.approach_jump) + energy(&curve.retract_jump);
        assert!(rel(curve.hysteresis_energy.unwrap(), sum) < 3e-8);
        // The fixed-load pull-off −(3/2)πwR is passed stably.
        assert!(rel(curve.adhesion_force, -1.5 * u.force) < 1e-12);
    }
    // Agreement achieved: the landing 4e-14, the energies 6e-9.
    assert!(worst_root < 1e-13, "landing {worst_root:e}");
    assert!(worst_energy < 1e-8, "energies {worst_energy:e}");
}

#[test]
fn stiff_springs_have_no_jumps_and_no_loop_where_the_path_is_single_valued_in_delta() {
    let c = conditions(0.3, 10.0);
    for m in [
        model(serde_json::json!({"kind": "meniscus"})),
        model(serde_json::json!({"kind": "meniscus", "geometry": "sphere"})),
        model(serde_json::json!({"kind": "bradley"})),
    ] {
        for curve in cycles(m.as_ref(), &c, &[1e5, 1e9]) {
            assert!(curve.approach_jump.is_none(), "{}", m.tag());
            let off = curve.retract_jump.as_ref().unwrap();
            assert_eq!(
                (off.at.to_string(), off.energy_dissipated),
                ("H".into(), 0.0)
            );
            assert_eq!(curve.hysteresis_energy, Some(0.0), "{}", m.tag());
        }
    }
}

#[test]
fn bradley_snaps_onto_the_rigid_contact_at_d() {
    let c = conditions(0.05, 0.0);
    let d = c.derive().unwrap();
    let k2 = 2.0 * PI * d.radius * d.laplace_pressure;
    let zs = d.meniscus_height;
    for curve in cycles(
        model(serde_json::json!({"kind": "bradley"})).as_ref(),
        &c,
        &[1.0, 50.0, 100.0],
    ) {
        let k = curve.stiffness;
        let j = curve.approach_jump.as_ref().unwrap();
        // Lands at δ = 0 with F = k(Z − 0) = −k z*, after (2πRp* − k) z*²/2.
        assert_eq!(j.landing.approach, 0.0);
        assert!(rel(j.landing.force, -k * zs) < 1e-12);
        assert!(rel(j.energy_dissipated, 0.5 * (k2 - k) * zs * zs) < 1e-10);
        let off = curve.retract_jump.as_ref().unwrap();
        assert_eq!(off.at, "D");
        let sum = j.energy_dissipated + off.energy_dissipated;
        assert!(rel(curve.hysteresis_energy.unwrap(), sum) < 1e-9);
    }
}

#[test]
fn every_meniscus_option_closes_its_loop() {
    let c = conditions(0.4, 20.0);
    for m in [
        model(serde_json::json!({"kind": "meniscus", "geometry": "sphere"})),
        model(serde_json::json!({"kind": "meniscus",
            "molecular_film": {"thickness": 4e-10, "mode": "exclude"}})),
        model(serde_json::json!({"kind": "meniscus",
            "molecular_film": {"thickness": 4e-10, "mode": "validity"}})),
    ] {
        let d = c.derive().unwrap();
        let k2 = 2.0 * PI * d.radius * d.laplace_pressure;
        for curve in cycles(m.as_ref(), &c, &[0.01 * k2, 0.3 * k2, 0.8 * k2]) {
            let j = curve.approach_jump.as_ref().unwrap();
            assert!(rel(j.piezo, -d.meniscus_height) < 1e-12, "{}", m.tag());
            assert!(j.energy_dissipated > 0.0);
            let sum = energy(&curve.approach_jump) + energy(&curve.retract_jump);
            let (area, error) = trapezoid(&curve);
            assert!(
                (area - sum).abs() <= error,
                "{}: {area:e} ± {error:e} vs {sum:e}",
                m.tag()
            );
            assert!(
                rel(curve.hysteresis_energy.unwrap(), sum) < 3e-8,
                "{}",
                m.tag()
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn random_cycles_are_stable_dissipative_and_coincide_outside_the_jumps(
        log_k in -1.0..3.5f64,
        rh in 0.02..0.9f64,
        theta in 0.0..50.0f64,
        log_e in 8.5..10.5f64,
    ) {
        let k = 10f64.powf(log_k);
        let c = Conditions {
            sphere: pulloff::models::Sphere {
                youngs_modulus: 10f64.powf(log_e),
                ..Conditions::paper_sphere(rh).sphere
            },
            ..conditions(rh, theta)
        };
        let d = c.derive().unwrap();
        let model = MeniscusModel::default();
        let f_c = model.pulloff(&c, &PathRequest::default()).unwrap().pulloffs.fixed_load.unwrap();
        let curve = &cycles(&model, &c, &[k])[0];
        let kbar = k * d.units.approach / d.units.force;
        let e_in = energy(&curve.approach_jump);
        let e_off = energy(&curve.retract_jump);
        prop_assert!(e_in >= 0.0 && e_off >= 0.0);
        prop_assert!(rel(curve.adhesion_force, f_c.force) < 1e-12);
        if let Some(j) = &curve.approach_jump {
            // Landing stable on the contact branch: dP/dΔ + k̄ > 0 (closed form).
            let a = j.landing.contact_radius / d.units.length;
            prop_assert!(slope(d.lambda, a) + kbar > 0.0);
            // Outside the loop, approach and retract are the same states.
            let z_in = j.piezo;
            let above = |pts: &[pulloff::models::SiCurvePoint]| {
                let mut v: Vec<(u64, u64)> = pts
                    .iter()
                    .filter(|p| p.piezo > z_in + 1e-9 * z_in.abs())
                    .map(|p| (p.piezo.to_bits(), p.state.force.to_bits()))
                    .collect();
                v.sort();
                v.dedup();
                v
            };
            let (a_up, r_up) = (above(&curve.approach), above(&curve.retract));
            prop_assert!(!a_up.is_empty());
            prop_assert_eq!(a_up, r_up);
        }
        let sum = e_in + e_off;
        let area = curve.hysteresis_energy.unwrap();
        prop_assert!((area - sum).abs() <= 3e-8 * sum.max(1e-300), "{area:e} vs {sum:e}");
    }
}
