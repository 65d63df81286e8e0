//! Pictures of a measurement (PNG): every silhouette with its boundary points, the slope band,
//! the fitted flank lines and the angles written on it, plus the 3D surface points and their line.
//!
//! All panels share one scale in both directions, so a drawn angle is the true angle. Colours:
//! pile dark grey, other filled pixels (parts apart from the pile) light grey, boundary points
//! used by the fit red (left) and blue (right), boundary points outside the band orange, fitted
//! lines green (under the points), slope band dashed grey, plate black, pile axis dotted.

use std::path::Path;

use image::{Rgb, RgbImage};

use super::boundary::{self, boundary_height};
use super::font::{ink, GLYPH_H, GLYPH_W};
use super::{LineFit, Measurement, ViewResult};
use crate::error::{Error, Result};

/// Widest panel in picture pixels; the silhouette is shrunk by an integer factor to fit.
const MAX_PANEL_W: usize = 640;
/// Narrowest panel in picture pixels (room for its label).
const MIN_PANEL_W: usize = 600;
/// Font magnification.
const TEXT_SCALE: usize = 2;
/// Height of one text line in picture pixels.
const LINE_H: usize = (GLYPH_H + 3) * TEXT_SCALE;

const WHITE: Rgb<u8> = Rgb([255, 255, 255]);
const BLACK: Rgb<u8> = Rgb([0, 0, 0]);
const PILE: Rgb<u8> = Rgb([120, 120, 120]);
const APART: Rgb<u8> = Rgb([205, 205, 205]);
const LEFT: Rgb<u8> = Rgb([220, 30, 30]);
const RIGHT: Rgb<u8> = Rgb([30, 70, 230]);
const UNUSED: Rgb<u8> = Rgb([240, 160, 40]);
const LINE: Rgb<u8> = Rgb([0, 160, 0]);
const GUIDE: Rgb<u8> = Rgb([90, 90, 90]);
const SURFACE: Rgb<u8> = Rgb([120, 40, 160]);

/// Write the picture of `m` as a PNG file at `path`.
pub fn write_picture(path: &Path, m: &Measurement) -> Result<()> {
    let img = render_picture(m)?;
    img.save(path).map_err(|e| match e {
        image::ImageError::IoError(io) => Error::io(path, io),
        other => Error::invalid(format!("{}: {other}", path.display())),
    })
}

/// The world window of one panel and its mapping to picture pixels.
#[derive(Clone, Copy)]
struct Panel {
    /// Picture pixel of the panel's top-left corner.
    x0: usize,
    y0: usize,
    /// Panel size in picture pixels.
    w: usize,
    h: usize,
    /// World `u` (or radius) at the panel's left edge (m).
    u_left: f64,
    /// Height above the plate at the top edge of the drawing area (m).
    z_top: f64,
    /// Metres per picture pixel.
    scale: f64,
}

impl Panel {
    /// Picture pixel of world point (u, h above the plate), if inside the panel.
    fn at(&self, u: f64, h: f64) -> Option<(u32, u32)> {
        let x = ((u - self.u_left) / self.scale).floor();
        let y = ((self.z_top - h) / self.scale).floor() + LINE_H as f64;
        let inside = x >= 0.0 && y >= 0.0 && x < self.w as f64 && y < self.h as f64;
        inside.then(|| ((self.x0 + x as usize) as u32, (self.y0 + y as usize) as u32))
    }
}

