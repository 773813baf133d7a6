//! Line charts as SVG (plotters): panels stacked vertically, each with labelled axes, a legend,
//! solid or dashed series, and labelled markers. Log axes are drawn by plotting log10 of the
//! data with ticks labelled in the data's own values.

use plotters::chart::SeriesAnno;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::series::DashedLineSeries;
use thiserror::Error;

#[derive(Clone, Debug, Error, PartialEq)]
#[error("plot {file}: {message}")]
/// A plot that could not be drawn.
pub struct PlotError {
    /// The plot's file.
    pub file: String,
    /// Why it could not be drawn: the drawing backend's error message.
    pub message: String,
}

/// A polyline, broken wherever a point is not finite (a value missing between regimes: a NaN
/// point there leaves a gap instead of a line straight across).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text; `None` keeps it out of the legend (e.g. the second of a family).
    pub label: Option<String>,
    /// The points (display units).
    pub points: Vec<(f64, f64)>,
    /// The colour of its line.
    pub color: RGBColor,
    /// Dashed or solid.
    pub dashed: bool,
    /// Line width (px).
    pub width: u32,
}

/// A point drawn as a dot (or a ring) with a text label beside it.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// x (display units).
    pub x: f64,
    /// y (display units).
    pub y: f64,
    /// Text beside it ("" for none).
    pub label: String,
    /// The colour of the dot (or ring).
    pub color: RGBColor,
    /// A ring instead of a dot.
    pub ring: bool,
}

/// One chart area.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// The curves, drawn in order (the legend lists those with a label).
    pub series: Vec<Series>,
    /// The labelled points.
    pub markers: Vec<Marker>,
    /// Visible x range; from the data if `None`.
    pub x_range: Option<(f64, f64)>,
    /// Visible y range; from the data if `None`.
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// How many of the first series are drawn again over all the others (the main model's
    /// curves, on top of compared models that may coincide with them), legend unchanged.
    pub on_top: usize,
}

/// A figure: a title and panels top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Its file name.
    pub file: String,
    /// The title drawn above the panels.
    pub title: String,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Width (px).
    pub width: u32,
    /// Height of each panel (px).
    pub panel_height: u32,
}

/// Viridis (matplotlib's perceptually uniform colormap) at eleven evenly spaced stops.
const VIRIDIS: [(f64, f64, f64); 11] = [
    (68.0, 1.0, 84.0),
    (72.0, 36.0, 117.0),
    (65.0, 68.0, 135.0),
    (53.0, 95.0, 141.0),
    (42.0, 120.0, 142.0),
    (33.0, 145.0, 140.0),
    (34.0, 168.0, 132.0),
    (68.0, 191.0, 112.0),
    (122.0, 209.0, 81.0),
    (189.0, 223.0, 38.0),
    (253.0, 231.0, 37.0),
];

