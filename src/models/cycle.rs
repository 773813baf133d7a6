//! The whole force-curve cycle under a spring (docs/physics.md, "The whole force-curve cycle"):
//! approach from out of reach, snap-in, loading to the trigger force, retract, snap-off, and
//! back to the start.
//!
//! The cycle is read off one traced path, from the trigger force to the path's end where the
//! force vanishes (the meniscus's H, JKR's a = 0): the retract runs it forwards and is today's
//! spring jump ([`super::spring::analyse`]); the approach runs it backwards from the end, jumps
//! where stability under the spring is lost first from that side (the end itself, or the last
//! fold of Z̄ = Δ + P/k̄ on the path, watched by the engine) and lands at the first stable state
//! of the same Z̄ towards the trigger. Out of reach the force is zero (δ = Z). Each jump
//! dissipates the area between the path and the spring line; the loop ∮ F dZ is integrated
//! separately, over the parts of the path only one of the two branches runs along (the rest
//! cancels), as ∫ F dZ = ∫ P dΔ + ΔP²/(2k̄).

use super::path::{Trace, TracePoint};
use super::spring::{self, Jump, JumpAt, Landing, LandingOn, SpringRun, StepArea, WatchHit};
use super::{MaugisUnits, ModelError, SiState, State};

/// A point of a force curve (Maugis units): the piezo position Z̄ = Δ + P/k̄ and the state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CurvePoint {
    /// Z̄ = Δ + P/k̄, the piezo position (Maugis units).
    pub piezo: f64,
    /// The sphere's state at this piezo position (Maugis units).
    pub state: State,
    /// Where it lies: the path's chart ("contact", "bridge"), or "free" out of reach.
    pub branch: &'static str,
}

/// A jump of a force curve at fixed Z̄ (Maugis units).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CycleJump {
    /// Z̄ of the jump.
    pub piezo: f64,
    /// The state just before it.
    pub state: State,
    /// Where it lies: a landmark's label ("H", "D") or the segment ("C-D").
    pub at: JumpAt,
    /// The state it lands in.
    pub landing: State,
    /// What it lands on: "contact", "bridge" or "free".
    pub landing_on: LandingOn,
    /// The energy it dissipates (units πwℓ²), ≥ 0.
    pub energy: f64,
}

/// One force-curve cycle under a spring of stiffness k̄ (Maugis units).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Cycle {
    /// k̄ = k ℓ²/(πwR²), the spring's stiffness in Maugis units.
    pub kbar: f64,
    /// The trigger force P where loading stops (the path's start).
    pub trigger: f64,
    /// The approach, from out of reach to the trigger, the snap-in as two points at one Z̄.
    pub approach: Vec<CurvePoint>,
    /// The retract, from the trigger back to out of reach, the snap-off as two points at one Z̄.
    pub retract: Vec<CurvePoint>,
    /// The snap-in (`None`: the approach is stable all the way).
    pub approach_jump: Option<CycleJump>,
    /// The snap-off (`None`: the sphere never separates).
    pub retract_jump: Option<CycleJump>,
    /// The most tensile force on the retract.
    pub adhesion: f64,
    /// The loop area ∮ P dZ̄ (units πwℓ²), where the cycle closes.
    pub loop_area: Option<f64>,
    /// Why something is missing.
    pub warnings: Vec<String>,
    /// The approach and the retract as pieces along Z̄ (for distances to the curve).
    pub pieces: [Vec<Piece>; 2],
}

/// A piece of one side of a force curve (Maugis units in a [`Cycle`], SI in a [`Shape`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Piece {
    /// The traced path between arclengths `from` < `to`.
    Path {
        /// The arclength where it starts.
        from: f64,
        /// The arclength where it ends.
        to: f64,
    },
    /// Out of reach: the force `force` (0, or a model's infinite-range force) at every Z ≤ `to`.
    Ray {
        /// The piezo position where it ends.
        to: f64,
        /// The force all along it.
        force: f64,
    },
    /// A jump at piezo position `piezo` from force `from` to force `to`.
    Jump {
        /// Z of the jump.
        piezo: f64,
        /// The force before.
        from: f64,
        /// The force after.
        to: f64,
    },
}

