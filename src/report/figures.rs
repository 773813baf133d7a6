//! The figures a scene asks for, built from its runs: paths, pull-offs against the swept
//! parameter, and gap profiles.

use plotters::style::RGBColor;

use crate::models::{Control, SiPoint, SiState, SpringPulloff, Sweep};
use crate::scene::file::PanelFile;
use crate::scene::{Plot, ProfileRun, Quantity, RunData, RunRecord, Scene, Study};

use super::plot::{self, Figure, Marker, Panel, Series};
use super::style::{Look, Rgb};

const NANO: f64 = 1e9;

/// The fixed-grips pull-off locus on path plots (the fixed-load one is [`plot::LOCUS_GREY`]): a
/// pink that is none of the models' colours nor in the humidities' viridis.
const GRIPS_LOCUS_PINK: RGBColor = RGBColor(227, 119, 194);

/// A missing point: the plot breaks its polyline there.
const GAP: (f64, f64) = (f64::NAN, f64::NAN);

pub(super) fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// The ink of model `m` in plots that compare models: the main model's (the first) near-black,
/// the others their own `colour`.
fn model_ink(m: usize, colour: Rgb) -> RGBColor {
    if m == 0 {
        plot::MAIN_INK
    } else {
        rgb(colour)
    }
}

/// A relative humidity in legends ("35 %").
pub fn percent(rh: f64) -> String {
    let p = rh * 100.0;
    let s = format!("{p:.3}");
    format!("{} %", s.trim_end_matches('0').trim_end_matches('.'))
}

/// A quantity in display units (nN, nm).
fn display(q: Quantity, s: &SiState) -> Option<f64> {
    Some(match q {
        Quantity::Force => s.force * NANO,
        Quantity::ContactRadius => s.contact_radius * NANO,
        Quantity::Approach => s.approach * NANO,
        Quantity::MeniscusRadius => s.meniscus_radius? * NANO,
    })
}

fn axis_label(q: Quantity) -> &'static str {
    match q {
        Quantity::Force => "applied load F (nN)",
        Quantity::ContactRadius => "contact radius a (nm)",
        Quantity::Approach => "approach δ (nm)",
        Quantity::MeniscusRadius => "meniscus radius a₁ (nm)",
    }
}

/// The pull-off values of one model at one value of a parameter (by default the humidity).
#[derive(Clone, Debug, PartialEq)]
pub struct PulloffRecord {
    /// Index of the model in the scene.
    pub model: usize,
    /// The parameter the pull-offs are taken against (by default the humidity).
    pub sweep: Sweep,
    /// The parameter's value (SI; θ in degrees, RH a fraction).
    pub value: f64,
    /// Under fixed load.
    pub fixed_load: Option<SiState>,
    /// Under fixed grips.
    pub fixed_grips: Option<SiState>,
    /// z* there (m).
    pub meniscus_height: f64,
    /// From a `pulloff_locus` study (else from `pulloff` runs).
    pub from_locus: bool,
    /// The jumps under the springs of the study (or the locus's one spring).
    pub springs: Vec<SpringPulloff>,
}

