//! The commands around the runs: `merge` (accumulator parts), `fit` (fields files), `audit`
//! (determinism), `fuzz` (the decoders).

use super::ThreadsArg;
use crate::error::CliResult;
use crate::{args, audit, ensemble, fit_cmd, fuzz};
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct MergeArgs {
    /// The parts (part-I-of-N.acc of each shard), in any order.
    parts: Vec<PathBuf>,
    /// The merged accumulator (its manifest goes beside it, extension .manifest.json).
    #[arg(long)]
    out: PathBuf,
    /// Accept an ensemble with missing replicas (they are listed in the output).
    #[arg(long)]
    allow_missing: bool,
}

#[derive(Args)]
pub struct FitArgs {
    /// fields.csv files (from `grains fields`); only their kept cells are fitted.
    fields: Vec<PathBuf>,
    /// Output JSON with the fitted parameters, errors and reduced chi-square.
    #[arg(long)]
    out: PathBuf,
}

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

#[derive(Args)]
pub struct FuzzArgs {
    /// checkpoint | checkpoint-resealed (mutants get a fresh checksum, so the decoding and
    /// validation behind it are fuzzed) | accumulator | scene.
    #[arg(long)]
    target: String,
    /// Wall seconds to fuzz for.
    #[arg(value_parser = args::non_negative, long, default_value_t = 60.0)]
    seconds: f64,
    /// Seed of the mutations (a run is reproducible from it).
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

pub fn merge(a: MergeArgs) -> CliResult<()> {
    ensemble::merge(&a.parts, &a.out, a.allow_missing)
}

pub fn fit(a: FitArgs) -> CliResult<()> {
    fit_cmd::run(&a.fields, &a.out)
}

pub fn audit(a: AuditArgs) -> CliResult<()> {
    audit::run(&a.scene, a.quick)
}

pub fn fuzz(a: FuzzArgs) -> CliResult<()> {
    fuzz::run(&a.target, a.seconds, a.seed)
}
