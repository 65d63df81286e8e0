//! Bad input, table by table: every validated field of every config set out of its range, one
//! at a time, must be refused with an error that names the field as the config writes it (the
//! TOML path, or the CLI flag of an impact) and its allowed range; the same through the TOML
//! loaders. Then the STL readers on truncated, non-finite and `solid`-headed binary files.

use std::path::PathBuf;

use clumpdem::api::{Domain, SimulationConfig};
use clumpdem::clump::FillOptions;
use clumpdem::error::Error;
use clumpdem::experiments::impact::ImpactConfig;
use clumpdem::experiments::lab::{LabConfig, SeedShape};
use clumpdem::experiments::repose::{ClumpSource, ReposeConfig};
use clumpdem::experiments::seeder::SeederConfig;
use clumpdem::material::TimeStepRule;
use clumpdem::measure::sensor::SensorShape;
use clumpdem::shape::{read_stl, PeanutParams};
use clumpdem::study::closed_loop::DiagnoseConfig;
use clumpdem::world::factory::Region;
use clumpdem::world::stl::read_stl_triangles;
use clumpdem::world::Motion;
use clumpdem::Vec3;

/// One case: the field as the config names it, what the message must say of the allowed
/// range, and the change that puts the field out of it.
struct Case<T> {
    field: String,
    range: String,
    set: Box<dyn Fn(&mut T)>,
}

/// A case; `range` is the start of the allowed range as the error states it (for an error
/// without a range, a phrase of the message).
fn case<T>(field: &str, range: &str, set: impl Fn(&mut T) + 'static) -> Case<T> {
    Case {
        field: field.into(),
        range: range.into(),
        set: Box::new(set),
    }
}

/// Why `e` does not name `field` and `range` (None when it does). An out-of-range error must
/// name exactly that field and state a range starting with `range`; any other error must
/// mention both.
fn misnamed(e: &Error, field: &str, range: &str) -> Option<String> {
    let ok = match e {
        Error::OutOfRange {
            field: f, range: r, ..
        } => f == field && r.starts_with(range),
        Error::Invalid(m) => m.contains(field) && m.contains(range),
        _ => false,
    };
    (!ok).then(|| format!("{field}: wanted `{field}` and \"{range}...\", got: {e}"))
}

/// Run every case through `validate` (and `load`, a TOML round trip, when given); the base
/// config must pass. All failures are reported together.
fn check<T: Clone>(
    what: &str,
    base: T,
    cases: Vec<Case<T>>,
    validate: impl Fn(&T) -> clumpdem::Result<()>,
    load: Option<&dyn Fn(&T) -> clumpdem::Result<()>>,
) {
    validate(&base).unwrap_or_else(|e| panic!("{what}: the base config is refused: {e}"));
    if let Some(load) = load {
        load(&base).unwrap_or_else(|e| panic!("{what}: the base config does not load: {e}"));
    }
    let mut bad = vec![];
    for c in &cases {
        let mut cfg = base.clone();
        (c.set)(&mut cfg);
        let checks: Vec<(&str, clumpdem::Result<()>)> =
            std::iter::once(("validate", validate(&cfg)))
                .chain(load.map(|l| ("TOML", l(&cfg))))
                .collect();
        for (how, r) in checks {
            match r {
                Ok(()) => bad.push(format!("{}: accepted ({how})", c.field)),
                Err(e) => {
                    bad.extend(misnamed(&e, &c.field, &c.range).map(|m| format!("{m} ({how})")))
                }
            }
        }
    }
    assert!(bad.is_empty(), "{what}:\n{}", bad.join("\n"));
    assert!(cases.len() >= 3, "{what}: a table of {} cases", cases.len());
}