/// What the figures read from a scene's runs.
#[derive(Default)]
pub struct View<'a> {
    /// (model, RH, run, study index) of the path studies' successful runs.
    pub paths: Vec<(usize, f64, &'a crate::models::Run, usize)>,
    /// (model, RH, cycle) of the force-curve studies' successful runs, one per spring.
    pub force_curves: Vec<(usize, f64, &'a crate::models::ForceCurve)>,
    /// Pull-off values of pull-off and locus studies.
    pub pulloffs: Vec<PulloffRecord>,
    /// The main model's pull-off loci for path plots.
    pub loci: Vec<PulloffRecord>,
    /// (model, RH, profile) of the profile study.
    pub profiles: Vec<(usize, f64, &'a ProfileRun)>,
    /// (study index, model, fit) of the fit studies' successful runs.
    pub fits: Vec<(usize, usize, &'a crate::scene::FitRun)>,
}

impl<'a> View<'a> {
    /// The view of `records`.
    pub fn new(scene: &Scene, records: &'a [RunRecord]) -> Self {
        let mut v = View::default();
        for r in records {
            let Ok(data) = &r.result else { continue };
            let study = r.study.map(|i| &scene.studies[i]);
            match (study, data) {
                (Some(Study::Path { .. }), RunData::Trace(run)) => {
                    if let (Some(rh), Some(i)) = (r.relative_humidity, r.study) {
                        v.paths.push((r.model, rh, run, i));
                    }
                }
                (Some(Study::ForceCurve { .. }), RunData::Trace(run)) => {
                    if let Some(rh) = r.relative_humidity {
                        for f in &run.force_curves {
                            v.force_curves.push((r.model, rh, f));
                        }
                    }
                }
                (Some(Study::Pulloff { .. }), RunData::Trace(run)) => {
                    if let Some(rh) = r.relative_humidity {
                        v.pulloffs.push(PulloffRecord {
                            model: r.model,
                            sweep: Sweep::RelativeHumidity,
                            value: rh,
                            fixed_load: run.pulloffs.fixed_load,
                            fixed_grips: run.pulloffs.fixed_grips,
                            meniscus_height: run.derived.meniscus_height,
                            from_locus: false,
                            springs: run.springs.clone(),
                        });
                    }
                }
                (Some(Study::PulloffLocus { .. }) | None, RunData::Locus(l)) => {
                    let sweep = match study {
                        Some(Study::PulloffLocus { sweep, .. }) => *sweep,
                        _ => Sweep::RelativeHumidity,
                    };
                    let out = if study.is_some() {
                        &mut v.pulloffs
                    } else {
                        &mut v.loci
                    };
                    for (e, _) in l.points() {
                        out.push(PulloffRecord {
                            model: r.model,
                            sweep,
                            value: e.value,
                            fixed_load: e.pulloffs.fixed_load,
                            fixed_grips: e.pulloffs.fixed_grips,
                            meniscus_height: e.derived.meniscus_height,
                            from_locus: true,
                            springs: e.spring.iter().cloned().collect(),
                        });
                    }
                }
                (Some(Study::Fit(_)), RunData::Fit(f)) => {
                    if let Some(i) = r.study {
                        v.fits.push((i, r.model, f));
                    }
                }
                (Some(Study::Profile { .. }), RunData::Profile(p)) => {
                    if let Some(rh) = r.relative_humidity {
                        v.profiles.push((r.model, rh, p));
                    }
                }
                _ => {}
            }
        }
        v
    }
}

/// The figure of a path plot.
pub(crate) fn path_figure(scene: &Scene, plot: &Plot, view: &View<'_>) -> Option<Figure> {
    let Plot::Path {
        x,
        y,
        file,
        title,
        fixed_load_locus,
        fixed_grips_locus,
        x_range,
        y_range,
        unstable,
        ..
    } = plot
    else {
        return None;
    };
    let main = &scene.models[0];
    let point = |s: &SiState| Some((display(*x, s)?, display(*y, s)?));
    let mut panel = Panel {
        x_label: axis_label(*x).into(),
        y_label: axis_label(*y).into(),
        x_range: x_range.map(|r| (r[0] * NANO, r[1] * NANO)),
        y_range: y_range.map(|r| (r[0] * NANO, r[1] * NANO)),
        ..Panel::default()
    };
    let mains: Vec<_> = view.paths.iter().filter(|p| p.0 == 0).collect();
    let ranges = (panel.x_range, panel.y_range);
    let drawn =
        |points: &[&SiPoint], whole: &[SiPoint]| dense_path(points, whole, (*x, *y), ranges);
    for (i, &&(_, rh, run, _)) in mains.iter().enumerate() {
        let color = plot::family_color(i, mains.len());
        for (k, (stable, segment)) in segments(&run.points, *unstable).into_iter().enumerate() {
            panel.series.push(Series {
                label: (k == 0).then(|| format!("{}, RH = {}", main.label(), percent(rh))),
                points: drawn(&segment, &run.points),
                color,
                dashed: !stable,
                width: 2,
            });
        }
        for l in &run.landmarks {
            if let Some((mx, my)) = point(&l.state) {
                panel.markers.push(Marker {
                    x: mx,
                    y: my,
                    label: if i == 0 {
                        l.label.to_string()
                    } else {
                        String::new()
                    },
                    color: plot::family_color(i, mains.len()),
                    ring: false,
                });
            }
        }
    }
    let mut labelled = Vec::new();
    for &(m, _, run, _) in view.paths.iter().filter(|p| p.0 != 0) {
        let model = &scene.models[m];
        let first = !labelled.contains(&m);
        labelled.push(m);
        panel.series.push(Series {
            label: first.then(|| model.label()),
            points: drawn(&run.points.iter().collect::<Vec<_>>(), &run.points),
            color: rgb(model.colour()),
            dashed: true,
            width: 2,
        });
        for l in run.landmarks.iter().filter(|l| l.label != "A") {
            if let Some((mx, my)) = point(&l.state) {
                panel.markers.push(Marker {
                    x: mx,
                    y: my,
                    label: if first {
                        l.label.to_string()
                    } else {
                        String::new()
                    },
                    color: rgb(model.colour()),
                    ring: true,
                });
            }
        }
    }
    // The two loci in colours of their own, so that the legend tells them apart.
    let locus = |pick, label, color| locus_series(&view.loci, (*x, *y), pick, label, color);
    if *fixed_load_locus {
        let label = "fixed-load pull-off locus (C)";
        panel
            .series
            .push(locus(|r| r.fixed_load, label, plot::LOCUS_GREY));
    }
    if *fixed_grips_locus {
        let label = "fixed-grips pull-off locus (H)";
        panel
            .series
            .push(locus(|r| r.fixed_grips, label, GRIPS_LOCUS_PINK));
    }
    Some(Figure {
        file: file.clone(),
        title: title.clone(),
        panels: vec![panel],
        width: 1000,
        panel_height: 720,
    })
}

/// A pull-off locus of a path plot of `x` and `y` in `color`: the state `pick` reads off each of
/// `loci`, broken where the pull-off does not exist (a NaN point: no line across the gap).
fn locus_series(
    loci: &[PulloffRecord],
    (x, y): (Quantity, Quantity),
    pick: fn(&PulloffRecord) -> Option<SiState>,
    label: &str,
    color: RGBColor,
) -> Series {
    let point = |s: &SiState| Some((display(x, s)?, display(y, s)?));
    Series {
        label: Some(label.to_string()),
        points: loci
            .iter()
            .map(|r| pick(r).and_then(|s| point(&s)).unwrap_or(GAP))
            .collect(),
        color,
        dashed: false,
        width: 3,
    }
}

/// An axis range (display units).
type Range = (f64, f64);

/// How far (as a fraction of the plotted range) a drawn chord may stray from the path: a quarter
/// of a pixel of a plot about 600 px across.
const CHORD_TOLERANCE: f64 = 1.0 / 2400.0;

/// The points of a path drawn on axes `(x, y)` (display units): each stored point, and between
/// two neighbours on one chart as many points of the engine's cubic interpolant
/// ([`SiPoint::between`]) as keep every chord within [`CHORD_TOLERANCE`] of the plotted range
/// (the panel's `ranges` where set, else the extent of the whole path `whole` the points are part
/// of) of the interpolant. How far one chord strays, d, is the interpolant's largest distance from
/// it at a quarter, half and three quarters of the way (an inflection inside the step leaves the
/// half-way point near the chord); a chord's sagitta goes as the square of its length, so the step
/// is cut into n = ⌈√(d/tolerance)⌉ pieces (at most 32).
fn dense_path(
    points: &[&SiPoint],
    whole: &[SiPoint],
    (x, y): (Quantity, Quantity),
    ranges: (Option<Range>, Option<Range>),
) -> Vec<(f64, f64)> {
    let at = |s: &SiState| Some((display(x, s)?, display(y, s)?));
    let extent = |range: Option<Range>, pick: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = range.unwrap_or_else(|| {
            whole
                .iter()
                .filter_map(|p| at(&p.state))
                .map(|p| pick(&p))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                })
        });
        let e = (hi - lo).abs();
        if e > 0.0 && e.is_finite() {
            e
        } else {
            1.0
        }
    };
    let (ex, ey) = (extent(ranges.0, |p| p.0), extent(ranges.1, |p| p.1));
    let shown: Vec<Option<(f64, f64)>> = points.iter().map(|p| at(&p.state)).collect();
    let mut out = Vec::with_capacity(points.len());
    for (i, (p, here)) in points.iter().zip(&shown).enumerate() {
        let Some(here) = *here else { continue };
        out.push(here);
        let (Some(q), Some(Some(there))) = (points.get(i + 1), shown.get(i + 1)) else {
            continue;
        };
        // The chord in plotted-range units, and the interpolant's distance from its line.
        let (cx, cy) = ((there.0 - here.0) / ex, (there.1 - here.1) / ey);
        let chord = cx.hypot(cy);
        let off = |t: f64| {
            let m = p.between(q, t).and_then(|s| at(&s))?;
            let (mx, my) = ((m.0 - here.0) / ex, (m.1 - here.1) / ey);
            Some(if chord > 0.0 {
                (mx * cy - my * cx).abs() / chord
            } else {
                mx.hypot(my)
            })
        };
        let Some(stray) = [0.25, 0.5, 0.75]
            .into_iter()
            .map(off)
            .try_fold(0.0_f64, |d, o| o.map(|o| d.max(o)))
        else {
            continue;
        };
        let n = (stray / CHORD_TOLERANCE).sqrt().ceil().clamp(1.0, 32.0) as usize;
        out.extend((1..n).filter_map(|k| p.between(q, k as f64 / n as f64).and_then(|s| at(&s))));
    }
    out
}

