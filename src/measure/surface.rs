//! The 3D cross-check: free-surface height against radius from the pile axis.
//!
//! The plate is cut into square x-y cells (edge `surface_cell_m`, anchored at the world origin).
//! Each cell keeps the highest sphere top above it and where that sphere's centre is; its point is
//! `(rho, h)` = (horizontal distance of that centre from the axis, top height above the plate).
//! Only cells 8-connected to the cell under the axis count (strays apart from the pile drop out).
//! The points in the slope band (same rule as the silhouettes) are fitted by a line `h(rho)` in
//! each of `surface_sectors` azimuthal sectors; angle = `atan(|slope|)`. A sector with fewer
//! than `min_fit_points` band points (a small or lopsided pile) takes the angle of the line
//! through the band points of all sectors; too few of those is an error.

use serde::{Deserialize, Serialize};

use super::boundary::SlopeBand;
use super::fit::{mean_sd, LineFit};
use super::{MeasureConfig, PileSphere};
use crate::error::{Error, Result};

/// One surface cell of the pile: its top point in cylindrical coordinates about the axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SurfacePoint {
    /// Horizontal distance from the axis of the highest sphere's centre (m).
    pub rho_m: f64,
    /// Height of that sphere's top above the plate (m).
    pub h_m: f64,
    /// Azimuthal sector index.
    pub sector: usize,
}

/// Result of the 3D surface method.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SurfaceResult {
    /// Mean of the sector angles (deg).
    pub angle_deg: f64,
    /// Sample standard deviation of the sector angles (deg).
    pub angle_sd_deg: f64,
    /// Angle of each azimuthal sector (deg), sector `k` covering azimuths `[k, k + 1) * 360 / n`.
    pub angles_by_sector: Vec<f64>,
    /// One line through the band points of all sectors together.
    pub pooled: LineFit,
    /// Angle of the pooled line (deg).
    pub pooled_angle_deg: f64,
    /// Pile height: highest sphere top of the pile above the plate (m).
    pub height_m: f64,
    /// The slope band used.
    pub band: SlopeBand,
    /// The top point of every pile cell (for pictures); not serialised.
    #[serde(skip)]
    pub points: Vec<SurfacePoint>,
}

/// Highest sphere top per cell over a square window of cells.
pub(crate) struct TopGrid {
    /// Cell edge (m).
    cell: f64,
    /// World index of the first cell in x and y.
    i0: i64,
    j0: i64,
    /// Cells per side.
    n: usize,
    /// Highest top per cell (m above the plate), NEG_INFINITY when empty.
    top: Vec<f64>,
    /// Centre (x, y) of the sphere that gave the top.
    at: Vec<[f64; 2]>,
}

impl TopGrid {
    /// Drop every sphere with `keep[i]` that lies above the plate, in the field of view around
    /// `centre`, into its cell of edge `surface_cell_m`.
    pub(crate) fn build(
        spheres: &[PileSphere],
        keep: &[bool],
        centre: [f64; 2],
        cfg: &MeasureConfig,
    ) -> Self {
        let (half, cell) = (cfg.frame_half_width_m, cfg.surface_cell_m);
        let i0 = ((centre[0] - half) / cell).floor() as i64;
        let j0 = ((centre[1] - half) / cell).floor() as i64;
        let n = (((centre[0] + half) / cell).floor() as i64 - i0 + 1).max(1) as usize;
        let mut g = TopGrid {
            cell,
            i0,
            j0,
            n,
            top: vec![f64::NEG_INFINITY; n * n],
            at: vec![[0.0; 2]; n * n],
        };
        for (s, _) in spheres.iter().zip(keep).filter(|(_, &k)| k) {
            let h = s.center[2] + s.radius - cfg.plate_z_m;
            match g.index(s) {
                Some(k) if h > 0.0 && h > g.top[k] => {
                    g.top[k] = h;
                    g.at[k] = [s.center[0], s.center[1]];
                }
                _ => {}
            }
        }
        g
    }

    /// Flat index of the cell under the centre of `s`, if inside the window.
    pub(crate) fn index(&self, s: &PileSphere) -> Option<usize> {
        let i = (s.center[0] / self.cell).floor() as i64 - self.i0;
        let j = (s.center[1] / self.cell).floor() as i64 - self.j0;
        let n = self.n as i64;
        (i >= 0 && j >= 0 && i < n && j < n).then(|| (j * n + i) as usize)
    }

    /// True when some sphere lies in cell `k`.
    fn occupied(&self, k: usize) -> bool {
        self.top[k] > f64::NEG_INFINITY
    }

