//! A rigid wall of fixed disks that moves (the plane-shear scene's top wall): driven at a set
//! speed `V` in x and held at a set normal pressure `P` in y by a dynamic vertical degree of
//! freedom of mass `M`,
//!
//!   M dv_w/dt = Σ_k F_y,k − P L,
//!
//! where F_y,k is the force of the grains on wall disk k, summed in index order (the loads the
//! force pass leaves on the fixed disks: the same bits on the serial and the parallel path),
//! integrated with the grains' scheme and timestep. The wall's disks are the last fixed disks,
//! `first..len`: they keep `inv_mass = 0` (the grains' integrator never touches them) and move
//! rigidly, each at its reference position plus the wall's displacement since the last
//! neighbour-list rebuild (`WallState::moved`), with velocity (V, v_w), so contacts see the right
//! relative velocity. A rebuild wraps their x into the period and makes their positions the
//! references; the list is rebuilt as soon as the wall has moved half the skin, like a grain.
//!
//! What the next step reads is in `WallState` (part of `WorldState`, checkpointed and hashed)
//! and `WallDrive` (a function of the scene spec, in `WorldConfig`).

use crate::integrator::Scheme;
use crate::particles::{Body, Load};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// What drives the moving wall: a pure function of the scene spec.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallDrive {
    /// Index of the wall's first disk; its disks run to the end of the particle arrays.
    pub first: usize,
    /// The wall's speed V in x, in √(g d).
    pub speed: f64,
    /// The normal load on the wall, P · L (force, in m g).
    pub load: f64,
    /// The wall's mass M, in m (the mass of a grain of diameter d).
    pub mass: f64,
}

/// The moving wall's dynamic state (in `WorldState`; None for every scene without one).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WallState {
    /// Height of the wall above where it was laid (its disks' common y displacement), in d.
    pub y: f64,
    /// Vertical velocity v_w, in √(g d).
    pub vy: f64,
    /// Distance travelled in x, wrapped into the period [0, L), in d (bookkeeping: the disks
    /// follow `moved`).
    pub x: f64,
    /// Displacement since the last neighbour-list rebuild (what the disks' positions are their
    /// references plus).
    pub moved: DVec2,
}

/// The y force of the grains on the wall: the loads of its disks, summed in index order.
pub fn wall_force(loads: &[Load], first: usize) -> f64 {
    let mut f = 0.0;
    for l in &loads[first..] {
        f += l.force.y;
    }
    f
}

/// The step's pass before the forces: kicks and drifts the wall with the stored loads (the
/// grains' scheme), moves its disks and returns the half-step velocity (velocity Verlet's final
/// kick starts from it) and whether the wall has moved farther than `sqrt(limit_sq)` since the
/// last rebuild. The disks carry the predicted end-of-step velocity into the contacts, as the
/// grains do (`integrator.rs`).
#[allow(clippy::too_many_arguments)]
pub fn before_forces(
    scheme: Scheme,
    drive: &WallDrive,
    state: &mut WallState,
    bodies: &mut [Body],
    loads: &[Load],
    ref_pos: &[DVec2],
    limit_sq: f64,
    length: f64,
    dt: f64,
) -> (f64, bool) {
    let a = (wall_force(loads, drive.first) - drive.load) / drive.mass;
    let half = match scheme {
        Scheme::VelocityVerlet => {
            let h = 0.5 * dt;
            let s = state.vy + h * a;
            state.y += dt * s;
            state.moved.y += dt * s;
            state.vy = s + h * a;
            s
        }
        Scheme::SymplecticEuler => {
            state.vy += dt * a;
            state.y += dt * state.vy;
            state.moved.y += dt * state.vy;
            state.vy
        }
    };
    let dx = dt * drive.speed;
    state.moved.x += dx;
    let x = state.x + dx;
    state.x = x - libm::floor(x / length) * length;
    if state.x >= length {
        state.x = 0.0;
    }
    place_disks(drive, state, bodies, ref_pos);
    (half, state.moved.length_squared() > limit_sq)
}

/// The step's pass after the forces: velocity Verlet's final kick from the half-step velocity
/// `half` with the new loads (symplectic Euler has none), and the disks' velocities.
pub fn after_forces(
    scheme: Scheme,
    drive: &WallDrive,
    state: &mut WallState,
    bodies: &mut [Body],
    loads: &[Load],
    half: f64,
    dt: f64,
) {
    if scheme == Scheme::VelocityVerlet {
        let a = (wall_force(loads, drive.first) - drive.load) / drive.mass;
        state.vy = half + 0.5 * dt * a;
    }
    for b in &mut bodies[drive.first..] {
        b.vel = DVec2::new(drive.speed, state.vy);
    }
}

/// Puts the wall's disks at their references plus the wall's displacement since the last
/// rebuild, moving at (V, v_w).
pub fn place_disks(drive: &WallDrive, state: &WallState, bodies: &mut [Body], ref_pos: &[DVec2]) {
    let vel = DVec2::new(drive.speed, state.vy);
    for (b, r) in bodies[drive.first..]
        .iter_mut()
        .zip(&ref_pos[drive.first..])
    {
        b.pos = *r + state.moved;
        b.vel = vel;
    }
}
