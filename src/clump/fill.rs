//! Filling a shape with an exact number of overlapping spheres.
//!
//! Method ("shell + medial core"):
//! 1. Shell: `n_s` equal spheres of radius `r` tangent to the surface from inside; centres on
//!    the inward offset surface at depth r, spread evenly by repulsion. Spacing h = k r (k =
//!    `spacing_ratio`, default 1), so the shell is closed (triangle circumradius h/sqrt3 < r)
//!    and its bumpiness (gap depth about r(1 - sqrt(1 - k²/3)) = 0.18 r) falls as 1/sqrt(n_s).
//!    r solves n_s (sqrt3/2) (k r)² = A(r), the offset-surface area by Steiner's formula
//!    A(r) = A - 2 M r + 4 pi r² (M: integral of mean curvature).
//! 2. Core: the region deeper than `tau` r is covered greedily (shallowest uncovered point first)
//!    by medial balls (the largest inscribed ball touching the surface where that point's
//!    normal meets it, shrunk by r), so core spheres stay below the shell centres, never touch
//!    the outside, and leave no voids.
//! 3. The count is exact: n_s = n - n_core, iterated to a fixed point of r and n_core.
//!
//! Below `MIN_SHELL` spheres (or when the core would take half the count) the clump is the
//! n largest inscribed balls chosen greedily, deepest first.

use super::grid::SphereGrid;
use super::ClumpSphere;
use crate::error::{check_positive, check_range, Error, Result};
use crate::shape::{offset_point, Shape};
use crate::Vec3;
use rayon::prelude::*;

/// Largest accepted sphere count.
pub const MAX_SPHERES: usize = 200_000;
/// Smallest count filled with a shell; fewer spheres use inscribed balls only.
pub const MIN_SHELL: usize = 40;
/// Core target depth in shell radii (the shell alone covers depths ~0.2 r to ~1.6 r).
const TAU: f64 = 1.4;

/// How to fill a shape.
#[derive(Clone, Debug, PartialEq)]
pub struct FillOptions {
    /// Exact number of spheres.
    pub spheres: usize,
    /// Shell spacing over shell radius, k = h / r (0.5 ..= 1.5).
    pub spacing_ratio: f64,
    /// Seed of the initial shell sample (the result is a deterministic function of it).
    pub seed: u64,
    /// Repulsion iterations spreading the shell.
    pub relax_iterations: usize,
}

impl FillOptions {
    /// Defaults for `n` spheres: k = 1, seed 1, 60 relaxation iterations.
    pub fn new(n: usize) -> Self {
        FillOptions {
            spheres: n,
            spacing_ratio: 1.0,
            seed: 1,
            relax_iterations: 60,
        }
    }

    /// Check the options, naming the bad field.
    pub fn validate(&self) -> Result<()> {
        if self.spheres < 1 || self.spheres > MAX_SPHERES {
            return Err(Error::OutOfRange {
                field: "spheres".into(),
                value: self.spheres.to_string(),
                range: format!("[1, {MAX_SPHERES}]"),
            });
        }
        check_range("spacing_ratio", self.spacing_ratio, 0.5, 1.5, true, true)
    }
}

/// The spheres of a filling (shape frame) and how they were made.
#[derive(Clone, Debug)]
pub struct Filling {
    /// Shell spheres first, then core spheres; `surface` is provisional (shell = true).
    pub spheres: Vec<ClumpSphere>,
    /// Shell sphere radius r (m); 0 for the inscribed-ball method.
    pub shell_radius: f64,
    /// Number of shell spheres.
    pub shell_count: usize,
    /// Number of core spheres.
    pub core_count: usize,
    /// One-line description of the method and its parameters.
    pub method: String,
}

