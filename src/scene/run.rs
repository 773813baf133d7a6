//! Running a scene: every (study, model, humidity) once, each failure kept to its own run. The
//! runner produces domain results ([`RunRecord`]) and hands each to a sink as soon as it is done;
//! only the report layer knows JSON, CSV and SVG.

use std::time::Instant;

use crate::continuation::{Record, Settings};
use crate::models::fit::{self, FitResult, FitSpec};
use crate::models::path::recording;
use crate::models::{Locus, ModelError, PathRequest, Profile, Pulloffs, Run, SiState, Sweep};

use super::{Plot, Scene, Study};

/// A gap profile and its samples.
#[derive(Debug)]
pub struct ProfileRun {
    /// The equilibrium.
    pub profile: Profile,
    /// (r, z) in m.
    pub points: Vec<(f64, f64)>,
}

/// What a run computed.
#[derive(Debug)]
pub enum RunData {
    /// A path (points kept) or a pull-off run (none kept).
    Trace(Run),
    /// A gap profile.
    Profile(ProfileRun),
    /// A pull-off locus.
    Locus(Locus),
    /// A model fitted to a fit study's data.
    Fit(FitRun),
}

/// A model fitted to measured values.
#[derive(Debug)]
pub struct FitRun {
    /// The fit.
    pub result: FitResult,
    /// The fitted model along the data's range (sweep value, model value), for plots: present
    /// only if a plot draws this fit; points where the model has no value are left out.
    pub curve: Option<Vec<(f64, f64)>>,
}

/// One run of a scene: which study and model, at which humidity, and what came out.
#[derive(Debug)]
pub struct RunRecord {
    /// Index of the study in the scene (`None` for the pull-off loci drawn on path plots).
    pub study: Option<usize>,
    /// Index of the model in the scene's models.
    pub model: usize,
    /// The humidity (absent for a locus).
    pub relative_humidity: Option<f64>,
    /// The result, or why it failed (which run, where on the path and why).
    pub result: Result<RunData, String>,
    /// Wall time (s).
    pub seconds: f64,
}

impl RunRecord {
    /// The run, if it is a successful path or pull-off run.
    pub fn trace(&self) -> Option<&Run> {
        match &self.result {
            Ok(RunData::Trace(r)) => Some(r),
            _ => None,
        }
    }
}

fn finite_state(s: &SiState) -> bool {
    [s.force, s.contact_radius, s.approach]
        .iter()
        .chain(s.meniscus_radius.iter())
        .all(|v| v.is_finite())
}

fn finite_pulloffs(p: &Pulloffs<SiState>) -> bool {
    p.fixed_load
        .iter()
        .chain(p.fixed_grips.iter())
        .all(finite_state)
}

/// Every number of a run finite (else it is reported as failed: no NaN reaches a file).
fn finite_run(r: &Run) -> bool {
    finite_pulloffs(&r.pulloffs)
        && r.points.iter().all(|p| finite_state(&p.state))
        && r.landmarks.iter().all(|l| finite_state(&l.state))
        && r.derived.lambda.is_finite()
}

fn finite_locus(l: &Locus) -> bool {
    l.entries
        .iter()
        .all(|e| e.value.is_finite() && finite_pulloffs(&e.pulloffs))
        && l.events
            .iter()
            .all(|e| e.value.is_finite() && finite_state(&e.state))
}

/// How many runs [`execute`] makes (for a progress bar).
pub fn run_count(scene: &Scene) -> usize {
    let per = scene.models.len() * scene.humidities.len();
    let runs: usize = scene
        .studies
        .iter()
        .map(|s| match s {
            Study::PulloffLocus { .. } | Study::Fit(_) => scene.models.len(),
            _ => per,
        })
        .sum();
    runs + usize::from(locus_points(scene) > 0)
}

/// Humidities of the pull-off loci drawn on path plots (the most any plot asks for).
fn locus_points(scene: &Scene) -> usize {
    scene
        .plots
        .iter()
        .filter_map(|p| match p {
            Plot::Path {
                fixed_load_locus,
                fixed_grips_locus,
                locus_points,
                ..
            } if *fixed_load_locus || *fixed_grips_locus => Some(*locus_points),
            _ => None,
        })
        .max()
        .unwrap_or(0)
}

