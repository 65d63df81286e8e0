//! Orthographic silhouettes: spheres rasterised as disks into a bit image, and its connected parts.
//!
//! Geometry of a view at azimuth `phi`: the camera looks horizontally along `(-sin phi, cos phi, 0)`,
//! the image axis `u` is `(cos phi, sin phi, 0)` (to the right) and `z` is up. Pixels are squares of
//! edge `pixel_m`; column `c` covers `u` in `[(col0 + c) p, (col0 + c + 1) p)` with the grid anchored
//! at `u = 0`, and row `r` covers heights `[r p, (r + 1) p)` above the plate. A pixel is filled when
//! its centre lies inside a disk. Anchoring the grid at the world origin makes the image of a pile
//! independent of what else is in the frame (a far stray sphere widens the image but moves nothing).

use serde::{Deserialize, Serialize};

use super::{MeasureConfig, PileSphere};

/// A binary silhouette of one view, stored column by column as bits (bit `r` of a column = row `r`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Silhouette {
    /// Azimuth of the view (deg).
    pub azimuth_deg: f64,
    /// Pixel edge (m).
    pub pixel_m: f64,
    /// Unit vector of the image `u` axis in the x-y plane.
    pub axis: [f64; 2],
    /// Index of column 0 on the world pixel grid (its left edge is at `u = col0 * pixel_m`).
    pub col0: i64,
    /// Height of the plate, the bottom edge of row 0 (m).
    pub plate_z_m: f64,
    /// Image width (columns).
    pub width: usize,
    /// Image height (rows).
    pub height: usize,
    /// Words of 64 bits per column.
    words_per_col: usize,
    /// Coverage: every pixel inside any disk.
    filled: Vec<u64>,
    /// The pile: the largest connected part (8-neighbour) that touches the plate.
    pile: Vec<u64>,
    /// Per column, the top row of the pile, or -1 where the pile has no pixel.
    top: Vec<i32>,
}

/// A vertical run of filled pixels in one column (rows `lo..=hi`).
#[derive(Clone, Copy, Debug)]
struct Run {
    col: u32,
    lo: u32,
    hi: u32,
}

/// Unit vector of the image `u` axis for azimuth `phi` (rad).
pub fn u_axis(phi: f64) -> [f64; 2] {
    [phi.cos(), phi.sin()]
}

impl Silhouette {
    /// Render the spheres `i` with `keep[i]` seen at azimuth `phi_rad`, in a frame around the
    /// horizontal point `centre` (field of view, plate and pixel size from `cfg`).
    pub fn render(
        spheres: &[PileSphere],
        keep: &[bool],
        phi_rad: f64,
        centre: [f64; 2],
        cfg: &MeasureConfig,
    ) -> Silhouette {
        let (half_width, plate_z) = (cfg.frame_half_width_m, cfg.plate_z_m);
        let (frame_height, pixel) = (cfg.frame_height_m, cfg.pixel_size_m);
        let e = u_axis(phi_rad);
        let uc = centre[0] * e[0] + centre[1] * e[1];
        let (lo, hi) = (uc - half_width, uc + half_width);
        let visible = |s: &PileSphere| {
            let u = s.center[0] * e[0] + s.center[1] * e[1];
            let top = s.center[2] + s.radius - plate_z;
            (u + s.radius > lo && u - s.radius < hi && top > 0.0).then_some(u)
        };
        let (mut umin, mut umax, mut ztop) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        let kept = || spheres.iter().zip(keep).filter(|(_, &k)| k).map(|(s, _)| s);
        for s in kept() {
            if let Some(u) = visible(s) {
                umin = umin.min(u - s.radius);
                umax = umax.max(u + s.radius);
                ztop = ztop.max(s.center[2] + s.radius - plate_z);
            }
        }
        let mut sil = Silhouette {
            azimuth_deg: phi_rad.to_degrees(),
            axis: e,
            pixel_m: pixel,
            plate_z_m: plate_z,
            ..Default::default()
        };
        if umin >= umax {
            return sil;
        }
        let col0 = (umin.max(lo) / pixel).floor();
        sil.col0 = col0 as i64;
        sil.width = ((umax.min(hi) / pixel).ceil() - col0).max(1.0) as usize;
        sil.height = (ztop.min(frame_height) / pixel).ceil().max(1.0) as usize;
        sil.words_per_col = sil.height.div_ceil(64);
        sil.filled = vec![0; sil.width * sil.words_per_col];
        for s in kept() {
            if let Some(u) = visible(s) {
                sil.draw_disk(u, s.center[2] - plate_z, s.radius);
            }
        }
        sil.find_pile((cfg.plate_gap_m / pixel).floor() as u32);
        sil
    }

