//! Designs of experiments as the paper uses them: Plackett-Burman screening, steepest ascent,
//! Box-Behnken and central composite response surfaces, ANOVA, optimisation to a target.
//!
//! Entry points: [`fit_design`] (validated fit with design warnings), [`design`] generators,
//! [`optimise::level_set`] / [`optimise::nearest_on_level_set`], [`coding::Coding`].

pub mod check;
pub mod coding;
pub mod data;
pub mod design;
pub mod fit;
pub mod model;
pub mod optimise;

pub use coding::{Coding, FactorCoding};
pub use data::{Columns, DesignData};
pub use design::{
    box_behnken, central_composite, plackett_burman, range_path, steepest_ascent, Alpha, Design,
    DesignKind,
};
pub use fit::{plackett_burman_fit, response_surface_fit, ScreeningFit, SurfaceFit};
pub use model::{quadratic_terms, Polynomial, Term};

use crate::Result;
use serde::Serialize;

/// The fit of a design's data: screening (main effects) or response surface (quadratic).
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Fit {
    /// Plackett-Burman main effects.
    Screening(ScreeningFit),
    /// Quadratic response surface (BBD, CCD).
    Surface(SurfaceFit),
}

/// Largest |coded level| allowed in data of a design of `kind` with `k` factors.
pub fn coded_limit(kind: DesignKind, k: usize) -> f64 {
    match kind {
        DesignKind::CentralComposite => design::max_alpha(k),
        _ => 1.0,
    }
}

/// Validate the data as a design of `kind` (coded range; error naming row and column), fit it
/// (main effects for PB, full quadratic for BBD/CCD) and attach the design check's warnings.
pub fn fit_design(kind: DesignKind, data: &DesignData) -> Result<Fit> {
    data.check_coded(coded_limit(kind, data.factors.len()))?;
    let warnings = check::check_design(kind, data);
    Ok(match kind {
        DesignKind::PlackettBurman => {
            let mut f = plackett_burman_fit(data)?;
            f.warnings = warnings;
            Fit::Screening(f)
        }
        _ => {
            let mut f = response_surface_fit(data, &quadratic_terms(data.factors.len()))?;
            f.warnings.splice(0..0, warnings);
            Fit::Surface(f)
        }
    })
}
