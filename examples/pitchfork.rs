//! A problem of your own through its fold: the imperfect pitchfork x³ − λx − ε = 0, traced with
//! the stepper in (x, λ) from x = −2 through the fold of λ at x = −(ε/2)^(1/3), λ = 3(ε/2)^(2/3).
//!
//!     cargo run --release --example pitchfork

use pulloff::continuation::{
    Event, EventAction, EventStatus, Heading, NoIndicator, OneChart, Problem, Settings, Start,
    Tracer, Visit,
};
use pulloff::nalgebra::{matrix, vector, SMatrix, SVector};

/// x³ − λx − ε = 0 in the coordinates (x, λ), the imperfection ε a parameter.
struct Pitchfork {
    epsilon: f64,
}

const EVENTS: [Event<OneChart, NoIndicator>; 1] = [Event::fold("fold", 1, EventAction::Report)];

impl Problem<1, 2> for Pitchfork {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 2] {
        ["x", "lambda"]
    }
    fn residual(&self, _: OneChart, v: &SVector<f64, 2>) -> SVector<f64, 1> {
        vector![v[0].powi(3) - v[1] * v[0] - self.epsilon]
    }
    fn jacobian(&self, _: OneChart, v: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
        matrix![3.0 * v[0] * v[0] - v[1], -v[0]]
    }
    fn events(&self, _: OneChart) -> &[Event<OneChart, NoIndicator>] {
        &EVENTS
    }
}

pub fn main() {
    let problem = Pitchfork { epsilon: 0.1 };
    let x0 = -2.0;
    let start = Start {
        chart: OneChart,
        point: vector![x0, (x0 * x0 * x0 - problem.epsilon) / x0],
        fixed: 0,
        heading: Heading::increasing(0),
    };
    let settings = Settings {
        ds_max: 0.1,
        max_arclength: 8.0,
        ..Settings::default()
    };
    let mut tracer = match Tracer::new(&problem, &start, &settings) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let mut points = 0;
    let mut fold = None;
    // The iterator yields every point and every located event, in arclength order.
    for visit in tracer.by_ref() {
        match visit {
            Ok(Visit::Point(_)) => points += 1,
            Ok(Visit::Event(e)) => {
                println!(
                    "{} at s = {:.6}: x = {:.15}, lambda = {:.15} ({:?})",
                    e.name, e.arclength, e.x[0], e.x[1], e.status
                );
                if e.status == EventStatus::Converged {
                    fold = Some(e.x);
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        }
    }
    let (xf, lf) = (
        -(problem.epsilon / 2.0).cbrt(),
        3.0 * (problem.epsilon / 2.0).powf(2.0 / 3.0),
    );
    println!("exact fold:     x = {xf:.15}, lambda = {lf:.15}");
    println!(
        "{points} points, {:?}, {:?}",
        tracer.termination(),
        tracer.stats()
    );
    match fold {
        Some(f) if (f[0] - xf).abs() < 1e-12 && (f[1] - lf).abs() < 1e-12 => {
            println!("the fold agrees with the closed form to 1e-12")
        }
        _ => {
            eprintln!("the fold was not found where the closed form puts it");
            std::process::exit(1);
        }
    }
}
