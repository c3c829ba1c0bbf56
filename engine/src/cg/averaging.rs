//! The averaging phase of a run: which steps are sampled, into which block, and the running
//! accumulator. It travels in checkpoints (attachment `cg`), so a resumed averaging run gives
//! the same accumulator bits as one that never stopped.

use super::accumulator::{spec_digest, Accumulator, Block, BlockKind, Header};
use super::bracket::Reference;
use super::grid::CgGrid;
use super::kernel::{Kernel, KernelShape};
use super::legacy;
use super::steady::{Detection, SteadyCriterion, SteadyDetector};
use crate::branch::BranchOrigin;
use crate::error::EngineError;
use crate::scene::SceneSpec;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Checkpoint attachment of a run's averaging state (`Averaging::encode`).
pub const ATTACHMENT: &str = "cg";

/// The averaging schedule of one run (a single run or a replica) and its running
/// accumulator: which steps are sampled, into which block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Averaging {
    /// First sampled step (the end of settling), and the end of averaging (exclusive).
    pub first_step: u64,
    /// End of averaging (exclusive), a step.
    pub end_step: u64,
    /// Steps between snapshots.
    pub stride: u64,
    /// Time blocks of a single run (ignored for a replica, whose block is its index).
    pub time_blocks: u64,
    /// The replica index, for a replica of an ensemble (its one block); None: a single run.
    pub replica: Option<u64>,
    /// Length of the averaging window in steps.
    pub average_steps: u64,
    /// While settling with steady-state detection: the detector (`first_step`/`end_step` are
    /// then upper bounds, fixed when it decides).
    pub detector: Option<SteadyDetector>,
    /// Whether the flow met the steady criterion (None: a fixed settle time, no detection).
    pub steady: Option<bool>,
    /// The sums so far.
    pub acc: Accumulator,
}

/// What the user asks for, in simulated time.
#[derive(Clone, Copy, Debug)]
pub struct AveragingPlan {
    /// Settling time before the first snapshot, in sqrt(d/g) (with detection: the minimum).
    pub settle_time: f64,
    /// Length of the averaging window, in sqrt(d/g).
    pub average_time: f64,
    /// Time between snapshots, in sqrt(d/g) (rounded to whole steps, at least one).
    pub sample_every: f64,
    /// Coarse-graining kernel width w, in d (what it means per kernel: `kernel`).
    pub cg_width: f64,
    /// The kernel's shape.
    pub kernel: KernelShape,
    /// The grid's spacing, in d (None: w, the box kernel's cells).
    pub spacing: Option<f64>,
    /// Time blocks of a single run (≥ 1): the error comes from their spread.
    pub time_blocks: u64,
    /// Detect steady flow after `settle_time` (then a minimum) instead of a fixed settle.
    pub steady: Option<SteadyCriterion>,
    /// With detection: the flow is steady only once its mean speed also agrees with this one,
    /// the same case approached from above (`bracket`).
    pub steady_reference: Option<Reference>,
}

impl AveragingPlan {
    /// The accumulator header this plan gives a run of `spec` (a single run), or a replica of
    /// the ensemble (`ensemble`: its spec TOML, seed and replica count): every setting that
    /// changes the bytes of the result, so two runs may share results only if their headers
    /// are equal (`Header::differences` names what differs).
    pub fn header(
        &self,
        spec: &crate::scene::SceneSpec,
        ensemble: Option<(&str, u64, u64)>,
    ) -> Result<Header, EngineError> {
        let kernel = Kernel {
            shape: self.kernel,
            width: self.cg_width,
        };
        let grid = kernel_grid(spec, &kernel, self.spacing)?;
        let (spec_toml, ensemble_seed, kind) = match ensemble {
            Some((toml, seed, total)) => (toml.to_string(), seed, BlockKind::Replica { total }),
            None => (spec.identity_toml(), spec.seed, BlockKind::TimeBlock),
        };
        Ok(Header {
            spec_digest: spec_digest(&spec_toml),
            spec_toml,
            ensemble_seed,
            grid,
            kind,
            settle_time: self.settle_time,
            average_time: self.average_time,
            sample_every: self.sample_every,
            time_blocks: if ensemble.is_some() {
                1
            } else {
                self.time_blocks
            },
            steady: self.steady,
            steady_reference: self.steady.and(self.steady_reference),
            branch: None,
            kernel,
        })
    }
}

