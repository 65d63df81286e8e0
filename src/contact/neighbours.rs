//! Neighbour lists: the sphere pairs (and sphere-wall pairs) that may touch before the next
//! rebuild, found per candidate body pair with a body-frame grid of each clump's surface spheres.
//!
//! The lists carry the contact history (tangential displacement, rolling spring), which
//! survives rebuilds: both lists are kept sorted by key and merged.

use nalgebra::Matrix3;

use crate::Vec3;

/// A sphere pair of two bodies that may touch; carries its contact history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpherePair {
    /// First body (a < b).
    pub a: u32,
    /// Second body.
    pub b: u32,
    /// Sphere of a (index into the flat surface-sphere table).
    pub sa: u32,
    /// Sphere of b (index into the flat surface-sphere table).
    pub sb: u32,
    /// Index of the material-pair coefficients.
    pub coeff: u32,
    /// Elastic tangential displacement (m), world frame.
    pub shear: Vec3,
    /// Rolling spring torque (N m), world frame (elastic-plastic model).
    pub roll: Vec3,
}

/// A listed pair that carries contact history across rebuilds.
pub trait ContactHistory {
    /// Take over the history of the same pair from an earlier list.
    fn take_history(&mut self, old: &Self);
}

impl ContactHistory for SpherePair {
    fn take_history(&mut self, old: &Self) {
        self.shear = old.shear;
        self.roll = old.roll;
    }
}

impl ContactHistory for WallPair {
    fn take_history(&mut self, old: &Self) {
        self.shear = old.shear;
        self.roll = old.roll;
    }
}

impl SpherePair {
    /// Sort and merge key.
    pub fn key(&self) -> (u32, u32, u32, u32) {
        (self.a, self.b, self.sa, self.sb)
    }
}

/// A sphere of a body that may touch a wall; carries its contact history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallPair {
    /// The wall.
    pub wall: u32,
    /// The body.
    pub body: u32,
    /// The sphere (index into the flat surface-sphere table).
    pub sphere: u32,
    /// Index of the material-pair coefficients.
    pub coeff: u32,
    /// Elastic tangential displacement (m), world frame.
    pub shear: Vec3,
    /// Rolling spring torque (N m), world frame.
    pub roll: Vec3,
}

impl WallPair {
    /// Sort and merge key.
    pub fn key(&self) -> (u32, u32, u32) {
        (self.wall, self.body, self.sphere)
    }
}

/// The listed sphere pairs of one body pair (or one wall and one body), sorted by key. A partial
/// rebuild replaces whole blocks, so it costs O(blocks), not O(pairs).
#[derive(Clone, Debug, PartialEq)]
pub struct PairBlock<T> {
    /// (body a, body b) with a < b, or (wall, body).
    pub key: (u32, u32),
    /// The pairs, sorted by their key.
    pub pairs: Vec<T>,
    /// What the block's touching pairs add up to in the current step.
    pub total: BlockTotal,
}

/// The sum of one block's contacts in one step (summed in pair order: deterministic).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BlockTotal {
    /// Force on a (b, or the wall, gets the opposite).
    pub force: Vec3,
    /// Torque on a.
    pub torque_a: Vec3,
    /// Torque on b (for a wall block: the torque on the wall about its pivot).
    pub torque_b: Vec3,
    /// Constant-directional rolling torque on a.
    pub rolling_a: Vec3,
    /// Constant-directional rolling torque on b.
    pub rolling_b: Vec3,
    /// Rolling holding budget of a.
    pub budget_a: f64,
    /// Rolling holding budget of b.
    pub budget_b: f64,
    /// Touching pairs.
    pub contacts: u32,
    /// Largest overlap (m).
    pub max_overlap: f64,
    /// Largest normal force (N).
    pub max_normal_force: f64,
    /// First pair whose overlap exceeded the allowed fraction: (body, overlap, radius).
    pub worst: Option<(u32, f64, f64)>,
}

/// For every body, the blocks it takes part in (ascending block index), CSR-encoded; entry
/// `2 k + side` is block k with the body as a (side 0) or b (side 1).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Incidence {
    /// Start of each body's entries; length bodies + 1.
    pub starts: Vec<u32>,
    /// The entries.
    pub entries: Vec<u32>,
}

