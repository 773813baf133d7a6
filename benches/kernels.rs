//! Criterion benches of the hot kernels: the gap function, one model evaluation, a traced
//! meniscus path, a pull-off-only run and a fold solved at fixed λ. `pulloff bench` measures
//! speed against error; these track the kernels' cost from change to change.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::vector;
use pulloff::continuation::{FoldCondition, FoldCurve, Record, Settings, Shortcuts, Stats};
use pulloff::models::gap::hertz_gap;
use pulloff::models::meniscus::{Meniscus, MeniscusChart, Slope};
use pulloff::models::path::trace;

fn kernels(c: &mut Criterion) {
    c.bench_function("hertz_gap (atan2 form)", |b| {
        b.iter(|| hertz_gap(black_box(0.7), black_box(1.3)))
    });
    c.bench_function("hertz_gap (series form)", |b| {
        b.iter(|| hertz_gap(black_box(2.0), black_box(0.3)))
    });
    let m = Meniscus::with_lambda(0.712).unwrap();
    let x = vector![-2.0, 0.46, 0.21, 1.39];
    c.bench_function("meniscus evaluate (G and J)", |b| {
        b.iter(|| Shortcuts::evaluate(&m, MeniscusChart::Contact, black_box(&x)))
    });
    let path = Settings::default();
    c.bench_function("meniscus path A-C-D-H, RH 50 %", |b| {
        b.iter(|| {
            trace(
                &Meniscus::with_lambda(black_box(0.712)).unwrap(),
                &path,
                0.0,
            )
        })
    });
    let quick = Settings {
        record: Record::EventsOnly,
        ..Settings::default()
    };
    let _ = m.direct_landmarks(&quick, 0.0);
    c.bench_function("meniscus pull-off only (direct), RH 50 %", |b| {
        b.iter(|| {
            Meniscus::with_lambda(black_box(0.712))
                .unwrap()
                .direct_landmarks(&quick, 0.0)
        })
    });
    let curve = FoldCurve::new(
        &m,
        Meniscus::ln_lambda(),
        MeniscusChart::Contact,
        FoldCondition::Indicator(Slope::Load),
        1.0,
        vec![],
    );
    let guess = vector![-2.08, 0.46, 0.21, 1.39];
    c.bench_function("fold at fixed lambda (Newton on [G; dP/dDelta])", |b| {
        b.iter(|| {
            let mut stats = Stats::default();
            curve.fold_at(black_box(&guess), 0.712f64.ln(), &path, &mut stats)
        })
    });
}

criterion_group!(benches, kernels);
criterion_main!(benches);
