//! Reports: results.json, one CSV per traced path or profile, and the SVG plots a scene asks for.

pub mod csv;
pub mod output_set;
pub mod plot;
pub mod results;
mod write;

pub use output_set::{Committed, OutputError, OutputSet, Staging};
pub use write::write_atomic;

use std::path::Path;

use plotters::style::RGBColor;

use crate::models::locus::Sweep;
use crate::models::{ModelKind, SiState};
use crate::scene::file::PanelFile;
use crate::scene::{Outcome, Plot, PulloffRecord, Quantity, Scene};
use plot::{Figure, Marker, Panel, Series};
use results::ResultsJson;

const NANO: f64 = 1e9;

/// The name of a model in legends.
pub fn model_label(kind: ModelKind) -> &'static str {
    match kind {
        ModelKind::Meniscus => "meniscus model",
        ModelKind::Jkr => "JKR",
        ModelKind::Dmt => "DMT",
        ModelKind::Bradley => "Bradley",
        ModelKind::MaugisDugdale => "Maugis-Dugdale",
        ModelKind::Grobelny => "Grobelny et al.",
    }
}

fn model_color(kind: ModelKind) -> RGBColor {
    match kind {
        ModelKind::Jkr => plot::JKR_BLUE,
        ModelKind::Dmt => plot::DMT_RED,
        ModelKind::Bradley => plot::BRADLEY_GREEN,
        ModelKind::MaugisDugdale => plot::MD_PURPLE,
        ModelKind::Grobelny => plot::GROBELNY_ORANGE,
        ModelKind::Meniscus => plot::family_color(0, 1),
    }
}

/// A relative humidity in legends ("35 %").
pub fn percent(rh: f64) -> String {
    let p = rh * 100.0;
    let s = format!("{p:.3}");
    format!("{} %", s.trim_end_matches('0').trim_end_matches('.'))
}

/// A quantity in display units (nN, nm) and its axis label.
fn display(q: Quantity, s: &SiState) -> Option<f64> {
    Some(match q {
        Quantity::Force => s.force * NANO,
        Quantity::ContactRadius => s.contact_radius * NANO,
        Quantity::Approach => s.approach * NANO,
        Quantity::MeniscusRadius => s.meniscus_radius? * NANO,
    })
}

fn axis_label(q: Quantity) -> &'static str {
    match q {
        Quantity::Force => "applied load F (nN)",
        Quantity::ContactRadius => "contact radius a (nm)",
        Quantity::Approach => "approach δ (nm)",
        Quantity::MeniscusRadius => "meniscus radius a₁ (nm)",
    }
}

/// The figure of a path plot.
pub fn path_figure(scene: &Scene, plot: &Plot, outcome: &Outcome) -> Option<Figure> {
    let Plot::Path {
        x,
        y,
        file,
        title,
        fixed_load_locus,
        fixed_grips_locus,
        x_range,
        y_range,
        ..
    } = plot
    else {
        return None;
    };
    let main = scene.models[0].kind;
    let point = |s: &SiState| Some((display(*x, s)?, display(*y, s)?));
    let mut panel = Panel {
        x_label: axis_label(*x).into(),
        y_label: axis_label(*y).into(),
        x_range: x_range.map(|r| (r[0] * NANO, r[1] * NANO)),
        y_range: y_range.map(|r| (r[0] * NANO, r[1] * NANO)),
        ..Panel::default()
    };
    let mains: Vec<_> = outcome.paths.iter().filter(|p| p.model == main).collect();
    for (i, p) in mains.iter().enumerate() {
        panel.series.push(Series {
            label: Some(format!(
                "{}, RH = {}",
                model_label(main),
                percent(p.relative_humidity)
            )),
            points: p.points.iter().filter_map(|q| point(&q.state)).collect(),
            color: plot::family_color(i, mains.len()),
            dashed: false,
            width: 2,
        });
        for l in &p.landmarks {
            if let Some((mx, my)) = point(&l.state) {
                panel.markers.push(Marker {
                    x: mx,
                    y: my,
                    label: if i == 0 {
                        l.label.to_string()
                    } else {
                        String::new()
                    },
                    color: plot::family_color(i, mains.len()),
                    ring: false,
                });
            }
        }
    }
    let mut labelled = Vec::new();
    for p in outcome.paths.iter().filter(|p| p.model != main) {
        let first = !labelled.contains(&p.model);
        labelled.push(p.model);
        panel.series.push(Series {
            label: first.then(|| model_label(p.model).to_string()),
            points: p.points.iter().filter_map(|q| point(&q.state)).collect(),
            color: model_color(p.model),
            dashed: true,
            width: 2,
        });
        for l in p.landmarks.iter().filter(|l| l.label != "A") {
            if let Some((mx, my)) = point(&l.state) {
                panel.markers.push(Marker {
                    x: mx,
                    y: my,
                    label: if first {
                        l.label.to_string()
                    } else {
                        String::new()
                    },
                    color: model_color(p.model),
                    ring: true,
                });
            }
        }
    }
    let locus = |pick: fn(&PulloffRecord) -> Option<SiState>, label: &str| Series {
        label: Some(label.to_string()),
        points: outcome
            .loci
            .iter()
            .filter_map(|r| point(&pick(r)?))
            .collect(),
        color: plot::LOCUS_GREY,
        dashed: false,
        width: 3,
    };
    if *fixed_load_locus {
        panel
            .series
            .push(locus(|r| r.fixed_load, "fixed-load pull-off locus (C)"));
    }
    if *fixed_grips_locus {
        panel
            .series
            .push(locus(|r| r.fixed_grips, "fixed-grips pull-off locus (H)"));
    }
    Some(Figure {
        file: file.clone(),
        title: title.clone(),
        panels: vec![panel],
        width: 1000,
        panel_height: 720,
    })
}