/// The material, interaction, time-step and contact cases of a config whose fields of that
/// kind sit at `$p` (`""` at the top level), reached by the macro `$m`.
macro_rules! model_cases {
    ($T:ty, $p:expr, $m:ident) => {{
        let p = |name: &str| -> String {
            if $p.is_empty() {
                name.to_string()
            } else {
                format!("{}.{name}", $p)
            }
        };
        vec![
            case::<$T>(&p("seed_material.density"), "(0, inf)", |c| {
                $m!(c).seed_material.density = 0.0
            }),
            case::<$T>(&p("seed_material.shear_modulus"), "(0, inf)", |c| {
                $m!(c).seed_material.shear_modulus = -6.0e6
            }),
            case::<$T>(&p("seed_material.poisson_ratio"), "(-1, 0.5]", |c| {
                $m!(c).seed_material.poisson_ratio = 0.6
            }),
            case::<$T>(&p("steel.density"), "(0, inf)", |c| {
                $m!(c).steel.density = f64::NAN
            }),
            case::<$T>(&p("steel.poisson_ratio"), "(-1, 0.5]", |c| {
                $m!(c).steel.poisson_ratio = -1.0
            }),
            case::<$T>(&p("seed_seed.restitution"), "(0, 1]", |c| {
                $m!(c).seed_seed.restitution = 0.0
            }),
            case::<$T>(&p("seed_seed.restitution"), "(0, 1]", |c| {
                $m!(c).seed_seed.restitution = 1.2
            }),
            case::<$T>(&p("seed_seed.static_friction"), "[0, inf)", |c| {
                $m!(c).seed_seed.static_friction = -0.1
            }),
            case::<$T>(&p("seed_seed.rolling_friction"), "[0, inf)", |c| {
                $m!(c).seed_seed.rolling_friction = -0.1
            }),
            case::<$T>(&p("seed_seed.cohesion"), "[0, inf)", |c| {
                $m!(c).seed_seed.cohesion = -1.0
            }),
            case::<$T>(&p("seed_steel.restitution"), "(0, 1]", |c| {
                $m!(c).seed_steel.restitution = -0.5
            }),
            case::<$T>(&p("seed_steel.static_friction"), "[0, inf)", |c| {
                $m!(c).seed_steel.static_friction = -1.0
            }),
            case::<$T>(&p("seed_steel.rolling_friction"), "[0, inf)", |c| {
                $m!(c).seed_steel.rolling_friction = f64::NEG_INFINITY
            }),
            case::<$T>(&p("seed_steel.cohesion"), "[0, inf)", |c| {
                $m!(c).seed_steel.cohesion = -2.0
            }),
            case::<$T>(&p("time_step.fraction"), "(0, 1]", |c| {
                $m!(c).time_step.fraction = 1.5
            }),
            case::<$T>(&p("time_step.fraction"), "(0, 1]", |c| {
                $m!(c).time_step.fraction = 0.0
            }),
            case::<$T>(&p("time_step.impact_speed"), "(0, inf)", |c| {
                $m!(c).time_step.impact_speed = 0.0
            }),
            case::<$T>(&p("time_step.fixed"), "(0, inf)", |c| {
                $m!(c).time_step.rule = TimeStepRule::Fixed;
                $m!(c).time_step.fixed = 0.0;
            }),
            case::<$T>(&p("contact.max_overlap_fraction"), "(0, 5]", |c| {
                $m!(c).contact.max_overlap_fraction = 6.0
            }),
            case::<$T>(&p("contact.rolling.viscous_ratio"), "[0, 10]", |c| {
                $m!(c).contact.rolling.viscous_ratio = -0.1
            }),
            case::<$T>(&p("contact.sleep.speed"), "[0, 0.1]", |c| {
                $m!(c).contact.sleep.speed = 0.5
            }),
            case::<$T>(&p("contact.sleep.calm_time"), "(0, 1]", |c| {
                $m!(c).contact.sleep.speed = 0.01;
                $m!(c).contact.sleep.calm_time = 0.0;
            }),
        ]
    }};
}

