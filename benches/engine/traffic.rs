//! The engine bench's second half: the machine's memory bandwidth (STREAM-like copy and triad
//! over arrays far larger than the caches) and the step's stages (`sim::step_profiled`) in ns
//! per touching pair and step, on 1 and 2 threads alternated, each stage with the memory
//! traffic it must move at least and the bandwidth that traffic achieves.

use clumpdem::api::{PhaseTimes, Simulation};
use clumpdem::sim::traffic::{bytes_per_touching_pair, cached_triad, stream};

/// `steps` steps of `w` profiled on a pool of `threads`.
fn profiled(w: &mut Simulation, threads: usize, steps: usize) -> PhaseTimes {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut t = PhaseTimes::default();
    pool.install(|| {
        for _ in 0..steps {
            w.step_profiled(&mut t).unwrap();
        }
    });
    t
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// ns per touching pair and step of each stage, and of the whole step (last).
fn per_pair(t: &PhaseTimes) -> Vec<f64> {
    t.ns_per_touching_pair().iter().map(|p| p.1).collect()
}

/// Print the bandwidth, then the stage table of `rounds` rounds of `steps / 5` steps on 1 and
/// on 2 threads, alternated (medians per stage).
pub fn report(w: &mut Simulation, steps: usize, rounds: usize) {
    let bw = [stream(1), stream(2)];
    let l2 = [cached_triad(1), cached_triad(2)];
    for k in 0..2 {
        println!(
            "bandwidth, {} thread(s): copy {:.2} GB/s, triad {:.2} GB/s (3 x 64 MiB f64, best of 5); in-L2 triad {:.1} GB/s",
            k + 1,
            bw[k].0,
            bw[k].1,
            l2[k]
        );
    }
    let n = (steps / 5).max(1);
    let mut runs: [Vec<Vec<f64>>; 2] = [Vec::new(), Vec::new()];
    for _ in 0..rounds {
        for threads in [1, 2] {
            runs[threads - 1].push(per_pair(&profiled(w, threads, n)));
        }
    }
    let med = |k: usize, i: usize| median(runs[k].iter().map(|r| r[i]).collect());
    let touching = profiled(w, 1, 1).touching as f64;
    let bytes = bytes_per_touching_pair(w.world(), touching);
    let names: Vec<&str> = PhaseTimes::default()
        .ns_per_touching_pair()
        .iter()
        .map(|p| p.0)
        .collect();
    println!(
        "stages, ns per touching pair and step ({touching} touching pairs; medians of {rounds} rounds of {n} steps, 1 and 2 threads alternated); B/pair: bytes moved at least per touching pair; GB/s achieved, as % of the DRAM triad and of the in-L2 triad:"
    );
    println!(
        "  {:<17} {:>8} {:>8} {:>6} {:>7} | {:>7} {:>6} {:>6} | {:>7} {:>6} {:>6}",
        "stage",
        "1 thr.",
        "2 thr.",
        "ratio",
        "B/pair",
        "GB/s 1",
        "DRAM",
        "L2",
        "GB/s 2",
        "DRAM",
        "L2"
    );
    for (i, name) in names.iter().enumerate() {
        let (one, two) = (med(0, i), med(1, i));
        let b = bytes[i];
        let gbs = |ns: f64| if ns > 0.0 { b / ns } else { 0.0 };
        println!(
            "  {name:<17} {one:>8.1} {two:>8.1} {:>5.2}x {b:>7.0} | {:>7.2} {:>5.1}% {:>5.1}% | {:>7.2} {:>5.1}% {:>5.1}%",
            one / two.max(1e-12),
            gbs(one),
            100.0 * gbs(one) / bw[0].1,
            100.0 * gbs(one) / l2[0],
            gbs(two),
            100.0 * gbs(two) / bw[1].1,
            100.0 * gbs(two) / l2[1]
        );
    }
}
