//! Hard cases: the meniscus model over the physical extremes (RH 1e-4 to 0.999, E 1 MPa to
//! 1 TPa, R 1 nm to 1 mm, θ 0 to 85°, with and without the molecular film), and the paths that
//! touch a cusp or a near-vertical tangent. Every case must give a correct answer, checked
//! against an arbitrary-precision fold solve (tests/common/mp_reference.rs), or say plainly that
//! the model does not apply.

// `!(x <= tol)` rejects NaN with the out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::f64::consts::PI;

#[path = "common/mp_reference.rs"]
mod mp_reference;
#[path = "../src/cli/reference.rs"]
mod reference;

use nalgebra::SVector;
use pulloff::continuation::{continuation, Chart, Settings};
use pulloff::models::maugis_dugdale::MaugisDugdale;
use pulloff::models::meniscus::{
    FilmMode, Geometry, Meniscus, MeniscusModel, MeniscusWithFilm, MolecularFilm,
};
use pulloff::models::path::trace;
use pulloff::models::{Conditions, Liquid, Model, PathModel, PathRequest, Sphere};

/// The 192-bit meniscus fold C = (A, u, P) at λ from a guess of A (dashu-float).
fn reference_fold(lambda: f64, a_guess: f64) -> Option<(f64, f64, f64)> {
    mp_reference::meniscus_fold(lambda, a_guess)
}

fn request(settings: &Settings) -> PathRequest {
    PathRequest {
        settings: settings.clone(),
        ..PathRequest::default()
    }
}

const RH: [f64; 6] = [1e-4, 0.01, 0.3, 0.7, 0.99, 0.999];
const MODULUS: [f64; 3] = [1e6, 1e9, 1e12];
const RADIUS: [f64; 3] = [1e-9, 1e-6, 1e-3];
const ANGLE: [f64; 3] = [0.0, 45.0, 85.0];
const FILM: f64 = 8.4e-10;