/// The cases of a repose experiment whose fields sit at `$p`, reached by the macro `$r`.
macro_rules! repose_cases {
    ($T:ty, $p:expr, $r:ident) => {{
        let p = |name: &str| -> String {
            if $p.is_empty() {
                name.to_string()
            } else {
                format!("{}.{name}", $p)
            }
        };
        vec![
            case::<$T>(&p("seeds"), "[1, 1000000]", |c| $r!(c).seeds = 0),
            case::<$T>(&p("seeds"), "[1, 1000000]", |c| $r!(c).seeds = 2_000_000),
            case::<$T>(&p("cylinder.inner_diameter"), "(0, inf)", |c| {
                $r!(c).cylinder.inner_diameter = -0.08
            }),
            case::<$T>(&p("cylinder.height"), "(0, inf)", |c| {
                $r!(c).cylinder.height = 0.0
            }),
            case::<$T>(&p("cylinder.lift_speed"), "(0, inf)", |c| {
                $r!(c).cylinder.lift_speed = f64::NAN
            }),
            case::<$T>(&p("cylinder.lift_height"), "(0, inf)", |c| {
                $r!(c).cylinder.lift_height = f64::INFINITY
            }),
            case::<$T>(&p("plate_half_size"), "(0, inf)", |c| {
                $r!(c).plate_half_size = 0.0
            }),
            case::<$T>(&p("factory_rate"), "(0, inf)", |c| {
                $r!(c).factory_rate = -10.0
            }),
            case::<$T>(&p("factory_region.radius"), "(0, inf)", |c| {
                $r!(c).factory_region = Region::Cylinder {
                    base: [0.0; 3],
                    radius: 0.0,
                    height: 0.1,
                }
            }),
            case::<$T>(&p("factory_region.height"), "(0, inf)", |c| {
                $r!(c).factory_region = Region::Cylinder {
                    base: [0.0; 3],
                    radius: 0.01,
                    height: -0.1,
                }
            }),
            case::<$T>(&p("factory_region.base"), "must be finite", |c| {
                $r!(c).factory_region = Region::Cylinder {
                    base: [0.0, f64::NAN, 0.0],
                    radius: 0.01,
                    height: 0.1,
                }
            }),
            case::<$T>(&p("factory_region"), "max must exceed min", |c| {
                $r!(c).factory_region = Region::Box {
                    min: [0.0; 3],
                    max: [0.1, -0.1, 0.1],
                }
            }),
            case::<$T>(&p("factory_velocity[2]"), "(-inf, inf)", |c| {
                $r!(c).factory_velocity[2] = f64::NAN
            }),
            case::<$T>(&p("skin_fraction"), "(0, 2]", |c| {
                $r!(c).skin_fraction = 0.0
            }),
            case::<$T>(&p("skin_fraction"), "(0, 2]", |c| {
                $r!(c).skin_fraction = 3.0
            }),
            case::<$T>(&p("settle.kinetic_energy_per_seed"), "(0, inf)", |c| {
                $r!(c).settle.kinetic_energy_per_seed = 0.0
            }),
            case::<$T>(&p("settle.fill_cap"), "(0, inf)", |c| {
                $r!(c).settle.fill_cap = 0.0
            }),
            case::<$T>(&p("settle.final_cap"), "(0, inf)", |c| {
                $r!(c).settle.final_cap = -1.0
            }),
            case::<$T>(&p("settle.check_interval"), "(0, inf)", |c| {
                $r!(c).settle.check_interval = 0.0
            }),
            case::<$T>(&p("vtk_interval"), "[0, inf)", |c| {
                $r!(c).vtk_interval = -0.1
            }),
            case::<$T>(&p("measure.azimuths"), "[1, 360]", |c| {
                $r!(c).measure.azimuths = 0
            }),
            case::<$T>(&p("measure.pixel_size_m"), "[0.000001, 0.01]", |c| {
                $r!(c).measure.pixel_size_m = 1.0
            }),
            case::<$T>(&p("measure.plate_z_m"), "[-1000, 1000]", |c| {
                $r!(c).measure.plate_z_m = 2000.0
            }),
            case::<$T>(&p("measure.plate_gap_m"), "[0, 0.1]", |c| {
                $r!(c).measure.plate_gap_m = 0.5
            }),
            case::<$T>(&p("measure.band_low"), "[0, 1)", |c| {
                $r!(c).measure.band_low = 1.0
            }),
            case::<$T>(&p("measure.band_high"), "(0.15, 1]", |c| {
                $r!(c).measure.band_high = 0.1
            }),
            case::<$T>(&p("measure.min_fit_points"), "[2, 1000000]", |c| {
                $r!(c).measure.min_fit_points = 1
            }),
            case::<$T>(&p("measure.frame_half_width_m"), "(0, inf)", |c| {
                $r!(c).measure.frame_half_width_m = 0.0
            }),
            // 20000 pixels of 0.2 mm: a 4 m frame
            case::<$T>(&p("measure.frame_half_width_m"), "(0, 2]", |c| {
                $r!(c).measure.frame_half_width_m = 3.0
            }),
            case::<$T>(&p("measure.frame_height_m"), "(0, 4]", |c| {
                $r!(c).measure.frame_height_m = 5.0
            }),
            case::<$T>(&p("measure.axis_xy_m[0]"), "[-1000, 1000]", |c| {
                $r!(c).measure.axis_xy_m = Some([5000.0, 0.0])
            }),
            case::<$T>(&p("measure.axis_xy_m[1]"), "[-1000, 1000]", |c| {
                $r!(c).measure.axis_xy_m = Some([0.0, f64::NAN])
            }),
            case::<$T>(&p("measure.surface_cell_m"), "[0.00001, 0.1]", |c| {
                $r!(c).measure.surface_cell_m = 1.0
            }),
            case::<$T>(&p("measure.surface_sectors"), "[1, 360]", |c| {
                $r!(c).measure.surface_sectors = 0
            }),
        ]
    }};
}

/// The config itself.
macro_rules! itself {
    ($c:expr) => {
        $c
    };
}

