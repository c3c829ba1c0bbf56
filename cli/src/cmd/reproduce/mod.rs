//! `grains reproduce --profile quick|paper|ensemble [--out DIR] [--shard i/n]`: the paper's study end to
//! end — the cases' runs (resumable; shardable for the ensemble profiles), their fields, the
//! fits, the figures, and a report that checks each of the paper's claims against the data.
//! Layout of DIR: cases/NAME/ (runs), fields/NAME/fields.{csv,vti}, figures/*.{svg,png},
//! fits.json, manifest.json, report.md, report.html.

pub mod cost;
mod ensemble_blocks;
pub mod ensemble_set;
pub mod figs;
mod model_choices;
mod mother;
pub mod paper_numerics;
mod pipeline;
mod reference;
pub mod report;
pub mod runs;
pub mod steady_set;
mod summary;

pub use pipeline::filter_words;

use super::{LogEveryArg, ThreadsArg};
use crate::args;
use crate::error::CliResult;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct ReproduceArgs {
    /// quick (default: one time-blocked run per case from the shipped steady states, about 22
    /// minutes on 2 cores with the build) | paper (the paper's numerics and replica counts; prints its cost
    /// first) | ensemble (the paper profile's protocol on the quick profile's fast numerics,
    /// replica counts from --replicas) | tiny (small scenes for the pipeline's tests;
    /// meaningless numbers).
    #[arg(
        long,
        default_value = "quick",
        value_name = "quick|paper|ensemble|tiny"
    )]
    pub profile: String,
    /// Replicas per case of each geometry (ensemble and tiny profiles), e.g.
    /// `incline=20,intruder=8,silo=16`; a key left out keeps the profile's count (ensemble:
    /// the paper's 20, 100, 200). Each from 2 to 10 times the paper's count.
    #[arg(long, value_name = "incline=N,intruder=N,silo=N")]
    pub replicas: Option<String>,
    /// Averaging time of every case of a geometry (ensemble and tiny profiles), e.g.
    /// `intruder=1000` (the paper profile's: incline and intruder 200, silo 100); from 1 to
    /// 10000 time units.
    #[arg(long, value_name = "incline=T,intruder=T,silo=T")]
    pub average: Option<String>,
    /// Output directory (cases/, fields/, figures/, fits.json, report.md/html).
    #[arg(long, default_value = "runs/reproduce")]
    pub out: PathBuf,
    /// Run only shard I/N of every case's replicas (paper profile); merge by running again
    /// without --shard once every part is in DIR.
    #[arg(long)]
    pub shard: Option<String>,
    /// Make the quick profile's steady checkpoints (in --steady-dir) instead of reproducing.
    #[arg(long)]
    pub make_steady: bool,
    /// Only the case of this name, or else the cases whose name starts with it (e.g.
    /// `intruder`, `silo-10`). With --make-steady: the other entries of the directory's
    /// manifest are kept. Otherwise only those cases run (or this shard of them) and nothing is analysed: with --shard K/R of a
    /// case of R replicas it rebuilds replica K-1 alone (cases/NAME/replicas/rK-1.acc).
    #[arg(long)]
    pub only: Option<String>,
    /// Directory of the quick profile's steady checkpoints (default: golden/steady/quick of
    /// the checkout this binary was built from).
    #[arg(long)]
    pub steady_dir: Option<PathBuf>,
    /// Once every case has finished: also write each case's merged part and a manifest of
    /// their blake3 digests and commands to this directory (golden/ensemble: the ensemble
    /// `reproduce --profile quick` verifies).
    #[arg(long, value_name = "DIR")]
    pub ship: Option<PathBuf>,
    /// Analyse the finished runs in DIR again (fields, fits, figures, report) without running.
    #[arg(long)]
    pub analyse_only: bool,
    /// Print the plan and its cost (measured here on a flowing state per scene), then stop.
    #[arg(long)]
    pub plan_only: bool,
    /// Start every replica from its own preparation, also in the scenes the profile branches
    /// from a mother run (paper: the silo; docs/reproduce.md).
    #[arg(long)]
    pub from_rest: bool,
    /// Wall seconds between a running case's checkpoints.
    #[arg(value_parser = args::non_negative, long, default_value_t = 60.0)]
    pub checkpoint_every: f64,
    /// Store each single run's average in time blocks of this many time units instead of the
    /// profile's (quick: 50; 200 below 15°; 25 for the silo), e.g. 5: the report's u² split at
    /// 10, 50 and 200 time units for every case (10 does not divide the silo's 25). The verdicts are still computed on the profile's blocks (merged
    /// from these; the same to the rounding of the sums). Runs of other blocks in --out are
    /// made again: use a new folder.
    #[arg(value_parser = args::positive, long)]
    pub block_time: Option<f64>,
    /// Compare the verdicts with those of a stored fits.json (e.g. golden/expected/quick/fits.json)
    /// and exit 1 naming every claim whose verdict changed (for a lab's CI).
    #[arg(long)]
    pub check: Option<PathBuf>,
    #[command(flatten)]
    pub threads: ThreadsArg,
    #[command(flatten)]
    pub log_every: LogEveryArg,
}

pub fn run(a: ReproduceArgs) -> CliResult<()> {
    pipeline::run(&pipeline::ReproducePlan {
        profile: grains_study::reproduce::Profile::parse(&a.profile)?,
        replicas: a.replicas,
        average: a.average,
        out: a.out,
        shard: a.shard,
        make_steady: a.make_steady,
        only: a.only,
        steady_dir: a.steady_dir,
        analyse_only: a.analyse_only,
        ship: a.ship,
        plan_only: a.plan_only,
        from_rest: a.from_rest,
        checkpoint_every: a.checkpoint_every,
        check: a.check,
        block_time: a.block_time,
    })
}
