//! Validation of a parsed scene file: every value against its range, with the JSON path of the
//! field, its value and what is allowed, before anything runs.

use crate::continuation::Settings;
use crate::models::conditions::ROOM_TEMPERATURE;
use crate::models::path::MAX_SPRINGS;
use crate::models::spring;
use crate::models::Control;
use crate::models::{Conditions, Liquid, ModelRef, Sphere, Sweep};

use super::file::*;
use super::limits::{
    self, MAX_ITEMS, MAX_LOCUS_POINTS, MAX_NAME, MAX_RUNS, MAX_TEXT, MAX_TITLE, MAX_VALUES,
};
use super::{invalid, Plot, Quantity, Scene, SceneError, Study};

/// A number as in error messages: the shortest form that reads back to it, in exponent form
/// when very large or small ("1e-300", not 300 digits).
pub(super) fn num(v: f64) -> String {
    format!("{v:?}")
}

fn positive(path: &str, v: f64) -> Result<f64, SceneError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(path, num(v), "a finite number > 0"))
    }
}

/// A value inside a physical range of [`limits`].
fn bounded(path: &str, v: f64, range: (f64, f64), unit: &str) -> Result<f64, SceneError> {
    limits::within(v, range, unit).map_err(|allowed| invalid(path, num(v), allowed))
}

/// A list no longer than `max`.
pub(super) fn list_len(path: &str, len: usize, max: usize) -> Result<(), SceneError> {
    if len <= max {
        Ok(())
    } else {
        Err(invalid(
            path,
            format!("a list of {len}"),
            format!("at most {max} entries"),
        ))
    }
}

/// The springs of a study: each finite and > 0, at most [`MAX_SPRINGS`].
fn stiffnesses(path: &str, s: Option<&StiffnessFile>) -> Result<Vec<f64>, SceneError> {
    let list = match s {
        None => return Ok(Vec::new()),
        Some(StiffnessFile::One(k)) => vec![*k],
        Some(StiffnessFile::List(l)) => l.clone(),
    };
    if list.is_empty() {
        return Err(invalid(
            path,
            "[]",
            "a number or a non-empty list of stiffnesses (N/m)",
        ));
    }
    if list.len() > MAX_SPRINGS {
        return Err(invalid(
            path,
            format!("a list of {}", list.len()),
            format!("at most {MAX_SPRINGS} stiffnesses"),
        ));
    }
    for (i, &k) in list.iter().enumerate() {
        let at = match s {
            Some(StiffnessFile::List(_)) => format!("{path}[{i}]"),
            _ => path.to_string(),
        };
        spring::check_stiffness(&at, k).map_err(|e| invalid(&at, num(k), e.allowed))?;
        // Tables name a spring's columns by k to 12 significant digits: each spring once.
        let digits = |k: f64| format!("{k:.11e}");
        if let Some(j) = list[..i].iter().position(|&q| digits(q) == digits(k)) {
            return Err(invalid(
                at,
                num(k),
                format!(
                    "each stiffness listed once: [{j}] = {} is the same to 12 significant digits",
                    num(list[j])
                ),
            ));
        }
    }
    Ok(list)
}

/// A force curve's trigger force (N): compressive or zero, below the Hertz limit 4E*R²/3. Every
/// snap-in lands in tension (at Z <= 0 on a state of δ >= 0), so this keeps the trigger above
/// the landing whatever the model and the spring.
fn trigger(path: &str, c: &Conditions, f: f64) -> Result<f64, SceneError> {
    let max = limits::max_compression(c);
    if f.is_finite() && f >= 0.0 && f < max {
        Ok(f)
    } else {
        Err(invalid(
            path,
            num(f),
            format!(
                "a compressive force in N, 0 <= trigger_force < 4E*R^2/3 = {max:e} (compressive, \
                 as every snap-in lands in tension and a tensile trigger could lie below the \
                 landing; below 4E*R^2/3, the contact models' validity)"
            ),
        ))
    }
}

/// Free text of at most `max` characters; `line` also refuses every control character (text
/// drawn into an SVG), else only those JSON-escaped text should not carry (all but tab and
/// newline).
fn text(path: &str, t: &str, max: usize, line: bool) -> Result<(), SceneError> {
    let len = t.chars().count();
    if len > max {
        return Err(invalid(
            path,
            format!("a text of {len} characters"),
            format!("at most {max} characters"),
        ));
    }
    let bad = |c: char| {
        (c.is_control() && (line || !matches!(c, '\t' | '\n')))
            || matches!(c, '\u{fffe}' | '\u{ffff}')
    };
    if let Some(c) = t.chars().find(|&c| bad(c)) {
        return Err(invalid(
            path,
            format!("{t:?}"),
            format!(
                "text without control characters (found U+{:04X}){}",
                c as u32,
                if line {
                    ""
                } else {
                    "; tab and newline are allowed"
                }
            ),
        ));
    }
    Ok(())
}

fn humidity(path: &str, v: f64) -> Result<f64, SceneError> {
    if v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(invalid(path, num(v), "0 < relative_humidity < 1"))
    }
}

/// `points` values from `from` to `to` (both included when points >= 2), evenly or
/// logarithmically spaced, non-decreasing (`from <= to`).
fn spaced(from: f64, to: f64, points: usize, log: bool) -> Vec<f64> {
    (0..points)
        .map(|i| {
            if i == 0 {
                return from;
            }
            if i == points - 1 {
                return to;
            }
            let f = i as f64 / (points - 1) as f64;
            tidy(if log {
                (from.ln() + f * (to.ln() - from.ln())).exp()
            } else {
                from + f * (to - from)
            })
            .clamp(from, to)
        })
        .collect()
}

