//! The picture of a measurement: written, sized, and showing the fitted lines and points.

use clumpdem::measure::picture::render_picture;
use clumpdem::measure::synthetic::ConeSpec;
use clumpdem::measure::{measure_pile, write_picture, MeasureConfig};

#[test]
fn picture_shows_points_lines_and_text() {
    let spec = ConeSpec {
        angle_deg: 30.0,
        ..Default::default()
    };
    let m = measure_pile(&spec.spheres(), &MeasureConfig::default()).unwrap();
    let img = render_picture(&m).unwrap();
    assert!(
        img.width() > 1000 && img.height() > 500,
        "{:?}",
        img.dimensions()
    );
    let count = |rgb: [u8; 3]| img.pixels().filter(|p| p.0 == rgb).count();
    assert!(count([220, 30, 30]) > 500, "left flank points");
    assert!(count([30, 70, 230]) > 500, "right flank points");
    assert!(count([0, 160, 0]) > 300, "fitted lines");
    assert!(count([0, 0, 0]) > 2000, "text and plate");
    let dir = std::env::temp_dir().join(format!("clumpdem-measure-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("pile.png");
    write_picture(&path, &m).unwrap();
    let back = image::open(&path).unwrap().to_rgb8();
    assert_eq!(back, img);
    std::fs::remove_dir_all(&dir).unwrap();
    let err = write_picture(std::path::Path::new("/nonexistent-dir/x.png"), &m).unwrap_err();
    assert!(err.to_string().contains("/nonexistent-dir/x.png"), "{err}");
}
