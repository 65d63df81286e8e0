//! The diagnose and seeder campaigns. A diagnosis run as a campaign through `clumpdem campaign
//! list | xargs -P 2`: its simulations (the cheap lab: the caliper sample and a bonded-seed
//! plate on two surfaces) planned stage by stage by `campaign next`, each run's result the
//! diagnosis's disk-cache entry; the merge replays the diagnosis on the cache (no simulation,
//! every run a cache hit) and writes the local `diagnose`'s diagnosis.json but for its
//! counters. A seeder sweep (two speeds, two seeds metered each) runs one speed per process and
//! merges into the sweep table the same sweep run in one process writes, byte for byte.

#[path = "common/campaign.rs"]
mod helpers;
use clumpdem::experiments::seeder::{
    run_seeder, sweep_config, sweep_values, write_sweep, SeederConfig, SweepRow,
};
use helpers::{
    assert_same_bytes, clumpdem, fresh, json_without, local_and_planned, run_all_with_xargs, totals,
};
use std::path::Path;

/// The measured data: the caliper sample's length scatter and the sliding angle of a plate of
/// bonded seeds on steel and on the apparatus coupon.
const MEASURED: &str = "\
experiment,surface,replicate,observable,value,unit,uncertainty
sizing,,1,seed_length_cv,0.1,1,0.005
inclined_sliding,steel,1,sliding_angle,30.0,deg,0.3
inclined_sliding,apparatus,1,sliding_angle,31.0,deg,0.3
";

/// The diagnosis: no base parameter, one candidate effect (seconds of simulation).
const CONFIG: &str = "\
parameters = []
effects = [\"size_distribution\"]
";

/// Runs per state in `campaign status`, and the number of stage lines.
fn status(dir: &Path) -> ([usize; 4], usize) {
    let s = clumpdem(&["campaign", "status", dir.to_str().unwrap()]);
    let stages = s.lines().filter(|l| l.starts_with("diagnose")).count();
    (totals(&s), stages)
}

#[test]
fn a_diagnosis_through_xargs_gives_the_local_diagnosis_from_its_cache() {
    let root = fresh("campaign-diagnose");
    let (measured, config) = (root.join("measured.csv"), root.join("diagnose.toml"));
    std::fs::write(&measured, MEASURED).unwrap();
    std::fs::write(&config, CONFIG).unwrap();
    let args = [
        "--measured",
        measured.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
    ];
    let (local, dist, planned) = local_and_planned(&root, "diagnose", &args);
    // the first stage: the declared model and the effect at its reference value on the three
    // runs of the data
    assert!(
        planned.contains("planned stage diagnose: runs 0-5"),
        "{planned}"
    );
    let rounds = run_all_with_xargs(&dist);
    let ((done, stages), local_json) = (status(&dist), local.join("diagnosis.json"));
    assert_eq!(done[1..], [0, 0, 0], "{done:?}");
    let want = json_without(&local_json, &[]);
    assert_eq!(
        done[0],
        want["simulations"].as_u64().unwrap() as usize,
        "every simulation of the local diagnosis is a planned run"
    );
    assert_eq!(rounds, stages, "one round per stage");
    let got = json_without(&dist.join("diagnosis.json"), &[]);
    assert_eq!(
        (got["simulations"].as_u64(), got["cache_hits"].as_u64()),
        (Some(0), Some(done[0] as u64))
    );
    let counters = ["simulations", "cache_hits"];
    assert_eq!(
        json_without(&dist.join("diagnosis.json"), &counters),
        json_without(&local_json, &counters)
    );
    // the merged cache is the local one: file for file
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d.join("simulations"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(&dist), names(&local));
    for f in names(&local) {
        let read = |d: &Path| std::fs::read(d.join("simulations").join(&f)).unwrap();
        assert!(read(&dist) == read(&local), "simulations/{f}");
    }
    // a local diagnose on the merged folder simulates nothing
    let again = clumpdem(
        &[
            &["diagnose"][..],
            &args,
            &["--out", dist.to_str().unwrap(), "--json"],
        ]
        .concat(),
    );
    let v: serde_json::Value = serde_json::from_str(again.trim()).unwrap();
    assert_eq!(v["simulations"], 0);
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn a_seeder_sweep_runs_one_wheel_speed_per_process_into_the_sweep_table() {
    let root = fresh("campaign-seeder");
    let dir = root.join("sweep");
    let d = dir.to_str().unwrap();
    // two seeds metered after the warm-up: seconds a speed
    let planned = clumpdem(&[
        "campaign", "plan", "seeder", "--rpm", "60,90", "--seeds", "2", "--out", d,
    ]);
    assert!(
        planned.contains("planned stage seeder: runs 0-1"),
        "{planned}"
    );
    for (k, rpm) in [60.0, 90.0].iter().enumerate() {
        let text = std::fs::read_to_string(dir.join(format!("campaign/runs/{k:05}.json"))).unwrap();
        let run: serde_json::Value = serde_json::from_str(&text).unwrap();
        let cfg = &run["task"]["seeder"];
        assert_eq!(cfg["rpm"].as_f64(), Some(*rpm), "{text}");
        assert_eq!(cfg["vtk_interval"].as_f64(), Some(0.0));
        assert_eq!(run["responses"][0], "forward_speed_m_s");
    }
    let merged = clumpdem(&["campaign", "merge", d]);
    assert!(
        merged.contains("2 runs of stage seeder are to be run"),
        "{merged}"
    );
    assert!(!dir.join("sweep.csv").exists());
    assert_eq!(run_all_with_xargs(&dir), 1);
    // the same sweep run here, as the example runs it, gives the same table
    let want = root.join("local");
    let rows: Vec<SweepRow> = [60.0, 90.0]
        .iter()
        .map(|&rpm| {
            let base = SeederConfig::default();
            let c = sweep_config(&base, rpm, 2.0);
            let r = run_seeder(&c, &want.join(format!("rpm-{rpm}")), None, &mut |_, _| {}).unwrap();
            SweepRow {
                rpm,
                values: sweep_values(&r),
                wall_time_s: r.wall_time_s,
            }
        })
        .collect();
    write_sweep(&want, &rows).unwrap();
    assert_same_bytes(&dir, &want, &["sweep.csv"]);
    let timings = std::fs::read_to_string(dir.join("sweep.timings.csv")).unwrap();
    assert_eq!(timings.lines().count(), 3, "{timings}");
    std::fs::remove_dir_all(&root).ok();
}
