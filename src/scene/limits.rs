//! The limits of scene inputs, all checked by validation before anything is computed or
//! written (README, "Limits"). Two kinds:
//!
//! - **Sizes**, so that validation, memory and the outputs stay bounded: the scene file, the
//!   values in it, every list, every text and file name.
//! - **Physical ranges**, wide enough for any sphere, liquid and air a user of the field could
//!   mean (atomic to metre spheres, gels to diamond, liquid helium to molten salts) and narrow
//!   enough that no derived quantity, unit conversion or displayed value (nm, nN) can overflow.
//!   Inputs that are inside these ranges but outside a model's validity (a meniscus smaller than
//!   a molecule, a Laplace pressure above the modulus, water outside its liquid range) are
//!   computed and carry a warning on every run they affect ([`input_warnings`]).

use crate::models::warning::{Format, Piece};
use crate::models::{Conditions, Derived, Warning};

/// Largest scene file (bytes): a million humidities written out take about 20 MB.
pub(crate) const MAX_SCENE_BYTES: u64 = 32 << 20;
/// Most JSON values (numbers, strings, objects, …) in a scene: a million humidities and room
/// for everything else.
pub(crate) const MAX_JSON_VALUES: usize = 2_000_000;
/// Most values of a swept or sampled list: humidities (a list or a range's `points`), a
/// profile's or a locus's `points`. Lists of numbers added to studies later (stiffnesses) use
/// it too.
pub const MAX_VALUES: usize = 1_000_000;
/// Most entries of every other list: `studies`, `compare`, `plots`, `notes`, a plot's `panels`
/// and `loci`.
pub(crate) const MAX_ITEMS: usize = 100;
/// Most runs of a scene (studies × models × humidities, plus one per locus study and model):
/// results.json takes about 1.5 kB a run.
pub(crate) const MAX_RUNS: usize = 10_000_000;
/// Most humidities on a plot's pull-off locus (`locus_points`).
pub(crate) const MAX_LOCUS_POINTS: usize = 100_000;
/// Longest scene name and plot file name (characters; file names without `.svg`).
pub(crate) const MAX_NAME: usize = 100;
/// Longest plot title (characters).
pub(crate) const MAX_TITLE: usize = 200;
/// Longest description or note (characters).
pub(crate) const MAX_TEXT: usize = 10_000;

/// Sphere radius R (m): an atom to a metre.
pub(crate) const RADIUS: (f64, f64) = (1e-10, 1.0);
/// Young's modulus E (Pa): a soft gel to beyond diamond.
pub(crate) const YOUNGS_MODULUS: (f64, f64) = (1e3, 1e13);
/// Surface tension γ (N/m): liquid helium to molten metals.
pub(crate) const SURFACE_TENSION: (f64, f64) = (1e-4, 3.0);
/// Molecular volume v_m (m³): 1 Å³ (smaller than any molecule) to 10 nm³.
pub(crate) const MOLECULAR_VOLUME: (f64, f64) = (1e-30, 1e-26);
/// Temperature T (K).
pub(crate) const TEMPERATURE: (f64, f64) = (1.0, 2000.0);
/// Thickness of a molecular film (m), also `film_threshold` and `film_line` of plots: below an
/// atom is no film, above a micrometre no molecular one. A film must also be thinner than the
/// sphere's radius.
pub(crate) const FILM: (f64, f64) = crate::models::meniscus::FILM_THICKNESS;
/// Largest |value| of a plot's `x_range`/`y_range` (SI: N or m); the width must be at least
/// [`MIN_RELATIVE_WIDTH`] of the larger end.
pub(crate) const PLOT_RANGE: f64 = 1e15;
/// Smallest width of a plot range relative to its larger end (so that ticks are distinct).
pub(crate) const MIN_RELATIVE_WIDTH: f64 = 1e-9;
/// Tension limit of start and profile forces, in units of 4πRγ (the meniscus force at point
/// contact): no model's pull-off comes near it. Compressive forces are limited by the contact
/// radius: a Hertz contact of radius R (F = 4E*R²/3) is the most a sphere can carry.
pub(crate) const TENSION_LIMIT: f64 = 100.0;
/// The liquid range of water (K), warned outside when the liquid is water: supercooled down to
/// 240 K, boiling at 373.15 K.
pub(crate) const WATER_LIQUID: (f64, f64) = (240.0, 373.15);

/// `Ok` if `v` is inside `[lo, hi]`, else what is allowed.
pub(crate) fn within(v: f64, (lo, hi): (f64, f64), unit: &str) -> Result<f64, String> {
    if v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(format!("{lo:e} <= value <= {hi:e}{unit}"))
    }
}

/// The largest compressive force (N) a sphere of these conditions can carry: Hertz contact
/// radius a = (F R / K)^(1/3) reaching R.
pub(crate) fn max_compression(c: &Conditions) -> f64 {
    let s = &c.sphere;
    let k = 4.0 / 3.0 * s.youngs_modulus / (1.0 - s.poisson_ratio * s.poisson_ratio);
    k * s.radius * s.radius
}

