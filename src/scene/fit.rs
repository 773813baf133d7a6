//! The `fit` study: measured pull-offs in (inline rows or a CSV file beside the scene), the
//! parameters to adjust with their starts and bounds, and every row checked before a model runs.
//!
//! ```json
//! {"kind": "fit", "observable": "fixed_load", "data": "pulloff_vs_rh.csv",
//!  "parameters": {"contact_angle_deg": {"initial": 30, "min": 0, "max": 89}}}
//! {"kind": "fit", "observable": {"stiffness": 0.5, "quantity": "jump_force"},
//!  "data": [{"relative_humidity": 0.3, "force": -4.1e-8, "sigma": 1e-9}, …], …}
//! ```
//!
//! Data rows name the variable that differs between measurements (one of relative_humidity,
//! youngs_modulus, radius, contact_angle_deg), the measured `force` (N) or `distance` (m) as the
//! observable measures (or `value` for either) and, optionally on every row, its standard
//! deviation `sigma`. A CSV file has the same names in its header line; lines starting with `#`
//! are comments.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use schemars::JsonSchema;
use serde::Deserialize;

use crate::models::fit::{Bounds, DataPoint, FitParameter, Observable, SpringQuantity};
use crate::models::{spring, Conditions, ModelRef, Sweep};

use super::validate::num;
use super::{invalid, limits, SceneError};

/// The most data rows a fit takes (inline or from a file).
pub(crate) const MAX_ROWS: usize = 1_000_000;
/// The largest data file read (bytes).
pub(crate) const MAX_FILE_BYTES: u64 = 64 << 20;

/// A fit of every model of the scene to measured values.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FitFile {
    /// What the data measure: "fixed_load" (pull-off force, N, tensile negative),
    /// "fixed_grips" (rupture distance −δ††, m, positive) or {"stiffness": k, "quantity": …}
    /// (the jump under a cantilever).
    pub observable: ObservableFile,
    /// The measurements: a list of rows, or the name of a CSV file (relative to the scene file).
    pub data: DataFile,
    /// The parameters to adjust, by name (contact_angle_deg, radius, youngs_modulus,
    /// surface_tension, molecular_volume, film_thickness), each with optional initial, min, max.
    pub parameters: BTreeMap<String, BoundsFile>,
    /// Points along each fitted curve in plots (≥ 2); 120 by default.
    #[serde(default)]
    pub curve_points: Option<u64>,
}

/// What a fit's data measure.
#[derive(Debug, Clone, JsonSchema)]
#[serde(untagged)]
pub enum ObservableFile {
    /// "fixed_load" or "fixed_grips".
    Control(ControlFile),
    /// {"stiffness": k, "quantity": "jump_force" | "snap_off_distance"}: the jump under a
    /// cantilever of stiffness k (N/m).
    Spring(SpringObservableFile),
}

// By hand, for a message that says what is allowed (an untagged enum's says only that nothing
// matched, and a study's fields lose their JSON path inside the tagged study).
impl<'de> Deserialize<'de> for ObservableFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        let allowed = "\"fixed_load\", \"fixed_grips\" or {\"stiffness\": k (N/m), \"quantity\": \
                       \"jump_force\", \"snap_off_distance\" or \"force_curve\"}";
        let bad = || serde::de::Error::custom(format!("observable = {v}: allowed {allowed}"));
        match &v {
            serde_json::Value::String(_) => ControlFile::deserialize(&v)
                .map(ObservableFile::Control)
                .map_err(|_| bad()),
            serde_json::Value::Object(_) => SpringObservableFile::deserialize(&v)
                .map(ObservableFile::Spring)
                .map_err(|e| {
                    serde::de::Error::custom(format!("observable = {v}: {e}; allowed {allowed}"))
                }),
            _ => Err(bad()),
        }
    }
}

/// A pull-off under fixed load or fixed grips.
#[derive(Debug, Clone, Copy, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ControlFile {
    /// The fixed-load pull-off force (N, tensile negative).
    FixedLoad,
    /// The fixed-grips rupture distance −δ†† (m, positive).
    FixedGrips,
}

/// The jump under a cantilever of stiffness k.
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SpringObservableFile {
    /// k (N/m).
    pub stiffness: f64,
    /// "jump_force" (N, tensile negative; the default), "snap_off_distance" (m, positive: how
    /// far the piezo travels from the zero-load contact to the jump) or "force_curve" (whole
    /// measured curves: rows of piezo_m and force_N, see src/scene/curve_fit.rs).
    #[serde(default)]
    pub quantity: Option<SpringQuantityFile>,
}

