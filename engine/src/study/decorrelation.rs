//! How long a steady flow takes to forget its configuration: the time series of a run's bulk
//! observables (kinetic energy per grain, mean velocity) and of its grains' heights, reduced to
//! decorrelation times. A replica branched from a steady "mother" state is independent of it
//! once both have decayed (issue 18): the bulk observables' integrated autocorrelation time
//! says how far apart in time two samples must be to count twice; the grains' heights (y is
//! not periodic, and a grain changes height only by mixing) say when a configuration is new.

/// Normalised autocorrelation of a series at lags 0..=max_lag (the mean removed; 1 at lag 0;
/// empty for a constant or too short series).
pub fn autocorrelation(series: &[f64], max_lag: usize) -> Vec<f64> {
    let n = series.len();
    if n < 2 {
        return Vec::new();
    }
    let mean = series.iter().sum::<f64>() / n as f64;
    let dev: Vec<f64> = series.iter().map(|x| x - mean).collect();
    let var = dev.iter().map(|d| d * d).sum::<f64>();
    if var <= 0.0 {
        return Vec::new();
    }
    (0..=max_lag.min(n - 1))
        .map(|lag| {
            dev[..n - lag]
                .iter()
                .zip(&dev[lag..])
                .map(|(a, b)| a * b)
                .sum::<f64>()
                / var
        })
        .collect()
}

/// The integrated autocorrelation time of samples `dt` apart: dt (1/2 + Σ ρ(k)), summed up to
/// the first lag where ρ is no longer positive (the initial-positive-sequence cut: the tail
/// beyond it is noise). A series of independent samples has τ = dt/2; NaN without an ACF.
pub fn integrated_time(acf: &[f64], dt: f64) -> f64 {
    if acf.is_empty() {
        return f64::NAN;
    }
    let tail: f64 = acf[1..].iter().take_while(|&&r| r > 0.0).sum();
    dt * (0.5 + tail)
}

/// Pearson correlation of the grains' heights now with their heights at the start (same grain
/// order); 1 for an unchanged configuration, ~0 for a mixed one.
pub fn height_correlation(start: &[f64], now: &[f64]) -> f64 {
    let n = start.len().min(now.len());
    if n < 2 {
        return f64::NAN;
    }
    let mean = |v: &[f64]| v[..n].iter().sum::<f64>() / n as f64;
    let (ma, mb) = (mean(start), mean(now));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (a, b) in start[..n].iter().zip(&now[..n]) {
        let (da, db) = (a - ma, b - mb);
        sab += da * db;
        saa += da * da;
        sbb += db * db;
    }
    sab / (saa * sbb).sqrt()
}

/// The first time at which a decaying correlation falls below 1/e, interpolated linearly
/// between samples; None if it never does within the series.
pub fn decay_time(times: &[f64], correlation: &[f64]) -> Option<f64> {
    let level = libm::exp(-1.0);
    let k = correlation.iter().position(|&c| c < level)?;
    if k == 0 {
        return Some(times[0]);
    }
    let (t0, t1, c0, c1) = (times[k - 1], times[k], correlation[k - 1], correlation[k]);
    Some(t0 + (t1 - t0) * (c0 - level) / (c0 - c1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// An AR(1) series x_{k+1} = a x_k + noise has ρ(k) = a^k and τ = dt (1/2 + a/(1 − a)).
    #[test]
    fn the_integrated_time_of_an_ar1_series_is_its_closed_form() {
        let a: f64 = 0.8;
        let mut rng = Rng::new(3, 9);
        let mut x = 0.0;
        let series: Vec<f64> = (0..200_000)
            .map(|_| {
                x = a * x + rng.range(-1.0, 1.0);
                x
            })
            .collect();
        let acf = autocorrelation(&series, 200);
        assert!((acf[1] - a).abs() < 0.01 && (acf[3] - a * a * a).abs() < 0.02);
        let tau = integrated_time(&acf, 0.1);
        let exact = 0.1 * (0.5 + a / (1.0 - a));
        assert!(
            (tau - exact).abs() < 0.05 * exact,
            "τ = {tau}, exact {exact}"
        );
        // Independent samples: τ = dt / 2 (within the noise of the cut).
        let white: Vec<f64> = (0..100_000).map(|_| rng.range(-1.0, 1.0)).collect();
        let t = integrated_time(&autocorrelation(&white, 50), 1.0);
        assert!((t - 0.5).abs() < 0.05, "{t}");
    }

    #[test]
    fn heights_correlate_fully_with_themselves_and_not_with_a_shuffle() {
        let start: Vec<f64> = (0..1000).map(|k| (k % 37) as f64).collect();
        assert!((height_correlation(&start, &start) - 1.0).abs() < 1e-12);
        let shifted: Vec<f64> = start.iter().map(|y| y + 5.0).collect();
        assert!((height_correlation(&start, &shifted) - 1.0).abs() < 1e-12);
        let mut rng = Rng::new(1, 2);
        let mixed: Vec<f64> = (0..1000).map(|_| rng.range(0.0, 37.0)).collect();
        assert!(height_correlation(&start, &mixed).abs() < 0.1);
    }

    #[test]
    fn the_decay_time_is_where_the_correlation_crosses_one_over_e() {
        let times: Vec<f64> = (0..100).map(|k| k as f64 * 0.5).collect();
        let corr: Vec<f64> = times.iter().map(|t| libm::exp(-t / 7.0)).collect();
        let t = decay_time(&times, &corr).unwrap();
        assert!((t - 7.0).abs() < 0.05, "{t}");
        assert_eq!(decay_time(&times, &vec![1.0; 100]), None);
    }
}
