//! Whether one run's time blocks are draws of one steady flow: the trend of their mean speed.
//!
//! Why: a single run's errors come from the spread of its time blocks, which is an honest
//! error only if the blocks are independent draws of one stationary flow. The steady criterion
//! passes a flow whose windows agree within a few per cent, so a flow still rising by 2 % over
//! its average passes it, and so does one that swings more slowly than the average lasts; in
//! both the blocks are ordered (each faster than the last), and their spread understates the
//! uncertainty of the average. Measured on the shipped quick states (docs/reproduce.md): the
//! three intruder cases rise by 1.6–2.1 % between their first and last of 10 blocks (t =
//! 3.8–6.2; their speed swings with a period of ~3000 time units, six times the average), the
//! 13.5° layer falls by 23 % (it wanders by 15–20 % over hundreds of time units).
//!
//! The test: the least-squares slope of the blocks' mean speed against their order, over its
//! standard error from the residuals, against Student's t with n − 2 degrees of freedom. A
//! trend is the failure that matters here (a ramp or a slow swing shifts the mean and shrinks
//! nothing). Correlated but stationary blocks are flagged more often than the level (blocks
//! correlated 0.5 with their neighbours: ~8 %), and their errors understate too.

use super::distributions::t_two_sided_coverage;
use crate::rheology::linear::fit_linear;
use grains::cg::accumulator::{Accumulator, BlockKind, Sum, SUMS};

/// Below this two-sided p-value a run's blocks drift (1 %: the quick profile tests 15 cases,
/// so a level of 5 % would flag one of agreeing runs in half of the reproductions).
pub const DRIFT_LEVEL: f64 = 0.01;

/// Fewest blocks with a trend to test (2 degrees of freedom left).
pub const MIN_DRIFT_BLOCKS: usize = 4;

/// The trend of a run's blocks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drift {
    pub blocks: usize,
    /// The fitted change from the first block's centre to the last's, over the blocks' mean.
    pub relative_change: f64,
    /// Slope over its standard error.
    pub t: f64,
    /// Two-sided p-value of `t` (Student, blocks − 2 degrees of freedom).
    pub p: f64,
}

impl Drift {
    pub fn drifts(&self) -> bool {
        self.p < DRIFT_LEVEL
    }

    /// "+1.7 % (t = 4.7)": how the report names a trend.
    pub fn described(&self) -> String {
        format!("{:+.1} % (t = {:.1})", 100.0 * self.relative_change, self.t)
    }
}

/// Each block's mean speed, |Σ momentum| / Σ mass over every cell, in block order.
pub fn block_speeds(acc: &Accumulator) -> Vec<f64> {
    acc.blocks
        .iter()
        .map(|b| {
            let (mut mass, mut px, mut py) = (0.0, 0.0, 0.0);
            for cell in b.sums.chunks_exact(SUMS) {
                mass += cell[Sum::Mass as usize];
                px += cell[Sum::MomX as usize];
                py += cell[Sum::MomY as usize];
            }
            libm::hypot(px, py) / mass
        })
        .collect()
}

/// The trend of `values` (block means in time order): the unweighted least-squares line in
/// the block index (`fit_linear` on [1, k − centre] with unit σ, so its χ²-scaled slope error
/// is the residuals' own). None with fewer than `MIN_DRIFT_BLOCKS`, a non-finite value or a
/// zero mean.
pub fn trend(values: &[f64]) -> Option<Drift> {
    let n = values.len();
    if n < MIN_DRIFT_BLOCKS || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let nf = n as f64;
    let mean = values.iter().sum::<f64>() / nf;
    if mean == 0.0 {
        return None;
    }
    let centre = 0.5 * (nf - 1.0);
    let rows: Vec<([f64; 2], f64, f64)> = values
        .iter()
        .enumerate()
        .map(|(k, &v)| ([1.0, k as f64 - centre], v, 1.0))
        .collect();
    let fit = fit_linear(&rows).ok()?;
    let (slope, error) = (fit.values[1], fit.errors[1]);
    let t = if error > 0.0 {
        slope / error
    } else if slope == 0.0 {
        0.0
    } else {
        slope.signum() * f64::INFINITY
    };
    let p = if t.is_finite() {
        1.0 - t_two_sided_coverage(t.abs(), nf - 2.0)
    } else {
        0.0
    };
    Some(Drift {
        blocks: n,
        relative_change: slope * (nf - 1.0) / mean,
        t,
        p,
    })
}

