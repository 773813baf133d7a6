//! One engine operation, N times, for instruction counts (callgrind) and timing:
//!
//!     cargo run --release --example ops -- OP RH N
//!
//! OP is `path` (the full path A→C→D→H, every point stored, C/D/H located), `pulloff` (the
//! pull-off values only), `cycle` (the whole force-curve cycle under one spring of a tenth of the
//! bridge's slope 2πRp*, from the trigger 2|F_C|; its error is the adhesion force's) or `locus`
//! (the fixed-load pull-off at 1,000 humidities from 1 % to 99 % by fold continuation; RH
//! ignored). The sphere is R = 50 nm, E = 1 GPa, ν = 0.3 in water at
//! 300 K; the model is built inside the loop. The last line printed is the largest relative error
//! of the landmarks against an independent reference (Brent on dP/dA = 0 for C, the closed forms
//! for D and H).

use std::f64::consts::PI;
use std::process::ExitCode;

use pulloff::continuation::{FoldCondition, Record, Settings};
use pulloff::models::meniscus::{Geometry, Meniscus, Slope};
use pulloff::models::path::{path_run, trace};
use pulloff::models::{fold_locus, FoldSpec};
use pulloff::models::{Conditions, PathRequest, Trace};

#[path = "../src/cli/reference.rs"]
mod reference;

fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        a.abs()
    } else {
        (a - b).abs() / b.abs()
    }
}

/// Largest relative error of C, D and H (Maugis units) against the references at `lambda`.
fn landmark_error(t: &Trace, lambda: f64) -> f64 {
    let Ok(m) = Meniscus::with_lambda(lambda) else {
        return f64::INFINITY;
    };
    let Ok((a_ref, p_ref)) = reference::meniscus_fold(&m, m.zero_load().0) else {
        return f64::INFINITY;
    };
    let get = |l: &str| t.landmark(l).map(|l| l.state);
    let (Some(c), Some(d), Some(h)) = (get("C"), get("D"), get("H")) else {
        return f64::INFINITY;
    };
    let zbar = 2.0 / (PI * lambda);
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

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(op), Some(rh), Some(n)) = (
        args.first(),
        args.get(1).and_then(|s| s.parse::<f64>().ok()),
        args.get(2).and_then(|s| s.parse::<usize>().ok()),
    ) else {
        eprintln!("usage: ops path|pulloff|cycle|locus RH N");
        return ExitCode::from(2);
    };
    let conditions = Conditions::paper_sphere(rh);
    let Ok(derived) = conditions.derive() else {
        eprintln!("RH = {rh} is not a valid humidity");
        return ExitCode::from(2);
    };
    let lambda = derived.lambda;
    let error = match op.as_str() {
        "path" | "pulloff" => {
            let path = op == "path";
            let settings = Settings {
                record: if path {
                    Record::Points
                } else {
                    Record::EventsOnly
                },
                ..Settings::default()
            };
            let mut last = None;
            for _ in 0..n {
                let m = Meniscus::new(&derived, Geometry::Paraboloid).ok();
                last = m.and_then(|m| {
                    if path {
                        trace(&m, &settings, 0.0).ok()
                    } else {
                        m.direct_landmarks(&settings, 0.0)
                            .or_else(|| trace(&m, &settings, 0.0).ok())
                    }
                });
                std::hint::black_box(&last);
            }
            last.map_or(f64::INFINITY, |t| landmark_error(&t, lambda))
        }
        "cycle" => {
            let Ok(m) = Meniscus::new(&derived, Geometry::Paraboloid) else {
                return ExitCode::from(2);
            };
            let Ok((_, p_ref)) = reference::meniscus_fold(&m, m.zero_load().0) else {
                return ExitCode::from(2);
            };
            let request = PathRequest {
                settings: Settings::default(),
                start_force: 2.0 * p_ref.abs() * derived.units.force,
                springs: vec![0.2 * PI * derived.radius * derived.laplace_pressure],
                cycle: true,
            };
            let mut last = None;
            for _ in 0..n {
                let m = Meniscus::new(&derived, Geometry::Paraboloid).ok();
                last = m.and_then(|m| {
                    path_run(&m, &derived, &request, Record::EventsOnly, Vec::new()).ok()
                });
                std::hint::black_box(&last);
            }
            last.and_then(|run| run.force_curves.first().map(|f| f.adhesion_force))
                .map_or(f64::INFINITY, |f| rel(f / derived.units.force, p_ref))
        }
        "locus" => {
            let lambdas: Vec<f64> = (0..1000)
                .filter_map(|i| {
                    let rh = 0.01 + 0.98 * i as f64 / 999.0;
                    Conditions::paper_sphere(rh).derive().ok().map(|d| d.lambda)
                })
                .collect();
            let (lo, hi) = (lambdas[lambdas.len() - 1], lambdas[0]);
            let settings = Settings {
                record: Record::EventsOnly,
                ..Settings::default()
            };
            let spec = FoldSpec {
                landmark: "C",
                condition: FoldCondition::Indicator(Slope::Load),
                ends: vec![],
            };
            let ln: Vec<f64> = lambdas.iter().map(|l| l.ln()).collect();
            let mut last = None;
            for _ in 0..n {
                let m = Meniscus::with_lambda(lambdas[0]).ok();
                last = m.and_then(|m| {
                    let range = (lo.ln(), hi.ln());
                    fold_locus(&m, Meniscus::ln_lambda(), &spec, range, &ln, &settings).ok()
                });
                std::hint::black_box(&last);
            }
            // Every 50th point against a one-parameter Brent fold solve.
            match last {
                Some(l) => l
                    .sampled
                    .iter()
                    .step_by(50)
                    .map(|p| {
                        let Some(p) = p else { return f64::INFINITY };
                        let r = Meniscus::with_lambda(p.parameter.exp())
                            .ok()
                            .and_then(|m| reference::meniscus_fold(&m, m.zero_load().0).ok());
                        r.map_or(f64::INFINITY, |(_, p_ref)| rel(p.state.force, p_ref))
                    })
                    .fold(0.0, f64::max),
                None => f64::INFINITY,
            }
        }
        other => {
            eprintln!("unknown operation {other}: path, pulloff, cycle or locus");
            return ExitCode::from(2);
        }
    };
    println!("{op} at RH = {rh} (lambda = {lambda:.6}), {n} times");
    println!("largest relative error against the reference: {error:.3e}");
    ExitCode::SUCCESS
}
