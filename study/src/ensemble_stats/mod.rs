//! Statistics of replica ensembles and time blocks: equivalence of two ensembles (cell by
//! cell, region means, random splits), trends of a run's time blocks, decorrelation times,
//! settle times, and the distributions and multiple-test corrections they use.

pub mod decorrelation;
pub mod distributions;
pub mod drift;
pub mod equivalence;
pub mod fluctuation_split;
pub mod joint;
pub mod margins;
pub mod multiple_tests;
pub mod region_means;
pub mod settle_times;
pub mod splits;

/// An accumulator header for the tests' hand-built ensembles and runs: a stand-in spec, no
/// steady criterion, no branch, a box kernel of 1 d.
#[cfg(test)]
pub(crate) fn test_header(
    grid: grains::cg::grid::CgGrid,
    kind: grains::cg::accumulator::BlockKind,
    average_time: f64,
    sample_every: f64,
    time_blocks: u64,
) -> grains::cg::accumulator::Header {
    grains::cg::accumulator::Header {
        spec_digest: grains::cg::accumulator::spec_digest("x"),
        spec_toml: "x".into(),
        ensemble_seed: 1,
        grid,
        kind,
        settle_time: 0.0,
        average_time,
        sample_every,
        time_blocks,
        steady: None,
        steady_reference: None,
        branch: None,
        kernel: grains::cg::kernel::Kernel::box_of(1.0),
    }
}
