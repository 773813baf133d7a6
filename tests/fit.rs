//! Fitting models to measured pull-offs (docs/physics.md (73)–(83)): the implicit derivatives
//! against differences and against the closed form (81), recovery of the parameters from
//! noise-free data computed by an independent Brent solve, the coverage of the standard errors
//! over many noisy data sets, warnings for parameters the data cannot separate, bounds, and the
//! information criteria picking the model that made the data.

use std::f64::consts::PI;
use std::sync::Arc;

#[path = "../src/cli/reference.rs"]
mod reference;

use pulloff::continuation::Settings;
use pulloff::models::dmt::DmtModel;
use pulloff::models::fit::{
    fit, gradient, predict, Bounds, DataPoint, FitParameter, FitSpec, Noise, Observable,
    SpringQuantity,
};
use pulloff::models::jkr::JkrModel;
use pulloff::models::meniscus::{Meniscus, MeniscusModel};
use pulloff::models::{Conditions, Liquid, ModelRef, Sweep};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// R = 50 nm, E = 1 GPa, ν = 0.3, water at 300 K, θ = 20°.
fn base() -> Conditions {
    Conditions {
        liquid: Liquid {
            contact_angle_deg: 20.0,
            ..Liquid::water()
        },
        ..Conditions::paper_sphere(0.5)
    }
}

fn meniscus() -> ModelRef {
    Arc::new(MeniscusModel::default())
}

const HUMIDITIES: [f64; 9] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9];

// ---- An independent reference: λ and the units written out from the symbol table of
// docs/physics.md, and the fold C by a plain Brent solve of dP/dA = 0 (src/cli/reference.rs).

/// (λ, πwR, ℓ) at `rh` for radius `r`, modulus `e`, angle `theta` (degrees), tension `gamma`.
fn groups(rh: f64, r: f64, e: f64, theta: f64, gamma: f64) -> (f64, f64, f64) {
    reference::meniscus_groups(rh, r, e, theta, gamma)
}

/// The fixed-load pull-off force (N) by the reference.
fn reference_force(rh: f64, r: f64, theta: f64) -> f64 {
    reference::meniscus_fixed_load_force(rh, r, theta).unwrap()
}

fn data(values: &[(f64, f64)], sigma: Option<f64>) -> Vec<DataPoint> {
    values
        .iter()
        .map(|&(rh, value)| DataPoint {
            sweep: Sweep::RelativeHumidity,
            at: rh,
            value,
            sigma: sigma.map(|s| s * value.abs()),
        })
        .collect()
}

fn bounds(initial: f64, min: f64, max: f64) -> Bounds {
    Bounds { initial, min, max }
}

