//! The block set of one pair kind (seed-seed or seed-wall): the pair blocks in slots, found by
//! key, and which blocks each body takes part in, kept in key order for the gather.
//!
//! A block that comes or goes is one slot written and a few incidence entries shifted, never a
//! rewrite of the list: at hopper scale a list sorted by key was a copy of tens of megabytes
//! each time a block came or went. The forces stay bit for bit those of a sorted list, since
//! every body sums its blocks in key order (`Incidence::of_body`) and a block's own total does
//! not depend on where it is stored.

use std::collections::HashMap;

use super::fine_search::{Listed, PairBlock};

/// A block's key: (body a, body b) with a < b, or (wall, body).
pub type BlockKey = (u32, u32);

/// The blocks are stored in key order again (vacant slots squeezed out) once the blocks that
/// came or went since exceed this fraction of the slots: the contact loop then reads each body's
/// blocks together, and passes over few vacant slots. Re-storing costs one move of every block.
const DISORDER: f64 = 0.125;

/// The blocks of one pair kind, one slot each, in no particular order; a vacant slot holds a
/// block without pairs, which the contact loop passes over.
#[derive(Clone, Debug)]
pub struct BlockSet<T: Listed> {
    /// The slots: every block, and vacant slots (no pairs).
    pub slots: Vec<PairBlock<T>>,
    /// Which blocks each body takes part in, by partner.
    pub incidence: Incidence,
    /// The slot of each block's key.
    slot_of: HashMap<BlockKey, u32>,
    /// Vacant slots, the last one vacated reused first.
    vacant: Vec<u32>,
    /// Blocks added or removed since the slots were last in key order.
    changes: usize,
}

impl<T: Listed> Default for BlockSet<T> {
    fn default() -> Self {
        BlockSet {
            slots: Vec::new(),
            incidence: Incidence::default(),
            slot_of: HashMap::new(),
            vacant: Vec::new(),
            changes: 0,
        }
    }
}

impl<T: Listed> BlockSet<T> {
    /// Number of blocks (vacant slots not counted).
    pub fn len(&self) -> usize {
        self.slot_of.len()
    }

    /// Whether there is no block.
    pub fn is_empty(&self) -> bool {
        self.slot_of.is_empty()
    }

    /// The block of `key`, if it has one.
    pub fn get(&self, key: BlockKey) -> Option<&PairBlock<T>> {
        self.slot_of.get(&key).map(|&s| &self.slots[s as usize])
    }

    /// The blocks, in slot order.
    pub fn iter(&self) -> impl Iterator<Item = &PairBlock<T>> + '_ {
        self.slots.iter().filter(|b| !b.is_vacant())
    }

    /// The blocks in key order.
    pub fn in_key_order(&self) -> Vec<&PairBlock<T>> {
        let mut blocks: Vec<&PairBlock<T>> = self.iter().collect();
        blocks.sort_unstable_by_key(|b| b.key);
        blocks
    }

    /// Make room in the incidence for `bodies` bodies.
    pub fn ensure_bodies(&mut self, bodies: usize) {
        self.incidence.ensure_bodies(bodies);
    }

    /// Add a block whose key has none (it must have pairs).
    pub fn insert(&mut self, block: PairBlock<T>) {
        debug_assert!(!block.is_vacant() && !self.slot_of.contains_key(&block.key));
        let key = block.key;
        let slot = match self.vacant.pop() {
            Some(s) => {
                self.slots[s as usize] = block;
                s
            }
            None => {
                self.slots.push(block);
                (self.slots.len() - 1) as u32
            }
        };
        self.slot_of.insert(key, slot);
        self.changes += 1;
        for (body, partner, side) in sides::<T>(key) {
            self.incidence.add(body, partner, 2 * slot + side);
        }
    }

    /// Put `block` in place of the block of the same key, which exists.
    pub fn replace(&mut self, block: PairBlock<T>) {
        let s = self.slot_of[&block.key];
        self.slots[s as usize] = block;
    }

    /// Remove the block of `key`; returns whether it had one.
    pub fn remove(&mut self, key: BlockKey) -> bool {
        let Some(slot) = self.slot_of.remove(&key) else {
            return false;
        };
        for (body, _, side) in sides::<T>(key) {
            self.incidence.remove(body, 2 * slot + side);
        }
        self.slots[slot as usize] = PairBlock::vacant();
        self.vacant.push(slot);
        self.changes += 1;
        true
    }

    /// Store the blocks in key order again, without vacant slots, when enough came or went
    /// since the last time (`DISORDER`). In place: each block is moved to its place once (a
    /// permutation, cycle by cycle), and no second list of blocks is ever allocated.
    pub fn reorder_if_disordered(&mut self) {
        if (self.changes as f64) <= DISORDER * self.slots.len() as f64 {
            return;
        }
        let mut order: Vec<(BlockKey, u32)> = self.slot_of.iter().map(|(&k, &s)| (k, s)).collect();
        order.sort_unstable();
        // the place of every slot: the blocks in key order, then the vacant slots
        let mut place = vec![u32::MAX; self.slots.len()];
        for (k, &(_, s)) in order.iter().enumerate() {
            place[s as usize] = k as u32;
        }
        let mut next = order.len() as u32;
        for p in place.iter_mut().filter(|p| **p == u32::MAX) {
            *p = next;
            next += 1;
        }
        for i in 0..self.slots.len() {
            while place[i] as usize != i {
                let j = place[i] as usize;
                self.slots.swap(i, j);
                place.swap(i, j);
            }
        }
        self.slots.truncate(order.len());
        self.vacant.clear();
        self.slot_of.clear();
        self.incidence.clear();
        for (k, &(key, _)) in order.iter().enumerate() {
            self.slot_of.insert(key, k as u32);
            for (body, partner, side) in sides::<T>(key) {
                self.incidence.add(body, partner, 2 * k as u32 + side);
            }
        }
        self.changes = 0;
    }
}