fn conditions(rh: f64, e: f64, r: f64, theta: f64) -> Conditions {
    Conditions {
        sphere: Sphere {
            radius: r,
            youngs_modulus: e,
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

/// Every stored point of a traced branch on its curve to the Newton tolerance.
fn points_on_curve<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    settings: &Settings,
) -> Result<usize, String> {
    let start = model.start(0.0).map_err(|e| e.to_string())?;
    let b = continuation(model, &start, settings).map_err(|e| e.to_string())?;
    for p in &b.points {
        let g = model.residual(p.chart, &p.x).amax();
        if !(g <= settings.newton_tolerance) {
            return Err(format!(
                "|G| = {g:e} at {:?} on chart {}",
                p.x.as_slice(),
                p.chart.name()
            ));
        }
    }
    Ok(b.points.len())
}

fn case(rh: f64, e: f64, r: f64, theta: f64, film: Option<FilmMode>) -> Result<(), String> {
    let c = conditions(rh, e, r, theta);
    let d = c.derive().map_err(|e| e.to_string())?;
    let model = MeniscusModel {
        geometry: Geometry::Paraboloid,
        film: film.map(|mode| MolecularFilm {
            thickness: FILM,
            mode,
        }),
    };
    let settings = Settings::default();
    let out = model
        .path(&c, &request(&settings))
        .map_err(|e| format!("run failed: {e}"))?;
    let excluded_without_meniscus = film == Some(FilmMode::Exclude) && d.meniscus_height <= FILM;
    if excluded_without_meniscus {
        // The model does not apply, and says so.
        if out.pulloffs.fixed_load.is_some()
            || !out.warnings.iter().any(|w| w.contains("no meniscus"))
        {
            return Err("no meniscus: expected no pull-off and a warning".into());
        }
        return Ok(());
    }
    let count = |l: &str| out.landmarks.iter().filter(|x| x.label == l).count();
    let expect_c = film != Some(FilmMode::Exclude);
    for (label, n) in [("A", 1), ("D", 1), ("H", 1), ("C", usize::from(expect_c))] {
        if count(label) != n && !(label == "C" && !expect_c && count(label) <= 1) {
            return Err(format!("landmark {label} found {} times", count(label)));
        }
    }
    let point = |l: &str| out.landmarks.iter().find(|x| x.label == l).map(|x| x.state);
    let (dd, h) = (point("D").unwrap(), point("H").unwrap());
    // Nothing NaN or infinite anywhere.
    let finite = out
        .points
        .iter()
        .map(|p| p.state)
        .chain(out.landmarks.iter().map(|l| l.state))
        .all(|s| {
            [
                s.force,
                s.contact_radius,
                s.approach,
                s.meniscus_radius.unwrap_or(0.0),
            ]
            .iter()
            .all(|v| v.is_finite())
        });
    if !finite {
        return Err("a non-finite value".into());
    }
    // H: the bridge ruptures at δ = −z*, F = 0.
    if rel(h.approach, -d.meniscus_height) > 1e-10
        || h.force.abs() > 1e-10 * d.point_contact_force()
    {
        return Err(format!("H at delta = {:e}, F = {:e}", h.approach, h.force));
    }
    // D: the point contact; in the default model at F = −4πRγ cos θ.
    if film != Some(FilmMode::Exclude) && rel(dd.force, -d.point_contact_force()) > 1e-10 {
        return Err(format!("D at F = {:e}", dd.force));
    }
    // F continuous at D: the contact branch's force tends to D's as a → 0 (with the film's dry
    // core the contact side can be very steep near D, so the limit is taken on the branch
    // itself), and in the default model the stored neighbours of D lie within the steeper
    // one-sided slope, 2πR p*, of it.
    let p_d = dd.force / d.units.force;
    let a_small = 1e-7 * point("A").unwrap().contact_radius / d.units.length;
    let p_near = match film {
        Some(FilmMode::Exclude) => MeniscusWithFilm::new(&d, Geometry::Paraboloid, FILM)
            .map_err(|e| e.to_string())?
            .ok_or("no model")?
            .contact_state(a_small)
            .map(|s| s.0),
        _ => Meniscus::new(&d, Geometry::Paraboloid)
            .map_err(|e| e.to_string())?
            .contact_state(a_small)
            .map(|s| s.0),
    }
    .ok_or("no contact state near D")?;
    if (p_near - p_d).abs() > 1e-6 * p_d.abs() {
        return Err(format!(
            "F not continuous at D: {p_near} vs {p_d} (Maugis units)"
        ));
    }
    if film != Some(FilmMode::Exclude) {
        let slope = 2.0 * PI * r * d.laplace_pressure;
        let i = out
            .points
            .iter()
            .position(|p| {
                p.chart == "contact" && p.state.contact_radius.abs() < 1e-9 * d.units.length
            })
            .ok_or("D is not among the stored points")?;
        for j in [i.saturating_sub(1), (i + 2).min(out.points.len() - 1)] {
            let q = out.points[j].state;
            let jump = (q.force - dd.force).abs();
            if jump > 1.5 * slope * q.approach.abs() + 1e-12 * d.point_contact_force() {
                return Err(format!("F jumps by {jump:e} next to D"));
            }
        }
    }
    // The fixed-load pull-off against the double-double fold solve (the default model only).
    if film != Some(FilmMode::Exclude) {
        let cc = point("C").unwrap();
        let u = &d.units;
        let (a, _, p) = reference_fold(d.lambda, cc.contact_radius / u.length)
            .ok_or("double-double fold failed")?;
        let (a_si, p_si) = (a * u.length, p * u.force);
        if rel(cc.contact_radius, a_si) > 1e-8
            || rel(cc.force, p_si) > 1e-8
            || rel(cc.approach, a_si * a_si / r) > 1e-8
        {
            return Err(format!(
                "C (a = {:e}, F = {:e}) vs double-double (a = {a_si:e}, F = {p_si:e}); lambda = {:e}",
                cc.contact_radius, cc.force, d.lambda
            ));
        }
        // |F_C| > 4πRγ cos θ; at λ ~ 1e-6 the excess (π³/54)λ³ is below f64's resolution of F,
        // so the test allows rounding.
        if !(-cc.force >= d.point_contact_force() * (1.0 - 4.0 * f64::EPSILON)) {
            return Err("|F_C| < 4 pi R gamma cos theta".into());
        }
    }
    // Validity flags where Hertz or the meniscus stop applying.
    for l in &out.landmarks {
        let a_over_r = l.state.contact_radius / r;
        if a_over_r > 0.1
            && !out
                .warnings
                .iter()
                .any(|w| w.contains("a/R") && w.contains(l.label))
        {
            return Err(format!(
                "no Hertz warning at {} (a/R = {a_over_r})",
                l.label
            ));
        }
        let a1_over_r = l.state.meniscus_radius.unwrap_or(0.0) / r;
        if a1_over_r > 0.5
            && !out
                .warnings
                .iter()
                .any(|w| w.contains("a1/R") && w.contains(l.label))
        {
            return Err(format!(
                "no meniscus warning at {} (a1/R = {a1_over_r})",
                l.label
            ));
        }
    }
    if film.is_some()
        && d.meniscus_height < FILM
        && !out.warnings.iter().any(|w| w.contains("film"))
    {
        return Err("no film warning below the threshold".into());
    }
    // Every stored point on the curve.
    match film {
        Some(FilmMode::Exclude) => {
            let m = MeniscusWithFilm::new(&d, Geometry::Paraboloid, FILM)
                .map_err(|e| e.to_string())?
                .ok_or("no model")?;
            points_on_curve(&m, &settings)?;
        }
        _ => {
            let m = Meniscus::new(&d, Geometry::Paraboloid).map_err(|e| e.to_string())?;
            points_on_curve(&m, &settings)?;
        }
    }
    Ok(())
}

#[test]
fn the_meniscus_model_holds_over_the_physical_extremes() {
    let mut failures = Vec::new();
    let mut cases = 0;
    let mut lambdas = (f64::INFINITY, 0.0f64);
    for &rh in &RH {
        for &e in &MODULUS {
            for &r in &RADIUS {
                for &theta in &ANGLE {
                    for film in [None, Some(FilmMode::Validity), Some(FilmMode::Exclude)] {
                        cases += 1;
                        let l = conditions(rh, e, r, theta).derive().unwrap().lambda;
                        lambdas = (lambdas.0.min(l), lambdas.1.max(l));
                        if let Err(why) = case(rh, e, r, theta, film) {
                            failures.push(format!(
                                "RH {rh}, E {e:e}, R {r:e}, theta {theta}, film {film:?} (lambda {l:.3e}): {why}"
                            ));
                        }
                    }
                }
            }
        }
    }
    eprintln!(
        "{cases} cases, lambda from {:.2e} to {:.2e}",
        lambdas.0, lambdas.1
    );
    assert!(
        failures.is_empty(),
        "{} of {cases} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Pull-off-only runs over the same grid agree with the traced paths.
#[test]
fn pulloff_only_runs_hold_over_the_extremes_too() {
    let mut failures = Vec::new();
    for &rh in &RH {
        for &e in &MODULUS {
            for &r in &RADIUS {
                let c = conditions(rh, e, r, 30.0);
                let model = MeniscusModel::default();
                let path = model.path(&c, &request(&Settings::default()));
                let quick = model.pulloff(&c, &request(&Settings::default()));
                match (path, quick) {
                    (Ok(p), Ok(q)) => {
                        let (a, b) = (
                            p.pulloffs.fixed_load.unwrap(),
                            q.pulloffs.fixed_load.unwrap(),
                        );
                        if rel(a.force, b.force) > 1e-10
                            || rel(a.contact_radius, b.contact_radius) > 1e-9
                        {
                            failures.push(format!("RH {rh} E {e:e} R {r:e}: {a:?} vs {b:?}"));
                        }
                    }
                    (p, q) => failures.push(format!(
                        "RH {rh} E {e:e} R {r:e}: {:?} / {:?}",
                        p.err(),
                        q.err()
                    )),
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Maugis–Dugdale's fixed-grips fold runs into a = 0 at λ* ≈ 0.937947: just above it the fold
/// sits at a tiny contact radius with a near-vertical tangent of δ(a); just below it is gone.
#[test]
fn maugis_dugdale_near_the_end_of_its_fixed_grips_fold() {
    let lambda_star = 0.937_947_457;
    for (factor, exists) in [
        (1.2, true),
        (1.01, true),
        (1.0001, true),
        (0.9999, false),
        (0.99, false),
    ] {
        let lambda = lambda_star * factor;
        let t = trace(
            &MaugisDugdale::new(lambda).unwrap(),
            &Settings::default(),
            0.0,
        )
        .unwrap();
        assert_eq!(t.pulloffs.fixed_grips.is_some(), exists, "lambda {lambda}");
        assert!(t.landmark("C").is_some() && t.landmark("E").is_some());
        if let Some(g) = t.pulloffs.fixed_grips {
            assert!(g.contact_radius > 0.0, "lambda {lambda}: {g:?}");
        }
    }
}

/// Where C and D nearly coincide (λ → 0, A_c ≈ πλ/3) the path turns within a tiny arc before
/// the corner: C must still be found, once, and to full relative precision.
#[test]
fn fold_next_to_the_corner_at_tiny_lambda() {
    for lambda in [1e-4, 1e-6, 1e-8] {
        let m = Meniscus::with_lambda(lambda).unwrap();
        let t = trace(&m, &Settings::default(), 0.0).unwrap();
        let c: Vec<_> = t.landmarks.iter().filter(|l| l.label == "C").collect();
        assert_eq!(c.len(), 1, "lambda {lambda}");
        let (a, _, p) = reference_fold(lambda, c[0].state.contact_radius).unwrap();
        assert!(
            rel(c[0].state.contact_radius, a) < 1e-8,
            "lambda {lambda}: {} vs {a}",
            c[0].state.contact_radius
        );
        assert!(rel(c[0].state.force, p) < 1e-14);
        assert!(rel(a, PI * lambda / 3.0) < 2.0 * lambda);
    }
}

#[test]
fn jkr_path_ends_vertically_at_a_zero() {
    // δ(a) = a² − (2/3)√(6a) has an infinite slope at a = 0; the √a coordinate keeps it smooth.
    let t = trace(&pulloff::models::jkr::Jkr, &Settings::default(), 0.0).unwrap();
    let o = t.landmark("O").unwrap().state;
    assert!(o.contact_radius.abs() < 1e-20 && o.force.abs() < 1e-10 && o.approach.abs() < 1e-8);
    let _ = SVector::<f64, 1>::zeros();
}

/// Found by the property test: a dry, soft case (λ = 29) whose corrector, one step before D,
/// jumped back onto the stable branch far up the path (the same hyperplane cuts the curve
/// there too) and retraced it to max_steps. The engine now rejects a corrector that lands far
/// from its predictor.
#[test]
fn no_jump_back_onto_the_stable_branch_before_d() {
    let c = Conditions {
        sphere: Sphere {
            radius: 5.61927676504741e-5,
            youngs_modulus: 8666074639.784977,
            poisson_ratio: 0.042574851649775154,
        },
        liquid: Liquid {
            surface_tension: 0.07417118708758244,
            molecular_volume: 3e-29,
            contact_angle_deg: 32.22688309504828,
        },
        temperature: 380.30999007250944,
        relative_humidity: 0.0002709276720591682,
    };
    let d = c.derive().unwrap();
    let t = trace(
        &Meniscus::new(&d, Geometry::Paraboloid).unwrap(),
        &Settings::default(),
        0.0,
    )
    .unwrap();
    let labels: Vec<_> = t.landmarks.iter().map(|l| l.label).collect();
    assert_eq!(labels, ["A", "C", "D", "H"]);
    assert!(t.stats.accepted_steps < 200, "{:?}", t.stats);
    // Along the path the contact radius only shrinks.
    for w in t.points.windows(2) {
        assert!(w[1].state.contact_radius <= w[0].state.contact_radius + 1e-12);
    }
}
