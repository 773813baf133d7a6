//! DMT, Bradley (both geometries) and the rigid Lennard-Jones sphere: their pull-off runs take
//! the closed forms (docs/physics.md (45)–(46), "Bradley") without tracing a path. Checked
//! against the formulas written out here in SI, and against the traced path's landmarks.

use std::f64::consts::PI;

use pulloff::models::bradley::BradleyModel;
use pulloff::models::dmt::DmtModel;
use pulloff::models::lennard_jones::LennardJonesModel;
use pulloff::models::meniscus::Geometry;
use pulloff::models::path::Method;
use pulloff::models::{Conditions, Liquid, Model, PathRequest, Run, SiState, Sphere};

fn conditions(radius: f64, theta: f64, rh: f64) -> Conditions {
    Conditions {
        sphere: Sphere {
            radius,
            youngs_modulus: 1e9,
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

/// Radii, contact angles and humidities from dry to humid.
fn cases() -> Vec<Conditions> {
    let mut v = Vec::new();
    for radius in [1e-8, 5e-8, 1e-6] {
        for theta in [0.0, 30.0, 70.0] {
            for rh in [0.01, 0.05, 0.3, 0.7, 0.95] {
                v.push(conditions(radius, theta, rh));
            }
        }
    }
    v
}

/// |x − y| in units of the spacing of doubles at the larger (0 when both are 0).
fn ulps(x: f64, y: f64) -> f64 {
    let scale = x.abs().max(y.abs());
    if scale == 0.0 {
        0.0
    } else {
        (x - y).abs() / (scale * f64::EPSILON)
    }
}

/// The largest difference of two states in ulps, each coordinate on its own scale but for
/// coordinates that are zero to rounding (below `floor`, in m or N, compared as absolute).
fn state_ulps(a: &SiState, b: &SiState) -> f64 {
    let m = |s: &SiState| s.meniscus_radius.unwrap_or(0.0);
    [
        ulps(a.force, b.force),
        ulps(a.contact_radius, b.contact_radius),
        ulps(a.approach, b.approach),
        ulps(m(a), m(b)),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

/// A pull-off run against the path run at the same conditions: the same landmarks (labels,
/// descriptions, roles; states within `tolerance` ulps), pull-offs and warnings; the pull-off run
/// direct, the path traced; and with a spring the pull-off run traces (the jump needs the path).
fn matches_the_path(model: &dyn Model, c: &Conditions, tolerance: f64) -> (Run, f64) {
    let request = PathRequest::default();
    let direct = model.pulloff(c, &request).unwrap();
    let path = model.path(c, &request).unwrap();
    assert_eq!(direct.method, Method::Direct);
    assert_eq!(direct.warnings, path.warnings);
    assert_eq!(direct.landmarks.len(), path.landmarks.len());
    let mut worst = 0.0f64;
    for (a, b) in direct.landmarks.iter().zip(&path.landmarks) {
        assert_eq!(
            (a.label, a.description, a.roles),
            (b.label, b.description, b.roles)
        );
        let d = state_ulps(&a.state, &b.state);
        assert!(
            d <= tolerance,
            "{} {}: {d} ulps\n{:?}\n{:?}",
            model.tag(),
            a.label,
            a.state,
            b.state
        );
        worst = worst.max(d);
    }
    let spring = PathRequest {
        springs: vec![10.0],
        ..PathRequest::default()
    };
    let with_spring = model.pulloff(c, &spring).unwrap();
    assert_eq!(with_spring.method, Method::Traced);
    assert_eq!(with_spring.springs.len(), 1);
    (direct, worst)
}

/// DMT: −2πwR = −4πRγ cos θ at a = 0, δ = 0 under either control, to 2 ulps of the formula;
/// the landmarks (A on the Hertz branch, D) those of the traced path to 1 ulp (its A is the
/// engine's corrected start: Δ = A² one rounding away).
#[test]
fn dmt_pulloff_is_its_closed_form() {
    let (mut formula, mut traced) = (0.0f64, 0.0f64);
    for c in cases() {
        let (run, d) = matches_the_path(&DmtModel, &c, 1.0);
        traced = traced.max(d);
        let f = -4.0
            * PI
            * c.sphere.radius
            * c.liquid.surface_tension
            * c.liquid.contact_angle_deg.to_radians().cos();
        for s in [run.pulloffs.fixed_load, run.pulloffs.fixed_grips] {
            let s = s.unwrap();
            formula = formula.max(ulps(s.force, f));
            assert_eq!((s.contact_radius, s.approach), (0.0, 0.0));
        }
    }
    println!("DMT: {formula} ulps from -4 pi R gamma cos(theta), {traced} from the path");
    assert!(formula <= 2.0, "{formula}");
}

/// Bradley: D at −4πRγ cos θ (paraboloid) or −4πRγ cos θ (1 − z*/2R) (the exact sphere,
/// docs/physics.md "Options of the meniscus model"), δ = 0; H at F = 0, a₁ = 0, δ = −z* =
/// −2 r_K cos θ. The formulas to a few ulps; the traced path's D is one rounding away (the
/// crossing of F located on the contact chart), its H the same but for a₁ = 0 to rounding.
#[test]
fn bradley_pulloffs_are_their_closed_forms() {
    for geometry in [Geometry::Paraboloid, Geometry::Sphere] {
        let (mut d_worst, mut h_worst) = (0.0f64, 0.0f64);
        let model = BradleyModel { geometry };
        for c in cases() {
            let derived = c.derive().unwrap();
            let cos = c.liquid.contact_angle_deg.to_radians().cos();
            let z = 2.0 * derived.kelvin_radius * cos;
            let request = PathRequest::default();
            let path = match model.path(&c, &request) {
                Ok(path) => path,
                Err(e) => {
                    // The exact sphere's meniscus past its equator (R = 10 nm, humid): both
                    // routes refuse it alike.
                    assert_eq!(geometry, Geometry::Sphere);
                    let direct = model.pulloff(&c, &request).unwrap_err();
                    assert_eq!(direct.to_string(), e.to_string());
                    continue;
                }
            };
            let run = model.pulloff(&c, &request).unwrap();
            assert_eq!(run.method, Method::Direct);
            assert_eq!(run.warnings, path.warnings);
            let mut f_d = -4.0 * PI * c.sphere.radius * c.liquid.surface_tension * cos;
            if geometry == Geometry::Sphere {
                f_d *= 1.0 - z / (2.0 * c.sphere.radius);
            }
            let d = run.pulloffs.fixed_load.unwrap();
            d_worst = d_worst.max(ulps(d.force, f_d));
            assert_eq!((d.contact_radius, d.approach), (0.0, 0.0));
            let h = run.pulloffs.fixed_grips.unwrap();
            assert_eq!(
                (h.force, h.contact_radius, h.meniscus_radius),
                (0.0, 0.0, Some(0.0))
            );
            h_worst = h_worst.max(ulps(h.approach, -z));
            for (a, b) in run.landmarks.iter().zip(&path.landmarks) {
                assert_eq!(a.label, b.label);
                let mut traced = b.state;
                if a.label == "H" {
                    // The traced fold of Δ at u = 0 to rounding (a₁ of 1e-113 m and such, its
                    // force −πp*a₁²).
                    assert!(traced.meniscus_radius.unwrap().abs() < 1e-100);
                    assert!(traced.force.abs() < 1e-150, "{traced:?}");
                    traced.meniscus_radius = Some(0.0);
                    traced.force = 0.0;
                }
                let u = state_ulps(&a.state, &traced);
                assert!(u <= 1.0, "{geometry:?} {}: {u} ulps", a.label);
            }
            let spring = PathRequest {
                springs: vec![10.0],
                ..PathRequest::default()
            };
            assert_eq!(model.pulloff(&c, &spring).unwrap().method, Method::Traced);
        }
        println!("Bradley {geometry:?}: D {d_worst} ulps, H {h_worst} ulps from the formulas");
        // The exact sphere's D is the model's own Newton solve of h(u²) = z̄* in Maugis units
        // (meniscus/params.rs, bridge_width), which carries a relative 4e-14 at the humid
        // R = 10 nm cases, where z*/2R is large.
        let d_tolerance = if geometry == Geometry::Sphere {
            256.0
        } else {
            4.0
        };
        assert!(
            d_worst <= d_tolerance && h_worst <= 4.0,
            "{geometry:?}: D {d_worst}, H {h_worst}"
        );
    }
}

/// The rigid Lennard-Jones sphere: C at −2πwR = −4πRγ cos θ with δ = 0 (h = z₀), to 2 ulps of
/// the formula, and its landmarks those of the traced path to an ulp.
#[test]
fn lennard_jones_pulloff_is_its_closed_form() {
    let model = LennardJonesModel {
        equilibrium_separation: 3e-10,
    };
    let mut formula = 0.0f64;
    for c in cases() {
        let (run, _) = matches_the_path(&model, &c, 1.0);
        let f = -4.0
            * PI
            * c.sphere.radius
            * c.liquid.surface_tension
            * c.liquid.contact_angle_deg.to_radians().cos();
        let s = run.pulloffs.fixed_load.unwrap();
        formula = formula.max(ulps(s.force, f));
        assert_eq!(s.approach, 0.0);
        assert!(run.pulloffs.fixed_grips.is_none());
    }
    println!("Lennard-Jones: {formula} ulps from -4 pi R gamma cos(theta)");
    assert!(formula <= 2.0, "{formula}");
}
