//! Blind test with a user's own seed: a 7-sphere bent chain written to a clump file, seeds of
//! several sizes (size SD 5 %), repose piles only (2 cylinder diameters x 2 lift speeds x 2
//! replicates of the truth), cohesion hidden at a known magnitude beyond the library's range
//! (1e5 J/m^3, a wet seed), with the user's own range for it in the config. The loop must
//! name cohesion, or list it among the candidates it cannot tell apart with a top next test
//! at which the truth's own result is closest to cohesion's prediction; in that case the lab
//! runs that test (two replicates of the truth) and the loop diagnoses the piles and the new
//! test together, as a user would. Cohesion's converged magnitude must then be within 15 %.
//! Piles of 80 seeds; the height map has 3 mm cells in 4 sectors and a line fit needs 4 points
//! (`measure.surface_cell_m`, `surface_sectors`, `min_fit_points`), so that each sector of
//! these small piles holds enough cells for its fit.

use clumpdem::clump::build::MASS_COLUMNS;
use clumpdem::clump::mass::principal_model;
use clumpdem::clump::{write_model, ClumpSphere, MassBasis};
use clumpdem::experiments::lab::observable;
use clumpdem::study::closed_loop::data::RunKey;
use clumpdem::study::closed_loop::next_test::{predictions, remaining};
use clumpdem::study::closed_loop::synth::{draw_truth, synth, SynthConfig};
use clumpdem::study::closed_loop::{diagnose, DiagnoseConfig, Diagnosis, MeasuredData, Simulator};

/// The hidden cohesion (J/m^3) and the tolerance on its converged magnitude.
const COHESION: f64 = 1.0e5;
const TOLERANCE: f64 = 0.15;

/// Seven spheres on an arc bent 25 deg end to end: a kernel 17 mm long, 7.6 mm thick.
fn bent_chain() -> Vec<ClumpSphere> {
    (0..7)
        .map(|k| {
            let t = (k as f64 - 3.0) / 3.0;
            let phi = t * 12.5f64.to_radians();
            let rho = 0.03;
            ClumpSphere {
                center: [rho * phi.sin(), 0.0, rho * (phi.cos() - 1.0)],
                radius: 3.8e-3 * (1.0 - 0.25 * t * t),
                surface: true,
            }
        })
        .collect()
}

fn runs() -> Vec<RunKey> {
    let mut out = vec![];
    for d in ["0.04", "0.05"] {
        for v in ["0.1", "0.2"] {
            out.push(RunKey {
                experiment: "repose".into(),
                conditions: [
                    ("cylinder_diameter_m".to_string(), d.to_string()),
                    ("lift_speed_m_s".to_string(), v.to_string()),
                ]
                .into(),
            });
        }
    }
    out
}

