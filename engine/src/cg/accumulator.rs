//! Coarse-graining accumulators: plain per-cell sums over snapshots, kept per block (a replica
//! of an ensemble, or a time block of a single run) so that every derived field has an error
//! from the spread between blocks. Merging concatenates blocks in replica order — no float is
//! added during a merge — so the merged bytes are the same for any shard layout or order.
//!
//! Per cell (grid node) and snapshot, each mobile grain i contributes with a weight `w_ic`, and
//! each contact with a weight of its branch vector; see `Sum` for the list. With the box kernel
//! at spacing = w (the default) `w_ic` = (area of i inside the cell) / (area of i) (exact
//! geometry) and a contact's weight is the fraction of its branch inside the cell; with any
//! other kernel or spacing `w_ic` = φ(r_c − r_i) × cell area and a contact's weight is
//! ∫₀¹ φ(r_c − r_j − t r_ij) dt × cell area (`spread`, `kernel`). Dividing by the cell area and
//! the snapshot count gives densities; `fields` turns the sums into the continuum fields.

use super::bracket::Reference;
use super::geometry::{disk_rect_area, split_segment};
use super::grid::CgGrid;
use super::kernel::{Kernel, KernelShape};
use super::legacy;
use super::spread;
use super::steady::SteadyCriterion;
use super::sums::{add_contact, add_point, each_contact};
pub use super::sums::{Sum, SUMS};
use crate::branch::BranchOrigin;
use crate::error::EngineError;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Sums of one block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Block {
    /// Replica index (ensembles) or time-block index (single run).
    pub index: u64,
    /// Snapshots summed into this block.
    pub samples: u64,
    /// Simulated time at which this block's averaging began (the end of settling).
    pub settled_at: f64,
    /// Whether the flow met the steady-state criterion before averaging (None: fixed settle).
    pub steady: Option<bool>,
    /// `cells × SUMS`, cell-major.
    pub sums: Vec<f64>,
}

/// What the blocks of an accumulator are.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BlockKind {
    /// Blocks are replicas 0..total of an ensemble.
    Replica {
        /// Number of replicas of the whole ensemble (not only of this part).
        total: u64,
    },
    /// Blocks are time blocks of one run.
    TimeBlock,
}

/// Identifies what was averaged; parts of one ensemble share it except for the replica range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// blake3 of the ensemble's scene spec TOML (its seed = the ensemble seed).
    pub spec_digest: String,
    /// The scene spec TOML that `spec_digest` hashes.
    pub spec_toml: String,
    /// The ensemble's seed (a single run's: its scene seed).
    pub ensemble_seed: u64,
    /// The coarse-graining grid the sums are on.
    pub grid: CgGrid,
    /// Replicas of an ensemble or time blocks of one run.
    pub kind: BlockKind,
    /// Settling time before averaging, in sqrt(d/g) (with detection: the minimum).
    pub settle_time: f64,
    /// Length of the averaging window, in sqrt(d/g).
    pub average_time: f64,
    /// Time between snapshots, in sqrt(d/g).
    pub sample_every: f64,
    /// Time blocks of a single run (1 for an ensemble's replica parts).
    pub time_blocks: u64,
    /// The steady-state detection before averaging, if any.
    pub steady: Option<SteadyCriterion>,
    /// The mean speed of the same case approached from above that a run's flow must also
    /// agree with before it counts as steady (`bracket`); None: the window criterion alone.
    pub steady_reference: Option<Reference>,
    /// Replicas branched from a mother state (`settle_time` is then the branch time); None:
    /// each from its own preparation.
    pub branch: Option<BranchOrigin>,
    /// The coarse-graining kernel (its width w; the spacing is the grid's row height `dy`).
    pub kernel: Kernel,
}

