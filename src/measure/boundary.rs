//! The top boundary of a silhouette, its crest, and the slope band that excludes crest and toe.
//!
//! Rule (shared with the 3D surface method): with `H` the pile height above the plate, a boundary
//! point at height `h` belongs to the slope region when `band_low * H <= h <= band_high * H`
//! (defaults 0.15 and 0.85). The crest splits the profile into the left and right flank: it is the
//! middle of the columns that reach the maximum height.

use serde::{Deserialize, Serialize};

use super::silhouette::Silhouette;

/// The heights (m above the plate) between which boundary points count as slope.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SlopeBand {
    /// Lower edge (m above the plate): below is the toe.
    pub low_m: f64,
    /// Upper edge (m above the plate): above is the crest.
    pub high_m: f64,
}

impl SlopeBand {
    /// The band for a pile of height `height` and fractions `low`, `high` of it.
    pub fn new(height: f64, low: f64, high: f64) -> Self {
        SlopeBand {
            low_m: low * height,
            high_m: high * height,
        }
    }
    /// True when height `h` (m above the plate) lies in the band.
    pub fn contains(&self, h: f64) -> bool {
        h >= self.low_m && h <= self.high_m
    }
}

/// The boundary of one view split at the crest, keeping only the points in the slope band.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Flanks {
    /// Pile height in this view (m above the plate).
    pub height_m: f64,
    /// World `u` of the crest (m).
    pub crest_u_m: f64,
    /// The slope band used.
    pub band: SlopeBand,
    /// Left flank points `(u, h)`: world `u` (m), height above the plate (m).
    pub left: Vec<(f64, f64)>,
    /// Right flank points `(u, h)`.
    pub right: Vec<(f64, f64)>,
}

/// Height above the plate of the top edge of the pile's highest pixel in column `col`.
pub fn boundary_height(sil: &Silhouette, col: usize) -> Option<f64> {
    sil.top_row(col).map(|r| (r + 1) as f64 * sil.pixel_m)
}

/// Split the top boundary of `sil` at its crest and keep the points inside the slope band.
pub fn flanks(sil: &Silhouette, band_low: f64, band_high: f64) -> Option<Flanks> {
    let heights = (0..sil.width).filter_map(|c| boundary_height(sil, c).map(|h| (c, h)));
    let height = heights.clone().map(|(_, h)| h).fold(0.0, f64::max);
    if height <= 0.0 {
        return None;
    }
    let mut at_max = heights
        .clone()
        .filter(|&(_, h)| h == height)
        .map(|(c, _)| c);
    let first = at_max.next()?;
    let last = at_max.next_back().unwrap_or(first);
    let crest = (first + last) as f64 / 2.0;
    let band = SlopeBand::new(height, band_low, band_high);
    let mut out = Flanks {
        height_m: height,
        crest_u_m: ((sil.col0 as f64 + crest) + 0.5) * sil.pixel_m,
        band,
        ..Default::default()
    };
    for (c, h) in heights.filter(|&(_, h)| band.contains(h)) {
        let p = (sil.col_u(c), h);
        if (c as f64) < crest {
            out.left.push(p);
        } else if (c as f64) > crest {
            out.right.push(p);
        }
    }
    Some(out)
}
