//! Textbook curves with folds known in closed form: the engine's own test problems and the demo.

use nalgebra::{matrix, vector, SMatrix, SVector};

use pulloff::continuation::{Event, EventAction, NoIndicator, OneChart, Problem};

/// An event of a one-chart textbook curve.
pub type CurveEvent = Event<OneChart, NoIndicator>;

/// The unit circle x² + λ² = 1, coordinates (x, λ): folds of λ at (0, ±1), of x at (±1, 0).
#[derive(Clone, Debug)]
pub struct Circle {
    pub events: Vec<CurveEvent>,
}

impl Default for Circle {
    fn default() -> Self {
        Self {
            events: vec![
                Event::fold("fold of lambda", 1, EventAction::Report),
                Event::fold("fold of x", 0, EventAction::Report),
            ],
        }
    }
}

impl Problem<1, 2> for Circle {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 2] {
        ["x", "lambda"]
    }
    fn residual(&self, _: OneChart, x: &SVector<f64, 2>) -> SVector<f64, 1> {
        vector![x[0] * x[0] + x[1] * x[1] - 1.0]
    }
    fn jacobian(&self, _: OneChart, x: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
        matrix![2.0 * x[0], 2.0 * x[1]]
    }
    fn events(&self, _: OneChart) -> &[CurveEvent] {
        &self.events
    }
}

/// The S-curve x³ − x − λ = 0, coordinates (x, λ): folds of λ at x = ±1/√3, λ = ∓2/(3√3).
#[derive(Clone, Debug)]
pub struct SCurve {
    pub events: Vec<CurveEvent>,
}

impl Default for SCurve {
    fn default() -> Self {
        Self {
            events: vec![Event::fold("fold of lambda", 1, EventAction::Report)],
        }
    }
}

impl Problem<1, 2> for SCurve {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 2] {
        ["x", "lambda"]
    }
    fn residual(&self, _: OneChart, x: &SVector<f64, 2>) -> SVector<f64, 1> {
        vector![x[0].powi(3) - x[0] - x[1]]
    }
    fn jacobian(&self, _: OneChart, x: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
        matrix![3.0 * x[0] * x[0] - 1.0, -1.0]
    }
    fn events(&self, _: OneChart) -> &[CurveEvent] {
        &self.events
    }
}

/// Two unknowns and a parameter, coordinates (x, y, λ):
/// G₁ = y − x³ + x, G₂ = λ − (x + 1) y − c (y − x³ + x) y.
/// On the curve y = x³ − x and λ = (x + 1)(x³ − x), so dλ/dx = (x + 1)(4x² − x − 1): folds of λ
/// at x = −1 and x = (1 ± √17)/8, whatever the coupling c.
#[derive(Clone, Debug)]
pub struct CoupledFolds {
    pub coupling: f64,
    pub events: Vec<CurveEvent>,
}

impl Default for CoupledFolds {
    fn default() -> Self {
        Self {
            coupling: 0.7,
            events: vec![Event::fold("fold of lambda", 2, EventAction::Report)],
        }
    }
}

impl CoupledFolds {
    /// The folds of λ as (x, y, λ), from the closed form.
    pub fn exact_folds() -> [[f64; 3]; 3] {
        let r = 17f64.sqrt();
        [-1.0, (1.0 - r) / 8.0, (1.0 + r) / 8.0].map(|x| {
            let y = x * x * x - x;
            [x, y, (x + 1.0) * y]
        })
    }
}

impl Problem<2, 3> for CoupledFolds {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 3] {
        ["x", "y", "lambda"]
    }
    fn residual(&self, _: OneChart, v: &SVector<f64, 3>) -> SVector<f64, 2> {
        let (x, y, l) = (v[0], v[1], v[2]);
        let g1 = y - x * x * x + x;
        vector![g1, l - (x + 1.0) * y - self.coupling * g1 * y]
    }
    fn jacobian(&self, _: OneChart, v: &SVector<f64, 3>) -> SMatrix<f64, 2, 3> {
        let (x, y) = (v[0], v[1]);
        let g1 = y - x * x * x + x;
        let dg1 = [1.0 - 3.0 * x * x, 1.0];
        let c = self.coupling;
        matrix![
            dg1[0], dg1[1], 0.0;
            -y - c * dg1[0] * y, -(x + 1.0) - c * (dg1[1] * y + g1), 1.0
        ]
    }
    fn events(&self, _: OneChart) -> &[CurveEvent] {
        &self.events
    }
}
