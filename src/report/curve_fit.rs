//! A force-curve fit's outputs: its results.json record (undefined numbers `null`, never NaN),
//! its CSV of every measured point with the fitted model's force there and the residual, and its
//! figure (each curve's data, approach and retract, with every model's fitted cycle, and the
//! residuals below).

use serde::Serialize;

use crate::models::curve_fit::{self, CurveFitResult};
use crate::scene::curve_fit::CurveFitStudy;
use crate::scene::{FitRun, Scene};

use super::csv::Table;
use super::fit::{defined, FittedJson, Parameters};
use super::plot::{Figure, Marker, Panel, Series};
use super::style::Look;

/// A per-curve parameter: its value, and where freed its standard error and bounds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct OffsetJson {
    /// Its value (fitted, or held).
    pub value: f64,
    /// Whether the fit adjusted it.
    pub fitted: bool,
    /// Its standard error; `null` where held or undetermined.
    pub standard_error: Option<f64>,
    /// Its bounds where fitted.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Upper bound where fitted.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

/// One fitted curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct FittedCurveJson {
    /// RH of the curve.
    pub relative_humidity: f64,
    /// Its points.
    pub points: usize,
    /// z_offset (m): model Z = data Z − z_offset.
    pub z_offset: OffsetJson,
    /// force_offset (N): the baseline at the contact point.
    pub force_offset: OffsetJson,
    /// baseline_slope (N/m).
    pub baseline_slope: OffsetJson,
    /// The fitted model's most tensile retract force from its free baseline (N, negative).
    pub adhesion_force: f64,
    /// The Maugis parameter λ of the fitted values.
    pub maugis_parameter: Option<f64>,
    /// The regime λ implies: "JKR" (λ > 5), "DMT" (λ < 0.1) or "Maugis-Dugdale".
    pub regime: Option<&'static str>,
    /// The compressive force the model's cycle was computed to (N).
    pub trigger_force: f64,
    /// The RMS of this curve's residuals.
    pub rms_residual: f64,
}

/// A force-curve fit's record.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct CurveFitJson {
    /// What the data are.
    pub observable: String,
    /// Where the data came from.
    pub data: String,
    /// The number of measured points n, over every curve.
    pub points: usize,
    /// Whether the data carried σ.
    pub weighted: bool,
    /// The shared physical parameters by name.
    pub parameters: Parameters,
    /// The names of every fitted parameter in the order of the correlation matrix.
    pub order: Vec<String>,
    /// Their correlation matrix; `null` where undefined.
    pub correlation: Vec<Vec<Option<f64>>>,
    /// χ² (with σ), or the sum of squared distances (N², without).
    pub chi_square: f64,
    /// χ²/(n − p).
    pub reduced_chi_square: Option<f64>,
    /// n − p.
    pub degrees_of_freedom: usize,
    /// Akaike's criterion.
    pub aic: f64,
    /// Bayes' criterion.
    pub bic: f64,
    /// Whether the solver converged.
    pub converged: bool,
    /// Trust-region iterations.
    pub iterations: u64,
    /// Force-curve cycles computed.
    pub evaluations: usize,
    /// Each curve.
    pub curves: Vec<FittedCurveJson>,
    /// What the data cannot determine, bounds reached, no convergence.
    pub warnings: Vec<String>,
}

