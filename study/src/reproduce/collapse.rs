//! How well groups of data (geometries, orifice sizes) fall on one curve y(x): the collapse
//! statistic of the claims "φ(I) collapses", "f(φ) collapses", "the silo's μ(I) collapses across
//! D_o" and the comparisons between collapses.
//!
//! In ln y, so that a value of 0.05 is a 5 % relative departure whatever the quantity:
//! 1. the shared x range (covered by at least two groups) is cut into `rule.bins` equal bins;
//!    a group counts in a bin with at least `rule.min_cells` cells there, a bin is shared when
//!    two groups count in it;
//! 2. one smooth common curve (a polynomial of degree `rule.degree` in x, each group weighted
//!    equally) is fitted to the counted cells of the shared bins;
//! 3. the effect E is the RMS over (group, shared bin) of the group's mean residual about that
//!    curve less the bin's mean over its groups (no within-bin slope bias: residuals are about
//!    the curve, not about bin means; and the curve's own misfit, shared by every group, is not
//!    a departure);
//! 4. its noise floor F is the RMS of the delete-one-block jackknife errors of those means: what
//!    E would be if every group lay on one curve and only the blocks' (time blocks' or
//!    replicas') noise moved them. The statistic is the excess X = √max(E² − F², 0), with a
//!    jackknife error over the same blocks (cell errors, correlated between neighbours, enter
//!    nowhere);
//! 5. the unexplained fraction U is the share of the total variance of ln y (counted cells
//!    about their weighted mean) carried by the groups' departures from the common curve: it
//!    compares collapses of quantities that span different ln ranges (f against μ).
//!
//! A verdict must survive the bin rule: `ALTERNATIVE_RULES` are evaluated beside `RULE` and a
//! verdict that an alternative reverses is undecided.

use super::analysis::CellPoint;

/// One way of binning and smoothing a collapse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollapseRule {
    /// Bins across the shared x range.
    pub bins: usize,
    /// Cells a group needs in a bin before it counts there.
    pub min_cells: usize,
    /// Degree of the common curve's polynomial in x (ln I for the I axes).
    pub degree: usize,
}

/// The rule the verdicts rest on, fixed before any ensemble data: 8 bins (about a bin per
/// factor 1.5 of I over the incline's range), 10 cells a group per bin (a bin mean of 3 cells
/// moved the old statistic by whole percents), a cubic common curve (μ(I) and f(φ) bend once
/// over the shared range; a cubic follows that without following the groups' noise).
pub const RULE: CollapseRule = CollapseRule {
    bins: 8,
    min_cells: 10,
    degree: 3,
};

/// The stated alternatives, each changing one choice of `RULE`.
pub const ALTERNATIVE_RULES: [CollapseRule; 6] = [
    CollapseRule { bins: 5, ..RULE },
    CollapseRule { bins: 12, ..RULE },
    CollapseRule {
        min_cells: 5,
        ..RULE
    },
    CollapseRule {
        min_cells: 20,
        ..RULE
    },
    CollapseRule { degree: 2, ..RULE },
    CollapseRule { degree: 4, ..RULE },
];

/// Shared bins a collapse needs before a verdict rests on it.
pub const MIN_BINS: usize = 3;

/// The axes of a collapse: x and y of a cell, and whether x is binned and fitted in ln x.
#[derive(Clone, Copy)]
pub struct Axes {
    pub x: fn(&CellPoint) -> f64,
    pub y: fn(&CellPoint) -> f64,
    pub log_x: bool,
}