/// The sequential colour `i` of a family of `n` curves (e.g. one per humidity): viridis from
/// dark purple through teal to green, sampled evenly at `n` points and stopping short of its
/// yellow end (which would vanish on white). Neighbours differ in hue and lightness even for
/// 17 or more curves.
pub fn family_color(i: usize, n: usize) -> RGBColor {
    let f = if n <= 1 {
        0.0
    } else {
        i.min(n - 1) as f64 / (n - 1) as f64
    };
    // The used part of the map: 0 … 0.85 of it.
    let t = f * 0.85 * (VIRIDIS.len() - 1) as f64;
    let k = (t.floor() as usize).min(VIRIDIS.len() - 2);
    let w = t - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    let lerp = |x: f64, y: f64| (x + w * (y - x)).round().clamp(0.0, 255.0) as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// The main model's ink in plots that compare models (near-black).
pub(crate) const MAIN_INK: RGBColor = RGBColor(20, 20, 30);

/// A colour from hue (degrees), saturation and lightness (0–1).
fn hsl(h: f64, s: f64, l: f64) -> RGBColor {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = h.rem_euclid(360.0) / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    let v = |u: f64| ((u + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    RGBColor(v(r), v(g), v(b))
}

/// Well-separated colours for unrelated series, a different one for every `i`: matplotlib's
/// tab10 first, then hues spaced by the golden angle (137.5°) at four alternating lightnesses,
/// so that 40 springs get 40 colours.
pub fn distinct_color(i: usize) -> RGBColor {
    const TAB10: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    if let Some(&(r, g, b)) = TAB10.get(i) {
        return RGBColor(r, g, b);
    }
    let j = i - 10;
    // Full saturation, lightness cycling 0.3, 0.5, 0.4, 0.6 (none too light for white); the
    // hue offset chosen so that the first 40 colours stay at least 40 apart in RGB.
    let hue = 115.0 + 137.508 * j as f64;
    let lightness = [0.3, 0.5, 0.4, 0.6][j % 4];
    hsl(hue, 1.0, lightness)
}

/// Pull-off loci.
pub(crate) const LOCUS_GREY: RGBColor = RGBColor(150, 150, 150);

fn tick(v: f64, log: bool) -> String {
    let x = if log { 10f64.powf(v) } else { v };
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-3..1e5).contains(&a) {
        let s = format!("{x:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{x:.1e}")
    }
}

fn transform(p: (f64, f64), log_x: bool, log_y: bool) -> Option<(f64, f64)> {
    let f = |v: f64, log: bool| {
        if log {
            (v > 0.0).then(|| v.log10())
        } else {
            Some(v)
        }
    };
    let (x, y) = (f(p.0, log_x)?, f(p.1, log_y)?);
    (x.is_finite() && y.is_finite()).then_some((x, y))
}

/// Display values beyond this are drawn at it (so that no width or padding overflows).
const DRAW_LIMIT: f64 = 1e300;

/// The visible range of an axis: `fixed` if given, else the data's with a margin; always finite,
/// ordered and wide enough for the tick code (any finite input, however large or narrow).
fn span(values: impl Iterator<Item = f64>, fixed: Option<(f64, f64)>, log: bool) -> (f64, f64) {
    let clamp = |v: f64| v.clamp(-DRAW_LIMIT, DRAW_LIMIT);
    let (lo, hi) = match fixed {
        Some((lo, hi)) if log => (
            lo.max(f64::MIN_POSITIVE).log10(),
            hi.max(f64::MIN_POSITIVE).log10(),
        ),
        Some((lo, hi)) => (clamp(lo), clamp(hi)),
        None => {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in values.filter(|v| v.is_finite()).map(clamp) {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            if !lo.is_finite() {
                return (0.0, 1.0);
            }
            if hi - lo <= 1e-12 * (hi.abs() + lo.abs()).max(1e-300) {
                let pad = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
                (lo - pad, hi + pad)
            } else {
                let pad = 0.04 * (hi - lo);
                (lo - pad, hi + pad)
            }
        }
    };
    widen(lo, hi)
}

/// `(lo, hi)` made finite, ordered and at least 1e-9 of its magnitude wide (plotters' ticks
/// need distinct values; a NaN or reversed range becomes (0, 1)).
fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return (0.0, 1.0);
    }
    let big = lo.abs().max(hi.abs());
    let least = (1e-9 * big).max(1e-300);
    if hi - lo >= least {
        return (lo, hi);
    }
    let mid = 0.5 * lo + 0.5 * hi;
    (mid - least, mid + least)
}

/// The texts of an SVG's `<text>` elements, trimmed (for checks of what a plot shows).
#[cfg(test)]
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

/// Drawing is done at this many times the figure's size (the SVG's viewBox; its width and height
/// stay the figure's): plotters writes whole pixels, so a curve that moves by less than a pixel a
/// sample would otherwise be drawn as a staircase. Every size below (fonts, lines, margins,
/// markers) is in pixels of the figure and multiplied by it.
const SCALE: u32 = 4;

/// `v` figure pixels in drawing pixels.
fn px(v: i32) -> i32 {
    v * SCALE as i32
}

/// Renders `figure` to an SVG string.
pub fn render_svg(figure: &Figure) -> Result<String, PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError {
        file: figure.file.clone(),
        message: e.to_string(),
    };
    let n = figure.panels.len().max(1);
    let height = figure.panel_height * n as u32 + if figure.title.is_empty() { 0 } else { 40 };
    let mut svg = String::new();
    {
        let size = (figure.width * SCALE, height * SCALE);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let root = if figure.title.is_empty() {
            root
        } else {
            root.titled(&figure.title, ("sans-serif", px(22)))
                .map_err(|e| err(&e))?
        };
        let areas = root.split_evenly((n, 1));
        for (area, panel) in areas.iter().zip(&figure.panels) {
            draw_panel(area, panel).map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    // Shown at the figure's size; the viewBox keeps the drawing's.
    let head = format!(
        "<svg width=\"{}\" height=\"{}\" ",
        figure.width * SCALE,
        height * SCALE
    );
    if svg.starts_with(&head) {
        let shown = format!("<svg width=\"{}\" height=\"{height}\" ", figure.width);
        svg.replace_range(..head.len(), &shown);
    }
    Ok(svg)
}

/// Most entries a panel's legend lists (the last of them counts the rest).
const MAX_LEGEND: usize = 20;

/// A panel's chart: f64 data on both axes (log10 of it on a log axis).
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The visible window of a chart, in its coordinates: (x0, x1, y0, y1).
type Window = (f64, f64, f64, f64);

/// The error of drawing on backend `DB`.
type DrawError<DB> = DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>;

/// Whether `p` lies in `window` (its edges included).
fn in_window(p: &(f64, f64), (x0, x1, y0, y1): Window) -> bool {
    p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1
}

/// Draws `panel` into `area`: its axes, its series (the first `on_top` again over the rest), its
/// markers and its legend.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
) -> Result<(), DrawError<DB>> {
    let (lx, ly) = (panel.log_x, panel.log_y);
    // Each series as its drawable pieces: broken at points that are missing (not finite, or
    // not positive on a log axis).
    let series: Vec<(&Series, Pieces)> = panel
        .series
        .iter()
        .map(|s| (s, pieces(&s.points, lx, ly)))
        .collect();
    let markers: Vec<(&Marker, (f64, f64))> = panel
        .markers
        .iter()
        .filter_map(|m| transform((m.x, m.y), lx, ly).map(|p| (m, p)))
        .collect();
    let all = || {
        series
            .iter()
            .flat_map(|(_, p)| p.iter().flatten().copied())
            .chain(markers.iter().map(|(_, p)| *p))
    };
    let (x0, x1) = span(all().map(|p| p.0), panel.x_range, lx);
    let (y0, y1) = span(all().map(|p| p.1), panel.y_range, ly);
    let mut chart = ChartBuilder::on(area)
        .margin(px(12))
        .x_label_area_size(px(48))
        .y_label_area_size(px(78))
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let window = (x0, x1, y0, y1);
    draw_mesh(&mut chart, panel, window)?;
    let labelled = draw_series_and_legend_entries(&mut chart, &series, window)?;
    // The first `on_top` series again, over the rest (no legend entries).
    for (s, pts) in series.iter().take(panel.on_top) {
        for piece in pts {
            draw_line(&mut chart, s, clip(piece, x0, x1, y0, y1))?;
        }
    }
    draw_markers(&mut chart, &markers, window)?;
    if labelled {
        let corner = emptiest_corner(all(), (x0, x1), (y0, y1));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(120, 120, 120))
            .label_font(("sans-serif", px(13)))
            .margin(px(10))
            .legend_area_size(px(30))
            .position(corner)
            .draw()?;
    }
    Ok(())
}

