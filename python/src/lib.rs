//! `pulloff._pulloff`: the native half of the `pulloff` Python package. The Python half
//! (`pulloff/__init__.py`) turns arguments into float64 arrays, broadcasts them with numpy and
//! shapes the results; everything here works on flat arrays, with the GIL released while the
//! models run (in chunks, with a signal check between them so that Ctrl-C stops a long call).
//!
//! Inputs are checked by the library's own scene validation ([`scene::check_conditions`],
//! [`scene::check_stiffness`], [`scene::parse_model`]), so a bad value gets the message the
//! `pulloff` command prints for the same scene. Runs use the same settings as the scene studies
//! (`pulloff` study: [`Settings::default`] recording events only), so the numbers are those of
//! results.json, bit for bit.

use std::ops::ControlFlow;

use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use pulloff::continuation::{Record, Settings};
use pulloff::models::path::recording;
use pulloff::models::{
    Conditions, Control, ModelError, ModelRef, PathRequest, Pulloffs, Run, SiState, SpringPulloff,
    Sweep, Which,
};
use pulloff::report::{OutputSet, SetWriter};
use pulloff::scene::file::{LiquidFile, SphereFile};
use pulloff::scene::{self, limits, SceneError};

create_exception!(
    pulloff,
    ContinuationError,
    PyRuntimeError,
    "A numerical failure of the continuation (or a model run): the message says which element, \
     where on the path and why."
);

/// Elements run between two checks for Ctrl-C (a few milliseconds of work).
const CHUNK: usize = 4096;

/// An input error's message as the `pulloff` command prints it, without "invalid scene: " (the
/// Python functions take no scene): the JSON path of the field, its value and what is allowed.
fn input_message(e: &SceneError) -> String {
    match e {
        SceneError::Invalid {
            path,
            value,
            allowed,
        } => format!("{path} = {value}: allowed {allowed}"),
        SceneError::Parse { path, message } => format!("{path}: {message}"),
        SceneError::Io { .. } => e.to_string(),
    }
}

/// " (element [i, j] of the broadcast inputs)", or nothing for 0-d inputs.
fn at(shape: &[usize], flat: usize) -> String {
    if shape.is_empty() {
        return String::new();
    }
    format!(" (element {} of the broadcast inputs)", index(shape, flat))
}

/// The multi-index "[i, j]" of the `flat`-th element (C order) of an array of `shape`.
fn index(shape: &[usize], flat: usize) -> String {
    let mut rest = flat;
    let mut parts = vec![0; shape.len()];
    for (d, &n) in shape.iter().enumerate().rev() {
        let n = n.max(1);
        parts[d] = rest % n;
        rest /= n;
    }
    let parts: Vec<String> = parts.iter().map(|p| p.to_string()).collect();
    format!("[{}]", parts.join(", "))
}

/// The model of a scene's model object given as JSON text.
fn model_of(json: &str) -> PyResult<ModelRef> {
    let value: serde_json::Value = serde_json::from_str(json)
        .map_err(|e| PyValueError::new_err(format!("model: not a JSON object: {e}")))?;
    scene::parse_model("model", &value).map_err(|e| PyValueError::new_err(input_message(&e)))
}

/// The inputs of one element, as a scene gives them (the liquid's `None` is the default water).
#[derive(Clone, Copy)]
struct Inputs {
    radius: f64,
    youngs_modulus: f64,
    poisson_ratio: f64,
    relative_humidity: f64,
    contact_angle_deg: f64,
    surface_tension: f64,
    molecular_volume: f64,
    temperature: f64,
}

impl Inputs {
    /// Checked as a scene of these values would be: the conditions and whether the liquid is
    /// water (surface tension and molecular volume both water's, as a scene that omits them).
    fn check(&self, model: &ModelRef) -> Result<(Conditions, bool), SceneError> {
        let water = pulloff::models::Liquid::water();
        let sphere = SphereFile {
            radius: self.radius,
            youngs_modulus: self.youngs_modulus,
            poisson_ratio: self.poisson_ratio,
        };
        let default = |v: f64, w: f64| (v.to_bits() != w.to_bits()).then_some(v);
        let liquid = LiquidFile {
            surface_tension: default(self.surface_tension, water.surface_tension),
            molecular_volume: default(self.molecular_volume, water.molecular_volume),
            contact_angle_deg: Some(self.contact_angle_deg),
        };
        scene::check_conditions(
            &sphere,
            &liquid,
            Some(self.temperature),
            self.relative_humidity,
            std::slice::from_ref(model),
        )
    }
}

/// A failure of one element: an input error (ValueError) or a numerical one.
enum Failure {
    Input(String),
    Numerical(String),
}

impl Failure {
    fn into_py(self) -> PyErr {
        match self {
            Failure::Input(m) => PyValueError::new_err(m),
            Failure::Numerical(m) => ContinuationError::new_err(m),
        }
    }
}

