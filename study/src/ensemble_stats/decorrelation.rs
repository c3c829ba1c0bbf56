//! How long a steady flow takes to forget its configuration: the time series of a run's bulk
//! observables (kinetic energy per grain, mean velocity) and of its grains' heights, reduced to
//! decorrelation times. A replica branched from a steady "mother" state is independent of it
//! once both have decayed (issue 18): the bulk observables' integrated autocorrelation time
//! says how far apart in time two samples must be to count twice; the grains' heights (y is
//! not periodic, and a grain changes height only by mixing) say when a configuration is new.

use grains::stats::mean_and_standard_error;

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

/// The fewest blocks a blocking estimate uses: with fewer, the variance of the block means is
/// too noisy (relative error √(2/(m − 1)), 0.25 at 32) to tell a plateau from a rise.
pub const MIN_BLOCKS: usize = 32;

/// How much the blocking estimate may still grow over its last two doublings of the block (a
/// fourfold block) and count as a plateau. A mode much slower than the largest block makes τ(b)
/// grow in proportion to b (a ratio near 4); a converged curve stays flat within its noise
/// (≈ 0.3 at 32 blocks). Conservative by choice, as missing a slow mode is the costly error: on
/// synthetic series a run 1.5 times a slow mode's τ never passed (0 of 200), white noise and
/// AR(1) runs 44 000 τ long passed 198 and 199 of 200, and a run 300 times its slowest τ 17
/// of 40 (τ(b) approaches τ only as 1 − τ/b).
pub const PLATEAU_RATIO: f64 = 1.5;

/// The blocking estimate of the integrated time (Flyvbjerg & Petersen 1989): with the series
/// cut into blocks of b consecutive samples, τ(b) = b dt Var(block means) / (2 Var(samples)).
/// It is dt/2 for independent samples and rises to τ once b dt is well past every correlation
/// time, then stays there; a curve still rising at its largest block is the sign of a mode the
/// run is too short to see, which the autocorrelation's cut at its first zero misses (the mean
/// of a short series absorbs a slow mode). Returns (b dt, τ(b)) for b = 1, 2, 4, … while at
/// least `MIN_BLOCKS` blocks fit; empty for a constant series.
pub fn blocking_times(series: &[f64], dt: f64) -> Vec<(f64, f64)> {
    let n = series.len();
    if n < 2 * MIN_BLOCKS {
        return Vec::new();
    }
    // Both variances are the sample variances of the shared statistic (n · se²), so b = 1
    // gives dt/2 exactly.
    let variance = |v: &[f64]| {
        let (_, se) = mean_and_standard_error(v);
        se * se * v.len() as f64
    };
    let var = variance(series);
    if var <= 0.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut b = 1;
    while n / b >= MIN_BLOCKS {
        let blocks: Vec<f64> = series
            .chunks_exact(b)
            .map(|c| c.iter().sum::<f64>() / b as f64)
            .collect();
        out.push((
            b as f64 * dt,
            b as f64 * dt * variance(&blocks) / (2.0 * var),
        ));
        b *= 2;
    }
    out
}

/// Whether a blocking curve has reached its plateau: its last value at most `PLATEAU_RATIO`
/// times the one two block sizes before (false for a curve of fewer than three: nothing to tell).
pub fn blocking_plateau(curve: &[(f64, f64)]) -> bool {
    match curve {
        [.., (_, before), _, (_, last)] => *last <= PLATEAU_RATIO * before,
        _ => false,
    }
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
    use grains::rng::Rng;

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

    fn ar1(a: f64, n: usize, rng: &mut Rng) -> Vec<f64> {
        let mut x = 0.0;
        (0..n)
            .map(|_| {
                x = a * x + rng.range(-1.0, 1.0);
                x
            })
            .collect()
    }

    /// A series much longer than its correlation time: the blocking curve climbs from dt/2 to
    /// the closed-form τ of AR(1) and levels off there.
    #[test]
    fn the_blocking_estimate_levels_off_at_the_integrated_time_of_a_long_series() {
        let a: f64 = 0.8;
        let mut rng = Rng::new(3, 10);
        let curve = blocking_times(&ar1(a, 200_000, &mut rng), 0.1);
        let exact = 0.1 * (0.5 + a / (1.0 - a));
        assert!((curve[0].1 - 0.05).abs() < 1e-12, "{curve:?}");
        let last = curve.last().unwrap().1;
        assert!(
            (last - exact).abs() < 0.2 * exact,
            "τ(b) = {last}, exact {exact}"
        );
        assert!(blocking_plateau(&curve), "{curve:?}");
    }

    /// The intruder's case in miniature: fast noise plus a slow mode (τ ≈ 2000 samples) in a
    /// run of 3000 samples (its 300-unit studies against a slow time of ~200). The
    /// autocorrelation, cut at its first zero, sees a time far below the slow mode's; the
    /// blocking curve is still rising at its largest block and says so. The same series 2000
    /// slow τ long reaches its plateau.
    #[test]
    fn a_mode_slower_than_the_run_keeps_the_blocking_estimate_rising() {
        let mut rng = Rng::new(5, 11);
        let series = |n: usize, rng: &mut Rng| -> Vec<f64> {
            let fast = ar1(0.9, n, rng);
            let slow = ar1(0.9995, n, rng);
            fast.iter().zip(&slow).map(|(f, s)| f + 0.1 * s).collect()
        };
        let short = series(3_000, &mut rng);
        let slow_tau = 0.5 + 0.9995 / 0.0005;
        let acf_tau = integrated_time(&autocorrelation(&short, 1500), 1.0);
        assert!(acf_tau < slow_tau / 4.0, "τ_acf = {acf_tau}");
        let curve = blocking_times(&short, 1.0);
        assert!(!blocking_plateau(&curve), "{curve:?}");
        let long = series(4_000_000, &mut rng);
        assert!(blocking_plateau(&blocking_times(&long, 1.0)));
    }

    #[test]
    fn a_constant_or_short_series_has_no_blocking_curve() {
        assert!(blocking_times(&[2.0; 1000], 1.0).is_empty());
        assert!(blocking_times(&[1.0, 2.0, 3.0], 1.0).is_empty());
        assert!(!blocking_plateau(&[]));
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