/// The results.json record of `r`, a fit to `study`.
pub(crate) fn curve_fit_json(study: &CurveFitStudy, r: &CurveFitResult) -> CurveFitJson {
    let spec = &study.spec;
    let offset = |c: &curve_fit::CurveOutcome, n: curve_fit::Nuisance| match c
        .nuisance
        .iter()
        .find(|t| t.0 == n)
    {
        Some(&(_, v, se, b)) => OffsetJson {
            value: v,
            fitted: true,
            standard_error: defined(se),
            min: Some(b.min),
            max: Some(b.max),
        },
        None => OffsetJson {
            value: c.offsets[n as usize],
            fitted: false,
            standard_error: None,
            min: None,
            max: None,
        },
    };
    CurveFitJson {
        observable: format!("spring k = {} N/m: force_curve", spec.stiffness),
        data: study.source.clone(),
        points: spec.curves.iter().map(|c| c.points.len()).sum(),
        weighted: r.weighted,
        parameters: Parameters(
            r.parameters
                .iter()
                .zip(&spec.parameters)
                .zip(&r.initial)
                .map(|((p, (_, b)), &initial)| {
                    (
                        p.parameter.name(),
                        FittedJson {
                            value: p.value,
                            standard_error: defined(p.standard_error),
                            initial,
                            min: b.min,
                            max: b.max,
                        },
                    )
                })
                .collect(),
        ),
        order: r.order.clone(),
        correlation: r
            .correlation
            .iter()
            .map(|row| row.iter().map(|&v| defined(v)).collect())
            .collect(),
        chi_square: r.chi_square,
        reduced_chi_square: defined(r.reduced_chi_square),
        degrees_of_freedom: r.degrees_of_freedom,
        aic: r.aic,
        bic: r.bic,
        converged: r.converged,
        iterations: r.iterations,
        evaluations: r.evaluations,
        curves: r
            .curves
            .iter()
            .map(|c| {
                use curve_fit::Nuisance as N;
                let n = c.residuals.len().max(1) as f64;
                FittedCurveJson {
                    relative_humidity: c.relative_humidity,
                    points: c.residuals.len(),
                    z_offset: offset(c, N::ZOffset),
                    force_offset: offset(c, N::ForceOffset),
                    baseline_slope: offset(c, N::BaselineSlope),
                    adhesion_force: c.adhesion_force,
                    maugis_parameter: defined(c.lambda),
                    regime: c.lambda.is_finite().then(|| curve_fit::regime(c.lambda)),
                    trigger_force: c.trigger_force,
                    rms_residual: (c.residuals.iter().map(|v| v * v).sum::<f64>() / n).sqrt(),
                }
            })
            .collect(),
        warnings: r.warnings.clone(),
    }
}

/// The model's force at a measured point (data frame): the fitted cycle's force on the point's
/// side at its model-frame Z, plus the baseline there; `None` at a jump or beyond the cycle.
fn model_at(c: &curve_fit::CurveOutcome, p: &curve_fit::Measured) -> Option<f64> {
    let [z_off, f_off, slope] = c.offsets;
    let z = p.piezo - z_off;
    curve_fit::model_force(&c.curve.shape, p.retract, z).map(|f| f + f_off + slope * z)
}

/// The CSV of a curve fit: every measured point, its σ, the model's force there and the residual
/// (the signed distance to the model's cycle, over σ where the data carry it, else in N).
pub(crate) fn curve_fit_table(study: &CurveFitStudy, r: &CurveFitResult) -> Table {
    let columns = vec![
        "relative_humidity".into(),
        "piezo_m".into(),
        "force_N".into(),
        "sigma_N".into(),
        "model_force_N".into(),
        if r.weighted {
            "residual_over_sigma".into()
        } else {
            "residual_N".into()
        },
    ];
    let mut rows = Vec::new();
    for (curve, c) in study.spec.curves.iter().zip(&r.curves) {
        for (p, &res) in curve.points.iter().zip(&c.residuals) {
            rows.push((
                if p.retract { "retract" } else { "approach" }.to_string(),
                vec![
                    Some(curve.relative_humidity),
                    Some(p.piezo),
                    Some(p.force),
                    p.sigma,
                    model_at(c, p),
                    Some(res),
                ],
            ));
        }
    }
    Table {
        columns,
        label: Some("segment"),
        rows,
    }
}

/// Most measured points a curve-fit figure draws per curve (every point stays in the CSV).
const MAX_DRAWN: usize = 1500;

/// The polyline `points` (Z, F) cut to lo ≤ Z ≤ hi, a point added where it crosses either.
fn clipped(points: &[(f64, f64)], lo: f64, hi: f64) -> Vec<(f64, f64)> {
    let inside = |z: f64| (lo..=hi).contains(&z);
    let mut out = Vec::with_capacity(points.len() + 2);
    for (i, &(z, f)) in points.iter().enumerate() {
        if let Some(&(z0, f0)) = i.checked_sub(1).and_then(|j| points.get(j)) {
            for edge in [lo, hi] {
                if (z0 - edge) * (z - edge) < 0.0 {
                    let t = (edge - z0) / (z - z0);
                    out.push((edge, f0 + t * (f - f0)));
                }
            }
        }
        if inside(z) {
            out.push((z, f));
        }
    }
    out
}

