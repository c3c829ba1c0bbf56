//! Where a discharged grain goes back in: at rest, at height `insert_y` or above, at an x drawn
//! from the world's rng, at the first spot that overlaps no other disk and no wall. Tries 32 x
//! positions per height, then moves up by one diameter; deterministic given the state.

use crate::world::World;
use glam::DVec2;

const TRIES_PER_LEVEL: u32 = 32;

pub fn free_spot(world: &mut World, i: usize, insert_y: f64) -> DVec2 {
    let length = world.domain.length;
    let r = world.particles.bodies[i].radius;
    let mut level = 0u32;
    loop {
        let y = insert_y + level as f64 * 2.0 * r;
        for _ in 0..TRIES_PER_LEVEL {
            let x = world.rng.range(0.0, length);
            let p = DVec2::new(x, y);
            if is_free(world, i, p, r) {
                return p;
            }
        }
        level += 1;
    }
}

fn is_free(world: &World, i: usize, p: DVec2, r: f64) -> bool {
    let length = world.domain.length;
    let disks_clear = world.particles.bodies.iter().enumerate().all(|(k, b)| {
        let dy = p.y - b.pos.y;
        let reach = r + b.radius;
        // Far in y is clear whatever dx is (dx² + dy² >= dy² holds after rounding too): the
        // periodic dx, with its division, only for the few grains level with the spot.
        if k == i || dy * dy >= reach * reach {
            return true;
        }
        let mut dx = p.x - b.pos.x;
        dx -= length * libm::round(dx / length);
        dx * dx + dy * dy >= reach * reach
    });
    let walls_clear = world.domain.walls.iter().all(|w| {
        [-length, 0.0, length]
            .iter()
            .all(|s| w.normal_and_distance(p + DVec2::new(*s, 0.0)).1 >= r)
    });
    disks_clear && walls_clear
}
