//! The angle measurement: off-centre piles, stray spheres, bad settings, determinism.

use clumpdem::measure::synthetic::ConeSpec;
use clumpdem::measure::{measure_pile, MeasureConfig, Measurement, PileSphere};

fn cone() -> ConeSpec {
    ConeSpec {
        angle_deg: 27.0,
        base_radius_m: 0.07,
        seed: 11,
        ..Default::default()
    }
}

fn sphere(x: f64, y: f64, z: f64, r: f64) -> PileSphere {
    PileSphere {
        center: [x, y, z],
        radius: r,
    }
}

fn summary(m: &Measurement) -> [f64; 5] {
    [
        m.angle_deg,
        m.angle_sd_deg,
        m.surface.angle_deg,
        m.pile_height_m,
        m.pile_base_radius_m,
    ]
}

#[test]
fn off_centre_pile_on_a_raised_plate() {
    let centred = measure_pile(&cone().spheres(), &MeasureConfig::default()).unwrap();
    let spec = ConeSpec {
        centre_xy_m: [0.083, -0.041],
        plate_z_m: 0.012,
        ..cone()
    };
    let cfg = MeasureConfig {
        plate_z_m: 0.012,
        ..Default::default()
    };
    let m = measure_pile(&spec.spheres(), &cfg).unwrap();
    assert!(m.axis_estimated);
    let [x, y] = m.axis_xy_m;
    assert!(
        (x - 0.083).abs() < 1e-3 && (y + 0.041).abs() < 1e-3,
        "axis {x} {y}"
    );
    assert!((m.angle_deg - 27.0).abs() < 0.5, "{}", m.angle_deg);
    assert!(
        (m.surface.angle_deg - 27.0).abs() < 0.5,
        "{}",
        m.surface.angle_deg
    );
    assert!((m.angle_deg - centred.angle_deg).abs() < 0.3);
    assert!((m.pile_height_m - centred.pile_height_m).abs() < 1e-3);
    // A wrong plate height is caught, not measured.
    let err = measure_pile(&spec.spheres(), &MeasureConfig::default()).unwrap_err();
    assert!(err.to_string().contains("plate_z_m"), "{err}");
}

#[test]
fn given_axis_is_used() {
    let cfg = MeasureConfig {
        axis_xy_m: Some([0.0005, 0.0]),
        ..Default::default()
    };
    let m = measure_pile(&cone().spheres(), &cfg).unwrap();
    assert!(!m.axis_estimated && m.axis_xy_m == [0.0005, 0.0]);
    assert!((m.surface.angle_deg - 27.0).abs() < 0.5);
}

#[test]
fn stray_spheres_apart_from_the_pile_change_nothing() {
    let pile = cone().spheres();
    let clean = measure_pile(&pile, &MeasureConfig::default()).unwrap();
    let mut dirty = pile.clone();
    dirty.extend([
        sphere(0.30, 0.02, 0.004, 0.004),  // a seed that rolled far away
        sphere(-0.12, 0.11, 0.002, 0.002), // one beside the toe, on the plate
        sphere(-0.121, 0.113, 0.005, 0.002),
        sphere(0.15, -0.2, 0.09, 0.003), // in flight, off to the side
        sphere(0.0, 0.0, 0.12, 0.003),   // in flight, high over the crest: seen apart in every view
        sphere(0.9, 0.9, 0.004, 0.004),  // out of the frame
        sphere(0.05, 0.0, -0.05, 0.004), // fell off the plate, below it
    ]);
    let m = measure_pile(&dirty, &MeasureConfig::default()).unwrap();
    assert_eq!(summary(&m), summary(&clean));
    assert_eq!(m.angles_by_view, clean.angles_by_view);
    assert_eq!(m.surface.angles_by_sector, clean.surface.angles_by_sector);
    assert_eq!(m.axis_xy_m, clean.axis_xy_m);
}

#[test]
fn deterministic_and_order_independent() {
    let pile = cone().spheres();
    assert_eq!(pile, cone().spheres());
    let a = measure_pile(&pile, &MeasureConfig::default()).unwrap();
    let b = measure_pile(&pile, &MeasureConfig::default()).unwrap();
    assert_eq!(a, b);
    let reversed: Vec<PileSphere> = pile.iter().rev().copied().collect();
    let c = measure_pile(&reversed, &MeasureConfig::default()).unwrap();
    assert_eq!(summary(&a), summary(&c));
    let other_seed = ConeSpec { seed: 12, ..cone() }.spheres();
    assert_ne!(other_seed, pile);
}

