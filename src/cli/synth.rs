//! `pulloff synth`: synthetic measurements from a scene's own inputs (the truth), with seeded
//! Gaussian noise, as a CSV a `fit` study reads.

use std::fmt::Write as _;

use pulloff::models::fit::{synthesize, Observable, SpringQuantity};
use pulloff::models::{spring, Sweep};
use pulloff::scene::Scene;

/// What the synthetic data measure (the command's `--observable`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum ObservableArg {
    /// The fixed-load pull-off force (N).
    FixedLoad,
    /// The fixed-grips rupture distance −δ†† (m).
    FixedGrips,
    /// The force just before the jump under a spring (`--stiffness`).
    JumpForce,
    /// The piezo travel from zero load to the jump under a spring (`--stiffness`).
    SnapOffDistance,
}

/// The CSV text of synthetic data at the scene's humidities, from its main model. An error that
/// starts with the option it blames (`--…`) is invalid input (exit 2), any other a numerical
/// failure (exit 1).
pub(crate) fn csv(
    scene: &Scene,
    observable: ObservableArg,
    stiffness: Option<f64>,
    noise: f64,
    seed: u64,
) -> Result<String, String> {
    if !(noise.is_finite() && (0.0..1.0).contains(&noise)) {
        return Err(format!(
            "--noise = {}: allowed a relative standard deviation, 0 <= noise < 1",
            crate::models::fit::number(noise)
        ));
    }
    let spring = |quantity| -> Result<Observable, String> {
        match stiffness {
            Some(k) => match spring::check_stiffness("--stiffness", k) {
                Ok(k) => Ok(Observable::Spring {
                    stiffness: k,
                    quantity,
                }),
                Err(e) => Err(format!("--stiffness = {k:?}: allowed {}", e.allowed)),
            },
            None => Err("--stiffness: required for a spring observable (N/m)".into()),
        }
    };
    let observable = match observable {
        ObservableArg::FixedLoad | ObservableArg::FixedGrips if stiffness.is_some() => {
            return Err(
                "--stiffness: allowed only with --observable jump-force or snap-off-distance \
                 (the pull-offs under fixed load and fixed grips take no spring)"
                    .into(),
            )
        }
        ObservableArg::FixedLoad => Observable::FixedLoad,
        ObservableArg::FixedGrips => Observable::FixedGrips,
        ObservableArg::JumpForce => spring(SpringQuantity::JumpForce)?,
        ObservableArg::SnapOffDistance => spring(SpringQuantity::SnapOffDistance)?,
    };
    let points: Vec<(Sweep, f64)> = scene
        .humidities
        .iter()
        .map(|&rh| (Sweep::RelativeHumidity, rh))
        .collect();
    let model = &scene.models[0];
    let data = synthesize(
        model,
        &scene.conditions,
        observable,
        &points,
        noise,
        seed,
        &scene.settings,
    )
    .map_err(|e| match e {
        // The scene and the options ask for data no fit could take: refused as invalid input.
        pulloff::models::fit::FitError::NoValue { .. } => {
            format!("--observable: {e}: no usable data to write")
        }
        e => e.to_string(),
    })?;
    let c = &scene.conditions;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# synthetic data from scene {}: model {}, R = {:e} m, E = {:e} Pa, nu = {}, \
         gamma = {} N/m, v_m = {:e} m^3, theta = {} deg, T = {} K",
        scene.name,
        model.tag(),
        c.sphere.radius,
        c.sphere.youngs_modulus,
        c.sphere.poisson_ratio,
        c.liquid.surface_tension,
        c.liquid.molecular_volume,
        c.liquid.contact_angle_deg,
        c.temperature
    );
    let _ = writeln!(
        out,
        "# observable {}, relative noise {noise}, seed {seed} (pulloff synth)",
        pulloff::report::fit::observable_name(observable)
    );
    let sigma = noise > 0.0;
    let _ = writeln!(
        out,
        "relative_humidity,{}{}",
        if observable.is_force() {
            "force"
        } else {
            "distance"
        },
        if sigma { ",sigma" } else { "" }
    );
    for d in &data {
        let _ = write!(out, "{},{:e}", d.at, d.value);
        if let Some(s) = d.sigma {
            let _ = write!(out, ",{s:e}");
        }
        out.push('\n');
    }
    Ok(out)
}
