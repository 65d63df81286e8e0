//! A bounding-sphere tree over one clump's surface spheres (body frame), built once per seed
//! type. Two trees under a relative pose are traversed together to find the sphere pairs within
//! a skin, so a pair search costs about O(pairs found x log n), not O(spheres near the partner x
//! spheres in a cell): a 9772-sphere peanut is searched as cheaply per listed pair as a 20-ball one.

use nalgebra::Matrix3;

use crate::Vec3;

/// Spheres per leaf.
const LEAF: usize = 4;

/// Room on the stack of a two-tree traversal. Median splits keep a tree's depth at about
/// log2(n / LEAF) + 1 levels (13 for the 9,514 surface spheres of peanut-9772), and a traversal
/// holds at most the two depths plus one node pairs: no allocation per search.
const PAIR_STACK: usize = 128;

/// One node: a bounding sphere and either two children or a run of leaf items.
#[derive(Clone, Copy, Debug)]
struct Node {
    /// Centre of the bounding sphere (body frame).
    center: Vec3,
    /// Radius of the bounding sphere: every member sphere lies inside it.
    radius: f64,
    /// Leaf: first item; inner node: index of the first child (the second follows the subtree).
    first: u32,
    /// Leaf: number of items; inner node: 0.
    count: u32,
    /// Inner node: index of the second child.
    second: u32,
}

/// A bounding-sphere tree of spheres (`centers`, `radii` in the body frame); ids are positions
/// in those slices.
#[derive(Clone, Debug)]
pub struct SphereTree {
    nodes: Vec<Node>,
    items: Vec<u32>,
    centers: Vec<Vec3>,
    radii: Vec<f64>,
}

impl SphereTree {
    /// Build the tree (median splits along the longest axis; deterministic).
    pub fn new(centers: &[Vec3], radii: &[f64]) -> Self {
        let mut t = SphereTree {
            nodes: Vec::with_capacity(2 * centers.len() / LEAF + 1),
            items: (0..centers.len() as u32).collect(),
            centers: centers.to_vec(),
            radii: radii.to_vec(),
        };
        if !centers.is_empty() {
            t.build(0, centers.len());
        }
        t
    }

    /// Number of spheres in the tree.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Centre of sphere `i` (body frame).
    pub fn center(&self, i: u32) -> Vec3 {
        self.centers[i as usize]
    }

    /// Radius of sphere `i`.
    pub fn radius(&self, i: u32) -> f64 {
        self.radii[i as usize]
    }