/// What of the jump is measured.
#[derive(Debug, Clone, Copy, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SpringQuantityFile {
    /// The force just before the jump (N).
    JumpForce,
    /// Z(A) − Z(jump) (m).
    SnapOffDistance,
    /// The whole measured force curve (rows of piezo_m and force_N, see the curve fit).
    ForceCurve,
}

/// Rows or a file.
#[derive(Debug, Clone, JsonSchema)]
#[serde(untagged)]
pub enum DataFile {
    /// A CSV file (relative to the scene file's folder).
    File(String),
    /// Rows such as {"relative_humidity": 0.3, "force": -9.1e-9, "sigma": 2e-10} (a force
    /// curve's `segment` is text: "approach" or "retract").
    Rows(Vec<BTreeMap<String, serde_json::Value>>),
}

// By hand, for a message that says what is allowed (an untagged enum's says only that nothing
// matched it, naming the Rust type).
impl<'de> Deserialize<'de> for DataFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = serde_json::Value::deserialize(d)?;
        let allowed = "a CSV file name (relative to the scene) or a list of rows such as \
                       {\"relative_humidity\": 0.3, \"force\": -9.1e-9, \"sigma\": 2e-10}";
        let shown = || super::cut(&v.to_string(), 60);
        match &v {
            serde_json::Value::String(name) => Ok(DataFile::File(name.clone())),
            serde_json::Value::Array(_) => {
                Vec::<BTreeMap<String, serde_json::Value>>::deserialize(&v)
                    .map(DataFile::Rows)
                    .map_err(|e| {
                        serde::de::Error::custom(format!(
                            "data = {}: {e}; allowed {allowed} (each value a number)",
                            shown()
                        ))
                    })
            }
            _ => Err(serde::de::Error::custom(format!(
                "data = {}: allowed {allowed}",
                shown()
            ))),
        }
    }
}

/// Start and bounds of a fitted parameter (its units: degrees, m, Pa, N/m, m³).
#[derive(Debug, Clone, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BoundsFile {
    /// Where the fit starts; by default the scene's own value (moved 1 % of the range inside if
    /// it sits on a bound).
    #[serde(default)]
    pub initial: Option<f64>,
    /// Lower bound (required).
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper bound (required).
    #[serde(default)]
    pub max: Option<f64>,
}

/// A validated fit study.
#[derive(Clone, Debug, PartialEq)]
pub struct FitStudy {
    /// What the data measure.
    pub observable: Observable,
    /// The variable that differs between measurements.
    pub sweep: Sweep,
    /// The measurements, in their order.
    pub data: Vec<DataPoint>,
    /// The adjusted parameters, in the fixed order of [`FitParameter::ALL`].
    pub parameters: Vec<(FitParameter, Bounds)>,
    /// Where the data came from: the CSV file as given, or "inline".
    pub source: String,
    /// Points along each fitted curve in plots.
    pub curve_points: usize,
    /// A fit of whole force curves: their data and what to fit (then `data` is empty).
    pub(crate) curves: Option<Box<super::curve_fit::CurveFitStudy>>,
}

const SWEEPS: [Sweep; 4] = [
    Sweep::RelativeHumidity,
    Sweep::YoungsModulus,
    Sweep::Radius,
    Sweep::ContactAngle,
];

fn sweep_named(name: &str) -> Option<Sweep> {
    SWEEPS.iter().copied().find(|s| s.name() == name)
}

/// A value of the sweep variable, checked against its range.
fn sweep_value(at: &str, sweep: Sweep, v: f64) -> Result<f64, SceneError> {
    match sweep {
        Sweep::RelativeHumidity if v > 0.0 && v < 1.0 => Ok(v),
        Sweep::RelativeHumidity => Err(invalid(at, num(v), "a relative humidity, 0 < RH < 1")),
        Sweep::YoungsModulus => limited(at, v, limits::YOUNGS_MODULUS, " Pa"),
        Sweep::Radius => limited(at, v, limits::RADIUS, " m"),
        _ => angle(at, v),
    }
}