/// A value read off a pull-off record for a curve.
type Pick = fn(&PulloffRecord) -> Option<f64>;

/// The figure of a pull-off plot: one panel each against RH.
pub fn pulloff_figure(scene: &Scene, plot: &Plot, outcome: &Outcome) -> Option<Figure> {
    let Plot::Pulloff {
        file,
        title,
        panels,
        film_threshold,
    } = plot
    else {
        return None;
    };
    let main = scene.models[0].kind;
    // One parameter per plot: that of the first record (a locus study's, else the humidity).
    let sweep = outcome
        .pulloffs
        .iter()
        .find(|r| r.from_locus)
        .or(outcome.pulloffs.first())
        .map_or(Sweep::RelativeHumidity, |r| r.sweep);
    let (x_label, x_of): (&str, fn(f64) -> f64) = match sweep {
        Sweep::RelativeHumidity => ("relative humidity RH (%)", |v| v * 100.0),
        Sweep::YoungsModulus => ("Young's modulus E (GPa)", |v| v * 1e-9),
        Sweep::Radius => ("sphere radius R (nm)", |v| v * NANO),
        Sweep::ContactAngle => ("contact angle θ (°)", |v| v),
    };
    let mut figure_panels = Vec::new();
    for panel_kind in panels {
        let mut panel = Panel {
            x_label: x_label.into(),
            ..Panel::default()
        };
        panel.y_label = match panel_kind {
            PanelFile::Force => "pull-off tension −F† (nN)",
            PanelFile::ContactRadius => "contact radius at pull-off a† (nm)",
            PanelFile::Approach => "approach at pull-off δ†, δ†† (nm)",
            PanelFile::FixedLoadApproach => "approach at fixed-load pull-off δ† (nm)",
            PanelFile::RuptureDistance => "bridge rupture distance −δ†† (nm)",
        }
        .into();
        for spec in &scene.models {
            let of_model = |r: &&PulloffRecord| r.model == spec.kind && r.sweep == sweep;
            let has_locus = outcome
                .pulloffs
                .iter()
                .filter(of_model)
                .any(|r| r.from_locus);
            let mut rows: Vec<&PulloffRecord> = outcome
                .pulloffs
                .iter()
                .filter(of_model)
                .filter(|r| r.from_locus == has_locus)
                .collect();
            rows.sort_by(|a, b| a.value.total_cmp(&b.value));
            let color = if spec.kind == main {
                plot::family_color(0, 1)
            } else {
                model_color(spec.kind)
            };
            let curves: Vec<(String, bool, Pick)> = match panel_kind {
                PanelFile::Force => {
                    vec![(String::new(), false, |r| Some(-r.fixed_load?.force * NANO))]
                }
                PanelFile::ContactRadius => vec![(String::new(), false, |r| {
                    Some(r.fixed_load?.contact_radius * NANO)
                })],
                PanelFile::Approach => vec![
                    (" δ† (fixed load)".into(), false, |r| {
                        Some(r.fixed_load?.approach * NANO)
                    }),
                    (" δ†† (fixed grips)".into(), true, |r| {
                        Some(r.fixed_grips?.approach * NANO)
                    }),
                ],
                PanelFile::FixedLoadApproach => vec![(String::new(), false, |r| {
                    Some(r.fixed_load?.approach * NANO)
                })],
                PanelFile::RuptureDistance => vec![(String::new(), false, |r| {
                    Some(-r.fixed_grips?.approach * NANO)
                })],
            };
            for (suffix, dashed, value) in curves {
                let pts: Vec<(f64, f64, bool)> = rows
                    .iter()
                    .filter_map(|r| {
                        let valid = film_threshold.is_none_or(|h| r.meniscus_height >= h);
                        Some((x_of(r.value), value(r)?, valid))
                    })
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                let label = format!("{}{suffix}", model_label(spec.kind));
                let split = spec.kind == main && film_threshold.is_some();
                if split {
                    // Solid where a meniscus can form (z* ≥ h_m), dashed below, joined.
                    let below: Vec<_> = pts.iter().filter(|p| !p.2).map(|p| (p.0, p.1)).collect();
                    let mut above: Vec<_> =
                        pts.iter().filter(|p| p.2).map(|p| (p.0, p.1)).collect();
                    if let (Some(b), false) = (below.last(), above.is_empty()) {
                        above.insert(0, *b);
                    }
                    if !above.is_empty() {
                        panel.series.push(Series {
                            label: Some(format!("{label} (z* ≥ h_m)")),
                            points: above,
                            color,
                            dashed,
                            width: 2,
                        });
                    }
                    if !below.is_empty() {
                        panel.series.push(Series {
                            label: Some(format!("{label} (z* < h_m: no meniscus)")),
                            points: below,
                            color,
                            dashed: true,
                            width: 2,
                        });
                    }
                } else {
                    panel.series.push(Series {
                        label: Some(label),
                        points: pts.iter().map(|p| (p.0, p.1)).collect(),
                        color,
                        dashed: dashed || spec.kind != main,
                        width: 2,
                    });
                }
            }
        }
        let xs: Vec<f64> = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .collect();
        let (x_lo, x_hi) = xs.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
        panel.log_x = sweep != Sweep::RelativeHumidity && x_lo > 0.0 && x_hi / x_lo > 100.0;
        if *panel_kind == PanelFile::RuptureDistance {
            let ys: Vec<f64> = panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .collect();
            let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = ys.iter().copied().fold(0.0, f64::max);
            panel.log_y = lo > 0.0 && hi / lo > 100.0;
        }
        figure_panels.push(panel);
    }
    Some(Figure {
        file: file.clone(),
        title: title.clone(),
        panels: figure_panels,
        width: 1000,
        panel_height: 460,
    })
}

