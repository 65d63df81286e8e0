//! The hopper experiment: the starting lattice, refused input, and the discharge rate against
//! Beverloo's correlation W = C rho_b sqrt(g) (D - k d)^(5/2) (Beverloo, Leniger and van de
//! Velde 1961) over three orifice diameters, with the bulk density measured in each settled bed.

use clumpdem::experiments::hopper::{Hopper, HopperClump, HopperConfig};

/// Sphere diameter of the Beverloo hopper (m).
const D_SPHERE: f64 = 0.006;

/// Spheres in the Beverloo hopper: a bed about as tall as the 72 mm hopper is wide.
const SEEDS: usize = 1500;

/// The Beverloo hopper: 1500 spheres of 6 mm, 72 mm wide, orifice `orifice` sphere diameters;
/// sliding friction 0.5 and rolling friction 0.05, as for glass beads.
fn sphere_hopper(orifice: f64) -> HopperConfig {
    let mut cfg = HopperConfig::for_seeds(SEEDS, HopperClump::Sphere { diameter: D_SPHERE });
    cfg.hopper.diameter = 12.0 * D_SPHERE;
    cfg.hopper.orifice_diameter = orifice * D_SPHERE;
    cfg.hopper.height = 0.3;
    cfg.settle_time = 0.2;
    for it in [&mut cfg.seed_seed, &mut cfg.seed_steel] {
        it.static_friction = 0.5;
        it.rolling_friction = 0.05;
    }
    cfg
}

#[test]
fn lattice_seeds_are_clear_of_each_other_and_of_the_walls() {
    let mut cfg = sphere_hopper(5.0);
    cfg.seeds = 400;
    let mut h = Hopper::build(&cfg).unwrap();
    assert_eq!(h.fill().unwrap(), 400);
    let p: Vec<_> = h.sim.seeds().map(|s| s.position).collect();
    assert_eq!(p.len(), 400);
    let r = 0.5 * D_SPHERE;
    for (i, a) in p.iter().enumerate() {
        assert!(a.z >= r && a.xy().norm() + r <= 0.5 * cfg.hopper.diameter);
        for b in &p[..i] {
            assert!((a - b).norm() >= 2.0 * r, "{a} {b}");
        }
    }
    // the bed measure on the lattice: one sphere per cubic cell of 1.1 diameters, within the
    // count of one lattice layer in the four-layer measuring region (25 %)
    let bed = h.bed();
    let solid = bed.bulk_density / cfg.seed_material.density;
    let cubic = std::f64::consts::PI / 6.0 / 1.1f64.powi(3);
    assert!((solid / cubic - 1.0).abs() < 0.25, "{solid} {cubic}");
}

#[test]
fn refused_input_names_the_field() {
    let mut cfg = sphere_hopper(5.0);
    cfg.hopper.orifice_diameter = 1.2 * D_SPHERE;
    let e = Hopper::build(&cfg).err().unwrap().to_string();
    assert!(
        e.contains("hopper.orifice_diameter") && e.contains("k d"),
        "{e}"
    );
    let mut cfg = sphere_hopper(5.0);
    cfg.hopper.height = 0.02;
    let mut h = Hopper::build(&cfg).unwrap();
    let e = h.fill().err().unwrap().to_string();
    assert!(e.contains("hopper.height"), "{e}");
    let mut cfg = sphere_hopper(5.0);
    cfg.lattice.jitter = 0.5;
    let e = Hopper::build(&cfg).err().unwrap().to_string();
    assert!(
        e.contains("lattice.jitter") && e.contains("[0, 0.25]"),
        "{e}"
    );
}

/// Published range of Beverloo's k (spheres: 1.2-3; the chain peanut's d is its
/// volume-equivalent diameter, see docs/hopper.md).
const K_RANGE: (f64, f64) = (1.2, 3.0);

/// Largest spread of the three orifices' k: one k must fit all three, which is the
/// (D - k d)^(5/2) scaling.
const K_SPREAD: f64 = 0.5;

/// Largest ratio between the three orifices' W / W_Beverloo at k = 1.5: the rate scales as
/// (D - 1.5 d)^(5/2) when the ratio is the same at every D.
const SCALING: f64 = 1.15;

/// Largest difference of the steady window's two halves, as a fraction of its rate.
const STEADY: f64 = 0.25;

/// The Beverloo hopper of chain-11 peanuts: 1500 seeds, 130 mm wide, orifice `orifice` m.
fn chain_hopper(orifice: f64) -> HopperConfig {
    let mut cfg = HopperConfig::for_seeds(1500, HopperClump::Chain { spheres: 11 });
    cfg.hopper.diameter = 0.13;
    cfg.hopper.orifice_diameter = orifice;
    cfg
}

/// k from a measured rate with C fixed: D - k d = (W / (C rho_b sqrt(g)))^(2/5).
fn k_of(w: f64, c: f64, bulk_density: f64, orifice: f64, d: f64) -> f64 {
    (orifice - (w / (c * bulk_density * 9.81f64.sqrt())).powf(0.4)) / d
}

#[test]
#[ignore = "release-mode check, three discharges of 1500 seeds (minutes): cargo test --release --test hopper_beverloo -- --ignored"]
fn discharge_rate_follows_beverloo_over_three_orifices() {
    let (mut ks, mut ratios) = (vec![], vec![]);
    for orifice in [0.05, 0.06, 0.07] {
        let cfg = chain_hopper(orifice);
        let mut h = Hopper::build(&cfg).unwrap();
        h.fill().unwrap();
        h.settle().unwrap();
        let bed = h.bed();
        let (_, t1) = cfg.window();
        while h.sim.time() < t1 {
            h.step().unwrap();
        }
        let w = h.discharge().unwrap();
        let k = k_of(
            w.rate_kg_s,
            cfg.beverloo.c,
            bed.bulk_density,
            orifice,
            h.seed_diameter(),
        );
        eprintln!(
            "D = {orifice} m: W = {:.4} kg/s (halves {:.4}, {:.4}), rho_b = {:.0} kg/m^3, k = {k:.2}",
            w.rate_kg_s, w.first_half_kg_s, w.second_half_kg_s, bed.bulk_density
        );
        assert!(
            (w.first_half_kg_s - w.second_half_kg_s).abs() <= STEADY * w.rate_kg_s,
            "not steady: {w:?}"
        );
        assert!(k >= K_RANGE.0 && k <= K_RANGE.1, "k = {k}");
        ks.push(k);
        ratios.push(w.rate_kg_s / h.beverloo(bed.bulk_density));
    }
    let spread =
        ks.iter().cloned().fold(f64::MIN, f64::max) - ks.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread <= K_SPREAD, "k = {ks:?}");
    let (lo, hi) = ratios
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &r| (a.min(r), b.max(r)));
    assert!(hi / lo <= SCALING, "W / W_Beverloo = {ratios:?}");
}
