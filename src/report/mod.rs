//! Reports: a scene's runs mapped to results.json, one CSV per path, profile or locus, and the
//! SVG plots the scene asks for. This is the only layer that knows those formats.

pub(crate) mod csv;
pub(crate) mod curve_fit;
pub mod figures;
pub(crate) mod fit;
pub(crate) mod names;
pub(crate) mod output_set;
pub mod plot;
pub(crate) mod results;
mod style;
mod write;

pub use self::{
    figures::{percent, View},
    output_set::{Committed, OutputError, OutputSet, Staging},
    writer::{SetWriter, Summary},
};
pub(crate) use write::write_atomic;
pub(crate) use writer::summary_line;

pub(crate) mod writer;

use std::collections::BTreeMap;

use crate::models::{Control, Locus, Run};
use crate::scene::{ProfileRun, RunData, RunRecord, Scene, Study};
use csv::Table;
use results::{
    LandmarkJson, LocusEntryJson, LocusEventJson, ProfileJson, PulloffJson, RunJson, SpringJson,
    StateJson, StatsJson,
};

/// Runs every study of `scene` and keeps the records (see `crate::scene::execute`); `tick`
/// is called after each run. Everything is kept in memory: for large scenes stream the runs
/// into a [`SetWriter`] instead.
pub fn collect(scene: &Scene, tick: &mut dyn FnMut()) -> Vec<RunRecord> {
    let mut records = Vec::new();
    crate::scene::execute(scene, &mut |r| {
        records.push(r);
        tick();
    });
    records
}

/// The table of a path's points: the state, the contact stiffness dF/dδ along the path, and
/// stability under fixed load, fixed grips and each spring of the study (1 stable, 0 not).
pub(crate) fn path_table(run: &Run, stiffness: &[f64]) -> Table {
    let mut columns: Vec<std::borrow::Cow<'static, str>> = vec![
        "force_N".into(),
        "contact_radius_m".into(),
        "approach_m".into(),
        "meniscus_radius_m".into(),
        "stiffness_N_per_m".into(),
        "stable_fixed_load".into(),
        "stable_fixed_grips".into(),
    ];
    for k in stiffness {
        columns.push(format!("stable_k{}", names::short_number(*k)).into());
    }
    let flag = |b: bool| Some(if b { 1.0 } else { 0.0 });
    Table {
        columns,
        label: Some("chart"),
        rows: run
            .points
            .iter()
            .map(|p| {
                let s = p.state;
                let mut row = vec![
                    Some(s.force),
                    Some(s.contact_radius),
                    Some(s.approach),
                    // A model without a meniscus leaves the cell empty.
                    s.meniscus_radius,
                    p.slope,
                ];
                row.push(flag(p.stable_under(Control::FixedLoad)));
                row.push(flag(p.stable_under(Control::FixedGrips)));
                for i in 0..stiffness.len() {
                    row.push(flag(p.stable_under(Control::Spring(i))));
                }
                (p.chart.to_string(), row)
            })
            .collect(),
    }
}

/// The table of a gap profile.
pub(crate) fn profile_table(p: &ProfileRun) -> Table {
    Table {
        columns: vec!["r_m".into(), "gap_m".into()],
        label: None,
        rows: p
            .points
            .iter()
            .map(|&(r, z)| (String::new(), vec![Some(r), Some(z)]))
            .collect(),
    }
}

fn source(requested: bool) -> &'static str {
    if requested {
        "requested"
    } else {
        "continuation"
    }
}

/// The table of the jump under a spring against its stiffness.
pub(crate) fn spring_locus_table(locus: &Locus) -> Table {
    Table {
        columns: [
            "stiffness_N_per_m",
            "jump_force_N",
            "jump_contact_radius_m",
            "jump_approach_m",
            "piezo_m",
            "landing_force_N",
            "landing_approach_m",
            "energy_dissipated_J",
        ]
        .into_iter()
        .map(Into::into)
        .collect(),
        label: Some("at"),
        rows: locus
            .points()
            .into_iter()
            .filter_map(|(e, _)| {
                let s = e.spring.as_ref()?;
                let row = vec![
                    Some(s.stiffness),
                    s.jump.map(|j| j.force),
                    s.jump.map(|j| j.contact_radius),
                    s.jump.map(|j| j.approach),
                    s.piezo,
                    s.landing.map(|l| l.force),
                    s.landing.map(|l| l.approach),
                    s.energy_dissipated,
                ];
                Some((s.at.map(|a| a.to_string()).unwrap_or_default(), row))
            })
            .collect(),
    }
}

