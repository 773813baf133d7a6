//! A fit's outputs: its results.json record (numbers that are undefined, such as a standard error
//! of a parameter the data cannot determine, are `null`, never NaN), its CSV of data, model
//! values and residuals, and its figure (data with error bars, fitted curves, residuals).

use serde::Serialize;

use crate::models::fit::{FitResult, Observable, SpringQuantity};
use crate::scene::fit::FitStudy;
use crate::scene::{FitRun, Scene};

use super::csv::Table;
use super::plot::{Figure, Marker, Panel, Series};
use super::style::Look;

/// A fitted parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct FittedJson {
    /// Its best value.
    pub value: f64,
    /// Its standard error; `null` where the data cannot determine it.
    pub standard_error: Option<f64>,
    /// Where the fit started.
    pub initial: f64,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
}

/// A fit's record.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct FitJson {
    /// What the data measure.
    pub observable: String,
    /// The variable that differs between measurements.
    pub sweep: &'static str,
    /// Where the data came from (a file, or "inline").
    pub data: String,
    /// The number of measurements n.
    pub points: usize,
    /// Whether the data carried σ (χ², AIC and BIC are then in units of σ²).
    pub weighted: bool,
    /// The parameters by name, in the order of `order`.
    pub parameters: Parameters,
    /// The parameters' names in the order of the correlation matrix's rows and columns.
    pub order: Vec<&'static str>,
    /// Their correlation matrix; `null` entries where undefined (no standard errors).
    pub correlation: Vec<Vec<Option<f64>>>,
    /// χ² (with σ), or the plain sum of squared residuals (SI units², without).
    pub chi_square: f64,
    /// χ²/(n − p); `null` when n = p.
    pub reduced_chi_square: Option<f64>,
    /// n − p.
    pub degrees_of_freedom: usize,
    /// Akaike's criterion (lower is better; only differences between models on the same data
    /// mean anything).
    pub aic: f64,
    /// Bayes' criterion.
    pub bic: f64,
    /// Whether the solver converged.
    pub converged: bool,
    /// Levenberg–Marquardt iterations.
    pub iterations: u64,
    /// Model evaluations.
    pub evaluations: usize,
    /// The residuals at the optimum, in the data's order: (y − f)/σ with σ, y − f (SI) without.
    pub residuals: Vec<f64>,
    /// What the data cannot determine, bounds reached, no convergence.
    pub warnings: Vec<String>,
}

/// Fitted parameters as a JSON object keyed by name, in a fixed order.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Parameters(pub Vec<(&'static str, FittedJson)>);

impl Serialize for Parameters {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (name, p) in &self.0 {
            map.serialize_entry(name, p)?;
        }
        map.end()
    }
}

/// The name of an observable in outputs.
pub(crate) fn observable_name(o: Observable) -> String {
    match o {
        Observable::FixedLoad => "fixed_load".into(),
        Observable::FixedGrips => "fixed_grips".into(),
        Observable::Spring {
            stiffness,
            quantity,
        } => format!(
            "spring k = {stiffness} N/m: {}",
            match quantity {
                SpringQuantity::JumpForce => "jump_force",
                SpringQuantity::SnapOffDistance => "snap_off_distance",
                SpringQuantity::ForceCurve => "force_curve",
            }
        ),
    }
}

/// A parameter's symbol, scale and unit in legends.
fn display(p: crate::models::fit::FitParameter) -> (&'static str, f64, &'static str) {
    use crate::models::fit::FitParameter as P;
    match p {
        P::ContactAngle => ("θ", 1.0, "°"),
        P::Radius => ("R", 1e9, " nm"),
        P::YoungsModulus => ("E", 1e-9, " GPa"),
        P::SurfaceTension => ("γ", 1e3, " mN/m"),
        P::MolecularVolume => ("v_m", 1e27, " nm³"),
        P::FilmThickness => ("h_m", 1e10, " Å"),
    }
}

/// A number in legends: four significant digits, exponent form outside 1e-3..1e5.
pub(crate) fn short(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-3..1e5).contains(&a) {
        let s = format!(
            "{:.*}",
            (3 - a.log10().floor().max(-3.0) as i32).max(0) as usize,
            v
        );
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.3e}")
    }
}

