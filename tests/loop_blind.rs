//! Blind test on the cheap plan: synthetic data with each hidden effect of the library, and
//! with none, diagnosed: the right one is named and the error falls. The shared
//! simulations (declared model, parameter steps, effects at their reference) run once for
//! all tests of this file (one cached simulator).

use std::sync::OnceLock;

use clumpdem::study::closed_loop::synth::{plan, synth, SynthConfig};
use clumpdem::study::closed_loop::{diagnose, warm, DiagnoseConfig, Diagnosis, Simulator};

fn shared() -> &'static (DiagnoseConfig, Simulator) {
    static S: OnceLock<(DiagnoseConfig, Simulator)> = OnceLock::new();
    S.get_or_init(|| {
        let cfg = DiagnoseConfig {
            verify: false,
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

fn named_and_error_falls(effect: &str, seed: u64, verify: bool) {
    let d = blind(effect, seed, verify);
    assert_eq!(d.effect, effect, "candidates {:#?}", d.candidates);
    assert!(
        d.error_after < d.error_before,
        "{} -> {}",
        d.error_before,
        d.error_after
    );
}

/// Hidden cohesion is found; the re-simulated error falls.
#[test]
fn finds_cohesion() {
    named_and_error_falls("cohesion", 1, true);
}

/// Hidden seed-steel restitution is found.
#[test]
fn finds_restitution() {
    named_and_error_falls("restitution", 2, false);
}

/// A smoother clump (more spheres) is found.
#[test]
fn finds_sphere_count() {
    named_and_error_falls("sphere_count", 3, false);
}

/// A spread of seed sizes is found (the caliper sample).
#[test]
fn finds_size_distribution() {
    named_and_error_falls("size_distribution", 5, false);
}

/// The centre-of-mass lever arm is found (the two-seed roller).
#[test]
fn finds_rolling_lever_arm() {
    named_and_error_falls("rolling_lever_arm", 6, false);
}

/// The elastic-plastic rolling model is found (tilted drops on a plate of seeds).
#[test]
fn finds_rolling_model() {
    named_and_error_falls("rolling_model", 7, false);
}

/// Apparatus friction differing from the inclined plane's is found (the apparatus coupon).
#[test]
fn finds_wall_friction() {
    named_and_error_falls("wall_friction", 8, false);
}

/// Without an effect, none is named and the errors stay as they are.
#[test]
fn names_none_without_an_effect() {
    let d = blind("none", 4, false);
    assert_eq!(d.effect, "none", "candidates {:#?}", d.candidates);
    assert_eq!(d.error_after, d.error_before);
}
