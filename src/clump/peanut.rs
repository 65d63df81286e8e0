//! The paper's peanut kernel (Table 1) and its five clump models (Fig. 5).

use super::build::{build_clump, BuildOptions, BuiltClump, ClumpReport, MassSpec};
use super::fill::FillOptions;
use super::ClumpModel;
use crate::error::Result;
use crate::shape::{MeshShape, ProfileBody};

/// Three-axis dimensions L x B x W (mm), Table 1.
pub const PAPER_DIMS_MM: [f64; 3] = [17.16, 8.09, 7.41];
/// Measured mass of one kernel (kg), Table 1.
pub const PAPER_MASS_KG: f64 = 1.39e-3;
/// Density (kg/m^3), Table 1 (printed as "kg/cm3").
pub const PAPER_DENSITY: f64 = 1390.0;
/// The five sphere counts of Fig. 5 and Table 9.
pub const PAPER_COUNTS: [usize; 5] = [368, 607, 1176, 2823, 9772];

/// The peanut kernel shape with the paper's bounding box (see [`ProfileBody::peanut`]).
pub fn peanut_shape() -> Result<MeshShape> {
    let [l, b, w] = PAPER_DIMS_MM.map(|x| x * 1e-3);
    ProfileBody::peanut(l, b, w).to_shape()
}

/// Build options of the shipped models: mass = Table 1 density x union volume (what EDEM
/// does with a material density); the measured mass is recorded and triggers the warning.
pub fn peanut_options(n: usize) -> BuildOptions {
    BuildOptions {
        name: format!("peanut-{n}"),
        fill: FillOptions::new(n),
        mass: MassSpec {
            density: Some(PAPER_DENSITY),
            measured_mass: Some(PAPER_MASS_KG),
            scale_to_measured: false,
        },
    }
}

/// Build the peanut clump with `n` spheres from scratch (deterministic).
pub fn build_peanut(n: usize) -> Result<BuiltClump> {
    build_clump(&peanut_shape()?, &peanut_options(n))
}

/// Header lines recording how a model was made.
pub fn report_meta(r: &ClumpReport) -> Vec<(String, String)> {
    let f = |k: &str, v: String| (k.to_string(), v);
    let mut m = vec![
        f("shape", r.shape.clone()),
        f("method", r.method.clone()),
        f("mass_basis", r.mass_basis.clone()),
        f("density_kg_m3", format!("{}", r.density_kg_m3)),
        f("volume_m3", format!("{:e}", r.volume_m3)),
        f("shape_volume_m3", format!("{:e}", r.shape_volume_m3)),
        f("volume_error_pct", format!("{:.3}", r.volume_error_pct)),
        f(
            "max_surface_deviation_mm",
            format!("{:.4}", r.max_surface_deviation_mm),
        ),
        f(
            "mean_surface_deviation_mm",
            format!("{:.4}", r.mean_surface_deviation_mm),
        ),
    ];
    m.extend(r.warnings.iter().map(|w| f("warning", w.clone())));
    m
}

/// The shipped model file text for one of the five counts.
pub fn shipped_peanut_csv(n: usize) -> Option<&'static str> {
    Some(match n {
        368 => include_str!("../../assets/clumps/peanut-368.csv"),
        607 => include_str!("../../assets/clumps/peanut-607.csv"),
        1176 => include_str!("../../assets/clumps/peanut-1176.csv"),
        2823 => include_str!("../../assets/clumps/peanut-2823.csv"),
        9772 => include_str!("../../assets/clumps/peanut-9772.csv"),
        _ => return None,
    })
}

/// The peanut clump with `n_spheres` spheres: the shipped file for the paper's five counts,
/// otherwise built deterministically.
pub fn peanut_model(n_spheres: usize) -> Result<ClumpModel> {
    match shipped_peanut_csv(n_spheres) {
        Some(text) => super::parse_model(text, &format!("peanut-{n_spheres}"), None),
        None => Ok(build_peanut(n_spheres)?.model),
    }
}