/// `v` rounded to 15 significant digits when that lies within 4 ulp of it (0.15 for
/// 0.1 + 0.05 = 0.15000000000000002), so that file names, tables and summaries show the decimal
/// a user meant; `v` itself otherwise (log spacing's irrational steps).
fn tidy(v: f64) -> f64 {
    let close = |r: f64| (r - v).abs() <= 4.0 * f64::EPSILON * v.abs();
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    // 15 digits as an integer k = v 10^m; k / 10^m is then the double nearest that decimal
    // (10^m exact up to 1e22). Where v lies within 4 ulp of a 15-digit decimal, v 10^m is far
    // from a half-integer, so rounding it finds that decimal's k.
    let m = 14 - v.abs().log10().floor() as i32;
    if (0..=22).contains(&m) {
        let scale = 10f64.powi(m);
        let r = (v * scale).round() / scale;
        return if close(r) { r } else { v };
    }
    let mut digits = [0u8; 32];
    let mut cursor = std::io::Cursor::new(&mut digits[..]);
    let _ = std::io::Write::write_fmt(&mut cursor, format_args!("{v:.14e}"));
    let len = cursor.position() as usize;
    std::str::from_utf8(&digits[..len])
        .ok()
        .and_then(|t| t.parse::<f64>().ok())
        .filter(|&r| close(r))
        .unwrap_or(v)
}

/// The first value of `values` (ascending from a range) that is not above the one before.
fn repeated(values: &[f64]) -> Option<usize> {
    (1..values.len()).find(|&i| !(values[i] > values[i - 1]))
}

fn humidities(value: &serde_json::Value) -> Result<Vec<f64>, SceneError> {
    use serde_json::Value;
    let path = "relative_humidity";
    let number = |p: &str, v: &Value| -> Result<f64, SceneError> {
        v.as_f64()
            .ok_or_else(|| invalid(p, v, "a number"))
            .and_then(|x| humidity(p, x))
    };
    match value {
        Value::Number(_) => Ok(vec![number(path, value)?]),
        Value::Array(list) => {
            if list.is_empty() {
                return Err(invalid(path, "[]", "a non-empty list of 0 < RH < 1"));
            }
            list_len(path, list.len(), MAX_VALUES)?;
            let values = list
                .iter()
                .enumerate()
                .map(|(i, v)| number(&format!("{path}[{i}]"), v))
                .collect::<Result<Vec<f64>, _>>()?;
            // Each once: one pass with a hash set (linear).
            let mut seen = std::collections::HashSet::with_capacity(values.len());
            for (i, rh) in values.iter().enumerate() {
                if !seen.insert(rh.to_bits()) {
                    return Err(invalid(
                        format!("{path}[{i}]"),
                        num(*rh),
                        "each humidity listed once",
                    ));
                }
            }
            Ok(values)
        }
        Value::Object(map) => {
            for key in map.keys() {
                if !["from", "to", "points", "spacing"].contains(&key.as_str()) {
                    return Err(invalid(
                        format!("{path}.{key}"),
                        &map[key],
                        "one of the fields from, to, points, spacing",
                    ));
                }
            }
            let field = |k: &str| {
                map.get(k)
                    .ok_or_else(|| invalid(format!("{path}.{k}"), "(missing)", "a value"))
            };
            let from = number(&format!("{path}.from"), field("from")?)?;
            let to = number(&format!("{path}.to"), field("to")?)?;
            let points_value = field("points")?;
            let points = points_value
                .as_u64()
                .filter(|n| (1..=MAX_VALUES as u64).contains(n))
                .ok_or_else(|| {
                    invalid(
                        format!("{path}.points"),
                        points_value,
                        format!("an integer, 1 <= points <= {MAX_VALUES}"),
                    )
                })? as usize;
            if points > 1 && !(from < to) {
                return Err(invalid(
                    format!("{path}.from"),
                    num(from),
                    format!("from < to = {}", num(to)),
                ));
            }
            if points == 1 && from != to {
                return Err(invalid(
                    format!("{path}.to"),
                    num(to),
                    format!("to = from = {} when points = 1 (one humidity)", num(from)),
                ));
            }
            let log = match map.get("spacing") {
                None => false,
                Some(Value::String(s)) if s == "linear" => false,
                Some(Value::String(s)) if s == "log" => true,
                Some(other) => {
                    return Err(invalid(
                        format!("{path}.spacing"),
                        other,
                        "\"linear\" or \"log\"",
                    ))
                }
            };
            let values = spaced(from, to, points, log);
            if let Some(i) = repeated(&values) {
                return Err(invalid(
                    format!("{path}.points"),
                    points,
                    format!(
                        "fewer points: from {} to {} they repeat in double precision (at the {}th)",
                        num(from),
                        num(to),
                        i + 1
                    ),
                ));
            }
            Ok(values)
        }
        other => Err(invalid(
            path,
            other,
            "a number, a list of numbers, or {\"from\", \"to\", \"points\", \"spacing\"}",
        )),
    }
}

/// The configured model of the scene object at `path`, by its family's own options.
fn model(path: &str, v: &serde_json::Value) -> Result<ModelRef, SceneError> {
    let kinds = || {
        let names: Vec<String> = super::FAMILIES
            .iter()
            .map(|f| format!("\"{}\"", f.kind))
            .collect();
        format!("one of {}", names.join(", "))
    };
    let object = v
        .as_object()
        .ok_or_else(|| invalid(path, v, "an object {\"kind\": ..., options}"))?;
    let kind = object.get("kind");
    let family = kind
        .and_then(serde_json::Value::as_str)
        .and_then(super::family)
        .ok_or_else(|| {
            invalid(
                format!("{path}.kind"),
                kind.map_or("(missing)".to_string(), |k| k.to_string()),
                kinds(),
            )
        })?;
    family.parse(object, path).map_err(SceneError::from)
}