#[test]
fn bad_settings_name_the_field() {
    let cases: Vec<(&str, MeasureConfig)> = vec![
        (
            "azimuths",
            MeasureConfig {
                azimuths: 0,
                ..Default::default()
            },
        ),
        (
            "pixel_size_m",
            MeasureConfig {
                pixel_size_m: -1e-4,
                ..Default::default()
            },
        ),
        (
            "pixel_size_m",
            MeasureConfig {
                pixel_size_m: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "band_low",
            MeasureConfig {
                band_low: -0.1,
                ..Default::default()
            },
        ),
        (
            "band_high",
            MeasureConfig {
                band_high: 0.1,
                ..Default::default()
            },
        ),
        (
            "min_fit_points",
            MeasureConfig {
                min_fit_points: 1,
                ..Default::default()
            },
        ),
        (
            "frame_half_width_m",
            MeasureConfig {
                frame_half_width_m: 10.0,
                ..Default::default()
            },
        ),
        (
            "surface_cell_m",
            MeasureConfig {
                surface_cell_m: 0.0,
                ..Default::default()
            },
        ),
        (
            "surface_sectors",
            MeasureConfig {
                surface_sectors: 0,
                ..Default::default()
            },
        ),
        (
            "axis_xy_m",
            MeasureConfig {
                axis_xy_m: Some([f64::INFINITY, 0.0]),
                ..Default::default()
            },
        ),
    ];
    for (field, cfg) in cases {
        let err = cfg.validate().unwrap_err().to_string();
        assert!(err.contains(field), "{field}: {err}");
        let err = measure_pile(&cone().spheres(), &cfg)
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{field}: {err}");
    }
    assert!(MeasureConfig::default().validate().is_ok());
}

#[test]
fn toml_settings_with_defaults_and_unknown_keys() {
    let cfg: MeasureConfig = toml::from_str("azimuths = 12\nband_low = 0.2").unwrap();
    assert_eq!(cfg.azimuths, 12);
    assert_eq!(cfg.band_low, 0.2);
    assert_eq!(cfg.pixel_size_m, MeasureConfig::default().pixel_size_m);
    let err = toml::from_str::<MeasureConfig>("azimuth = 12").unwrap_err();
    assert!(err.to_string().contains("azimuth"), "{err}");
}

#[test]
fn measurement_as_json() {
    let m = measure_pile(&cone().spheres(), &MeasureConfig::default()).unwrap();
    let v: serde_json::Value = serde_json::to_value(&m).unwrap();
    for key in [
        "angle_deg",
        "angle_sd_deg",
        "angles_by_view",
        "pile_height_m",
        "pile_base_radius_m",
    ] {
        assert!(v.get(key).is_some(), "{key}");
    }
    assert_eq!(v["angles_by_view"].as_array().unwrap().len(), 8);
    assert_eq!(
        v["surface"]["angles_by_sector"].as_array().unwrap().len(),
        8
    );
    let back: Measurement = serde_json::from_value(v).unwrap();
    assert_eq!(back.angle_deg, m.angle_deg);
    assert_eq!(back.config, m.config);
}

#[test]
fn bad_piles_are_errors() {
    let cfg = MeasureConfig::default();
    assert!(measure_pile(&[], &cfg).is_err());
    let err = measure_pile(&[sphere(0.0, 0.0, f64::NAN, 0.01)], &cfg).unwrap_err();
    assert!(err.to_string().contains("sphere 0"), "{err}");
    // a single sphere is no pile: too few boundary points in the slope band, said so
    let err = measure_pile(&[sphere(0.0, 0.0, 0.002, 0.002)], &cfg).unwrap_err();
    assert!(err.to_string().contains("min_fit_points"), "{err}");
}

#[test]
fn fewer_views_and_a_coarser_pixel() {
    let cfg = MeasureConfig {
        azimuths: 3,
        pixel_size_m: 0.5e-3,
        ..Default::default()
    };
    let m = measure_pile(&cone().spheres(), &cfg).unwrap();
    assert_eq!(m.views.len(), 3);
    assert_eq!(m.views[1].azimuth_deg, 60.0);
    assert!((m.angle_deg - 27.0).abs() < 0.6, "{}", m.angle_deg);
    let one = MeasureConfig {
        azimuths: 1,
        ..Default::default()
    };
    let m = measure_pile(&cone().spheres(), &one).unwrap();
    assert!((m.angle_deg - 27.0).abs() < 0.8, "{}", m.angle_deg);
}