/// A model error as Python sees it: an input error or unsupported request is a ValueError, the
/// rest a numerical failure.
fn model_failure(e: &ModelError, what: String) -> Failure {
    match e {
        ModelError::Input(_) | ModelError::Unsupported(_) => Failure::Input(format!("{what}: {e}")),
        _ => Failure::Numerical(format!("{what}: {e}")),
    }
}

fn finite(s: &SiState) -> bool {
    [s.force, s.contact_radius, s.approach]
        .iter()
        .chain(s.meniscus_radius.iter())
        .all(|v| v.is_finite())
}

/// Columns of a state (force, contact radius, approach, meniscus radius), NaN where absent.
#[derive(Default)]
struct StateColumns {
    force: Vec<f64>,
    contact_radius: Vec<f64>,
    approach: Vec<f64>,
    meniscus_radius: Vec<f64>,
}

impl StateColumns {
    fn with_capacity(n: usize) -> Self {
        Self {
            force: Vec::with_capacity(n),
            contact_radius: Vec::with_capacity(n),
            approach: Vec::with_capacity(n),
            meniscus_radius: Vec::with_capacity(n),
        }
    }

    fn push(&mut self, s: Option<&SiState>) {
        let nan = f64::NAN;
        self.force.push(s.map_or(nan, |s| s.force));
        self.contact_radius
            .push(s.map_or(nan, |s| s.contact_radius));
        self.approach.push(s.map_or(nan, |s| s.approach));
        self.meniscus_radius
            .push(s.and_then(|s| s.meniscus_radius).unwrap_or(nan));
    }

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("force", PyArray1::from_vec(py, self.force))?;
        d.set_item(
            "contact_radius",
            PyArray1::from_vec(py, self.contact_radius),
        )?;
        d.set_item("approach", PyArray1::from_vec(py, self.approach))?;
        d.set_item(
            "meniscus_radius",
            PyArray1::from_vec(py, self.meniscus_radius),
        )?;
        Ok(d)
    }
}

/// Columns of the jump under a spring.
#[derive(Default)]
struct SpringColumns {
    jump: StateColumns,
    stiffness: Vec<f64>,
    piezo: Vec<f64>,
    landing: StateColumns,
    force_drop: Vec<f64>,
    jump_distance: Vec<f64>,
    energy_dissipated: Vec<f64>,
    min_force: Vec<f64>,
}

impl SpringColumns {
    fn push(&mut self, k: f64, s: Option<&SpringPulloff>) {
        let nan = f64::NAN;
        self.jump.push(s.and_then(|s| s.jump.as_ref()));
        self.stiffness.push(k);
        self.piezo.push(s.and_then(|s| s.piezo).unwrap_or(nan));
        self.landing.push(s.and_then(|s| s.landing.as_ref()));
        self.force_drop
            .push(s.and_then(|s| s.force_drop).unwrap_or(nan));
        self.jump_distance
            .push(s.and_then(|s| s.jump_distance).unwrap_or(nan));
        self.energy_dissipated
            .push(s.and_then(|s| s.energy_dissipated).unwrap_or(nan));
        self.min_force
            .push(s.and_then(|s| s.min_force).unwrap_or(nan));
    }

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = self.jump.into_dict(py)?;
        d.set_item("stiffness", PyArray1::from_vec(py, self.stiffness))?;
        d.set_item("piezo", PyArray1::from_vec(py, self.piezo))?;
        d.set_item("landing", self.landing.into_dict(py)?)?;
        d.set_item("force_drop", PyArray1::from_vec(py, self.force_drop))?;
        d.set_item("jump_distance", PyArray1::from_vec(py, self.jump_distance))?;
        d.set_item(
            "energy_dissipated",
            PyArray1::from_vec(py, self.energy_dissipated),
        )?;
        d.set_item("min_force", PyArray1::from_vec(py, self.min_force))?;
        Ok(d)
    }
}

/// The flat float64 inputs of one call, copied out of numpy while the GIL is held.
fn column(a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    Ok(a.as_array().to_vec())
}

