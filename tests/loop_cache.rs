//! The loop's simulations are kept on disk: a second diagnosis of the same data in the same
//! folder simulates nothing and gives the same answer.

use clumpdem::study::closed_loop::{
    diagnose, DiagnoseConfig, MeasuredData, Observation, Simulator,
};

fn row(
    experiment: &str,
    surface: Option<&str>,
    observable: &str,
    value: f64,
    u: f64,
) -> Observation {
    Observation {
        experiment: experiment.into(),
        conditions: surface
            .map(|s| [("surface".to_string(), s.to_string())].into())
            .unwrap_or_default(),
        replicate: 1,
        observable: observable.into(),
        value,
        unit: clumpdem::experiments::lab::observable(observable)
            .unwrap()
            .unit
            .into(),
        uncertainty: Some(u),
        method: None,
    }
}

#[test]
fn a_rerun_reads_every_simulation_back() {
    let dir = std::env::temp_dir().join(format!("clumpdem-loop-cache-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cfg = DiagnoseConfig {
        parameters: vec![],
        effects: vec!["size_distribution".into()],
        ..DiagnoseConfig::default()
    };
    let data = MeasuredData {
        condition_names: vec![],
        rows: vec![
            row("sizing", None, "seed_length_cv", 0.1, 0.005),
            row(
                "inclined_sliding",
                Some("steel"),
                "sliding_angle",
                30.0,
                0.3,
            ),
        ],
    };
    let run = || {
        let sim = Simulator::new(cfg.lab.clone())
            .with_disk_cache(&dir)
            .unwrap();
        diagnose(&cfg, &sim, &data).unwrap()
    };
    let first = run();
    assert!(first.simulations >= 4 && first.cache_hits == 0, "{first:?}");
    // the caliper sample's cv is 0.876 size_sd (5 classes): 0.1 is size_sd 0.114
    assert_eq!(first.effect, "size_distribution");
    let sd = first.effect_parameters["size_sd"];
    assert!((sd - 0.1 / 0.876).abs() < 0.005, "size_sd {sd}");
    let second = run();
    assert_eq!(second.simulations, 0);
    assert_eq!(second.cache_hits, first.simulations);
    assert_eq!(second.effect, first.effect);
    assert_eq!(second.error_after, first.error_after);
    std::fs::remove_dir_all(&dir).unwrap();
}
