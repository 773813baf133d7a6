//! A fold locus: the fold of the imperfect pitchfork x³ − λx − ε = 0 continued in its
//! imperfection ε, a parameter chosen by a lens. The folds of λ lie on 27ε² = 4λ³ (the cusp of
//! the pitchfork), which every point of the continued curve is checked against. The curve is
//! followed down to ε = 1e-3: at ε = 0 it meets the symmetric pitchfork's bifurcation point,
//! where the whole Jacobian vanishes.
//!
//!     cargo run --release --example fold_locus

use pulloff::continuation::{
    continuation, lens, with_parameter, CoordinateBound, FoldCondition, FoldCurve, Heading,
    NoIndicator, OneChart, Problem, Settings, Start,
};
use pulloff::nalgebra::{matrix, vector, SMatrix, SVector};

#[derive(Clone, Copy)]
struct Pitchfork {
    epsilon: f64,
}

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
}

pub fn main() {
    let problem = Pitchfork { epsilon: 0.1 };
    let epsilon = lens(
        "epsilon",
        |p: &Pitchfork| p.epsilon,
        |_: &Pitchfork, epsilon| Pitchfork { epsilon },
    );
    // The fold of λ (coordinate 1), continued in ε.
    let curve = FoldCurve::new(
        &problem,
        epsilon,
        OneChart,
        FoldCondition::coordinate(1),
        0.1,
        vec![],
    );
    let x0 = -(problem.epsilon / 2.0).cbrt();
    let start = Start {
        chart: OneChart,
        point: with_parameter(&vector![x0, 3.0 * x0 * x0], problem.epsilon),
        fixed: 2,
        heading: Heading::decreasing(2),
    };
    let settings = Settings {
        bounds: vec![CoordinateBound {
            coordinate: 2,
            min: 1e-3,
            max: 1.0,
        }],
        ..Settings::default()
    };
    let branch = match continuation(&curve, &start, &settings) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let mut worst = 0.0f64;
    for p in &branch.points {
        let (l, e) = (p.x[1], p.x[2]);
        worst = worst.max((27.0 * e * e - 4.0 * l * l * l).abs());
        println!(
            "epsilon = {e:.6}: fold at x = {:+.9}, lambda = {l:.9}",
            p.x[0]
        );
    }
    println!(
        "{} points to {:?}; largest |27 eps^2 - 4 lambda^3| = {worst:.2e} (absolute)",
        branch.points.len(),
        branch.termination
    );
    if worst.is_nan() || worst >= 1e-10 {
        std::process::exit(1);
    }
}
