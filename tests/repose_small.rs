//! The repose experiment end to end on small piles (tens of seeds, coarse clumps).

mod common;

use clumpdem::experiments::repose::{run_repose, ReposeConfig};
use common::{chain_peanut, small_repose};

/// A 100-seed pile completes, settles by itself, loses no seed and writes its outputs.
#[test]
fn small_pile_completes_and_writes_outputs() {
    let dir = std::env::temp_dir().join(format!("clumpdem-repose-{}", std::process::id()));
    let mut cfg = small_repose(100);
    cfg.vtk_interval = 0.2;
    let (r, m) = run_repose(&cfg, &chain_peanut(5), Some(&dir), &mut |_| {}).unwrap();
    assert!(r.settled, "pile did not come to rest");
    assert_eq!(r.seeds, 100);
    assert_eq!(r.seeds_lost, 0);
    assert!(
        r.angle_deg > 5.0 && r.angle_deg < 45.0,
        "angle {}",
        r.angle_deg
    );
    assert_eq!(m.angles_by_view.len(), 8);
    for f in [
        "series.csv",
        "result.json",
        "vtk/bodies_00000.vtk",
        "vtk/spheres_00001.vtk",
        "vtk/walls_00000.vtk",
    ] {
        assert!(dir.join(f).exists(), "missing {f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A higher rolling friction gives a steeper pile (separation > 3 deg, well beyond the ~1.4 deg
/// standard error of an 8-view mean on this pile).
#[test]
fn higher_rolling_friction_gives_steeper_pile() {
    let angle = |mu_r: f64| {
        let mut cfg = small_repose(100);
        cfg.seed_seed.rolling_friction = mu_r;
        run_repose(&cfg, &chain_peanut(5), None, &mut |_| {})
            .unwrap()
            .0
            .angle_deg
    };
    let (low, high) = (angle(0.02), angle(0.6));
    assert!(
        high > low + 3.0,
        "mu_r 0.02 -> {low:.2} deg, 0.6 -> {high:.2} deg"
    );
}

/// Same seed, same result.
#[test]
fn same_seed_same_angle() {
    let run = || {
        run_repose(&small_repose(80), &chain_peanut(5), None, &mut |_| {})
            .unwrap()
            .0
    };
    let (a, b) = (run(), run());
    assert_eq!(a.angle_deg, b.angle_deg);
    assert_eq!(a.steps, b.steps);
}

/// Bad configs fail with one message naming the field and the allowed range.
#[test]
fn bad_config_names_field() {
    let e = ReposeConfig::from_toml("seeds = 10\nbogus = 1\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("bogus"), "{e}");
    let e = ReposeConfig::from_toml(
        "[seed_material]\nname='peanut'\ndensity=1390.0\nshear_modulus=6e6\npoisson_ratio=0.6\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("seed_material.poisson_ratio") && e.contains("(-1, 0.5]"),
        "{e}"
    );
    let e = ReposeConfig::from_toml("[seed_seed]\na='peanut'\nb='peanut'\nrestitution=0.0\nstatic_friction=0.4\nrolling_friction=0.1\n").unwrap_err().to_string();
    assert!(
        e.contains("seed_seed.restitution") && e.contains("(0, 1]"),
        "{e}"
    );
    let e = ReposeConfig::from_toml("[seed_steel]\na='peanut'\nb='steel'\nrestitution=0.5\nstatic_friction=-0.1\nrolling_friction=0.1\n").unwrap_err().to_string();
    assert!(e.contains("seed_steel.static_friction"), "{e}");
    let e = ReposeConfig::from_toml(
        "[cylinder]\ninner_diameter=-0.08\nheight=0.15\nlift_speed=0.1\nlift_height=0.1\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("cylinder.inner_diameter"), "{e}");
}

/// A time step above the stability estimate is refused unless forced.
#[test]
fn step_above_stability_is_refused() {
    let mut cfg = small_repose(10);
    cfg.time_step.rule = clumpdem::material::TimeStepRule::Fixed;
    cfg.time_step.fixed = 1e-3;
    let e = run_repose(&cfg, &chain_peanut(3), None, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(e.contains("time_step") && e.contains("stability"), "{e}");
}