#[test]
fn repose_config_names_every_bad_field() {
    let mut cases = repose_cases!(ReposeConfig, "", itself);
    cases.extend(model_cases!(ReposeConfig, "", itself));
    let load = |c: &ReposeConfig| {
        let text = toml::to_string(c).expect("serialise");
        ReposeConfig::from_toml(&text).map(drop)
    };
    check(
        "ReposeConfig",
        ReposeConfig::quick(30),
        cases,
        ReposeConfig::validate,
        Some(&load),
    );
}

/// A diagnose config's lab model.
macro_rules! diagnose_model {
    ($c:expr) => {
        $c.lab.model
    };
}
/// A diagnose config's lab repose experiment.
macro_rules! diagnose_repose {
    ($c:expr) => {
        $c.lab.repose.base
    };
}

/// The lab's own experiments (inclined plane, drop, drum, the model's size classes) under
/// `path`.
fn lab_cases(
    path: &str,
    get: fn(&mut DiagnoseConfig) -> &mut LabConfig,
) -> Vec<Case<DiagnoseConfig>> {
    let p = |name: &str| -> String {
        if path.is_empty() {
            name.to_string()
        } else {
            format!("{path}.{name}")
        }
    };
    let mut cases: Vec<Case<DiagnoseConfig>> = vec![];
    let mut add = |field: &str, range: &str, f: fn(&mut LabConfig)| {
        cases.push(case(&p(field), range, move |c| f(get(c))));
    };
    add("model.size_sd", "[0, 0.5]", |l| l.model.size_sd = 0.6);
    add("model.size_classes", "[1, 50]", |l| {
        l.model.size_classes = 0
    });
    add("model.size_classes", "[1, 50]", |l| {
        l.model.size_classes = 51
    });
    add("model.apparatus_static_friction", "[0, 2]", |l| {
        l.model.apparatus_static_friction = Some(3.0)
    });
    add("model.seed.spheres", ">= 2", |l| {
        l.model.seed = SeedShape::Chain { spheres: 1 }
    });
    add("inclined_sliding.bonded_seeds", "[1, 20]", |l| {
        l.inclined_sliding.bonded_seeds = 0
    });
    add("inclined_sliding.bonded_seeds", "[1, 20]", |l| {
        l.inclined_sliding.bonded_seeds = 21
    });
    add("inclined_sliding.tilt_rate_deg_s", "(0, inf)", |l| {
        l.inclined_sliding.tilt_rate_deg_s = 0.0
    });
    add("inclined_sliding.max_angle_deg", "(0, 89]", |l| {
        l.inclined_sliding.max_angle_deg = 95.0
    });
    add("inclined_sliding.start_angle_deg", "[0, ", |l| {
        l.inclined_sliding.start_angle_deg = -1.0
    });
    add("inclined_sliding.settle_time", "(0, inf)", |l| {
        l.inclined_sliding.settle_time = 0.0
    });
    add("inclined_sliding.threshold", "(0, inf)", |l| {
        l.inclined_sliding.threshold = -1.0
    });
    add("inclined_rolling.bonded_seeds", "[1, 20]", |l| {
        l.inclined_rolling.bonded_seeds = 0
    });
    add("inclined_rolling.tilt_rate_deg_s", "(0, inf)", |l| {
        l.inclined_rolling.tilt_rate_deg_s = -1.0
    });
    add("inclined_rolling.max_angle_deg", "(0, 89]", |l| {
        l.inclined_rolling.max_angle_deg = 0.0
    });
    add("inclined_rolling.start_angle_deg", "[0, ", |l| {
        l.inclined_rolling.start_angle_deg = 89.5
    });
    add("inclined_rolling.settle_time", "(0, inf)", |l| {
        l.inclined_rolling.settle_time = f64::NAN
    });
    add("inclined_rolling.threshold", "(0, inf)", |l| {
        l.inclined_rolling.threshold = 0.0
    });
    add("drop.drop_height_m", "(0, inf)", |l| {
        l.drop.drop_height_m = 0.0
    });
    add("drop.drop_tilt_deg", "[0, 90]", |l| {
        l.drop.drop_tilt_deg = 100.0
    });
    add("drop.time_cap", "(0, inf)", |l| l.drop.time_cap = -1.0);
    add("drum.radius_m", "(0, inf)", |l| l.drum.radius_m = 0.0);
    add("drum.length_m", "(0, inf)", |l| l.drum.length_m = 0.0);
    add("drum.seeds", ">= 3", |l| l.drum.seeds = 2);
    add("drum.rotation_speed_rad_s", "(0, inf)", |l| {
        l.drum.rotation_speed_rad_s = 0.0
    });
    add("drum.fill_time", "(0, inf)", |l| l.drum.fill_time = 0.0);
    add("drum.spin_up_time", "(0, inf)", |l| {
        l.drum.spin_up_time = 0.0
    });
    add("drum.measure_time", "(0, inf)", |l| {
        l.drum.measure_time = 0.0
    });
    add("drum.sample_interval", "(0, inf)", |l| {
        l.drum.sample_interval = 0.0
    });
    cases
}

