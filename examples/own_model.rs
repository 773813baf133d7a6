//! A model of your own, run through everything the built-in ones are: a rigid sphere attracted
//! by a Morse surface interaction (Derjaguin approximation), defined here, outside the library,
//! with only its public API. `tests/downstream` builds this file in a crate of its own.
//!
//!     cargo run --release --example own_model
//!
//! Between two flats at separation h the Morse energy per unit area, with its minimum −w at the
//! equilibrium spacing z₀ and range ρ, is W(h) = w (x² − 2x) with x = exp(−(h − z₀)/ρ); on a
//! sphere F = 2πR W(h). In Maugis units (P = F/(πwR), Δ = δR/ℓ², δ = z₀ − h) x = exp(Δ/ρ̄)
//! with ρ̄ = ρR/ℓ², and
//!
//!   P = 2x² − 4x,   Δ = ρ̄ ln x.
//!
//! So the fixed-load pull-off is P = −2 (F = −2πwR) at x = 1 (δ = 0), zero load is x = 2
//! (δ = ρ ln 2), and a spring of stiffness k makes the sphere jump where dF/dδ = −k:
//! πwR (4x² − 4x)/ρ = −k, x = (1 + √(1 − kρ/(πwR)))/2, if kρ < πwR (else no jump).

use pulloff::continuation::{
    Event, EventAction, Heading, NoIndicator, OneChart, Problem, Record, Start,
};
use pulloff::models::{
    path_run, Conditions, LandmarkSpec, Model, ModelError, PathModel, PathRequest, Roles, Run,
    State,
};
use pulloff::nalgebra::{matrix, vector, SMatrix, SVector};

/// The path problem in Maugis units: coordinates (P, x, Δ).
#[derive(Clone, Copy, Debug)]
pub struct Morse {
    /// ρ̄ = ρR/ℓ².
    range: f64,
}

/// Fold of P (coordinate 0): the fixed-load pull-off; x = 0.01 ends the path.
const EVENTS: [Event<OneChart, NoIndicator>; 2] = [
    Event::fold("C", 0, EventAction::Report),
    Event::crossing("far", 1, 0.01, EventAction::Terminate),
];

const LANDMARKS: [LandmarkSpec; 1] = [LandmarkSpec {
    event: "C",
    label: "C",
    roles: Roles::FixedLoad,
    description: "rigid Morse sphere: fixed-load pull-off F = -2 pi w R at the spacing z0",
}];

impl Problem<2, 3> for Morse {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 3] {
        ["force", "x", "approach"]
    }
    fn residual(&self, _: OneChart, v: &SVector<f64, 3>) -> SVector<f64, 2> {
        let x = v[1];
        vector![v[0] - (2.0 * x * x - 4.0 * x), v[2] - self.range * x.ln()]
    }
    fn jacobian(&self, _: OneChart, v: &SVector<f64, 3>) -> SMatrix<f64, 2, 3> {
        let x = v[1];
        matrix![1.0, -(4.0 * x - 4.0), 0.0; 0.0, -self.range / x, 1.0]
    }
    fn scales(&self) -> SVector<f64, 3> {
        vector![2.0, 1.0, self.range]
    }
    fn events(&self, _: OneChart) -> &[Event<OneChart, NoIndicator>] {
        &EVENTS
    }
}

impl PathModel<2, 3> for Morse {
    fn start(&self, force: f64) -> Result<Start<OneChart, 3>, ModelError> {
        if force.is_nan() || force <= -2.0 {
            return Err(ModelError::Start {
                force,
                reason: "the Morse sphere pulls off at P = -2; start above it".into(),
            });
        }
        // The compressed side, x > 1, where P rises from −2.
        let x = 1.0 + (1.0 + force / 2.0).sqrt();
        Ok(Start {
            chart: OneChart,
            point: vector![force, x, self.range * x.ln()],
            fixed: 1,
            heading: Heading::decreasing(1),
        })
    }
    fn state(&self, _: OneChart, v: &SVector<f64, 3>) -> State {
        State {
            force: v[0],
            contact_radius: 0.0,
            approach: v[2],
            meniscus_radius: None,
        }
    }
    fn landmarks(&self) -> &[LandmarkSpec] {
        &LANDMARKS
    }
}

/// The model as paths, pull-offs, springs, loci and fits see it: ρ in metres.
#[derive(Clone, Copy, Debug)]
pub struct MorseModel {
    /// The range ρ of the interaction (m).
    pub range: f64,
}

impl Model for MorseModel {
    fn kind(&self) -> &'static str {
        "morse"
    }
    fn name(&self) -> String {
        "rigid Morse sphere".into()
    }
    fn path(&self, conditions: &Conditions, request: &PathRequest) -> Result<Run, ModelError> {
        let d = conditions.derive()?;
        let problem = Morse {
            range: self.range / d.units.approach,
        };
        path_run(&problem, &d, request, Record::Points, Vec::new())
    }
}

/// Prints the model's pull-offs at RH = 30 % under fixed load and two springs.
pub fn main() -> Result<(), ModelError> {
    let model = MorseModel { range: 2e-10 };
    let conditions = Conditions::paper_sphere(0.3);
    let request = PathRequest {
        springs: vec![1.0, 100.0],
        ..PathRequest::default()
    };
    let run = model.path(&conditions, &request)?;
    let d = &run.derived;
    let c = run.pulloffs.fixed_load.expect("a fold of the force");
    let exact = -2.0 * std::f64::consts::PI * d.work_of_adhesion * d.radius;
    println!(
        "{}: {} points; fixed-load pull-off F = {:.6e} N (-2 pi w R = {:.6e} N)",
        model.name(),
        run.points.len(),
        c.force,
        exact
    );
    for s in &run.springs {
        match &s.jump {
            Some(j) => println!("k = {} N/m: jumps at F = {:.6e} N", s.stiffness, j.force),
            None => println!("k = {} N/m: no jump", s.stiffness),
        }
    }
    Ok(())
}
