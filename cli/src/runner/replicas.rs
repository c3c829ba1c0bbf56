//! `grains ensemble` and `grains merge`: replicas in parallel (one per worker), each resumable
//! from its own checkpoint, finished replicas kept as one-block accumulator files, and the
//! shard's part written from them. Layout of DIR:
//!   replicas/r000007.ckpt   replica 7 in progress (state + averaging, atomic writes)
//!   replicas/r000007.acc    replica 7 finished (its accumulator block)
//!   part-I-of-N.acc         the shard's blocks, merged; manifest-I-of-N.json: its host-side facts

use crate::error::{io_failure, CliError, CliResult};
use crate::files;
use crate::runner::{self, RunFiles, RunPlan};
use grains::cg::averaging::{AveragingPlan, ATTACHMENT};
use grains::cg::{Accumulator, Averaging, Header};
use grains::ensemble::{replica_header, start_replica, Shard};
use grains::{SceneSpec, World};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub struct EnsemblePlan {
    pub spec: SceneSpec,
    pub replicas: u64,
    pub shard: Shard,
    pub averaging: AveragingPlan,
    pub out: PathBuf,
    pub checkpoint_every: f64,
    /// Keep the end state of the shard's first replica as DIR/end-state.ckpt (for snapshots).
    pub keep_end_state: bool,
    /// What to do with this shard's replica files made with other settings.
    pub stale: StaleReplicas,
    /// Branch every replica from this mother state (the averaging plan's settle is then the
    /// branch time) instead of preparing each.
    pub mother: Option<grains::branch::Mother>,
}

/// This shard's replica files made with other settings (another spec, averaging plan or
/// mother): never reused or resumed under this ensemble's identity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StaleReplicas {
    /// Refused; the error ends with this advice (what the calling command offers).
    Refuse(&'static str),
    /// Removed, and those replicas run anew (`grains ensemble --restart`).
    Restart,
}

/// What one replica cost in this invocation.
#[derive(Clone, Copy, Default)]
struct Cost {
    steps: u64,
    particle_steps: f64,
    seconds: f64,
    resumed: bool,
}

fn replica_names(k: u64) -> (String, String) {
    (format!("r{k:06}.ckpt"), format!("r{k:06}.acc"))
}

fn replica_paths(dir: &Path, k: u64) -> (PathBuf, PathBuf) {
    let (ckpt, acc) = replica_names(k);
    (dir.join(ckpt), dir.join(acc))
}

/// `manifest-I-of-N.json`, beside `part-I-of-N.acc`.
pub fn shard_manifest_name(shard: &Shard) -> String {
    format!("manifest-{}-of-{}.json", shard.index, shard.count)
}

/// The replica index of `r000007.ckpt` or `r000007.acc`.
fn replica_index(name: &str) -> Option<u64> {
    let stem = name
        .strip_suffix(".ckpt")
        .or_else(|| name.strip_suffix(".acc"))?;
    stem.strip_prefix('r')?.parse().ok()
}

/// A finished replica's accumulator, if it is there and belongs to this ensemble.
fn finished(path: &Path, k: u64, identity: &Header) -> Option<Accumulator> {
    let acc = Accumulator::decode(&std::fs::read(path).ok()?).ok()?;
    (acc.header == *identity && acc.blocks.len() == 1 && acc.blocks[0].index == k).then_some(acc)
}

/// The run identity a replica file in `dir` carries (a finished replica's accumulator header,
/// or the averaging header inside a running replica's checkpoint), if it is readable.
fn stored_identity(path: &Path) -> Option<Header> {
    let bytes = std::fs::read(path).ok()?;
    if path.extension().is_some_and(|e| e == "acc") {
        return Accumulator::decode(&bytes).ok().map(|a| a.header);
    }
    let ck = grains::Checkpoint::decode(&bytes).ok()?;
    Averaging::decode(ck.attachment(ATTACHMENT)?)
        .ok()
        .map(|a| a.acc.header)
}

