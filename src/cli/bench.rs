//! `pulloff bench`: speed against error. For each model case and each tolerance of a ladder it
//! measures, side by side in one run, the median time of a full path with its landmarks, of a
//! pull-off-only run, of the whole force-curve cycle under one spring, and of a pull-off locus of 1,000 humidities, with the error of each against
//! an independent reference; and the baseline a user would write (a grid over the contact
//! radius, a solve per point, the extreme refined by a parabola).

use std::time::Instant;

use pulloff::continuation::{FoldCondition, Record, Settings};
use pulloff::models::jkr::Jkr;
use pulloff::models::locus::{fold_locus, FoldSpec};
use pulloff::models::maugis_dugdale::{MaugisDugdale, MdSlope};
use pulloff::models::meniscus::{Meniscus, Slope};
use pulloff::models::path::{path_run, trace};
use pulloff::models::{Conditions, Derived, PathRequest, State, Sweep, Trace};
use pulloff::report::csv::Table;
use pulloff::report::plot::{self, Figure, Panel, Series};

use super::reference;

/// Median seconds per call of `f`, timed in batches long enough for the clock.
pub(crate) fn median_seconds(mut f: impl FnMut(), batches: usize) -> f64 {
    let mut per_batch = 1usize;
    loop {
        let t = Instant::now();
        for _ in 0..per_batch {
            f();
        }
        if t.elapsed().as_secs_f64() > 2e-4 || per_batch >= 1 << 20 {
            break;
        }
        per_batch *= 2;
    }
    let mut times: Vec<f64> = (0..batches.max(1))
        .map(|_| {
            let t = Instant::now();
            for _ in 0..per_batch {
                f();
            }
            t.elapsed().as_secs_f64() / per_batch as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// One measurement.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Row {
    pub model: &'static str,
    pub case: String,
    pub task: &'static str,
    pub tolerance: f64,
    pub seconds: f64,
    /// Largest relative error of the task's landmarks against the reference.
    pub error: f64,
}

/// Settings for tolerance τ: Newton to τ, events to τ/10 of arclength.
pub(crate) fn settings_for(tolerance: f64, store_points: bool) -> Settings {
    Settings {
        newton_tolerance: tolerance,
        event_tolerance: 0.1 * tolerance,
        record: if store_points {
            Record::Points
        } else {
            Record::EventsOnly
        },
        ..Settings::default()
    }
}

/// The meniscus path (points stored) or its pull-offs by the direct route (falling back to the
/// traced path where the direct route declines), as `pulloff run` computes them.
fn meniscus_trace(m: &Meniscus, s: &Settings) -> Option<Trace> {
    if s.record == Record::EventsOnly {
        if let Some(t) = m.direct_landmarks(s, 0.0) {
            return Some(t);
        }
    }
    trace(m, s, 0.0).ok()
}

fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        a.abs()
    } else {
        (a - b).abs() / b.abs()
    }
}