    /// Whether the tree holds no sphere.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    fn build(&mut self, lo: usize, hi: usize) -> u32 {
        let (center, radius, axis) = self.bound(lo, hi);
        let id = self.nodes.len() as u32;
        self.nodes.push(Node {
            center,
            radius,
            first: lo as u32,
            count: (hi - lo) as u32,
            second: 0,
        });
        if hi - lo <= LEAF {
            return id;
        }
        let mid = (lo + hi) / 2;
        let c = &self.centers;
        self.items[lo..hi].select_nth_unstable_by(mid - lo, |&i, &j| {
            c[i as usize][axis]
                .total_cmp(&c[j as usize][axis])
                .then(i.cmp(&j))
        });
        let first = self.build(lo, mid);
        let second = self.build(mid, hi);
        let n = &mut self.nodes[id as usize];
        n.first = first;
        n.count = 0;
        n.second = second;
        id
    }

    /// Bounding sphere of items lo..hi (centre: middle of their box) and the box's longest axis.
    fn bound(&self, lo: usize, hi: usize) -> (Vec3, f64, usize) {
        let mut bmin = Vec3::repeat(f64::INFINITY);
        let mut bmax = Vec3::repeat(f64::NEG_INFINITY);
        for &i in &self.items[lo..hi] {
            let (c, r) = (self.centers[i as usize], self.radii[i as usize]);
            bmin = bmin.inf(&(c - Vec3::repeat(r)));
            bmax = bmax.sup(&(c + Vec3::repeat(r)));
        }
        let center = 0.5 * (bmin + bmax);
        let radius = self.items[lo..hi]
            .iter()
            .map(|&i| (self.centers[i as usize] - center).norm() + self.radii[i as usize])
            .fold(0.0, f64::max);
        let span = bmax - bmin;
        let axis = if span.x >= span.y && span.x >= span.z {
            0
        } else if span.y >= span.z {
            1
        } else {
            2
        };
        (center, radius, axis)
    }

    fn leaf(&self, n: &Node) -> &[u32] {
        &self.items[n.first as usize..(n.first + n.count) as usize]
    }

    /// Call `f` with every sphere of a leaf whose bounding sphere passes `near(centre, radius)`
    /// (body frame); `near` must hold for any sphere that passes it (a conservative test).
    pub fn for_each_near(&self, near: impl Fn(&Vec3, f64) -> bool, mut f: impl FnMut(u32)) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let n = &self.nodes[stack[top] as usize];
            if !near(&n.center, n.radius) {
                continue;
            }
            if n.count > 0 {
                for &i in self.leaf(n) {
                    if near(&self.centers[i as usize], self.radii[i as usize]) {
                        f(i);
                    }
                }
            } else {
                stack[top] = n.first;
                stack[top + 1] = n.second;
                top += 2;
            }
        }
    }

    /// Push every pair (i of `self`, j of `other`) whose sphere surfaces are closer than `skin`,
    /// `other` placed in this tree's frame by x = `rot` x_other + `shift`. Returns a lower bound
    /// (>= `skin`) of the surface gap of every pair not pushed: the list stays complete while
    /// the two bodies move relative to each other by less than that.
    pub fn pairs_within(
        &self,
        other: &SphereTree,
        rot: &Matrix3<f64>,
        shift: &Vec3,
        skin: f64,
        out: &mut Vec<(u32, u32)>,
    ) -> f64 {
        let mut gap = Gap(f64::INFINITY);
        let place = |c: &Vec3| rot * c + shift;
        self.walk_pairs(other, |na, nb| {
            let d2 = (na.center - place(&nb.center)).norm_squared();
            if gap.pruned(d2, na.radius + nb.radius, skin) {
                Visit::Pass
            } else if na.count > 0 && nb.count > 0 {
                self.leaf_pairs(na, other, nb, &place, skin, &mut gap, out);
                Visit::Pass
            } else {
                Visit::Descend
            }
        });
        gap.0
    }

    /// Whether any sphere of `self` overlaps any sphere of `other` (placed as in
    /// [`Self::pairs_within`] with a zero skin), stopping at the first overlapping pair.
    pub fn overlaps(&self, other: &SphereTree, rot: &Matrix3<f64>, shift: &Vec3) -> bool {
        let place = |c: &Vec3| rot * c + shift;
        let apart = |d2: f64, radii: f64| d2 >= radii * radii;
        self.walk_pairs(other, |na, nb| {
            if apart(
                (na.center - place(&nb.center)).norm_squared(),
                na.radius + nb.radius,
            ) {
                return Visit::Pass;
            }
            if na.count == 0 || nb.count == 0 {
                return Visit::Descend;
            }
            let hit = other.leaf(nb).iter().any(|&j| {
                let (cj, rj) = (place(&other.centers[j as usize]), other.radii[j as usize]);
                self.leaf(na).iter().any(|&i| {
                    let d2 = (self.centers[i as usize] - cj).norm_squared();
                    !apart(d2, self.radii[i as usize] + rj)
                })
            });
            if hit {
                Visit::Stop
            } else {
                Visit::Pass
            }
        })
    }

    /// Visit node pairs of `self` and `other` depth first from the two roots, each pair's
    /// children (see [`descend`]) when `visit` says [`Visit::Descend`], which it may only say of
    /// a pair that is not two leaves. Returns whether `visit` stopped the walk (never, when a
    /// tree is empty).
    fn walk_pairs(&self, other: &SphereTree, mut visit: impl FnMut(&Node, &Node) -> Visit) -> bool {
        if self.nodes.is_empty() || other.nodes.is_empty() {
            return false;
        }
        let mut stack = [(0u32, 0u32); PAIR_STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (ia, ib) = stack[top];
            let (na, nb) = (&self.nodes[ia as usize], &other.nodes[ib as usize]);
            match visit(na, nb) {
                Visit::Pass => {}
                Visit::Stop => return true,
                Visit::Descend => {
                    [stack[top], stack[top + 1]] = descend((ia, na), (ib, nb));
                    top += 2;
                }
            }
        }
        false
    }

    #[allow(clippy::too_many_arguments)]
    fn leaf_pairs(
        &self,
        na: &Node,
        other: &SphereTree,
        nb: &Node,
        place: &impl Fn(&Vec3) -> Vec3,
        skin: f64,
        gap: &mut Gap,
        out: &mut Vec<(u32, u32)>,
    ) {
        for &j in other.leaf(nb) {
            let (cj, rj) = (place(&other.centers[j as usize]), other.radii[j as usize]);
            if gap.pruned((na.center - cj).norm_squared(), na.radius + rj, skin) {
                continue;
            }
            for &i in self.leaf(na) {
                let d2 = (self.centers[i as usize] - cj).norm_squared();
                if !gap.pruned(d2, self.radii[i as usize] + rj, skin) {
                    out.push((i, j));
                }
            }
        }
    }
}