/// A lab config alone, as `LabConfig::from_toml` reads it: the fields at the top level.
#[test]
fn lab_config_names_every_bad_field() {
    // the cases change the lab inside a diagnose config; here the lab is the whole config
    let mut cases = lab_cases("", |d| &mut d.lab);
    cases.extend(model_cases!(DiagnoseConfig, "model", diagnose_model));
    cases.extend(repose_cases!(
        DiagnoseConfig,
        "repose.base",
        diagnose_repose
    ));
    let validate = |d: &DiagnoseConfig| d.lab.validate();
    let load = |d: &DiagnoseConfig| {
        let text = toml::to_string(&d.lab).expect("serialise");
        LabConfig::from_toml(&text).map(drop)
    };
    check(
        "LabConfig",
        DiagnoseConfig::default(),
        cases,
        validate,
        Some(&load),
    );
}

/// A diagnose (and synth) config: the lab under `lab`, and the calibrated parameters.
#[test]
fn diagnose_config_names_every_bad_field() {
    let mut cases = lab_cases("lab", |d| &mut d.lab);
    cases.extend(model_cases!(DiagnoseConfig, "lab.model", diagnose_model));
    cases.extend(repose_cases!(
        DiagnoseConfig,
        "lab.repose.base",
        diagnose_repose
    ));
    cases.extend([
        case(
            "parameters[1].step",
            "(0, inf)",
            |c: &mut DiagnoseConfig| c.parameters[1].step = 0.0,
        ),
        case(
            "parameters[0].prior_sd",
            "(0, inf)",
            |c: &mut DiagnoseConfig| c.parameters[0].prior_sd = -0.1,
        ),
        case(
            "parameters[0].range",
            "[low, high]",
            |c: &mut DiagnoseConfig| c.parameters[0].range = (1.0, 0.1),
        ),
        case(
            "parameters[1].name",
            "unknown base parameter",
            |c: &mut DiagnoseConfig| c.parameters[1].name = "seed_seed.stickiness".into(),
        ),
        case("bic_margin", "[0, inf)", |c: &mut DiagnoseConfig| {
            c.bic_margin = -1.0
        }),
        case("sticky", "unknown effect", |c: &mut DiagnoseConfig| {
            c.effects.push("sticky".into())
        }),
    ]);
    let load = |d: &DiagnoseConfig| {
        let text = toml::to_string(d).expect("serialise");
        DiagnoseConfig::from_toml(&text).map(drop)
    };
    check(
        "DiagnoseConfig",
        DiagnoseConfig::default(),
        cases,
        DiagnoseConfig::validate,
        Some(&load),
    );
}