fn file_name(path: &str, name: Option<&String>, default: String) -> Result<String, SceneError> {
    let name = name.cloned().unwrap_or(default);
    let stem = name.strip_suffix(".svg").unwrap_or("");
    let ok = !stem.is_empty()
        && stem.chars().count() <= MAX_NAME
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        && !name.starts_with('.');
    if ok {
        Ok(name)
    } else {
        Err(invalid(
            path,
            format!("{name:?}"),
            format!(
                "a file name ending in .svg, of 1 to {MAX_NAME} ASCII letters, digits, '-', '_' and '.' \
                 before it, not starting with '.'"
            ),
        ))
    }
}

/// A plot's visible range [min, max] (SI): finite, at most [`limits::PLOT_RANGE`] in size and
/// wide enough for distinct ticks, so that its display values (nm, nN) stay finite.
fn range(path: &str, r: Option<[f64; 2]>) -> Result<Option<[f64; 2]>, SceneError> {
    match r {
        Some([lo, hi]) => {
            let big = lo.abs().max(hi.abs());
            let ok = lo.is_finite()
                && hi.is_finite()
                && big <= limits::PLOT_RANGE
                && hi - lo >= limits::MIN_RELATIVE_WIDTH * big
                && lo < hi;
            if ok {
                Ok(r)
            } else {
                Err(invalid(
                    path,
                    format!("[{}, {}]", num(lo), num(hi)),
                    format!(
                        "[min, max] with min < max, |min|, |max| <= {:e} (SI) and max - min >= \
                         {:e} x max(|min|, |max|)",
                        limits::PLOT_RANGE,
                        limits::MIN_RELATIVE_WIDTH
                    ),
                ))
            }
        }
        None => Ok(None),
    }
}

fn quantity(q: QuantityFile) -> Quantity {
    match q {
        QuantityFile::Force => Quantity::Force,
        QuantityFile::ContactRadius => Quantity::ContactRadius,
        QuantityFile::Approach => Quantity::Approach,
        QuantityFile::MeniscusRadius => Quantity::MeniscusRadius,
    }
}

fn quantity_name(q: Quantity) -> &'static str {
    match q {
        Quantity::Force => "force",
        Quantity::ContactRadius => "contact_radius",
        Quantity::Approach => "approach",
        Quantity::MeniscusRadius => "meniscus_radius",
    }
}

fn settings(c: &Option<ContinuationFile>) -> Result<Settings, SceneError> {
    let mut s = Settings::default();
    let Some(c) = c else {
        return Ok(s);
    };
    let count = |path: &str, v: u64, max: usize| -> Result<usize, SceneError> {
        if (1..=max as u64).contains(&v) {
            Ok(v as usize)
        } else {
            Err(invalid(path, v, format!("an integer, 1 <= value <= {max}")))
        }
    };
    s.ds = c.ds.unwrap_or(s.ds);
    s.ds_min = c.ds_min.unwrap_or(s.ds_min);
    s.ds_max = c.ds_max.unwrap_or(s.ds_max);
    if let Some(v) = c.max_steps {
        s.max_steps = count("continuation.max_steps", v, MAX_VALUES)?;
    }
    s.newton_tolerance = c.newton_tolerance.unwrap_or(s.newton_tolerance);
    s.newton_step_tolerance = c.newton_step_tolerance.unwrap_or(s.newton_step_tolerance);
    if let Some(v) = c.max_newton_iterations {
        s.max_newton_iterations = count("continuation.max_newton_iterations", v, 1000)?;
    }
    s.max_angle = c.max_angle.unwrap_or(s.max_angle);
    s.event_tolerance = c.event_tolerance.unwrap_or(s.event_tolerance);
    s.max_arclength = c.max_arclength.unwrap_or(s.max_arclength);
    s.validate().map_err(|e| match e {
        crate::continuation::ContinuationError::InvalidSetting {
            field,
            value,
            allowed,
        } => invalid(format!("continuation.{field}"), value, allowed),
        other => invalid("continuation", "(settings)", other.to_string()),
    })?;
    Ok(s)
}

type Range = (Option<f64>, Option<f64>, Option<u64>, Option<Spacing>);

fn sweep_of(s: SweepFile) -> Sweep {
    match s {
        SweepFile::RelativeHumidity => Sweep::RelativeHumidity,
        SweepFile::YoungsModulus => Sweep::YoungsModulus,
        SweepFile::Radius => Sweep::Radius,
        SweepFile::ContactAngleDeg => Sweep::ContactAngle,
        SweepFile::Stiffness => Sweep::Stiffness,
    }
}

/// The sphere and liquid inside [`limits`] (the JSON paths of `c`'s fields).
fn physical(c: &Conditions) -> Result<(), SceneError> {
    bounded("sphere.radius", c.sphere.radius, limits::RADIUS, " m")?;
    bounded(
        "sphere.youngs_modulus",
        c.sphere.youngs_modulus,
        limits::YOUNGS_MODULUS,
        " Pa",
    )?;
    bounded(
        "liquid.surface_tension",
        c.liquid.surface_tension,
        limits::SURFACE_TENSION,
        " N/m",
    )?;
    bounded(
        "liquid.molecular_volume",
        c.liquid.molecular_volume,
        limits::MOLECULAR_VOLUME,
        " m^3",
    )?;
    bounded("temperature", c.temperature, limits::TEMPERATURE, " K")?;
    Ok(())
}

/// Every model's own check of its options against the conditions (a film thinner than the
/// sphere, …), named by the model's JSON path.
fn models_fit(models: &[ModelRef], c: &Conditions, at: &str) -> Result<(), SceneError> {
    for (m, model) in models.iter().enumerate() {
        let path = if m == 0 {
            "model".to_string()
        } else {
            format!("compare[{}]", m - 1)
        };
        model.check(c).map_err(|e| {
            invalid(
                format!("{path}.{}", e.field),
                e.value,
                format!("{}{at}", e.allowed),
            )
        })?;
    }
    Ok(())
}

