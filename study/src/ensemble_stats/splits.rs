//! How unusual an equivalence comparison is among random splits of the two ensembles' pooled
//! replicas: a permutation calibration of `equivalence::compare`'s fractions.
//!
//! Why: the 90 %-of-cells rule reads each field's fraction of agreeing cells as if the cells
//! were independent, but a replica that runs fast runs fast in every bulk cell, so a bulk
//! difference of 1.5σ between two ensembles moves all those cells together and can fail a
//! field although both ensembles come from one protocol (measured: two halves of 16 prepared
//! intruder replicas, v_x means 0.867; docs/history.md, "Calibrated by random splits"). Were the two ensembles samples of
//! one distribution, their replicas would be exchangeable: every split of the pooled replicas
//! into groups of the same sizes would be as likely as the observed one. The fraction of splits
//! whose field agrees no better than the observed pair is then a p-value that carries the
//! cells' correlation with it, whatever its form. A small p (the observed pair agrees worse
//! than nearly every split) is evidence of a difference; a large p only says the data are not
//! inconsistent with one distribution.
//!
//! Limits: the null is full exchangeability (equal distributions, not only equal means), and
//! replicas branched from one mother share its state, so are not exchangeable even when their
//! marginals agree; the region (cells both observed ensembles resolve) is held fixed for every
//! split; with few replicas the smallest attainable p (`smallest_p`) may exceed the level.

use super::equivalence::{compare, Ensemble, FieldComparison};
use grains::cg::accumulator::Block;
use grains::cg::fields::Fields;
use grains::cg::Accumulator;
use grains::rng::Rng;

/// Random splits drawn: p-values are resolved to ~1/200 and the smallest is 1/201.
pub const SPLITS: usize = 200;

/// The splits' random stream (fixed: one pair of ensembles always gets the same p-values).
pub const SPLIT_SEED: u64 = 0x5EED_5E11;

/// Below this split p-value a difference is more than the pooled replicas' own scatter gives.
/// Per field it is one test of up to sixteen (eight fields, means and errors; fourteen on a
/// one-column grid), so by chance some field falls under it in up to 1 − 0.95¹⁶ ≈ 0.56 of the
/// comparisons of agreeing ensembles were the tests independent; the family p-value
/// (`Calibration::family`) is the one to read for the comparison as a whole.
pub const SPLIT_LEVEL: f64 = 0.05;

/// One field's p-values among the splits: for its means and for its errors (F), the fraction
/// of splits (counting the observed one) whose fraction of agreeing cells is at most the
/// observed pair's.
#[derive(Clone, Debug, PartialEq)]
pub struct SplitP {
    pub name: &'static str,
    pub means: f64,
    pub errors: f64,
}

impl SplitP {
    /// Whether the field's means or errors agree worse than all but `SPLIT_LEVEL` of splits.
    pub fn differs(&self) -> bool {
        self.means < SPLIT_LEVEL || self.errors < SPLIT_LEVEL
    }
}

/// A comparison calibrated by random splits.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    pub fields: Vec<SplitP>,
    /// The family p-value (Westfall–Young min-p): the fraction of splits, the observed one
    /// counted, whose smallest p-value over every field's means and errors is at most the
    /// observed pair's. It carries the correlation between fields as well as between cells.
    pub family: f64,
}

impl Calibration {
    /// Whether the comparison as a whole differs beyond the splits' scatter.
    pub fn differs(&self) -> bool {
        self.family < SPLIT_LEVEL
    }
}

