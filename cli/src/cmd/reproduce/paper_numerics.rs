//! The shipped paper-numerics accumulators (golden/paper-numerics/, made by
//! scripts/paper-numerics.sh): the quick reproduction compares its cases with them
//! (`grains_study::reproduce::numerics_check`) without rerunning them.

use crate::error::CliResult;
use grains::cg::Accumulator;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

const SHIPPED: &str = include_str!("../../../../golden/paper-numerics/manifest.toml");

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Manifest {
    #[serde(default)]
    pub accumulator: Vec<Entry>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Entry {
    pub case: String,
    pub file: String,
    pub blake3: String,
    /// Simulated time of relaxation under the paper's numerics before averaging, and whether
    /// it met the steady criterion (3 windows of 50, 3 %, at most 1500 time units).
    pub relaxed: f64,
    pub steady: bool,
    /// Wall seconds of relaxation and averaging on one core of the machine that made it.
    pub wall_seconds: f64,
    pub command: String,
}

pub fn default_dir() -> PathBuf {
    super::ensemble_set::golden_dir("paper-numerics")
}

pub fn shipped() -> CliResult<Manifest> {
    super::ensemble_set::compiled_manifest(SHIPPED, "paper-numerics")
}

/// Every shipped accumulator, by case name, each checked against its digest.
pub fn load() -> CliResult<(Manifest, Vec<(String, Accumulator)>)> {
    let manifest = shipped()?;
    let dir = default_dir();
    let mut out = Vec::new();
    for e in &manifest.accumulator {
        let bytes = super::ensemble_set::read_verified(&dir.join(&e.file), &e.blake3)?;
        out.push((e.case.clone(), Accumulator::decode(&bytes)?));
    }
    Ok((manifest, out))
}

#[cfg(test)]
mod tests {
    /// Every shipped accumulator is the file its compiled-in manifest names (a file made
    /// again without its new blake3, or the reverse, fails here rather than in a report).
    #[test]
    fn the_shipped_accumulators_match_their_manifest() {
        let (manifest, accs) = super::load().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(accs.len(), manifest.accumulator.len());
    }
}