fn locus_study(
    i: usize,
    conditions: &Conditions,
    models: &[ModelRef],
    humidities: &[f64],
    parameter: Option<SweepFile>,
    (from, to, points, spacing): Range,
) -> Result<Study, SceneError> {
    let p = |k: &str| format!("studies[{i}].{k}");
    let sweep = sweep_of(parameter.unwrap_or(SweepFile::RelativeHumidity));
    // A humidity locus runs over the scene's humidities unless it is given a range of its own.
    if sweep == Sweep::RelativeHumidity && from.is_none() && to.is_none() {
        if let Some(n) = points {
            return Err(invalid(
                p("points"),
                n,
                "absent without from and to: a humidity locus runs over the scene's \
                 relative_humidity unless given from, to and points",
            ));
        }
        if humidities.len() < 2 {
            return Err(invalid(
                "relative_humidity",
                humidities.len(),
                "at least two humidities for a pulloff_locus study",
            ));
        }
        return Ok(Study::PulloffLocus {
            sweep,
            values: humidities.to_vec(),
        });
    }
    let need = |k: &str, v: Option<f64>| v.ok_or_else(|| invalid(p(k), "(missing)", "a number"));
    let (from, to) = (need("from", from)?, need("to", to)?);
    if !(from.is_finite() && to.is_finite() && from < to) {
        return Err(invalid(
            p("from"),
            num(from),
            format!("finite, from < to = {}", num(to)),
        ));
    }
    let points = match points {
        Some(n) if (2..=MAX_VALUES as u64).contains(&n) => n as usize,
        Some(n) => {
            return Err(invalid(
                p("points"),
                n,
                format!("an integer, 2 <= points <= {MAX_VALUES}"),
            ))
        }
        None => return Err(invalid(p("points"), "(missing)", "an integer >= 2")),
    };
    let log = spacing == Some(Spacing::Log);
    if log && !(from > 0.0) {
        return Err(invalid(p("from"), num(from), "> 0 for log spacing"));
    }
    for (k, v) in [("from", from), ("to", to)] {
        let c = sweep.conditions(conditions, v);
        let at = format!(" (at {} = {})", sweep.name(), num(v));
        let fits = match sweep {
            Sweep::YoungsModulus => bounded(&p(k), v, limits::YOUNGS_MODULUS, " Pa"),
            Sweep::Radius => bounded(&p(k), v, limits::RADIUS, " m"),
            Sweep::RelativeHumidity => humidity(&p(k), v),
            Sweep::Stiffness => {
                spring::check_stiffness(&p(k), v).map_err(|e| invalid(p(k), num(v), e.allowed))
            }
            _ => Ok(v),
        };
        fits?;
        c.derive()
            .map_err(|e| invalid(p(k), num(v), e.allowed.clone()))?;
        models_fit(models, &c, &at)?;
    }
    let values = spaced(from, to, points, log);
    if let Some(n) = repeated(&values) {
        return Err(invalid(
            p("points"),
            points,
            format!(
                "fewer points: from {} to {} they repeat in double precision (at the {}th)",
                num(from),
                num(to),
                n + 1
            ),
        ));
    }
    Ok(Study::PulloffLocus { sweep, values })
}

/// The largest angle (rad) between successive tangents of a path study's points by default.
const PATH_MAX_ANGLE: f64 = 0.15;

/// The engine settings a scene's `path` study uses when the scene sets none (its points spaced
/// for smooth curves): what the Python package's `path` uses too.
pub fn default_path_settings() -> Settings {
    path_settings(&None).unwrap_or_default()
}

fn path_settings(c: &Option<ContinuationFile>) -> Result<Settings, SceneError> {
    let mut s = settings(c)?;
    let given = |f: fn(&ContinuationFile) -> Option<f64>| c.as_ref().and_then(f).is_some();
    if !given(|c| c.ds_max) && !given(|c| c.max_angle) {
        // Points spaced by the tangent's turning: the engine aims at half of max_angle a step,
        // so curves are smooth where they bend (C, D) while straight parts take long steps.
        s.max_angle = s.max_angle.min(PATH_MAX_ANGLE);
    }
    Ok(s)
}

/// The sphere, liquid and temperature of a scene with their defaults, each value checked (its
/// sign and kind; the physical ranges are [`physical`]'s), and whether the liquid is the default
/// water.
fn sphere_and_liquid(
    sphere: &SphereFile,
    liquid: &LiquidFile,
    temperature: Option<f64>,
) -> Result<(Sphere, Liquid, f64, bool), SceneError> {
    let water = Liquid::water();
    let checked = Sphere {
        radius: positive("sphere.radius", sphere.radius)?,
        youngs_modulus: positive("sphere.youngs_modulus", sphere.youngs_modulus)?,
        poisson_ratio: {
            let nu = sphere.poisson_ratio;
            if nu > -1.0 && nu <= 0.5 {
                nu
            } else {
                return Err(invalid(
                    "sphere.poisson_ratio",
                    num(nu),
                    "-1 < poisson_ratio <= 0.5",
                ));
            }
        },
    };
    let fluid = Liquid {
        surface_tension: match liquid.surface_tension {
            Some(v) => positive("liquid.surface_tension", v)?,
            None => water.surface_tension,
        },
        molecular_volume: match liquid.molecular_volume {
            Some(v) => positive("liquid.molecular_volume", v)?,
            None => water.molecular_volume,
        },
        contact_angle_deg: match liquid.contact_angle_deg {
            Some(v) if (0.0..90.0).contains(&v) => v,
            Some(v) => {
                return Err(invalid(
                    "liquid.contact_angle_deg",
                    num(v),
                    "0 <= contact_angle_deg < 90",
                ))
            }
            None => water.contact_angle_deg,
        },
    };
    let is_water = liquid.surface_tension.is_none() && liquid.molecular_volume.is_none();
    let temperature = match temperature {
        Some(t) => positive("temperature", t)?,
        None => ROOM_TEMPERATURE,
    };
    Ok((checked, fluid, temperature, is_water))
}