/// The grid of `spec` for `kernel` at `spacing` (None: w), refusing what the kernel cannot use
/// (`spread::validate_spacing`) and, in the silo, anything but the box at spacing = w: a
/// wider window or a smooth kernel near a side wall would reach through it, across the x
/// period, to the grains beyond the other wall.
pub fn kernel_grid(
    spec: &SceneSpec,
    kernel: &Kernel,
    spacing: Option<f64>,
) -> Result<CgGrid, EngineError> {
    kernel.validate("")?;
    let s = spacing.unwrap_or(kernel.width);
    super::spread::validate_spacing(kernel, s, "")?;
    let cells_only = kernel.shape == KernelShape::Box && s == kernel.width;
    if matches!(spec.geometry, crate::scene::Geometry::Silo(_)) && !cells_only {
        return Err(EngineError::input(
            "kernel",
            format!("{} at spacing {s}", kernel.shape.name()),
            "box at spacing = w in the silo (a wider reach crosses its side walls)",
        ));
    }
    CgGrid::for_scene(spec, s)
}

impl Averaging {
    /// Starts the averaging schedule of a single run at the world's current step (errors from
    /// time blocks).
    pub fn new(
        spec: &SceneSpec,
        world: &World,
        plan: &AveragingPlan,
    ) -> Result<Averaging, EngineError> {
        Averaging::start(spec, world, plan, None)
    }

    /// Starts the averaging schedule of replica `k` of an ensemble of `total` replicas.
    pub fn new_replica(
        spec: &SceneSpec,
        world: &World,
        plan: &AveragingPlan,
        ensemble_toml: &str,
        ensemble_seed: u64,
        k: u64,
        total: u64,
    ) -> Result<Averaging, EngineError> {
        Averaging::start(
            spec,
            world,
            plan,
            Some((ensemble_toml, ensemble_seed, k, total)),
        )
    }

    fn start(
        spec: &SceneSpec,
        world: &World,
        plan: &AveragingPlan,
        ensemble: Option<(&str, u64, u64, u64)>,
    ) -> Result<Averaging, EngineError> {
        let dt = world.dt();
        let steps = |t: f64, field: &str| -> Result<u64, EngineError> {
            if !(t.is_finite() && t >= 0.0) {
                return Err(EngineError::input(field, t, "a finite time >= 0"));
            }
            // Each of settle, average and the stride at most 2^53 / 4 steps: their sums with
            // the world's step stay below 2^53 (and never wrap).
            if t / dt > (crate::state_check::MAX_STEP / 4) as f64 {
                return Err(EngineError::input(
                    field,
                    t,
                    &format!("at most 2^51 steps of dt = {dt:e}"),
                ));
            }
            Ok(libm::round(t / dt) as u64)
        };
        let settle = steps(plan.settle_time, "settle")?;
        let average = steps(plan.average_time, "average")?;
        let stride = steps(plan.sample_every, "sample_every")?.max(1);
        if average < stride {
            return Err(EngineError::input(
                "average",
                plan.average_time,
                &format!("at least one sampling interval ({})", plan.sample_every),
            ));
        }
        if plan.time_blocks == 0 {
            return Err(EngineError::input("time_blocks", 0, ">= 1"));
        }
        if let Some(r) = &plan.steady_reference {
            r.validate()?;
        }
        let detector = plan
            .steady
            .as_ref()
            .map(|c| SteadyDetector::new(c, dt, world.step, settle, stride))
            .transpose()?;
        // With detection the window's position is an upper bound until the detector decides.
        let settle_bound = match &detector {
            Some(d) => d.deadline_step - world.step + d.window_steps,
            None => settle,
        };
        let header = plan.header(
            spec,
            ensemble.map(|(toml, seed, _, total)| (toml, seed, total)),
        )?;
        Ok(Averaging {
            first_step: world.step + settle_bound,
            end_step: world.step + settle_bound + average,
            stride,
            time_blocks: plan.time_blocks,
            replica: ensemble.map(|e| e.2),
            average_steps: average,
            steady: detector.as_ref().map(|_| false),
            detector,
            acc: Accumulator {
                header,
                blocks: Vec::new(),
            },
        })
    }

    /// Steps from the world's current step to the end of averaging.
    /// (An upper bound while the steady-state detector has not decided.)
    pub fn remaining_steps(&self, world: &World) -> u64 {
        self.end_step.saturating_sub(world.step)
    }

