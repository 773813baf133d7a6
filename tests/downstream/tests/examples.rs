//! The README's and the docs' examples, compiled in a crate outside the pulloff package (which
//! does not depend on nalgebra itself): each example of examples/ is a module here and runs.

#[path = "../../../examples/fold_locus.rs"]
mod fold_locus;
#[path = "../../../examples/meniscus_path.rs"]
mod meniscus_path;
#[path = "../../../examples/own_model.rs"]
mod own_model;
#[path = "../../../examples/pitchfork.rs"]
mod pitchfork;

#[test]
fn the_examples_run() {
    pitchfork::main();
    fold_locus::main();
    meniscus_path::main().unwrap();
    own_model::main().unwrap();
}

/// The README's "From Rust" example, with the numbers its comment gives.
#[test]
fn the_readme_example_gives_its_numbers() -> Result<(), pulloff::models::ModelError> {
    use pulloff::models::meniscus::MeniscusModel;
    use pulloff::models::{Conditions, Model, PathRequest};

    let run =
        MeniscusModel::default().path(&Conditions::paper_sphere(0.05), &PathRequest::default())?;
    let c = run.pulloffs.fixed_load.unwrap(); // F = -5.932e-8 N at a = 6.98 nm
    assert!((c.force + 5.932e-8).abs() < 5e-12, "{}", c.force);
    assert!((c.contact_radius - 6.98e-9).abs() < 5e-12, "{}", c.contact_radius);
    Ok(())
}

/// The `Problem` documentation's example: `pulloff::nalgebra::{matrix, vector}` without a
/// dependency on nalgebra.
#[test]
fn the_problem_doc_example_compiles_here() {
    use pulloff::continuation::{NoIndicator, OneChart, Problem};
    use pulloff::nalgebra::{matrix, vector, SMatrix, SVector};

    /// The unit circle x² + y² = 1.
    struct Circle;

    impl Problem<1, 2> for Circle {
        type Chart = OneChart;
        type Indicator = NoIndicator;
        fn coordinate_names(&self) -> [&'static str; 2] {
            ["x", "y"]
        }
        fn residual(&self, _: OneChart, v: &SVector<f64, 2>) -> SVector<f64, 1> {
            vector![v[0] * v[0] + v[1] * v[1] - 1.0]
        }
        fn jacobian(&self, _: OneChart, v: &SVector<f64, 2>) -> SMatrix<f64, 1, 2> {
            matrix![2.0 * v[0], 2.0 * v[1]]
        }
    }
    assert_eq!(Circle.residual(OneChart, &vector![0.6, 0.8])[0], 0.0);
    let m: SMatrix<f64, 2, 3> = matrix![1.0, 2.0, 3.0; 4.0, 5.0, 6.0];
    assert_eq!((m[(0, 2)], m[(1, 0)]), (3.0, 4.0));
    let v: SVector<f64, 3> = vector![1.0, 2.0, 3.0,];
    assert_eq!(v.sum(), 6.0);
}