/// Fill `shape` with exactly `opts.spheres` spheres.
pub fn fill(shape: &dyn Shape, opts: &FillOptions) -> Result<Filling> {
    opts.validate()?;
    let n = opts.spheres;
    let (area, m) = (shape.surface_area(), shape.mean_curvature_integral());
    check_positive("surface area", area)?;
    let depth = DepthGrid::new(shape, grid_step(shape, n));
    if n < MIN_SHELL {
        return Ok(inscribed_fill(shape, &depth, n));
    }
    let mut core_n = 0usize;
    let mut plan = None;
    for _ in 0..6 {
        let Some(r) = shell_radius(n - core_n, opts.spacing_ratio, area, m) else {
            break;
        };
        let core = depth.medial_cover(shape, r);
        let done = core.len() == core_n;
        core_n = core.len();
        plan = Some((r, core));
        if done || core_n * 2 >= n {
            break;
        }
    }
    let Some((r, core)) = plan.filter(|(_, c)| c.len() * 2 < n) else {
        return Ok(inscribed_fill(shape, &depth, n));
    };
    let ns = n - core.len();
    let centres = spread_shell(shape, ns, r, opts);
    let mut spheres: Vec<ClumpSphere> = centres
        .par_iter()
        .map(|c| sphere(c, r.min(-shape.signed_distance(c)).max(0.05 * r), true))
        .collect();
    spheres.extend(core.iter().map(|(c, rad)| sphere(c, *rad, false)));
    Ok(Filling {
        spheres,
        shell_radius: r,
        shell_count: ns,
        core_count: core.len(),
        method: format!(
            "shell+medial-core: {ns} shell spheres r={:.4} mm (spacing ratio k={}, {} relaxation \
             iterations, seed {}), {} core spheres covering depth >= {TAU} r",
            r * 1e3,
            opts.spacing_ratio,
            opts.relax_iterations,
            opts.seed,
            core.len()
        ),
    })
}

/// A clump sphere from a centre and radius.
fn sphere(c: &Vec3, r: f64, surface: bool) -> ClumpSphere {
    ClumpSphere {
        center: [c.x, c.y, c.z],
        radius: r,
        surface,
    }
}

/// Shell radius for `ns` spheres: positive root of (sqrt3/2 ns k² - 4 pi) r² + 2 M r - A = 0.
pub fn shell_radius(ns: usize, k: f64, area: f64, m: f64) -> Option<f64> {
    let alpha = 3f64.sqrt() / 2.0 * ns as f64 * k * k - 4.0 * std::f64::consts::PI;
    (alpha > 0.0).then(|| (-m + (m * m + alpha * area).sqrt()) / alpha)
}

/// Step of the depth grid: fine enough to resolve the core for `n` spheres, at most ~2M nodes.
fn grid_step(shape: &dyn Shape, n: usize) -> f64 {
    let e = shape.bounding_box().extents();
    let r_est = (shape.surface_area() / (n as f64 * 0.866)).sqrt();
    let floor = (e.x * e.y * e.z / 2.0e6).cbrt();
    (0.5 * r_est).clamp(floor, e.min() / 24.0)
}

/// Depth (minus signed distance) sampled on a regular grid of cell centres.
struct DepthGrid {
    origin: Vec3,
    step: f64,
    dims: [usize; 3],
    depth: Vec<f64>,
}

impl DepthGrid {
    /// Sample the depth of `shape` on cells of edge `step`.
    fn new(shape: &dyn Shape, step: f64) -> Self {
        let bb = shape.bounding_box();
        let dims = [0, 1, 2].map(|k| ((bb.extents()[k] / step).ceil() as usize).max(1));
        let origin =
            bb.center() - Vec3::new(dims[0] as f64, dims[1] as f64, dims[2] as f64) * (step / 2.0);
        let mut g = DepthGrid {
            origin,
            step,
            dims,
            depth: vec![],
        };
        g.depth = (0..dims[0] * dims[1] * dims[2])
            .into_par_iter()
            .map(|i| -shape.signed_distance(&g.point(i)))
            .collect();
        g
    }

