//! The fine search and its neighbour lists: the sphere pairs (and sphere-wall pairs) that may touch before the next
//! rebuild, found per candidate body pair by traversing the two clumps' sphere trees together.
//!
//! The lists carry the contact history (tangential displacement, rolling spring), which
//! survives rebuilds: a rebuilt block takes over the history of its old pairs.

use nalgebra::Matrix3;

use super::tree::SphereTree;
use crate::Vec3;

/// A sphere pair of a body pair's block that may touch (indices into the flat surface-sphere
/// table), its surface gap at the block's build and its contact history. A block's pairs are
/// sorted by that gap, so the contact loop reads only the prefix the bodies' relative motion
/// since the build may have closed (`PairBlock::near`), history included.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpherePair {
    /// Sphere of body a.
    pub sa: u32,
    /// Sphere of body b.
    pub sb: u32,
    /// Surface gap at the build (m), rounded down (negative when touching).
    pub gap: f32,
    /// Contact history (zero unless the pair touched in the last step).
    pub history: History,
}

/// A sphere of a body that may touch a wall (index into the flat surface-sphere table), its
/// gap to the wall at the block's build and its contact history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallPair {
    /// The sphere.
    pub sphere: u32,
    /// Gap to the wall at the build (m), rounded down (negative when touching).
    pub gap: f32,
    /// Contact history (zero unless the pair touched in the last step).
    pub history: History,
}

/// A listed pair: which spheres it joins (history follows it across rebuilds) and its gap at
/// the build, by which a block is sorted.
pub trait Listed: Copy {
    /// What the pair is, whatever its gap.
    type Id: Ord + Copy;
    /// Where the block was built, to bound the motion since (`PairBlock::since`).
    type Since: Copy + std::fmt::Debug + PartialEq + Default;
    /// Whether a block's key is two bodies (seed pairs), or a wall and a body.
    const TWO_BODIES: bool;
    /// The pair's identity.
    fn id(&self) -> Self::Id;
    /// Its surface gap at the build (m).
    fn gap(&self) -> f32;
    /// Its contact history.
    fn history(&self) -> History;
    /// Its contact history, to update.
    fn history_mut(&mut self) -> &mut History;
}

/// `Listed` for a pair type with `gap` and `history` fields, identified by `id`.
macro_rules! listed {
    ($pair:ty, $id:ty, $since:ty, $two:expr, |$p:ident| $identity:expr) => {
        impl Listed for $pair {
            type Id = $id;
            type Since = $since;
            const TWO_BODIES: bool = $two;
            fn id(&self) -> $id {
                let $p = self;
                $identity
            }
            fn gap(&self) -> f32 {
                self.gap
            }
            fn history(&self) -> History {
                self.history
            }
            fn history_mut(&mut self) -> &mut History {
                &mut self.history
            }
        }
    };
}

listed!(SpherePair, (u32, u32), BuiltPose, true, |p| (p.sa, p.sb));
listed!(WallPair, u32, (), false, |p| p.sphere);

/// A body pair's relative pose at its block's build: b's frame -> a's frame, and b's centre in
/// a's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BuiltPose {
    /// Rotation b -> a.
    pub rot: Matrix3<f64>,
    /// b's centre in a's frame (m).
    pub shift: Vec3,
}

impl Default for BuiltPose {
    fn default() -> Self {
        BuiltPose {
            rot: Matrix3::identity(),
            shift: Vec3::zeros(),
        }
    }
}

impl BuiltPose {
    /// A bound of how far any point within `rho` of b's centre has moved in a's frame since the
    /// build, b now at `now`: a turn by t moves it 2 rho sin(t/2) = rho |R - R0|_F / sqrt 2.
    #[inline]
    pub fn moved(&self, now: &BuiltPose, rho: f64) -> f64 {
        let turn = (now.rot - self.rot).norm() * std::f64::consts::FRAC_1_SQRT_2;
        (now.shift - self.shift).norm() + rho * turn
    }
}

