//! Issue 18's criterion on the observable itself: each replica's average of a field over the
//! rheology region, and whether two ensembles' region means agree within their 95 % band
//! (Welch's t, ≈ 2σ) and their replicas' spreads within Fisher's F.
//!
//! Why beside the cells' rule (`equivalence::compare`): a replica that runs fast runs fast in
//! every bulk cell, so a bulk difference is one number per replica, not one per cell. The rule
//! reads hundreds of correlated cells as if they were independent: a 1.5σ bulk difference can
//! fail it between two ensembles of one protocol, and a 2.5σ one can pass it where the cells'
//! own noise is large. The region mean is the statistic the issue names ("the same means and
//! errors ... within 2σ"), with one replica one value, so its t and F tests keep their level
//! whatever the cells' correlation.
//!
//! Each replica averages a field over the same cells: those of the region where every replica
//! of both ensembles has a finite value (an unweighted mean over equal cells; a velocity's is
//! therefore not mass-weighted).

use super::distributions::{f_cdf, t_two_sided_coverage, welch_dof};
use super::equivalence::{compared, Ensemble};
use super::multiple_tests::{holm, JointTest};
use grains::cg::fields::{FIELD_NAMES, NF};
use grains::stats::mean_and_standard_error;

/// Below this two-sided p-value a region mean or spread differs (the 95 % band, ≈ 2σ).
pub const REGION_LEVEL: f64 = 0.05;

/// One field's region means in two ensembles.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionComparison {
    pub name: &'static str,
    /// Region cells every replica of both ensembles resolves (each replica's average is over
    /// these).
    pub cells: usize,
    /// Mean over replicas of their region averages, and its standard error.
    pub mean_a: f64,
    pub error_a: f64,
    pub mean_b: f64,
    pub error_b: f64,
    /// (mean_a − mean_b) / sqrt(error_a² + error_b²).
    pub sigmas: f64,
    /// Two-sided p-value of `sigmas` against Student's t with Welch's degrees of freedom.
    pub means_p: f64,
    /// Standard deviation of the region averages, a over b.
    pub spread_ratio: f64,
    /// Two-sided p-value of the variance ratio against F(n_a − 1, n_b − 1).
    pub spread_p: f64,
}

impl RegionComparison {
    /// Whether the region means differ beyond their 95 % band (NaN: no cells, so no agreement
    /// shown either; `agrees` is false too).
    pub fn means_differ(&self) -> bool {
        self.means_p < REGION_LEVEL
    }

    pub fn spreads_differ(&self) -> bool {
        self.spread_p < REGION_LEVEL
    }

    /// Both the means and the spreads inside their 95 % bands.
    pub fn agrees(&self) -> bool {
        self.means_p >= REGION_LEVEL && self.spread_p >= REGION_LEVEL
    }
}

/// The region averages of field value index `f` (`Fields::value`'s layout: cell · NF + f) of
/// every replica, over `cells`.
fn region_averages(ens: &Ensemble, cells: &[usize], f: usize) -> Vec<f64> {
    ens.replicas
        .iter()
        .map(|r| cells.iter().map(|&c| r[c * NF + f]).sum::<f64>() / cells.len() as f64)
        .collect()
}

/// The region means of every compared field of `a` against `b`, on the cells `region` marks.
/// Both ensembles need at least 2 replicas (else the fields are NaN and nothing agrees).
pub fn compare_region_means(a: &Ensemble, b: &Ensemble, region: &[bool]) -> Vec<RegionComparison> {
    compared(&a.fields.grid)
        .into_iter()
        .map(|field| {
            let f = field as usize;
            let resolved =
                |e: &Ensemble, c: usize| e.replicas.iter().all(|r| r[c * NF + f].is_finite());
            let cells: Vec<usize> = (0..region.len())
                .filter(|&c| region[c] && resolved(a, c) && resolved(b, c))
                .collect();
            let (na, nb) = (a.replicas.len(), b.replicas.len());
            let nan = f64::NAN;
            if cells.is_empty() || na < 2 || nb < 2 {
                return RegionComparison {
                    name: FIELD_NAMES[f],
                    cells: cells.len(),
                    mean_a: nan,
                    error_a: nan,
                    mean_b: nan,
                    error_b: nan,
                    sigmas: nan,
                    means_p: nan,
                    spread_ratio: nan,
                    spread_p: nan,
                };
            }
            let (mean_a, error_a) = mean_and_standard_error(&region_averages(a, &cells, f));
            let (mean_b, error_b) = mean_and_standard_error(&region_averages(b, &cells, f));
            // The replicas' variances, as `equivalence::compare` forms them from the errors.
            let (var_a, var_b) = (na as f64 * error_a * error_a, nb as f64 * error_b * error_b);
            let combined = libm::sqrt(error_a * error_a + error_b * error_b);
            let sigmas = if combined > 0.0 {
                (mean_a - mean_b) / combined
            } else if mean_a == mean_b {
                0.0
            } else {
                f64::INFINITY
            };
            let means_p = if combined > 0.0 {
                1.0 - t_two_sided_coverage(sigmas.abs(), welch_dof(error_a, na, error_b, nb))
            } else if mean_a == mean_b {
                1.0
            } else {
                0.0
            };
            let spread_p = if var_a > 0.0 && var_b > 0.0 {
                let p = f_cdf(var_a / var_b, (na - 1) as f64, (nb - 1) as f64);
                (2.0 * p.min(1.0 - p)).min(1.0)
            } else if var_a == var_b {
                1.0
            } else {
                0.0
            };
            RegionComparison {
                name: FIELD_NAMES[f],
                cells: cells.len(),
                mean_a,
                error_a,
                mean_b,
                error_b,
                sigmas,
                means_p,
                spread_ratio: if var_a == var_b {
                    1.0
                } else {
                    libm::sqrt(var_a / var_b)
                },
                spread_p,
            }
        })
        .collect()
}