/// The collapse statistic of one set of groups under one rule.
#[derive(Clone, Debug, PartialEq)]
pub struct Collapse {
    pub rule: CollapseRule,
    /// E: RMS of the groups' mean ln y about the common curve over (group, shared bin).
    pub effect: f64,
    /// F: RMS of the jackknife errors of those means.
    pub floor: f64,
    /// X = √max(E² − F², 0) and its jackknife error.
    pub excess: f64,
    pub error: f64,
    /// U: share of the variance of ln y carried by the groups' departures, and its error.
    pub unexplained: f64,
    pub unexplained_error: f64,
    /// Shared bins, and the counted cells in them.
    pub bins: usize,
    pub cells: usize,
    /// Groups (by index) that count in no shared bin.
    pub absent: Vec<usize>,
    /// X and U with block k left out, for comparisons between collapses of the same blocks.
    pub excess_samples: Vec<f64>,
    pub unexplained_samples: Vec<f64>,
}

/// The groups' usable (t, ln y) points: t = x or ln x.
fn usable(groups: &[Vec<&CellPoint>], axes: Axes) -> Vec<Vec<(f64, f64)>> {
    groups
        .iter()
        .map(|g| {
            g.iter()
                .filter_map(|p| {
                    let (x, y) = ((axes.x)(p), (axes.y)(p));
                    let ok = x.is_finite() && y.is_finite() && y > 0.0 && (!axes.log_x || x > 0.0);
                    ok.then(|| {
                        let t = if axes.log_x { libm::log(x) } else { x };
                        (t, libm::log(y))
                    })
                })
                .collect()
        })
        .collect()
}

/// Bin edges of the x range covered by at least two groups, or None.
fn shared_edges(points: &[Vec<(f64, f64)>], bins: usize) -> Option<Vec<f64>> {
    let ranges: Vec<(f64, f64)> = points
        .iter()
        .filter(|g| !g.is_empty())
        .map(|g| {
            g.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.0), b.max(p.0))
                })
        })
        .collect();
    if ranges.len() < 2 || bins == 0 {
        return None;
    }
    let mut lows: Vec<f64> = ranges.iter().map(|r| r.0).collect();
    let mut highs: Vec<f64> = ranges.iter().map(|r| r.1).collect();
    lows.sort_by(f64::total_cmp);
    highs.sort_by(f64::total_cmp);
    let (lo, hi) = (lows[1], highs[highs.len() - 2]);
    (hi > lo).then(|| {
        (0..=bins)
            .map(|b| lo + (hi - lo) * b as f64 / bins as f64)
            .collect()
    })
}

fn bin_of(edges: &[f64], t: f64) -> Option<usize> {
    let last = edges.len() - 1;
    if t < edges[0] || t > edges[last] {
        return None;
    }
    Some((1..=last).find(|&b| t < edges[b]).unwrap_or(last) - 1)
}

/// E, the per-(group, bin) mean residuals and U of one data set on fixed bins; `counted`
/// fixes which (group, bin) pairs enter (from the full data, so the jackknife moves only data).
struct Effect {
    effect: f64,
    unexplained: f64,
    /// Mean residual per counted (group, bin), in `counted`'s order (NaN where a held-out
    /// sample has no cell there).
    means: Vec<f64>,
    cells: usize,
}

