//! Weighted linear least squares in two parameters, y ≈ p₀ g₀ + p₁ g₁, solved by the normal
//! equations (2×2, closed form). Used for the Bagnold profile and Beverloo's linearised errors.

use grains::error::EngineError;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearFit {
    pub values: [f64; 2],
    /// Standard errors scaled by sqrt(χ²_red) (as the nonlinear fits).
    pub errors: [f64; 2],
    /// Standard errors from the given sigmas alone.
    pub errors_unscaled: [f64; 2],
    pub chi2_reduced: f64,
}

/// Rows are (basis [g₀, g₁], y, σ).
pub fn fit_linear(rows: &[([f64; 2], f64, f64)]) -> Result<LinearFit, EngineError> {
    if rows.len() < 3 {
        return Err(EngineError::Analysis(format!(
            "a two-parameter fit needs at least 3 points, got {}",
            rows.len()
        )));
    }
    let (mut a00, mut a01, mut a11, mut b0, mut b1) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (g, y, s) in rows {
        let w = 1.0 / (s * s);
        a00 += w * g[0] * g[0];
        a01 += w * g[0] * g[1];
        a11 += w * g[1] * g[1];
        b0 += w * g[0] * y;
        b1 += w * g[1] * y;
    }
    let det = a00 * a11 - a01 * a01;
    if !(det.is_finite() && det.abs() > 1e-12 * (a00 * a11).abs()) {
        return Err(EngineError::Analysis(
            "the fit's basis functions are degenerate on these points".into(),
        ));
    }
    let p = [(a11 * b0 - a01 * b1) / det, (a00 * b1 - a01 * b0) / det];
    let chi2: f64 = rows
        .iter()
        .map(|(g, y, s)| {
            let r = (y - p[0] * g[0] - p[1] * g[1]) / s;
            r * r
        })
        .sum();
    let chi2_reduced = chi2 / (rows.len() - 2) as f64;
    let unscaled = [(a11 / det).sqrt(), (a00 / det).sqrt()];
    let scale = chi2_reduced.sqrt();
    Ok(LinearFit {
        values: p,
        errors: [unscaled[0] * scale, unscaled[1] * scale],
        errors_unscaled: unscaled,
        chi2_reduced,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_line_exactly_and_scales_errors_by_chi2() {
        let rows: Vec<([f64; 2], f64, f64)> = (0..10)
            .map(|k| {
                let x = k as f64;
                ([1.0, x], 2.0 + 0.5 * x, 0.1)
            })
            .collect();
        let f = fit_linear(&rows).unwrap();
        assert!((f.values[0] - 2.0).abs() < 1e-12 && (f.values[1] - 0.5).abs() < 1e-12);
        assert!(f.chi2_reduced < 1e-20 && f.errors[0] < 1e-9);
        // Unweighted slope error of a straight line: σ / sqrt(Σ (x − x̄)²).
        let sxx: f64 = (0..10).map(|k| (k as f64 - 4.5) * (k as f64 - 4.5)).sum();
        assert!((f.errors_unscaled[1] - 0.1 / sxx.sqrt()).abs() < 1e-12);
    }
}