/// The bodies of a block's key, each with its partner and side: a seed pair (a, b) is a's
/// (partner b, side 0) and b's (partner a, side 1); a wall pair (w, i) only i's (partner w).
fn sides<T: Listed>((first, second): BlockKey) -> impl Iterator<Item = (u32, u32, u32)> {
    let two = T::TWO_BODIES;
    let (body, partner) = if two {
        (first, second)
    } else {
        (second, first)
    };
    std::iter::once((body, partner, 0)).chain(two.then_some((second, first, 1)))
}

/// For every body, the blocks it takes part in, ordered by partner (the other body, or the
/// wall), which is the blocks' key order; entry `2 slot + side` is the block in `slot` with the
/// body as its a (side 0) or b (side 1). Each body has `stride` places, widened when one fills.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Incidence {
    /// Places of each body.
    stride: usize,
    /// Each body's number of entries.
    counts: Vec<u32>,
    /// Body i's entries at `i stride ..`, ordered by partner.
    entries: Vec<u32>,
    /// The partner of each entry, in the same places.
    partners: Vec<u32>,
}

/// Places of each body in a fresh incidence.
const FIRST_STRIDE: usize = 8;

impl Incidence {
    /// The entries of body `i`, in key order.
    #[inline]
    pub fn of_body(&self, i: usize) -> &[u32] {
        let start = i * self.stride;
        &self.entries[start..start + self.counts[i] as usize]
    }

    /// Number of entries, over every body.
    pub fn len(&self) -> usize {
        self.counts.iter().map(|&c| c as usize).sum()
    }

    /// Whether no body has an entry.
    pub fn is_empty(&self) -> bool {
        self.counts.iter().all(|&c| c == 0)
    }

    /// Number of bodies it has places for.
    pub fn bodies(&self) -> usize {
        self.counts.len()
    }

    /// Make places for `n` bodies (more never removed).
    pub fn ensure_bodies(&mut self, n: usize) {
        if self.stride == 0 {
            self.stride = FIRST_STRIDE;
        }
        if n > self.counts.len() {
            self.counts.resize(n, 0);
            self.entries.resize(n * self.stride, 0);
            self.partners.resize(n * self.stride, 0);
        }
    }

    /// Remove every entry (the places stay).
    fn clear(&mut self) {
        self.counts.fill(0);
    }

    /// Add `entry` (partner `partner`) to body `body`, in partner order.
    fn add(&mut self, body: u32, partner: u32, entry: u32) {
        let i = body as usize;
        self.ensure_bodies(i + 1);
        if self.counts[i] as usize == self.stride {
            self.widen();
        }
        let start = i * self.stride;
        let n = self.counts[i] as usize;
        // blocks mostly come in key order: look from the end
        let at = (0..n)
            .rev()
            .find(|&k| self.partners[start + k] < partner)
            .map_or(0, |k| k + 1);
        self.entries
            .copy_within(start + at..start + n, start + at + 1);
        self.partners
            .copy_within(start + at..start + n, start + at + 1);
        self.entries[start + at] = entry;
        self.partners[start + at] = partner;
        self.counts[i] += 1;
    }

    /// Remove `entry` from body `body`, which has it.
    fn remove(&mut self, body: u32, entry: u32) {
        let i = body as usize;
        let start = i * self.stride;
        let n = self.counts[i] as usize;
        let at = (0..n)
            .position(|k| self.entries[start + k] == entry)
            .expect("incidence entry of a listed block");
        self.entries
            .copy_within(start + at + 1..start + n, start + at);
        self.partners
            .copy_within(start + at + 1..start + n, start + at);
        self.counts[i] -= 1;
    }

