//! Property test: random smooth curves from a family whose folds are known, traced with the
//! finite-difference Jacobian fallback.

use nalgebra::{vector, Matrix2, SVector};
use proptest::prelude::*;
use pulloff::continuation::{
    continuation, Event, EventAction, Heading, NoIndicator, OneChart, Problem, Settings, Start,
    Termination,
};

/// G = Q [g₁, g₂] with g₁ = y − α sin x − β, g₂ = λ − k((x−x₀)³/3 − r²(x−x₀)) − μ g₁ y.
/// On the curve λ = k((x−x₀)³/3 − r²(x−x₀)): folds of λ at x = x₀ ± r, λ = ∓(2/3) k r³.
#[derive(Debug, Clone)]
struct Family {
    alpha: f64,
    beta: f64,
    k: f64,
    r: f64,
    x0: f64,
    mu: f64,
    q: Matrix2<f64>,
    events: Vec<Event<OneChart, NoIndicator>>,
}

impl Family {
    fn lambda(&self, x: f64) -> f64 {
        let u = x - self.x0;
        self.k * (u * u * u / 3.0 - self.r * self.r * u)
    }
    fn y(&self, x: f64) -> f64 {
        self.alpha * x.sin() + self.beta
    }
}

impl Problem<2, 3> for Family {
    type Chart = OneChart;
    type Indicator = NoIndicator;
    fn coordinate_names(&self) -> [&'static str; 3] {
        ["x", "y", "lambda"]
    }
    fn residual(&self, _: OneChart, v: &SVector<f64, 3>) -> SVector<f64, 2> {
        let (x, y, l) = (v[0], v[1], v[2]);
        let g1 = y - self.y(x);
        let g2 = l - self.lambda(x) - self.mu * g1 * y;
        self.q * vector![g1, g2]
    }
    fn events(&self, _: OneChart) -> &[Event<OneChart, NoIndicator>] {
        &self.events
    }
}

fn family() -> impl Strategy<Value = Family> {
    (
        -1.0..1.0f64,
        -1.0..1.0f64,
        0.3..3.0f64,
        any::<bool>(),
        0.2..1.5f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
        0.0..std::f64::consts::PI,
        0.3..3.0f64,
    )
        .prop_map(|(alpha, beta, k, flip, r, x0, mu, phi, stretch)| {
            let (s, c) = phi.sin_cos();
            let q = Matrix2::new(c * stretch, -s, s * stretch, c);
            Family {
                alpha,
                beta,
                k: if flip { -k } else { k },
                r,
                x0,
                mu,
                q,
                events: vec![
                    Event::fold("fold of lambda", 2, EventAction::Report),
                    Event::crossing("end", 0, x0 + r + 1.0, EventAction::Terminate),
                ],
            }
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn every_point_is_on_the_curve_and_every_fold_is_found_once(p in family()) {
        let x_start = p.x0 - p.r - 1.0;
        let start = Start {
            chart: OneChart,
            point: vector![x_start, p.y(x_start) + 0.01, p.lambda(x_start)],
            fixed: 0,
            heading: Heading::increasing(0),
        };
        let settings = Settings { max_steps: 20_000, ..Settings::default() };
        let b = continuation(&p, &start, &settings).unwrap();
        prop_assert_eq!(b.termination, Termination::Event("end"));
        for pt in &b.points {
            let g = p.residual(OneChart, &pt.x).amax();
            prop_assert!(g <= settings.newton_tolerance, "|G| = {} at {}", g, pt.x);
        }
        let folds: Vec<_> = b.events_named("fold of lambda").collect();
        prop_assert_eq!(folds.len(), 2, "{:?}", folds);
        for (f, sign) in folds.iter().zip([-1.0, 1.0]) {
            let x = p.x0 + sign * p.r;
            let lam = -sign * 2.0 / 3.0 * p.k * p.r.powi(3);
            prop_assert!((f.x[0] - x).abs() < 1e-8, "x {} vs {}", f.x[0], x);
            prop_assert!((f.x[2] - lam).abs() < 1e-9 * (1.0 + lam.abs()), "lambda {} vs {}", f.x[2], lam);
        }
    }
}
