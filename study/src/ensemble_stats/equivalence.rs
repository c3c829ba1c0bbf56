//! Whether two ensembles of one case give the same fields: the same means **and** the same
//! errors, cell by cell, within their 95 % bands (≈ 2σ). Behind the branched-replica evidence
//! (issue 18): an ensemble branched from a mother state against one whose replicas each
//! settled from their own preparation.
//!
//! For every compared field and every cell of the rheology region (the paper's filters without
//! the error cap) that both ensembles resolve, with e the standard error of an ensemble mean
//! from its n replicas:
//! - means: t = (a − b) / sqrt(e_a² + e_b²) against Student's t with Welch's degrees of
//!   freedom (the band is ±2.14σ for 8 replicas against 8 and wider with fewer: with few
//!   replicas the errors themselves are uncertain, and a fixed ±2σ would fail equal ensembles);
//! - errors: the replicas' variance ratio (n_a e_a²)/(n_b e_b²) against Fisher's F with
//!   (n_a − 1, n_b − 1) degrees of freedom, inside its central 95 %.
//!
//! Were the two ensembles samples of one distribution, about 95 % of the cells would pass each;
//! neighbouring cells are correlated (a kernel of width w spans them), so the fraction scatters
//! more than a binomial would. A field passes when at least `MIN_AGREEING` of its cells pass,
//! for the means and for the errors; the ensembles are equivalent when every compared field
//! passes.

use super::distributions::{f_cdf, t_two_sided_coverage, welch_dof};
use grains::cg::accumulator::Block;
use grains::cg::fields::{Fields, F, FIELD_NAMES, NF};
use grains::cg::Accumulator;

/// An ensemble's fields and each replica's own (the blocks of its accumulator).
pub struct Ensemble {
    pub fields: Fields,
    /// Per replica, its values in `Fields::value`'s layout.
    pub replicas: Vec<Vec<f64>>,
}

impl Ensemble {
    pub fn from_accumulator(acc: &Accumulator, density: f64) -> Ensemble {
        let replicas = Fields::per_block(acc, density);
        let blocks: Vec<&Block> = acc.blocks.iter().collect();
        let own: Vec<&[f64]> = replicas.iter().map(Vec::as_slice).collect();
        Ensemble {
            fields: Fields::from_blocks(
                &acc.header.grid,
                &acc.header.kernel,
                &blocks,
                &own,
                density,
            ),
            replicas,
        }
    }

    /// The finite replica values at index `k` of the value layout.
    fn values(&self, k: usize) -> Vec<f64> {
        self.replicas
            .iter()
            .map(|v| v[k])
            .filter(|x| x.is_finite())
            .collect()
    }
}

/// The Brown–Forsythe test's two-sided p-value that two samples have one spread: Student's t
/// (pooled) on their absolute deviations from their own medians. Unlike the F test it keeps
/// its level for heavy-tailed values (a quadratic of noise, like ψ in a layer). NaN with fewer
/// than 3 values on a side (2 values lie at equal distances from their median: no spread to
/// test).
pub fn spread_p_value(a: &[f64], b: &[f64]) -> f64 {
    if a.len() < 3 || b.len() < 3 {
        return f64::NAN;
    }
    let deviations = |x: &[f64]| {
        let mut s = x.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        x.iter().map(|v| (v - median).abs()).collect::<Vec<f64>>()
    };
    let (za, zb) = (deviations(a), deviations(b));
    let mean = |z: &[f64]| z.iter().sum::<f64>() / z.len() as f64;
    let (ma, mb) = (mean(&za), mean(&zb));
    let ss = |z: &[f64], m: f64| z.iter().map(|v| (v - m) * (v - m)).sum::<f64>();
    let dof = (za.len() + zb.len() - 2) as f64;
    let pooled = (ss(&za, ma) + ss(&zb, mb)) / dof;
    let scale = pooled * (1.0 / za.len() as f64 + 1.0 / zb.len() as f64);
    if scale == 0.0 {
        return if ma == mb { 1.0 } else { 0.0 };
    }
    let t = (ma - mb).abs() / libm::sqrt(scale);
    1.0 - t_two_sided_coverage(t, dof)
}

/// The fields compared: density, velocity, pressure and the paper's rheology (μ, I, ψ, f); ψ
/// only on grids of more than one column (`compared`).
pub const COMPARED: [F; 8] = [
    F::Phi,
    F::Vx,
    F::Vy,
    F::P,
    F::Mu,
    F::Inertial,
    F::Psi,
    F::Fluidity,
];