/// The derived quantities at humidity `rh` (the scene's `i`-th), an error named by the JSON path
/// of that humidity.
fn derived_at(
    conditions: &Conditions,
    rh: f64,
    i: usize,
) -> Result<crate::models::Derived, SceneError> {
    let c = Conditions {
        relative_humidity: rh,
        ..*conditions
    };
    c.derive().map_err(|e| {
        let path = if e.field == "relative_humidity" {
            format!("relative_humidity[{i}]")
        } else {
            e.field.clone()
        };
        invalid(path, e.value, e.allowed)
    })
}

/// One sphere, liquid, temperature and humidity checked as [`super::parse`] checks a scene that
/// gives them (with `relative_humidity` one number), in the same order and with the same
/// messages, against `models` (each model's own check, named `model` for the first and
/// `compare[i]` for the others): for callers that have no scene text, such as bindings that
/// take these inputs one set at a time. Returns the conditions and whether the liquid is the
/// default water (neither `surface_tension` nor `molecular_volume` given).
///
/// ```
/// use pulloff::scene::file::{LiquidFile, SphereFile};
/// let sphere = SphereFile { radius: -1.0, youngs_modulus: 1e9, poisson_ratio: 0.3 };
/// let e = pulloff::scene::check_conditions(&sphere, &LiquidFile::default(), None, 0.5, &[])
///     .unwrap_err();
/// assert_eq!(e.to_string(), "invalid scene: sphere.radius = -1.0: allowed a finite number > 0");
/// ```
pub fn check_conditions(
    sphere: &SphereFile,
    liquid: &LiquidFile,
    temperature: Option<f64>,
    relative_humidity: f64,
    models: &[ModelRef],
) -> Result<(Conditions, bool), SceneError> {
    let (sphere, liquid, temperature, is_water) = sphere_and_liquid(sphere, liquid, temperature)?;
    let conditions = Conditions {
        sphere,
        liquid,
        temperature,
        relative_humidity: humidity("relative_humidity", relative_humidity)?,
    };
    physical(&conditions)?;
    derived_at(&conditions, relative_humidity, 0)?;
    models_fit(models, &conditions, "")?;
    Ok((conditions, is_water))
}

/// A scene's model object (`{"kind": …, options…}`) as validation reads it, its errors named
/// from the JSON path `path` (`"model"`, `"compare[0]"`).
pub fn parse_model(path: &str, value: &serde_json::Value) -> Result<ModelRef, SceneError> {
    model(path, value)
}

/// A force curve's trigger force (N) checked as a `force_curve` study's is, named `path`.
pub fn check_trigger_force(path: &str, c: &Conditions, force: f64) -> Result<f64, SceneError> {
    trigger(path, c, force)
}

/// One spring stiffness (N/m) checked as a study's `stiffness` is, named `path`.
pub fn check_stiffness(path: &str, stiffness: f64) -> Result<f64, SceneError> {
    stiffnesses(path, Some(&StiffnessFile::One(stiffness))).map(|k| k[0])
}

pub(super) fn validate(f: SceneFile, dir: Option<&std::path::Path>) -> Result<Scene, SceneError> {
    header(&f)?;
    let (conditions, is_water, humidities) = scene_conditions(&f)?;
    let models = scene_models(&f, &conditions)?;
    if f.studies.is_empty() {
        return Err(invalid("studies", "[]", "at least one study"));
    }
    let studies = f
        .studies
        .iter()
        .enumerate()
        .map(|(i, s)| study(i, s, dir, &conditions, &models, &humidities))
        .collect::<Result<Vec<_>, _>>()?;
    let plots = f
        .plots
        .iter()
        .enumerate()
        .map(|(i, plot)| {
            let at = PlotAt {
                i,
                studies: &studies,
            };
            at.plot(plot, &humidities)
        })
        .collect::<Result<Vec<_>, _>>()?;
    unique_files(&plots)?;
    let scene = Scene {
        name: f.name,
        description: f.description,
        notes: f.notes,
        conditions,
        water: is_water,
        humidities,
        models,
        studies,
        plots,
        path_settings: path_settings(&f.continuation)?,
        settings: settings(&f.continuation)?,
    };
    let runs = super::run::run_count(&scene);
    if runs > MAX_RUNS {
        return Err(invalid(
            "studies",
            format!("{runs} runs"),
            format!("at most {MAX_RUNS} runs (studies x models x humidities): split the scene"),
        ));
    }
    Ok(scene)
}

/// The scene's name, description and notes, and the lengths of its compare, studies and plots
/// lists.
fn header(f: &SceneFile) -> Result<(), SceneError> {
    let name_ok = !f.name.is_empty()
        && f.name.len() <= MAX_NAME
        && !f.name.starts_with('.')
        && f.name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
    if !name_ok {
        return Err(invalid(
            "name",
            format!("{:?}", f.name),
            format!("1 to {MAX_NAME} ASCII letters (a-z, A-Z: no accents), digits, '-', '_' or '.', not starting with '.'"),
        ));
    }
    if let Some(d) = &f.description {
        text("description", d, MAX_TEXT, false)?;
    }
    list_len("notes", f.notes.len(), MAX_ITEMS)?;
    for (i, n) in f.notes.iter().enumerate() {
        text(&format!("notes[{i}]"), n, MAX_TEXT, false)?;
    }
    list_len("compare", f.compare.len(), MAX_ITEMS)?;
    list_len("studies", f.studies.len(), MAX_ITEMS)?;
    list_len("plots", f.plots.len(), MAX_ITEMS)?;
    Ok(())
}

