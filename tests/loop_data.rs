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
        (GOOD.replace("24.57", "abc"), "line 2, column \"value\""),
        (
            GOOD.replace("angle_of_repose", "angle"),
            "column \"observable\"",
        ),
        (
            GOOD.replace(",deg,0.5", ",rad,0.5"),
            "line 2, column \"unit\"",
        ),
        (
            GOOD.replace("inclined_sliding,", "drop,"),
            "line 3, column \"experiment\"",
        ),
        (
            GOOD.replace(",1,sliding", ",x,sliding"),
            "line 3, column \"replicate\"",
        ),
        (GOOD.replace("value,", "val,"), "no column \"value\""),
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

/// The `method` column: each observable by its named method (empty: the config's default,
/// else the observable's own default); unknown names are errors naming file, row, column and
/// the allowed names.
#[test]
fn the_method_column_picks_how_the_model_measures() {
    use std::collections::BTreeMap;
    let text = "experiment,replicate,observable,value,unit,method
repose,1,angle_of_repose,30.1,deg,cone_fit
repose,1,angle_of_repose,29.5,deg,
repose,1,pile_base_radius,0.04,m,r95_centres
repose,1,pile_height,0.02,m,
";
    let d = MeasuredData::parse(text, "methods.csv").unwrap();
    let keys: Vec<String> = d.rows.iter().map(|r| r.prediction_key()).collect();
    assert_eq!(
        keys,
        [
            "angle_of_repose@cone_fit",
            "angle_of_repose",
            "pile_base_radius@r95_centres",
            "pile_height"
        ]
    );
    assert_eq!(
        MeasuredData::parse(&d.to_csv(), "again.csv").unwrap().rows,
        d.rows
    );
    let defaults = BTreeMap::from([("angle_of_repose".to_string(), "frontal_photo".to_string())]);
    let with = d.with_methods(&defaults).unwrap();
    assert_eq!(with.rows[0].prediction_key(), "angle_of_repose@cone_fit");
    assert_eq!(
        with.rows[1].prediction_key(),
        "angle_of_repose@frontal_photo"
    );
    let bad = text.replace("cone_fit", "laser");
    let e = MeasuredData::parse(&bad, "methods.csv")
        .unwrap_err()
        .to_string();
    for want in [
        "methods.csv",
        "line 2, column \"method\"",
        "`laser`",
        "silhouette_fit, frontal_photo, cone_fit",
    ] {
        assert!(e.contains(want), "{e} (wanted {want})");
    }
    let e = text.replace("0.02,m,", "0.02,m,cone_fit");
    let e = MeasuredData::parse(&e, "methods.csv")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 5, column \"method\"") && e.contains("one method"),
        "{e}"
    );
    let e = d
        .with_methods(&BTreeMap::from([(
            "pile_base_radius".to_string(),
            "x".to_string(),
        )]))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("methods.pile_base_radius") && e.contains("r95_centres"),
        "{e}"
    );
}
