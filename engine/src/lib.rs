//! grains: a bitwise-deterministic, fixed-timestep 2D soft-particle DEM engine.
//!
//! The engine is a pure function (scene spec, seed, steps) → state bits. Nothing else — thread
//! count, build profile, CPU features, checkpoint/restart — may change a bit of the state.
//! See `material` and `contact` for the force law, `forces` for the summation order, and
//! `neighbors` for the pair order that defines it.
//!
//! A run restarts bit for bit from a checkpoint: a world restored from the checkpoint's bytes
//! steps on to the same state, digest for digest, as the world that never stopped.
//!
//! ```
//! use grains::{Checkpoint, SceneSpec, World};
//!
//! let mut spec = SceneSpec::builtin("box").unwrap();
//! spec.n = 60;
//! let mut world = spec.build().unwrap();
//! world.run(200).unwrap();
//!
//! let bytes = world.checkpoint(&spec, Vec::new()).encode();
//! let mut restored = World::restore(&Checkpoint::decode(&bytes).unwrap()).unwrap();
//! assert_eq!(restored.digest(), world.digest());
//!
//! world.run(300).unwrap();
//! restored.run(300).unwrap();
//! assert_eq!(restored.step_number(), world.step_number());
//! assert_eq!(restored.digest(), world.digest());
//! ```

#![warn(missing_docs)]

pub mod branch;
pub mod cg;
pub mod checkpoint;
pub mod contact;
pub mod digest;
pub mod domain;
pub mod ensemble;
pub mod error;
pub mod exit;
pub mod forces;
pub mod integrator;
pub mod material;
pub mod neighbors;
pub mod numerics;
pub mod observe;
pub mod particles;
pub mod rng;
pub mod scene;
pub mod state_check;
pub mod stats;
pub mod validation;
pub mod wall_drive;
pub mod world;

pub use checkpoint::Checkpoint;
pub use error::EngineError;
pub use scene::{SceneKind, SceneSpec};
pub use world::{World, WorldState};

impl World {
    /// Digest of the current state (64 hex characters).
    pub fn digest(&self) -> String {
        digest::state_digest(&self.state())
    }

    /// A checkpoint of the current state of a world of `spec`, with the given attachments.
    pub fn checkpoint(&self, spec: &SceneSpec, attachments: Vec<(String, Vec<u8>)>) -> Checkpoint {
        // A world of another spec would be refused on restore (`state_check`); say so here.
        debug_assert_eq!(
            spec.n as usize, self.particles.n_mobile,
            "a world of another spec"
        );
        Checkpoint::new(spec, self.state(), attachments)
    }

    /// The world a checkpoint describes, ready to continue bit for bit.
    pub fn restore(ck: &Checkpoint) -> Result<World, EngineError> {
        let spec = ck.spec.clone();
        spec.validate()?;
        state_check::validate_state(&spec, &ck.body.state, "checkpoint")?;
        World::from_state(spec.world_config(), ck.body.state.clone())
    }
}