/// `v` where it is a number, `null` (`None`) where undefined: NaN never reaches a file.
pub(crate) fn defined(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The record of a fit.
pub(crate) fn fit_json(study: &FitStudy, r: &FitResult) -> FitJson {
    FitJson {
        observable: observable_name(study.observable),
        sweep: study.sweep.name(),
        data: study.source.clone(),
        points: study.data.len(),
        weighted: r.weighted,
        parameters: Parameters(
            r.parameters
                .iter()
                .zip(&study.parameters)
                .map(|(p, (_, b))| {
                    (
                        p.parameter.name(),
                        FittedJson {
                            value: p.value,
                            standard_error: defined(p.standard_error),
                            initial: b.initial,
                            min: b.min,
                            max: b.max,
                        },
                    )
                })
                .collect(),
        ),
        order: r.parameters.iter().map(|p| p.parameter.name()).collect(),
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
        residuals: r.residuals.clone(),
        warnings: r.warnings.clone(),
    }
}

/// The CSV of a fit: each measurement, its σ, the model's value and the residual (weighted,
/// (y − f)/σ, where the data carry σ; else y − f in SI).
pub(crate) fn fit_table(study: &FitStudy, r: &FitResult) -> Table {
    let unit = if study.observable.is_force() {
        "N"
    } else {
        "m"
    };
    let columns = vec![
        study.sweep.name().into(),
        format!("measured_{unit}").into(),
        format!("sigma_{unit}").into(),
        format!("model_{unit}").into(),
        if r.weighted {
            "residual_over_sigma".into()
        } else {
            format!("residual_{unit}").into()
        },
    ];
    Table {
        columns,
        label: None,
        rows: study
            .data
            .iter()
            .zip(&r.predicted)
            .zip(&r.residuals)
            .map(|((d, &f), &res)| {
                (
                    String::new(),
                    vec![Some(d.at), Some(d.value), d.sigma, Some(f), Some(res)],
                )
            })
            .collect(),
    }
}

/// Most data points a fit figure draws (markers and bars each); beyond, the points that bound
/// each of half as many x-bins.
const MAX_DRAWN_POINTS: usize = 2000;

/// The indices of `points` (x in [0, 1] across the plot, y) to draw: all of them up to
/// [`MAX_DRAWN_POINTS`], else in each of `MAX_DRAWN_POINTS / 2` bins of x the lowest and the
/// highest, in their order.
fn drawn(points: impl ExactSizeIterator<Item = (f64, f64)>) -> Vec<usize> {
    let n = points.len();
    if n <= MAX_DRAWN_POINTS {
        return (0..n).collect();
    }
    let bins = MAX_DRAWN_POINTS / 2;
    // (index of the lowest, index of the highest, their y) per bin.
    let mut ends: Vec<Option<(usize, f64, usize, f64)>> = vec![None; bins];
    for (i, (x, y)) in points.enumerate() {
        let b = ((x * bins as f64) as usize).min(bins - 1);
        let e = ends[b].get_or_insert((i, y, i, y));
        if y < e.1 {
            (e.0, e.1) = (i, y);
        }
        if y > e.3 {
            (e.2, e.3) = (i, y);
        }
    }
    let mut keep: Vec<usize> = ends
        .into_iter()
        .flatten()
        .flat_map(|(a, _, b, _)| [a, b])
        .collect();
    keep.sort_unstable();
    keep.dedup();
    keep
}

/// The colour of the data and their error bars.
const DATA_INK: plotters::style::RGBColor = plotters::style::RGBColor(20, 20, 20);

/// Where a fit figure puts the data: display scales, and the data's x extent (for the bins of
/// the points drawn, the caps of the error bars and the residuals' zero line).
struct FitAxes {
    /// The swept variable's display value per SI unit (the humidity in %, R in nm, …).
    x_scale: f64,
    /// The observable's display value per SI unit: −F in nN (tension up), distances in nm.
    y_scale: f64,
    /// A logarithmic x axis.
    log_x: bool,
    /// The data's smallest x (display units).
    lo: f64,
    /// The data's largest x (display units).
    hi: f64,
}

impl FitAxes {
    /// The axes of `study`'s data, its swept variable shown `x_scale` times its SI value.
    fn new(study: &FitStudy, x_scale: f64, log_x: bool) -> Self {
        let y_scale = if study.observable.is_force() {
            -1e9
        } else {
            1e9
        };
        let (lo, hi) = study
            .data
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), d| {
                (a.min(d.at * x_scale), b.max(d.at * x_scale))
            });
        Self {
            x_scale,
            y_scale,
            log_x,
            lo,
            hi,
        }
    }

    /// Whether x is drawn on a logarithmic scale (a log axis and positive data).
    fn log(&self) -> bool {
        self.log_x && self.lo > 0.0
    }

    /// Where `x` (display units) lies across the data, from 0 to 1 (in log x on a log scale).
    fn bin(&self, x: f64) -> f64 {
        let (lo, hi) = (self.lo, self.hi);
        if self.log() {
            (x.ln() - lo.ln()) / (hi.ln() - lo.ln()).max(f64::MIN_POSITIVE)
        } else {
            (x - lo) / (hi - lo).max(f64::MIN_POSITIVE)
        }
    }

    /// Half the width of an error bar's caps (display units); none on a logarithmic scale.
    fn cap(&self) -> f64 {
        let (lo, hi) = (self.lo, self.hi);
        if self.log() {
            0.0
        } else {
            0.006 * (hi - lo).max(hi.abs() * 1e-3).max(1e-300)
        }
    }
}