/// The scene's conditions (at its first humidity), whether the liquid is the default water, and
/// its humidities, each of which gives finite derived quantities.
fn scene_conditions(f: &SceneFile) -> Result<(Conditions, bool, Vec<f64>), SceneError> {
    let (sphere, liquid, temperature, is_water) =
        sphere_and_liquid(&f.sphere, &f.liquid, f.temperature)?;
    let humidities = humidities(&f.relative_humidity)?;
    let conditions = Conditions {
        sphere,
        liquid,
        temperature,
        relative_humidity: humidities[0],
    };
    physical(&conditions)?;
    // Every humidity must give finite derived quantities. Each of them is monotone in RH, so
    // the driest and the wettest humidity decide for all (one pass to find them).
    let (mut driest, mut wettest) = (0, 0);
    for (i, &rh) in humidities.iter().enumerate() {
        if rh < humidities[driest] {
            driest = i;
        }
        if rh > humidities[wettest] {
            wettest = i;
        }
    }
    for i in [driest, wettest] {
        derived_at(&conditions, humidities[i], i)?;
    }
    Ok((conditions, is_water, humidities))
}

/// The scene's model and the models it is compared with, each checked against `conditions`.
fn scene_models(f: &SceneFile, conditions: &Conditions) -> Result<Vec<ModelRef>, SceneError> {
    let mut models = vec![model("model", &f.model)?];
    for (i, m) in f.compare.iter().enumerate() {
        models.push(model(&format!("compare[{i}]"), m)?);
    }
    models_fit(&models, conditions, "")?;
    Ok(models)
}

/// The force (N) of a study's field `path`, 0 when absent: finite and inside the range
/// [`limits::force`] allows under `conditions`.
fn study_force(path: &str, conditions: &Conditions, v: Option<f64>) -> Result<f64, SceneError> {
    let v = v.unwrap_or(0.0);
    if !v.is_finite() {
        return Err(invalid(path, num(v), "a finite number"));
    }
    limits::force(conditions, v).map_err(|allowed| invalid(path, num(v), allowed))
}

/// The study `studies[i]` of a scene whose file lies in `dir`, checked against the scene's
/// conditions, models and humidities.
/// A force-curve study (number `i`) refused where a model of the scene has no path to trace
/// (Grobelny et al.'s pull-off is a formula at zero load): at check, not as a failure of each of
/// its runs. (A path study of such a model records its pull-off, with a warning that it is not
/// a path.)
fn pathless(i: usize, models: &[ModelRef], what: &str) -> Result<(), SceneError> {
    match models.iter().find(|m| !m.traces_path()) {
        Some(m) => Err(invalid(
            format!("studies[{i}].{what}"),
            if what == "kind" {
                "\"force_curve\""
            } else {
                "a force curve"
            },
            format!(
                "a study every model of the scene can run: {} has no path to trace (its \
                 pull-off is a formula at zero load), so no force curve; study it in a pulloff \
                 study, or take it out of model and compare",
                m.tag()
            ),
        )),
        None => Ok(()),
    }
}

fn study(
    i: usize,
    s: &StudyFile,
    dir: Option<&std::path::Path>,
    conditions: &Conditions,
    models: &[ModelRef],
    humidities: &[f64],
) -> Result<Study, SceneError> {
    let p = |k: &str| format!("studies[{i}].{k}");
    if let StudyFile::ForceCurve { .. } = s {
        pathless(i, models, "kind")?;
    }
    if let StudyFile::Fit(fit) = s {
        if curve_observable(fit).is_some() {
            pathless(i, models, "observable")?;
        }
    }
    Ok(match s {
        StudyFile::Path {
            start_force,
            stiffness,
        } => Study::Path {
            start_force: study_force(&p("start_force"), conditions, *start_force)?,
            stiffness: stiffnesses(&p("stiffness"), stiffness.as_ref())?,
        },
        StudyFile::Pulloff {
            start_force,
            stiffness,
        } => Study::Pulloff {
            start_force: study_force(&p("start_force"), conditions, *start_force)?,
            stiffness: stiffnesses(&p("stiffness"), stiffness.as_ref())?,
        },
        StudyFile::ForceCurve {
            stiffness,
            trigger_force,
        } => Study::ForceCurve {
            stiffness: stiffnesses(&p("stiffness"), Some(stiffness))?,
            trigger_force: match trigger_force {
                None => None,
                Some(f) => Some(trigger(&p("trigger_force"), conditions, *f)?),
            },
        },
        StudyFile::PulloffLocus {
            parameter,
            from,
            to,
            points,
            spacing,
        } => locus_study(
            i,
            conditions,
            models,
            humidities,
            *parameter,
            (*from, *to, *points, *spacing),
        )?,
        StudyFile::Fit(fit) if curve_observable(fit).is_some() => {
            let k = curve_observable(fit).unwrap_or(f64::NAN);
            let at = format!("studies[{i}].observable.stiffness");
            crate::models::spring::check_stiffness(&at, k)
                .map_err(|e| invalid(at.clone(), num(k), e.allowed))?;
            let curves = super::curve_fit::curve_fit_study(
                fit,
                &format!("studies[{i}]"),
                dir,
                (conditions, models),
                k,
            )?;
            Study::Fit(super::fit::FitStudy {
                observable: crate::models::fit::Observable::Spring {
                    stiffness: k,
                    quantity: crate::models::fit::SpringQuantity::ForceCurve,
                },
                sweep: crate::models::Sweep::RelativeHumidity,
                data: Vec::new(),
                parameters: curves.spec.parameters.clone(),
                source: curves.source.clone(),
                curve_points: 120,
                curves: Some(Box::new(curves)),
            })
        }
        StudyFile::Fit(fit) => Study::Fit(super::fit::fit_study(
            fit,
            &format!("studies[{i}]"),
            dir,
            conditions,
            models,
        )?),
        StudyFile::Profile {
            force,
            r_max,
            points,
        } => profile_study(i, conditions, *force, *r_max, *points)?,
    })
}

