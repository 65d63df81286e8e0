//! Measurement: the angle of repose from silhouettes of the pile, and from 3D positions.
//!
//! [`measure_pile`] takes the pile as spheres in world coordinates (m, z up, plate at
//! `plate_z_m`) and does what the paper did with a photograph, from `azimuths` directions: an
//! orthographic binary silhouette, its top boundary (only the part connected to the plate), a
//! least-squares line on each flank inside the slope band, angle = `atan(|slope|)`. A second,
//! independent angle comes from the 3D free surface (height against radius, [`surface`]).
//! [`write_picture`] draws what was measured. See `docs/measure.md`.

pub mod boundary;
pub mod config;
pub mod fit;
pub mod font;
pub mod picture;
pub mod sensor;
pub mod silhouette;
pub mod surface;
pub mod synthetic;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use boundary::SlopeBand;
pub use config::MeasureConfig;
pub use fit::LineFit;
pub use picture::write_picture;
pub use silhouette::Silhouette;
pub use surface::{surface_angle, SurfaceResult};

use crate::error::{Error, Result};
use fit::mean_sd;
use surface::{fit_enough, too_few};

/// One sphere of the pile in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PileSphere {
    /// Centre (m).
    pub center: [f64; 3],
    /// Radius (m).
    pub radius: f64,
}

/// The line fitted to one flank of one view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FlankFit {
    /// Angle of the flank to the horizontal (deg).
    pub angle_deg: f64,
    /// The line `h = intercept + slope * u` (world `u` and height above the plate, m).
    pub line: LineFit,
    /// Where the line meets the plate, world `u` (m).
    pub toe_u_m: f64,
    /// Horizontal distance from the axis to the toe (m): the base radius of the fitted cone.
    pub base_radius_m: f64,
}

/// The measurement of one view.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ViewResult {
    /// Azimuth (deg): the camera looks along `(-sin, cos, 0)`, image right is `(cos, sin, 0)`.
    pub azimuth_deg: f64,
    /// Pile height in this view (m above the plate).
    pub height_m: f64,
    /// World `u` of the crest (m).
    pub crest_u_m: f64,
    /// World `u` of the pile axis in this view (m).
    pub axis_u_m: f64,
    /// The slope band used.
    pub band: SlopeBand,
    /// Left flank.
    pub left: FlankFit,
    /// Right flank.
    pub right: FlankFit,
    /// Mean of the two flank angles (deg).
    pub angle_deg: f64,
    /// The silhouette image (kept for pictures; not serialised).
    #[serde(skip)]
    pub silhouette: Silhouette,
}

/// Everything measured on one pile.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Angle of repose: mean over views and both flanks (deg).
    pub angle_deg: f64,
    /// Sample standard deviation over all flank angles, 2 per view (deg).
    pub angle_sd_deg: f64,
    /// Mean of the two flanks, per view (deg).
    pub angles_by_view: Vec<f64>,
    /// Pile height: highest point of the silhouettes above the plate (m).
    pub pile_height_m: f64,
    /// Base radius of the fitted cone: mean axis-to-toe distance of the flank lines (m).
    pub pile_base_radius_m: f64,
    /// The pile axis (x, y) used (m).
    pub axis_xy_m: [f64; 2],
    /// True when the axis was estimated from the silhouettes (not given in the config).
    pub axis_estimated: bool,
    /// Per view details.
    pub views: Vec<ViewResult>,
    /// Spheres in the pile's plan-view footprint (the rest lay apart or below the plate).
    pub spheres_in_footprint: usize,
    /// The 3D cross-check.
    pub surface: SurfaceResult,
    /// The settings used.
    pub config: MeasureConfig,
}

/// Measure the angle of repose of a pile by silhouettes and by its 3D surface.
pub fn measure_pile(spheres: &[PileSphere], cfg: &MeasureConfig) -> Result<Measurement> {
    cfg.validate()?;
    check_spheres(spheres)?;
    let centre = cfg.axis_xy_m.unwrap_or_else(|| median_xy(spheres));
    let on_plate = surface::footprint(spheres, centre, cfg);
    let mut views = (0..cfg.azimuths)
        .into_par_iter()
        .map(|k| measure_view(spheres, &on_plate, k, centre, cfg))
        .collect::<Result<Vec<_>>>()?;
    let axis = match cfg.axis_xy_m {
        Some(a) => a,
        None => estimate_axis(&views).unwrap_or(centre),
    };
    for v in &mut views {
        set_axis(v, axis);
    }
    let flank_angles: Vec<f64> = views
        .iter()
        .flat_map(|v| [v.left.angle_deg, v.right.angle_deg])
        .collect();
    let radii: Vec<f64> = views
        .iter()
        .flat_map(|v| [v.left.base_radius_m, v.right.base_radius_m])
        .collect();
    let (angle_deg, angle_sd_deg) = mean_sd(&flank_angles);
    Ok(Measurement {
        angle_deg,
        angle_sd_deg,
        angles_by_view: views.iter().map(|v| v.angle_deg).collect(),
        pile_height_m: views.iter().map(|v| v.height_m).fold(0.0, f64::max),
        pile_base_radius_m: mean_sd(&radii).0,
        axis_xy_m: axis,
        axis_estimated: cfg.axis_xy_m.is_none(),
        surface: surface_angle(
            spheres,
            &in_every_pile(spheres, &on_plate, &views),
            axis,
            cfg,
        )?,
        spheres_in_footprint: on_plate.iter().filter(|&&k| k).count(),
        views,
        config: cfg.clone(),
    })
}

