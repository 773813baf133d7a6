//! The `fit` study of whole measured force curves: `"observable": {"stiffness": k, "quantity":
//! "force_curve"}`, data as rows or a CSV beside the scene.
//!
//! ```json
//! {"kind": "fit", "observable": {"stiffness": 0.5, "quantity": "force_curve"},
//!  "data": "curve.csv",
//!  "parameters": {"contact_angle_deg": {"min": 0, "max": 89}, "z_offset": {}, "force_offset": {}}}
//! ```
//!
//! Columns: `piezo_m` (Z, increasing towards the surface) and `force_N` (compressive positive)
//! or `deflection_m` (F = k·deflection); optionally `segment` ("approach" or "retract"; without
//! it, the largest Z splits the curve, the rows before it and it the approach),
//! `relative_humidity` (several curves in one table, each curve's rows together, fitted
//! jointly; without it, the scene's humidity) and `sigma_N` (on every row or none). Within a
//! curve the approach comes first. The per-curve parameters `z_offset` (m), `force_offset` (N)
//! and `baseline_slope` (N/m) take optional bounds; without them each curve's are set around its
//! data and its start is estimated from it.

use std::path::{Path, PathBuf};

use crate::models::curve_fit::{CurveFitSpec, Measured, MeasuredCurve, Nuisance};
use crate::models::fit::{Bounds, FitParameter};
use crate::models::{Conditions, ModelRef, Sweep};

use super::fit::{
    fit_parameter, quoted_cell, read_data_file, shown_value, unquoted, BoundsFile, CsvRows,
    DataFile, FitFile, MAX_FILE_BYTES, MAX_ROWS,
};
use super::validate::num;
use super::{invalid, SceneError};

/// The fewest points a curve's approach or retract may have.
pub(crate) const MIN_SEGMENT_POINTS: usize = 8;

/// A validated force-curve fit study.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CurveFitStudy {
    /// What to fit.
    pub spec: CurveFitSpec,
    /// Where the data came from: the CSV file as given, or "inline".
    pub source: String,
}

/// A cell of a data row: a number, or text (the segment).
enum Cell<'a> {
    Number(f64),
    Text(&'a str),
}

const COLUMNS: &str = "piezo_m, force_N (or deflection_m), and optionally segment, \
                       relative_humidity, sigma_N";

/// One row's cells checked: (Z, F, segment, RH, σ).
type Row = (f64, f64, Option<bool>, Option<f64>, Option<f64>);

