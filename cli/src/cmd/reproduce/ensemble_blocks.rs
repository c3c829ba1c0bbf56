//! The report's sections on where the errors come from: each case's error source and the
//! within/between split of u² and T (`grains_study::ensemble_stats::fluctuation_split`), and
//! every claim's single-run verdict beside a shipped ensemble's
//! (`grains_study::reproduce::ensemble_verdicts`).

use super::ensemble_set::ShippedEnsemble;
use super::report::Block;
use grains::cg::filters::FilterOptions;
use grains_study::ensemble_stats::fluctuation_split::{FluctuationSplit, Share, SPLIT_LENGTHS};
use grains_study::reproduce::analysis::CaseResult;
use grains_study::reproduce::claims::Claim;
use grains_study::reproduce::ensemble_verdicts::VerdictPair;
use grains_study::reproduce::verdict::Verdict;

fn percent(s: Option<Share>, t: bool) -> String {
    s.map_or("—".into(), |s| {
        format!(
            "{:.1} % ({})",
            100.0 * if t { s.t_between } else { s.u2_between },
            s.groups
        )
    })
}

/// Per case: the error source, u² and T about the mean field of all its data (the verdicts'
/// definition), and the between share at 10, 50 and 200 time units (or between replicas).
pub fn fluctuation_blocks(results: &[CaseResult], splits: &[FluctuationSplit]) -> Vec<Block> {
    let mut head = vec![
        "case".to_string(),
        "errors from".into(),
        "cells".into(),
        "u²".into(),
    ];
    head.extend(SPLIT_LENGTHS.iter().map(|l| format!("u² between, {l}")));
    head.push("u² between replicas".into());
    head.push("T".into());
    head.extend(SPLIT_LENGTHS.iter().map(|l| format!("T between, {l}")));
    head.push("T between replicas".into());
    let rows = results
        .iter()
        .zip(splits)
        .map(|(r, s)| {
            let mut row = vec![
                r.case.name.clone(),
                r.errors.described(),
                s.cells.to_string(),
                format!("{:.4}", s.u2),
            ];
            row.extend(s.at.iter().map(|&a| percent(a, false)));
            row.push(percent(s.replicas, false));
            row.push(format!("{:.3}", s.t));
            row.extend(s.at.iter().map(|&a| percent(a, true)));
            row.push(percent(s.replicas, true));
            row
        })
        .collect();
    let correlated = results
        .iter()
        .filter(|r| r.errors.described().ends_with("(correlated)"))
        .count();
    vec![
        Block::Heading("Where the errors come from; slow wandering in u² and T".into()),
        Block::Para(format!(
            "Every error in this report is the spread between a case's blocks. {correlated} of \
             the {} cases' blocks are adjacent time blocks of one run (\"correlated\": \
             neighbouring blocks share the flow's slow wandering, so their spread understates \
             the uncertainty), {} cases' are independent replicas. u² and T are measured as \
             the verdicts use them, about the mean field of all the case's data (the paper's \
             definition, about the ensemble's mean field). The between share at L is the part of \
             u² (or of T) that comes from the mean field moving between groups of L time units \
             of adjacent blocks: 1 − Σ within / Σ total over the rheology region's cells, the \
             within part each group's fluctuations about its own mean field (T within: over the \
             pooled γ̇); the number of groups in brackets; \"—\" where L is no whole multiple of \
             the stored blocks or the run holds fewer than two groups of L (finer blocks: \
             `grains reproduce --block-time 5`, in a new folder). Only the steady blocks (those \
             the verdicts use) are split. The share is an upper bound on the wandering: the \
             between part also holds each group mean's own sampling noise (about u²/N_eff of \
             the group), largest for short groups and slow cells. Were all of a share s \
             wandering, it would raise T by 1/√(1 − s) and lower f = 1/(μT) by √(1 − s) \
             against grain-scale agitation alone.",
            results.len(),
            results.len() - correlated
        )),
        Block::Table { head, rows },
    ]
}