/// The fields compared on `grid`. A one-column grid (a layer uniform along x) has ∂/∂x = 0, so
/// its ψ = (|D'| − |Ω|)/(|D'| + |Ω|) ≈ (∂v_y/∂y / 2 ∂v_x/∂y)² is zero by symmetry up to the square
/// of its noise (≈ 1e-7 at 14.5°): nothing physical to compare, and values so skewed that the F
/// test of their spread fails 24–43 % of the cells in every layer comparison made, and 28 % of
/// equal synthetic ensembles of a squared noise (docs/history.md, "ψ is left out of a layer's comparison").
pub fn compared(grid: &grains::cg::CgGrid) -> Vec<F> {
    COMPARED
        .into_iter()
        .filter(|&f| !matches!(f, F::Psi) || grid.nx > 1)
        .collect()
}

/// Smallest fraction of a field's cells inside their 95 % bands for the field to pass (95 %
/// expected when the ensembles agree; the margin allows for the correlation of neighbouring
/// cells).
pub const MIN_AGREEING: f64 = 0.90;

/// The two-sided level of each cell's bands.
const BAND: f64 = 0.95;

/// One field's comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldComparison {
    pub name: &'static str,
    /// Cells both ensembles resolve (finite values and errors, in the region).
    pub cells: usize,
    /// Fractions of those cells inside their 95 % bands: for the means and for the errors.
    pub means_agree: f64,
    pub errors_agree: f64,
    /// The errors' fraction by the Brown–Forsythe test instead of F, over the cells with 3
    /// replicas or more on each side (NaN if none).
    pub errors_agree_robust: f64,
    /// Median of e_a / e_b over the cells.
    pub median_error_ratio: f64,
}

impl FieldComparison {
    pub fn passes(&self) -> bool {
        self.cells > 0 && self.means_agree >= MIN_AGREEING && self.errors_agree >= MIN_AGREEING
    }
}

/// The comparison of ensemble `a` with `b` (their replicas are the fields' blocks), on the
/// cells `region` marks (one flag per cell of the shared grid). Each cell's bands use the
/// number of replicas that gave it a finite value (a sparse cell near a free surface may lack
/// some).
pub fn compare(ens_a: &Ensemble, ens_b: &Ensemble, region: &[bool]) -> Vec<FieldComparison> {
    let tail = 0.5 * (1.0 - BAND);
    let (a, b) = (&ens_a.fields, &ens_b.fields);
    compared(&a.grid)
        .into_iter()
        .map(|f| {
            let mut cells = 0usize;
            let (mut means, mut errors) = (0usize, 0usize);
            let (mut robust, mut robust_cells) = (0usize, 0usize);
            let mut ratios = Vec::new();
            for (c, _) in region.iter().enumerate().filter(|(_, &keep)| keep) {
                let (va, ea, vb, eb) = (a.get(c, f), a.err(c, f), b.get(c, f), b.err(c, f));
                let k = c * NF + f as usize;
                let (na, nb) = (a.finite_blocks[k] as usize, b.finite_blocks[k] as usize);
                if !(va.is_finite() && vb.is_finite() && ea > 0.0 && eb > 0.0 && na >= 2 && nb >= 2)
                {
                    continue;
                }
                let (da, db) = ((na - 1) as f64, (nb - 1) as f64);
                cells += 1;
                let t = (va - vb).abs() / libm::sqrt(ea * ea + eb * eb);
                if t_two_sided_coverage(t, welch_dof(ea, na, eb, nb)) <= BAND {
                    means += 1;
                }
                let variance_ratio = (na as f64 * ea * ea) / (nb as f64 * eb * eb);
                let p = f_cdf(variance_ratio, da, db);
                if (tail..=1.0 - tail).contains(&p) {
                    errors += 1;
                }
                let spread = spread_p_value(&ens_a.values(k), &ens_b.values(k));
                if !spread.is_nan() {
                    robust_cells += 1;
                    robust += usize::from(spread >= 1.0 - BAND);
                }
                ratios.push(ea / eb);
            }
            ratios.sort_by(f64::total_cmp);
            let fraction = |k: usize| {
                if cells == 0 {
                    0.0
                } else {
                    k as f64 / cells as f64
                }
            };
            FieldComparison {
                name: FIELD_NAMES[f as usize],
                cells,
                means_agree: fraction(means),
                errors_agree: fraction(errors),
                errors_agree_robust: if robust_cells == 0 {
                    f64::NAN
                } else {
                    robust as f64 / robust_cells as f64
                },
                median_error_ratio: ratios.get(ratios.len() / 2).copied().unwrap_or(f64::NAN),
            }
        })
        .collect()
}

