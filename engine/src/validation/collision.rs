//! Head-on binary collisions (disk–disk and disk–wall) measured in the engine, and the exact
//! restitution and contact time of the linear spring–dashpot law (t_c = π/ω, e = exp(−β t_c) with ω² = k_n/m_eff − β²).

use super::{floor, strip_world};
use crate::error::EngineError;
use crate::particles::Disk;
use crate::scene::SceneSpec;
use crate::world::World;
use glam::DVec2;

/// A head-on collision as measured in the engine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// Measured restitution: separation speed / approach speed.
    pub restitution: f64,
    /// Measured contact time (start and end interpolated between steps), in sqrt(d/g).
    pub contact_time: f64,
    /// Reduced mass of the collision.
    pub m_eff: f64,
}

/// Exact (contact time, restitution) for reduced mass `m_eff` when the contact ends at δ = 0.
pub fn exact(spec: &SceneSpec, m_eff: f64) -> (f64, f64) {
    let zeta = spec.material.damping_ratio();
    let w0 = libm::sqrt(spec.material.kn / m_eff);
    let beta = zeta * w0;
    let tc = std::f64::consts::PI / libm::sqrt(w0 * w0 - beta * beta);
    (tc, libm::exp(-beta * tc))
}

/// Runs a collision until the bodies separate; `approach` gives (normal approach speed,
/// overlap). Contact start and end are interpolated linearly between steps.
fn measure(
    mut w: World,
    m_eff: f64,
    approach: impl Fn(&World) -> (f64, f64),
) -> Result<Collision, EngineError> {
    let dt = w.dt();
    let (v_in, mut prev) = approach(&w);
    let (mut t_start, mut t_end) = (None, None);
    for _ in 0..1_000_000 {
        w.step()?;
        let (_, overlap) = approach(&w);
        let t = w.time();
        if t_start.is_none() && overlap > 0.0 {
            t_start = Some(t - dt * overlap / (overlap - prev));
        } else if t_start.is_some() && t_end.is_none() && overlap <= 0.0 {
            t_end = Some(t - dt * overlap / (overlap - prev));
        }
        prev = overlap;
        if let Some(end) = t_end {
            if t > end + 2.0 * dt {
                break;
            }
        }
    }
    let (Some(a), Some(b)) = (t_start, t_end) else {
        return Err(EngineError::Analysis(
            "the collision did not complete".into(),
        ));
    };
    let (v_out, _) = approach(&w);
    Ok(Collision {
        restitution: -v_out / v_in,
        contact_time: b - a,
        m_eff,
    })
}

/// Two equal disks of radius `r` meeting head on at relative speed `v0`, no gravity.
pub fn disk_disk(spec: &SceneSpec, v0: f64, r: f64) -> Result<Collision, EngineError> {
    let a = Disk {
        pos: DVec2::new(10.0, 0.0),
        vel: DVec2::new(0.5 * v0, 0.0),
        omega: 0.0,
        radius: r,
    };
    let b = Disk {
        pos: DVec2::new(10.0 + 2.0 * r + 0.01, 0.0),
        vel: DVec2::new(-0.5 * v0, 0.0),
        omega: 0.0,
        radius: r,
    };
    let w = strip_world(spec, &[a, b], Vec::new(), DVec2::ZERO)?;
    let m_eff = 0.5 * w.particles.mass[0];
    measure(w, m_eff, |w| {
        let (p, q) = (&w.particles.bodies[0], &w.particles.bodies[1]);
        (p.vel.x - q.vel.x, p.radius + q.radius - (q.pos.x - p.pos.x))
    })
}

/// A disk of radius 0.5 falling on the floor at speed `v0`, no gravity.
pub fn disk_wall(spec: &SceneSpec, v0: f64) -> Result<Collision, EngineError> {
    let a = Disk {
        pos: DVec2::new(10.0, 0.51),
        vel: DVec2::new(0.0, -v0),
        omega: 0.0,
        radius: 0.5,
    };
    let w = strip_world(spec, &[a], vec![floor()], DVec2::ZERO)?;
    let m_eff = w.particles.mass[0];
    measure(w, m_eff, |w| {
        let p = &w.particles.bodies[0];
        (-p.vel.y, p.radius - p.pos.y)
    })
}