/// A force curve as the distance from measured points sees it (SI): the traced path's points
/// (arclength, Z, F and their rates along the arclength, for its cubic Hermite interpolant) and
/// each side's pieces, the approach first.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Shape {
    /// (s, Z, F, dZ/ds, dF/ds) of each traced point, s increasing.
    pub nodes: Vec<[f64; 5]>,
    /// The approach's and the retract's pieces.
    pub sides: [Vec<Piece>; 2],
}

/// The pieces of both sides from the sides' runs along the path and their jumps: the approach
/// from out of reach (the force at the path's end, for every Z̄ below its Z̄) along its runs and
/// its snap-in, the retract along its runs and its snap-off; a side with no approach of its own
/// (the cycle does not close) is the retract run backwards.
fn pieces(
    points: &[TracePoint],
    kbar: f64,
    approach: &Side,
    retract: &Side,
    closes: bool,
) -> [Vec<Piece>; 2] {
    let end = &points[points.len() - 1];
    let end_ray = Piece::Ray {
        to: piezo(&end.state, kbar),
        force: end.state.force,
    };
    let path = |r: &(f64, f64, f64, f64)| Piece::Path { from: r.0, to: r.1 };
    let jump = |j: &CycleJump| Piece::Jump {
        piezo: j.piezo,
        from: j.state.force,
        to: j.landing.force,
    };
    let mut back: Vec<Piece> = retract.runs.first().map(path).into_iter().collect();
    match &retract.jump {
        Some(j) => {
            back.push(jump(j));
            match retract.runs.get(1) {
                Some(r) => back.extend([path(r), end_ray]),
                None if j.landing_on == LandingOn::Free => back.push(Piece::Ray {
                    to: j.piezo,
                    force: 0.0,
                }),
                None => {}
            }
        }
        None if closes || retract.runs.len() == 1 => back.push(end_ray),
        None => {}
    }
    if !closes {
        return [back.clone(), back];
    }
    let mut forth = vec![end_ray];
    forth.extend(approach.runs.first().map(path));
    if let Some(j) = &approach.jump {
        forth.push(jump(j));
        forth.extend(approach.runs.get(1).map(path));
    }
    [forth, back]
}

/// Z̄ = Δ + P/k̄ of a state.
fn piezo(state: &State, kbar: f64) -> f64 {
    state.approach + state.force / kbar
}

/// The free state at Z̄ = `z`: no force, no contact, δ = Z.
fn free(z: f64) -> CurvePoint {
    CurvePoint {
        piezo: z,
        state: State {
            force: 0.0,
            contact_radius: 0.0,
            approach: z,
            meniscus_radius: None,
        },
        branch: "free",
    }
}

fn on(p: &TracePoint, kbar: f64) -> CurvePoint {
    CurvePoint {
        piezo: piezo(&p.state, kbar),
        state: p.state,
        branch: p.chart,
    }
}

/// What a landing is on, by the chart it lands on.
fn landing_on(chart: &'static str) -> LandingOn {
    if chart == "bridge" {
        LandingOn::Bridge
    } else {
        LandingOn::Contact
    }
}

/// The chart of the path at arclength `s` (the step's that holds it).
fn chart_at(points: &[TracePoint], s: f64) -> &'static str {
    let k = points.partition_point(|p| p.arclength < s);
    points
        .get(k.saturating_sub(1))
        .or(points.last())
        .map_or("contact", |p| p.chart)
}

/// ∫ [P − k̄(Z̄ − Δ)] (−dΔ) along the path from arclength `s1` to `s2` ≥ `s1`, by the steps'
/// own quadrature `area` (partial steps at either end), with the gross size of its integrand.
fn path_area(
    points: &[TracePoint],
    area: &StepArea<'_>,
    (s1, s2): (f64, f64),
    kbar: f64,
    z: f64,
) -> [f64; 2] {
    let mut sum = [0.0, 0.0];
    for w in 0..points.len().saturating_sub(1) {
        let (a, b) = (points[w].arclength, points[w + 1].arclength);
        if b <= s1 || a >= s2 {
            continue;
        }
        let upper = if b <= s2 {
            area(w, None, kbar, z)
        } else {
            area(w, Some(s2), kbar, z)
        };
        let lower = if a < s1 {
            area(w, Some(s1), kbar, z)
        } else {
            [0.0, 0.0]
        };
        sum[0] += upper[0] - lower[0];
        sum[1] += upper[1] - lower[1];
    }
    sum
}

