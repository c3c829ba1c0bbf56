//! Where a case's errors come from (correlated time blocks of one run, or independent
//! replicas), and how much of its fluctuation velocity is slow collective wandering: the
//! within/between split of u² and of T for groups of 10, 50 and 200 time units.
//!
//! Why: u (hence T = u/(γ̇ d) and f = 1/(μ T)) is measured about the mean field of all the
//! data, the paper's definition (about the ensemble's mean field). In one run that mean is the
//! whole run's, so a layer that speeds up and slows down over hundreds of time units puts its
//! wandering into u² as if it were grain-scale agitation. Grouping the blocks into groups of
//! length L and taking each group's fluctuations about its own mean field splits the total
//! exactly (for a cell's mean velocity; to the linear-mean correction otherwise):
//! Σ m |v − V|² = Σ_g Σ m |v − V_g|² + Σ_g M_g |V_g − V|², within plus between. The between
//! share at L is the part of u² that varies more slowly than L; at the run's whole length it
//! is 0. For an ensemble the groups are its replicas: the between share is how far the
//! replicas' own mean fields lie apart.
//!
//! The between term also holds each group mean's own sampling noise (about u²/N_eff of the
//! group), so the share is an upper bound on the slow wandering: largest for short groups and
//! slow cells, and nonzero even for a flow that does not wander. Only the blocks the verdicts
//! use (steady ones) should be passed.
//!
//! Groups are whole runs of adjacent stored blocks; a length that is not a whole multiple of
//! the stored block is not computed (a finer split needs finer stored blocks: `--time-blocks`),
//! and blocks past the last whole group are left out of that length's split (its totals are
//! over the same blocks).

use grains::cg::accumulator::{Accumulator, Block, BlockKind};
use grains::cg::fields::{Fields, F, NF};

/// The group lengths of the split, in time units sqrt(d/g).
pub const SPLIT_LENGTHS: [f64; 3] = [10.0, 50.0, 200.0];

/// What a case's blocks are, so what its errors are the spread of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BlockSource {
    /// Adjacent time blocks of one run, each `length` time units: neighbours are correlated,
    /// so errors from their spread are a lower bound where the flow wanders slowly.
    TimeBlocks { blocks: usize, length: f64 },
    /// Independent replicas (each its own preparation, or branched from a mother state),
    /// each averaged `length` time units.
    Replicas {
        replicas: usize,
        length: f64,
        branched: bool,
    },
}

impl BlockSource {
    /// The source of `acc`'s blocks, from its header.
    pub fn of(acc: &Accumulator) -> BlockSource {
        let h = &acc.header;
        match h.kind {
            BlockKind::TimeBlock => BlockSource::TimeBlocks {
                blocks: acc.blocks.len(),
                length: h.average_time / h.time_blocks as f64,
            },
            BlockKind::Replica { .. } => BlockSource::Replicas {
                replicas: acc.blocks.len(),
                length: h.average_time,
                branched: h.branch.is_some(),
            },
        }
    }

    /// How the report names it: "10 time blocks of 50 (correlated)", "20 replicas of 200".
    pub fn described(&self) -> String {
        match *self {
            BlockSource::TimeBlocks { blocks, length } => {
                format!("{blocks} time blocks of {length} (correlated)")
            }
            BlockSource::Replicas {
                replicas,
                length,
                branched,
            } => format!(
                "{replicas} replicas of {length}{}",
                if branched { " (branched)" } else { "" }
            ),
        }
    }
}

/// The split at one grouping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Share {
    /// Length of a group, in time units.
    pub length: f64,
    /// Groups the split is over.
    pub groups: usize,
    /// The between-group share of u²: 1 − Σ within / Σ total over the region's cells.
    pub u2_between: f64,
    /// The same for T (T within: each group's u about its own mean, over the pooled γ̇):
    /// by how much of itself T is raised by the slow wandering.
    pub t_between: f64,
}