/// The drift of a single run's time blocks (None for an ensemble: its blocks are replicas,
/// whose order is not time).
pub fn time_block_drift(acc: &Accumulator) -> Option<Drift> {
    match acc.header.kind {
        BlockKind::TimeBlock => trend(&block_speeds(acc)),
        BlockKind::Replica { .. } => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains::rng::Rng;

    fn normal(rng: &mut Rng) -> f64 {
        (0..12).map(|_| rng.uniform()).sum::<f64>() - 6.0
    }

    #[test]
    fn stationary_blocks_drift_at_about_the_tests_level() {
        // 20 000 runs of 10 independent blocks: 1 % flagged (binomial sd 0.07 %); a p twice
        // too large would flag ~0.5 %, a one-sided one ~2 %.
        let mut rng = Rng::new(31, 0);
        let runs = 20_000;
        let flagged = (0..runs)
            .filter(|_| {
                let v: Vec<f64> = (0..10).map(|_| 12.6 + 0.1 * normal(&mut rng)).collect();
                trend(&v).unwrap().drifts()
            })
            .count() as f64
            / runs as f64;
        assert!((0.008..0.012).contains(&flagged), "flagged {flagged}");
    }

    #[test]
    fn a_two_percent_rise_over_the_average_drifts() {
        // The quick intruder's shape: +2 % over 10 blocks whose own scatter is 0.3 %.
        let mut rng = Rng::new(32, 0);
        let v: Vec<f64> = (0..10)
            .map(|i| 12.5 * (1.0 + 0.02 * i as f64 / 9.0) + 0.04 * normal(&mut rng))
            .collect();
        let d = trend(&v).unwrap();
        assert!(d.drifts() && d.t > 3.0, "{d:?}");
        assert!((d.relative_change - 0.02).abs() < 0.005, "{d:?}");
        // The same rise reversed is a fall, as strong.
        let reversed: Vec<f64> = v.iter().rev().copied().collect();
        let r = trend(&reversed).unwrap();
        assert!(r.drifts() && (r.t + d.t).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn a_runs_blocks_give_their_mass_weighted_speed_and_only_time_blocks_a_drift() {
        use grains::cg::averaging::{Averaging, AveragingPlan};
        let plan = AveragingPlan {
            settle_time: 0.0,
            average_time: 1.0,
            sample_every: 0.05,
            cg_width: 2.0,
            kernel: grains::cg::kernel::KernelShape::Box,
            spacing: None,
            time_blocks: 4,
            steady: None,
            steady_reference: None,
        };
        let mut spec = grains::SceneSpec::builtin("box").unwrap();
        spec.set("n", "60").unwrap();
        let mut world = spec.build().unwrap();
        let mut avg = Averaging::new(&spec, &world, &plan).unwrap();
        let steps = avg.remaining_steps(&world);
        avg.run(&mut world, steps).unwrap();
        let mut acc = avg.acc;
        assert_eq!(acc.blocks.len(), 4);
        // In block k, cell c moves at (3 + k + c mod 3, 4 + k): cells of different masses at
        // different speeds, so only the mass-weighted mean gives the speed asked.
        let mut wants = Vec::new();
        for (k, b) in acc.blocks.iter_mut().enumerate() {
            let (mut mass, mut px, mut py) = (0.0, 0.0, 0.0);
            for (c, cell) in b.sums.chunks_exact_mut(SUMS).enumerate() {
                let m = cell[Sum::Mass as usize];
                let (vx, vy) = (3.0 + k as f64 + (c % 3) as f64, 4.0 + k as f64);
                cell[Sum::MomX as usize] = vx * m;
                cell[Sum::MomY as usize] = vy * m;
                (mass, px, py) = (mass + m, px + vx * m, py + vy * m);
            }
            wants.push(libm::hypot(px / mass, py / mass));
        }
        let speeds = block_speeds(&acc);
        let plain: f64 = {
            // The unweighted mean of the cells' speeds differs: the test can tell them apart.
            let cells = acc.blocks[0].sums.len() / SUMS;
            (0..cells).map(|c| 3.0 + (c % 3) as f64).sum::<f64>() / cells as f64
        };
        assert!((libm::hypot(plain, 4.0) - wants[0]).abs() > 1e-6);
        for (k, (v, want)) in speeds.iter().zip(&wants).enumerate() {
            assert!((v - want).abs() < 1e-12 * want, "{k}: {v} against {want}");
        }
        assert!(time_block_drift(&acc).unwrap().drifts());
        acc.header.kind = BlockKind::Replica { total: 4 };
        assert_eq!(time_block_drift(&acc), None);
    }

    #[test]
    fn an_exact_line_and_a_constant_are_the_limits() {
        let line: Vec<f64> = (0..5).map(|i| 1.0 + 0.1 * i as f64).collect();
        // Its residuals are rounding only: t is enormous (or infinite), p nil.
        let d = trend(&line).unwrap();
        assert!(d.t > 1e6 && d.p < 1e-12 && d.drifts(), "{d:?}");
        assert!((d.relative_change - 0.4 / 1.2).abs() < 1e-12);
        let flat = trend(&[2.0; 6]).unwrap();
        assert_eq!((flat.t, flat.p, flat.relative_change), (0.0, 1.0, 0.0));
        assert_eq!(trend(&[1.0, 2.0, 3.0]), None);
        assert_eq!(trend(&[1.0, f64::NAN, 3.0, 4.0]), None);
    }
}