/// Where stability under k̄ is lost first going back from the path's end: the end itself when
/// its last step is unstable (the secant: at a turning point of δ, as the meniscus's H, the
/// end's own tangent has no δ-rate), else the last fold of Z̄ on the path (`falling`: the
/// arclengths of the engine's hits of Z̄'s rate turning from positive to negative), else none.
fn snap_in_at(points: &[TracePoint], kbar: f64, falling: &[WatchHit]) -> Option<(f64, State)> {
    let n = points.len();
    let (prev, end) = (points.get(n.checked_sub(2)?)?, points.get(n - 1)?);
    let secant =
        kbar * (end.state.approach - prev.state.approach) + (end.state.force - prev.state.force);
    if secant > 0.0 {
        return Some((end.arclength, end.state));
    }
    falling
        .iter()
        .max_by(|a, b| a.arclength.total_cmp(&b.arclength))
        .map(|h| (h.arclength, h.state))
}

/// The snap-in at arclength `s_jump` of state `state`: the first stable state of the same Z̄
/// towards the start, its arclength, and the energy dissipated.
fn approach_landing(
    points: &[TracePoint],
    kbar: f64,
    s_jump: f64,
    state: &State,
    (area, locate): (&StepArea<'_>, &Locate<'_>),
) -> Option<(f64, State, &'static str, f64)> {
    let z = piezo(state, kbar);
    // The stored point at the jump (events and the end are stored points).
    let k0 = points
        .partition_point(|p| p.arclength < s_jump)
        .min(points.len() - 1);
    for w in (0..k0).rev() {
        let (a, b) = (&points[w], &points[w + 1]);
        let (za, zb) = (piezo(&a.state, kbar), piezo(&b.state, kbar));
        let crosses = (za - z) * (zb - z) < 0.0 || za == z;
        // A step from a stable start into an unstable end holds a fold of Z̄; a crossing from
        // above z to below it is then still on its stable side (Z̄ falls there, and past the
        // fold it rises again, so it cannot come back down across z).
        let stable_side = spring::stable(kbar, b.rates) || (za > z && zb < z);
        let found = if w + 1 == k0 {
            inside_last_step(points, w, kbar, z, locate)
        } else if crosses && spring::stable(kbar, a.rates) && stable_side {
            Some(
                on_curve(points, w, kbar, z, locate)
                    .unwrap_or_else(|| spring::crossing(points, w, kbar, z)),
            )
        } else {
            None
        };
        if let Some((s, landing)) = found {
            // The tip moves towards the surface, δ rising: the energy is −∫ g dΔ from the jump
            // back along s to the landing, minus the area over [s, s_jump], summed as
            // `spring::jump_energy` weighs (its forces in the area's own order, s upwards).
            let energy = -spring::jump_energy(
                path_area(points, area, (s, s_jump), kbar, z),
                path_area(points, area, (s, s_jump), 0.0, z),
                (landing.force, state.force),
                kbar,
            );
            return Some((s, landing, a.chart, energy));
        }
    }
    None
}

/// A landing inside the step from stored point `w` into the jump point itself (`w + 1`), where
/// Z̄ is `z` at the step's end: there Z̄ crosses `z` inside the step (as on Maugis–Dugdale's
/// branch out of contact under a stiff spring, whose landing 2c* nears the free end as λ → 0)
/// when its start is stable and on the other side of `z` than the stretch just before the jump,
/// where Z̄'s rate is not negative. Found by halving towards the end until the side changes, then
/// Brent on corrected points.
fn inside_last_step(
    points: &[TracePoint],
    w: usize,
    kbar: f64,
    z: f64,
    locate: &Locate<'_>,
) -> Option<(f64, State)> {
    let (a, b) = (&points[w], &points[w + 1]);
    let fa = piezo(&a.state, kbar) - z;
    if !(spring::stable(kbar, a.rates) && fa > 0.0 && spring::z_rate(kbar, b.rates) >= 0.0) {
        return None;
    }
    let h = b.arclength - a.arclength;
    let hi = (1..=50).find_map(|j| {
        let s = b.arclength - h * 0.5f64.powi(j);
        locate(w, s)
            .map(|st| piezo(&st, kbar) - z)
            .filter(|v| *v < 0.0)
            .map(|v| (s, v))
    })?;
    root_between(w, kbar, z, locate, (a.arclength, fa), hi)
}