#[test]
fn implicit_derivatives_match_differences_and_the_closed_form() {
    let model = meniscus();
    let settings = Settings::default();
    let c = Conditions {
        relative_humidity: 0.3,
        ..base()
    };
    let values: Vec<(FitParameter, f64)> = [
        FitParameter::ContactAngle,
        FitParameter::Radius,
        FitParameter::YoungsModulus,
        FitParameter::SurfaceTension,
        FitParameter::MolecularVolume,
    ]
    .iter()
    .map(|&p| (p, p.get(&c, model.as_ref()).unwrap()))
    .collect();
    let mut worst = [0.0f64; 2];
    for (k, observable) in [Observable::FixedLoad, Observable::FixedGrips]
        .into_iter()
        .enumerate()
    {
        let g = gradient(&model, &c, observable, &values, &settings)
            .unwrap()
            .expect("the meniscus pull-off has implicit derivatives");
        for (j, &(p, v)) in values.iter().enumerate() {
            // Central differences of the pull-off, relative step 1e-5: truncation ~1e-10,
            // rounding ~1e-15/1e-5.
            let h = 1e-5 * v;
            let at = |x: f64| {
                let mut shifted = values.clone();
                shifted[j].1 = x;
                predict(
                    &model,
                    &c,
                    observable,
                    &[(Sweep::RelativeHumidity, 0.3)],
                    &shifted,
                    &settings,
                )
                .unwrap()[0]
            };
            let fd = (at(v + h) - at(v - h)) / (2.0 * h);
            // Compared as logarithmic derivatives ∂ln f/∂ln β, so that a zero (−δ†† = z* does
            // not depend on R or E) is measured against the size of the others.
            let e = (g[j] - fd).abs() * v / at(v).abs();
            eprintln!("{observable:?} d/d{}: implicit {:e}, differences {fd:e}, log-derivative difference {e:e}", p.name(), g[j]);
            worst[k] = worst[k].max(e);
        }
    }
    eprintln!(
        "worst relative difference: fixed load {:e}, fixed grips {:e}",
        worst[0], worst[1]
    );
    assert!(worst[0] < 3e-10 && worst[1] < 3e-10, "{worst:?}");

    // dP_c/dλ by (81) at the reference fold, through (83) for θ: an independent closed form.
    let (lambda, unit, _) = groups(0.3, 50e-9, 1e9, 20.0, 0.072);
    let m = Meniscus::with_lambda(lambda).unwrap();
    let (a, p) = reference::meniscus_fold(&m, 4.0 + 2.0 * lambda).unwrap();
    // T from λ A² H(T) = 2 by bisection on the closed form of H (12).
    let hh = |t: f64| t - (1.0 - t * t) * t.atan();
    let (mut lo, mut hi) = (0.0, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if lambda * a * a * hh(mid) < 2.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let t = 0.5 * (lo + hi);
    let dh = 2.0 * t * t.atan() + 2.0 * t * t / (1.0 + t * t);
    let dp_dlambda = -0.5 * PI * a * a * t * t + PI * a * a * t * hh(t) / dh;
    let theta = 20f64.to_radians();
    let per_degree = PI / 180.0;
    let expected =
        (p * unit * (-theta.tan()) + unit * dp_dlambda * lambda * theta.tan() / 3.0) * per_degree;
    let g = gradient(&model, &c, Observable::FixedLoad, &values[..1], &settings)
        .unwrap()
        .unwrap();
    let e = rel(g[0], expected);
    eprintln!(
        "dF_C/dθ: implicit {:e}, closed form (81) {expected:e}, relative {e:e}",
        g[0]
    );
    assert!(e < 3e-13, "{e:e}");

    // The fixed-grips pull-off −δ†† = z* = 2 r_k cos θ: its θ-derivative −2 r_k sin θ.
    let kelvin = 0.072 * 3.0e-29 / (1.380_649e-23 * 300.0 * (1.0f64 / 0.3).ln());
    let expected = -2.0 * kelvin * theta.sin() * per_degree;
    let g = gradient(&model, &c, Observable::FixedGrips, &values[..1], &settings)
        .unwrap()
        .unwrap();
    let e = rel(g[0], expected);
    eprintln!(
        "dz*/dθ: implicit {:e}, closed form {expected:e}, relative {e:e}",
        g[0]
    );
    assert!(e < 3e-13, "{e:e}");
}

/// Noise-free pull-offs at the nine humidities from the reference, for R and θ.
fn clean(r: f64, theta: f64) -> Vec<(f64, f64)> {
    HUMIDITIES
        .iter()
        .map(|&rh| (rh, reference_force(rh, r, theta)))
        .collect()
}

#[test]
fn noise_free_data_give_back_the_parameters() {
    let model = meniscus();
    let settings = Settings::default();
    // θ alone, from 40° inside [0, 89].
    let spec = FitSpec {
        observable: Observable::FixedLoad,
        data: data(&clean(50e-9, 20.0), None),
        parameters: vec![(FitParameter::ContactAngle, bounds(40.0, 0.0, 89.0))],
    };
    let result = fit(&model, &base(), &spec, &settings).unwrap();
    let theta = result.parameters[0].value;
    eprintln!(
        "θ alone: {theta} after {} iterations, {} evaluations, χ² {:e}, warnings {:?}",
        result.iterations, result.evaluations, result.chi_square, result.warnings
    );
    assert!(rel(theta, 20.0) < 1e-6, "{theta}");
    assert!(result.converged, "{:?}", result.warnings);
    // θ and R together, from 40° and 80 nm.
    let spec = FitSpec {
        parameters: vec![
            (FitParameter::ContactAngle, bounds(40.0, 0.0, 89.0)),
            (FitParameter::Radius, bounds(80e-9, 1e-9, 1e-6)),
        ],
        ..spec
    };
    let result = fit(&model, &base(), &spec, &settings).unwrap();
    let (theta, r) = (result.parameters[0].value, result.parameters[1].value);
    eprintln!(
        "θ and R: {theta}, {r:e} after {} iterations, χ² {:e}, ρ {:.4}, warnings {:?}",
        result.iterations, result.chi_square, result.correlation[0][1], result.warnings
    );
    assert!(
        rel(theta, 20.0) < 1e-5 && rel(r, 50e-9) < 1e-5,
        "{theta} {r:e}"
    );
    // Separable, but barely at 20° (cos θ moves slowly): the strong correlation is reported.
    assert!(
        result.warnings.len() == 1 && result.warnings[0].contains("correlated"),
        "{:?}",
        result.warnings
    );
}

/// Gaussian noise of `sigma` (relative) on the clean pull-offs.
fn noisy(clean: &[(f64, f64)], sigma: f64, noise: &mut Noise) -> Vec<DataPoint> {
    clean
        .iter()
        .map(|&(rh, f)| DataPoint {
            sweep: Sweep::RelativeHumidity,
            at: rh,
            value: f + sigma * f.abs() * noise.normal(),
            sigma: Some(sigma * f.abs()),
        })
        .collect()
}

/// Fits 200 noisy data sets (relative noise `sigma`) made at R = 50 nm and angle `theta`, and
/// returns, for each fitted parameter, the fractions of fits whose truth lies within one and two
/// standard errors, and the mean χ²; checks that each parameter's mean bias is small against
/// its standard error.
fn coverage(theta: f64, sigma: f64, fitted: &[(FitParameter, Bounds)]) -> (Vec<[f64; 2]>, f64) {
    let model = meniscus();
    let settings = Settings::default();
    let base = Conditions {
        liquid: Liquid {
            contact_angle_deg: theta,
            ..Liquid::water()
        },
        ..base()
    };
    let truth = clean(50e-9, theta);
    let mut noise = Noise::new(1);
    let reps = 200;
    let mut within = vec![[0.0; 2]; fitted.len()];
    let (mut bias, mut se) = (vec![0.0; fitted.len()], vec![0.0; fitted.len()]);
    let mut chi = 0.0;
    for _ in 0..reps {
        let spec = FitSpec {
            observable: Observable::FixedLoad,
            data: noisy(&truth, sigma, &mut noise),
            parameters: fitted.to_vec(),
        };
        let result = fit(&model, &base, &spec, &settings).unwrap();
        assert!(result.converged, "{:?}", result.warnings);
        for (j, (p, _)) in fitted.iter().enumerate() {
            let t = p.get(&base, model.as_ref()).unwrap();
            let z = (result.parameters[j].value - t).abs() / result.parameters[j].standard_error;
            bias[j] += (result.parameters[j].value - t) / reps as f64;
            se[j] += result.parameters[j].standard_error / reps as f64;
            within[j][0] += (z <= 1.0) as u8 as f64 / reps as f64;
            within[j][1] += (z <= 2.0) as u8 as f64 / reps as f64;
        }
        chi += result.chi_square / reps as f64;
    }
    // The mean of 200 estimates scatters by SE/√200 = 0.07 SE about the truth; least squares
    // on a curved model adds a bias of order SE²: a quarter of SE bounds both.
    for (j, (p, _)) in fitted.iter().enumerate() {
        eprintln!(
            "{}: mean bias {:e}, mean standard error {:e} (ratio {:.3})",
            p.name(),
            bias[j],
            se[j],
            bias[j] / se[j]
        );
        assert!(bias[j].abs() < 0.25 * se[j], "{}", p.name());
    }
    (within, chi)
}

#[test]
fn standard_errors_cover_the_truth_at_their_nominal_rate() {
    // With correct standard errors the truth lies within one of them 68.3 % of the time
    // (binomial spread 3.3 % over 200 fits), within two 95.4 % (spread 1.5 %), and χ² averages
    // n − p (spread √(2(n − p)/200)). θ alone at 20° with 3 % noise; θ and R together at 60°
    // with 1 % noise, where the two are separable enough (ρ ≈ −0.98) for the linearised errors
    // to hold. (At 20°, 3 % noise, θ's standard error is ~20°: there the errors are not Gaussian
    // and linearised intervals under-cover, as they must.)
    let theta = [(FitParameter::ContactAngle, bounds(30.0, 0.0, 89.0))];
    let (within, chi) = coverage(20.0, 0.03, &theta);
    eprintln!("θ alone: within 1σ / 2σ {within:?}, mean χ² {chi:.3}");
    assert!((0.58..=0.78).contains(&within[0][0]) && (0.91..=0.99).contains(&within[0][1]));
    assert!((chi - 8.0).abs() < 0.85, "{chi}");
    let both = [
        (FitParameter::ContactAngle, bounds(50.0, 0.0, 89.0)),
        (FitParameter::Radius, bounds(60e-9, 1e-9, 1e-6)),
    ];
    let (within, chi) = coverage(60.0, 0.01, &both);
    eprintln!("θ and R: within 1σ / 2σ {within:?}, mean χ² {chi:.3}");
    for w in &within {
        assert!(
            (0.58..=0.78).contains(&w[0]) && (0.91..=0.99).contains(&w[1]),
            "{w:?}"
        );
    }
    assert!((chi - 7.0).abs() < 0.8, "{chi}");
}

#[test]
fn parameters_the_data_cannot_separate_are_flagged() {
    let model = meniscus();
    let settings = Settings::default();
    // γ and R from repeated pull-offs at one humidity: only one combination is determined.
    let f = reference_force(0.4, 50e-9, 20.0);
    let spec = FitSpec {
        observable: Observable::FixedLoad,
        data: data(&[(0.4, f), (0.4, f * 1.01), (0.4, f * 0.99)], Some(0.01)),
        parameters: vec![
            (FitParameter::SurfaceTension, bounds(0.06, 0.01, 0.2)),
            (FitParameter::Radius, bounds(40e-9, 1e-9, 1e-6)),
        ],
    };
    let result = fit(&model, &base(), &spec, &settings).unwrap();
    eprintln!("γ and R at one RH: {:?}", result.warnings);
    assert!(
        result.warnings.iter().any(|w| w.contains("singular")),
        "{:?}",
        result.warnings
    );
    // R, E and γ against humidity: three parameters, two combinations (docs/physics.md).
    let spec = FitSpec {
        observable: Observable::FixedLoad,
        data: data(&clean(50e-9, 20.0), Some(0.01)),
        parameters: vec![
            (FitParameter::Radius, bounds(40e-9, 1e-9, 1e-6)),
            (FitParameter::YoungsModulus, bounds(2e9, 1e7, 1e12)),
            (FitParameter::SurfaceTension, bounds(0.06, 0.01, 0.2)),
        ],
    };
    let result = fit(&model, &base(), &spec, &settings).unwrap();
    eprintln!("R, E, γ against RH: {:?}", result.warnings);
    assert!(
        result.warnings.iter().any(|w| w.contains("singular")),
        "{:?}",
        result.warnings
    );
    // θ and R against humidity are separable: no such warning (checked above too).
}

#[test]
fn bounds_hold_and_a_bound_reached_is_said() {
    let model = meniscus();
    let spec = FitSpec {
        observable: Observable::FixedLoad,
        data: data(&clean(50e-9, 20.0), Some(0.01)),
        parameters: vec![(FitParameter::ContactAngle, bounds(45.0, 30.0, 60.0))],
    };
    let result = fit(&model, &base(), &spec, &Settings::default()).unwrap();
    let theta = result.parameters[0].value;
    eprintln!(
        "θ in [30, 60] for data made at 20: {theta}, {:?}",
        result.warnings
    );
    assert!((30.0..=30.0 + 1e-4).contains(&theta), "{theta}");
    assert!(
        result.warnings.iter().any(|w| w.contains("at a bound")),
        "{:?}",
        result.warnings
    );
    // At a bound no curvature describes the uncertainty: no standard error (it was ± 291.7 nm
    // for an R pinned at 1000 nm, ± 1.03e9 degrees for a θ pinned at 0).
    assert!(result.parameters[0].standard_error.is_nan());
}

/// −δ†† = z* = 2 r_k cos θ with r_k = γ v_m/(kT ln(1/RH)) (docs/physics.md): the fixed-grips
/// observable, independent of R and E.
fn rupture_distance(rh: f64, theta: f64) -> f64 {
    let kt = 1.380_649e-23 * 300.0;
    2.0 * 0.072 * 3.0e-29 / (kt * (1.0 / rh).ln()) * theta.to_radians().cos()
}

#[test]
fn parameters_that_do_not_enter_the_observable_get_a_warning_and_no_standard_error() {
    let model = meniscus();
    let settings = Settings::default();
    let values: Vec<(f64, f64)> = HUMIDITIES
        .iter()
        .map(|&rh| (rh, rupture_distance(rh, 20.0)))
        .collect();
    // With and without σ, alone and beside θ (which the data do determine).
    for sigma in [Some(0.02), None] {
        for (parameter, b) in [
            (FitParameter::Radius, bounds(40e-9, 1e-9, 1e-6)),
            (FitParameter::YoungsModulus, bounds(2e9, 1e7, 1e12)),
        ] {
            for with_theta in [false, true] {
                let mut parameters = vec![(parameter, b)];
                if with_theta {
                    parameters.push((FitParameter::ContactAngle, bounds(40.0, 0.0, 89.0)));
                }
                let spec = FitSpec {
                    observable: Observable::FixedGrips,
                    data: data(&values, sigma),
                    parameters,
                };
                let r = fit(&model, &base(), &spec, &settings).unwrap();
                let label = format!("{parameter:?}, σ {sigma:?}, with θ {with_theta}");
                assert!(r.parameters[0].standard_error.is_nan(), "{label}: {r:?}");
                assert!(
                    r.warnings.iter().any(|w| w.starts_with(&format!(
                        "{} is not determined by these data",
                        parameter.name()
                    ))),
                    "{label}: {:?}",
                    r.warnings
                );
                if with_theta {
                    // θ itself is recovered and keeps its standard error (noise-free data: the
                    // fit is exact, and without σ the error is at rounding level).
                    let t = r.parameters[1];
                    assert!(rel(t.value, 20.0) < 1e-9, "{label}: {t:?}");
                    assert!(t.standard_error.is_finite(), "{label}: {t:?}");
                    assert!(r.correlation[0][1].is_nan(), "{label}");
                }
            }
        }
    }
}

#[test]
fn a_fit_far_outside_the_datas_sigma_is_warned() {
    // Data made at θ = 20° with 0.1 % σ, fitted by JKR, whose pull-off does not depend on RH.
    let values = clean(50e-9, 20.0);
    let spec = FitSpec {
        observable: Observable::FixedLoad,
        data: data(&values, Some(0.001)),
        parameters: vec![(FitParameter::ContactAngle, bounds(40.0, 0.0, 89.0))],
    };
    let jkr: ModelRef = Arc::new(JkrModel);
    let r = fit(&jkr, &base(), &spec, &Settings::default()).unwrap();
    assert!(r.reduced_chi_square > 100.0, "{}", r.reduced_chi_square);
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("does not describe the data")),
        "{:?}",
        r.warnings
    );
    // The meniscus model that made them is not warned.
    let r = fit(&meniscus(), &base(), &spec, &Settings::default()).unwrap();
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
}