/// Whether every compared field's region mean and spread agree.
pub fn region_means_agree(rows: &[RegionComparison]) -> bool {
    !rows.is_empty() && rows.iter().all(RegionComparison::agrees)
}

/// Every field's two tests (means, spread) in order, with their p-values.
pub fn tests(rows: &[RegionComparison]) -> Vec<(&'static str, &'static str, f64)> {
    rows.iter()
        .flat_map(|r| [(r.name, "means", r.means_p), (r.name, "spread", r.spread_p)])
        .collect()
}

/// Holm's step-down over `tests(rows)` at `REGION_LEVEL`: the tests that differ for the
/// comparison as a whole (a p under 0.05 in one of sixteen tests is no such evidence: were
/// the tests independent, some test of agreeing ensembles would fall there in 1 − 0.95¹⁶ ≈
/// 0.56 of the comparisons). Valid whatever the tests' correlation; like every test here it
/// assumes independent replicas (branches of one mother share its state).
pub fn joint_test(rows: &[RegionComparison]) -> JointTest {
    let p: Vec<f64> = tests(rows).iter().map(|t| t.2).collect();
    holm(&p, REGION_LEVEL)
}

#[cfg(test)]
mod tests {
    use super::super::equivalence::{compare, ensemble_of_values, equivalent};
    use super::*;
    use grains::rng::Rng;

    const CELLS: usize = 200;

    fn normal(rng: &mut Rng) -> f64 {
        (0..12).map(|_| rng.uniform()).sum::<f64>() - 6.0
    }

