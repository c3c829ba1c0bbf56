//! Accumulator parts of format versions 3 to 5, read by this build. Version 3's header is
//! version 4's without `branch` (every replica then came from its own preparation); version
//! 4's is version 5's without `steady_reference` (no run was then compared with a reference);
//! version 5's is version 6's without `kernel` (every part was the box at spacing = w).
//! Kept so that parts averaged before (the fixtures `golden/formats/accumulator-v3.acc` and
//! `accumulator-v4.acc`, the shipped paper-numerics parts, a user's ensemble parts) stay
//! readable and mergeable with new ones of the same run identity.
//! Generic over the block kind, block and branch origin types (`accumulator.rs` fills them in
//! and converts), so this file does not import the one that reads it.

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

/// The version 4 header: version 3's fields and the branch origin. (bincode writes a nested
/// struct as its fields in order, so this is byte for byte version 4's flat header.)
#[derive(Deserialize)]
pub(super) struct HeaderV4<Kind, Branch> {
    pub v3: HeaderV3<Kind>,
    pub branch: Option<Branch>,
}

#[derive(Deserialize)]
pub(super) struct AccumulatorV4<Kind, Block, Branch> {
    pub header: HeaderV4<Kind, Branch>,
    pub blocks: Vec<Block>,
}

/// The version 5 header: version 3's fields, the steady reference, then the branch origin
/// (the order version 5 wrote them in).
#[derive(Deserialize)]
pub(super) struct HeaderV5<Kind, Branch, Reference> {
    pub v3: HeaderV3<Kind>,
    pub steady_reference: Option<Reference>,
    pub branch: Option<Branch>,
}

#[derive(Deserialize)]
pub(super) struct AccumulatorV5<Kind, Block, Branch, Reference> {
    pub header: HeaderV5<Kind, Branch, Reference>,
    pub blocks: Vec<Block>,
}

/// A checkpoint's averaging state (attachment `cg`) as builds before accumulator format 6
/// wrote it: `Averaging` field for field, its accumulator of format 5.
#[derive(Deserialize)]
pub(super) struct AveragingV5<Detector, Acc> {
    pub first_step: u64,
    pub end_step: u64,
    pub stride: u64,
    pub time_blocks: u64,
    pub replica: Option<u64>,
    pub average_steps: u64,
    pub detector: Option<Detector>,
    pub steady: Option<bool>,
    pub acc: Acc,
}