fn row(cells: &[(&str, Cell<'_>)], k: f64, at: &dyn Fn(&str) -> String) -> Result<Row, SceneError> {
    let (mut z, mut f, mut seg, mut rh, mut sd) = (None, None, None, None, None);
    for (name, cell) in cells {
        let number = |v: &Cell<'_>| match v {
            Cell::Number(x) if x.is_finite() => Ok(*x),
            Cell::Number(x) => Err(invalid(at(name), num(*x), "a finite number")),
            Cell::Text(t) => Err(invalid(
                at(name),
                format!("a JSON string of {} characters", t.chars().count()),
                "a number (not in quotes)",
            )),
        };
        match *name {
            "piezo_m" => z = Some(number(cell)?),
            "force_N" | "deflection_m" => {
                if f.is_some() {
                    return Err(invalid(
                        at(name),
                        "a second force",
                        "one of force_N or deflection_m per row",
                    ));
                }
                let v = number(cell)?;
                f = Some(if *name == "force_N" { v } else { k * v });
            }
            "segment" => {
                seg = Some(match cell {
                    Cell::Text(t) if unquoted(t) == "approach" => false,
                    Cell::Text(t) if unquoted(t) == "retract" => true,
                    Cell::Text(t) => {
                        return Err(invalid(
                            at(name),
                            format!("a text of {} characters", t.chars().count()),
                            "approach or retract (lower case)",
                        ))
                    }
                    Cell::Number(x) => {
                        return Err(invalid(at(name), num(*x), "approach or retract"))
                    }
                })
            }
            "relative_humidity" => {
                let v = number(cell)?;
                if !(v > 0.0 && v < 1.0) {
                    return Err(invalid(at(name), num(v), "0 < relative_humidity < 1"));
                }
                rh = Some(v)
            }
            "sigma_N" => {
                let v = number(cell)?;
                if !(v > 0.0) {
                    return Err(invalid(at(name), num(v), "a standard deviation > 0 (N)"));
                }
                sd = Some(v)
            }
            other => {
                return Err(invalid(
                    at(other),
                    quoted_cell(other, true),
                    format!("a column among {COLUMNS}"),
                ))
            }
        }
    }
    let z = z.ok_or_else(|| invalid(at("piezo_m"), "missing", "a piezo position on every row"))?;
    let f = f.ok_or_else(|| {
        invalid(
            at("force_N"),
            "missing",
            "a force_N or deflection_m on every row",
        )
    })?;
    if z.abs() > 1.0 || f.abs() > 1e4 {
        return Err(invalid(
            at(if z.abs() > 1.0 { "piezo_m" } else { "force_N" }),
            num(if z.abs() > 1.0 { z } else { f }),
            "|piezo_m| <= 1 m and |force_N| <= 1e4 N",
        ));
    }
    Ok((z, f, seg, rh, sd))
}

/// The curves of checked rows `rows` (each with its label for messages), at humidity `rh0`
/// where the rows name none.
fn curves(rows: &[(String, Row)], rh0: f64) -> Result<Vec<MeasuredCurve>, SceneError> {
    let Some(first) = rows.first() else {
        return Err(invalid("data", "no rows", "a measured force curve"));
    };
    let has_segment = first.1 .2.is_some();
    let has_rh = first.1 .3.is_some();
    let weighted = first.1 .4.is_some();
    let mut out: Vec<(MeasuredCurve, Vec<String>)> = Vec::new();
    for (label, (z, f, seg, rh, sd)) in rows {
        let same = |a: bool, b: bool, col: &str| {
            if a == b {
                Ok(())
            } else {
                Err(invalid(
                    format!("{label} column {col}"),
                    if b { "present" } else { "missing" },
                    format!("{col} on every row or on none ({})", rows[0].0),
                ))
            }
        };
        same(has_segment, seg.is_some(), "segment")?;
        same(has_rh, rh.is_some(), "relative_humidity")?;
        same(weighted, sd.is_some(), "sigma_N")?;
        let rh = rh.unwrap_or(rh0);
        let start_new = out.last().is_none_or(|(c, _)| c.relative_humidity != rh);
        if start_new {
            if let Some((_, _)) = out.iter().find(|(c, _)| c.relative_humidity == rh) {
                return Err(invalid(
                    label.clone(),
                    format!("relative_humidity = {}", num(rh)),
                    "each curve's rows together (unsorted: this humidity's curve came before)",
                ));
            }
            out.push((
                MeasuredCurve {
                    relative_humidity: rh,
                    points: Vec::new(),
                },
                Vec::new(),
            ));
        }
        let (curve, labels) = out.last_mut().expect("a curve was just pushed");
        if let (Some(false), Some(last)) = (seg, curve.points.last()) {
            if last.retract {
                return Err(invalid(
                    format!("{label} column segment"),
                    "approach",
                    "the approach's rows before the retract's (unsorted: the retract began \
                     earlier)",
                ));
            }
        }
        curve.points.push(Measured {
            piezo: *z,
            force: *f,
            retract: seg.unwrap_or(false),
            sigma: *sd,
        });
        labels.push(label.clone());
    }
    let mut result = Vec::with_capacity(out.len());
    for (mut curve, labels) in out {
        if !has_segment {
            // The turning point of Z splits the curve: up to the largest Z, the approach.
            let top = curve
                .points
                .iter()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |a, (i, p)| {
                    if p.piezo > a.1 {
                        (i, p.piezo)
                    } else {
                        a
                    }
                })
                .0;
            for p in curve.points.iter_mut().skip(top + 1) {
                p.retract = true;
            }
        }
        check_curve(&curve, &labels)?;
        result.push(curve);
    }
    Ok(result)
}

