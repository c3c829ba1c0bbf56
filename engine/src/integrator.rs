//! Fixed-timestep integration schemes. Each is split into the pass before the force
//! computation and the pass after it; both loops are per-particle and branch-light.
//!
//! - `VelocityVerlet` (default, 2nd order): half kick with the stored loads, drift, forces at the
//!   new positions with half-step velocities in the dashpots (as LAMMPS `nve/sphere`), half kick.
//! - `SymplecticEuler` (1st order, one pass): kick a full step with the stored loads, then drift.

use crate::particles::{Body, Load};
use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    #[default]
    VelocityVerlet,
    SymplecticEuler,
}

impl Scheme {
    pub const ALL: [Scheme; 2] = [Scheme::VelocityVerlet, Scheme::SymplecticEuler];

    pub fn name(self) -> &'static str {
        match self {
            Scheme::VelocityVerlet => "velocity-verlet",
            Scheme::SymplecticEuler => "symplectic-euler",
        }
    }

    pub fn parse(s: &str) -> Option<Scheme> {
        Scheme::ALL.into_iter().find(|k| k.name() == s)
    }
}

const CHUNK: usize = 4096;

#[inline(always)]
fn kick(b: &mut Body, l: &Load, gravity: DVec2, h: f64) {
    b.vel += h * (l.force * b.inv_mass + gravity);
    b.omega += h * (l.torque * b.inv_inertia);
}

/// Pass before the force computation. Returns the largest squared displacement from `ref_pos`.
pub fn before_forces(
    scheme: Scheme,
    bodies: &mut [Body],
    loads: &[Load],
    ref_pos: &[DVec2],
    gravity: DVec2,
    dt: f64,
    parallel: bool,
) -> f64 {
    let h = match scheme {
        Scheme::VelocityVerlet => 0.5 * dt,
        Scheme::SymplecticEuler => dt,
    };
    let pass = |bodies: &mut [Body], loads: &[Load], refs: &[DVec2]| {
        let mut m = 0.0f64;
        for ((b, l), r) in bodies.iter_mut().zip(loads).zip(refs) {
            kick(b, l, gravity, h);
            b.pos += dt * b.vel;
            m = m.max((b.pos - *r).length_squared());
        }
        m
    };
    if parallel {
        bodies
            .par_chunks_mut(CHUNK)
            .zip(loads.par_chunks(CHUNK))
            .zip(ref_pos.par_chunks(CHUNK))
            .map(|((b, l), r)| pass(b, l, r))
            .reduce(|| 0.0, f64::max)
    } else {
        pass(bodies, loads, ref_pos)
    }
}

/// Pass after the force computation.
pub fn after_forces(
    scheme: Scheme,
    bodies: &mut [Body],
    loads: &[Load],
    gravity: DVec2,
    dt: f64,
    parallel: bool,
) {
    if scheme != Scheme::VelocityVerlet {
        return;
    }
    let h = 0.5 * dt;
    let pass = |bodies: &mut [Body], loads: &[Load]| {
        for (b, l) in bodies.iter_mut().zip(loads) {
            kick(b, l, gravity, h);
        }
    };
    if parallel {
        bodies
            .par_chunks_mut(CHUNK)
            .zip(loads.par_chunks(CHUNK))
            .for_each(|(b, l)| pass(b, l));
    } else {
        pass(bodies, loads);
    }
}
