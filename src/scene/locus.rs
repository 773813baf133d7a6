//! The `pulloff_locus` study: per model, its pull-offs against a parameter, by continuing the
//! folds themselves (meniscus, Maugis–Dugdale, JKR) or, for models whose pull-off is not a fold
//! (DMT, Bradley, Grobelny, the film-excluded meniscus), by pull-off runs at each value.

use std::collections::BTreeMap;
use std::time::Instant;

use crate::continuation::{FoldCondition, Parametric, Settings, Stats};
use crate::models::jkr::Jkr;
use crate::models::locus::{fold_locus, fold_reaches_point_contact, FoldSpec, Sweep};
use crate::models::maugis_dugdale::MaugisDugdale;
use crate::models::meniscus::{FilmMode, Geometry, Meniscus};
use crate::models::{run, Derived, Model, ModelError, ModelKind, ModelSpec, SiState, State};
use crate::report::csv::Table;
use crate::report::results::{LocusEntryJson, LocusEventJson, RunJson, StateJson, StatsJson};

use super::run::{model_settings, Outcome, PulloffRecord};
use super::Scene;

/// One point of a locus in SI: the parameter's value, its two pull-offs, and its origin.
struct Entry {
    value: f64,
    fixed_load: Option<SiState>,
    fixed_grips: Option<SiState>,
    requested: bool,
}

/// A point of both fold curves at one λ (Maugis units).
struct ContinuedPoint {
    lambda: f64,
    fixed_load: Option<State>,
    fixed_grips: Option<State>,
    /// Its index among the requested values, or `None` where the continuation landed.
    requested: Option<usize>,
}

struct Continued {
    points: Vec<ContinuedPoint>,
    events: Vec<(&'static str, &'static str, f64, State)>,
    stats: Stats,
    warnings: Vec<String>,
}

/// Continues the fixed-load fold (and the fixed-grips one) of a model in ln λ, reading both at
/// the requested λ and at every point where the fixed-load curve landed.
#[allow(clippy::too_many_arguments)]
fn continued<
    Mo: Model<M, N> + Parametric<M, N>,
    const M: usize,
    const N: usize,
    const M1: usize,
    const N1: usize,
>(
    load: (&Mo, f64, FoldSpec),
    grips: Option<(&Mo, f64, FoldSpec)>,
    lambdas: &[f64],
    settings: &Settings,
) -> Result<Continued, ModelError> {
    let lo = lambdas.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = lambdas.iter().copied().fold(0.0, f64::max);
    let (model, lambda0, spec) = load;
    let l = fold_locus::<Mo, M, N, M1, N1>(model, lambda0, &spec, (lo, hi), lambdas, settings)?;
    let mut stats = l.stats;
    let mut events: Vec<_> = l
        .events
        .iter()
        .map(|(n, p)| (*n, "fixed_load", p.lambda, p.state))
        .collect();
    // Every requested λ, then the landing points not already requested.
    let mut wanted: Vec<(f64, Option<State>, Option<usize>)> = lambdas
        .iter()
        .zip(&l.sampled)
        .enumerate()
        .map(|(i, (&lambda, p))| (lambda, p.map(|p| p.state), Some(i)))
        .collect();
    for a in &l.accepted {
        if !lambdas.iter().any(|&r| (r - a.lambda).abs() <= 1e-14 * r) {
            wanted.push((a.lambda, Some(a.state), None));
        }
    }
    let mut warnings = Vec::new();
    let grips_states: Vec<Option<State>> = match grips {
        None => vec![None; wanted.len()],
        Some((gmodel, g0, gspec)) => {
            let at: Vec<f64> = wanted.iter().map(|w| w.0).collect();
            match fold_locus::<Mo, M, N, M1, N1>(gmodel, g0, &gspec, (lo, hi), &at, settings) {
                Ok(g) => {
                    stats += g.stats;
                    events.extend(
                        g.events
                            .iter()
                            .map(|(n, p)| (*n, "fixed_grips", p.lambda, p.state)),
                    );
                    g.sampled.iter().map(|p| p.map(|p| p.state)).collect()
                }
                Err(ModelError::Unsupported(why)) => {
                    warnings.push(format!("no fixed-grips locus: {why}"));
                    vec![None; wanted.len()]
                }
                Err(e) => return Err(e),
            }
        }
    };
    let mut points: Vec<_> = wanted
        .into_iter()
        .zip(grips_states)
        .map(
            |((lambda, fixed_load, requested), fixed_grips)| ContinuedPoint {
                lambda,
                fixed_load,
                fixed_grips,
                requested,
            },
        )
        .collect();
    points.sort_by(|a, b| b.lambda.total_cmp(&a.lambda));
    Ok(Continued {
        points,
        events,
        stats,
        warnings,
    })
}