/// The columns of both pull-offs' states in the pull-off and locus tables.
pub(crate) const PULLOFF_STATE_COLUMNS: [&str; 6] = [
    "fixed_load_force_N",
    "fixed_load_contact_radius_m",
    "fixed_load_approach_m",
    "fixed_grips_force_N",
    "fixed_grips_contact_radius_m",
    "fixed_grips_approach_m",
];

/// The table of a pull-off locus.
pub(crate) fn locus_table(parameter: &'static str, locus: &Locus) -> Table {
    let cells = |s: &Option<crate::models::SiState>| match s {
        Some(s) => [Some(s.force), Some(s.contact_radius), Some(s.approach)],
        None => [None; 3],
    };
    Table {
        columns: std::iter::once(parameter)
            .chain(PULLOFF_STATE_COLUMNS)
            .map(Into::into)
            .collect(),
        label: Some("source"),
        rows: locus
            .points()
            .into_iter()
            .map(|(e, requested)| {
                let mut row = vec![Some(e.value)];
                row.extend(cells(&e.pulloffs.fixed_load));
                row.extend(cells(&e.pulloffs.fixed_grips));
                (source(requested).to_string(), row)
            })
            .collect(),
    }
}

/// The CSV table of a record, where it has one.
pub(crate) fn table(scene: &Scene, record: &RunRecord) -> Option<Table> {
    match (&record.result, record.study.map(|i| &scene.studies[i])) {
        (Ok(RunData::Trace(run)), Some(Study::Path { stiffness, .. }))
            if !run.points.is_empty() =>
        {
            Some(path_table(run, stiffness))
        }
        (Ok(RunData::Profile(p)), _) => Some(profile_table(p)),
        (Ok(RunData::Fit(f)), Some(Study::Fit(study))) => Some(match (&study.curves, &f.curves) {
            (Some(s), Some(r)) => curve_fit::curve_fit_table(s, r),
            _ => fit::fit_table(study, &f.result),
        }),
        (Ok(RunData::Locus(l)), Some(Study::PulloffLocus { sweep, .. })) => {
            Some(if *sweep == crate::models::Sweep::Stiffness {
                spring_locus_table(l)
            } else {
                locus_table(sweep.name(), l)
            })
        }
        _ => None,
    }
}

fn trace_json(study: &'static str, model: String, rh: Option<f64>, run: &Run) -> RunJson {
    let mut stats = StatsJson::new(&run.stats, 0.0);
    stats.method = Some(run.method.name());
    RunJson {
        force_curve: (study == "force_curve").then(|| {
            run.force_curves
                .iter()
                .map(results::ForceCurveJson::from)
                .collect()
        }),
        pulloff: Some(PulloffJson {
            fixed_load: run.pulloffs.fixed_load.as_ref().map(StateJson::from),
            fixed_grips: run.pulloffs.fixed_grips.as_ref().map(StateJson::from),
            spring: run.springs.iter().map(SpringJson::from).collect(),
        }),
        landmarks: run.landmarks.iter().map(LandmarkJson::from).collect(),
        warnings: run.warnings.clone(),
        derived: Some((&run.derived).into()),
        stats,
        ..RunJson::new(study, model, rh)
    }
}

fn locus_json(model: String, parameter: &'static str, rh: Option<f64>, locus: &Locus) -> RunJson {
    let key = |v: f64| BTreeMap::from([(parameter, v)]);
    let mut stats = StatsJson::new(&locus.stats, 0.0);
    stats.method = Some(if locus.continued {
        "fold continuation"
    } else {
        "point by point"
    });
    RunJson {
        parameter: Some(parameter),
        locus: Some(
            locus
                .points()
                .into_iter()
                .map(|(e, requested)| LocusEntryJson {
                    parameter: key(e.value),
                    fixed_load: e.pulloffs.fixed_load.as_ref().map(StateJson::from),
                    fixed_grips: e.pulloffs.fixed_grips.as_ref().map(StateJson::from),
                    spring: e.spring.as_ref().map(SpringJson::from),
                    source: source(requested),
                })
                .collect(),
        ),
        locus_events: Some(
            locus
                .events
                .iter()
                .map(|e| LocusEventJson {
                    name: e.name,
                    pulloff: e.pulloff.name(),
                    parameter: BTreeMap::from([(parameter, e.value), ("lambda", e.lambda)]),
                    state: (&e.state).into(),
                })
                .collect(),
        ),
        warnings: locus.warnings.clone(),
        stats,
        ..RunJson::new("pulloff_locus", model, rh)
    }
}

