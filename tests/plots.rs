//! Every plot of every shipped scene, rendered in memory: non-empty, with the series it asks for.

use std::path::Path;

use pulloff::report;

/// The scene's plots as `pulloff run` writes them (file name, SVG), in the scene's order.
fn svgs(s: &pulloff::scene::Scene) -> Vec<(String, String)> {
    report::in_memory(s)
        .unwrap()
        .into_iter()
        .filter(|(name, _)| name.ends_with(".svg"))
        .map(|(name, bytes)| (name, String::from_utf8(bytes).unwrap()))
        .collect()
}

/// The texts of an SVG's `<text>` elements, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}
use pulloff::scene::{self, Plot};

/// Whether `study` fits whole force curves.
fn curve_fit(study: &scene::Study) -> bool {
    use pulloff::models::fit::{Observable, SpringQuantity};
    matches!(
        study,
        scene::Study::Fit(f) if matches!(
            f.observable,
            Observable::Spring { quantity: SpringQuantity::ForceCurve, .. }
        )
    )
}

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
        let plots = svgs(&s);
        assert_eq!(plots.len(), s.plots.len());
        for (plot, (file, svg)) in s.plots.iter().zip(&plots) {
            assert_eq!(plot.file(), file);
            assert!(
                svg.len() > 5_000 && svg.contains("<polyline"),
                "{file} is empty"
            );
            let texts = svg_texts(svg);
            let mut expected: Vec<String> = Vec::new();
            let main = s.models[0].name();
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
                        expected.push(m.name());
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
                        let label = m.name();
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
                                m.name(),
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
                        expected.push(format!("{} limit", m.name()));
                    }
                    if film_line.is_some() {
                        assert!(texts.iter().any(|t| t.starts_with("water film h_m")));
                    }
                    expected.push("radius r (nm)".into());
                }
                Plot::Fit { study, .. } if curve_fit(&s.studies[*study]) => {
                    // The curves' data, each model's fitted cycle with its parameters, the
                    // residuals (distances to the cycle).
                    assert!(texts.iter().any(|t| t == "data, approach"), "{file}");
                    assert!(
                        texts.iter().any(|t| t.starts_with("data, retract; ")),
                        "{file}"
                    );
                    for m in &s.models {
                        let label = format!("{}: contact_angle_deg = ", m.name());
                        assert!(
                            texts.iter().any(|t| t.starts_with(&label)),
                            "{file}: no fit of {label}: {texts:?}"
                        );
                    }
                    expected.push("residual: distance to the model (nN)".into());
                }
                Plot::Fit { .. } => {
                    // The data, each model's fitted curve with its parameters, the residuals.
                    assert!(texts.iter().any(|t| t.starts_with("data (")), "{file}");
                    for m in &s.models {
                        let label = format!("{}: θ = ", m.name());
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

/// The stroke colours of an SVG's polylines, in drawing order, with their point counts.
fn polylines(svg: &str) -> Vec<(String, usize)> {
    svg.split("<polyline")
        .skip(1)
        .filter_map(|p| {
            let tag = &p[..p.find("/>")?];
            let stroke = tag
                .split("stroke=\"")
                .nth(1)?
                .split('"')
                .next()?
                .to_string();
            let points = tag.split("points=\"").nth(1)?.split('"').next()?;
            Some((stroke, points.split_whitespace().count()))
        })
        .collect()
}

/// The (text, x, y) of an SVG's `<text>` elements.
fn text_positions(svg: &str) -> Vec<(String, i32, i32)> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let attr = |name: &str| -> Option<i32> {
                t.split(&format!(" {name}=\""))
                    .nth(1)?
                    .split('"')
                    .next()?
                    .parse()
                    .ok()
            };
            let body = &t[t.find('>')? + 1..];
            let text = body[..body.find("</text>")?].trim().to_string();
            Some((text, attr("x")?, attr("y")?))
        })
        .collect()
}

fn one_panel(series: Vec<pulloff::report::plot::Series>) -> pulloff::report::plot::Figure {
    use pulloff::report::plot::{Figure, Panel};
    Figure {
        file: "t.svg".into(),
        title: "t".into(),
        panels: vec![Panel {
            x_label: "x".into(),
            y_label: "y".into(),
            series,
            ..Panel::default()
        }],
        width: 800,
        panel_height: 500,
    }
}