/// Draw the picture of a measurement.
pub fn render_picture(m: &Measurement) -> Result<RgbImage> {
    let first = m.views.first().filter(|v| v.silhouette.width > 0);
    let Some(first) = first else {
        return Err(Error::invalid(
            "picture: the measurement holds no silhouettes",
        ));
    };
    let pixel = first.silhouette.pixel_m;
    let half_w = m.views.iter().map(half_extent).fold(0.0, f64::max) * 1.08 + 10.0 * pixel;
    let factor = ((2.0 * half_w / pixel) / MAX_PANEL_W as f64)
        .ceil()
        .max(1.0);
    let scale = factor * pixel;
    let w = ((2.0 * half_w / scale).ceil() as usize).max(MIN_PANEL_W);
    let half_w = 0.5 * w as f64 * scale;
    let z_top = m.pile_height_m * 1.12 + 4.0 * scale;
    let h = LINE_H + ((z_top + 6.0 * scale) / scale).ceil() as usize;
    let cols = 2;
    let rows = (m.views.len() + 1).div_ceil(cols);
    let (gap, head) = (8, 4 * LINE_H);
    let mut img = RgbImage::from_pixel(
        (cols * (w + gap) + gap) as u32,
        (head + rows * (h + gap) + gap) as u32,
        WHITE,
    );
    header(&mut img, m, gap);
    for (i, v) in m.views.iter().enumerate() {
        let (x0, y0) = (gap + (i % cols) * (w + gap), head + (i / cols) * (h + gap));
        let u_left = v.axis_u_m - half_w;
        let panel = Panel {
            x0,
            y0,
            w,
            h,
            u_left,
            z_top,
            scale,
        };
        draw_view(&mut img, &panel, v, m);
    }
    let k = m.views.len();
    let (x0, y0) = (gap + (k % cols) * (w + gap), head + (k / cols) * (h + gap));
    let u_left = -0.04 * half_w;
    draw_surface(
        &mut img,
        &Panel {
            x0,
            y0,
            w,
            h,
            u_left,
            z_top,
            scale,
        },
        m,
    );
    Ok(img)
}

/// Largest horizontal distance from the axis to the pile's silhouette in one view (m).
fn half_extent(v: &ViewResult) -> f64 {
    let s = &v.silhouette;
    (0..s.width)
        .filter(|&c| s.top_row(c).is_some())
        .map(|c| (s.col_u(c) - v.axis_u_m).abs())
        .fold(0.0, f64::max)
}

/// The title lines: both methods' angles, height, base radius, settings.
fn header(img: &mut RgbImage, m: &Measurement, x: usize) {
    let s = &m.surface;
    let l1 = format!(
        "ANGLE OF REPOSE {:.2} +- {:.2} DEG  (SILHOUETTES, {} VIEWS X 2 FLANKS)",
        m.angle_deg,
        m.angle_sd_deg,
        m.views.len()
    );
    let l2 = format!(
        "3D SURFACE {:.2} +- {:.2} DEG  HEIGHT {:.1} MM  BASE RADIUS {:.1} MM",
        s.angle_deg,
        s.angle_sd_deg,
        m.pile_height_m * 1e3,
        m.pile_base_radius_m * 1e3,
    );
    let l3 = format!(
        "FIT BAND {:.0}-{:.0} % OF HEIGHT  PIXEL {:.2} MM  RED/BLUE USED, ORANGE LEFT OUT",
        m.config.band_low * 100.0,
        m.config.band_high * 100.0,
        m.config.pixel_size_m * 1e3
    );
    for (i, l) in [l1, l2, l3].iter().enumerate() {
        text(img, x, 4 + i * LINE_H, l, BLACK);
    }
}

/// One silhouette panel.
fn draw_view(img: &mut RgbImage, p: &Panel, v: &ViewResult, m: &Measurement) {
    let s = &v.silhouette;
    for c in 0..s.width {
        let u = s.col_u(c);
        for r in 0..s.height {
            let colour = if s.is_pile(c, r) {
                PILE
            } else if s.is_filled(c, r) {
                APART
            } else {
                continue;
            };
            put(img, p.at(u, (r as f64 + 0.5) * s.pixel_m), colour);
        }
    }
    guides(img, p, v.band.low_m, v.band.high_m);
    dotted_vertical(img, p, v.axis_u_m, m.pile_height_m * 1.1);
    for f in [&v.left, &v.right] {
        fitted_line(img, p, &f.line, v.height_m);
    }
    for c in 0..s.width {
        if let Some(h) = boundary_height(s, c) {
            dot(img, p.at(s.col_u(c), h), UNUSED, 2);
        }
    }
    let used = boundary::flanks(s, m.config.band_low, m.config.band_high).unwrap_or_default();
    for (pts, colour) in [(&used.left, LEFT), (&used.right, RIGHT)] {
        pts.iter()
            .for_each(|&(u, h)| dot(img, p.at(u, h), colour, 2));
    }
    let label = format!(
        "AZ {:.1}  L {:.2}  R {:.2}  MEAN {:.2} DEG",
        v.azimuth_deg, v.left.angle_deg, v.right.angle_deg, v.angle_deg
    );
    text(img, p.x0 + 2, p.y0 + 2, &label, BLACK);
}

