//! `grains bench`: timed steps on a scene or a restored flowing state, with a per-phase
//! breakdown. Reports rates (particle-steps/s, simulated time per wall second), never a lone
//! absolute time.

use super::{load_spec, split_set, NumericsArg, ThreadsArg};
use crate::error::{CliError, CliResult};
use crate::{args, files};
use clap::Args;
use grains::world::Phase;
use grains::SceneKind;
use grains::World;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct BenchArgs {
    /// Built-in scene name or a scene TOML file (ignored with --from).
    #[arg(long, default_value = "incline")]
    pub scene: String,
    /// Override a scene parameter (repeatable); with --from only skin, parallel_threshold and
    /// parallel_min_threads.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Start from this checkpoint instead of preparing the scene.
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Simulated time to run before timing (default 20 from a fresh scene, 0 with --from).
    #[arg(value_parser = args::non_negative, long)]
    pub warmup_time: Option<f64>,
    /// Timed steps.
    #[arg(value_parser = args::count, long, default_value_t = 100_000)]
    pub steps: u64,
    /// Replicate the starting state this many times along x (incline/box), for size scaling.
    #[arg(value_parser = args::tile, long, default_value_t = 1)]
    pub tile: u32,
    #[command(flatten)]
    pub threads: ThreadsArg,
    #[command(flatten)]
    pub numerics: NumericsArg,
}

/// The settings `bench --from` may change on a restored state: the neighbour skin and the
/// force-path choice (the state stays valid; the path choice changes no bit).
pub const BENCH_FROM_KEYS: [&str; 3] = ["skin", "parallel_threshold", "parallel_min_threads"];

pub fn run(a: BenchArgs) -> CliResult<()> {
    let (spec, mut world, default_warmup) = match &a.from {
        Some(path) => {
            let mut ck = files::read_checkpoint(path)?;
            if a.numerics.numerics.is_some() {
                return Err(CliError::BadInput(
                    "--numerics cannot change a restored state (--from): the checkpoint \
                     carries its numerics"
                        .into(),
                ));
            }
            for kv in &a.set {
                let (k, v) = split_set(kv)?;
                if !BENCH_FROM_KEYS.contains(&k) {
                    return Err(CliError::BadInput(format!(
                        "--set {k} cannot change a restored state (--from); allowed \
                         there: {}",
                        BENCH_FROM_KEYS.join(", ")
                    )));
                }
                ck.spec.set(k, v)?;
            }
            let world = World::restore(&ck)?;
            (ck.spec, world, 0.0)
        }
        None => {
            let spec = load_spec(&a.scene, a.numerics.numerics.as_deref(), &a.set, None)?;
            let world = spec.build()?;
            (spec, world, 20.0)
        }
    };
    if a.tile > 1 {
        world = world
            .tiled(&spec, a.tile)
            .map_err(|_| {
                crate::error::CliError::BadInput(format!(
                    "invalid --tile = {} with the {} scene: tiling copies a periodic cell side \
                     by side, and this scene is not periodic",
                    a.tile,
                    spec.kind().name()
                ))
            })?
            .1;
    }
    let plan = BenchPlan {
        warmup_time: a.warmup_time.unwrap_or(default_warmup),
        steps: a.steps,
    };
    timed(spec.kind(), &mut world, &plan)
}

struct BenchPlan {
    pub warmup_time: f64,
    pub steps: u64,
}

fn timed(scene: SceneKind, world: &mut World, plan: &BenchPlan) -> CliResult<()> {
    let warmup_steps = (plan.warmup_time / world.dt()).round() as u64;
    if warmup_steps > 0 {
        eprintln!(
            "warm-up: {warmup_steps} steps ({} time units)",
            plan.warmup_time
        );
        world.run(warmup_steps)?;
    }
    let mut spent = [0.0f64; 4];
    let mut last = Instant::now();
    let start = last;
    let rebuilds0 = world.nlist().rebuilds;
    let mut observe = |phase: Phase| {
        let now = Instant::now();
        spent[phase as usize] += (now - last).as_secs_f64();
        last = now;
    };
    for _ in 0..plan.steps {
        world.step_phased(&mut observe)?;
    }
    let total = start.elapsed().as_secs_f64();
    let n = world.particles().n_mobile as f64;
    let pairs = world.nlist().pairs.len() as f64;
    println!("scene            {}", scene.name());
    println!("mobile grains    {}", world.particles().n_mobile);
    println!("threads          {}", rayon::current_num_threads());
    println!("parallel path    {}", world.numerics().parallel);
    let mut contacts = 0usize;
    grains::forces::visit_contacts(
        &world.particles().bodies,
        world.particles().n_mobile,
        world.nlist(),
        world.domain(),
        world.law(),
        |_| contacts += 1,
    );
    println!("listed pairs     {:.2} per grain", pairs / n);
    println!(
        "contacts         {:.2} per grain (last step)",
        contacts as f64 / n
    );
    println!(
        "rebuild every    {:.1} steps",
        plan.steps as f64 / (world.nlist().rebuilds - rebuilds0).max(1) as f64
    );
    for (name, k) in [
        ("integrate", Phase::Integrate),
        ("neighbour", Phase::Neighbors),
        ("force", Phase::Forces),
        ("other", Phase::Other),
    ] {
        println!("{name:<16} {:5.1} %", 100.0 * spent[k as usize] / total);
    }
    println!(
        "sim time per wall second {:.4}",
        plan.steps as f64 * world.dt() / total
    );
    if let Some(kib) = resident_kib() {
        println!("resident memory  {:.1} MB", kib as f64 * 1024.0 / 1e6);
    }
    println!("particle-steps/s {:.4e}", plan.steps as f64 * n / total);
    Ok(())
}

/// The process's resident set now (Linux `/proc/self/status` VmRSS, in KiB), None elsewhere.
fn resident_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