/// Errors of C, D and H of a meniscus trace against the Brent reference and the closed forms.
fn meniscus_error(t: &Trace, lambda: f64, c_ref: (f64, f64)) -> f64 {
    let (a_ref, p_ref) = c_ref;
    let get = |l: &str| t.landmark(l).map(|l| l.state);
    let (Some(c), Some(d), Some(h)) = (get("C"), get("D"), get("H")) else {
        return f64::INFINITY;
    };
    let zbar = 2.0 / (std::f64::consts::PI * lambda);
    [
        rel(c.force, p_ref),
        rel(c.contact_radius, a_ref),
        rel(c.approach, a_ref * a_ref),
        rel(d.force, -2.0),
        d.contact_radius.abs() / a_ref,
        rel(h.approach, -zbar),
        h.force.abs() / 2.0,
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

fn pulloff_error(load: Option<State>, grips: Option<State>, want: (State, Option<State>)) -> f64 {
    let one = |got: Option<State>, want: State| match got {
        None => f64::INFINITY,
        Some(g) => rel(g.force, want.force)
            .max(rel(g.contact_radius, want.contact_radius))
            .max(rel(g.approach, want.approach)),
    };
    let e = one(load, want.0);
    match want.1 {
        Some(w) => e.max(one(grips, w)),
        None => e,
    }
}

/// The grid baseline on the meniscus: n contact radii on (0, A₀], u solved at each, the smallest
/// P refined by the parabola through it and its neighbours. Returns (A_c, P_c).
pub(crate) fn grid_baseline(model: &Meniscus, a0: f64, n: usize) -> Option<(f64, f64)> {
    let h = a0 / n as f64;
    let mut best = (f64::INFINITY, 0usize);
    let mut values = Vec::with_capacity(n);
    for i in 1..=n {
        let (p, _) = model.contact_state(i as f64 * h)?;
        values.push(p);
        if p < best.0 {
            best = (p, i - 1);
        }
    }
    let k = best.1.clamp(1, n - 2);
    let (y0, y1, y2) = (values[k - 1], values[k], values[k + 1]);
    let denom = y0 - 2.0 * y1 + y2;
    let shift = if denom != 0.0 {
        0.5 * (y0 - y2) / denom
    } else {
        0.0
    };
    let a = (k as f64 + 1.0 + shift) * h;
    let p = y1 - 0.25 * (y0 - y2) * shift;
    Some((a, p))
}

/// All measurements of one bench run.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Report {
    pub rows: Vec<Row>,
    /// (case, grid points, seconds, error of A_c and P_c)
    pub baseline: Vec<(String, usize, f64, f64)>,
    /// Per case: the locus of 1,000 humidities against 1,000 pull-off runs, same tolerance.
    pub locus_vs_sweep: Vec<(String, f64, f64, f64, f64)>,
    /// Fits to measured pull-offs.
    pub fits: Vec<super::fit_bench::FitRow>,
}

fn conditions(rh: f64) -> Conditions {
    Conditions::paper_sphere(rh)
}

/// What one bench run measures: its tolerance ladder and how many timing batches each takes.
struct Plan {
    /// The quick run (fewer tolerances, batches and grid sizes).
    quick: bool,
    /// Timing batches of a path, pull-off or cycle run.
    batches: usize,
    /// The tolerances measured.
    tolerances: &'static [f64],
}

/// A model and the case of it measured: what names its rows.
struct Case {
    /// The model's kind ("meniscus", "jkr").
    model: &'static str,
    /// The case ("RH = 50 % (lambda = …)", "closed form", …).
    name: String,
}

impl Case {
    /// Its row of `task` at `tolerance`: the `error`, and the median time of `f` over `batches`.
    fn row(
        &self,
        task: &'static str,
        tolerance: f64,
        error: f64,
        batches: usize,
        f: impl FnMut(),
    ) -> Row {
        Row {
            model: self.model,
            case: self.name.clone(),
            task,
            tolerance,
            seconds: median_seconds(f, batches),
            error,
        }
    }
}

/// Runs the bench; `quick` keeps it under a minute.
pub(crate) fn run(quick: bool, mut progress: impl FnMut(&str)) -> Report {
    let plan = Plan {
        quick,
        batches: if quick { 7 } else { 31 },
        tolerances: if quick {
            &[1e-4, 1e-8, 1e-12]
        } else {
            &[1e-4, 1e-6, 1e-8, 1e-10, 1e-12]
        },
    };
    let mut report = Report::default();
    // The meniscus at several humidities (R = 50 nm, E = 1 GPa, water, 300 K).
    for rh in [0.05, 0.5, 0.95] {
        meniscus_case(&mut report, &plan, rh, &mut progress);
    }
    // JKR: closed forms.
    progress("jkr");
    jkr_case(&mut report, &plan);
    // Maugis–Dugdale at several λ, against Brent on its branch slopes.
    for lambda in [0.1, 1.0, 10.0] {
        progress(&format!("maugis_dugdale lambda = {lambda}"));
        maugis_dugdale_case(&mut report, &plan, lambda);
    }
    // The meniscus locus over 1,000 humidities against 1,000 one-parameter pull-off runs.
    progress("meniscus locus, 1000 humidities");
    locus_against_runs(&mut report, &plan);
    progress("fits to 20 pull-offs");
    report.fits = super::fit_bench::run(if quick { 5 } else { 15 });
    report
        .fits
        .extend(super::fit_bench::curve_row(if quick { 3 } else { 9 }));
    report
}

/// The path and the pull-off-only rows of `case` at each tolerance: `solve(settings, store)`
/// runs the task (points stored for the path), `error` measures what it returns.
fn path_and_pulloff_rows<T>(
    report: &mut Report,
    plan: &Plan,
    case: &Case,
    solve: impl Fn(&Settings, bool) -> T,
    error: impl Fn(T) -> f64,
) {
    for &tol in plan.tolerances {
        for (task, store) in [("path", true), ("pulloff", false)] {
            let s = settings_for(tol, store);
            let err = error(solve(&s, store));
            let time = || {
                let _ = std::hint::black_box(solve(&s, store));
            };
            report
                .rows
                .push(case.row(task, tol, err, plan.batches, time));
        }
    }
}

/// The meniscus at humidity `rh`: its path and pull-off runs, its force-curve cycle and the
/// grid baseline, against the Brent reference of its fold C.
fn meniscus_case(report: &mut Report, plan: &Plan, rh: f64, progress: &mut impl FnMut(&str)) {
    let Ok(d) = conditions(rh).derive() else {
        return;
    };
    let lambda = d.lambda;
    let case = Case {
        model: "meniscus",
        name: format!("RH = {:.0} % (lambda = {lambda:.4})", rh * 100.0),
    };
    progress(&format!("meniscus {}", case.name));
    let Ok(m) = Meniscus::with_lambda(lambda) else {
        return;
    };
    let a0 = m.zero_load().0;
    let Ok(c_ref) = reference::meniscus_fold(&m, a0) else {
        return;
    };
    path_and_pulloff_rows(
        report,
        plan,
        &case,
        |s, _| {
            Meniscus::with_lambda(lambda)
                .ok()
                .and_then(|m| meniscus_trace(&m, s))
        },
        |t| t.map_or(f64::INFINITY, |t| meniscus_error(&t, lambda, c_ref)),
    );
    cycle_rows(report, plan, &case, &m, &d, c_ref);
    grid_rows(report, plan, &case.name, &m, a0, c_ref);
}

/// The whole force-curve cycle under one spring of a tenth of the bridge's slope 2πRp* (a
/// snap-in at H and a snap-off inside C-D), from the default trigger 2|F_C|, beside the path:
/// its error is the adhesion force (the retract's most tensile) against C's `c_ref`.
fn cycle_rows(
    report: &mut Report,
    plan: &Plan,
    case: &Case,
    m: &Meniscus,
    d: &Derived,
    c_ref: (f64, f64),
) {
    let k = [0.1 * 2.0 * std::f64::consts::PI * d.radius * d.laplace_pressure];
    let trigger = 2.0 * c_ref.1.abs() * d.units.force;
    for &tol in plan.tolerances {
        let request = PathRequest {
            settings: settings_for(tol, true),
            start_force: trigger,
            springs: k.to_vec(),
            cycle: true,
        };
        let cycle = || path_run(m, d, &request, Record::EventsOnly, Vec::new());
        let err = match cycle() {
            Ok(run) => run.force_curves.first().map_or(f64::INFINITY, |f| {
                rel(f.adhesion_force / d.units.force, c_ref.1)
            }),
            Err(_) => f64::INFINITY,
        };
        let time = || {
            let _ = std::hint::black_box(cycle());
        };
        report
            .rows
            .push(case.row("cycle", tol, err, plan.batches, time));
    }
}

/// The grid baseline on the meniscus of `case` at 100 points and up (a hundredfold each step in
/// the quick run, tenfold otherwise, to 100,000), against C's reference `c_ref`.
fn grid_rows(
    report: &mut Report,
    plan: &Plan,
    case: &str,
    m: &Meniscus,
    a0: f64,
    c_ref: (f64, f64),
) {
    let mut n = 100;
    while n <= 100_000 {
        let e = grid_baseline(m, a0, n)
            .map(|(a, p)| rel(a, c_ref.0).max(rel(p, c_ref.1)))
            .unwrap_or(f64::INFINITY);
        let seconds = median_seconds(
            || {
                std::hint::black_box(grid_baseline(m, a0, n));
            },
            if n > 10_000 { 3 } else { plan.batches.min(11) },
        );
        report.baseline.push((case.to_string(), n, seconds, e));
        n *= if plan.quick { 100 } else { 10 };
    }
}

/// JKR's path and pull-off runs against its closed forms (the pull-off-only run by the model's
/// direct route, as `pulloff run` takes it).
fn jkr_case(report: &mut Report, plan: &Plan) {
    let jkr_load = State {
        force: -1.5,
        contact_radius: 1.5f64.cbrt(),
        approach: -(1.5f64.cbrt()).powi(2) / 3.0,
        meniscus_radius: None,
    };
    let a_g = 6f64.powf(-1.0 / 3.0);
    let jkr_grips = State {
        force: -5.0 / 6.0,
        contact_radius: a_g,
        approach: -3.0 * a_g * a_g,
        meniscus_radius: None,
    };
    let case = Case {
        model: "jkr",
        name: "closed form".into(),
    };
    path_and_pulloff_rows(
        report,
        plan,
        &case,
        |s, store| {
            if store {
                trace(&Jkr, s, 0.0)
            } else {
                Jkr.direct_landmarks(0.0)
            }
        },
        |t| {
            t.map(|t| {
                pulloff_error(
                    t.pulloffs.fixed_load,
                    t.pulloffs.fixed_grips,
                    (jkr_load, Some(jkr_grips)),
                )
            })
            .unwrap_or(f64::INFINITY)
        },
    );
}

/// Maugis–Dugdale at `lambda`: its path and pull-off runs against Brent's folds on its branch
/// (the slopes of load and of approach).
fn maugis_dugdale_case(report: &mut Report, plan: &Plan, lambda: f64) {
    let Ok(m) = MaugisDugdale::new(lambda) else {
        return;
    };
    let Ok(t) = trace(&m, &settings_for(1e-13, false), 0.0) else {
        return;
    };
    let a0 = t.landmarks[0].state.contact_radius;
    let state = |r: Option<(f64, f64, f64)>| {
        r.map(|(a, p, d)| State {
            force: p,
            contact_radius: a,
            approach: d,
            meniscus_radius: None,
        })
    };
    let Ok(Some(load)) = reference::maugis_dugdale_fold(&m, a0, MdSlope::Load).map(state) else {
        return;
    };
    let grips = reference::maugis_dugdale_fold(&m, a0, MdSlope::Approach)
        .ok()
        .and_then(state);
    let case = Case {
        model: "maugis_dugdale",
        name: format!("lambda = {lambda}"),
    };
    path_and_pulloff_rows(
        report,
        plan,
        &case,
        |s, _| {
            MaugisDugdale::new(lambda)
                .ok()
                .and_then(|m| trace(&m, s, 0.0).ok())
        },
        |t| {
            t.map(|t| pulloff_error(t.pulloffs.fixed_load, t.pulloffs.fixed_grips, (load, grips)))
                .unwrap_or(f64::INFINITY)
        },
    );
}

/// The 1,000 humidities of the locus bench, from 1 % to 99 %, as λ; every 50th checked against
/// the Brent reference of its fold C.
struct Humidities {
    /// λ at each humidity, the driest first (the largest λ).
    lambdas: Vec<f64>,
    /// The indices of the checked humidities.
    check: Vec<usize>,
    /// The reference (A_c, P_c) at each of them, where it exists.
    refs: Vec<Option<(f64, f64)>>,
}

impl Humidities {
    /// The ladder of the paper's sphere.
    fn new() -> Self {
        let base = conditions(0.5);
        let rhs: Vec<f64> = (0..1000).map(|i| 0.01 + 0.98 * i as f64 / 999.0).collect();
        let lambdas: Vec<f64> = rhs
            .iter()
            .filter_map(|&rh| Sweep::RelativeHumidity.derive(&base, rh).ok())
            .map(|d| d.lambda)
            .collect();
        let check: Vec<usize> = (0..lambdas.len()).step_by(50).collect();
        let refs = check
            .iter()
            .map(|&i| {
                let m = Meniscus::with_lambda(lambdas[i]).ok()?;
                reference::meniscus_fold(&m, m.zero_load().0).ok()
            })
            .collect();
        Self {
            lambdas,
            check,
            refs,
        }
    }

    /// The largest of `error(i, reference)` over the checked humidities; infinite where the
    /// reference or the value is missing.
    fn worst(&self, error: impl Fn(usize, (f64, f64)) -> Option<f64>) -> f64 {
        self.check
            .iter()
            .zip(&self.refs)
            .map(|(&i, r)| r.and_then(|r| error(i, r)).unwrap_or(f64::INFINITY))
            .fold(0.0, f64::max)
    }
}

/// The meniscus's fold locus over 1,000 humidities against the same 1,000 points as
/// one-parameter pull-off runs, at each tolerance.
fn locus_against_runs(report: &mut Report, plan: &Plan) {
    let h = Humidities::new();
    let lambdas = &h.lambdas;
    let (lo, hi) = (lambdas[lambdas.len() - 1], lambdas[0]);
    let ln_lambdas: Vec<f64> = lambdas.iter().map(|l| l.ln()).collect();
    let spec = FoldSpec {
        landmark: "C",
        condition: FoldCondition::Indicator(Slope::Load),
        ends: vec![],
    };
    let locus_at = |tol: f64| {
        let m = Meniscus::with_lambda(hi).ok()?;
        let range = (lo.ln(), hi.ln());
        fold_locus(
            &m,
            Meniscus::ln_lambda(),
            &spec,
            range,
            &ln_lambdas,
            &settings_for(tol, false),
        )
        .ok()
    };
    let locus_batches = if plan.quick { 3 } else { 11 };
    let case = Case {
        model: "meniscus",
        name: "locus, 1000 RH from 1 % to 99 %".into(),
    };
    for &tol in plan.tolerances {
        let err = match locus_at(tol) {
            Some(l) => h.worst(|i, (a, pf)| {
                let p = l.sampled[i]?;
                Some(
                    rel(p.state.contact_radius, a)
                        .max(rel(p.state.force, pf))
                        .max(rel(p.state.approach, a * a)),
                )
            }),
            None => f64::INFINITY,
        };
        let time = || {
            std::hint::black_box(locus_at(tol));
        };
        let row = case.row("locus", tol, err, locus_batches, time);
        let seconds = row.seconds;
        report.rows.push(row);
        // The same 1,000 points as one-parameter pull-off runs.
        let s = settings_for(tol, false);
        let sweep_err = h.worst(|i, (a, pf)| {
            let m = Meniscus::with_lambda(lambdas[i]).ok()?;
            let c = meniscus_trace(&m, &s)?.pulloffs.fixed_load?;
            Some(rel(c.contact_radius, a).max(rel(c.force, pf)))
        });
        let sweep_seconds = median_seconds(
            || {
                for &l in lambdas {
                    if let Ok(m) = Meniscus::with_lambda(l) {
                        let _ = std::hint::black_box(meniscus_trace(&m, &s));
                    }
                }
            },
            locus_batches,
        );
        report.locus_vs_sweep.push((
            format!("tolerance {tol:.0e}"),
            seconds,
            err,
            sweep_seconds,
            sweep_err,
        ));
    }
}

fn us(s: f64) -> String {
    format!("{:.2}", s * 1e6)
}

/// Issue 15's targets (seconds): about 35,000, 2,500 and 700,000 instructions on the bench
/// machine (callgrind counts: scripts/count_instructions.sh).
const PATH_TARGET: f64 = 5e-6;
const PULLOFF_TARGET: f64 = 0.3e-6;
const LOCUS_TARGET: f64 = 0.1e-3;

/// The targets against the measurements: for each task the fastest tolerance of the
/// ladder whose landmarks are within 1e-9, and the grid baseline's time to reach that accuracy
/// as a multiple of the pull-off run's.
pub(crate) fn targets(report: &Report) -> String {
    let at = |model: &str, case: &str, task: &str| {
        report
            .rows
            .iter()
            .filter(|r| r.model == model && r.case == case && r.task == task && r.error <= 1e-9)
            .min_by(|a, b| a.seconds.total_cmp(&b.seconds))
    };
    let verdict = |ok: bool| if ok { "met" } else { "missed" };
    let mut md = String::from(
        "| target | case | median (fastest tolerance within 1e-9) | error | verdict |\n|---|---|---|---|---|\n",
    );
    let mut cases: Vec<&str> = report
        .rows
        .iter()
        .filter(|r| r.model == "meniscus" && r.task == "path")
        .map(|r| r.case.as_str())
        .collect();
    cases.dedup();
    for case in &cases {
        if let Some(r) = at("meniscus", case, "path") {
            let ok = r.seconds <= PATH_TARGET && r.error <= 1e-9;
            md.push_str(&format!(
                "| full path A-C-D-H, C/D/H to 1e-9: <= 5 us | {case} | {} us | {:.1e} | {} ({:.2}x the target) |\n",
                us(r.seconds),
                r.error,
                verdict(ok),
                r.seconds / PATH_TARGET
            ));
        }
        if let Some(r) = at("meniscus", case, "pulloff") {
            let ok = r.seconds <= PULLOFF_TARGET && r.error <= 1e-9;
            md.push_str(&format!(
                "| pull-off only (C, D and H) to 1e-9: <= 0.3 us | {case} | {} us | {:.1e} | {} ({:.2}x the target) |\n",
                us(r.seconds),
                r.error,
                verdict(ok),
                r.seconds / PULLOFF_TARGET
            ));
            let grid = report
                .baseline
                .iter()
                .filter(|b| b.0 == *case && b.3 <= 1e-9)
                .min_by_key(|b| b.1);
            match grid {
                Some((_, n, t, e)) => md.push_str(&format!(
                    "| grid baseline >= 1000x pulloff to reach 1e-9 | {case} | {n} points, {} us | {e:.1e} | {} ({:.0}x) |\n",
                    us(*t),
                    verdict(*t >= 1000.0 * r.seconds),
                    t / r.seconds
                )),
                None => md.push_str(&format!(
                    "| grid baseline >= 1000x pulloff to reach 1e-9 | {case} | does not reach 1e-9 with {} points | {:.1e} | met (unreachable) |\n",
                    report.baseline.iter().filter(|b| b.0 == *case).map(|b| b.1).max().unwrap_or(0),
                    report.baseline.iter().filter(|b| b.0 == *case).map(|b| b.3).fold(f64::INFINITY, f64::min)
                )),
            }
        }
    }
    if let Some(r) = report
        .rows
        .iter()
        .filter(|r| r.task == "locus" && r.error <= 1e-9)
        .min_by(|a, b| a.seconds.total_cmp(&b.seconds))
    {
        md.push_str(&format!(
            "| locus of 1,000 RH to 1e-9: <= 0.1 ms | {} | {:.3} ms | {:.1e} | {} ({:.2}x the target) |\n",
            r.case,
            r.seconds * 1e3,
            r.error,
            verdict(r.seconds <= LOCUS_TARGET && r.error <= 1e-9),
            r.seconds / LOCUS_TARGET
        ));
    }
    if let Some(line) = super::fit_bench::target(&report.fits) {
        md.push_str(&line);
    }
    if let Some(line) = super::fit_bench::curve_target(&report.fits) {
        md.push_str(&line);
    }
    md
}

/// The report as Markdown.
pub(crate) fn markdown(report: &Report, header: &str) -> String {
    let mut md = format!(
        "{header}\n\n## Targets\n\n{}\n## All measurements\n\n",
        targets(report)
    );
    md.push_str("| model | case | task | tolerance | median (µs) | max rel. error |\n|---|---|---|---|---|---|\n");
    for r in &report.rows {
        md.push_str(&format!(
            "| {} | {} | {} | {:.0e} | {} | {:.1e} |\n",
            r.model,
            r.case,
            r.task,
            r.tolerance,
            us(r.seconds),
            r.error
        ));
    }
    md.push_str("\nGrid baseline (meniscus fold C: n contact radii, a solve each, parabola at the minimum):\n\n| case | grid points | median (µs) | max rel. error |\n|---|---|---|---|\n");
    for (case, n, s, e) in &report.baseline {
        md.push_str(&format!("| {case} | {n} | {} | {e:.1e} |\n", us(*s)));
    }
    md.push_str("\nLocus of 1,000 humidities by fold continuation against 1,000 one-parameter pull-off runs:\n\n| | locus (ms) | locus error | runs (ms) | runs error | runs / locus |\n|---|---|---|---|---|---|\n");
    for (case, ls, le, ss, se) in &report.locus_vs_sweep {
        md.push_str(&format!(
            "| {case} | {:.3} | {le:.1e} | {:.3} | {se:.1e} | {:.1} |\n",
            ls * 1e3,
            ss * 1e3,
            ss / ls
        ));
    }
    md.push_str(&super::fit_bench::markdown(&report.fits));
    md
}

/// The report as a CSV table.
pub(crate) fn table(report: &Report) -> Table {
    Table {
        columns: vec![
            "tolerance".into(),
            "median_seconds".into(),
            "max_relative_error".into(),
        ],
        label: Some("model/case/task"),
        rows: report
            .rows
            .iter()
            .map(|r| {
                (
                    format!("{}/{}/{}", r.model, r.case.replace(',', ";"), r.task),
                    vec![
                        Some(r.tolerance),
                        Some(r.seconds),
                        r.error.is_finite().then_some(r.error),
                    ],
                )
            })
            .chain(report.baseline.iter().map(|(case, n, s, e)| {
                (
                    format!("meniscus/{case}/grid {n}"),
                    vec![None, Some(*s), e.is_finite().then_some(*e)],
                )
            }))
            .chain(report.fits.iter().map(|f| {
                (
                    format!("{}/fit {} points", f.case.replace(',', ";"), f.points),
                    vec![
                        None,
                        Some(f.seconds),
                        f.error.is_finite().then_some(f.error),
                    ],
                )
            }))
            .collect(),
    }
}

/// The work-precision plot: log error against log time, one series per (model, case, task).
pub(crate) fn figure(report: &Report) -> Figure {
    let mut panel = Panel {
        x_label: "median time (µs)".into(),
        y_label: "max relative error".into(),
        log_x: true,
        log_y: true,
        ..Panel::default()
    };
    let mut keys: Vec<(&str, &str, &str)> = Vec::new();
    for r in &report.rows {
        let k = (r.model, r.case.as_str(), r.task);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    // One hue per (model, case); the pull-off-only run dashed beside its path.
    let mut cases_seen: Vec<(&str, &str)> = Vec::new();
    for (model, case, task) in keys.iter() {
        if !cases_seen.contains(&(*model, *case)) {
            cases_seen.push((*model, *case));
        }
        let i = cases_seen
            .iter()
            .position(|c| *c == (*model, *case))
            .unwrap_or(0);
        let pts: Vec<(f64, f64)> = report
            .rows
            .iter()
            .filter(|r| (r.model, r.case.as_str(), r.task) == (*model, *case, *task))
            .filter(|r| r.error.is_finite())
            .map(|r| (r.seconds * 1e6, r.error.max(1e-17)))
            .collect();
        panel.series.push(Series {
            label: Some(format!("{model} {case} {task}")),
            points: pts,
            color: plot::distinct_color(i),
            dashed: *task == "pulloff",
            width: 2,
        });
    }
    let mut cases: Vec<&str> = report.baseline.iter().map(|b| b.0.as_str()).collect();
    cases.dedup();
    for case in cases {
        let i = cases_seen
            .iter()
            .position(|c| *c == ("meniscus", case))
            .unwrap_or(0);
        panel.series.push(Series {
            label: Some(format!("grid baseline, meniscus {case}")),
            points: report
                .baseline
                .iter()
                .filter(|b| b.0 == case && b.3.is_finite())
                .map(|b| (b.2 * 1e6, b.3.max(1e-17)))
                .collect(),
            color: plot::distinct_color(i),
            dashed: true,
            width: 1,
        });
    }
    Figure {
        file: "work_precision.svg".into(),
        title: "pulloff: work against precision".into(),
        panels: vec![panel],
        width: 1100,
        panel_height: 800,
    }
}

/// Today's date (UTC) as YYYY-MM-DD.
pub(crate) fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

/// The CPU model, from /proc/cpuinfo where there is one.
pub(crate) fn machine() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "an unknown CPU".into())
}
