//! The paper's meniscus model (docs/physics.md, "The meniscus model", (1)–(10)) in Maugis units,
//! with its options (contact angle through the liquid; the molecular film as a validity check or
//! excluded from the meniscus; the exact-sphere geometry), as one [`Model`].
//!
//! - `params`: the equations shared by both variants (and by Bradley's and Grobelny's models).
//! - `plain`: the model without film exclusion, (P, A, Δ, u), and its direct pull-off route.
//! - `angle`: the paraboloid's fold C and zero-load point A in closed form in θ = atan2(u, A),
//!   from the first guesses of `fold_fit` (written by scripts/fold_fit.py).
//! - `film`: the model with the film excluded, (P, A, Δ, u, u_m).

mod angle;
mod film;
mod fold_fit;
mod params;
mod plain;

pub use film::{FilmChart, MeniscusWithFilm};
pub(crate) use params::Params;
pub use plain::{Meniscus, MeniscusChart, Slope};

use crate::continuation::{FoldCondition, Record, Settings};

use super::gap::Shape;
use super::locus::{fold_run, point_by_point, FoldSpec, LambdaFamily};
use super::path::{direct_pulloffs, path_run, recording, trace, PathRequest, Run};
use super::spring;
use super::warning::{Format, Piece};
use super::{
    fold_sensitivity, Conditions, Derived, InputError, Locus, Model, ModelError, ModelRef, Profile,
    Pulloffs, SiState, State, Sweep, Warning, Which,
};

pub(crate) use super::path::{APPROACH, FORCE};
/// The contact radius A.
pub(crate) const RADIUS: usize = 1;
/// u = √(A₁² − A²) in contact, A₁ on the bridge.
pub(crate) const WIDTH: usize = 3;

/// Undeformed shape outside the contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Geometry {
    /// r²/2R: exact Hertz.
    #[default]
    Paraboloid,
    /// R − √(R² − r²) in the undeformed part of the gap.
    Sphere,
}

impl Geometry {
    /// The file-name tag of the model `kind` on this shape: `kind`, with "-sphere" on the exact
    /// sphere.
    pub(crate) fn tag(self, kind: &str) -> String {
        match self {
            Geometry::Paraboloid => kind.to_string(),
            Geometry::Sphere => format!("{kind}-sphere"),
        }
    }

    /// The gap shape at `derived` (the sphere needs ℓ/R).
    pub(crate) fn shape(self, derived: &Derived) -> Shape {
        Shape {
            sphere_slenderness: match self {
                Geometry::Paraboloid => None,
                Geometry::Sphere => Some(derived.units.slenderness),
            },
        }
    }
}

/// What a molecular water film of thickness h_m does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilmMode {
    /// Only flag z* < h_m (no meniscus can form there: the paper's dashed curve).
    Validity,
    /// The Laplace pressure acts only where h_m ≤ z ≤ z*.
    Exclude,
}

/// A molecular water film.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MolecularFilm {
    /// h_m (m), > 0 (the paper: 8.4e-10, two hydrogen-bonded water molecules).
    pub thickness: f64,
    /// "validity": flag z* < h_m only; "exclude": no Laplace pressure where z < h_m.
    pub mode: FilmMode,
}

/// The meniscus model with its options, as the rest of the program sees it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeniscusModel {
    /// The undeformed shape.
    pub geometry: Geometry,
    /// The molecular film, if any.
    pub film: Option<MolecularFilm>,
}

/// The thicknesses a molecular film may have (m): below an atom there is no film, above a
/// micrometre no molecular one. It must also be thinner than the sphere ([`Model::check`]).
pub(crate) const FILM_THICKNESS: (f64, f64) = (1e-12, 1e-6);

/// `thickness` if it is within [`FILM_THICKNESS`], else the error naming the option.
fn check_film_thickness(thickness: f64) -> Result<(), InputError> {
    let (lo, hi) = FILM_THICKNESS;
    if thickness >= lo && thickness <= hi {
        Ok(())
    } else {
        Err(InputError::new(
            "molecular_film.thickness",
            format!("{thickness:?}"),
            format!("{lo:e} <= thickness <= {hi:e} m (a molecular film)"),
        ))
    }
}

