//! The virtual lab on cheap sizes: the single-body tests obey their physics, configs
//! validate, unknown conditions are errors; the drum's bed turns with its wall.

use clumpdem::experiments::lab::{Conditions, LabConfig};

fn run(
    lab: &LabConfig,
    exp: &str,
    cond: &[(&str, &str)],
    model_edit: impl Fn(&mut clumpdem::experiments::lab::LabModel),
) -> f64 {
    let c: Conditions = cond
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let mut m = lab.model.clone();
    model_edit(&mut m);
    *lab.run(exp, &c, &m).unwrap().values().next().unwrap()
}

/// The plate slides near atan(mu_s) (Coulomb), a little later for the tilt rate's lag, on
/// both surfaces, and later for a higher friction.
#[test]
fn sliding_angle_follows_coulomb() {
    let lab = LabConfig::cheap();
    for (surface, mu) in [("steel", 0.53), ("peanut", 0.43)] {
        let a = run(&lab, "inclined_sliding", &[("surface", surface)], |_| {});
        let coulomb = mu_f(mu);
        assert!(
            a > coulomb && a < coulomb + 3.0,
            "{surface}: {a} vs {coulomb}"
        );
    }
    let steep = run(&lab, "inclined_sliding", &[("surface", "steel")], |m| {
        m.seed_steel.static_friction = 0.7
    });
    assert!(steep > mu_f(0.7), "{steep}");
}

fn mu_f(mu: f64) -> f64 {
    mu.atan().to_degrees()
}

/// The seed rolls near atan(mu_r) and later with more rolling friction.
#[test]
fn rolling_angle_follows_rolling_friction() {
    let lab = LabConfig::cheap();
    let a = run(&lab, "inclined_rolling", &[], |_| {});
    assert!(a > mu_f(0.12) && a < mu_f(0.12) + 3.0, "{a}");
    let b = run(&lab, "inclined_rolling", &[], |m| {
        m.seed_steel.rolling_friction = 0.25
    });
    assert!(b > a + 5.0, "{a} -> {b}");
}

/// A roller of two seeds end to end rolls like one seed with the sphere-radius lever (R* is
/// the same), and with the centre-of-mass lever at tan = mu_r sqrt(d^2 + r^2) / r (d half the
/// roller spacing, r the rolling sphere's radius = centre height): the same tilt-rate lag
/// as the single seed to 1 deg.
#[test]
fn roller_sees_the_lever_arm() {
    use clumpdem::contact::law::LeverArm;
    let lab = LabConfig::cheap();
    let roller = [("bonded_seeds", "2")];
    let single = run(&lab, "inclined_rolling", &[], |_| {});
    let same = run(&lab, "inclined_rolling", &roller, |_| {});
    assert!((same - single).abs() < 0.05, "{single} vs {same}");
    let com = run(&lab, "inclined_rolling", &roller, |m| {
        m.contact.rolling.lever = LeverArm::CentreOfMass
    });
    let seed = lab.model.seed_clump().unwrap();
    let d = seed.half_extents()[0];
    let r = seed.spheres.iter().map(|s| s.radius).fold(0.0, f64::max);
    let ratio = (d * d + r * r).sqrt() / r;
    let lag = single - mu_f(0.12);
    let want = mu_f(0.12 * ratio) + lag;
    assert!(
        (com - want).abs() < 1.0,
        "{com} vs {want} (ratio {ratio:.2})"
    );
}

/// On a coupon of the apparatus steel the plate slides at the apparatus friction.
#[test]
fn apparatus_coupon_sees_wall_friction() {
    let lab = LabConfig::cheap();
    let c = [("surface", "apparatus")];
    let same = run(&lab, "inclined_sliding", &c, |_| {});
    let steel = run(&lab, "inclined_sliding", &[("surface", "steel")], |_| {});
    assert_eq!(same, steel);
    let a = run(&lab, "inclined_sliding", &c, |m| {
        m.apparatus_static_friction = Some(0.8)
    });
    assert!(a > mu_f(0.8) && a < mu_f(0.8) + 3.0, "{a}");
}

/// A drop at zero tilt is the flat drop; tilted onto one end it rebounds less (the impact
/// turns the seed).
#[test]
fn tilted_drop() {
    let lab = LabConfig::cheap();
    let flat = run(&lab, "drop", &[], |_| {});
    let zero = run(&lab, "drop", &[("drop_tilt_deg", "0")], |_| {});
    assert_eq!(flat, zero);
    let tilted = run(&lab, "drop", &[("drop_tilt_deg", "30")], |_| {});
    assert!(tilted < flat - 0.05, "{flat} -> {tilted}");
}

/// The rebound height ratio is near e^2 and falls with the restitution.
#[test]
fn drop_rebound_follows_restitution() {
    let lab = LabConfig::cheap();
    let a = run(&lab, "drop", &[("drop_height_m", "0.05")], |_| {});
    assert!((a - 0.485f64.powi(2)).abs() < 0.06, "{a}");
    let b = run(&lab, "drop", &[("drop_height_m", "0.05")], |m| {
        m.seed_steel.restitution = 0.8
    });
    assert!(b > a + 0.2, "{a} -> {b}");
}

/// Unknown experiments and conditions are errors naming them and listing the known ones.
#[test]
fn unknown_names_are_errors() {
    let lab = LabConfig::cheap();
    let c: Conditions = [("bogus_m".to_string(), "1".to_string())].into();
    let e = lab.run("drop", &c, &lab.model).unwrap_err().to_string();
    assert!(e.contains("bogus_m") && e.contains("drop_height_m"), "{e}");
    let e = lab
        .run("sieve", &Conditions::new(), &lab.model)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sieve") && e.contains("repose"), "{e}");
    let e = LabConfig::from_toml("[drop]\ndrop_height_m = -1.0\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("drop.drop_height_m"), "{e}");
}

/// The rotating drum (40 chain seeds, 80 mm drum): until the bed first avalanches it rests on
/// the turning wall and turns with it as a rigid body, so the inclination of its major axis
/// grows at the drum's rate. At 1 rad/s the bed angle sampled 0.05 s and 0.25 s after the drum
/// starts differs by 0.2 rad = 11.46 deg (2 %: the bed is not perfectly rigid while it beds
/// in; it follows to about 0.5 %). Both samples lie below 25 deg, short of the first avalanche.
#[test]
fn drum_bed_turns_with_the_wall_before_it_flows() {
    use clumpdem::experiments::lab::drum::DrumConfig;
    let model = clumpdem::experiments::lab::LabModel::cheap();
    let angle_after = |s: f64| {
        let cfg = DrumConfig {
            rotation_speed_rad_s: 1.0,
            spin_up_time: s,
            measure_time: 0.005,
            sample_interval: 0.005,
            ..DrumConfig::cheap()
        };
        cfg.run(&Conditions::new(), &model).unwrap()["drum_dynamic_angle"]
    };
    let (a, b) = (angle_after(0.05), angle_after(0.25));
    let turned = (b - a).to_radians();
    assert!(
        (turned / 0.2 - 1.0).abs() < 0.02,
        "{a} -> {b} deg: {turned} rad"
    );
    assert!(a > 0.0 && b < 25.0, "{a} -> {b} deg");
}
