//! Running a scene: every (study, model, humidity) once, each failure kept to its own run. The
//! runner produces domain results ([`RunRecord`]) and hands each to a sink as soon as it is done;
//! only the report layer knows JSON, CSV and SVG.

use std::ops::ControlFlow;
use web_time::Instant;

use crate::continuation::{Record, Settings};
use crate::models::fit::{self, FitResult, FitSpec};
use crate::models::path::geometry_warnings;
use crate::models::path::recording;
use crate::models::{
    Derived, Locus, ModelError, PathRequest, Profile, Pulloffs, Run, SiState, Sweep, Warning,
    WarningKind,
};

use super::{limits, Plot, Scene, Study};

/// A gap profile and its samples.
#[derive(Debug)]
pub struct ProfileRun {
    /// The equilibrium at the study's load, whose gap is sampled.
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
    /// The fitted parameters, their errors and the goodness of fit.
    pub result: FitResult,
    /// The fitted model along the data's range (sweep value, model value), for plots: present
    /// only if a plot draws this fit; points where the model has no value are left out.
    pub curve: Option<Vec<(f64, f64)>>,
    /// A fit of force curves: each curve's offsets, adhesion and fitted cycle (`result` then
    /// holds the shared parameters and the goodness of fit).
    pub(crate) curves: Option<Box<crate::models::curve_fit::CurveFitResult>>,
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
    pub(crate) fn trace(&self) -> Option<&Run> {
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
        && r.force_curves.iter().all(finite_force_curve)
}

fn finite_force_curve(f: &crate::models::ForceCurve) -> bool {
    let jump = |j: &crate::models::cycle::SiCycleJump| {
        j.piezo.is_finite()
            && j.energy_dissipated.is_finite()
            && finite_state(&j.state)
            && finite_state(&j.landing)
    };
    [f.trigger_force, f.adhesion_force]
        .iter()
        .chain(f.hysteresis_energy.iter())
        .all(|v| v.is_finite())
        && f.approach_jump
            .iter()
            .chain(f.retract_jump.iter())
            .all(jump)
        && f.approach
            .iter()
            .chain(&f.retract)
            .all(|p| p.piezo.is_finite() && finite_state(&p.state))
}

fn finite_locus(l: &Locus) -> bool {
    l.requested
        .iter()
        .chain(&l.continuation)
        .all(|e| e.value.is_finite() && finite_pulloffs(&e.pulloffs))
        && l.events
            .iter()
            .all(|e| e.value.is_finite() && finite_state(&e.state))
}

/// How many runs [`execute`] makes (for a progress bar, and validation's cap).
pub(crate) fn run_count(scene: &Scene) -> usize {
    let runs: usize = scene
        .studies
        .iter()
        .map(|s| scene.models.len() * runs_per_model(scene, s))
        .sum();
    runs + usize::from(locus_points(scene) > 0)
}

/// How many runs `study` makes for each model, in the order [`run_each`] hands them over: one
/// per humidity, or one for a locus (the report spreads its plotted runs evenly over them).
pub(crate) fn runs_per_model(scene: &Scene, study: &Study) -> usize {
    match study {
        Study::PulloffLocus { .. } | Study::Fit(_) => 1,
        _ => scene.humidities.len(),
    }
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
/// A path-model run of study `study`, model `model` at `rh` as its record holds it: its input
/// warnings added, or the failure named (a numerical failure, or a value that is not finite).
fn checked_trace(
    scene: &Scene,
    study: &str,
    model: usize,
    rh: f64,
    result: Result<Run, ModelError>,
) -> Result<RunData, String> {
    let mut r = result.map_err(|e| failure(scene, study, model, rh, &e))?;
    if !finite_run(&r) {
        return Err(format!(
            "run {study} / {} / RH = {rh:?}: a computed value is not finite",
            scene.models[model].tag()
        ));
    }
    with_input_warnings(scene, rh, &r.derived, &mut r.warnings);
    Ok(RunData::Trace(r))
}

fn failure(scene: &Scene, study: &str, model: usize, rh: f64, e: &ModelError) -> String {
    let m = &scene.models[model];
    let units = match (e, scene.at(rh).derive()) {
        (ModelError::Continuation(_), Ok(d)) => format!(
            " [coordinates in Maugis units: radii in l = {:.4e} m, approach in l^2/R = {:.4e} m, \
             force in pi w R = {:.4e} N]",
            d.units.length, d.units.approach, d.units.force
        ),
        (ModelError::Branch { .. } | ModelError::Start { .. }, Ok(d)) => format!(
            " [forces in Maugis units of pi w R = {:.4e} N, radii of l = {:.4e} m]",
            d.units.force, d.units.length
        ),
        _ => String::new(),
    };
    format!("run {study} / {} / RH = {rh:?}: {e}{units}", m.tag())
}

/// Warnings a run carries for its inputs (see [`limits::input_warnings`]), said first.
fn with_input_warnings(scene: &Scene, rh: f64, derived: &Derived, warnings: &mut Vec<String>) {
    let own = limits::input_warnings(&scene.at(rh), derived, scene.water);
    if !own.is_empty() {
        warnings.splice(0..0, own.iter().map(ToString::to_string));
    }
}

/// The warnings of a locus's requested values, once for the run: how many values carry each
/// kind of input warning, and the first such value's.
fn locus_input_warnings(scene: &Scene, sweep: Sweep, locus: &mut Locus) {
    let mut first: Vec<(WarningKind, String, usize)> = Vec::new();
    let mut requested = 0;
    // In the outputs' order (by value, as a rule): the first value with a warning is named.
    for (e, _) in locus.points().into_iter().filter(|(_, r)| *r) {
        requested += 1;
        let c = sweep.conditions(&scene.conditions, e.value);
        for w in limits::input_warnings(&c, &e.derived, scene.water) {
            let Warning::Values(kind, _) = &w else {
                continue;
            };
            match first.iter_mut().find(|f| f.0 == *kind) {
                Some(slot) => slot.2 += 1,
                None => {
                    let text = format!("{} = {:?}: {w}", sweep.name(), e.value);
                    first.push((kind.clone(), text, 1))
                }
            }
        }
    }
    let mut own: Vec<String> = first
        .into_iter()
        .map(|(_, w, n)| format!("{n} of {requested} values; at the first, {w}"))
        .collect();
    own.append(&mut locus.warnings);
    locus.warnings = own;
}

/// Runs every study of `scene`, handing each run to `sink` as it is done.
pub(crate) fn execute(scene: &Scene, sink: &mut dyn FnMut(RunRecord)) {
    let _ = run_each(scene, &mut |r| {
        sink(r);
        ControlFlow::Continue(())
    });
}

/// How many runs each thread of the pool takes per chunk: enough that a chunk's fork and join
/// cost little against its runs, few enough that memory stays flat and a stop waits little.
const RUNS_PER_THREAD: usize = 64;

/// The runs `run(model, humidity)` of one study, every model at every humidity (models outer,
/// humidities inner, the scene's order), handed to `sink` in that order. On one thread each run
/// is handed over as it is done. On more (`pulloff run --threads`), chunks of runs are computed
/// in parallel on rayon's pool while this thread hands the previous chunk over (its writing is
/// the sequential part), at most two chunks ahead: the output is the same, memory is bounded by
/// the chunks, and a stop waits for the chunk being computed at most.
fn in_order(
    scene: &Scene,
    run: &(dyn Fn(usize, f64) -> RunRecord + Sync),
    sink: &mut dyn FnMut(RunRecord) -> ControlFlow<()>,
) -> ControlFlow<()> {
    use rayon::prelude::*;
    let humidities = scene.humidities.len();
    let total = scene.models.len() * humidities;
    let item = |i: usize| run(i / humidities, scene.humidities[i % humidities]);
    let threads = rayon::current_num_threads();
    if threads == 1 {
        for i in 0..total {
            sink(item(i))?;
        }
        return ControlFlow::Continue(());
    }
    let chunk = RUNS_PER_THREAD * threads;
    let stop = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<RunRecord>>(1);
        let stop = &stop;
        s.spawn(move || {
            for start in (0..total).step_by(chunk) {
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    break;
                }
                let end = (start + chunk).min(total);
                let records: Vec<RunRecord> = (start..end).into_par_iter().map(item).collect();
                if tx.send(records).is_err() {
                    break;
                }
            }
        });
        while let Ok(records) = rx.recv() {
            for r in records {
                if sink(r).is_break() {
                    stop.store(true, std::sync::atomic::Ordering::Relaxed);
                    return ControlFlow::Break(());
                }
            }
        }
        ControlFlow::Continue(())
    })
}

