//! The bootstrap intervals of the calibrated parameters cover the truth: 100 synthetic
//! Box-Behnken campaigns on a known quadratic with seeded noise, each bootstrapped; the true
//! point (the same picking rule on the true surface) must lie inside the 95 % interval of each
//! parameter in at least 90 of the 100 campaigns.

use clumpdem::study::doe::{self, Coding, FactorCoding, Polynomial};
use clumpdem::study::uncertainty::{
    bootstrap_pick, pick_on_target, rand_distr_normal, BootstrapConfig,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn bootstrap_intervals_cover_the_true_parameters() {
    let names: Vec<String> = ["E", "G", "H"].map(String::from).to_vec();
    // a calibration-like surface in coded units: the target crosses near the centre
    let truth = Polynomial::from_named(
        &names,
        &[
            ("intercept".into(), 24.3),
            ("E".into(), 1.3),
            ("G".into(), 0.5),
            ("H".into(), 0.8),
            ("E*G".into(), 0.2),
            ("E*H".into(), -0.15),
            ("E^2".into(), -0.25),
            ("H^2".into(), 0.2),
        ],
    )
    .unwrap();
    let target = 24.57;
    let sigma = 0.3; // sd of a design point's mean (3 piles of sd ~0.5 deg)
    let coding = Coding {
        factors: vec![
            FactorCoding::linear("E", 0.50, 0.62).unwrap(),
            FactorCoding::linear("G", 0.45, 0.55).unwrap(),
            FactorCoding::linear("H", 0.15, 0.25).unwrap(),
        ],
    };
    let resolution = 21;
    let true_point = coding.to_actual(&pick_on_target(&truth, target, resolution).unwrap());
    let design = doe::box_behnken(3, 5).unwrap().points;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let campaigns = 100;
    let mut covered = [0usize; 3];
    let mut used = 0;
    for c in 0..campaigns {
        let y: Vec<f64> = design
            .iter()
            .map(|x| truth.eval(x) + sigma * rand_distr_normal(&mut rng))
            .collect();
        let cfg = BootstrapConfig {
            draws: 400,
            seed: c as u64,
            target_sd: 0.0,
            resolution,
        };
        let Ok(b) = bootstrap_pick(&design, &y, &coding, target, &cfg) else {
            continue; // the fitted model missed the target in the box: no interval to judge
        };
        used += 1;
        for (a, i) in b.intervals.iter().enumerate() {
            if i.low <= true_point[a] && true_point[a] <= i.high {
                covered[a] += 1;
            }
        }
    }
    println!(
        "coverage of the 95 % bootstrap intervals over {used} campaigns: E {} G {} H {} (true point {:?})",
        covered[0], covered[1], covered[2], true_point
    );
    assert!(used >= 95, "{used} campaigns reached the target");
    for (a, n) in covered.iter().enumerate() {
        assert!(
            *n as f64 >= 0.9 * used as f64,
            "{}: {n} of {used}",
            names[a]
        );
    }
}