/// The 3D surface panel: cell top points against radius, with the pooled line.
fn draw_surface(img: &mut RgbImage, p: &Panel, m: &Measurement) {
    let s = &m.surface;
    guides(img, p, s.band.low_m, s.band.high_m);
    for q in &s.points {
        let colour = if s.band.contains(q.h_m) {
            SURFACE
        } else {
            UNUSED
        };
        dot(img, p.at(q.rho_m, q.h_m), colour, 2);
    }
    fitted_line(img, p, &s.pooled, s.height_m);
    let label = format!(
        "3D H(R): POOLED {:.2}  SECTORS {:.2} +- {:.2} DEG",
        s.pooled_angle_deg, s.angle_deg, s.angle_sd_deg
    );
    text(img, p.x0 + 2, p.y0 + 2, &label, BLACK);
}

/// The plate line and the dashed edges of the slope band.
fn guides(img: &mut RgbImage, p: &Panel, low: f64, high: f64) {
    for x in 0..p.w {
        let u = p.u_left + (x as f64 + 0.5) * p.scale;
        put(img, p.at(u, -0.5 * p.scale), BLACK);
        put(img, p.at(u, -1.5 * p.scale), BLACK);
        if x % 8 < 4 {
            put(img, p.at(u, low), GUIDE);
            put(img, p.at(u, high), GUIDE);
        }
    }
}

/// A dotted vertical line at world `u` from the plate up to `top` (m).
fn dotted_vertical(img: &mut RgbImage, p: &Panel, u: f64, top: f64) {
    let n = (top / p.scale) as usize;
    for i in (0..n).filter(|i| i % 6 < 2) {
        put(img, p.at(u, i as f64 * p.scale), GUIDE);
    }
}

/// A fitted line from the plate up to height `top`, one pixel wide (drawn under the points).
fn fitted_line(img: &mut RgbImage, p: &Panel, line: &LineFit, top: f64) {
    let steps = (2.0 * top / p.scale / line.slope.abs().atan().sin().max(0.05)) as usize + 2;
    for i in 0..=steps {
        let h = top * i as f64 / steps as f64;
        put(img, p.at(line.x_at(h), h), LINE);
    }
}

/// Set one picture pixel if given.
fn put(img: &mut RgbImage, at: Option<(u32, u32)>, colour: Rgb<u8>) {
    if let Some((x, y)) = at {
        img.put_pixel(x, y, colour);
    }
}

/// A square dot of `size` pixels with its corner at `at`.
fn dot(img: &mut RgbImage, at: Option<(u32, u32)>, colour: Rgb<u8>, size: u32) {
    let Some((x, y)) = at else { return };
    for (dx, dy) in (0..size).flat_map(|a| (0..size).map(move |b| (a, b))) {
        if x + dx < img.width() && y + dy < img.height() {
            img.put_pixel(x + dx, y + dy, colour);
        }
    }
}

/// Write `s` with its top-left corner at (`x`, `y`).
fn text(img: &mut RgbImage, x: usize, y: usize, s: &str, colour: Rgb<u8>) {
    for (i, c) in s.chars().enumerate() {
        let cx = x + i * (GLYPH_W + 1) * TEXT_SCALE;
        for (fx, fy) in (0..GLYPH_W).flat_map(|a| (0..GLYPH_H).map(move |b| (a, b))) {
            if ink(c, fx, fy) {
                let at = ((cx + fx * TEXT_SCALE) as u32, (y + fy * TEXT_SCALE) as u32);
                dot(img, Some(at), colour, TEXT_SCALE as u32);
            }
        }
    }
}
