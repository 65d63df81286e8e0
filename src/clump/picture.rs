//! Pictures of a clump: three shaded orthographic views (top, side, end) like the paper's
//! Fig. 5, rendered with a z-buffer to PNG.

use super::ClumpModel;
use crate::error::{Error, Result};
use image::{ImageEncoder, Rgb, RgbImage};

/// View axes (right, up, towards the viewer) in body coordinates, and the view's title.
const VIEWS: [([usize; 3], [f64; 3]); 3] = [
    ([0, 1, 2], [1.0, 1.0, 1.0]),  // top: x right, y up, looking down z
    ([0, 2, 1], [1.0, 1.0, -1.0]), // side: x right, z up, looking along +y
    ([1, 2, 0], [1.0, 1.0, 1.0]),  // end: y right, z up, looking along -x
];

/// Colour of surface spheres (peanut tan) and core spheres (grey).
const SURFACE_RGB: [f64; 3] = [0.86, 0.66, 0.42];
const CORE_RGB: [f64; 3] = [0.55, 0.55, 0.6];

/// Render the three views side by side, `px_per_length` pixels across the clump's length.
pub fn render(model: &ClumpModel, px_per_length: u32) -> RgbImage {
    let h = model.half_extents();
    let scale = px_per_length as f64 / (2.0 * h[0].max(h[1]).max(h[2]));
    let pad = 12u32;
    let sizes: Vec<(u32, u32)> = VIEWS
        .iter()
        .map(|(ax, _)| {
            let w = (2.0 * h[ax[0]] * scale).ceil() as u32 + 2;
            let hh = (2.0 * h[ax[1]] * scale).ceil() as u32 + 2;
            (w, hh)
        })
        .collect();
    let width = sizes.iter().map(|s| s.0 + pad).sum::<u32>() + pad;
    let height = sizes.iter().map(|s| s.1).max().unwrap_or(1) + 2 * pad;
    let mut img = RgbImage::from_pixel(width, height, Rgb([255, 255, 255]));
    let mut x0 = pad;
    for ((ax, sign), (w, hh)) in VIEWS.iter().zip(&sizes) {
        let y0 = pad + (height - 2 * pad - hh) / 2;
        draw_view(model, &mut img, (x0, y0, *w, *hh), ax, sign, scale, h);
        x0 += w + pad;
    }
    img
}

/// Draw one orthographic view into the panel (x0, y0, w, h) of `img`.
fn draw_view(
    model: &ClumpModel,
    img: &mut RgbImage,
    panel: (u32, u32, u32, u32),
    ax: &[usize; 3],
    sign: &[f64; 3],
    scale: f64,
    half: [f64; 3],
) {
    let (x0, y0, w, h) = panel;
    let mut zbuf = vec![f64::NEG_INFINITY; (w * h) as usize];
    let light = nalgebra::Vector3::new(-0.4, 0.5, 0.77).normalize();
    for s in &model.spheres {
        let cu = (s.center[ax[0]] * sign[0] + half[ax[0]]) * scale + 1.0;
        let cv = (half[ax[1]] - s.center[ax[1]] * sign[1]) * scale + 1.0;
        let cz = s.center[ax[2]] * sign[2];
        let r = s.radius * scale;
        let (u0, u1) = (
            (cu - r).floor().max(0.0) as u32,
            ((cu + r).ceil() as u32).min(w - 1),
        );
        let (v0, v1) = (
            (cv - r).floor().max(0.0) as u32,
            ((cv + r).ceil() as u32).min(h - 1),
        );
        let base = if s.surface { SURFACE_RGB } else { CORE_RGB };
        for v in v0..=v1 {
            for u in u0..=u1 {
                let (du, dv) = (u as f64 + 0.5 - cu, -(v as f64 + 0.5 - cv));
                let q = r * r - du * du - dv * dv;
                if q <= 0.0 {
                    continue;
                }
                let dz = q.sqrt();
                let depth = cz + dz / scale;
                let k = (v * w + u) as usize;
                if depth <= zbuf[k] {
                    continue;
                }
                zbuf[k] = depth;
                let n = nalgebra::Vector3::new(du, dv, dz) / r;
                let lam = 0.25 + 0.75 * n.dot(&light).max(0.0);
                let px = base.map(|c| (255.0 * (c * lam).min(1.0)) as u8);
                img.put_pixel(x0 + u, y0 + v, Rgb(px));
            }
        }
    }
}

/// The views as PNG bytes.
pub fn render_png(model: &ClumpModel, px_per_length: u32) -> Result<Vec<u8>> {
    let img = render(model, px_per_length);
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| Error::invalid(format!("PNG encoding failed: {e}")))?;
    Ok(out)
}

/// The three views as SVG: circles of each view drawn far to near (painter's order).
pub fn render_svg(model: &ClumpModel) -> String {
    let h = model.half_extents();
    let scale = 400.0 / (2.0 * h[0].max(h[1]).max(h[2]));
    let pad = 12.0;
    let mut body = String::new();
    let mut x0 = pad;
    let mut height: f64 = 0.0;
    for (ax, sign) in VIEWS.iter() {
        let (w, hh) = (2.0 * h[ax[0]] * scale, 2.0 * h[ax[1]] * scale);
        height = height.max(hh);
        let mut order: Vec<usize> = (0..model.spheres.len()).collect();
        let depth = |i: usize| model.spheres[i].center[ax[2]] * sign[2];
        order.sort_by(|&i, &j| depth(i).total_cmp(&depth(j)).then(i.cmp(&j)));
        for i in order {
            let s = &model.spheres[i];
            let cx = x0 + (s.center[ax[0]] * sign[0] + h[ax[0]]) * scale;
            let cy = pad + (h[ax[1]] - s.center[ax[1]] * sign[1]) * scale;
            let fill = if s.surface { "url(#s)" } else { "url(#c)" };
            body.push_str(&format!(
                "<circle cx=\"{cx:.2}\" cy=\"{cy:.2}\" r=\"{:.2}\" fill=\"{fill}\"/>\n",
                s.radius * scale
            ));
        }
        x0 += w + pad;
    }
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.0}\" height=\"{:.0}\">\n<defs>\
         <radialGradient id=\"s\" cx=\"0.35\" cy=\"0.35\"><stop offset=\"0\" stop-color=\"#f6dcb4\"/>\
         <stop offset=\"1\" stop-color=\"#8a6236\"/></radialGradient><radialGradient id=\"c\" \
         cx=\"0.35\" cy=\"0.35\"><stop offset=\"0\" stop-color=\"#ddd\"/><stop offset=\"1\" \
         stop-color=\"#666\"/></radialGradient></defs>\n<rect width=\"100%\" height=\"100%\" \
         fill=\"white\"/>\n{body}</svg>\n",
        x0,
        height + 2.0 * pad
    )
}