    /// The occupied cells 8-connected to `start` that are not yet `seen` (marks them seen).
    fn flood(&self, start: usize, seen: &mut [bool]) -> Vec<usize> {
        let (mut stack, mut out) = (vec![start], Vec::new());
        seen[start] = true;
        let n = self.n as i64;
        while let Some(k) = stack.pop() {
            out.push(k);
            let (i, j) = ((k as i64) % n, (k as i64) / n);
            for (di, dj) in NEIGHBOURS {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= n || b >= n {
                    continue;
                }
                let q = (b * n + a) as usize;
                if !seen[q] && self.occupied(q) {
                    seen[q] = true;
                    stack.push(q);
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// The occupied cells 8-connected to the occupied cell nearest to `axis`.
    fn pile_cells(&self, axis: [f64; 2]) -> Vec<usize> {
        let probe = PileSphere {
            center: [axis[0], axis[1], 0.0],
            radius: 0.0,
        };
        let start = self.index(&probe).filter(|&k| self.occupied(k));
        match start.or_else(|| self.nearest_occupied(axis)) {
            Some(k) => self.flood(k, &mut vec![false; self.top.len()]),
            None => Vec::new(),
        }
    }

    /// Mask of the cells of the largest 8-connected group of occupied cells.
    pub(crate) fn largest_group(&self) -> Vec<bool> {
        let mut seen = vec![false; self.top.len()];
        let mut best: Vec<usize> = Vec::new();
        for k in 0..self.top.len() {
            if self.occupied(k) && !seen[k] {
                let group = self.flood(k, &mut seen);
                if group.len() > best.len() {
                    best = group;
                }
            }
        }
        let mut mask = vec![false; self.top.len()];
        best.into_iter().for_each(|k| mask[k] = true);
        mask
    }

    /// The occupied cell whose sphere centre is nearest to `p`.
    fn nearest_occupied(&self, p: [f64; 2]) -> Option<usize> {
        let d2 = |k: usize| (self.at[k][0] - p[0]).powi(2) + (self.at[k][1] - p[1]).powi(2);
        (0..self.top.len())
            .filter(|&k| self.occupied(k))
            .min_by(|&a, &b| d2(a).total_cmp(&d2(b)))
    }
}

/// Mask of the spheres of the pile's footprint: those above the plate whose centre lies in the
/// largest 8-connected group of occupied plan-view cells (a seed that rolled away is dropped).
pub(crate) fn footprint(
    spheres: &[PileSphere],
    centre: [f64; 2],
    cfg: &MeasureConfig,
) -> Vec<bool> {
    let grid = TopGrid::build(spheres, &vec![true; spheres.len()], centre, cfg);
    let group = grid.largest_group();
    spheres
        .iter()
        .map(|s| {
            let above = s.center[2] + s.radius > cfg.plate_z_m;
            above && grid.index(s).is_some_and(|k| group[k])
        })
        .collect()
}

/// The eight neighbours of a cell.
const NEIGHBOURS: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// The surface angle of the pile about the vertical axis through `axis` (x, y in m), from the
/// spheres `i` with `keep[i]` (e.g. those on the pile in every silhouette: no spheres in flight).
pub fn surface_angle(
    spheres: &[PileSphere],
    keep: &[bool],
    axis: [f64; 2],
    cfg: &MeasureConfig,
) -> Result<SurfaceResult> {
    if keep.len() != spheres.len() {
        return Err(Error::invalid(
            "surface_angle: keep and spheres differ in length",
        ));
    }
    let grid = TopGrid::build(spheres, keep, axis, cfg);
    let sectors = cfg.surface_sectors;
    let points: Vec<SurfacePoint> = grid
        .pile_cells(axis)
        .into_iter()
        .map(|k| {
            let (dx, dy) = (grid.at[k][0] - axis[0], grid.at[k][1] - axis[1]);
            let turn = dy.atan2(dx).rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU;
            SurfacePoint {
                rho_m: dx.hypot(dy),
                h_m: grid.top[k],
                sector: ((turn * sectors as f64) as usize).min(sectors - 1),
            }
        })
        .collect();
    let height = points.iter().map(|p| p.h_m).fold(0.0, f64::max);
    let band = SlopeBand::new(height, cfg.band_low, cfg.band_high);
    let in_band = |p: &&SurfacePoint| band.contains(p.h_m);
    let pooled = points.iter().filter(in_band).map(|p| (p.rho_m, p.h_m));
    let pooled =
        fit_enough(pooled, cfg.min_fit_points).ok_or_else(|| too_few("surface", 0, cfg))?;
    let fit_sector = |k: usize| {
        let pts = points.iter().filter(in_band).filter(move |p| p.sector == k);
        fit_enough(pts.map(|p| (p.rho_m, p.h_m)), cfg.min_fit_points).unwrap_or(pooled)
    };
    let angles: Vec<f64> = (0..sectors).map(|k| fit_sector(k).angle_deg()).collect();
    let (angle_deg, angle_sd_deg) = mean_sd(&angles);
    Ok(SurfaceResult {
        angle_deg,
        angle_sd_deg,
        angles_by_sector: angles,
        pooled_angle_deg: pooled.angle_deg(),
        pooled,
        height_m: height,
        band,
        points,
    })
}

/// A line fit when at least `min` points are given.
pub(crate) fn fit_enough(
    points: impl Iterator<Item = (f64, f64)> + Clone,
    min: usize,
) -> Option<LineFit> {
    LineFit::fit(points).filter(|f| f.points >= min)
}

/// The error of a fit region with too few points.
pub(crate) fn too_few(what: &str, k: usize, cfg: &MeasureConfig) -> Error {
    Error::invalid(format!(
        "{what} {k}: fewer than min_fit_points = {} points in the slope band \
         (pile too small for pixel_size_m = {} / surface_cell_m = {}, or no pile at plate_z_m = {})",
        cfg.min_fit_points, cfg.pixel_size_m, cfg.surface_cell_m, cfg.plate_z_m
    ))
}