/// The axes, their labels and ticks, and the light grid of a panel's chart.
fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    (x0, x1, y0, y1): Window,
) -> Result<(), DrawError<DB>> {
    let (lx, ly) = (panel.log_x, panel.log_y);
    let fx = move |v: &f64| tick(*v, lx);
    let fy = move |v: &f64| tick(*v, ly);
    // On a log axis one label a decade (the transformed range is in decades).
    let labels = |log: bool, lo: f64, hi: f64, linear: usize| {
        if log {
            ((hi.floor() - lo.ceil()) as usize + 1).clamp(2, 12)
        } else {
            linear
        }
    };
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_labels(labels(lx, x0, x1, 8))
        .y_labels(labels(ly, y0, y1, 7))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(("sans-serif", px(14)))
        .axis_desc_style(("sans-serif", px(16)))
        .set_all_tick_mark_size(px(5))
        .light_line_style(RGBColor(235, 235, 235).stroke_width(SCALE))
        .bold_line_style(BLACK.mix(0.2).stroke_width(SCALE))
        .axis_style(BLACK.stroke_width(SCALE))
        .draw()
}

/// The stroke of a series' line.
fn line_style(s: &Series) -> ShapeStyle {
    ShapeStyle {
        color: s.color.to_rgba(),
        filled: false,
        stroke_width: s.width * SCALE,
    }
}

