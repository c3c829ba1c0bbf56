//! The analysis half of `grains reproduce`, whole: from each case's accumulator to the kept
//! cells, the fits per geometry (with the delete-one-block jackknife), the pooled fit,
//! Beverloo's law, the kernel-width comparison and the verdict on every claim. Pure: the CLI
//! only loads the accumulators, writes files and draws.

use super::analysis::{
    analyse_case, fit_beverloo, fit_points, jackknife_errors, width_comparisons, Beverloo,
    CaseResult, GeometryFits, WidthComparison,
};
use super::claims::{self, Claim, Verdict};
use super::numerics_check::{compare_all, NumericsComparison};
use super::plan::{Case, Profile};
use crate::ensemble_stats::fluctuation_split::{
    fluctuation_split, merge_adjacent, FluctuationSplit,
};
use grains::cg::filters::{rheology_region, FilterOptions};
use grains::cg::{Accumulator, BlockKind};
use grains::error::EngineError;
use grains::scene::SceneKind;
use grains::validation::flow::Estimate;

/// One finished case as the analysis reads it.
pub struct CaseInput<'a> {
    pub case: &'a Case,
    pub acc: &'a Accumulator,
    /// Whether the shipped steady state it started from met the steady criterion when it was
    /// made (None: it started from its own preparation).
    pub start_steady: Option<bool>,
}

/// Everything the report, the figures and fits.json show.
pub struct Findings {
    pub filters: FilterOptions,
    pub results: Vec<CaseResult>,
    /// One per geometry (incline, intruder, silo), then all data pooled.
    pub fits: Vec<GeometryFits>,
    pub beverloo: Option<Beverloo>,
    pub widths: Vec<WidthComparison>,
    pub claims: Vec<Claim>,
    /// Quick against paper numerics on the cases that have a paper-numerics accumulator.
    pub numerics: Option<NumericsComparison>,
    /// The intruder of the paper's figures (19.5°) measured as the placement scan measures
    /// each height: ψ above it, stagnant area, span of I.
    pub intruder: Option<crate::reproduce::placement::Placement>,
    /// Every verdict again under other analysis choices (`robustness`).
    pub robustness: Vec<Alternative>,
    /// Per case (in `results`' order), the within/between split of u² and T on its rheology
    /// region: how much of the fluctuations is slow wandering of the flow as a whole.
    pub splits: Vec<FluctuationSplit>,
}