/// A curve a fit can use: both segments, enough points on each, and a contact.
fn check_curve(curve: &MeasuredCurve, labels: &[String]) -> Result<(), SceneError> {
    let at = || {
        format!(
            "data ({} to {}, relative_humidity = {})",
            labels.first().map_or("", String::as_str),
            labels.last().map_or("", String::as_str),
            num(curve.relative_humidity)
        )
    };
    let retract = curve.points.iter().filter(|p| p.retract).count();
    let approach = curve.points.len() - retract;
    for (n, name) in [(approach, "approach"), (retract, "retract")] {
        if n == 0 {
            return Err(invalid(
                at(),
                format!("no {name} rows (one segment only)"),
                "a curve with both an approach and a retract (a segment column, or Z rising \
                 then falling)",
            ));
        }
        if n < MIN_SEGMENT_POINTS {
            return Err(invalid(
                at(),
                format!("{n} {name} rows (too few points)"),
                format!("at least {MIN_SEGMENT_POINTS} rows on each of approach and retract"),
            ));
        }
    }
    // A σ below 1e-12 of the curve's force span weighs its point beyond what the model's
    // precision (about 1e-9 of it) can meet.
    let span = curve
        .points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.force), b.max(p.force))
        });
    let span = span.1 - span.0;
    if let Some((i, p)) = curve
        .points
        .iter()
        .enumerate()
        .find(|(_, p)| p.sigma.is_some_and(|s| !(s >= 1e-12 * span)))
    {
        return Err(invalid(
            format!("{} column sigma_N", labels[i]),
            num(p.sigma.unwrap_or(0.0)),
            format!(
                "a standard deviation of at least 1e-12 of the curve's force span ({} N)",
                crate::models::fit::number(span)
            ),
        ));
    }
    let looks = crate::models::curve_fit::looks(curve, false);
    let above = looks.top.1;
    if !(above > 5.0 * looks.noise) || !(above > 0.0) {
        return Err(invalid(
            at(),
            format!(
                "no contact (the largest force is {} N above the far approach's baseline, \
                 within 5 times its scatter)",
                crate::models::fit::three_digits(above)
            ),
            "a curve that reaches contact: its force rising well above the baseline of its far \
             approach",
        ));
    }
    Ok(())
}

/// The rows of a CSV text `text` from file `file`, each with its label.
fn csv_rows(text: &str, file: &str, k: f64) -> Result<Vec<(String, Row)>, SceneError> {
    let names = [
        "piezo_m",
        "force_N",
        "deflection_m",
        "segment",
        "relative_humidity",
        "sigma_N",
    ];
    let table = CsvRows::new(
        text,
        file,
        "a header line (e.g. piezo_m,force_N,segment) and one row per point",
        &|c| names.contains(&c),
        &format!("a column name among {COLUMNS}"),
    )?;
    let columns = table.columns.clone();
    let mut rows = Vec::new();
    for row_fields in table {
        let (line, fields) = row_fields?;
        let label = format!("{file} line {line}");
        let at = |c: &str| format!("{label} column {c}");
        let mut cells = Vec::with_capacity(fields.len());
        for (c, f) in columns.iter().zip(&fields) {
            let cell = if c == "segment" {
                Cell::Text(f)
            } else {
                Cell::Number(
                    unquoted(f)
                        .parse()
                        .map_err(|_| invalid(at(c), quoted_cell(f, false), "a number"))?,
                )
            };
            cells.push((c.as_str(), cell));
        }
        rows.push((label.clone(), row(&cells, k, &at)?));
    }
    Ok(rows)
}

/// The rows given inline in the scene at `path`.
fn inline_rows(
    path: &str,
    rows: &[std::collections::BTreeMap<String, serde_json::Value>],
    k: f64,
) -> Result<Vec<(String, Row)>, SceneError> {
    if rows.len() > MAX_ROWS {
        return Err(invalid(
            format!("{path}.data"),
            format!("a list of {}", rows.len()),
            format!("at most {MAX_ROWS} rows"),
        ));
    }
    rows.iter()
        .enumerate()
        .map(|(i, r)| {
            let label = format!("{path}.data[{i}]");
            let at = |c: &str| format!("{label}.{c}");
            let cells = r
                .iter()
                .map(|(name, v)| {
                    let cell = match v {
                        serde_json::Value::String(t) => Cell::Text(t.as_str()),
                        v => match v.as_f64() {
                            Some(x) => Cell::Number(x),
                            None => {
                                return Err(invalid(at(name), shown_value(v), "a number or text"))
                            }
                        },
                    };
                    Ok((name.as_str(), cell))
                })
                .collect::<Result<Vec<_>, SceneError>>()?;
            Ok((label.clone(), row(&cells, k, &at)?))
        })
        .collect()
}