impl MeniscusModel {
    /// Its name in scenes and outputs.
    pub(crate) const KIND: &'static str = "meniscus";

    /// The model of shape `geometry` with the molecular film `film`, checked: `Err` names the
    /// option `molecular_film.thickness` when the film's thickness is outside
    /// [`FILM_THICKNESS`] (its thickness against the sphere is [`Model::check`]'s).
    pub(crate) fn new(geometry: Geometry, film: Option<MolecularFilm>) -> Result<Self, InputError> {
        if let Some(f) = film {
            check_film_thickness(f.thickness)?;
        }
        Ok(MeniscusModel { geometry, film })
    }

    fn excluded_film(&self) -> Option<f64> {
        self.film
            .filter(|f| f.mode == FilmMode::Exclude)
            .map(|f| f.thickness)
    }

    /// The warning of a film thicker than the meniscus (validity mode: outside the model).
    fn validity(&self, derived: &Derived) -> Vec<String> {
        self.validity_warning(derived)
            .map(|w| w.to_string())
            .into_iter()
            .collect()
    }

    /// The film's validity warning, where the film is a validity threshold this humidity's
    /// meniscus is below.
    fn validity_warning(&self, derived: &Derived) -> Option<Warning> {
        static BELOW_FILM: [Piece; 5] = [
            Piece::Text("z* = "),
            Piece::Value(0, Format::Sci4),
            Piece::Text(" m is below the molecular film thickness h_m = "),
            Piece::Value(1, Format::Sci4),
            Piece::Text(
                " m: no meniscus can form at this humidity, the model is outside its validity",
            ),
        ];
        match self.film {
            Some(f) if f.mode == FilmMode::Validity && derived.meniscus_height < f.thickness => {
                let values = [derived.meniscus_height, f.thickness];
                Some(Warning::of(&BELOW_FILM, ("", ""), values))
            }
            _ => None,
        }
    }

    fn no_meniscus(derived: &Derived, thickness: f64) -> Run {
        Run::empty(
            derived,
            vec![format!(
                "z* = {:.4e} m does not exceed the molecular film thickness h_m = {:.4e} m: with \
                 the film excluded no meniscus forms, there is no adhesion and no pull-off",
                derived.meniscus_height, thickness
            )],
        )
    }

    fn run(
        &self,
        conditions: &Conditions,
        request: &PathRequest,
        record: Record,
    ) -> Result<Run, ModelError> {
        let d = conditions.derive()?;
        match self.excluded_film() {
            Some(h) => match MeniscusWithFilm::new(&d, self.geometry, h)? {
                Some(m) => path_run(&m, &d, request, record, Vec::new()),
                None => Ok(Self::no_meniscus(&d, h)),
            },
            None => {
                let m = Meniscus::new(&d, self.geometry)?;
                if record == Record::EventsOnly && request.springs.is_empty() {
                    let settings = recording(&request.settings, Record::EventsOnly);
                    let p0 = request.start_force / d.units.force;
                    let t = match m.direct_landmarks(&settings, p0) {
                        Some(t) => t,
                        None => trace(&m, &settings, p0)?,
                    };
                    return Ok(Run::from_trace(&d, t, self.validity(&d)));
                }
                path_run(&m, &d, request, record, self.validity(&d))
            }
        }
    }
}