fn effect(
    points: &[Vec<(f64, f64)>],
    edges: &[f64],
    counted: &[(usize, usize)],
    degree: usize,
) -> Option<Effect> {
    // The counted cells, with their (group, bin) slot and the group's weight.
    let slot_of = |g: usize, b: usize| counted.iter().position(|&s| s == (g, b));
    let mut cells: Vec<(usize, f64, f64)> = Vec::new();
    for (g, pts) in points.iter().enumerate() {
        for &(t, ly) in pts {
            if let Some(s) = bin_of(edges, t).and_then(|b| slot_of(g, b)) {
                cells.push((s, t, ly));
            }
        }
    }
    let mut per_group = vec![0usize; points.len()];
    for c in &cells {
        per_group[counted[c.0].0] += 1;
    }
    let weights: Vec<f64> = cells
        .iter()
        .map(|c| 1.0 / per_group[counted[c.0].0] as f64)
        .collect();
    let (lo, hi) = (edges[0], edges[edges.len() - 1]);
    let scaled = |t: f64| 2.0 * (t - lo) / (hi - lo) - 1.0;
    let coef = weighted_polynomial(
        &cells.iter().map(|c| (scaled(c.1), c.2)).collect::<Vec<_>>(),
        &weights,
        degree,
    )?;
    let curve = |t: f64| coef.iter().rev().fold(0.0, |acc, c| acc * scaled(t) + c);
    let mut sums = vec![(0.0, 0usize); counted.len()];
    for &(s, t, ly) in &cells {
        sums[s].0 += ly - curve(t);
        sums[s].1 += 1;
    }
    let raw: Vec<f64> = sums
        .iter()
        .map(|&(s, n)| if n > 0 { s / n as f64 } else { f64::NAN })
        .collect();
    // Departures between the groups: each bin's mean over its groups is the common curve's
    // own misfit there (shared by every group), not a failure to collapse.
    let means: Vec<f64> = (0..counted.len())
        .map(|s| {
            let bin: Vec<f64> = (0..counted.len())
                .filter(|&o| counted[o].1 == counted[s].1 && raw[o].is_finite())
                .map(|o| raw[o])
                .collect();
            raw[s] - bin.iter().sum::<f64>() / bin.len().max(1) as f64
        })
        .collect();
    let present: Vec<f64> = means.iter().copied().filter(|m| m.is_finite()).collect();
    if present.is_empty() {
        return None;
    }
    let effect = (present.iter().map(|m| m * m).sum::<f64>() / present.len() as f64).sqrt();
    // U: the departures' share of the weighted variance of ln y.
    let wsum: f64 = weights.iter().sum();
    let mean = cells
        .iter()
        .zip(&weights)
        .map(|(c, w)| w * c.2)
        .sum::<f64>()
        / wsum;
    let total = cells
        .iter()
        .zip(&weights)
        .map(|(c, w)| w * (c.2 - mean) * (c.2 - mean))
        .sum::<f64>();
    let departures = cells
        .iter()
        .zip(&weights)
        .map(|(c, w)| w * means[c.0] * means[c.0])
        .sum::<f64>();
    Some(Effect {
        effect,
        unexplained: if total > 0.0 {
            departures / total
        } else {
            f64::NAN
        },
        means,
        cells: cells.len(),
    })
}