impl Incidence {
    /// The incidence of `n` bodies in blocks keyed (a, b) (`both`) or (wall, body) (not `both`).
    pub fn of<T>(blocks: &[PairBlock<T>], n: usize, both: bool) -> Self {
        let mut starts = vec![0u32; n + 1];
        let sides = |b: &PairBlock<T>| {
            if both {
                vec![(b.key.0, 0u32), (b.key.1, 1)]
            } else {
                vec![(b.key.1, 0)]
            }
        };
        for b in blocks {
            for (body, _) in sides(b) {
                starts[body as usize + 1] += 1;
            }
        }
        for i in 0..n {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut entries = vec![0u32; starts[n] as usize];
        for (k, b) in blocks.iter().enumerate() {
            for (body, side) in sides(b) {
                entries[fill[body as usize] as usize] = 2 * k as u32 + side;
                fill[body as usize] += 1;
            }
        }
        Incidence { starts, entries }
    }

    /// The entries of body `i`.
    pub fn of_body(&self, i: usize) -> &[u32] {
        &self.entries[self.starts[i] as usize..self.starts[i + 1] as usize]
    }
}

/// Merge `kept` blocks with `fresh` ones (both sorted by key, keys distinct) into one sorted list.
pub fn merge_blocks<T>(kept: Vec<PairBlock<T>>, fresh: Vec<PairBlock<T>>) -> Vec<PairBlock<T>> {
    let mut out = Vec::with_capacity(kept.len() + fresh.len());
    let mut a = kept.into_iter().peekable();
    let mut b = fresh.into_iter().peekable();
    loop {
        let take_a = match (a.peek(), b.peek()) {
            (Some(x), Some(y)) => x.key <= y.key,
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (None, None) => break,
        };
        out.push(if take_a {
            a.next().unwrap()
        } else {
            b.next().unwrap()
        });
    }
    out
}

/// Copy the history of pairs present in both sorted lists from `old` into `new`.
pub fn carry_history<T: Copy, K: Ord>(
    old: &[T],
    new: &mut [T],
    key: impl Fn(&T) -> K,
    copy: impl Fn(&T, &mut T),
) {
    let mut i = 0;
    for n in new.iter_mut() {
        let k = key(n);
        while i < old.len() && key(&old[i]) < k {
            i += 1;
        }
        if i < old.len() && key(&old[i]) == k {
            copy(&old[i], n);
        }
    }
}

/// A uniform grid over one clump's surface spheres, in the body frame.
#[derive(Clone, Debug)]
pub struct ClumpGrid {
    origin: Vec3,
    cell: f64,
    dims: [usize; 3],
    starts: Vec<u32>,
    items: Vec<u32>,
    max_radius: f64,
}

impl ClumpGrid {
    /// Build the grid of spheres (`centers`, `radii`, body frame); ids are positions in the slices.
    pub fn new(centers: &[Vec3], radii: &[f64]) -> Self {
        let max_radius = radii.iter().cloned().fold(0.0, f64::max);
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for c in centers {
            lo = lo.inf(c);
            hi = hi.sup(c);
        }
        let span = hi - lo;
        // about 8 spheres a cell, never finer than a sphere diameter
        let vol = (span.x + 1e-12) * (span.y + 1e-12) * (span.z + 1e-12);
        let cell = (2.0 * max_radius)
            .max((vol * 8.0 / centers.len() as f64).cbrt())
            .max(1e-9);
        let dims = [0, 1, 2].map(|k| ((span[k] / cell).floor() as usize + 1).min(256));
        let cell_of = |c: &Vec3| -> usize {
            let ix = [0, 1, 2].map(|k| (((c[k] - lo[k]) / cell) as usize).min(dims[k] - 1));
            (ix[2] * dims[1] + ix[1]) * dims[0] + ix[0]
        };
        let ncell = dims[0] * dims[1] * dims[2];
        let mut counts = vec![0u32; ncell + 1];
        for c in centers {
            counts[cell_of(c) + 1] += 1;
        }
        for i in 0..ncell {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; centers.len()];
        for (i, c) in centers.iter().enumerate() {
            let k = cell_of(c);
            items[fill[k] as usize] = i as u32;
            fill[k] += 1;
        }
        ClumpGrid {
            origin: lo,
            cell,
            dims,
            starts: counts,
            items,
            max_radius,
        }
    }

    /// Largest sphere radius in the grid (m).
    pub fn max_radius(&self) -> f64 {
        self.max_radius
    }

    /// Call `f` with every sphere whose centre may lie within `reach` of `p` (body frame).
    pub fn for_each_near(&self, p: &Vec3, reach: f64, f: impl FnMut(u32)) {
        self.for_each_in_box(&(p - Vec3::repeat(reach)), &(p + Vec3::repeat(reach)), f);
    }

    /// Call `f` with every sphere whose cell meets the box [lo, hi] (body frame).
    pub fn for_each_in_box(&self, lo: &Vec3, hi: &Vec3, mut f: impl FnMut(u32)) {
        self.for_each_cell_in_box(lo, hi, |_, _, items| items.iter().for_each(|&i| f(i)));
    }

