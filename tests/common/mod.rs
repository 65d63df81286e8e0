//! Shared helpers of the integration tests.
#![allow(dead_code)]

use clumpdem::clump::ClumpModel;
use clumpdem::experiments::repose::ReposeConfig;

/// A coarse peanut: `n` spheres on the long axis of the paper's kernel.
pub fn chain_peanut(n: usize) -> ClumpModel {
    ClumpModel::chain_peanut(n)
}

/// A small repose test: `seeds` seeds into a 50 mm cylinder, lifted at 0.2 m/s, no VTK.
pub fn small_repose(seeds: usize) -> ReposeConfig {
    ReposeConfig::quick(seeds)
}

/// Monte Carlo moments of the union of a clump's spheres (volume, centroid, central second
/// moments), independent of the library's column integration.
pub struct UnionMc {
    /// Volume (m^3).
    pub volume: f64,
    /// One standard error of `volume` (m^3).
    pub volume_se: f64,
    /// Centroid (m).
    pub centroid: [f64; 3],
    /// Central second moments int (x_i - c_i)(x_j - c_j) dV (m^5).
    pub second: [[f64; 3]; 3],
    /// Bounding box side lengths of the sampled box (m).
    pub box_size: [f64; 3],
}

/// Sample `samples` uniform points (ChaCha8, `seed`) in the spheres' bounding box and count
/// those inside any sphere (spheres binned on a grid of the largest diameter).
pub fn union_monte_carlo(
    spheres: &[clumpdem::clump::ClumpSphere],
    samples: usize,
    seed: u64,
) -> UnionMc {
    use rand::{Rng, SeedableRng};
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut rmax: f64 = 0.0;
    for s in spheres {
        rmax = rmax.max(s.radius);
        for k in 0..3 {
            lo[k] = lo[k].min(s.center[k] - s.radius);
            hi[k] = hi[k].max(s.center[k] + s.radius);
        }
    }
    let cell = 2.0 * rmax;
    let dims: Vec<usize> = (0..3)
        .map(|k| ((hi[k] - lo[k]) / cell).ceil() as usize + 1)
        .collect();
    let index = |p: &[f64; 3]| -> [usize; 3] {
        let mut i = [0; 3];
        for k in 0..3 {
            i[k] = (((p[k] - lo[k]) / cell).floor().max(0.0) as usize).min(dims[k] - 1);
        }
        i
    };
    // each sphere is listed in every cell its bounding cube touches
    let mut bins: Vec<Vec<usize>> = vec![vec![]; dims[0] * dims[1] * dims[2]];
    let flat = |i: [usize; 3]| (i[0] * dims[1] + i[1]) * dims[2] + i[2];
    for (n, s) in spheres.iter().enumerate() {
        let a = index(&std::array::from_fn(|k| s.center[k] - s.radius));
        let b = index(&std::array::from_fn(|k| s.center[k] + s.radius));
        for x in a[0]..=b[0] {
            for y in a[1]..=b[1] {
                for z in a[2]..=b[2] {
                    bins[flat([x, y, z])].push(n);
                }
            }
        }
    }
    let size: [f64; 3] = std::array::from_fn(|k| hi[k] - lo[k]);
    let box_volume = size[0] * size[1] * size[2];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (mut hits, mut s1, mut s2) = (0usize, [0.0; 3], [[0.0; 3]; 3]);
    for _ in 0..samples {
        let p: [f64; 3] = std::array::from_fn(|k| lo[k] + size[k] * rng.gen::<f64>());
        let inside = bins[flat(index(&p))].iter().any(|&n| {
            let s = &spheres[n];
            (0..3).map(|k| (p[k] - s.center[k]).powi(2)).sum::<f64>() <= s.radius * s.radius
        });
        if inside {
            hits += 1;
            for i in 0..3 {
                s1[i] += p[i];
                for j in 0..3 {
                    s2[i][j] += p[i] * p[j];
                }
            }
        }
    }
    let frac = hits as f64 / samples as f64;
    let centroid: [f64; 3] = std::array::from_fn(|i| s1[i] / hits as f64);
    let volume = frac * box_volume;
    let second = std::array::from_fn(|i| {
        std::array::from_fn(|j| (s2[i][j] / hits as f64 - centroid[i] * centroid[j]) * volume)
    });
    UnionMc {
        volume,
        volume_se: box_volume * (frac * (1.0 - frac) / samples as f64).sqrt(),
        centroid,
        second,
        box_size: size,
    }
}

/// Principal moments of inertia (ascending) of the Monte Carlo union filled at `rho`:
/// eigenvalues of rho (tr(S) 1 - S).
pub fn union_mc_inertia(mc: &UnionMc, rho: f64) -> [f64; 3] {
    let s = nalgebra::Matrix3::from_fn(|i, j| mc.second[i][j]);
    let t = (nalgebra::Matrix3::identity() * s.trace() - s) * rho;
    let mut e: Vec<f64> = t.symmetric_eigen().eigenvalues.iter().copied().collect();
    e.sort_by(f64::total_cmp);
    [e[0], e[1], e[2]]
}

/// An embedding-API simulation with peanut and steel and the peanut-peanut and peanut-steel
/// interactions (restitution 0.5, friction 0.5, rolling friction 0.1, no cohesion).
pub fn peanut_steel_simulation(cfg: clumpdem::api::SimulationConfig) -> clumpdem::api::Simulation {
    use clumpdem::api::{Interaction, Material, Simulation};
    let mut s = Simulation::new(cfg).unwrap();
    s.add_material(Material::peanut()).unwrap();
    s.add_material(Material::steel()).unwrap();
    for b in ["peanut", "steel"] {
        s.set_interaction(Interaction {
            a: "peanut".into(),
            b: b.into(),
            restitution: 0.5,
            static_friction: 0.5,
            rolling_friction: 0.1,
            cohesion: 0.0,
        })
        .unwrap();
    }
    s
}
