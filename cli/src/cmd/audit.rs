//! `grains audit`: runs the golden jobs (golden/digests.toml, compiled in) in every variant this
//! machine can run in one process — thread counts, the parallel force path, restarts at seeded
//! random steps, a checkpoint round trip at every step of a window, an averaging run restarted
//! mid-window, and ensemble shard layouts — and prints one table. Exit 0 only if every row
//! matches (digest rows: the golden digest; byte rows: the straight run's bytes).

use super::ThreadsArg;
use crate::error::{CliError, CliResult};
use clap::Args;
use grains::cg::averaging::AveragingPlan;
use grains::cg::{Accumulator, Averaging};
use grains::rng::Rng;
use grains::scene::Setting;
use grains::{Checkpoint, SceneSpec, World};
use serde::Deserialize;

#[derive(Args)]
pub struct AuditArgs {
    /// Only these scenes (repeatable; default all).
    #[arg(long)]
    scene: Vec<String>,
    /// Fewer restart rows.
    #[arg(long)]
    quick: bool,
    #[command(flatten)]
    pub threads: ThreadsArg,
}

const GOLDEN: &str = include_str!("../../../golden/digests.toml");

#[derive(Deserialize)]
struct Golden {
    case: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    scene: String,
    set: Vec<String>,
    steps: u64,
    digest: String,
}

struct Row {
    job: String,
    variant: String,
    got: String,
    expected: String,
}

fn spec_of(case: &Case, extra: &[(&str, &str)]) -> CliResult<SceneSpec> {
    let mut spec = SceneSpec::builtin(&case.scene)?;
    for kv in &case.set {
        let (k, v) = kv.split_once('=').expect("golden sets are k=v");
        spec.set(k, v)?;
    }
    for (k, v) in extra {
        spec.set(k, v)?;
    }
    Ok(spec)
}

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

fn round_trip(spec: &SceneSpec, w: &World) -> CliResult<World> {
    let bytes = w.checkpoint(spec, Vec::new()).encode();
    let ck = Checkpoint::decode(&bytes)?;
    let back = World::restore(&ck)?;
    if back.checkpoint(spec, Vec::new()).encode() != bytes {
        return Err(CliError::Failure(format!(
            "checkpoint at step {} does not re-serialise byte for byte",
            w.step_number()
        )));
    }
    Ok(back)
}

fn hash(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}

/// Runs every variant of the golden jobs and the averaging/ensemble checks, prints the table,
/// and fails if any row does not match. The order of the jobs is fixed: the seeded restart
/// steps are drawn from one generator in this order.
pub fn run(a: AuditArgs) -> CliResult<()> {
    let (scenes, quick) = (&a.scene, a.quick);
    let golden: Golden = toml::from_str(GOLDEN).expect("golden file parses");
    let mut rows = Vec::new();
    let mut rng = Rng::new(2026, 7);
    for case in golden
        .case
        .iter()
        .filter(|c| scenes.is_empty() || scenes.contains(&c.scene))
    {
        golden_rows(case, quick, &mut rng, &mut rows)?;
    }
    // Averaging restarted mid-window and ensemble shard layouts, on one small job per scene.
    for scene in ["box", "incline", "intruder", "silo"]
        .iter()
        .filter(|s| scenes.is_empty() || scenes.iter().any(|x| x == *s))
    {
        let spec = small_spec(scene)?;
        let plan = AveragingPlan {
            settle_time: 0.2,
            average_time: 0.3,
            sample_every: 0.02,
            cg_width: 1.0,
            kernel: grains::cg::kernel::KernelShape::Box,
            spacing: None,
            time_blocks: 4,
            steady: None,
            steady_reference: None,
        };
        rows.push(averaging_row(scene, &spec, &plan, &mut rng)?);
        ensemble_rows(scene, &spec, &plan, &mut rows)?;
    }
    print_table(&rows)
}

