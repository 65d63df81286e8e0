//! A set-up discrepancy is told from the physical effects: the declared model's own rolling
//! angles shifted by +1.5 deg are diagnosed as an offset in `rolling_angle`, not as an effect.

use clumpdem::study::closed_loop::synth::plan;
use clumpdem::study::closed_loop::{
    diagnose, DiagnoseConfig, MeasuredData, Observation, RunKey, Simulator,
};

#[test]
fn an_offset_in_one_observable_is_named_a_discrepancy() {
    let cfg = DiagnoseConfig {
        effects: vec!["cohesion".into(), "rolling_lever_arm".into()],
        ..DiagnoseConfig::default()
    };
    let runs: Vec<RunKey> = plan("cheap")
        .unwrap()
        .into_iter()
        .filter(|r| {
            r.experiment == "inclined_rolling"
                || (r.experiment == "inclined_sliding" && r.conditions["surface"] == "steel")
        })
        .collect();
    assert_eq!(runs.len(), 3);
    let sim = Simulator::new(cfg.lab.clone());
    let predicted = sim.predict(&cfg.lab.model, &runs);
    let mut rows = vec![];
    // two replicates of each run (the same simulation: common random numbers), so that the
    // two base parameters and one candidate leave degrees of freedom
    for (run, obs) in runs.iter().zip(predicted) {
        for (name, value) in obs {
            let shift = if name == "rolling_angle" { 1.5 } else { 0.0 };
            for replicate in 1..=2 {
                rows.push(Observation {
                    experiment: run.experiment.clone(),
                    conditions: run.conditions.clone(),
                    replicate,
                    unit: "deg".into(),
                    observable: name.clone(),
                    value: value + shift,
                    uncertainty: Some(0.15),
                    method: None,
                });
            }
        }
    }
    let data = MeasuredData {
        condition_names: vec![],
        rows,
    };
    let d = diagnose(&cfg, &sim, &data).unwrap();
    eprintln!(
        "{} {:?} {}: {:.2} -> {:.2}",
        d.effect, d.effect_parameters, d.reason, d.error_before, d.error_after
    );
    assert_eq!(d.effect, "offset:rolling_angle", "{:#?}", d.candidates);
    let offset = d.effect_parameters["offset_deg"];
    assert!((offset - 1.5).abs() < 0.2, "offset {offset}");
    assert!(d
        .description
        .starts_with("set-up/measurement discrepancy in rolling_angle: +1."));
    assert!(
        d.error_after < 1.0 && d.error_before > 3.0,
        "{} -> {}",
        d.error_before,
        d.error_after
    );
}
