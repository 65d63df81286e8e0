//! Blind test on the cheap plan: synthetic data with each hidden effect of the library, and
//! with none, diagnosed: the right one is named. For cohesion, restitution and wall friction
//! (magnitudes the loop converges by re-simulation) and for none, the calibrated models before
//! and after are simulated again (`verify`), so "the error falls" is measured on the
//! re-simulated models, not on the linear fits that chose the effect; the other cases check
//! the first-order naming only. The shared simulations (declared
//! model, parameter steps, effects at their reference) run once for all tests of this file
//! (one cached simulator).

use std::sync::OnceLock;

use clumpdem::study::closed_loop::synth::{plan, synth, SynthConfig};
use clumpdem::study::closed_loop::{diagnose, warm, DiagnoseConfig, Diagnosis, Simulator};

fn shared() -> &'static (DiagnoseConfig, Simulator) {
    static S: OnceLock<(DiagnoseConfig, Simulator)> = OnceLock::new();
    S.get_or_init(|| {
        // these tests check the naming; the next test is proposed from the (instant) sizing
        // check only, to keep them short (the next-test ranking has its own tests)
        let cfg = DiagnoseConfig {
            verify: false,
            next_test_experiments: vec!["sizing".into()],
            ..DiagnoseConfig::default()
        };
        let sim = Simulator::new(cfg.lab.clone());
        warm(&cfg, &sim, &plan("cheap").unwrap()).unwrap();
        (cfg, sim)
    })
}

fn blind(effect: &str, seed: u64, verify: bool) -> Diagnosis {
    let (cfg, sim) = shared();
    let runs = plan("cheap").unwrap();
    let (data, truth) = synth(
        &SynthConfig::new(cfg.lab.model.clone()),
        sim,
        &runs,
        effect,
        seed,
    )
    .unwrap();
    assert_eq!(truth.effect, effect);
    let cfg = DiagnoseConfig {
        verify,
        ..cfg.clone()
    };
    let d = diagnose(&cfg, sim, &data).unwrap();
    eprintln!(
        "{effect} {:?} -> {} {:?}: {:.2} -> {:.2}, held out {:.2} -> {:.2}",
        truth.parameters,
        d.effect,
        d.effect_parameters,
        d.error_before,
        d.error_after,
        d.held_out_error_before,
        d.held_out_error_after
    );
    d
}

/// The hidden effect is named by the first-order fit (no re-simulation: the cheap cases).
fn named(effect: &str, seed: u64) {
    let d = blind(effect, seed, false);
    assert!(!d.verified);
    assert_eq!(d.effect, effect, "candidates {:#?}", d.candidates);
}

/// The hidden effect is named, and the RMS normalised residual of the re-simulated model
/// with it is below that of the re-simulated base model re-calibrated without it.
fn named_and_simulated_error_falls(effect: &str, seed: u64) {
    let d = blind(effect, seed, true);
    assert!(d.verified);
    assert_eq!(d.effect, effect, "candidates {:#?}", d.candidates);
    assert!(d.failures.is_empty(), "{:?}", d.failures);
    assert!(
        d.error_after < d.error_before,
        "re-simulated: {} -> {}",
        d.error_before,
        d.error_after
    );
}

/// Hidden cohesion is found; the re-simulated error falls.
#[test]
fn finds_cohesion() {
    named_and_simulated_error_falls("cohesion", 1);
}

/// Hidden seed-steel restitution is found; the re-simulated error falls.
#[test]
fn finds_restitution() {
    named_and_simulated_error_falls("restitution", 2);
}

/// A smoother clump (more spheres) is named.
#[test]
fn names_sphere_count() {
    named("sphere_count", 3);
}

/// A spread of seed sizes is named (the caliper sample).
#[test]
fn names_size_distribution() {
    named("size_distribution", 5);
}

/// The centre-of-mass lever arm is named (the two-seed roller).
#[test]
fn names_rolling_lever_arm() {
    named("rolling_lever_arm", 6);
}

/// The elastic-plastic rolling model is named (tilted drops on a plate of seeds).
#[test]
fn names_rolling_model() {
    named("rolling_model", 7);
}

/// Apparatus friction differing from the inclined plane's is found (the apparatus coupon);
/// the re-simulated error falls.
#[test]
fn finds_wall_friction() {
    named_and_simulated_error_falls("wall_friction", 8);
}

/// Without an effect none is named, and the re-calibrated base model, simulated again,
/// reproduces the data to within their noise: RMS normalised residual below 1 (the synthetic
/// noise alone gives about 0.45: 0.5 lab scatters against a normalising SD of 1.12 scatters).
/// (Its error before and after are one number then: nothing is added to the model. A
/// candidate effect with one more parameter may still fit the noise a little better when
/// simulated; the criterion's penalty is what keeps it out.)
#[test]
fn names_none_without_an_effect() {
    let d = blind("none", 4, true);
    assert!(d.verified);
    assert_eq!(d.effect, "none", "candidates {:#?}", d.candidates);
    assert!(d.failures.is_empty(), "{:?}", d.failures);
    assert!(
        d.error_before < 1.0,
        "re-simulated base: {}",
        d.error_before
    );
}
