//! Clump model files: CSV rows `x,y,z,r,surface` in metres (body frame) after `#` header lines
//! `# key: value` carrying the name, mass, principal inertia, count, shape and method.

use super::fidelity::surface_flags;
use super::mass::{principal_model, MassBasis};
use super::{build::MASS_COLUMNS, ClumpModel, ClumpSphere};
use crate::error::{check_positive, Error, Result};
use std::path::Path;

/// First header line of a model file.
pub const MAGIC: &str = "# clumpdem clump model v1";

/// The file text of `model`, with extra `# key: value` header lines from `meta`.
pub fn model_to_csv(model: &ClumpModel, meta: &[(String, String)]) -> String {
    let mut s = String::with_capacity(64 * model.spheres.len() + 1024);
    let [ix, iy, iz] = model.principal_inertia;
    let mut line = |k: &str, v: &str| s.push_str(&format!("# {k}: {v}\n"));
    line("name", &model.name);
    line(
        "frame",
        "metres and kilograms; origin at the centre of mass, axes principal (I_x <= I_y <= I_z)",
    );
    line("spheres", &model.spheres.len().to_string());
    let ns = model.spheres.iter().filter(|s| s.surface).count();
    line("surface_spheres", &ns.to_string());
    line("mass_kg", &format!("{:e}", model.mass));
    line("principal_inertia_kg_m2", &format!("{ix:e},{iy:e},{iz:e}"));
    for (k, v) in meta {
        line(k, &v.replace('\n', " "));
    }
    let mut s = format!("{MAGIC}\n{s}x,y,z,r,surface\n");
    for p in &model.spheres {
        let [x, y, z] = p.center;
        s.push_str(&format!(
            "{x:e},{y:e},{z:e},{:e},{}\n",
            p.radius,
            u8::from(p.surface)
        ));
    }
    s
}

/// Write `bytes` to `path` through a temporary file in the same folder and a rename, so a
/// failure leaves nothing half-written.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let file = path
        .file_name()
        .ok_or_else(|| Error::invalid(format!("{}: not a file path", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.tmp{}",
        file.to_string_lossy(),
        std::process::id()
    ));
    let res = std::fs::write(&tmp, bytes).and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// Write a model file atomically.
pub fn write_model(path: &Path, model: &ClumpModel, meta: &[(String, String)]) -> Result<()> {
    write_atomic(path, model_to_csv(model, meta).as_bytes())
}

/// Header `# key: value` pairs of a model file, in order.
pub fn header_fields(text: &str) -> Vec<(String, String)> {
    text.lines()
        .filter_map(|l| l.strip_prefix('#'))
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect()
}

/// Parse a model file. A complete file (flags, mass and inertia) is taken as written; a plain
/// `x,y,z,r` file gets surface flags computed and its mass properties integrated with
/// `density` (or the header's `density_kg_m3`), and is moved to the principal frame.
pub fn parse_model(text: &str, fallback_name: &str, density: Option<f64>) -> Result<ClumpModel> {
    let head = header_fields(text);
    let get = |k: &str| {
        head.iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.as_str())
    };
    let num = |k: &str, v: &str| -> Result<f64> {
        v.trim()
            .parse::<f64>()
            .map_err(|_| Error::invalid(format!("header `{k}`: `{v}` is not a number")))
    };
    let mut spheres = Vec::new();
    let mut flagged = 0usize;
    let mut rows = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut first = true;
    for record in rows.records() {
        let record = record.map_err(|e| Error::invalid(format!("not CSV: {e}")))?;
        let ln = record.position().map_or(0, |p| p.line());
        let f: Vec<&str> = record.iter().collect();
        if f.iter().all(|c| c.is_empty()) {
            continue;
        }
        let is_column_row = first && f[0].parse::<f64>().is_err();
        first = false;
        if is_column_row {
            continue;
        }
        let line = f.join(",");
        let bad = |what: &str| Error::invalid(format!("line {ln}: {what}: `{line}`"));
        if f.len() != 4 && f.len() != 5 {
            return Err(bad("expected x,y,z,r or x,y,z,r,surface"));
        }
        let v: Vec<f64> = f[..4]
            .iter()
            .map(|x| x.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad("not a number"))?;
        if !v.iter().all(|x| x.is_finite()) || v[3] <= 0.0 {
            return Err(bad("coordinates must be finite and the radius positive"));
        }
        let surface = match f.get(4) {
            None => true,
            Some(&("1" | "true")) => {
                flagged += 1;
                true
            }
            Some(&("0" | "false")) => {
                flagged += 1;
                false
            }
            Some(_) => return Err(bad("surface flag must be 0/1 or true/false")),
        };
        spheres.push(ClumpSphere {
            center: [v[0], v[1], v[2]],
            radius: v[3],
            surface,
        });
    }
    if spheres.is_empty() {
        return Err(Error::invalid("no spheres in the model file"));
    }
    if flagged != 0 && flagged != spheres.len() {
        return Err(Error::invalid(
            "some rows have a surface flag and some do not",
        ));
    }
    if let Some(n) = get("spheres") {
        if num("spheres", n)? as usize != spheres.len() {
            return Err(Error::invalid(format!(
                "header says {n} spheres but the file has {}",
                spheres.len()
            )));
        }
    }
    let name = get("name").unwrap_or(fallback_name).to_string();
    if let (true, Some(m), Some(i)) = (flagged > 0, get("mass_kg"), get("principal_inertia_kg_m2"))
    {
        let iv: Vec<f64> = i
            .split(',')
            .map(|x| num("principal_inertia_kg_m2", x))
            .collect::<Result<_>>()?;
        if iv.len() != 3 {
            return Err(Error::invalid(
                "header `principal_inertia_kg_m2` needs three values",
            ));
        }
        let mass = num("mass_kg", m)?;
        check_positive("mass_kg", mass)?;
        return Ok(ClumpModel {
            name,
            spheres,
            mass,
            principal_inertia: [iv[0], iv[1], iv[2]],
        });
    }
    let rho = match (density, get("density_kg_m3")) {
        (Some(r), _) => r,
        (None, Some(v)) => num("density_kg_m3", v)?,
        (None, None) => {
            return Err(Error::invalid(
                "the model file has no mass properties: give a density",
            ))
        }
    };
    if flagged == 0 {
        let flags = surface_flags(&spheres);
        spheres
            .iter_mut()
            .zip(flags)
            .for_each(|(s, f)| s.surface = f);
    }
    Ok(principal_model(&name, &spheres, MassBasis::Density(rho), MASS_COLUMNS)?.0)
}

/// Read a model file (see [`parse_model`]); the name defaults to the file stem.
pub fn read_model(path: &Path, density: Option<f64>) -> Result<ClumpModel> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::file("clump file", path, e))?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    parse_model(&text, &stem, density)
        .map_err(|e| Error::invalid(format!("{}: {e}", path.display())))
}