/// `v` if it lies in `[lo, hi]` (the scene's input limits), else the error naming `at`.
fn limited(at: &str, v: f64, range: (f64, f64), unit: &str) -> Result<f64, SceneError> {
    limits::within(v, range, unit).map_err(|allowed| invalid(at, num(v), allowed))
}

/// A contact angle in degrees, 0 <= θ < 90.
fn angle(at: &str, v: f64) -> Result<f64, SceneError> {
    if (0.0..90.0).contains(&v) {
        Ok(v)
    } else {
        Err(invalid(at, num(v), "an angle in degrees, 0 <= θ < 90"))
    }
}

/// A start or bound of fitted parameter `p`, held to the input limits a scene's own value of
/// it has (README, "Validation and limits").
fn parameter_value(at: &str, p: FitParameter, v: f64) -> Result<f64, SceneError> {
    match p {
        FitParameter::ContactAngle => angle(at, v),
        FitParameter::Radius => limited(at, v, limits::RADIUS, " m"),
        FitParameter::YoungsModulus => limited(at, v, limits::YOUNGS_MODULUS, " Pa"),
        FitParameter::SurfaceTension => limited(at, v, limits::SURFACE_TENSION, " N/m"),
        FitParameter::MolecularVolume => limited(at, v, limits::MOLECULAR_VOLUME, " m^3"),
        FitParameter::FilmThickness => limited(at, v, limits::FILM, " m"),
    }
}

/// The measured value, checked against the observable's sign convention.
fn measured(at: &str, observable: Observable, v: f64) -> Result<f64, SceneError> {
    if observable.is_force() {
        if !(-MAX_FORCE..0.0).contains(&v) {
            return Err(invalid(
                at,
                num(v),
                format!(
                    "a force -{MAX_FORCE:e} <= F < 0 (N): pull-off forces are tensile, and \
                     tension is negative here (give −|F| if the data list magnitudes); no \
                     sphere within the input limits pulls harder"
                ),
            ));
        }
    } else if !(v.is_finite() && v > 0.0 && v <= MAX_DISTANCE) {
        return Err(invalid(
            at,
            num(v),
            format!("a distance 0 < d <= {MAX_DISTANCE:e} m"),
        ));
    }
    Ok(v)
}

/// The largest tension a sphere within the input limits can exert: 100 × 4πRγ at R = 1 m,
/// γ = 3 N/m is 3.8e3 N.
const MAX_FORCE: f64 = 1e4;
/// Distances beyond the largest radius allowed are not a sphere's.
const MAX_DISTANCE: f64 = 1.0;
/// No measurement is known to better than double precision: σ below this fraction of its value
/// would only make χ² overflow.
const MIN_RELATIVE_SIGMA: f64 = 1e-15;

fn sigma(at: &str, v: f64, value: f64) -> Result<f64, SceneError> {
    if v.is_finite() && v >= MIN_RELATIVE_SIGMA * value.abs() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(
            at,
            num(v),
            format!(
                "a finite standard deviation >= {:?} ({MIN_RELATIVE_SIGMA:e} x |value|) and > 0, \
                 in the units of the value",
                MIN_RELATIVE_SIGMA * value.abs()
            ),
        ))
    }
}

fn observable(path: &str, o: &ObservableFile) -> Result<Observable, SceneError> {
    Ok(match o {
        ObservableFile::Control(ControlFile::FixedLoad) => Observable::FixedLoad,
        ObservableFile::Control(ControlFile::FixedGrips) => Observable::FixedGrips,
        ObservableFile::Spring(s) => {
            let k = s.stiffness;
            let at = format!("{path}.stiffness");
            spring::check_stiffness(&at, k).map_err(|e| invalid(at, num(k), e.allowed))?;
            Observable::Spring {
                stiffness: k,
                quantity: match s.quantity {
                    None | Some(SpringQuantityFile::JumpForce) => SpringQuantity::JumpForce,
                    Some(SpringQuantityFile::SnapOffDistance) => SpringQuantity::SnapOffDistance,
                    Some(SpringQuantityFile::ForceCurve) => {
                        return Err(invalid(
                            format!("{path}.quantity"),
                            "\"force_curve\"",
                            "a force-curve fit's own data (rows of piezo_m and force_N)",
                        ))
                    }
                },
            }
        }
    })
}