/// The digest rows of one golden job: thread counts, the parallel force path, restarts at
/// seeded random steps and a checkpoint round trip at every step of a window.
fn golden_rows(case: &Case, quick: bool, rng: &mut Rng, rows: &mut Vec<Row>) -> CliResult<()> {
    let job = format!("{} {} x{}", case.scene, case.set.join(" "), case.steps);
    let mut row = |variant: String, got: String, expected: &str| {
        rows.push(Row {
            job: job.clone(),
            variant,
            got,
            expected: expected.to_string(),
        });
    };
    for t in [1usize, 2, 8] {
        row(
            format!("threads {t}"),
            straight(case, &[], t)?,
            &case.digest,
        );
    }
    row(
        "parallel force path, 2 threads".into(),
        straight(
            case,
            &[("parallel_threshold", "0"), ("parallel_min_threads", "1")],
            2,
        )?,
        &case.digest,
    );
    let restarts = if quick { 2 } else { 4 };
    for _ in 0..restarts {
        let at = 1 + rng.next_u64() % (case.steps - 1);
        let spec = spec_of(case, &[])?;
        let mut w = spec.build()?;
        w.run(at)?;
        let mut w = round_trip(&spec, &w)?;
        w.run(case.steps - at)?;
        row(format!("restart at step {at}"), w.digest(), &case.digest);
    }
    let (start, window, digest) = round_trip_window(case)?;
    row(
        format!("round trip at every step {start}..{}", start + window),
        digest,
        &case.digest,
    );
    Ok(())
}

/// The digest of the job run straight through in a pool of `threads`, with `extra` settings.
fn straight(case: &Case, extra: &[(&str, &str)], threads: usize) -> CliResult<String> {
    let spec = spec_of(case, extra)?;
    in_pool(threads, || -> CliResult<String> {
        let mut w = spec.build()?;
        w.run(case.steps)?;
        Ok(w.digest())
    })
}

/// The job with a checkpoint round trip before each step of a window mid-run: (the window's
/// first step, its length, the final digest).
fn round_trip_window(case: &Case) -> CliResult<(u64, u64, String)> {
    let window = 20.min(case.steps / 2);
    let spec = spec_of(case, &[])?;
    let mut w = spec.build()?;
    let start = case.steps / 2 - window / 2;
    w.run(start)?;
    for _ in 0..window {
        w = round_trip(&spec, &w)?;
        w.step()?;
    }
    w.run(case.steps - start - window)?;
    Ok((start, window, w.digest()))
}

/// The small job of a scene the averaging and ensemble rows use (150 grains; a small silo).
fn small_spec(scene: &str) -> CliResult<SceneSpec> {
    let mut spec = SceneSpec::builtin(scene)?;
    spec.apply(Setting::N(150))?;
    if scene == "silo" {
        for (k, v) in [("width", "30"), ("fill_height", "6"), ("orifice", "10")] {
            spec.set(k, v)?;
        }
    }
    Ok(spec)
}

/// The accumulator bytes of an averaging run, optionally checkpointed (with the averaging
/// attached) and restored at step `restart_at`.
fn averaged(spec: &SceneSpec, plan: &AveragingPlan, restart_at: Option<u64>) -> CliResult<Vec<u8>> {
    let mut w = spec.build()?;
    let mut avg = Averaging::new(spec, &w, plan)?;
    if let Some(at) = restart_at {
        avg.run(&mut w, at)?;
        let bytes = w
            .checkpoint(spec, vec![("cg".into(), avg.encode())])
            .encode();
        let ck = Checkpoint::decode(&bytes)?;
        w = World::restore(&ck)?;
        avg = Averaging::decode(ck.attachment("cg").expect("attached"))?;
    }
    let left = avg.remaining_steps(&w);
    avg.run(&mut w, left)?;
    Ok(avg.acc.encode())
}