impl BuiltPose {
    /// Pose of body b (`rot_b`, `pos_b`) in body a's frame (`rot_a`, `pos_a`):
    /// x_a = rot x_b + shift.
    #[inline]
    pub fn of(rot_a: &Matrix3<f64>, pos_a: &Vec3, rot_b: &Matrix3<f64>, pos_b: &Vec3) -> Self {
        let t = rot_a.transpose();
        BuiltPose {
            rot: t * rot_b,
            shift: t * (pos_b - pos_a),
        }
    }
}

/// The surface gap of spheres `sa` (of a) and `sb` (of b) of the flat tables, b at `at` in a's
/// frame, as stored in a listed pair.
pub fn sphere_gap(centers: &[Vec3], radii: &[f64], sa: usize, sb: usize, at: &BuiltPose) -> f32 {
    let dist = (centers[sa] - (at.rot * centers[sb] + at.shift)).norm();
    gap_down(dist - radii[sa] - radii[sb])
}

/// A gap as stored in a listed pair: an f32 no larger than `gap`.
pub fn gap_down(gap: f64) -> f32 {
    let g = gap as f32;
    if g as f64 > gap {
        g.next_down()
    } else {
        g
    }
}

/// Headroom of the near-pair test over rounding in the motion bound (m): a pair is tested when
/// its build gap is below the motion plus this.
const NEAR_SLACK: f64 = 1e-9;

/// The contact history of one touching pair.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct History {
    /// Elastic tangential displacement (m), world frame.
    pub shear: Vec3,
    /// Rolling spring torque (N m), world frame (elastic-plastic model).
    pub roll: Vec3,
}

impl History {
    /// Forget the history (the pair no longer touches), writing only when there is one: most
    /// pairs tested are clear already, and a write would dirty their cache line.
    #[inline]
    pub fn clear(&mut self) {
        if *self != History::default() {
            *self = History::default();
        }
    }
}

/// The listed pairs of one body pair (or one wall and one body), sorted by their gap at the
/// build, each with its history. A partial rebuild replaces whole blocks, so it costs
/// O(blocks), not O(pairs).
#[derive(Clone, Debug, PartialEq)]
pub struct PairBlock<T: Listed> {
    /// (body a, body b) with a < b, or (wall, body).
    pub key: (u32, u32),
    /// Index of the material-pair coefficients.
    pub coeff: u32,
    /// Pairs tested in the last step (a prefix): history past it is zero.
    pub tested: u32,
    /// The pairs, by gap at the build (ties by identity).
    pub pairs: Vec<T>,
    /// Where the block was built (seed pairs: the relative pose).
    pub since: T::Since,
    /// The accumulated paths of the block's bodies at `since` (seed pairs: the sum of the two;
    /// wall pairs: the seed's plus the wall's). No gap has closed by more than their growth
    /// since.
    pub paths: f64,
    /// The smallest build gap (that of the first pair), kept with the block so that a block
    /// whose pairs are all out of reach is passed over without reading them.
    pub nearest: f32,
    /// What the block's touching pairs add up to in the current step.
    pub total: BlockTotal,
}

impl<T: Listed> PairBlock<T> {
    /// A block of `pairs` (sorted here by gap) built at `since`, the bodies' paths then summing
    /// to `paths`, taking over the history of the same pairs in `old`, and its last total (which
    /// a block of sleeping seeds keeps, `SleepOptions`).
    pub fn new(
        key: (u32, u32),
        coeff: u32,
        mut pairs: Vec<T>,
        since: T::Since,
        paths: f64,
        old: Option<&PairBlock<T>>,
    ) -> Self {
        sort_by_gap(&mut pairs);
        if let Some(old) = old {
            let mut carried: Vec<(T::Id, History)> = old.pairs[..old.tested as usize]
                .iter()
                .map(|p| (p.id(), p.history()))
                .filter(|(_, h)| *h != History::default())
                .collect();
            carried.sort_unstable_by_key(|e| e.0);
            if !carried.is_empty() {
                for p in pairs.iter_mut() {
                    if let Ok(j) = carried.binary_search_by_key(&p.id(), |e| e.0) {
                        *p.history_mut() = carried[j].1;
                    }
                }
            }
        }
        PairBlock {
            key,
            coeff,
            tested: with_history(&pairs),
            nearest: nearest_gap(&pairs),
            pairs,
            since,
            paths,
            total: old.map_or_else(BlockTotal::default, |o| o.total),
        }
    }

