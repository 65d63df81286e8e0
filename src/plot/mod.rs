//! Small dependency-free SVG charts: axes with nice ticks, lines, scatter points, bars on a
//! categorical axis, reference lines, text, contour lines and filled contours with a colour bar.
//!
//! ```
//! use clumpdem::plot::{Chart, Grid, Mark, Style};
//! let svg = Chart::new(480, 360)
//!     .title("y = x^2")
//!     .x_label("x")
//!     .y_label("y")
//!     .with(Mark::line((0..=10).map(|i| (i as f64, (i * i) as f64)).collect(), Style::color(0)))
//!     .to_svg();
//! assert!(svg.starts_with("<svg"));
//! let field = Grid::from_fn((-1.0, 1.0), (-1.0, 1.0), 30, 30, |x, y| x * x + y * y);
//! let map = Chart::new(480, 400).with(Mark::filled_contour(field, 6)).to_svg();
//! assert!(map.contains("<rect"));
//! ```
//!
//! Output is deterministic (coordinates printed with two decimals).

pub mod axis;
pub mod contour;

pub use contour::{contour_segments, Grid};

use crate::{Error, Result};
use axis::{nice_range, tick_label, ticks, Scale};
use std::fmt::Write as _;
use std::path::Path;

/// Categorical colours (Tableau 10).
pub const PALETTE: [&str; 10] = [
    "#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7",
    "#9c755f", "#bab0ac",
];

/// Stroke and fill of a mark.
#[derive(Debug, Clone, PartialEq)]
pub struct Style {
    /// Colour (any SVG colour).
    pub color: String,
    /// Line width, px.
    pub width: f64,
    /// Dash pattern (SVG `stroke-dasharray`), empty for solid.
    pub dash: String,
    /// Legend label (none: not in the legend).
    pub label: Option<String>,
}

impl Style {
    /// Solid 2 px line in palette colour `i`.
    pub fn color(i: usize) -> Style {
        Style::css(PALETTE[i % PALETTE.len()])
    }

    /// Solid 2 px line in a given colour.
    pub fn css(color: &str) -> Style {
        Style {
            color: color.into(),
            width: 2.0,
            dash: String::new(),
            label: None,
        }
    }

    /// With a legend label.
    pub fn label(mut self, l: impl Into<String>) -> Style {
        self.label = Some(l.into());
        self
    }

    /// Dashed.
    pub fn dashed(mut self) -> Style {
        self.dash = "6 4".into();
        self
    }

    /// With a line width.
    pub fn width(mut self, w: f64) -> Style {
        self.width = w;
        self
    }
}

/// Text anchoring.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// Text starts at the point.
    Start,
    /// Text centred on the point.
    Middle,
    /// Text ends at the point.
    End,
}

/// Something drawn in the plot area, in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Mark {
    /// A polyline.
    Line {
        /// Vertices.
        points: Vec<(f64, f64)>,
        /// Stroke.
        style: Style,
    },
    /// Points drawn as circles.
    Scatter {
        /// Centres.
        points: Vec<(f64, f64)>,
        /// Fill colour and legend label.
        style: Style,
        /// Radius, px.
        radius: f64,
    },
    /// Bars on a categorical x axis (one per category, in order); negative values hang down.
    Bars {
        /// Category labels.
        categories: Vec<String>,
        /// Bar heights.
        values: Vec<f64>,
        /// Colour of each bar.
        colors: Vec<String>,
        /// Print each value above its bar with this many decimals.
        value_labels: Option<usize>,
    },
    /// Horizontal reference line across the plot.
    HLine {
        /// Height.
        y: f64,
        /// Stroke and label (the label is written at the right end).
        style: Style,
    },
    /// Vertical reference line.
    VLine {
        /// Position.
        x: f64,
        /// Stroke and label.
        style: Style,
    },
    /// Text at a data point.
    Text {
        /// Position.
        at: (f64, f64),
        /// Text.
        text: String,
        /// Font size, px.
        size: f64,
        /// Anchoring.
        anchor: Anchor,
    },
    /// Contour lines at given levels, labelled.
    Contour {
        /// The field.
        grid: Grid,
        /// Levels.
        levels: Vec<f64>,
        /// Stroke.
        style: Style,
        /// Write each level on its line with this many decimals.
        labels: Option<usize>,
    },
    /// Filled bands between levels (with a colour bar), and thin lines at the levels.
    FilledContour {
        /// The field.
        grid: Grid,
        /// Band edges, increasing.
        levels: Vec<f64>,
    },
}

