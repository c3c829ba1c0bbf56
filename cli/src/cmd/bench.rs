//! `grains bench`: timed steps on a scene or a restored flowing state (the timing is
//! crate::bench).

use super::{load_spec, split_set, NumericsArg, ThreadsArg};
use crate::error::{CliError, CliResult};
use crate::{args, files};
use clap::Args;
use grains::World;
use std::path::PathBuf;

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
        world = world.tiled(&spec, a.tile)?.1;
    }
    let plan = crate::bench::BenchPlan {
        warmup_time: a.warmup_time.unwrap_or(default_warmup),
        steps: a.steps,
    };
    crate::bench::run(spec.kind(), &mut world, &plan)
}
