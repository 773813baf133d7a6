//! Tracing a model's detachment path with the engine and reading its landmarks off the events.

use crate::continuation::{brent_root, continuation_partial, Settings, Stats, Termination};

use super::{Model, ModelError, Roles, State};

/// A point of a traced path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    pub chart: &'static str,
    pub arclength: f64,
    pub state: State,
}

/// A located landmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landmark {
    pub label: &'static str,
    pub description: &'static str,
    pub roles: Roles,
    pub arclength: f64,
    pub state: State,
}

/// A traced path in Maugis units: its points (if kept), landmarks, pull-offs and warnings.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    pub points: Vec<TracePoint>,
    pub landmarks: Vec<Landmark>,
    pub fixed_load: Option<State>,
    pub fixed_grips: Option<State>,
    pub warnings: Vec<String>,
    pub stats: Stats,
    pub termination: Termination,
}

impl Trace {
    pub fn landmark(&self, label: &str) -> Option<&Landmark> {
        self.landmarks.iter().find(|l| l.label == label)
    }
}

/// Traces `model` from force `start_force` (Maugis units) to the end of its path. A failure
/// after both pull-offs were located (in the unstable tail beyond them) ends the path there with
/// a warning; any other failure is an error.
pub fn trace<Mo: Model<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    settings: &Settings,
    start_force: f64,
) -> Result<Trace, ModelError> {
    if !settings.store_points {
        if let Some(direct) = model.direct(settings, start_force) {
            return direct;
        }
    }
    let start = model.start(start_force)?;
    let (branch, failure) = continuation_partial(model, &start, settings);
    let charts = model.chart_names();
    let chart_name = |c: usize| charts.get(c).copied().unwrap_or("?");
    let points = branch
        .points
        .iter()
        .map(|p| TracePoint {
            chart: chart_name(p.chart),
            arclength: p.arclength,
            state: model.state(p.chart, &p.x),
        })
        .collect();
    let located = branch
        .events
        .iter()
        .map(|e| (e.name, e.arclength, model.state(e.chart, &e.x)));
    let start_state = model.state(branch.start.chart, &branch.start.x);
    let (landmarks, fixed_load, fixed_grips) = landmarks_of(model, start_state, located);
    let mut warnings = model.warnings();
    match branch.termination {
        Termination::Event(_) => {}
        Termination::MaxSteps => warnings.push(format!(
            "the path ended after max_steps = {} steps, before its last landmark",
            settings.max_steps
        )),
        Termination::MaxArclength => warnings.push(format!(
            "the path ended at max_arclength = {}, before its last landmark",
            settings.max_arclength
        )),
        Termination::Failed => {}
    }
    if let Some(error) = failure {
        if fixed_load.is_none() || fixed_grips.is_none() {
            return Err(error.into());
        }
        warnings.push(format!(
            "the path was followed past both pull-offs but not to its end: {error}"
        ));
    }
    if fixed_load.is_none() {
        warnings.push(model.missing_pulloff(false));
    }
    if fixed_grips.is_none() {
        warnings.push(model.missing_pulloff(true));
    }
    Ok(Trace {
        points,
        landmarks,
        fixed_load,
        fixed_grips,
        warnings,
        stats: branch.stats,
        termination: branch.termination,
    })
}