impl Mark {
    /// A polyline.
    pub fn line(points: Vec<(f64, f64)>, style: Style) -> Mark {
        Mark::Line { points, style }
    }

    /// Scatter points of radius 4 px.
    pub fn scatter(points: Vec<(f64, f64)>, style: Style) -> Mark {
        Mark::Scatter {
            points,
            style,
            radius: 4.0,
        }
    }

    /// Bars in palette colour 0.
    pub fn bars(categories: Vec<String>, values: Vec<f64>) -> Mark {
        let colors = vec![PALETTE[0].to_string(); values.len()];
        Mark::Bars {
            categories,
            values,
            colors,
            value_labels: None,
        }
    }

    /// Text, 12 px, starting at the point.
    pub fn text(at: (f64, f64), text: impl Into<String>) -> Mark {
        Mark::Text {
            at,
            text: text.into(),
            size: 12.0,
            anchor: Anchor::Start,
        }
    }

    /// Contour lines at `n` nice levels over the field's range, labelled.
    pub fn contour(grid: Grid, n: usize, style: Style) -> Mark {
        let levels = auto_levels(&grid, n);
        Mark::Contour {
            grid,
            levels,
            style,
            labels: Some(2),
        }
    }

    /// Filled contours with about `n` nice bands over the field's range.
    pub fn filled_contour(grid: Grid, n: usize) -> Mark {
        let (lo, hi) = grid.z_range();
        let (a, b, step) = nice_range(lo, hi, n);
        let levels = ticks(a, b, step);
        Mark::FilledContour { grid, levels }
    }

    /// Data extent `(xmin, xmax, ymin, ymax)` of the mark (None for marks without one).
    fn extent(&self) -> Option<(f64, f64, f64, f64)> {
        let pts: Vec<(f64, f64)> = match self {
            Mark::Line { points, .. } | Mark::Scatter { points, .. } => points.clone(),
            Mark::Bars { values, .. } => {
                let (lo, hi) = values
                    .iter()
                    .fold((0.0f64, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
                vec![(0.0, lo), (values.len() as f64, hi)]
            }
            Mark::Contour { grid, .. } | Mark::FilledContour { grid, .. } => {
                vec![(grid.x[0], grid.y[0]), (*grid.x.last()?, *grid.y.last()?)]
            }
            Mark::HLine { y, .. } => return Some((f64::NAN, f64::NAN, *y, *y)),
            Mark::VLine { x, .. } => return Some((*x, *x, f64::NAN, f64::NAN)),
            Mark::Text { .. } => return None,
        };
        let finite = pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
        finite.fold(None, |acc, &(x, y)| {
            Some(match acc {
                None => (x, x, y, y),
                Some((a, b, c, d)) => (a.min(x), b.max(x), c.min(y), d.max(y)),
            })
        })
    }
}

/// `n` nice levels strictly inside the field's range.
pub fn auto_levels(grid: &Grid, n: usize) -> Vec<f64> {
    let (lo, hi) = grid.z_range();
    let (a, b, step) = nice_range(lo, hi, n);
    ticks(a, b, step)
        .into_iter()
        .filter(|&v| v > lo && v < hi)
        .collect()
}

/// A chart: title, axis labels, ranges (automatic unless set) and marks.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Title above the plot.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// x range (automatic when None).
    pub x_range: Option<(f64, f64)>,
    /// y range (automatic when None).
    pub y_range: Option<(f64, f64)>,
    /// Marks in drawing order.
    pub marks: Vec<Mark>,
}

/// Plot-area geometry.
struct Frame {
    x: Scale,
    y: Scale,
    left: f64,
    right: f64,
    top: f64,
    bottom: f64,
}

impl Chart {
    /// An empty chart of the given size.
    pub fn new(width: u32, height: u32) -> Chart {
        Chart {
            width,
            height,
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            x_range: None,
            y_range: None,
            marks: vec![],
        }
    }

    /// Set the title.
    pub fn title(mut self, t: impl Into<String>) -> Chart {
        self.title = t.into();
        self
    }

