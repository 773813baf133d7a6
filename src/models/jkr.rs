//! JKR (docs/physics.md, "Classical models", (42)–(44)) in Maugis units:
//! P = A³ − √(6A³), Δ = A² − (2/3)√(6A). Traced in b = √A, in which the path is smooth through
//! its end A = 0: coordinates (P, b, Δ), G = (P − b⁶ + √6 b³, Δ − b⁴ + (2/3)√6 b).
//! Fixed load P at the fold of P (A³ = 3/2), fixed grips P′ at the fold of Δ (A³ = 1/6).

use std::f64::consts::{FRAC_2_PI, PI};

use nalgebra::{matrix, vector, SMatrix, SVector};

use crate::continuation::{
    lens, Event, EventAction, FoldCondition, Heading, NoIndicator, OneChart, Problem, Record,
    Settings, Start, Stats,
};

use super::gap::hertz_gap;
use super::locus::{fold_locus, FoldSpec, LambdaFamily};
use super::path::{
    direct_trace, path_run, stable_root, LandmarkSpec, PathModel, PathRequest, Roles, Run, Trace,
};
use super::spring;
use super::{
    Conditions, Derived, Locus, Model, ModelError, Profile, Pulloffs, SiState, State, Sweep,
    Warning, Which,
};

const SQRT6: f64 = 2.449_489_742_783_178;
/// Coordinate 1: b = √A.
const ROOT_RADIUS: usize = 1;

/// The JKR path problem (no parameter: in Maugis units JKR is one curve).
#[derive(Clone, Copy, Debug, Default)]
pub struct Jkr;

const EVENTS: [Event<OneChart, NoIndicator>; 3] = [
    Event::fold("fixed load", 0, EventAction::Report),
    Event::fold("fixed grips", 2, EventAction::Report),
    Event::crossing("end", ROOT_RADIUS, 0.0, EventAction::Terminate),
];

impl Jkr {
    /// P(A) on the contact branch.
    pub(crate) fn force(a: f64) -> f64 {
        a * a * a - SQRT6 * a.powf(1.5)
    }

    /// Δ(A) on the contact branch.
    pub(crate) fn approach(a: f64) -> f64 {
        a * a - 2.0 / 3.0 * (6.0 * a).sqrt()
    }
}

/// JKR gap at x = r/a ≥ 1: Hertz (3) plus the punch, (2/3)√(6A)(1 − (2/π) arcsin(1/x)).
pub(crate) fn jkr_gap(a: f64, x: f64) -> f64 {
    let hertz = hertz_gap(a, a * (x * x - 1.0).sqrt()).value / PI;
    hertz + 2.0 / 3.0 * (6.0 * a).sqrt() * (1.0 - FRAC_2_PI * (1.0 / x).asin())
}

const LANDMARKS: [LandmarkSpec; 3] = [
    LandmarkSpec {
        event: "fixed load",
        label: "P",
        roles: Roles::FixedLoad,
        description: "JKR fixed-load pull-off: F = -3 pi R gamma",
    },
    LandmarkSpec {
        event: "fixed grips",
        label: "P'",
        roles: Roles::FixedGrips,
        description: "JKR fixed-grips pull-off: F = -(5/3) pi R gamma",
    },
    LandmarkSpec {
        event: "end",
        label: "O",
        roles: Roles::None,
        description: "end of the JKR branch, a = 0",
    },
];

impl Problem<2, 3> for Jkr {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 3] {
        ["force", "sqrt_contact_radius", "approach"]
    }
    fn residual(&self, _: OneChart, x: &SVector<f64, 3>) -> SVector<f64, 2> {
        let b = x[ROOT_RADIUS];
        let b3 = b * b * b;
        vector![
            x[0] - b3 * b3 + SQRT6 * b3,
            x[2] - b3 * b + 2.0 / 3.0 * SQRT6 * b
        ]
    }
    fn jacobian(&self, _: OneChart, x: &SVector<f64, 3>) -> SMatrix<f64, 2, 3> {
        let b = x[ROOT_RADIUS];
        let b2 = b * b;
        matrix![
            1.0, -6.0 * b2 * b2 * b + 3.0 * SQRT6 * b2, 0.0;
            0.0, -4.0 * b2 * b + 2.0 / 3.0 * SQRT6, 1.0
        ]
    }
    fn scales(&self) -> SVector<f64, 3> {
        vector![1.5, 1.0, 1.0]
    }
    fn events(&self, _: OneChart) -> &[Event<OneChart, NoIndicator>] {
        &EVENTS
    }
}

impl Jkr {
    /// The landmarks without the path, from their closed forms: the fixed-load fold at
    /// A³ = 3/2 (P = −3/2), the fixed-grips fold at A³ = 1/6 (P = −5/6), the end at A = 0; and
    /// the start on the stable branch at `start_force` (Maugis units).
    pub(crate) fn direct_landmarks(&self, start_force: f64) -> Result<Trace, ModelError> {
        // The branch equations evaluated: the start's root search, then each landmark.
        let evaluations = std::cell::Cell::new(0);
        let force = |a: f64| {
            evaluations.set(evaluations.get() + 1);
            Some(Jkr::force(a))
        };
        let a0 = stable_root(start_force, force, 1.0).map_err(|source| ModelError::Branch {
            force: start_force,
            source,
        })?;
        let state = |a: f64| {
            evaluations.set(evaluations.get() + 1);
            self.state(
                OneChart,
                &vector![Jkr::force(a), a.sqrt(), Jkr::approach(a)],
            )
        };
        let start = state(a0);
        let located = [
            ("fixed load", state(1.5f64.cbrt())),
            ("fixed grips", state(6f64.cbrt().recip())),
            ("end", state(0.0)),
        ];
        let stats = Stats {
            residual_evaluations: evaluations.get(),
            ..Stats::default()
        };
        Ok(direct_trace(self, start, &located, stats))
    }
}