/// Refuses (or, with `StaleReplicas::Restart`, removes) this shard's replica files made with
/// other settings: they would otherwise be reused as if this command had made them, or resumed
/// under it.
fn check_identity(
    dir: &Path,
    range: &Range<u64>,
    identity: &Header,
    stale: StaleReplicas,
) -> CliResult<()> {
    for k in range.clone() {
        let (ckpt, acc) = replica_paths(dir, k);
        for path in [acc, ckpt] {
            if !path.exists() {
                continue;
            }
            let differences = match stored_identity(&path) {
                Some(h) => h.differences(identity),
                // Unreadable (a foreign file): treated as made with other settings.
                None => vec!["not a replica file of this version".into()],
            };
            if differences.is_empty() {
                continue;
            }
            let advice = match stale {
                StaleReplicas::Restart => {
                    std::fs::remove_file(&path).map_err(|e| io_failure(&path, e))?;
                    continue;
                }
                StaleReplicas::Refuse(advice) => advice,
            };
            return Err(CliError::BadInput(format!(
                "{} was made with other settings ({}): {advice}",
                path.display(),
                differences.join("; ")
            )));
        }
    }
    Ok(())
}

/// Removes every file in ensemble directory `out` (any shard's replicas, in progress or
/// finished, and parts) branched from a mother other than `origin`: a directory whose mother
/// was made anew (`reproduce`, which owns its case directories) holds no replica of the old
/// one. Returns what it removed.
pub fn remove_other_mothers(
    out: &Path,
    origin: &grains::branch::BranchOrigin,
) -> CliResult<Vec<PathBuf>> {
    let replica = |n: &str| replica_index(n).is_some();
    let mut candidates = files::files_named(&out.join("replicas"), replica)?;
    candidates.extend(files::files_named(out, is_part_name)?);
    let mut removed = Vec::new();
    for path in candidates {
        let other = stored_identity(&path)
            .and_then(|h| h.branch)
            .is_some_and(|b| b != *origin);
        if other {
            // Another shard cleaning the same directory may have removed it first.
            files::remove_if_present(&path)?;
            // A part's manifest tells of the part's run: it goes with it.
            if let Some(manifest) = manifest_of_part(&path) {
                files::remove_if_present(&manifest)?;
            }
            removed.push(path);
        }
    }
    Ok(removed)
}

/// Whether `name` is a shard's part (`part-I-of-N.acc`).
pub fn is_part_name(name: &str) -> bool {
    name.starts_with("part-") && name.ends_with(".acc")
}

/// `manifest-I-of-N.json` beside `part-I-of-N.acc` (None for a path not named as a part).
fn manifest_of_part(part: &Path) -> Option<PathBuf> {
    let name = part.file_name()?.to_str()?;
    let shard = name.strip_prefix("part-")?.strip_suffix(".acc")?;
    Some(part.with_file_name(format!("manifest-{shard}.json")))
}

/// The mother of an ensemble of `spec` from the checkpoint at `path` (refused if it is of
/// another case, naming the difference).
pub fn load_mother(spec: &SceneSpec, path: &Path, kick: f64) -> CliResult<grains::branch::Mother> {
    let ck = files::read_checkpoint(path)
        .map_err(|e| CliError::BadInput(format!("invalid --start-from: {e}")))?;
    grains::branch::Mother::new(spec, &ck.spec, ck.body.state, kick, None)
        .map_err(|e| CliError::BadInput(format!("--start-from {}: {e}", path.display())))
}