/// Whether `spec`'s pull-offs form exact one-parameter families in λ for `sweep`.
fn continuable(spec: &ModelSpec, sweep: Sweep) -> bool {
    match spec.kind {
        ModelKind::Jkr | ModelKind::MaugisDugdale => true,
        ModelKind::Meniscus => {
            let film_excluded =
                matches!(spec.meniscus.film, Some(f) if f.mode == FilmMode::Exclude);
            // The exact sphere adds ℓ/R, which only a humidity sweep leaves unchanged.
            !film_excluded
                && (spec.meniscus.geometry == Geometry::Paraboloid
                    || sweep == Sweep::RelativeHumidity)
        }
        _ => false,
    }
}

fn by_continuation(
    spec: &ModelSpec,
    derived: &[Derived],
    settings: &Settings,
) -> Result<Continued, ModelError> {
    let lambdas: Vec<f64> = derived.iter().map(|d| d.lambda).collect();
    let first = &derived[0];
    let (i_max, _) =
        lambdas.iter().enumerate().fold(
            (0, 0.0),
            |best, (i, &l)| if l > best.1 { (i, l) } else { best },
        );
    match spec.kind {
        ModelKind::Meniscus => {
            let m = Meniscus::new(first, spec.meniscus)?;
            let load = FoldSpec {
                landmark: "C",
                condition: FoldCondition::Indicator { id: 0 },
                ends: vec![],
            };
            let grips = FoldSpec {
                landmark: "H",
                condition: FoldCondition::Tangent { coordinate: 2 },
                ends: vec![],
            };
            continued::<_, 3, 4, 4, 5>(
                (&m, first.lambda, load),
                Some((&m, first.lambda, grips)),
                &lambdas,
                settings,
            )
        }
        ModelKind::MaugisDugdale => {
            let m = MaugisDugdale::new(first.lambda)?;
            // The fixed-grips fold exists only at large λ: start it at the largest.
            let g = MaugisDugdale::new(lambdas[i_max])?;
            let load = FoldSpec {
                landmark: "C",
                condition: FoldCondition::Indicator { id: 0 },
                ends: vec![],
            };
            let grips = FoldSpec {
                landmark: "G",
                condition: FoldCondition::Indicator { id: 1 },
                ends: vec![fold_reaches_point_contact()],
            };
            continued::<_, 3, 4, 4, 5>(
                (&m, first.lambda, load),
                Some((&g, lambdas[i_max], grips)),
                &lambdas,
                settings,
            )
        }
        _ => {
            let j = Jkr::default();
            let load = FoldSpec {
                landmark: "fixed load",
                condition: FoldCondition::Tangent { coordinate: 0 },
                ends: vec![],
            };
            let grips = FoldSpec {
                landmark: "fixed grips",
                condition: FoldCondition::Tangent { coordinate: 2 },
                ends: vec![],
            };
            continued::<_, 2, 3, 3, 4>(
                (&j, first.lambda, load),
                Some((&j, first.lambda, grips)),
                &lambdas,
                settings,
            )
        }
    }
}

fn key(sweep: Sweep, value: f64) -> BTreeMap<&'static str, f64> {
    BTreeMap::from([(sweep.name(), value)])
}