    /// Call after every step: samples the world when the schedule says so.
    pub fn observe(&mut self, world: &World) {
        let s = world.step;
        if let Some(d) = self.detector.as_mut() {
            match d
                .observe_against(world, self.acc.header.steady_reference.as_ref())
                .0
            {
                Detection::Settling => return,
                verdict => {
                    self.steady = Some(verdict == Detection::Steady);
                    self.detector = None;
                    self.first_step = s;
                    self.end_step = s + self.average_steps;
                }
            }
        }
        if s < self.first_step
            || s >= self.end_step
            || !(s - self.first_step).is_multiple_of(self.stride)
        {
            return;
        }
        let index = match self.replica {
            Some(k) => k,
            None => (s - self.first_step) * self.time_blocks / (self.end_step - self.first_step),
        };
        let (grid, kernel) = (self.acc.header.grid.clone(), self.acc.header.kernel);
        if self.acc.blocks.last().is_none_or(|b| b.index != index) {
            let settled_at = self.first_step as f64 * world.dt();
            self.acc
                .blocks
                .push(Block::new(index, &grid, settled_at, self.steady));
        }
        self.acc
            .blocks
            .last_mut()
            .expect("just pushed")
            .sample_with(world, &grid, &kernel);
    }

    /// Steps the world `steps` times, sampling on schedule.
    pub fn run(&mut self, world: &mut World, steps: u64) -> Result<(), EngineError> {
        for _ in 0..steps {
            world.step()?;
            self.observe(world);
        }
        Ok(())
    }

    /// Bytes of the averaging state (bincode), for the checkpoint attachment `ATTACHMENT`.
    pub fn encode(&self) -> Vec<u8> {
        bincode::serde::encode_to_vec(self, bincode::config::standard()).expect("encodes")
    }

    /// Reads the bytes `encode` writes, or those of a build before kernels (its accumulator
    /// header without the kernel: the box at spacing = w), and refuses a state no run writes
    /// (`validate`). Both layouts must use every byte, so neither is taken for the other.
    pub fn decode(bytes: &[u8]) -> Result<Averaging, EngineError> {
        let whole = |used: usize| used == bytes.len();
        let a = match crate::checkpoint::decode_bounded::<Averaging>(bytes) {
            Ok((a, used)) if whole(used) => a,
            current => {
                type V5 = legacy::AccumulatorV5<BlockKind, Block, BranchOrigin, Reference>;
                match crate::checkpoint::decode_bounded::<legacy::AveragingV5<SteadyDetector, V5>>(
                    bytes,
                ) {
                    Ok((v, used)) if whole(used) => Averaging {
                        first_step: v.first_step,
                        end_step: v.end_step,
                        stride: v.stride,
                        time_blocks: v.time_blocks,
                        replica: v.replica,
                        average_steps: v.average_steps,
                        detector: v.detector,
                        steady: v.steady,
                        acc: Accumulator::from_v5(v.acc),
                    },
                    _ => {
                        let why = match current {
                            Err(e) => e.to_string(),
                            Ok(_) => "trailing bytes".into(),
                        };
                        return Err(EngineError::File(format!(
                            "checkpoint averaging state is corrupt: {why}"
                        )));
                    }
                }
            }
        };
        a.validate()?;
        Ok(a)
    }

    /// Refuses an averaging state that no run writes (a resealed checkpoint's `cg`
    /// attachment): its accumulator out of range (`Accumulator::validate`), a stride of 0, a
    /// window whose end is not its start plus its length or lies past `MAX_STEP`, a replica
    /// index past the ensemble, time blocks other than the header's, a detector out of range.
    pub fn validate(&self) -> Result<(), EngineError> {
        let what = "checkpoint averaging";
        self.acc.validate(what)?;
        let field = |f: &str| format!("{what} {f}");
        if self.stride == 0 || self.stride > crate::state_check::MAX_STEP {
            return Err(EngineError::input(
                &field("stride"),
                self.stride,
                "1 <= stride <= 2^53 steps",
            ));
        }
        if self.end_step > crate::state_check::MAX_STEP
            || self.end_step.checked_sub(self.first_step) != Some(self.average_steps)
            || self.average_steps < self.stride
        {
            return Err(EngineError::input(
                &field("window"),
                format!(
                    "steps {}..{} of length {}",
                    self.first_step, self.end_step, self.average_steps
                ),
                "end = start + length <= 2^53, length >= the stride",
            ));
        }
        match (self.replica, self.acc.header.kind) {
            (Some(k), BlockKind::Replica { total }) if k < total => {}
            (None, BlockKind::TimeBlock) if self.time_blocks == self.acc.header.time_blocks => {}
            (k, kind) => {
                return Err(EngineError::input(
                    &field("blocks"),
                    format!(
                        "replica {k:?} of {kind:?}, {} time blocks",
                        self.time_blocks
                    ),
                    "a replica index below the ensemble's total, or the header's time blocks",
                ))
            }
        }
        if let Some(d) = &self.detector {
            d.validate()?;
        }
        Ok(())
    }

