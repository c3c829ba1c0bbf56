//! Replica ensembles: seeds, shards, and the replica worlds. Replica k of an ensemble with seed
//! S runs the ensemble's scene with seed `rng::replica_seed(S, k)`, whatever shard or thread
//! runs it, so its bits — and its accumulator block — are the same everywhere. It starts from
//! its own preparation, or (with a mother) from the mother's state kicked by that seed
//! (`branch.rs`).

use crate::branch::Mother;
use crate::cg::averaging::{Averaging, AveragingPlan};
use crate::error::EngineError;
use crate::rng::replica_seed;
use crate::scene::SceneSpec;
use crate::world::World;
use std::ops::Range;

/// `--shard i/n` (1-based i): a contiguous block of replicas, floor((i−1)R/n)..floor(iR/n).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which shard, 1-based (1 ≤ index ≤ count).
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// The whole ensemble as one shard (`1/1`).
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parses `I/N` (1 ≤ I ≤ N), as `--shard` takes it.
    pub fn parse(s: &str) -> Result<Shard, EngineError> {
        let bad = || EngineError::input("--shard", s, "I/N with 1 <= I <= N, e.g. 2/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            i.trim().parse::<u64>().map_err(|_| bad())?,
            n.trim().parse::<u64>().map_err(|_| bad())?,
        );
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The replicas of this shard out of `total`: floor((i−1)R/n)..floor(iR/n). The shards of
    /// one ensemble partition 0..total.
    pub fn replicas(&self, total: u64) -> Range<u64> {
        let lo = (self.index - 1) as u128 * total as u128 / self.count as u128;
        let hi = self.index as u128 * total as u128 / self.count as u128;
        lo as u64..hi as u64
    }

    /// `part-I-of-N.acc`.
    pub fn part_name(&self) -> String {
        format!("part-{}-of-{}.acc", self.index, self.count)
    }
}

/// The spec of replica `k`: the ensemble spec with its derived seed.
pub fn replica_spec(ensemble: &SceneSpec, k: u64) -> SceneSpec {
    let mut spec = ensemble.clone();
    spec.seed = replica_seed(ensemble.seed, k);
    spec
}

/// Replica `k` at its start (step 0 of its preparation, or the mother's step) with its
/// averaging schedule (with a mother, `plan.settle_time` is the branch time).
pub fn start_replica(
    ensemble: &SceneSpec,
    replicas: u64,
    k: u64,
    plan: &AveragingPlan,
    mother: Option<&Mother>,
) -> Result<(SceneSpec, World, Averaging), EngineError> {
    let spec = replica_spec(ensemble, k);
    let world = match mother {
        None => spec.build()?,
        Some(m) => m.branch(&spec)?,
    };
    let mut averaging = Averaging::new_replica(
        &spec,
        &world,
        plan,
        &ensemble.identity_toml(),
        ensemble.seed,
        k,
        replicas,
    )?;
    if let Some(m) = mother {
        averaging.acc.header.branch = Some(m.origin.clone());
        // The replica's steadiness is its mother's (a fixed branch time decides nothing).
        averaging.steady = m.steady;
    }
    Ok((spec, world, averaging))
}

/// The accumulator header every replica of this ensemble carries (its run identity).
pub fn replica_header(
    ensemble: &SceneSpec,
    replicas: u64,
    plan: &AveragingPlan,
    mother: Option<&Mother>,
) -> Result<crate::cg::Header, EngineError> {
    let mut header = plan.header(
        ensemble,
        Some((&ensemble.identity_toml(), ensemble.seed, replicas)),
    )?;
    header.branch = mother.map(|m| m.origin.clone());
    Ok(header)
}
