//! Accumulator parts of format version 3, read by this build: their header is version 4's
//! without `branch` (every replica then came from its own preparation). Kept so that parts
//! averaged before branching existed (the shipped `golden/paper-numerics/*.acc`, a user's
//! ensemble parts) stay readable and mergeable with new ones of the same run identity.

use super::accumulator::{Accumulator, Block, BlockKind, Header};
use super::grid::CgGrid;
use super::steady::SteadyCriterion;
use serde::Deserialize;

/// The version 3 header, field for field (bincode reads fields in this order).
#[derive(Deserialize)]
struct HeaderV3 {
    spec_digest: String,
    spec_toml: String,
    ensemble_seed: u64,
    grid: CgGrid,
    kind: BlockKind,
    settle_time: f64,
    average_time: f64,
    sample_every: f64,
    time_blocks: u64,
    steady: Option<SteadyCriterion>,
}

#[derive(Deserialize)]
pub(super) struct AccumulatorV3 {
    header: HeaderV3,
    blocks: Vec<Block>,
}

impl From<AccumulatorV3> for Accumulator {
    fn from(v3: AccumulatorV3) -> Accumulator {
        let h = v3.header;
        Accumulator {
            header: Header {
                spec_digest: h.spec_digest,
                spec_toml: h.spec_toml,
                ensemble_seed: h.ensemble_seed,
                grid: h.grid,
                kind: h.kind,
                settle_time: h.settle_time,
                average_time: h.average_time,
                sample_every: h.sample_every,
                time_blocks: h.time_blocks,
                steady: h.steady,
                branch: None,
            },
            blocks: v3.blocks,
        }
    }
}