/// `observed` (the comparison of the first `n_a` pooled replicas with the other `n_b`, on
/// `region`) calibrated by `splits` random splits drawn from `seed`; `split(a, b)` builds the
/// two ensembles of the pooled replicas at indices `a` and `b`.
pub fn split_p_values(
    observed: &[FieldComparison],
    (n_a, n_b): (usize, usize),
    region: &[bool],
    (splits, seed): (usize, u64),
    mut split: impl FnMut(&[usize], &[usize]) -> (Ensemble, Ensemble),
) -> Calibration {
    let n = n_a + n_b;
    let mut rng = Rng::new(seed, 0);
    let mut order: Vec<usize> = (0..n).collect();
    // Row 0 the observed pair, then one row per split: every field's means and errors agreeing.
    let statistics = |c: &[FieldComparison]| -> Vec<f64> {
        c.iter()
            .flat_map(|f| [f.means_agree, f.errors_agree])
            .collect()
    };
    let mut rows = vec![statistics(observed)];
    for _ in 0..splits {
        // Fisher–Yates: each permutation of the pool equally likely.
        for i in (1..n).rev() {
            let j = ((rng.uniform() * (i + 1) as f64) as usize).min(i);
            order.swap(i, j);
        }
        // Each group in pool order, so a split that redraws the observed pair sums its blocks
        // in the observed order and ties with it to the bit.
        let (mut ga, mut gb) = (order[..n_a].to_vec(), order[n_a..].to_vec());
        ga.sort_unstable();
        gb.sort_unstable();
        let (a, b) = split(&ga, &gb);
        let drawn = compare(&a, &b, region);
        debug_assert!(drawn.iter().zip(observed).all(|(d, o)| d.name == o.name));
        rows.push(statistics(&drawn));
    }
    // p[r][t]: the share of rows whose test t agrees no better than row r's.
    let total = rows.len() as f64;
    let p: Vec<Vec<f64>> = rows
        .iter()
        .map(|row| {
            row.iter()
                .enumerate()
                .map(|(t, &x)| rows.iter().filter(|r| r[t] <= x).count() as f64 / total)
                .collect()
        })
        .collect();
    let min_p: Vec<f64> = p
        .iter()
        .map(|r| r.iter().copied().fold(1.0, f64::min))
        .collect();
    let family = min_p.iter().filter(|&&m| m <= min_p[0]).count() as f64 / total;
    let fields = observed
        .iter()
        .zip(p[0].chunks(2))
        .map(|(o, pair)| SplitP {
            name: o.name,
            means: pair[0],
            errors: pair[1],
        })
        .collect();
    Calibration { fields, family }
}

/// The smallest p-value `split_p_values` can give for `n_a` against `n_b` replicas and
/// `splits` splits: 1 / (splits + 1), or the share of distinct splits that are the observed
/// one (its complement too when the groups are of one size, for the comparison is symmetric)
/// if there are fewer splits than that.
pub fn smallest_p(n_a: usize, n_b: usize, splits: usize) -> f64 {
    // C(n_a + n_b, n_a), saturating: only whether it is small matters.
    let mut distinct = 1f64;
    for k in 0..n_a.min(n_b) {
        distinct = distinct * (n_a + n_b - k) as f64 / (k + 1) as f64;
    }
    let alike = if n_a == n_b { 2.0 } else { 1.0 };
    (1.0 / (splits + 1) as f64).max(alike / distinct)
}

