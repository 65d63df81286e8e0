//! Gridded fields and their contours (marching squares).

/// Values `z[j][i]` of a field at `(x[i], y[j])` on a rectangular grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Grid x coordinates, increasing.
    pub x: Vec<f64>,
    /// Grid y coordinates, increasing.
    pub y: Vec<f64>,
    /// Field values, one row per y.
    pub z: Vec<Vec<f64>>,
}

impl Grid {
    /// Sample `f(x, y)` on `nx` x `ny` evenly spaced nodes over the given ranges.
    pub fn from_fn(
        x: (f64, f64),
        y: (f64, f64),
        nx: usize,
        ny: usize,
        f: impl Fn(f64, f64) -> f64,
    ) -> Grid {
        let lin = |(a, b): (f64, f64), n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| a + (b - a) * i as f64 / (n.max(2) - 1) as f64)
                .collect()
        };
        let (xs, ys) = (lin(x, nx), lin(y, ny));
        let z = ys
            .iter()
            .map(|&yv| xs.iter().map(|&xv| f(xv, yv)).collect())
            .collect();
        Grid { x: xs, y: ys, z }
    }

    /// Smallest and largest finite value.
    pub fn z_range(&self) -> (f64, f64) {
        self.z
            .iter()
            .flatten()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            })
    }
}

/// A contour segment `((x0, y0), (x1, y1))` in data coordinates.
pub type Segment = ((f64, f64), (f64, f64));

/// Segments of the contour `z = level` by marching squares; saddles resolved by the cell mean.
pub fn contour_segments(g: &Grid, level: f64) -> Vec<Segment> {
    let mut out = vec![];
    for j in 0..g.y.len().saturating_sub(1) {
        for i in 0..g.x.len().saturating_sub(1) {
            let c = [
                (g.x[i], g.y[j], g.z[j][i]),
                (g.x[i + 1], g.y[j], g.z[j][i + 1]),
                (g.x[i + 1], g.y[j + 1], g.z[j + 1][i + 1]),
                (g.x[i], g.y[j + 1], g.z[j + 1][i]),
            ];
            if c.iter().any(|p| !p.2.is_finite()) {
                continue;
            }
            cell_segments(&c, level, &mut out);
        }
    }
    out
}

/// Crossing point on the edge between corners `a` and `b`.
fn edge_point(a: (f64, f64, f64), b: (f64, f64, f64), level: f64) -> (f64, f64) {
    let t = if b.2 == a.2 {
        0.5
    } else {
        (level - a.2) / (b.2 - a.2)
    };
    (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
}

fn cell_segments(c: &[(f64, f64, f64); 4], level: f64, out: &mut Vec<Segment>) {
    let above: Vec<bool> = c.iter().map(|p| p.2 >= level).collect();
    // edges k: corner k -> corner k+1
    let crossing: Vec<usize> = (0..4).filter(|&k| above[k] != above[(k + 1) % 4]).collect();
    let e = |k: usize| edge_point(c[k], c[(k + 1) % 4], level);
    match crossing.as_slice() {
        [a, b] => out.push((e(*a), e(*b))),
        [_, _, _, _] => {
            let centre_above = c.iter().map(|p| p.2).sum::<f64>() / 4.0 >= level;
            // pair each edge with its neighbour so the corners that agree with the centre join
            if above[0] == centre_above {
                out.push((e(0), e(1)));
                out.push((e(2), e(3)));
            } else {
                out.push((e(3), e(0)));
                out.push((e(1), e(2)));
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_contour_lies_on_circle() {
        let g = Grid::from_fn((-1.0, 1.0), (-1.0, 1.0), 41, 41, |x, y| x * x + y * y);
        let s = contour_segments(&g, 0.25);
        assert!(s.len() > 20);
        for ((x0, y0), (x1, y1)) in s {
            for (x, y) in [(x0, y0), (x1, y1)] {
                assert!(((x * x + y * y).sqrt() - 0.5).abs() < 0.01);
            }
        }
        assert_eq!(g.z_range().0, 0.0);
    }
}