/// One row's cells by column name, from JSON or CSV: checked and turned into a data point.
/// `at(column)` names the cell in messages.
fn row(
    cells: &[(&str, f64)],
    observable: Observable,
    sweep: &mut Option<Sweep>,
    weighted: &mut Option<bool>,
    at: &dyn Fn(&str) -> String,
    first: &dyn Fn() -> String,
) -> Result<DataPoint, SceneError> {
    let allowed = if observable.is_force() {
        "relative_humidity, youngs_modulus, radius or contact_angle_deg (one of them), force \
         (or value), and sigma on every row or none"
    } else {
        "relative_humidity, youngs_modulus, radius or contact_angle_deg (one of them), distance \
         (or value), and sigma on every row or none"
    };
    let value_name = if observable.is_force() {
        "force"
    } else {
        "distance"
    };
    let mut here: Option<(Sweep, f64)> = None;
    let (mut value, mut sd) = (None, None);
    let mut value_column = value_name;
    for &(name, v) in cells {
        match name {
            _ if name == "value" || name == value_name => {
                value_column = if name == "value" { "value" } else { value_name };
                if value.is_some() {
                    return Err(invalid(
                        at(name),
                        num(v),
                        format!("one measured value per row ({value_name} or value)"),
                    ));
                }
                value = Some(v)
            }
            "sigma" => sd = Some(v),
            _ => match sweep_named(name) {
                Some(s) if here.is_none() => here = Some((s, v)),
                Some(_) => {
                    return Err(invalid(
                        at(name),
                        num(v),
                        "one variable per data set (a second one is given)",
                    ))
                }
                None => {
                    return Err(invalid(
                        at(name),
                        num(v),
                        format!("a column among {allowed}"),
                    ))
                }
            },
        }
    }
    let Some((s, x)) = here else {
        return Err(invalid(
            at("(row)"),
            "no variable",
            format!("a row with {allowed}"),
        ));
    };
    match sweep {
        Some(prev) if *prev != s => {
            return Err(invalid(
                at(s.name()),
                num(x),
                format!(
                    "the same variable on every row ({} on the first)",
                    prev.name()
                ),
            ))
        }
        _ => *sweep = Some(s),
    }
    let Some(v) = value else {
        return Err(invalid(
            at("value"),
            "missing",
            "a measured value on every row",
        ));
    };
    match (*weighted, sd) {
        (Some(true), None) | (Some(false), Some(_)) => {
            return Err(invalid(
                at("sigma"),
                sd.map_or("missing".to_string(), num),
                format!("sigma on every row or on none ({})", first()),
            ))
        }
        _ => *weighted = Some(sd.is_some()),
    }
    Ok(DataPoint {
        sweep: s,
        at: sweep_value(&at(s.name()), s, x)?,
        value: measured(&at(value_column), observable, v)?,
        sigma: sd.map(|sd| sigma(&at("sigma"), sd, v)).transpose()?,
    })
}

/// A CSV table being read: its header's columns, and its rows one at a time as (line number,
/// fields), each with as many fields as the header, at most [`MAX_ROWS`] of them; an error
/// names the line. Blank lines and lines starting with `#` are skipped, and a byte-order mark
/// (spreadsheets write one) is not part of the header.
pub(crate) struct CsvRows<'t> {
    /// The columns named by the header line, without their quotes.
    pub columns: Vec<String>,
    lines: Box<dyn Iterator<Item = (usize, &'t str)> + 't>,
    file: &'t str,
    read: usize,
}

impl<'t> CsvRows<'t> {
    /// The table of `text` from `file`: its header checked, each column named once and
    /// `known(column)`, else an error saying `allowed`; `empty` is what an empty file is told.
    pub(crate) fn new(
        text: &'t str,
        file: &'t str,
        empty: &str,
        known: &dyn Fn(&str) -> bool,
        allowed: &str,
    ) -> Result<Self, SceneError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let Some((header_line, header)) = lines.next() else {
            return Err(invalid(file, "an empty file", empty));
        };
        let columns: Vec<String> = header
            .split(',')
            .map(|c| unquoted(c.trim()).to_string())
            .collect();
        for (j, c) in columns.iter().enumerate() {
            if columns[..j].contains(c) {
                return Err(invalid(
                    format!("{file} line {header_line}"),
                    format!("column {} named twice", j + 1),
                    "each column once",
                ));
            }
            if !known(c) {
                return Err(invalid(
                    format!("{file} line {header_line} (the header) column {}", j + 1),
                    quoted_cell(c, true),
                    allowed,
                ));
            }
        }
        Ok(Self {
            columns,
            lines: Box::new(lines),
            file,
            read: 0,
        })
    }
}

