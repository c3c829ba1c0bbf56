//! `grains fit FIELDS.csv... --out fits.json`: μ(I) and φ(I) fitted to the kept cells of one or
//! more fields files, with parameter errors and the reduced chi-square.

use crate::error::{CliError, CliResult};
use crate::files;
use clap::Args;
use grains_study::reproduce::analysis::fit_laws;
use grains_study::rheology::Point;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct FitArgs {
    /// fields.csv files (from `grains fields`); only their kept cells are fitted.
    fields: Vec<PathBuf>,
    /// Output JSON with the fitted parameters, errors and reduced chi-square.
    #[arg(long)]
    out: PathBuf,
}

/// (I, μ, σ_μ, φ, σ_φ, σ_I) of every kept row.
fn read_points(path: &Path) -> CliResult<Vec<[f64; 6]>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))?;
    // A fields.csv of a kernel other than the default begins with `# kernel=…`.
    let mut lines = text.lines().skip_while(|l| l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            CliError::BadInput(format!(
                "{}: no `{name}` column (not a grains fields.csv)",
                path.display()
            ))
        })
    };
    let (keep, i, i_e, mu, mu_e, phi, phi_e) = (
        col("keep")?,
        col("inertial")?,
        col("inertial_err")?,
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
            out.push([
                num(i)?,
                num(mu)?,
                num(mu_e)?,
                num(phi)?,
                num(phi_e)?,
                num(i_e)?,
            ]);
        }
    }
    Ok(out)
}

pub fn run(a: FitArgs) -> CliResult<()> {
    let (fields, out) = (&a.fields, a.out.as_path());
    let mut rows = Vec::new();
    for f in fields {
        rows.extend(read_points(f)?);
    }
    // Rows are (I, μ, σ_μ, φ, σ_φ, σ_I): the points of a law are (I, value k, error k + 1),
    // fitted by the reproduction's own policy (`fit_laws`: effective variance, median error
    // for a missing one).
    let against_i = |k: usize| -> Vec<Point> {
        rows.iter()
            .map(|r| Point {
                x: r[0],
                y: r[k],
                sigma: r[k + 1],
                sigma_x: r[5],
            })
            .collect()
    };
    let (mu, phi) = fit_laws(against_i(1), against_i(3));
    // Fit both laws; too few points is bad input (exit 2) for both. A law that does not
    // converge is reported in the JSON and makes the command fail (exit 1) after writing it.
    let results = [("mu_of_i", mu), ("phi_of_i", phi)];
    if let Some((_, Err(e))) = results
        .iter()
        .find(|(_, r)| matches!(r, Err(e) if e.is_bad_input()))
    {
        return Err(CliError::BadInput(e.to_string()));
    }
    let mut report = serde_json::json!({
        "sources": fields.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "note": "effective variance with the errors in I; a missing error takes the median of the others; parameter errors scaled by sqrt(chi2_reduced)",
    });
    let mut failures = Vec::new();
    for (key, r) in &results {
        match r {
            Ok(f) => {
                report[*key] = serde_json::to_value(f).expect("json");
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
            Err(e) => {
                report[*key] = serde_json::json!({ "error": e.to_string() });
                failures.push(e.to_string());
            }
        }
    }
    files::write_atomic(
        out,
        (serde_json::to_string_pretty(&report).expect("json") + "\n").as_bytes(),
    )?;
    if failures.is_empty() {
        Ok(())
    } else {
        Err(CliError::Failure(failures.join("; ")))
    }
}
