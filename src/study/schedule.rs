//! Scheduling of independent runs: several runs at a time in one shared rayon pool, so that
//! the runs still going when the others are done get the idle cores.

use crate::error::{Error, Result};

/// Make the calling thread worker 0 of rayon's global pool (call first thing in `main`): a run
/// on it then starts its parallel loops in place, instead of handing each one to a pool thread
/// and sleeping until it is done, several times a step. Does nothing when the pool exists.
pub fn run_parallel_loops_here() {
    let _ = rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global();
}

/// One rayon pool of all the cores, for runs started from threads outside rayon's global pool:
/// a run inside `install` starts its parallel loops on a pool thread, while one started from
/// a plain thread hands each loop to the global pool and sleeps until it is done, several times
/// a step (3x the wall time of a 368-sphere repose run, and a hang on one thread).
pub fn shared_pool() -> Result<rayon::ThreadPool> {
    // rayon's default size: `RAYON_NUM_THREADS`, else every core
    rayon::ThreadPoolBuilder::new()
        .build()
        .map_err(|e| Error::invalid(format!("thread pool: {e}")))
}

/// `run(k)` for k in 0..count, `at_a_time` of them at once, each inside one shared pool (see
/// [`shared_pool`]), so that runs still going when the others are done get the idle cores.
/// The results come back in the order of k.
pub fn runs_at_a_time<T: Send>(
    count: usize,
    at_a_time: usize,
    run: impl Fn(usize) -> T + Sync,
) -> Result<Vec<T>> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let pull = || {
        let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        (k < count).then_some(k)
    };
    let mut done = pull_runs(at_a_time.clamp(1, count.max(1)), pull, |k| (k, run(k)))?;
    done.sort_by_key(|r| r.0);
    Ok(done.into_iter().map(|r| r.1).collect())
}

/// `run(job)` for every job `next()` hands out until it says `None`, `workers` workers pulling
/// at once, each run inside one shared pool (see [`shared_pool`]). `next` is called on the
/// worker's own thread, outside the pool, so it may wait (for work another process holds)
/// without taking a core from the runs. The results come back in completion order.
pub fn pull_runs<J: Send, T: Send>(
    workers: usize,
    next: impl Fn() -> Option<J> + Sync,
    run: impl Fn(J) -> T + Sync,
) -> Result<Vec<T>> {
    let pool = shared_pool()?;
    let done = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..workers.max(1) {
            s.spawn(|| {
                while let Some(job) = next() {
                    let r = pool.install(|| run(job));
                    done.lock().unwrap_or_else(|e| e.into_inner()).push(r);
                }
            });
        }
    });
    Ok(done.into_inner().unwrap_or_else(|e| e.into_inner()))
}