/// The reason a run failed, with the Maugis units its engine coordinates are in.
fn failure(scene: &Scene, study: &str, model: usize, rh: f64, e: &ModelError) -> String {
    let m = &scene.models[model];
    let units = match (e, scene.at(rh).derive()) {
        (ModelError::Continuation(_), Ok(d)) => format!(
            " [coordinates in Maugis units: radii in l = {:.4e} m, approach in l^2/R = {:.4e} m, \
             force in pi w R = {:.4e} N]",
            d.units.length, d.units.approach, d.units.force
        ),
        _ => String::new(),
    };
    format!("run {study} / {} / RH = {rh}: {e}{units}", m.tag())
}

/// Runs every study of `scene`, handing each run to `sink` as it is done.
pub fn execute(scene: &Scene, sink: &mut dyn FnMut(RunRecord)) {
    for (index, study) in scene.studies.iter().enumerate() {
        match study {
            Study::Path {
                start_force,
                stiffness,
            }
            | Study::Pulloff {
                start_force,
                stiffness,
            } => {
                let path = matches!(study, Study::Path { .. });
                let (base, record) = if path {
                    (&scene.path_settings, Record::Points)
                } else {
                    (&scene.settings, Record::EventsOnly)
                };
                let request = PathRequest {
                    settings: recording(base, record),
                    start_force: *start_force,
                    springs: stiffness.clone(),
                };
                for (m, model) in scene.models.iter().enumerate() {
                    for &rh in &scene.humidities {
                        let clock = Instant::now();
                        let c = scene.at(rh);
                        let result = if path {
                            model.path(&c, &request)
                        } else {
                            model.pulloff(&c, &request)
                        };
                        let result = result
                            .map_err(|e| failure(scene, study.name(), m, rh, &e))
                            .and_then(|r| {
                                if finite_run(&r) {
                                    Ok(RunData::Trace(r))
                                } else {
                                    Err(format!(
                                        "run {} / {} / RH = {rh}: a computed value is not finite",
                                        study.name(),
                                        model.tag()
                                    ))
                                }
                            });
                        sink(RunRecord {
                            study: Some(index),
                            model: m,
                            relative_humidity: Some(rh),
                            result,
                            seconds: clock.elapsed().as_secs_f64(),
                        });
                    }
                }
            }
            Study::Profile {
                force,
                r_max,
                points,
            } => profile_runs(scene, index, *force, *r_max, *points, sink),
            Study::Fit(study) => fit_runs(scene, index, study, sink),
            Study::PulloffLocus { sweep, values } => {
                for (m, model) in scene.models.iter().enumerate() {
                    let clock = Instant::now();
                    let why = |e: &dyn std::fmt::Display| {
                        format!(
                            "run pulloff_locus / {} over {}: {e}",
                            model.tag(),
                            sweep.name()
                        )
                    };
                    let result = model
                        .locus(&scene.conditions, *sweep, values, &scene.settings)
                        .map_err(|e| why(&e))
                        .and_then(|l| {
                            if finite_locus(&l) {
                                Ok(RunData::Locus(l))
                            } else {
                                Err(why(&"a computed value is not finite"))
                            }
                        });
                    sink(RunRecord {
                        study: Some(index),
                        model: m,
                        relative_humidity: None,
                        result,
                        seconds: clock.elapsed().as_secs_f64(),
                    });
                }
            }
        }
    }
    let n = locus_points(scene);
    if n > 0 {
        plot_locus(scene, n, sink);
    }
}

/// The main model's pull-off locus across the scene's humidity range, for path plots.
fn plot_locus(scene: &Scene, n: usize, sink: &mut dyn FnMut(RunRecord)) {
    let clock = Instant::now();
    let lo = scene
        .humidities
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let hi = scene.humidities.iter().copied().fold(0.0, f64::max);
    let values: Vec<f64> = (0..n)
        .map(|i| {
            if hi > lo {
                lo + (hi - lo) * i as f64 / (n - 1) as f64
            } else {
                lo
            }
        })
        .collect();
    let settings: Settings = recording(&scene.settings, Record::EventsOnly);
    let result = scene.models[0]
        .locus(
            &scene.conditions,
            Sweep::RelativeHumidity,
            &values,
            &settings,
        )
        .map(RunData::Locus)
        .map_err(|e| format!("pull-off locus for the path plots: {e}"));
    sink(RunRecord {
        study: None,
        model: 0,
        relative_humidity: None,
        result,
        seconds: clock.elapsed().as_secs_f64(),
    });
}