/// The figure of a profile plot.
pub fn profile_figure(scene: &Scene, plot: &Plot, outcome: &Outcome) -> Option<Figure> {
    let Plot::Profile {
        file,
        title,
        film_line,
        y_range,
    } = plot
    else {
        return None;
    };
    let main = scene.models[0].kind;
    let mut panel = Panel {
        x_label: "radius r (nm)".into(),
        y_label: "gap z(r) (nm)".into(),
        y_range: y_range.map(|r| (r[0] * NANO, r[1] * NANO)),
        ..Panel::default()
    };
    let mains: Vec<_> = outcome
        .profiles
        .iter()
        .filter(|p| p.model == main)
        .collect();
    for (i, p) in mains.iter().enumerate() {
        let color = plot::family_color(i, mains.len());
        panel.series.push(Series {
            label: Some(format!(
                "{}, RH = {}",
                model_label(main),
                percent(p.relative_humidity)
            )),
            points: p
                .points
                .iter()
                .map(|&(r, z)| (r * NANO, z * NANO))
                .collect(),
            color,
            dashed: false,
            width: 2,
        });
        let r_end = p.points.last().map_or(0.0, |q| q.0);
        if let Some(c) = p.zone_radius.filter(|&c| c <= r_end) {
            let z = p
                .points
                .iter()
                .min_by(|a, b| (a.0 - c).abs().total_cmp(&(b.0 - c).abs()))
                .map(|q| q.1)
                .unwrap_or(0.0);
            panel.markers.push(Marker {
                x: c * NANO,
                y: z * NANO,
                label: if i == 0 {
                    if main == ModelKind::MaugisDugdale {
                        "c".into()
                    } else {
                        "a₁".into()
                    }
                } else {
                    String::new()
                },
                color,
                ring: true,
            });
        }
    }
    let mut labelled = Vec::new();
    for p in outcome.profiles.iter().filter(|p| p.model != main) {
        let first = !labelled.contains(&p.model);
        labelled.push(p.model);
        panel.series.push(Series {
            label: first.then(|| format!("{} limit", model_label(p.model))),
            points: p
                .points
                .iter()
                .map(|&(r, z)| (r * NANO, z * NANO))
                .collect(),
            color: model_color(p.model),
            dashed: true,
            width: 2,
        });
    }
    if let Some(h) = film_line {
        let r_max = outcome
            .profiles
            .iter()
            .flat_map(|p| p.points.last().map(|q| q.0))
            .fold(0.0, f64::max);
        panel.series.push(Series {
            label: Some(format!("water film h_m = {:.2} nm", h * NANO)),
            points: vec![(0.0, h * NANO), (r_max * NANO, h * NANO)],
            color: plot::LOCUS_GREY,
            dashed: true,
            width: 2,
        });
    }
    Some(Figure {
        file: file.clone(),
        title: title.clone(),
        panels: vec![panel],
        width: 1000,
        panel_height: 680,
    })
}

