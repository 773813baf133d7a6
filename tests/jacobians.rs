//! Each model's analytic Jacobian against the engine's central differences, on every chart, at
//! points of its own traced path.

use pulloff::continuation::{
    continuation, finite_difference_jacobian, Chart, OneChart, Problem, Settings,
};
use pulloff::models::bradley::{Bradley, BradleyChart};
use pulloff::models::dmt::{Dmt, DmtChart};
use pulloff::models::jkr::Jkr;
use pulloff::models::maugis_dugdale::{MaugisDugdale, MdChart};
use pulloff::models::meniscus::{FilmChart, Geometry, Meniscus, MeniscusChart, MeniscusWithFilm};
use pulloff::models::{Conditions, PathModel};

/// `charts`: every chart of the model (the engine has no list of a problem's charts any more,
/// so each model's are written out here; each must be visited).
fn check<Mo: PathModel<M, N>, const M: usize, const N: usize>(
    name: &str,
    model: &Mo,
    charts: &[Mo::Chart],
) {
    let start = model.start(0.0).unwrap();
    let branch = continuation(model, &start, &Settings::default()).unwrap();
    let scale = model.scales();
    let mut charts_seen = vec![false; charts.len()];
    for p in &branch.points {
        let exact = model.jacobian(p.chart, &p.x);
        let fd = finite_difference_jacobian(|y| model.residual(p.chart, y), &p.x, &scale);
        for i in 0..M {
            let row_size = (0..N)
                .map(|j| (exact[(i, j)] * scale[j]).abs())
                .fold(0.0, f64::max);
            for j in 0..N {
                let err = (exact[(i, j)] - fd[(i, j)]).abs() * scale[j];
                assert!(
                    err <= 1e-6 * row_size.max(1e-300),
                    "{name}, chart {}, dG{i}/dx{j}: {} vs {} at {}",
                    p.chart.name(),
                    exact[(i, j)],
                    fd[(i, j)],
                    p.x
                );
            }
        }
        let k = charts
            .iter()
            .position(|c| *c == p.chart)
            .unwrap_or_else(|| panic!("{name}: chart {} not listed", p.chart.name()));
        charts_seen[k] = true;
    }
    assert!(
        charts_seen.iter().all(|s| *s),
        "{name}: every chart visited"
    );
}

#[test]
fn analytic_jacobians_match_finite_differences() {
    let c = Conditions::paper_sphere(0.6);
    let d = c.derive().unwrap();
    for geometry in [Geometry::Paraboloid, Geometry::Sphere] {
        check(
            "meniscus",
            &Meniscus::new(&d, geometry).unwrap(),
            &[MeniscusChart::Contact, MeniscusChart::Bridge],
        );
        check(
            "meniscus with film",
            &MeniscusWithFilm::new(&d, geometry, 8.4e-10)
                .unwrap()
                .unwrap(),
            &[FilmChart::Contact, FilmChart::DryCore, FilmChart::Bridge],
        );
        check(
            "bradley",
            &Bradley::new(&d, geometry),
            &[BradleyChart::Contact, BradleyChart::Bridge],
        );
    }
    check("jkr", &Jkr, &[OneChart]);
    check(
        "dmt",
        &Dmt::new(1.0),
        &[DmtChart::Contact, DmtChart::Bridge],
    );
    for lambda in [0.05, 0.7, 3.0] {
        check(
            "maugis-dugdale",
            &MaugisDugdale::new(lambda).unwrap(),
            &[MdChart::Contact],
        );
        // Its branch out of contact (traced for springs only), at points of its closed form:
        // P = −(π/2)λc², Δ = c²/2 − (8/3π)λc − 2/(πλ), A = 0.
        let model = MaugisDugdale::new(lambda).unwrap();
        let scale = model.scales();
        for c in [0.05, 0.5, 1.5] {
            let pi = std::f64::consts::PI;
            let x = pulloff::nalgebra::vector![
                -0.5 * pi * lambda * c * c,
                0.0,
                0.5 * c * c - 8.0 * lambda * c / (3.0 * pi) - 2.0 / (pi * lambda),
                c
            ];
            assert!(model.residual(MdChart::Bridge, &x).norm() < 1e-14);
            let exact = model.jacobian(MdChart::Bridge, &x);
            let fd = finite_difference_jacobian(|y| model.residual(MdChart::Bridge, y), &x, &scale);
            assert!(
                (exact - fd).abs().max() < 1e-7,
                "λ = {lambda}, c = {c}: {exact} vs {fd}"
            );
        }
        check(
            "meniscus by lambda",
            &Meniscus::with_lambda(lambda).unwrap(),
            &[MeniscusChart::Contact, MeniscusChart::Bridge],
        );
    }
}