/// Pull-offs of `model_json` at every element of the broadcast, flattened inputs (equal
/// lengths); `shape` is the broadcast shape (for the element indices in messages). Returns a
/// dict of flat arrays: `fixed_load`, `fixed_grips` (each force, contact_radius, approach,
/// meniscus_radius), `lambda`, `spring` when `stiffness` is given, and `warnings` (strings,
/// each led by its element's index).
#[pyfunction]
#[pyo3(signature = (model_json, shape, radius, youngs_modulus, poisson_ratio, relative_humidity, contact_angle_deg, surface_tension, molecular_volume, temperature, stiffness=None))]
#[allow(clippy::too_many_arguments)]
fn pulloff_many<'py>(
    py: Python<'py>,
    model_json: &str,
    shape: Vec<usize>,
    radius: PyReadonlyArray1<'py, f64>,
    youngs_modulus: PyReadonlyArray1<'py, f64>,
    poisson_ratio: PyReadonlyArray1<'py, f64>,
    relative_humidity: PyReadonlyArray1<'py, f64>,
    contact_angle_deg: PyReadonlyArray1<'py, f64>,
    surface_tension: PyReadonlyArray1<'py, f64>,
    molecular_volume: PyReadonlyArray1<'py, f64>,
    temperature: PyReadonlyArray1<'py, f64>,
    stiffness: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let model = model_of(model_json)?;
    let cols = [
        column(&radius)?,
        column(&youngs_modulus)?,
        column(&poisson_ratio)?,
        column(&relative_humidity)?,
        column(&contact_angle_deg)?,
        column(&surface_tension)?,
        column(&molecular_volume)?,
        column(&temperature)?,
    ];
    let springs = stiffness.as_ref().map(column).transpose()?;
    let n = cols[0].len();
    if cols.iter().any(|c| c.len() != n) || springs.as_ref().is_some_and(|k| k.len() != n) {
        return Err(PyValueError::new_err(
            "pulloff_many: the inputs must be broadcast to one length",
        ));
    }
    let inputs = |i: usize| Inputs {
        radius: cols[0][i],
        youngs_modulus: cols[1][i],
        poisson_ratio: cols[2][i],
        relative_humidity: cols[3][i],
        contact_angle_deg: cols[4][i],
        surface_tension: cols[5][i],
        molecular_volume: cols[6][i],
        temperature: cols[7][i],
    };
    // Every element checked before any runs, so that a bad value is reported at once (the
    // checks are repeated for each run below, which costs less than keeping their results).
    let message = |e: &SceneError, i: usize| format!("{}{}", input_message(e), at(&shape, i));
    py.detach(|| {
        for i in 0..n {
            inputs(i)
                .check(&model)
                .map_err(|e| Failure::Input(message(&e, i)))?;
            if let Some(k) = &springs {
                scene::check_stiffness("studies[0].stiffness", k[i])
                    .map_err(|e| Failure::Input(message(&e, i)))?;
            }
        }
        Ok(())
    })
    .map_err(Failure::into_py)?;
    let settings = recording(&Settings::default(), Record::EventsOnly);
    let mut fixed_load = StateColumns::with_capacity(n);
    let mut fixed_grips = StateColumns::with_capacity(n);
    let mut lambda = Vec::with_capacity(n);
    let mut spring = SpringColumns::default();
    let mut warnings = Warnings::default();
    let mut start = 0;
    while start < n {
        let end = (start + CHUNK).min(n);
        py.detach(|| -> Result<(), Failure> {
            for i in start..end {
                let (c, water) = &inputs(i)
                    .check(&model)
                    .map_err(|e| Failure::Input(message(&e, i)))?;
                let request = PathRequest {
                    settings: settings.clone(),
                    start_force: 0.0,
                    springs: springs.as_ref().map(|k| vec![k[i]]).unwrap_or_default(),
                    cycle: false,
                };
                let run: Run = model.pulloff(c, &request).map_err(|e| {
                    model_failure(
                        &e,
                        format!(
                            "pulloff / {} at RH = {:?}{}",
                            model.tag(),
                            c.relative_humidity,
                            at(&shape, i)
                        ),
                    )
                })?;
                let p: &Pulloffs<SiState> = &run.pulloffs;
                let all_finite = p.fixed_load.iter().chain(p.fixed_grips.iter()).all(finite);
                if !all_finite {
                    return Err(Failure::Numerical(format!(
                        "pulloff / {} at RH = {:?}{}: a computed value is not finite",
                        model.tag(),
                        c.relative_humidity,
                        at(&shape, i)
                    )));
                }
                fixed_load.push(p.fixed_load.as_ref());
                fixed_grips.push(p.fixed_grips.as_ref());
                lambda.push(run.derived.lambda);
                if let Some(k) = &springs {
                    spring.push(k[i], run.springs.first());
                }
                for w in limits::input_warnings(c, &run.derived, *water) {
                    warnings.add(w, i);
                }
                for w in run.warnings {
                    warnings.add(w, i);
                }
            }
            Ok(())
        })
        .map_err(Failure::into_py)?;
        py.check_signals()?;
        start = end;
    }
    let out = PyDict::new(py);
    out.set_item("fixed_load", fixed_load.into_dict(py)?)?;
    out.set_item("fixed_grips", fixed_grips.into_dict(py)?)?;
    if springs.is_some() {
        out.set_item("spring", spring.into_dict(py)?)?;
    }
    out.set_item("lambda", PyArray1::from_vec(py, lambda))?;
    let (texts, at) = warnings.finish(&shape);
    out.set_item("warnings", PyList::new(py, texts)?)?;
    let at: Vec<Bound<'py, PyArray1<usize>>> =
        at.into_iter().map(|a| PyArray1::from_vec(py, a)).collect();
    out.set_item("warnings_at", PyList::new(py, at)?)?;
    Ok(out)
}

