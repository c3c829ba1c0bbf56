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

/// A fixed-timestep integration scheme (scene files name it in kebab-case).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Velocity Verlet with predicted velocities in the dashpots (2nd order; the default).
    #[default]
    VelocityVerlet,
    /// Symplectic Euler: kick then drift, one pass (1st order).
    SymplecticEuler,
}

impl Scheme {
    /// Every scheme, velocity Verlet first.
    pub const ALL: [Scheme; 2] = [Scheme::VelocityVerlet, Scheme::SymplecticEuler];

    /// The scheme's name in scene files and on the command line (kebab-case).
    pub fn name(self) -> &'static str {
        match self {
            Scheme::VelocityVerlet => "velocity-verlet",
            Scheme::SymplecticEuler => "symplectic-euler",
        }
    }

    /// The scheme of that name (`name`), if any.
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
    /// Half-step velocity, in sqrt(g d).
    pub vel: DVec2,
    /// Half-step angular velocity, in sqrt(g/d).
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

#[cfg(test)]
mod tests {
    use super::*;

    fn body(pos: DVec2, vel: DVec2) -> Body {
        Body {
            pos,
            vel,
            omega: 0.0,
            radius: 0.5,
            inv_mass: 1.0,
            inv_inertia: 8.0,
        }
    }

    /// One whole step with a force law `f(x)` evaluated between the two passes.
    fn step(scheme: Scheme, b: &mut Body, g: DVec2, dt: f64, f: &dyn Fn(DVec2) -> DVec2) {
        let (mut l, mut h) = (
            [Load {
                force: f(b.pos),
                torque: 0.0,
            }],
            [HalfStep::default()],
        );
        let bodies = std::slice::from_mut(b);
        before_forces(
            scheme,
            bodies,
            &mut l,
            &mut h,
            &[DVec2::ZERO],
            f64::MAX,
            g,
            dt,
            false,
        );
        assert_eq!(l[0], Load::default(), "the pass zeroes the loads it read");
        l[0].force = f(bodies[0].pos);
        assert!(after_forces(
            scheme,
            bodies,
            &l,
            &h,
            (-1e9, 1e9),
            g,
            dt,
            false
        ));
    }

    /// Under a constant force velocity Verlet is exact: x = x0 + v0 t + g t²/2 and v = v0 + g t
    /// after any number of steps (to rounding); symplectic Euler is off by exactly g dt t / 2.
    #[test]
    fn free_fall_is_exact_for_velocity_verlet_and_off_by_half_a_kick_for_euler() {
        let (g, dt, n) = (DVec2::new(0.3, -1.0), 1e-3, 1000);
        let t = n as f64 * dt;
        let (x0, v0) = (DVec2::new(1.0, 2.0), DVec2::new(-0.5, 0.25));
        let exact = x0 + v0 * t + 0.5 * g * t * t;
        for scheme in Scheme::ALL {
            let mut b = body(x0, v0);
            for _ in 0..n {
                step(scheme, &mut b, g, dt, &|_| DVec2::ZERO);
            }
            let expected = match scheme {
                Scheme::VelocityVerlet => exact,
                Scheme::SymplecticEuler => exact + 0.5 * g * dt * t,
            };
            assert!(
                (b.pos - expected).length() < 1e-12,
                "{scheme:?}: {:?}",
                b.pos
            );
            assert!((b.vel - (v0 + g * t)).length() < 1e-12, "{scheme:?}");
        }
    }

    /// A harmonic oscillator (k = m = 1) over a quarter period (where the phase error shows
    /// fully in x): velocity Verlet's error falls 4 times when dt halves (second order) and its
    /// energy stays within O(dt²) of the start.
    #[test]
    fn velocity_verlet_is_second_order_on_a_harmonic_oscillator() {
        let err = |dt: f64| {
            let mut b = body(DVec2::new(1.0, 0.0), DVec2::ZERO);
            let n = (std::f64::consts::FRAC_PI_2 / dt).round() as usize;
            let mut worst_energy = 0.0f64;
            for _ in 0..n {
                step(Scheme::VelocityVerlet, &mut b, DVec2::ZERO, dt, &|x| -x);
                let e = 0.5 * (b.vel.length_squared() + b.pos.length_squared());
                worst_energy = worst_energy.max((e - 0.5).abs());
            }
            let t = n as f64 * dt;
            let exact = DVec2::new(libm::cos(t), 0.0);
            ((b.pos - exact).length(), worst_energy)
        };
        let (e1, en1) = err(0.01);
        let (e2, en2) = err(0.005);
        assert!((e1 / e2 - 4.0).abs() < 0.2, "order: {e1} / {e2}");
        assert!(
            en1 < 0.01 * 0.01 && (en1 / en2 - 4.0).abs() < 0.3,
            "{en1} {en2}"
        );
    }

    /// The far flag is an OR over bodies; the health check catches NaN, infinities and grains
    /// outside the domain; the block-parallel passes give the serial bits.
    #[test]
    fn the_passes_flag_far_and_sick_grains_and_parallel_equals_serial() {
        let n = 3 * CHUNK + 17;
        let mk = || -> Vec<Body> {
            (0..n)
                .map(|k| {
                    let x = k as f64 * 0.37;
                    body(DVec2::new(x, libm::sin(x)), DVec2::new(libm::cos(x), 0.1))
                })
                .collect()
        };
        let loads: Vec<Load> = (0..n)
            .map(|k| Load {
                force: DVec2::new(k as f64 * 1e-3, -1.0),
                torque: 0.5,
            })
            .collect();
        let refs: Vec<DVec2> = mk().iter().map(|b| b.pos).collect();
        let (g, dt) = (DVec2::new(0.0, -1.0), 1e-2);
        let mut runs = Vec::new();
        for parallel in [false, true] {
            let (mut b, mut l, mut h) = (mk(), loads.clone(), vec![HalfStep::default(); n]);
            let far = before_forces(
                Scheme::VelocityVerlet,
                &mut b,
                &mut l,
                &mut h,
                &refs,
                1.0,
                g,
                dt,
                parallel,
            );
            assert!(!far, "every grain moved about 0.01");
            let healthy = after_forces(
                Scheme::VelocityVerlet,
                &mut b,
                &loads,
                &h,
                (-10.0, 10.0),
                g,
                dt,
                parallel,
            );
            assert!(healthy);
            runs.push(b);
        }
        assert_eq!(runs[0], runs[1], "parallel passes give the serial bits");
        let (mut b, mut l, mut h) = (mk(), loads.clone(), vec![HalfStep::default(); n]);
        assert!(before_forces(
            Scheme::VelocityVerlet,
            &mut b,
            &mut l,
            &mut h,
            &refs,
            1e-6,
            g,
            dt,
            true
        ));
        for sick in [f64::NAN, f64::INFINITY, 11.0] {
            let mut b = mk();
            b[n - 5].pos.y = sick;
            let h = vec![HalfStep::default(); n];
            assert!(
                !after_forces(
                    Scheme::SymplecticEuler,
                    &mut b,
                    &loads,
                    &h,
                    (-10.0, 10.0),
                    g,
                    dt,
                    true
                ),
                "{sick}"
            );
        }
    }
}
