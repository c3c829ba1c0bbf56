//! The reproduction's text outputs: fits.json, manifest.json (every digest), and the report
//! (verdicts, fitted parameters, per-case tables, figures), all from the analysed data.

use super::figs::FigureFile;
use super::report::{self, Block};
use super::runs::CaseRun;
use crate::error::CliResult;
use crate::files;
use grains::validation::flow::Estimate;
use grains::SceneKind;
use grains_study::reproduce::analysis::{Beverloo, CaseResult, GeometryFits};
use grains_study::reproduce::claims::{self, Claim};
use grains_study::reproduce::numerics_check::NumericsComparison;
use grains_study::reproduce::Profile;
use grains_study::rheology::FitResult;
use serde_json::{json, Value};
use std::path::Path;

pub struct Summary<'a> {
    pub profile: Profile,
    pub out: &'a Path,
    pub results: &'a [CaseResult],
    pub runs: &'a [CaseRun],
    pub fits: &'a [GeometryFits],
    pub beverloo: Option<Beverloo>,
    pub claims: &'a [Claim],
    pub figures: &'a [FigureFile],
    pub run_seconds: f64,
    pub numerics: Option<&'a NumericsComparison>,
    pub numerics_manifest: &'a super::paper_numerics::Manifest,
    pub intruder: Option<&'a grains_study::reproduce::placement::Placement>,
    pub robustness: &'a [grains_study::reproduce::findings::Alternative],
    /// Per case, the within/between split of u² and T.
    pub splits: &'a [grains_study::ensemble_stats::fluctuation_split::FluctuationSplit],
    /// A shipped replica ensemble's verdicts (None: none shipped).
    pub ensemble: Option<&'a super::ensemble_set::ShippedEnsemble>,
}

fn est(e: Estimate) -> Value {
    json!({ "value": e.value, "error": e.error })
}

fn fit_json(f: &Result<FitResult, String>) -> Value {
    match f {
        Ok(r) => serde_json::to_value(r).expect("fit serialises"),
        Err(e) => json!({ "error": e }),
    }
}

fn pm(e: Estimate, digits: usize) -> String {
    if e.error.is_finite() {
        format!("{:.*} ± {:.*}", digits, e.value, digits, e.error)
    } else {
        format!("{:.*}", digits, e.value)
    }
}

