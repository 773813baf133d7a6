//! Validation of a parsed scene file: every value against its range, with the JSON path of the
//! field, its value and what is allowed, before anything runs.

use crate::continuation::Settings;
use crate::models::conditions::ROOM_TEMPERATURE;
use crate::models::path::MAX_SPRINGS;
use crate::models::Control;
use crate::models::{Conditions, Liquid, ModelRef, Sphere, Sweep};

use super::file::*;
use super::{invalid, Plot, Quantity, Scene, SceneError, Study};

fn positive(path: &str, v: f64) -> Result<f64, SceneError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(path, v, "a finite number > 0"))
    }
}

fn finite(path: &str, v: f64) -> Result<f64, SceneError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(path, v, "a finite number"))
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
        if !(k.is_finite() && k > 0.0 && k <= 1e12) {
            return Err(invalid(at, k, "a stiffness in N/m, 0 < k <= 1e12"));
        }
    }
    Ok(list)
}

fn humidity(path: &str, v: f64) -> Result<f64, SceneError> {
    if v > 0.0 && v < 1.0 {
        Ok(v)
    } else {
        Err(invalid(path, v, "0 < relative_humidity < 1"))
    }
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
            list.iter()
                .enumerate()
                .map(|(i, v)| number(&format!("{path}[{i}]"), v))
                .collect()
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
                .filter(|n| (1..=1_000_000).contains(n))
                .ok_or_else(|| {
                    invalid(
                        format!("{path}.points"),
                        points_value,
                        "an integer, 1 <= points <= 1000000",
                    )
                })? as usize;
            if points > 1 && !(from < to) {
                return Err(invalid(
                    format!("{path}.from"),
                    from,
                    format!("from < to = {to}"),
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
            Ok((0..points)
                .map(|i| {
                    let f = if points == 1 {
                        0.0
                    } else {
                        i as f64 / (points - 1) as f64
                    };
                    if log {
                        (from.ln() + f * (to.ln() - from.ln())).exp()
                    } else {
                        from + f * (to - from)
                    }
                    .clamp(from, to)
                })
                .collect())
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
        let names: Vec<String> = crate::models::FAMILIES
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
        .and_then(crate::models::family)
        .ok_or_else(|| {
            invalid(
                format!("{path}.kind"),
                kind.map_or("(missing)".to_string(), |k| k.to_string()),
                kinds(),
            )
        })?;
    family
        .parse(object, path)
        .map_err(|e| invalid(e.field, e.value, e.allowed))
}

fn file_name(path: &str, name: Option<&String>, default: String) -> Result<String, SceneError> {
    let name = name.cloned().unwrap_or(default);
    let ok = !name.is_empty()
        && name.ends_with(".svg")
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
            "a file name ending in .svg, of letters, digits, '-', '_' and '.'",
        ))
    }
}