impl<'t> Iterator for CsvRows<'t> {
    type Item = Result<(usize, Vec<&'t str>), SceneError>;

    fn next(&mut self) -> Option<Self::Item> {
        let (line, text) = self.lines.next()?;
        let file = self.file;
        if self.read == MAX_ROWS {
            return Some(Err(invalid(
                file,
                format!("more than {MAX_ROWS} rows"),
                format!("at most {MAX_ROWS} rows"),
            )));
        }
        self.read += 1;
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != self.columns.len() {
            return Some(Err(invalid(
                format!("{file} line {line}"),
                format!("{} fields", fields.len()),
                format!(
                    "{} fields, as the header ({})",
                    self.columns.len(),
                    self.columns.join(",")
                ),
            )));
        }
        Some(Ok((line, fields)))
    }
}

/// Reads a CSV data file: a header line naming the columns, then one row per measurement.
pub(crate) fn read_csv(
    text: &str,
    file: &str,
    observable: Observable,
) -> Result<Vec<DataPoint>, SceneError> {
    let value_name = if observable.is_force() {
        "force"
    } else {
        "distance"
    };
    let known =
        |c: &str| c == "value" || c == value_name || c == "sigma" || sweep_named(c).is_some();
    let table = CsvRows::new(
        text,
        file,
        "a header line (e.g. relative_humidity,value,sigma) and one row per measurement",
        &known,
        &format!(
            "a column name among relative_humidity, youngs_modulus, radius, \
             contact_angle_deg, {value_name} (or value) and sigma"
        ),
    )?;
    let columns = table.columns.clone();
    let (mut sweep, mut weighted) = (None, None);
    let mut points = Vec::new();
    let mut first_row = None;
    for row_fields in table {
        let (line, fields) = row_fields?;
        let at = |c: &str| format!("{file} line {line} column {c}");
        let mut cells = Vec::with_capacity(fields.len());
        for (c, f) in columns.iter().zip(&fields) {
            // Quoted like the header may be ("0.5"): the quotes are not part of the number.
            let v: f64 = unquoted(f)
                .parse()
                .map_err(|_| invalid(at(c), quoted_cell(f, false), "a number"))?;
            cells.push((c.as_str(), v));
        }
        let first_line = *first_row.get_or_insert(line);
        let first = || format!("see line {first_line}");
        points.push(row(
            &cells,
            observable,
            &mut sweep,
            &mut weighted,
            &at,
            &first,
        )?);
    }
    Ok(points)
}

/// A JSON value as a message shows it: at most 40 characters.
pub(crate) fn shown_value(v: &serde_json::Value) -> String {
    super::cut(&v.to_string(), 40)
}

/// A CSV cell without the one pair of double quotes around it, if it has them.
pub(crate) fn unquoted(cell: &str) -> &str {
    cell.strip_prefix('"')
        .and_then(|c| c.strip_suffix('"'))
        .unwrap_or(cell)
}

/// A cell as an error message names it: a header cell shaped like a column name (a lower-case
/// identifier of at most 24 characters, as `humidity` for `relative_humidity`) in quotes, to show
/// the typo; anything else only by its length. A data cell is never quoted, nor is a file that
/// is not a CSV (a token, a password file, a binary): an error never echoes a file's contents.
pub(crate) fn quoted_cell(cell: &str, header: bool) -> String {
    let bare = unquoted(cell);
    let name_like = header
        && (1..=24).contains(&bare.len())
        && bare
            .chars()
            .all(|ch| ch.is_ascii_lowercase() || ch.is_ascii_digit() || ch == '_');
    if name_like {
        format!("{bare:?}")
    } else {
        format!(
            "a cell of {} characters that is no {}",
            cell.chars().count(),
            if header { "column name" } else { "number" }
        )
    }
}

/// The text of the data file `file`, read only if it is a regular file (not a FIFO, which would
/// block for ever, nor a device such as /dev/zero, which never ends) and of at most `max`
/// bytes; at most `max + 1` bytes are read whatever the file does meanwhile. The error is what
/// is allowed, with the reason.
pub(crate) fn read_data_file(file: &Path, max: u64) -> Result<String, String> {
    use std::io::Read;
    let regular = |m: &std::fs::Metadata, what: &str| {
        if m.is_file() {
            Ok(())
        } else {
            Err(format!("a regular CSV file ({what} is a {})", kind_of(m)))
        }
    };
    let meta = std::fs::metadata(file).map_err(|e| format!("a readable CSV file ({e})"))?;
    regular(&meta, "this")?;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    // Non-blocking open: were the file replaced by a FIFO since, open(2) would wait for a writer.
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::custom_flags(&mut options, libc::O_NONBLOCK);
    let handle = options
        .open(file)
        .map_err(|e| format!("a readable CSV file ({e})"))?;
    let meta = handle
        .metadata()
        .map_err(|e| format!("a readable CSV file ({e})"))?;
    regular(&meta, "the opened file")?;
    let mut bytes = Vec::new();
    handle
        .take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("a readable CSV file ({e})"))?;
    if bytes.len() as u64 > max {
        return Err(format!("a file of at most {max} bytes"));
    }
    String::from_utf8(bytes).map_err(|e| format!("a readable UTF-8 CSV file ({e})"))
}