/// The x axis of a fit figure against `sweep`: the display value per SI unit, and its label.
fn fit_x_axis(sweep: crate::models::Sweep) -> (f64, String) {
    use crate::models::Sweep;
    match sweep {
        Sweep::RelativeHumidity => (100.0, "relative humidity (%)".to_string()),
        Sweep::ContactAngle => (1.0, "contact angle θ (°)".to_string()),
        Sweep::Radius => (1e9, "radius R (nm)".to_string()),
        Sweep::YoungsModulus => (1e-9, "Young's modulus E (GPa)".to_string()),
        Sweep::Stiffness => (1.0, "stiffness (N/m)".to_string()),
    }
}

/// The y axis label of a fit figure's data panel.
fn fit_y_label(observable: Observable) -> String {
    match observable {
        Observable::FixedLoad => "pull-off force −F† (nN)".to_string(),
        Observable::FixedGrips => "rupture distance −δ†† (nm)".to_string(),
        Observable::Spring {
            stiffness,
            quantity: SpringQuantity::JumpForce,
        } => format!("jump force −F at k = {stiffness} N/m (nN)"),
        Observable::Spring {
            stiffness,
            quantity: SpringQuantity::SnapOffDistance,
        } => format!("snap-off distance at k = {stiffness} N/m (nm)"),
        Observable::Spring {
            stiffness,
            quantity: SpringQuantity::ForceCurve,
        } => format!("force at k = {stiffness} N/m (nN)"),
    }
}

/// A line in the data's ink, 1 px wide.
fn ink_line(label: Option<String>, points: Vec<(f64, f64)>) -> Series {
    Series {
        label,
        points,
        color: DATA_INK,
        dashed: false,
        width: 1,
    }
}

/// The figure of a fit plot: data with error bars and each model's fitted curve above, the
/// weighted residuals below. Forces in nN (tension up: −F), distances in nm.
pub(crate) fn fit_figure(
    scene: &Scene,
    fits: &[(usize, usize, &FitRun)],
    study_index: usize,
    file: &str,
    title: &str,
    log_x: bool,
) -> Option<Figure> {
    let crate::scene::Study::Fit(study) = &scene.studies[study_index] else {
        return None;
    };
    let (x_scale, x_label) = fit_x_axis(study.sweep);
    let axes = FitAxes::new(study, x_scale, log_x);
    let weighted = study.data.iter().all(|d| d.sigma.is_some());
    let mut top = Panel {
        x_label: x_label.clone(),
        y_label: fit_y_label(study.observable),
        log_x,
        ..Panel::default()
    };
    let mut bottom = Panel {
        x_label,
        y_label: if weighted {
            "residual (y − f)/σ".into()
        } else if study.observable.is_force() {
            "residual y − f (nN)".into()
        } else {
            "residual y − f (nm)".into()
        },
        log_x,
        ..Panel::default()
    };
    push_data(&mut top, study, &axes);
    // Each model's curve and residuals (weighted, or in display units).
    let residual_scale = if weighted { 1.0 } else { axes.y_scale.abs() };
    for &(_, m, run) in fits.iter().filter(|f| f.0 == study_index) {
        let model = &scene.models[m];
        let color = super::figures::rgb(model.colour());
        push_fitted_curve(&mut top, &model.label(), color, run, &axes);
        push_residuals(
            &mut bottom,
            color,
            study,
            &run.result,
            &axes,
            residual_scale,
        );
    }
    bottom.series.push(Series {
        label: None,
        points: vec![(axes.lo, 0.0), (axes.hi, 0.0)],
        color: super::plot::LOCUS_GREY,
        dashed: true,
        width: 1,
    });
    Some(Figure {
        file: file.to_string(),
        title: if title.is_empty() {
            format!("{}: fit to {}", scene.name, study.source)
        } else {
            title.to_string()
        },
        panels: vec![top, bottom],
        width: 900,
        panel_height: 380,
    })
}