pub fn run(plan: &EnsemblePlan) -> CliResult<()> {
    if plan.replicas == 0 {
        return Err(CliError::BadInput(
            "invalid --replicas = 0: allowed an integer >= 1".into(),
        ));
    }
    // One writer per shard: a second invocation of this shard is refused before it touches
    // anything (its settings check, the stale files below are the holder's to clear).
    let _lock = files::WriterLock::take(
        &plan.out,
        &format!("shard-{}-of-{}.lock", plan.shard.index, plan.shard.count),
    )?;
    let dir = files::create_subdir(&plan.out, "replicas")?;
    let identity = replica_header(
        &plan.spec,
        plan.replicas,
        &plan.averaging,
        plan.mother.as_ref(),
    )?;
    let digest = identity.spec_digest.clone();
    let range = plan.shard.replicas(plan.replicas);
    check_identity(&dir, &range, &identity, plan.stale)?;
    // Only this shard's replicas: shards sharing the folder never touch each other's files;
    // and only by the shard's lock holder, after the settings check.
    files::remove_stale_temporaries(&dir, |name| {
        replica_index(name).is_some_and(|k| range.contains(&k))
    })?;
    if range.is_empty() {
        // More shards than replicas: this one has nothing to run and no part to write.
        eprintln!(
            "ensemble: shard {}/{} holds no replicas ({} in all): nothing to do",
            plan.shard.index, plan.shard.count, plan.replicas
        );
        return Ok(());
    }
    let pending: Vec<u64> = range
        .clone()
        .filter(|&k| finished(&replica_paths(&dir, k).1, k, &identity).is_none())
        .collect();
    let done_before = (range.end - range.start) - pending.len() as u64;
    eprintln!(
        "ensemble: shard {}/{} = replicas {}..{} ({} already finished, {} to run) on {} threads",
        plan.shard.index,
        plan.shard.count,
        range.start,
        range.end,
        done_before,
        pending.len(),
        rayon::current_num_threads()
    );
    let start = Instant::now();
    let (costs, overall) = run_pending(plan, &dir, &pending, done_before, range.end - range.start);
    let wall = start.elapsed().as_secs_f64();
    if let Some(b) = &overall {
        b.finish_and_clear();
    }
    if let Some(e) = interruption(&costs, &dir, &range, &identity) {
        return Err(e);
    }
    let mut total = Cost::default();
    for c in costs {
        let c = c?;
        total.steps += c.steps;
        total.particle_steps += c.particle_steps;
        total.seconds += c.seconds;
        total.resumed |= c.resumed;
    }
    // The shard's part: its finished replicas, merged (blocks in replica order).
    let parts: Vec<Accumulator> = range
        .clone()
        .map(|k| {
            finished(&replica_paths(&dir, k).1, k, &identity)
                .ok_or_else(|| CliError::Failure(format!("replica {k} did not finish")))
        })
        .collect::<CliResult<_>>()?;
    let part = Accumulator::merge(parts)?;
    let part_path = plan.out.join(plan.shard.part_name());
    files::write_atomic(&part_path, &part.encode())?;
    report_shard(
        plan,
        &range,
        pending.len(),
        &total,
        wall,
        &digest,
        (&part_path, &part),
    )
}

/// Runs the shard's pending replicas side by side (one per worker), with the overall bar on a
/// terminal or a line per finished replica in a log; each replica's cost or error, and the bar.
fn run_pending(
    plan: &EnsemblePlan,
    dir: &Path,
    pending: &[u64],
    done_before: u64,
    shard_size: u64,
) -> (Vec<CliResult<Cost>>, Option<ProgressBar>) {
    let bars = std::io::stderr().is_terminal().then(MultiProgress::new);
    let overall = bars.as_ref().map(|m| {
        let b = m.add(ProgressBar::new(shard_size));
        b.set_style(
            ProgressStyle::with_template(
                "replicas {pos}/{len} {bar:30} [{elapsed}, ETA {eta}] {msg}",
            )
            .expect("template"),
        );
        b.set_position(done_before);
        b
    });
    let start = Instant::now();
    // Shared by the replicas for the overall bar: simulated time and particle-steps done.
    let shared = Totals::default();
    shared
        .pending
        .store(pending.len() as u64, std::sync::atomic::Ordering::Relaxed);
    let totals = Some((&shared, overall.as_ref(), start));
    let costs: Vec<CliResult<Cost>> = pending
        .par_iter()
        .with_max_len(1)
        .map(|&k| {
            let cost = run_replica(plan, dir, k, bars.as_ref(), totals);
            if let Some(b) = &overall {
                b.inc(1);
            } else if let Ok(c) = &cost {
                shared
                    .finished
                    .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                eprintln!(
                    "replica {k} finished: {} steps, {:.3e} particle-steps/s",
                    c.steps,
                    c.particle_steps / c.seconds.max(1e-9)
                );
            }
            cost
        })
        .collect();
    (costs, overall)
}