/// The panel of curve `ci` (`curve`): its data and every model's fitted cycle; the residuals
/// go into `residuals`.
fn curve_panel(
    scene: &Scene,
    runs: &[&(usize, usize, &FitRun)],
    (ci, curve): (usize, &curve_fit::MeasuredCurve),
    residuals: &mut Panel,
) -> Panel {
    let mut top = Panel {
        x_label: "piezo position Z (nm)".into(),
        y_label: format!(
            "force F (nN), RH = {} %",
            super::fit::short(curve.relative_humidity * 100.0)
        ),
        ..Panel::default()
    };
    let stride = curve.points.len().div_ceil(MAX_DRAWN).max(1);
    // The data as the instrument draws them: the approach grey, the retract black, each a thin
    // line through its points in their recorded order.
    for (retract, color) in [
        (false, plotters::style::RGBColor(160, 160, 160)),
        (true, plotters::style::RGBColor(20, 20, 20)),
    ] {
        let points: Vec<(f64, f64)> = curve
            .points
            .iter()
            .filter(|p| p.retract == retract)
            .step_by(stride)
            .map(|p| (p.piezo * 1e9, p.force * 1e9))
            .collect();
        top.series.push(Series {
            label: Some(if retract {
                format!(
                    "data, retract; {} points in all{}",
                    curve.points.len(),
                    if stride > 1 {
                        format!(", 1 in {stride} drawn")
                    } else {
                        String::new()
                    }
                )
            } else {
                "data, approach".to_string()
            }),
            points,
            color,
            dashed: false,
            width: 1,
        });
    }
    for &&(_, m, run) in runs {
        let model = &scene.models[m];
        let color = super::figures::rgb(model.colour());
        let Some(c) = run.curves.as_ref().and_then(|r| r.curves.get(ci)) else {
            continue;
        };
        let [z_off, f_off, slope] = c.offsets;
        let to_data = |z: f64, f: f64| ((z + z_off) * 1e9, (f + f_off + slope * z) * 1e9);
        let (lo, hi) = curve
            .points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, p| {
                (a.0.min(p.piezo - z_off), a.1.max(p.piezo - z_off))
            });
        for (side, dashed) in [(&c.curve.approach, true), (&c.curve.retract, false)] {
            let model_points: Vec<(f64, f64)> =
                side.iter().map(|p| (p.piezo, p.state.force)).collect();
            let points: Vec<(f64, f64)> = clipped(&model_points, lo, hi)
                .into_iter()
                .map(|(z, f)| to_data(z, f))
                .collect();
            top.series.push(Series {
                label: dashed.then(|| {
                    let params = run
                        .result
                        .parameters
                        .iter()
                        .map(|p| format!("{} = {}", p.parameter.name(), super::fit::short(p.value)))
                        .collect::<Vec<_>>()
                        .join(", ");
                    format!(
                        "{}{}{}; adhesion {} nN",
                        model.label(),
                        if params.is_empty() { "" } else { ": " },
                        params,
                        super::fit::short(c.adhesion_force * 1e9)
                    )
                }),
                points,
                color,
                dashed,
                width: 2,
            });
        }
        let drawn: Vec<(f64, f64)> = curve
            .points
            .iter()
            .zip(&c.residuals)
            .step_by(stride)
            .map(|(p, &r)| {
                (
                    p.piezo * 1e9,
                    r * if run.result.weighted { 1.0 } else { 1e9 },
                )
            })
            .collect();
        for (x, y) in drawn {
            residuals.markers.push(Marker {
                x,
                y,
                label: String::new(),
                color,
                ring: false,
            });
        }
    }
    top
}

/// The figure of a fit plot of force curves: one panel per curve, the data (approach and
/// retract) in ink with every model's fitted cycle over it (approach dashed), and below all of
/// them the residuals of every model against Z. Forces in nN, Z in nm, both in the data's frame.
pub(crate) fn curve_fit_figure(
    scene: &Scene,
    fits: &[(usize, usize, &FitRun)],
    study_index: usize,
    file: &str,
    title: &str,
) -> Option<Figure> {
    let crate::scene::Study::Fit(fit) = &scene.studies[study_index] else {
        return None;
    };
    let study = fit.curves.as_ref()?;
    let spec = &study.spec;
    let runs: Vec<_> = fits.iter().filter(|f| f.0 == study_index).collect();
    let mut panels = Vec::new();
    let mut residuals = Panel {
        x_label: "piezo position Z (nm)".into(),
        y_label: if spec
            .curves
            .iter()
            .all(|c| c.points.iter().all(|p| p.sigma.is_some()))
        {
            "residual (distance / σ)".into()
        } else {
            "residual: distance to the model (nN)".into()
        },
        ..Panel::default()
    };
    for (ci, curve) in spec.curves.iter().enumerate() {
        panels.push(curve_panel(scene, &runs, (ci, curve), &mut residuals));
    }
    panels.push(residuals);
    Some(Figure {
        file: file.to_string(),
        title: if title.is_empty() {
            format!("{}: force curves fitted, {}", scene.name, study.source)
        } else {
            title.to_string()
        },
        panels,
        width: 900,
        panel_height: 380,
    })
}