    /// Set the x-axis label.
    pub fn x_label(mut self, t: impl Into<String>) -> Chart {
        self.x_label = t.into();
        self
    }

    /// Set the y-axis label.
    pub fn y_label(mut self, t: impl Into<String>) -> Chart {
        self.y_label = t.into();
        self
    }

    /// Fix the x range (no nice widening).
    pub fn x_range(mut self, lo: f64, hi: f64) -> Chart {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fix the y range (no nice widening).
    pub fn y_range(mut self, lo: f64, hi: f64) -> Chart {
        self.y_range = Some((lo, hi));
        self
    }

    /// Add a mark.
    pub fn with(mut self, m: Mark) -> Chart {
        self.marks.push(m);
        self
    }

    /// Add a mark in place.
    pub fn push(&mut self, m: Mark) {
        self.marks.push(m);
    }

    fn categories(&self) -> Option<&[String]> {
        self.marks.iter().find_map(|m| match m {
            Mark::Bars { categories, .. } => Some(categories.as_slice()),
            _ => None,
        })
    }

    fn filled_levels(&self) -> Option<&[f64]> {
        self.marks.iter().find_map(|m| match m {
            Mark::FilledContour { levels, .. } => Some(levels.as_slice()),
            _ => None,
        })
    }

    /// Data ranges and tick steps `(x0, x1, xstep, y0, y1, ystep)`.
    fn ranges(&self) -> (f64, f64, f64, f64, f64, f64) {
        let mut e = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for m in &self.marks {
            if let Some((a, b, c, d)) = m.extent() {
                let upd = |lo: &mut f64, hi: &mut f64, a: f64, b: f64| {
                    if a.is_finite() {
                        *lo = lo.min(a);
                        *hi = hi.max(b);
                    }
                };
                upd(&mut e.0, &mut e.1, a, b);
                upd(&mut e.2, &mut e.3, c, d);
            }
        }
        let grid_like = self
            .marks
            .iter()
            .any(|m| matches!(m, Mark::Contour { .. } | Mark::FilledContour { .. }));
        let axis = |fixed: Option<(f64, f64)>, lo: f64, hi: f64, exact: bool| match fixed {
            Some((a, b)) => (a, b, axis::nice_step(b - a, 6)),
            None if exact && lo.is_finite() => (lo, hi, axis::nice_step(hi - lo, 6)),
            None if lo.is_finite() => nice_range(lo, hi, 6),
            None => (0.0, 1.0, 0.2),
        };
        let (x0, x1, xs) = axis(
            self.x_range,
            e.0,
            e.1,
            grid_like || self.categories().is_some(),
        );
        let (y0, y1, ys) = axis(self.y_range, e.2, e.3, grid_like);
        (x0, x1, xs, y0, y1, ys)
    }

    fn frame(&self) -> (Frame, f64, f64) {
        let (x0, x1, xs, y0, y1, ys) = self.ranges();
        let left = 72.0;
        let right = self.width as f64
            - if self.filled_levels().is_some() {
                90.0
            } else {
                20.0
            };
        let top = if self.title.is_empty() { 20.0 } else { 40.0 };
        let bottom = self.height as f64 - 56.0 - self.legend_height();
        let f = Frame {
            x: Scale {
                d0: x0,
                d1: x1,
                p0: left,
                p1: right,
            },
            y: Scale {
                d0: y0,
                d1: y1,
                p0: bottom,
                p1: top,
            },
            left,
            right,
            top,
            bottom,
        };
        (f, xs, ys)
    }

    /// Render as an SVG document.
    pub fn to_svg(&self) -> String {
        let (f, xs, ys) = self.frame();
        let mut s = String::new();
        let (w, h) = (self.width, self.height);
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(
            s,
            r#"<rect x="0" y="0" width="{w}" height="{h}" fill="white"/>"#
        );
        let clip = format!(
            r#"<clipPath id="plot"><rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}"/></clipPath>"#,
            f.left,
            f.top,
            f.right - f.left,
            f.bottom - f.top
        );
        s += &clip;
        s += "\n<g clip-path=\"url(#plot)\">\n";
        for m in &self.marks {
            draw_mark(&mut s, m, &f);
        }
        s += "</g>\n";
        self.draw_axes(&mut s, &f, xs, ys);
        self.draw_legend(&mut s, &f);
        if let Some(levels) = self.filled_levels() {
            draw_colour_bar(&mut s, levels, &f, self.width as f64);
        }
        s += "</svg>\n";
        s
    }

    /// Write the SVG to a file.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.to_svg()).map_err(|e| Error::io(path, e))
    }