/// The shard's answer to SIGINT/SIGTERM once its running replicas have checkpointed: how many
/// finished, where they are, how to go on.
fn interruption(
    costs: &[CliResult<Cost>],
    dir: &Path,
    range: &std::ops::Range<u64>,
    identity: &grains::cg::Header,
) -> Option<CliError> {
    let signal = costs.iter().find_map(|c| match c {
        Err(CliError::Interrupted { signal, .. }) => Some(*signal),
        _ => None,
    })?;
    let finished_now = range
        .clone()
        .filter(|&k| finished(&replica_paths(dir, k).1, k, identity).is_some())
        .count();
    Some(CliError::Interrupted {
        signal,
        message: format!(
            "interrupted by {}: {finished_now} of this shard's {} replicas finished (kept in \
                 {}), the running ones checkpointed there; rerun the same command to resume",
            crate::interrupt::name(signal),
            range.end - range.start,
            dir.display()
        ),
    })
}

/// The shard's manifest (what ran, its cost, the paper-scale estimate, provenance) and the
/// summary lines on stdout; `ran` replicas ran in this invocation.
fn report_shard(
    plan: &EnsemblePlan,
    range: &std::ops::Range<u64>,
    ran: usize,
    total: &Cost,
    wall: f64,
    digest: &str,
    (part_path, part): (&Path, &Accumulator),
) -> CliResult<()> {
    // With steady-state detection: how many of the shard's replicas met the criterion (and
    // the reference, with one) before averaging; the rest averaged anyway.
    let detected: Vec<bool> = part.blocks.iter().filter_map(|b| b.steady).collect();
    let steady = (!detected.is_empty()).then(|| detected.iter().filter(|s| **s).count());
    let per_replica_core_s = if ran == 0 {
        f64::NAN
    } else {
        total.seconds / ran as f64
    };
    let paper_replicas = grains_study::reproduce::plan::paper_replicas(plan.spec.kind())
        .map_or(f64::NAN, |r| r as f64);
    let manifest = serde_json::json!({
        "command": crate::manifest::command_line(),
        "scene": plan.spec.kind().name(),
        "spec": serde_json::to_value(&plan.spec).expect("spec serialises"),
        "ensemble_seed": plan.spec.seed,
        "replicas": plan.replicas,
        "shard": format!("{}/{}", plan.shard.index, plan.shard.count),
        "replica_range": [range.start, range.end],
        "part": plan.shard.part_name(),
        "spec_digest": digest,
        "threads": rayon::current_num_threads(),
        "this_invocation": {
            "replicas_run": ran,
            "resumed_any": total.resumed,
            "steps": total.steps,
            "particle_steps": total.particle_steps,
            "core_seconds": total.seconds,
            "wall_seconds": wall,
            "particle_steps_per_wall_second": total.particle_steps / wall.max(1e-9),
        },
        "steady_replicas": steady,
        "steady_reference": part.header.steady_reference.map(|r| serde_json::json!({
            "speed": r.speed, "error": r.error,
        })),
        "paper_scale_estimate_core_hours": paper_replicas * per_replica_core_s / 3600.0,
        "provenance": crate::manifest::provenance(),
    });
    // One manifest per shard (shards share DIR); `grains merge` gathers them.
    files::write_atomic(
        &plan.out.join(shard_manifest_name(&plan.shard)),
        (serde_json::to_string_pretty(&manifest).expect("json") + "\n").as_bytes(),
    )?;
    println!(
        "replicas         {} (this shard {}..{}, {} run now)",
        plan.replicas, range.start, range.end, ran
    );
    if let Some(k) = steady {
        println!(
            "steady           {k} of {} (the others averaged anyway, marked not steady)",
            detected.len()
        );
    }
    println!("particle-steps   {:.4e}", total.particle_steps);
    println!("core-seconds     {:.1}", total.seconds);
    if paper_replicas.is_finite() && per_replica_core_s.is_finite() {
        println!(
            "paper scale      {} replicas of these settings: about {:.1} core-hours",
            paper_replicas,
            paper_replicas * per_replica_core_s / 3600.0
        );
    }
    println!(
        "particle-steps/s {:.4e}",
        total.particle_steps / wall.max(1e-9)
    );
    println!("part {}", part_path.display());
    Ok(())
}

/// Progress totals over all replicas of this invocation (for the overall bar only).
#[derive(Default)]
struct Totals {
    /// Simulated time in units of 1e-6.
    micro_time: std::sync::atomic::AtomicU64,
    particle_steps: std::sync::atomic::AtomicU64,
    /// Replicas to run in this invocation, and finished so far (for the log lines).
    pending: std::sync::atomic::AtomicU64,
    finished: std::sync::atomic::AtomicU64,
    /// The last `--log-every` slot a line was printed for.
    logged: std::sync::atomic::AtomicU64,
}

