//! The contact force law, as pure functions of two bodies.
//!
//! Linear spring–dashpot in the normal direction, `F_n = k_n δ − c_n v_n` (δ the overlap, v_n the
//! normal relative velocity, positive when separating, `c_n` per pair from `Material`), optionally
//! cut at zero; no tangential spring: a tangential dashpot `−c_t v_t` capped at `μ_p |F_n|`, with
//! v_t the sliding velocity of the contact point (rotation included). A wall is a body of
//! infinite mass at rest. Both dashpots follow from the pair's reduced mass, which the
//! neighbour lists store as `root_mass = sqrt(m_eff)`: c_n = 2ζ sqrt(k_n) · root_mass and
//! c_t = γ_t · root_mass² (`Material::normal_damping`, `Material::tangential_damping`).

use crate::material::Material;
use crate::particles::Body;
use glam::DVec2;

/// Constants of the force law that every contact shares, read once per force pass.
#[derive(Clone, Copy, Debug)]
pub struct ContactLaw {
    pub kn: f64,
    pub friction: f64,
    /// 2 ζ sqrt(k_n): c_n per sqrt(m_eff).
    pub normal_damping_per_root_mass: f64,
    /// γ_t: c_t per m_eff.
    pub gamma_t: f64,
    pub clamp_attractive: bool,
}

impl ContactLaw {
    pub fn new(m: &Material) -> ContactLaw {
        ContactLaw {
            kn: m.kn,
            friction: m.friction,
            normal_damping_per_root_mass: m.normal_damping_per_root_mass(),
            gamma_t: m.gamma_t,
            clamp_attractive: m.clamp_attractive,
        }
    }
}

/// Result of one active contact on body i: force on i (the other body gets its negative)
/// and the tangential force component `ft` (torque on each body is `−radius · ft`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactForce {
    pub force: DVec2,
    pub ft: f64,
    pub overlap: f64,
}

/// Force between body i and body j (j's x shifted by the periodic image `shift`), or `None`
/// if they do not touch. `root_mass` is sqrt of the pair's reduced mass.
#[inline(always)]
pub fn pair_force(
    bi: &Body,
    bj: &Body,
    shift: f64,
    root_mass: f64,
    law: &ContactLaw,
) -> Option<ContactForce> {
    let dx = bi.pos.x - (bj.pos.x + shift);
    let dy = bi.pos.y - bj.pos.y;
    let rsum = bi.radius + bj.radius;
    let r2 = dx * dx + dy * dy;
    if r2 >= rsum * rsum {
        return None;
    }
    let r = r2.sqrt();
    // One division per contact: n = d * (1/r).
    let inv_r = 1.0 / r;
    let n = DVec2::new(dx * inv_r, dy * inv_r);
    let vrel = bi.vel - bj.vel;
    let rolling = bi.radius * bi.omega + bj.radius * bj.omega;
    Some(contact_response(n, rsum - r, vrel, rolling, root_mass, law))
}

/// Force on a body from a wall whose surface normal at the contact is `n` (pointing to the body)
/// and whose surface lies `dist` from the body's centre, or `None` if they do not touch.
#[inline(always)]
pub fn wall_force(
    b: &Body,
    n: DVec2,
    dist: f64,
    root_mass: f64,
    law: &ContactLaw,
) -> Option<ContactForce> {
    if dist >= b.radius {
        return None;
    }
    Some(contact_response(
        n,
        b.radius - dist,
        b.vel,
        b.radius * b.omega,
        root_mass,
        law,
    ))
}

/// The force law proper, given the unit normal `n` (from j to i), the overlap, the relative
/// velocity of i's centre w.r.t. j's, and `rolling = r_i ω_i + r_j ω_j`.
#[inline(always)]
fn contact_response(
    n: DVec2,
    overlap: f64,
    vrel: DVec2,
    rolling: f64,
    root_mass: f64,
    law: &ContactLaw,
) -> ContactForce {
    let vn = vrel.x * n.x + vrel.y * n.y;
    let cn = law.normal_damping_per_root_mass * root_mass;
    let mut fn_ = law.kn * overlap - cn * vn;
    if law.clamp_attractive && fn_ < 0.0 {
        fn_ = 0.0;
    }
    // Tangent t = n rotated by +90°; contact-point sliding velocity of i relative to j along t.
    let vt = (vrel.y * n.x - vrel.x * n.y) - rolling;
    let cap = law.friction * fn_.abs();
    // Coulomb cap written as plain compares (one minsd/maxsd each; NaN is caught as a fault).
    let ct = law.gamma_t * (root_mass * root_mass);
    let ft_dashpot = -ct * vt;
    let ft_low = if ft_dashpot < cap { ft_dashpot } else { cap };
    let ft = if ft_low > -cap { ft_low } else { -cap };
    ContactForce {
        force: DVec2::new(fn_ * n.x - ft * n.y, fn_ * n.y + ft * n.x),
        ft,
        overlap,
    }
}
