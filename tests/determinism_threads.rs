//! Same seed, same result on 1 or 2 threads, at a size where the parallel loops split: a pile
//! of a few hundred 5-sphere chain seeds (the body loops run in tasks of 64 bodies, the contact
//! loop in tasks of 16 blocks), each run inside its own rayon pool of 1 or 2 threads. Equality
//! is bitwise.

use clumpdem::clump::ClumpModel;
use clumpdem::experiments::repose::{build_world, run_repose, ReposeConfig};
use clumpdem::world::factory::{FactoryConfig, Region};
use clumpdem::world::World;

/// `f` inside a fresh rayon pool of `threads` threads.
fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Every number of the bodies' state, as bits.
fn state_bits(w: &World) -> Vec<u64> {
    let b = &w.bodies;
    let mut out = vec![w.steps, w.seed_count() as u64];
    for i in w.alive_seeds().map(|i| i.index()) {
        let q = b.q[i].coords;
        out.extend(
            b.pos[i]
                .iter()
                .chain(b.vel[i].iter())
                .chain(b.ang_mom[i].iter())
                .chain(b.force[i].iter())
                .chain(b.torque[i].iter())
                .chain(q.iter())
                .map(|x| x.to_bits()),
        );
    }
    out
}

/// What the stepped pile reports: its state bits, the seeds in it and the touching pairs.
struct Pile {
    bits: Vec<u64>,
    seeds: usize,
    contacts: usize,
}

/// 360 seeds poured at once into the small cylinder and stepped `steps` times.
fn stepped_pile(steps: usize) -> Pile {
    let clump = ClumpModel::chain_peanut(5);
    let cfg = ReposeConfig::quick(360);
    let (mut w, seed_type, _, _, _) = build_world(&cfg, &clump).unwrap();
    let fc = FactoryConfig {
        region: Region::Cylinder {
            base: [0.0, 0.0, 0.005],
            radius: 0.02,
            height: 0.14,
        },
        rate: 1.0e6,
        total: 360,
        velocity: [0.0, 0.0, -0.5],
        start: 0.0,
        attempts: 400,
    };
    w.add_factory(seed_type, fc, 7).unwrap();
    let mut contacts = 0;
    for _ in 0..steps {
        let s = w.step().unwrap();
        contacts = s.contacts + s.wall_contacts;
    }
    Pile {
        bits: state_bits(w.world()),
        seeds: w.seed_count(),
        contacts,
    }
}

/// The stepped pile's every position, velocity, angular momentum, force, torque and
/// orientation, bit for bit, on one thread and on two.
#[test]
fn stepped_pile_is_bitwise_the_same_on_one_and_two_threads() {
    let steps = 3000;
    let one = in_pool(1, || stepped_pile(steps));
    let two = in_pool(2, || stepped_pile(steps));
    // big enough to split: more than two tasks of 64 bodies, and in contact
    assert!(one.seeds > 2 * 64, "{} seeds", one.seeds);
    assert!(one.contacts > 100, "{} contacts", one.contacts);
    assert_eq!(one.bits.len(), two.bits.len());
    let first = one.bits.iter().zip(&two.bits).position(|(a, b)| a != b);
    assert_eq!(first, None, "state differs (number {first:?})");
}

/// A whole repose run of 200 seeds (fill, lift, pile, measurement): the same angle, surface
/// angle, pile height, step count and lift time, bit for bit.
#[test]
fn repose_run_is_bitwise_the_same_on_one_and_two_threads() {
    let run = || {
        run_repose(
            &ReposeConfig::quick(200),
            &ClumpModel::chain_peanut(5),
            None,
            &mut |_| {},
        )
        .unwrap()
        .0
    };
    let one = in_pool(1, run);
    let two = in_pool(2, run);
    assert_eq!(one.seeds, 200);
    let bits = |r: &clumpdem::experiments::repose::ReposeResult| {
        let mut v: Vec<u64> = [
            r.angle_deg,
            r.angle_sd_deg,
            r.surface_angle_deg,
            r.pile_height_m,
            r.pile_base_radius_m,
            r.sim_time_s,
            r.lift_start_s,
        ]
        .iter()
        .chain(&r.angles_by_view)
        .map(|x| x.to_bits())
        .collect();
        v.extend([r.steps, r.seeds_lost as u64]);
        v
    };
    assert_eq!(bits(&one), bits(&two), "{one:?}\n{two:?}");
}