/// The warnings of many elements, each text once with the elements that carry it (a million
/// elements with the same warning make one entry, not a million strings).
#[derive(Default)]
struct Warnings {
    texts: Vec<String>,
    at: Vec<Vec<usize>>,
    position: std::collections::HashMap<String, usize>,
}

impl Warnings {
    fn add(&mut self, text: String, element: usize) {
        match self.position.get(text.as_str()) {
            Some(&k) => {
                if self.at[k].last() != Some(&element) {
                    self.at[k].push(element);
                }
            }
            None => {
                self.position.insert(text.clone(), self.texts.len());
                self.texts.push(text);
                self.at.push(vec![element]);
            }
        }
    }

    /// Each text led by where it applies ("[3]: …", "[0], [1], [2] and 997 more (1000
    /// elements): …"; nothing for 0-d inputs), and the flat indices of those elements.
    fn finish(self, shape: &[usize]) -> (Vec<String>, Vec<Vec<usize>>) {
        let texts = self
            .texts
            .into_iter()
            .zip(self.at.iter())
            .map(|(text, at)| {
                if shape.is_empty() {
                    return text;
                }
                let first: Vec<String> = at.iter().take(3).map(|&i| index(shape, i)).collect();
                let more = at.len().saturating_sub(3);
                if more == 0 {
                    format!("{}: {text}", first.join(", "))
                } else {
                    format!(
                        "{} and {more} more ({} elements): {text}",
                        first.join(", "),
                        at.len()
                    )
                }
            })
            .collect();
        (texts, self.at)
    }
}

/// A state as a dict of floats (meniscus_radius None where the model has none).
fn state_dict<'py>(py: Python<'py>, s: &SiState) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("force", s.force)?;
    d.set_item("contact_radius", s.contact_radius)?;
    d.set_item("approach", s.approach)?;
    d.set_item("meniscus_radius", s.meniscus_radius)?;
    Ok(d)
}

fn derived_dict<'py>(
    py: Python<'py>,
    d: &pulloff::models::Derived,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("lambda", d.lambda)?;
    out.set_item("kelvin_radius", d.kelvin_radius)?;
    out.set_item("laplace_pressure", d.laplace_pressure)?;
    out.set_item("meniscus_height", d.meniscus_height)?;
    out.set_item("work_of_adhesion", d.work_of_adhesion)?;
    out.set_item("reduced_modulus", d.reduced_modulus)?;
    out.set_item("maugis_length", d.units.length)?;
    out.set_item("maugis_approach", d.units.approach)?;
    out.set_item("maugis_force", d.units.force)?;
    Ok(out)
}

