//! The fit's part of `pulloff bench`: the median time of fitting the meniscus model to 20
//! pull-off forces under fixed load (20 humidities from 5 % to 95 %, R = 50 nm, E = 1 GPa,
//! θ = 20°), for one parameter (θ from 40°) and two (θ from 40° and R from 80 nm), on noise-free
//! data and on data with 2 % seeded Gaussian noise. Noise-free data come from the independent
//! Brent reference (src/cli/reference.rs), so the error column measures the whole fit, forward
//! model included; the noisy rows report how far the estimate lies from the truth in standard
//! errors.

use std::sync::Arc;

use pulloff::continuation::Settings;
use pulloff::models::curve_fit::{fit_curves, CurveFitSpec, Measured, MeasuredCurve, Nuisance};
use pulloff::models::fit::{fit, Bounds, DataPoint, FitParameter, FitSpec, Noise, Observable};
use pulloff::models::jkr::JkrModel;
use pulloff::models::meniscus::MeniscusModel;
use pulloff::models::{Conditions, Liquid, ModelRef, Sweep};

use super::bench::median_seconds;
use super::reference;

/// One fit measured.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FitRow {
    /// What was fitted to what.
    pub case: String,
    /// Data points.
    pub points: usize,
    /// Median seconds per fit (model set-up, every evaluation and the standard errors).
    pub seconds: f64,
    /// Model evaluations of the fit.
    pub evaluations: usize,
    /// Noise-free rows: the largest relative error of the fitted parameters against the truth;
    /// noisy rows: the largest |estimate − truth| / standard error.
    pub error: f64,
    /// Whether `error` is in standard errors (noisy data) rather than relative.
    pub in_standard_errors: bool,
}

/// The target of issue 20: a fit of a 2,000-point force curve with 3 free parameters in 50 ms.
pub(crate) const CURVE_TARGET: f64 = 50e-3;

/// The target of issue 12: a one-parameter fit to 20 points within 5 ms.
pub(crate) const ONE_PARAMETER_TARGET: f64 = 5e-3;

const POINTS: usize = 20;
const THETA: f64 = 20.0;
const RADIUS: f64 = 50e-9;

fn truth() -> Conditions {
    Conditions {
        liquid: Liquid {
            contact_angle_deg: THETA,
            ..Liquid::water()
        },
        ..Conditions::paper_sphere(0.5)
    }
}

/// The fixed-load pull-off (N) at `rh` for the truth, by the reference: λ and πwR written out
/// from the symbol table, the fold by a Brent solve of dP/dA = 0.
fn reference_force(rh: f64) -> Option<f64> {
    reference::meniscus_fixed_load_force(rh, RADIUS, THETA).ok()
}

fn humidities() -> Vec<f64> {
    (0..POINTS)
        .map(|i| 0.05 + 0.9 * i as f64 / (POINTS - 1) as f64)
        .collect()
}

/// Noise-free data, or with relative noise `noise` (σ recorded) from seed 1.
fn data(noise: f64) -> Option<Vec<DataPoint>> {
    let mut rng = Noise::new(1);
    humidities()
        .into_iter()
        .map(|rh| {
            let f = reference_force(rh)?;
            let sigma = (noise > 0.0).then(|| noise * f.abs());
            Some(DataPoint {
                sweep: Sweep::RelativeHumidity,
                at: rh,
                value: f + sigma.map_or(0.0, |s| s * rng.normal()),
                sigma,
            })
        })
        .collect()
}