    fn draw_axes(&self, s: &mut String, f: &Frame, xs: f64, ys: f64) {
        let _ = writeln!(
            s,
            r##"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="none" stroke="#333"/>"##,
            f.left,
            f.top,
            f.right - f.left,
            f.bottom - f.top
        );
        match self.categories() {
            Some(cats) => {
                for (i, c) in cats.iter().enumerate() {
                    let x = f.x.map(i as f64 + 0.5);
                    text(s, x, f.bottom + 18.0, c, 12.0, Anchor::Middle, "");
                }
            }
            None => {
                for t in ticks(f.x.d0, f.x.d1, xs) {
                    let x = f.x.map(t);
                    line(s, (x, f.bottom), (x, f.bottom + 5.0), "#333", 1.0, "");
                    text(
                        s,
                        x,
                        f.bottom + 18.0,
                        &tick_label(t, xs),
                        12.0,
                        Anchor::Middle,
                        "",
                    );
                }
            }
        }
        for t in ticks(f.y.d0, f.y.d1, ys) {
            let y = f.y.map(t);
            line(s, (f.left - 5.0, y), (f.left, y), "#333", 1.0, "");
            text(
                s,
                f.left - 8.0,
                y + 4.0,
                &tick_label(t, ys),
                12.0,
                Anchor::End,
                "",
            );
        }
        let cx = 0.5 * (f.left + f.right);
        text(
            s,
            cx,
            f.bottom + 38.0,
            &self.x_label,
            13.0,
            Anchor::Middle,
            "",
        );
        let cy = 0.5 * (f.top + f.bottom);
        let rot = format!(r#" transform="rotate(-90 18 {cy:.2})""#);
        text(s, 18.0, cy, &self.y_label, 13.0, Anchor::Middle, &rot);
        if !self.title.is_empty() {
            text(
                s,
                self.width as f64 / 2.0,
                24.0,
                &self.title,
                15.0,
                Anchor::Middle,
                "",
            );
        }
    }

    /// Legend entries: the labelled marks' styles, and whether each is drawn as a dot.
    fn legend_entries(&self) -> Vec<(&Style, bool)> {
        self.marks
            .iter()
            .filter_map(|m| match m {
                Mark::Line { style, .. }
                | Mark::HLine { style, .. }
                | Mark::VLine { style, .. } => Some((style, false)),
                Mark::Contour { style, .. } => Some((style, false)),
                Mark::Scatter { style, .. } => Some((style, true)),
                _ => None,
            })
            .filter(|(st, _)| st.label.is_some())
            .collect()
    }

    /// The legend's rows below the x-axis label: entry indices per row, flowed across the width.
    fn legend_rows(&self) -> Vec<Vec<(usize, f64)>> {
        let avail = self.width as f64 - 40.0;
        let mut rows: Vec<Vec<(usize, f64)>> = vec![];
        let mut used = f64::INFINITY;
        for (i, (st, _)) in self.legend_entries().iter().enumerate() {
            let w = st.label.as_ref().map_or(0, |l| l.chars().count()) as f64 * 7.0 + 48.0;
            if used + w > avail {
                rows.push(vec![]);
                used = 0.0;
            }
            rows.last_mut().expect("a row").push((i, used));
            used += w;
        }
        rows
    }

    /// Height of the legend band under the plot (0 without labelled marks).
    fn legend_height(&self) -> f64 {
        match self.legend_rows().len() {
            0 => 0.0,
            n => n as f64 * 18.0 + 6.0,
        }
    }

    /// The legend, below the plot and its x-axis label, so that it never covers data.
    fn draw_legend(&self, s: &mut String, _f: &Frame) {
        let entries = self.legend_entries();
        let y_top = self.height as f64 - self.legend_height();
        for (r, row) in self.legend_rows().iter().enumerate() {
            let y = y_top + 14.0 + 18.0 * r as f64;
            for &(i, dx) in row {
                let (st, dot) = entries[i];
                let x0 = 20.0 + dx;
                if dot {
                    circle(s, (x0 + 11.0, y - 4.0), 4.0, &st.color);
                } else {
                    line(
                        s,
                        (x0, y - 4.0),
                        (x0 + 22.0, y - 4.0),
                        &st.color,
                        st.width,
                        &st.dash,
                    );
                }
                text(
                    s,
                    x0 + 28.0,
                    y,
                    st.label.as_deref().unwrap_or(""),
                    12.0,
                    Anchor::Start,
                    "",
                );
            }
        }
    }
}

fn anchor_name(a: Anchor) -> &'static str {
    match a {
        Anchor::Start => "start",
        Anchor::Middle => "middle",
        Anchor::End => "end",
    }
}

/// Escape text for SVG.
pub fn escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn text(s: &mut String, x: f64, y: f64, t: &str, size: f64, a: Anchor, extra: &str) {
    if t.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        r#"<text x="{x:.2}" y="{y:.2}" font-size="{size}" text-anchor="{}"{extra}>{}</text>"#,
        anchor_name(a),
        escape(t)
    );
}