/// The stiffness of a fit's observable when it is a whole force curve.
fn curve_observable(fit: &super::fit::FitFile) -> Option<f64> {
    match &fit.observable {
        super::fit::ObservableFile::Spring(s)
            if matches!(s.quantity, Some(super::fit::SpringQuantityFile::ForceCurve)) =>
        {
            Some(s.stiffness)
        }
        _ => None,
    }
}

/// The profile study `studies[i]`: its force, its largest radius (inside the sphere) and its
/// number of points (400 when absent).
fn profile_study(
    i: usize,
    conditions: &Conditions,
    force: Option<f64>,
    r_max: Option<f64>,
    points: Option<u64>,
) -> Result<Study, SceneError> {
    let p = |k: &str| format!("studies[{i}].{k}");
    Ok(Study::Profile {
        force: study_force(&p("force"), conditions, force)?,
        r_max: r_max
            .map(|r| {
                bounded(
                    &p("r_max"),
                    positive(&p("r_max"), r)?,
                    (0.0, conditions.sphere.radius),
                    " m (the sphere's radius: beyond it there is no sphere)",
                )
            })
            .transpose()?,
        points: match points {
            None => 400,
            Some(n) if (2..=MAX_VALUES as u64).contains(&n) => n as usize,
            Some(n) => {
                return Err(invalid(
                    p("points"),
                    n,
                    format!("an integer, 2 <= points <= {MAX_VALUES}"),
                ))
            }
        },
    })
}

/// The plot `plots[i]` of a scene with the (checked) studies `studies`: its JSON paths and the
/// checks of its fields.
struct PlotAt<'a> {
    i: usize,
    studies: &'a [Study],
}

impl PlotAt<'_> {
    /// The JSON path of the plot's field `k`.
    fn p(&self, k: &str) -> String {
        format!("plots[{}].{k}", self.i)
    }

    /// A study of kind `study` in the scene (a pulloff_locus serves for "pulloff"), which a plot
    /// of that kind needs.
    fn needs(&self, study: &str) -> Result<(), SceneError> {
        let has = self
            .studies
            .iter()
            .any(|s| s.name() == study || (study == "pulloff" && s.name() == "pulloff_locus"));
        if has {
            Ok(())
        } else {
            Err(invalid(
                self.p("kind"),
                format!("{study:?}"),
                format!("a plot of kind {study:?} needs a study of kind {study:?}"),
            ))
        }
    }

    /// The plot's title, empty when absent, checked as one line of text.
    fn title(&self, t: &Option<String>) -> Result<String, SceneError> {
        let t = t.clone().unwrap_or_default();
        text(&self.p("title"), &t, MAX_TITLE, true)?;
        Ok(t)
    }

    /// A film thickness (m) of the plot's field `k`, inside [`limits::FILM`].
    fn film(&self, k: &str, v: Option<f64>) -> Result<Option<f64>, SceneError> {
        v.map(|t| bounded(&self.p(k), t, limits::FILM, " m"))
            .transpose()
    }

    /// The plot checked against the scene's studies and `humidities`, by its kind.
    fn plot(&self, plot: &PlotFile, humidities: &[f64]) -> Result<Plot, SceneError> {
        let p = |k: &str| self.p(k);
        Ok(match plot {
            PlotFile::Path {
                x,
                y,
                file,
                title: t,
                loci,
                locus_points,
                unstable,
                x_range,
                y_range,
            } => {
                self.needs("path")?;
                list_len(&p("loci"), loci.len(), MAX_ITEMS)?;
                let (x, y) = (quantity(*x), quantity(*y));
                Plot::Path {
                    x,
                    y,
                    file: file_name(
                        &p("file"),
                        file.as_ref(),
                        format!("{}_vs_{}.svg", quantity_name(y), quantity_name(x)),
                    )?,
                    title: self.title(t)?,
                    fixed_load_locus: loci.contains(&LocusFile::FixedLoad),
                    fixed_grips_locus: loci.contains(&LocusFile::FixedGrips),
                    locus_points: self.locus_points(*locus_points)?,
                    x_range: range(&p("x_range"), *x_range)?,
                    y_range: range(&p("y_range"), *y_range)?,
                    unstable: unstable_control(*unstable),
                }
            }
            PlotFile::ForceCurve {
                stiffness,
                relative_humidity,
                file,
                title,
            } => {
                self.needs("force_curve")?;
                self.force_curve_plot(stiffness, *relative_humidity, file, title, humidities)?
            }
            PlotFile::Pulloff {
                file,
                title: t,
                panels,
                film_threshold,
                parameter,
            } => {
                self.needs("pulloff")?;
                self.pulloff_plot(file, t, panels, *film_threshold, *parameter)?
            }
            PlotFile::Fit {
                study,
                file,
                title,
                log_x,
            } => {
                self.needs("fit")?;
                Plot::Fit {
                    study: self.fit_study(*study)?,
                    file: file_name(&p("file"), file.as_ref(), "fit.svg".into())?,
                    title: title.clone().unwrap_or_default(),
                    log_x: log_x.unwrap_or(false),
                }
            }
            PlotFile::Profile {
                file,
                title: t,
                film_line,
                y_range,
            } => {
                self.needs("profile")?;
                Plot::Profile {
                    file: file_name(&p("file"), file.as_ref(), "profile.svg".into())?,
                    title: self.title(t)?,
                    film_line: self.film("film_line", *film_line)?,
                    y_range: range(&p("y_range"), *y_range)?,
                }
            }
        })
    }

    /// A force-curve plot of the springs `stiffness` (each one of a force_curve study's) at
    /// `relative_humidity`, one of the scene's `humidities` (the first when absent).
    fn force_curve_plot(
        &self,
        stiffness: &StiffnessFile,
        relative_humidity: Option<f64>,
        file: &Option<String>,
        title: &Option<String>,
        humidities: &[f64],
    ) -> Result<Plot, SceneError> {
        let ks = self.curve_springs(stiffness)?;
        let rh = match relative_humidity {
            None => humidities[0],
            Some(rh) if humidities.contains(&rh) => rh,
            Some(rh) => {
                return Err(invalid(
                    self.p("relative_humidity"),
                    rh,
                    "one of the scene's relative humidities",
                ))
            }
        };
        Ok(Plot::ForceCurve {
            file: file_name(&self.p("file"), file.as_ref(), "force_curve.svg".into())?,
            title: title.clone().unwrap_or_default(),
            stiffness: ks,
            relative_humidity: rh,
        })
    }

    /// A pull-off plot: its panels (the force alone when none is listed), film threshold and
    /// parameter.
    fn pulloff_plot(
        &self,
        file: &Option<String>,
        title: &Option<String>,
        panels: &[PanelFile],
        film_threshold: Option<f64>,
        parameter: Option<SweepFile>,
    ) -> Result<Plot, SceneError> {
        list_len(&self.p("panels"), panels.len(), MAX_ITEMS)?;
        Ok(Plot::Pulloff {
            parameter: parameter.map(sweep_of),
            file: file_name(
                &self.p("file"),
                file.as_ref(),
                "pulloff_vs_humidity.svg".into(),
            )?,
            title: self.title(title)?,
            panels: if panels.is_empty() {
                vec![PanelFile::Force]
            } else {
                panels.to_vec()
            },
            film_threshold: self.film("film_threshold", film_threshold)?,
        })
    }

    /// A path plot's points along each locus: 60 when absent.
    fn locus_points(&self, n: Option<u64>) -> Result<usize, SceneError> {
        match n {
            None => Ok(60),
            Some(n) if (2..=MAX_LOCUS_POINTS as u64).contains(&n) => Ok(n as usize),
            Some(n) => Err(invalid(
                self.p("locus_points"),
                n,
                format!("an integer, 2 <= locus_points <= {MAX_LOCUS_POINTS}"),
            )),
        }
    }

    /// A force-curve plot's springs, each one of a force_curve study's.
    fn curve_springs(&self, stiffness: &StiffnessFile) -> Result<Vec<f64>, SceneError> {
        let ks = stiffnesses(&self.p("stiffness"), Some(stiffness))?;
        for (j, k) in ks.iter().enumerate() {
            let listed = self
                .studies
                .iter()
                .any(|s| matches!(s, Study::ForceCurve { stiffness, .. } if stiffness.contains(k)));
            if !listed {
                return Err(invalid(
                    if ks.len() > 1 {
                        format!("plots[{}].stiffness[{j}]", self.i)
                    } else {
                        self.p("stiffness")
                    },
                    k,
                    "a stiffness listed by a force_curve study's \"stiffness\"",
                ));
            }
        }
        Ok(ks)
    }

    /// The index among the scene's studies of the fit study a fit plot draws: `study`, or the
    /// first fit study when absent.
    fn fit_study(&self, study: Option<u64>) -> Result<usize, SceneError> {
        let index = match study {
            None => self.studies.iter().position(|s| matches!(s, Study::Fit(_))),
            Some(j) => usize::try_from(j)
                .ok()
                .filter(|&j| matches!(self.studies.get(j), Some(Study::Fit(_)))),
        };
        index.ok_or_else(|| {
            invalid(
                self.p("study"),
                study.map_or("none".to_string(), |j| j.to_string()),
                "the index of a fit study among the scene's studies",
            )
        })
    }
}

