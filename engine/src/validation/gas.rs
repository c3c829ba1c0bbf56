//! An elastic (e = 1), frictionless gas between two flat walls, periodic in x, no gravity:
//! the energy-conservation benchmark.

use super::{floor, strip_world};
use crate::domain::Wall;
use crate::error::EngineError;
use crate::particles::Disk;
use crate::rng::Rng;
use crate::scene::SceneSpec;
use crate::scene::Setting;
use crate::world::World;
use glam::DVec2;

/// 250 disks (diameters 0.9–1.1) with random velocities between walls at y = 0 and y = 17.
/// `spec` supplies the numerics; restitution and friction are set to 1 and 0 here.
pub fn elastic_gas(spec: &SceneSpec) -> Result<World, EngineError> {
    let mut spec = spec.clone();
    spec.apply(Setting::Restitution(1.0))?;
    spec.apply(Setting::Friction(0.0))?;
    let mut rng = Rng::new(5, 0);
    let mut disks = Vec::new();
    for row in 0..10 {
        for col in 0..25 {
            disks.push(Disk {
                pos: DVec2::new(0.8 + col as f64 * 1.6, 1.0 + row as f64 * 1.6),
                vel: DVec2::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)),
                omega: rng.range(-1.0, 1.0),
                radius: 0.5 * rng.range(0.9, 1.1),
            });
        }
    }
    let ceiling = Wall::Line {
        point: DVec2::new(0.0, 17.0),
        normal: DVec2::NEG_Y,
    };
    strip_world(&spec, &disks, vec![floor(), ceiling], DVec2::ZERO)
}

/// Kinetic + spring energy of a world.
pub fn energy(w: &World) -> f64 {
    w.particles.kinetic_energy() + w.elastic_energy()
}

/// Largest relative energy error seen (every 50 steps) over `duration` time units.
pub fn worst_energy_error(w: &mut World, duration: f64) -> Result<f64, EngineError> {
    let e0 = energy(w);
    let steps = libm::round(duration / w.dt()) as u64;
    let mut worst = 0.0f64;
    for k in 0..steps {
        w.step()?;
        if k % 50 == 0 {
            worst = worst.max((energy(w) - e0).abs() / e0);
        }
    }
    Ok(worst)
}