impl Header {
    /// The settings in which `self` (what a file holds) differs from `asked` (what a command
    /// asks for), each as `name: value there, value asked`, by the command-line names. Empty:
    /// the same run identity.
    pub fn differences(&self, asked: &Header) -> Vec<String> {
        let mut out = Vec::new();
        let mut differ = |name: &str, there: String, here: String| {
            if there != here {
                out.push(format!("{name}: {there} there, {here} asked"));
            }
        };
        // The spec lines only one side has (e.g. `start_speed = 7.15`), or the digests when
        // the texts say nothing more.
        let only_in = |a: &str, b: &str| -> String {
            let lines: Vec<&str> = a.lines().filter(|l| !b.lines().any(|o| o == *l)).collect();
            lines.join(", ")
        };
        let (there, here) = (
            only_in(&self.spec_toml, &asked.spec_toml),
            only_in(&asked.spec_toml, &self.spec_toml),
        );
        let spec = |digest: &str, lines: String| match lines.is_empty() {
            true => format!("spec {}", digest.get(..12).unwrap_or(digest)),
            false => format!("spec {} ({lines})", digest.get(..12).unwrap_or(digest)),
        };
        if self.spec_digest != asked.spec_digest {
            differ(
                "scene",
                spec(&self.spec_digest, there),
                spec(&asked.spec_digest, here),
            );
        }
        differ(
            "seed",
            self.ensemble_seed.to_string(),
            asked.ensemble_seed.to_string(),
        );
        differ(
            "kernel",
            self.kernel.shape.name().to_string(),
            asked.kernel.shape.name().to_string(),
        );
        differ(
            "cg-width",
            format!("{}", self.kernel.width),
            format!("{}", asked.kernel.width),
        );
        differ(
            "spacing",
            format!("{}", self.grid.dy),
            format!("{}", asked.grid.dy),
        );
        if self.grid != asked.grid && self.grid.dy == asked.grid.dy {
            differ(
                "grid",
                format!("{:?}", self.grid),
                format!("{:?}", asked.grid),
            );
        }
        differ(
            "replicas",
            format!("{:?}", self.kind),
            format!("{:?}", asked.kind),
        );
        differ(
            "settle",
            format!("{}", self.settle_time),
            format!("{}", asked.settle_time),
        );
        differ(
            "average",
            format!("{}", self.average_time),
            format!("{}", asked.average_time),
        );
        differ(
            "sample-every",
            format!("{}", self.sample_every),
            format!("{}", asked.sample_every),
        );
        differ(
            "time-blocks",
            self.time_blocks.to_string(),
            asked.time_blocks.to_string(),
        );
        differ(
            "steady criterion",
            format!("{:?}", self.steady),
            format!("{:?}", asked.steady),
        );
        let reference = |r: &Option<Reference>| match r {
            None => "none".to_string(),
            Some(r) => format!("{:?} ± {:?}", r.speed, r.error),
        };
        differ(
            "steady reference",
            reference(&self.steady_reference),
            reference(&asked.steady_reference),
        );
        let origin = |b: &Option<BranchOrigin>| match b {
            None => "each replica from its own preparation".to_string(),
            Some(b) => format!(
                "branched from mother {} (t = {}) with kick {}",
                b.mother_digest.get(..12).unwrap_or(&b.mother_digest),
                b.mother_time,
                b.kick
            ),
        };
        differ("start-from", origin(&self.branch), origin(&asked.branch));
        out
    }
}

/// The coarse-graining sums of a run or of (part of) an ensemble: a header saying what was
/// averaged and one block of sums per replica or time block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Accumulator {
    /// What was averaged (parts of one ensemble share it but for the replica range).
    pub header: Header,
    /// Sorted by `index`, no duplicates.
    pub blocks: Vec<Block>,
}

/// The most replicas an ensemble may have (`--replicas`, a stored part's total): each is a
/// run, a file name checked on start and a block of sums.
pub const MAX_REPLICAS: u64 = 100_000;
/// The most time blocks a single run may have (`--time-blocks`, a stored header's).
pub const MAX_TIME_BLOCKS: u64 = 100_000;
/// The most snapshots an accumulator may hold in all its blocks: counts stay exact in f64.
pub const MAX_SAMPLES: u64 = 1 << 53;

