//! One verdict from many tests of one comparison: Holm's step-down, which keeps the family-wise
//! error rate whatever the correlation between the tests (quantities of one case share its
//! noise, so neither a χ² of independent rows nor a count of single-test failures would).

/// Holm's step-down over the rows' p-values.
#[derive(Clone, Debug, PartialEq)]
pub struct JointTest {
    pub alpha: f64,
    /// Holm-adjusted p-value of each row, in row order.
    pub adjusted: Vec<f64>,
    /// Rows whose adjusted p-value is below `alpha`.
    pub rejected: Vec<usize>,
}

/// Holm's adjusted p-values: sorted ascending, p_(j) × (m − j) (j from 0), made monotone and
/// capped at 1; a row is rejected when its adjusted value is below `alpha`.
pub fn holm(p: &[f64], alpha: f64) -> JointTest {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
    let mut adjusted = vec![1.0; m];
    let mut running: f64 = 0.0;
    for (j, &i) in order.iter().enumerate() {
        let value = if p[i].is_finite() {
            (p[i] * (m - j) as f64).min(1.0)
        } else {
            1.0
        };
        running = running.max(value);
        adjusted[i] = running;
    }
    let rejected = (0..m).filter(|&i| adjusted[i] < alpha).collect();
    JointTest {
        alpha,
        adjusted,
        rejected,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holm_rejects_only_what_survives_the_step_down() {
        // m = 4: sorted 0.001·4 = 0.004, 0.02·3 = 0.06 (stop), ...
        let t = holm(&[0.02, 0.5, 0.001, 0.04], 0.05);
        assert_eq!(t.rejected, vec![2]);
        assert!((t.adjusted[2] - 0.004).abs() < 1e-12);
        assert!((t.adjusted[0] - 0.06).abs() < 1e-12);
        // Monotone: 0.04·2 = 0.08 stays above the 0.06 before it; 0.5·1 = 0.5.
        assert!((t.adjusted[3] - 0.08).abs() < 1e-12);
        assert!((t.adjusted[1] - 0.5).abs() < 1e-12);
    }
}