/// A path cut where its stability under `control` changes: (stable, points), consecutive pieces
/// sharing their boundary point. One stable piece when `control` is `None`.
fn segments(points: &[SiPoint], control: Option<Control>) -> Vec<(bool, Vec<&SiPoint>)> {
    let Some(control) = control else {
        return vec![(true, points.iter().collect())];
    };
    let mut out: Vec<(bool, Vec<&SiPoint>)> = Vec::new();
    for p in points {
        let stable = p.stable_under(control);
        match out.last_mut() {
            Some((s, seg)) if *s == stable => seg.push(p),
            Some((_, seg)) => {
                let boundary = seg.last().copied();
                let mut next = Vec::new();
                next.extend(boundary);
                next.push(p);
                out.push((stable, next));
            }
            None => out.push((stable, vec![p])),
        }
    }
    out
}

/// A value read off a pull-off record for a curve.
type Pick = fn(&PulloffRecord) -> Option<f64>;

/// The figure of a pull-off plot: one panel each against RH.
pub(crate) fn pulloff_figure(scene: &Scene, plot: &Plot, view: &View<'_>) -> Option<Figure> {
    let Plot::Pulloff {
        file,
        title,
        panels,
        film_threshold,
        parameter,
    } = plot
    else {
        return None;
    };
    let sweep = plotted_sweep(*parameter, view);
    let figure_panels = panels
        .iter()
        .map(|&kind| pulloff_panel(scene, view, kind, sweep, *film_threshold))
        .collect();
    Some(Figure {
        file: file.clone(),
        title: title.clone(),
        panels: figure_panels,
        width: 1000,
        panel_height: 460,
    })
}

