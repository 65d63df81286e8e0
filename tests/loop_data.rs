//! The measured-data format: reading, errors that name row and column, round trip, the
//! shipped paper data.

use clumpdem::study::closed_loop::MeasuredData;

const GOOD: &str =
    "experiment,cylinder_diameter_m,surface,replicate,observable,value,unit,uncertainty
repose,0.08,,1,angle_of_repose,24.57,deg,0.5
inclined_sliding,,steel,1,sliding_angle,27.9,deg,
";

/// A good file reads; empty condition cells are left to the config.
#[test]
fn reads_long_format_and_leaves_missing_conditions_to_the_config() {
    let d = MeasuredData::parse(GOOD, "good.csv").unwrap();
    assert_eq!(d.rows.len(), 2);
    assert_eq!(d.condition_names, vec!["cylinder_diameter_m", "surface"]);
    assert_eq!(
        d.rows[0].conditions.get("cylinder_diameter_m").unwrap(),
        "0.08"
    );
    assert!(!d.rows[0].conditions.contains_key("surface"));
    assert_eq!(d.rows[0].uncertainty, Some(0.5));
    assert_eq!(d.rows[1].uncertainty, None);
    assert_eq!(d.runs().len(), 2);
}

/// Writing and reading again gives the same observations.
#[test]
fn round_trip() {
    let d = MeasuredData::parse(GOOD, "good.csv").unwrap();
    let again = MeasuredData::parse(&d.to_csv(), "again.csv").unwrap();
    assert_eq!(d.rows, again.rows);
}

/// Errors name the file, the row and the column.
#[test]
fn errors_name_row_and_column() {
    let cases = [
        (GOOD.replace("24.57", "abc"), "row 2, column `value`"),
        (
            GOOD.replace("angle_of_repose", "angle"),
            "column `observable`",
        ),
        (GOOD.replace(",deg,0.5", ",rad,0.5"), "row 2, column `unit`"),
        (
            GOOD.replace("inclined_sliding,", "drop,"),
            "row 3, column `experiment`",
        ),
        (
            GOOD.replace(",1,sliding", ",x,sliding"),
            "row 3, column `replicate`",
        ),
        (GOOD.replace("value,", "val,"), "missing column `value`"),
    ];
    for (text, want) in cases {
        let e = MeasuredData::parse(&text, "bad.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.csv") && e.contains(want),
            "{e} (wanted {want})"
        );
    }
}

/// The shipped paper data read cleanly.
#[test]
fn shipped_paper_data_read() {
    for f in [
        "peanut_table1.csv",
        "edem_table9_sphere_count.csv",
        "edem_table9_coarse.csv",
    ] {
        let p = format!("{}/assets/measured/{f}", env!("CARGO_MANIFEST_DIR"));
        let d = MeasuredData::read(&p).unwrap();
        assert!(!d.rows.is_empty(), "{f}");
    }
    let t9 = MeasuredData::read(format!(
        "{}/assets/measured/edem_table9_sphere_count.csv",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    assert_eq!(t9.runs().len(), 5);
}

/// Too few observations for the calibrated parameters are refused before any simulation, and
/// the shipped Table 9 diagnose preset (no base parameters) reads.
#[test]
fn too_few_observations_refused_up_front() {
    use clumpdem::study::closed_loop::{diagnose, DiagnoseConfig, Simulator};
    let p = format!(
        "{}/assets/measured/edem_table9_coarse.csv",
        env!("CARGO_MANIFEST_DIR")
    );
    let data = MeasuredData::read(&p).unwrap();
    let cfg = DiagnoseConfig::default();
    let sim = Simulator::new(cfg.lab.clone());
    let e = diagnose(&cfg, &sim, &data).err().unwrap().to_string();
    assert!(e.contains("need at least 4"), "{e}");
    assert_eq!(sim.simulations.load(std::sync::atomic::Ordering::SeqCst), 0);
    let preset = std::fs::read_to_string(format!(
        "{}/assets/presets/diagnose_table9.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let t9 = DiagnoseConfig::from_toml(&preset).unwrap();
    assert!(t9.parameters.is_empty() && t9.effects == ["rolling_lever_arm"]);
}