/// Weighted least squares of y on a polynomial of `degree` in x (x in [−1, 1]), coefficients
/// from the constant up; normal equations solved by Gaussian elimination with partial pivoting
/// in a fixed order. None when the points cannot determine the curve.
fn weighted_polynomial(xy: &[(f64, f64)], w: &[f64], degree: usize) -> Option<Vec<f64>> {
    let n = degree + 1;
    if xy.len() <= n {
        return None;
    }
    let mut a = vec![vec![0.0; n + 1]; n];
    for (&(x, y), &wk) in xy.iter().zip(w) {
        let powers: Vec<f64> = (0..n).map(|k| libm::pow(x, k as f64)).collect();
        for i in 0..n {
            for j in 0..n {
                a[i][j] += wk * powers[i] * powers[j];
            }
            a[i][n] += wk * powers[i] * y;
        }
    }
    for col in 0..n {
        let pivot = (col..n).max_by(|&p, &q| a[p][col].abs().total_cmp(&a[q][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        let pivot_row = a[col].clone();
        for (r, row) in a.iter_mut().enumerate() {
            if r != col {
                let f = row[col] / pivot_row[col];
                for (x, p) in row.iter_mut().zip(&pivot_row).skip(col) {
                    *x -= f * p;
                }
            }
        }
    }
    Some((0..n).map(|i| a[i][n] / a[i][i]).collect())
}

/// The jackknife standard error of `samples` (one per left-out block), or NaN with fewer than 2.
pub fn jackknife_error(samples: &[f64]) -> f64 {
    let b = samples.len() as f64;
    if samples.len() < 2 {
        return f64::NAN;
    }
    let mean = samples.iter().sum::<f64>() / b;
    ((b - 1.0) / b * samples.iter().map(|s| (s - mean) * (s - mean)).sum::<f64>()).sqrt()
}

/// The collapse of `groups` under `rule`; `held_out[k]` holds the same groups with block k
/// left out (at least 3 blocks, or there is no floor and no error). None if no bin is shared.
pub fn collapse(
    groups: &[Vec<&CellPoint>],
    held_out: &[Vec<Vec<&CellPoint>>],
    axes: Axes,
    rule: CollapseRule,
) -> Option<Collapse> {
    let points = usable(groups, axes);
    let edges = shared_edges(&points, rule.bins)?;
    let mut counted = Vec::new();
    for b in 0..rule.bins {
        let present: Vec<usize> = (0..points.len())
            .filter(|&g| {
                points[g]
                    .iter()
                    .filter(|p| bin_of(&edges, p.0) == Some(b))
                    .count()
                    >= rule.min_cells
            })
            .collect();
        if present.len() >= 2 {
            counted.extend(present.iter().map(|&g| (g, b)));
        }
    }
    let full = effect(&points, &edges, &counted, rule.degree)?;
    let samples: Vec<Effect> = held_out
        .iter()
        .filter_map(|h| effect(&usable(h, axes), &edges, &counted, rule.degree))
        .collect();
    let enough = samples.len() >= 3 && samples.len() == held_out.len();
    // F² = mean over (group, bin) of the jackknife variance of its mean residual.
    let floor = if enough {
        let variances: Vec<f64> = (0..counted.len())
            .map(|s| {
                let m: Vec<f64> = samples.iter().map(|e| e.means[s]).collect();
                if m.iter().all(|v| v.is_finite()) {
                    let e = jackknife_error(&m);
                    e * e
                } else {
                    f64::NAN
                }
            })
            .filter(|v| v.is_finite())
            .collect();
        (variances.iter().sum::<f64>() / variances.len().max(1) as f64).sqrt()
    } else {
        f64::NAN
    };
    let excess_of = |e: f64| {
        if floor.is_finite() {
            (e * e - floor * floor).max(0.0).sqrt()
        } else {
            e
        }
    };
    let excess_samples: Vec<f64> = samples.iter().map(|e| excess_of(e.effect)).collect();
    let unexplained_samples: Vec<f64> = samples.iter().map(|e| e.unexplained).collect();
    let bins: Vec<usize> = {
        let mut b: Vec<usize> = counted.iter().map(|s| s.1).collect();
        b.dedup();
        b
    };
    Some(Collapse {
        rule,
        effect: full.effect,
        floor,
        excess: excess_of(full.effect),
        error: if enough {
            jackknife_error(&excess_samples)
        } else {
            f64::NAN
        },
        unexplained: full.unexplained,
        unexplained_error: if enough {
            jackknife_error(&unexplained_samples)
        } else {
            f64::NAN
        },
        bins: bins.len(),
        cells: full.cells,
        absent: (0..groups.len())
            .filter(|g| !counted.iter().any(|s| s.0 == *g))
            .collect(),
        excess_samples,
        unexplained_samples,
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

/// A collapse's excess against a bar (over at least `MIN_BINS` shared bins).
pub fn below_bar(c: Option<&Collapse>, bar: f64) -> Comparison {
    match c.filter(|c| c.bins >= MIN_BINS) {
        Some(c) => against(c.excess, c.error, bar),
        None => Comparison::Undecided,
    }
}

/// Whether collapse `a` is tighter than `b` beyond 2σ of their difference, jackknifed over the
/// blocks both were left out of together: in X and, where `by_unexplained`, in U too (both
/// must say the same, or it is undecided).
pub fn tighter(a: Option<&Collapse>, b: Option<&Collapse>, by_unexplained: bool) -> Comparison {
    let (Some(a), Some(b)) = (a, b) else {
        return Comparison::Undecided;
    };
    if a.bins < MIN_BINS || b.bins < MIN_BINS {
        return Comparison::Undecided;
    }
    let difference = |x: f64, y: f64, xs: &[f64], ys: &[f64]| {
        let d: Vec<f64> = xs.iter().zip(ys).map(|(p, q)| p - q).collect();
        let error = if xs.len() == ys.len() {
            jackknife_error(&d)
        } else {
            f64::NAN
        };
        against(x - y, error, 0.0)
    };
    let by_x = difference(a.excess, b.excess, &a.excess_samples, &b.excess_samples);
    if !by_unexplained {
        return by_x;
    }
    let by_u = difference(
        a.unexplained,
        b.unexplained,
        &a.unexplained_samples,
        &b.unexplained_samples,
    );
    if by_x == by_u {
        by_x
    } else {
        Comparison::Undecided
    }
}

/// Text of a collapse for evidence strings.
pub fn describe(c: Option<&Collapse>) -> String {
    c.map_or("n/a (no bin shared by two groups)".into(), |c| {
        format!(
            "X = {:.1} ± {:.1} % (E {:.1} %, floor {:.1} %; U = {:.1} ± {:.1} %; {} bins, {} cells)",
            100.0 * c.excess,
            100.0 * c.error,
            100.0 * c.effect,
            100.0 * c.floor,
            100.0 * c.unexplained,
            100.0 * c.unexplained_error,
            c.bins,
            c.cells
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains::validation::flow::Estimate;

    fn cell(i: f64, y: f64) -> CellPoint {
        let e = |value: f64| Estimate { value, error: 0.0 };
        CellPoint {
            x: 0.0,
            y: 0.0,
            inertial: e(i),
            mu: e(y),
            phi: e(0.8),
            fluidity: e(1.0),
            psi: 0.0,
            dilation: 0.0,
            alpha_deg: 0.0,
            gamma_dot: 0.1,
            asymmetry: e(0.0),
        }
    }

    const AXES: Axes = Axes {
        x: |p| p.inertial.value,
        y: |p| p.mu.value,
        log_x: true,
    };

    /// A pseudo-random number in [−0.5, 0.5) from two integers (no RNG in the state path, and
    /// a reproducible test).
    fn noise(a: usize, b: usize) -> f64 {
        let h = (a as u64).wrapping_mul(6364136223846793005)
            ^ (b as u64).wrapping_mul(1442695040888963407);
        ((h >> 11) % 10_000) as f64 / 10_000.0 - 0.5
    }

    /// Groups on μ(I) = 0.25 + 0.4 I/(I + 0.1), each offset by `offsets[g]` (relative), with
    /// block noise of relative size `sigma` (each block moves a cell's value independently).
    /// Returns the full data (the blocks' mean) and each delete-one-block sample.
    fn synthetic(offsets: &[f64], sigma: f64) -> (Vec<Vec<CellPoint>>, Vec<Vec<Vec<CellPoint>>>) {
        let blocks = 10;
        let cells = 120;
        let value = |g: usize, c: usize, skip: Option<usize>| {
            let i = 0.01 * libm::pow(30.0, c as f64 / (cells - 1) as f64);
            let law = 0.25 + 0.4 * i / (i + 0.1);
            let kept: Vec<usize> = (0..blocks).filter(|b| Some(*b) != skip).collect();
            let mean_noise =
                kept.iter().map(|&b| noise(g * 1000 + c, b)).sum::<f64>() / kept.len() as f64;
            cell(i, law * (1.0 + offsets[g]) * (1.0 + sigma * mean_noise))
        };
        let full = (0..offsets.len())
            .map(|g| (0..cells).map(|c| value(g, c, None)).collect())
            .collect();
        let held = (0..blocks)
            .map(|k| {
                (0..offsets.len())
                    .map(|g| (0..cells).map(|c| value(g, c, Some(k))).collect())
                    .collect()
            })
            .collect();
        (full, held)
    }

    fn run(offsets: &[f64], sigma: f64, rule: CollapseRule) -> Collapse {
        let (full, held) = synthetic(offsets, sigma);
        fn refs(v: &[Vec<CellPoint>]) -> Vec<Vec<&CellPoint>> {
            v.iter().map(|g| g.iter().collect()).collect()
        }
        let held: Vec<Vec<Vec<&CellPoint>>> = held.iter().map(|h| refs(h)).collect();
        collapse(&refs(&full), &held, AXES, rule).unwrap()
    }

    #[test]
    fn groups_on_one_curve_collapse_to_their_noise_floor() {
        // Noise alone: E is of the size of the floor, the excess well below a 1 % bar.
        let c = run(&[0.0, 0.0, 0.0], 0.2, RULE);
        assert!(c.floor > 0.0 && c.effect > 0.0, "{c:?}");
        assert_eq!(below_bar(Some(&c), 0.01), Comparison::Below, "{c:?}");
        assert!(c.unexplained < 0.01, "{c:?}");
        // Without noise there is nothing to remove: E, F and X vanish.
        let exact = run(&[0.0, 0.0], 0.0, RULE);
        assert!(exact.effect < 1e-9 && exact.excess < 1e-9, "{exact:?}");
    }

    #[test]
    fn groups_apart_show_their_offset_above_the_floor() {
        // Two groups ±3 % apart: X ≈ 3 % (each 3 % from the equal-weight curve in between).
        let c = run(&[0.03, -0.03], 0.05, RULE);
        assert!((c.excess - 0.03).abs() < 0.003, "{c:?}");
        assert_eq!(below_bar(Some(&c), 0.01), Comparison::Above, "{c:?}");
        assert_eq!(below_bar(Some(&c), 0.10), Comparison::Below, "{c:?}");
        // Near the bar within its error: undecided.
        let near = run(&[0.03, -0.03], 2.0, RULE);
        assert_eq!(below_bar(Some(&near), near.excess), Comparison::Undecided);
    }

    #[test]
    fn a_tighter_collapse_is_told_apart_only_beyond_its_error() {
        let wide = run(&[0.05, -0.05], 0.05, RULE);
        let narrow = run(&[0.01, -0.01], 0.05, RULE);
        assert_eq!(tighter(Some(&narrow), Some(&wide), true), Comparison::Below);
        assert_eq!(tighter(Some(&wide), Some(&narrow), true), Comparison::Above);
        let same = run(&[0.01, -0.01], 0.05, RULE);
        assert_eq!(
            tighter(Some(&narrow), Some(&same), false),
            Comparison::Undecided
        );
    }

    #[test]
    fn a_group_with_too_few_cells_is_named_absent_and_sparse_bins_are_not_shared() {
        let (full, held) = synthetic(&[0.0, 0.0, 0.0], 0.1);
        let mut groups: Vec<Vec<&CellPoint>> = full.iter().map(|g| g.iter().collect()).collect();
        groups[2].truncate(8);
        let held: Vec<Vec<Vec<&CellPoint>>> = held
            .iter()
            .map(|h| {
                let mut v: Vec<Vec<&CellPoint>> = h.iter().map(|g| g.iter().collect()).collect();
                v[2].truncate(8);
                v
            })
            .collect();
        let c = collapse(&groups, &held, AXES, RULE).unwrap();
        assert_eq!(c.absent, vec![2]);
        // One group alone shares no bin.
        assert!(collapse(&groups[..1], &[], AXES, RULE).is_none());
    }

    #[test]
    fn the_common_curve_is_a_least_squares_polynomial() {
        let xy: Vec<(f64, f64)> = (0..20)
            .map(|k| {
                let x = -1.0 + k as f64 / 10.0;
                (x, 1.0 - 2.0 * x + 0.5 * x * x * x)
            })
            .collect();
        let c = weighted_polynomial(&xy, &[1.0; 20], 3).unwrap();
        for (got, want) in c.iter().zip([1.0, -2.0, 0.0, 0.5]) {
            assert!((got - want).abs() < 1e-10, "{c:?}");
        }
        assert!(weighted_polynomial(&xy[..3], &[1.0; 3], 3).is_none());
    }
}