/// Runs the studies of `scene` in order, handing each run to `sink` as it is done, until `sink`
/// breaks (an interruption, a failed write); returns whether it did. The runs of a path,
/// pull-off or force-curve study are computed on the threads of rayon's global pool (all cores
/// unless the caller configured it; `pulloff run --threads N`), handed over in order.
pub fn run_each(
    scene: &Scene,
    sink: &mut dyn FnMut(RunRecord) -> ControlFlow<()>,
) -> ControlFlow<()> {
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
                    cycle: false,
                };
                in_order(
                    scene,
                    &|m, rh| {
                        let clock = Instant::now();
                        let c = scene.at(rh);
                        let model = &scene.models[m];
                        let result = if path {
                            model.path(&c, &request)
                        } else {
                            model.pulloff(&c, &request)
                        };
                        let result = checked_trace(scene, study.name(), m, rh, result);
                        RunRecord {
                            study: Some(index),
                            model: m,
                            relative_humidity: Some(rh),
                            result,
                            seconds: clock.elapsed().as_secs_f64(),
                        }
                    },
                    sink,
                )?;
            }
            Study::ForceCurve {
                stiffness,
                trigger_force,
            } => force_curve_runs(scene, index, study, stiffness, *trigger_force, sink)?,
            Study::Profile {
                force,
                r_max,
                points,
            } => profile_runs(scene, index, *force, *r_max, *points, sink)?,
            Study::Fit(study) => match &study.curves {
                Some(curves) => curve_fit_runs(scene, index, curves, sink)?,
                None => fit_runs(scene, index, study, sink)?,
            },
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
                        .and_then(|mut l| {
                            if finite_locus(&l) {
                                locus_input_warnings(scene, *sweep, &mut l);
                                Ok(RunData::Locus(l))
                            } else {
                                Err(why(&"a computed value is not finite"))
                            }
                        });
                    sink(RunRecord {
                        study: Some(index),
                        model: m,
                        // A sweep of another parameter runs at the scene's first humidity: said.
                        relative_humidity: (*sweep != Sweep::RelativeHumidity)
                            .then_some(scene.conditions.relative_humidity),
                        result,
                        seconds: clock.elapsed().as_secs_f64(),
                    })?;
                }
            }
        }
    }
    let n = locus_points(scene);
    if n > 0 {
        plot_locus(scene, n, sink)?;
    }
    ControlFlow::Continue(())
}