/// A case's split.
#[derive(Clone, Debug, PartialEq)]
pub struct FluctuationSplit {
    pub source: BlockSource,
    /// Region cells resolved in the data (u² and T finite) at which the means are taken.
    pub cells: usize,
    /// Mean over those cells of u² and of T about the mean field of all the blocks.
    pub u2: f64,
    pub t: f64,
    /// At each of `SPLIT_LENGTHS` (None: not a whole multiple of the stored block, or fewer
    /// than 2 whole groups).
    pub at: Vec<Option<Share>>,
    /// An ensemble's between-replica split (None for time blocks).
    pub replicas: Option<Share>,
}

/// The blocks of `acc` summed in groups of `per` adjacent blocks (in index order; blocks past
/// the last whole group left out), each group one block: the accumulator a run with `per`
/// times longer blocks would hold, to the rounding of the sums' order.
pub fn merge_adjacent(acc: &Accumulator, per: usize) -> Accumulator {
    let blocks = acc
        .blocks
        .chunks_exact(per.max(1))
        .enumerate()
        .map(|(g, group)| {
            let mut out = Block {
                index: g as u64,
                ..group[0].clone()
            };
            for b in &group[1..] {
                out.samples += b.samples;
                out.steady = match (out.steady, b.steady) {
                    (Some(x), Some(y)) => Some(x && y),
                    (x, y) => x.or(y),
                };
                for (t, s) in out.sums.iter_mut().zip(&b.sums) {
                    *t += s;
                }
            }
            out
        })
        .collect();
    let mut header = acc.header.clone();
    header.time_blocks = (acc.blocks.len() / per.max(1)).max(1) as u64;
    Accumulator { header, blocks }
}

/// The split of `grouped` (each block one group) on the cells `region` marks, or None with
/// fewer than 2 groups or no resolved cell.
fn share_of(grouped: &Accumulator, density: f64, region: &[bool], length: f64) -> Option<Share> {
    if grouped.blocks.len() < 2 {
        return None;
    }
    let pooled = Fields::from_accumulator(grouped, density);
    let groups = Fields::per_block(grouped, density);
    let (mut u2_total, mut u2_within, mut t_total, mut t_within) = (0.0, 0.0, 0.0, 0.0);
    let mut cells = 0;
    for c in (0..pooled.grid.cells()).filter(|&c| region.get(c) == Some(&true)) {
        let (u, gamma_dot) = (pooled.get(c, F::U), pooled.get(c, F::GammaDot));
        // Each group's u² weighted by its mass in the cell (its share of Σ m |v − V_g|²).
        let (mut mass, mut within) = (0.0, 0.0);
        for g in &groups {
            let (rho, ug) = (g[c * NF + F::Rho as usize], g[c * NF + F::U as usize]);
            if rho > 0.0 && ug.is_finite() {
                mass += rho;
                within += rho * ug * ug;
            }
        }
        let t = pooled.get(c, F::TScaled);
        if !(u.is_finite() && t.is_finite() && mass > 0.0 && gamma_dot > 0.0) {
            continue;
        }
        let within = within / mass;
        cells += 1;
        u2_total += u * u;
        u2_within += within;
        t_total += t;
        t_within += libm::sqrt(within) / gamma_dot;
    }
    (cells > 0).then(|| Share {
        length,
        groups: grouped.blocks.len(),
        u2_between: 1.0 - u2_within / u2_total,
        t_between: 1.0 - t_within / t_total,
    })
}