    /// Refuses an averaging state that is not one of a run of `spec`: a grid over another
    /// period than the scene's.
    pub fn validate_for(&self, spec: &SceneSpec) -> Result<(), EngineError> {
        let period = spec.geometry.period();
        if self.acc.header.grid.period != period {
            return Err(EngineError::input(
                "checkpoint averaging grid period",
                self.acc.header.grid.period,
                &format!("the scene's period, {period} d"),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::Checkpoint;

    /// A small incline settling by the criterion, with or without a reference; optionally
    /// checkpointed with its averaging state and restored at step `restart_at`.
    fn settled(reference: Option<Reference>, restart_at: Option<u64>) -> Averaging {
        let mut spec = SceneSpec::builtin("incline").unwrap();
        spec.apply_numerics(crate::scene::NumericsPreset::Soft)
            .unwrap();
        for (k, v) in [("n", "300"), ("length", "10"), ("theta", "19.5")] {
            spec.set(k, v).unwrap();
        }
        let plan = AveragingPlan {
            settle_time: 0.5,
            average_time: 0.5,
            sample_every: 0.1,
            cg_width: 1.0,
            kernel: KernelShape::Box,
            spacing: None,
            time_blocks: 1,
            steady: Some(SteadyCriterion {
                window: 0.25,
                windows: 2,
                tolerance: 0.9,
                max_settle: 2.0,
            }),
            steady_reference: reference,
        };
        averaged(&spec, &plan, restart_at)
    }

    /// `plan` run on `spec` to its end, optionally checkpointed with its averaging state and
    /// restored at step `restart_at`.
    fn averaged(spec: &SceneSpec, plan: &AveragingPlan, restart_at: Option<u64>) -> Averaging {
        let mut w = spec.build().unwrap();
        let mut avg = Averaging::new(spec, &w, plan).unwrap();
        if let Some(at) = restart_at {
            avg.run(&mut w, at).unwrap();
            let bytes = w
                .checkpoint(spec, vec![(ATTACHMENT.into(), avg.encode())])
                .encode();
            let ck = Checkpoint::decode(&bytes).unwrap();
            w = World::restore(&ck).unwrap();
            avg = Averaging::decode(ck.attachment(ATTACHMENT).unwrap()).unwrap();
        }
        let left = avg.remaining_steps(&w);
        avg.run(&mut w, left).unwrap();
        avg
    }

    /// The kernel travels in the averaging state: a Lucy average on a finer grid restored
    /// from a checkpoint mid-average ends with the bits of one that never stopped.
    #[test]
    fn the_kernel_travels_in_the_checkpoint() {
        let mut spec = SceneSpec::builtin("box").unwrap();
        spec.n = 60;
        let plan = AveragingPlan {
            settle_time: 0.0,
            average_time: 0.2,
            sample_every: 0.02,
            cg_width: 1.0,
            kernel: KernelShape::Lucy,
            spacing: Some(0.5),
            time_blocks: 2,
            steady: None,
            steady_reference: None,
        };
        let straight = averaged(&spec, &plan, None);
        assert_eq!(straight.acc.header.kernel.shape, KernelShape::Lucy);
        assert_eq!(straight.acc.header.grid.dy, 0.5);
        let resumed = averaged(&spec, &plan, Some(straight.end_step / 2));
        assert_eq!(resumed.acc.encode(), straight.acc.encode());
    }

    /// The reference travels in the averaging state: a run restored mid-settle holds back and
    /// gives up exactly as one that never stopped, where the criterion alone passed it.
    #[test]
    fn a_reference_holds_a_resumed_run_back_exactly_as_an_unbroken_one() {
        let alone = settled(None, None);
        assert_eq!(alone.steady, Some(true));
        let far = Some(Reference {
            speed: 1e3,
            error: 0.0,
        });
        let straight = settled(far, None);
        assert_eq!(
            straight.steady,
            Some(false),
            "the flow never comes near 1000"
        );
        assert!(straight.first_step > alone.first_step);
        assert_eq!(straight.acc.header.steady_reference, far);
        let resumed = settled(far, Some(straight.first_step / 2));
        assert_eq!(resumed, straight);
        assert_eq!(resumed.acc.encode(), straight.acc.encode());
    }
}