/// Whether every compared field passes.
pub fn equivalent(comparisons: &[FieldComparison]) -> bool {
    !comparisons.is_empty() && comparisons.iter().all(FieldComparison::passes)
}

/// A synthetic ensemble for tests: each replica's one value per cell (every compared field
/// the same values) on a grid of `nx` columns, its means and errors as `Fields` computes them
/// from replicas of equal weight.
#[cfg(test)]
pub(crate) fn ensemble_of_values(nx: u32, replicas: &[&[f64]]) -> Ensemble {
    let n = replicas.len();
    let cells = replicas[0].len();
    let grid = grains::cg::CgGrid {
        period: 1.0,
        nx,
        y0: 0.0,
        ny: cells as u32 / nx,
        dy: 1.0,
    };
    let mut value = vec![f64::NAN; cells * NF];
    let mut error = vec![f64::NAN; cells * NF];
    let mut per_replica = vec![vec![f64::NAN; cells * NF]; n];
    for c in 0..cells {
        let xs: Vec<f64> = replicas.iter().map(|r| r[c]).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
        for f in COMPARED {
            let k = c * NF + f as usize;
            value[k] = mean;
            error[k] = (var / n as f64).sqrt();
            for (r, x) in per_replica.iter_mut().zip(&xs) {
                r[k] = *x;
            }
        }
    }
    Ensemble {
        fields: Fields {
            grid,
            samples: 1,
            blocks: n,
            finite_blocks: vec![n as u32; value.len()],
            value,
            error,
        },
        replicas: per_replica,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains::rng::Rng;

    const CELLS: usize = 400;

    /// A unit normal: a sum of 12 uniforms minus 6 (to 1e-3 in its tails).
    fn normal(rng: &mut Rng) -> f64 {
        (0..12).map(|_| rng.uniform()).sum::<f64>() - 6.0
    }

    /// An ensemble of `n` replicas of one value per cell: `draw(cell, rng)` gives a replica's.
    fn ensemble(n: usize, rng: &mut Rng, draw: impl FnMut(usize, &mut Rng) -> f64) -> Ensemble {
        ensemble_on(1, n, rng, draw)
    }

    /// `ensemble` on a grid of `nx` columns (CELLS cells in all).
    fn ensemble_on(
        nx: u32,
        n: usize,
        rng: &mut Rng,
        mut draw: impl FnMut(usize, &mut Rng) -> f64,
    ) -> Ensemble {
        let mut replicas = vec![vec![0.0; CELLS]; n];
        for c in 0..CELLS {
            for r in replicas.iter_mut() {
                r[c] = draw(c, rng);
            }
        }
        let refs: Vec<&[f64]> = replicas.iter().map(Vec::as_slice).collect();
        ensemble_of_values(nx, &refs)
    }

    /// Two ensembles of `n` replicas drawn normally around a smooth profile with spread `sd_a`
    /// / `sd_b`, the second shifted by `shift` of its standard errors.
    fn ensembles(n: usize, sd_a: f64, sd_b: f64, shift: f64) -> (Ensemble, Ensemble) {
        let mut rng = Rng::new(11, 0);
        let profile = |c: usize| 1.0 + 0.001 * c as f64;
        let a = ensemble(n, &mut rng, |c, r| profile(c) + sd_a * normal(r));
        let offset = shift * sd_b / (n as f64).sqrt();
        let b = ensemble(n, &mut rng, |c, r| profile(c) + offset + sd_b * normal(r));
        (a, b)
    }

    #[test]
    fn two_samples_of_one_ensemble_are_equivalent() {
        let (a, b) = ensembles(8, 0.1, 0.1, 0.0);
        let c = compare(&a, &b, &[true; CELLS]);
        assert!(equivalent(&c), "{c:?}");
        for f in &c {
            assert_eq!(f.cells, CELLS);
            assert!(f.means_agree > 0.92 && f.errors_agree > 0.92, "{f:?}");
            assert!((0.8..1.25).contains(&f.median_error_ratio), "{f:?}");
        }
    }

    #[test]
    fn a_layers_psi_is_not_compared_and_a_two_dimensional_flows_is() {
        let (a, b) = ensembles(8, 0.1, 0.1, 0.0);
        let names = |c: &[FieldComparison]| c.iter().map(|f| f.name).collect::<Vec<_>>();
        let layer = compare(&a, &b, &[true; CELLS]);
        assert_eq!(layer.len(), COMPARED.len() - 1);
        assert!(!names(&layer).contains(&"psi"), "{:?}", names(&layer));
        let mut rng = Rng::new(12, 0);
        let a = ensemble_on(2, 8, &mut rng, |_, r| 1.0 + 0.1 * normal(r));
        let b = ensemble_on(2, 8, &mut rng, |_, r| 1.0 + 0.1 * normal(r));
        let flow = compare(&a, &b, &[true; CELLS]);
        assert_eq!(
            names(&flow),
            COMPARED.map(|f| FIELD_NAMES[f as usize]).to_vec()
        );
        assert!(equivalent(&flow), "{flow:?}");
    }

    /// Why a layer's ψ is left out: equal ensembles of a squared noise (ψ's shape there) fail
    /// the F test of their spreads in far more than 5 % of the cells, because F assumes normal
    /// values; the Brown–Forsythe test (reported beside it) keeps its level.
    #[test]
    fn equal_ensembles_of_a_squared_noise_fail_the_f_test_and_pass_brown_forsythe() {
        let mut rng = Rng::new(13, 0);
        let squared = |_: usize, r: &mut Rng| {
            let z = 1e-3 * normal(r);
            z * z
        };
        let a = ensemble_on(2, 8, &mut rng, squared);
        let b = ensemble_on(2, 8, &mut rng, squared);
        for f in compare(&a, &b, &[true; CELLS]) {
            assert!(f.means_agree > 0.9, "{f:?}");
            assert!(f.errors_agree < 0.85, "{f:?}");
            assert!(f.errors_agree_robust > 0.92, "{f:?}");
        }
        // On normal values both keep their level.
        let (a, b) = ensembles(8, 0.1, 0.1, 0.0);
        for f in compare(&a, &b, &[true; CELLS]) {
            assert!(
                f.errors_agree > 0.92 && f.errors_agree_robust > 0.92,
                "{f:?}"
            );
        }
        // With 2 replicas a side there is no spread to test.
        assert!(spread_p_value(&[1.0, 2.0], &[1.0, 2.0, 3.0]).is_nan());
        assert_eq!(spread_p_value(&[1.0, 2.0, 4.0], &[1.0, 2.0, 4.0]), 1.0);
    }

    #[test]
    fn few_replicas_against_many_are_still_equivalent_when_drawn_alike() {
        // 3 against 8: a fixed ±2σ would pass only ~85 % of the cells; the t band widens.
        let (a, _) = ensembles(8, 0.1, 0.1, 0.0);
        let (_, b) = ensembles(3, 0.1, 0.1, 0.0);
        let c = compare(&a, &b, &[true; CELLS]);
        assert!(equivalent(&c), "{c:?}");
    }

    #[test]
    fn shifted_means_are_not_equivalent() {
        // A shift of 4 standard errors of one ensemble: |z| ≈ 2.8 in most cells.
        let (a, b) = ensembles(8, 0.1, 0.1, 4.0);
        let c = compare(&a, &b, &[true; CELLS]);
        assert!(!equivalent(&c));
        assert!(c.iter().all(|f| f.means_agree < 0.5), "{c:?}");
    }

    #[test]
    fn errors_three_times_larger_are_not_equivalent() {
        let (a, b) = ensembles(8, 0.1, 0.3, 0.0);
        let c = compare(&a, &b, &[true; CELLS]);
        assert!(!equivalent(&c));
        assert!(c.iter().all(|f| f.errors_agree < 0.5), "{c:?}");
        assert!(c.iter().all(|f| f.median_error_ratio < 0.45), "{c:?}");
    }

    #[test]
    fn only_the_region_counts_and_an_empty_one_is_not_equivalent() {
        let (a, b) = ensembles(8, 0.1, 0.1, 0.0);
        let mut region = [false; CELLS];
        region[..10].iter_mut().for_each(|r| *r = true);
        assert!(compare(&a, &b, &region).iter().all(|f| f.cells == 10));
        let none = compare(&a, &b, &[false; CELLS]);
        assert!(!equivalent(&none));
    }
}
