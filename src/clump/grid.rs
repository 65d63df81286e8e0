//! A uniform cell grid over spheres (CSR layout, deterministic order) for neighbour queries.

use crate::Vec3;

/// Spheres binned into every cell their bounding box overlaps.
pub struct SphereGrid<'a> {
    centers: &'a [Vec3],
    radii: &'a [f64],
    origin: Vec3,
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl<'a> SphereGrid<'a> {
    /// Bin spheres (`radii` may be all zero for plain points) into cells of edge `cell`.
    pub fn new(centers: &'a [Vec3], radii: &'a [f64], cell: f64) -> Self {
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for (c, &r) in centers.iter().zip(radii) {
            lo = lo.inf(&(c - Vec3::repeat(r)));
            hi = hi.sup(&(c + Vec3::repeat(r)));
        }
        if centers.is_empty() {
            lo = Vec3::zeros();
            hi = Vec3::zeros();
        }
        let origin = lo - Vec3::repeat(2.0 * cell);
        let dims = [0, 1, 2].map(|k| (((hi[k] - origin[k]) / cell).ceil() as usize + 2).max(1));
        let mut g = SphereGrid {
            centers,
            radii,
            origin,
            cell,
            dims,
            start: vec![],
            items: vec![],
        };
        let ranges: Vec<[[usize; 2]; 3]> = centers
            .iter()
            .zip(radii)
            .map(|(c, &r)| g.range(c, r))
            .collect();
        let ncell = dims[0] * dims[1] * dims[2];
        let mut count = vec![0u32; ncell + 1];
        let visit = |rg: &[[usize; 2]; 3], f: &mut dyn FnMut(usize)| {
            for i in rg[0][0]..=rg[0][1] {
                for j in rg[1][0]..=rg[1][1] {
                    for k in rg[2][0]..=rg[2][1] {
                        f((i * dims[1] + j) * dims[2] + k);
                    }
                }
            }
        };
        for rg in &ranges {
            visit(rg, &mut |c| count[c + 1] += 1);
        }
        for c in 0..ncell {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[ncell] as usize];
        for (s, rg) in ranges.iter().enumerate() {
            visit(rg, &mut |c| {
                items[fill[c] as usize] = s as u32;
                fill[c] += 1;
            });
        }
        g.start = count;
        g.items = items;
        g
    }

    /// Cell index ranges covered by the box of a sphere.
    fn range(&self, c: &Vec3, r: f64) -> [[usize; 2]; 3] {
        [0, 1, 2].map(|k| {
            let f = |x: f64| {
                (((x - self.origin[k]) / self.cell).floor().max(0.0) as usize).min(self.dims[k] - 1)
            };
            [f(c[k] - r), f(c[k] + r)]
        })
    }

    /// Cell coordinates of `p`, or None outside the grid.
    fn cell_of(&self, p: &Vec3) -> Option<[usize; 3]> {
        let mut ijk = [0usize; 3];
        for k in 0..3 {
            let x = ((p[k] - self.origin[k]) / self.cell).floor();
            if !(x >= 0.0 && x < self.dims[k] as f64) {
                return None;
            }
            ijk[k] = x as usize;
        }
        Some(ijk)
    }

    /// Spheres whose box overlaps the cell at (i, j, k).
    fn cell_items(&self, i: usize, j: usize, k: usize) -> &[u32] {
        let c = (i * self.dims[1] + j) * self.dims[2] + k;
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// Spheres whose box overlaps the cell of `p` (empty outside the grid).
    pub fn at(&self, p: &Vec3) -> &[u32] {
        match self.cell_of(p) {
            Some([i, j, k]) => self.cell_items(i, j, k),
            None => &[],
        }
    }

    /// Call `f` for each sphere binned in the 27 cells around `p` (a sphere may repeat).
    pub fn for_near(&self, p: &Vec3, mut f: impl FnMut(usize)) {
        let Some(ijk) = self.cell_of(p) else {
            (0..self.centers.len()).for_each(f);
            return;
        };
        let lo = ijk.map(|x| x.saturating_sub(1));
        let hi = [0, 1, 2].map(|k| (ijk[k] + 1).min(self.dims[k] - 1));
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                for k in lo[2]..=hi[2] {
                    self.cell_items(i, j, k).iter().for_each(|&s| f(s as usize));
                }
            }
        }
    }

    /// True when `p` lies strictly inside a sphere other than `skip` (relative tolerance `tol`).
    pub fn covered(&self, p: &Vec3, skip: usize, tol: f64) -> bool {
        self.at(p).iter().any(|&s| {
            let s = s as usize;
            s != skip && (p - self.centers[s]).norm() < self.radii[s] * (1.0 - tol)
        })
    }

    /// Signed distance from `p` to the union, min_i(|p - c_i| - r_i): exact outside the union
    /// when below the cell size, otherwise a lower bound capped at the cell size.
    pub fn union_distance(&self, p: &Vec3) -> f64 {
        let mut d = self.cell;
        self.for_near(p, |s| {
            d = d.min((p - self.centers[s]).norm() - self.radii[s])
        });
        d
    }
}
