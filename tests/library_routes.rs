//! Every library route checks its inputs as a scene does: a model built directly, a spring, the
//! engine settings and the start force are refused with the field, the value and what is
//! allowed, whichever of `path` and `pulloff` is called (both went different ways before: a
//! spring of k = −1 returned a jump "at H", k = 0 an engine dump, `pulloff` took ds > ds_max and
//! never called `check`).

use pulloff::continuation::Settings;
use pulloff::models::jkr::JkrModel;
use pulloff::models::meniscus::{FilmMode, MeniscusModel, MolecularFilm};
use pulloff::models::{Conditions, Model, ModelError, PathRequest};

fn both(model: &dyn Model, request: &PathRequest) -> [String; 2] {
    let c = Conditions::paper_sphere(0.3);
    let message = |r: Result<pulloff::models::Run, ModelError>| match r {
        Ok(_) => "Ok".to_string(),
        Err(e) => e.to_string(),
    };
    [
        message(model.path(&c, request)),
        message(model.pulloff(&c, request)),
    ]
}

#[test]
fn springs_out_of_range_are_refused_on_both_routes() {
    for k in [-1.0, 0.0, 1e-13, f64::NAN, f64::INFINITY] {
        let request = PathRequest {
            springs: vec![1.0, k],
            ..PathRequest::default()
        };
        for model in [&MeniscusModel::default() as &dyn Model, &JkrModel] {
            for m in both(model, &request) {
                assert!(
                    m.contains("springs[1]") && m.contains("1e-12 <= k <= 1e12"),
                    "k = {k}: {m}"
                );
            }
        }
    }
}

#[test]
fn settings_that_path_refuses_pulloff_refuses_too() {
    let request = PathRequest {
        settings: Settings {
            ds: 0.5,
            ds_max: 0.1,
            ..Settings::default()
        },
        ..PathRequest::default()
    };
    for model in [&MeniscusModel::default() as &dyn Model, &JkrModel] {
        let [path, pulloff] = both(model, &request);
        assert!(path.contains("ds"), "{path}");
        assert_eq!(path, pulloff);
    }
}

#[test]
fn a_meniscus_built_directly_with_a_negative_film_is_refused() {
    let model = MeniscusModel {
        film: Some(MolecularFilm {
            thickness: -1e-9,
            mode: FilmMode::Validity,
        }),
        ..MeniscusModel::default()
    };
    for m in both(&model, &PathRequest::default()) {
        assert!(
            m.contains("molecular_film.thickness") && m.contains("-1e-9"),
            "{m}"
        );
    }
    // And a film as thick as the sphere, the option checked against the conditions.
    let thick = MeniscusModel {
        film: Some(MolecularFilm {
            thickness: 5e-7,
            mode: FilmMode::Exclude,
        }),
        ..MeniscusModel::default()
    };
    for m in both(&thick, &PathRequest::default()) {
        assert!(m.contains("thinner than the sphere"), "{m}");
    }
}

#[test]
fn a_start_force_that_is_not_finite_is_refused() {
    for f in [f64::NAN, f64::NEG_INFINITY] {
        let request = PathRequest {
            start_force: f,
            ..PathRequest::default()
        };
        for m in both(&JkrModel, &request) {
            assert!(m.contains("start_force"), "{m}");
        }
    }
}

#[test]
fn more_springs_than_stability_columns_are_refused() {
    let request = PathRequest {
        springs: (1..=63).map(f64::from).collect(),
        ..PathRequest::default()
    };
    for m in both(&JkrModel, &request) {
        assert!(
            m.contains("63 stiffnesses") && m.contains("at most 62"),
            "{m}"
        );
    }
}

#[test]
fn a_scene_and_the_library_refuse_a_film_with_one_error_type() {
    // The library's route: the model's own check, an `InputError` inside `ModelError::Input`.
    let model = MeniscusModel {
        film: Some(MolecularFilm {
            thickness: -1e-9,
            mode: FilmMode::Validity,
        }),
        ..MeniscusModel::default()
    };
    let c = Conditions::paper_sphere(0.3);
    let library = match model.path(&c, &PathRequest::default()) {
        Err(ModelError::Input(e)) => e,
        other => panic!("expected an input error, got {other:?}"),
    };
    // The scene's route: the same `InputError`, its field the JSON path in the scene.
    let scene = pulloff::scene::parse_model(
        "model",
        &serde_json::json!({"kind": "meniscus",
                            "molecular_film": {"thickness": -1e-9, "mode": "validity"}}),
    );
    match scene {
        Err(pulloff::scene::SceneError::Invalid(e)) => {
            assert_eq!(e.field, format!("model.{}", library.field));
            assert_eq!(
                (e.value.as_str(), e.allowed.as_str()),
                (library.value.as_str(), library.allowed.as_str())
            );
        }
        other => panic!("expected SceneError::Invalid, got {other:?}"),
    }
}
