//! `clumpdem clump`: fill a seed shape with spheres, report fidelity and mass properties.

use anyhow::{bail, Context};
use clumpdem::clump::io::write_atomic;
use clumpdem::clump::peanut::{report_meta, PAPER_DENSITY};
use clumpdem::clump::{build_clump, picture, write_model, BuildOptions, FillOptions, MassSpec};
use clumpdem::error::check_positive;
use clumpdem::shape::{read_stl, Ellipsoid, MeshShape, ProfileBody, Shape};
use std::path::{Path, PathBuf};

use super::{at_least, outln};

/// Arguments of `clumpdem clump`.
#[derive(clap::Args)]
pub struct Args {
    /// Bounding box L,B,W in mm (for stl: optional, scales the mesh's x,y,z extents to it).
    #[arg(long, value_name = "L,B,W", allow_hyphen_values = true)]
    dims: Option<String>,
    /// Shape: `ellipsoid`, `peanut` or `stl:FILE` (STL coordinates in mm).
    #[arg(long, default_value = "peanut")]
    shape: String,
    /// Exact number of spheres (1 ..= 200000).
    #[arg(long, allow_negative_numbers = true, value_parser = at_least::<usize>(1))]
    spheres: usize,
    /// Density (kg/m^3); mass = density x union volume. Default 1390 (Table 1) when no --mass.
    #[arg(long, allow_negative_numbers = true)]
    density: Option<f64>,
    /// Measured mass of one seed (g); used alone, or with --scale-to-mass, it sets the mass.
    #[arg(long, allow_negative_numbers = true)]
    mass: Option<f64>,
    /// Scale the clump to --mass even when --density is given.
    #[arg(long)]
    scale_to_mass: bool,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    json: bool,
    /// Write the model file (CSV) here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write three orthographic views here (.png or .svg).
    #[arg(long)]
    picture: Option<PathBuf>,
    /// Seed of the initial shell sample.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = at_least::<u64>(0))]
    seed: u64,
    /// Shell spacing over shell radius, k = h/r (0.5 ..= 1.5).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    spacing_ratio: f64,
    /// Peanut end exponent m (2 = elliptic ends, larger = blunter).
    #[arg(long, default_value_t = 2.4, allow_negative_numbers = true)]
    end_exponent: f64,
    /// Peanut egg asymmetry e (0 = symmetric; blunt +x end, tapered -x end).
    #[arg(long, default_value_t = 0.15, allow_negative_numbers = true)]
    asymmetry: f64,
    /// Peanut cross-section exponent n (2 = ellipse, larger = flatter flanks).
    #[arg(long, default_value_t = 2.3, allow_negative_numbers = true)]
    flank_exponent: f64,
    /// Model name (default: <shape>-<spheres>).
    #[arg(long)]
    name: Option<String>,
}

/// `--dims L,B,W` (mm) in metres, each checked finite and positive.
fn dims_m(text: &str) -> anyhow::Result<[f64; 3]> {
    let d: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .ok()
        .filter(|v: &Vec<f64>| v.len() == 3)
        .with_context(|| format!("--dims `{text}`: expected three numbers L,B,W in mm"))?;
    for (k, x) in ["L", "B", "W"].iter().zip(&d) {
        check_positive(&format!("--dims {k} (mm)"), *x)?;
    }
    Ok([d[0] * 1e-3, d[1] * 1e-3, d[2] * 1e-3])
}