/// The data with ±σ bars (of a large data set, those that bound each sliver of x: what a
/// reader can see; every point stays in the CSV), and their legend entry.
fn push_data(top: &mut Panel, study: &FitStudy, axes: &FitAxes) {
    let (x_scale, y_scale) = (axes.x_scale, axes.y_scale);
    let cap = axes.cap();
    let shown = drawn(
        study
            .data
            .iter()
            .map(|d| (axes.bin(d.at * x_scale), d.value * y_scale)),
    );
    for d in shown.iter().map(|&i| &study.data[i]) {
        let (x, y) = (d.at * x_scale, d.value * y_scale);
        if let Some(s) = d.sigma {
            let s = s * y_scale.abs();
            top.series
                .push(ink_line(None, vec![(x, y - s), (x, y + s)]));
            if cap > 0.0 {
                for end in [y - s, y + s] {
                    top.series
                        .push(ink_line(None, vec![(x - cap, end), (x + cap, end)]));
                }
            }
        }
        top.markers.push(Marker {
            x,
            y,
            label: String::new(),
            color: DATA_INK,
            ring: true,
        });
    }
    let label = if shown.len() < study.data.len() {
        format!(
            "data ({} points; the {} that bound each x-bin drawn)",
            study.data.len(),
            shown.len()
        )
    } else {
        format!("data ({} points)", study.data.len())
    };
    top.series.push(ink_line(Some(label), Vec::new()));
}

/// A model's fitted curve, its legend giving the parameters (± their standard errors), χ²/dof
/// and AIC.
fn push_fitted_curve(
    top: &mut Panel,
    label: &str,
    color: plotters::style::RGBColor,
    FitRun { result, curve, .. }: &FitRun,
    axes: &FitAxes,
) {
    let values = result
        .parameters
        .iter()
        .map(|p| {
            let (symbol, scale, unit) = display(p.parameter);
            let se = if p.standard_error.is_finite() {
                format!(" ± {}", short(p.standard_error * scale))
            } else {
                String::new()
            };
            format!("{symbol} = {}{se}{unit}", short(p.value * scale))
        })
        .collect::<Vec<_>>()
        .join(", ");
    top.series.push(Series {
        label: Some(format!(
            "{label}: {values}; χ²/dof {}, AIC {}",
            if result.reduced_chi_square.is_finite() {
                short(result.reduced_chi_square)
            } else {
                "–".into()
            },
            short(result.aic)
        )),
        points: curve
            .iter()
            .flatten()
            .map(|&(x, y)| (x * axes.x_scale, y * axes.y_scale))
            .collect(),
        color,
        dashed: false,
        width: 2,
    });
}

/// A model's residuals, `scale`d, as dots (of a large data set, those that bound each x-bin).
fn push_residuals(
    bottom: &mut Panel,
    color: plotters::style::RGBColor,
    study: &FitStudy,
    result: &FitResult,
    axes: &FitAxes,
    scale: f64,
) {
    let residuals = drawn(
        study
            .data
            .iter()
            .zip(&result.residuals)
            .map(|(d, &r)| (axes.bin(d.at * axes.x_scale), r)),
    );
    for i in residuals {
        let (d, res) = (&study.data[i], result.residuals[i]);
        bottom.markers.push(Marker {
            x: d.at * axes.x_scale,
            y: res * scale,
            label: String::new(),
            color,
            ring: false,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_data_sets_draw_each_bins_extremes_only() {
        // Few points: all of them, in order.
        let few: Vec<(f64, f64)> = (0..10).map(|i| (i as f64 / 9.0, i as f64)).collect();
        assert_eq!(drawn(few.into_iter()), (0..10).collect::<Vec<_>>());
        // 100,000 points on a sine with one outlier: at most MAX_DRAWN_POINTS drawn, the global
        // extremes and the outlier among them.
        let n = 100_000;
        let mut many: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let x = i as f64 / (n - 1) as f64;
                (x, (40.0 * x).sin())
            })
            .collect();
        many[51_234].1 = 7.0;
        let kept = drawn(many.clone().into_iter());
        assert!(kept.len() <= MAX_DRAWN_POINTS && kept.len() > MAX_DRAWN_POINTS / 2);
        assert!(kept.windows(2).all(|w| w[0] < w[1]));
        assert!(kept.contains(&51_234));
        let (lo, hi) = kept
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &i| {
                (a.min(many[i].1), b.max(many[i].1))
            });
        assert!(lo < -0.9999 && hi == 7.0, "{lo} {hi}");
    }
}
