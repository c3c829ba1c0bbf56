//! The reproduction's pipeline: the cases' runs, their fields, the fits, the figures, the
//! report and the stored-verdict check, in that order.

use super::{cost, figs, paper_numerics, runs, steady_set, summary};
use crate::error::{CliError, CliResult};
use crate::files;
use grains::ensemble::Shard;
use grains_study::reproduce::findings::{self, CaseInput, Findings};
use grains_study::reproduce::plan::{cases_with, AverageTimes, ReplicaCounts};
use grains_study::reproduce::{cases, Case, Profile, Start};
use std::path::PathBuf;
use std::time::Instant;

pub struct ReproducePlan {
    pub profile: Profile,
    /// `--replicas` as given (ensemble and tiny profiles).
    pub replicas: Option<String>,
    /// `--average` as given (ensemble and tiny profiles).
    pub average: Option<String>,
    pub out: PathBuf,
    pub shard: Option<String>,
    pub make_steady: bool,
    /// Only the cases whose name starts with this (with `make_steady`).
    pub only: Option<String>,
    pub steady_dir: Option<PathBuf>,
    /// Only analyse what is in DIR (no runs).
    pub analyse_only: bool,
    /// Where to write the finished cases' merged parts and their manifest (`--ship`).
    pub ship: Option<PathBuf>,
    /// Print the plan and its measured cost, then stop.
    pub plan_only: bool,
    /// Every replica from its own preparation (no mother runs).
    pub from_rest: bool,
    pub checkpoint_every: f64,
    /// A stored fits.json whose verdicts this run must reproduce.
    pub check: Option<PathBuf>,
    /// Time units per stored time block of every single run (None: the profile's).
    pub block_time: Option<f64>,
}

/// The whole pipeline: the quick profile's steady states (with `make_steady`), or the plan,
/// the runs, and (once every case has its accumulator) the analysis and the report.
pub fn run(plan: &ReproducePlan) -> CliResult<()> {
    let steady_dir = plan
        .steady_dir
        .clone()
        .unwrap_or_else(steady_set::default_dir);
    if plan.make_steady {
        return make_steady(plan, &steady_dir);
    }
    let shard = shard_of(plan)?;
    // The stored verdicts are read (and refused if unusable) before hours of runs, not after.
    let stored = match &plan.check {
        Some(path) => Some(load_check(path, plan.profile)?),
        None => None,
    };
    if plan.from_rest && plan.profile == Profile::Quick {
        return Err(CliError::BadInput(
            "invalid --from-rest with --profile quick: the quick profile is one run per case \
             from a shipped steady state; --from-rest applies to the ensembles of the paper \
             and ensemble profiles"
                .into(),
        ));
    }
    let (counts, average) = case_options(plan)?;
    let all = cases_with(plan.profile, counts, average);
    let all = if plan.from_rest {
        grains_study::reproduce::plan::from_rest(all, plan.profile)
    } else {
        all
    };
    let all = only_cases(all, plan)?;
    if plan.ship.is_some() && (plan.profile == Profile::Quick || plan.only.is_some()) {
        return Err(CliError::BadInput(
            "invalid --ship with --profile quick or --only: it ships every case of an ensemble"
                .into(),
        ));
    }
    // The runs store their blocks as --block-time asks; the analysis reads them in the
    // profile's blocks (`findings::analyse`).
    let planned = all.clone();
    let all = match plan.block_time {
        Some(length) => grains_study::reproduce::plan::with_block_length(all, length)?,
        None => all,
    };
    println!("reproduce: {}", plan.profile.caption());
    if plan.profile == Profile::Quick {
        // The shipped ensemble is read verified, never rerun: a bad file fails here.
        super::ensemble_set::verify_for_quick()?;
    }
    cost::print_plan(&all, plan.profile, &steady_dir)?;
    if plan.plan_only {
        return Ok(());
    }
    // One writer per reproduction folder, or per shard of it (shards on other hosts share it);
    // its cases' folders are its own.
    let lock_name = match &plan.shard {
        Some(_) => format!("reproduce-shard-{}-of-{}.lock", shard.index, shard.count),
        None => files::LOCK.to_string(),
    };
    let _lock = files::WriterLock::take(&plan.out, &lock_name)?;
    let start = Instant::now();
    let runs = run_cases(plan, &all, shard, &steady_dir)?;
    let run_seconds = start.elapsed().as_secs_f64();
    if plan.only.is_some() {
        // Some cases only: a study of them alone is no reproduction.
        println!("runs of the cases --only names done; nothing analysed (run without --only)");
        return Ok(());
    }
    let Some(runs) = all_finished(&all, runs, shard) else {
        return Ok(());
    };
    if let Some(dest) = &plan.ship {
        let made = super::ensemble_set::Made {
            profile: plan.profile,
            replicas: counts,
            average,
            cases: &all,
        };
        super::ensemble_set::ship(&made, &runs, dest)?;
    }
    let (study, numerics_manifest) = analyse(plan, &planned, &runs)?;
    if let Some(signal) = crate::interrupt::received() {
        // A signal during the analysis: the runs are kept; the report is not written.
        return Err(CliError::Interrupted {
            signal,
            message: format!(
                "interrupted by {} during the analysis: every run is kept in {}; rerun the \
                 same command to analyse and report",
                crate::interrupt::name(signal),
                plan.out.display()
            ),
        });
    }
    report(plan, &runs, study, &numerics_manifest, run_seconds, stored)
}