/// What kind of file `m` describes, for a message.
fn kind_of(m: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = m.file_type();
        if t.is_fifo() {
            return "FIFO";
        }
        if t.is_char_device() {
            return "character device";
        }
        if t.is_block_device() {
            return "block device";
        }
        if t.is_socket() {
            return "socket";
        }
    }
    if m.is_dir() {
        "directory"
    } else {
        "special file"
    }
}

/// The fit study at JSON path `path` of a scene whose file lies in `dir` (the data file is read
/// from there), with the scene's `conditions` and `models`.
pub(crate) fn fit_study(
    f: &FitFile,
    path: &str,
    dir: Option<&Path>,
    conditions: &Conditions,
    models: &[ModelRef],
) -> Result<FitStudy, SceneError> {
    let observable = observable(&format!("{path}.observable"), &f.observable)?;
    let (data, source) = match &f.data {
        DataFile::File(name) => (file_rows(path, dir, name, observable)?, name.clone()),
        DataFile::Rows(rows) => (inline_rows(path, rows, observable)?, "inline".to_string()),
    };
    let sweep = data.first().map_or(Sweep::RelativeHumidity, |d| d.sweep);
    // The parameters, each with its start and bounds.
    let mut parameters = f
        .parameters
        .iter()
        .map(|(name, b)| fit_parameter(path, name, b, sweep, conditions, models))
        .collect::<Result<Vec<_>, _>>()?;
    parameters.sort_by_key(|(p, _)| *p);
    if parameters.is_empty() {
        return Err(invalid(
            format!("{path}.parameters"),
            "{}",
            "at least one parameter to fit",
        ));
    }
    if data.len() < parameters.len() {
        return Err(invalid(
            format!("{path}.data"),
            format!("{} rows", data.len()),
            format!(
                "at least as many rows as fitted parameters ({})",
                parameters.len()
            ),
        ));
    }
    let curve_points = match f.curve_points {
        None => 120,
        Some(n) if (2..=100_000).contains(&n) => n as usize,
        Some(n) => {
            return Err(invalid(
                format!("{path}.curve_points"),
                n,
                "2 <= curve_points <= 100000",
            ))
        }
    };
    Ok(FitStudy {
        observable,
        sweep,
        data,
        parameters,
        source,
        curve_points,
        curves: None,
    })
}

/// The data rows of the fit study at `path` from the CSV file `name` (relative to `dir`).
fn file_rows(
    path: &str,
    dir: Option<&Path>,
    name: &str,
    observable: Observable,
) -> Result<Vec<DataPoint>, SceneError> {
    let file: PathBuf = match dir {
        Some(d) => d.join(name),
        None => PathBuf::from(name),
    };
    let label = format!("{path}.data ({})", file.display());
    let text =
        read_data_file(&file, MAX_FILE_BYTES).map_err(|allowed| invalid(&label, name, allowed))?;
    read_csv(&text, &file.display().to_string(), observable)
}