    /// What a vacant slot of a block set holds: no pairs, no total.
    pub fn vacant() -> Self {
        PairBlock {
            key: (0, 0),
            coeff: 0,
            tested: 0,
            pairs: Vec::new(),
            since: T::Since::default(),
            paths: 0.0,
            nearest: f32::INFINITY,
            total: BlockTotal::default(),
        }
    }

    /// Whether this is a vacant slot's block (`vacant`): a built block always has pairs.
    #[inline]
    pub fn is_vacant(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Sort the pairs again after their gaps were re-measured at `since`, the bodies' paths then
    /// summing to `paths` (history moves with the pairs).
    pub fn resort(&mut self, since: T::Since, paths: f64) {
        sort_by_gap(&mut self.pairs);
        self.nearest = nearest_gap(&self.pairs);
        self.since = since;
        self.paths = paths;
        self.tested = with_history(&self.pairs);
    }

    /// How many pairs may touch now, the block's spheres having moved at most `moved` relative
    /// to each other since the build: those whose build gap is below it (a prefix of `pairs`).
    #[inline]
    pub fn near(&self, moved: f64) -> usize {
        let reach = moved + NEAR_SLACK;
        if reach <= self.nearest as f64 {
            return 0;
        }
        // a linear scan: the prefix is short, and a bisection would read pairs far beyond it
        self.pairs
            .iter()
            .position(|p| p.gap() as f64 >= reach)
            .unwrap_or(self.pairs.len())
    }

    /// Whether no pair can touch now, the bodies' paths summing to `paths`, without reading the
    /// pairs: none was tested last step, and the paths have grown less than the nearest gap
    /// since the build (a gap closes by at most the paths of its two spheres).
    #[inline]
    pub fn clear_of(&self, paths: f64) -> bool {
        self.tested == 0 && paths - self.paths + NEAR_SLACK <= self.nearest as f64
    }

    /// The pairs to test this step, the bodies having moved `moved` relative to each other since
    /// the build: the near prefix. The history of the pairs tested last step but not now is
    /// cleared (they cannot touch).
    #[inline]
    pub fn to_test(&mut self, moved: f64) -> &mut [T] {
        let n = self.near(moved);
        let last = self.tested as usize;
        if last > n {
            self.pairs[n..last]
                .iter_mut()
                .for_each(|p| p.history_mut().clear());
        }
        self.tested = n as u32;
        &mut self.pairs[..n]
    }
}

/// The shortest prefix of `pairs` past which every history is zero (pairs that touch sort
/// first, so it is short).
fn with_history<T: Listed>(pairs: &[T]) -> u32 {
    pairs
        .iter()
        .rposition(|p| p.history() != History::default())
        .map_or(0, |k| k as u32 + 1)
}

/// The smallest gap of pairs sorted by gap (infinite for none).
fn nearest_gap<T: Listed>(pairs: &[T]) -> f32 {
    pairs.first().map_or(f32::INFINITY, |p| p.gap())
}

/// Sort listed pairs by gap at the build, ties by identity (deterministic).
fn sort_by_gap<T: Listed>(pairs: &mut [T]) {
    pairs.sort_unstable_by(|x, y| x.gap().total_cmp(&y.gap()).then(x.id().cmp(&y.id())));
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
    let apart = (b.pos - a.pos).norm() - a.bounding_radius - b.bounding_radius;
    if apart > skin {
        return apart;
    }
    let at = BuiltPose::of(&a.rot, &a.pos, &b.rot, &b.pos);
    a.tree.pairs_within(b.tree, &at.rot, &at.shift, skin, out)
}

/// Whether any sphere of `a` overlaps any sphere of `b` (stops at the first such pair).
pub fn spheres_overlap(a: &BodyView, b: &BodyView) -> bool {
    if (b.pos - a.pos).norm() >= a.bounding_radius + b.bounding_radius {
        return false;
    }
    let at = BuiltPose::of(&a.rot, &a.pos, &b.rot, &b.pos);
    a.tree.overlaps(b.tree, &at.rot, &at.shift)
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
        let p = |sa, sb, gap, x| SpherePair {
            sa,
            sb,
            gap,
            history: h(x),
        };
        let at = BuiltPose::default();
        let old_pairs = vec![p(1, 0, 0.0, 1.0), p(3, 0, 1.0, 3.0), p(5, 2, 2.0, 0.0)];
        let old = PairBlock::new((0, 1), 0, old_pairs, at, 0.0, None);
        // (3, 0) is now the nearest pair: its history moves with it; (1, 0) is gone
        let new_pairs = vec![p(0, 0, 0.5, 0.0), p(3, 0, -1.0, 0.0), p(4, 0, 0.7, 0.0)];
        let mut new = PairBlock::new((0, 1), 0, new_pairs, at, 0.0, Some(&old));
        let ids: Vec<_> = new.pairs.iter().map(|q| (q.sa, q.history)).collect();
        assert_eq!(ids, vec![(3, h(3.0)), (0, h(0.0)), (4, h(0.0))]);
        // the history ends with the first pair: only it needs clearing when out of reach
        assert_eq!(new.tested, 1);
        // only pairs whose build gap the motion may have closed are near
        assert_eq!(new.near(0.0), 1);
        assert_eq!(new.near(0.6), 2);
        assert_eq!(new.near(10.0), 3);
        // pairs tested before but not now lose their history
        new.pairs[2].history = h(7.0);
        assert_eq!(new.to_test(10.0).len(), 3);
        assert_eq!(new.to_test(0.0).len(), 1);
        assert_eq!(new.pairs[2].history, History::default());
        assert_eq!(new.pairs[0].history, h(3.0));
        // passed over without reading the pairs only when none has history and the paths
        // grew less than the nearest gap (-1 here: never)
        assert!(!new.clear_of(0.0));
        let far = vec![p(0, 0, 0.5, 0.0), p(1, 0, 0.7, 0.0)];
        let far = PairBlock::new((0, 1), 0, far, at, 2.0, None);
        assert!(far.clear_of(2.4) && !far.clear_of(2.6));
    }

    #[test]
    fn stored_gaps_round_down_and_motion_bound_holds() {
        for g in [1e-3, -2.7e-4, 0.1 + 1e-12, 3.0e-7] {
            assert!(gap_down(g) as f64 <= g);
            assert!((gap_down(g) as f64 - g).abs() < 1e-6 * g.abs());
        }
        // b turned by 0.1 rad about z and shifted 1 mm: a point 10 mm from b's centre moves
        // by at most 1 mm + 2 (10 mm) sin(0.05)
        let at = BuiltPose::default();
        let rot = *nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), 0.1).matrix();
        let shift = Vec3::new(1e-3, 0.0, 0.0);
        let bound = 1e-3 + 2.0 * 1e-2 * (0.05f64).sin();
        let now = BuiltPose { rot, shift };
        assert!((at.moved(&now, 1e-2) - bound).abs() < 1e-12);
        let p = Vec3::new(0.0, 1e-2, 0.0);
        assert!((rot * p + shift - p).norm() <= at.moved(&now, 1e-2) + 1e-15);
    }
}
