//! The array route of pull-offs (`Model::pulloffs`, `Derived::with_humidity`, warnings as
//! values), what the Python package's `pulloff` takes for 100,000 humidities, against the route
//! of one run (`Model::pulloff`, `Conditions::derive`, warnings as texts): the same numbers to
//! the bit and the same warnings, word for word, for every model, over humidities, spheres and
//! options chosen to carry every warning the pull-offs give.

use pulloff::models::{Conditions, Derived, PathRequest, Pulloffs, SiState, Warning};
use pulloff::scene::{self, limits};

/// Every model a scene can name, some with options.
const MODELS: [&str; 9] = [
    r#"{"kind": "meniscus"}"#,
    r#"{"kind": "meniscus", "geometry": "sphere"}"#,
    r#"{"kind": "meniscus", "molecular_film": {"thickness": 3e-10, "mode": "validity"}}"#,
    r#"{"kind": "meniscus", "molecular_film": {"thickness": 3e-10, "mode": "exclude"}}"#,
    r#"{"kind": "jkr"}"#,
    r#"{"kind": "dmt"}"#,
    r#"{"kind": "maugis_dugdale"}"#,
    r#"{"kind": "bradley"}"#,
    r#"{"kind": "grobelny"}"#,
];

fn conditions(radius: f64, modulus: f64, rh: f64, temperature: f64) -> Conditions {
    let mut c = Conditions::paper_sphere(rh);
    c.sphere.radius = radius;
    c.sphere.youngs_modulus = modulus;
    c.temperature = temperature;
    c
}

/// The humidities of the checks: dry to humid, with the ends of the range.
fn humidities() -> Vec<f64> {
    let mut rh: Vec<f64> = (1..60).map(|i| i as f64 / 60.0).collect();
    rh.extend([1e-12, 1e-6, 0.999, 0.999_999, 1.0 - 1e-12, 0.5, 0.5 - 1e-16]);
    rh
}

#[test]
fn derived_at_another_humidity_is_derive_to_the_bit() {
    let spheres = [(50e-9, 1e9), (1e-10, 1e3), (1.0, 1e13), (2e-6, 7e10)];
    for (r, e) in spheres {
        for temperature in [1.0, 300.0, 2000.0] {
            let base = conditions(r, e, 0.3, temperature).derive().unwrap();
            for rh in humidities() {
                let c = conditions(r, e, rh, temperature);
                let d: Derived = base.with_humidity(&c).unwrap();
                assert_eq!(format!("{d:?}"), format!("{:?}", c.derive().unwrap()));
            }
            for rh in [0.0, 1.0, -0.5, f64::NAN, f64::INFINITY] {
                let c = conditions(r, e, rh, temperature);
                assert_eq!(base.with_humidity(&c), Err(c.derive().unwrap_err()), "{rh}");
            }
        }
    }
}

#[test]
fn the_array_route_gives_the_runs_numbers_and_warnings() {
    let request = PathRequest {
        settings: pulloff::models::path::recording(
            &pulloff::continuation::Settings::default(),
            pulloff::continuation::Record::EventsOnly,
        ),
        ..PathRequest::default()
    };
    let mut compared = 0;
    let mut warned = 0;
    for json in MODELS {
        let value: serde_json::Value = serde_json::from_str(json).unwrap();
        let model = scene::parse_model("model", &value).unwrap();
        // A small stiff sphere (no warning), the paper's, a soft one (Hertz and the meniscus
        // outside their validity at C), and a hot one (water not liquid).
        for (r, e, temperature) in [
            (50e-9, 1e9, 300.0),
            (1e-9, 1e11, 300.0),
            (1e-6, 1e4, 300.0),
            (50e-9, 1e9, 400.0),
            // λ down to 1e-13.
            (1e-10, 1e13, 300.0),
        ] {
            let base = conditions(r, e, 0.5, temperature).derive().unwrap();
            for rh in humidities() {
                let c = conditions(r, e, rh, temperature);
                let d = base.with_humidity(&c).unwrap();
                // The caller's check, once for all humidities: a run refuses the same.
                if model.check(&c).is_err() {
                    assert!(model.pulloff(&c, &request).is_err(), "{json} {r}");
                    continue;
                }
                let mut values: Vec<Warning> = limits::input_warnings(&c, &d, true);
                let fast: Result<Pulloffs<SiState>, _> =
                    model.pulloffs(&c, &d, &request, &mut values);
                let run = model.pulloff(&c, &request);
                let (fast, run) = match (fast, run) {
                    (Ok(f), Ok(r)) => (f, r),
                    (Err(a), Err(b)) => {
                        assert_eq!(a.to_string(), b.to_string(), "{json} {r} {e} {rh}");
                        continue;
                    }
                    (a, b) => panic!("{json} {r} {e} {rh}: {a:?} against {:?}", b.map(|_| ())),
                };
                assert_eq!(
                    format!("{fast:?}"),
                    format!("{:?}", run.pulloffs),
                    "{json} {r} {e} {rh}"
                );
                let mut texts: Vec<String> = limits::input_warnings(&c, &run.derived, true)
                    .iter()
                    .map(ToString::to_string)
                    .collect();
                texts.extend(run.warnings);
                let values: Vec<String> = values.iter().map(ToString::to_string).collect();
                assert_eq!(values, texts, "{json} {r} {e} {rh}");
                compared += 1;
                warned += usize::from(!texts.is_empty());
            }
        }
    }
    // Most runs compared, and many of them with warnings to compare.
    assert!(compared > 2600 && warned > 2500, "{compared} {warned}");
}

