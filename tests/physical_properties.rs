//! Property tests on random physical inputs: the meniscus model's landmarks come in path order
//! A, C, D, H; |F†| ≥ 4πRγ cos θ; H sits at δ = −z*; nothing is NaN.

use proptest::prelude::*;
use pulloff::continuation::Settings;
use pulloff::models::meniscus::{Geometry, Meniscus, MeniscusModel};
use pulloff::models::path::trace;
use pulloff::models::{Conditions, Liquid, Model, PathRequest, Sphere};

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

fn conditions() -> impl Strategy<Value = Conditions> {
    (
        log_uniform(1e-4, 0.999),
        log_uniform(1e6, 1e12),
        log_uniform(1e-9, 1e-3),
        0.0..85.0f64,
        -0.9..0.5f64,
        log_uniform(0.02, 0.08),
        log_uniform(250.0, 400.0),
    )
        .prop_map(|(rh, e, r, theta, nu, gamma, t)| Conditions {
            sphere: Sphere {
                radius: r,
                youngs_modulus: e,
                poisson_ratio: nu,
            },
            liquid: Liquid {
                surface_tension: gamma,
                contact_angle_deg: theta,
                ..Liquid::water()
            },
            temperature: t,
            relative_humidity: rh,
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1024))]
    #[test]
    fn landmarks_are_ordered_and_bounded(c in conditions()) {
        let d = c.derive().unwrap();
        let m = Meniscus::new(&d, Geometry::Paraboloid).unwrap();
        let t = trace(&m, &Settings::default(), 0.0).unwrap();
        let labels: Vec<&str> = t.landmarks.iter().map(|l| l.label).collect();
        prop_assert_eq!(labels, vec!["A", "C", "D", "H"]);
        for w in t.landmarks.windows(2) {
            prop_assert!(w[0].arclength <= w[1].arclength, "{:?}", t.landmarks);
        }
        let c_state = t.pulloffs.fixed_load.unwrap();
        // In Maugis units 4πRγ cos θ is P = 2; allow rounding where (π³/54)λ³ is below it.
        prop_assert!(-c_state.force >= 2.0 * (1.0 - 4.0 * f64::EPSILON), "P_C = {}", c_state.force);
        let h = t.pulloffs.fixed_grips.unwrap();
        let zbar = d.meniscus_height_maugis();
        prop_assert!((h.approach + zbar).abs() <= 1e-10 * zbar, "{} vs {}", h.approach, -zbar);
        for s in t.points.iter().map(|p| p.state).chain(t.landmarks.iter().map(|l| l.state)) {
            let values = [s.force, s.contact_radius, s.approach, s.meniscus_radius.unwrap_or(0.0)];
            prop_assert!(values.iter().all(|v| v.is_finite()), "{:?}", s);
        }
        // The SI run says the same, with no NaN either.
        let request = PathRequest {
        settings: Settings::default(),
        ..PathRequest::default()
    };
        let si = MeniscusModel::default().path(&c, &request).unwrap();
        let f = si.pulloffs.fixed_load.unwrap().force;
        prop_assert!(f.is_finite() && -f >= d.point_contact_force() * (1.0 - 4.0 * f64::EPSILON));
    }
}