/// The verdicts of every claim under one alternative analysis choice.
#[derive(Clone, Debug)]
pub struct Alternative {
    /// What differs from the main analysis.
    pub name: String,
    /// (claim id, verdict), in the claims' order.
    pub verdicts: Vec<(&'static str, Verdict)>,
}

/// Every claim's verdict on `inputs` under `filters` (fits with formal errors: no jackknife).
fn verdicts_of(
    inputs: &[CaseInput],
    filters: &FilterOptions,
) -> Option<Vec<(&'static str, Verdict)>> {
    let results: Vec<CaseResult> = inputs
        .iter()
        .map(|i| analyse_input(i, filters))
        .collect::<Result<_, _>>()
        .ok()?;
    let fits: Vec<GeometryFits> = claims::GEOMETRIES
        .iter()
        .map(|g| {
            let points: Vec<_> = results
                .iter()
                .filter(|r| r.case.geometry == *g && r.steady_blocks > 0)
                .flat_map(|r| r.points.iter())
                .collect();
            fit_points(g.name(), &points)
        })
        .collect();
    let widths: Vec<WidthComparison> = inputs
        .iter()
        .flat_map(|i| width_comparisons(i.case, i.acc, filters))
        .collect();
    Some(
        claims::check(&results, &held_out(inputs, filters), &fits, &widths)
            .iter()
            .map(|c| (c.id, c.verdict))
            .collect(),
    )
}

/// The claims that read only the paper's figure cases, silo D_o = 20 d and intruder 19.5°,
/// both of which the quick profile also has under the paper's numerics.
pub const FIGURE_CASE_CLAIMS: [&str; 9] = [
    "intruder_extensional",
    "intruder_shear_elsewhere",
    "streamlines_straight_surface",
    "streamlines_compressed",
    "silo_exit_extensional",
    "silo_rotational",
    "silo_psi_centreline",
    "psi_spans",
    "isochoric_coaxial",
];

/// The smallest factor k ≥ 2 that coarsens a case's sums exactly within 5 d.
fn wider(acc: &Accumulator) -> Option<(u32, Accumulator)> {
    (2u32..=5)
        .filter(|k| acc.header.grid.dy * *k as f64 <= 5.0 + 1e-9)
        .find_map(|k| grains::cg::coarsen::coarsen(acc, k).map(|a| (k, a)))
}

/// A collapse rule in words, by how it differs from the main rule.
fn rule_name(r: &super::collapse::CollapseRule) -> String {
    use super::collapse::RULE;
    if r.bins != RULE.bins {
        format!("{} bins", r.bins)
    } else if r.min_cells != RULE.min_cells {
        format!("≥ {} cells a bin", r.min_cells)
    } else {
        format!("degree {}", r.degree)
    }
}

/// The claims again under other analysis choices: the profile's error cap halved and doubled
/// (the filter that most changes which cells are kept); the kernel width (every case at the
/// smallest exact coarsening within 5 d); the paper's numerics for the claims that read only
/// the figure cases; and each alternative bin rule alone for the collapse claims. A claim an
/// alternative does not bear on is absent from it. The fits there carry formal errors only (no
/// jackknife), so a verdict that needs the jackknife's errors may differ for that reason alone.
fn robustness(
    inputs: &[CaseInput],
    filters: &FilterOptions,
    results: &[CaseResult],
    held: &[Vec<CaseResult>],
    paper_numerics: &[(String, Accumulator)],
) -> Vec<Alternative> {
    let mut out = Vec::new();
    if let Some(cap) = filters.max_relative_error {
        for factor in [0.5, 2.0] {
            let alternative = FilterOptions {
                max_relative_error: Some(cap * factor),
                ..*filters
            };
            if let Some(verdicts) = verdicts_of(inputs, &alternative) {
                out.push(Alternative {
                    name: format!("relative errors ≤ {:.1} %", 100.0 * cap * factor),
                    verdicts,
                });
            }
        }
    }
    let coarse: Vec<(u32, Accumulator)> = inputs.iter().filter_map(|i| wider(i.acc)).collect();
    if coarse.len() == inputs.len() {
        let wide: Vec<CaseInput> = inputs
            .iter()
            .zip(&coarse)
            .map(|(i, (_, acc))| CaseInput { acc, ..*i })
            .collect();
        let mut widths: Vec<String> = inputs
            .iter()
            .zip(&coarse)
            .map(|(i, (k, _))| {
                format!(
                    "{} {} d",
                    i.case.geometry.name(),
                    i.acc.header.grid.dy * *k as f64
                )
            })
            .collect();
        widths.dedup();
        if let Some(verdicts) = verdicts_of(&wide, filters) {
            out.push(Alternative {
                name: format!("kernel width w: {}", widths.join(", ")),
                verdicts,
            });
        }
    }
    let swapped: Vec<CaseInput> = inputs
        .iter()
        .map(
            |i| match paper_numerics.iter().find(|(n, _)| *n == i.case.name) {
                Some((_, acc)) => CaseInput { acc, ..*i },
                None => CaseInput { ..*i },
            },
        )
        .collect();
    let figure_cases_swapped = ["silo-20", "intruder-19.5"]
        .iter()
        .all(|n| paper_numerics.iter().any(|(p, _)| p == n));
    if figure_cases_swapped {
        if let Some(verdicts) = verdicts_of(&swapped, filters) {
            out.push(Alternative {
                name: "paper numerics (t_c/50; the figure cases' claims)".into(),
                verdicts: verdicts
                    .into_iter()
                    .filter(|(id, _)| FIGURE_CASE_CLAIMS.contains(id))
                    .collect(),
            });
        }
    }
    let c = super::claims_collapse::Collapses::of(results, held);
    for (k, rule) in super::collapse::ALTERNATIVE_RULES.iter().enumerate() {
        out.push(Alternative {
            name: format!("collapse rule: {}", rule_name(rule)),
            verdicts: super::claims_collapse::collapse_claims(&c.under_rule(k))
                .iter()
                .map(|c| (c.id, c.verdict))
                .collect(),
        });
    }
    out
}

impl Profile {
    /// The filters of a profile: the paper's; the quick profile's single runs rarely reach
    /// 1.5% errors, so it caps them at 5% (its caption says so); the tiny test profile keeps
    /// the geometric filters only, scaled to its small scenes.
    pub fn filters(self) -> FilterOptions {
        match self {
            Profile::Quick => FilterOptions {
                max_relative_error: Some(0.05),
                ..FilterOptions::PAPER
            },
            Profile::Tiny => FilterOptions {
                boundary_distance: Some(1.0),
                surface_distance: Some(2.0),
                max_relative_error: None,
            },
            Profile::Paper | Profile::Ensemble => FilterOptions::PAPER,
        }
    }
}

/// Analyses one case; a case whose shipped start never met the steady criterion keeps nothing.
pub fn analyse_input(
    input: &CaseInput,
    filters: &FilterOptions,
) -> Result<CaseResult, EngineError> {
    let mut result = analyse_case(input.case, input.acc, filters)?;
    if input.start_steady == Some(false) {
        // No block of it counts as steady, and nothing of it is averaged.
        result.steady_blocks = 0;
        result.points.clear();
        result.keep.iter_mut().for_each(|k| *k = false);
        result.exclusion = Some("its shipped start never met the steady criterion".into());
    }
    Ok(result)
}

/// Every case analysed again without block k, for each k below the fewest blocks of any case
/// (the delete-one-block samples of the collapse statistic); empty with fewer than 3 blocks or
/// when a sample cannot be analysed.
fn held_out(inputs: &[CaseInput], filters: &FilterOptions) -> Vec<Vec<CaseResult>> {
    let blocks = inputs.iter().map(|i| i.acc.blocks.len()).min().unwrap_or(0);
    if blocks < 3 {
        return Vec::new();
    }
    let sample = |k: usize| -> Result<Vec<CaseResult>, EngineError> {
        inputs
            .iter()
            .map(|i| {
                let mut acc = i.acc.clone();
                acc.blocks.remove(k);
                analyse_input(&CaseInput { acc: &acc, ..*i }, filters)
            })
            .collect()
    };
    (0..blocks)
        .map(sample)
        .collect::<Result<_, _>>()
        .unwrap_or_default()
}

/// The whole analysis of a profile's finished cases; `paper_numerics` holds, by case name, the
/// same cases averaged under the paper's numerics (the quick profile's comparison).
pub fn analyse(
    profile: Profile,
    inputs: &[CaseInput],
    paper_numerics: &[(String, Accumulator)],
) -> Result<Findings, EngineError> {
    analyse_with(profile.filters(), inputs, paper_numerics)
}

/// A run stored in finer time blocks than its case's plan (`plan::with_block_length`) merged
/// back into the plan's blocks; None where it holds the plan's (or is an ensemble).
fn in_plan_blocks(input: &CaseInput) -> Option<Accumulator> {
    let (stored, planned) = (
        input.acc.header.time_blocks,
        input.case.averaging.time_blocks,
    );
    (input.acc.header.kind == BlockKind::TimeBlock
        && stored > planned
        && stored.is_multiple_of(planned))
    .then(|| merge_adjacent(input.acc, (stored / planned) as usize))
}

/// `analyse` under the given filters (an ensemble's may be the paper's: `ensemble_verdicts`).
/// Runs stored in finer time blocks than their case's plan are analysed in the plan's blocks
/// (the same verdicts as runs made so, to the rounding of the sums' order), and only the
/// u² split reads the finer blocks.
pub fn analyse_with(
    filters: FilterOptions,
    fine: &[CaseInput],
    paper_numerics: &[(String, Accumulator)],
) -> Result<Findings, EngineError> {
    let merged = plan_blocks(fine);
    let inputs = &in_plan(fine, &merged)[..];
    let Verdicts {
        filters,
        results,
        fits,
        beverloo,
        widths,
        held_out,
        claims,
    } = verdicts_with(filters, inputs)?;
    let triples: Vec<(&Case, &Accumulator, &Accumulator)> = inputs
        .iter()
        .filter_map(|i| {
            paper_numerics
                .iter()
                .find(|(name, _)| *name == i.case.name)
                .map(|(_, acc)| (i.case, i.acc, acc))
        })
        .collect();
    let numerics = (!triples.is_empty()).then(|| compare_all(&triples, &filters));
    let intruder = inputs
        .iter()
        .find(|i| i.case.geometry == SceneKind::Intruder && i.case.parameter == 19.5)
        .and_then(|i| {
            crate::reproduce::placement::measure(
                i.case,
                i.acc,
                &filters,
                i.start_steady != Some(false),
            )
            .ok()
        });
    let robustness = robustness(inputs, &filters, &results, &held_out, paper_numerics);
    let splits = fine
        .iter()
        .zip(&results)
        .map(|(i, r)| {
            // On the blocks the verdicts use: a replica that never became steady would count
            // its transient as slow wandering.
            let region = rheology_region(&r.fields, &r.spec);
            let (steady, _) = crate::reproduce::analysis::steady_blocks(i.acc);
            fluctuation_split(&steady, r.spec.material.density, &region)
        })
        .collect();
    Ok(Findings {
        splits,
        robustness,
        intruder,
        numerics,
        filters,
        results,
        fits,
        beverloo,
        widths,
        claims,
    })
}

/// The claims' verdicts alone (no numerics comparison, robustness, intruder row or u² split):
/// `analyse_with`'s first half, which a shipped ensemble's columns need.
pub fn analyse_verdicts(
    filters: FilterOptions,
    fine: &[CaseInput],
) -> Result<Verdicts, EngineError> {
    let merged = plan_blocks(fine);
    verdicts_with(filters, &in_plan(fine, &merged))
}

/// Each input's blocks merged into its plan's, where stored finer (`in_plan_blocks`).
fn plan_blocks(fine: &[CaseInput]) -> Vec<Option<Accumulator>> {
    fine.iter().map(in_plan_blocks).collect()
}

/// The inputs read in their plan's blocks (`merged` from `plan_blocks`).
fn in_plan<'a>(fine: &[CaseInput<'a>], merged: &'a [Option<Accumulator>]) -> Vec<CaseInput<'a>> {
    fine.iter()
        .zip(merged)
        .map(|(i, m)| CaseInput {
            acc: m.as_ref().unwrap_or(i.acc),
            ..*i
        })
        .collect()
}