impl Header {
    /// Refuses a header that no run writes: a grid out of its ranges (`CgGrid::validate`), a
    /// replica total outside 1..=`MAX_REPLICAS`, time blocks outside 1..=`MAX_TIME_BLOCKS`,
    /// times that are not finite (settle and average >= 0, sample_every > 0), a spec digest
    /// that is not the digest of the spec text, a steady criterion or reference out of range.
    pub fn validate(&self, what: &str) -> Result<(), EngineError> {
        let field = |f: &str| format!("{what} {f}");
        self.grid.validate(what)?;
        spread::validate_spacing(&self.kernel, self.grid.dy, &format!("{what} "))?;
        if let BlockKind::Replica { total } = self.kind {
            if !(1..=MAX_REPLICAS).contains(&total) {
                return Err(EngineError::input(
                    &field("replica total"),
                    total,
                    &format!("1..={MAX_REPLICAS}"),
                ));
            }
        }
        if !(1..=MAX_TIME_BLOCKS).contains(&self.time_blocks) {
            return Err(EngineError::input(
                &field("time_blocks"),
                self.time_blocks,
                &format!("1..={MAX_TIME_BLOCKS}"),
            ));
        }
        for (name, t, positive) in [
            ("settle_time", self.settle_time, false),
            ("average_time", self.average_time, true),
            ("sample_every", self.sample_every, true),
        ] {
            if !(t.is_finite() && (t > 0.0 || (!positive && t == 0.0))) {
                let allowed = if positive {
                    "a finite time > 0"
                } else {
                    "a finite time >= 0"
                };
                return Err(EngineError::input(&field(name), t, allowed));
            }
        }
        if spec_digest(&self.spec_toml) != self.spec_digest {
            return Err(EngineError::input(
                &field("spec_digest"),
                self.spec_digest.get(..12).unwrap_or(&self.spec_digest),
                "the blake3 of the header's spec text",
            ));
        }
        if let Some(c) = &self.steady {
            c.validate()?;
        }
        if let Some(r) = &self.steady_reference {
            r.validate()?;
        }
        if let Some(b) = &self.branch {
            if !(b.mother_time.is_finite() && b.mother_time >= 0.0 && b.kick.is_finite()) {
                return Err(EngineError::input(
                    &field("branch"),
                    format!("t = {}, kick {}", b.mother_time, b.kick),
                    "a finite mother time >= 0 and a finite kick",
                ));
            }
        }
        Ok(())
    }
}

impl Block {
    /// Refuses a block that no run of `header` writes: an index past the replica total (or
    /// the time blocks), no samples, more than `MAX_SAMPLES`, sums of another size than the
    /// grid's or not finite, a start of averaging that is not a finite time >= 0.
    pub fn validate(&self, header: &Header, what: &str) -> Result<(), EngineError> {
        let field = |f: &str| format!("{what} block {} {f}", self.index);
        let (bound, of) = match header.kind {
            BlockKind::Replica { total } => (total, "the replica total"),
            BlockKind::TimeBlock => (header.time_blocks, "the time blocks"),
        };
        if self.index >= bound {
            return Err(EngineError::input(
                &format!("{what} block index"),
                self.index,
                &format!("below {of} ({bound})"),
            ));
        }
        if !(1..=MAX_SAMPLES).contains(&self.samples) {
            return Err(EngineError::input(
                &field("samples"),
                self.samples,
                "1 <= samples <= 2^53",
            ));
        }
        if !(self.settled_at.is_finite() && self.settled_at >= 0.0) {
            return Err(EngineError::input(
                &field("settled_at"),
                self.settled_at,
                "a finite time >= 0",
            ));
        }
        let want = header.grid.cells() * SUMS;
        if self.sums.len() != want {
            return Err(EngineError::input(
                &field("sums"),
                format!("{} values", self.sums.len()),
                &format!("{want} (21 per cell of its grid)"),
            ));
        }
        if let Some(k) = self.sums.iter().position(|x| !x.is_finite()) {
            return Err(EngineError::input(
                &field(&format!("sum {k}")),
                self.sums[k],
                "a finite number",
            ));
        }
        Ok(())
    }

