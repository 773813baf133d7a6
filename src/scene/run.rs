//! Running a scene: every (study, model, humidity) once, each failure kept to its own run.

use std::time::Instant;

use crate::continuation::Settings;
use crate::models::locus::Sweep;
use crate::models::profile::equilibrium;
use crate::models::{run, ModelKind, ModelSpec, Run, SiLandmark, SiPoint, SiState};
use crate::report::csv::Table;
use crate::report::results::{
    LandmarkJson, ProfileJson, PulloffJson, RunJson, StateJson, StatsJson,
};

use super::{Plot, Scene, Study};

/// A traced path, for its CSV and the plots.
#[derive(Clone, Debug, PartialEq)]
pub struct PathTrace {
    pub model: ModelKind,
    pub relative_humidity: f64,
    pub points: Vec<SiPoint>,
    pub landmarks: Vec<SiLandmark>,
    pub csv: String,
}

/// A gap profile, for its CSV and the plot.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileTrace {
    pub model: ModelKind,
    pub relative_humidity: f64,
    pub contact_radius: f64,
    pub zone_radius: Option<f64>,
    /// (r, z) in m.
    pub points: Vec<(f64, f64)>,
    pub csv: String,
}

/// The pull-off values of one model at one value of a parameter (by default the humidity).
#[derive(Clone, Debug, PartialEq)]
pub struct PulloffRecord {
    pub model: ModelKind,
    pub sweep: Sweep,
    pub value: f64,
    pub fixed_load: Option<SiState>,
    pub fixed_grips: Option<SiState>,
    /// z* at this humidity (m).
    pub meniscus_height: f64,
    /// 4πRγ cos θ (N).
    pub point_contact_force: f64,
    /// From a `pulloff_locus` study (else from `pulloff` runs).
    pub from_locus: bool,
}

/// What a scene produced.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outcome {
    pub runs: Vec<RunJson>,
    pub paths: Vec<PathTrace>,
    pub profiles: Vec<ProfileTrace>,
    /// From the `pulloff` study.
    pub pulloffs: Vec<PulloffRecord>,
    /// Pull-off loci of the main model for the path plots (dense humidities, pull-off only).
    pub loci: Vec<PulloffRecord>,
    /// CSV files: (name, table).
    pub tables: Vec<(String, Table)>,
    pub failures: usize,
}

pub(crate) fn model_settings(base: &Settings, keep_points: bool) -> Settings {
    Settings {
        store_points: keep_points,
        ..base.clone()
    }
}

fn rh_tag(rh: f64) -> String {
    format!("rh{rh}")
}

/// How many runs `execute` makes (for a progress bar).
pub fn run_count(scene: &Scene) -> usize {
    let per = scene.models.len() * scene.humidities.len();
    let runs: usize = scene
        .studies
        .iter()
        .map(|s| match s {
            Study::PulloffLocus { .. } => scene.models.len(),
            _ => per,
        })
        .sum();
    runs + locus_points(scene)
}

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

/// Runs every study of `scene`; `tick` is called after each run.
pub fn execute(scene: &Scene, tick: &mut dyn FnMut()) -> Outcome {
    let mut out = Outcome::default();
    for study in &scene.studies {
        match study.clone() {
            Study::Path { start_force } | Study::Pulloff { start_force } => {
                let keep = matches!(study, Study::Path { .. });
                for spec in &scene.models {
                    for &rh in &scene.humidities {
                        trace_run(scene, spec, rh, start_force, keep, &mut out);
                        tick();
                    }
                }
            }
            Study::Profile {
                force,
                r_max,
                points,
            } => profile_runs(scene, force, r_max, points, &mut out, tick),
            Study::PulloffLocus { sweep, ref values } => {
                for spec in &scene.models {
                    super::locus::locus_run(scene, spec, sweep, values, &mut out);
                    tick();
                }
            }
        }
    }
    let n = locus_points(scene);
    if n > 0 {
        let lo = scene
            .humidities
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let hi = scene.humidities.iter().copied().fold(0.0, f64::max);
        let settings = model_settings(&scene.settings, false);
        for i in 0..n {
            let rh = if hi > lo {
                lo + (hi - lo) * i as f64 / (n - 1) as f64
            } else {
                lo
            };
            if let Ok(r) = run(&scene.models[0], &scene.at(rh), &settings, 0.0) {
                out.loci
                    .push(pulloff_record(&r, Sweep::RelativeHumidity, rh));
            }
            tick();
        }
    }
    out
}

pub(crate) fn pulloff_record(r: &Run, sweep: Sweep, value: f64) -> PulloffRecord {
    PulloffRecord {
        model: r.kind,
        sweep,
        value,
        fixed_load: r.fixed_load,
        fixed_grips: r.fixed_grips,
        meniscus_height: r.derived.meniscus_height,
        point_contact_force: r.derived.point_contact_force(),
        from_locus: false,
    }
}

pub(crate) fn failed(study: &'static str, spec: &ModelSpec, rh: f64, error: String) -> RunJson {
    RunJson {
        error: Some(format!(
            "run {study} / {} / RH = {rh}: {error}",
            spec.kind.name()
        )),
        ..RunJson::new(study, spec.kind.name(), Some(rh))
    }
}

