//! Linear scales and "nice" tick positions.

/// A linear map from a data interval onto a pixel interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// Data value at the start of the pixel range.
    pub d0: f64,
    /// Data value at the end of the pixel range.
    pub d1: f64,
    /// Pixel at `d0`.
    pub p0: f64,
    /// Pixel at `d1`.
    pub p1: f64,
}

impl Scale {
    /// Pixel position of data value `v`.
    pub fn map(&self, v: f64) -> f64 {
        let span = self.d1 - self.d0;
        if span == 0.0 {
            return 0.5 * (self.p0 + self.p1);
        }
        self.p0 + (v - self.d0) / span * (self.p1 - self.p0)
    }
}

/// A tick step near `span / target` from the 1-2-2.5-5 sequence (Heckbert, "Nice numbers for
/// graph labels", Graphics Gems, 1990).
pub fn nice_step(span: f64, target: usize) -> f64 {
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return 1.0;
    }
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let f = [1.0, 2.0, 2.5, 5.0, 10.0]
        .into_iter()
        .find(|&f| norm <= f * 1.0001)
        .unwrap_or(10.0);
    f * mag
}

/// Widen `[lo, hi]` to multiples of a nice step; returns `(lo, hi, step)`.
pub fn nice_range(lo: f64, hi: f64, target: usize) -> (f64, f64, f64) {
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - d, lo + d)
    } else {
        (0.0, 1.0)
    };
    let step = nice_step(hi - lo, target);
    let a = (lo / step + 1e-9).floor() * step;
    let b = (hi / step - 1e-9).ceil() * step;
    (a, b, step)
}

/// Tick values from `lo` to `hi` (inclusive, to rounding) every `step`.
pub fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Format a tick label with as many decimals as `step` needs.
pub fn tick_label(v: f64, step: f64) -> String {
    let mut d = (-step.log10().floor()).max(0.0) as usize;
    if ((step / 10f64.powi(-(d as i32))) - 2.5).abs() < 1e-9 {
        d += 1;
    }
    let s = format!("{v:.d$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ticks() {
        assert_eq!(nice_step(10.0, 5), 2.0);
        assert_eq!(nice_step(0.11, 5), 0.025);
        let (a, b, s) = nice_range(21.3, 34.3, 6);
        assert_eq!((a, b, s), (20.0, 35.0, 2.5));
        assert_eq!(tick_label(22.5, 2.5), "22.5");
        assert_eq!(ticks(0.0, 1.0, 0.25).len(), 5);
        assert_eq!(tick_label(0.25, 0.25), "0.25");
        assert_eq!(tick_label(-0.0, 0.5), "0.0");
        let sc = Scale {
            d0: 0.0,
            d1: 10.0,
            p0: 100.0,
            p1: 0.0,
        };
        assert_eq!(sc.map(2.5), 75.0);
    }
}
