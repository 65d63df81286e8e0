//! From a shape to a finished clump model with its fidelity report.

use super::fidelity::{surface_deviation, surface_flags};
use super::fill::{fill, FillOptions};
use super::mass::{principal_model, MassBasis};
use super::ClumpModel;
use crate::error::{check_positive, Error, Result};
use crate::shape::Shape;
use serde::Serialize;

/// Columns across the clump's smaller extent for the mass integration.
pub const MASS_COLUMNS: usize = 240;
/// Relative disagreement between mass/density and the shape volume that triggers a warning.
pub const MASS_WARN_FRACTION: f64 = 0.10;

/// What the user said about the mass.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MassSpec {
    /// Material density (kg/m^3).
    pub density: Option<f64>,
    /// Measured mass of one seed (kg).
    pub measured_mass: Option<f64>,
    /// Scale the clump to the measured mass even when a density is given.
    pub scale_to_measured: bool,
}

impl MassSpec {
    /// Mass from density x union volume.
    pub fn density(rho: f64) -> Self {
        MassSpec {
            density: Some(rho),
            ..Default::default()
        }
    }

    /// The basis to use: density unless only a mass is given or scaling was asked for.
    pub fn basis(&self) -> Result<MassBasis> {
        if let Some(r) = self.density {
            check_positive("density", r)?;
        }
        if let Some(m) = self.measured_mass {
            check_positive("mass", m)?;
        }
        match (self.density, self.measured_mass, self.scale_to_measured) {
            (_, Some(m), true) | (None, Some(m), false) => Ok(MassBasis::Measured(m)),
            (Some(r), _, false) => Ok(MassBasis::Density(r)),
            (_, None, true) => Err(Error::invalid("scaling to the measured mass needs a mass")),
            (None, None, false) => Err(Error::invalid("give a density or a measured mass")),
        }
    }

    /// The warning when density and measured mass disagree with the shape volume by more than
    /// 10 %, naming the three figures.
    pub fn consistency_warning(&self, shape_volume: f64) -> Option<String> {
        let (rho, m) = (self.density?, self.measured_mass?);
        let implied = m / rho;
        let rel = implied / shape_volume - 1.0;
        (rel.abs() > MASS_WARN_FRACTION).then(|| {
            format!(
                "measured mass {:.4} g and density {} kg/m3 imply a volume of {:.1} mm3, but the \
                 shape's volume is {:.1} mm3 ({:+.0} %); density x volume gives {:.4} g",
                m * 1e3,
                rho,
                implied * 1e9,
                shape_volume * 1e9,
                rel * 100.0,
                rho * shape_volume * 1e3
            )
        })
    }
}

/// Everything needed to build a clump.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    /// Model name (e.g. `peanut-1176`).
    pub name: String,
    /// Filling options (count, spacing, seed).
    pub fill: FillOptions,
    /// Mass specification.
    pub mass: MassSpec,
}

/// The fidelity and mass report of one clump (lengths in mm unless the name says m).
#[derive(Clone, Debug, Serialize)]
pub struct ClumpReport {
    /// Model name.
    pub name: String,
    /// Shape description.
    pub shape: String,
    /// Filling method and its parameters.
    pub method: String,
    /// Number of spheres.
    pub spheres: usize,
    /// Spheres that can touch the outside.
    pub surface_spheres: usize,
    /// Shell spheres placed tangent to the surface.
    pub shell_spheres: usize,
    /// Shell sphere radius r (mm); 0 for the inscribed-ball method.
    pub shell_radius_mm: f64,
    /// Core spheres.
    pub core_spheres: usize,
    /// Smallest sphere radius (mm).
    pub radius_min_mm: f64,
    /// Largest sphere radius (mm).
    pub radius_max_mm: f64,
    /// Smallest radius among the surface spheres (mm).
    pub surface_radius_min_mm: f64,
    /// Volume of the union of spheres (m^3).
    pub volume_m3: f64,
    /// Volume of the shape (m^3).
    pub shape_volume_m3: f64,
    /// (union - shape) / shape (%).
    pub volume_error_pct: f64,
    /// Largest clump-surface deviation from the true surface (mm).
    pub max_surface_deviation_mm: f64,
    /// Mean gap between the true surface and the clump (mm).
    pub mean_surface_deviation_mm: f64,
    /// Largest sphere protrusion beyond the true surface (mm).
    pub max_protrusion_mm: f64,
    /// Thickness W, the shape's smallest bounding-box extent (mm).
    pub thickness_mm: f64,
    /// Max deviation in % of the thickness.
    pub max_surface_deviation_pct_w: f64,
    /// Mean deviation in % of the thickness.
    pub mean_surface_deviation_pct_w: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Density used (kg/m^3): given, or mass / union volume.
    pub density_kg_m3: f64,
    /// `density x union volume` or `scaled to measured mass`.
    pub mass_basis: String,
    /// Principal moments of inertia about the centre of mass (kg m^2), ascending.
    pub inertia_kg_m2: [f64; 3],
    /// Wall-clock build time (s).
    pub build_seconds: f64,
    /// Warnings (mass consistency, shape).
    pub warnings: Vec<String>,
}