/// `--make-steady`: the quick profile's steady checkpoints (those of the cases `--only` names).
fn make_steady(plan: &ReproducePlan, steady_dir: &std::path::Path) -> CliResult<()> {
    let quick: Vec<Case> = cases(Profile::Quick)
        .into_iter()
        .filter(|c| c.start == Start::Steady)
        .filter(|c| {
            plan.only
                .as_ref()
                .is_none_or(|p| c.name.starts_with(p.as_str()))
        })
        .collect();
    if quick.is_empty() {
        return Err(CliError::BadInput(format!(
            "invalid --only = {}: no quick case's name starts with it",
            plan.only.as_deref().unwrap_or("")
        )));
    }
    steady_set::make(&quick, steady_dir, plan.only.is_some())
}

/// The cases `--only` names (all without it); one that names none is refused.
fn only_cases(all: Vec<Case>, plan: &ReproducePlan) -> CliResult<Vec<Case>> {
    let Some(prefix) = &plan.only else {
        return Ok(all);
    };
    if plan.analyse_only {
        return Err(CliError::BadInput(
            "invalid --only with --analyse-only: the analysis reads every case".into(),
        ));
    }
    let names: Vec<String> = all.iter().map(|c| c.name.clone()).collect();
    // A whole case name is that case alone (intruder-19 is not also intruder-19.5).
    let exact = names.iter().any(|n| n == prefix);
    let these: Vec<Case> = all
        .into_iter()
        .filter(|c| match exact {
            true => c.name == *prefix,
            false => c.name.starts_with(prefix.as_str()),
        })
        .collect();
    if these.is_empty() {
        return Err(CliError::BadInput(format!(
            "invalid --only = {prefix}: allowed the start of a case name of --profile {} ({})",
            plan.profile.name(),
            names.join(", ")
        )));
    }
    Ok(these)
}

/// The replicas per case and the averaging times: the profile's, or `--replicas` and
/// `--average` over them (ensemble and tiny profiles only: the paper profile is the paper's
/// protocol as it stands, the quick one a run per case).
fn case_options(plan: &ReproducePlan) -> CliResult<(ReplicaCounts, AverageTimes)> {
    let adjustable = matches!(plan.profile, Profile::Ensemble | Profile::Tiny);
    for (option, given) in [("--replicas", &plan.replicas), ("--average", &plan.average)] {
        if let (Some(text), false) = (given, adjustable) {
            return Err(CliError::BadInput(format!(
                "invalid {option} = {text} with --profile {}: {option} is an option of \
                 --profile ensemble (the paper's protocol on the fast numerics)",
                plan.profile.name()
            )));
        }
    }
    let own = ReplicaCounts::of(plan.profile);
    let counts = match &plan.replicas {
        Some(text) => own.with_options(text)?,
        None => own,
    };
    let average = match &plan.average {
        Some(text) => AverageTimes::parse(text)?,
        None => AverageTimes::default(),
    };
    Ok((counts, average))
}