fn trace_run(
    scene: &Scene,
    spec: &ModelSpec,
    rh: f64,
    start_force: f64,
    keep: bool,
    out: &mut Outcome,
) {
    let study = if keep { "path" } else { "pulloff" };
    let clock = Instant::now();
    let base = if keep {
        &scene.path_settings
    } else {
        &scene.settings
    };
    let result = run(
        spec,
        &scene.at(rh),
        &model_settings(base, keep),
        start_force,
    );
    let seconds = clock.elapsed().as_secs_f64();
    let r = match result {
        Ok(r) => r,
        Err(e) => {
            out.failures += 1;
            // The engine reports points in the model's Maugis units: say what they are here.
            let units = scene.at(rh).derive().map_or(String::new(), |d| {
                format!(
                    " [coordinates in Maugis units: radii in l = {:.4e} m, approach in \
                     l^2/R = {:.4e} m, force in pi w R = {:.4e} N]",
                    d.units.length, d.units.approach, d.units.force
                )
            });
            let why = match e {
                crate::models::ModelError::Continuation(_) => format!("{e}{units}"),
                _ => e.to_string(),
            };
            out.runs.push(failed(study, spec, rh, why));
            return;
        }
    };
    let mut record = RunJson {
        pulloff: Some(PulloffJson {
            fixed_load: r.fixed_load.as_ref().map(StateJson::from),
            fixed_grips: r.fixed_grips.as_ref().map(StateJson::from),
        }),
        landmarks: r.landmarks.iter().map(LandmarkJson::from).collect(),
        warnings: r.warnings.clone(),
        derived: Some((&r.derived).into()),
        stats: StatsJson::new(&r.stats, seconds),
        ..RunJson::new(study, spec.kind.name(), Some(rh))
    };
    if !record.is_finite() {
        out.failures += 1;
        out.runs.push(failed(
            study,
            spec,
            rh,
            "a computed value is not finite".into(),
        ));
        return;
    }
    if keep && !r.points.is_empty() {
        let name = format!("path_{}_{}.csv", spec.kind.name(), rh_tag(rh));
        let table = path_table(&r.points);
        if !table.is_finite() {
            out.failures += 1;
            out.runs
                .push(failed(study, spec, rh, "a path point is not finite".into()));
            return;
        }
        record.csv = Some(name.clone());
        out.tables.push((name.clone(), table));
        out.paths.push(PathTrace {
            model: spec.kind,
            relative_humidity: rh,
            points: r.points.clone(),
            landmarks: r.landmarks.clone(),
            csv: name,
        });
    }
    if !keep {
        out.pulloffs
            .push(pulloff_record(&r, Sweep::RelativeHumidity, rh));
    }
    out.runs.push(record);
}

fn path_table(points: &[SiPoint]) -> Table {
    Table {
        columns: vec![
            "force_N",
            "contact_radius_m",
            "approach_m",
            "meniscus_radius_m",
        ],
        label: Some("chart"),
        rows: points
            .iter()
            .map(|p| {
                let s = p.state;
                (
                    p.chart.to_string(),
                    vec![
                        Some(s.force),
                        Some(s.contact_radius),
                        Some(s.approach),
                        // A model without a meniscus leaves the cell empty.
                        s.meniscus_radius,
                    ],
                )
            })
            .collect(),
    }
}

fn profile_runs(
    scene: &Scene,
    force: f64,
    r_max: Option<f64>,
    points: usize,
    out: &mut Outcome,
    tick: &mut dyn FnMut(),
) {
    // First every equilibrium, so that all profiles share one r axis.
    let mut states = Vec::new();
    for spec in &scene.models {
        for &rh in &scene.humidities {
            let clock = Instant::now();
            let c = scene.at(rh);
            let result = c.derive().map_err(|e| e.to_string()).and_then(|d| {
                equilibrium(spec, &d, force / d.units.force)
                    .map(|e| (d, e))
                    .map_err(|e| e.to_string())
            });
            match result {
                Ok((d, e)) => states.push((spec, rh, d, e, clock.elapsed().as_secs_f64())),
                Err(e) => {
                    out.failures += 1;
                    out.runs.push(failed("profile", spec, rh, e));
                    tick();
                }
            }
        }
    }
    let r_max = r_max.unwrap_or_else(|| {
        2.5 * states
            .iter()
            .map(|(_, _, d, e, _)| {
                d.units
                    .length_si(e.zone_radius.unwrap_or(0.0).max(e.contact_radius))
            })
            .fold(0.0, f64::max)
    });
    for (spec, rh, d, e, seconds) in states {
        let u = d.units;
        let pts: Vec<(f64, f64)> = (0..points)
            .map(|i| {
                let r = r_max * i as f64 / (points - 1) as f64;
                (r, u.approach_si(e.gap(r / u.length)))
            })
            .collect();
        let name = format!("profile_{}_{}.csv", spec.kind.name(), rh_tag(rh));
        let table = Table {
            columns: vec!["r_m", "gap_m"],
            label: None,
            rows: pts
                .iter()
                .map(|&(r, z)| (String::new(), vec![Some(r), Some(z)]))
                .collect(),
        };
        let contact_radius = u.length_si(e.contact_radius);
        let zone_radius = e.zone_radius.map(|z| u.length_si(z));
        let record = RunJson {
            profile: Some(ProfileJson {
                force: u.force_si(e.force),
                contact_radius,
                zone_radius,
                points,
            }),
            csv: Some(name.clone()),
            derived: Some((&d).into()),
            stats: StatsJson {
                seconds,
                ..StatsJson::default()
            },
            ..RunJson::new("profile", spec.kind.name(), Some(rh))
        };
        if !(record.is_finite() && table.is_finite()) {
            out.failures += 1;
            out.runs.push(failed(
                "profile",
                spec,
                rh,
                "a gap value is not finite".into(),
            ));
            tick();
            continue;
        }
        out.tables.push((name.clone(), table));
        out.profiles.push(ProfileTrace {
            model: spec.kind,
            relative_humidity: rh,
            contact_radius,
            zone_radius,
            points: pts,
            csv: name,
        });
        out.runs.push(record);
        tick();
    }
}
