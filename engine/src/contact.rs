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
    /// Normal spring stiffness k_n, in m g / d.
    pub kn: f64,
    /// Coulomb friction coefficient μ_p.
    pub friction: f64,
    /// Coulomb friction coefficient of grain–wall contacts μ_w (μ_p unless the material sets it).
    pub wall_friction: f64,
    /// 2 ζ sqrt(k_n): c_n per sqrt(m_eff).
    pub normal_damping_per_root_mass: f64,
    /// γ_t: c_t per m_eff.
    pub gamma_t: f64,
    /// Cut the normal force at zero (no attraction at the end of a contact).
    pub clamp_attractive: bool,
}

impl ContactLaw {
    /// The constants of `m`'s force law.
    pub fn new(m: &Material) -> ContactLaw {
        ContactLaw {
            kn: m.kn,
            friction: m.friction,
            wall_friction: m.wall_friction.unwrap_or(m.friction),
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
    /// Force on body i, in m g.
    pub force: DVec2,
    /// Component of the force on i along t (the normal n rotated by +90°), in m g (torque on each body is `−radius · ft`).
    pub ft: f64,
    /// Overlap δ, in d (positive while touching).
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
    Some(contact_response(
        n,
        rsum - r,
        vrel,
        rolling,
        root_mass,
        law,
        law.friction,
    ))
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
    // The wall's own friction: μ_p unless the material sets μ_w.
    Some(contact_response(
        n,
        b.radius - dist,
        b.vel,
        b.radius * b.omega,
        root_mass,
        law,
        law.wall_friction,
    ))
}

/// The force law proper, given the unit normal `n` (from j to i), the overlap, the relative
/// velocity of i's centre w.r.t. j's, `rolling = r_i ω_i + r_j ω_j`, and the Coulomb
/// coefficient of this contact (μ_p between grains, μ_w against a wall).
#[inline(always)]
fn contact_response(
    n: DVec2,
    overlap: f64,
    vrel: DVec2,
    rolling: f64,
    root_mass: f64,
    law: &ContactLaw,
    friction: f64,
) -> ContactForce {
    let vn = vrel.x * n.x + vrel.y * n.y;
    let cn = law.normal_damping_per_root_mass * root_mass;
    let mut fn_ = law.kn * overlap - cn * vn;
    if law.clamp_attractive && fn_ < 0.0 {
        fn_ = 0.0;
    }
    // Tangent t = n rotated by +90°; contact-point sliding velocity of i relative to j along t.
    let vt = (vrel.y * n.x - vrel.x * n.y) - rolling;
    let cap = friction * fn_.abs();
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Two equal disks (d = 1, m = 1, m_eff = 1/2), overlapping by 0.01 d along x, k_n = 1e6.
    fn pair(vel_i: DVec2, omega: f64) -> (Body, Body) {
        let body = |x: f64, vel: DVec2| Body {
            pos: DVec2::new(x, 0.0),
            vel,
            omega,
            radius: 0.5,
            inv_mass: 1.0,
            inv_inertia: 8.0,
        };
        (body(0.0, vel_i), body(0.99, DVec2::ZERO))
    }

    fn law(clamp: bool) -> ContactLaw {
        ContactLaw::new(&Material {
            clamp_attractive: clamp,
            ..Material::default()
        })
    }

    /// The force on i against closed-form values, one row per regime: spring alone, spring and
    /// normal dashpot, tangential dashpot below the Coulomb cap, at the cap, rolling, and the
    /// attractive end of a contact with and without the clamp. (c_n = 47.402245314959864 and
    /// c_t = 50 for this pair: the material's table test.)
    #[test]
    // The reference values carry the digits of their 30-digit computation.
    #[allow(clippy::excessive_precision)]
    fn contact_forces_match_the_closed_form_table() {
        let root = 0.5f64.sqrt();
        let cn = 47.402245314959864;
        // (velocity of i, ω of both, clamp, expected force on i (x, y), expected ft)
        let table: [(DVec2, f64, bool, DVec2, f64); 7] = [
            (DVec2::ZERO, 0.0, false, DVec2::new(-1e4, 0.0), 0.0),
            (
                DVec2::new(0.1, 0.0),
                0.0,
                false,
                DVec2::new(-(1e4 + 0.1 * cn), 0.0),
                0.0,
            ),
            (
                DVec2::new(0.0, 0.01),
                0.0,
                false,
                DVec2::new(-1e4, -0.5),
                0.5,
            ),
            (
                DVec2::new(0.0, 100.0),
                0.0,
                false,
                DVec2::new(-1e4, -4000.0),
                4000.0,
            ),
            (DVec2::ZERO, 1.0, false, DVec2::new(-1e4, -50.0), 50.0),
            (
                DVec2::new(-300.0, 0.0),
                0.0,
                false,
                DVec2::new(-(1e4 - 300.0 * cn), 0.0),
                0.0,
            ),
            (DVec2::new(-300.0, 0.0), 0.0, true, DVec2::ZERO, 0.0),
        ];
        for (k, (vel, omega, clamp, force, ft)) in table.into_iter().enumerate() {
            let (bi, bj) = pair(vel, omega);
            let c = pair_force(&bi, &bj, 0.0, root, &law(clamp)).expect("they touch");
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
            assert!(
                close(c.force.x, force.x) && close(c.force.y, force.y) && close(c.ft, ft),
                "row {k}: {:?} {} vs {force:?} {ft}",
                c.force,
                c.ft
            );
            assert!((c.overlap - 0.01).abs() < 1e-12);
        }
        // Apart by a hair: no contact.
        let (bi, mut bj) = pair(DVec2::ZERO, 0.0);
        bj.pos.x = 1.0;
        assert!(pair_force(&bi, &bj, 0.0, root, &law(false)).is_none());
    }

    /// A wall is a pair with an immovable partner: the same overlap and velocity give the
    /// same force as a pair whose reduced mass is the grain's mass.
    #[test]
    fn a_wall_acts_as_a_pair_with_the_grains_own_mass() {
        let (bi, _) = pair(DVec2::new(0.3, -0.2), 0.4);
        let n = DVec2::new(-1.0, 0.0);
        let w = wall_force(&bi, n, 0.49, 1.0, &law(false)).expect("touches");
        let mut other = bi;
        other.pos.x = 0.99;
        other.vel = DVec2::ZERO;
        other.omega = 0.0;
        let p = pair_force(&bi, &other, 0.0, 1.0, &law(false)).expect("touches");
        assert!((w.force - p.force).length() < 1e-9 * p.force.length());
        assert!((w.ft - p.ft).abs() < 1e-9 * (1.0 + p.ft.abs()));
    }
}
