//! Neighbour lists: the sphere pairs (and sphere-wall pairs) that may touch before the next
//! rebuild, found per candidate body pair by traversing the two clumps' sphere trees together.
//!
//! The lists carry the contact history (tangential displacement, rolling spring), which
//! survives rebuilds: both lists are kept sorted by key and merged.

use nalgebra::Matrix3;

use super::tree::SphereTree;
use crate::Vec3;

/// A sphere pair of a body pair's block that may touch (indices into the flat surface-sphere
/// table). Kept to 8 bytes: the contact loop streams every listed pair each step, while only
/// the touching few carry history.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct SpherePair {
    /// Sphere of body a.
    pub sa: u32,
    /// Sphere of body b.
    pub sb: u32,
}

/// A sphere of a body that may touch a wall (index into the flat surface-sphere table).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct WallPair {
    /// The sphere.
    pub sphere: u32,
}

/// The contact history of one touching pair.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct History {
    /// Elastic tangential displacement (m), world frame.
    pub shear: Vec3,
    /// Rolling spring torque (N m), world frame (elastic-plastic model).
    pub roll: Vec3,
}

/// The listed pairs of one body pair (or one wall and one body), sorted, with the history of
/// those that touch. A partial rebuild replaces whole blocks, so it costs O(blocks), not O(pairs).
#[derive(Clone, Debug, PartialEq)]
pub struct PairBlock<T> {
    /// (body a, body b) with a < b, or (wall, body).
    pub key: (u32, u32),
    /// Index of the material-pair coefficients.
    pub coeff: u32,
    /// The pairs, sorted.
    pub pairs: Vec<T>,
    /// History of the pairs that touched in the last step: (index into `pairs`, history), by index.
    pub history: Vec<(u32, History)>,
    /// Scratch for the next step's history (swapped with `history`: no allocation per step).
    pub next_history: Vec<(u32, History)>,
    /// What the block's touching pairs add up to in the current step.
    pub total: BlockTotal,
}

impl<T: Copy + Ord> PairBlock<T> {
    /// A block of sorted `pairs` taking over the history of the same pairs in `old`, and its
    /// last total (which a block of sleeping seeds keeps, `SleepOptions`).
    pub fn new(key: (u32, u32), coeff: u32, pairs: Vec<T>, old: Option<&PairBlock<T>>) -> Self {
        let mut history = Vec::new();
        if let Some(old) = old {
            for &(k, h) in &old.history {
                if let Ok(j) = pairs.binary_search(&old.pairs[k as usize]) {
                    history.push((j as u32, h));
                }
            }
        }
        PairBlock {
            key,
            coeff,
            pairs,
            history,
            next_history: Vec::new(),
            total: old.map_or_else(BlockTotal::default, |o| o.total),
        }
    }
}

/// Walks a block's history alongside its pairs in one step: hands out the history of each
/// touching pair (zero for a new contact) and collects the next step's.
pub struct HistoryCursor<'a> {
    old: &'a [(u32, History)],
    at: usize,
    next: &'a mut Vec<(u32, History)>,
}

impl<'a> HistoryCursor<'a> {
    /// Start a step over `old`, writing into `next` (cleared).
    pub fn new(old: &'a [(u32, History)], next: &'a mut Vec<(u32, History)>) -> Self {
        next.clear();
        HistoryCursor { old, at: 0, next }
    }

    /// The history of touching pair `k` (pairs must be visited in increasing `k`).
    pub fn take(&mut self, k: u32) -> History {
        while self.at < self.old.len() && self.old[self.at].0 < k {
            self.at += 1;
        }
        match self.old.get(self.at) {
            Some(&(j, h)) if j == k => h,
            _ => History::default(),
        }
    }

    /// Keep the updated history of touching pair `k`.
    pub fn keep(&mut self, k: u32, h: History) {
        self.next.push((k, h));
    }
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
        // (body, side): a seed block has both bodies, a wall block only its seed (side 0)
        let sides = |b: &PairBlock<T>| {
            let first = if both { b.key.0 } else { b.key.1 };
            std::iter::once((first, 0u32)).chain(both.then_some((b.key.1, 1)))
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

/// Merge two lists sorted by `key` (keys distinct) into one sorted list.
pub fn merge_by_key<T, K: Ord>(a: Vec<T>, b: Vec<T>, key: impl Fn(&T) -> K) -> Vec<T> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let mut a = a.into_iter().peekable();
    let mut b = b.into_iter().peekable();
    loop {
        let take_a = match (a.peek(), b.peek()) {
            (Some(x), Some(y)) => key(x) <= key(y),
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (None, None) => break,
        };
        out.extend(if take_a { a.next() } else { b.next() });
    }
    out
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
    /// The bounding-sphere tree of those spheres.
    pub tree: &'a SphereTree,
    /// Bounding radius about the centre of mass.
    pub bounding_radius: f64,
}

/// Push every sphere pair (i of a, j of b; local indices) closer than `skin` surface to surface
/// (the two bodies' sphere trees traversed together, b placed in a's frame). Returns a lower
/// bound (>= `skin`) of the surface gap of every pair not pushed.
pub fn sphere_pairs_within(
    a: &BodyView,
    b: &BodyView,
    skin: f64,
    out: &mut Vec<(u32, u32)>,
) -> f64 {
    let d = b.pos - a.pos;
    let apart = d.norm() - a.bounding_radius - b.bounding_radius;
    if apart > skin {
        return apart;
    }
    let rot = a.rot.transpose() * b.rot; // b's frame -> a's frame
    let shift = a.rot.transpose() * d;
    a.tree.pairs_within(b.tree, &rot, &shift, skin, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_carries_over_matching_pairs() {
        let h = |x| History {
            shear: Vec3::repeat(x),
            roll: Vec3::zeros(),
        };
        let p = |sa, sb| SpherePair { sa, sb };
        let mut old = PairBlock::new((0, 1), 0, vec![p(1, 0), p(3, 0), p(5, 2)], None);
        old.history = vec![(0, h(1.0)), (1, h(3.0))];
        let new = PairBlock::new((0, 1), 0, vec![p(0, 0), p(3, 0), p(4, 0)], Some(&old));
        assert_eq!(new.history, vec![(1, h(3.0))]);
        let mut next = Vec::new();
        let mut cur = HistoryCursor::new(&new.history, &mut next);
        assert_eq!(cur.take(0), History::default());
        assert_eq!(cur.take(1), h(3.0));
        cur.keep(1, h(4.0));
        assert_eq!(cur.take(2), History::default());
        assert_eq!(next, vec![(1, h(4.0))]);
    }
}