/// The whole path of one model at one set of inputs (the settings of the scene's `path` study:
/// points spaced by the tangent's turning).
#[pyfunction]
#[pyo3(signature = (model_json, radius, youngs_modulus, poisson_ratio, relative_humidity, contact_angle_deg, surface_tension, molecular_volume, temperature, stiffness, start_force))]
#[allow(clippy::too_many_arguments)]
fn path_one<'py>(
    py: Python<'py>,
    model_json: &str,
    radius: f64,
    youngs_modulus: f64,
    poisson_ratio: f64,
    relative_humidity: f64,
    contact_angle_deg: f64,
    surface_tension: f64,
    molecular_volume: f64,
    temperature: f64,
    stiffness: Vec<f64>,
    start_force: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let model = model_of(model_json)?;
    let inputs = Inputs {
        radius,
        youngs_modulus,
        poisson_ratio,
        relative_humidity,
        contact_angle_deg,
        surface_tension,
        molecular_volume,
        temperature,
    };
    let value_error = |e: SceneError| PyValueError::new_err(input_message(&e));
    let (conditions, water) = inputs.check(&model).map_err(value_error)?;
    if stiffness.len() > pulloff::models::path::MAX_SPRINGS {
        return Err(PyValueError::new_err(format!(
            "studies[0].stiffness = a list of {}: allowed at most {} stiffnesses",
            stiffness.len(),
            pulloff::models::path::MAX_SPRINGS
        )));
    }
    for (i, &k) in stiffness.iter().enumerate() {
        scene::check_stiffness(&format!("studies[0].stiffness[{i}]"), k).map_err(value_error)?;
    }
    if !start_force.is_finite() {
        return Err(PyValueError::new_err(format!(
            "studies[0].start_force = {start_force:?}: allowed a finite number"
        )));
    }
    limits::force(&conditions, start_force).map_err(|allowed| {
        PyValueError::new_err(format!(
            "studies[0].start_force = {start_force:?}: allowed {allowed}"
        ))
    })?;
    if !model.traces_path() {
        return Err(PyValueError::new_err(format!(
            "model {}: has no path (a pull-off value only); use pulloff()",
            model.kind()
        )));
    }
    // The path study's settings, as a scene without a `continuation` object has them.
    let settings = scene::default_path_settings();
    let request = PathRequest {
        settings: recording(&settings, Record::Points),
        start_force,
        springs: stiffness.clone(),
        cycle: false,
    };
    let run = py
        .detach(|| model.path(&conditions, &request))
        .map_err(|e| {
            model_failure(
                &e,
                format!("path / {} at RH = {relative_humidity:?}", model.tag()),
            )
            .into_py()
        })?;
    let mut warnings = limits::input_warnings(&conditions, &run.derived, water);
    warnings.extend(run.warnings.iter().cloned());
    let mut states = StateColumns::with_capacity(run.points.len());
    let mut slope = Vec::with_capacity(run.points.len());
    let mut load = Vec::with_capacity(run.points.len());
    let mut grips = Vec::with_capacity(run.points.len());
    let mut springs_stable = vec![Vec::with_capacity(stiffness.len()); run.points.len()];
    let mut chart = Vec::with_capacity(run.points.len());
    for (p, row) in run.points.iter().zip(springs_stable.iter_mut()) {
        states.push(Some(&p.state));
        slope.push(p.slope.unwrap_or(f64::NAN));
        load.push(p.stable_under(Control::FixedLoad));
        grips.push(p.stable_under(Control::FixedGrips));
        for i in 0..stiffness.len() {
            row.push(p.stable_under(Control::Spring(i)));
        }
        chart.push(p.chart);
    }
    let out = states.into_dict(py)?;
    out.set_item("chart", PyList::new(py, chart)?)?;
    out.set_item("contact_stiffness", PyArray1::from_vec(py, slope))?;
    out.set_item("stable_fixed_load", PyArray1::from_vec(py, load))?;
    out.set_item("stable_fixed_grips", PyArray1::from_vec(py, grips))?;
    let stable_spring = if run.points.is_empty() {
        PyArray2::<bool>::zeros(py, [0, stiffness.len()], false)
    } else {
        PyArray2::from_vec2(py, &springs_stable)
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?
    };
    out.set_item("stable_spring", stable_spring)?;
    out.set_item("stiffness", PyArray1::from_vec(py, stiffness.clone()))?;
    let landmarks = PyDict::new(py);
    for l in &run.landmarks {
        let d = state_dict(py, &l.state)?;
        d.set_item("description", l.description)?;
        d.set_item("fixed_load", l.roles.includes(Which::FixedLoad))?;
        d.set_item("fixed_grips", l.roles.includes(Which::FixedGrips))?;
        landmarks.set_item(l.label, d)?;
    }
    out.set_item("landmarks", landmarks)?;
    let pulloffs = PyDict::new(py);
    for (name, s) in [
        ("fixed_load", run.pulloffs.fixed_load),
        ("fixed_grips", run.pulloffs.fixed_grips),
    ] {
        match s {
            Some(s) => pulloffs.set_item(name, state_dict(py, &s)?)?,
            None => pulloffs.set_item(name, py.None())?,
        }
    }
    out.set_item("pulloff", pulloffs)?;
    let springs = PyList::empty(py);
    for (&k, s) in stiffness.iter().zip(run.springs.iter()) {
        let d = PyDict::new(py);
        d.set_item("stiffness", k)?;
        d.set_item("jump", s.jump.map(|j| state_dict(py, &j)).transpose()?)?;
        d.set_item("piezo", s.piezo)?;
        d.set_item("at", s.at.map(|a| a.to_string()))?;
        d.set_item(
            "landing",
            s.landing.map(|j| state_dict(py, &j)).transpose()?,
        )?;
        d.set_item("landing_on", s.landing_on.map(|l| l.name()))?;
        d.set_item("force_drop", s.force_drop)?;
        d.set_item("jump_distance", s.jump_distance)?;
        d.set_item("energy_dissipated", s.energy_dissipated)?;
        d.set_item("min_force", s.min_force)?;
        d.set_item("converged", s.converged)?;
        springs.append(d)?;
    }
    out.set_item("spring", springs)?;
    out.set_item("derived", derived_dict(py, &run.derived)?)?;
    out.set_item("warnings", PyList::new(py, warnings)?)?;
    Ok(out)
}

/// A force curve's points as columns: Z, the state (NaN where a model has no meniscus), the
/// branch of each point.
fn curve_dict<'py>(
    py: Python<'py>,
    points: &[pulloff::models::SiCurvePoint],
) -> PyResult<Bound<'py, PyDict>> {
    let mut states = StateColumns::with_capacity(points.len());
    for p in points {
        states.push(Some(&p.state));
    }
    let d = states.into_dict(py)?;
    d.set_item(
        "piezo",
        PyArray1::from_vec(py, points.iter().map(|p| p.piezo).collect()),
    )?;
    d.set_item("branch", PyList::new(py, points.iter().map(|p| p.branch))?)?;
    Ok(d)
}

