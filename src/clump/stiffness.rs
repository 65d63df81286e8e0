//! How stiff a clump is against a flat partner: the plate probe behind the clump-aware time step.
//!
//! A fine clump meets a wall with many of its spheres at once, and each is compressed by nearly
//! the full overlap: the touching spheres act in parallel, so the clump is stiffer than one of
//! its spheres and, at fine counts, stiffer than the smooth seed. The probe presses the clump
//! onto a rigid plate along a direction until the Hertz contacts (Eq 4) of its surface spheres
//! have taken up the kinetic energy of an impact, and reads off the summed contact stiffness
//! there. The stiffest of many directions sets the clump's contact time.

use super::model::{ClumpModel, ClumpSphere};
use crate::contact::law::reduced;
use crate::contact::tree::SphereTree;
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, SymmetricEigen, Vector3};

/// What a probe presses with: the partner's equivalent modulus, the tangential stiffness ratio
/// and the impact speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Probe {
    /// Equivalent Young's modulus E* of the contact (Pa).
    pub youngs_eff: f64,
    /// Tangential over normal spring stiffness (`tangential_ratio`); 0 for normal springs only.
    pub kt_ratio: f64,
    /// Impact speed (m/s) whose kinetic energy the contact stores.
    pub speed: f64,
}

/// The clump pressed onto a plate or another seed along one direction, at the depth that stores
/// an impact's energy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProbeContact {
    /// Body-frame direction from the centre of mass towards the plate (unit).
    pub direction: [f64; 3],
    /// Plate displacement beyond first touch at which the impact's energy is stored (m).
    pub overlap: f64,
    /// Summed normal stiffness dF/dδ of the touching spheres there (N/m).
    pub stiffness: f64,
    /// Spheres touching the plate there.
    pub spheres_touching: usize,
    /// Highest angular frequency (rad/s) of the body (translation and rotation) on the normal
    /// and tangential springs of its touching spheres.
    pub omega_max: f64,
    /// Equivalent contact duration C / omega_max (s); the Hertz contact time for one sphere
    /// without tangential springs.
    pub contact_time: f64,
}

/// Number of probe directions (a Fibonacci sphere).
pub const PROBE_DIRECTIONS: usize = 256;

/// C in t_c = C sqrt(m / k_max): the Hertz contact time (Eq 4 force, t_c = 2.868 (m^2/(R E*^2
/// v))^(1/5)) over sqrt(m / k_max), with k_max = 3/2 K δ_max^(1/2) the stiffness at the deepest
/// overlap δ_max = (5 m v^2 / 4K)^(2/5) and K = 4/3 E* sqrt(R); independent of m, R, E*, v.
pub fn hertz_time_per_stiffness() -> f64 {
    2.868 * (1.5 * 1.25f64.powf(0.2)).sqrt() * (4.0f64 / 3.0).powf(0.4)
}

/// Mindlin's tangential over Hertz's normal stiffness, 8 G* sqrt(R δ) / (2 E* sqrt(R δ)) (Eq 6
/// over Eq 4), for a seed of Poisson ratio `nu` on itself or on a rigid partner: 2(1-ν)/(2-ν).
pub fn tangential_ratio(nu: f64) -> f64 {
    2.0 * (1.0 - nu) / (2.0 - nu)
}

/// A sphere's gap to the plate at first touch, its radius and its centre.
type Gap = (f64, f64, [f64; 3]);

/// Energy stored (J) by spheres with plate gaps `gaps` (ascending) when the plate is pressed `d`
/// beyond first touch: Eq 4 integrated, W = 8/15 E* sqrt(r) δ^(5/2) per sphere.
fn plate_energy(gaps: &[Gap], d: f64, youngs_eff: f64) -> f64 {
    gaps.iter()
        .take_while(|g| g.0 < d)
        .map(|&(g, r, _)| 8.0 / 15.0 * youngs_eff * r.sqrt() * (d - g).powf(2.5))
        .sum()
}

/// Unit vectors completing unit `n` to an orthonormal frame.
fn tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = match n.x.abs() < 0.9 {
        true => Vector3::x(),
        false => Vector3::y(),
    };
    let t1 = n.cross(&helper).normalize();
    (t1, n.cross(&t1))
}