/// Every claim's single-run verdict beside the shipped ensemble's under the same filters and
/// under the paper's, with the numbers of each, after a table of the ensemble's cases; a
/// paragraph saying none is shipped when there is none.
pub fn verdict_pair_blocks(single: &[Claim], ensemble: Option<&ShippedEnsemble>) -> Vec<Block> {
    let mut b = vec![Block::Heading(
        "Single runs against the replica ensemble".into(),
    )];
    let Some(e) = ensemble else {
        b.push(Block::Para(
            "No ensemble shipped: every verdict above comes from one run per case, its time \
             blocks standing in for replicas."
                .into(),
        ));
        return b;
    };
    let f = &e.findings;
    let cap = FilterOptions::PAPER
        .max_relative_error
        .expect("the paper caps errors");
    b.push(Block::Para(format!(
        "The same claims checked on the replica ensemble {} (errors from the spread between \
         independent replicas), twice: with the single runs' filters (relative errors ≤ {}), so \
         that a verdict the ensemble turns there is turned by the replicas alone, and with the \
         paper's (≤ {:.1} %), which the paper applies to its replica averages. Per case: its \
         replicas (steady: met the criterion by the maximum settle; the others are kept, never \
         replaced), the median over its rheology region of the largest relative error of μ, φ, \
         I and f, and the cells each filter keeps.",
        e.source,
        f.same_filters
            .filters
            .max_relative_error
            .map_or("uncapped".to_string(), |c| format!("{:.1} %", 100.0 * c)),
        100.0 * cap,
    )));
    b.push(Block::Table {
        head: [
            "case",
            "replicas",
            "steady",
            "median relative error",
            "kept, single runs' filters",
            "kept, paper's filters",
        ]
        .map(String::from)
        .to_vec(),
        rows: f
            .cases
            .iter()
            .map(|c| {
                let (n, steady) = e
                    .replicas_of(&c.name)
                    .map_or(("—".into(), "—".into()), |(n, s)| {
                        (n.to_string(), s.to_string())
                    });
                vec![
                    c.name.clone(),
                    n,
                    steady,
                    format!("{:.2} %", 100.0 * c.median_relative_error),
                    c.kept_same_filters.to_string(),
                    c.kept_paper_filters.to_string(),
                ]
            })
            .collect(),
    });
    let pairs = e.verdict_pairs(single);
    let ids = |pick: &dyn Fn(&VerdictPair) -> bool| -> String {
        let v: Vec<&str> = pairs.iter().filter(|p| pick(p)).map(|p| p.id).collect();
        if v.is_empty() {
            "0".into()
        } else {
            format!("{} ({})", v.len(), v.join(", "))
        }
    };
    b.push(Block::Para(format!(
        "Of {} verdicts, the replicas turn {}; the paper's filters then turn {}.",
        pairs.len(),
        ids(&|p| p.changed()),
        ids(&|p| p.changed_by_filters()),
    )));
    let verdict = |v: &Option<(Verdict, String)>| {
        v.as_ref().map_or(
            ("—".to_string(), "not checked on the ensemble".to_string()),
            |(v, ev)| (v.word().to_string(), ev.clone()),
        )
    };
    b.push(Block::Table {
        head: [
            "claim",
            "single runs",
            "single-run evidence",
            "ensemble",
            "ensemble evidence",
            "ensemble, paper's filters",
            "evidence, paper's filters",
        ]
        .map(String::from)
        .to_vec(),
        rows: pairs
            .iter()
            .map(|p| {
                let (v, ev) = verdict(&p.ensemble);
                let (vp, evp) = verdict(&p.ensemble_paper_filters);
                vec![
                    p.claim.to_string(),
                    p.single.word().to_string(),
                    p.single_evidence.clone(),
                    v,
                    ev,
                    vp,
                    evp,
                ]
            })
            .collect(),
    });
    b
}