/// One polyline of series `s` (dashed or solid as it is), returning its annotation (to carry
/// a legend entry).
fn draw_line<'c, 'a, DB: DrawingBackend>(
    chart: &'c mut Chart<'a, DB>,
    s: &Series,
    piece: Vec<(f64, f64)>,
) -> Result<&'c mut SeriesAnno<'a, DB>, DrawError<DB>> {
    let style = line_style(s);
    if s.dashed {
        chart.draw_series(DashedLineSeries::new(
            piece,
            px(7) as u32,
            px(5) as u32,
            style,
        ))
    } else {
        chart.draw_series(LineSeries::new(piece, style))
    }
}

/// The legend text of the `entry`-th labelled series (from 1) of `entries`: the first
/// MAX_LEGEND − 1 entries, then one that counts the rest, then none.
fn legend_text(label: &str, entry: usize, entries: usize) -> Option<String> {
    if entries <= MAX_LEGEND || entry < MAX_LEGEND {
        Some(label.to_string())
    } else if entry == MAX_LEGEND {
        Some(format!(
            "… and {} more curves (in the CSV files)",
            entries - MAX_LEGEND + 1
        ))
    } else {
        None
    }
}

/// Every series, clipped to the window so that fixed ranges cut curves cleanly, each piece its
/// own polyline, the first carrying the legend entry (a legend the panel can hold: each curve
/// is still in the CSV and results.json); whether any entry was made.
fn draw_series_and_legend_entries<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    series: &[(&Series, Pieces)],
    (x0, x1, y0, y1): Window,
) -> Result<bool, DrawError<DB>> {
    let mut labelled = false;
    let entries = series.iter().filter(|(s, _)| s.label.is_some()).count();
    let mut entry = 0;
    for (s, pts) in series {
        let all_pieces = pieces_or_empty(pts);
        let (first, rest) = all_pieces
            .split_first()
            .map_or((&[][..], &[][..]), |(f, r)| (*f, r));
        for piece in rest {
            draw_line(chart, s, clip(piece, x0, x1, y0, y1))?;
        }
        let annotation = draw_line(chart, s, clip(first, x0, x1, y0, y1))?;
        let Some(label) = &s.label else { continue };
        entry += 1;
        let Some(text) = legend_text(label, entry, entries) else {
            continue;
        };
        labelled = true;
        let (style, dashed) = (line_style(s), s.dashed);
        // A dashed curve's entry is dashed too: three dashes of 5 px.
        annotation.label(text).legend(move |(x, y)| {
            let dash = |a: i32, b: i32| PathElement::new(vec![(px(a), 0), (px(b), 0)], style);
            // Three pieces either way (one type): apart for a dashed curve, overlapping
            // into one line for a solid one.
            let ends = if dashed {
                [(0, 5), (8, 13), (16, 21)]
            } else {
                [(0, 8), (7, 15), (14, 22)]
            };
            EmptyElement::at((x, y))
                + dash(ends[0].0, ends[0].1)
                + dash(ends[1].0, ends[1].1)
                + dash(ends[2].0, ends[2].1)
        });
    }
    Ok(labelled)
}