impl Totals {
    /// Off a terminal: adds this chunk's work and, every `--log-every` seconds (whichever
    /// replica gets there first), prints one line for the shard: replicas done, simulated
    /// time, rate and the time left (from the simulated time still to run).
    fn log_line(&self, plan: &EnsemblePlan, steps: u64, world: &World, since: Instant) {
        use std::sync::atomic::Ordering::Relaxed;
        let sim = self
            .micro_time
            .fetch_add((steps as f64 * world.dt() * 1e6) as u64, Relaxed) as f64
            * 1e-6;
        let ps = self
            .particle_steps
            .fetch_add(steps * world.particles().n_mobile as u64, Relaxed) as f64;
        let secs = since.elapsed().as_secs();
        let slot = secs / crate::runner::log_every();
        if slot == 0 || self.logged.fetch_max(slot, Relaxed) >= slot {
            return;
        }
        let range = plan.shard.replicas(plan.replicas);
        let per_replica = plan.averaging.settle_time + plan.averaging.average_time;
        let total = per_replica * self.pending.load(Relaxed) as f64;
        let left = (total - sim).max(0.0) / (sim / secs as f64).max(1e-12);
        eprintln!(
            "ensemble shard {}/{} (replicas {}..{}): {} finished, {sim:.1} of ~{total:.1} time \
             units simulated, {:.3e} particle-steps/s, ETA {}",
            plan.shard.index,
            plan.shard.count,
            range.start,
            range.end,
            self.finished.load(Relaxed),
            ps / secs as f64,
            crate::runner::eta(left)
        );
    }
}

type SharedProgress<'a> = Option<(&'a Totals, Option<&'a ProgressBar>, Instant)>;

fn run_replica(
    plan: &EnsemblePlan,
    dir: &Path,
    k: u64,
    bars: Option<&MultiProgress>,
    totals: SharedProgress<'_>,
) -> CliResult<Cost> {
    let (ckpt, done) = replica_paths(dir, k);
    let start = Instant::now();
    let (spec, mut world, averaging, resumed) = match std::fs::read(&ckpt) {
        Ok(bytes) => {
            let ck = grains::Checkpoint::decode(&bytes)
                .map_err(|e| CliError::Failure(format!("{}: {e}", ckpt.display())))?;
            let avg = ck
                .attachment(ATTACHMENT)
                .map(Averaging::decode)
                .transpose()?
                .ok_or_else(|| {
                    CliError::Failure(format!("{}: no averaging state", ckpt.display()))
                })?;
            (ck.spec.clone(), World::restore(&ck)?, avg, true)
        }
        Err(_) => {
            let (s, w, a) = start_replica(
                &plan.spec,
                plan.replicas,
                k,
                &plan.averaging,
                plan.mother.as_ref(),
            )?;
            (s, w, a, false)
        }
    };
    let total_steps = averaging.end_step;
    let bar = bars.map(|m| {
        let b = m.add(ProgressBar::new(total_steps));
        b.set_style(
            ProgressStyle::with_template("  replica {prefix:>5} {bar:20} t = {msg}")
                .expect("template"),
        );
        b.set_prefix(k.to_string());
        b.set_position(world.step_number());
        b
    });
    let first_step = world.step_number();
    // The shared display: this replica's bar (a terminal) or the shard's log line.
    let show = |steps: u64, w: &World| {
        if let Some((t, None, since)) = totals {
            t.log_line(plan, steps, w, since);
        }
        if let Some((t, Some(overall), since)) = totals {
            use std::sync::atomic::Ordering::Relaxed;
            let sim = t
                .micro_time
                .fetch_add((steps as f64 * w.dt() * 1e6) as u64, Relaxed);
            let ps = t
                .particle_steps
                .fetch_add(steps * w.particles().n_mobile as u64, Relaxed);
            let secs = since.elapsed().as_secs_f64().max(1e-9);
            overall.set_message(format!(
                "simulated {:.1} time units, {:.3e} particle-steps/s",
                sim as f64 * 1e-6,
                ps as f64 / secs
            ));
        }
        if let Some(b) = &bar {
            b.set_position(w.step_number());
            b.set_message(format!("{:.2}", w.time()));
        }
    };
    let (ckpt_name, acc_name) = replica_names(k);
    let run_plan = RunPlan {
        files: RunFiles {
            checkpoint: ckpt_name,
            accumulator: acc_name,
            manifest: false,
            end_checkpoint: false,
            label: format!("replica {k}"),
        },
        progress: Some(&show),
        stop_after_averaging: true,
        ..RunPlan::bare(
            averaging.remaining_steps(&world),
            dir.to_path_buf(),
            format!("replica {k}"),
            plan.checkpoint_every,
            "rerun the same command",
        )
    };
    let outcome = runner::run(&spec, &mut world, &run_plan, Some(averaging));
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    match outcome {
        Ok(()) => {}
        Err(e @ CliError::Interrupted { .. }) => return Err(e),
        Err(e) => return Err(CliError::Failure(format!("replica {k}: {e}"))),
    }
    if plan.keep_end_state && k == plan.shard.replicas(plan.replicas).start {
        files::write_checkpoint(&plan.out.join("end-state.ckpt"), &spec, &world, Vec::new())?;
    }
    // The run wrote the replica's accumulator (`done`); its last periodic checkpoint goes.
    if !done.is_file() {
        return Err(CliError::Failure(format!(
            "replica {k} wrote no accumulator"
        )));
    }
    if ckpt.exists() {
        std::fs::remove_file(&ckpt).map_err(|e| io_failure(&ckpt, e))?;
    }
    let steps = world.step_number() - first_step;
    Ok(Cost {
        steps,
        particle_steps: steps as f64 * world.particles().n_mobile as f64,
        seconds: start.elapsed().as_secs_f64(),
        resumed,
    })
}

