//! `grains fields`: an accumulator to fields.csv and fields.vti with the chosen filters.

use crate::error::CliResult;
use clap::Args;
use grains::cg::filters::FilterOptions;
use std::path::PathBuf;

#[derive(Args)]
pub struct FieldsArgs {
    /// Accumulator file (cg.acc of a run, or a merged ensemble).
    pub acc: PathBuf,
    /// Output directory (fields.csv, fields.vti).
    #[arg(long)]
    pub out: PathBuf,
    /// Apply the paper's filters (5 d from boundaries, 10 d below the surface, 1.5% error).
    #[arg(long)]
    pub paper_filters: bool,
    /// Keep only cells at least this far from a boundary (d).
    #[arg(value_parser = crate::args::non_negative, long)]
    pub boundary_distance: Option<f64>,
    /// Keep only cells at least this far below the free surface (d).
    #[arg(value_parser = crate::args::non_negative, long)]
    pub surface_distance: Option<f64>,
    /// Keep only cells whose relative errors of mu, phi, I, f are at most this.
    #[arg(value_parser = crate::args::positive, long)]
    pub max_relative_error: Option<f64>,
}

pub fn run(a: FieldsArgs) -> CliResult<()> {
    let acc = crate::files::read_accumulator(&a.acc)?;
    let base = if a.paper_filters {
        FilterOptions::PAPER
    } else {
        FilterOptions::default()
    };
    let opts = FilterOptions {
        boundary_distance: a.boundary_distance.or(base.boundary_distance),
        surface_distance: a.surface_distance.or(base.surface_distance),
        max_relative_error: a.max_relative_error.or(base.max_relative_error),
    };
    let f = crate::fields_out::write(&acc, &opts, &a.out)?;
    println!(
        "fields {} cells, {} samples in {} blocks -> {}",
        f.grid.cells(),
        f.samples,
        f.blocks,
        a.out.display()
    );
    Ok(())
}