/// The runs of force-curve study `index` (`study`), every model at every humidity, in order.
fn force_curve_runs(
    scene: &Scene,
    index: usize,
    study: &Study,
    stiffness: &[f64],
    trigger_force: Option<f64>,
    sink: &mut dyn FnMut(RunRecord) -> ControlFlow<()>,
) -> ControlFlow<()> {
    in_order(
        scene,
        &|m, rh| {
            let clock = Instant::now();
            let c = scene.at(rh);
            let result =
                scene.models[m].force_curve(&c, stiffness, trigger_force, &scene.path_settings);
            let result = checked_trace(scene, study.name(), m, rh, result);
            RunRecord {
                study: Some(index),
                model: m,
                relative_humidity: Some(rh),
                result,
                seconds: clock.elapsed().as_secs_f64(),
            }
        },
        sink,
    )
}

/// The main model's pull-off locus across the scene's humidity range, for path plots.
fn plot_locus(
    scene: &Scene,
    n: usize,
    sink: &mut dyn FnMut(RunRecord) -> ControlFlow<()>,
) -> ControlFlow<()> {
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
    })
}

fn profile_runs(
    scene: &Scene,
    index: usize,
    force: f64,
    r_max: Option<f64>,
    points: usize,
    sink: &mut dyn FnMut(RunRecord) -> ControlFlow<()>,
) -> ControlFlow<()> {
    // All profiles share one r axis: unless the scene sets it, a first pass finds the largest
    // zone (the equilibria are cheap, and recomputing them keeps memory flat in the number of
    // runs), the second computes each again and hands it over.
    let extent = |p: &Profile| {
        p.derived
            .units
            .length_si(p.zone_radius.unwrap_or(0.0).max(p.contact_radius))
    };
    let r_max = r_max.unwrap_or_else(|| {
        let mut widest: f64 = 0.0;
        for model in &scene.models {
            for &rh in &scene.humidities {
                if let Ok(p) = model.profile(&scene.at(rh), force) {
                    widest = widest.max(extent(&p));
                }
            }
        }
        2.5 * widest
    });
    for (m, model) in scene.models.iter().enumerate() {
        for &rh in &scene.humidities {
            let clock = Instant::now();
            let profile = match model.profile(&scene.at(rh), force) {
                Ok(p) => p,
                Err(e) => {
                    sink(RunRecord {
                        study: Some(index),
                        model: m,
                        relative_humidity: Some(rh),
                        result: Err(failure(scene, "profile", m, rh, &e)),
                        seconds: clock.elapsed().as_secs_f64(),
                    })?;
                    continue;
                }
            };
            profile_run(
                scene, index, m, rh, force, r_max, points, profile, clock, sink,
            )?;
        }
    }
    ControlFlow::Continue(())
}