    /// Call `f(cell centre, cell half diagonal, spheres of the cell)` for every non-empty cell
    /// meeting the box [lo, hi] (body frame): lets callers cull whole cells.
    pub fn for_each_cell_in_box(
        &self,
        lo: &Vec3,
        hi: &Vec3,
        mut f: impl FnMut(&Vec3, f64, &[u32]),
    ) {
        let mut l = [0usize; 3];
        let mut h = [0usize; 3];
        for k in 0..3 {
            let a = ((lo[k] - self.origin[k]) / self.cell).floor();
            let b = ((hi[k] - self.origin[k]) / self.cell).floor();
            if b < 0.0 || a > (self.dims[k] - 1) as f64 {
                return;
            }
            l[k] = a.max(0.0) as usize;
            h[k] = (b as usize).min(self.dims[k] - 1);
        }
        let half = 0.5 * self.cell;
        let diag = half * 3f64.sqrt();
        for z in l[2]..=h[2] {
            for y in l[1]..=h[1] {
                let row = (z * self.dims[1] + y) * self.dims[0];
                for x in l[0]..=h[0] {
                    let (s, e) = (
                        self.starts[row + x] as usize,
                        self.starts[row + x + 1] as usize,
                    );
                    if s < e {
                        let c = self.origin
                            + Vec3::new(x as f64, y as f64, z as f64) * self.cell
                            + Vec3::repeat(half);
                        f(&c, diag, &self.items[s..e]);
                    }
                }
            }
        }
    }
}

/// One body's pose and clump geometry, as the pair search sees it.
pub struct BodyView<'a> {
    /// Centre of mass (world).
    pub pos: Vec3,
    /// Rotation matrix body -> world.
    pub rot: Matrix3<f64>,
    /// Surface-sphere centres (body frame).
    pub centers: &'a [Vec3],
    /// Surface-sphere radii.
    pub radii: &'a [f64],
    /// The grid of those spheres.
    pub grid: &'a ClumpGrid,
    /// Bounding radius about the centre of mass.
    pub bounding_radius: f64,
    /// Half extents of the body-frame box that holds every sphere.
    pub half_extents: Vec3,
}

/// Push every sphere pair (i of a, j of b; local indices) closer than `skin` surface to surface.
///
/// Culling: a's spheres are taken from a's grid inside the box (in a's frame) that holds b's
/// oriented box grown by the reach; each is then tested against b's oriented box and only then
/// looked up in b's grid.
pub fn sphere_pairs_within(a: &BodyView, b: &BodyView, skin: f64, out: &mut Vec<(u32, u32)>) {
    let d = b.pos - a.pos;
    if d.norm() > a.bounding_radius + b.bounding_radius + skin {
        return;
    }
    let rel = b.rot.transpose() * a.rot; // a's frame -> b's frame
    let a_in_b = b.rot.transpose() * (-d);
    let b_in_a = a.rot.transpose() * d;
    let reach = skin + a.grid.max_radius() + b.grid.max_radius();
    let hb = b.half_extents + Vec3::repeat(reach);
    let ext = rel.transpose().abs() * hb; // b's grown box as an axis-aligned box in a's frame
    a.grid
        .for_each_in_box(&(b_in_a - ext), &(b_in_a + ext), |i| {
            let ca = a.centers[i as usize];
            let p = rel * ca + a_in_b; // sphere i in b's frame
            if p.x.abs() > hb.x || p.y.abs() > hb.y || p.z.abs() > hb.z {
                return;
            }
            let ra = a.radii[i as usize];
            b.grid.for_each_near(&p, reach, |j| {
                let dist = (b.centers[j as usize] - p).norm();
                if dist < ra + b.radii[j as usize] + skin {
                    out.push((i, j));
                }
            });
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_finds_every_sphere_brute_force_does() {
        let centers: Vec<Vec3> = (0..200)
            .map(|i| {
                let t = i as f64 * 0.37;
                Vec3::new(t.sin() * 3.0, (t * 1.3).cos() * 2.0, (t * 0.7).sin())
            })
            .collect();
        let radii = vec![0.3; 200];
        let g = ClumpGrid::new(&centers, &radii);
        let p = Vec3::new(0.5, 0.2, 0.1);
        let mut found = vec![];
        g.for_each_near(&p, 1.0, |i| found.push(i));
        for (i, c) in centers.iter().enumerate() {
            if (c - p).norm() <= 1.0 {
                assert!(found.contains(&(i as u32)), "missed {i}");
            }
        }
    }

    #[test]
    fn history_carries_over_matching_keys() {
        let mk = |sa, sh| SpherePair {
            a: 0,
            b: 1,
            sa,
            sb: 0,
            coeff: 0,
            shear: Vec3::repeat(sh),
            roll: Vec3::zeros(),
        };
        let old = vec![mk(1, 1.0), mk(3, 3.0)];
        let mut new = vec![mk(0, 0.0), mk(3, 0.0), mk(4, 0.0)];
        carry_history(&old, &mut new, |p| p.key(), |o, n| n.shear = o.shear);
        assert_eq!(new[1].shear.x, 3.0);
        assert_eq!(new[0].shear.x, 0.0);
        assert_eq!(new[2].shear.x, 0.0);
    }
}
