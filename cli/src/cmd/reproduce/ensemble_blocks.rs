//! The report's sections on where the errors come from: each case's error source and the
//! within/between split of u² and T (`grains_study::ensemble_stats::fluctuation_split`), and
//! every claim's single-run verdict beside a shipped ensemble's
//! (`grains_study::reproduce::ensemble_verdicts`).

use super::report::Block;
use grains_study::ensemble_stats::fluctuation_split::{FluctuationSplit, Share, SPLIT_LENGTHS};
use grains_study::reproduce::analysis::CaseResult;
use grains_study::reproduce::claims::Claim;
use grains_study::reproduce::ensemble_verdicts::pair_verdicts;

/// A shipped ensemble's verdicts and why it was filtered as it was.
pub struct EnsembleVerdicts<'a> {
    pub claims: &'a [Claim],
    pub filters: &'a str,
    /// Where it came from (a path or manifest line).
    pub source: &'a str,
}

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

/// Every claim's single-run verdict beside the shipped ensemble's, with the numbers of each;
/// a paragraph saying none is shipped when there is none.
pub fn verdict_pair_blocks(single: &[Claim], ensemble: Option<&EnsembleVerdicts>) -> Vec<Block> {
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
    let pairs = pair_verdicts(single, Some(e.claims));
    let changed: Vec<&str> = pairs.iter().filter(|p| p.changed()).map(|p| p.id).collect();
    b.push(Block::Para(format!(
        "The same claims checked on the replica ensemble {} (errors from the spread between \
         independent replicas), analysed with {}. {} of {} verdicts change{}.",
        e.source,
        e.filters,
        changed.len(),
        pairs.len(),
        if changed.is_empty() {
            String::new()
        } else {
            format!(": {}", changed.join(", "))
        }
    )));
    b.push(Block::Table {
        head: [
            "claim",
            "single runs",
            "single-run evidence",
            "ensemble",
            "ensemble evidence",
        ]
        .map(String::from)
        .to_vec(),
        rows: pairs
            .iter()
            .map(|p| {
                let (v, ev) = p.ensemble.as_ref().map_or(
                    ("—".to_string(), "not checked on the ensemble".to_string()),
                    |(v, ev)| (v.word().to_string(), ev.clone()),
                );
                vec![
                    p.claim.to_string(),
                    p.single.word().to_string(),
                    p.single_evidence.clone(),
                    v,
                    ev,
                ]
            })
            .collect(),
    });
    b
}