/// `grains merge`: parts in any order and shard layout → the same bytes.
pub fn merge(parts: &[PathBuf], out: &Path, allow_missing: bool) -> CliResult<()> {
    let accs = parts
        .iter()
        .map(|p| files::read_accumulator(p))
        .collect::<CliResult<Vec<_>>>()?;
    let merged = Accumulator::merge(accs).map_err(|e| CliError::BadInput(e.to_string()))?;
    let missing = merged.missing();
    if !missing.is_empty() && !allow_missing {
        return Err(CliError::BadInput(format!(
            "missing replicas {} of {}: give every part, or --allow-missing",
            compact(&missing),
            merged.blocks.len() + missing.len()
        )));
    }
    files::write_atomic(out, &merged.encode())?;
    // The shards' manifests (manifest-I-of-N.json beside each part-I-of-N.acc), gathered.
    let shards: Vec<serde_json::Value> = parts
        .iter()
        .filter_map(|p| {
            let text = std::fs::read_to_string(manifest_of_part(p)?).ok()?;
            serde_json::from_str(&text).ok()
        })
        .collect();
    let manifest = serde_json::json!({
        "command": crate::manifest::command_line(),
        "merged": out.file_name().map(|n| n.to_string_lossy().to_string()),
        "accumulator_blake3": blake3::hash(&merged.encode()).to_hex().to_string(),
        "parts": parts.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        "missing_replicas": compact(&missing),
        "shards": shards,
    });
    files::write_atomic(
        &out.with_extension("manifest.json"),
        (serde_json::to_string_pretty(&manifest).expect("json") + "\n").as_bytes(),
    )?;
    println!(
        "merged {} replicas from {} parts -> {}",
        merged.blocks.len(),
        parts.len(),
        out.display()
    );
    if !missing.is_empty() {
        println!("missing replicas {}", compact(&missing));
    }
    Ok(())
}

/// "0-3,7,9-10".
fn compact(ks: &[u64]) -> String {
    let mut out = Vec::new();
    let mut i = 0;
    while i < ks.len() {
        let mut j = i;
        while j + 1 < ks.len() && ks[j + 1] == ks[j] + 1 {
            j += 1;
        }
        out.push(if i == j {
            ks[i].to_string()
        } else {
            format!("{}-{}", ks[i], ks[j])
        });
        i = j + 1;
    }
    out.join(",")
}
