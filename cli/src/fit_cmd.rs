//! `grains fit FIELDS.csv... --out fits.json`: μ(I) and φ(I) fitted to the kept cells of one or
//! more fields files, with parameter errors and the reduced chi-square.

use crate::error::{CliError, CliResult};
use crate::files;
use grains::rheology::{fit_mu_of_i, fit_phi_of_i, Point};
use std::path::{Path, PathBuf};

/// (I, μ, σ_μ, φ, σ_φ) of every kept row.
fn read_points(path: &Path) -> CliResult<Vec<[f64; 5]>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            CliError::BadInput(format!(
                "{}: no `{name}` column (not a grains fields.csv)",
                path.display()
            ))
        })
    };
    let (keep, i, mu, mu_e, phi, phi_e) = (
        col("keep")?,
        col("inertial")?,
        col("mu")?,
        col("mu_err")?,
        col("phi")?,
        col("phi_err")?,
    );
    let mut out = Vec::new();
    for (n, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| -> CliResult<f64> {
            f.get(k).and_then(|s| s.parse::<f64>().ok()).ok_or_else(|| {
                CliError::BadInput(format!(
                    "{}:{}: column {} is not a number",
                    path.display(),
                    n + 2,
                    header[k]
                ))
            })
        };
        if num(keep)? == 1.0 {
            out.push([num(i)?, num(mu)?, num(mu_e)?, num(phi)?, num(phi_e)?]);
        }
    }
    Ok(out)
}

pub fn run(fields: &[PathBuf], out: &Path) -> CliResult<()> {
    let mut rows = Vec::new();
    for f in fields {
        rows.extend(read_points(f)?);
    }
    let mu: Vec<Point> = rows
        .iter()
        .map(|r| Point {
            x: r[0],
            y: r[1],
            sigma: r[2],
        })
        .collect();
    let phi: Vec<Point> = rows
        .iter()
        .map(|r| Point {
            x: r[0],
            y: r[3],
            sigma: r[4],
        })
        .collect();
    let mu_fit = fit_mu_of_i(&mu)?;
    let phi_fit = fit_phi_of_i(&phi)?;
    let report = serde_json::json!({
        "sources": fields.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "mu_of_i": mu_fit,
        "phi_of_i": phi_fit,
        "note": "parameter errors scaled by sqrt(chi2_reduced); errors in I not propagated",
    });
    files::write_atomic(
        out,
        (serde_json::to_string_pretty(&report).expect("json") + "\n").as_bytes(),
    )?;
    for f in [&mu_fit, &phi_fit] {
        let params: Vec<String> = (0..3)
            .map(|k| format!("{} = {:.4} ± {:.4}", f.names[k], f.values[k], f.errors[k]))
            .collect();
        println!(
            "{}: {} (chi2_red {:.2}, {} points)",
            f.model,
            params.join(", "),
            f.chi2_reduced,
            f.points
        );
    }
    Ok(())
}