/// `split_p_values`'s `split` for two merged accumulators: the pooled replicas are `a`'s
/// blocks then `b`'s, each group's ensemble built from its blocks on `a`'s grid. Every block's
/// own fields are derived once, here, not once per split.
pub fn accumulator_split<'a>(
    a: &'a Accumulator,
    b: &'a Accumulator,
    density: f64,
) -> impl FnMut(&[usize], &[usize]) -> (Ensemble, Ensemble) + 'a {
    // One grid for both (the caller checks, `study equivalence` with a clear error).
    assert_eq!(a.header.grid, b.header.grid, "two ensembles of one grid");
    let pooled: Vec<&Block> = a.blocks.iter().chain(&b.blocks).collect();
    let own: Vec<Vec<f64>> = [a, b]
        .into_iter()
        .flat_map(|acc| Fields::per_block(acc, density))
        .collect();
    move |ia, ib| {
        let group = |idx: &[usize]| {
            let blocks: Vec<&Block> = idx.iter().map(|&i| pooled[i]).collect();
            let values: Vec<&[f64]> = idx.iter().map(|&i| own[i].as_slice()).collect();
            Ensemble {
                fields: Fields::from_blocks(
                    &a.header.grid,
                    &a.header.kernel,
                    &blocks,
                    &values,
                    density,
                ),
                replicas: idx.iter().map(|&i| own[i].clone()).collect(),
            }
        };
        (group(ia), group(ib))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ensemble_stats::equivalence::equivalent;

    const CELLS: usize = 200;
    const TEST_SPLITS: usize = 60;
    /// The shared mode's spread, twice the cells' own noise (0.05): cells correlated at 0.8.
    const MODE: f64 = 0.1;

    fn normal(rng: &mut Rng) -> f64 {
        (0..12).map(|_| rng.uniform()).sum::<f64>() - 6.0
    }

    /// An ensemble of the given replicas' cell values on a two-column grid.
    fn ensemble(replicas: &[&Vec<f64>]) -> Ensemble {
        let refs: Vec<&[f64]> = replicas.iter().map(|r| r.as_slice()).collect();
        crate::ensemble_stats::equivalence::ensemble_of_values(2, &refs)
    }

    /// `n` replicas whose cells share a per-replica mode of spread `mode` (a replica that runs
    /// fast runs fast everywhere) over independent noise of spread 0.05, shifted by `shift`.
    fn replicas(rng: &mut Rng, n: usize, mode: f64, shift: f64) -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| {
                let m = mode * normal(rng);
                (0..CELLS)
                    .map(|c| 1.0 + 0.001 * c as f64 + shift + m + 0.05 * normal(rng))
                    .collect()
            })
            .collect()
    }

    /// The rule's verdict and the split calibration of `a` against `b`.
    fn judge(a: &[Vec<f64>], b: &[Vec<f64>]) -> (bool, Calibration) {
        let pooled: Vec<&Vec<f64>> = a.iter().chain(b).collect();
        let region = [true; CELLS];
        let observed = compare(
            &ensemble(&pooled[..a.len()]),
            &ensemble(&pooled[a.len()..]),
            &region,
        );
        let pick = |idx: &[usize]| ensemble(&idx.iter().map(|&i| pooled[i]).collect::<Vec<_>>());
        let p = split_p_values(
            &observed,
            (a.len(), b.len()),
            &region,
            (TEST_SPLITS, 7),
            |ia, ib| (pick(ia), pick(ib)),
        );
        (equivalent(&observed), p)
    }

    /// With a mode shared by every cell, ensembles of one distribution fail the 90 % rule at
    /// least twice as often as a test at 5 % would, while the family split p-value keeps its
    /// level; a shift of 10 standard errors of one ensemble's mean is found by both.
    #[test]
    fn splits_keep_their_level_where_correlated_cells_fool_the_cell_rule() {
        let mut rng = Rng::new(21, 0);
        let (mut rule_fails, mut split_fails) = (0, 0);
        let pairs = 40;
        for _ in 0..pairs {
            let a = replicas(&mut rng, 8, MODE, 0.0);
            let b = replicas(&mut rng, 8, MODE, 0.0);
            let (equivalent, p) = judge(&a, &b);
            rule_fails += usize::from(!equivalent);
            split_fails += usize::from(p.differs());
        }
        // Measured: 8 and 0 of 40. A test at 5 % would alarm in ~2 of 40.
        assert!(
            rule_fails >= pairs / 10,
            "rule false alarms {rule_fails} of {pairs}"
        );
        assert!(
            split_fails <= pairs / 10,
            "split false alarms {split_fails} of {pairs}"
        );
        // Shifted by 10 standard errors of one ensemble's mean (7 of their difference): at 8
        // against 8 the family p-value needs that much, for the splits that keep 7 of each
        // group together (1 % of them) see most of the shift too (at 6 errors it was 0.098).
        let shift = 10.0 * MODE / 8f64.sqrt();
        let a = replicas(&mut rng, 8, MODE, 0.0);
        let b = replicas(&mut rng, 8, MODE, shift);
        let (equivalent, p) = judge(&a, &b);
        assert!(!equivalent);
        assert!(p.differs(), "{p:?}");
        assert!(p.fields.iter().all(|f| f.means < SPLIT_LEVEL), "{p:?}");
    }

    /// A p-value counts the observed split: it is at least 1 / (splits + 1), small for
    /// ensembles 20 noise spreads apart (only splits that keep nearly all of each together
    /// agree as badly), and 1 for a pair that agrees as well as any split can.
    #[test]
    fn p_values_count_the_observed_split() {
        let mut rng = Rng::new(22, 0);
        let a = replicas(&mut rng, 8, 0.0, 0.0);
        let far = replicas(&mut rng, 8, 0.0, 1.0);
        let (_, p) = judge(&a, &far);
        let least = 1.0 / (TEST_SPLITS + 1) as f64;
        assert!(p.differs() && p.family >= least, "{p:?}");
        assert!(
            p.fields
                .iter()
                .all(|f| f.means >= least && f.means < SPLIT_LEVEL),
            "{p:?}"
        );
        // 3 against 3: 20 splits, the observed one and its complement: never under 0.05.
        assert_eq!(smallest_p(3, 3, 200), 0.1);
        assert_eq!(smallest_p(8, 8, 200), 1.0 / 201.0);
        assert_eq!(smallest_p(2, 5, 200), 1.0 / 21.0);
        let (_, same) = judge(&a, &a.clone());
        assert_eq!(same.family, 1.0);
        assert!(
            same.fields
                .iter()
                .all(|f| f.means == 1.0 && f.errors == 1.0),
            "{same:?}"
        );
    }
}
