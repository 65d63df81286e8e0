//! Pair-search benchmark (figures printed, never asserted): the sphere pairs within the skin of
//! two touching peanut clumps, found by traversing their sphere trees together (what a block
//! rebuild costs). Forty relative poses, each placed by bisection where the clumps overlap by
//! 0.1 mm; the skin is the preset's quarter of the smallest surface radius.
//!
//! `cargo bench --bench pair_search -- [--spheres 9772]`

use std::time::Instant;

use clumpdem::clump::peanut_model;
use clumpdem::contact::tree::SphereTree;
use clumpdem::Vec3;
use nalgebra::{Rotation3, Unit};

/// Overlap of the two clumps at each pose (m).
const OVERLAP: f64 = 0.1e-3;
/// Searches timed per pose.
const REPEATS: usize = 50;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let spheres = args
        .iter()
        .position(|a| a == "--spheres")
        .and_then(|k| args.get(k + 1))
        .map_or(9772, |v| v.parse().expect("--spheres: a sphere count"));
    let model = peanut_model(spheres).expect("shipped peanut model");
    let (centers, radii): (Vec<Vec3>, Vec<f64>) = model
        .surface_spheres()
        .map(|s| (Vec3::from(s.center), s.radius))
        .unzip();
    let skin = 0.25 * model.min_radius();
    let tree = SphereTree::new(&centers, &radii);
    let (mut found, mut ns) = (0, Vec::new());
    for k in 0..40 {
        let kf = k as f64;
        let axis = Unit::new_normalize(Vec3::new(0.3 + kf, 1.0, 0.2 * kf));
        let rot = *Rotation3::from_axis_angle(&axis, 0.37 * kf).matrix();
        let dir = Vec3::new(kf.cos(), (0.7 * kf).sin(), 0.3).normalize();
        let shift = dir * touching_distance(&tree, &rot, &dir);
        let mut out = Vec::new();
        let start = Instant::now();
        for _ in 0..REPEATS {
            out.clear();
            std::hint::black_box(tree.pairs_within(&tree, &rot, &shift, skin, &mut out));
        }
        let per_search = start.elapsed().as_secs_f64() / REPEATS as f64;
        found += out.len();
        ns.push(per_search * 1e9 / out.len() as f64);
    }
    ns.sort_by(f64::total_cmp);
    println!(
        "peanut-{spheres} ({} surface spheres): skin {:.1} um, {:.0} pairs found per search, \
         median {:.0} ns per found pair",
        centers.len(),
        skin * 1e6,
        found as f64 / 40.0,
        ns[ns.len() / 2]
    );
}

/// The centre distance along `dir` at which the clump and its copy turned by `rot` overlap by
/// `OVERLAP` (bisection).
fn touching_distance(tree: &SphereTree, rot: &nalgebra::Matrix3<f64>, dir: &Vec3) -> f64 {
    let (mut lo, mut hi) = (0.0, 0.05);
    let mut out = Vec::new();
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        out.clear();
        tree.pairs_within(tree, rot, &(dir * mid), -OVERLAP, &mut out);
        (lo, hi) = if out.is_empty() { (lo, mid) } else { (mid, hi) };
    }
    lo
}
