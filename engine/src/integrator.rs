//! Fixed-timestep integration schemes. Each is split into the pass before the force
//! computation and the pass after it; both loops are per-particle and branch-light.
//!
//! - `VelocityVerlet` (default, 2nd order also with velocity-dependent forces): half kick with the
//!   stored loads, drift, forces at the new positions with the *predicted* end-of-step velocity
//!   `v_n + dt a_n` in the dashpots (plain `nve/sphere` uses the half-step velocity, a first-order
//!   lag of the damping that shows as a 1e-3 contact-time error at dt = t_c/50), then the final
//!   half kick from the stored half-step velocity. For velocity-independent forces this is
//!   exactly standard velocity Verlet.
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

/// Half-step velocities kept between the two passes of velocity Verlet (scratch, not state).
#[derive(Clone, Copy, Debug, Default)]
pub struct HalfStep {
    pub vel: DVec2,
    pub omega: f64,
}

/// Pass before the force computation. Returns whether some mobile grain has moved farther than
/// `sqrt(limit_sq)` from its reference position (an OR, not a max: a one-cycle loop chain).
/// Each load is zeroed once read, ready for the force pass's sums (no separate memset pass).
#[allow(clippy::too_many_arguments)]
pub fn before_forces(
    scheme: Scheme,
    bodies: &mut [Body],
    loads: &mut [Load],
    half: &mut [HalfStep],
    ref_pos: &[DVec2],
    limit_sq: f64,
    gravity: DVec2,
    dt: f64,
    parallel: bool,
) -> bool {
    let pass = |bodies: &mut [Body], loads: &mut [Load], half: &mut [HalfStep], refs: &[DVec2]| {
        let mut far = false;
        match scheme {
            Scheme::VelocityVerlet => {
                let h = 0.5 * dt;
                for (((b, l), s), r) in bodies.iter_mut().zip(loads).zip(half).zip(refs) {
                    let a = l.force * b.inv_mass + gravity;
                    let alpha = l.torque * b.inv_inertia;
                    *l = Load::default();
                    s.vel = b.vel + h * a;
                    s.omega = b.omega + h * alpha;
                    b.pos += dt * s.vel;
                    b.vel = s.vel + h * a;
                    b.omega = s.omega + h * alpha;
                    far |= (b.pos - *r).length_squared() > limit_sq;
                }
            }
            Scheme::SymplecticEuler => {
                for ((b, l), r) in bodies.iter_mut().zip(loads).zip(refs) {
                    kick(b, l, gravity, dt);
                    *l = Load::default();
                    b.pos += dt * b.vel;
                    far |= (b.pos - *r).length_squared() > limit_sq;
                }
            }
        }
        far
    };
    if parallel {
        bodies
            .par_chunks_mut(CHUNK)
            .zip(loads.par_chunks_mut(CHUNK))
            .zip(half.par_chunks_mut(CHUNK))
            .zip(ref_pos.par_chunks(CHUNK))
            .map(|(((b, l), s), r)| pass(b, l, s, r))
            .reduce(|| false, |x, y| x | y)
    } else {
        pass(bodies, loads, half, ref_pos)
    }
}

/// Pass after the force computation (the final half kick of velocity Verlet). Returns whether
/// every mobile body is finite and inside `y_low <= y <= y_high` (the fault check's fast path).
#[allow(clippy::too_many_arguments)]
pub fn after_forces(
    scheme: Scheme,
    bodies: &mut [Body],
    loads: &[Load],
    half: &[HalfStep],
    (y_low, y_high): (f64, f64),
    gravity: DVec2,
    dt: f64,
    parallel: bool,
) -> bool {
    let h = 0.5 * dt;
    // `!(a && b)` on comparisons is true for NaN too; `x * 0.0 == 0.0` fails for NaN and inf.
    let healthy = move |b: &Body| {
        b.pos.y >= y_low
            && b.pos.y <= y_high
            && (b.pos.x + b.vel.x + b.vel.y + b.omega) * 0.0 == 0.0
    };
    let pass = |bodies: &mut [Body], loads: &[Load], half: &[HalfStep]| {
        let mut bad = false;
        if scheme == Scheme::VelocityVerlet {
            for ((b, l), s) in bodies.iter_mut().zip(loads).zip(half) {
                b.vel = s.vel + h * (l.force * b.inv_mass + gravity);
                b.omega = s.omega + h * (l.torque * b.inv_inertia);
                bad |= !healthy(b);
            }
        } else {
            for b in bodies.iter() {
                bad |= !healthy(b);
            }
        }
        !bad
    };
    if parallel {
        bodies
            .par_chunks_mut(CHUNK)
            .zip(loads.par_chunks(CHUNK))
            .zip(half.par_chunks(CHUNK))
            .map(|((b, l), s)| pass(b, l, s))
            .reduce(|| true, |x, y| x & y)
    } else {
        pass(bodies, loads, half)
    }
}
