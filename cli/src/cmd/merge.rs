//! `grains merge`: accumulator parts of any shard layout into one file (the same bytes
//! whatever the layout or order).

use crate::error::CliResult;
use crate::runner::replicas;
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

pub fn run(a: MergeArgs) -> CliResult<()> {
    crate::files::file_out(&a.out)?;
    replicas::merge(&a.parts, &a.out, a.allow_missing)
}
