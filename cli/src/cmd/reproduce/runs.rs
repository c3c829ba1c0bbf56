//! The simulation half of `reproduce`: each case in DIR/cases/NAME/, resumable.
//! - quick (from a shipped steady state): one run with time blocks; DIR/cases/NAME/state.ckpt
//!   carries the averaging while it runs, cg.acc is written when it ends.
//! - paper, tiny (from scratch): an ensemble per case (`grains ensemble` underneath, so the
//!   same replicas/, part-I-of-N.acc files and merge); a complete set of parts found in the
//!   case directory (e.g. copied from the shards' machines) is merged and used as it is. A
//!   branched case first makes its mother state (`mother.rs`, DIR/cases/NAME/mother/; each
//!   shard makes the same bits, or takes a mother.ckpt copied there); files of any shard
//!   branched from another mother (one since made anew) are removed before replicas run.

use super::steady_set::{self, Manifest};
use crate::error::{CliError, CliResult};
use crate::runner::replicas::{self, EnsemblePlan, StaleReplicas};
use crate::runner::{self, RunPlan};
use grains::cg::averaging::ATTACHMENT;
use grains::cg::{Accumulator, Averaging};
use grains::ensemble::Shard;
use grains::{SceneSpec, World};
use grains_study::reproduce::{Case, Profile, Start};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

pub fn case_dir(out: &Path, case: &Case) -> PathBuf {
    out.join("cases").join(&case.name)
}

/// What the analysis reads of a finished case.
pub struct CaseRun {
    pub acc: Accumulator,
    /// A state to draw (the run's end state, or the first replica's).
    pub snapshot: Option<PathBuf>,
    /// Digest of the steady checkpoint a quick case started from.
    pub start_digest: Option<String>,
    /// Whether that checkpoint met the steady criterion when it was made (None: no such start).
    pub start_steady: Option<bool>,
}

pub struct RunOptions<'a> {
    pub profile: Profile,
    pub out: &'a Path,
    pub shard: Shard,
    pub steady_dir: &'a Path,
    pub checkpoint_every: f64,
}

/// Runs (or resumes) every case; returns the finished ones in case order (None: this
/// invocation ran only a shard of it, or its parts are incomplete).
pub fn run_all(cases: &[Case], opts: &RunOptions) -> CliResult<Vec<Option<CaseRun>>> {
    let quick: Vec<&Case> = cases.iter().filter(|c| c.start == Start::Steady).collect();
    let manifest = if quick.is_empty() {
        Manifest::default()
    } else {
        steady_set::shipped()?
    };
    // Every shipped start is verified before anything runs, so a bad file fails in seconds.
    let starts: Vec<(SceneSpec, World, steady_set::Entry)> = quick
        .iter()
        .map(|c| steady_set::load(c, opts.steady_dir, &manifest))
        .collect::<CliResult<_>>()?;
    // Quick cases are single runs: run them side by side, one per worker.
    let quick_runs: Vec<CliResult<CaseRun>> = quick
        .par_iter()
        .zip(starts)
        // One case per job: rayon would otherwise run neighbouring cases of one split
        // sequentially on one thread (measured: 13.5 and 14.5 ran one after the other).
        .with_max_len(1)
        .map(|(c, (spec, world, entry))| run_from_steady(c, opts, &spec, world, entry))
        .collect();
    let mut quick_runs = quick_runs.into_iter();
    let mut out = Vec::new();
    for case in cases {
        out.push(match case.start {
            Start::Steady => Some(quick_runs.next().expect("one per quick case")?),
            // Ensembles parallelise over their replicas; cases one after the other.
            Start::Scratch | Start::Branched => run_ensemble(case, opts)?,
        });
    }
    Ok(out)
}

/// A finished accumulator at `path` for this spec and averaging plan (a file from other
/// settings — another kernel width or averaging time — is not reused).
fn finished_acc(path: &Path, spec_toml: &str, case: &Case) -> Option<Accumulator> {
    let acc = Accumulator::decode(&std::fs::read(path).ok()?).ok()?;
    same_settings(&acc.header, spec_toml, case).then_some(acc)
}

