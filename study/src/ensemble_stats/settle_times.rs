//! How long two ensembles' replicas took to settle: each replica's `settled_at` (the time its
//! averaging began: when the steady criterion held, or the maximum settle for a replica that
//! never met it), summarised per ensemble and compared by Welch's t. A replica capped at the
//! maximum is censored (it would have taken longer), so a side with unsteady replicas has its
//! mean understated; both counts are reported beside the test.

use super::distributions::{t_two_sided_coverage, welch_dof};
use grains::cg::Accumulator;

/// One ensemble's settle times.
#[derive(Clone, Debug, PartialEq)]
pub struct SettleTimes {
    pub replicas: usize,
    /// Replicas that met the steady criterion (the others settled to the maximum).
    pub steady: usize,
    pub mean: f64,
    /// Standard error of the mean (sample standard deviation / √n).
    pub error: f64,
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl SettleTimes {
    /// The settle times of an accumulator's blocks (replicas); None without blocks.
    pub fn of(acc: &Accumulator) -> Option<SettleTimes> {
        let mut t: Vec<f64> = acc.blocks.iter().map(|b| b.settled_at).collect();
        if t.is_empty() {
            return None;
        }
        t.sort_by(f64::total_cmp);
        let n = t.len();
        let mean = t.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            t.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64
        } else {
            f64::NAN
        };
        let median = if n % 2 == 1 {
            t[n / 2]
        } else {
            0.5 * (t[n / 2 - 1] + t[n / 2])
        };
        Some(SettleTimes {
            replicas: n,
            steady: acc
                .blocks
                .iter()
                .filter(|b| b.steady != Some(false))
                .count(),
            mean,
            error: (var / n as f64).sqrt(),
            median,
            min: t[0],
            max: t[n - 1],
        })
    }
}

/// Two ensembles' settle times compared: the difference of means a − b, its error, and
/// Welch's two-sided p (NaN where a side has under 2 replicas or no spread at all).
#[derive(Clone, Debug, PartialEq)]
pub struct SettleComparison {
    pub a: SettleTimes,
    pub b: SettleTimes,
    pub difference: f64,
    pub error: f64,
    pub p: f64,
}

/// Compares the settle times of two ensembles (None if either has no blocks).
pub fn compare(a: &Accumulator, b: &Accumulator) -> Option<SettleComparison> {
    let (a, b) = (SettleTimes::of(a)?, SettleTimes::of(b)?);
    let difference = a.mean - b.mean;
    let error = (a.error * a.error + b.error * b.error).sqrt();
    let p = if error > 0.0 && error.is_finite() {
        1.0 - t_two_sided_coverage(
            (difference / error).abs(),
            welch_dof(a.error, a.replicas, b.error, b.replicas),
        )
    } else {
        f64::NAN
    };
    Some(SettleComparison {
        a,
        b,
        difference,
        error,
        p,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains::cg::accumulator::{Block, BlockKind};
    use grains::cg::grid::CgGrid;

    fn ensemble(times: &[(f64, bool)]) -> Accumulator {
        let grid = CgGrid {
            period: 1.0,
            nx: 1,
            y0: 0.0,
            ny: 1,
            dy: 1.0,
        };
        let blocks = times
            .iter()
            .enumerate()
            .map(|(k, &(t, steady))| Block::new(k as u64, &grid, t, Some(steady)))
            .collect();
        let kind = BlockKind::Replica {
            total: times.len() as u64,
        };
        Accumulator {
            header: super::super::test_header(grid, kind, 1.0, 1.0, 1),
            blocks,
        }
    }

    #[test]
    fn settle_times_are_summarised_and_compared_by_welch() {
        let a = ensemble(&[(100.0, true), (200.0, true), (300.0, true), (2500.0, false)]);
        let s = SettleTimes::of(&a).unwrap();
        assert_eq!((s.replicas, s.steady), (4, 3));
        assert_eq!(
            (s.mean, s.median, s.min, s.max),
            (775.0, 250.0, 100.0, 2500.0)
        );
        // Squared deviations from 775 sum to 3 987 500: SD √(3 987 500 / 3) = 1152.89…, the
        // error that over √4.
        assert!((s.error - 576.447).abs() < 1e-3, "{}", s.error);
        // The same times agree (p = 1); times far apart beyond their spread differ.
        let same = compare(&a, &a).unwrap();
        assert_eq!(same.difference, 0.0);
        assert!((same.p - 1.0).abs() < 1e-12);
        let early = ensemble(&[(100.0, true), (110.0, true), (120.0, true), (130.0, true)]);
        let late = ensemble(&[(500.0, true), (510.0, true), (520.0, true), (530.0, true)]);
        let c = compare(&late, &early).unwrap();
        assert_eq!(c.difference, 400.0);
        assert!(c.p < 1e-6, "{}", c.p);
        // No spread at all: no test.
        let flat = ensemble(&[(120.0, true), (120.0, true)]);
        assert!(compare(&flat, &flat).unwrap().p.is_nan());
    }
}