/// The record of one profile: its samples out to `r_max`, with the validity warnings.
#[allow(clippy::too_many_arguments)]
fn profile_run(
    scene: &Scene,
    index: usize,
    m: usize,
    rh: f64,
    force: f64,
    r_max: f64,
    points: usize,
    mut profile: Profile,
    clock: Instant,
    sink: &mut dyn FnMut(RunRecord) -> ControlFlow<()>,
) -> ControlFlow<()> {
    let seconds = clock.elapsed().as_secs_f64();
    let pts: Vec<(f64, f64)> = (0..points)
        .map(|i| {
            let r = r_max * i as f64 / (points - 1) as f64;
            (r, profile.gap_si(r))
        })
        .collect();
    let finite = pts.iter().all(|(r, z)| r.is_finite() && z.is_finite());
    let result = if finite {
        // The validity warnings the other runs carry, at the profile's equilibrium.
        let u = profile.derived.units;
        let state = SiState {
            force,
            contact_radius: u.length_si(profile.contact_radius),
            approach: 0.0,
            meniscus_radius: profile.zone_radius.map(|z| u.length_si(z)),
        };
        geometry_warnings(
            profile.derived.radius,
            ("the profile's ", "equilibrium"),
            &state,
            &mut profile.warnings,
        );
        let derived = profile.derived;
        with_input_warnings(scene, rh, &derived, &mut profile.warnings);
        Ok(RunData::Profile(ProfileRun {
            profile,
            points: pts,
        }))
    } else {
        Err(format!(
            "run profile / {} / RH = {rh:?}: a gap value is not finite",
            scene.models[m].tag()
        ))
    };
    sink(RunRecord {
        study: Some(index),
        model: m,
        relative_humidity: Some(rh),
        result,
        seconds,
    })
}