/// A built clump: the model (principal frame) and its report.
#[derive(Clone, Debug)]
pub struct BuiltClump {
    /// The model, in the principal body frame.
    pub model: ClumpModel,
    /// Its report.
    pub report: ClumpReport,
}

/// Fill, flag, measure and integrate: the whole pipeline.
pub fn build_clump(shape: &dyn Shape, opts: &BuildOptions) -> Result<BuiltClump> {
    let t0 = std::time::Instant::now();
    let basis = opts.mass.basis()?;
    let filling = fill(shape, &opts.fill)?;
    let mut spheres = filling.spheres;
    let flags = surface_flags(&spheres);
    for (s, f) in spheres.iter_mut().zip(flags) {
        s.surface = f;
    }
    let n = spheres.len();
    let dev = surface_deviation(
        shape,
        &spheres,
        (8 * n).max(40_000),
        opts.fill.seed ^ 0x5eed,
    );
    let (model, vm) = principal_model(&opts.name, &spheres, basis, MASS_COLUMNS)?;
    let shape_volume = shape.volume();
    let w = shape.bounding_box().extents().min();
    let radii = |surface_only: bool| {
        let it = spheres
            .iter()
            .filter(|s| s.surface || !surface_only)
            .map(|s| s.radius);
        let v: Vec<f64> = it.collect();
        (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(0.0, f64::max),
        )
    };
    let (rmin, rmax) = radii(false);
    let mut warnings: Vec<String> = opts
        .mass
        .consistency_warning(shape_volume)
        .into_iter()
        .collect();
    if dev.protrusion > 1e-3 * w {
        warnings.push(format!(
            "spheres stick out of the shape by up to {:.4} mm",
            dev.protrusion * 1e3
        ));
    }
    let report = ClumpReport {
        name: opts.name.clone(),
        shape: shape.describe(),
        method: filling.method,
        spheres: n,
        surface_spheres: model.spheres.iter().filter(|s| s.surface).count(),
        shell_spheres: filling.shell_count,
        shell_radius_mm: filling.shell_radius * 1e3,
        core_spheres: filling.core_count,
        radius_min_mm: rmin * 1e3,
        radius_max_mm: rmax * 1e3,
        surface_radius_min_mm: radii(true).0 * 1e3,
        volume_m3: vm.volume,
        shape_volume_m3: shape_volume,
        volume_error_pct: (vm.volume / shape_volume - 1.0) * 100.0,
        max_surface_deviation_mm: dev.max * 1e3,
        mean_surface_deviation_mm: dev.mean * 1e3,
        max_protrusion_mm: dev.protrusion * 1e3,
        thickness_mm: w * 1e3,
        max_surface_deviation_pct_w: dev.max / w * 100.0,
        mean_surface_deviation_pct_w: dev.mean / w * 100.0,
        mass_kg: model.mass,
        density_kg_m3: model.mass / vm.volume,
        mass_basis: match basis {
            MassBasis::Density(_) => "density x union volume".into(),
            MassBasis::Measured(_) => "scaled to measured mass".into(),
        },
        inertia_kg_m2: model.principal_inertia,
        build_seconds: t0.elapsed().as_secs_f64(),
        warnings,
    };
    Ok(BuiltClump { model, report })
}