/// The largest tension (N, positive) a start or profile force may have: [`TENSION_LIMIT`]
/// × 4πRγ.
pub(crate) fn max_tension(c: &Conditions) -> f64 {
    TENSION_LIMIT * 4.0 * std::f64::consts::PI * c.sphere.radius * c.liquid.surface_tension
}

/// Checks a force (N) against `max_compression` and `max_tension`; `Err` says what is
/// allowed.
pub fn force(c: &Conditions, f: f64) -> Result<f64, String> {
    let (lo, hi) = (-max_tension(c), max_compression(c));
    if f >= lo && f < hi {
        Ok(f)
    } else {
        Err(format!(
            "{lo:.4e} <= force < {hi:.4e} N (beyond the tension limit, {TENSION_LIMIT} x 4 pi R \
             gamma, no model holds; from the compression limit on, the Hertz contact radius \
             would exceed the sphere's radius)"
        ))
    }
}

/// "the meniscus height z* = … m is below one molecular diameter …".
static MOLECULE: [Piece; 5] = [
    Piece::Text("the meniscus height z* = "),
    Piece::Value(0, Format::Sci3),
    Piece::Text(" m is below one molecular diameter (v_m^(1/3) = "),
    Piece::Value(1, Format::Sci3),
    Piece::Text(" m): the Kelvin equation and a continuum meniscus do not apply"),
];
/// "the Laplace pressure p* = … Pa exceeds the reduced modulus E* = … Pa: …".
static PRESSURE: [Piece; 5] = [
    Piece::Text("the Laplace pressure p* = "),
    Piece::Value(0, Format::Sci3),
    Piece::Text(" Pa exceeds the reduced modulus E* = "),
    Piece::Value(1, Format::Sci3),
    Piece::Text(" Pa: strains are not small, linear elasticity does not apply"),
];
/// "T = … K: water is not liquid at this temperature (240 to 373.15 K), …".
static NOT_LIQUID: [Piece; 7] = [
    Piece::Text("T = "),
    Piece::Value(0, Format::Debug),
    Piece::Text(" K: water is not liquid at this temperature ("),
    Piece::Number(WATER_LIQUID.0),
    Piece::Text(" to "),
    Piece::Number(WATER_LIQUID.1),
    Piece::Text(" K), and the default liquid is water"),
];

/// Warnings for every run at these conditions whose inputs are outside the model's validity:
/// a meniscus smaller than a molecule, a Laplace pressure above the modulus, water outside its
/// liquid range (`water` says whether the liquid is the default water), in that order, each of
/// its own [`WarningKind`](crate::models::WarningKind). Empty (and cheap) for ordinary inputs.
pub fn input_warnings(c: &Conditions, d: &Derived, water: bool) -> Vec<Warning> {
    let mut out = Vec::new();
    // z* below v_m^(1/3), compared as z*³ < v_m (no cube root for the runs that pass).
    let z = d.meniscus_height;
    if z * z * z < c.liquid.molecular_volume {
        let molecule = c.liquid.molecular_volume.cbrt();
        out.push(Warning::of(&MOLECULE, ("", ""), [z, molecule]));
    }
    if d.laplace_pressure > d.reduced_modulus {
        out.push(Warning::of(
            &PRESSURE,
            ("", ""),
            [d.laplace_pressure, d.reduced_modulus],
        ));
    }
    if water && !(c.temperature >= WATER_LIQUID.0 && c.temperature <= WATER_LIQUID.1) {
        out.push(Warning::of(&NOT_LIQUID, ("", ""), [c.temperature, 0.0]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordinary_inputs_carry_no_warning() {
        let c = Conditions::paper_sphere(0.3);
        assert!(input_warnings(&c, &c.derive().unwrap(), true).is_empty());
        // The paper's Fig. 4: E = 10 GPa at 20 %.
        let mut c = Conditions::paper_sphere(0.2);
        c.sphere.youngs_modulus = 1e10;
        assert!(input_warnings(&c, &c.derive().unwrap(), true).is_empty());
    }

    #[test]
    fn a_meniscus_below_a_molecule_and_a_pressure_above_the_modulus_are_warned() {
        let c = Conditions::paper_sphere(1e-15);
        let text = |c: &Conditions, water| -> Vec<String> {
            let w = input_warnings(c, &c.derive().unwrap(), water);
            w.iter().map(ToString::to_string).collect()
        };
        let w = text(&c, true);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].contains("molecular diameter") && w[1].contains("Laplace pressure"));
        let mut c = Conditions::paper_sphere(0.3);
        c.temperature = 1000.0;
        let w = text(&c, true);
        assert!(w.iter().any(|w| w.contains("not liquid")), "{w:?}");
        assert!(w.contains(&"T = 1000.0 K: water is not liquid at this temperature (240 to 373.15 K), and the default liquid is water".to_string()), "{w:?}");
        assert!(text(&c, false).iter().all(|w| !w.contains("not liquid")));
    }

    #[test]
    fn forces_are_bounded_by_the_sphere() {
        let c = Conditions::paper_sphere(0.3);
        assert!(force(&c, 0.0).is_ok());
        assert!(force(&c, -1e-6).is_ok());
        assert!(force(&c, -1e3).is_err());
        assert!(force(&c, 1e30).is_err());
        assert!(force(&c, 0.9 * max_compression(&c)).is_ok());
    }
}