/// The warnings the array route gives as values read word for word as the texts the library
/// wrote before they were values: each checked here against its old `format!`, on runs that
/// carry it.
#[test]
fn the_warnings_read_as_their_old_texts() {
    let request = PathRequest::default();
    let parse = |json: &str| {
        let value: serde_json::Value = serde_json::from_str(json).unwrap();
        scene::parse_model("model", &value).unwrap()
    };
    // A soft sphere: Hertz and the meniscus outside their validity at its landmarks.
    let c = conditions(1e-6, 1e4, 0.6, 300.0);
    let run = parse(MODELS[0]).pulloff(&c, &request).unwrap();
    let r = run.derived.radius;
    let mut want = Vec::new();
    for l in &run.landmarks {
        let a = l.state.contact_radius / r;
        if a > 1.0 {
            want.push(format!(
                "the contact radius exceeds the sphere's: a/R = {a:.3e} at landmark {}, the \
                 result has no physical meaning",
                l.label
            ));
        } else if a > 0.1 {
            want.push(format!(
                "Hertz needs a << R: a/R = {a:.3} at landmark {} (above 0.1)",
                l.label
            ));
        }
        if let Some(a1) = l
            .state
            .meniscus_radius
            .map(|m| m / r)
            .filter(|&a1| a1 > 0.5)
        {
            want.push(format!(
                "the meniscus needs a1 << R: a1/R = {a1:.3} at landmark {} (above 0.5)",
                l.label
            ));
        }
    }
    assert!(want.len() >= 3, "{want:?}");
    assert_eq!(run.warnings, want);
    // Maugis–Dugdale below λ* has no fixed-grips pull-off.
    let c = conditions(1e-9, 1e11, 0.3, 300.0);
    let run = parse(MODELS[6]).pulloff(&c, &request).unwrap();
    let lambda = run.derived.lambda;
    assert!(lambda < 0.9, "{lambda}");
    let grips = format!(
        "maugis_dugdale: no fixed-grips pull-off at lambda = {lambda:.4}: delta has no fold on \
         the contact branch, which reaches a = 0 still stable under fixed grips (the fold exists \
         only for lambda above 0.937947)"
    );
    assert!(run.warnings.contains(&grips), "{:?}", run.warnings);
    // A film thicker than this humidity's meniscus.
    let c = conditions(50e-9, 1e9, 0.02, 300.0);
    let run = parse(MODELS[2]).pulloff(&c, &request).unwrap();
    let film = format!(
        "z* = {:.4e} m is below the molecular film thickness h_m = {:.4e} m: no meniscus can \
         form at this humidity, the model is outside its validity",
        run.derived.meniscus_height, 3e-10
    );
    assert_eq!(run.warnings.first(), Some(&film));
    // The inputs': a meniscus below a molecule and a pressure above the modulus, water hot.
    let c = conditions(50e-9, 1e3, 1e-12, 400.0);
    let d = c.derive().unwrap();
    let texts: Vec<String> = limits::input_warnings(&c, &d, true)
        .iter()
        .map(ToString::to_string)
        .collect();
    let z = d.meniscus_height;
    let m = c.liquid.molecular_volume.cbrt();
    assert_eq!(
        texts,
        [
            format!(
                "the meniscus height z* = {z:.3e} m is below one molecular diameter (v_m^(1/3) \
                 = {m:.3e} m): the Kelvin equation and a continuum meniscus do not apply"
            ),
            format!(
                "the Laplace pressure p* = {:.3e} Pa exceeds the reduced modulus E* = {:.3e} \
                 Pa: strains are not small, linear elasticity does not apply",
                d.laplace_pressure, d.reduced_modulus
            ),
            "T = 400.0 K: water is not liquid at this temperature (240 to 373.15 K), and the \
             default liquid is water"
                .to_string(),
        ]
    );
}