    /// Fill the pixels whose centres lie inside the disk of centre `(u, z)` (z above the plate), radius `r`.
    fn draw_disk(&mut self, u: f64, z: f64, r: f64) {
        let inv = 1.0 / self.pixel_m;
        let c_lo = ceil_i(self.u_col(u - r) - 0.5).max(0);
        let c_hi = floor_i(self.u_col(u + r) - 0.5).min(self.width as i64 - 1);
        let top = self.height as i64 - 1;
        for c in c_lo..=c_hi {
            let du = self.col_u(c as usize) - u;
            let half = (r * r - du * du).max(0.0).sqrt();
            let r_lo = ceil_i((z - half) * inv - 0.5).max(0);
            let r_hi = floor_i((z + half) * inv - 0.5).min(top);
            if r_lo <= r_hi {
                self.set_span(c as usize, r_lo as usize, r_hi as usize);
            }
        }
    }

    /// Set rows `lo..=hi` of column `col` in the coverage bits.
    fn set_span(&mut self, col: usize, lo: usize, hi: usize) {
        let base = col * self.words_per_col;
        let (w_lo, w_hi) = (lo / 64, hi / 64);
        for w in w_lo..=w_hi {
            let from = if w == w_lo { lo % 64 } else { 0 };
            let to = if w == w_hi { hi % 64 } else { 63 };
            let mask = (u64::MAX >> (63 - to)) & (u64::MAX << from);
            self.filled[base + w] |= mask;
        }
    }

    /// The coverage bits of column `col`.
    fn column<'a>(&self, bits: &'a [u64], col: usize) -> &'a [u64] {
        &bits[col * self.words_per_col..(col + 1) * self.words_per_col]
    }

    /// Label the 8-connected parts by runs and keep as the pile the largest one whose lowest
    /// pixel is in a row `<= max_low_row` (standing on the plate).
    fn find_pile(&mut self, max_low_row: u32) {
        let mut runs = Vec::new();
        let mut starts = Vec::with_capacity(self.width + 1);
        for col in 0..self.width {
            starts.push(runs.len());
            column_runs(self.column(&self.filled, col), col as u32, &mut runs);
        }
        starts.push(runs.len());
        let mut uf = UnionFind::new(runs.len());
        for col in 1..self.width {
            let (prev, cur) = (starts[col - 1]..starts[col], starts[col]..starts[col + 1]);
            join_touching_runs(&runs, prev, cur, &mut uf);
        }
        let mut area = vec![0u64; runs.len()];
        let mut low = vec![u32::MAX; runs.len()];
        for (i, run) in runs.iter().enumerate() {
            let root = uf.find(i);
            area[root] += u64::from(run.hi - run.lo + 1);
            low[root] = low[root].min(run.lo);
        }
        let best = (0..runs.len())
            .filter(|&i| low[i] <= max_low_row)
            .max_by_key(|&i| (area[i], std::cmp::Reverse(i)));
        self.pile = vec![0; self.filled.len()];
        self.top = vec![-1; self.width];
        let Some(best) = best else { return };
        for (i, run) in runs.iter().enumerate() {
            if uf.find(i) == best {
                self.mark_pile(run);
            }
        }
    }

    /// Copy a run into the pile bits and raise the column's top.
    fn mark_pile(&mut self, run: &Run) {
        let col = run.col as usize;
        let base = col * self.words_per_col;
        for r in run.lo..=run.hi {
            self.pile[base + r as usize / 64] |= 1u64 << (r % 64);
        }
        self.top[col] = self.top[col].max(run.hi as i32);
    }

    /// True when pixel (col, row) is covered by any disk.
    pub fn is_filled(&self, col: usize, row: usize) -> bool {
        bit(self.column(&self.filled, col), row)
    }

    /// True when pixel (col, row) belongs to the pile (the plate-connected main part).
    pub fn is_pile(&self, col: usize, row: usize) -> bool {
        bit(self.column(&self.pile, col), row)
    }

    /// True when the pixel under the centre of `s` belongs to the pile in this view.
    pub fn pile_holds(&self, s: &PileSphere) -> bool {
        let e = self.axis;
        let c = floor_i(self.u_col(s.center[0] * e[0] + s.center[1] * e[1]));
        let r = floor_i((s.center[2] - self.plate_z_m) / self.pixel_m);
        let inside = c >= 0 && r >= 0 && c < self.width as i64 && r < self.height as i64;
        inside && self.is_pile(c as usize, r as usize)
    }

    /// Top row of the pile in column `col`, or `None` where the pile has no pixel.
    pub fn top_row(&self, col: usize) -> Option<usize> {
        usize::try_from(self.top[col]).ok()
    }

    /// World `u` of the centre of column `col` (m).
    pub fn col_u(&self, col: usize) -> f64 {
        ((self.col0 + col as i64) as f64 + 0.5) * self.pixel_m
    }

    /// Column holding world coordinate `u` (may lie outside the image).
    pub fn u_col(&self, u: f64) -> f64 {
        u / self.pixel_m - self.col0 as f64
    }

    /// True when the pile has at least one pixel.
    pub fn has_pile(&self) -> bool {
        self.top.iter().any(|&t| t >= 0)
    }
}