/// The one parameter of a pull-off plot: the plot's, else that of the first record (a locus
/// study's, else the humidity).
fn plotted_sweep(parameter: Option<Sweep>, view: &View<'_>) -> Sweep {
    parameter.unwrap_or_else(|| {
        view.pulloffs
            .iter()
            .find(|r| r.from_locus)
            .or(view.pulloffs.first())
            .map_or(Sweep::RelativeHumidity, |r| r.sweep)
    })
}

/// The x axis of a pull-off plot against `sweep`: its label, and a value in its display units.
fn sweep_axis(sweep: Sweep) -> (&'static str, fn(f64) -> f64) {
    match sweep {
        Sweep::RelativeHumidity => ("relative humidity RH (%)", |v| v * 100.0),
        Sweep::YoungsModulus => ("Young's modulus E (GPa)", |v| v * 1e-9),
        Sweep::Radius => ("sphere radius R (nm)", |v| v * NANO),
        Sweep::ContactAngle => ("contact angle θ (°)", |v| v),
        Sweep::Stiffness => ("spring stiffness k (N/m)", |v| v),
    }
}

/// The y axis label of a pull-off panel.
fn pulloff_y_label(kind: PanelFile) -> &'static str {
    match kind {
        PanelFile::Force => "pull-off tension −F† (nN)",
        PanelFile::ContactRadius => "contact radius at pull-off a† (nm)",
        PanelFile::Approach => "approach at pull-off δ†, δ†† (nm)",
        PanelFile::FixedLoadApproach => "approach at fixed-load pull-off δ† (nm)",
        PanelFile::RuptureDistance => "bridge rupture distance −δ†† (nm)",
        PanelFile::SpringForce => "tension just before the jump −F (nN)",
    }
}

/// A curve of a pull-off panel: its legend's suffix to the model's label, whether it is
/// dashed, and its value read off each record.
type Curve = (String, bool, Pick);

/// The curves a pull-off panel draws of a model (besides the springs' jumps).
fn pulloff_curves(kind: PanelFile) -> Vec<Curve> {
    match kind {
        PanelFile::Force => {
            vec![(String::new(), false, |r| Some(-r.fixed_load?.force * NANO))]
        }
        PanelFile::ContactRadius => vec![(String::new(), false, |r| {
            Some(r.fixed_load?.contact_radius * NANO)
        })],
        PanelFile::Approach => vec![
            (" δ† (fixed load)".into(), false, |r| {
                Some(r.fixed_load?.approach * NANO)
            }),
            (" δ†† (fixed grips)".into(), true, |r| {
                Some(r.fixed_grips?.approach * NANO)
            }),
        ],
        PanelFile::FixedLoadApproach => vec![(String::new(), false, |r| {
            Some(r.fixed_load?.approach * NANO)
        })],
        PanelFile::RuptureDistance => vec![(String::new(), false, |r| {
            Some(-r.fixed_grips?.approach * NANO)
        })],
        PanelFile::SpringForce => vec![
            (", fixed load".into(), false, |r| {
                Some(-r.fixed_load?.force * NANO)
            }),
            (", fixed grips".into(), true, |r| {
                Some(-r.fixed_grips?.force * NANO)
            }),
        ],
    }
}

/// One model's pull-off records against a plot's parameter, and how its curves are drawn.
struct ModelRows<'v> {
    /// The model's label in legends.
    label: String,
    /// Whether it is the scene's main model (the first).
    is_main: bool,
    /// Its records against the parameter, by the parameter's value: a locus study's where it
    /// has one, else its pull-off runs'.
    rows: Vec<&'v PulloffRecord>,
    /// Its colour: the main model's ink, else the model's own.
    color: RGBColor,
    /// Its line width: compared models a little wider, so that where the main model's curve
    /// (drawn on top) coincides with theirs both still show.
    width: u32,
}