/// Runs the locus of one model and records it (one run, one CSV, pull-off records for plots).
pub(crate) fn locus_run(
    scene: &Scene,
    spec: &ModelSpec,
    sweep: Sweep,
    values: &[f64],
    out: &mut Outcome,
) {
    let clock = Instant::now();
    let base = scene.conditions;
    let derived: Result<Vec<Derived>, _> = values.iter().map(|&v| sweep.derive(&base, v)).collect();
    let derived = match derived {
        Ok(d) => d,
        Err(e) => {
            out.failures += 1;
            out.runs.push(locus_failed(spec, sweep, e.to_string()));
            return;
        }
    };
    let settings = model_settings(&scene.settings, false);
    let mut warnings = Vec::new();
    let mut stats = Stats::default();
    let mut entries: Vec<Entry> = Vec::new();
    let mut events_json = Vec::new();
    if continuable(spec, sweep) {
        let c = match by_continuation(spec, &derived, &settings) {
            Ok(c) => c,
            Err(e) => {
                out.failures += 1;
                out.runs.push(locus_failed(spec, sweep, e.to_string()));
                return;
            }
        };
        stats += c.stats;
        warnings.extend(c.warnings);
        let reference = (values[0], derived[0].lambda);
        for p in c.points {
            let (value, d) = match p.requested {
                Some(i) => (values[i], derived[i]),
                None => {
                    let v = sweep.value_at(reference, p.lambda);
                    match sweep.derive(&base, v) {
                        Ok(d) => (v, d),
                        Err(_) => continue,
                    }
                }
            };
            entries.push(Entry {
                value,
                fixed_load: p.fixed_load.map(|s| s.si(&d.units)),
                fixed_grips: p.fixed_grips.map(|s| s.si(&d.units)),
                requested: p.requested.is_some(),
            });
        }
        for (name, pulloff, lambda, state) in c.events {
            let v = sweep.value_at(reference, lambda);
            if let Ok(d) = sweep.derive(&base, v) {
                events_json.push(LocusEventJson {
                    name,
                    pulloff,
                    parameter: BTreeMap::from([(sweep.name(), v), ("lambda", lambda)]),
                    state: (&state.si(&d.units)).into(),
                });
            }
        }
    } else {
        warnings.push(format!(
            "{}: computed point by point (its pull-off is not a fold that can be continued)",
            spec.kind.name()
        ));
        for &v in values {
            match run(spec, &sweep.conditions(&base, v), &settings, 0.0) {
                Ok(r) => {
                    stats += r.stats;
                    entries.push(Entry {
                        value: v,
                        fixed_load: r.fixed_load,
                        fixed_grips: r.fixed_grips,
                        requested: true,
                    });
                }
                Err(e) => warnings.push(format!("at {} = {v}: {e}", sweep.name())),
            }
        }
    }
    // Film validity, once for the run.
    if let Some(f) = spec
        .meniscus
        .film
        .filter(|_| spec.kind == ModelKind::Meniscus)
    {
        let below = values
            .iter()
            .zip(&derived)
            .filter(|(_, d)| d.meniscus_height < f.thickness)
            .count();
        if below > 0 {
            warnings.push(format!(
                "{below} of {} values have z* below the film thickness h_m = {:.3e} m: no \
                 meniscus can form there, outside the model's validity",
                values.len(),
                f.thickness
            ));
        }
    }
    for e in &entries {
        let d = sweep.derive(&base, e.value);
        if let Ok(d) = d {
            out.pulloffs.push(PulloffRecord {
                model: spec.kind,
                sweep,
                value: e.value,
                fixed_load: e.fixed_load,
                fixed_grips: e.fixed_grips,
                meniscus_height: d.meniscus_height,
                point_contact_force: d.point_contact_force(),
                from_locus: true,
            });
        }
    }
    let name = format!("locus_{}_{}.csv", spec.kind.name(), sweep.name());
    let cells = |s: &Option<SiState>| match s {
        Some(s) => [Some(s.force), Some(s.contact_radius), Some(s.approach)],
        None => [None; 3],
    };
    let table = Table {
        columns: vec![
            sweep.name(),
            "fixed_load_force_N",
            "fixed_load_contact_radius_m",
            "fixed_load_approach_m",
            "fixed_grips_force_N",
            "fixed_grips_contact_radius_m",
            "fixed_grips_approach_m",
        ],
        label: Some("source"),
        rows: entries
            .iter()
            .map(|e| {
                let mut row = vec![Some(e.value)];
                row.extend(cells(&e.fixed_load));
                row.extend(cells(&e.fixed_grips));
                (source(e.requested).to_string(), row)
            })
            .collect(),
    };
    let record = RunJson {
        parameter: Some(sweep.name()),
        locus: Some(
            entries
                .iter()
                .map(|e| LocusEntryJson {
                    parameter: key(sweep, e.value),
                    fixed_load: e.fixed_load.as_ref().map(StateJson::from),
                    fixed_grips: e.fixed_grips.as_ref().map(StateJson::from),
                    source: source(e.requested),
                })
                .collect(),
        ),
        locus_events: Some(events_json),
        csv: Some(name.clone()),
        warnings,
        stats: StatsJson::new(&stats, clock.elapsed().as_secs_f64()),
        ..RunJson::new("pulloff_locus", spec.kind.name(), None)
    };
    if !(record.is_finite() && table.is_finite()) {
        out.failures += 1;
        out.runs.push(locus_failed(
            spec,
            sweep,
            "a computed value is not finite".into(),
        ));
        return;
    }
    out.tables.push((name, table));
    out.runs.push(record);
}

fn source(requested: bool) -> &'static str {
    if requested {
        "requested"
    } else {
        "continuation"
    }
}

fn locus_failed(spec: &ModelSpec, sweep: Sweep, error: String) -> RunJson {
    RunJson {
        parameter: Some(sweep.name()),
        error: Some(format!(
            "run pulloff_locus / {} over {}: {error}",
            spec.kind.name(),
            sweep.name()
        )),
        ..RunJson::new("pulloff_locus", spec.kind.name(), None)
    }
}
