//! `grains fields`: an accumulator (or one checkpointed snapshot, coarse-grained with the
//! chosen kernel) to fields.csv and fields.vti with the chosen filters.

use crate::error::{CliError, CliResult};
use clap::Args;
use grains::cg::averaging::AveragingPlan;
use grains::cg::filters::FilterOptions;
use grains::cg::kernel::KernelShape;
use grains::cg::{Accumulator, Block};
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct FieldsArgs {
    /// Accumulator file (cg.acc of a run, or a merged ensemble), or a checkpoint (state.ckpt:
    /// its one snapshot is coarse-grained with --kernel, --cg-width, --spacing; no errors).
    pub acc: PathBuf,
    /// Kernel: box | gaussian | lucy (default box; an accumulator's must match, its sums were
    /// made with it).
    #[arg(value_parser = crate::args::kernel, long)]
    pub kernel: Option<KernelShape>,
    /// Kernel width w in d, 0.5 to 5 (default 1; an accumulator's must match).
    #[arg(value_parser = crate::args::positive, long)]
    pub cg_width: Option<f64>,
    /// Grid spacing in d, 0.25 to w (default w; an accumulator's must match).
    #[arg(value_parser = crate::args::positive, long)]
    pub spacing: Option<f64>,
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

/// The accumulator `path` holds, refusing asked kernel settings it was not made with; or the
/// one snapshot of the checkpoint `path` coarse-grained with the asked kernel.
fn accumulator(a: &FieldsArgs, path: &Path) -> CliResult<Accumulator> {
    let bytes =
        std::fs::read(path).map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))?;
    if bytes.starts_with(grains::cg::accumulator::MAGIC) {
        let acc = crate::files::read_accumulator(path)?;
        let h = &acc.header;
        let held = [
            (
                "--kernel",
                a.kernel.map(|k| k.name().to_string()),
                h.kernel.shape.name().to_string(),
            ),
            (
                "--cg-width",
                a.cg_width.map(|w| w.to_string()),
                h.kernel.width.to_string(),
            ),
            (
                "--spacing",
                a.spacing.map(|s| s.to_string()),
                h.grid.dy.to_string(),
            ),
        ];
        for (option, asked, there) in held {
            if let Some(asked) = asked.filter(|asked| *asked != there) {
                return Err(CliError::BadInput(format!(
                    "{}: {option} {asked} asked, but its sums were made with {there} (the                      allowed value; average again with {option} {asked}, or coarse-grain a                      checkpoint)",
                    path.display()
                )));
            }
        }
        return Ok(acc);
    }
    let ck = crate::files::read_checkpoint(path)?;
    let world = grains::World::restore(&ck)?;
    let plan = AveragingPlan {
        settle_time: 0.0,
        average_time: world.dt(),
        sample_every: world.dt(),
        cg_width: a.cg_width.unwrap_or(1.0),
        kernel: a.kernel.unwrap_or(KernelShape::Box),
        spacing: a.spacing,
        time_blocks: 1,
        steady: None,
        steady_reference: None,
    };
    let header = plan.header(&ck.spec, None)?;
    let mut block = Block::new(0, &header.grid, world.time(), None);
    block.sample_with(&world, &header.grid, &header.kernel);
    Ok(Accumulator {
        header,
        blocks: vec![block],
    })
}

pub fn run(a: FieldsArgs) -> CliResult<()> {
    let acc = accumulator(&a, &a.acc)?;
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
