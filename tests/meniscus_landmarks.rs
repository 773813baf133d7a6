//! The meniscus model's landmarks against closed forms (D, H, the bridge (10)), an independent
//! Brent solve of dF/da = 0 (argmin), the small-λ asymptote, and the stable evaluation.

use std::f64::consts::PI;

#[path = "../src/cli/reference.rs"]
mod reference;

use pulloff::continuation::{Record, Settings};
use pulloff::models::meniscus::{Meniscus, MeniscusModel};
use pulloff::models::path::trace;
use pulloff::models::{Conditions, Liquid, Model, ModelError, PathRequest, Run, Sphere};

fn conditions(radius: f64, modulus: f64, theta: f64, rh: f64) -> Conditions {
    Conditions {
        sphere: Sphere {
            radius,
            youngs_modulus: modulus,
            poisson_ratio: 0.3,
        },
        liquid: Liquid {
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

fn path_settings() -> Settings {
    Settings::default()
}

/// The whole path of `model` at `c` from zero load.
fn run(model: &dyn Model, c: &Conditions, settings: &Settings) -> Result<Run, ModelError> {
    let request = PathRequest {
        settings: settings.clone(),
        ..PathRequest::default()
    };
    model.path(c, &request)
}

#[test]
fn point_contact_and_rupture_match_the_closed_forms() {
    for (r, e, theta, rh) in [
        (50e-9, 1e9, 0.0, 0.05),
        (50e-9, 1e9, 0.0, 0.5),
        (1e-6, 70e9, 30.0, 0.3),
        (10e-9, 3e6, 60.0, 0.9),
    ] {
        let c = conditions(r, e, theta, rh);
        let run = run(&MeniscusModel::default(), &c, &path_settings()).unwrap();
        let d = &run.derived;
        let f_ad = 4.0 * PI * r * 0.072 * theta.to_radians().cos();
        let point = |label: &str| {
            run.landmarks
                .iter()
                .find(|l| l.label == label)
                .unwrap()
                .state
        };
        let dd = point("D");
        assert!(
            rel(dd.force, -f_ad) < 1e-10,
            "D force {} vs {}",
            dd.force,
            -f_ad
        );
        assert!(dd.contact_radius.abs() < 1e-10 * d.units.length);
        assert!(dd.approach.abs() < 1e-10 * d.meniscus_height);
        let a1 = dd.meniscus_radius.unwrap();
        assert!(rel(a1 * a1, 2.0 * r * d.meniscus_height) < 1e-10, "a1 at D");
        let h = point("H");
        assert!(
            rel(h.approach, -d.meniscus_height) < 1e-10,
            "H at delta = -z*"
        );
        assert!(h.force.abs() < 1e-10 * f_ad, "F = 0 at H: {}", h.force);
        assert!(h.meniscus_radius.unwrap().abs() < 1e-8 * (r * d.meniscus_height).sqrt());
        let g = run.pulloffs.fixed_grips.unwrap();
        assert_eq!(g, h);
    }
}

#[test]
fn bridge_points_follow_equation_10() {
    let c = conditions(50e-9, 1e9, 20.0, 0.6);
    let run = run(&MeniscusModel::default(), &c, &path_settings()).unwrap();
    let d = &run.derived;
    let f_ad = 4.0 * PI * 50e-9 * d.effective_tension;
    let bridge: Vec<_> = run.points.iter().filter(|p| p.chart == "bridge").collect();
    assert!(bridge.len() >= 5, "{} bridge points", bridge.len());
    for p in bridge {
        let s = p.state;
        let exact = -f_ad * (1.0 + s.approach / d.meniscus_height);
        assert!(
            (s.force - exact).abs() < 1e-10 * f_ad,
            "{} vs {exact}",
            s.force
        );
        let a1 = s.meniscus_radius.unwrap();
        let a1_exact2 = 2.0 * 50e-9 * (s.approach + d.meniscus_height);
        assert!((a1 * a1 - a1_exact2).abs() < 1e-10 * 2.0 * 50e-9 * d.meniscus_height);
        assert_eq!(s.contact_radius, 0.0);
    }
}

#[test]
fn fold_matches_an_independent_brent_solve() {
    for lambda in [1e-3, 0.01, 0.1, 0.5, 1.0, 3.0, 10.0, 100.0, 1e3] {
        let m = Meniscus::with_lambda(lambda).unwrap();
        let t = trace(&m, &Settings::default(), 0.0).unwrap();
        let c = t.landmark("C").unwrap().state;
        let a0 = t.landmark("A").unwrap().state.contact_radius;
        let (a_ref, p_ref) = reference::meniscus_fold(&m, a0).unwrap();
        assert!(
            rel(c.contact_radius, a_ref) < 1e-10,
            "lambda {lambda}: a {} vs {a_ref}",
            c.contact_radius
        );
        assert!(
            rel(c.force, p_ref) < 1e-10,
            "lambda {lambda}: P {} vs {p_ref}",
            c.force
        );
        assert!(rel(c.approach, a_ref * a_ref) < 1e-10);
        assert!(c.force < -2.0, "|P_c| > 2 at lambda {lambda}");
    }
}

#[test]
fn soft_large_sphere_in_dry_air_locates_the_fold() {
    // λ = 1e4: the meniscus annulus is thin (t = u/A ≈ 0.01 at the fold).
    let m = Meniscus::with_lambda(1e4).unwrap();
    let t = trace(&m, &Settings::default(), 0.0).unwrap();
    let c = t.landmark("C").unwrap().state;
    let a0 = t.landmark("A").unwrap().state.contact_radius;
    let (a_ref, p_ref) = reference::meniscus_fold(&m, a0).unwrap();
    assert!(
        rel(c.contact_radius, a_ref) < 1e-9,
        "{} vs {a_ref}",
        c.contact_radius
    );
    assert!(rel(c.force, p_ref) < 1e-9);
    assert!(t.landmark("H").is_some() && t.landmark("D").is_some());
}

#[test]
fn small_lambda_fold_follows_the_dmt_asymptote() {
    // P_c ≈ −2 − (π³/54) λ³, with a relative correction of order λ.
    for lambda in [0.02, 0.01, 0.005, 0.002] {
        let m = Meniscus::with_lambda(lambda).unwrap();
        let t = trace(&m, &Settings::default(), 0.0).unwrap();
        let c = t.landmark("C").unwrap().state;
        let asymptote = -(PI.powi(3) / 54.0) * lambda.powi(3);
        let ratio = (c.force + 2.0) / asymptote;
        assert!(
            (ratio - 1.0).abs() < 2.0 * lambda,
            "lambda {lambda}: ratio {ratio}"
        );
        // The fold's contact radius tends to πλ/3.
        assert!(rel(c.contact_radius, PI * lambda / 3.0) < 2.0 * lambda);
    }
}

#[test]
fn strongly_compressed_dry_contact_keeps_its_digits() {
    // λ = 1e4 and A = 1.2e7: the meniscus annulus has t = u/A ≈ 1e-6.
    let lambda = 1e4;
    let a = 1.22e7;
    let m = Meniscus::with_lambda(lambda).unwrap();
    let (p, u) = m.contact_state(a).unwrap();
    let t = u / a;
    assert!(t > 5e-7 && t < 2e-6, "t = {t}");
    // High-precision reference from the series: (4/3) u³/A (1 − (2/5) t² + (9/35) t⁴) = 2/λ,
    // so u = u₀ (1 + (2/15) t² + O(t⁴)), u₀ = (3A/(2λ))^(1/3), to 1e-24 here.
    let u0 = (1.5 * a / lambda).cbrt();
    let tt = u0 / a;
    let u_ref = u0 * (1.0 + 2.0 / 15.0 * tt * tt);
    let adhesion = 0.5 * PI * lambda * u * u;
    let adhesion_ref = 0.5 * PI * lambda * u_ref * u_ref;
    assert!(
        rel(adhesion, adhesion_ref) < 1e-12,
        "{adhesion} vs {adhesion_ref}"
    );
    let p_ref = a * a * a - adhesion_ref;
    assert!(rel(p, p_ref) < 1e-12);
    // The closed form of H as written keeps only about four digits here.
    let naive_h = |t: f64| t - (1.0 - t * t) * t.atan();
    let exact_h = 4.0 / 3.0 * t.powi(3) * (1.0 - 0.4 * t * t);
    let naive_error = rel(naive_h(t), exact_h);
    assert!(
        naive_error > 1e-8 && naive_error < 1e-2,
        "naive error {naive_error:e}"
    );
    assert!(rel(pulloff::models::gap::h(t), exact_h) < 1e-14);
}

#[test]
fn reported_fold_at_5_percent_exceeds_the_point_contact_force() {
    let c = conditions(50e-9, 1e9, 0.0, 0.05);
    let run = run(&MeniscusModel::default(), &c, &path_settings()).unwrap();
    let f = run.pulloffs.fixed_load.unwrap();
    let f_point = 4.0 * PI * 50e-9 * 0.072;
    eprintln!(
        "meniscus fold at R = 50 nm, E = 1 GPa, nu = 0.3, RH = 5 %: F = {:.6e} N, a = {:.6e} m, \
         delta = {:.6e} m (4 pi R gamma = {:.6e} N, lambda = {:.6})",
        f.force, f.contact_radius, f.approach, f_point, run.derived.lambda
    );
    assert!(-f.force > f_point);
    // And it is the independent solve's fold, converted to SI.
    let m = Meniscus::with_lambda(run.derived.lambda).unwrap();
    let a0 = run.landmarks[0].state.contact_radius / run.derived.units.length;
    let (a_ref, p_ref) = reference::meniscus_fold(&m, a0).unwrap();
    assert!(rel(f.force, p_ref * run.derived.units.force) < 1e-10);
    assert!(rel(f.contact_radius, a_ref * run.derived.units.length) < 1e-10);
}

#[test]
fn force_is_continuous_at_d_with_the_two_one_sided_slopes() {
    for (rh, r) in [(0.3, 50e-9), (0.8, 200e-9)] {
        let c = conditions(r, 1e9, 0.0, rh);
        let d = c.derive().unwrap();
        let m = Meniscus::with_lambda(d.lambda).unwrap();
        let u = &d.units;
        let f_d = -4.0 * PI * r * 0.072;
        // Contact side: F(a) − F_D over δ = a²/R, from the model's own branch at small a.
        let a = 1e-5;
        let (p, _) = m.contact_state(a).unwrap();
        let slope_contact = (p * u.force - f_d) / (a * a * u.approach);
        let expected_contact = -PI * r * 0.072 / d.kelvin_radius;
        assert!(
            rel(slope_contact, expected_contact) < 1e-3,
            "{slope_contact} vs {expected_contact}"
        );
        // Bridge side from the traced path: its points beyond D lie on a line of slope −2πRγ/r_k.
        let t = trace(&m, &Settings::default(), 0.0).unwrap();
        let dd = t.landmark("D").unwrap().state;
        assert!(rel(dd.force * u.force, f_d) < 1e-12, "continuous at D");
        let after = t
            .points
            .iter()
            .find(|p| p.chart == "bridge" && p.state.approach < -1e-3)
            .unwrap();
        let slope_bridge =
            (after.state.force * u.force - f_d) / (after.state.approach * u.approach);
        assert!(
            rel(slope_bridge, 2.0 * expected_contact) < 1e-9,
            "{slope_bridge}"
        );
        // And the contact points just before D approach it along the contact slope.
        let before = t
            .points
            .iter()
            .rfind(|p| p.chart == "contact" && p.state.approach > 1e-6)
            .unwrap();
        let secant = (before.state.force * u.force - f_d) / (before.state.approach * u.approach);
        assert!(secant < 0.0 && secant > 2.0 * expected_contact, "{secant}");
    }
}

mod options {
    use super::*;
    use pulloff::models::meniscus::{FilmMode, Geometry, MeniscusWithFilm, MolecularFilm};

    #[test]
    fn exact_sphere_lowers_the_point_contact_force() {
        // docs/physics.md (41): at D, F = −4πRγ(1 − z*/2R) cos θ for the sphere.
        for (r, theta, rh) in [(50e-9, 0.0, 0.9), (20e-9, 30.0, 0.9)] {
            let c = conditions(r, 1e9, theta, rh);
            let model = MeniscusModel {
                geometry: Geometry::Sphere,
                film: None,
            };
            let out = run(&model, &c, &Settings::default()).unwrap();
            let d = &out.derived;
            let dd = out.landmarks.iter().find(|l| l.label == "D").unwrap().state;
            let exact = -4.0 * PI * r * d.effective_tension * (1.0 - d.meniscus_height / (2.0 * r));
            assert!(rel(dd.force, exact) < 1e-10, "{} vs {exact}", dd.force);
            let h = out.pulloffs.fixed_grips.unwrap();
            assert!(rel(h.approach, -d.meniscus_height) < 1e-10);
            // The sphere's bridge: a₁² = 2R(δ + z*) − (δ + z*)².
            for p in out.points.iter().filter(|p| p.chart == "bridge") {
                let g = p.state.approach + d.meniscus_height;
                let a1 = p.state.meniscus_radius.unwrap();
                assert!(
                    (a1 * a1 - (2.0 * r * g - g * g)).abs() < 1e-10 * 2.0 * r * d.meniscus_height
                );
            }
        }
    }

    #[test]
    fn exact_sphere_refuses_a_meniscus_taller_than_the_sphere() {
        let c = conditions(20e-9, 1e9, 0.0, 0.97);
        let model = MeniscusModel {
            geometry: Geometry::Sphere,
            film: None,
        };
        let err = run(&model, &c, &Settings::default()).unwrap_err();
        assert!(err.to_string().contains("z* ="), "{err}");
    }

    #[test]
    fn excluded_film_leaves_a_dry_core_on_the_bridge() {
        let h_m = 8.4e-10;
        let c = conditions(50e-9, 1e9, 0.0, 0.6);
        let model = MeniscusModel {
            geometry: Geometry::Paraboloid,
            film: Some(MolecularFilm {
                thickness: h_m,
                mode: FilmMode::Exclude,
            }),
        };
        let out = run(&model, &c, &Settings::default()).unwrap();
        let d = &out.derived;
        assert!(d.meniscus_height > h_m);
        // With the core (−h_m < δ < 0): F = −p* π 2R (z* − h_m) = −4πRγ (1 − h_m/z*).
        let plateau = -4.0 * PI * 50e-9 * 0.072 * (1.0 - h_m / d.meniscus_height);
        let core: Vec<_> = out
            .points
            .iter()
            .filter(|p| p.chart == "bridge with dry core")
            .collect();
        assert!(core.len() >= 2);
        for p in core {
            assert!(
                rel(p.state.force, plateau) < 1e-10,
                "{} vs {plateau}",
                p.state.force
            );
        }
        // Without it, (10) again, down to H at −z*.
        let f_ad = 4.0 * PI * 50e-9 * 0.072;
        for p in out.points.iter().filter(|p| p.chart == "bridge") {
            assert!(p.state.approach <= -h_m * (1.0 - 1e-9));
            let exact = -f_ad * (1.0 + p.state.approach / d.meniscus_height);
            assert!((p.state.force - exact).abs() < 1e-10 * f_ad);
        }
        assert!(
            rel(
                out.pulloffs.fixed_grips.unwrap().approach,
                -d.meniscus_height
            ) < 1e-10
        );
        assert!(out.pulloffs.fixed_load.unwrap().force <= plateau * (1.0 - 1e-12));
        // F grows with a all along the contact branch here: no fold, the pull-off is D itself
        // (dP/dΔ only touches zero at the point contact, which is no fold).
        assert!(
            out.landmarks.iter().all(|l| l.label != "C"),
            "{:?}",
            out.landmarks
        );
        let dd = out.landmarks.iter().find(|l| l.label == "D").unwrap().state;
        assert_eq!(out.pulloffs.fixed_load.unwrap(), dd);
    }

    #[test]
    fn excluded_film_profiles_use_their_own_equilibrium() {
        let c = conditions(50e-9, 1e9, 0.0, 0.5);
        let d = c.derive().unwrap();
        let film = MolecularFilm {
            thickness: 8.4e-10,
            mode: FilmMode::Exclude,
        };
        let with = MeniscusModel {
            geometry: Geometry::Paraboloid,
            film: Some(film),
        };
        let e = with.profile(&c, 0.0).unwrap();
        let m = MeniscusWithFilm::new(&d, Geometry::Paraboloid, film.thickness)
            .unwrap()
            .unwrap();
        let (p, _, _) = m.contact_state(e.contact_radius).unwrap();
        assert!(p.abs() < 1e-12, "zero load: {p}");
        let without = MeniscusModel::default().profile(&c, 0.0).unwrap();
        assert!(e.contact_radius < 0.8 * without.contact_radius);
    }

    #[test]
    fn no_meniscus_below_the_film_thickness() {
        let c = conditions(50e-9, 1e9, 0.0, 0.2);
        let film = MolecularFilm {
            thickness: 8.4e-10,
            mode: FilmMode::Exclude,
        };
        let model = MeniscusModel {
            geometry: Geometry::Paraboloid,
            film: Some(film),
        };
        let out = run(&model, &c, &Settings::default()).unwrap();
        assert!(out.pulloffs.fixed_load.is_none() && out.pulloffs.fixed_grips.is_none());
        assert!(out.warnings.iter().any(|w| w.contains("no meniscus forms")));
        // In validity mode the run goes on, flagged.
        let model = MeniscusModel {
            geometry: Geometry::Paraboloid,
            film: Some(MolecularFilm {
                mode: FilmMode::Validity,
                ..film
            }),
        };
        let out = run(&model, &c, &Settings::default()).unwrap();
        assert!(out.pulloffs.fixed_load.is_some());
        assert!(out
            .warnings
            .iter()
            .any(|w| w.contains("below the molecular film thickness")));
    }
}

/// A pull-off-only run finds C, D and H without tracing (Newton on the fold system from the
/// traced fold table); it must give the traced path's landmarks. The direct route, and the
/// traced fallback where it declines, as the meniscus model's pull-off run takes them.
#[test]
fn pulloff_only_runs_agree_with_traced_paths() {
    let mut direct_used = 0;
    for k in 0..=24 {
        let lambda = 10f64.powf(-6.0 + 0.5 * k as f64);
        let m = Meniscus::with_lambda(lambda).unwrap();
        let path = trace(&m, &Settings::default(), 0.0).unwrap();
        let quiet = Settings {
            record: Record::EventsOnly,
            ..Settings::default()
        };
        let quick = match m.direct_landmarks(&quiet, 0.0) {
            Some(t) => t,
            None => trace(&m, &quiet, 0.0).unwrap(),
        };
        if quick.stats.accepted_steps == 0 {
            direct_used += 1;
        } else {
            eprintln!("lambda {lambda:e}: traced");
        }
        for label in ["A", "C", "D", "H"] {
            let (p, q) = (
                path.landmark(label).unwrap().state,
                quick.landmark(label).unwrap().state,
            );
            let scale = |v: f64, s: f64| v.abs().max(s);
            assert!(
                (p.force - q.force).abs() <= 1e-10 * scale(p.force, 1.0),
                "lambda {lambda} {label} force {} vs {}",
                p.force,
                q.force
            );
            let a_scale = path.landmark("C").unwrap().state.contact_radius;
            assert!(
                (p.contact_radius - q.contact_radius).abs()
                    <= 1e-10 * scale(p.contact_radius, a_scale),
                "lambda {lambda} {label} a"
            );
            assert!(
                (p.approach - q.approach).abs() <= 1e-10 * scale(p.approach, a_scale * a_scale),
                "lambda {lambda} {label} delta"
            );
        }
        assert_eq!(
            path.pulloffs.fixed_load,
            path.landmark("C").map(|l| l.state)
        );
        assert_eq!(
            quick.pulloffs.fixed_load,
            quick.landmark("C").map(|l| l.state)
        );
    }
    assert!(
        direct_used >= 20,
        "the direct solve served {direct_used} of 25"
    );
}
