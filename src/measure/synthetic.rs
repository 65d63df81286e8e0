//! Synthetic piles of known angle: random loose packings of spheres filling a (possibly elliptic,
//! possibly bumpy) cone, for testing and documenting the measurement.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::PileSphere;

/// A cone standing on the plate, filled with spheres whose surfaces stay inside it. Defaults:
/// 30 deg, base radius 75 mm, circular, apex over the origin, plate at 0, spheres of 2 mm without
/// radius spread or bumps, centre distance >= 0.6 (r_i + r_j), 30 trials per volume, seed 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConeSpec {
    /// Angle of the cone surface to the horizontal along x (deg).
    pub angle_deg: f64,
    /// Base radius along x (m).
    pub base_radius_m: f64,
    /// Base radius along y divided by the base radius along x (1 = circular cone).
    pub aspect: f64,
    /// Apex position (x, y) (m).
    pub centre_xy_m: [f64; 2],
    /// Plate height (m).
    pub plate_z_m: f64,
    /// Mean sphere radius (m).
    pub sphere_radius_m: f64,
    /// Sphere radii are uniform in `r * (1 +- radius_spread)`.
    pub radius_spread: f64,
    /// Amplitude of smooth random bumps added to the cone surface (m); 0 for a plain cone.
    pub bump_m: f64,
    /// Closest allowed centre distance as a fraction of the sum of the radii (1: no overlap;
    /// below 1 the spheres may overlap, like the spheres of clumps, and the surface gets denser).
    pub min_distance_factor: f64,
    /// Random trials per sphere volume of the cone (more: denser, closer to saturation).
    pub trials_per_volume: f64,
    /// Seed of the random numbers.
    pub seed: u64,
}

impl Default for ConeSpec {
    fn default() -> Self {
        ConeSpec {
            angle_deg: 30.0,
            base_radius_m: 0.075,
            aspect: 1.0,
            centre_xy_m: [0.0, 0.0],
            plate_z_m: 0.0,
            sphere_radius_m: 2e-3,
            radius_spread: 0.0,
            bump_m: 0.0,
            min_distance_factor: 0.6,
            trials_per_volume: 30.0,
            seed: 1,
        }
    }
}

/// One plane wave of the bump field: amplitude factor, wave vector (rad/m), phase.
type Wave = (f64, [f64; 2], f64);

impl ConeSpec {
    /// Height of the cone apex above the plate (m).
    pub fn height_m(&self) -> f64 {
        self.base_radius_m * self.angle_deg.to_radians().tan()
    }

    /// True angle of the silhouette flanks seen with image axis `u = (cos phi, sin phi)` (deg).
    pub fn silhouette_angle_deg(&self, phi: f64) -> f64 {
        let (a, b) = (self.base_radius_m, self.base_radius_m * self.aspect);
        let support = (a * a * phi.cos().powi(2) + b * b * phi.sin().powi(2)).sqrt();
        (self.height_m() / support).atan().to_degrees()
    }

    /// True angle of the surface along the horizontal ray at azimuth `phi` from the apex (deg).
    pub fn radial_angle_deg(&self, phi: f64) -> f64 {
        let (a, b) = (self.base_radius_m, self.base_radius_m * self.aspect);
        let inv = ((phi.cos() / a).powi(2) + (phi.sin() / b).powi(2)).sqrt();
        (self.height_m() * inv).atan().to_degrees()
    }