fn line(s: &mut String, a: (f64, f64), b: (f64, f64), color: &str, w: f64, dash: &str) {
    let d = if dash.is_empty() {
        String::new()
    } else {
        format!(r#" stroke-dasharray="{dash}""#)
    };
    let _ = writeln!(
        s,
        r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{color}" stroke-width="{w}"{d}/>"#,
        a.0, a.1, b.0, b.1
    );
}

fn circle(s: &mut String, c: (f64, f64), r: f64, color: &str) {
    let _ = writeln!(
        s,
        r#"<circle cx="{:.2}" cy="{:.2}" r="{r}" fill="{color}" stroke="black" stroke-width="0.5"/>"#,
        c.0, c.1
    );
}

fn polyline(s: &mut String, pts: &[(f64, f64)], st: &Style) {
    let p: Vec<String> = pts.iter().map(|(x, y)| format!("{x:.2},{y:.2}")).collect();
    let d = if st.dash.is_empty() {
        String::new()
    } else {
        format!(r#" stroke-dasharray="{}""#, st.dash)
    };
    let _ = writeln!(
        s,
        r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{}"{d}/>"#,
        p.join(" "),
        st.color,
        st.width
    );
}

fn draw_mark(s: &mut String, m: &Mark, f: &Frame) {
    let px = |(x, y): (f64, f64)| (f.x.map(x), f.y.map(y));
    match m {
        Mark::Line { points, style } => {
            let p: Vec<(f64, f64)> = points.iter().copied().map(px).collect();
            polyline(s, &p, style);
        }
        Mark::Scatter {
            points,
            style,
            radius,
        } => {
            for &p in points {
                circle(s, px(p), *radius, &style.color);
            }
        }
        Mark::Bars {
            values,
            colors,
            value_labels,
            ..
        } => {
            for (i, &v) in values.iter().enumerate() {
                let (xa, xb) = (f.x.map(i as f64 + 0.15), f.x.map(i as f64 + 0.85));
                let (y0, y1) = (f.y.map(0.0), f.y.map(v));
                let _ = writeln!(
                    s,
                    r#"<rect x="{xa:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{}"/>"#,
                    y0.min(y1),
                    xb - xa,
                    (y1 - y0).abs(),
                    colors.get(i).map_or(PALETTE[0], |c| c.as_str())
                );
                if let Some(d) = value_labels {
                    let ty = if v >= 0.0 { y1 - 4.0 } else { y1 + 14.0 };
                    text(
                        s,
                        0.5 * (xa + xb),
                        ty,
                        &format!("{v:.d$}"),
                        11.0,
                        Anchor::Middle,
                        "",
                    );
                }
            }
        }
        Mark::HLine { y, style } => {
            let yy = f.y.map(*y);
            line(
                s,
                (f.left, yy),
                (f.right, yy),
                &style.color,
                style.width,
                &style.dash,
            );
        }
        Mark::VLine { x, style } => {
            let xx = f.x.map(*x);
            line(
                s,
                (xx, f.top),
                (xx, f.bottom),
                &style.color,
                style.width,
                &style.dash,
            );
        }
        Mark::Text {
            at,
            text: t,
            size,
            anchor,
        } => {
            let (x, y) = px(*at);
            text(s, x, y, t, *size, *anchor, "");
        }
        Mark::Contour {
            grid,
            levels,
            style,
            labels,
        } => {
            for &lv in levels {
                draw_contour(s, grid, lv, style, *labels, f);
            }
        }
        Mark::FilledContour { grid, levels } => {
            draw_bands(s, grid, levels, f);
            let st = Style::css("#333").width(0.6);
            for &lv in levels {
                draw_contour(s, grid, lv, &st, Some(label_decimals(levels)), f);
            }
        }
    }
}

fn label_decimals(levels: &[f64]) -> usize {
    let step = levels
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    if step.is_finite() && step > 0.0 {
        (-step.log10().floor()).max(0.0) as usize
            + usize::from((step / 10f64.powf(step.log10().floor()) - 2.5).abs() < 1e-9)
    } else {
        2
    }
}

fn draw_contour(
    s: &mut String,
    grid: &Grid,
    lv: f64,
    st: &Style,
    labels: Option<usize>,
    f: &Frame,
) {
    let segs = contour_segments(grid, lv);
    if segs.is_empty() {
        return;
    }
    let mut d = String::new();
    for ((x0, y0), (x1, y1)) in &segs {
        let _ = write!(
            d,
            "M{:.2} {:.2}L{:.2} {:.2}",
            f.x.map(*x0),
            f.y.map(*y0),
            f.x.map(*x1),
            f.y.map(*y1)
        );
    }
    let dash = if st.dash.is_empty() {
        String::new()
    } else {
        format!(r#" stroke-dasharray="{}""#, st.dash)
    };
    let _ = writeln!(
        s,
        r#"<path d="{d}" fill="none" stroke="{}" stroke-width="{}"{dash}/>"#,
        st.color, st.width
    );
    if let Some(dec) = labels {
        let ((x0, y0), (x1, y1)) = segs[segs.len() / 2];
        let (x, y) = (f.x.map(0.5 * (x0 + x1)), f.y.map(0.5 * (y0 + y1)));
        let _ = writeln!(
            s,
            r#"<text x="{x:.2}" y="{y:.2}" font-size="10" text-anchor="middle" stroke="white" stroke-width="3" paint-order="stroke">{lv:.dec$}</text>"#
        );
    }
}

/// Colour of band `t` in [0, 1] (viridis, five stops interpolated).
pub fn colormap(t: f64) -> String {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let u = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let c = |p: f64, q: f64| (p + u * (q - p)).round() as u8;
    format!("#{:02x}{:02x}{:02x}", c(a.0, b.0), c(a.1, b.1), c(a.2, b.2))
}

fn band_colour(b: usize, levels: &[f64]) -> String {
    colormap(b as f64 / (levels.len().saturating_sub(2)).max(1) as f64)
}

/// The part of a grid cell where `z >= level` (corners and edge crossings, in order).
fn cell_region(c: &[(f64, f64, f64); 4], level: f64) -> Vec<(f64, f64)> {
    let mut poly = vec![];
    for k in 0..4 {
        let (a, b) = (c[k], c[(k + 1) % 4]);
        if a.2 >= level {
            poly.push((a.0, a.1));
        }
        if (a.2 >= level) != (b.2 >= level) {
            let t = (level - a.2) / (b.2 - a.2);
            poly.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
        }
    }
    poly
}

/// Filled bands, painter's style: the lowest band's colour everywhere, then for each higher
/// level the region `z >= level` in that band's colour (whole cells as merged row rectangles
/// drawn with crisp edges, boundary cells as polygons with linear edge crossings).
fn draw_bands(s: &mut String, g: &Grid, levels: &[f64], f: &Frame) {
    if levels.len() < 2 || g.x.len() < 2 || g.y.len() < 2 {
        return;
    }
    let rect = |s: &mut String, x0: f64, x1: f64, y0: f64, y1: f64, col: &str| {
        let (xa, xb, ya, yb) = (f.x.map(x0), f.x.map(x1), f.y.map(y0), f.y.map(y1));
        let _ = writeln!(
            s,
            r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{col}"/>"#,
            xa.min(xb),
            ya.min(yb),
            (xb - xa).abs(),
            (yb - ya).abs()
        );
    };
    let (nx, ny) = (g.x.len(), g.y.len());
    s.push_str("<g shape-rendering=\"crispEdges\">\n");
    rect(
        s,
        g.x[0],
        g.x[nx - 1],
        g.y[0],
        g.y[ny - 1],
        &band_colour(0, levels),
    );
    let mut edges = vec![];
    for k in 1..levels.len() - 1 {
        let (lv, col) = (levels[k], band_colour(k, levels));
        let mut d = String::new();
        for j in 0..ny - 1 {
            let corners = |i: usize| {
                [
                    (g.x[i], g.y[j], g.z[j][i]),
                    (g.x[i + 1], g.y[j], g.z[j][i + 1]),
                    (g.x[i + 1], g.y[j + 1], g.z[j + 1][i + 1]),
                    (g.x[i], g.y[j + 1], g.z[j + 1][i]),
                ]
            };
            let full = |i: usize| corners(i).iter().all(|c| c.2 >= lv);
            let mut i = 0;
            while i < nx - 1 {
                if full(i) {
                    let start = i;
                    while i < nx - 1 && full(i) {
                        i += 1;
                    }
                    rect(s, g.x[start], g.x[i], g.y[j], g.y[j + 1], &col);
                    continue;
                }
                let poly = cell_region(&corners(i), lv);
                if poly.len() >= 3 {
                    for (n, (x, y)) in poly.iter().enumerate() {
                        let _ = write!(
                            d,
                            "{}{:.2} {:.2}",
                            if n == 0 { 'M' } else { 'L' },
                            f.x.map(*x),
                            f.y.map(*y)
                        );
                    }
                    d.push('Z');
                }
                i += 1;
            }
        }
        edges.push((d, col));
    }
    s.push_str("</g>\n");
    for (d, col) in edges.iter().filter(|(d, _)| !d.is_empty()) {
        let _ = writeln!(
            s,
            r#"<path d="{d}" fill="{col}" stroke="{col}" stroke-width="0.6"/>"#
        );
    }
}

fn draw_colour_bar(s: &mut String, levels: &[f64], f: &Frame, width: f64) {
    if levels.len() < 2 {
        return;
    }
    let x = width - 78.0;
    let n = levels.len() - 1;
    let h = (f.bottom - f.top) / n as f64;
    let dec = label_decimals(levels);
    for b in 0..n {
        let y = f.bottom - (b + 1) as f64 * h;
        let _ = writeln!(
            s,
            r##"<rect x="{x:.2}" y="{y:.2}" width="16" height="{h:.2}" fill="{}" stroke="#333" stroke-width="0.5"/>"##,
            band_colour(b, levels)
        );
    }
    for (k, lv) in levels.iter().enumerate() {
        let y = f.bottom - k as f64 * h;
        text(
            s,
            x + 20.0,
            y + 4.0,
            &format!("{lv:.dec$}"),
            11.0,
            Anchor::Start,
            "",
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_render_deterministically() {
        let c = Chart::new(400, 300)
            .title("t <1>")
            .x_label("x")
            .y_label("y")
            .with(Mark::line(
                vec![(0.0, 0.0), (1.0, 2.0)],
                Style::color(1).label("a & b"),
            ))
            .with(Mark::scatter(vec![(0.5, 1.0)], Style::color(2)))
            .with(Mark::HLine {
                y: 1.5,
                style: Style::css("red").dashed(),
            });
        let s = c.to_svg();
        assert_eq!(s, c.to_svg());
        assert!(s.contains("t &lt;1&gt;") && s.contains("a &amp; b"));
        assert!(s.contains("<polyline") && s.contains("<circle") && s.contains("stroke-dasharray"));
        assert!(s.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn bars_and_contours() {
        let cats: Vec<String> = ["E", "H", "G"].iter().map(|s| s.to_string()).collect();
        let b = Chart::new(400, 300)
            .with(Mark::bars(cats, vec![2.6, -0.95, 0.53]))
            .to_svg();
        assert!(b.contains(">E</text>") && b.matches("<rect").count() >= 5);
        let g = Grid::from_fn((0.0, 1.0), (0.0, 1.0), 20, 20, |x, y| x + y);
        let c = Chart::new(400, 300)
            .with(Mark::filled_contour(g.clone(), 5))
            .to_svg();
        assert!(c.contains("<path") && c.contains("#440154"));
        let l = Chart::new(400, 300)
            .with(Mark::contour(g, 4, Style::css("black")))
            .to_svg();
        assert!(l.contains("<path"));
        assert_eq!(colormap(1.0), "#fde725");
    }
}