#[test]
fn the_information_criteria_pick_the_model_that_made_the_data() {
    let settings = Settings::default();
    let mut noise = Noise::new(7);
    let theta = [(FitParameter::ContactAngle, bounds(30.0, 0.0, 89.0))];
    let candidates: [(&str, ModelRef); 3] = [
        ("meniscus", meniscus()),
        ("jkr", Arc::new(JkrModel)),
        ("dmt", Arc::new(DmtModel)),
    ];
    let scores = |points: &[DataPoint]| -> Vec<(&str, f64, f64)> {
        candidates
            .iter()
            .map(|(name, m)| {
                let spec = FitSpec {
                    observable: Observable::FixedLoad,
                    data: points.to_vec(),
                    parameters: theta.to_vec(),
                };
                let r = fit(m, &base(), &spec, &settings).unwrap();
                (*name, r.aic, r.bic)
            })
            .collect()
    };
    // Meniscus data (the reference's), noise-free with σ = 2 %, then with 2 % noise.
    let points = data(&clean(50e-9, 20.0), Some(0.02));
    let s = scores(&points);
    eprintln!("noise-free meniscus data: {s:?}");
    assert!(s[0].1 < 2.0 + 1e-6 && s[0].1 < s[1].1 - 50.0 && s[0].1 < s[2].1 - 50.0);
    let points = noisy(&clean(50e-9, 20.0), 0.02, &mut noise);
    let s = scores(&points);
    eprintln!("meniscus data: {s:?}");
    assert!(s[0].1 < s[1].1 && s[0].1 < s[2].1 && s[0].2 < s[1].2 && s[0].2 < s[2].2);
    // JKR data, −(3/2)πwR with w = 2γ cos 35°, 2 % noise.
    let jkr: Vec<(f64, f64)> = HUMIDITIES
        .iter()
        .map(|&rh| {
            (
                rh,
                -1.5 * PI * 2.0 * 0.072 * 35f64.to_radians().cos() * 50e-9,
            )
        })
        .collect();
    let points = noisy(&jkr, 0.02, &mut noise);
    let s = scores(&points);
    eprintln!("JKR data: {s:?}");
    assert!(s[1].1 < s[0].1 - 100.0 && s[1].2 < s[0].2 - 100.0);
    // JKR's and DMT's pull-offs are both θ-scaled constants in RH: their best fits coincide, and
    // so do their criteria. The data cannot tell them apart, and the criteria say so.
    assert!((s[1].1 - s[2].1).abs() < 1e-9 && (s[1].2 - s[2].2).abs() < 1e-9);
}