/// The control a path plot draws the unstable parts of its path for (fixed load when absent).
fn unstable_control(unstable: Option<UnstableFile>) -> Option<Control> {
    match unstable.unwrap_or(UnstableFile::FixedLoad) {
        UnstableFile::FixedLoad => Some(Control::FixedLoad),
        UnstableFile::FixedGrips => Some(Control::FixedGrips),
        UnstableFile::None => None,
    }
}

/// Every plot's file name used once, also where case does not count (macOS, Windows): linear,
/// by hash.
fn unique_files(plots: &[Plot]) -> Result<(), SceneError> {
    let mut files = std::collections::HashSet::new();
    for (i, plot) in plots.iter().enumerate() {
        if !files.insert(plot.file().to_ascii_lowercase()) {
            return Err(invalid(
                format!("plots[{i}].file"),
                format!("{:?}", plot.file()),
                "a file name no other plot of the scene uses (letter case aside)",
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::tidy;

    #[test]
    fn tidy_gives_the_decimal_meant_and_leaves_other_values() {
        // 0.1 + 0.05 and friends: the double of the decimal, by either route (m <= 22 or not).
        assert_eq!(tidy(0.1 + 0.05), 0.15);
        assert_eq!(tidy(0.1 + 0.2), 0.3);
        assert_eq!(tidy(3e-9 + 1e-9 * 0.3), 3.3e-9);
        assert_eq!(tidy(1e-20 * 3.0 + 1e-21 * 3.0), 3.3e-20);
        assert_eq!(tidy(1e17 + 3e16), 1.3e17);
        // Values far from any 15-digit decimal, zero and non-finite ones are kept.
        for v in [
            std::f64::consts::PI,
            10f64.powf(0.125),
            0.0,
            -0.0,
            f64::INFINITY,
        ] {
            assert_eq!(tidy(v).to_bits(), v.to_bits(), "{v}");
        }
        assert!(tidy(f64::NAN).is_nan());
        // Never more than 4 ulp away.
        let mut x = 0.01;
        for _ in 0..10_000 {
            x += 0.000_097;
            let t = tidy(x);
            assert!((t - x).abs() <= 4.0 * f64::EPSILON * x, "{x} -> {t}");
        }
    }
}