/// What a two-tree walk does after visiting a pair of nodes.
enum Visit {
    /// Nothing below this pair to visit (apart, or its leaves are done).
    Pass,
    /// Visit the pairs below it.
    Descend,
    /// End the walk.
    Stop,
}

/// The two node pairs to visit below a pair of nodes that are not both leaves, in push order
/// (the first child last, so it is visited first): the children of the inner node, or of the
/// larger one when both are inner.
fn descend((ia, na): (u32, &Node), (ib, nb): (u32, &Node)) -> [(u32, u32); 2] {
    if nb.count > 0 || (na.count == 0 && na.radius >= nb.radius) {
        [(na.second, ib), (na.first, ib)]
    } else {
        [(ia, nb.second), (ia, nb.first)]
    }
}

/// The smallest surface gap of anything pruned so far (a lower bound for the unlisted pairs).
struct Gap(f64);

impl Gap {
    /// Whether two bounds `radii` apart (sum of radii) at squared distance `d2` are farther than
    /// `skin`; if so, record their gap.
    #[inline]
    fn pruned(&mut self, d2: f64, radii: f64, skin: f64) -> bool {
        let reach = radii + skin;
        if d2 < reach * reach {
            return false;
        }
        let known = radii + self.0;
        if d2 < known * known {
            self.0 = d2.sqrt() - radii;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    fn cloud(n: usize, phase: f64) -> (Vec<Vec3>, Vec<f64>) {
        let c = (0..n)
            .map(|i| {
                let t = i as f64 * 0.37 + phase;
                Vec3::new(t.sin() * 3.0, (t * 1.3).cos() * 2.0, (t * 0.7).sin())
            })
            .collect();
        let r = (0..n).map(|i| 0.1 + 0.05 * ((i * 7) % 5) as f64).collect();
        (c, r)
    }

    type Cloud = (Vec<Vec3>, Vec<f64>);

    /// Two clouds of 300 and 250 spheres and their trees.
    fn two_clouds() -> (Cloud, Cloud, SphereTree, SphereTree) {
        let (a, b) = (cloud(300, 0.0), cloud(250, 1.0));
        let (ta, tb) = (SphereTree::new(&a.0, &a.1), SphereTree::new(&b.0, &b.1));
        (a, b, ta, tb)
    }

    #[test]
    fn pair_search_matches_brute_force() {
        let ((ca, ra), (cb, rb), ta, tb) = two_clouds();
        let rot = *Rotation3::from_axis_angle(&Vector3::y_axis(), 0.7).matrix();
        let shift = Vec3::new(4.5, 0.5, -0.2);
        let skin = 0.15;
        let mut got = vec![];
        let bound = ta.pairs_within(&tb, &rot, &shift, skin, &mut got);
        got.sort_unstable();
        let mut want = vec![];
        let mut gap = f64::INFINITY;
        for i in 0..ca.len() {
            for j in 0..cb.len() {
                let g = (ca[i] - (rot * cb[j] + shift)).norm() - ra[i] - rb[j];
                if g < skin {
                    want.push((i as u32, j as u32));
                } else {
                    gap = gap.min(g);
                }
            }
        }
        assert!(!want.is_empty());
        assert_eq!(got, want);
        // the bound is a true lower bound of the unlisted gaps, and not a vacuous one
        assert!(
            bound >= skin && bound <= gap + 1e-12,
            "bound {bound} gap {gap}"
        );
    }

    #[test]
    fn overlap_test_matches_the_zero_skin_pair_search() {
        let (_, _, ta, tb) = two_clouds();
        let rot = *Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3).matrix();
        let (mut hits, mut misses) = (0, 0);
        for k in 0..40 {
            let shift = Vec3::new(2.0 + 0.15 * k as f64, 0.3, 0.1);
            let mut pairs = vec![];
            ta.pairs_within(&tb, &rot, &shift, 0.0, &mut pairs);
            assert_eq!(
                ta.overlaps(&tb, &rot, &shift),
                !pairs.is_empty(),
                "shift {shift:?}"
            );
            if pairs.is_empty() {
                misses += 1;
            } else {
                hits += 1;
            }
        }
        assert!(hits > 0 && misses > 0, "{hits} overlapping, {misses} apart");
    }

    #[test]
    fn near_query_matches_brute_force() {
        let (c, r) = cloud(500, 0.3);
        let t = SphereTree::new(&c, &r);
        let plane = |p: &Vec3, rad: f64| p.z - rad < -0.6;
        let mut got = vec![];
        t.for_each_near(plane, |i| got.push(i));
        got.sort_unstable();
        let want: Vec<u32> = (0..c.len() as u32)
            .filter(|&i| plane(&c[i as usize], r[i as usize]))
            .collect();
        assert!(!want.is_empty());
        assert_eq!(got, want);
    }
}