/// The within/between split of `acc`'s u² and T on the cells `region` marks (`rheology_region`
/// of the case's fields): at each of `SPLIT_LENGTHS` for a run's time blocks, between replicas
/// for an ensemble.
pub fn fluctuation_split(acc: &Accumulator, density: f64, region: &[bool]) -> FluctuationSplit {
    let source = BlockSource::of(acc);
    let pooled = Fields::from_accumulator(acc, density);
    let resolved: Vec<usize> = (0..pooled.grid.cells())
        .filter(|&c| region.get(c) == Some(&true))
        .filter(|&c| pooled.get(c, F::U).is_finite() && pooled.get(c, F::TScaled).is_finite())
        .collect();
    let mean = |value: &dyn Fn(usize) -> f64| {
        resolved.iter().map(|&c| value(c)).sum::<f64>() / resolved.len() as f64
    };
    let (at, replicas) = match source {
        BlockSource::TimeBlocks { length, .. } => {
            let at = SPLIT_LENGTHS
                .iter()
                .map(|&l| {
                    let per = l / length;
                    let whole = libm::round(per);
                    if whole < 1.0 || (per - whole).abs() > 1e-9 * per {
                        return None;
                    }
                    share_of(&merge_adjacent(acc, whole as usize), density, region, l)
                })
                .collect();
            (at, None)
        }
        BlockSource::Replicas { length, .. } => (
            vec![None; SPLIT_LENGTHS.len()],
            share_of(acc, density, region, length),
        ),
    };
    FluctuationSplit {
        source,
        cells: resolved.len(),
        u2: mean(&|c| pooled.get(c, F::U) * pooled.get(c, F::U)),
        t: mean(&|c| pooled.get(c, F::TScaled)),
        at,
        replicas,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use grains::cg::accumulator::{Sum, SUMS};
    use grains::cg::grid::CgGrid;

    const ROWS: u32 = 8;
    const SAMPLES: u64 = 100;
    /// The grains' own velocity variance about their block's mean (both components).
    const SIGMA2: f64 = 0.04;

    /// An accumulator of one column of `ROWS` 1 d cells whose block k flows with the mean
    /// velocity V_x = 0.5 y + w_k (a sheared layer wandering by w_k as a whole) and whose
    /// grains scatter about it with variance `SIGMA2`: the sums one unit mass per snapshot
    /// gives. Each block is `length` time units.
    pub(crate) fn wandering(wander: &[f64], length: f64, kind: BlockKind) -> Accumulator {
        let grid = CgGrid {
            period: 1.0,
            nx: 1,
            y0: 0.0,
            ny: ROWS,
            dy: 1.0,
        };
        let n = SAMPLES as f64;
        let blocks = wander
            .iter()
            .enumerate()
            .map(|(k, w)| {
                let mut b = Block::new(k as u64, &grid, 0.0, Some(true));
                b.samples = SAMPLES;
                for iy in 0..ROWS as usize {
                    let v = 0.5 * (iy as f64 + 0.5) + w;
                    let s = &mut b.sums[iy * SUMS..(iy + 1) * SUMS];
                    s[Sum::Area as usize] = 0.8 * n;
                    s[Sum::Number as usize] = n;
                    s[Sum::Mass as usize] = n;
                    s[Sum::MomX as usize] = n * v;
                    s[Sum::VvXX as usize] = n * (v * v + 0.5 * SIGMA2);
                    s[Sum::VvYY as usize] = n * 0.5 * SIGMA2;
                }
                b
            })
            .collect();
        let average_time = length * wander.len() as f64;
        let time_blocks = match kind {
            BlockKind::TimeBlock => wander.len() as u64,
            BlockKind::Replica { .. } => 1,
        };
        let average_time = match kind {
            BlockKind::TimeBlock => average_time,
            BlockKind::Replica { .. } => length,
        };
        Accumulator {
            header: super::super::test_header(
                grid,
                kind,
                average_time,
                length / SAMPLES as f64,
                time_blocks,
            ),
            blocks,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    /// 40 blocks of 10: a slow swing ±A over 50-unit groups (+, −, +, −, … so every 200-unit
    /// group averages 0) and a fast one B (+, −, +, −, 0) inside each 50. The shares are then
    /// known exactly: at 10 (A² + 4B²/5)/total, at 50 A²/total, at 200 none, with total =
    /// σ² + A² + 4B²/5; T's, 1 − √(1 − u²'s), since within each cell T scales as u.
    #[test]
    fn a_known_slow_and_fast_wander_splits_at_each_length() {
        let (a, b) = (0.3, 0.1);
        let fast = [1.0, -1.0, 1.0, -1.0, 0.0];
        let wander: Vec<f64> = (0..40)
            .map(|k| {
                let slow = if (k / 5) % 2 == 0 { a } else { -a };
                slow + b * fast[k % 5]
            })
            .collect();
        let acc = wandering(&wander, 10.0, BlockKind::TimeBlock);
        let split = fluctuation_split(&acc, 1.0, &[true; ROWS as usize]);
        let total = SIGMA2 + a * a + 0.8 * b * b;
        assert_eq!(split.cells, ROWS as usize);
        assert!(close(split.u2, total), "u² = {}", split.u2);
        assert_eq!(
            split.source,
            BlockSource::TimeBlocks {
                blocks: 40,
                length: 10.0
            }
        );
        let want = [(a * a + 0.8 * b * b) / total, a * a / total, 0.0];
        for ((share, want), groups) in split.at.iter().zip(want).zip([40, 8, 2]) {
            let share = share.expect("10, 50 and 200 are multiples of 10");
            assert_eq!(share.groups, groups);
            assert!(close(share.u2_between, want), "{share:?} against {want}");
            assert!(
                close(share.t_between, 1.0 - libm::sqrt(1.0 - want)),
                "{share:?}"
            );
        }
        assert_eq!(split.replicas, None);
    }

    /// A steady run (no wander) has no between share at any length; stored blocks of 50 give
    /// no split at 10, blocks of 25 (the silo's) give 50 and 200, blocks of 30 none of them.
    #[test]
    fn lengths_that_are_not_multiples_of_the_stored_block_are_not_split() {
        let still = wandering(&[0.0; 8], 50.0, BlockKind::TimeBlock);
        let split = fluctuation_split(&still, 1.0, &[true; ROWS as usize]);
        assert!(close(split.u2, SIGMA2));
        assert_eq!(split.at[0], None);
        assert!(close(split.at[1].unwrap().u2_between, 0.0));
        assert_eq!(split.at[1].unwrap().groups, 8);
        assert_eq!(
            split.at[2].unwrap().groups,
            2,
            "8 × 50 holds two whole 200s"
        );
        let silo = wandering(&[0.0; 10], 25.0, BlockKind::TimeBlock);
        let at = fluctuation_split(&silo, 1.0, &[true; ROWS as usize]).at;
        assert_eq!(
            at.iter().map(|s| s.map(|s| s.groups)).collect::<Vec<_>>(),
            [None, Some(5), None]
        );
        let odd = wandering(&[0.0; 10], 30.0, BlockKind::TimeBlock);
        assert!(fluctuation_split(&odd, 1.0, &[true; ROWS as usize])
            .at
            .iter()
            .all(Option::is_none));
    }

    /// An ensemble's groups are its replicas: replicas whose means lie ±A apart put A² of
    /// σ² + A² between them; a region with no cell gives no split.
    #[test]
    fn an_ensemble_splits_between_its_replicas() {
        let a = 0.2;
        let wander: Vec<f64> = (0..20).map(|k| if k % 2 == 0 { a } else { -a }).collect();
        let acc = wandering(&wander, 200.0, BlockKind::Replica { total: 20 });
        let split = fluctuation_split(&acc, 1.0, &[true; ROWS as usize]);
        assert!(split.at.iter().all(Option::is_none));
        let share = split.replicas.unwrap();
        assert_eq!((share.groups, share.length), (20, 200.0));
        assert!(close(share.u2_between, a * a / (SIGMA2 + a * a)));
        assert_eq!(split.source.described(), "20 replicas of 200");
        let empty = fluctuation_split(&acc, 1.0, &[false; ROWS as usize]);
        assert_eq!((empty.cells, empty.replicas), (0, None));
    }

    /// Merging adjacent blocks adds their sums and samples: merged in fives, a run of 10
    /// blocks is 2 blocks whose pooled fields are the run's; a remainder is left out.
    #[test]
    fn merged_blocks_hold_the_sums_of_their_group() {
        let acc = wandering(
            &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7],
            10.0,
            BlockKind::TimeBlock,
        );
        let merged = merge_adjacent(&acc, 3);
        assert_eq!(merged.blocks.len(), 2);
        assert_eq!(merged.header.time_blocks, 2);
        assert_eq!(merged.blocks[1].samples, 3 * SAMPLES);
        let m = Sum::MomX as usize;
        let want: f64 = acc.blocks[3..6].iter().map(|b| b.sums[m]).sum();
        assert!(close(merged.blocks[1].sums[m], want));
    }
}