/// The markers inside the window, each a dot (or a ring) with its label. Labels that would
/// overlap one already placed move to another side of their marker, or are dropped (the same
/// text at the same place, or no free side).
fn draw_markers<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    markers: &[(&Marker, (f64, f64))],
    window: Window,
) -> Result<(), DrawError<DB>> {
    let mut placed: Vec<LabelBox> = Vec::new();
    for (m, p) in markers.iter().filter(|(_, p)| in_window(p, window)) {
        let style = ShapeStyle {
            color: m.color.to_rgba(),
            filled: !m.ring,
            stroke_width: 2 * SCALE,
        };
        let at = chart.backend_coord(p);
        let offset = place_label(&m.label, at, &mut placed);
        let dot = EmptyElement::at(*p) + Circle::new((0, 0), px(if m.ring { 6 } else { 4 }), style);
        match offset {
            Some(offset) => chart.draw_series(std::iter::once(
                dot + Text::new(m.label.clone(), offset, ("sans-serif", px(14))),
            ))?,
            None => chart.draw_series(std::iter::once(dot))?,
        };
    }
    Ok(())
}

/// A polyline's drawable pieces in the transformed coordinates: runs of consecutive points
/// that can be drawn, broken at each that cannot (not finite, or not positive on a log axis).
fn pieces(points: &[(f64, f64)], log_x: bool, log_y: bool) -> Pieces {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for &p in points {
        match transform(p, log_x, log_y) {
            Some(q) => out.last_mut().into_iter().for_each(|piece| piece.push(q)),
            None if out.last().is_some_and(|piece| !piece.is_empty()) => out.push(Vec::new()),
            None => {}
        }
    }
    out.retain(|piece| !piece.is_empty());
    out
}

/// The pieces, or one empty piece when there are none (so that the legend still lists it).
fn pieces_or_empty(pieces: &[Vec<(f64, f64)>]) -> Vec<&[(f64, f64)]> {
    if pieces.is_empty() {
        vec![&[]]
    } else {
        pieces.iter().map(Vec::as_slice).collect()
    }
}

/// A polyline's drawable pieces.
type Pieces = Vec<Vec<(f64, f64)>>;

/// A placed label: its text and its box in pixels (left, top, right, bottom).
struct LabelBox {
    text: String,
    anchor: (i32, i32),
    rect: (i32, i32, i32, i32),
}

/// Closer than this (px), two labels are taken to overlap.
const LABEL_GAP: i32 = 3;

/// Where the label `text` of a marker at pixel `at` goes (its offset from the marker), clear of
/// the labels already `placed` (to which it is added); `None` to leave it out: an empty text,
/// the same text already at (nearly) the same place, or no free side.
fn place_label(text: &str, at: (i32, i32), placed: &mut Vec<LabelBox>) -> Option<(i32, i32)> {
    if text.is_empty() {
        return None;
    }
    let gap = px(LABEL_GAP);
    let near =
        |a: (i32, i32), b: (i32, i32)| (a.0 - b.0).abs() <= 2 * gap && (a.1 - b.1).abs() <= 2 * gap;
    if placed.iter().any(|b| b.text == text && near(b.anchor, at)) {
        return None;
    }
    // A 14 px sans-serif font: about 8 px a character, 16 px a line (the text's top-left is
    // at the offset).
    let w = px(8) * text.chars().count() as i32;
    let h = px(16);
    let candidates = [
        (px(7), px(-16)),
        (px(7), px(4)),
        (px(-7) - w, px(-16)),
        (px(-7) - w, px(4)),
        (px(7), px(-34)),
        (px(7), px(22)),
        (px(-7) - w, px(-34)),
        (px(-7) - w, px(22)),
    ];
    let overlaps = |r: (i32, i32, i32, i32)| {
        placed.iter().any(|b| {
            r.0 < b.rect.2 + gap
                && b.rect.0 < r.2 + gap
                && r.1 < b.rect.3 + gap
                && b.rect.1 < r.3 + gap
        })
    };
    let (offset, rect) = candidates
        .iter()
        .map(|&(dx, dy)| {
            let (x, y) = (at.0 + dx, at.1 + dy);
            ((dx, dy), (x, y, x + w, y + h))
        })
        .find(|&(_, r)| !overlaps(r))?;
    placed.push(LabelBox {
        text: text.to_string(),
        anchor: at,
        rect,
    });
    Some(offset)
}