impl<'v> ModelRows<'v> {
    /// Model `m` of `scene` in `view`, against `sweep`.
    fn new(scene: &Scene, view: &'v View<'_>, m: usize, sweep: Sweep) -> Self {
        let model = &scene.models[m];
        let is_main = m == 0;
        let of_model = |r: &&PulloffRecord| r.model == m && r.sweep == sweep;
        let has_locus = view.pulloffs.iter().filter(of_model).any(|r| r.from_locus);
        let mut rows: Vec<&PulloffRecord> = view
            .pulloffs
            .iter()
            .filter(of_model)
            .filter(|r| r.from_locus == has_locus)
            .collect();
        rows.sort_by(|a, b| a.value.total_cmp(&b.value));
        Self {
            label: model.label(),
            is_main,
            rows,
            color: model_ink(m, model.colour()),
            width: if is_main { 2 } else { 3 },
        }
    }
}

/// One panel of a pull-off plot: each model's curves against `sweep`, the main model's drawn
/// again on top.
fn pulloff_panel(
    scene: &Scene,
    view: &View<'_>,
    kind: PanelFile,
    sweep: Sweep,
    film_threshold: Option<f64>,
) -> Panel {
    let (x_label, x_of) = sweep_axis(sweep);
    let mut panel = Panel {
        x_label: x_label.into(),
        y_label: pulloff_y_label(kind).into(),
        ..Panel::default()
    };
    for m in 0..scene.models.len() {
        let model = ModelRows::new(scene, view, m, sweep);
        let curves = pulloff_curves(kind);
        // Compare models: their fixed-load pull-off only, so that the springs stay readable
        // (against the stiffness, each model's one jump curve).
        let curves = if kind == PanelFile::SpringForce && !model.is_main {
            curves.into_iter().take(1).collect()
        } else {
            curves
        };
        if kind == PanelFile::SpringForce && (model.is_main || sweep == Sweep::Stiffness) {
            push_spring_curves(&mut panel, &model, sweep, x_of);
        }
        for curve in curves {
            push_curve(&mut panel, &model, curve, x_of, film_threshold);
        }
        if model.is_main {
            // The main model's curves are drawn again over the compared models' (which
            // may coincide with them, e.g. DMT and Maugis–Dugdale at high humidity).
            panel.on_top = panel.series.len();
        }
    }
    set_log_axes(&mut panel, kind, sweep);
    panel
}

/// A pull-off panel's axes made logarithmic where its values span over two decades: x against
/// any parameter but the humidity, y of the rupture distance.
fn set_log_axes(panel: &mut Panel, kind: PanelFile, sweep: Sweep) {
    let xs: Vec<f64> = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .collect();
    let (x_lo, x_hi) = xs.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
        (lo.min(x), hi.max(x))
    });
    panel.log_x = sweep != Sweep::RelativeHumidity && x_lo > 0.0 && x_hi / x_lo > 100.0;
    if kind == PanelFile::RuptureDistance {
        let ys: Vec<f64> = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .collect();
        let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ys.iter().copied().fold(0.0, f64::max);
        panel.log_y = lo > 0.0 && hi / lo > 100.0;
    }
}

/// The tension just before the jump under each spring of the study, one curve per spring in
/// its order (a gap where the spring has no jump); the main model's in distinct colours.
fn push_spring_curves(
    panel: &mut Panel,
    model: &ModelRows<'_>,
    sweep: Sweep,
    x_of: fn(f64) -> f64,
) {
    let rows = &model.rows;
    let count = rows.iter().map(|r| r.springs.len()).max().unwrap_or(0);
    for j in 0..count {
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .map(|r| {
                let jump = r.springs.get(j).and_then(|s| s.jump);
                jump.map_or(GAP, |s| (x_of(r.value), -s.force * NANO))
            })
            .collect();
        let k = rows
            .iter()
            .find_map(|r| r.springs.get(j))
            .map(|s| s.stiffness);
        if let (true, Some(k)) = (pts.iter().any(|p| p.0.is_finite()), k) {
            let label = if sweep == Sweep::Stiffness {
                format!("{}, under the spring", model.label)
            } else {
                format!("{}, k = {} N/m", model.label, fmt_k(k))
            };
            panel.series.push(Series {
                label: Some(label),
                points: pts,
                color: if model.is_main {
                    plot::distinct_color(j)
                } else {
                    model.color
                },
                dashed: !model.is_main,
                width: model.width,
            });
        }
    }
}