/// A force curve's jump as results.json has it, or None.
fn cycle_jump_dict<'py>(
    py: Python<'py>,
    jump: Option<&pulloff::models::SiCycleJump>,
) -> PyResult<Bound<'py, PyAny>> {
    let Some(j) = jump else {
        return Ok(py.None().into_bound(py));
    };
    let d = state_dict(py, &j.state)?;
    d.set_item("piezo", j.piezo)?;
    d.set_item("at", j.at.to_string())?;
    let landing = state_dict(py, &j.landing)?;
    landing.set_item("on", j.landing_on.name())?;
    d.set_item("landing", landing)?;
    d.set_item("energy_dissipated", j.energy_dissipated)?;
    Ok(d.into_any())
}

/// The force-curve cycle under each spring at one set of inputs (the scene's `force_curve`
/// study).
#[pyfunction]
#[pyo3(signature = (model_json, radius, youngs_modulus, poisson_ratio, relative_humidity, contact_angle_deg, surface_tension, molecular_volume, temperature, stiffness, trigger_force))]
#[allow(clippy::too_many_arguments)]
fn force_curve_one<'py>(
    py: Python<'py>,
    model_json: &str,
    radius: f64,
    youngs_modulus: f64,
    poisson_ratio: f64,
    relative_humidity: f64,
    contact_angle_deg: f64,
    surface_tension: f64,
    molecular_volume: f64,
    temperature: f64,
    stiffness: Vec<f64>,
    trigger_force: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let model = model_of(model_json)?;
    let inputs = Inputs {
        radius,
        youngs_modulus,
        poisson_ratio,
        relative_humidity,
        contact_angle_deg,
        surface_tension,
        molecular_volume,
        temperature,
    };
    let value_error = |e: SceneError| PyValueError::new_err(input_message(&e));
    let (conditions, water) = inputs.check(&model).map_err(value_error)?;
    if stiffness.is_empty() || stiffness.len() > pulloff::models::path::MAX_SPRINGS {
        return Err(PyValueError::new_err(format!(
            "studies[0].stiffness = a list of {}: allowed 1 to {} stiffnesses",
            stiffness.len(),
            pulloff::models::path::MAX_SPRINGS
        )));
    }
    for (i, &k) in stiffness.iter().enumerate() {
        scene::check_stiffness(&format!("studies[0].stiffness[{i}]"), k).map_err(value_error)?;
    }
    if let Some(f) = trigger_force {
        scene::check_trigger_force("studies[0].trigger_force", &conditions, f)
            .map_err(value_error)?;
    }
    if !model.traces_path() {
        return Err(PyValueError::new_err(format!(
            "model {}: has no path (a pull-off value only), so no force curve",
            model.kind()
        )));
    }
    // The force_curve study's settings, as a scene without a `continuation` object has them.
    let settings = scene::default_path_settings();
    let run = py
        .detach(|| model.force_curve(&conditions, &stiffness, trigger_force, &settings))
        .map_err(|e| {
            model_failure(
                &e,
                format!(
                    "force_curve / {} at RH = {relative_humidity:?}",
                    model.tag()
                ),
            )
            .into_py()
        })?;
    let mut warnings = limits::input_warnings(&conditions, &run.derived, water);
    warnings.extend(run.warnings.iter().cloned());
    let curves = PyList::empty(py);
    for f in &run.force_curves {
        let d = PyDict::new(py);
        d.set_item("stiffness", f.stiffness)?;
        d.set_item("trigger_force", f.trigger_force)?;
        d.set_item(
            "approach_jump",
            cycle_jump_dict(py, f.approach_jump.as_ref())?,
        )?;
        d.set_item(
            "retract_jump",
            cycle_jump_dict(py, f.retract_jump.as_ref())?,
        )?;
        d.set_item("adhesion_force", f.adhesion_force)?;
        d.set_item("hysteresis_energy", f.hysteresis_energy)?;
        d.set_item("approach", curve_dict(py, &f.approach)?)?;
        d.set_item("retract", curve_dict(py, &f.retract)?)?;
        curves.append(d)?;
    }
    let out = PyDict::new(py);
    out.set_item("force_curve", curves)?;
    out.set_item("derived", derived_dict(py, &run.derived)?)?;
    out.set_item("warnings", PyList::new(py, warnings)?)?;
    Ok(out)
}

/// The sweep called `name` in scenes.
fn sweep_of(name: &str) -> PyResult<Sweep> {
    Ok(match name {
        "relative_humidity" => Sweep::RelativeHumidity,
        "youngs_modulus" => Sweep::YoungsModulus,
        "radius" => Sweep::Radius,
        "contact_angle_deg" => Sweep::ContactAngle,
        "stiffness" => Sweep::Stiffness,
        other => {
            return Err(PyValueError::new_err(format!(
                "studies[0].parameter = {other:?}: allowed \"relative_humidity\", \
                 \"youngs_modulus\", \"radius\", \"contact_angle_deg\" or \"stiffness\""
            )))
        }
    })
}