/// Largest integer `<= x` (a cast, much cheaper than `f64::floor` on baseline x86-64).
fn floor_i(x: f64) -> i64 {
    let i = x as i64;
    i - ((i as f64) > x) as i64
}

/// Smallest integer `>= x`.
fn ceil_i(x: f64) -> i64 {
    let i = x as i64;
    i + ((i as f64) < x) as i64
}

/// Bit `row` of a column.
fn bit(col: &[u64], row: usize) -> bool {
    col[row / 64] >> (row % 64) & 1 == 1
}

/// Append the runs of set bits of one column to `out`, bottom to top.
fn column_runs(words: &[u64], col: u32, out: &mut Vec<Run>) {
    let n = words.len() * 64;
    let mut r = 0;
    while let Some(lo) = next_bit(words, r, false) {
        let end = next_bit(words, lo, true).unwrap_or(n);
        out.push(Run {
            col,
            lo: lo as u32,
            hi: (end - 1) as u32,
        });
        r = end;
    }
}

/// First row `>= from` whose bit is set (`zero = false`) or clear (`zero = true`).
fn next_bit(words: &[u64], from: usize, zero: bool) -> Option<usize> {
    let flip = if zero { u64::MAX } else { 0 };
    let mut w = from / 64;
    if w >= words.len() {
        return None;
    }
    let mut m = (words[w] ^ flip) & (u64::MAX << (from % 64));
    while m == 0 {
        w += 1;
        if w == words.len() {
            return None;
        }
        m = words[w] ^ flip;
    }
    Some(w * 64 + m.trailing_zeros() as usize)
}

/// Union the runs of two neighbouring columns that touch (8-neighbour: rows overlap or are adjacent).
fn join_touching_runs(
    runs: &[Run],
    prev: std::ops::Range<usize>,
    cur: std::ops::Range<usize>,
    uf: &mut UnionFind,
) {
    let (mut i, mut j) = (prev.start, cur.start);
    while i < prev.end && j < cur.end {
        let (a, b) = (runs[i], runs[j]);
        if a.lo <= b.hi + 1 && b.lo <= a.hi + 1 {
            uf.union(i, j);
        }
        if a.hi < b.hi {
            i += 1;
        } else {
            j += 1;
        }
    }
}

/// Disjoint sets with path halving.
struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    /// `n` singletons.
    fn new(n: usize) -> Self {
        UnionFind {
            parent: (0..n).collect(),
        }
    }
    /// Representative of `i`'s set.
    fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] != i {
            self.parent[i] = self.parent[self.parent[i]];
            i = self.parent[i];
        }
        i
    }
    /// Merge the sets of `a` and `b` (the smaller index becomes the root, for determinism).
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            let (lo, hi) = (ra.min(rb), ra.max(rb));
            self.parent[hi] = lo;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(x: f64, y: f64, z: f64, r: f64) -> PileSphere {
        PileSphere {
            center: [x, y, z],
            radius: r,
        }
    }

    fn cfg(pixel: f64) -> MeasureConfig {
        MeasureConfig {
            pixel_size_m: pixel,
            ..Default::default()
        }
    }

    #[test]
    fn disk_area_matches_circle() {
        let s = [sphere(0.0, 0.0, 0.01, 0.01)];
        let sil = Silhouette::render(&s, &[true; 4][..s.len()], 0.0, [0.0, 0.0], &cfg(1e-4));
        let mut n = 0;
        for c in 0..sil.width {
            for r in 0..sil.height {
                n += sil.is_pile(c, r) as usize;
            }
        }
        let area = n as f64 * 1e-8;
        let exact = std::f64::consts::PI * 1e-4;
        assert!((area / exact - 1.0).abs() < 0.01, "{area} vs {exact}");
        assert_eq!(sil.top_row(sil.u_col(0.0) as usize), Some(199));
    }

    #[test]
    fn floating_and_far_disks_are_not_pile() {
        let s = [
            sphere(0.0, 0.0, 0.01, 0.01),
            sphere(0.1, 0.0, 0.002, 0.002), // apart on the plate, smaller
            sphere(0.0, 0.0, 0.05, 0.005),  // floating above
            sphere(0.0, 0.3, 0.01, 0.01),   // behind the first: same silhouette
        ];
        let sil = Silhouette::render(&s, &[true; 4][..s.len()], 0.0, [0.0, 0.0], &cfg(5e-4));
        let c_far = sil.u_col(0.1) as usize;
        assert!(sil.is_filled(c_far, 1) && !sil.is_pile(c_far, 1));
        assert_eq!(sil.top_row(c_far), None);
        assert_eq!(sil.top_row(sil.u_col(0.0) as usize), Some(39));
    }

    #[test]
    fn runs_split_at_word_edges() {
        let words = [u64::MAX << 60, 0b1011];
        let mut runs = Vec::new();
        column_runs(&words, 0, &mut runs);
        let spans: Vec<_> = runs.iter().map(|r| (r.lo, r.hi)).collect();
        assert_eq!(spans, vec![(60, 65), (67, 67)]);
    }
}