/// The bounds of per-curve parameter `n` at `at` from `b`: none (estimated from each curve),
/// or min and max both, with an optional start.
fn nuisance_bounds(at: &str, n: Nuisance, b: &BoundsFile) -> Result<Option<Bounds>, SceneError> {
    let unit = match n {
        Nuisance::ZOffset => "m",
        Nuisance::ForceOffset => "N",
        Nuisance::BaselineSlope => "N/m",
    };
    let finite = |field: &str, v: f64| {
        if v.is_finite() && v.abs() <= 1e4 {
            Ok(v)
        } else {
            Err(invalid(
                format!("{at}.{field}"),
                num(v),
                format!("a finite value ({unit}) of magnitude at most 1e4"),
            ))
        }
    };
    match (b.min, b.max) {
        (None, None) => {
            if let Some(v) = b.initial {
                finite("initial", v)?;
                return Err(invalid(
                    format!("{at}.initial"),
                    num(v),
                    "an initial value together with min and max (without bounds the start is \
                     estimated from each curve)",
                ));
            }
            Ok(None)
        }
        (Some(lo), Some(hi)) => {
            let (lo, hi) = (finite("min", lo)?, finite("max", hi)?);
            if !(lo < hi) {
                return Err(invalid(
                    format!("{at}.max"),
                    num(hi),
                    format!("a bound above min = {}", num(lo)),
                ));
            }
            let initial = match b.initial {
                Some(v) => {
                    let v = finite("initial", v)?;
                    if !(lo < v && v < hi) {
                        return Err(invalid(
                            format!("{at}.initial"),
                            num(v),
                            format!(
                                "a start strictly inside the bounds ({}, {})",
                                num(lo),
                                num(hi)
                            ),
                        ));
                    }
                    v
                }
                None => f64::NAN,
            };
            Ok(Some(Bounds {
                initial,
                min: lo,
                max: hi,
            }))
        }
        (lo, _) => Err(invalid(
            format!("{at}.{}", if lo.is_none() { "min" } else { "max" }),
            "missing",
            "both min and max, or neither (then each curve's are set around its data)",
        )),
    }
}

/// The force-curve fit study at `path` under a cantilever of stiffness `k`, for the scene's
/// `conditions` and `models`, its data file (if any) read from `dir`.
pub(crate) fn curve_fit_study(
    f: &FitFile,
    path: &str,
    dir: Option<&Path>,
    (conditions, models): (&Conditions, &[ModelRef]),
    k: f64,
) -> Result<CurveFitStudy, SceneError> {
    let (rows, source) = match &f.data {
        DataFile::File(name) => {
            let file: PathBuf = match dir {
                Some(d) => d.join(name),
                None => PathBuf::from(name),
            };
            let label = format!("{path}.data ({})", file.display());
            let text = read_data_file(&file, MAX_FILE_BYTES)
                .map_err(|allowed| invalid(&label, name, allowed))?;
            (
                csv_rows(&text, &file.display().to_string(), k)?,
                name.clone(),
            )
        }
        DataFile::Rows(rows) => (inline_rows(path, rows, k)?, "inline".to_string()),
    };
    if rows.is_empty() {
        return Err(invalid(
            format!("{path}.data"),
            "no rows",
            "a measured force curve",
        ));
    }
    let curves = curves(&rows, conditions.relative_humidity)?;
    let mut parameters: Vec<(FitParameter, Bounds)> = Vec::new();
    let mut nuisance = Vec::new();
    for (name, b) in &f.parameters {
        let at = format!("{path}.parameters.{name}");
        if let Some(n) = Nuisance::from_name(name) {
            nuisance.push((n, nuisance_bounds(&at, n, b)?));
            continue;
        }
        if FitParameter::from_name(name).is_none() {
            return Err(invalid(
                at,
                name.as_str(),
                "one of contact_angle_deg, radius, youngs_modulus, surface_tension, \
                 molecular_volume, film_thickness, z_offset, force_offset, baseline_slope",
            ));
        }
        parameters.push(fit_parameter(
            path,
            name,
            b,
            Sweep::Stiffness,
            conditions,
            models,
        )?);
    }
    parameters.sort_by_key(|(p, _)| *p);
    nuisance.sort_by_key(|(n, _)| *n);
    // The contact angle's (else the surface tension's) start, when the scene gives none, from
    // the curves' adhesion.
    let adhesion_start = [FitParameter::ContactAngle, FitParameter::SurfaceTension]
        .into_iter()
        .find(|p| {
            f.parameters
                .get(p.name())
                .is_some_and(|b| b.initial.is_none())
        });
    if parameters.is_empty() && nuisance.is_empty() {
        return Err(invalid(
            format!("{path}.parameters"),
            "{}",
            "at least one parameter to fit",
        ));
    }
    Ok(CurveFitStudy {
        spec: CurveFitSpec {
            stiffness: k,
            curves,
            parameters,
            nuisance,
            adhesion_start,
        },
        source,
    })
}