/// A model's curve of `value` against the parameter, skipped where it exists nowhere; the
/// main model's split at the film threshold, if the plot has one.
fn push_curve(
    panel: &mut Panel,
    model: &ModelRows<'_>,
    (suffix, dashed, value): Curve,
    x_of: fn(f64) -> f64,
    film_threshold: Option<f64>,
) {
    // (x, value, z* ≥ h_m), the value NaN where it does not exist (a gap).
    let pts: Vec<(f64, f64, bool)> = model
        .rows
        .iter()
        .map(|r| {
            let valid = film_threshold.is_none_or(|h| r.meniscus_height >= h);
            (x_of(r.value), value(r).unwrap_or(f64::NAN), valid)
        })
        .collect();
    if pts.iter().all(|p| p.1.is_nan()) {
        return;
    }
    let label = format!("{}{suffix}", model.label);
    let color = model.color;
    if !(model.is_main && film_threshold.is_some()) {
        panel.series.push(Series {
            label: Some(label),
            points: pts.iter().map(|p| (p.0, p.1)).collect(),
            color,
            dashed: dashed || !model.is_main,
            width: model.width,
        });
        return;
    }
    // Solid where a meniscus can form (z* ≥ h_m), dashed below, meeting at each change (the
    // solid piece starts or ends at its neighbour below); each of them broken where the other
    // is drawn.
    let (above, below) = film_split(&pts);
    if above.iter().any(|p| p.0.is_finite()) {
        panel.series.push(Series {
            label: Some(format!("{label} (z* ≥ h_m)")),
            points: above,
            color,
            dashed,
            width: 2,
        });
    }
    if below.iter().any(|p| p.0.is_finite()) {
        panel.series.push(Series {
            label: Some(format!("{label} (z* < h_m: no meniscus)")),
            points: below,
            color,
            dashed: true,
            width: 2,
        });
    }
}

/// A curve's points in display units.
type Polyline = Vec<(f64, f64)>;

/// A curve's points (x, y, z* ≥ h_m) as the solid part (z* ≥ h_m) and the dashed part
/// (below), each NaN where the other is drawn, sharing a point at each change so that the
/// curve stays continuous. Missing values (NaN y) stay gaps in both.
fn film_split(pts: &[(f64, f64, bool)]) -> (Polyline, Polyline) {
    let ok = |i: usize| pts.get(i).is_some_and(|p| p.1.is_finite());
    let above = (0..pts.len())
        .map(|i| {
            let p = pts[i];
            // A point below joins the solid part where its neighbour is above.
            let joins = |j: Option<usize>| j.is_some_and(|j| ok(j) && pts[j].2);
            let keep = p.2 || joins(i.checked_sub(1)) || joins(Some(i + 1));
            if keep && ok(i) {
                (p.0, p.1)
            } else {
                GAP
            }
        })
        .collect();
    let below = pts
        .iter()
        .map(|p| {
            if !p.2 && p.1.is_finite() {
                (p.0, p.1)
            } else {
                GAP
            }
        })
        .collect();
    (above, below)
}

/// A profile's points (r, z) in nm.
fn profile_points(p: &ProfileRun) -> Polyline {
    p.points
        .iter()
        .map(|&(r, z)| (r * NANO, z * NANO))
        .collect()
}

/// The figure of a profile plot.
pub(crate) fn profile_figure(scene: &Scene, plot: &Plot, view: &View<'_>) -> Option<Figure> {
    let Plot::Profile {
        file,
        title,
        film_line,
        y_range,
    } = plot
    else {
        return None;
    };
    let main = &scene.models[0];
    let mut panel = Panel {
        x_label: "radius r (nm)".into(),
        y_label: "gap z(r) (nm)".into(),
        y_range: y_range.map(|r| (r[0] * NANO, r[1] * NANO)),
        ..Panel::default()
    };
    let mains: Vec<_> = view.profiles.iter().filter(|p| p.0 == 0).collect();
    for (i, &&(_, rh, p)) in mains.iter().enumerate() {
        let color = plot::family_color(i, mains.len());
        panel.series.push(Series {
            label: Some(format!("{}, RH = {}", main.label(), percent(rh))),
            points: profile_points(p),
            color,
            dashed: false,
            width: 2,
        });
        let r_end = p.points.last().map_or(0.0, |q| q.0);
        let zone = p
            .profile
            .zone_radius
            .map(|z| p.profile.derived.units.length_si(z));
        if let Some(c) = zone.filter(|&c| c <= r_end) {
            let z = p
                .points
                .iter()
                .min_by(|a, b| (a.0 - c).abs().total_cmp(&(b.0 - c).abs()))
                .map(|q| q.1)
                .unwrap_or(0.0);
            panel.markers.push(Marker {
                x: c * NANO,
                y: z * NANO,
                label: if i == 0 {
                    main.zone_label().into()
                } else {
                    String::new()
                },
                color,
                ring: true,
            });
        }
    }
    let mut labelled = Vec::new();
    for &(m, _, p) in view.profiles.iter().filter(|p| p.0 != 0) {
        let model = &scene.models[m];
        let first = !labelled.contains(&m);
        labelled.push(m);
        panel.series.push(Series {
            label: first.then(|| format!("{} limit", model.label())),
            points: profile_points(p),
            color: rgb(model.colour()),
            dashed: true,
            width: 2,
        });
    }
    if let Some(h) = film_line {
        let r_max = view
            .profiles
            .iter()
            .flat_map(|p| p.2.points.last().map(|q| q.0))
            .fold(0.0, f64::max);
        panel.series.push(Series {
            label: Some(format!("water film h_m = {:.2} nm", h * NANO)),
            points: vec![(0.0, h * NANO), (r_max * NANO, h * NANO)],
            color: plot::LOCUS_GREY,
            dashed: true,
            width: 2,
        });
    }
    Some(Figure {
        file: file.clone(),
        title: title.clone(),
        panels: vec![panel],
        width: 1000,
        panel_height: 680,
    })
}