#[test]
fn seeder_config_names_every_bad_field() {
    type S = SeederConfig;
    let mut cases = model_cases!(S, "", itself);
    // r = 60 mm: the bounds that depend on the wheel's radius
    cases.extend([
        case("rpm", "(0, inf)", |c: &mut S| c.rpm = 0.0),
        case("forward_speed", "(0, inf)", |c: &mut S| {
            c.forward_speed = -1.0
        }),
        case("wheel.outer_diameter", "(0, inf)", |c: &mut S| {
            c.wheel.outer_diameter = 0.0
        }),
        case("wheel.width", "(0, 0.012)", |c: &mut S| {
            c.wheel.width = 0.02
        }),
        case("wheel.cells", "[1, 64]", |c: &mut S| c.wheel.cells = 0),
        case("wheel.cells", "[1, 64]", |c: &mut S| c.wheel.cells = 65),
        case("wheel.cell_depth", "(0, 0.048", |c: &mut S| {
            c.wheel.cell_depth = 0.05
        }),
        case("wheel.cell_floor", "(0, inf)", |c: &mut S| {
            c.wheel.cell_floor = 0.0
        }),
        case("wheel.leading_draft", "(0, inf)", |c: &mut S| {
            c.wheel.leading_draft = 0.0
        }),
        case(
            "cell_floor",
            "exceeds 0.9 of the cell pitch",
            |c: &mut S| c.wheel.cell_floor = 0.05,
        ),
        case("housing.slot_width", "(0, inf)", |c: &mut S| {
            c.housing.slot_width = 0.0
        }),
        case("housing.box_back_x", "[-0.6", |c: &mut S| {
            c.housing.box_back_x = -0.05
        }),
        case("housing.box_top", "(0.03, 0.6", |c: &mut S| {
            c.housing.box_top = 0.01
        }),
        case("housing.floor_back_z", "[-0.06, 0.09)", |c: &mut S| {
            c.housing.floor_back_z = 0.1
        }),
        case("housing.seal_angle_deg", "[180, 260]", |c: &mut S| {
            c.housing.seal_angle_deg = 100.0
        }),
        case("housing.seal_gap", "(0, 0.03]", |c: &mut S| {
            c.housing.seal_gap = 0.0
        }),
        case("housing.outlet_height", "[0.005, 0.0", |c: &mut S| {
            c.housing.outlet_height = 0.001
        }),
        case("tube.diameter", "(0, inf)", |c: &mut S| {
            c.tube.diameter = 0.0
        }),
        case("tube.length", "(0, inf)", |c: &mut S| c.tube.length = 0.0),
        case("tube.funnel_diameter", "[0.044, inf)", |c: &mut S| {
            c.tube.funnel_diameter = 0.03
        }),
        case("tube.funnel_height", "(0, inf)", |c: &mut S| {
            c.tube.funnel_height = 0.0
        }),
        case("tube.top_gap", "(0, inf)", |c: &mut S| c.tube.top_gap = 0.0),
        case("clump_spheres", "[2, 50]", |c: &mut S| c.clump_spheres = 1),
        case("skin_fraction", "(0, 2]", |c: &mut S| c.skin_fraction = 0.0),
        case("feed_ratio", "(0, 20]", |c: &mut S| c.feed_ratio = 0.0),
        case("duration", "(0, inf)", |c: &mut S| c.duration = 0.0),
        case("warmup", "[0, 6)", |c: &mut S| c.warmup = 7.0),
        case("vtk_interval", "[0, inf)", |c: &mut S| {
            c.vtk_interval = -1.0
        }),
    ]);
    let load = |c: &S| {
        let text = toml::to_string(c).expect("serialise");
        SeederConfig::from_toml(&text).map(drop)
    };
    check(
        "SeederConfig",
        S::default(),
        cases,
        S::validate,
        Some(&load),
    );
}

/// The impact command's settings are named by their flags.
#[test]
fn impact_config_names_every_bad_flag() {
    type I = ImpactConfig;
    let cases = vec![
        case("radius", "(0, inf)", |c: &mut I| c.radius = 0.0),
        case("density", "(0, inf)", |c: &mut I| c.density = -1.0),
        case("youngs", "(0, inf)", |c: &mut I| c.youngs = 0.0),
        case("wall-youngs", "(0, inf)", |c: &mut I| {
            c.wall_youngs = f64::NAN
        }),
        case("poisson", "(-1, 0.5]", |c: &mut I| c.poisson = 0.6),
        case("wall-poisson", "(-1, 0.5]", |c: &mut I| {
            c.wall_poisson = -2.0
        }),
        case("speed", "(0, inf)", |c: &mut I| c.speed = 0.0),
        case("restitution", "(0, 1]", |c: &mut I| c.restitution = 1.5),
        case("friction", "[0, inf)", |c: &mut I| c.friction = -0.1),
        case("angle-deg", "[0, 90)", |c: &mut I| c.angle_deg = 90.0),
        case("steps-per-contact", "[20, 1000000]", |c: &mut I| {
            c.steps_per_contact = 10.0
        }),
    ];
    check("ImpactConfig", I::default(), cases, I::validate, None);
}

