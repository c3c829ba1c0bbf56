//! The one sample statistic the analysis and the steady tests share: the mean of a set of
//! values and its standard error (sample standard deviation / √n), summed in the values'
//! order so the same values give the same bits wherever they are reduced.

/// Mean and standard error of the mean of `xs` (at least two values; with one the error is
/// NaN, with none both are).
pub fn mean_and_standard_error(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_standard_error_of_one_two_three_is_one_over_root_three() {
        let (m, e) = mean_and_standard_error(&[1.0, 2.0, 3.0]);
        assert_eq!(m, 2.0);
        assert_eq!(e, (1.0f64 / 3.0).sqrt());
        assert!(mean_and_standard_error(&[1.0]).1.is_nan());
    }
}