/// Whether an accumulator header was made by this spec and averaging plan.
fn same_settings(h: &grains::cg::Header, spec_toml: &str, case: &Case) -> bool {
    let plan = &case.averaging;
    let kernel = grains::cg::kernel::Kernel {
        shape: plan.kernel,
        width: plan.cg_width,
    };
    let grid = grains::SceneSpec::from_toml(spec_toml)
        .and_then(|spec| grains::cg::averaging::kernel_grid(&spec, &kernel, plan.spacing));
    // By identity, not text: a header written under an older scene format of the same values
    // (format 2 → 3 changed a default, not a value a full spec holds) is the same run.
    let same_spec = match (
        grains::SceneSpec::from_toml(&h.spec_toml),
        grains::SceneSpec::from_toml(spec_toml),
    ) {
        (Ok(a), Ok(b)) => a.same_identity(&b),
        _ => false,
    };
    // How the runs began, too: parts of prepared replicas are not a branched case's (nor the
    // other way round), nor are parts settled otherwise.
    same_spec
        && grid.is_ok_and(|g| g == h.grid)
        && h.kernel == kernel
        && h.average_time == plan.average_time
        && h.sample_every == plan.sample_every
        && h.settle_time == plan.settle_time
        && h.steady == plan.steady
        && h.steady_reference == plan.steady.and(plan.steady_reference)
        && h.branch.is_some() == (case.start == Start::Branched)
}

fn run_from_steady(
    case: &Case,
    opts: &RunOptions,
    spec: &SceneSpec,
    start: World,
    entry: steady_set::Entry,
) -> CliResult<CaseRun> {
    let dir = case_dir(opts.out, case);
    let spec_toml = spec.identity_toml();
    let acc_path = dir.join("cg.acc");
    let ckpt = dir.join("state.ckpt");
    let done = |acc| CaseRun {
        acc,
        snapshot: Some(ckpt.clone()),
        start_digest: Some(entry.digest.clone()),
        start_steady: Some(entry.steady_at.is_some()),
    };
    if let Some(acc) = finished_acc(&acc_path, &spec_toml, case) {
        eprintln!("{}: finished before, kept", case.name);
        return Ok(done(acc));
    }
    let resumed = std::fs::read(&ckpt)
        .ok()
        .and_then(|b| grains::Checkpoint::decode(&b).ok());
    // Resume only an unfinished averaging of these settings (a leftover end state of other
    // settings starts over from the steady state).
    let resumable = resumed.and_then(|ck| {
        let avg = Averaging::decode(ck.attachment(ATTACHMENT)?).ok()?;
        (ck.spec.same_identity(spec)
            && same_settings(&avg.acc.header, &spec_toml, case)
            && avg.remaining_steps(&World::restore(&ck).ok()?) > 0)
            .then_some((ck, avg))
    });
    let (mut world, averaging) = match resumable {
        Some((ck, avg)) => {
            eprintln!(
                "{}: resuming at t = {:.1}",
                case.name,
                ck.body.state.step as f64 * start.dt()
            );
            (World::restore(&ck)?, avg)
        }
        _ => {
            let avg = Averaging::new(spec, &start, &case.averaging)?;
            (start, avg)
        }
    };
    let plan = RunPlan {
        files: crate::runner::RunFiles {
            label: case.name.clone(),
            ..Default::default()
        },
        stop_after_averaging: true,
        ..RunPlan::bare(
            averaging.remaining_steps(&world),
            dir.clone(),
            case.name.clone(),
            opts.checkpoint_every,
            "rerun the same `grains reproduce` command: it resumes each case",
        )
    };
    runner::run(spec, &mut world, &plan, Some(averaging)).map_err(|e| match e {
        // An interruption stays one (its exit status is 128 + the signal).
        e @ CliError::Interrupted { .. } => e,
        e => CliError::Failure(format!("{}: {e}", case.name)),
    })?;
    let acc = finished_acc(&acc_path, &spec_toml, case)
        .ok_or_else(|| CliError::Failure(format!("{}: the run wrote no accumulator", case.name)))?;
    Ok(done(acc))
}

/// Every `part-*.acc` in the case directory, merged, if they cover all replicas.
fn complete_parts(dir: &Path, spec_toml: &str, case: &Case) -> CliResult<Option<Accumulator>> {
    let names = crate::files::files_named(dir, replicas::is_part_name)?;
    let parts: Vec<Accumulator> = names
        .iter()
        .filter_map(|p| finished_acc(p, spec_toml, case))
        .collect();
    if parts.is_empty() {
        return Ok(None);
    }
    // Parts of different shard layouts may overlap (e.g. 1/2 and 1/1 left in one DIR).
    let merged = Accumulator::merge_overlapping(parts)?;
    Ok(merged.missing().is_empty().then_some(merged))
}

