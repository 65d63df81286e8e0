//! Replicates started the way `clumpdem repose` starts them, with the calling thread as the only
//! thread of rayon's global pool (`RAYON_NUM_THREADS=1` after `sim::run_parallel_loops_here`).
//! Formerly a run on a plain thread handed its loops to that pool, whose one thread
//! was waiting for the run: the command hung. Its own process, so the global pool is ours.

mod common;

use std::sync::mpsc;
use std::time::Duration;

use clumpdem::experiments::repose::{run_replicates, run_repose};
use common::{chain_peanut, small_repose};

/// Two replicates of an 80-seed pile finish (within 10 minutes, a few seconds when they do),
/// and each gives the angle of the same seed run alone.
#[test]
fn replicates_finish_with_one_thread_in_the_global_pool() {
    let (send, receive) = mpsc::channel();
    // the spawned thread is the pool's only thread: the lone runs are on it too, in place
    std::thread::spawn(move || {
        rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .use_current_thread()
            .build_global()
            .unwrap();
        let cfg = small_repose(80);
        let summary = run_replicates(&cfg, &chain_peanut(5), 2, 1, None);
        let alone: Vec<_> = (0..2)
            .map(|k| {
                let mut c = cfg.clone();
                c.seed = cfg.seed + k;
                run_repose(&c, &chain_peanut(5), None, &mut |_| {}).map(|r| r.0)
            })
            .collect();
        let _ = send.send((summary, alone));
    });
    let (summary, alone) = receive
        .recv_timeout(Duration::from_secs(600))
        .expect("the replicates did not finish: a run waits for a pool thread that waits for it");
    for (k, (r, a)) in summary.unwrap().replicates.iter().zip(alone).enumerate() {
        let a = a.unwrap();
        assert_eq!(r.angle_deg, a.angle_deg, "replicate {k}");
        assert_eq!(r.steps, a.steps, "replicate {k}");
    }
}
