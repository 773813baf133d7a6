//! Each model's analytic Jacobian against the engine's central differences, on every chart, at
//! points of its own traced path.

use pulloff::continuation::{continuation, finite_difference_jacobian, Settings};
use pulloff::models::bradley::Bradley;
use pulloff::models::dmt::Dmt;
use pulloff::models::jkr::Jkr;
use pulloff::models::maugis_dugdale::MaugisDugdale;
use pulloff::models::meniscus::{
    FilmMode, Geometry, Meniscus, MeniscusOptions, MeniscusWithFilm, MolecularFilm,
};
use pulloff::models::{Conditions, Model};

fn check<Mo: Model<M, N>, const M: usize, const N: usize>(name: &str, model: &Mo) {
    let start = model.start(0.0).unwrap();
    let branch = continuation(model, &start, &Settings::default()).unwrap();
    let scale = model.scales();
    let mut charts_seen = vec![false; model.chart_names().len()];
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
                    p.chart,
                    exact[(i, j)],
                    fd[(i, j)],
                    p.x
                );
            }
        }
        charts_seen[p.chart] = true;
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
        let options = MeniscusOptions {
            geometry,
            film: None,
        };
        check("meniscus", &Meniscus::new(&d, options).unwrap());
        let film = MolecularFilm {
            thickness: 8.4e-10,
            mode: FilmMode::Exclude,
        };
        check(
            "meniscus with film",
            &MeniscusWithFilm::new(&d, geometry, film).unwrap().unwrap(),
        );
        check("bradley", &Bradley::new(&d, geometry));
    }
    check("jkr", &Jkr::default());
    check("dmt", &Dmt::new(1.0));
    for lambda in [0.05, 0.7, 3.0] {
        check("maugis-dugdale", &MaugisDugdale::new(lambda).unwrap());
        check(
            "meniscus by lambda",
            &Meniscus::with_lambda(lambda).unwrap(),
        );
    }
}