fn run_ensemble(case: &Case, opts: &RunOptions) -> CliResult<Option<CaseRun>> {
    let dir = case_dir(opts.out, case);
    let spec = case.spec(opts.profile)?;
    if let Some(acc) = complete_parts(&dir, &spec.identity_toml(), case)? {
        // A branched case's parts count only if they are of the mother this version makes.
        let current = case.start != Start::Branched
            || super::mother::parts_are_current(
                case,
                opts.profile,
                &spec,
                &dir,
                acc.header.branch.as_ref(),
            )?;
        if current {
            eprintln!(
                "{}: all {} replicas finished before, kept",
                case.name, case.replicas
            );
            return Ok(Some(ensemble_run(acc, &dir)));
        }
    }
    let ensured = match case.start {
        Start::Branched => Some(super::mother::ensure(
            case,
            opts.profile,
            &spec,
            &dir,
            opts.checkpoint_every,
        )?),
        _ => None,
    };
    run_replicas(case, opts, spec, ensured)
}

/// The replicas of this shard of `case` (branched from `ensured`'s mother, or each prepared),
/// and the case's merged accumulator once every shard's part is in its directory.
fn run_replicas(
    case: &Case,
    opts: &RunOptions,
    spec: SceneSpec,
    ensured: Option<super::mother::Ensured>,
) -> CliResult<Option<CaseRun>> {
    let dir = case_dir(opts.out, case);
    let spec_toml = spec.identity_toml();
    // Replicas and parts branched from another mother (one since made anew, by this
    // invocation or by another shard's, or parts copied in from a mother of other settings)
    // are not this case's: they go, and run anew. Any other replica of other settings is
    // refused (it is not reproduce's to discard).
    if let Some(e) = &ensured {
        if e.replaced {
            eprintln!(
                "{}: replicas branched from the old mother start over",
                case.name
            );
        }
        let removed = replicas::remove_other_mothers(&dir, &e.mother.origin)?;
        if !removed.is_empty() {
            eprintln!(
                "{}: {} replica and part files branched from another mother than the case's \
                 removed (their replicas run anew when their shard runs)",
                case.name,
                removed.len()
            );
        }
    }
    let stale = StaleReplicas::Refuse(
        "rerun with the settings that made it, use another --out, or delete the case's \
         directory to run the case anew",
    );
    let mother = ensured.map(|e| e.mother);
    eprintln!(
        "{}: {} replicas, shard {}/{}",
        case.name, case.replicas, opts.shard.index, opts.shard.count
    );
    replicas::run(&EnsemblePlan {
        spec,
        replicas: case.replicas,
        shard: opts.shard,
        averaging: case.averaging,
        out: dir.clone(),
        checkpoint_every: opts.checkpoint_every,
        keep_end_state: true,
        stale,
        mother,
    })?;
    let acc = complete_parts(&dir, &spec_toml, case)?;
    if acc.is_none() {
        eprintln!(
            "{}: shard {}/{} done; the case is analysed once every shard's part is in {}",
            case.name,
            opts.shard.index,
            opts.shard.count,
            dir.display()
        );
    }
    Ok(acc.map(|acc| ensemble_run(acc, &dir)))
}

/// A finished ensemble case: its merged accumulator, drawn from the first replica's end state.
fn ensemble_run(acc: Accumulator, dir: &Path) -> CaseRun {
    CaseRun {
        acc,
        snapshot: Some(dir.join("end-state.ckpt")),
        start_digest: None,
        start_steady: None,
    }
}