/// The state on the curve (Newton-corrected, not the step's interpolant) at arclength `s` of the
/// step from stored point `w`; `None` where Newton does not land.
pub(crate) type Locate<'a> = dyn Fn(usize, f64) -> Option<State> + 'a;

/// Where Z̄ = `z` inside the step from stored point `w` (which brackets it) on the curve itself:
/// Brent on Z̄ of the corrected points, to rounding; `None` where a correction fails.
fn on_curve(
    points: &[TracePoint],
    w: usize,
    kbar: f64,
    z: f64,
    locate: &Locate<'_>,
) -> Option<(f64, State)> {
    let (a, b) = (&points[w], &points[w + 1]);
    let (fa, fb) = (piezo(&a.state, kbar) - z, piezo(&b.state, kbar) - z);
    root_between(w, kbar, z, locate, (a.arclength, fa), (b.arclength, fb))
}

/// Where Z̄ = `z` between arclengths `lo` and `hi` of the step from stored point `w`, each with
/// its Z̄ − z (of opposite signs): Brent on Z̄ of corrected points, to rounding, and the state
/// there; `None` where a correction fails.
fn root_between(
    w: usize,
    kbar: f64,
    z: f64,
    locate: &Locate<'_>,
    (lo, f_lo): (f64, f64),
    (hi, f_hi): (f64, f64),
) -> Option<(f64, State)> {
    let f = |s: f64| locate(w, s).map(|st| piezo(&st, kbar) - z).ok_or(());
    let (s, _) = crate::continuation::brent_root(f, lo, hi, f_lo, f_hi, 0.0, 100).ok()?;
    Some((s, locate(w, s)?))
}

/// ∫ P dZ̄ along the path from `s1` to `s2` (forces `p1`, `p2` there): ∫ P dΔ + (p2² − p1²)/2k̄.
fn work(points: &[TracePoint], area: &StepArea<'_>, s: (f64, f64), p: (f64, f64), k: f64) -> f64 {
    -path_area(points, area, s, 0.0, 0.0)[0] + (p.1 * p.1 - p.0 * p.0) / (2.0 * k)
}

/// One side of a force-curve cycle as it is assembled: its points, its jump, and the pieces of
/// the path it runs along, each (s₁, s₂, P₁, P₂).
struct Side {
    points: Vec<CurvePoint>,
    jump: Option<CycleJump>,
    runs: Vec<(f64, f64, f64, f64)>,
}

/// The force-curve cycle under spring `index` (`run`, its retract jump) on the traced path
/// `trace`, which starts at the trigger force; `falling` are the engine's hits of Z̄'s rate
/// turning from positive to negative for this spring; `area` integrates a step and `locate`
/// corrects a point onto the curve. Errors when the snap-in has no stable landing before the trigger.
pub(crate) fn cycle(
    trace: &Trace,
    run: &SpringRun,
    falling: &[WatchHit],
    (area, locate): (&StepArea<'_>, &Locate<'_>),
) -> Result<Cycle, ModelError> {
    let points = &trace.points;
    let kbar = run.kbar;
    let mut warnings = Vec::new();
    let Some(first) = points.first() else {
        return Err(ModelError::Unsupported(
            "a force curve needs the traced path, and this run has none".into(),
        ));
    };
    if let Some(setting) = spring::cut_short(trace) {
        // Neither side is whole: the adhesion force would be the cut path's last force.
        return Err(ModelError::Unsupported(format!(
            "the path from the trigger was cut short by continuation.{setting} before its \
             end, so the cycle is not whole: raise continuation.{setting}"
        )));
    }
    let trigger = first.state.force;
    let (mut retract, closes) = retract_side(points, run, &mut warnings);
    let adhesion = retract
        .points
        .iter()
        .map(|p| p.state.force)
        .chain(run.min_force.map(|s| s.force))
        .fold(f64::INFINITY, f64::min);
    let mut approach = if closes {
        approach_side(trace, kbar, falling, (area, locate))?
    } else {
        warnings.push(
            "the model has no force-free state at the end of its path (out of reach): the \
             approach is not computed"
                .to_string(),
        );
        Side {
            points: Vec::new(),
            jump: None,
            runs: Vec::new(),
        }
    };
    let pieces = pieces(points, kbar, &approach, &retract, closes);
    let mut loop_area = None;
    if closes {
        out_of_reach(&mut approach.points, &mut retract.points);
        loop_area = Some(loop_integral(
            points,
            area,
            kbar,
            &retract.runs,
            &approach.runs,
        ));
    }
    Ok(Cycle {
        kbar,
        trigger,
        approach: approach.points,
        retract: retract.points,
        approach_jump: approach.jump,
        retract_jump: retract.jump,
        adhesion,
        loop_area,
        warnings,
        pieces,
    })
}

