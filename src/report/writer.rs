//! Streaming a scene's runs into an output set as they are computed: each run's record is
//! appended to results.json and its CSV written as soon as the run is handed over, a pull-off
//! study's one table grows a row per run, and only what the plots need is kept (thinned to what
//! a plot can show). Memory stays flat in the number of runs; nothing holds the whole scene.
//!
//! results.json is written as
//!
//! ```text
//! {
//!   "scene": …, "description": …, "notes": […], "units": …,
//!   "runs": [
//!     {one run, on one line},
//!     …
//!   ],
//!   "plots": [file, …], "tables": [file, …],
//!   "landmark_descriptions": {model: {landmark: what it is, …}, …},
//!   "failures": n, "runs_with_warnings": n
//! }
//! ```
//!
//! one run a line, so that a file of a million runs can also be read line by line.

use std::io::Write;

use crate::models::Locus;
use crate::scene::{RunData, RunRecord, Scene, Study};

use super::csv::{header, Numbers};
use super::names::{pulloff_table_base, CsvNames};
use super::output_set::{OutputError, StagedFile, Staging};
use super::{run_json, table, WriteError};

/// Most path or profile curves of one model kept for plots (evenly over the humidities).
pub(crate) const MAX_PLOT_CURVES: usize = 100;
/// Most points of one curve kept for plots (evenly along it), and most pull-off values of one
/// model and study.
pub(crate) const MAX_PLOT_POINTS: usize = 4000;
/// Failure messages kept for the summary (the rest are counted, and all are in results.json).
pub(crate) const MAX_REPORTED_FAILURES: usize = 20;

/// What a written set holds and what happened, for the summary line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Runs written (the pull-off loci drawn on path plots are not runs).
    pub runs: usize,
    /// Runs that carry at least one warning.
    pub warned: usize,
    /// The first warning, with its run ("path / meniscus / RH = 0.05: …").
    pub first_warning: Option<String>,
    /// Runs that failed.
    pub failed: usize,
    /// The first `MAX_REPORTED_FAILURES` failures' messages.
    pub failures: Vec<String>,
}