/// Runs the fit rows; `batches` timing batches each.
pub(crate) fn run(batches: usize) -> Vec<FitRow> {
    let model: ModelRef = Arc::new(MeniscusModel::default());
    let settings = Settings::default();
    let theta = (
        FitParameter::ContactAngle,
        Bounds {
            initial: 40.0,
            min: 0.0,
            max: 89.0,
        },
    );
    let radius = (
        FitParameter::Radius,
        Bounds {
            initial: 80e-9,
            min: 1e-9,
            max: 1e-6,
        },
    );
    let cases = [
        ("theta, noise-free", vec![theta], 0.0),
        ("theta, 2 % noise", vec![theta], 0.02),
        ("theta and R, noise-free", vec![theta, radius], 0.0),
        ("theta and R, 2 % noise", vec![theta, radius], 0.02),
    ];
    let base = truth();
    let mut rows = Vec::new();
    for (name, parameters, noise) in cases {
        let Some(data) = data(noise) else {
            continue;
        };
        let spec = FitSpec {
            observable: Observable::FixedLoad,
            data,
            parameters,
        };
        let Ok(result) = fit(&model, &base, &spec, &settings) else {
            continue;
        };
        let truth_of = |p: FitParameter| match p {
            FitParameter::Radius => RADIUS,
            _ => THETA,
        };
        let error = result
            .parameters
            .iter()
            .map(|f| {
                let t = truth_of(f.parameter);
                if noise > 0.0 {
                    (f.value - t).abs() / f.standard_error
                } else {
                    (f.value - t).abs() / t
                }
            })
            .fold(0.0, f64::max);
        let seconds = median_seconds(
            || {
                std::hint::black_box(fit(&model, &base, &spec, &settings).ok());
            },
            batches,
        );
        rows.push(FitRow {
            case: format!("meniscus, fixed load: {name}"),
            points: spec.data.len(),
            seconds,
            evaluations: result.evaluations,
            error,
            in_standard_errors: noise > 0.0,
        });
    }
    rows
}