/// Ignored: it takes about 20 minutes in release on two cores (two diagnoses, 876
/// simulations); see docs/closed_loop.md, "A user's own seed", for what it measures.
#[test]
#[ignore = "about 20 minutes in release on two cores"]
fn cohesion_hidden_in_piles_of_a_users_seed_is_found_and_measured() {
    let dir = std::env::temp_dir().join(format!("clumpdem-own-seed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bent7.csv");
    let (clump, _) = principal_model(
        "bent7",
        &bent_chain(),
        MassBasis::Density(1390.0),
        MASS_COLUMNS,
    )
    .unwrap();
    write_model(&path, &clump, &[]).unwrap();
    let toml = format!(
        "effects = [\"cohesion\", \"wall_friction\", \"size_distribution\", \"rolling_lever_arm\"]\n\
         next_test_experiments = [\"repose\", \"drop\", \"inclined_sliding\", \"inclined_rolling\"]\n\
         gauss_newton_iterations = 6\n\
         scatter = \"replicates\"\n\
         verify_replicates = 8\n\
         [[parameters]]\nname = \"seed_seed.static_friction\"\nstep = 0.1\nprior_sd = 0.05\nrange = [0.1, 1.0]\n\
         [[parameters]]\nname = \"seed_seed.rolling_friction\"\nstep = 0.15\nprior_sd = 0.05\nrange = [0.02, 1.0]\n\
         [effect_ranges.cohesion]\nrange = [1.0e4, 2.5e5]\nreference = 7.0e4\n\
         [lab]\nmodel_replicates = 3\n\
         [lab.model]\nsize_sd = 0.05\nseed = {{ kind = \"file\", path = {:?} }}\n\
         [lab.repose.base]\nseeds = 80\n\
         [lab.repose.base.measure]\nsurface_sectors = 4\nsurface_cell_m = 0.003\nmin_fit_points = 4\n",
        path.display().to_string()
    );
    let cfg = DiagnoseConfig::from_toml(&toml).unwrap();
    assert_eq!(cfg.lab.model.seed_clump().unwrap().spheres.len(), 7);
    let sim = Simulator::new(cfg.lab.clone());
    let synth_cfg = SynthConfig {
        replicates: 2,
        magnitude: Some(COHESION),
        ..SynthConfig::new(cfg.lab.model.clone())
    };
    let (data, truth) = synth(&synth_cfg, &sim, &runs(), "cohesion", 3).unwrap();
    let failed = sim.failures.lock().unwrap().clone();
    assert_eq!(
        data.rows.len(),
        4 * 2 * 3,
        "angle, height, radius per pile: {failed:?}"
    );
    eprintln!("truth {:?}", truth.parameters);
    let d = cohesion_among_the_answers("repose piles", &cfg, &sim, &data);
    let d = match indistinguishable(&d).is_empty() {
        true => d,
        false => {
            // the top next test is right: the truth's own result there is closest to cohesion's
            let top = &d.next_tests[0];
            eprintln!(
                "next test {} ({:.2} sigma)",
                top.label(),
                top.separation_sigma
            );
            assert!(top.separation_sigma > 1.0, "{top:?}");
            let run = [RunKey {
                experiment: top.experiment.clone(),
                conditions: top.conditions.clone(),
            }];
            let (_, truth_model) = draw_truth(&synth_cfg, "cohesion", 3).unwrap();
            let seen = &sim.predict(&truth_model, &run)[0];
            let distance = |c| -> f64 {
                let p = &predictions(&cfg, &sim, c, &run).unwrap()[0];
                p.iter()
                    .map(|(k, v)| ((v - seen[k]) / observable(k).unwrap().model_scatter).powi(2))
                    .sum::<f64>()
                    .sqrt()
            };
            let rest = remaining(&d.candidates, &d.effect, &d.indistinguishable);
            let mut by: Vec<(f64, &str)> = rest
                .iter()
                .map(|c| (distance(c), c.effect.as_str()))
                .collect();
            by.sort_by(|a, b| a.0.total_cmp(&b.0));
            eprintln!("distance of the truth's result to each candidate (sigma): {by:?}");
            assert_eq!(by[0].1, "cohesion");
            // the lab runs that test (two replicates of the truth) and diagnoses again
            let (more, _) = synth(&synth_cfg, &sim, &run, "cohesion", 3).unwrap();
            let mut data = data.clone();
            data.rows.extend(more.rows);
            for c in more.condition_names {
                if !data.condition_names.contains(&c) {
                    data.condition_names.push(c);
                }
            }
            cohesion_among_the_answers("repose piles and the next test", &cfg, &sim, &data)
        }
    };
    let fitted = d
        .candidates
        .iter()
        .find(|c| c.effect == "cohesion")
        .unwrap();
    let ratio = fitted.effect_parameters["cohesion_j_m3"] / COHESION;
    eprintln!(
        "recovered/true cohesion = {ratio:.3} (convergence: {:?})",
        fitted.convergence
    );
    assert!((ratio - 1.0).abs() <= TOLERANCE, "ratio {ratio}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Diagnose `data` and print it; every run simulates, and cohesion is named or among the
/// candidates the diagnosis cannot tell apart.
fn cohesion_among_the_answers(
    label: &str,
    cfg: &DiagnoseConfig,
    sim: &Simulator,
    data: &MeasuredData,
) -> Diagnosis {
    let d = diagnose(cfg, sim, data).unwrap();
    print_diagnosis(label, cfg, &d);
    assert!(d.failures.is_empty(), "{:?}", d.failures);
    let names = indistinguishable(&d);
    assert!(
        d.effect == "cohesion" || names.contains(&"cohesion"),
        "{} {names:?}",
        d.effect
    );
    d
}

/// The candidates the diagnosis cannot tell from its pick.
fn indistinguishable(d: &Diagnosis) -> Vec<&str> {
    d.indistinguishable
        .iter()
        .map(|a| a.effect.as_str())
        .collect()
}

/// What the test prints of a diagnosis: the pick, the base parameters and every candidate.
fn print_diagnosis(data: &str, cfg: &DiagnoseConfig, d: &Diagnosis) {
    eprintln!(
        "{data}: {} {:?} (indistinguishable {:?}): error {:.2} -> {:.2}; {} simulations; {}",
        d.effect,
        d.effect_parameters,
        indistinguishable(d),
        d.error_before,
        d.error_after,
        d.simulations,
        d.reason
    );
    eprintln!(
        "declared seed-seed {:?}; calibrated base parameters {:?} -> {:?}",
        cfg.lab.model.seed_seed, d.base_parameters_before, d.base_parameters_after
    );
    for c in &d.candidates {
        eprintln!(
            "candidate {}: BIC {:.2}, chi2 {:.2}, error {:.2}, {:?}",
            c.effect, c.bic, c.chi2, c.error, c.effect_parameters
        );
    }
    for w in &d.warnings {
        eprintln!("warning: {w}");
    }
}