/// Assembles the trace of a run that found its landmarks without tracing the path: the start
/// point A, then the model's landmarks (`located`: event name and state) in its own order.
pub fn direct_trace<Mo: Model<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    start: State,
    located: &[(&'static str, State)],
    stats: Stats,
) -> Trace {
    let (landmarks, fixed_load, fixed_grips) =
        landmarks_of(model, start, located.iter().map(|(n, s)| (*n, 0.0, *s)));
    let mut warnings = model.warnings();
    if fixed_load.is_none() {
        warnings.push(model.missing_pulloff(false));
    }
    if fixed_grips.is_none() {
        warnings.push(model.missing_pulloff(true));
    }
    Trace {
        points: Vec::new(),
        landmarks,
        fixed_load,
        fixed_grips,
        warnings,
        stats,
        termination: Termination::Event(located.last().map_or("", |l| l.0)),
    }
}

/// The landmarks of a run, the start point A first, then the located events the model names in
/// its landmark list; and its two pull-offs: for each, the first of the model's candidate
/// landmarks (in the model's order) that was located.
fn landmarks_of<'a, Mo: Model<M, N>, const M: usize, const N: usize>(
    model: &Mo,
    start: State,
    located: impl Iterator<Item = (&'a str, f64, State)>,
) -> (Vec<Landmark>, Option<State>, Option<State>) {
    let specs = model.landmarks();
    let mut landmarks = vec![Landmark {
        label: "A",
        description: "start of the detachment path",
        roles: Roles::NONE,
        arclength: 0.0,
        state: start,
    }];
    for (event, arclength, state) in located {
        if let Some(spec) = specs.iter().find(|s| s.event == event) {
            landmarks.push(Landmark {
                label: spec.label,
                description: spec.description,
                roles: spec.roles,
                arclength,
                state,
            });
        }
    }
    let pick = |role: fn(&Roles) -> bool| {
        specs
            .iter()
            .filter(|s| role(&s.roles))
            .find_map(|s| landmarks.iter().find(|l| l.label == s.label))
            .map(|l| l.state)
    };
    let (fixed_load, fixed_grips) = (pick(|r| r.fixed_load), pick(|r| r.fixed_grips));
    (landmarks, fixed_load, fixed_grips)
}

/// The contact radius A on the stable branch (dP/dA > 0) where the graph P(A) equals `force`.
/// `force_at` is P(A) on the contact branch (`None` where it has no solution); `guess` a typical
/// contact radius. Errors when `force` is below the branch's minimum (beyond pull-off).
pub fn stable_root(
    force: f64,
    force_at: impl Fn(f64) -> Option<f64>,
    guess: f64,
) -> Result<f64, String> {
    let p = |a: f64| force_at(a).ok_or_else(|| format!("no contact state at A = {a:.6e}"));
    let rising = |a: f64| -> Result<bool, String> { Ok(p(a * (1.0 + 1e-7))? > p(a)?) };
    // Up until the force exceeds the target on a rising part of the branch; where the branch
    // has no state (beyond the sphere's equator, say) grow more cautiously.
    let mut hi = guess.max(f64::MIN_POSITIVE);
    let mut growth = 2.0;
    let mut up = 0;
    loop {
        up += 1;
        if up > 400 || growth < 1.0 + 1e-9 {
            return Err(format!("the force never exceeds P = {force}"));
        }
        match (force_at(hi), force_at(hi * (1.0 + 1e-7))) {
            (Some(p_hi), Some(p_next)) if p_hi > force && p_next > p_hi => break,
            (Some(_), Some(_)) => hi *= growth,
            _ => {
                hi /= growth;
                growth = 1.0 + 0.5 * (growth - 1.0);
                hi *= growth;
            }
        }
    }
    // Down until the force falls to the target, or the branch turns (its minimum lies between).
    let mut down = 0;
    let lo = loop {
        let next = hi * 0.7;
        down += 1;
        if down > 3000 || next < 1e-300 {
            return Err(format!("no contact radius with P = {force}"));
        }
        if p(next)? <= force {
            break next;
        }
        if !rising(next)? {
            // The minimum is in (next, lo): find it, and whether it reaches the target.
            let a_min = golden_minimum(&p, next, hi)?;
            let p_min = p(a_min)?;
            if p_min > force {
                return Err(format!(
                    "the start force P = {force} is below the fixed-load pull-off force P = {p_min:.6}"
                ));
            }
            break a_min;
        }
        hi = next;
    };
    let f_lo = p(lo)? - force;
    let f_hi = p(hi)? - force;
    let (a, _) = brent_root(|a| p(a).map(|v| v - force), lo, hi, f_lo, f_hi, 0.0, 200)?;
    Ok(a)
}

fn golden_minimum(
    p: &impl Fn(f64) -> Result<f64, String>,
    mut a: f64,
    mut b: f64,
) -> Result<f64, String> {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (p(c)?, p(d)?);
    for _ in 0..200 {
        if (b - a).abs() <= 1e-14 * b.abs() {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = p(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = p(d)?;
        }
    }
    Ok(0.5 * (a + b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stable_root_finds_the_stable_side() {
        // JKR: P = A³ − √6 A^1.5, minimum −1.5 at A = 1.5^(1/3).
        let jkr = |a: f64| Some(a.powi(3) - 6f64.sqrt() * a.powf(1.5));
        let a0 = stable_root(0.0, jkr, 1.0).unwrap();
        assert!((a0 - 6f64.cbrt()).abs() < 1e-13);
        let a = stable_root(-1.4, jkr, 1.0).unwrap();
        assert!(a > 1.5f64.cbrt() && (jkr(a).unwrap() + 1.4).abs() < 1e-13);
        let e = stable_root(-1.6, jkr, 1.0).unwrap_err();
        assert!(e.contains("below the fixed-load pull-off"), "{e}");
    }
}