/// The retract under `run`'s spring: the path forwards from the trigger to the spring jump, the
/// jump, and on; with whether the cycle closes (the path ends force-free and the snap-off, if
/// any, lands), a warning where the snap-off has no landing.
fn retract_side(
    points: &[TracePoint],
    run: &SpringRun,
    warnings: &mut Vec<String>,
) -> (Side, bool) {
    let kbar = run.kbar;
    let (first, end) = (&points[0], &points[points.len() - 1]);
    let s_end = end.arclength;
    let jump = run.jump.as_ref();
    let s_off = jump.map_or(s_end, |j| j.arclength);
    let mut retract: Vec<CurvePoint> = Vec::with_capacity(points.len() + 4);
    retract.extend(
        points
            .iter()
            .filter(|p| p.arclength <= s_off)
            .map(|p| on(p, kbar)),
    );
    let mut side = Side {
        points: retract,
        jump: None,
        // Where the retract runs along the path: [0, s_off] and, after a landing on it, [s, end].
        runs: vec![(
            0.0,
            s_off,
            first.state.force,
            jump.map_or(end.state.force, |j| j.state.force),
        )],
    };
    let mut closes = end.state.force.abs() <= 1e-9;
    if let Some(j) = jump {
        if !snap_off(points, kbar, j, &mut side) {
            closes = false;
            warnings.push(
                "the snap-off has no landing on the traced path: the retract stops at it"
                    .to_string(),
            );
        }
    }
    (side, closes)
}

/// The snap-off `j` added to the retract `side`: the state before it, where it lands (out of
/// reach, or back on the path and along it to the path's end) and the jump; false where it has
/// no landing (or no energy), `side` then ending at the jump.
fn snap_off(points: &[TracePoint], kbar: f64, j: &Jump, side: &mut Side) -> bool {
    let end = &points[points.len() - 1];
    if side.points.last().map(|p| p.state) != Some(j.state) {
        side.points.push(CurvePoint {
            piezo: j.piezo,
            state: j.state,
            branch: chart_at(points, j.arclength),
        });
    }
    let (landing, on_what, energy) = match (j.landing, j.energy) {
        (Some(Landing::Free(state)), Some(energy)) => {
            side.points.push(free(state.approach));
            (state, LandingOn::Free, energy)
        }
        (Some(Landing::Path(state)), Some(energy)) => {
            let s = j.landing_arclength.unwrap_or(end.arclength);
            let chart = chart_at(points, s);
            side.points.push(CurvePoint {
                piezo: j.piezo,
                state,
                branch: chart,
            });
            side.points.extend(
                points
                    .iter()
                    .filter(|p| p.arclength > s)
                    .map(|p| on(p, kbar)),
            );
            side.runs
                .push((s, end.arclength, state.force, end.state.force));
            (state, landing_on(chart), energy)
        }
        _ => return false,
    };
    side.jump = Some(CycleJump {
        piezo: j.piezo,
        state: j.state,
        at: j.at,
        landing,
        landing_on: on_what,
        energy,
    });
    true
}

