//! Mass properties of the union of spheres by integration, and the principal frame.
//!
//! The union is integrated column by column: along each column (parallel to the clump's
//! longest axis) the union of the sphere chords is merged exactly, so the x-integrals of 1, x
//! and x² are exact; across columns a midpoint rule with cell-moment correction is used.
//! Overlaps are counted once (not the sum of spheres).

use super::{ClumpModel, ClumpSphere};
use crate::error::{check_positive, Result};
use crate::Vec3;
use nalgebra::{Matrix3, SymmetricEigen};
use rayon::prelude::*;

/// Volume, centroid and central second moments of a region.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeMoments {
    /// Volume (m^3).
    pub volume: f64,
    /// Centroid (m).
    pub centroid: Vec3,
    /// Central second moments, int (x - c)(x - c)^T dV (m^5).
    pub second: Matrix3<f64>,
}

impl VolumeMoments {
    /// Inertia tensor of the region filled with uniform density `rho`: rho (tr(S) 1 - S).
    pub fn inertia_tensor(&self, rho: f64) -> Matrix3<f64> {
        (Matrix3::identity() * self.second.trace() - self.second) * rho
    }
}

/// Integrate the union of `spheres` with about `columns` columns across its smaller extent.
pub fn union_moments(spheres: &[ClumpSphere], columns: usize) -> VolumeMoments {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for s in spheres {
        let c = Vec3::from(s.center);
        lo = lo.inf(&(c - Vec3::repeat(s.radius)));
        hi = hi.sup(&(c + Vec3::repeat(s.radius)));
    }
    let ext = hi - lo;
    // Column axis a = longest; cross axes (b, c).
    let a = ext.imax();
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    let h = ext[b].min(ext[c]) / columns.max(4) as f64;
    let (nb, nc) = ((ext[b] / h).ceil() as usize, (ext[c] / h).ceil() as usize);
    // Bin spheres by the cross-section square of their disk (cells of 4 columns).
    let bin = 4.0 * h;
    let (mb, mc) = (
        (nb as f64 / 4.0).ceil() as usize + 1,
        (nc as f64 / 4.0).ceil() as usize + 1,
    );
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); mb * mc];
    let cell =
        |x: f64, k: usize, m: usize| (((x - lo[k]) / bin).floor().max(0.0) as usize).min(m - 1);
    for (i, s) in spheres.iter().enumerate() {
        let (i0, i1) = (
            cell(s.center[b] - s.radius, b, mb),
            cell(s.center[b] + s.radius, b, mb),
        );
        let (j0, j1) = (
            cell(s.center[c] - s.radius, c, mc),
            cell(s.center[c] + s.radius, c, mc),
        );
        for u in i0..=i1 {
            for v in j0..=j1 {
                bins[u * mc + v].push(i as u32);
            }
        }
    }
    // Raw moments about `lo` per row: [V, Sa, Sb, Sc, Saa, Sbb, Scc, Sab, Sac, Sbc].
    let rows: Vec<[f64; 10]> = (0..nb)
        .into_par_iter()
        .map(|u| {
            let mut acc = [0.0; 10];
            let mut iv: Vec<(f64, f64)> = Vec::new();
            let yb = (u as f64 + 0.5) * h;
            for v in 0..nc {
                let yc = (v as f64 + 0.5) * h;
                iv.clear();
                let list = &bins[cell(lo[b] + yb, b, mb) * mc + cell(lo[c] + yc, c, mc)];
                for &s in list {
                    let s = &spheres[s as usize];
                    let db = lo[b] + yb - s.center[b];
                    let dc = lo[c] + yc - s.center[c];
                    let q = s.radius * s.radius - db * db - dc * dc;
                    if q > 0.0 {
                        let w = q.sqrt();
                        let xa = s.center[a] - lo[a];
                        iv.push((xa - w, xa + w));
                    }
                }
                let [l, m1, m2] = merged_moments(&mut iv);
                let da = h * h;
                let cm = h * h / 12.0;
                acc[0] += l * da;
                acc[1] += m1 * da;
                acc[2] += yb * l * da;
                acc[3] += yc * l * da;
                acc[4] += m2 * da;
                acc[5] += (yb * yb + cm) * l * da;
                acc[6] += (yc * yc + cm) * l * da;
                acc[7] += yb * m1 * da;
                acc[8] += yc * m1 * da;
                acc[9] += yb * yc * l * da;
            }
            acc
        })
        .collect();
    let mut t = [0.0; 10];
    for r in &rows {
        for k in 0..10 {
            t[k] += r[k];
        }
    }
    let vol = t[0];
    let ca = [t[1] / vol, t[2] / vol, t[3] / vol];
    // Second moments in (a, b, c) order, central.
    let s = |p: usize, q: usize| -> f64 {
        let raw = match (p.min(q), p.max(q)) {
            (0, 0) => t[4],
            (1, 1) => t[5],
            (2, 2) => t[6],
            (0, 1) => t[7],
            (0, 2) => t[8],
            _ => t[9],
        };
        raw - vol * ca[p] * ca[q]
    };
    let axes = [a, b, c];
    let mut centroid = Vec3::zeros();
    let mut second = Matrix3::zeros();
    for p in 0..3 {
        centroid[axes[p]] = lo[axes[p]] + ca[p];
        for q in 0..3 {
            second[(axes[p], axes[q])] = s(p, q);
        }
    }
    VolumeMoments {
        volume: vol,
        centroid,
        second,
    }
}

