//! A user's own seed model: a clump file as the lab's seed runs every experiment, and the
//! effects that cannot apply to it (a fixed sphere count) are left out before any simulation.

use clumpdem::clump::write_model;
use clumpdem::experiments::lab::{Conditions, LabConfig, LabModel};
use clumpdem::study::closed_loop::DiagnoseConfig;

#[test]
fn a_clump_file_is_the_lab_seed() {
    let dir = std::env::temp_dir().join(format!("clumpdem-user-seed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("chain5.csv");
    let chain = LabModel::cheap();
    write_model(&path, &chain.seed_clump().unwrap(), &[]).unwrap();
    let toml = format!(
        "[lab.model]\nseed = {{ kind = \"file\", path = {:?} }}\n",
        path.display().to_string()
    );
    let cfg = DiagnoseConfig::from_toml(&toml).unwrap();
    let file = cfg.lab.model.clone();
    assert_eq!(file.seed_clump().unwrap().spheres.len(), 5);
    // the same clump read from its file rolls at the same angle (lab scatter 0.3 deg)
    let lab = LabConfig::cheap();
    let steel: Conditions = [("surface".to_string(), "steel".to_string())].into();
    let angle = |m: &LabModel| lab.run("inclined_rolling", &steel, m).unwrap()["rolling_angle"];
    let (a, b) = (angle(&chain), angle(&file));
    assert!((a - b).abs() < 0.1, "chain {a} deg, its file {b} deg");
    // a file's sphere count is fixed: sphere_count is left out, or an error when named
    let (kept, warnings) = cfg.candidate_effects().unwrap();
    assert!(kept.iter().all(|e| e.name != "sphere_count"));
    assert!(warnings
        .iter()
        .any(|w| w.contains("`sphere_count`") && w.contains("fixed")));
    let named = DiagnoseConfig {
        effects: vec!["sphere_count".into()],
        ..cfg
    };
    assert!(named
        .validate()
        .unwrap_err()
        .to_string()
        .contains("`sphere_count`"));
    std::fs::remove_dir_all(&dir).unwrap();
}
