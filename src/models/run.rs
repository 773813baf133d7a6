//! One model at one set of conditions, in SI: the library entry point the scenes call.

use crate::continuation::{Settings, Stats, Termination};

use super::bradley::Bradley;
use super::dmt::Dmt;
use super::jkr::Jkr;
use super::maugis_dugdale::MaugisDugdale;
use super::meniscus::{FilmMode, Meniscus, MeniscusOptions, MeniscusWithFilm};
use super::{trace, Conditions, Derived, ModelError, ModelKind, Roles, SiState, Trace};

/// Which model, with its options.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelSpec {
    pub kind: ModelKind,
    /// Used by the meniscus model (and the geometry by Bradley's).
    pub meniscus: MeniscusOptions,
}

impl ModelSpec {
    pub fn new(kind: ModelKind) -> Self {
        Self {
            kind,
            meniscus: MeniscusOptions::default(),
        }
    }
}

/// A landmark in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct SiLandmark {
    pub label: &'static str,
    pub description: &'static str,
    pub roles: Roles,
    pub state: SiState,
}

/// A point of a path in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct SiPoint {
    pub chart: &'static str,
    pub state: SiState,
}

/// The outcome of one model at one set of conditions, in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    pub kind: ModelKind,
    pub derived: Derived,
    /// Points of the path (empty unless `settings.store_points`).
    pub points: Vec<SiPoint>,
    pub landmarks: Vec<SiLandmark>,
    pub fixed_load: Option<SiState>,
    pub fixed_grips: Option<SiState>,
    pub warnings: Vec<String>,
    pub stats: Stats,
}

/// Traces `spec` at `conditions` from the load `start_force` (N) and returns its path (if
/// `settings.store_points`), landmarks and pull-offs in SI, with validity warnings.
pub fn run(
    spec: &ModelSpec,
    conditions: &Conditions,
    settings: &Settings,
    start_force: f64,
) -> Result<Run, ModelError> {
    let derived = conditions.derive()?;
    let p0 = start_force / derived.units.force;
    let trace = match spec.kind {
        ModelKind::Meniscus => match spec.meniscus.film {
            Some(film) if film.mode == FilmMode::Exclude => {
                match MeniscusWithFilm::new(&derived, spec.meniscus.geometry, film)? {
                    Some(model) => trace(&model, settings, p0)?,
                    None => return Ok(no_meniscus(&derived, film.thickness)),
                }
            }
            _ => trace(&Meniscus::new(&derived, spec.meniscus)?, settings, p0)?,
        },
        ModelKind::Jkr => trace(&Jkr::default(), settings, p0)?,
        ModelKind::Dmt => trace(&Dmt::new(derived.meniscus_height_maugis()), settings, p0)?,
        ModelKind::Bradley => trace(
            &Bradley::new(&derived, spec.meniscus.geometry),
            settings,
            p0,
        )?,
        ModelKind::MaugisDugdale => trace(&MaugisDugdale::new(derived.lambda)?, settings, p0)?,
        ModelKind::Grobelny => grobelny(&derived, spec.meniscus)?,
    };
    Ok(to_si(spec.kind, &derived, trace))
}

fn grobelny(derived: &Derived, options: MeniscusOptions) -> Result<Trace, ModelError> {
    let model = Meniscus::new(
        derived,
        MeniscusOptions {
            film: None,
            ..options
        },
    )?;
    let state = model.grobelny_pulloff().ok_or_else(|| ModelError::Start {
        force: 0.0,
        reason: "no zero-load contact state".into(),
    })?;
    Ok(Trace {
        points: Vec::new(),
        landmarks: vec![super::Landmark {
            label: "G",
            description: "Grobelny et al.: the capillary force at zero load taken as pull-off \
                          (F_H dropped from the force balance)",
            roles: Roles::FIXED_LOAD,
            arclength: 0.0,
            state,
        }],
        fixed_load: Some(state),
        fixed_grips: None,
        warnings: vec![
            "grobelny: a pull-off value, not a path; it has no fixed-grips value".into(),
        ],
        stats: Stats::default(),
        termination: Termination::Event("G"),
    })
}

fn no_meniscus(derived: &Derived, thickness: f64) -> Run {
    Run {
        kind: ModelKind::Meniscus,
        derived: *derived,
        points: Vec::new(),
        landmarks: Vec::new(),
        fixed_load: None,
        fixed_grips: None,
        warnings: vec![format!(
            "z* = {:.4e} m does not exceed the molecular film thickness h_m = {:.4e} m: with the \
             film excluded no meniscus forms, there is no adhesion and no pull-off",
            derived.meniscus_height, thickness
        )],
        stats: Stats::default(),
    }
}

fn to_si(kind: ModelKind, derived: &Derived, trace: Trace) -> Run {
    let u = &derived.units;
    let r = derived.radius;
    let mut warnings = trace.warnings;
    let landmarks: Vec<SiLandmark> = trace
        .landmarks
        .iter()
        .map(|l| SiLandmark {
            label: l.label,
            description: l.description,
            roles: l.roles,
            state: l.state.si(u),
        })
        .collect();
    for l in &landmarks {
        let a = l.state.contact_radius / r;
        if a > 0.1 {
            warnings.push(format!(
                "Hertz needs a << R: a/R = {a:.3} at landmark {} (above 0.1)",
                l.label
            ));
        }
        if let Some(a1) = l.state.meniscus_radius.map(|m| m / r) {
            if a1 > 0.5 {
                warnings.push(format!(
                    "the meniscus needs a1 << R: a1/R = {a1:.3} at landmark {} (above 0.5)",
                    l.label
                ));
            }
        }
    }
    Run {
        kind,
        derived: *derived,
        points: trace
            .points
            .iter()
            .map(|p| SiPoint {
                chart: p.chart,
                state: p.state.si(u),
            })
            .collect(),
        landmarks,
        fixed_load: trace.fixed_load.map(|s| s.si(u)),
        fixed_grips: trace.fixed_grips.map(|s| s.si(u)),
        warnings,
        stats: trace.stats,
    }
}