/// The figure of any plot.
pub fn figure(scene: &Scene, plot: &Plot, outcome: &Outcome) -> Option<Figure> {
    match plot {
        Plot::Path { .. } => path_figure(scene, plot, outcome),
        Plot::Pulloff { .. } => pulloff_figure(scene, plot, outcome),
        Plot::Profile { .. } => profile_figure(scene, plot, outcome),
    }
}

/// Renders every plot of the scene: (file name, SVG).
pub fn render_plots(scene: &Scene, outcome: &Outcome) -> Result<Vec<(String, String)>, String> {
    scene
        .plots
        .iter()
        .filter_map(|p| figure(scene, p, outcome))
        .map(|f| {
            plot::render_svg(&f)
                .map(|svg| (f.file.clone(), svg))
                .map_err(|e| e.to_string())
        })
        .collect()
}

/// results.json of a scene.
pub fn results(scene: &Scene, outcome: &Outcome, plots: &[String]) -> ResultsJson {
    ResultsJson {
        scene: scene.name.clone(),
        description: scene.description.clone(),
        notes: scene.notes.clone(),
        units: "SI: forces in N, lengths in m (compressive force positive)",
        runs: outcome.runs.clone(),
        plots: plots.to_vec(),
        failures: outcome.failures,
    }
}

/// Why a scene's outputs were not written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("rendering a plot: {0}")]
    Plot(String),
}

/// Writes results.json (streamed), the CSVs and the SVGs of a scene into a staged set (see
/// [`output_set`]); nothing reaches the target before [`Staging::commit`].
pub fn write_set(staging: &Staging, scene: &Scene, outcome: &Outcome) -> Result<(), WriteError> {
    if let Some(signal) = output_set::interrupted() {
        return Err(OutputError::Interrupted { signal }.into());
    }
    let plots = render_plots(scene, outcome).map_err(WriteError::Plot)?;
    let names: Vec<String> = plots.iter().map(|p| p.0.clone()).collect();
    for (name, table) in &outcome.tables {
        staging.write(name, table.render().as_bytes())?;
    }
    for (name, svg) in &plots {
        staging.write(name, svg.as_bytes())?;
    }
    let name = "results.json";
    let mut file = staging.create(name)?;
    serde_json::to_writer_pretty(&mut file, &results(scene, outcome, &names))
        .map_err(|e| OutputError::io(&staging.dir().join(name), e.into()))?;
    file.finish()?;
    Ok(())
}

/// Writes results.json, the CSVs and the SVGs into `dir` as one output set that replaces the
/// old one whole (refused if `dir` is a folder pulloff did not write). Returns the set.
pub fn write_outputs(
    dir: &Path,
    scene: &Scene,
    outcome: &Outcome,
) -> Result<Committed, WriteError> {
    let staging = OutputSet::begin(dir)?;
    write_set(&staging, scene, outcome)?;
    Ok(staging.commit()?)
}