/// Issue 24.1: every curve of a plot its own colour, however many (40 springs: 40 colours).
#[test]
fn forty_curves_get_forty_colours() {
    use pulloff::report::plot::{distinct_color, render_svg, Series};
    let series = (0..40)
        .map(|i| Series {
            label: Some(format!("k = {i} N/m")),
            points: (0..20).map(|j| (j as f64, (i * j) as f64)).collect(),
            color: distinct_color(i),
            dashed: false,
            width: 2,
        })
        .collect();
    let svg = render_svg(&one_panel(series)).unwrap();
    let mut colours: Vec<String> = polylines(&svg)
        .into_iter()
        .filter(|(_, n)| *n == 20)
        .map(|(c, _)| c)
        .collect();
    assert_eq!(colours.len(), 40);
    colours.sort();
    colours.dedup();
    assert_eq!(colours.len(), 40, "{colours:?}");
    // And well apart, not merely different in a last bit: each pair at least 35 apart in RGB,
    // none too light to see on white.
    let rgb = |i| {
        let c = distinct_color(i);
        [c.0 as f64, c.1 as f64, c.2 as f64]
    };
    for i in 0..40 {
        for j in 0..i {
            let d = (0..3)
                .map(|k| (rgb(i)[k] - rgb(j)[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(d >= 35.0, "colours {i} and {j} are {d:.1} apart");
        }
        let c = rgb(i);
        assert!(0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2] <= 200.0, "{c:?}");
    }
}

/// Issue 24.2: a humidity family of 17 curves, neighbours clearly apart (not 17 greys).
#[test]
fn a_family_of_seventeen_is_distinguishable() {
    use pulloff::report::plot::family_color;
    let n = 17;
    let c: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let c = family_color(i, n);
            [c.0 as f64, c.1 as f64, c.2 as f64]
        })
        .collect();
    // CIELAB (D65) for a distance that follows what the eye sees.
    let lab = |c: &[f64; 3]| {
        let lin = |u: f64| {
            let u = u / 255.0;
            if u <= 0.04045 {
                u / 12.92
            } else {
                ((u + 0.055) / 1.055).powf(2.4)
            }
        };
        let (r, g, b) = (lin(c[0]), lin(c[1]), lin(c[2]));
        let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
        let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
        let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
        let f = |t: f64| {
            if t > 0.008856 {
                t.cbrt()
            } else {
                7.787 * t + 16.0 / 116.0
            }
        };
        [
            116.0 * f(y) - 16.0,
            500.0 * (f(x) - f(y)),
            200.0 * (f(y) - f(z)),
        ]
    };
    // Neighbours at least ΔE = 6 apart (the old greys were 3.3 apart; 2.3 is barely visible).
    for w in c.windows(2) {
        let (a, b) = (lab(&w[0]), lab(&w[1]));
        let d = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
        assert!(
            d >= 6.0,
            "neighbours {:?} and {:?} are ΔE {d:.1} apart",
            w[0],
            w[1]
        );
    }
    // None so light it vanishes on white, none a grey (the channels differ).
    for x in &c {
        let luma = 0.299 * x[0] + 0.587 * x[1] + 0.114 * x[2];
        assert!(luma < 200.0, "{x:?}");
        let spread =
            x.iter().copied().fold(0.0, f64::max) - x.iter().copied().fold(255.0, f64::min);
        assert!(spread > 60.0, "{x:?} is a grey");
    }
}

/// Issue 24.4: a missing value breaks the polyline: two pieces, none across the gap.
#[test]
fn a_missing_value_breaks_the_line() {
    use pulloff::report::plot::{render_svg, Series};
    let nan = f64::NAN;
    let series = vec![Series {
        label: None,
        points: vec![
            (0.0, 0.0),
            (1.0, 1.0),
            (2.0, 2.0),
            (nan, nan),
            (3.0, 0.0),
            (4.0, 1.0),
        ],
        color: plotters::style::RGBColor(200, 0, 0),
        dashed: false,
        width: 2,
    }];
    let svg = render_svg(&one_panel(series)).unwrap();
    let mut pieces: Vec<usize> = polylines(&svg)
        .into_iter()
        .filter(|(c, _)| c == "#C80000")
        .map(|(_, n)| n)
        .collect();
    pieces.sort();
    assert_eq!(pieces, vec![2, 3]);
}