    /// An empty block (no samples, zero sums) on `grid`.
    pub fn new(index: u64, grid: &CgGrid, settled_at: f64, steady: Option<bool>) -> Block {
        Block {
            index,
            samples: 0,
            settled_at,
            steady,
            sums: vec![0.0; grid.cells() * SUMS],
        }
    }

    /// Adds one snapshot of `world` with the box kernel of the grid's cells (today's default:
    /// the box at spacing = w).
    pub fn sample(&mut self, world: &World, grid: &CgGrid) {
        self.sample_with(world, grid, &Kernel::box_of(grid.dy));
    }

    /// Adds one snapshot of `world` coarse-grained with `kernel` on `grid`: the box whose window
    /// is the grid's cell by the exact areas and branch fractions below, any other kernel or
    /// spacing by `spread`.
    pub fn sample_with(&mut self, world: &World, grid: &CgGrid, kernel: &Kernel) {
        if kernel.shape != KernelShape::Box || kernel.width != grid.dy {
            self.samples += 1;
            return spread::sample(&mut self.sums, world, grid, kernel);
        }
        self.samples += 1;
        let nx = grid.nx as i64;
        let (dx, dy) = (grid.dx(), grid.dy);
        let p = &world.particles;
        for (k, b) in p.bodies[..p.n_mobile].iter().enumerate() {
            let (x, y, r) = (b.pos.x, b.pos.y, b.radius);
            let m = p.mass[k];
            let disk_area = std::f64::consts::PI * r * r;
            let ix0 = libm::floor((x - r) / dx) as i64;
            let ix1 = libm::floor((x + r) / dx) as i64;
            let iy0 = (libm::floor((y - r - grid.y0) / dy) as i64).max(0);
            let iy1 = (libm::floor((y + r - grid.y0) / dy) as i64).min(grid.ny as i64 - 1);
            for iy in iy0..=iy1 {
                let cy0 = grid.y0 + iy as f64 * dy;
                for ix in ix0..=ix1 {
                    let cx0 = ix as f64 * dx;
                    let area = disk_rect_area(r, cx0 - x, cx0 + dx - x, cy0 - y, cy0 + dy - y);
                    if area <= 0.0 {
                        continue;
                    }
                    let w = area / disk_area;
                    let (rx, ry) = (x - (cx0 + 0.5 * dx), y - (cy0 + 0.5 * dy));
                    let cell = (iy * nx + ix.rem_euclid(nx)) as usize;
                    let s = &mut self.sums[cell * SUMS..(cell + 1) * SUMS];
                    add_point(s, m * w, area, (b.vel.x, b.vel.y), w, (rx, ry));
                }
            }
        }
        let sums = &mut self.sums;
        each_contact(world, |c| {
            let branch = (c.to.x - c.from.x, c.to.y - c.from.y);
            let force = (c.force.x, c.force.y);
            split_segment(
                (c.from.x, c.from.y),
                (c.to.x, c.to.y),
                (0.0, dx, grid.y0, dy),
                |mid, frac| {
                    if let Some((ix, iy)) = grid.cell_of(mid.0, mid.1) {
                        let cell = (iy * grid.nx + ix) as usize;
                        let s = &mut sums[cell * SUMS..(cell + 1) * SUMS];
                        add_contact(s, force, branch, frac);
                    }
                },
            );
        });
    }
}

/// The first bytes of every accumulator file.
pub const MAGIC: &[u8; 8] = b"GRAINSCG";
/// 2: blocks record when averaging began and whether the flow was steady.
/// 3: headers carry the spec identity of scene format 2 (friction law `gamma_t`), the time-block
/// count and the steady criterion (every setting that changes a part's bytes).
/// 4: headers say whether the replicas were branched from a mother state (`branch`).
/// 5: headers carry the steady reference the runs were settled against (`steady_reference`).
/// 6: headers carry the kernel (shape and width w); the grid's row height is the spacing.
/// Versions 3 to 5 are still read (as replicas from their own preparations, as runs settled by
/// the window criterion alone, and as the box kernel at spacing = w: the only kinds there were).
pub const VERSION: u32 = 6;