/// One sphere contact at the probe depth: contact point (body a's frame), unit normal (pushing a
/// away from its partner) and normal stiffness dF/dδ = 2 E* sqrt(r* δ) (Eq 4).
struct Spring {
    point: Vector3<f64>,
    normal: Vector3<f64>,
    stiffness: f64,
}

/// Highest angular frequency (rad/s) of `clump` on `springs`, with the normal and the two
/// tangential springs (`kt_ratio` times the normal one) at each contact: the largest eigenvalue
/// of M^(-1/2) (sum k J^T J) M^(-1/2) over the body's translation and rotation, J = [e, p x e].
/// With `partner` = (centre, rotation into a's frame) of a second copy of the clump, both
/// bodies move (12 degrees of freedom).
fn omega_max(
    clump: &ClumpModel,
    springs: &[Spring],
    kt_ratio: f64,
    partner: Option<(Vector3<f64>, Matrix3<f64>)>,
) -> f64 {
    let inertia = clump.principal_inertia;
    let scale = [
        clump.mass, clump.mass, clump.mass, inertia[0], inertia[1], inertia[2],
    ]
    .map(|x| 1.0 / x.sqrt());
    let dof = 6 * (1 + partner.is_some() as usize);
    let mut k = DMatrix::<f64>::zeros(dof, dof);
    let mut j = DVector::<f64>::zeros(dof);
    for sp in springs {
        let (t1, t2) = tangents(&sp.normal);
        for (e, ke) in [
            (sp.normal, sp.stiffness),
            (t1, kt_ratio * sp.stiffness),
            (t2, kt_ratio * sp.stiffness),
        ] {
            let lever = sp.point.cross(&e);
            for q in 0..3 {
                j[q] = e[q] * scale[q];
                j[3 + q] = lever[q] * scale[3 + q];
            }
            if let Some((centre, rot)) = partner {
                let lever_b = rot.transpose() * (sp.point - centre).cross(&e);
                for q in 0..3 {
                    j[6 + q] = -e[q] * scale[q];
                    j[9 + q] = -lever_b[q] * scale[3 + q];
                }
            }
            k.ger(ke, &j, &j, 1.0);
        }
    }
    SymmetricEigen::new(k).eigenvalues.max().max(0.0).sqrt()
}

/// A probe result from the depth found, the springs there and the body's highest frequency.
fn probe_result(
    direction: [f64; 3],
    overlap: f64,
    springs: &[Spring],
    omega_max: f64,
) -> ProbeContact {
    ProbeContact {
        direction,
        overlap,
        stiffness: springs.iter().map(|s| s.stiffness).sum(),
        spheres_touching: springs.len(),
        omega_max,
        contact_time: hertz_time_per_stiffness() / omega_max,
    }
}

/// The depth in (0, `hi`] at which `energy` (increasing from 0) reaches `target`, by bisection
/// after doubling `hi` until it is passed.
fn depth_for_energy(mut hi: f64, target: f64, energy: impl Fn(f64) -> f64) -> f64 {
    while energy(hi) < target {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        match energy(mid) < target {
            true => lo = mid,
            false => hi = mid,
        }
    }
    hi
}

/// The clump pressed onto a rigid plate of equivalent modulus `youngs_eff` (Pa) along body-frame
/// unit `direction` until it has stored the kinetic energy of its own mass at `speed` (m/s);
/// tangential springs are `kt_ratio` times the normal ones (`tangential_ratio`).
pub fn plate_contact(clump: &ClumpModel, probe: &Probe, direction: [f64; 3]) -> ProbeContact {
    let Probe {
        youngs_eff,
        kt_ratio,
        speed,
    } = *probe;
    let n = Vector3::from(direction);
    let reach = |s: &ClumpSphere| Vector3::from(s.center).dot(&n) + s.radius;
    let front = clump
        .surface_spheres()
        .map(reach)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut gaps: Vec<Gap> = clump
        .surface_spheres()
        .map(|s| (front - reach(s), s.radius, s.center))
        .collect();
    gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let target = 0.5 * clump.mass * speed * speed;
    let d = depth_for_energy(1e-3 * clump.min_radius(), target, |d| {
        plate_energy(&gaps, d, youngs_eff)
    });
    let springs: Vec<Spring> = gaps
        .iter()
        .take_while(|g| g.0 < d)
        .map(|&(g, r, c)| Spring {
            point: Vector3::from(c) + n * (r - 0.5 * (d - g)),
            normal: -n,
            stiffness: 2.0 * youngs_eff * (r * (d - g)).sqrt(),
        })
        .collect();
    probe_result(
        direction,
        d,
        &springs,
        omega_max(clump, &springs, kt_ratio, None),
    )
}

