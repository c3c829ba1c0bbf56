//! The engine measured against analytic results and against itself (behind `grains study
//! accuracy|stability`): binary collisions, elastic-gas energy drift, steady-flow observables
//! against a reference, and stability limits of dt.

pub mod accuracy;
pub mod collision;
pub mod flow;
pub mod gas;
pub mod stability;

use crate::domain::{Domain, Wall};
use crate::error::EngineError;
use crate::particles::{Disk, Particles};
use crate::rng::Rng;
use crate::scene::SceneSpec;
use crate::world::{World, WorldConfig};
use glam::DVec2;

/// A world of explicit disks in a periodic strip of length 40 (y unbounded in practice), with
/// the given walls and gravity: the stage of the analytic tests.
pub fn strip_world(
    spec: &SceneSpec,
    disks: &[Disk],
    walls: Vec<Wall>,
    gravity: DVec2,
) -> Result<World, EngineError> {
    let domain = Domain {
        length: 40.0,
        y_low: -1.0e3,
        y_high: 1.0e3,
        walls,
        exit: None,
    };
    let particles = Particles::from_disks(disks, &[], spec.material.density);
    let config = WorldConfig {
        numerics: spec.numerics.clone(),
        material: spec.material.clone(),
        domain,
        gravity,
        drive: None,
    };
    World::new(config, particles, Rng::new(1, 0))
}

/// The flat floor y = 0.
pub fn floor() -> Wall {
    Wall::Line {
        point: DVec2::ZERO,
        normal: DVec2::Y,
    }
}