/// The byte row of an averaging run restarted at a seeded step past its middle, against the
/// straight run.
fn averaging_row(
    scene: &str,
    spec: &SceneSpec,
    plan: &AveragingPlan,
    rng: &mut Rng,
) -> CliResult<Row> {
    let job = format!("{scene} n=150 averaging");
    let reference = hash(&averaged(spec, plan, None)?);
    let total = {
        let w = spec.build()?;
        Averaging::new(spec, &w, plan)?.end_step
    };
    let at = total / 2 + 1 + rng.next_u64() % (total / 3);
    Ok(Row {
        job,
        variant: format!("restart mid-averaging at step {at}"),
        got: hash(&averaged(spec, plan, Some(at))?),
        expected: reference,
    })
}

/// Ensembles: 4 replicas, merged as 1, 2 and 4 shards in shuffled order; the 2- and 4-shard
/// layouts must give the 1-shard bytes. Twice: replicas from their own preparations, and
/// branched from a mother state (the prepared scene run on a little).
fn ensemble_rows(
    scene: &str,
    spec: &SceneSpec,
    plan: &AveragingPlan,
    rows: &mut Vec<Row>,
) -> CliResult<()> {
    ensemble_layout_rows(scene, spec, plan, None, rows)?;
    let mut mother = spec.build()?;
    mother.run(2000)?;
    let mother = grains::branch::Mother::new(
        spec,
        spec,
        mother.state(),
        grains::branch::DEFAULT_KICK,
        None,
    )?;
    ensemble_layout_rows(scene, spec, plan, Some(&mother), rows)
}

fn ensemble_layout_rows(
    scene: &str,
    spec: &SceneSpec,
    plan: &AveragingPlan,
    mother: Option<&grains::branch::Mother>,
    rows: &mut Vec<Row>,
) -> CliResult<()> {
    let replicas: Vec<Accumulator> = (0..4u64)
        .map(|k| -> CliResult<Accumulator> {
            let (_, mut w, mut a) = grains::ensemble::start_replica(
                spec,
                4,
                k,
                &AveragingPlan {
                    time_blocks: 1,
                    steady: None,
                    ..*plan
                },
                mother,
            )?;
            let left = a.remaining_steps(&w);
            a.run(&mut w, left)?;
            Ok(a.acc)
        })
        .collect::<CliResult<_>>()?;
    let layout = |shards: usize| -> CliResult<String> {
        let per = 4 / shards;
        let mut parts: Vec<Accumulator> = (0..shards)
            .map(|s| Accumulator::merge(replicas[s * per..(s + 1) * per].to_vec()))
            .collect::<Result<_, _>>()?;
        parts.reverse();
        Ok(hash(&Accumulator::merge(parts)?.encode()))
    };
    let one = layout(1)?;
    for shards in [2, 4] {
        rows.push(Row {
            job: format!(
                "{scene} n=150 ensemble of 4{}",
                if mother.is_some() { ", branched" } else { "" }
            ),
            variant: format!("{shards} shards, merged in reverse order"),
            got: layout(shards)?,
            expected: one.clone(),
        });
    }
    Ok(())
}

/// Prints the table and the count of mismatches; an error if there is any.
fn print_table(rows: &[Row]) -> CliResult<()> {
    let width = rows.iter().map(|r| r.job.len()).max().unwrap_or(10);
    let vwidth = rows.iter().map(|r| r.variant.len()).max().unwrap_or(10);
    println!(
        "{:<width$}  {:<vwidth$}  {:<16}  match",
        "job", "variant", "digest"
    );
    let mut failures = 0;
    for r in rows {
        let ok = r.got == r.expected;
        failures += usize::from(!ok);
        println!(
            "{:<width$}  {:<vwidth$}  {:<16}  {}",
            r.job,
            r.variant,
            &r.got[..16],
            if ok { "yes" } else { "NO" }
        );
    }
    println!("{} rows, {} mismatches", rows.len(), failures);
    if failures > 0 {
        return Err(CliError::Failure(format!(
            "determinism audit: {failures} of {} rows do not match",
            rows.len()
        )));
    }
    Ok(())
}