impl Accumulator {
    /// Bytes of an accumulator part: magic, version, bincode body, blake3 of the preceding bytes.
    /// No time stamps, hosts or paths: equal sums give equal bytes.
    pub fn encode(&self) -> Vec<u8> {
        let body =
            bincode::serde::encode_to_vec(self, bincode::config::standard()).expect("encodes");
        let mut out = Vec::with_capacity(body.len() + 52);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(&body);
        let sum = blake3::hash(&out);
        out.extend_from_slice(sum.as_bytes());
        out
    }

    /// Reads the bytes `encode` writes, checking magic, version (3 to the current one), length
    /// and checksum.
    pub fn decode(bytes: &[u8]) -> Result<Accumulator, EngineError> {
        let err = |m: &str| Err(EngineError::File(format!("accumulator file {m}")));
        if bytes.len() < 8 || &bytes[..8] != MAGIC {
            return err("has the wrong magic bytes (not a grains accumulator part)");
        }
        if bytes.len() < 20 {
            return err("is truncated");
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4"));
        if !(3..=VERSION).contains(&version) {
            return Err(EngineError::File(format!(
                "accumulator file has format version {version}; this build reads 3 to {VERSION} \
                 (parts of version 2 were averaged under the format-1 friction law: run them anew)"
            )));
        }
        let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8"));
        let end = 20usize.checked_add(usize::try_from(len).unwrap_or(usize::MAX));
        let Some(end) = end.filter(|e| e.checked_add(32).is_some_and(|t| t == bytes.len())) else {
            return if (len as u128) + 52 > bytes.len() as u128 {
                err("is truncated")
            } else {
                err("is corrupt: trailing bytes")
            };
        };
        if blake3::hash(&bytes[..end]).as_bytes() != &bytes[end..] {
            return err("is corrupt: checksum mismatch");
        }
        let corrupt = |e: bincode::error::DecodeError| {
            EngineError::File(format!("accumulator file is corrupt: {e}"))
        };
        let body = &bytes[20..end];
        let (acc, used): (Accumulator, usize) = match version {
            3 => {
                let (v3, used): (legacy::AccumulatorV3<BlockKind, Block>, usize) =
                    crate::checkpoint::decode_bounded(body).map_err(corrupt)?;
                (Accumulator::from_v3(v3), used)
            }
            4 => {
                let (v4, used): (legacy::AccumulatorV4<BlockKind, Block, BranchOrigin>, usize) =
                    crate::checkpoint::decode_bounded(body).map_err(corrupt)?;
                (Accumulator::from_v4(v4), used)
            }
            5 => {
                let (v5, used): (
                    legacy::AccumulatorV5<BlockKind, Block, BranchOrigin, Reference>,
                    usize,
                ) = crate::checkpoint::decode_bounded(body).map_err(corrupt)?;
                (Accumulator::from_v5(v5), used)
            }
            _ => crate::checkpoint::decode_bounded(body).map_err(corrupt)?,
        };
        if used != end - 20 {
            return err("is corrupt: trailing bytes in the body");
        }
        acc.header.validate("accumulator")?;
        let cells = acc.header.grid.cells();
        if acc.blocks.iter().any(|b| b.sums.len() != cells * SUMS) {
            return err("is corrupt: block size does not match its grid");
        }
        acc.validate("accumulator")?;
        Ok(acc)
    }

    /// Refuses an accumulator that no run writes, whatever its checksum says (anyone can
    /// reseal a file): the header's ranges (`Header::validate`) and every block's
    /// (`Block::validate`: index within the ensemble or the time blocks, at least one sample,
    /// finite sums of the grid's size), blocks in strictly increasing index order and at most
    /// `MAX_SAMPLES` snapshots in all (so no count derived from them wraps). Run by `decode`
    /// on every read; `what` names the source in the one-line message.
    pub fn validate(&self, what: &str) -> Result<(), EngineError> {
        self.header.validate(what)?;
        let mut total: u64 = 0;
        let mut last: Option<u64> = None;
        for b in &self.blocks {
            b.validate(&self.header, what)?;
            if last.is_some_and(|l| l >= b.index) {
                return Err(EngineError::input(
                    &format!("{what} block index"),
                    b.index,
                    "blocks in strictly increasing index order (no duplicates)",
                ));
            }
            last = Some(b.index);
            total = total.saturating_add(b.samples);
        }
        if total > MAX_SAMPLES {
            return Err(EngineError::input(
                &format!("{what} samples in all blocks"),
                total,
                "at most 2^53",
            ));
        }
        Ok(())
    }

    /// Merges parts of one ensemble. Refuses different ensembles and overlapping replicas;
    /// returns the merged accumulator with blocks in index order.
    pub fn merge(parts: Vec<Accumulator>) -> Result<Accumulator, EngineError> {
        Accumulator::merge_with(parts, false)
    }

    /// As `merge`, but parts of different shard layouts may overlap: a replica held by more
    /// than one part is kept once, provided every copy is the same bits (they are, for one
    /// ensemble; a difference means a corrupt or foreign part and is refused).
    pub fn merge_overlapping(parts: Vec<Accumulator>) -> Result<Accumulator, EngineError> {
        Accumulator::merge_with(parts, true)
    }

    fn merge_with(parts: Vec<Accumulator>, overlap: bool) -> Result<Accumulator, EngineError> {
        let mut parts = parts.into_iter();
        let Some(mut merged) = parts.next() else {
            return Err(EngineError::File("merge needs at least one part".into()));
        };
        for p in parts {
            if p.header != merged.header {
                return Err(EngineError::File(format!(
                    "cannot merge parts of different ensembles ({})",
                    p.header.differences(&merged.header).join("; ")
                )));
            }
            merged.blocks.extend(p.blocks);
        }
        merged.blocks.sort_by_key(|b| b.index);
        if overlap {
            if let Some(w) = merged
                .blocks
                .windows(2)
                .find(|w| w[0].index == w[1].index && w[0] != w[1])
            {
                return Err(EngineError::File(format!(
                    "cannot merge: two parts hold different data for replica {}",
                    w[0].index
                )));
            }
            merged.blocks.dedup_by_key(|b| b.index);
        }
        if let Some(w) = merged.blocks.windows(2).find(|w| w[0].index == w[1].index) {
            return Err(EngineError::File(format!(
                "cannot merge: replica {} appears in more than one part",
                w[0].index
            )));
        }
        Ok(merged)
    }

    /// Replicas of the ensemble that no block holds (empty for time-block accumulators).
    pub fn missing(&self) -> Vec<u64> {
        let BlockKind::Replica { total } = self.header.kind else {
            return Vec::new();
        };
        let have: std::collections::BTreeSet<u64> = self.blocks.iter().map(|b| b.index).collect();
        (0..total).filter(|k| !have.contains(k)).collect()
    }
}

impl Accumulator {
    /// A format-3 part: replicas from their own preparations (no branch origin).
    fn from_v3(v3: legacy::AccumulatorV3<BlockKind, Block>) -> Accumulator {
        Accumulator::from_v4(legacy::AccumulatorV4 {
            header: legacy::HeaderV4 {
                v3: v3.header,
                branch: None,
            },
            blocks: v3.blocks,
        })
    }