#[test]
fn spring_jump_forces_give_back_the_angle() {
    // Jump forces under a 30 N/m cantilever (computed by the model at θ = 20°: the jump itself is
    // checked against an independent solve in tests/spring.rs); the fit differences the model.
    let model = meniscus();
    let settings = Settings::default();
    let observable = Observable::Spring {
        stiffness: 30.0,
        quantity: SpringQuantity::JumpForce,
    };
    let at: Vec<(Sweep, f64)> = HUMIDITIES
        .iter()
        .map(|&rh| (Sweep::RelativeHumidity, rh))
        .collect();
    let truth = [(FitParameter::ContactAngle, 20.0)];
    let values = predict(&model, &base(), observable, &at, &truth, &settings).unwrap();
    let spec = FitSpec {
        observable,
        data: data(
            &HUMIDITIES.iter().copied().zip(values).collect::<Vec<_>>(),
            None,
        ),
        parameters: vec![(FitParameter::ContactAngle, bounds(40.0, 0.0, 89.0))],
    };
    let result = fit(&model, &base(), &spec, &settings).unwrap();
    let theta = result.parameters[0].value;
    eprintln!(
        "θ from spring jumps: {theta}, {} iterations",
        result.iterations
    );
    assert!(rel(theta, 20.0) < 1e-6, "{theta}");
}