/// The shard `--shard` names (the whole study without it); the quick profile refuses one.
fn shard_of(plan: &ReproducePlan) -> CliResult<Shard> {
    Ok(match &plan.shard {
        None => Shard::WHOLE,
        Some(s) if plan.profile == Profile::Quick => {
            return Err(CliError::BadInput(format!(
                "invalid --shard = {s} with --profile quick: the quick profile is one run per \
                 case from a shipped steady state; shard the paper or ensemble profile"
            )))
        }
        Some(s) => Shard::parse(s)?,
    })
}

/// Every case's run: made (or resumed) here, or with `--analyse-only` the ones already in DIR.
fn run_cases(
    plan: &ReproducePlan,
    all: &[Case],
    shard: Shard,
    steady_dir: &std::path::Path,
) -> CliResult<Vec<Option<runs::CaseRun>>> {
    if plan.analyse_only {
        runs::collect_existing(all, plan.profile, &plan.out)
    } else {
        runs::run_all(
            all,
            &runs::RunOptions {
                profile: plan.profile,
                out: &plan.out,
                shard,
                steady_dir,
                checkpoint_every: plan.checkpoint_every,
            },
        )
    }
}

/// The runs when every case has one; otherwise says which are missing (other shards' parts).
fn all_finished(
    all: &[Case],
    runs: Vec<Option<runs::CaseRun>>,
    shard: Shard,
) -> Option<Vec<runs::CaseRun>> {
    let missing: Vec<&str> = all
        .iter()
        .zip(&runs)
        .filter(|(_, r)| r.is_none())
        .map(|(c, _)| c.name.as_str())
        .collect();
    if !missing.is_empty() {
        println!(
            "runs of shard {}/{} done; not analysed yet (parts missing): {}",
            shard.index,
            shard.count,
            missing.join(", ")
        );
        return None;
    }
    Some(runs.into_iter().map(|r| r.expect("checked")).collect())
}

/// The study of the runs (fields, fits, claims) and each case's fields written to
/// DIR/fields/NAME; also the manifest of the paper's numerics the quick profile compares with.
fn analyse(
    plan: &ReproducePlan,
    all: &[Case],
    runs: &[runs::CaseRun],
) -> CliResult<(Findings, paper_numerics::Manifest)> {
    let inputs: Vec<CaseInput> = all
        .iter()
        .zip(runs)
        .map(|(case, run)| CaseInput {
            case,
            acc: &run.acc,
            start_steady: run.start_steady,
        })
        .collect();
    // The quick profile reports itself against the paper's numerics on the shipped cases.
    let (numerics_manifest, paper) = if plan.profile == Profile::Quick {
        paper_numerics::load()?
    } else {
        Default::default()
    };
    let study = findings::analyse(plan.profile, &inputs, &paper)?;
    // What the analysis used: the steady blocks' fields and the cells it kept (the study's
    // averaging is the box kernel at spacing = w).
    for r in &study.results {
        crate::fields_out::write_fields(
            &r.fields,
            &r.keep,
            &grains::cg::kernel::Kernel::box_of(r.fields.grid.dy),
            &plan.out.join("fields").join(&r.case.name),
        )?;
    }
    Ok((study, numerics_manifest))
}

/// The figures, fits.json, manifest.json and the report; prints the verdicts and, with
/// `--check`, compares them with the stored ones.
fn report(
    plan: &ReproducePlan,
    runs: &[runs::CaseRun],
    findings: Findings,
    numerics_manifest: &paper_numerics::Manifest,
    run_seconds: f64,
    stored: Option<StoredVerdicts>,
) -> CliResult<()> {
    let Findings {
        filters: opts,
        results,
        fits,
        beverloo,
        widths: _,
        claims: verdicts,
        numerics,
        intruder,
        robustness,
        splits,
    } = findings;
    // The quick report sets a shipped replica ensemble's verdicts beside its own (verified,
    // never rerun; none while only the stand-in is shipped).
    let ensemble = if plan.profile == Profile::Quick {
        super::ensemble_set::findings(opts)?
    } else {
        None
    };
    let snapshots: Vec<Option<PathBuf>> = runs.iter().map(|r| r.snapshot.clone()).collect();
    let figures = figs::make_all(
        &plan.out.join("figures"),
        &figs::Inputs {
            profile: plan.profile,
            cases: &results,
            fits: &fits,
            beverloo,
            snapshots: &snapshots,
            filters: opts,
        },
    )?;
    summary::write_all(&summary::Summary {
        profile: plan.profile,
        out: &plan.out,
        results: &results,
        runs,
        fits: &fits,
        beverloo,
        claims: &verdicts,
        figures: &figures,
        run_seconds,
        numerics: numerics.as_ref(),
        intruder: intruder.as_ref(),
        numerics_manifest,
        robustness: &robustness,
        splits: &splits,
        ensemble: ensemble.as_ref(),
    })?;
    for c in &verdicts {
        println!("{:<18} {:<14} {}", c.id, c.verdict.word(), c.evidence);
    }
    println!("report {}", plan.out.join("report.md").display());
    match &stored {
        Some(s) => check_verdicts(&verdicts, s),
        None => Ok(()),
    }
}