/// Render view `k` of the spheres `i` with `keep[i]` and fit its flanks (axis-dependent fields
/// are filled in later).
pub fn measure_view(
    spheres: &[PileSphere],
    keep: &[bool],
    k: usize,
    centre: [f64; 2],
    cfg: &MeasureConfig,
) -> Result<ViewResult> {
    let phi = (180.0 * k as f64 / cfg.azimuths as f64).to_radians();
    let sil = Silhouette::render(spheres, keep, phi, centre, cfg);
    let fl = boundary::flanks(&sil, cfg.band_low, cfg.band_high)
        .ok_or_else(|| too_few("view", k, cfg))?;
    let fit_side = |pts: &[(f64, f64)]| {
        let line = fit_enough(pts.iter().copied(), cfg.min_fit_points)
            .ok_or_else(|| too_few("view", k, cfg))?;
        Ok::<_, Error>(FlankFit {
            angle_deg: line.angle_deg(),
            line,
            toe_u_m: line.x_at(0.0),
            base_radius_m: 0.0,
        })
    };
    let (left, right) = (fit_side(&fl.left)?, fit_side(&fl.right)?);
    Ok(ViewResult {
        azimuth_deg: 180.0 * k as f64 / cfg.azimuths as f64,
        height_m: fl.height_m,
        crest_u_m: fl.crest_u_m,
        axis_u_m: 0.0,
        band: fl.band,
        angle_deg: 0.5 * (left.angle_deg + right.angle_deg),
        left,
        right,
        silhouette: sil,
    })
}

/// Fill in the axis position of a view and the axis-to-toe distances of its flanks.
fn set_axis(v: &mut ViewResult, axis: [f64; 2]) {
    let e = silhouette::u_axis(v.azimuth_deg.to_radians());
    v.axis_u_m = axis[0] * e[0] + axis[1] * e[1];
    v.left.base_radius_m = (v.left.toe_u_m - v.axis_u_m).abs();
    v.right.base_radius_m = (v.right.toe_u_m - v.axis_u_m).abs();
}

/// The axis (x, y) that best explains, in least squares, the mid-points of the flank lines at
/// half the pile height in every view; `None` when the views do not fix both coordinates.
fn estimate_axis(views: &[ViewResult]) -> Option<[f64; 2]> {
    let (mut a, mut b) = ([0.0f64; 3], [0.0f64; 2]);
    for v in views {
        let e = silhouette::u_axis(v.azimuth_deg.to_radians());
        let z = 0.5 * v.height_m;
        let mid = 0.5 * (v.left.line.x_at(z) + v.right.line.x_at(z));
        a[0] += e[0] * e[0];
        a[1] += e[0] * e[1];
        a[2] += e[1] * e[1];
        b[0] += e[0] * mid;
        b[1] += e[1] * mid;
    }
    let det = a[0] * a[2] - a[1] * a[1];
    if det.abs() < 1e-9 * views.len() as f64 {
        return None;
    }
    Some([
        (a[2] * b[0] - a[1] * b[1]) / det,
        (a[0] * b[1] - a[1] * b[0]) / det,
    ])
}

/// Mask of the spheres in `keep` whose centres lie on the pile (not a stray part) in every view.
fn in_every_pile(spheres: &[PileSphere], keep: &[bool], views: &[ViewResult]) -> Vec<bool> {
    let on_pile = |s: &PileSphere| views.iter().all(|v| v.silhouette.pile_holds(s));
    spheres
        .iter()
        .zip(keep)
        .map(|(s, &k)| k && on_pile(s))
        .collect()
}

/// Reject an empty pile and spheres with non-finite coordinates or a non-positive radius.
fn check_spheres(spheres: &[PileSphere]) -> Result<()> {
    if spheres.is_empty() {
        return Err(Error::invalid("measure: the pile has no spheres"));
    }
    let bad = spheres.iter().position(|s| {
        !(s.center.iter().all(|c| c.is_finite()) && s.radius.is_finite() && s.radius > 0.0)
    });
    match bad {
        Some(i) => Err(Error::invalid(format!(
            "measure: sphere {i} has a non-finite centre or a radius not > 0: {:?}",
            spheres[i]
        ))),
        None => Ok(()),
    }
}

/// Median of the sphere centres in x and in y (a frame centre that strays do not move).
fn median_xy(spheres: &[PileSphere]) -> [f64; 2] {
    let median = |axis: usize| {
        let mut v: Vec<f64> = spheres.iter().map(|s| s.center[axis]).collect();
        let mid = v.len() / 2;
        *v.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    [median(0), median(1)]
}