    /// A format-4 part: settled by the window criterion alone (no steady reference).
    fn from_v4(v4: legacy::AccumulatorV4<BlockKind, Block, BranchOrigin>) -> Accumulator {
        Accumulator::from_v5(legacy::AccumulatorV5 {
            header: legacy::HeaderV5 {
                v3: v4.header.v3,
                steady_reference: None,
                branch: v4.header.branch,
            },
            blocks: v4.blocks,
        })
    }

    /// A format-5 part: the box kernel at spacing = w (its grid's row height).
    pub(super) fn from_v5(
        v5: legacy::AccumulatorV5<BlockKind, Block, BranchOrigin, Reference>,
    ) -> Accumulator {
        let (h, steady_reference, branch) =
            (v5.header.v3, v5.header.steady_reference, v5.header.branch);
        Accumulator {
            header: Header {
                spec_digest: h.spec_digest,
                spec_toml: h.spec_toml,
                ensemble_seed: h.ensemble_seed,
                kind: h.kind,
                settle_time: h.settle_time,
                average_time: h.average_time,
                sample_every: h.sample_every,
                time_blocks: h.time_blocks,
                steady: h.steady,
                steady_reference,
                branch,
                kernel: Kernel::box_of(h.grid.dy),
                grid: h.grid,
            },
            blocks: v5.blocks,
        }
    }
}

/// blake3 hex of a spec's TOML, the identity of an ensemble in accumulator headers.
pub fn spec_digest(spec_toml: &str) -> String {
    blake3::hash(spec_toml.as_bytes()).to_hex().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part(indices: &[(u64, f64)]) -> Accumulator {
        let grid = CgGrid {
            period: 1.0,
            nx: 1,
            y0: 0.0,
            ny: 1,
            dy: 1.0,
        };
        Accumulator {
            header: Header {
                spec_digest: spec_digest("x"),
                spec_toml: "x".into(),
                ensemble_seed: 1,
                grid: grid.clone(),
                kind: BlockKind::Replica { total: 3 },
                settle_time: 0.0,
                average_time: 1.0,
                sample_every: 0.1,
                time_blocks: 1,
                steady: None,
                steady_reference: None,
                branch: None,
                kernel: Kernel::box_of(1.0),
            },
            blocks: indices
                .iter()
                .map(|&(k, v)| {
                    let mut b = Block::new(k, &grid, 0.0, None);
                    b.sums[0] = v;
                    b.samples = 1;
                    b
                })
                .collect(),
        }
    }

    /// The never-regenerated part of format `version` in golden/formats/, decoded.
    fn fixture(version: u32) -> Accumulator {
        let path = format!(
            "{}/../golden/formats/accumulator-v{version}.acc",
            env!("CARGO_MANIFEST_DIR")
        );
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(
            u32::from_le_bytes(bytes[8..12].try_into().unwrap()),
            version
        );
        Accumulator::decode(&bytes).unwrap()
    }

    #[test]
    fn overlapping_parts_merge_once_only_when_their_copies_agree() {
        let (a, b) = (part(&[(0, 1.0), (1, 2.0)]), part(&[(1, 2.0), (2, 3.0)]));
        assert!(Accumulator::merge(vec![a.clone(), b.clone()]).is_err());
        let m = Accumulator::merge_overlapping(vec![b, a.clone()]).unwrap();
        assert_eq!(
            m.blocks.iter().map(|b| b.index).collect::<Vec<_>>(),
            [0, 1, 2]
        );
        assert!(m.missing().is_empty());
        let foreign = part(&[(1, 9.0)]);
        assert!(Accumulator::merge_overlapping(vec![a, foreign]).is_err());
    }

    #[test]
    fn version_3_parts_are_read_as_prepared_replicas_and_version_4_keeps_the_mother() {
        // A part of format 3 (before branching existed), kept as a fixture: the shipped
        // paper-numerics parts are made again whenever their states are.
        let v3 = fixture(3);
        assert_eq!(v3.header.branch, None);
        let again = Accumulator::decode(&v3.encode()).unwrap();
        assert_eq!(
            again, v3,
            "re-encoded as the current version, the same accumulator"
        );
        // A branched part says so, and its header differs from a prepared one's by the start.
        let mut branched = part(&[(0, 1.0)]);
        branched.header.branch = Some(BranchOrigin {
            mother_digest: "ab".repeat(32),
            mother_time: 12.5,
            kick: 0.01,
        });
        let decoded = Accumulator::decode(&branched.encode()).unwrap();
        assert_eq!(decoded, branched);
        let d = decoded.header.differences(&part(&[(0, 1.0)]).header);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(
            d[0].starts_with("start-from: branched from mother abababababab"),
            "{d:?}"
        );
        assert!(Accumulator::merge(vec![branched, part(&[(1, 1.0)])]).is_err());
    }

    /// A part of format 4 (before steady references), kept as a fixture (the incline-17.5
    /// paper-numerics part as made on 2026-12-20), reads as settled without a reference and
    /// re-encodes as version 5 to the same accumulator; a part settled against a
    /// reference differs from it by that reference, named, and is not merged with it.
    #[test]
    fn version_4_parts_are_read_without_a_reference_and_version_5_keeps_it() {
        let v4 = fixture(4);
        assert_eq!(v4.header.steady_reference, None);
        let again = Accumulator::decode(&v4.encode()).unwrap();
        assert_eq!(again, v4, "re-encoded as version 5, the same accumulator");
        let mut referenced = part(&[(0, 1.0)]);
        referenced.header.steady_reference = Some(Reference {
            speed: 4.37,
            error: 0.02,
        });
        let decoded = Accumulator::decode(&referenced.encode()).unwrap();
        assert_eq!(decoded, referenced);
        let d = decoded.header.differences(&part(&[(0, 1.0)]).header);
        assert_eq!(d, ["steady reference: 4.37 ± 0.02 there, none asked"]);
        assert!(Accumulator::merge(vec![referenced, part(&[(1, 1.0)])]).is_err());
    }

    /// A part of format 5 (before kernels) reads as the box at spacing = w and re-encodes as
    /// version 6 to the same accumulator; parts of another kernel, width or spacing are not
    /// merged with it, and the refusal names what differs.
    #[test]
    fn version_5_parts_are_the_box_at_spacing_w_and_other_kernels_are_not_merged() {
        let v5 = fixture(5);
        assert_eq!(v5.header.kernel, Kernel::box_of(v5.header.grid.dy));
        assert_eq!(Accumulator::decode(&v5.encode()).unwrap(), v5);
        let mut lucy = part(&[(1, 1.0)]);
        lucy.header.kernel.shape = KernelShape::Lucy;
        assert_eq!(Accumulator::decode(&lucy.encode()).unwrap(), lucy);
        let e = Accumulator::merge(vec![part(&[(0, 1.0)]), lucy])
            .unwrap_err()
            .to_string();
        assert!(e.contains("kernel: lucy there, box asked"), "{e}");
        let mut wider = part(&[(1, 1.0)]);
        wider.header.kernel.width = 2.0;
        let d = wider.header.differences(&part(&[(0, 1.0)]).header);
        assert_eq!(d, ["cg-width: 2 there, 1 asked"]);
        // A stored spacing the kernel cannot use is refused on reading.
        wider.header.grid.dy = 0.75;
        let e = Accumulator::decode(&wider.encode())
            .unwrap_err()
            .to_string();
        assert!(e.contains("spacing") && e.contains("whole k"), "{e}");
    }

    #[test]
    fn a_refusal_for_another_scene_names_the_spec_lines_that_differ() {
        let with_spec = |toml: &str| {
            let mut p = part(&[(0, 1.0)]);
            p.header.spec_toml = toml.into();
            p.header.spec_digest = spec_digest(toml);
            p.header
        };
        let old = with_spec("kind = \"incline\"\ntheta = 14.5\n");
        let new = with_spec("kind = \"incline\"\ntheta = 14.5\nstart_speed = 7.15\n");
        let d = old.differences(&new);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].starts_with("scene: spec "), "{d:?}");
        assert!(d[0].ends_with("(start_speed = 7.15) asked"), "{d:?}");
        assert!(!d[0].contains("theta"), "{d:?}");
        assert!(old.differences(&old.clone()).is_empty());
    }
}