/// The data rows of the fit study at `path` given inline in the scene, each checked.
fn inline_rows(
    path: &str,
    rows: &[BTreeMap<String, serde_json::Value>],
    observable: Observable,
) -> Result<Vec<DataPoint>, SceneError> {
    if rows.len() > MAX_ROWS {
        return Err(invalid(
            format!("{path}.data"),
            format!("a list of {}", rows.len()),
            format!("at most {MAX_ROWS} rows"),
        ));
    }
    let (mut sweep, mut weighted) = (None, None);
    let mut points = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        let at = |c: &str| format!("{path}.data[{i}].{c}");
        let cells = r
            .iter()
            .map(|(k, v)| match v.as_f64() {
                Some(x) => Ok((k.as_str(), x)),
                None => Err(invalid(at(k), shown_value(v), "a number")),
            })
            .collect::<Result<Vec<(&str, f64)>, SceneError>>()?;
        let first = || format!("see {path}.data[0]");
        points.push(row(
            &cells,
            observable,
            &mut sweep,
            &mut weighted,
            &at,
            &first,
        )?);
    }
    Ok(points)
}

/// The fitted parameter `name` of the fit study at `path`, with its start and bounds `b` (the
/// start by default the scene's own value), for data that vary `sweep`.
pub(crate) fn fit_parameter(
    path: &str,
    name: &str,
    b: &BoundsFile,
    sweep: Sweep,
    conditions: &Conditions,
    models: &[ModelRef],
) -> Result<(FitParameter, Bounds), SceneError> {
    let at = |field: &str| format!("{path}.parameters.{name}{field}");
    let Some(p) = FitParameter::from_name(name) else {
        return Err(invalid(
            at(""),
            name,
            "one of contact_angle_deg, radius, youngs_modulus, surface_tension, \
             molecular_volume, film_thickness",
        ));
    };
    if p.name() == sweep.name() {
        return Err(invalid(
            at(""),
            name,
            "a parameter other than the data's own variable",
        ));
    }
    let own = models
        .iter()
        .find_map(|m| p.get(conditions, m.as_ref()))
        .or_else(|| {
            // The film's thickness may start from 8.4 Å when no model sets it.
            (p == FitParameter::FilmThickness).then_some(8.4e-10)
        });
    // Every model of the scene is fitted: each must have the parameter.
    if p == FitParameter::FilmThickness {
        film_in_every_model(&at(""), name, models)?;
    }
    let initial = b.initial.or(own).unwrap_or(f64::NAN);
    // Required, checked here so that the message names the parameter (inside a study,
    // serde's own would name only the study).
    let required = |field: &str, v: Option<f64>| {
        v.ok_or_else(|| {
            invalid(
                at(field),
                "missing",
                "a bound (min and max are required for every fitted parameter)",
            )
        })
    };
    let (min, max) = (required(".min", b.min)?, required(".max", b.max)?);
    let check = |field: &str, v: f64| parameter_value(&at(field), p, v);
    let (initial, min, max) = (
        check(".initial", initial)?,
        check(".min", min)?,
        check(".max", max)?,
    );
    if !(min < max) {
        return Err(invalid(
            at(".max"),
            num(max),
            format!("a bound above min = {min:?}"),
        ));
    }
    // A start taken from the scene (not given) that sits on a bound or outside, such as θ = 0,
    // moves 1 % of the range inside; one strictly inside stays where the scene has it (1 % of a
    // range of decades, as 1e6 to 1e12 Pa, would move E = 1e9 Pa to 1e10).
    let initial = if b.initial.is_none() && !(min < initial && initial < max) {
        let inset = 0.01 * (max - min);
        initial.clamp(min + inset, max - inset)
    } else {
        initial
    };
    if !(min < initial && initial < max) {
        return Err(invalid(
            at(".initial"),
            initial,
            format!(
                "a start strictly inside the bounds ({}, {})",
                crate::models::fit::number(min),
                crate::models::fit::number(max)
            ),
        ));
    }
    Ok((p, Bounds { initial, min, max }))
}

/// The film thickness, fitted at `at` (named `name`), a parameter of every model of the scene.
fn film_in_every_model(at: &str, name: &str, models: &[ModelRef]) -> Result<(), SceneError> {
    let Some(i) = models
        .iter()
        .position(|m| m.option("film_thickness").is_none())
    else {
        return Ok(());
    };
    let which = if i == 0 {
        "model".to_string()
    } else {
        format!("compare[{}]", i - 1)
    };
    Err(invalid(
        at,
        name,
        format!(
            "a parameter of every model the scene fits ({which}, {}, has no molecular film: set \
             \"molecular_film\" on a meniscus model, or fit the models apart)",
            models[i].tag()
        ),
    ))
}