/// The corner of the window (a box of 45 % × 40 %) that the fewest data points fall in: where
/// the legend hides the least.
fn emptiest_corner(
    points: impl Iterator<Item = (f64, f64)>,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> SeriesLabelPosition {
    let mut counts = [0usize; 4];
    for (x, y) in points {
        let fx = (x - x0) / (x1 - x0);
        let fy = (y - y0) / (y1 - y0);
        let right = fx > 0.55;
        let left = fx < 0.45;
        let top = fy > 0.6;
        let bottom = fy < 0.4;
        counts[0] += usize::from(right && top);
        counts[1] += usize::from(left && top);
        counts[2] += usize::from(right && bottom);
        counts[3] += usize::from(left && bottom);
    }
    let positions = [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ];
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    positions[best].clone()
}

/// The parts of a polyline inside [x0, x1] × [y0, y1], joined where they leave and re-enter
/// by their crossing points of the window (good enough for the monotone paths drawn here).
fn clip(pts: &[(f64, f64)], x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<(f64, f64)> {
    let inside = |p: &(f64, f64)| in_window(p, (x0, x1, y0, y1));
    let mut out = Vec::with_capacity(pts.len());
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        match (inside(&a), inside(&b)) {
            (true, _) if out.last() != Some(&a) => out.push(a),
            _ => {}
        }
        if inside(&a) != inside(&b) {
            // Bisect for the window edge.
            let (mut i, mut o) = if inside(&a) { (a, b) } else { (b, a) };
            for _ in 0..40 {
                let m = (0.5 * (i.0 + o.0), 0.5 * (i.1 + o.1));
                if inside(&m) {
                    i = m;
                } else {
                    o = m;
                }
            }
            out.push(i);
        }
    }
    if let Some(last) = pts.last() {
        if inside(last) {
            out.push(*last);
        }
    }
    if pts.len() == 1 && inside(&pts[0]) {
        out.push(pts[0]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure(log: bool) -> Figure {
        Figure {
            file: "t.svg".into(),
            title: "Test".into(),
            panels: vec![Panel {
                x_label: "x (nm)".into(),
                y_label: "y (nN)".into(),
                series: vec![
                    Series {
                        label: Some("solid one".into()),
                        points: (1..50).map(|i| (i as f64, (i * i) as f64)).collect(),
                        color: BLACK,
                        dashed: false,
                        width: 2,
                    },
                    Series {
                        label: Some("dashed one".into()),
                        points: (1..50).map(|i| (i as f64, i as f64)).collect(),
                        color: RGBColor(30, 90, 220),
                        dashed: true,
                        width: 2,
                    },
                ],
                markers: vec![Marker {
                    x: 10.0,
                    y: 100.0,
                    label: "C".into(),
                    color: BLACK,
                    ring: false,
                }],
                log_y: log,
                ..Panel::default()
            }],
            width: 800,
            panel_height: 500,
        }
    }

    #[test]
    fn renders_series_legend_and_markers() {
        for log in [false, true] {
            let svg = render_svg(&figure(log)).unwrap();
            assert!(svg.starts_with("<svg"), "{}", &svg[..50]);
            let texts = svg_texts(&svg);
            for text in ["solid one", "dashed one", "x (nm)", "y (nN)", "C", "Test"] {
                assert!(texts.iter().any(|t| t == text), "missing {text}: {texts:?}");
            }
            assert!(svg.matches("<polyline").count() >= 2);
        }
    }

    #[test]
    fn ticks_read_well() {
        assert_eq!(tick(2.5, false), "2.5");
        assert_eq!(tick(2.0, true), "100");
        assert_eq!(tick(-9.0, false), "-9");
        assert_eq!(tick(1.0e-6, false), "1.0e-6");
    }

    #[test]
    fn clipping_keeps_the_inside() {
        let pts = vec![(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 3.0)];
        let c = clip(&pts, 0.5, 2.5, 0.0, 10.0);
        assert!((c[0].0 - 0.5).abs() < 1e-9 && (c.last().unwrap().0 - 2.5).abs() < 1e-9);
        assert_eq!(c.len(), 4);
    }

    #[test]
    fn on_top_series_are_drawn_last() {
        let mut f = figure(false);
        for s in &mut f.panels[0].series {
            s.label = None;
            s.dashed = false;
        }
        f.panels[0].series[1].color = RED;
        f.panels[0].on_top = 1;
        let svg = render_svg(&f).unwrap();
        let last = svg.rsplit("<polyline").next().unwrap();
        assert!(last.contains("stroke=\"#000000\""), "{last}");
        // The black curve (49 points) twice, the red once, between them.
        let lines: Vec<&str> = svg.split("<polyline").skip(1).collect();
        let black: Vec<usize> = (0..lines.len())
            .filter(|&i| lines[i].contains("#000000") && lines[i].matches(',').count() == 49)
            .collect();
        let red: Vec<usize> = (0..lines.len())
            .filter(|&i| lines[i].contains("#FF0000"))
            .collect();
        assert_eq!(red.len(), 1);
        assert_eq!(black.len(), 2);
        assert!(black[0] < red[0] && red[0] < black[1]);
    }

    #[test]
    fn curves_are_drawn_finer_than_a_figure_pixel() {
        // y over 0..49² = 2401 on about 400 figure pixels: the straight dashed series (y = x)
        // moves by about 0.17 of a figure pixel a point, which whole figure pixels would round
        // to a staircase of 8 steps for its 49 points.
        let svg = render_svg(&figure(false)).unwrap();
        assert!(svg.starts_with("<svg width=\"800\" height=\"540\" viewBox=\"0 0 3200 2160\" "));
        let dashed: Vec<i32> = svg
            .split("<polyline")
            .skip(1)
            .filter(|l| l.contains("#1E5ADC"))
            .flat_map(|l| {
                let points = &l[l.find("points=\"").unwrap() + 8..];
                let points = &points[..points.find('"').unwrap()];
                points
                    .split(' ')
                    .filter_map(|p| p.split_once(',').map(|(_, y)| y.parse::<i32>().unwrap()))
                    .collect::<Vec<_>>()
            })
            .collect();
        let mut levels = dashed.clone();
        levels.sort_unstable();
        levels.dedup();
        // At 4 drawing pixels a figure pixel, the 49 points of y = x stand on more than 25 levels
        // (about 0.7 of a drawing pixel apart), where they stood on 8.
        assert!(levels.len() > 25, "{} levels: {levels:?}", levels.len());
    }

    #[test]
    fn labels_move_aside_or_are_dropped() {
        // In drawing pixels (SCALE to a figure pixel).
        let s = SCALE as i32;
        let mut placed = Vec::new();
        let at = (100 * s, 100 * s);
        assert_eq!(place_label("A", at, &mut placed), Some((7 * s, -16 * s)));
        // The same text at (nearly) the same place: once.
        assert_eq!(place_label("A", (101 * s, 100 * s), &mut placed), None);
        // Another text there: below it.
        assert_eq!(place_label("D", at, &mut placed), Some((7 * s, 4 * s)));
        assert_eq!(place_label("H", at, &mut placed), Some((-15 * s, -16 * s)));
        assert_eq!(place_label("", (300 * s, 300 * s), &mut placed), None);
        // Far away: where it always goes.
        assert_eq!(
            place_label("C", (300 * s, 300 * s), &mut placed),
            Some((7 * s, -16 * s))
        );
    }
}
