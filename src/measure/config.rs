//! The measurement settings: camera views, resolution, slope band, 3D surface grid.

use serde::{Deserialize, Serialize};

use crate::error::{check_positive, check_range, field, Result};

/// Settings of the angle-of-repose measurement (TOML table; every field has a default).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MeasureConfig {
    /// Number of camera azimuths, spread evenly over 180 deg (opposite views are mirror images). Default 8.
    pub azimuths: usize,
    /// Edge of one square pixel of the silhouette image (m). Default 0.2 mm.
    pub pixel_size_m: f64,
    /// Height of the plate the pile rests on (m); image row 0 starts here. Default 0.
    pub plate_z_m: f64,
    /// A silhouette part counts as standing on the plate when its lowest pixel is at most this
    /// far above it (m); covers contact gaps of the simulation. Default 1 mm.
    pub plate_gap_m: f64,
    /// Lower edge of the slope band, as a fraction of the pile height (excludes the toe). Default 0.15.
    pub band_low: f64,
    /// Upper edge of the slope band, as a fraction of the pile height (excludes the crest). Default 0.85.
    pub band_high: f64,
    /// Fewest boundary points a flank (or a surface sector) needs for its line fit. Default 10.
    pub min_fit_points: usize,
    /// Half-width of the field of view around the frame centre (m); spheres beyond are not seen. Default 0.5 m.
    pub frame_half_width_m: f64,
    /// Height of the field of view above the plate (m). Default 0.5 m.
    pub frame_height_m: f64,
    /// Pile axis (x, y) in metres; `None` estimates it from the silhouettes. Default `None`.
    pub axis_xy_m: Option<[f64; 2]>,
    /// Edge of the square x-y cells of the 3D surface method (m). Default 6 mm.
    pub surface_cell_m: f64,
    /// Number of azimuthal sectors the 3D surface method fits separately. Default 8.
    pub surface_sectors: usize,
}

impl Default for MeasureConfig {
    fn default() -> Self {
        MeasureConfig {
            azimuths: 8,
            pixel_size_m: 0.2e-3,
            plate_z_m: 0.0,
            plate_gap_m: 1e-3,
            band_low: 0.15,
            band_high: 0.85,
            min_fit_points: 10,
            frame_half_width_m: 0.5,
            frame_height_m: 0.5,
            axis_xy_m: None,
            surface_cell_m: 6e-3,
            surface_sectors: 8,
        }
    }
}

/// Largest image edge in pixels the measurement accepts (keeps a bad pixel size from eating memory).
pub const MAX_IMAGE_EDGE_PX: f64 = 20_000.0;

impl MeasureConfig {
    /// Check every field; the error names the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        self.validate_at("")
    }

    /// [`MeasureConfig::validate`] with the fields named under `path` (e.g. `measure`).
    pub fn validate_at(&self, path: &str) -> Result<()> {
        let f = |name: &str| field(path, name);
        check_range(&f("azimuths"), self.azimuths as f64, 1.0, 360.0, true, true)?;
        check_range(
            &f("pixel_size_m"),
            self.pixel_size_m,
            1e-6,
            0.01,
            true,
            true,
        )?;
        check_range(&f("plate_z_m"), self.plate_z_m, -1e3, 1e3, true, true)?;
        check_range(&f("plate_gap_m"), self.plate_gap_m, 0.0, 0.1, true, true)?;
        check_range(&f("band_low"), self.band_low, 0.0, 1.0, true, false)?;
        check_range(
            &f("band_high"),
            self.band_high,
            self.band_low,
            1.0,
            false,
            true,
        )?;
        check_range(
            &f("min_fit_points"),
            self.min_fit_points as f64,
            2.0,
            1e6,
            true,
            true,
        )?;
        check_positive(&f("frame_half_width_m"), self.frame_half_width_m)?;
        check_positive(&f("frame_height_m"), self.frame_height_m)?;
        let max_frame = MAX_IMAGE_EDGE_PX * self.pixel_size_m;
        check_range(
            &f("frame_half_width_m"),
            2.0 * self.frame_half_width_m,
            0.0,
            max_frame,
            false,
            true,
        )
        .map_err(|_| {
            frame_error(
                &f("frame_half_width_m"),
                self.frame_half_width_m,
                max_frame / 2.0,
            )
        })?;
        check_range(
            &f("frame_height_m"),
            self.frame_height_m,
            0.0,
            max_frame,
            false,
            true,
        )
        .map_err(|_| frame_error(&f("frame_height_m"), self.frame_height_m, max_frame))?;
        if let Some([x, y]) = self.axis_xy_m {
            check_range(&f("axis_xy_m[0]"), x, -1e3, 1e3, true, true)?;
            check_range(&f("axis_xy_m[1]"), y, -1e3, 1e3, true, true)?;
        }
        check_range(
            &f("surface_cell_m"),
            self.surface_cell_m,
            1e-5,
            0.1,
            true,
            true,
        )?;
        check_range(
            &f("surface_sectors"),
            self.surface_sectors as f64,
            1.0,
            360.0,
            true,
            true,
        )
    }
}

/// The error of a field of view too large for the pixel size.
fn frame_error(field: &str, value: f64, max: f64) -> crate::error::Error {
    crate::error::Error::OutOfRange {
        field: field.to_string(),
        value: format!("{value}"),
        range: format!("(0, {max}] (at most {MAX_IMAGE_EDGE_PX} pixels of pixel_size_m)"),
    }
}