/// The approach of a cycle that closes: out of reach up to the path's end, then the path
/// backwards to the trigger, with the snap-in where stability under k̄ is lost first from the
/// end; an error where the snap-in has no stable landing before the trigger.
fn approach_side(
    trace: &Trace,
    kbar: f64,
    falling: &[WatchHit],
    (area, locate): (&StepArea<'_>, &Locate<'_>),
) -> Result<Side, ModelError> {
    let points = &trace.points;
    let (trigger, end) = (points[0].state.force, &points[points.len() - 1]);
    let mut approach: Vec<CurvePoint> = Vec::with_capacity(points.len() + 4);
    let snap_in = snap_in_at(points, kbar, falling);
    let s_stable = snap_in.map_or(0.0, |(s, _)| s);
    approach.extend(
        points
            .iter()
            .rev()
            .filter(|p| p.arclength >= s_stable)
            .map(|p| on(p, kbar)),
    );
    let p_stable = snap_in.map_or(trigger, |(_, state)| state.force);
    let mut runs = vec![(s_stable, end.arclength, p_stable, end.state.force)];
    let Some((s_in, state)) = snap_in else {
        return Ok(Side {
            points: approach,
            jump: None,
            runs,
        });
    };
    let at = points
        .iter()
        .rfind(|p| p.arclength <= s_in)
        .map_or(end, |p| p);
    let Some((s, landing, chart, energy)) =
        approach_landing(points, kbar, s_in, &state, (area, locate))
    else {
        return Err(ModelError::Unsupported(format!(
            "the snap-in at Z = Δ + P/k̄ = {:.6e} (Maugis units) has no stable landing \
             between it and the trigger force P = {trigger:.6e}: a larger trigger_force \
             is needed",
            piezo(&state, kbar)
        )));
    };
    runs.push((0.0, s, trigger, landing.force));
    approach.push(CurvePoint {
        piezo: piezo(&state, kbar),
        state: landing,
        branch: chart,
    });
    approach.extend(
        points
            .iter()
            .rev()
            .filter(|p| p.arclength < s)
            .map(|p| on(p, kbar)),
    );
    let jump = CycleJump {
        piezo: piezo(&state, kbar),
        state,
        at: spring::place(trace, s_in, at.chart),
        landing,
        landing_on: landing_on(chart),
        energy,
    };
    Ok(Side {
        points: approach,
        jump: Some(jump),
        runs,
    })
}

/// Both sides of a closing cycle carried out of reach, to the free state a tenth of the cycle's
/// span beyond its farthest point: the approach starts there, the retract ends there.
fn out_of_reach(approach: &mut Vec<CurvePoint>, retract: &mut Vec<CurvePoint>) {
    let zs = approach.iter().chain(retract.iter()).map(|p| p.piezo);
    let (lo, hi) = zs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), z| {
        (a.min(z), b.max(z))
    });
    let far = lo - 0.1 * (hi - lo).max(f64::MIN_POSITIVE);
    approach.insert(0, free(far));
    retract.push(free(far));
}

/// ∮ P dZ̄ over the cycle: the path pieces the retract runs along (forwards, +) and the approach
/// (backwards, −), each piece (s₁, s₂, P₁, P₂); the common parts cancel, so only the pieces
/// between them are integrated.
fn loop_integral(
    points: &[TracePoint],
    area: &StepArea<'_>,
    kbar: f64,
    retract: &[(f64, f64, f64, f64)],
    approach: &[(f64, f64, f64, f64)],
) -> f64 {
    let mut cuts: Vec<f64> = retract
        .iter()
        .chain(approach)
        .flat_map(|r| [r.0, r.1])
        .collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let inside = |runs: &[(f64, f64, f64, f64)], s: f64| runs.iter().any(|r| r.0 < s && s < r.1);
    let force_at = |s: f64| {
        retract
            .iter()
            .chain(approach)
            .find_map(|r| {
                if r.0 == s {
                    Some(r.2)
                } else if r.1 == s {
                    Some(r.3)
                } else {
                    None
                }
            })
            .or_else(|| spring::point_at(points, s).map(|p| p.force))
            .unwrap_or(0.0)
    };
    cuts.windows(2)
        .map(|c| {
            let mid = 0.5 * (c[0] + c[1]);
            let times = i32::from(inside(retract, mid)) - i32::from(inside(approach, mid));
            if times == 0 {
                return 0.0;
            }
            f64::from(times)
                * work(
                    points,
                    area,
                    (c[0], c[1]),
                    (force_at(c[0]), force_at(c[1])),
                    kbar,
                )
        })
        .sum()
}

