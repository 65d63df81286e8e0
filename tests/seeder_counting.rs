//! The seeder in a short run: every seed that leaves the device is counted exactly once at the
//! outlet sensor, and the counts agree with where the seeds are.

use std::collections::BTreeSet;

use clumpdem::experiments::seeder::{build, SeederConfig};

/// 60 rpm for 2.5 s: the outlet events name each seed once, every seed removed from the domain
/// was counted, and the counted set equals the seeds that are below the outlet plane now or
/// were removed.
#[test]
fn every_seed_leaving_is_counted_once() {
    let mut cfg = SeederConfig::default();
    cfg.rpm = 60.0;
    cfg.forward_speed = cfg.nominal_spacing() * 60.0 / 40.0;
    cfg.duration = 2.5;
    cfg.warmup = 0.0;
    let dir = std::env::temp_dir().join(format!("clumpdem-seeder-count-{}", std::process::id()));
    let (mut sim, parts) = build(&cfg, &dir).unwrap();
    sim.run_for(cfg.duration).unwrap();
    let events = sim.sensor(parts.outlet).events();
    let ids: Vec<usize> = events.iter().map(|e| e.seed).collect();
    let unique: BTreeSet<usize> = ids.iter().copied().collect();
    assert_eq!(unique.len(), ids.len(), "a seed counted twice: {ids:?}");
    assert!(ids.len() >= 5, "only {} seeds metered in 2.5 s", ids.len());
    let left: BTreeSet<usize> = sim.left_domain().iter().map(|l| l.seed.index()).collect();
    assert!(
        left.is_subset(&unique),
        "seeds left the domain uncounted: {:?}",
        left.difference(&unique).collect::<Vec<_>>()
    );
    let z = cfg.outlet_z();
    let below: BTreeSet<usize> = sim
        .seeds()
        .filter(|s| s.position.z < z)
        .map(|s| s.id.index())
        .chain(left.iter().copied())
        .collect();
    assert_eq!(
        below, unique,
        "counted seeds differ from seeds below the outlet"
    );
    for w in events.windows(2) {
        assert!(
            w[1].time >= w[0].time - sim.time_step(),
            "events out of order"
        );
    }
    assert!(events.iter().all(|e| (e.position[2] - z).abs() < 0.01));
    let _ = std::fs::remove_dir_all(&dir);
}
