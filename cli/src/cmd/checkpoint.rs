//! The commands that read one checkpoint: `digest`, `render`, `export`.

use crate::error::CliResult;
use crate::figures::particles;
use crate::files;
use clap::Args;
use grains::World;
use std::path::PathBuf;

#[derive(Args)]
pub struct DigestArgs {
    /// A checkpoint file (state.ckpt of a run).
    checkpoint: PathBuf,
}

#[derive(Args)]
pub struct RenderArgs {
    /// The checkpoint to draw.
    checkpoint: PathBuf,
    /// Output image (.svg or .png).
    #[arg(long)]
    out: PathBuf,
    /// speed | id | kind
    #[arg(long, default_value = "speed")]
    color: String,
}

#[derive(Args)]
pub struct ExportArgs {
    /// The checkpoint to export.
    checkpoint: PathBuf,
    /// Output CSV file (readable by `grains run --init`).
    #[arg(long)]
    out: PathBuf,
}

pub fn digest(a: DigestArgs) -> CliResult<()> {
    let ck = files::read_checkpoint(&a.checkpoint)?;
    // The digest of a state that could run: its spec and state validated as a resume would.
    World::restore(&ck)?;
    println!("{}", grains::digest::state_digest(&ck.body.state));
    Ok(())
}

pub fn render(a: RenderArgs) -> CliResult<()> {
    files::file_out(&a.out)?;
    let ck = files::read_checkpoint(&a.checkpoint)?;
    particles::render(ck.spec.kind(), &World::restore(&ck)?, &a.color, &a.out)
}

pub fn export(a: ExportArgs) -> CliResult<()> {
    files::file_out(&a.out)?;
    let ck = files::read_checkpoint(&a.checkpoint)?;
    let world = World::restore(&ck)?;
    files::write_atomic(&a.out, files::particles_csv(&world).as_bytes())
}
