//! JKR, DMT, Bradley, Maugis–Dugdale and Grobelny against their closed forms and the
//! Maugis–Dugdale table of docs/physics.md.

use std::f64::consts::PI;

use pulloff::continuation::Settings;
use pulloff::models::bradley::BradleyModel;
use pulloff::models::dmt::DmtModel;
use pulloff::models::grobelny::GrobelnyModel;
use pulloff::models::jkr::JkrModel;
use pulloff::models::maugis_dugdale::MaugisDugdale;
use pulloff::models::meniscus::MeniscusModel;
use pulloff::models::path::trace;
use pulloff::models::{Conditions, Liquid, Model, PathRequest, Run, Sphere};

fn conditions(radius: f64, modulus: f64, nu: f64, gamma: f64, theta: f64, rh: f64) -> Conditions {
    Conditions {
        sphere: Sphere {
            radius,
            youngs_modulus: modulus,
            poisson_ratio: nu,
        },
        liquid: Liquid {
            surface_tension: gamma,
            contact_angle_deg: theta,
            ..Liquid::water()
        },
        temperature: 300.0,
        relative_humidity: rh,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The model's whole path from zero load, default settings.
fn go(model: &dyn Model, c: &Conditions) -> Run {
    let request = PathRequest {
        settings: Settings::default(),
        ..PathRequest::default()
    };
    model.path(c, &request).unwrap()
}

const CASES: [(f64, f64, f64, f64, f64); 5] = [
    (50e-9, 1e9, 0.3, 0.072, 0.0),
    (1e-6, 70e9, 0.25, 0.072, 40.0),
    (5e-3, 2e6, 0.49, 0.05, 10.0),
    (2e-9, 1e12, 0.1, 0.072, 70.0),
    (20e-6, 3e9, 0.35, 0.03, 0.0),
];

#[test]
fn jkr_pulloffs_match_the_closed_forms() {
    for (r, e, nu, gamma, theta) in CASES {
        let c = conditions(r, e, nu, gamma, theta, 0.4);
        let out = go(&JkrModel, &c);
        let w = 2.0 * gamma * theta.to_radians().cos();
        let e_star = e / (1.0 - nu * nu);
        let load = out.pulloffs.fixed_load.unwrap();
        let a_load = (9.0 * PI * w * r * r / (8.0 * e_star)).cbrt();
        assert!(
            rel(load.force, -1.5 * PI * w * r) < 1e-10,
            "{r} {e}: {}",
            load.force
        );
        assert!(rel(load.contact_radius, a_load) < 1e-10);
        assert!(rel(load.approach, -a_load * a_load / (3.0 * r)) < 1e-10);
        let grips = out.pulloffs.fixed_grips.unwrap();
        let a_grips = (PI * w * r * r / (8.0 * e_star)).cbrt();
        assert!(
            rel(grips.force, -5.0 / 6.0 * PI * w * r) < 1e-10,
            "{}",
            grips.force
        );
        assert!(rel(grips.contact_radius, a_grips) < 1e-10);
        assert!(rel(grips.approach, -3.0 * a_grips * a_grips / r) < 1e-10);
        // −(5/3)πRγ cos θ, not the paper's −(5/12)πRγ.
        let gc = gamma * theta.to_radians().cos();
        assert!(rel(grips.force, -5.0 / 3.0 * PI * r * gc) < 1e-10);
    }
}

#[test]
fn dmt_pulls_off_at_the_point_contact_under_both_controls() {
    for (r, e, nu, gamma, theta) in CASES {
        let c = conditions(r, e, nu, gamma, theta, 0.4);
        let out = go(&DmtModel, &c);
        let w = 2.0 * gamma * theta.to_radians().cos();
        let load = out.pulloffs.fixed_load.unwrap();
        assert!(rel(load.force, -2.0 * PI * w * r) < 1e-10);
        assert!(load.contact_radius.abs() < 1e-10 * out.derived.units.length);
        assert_eq!(out.pulloffs.fixed_grips.unwrap().force, load.force);
        // Zero load: K a³/R = 2πwR, δ = a²/R.
        let a = out.landmarks[0].state;
        let k = 4.0 / 3.0 * e / (1.0 - nu * nu);
        assert!(rel(k * a.contact_radius.powi(3) / r, 2.0 * PI * w * r) < 1e-10);
        assert!(rel(a.approach, a.contact_radius.powi(2) / r) < 1e-10);
        // The constant-force branch.
        for p in out.points.iter().filter(|p| p.chart == "bridge") {
            assert!(rel(p.state.force, -2.0 * PI * w * r) < 1e-12);
        }
        assert!(out.warnings.iter().any(|w| w.contains("infinite range")));
    }
}

#[test]
fn bradley_is_the_bridge_of_equation_10() {
    for (r, e, nu, gamma, theta) in CASES {
        let c = conditions(r, e, nu, gamma, theta, 0.7);
        let out = go(&BradleyModel::default(), &c);
        let d = &out.derived;
        let f_ad = 4.0 * PI * r * gamma * theta.to_radians().cos();
        let load = out.pulloffs.fixed_load.unwrap();
        assert!(rel(load.force, -f_ad) < 1e-10);
        assert_eq!(load.approach, 0.0);
        let grips = out.pulloffs.fixed_grips.unwrap();
        assert!(rel(grips.approach, -d.meniscus_height) < 1e-10);
        assert!(grips.force.abs() < 1e-10 * f_ad);
        for p in out.points.iter().filter(|p| p.chart == "bridge") {
            let exact = -f_ad * (1.0 + p.state.approach / d.meniscus_height);
            assert!((p.state.force - exact).abs() < 1e-10 * f_ad);
        }
    }
}

/// docs/physics.md's table of the fixed-load pull-off P_c of Maugis–Dugdale.
const MD_TABLE: [(f64, f64); 12] = [
    (0.01, -1.998),
    (0.1, -1.951),
    (0.2, -1.881),
    (0.3, -1.816),
    (0.5, -1.718),
    (0.7, -1.656),
    (1.0, -1.601),
    (1.5, -1.556),
    (2.0, -1.535),
    (3.0, -1.517),
    (5.0, -1.506),
    (10.0, -1.502),
];

/// An independent Maugis–Dugdale evaluation in Maugis' own variables: m = c/a by bisection of
/// the zone equation as printed, extremes by golden section.
mod m_form {
    fn zone(a: f64, lambda: f64) -> f64 {
        let eq = |m: f64| {
            let s = (m * m - 1.0).sqrt();
            let at = s.atan();
            lambda * a * a / 2.0 * (s + (m * m - 2.0) * at)
                + 4.0 * lambda * lambda * a / 3.0 * (s * at - m + 1.0)
                - 1.0
        };
        let (mut lo, mut hi) = (1.0, 2.0);
        while eq(hi) < 0.0 {
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if eq(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
    pub fn force(a: f64, lambda: f64) -> f64 {
        let m = zone(a, lambda);
        let s = (m * m - 1.0).sqrt();
        a.powi(3) - lambda * a * a * (s + m * m * s.atan())
    }
    pub fn approach(a: f64, lambda: f64) -> f64 {
        let s = (zone(a, lambda).powi(2) - 1.0).sqrt();
        a * a - 4.0 / 3.0 * lambda * a * s
    }
    pub fn minimum(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
        let r = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..200 {
            let (c, d) = (b - r * (b - a), a + r * (b - a));
            if f(c) < f(d) {
                b = d;
            } else {
                a = c;
            }
        }
        0.5 * (a + b)
    }
}

/// The table to its last digit (one entry, λ = 0.2, computes to −1.8805: the printed −1.881 is a
/// rounding of it one unit off), and to 1e-9 the independent m-form evaluation.
#[test]
fn maugis_dugdale_reproduces_the_table() {
    for (lambda, p_table) in MD_TABLE {
        let m = MaugisDugdale::new(lambda).unwrap();
        let t = trace(&m, &Settings::default(), 0.0).unwrap();
        let c = t.pulloffs.fixed_load.unwrap();
        let p = c.force;
        let tolerance = if lambda == 0.2 { 0.001 } else { 0.0005 };
        assert!(
            (p - p_table).abs() <= tolerance,
            "lambda {lambda}: {p} vs {p_table}"
        );
        let a_ref = m_form::minimum(|a| m_form::force(a, lambda), 1e-3, 3.0);
        let p_ref = m_form::force(a_ref, lambda);
        assert!(
            rel(p, p_ref) < 1e-9,
            "lambda {lambda}: {p} vs m-form {p_ref}"
        );
        assert!(
            rel(c.contact_radius, a_ref) < 1e-6,
            "{} vs {a_ref}",
            c.contact_radius
        );
    }
    // λ → ∞ is JKR: −1.5.
    let t = trace(&MaugisDugdale::new(1e4).unwrap(), &Settings::default(), 0.0).unwrap();
    assert!((t.pulloffs.fixed_load.unwrap().force + 1.5).abs() < 0.0005);
    let grips = t.pulloffs.fixed_grips.unwrap();
    assert!((grips.force + 5.0 / 6.0).abs() < 0.0005 && (grips.approach + 0.9086).abs() < 0.0005);
}

#[test]
fn maugis_dugdale_fixed_grips_exists_only_at_large_lambda() {
    let at = |lambda: f64| {
        trace(
            &MaugisDugdale::new(lambda).unwrap(),
            &Settings::default(),
            0.0,
        )
        .unwrap()
    };
    let one = at(1.0).pulloffs.fixed_grips.unwrap();
    assert!((one.force + 0.892).abs() <= 0.0005, "{}", one.force);
    assert!((one.approach + 0.992).abs() <= 0.0005, "{}", one.approach);
    // λ = 2 computes to −0.84017 (the printed −0.841 is one unit off in its last digit), which
    // the m-form evaluation confirms.
    let two = at(2.0).pulloffs.fixed_grips.unwrap();
    assert!((two.force + 0.841).abs() <= 0.001, "{}", two.force);
    for (lambda, g) in [(1.0, one), (2.0, two)] {
        let a_ref = m_form::minimum(|a| m_form::approach(a, lambda), 1e-3, 1.5);
        assert!(rel(g.approach, m_form::approach(a_ref, lambda)) < 1e-9);
        assert!(rel(g.force, m_form::force(a_ref, lambda)) < 1e-6);
    }
    for lambda in [0.01, 0.1, 0.5] {
        let t = at(lambda);
        assert!(t.pulloffs.fixed_grips.is_none(), "lambda {lambda}");
        assert!(t
            .warnings
            .iter()
            .any(|w| w.to_string().contains("no fixed-grips pull-off")));
        assert!(t.landmark("E").is_some(), "the branch reaches a = 0");
    }
}

#[test]
fn grobelny_is_the_capillary_force_at_zero_load() {
    for (r, e, nu, gamma, theta) in CASES {
        let c = conditions(r, e, nu, gamma, theta, 0.5);
        let g = go(&GrobelnyModel::default(), &c);
        let p = g.pulloffs.fixed_load.unwrap();
        // At zero load the Hertz force K a³/R balances the capillary force F_ad(a).
        let k = 4.0 / 3.0 * e / (1.0 - nu * nu);
        assert!(rel(-p.force, k * p.contact_radius.powi(3) / r) < 1e-10);
        // And it is the meniscus model's point A.
        let m = go(&MeniscusModel::default(), &c);
        assert!(rel(p.contact_radius, m.landmarks[0].state.contact_radius) < 1e-12);
        assert!(g.pulloffs.fixed_grips.is_none());
    }
}