/// The figure of any plot.
pub fn figure(scene: &Scene, plot: &Plot, view: &View<'_>) -> Option<Figure> {
    match plot {
        Plot::Path { .. } => path_figure(scene, plot, view),
        Plot::Pulloff { .. } => pulloff_figure(scene, plot, view),
        Plot::Profile { .. } => profile_figure(scene, plot, view),
        Plot::ForceCurve { .. } => force_curve_figure(scene, plot, view),
        Plot::Fit {
            file,
            title,
            study,
            log_x,
        } => match &scene.studies[*study] {
            Study::Fit(s) if s.curves.is_some() => {
                super::curve_fit::curve_fit_figure(scene, &view.fits, *study, file, title)
            }
            _ => super::fit::fit_figure(scene, &view.fits, *study, file, title, *log_x),
        },
    }
}

/// A stiffness in legends: "0.1", "40", "1e+03".
fn fmt_k(k: f64) -> String {
    if (1e-3..1e4).contains(&k) {
        let s = format!("{k:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{k:.3e}")
    }
}

/// The figure of a force-curve plot: F against Z = δ + F/k, one panel per stiffness, each
/// model's cycle of the `force_curve` study: the approach dashed, the retract solid, the
/// snap-in and snap-off marked (the main model's labelled), the loop's energy in the legend.
pub(crate) fn force_curve_figure(scene: &Scene, plot: &Plot, view: &View<'_>) -> Option<Figure> {
    let Plot::ForceCurve {
        file,
        title,
        stiffness,
        relative_humidity,
    } = plot
    else {
        return None;
    };
    let mut panels = Vec::new();
    for &k in stiffness {
        let mut panel = Panel {
            x_label: "piezo position Z = δ + F/k (nm)".into(),
            y_label: "force on the cantilever F (nN)".into(),
            ..Panel::default()
        };
        let (mut mains, mut compared) = (Vec::new(), Vec::new());
        for &(m, rh, curve) in &view.force_curves {
            if rh != *relative_humidity || curve.stiffness != k {
                continue;
            }
            let model = &scene.models[m];
            let color = model_ink(m, model.colour());
            let loop_energy = match curve.hysteresis_energy {
                Some(e) => format!("loop ∮F dZ = {e:.3e} J"),
                None => "no closed loop".to_string(),
            };
            let points = |pts: &[crate::models::cycle::SiCurvePoint]| {
                pts.iter()
                    .map(|p| (p.piezo * NANO, p.state.force * NANO))
                    .collect::<Vec<_>>()
            };
            (if m == 0 { &mut mains } else { &mut compared }).push(Series {
                label: Some(format!(
                    "{}, k = {} N/m, RH = {}: retract; {loop_energy}",
                    model.label(),
                    fmt_k(k),
                    percent(rh)
                )),
                points: points(&curve.retract),
                color,
                dashed: false,
                width: if m == 0 { 2 } else { 3 },
            });
            if !curve.approach.is_empty() {
                (if m == 0 { &mut mains } else { &mut compared }).push(Series {
                    label: Some(format!("{}: approach", model.label())),
                    points: points(&curve.approach),
                    color,
                    dashed: true,
                    width: 1,
                });
            }
            for (name, jump) in [
                ("snap-in", &curve.approach_jump),
                ("snap-off", &curve.retract_jump),
            ] {
                let Some(j) = jump else { continue };
                panel.markers.push(Marker {
                    x: j.piezo * NANO,
                    y: j.state.force * NANO,
                    label: if m == 0 {
                        format!("{name} ({})", j.at)
                    } else {
                        String::new()
                    },
                    color,
                    ring: true,
                });
            }
        }
        // The main model's curves first and drawn again on top: the compared models' retracts
        // (a little wider) often coincide with its own.
        panel.on_top = mains.len();
        panel.series = mains;
        panel.series.append(&mut compared);
        panels.push(panel);
    }
    Some(Figure {
        file: file.clone(),
        title: title.clone(),
        panels,
        width: 1000,
        panel_height: 520,
    })
}

#[cfg(test)]
mod film_tests {
    use super::*;

    /// Solid where z* ≥ h_m, dashed below, meeting at each change, each broken where the
    /// other is drawn; a missing value is a gap in both (no line across it).
    #[test]
    fn the_film_split_breaks_instead_of_joining_across() {
        let pts = [
            (1.0, 10.0, false),
            (2.0, 11.0, false),
            (3.0, 12.0, true),
            (4.0, 13.0, true),
            (5.0, 14.0, false),
            (6.0, f64::NAN, false),
            (7.0, 16.0, false),
        ];
        let (above, below) = film_split(&pts);
        let shown = |v: &[(f64, f64)]| -> Vec<Option<f64>> {
            v.iter().map(|p| p.0.is_finite().then_some(p.1)).collect()
        };
        assert_eq!(
            shown(&above),
            [
                None,
                Some(11.0),
                Some(12.0),
                Some(13.0),
                Some(14.0),
                None,
                None
            ]
        );
        assert_eq!(
            shown(&below),
            [
                Some(10.0),
                Some(11.0),
                None,
                None,
                Some(14.0),
                None,
                Some(16.0)
            ]
        );
    }
}