impl Model for MeniscusModel {
    fn kind(&self) -> &'static str {
        MeniscusModel::KIND
    }

    fn check(&self, conditions: &Conditions) -> Result<(), InputError> {
        if let Some(f) = self.film {
            check_film_thickness(f.thickness)?;
        }
        match self.film {
            Some(f) if f.thickness >= conditions.sphere.radius => Err(InputError::new(
                "molecular_film.thickness",
                format!("{:?}", f.thickness),
                format!(
                    "a film thinner than the sphere's radius R = {:?} m",
                    conditions.sphere.radius
                ),
            )),
            _ => Ok(()),
        }
    }

    fn tag(&self) -> String {
        let mut tag = self.geometry.tag(Self::KIND);
        if let Some(f) = self.film {
            let mode = match f.mode {
                FilmMode::Validity => "validity",
                FilmMode::Exclude => "exclude",
            };
            tag.push_str(&format!("-film-{mode}-{:e}", f.thickness));
        }
        tag
    }

    fn name(&self) -> String {
        let mut label = String::from("meniscus model");
        if self.geometry == Geometry::Sphere {
            label.push_str(", exact sphere");
        }
        if self.excluded_film().is_some() {
            label.push_str(", film excluded");
        }
        label
    }

    /// The pull-offs directly where the model can (Newton on each landmark's own system, see
    /// [`Meniscus::direct_landmarks`]; the run's method says which), else from the traced path.
    fn pulloff(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        crate::models::checked(self, conditions, request)?;
        self.run(conditions, request, Record::EventsOnly)
    }

    fn path(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        crate::models::checked(self, conditions, request)?;
        self.run(conditions, request, Record::Points)
    }

    /// The direct landmarks' pull-offs (the film-excluded model and springs: the run's).
    fn pulloffs(
        &self,
        conditions: &Conditions,
        derived: &Derived,
        request: &PathRequest,
        warnings: &mut Vec<Warning>,
    ) -> Result<Pulloffs<SiState>, ModelError> {
        if self.excluded_film().is_some() || !request.springs.is_empty() {
            return crate::models::pulloffs_of_run(self, conditions, request, warnings);
        }
        let m = Meniscus::new(derived, self.geometry)?;
        warnings.extend(self.validity_warning(derived));
        let p0 = request.start_force / derived.units.force;
        match m.direct_states(&request.settings, p0) {
            Some((start, located, _)) => {
                Ok(direct_pulloffs(&m, start, &located, derived, warnings))
            }
            None => {
                let t = trace(&m, &recording(&request.settings, Record::EventsOnly), p0)?;
                Ok(t.pulloffs_si(derived, warnings))
            }
        }
    }

    fn profile(&self, conditions: &Conditions, force: f64) -> Result<Profile, ModelError> {
        let d = conditions.derive()?;
        let p = force / d.units.force;
        let shape = self.geometry.shape(&d);
        // The deformed gap is Hertz's either way; the film, when excluded, changes the
        // equilibrium (less pull, a smaller contact) and so the profile.
        let (a, u) = match self.excluded_film() {
            Some(h) => match MeniscusWithFilm::new(&d, self.geometry, h)? {
                Some(m) => {
                    let x = crate::models::PathModel::start(&m, p)?.point;
                    (x[RADIUS], x[WIDTH])
                }
                None => {
                    // No meniscus, no adhesion: a Hertz contact, which carries no tension.
                    if !(p >= 0.0) {
                        return Err(ModelError::Start {
                            force: p,
                            reason: "with the film excluded there is no meniscus at this \
                                     humidity, so no adhesion to hold a tension"
                                .into(),
                        });
                    }
                    return Ok(Profile::hertz(&d, p, p.cbrt(), None, shape));
                }
            },
            None => {
                let x =
                    crate::models::PathModel::start(&Meniscus::new(&d, self.geometry)?, p)?.point;
                (x[RADIUS], x[WIDTH])
            }
        };
        let mut profile = Profile::hertz(&d, p, a, Some(a.hypot(u)), shape);
        profile.warnings = self.validity(&d);
        Ok(profile)
    }

    fn pulloff_lambda_derivative(
        &self,
        conditions: &Conditions,
        which: Which,
        settings: &Settings,
    ) -> Option<Result<(State, State), ModelError>> {
        if self.excluded_film().is_some() {
            return None;
        }
        let run = || -> Result<(State, State), ModelError> {
            let d = conditions.derive()?;
            let m = Meniscus::new(&d, self.geometry)?;
            let (a0, u0) = m.zero_load();
            let (chart, condition, guess) = match which {
                Which::FixedLoad => (
                    MeniscusChart::Contact,
                    FoldCondition::Indicator(Slope::Load),
                    nalgebra::vector![0.0, a0, a0 * a0, u0],
                ),
                Which::FixedGrips => (
                    MeniscusChart::Bridge,
                    FoldCondition::coordinate(APPROACH),
                    nalgebra::vector![0.0, 0.0, -2.0 / (std::f64::consts::PI * d.lambda), 0.0],
                ),
            };
            let (x, dx) = fold_sensitivity(
                &m,
                Meniscus::ln_lambda(),
                chart,
                condition,
                &guess,
                settings,
            )?;
            let state = crate::models::PathModel::state(&m, chart, &x);
            // The derivative's state: P, A, Δ as such; a₁ = √(A² + u²) by the chain rule.
            let a1 = state.meniscus_radius.unwrap_or(0.0);
            let contact = chart == MeniscusChart::Contact;
            let (a, u) = (if contact { x[RADIUS] } else { 0.0 }, x[WIDTH]);
            let da = if contact { dx[RADIUS] } else { 0.0 };
            let d_a1 = if a1 > 0.0 {
                (a * da + u * dx[WIDTH]) / a1
            } else {
                0.0
            };
            Ok((
                state,
                State {
                    force: dx[FORCE],
                    contact_radius: da,
                    approach: dx[APPROACH],
                    meniscus_radius: Some(d_a1),
                },
            ))
        };
        Some(run())
    }

    fn with_option(&self, name: &str, value: f64) -> Option<ModelRef> {
        match (name, self.film) {
            ("film_thickness", Some(f)) => Some(std::sync::Arc::new(MeniscusModel {
                film: Some(MolecularFilm {
                    thickness: value,
                    ..f
                }),
                ..*self
            })),
            _ => None,
        }
    }

    fn option(&self, name: &str) -> Option<f64> {
        match name {
            "film_thickness" => self.film.map(|f| f.thickness),
            _ => None,
        }
    }

    fn lambda_family(&self, sweep: Sweep) -> bool {
        // The exact sphere adds ℓ/R, which only a humidity sweep leaves unchanged; the excluded
        // film adds h_m/z*, which every sweep changes.
        sweep != Sweep::Stiffness
            && self.excluded_film().is_none()
            && (self.geometry == Geometry::Paraboloid || sweep == Sweep::RelativeHumidity)
    }

    fn locus(
        &self,
        base: &Conditions,
        sweep: Sweep,
        values: &[f64],
        settings: &Settings,
    ) -> Result<Locus, ModelError> {
        if sweep == Sweep::Stiffness {
            let d = base.derive()?;
            let mut locus = match self.excluded_film() {
                Some(h) => match MeniscusWithFilm::new(&d, self.geometry, h)? {
                    Some(m) => spring::locus(&m, &d, values, settings)?,
                    None => point_by_point(self, base, sweep, values, settings)?,
                },
                None => spring::locus(&Meniscus::new(&d, self.geometry)?, &d, values, settings)?,
            };
            locus.warnings.extend(self.validity(&d));
            return Ok(locus);
        }
        let mut locus = if self.lambda_family(sweep) && !values.is_empty() {
            let first = sweep.derive(base, values[0])?;
            let model = Meniscus::new(&first, self.geometry)?;
            let load = FoldSpec {
                landmark: "C",
                condition: FoldCondition::Indicator(Slope::Load),
                ends: vec![],
            };
            let grips = FoldSpec {
                landmark: "H",
                condition: FoldCondition::coordinate(APPROACH),
                ends: vec![],
            };
            let load = fold_run(&model, Meniscus::ln_lambda(), load, settings);
            let grips = fold_run(&model, Meniscus::ln_lambda(), grips, settings);
            let family = LambdaFamily {
                base,
                sweep,
                values,
            };
            family.locus(&load, Some(&grips))?
        } else {
            point_by_point(self, base, sweep, values, settings)?
        };
        // Film validity, once for the run.
        if let Some(f) = self.film {
            let below = locus
                .requested
                .iter()
                .filter(|e| e.derived.meniscus_height < f.thickness)
                .count();
            if below > 0 {
                locus.warnings.push(format!(
                    "{below} of {} values have z* below the film thickness h_m = {:.3e} m: no \
                     meniscus can form there, outside the model's validity",
                    values.len(),
                    f.thickness
                ));
            }
        }
        Ok(locus)
    }
}
