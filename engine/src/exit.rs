//! The exit stage of a step (the silo's): where a discharged grain goes back in: at rest, at height `insert_y` or above, at an x drawn
//! from the world's rng, at the first spot that overlaps no other disk and no wall. Tries 32 x
//! positions per height, then moves up by one diameter; deterministic given the state.

use crate::domain::Domain;
use crate::integrator::HalfStep;
use crate::particles::{Load, Particles};
use crate::rng::Rng;
use glam::DVec2;

const TRIES_PER_LEVEL: u32 = 32;

/// The exit stage of a step, between the first half of the integration and the neighbour
/// list: grains below the domain's exit are put back at the top, at rest (their loads and
/// half-step records cleared), at a free spot drawn from the rng, in index order. Appends the
/// indices of those that went back in to `moved` (their neighbour-list entries must follow:
/// `NeighborList::reinsert`) and returns how many.
pub fn reinsert_exited(
    particles: &mut Particles,
    half_step: &mut [HalfStep],
    domain: &Domain,
    rng: &mut Rng,
    moved: &mut Vec<usize>,
) -> u64 {
    let Some((below_y, insert_y)) = domain.exit.as_ref().map(|e| (e.below_y, e.insert_y)) else {
        return 0;
    };
    let mut count = 0;
    for (i, half) in half_step.iter_mut().enumerate().take(particles.n_mobile) {
        if particles.bodies[i].pos.y < below_y {
            let spot = free_spot(particles, domain, rng, i, insert_y);
            let b = &mut particles.bodies[i];
            b.pos = spot;
            b.vel = DVec2::ZERO;
            b.omega = 0.0;
            particles.loads[i] = Load::default();
            *half = HalfStep::default();
            moved.push(i);
            count += 1;
        }
    }
    count
}

/// Where grain `i` goes back in: the first spot drawn from `rng` at height `insert_y` or above
/// that overlaps no other disk and no wall (see the module docs); deterministic given the state.
pub fn free_spot(
    particles: &Particles,
    domain: &Domain,
    rng: &mut Rng,
    i: usize,
    insert_y: f64,
) -> DVec2 {
    let length = domain.length;
    let r = particles.bodies[i].radius;
    let mut level = 0u32;
    loop {
        let y = insert_y + level as f64 * 2.0 * r;
        for _ in 0..TRIES_PER_LEVEL {
            let x = rng.range(0.0, length);
            let p = DVec2::new(x, y);
            if is_free(particles, domain, i, p, r) {
                return p;
            }
        }
        level += 1;
    }
}

fn is_free(particles: &Particles, domain: &Domain, i: usize, p: DVec2, r: f64) -> bool {
    let length = domain.length;
    let disks_clear = particles.bodies.iter().enumerate().all(|(k, b)| {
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
    let walls_clear = domain.walls.iter().all(|w| {
        [-length, 0.0, length]
            .iter()
            .all(|s| w.normal_and_distance(p + DVec2::new(*s, 0.0)).1 >= r)
    });
    disks_clear && walls_clear
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Wall;
    use crate::particles::Disk;

    fn strip(walls: Vec<Wall>) -> Domain {
        Domain {
            length: 10.0,
            y_low: -10.0,
            y_high: 100.0,
            walls,
            exit: None,
        }
    }

    /// The grain to reinsert (index 0, far below) and a row of grains at `row_y`, `spacing` d
    /// apart across the whole period.
    fn with_row(row_y: f64, spacing: f64) -> Particles {
        let mut disks = vec![Disk::at_rest(DVec2::new(5.0, -5.0), 0.5)];
        let count = (10.0 / spacing) as usize;
        disks.extend((0..count).map(|k| Disk::at_rest(DVec2::new(k as f64 * spacing, row_y), 0.5)));
        Particles::from_disks(&disks, &[], 1.0)
    }

    fn clear_of_all(p: &Particles, domain: &Domain, spot: DVec2) -> bool {
        is_free(p, domain, 0, spot, p.bodies[0].radius)
    }

    #[test]
    fn a_reinserted_grain_lands_clear_of_every_grain_and_wall_at_the_insertion_height() {
        // A side wall (the silo's are segments) from the floor up through the insertion level.
        let domain = strip(vec![Wall::Segment {
            a: DVec2::new(3.0, 0.0),
            b: DVec2::new(3.0, 50.0),
        }]);
        let p = with_row(20.0, 2.5);
        let spot = free_spot(&p, &domain, &mut Rng::new(7, 3), 0, 20.0);
        assert_eq!(spot.y, 20.0, "the row has gaps at the insertion height");
        assert!(clear_of_all(&p, &domain, spot));
        assert!((spot.x - 3.0).abs() >= 0.5, "clear of the wall");
        // The spot is a function of the state and the rng: the same draws give the same spot.
        assert_eq!(spot, free_spot(&p, &domain, &mut Rng::new(7, 3), 0, 20.0));
    }

    #[test]
    fn a_full_level_sends_the_grain_one_diameter_up() {
        let domain = strip(Vec::new());
        let p = with_row(20.0, 0.5);
        let spot = free_spot(&p, &domain, &mut Rng::new(1, 3), 0, 20.0);
        assert_eq!(
            spot.y, 21.0,
            "closed row at 20: the next level is 2 r higher"
        );
        assert!(clear_of_all(&p, &domain, spot));
    }
}