/// The results.json record of a run, pointing at its CSV file `csv` if it has one.
pub(crate) fn run_json(scene: &Scene, record: &RunRecord, csv: Option<String>) -> RunJson {
    let model = scene.models[record.model].tag();
    let study = record.study.map(|i| &scene.studies[i]);
    let name = study.map_or("pulloff_locus", Study::name);
    let rh = record.relative_humidity;
    let mut json = match &record.result {
        Err(e) => RunJson {
            error: Some(e.clone()),
            ..RunJson::new(name, model, rh)
        },
        Ok(RunData::Trace(run)) => trace_json(name, model, rh, run),
        Ok(RunData::Profile(p)) => {
            let u = &p.profile.derived.units;
            RunJson {
                profile: Some(ProfileJson {
                    force: u.force_si(p.profile.force),
                    contact_radius: u.length_si(p.profile.contact_radius),
                    zone_radius: p.profile.zone_radius.map(|z| u.length_si(z)),
                    points: p.points.len(),
                }),
                warnings: p.profile.warnings.clone(),
                derived: Some((&p.profile.derived).into()),
                ..RunJson::new(name, model, rh)
            }
        }
        Ok(RunData::Fit(f)) => match (study, &f.curves) {
            (Some(Study::Fit(s)), Some(r)) if s.curves.is_some() => RunJson {
                curve_fit: s.curves.as_ref().map(|c| curve_fit::curve_fit_json(c, r)),
                warnings: r.warnings.clone(),
                ..RunJson::new(name, model, rh)
            },
            _ => match study {
                Some(Study::Fit(s)) => RunJson {
                    fit: Some(fit::fit_json(s, &f.result)),
                    warnings: f.result.warnings.clone(),
                    ..RunJson::new(name, model, rh)
                },
                _ => RunJson::new(name, model, rh),
            },
        },
        Ok(RunData::Locus(l)) => {
            let parameter = match study {
                Some(Study::PulloffLocus { sweep, .. }) => sweep.name(),
                _ => "relative_humidity",
            };
            locus_json(model, parameter, rh, l)
        }
    };
    json.csv = csv;
    json.stats.seconds = record.seconds;
    json
}

/// Renders every plot of the scene: (file name, SVG). Outside the crate, [`in_memory`] gives
/// them with the rest of the output set.
pub(crate) fn render_plots(
    scene: &Scene,
    records: &[RunRecord],
) -> Result<Vec<(String, String)>, plot::PlotError> {
    let view = View::new(scene, records);
    scene
        .plots
        .iter()
        .filter_map(|p| figures::figure(scene, p, &view))
        .map(|f| plot::render_svg(&f).map(|svg| (f.file.clone(), svg)))
        .collect()
}

/// Runs `scene` and returns the files `pulloff run` would write for it, byte for byte, without
/// touching a file system (for a browser, or a caller that keeps them in memory): results.json,
/// the CSV tables and the plots, in the order they were finished. The runs are checked for a
/// stop as `pulloff run`'s are ([`crate::models::while_checking`] around this call).
pub fn in_memory(scene: &Scene) -> Result<Vec<(String, Vec<u8>)>, WriteError> {
    let staging = output_set::Staging::in_memory();
    let mut writer = SetWriter::new(&staging, scene)?;
    let mut failed = None;
    let _ = crate::scene::run_each(scene, &mut |record| match writer.accept(record) {
        Ok(()) => std::ops::ControlFlow::Continue(()),
        Err(e) => {
            failed = Some(e);
            std::ops::ControlFlow::Break(())
        }
    });
    if let Some(e) = failed {
        return Err(e);
    }
    writer.finish()?;
    Ok(staging.into_files()?)
}

/// Why a scene's outputs were not written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The output set could not be staged or committed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] plot::PlotError),
}