#[cfg(test)]
mod dense_tests {
    use super::*;
    use crate::continuation::{Record, Settings};
    use crate::models::meniscus::Meniscus;
    use crate::models::path::path_run;
    use crate::models::{Conditions, PathRequest, Run};

    fn meniscus_path(rh: f64, max_angle: f64, ds_max: f64) -> Run {
        let d = Conditions::paper_sphere(rh).derive().unwrap();
        let m = Meniscus::with_lambda(d.lambda).unwrap();
        let request = PathRequest {
            settings: Settings {
                max_angle,
                ds_max,
                ds: ds_max.min(0.05),
                max_steps: 100_000,
                ..Settings::default()
            },
            ..PathRequest::default()
        };
        path_run(&m, &d, &request, Record::Points, Vec::new()).unwrap()
    }

    /// The farthest of `drawn` from the polyline `reference`, each axis divided by its extent.
    fn farthest(drawn: &[(f64, f64)], reference: &[(f64, f64)], (ex, ey): (f64, f64)) -> f64 {
        let n = |p: &(f64, f64)| (p.0 / ex, p.1 / ey);
        let to_segment = |p: (f64, f64), a: (f64, f64), b: (f64, f64)| {
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
        };
        drawn
            .iter()
            .map(|p| {
                reference
                    .windows(2)
                    .map(|w| to_segment(n(p), n(&w[0]), n(&w[1])))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    }

    /// The path as drawn (its points and the interpolant's between them) against the same path
    /// traced in steps of 0.002 (every point Newton-corrected onto the curve), in units of the
    /// plotted range: every drawn point within 1e-4 (4.3e-5 at worst, seen), every drawn line
    /// within a quarter of a 600-pixel plot's pixel (4.2e-4; 3.4e-4 to 4.1e-4 seen), where the
    /// stored points' own chords stray by 1.7e-3 to 2.7e-3.
    #[test]
    fn drawn_paths_follow_the_curve_between_their_points() {
        for rh in [0.05, 0.5, 0.95] {
            let coarse = meniscus_path(rh, 0.15, 0.2);
            let fine = meniscus_path(rh, 0.002, 0.002);
            let axes = (Quantity::Force, Quantity::ContactRadius);
            let points: Vec<&SiPoint> = coarse.points.iter().collect();
            let drawn = dense_path(&points, &coarse.points, axes, (None, None));
            let shown = |p: &SiPoint| {
                (
                    display(axes.0, &p.state).unwrap(),
                    display(axes.1, &p.state).unwrap(),
                )
            };
            let reference: Vec<(f64, f64)> = fine.points.iter().map(shown).collect();
            let extent = |pick: fn(&(f64, f64)) -> f64| {
                let v: Vec<f64> = reference.iter().map(pick).collect();
                v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                    - v.iter().cloned().fold(f64::INFINITY, f64::min)
            };
            let e = (extent(|p| p.0), extent(|p| p.1));
            // The chords' midpoints of the stored points alone, against the same reference.
            let stored: Vec<(f64, f64)> = coarse.points.iter().map(shown).collect();
            let midpoints: Vec<(f64, f64)> = stored
                .windows(2)
                .zip(points.windows(2))
                .filter(|(_, p)| p[0].chart == p[1].chart)
                .map(|(w, _)| (0.5 * (w[0].0 + w[1].0), 0.5 * (w[0].1 + w[1].1)))
                .collect();
            let dense = farthest(&drawn, &reference, e);
            // The drawn lines themselves: the midpoints of the drawn polyline's segments (within
            // one chart: the corner D is drawn as a corner).
            let lines: Vec<(f64, f64)> = drawn
                .windows(2)
                .map(|w| (0.5 * (w[0].0 + w[1].0), 0.5 * (w[0].1 + w[1].1)))
                .collect();
            let drawn_lines = farthest(&lines, &reference, e);
            let chords = farthest(&midpoints, &reference, e);
            eprintln!(
                "RH {rh}: drawn {} points from {}, farthest point {dense:.2e}, line {drawn_lines:.2e}, chords {chords:.2e}",
                drawn.len(),
                points.len()
            );
            assert!(drawn.len() > points.len(), "RH {rh}");
            assert!(dense < 1e-4, "RH {rh}: {dense:e}");
            assert!(drawn_lines < CHORD_TOLERANCE, "RH {rh}: {drawn_lines:e}");
            assert!(chords > 30.0 * dense, "RH {rh}: {chords:e} vs {dense:e}");
        }
    }
}