fn profile_runs(
    scene: &Scene,
    index: usize,
    force: f64,
    r_max: Option<f64>,
    points: usize,
    sink: &mut dyn FnMut(RunRecord),
) {
    // First every equilibrium, so that all profiles share one r axis.
    let mut states = Vec::new();
    for (m, model) in scene.models.iter().enumerate() {
        for &rh in &scene.humidities {
            let clock = Instant::now();
            match model.profile(&scene.at(rh), force) {
                Ok(p) => states.push((m, rh, p, clock.elapsed().as_secs_f64())),
                Err(e) => sink(RunRecord {
                    study: Some(index),
                    model: m,
                    relative_humidity: Some(rh),
                    result: Err(failure(scene, "profile", m, rh, &e)),
                    seconds: clock.elapsed().as_secs_f64(),
                }),
            }
        }
    }
    let r_max = r_max.unwrap_or_else(|| {
        2.5 * states
            .iter()
            .map(|(_, _, p, _)| {
                p.derived
                    .units
                    .length_si(p.zone_radius.unwrap_or(0.0).max(p.contact_radius))
            })
            .fold(0.0, f64::max)
    });
    for (m, rh, profile, seconds) in states {
        let pts: Vec<(f64, f64)> = (0..points)
            .map(|i| {
                let r = r_max * i as f64 / (points - 1) as f64;
                (r, profile.gap_si(r))
            })
            .collect();
        let finite = pts.iter().all(|(r, z)| r.is_finite() && z.is_finite());
        let result = if finite {
            Ok(RunData::Profile(ProfileRun {
                profile,
                points: pts,
            }))
        } else {
            Err(format!(
                "run profile / {} / RH = {rh}: a gap value is not finite",
                scene.models[m].tag()
            ))
        };
        sink(RunRecord {
            study: Some(index),
            model: m,
            relative_humidity: Some(rh),
            result,
            seconds,
        });
    }
}

/// Fits every model to the study's data; samples the fitted curve when a plot draws it.
fn fit_runs(
    scene: &Scene,
    index: usize,
    study: &super::fit::FitStudy,
    sink: &mut dyn FnMut(RunRecord),
) {
    let plotted = scene
        .plots
        .iter()
        .any(|p| matches!(p, Plot::Fit { study, .. } if *study == index));
    let spec = FitSpec {
        observable: study.observable,
        data: study.data.clone(),
        parameters: study.parameters.clone(),
    };
    let settings = recording(&scene.settings, Record::EventsOnly);
    for (m, model) in scene.models.iter().enumerate() {
        let clock = Instant::now();
        let why = |e: &dyn std::fmt::Display| format!("run fit / {}: {e}", model.tag());
        let result = fit::fit(model, &scene.conditions, &spec, &settings)
            .map_err(|e| why(&e))
            .and_then(|result| {
                let finite = result.parameters.iter().all(|p| p.value.is_finite())
                    && result.chi_square.is_finite()
                    && result.predicted.iter().all(|v| v.is_finite());
                if !finite {
                    return Err(why(&"a fitted value is not finite"));
                }
                let curve = plotted.then(|| fitted_curve(scene, study, model, &result, &settings));
                Ok(RunData::Fit(FitRun { result, curve }))
            });
        sink(RunRecord {
            study: Some(index),
            model: m,
            relative_humidity: None,
            result,
            seconds: clock.elapsed().as_secs_f64(),
        });
    }
}

/// The fitted model at `study.curve_points` values spanning the data (geometric spacing when
/// the data span more than a decade of a positive variable).
fn fitted_curve(
    scene: &Scene,
    study: &super::fit::FitStudy,
    model: &crate::models::ModelRef,
    result: &FitResult,
    settings: &Settings,
) -> Vec<(f64, f64)> {
    let (lo, hi) = study
        .data
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), d| {
            (a.min(d.at), b.max(d.at))
        });
    let n = study.curve_points;
    let log = lo > 0.0 && hi > 10.0 * lo;
    let xs: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            if log {
                lo * (hi / lo).powf(t)
            } else {
                lo + (hi - lo) * t
            }
        })
        .collect();
    let values: Vec<_> = result
        .parameters
        .iter()
        .map(|p| (p.parameter, p.value))
        .collect();
    xs.into_iter()
        .filter_map(|x| {
            let y = fit::predict(
                model,
                &scene.conditions,
                study.observable,
                &[(study.sweep, x)],
                &values,
                settings,
            )
            .ok()?[0];
            y.is_finite().then_some((x, y))
        })
        .collect()
}
