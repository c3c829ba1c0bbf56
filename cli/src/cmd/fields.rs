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

/// Whether the accumulator's blocks hold fewer samples than its averaging window asks for (a
/// run that ended before its window did): the fields are then of a partial average.
fn partial_warning(acc: &grains::cg::Accumulator) -> Option<String> {
    let h = &acc.header;
    let window = (h.average_time / h.sample_every).floor() as u64;
    let (have, want) = match h.kind {
        grains::cg::BlockKind::TimeBlock => (acc.blocks.iter().map(|b| b.samples).sum(), window),
        grains::cg::BlockKind::Replica { .. } => (
            acc.blocks.iter().map(|b| b.samples).min().unwrap_or(0),
            window,
        ),
    };
    (have + 1 < want).then(|| {
        format!(
            "{have} samples of the about {want} its averaging window asks for (the run ended \
             before its window did; resume its state.ckpt to complete it): these fields are of \
             a partial average"
        )
    })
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
    if let Some(w) = partial_warning(&acc) {
        eprintln!("warning: {}: {w}", a.acc.display());
    }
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