    /// `n` replicas: each cell `1 + mode·m_r + noise·z`, m_r one draw per replica shared by
    /// all its cells (a replica that runs fast runs fast everywhere), plus `shift`.
    fn replicas(n: usize, rng: &mut Rng, mode: f64, noise: f64, shift: f64) -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| {
                let m = normal(rng);
                (0..CELLS)
                    .map(|_| 1.0 + shift + mode * m + noise * normal(rng))
                    .collect()
            })
            .collect()
    }

    fn ensemble(r: &[Vec<f64>]) -> Ensemble {
        let refs: Vec<&[f64]> = r.iter().map(Vec::as_slice).collect();
        ensemble_of_values(1, &refs)
    }

    /// The standard error of a region mean of `n` replicas drawn by `replicas`.
    fn region_error(n: usize, mode: f64, noise: f64) -> f64 {
        libm::sqrt((mode * mode + noise * noise / CELLS as f64) / n as f64)
    }

    #[test]
    fn region_means_of_one_distribution_differ_at_about_the_tests_level() {
        // 300 pairs of 8 against 8 of one distribution: each test should fail ~5 % of them
        // (binomial sd 1.3 %; a p twice too large would fail 2.5 %, a one-sided F 10 %); the cells share a per-replica mode, which the test must carry.
        let mut rng = Rng::new(21, 0);
        let (mut means, mut spreads) = (0usize, 0usize);
        let pairs = 300;
        for _ in 0..pairs {
            let a = ensemble(&replicas(8, &mut rng, 0.05, 0.1, 0.0));
            let b = ensemble(&replicas(8, &mut rng, 0.05, 0.1, 0.0));
            let r = &compare_region_means(&a, &b, &[true; CELLS])[0];
            assert_eq!(r.cells, CELLS);
            means += usize::from(r.means_differ());
            spreads += usize::from(r.spreads_differ());
        }
        let (means, spreads) = (means as f64 / pairs as f64, spreads as f64 / pairs as f64);
        assert!((0.025..0.08).contains(&means), "means differ in {means}");
        assert!(
            (0.025..0.08).contains(&spreads),
            "spreads differ in {spreads}"
        );
    }

    #[test]
    fn a_bulk_shift_the_cells_rule_passes_is_a_region_difference() {
        // A shift of 4 region errors common to every cell, with cell noise large against the
        // mode: each cell sees under 1σ of it, so the rule passes; the region means do not.
        let mut rng = Rng::new(22, 0);
        let (mode, noise) = (0.02, 0.3);
        let shift = 4.0 * region_error(8, mode, noise) * std::f64::consts::SQRT_2;
        let a = ensemble(&replicas(8, &mut rng, mode, noise, 0.0));
        let b = ensemble(&replicas(8, &mut rng, mode, noise, shift));
        let cells = compare(&a, &b, &[true; CELLS]);
        assert!(equivalent(&cells), "{cells:?}");
        let region = compare_region_means(&a, &b, &[true; CELLS]);
        assert!(
            region.iter().all(|r| r.means_differ() && r.sigmas < -2.5),
            "{region:?}"
        );
        assert!(!region_means_agree(&region));
    }

    #[test]
    fn one_sides_replicas_moving_in_step_show_as_a_spread_difference() {
        // b's replicas share most of their mode (moving in step, as replicas from rest may):
        // their region averages spread 4x less than a's.
        let mut rng = Rng::new(23, 0);
        let a = ensemble(&replicas(16, &mut rng, 0.2, 0.05, 0.0));
        let b = ensemble(&replicas(16, &mut rng, 0.05, 0.05, 0.0));
        let region = compare_region_means(&a, &b, &[true; CELLS]);
        assert!(
            region
                .iter()
                .all(|r| r.spreads_differ() && r.spread_ratio > 2.5 && !r.means_differ()),
            "{region:?}"
        );
    }

    #[test]
    fn the_average_is_over_the_cells_every_replica_resolves_in_the_region() {
        let a = vec![vec![1.0, 2.0, f64::NAN, 10.0], vec![3.0, 4.0, 5.0, 10.0]];
        let b = vec![vec![1.0, 2.0, 3.0, 10.0], vec![3.0, 4.0, 5.0, 10.0]];
        let region = [true, true, true, false];
        let r = &compare_region_means(&ensemble(&a), &ensemble(&b), &region)[0];
        // Cell 2 unresolved in a's first replica, cell 3 outside the region: cells 0 and 1.
        assert_eq!(r.cells, 2);
        assert_eq!((r.mean_a, r.mean_b), (2.5, 2.5));
        assert_eq!((r.sigmas, r.means_p), (0.0, 1.0));
        // Unresolved on either side, a cell is left out of both (here b's
        // cell 0 on the second side, cell 3 by the region: cells 1 and 2).
        let b_sparse = vec![vec![f64::NAN, 2.0, 3.0, 10.0], vec![3.0, 4.0, 5.0, 10.0]];
        let r = &compare_region_means(&ensemble(&b), &ensemble(&b_sparse), &region)[0];
        assert_eq!((r.cells, r.mean_a, r.spread_ratio), (2, 3.5, 1.0));
        let none = compare_region_means(&ensemble(&a), &ensemble(&b), &[false; 4]);
        assert!(none.iter().all(|r| r.cells == 0 && !r.agrees()));
        assert!(!region_means_agree(&none));
        assert!(joint_test(&none).rejected.is_empty());
    }

    #[test]
    fn holm_names_the_test_that_differs_for_the_comparison_as_a_whole() {
        // a's replicas spread 10x b's: the spread tests go far below 0.05/16; the means not.
        let mut rng = Rng::new(24, 0);
        let a = ensemble(&replicas(8, &mut rng, 0.2, 0.05, 0.0));
        let b = ensemble(&replicas(8, &mut rng, 0.02, 0.05, 0.0));
        let rows = compare_region_means(&a, &b, &[true; CELLS]);
        let joint = joint_test(&rows);
        let all = tests(&rows);
        assert_eq!(all.len(), 2 * rows.len());
        assert!(!joint.rejected.is_empty());
        assert!(
            joint.rejected.iter().all(|&k| all[k].1 == "spread"),
            "{rows:?}"
        );
        // Of one distribution: nothing survives the step-down.
        let b = ensemble(&replicas(8, &mut rng, 0.2, 0.05, 0.0));
        assert!(joint_test(&compare_region_means(&a, &b, &[true; CELLS]))
            .rejected
            .is_empty());
    }
}