/// The finished cases already in DIR, without running anything (`--analyse-only`).
pub fn collect_existing(
    cases: &[Case],
    profile: Profile,
    out: &Path,
) -> CliResult<Vec<Option<CaseRun>>> {
    let manifest = if profile == Profile::Quick {
        steady_set::shipped()?
    } else {
        Manifest::default()
    };
    cases
        .iter()
        .map(|case| {
            let dir = case_dir(out, case);
            let spec_toml = case.spec(profile)?.identity_toml();
            Ok(match case.start {
                Start::Steady => {
                    let entry = manifest.checkpoint.iter().find(|e| e.case == case.name);
                    finished_acc(&dir.join("cg.acc"), &spec_toml, case).map(|acc| CaseRun {
                        acc,
                        snapshot: Some(dir.join("state.ckpt")),
                        start_digest: entry.map(|e| e.digest.clone()),
                        start_steady: entry.map(|e| e.steady_at.is_some()),
                    })
                }
                Start::Scratch | Start::Branched => {
                    complete_parts(&dir, &spec_toml, case)?.map(|acc| ensemble_run(acc, &dir))
                }
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::mother::{ensure_with, MotherSettings};
    use super::*;

    /// When a branched case's mother is made anew, this shard's replicas run anew and the
    /// other shards' replicas and parts from the old mother go: the case then completes to the
    /// bits of a fresh directory, instead of refusing the other shard or mixing two mothers'
    /// replicas; and a complete set counts as the case's only under the plan's own mother.
    #[test]
    fn a_replaced_mothers_parts_go_and_the_case_completes_as_a_fresh_one() {
        let out = std::env::temp_dir().join(format!("grains-runs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let case = grains_study::reproduce::plan::cases(Profile::Tiny)
            .into_iter()
            .find(|c| c.start == Start::Branched)
            .expect("the tiny silo is branched");
        let spec = case.spec(Profile::Tiny).unwrap();
        let criterion = case.mother_criterion(Profile::Tiny).unwrap();
        let old = MotherSettings {
            criterion,
            above: None,
        };
        // Another criterion (as a new version of the plan might set): another mother.
        let new = MotherSettings {
            criterion: grains::cg::steady::SteadyCriterion {
                tolerance: criterion.tolerance / 2.0,
                ..criterion
            },
            above: None,
        };
        let run = |out: &Path, settings: &MotherSettings, shard: &str| {
            let ensured = ensure_with(
                &case,
                Profile::Tiny,
                settings,
                &spec,
                &case_dir(out, &case),
                60.0,
            )
            .unwrap();
            let replaced = ensured.replaced;
            let opts = RunOptions {
                profile: Profile::Tiny,
                out,
                shard: Shard::parse(shard).unwrap(),
                steady_dir: out,
                checkpoint_every: 60.0,
            };
            let acc = run_replicas(&case, &opts, spec.clone(), Some(ensured)).unwrap();
            (acc.map(|r| r.acc), replaced)
        };
        assert!(run(&out, &old, "1/2").0.is_none(), "half the case");
        let (old_acc, _) = run(&out, &old, "2/2");
        let old_acc = old_acc.expect("both parts of the old mother");
        // The plan's own mother is `old`: its complete parts count as the case's.
        let current = |out: &Path, acc: &Accumulator| {
            super::super::mother::parts_are_current(
                &case,
                Profile::Tiny,
                &spec,
                &case_dir(out, &case),
                acc.header.branch.as_ref(),
            )
            .unwrap()
        };
        assert!(current(&out, &old_acc));
        let part_2 = case_dir(&out, &case).join("part-2-of-2.acc");
        assert!(part_2.exists() && part_2.with_file_name("manifest-2-of-2.json").exists());
        // Shard 1 under the new mother: shard 2's old part goes, so the case is incomplete.
        let (acc, replaced) = run(&out, &new, "1/2");
        assert!(replaced && acc.is_none() && !part_2.exists());
        assert!(!part_2.with_file_name("manifest-2-of-2.json").exists());
        let (acc, replaced) = run(&out, &new, "2/2");
        let acc = acc.expect("both parts of the new mother");
        assert!(!replaced, "the new mother is kept for shard 2");
        assert_ne!(acc.header.branch, old_acc.header.branch);
        // Under the plan's settings neither set is current now: the directory's mother was
        // made for others (a run would remake it, and so remove these parts).
        assert!(!current(&out, &acc) && !current(&out, &old_acc));
        let fresh = out.join("fresh");
        let (fresh_acc, _) = run(&fresh, &new, "1/1");
        assert_eq!(acc.encode(), fresh_acc.unwrap().encode());
        // With no mother file (parts copied in from the shards' machines) parts are taken.
        assert!(current(&out.join("elsewhere"), &old_acc));
        let _ = std::fs::remove_dir_all(&out);
    }
}
