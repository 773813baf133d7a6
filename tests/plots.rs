//! Every plot of every shipped scene, rendered in memory: non-empty, with the series it asks for.

use std::path::Path;

use pulloff::report::{self, plot::svg_texts};
use pulloff::scene::{self, Plot};

#[test]
fn every_plot_shows_its_series() {
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut checked = 0;
    for entry in std::fs::read_dir(&configs).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let s = scene::load(&path).unwrap();
        let records = report::collect(&s, &mut || {});
        let failures = records.iter().filter(|r| r.result.is_err()).count();
        assert_eq!(failures, 0, "{}", s.name);
        let plots = report::render_plots(&s, &records).unwrap();
        assert_eq!(plots.len(), s.plots.len());
        for (plot, (file, svg)) in s.plots.iter().zip(&plots) {
            assert_eq!(plot.file(), file);
            assert!(
                svg.len() > 5_000 && svg.contains("<polyline"),
                "{file} is empty"
            );
            let texts = svg_texts(svg);
            let mut expected: Vec<String> = Vec::new();
            let main = s.models[0].label();
            match plot {
                Plot::Path {
                    fixed_load_locus,
                    fixed_grips_locus,
                    ..
                } => {
                    for rh in &s.humidities {
                        expected.push(format!("{main}, RH = {}", report::percent(*rh)));
                    }
                    for m in &s.models[1..] {
                        expected.push(m.label());
                    }
                    if *fixed_load_locus {
                        expected.push("fixed-load pull-off locus (C)".into());
                        expected.push("C".into());
                    }
                    if *fixed_grips_locus {
                        expected.push("fixed-grips pull-off locus (H)".into());
                        expected.push("H".into());
                    }
                }
                Plot::Pulloff {
                    panels, parameter, ..
                } => {
                    assert!(!panels.is_empty());
                    for m in &s.models {
                        let label = m.label();
                        assert!(
                            texts.iter().any(|t| t.starts_with(&label)),
                            "{file}: no series of {label}: {texts:?}"
                        );
                    }
                    expected.push(
                        match parameter {
                            Some(pulloff::models::Sweep::Stiffness) => "spring stiffness k (N/m)",
                            _ => "relative humidity RH (%)",
                        }
                        .into(),
                    );
                }
                Plot::ForceCurve {
                    stiffness,
                    relative_humidity,
                    ..
                } => {
                    // Each model's retract under each spring with its loop energy, the main
                    // model's approach, and its snap-off marked.
                    for k in stiffness {
                        for m in &s.models {
                            let retract = format!(
                                "{}, k = {k} N/m, RH = {}: retract; ",
                                m.label(),
                                report::percent(*relative_humidity)
                            );
                            assert!(
                                texts.iter().any(|t| t.starts_with(&retract)),
                                "{file}: no {retract:?} in {texts:?}"
                            );
                        }
                    }
                    expected.push(format!("{main}: approach"));
                    assert!(texts.iter().any(|t| t.starts_with("snap-off (")), "{file}");
                    expected.push("piezo position Z = δ + F/k (nm)".into());
                }
                Plot::Profile { film_line, .. } => {
                    for rh in &s.humidities {
                        expected.push(format!("{main}, RH = {}", report::percent(*rh)));
                    }
                    for m in &s.models[1..] {
                        expected.push(format!("{} limit", m.label()));
                    }
                    if film_line.is_some() {
                        assert!(texts.iter().any(|t| t.starts_with("water film h_m")));
                    }
                    expected.push("radius r (nm)".into());
                }
                Plot::Fit { .. } => {
                    // The data, each model's fitted curve with its parameters, the residuals.
                    assert!(texts.iter().any(|t| t.starts_with("data (")), "{file}");
                    for m in &s.models {
                        let label = format!("{}: θ = ", m.label());
                        assert!(
                            texts.iter().any(|t| t.starts_with(&label)),
                            "{file}: no fit of {label}: {texts:?}"
                        );
                    }
                    expected.push("residual (y − f)/σ".into());
                }
            }
            for e in &expected {
                assert!(
                    texts.iter().any(|t| t == e),
                    "{file}: missing {e:?} in {texts:?}"
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 7, "{checked} plots checked");
}

/// Any finite data and range is drawn, and quickly: no overflow of a width, a pad or a tick
/// (a range of 1e300 once hung at 100 % CPU), whatever validation lets through.
#[test]
fn any_finite_range_or_data_is_drawn_without_a_hang() {
    use pulloff::report::plot::{render_svg, Figure, Panel, Series};
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let big = f64::MAX;
        let datas = [
            vec![(0.0, 0.0), (1.0, 1.0)],
            vec![(1e-300, 1e-300), (2e-300, 3e-300)],
            vec![(big, big), (-big, -big)],
            vec![(1.0, 1.0), (1.0 + 1e-15, 1.0)],
            vec![(5e-324, 1e300), (1e300, 5e-324)],
            vec![(f64::NAN, 1.0), (f64::INFINITY, 2.0), (3.0, 4.0)],
        ];
        let ranges = [
            None,
            Some((0.0, 1e300)),
            Some((-big, big)),
            Some((1.0, 1.0 + 1e-15)),
            Some((0.0, 1e-300)),
            Some((1e24, 1e24 * (1.0 + 1e-9))),
            Some((2.0, 1.0)),
        ];
        for data in &datas {
            for range in ranges {
                for log in [false, true] {
                    let figure = Figure {
                        file: "t.svg".into(),
                        title: "t".into(),
                        panels: vec![Panel {
                            x_label: "x".into(),
                            y_label: "y".into(),
                            series: vec![Series {
                                label: Some("s".into()),
                                points: data.clone(),
                                color: plotters::style::RGBColor(0, 0, 0),
                                dashed: log,
                                width: 2,
                            }],
                            x_range: range,
                            y_range: range,
                            log_x: log,
                            log_y: log,
                            ..Panel::default()
                        }],
                        width: 600,
                        panel_height: 400,
                    };
                    let svg = render_svg(&figure).unwrap();
                    assert!(svg.trim_end().ends_with("</svg>"));
                }
            }
        }
        send.send(()).unwrap();
    });
    receive
        .recv_timeout(std::time::Duration::from_secs(60))
        .expect("every figure drawn within a minute (a hang otherwise)");
}
