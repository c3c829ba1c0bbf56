//! How well groups of data (geometries, orifice sizes) fall on one curve y(x), in a measure
//! that compares between quantities: the spread of ln y between groups at equal x, in bins of
//! x, against its error. In ln units a spread of 0.05 is a 5 % relative difference whatever the
//! quantity, so "f collapses better than μ" compares like with like (the old measure divided
//! each spread by the quantity's whole range, which differs between μ and f).

use super::analysis::CellPoint;

/// Points a group needs in a bin before its mean counts.
pub const MIN_POINTS: usize = 3;
/// Shared bins a spread needs before a verdict rests on it.
pub const MIN_BINS: usize = 3;
/// Bins across the shared x range.
pub const BINS: usize = 10;

/// The mean over shared bins of the between-group spread (max − min of the groups' mean ln y),
/// with its standard error (bins independent; each group mean's error from the scatter of its
/// points, which are correlated cells, so the error is a lower bound).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    pub value: f64,
    pub error: f64,
    pub bins: usize,
}

/// Mean of ln y over a group's points in one bin, and its standard error.
fn group_mean(values: &[f64]) -> Option<(f64, f64)> {
    if values.len() < MIN_POINTS {
        return None;
    }
    Some(grains::stats::mean_and_standard_error(values))
}

/// The spread of ln y(x) between `groups`, over `BINS` bins of x (log-spaced if `log_x`) of the
/// x range that at least two groups share. None if no bin has two groups.
pub fn log_spread(
    groups: &[Vec<&CellPoint>],
    x: impl Fn(&CellPoint) -> f64,
    y: impl Fn(&CellPoint) -> f64,
    log_x: bool,
) -> Option<Spread> {
    let tx = |v: f64| if log_x { libm::log(v) } else { v };
    let usable = |p: &CellPoint| {
        let (a, b) = (x(p), y(p));
        a.is_finite() && b.is_finite() && b > 0.0 && (!log_x || a > 0.0)
    };
    // The x range of each group; the shared range is where at least two overlap.
    let ranges: Vec<(f64, f64)> = groups
        .iter()
        .filter_map(|g| {
            let xs: Vec<f64> = g.iter().filter(|p| usable(p)).map(|p| tx(x(p))).collect();
            (!xs.is_empty()).then(|| {
                xs.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                        (a.min(*v), b.max(*v))
                    })
            })
        })
        .collect();
    if ranges.len() < 2 {
        return None;
    }
    let mut lows: Vec<f64> = ranges.iter().map(|r| r.0).collect();
    let mut highs: Vec<f64> = ranges.iter().map(|r| r.1).collect();
    lows.sort_by(f64::total_cmp);
    highs.sort_by(f64::total_cmp);
    // Second-lowest start and second-highest end: covered by at least two groups.
    let (lo, hi) = (lows[1], highs[highs.len() - 2]);
    if hi <= lo {
        return None;
    }
    let width = (hi - lo) / BINS as f64;
    let mut spreads = Vec::new();
    for b in 0..BINS {
        let (a, z) = (lo + b as f64 * width, lo + (b + 1) as f64 * width);
        let means: Vec<(f64, f64)> = groups
            .iter()
            .filter_map(|g| {
                let v: Vec<f64> = g
                    .iter()
                    .filter(|p| usable(p))
                    .filter(|p| {
                        let t = tx(x(p));
                        t >= a && (t < z || (b == BINS - 1 && t <= z))
                    })
                    .map(|p| libm::log(y(p)))
                    .collect();
                group_mean(&v)
            })
            .collect();
        if means.len() >= 2 {
            let max =
                means.iter().copied().fold(
                    (f64::NEG_INFINITY, 0.0),
                    |m, v| {
                        if v.0 > m.0 {
                            v
                        } else {
                            m
                        }
                    },
                );
            let min =
                means.iter().copied().fold(
                    (f64::INFINITY, 0.0),
                    |m, v| {
                        if v.0 < m.0 {
                            v
                        } else {
                            m
                        }
                    },
                );
            spreads.push((max.0 - min.0, (max.1 * max.1 + min.1 * min.1).sqrt()));
        }
    }
    if spreads.is_empty() {
        return None;
    }
    let n = spreads.len() as f64;
    Some(Spread {
        value: spreads.iter().map(|s| s.0).sum::<f64>() / n,
        error: spreads.iter().map(|s| s.1 * s.1).sum::<f64>().sqrt() / n,
        bins: spreads.len(),
    })
}

/// The outcome of comparing a measured quantity with a threshold or another measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Comparison {
    Below,
    Above,
    Undecided,
}

/// Whether `value ± error` lies below `threshold` beyond 2σ, above it beyond 2σ, or neither.
pub fn against(value: f64, error: f64, threshold: f64) -> Comparison {
    if !(value.is_finite() && error.is_finite()) {
        Comparison::Undecided
    } else if value + 2.0 * error < threshold {
        Comparison::Below
    } else if value - 2.0 * error > threshold {
        Comparison::Above
    } else {
        Comparison::Undecided
    }
}

/// Whether spread `a` is smaller than spread `b` beyond their combined 2σ (both over at least
/// `MIN_BINS` bins), larger beyond it, or neither.
pub fn smaller(a: Option<Spread>, b: Option<Spread>) -> Comparison {
    match (a, b) {
        (Some(a), Some(b)) if a.bins >= MIN_BINS && b.bins >= MIN_BINS => {
            let sigma = (a.error * a.error + b.error * b.error).sqrt();
            against(a.value - b.value, sigma, 0.0)
        }
        _ => Comparison::Undecided,
    }
}

/// Text of a spread for evidence strings.
pub fn describe(s: Option<Spread>) -> String {
    s.map_or("n/a (no bin shared by two groups)".into(), |s| {
        format!(
            "{:.1} ± {:.1} % ({} bins)",
            100.0 * s.value,
            100.0 * s.error,
            s.bins
        )
    })
}