/// Pull-offs against one parameter by fold continuation (the scene's `pulloff_locus` study) at
/// the requested `values`, the other inputs from the scalars given.
#[pyfunction]
#[pyo3(signature = (model_json, parameter, values, radius, youngs_modulus, poisson_ratio, relative_humidity, contact_angle_deg, surface_tension, molecular_volume, temperature))]
#[allow(clippy::too_many_arguments)]
fn locus_one<'py>(
    py: Python<'py>,
    model_json: &str,
    parameter: &str,
    values: PyReadonlyArray1<'py, f64>,
    radius: f64,
    youngs_modulus: f64,
    poisson_ratio: f64,
    relative_humidity: f64,
    contact_angle_deg: f64,
    surface_tension: f64,
    molecular_volume: f64,
    temperature: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let model = model_of(model_json)?;
    let sweep = sweep_of(parameter)?;
    let values = column(&values)?;
    if values.is_empty() {
        return Err(PyValueError::new_err(
            "values = []: allowed a non-empty array of values",
        ));
    }
    if values.len() > limits::MAX_VALUES {
        return Err(PyValueError::new_err(format!(
            "values = a list of {}: allowed at most {} entries",
            values.len(),
            limits::MAX_VALUES
        )));
    }
    let base = Inputs {
        radius,
        youngs_modulus,
        poisson_ratio,
        relative_humidity,
        contact_angle_deg,
        surface_tension,
        molecular_volume,
        temperature,
    };
    let value_error = |e: SceneError, i: usize| {
        PyValueError::new_err(format!("{} (values[{i}])", input_message(&e)))
    };
    let (conditions, water) = base
        .check(&model)
        .map_err(|e| PyValueError::new_err(input_message(&e)))?;
    let mut seen = std::collections::HashSet::with_capacity(values.len());
    for (i, &v) in values.iter().enumerate() {
        let mut one = base;
        match sweep {
            Sweep::RelativeHumidity => one.relative_humidity = v,
            Sweep::YoungsModulus => one.youngs_modulus = v,
            Sweep::Radius => one.radius = v,
            Sweep::ContactAngle => one.contact_angle_deg = v,
            Sweep::Stiffness => {
                scene::check_stiffness(&format!("values[{i}]"), v)
                    .map_err(|e| PyValueError::new_err(input_message(&e)))?;
            }
        }
        one.check(&model).map_err(|e| value_error(e, i))?;
        if !seen.insert(v.to_bits()) {
            return Err(PyValueError::new_err(format!(
                "values[{i}] = {v:?}: allowed each value listed once"
            )));
        }
    }
    let settings = Settings::default();
    let locus = py
        .detach(|| model.locus(&conditions, sweep, &values, &settings))
        .map_err(|e| {
            model_failure(
                &e,
                format!("pulloff_locus / {} over {}", model.tag(), sweep.name()),
            )
            .into_py()
        })?;
    let points = locus.points();
    let n = points.len();
    let mut value = Vec::with_capacity(n);
    let mut requested = Vec::with_capacity(n);
    let mut load = StateColumns::with_capacity(n);
    let mut grips = StateColumns::with_capacity(n);
    let mut lambda = Vec::with_capacity(n);
    let mut spring = SpringColumns::default();
    for &(e, is_requested) in &points {
        value.push(e.value);
        requested.push(is_requested);
        load.push(e.pulloffs.fixed_load.as_ref());
        grips.push(e.pulloffs.fixed_grips.as_ref());
        lambda.push(e.derived.lambda);
        if sweep == Sweep::Stiffness {
            spring.push(e.value, e.spring.as_ref());
        }
    }
    let mut warnings = Vec::new();
    // The input warnings of the requested values, as results.json gives them for a locus: how
    // many carry each kind, and the first's.
    let mut first: Vec<(&'static str, String, usize)> = Vec::new();
    for (e, _) in points.iter().filter(|(_, r)| *r) {
        let c = sweep.conditions(&conditions, e.value);
        for (kind, w) in limits::keyed_input_warnings(&c, &e.derived, water) {
            match first.iter_mut().find(|f| f.0 == kind) {
                Some(slot) => slot.2 += 1,
                None => first.push((kind, format!("{} = {:?}: {w}", sweep.name(), e.value), 1)),
            }
        }
    }
    let requested_count = requested.iter().filter(|r| **r).count();
    for (_, w, count) in first {
        warnings.push(format!(
            "{count} of {requested_count} values; at the first, {w}"
        ));
    }
    warnings.extend(locus.warnings.iter().cloned());
    let out = PyDict::new(py);
    out.set_item("parameter", sweep.name())?;
    out.set_item("values", PyArray1::from_vec(py, value))?;
    out.set_item("requested", PyArray1::from_vec(py, requested))?;
    out.set_item("fixed_load", load.into_dict(py)?)?;
    out.set_item("fixed_grips", grips.into_dict(py)?)?;
    if sweep == Sweep::Stiffness {
        out.set_item("spring", spring.into_dict(py)?)?;
    }
    out.set_item("lambda", PyArray1::from_vec(py, lambda))?;
    let events = PyList::empty(py);
    for e in &locus.events {
        let d = state_dict(py, &e.state)?;
        d.set_item("name", e.name)?;
        d.set_item("pulloff", e.pulloff.to_string())?;
        d.set_item("value", e.value)?;
        d.set_item("lambda", e.lambda)?;
        events.append(d)?;
    }
    out.set_item("events", events)?;
    out.set_item("continued", locus.continued)?;
    out.set_item("warnings", PyList::new(py, warnings)?)?;
    Ok(out)
}