/// The analysis every verdict rests on: each case's fields and kept cells, the fits (with
/// jackknife errors), the Beverloo fit, the kernel-width comparisons, the delete-one-block
/// results and the claims.
pub struct Verdicts {
    pub filters: FilterOptions,
    pub results: Vec<CaseResult>,
    /// One per geometry (incline, intruder, silo), then all data pooled.
    pub fits: Vec<GeometryFits>,
    pub beverloo: Option<Beverloo>,
    pub widths: Vec<WidthComparison>,
    /// Every case analysed again with each block left out in turn.
    pub held_out: Vec<Vec<CaseResult>>,
    pub claims: Vec<Claim>,
}

fn verdicts_with(filters: FilterOptions, inputs: &[CaseInput]) -> Result<Verdicts, EngineError> {
    let results: Vec<CaseResult> = inputs
        .iter()
        .map(|i| analyse_input(i, &filters))
        .collect::<Result<_, _>>()?;
    let mut fits = Vec::new();
    for g in claims::GEOMETRIES {
        let points: Vec<_> = results
            .iter()
            .filter(|r| r.case.geometry == g && r.steady_blocks > 0)
            .flat_map(|r| r.points.iter())
            .collect();
        let mut f = fit_points(g.name(), &points);
        let of_g: Vec<(&Case, &Accumulator)> = inputs
            .iter()
            .filter(|i| i.case.geometry == g)
            .map(|i| (i.case, i.acc))
            .collect();
        f.jackknife = jackknife_errors(g.name(), &of_g, &filters);
        fits.push(f);
    }
    let pooled: Vec<_> = results.iter().flat_map(|r| r.points.iter()).collect();
    fits.push(fit_points("all", &pooled));
    let silo: Vec<(f64, Estimate)> = results
        .iter()
        .filter(|r| r.case.geometry == SceneKind::Silo)
        .filter_map(|r| r.discharge.map(|w| (r.case.parameter, w)))
        .collect();
    let beverloo = fit_beverloo(&silo);
    let widths: Vec<WidthComparison> = inputs
        .iter()
        .flat_map(|i| width_comparisons(i.case, i.acc, &filters))
        .collect();
    let held_out = held_out(inputs, &filters);
    let claims = claims::check(&results, &held_out, &fits, &widths);
    Ok(Verdicts {
        filters,
        results,
        fits,
        beverloo,
        widths,
        held_out,
        claims,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ensemble_stats::fluctuation_split::tests::wandering;
    use crate::reproduce::plan::{cases, with_block_length};
    use grains::cg::accumulator::{Block, Sum};

    /// `blocks` blocks of 5 time units whose layer wanders by k / 100 in block k.
    fn stored(kind: BlockKind, blocks: u64) -> Accumulator {
        let wander: Vec<f64> = (0..blocks).map(|k| k as f64 / 100.0).collect();
        wandering(&wander, 5.0, kind)
    }

    /// A run stored in blocks of 5 (`--block-time 5`) is read by the verdicts in its plan's
    /// 10 blocks of 50, each the sum of ten; a run in the plan's blocks and an ensemble are
    /// read as stored.
    #[test]
    fn finer_stored_blocks_are_merged_back_into_the_plans() {
        let planned = cases(Profile::Quick);
        let case = planned.iter().find(|c| c.name == "incline-17.5").unwrap();
        assert_eq!(case.averaging.time_blocks, 10);
        let fine = stored(BlockKind::TimeBlock, 100);
        let input = |acc| CaseInput {
            case,
            acc,
            start_steady: None,
        };
        let merged = in_plan_blocks(&input(&fine)).unwrap();
        assert_eq!((merged.blocks.len(), merged.header.time_blocks), (10, 10));
        let group = &fine.blocks[10..20];
        assert_eq!(
            merged.blocks[1].samples,
            group.iter().map(|b| b.samples).sum::<u64>()
        );
        let momentum = |b: &Block| b.sums[Sum::MomX as usize];
        let summed = group.iter().map(momentum).fold(0.0, |a, m| a + m);
        assert_eq!(momentum(&merged.blocks[1]), summed);
        let as_planned = stored(BlockKind::TimeBlock, 10);
        assert_eq!(in_plan_blocks(&input(&as_planned)), None);
        let ensemble = stored(BlockKind::Replica { total: 100 }, 100);
        assert_eq!(in_plan_blocks(&input(&ensemble)), None);
        // The plan the runs were made under says 100 blocks: what they store.
        let fine_plan = with_block_length(planned.clone(), 5.0).unwrap();
        let fine_case = fine_plan.iter().find(|c| c.name == "incline-17.5").unwrap();
        assert_eq!(fine_case.averaging.time_blocks, fine.header.time_blocks);
    }
}