/// Two copies of the clump meeting face to face along body-frame unit `direction` of the first
/// (the second turned half a turn about a perpendicular axis, so the same surface meets itself),
/// pressed until the pair has stored the kinetic energy of the reduced mass m/2 at relative
/// `speed`; sphere pairs are Hertz contacts (Eq 4) of modulus `youngs_eff`.
pub fn pair_contact(
    clump: &ClumpModel,
    tree: &SphereTree,
    probe: &Probe,
    direction: [f64; 3],
) -> ProbeContact {
    let Probe {
        youngs_eff,
        kt_ratio,
        speed,
    } = *probe;
    let n = Vector3::from(direction);
    let (t1, _) = tangents(&n);
    let rot = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(t1), std::f64::consts::PI)
        .into_inner();
    let overlapping = |s: f64, skin: f64, out: &mut Vec<(u32, u32)>| {
        out.clear();
        tree.pairs_within(tree, &rot, &(n * s), skin, out);
    };
    let mut pairs = Vec::new();
    // first touch: the largest centre distance at which some sphere pair overlaps
    let (mut lo, mut hi) = (0.0, 2.0 * clump.bounding_radius());
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        overlapping(mid, 0.0, &mut pairs);
        match pairs.is_empty() {
            true => hi = mid,
            false => lo = mid,
        }
    }
    let touch = hi;
    let overlap = |i: u32, j: u32, d: f64| {
        let (ci, cj) = (tree.center(i), rot * tree.center(j) + n * (touch - d));
        (tree.radius(i) + tree.radius(j) - (ci - cj).norm(), ci, cj)
    };
    let target = 0.25 * clump.mass * speed * speed;
    let mut reach = clump.min_radius();
    overlapping(touch, reach, &mut pairs);
    let energy = |d: f64, pairs: &[(u32, u32)]| -> f64 {
        pairs
            .iter()
            .map(|&(i, j)| (overlap(i, j, d).0, reduced(tree.radius(i), tree.radius(j))))
            .filter(|(delta, _)| *delta > 0.0)
            .map(|(delta, r)| 8.0 / 15.0 * youngs_eff * r.sqrt() * delta.powf(2.5))
            .sum()
    };
    // pressing by d changes every pair distance by at most d: a list within `reach` at first
    // touch holds every pair touching at depths up to `reach`
    while energy(reach, &pairs) < target {
        reach *= 2.0;
        overlapping(touch, reach, &mut pairs);
    }
    let d = depth_for_energy(reach, target, |d| energy(d, &pairs));
    let springs: Vec<Spring> = pairs
        .iter()
        .filter_map(|&(i, j)| {
            let (delta, ci, cj) = overlap(i, j, d);
            let normal = (ci - cj).normalize();
            (delta > 0.0).then(|| Spring {
                point: ci - normal * (tree.radius(i) - 0.5 * delta),
                normal,
                stiffness: 2.0
                    * youngs_eff
                    * (reduced(tree.radius(i), tree.radius(j)) * delta).sqrt(),
            })
        })
        .collect();
    let partner = (n * (touch - d), rot);
    probe_result(
        direction,
        d,
        &springs,
        omega_max(clump, &springs, kt_ratio, Some(partner)),
    )
}

/// `n` unit directions spread evenly over the sphere (Fibonacci lattice), deterministic.
pub fn fibonacci_directions(n: usize) -> impl Iterator<Item = [f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5.0f64.sqrt());
    (0..n).map(move |i| {
        let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
        let rho = (1.0 - z * z).sqrt();
        let phi = golden * i as f64;
        [rho * phi.cos(), rho * phi.sin(), z]
    })
}

