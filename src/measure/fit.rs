//! Least-squares straight lines and small statistics.

use serde::{Deserialize, Serialize};

/// A least-squares line `z = intercept + slope * x` through a set of points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LineFit {
    /// Slope dz/dx.
    pub slope: f64,
    /// Value of z at x = 0.
    pub intercept: f64,
    /// Number of points fitted.
    pub points: usize,
    /// Root-mean-square vertical residual (same unit as z).
    pub rms: f64,
}

impl LineFit {
    /// Fit z on x by ordinary least squares; `None` with fewer than two distinct x.
    pub fn fit(points: impl Iterator<Item = (f64, f64)> + Clone) -> Option<LineFit> {
        let (mut n, mut sx, mut sz) = (0usize, 0.0, 0.0);
        for (x, z) in points.clone() {
            n += 1;
            sx += x;
            sz += z;
        }
        if n < 2 {
            return None;
        }
        let (mx, mz) = (sx / n as f64, sz / n as f64);
        let (mut sxx, mut sxz, mut szz) = (0.0, 0.0, 0.0);
        for (x, z) in points {
            let (dx, dz) = (x - mx, z - mz);
            sxx += dx * dx;
            sxz += dx * dz;
            szz += dz * dz;
        }
        if sxx <= 0.0 {
            return None;
        }
        let slope = sxz / sxx;
        let sse = (szz - slope * sxz).max(0.0);
        Some(LineFit {
            slope,
            intercept: mz - slope * mx,
            points: n,
            rms: (sse / n as f64).sqrt(),
        })
    }

    /// The angle of the line to the horizontal, `atan(|slope|)`, in degrees.
    pub fn angle_deg(&self) -> f64 {
        self.slope.abs().atan().to_degrees()
    }

    /// The line's z at `x`.
    pub fn at(&self, x: f64) -> f64 {
        self.intercept + self.slope * x
    }

    /// The x where the line reaches height `z`.
    pub fn x_at(&self, z: f64) -> f64 {
        (z - self.intercept) / self.slope
    }
}

/// Mean and sample standard deviation (0 for fewer than two values).
pub fn mean_sd(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, 0.0);
    }
    let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
    (mean, (ss / (n - 1.0)).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_line_is_recovered() {
        let pts: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 2.0 - 0.5 * i as f64)).collect();
        let f = LineFit::fit(pts.iter().copied()).unwrap();
        assert!((f.slope + 0.5).abs() < 1e-12 && (f.intercept - 2.0).abs() < 1e-12);
        assert!(f.rms < 1e-12 && f.points == 10);
        assert!((f.angle_deg() - 0.5f64.atan().to_degrees()).abs() < 1e-12);
        assert!((f.x_at(f.at(3.0)) - 3.0).abs() < 1e-12);
        assert!(LineFit::fit([(1.0, 1.0), (1.0, 2.0)].into_iter()).is_none());
        let (m, s) = mean_sd(&[1.0, 2.0, 3.0]);
        assert!((m - 2.0).abs() < 1e-15 && (s - 1.0).abs() < 1e-15);
    }
}