pub fn write_all(s: &Summary) -> CliResult<()> {
    let fits = json!({
        "profile": s.profile.name(),
        "caption": s.profile.caption(),
        "geometries": s.fits.iter().map(|f| json!({
            "name": f.name,
            "cells": f.points,
            "mu_of_i": fit_json(&f.mu),
            "phi_of_i": fit_json(&f.phi),
            "jackknife_errors": f.jackknife.as_ref().map(|j| json!({
                "mu_of_i": j.mu_errors, "phi_of_i": j.phi_errors,
                "method": "delete-one-block jackknife over the cases' time blocks or replicas",
            })),
        })).collect::<Vec<_>>(),
        "beverloo": s.beverloo.map(|b| json!({
            "model": "W = C (D_o - k)^1.5, W in grains per sqrt(d/g)",
            "C": est(b.c), "k": est(b.k), "chi2_reduced": b.chi2_reduced,
        })),
        "bagnold": s.results.iter().filter_map(|r| r.profile.as_ref().map(|p| json!({
            "case": r.case.name,
            "model": "v_x = v_b + A (H^1.5 - (H - y')^1.5)",
            "surface": p.surface,
            "v_b": p.fit.map(|f| json!({"value": f.values[0], "error": f.errors[0]})),
            "A": p.fit.map(|f| json!({"value": f.values[1], "error": f.errors[1]})),
            "chi2_reduced": p.fit.map(|f| f.chi2_reduced),
            "mean_over_surface_velocity": p.mean_over_surface,
        }))).collect::<Vec<_>>(),
        "cases": s.results.iter().map(|r| json!({
            "case": r.case.name,
            "kept_cells": r.points.len(),
            "blocks": r.blocks,
            "steady_blocks": r.steady_blocks,
            "mu": est(r.mu), "phi": est(r.phi), "inertial": est(r.inertial),
            "fluidity": est(r.fluidity), "stress_ratio": est(r.stress_ratio),
            "discharge": r.discharge.map(est),
            "time_block_drift": r.drift.map(|d| json!({
                "method": "least-squares trend of the time blocks' mean speed against their order; Student's t, blocks - 2 degrees of freedom",
                "blocks": d.blocks, "relative_change": d.relative_change, "t": d.t, "p": d.p,
                "drifts": d.drifts(),
            })),
        })).collect::<Vec<_>>(),
        "numerics_comparison": s.numerics.map(|n| json!({
            "method": "bulk values over the cells both sides keep, delete-one-block jackknife errors; Holm's step-down over all rows",
            "alpha": n.joint.alpha,
            "rows": n.rows.iter().zip(&n.joint.adjusted).map(|(r, adj)| json!({
                "case": r.case, "quantity": r.quantity,
                "quick": est(r.quick), "paper": est(r.paper),
                "z": r.z(), "p": r.p_value(), "holm_adjusted_p": adj,
            })).collect::<Vec<_>>(),
            "rejected": n.joint.rejected.len(),
            "skipped": n.skipped.iter().map(|(c, why)| json!({"case": c, "why": why})).collect::<Vec<_>>(),
        })),
        "intruder_19_5": s.intruder.map(|p| serde_json::to_value(p).expect("serialises")),
        "claims": s.claims.iter().map(|c| json!({
            "id": c.id, "claim": c.claim, "criterion": c.criterion,
            "verdict": c.verdict.word(), "evidence": c.evidence,
        })).collect::<Vec<_>>(),
        "untested": claims::UNTESTED.iter().map(|(claim, why)| json!({"claim": claim, "why": why})).collect::<Vec<_>>(),
        "robustness": robustness_json(s.claims, s.robustness),
        "ensemble": s.ensemble.map(|e| ensemble_json(s.claims, e)),
    });
    let text = serde_json::to_string_pretty(&fits).expect("json") + "\n";
    files::write_atomic(&s.out.join("fits.json"), text.as_bytes())?;

    let manifest = json!({
        "command": crate::manifest::command_line(),
        "profile": s.profile.name(),
        "provenance": crate::manifest::provenance(),
        "threads": rayon::current_num_threads(),
        "run_wall_seconds_this_invocation": s.run_seconds,
        "cases": s.results.iter().zip(s.runs).map(|(r, run)| json!({
            "case": r.case.name,
            "spec_digest": run.acc.header.spec_digest,
            "accumulator_blake3": blake3::hash(&run.acc.encode()).to_hex().to_string(),
            "steady_start_digest": run.start_digest,
            "branched_from": run.acc.header.branch.as_ref().map(|b| json!({
                "mother_digest": b.mother_digest, "mother_time": b.mother_time,
                "kick": b.kick, "branch_time": run.acc.header.settle_time,
            })),
            "replicas_or_blocks": r.blocks,
            "settled_at": run.acc.blocks.iter().map(|b| b.settled_at).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "figures": s.figures.iter().map(|f| json!({
            "name": f.name,
            "files": f.files.iter().map(|p| p.strip_prefix(s.out).unwrap_or(p).display().to_string()).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&manifest).expect("json") + "\n";
    files::write_atomic(&s.out.join("manifest.json"), text.as_bytes())?;
    report::write(&blocks(s), s.out)
}

fn blocks(s: &Summary) -> Vec<Block> {
    let mut b = Vec::new();
    for section in [
        verdicts,
        fitted_laws,
        per_case,
        errors_and_ensemble,
        silo_discharge,
        incline_profiles,
        figures_and_command,
    ] {
        section(s, &mut b);
    }
    b
}

/// The title, the verdict table and the caution when the numerics test rejects; the model choices.
fn verdicts(s: &Summary, b: &mut Vec<Block>) {
    b.extend(vec![
        Block::Title("grains: reproduction of Bhateja & Khakhar's 2D rheology study".into()),
        Block::Para(format!("{}. Every number below is computed from the runs in this directory (fits.json holds them all; manifest.json the digests). Made by {}.", s.profile.caption(), crate::manifest::provenance_line())),
        Block::Heading("Verdicts on the paper's claims".into()),
        Block::Table {
            head: vec!["claim".into(), "verdict".into(), "criterion".into(), "evidence".into()],
            rows: s.claims.iter().map(|c| vec![c.claim.to_string(), c.verdict.word().to_string(), c.criterion.clone(), c.evidence.clone()]).collect(),
        },
    ]);
    b.push(Block::Para(format!(
        "Not tested ({} statements of the paper): {}.",
        claims::UNTESTED.len(),
        claims::UNTESTED
            .iter()
            .map(|(claim, why)| format!("\"{claim}\": {why}"))
            .collect::<Vec<_>>()
            .join("; ")
    )));
    if let Some(caution) = drift_caution(s.results) {
        b.push(Block::Para(caution));
    }
    b.extend(robustness_blocks(s.claims, s.robustness));
    if let Some(n) = s.numerics.filter(|n| !n.joint.rejected.is_empty()) {
        b.push(Block::Para(format!(
            "CAUTION: these verdicts come from the quick profile's numerics, and they do not \
             answer like the paper's: {} (section \"Quick against paper numerics\"; \
             docs/numerics-comparison.md has the cause and the numerics that agree).",
            n.summary()
        )));
    }
    b.extend(super::model_choices::blocks(s.profile, s.fits));
    b.extend(super::model_choices::intruder_sector_blocks(s.results));
}

/// The caution under the verdicts when single runs drift over their average (`study::drift`):
/// their errors come from the spread of time blocks that are not draws of one state.
fn drift_caution(results: &[CaseResult]) -> Option<String> {
    use grains_study::ensemble_stats::drift::DRIFT_LEVEL;
    let drifting: Vec<String> = results
        .iter()
        .filter_map(|r| r.drift.filter(|d| d.drifts()).map(|d| (r, d)))
        .map(|(r, d)| format!("{} {}", r.case.name, d.described()))
        .collect();
    let tested = results.iter().filter(|r| r.drift.is_some()).count();
    (!drifting.is_empty()).then(|| {
        format!(
            "CAUTION: in {} of the {tested} single runs the time blocks' mean speed trends \
             over the average (least-squares slope over its error, Student's t, p < \
             {DRIFT_LEVEL}; the change between the first and last blocks): {}. Each still met \
             the steady criterion (\"steady\" in this report: windows within its tolerance), \
             but its blocks are ordered, by a slow approach or by a swing slower than the \
             average, so their spread understates the uncertainty: verdicts that rest on these \
             cases are weaker than their σ says. Running them longer, or as ensembles of \
             independent replicas (the paper profile), is the remedy.",
            drifting.len(),
            drifting.join(", ")
        )
    })
}

/// The fitted laws per geometry, with formal and jackknife errors.
fn fitted_laws(s: &Summary, b: &mut Vec<Block>) {
    b.extend([
        Block::Heading("Fitted laws".into()),
        Block::Para("μ(I) = μ_s + (μ_m − μ_s)/(1 + I₀/I) and φ(I) = φ_m − b Iⁿ, weighted by the cells' effective variance σ² = σ_y² + (dy/dI)² σ_I²; formal parameter errors scaled by √χ²_red treat cells as independent. The jackknife column leaves out one block (time block or replica) of every case at a time and refits: it includes the correlation of neighbouring cells. `all` pools every geometry.".into()),
    ]);
    let params = |f: &Result<FitResult, String>| match f {
        Ok(r) => {
            r.names
                .iter()
                .zip(r.values.iter().zip(&r.errors))
                .map(|(n, (v, e))| format!("{n} = {v:.4} ± {e:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
                + &format!(" (χ²_red {:.2})", r.chi2_reduced)
        }
        Err(e) => format!("no fit: {e}"),
    };
    let jack = |f: &GeometryFits| match f.jackknife.as_ref().map(|j| (&j.mu_errors, &j.phi_errors))
    {
        Some((m, p)) => format!(
            "μ_s ± {:.4}, μ_m ± {:.4}, I₀ ± {:.4}; φ_m ± {:.4}, b ± {:.4}, n ± {:.4}",
            m[0], m[1], m[2], p[0], p[1], p[2]
        ),
        // Said, not a bare dash: a reader must not take a missing error for a small one.
        None => "none: fewer than 3 blocks, or a refit with one block left out failed".into(),
    };
    b.push(Block::Table {
        head: vec![
            "data".into(),
            "cells".into(),
            "μ(I)".into(),
            "φ(I)".into(),
            "jackknife errors".into(),
        ],
        rows: s
            .fits
            .iter()
            .map(|f| {
                vec![
                    f.name.clone(),
                    f.points.to_string(),
                    params(&f.mu),
                    params(&f.phi),
                    jack(f),
                ]
            })
            .collect(),
    });
}

/// The per-case table, the exclusions, the intruder and the numerics comparison.
fn per_case(s: &Summary, b: &mut Vec<Block>) {
    b.push(Block::Heading(
        "Per case (kept cells: the paper's filters)".into(),
    ));
    b.push(Block::Table {
        head: [
            "case",
            "steady blocks",
            "kept cells",
            "μ",
            "φ",
            "I",
            "f",
            "−σxy/σyy",
            "tan θ",
        ]
        .map(String::from)
        .to_vec(),
        rows: s
            .results
            .iter()
            .map(|r| {
                // −σxy/σyy = tan θ is the incline's identity; in the silo it means nothing.
                let (ratio, tan) = match r.case.geometry {
                    SceneKind::Silo => (String::new(), String::new()),
                    _ => (
                        pm(r.stress_ratio, 4),
                        format!("{:.4}", r.case.parameter.to_radians().tan()),
                    ),
                };
                let none = r.points.is_empty();
                let show = |e: Estimate, d: usize| if none { "—".to_string() } else { pm(e, d) };
                vec![
                    r.case.name.clone(),
                    format!("{}/{}", r.steady_blocks, r.blocks),
                    r.points.len().to_string(),
                    show(r.mu, 4),
                    show(r.phi, 4),
                    show(r.inertial, 4),
                    show(r.fluidity, 3),
                    if none { "—".to_string() } else { ratio },
                    tan,
                ]
            })
            .collect(),
    });
    b.push(Block::Para(exclusions(s.results, &s.profile.filters())));
    if let Some(p) = s.intruder {
        b.extend(intruder_blocks(p, s.fits));
    }
    if let Some(n) = s.numerics {
        b.extend(numerics_blocks(n, s.numerics_manifest));
    }
}

/// A shipped ensemble in fits.json: where it came from, its cases (replicas, steady, median
/// relative error, kept cells under each filter) and every claim's three verdicts.
pub(super) fn ensemble_json(
    single: &[Claim],
    e: &super::ensemble_set::ShippedEnsemble,
) -> serde_json::Value {
    let f = &e.findings;
    let verdict = |v: &Option<(grains_study::reproduce::verdict::Verdict, String)>| {
        v.as_ref()
            .map(|(v, ev)| json!({"verdict": v.word(), "evidence": ev}))
    };
    json!({
        "source": e.source,
        "cases": f.cases.iter().map(|c| {
            let (replicas, steady) = e.replicas_of(&c.name).unzip();
            json!({
                "case": c.name, "replicas": replicas, "steady_replicas": steady,
                "median_relative_error": c.median_relative_error,
                "kept_cells_single_run_filters": c.kept_same_filters,
                "kept_cells_paper_filters": c.kept_paper_filters,
            })
        }).collect::<Vec<_>>(),
        "claims": e.verdict_pairs(single).iter().map(|p| json!({
                "id": p.id, "single_runs": p.single.word(),
                "ensemble_single_run_filters": verdict(&p.ensemble),
                "ensemble_paper_filters": verdict(&p.ensemble_paper_filters),
            })).collect::<Vec<_>>(),
    })
}

/// Where each case's errors come from, the u² split, and the verdicts of a shipped ensemble.
fn errors_and_ensemble(s: &Summary, b: &mut Vec<Block>) {
    b.extend(super::ensemble_blocks::fluctuation_blocks(
        s.results, s.splits,
    ));
    b.extend(super::ensemble_blocks::verdict_pair_blocks(
        s.claims, s.ensemble,
    ));
}

/// The silo discharge rate and its Beverloo fit (beyond the paper).
fn silo_discharge(s: &Summary, b: &mut Vec<Block>) {
    let silo: Vec<&CaseResult> = s.results.iter().filter(|r| r.discharge.is_some()).collect();
    if !silo.is_empty() {
        b.push(Block::Heading("Silo discharge (beyond the paper)".into()));
        let mut text = "Rate = steady mass flux through horizontal lines of the bulk (5 d above the base to 10 d below the fill), in grains per √(d/g).".to_string();
        if let Some(bv) = s.beverloo {
            text += &format!(
                " Beverloo fit W = C (D_o − k d)^{{3/2}}: k = {} d, C = {} (χ²_red {:.2}).",
                pm(bv.k, 2),
                pm(bv.c, 3),
                bv.chi2_reduced
            );
        }
        b.push(Block::Para(text));
        b.push(Block::Table {
            head: vec!["case".into(), "discharge rate".into()],
            rows: silo
                .iter()
                .map(|r| vec![r.case.name.clone(), pm(r.discharge.expect("filtered"), 2)])
                .collect(),
        });
    }
}

/// The incline velocity profiles with Bagnold fits (beyond the paper).
fn incline_profiles(s: &Summary, b: &mut Vec<Block>) {
    let inclines: Vec<&CaseResult> = s.results.iter().filter(|r| r.profile.is_some()).collect();
    if !inclines.is_empty() {
        b.push(Block::Heading(
            "Incline velocity profiles (beyond the paper)".into(),
        ));
        b.push(Block::Para("Bagnold fit v_x = v_b + A (H^{3/2} − (H − y')^{3/2}) below the top 2 d; Bagnold without slip has ⟨v⟩/v_surface = 3/5.".into()));
        b.push(Block::Table {
            head: [
                "case",
                "surface height",
                "v_b",
                "A",
                "χ²_red",
                "⟨v⟩/v_surface",
            ]
            .map(String::from)
            .to_vec(),
            rows: inclines
                .iter()
                .map(|r| {
                    let p = r.profile.as_ref().expect("filtered");
                    let (vb, a, chi) = match p.fit {
                        Some(f) => (
                            format!("{:.3} ± {:.3}", f.values[0], f.errors[0]),
                            format!("{:.5} ± {:.5}", f.values[1], f.errors[1]),
                            format!("{:.2}", f.chi2_reduced),
                        ),
                        None => ("no fit".into(), String::new(), String::new()),
                    };
                    vec![
                        r.case.name.clone(),
                        format!("{:.1}", p.surface),
                        vb,
                        a,
                        chi,
                        format!("{:.3}", p.mean_over_surface),
                    ]
                })
                .collect(),
        });
    }
}

/// The figures with their captions, and the command that made the report.
fn figures_and_command(s: &Summary, b: &mut Vec<Block>) {
    b.push(Block::Heading("Figures".into()));
    for f in s.figures {
        let rel = |ext: &str| {
            f.files
                .iter()
                .find(|p| p.extension().is_some_and(|e| e == ext))
                .map(|p| p.strip_prefix(s.out).unwrap_or(p).display().to_string())
                .unwrap_or_default()
        };
        b.push(Block::Figure {
            caption: f.caption.clone(),
            svg: rel("svg"),
            png: rel("png"),
        });
    }
    b.push(Block::Heading("Reproducing this report".into()));
    b.push(Block::Code(format!(
        "{}\n# fields per case: fields/NAME/fields.csv and fields.vti; runs: cases/NAME/",
        crate::manifest::command_line()
    )));
}

/// What was left out of the averages and fits, and why.
fn exclusions(results: &[CaseResult], filters: &grains::cg::filters::FilterOptions) -> String {
    let mut parts: Vec<String> = results
        .iter()
        .filter_map(|r| {
            r.exclusion
                .as_ref()
                .map(|why| format!("{}: no cell kept ({why})", r.case.name))
        })
        .collect();
    parts.extend(
        results
            .iter()
            .filter(|r| r.exclusion.is_none() && r.steady_blocks < r.blocks)
            .map(|r| {
                format!(
                    "{}: {} of {} blocks dropped (not steady)",
                    r.case.name,
                    r.blocks - r.steady_blocks,
                    r.blocks
                )
            }),
    );
    parts.extend(
        results
            .iter()
            .filter(|r| r.exclusion.is_none() && r.points.is_empty())
            .map(|r| format!("{}: steady, but no cell passes the filters", r.case.name)),
    );
    use grains_study::reproduce::analysis::{MIN_INERTIAL, MOMENTUM_TOLERANCE};
    // 100 × 0.03 is 3.0000000000000004 in binary: percentages rounded to 1e-6.
    let percent = |x: f64| (1e8 * x).round() / 1e6;
    let head = format!(
        "Exclusions: only blocks that met the steady criterion (kinetic energy and mean \
         speed) are averaged, and an incline out of momentum balance (bulk −σxy/σyy more \
         than {} % + 2σ from tan θ; for the intruder, in the cells 5 d above its top) or \
         creeping (bulk I < {MIN_INERTIAL:e}) keeps no cell; of the others, only cells within \
         the filters ({}; the silo's distance to a boundary is to its base line, over the \
         orifice too) are kept.",
        percent(MOMENTUM_TOLERANCE),
        super::filter_words(filters)
    );
    let head = format!("{head} {}", beside_stagnant_words(results, filters));
    if parts.is_empty() {
        format!("{head} Every case's blocks met the steady criterion.")
    } else {
        format!("{head} Dropped: {}.", parts.join("; "))
    }
}

/// How many cells the stagnant-zone filter leaves out, per geometry and case.
fn beside_stagnant_words(
    results: &[CaseResult],
    filters: &grains::cg::filters::FilterOptions,
) -> String {
    use grains_study::reproduce::stagnant::STAGNANT_FRACTION;
    let Some(distance) = filters.boundary_distance else {
        return String::new();
    };
    let per_geometry: Vec<String> = [SceneKind::Incline, SceneKind::Intruder, SceneKind::Silo]
        .iter()
        .map(|g| {
            let of: Vec<&CaseResult> = results.iter().filter(|r| r.case.geometry == *g).collect();
            let cases: Vec<String> = of
                .iter()
                .filter(|r| r.stagnant_cells > 0)
                .map(|r| {
                    format!(
                        "{}: {} stagnant, {} left out",
                        r.case.name, r.stagnant_cells, r.beside_stagnant
                    )
                })
                .collect();
            format!(
                "{} {} cells{}",
                g.name(),
                of.iter().map(|r| r.beside_stagnant).sum::<usize>(),
                if cases.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", cases.join(", "))
                }
            )
        })
        .collect();
    format!(
        "A stagnant zone bounds the flow as a wall does, so the boundary distance applies to it \
         too: cells whose centre lies within {distance} d of a stagnant cell's square (inside the material, |V| + 2σ below \
         {}% of its case's fastest cell) are left out — {}.",
        100.0 * STAGNANT_FRACTION,
        per_geometry.join("; ")
    )
}

/// The quick-against-paper-numerics section: one row per case and quantity, the joint test.
fn numerics_blocks(
    n: &NumericsComparison,
    manifest: &super::paper_numerics::Manifest,
) -> Vec<Block> {
    let cost: Vec<String> = manifest
        .accumulator
        .iter()
        .map(|e| {
            format!(
                "{}: relaxed {} t{}, {:.0} s on one core",
                e.case,
                e.relaxed,
                if e.steady { "" } else { " (NOT steady)" },
                e.wall_seconds
            )
        })
        .collect();
    let mut b = vec![
        Block::Heading("Quick against paper numerics".into()),
        Block::Para(format!(
            "The same cases averaged under the paper's numerics (k_n = 1e6 mg/d, dt = t_c/50), \
             started from the quick profile's steady states and relaxed until steady, then \
             averaged exactly as the quick runs (same time, kernel width, time blocks and \
             filters), shipped in golden/paper-numerics/ ({}). Bulk values over the cells both \
             sides keep; errors from a delete-one-block jackknife; z = difference over the \
             combined error. Joint test: {}.",
            cost.join("; "),
            n.summary()
        )),
        Block::Table {
            head: [
                "case",
                "quantity",
                "quick numerics",
                "paper numerics",
                "z",
                "Holm-adjusted p",
            ]
            .map(String::from)
            .to_vec(),
            rows: n
                .rows
                .iter()
                .zip(&n.joint.adjusted)
                .map(|(r, adj)| {
                    vec![
                        r.case.clone(),
                        r.quantity.to_string(),
                        pm(r.quick, 4),
                        pm(r.paper, 4),
                        format!("{:+.2}", r.z()),
                        format!("{adj:.3}"),
                    ]
                })
                .collect(),
        },
    ];
    if !n.skipped.is_empty() {
        b.push(Block::Para(format!(
            "Not compared: {}.",
            n.skipped
                .iter()
                .map(|(c, why)| format!("{c} ({why})"))
                .collect::<Vec<_>>()
                .join("; ")
        )));
    }
    b
}

/// The intruder of the paper's figures: ψ above it, its stagnant area, its μ(I) fit.
fn intruder_blocks(
    p: &grains_study::reproduce::placement::Placement,
    fits: &[GeometryFits],
) -> Vec<Block> {
    use grains_study::reproduce::claims_flow::{INTRUDER_BAND, STAGNANT_FRACTION};
    let psi = p
        .psi_above
        .map_or("no cell with a defined ψ".to_string(), |(m, e, n)| {
            format!("{m:+.3} ± {e:.3} over {n} cells")
        });
    let fit = match fits
        .iter()
        .find(|f| f.name == "intruder")
        .map(|f| (&f.mu, &f.jackknife))
    {
        Some((Ok(r), Some(j))) => {
            let rel = (j.mu_errors[2] / r.values[2]).abs();
            format!(
                "the μ(I) fit of 18, 19 and 19.5° pooled gives I₀ = {:.3} ± {:.3} (jackknife, \
                 {:.0} % relative){}",
                r.values[2],
                j.mu_errors[2],
                100.0 * rel,
                if grains_study::reproduce::analysis::determined(r.values[2], j.mu_errors[2]) {
                    String::new()
                } else {
                    format!(
                        ": not determined (above {:.0} %)",
                        100.0 * grains_study::reproduce::analysis::UNDETERMINED_RELATIVE_ERROR
                    )
                }
            )
        }
        Some((Ok(r), None)) => format!(
            "the μ(I) fit of 18, 19 and 19.5° pooled gives I₀ = {:.3} ± {:.3} (formal; no \
             jackknife)",
            r.values[2], r.errors[2]
        ),
        Some((Err(e), _)) => format!(
            "no μ(I) fit determines I₀ ({}; {} kept cells of 18, 19 and 19.5° pooled): at \
             19.5° they span only I = {:.3}–{:.3}, a stretch of the curve too short and too far \
             below saturation for three parameters, and no placement scanned does better \
             (docs/intruder-placement.md: one angle's fit is undetermined at every height); \
             the paper draws fits only for the incline and the silo",
            e.split(" (").next().unwrap_or(e),
            fits.iter()
                .find(|f| f.name == "intruder")
                .map_or(0, |f| f.points),
            p.inertial_min,
            p.inertial_max
        ),
        None => "no intruder data".into(),
    };
    vec![
        Block::Heading("Intruder (θ = 19.5°)".into()),
        Block::Para(format!(
            "Centre {} d above the base line (the placement of the Model choices). ψ in the band \
             above it (cells above its centre within {INTRUDER_BAND} d of its surface, the ψ map \
             unfiltered): {psi}. Stagnant area (cells inside the material whose speed |V| + 2σ \
             stays below {}% of the surface speed): {:.0} d². Kept cells: {}, I = {:.3}–{:.3}; {fit}.",
            p.height,
            100.0 * STAGNANT_FRACTION,
            p.stagnant_area,
            p.kept,
            p.inertial_min,
            p.inertial_max
        )),
    ]
}

/// Each verdict beside its verdicts under the alternative analysis choices, and whether it is
/// stable or turns with a choice.
/// A claim's verdict under each alternative (None: the alternative does not bear on it) and
/// whether it is stable: every alternative that bears on it gives the same verdict (one that
/// does not bear on it neither holds nor turns it).
fn under_alternatives<'a>(
    c: &Claim,
    alternatives: &'a [grains_study::reproduce::findings::Alternative],
) -> (Vec<Option<&'a str>>, bool) {
    let others: Vec<Option<&str>> = alternatives
        .iter()
        .map(|a| a.verdicts.iter().find(|v| v.0 == c.id).map(|v| v.1.word()))
        .collect();
    let stable = others.iter().flatten().all(|o| *o == c.verdict.word());
    (others, stable)
}

/// The robustness table in fits.json: the alternatives' names, and per claim its verdict
/// under each (null where one does not bear on it) and whether it is stable.
fn robustness_json(
    claims: &[Claim],
    alternatives: &[grains_study::reproduce::findings::Alternative],
) -> serde_json::Value {
    json!({
        "alternatives": alternatives.iter().map(|a| a.name.clone()).collect::<Vec<_>>(),
        "claims": claims.iter().map(|c| {
            let (others, stable) = under_alternatives(c, alternatives);
            json!({"id": c.id, "verdict": c.verdict.word(), "under": others, "stable": stable})
        }).collect::<Vec<_>>(),
    })
}

fn robustness_blocks(
    claims: &[Claim],
    alternatives: &[grains_study::reproduce::findings::Alternative],
) -> Vec<Block> {
    if alternatives.is_empty() {
        return Vec::new();
    }
    let mut head = vec!["claim".to_string(), "verdict".to_string()];
    head.extend(alternatives.iter().map(|a| a.name.clone()));
    head.push("under every choice".into());
    let rows = claims
        .iter()
        .map(|c| {
            let (others, stable) = under_alternatives(c, alternatives);
            let mut row = vec![c.id.to_string(), c.verdict.word().to_string()];
            row.extend(others.iter().map(|o| o.unwrap_or("—").to_string()));
            row.push(if stable { "stable" } else { "turns" }.into());
            row
        })
        .collect();
    vec![
        Block::Heading("Robustness: the verdicts under other analysis choices".into()),
        Block::Para(
            "Each verdict again under the alternatives the quick runs allow, the fits there with \
             formal errors (no jackknife): the cells' relative-error cap halved and doubled; the \
             kernel width, every case at the smallest exact coarsening of its sums within 5 d \
             (the incline's one column 2 d, the intruder's 25 columns only 5 d, the silo's 2 d \
             cells 4 d); the paper's numerics (k_n = 1e6, t_c/50), for the claims that read \
             only the figure cases silo D_o = 20 d and intruder 19.5°, whose paper-numerics runs \
             are shipped (golden/paper-numerics; the other claims would mix numerics: —); and \
             each of the six alternative bin rules alone, for the claims the collapse statistic \
             decides (— elsewhere). Not a column: the T definition (u with both velocity \
             components, or per component u/√2) multiplies every f by one constant, which no \
             criterion reads (each compares ln f across groups, or ratios of slopes), so no \
             verdict can turn with it; fluctuations about the cell's mean velocity instead of \
             the locally linear one would need the fields recomputed in the engine; γ_t: the \
             calibration scans' other γ_t have no fields, only per-angle bulk values, so their \
             incline-only verdicts are in the Model choices. A verdict is stable when every \
             alternative that bears on it gives the same."
                .into(),
        ),
        Block::Table { head, rows },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains_study::reproduce::findings::Alternative;
    use grains_study::reproduce::verdict::Verdict;

    fn claim(id: &'static str, verdict: Verdict) -> Claim {
        Claim {
            id,
            claim: "a claim",
            criterion: String::new(),
            verdict,
            evidence: String::new(),
        }
    }

    /// A claim is stable when every alternative that bears on it agrees with its verdict;
    /// one that does not bear on it (null) neither holds nor turns it.
    #[test]
    fn fits_json_robustness_says_which_verdicts_turn() {
        let claims = [claim("a", Verdict::Agrees), claim("b", Verdict::Disagrees)];
        let alternatives = [
            Alternative {
                name: "cap ×2".into(),
                verdicts: vec![("a", Verdict::Agrees), ("b", Verdict::Undecided)],
            },
            Alternative {
                name: "5 bins".into(),
                verdicts: vec![("a", Verdict::Agrees)],
            },
        ];
        let json = robustness_json(&claims, &alternatives);
        assert_eq!(json["alternatives"], json!(["cap ×2", "5 bins"]));
        assert_eq!(json["claims"][0]["under"], json!(["agrees", "agrees"]));
        assert_eq!(json["claims"][0]["stable"], true);
        assert_eq!(json["claims"][1]["under"], json!(["cannot decide", null]));
        assert_eq!(json["claims"][1]["stable"], false);
    }
}
