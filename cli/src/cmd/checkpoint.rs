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
    /// Output file.
    #[arg(long)]
    out: PathBuf,
    /// csv (`id,x,y,vx,vy,omega,radius,fixed`; `run --init` reads it) | lammps-data (a LAMMPS
    /// data file, atom style sphere: LAMMPS's `read_data` and `run --init` read it) | xyz
    /// (extended XYZ) | vtp (VTK XML PolyData: ParaView, OVITO). Ids count from 1 in each.
    #[arg(long, value_enum, default_value = "csv")]
    format: ExportFormat,
    /// Encoding of a vtp export's arrays: binary | zlib | ascii (as for `run --dump`).
    #[arg(long, value_enum, default_value = "binary")]
    vtp_encoding: crate::dump::VtpEncoding,
}

/// What `grains export` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    Csv,
    LammpsData,
    Xyz,
    Vtp,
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
    let text = match a.format {
        ExportFormat::Csv => files::particles_csv(&world),
        ExportFormat::LammpsData => crate::lammps_data::write(&ck.spec, &world),
        ExportFormat::Xyz => crate::dump::xyz(&world),
        ExportFormat::Vtp => crate::dump::vtp(&world, a.vtp_encoding),
    };
    files::write_atomic(&a.out, text.as_bytes())
}