/// Probe directions: the six body axes and a Fibonacci sphere of `n`.
fn probe_directions(n: usize) -> impl Iterator<Item = [f64; 3]> {
    let axes = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    axes.into_iter().chain(fibonacci_directions(n))
}

/// The stiffest of `probes` (the shortest contact time).
fn stiffest(probes: impl Iterator<Item = ProbeContact>) -> ProbeContact {
    probes
        .min_by(|a, b| a.contact_time.total_cmp(&b.contact_time))
        .expect("at least one direction")
}

/// The stiffest plate contact of `clump` over `PROBE_DIRECTIONS` directions and the six body axes.
pub fn stiffest_plate_contact(clump: &ClumpModel, probe: &Probe) -> ProbeContact {
    stiffest(probe_directions(PROBE_DIRECTIONS).map(|d| plate_contact(clump, probe, d)))
}

/// The stiffest seed-seed contact of `clump` with itself over `PAIR_PROBE_DIRECTIONS` directions
/// and the six body axes.
pub fn stiffest_pair_contact(clump: &ClumpModel, probe: &Probe) -> ProbeContact {
    let (centers, radii): (Vec<Vector3<f64>>, Vec<f64>) = clump
        .surface_spheres()
        .map(|s| (Vector3::from(s.center), s.radius))
        .unzip();
    let tree = SphereTree::new(&centers, &radii);
    stiffest(probe_directions(PAIR_PROBE_DIRECTIONS).map(|d| pair_contact(clump, &tree, probe, d)))
}

