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
use crate::ensemble_stats::fluctuation_split::{fluctuation_split, FluctuationSplit};
use grains::cg::filters::{rheology_region, FilterOptions};
use grains::cg::Accumulator;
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

/// The claims again with the profile's error cap halved and doubled (the filter that most
/// changes which cells are kept). The fits there carry formal errors only (no jackknife), so a
/// verdict that needs the jackknife's errors may differ for that reason alone.
fn robustness(inputs: &[CaseInput], filters: &FilterOptions) -> Vec<Alternative> {
    let Some(cap) = filters.max_relative_error else {
        return Vec::new();
    };
    [0.5, 2.0]
        .iter()
        .filter_map(|&factor| {
            let alternative = FilterOptions {
                max_relative_error: Some(cap * factor),
                ..*filters
            };
            let results: Vec<CaseResult> = inputs
                .iter()
                .map(|i| analyse_input(i, &alternative))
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
                .flat_map(|i| width_comparisons(i.case, i.acc, &alternative))
                .collect();
            let verdicts = claims::check(&results, &held_out(inputs, &alternative), &fits, &widths)
                .iter()
                .map(|c| (c.id, c.verdict))
                .collect();
            Some(Alternative {
                name: format!("relative errors ≤ {:.1} %", 100.0 * cap * factor),
                verdicts,
            })
        })
        .collect()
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
            Profile::Paper => FilterOptions::PAPER,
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

/// `analyse` under the given filters (an ensemble's may be the paper's: `ensemble_verdicts`).
pub fn analyse_with(
    filters: FilterOptions,
    inputs: &[CaseInput],
    paper_numerics: &[(String, Accumulator)],
) -> Result<Findings, EngineError> {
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
    let robustness = robustness(inputs, &filters);
    let splits = inputs
        .iter()
        .zip(&results)
        .map(|(i, r)| {
            let region = rheology_region(&r.fields, &r.spec);
            fluctuation_split(i.acc, r.spec.material.density, &region)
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