fn range(path: &str, r: Option<[f64; 2]>) -> Result<Option<[f64; 2]>, SceneError> {
    match r {
        Some([lo, hi]) if !(lo.is_finite() && hi.is_finite() && lo < hi) => Err(invalid(
            path,
            format!("[{lo}, {hi}]"),
            "[min, max] with finite min < max",
        )),
        other => Ok(other),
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
    let count = |path: &str, v: u64| -> Result<usize, SceneError> {
        if (1..=100_000_000).contains(&v) {
            Ok(v as usize)
        } else {
            Err(invalid(path, v, "an integer, 1 <= value <= 100000000"))
        }
    };
    s.ds = c.ds.unwrap_or(s.ds);
    s.ds_min = c.ds_min.unwrap_or(s.ds_min);
    s.ds_max = c.ds_max.unwrap_or(s.ds_max);
    if let Some(v) = c.max_steps {
        s.max_steps = count("continuation.max_steps", v)?;
    }
    s.newton_tolerance = c.newton_tolerance.unwrap_or(s.newton_tolerance);
    s.newton_step_tolerance = c.newton_step_tolerance.unwrap_or(s.newton_step_tolerance);
    if let Some(v) = c.max_newton_iterations {
        s.max_newton_iterations = count("continuation.max_newton_iterations", v)?;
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

fn locus_study(
    i: usize,
    conditions: &Conditions,
    humidities: &[f64],
    parameter: Option<SweepFile>,
    (from, to, points, spacing): Range,
) -> Result<Study, SceneError> {
    let p = |k: &str| format!("studies[{i}].{k}");
    let sweep = sweep_of(parameter.unwrap_or(SweepFile::RelativeHumidity));
    if sweep == Sweep::RelativeHumidity {
        if let Some((k, v)) = [("from", from), ("to", to)]
            .iter()
            .find_map(|(k, v)| v.map(|v| (*k, v)))
        {
            return Err(invalid(
                p(k),
                v,
                "absent: a humidity locus runs over the scene's relative_humidity",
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
            from,
            format!("finite, from < to = {to}"),
        ));
    }
    let points = match points {
        Some(n) if (2..=1_000_000).contains(&n) => n as usize,
        Some(n) => {
            return Err(invalid(
                p("points"),
                n,
                "an integer, 2 <= points <= 1000000",
            ))
        }
        None => return Err(invalid(p("points"), "(missing)", "an integer >= 2")),
    };
    let log = spacing == Some(Spacing::Log);
    if log && !(from > 0.0) {
        return Err(invalid(p("from"), from, "> 0 for log spacing"));
    }
    let values: Vec<f64> = (0..points)
        .map(|k| {
            let f = k as f64 / (points - 1) as f64;
            if log {
                (from.ln() + f * (to.ln() - from.ln())).exp()
            } else {
                from + f * (to - from)
            }
            .clamp(from, to)
        })
        .collect();
    for v in [from, to] {
        let key = p(if v == from { "from" } else { "to" });
        if sweep == Sweep::Stiffness {
            if !(v > 0.0 && v <= 1e12) {
                return Err(invalid(key, v, "a stiffness in N/m, 0 < k <= 1e12"));
            }
            continue;
        }
        sweep
            .derive(conditions, v)
            .map_err(|e| invalid(key, v, e.allowed))?;
    }
    Ok(Study::PulloffLocus { sweep, values })
}

fn path_settings(c: &Option<ContinuationFile>) -> Result<Settings, SceneError> {
    let mut s = settings(c)?;
    if c.as_ref().and_then(|c| c.ds_max).is_none() {
        s.ds_max = s.ds_max.min(0.04);
        s.ds = s.ds.min(s.ds_max);
    }
    Ok(s)
}

pub(super) fn validate(f: SceneFile, dir: Option<&std::path::Path>) -> Result<Scene, SceneError> {
    let name_ok = !f.name.is_empty()
        && f.name.len() <= 100
        && !f.name.starts_with('.')
        && f.name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
    if !name_ok {
        return Err(invalid(
            "name",
            format!("{:?}", f.name),
            "1 to 100 letters, digits, '-', '_' or '.', not starting with '.'",
        ));
    }
    let water = Liquid::water();
    let sphere = Sphere {
        radius: positive("sphere.radius", f.sphere.radius)?,
        youngs_modulus: positive("sphere.youngs_modulus", f.sphere.youngs_modulus)?,
        poisson_ratio: {
            let nu = f.sphere.poisson_ratio;
            if nu > -1.0 && nu <= 0.5 {
                nu
            } else {
                return Err(invalid(
                    "sphere.poisson_ratio",
                    nu,
                    "-1 < poisson_ratio <= 0.5",
                ));
            }
        },
    };
    let liquid = Liquid {
        surface_tension: match f.liquid.surface_tension {
            Some(v) => positive("liquid.surface_tension", v)?,
            None => water.surface_tension,
        },
        molecular_volume: match f.liquid.molecular_volume {
            Some(v) => positive("liquid.molecular_volume", v)?,
            None => water.molecular_volume,
        },
        contact_angle_deg: match f.liquid.contact_angle_deg {
            Some(v) if (0.0..90.0).contains(&v) => v,
            Some(v) => {
                return Err(invalid(
                    "liquid.contact_angle_deg",
                    v,
                    "0 <= contact_angle_deg < 90",
                ))
            }
            None => water.contact_angle_deg,
        },
    };
    let temperature = match f.temperature {
        Some(t) => positive("temperature", t)?,
        None => ROOM_TEMPERATURE,
    };
    let humidities = humidities(&f.relative_humidity)?;
    for (i, rh) in humidities.iter().enumerate() {
        if humidities[..i].contains(rh) {
            return Err(invalid(
                format!("relative_humidity[{i}]"),
                rh,
                "each humidity listed once",
            ));
        }
    }
    let conditions = Conditions {
        sphere,
        liquid,
        temperature,
        relative_humidity: humidities[0],
    };
    // Every humidity must give finite derived quantities (e.g. no overflow of λ).
    for (i, &rh) in humidities.iter().enumerate() {
        let c = Conditions {
            relative_humidity: rh,
            ..conditions
        };
        c.derive().map_err(|e| {
            let path = if e.field == "relative_humidity" {
                format!("relative_humidity[{i}]")
            } else {
                e.field.clone()
            };
            invalid(path, e.value, e.allowed)
        })?;
    }
    let mut models = vec![model("model", &f.model)?];
    for (i, m) in f.compare.iter().enumerate() {
        models.push(model(&format!("compare[{i}]"), m)?);
    }
    if f.studies.is_empty() {
        return Err(invalid("studies", "[]", "at least one study"));
    }
    let mut studies = Vec::new();
    for (i, s) in f.studies.iter().enumerate() {
        let p = |k: &str| format!("studies[{i}].{k}");
        studies.push(match s {
            StudyFile::Path {
                start_force,
                stiffness,
            } => Study::Path {
                start_force: finite(&p("start_force"), start_force.unwrap_or(0.0))?,
                stiffness: stiffnesses(&p("stiffness"), stiffness.as_ref())?,
            },
            StudyFile::Pulloff {
                start_force,
                stiffness,
            } => Study::Pulloff {
                start_force: finite(&p("start_force"), start_force.unwrap_or(0.0))?,
                stiffness: stiffnesses(&p("stiffness"), stiffness.as_ref())?,
            },
            StudyFile::PulloffLocus {
                parameter,
                from,
                to,
                points,
                spacing,
            } => locus_study(
                i,
                &conditions,
                &humidities,
                *parameter,
                (*from, *to, *points, *spacing),
            )?,
            StudyFile::Fit(fit) => Study::Fit(super::fit::fit_study(
                fit,
                &format!("studies[{i}]"),
                dir,
                &conditions,
                &models,
            )?),
            StudyFile::Profile {
                force,
                r_max,
                points,
            } => Study::Profile {
                force: finite(&p("force"), force.unwrap_or(0.0))?,
                r_max: r_max.map(|r| positive(&p("r_max"), r)).transpose()?,
                points: match points {
                    None => 400,
                    Some(n) if (2..=1_000_000).contains(n) => *n as usize,
                    Some(n) => {
                        return Err(invalid(
                            p("points"),
                            n,
                            "an integer, 2 <= points <= 1000000",
                        ))
                    }
                },
            },
        });
    }
    let has = |name: &str| {
        studies
            .iter()
            .any(|s| s.name() == name || (name == "pulloff" && s.name() == "pulloff_locus"))
    };
    let mut plots = Vec::new();
    for (i, plot) in f.plots.iter().enumerate() {
        let p = |k: &str| format!("plots[{i}].{k}");
        let needs = |study: &str| -> Result<(), SceneError> {
            if has(study) {
                Ok(())
            } else {
                Err(invalid(
                    format!("plots[{i}].kind"),
                    format!("{study:?}"),
                    format!("a plot of kind {study:?} needs a study of kind {study:?}"),
                ))
            }
        };
        plots.push(match plot {
            PlotFile::Path {
                x,
                y,
                file,
                title,
                loci,
                locus_points,
                unstable,
                x_range,
                y_range,
            } => {
                needs("path")?;
                let (x, y) = (quantity(*x), quantity(*y));
                Plot::Path {
                    x,
                    y,
                    file: file_name(
                        &p("file"),
                        file.as_ref(),
                        format!("{}_vs_{}.svg", quantity_name(y), quantity_name(x)),
                    )?,
                    title: title.clone().unwrap_or_default(),
                    fixed_load_locus: loci.contains(&LocusFile::FixedLoad),
                    fixed_grips_locus: loci.contains(&LocusFile::FixedGrips),
                    locus_points: match locus_points {
                        None => 60,
                        Some(n) if (2..=100_000).contains(n) => *n as usize,
                        Some(n) => {
                            return Err(invalid(
                                p("locus_points"),
                                n,
                                "an integer, 2 <= locus_points <= 100000",
                            ))
                        }
                    },
                    x_range: range(&p("x_range"), *x_range)?,
                    y_range: range(&p("y_range"), *y_range)?,
                    unstable: match unstable.unwrap_or(UnstableFile::FixedLoad) {
                        UnstableFile::FixedLoad => Some(Control::FixedLoad),
                        UnstableFile::FixedGrips => Some(Control::FixedGrips),
                        UnstableFile::None => None,
                    },
                }
            }
            PlotFile::ForceCurve {
                stiffness,
                relative_humidity,
                file,
                title,
            } => {
                needs("path")?;
                let ks = stiffnesses(&p("stiffness"), Some(stiffness))?;
                // Each must be a spring of a path study.
                for (j, k) in ks.iter().enumerate() {
                    let listed = studies.iter().any(
                        |s| matches!(s, Study::Path { stiffness, .. } if stiffness.contains(k)),
                    );
                    if !listed {
                        return Err(invalid(
                            if ks.len() > 1 {
                                format!("plots[{i}].stiffness[{j}]")
                            } else {
                                p("stiffness")
                            },
                            k,
                            "a stiffness listed by a path study's \"stiffness\"",
                        ));
                    }
                }
                let rh = match relative_humidity {
                    None => humidities[0],
                    Some(rh) if humidities.contains(rh) => *rh,
                    Some(rh) => {
                        return Err(invalid(
                            p("relative_humidity"),
                            rh,
                            "one of the scene's relative humidities",
                        ))
                    }
                };
                Plot::ForceCurve {
                    file: file_name(&p("file"), file.as_ref(), "force_curve.svg".into())?,
                    title: title.clone().unwrap_or_default(),
                    stiffness: ks,
                    relative_humidity: rh,
                }
            }
            PlotFile::Pulloff {
                file,
                title,
                panels,
                film_threshold,
                parameter,
            } => {
                needs("pulloff")?;
                Plot::Pulloff {
                    parameter: parameter.map(sweep_of),
                    file: file_name(&p("file"), file.as_ref(), "pulloff_vs_humidity.svg".into())?,
                    title: title.clone().unwrap_or_default(),
                    panels: if panels.is_empty() {
                        vec![PanelFile::Force]
                    } else {
                        panels.clone()
                    },
                    film_threshold: film_threshold
                        .map(|t| positive(&p("film_threshold"), t))
                        .transpose()?,
                }
            }
            PlotFile::Fit {
                study,
                file,
                title,
                log_x,
            } => {
                needs("fit")?;
                let index = match study {
                    None => studies.iter().position(|s| matches!(s, Study::Fit(_))),
                    Some(j) => usize::try_from(*j)
                        .ok()
                        .filter(|&j| matches!(studies.get(j), Some(Study::Fit(_)))),
                };
                let Some(index) = index else {
                    return Err(invalid(
                        p("study"),
                        study.map_or("none".to_string(), |j| j.to_string()),
                        "the index of a fit study among the scene's studies",
                    ));
                };
                Plot::Fit {
                    file: file_name(&p("file"), file.as_ref(), "fit.svg".into())?,
                    title: title.clone().unwrap_or_default(),
                    study: index,
                    log_x: log_x.unwrap_or(false),
                }
            }
            PlotFile::Profile {
                file,
                title,
                film_line,
                y_range,
            } => {
                needs("profile")?;
                Plot::Profile {
                    file: file_name(&p("file"), file.as_ref(), "profile.svg".into())?,
                    title: title.clone().unwrap_or_default(),
                    film_line: film_line
                        .map(|t| positive(&p("film_line"), t))
                        .transpose()?,
                    y_range: range(&p("y_range"), *y_range)?,
                }
            }
        });
    }
    for (i, plot) in plots.iter().enumerate() {
        if plots[..i].iter().any(|q| q.file() == plot.file()) {
            return Err(invalid(
                format!("plots[{i}].file"),
                format!("{:?}", plot.file()),
                "a file name no other plot of the scene uses",
            ));
        }
    }
    Ok(Scene {
        name: f.name,
        description: f.description,
        notes: f.notes,
        conditions,
        humidities,
        models,
        studies,
        plots,
        path_settings: path_settings(&f.continuation)?,
        settings: settings(&f.continuation)?,
    })
}
