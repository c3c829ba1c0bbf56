//! `grains ensemble`: replicas of one scene, resumable and shardable (the driver is
//! `runner::replicas`).

use super::{load_spec, LogEveryArg, NumericsArg, ThreadsArg};
use crate::args;
use crate::error::CliResult;
use clap::Args;
use grains::cg::averaging::AveragingPlan;
use std::path::PathBuf;

#[derive(Args)]
pub struct EnsembleArgs {
    /// Built-in scene name or a scene TOML file.
    #[arg(long)]
    pub scene: String,
    /// Override a scene parameter (repeatable), e.g. --set theta=18.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Number of replicas, each from its own preparation (or branched from --start-from).
    #[arg(value_parser = args::replicas, long)]
    pub replicas: u64,
    /// Ensemble seed; replica k uses a seed derived from (seed, k).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Shard I/N of the replicas (default 1/1).
    #[arg(long, default_value = "1/1")]
    pub shard: String,
    /// Output directory (replicas/, part-I-of-N.acc, manifest-I-of-N.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Wall seconds between a running replica's checkpoints.
    #[arg(value_parser = args::non_negative, long, default_value_t = 60.0)]
    pub checkpoint_every: f64,
    /// Simulated time each replica runs before averaging.
    #[arg(value_parser = args::non_negative, long, default_value_t = 0.0, conflicts_with = "start_from")]
    pub settle: f64,
    /// Branch every replica from this steady checkpoint of the same case instead of preparing
    /// it: replica k is the mother's state with each grain's velocity kicked from its own seed
    /// (docs/history.md, "Branched replicas").
    #[arg(long, value_name = "MOTHER.ckpt", requires = "branch_time")]
    pub start_from: Option<PathBuf>,
    /// With --start-from: simulated time each branched replica runs before averaging (set it
    /// from `grains study decorrelation`, with a margin).
    #[arg(value_parser = args::positive, long, requires = "start_from")]
    pub branch_time: Option<f64>,
    /// With --start-from: standard deviation of each velocity component's kick, in sqrt(g d).
    #[arg(value_parser = args::positive, long, default_value_t = grains::branch::DEFAULT_KICK, requires = "start_from")]
    pub branch_kick: f64,
    /// Start each replica's averaging once its flow is steady, after at least --settle and at
    /// most this much simulated time (the criterion of `run --until-steady`; a replica not
    /// steady by then averages anyway and its block says so).
    #[arg(value_parser = args::positive, long, value_name = "MAX_SETTLE", conflicts_with = "start_from")]
    pub until_steady: Option<f64>,
    #[command(flatten)]
    pub steady: super::run::SteadyWindowArgs,
    #[command(flatten)]
    pub reference: super::run::SteadyReferenceArgs,
    /// Simulated time each replica averages over.
    #[arg(value_parser = args::positive, long)]
    pub average: f64,
    /// Simulated time between snapshots.
    #[arg(value_parser = args::positive, long, default_value_t = 0.1)]
    pub sample_every: f64,
    #[command(flatten)]
    pub kernel: super::run::KernelArgs,
    /// Discard this shard's replicas made with other settings and start them over (without
    /// it, such replicas are refused, naming the setting that differs).
    #[arg(long)]
    pub restart: bool,
    #[command(flatten)]
    pub threads: ThreadsArg,
    #[command(flatten)]
    pub log_every: LogEveryArg,
    #[command(flatten)]
    pub numerics: NumericsArg,
}

pub fn run(a: EnsembleArgs) -> CliResult<()> {
    let spec = load_spec(&a.scene, a.numerics.numerics.as_deref(), &a.set, a.seed)?;
    let steady = a.until_steady.map(|max| a.steady.criterion(max));
    if let Some(c) = &steady {
        // Checked once here: inside the replicas it would fail each one after the start.
        c.validate()?;
        if let Some(r) = a.reference.reference() {
            r.validate()?;
        }
        if c.max_settle < a.settle {
            return Err(crate::error::CliError::BadInput(format!(
                "invalid --until-steady = {}: allowed a time >= --settle ({})",
                c.max_settle, a.settle
            )));
        }
    }
    let mother = match &a.start_from {
        Some(path) => Some(crate::runner::replicas::load_mother(
            &spec,
            path,
            a.branch_kick,
        )?),
        None => None,
    };
    crate::runner::replicas::run(&crate::runner::replicas::EnsemblePlan {
        spec,
        replicas: a.replicas,
        shard: grains::ensemble::Shard::parse(&a.shard)?,
        averaging: AveragingPlan {
            settle_time: a.branch_time.unwrap_or(a.settle),
            average_time: a.average,
            sample_every: a.sample_every,
            cg_width: a.kernel.cg_width,
            kernel: a.kernel.kernel,
            spacing: a.kernel.spacing,
            time_blocks: 1,
            steady,
            steady_reference: a.reference.reference(),
        },
        out: a.out,
        checkpoint_every: a.checkpoint_every,
        keep_end_state: false,
        stale: if a.restart {
            crate::runner::replicas::StaleReplicas::Restart
        } else {
            crate::runner::replicas::StaleReplicas::Refuse(
                "rerun with the original settings, use another --out, or add --restart to start \
                 this shard's replicas over",
            )
        },
        mother,
    })
}