/// The smaller configs: a peanut shape, a sphere filling, a factory, a motion, a sensor, an
/// embedded simulation.
#[test]
fn smaller_configs_name_every_bad_field() {
    let shape = PeanutParams::peanut(0.017, 0.008, 0.007);
    check(
        "PeanutParams",
        shape,
        vec![
            case("length", "(0, inf)", |c: &mut PeanutParams| c.length = 0.0),
            case("width", "(0, inf)", |c: &mut PeanutParams| c.width = -1.0),
            case("thickness", "(0, inf)", |c: &mut PeanutParams| {
                c.thickness = f64::NAN
            }),
            case("end_exponent", "[1.5, 8]", |c: &mut PeanutParams| {
                c.end_exponent = 1.0
            }),
            case("asymmetry", "[0, 0.5)", |c: &mut PeanutParams| {
                c.asymmetry = 0.5
            }),
            case("flank_exponent", "[1.5, 8]", |c: &mut PeanutParams| {
                c.flank_exponent = 9.0
            }),
        ],
        PeanutParams::validate,
        None,
    );
    check(
        "FillOptions",
        FillOptions::new(100),
        vec![
            case("spheres", "[1, 200000]", |c: &mut FillOptions| {
                c.spheres = 0
            }),
            case("spheres", "[1, 200000]", |c: &mut FillOptions| {
                c.spheres = 300_000
            }),
            case("spacing_ratio", "[0.5, 1.5]", |c: &mut FillOptions| {
                c.spacing_ratio = 0.4
            }),
        ],
        FillOptions::validate,
        None,
    );
    let factory = ReposeConfig::quick(10).factory_config();
    type F = clumpdem::world::factory::FactoryConfig;
    check(
        "FactoryConfig",
        factory,
        vec![
            case("factory.rate", "(0, inf)", |c: &mut F| c.rate = 0.0),
            case("factory.start", "[0, inf)", |c: &mut F| c.start = -1.0),
            case("factory.region.radius", "(0, inf)", |c: &mut F| {
                c.region = Region::Cylinder {
                    base: [0.0; 3],
                    radius: -1.0,
                    height: 1.0,
                }
            }),
            case("factory.region", "max must exceed min", |c: &mut F| {
                c.region = Region::Box {
                    min: [0.0; 3],
                    max: [1.0, 1.0, f64::INFINITY],
                }
            }),
        ],
        |c: &F| c.validate("factory"),
        None,
    );
    let motion = Motion::translate([0.0, 0.0, 0.1], 0.5, 1.5).with_spin_rpm(40.0, 0.0, 2.0);
    check(
        "Motion",
        motion,
        vec![
            case("m.translations[0].start", "[0, inf)", |c: &mut Motion| {
                c.translations[0].start = -0.1
            }),
            case(
                "m.translations[0]",
                "end must exceed start",
                |c: &mut Motion| c.translations[0].end = 0.5,
            ),
            case(
                "m.translations[0].velocity",
                "must be finite",
                |c: &mut Motion| c.translations[0].velocity[1] = f64::NAN,
            ),
            case("m.spins[0].start", "[0, inf)", |c: &mut Motion| {
                c.spins[0].start = -1.0
            }),
            case("m.spins[0]", "end must exceed start", |c: &mut Motion| {
                c.spins[0].end = -1.0
            }),
            case("m.spins[0]", "rate finite", |c: &mut Motion| {
                c.spins[0].rate = f64::INFINITY
            }),
            case("m.axis", "must be non-zero", |c: &mut Motion| {
                c.axis = [0.0; 3]
            }),
            case(
                "m: axis and axis_point",
                "must be finite",
                |c: &mut Motion| c.axis_point = [f64::NAN, 0.0, 0.0],
            ),
        ],
        |c: &Motion| c.validate("m"),
        None,
    );
    let plane = SensorShape::Plane {
        point: [0.0; 3],
        normal: [0.0, 0.0, 1.0],
        radius: Some(0.01),
    };
    check(
        "SensorShape",
        plane,
        vec![
            case("s.radius", "(0, inf)", |c: &mut SensorShape| {
                if let SensorShape::Plane { radius, .. } = c {
                    *radius = Some(0.0)
                }
            }),
            case(
                "s",
                "normal a non-zero finite vector",
                |c: &mut SensorShape| {
                    if let SensorShape::Plane { normal, .. } = c {
                        *normal = [0.0; 3]
                    }
                },
            ),
            case("s", "max must exceed min", |c: &mut SensorShape| {
                *c = SensorShape::Box {
                    min: [0.0; 3],
                    max: [0.0, 1.0, 1.0],
                }
            }),
        ],
        |c: &SensorShape| c.validate("s"),
        None,
    );
    type C = SimulationConfig;
    check(
        "SimulationConfig",
        C::default(),
        vec![
            case("domain", "max must exceed min", |c: &mut C| {
                c.domain = Domain::new([0.0; 3], [1.0, 0.0, 1.0])
            }),
            case("time_step", "(0, inf)", |c: &mut C| c.time_step = 0.0),
            case("skin", "(0, inf)", |c: &mut C| c.skin = -1e-3),
            case("gravity", "must be finite", |c: &mut C| {
                c.gravity[2] = f64::NAN
            }),
            case("contact.max_overlap_fraction", "(0, 5]", |c: &mut C| {
                c.contact.max_overlap_fraction = 0.0
            }),
        ],
        C::validate,
        None,
    );
}