/// Number of probe directions for the seed-seed probe (each a tree search and a 12x12 eigenproblem).
pub const PAIR_PROBE_DIRECTIONS: usize = 58;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::hertz_contact_time;

    #[test]
    fn one_sphere_gives_the_hertz_contact_time() {
        let c = ClumpModel::single_sphere(4.0e-3, 1390.0);
        let e = 1.0e7;
        let p = plate_contact(
            &c,
            &Probe {
                youngs_eff: e,
                kt_ratio: 0.0,
                speed: 2.0,
            },
            [0.0, 0.0, 1.0],
        );
        let t = hertz_contact_time(c.mass, 4.0e-3, e, 2.0);
        assert!(
            (p.contact_time / t - 1.0).abs() < 1e-9,
            "{} vs {t}",
            p.contact_time
        );
        // δ_max = (15 m v^2 / (16 E* sqrt(R)))^(2/5)
        let d = (15.0 * c.mass * 4.0 / (16.0 * e * 4.0e-3f64.sqrt())).powf(0.4);
        assert!((p.overlap / d - 1.0).abs() < 1e-9, "{} vs {d}", p.overlap);
        assert_eq!(p.spheres_touching, 1);
    }

    #[test]
    fn spheres_in_parallel_shorten_the_time() {
        // Four equal spheres side by side on the plate share the energy: each is compressed by
        // δ with 4 W1(δ) = m v^2/2, and the summed stiffness is 4 k1(δ). For Hertz that gives a
        // contact time 4^(-2/5) of one sphere carrying the whole mass.
        let r = 1.0e-3;
        let mut c = ClumpModel::single_sphere(r, 1390.0);
        c.spheres = [[-2.0, -2.0], [2.0, -2.0], [-2.0, 2.0], [2.0, 2.0]]
            .iter()
            .map(|[x, y]| crate::clump::model::ClumpSphere {
                center: [x * r, y * r, 0.0],
                radius: r,
                surface: true,
            })
            .collect();
        c.principal_inertia = [1e30; 3]; // translation only: the square's rocking is stiffer
        let p = plate_contact(
            &c,
            &Probe {
                youngs_eff: 1.0e7,
                kt_ratio: 0.0,
                speed: 2.0,
            },
            [0.0, 0.0, -1.0],
        );
        let one = hertz_contact_time(c.mass, r, 1.0e7, 2.0);
        assert_eq!(p.spheres_touching, 4);
        assert!(
            (p.contact_time / one - 4.0f64.powf(-0.4)).abs() < 1e-9,
            "{}",
            p.contact_time / one
        );
    }

    #[test]
    fn finer_shipped_clumps_are_stiffer_on_a_plate_and_on_each_other() {
        // Seed-steel E* of the paper's peanut (G 6 MPa, nu 0.4) on steel: ~1.9e7 Pa.
        let e = 1.9e7;
        let (mut last, mut last_pair) = (f64::INFINITY, f64::INFINITY);
        for n in [368, 1176, 9772] {
            let path = format!(
                "{}/assets/clumps/peanut-{n}.csv",
                env!("CARGO_MANIFEST_DIR")
            );
            let c = crate::clump::read_model(std::path::Path::new(&path), None).unwrap();
            let p = stiffest_plate_contact(
                &c,
                &Probe {
                    youngs_eff: e,
                    kt_ratio: tangential_ratio(0.4),
                    speed: 2.0,
                },
            );
            let normal_only = stiffest_plate_contact(
                &c,
                &Probe {
                    youngs_eff: e,
                    kt_ratio: 0.0,
                    speed: 2.0,
                },
            )
            .contact_time;
            let pair = stiffest_pair_contact(
                &c,
                &Probe {
                    youngs_eff: 0.5 * e,
                    kt_ratio: tangential_ratio(0.4),
                    speed: 2.0,
                },
            );
            println!(
                "  pair: {} sphere pairs, overlap {:.3} mm, t_c {:.3e} s",
                pair.spheres_touching,
                pair.overlap * 1e3,
                pair.contact_time
            );
            println!(
                "peanut-{n}: {} spheres touch, overlap {:.3} mm, k {:.3e} N/m, t_c {:.3e} s (normal springs only {:.3e} s), direction {:?}",
                p.spheres_touching,
                p.overlap * 1e3,
                p.stiffness,
                p.contact_time,
                normal_only,
                p.direction
            );
            assert!(
                p.contact_time < last,
                "peanut-{n}: {} not below {last}",
                p.contact_time
            );
            last = p.contact_time;
            assert!(
                pair.contact_time < last_pair,
                "peanut-{n} pair: {} not below {last_pair}",
                pair.contact_time
            );
            last_pair = pair.contact_time;
        }
    }

    #[test]
    fn tangential_spring_couples_sliding_and_rolling() {
        // One sphere on its tangential spring at the contact point, lever L = r - δ/2 from the
        // centre: the sliding-rolling mode has omega^2 = k_t (1/m + L^2/I), above the normal k/m.
        let r = 4.0e-3;
        let c = ClumpModel::single_sphere(r, 1390.0);
        let (e, ratio) = (1.0e7, tangential_ratio(0.4));
        let p = plate_contact(
            &c,
            &Probe {
                youngs_eff: e,
                kt_ratio: ratio,
                speed: 2.0,
            },
            [0.0, 0.0, 1.0],
        );
        let lever = r - 0.5 * p.overlap;
        let w2 = ratio * p.stiffness * (1.0 / c.mass + lever * lever / c.principal_inertia[0]);
        assert!(
            (p.omega_max / w2.sqrt() - 1.0).abs() < 1e-9,
            "{} vs {}",
            p.omega_max,
            w2.sqrt()
        );
    }

    #[test]
    fn two_spheres_give_the_hertz_contact_time_of_the_pair() {
        // Two equal spheres: reduced mass m/2 and radius R/2 (Eq 4), both bodies free.
        let r = 4.0e-3;
        let c = ClumpModel::single_sphere(r, 1390.0);
        let (centers, radii) = (vec![Vector3::zeros()], vec![r]);
        let tree = SphereTree::new(&centers, &radii);
        let p = pair_contact(
            &c,
            &tree,
            &Probe {
                youngs_eff: 1.0e7,
                kt_ratio: 0.0,
                speed: 2.0,
            },
            [0.0, 1.0, 0.0],
        );
        let t = hertz_contact_time(0.5 * c.mass, 0.5 * r, 1.0e7, 2.0);
        assert_eq!(p.spheres_touching, 1);
        assert!(
            (p.contact_time / t - 1.0).abs() < 1e-6,
            "{} vs {t}",
            p.contact_time
        );
    }
}