/// A force-curve point in SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SiCurvePoint {
    /// Z (m).
    pub piezo: f64,
    /// The sphere's state at this piezo position (SI).
    pub state: SiState,
    /// "contact", "bridge" or "free".
    pub branch: &'static str,
}

/// A jump of a force curve in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct SiCycleJump {
    /// Z (m).
    pub piezo: f64,
    /// The state just before it.
    pub state: SiState,
    /// Where it lies: a landmark's label or a segment's name.
    pub at: JumpAt,
    /// The state it lands in.
    pub landing: SiState,
    /// "contact", "bridge" or "free".
    pub landing_on: LandingOn,
    /// The energy it dissipates (J).
    pub energy_dissipated: f64,
}

/// The force-curve cycle under one spring, in SI.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceCurve {
    /// k (N/m).
    pub stiffness: f64,
    /// The trigger force (N, compressive): where loading stops and the retract begins.
    pub trigger_force: f64,
    /// The snap-in (`None`: none).
    pub approach_jump: Option<SiCycleJump>,
    /// The snap-off (`None`: none).
    pub retract_jump: Option<SiCycleJump>,
    /// The most tensile force on the retract (N).
    pub adhesion_force: f64,
    /// The loop area ∮ F dZ (J), where the cycle closes.
    pub hysteresis_energy: Option<f64>,
    /// The approach, out of reach to the trigger.
    pub approach: Vec<SiCurvePoint>,
    /// The retract, the trigger to out of reach.
    pub retract: Vec<SiCurvePoint>,
    /// Both sides as pieces along Z, for distances from measured points.
    pub(crate) shape: Shape,
}

impl Cycle {
    /// In SI, for the spring of stiffness `stiffness` (N/m), on the traced path `points`.
    pub(crate) fn si(
        &self,
        stiffness: f64,
        units: &MaugisUnits,
        points: &[TracePoint],
    ) -> ForceCurve {
        let energy = units.force * units.approach;
        let point = |p: &CurvePoint| SiCurvePoint {
            piezo: units.approach_si(p.piezo),
            state: p.state.si(units),
            branch: p.branch,
        };
        let jump = |j: &CycleJump| SiCycleJump {
            piezo: units.approach_si(j.piezo),
            state: j.state.si(units),
            at: j.at,
            landing: j.landing.si(units),
            landing_on: j.landing_on,
            energy_dissipated: j.energy * energy,
        };
        ForceCurve {
            stiffness,
            trigger_force: units.force_si(self.trigger),
            approach_jump: self.approach_jump.as_ref().map(jump),
            retract_jump: self.retract_jump.as_ref().map(jump),
            adhesion_force: units.force_si(self.adhesion),
            hysteresis_energy: self.loop_area.map(|a| a * energy),
            approach: self.approach.iter().map(point).collect(),
            retract: self.retract.iter().map(point).collect(),
            shape: self.shape(units, points),
        }
    }

    /// The pieces and the path's points in SI.
    fn shape(&self, units: &MaugisUnits, points: &[TracePoint]) -> Shape {
        let (z, f) = (units.approach_si(1.0), units.force_si(1.0));
        let kbar = self.kbar;
        let nodes = points
            .iter()
            .map(|p| {
                [
                    p.arclength,
                    z * piezo(&p.state, kbar),
                    f * p.state.force,
                    z * (p.rates[1] + p.rates[0] / kbar),
                    f * p.rates[0],
                ]
            })
            .collect();
        let si = |p: &Piece| match *p {
            Piece::Path { .. } => *p,
            Piece::Ray { to, force } => Piece::Ray {
                to: z * to,
                force: f * force,
            },
            Piece::Jump { piezo, from, to } => Piece::Jump {
                piezo: z * piezo,
                from: f * from,
                to: f * to,
            },
        };
        Shape {
            nodes,
            sides: [
                self.pieces[0].iter().map(si).collect(),
                self.pieces[1].iter().map(si).collect(),
            ],
        }
    }
}