    /// Double every body's places.
    fn widen(&mut self) {
        let (old, wide) = (self.stride, 2 * self.stride);
        let n = self.counts.len();
        let (mut entries, mut partners) = (vec![0; n * wide], vec![0; n * wide]);
        for i in 0..n {
            let c = self.counts[i] as usize;
            entries[i * wide..i * wide + c].copy_from_slice(&self.entries[i * old..i * old + c]);
            partners[i * wide..i * wide + c].copy_from_slice(&self.partners[i * old..i * old + c]);
        }
        (self.stride, self.entries, self.partners) = (wide, entries, partners);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::fine_search::{BuiltPose, History, SpherePair, WallPair};

    fn seed_block(key: BlockKey) -> PairBlock<SpherePair> {
        let pair = SpherePair {
            sa: 0,
            sb: 1,
            gap: 0.0,
            history: History::default(),
        };
        PairBlock::new(key, 0, vec![pair], BuiltPose::default(), 0.0, None)
    }

    /// Each body's blocks, as keys, in the incidence's order.
    fn keys_by_body<T: Listed>(set: &BlockSet<T>, bodies: usize) -> Vec<Vec<BlockKey>> {
        (0..bodies)
            .map(|i| {
                let of = set.incidence.of_body(i);
                of.iter()
                    .map(|e| set.slots[(e >> 1) as usize].key)
                    .collect()
            })
            .collect()
    }

    /// What a list sorted by key gives each body: its blocks in key order.
    fn sorted_by_body(keys: &[BlockKey], bodies: usize) -> Vec<Vec<BlockKey>> {
        let mut sorted = keys.to_vec();
        sorted.sort_unstable();
        (0..bodies as u32)
            .map(|i| {
                let of = sorted.iter().filter(|k| k.0 == i || k.1 == i);
                of.copied().collect()
            })
            .collect()
    }

    #[test]
    fn bodies_see_their_blocks_in_key_order_whatever_the_slots() {
        // 12 bodies, blocks coming and going in no order; a body with 10 blocks widens the
        // incidence past its first 8 places
        let mut set = BlockSet::<SpherePair>::default();
        set.ensure_bodies(12);
        let mut keys: Vec<BlockKey> = Vec::new();
        let add = [
            (3, 7),
            (0, 3),
            (3, 11),
            (1, 2),
            (3, 4),
            (2, 3),
            (3, 9),
            (3, 5),
        ];
        for k in add.into_iter().chain([(3, 8), (3, 10), (6, 3 + 4), (0, 1)]) {
            let k = (k.0.min(k.1), k.0.max(k.1));
            set.insert(seed_block(k));
            keys.push(k);
        }
        assert_eq!(keys_by_body(&set, 12), sorted_by_body(&keys, 12));
        for k in [(3, 4), (0, 1), (2, 3)] {
            assert!(set.remove(k));
            keys.retain(|x| *x != k);
        }
        assert!(!set.remove((2, 3)), "a key without a block");
        // the vacant slots are reused
        let slots = set.slots.len();
        set.insert(seed_block((4, 5)));
        keys.push((4, 5));
        assert_eq!(set.slots.len(), slots);
        assert_eq!(set.len(), keys.len());
        assert_eq!(keys_by_body(&set, 12), sorted_by_body(&keys, 12));
        assert_eq!(set.incidence.len(), 2 * keys.len());
        let mut ordered: Vec<BlockKey> = set.in_key_order().iter().map(|b| b.key).collect();
        ordered.dedup();
        keys.sort_unstable();
        assert_eq!(ordered, keys);
    }

    #[test]
    fn a_disordered_set_is_stored_in_key_order_again() {
        let mut set = BlockSet::<SpherePair>::default();
        let n = 4096;
        set.ensure_bodies(n as usize + 1);
        for i in (0..n).rev() {
            set.insert(seed_block((i, i + 1)));
        }
        for i in 0..n {
            if i % 4 != 0 {
                set.remove((i, i + 1));
            }
        }
        set.reorder_if_disordered();
        assert_eq!(set.slots.len(), set.len());
        let keys: Vec<BlockKey> = set.slots.iter().map(|b| b.key).collect();
        assert!(keys.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(keys.len(), n as usize / 4);
        let body = 8usize;
        let of = set.incidence.of_body(body);
        assert_eq!(of.len(), 1);
        assert_eq!(set.slots[(of[0] >> 1) as usize].key, (8, 9));
    }

    #[test]
    fn wall_blocks_are_their_seeds_alone() {
        let mut set = BlockSet::<WallPair>::default();
        set.ensure_bodies(3);
        let pair = WallPair {
            sphere: 0,
            gap: 0.0,
            history: History::default(),
        };
        for key in [(1, 2), (0, 2), (1, 0)] {
            set.insert(PairBlock::new(key, 0, vec![pair], (), 0.0, None));
        }
        let walls_of = |i: usize| -> Vec<u32> {
            let of = set.incidence.of_body(i);
            of.iter()
                .map(|e| set.slots[(e >> 1) as usize].key.0)
                .collect()
        };
        assert_eq!(walls_of(2), [0, 1]);
        assert_eq!(walls_of(0), [1]);
        assert!(walls_of(1).is_empty());
        assert!(set.incidence.of_body(2).iter().all(|e| e & 1 == 0));
    }
}