/// What went wrong running a scene.
enum RunFailure {
    Scene(String),
    Output(String),
    Interrupted(PyErr),
}

/// Runs the scene JSON `text` (relative data files in the current folder) and returns its results.json
/// text. With `out`, the whole output set (results.json, CSVs, SVGs) replaces the folder `out`
/// as the `pulloff run` command writes it; without, the set is staged in the system's
/// temporary folder, read, and removed.
///
/// With `file` instead of `text`, the scene file is read as `pulloff run` reads it (its size
/// limit; relative data files beside it).
#[pyfunction]
#[pyo3(signature = (text=None, file=None, out=None))]
fn run_scene(
    py: Python<'_>,
    text: Option<&str>,
    file: Option<std::path::PathBuf>,
    out: Option<std::path::PathBuf>,
) -> PyResult<String> {
    let parsed = match (text, &file) {
        (Some(t), None) => scene::parse_in(t, None),
        (None, Some(f)) => scene::load(f),
        _ => {
            return Err(PyValueError::new_err(
                "run_scene: give the scene's text or its file, not both",
            ))
        }
    };
    let scene = parsed.map_err(|e| match e {
        SceneError::Io { .. } => pyo3::exceptions::PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    })?;
    let result = py.detach(|| -> Result<String, RunFailure> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let output = |e: &dyn std::fmt::Display| RunFailure::Output(e.to_string());
        let target = match &out {
            Some(o) => o.clone(),
            None => std::env::temp_dir().join(format!(
                "pulloff-python-{}-{}",
                std::process::id(),
                COUNTER.fetch_add(1, Ordering::Relaxed)
            )),
        };
        let staging = OutputSet::begin(&target).map_err(|e| match e.is_refusal() {
            true => RunFailure::Scene(format!("out: {e}")),
            false => output(&e),
        })?;
        let mut writer = SetWriter::new(&staging, &scene).map_err(|e| output(&e))?;
        let mut failed = None;
        let mut interrupted = None;
        let mut count = 0usize;
        let _ = scene::run_each(&scene, &mut |record| {
            if let Err(e) = writer.accept(record) {
                failed = Some(e);
                return ControlFlow::Break(());
            }
            count += 1;
            if count.is_multiple_of(256) {
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    interrupted = Some(e);
                    return ControlFlow::Break(());
                }
            }
            ControlFlow::Continue(())
        });
        if let Some(e) = interrupted {
            return Err(RunFailure::Interrupted(e));
        }
        if let Some(e) = failed {
            return Err(output(&e));
        }
        writer.finish().map_err(|e| output(&e))?;
        let read = |dir: &std::path::Path| {
            std::fs::read_to_string(dir.join("results.json")).map_err(|e| output(&e))
        };
        match out {
            Some(_) => {
                let set = staging.commit().map_err(|e| output(&e))?;
                read(&set.dir)
            }
            // Dropped uncommitted, the staging folder is removed.
            None => read(staging.dir()),
        }
    });
    result.map_err(|e| match e {
        RunFailure::Scene(m) => PyValueError::new_err(m),
        RunFailure::Output(m) => {
            pyo3::exceptions::PyOSError::new_err(format!("writing outputs: {m}"))
        }
        RunFailure::Interrupted(e) => e,
    })
}

/// The model families pulloff knows: (kind, summary).
#[pyfunction]
fn models() -> Vec<(&'static str, &'static str)> {
    pulloff::models::FAMILIES
        .iter()
        .map(|f| (f.kind, f.summary))
        .collect()
}

/// The native module.
#[pymodule]
fn _pulloff(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ContinuationError", m.py().get_type::<ContinuationError>())?;
    m.add_function(wrap_pyfunction!(pulloff_many, m)?)?;
    m.add_function(wrap_pyfunction!(path_one, m)?)?;
    m.add_function(wrap_pyfunction!(force_curve_one, m)?)?;
    m.add_function(wrap_pyfunction!(locus_one, m)?)?;
    m.add_function(wrap_pyfunction!(run_scene, m)?)?;
    m.add_function(wrap_pyfunction!(models, m)?)?;
    Ok(())
}