    /// Position of node `i`.
    fn point(&self, i: usize) -> Vec3 {
        let k = i % self.dims[2];
        let j = (i / self.dims[2]) % self.dims[1];
        let l = i / (self.dims[1] * self.dims[2]);
        self.origin + Vec3::new(l as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * self.step
    }

    /// Mark every node inside the ball (c, r).
    fn mark(&self, covered: &mut [bool], c: &Vec3, r: f64) {
        let idx = |k: usize, x: f64| {
            (((x - self.origin[k]) / self.step - 0.5).max(0.0) as usize).min(self.dims[k] - 1)
        };
        let lo = [0, 1, 2].map(|k| idx(k, c[k] - r));
        let hi = [0, 1, 2].map(|k| idx(k, c[k] + r) + 1);
        for l in lo[0]..hi[0].min(self.dims[0]) {
            for j in lo[1]..hi[1].min(self.dims[1]) {
                for k in lo[2]..hi[2].min(self.dims[2]) {
                    let i = (l * self.dims[1] + j) * self.dims[2] + k;
                    if (self.point(i) - c).norm_squared() <= r * r {
                        covered[i] = true;
                    }
                }
            }
        }
    }

    /// Nodes deeper than `min_depth`, shallowest first (ties by index), or deepest first.
    fn ordered(&self, min_depth: f64, deepest_first: bool) -> Vec<usize> {
        let mut v: Vec<usize> = (0..self.depth.len())
            .filter(|&i| self.depth[i] >= min_depth)
            .collect();
        v.sort_by(|&a, &b| {
            let o = self.depth[a].total_cmp(&self.depth[b]);
            (if deepest_first { o.reverse() } else { o }).then(a.cmp(&b))
        });
        v
    }

    /// Greedy cover of the nodes deeper than TAU r by medial balls shrunk by r.
    fn medial_cover(&self, shape: &dyn Shape, r: f64) -> Vec<(Vec3, f64)> {
        let mut covered = vec![false; self.depth.len()];
        let mut balls = Vec::new();
        for i in self.ordered(TAU * r, false) {
            if covered[i] {
                continue;
            }
            let (c, big) = medial_ball(shape, &self.point(i));
            let rad = big - r;
            self.mark(&mut covered, &c, rad);
            covered[i] = true;
            balls.push((c, rad));
        }
        balls
    }
}

/// The largest inscribed ball touching the surface at the foot point of `y` (shrinking-ball
/// search along the inward normal): centre and radius.
fn medial_ball(shape: &dyn Shape, y: &Vec3) -> (Vec3, f64) {
    let sp = shape.closest_point(y);
    let v = y - sp.point;
    let dy = v.norm();
    let n_in = v / dy;
    let depth = |t: f64| -shape.signed_distance(&(sp.point + n_in * t));
    let (mut lo, mut hi) = (dy, shape.bounding_box().extents().max());
    for _ in 0..40 {
        let t = 0.5 * (lo + hi);
        if depth(t) >= t * (1.0 - 1e-4) {
            lo = t;
        } else {
            hi = t;
        }
    }
    let c = sp.point + n_in * lo;
    (c, depth(lo))
}

/// The `n` largest inscribed balls, greedily: deepest uncovered node first (a second pass
/// takes covered nodes too, should the shape run out of uncovered ones).
fn inscribed_fill(shape: &dyn Shape, depth: &DepthGrid, n: usize) -> Filling {
    let order = depth.ordered(0.0, true);
    let mut covered = vec![false; depth.depth.len()];
    let mut used = vec![false; depth.depth.len()];
    let mut spheres = Vec::with_capacity(n);
    for pass in 0..2 {
        for &i in &order {
            if spheres.len() == n {
                break;
            }
            if used[i] || (pass == 0 && covered[i]) {
                continue;
            }
            let (c, r) = (depth.point(i), depth.depth[i]);
            depth.mark(&mut covered, &c, r);
            used[i] = true;
            spheres.push(sphere(&c, r, true));
        }
    }
    Filling {
        shell_count: 0,
        core_count: spheres.len(),
        spheres,
        shell_radius: 0.0,
        method: format!(
            "inscribed balls: the {n} largest inscribed spheres, deepest uncovered point first ({})",
            shape.describe()
        ),
    }
}

/// `ns` centres on the offset surface at depth r, spread by repulsion (Jacobi iterations,
/// deterministic under parallelism).
fn spread_shell(shape: &dyn Shape, ns: usize, r: f64, opts: &FillOptions) -> Vec<Vec3> {
    let to_level = |p: &Vec3| offset_point(shape, &offset_point(shape, p, r), r);
    let area_r = (shape.surface_area() - 2.0 * shape.mean_curvature_integral() * r
        + 4.0 * std::f64::consts::PI * r * r)
        .max(0.05 * shape.surface_area());
    let h = (2.0 * area_r / (3f64.sqrt() * ns as f64)).sqrt();
    let cutoff = 2.0 * h;
    let zeros = vec![0.0; ns];
    let mut pts: Vec<Vec3> = shape
        .sample_surface(ns, opts.seed)
        .par_iter()
        .map(to_level)
        .collect();
    for it in 0..opts.relax_iterations {
        let step = 0.25
            * h
            * if it + 10 > opts.relax_iterations {
                0.5
            } else {
                1.0
            };
        let grid = SphereGrid::new(&pts, &zeros, cutoff);
        pts = (0..ns)
            .into_par_iter()
            .map(|i| {
                let p = pts[i];
                let mut push = Vec3::zeros();
                grid.for_near(&p, |j| {
                    let d = p - pts[j];
                    let dn = d.norm();
                    if j != i && dn < cutoff && dn > 0.0 {
                        push += d * ((1.0 - dn / cutoff).powi(2) / dn);
                    } else if j != i && dn == 0.0 {
                        push += Vec3::new(1e-3, 0.0, 0.0) * if i < j { h } else { -h };
                    }
                });
                let mut disp = push * step;
                if disp.norm() > 0.5 * h {
                    disp *= 0.5 * h / disp.norm();
                }
                to_level(&(p + disp))
            })
            .collect();
    }
    pts
}
