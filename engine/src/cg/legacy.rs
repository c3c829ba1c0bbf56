//! Accumulator parts of format version 3, read by this build: their header is version 4's
//! without `branch` (every replica then came from its own preparation). Kept so that parts
//! averaged before branching existed (`golden/paper-numerics/incline-14.5.acc`, the fixture
//! `golden/formats/accumulator-v3.acc`, a user's
//! ensemble parts) stay readable and mergeable with new ones of the same run identity.
//! Generic over the block kind and block types (`accumulator.rs` fills them in and converts),
//! so this file does not import the one that reads it.

use super::grid::CgGrid;
use super::steady::SteadyCriterion;
use serde::Deserialize;

/// The version 3 header, field for field (bincode reads fields in this order).
#[derive(Deserialize)]
pub(super) struct HeaderV3<Kind> {
    pub spec_digest: String,
    pub spec_toml: String,
    pub ensemble_seed: u64,
    pub grid: CgGrid,
    pub kind: Kind,
    pub settle_time: f64,
    pub average_time: f64,
    pub sample_every: f64,
    pub time_blocks: u64,
    pub steady: Option<SteadyCriterion>,
}

#[derive(Deserialize)]
pub(super) struct AccumulatorV3<Kind, Block> {
    pub header: HeaderV3<Kind>,
    pub blocks: Vec<Block>,
}
