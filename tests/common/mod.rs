//! Helpers shared by the integration tests: small hand-built worlds.
#![allow(dead_code, unused_imports)]

use glam::DVec2;
use grains::domain::Wall;
use grains::particles::Disk;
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
    grains::validation::strip_world(spec, disks, walls, gravity).unwrap()
}

pub use grains::validation::floor;

/// Runs a checkpoint round trip of a world of `spec` through bytes and returns the restored
/// world.
pub fn round_trip(spec: &SceneSpec, w: &World) -> World {
    let bytes = w.checkpoint(spec, Vec::new()).encode();
    let ck = grains::Checkpoint::decode(&bytes).unwrap();
    World::restore(&ck).unwrap()
}

/// Runs `f` in a pool of `threads` worker threads.
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}
