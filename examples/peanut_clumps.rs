//! Build the five peanut clump models of the paper (Fig. 5), write them to
//! `assets/clumps/peanut-<N>.csv` and their pictures to `docs/img/peanut-<N>.png`, and rewrite
//! the fidelity table in `docs/clumps.md`.
//!
//! Run from the crate root: `cargo run --release --example peanut_clumps`
//! (`-- --no-write` only prints the table).

use clumpdem::clump::peanut::{build_peanut, report_meta, PAPER_COUNTS};
use clumpdem::clump::{io::write_atomic, write_model, ClumpReport};
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let write = !std::env::args().any(|a| a == "--no-write");
    let mut reports = Vec::new();
    for n in PAPER_COUNTS {
        let b = build_peanut(n)?;
        eprintln!("peanut-{n}: {:.1} s", b.report.build_seconds);
        if write {
            write_model(
                Path::new(&format!("assets/clumps/peanut-{n}.csv")),
                &b.model,
                &report_meta(&b.report),
            )?;
            let png = clumpdem::clump::picture::render_png(&b.model, 360)?;
            write_atomic(Path::new(&format!("docs/img/peanut-{n}.png")), &png)?;
        }
        reports.push(b.report);
    }
    let table = table(&reports);
    println!("{table}");
    if write {
        splice_table(Path::new("docs/clumps.md"), &table)?;
    }
    Ok(())
}

/// The markdown table of the five models.
fn table(rs: &[ClumpReport]) -> String {
    let mut s = String::from(
        "| model | spheres | surface | shell r (mm) | radii (mm) | volume error | max dev (mm / % W) | \
         mean dev (mm / % W) | mass (g) | I_x, I_y, I_z (kg m² ×1e-9) | build (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rs {
        let i = r.inertia_kg_m2.map(|x| x * 1e9);
        s.push_str(&format!(
            "| {} | {} | {} | {:.3} | {:.3}–{:.3} | {:+.2} % | {:.3} / {:.2} % | {:.4} / {:.2} % | {:.4} | {:.3}, {:.3}, {:.3} | {:.1} |\n",
            r.name,
            r.spheres,
            r.surface_spheres,
            r.shell_radius_mm,
            r.radius_min_mm,
            r.radius_max_mm,
            r.volume_error_pct,
            r.max_surface_deviation_mm,
            r.max_surface_deviation_pct_w,
            r.mean_surface_deviation_mm,
            r.mean_surface_deviation_pct_w,
            r.mass_kg * 1e3,
            i[0],
            i[1],
            i[2],
            r.build_seconds
        ));
    }
    s
}

/// Replace the text between the table markers of `path` (appends markers if missing).
fn splice_table(path: &Path, table: &str) -> anyhow::Result<()> {
    let (b, e) = ("<!-- peanut-table:begin -->", "<!-- peanut-table:end -->");
    let doc = std::fs::read_to_string(path).unwrap_or_default();
    let new = match (doc.find(b), doc.find(e)) {
        (Some(i), Some(j)) if i < j => format!("{}{b}\n{table}{}", &doc[..i], &doc[j..]),
        _ => format!("{doc}\n{b}\n{table}{e}\n"),
    };
    write_atomic(path, new.as_bytes())?;
    Ok(())
}