/// Length and first and second moments, int dx, int x dx, int x² dx, of a union of intervals.
fn merged_moments(iv: &mut [(f64, f64)]) -> [f64; 3] {
    iv.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
    let mut out = [0.0; 3];
    let mut add = |x0: f64, x1: f64| {
        out[0] += x1 - x0;
        out[1] += (x1 * x1 - x0 * x0) / 2.0;
        out[2] += (x1 * x1 * x1 - x0 * x0 * x0) / 3.0;
    };
    let mut cur: Option<(f64, f64)> = None;
    for &(s, e) in iv.iter() {
        cur = match cur {
            Some((cs, ce)) if s <= ce => Some((cs, ce.max(e))),
            Some((cs, ce)) => {
                add(cs, ce);
                Some((s, e))
            }
            None => Some((s, e)),
        };
    }
    if let Some((cs, ce)) = cur {
        add(cs, ce);
    }
    out
}

/// Principal moments sorted ascending and the rotation whose columns are the principal axes
/// (each axis signed so its largest component is positive; right-handed).
pub fn principal_axes(tensor: &Matrix3<f64>) -> ([f64; 3], Matrix3<f64>) {
    let eig = SymmetricEigen::new(*tensor);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| {
        eig.eigenvalues[i]
            .total_cmp(&eig.eigenvalues[j])
            .then(i.cmp(&j))
    });
    let mut rot = Matrix3::zeros();
    for (col, &i) in idx.iter().enumerate() {
        let mut v = eig.eigenvectors.column(i).into_owned();
        let k = v.iamax();
        if v[k] < 0.0 {
            v = -v;
        }
        rot.set_column(col, &v);
    }
    if rot.determinant() < 0.0 {
        let z = -rot.column(2).into_owned();
        rot.set_column(2, &z);
    }
    (idx.map(|i| eig.eigenvalues[i]), rot)
}

/// How the clump's mass is set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MassBasis {
    /// Mass = density (kg/m^3) x union volume.
    Density(f64),
    /// Mass scaled to a measured value (kg); the effective density is mass / union volume.
    Measured(f64),
}

impl MassBasis {
    /// The density to use for a union of volume `v`.
    pub fn density_for(&self, v: f64) -> Result<f64> {
        match *self {
            MassBasis::Density(rho) => check_positive("density", rho).map(|_| rho),
            MassBasis::Measured(m) => check_positive("mass", m).map(|_| m / v),
        }
    }
}

/// Build the model: integrate the union, move it to the principal frame (centre of mass at the
/// origin, axes principal with I_x <= I_y <= I_z) and set mass and inertia.
pub fn principal_model(
    name: &str,
    spheres: &[ClumpSphere],
    basis: MassBasis,
    columns: usize,
) -> Result<(ClumpModel, VolumeMoments)> {
    let vm = union_moments(spheres, columns);
    let rho = basis.density_for(vm.volume)?;
    let (moments, rot) = principal_axes(&vm.inertia_tensor(rho));
    let spheres = spheres
        .iter()
        .map(|s| {
            let p = rot.transpose() * (Vec3::from(s.center) - vm.centroid);
            ClumpSphere {
                center: [p.x, p.y, p.z],
                ..*s
            }
        })
        .collect();
    let model = ClumpModel {
        name: name.to_string(),
        spheres,
        mass: rho * vm.volume,
        principal_inertia: moments,
    };
    Ok((model, vm))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn s(c: [f64; 3], r: f64) -> ClumpSphere {
        ClumpSphere {
            center: c,
            radius: r,
            surface: true,
        }
    }

    #[test]
    fn overlapping_pair_counts_the_lens_once() {
        // Two unit spheres at distance d: V = 2 (4/3 pi) - pi (4 + d)(2 - d)² / 12.
        let d = 1.0;
        let vm = union_moments(&[s([0.0, 0.0, 0.0], 1.0), s([d, 0.0, 0.0], 1.0)], 400);
        let exact = 8.0 / 3.0 * PI - PI * (4.0 + d) * (2.0 - d) * (2.0 - d) / 12.0;
        assert!(
            (vm.volume / exact - 1.0).abs() < 1e-4,
            "{}",
            vm.volume / exact
        );
        assert!((vm.centroid.x - 0.5).abs() < 1e-6);
        let one = union_moments(&[s([0.3, -0.2, 0.1], 2.0)], 400);
        let i = one.inertia_tensor(1.0);
        let exact_i = 0.4 * (4.0 / 3.0 * PI * 8.0) * 4.0;
        assert!((i[(0, 0)] / exact_i - 1.0).abs() < 1e-3 && i[(0, 1)].abs() < 1e-6 * exact_i);
    }
}