/// "1 run" or "2 runs".
fn count(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The line `pulloff run` ends with: runs, warnings (how many runs carry one, and the first),
/// failures, and where the files are.
pub(crate) fn summary_line(
    scene: &str,
    s: &Summary,
    files: usize,
    dir: &std::path::Path,
) -> String {
    let warned = match (s.warned, &s.first_warning) {
        (0, _) | (_, None) => "no warnings".to_string(),
        (1, Some(w)) => format!("1 with a warning (the first: {w})"),
        (n, Some(w)) => format!("{n} with warnings (the first: {w})"),
    };
    let failed = match s.failed {
        0 => "no failures".to_string(),
        n => count(n, "failure", "failures"),
    };
    format!(
        "{scene}: {}, {warned}, {failed}; {} in {}",
        count(s.runs, "run", "runs"),
        count(files, "file", "files"),
        dir.display()
    )
}

/// Which runs the scene's plots read.
#[derive(Clone, Copy, Default)]
struct Needs {
    paths: bool,
    pulloffs: bool,
    profiles: bool,
    fits: bool,
    force_curves: bool,
}

/// Streams a scene's runs into a staged output set: [`SetWriter::accept`] each run as it
/// comes (in the order [`crate::scene::run_each`] hands them over), then
/// [`SetWriter::finish`]; commit the staging afterwards.
pub struct SetWriter<'a> {
    staging: &'a Staging,
    scene: &'a Scene,
    results: StagedFile<'a>,
    buf: Vec<u8>,
    numbers: Numbers,
    names: CsvNames,
    /// Per study: the pull-off table's name and file.
    tables: Vec<Option<(String, StagedFile<'a>)>>,
    needs: Needs,
    /// Runs seen so far per (study, model), for the even choice of plotted runs.
    seen: Vec<usize>,
    kept: Vec<RunRecord>,
    /// The warnings of the last run that is not a path or pull-off run.
    other_warnings: Vec<String>,
    /// Per model: its tag, and the landmarks met so far with what each is.
    landmarks: Vec<(String, Vec<(&'static str, &'static str)>)>,
    summary: Summary,
    first: bool,
}

/// The error of a failed write of `name` (the path is only built when there is one).
fn io<'s>(staging: &'s Staging, name: &'s str) -> impl Fn(std::io::Error) -> OutputError + 's {
    move |e| OutputError::io(&staging.dir().join(name), e)
}

/// Every `stride`-th item and the last.
fn thin<T>(items: &mut Vec<T>, max: usize) {
    let n = items.len();
    if n <= max || max < 2 {
        return;
    }
    let stride = n.div_ceil(max - 1);
    let mut i = 0;
    items.retain(|_| {
        let keep = i % stride == 0 || i == n - 1;
        i += 1;
        keep
    });
}

/// [`thin`] for a locus: every `stride`-th of its points in the order the plots draw them
/// ([`Locus::points`]) and the last, each left in its own list.
fn thin_locus(locus: &mut Locus, max: usize) {
    let mut order = locus.order();
    if order.len() <= max {
        return;
    }
    thin(&mut order, max);
    let mut requested = vec![false; locus.requested.len()];
    let mut continuation = vec![false; locus.continuation.len()];
    for (is_requested, i) in order {
        if is_requested {
            requested[i] = true;
        } else {
            continuation[i] = true;
        }
    }
    let (mut r, mut c) = (requested.into_iter(), continuation.into_iter());
    locus.requested.retain(|_| r.next() == Some(true));
    locus.continuation.retain(|_| c.next() == Some(true));
}

impl<'a> SetWriter<'a> {
    /// Starts results.json (its header) and the pull-off tables in `staging`.
    pub fn new(staging: &'a Staging, scene: &'a Scene) -> Result<Self, WriteError> {
        let mut names = CsvNames::default();
        let mut tables = Vec::with_capacity(scene.studies.len());
        for (i, study) in scene.studies.iter().enumerate() {
            tables.push(match study {
                Study::Pulloff { stiffness, .. } => {
                    let name = names.unique(&pulloff_table_base(scene, i));
                    let mut file = staging.create(&name)?;
                    let mut line = Vec::new();
                    let spring_columns = spring_columns(stiffness);
                    header(
                        &mut line,
                        ["model", "status", "relative_humidity"]
                            .into_iter()
                            .chain(super::PULLOFF_STATE_COLUMNS)
                            .chain(["warnings"])
                            .chain(spring_columns.iter().map(String::as_str)),
                    );
                    file.write_all(&line).map_err(io(staging, &name))?;
                    Some((name, file))
                }
                _ => None,
            });
        }
        let needs = scene.plots.iter().fold(Needs::default(), |n, p| match p {
            crate::scene::Plot::Path { .. } => Needs { paths: true, ..n },
            crate::scene::Plot::Pulloff { .. } => Needs {
                pulloffs: true,
                ..n
            },
            crate::scene::Plot::Profile { .. } => Needs {
                profiles: true,
                ..n
            },
            crate::scene::Plot::ForceCurve { .. } => Needs {
                force_curves: true,
                ..n
            },
            crate::scene::Plot::Fit { .. } => Needs { fits: true, ..n },
        });
        let mut results = staging.create("results.json")?;
        let mut head = Vec::new();
        head.extend_from_slice(b"{\n  \"scene\": ");
        head.extend_from_slice(json(&scene.name).as_bytes());
        if let Some(d) = &scene.description {
            head.extend_from_slice(b",\n  \"description\": ");
            head.extend_from_slice(json(d).as_bytes());
        }
        head.extend_from_slice(b",\n  \"notes\": ");
        head.extend_from_slice(json(&scene.notes).as_bytes());
        head.extend_from_slice(
            b",\n  \"units\": \"SI: forces in N, lengths in m (compressive force positive)\",\n  \
              \"runs\": [",
        );
        results
            .write_all(&head)
            .map_err(io(staging, "results.json"))?;
        Ok(Self {
            staging,
            scene,
            results,
            buf: Vec::with_capacity(1 << 14),
            numbers: Numbers::default(),
            names,
            tables,
            needs,
            seen: vec![0; scene.studies.len() * scene.models.len()],
            kept: Vec::new(),
            other_warnings: Vec::new(),
            landmarks: scene.models.iter().map(|m| (m.tag(), Vec::new())).collect(),
            summary: Summary::default(),
            first: true,
        })
    }

    /// Writes `record` (its results.json record, its CSV, its row of a pull-off table) and
    /// keeps what the plots need of it.
    pub fn accept(&mut self, record: RunRecord) -> Result<(), WriteError> {
        if self.write(&record)? {
            self.kept.push(thinned(record));
        }
        Ok(())
    }

    /// Writes `record` as [`SetWriter::accept`] does; returns whether the plots need it (the
    /// caller keeps it).
    pub(crate) fn write(&mut self, record: &RunRecord) -> Result<bool, WriteError> {
        let scene = self.scene;
        let Some(index) = record.study else {
            // The pull-off loci of path plots: for the plots only.
            return Ok(true);
        };
        let study = &scene.studies[index];
        let nth = self.count_seen(index, record.model);
        let csv = self.write_run_csv(record, study)?;
        let curve_csvs = self.write_force_curve_csvs(record, study)?;
        let (warning_count, first_warning) = self.write_record(record, study, csv, curve_csvs)?;
        self.learn_landmarks(record);
        self.write_pulloff_row(index, record, warning_count)?;
        self.tally(record, study, warning_count, first_warning);
        Ok(self.plots_need(study, record, nth) && record.result.is_ok())
    }

    /// How many runs of study `index` and `model` came before this one (now counted too).
    fn count_seen(&mut self, index: usize, model: usize) -> usize {
        let slot = index * self.scene.models.len() + model;
        let nth = self.seen.get(slot).copied().unwrap_or(0);
        if let Some(n) = self.seen.get_mut(slot) {
            *n += 1;
        }
        nth
    }

    /// The run's CSV (a path's points, or its table), if it has one; its name.
    fn write_run_csv(
        &mut self,
        record: &RunRecord,
        study: &Study,
    ) -> Result<Option<String>, WriteError> {
        let Some(name) = self.names.next(self.scene, record) else {
            return Ok(None);
        };
        self.buf.clear();
        match (&record.result, study) {
            (Ok(RunData::Trace(run)), Study::Path { stiffness, .. }) => {
                write_path_csv(&mut self.buf, &mut self.numbers, &run.points, stiffness)
            }
            _ => {
                if let Some(t) = table(self.scene, record) {
                    t.render_into(&mut self.buf);
                }
            }
        }
        self.staging.write(&name, &self.buf)?;
        Ok(Some(name))
    }

    /// A force-curve run's CSVs, one per spring; their names.
    fn write_force_curve_csvs(
        &mut self,
        record: &RunRecord,
        study: &Study,
    ) -> Result<Vec<String>, WriteError> {
        let mut curve_csvs = Vec::new();
        if let (Ok(RunData::Trace(run)), Study::ForceCurve { .. }) = (&record.result, study) {
            for f in &run.force_curves {
                let Some(base) = super::names::force_curve_base(self.scene, record, f.stiffness)
                else {
                    continue;
                };
                let name = self.names.unique(&base);
                self.buf.clear();
                write_force_curve_csv(&mut self.buf, &mut self.numbers, f);
                self.staging.write(&name, &self.buf)?;
                curve_csvs.push(name);
            }
        }
        Ok(curve_csvs)
    }

    /// The run's record in results.json, on one line, naming its CSV and its force curves'
    /// CSVs; how many warnings it carries, and its first if it is the set's first.
    fn write_record(
        &mut self,
        record: &RunRecord,
        study: &Study,
        csv: Option<String>,
        curve_csvs: Vec<String>,
    ) -> Result<(usize, Option<String>), WriteError> {
        self.buf.clear();
        self.buf
            .extend_from_slice(if self.first { b"\n    " } else { b",\n    " });
        self.first = false;
        let tag = &self.landmarks[record.model].0;
        let warnings = match &record.result {
            Ok(RunData::Trace(run)) if !matches!(study, Study::ForceCurve { .. }) => {
                super::results::fast::trace_record(
                    &mut self.buf,
                    study.name(),
                    tag,
                    record.relative_humidity,
                    run,
                    csv.as_deref(),
                    record.seconds,
                );
                &run.warnings[..]
            }
            _ => {
                let mut json = run_json(self.scene, record, csv);
                for (f, name) in json.force_curve.iter_mut().flatten().zip(curve_csvs) {
                    f.csv = Some(name);
                }
                json.write_json(&mut self.buf);
                self.other_warnings = json.warnings;
                &self.other_warnings[..]
            }
        };
        let warning_count = warnings.len();
        let first_warning = match self.summary.first_warning {
            None => warnings.first().cloned(),
            Some(_) => None,
        };
        self.results
            .write_all(&self.buf)
            .map_err(io(self.staging, "results.json"))?;
        Ok((warning_count, first_warning))
    }

    /// What the run's landmarks are, once per model for the file.
    fn learn_landmarks(&mut self, record: &RunRecord) {
        if let (Some(run), Some((_, known))) =
            (record.trace(), self.landmarks.get_mut(record.model))
        {
            for l in &run.landmarks {
                if !known.iter().any(|k| k.0 == l.label) {
                    known.push((l.label, l.description));
                }
            }
        }
    }

    /// The run's row of study `index`'s pull-off table, if the study has one.
    fn write_pulloff_row(
        &mut self,
        index: usize,
        record: &RunRecord,
        warning_count: usize,
    ) -> Result<(), WriteError> {
        if let Some(Some((name, file))) = self.tables.get_mut(index) {
            self.buf.clear();
            pulloff_row(
                &mut self.buf,
                &mut self.numbers,
                &self.landmarks[record.model].0,
                record,
                warning_count,
                study_springs(self.scene.studies.get(index)),
            );
            file.write_all(&self.buf).map_err(io(self.staging, name))?;
        }
        Ok(())
    }

    /// The run counted in the summary: a failure (its message among the first kept), a run
    /// with warnings, the set's first warning with where it came from.
    fn tally(
        &mut self,
        record: &RunRecord,
        study: &Study,
        warning_count: usize,
        first_warning: Option<String>,
    ) {
        self.summary.runs += 1;
        if let Err(e) = &record.result {
            self.summary.failed += 1;
            if self.summary.failures.len() < MAX_REPORTED_FAILURES {
                self.summary.failures.push(e.clone());
            }
        }
        if warning_count > 0 {
            self.summary.warned += 1;
        }
        if let Some(w) = first_warning {
            let at = match record.relative_humidity {
                Some(rh) => format!(" / RH = {rh:?}"),
                None => String::new(),
            };
            self.summary.first_warning = Some(format!(
                "{} / {}{at}: {w}",
                study.name(),
                self.landmarks[record.model].0
            ));
        }
    }

    /// Whether the plots read the run, the `nth` of its study and model: every stride-th run
    /// (and the last) of a study a plot draws, so many that a plot can show them.
    fn plots_need(&self, study: &Study, record: &RunRecord, nth: usize) -> bool {
        let scene = self.scene;
        let n = crate::scene::runs_per_model(scene, study);
        let evenly = |max: usize| nth.is_multiple_of(n.div_ceil(max)) || nth + 1 == n;
        match study {
            Study::Path { .. } => self.needs.paths && evenly(MAX_PLOT_CURVES),
            Study::Pulloff { .. } => self.needs.pulloffs && evenly(MAX_PLOT_POINTS),
            Study::PulloffLocus { .. } => self.needs.pulloffs,
            Study::Profile { .. } => self.needs.profiles && evenly(MAX_PLOT_CURVES),
            Study::Fit(_) => self.needs.fits,
            // The humidity a force-curve plot draws.
            Study::ForceCurve { .. } => {
                self.needs.force_curves
                    && scene.plots.iter().any(|p| {
                        matches!(p, crate::scene::Plot::ForceCurve { relative_humidity, .. }
                            if Some(*relative_humidity) == record.relative_humidity)
                    })
            }
        }
    }

    /// Renders the plots from the runs kept, writes them, closes results.json and the tables.
    pub fn finish(mut self) -> Result<Summary, WriteError> {
        let kept = std::mem::take(&mut self.kept);
        self.finish_with_plots_of(&kept)
    }

    /// [`SetWriter::finish`], with the plots drawn from `records` (all of a scene's runs, held
    /// by the caller) instead of the runs kept.
    pub(crate) fn finish_with_plots_of(self, records: &[RunRecord]) -> Result<Summary, WriteError> {
        if let Some(signal) = super::output_set::interrupted() {
            return Err(OutputError::Interrupted { signal }.into());
        }
        let plots = super::render_plots(self.scene, records)?;
        for (name, svg) in &plots {
            self.staging.write(name, svg.as_bytes())?;
        }
        let mut tables = Vec::new();
        for (name, file) in self.tables.into_iter().flatten() {
            file.finish()?;
            tables.push(name);
        }
        let plot_names: Vec<&str> = plots.iter().map(|p| p.0.as_str()).collect();
        let mut tail = Vec::new();
        tail.extend_from_slice(if self.first { b"],\n" } else { b"\n  ],\n" });
        tail.extend_from_slice(format!("  \"plots\": {},\n", json(&plot_names)).as_bytes());
        tail.extend_from_slice(format!("  \"tables\": {},\n", json(&tables)).as_bytes());
        let descriptions: serde_json::Map<String, serde_json::Value> = self
            .landmarks
            .iter()
            .filter(|(_, l)| !l.is_empty())
            .map(|(tag, l)| {
                let each = l
                    .iter()
                    .map(|(k, v)| (k.to_string(), serde_json::Value::from(*v)))
                    .collect();
                (tag.clone(), serde_json::Value::Object(each))
            })
            .collect();
        tail.extend_from_slice(
            format!("  \"landmark_descriptions\": {},\n", json(&descriptions)).as_bytes(),
        );
        tail.extend_from_slice(
            format!(
                "  \"failures\": {},\n  \"runs_with_warnings\": {}\n}}\n",
                self.summary.failed, self.summary.warned
            )
            .as_bytes(),
        );
        let mut results = self.results;
        results
            .write_all(&tail)
            .map_err(io(self.staging, "results.json"))?;
        results.finish()?;
        Ok(self.summary)
    }
}

/// What the plots read of a run, and no more: points thinned to [`MAX_PLOT_POINTS`], and a
/// pull-off run without its landmarks and warnings.
fn thinned(mut record: RunRecord) -> RunRecord {
    match &mut record.result {
        Ok(RunData::Trace(run)) => {
            if run.points.is_empty() {
                run.warnings = Vec::new();
            }
            thin(&mut run.points, MAX_PLOT_POINTS);
        }
        Ok(RunData::Profile(p)) => thin(&mut p.points, MAX_PLOT_POINTS),
        // A fit's curve has the scene's curve_points, and the plots draw all of them.
        Ok(RunData::Fit(_)) => {}
        Ok(RunData::Locus(l)) => thin_locus(l, MAX_PLOT_POINTS),
        Err(_) => {}
    }
    record
}

/// The CSV of a path's points (what [`super::path_table`] renders, without building the
/// table): `chart`, the state, the contact stiffness dF/dδ, and stability under fixed load, fixed
/// grips and each of the study's springs (1 stable, 0 not).
pub(crate) fn write_path_csv(
    out: &mut Vec<u8>,
    numbers: &mut Numbers,
    points: &[crate::models::SiPoint],
    stiffness: &[f64],
) {
    out.extend_from_slice(
        b"chart,force_N,contact_radius_m,approach_m,meniscus_radius_m,stiffness_N_per_m,\
          stable_fixed_load,stable_fixed_grips",
    );
    for k in stiffness {
        out.extend_from_slice(b",stable_k");
        out.extend_from_slice(super::names::short_number(*k).as_bytes());
    }
    out.push(b'\n');
    // A row is at most the chart's name, five numbers of up to 24 characters and the flags.
    out.reserve(points.len() * (8 + 5 * 25 + 2 * (2 + stiffness.len()) + 1));
    let flag = |out: &mut Vec<u8>, b: bool| out.extend_from_slice(if b { b",1" } else { b",0" });
    for p in points {
        out.extend_from_slice(p.chart.as_bytes());
        let s = &p.state;
        numbers.cell(out, Some(s.force));
        numbers.cell(out, Some(s.contact_radius));
        numbers.cell(out, Some(s.approach));
        numbers.cell(out, s.meniscus_radius);
        numbers.cell(out, p.slope);
        flag(out, p.stable_under(crate::models::Control::FixedLoad));
        flag(out, p.stable_under(crate::models::Control::FixedGrips));
        for i in 0..stiffness.len() {
            flag(out, p.stable_under(crate::models::Control::Spring(i)));
        }
        out.push(b'\n');
    }
}

/// The CSV of a force curve: approach then retract, each jump as two rows at one Z (`segment`
/// "approach" or "retract", `branch` "contact", "bridge" or "free").
pub(crate) fn write_force_curve_csv(
    out: &mut Vec<u8>,
    numbers: &mut Numbers,
    curve: &crate::models::ForceCurve,
) {
    out.extend_from_slice(
        b"segment,piezo_m,force_N,approach_m,contact_radius_m,meniscus_radius_m,branch\n",
    );
    for (segment, points) in [("approach", &curve.approach), ("retract", &curve.retract)] {
        for p in points {
            out.extend_from_slice(segment.as_bytes());
            numbers.cell(out, Some(p.piezo));
            numbers.cell(out, Some(p.state.force));
            numbers.cell(out, Some(p.state.approach));
            numbers.cell(out, Some(p.state.contact_radius));
            numbers.cell(out, p.state.meniscus_radius);
            out.push(b',');
            out.extend_from_slice(p.branch.as_bytes());
            out.push(b'\n');
        }
    }
}

/// A row of a pull-off table: the model's tag, "ok", "warned" or "failed", the humidity, both
/// pull-offs (empty cells where one does not exist or the run failed), the warnings' count.
fn pulloff_row(
    out: &mut Vec<u8>,
    numbers: &mut Numbers,
    model: &str,
    record: &RunRecord,
    warnings: usize,
    springs_asked: usize,
) {
    out.extend_from_slice(model.as_bytes());
    let run = record.trace();
    let status = match (run, warnings) {
        (None, _) => ",failed",
        (Some(_), 0) => ",ok",
        (Some(_), _) => ",warned",
    };
    out.extend_from_slice(status.as_bytes());
    numbers.cell(out, record.relative_humidity);
    for s in [
        run.and_then(|r| r.pulloffs.fixed_load),
        run.and_then(|r| r.pulloffs.fixed_grips),
    ] {
        numbers.cell(out, s.map(|s| s.force));
        numbers.cell(out, s.map(|s| s.contact_radius));
        numbers.cell(out, s.map(|s| s.approach));
    }
    let _ = write!(out, ",{warnings}");
    let springs = run.map_or(&[][..], |r| &r.springs[..]);
    for i in 0..springs_asked {
        let k = springs.get(i);
        numbers.cell(out, k.and_then(|k| k.jump.map(|s| s.force)));
        numbers.cell(out, k.and_then(|k| k.jump.map(|s| s.approach)));
        numbers.cell(out, k.and_then(|k| k.piezo));
        out.push(b',');
        if let Some(at) = k.and_then(|k| k.at) {
            out.extend_from_slice(at.to_string().as_bytes());
        }
        numbers.cell(out, k.and_then(|k| k.force_drop));
        numbers.cell(out, k.and_then(|k| k.jump_distance));
        numbers.cell(out, k.and_then(|k| k.energy_dissipated));
        numbers.cell(out, k.and_then(|k| k.min_force));
    }
    out.push(b'\n');
}

/// The spring columns of a pull-off table, per stiffness k: the jump (force, approach, piezo
/// position, where it lies), the force drop, how far the sphere jumps, the energy dissipated and
/// the most tensile force on the part of the path stable under that spring.
fn spring_columns(stiffness: &[f64]) -> Vec<String> {
    let quantities = [
        "jump_force_N",
        "jump_approach_m",
        "piezo_m",
        "at",
        "force_drop_N",
        "jump_distance_m",
        "energy_dissipated_J",
        "min_force_N",
    ];
    stiffness
        .iter()
        .flat_map(|&k| {
            let k = super::names::short_number(k);
            quantities.iter().map(move |q| format!("k{k}_{q}"))
        })
        .collect()
}

/// How many springs a study asked for (a failed run still fills their cells).
fn study_springs(study: Option<&Study>) -> usize {
    match study {
        Some(Study::Pulloff { stiffness, .. }) => stiffness.len(),
        _ => 0,
    }
}

/// JSON text of a value that cannot fail to serialise (strings and lists of them).
fn json<T: serde::Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".into())
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_summary_line_says_runs_warnings_failures_and_files() {
        let s = Summary {
            runs: 1,
            warned: 1,
            first_warning: Some("path / jkr / RH = 0.5: w".into()),
            ..Summary::default()
        };
        assert_eq!(
            summary_line("x", &s, 2, std::path::Path::new("out")),
            "x: 1 run, 1 with a warning (the first: path / jkr / RH = 0.5: w), no failures; \
             2 files in out"
        );
    }
    use super::*;

    /// The record written straight from a run is the record `run_json` builds, byte for byte
    /// (so a field added to `RunJson` and filled by `run_json` shows up here until
    /// `trace_record` writes it too).
    #[test]
    fn records_written_from_the_run_are_run_json_byte_for_byte() {
        let scene = crate::scene::parse(
            r#"{"name": "t", "sphere": {"radius": 5e-8, "youngs_modulus": 1e9, "poisson_ratio": 0.3},
                "relative_humidity": [1e-15, 0.05, 0.6], "model": {"kind": "meniscus"},
                "compare": [{"kind": "jkr"}, {"kind": "grobelny"},
                            {"kind": "meniscus", "molecular_film": {"thickness": 8.4e-10, "mode": "exclude"}}],
                "studies": [{"kind": "path"}, {"kind": "pulloff", "start_force": 1e-9}]}"#,
        )
        .unwrap();
        let mut checked = 0;
        crate::scene::execute(&scene, &mut |record| {
            let Ok(RunData::Trace(run)) = &record.result else {
                return;
            };
            let study = &scene.studies[record.study.unwrap()];
            let csv = matches!(study, Study::Path { .. }).then(|| "x.csv".to_string());
            let mut direct = Vec::new();
            crate::report::results::fast::trace_record(
                &mut direct,
                study.name(),
                &scene.models[record.model].tag(),
                record.relative_humidity,
                run,
                csv.as_deref(),
                record.seconds,
            );
            let built = serde_json::to_string(&run_json(&scene, &record, csv)).unwrap();
            assert_eq!(String::from_utf8(direct).unwrap(), built);
            checked += 1;
        });
        assert_eq!(checked, 24);
    }

    #[test]
    fn a_thinned_locus_lists_what_thinning_its_points_keeps() {
        let derived = crate::models::Conditions::paper_sphere(0.3)
            .derive()
            .unwrap();
        let point = |value: f64| crate::models::LocusPoint {
            value,
            derived,
            pulloffs: Default::default(),
            spring: None,
        };
        let n = 2 * MAX_PLOT_POINTS + 1;
        // The requested values falling, the continuation points between them: the plots' order
        // interleaves the two lists.
        let mut locus = Locus {
            requested: (0..n).rev().map(|i| point(2.0 * i as f64)).collect(),
            continuation: (0..n).map(|i| point(2.0 * i as f64 + 1.0)).collect(),
            events: Vec::new(),
            warnings: Vec::new(),
            stats: Default::default(),
            continued: true,
        };
        let listed = |l: &Locus| -> Vec<(f64, bool)> {
            l.points().into_iter().map(|(p, r)| (p.value, r)).collect()
        };
        let mut expected = listed(&locus);
        thin(&mut expected, MAX_PLOT_POINTS);
        thin_locus(&mut locus, MAX_PLOT_POINTS);
        assert_eq!(listed(&locus), expected);
    }

    #[test]
    fn thinning_keeps_the_ends_and_at_most_max() {
        for n in [0, 1, 5, 4000, 4001, 10_000, 1_000_003] {
            let mut v: Vec<usize> = (0..n).collect();
            thin(&mut v, MAX_PLOT_POINTS);
            assert!(v.len() <= MAX_PLOT_POINTS, "{n}: {}", v.len());
            if n > 0 {
                assert_eq!(v[0], 0);
                assert_eq!(*v.last().unwrap(), n - 1);
            }
        }
    }

    #[test]
    fn the_summary_counts_with_grammar_for_one() {
        let dir = std::path::Path::new("o");
        let none = Summary::default();
        assert_eq!(
            summary_line("s", &none, 0, dir),
            "s: 0 runs, no warnings, no failures; 0 files in o"
        );
        let many = Summary {
            runs: 3,
            warned: 2,
            first_warning: Some("a".into()),
            failed: 1,
            failures: vec!["f".into()],
        };
        assert_eq!(
            summary_line("s", &many, 1, dir),
            "s: 3 runs, 2 with warnings (the first: a), 1 failure; 1 file in o"
        );
    }
}
