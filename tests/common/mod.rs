//! Helpers shared by the integration tests: small hand-built worlds.
#![allow(dead_code)]

use glam::DVec2;
use grains::domain::{Domain, Wall};
use grains::particles::{Disk, Particles};
use grains::rng::Rng;
use grains::{SceneSpec, World};

/// A box-scene spec with the given material overrides (as `--set` pairs).
pub fn spec_with(sets: &[(&str, &str)]) -> SceneSpec {
    let mut spec = SceneSpec::builtin("box").unwrap();
    for (k, v) in sets {
        spec.set(k, v).unwrap();
    }
    spec
}

/// A world of explicit disks in a periodic strip of length 40 with the given walls and gravity.
pub fn world(spec: &SceneSpec, disks: &[Disk], walls: Vec<Wall>, gravity: DVec2) -> World {
    let domain = Domain {
        length: 40.0,
        y_low: -1.0e3,
        y_high: 1.0e3,
        walls,
        exit: None,
    };
    let particles = Particles::from_disks(disks, &[], spec.material.density);
    World::new(spec.clone(), domain, gravity, particles, Rng::new(1, 0)).unwrap()
}

pub fn floor() -> Wall {
    Wall::Line {
        point: DVec2::ZERO,
        normal: DVec2::Y,
    }
}

/// Runs a checkpoint round trip through bytes and returns the restored world.
pub fn round_trip(w: &World) -> World {
    let bytes = w.checkpoint(Vec::new()).encode();
    let ck = grains::Checkpoint::decode(&bytes).unwrap();
    World::restore(&ck).unwrap()
}