/// A lab seed of one chain sphere is an error of the config; a clump file that is missing is
/// named when it is loaded.
#[test]
fn clump_sources_are_checked() {
    let mut lab = LabConfig::cheap();
    lab.model.seed = SeedShape::Chain { spheres: 1 };
    let e = lab.validate().unwrap_err().to_string();
    assert!(
        e.contains("model.seed.spheres") && e.contains(">= 2"),
        "{e}"
    );
    // a repose config reads any clump source; its files are checked when loaded
    let mut r = ReposeConfig::quick(10);
    r.clump = ClumpSource::File {
        path: "no/such/clump.csv".into(),
    };
    let e = clumpdem::experiments::repose::load_clump(&r)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no/such/clump.csv"), "{e}");
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("clumpdem-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Binary STL bytes of `tris` with the 80-byte header `header` (padded with zeros).
fn binary_stl(header: &[u8], tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out[..header.len()].copy_from_slice(header);
    out.extend((tris.len() as u32).to_le_bytes());
    for t in tris {
        out.extend([0u8; 12]); // the normal, unused by the readers
        for v in t {
            for x in v {
                out.extend(x.to_le_bytes());
            }
        }
        out.extend([0u8; 2]);
    }
    out
}

/// A closed tetrahedron, in millimetres.
fn tetrahedron() -> Vec<[[f32; 3]; 3]> {
    let p = [
        [0.0, 0.0, 0.0],
        [10.0, 0.0, 0.0],
        [0.0, 10.0, 0.0],
        [0.0, 0.0, 10.0],
    ];
    vec![
        [p[0], p[2], p[1]],
        [p[0], p[1], p[3]],
        [p[0], p[3], p[2]],
        [p[1], p[2], p[3]],
    ]
}

/// Both readers (the clump shapes' and the machine parts') on one file: their messages.
fn both(name: &str, bytes: &[u8]) -> [String; 2] {
    let p = tmp(name);
    std::fs::write(&p, bytes).unwrap();
    let shape = read_stl(&p, 1e-3).map(|s| s.triangles.len());
    let part = read_stl_triangles(p.to_str().unwrap()).map(|t| t.len());
    let msg = |r: clumpdem::Result<usize>, who: &str| match r {
        Ok(n) => panic!("{who} read {n} triangles from {name}"),
        Err(e) => e.to_string(),
    };
    [msg(shape, "read_stl"), msg(part, "read_stl_triangles")]
}

/// A truncated binary file: both readers say so, with the counts.
#[test]
fn truncated_binary_stl_is_refused_with_its_sizes() {
    let whole = binary_stl(b"tetra", &tetrahedron());
    assert_eq!(whole.len(), 84 + 4 * 50);
    for cut in [84 + 3 * 50 + 20, 84 + 10, 100] {
        for e in both(&format!("cut{cut}.stl"), &whole[..cut]) {
            assert!(
                e.contains("a binary STL of 4 triangles")
                    && e.contains("has 284 bytes")
                    && e.contains(&format!("this file {cut}"))
                    && e.contains("truncated"),
                "{e}"
            );
            assert!(e.contains(&format!("cut{cut}.stl")), "{e}");
        }
    }
    // shorter than a header: neither text nor binary
    for e in both("tiny.stl", &whole[..40]) {
        assert!(e.contains("40 bytes, neither"), "{e}");
    }
}

/// A non-finite vertex (binary NaN, text `inf`) names the triangle.
#[test]
fn non_finite_stl_vertices_are_refused() {
    let mut tris = tetrahedron();
    tris[2][1][0] = f32::NAN;
    for e in both("nan.stl", &binary_stl(b"nan", &tris)) {
        assert!(e.contains("triangle 2 has a non-finite coordinate"), "{e}");
    }
    let text = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
                vertex 0 inf 0\nendloop\nendfacet\nendsolid t\n";
    for e in both("inf.stl", text.as_bytes()) {
        assert!(e.contains("triangle 0 has a non-finite coordinate"), "{e}");
    }
}

/// A binary file whose header starts with `solid` (as some exporters write it) loads as
/// binary, the same as with a neutral header; truncated, it is named as not text.
#[test]
fn binary_stl_with_a_solid_header_loads_as_binary() {
    let tris = tetrahedron();
    let neutral = binary_stl(b"exported", &tris);
    let solid = binary_stl(
        b"solid tetra exported by a CAD tool with facet normals",
        &tris,
    );
    let (pn, ps) = (tmp("neutral.stl"), tmp("solid.stl"));
    std::fs::write(&pn, &neutral).unwrap();
    std::fs::write(&ps, &solid).unwrap();
    let a = read_stl_triangles(pn.to_str().unwrap()).unwrap();
    let b = read_stl_triangles(ps.to_str().unwrap()).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.len(), 4);
    assert_eq!(a[3][2], Vec3::new(0.0, 0.0, 10.0));
    let s = read_stl(&ps, 1e-3).unwrap();
    assert_eq!((s.vertices.len(), s.triangles.len()), (4, 4));
    assert!(s.vertices.iter().any(|v| *v == Vec3::new(0.01, 0.0, 0.0)));
    for e in both("solid-cut.stl", &solid[..200]) {
        assert!(
            e.contains("starts with `solid` but is not text") && e.contains("truncated"),
            "{e}"
        );
    }
}