/// Issue 24.5: marker labels at (nearly) the same pixel are moved apart, and the same label
/// twice at one place is written once.
#[test]
fn labels_at_one_place_do_not_overlap() {
    use pulloff::report::plot::{render_svg, Marker};
    let mut figure = one_panel(vec![pulloff::report::plot::Series {
        label: None,
        points: vec![(-10.0, -10.0), (10.0, 10.0)],
        color: plotters::style::RGBColor(0, 0, 0),
        dashed: false,
        width: 1,
    }]);
    let marker = |x: f64, label: &str| Marker {
        x,
        y: 0.0,
        label: label.into(),
        color: plotters::style::RGBColor(0, 0, 0),
        ring: false,
    };
    figure.panels[0].markers = vec![
        marker(0.0, "A"),
        marker(0.001, "D"),
        marker(0.0, "H"),
        marker(0.002, "D"),
    ];
    let svg = render_svg(&figure).unwrap();
    let labels: Vec<_> = text_positions(&svg)
        .into_iter()
        .filter(|(t, _, _)| ["A", "D", "H"].contains(&t.as_str()))
        .collect();
    assert_eq!(labels.len(), 3, "{labels:?}");
    for (i, a) in labels.iter().enumerate() {
        for b in &labels[..i] {
            // One-letter labels of 14 px: apart by a letter's width or a line's height.
            assert!(
                (a.1 - b.1).abs() >= 10 || (a.2 - b.2).abs() >= 16,
                "{a:?} overlaps {b:?}"
            );
        }
    }
}

/// Issue 24.3: in Fig. 5 the meniscus model's curves are drawn over the compared models'
/// (Maugis–Dugdale and DMT coincide with it at high humidity), which are wider so that they
/// show beside it.
#[test]
fn the_main_model_is_drawn_on_top_of_the_pulloff_plot() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/fig5.json");
    let s = scene::load(&path).unwrap();
    let records = report::collect(&s, &mut || {});
    let view = report::View::new(&s, &records);
    let figure = report::figures::figure(&s, &s.plots[0], &view).unwrap();
    let panel = &figure.panels[0];
    let main = s.models[0].name();
    let mains = panel
        .series
        .iter()
        .take_while(|x| x.label.as_deref().is_some_and(|l| l.starts_with(&main)))
        .count();
    assert_eq!(mains, 2, "solid and dashed parts");
    assert_eq!(panel.on_top, mains);
    for x in &panel.series[mains..] {
        assert!(x.width > panel.series[0].width, "{:?}", x.label);
    }
    // In the SVG: the solid main curve (one long polyline) comes again after every dash of
    // the compared models' curves that is not in the legend (drawn last, 3 dashes each).
    let (_, svg) = &svgs(&s)[0];
    let lines = polylines(svg);
    let ink = "#14141E";
    let last_main = lines
        .iter()
        .rposition(|(c, n)| c == ink && *n > 10)
        .unwrap();
    let legend_start = lines.len() - 3 * panel.series.len();
    let last_compare = lines[..legend_start]
        .iter()
        .rposition(|(c, _)| c != ink && c != "#000000")
        .unwrap();
    assert!(last_main > last_compare, "{last_main} ≤ {last_compare}");
}

/// Issue 24.3: in the AFM force curves Maugis–Dugdale's retract coincides with the meniscus
/// model's in three of the four panels; the meniscus model's is drawn over it, and the
/// compared retracts are wider so that both show.
#[test]
fn the_main_model_is_drawn_on_top_of_the_force_curves() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/afm.json");
    let s = scene::load(&path).unwrap();
    let records = report::collect(&s, &mut || {});
    let view = report::View::new(&s, &records);
    let plot = s
        .plots
        .iter()
        .find(|p| matches!(p, Plot::ForceCurve { .. }))
        .unwrap();
    let figure = report::figures::figure(&s, plot, &view).unwrap();
    let main = s.models[0].name();
    assert_eq!(figure.panels.len(), 4);
    for panel in &figure.panels {
        let is_main = |x: &pulloff::report::plot::Series| {
            x.label.as_deref().is_some_and(|l| l.starts_with(&main))
        };
        assert_eq!(panel.on_top, 2, "retract and approach");
        assert!(panel.series[..2].iter().all(is_main));
        assert!(!panel.series[2..].iter().any(is_main));
        for x in panel.series[2..].iter().filter(|x| !x.dashed) {
            assert!(x.width > panel.series[0].width, "{:?}", x.label);
        }
    }
}
