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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_composite_fits_with_axial_points() {
        let d = central_composite(3, Alpha::Rotatable, 6).unwrap();
        let truth = |x: &[f64]| 5.0 + x[0] - x[1] * x[2] + 0.3 * x[2] * x[2];
        let mut y: Vec<f64> = d.points.iter().map(|x| truth(x)).collect();
        let n = y.len();
        y[n - 1] += 0.02;
        y[n - 2] -= 0.02;
        let f: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        let data = DesignData::new(f.clone(), "y", d.points.clone(), y).unwrap();
        let Fit::Surface(s) = fit_design(DesignKind::CentralComposite, &data).unwrap() else {
            panic!("CCD gives a surface fit")
        };
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        assert!((s.coefficients["b*c"] + 1.0).abs() < 1e-3);
        // the same points are not a Box-Behnken design: the axial levels are out of range
        let e = fit_design(DesignKind::BoxBehnken, &data)
            .unwrap_err()
            .to_string();
        assert!(e.contains("1.68") && e.contains("[-1, 1]"), "{e}");
        // a point beyond the largest allowed alpha is refused for a CCD too
        let mut p = d.points.clone();
        p[8][0] = -2.0;
        let bad = DesignData::new(f, "y", p, vec![1.0; n]).unwrap();
        assert!(fit_design(DesignKind::CentralComposite, &bad).is_err());
    }
}
