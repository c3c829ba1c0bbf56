//! The pure half of a run loop: observers that see the world after every step, may end the
//! run, and carry in every checkpoint what the next step needs of them (as HOOMD-blue's
//! writers and analyzers hang off one loop). A front end adds files, signals and progress
//! around `step_observed`; the stepping and the order in which observers see a step are
//! here, once.
//!
//! ```
//! use grains::cg::averaging::{Averaging, AveragingPlan};
//! use grains::observe::{step_observed, Flow, Observer};
//! use grains::{EngineError, SceneSpec, World};
//!
//! /// Ends the run once the grains' mean x velocity passes a threshold.
//! struct FastEnough(f64);
//! impl Observer for FastEnough {
//!     fn after_step(&mut self, w: &World) -> Result<Flow, EngineError> {
//!         let mobile = &w.particles().bodies[..w.particles().n_mobile];
//!         let vx = mobile.iter().map(|b| b.vel.x).sum::<f64>() / mobile.len() as f64;
//!         Ok(if vx > self.0 { Flow::Stop } else { Flow::Continue })
//!     }
//! }
//!
//! let mut spec = SceneSpec::builtin("box").unwrap();
//! spec.n = 100;
//! let mut world = spec.build().unwrap();
//! let plan = AveragingPlan {
//!     settle_time: 0.0,
//!     average_time: 0.05,
//!     sample_every: 0.01,
//!     cg_width: 1.0,
//!     kernel: grains::cg::kernel::KernelShape::Box,
//!     spacing: None,
//!     time_blocks: 1,
//!     steady: None,
//!     steady_reference: None,
//! };
//! let mut averaging = Averaging::new(&spec, &world, &plan).unwrap();
//! let mut stop = FastEnough(1.0e9);
//! let steps = (0.06 / world.dt()) as u64; // past the averaging window
//! let done = step_observed(&mut world, steps, &mut [&mut averaging, &mut stop]).unwrap();
//! assert_eq!((done.steps, done.stopped), (steps, false));
//! // Samples every 0.01 in the window [0, 0.05): after the steps at 0.01, 0.02, 0.03, 0.04.
//! assert_eq!(averaging.acc.blocks[0].samples, 4);
//! ```

use crate::cg::averaging::{Averaging, ATTACHMENT};
use crate::error::EngineError;
use crate::world::World;

/// Whether the run goes on after an observer has seen a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Step on.
    Continue,
    /// End the run after this step (every observer has seen it).
    Stop,
}

/// What watches a run. `E` is the error an observer may raise (a front end that writes files
/// from its observers uses its own error type; the engine's own observers raise none).
pub trait Observer<E = EngineError> {
    /// Sees the world before the first step: `Stop` ends the run there (nothing is stepped).
    fn at_start(&mut self, _world: &World) -> Result<Flow, E> {
        Ok(Flow::Continue)
    }
    /// Sees the world after a step.
    fn after_step(&mut self, world: &World) -> Result<Flow, E>;
    /// What the next step needs of this observer, for every checkpoint (name, bytes).
    fn attachment(&self) -> Option<(String, Vec<u8>)> {
        None
    }
}

/// The averaging schedule as an observer: it samples after every step and rides in every
/// checkpoint as the `averaging` attachment; it never ends a run.
impl<E> Observer<E> for Averaging {
    fn after_step(&mut self, world: &World) -> Result<Flow, E> {
        self.observe(world);
        Ok(Flow::Continue)
    }
    fn attachment(&self) -> Option<(String, Vec<u8>)> {
        Some((ATTACHMENT.to_string(), self.encode()))
    }
}

/// How a stretch of steps ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stepped {
    /// Steps taken (each seen by every observer).
    pub steps: u64,
    /// An observer asked to stop after the last of them.
    pub stopped: bool,
}

/// Why a stretch of steps ended early with an error.
#[derive(Debug)]
pub enum StepError<E> {
    /// The world refused a step (a fault: overlap, non-finite state); the world is as the
    /// failed step left it, so a front end keeps its own last good state.
    Fault(EngineError),
    /// An observer's error.
    Observer(E),
}

impl From<StepError<EngineError>> for EngineError {
    fn from(e: StepError<EngineError>) -> EngineError {
        match e {
            StepError::Fault(e) | StepError::Observer(e) => e,
        }
    }
}

/// Lets every observer see the world before a run; `Stop` from any of them (after all have
/// seen it) means the run takes no step.
pub fn start_observed<E>(world: &World, observers: &mut [&mut dyn Observer<E>]) -> Result<Flow, E> {
    let mut flow = Flow::Continue;
    for o in observers.iter_mut() {
        if o.at_start(world)? == Flow::Stop {
            flow = Flow::Stop;
        }
    }
    Ok(flow)
}

/// Steps `world` up to `steps` times; after each step every observer sees it, in order, and
/// the stretch ends after a step on which any of them asked to stop.
pub fn step_observed<E>(
    world: &mut World,
    steps: u64,
    observers: &mut [&mut dyn Observer<E>],
) -> Result<Stepped, StepError<E>> {
    for k in 0..steps {
        world.step().map_err(StepError::Fault)?;
        let mut stop = false;
        for o in observers.iter_mut() {
            stop |= o.after_step(world).map_err(StepError::Observer)? == Flow::Stop;
        }
        if stop {
            return Ok(Stepped {
                steps: k + 1,
                stopped: true,
            });
        }
    }
    Ok(Stepped {
        steps,
        stopped: false,
    })
}

/// Every observer's attachment: what a checkpoint must carry besides the world.
pub fn attachments<E>(observers: &[&mut dyn Observer<E>]) -> Vec<(String, Vec<u8>)> {
    observers.iter().filter_map(|o| o.attachment()).collect()
}