/// A JKR force curve under k = 1 N/m to 20 nN, `n` points a side, by JKR's closed form in
/// Maugis units (P = A³ − √6 A^1.5, Δ = A² − (2/3)√(6A), Z̄ = Δ + P/k̄, solved for A by
/// bisection; the snap-off at the least Z̄), shifted by 3 nm and 0.5 nN: nothing of the engine.
fn jkr_curve(c: &Conditions, k: f64, n: usize) -> Option<MeasuredCurve> {
    let u = c.derive().ok()?.units;
    let kbar = k * u.approach / u.force;
    let p = |a: f64| a.powi(3) - 6f64.sqrt() * a.powf(1.5);
    let z = |a: f64| a * a - 2.0 / 3.0 * (6.0 * a).sqrt() + p(a) / kbar;
    let bisect = |f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64| {
        let up = f(hi) > 0.0;
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if (f(mid) > 0.0) == up {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let a_top = bisect(&|a| p(a) - 2e-8 / u.force, 1e-9, 100.0);
    // The least Z̄: golden sections on [1e-6, a_top] (Z̄ falls, then rises).
    let (mut lo, mut hi) = (1e-6, a_top);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if z(x1) < z(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    let a_fold = 0.5 * (lo + hi);
    let (z_off, z_top) = (z(a_fold), z(a_top));
    let bottom = z_off - 0.5 * (z_top - z_off);
    let mut points = Vec::with_capacity(2 * n);
    for retract in [false, true] {
        for i in 0..n {
            let t = i as f64 / (n - 1) as f64;
            let zz = if retract {
                z_top - t * (z_top - bottom)
            } else {
                bottom + t * (z_top - bottom)
            };
            let free = if retract { zz < z_off } else { zz < 0.0 };
            let f = if free {
                0.0
            } else {
                p(bisect(&|a| z(a) - zz, a_fold, 1.01 * a_top))
            };
            points.push(Measured {
                piezo: zz * u.approach + 3e-9,
                force: f * u.force + 5e-10,
                retract,
                sigma: None,
            });
        }
    }
    Some(MeasuredCurve {
        relative_humidity: c.relative_humidity,
        points,
    })
}

/// The curve-fit row: JKR's θ (from 39°), z_offset and force_offset fitted to a noise-free
/// 2,000-point curve.
pub(crate) fn curve_row(batches: usize) -> Option<FitRow> {
    let truth = Conditions {
        liquid: Liquid {
            contact_angle_deg: 30.0,
            ..Liquid::water()
        },
        ..Conditions::paper_sphere(0.5)
    };
    let curve = jkr_curve(&truth, 1.0, 1000)?;
    let spec = CurveFitSpec {
        stiffness: 1.0,
        curves: vec![curve],
        parameters: vec![(
            FitParameter::ContactAngle,
            Bounds {
                initial: 39.0,
                min: 0.0,
                max: 89.0,
            },
        )],
        nuisance: vec![(Nuisance::ZOffset, None), (Nuisance::ForceOffset, None)],
        adhesion_start: None,
    };
    let model: ModelRef = Arc::new(JkrModel);
    let mut start = truth;
    start.liquid.contact_angle_deg = 39.0;
    let settings = Settings::default();
    let result = fit_curves(&model, &start, &spec, &settings).ok()?;
    let o = result.curves.first()?.offsets;
    let error = [
        (result.parameters.first()?.value - 30.0).abs() / 30.0,
        (o[0] - 3e-9).abs() / 3e-9,
        (o[1] - 5e-10).abs() / 5e-10,
    ]
    .into_iter()
    .fold(0.0, f64::max);
    let seconds = median_seconds(
        || {
            std::hint::black_box(fit_curves(&model, &start, &spec, &settings).ok());
        },
        batches,
    );
    Some(FitRow {
        case: "JKR force curve under 1 N/m (theta, z_offset, force_offset), noise-free".into(),
        points: 2000,
        seconds,
        evaluations: result.evaluations,
        error,
        in_standard_errors: false,
    })
}

/// The target line of the curve fit against 50 ms.
pub(crate) fn curve_target(rows: &[FitRow]) -> Option<String> {
    let row = rows.iter().find(|r| r.case.contains("force curve"))?;
    let verdict = if row.seconds <= CURVE_TARGET {
        "met"
    } else {
        "missed"
    };
    Some(format!(
        "| fit of a 2,000-point force curve, 3 parameters: <= 50 ms | {} | {:.1} ms | {:.1e} | {verdict} ({:.2}x the target) |\n",
        row.case,
        row.seconds * 1e3,
        row.error,
        row.seconds / CURVE_TARGET
    ))
}

/// The rows as a Markdown table.
pub(crate) fn markdown(rows: &[FitRow]) -> String {
    let mut md = String::from(
        "\nFits (pull-offs: data from the Brent reference; the force curve: from JKR's closed form; the noisy rows' error is |estimate - truth| in standard errors, the others' the largest relative error):\n\n| case | points | median (ms) | evaluations | error |\n|---|---|---|---|---|\n",
    );
    for r in rows {
        let error = if r.in_standard_errors {
            format!("{:.2} SE", r.error)
        } else {
            format!("{:.1e}", r.error)
        };
        md.push_str(&format!(
            "| {} | {} | {:.3} | {} | {error} |\n",
            r.case,
            r.points,
            r.seconds * 1e3,
            r.evaluations
        ));
    }
    md
}

/// The target line: the slowest one-parameter fit against 5 ms.
pub(crate) fn target(rows: &[FitRow]) -> Option<String> {
    let worst = rows
        .iter()
        .filter(|r| r.case.contains(": theta,"))
        .max_by(|a, b| a.seconds.total_cmp(&b.seconds))?;
    let verdict = if worst.seconds <= ONE_PARAMETER_TARGET {
        "met"
    } else {
        "missed"
    };
    Some(format!(
        "| one-parameter fit to 20 points: <= 5 ms | {} | {:.3} ms | {} | {verdict} ({:.2}x the target) |\n",
        worst.case,
        worst.seconds * 1e3,
        if worst.in_standard_errors {
            format!("{:.2} SE", worst.error)
        } else {
            format!("{:.1e}", worst.error)
        },
        worst.seconds / ONE_PARAMETER_TARGET
    ))
}
