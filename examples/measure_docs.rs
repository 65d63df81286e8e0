//! Produces the tables and the picture of docs/measure.md:
//!
//!     cargo run --release --example measure_docs
//!
//! It prints Markdown tables and writes docs/img/measure_cone30.png.

use std::time::Instant;

use clumpdem::measure::synthetic::ConeSpec;
use clumpdem::measure::{measure_pile, write_picture, MeasureConfig, PileSphere};

/// One table row: a named synthetic pile and its true mean angle for each method.
struct Case {
    name: &'static str,
    spec: ConeSpec,
}

fn cone(angle: f64, radius: f64) -> ConeSpec {
    ConeSpec {
        angle_deg: angle,
        base_radius_m: radius,
        ..Default::default()
    }
}

/// True mean angles (silhouette views, surface sectors) for the default settings.
fn truths(spec: &ConeSpec, cfg: &MeasureConfig) -> (f64, f64) {
    let n = cfg.azimuths;
    let sil = (0..n)
        .map(|k| spec.silhouette_angle_deg(std::f64::consts::PI * k as f64 / n as f64))
        .sum::<f64>()
        / n as f64;
    let n = cfg.surface_sectors;
    let sector = std::f64::consts::TAU / n as f64;
    let fit = |k: usize| {
        let (a, b) = (k as f64 * sector, (k + 1) as f64 * sector);
        spec.surface_fit_angle_deg(a, b, cfg.band_low, cfg.band_high)
    };
    let surf = (0..n).map(fit).sum::<f64>() / n as f64;
    (sil, surf)
}

fn main() {
    let cfg = MeasureConfig::default();
    let cases = [
        Case {
            name: "cone 20 deg, R 90 mm",
            spec: cone(20.0, 0.09),
        },
        Case {
            name: "cone 30 deg, R 75 mm",
            spec: cone(30.0, 0.075),
        },
        Case {
            name: "cone 40 deg, R 60 mm",
            spec: cone(40.0, 0.06),
        },
        Case {
            name: "cone 25 deg, R 110 mm",
            spec: cone(25.0, 0.11),
        },
        Case {
            name: "elliptic 30 deg along x, aspect 1.25",
            spec: ConeSpec {
                aspect: 1.25,
                ..cone(30.0, 0.07)
            },
        },
        Case {
            name: "30 deg, radii +-30 %, bumps 0.5 mm",
            spec: ConeSpec {
                radius_spread: 0.3,
                bump_m: 0.5e-3,
                seed: 7,
                ..cone(30.0, 0.075)
            },
        },
        Case {
            name: "30 deg, radii +-30 %, bumps 1.5 mm",
            spec: ConeSpec {
                radius_spread: 0.3,
                bump_m: 1.5e-3,
                seed: 7,
                ..cone(30.0, 0.075)
            },
        },
        Case {
            name: "20 deg, no overlap (loose RSA)",
            spec: ConeSpec {
                min_distance_factor: 1.0,
                ..cone(20.0, 0.09)
            },
        },
        Case {
            name: "30 deg, no overlap (loose RSA)",
            spec: ConeSpec {
                min_distance_factor: 1.0,
                ..cone(30.0, 0.075)
            },
        },
        Case {
            name: "40 deg, no overlap (loose RSA)",
            spec: ConeSpec {
                min_distance_factor: 1.0,
                ..cone(40.0, 0.06)
            },
        },
    ];
    println!("| pile | spheres | true (silhouette) | silhouette | sd | true (surface) | surface 3D | sd | height mm | base radius mm |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for c in &cases {
        let s = c.spec.spheres();
        let (ts, tv) = truths(&c.spec, &cfg);
        match measure_pile(&s, &cfg) {
            Ok(m) => println!(
                "| {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.1} |",
                c.name,
                s.len(),
                ts,
                m.angle_deg,
                m.angle_sd_deg,
                tv,
                m.surface.angle_deg,
                m.surface.angle_sd_deg,
                m.pile_height_m * 1e3,
                m.pile_base_radius_m * 1e3
            ),
            Err(e) => println!(
                "| {} | {} | {ts:.2} | error: {e} | | {tv:.2} | | | | |",
                c.name,
                s.len()
            ),
        }
    }
    let spec = cone(30.0, 0.075);
    let m = measure_pile(&spec.spheres(), &cfg).unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/img");
    std::fs::create_dir_all(&dir).unwrap();
    write_picture(&dir.join("measure_cone30.png"), &m).unwrap();
    let bumpy = ConeSpec {
        radius_spread: 0.3,
        bump_m: 1.5e-3,
        seed: 7,
        ..cone(30.0, 0.075)
    };
    let m = measure_pile(&bumpy.spheres(), &cfg).unwrap();
    write_picture(&dir.join("measure_bumpy30.png"), &m).unwrap();
    band_sensitivity();
    timing();
}

/// The mean angles of the three cones for other slope bands.
fn band_sensitivity() {
    println!(
        "\n| band | 20 deg: silhouette / 3D | 30 deg: silhouette / 3D | 40 deg: silhouette / 3D |"
    );
    println!("|---|---|---|---|");
    let piles: Vec<_> = [(20.0, 0.09), (30.0, 0.075), (40.0, 0.06)]
        .iter()
        .map(|&(a, r)| cone(a, r).spheres())
        .collect();
    for (lo, hi) in [
        (0.10, 0.90),
        (0.15, 0.85),
        (0.20, 0.80),
        (0.15, 0.70),
        (0.25, 0.75),
    ] {
        let cfg = MeasureConfig {
            band_low: lo,
            band_high: hi,
            ..Default::default()
        };
        let cells: Vec<String> = piles
            .iter()
            .map(|p| {
                let m = measure_pile(p, &cfg).unwrap();
                format!("{:.2} / {:.2}", m.angle_deg, m.surface.angle_deg)
            })
            .collect();
        println!(
            "| {:.0}-{:.0} % | {} |",
            lo * 100.0,
            hi * 100.0,
            cells.join(" | ")
        );
    }
}

/// Time the measurement of a pile of about half a million small spheres (each sphere of a
/// synthetic pile replaced by 64 spheres of a third of its radius, like the spheres of a clump).
fn timing() {
    let coarse = cone(25.0, 0.11).spheres();
    let mut fine: Vec<PileSphere> = Vec::with_capacity(coarse.len() * 64);
    for s in &coarse {
        for i in 0..64 {
            let f = |k: usize| ((i >> (2 * k)) & 3) as f64 / 3.0 - 0.5;
            let c = [0, 1, 2].map(|k| s.center[k] + 1.1 * s.radius * f(k));
            fine.push(PileSphere {
                center: c,
                radius: s.radius / 3.0,
            });
        }
    }
    let t = Instant::now();
    let m = measure_pile(&fine, &MeasureConfig::default()).unwrap();
    println!(
        "\ntiming: {} spheres, {} views: {:.2} s (angle {:.2} deg, surface {:.2} deg)",
        fine.len(),
        m.views.len(),
        t.elapsed().as_secs_f64(),
        m.angle_deg,
        m.surface.angle_deg
    );
}