    /// The angle a least-squares line `h(rho)` gives on the exact cone surface sampled evenly by
    /// area over azimuths `[phi0, phi1)` and heights in the band `[low, high]` of the apex height
    /// (the truth for one sector of the 3D surface method; equals `angle_deg` for a circular cone).
    pub fn surface_fit_angle_deg(&self, phi0: f64, phi1: f64, low: f64, high: f64) -> f64 {
        let (h, n) = (self.height_m(), 64);
        let (mut sw, mut sx, mut sz, mut sxx, mut sxz) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let phi = phi0 + (phi1 - phi0) * (i as f64 + 0.5) / n as f64;
            let rho_e = h / self.radial_angle_deg(phi).to_radians().tan();
            for j in 0..4 * n {
                let t = (1.0 - high) + (high - low) * (j as f64 + 0.5) / (4 * n) as f64;
                let (x, z) = (t * rho_e, h * (1.0 - t));
                let w = x * rho_e;
                sw += w;
                sx += w * x;
                sz += w * z;
                sxx += w * x * x;
                sxz += w * x * z;
            }
        }
        let slope = (sxz - sx * sz / sw) / (sxx - sx * sx / sw);
        slope.abs().atan().to_degrees()
    }

    /// The spheres of a random sequential packing inside the cone (deterministic in `seed`).
    pub fn spheres(&self) -> Vec<PileSphere> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let waves = self.waves(&mut rng);
        let h = self.height_m();
        let half = [self.base_radius_m, self.base_radius_m * self.aspect];
        let mut grid = HashGrid::new(2.0 * self.sphere_radius_m * (1.0 + self.radius_spread));
        let volume = std::f64::consts::PI / 3.0 * half[0] * half[1] * h;
        let trials = (self.trials_per_volume * volume / self.sphere_radius_m.powi(3)) as usize;
        let mut placed: Vec<PileSphere> = Vec::new();
        for _ in 0..trials {
            let r = self.sphere_radius_m * (1.0 + self.radius_spread * rng.gen_range(-1.0..=1.0));
            let p = [
                rng.gen_range(-half[0]..half[0]),
                rng.gen_range(-half[1]..half[1]),
                rng.gen_range(r..h.max(r + 1e-9)),
            ];
            if self.clearance(p, &waves) >= r
                && grid.is_free(p, r, &placed, self.min_distance_factor)
            {
                grid.insert(p, placed.len());
                placed.push(PileSphere {
                    center: p,
                    radius: r,
                });
            }
        }
        let shift = [self.centre_xy_m[0], self.centre_xy_m[1], self.plate_z_m];
        for s in &mut placed {
            s.center = [0, 1, 2].map(|i| s.center[i] + shift[i]);
        }
        placed
    }

    /// A few random plane waves whose sum, scaled to `bump_m`, bumps the surface.
    fn waves(&self, rng: &mut ChaCha8Rng) -> Vec<Wave> {
        if self.bump_m == 0.0 {
            return Vec::new();
        }
        (0..6)
            .map(|_| {
                let len = rng.gen_range(0.01..0.03);
                let dir: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
                let k = std::f64::consts::TAU / len;
                let phase = rng.gen_range(0.0..std::f64::consts::TAU);
                (
                    self.bump_m / 6f64.sqrt(),
                    [k * dir.cos(), k * dir.sin()],
                    phase,
                )
            })
            .collect()
    }

    /// Distance from apex-relative point `p` to the (bumped) cone surface, positive inside,
    /// estimated as vertical depth over `sqrt(1 + |grad|^2)`; also at least the height above the plate.
    fn clearance(&self, p: [f64; 3], waves: &[Wave]) -> f64 {
        let (a, b) = (self.base_radius_m, self.base_radius_m * self.aspect);
        let h = self.height_m();
        let s = ((p[0] / a).powi(2) + (p[1] / b).powi(2)).sqrt();
        let mut surf = h * (1.0 - s);
        let mut grad = if s > 0.0 {
            [-h * p[0] / (a * a * s), -h * p[1] / (b * b * s)]
        } else {
            [0.0, 0.0]
        };
        for (amp, k, ph) in waves {
            let arg = k[0] * p[0] + k[1] * p[1] + ph;
            surf += amp * arg.sin();
            grad[0] += amp * k[0] * arg.cos();
            grad[1] += amp * k[1] * arg.cos();
        }
        let depth = (surf - p[2]) / (1.0 + grad[0] * grad[0] + grad[1] * grad[1]).sqrt();
        depth.min(p[2])
    }
}

/// A uniform hash grid of sphere indices for the overlap test of the packing.
struct HashGrid {
    cell: f64,
    map: std::collections::HashMap<[i64; 3], Vec<usize>>,
}

impl HashGrid {
    /// An empty grid with cells of edge `cell`.
    fn new(cell: f64) -> Self {
        HashGrid {
            cell,
            map: Default::default(),
        }
    }
    /// The cell of a point.
    fn key(&self, p: [f64; 3]) -> [i64; 3] {
        p.map(|c| (c / self.cell).floor() as i64)
    }
    /// Record sphere `i` at apex-relative centre `p`.
    fn insert(&mut self, p: [f64; 3], i: usize) {
        self.map.entry(self.key(p)).or_default().push(i);
    }
    /// True when a sphere of radius `r` at `p` keeps `factor * (r + r_j)` from every placed sphere.
    fn is_free(&self, p: [f64; 3], r: f64, placed: &[PileSphere], factor: f64) -> bool {
        let k = self.key(p);
        for d in 0..27i64 {
            let key = [k[0] + d % 3 - 1, k[1] + d / 3 % 3 - 1, k[2] + d / 9 - 1];
            let Some(list) = self.map.get(&key) else {
                continue;
            };
            for &j in list {
                let q = placed[j].center;
                let d2: f64 = (0..3).map(|i| (q[i] - p[i]).powi(2)).sum();
                let rr = factor * (r + placed[j].radius);
                if d2 < rr * rr {
                    return false;
                }
            }
        }
        true
    }
}