/// Fits every model to the study's data; samples the fitted curve when a plot draws it.
fn fit_runs(
    scene: &Scene,
    index: usize,
    study: &super::fit::FitStudy,
    sink: &mut dyn FnMut(RunRecord) -> ControlFlow<()>,
) -> ControlFlow<()> {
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
    let run = |m: usize| {
        let model = &scene.models[m];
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
                Ok(RunData::Fit(FitRun {
                    result,
                    curve,
                    curves: None,
                }))
            });
        RunRecord {
            study: Some(index),
            model: m,
            relative_humidity: None,
            result,
            seconds: clock.elapsed().as_secs_f64(),
        }
    };
    models_in_parallel(scene.models.len(), &run, sink)
}

/// Fits every model to the study's force curves.
fn curve_fit_runs(
    scene: &Scene,
    index: usize,
    study: &super::curve_fit::CurveFitStudy,
    sink: &mut dyn FnMut(RunRecord) -> ControlFlow<()>,
) -> ControlFlow<()> {
    let settings = recording(&scene.settings, Record::EventsOnly);
    let run = |m: usize| {
        let model = &scene.models[m];
        let clock = Instant::now();
        let why = |e: &dyn std::fmt::Display| format!("run fit / {}: {e}", model.tag());
        let result = if model.traces_path() {
            crate::models::curve_fit::fit_curves(model, &scene.conditions, &study.spec, &settings)
                .map_err(|e| why(&e))
        } else {
            Err(why(&"the model has no path, so no force curve to fit"))
        };
        let result = result.and_then(|result| {
            let finite = result.parameters.iter().all(|p| p.value.is_finite())
                && result.chi_square.is_finite()
                && result.curves.iter().all(|c| {
                    c.offsets.iter().all(|v| v.is_finite())
                        && c.residuals.iter().all(|v| v.is_finite())
                        && c.adhesion_force.is_finite()
                        && finite_force_curve(&c.curve)
                });
            if finite {
                Ok(RunData::Fit(FitRun {
                    result: result.summary(),
                    curve: None,
                    curves: Some(Box::new(result)),
                }))
            } else {
                Err(why(&"a fitted value is not finite"))
            }
        });
        RunRecord {
            study: Some(index),
            model: m,
            relative_humidity: None,
            result,
            seconds: clock.elapsed().as_secs_f64(),
        }
    };
    models_in_parallel(scene.models.len(), &run, sink)
}

/// `run(m)` for each of `n` models, computed side by side on rayon's pool (one model a thread)
/// and handed to `sink` in the models' order: a fit study's models are independent and each fit
/// takes milliseconds to seconds. The stop check of this thread (`models::while_checking`: the
/// command's signals, Python's Ctrl-C) is polled only here, every millisecond while the workers
/// compute, and a stop is passed on to them through a flag their own checks read. One thread,
/// or one model: one after another, as before.
fn models_in_parallel(
    n: usize,
    run: &(dyn Fn(usize) -> RunRecord + Sync),
    sink: &mut dyn FnMut(RunRecord) -> ControlFlow<()>,
) -> ControlFlow<()> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    if n < 2 || rayon::current_num_threads() < 2 {
        for m in 0..n {
            sink(run(m))?;
        }
        return ControlFlow::Continue(());
    }
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let checked = crate::models::interrupt::installed();
    let records = std::thread::scope(|s| {
        let stop = &stop;
        let worker = s.spawn(move || {
            (0..n)
                .into_par_iter()
                .with_max_len(1)
                .map(|m| {
                    let flag = std::sync::Arc::clone(stop);
                    crate::models::while_checking(move || flag.load(Ordering::Relaxed), || run(m))
                })
                .collect::<Vec<RunRecord>>()
        });
        while checked && !worker.is_finished() {
            if crate::models::interrupt::poll().is_err() {
                stop.store(true, Ordering::Relaxed);
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        worker.join()
    });
    match records {
        Ok(records) => {
            for r in records {
                sink(r)?;
            }
            ControlFlow::Continue(())
        }
        Err(panic) => std::panic::resume_unwind(panic),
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
    fit::curve(
        model,
        &scene.conditions,
        study.observable,
        study.sweep,
        &xs,
        &values,
        settings,
    )
    .unwrap_or_default()
}