/// The shape named by the arguments.
fn make_shape(a: &Args) -> anyhow::Result<(Box<dyn Shape>, String)> {
    let dims = a.dims.as_deref().map(dims_m).transpose()?;
    if let Some(file) = a.shape.strip_prefix("stl:") {
        let mut s = read_stl(Path::new(file), 1e-3)?;
        if let Some(d) = dims {
            let e = s.aabb().extents();
            let c = s.aabb().center();
            s.map_vertices(|v| {
                let p = v - c;
                clumpdem::Vec3::new(p.x * d[0] / e.x, p.y * d[1] / e.y, p.z * d[2] / e.z)
            });
        }
        let stem = Path::new(file)
            .file_stem()
            .map(|x| x.to_string_lossy().to_string());
        let label = format!("stl {file}");
        return Ok((
            Box::new(MeshShape::new(s, label)?),
            stem.unwrap_or("stl".into()),
        ));
    }
    let Some([l, b, w]) = dims else {
        bail!("--dims L,B,W (mm) is required for --shape {}", a.shape);
    };
    match a.shape.as_str() {
        "ellipsoid" => Ok((Box::new(Ellipsoid::from_dims(l, b, w)?), "ellipsoid".into())),
        "peanut" => {
            let p = ProfileBody {
                end_exponent: a.end_exponent,
                asymmetry: a.asymmetry,
                flank_exponent: a.flank_exponent,
                ..ProfileBody::peanut(l, b, w)
            };
            Ok((Box::new(p.to_shape()?), "peanut".into()))
        }
        other => bail!("unknown --shape `{other}`: use ellipsoid, peanut or stl:FILE"),
    }
}

/// Run `clumpdem clump`.
pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(p) = &a.picture {
        let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
        if ext != "png" && ext != "svg" {
            bail!(
                "--picture {}: the file must end in .png or .svg",
                p.display()
            );
        }
    }
    for p in a.out.iter().chain(&a.picture) {
        let dir = p.parent().filter(|d| !d.as_os_str().is_empty());
        if let Some(d) = dir.filter(|d| !d.is_dir()) {
            bail!("{}: folder {} does not exist", p.display(), d.display());
        }
    }
    let (shape, kind) = make_shape(&a)?;
    let mass = MassSpec {
        density: a.density.or((a.mass.is_none()).then_some(PAPER_DENSITY)),
        measured_mass: a.mass.map(|g| g * 1e-3),
        scale_to_measured: a.scale_to_mass,
    };
    let opts = BuildOptions {
        name: a.name.clone().unwrap_or(format!("{kind}-{}", a.spheres)),
        fill: FillOptions {
            seed: a.seed,
            spacing_ratio: a.spacing_ratio,
            ..FillOptions::new(a.spheres)
        },
        mass,
    };
    let built = build_clump(shape.as_ref(), &opts)?;
    if let Some(out) = &a.out {
        write_model(out, &built.model, &report_meta(&built.report))
            .with_context(|| format!("writing --out {}", out.display()))?;
    }
    if let Some(p) = &a.picture {
        let bytes = if p.extension().and_then(|e| e.to_str()) == Some("svg") {
            picture::render_svg(&built.model).into_bytes()
        } else {
            picture::render_png(&built.model, 480)?
        };
        write_atomic(p, &bytes).with_context(|| format!("writing --picture {}", p.display()))?;
    }
    let r = &built.report;
    if a.json {
        outln!("{}", serde_json::to_string(r)?);
        return Ok(());
    }
    outln!("{} ({})", r.name, r.shape);
    outln!("  method: {}", r.method);
    outln!(
        "  spheres {} (surface {}), radii {:.4}-{:.4} mm",
        r.spheres,
        r.surface_spheres,
        r.radius_min_mm,
        r.radius_max_mm
    );
    outln!(
        "  volume {:.2} mm3 vs shape {:.2} mm3 ({:+.2} %)",
        r.volume_m3 * 1e9,
        r.shape_volume_m3 * 1e9,
        r.volume_error_pct
    );
    outln!(
        "  surface deviation max {:.4} mm ({:.2} % W), mean {:.4} mm ({:.2} % W)",
        r.max_surface_deviation_mm,
        r.max_surface_deviation_pct_w,
        r.mean_surface_deviation_mm,
        r.mean_surface_deviation_pct_w
    );
    outln!(
        "  mass {:.4} g ({}), principal inertia {:.4e} {:.4e} {:.4e} kg m2",
        r.mass_kg * 1e3,
        r.mass_basis,
        r.inertia_kg_m2[0],
        r.inertia_kg_m2[1],
        r.inertia_kg_m2[2]
    );
    for w in &r.warnings {
        outln!("  warning: {w}");
    }
    Ok(())
}