/// A stored fits.json's verdicts (`--check`): (claim id, verdict) pairs and the file's path.
struct StoredVerdicts {
    path: PathBuf,
    claims: Vec<(String, String)>,
}

/// Reads `--check`'s fits.json, refusing (exit 2) a missing or unreadable file, one of another
/// profile, and one with no verdicts (a check of nothing passes nothing).
fn load_check(path: &std::path::Path, profile: Profile) -> CliResult<StoredVerdicts> {
    let bad = |m: String| CliError::BadInput(format!("--check {}: {m}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let stored: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not a fits.json ({e})")))?;
    let Some(list) = stored["claims"].as_array() else {
        return Err(bad("no \"claims\" list (not a fits.json)".into()));
    };
    match stored["profile"].as_str() {
        Some(p) if p == profile.name() => {}
        Some(p) => {
            return Err(bad(format!(
                "its verdicts are of profile {p}, this run is of profile {}",
                profile.name()
            )))
        }
        None => return Err(bad("no \"profile\" (not a fits.json)".into())),
    }
    if list.is_empty() {
        return Err(bad("no stored verdicts (an empty \"claims\" list)".into()));
    }
    let claims = list
        .iter()
        .enumerate()
        .map(|(k, c)| match (c["id"].as_str(), c["verdict"].as_str()) {
            (Some(id), Some(v)) if !id.is_empty() => Ok((id.to_string(), v.to_string())),
            _ => Err(bad(format!("claim {k} has no \"id\" and \"verdict\""))),
        })
        .collect::<CliResult<_>>()?;
    Ok(StoredVerdicts {
        path: path.to_path_buf(),
        claims,
    })
}

/// Compares the verdicts with a stored fits.json: every claim there must have the same verdict
/// here (claims new in this build are listed but do not fail the check).
fn check_verdicts(
    verdicts: &[grains_study::reproduce::claims::Claim],
    stored: &StoredVerdicts,
) -> CliResult<()> {
    let (claims, expected) = (&stored.claims, &stored.path);
    let mut changed = Vec::new();
    for (id, was) in claims {
        match verdicts.iter().find(|v| v.id == id) {
            Some(v) if v.verdict.word() == was => {}
            Some(v) => changed.push(format!("{id}: {was} -> {}", v.verdict.word())),
            None => changed.push(format!("{id}: {was} -> (claim no longer checked)")),
        }
    }
    if changed.is_empty() {
        println!(
            "check: all {} stored verdicts reproduced ({})",
            claims.len(),
            expected.display()
        );
        Ok(())
    } else {
        Err(CliError::Failure(format!(
            "check: {} verdict(s) changed against {}: {}",
            changed.len(),
            expected.display(),
            changed.join("; ")
        )))
    }
}

/// The filters in words, for the figure captions and the report's exclusions.
pub fn filter_words(f: &grains::cg::filters::FilterOptions) -> String {
    let mut parts = Vec::new();
    if let Some(b) = f.boundary_distance {
        parts.push(format!("{b} d from boundaries"));
    }
    if let Some(s) = f.surface_distance {
        parts.push(format!("{s} d below the surface"));
    }
    if let Some(e) = f.max_relative_error {
        parts.push(format!("relative errors ≤ {}%", 100.0 * e));
    }
    parts.join(", ")
}