impl PathModel<2, 3> for Jkr {
    fn start(&self, force: f64) -> Result<Start<OneChart, 3>, ModelError> {
        let a = stable_root(force, |a| Some(Jkr::force(a)), 1.0)
            .map_err(|source| ModelError::Branch { force, source })?;
        Ok(Start {
            chart: OneChart,
            point: vector![Jkr::force(a), a.sqrt(), Jkr::approach(a)],
            fixed: ROOT_RADIUS,
            heading: Heading::decreasing(ROOT_RADIUS),
        })
    }

    fn state(&self, _: OneChart, x: &SVector<f64, 3>) -> State {
        State {
            force: x[0],
            contact_radius: x[ROOT_RADIUS] * x[ROOT_RADIUS],
            approach: x[2],
            meniscus_radius: None,
        }
    }

    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }
}

/// The JKR model as the rest of the program sees it (it has no options).
#[derive(Clone, Copy, Debug, Default)]
pub struct JkrModel;

impl JkrModel {
    /// Its name in scenes and outputs.
    pub(crate) const KIND: &'static str = "jkr";
}

impl Model for JkrModel {
    fn kind(&self) -> &'static str {
        JkrModel::KIND
    }
    fn name(&self) -> String {
        "JKR".into()
    }

    fn path(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        path_run(
            &Jkr,
            &conditions.derive()?,
            request,
            Record::Points,
            Vec::new(),
        )
    }

    /// The closed forms (docs/physics.md (44)): no path is traced.
    fn pulloff(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        super::checked(self, conditions, request)?;
        let d = conditions.derive()?;
        if !request.springs.is_empty() {
            // The jumps under springs need the path.
            return path_run(&Jkr, &d, request, Record::EventsOnly, Vec::new());
        }
        let t = Jkr.direct_landmarks(request.start_force / d.units.force)?;
        Ok(Run::from_trace(&d, t, Vec::new()))
    }

    /// The closed forms' pull-offs (springs: the run's).
    fn pulloffs(
        &self,
        conditions: &Conditions,
        derived: &Derived,
        request: &PathRequest,
        warnings: &mut Vec<Warning>,
    ) -> Result<Pulloffs<SiState>, ModelError> {
        if !request.springs.is_empty() {
            return super::pulloffs_of_run(self, conditions, request, warnings);
        }
        let t = Jkr.direct_landmarks(request.start_force / derived.units.force)?;
        Ok(t.pulloffs_si(derived, warnings))
    }

    /// JKR's pull-offs are constants in Maugis units: their derivative in ln λ is zero.
    fn pulloff_lambda_derivative(
        &self,
        _conditions: &Conditions,
        which: Which,
        _settings: &Settings,
    ) -> Option<Result<(State, State), ModelError>> {
        let a: f64 = match which {
            Which::FixedLoad => 1.5f64.cbrt(),
            Which::FixedGrips => 6f64.cbrt().recip(),
        };
        let state = Jkr.state(
            OneChart,
            &vector![Jkr::force(a), a.sqrt(), Jkr::approach(a)],
        );
        let zero = State {
            force: 0.0,
            contact_radius: 0.0,
            approach: 0.0,
            meniscus_radius: None,
        };
        Some(Ok((state, zero)))
    }

    fn profile(&self, conditions: &Conditions, force: f64) -> Result<Profile, ModelError> {
        let d = conditions.derive()?;
        let p = force / d.units.force;
        let b = Jkr.start(p)?.point[ROOT_RADIUS];
        let a = b * b;
        Ok(Profile::new(&d, p, a, None, move |rho| jkr_gap(a, rho / a)))
    }

    /// Every sweep of the conditions: JKR in Maugis units has no parameter at all.
    fn lambda_family(&self, sweep: Sweep) -> bool {
        sweep != Sweep::Stiffness
    }

    fn locus(
        &self,
        base: &Conditions,
        sweep: Sweep,
        values: &[f64],
        settings: &Settings,
    ) -> Result<Locus, ModelError> {
        if sweep == Sweep::Stiffness {
            return spring::locus(&Jkr, &base.derive()?, values, settings);
        }
        // A fold curve of JKR in ln λ is a line: the lens changes nothing.
        let run = |name: &'static str, coordinate: usize| {
            move |ln: &[f64], range: (f64, f64)| {
                let unchanged = lens("ln_lambda", move |_: &Jkr| range.0, |j: &Jkr, _| *j);
                let spec = FoldSpec {
                    landmark: name,
                    condition: FoldCondition::coordinate(coordinate),
                    ends: vec![],
                };
                fold_locus(&Jkr, unchanged, &spec, range, ln, settings)
            }
        };
        let family = LambdaFamily {
            base,
            sweep,
            values,
        };
        family.locus(&run("fixed load", 0), Some(&run("fixed grips", 2)))
    }
}
