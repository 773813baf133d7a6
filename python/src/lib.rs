//! `pulloff._pulloff`: the native half of the `pulloff` Python package. The Python half
//! (`pulloff/__init__.py`) turns arguments into float64 arrays, finds their broadcast shape
//! with numpy and shapes the results; here each input is read through its broadcast (a scalar
//! stays one number) into flat outputs, with the GIL released while the models run (checking
//! for Ctrl-C every few milliseconds, inside long fits and loci too).
//!
//! Inputs are checked by the library's own scene validation ([`scene::check_conditions`],
//! [`scene::check_stiffness`], [`scene::parse_model`]), so a bad value gets the message the
//! `pulloff` command prints for the same scene. Runs use the same settings as the scene studies
//! (`pulloff` study: [`Settings::default`] recording events only), so the numbers are those of
//! results.json, bit for bit.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rayon::prelude::*;

use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArrayDyn};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use pulloff::continuation::{Record, Settings};
use pulloff::models::path::recording;
use pulloff::models::{
    Conditions, Control, Derived, ModelError, ModelRef, PathRequest, Pulloffs, Run, SiState,
    SpringPulloff, Sweep, Warning, WarningKind, Which,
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

/// The longest a call runs without the GIL between two checks for Ctrl-C.
const SIGNAL_PERIOD: std::time::Duration = std::time::Duration::from_millis(20);

/// Ctrl-C inside one long library call (a fit, a locus) run without the GIL: the library's loops
/// poll [`Signals::stop`] (through [`pulloff::models::while_checking`]) once per data row or
/// value, and every [`SIGNAL_PERIOD`] at most it takes the GIL and runs Python's signal
/// handlers. The first error they raise (KeyboardInterrupt) is kept, and from then on every
/// poll says stop.
struct Signals {
    stopped: AtomicBool,
    next: Mutex<Instant>,
    caught: Mutex<Option<PyErr>>,
}

impl Signals {
    fn new() -> Arc<Self> {
        Arc::new(Self {
            stopped: AtomicBool::new(false),
            next: Mutex::new(Instant::now() + SIGNAL_PERIOD),
            caught: Mutex::new(None),
        })
    }

    /// Whether to stop: a signal handler raised (now or before).
    fn stop(&self) -> bool {
        if self.stopped.load(Ordering::Relaxed) {
            return true;
        }
        let now = Instant::now();
        {
            let mut next = self.next.lock().unwrap_or_else(|e| e.into_inner());
            if now < *next {
                return false;
            }
            *next = now + SIGNAL_PERIOD;
        }
        match Python::attach(|py| py.check_signals()) {
            Ok(()) => false,
            Err(e) => {
                *self.caught.lock().unwrap_or_else(|e| e.into_inner()) = Some(e);
                self.stopped.store(true, Ordering::Relaxed);
                true
            }
        }
    }

    /// The error a signal handler raised, if any.
    fn caught(&self) -> Option<PyErr> {
        self.caught.lock().unwrap_or_else(|e| e.into_inner()).take()
    }
}

/// `f` run without the GIL, with the library's loops stopping on Ctrl-C: its result, or the
/// error a signal handler raised meanwhile (whatever `f` returned then).
fn detach_interruptible<R: Send>(
    py: Python<'_>,
    signals: &Arc<Signals>,
    f: impl FnOnce() -> R + Send,
) -> PyResult<R> {
    let poll = signals.clone();
    let out = py.detach(move || pulloff::models::while_checking(move || poll.stop(), f));
    match signals.caught() {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// An input error's message as the `pulloff` command prints it, without "invalid scene: " (the
/// Python functions take no scene): the JSON path of the field, its value and what is allowed.
fn input_message(e: &SceneError) -> String {
    match e {
        SceneError::Invalid(e) => format!("{} = {}: allowed {}", e.field, e.value, e.allowed),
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
    /// The bits of every input but the humidity.
    fn key(&self) -> [u64; 7] {
        [
            self.radius,
            self.youngs_modulus,
            self.poisson_ratio,
            self.contact_angle_deg,
            self.surface_tension,
            self.molecular_volume,
            self.temperature,
        ]
        .map(f64::to_bits)
    }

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
    fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        Self {
            jump: StateColumns::with_capacity(n),
            stiffness: v(),
            piezo: v(),
            landing: StateColumns::with_capacity(n),
            force_drop: v(),
            jump_distance: v(),
            energy_dissipated: v(),
            min_force: v(),
        }
    }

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

/// One input of an array call as numpy broadcasts it, without its broadcast copy: a scalar
/// stays one number, an array of the broadcast shape is read in order, any other shape through
/// its broadcast strides. Its values are copied out of numpy while the GIL is held (another
/// thread may write to the array while this one computes without the GIL).
enum Column {
    Scalar(f64),
    Full(Vec<f64>),
    Broadcast {
        values: Vec<f64>,
        strides: Vec<usize>,
    },
}

impl Column {
    /// `a` as an input of broadcast shape `shape` (the caller broadcast the shapes), or an error
    /// naming `name` when its shape does not broadcast to it.
    fn new(name: &str, a: &PyReadonlyArrayDyn<'_, f64>, shape: &[usize]) -> PyResult<Self> {
        let view = a.as_array();
        let dims = view.shape();
        let fits = dims.len() <= shape.len()
            && dims
                .iter()
                .rev()
                .zip(shape.iter().rev())
                .all(|(&d, &s)| d == s || d == 1);
        if !fits {
            return Err(PyValueError::new_err(format!(
                "pulloff_many: {name} of shape {dims:?} does not broadcast to {shape:?}"
            )));
        }
        if view.len() == 1 {
            return Ok(Column::Scalar(
                view.iter().copied().next().unwrap_or(f64::NAN),
            ));
        }
        let values: Vec<f64> = view.iter().copied().collect();
        if dims == shape {
            return Ok(Column::Full(values));
        }
        // C-order strides of `a` in elements, 0 along the axes it is broadcast over.
        let lead = shape.len() - dims.len();
        let mut strides = vec![0; shape.len()];
        let mut step = 1;
        for d in (0..dims.len()).rev() {
            if dims[d] != 1 {
                strides[lead + d] = step;
            }
            step *= dims[d];
        }
        Ok(Column::Broadcast { values, strides })
    }

    /// The value at the `i`-th element (C order) of the broadcast `shape`.
    fn at(&self, shape: &[usize], i: usize) -> f64 {
        match self {
            Column::Scalar(v) => *v,
            Column::Full(values) => values[i],
            Column::Broadcast { values, strides } => {
                let (mut rest, mut offset) = (i, 0);
                for (&n, &stride) in shape.iter().zip(strides).rev() {
                    offset += (rest % n) * stride;
                    rest /= n;
                }
                values[offset]
            }
        }
    }
}

/// How many elements each thread of rayon's pool takes per chunk of [`pulloff_many`]: a chunk
/// waits for its slowest piece and Ctrl-C is looked for between chunks.
const ELEMENTS_PER_THREAD: usize = 256;

/// How many consecutive elements a task of [`pulloff_many`] takes: each checks its first
/// element's sphere, liquid and temperature whole and the rest's humidity alone where those
/// stay the same.
const ELEMENTS_PER_PIECE: usize = 64;

/// How many warnings an element has room for before its list grows.
const WARNINGS_PER_ELEMENT: usize = 4;

/// An element's inputs checked: its conditions, whether the liquid is water, its derived
/// quantities, and the bits of every input but the humidity (the next element of the same
/// sphere, liquid and temperature checks its humidity alone).
struct Checked {
    key: [u64; 7],
    conditions: Conditions,
    water: bool,
    derived: Derived,
}

/// An element's outputs.
struct Element {
    pulloffs: Pulloffs<SiState>,
    lambda: f64,
    spring: Option<Box<SpringPulloff>>,
}

/// The outputs of a piece of consecutive elements: each element's (an input failure, or its
/// run's result), and the piece's warnings grouped by kind (on the piece's thread).
struct Piece {
    elements: Vec<Result<Result<Element, Failure>, Failure>>,
    warnings: Warnings,
}

/// Pull-offs of `model_json` at every element of the inputs broadcast to `shape` (each input
/// of its own shape, broadcast here without a copy: a scalar stays one number). Returns a dict
/// of flat arrays: `fixed_load`, `fixed_grips` (each force, contact_radius, approach,
/// meniscus_radius), `lambda`, `spring` when `stiffness` is given, `warnings` (strings, one per
/// kind, each led by its elements' indices) and `warnings_at` (their flat indices).
#[pyfunction]
#[pyo3(signature = (model_json, shape, radius, youngs_modulus, poisson_ratio, relative_humidity, contact_angle_deg, surface_tension, molecular_volume, temperature, stiffness=None))]
#[allow(clippy::too_many_arguments)]
fn pulloff_many<'py>(
    py: Python<'py>,
    model_json: &str,
    shape: Vec<usize>,
    radius: PyReadonlyArrayDyn<'py, f64>,
    youngs_modulus: PyReadonlyArrayDyn<'py, f64>,
    poisson_ratio: PyReadonlyArrayDyn<'py, f64>,
    relative_humidity: PyReadonlyArrayDyn<'py, f64>,
    contact_angle_deg: PyReadonlyArrayDyn<'py, f64>,
    surface_tension: PyReadonlyArrayDyn<'py, f64>,
    molecular_volume: PyReadonlyArrayDyn<'py, f64>,
    temperature: PyReadonlyArrayDyn<'py, f64>,
    stiffness: Option<PyReadonlyArrayDyn<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let model = model_of(model_json)?;
    let cols = [
        Column::new("radius", &radius, &shape)?,
        Column::new("youngs_modulus", &youngs_modulus, &shape)?,
        Column::new("poisson_ratio", &poisson_ratio, &shape)?,
        Column::new("relative_humidity", &relative_humidity, &shape)?,
        Column::new("contact_angle_deg", &contact_angle_deg, &shape)?,
        Column::new("surface_tension", &surface_tension, &shape)?,
        Column::new("molecular_volume", &molecular_volume, &shape)?,
        Column::new("temperature", &temperature, &shape)?,
    ];
    let springs = stiffness
        .as_ref()
        .map(|k| Column::new("stiffness", k, &shape))
        .transpose()?;
    let n: usize = shape.iter().product();
    let inputs = |i: usize| Inputs {
        radius: cols[0].at(&shape, i),
        youngs_modulus: cols[1].at(&shape, i),
        poisson_ratio: cols[2].at(&shape, i),
        relative_humidity: cols[3].at(&shape, i),
        contact_angle_deg: cols[4].at(&shape, i),
        surface_tension: cols[5].at(&shape, i),
        molecular_volume: cols[6].at(&shape, i),
        temperature: cols[7].at(&shape, i),
    };
    let spring_at = |i: usize| springs.as_ref().map(|k| k.at(&shape, i));
    let message = |e: &SceneError, i: usize| format!("{}{}", input_message(e), at(&shape, i));
    let request = PathRequest {
        settings: recording(&Settings::default(), Record::EventsOnly),
        ..PathRequest::default()
    };
    let mut fixed_load = StateColumns::with_capacity(n);
    let mut fixed_grips = StateColumns::with_capacity(n);
    let mut lambda = Vec::with_capacity(n);
    let mut spring = SpringColumns::with_capacity(if springs.is_some() { n } else { 0 });
    let mut warnings = Warnings::default();
    let signals = Signals::new();
    let interrupted = || Failure::Numerical("interrupted".into());
    detach_interruptible(py, &signals, || -> Result<(), Failure> {
        // An element's inputs checked as a scene's would be, then its stiffness: the whole
        // check where its sphere, liquid or temperature differs from the element before it in
        // its piece, else its humidity alone (the sphere's derived quantities reused); a
        // humidity that fails is checked whole, for the scene's message.
        let check = |i: usize, sphere: &mut Option<Checked>| -> Result<(), Failure> {
            let x = inputs(i);
            let whole = |x: &Inputs| x.check(&model).map_err(|e| Failure::Input(message(&e, i)));
            let key = x.key();
            match sphere.as_mut().filter(|s| s.key == key) {
                Some(s) => {
                    s.conditions.relative_humidity = x.relative_humidity;
                    match s.derived.with_humidity(&s.conditions) {
                        Ok(derived) => s.derived = derived,
                        Err(e) => {
                            *sphere = None;
                            whole(&x)?;
                            return Err(Failure::Input(format!("{e}{}", at(&shape, i))));
                        }
                    }
                }
                None => {
                    *sphere = None;
                    let (conditions, water) = whole(&x)?;
                    let derived = conditions
                        .derive()
                        .map_err(|e| Failure::Input(format!("{e}{}", at(&shape, i))))?;
                    *sphere = Some(Checked {
                        key,
                        conditions,
                        water,
                        derived,
                    });
                }
            }
            if let Some(k) = spring_at(i) {
                scene::check_stiffness("studies[0].stiffness", k)
                    .map_err(|e| Failure::Input(message(&e, i)))?;
            }
            Ok(())
        };
        // An element's pull-offs, its warnings (its inputs' first) appended to `warned`.
        let run_at =
            |i: usize, c: &Checked, warned: &mut Vec<Warning>| -> Result<Element, Failure> {
                let what = || {
                    format!(
                        "pulloff / {} at RH = {:?}{}",
                        model.tag(),
                        c.conditions.relative_humidity,
                        at(&shape, i)
                    )
                };
                warned.extend(limits::input_warnings(&c.conditions, &c.derived, c.water));
                let element = match spring_at(i) {
                    Some(k) => {
                        let request = PathRequest {
                            settings: request.settings.clone(),
                            springs: vec![k],
                            ..PathRequest::default()
                        };
                        let run: Run = model
                            .pulloff(&c.conditions, &request)
                            .map_err(|e| model_failure(&e, what()))?;
                        warned.extend(run.warnings.into_iter().map(Warning::from));
                        Element {
                            pulloffs: run.pulloffs,
                            lambda: run.derived.lambda,
                            spring: run.springs.into_iter().next().map(Box::new),
                        }
                    }
                    None => Element {
                        pulloffs: model
                            .pulloffs(&c.conditions, &c.derived, &request, warned)
                            .map_err(|e| model_failure(&e, what()))?,
                        lambda: c.derived.lambda,
                        spring: None,
                    },
                };
                let p = &element.pulloffs;
                if !p.fixed_load.iter().chain(p.fixed_grips.iter()).all(finite) {
                    return Err(Failure::Numerical(format!(
                        "{}: a computed value is not finite",
                        what()
                    )));
                }
                Ok(element)
            };
        // A piece of consecutive elements, in order: each checked, then run; the warnings of
        // the piece with the index of the element they belong to.
        let piece = |range: std::ops::Range<usize>| -> Piece {
            let mut sphere = None;
            let mut elements = Vec::with_capacity(range.len());
            // One element's warnings (room for a few), then grouped into the piece's.
            let mut warned = Vec::with_capacity(WARNINGS_PER_ELEMENT);
            let mut warnings = Warnings::default();
            for i in range {
                let element = match check(i, &mut sphere) {
                    Ok(()) => match &sphere {
                        Some(c) => Ok(run_at(i, c, &mut warned)),
                        None => Err(Failure::Numerical(format!("{i}: not checked"))),
                    },
                    Err(e) => Err(e),
                };
                for w in warned.drain(..) {
                    warnings.add(w, i);
                }
                elements.push(element);
            }
            Piece { elements, warnings }
        };
        // The elements in chunks computed on rayon's pool (every core; RAYON_NUM_THREADS sets
        // how many), each chunk in pieces, then taken in order: the columns, the warnings and
        // the error reported are those of one element at a time. Between chunks, Ctrl-C is
        // looked for.
        let chunk = ELEMENTS_PER_THREAD * rayon::current_num_threads();
        let mut start = 0;
        while start < n {
            if signals.stop() {
                return Err(interrupted());
            }
            let end = (start + chunk).min(n);
            let pieces: Vec<Piece> = (start..end)
                .step_by(ELEMENTS_PER_PIECE)
                .collect::<Vec<_>>()
                .into_par_iter()
                .map(|a| piece(a..(a + ELEMENTS_PER_PIECE).min(end)))
                .collect();
            let mut i = start;
            for p in pieces {
                for element in p.elements {
                    // A bad value is reported before any run's failure, as if every element
                    // had been checked first: a run that fails first has the elements after
                    // it checked.
                    let e = match element? {
                        Ok(e) => e,
                        Err(failure) => {
                            let mut sphere = None;
                            for j in i + 1..n {
                                if signals.stop() {
                                    return Err(interrupted());
                                }
                                check(j, &mut sphere)?;
                            }
                            return Err(failure);
                        }
                    };
                    fixed_load.push(e.pulloffs.fixed_load.as_ref());
                    fixed_grips.push(e.pulloffs.fixed_grips.as_ref());
                    lambda.push(e.lambda);
                    if let Some(k) = spring_at(i) {
                        spring.push(k, e.spring.as_deref());
                    }
                    i += 1;
                }
                warnings.merge(p.warnings);
            }
            start = end;
        }
        Ok(())
    })?
    .map_err(Failure::into_py)?;

    let out = PyDict::new(py);
    out.set_item("fixed_load", fixed_load.into_dict(py)?)?;
    out.set_item("fixed_grips", fixed_grips.into_dict(py)?)?;
    if springs.is_some() {
        out.set_item("spring", spring.into_dict(py)?)?;
    }
    out.set_item("lambda", PyArray1::from_vec(py, lambda))?;
    let (texts, at) = warnings.finish(&shape);
    out.set_item("warnings", PyList::new(py, texts)?)?;
    let at: Vec<Bound<'py, PyArray1<isize>>> = at
        .into_iter()
        .map(|a| PyArray1::from_vec(py, a.into_iter().map(|i| i as isize).collect()))
        .collect();
    out.set_item("warnings_at", PyList::new(py, at)?)?;
    Ok(out)
}

/// The warnings of many elements grouped by kind, so 100,000 humidities that all warn of a
/// contact too large for Hertz make one warning, with the range of each number and the elements
/// that carry it, not 100,000 strings. A warning the library gives as values
/// ([`Warning::Values`]) groups by its kind, its values' ranges widened; a text's kind is its
/// text with its numbers taken out (the a/R, z* or λ each element's own). Adding a warning of a
/// known kind allocates nothing.
#[derive(Default)]
struct Warnings {
    /// In the order of each kind's first warning: a text kind (`Kind`) or a values kind (an
    /// index into `valued`).
    order: Vec<Either>,
    kinds: Vec<Kind>,
    valued: Vec<Valued>,
    /// Where in `valued` the next warning's kind is looked for first: after the last one's.
    last: usize,
    position: std::collections::HashMap<String, usize, Fx>,
    /// Scratch: the last text's kind and the byte ranges of its numbers.
    key: String,
    spans: Vec<(usize, usize)>,
}

/// FxHash (rustc's): a kind's key is hashed for every warning of every element, and SipHash
/// costs several times more; the keys are the library's own texts, not an adversary's.
#[derive(Default, Clone, Copy)]
struct Fx(u64);

impl std::hash::Hasher for Fx {
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            let word = u64::from_le_bytes(c.try_into().unwrap_or([0; 8]));
            self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
        for &b in chunks.remainder() {
            self.0 = (self.0.rotate_left(5) ^ u64::from(b)).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

impl std::hash::BuildHasher for Fx {
    type Hasher = Fx;
    fn build_hasher(&self) -> Fx {
        Fx(0)
    }
}

/// One kind of warning: its text with numbers as written by the first element (`pieces` between
/// the numbers), each number's range, and the elements that carry it.
struct Kind {
    pieces: Vec<String>,
    ranges: Vec<Range>,
    at: Vec<usize>,
}

/// Where a kind of [`Warnings`] is kept.
#[derive(Clone, Copy)]
enum Either {
    Text(usize),
    Values(usize),
}

/// One values kind of [`Warnings`]: its kind, the ranges of its values, and the elements that
/// carry it.
struct Valued {
    kind: WarningKind,
    values: [(f64, f64); 2],
    at: Vec<usize>,
}

/// Whether two warnings are of one kind (texts: the same text).
fn same_kind(a: &Warning, b: &Warning) -> bool {
    match (a, b) {
        (Warning::Values(a, _), Warning::Values(b, _)) => a == b,
        (Warning::Text(a), Warning::Text(b)) => a == b,
        _ => false,
    }
}

/// The smallest and largest value of one number of a warning, each as it was written.
struct Range {
    min: (f64, String),
    max: (f64, String),
}

impl Range {
    /// The number `written` taken into the range (parsed only when it is neither end).
    fn take(&mut self, written: &str) {
        if written == self.min.1 || written == self.max.1 {
            return;
        }
        let Ok(v) = written.parse::<f64>() else {
            return;
        };
        let slot = if v < self.min.0 {
            &mut self.min
        } else if v > self.max.0 {
            &mut self.max
        } else {
            return;
        };
        slot.0 = v;
        slot.1.clear();
        slot.1.push_str(written);
    }
}

/// The byte ranges of the numbers of a warning text, into `spans`, and the text with each number
/// replaced by a NUL (its kind), into `key`. A number is a decimal literal (sign, digits, point,
/// exponent) standing alone: not part of a name (`v_m`, `z2`) nor of `1/3` in `v_m^(1/3)`.
fn numbers_of(text: &str, key: &mut String, spans: &mut Vec<(usize, usize)>) {
    key.clear();
    spans.clear();
    let b = text.as_bytes();
    let digits = |mut j: usize| {
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        j
    };
    let (mut piece, mut i) = (0, 0);
    while i < b.len() {
        let signed = b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit);
        if !(b[i].is_ascii_digit() || signed)
            || (i > 0 && (b[i - 1].is_ascii_alphanumeric() || b"_.^/(".contains(&b[i - 1])))
        {
            i += 1;
            continue;
        }
        let mut j = digits(i + usize::from(signed));
        if b.get(j) == Some(&b'.') && b.get(j + 1).is_some_and(u8::is_ascii_digit) {
            j = digits(j + 1);
        }
        if matches!(b.get(j), Some(b'e' | b'E')) {
            let k = j + 1 + usize::from(matches!(b.get(j + 1), Some(b'-' | b'+')));
            if b.get(k).is_some_and(u8::is_ascii_digit) {
                j = digits(k);
            }
        }
        if j == b.len() || !(b[j].is_ascii_alphanumeric() || b[j] == b'_') {
            key.push_str(&text[piece..i]);
            key.push('\u{0}');
            spans.push((i, j));
            piece = j;
        }
        i = j.max(i + 1);
    }
    key.push_str(&text[piece..]);
}

impl Warnings {
    fn add(&mut self, w: Warning, element: usize) {
        let (kind, values) = match w {
            Warning::Text(text) => return self.add_text(text, element),
            Warning::Values(kind, values) => (kind, values),
        };
        // Looked for from the kind after the last warning's: an element's warnings come in one
        // order, so this is the first kind compared as a rule.
        let n = self.valued.len();
        let start = self.last.min(n);
        if let Some(k) = (start..n)
            .chain(0..start)
            .find(|&k| self.valued[k].kind == kind)
        {
            let v = &mut self.valued[k];
            self.last = k + 1;
            if v.at.last() != Some(&element) {
                v.at.push(element);
            }
            for (range, (lo, hi)) in v.values.iter_mut().zip(values) {
                range.0 = range.0.min(lo);
                range.1 = range.1.max(hi);
            }
            return;
        }
        self.order.push(Either::Values(self.valued.len()));
        self.last = self.valued.len() + 1;
        self.valued.push(Valued {
            kind,
            values,
            at: vec![element],
        });
    }

    /// `other`'s kinds, of elements after all of these, taken in: each kind's elements
    /// appended, its ranges widened; a kind new here added after these, in `other`'s order.
    fn merge(&mut self, other: Warnings) {
        let mut kinds: Vec<Option<Kind>> = other.kinds.into_iter().map(Some).collect();
        let mut valued: Vec<Option<Valued>> = other.valued.into_iter().map(Some).collect();
        let append = |at: &mut Vec<usize>, more: Vec<usize>| {
            let skip = usize::from(at.last().is_some() && at.last() == more.first());
            at.extend_from_slice(&more[skip..]);
        };
        for place in other.order {
            match place {
                Either::Values(k) => {
                    let Some(v) = valued[k].take() else { continue };
                    match self.valued.iter_mut().find(|g| g.kind == v.kind) {
                        Some(g) => {
                            append(&mut g.at, v.at);
                            for (range, (lo, hi)) in g.values.iter_mut().zip(v.values) {
                                range.0 = range.0.min(lo);
                                range.1 = range.1.max(hi);
                            }
                        }
                        None => {
                            self.order.push(Either::Values(self.valued.len()));
                            self.valued.push(v);
                        }
                    }
                }
                Either::Text(k) => {
                    let Some(t) = kinds[k].take() else { continue };
                    let key = t.pieces.join("\u{0}");
                    match self.position.get(key.as_str()) {
                        Some(&g) => {
                            let g = &mut self.kinds[g];
                            append(&mut g.at, t.at);
                            for (r, o) in g.ranges.iter_mut().zip(&t.ranges) {
                                r.take(&o.min.1);
                                r.take(&o.max.1);
                            }
                        }
                        None => {
                            self.order.push(Either::Text(self.kinds.len()));
                            self.position.insert(key, self.kinds.len());
                            self.kinds.push(t);
                        }
                    }
                }
            }
        }
    }

    fn add_text(&mut self, text: String, element: usize) {
        numbers_of(&text, &mut self.key, &mut self.spans);
        let written = |&(a, b): &(usize, usize)| &text[a..b];
        if let Some(&k) = self.position.get(self.key.as_str()) {
            let kind = &mut self.kinds[k];
            if kind.at.last() != Some(&element) {
                kind.at.push(element);
            }
            for (r, span) in kind.ranges.iter_mut().zip(&self.spans) {
                r.take(written(span));
            }
            return;
        }
        let mut pieces = Vec::with_capacity(self.spans.len() + 1);
        let mut ranges = Vec::with_capacity(self.spans.len());
        let mut piece = 0;
        for span in &self.spans {
            pieces.push(text[piece..span.0].to_string());
            let w = written(span);
            let v = w.parse::<f64>().unwrap_or(f64::NAN);
            ranges.push(Range {
                min: (v, w.to_string()),
                max: (v, w.to_string()),
            });
            piece = span.1;
        }
        pieces.push(text[piece..].to_string());
        self.order.push(Either::Text(self.kinds.len()));
        self.position.insert(self.key.clone(), self.kinds.len());
        self.kinds.push(Kind {
            pieces,
            ranges,
            at: vec![element],
        });
    }

    /// Each kind's text, a number that differs between its elements written as its range
    /// ("a/R = 0.12–0.31"), led by where it applies ("[3]: …", "[0], [1], [2] and 997 more
    /// (1000 elements): …"; nothing for 0-d inputs); and the flat indices of those elements.
    fn finish(self, shape: &[usize]) -> (Vec<String>, Vec<Vec<usize>>) {
        let mut texts = Vec::with_capacity(self.order.len());
        let mut ats = Vec::with_capacity(self.order.len());
        let mut kinds: Vec<Option<Kind>> = self.kinds.into_iter().map(Some).collect();
        let mut valued: Vec<Option<Valued>> = self.valued.into_iter().map(Some).collect();
        for place in self.order {
            let (mut text, at) = match place {
                Either::Text(k) => {
                    let Some(kind) = kinds[k].take() else {
                        continue;
                    };
                    let mut text = kind.pieces[0].clone();
                    for (r, piece) in kind.ranges.iter().zip(&kind.pieces[1..]) {
                        if r.min.1 == r.max.1 {
                            text.push_str(&r.min.1);
                        } else {
                            text.push_str(&format!("{}\u{2013}{}", r.min.1, r.max.1));
                        }
                        text.push_str(piece);
                    }
                    (text, kind.at)
                }
                Either::Values(k) => {
                    let Some(v) = valued[k].take() else {
                        continue;
                    };
                    (Warning::Values(v.kind, v.values).to_string(), v.at)
                }
            };
            if !shape.is_empty() {
                let first: Vec<String> = at.iter().take(3).map(|&i| index(shape, i)).collect();
                let more = at.len().saturating_sub(3);
                text = if more == 0 {
                    format!("{}: {text}", first.join(", "))
                } else {
                    format!(
                        "{} and {more} more ({} elements): {text}",
                        first.join(", "),
                        at.len()
                    )
                };
            }
            texts.push(text);
            ats.push(at);
        }
        (texts, ats)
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
    let mut warnings: Vec<String> = limits::input_warnings(&conditions, &run.derived, water)
        .iter()
        .map(ToString::to_string)
        .collect();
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
    let mut warnings: Vec<String> = limits::input_warnings(&conditions, &run.derived, water)
        .iter()
        .map(ToString::to_string)
        .collect();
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
    // The values checked, then the locus, without the GIL and stopping on Ctrl-C (a million
    // values take a second).
    let signals = Signals::new();
    let locus = detach_interruptible(py, &signals, || -> PyResult<_> {
        let mut seen = std::collections::HashSet::with_capacity(values.len());
        for (i, &v) in values.iter().enumerate() {
            if signals.stop() {
                return Err(PyRuntimeError::new_err("interrupted"));
            }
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
        model
            .locus(&conditions, sweep, &values, &Settings::default())
            .map_err(|e| {
                model_failure(
                    &e,
                    format!("pulloff_locus / {} over {}", model.tag(), sweep.name()),
                )
                .into_py()
            })
    })??;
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
    let mut first: Vec<(Warning, String, usize)> = Vec::new();
    for (e, _) in points.iter().filter(|(_, r)| *r) {
        let c = sweep.conditions(&conditions, e.value);
        for w in limits::input_warnings(&c, &e.derived, water) {
            match first.iter_mut().find(|f| same_kind(&f.0, &w)) {
                Some(slot) => slot.2 += 1,
                None => {
                    let text = format!("{} = {:?}: {w}", sweep.name(), e.value);
                    first.push((w, text, 1))
                }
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
    /// Stopped by Ctrl-C (the signal handler's error is kept by [`Signals`]).
    Interrupted,
}

/// Runs the scene JSON `text` (relative data files in the current folder) and returns its
/// results.json text. With `out`, the whole output set (results.json, CSVs, SVGs) replaces the
/// folder `out` as the `pulloff run` command writes it; without, the set is staged in the
/// system's temporary folder, read, and removed.
///
/// With `file` instead of `text`, the scene file is read as `pulloff run` reads it (its size
/// limit; relative data files beside it). With `root`, every data file a study names must lie
/// inside the folder `root` once resolved (symbolic links followed); another is refused before
/// it is read.
#[pyfunction]
#[pyo3(signature = (text=None, file=None, out=None, root=None))]
fn run_scene(
    py: Python<'_>,
    text: Option<&str>,
    file: Option<std::path::PathBuf>,
    out: Option<std::path::PathBuf>,
    root: Option<std::path::PathBuf>,
) -> PyResult<String> {
    let scene_error = |e: SceneError| match e {
        SceneError::Io { .. } => pyo3::exceptions::PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    };
    let scene = match (text, &file, &root) {
        (Some(t), None, None) => scene::parse_in(t, None).map_err(scene_error)?,
        (None, Some(f), None) => scene::load(f).map_err(scene_error)?,
        (Some(t), None, Some(r)) => {
            check_data_paths(t, None, r)?;
            scene::parse_in(t, None).map_err(scene_error)?
        }
        // The file read once, checked and parsed from that text, so that the scene checked is
        // the scene run.
        (None, Some(f), Some(r)) => {
            let t = scene_text(f).map_err(scene_error)?;
            check_data_paths(&t, f.parent(), r)?;
            scene::parse_in(&t, f.parent()).map_err(scene_error)?
        }
        _ => {
            return Err(PyValueError::new_err(
                "run_scene: give the scene's text or its file, not both",
            ))
        }
    };
    // Ctrl-C stops the run between two records and inside a long fit or locus.
    let signals = Signals::new();
    let result = detach_interruptible(py, &signals, || -> Result<String, RunFailure> {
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
        let _ = scene::run_each(&scene, &mut |record| {
            if let Err(e) = writer.accept(record) {
                failed = Some(e);
                return ControlFlow::Break(());
            }
            match signals.stop() {
                true => ControlFlow::Break(()),
                false => ControlFlow::Continue(()),
            }
        });
        if signals.stop() {
            return Err(RunFailure::Interrupted);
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
    result?.map_err(|e| match e {
        RunFailure::Scene(m) => PyValueError::new_err(m),
        RunFailure::Output(m) => {
            pyo3::exceptions::PyOSError::new_err(format!("writing outputs: {m}"))
        }
        // Not reached: the signal handler's error is returned instead.
        RunFailure::Interrupted => PyRuntimeError::new_err("interrupted"),
    })
}

/// The largest scene file read (the command's limit, `scene::limits`).
const MAX_SCENE_BYTES: u64 = 32 << 20;

/// The text of the scene file `path`, read as `scene::load` reads it (at most one byte more than
/// allowed, UTF-8), with its errors.
fn scene_text(path: &std::path::Path) -> Result<String, SceneError> {
    use std::io::Read;
    let io = |message: String| SceneError::Io {
        file: path.display().to_string(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| io(e.to_string()))?;
    let mut bytes = Vec::new();
    file.take(MAX_SCENE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io(e.to_string()))?;
    if bytes.len() as u64 > MAX_SCENE_BYTES {
        return Err(io(format!(
            "larger than {MAX_SCENE_BYTES} bytes (the largest scene file allowed)"
        )));
    }
    String::from_utf8(bytes).map_err(|e| io(format!("not UTF-8 text: {e}")))
}

/// Every data file the studies of scene `text` name (`studies[i].data` given as a file name,
/// relative to `dir`, else the current folder) resolved, symbolic links followed, and refused
/// unless inside the folder `root`. Only paths are named in the errors, never what a file
/// holds. A text that is not JSON is left to the scene's own parsing, which reads no file.
fn check_data_paths(
    text: &str,
    dir: Option<&std::path::Path>,
    root: &std::path::Path,
) -> PyResult<()> {
    let root = std::fs::canonicalize(root).map_err(|e| {
        PyValueError::new_err(format!(
            "root = {:?}: allowed an existing folder ({e})",
            root
        ))
    })?;
    if !root.is_dir() {
        return Err(PyValueError::new_err(format!(
            "root = {:?}: allowed an existing folder (it is not a folder)",
            root
        )));
    }
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let Ok(scene) = serde_json::from_str::<serde_json::Value>(text) else {
        return Ok(());
    };
    let studies = scene.get("studies").and_then(|s| s.as_array());
    for (i, study) in studies.into_iter().flatten().enumerate() {
        let Some(name) = study.get("data").and_then(|d| d.as_str()) else {
            continue;
        };
        let path = match dir {
            Some(d) => d.join(name),
            None => std::path::PathBuf::from(name),
        };
        let field = format!("invalid scene: studies[{i}].data = {name:?}");
        let resolved = std::fs::canonicalize(&path).map_err(|e| {
            PyValueError::new_err(format!(
                "{field}: allowed a data file inside root {} (it cannot be resolved: {e})",
                root.display()
            ))
        })?;
        if !resolved.starts_with(&root) {
            return Err(PyValueError::new_err(format!(
                "{field}: allowed a data file inside root {} (it resolves to {}, outside)",
                root.display(),
                resolved.display()
            )));
        }
    }
    Ok(())
}

/// The model families pulloff knows: (kind, summary).
#[pyfunction]
fn models() -> Vec<(&'static str, &'static str)> {
    pulloff::scene::FAMILIES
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
