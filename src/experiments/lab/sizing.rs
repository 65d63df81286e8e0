//! The sizing test: the lab measures the length of a sample of seeds with a caliper (the
//! paper measured 200 kernels); the model's seeds are its size classes, equally likely.
//! Observable `seed_length_cv`: the relative standard deviation of the length, the population
//! value of the model's bulk (0 for one size).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{check_conditions, Conditions, LabModel};
use crate::error::Result;

/// The sizing test (no settings: it reads the model's size classes).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SizingConfig {}

impl SizingConfig {
    /// Run (no conditions): observable `seed_length_cv`.
    pub fn run(&self, c: &Conditions, model: &LabModel) -> Result<BTreeMap<String, f64>> {
        check_conditions("sizing", c, &[])?;
        let lengths: Vec<f64> = model
            .clumps()?
            .iter()
            .map(|k| 2.0 * k.half_extents()[0])
            .collect();
        Ok(BTreeMap::from([(
            "seed_length_cv".to_string(),
            coefficient_of_variation(&lengths),
        )]))
    }
}

/// Population standard deviation over mean of `x` (0 for fewer than two values).
pub fn coefficient_of_variation(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    var.sqrt() / mean
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One size: cv 0; five classes at the normal quantiles of SD s: cv = s x sd of the
    /// quantiles z((k + 1/2)/5) = 0.87576 s (to 1e-4; clumps scale exactly).
    #[test]
    fn cv_of_the_size_classes() {
        let one = LabModel::cheap();
        let c = Conditions::new();
        assert_eq!(
            SizingConfig {}.run(&c, &one).unwrap()["seed_length_cv"],
            0.0
        );
        let m = LabModel {
            size_sd: 0.1,
            ..LabModel::cheap()
        };
        let cv = SizingConfig {}.run(&c, &m).unwrap()["seed_length_cv"];
        assert!((cv - 0.087576).abs() < 1e-5, "{cv}");
    }
}