/// The fitted curve comes from the pull-off locus (the fold continued in RH): it holds every
/// requested humidity, with the value a separate pull-off run gives there, and the points where
/// the continuation landed in between, in order.
#[test]
fn the_fitted_curve_follows_the_locus_and_matches_single_runs() {
    use pulloff::models::fit::curve;
    let model = meniscus();
    let settings = Settings::default();
    let xs: Vec<f64> = (0..30).map(|i| 0.05 + 0.03 * i as f64).collect();
    let values = [
        (FitParameter::ContactAngle, 25.0),
        (FitParameter::Radius, 60e-9),
    ];
    for observable in [Observable::FixedLoad, Observable::FixedGrips] {
        let c = curve(
            &model,
            &base(),
            observable,
            Sweep::RelativeHumidity,
            &xs,
            &values,
            &settings,
        )
        .unwrap();
        let points: Vec<(Sweep, f64)> = xs.iter().map(|&x| (Sweep::RelativeHumidity, x)).collect();
        let single = predict(&model, &base(), observable, &points, &values, &settings).unwrap();
        let mut worst: f64 = 0.0;
        for (&x, &y) in xs.iter().zip(&single) {
            let on = c
                .iter()
                .find(|p| p.0 == x)
                .unwrap_or_else(|| panic!("{x} missing"));
            worst = worst.max(rel(on.1, y));
        }
        eprintln!(
            "{observable:?}: {} curve points for {} requested, worst {worst:e}",
            c.len(),
            xs.len()
        );
        assert!(worst < 1e-14, "{observable:?}: {worst:e}");
        assert!(c.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
