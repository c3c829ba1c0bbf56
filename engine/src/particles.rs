//! Particle storage. The hot per-particle data the pair loop and the integrator touch every step
//! are packed into one 64-byte `Body` (one cache line: a neighbour load is a single line fill);
//! forces live in their own array; cold data (ids, masses) are separate arrays.
//! Mobile grains occupy indices `0..n_mobile`, fixed disks (bumpy base) `n_mobile..len`.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Smallest and largest radius a grain may have, in d.
pub const MIN_RADIUS: f64 = 0.05;
/// Largest radius a grain may have, in d.
pub const MAX_RADIUS: f64 = 10.0;
/// Largest speed a disk may have, in sqrt(g d): far above any flow (a steady layer's surface
/// moves at ~50, a free fall of 1e6 d reaches ~1400); faster is a broken file, not physics.
pub const MAX_SPEED: f64 = 1.0e4;
/// Largest angular velocity a disk may have, in sqrt(g/d) (MAX_SPEED on the smallest radius).
pub const MAX_OMEGA: f64 = MAX_SPEED / MIN_RADIUS;
/// Largest coordinate a disk may have, in d.
pub const MAX_COORDINATE: f64 = 1.0e9;

/// What is wrong with one disk's geometry and motion, if anything.
pub fn disk_problem(pos: DVec2, vel: DVec2, omega: f64, radius: f64) -> Option<String> {
    if !(radius.is_finite() && (MIN_RADIUS..=MAX_RADIUS).contains(&radius)) {
        return Some(format!(
            "radius {radius} outside the allowed {MIN_RADIUS} <= r <= {MAX_RADIUS} d"
        ));
    }
    if !(pos.is_finite() && vel.is_finite() && omega.is_finite()) {
        return Some("position, velocity and omega must be finite numbers".into());
    }
    if vel.length() > MAX_SPEED {
        return Some(format!(
            "speed {} outside the allowed |v| <= {MAX_SPEED:e} sqrt(g d)",
            vel.length()
        ));
    }
    if omega.abs() > MAX_OMEGA {
        return Some(format!(
            "omega {omega} outside the allowed |omega| <= {MAX_OMEGA:e} sqrt(g/d)"
        ));
    }
    if !(pos.x.abs() <= MAX_COORDINATE && pos.y.abs() <= MAX_COORDINATE) {
        return Some(format!(
            "position ({}, {}) outside the allowed |x|, |y| <= {MAX_COORDINATE:e} d",
            pos.x, pos.y
        ));
    }
    None
}

/// Hot kinematic data of one disk. A fixed disk has zero velocity and zero inverse mass/inertia.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[repr(C, align(64))]
pub struct Body {
    /// Centre, in d.
    pub pos: DVec2,
    /// Velocity, in sqrt(g d).
    pub vel: DVec2,
    /// Angular velocity, in sqrt(g/d).
    pub omega: f64,
    /// Radius, in d.
    pub radius: f64,
    /// 1 / mass, in 1/m (0 for a fixed disk).
    pub inv_mass: f64,
    /// 1 / moment of inertia, in 1/(m d²) (0 for a fixed disk).
    pub inv_inertia: f64,
}

/// Force and torque accumulated on one disk during a force pass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[repr(C)]
pub struct Load {
    /// Force, in m g.
    pub force: DVec2,
    /// Torque, in m g d.
    pub torque: f64,
}

/// All disks of a world, in their current (state-defining) order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// Hot kinematic data of every disk.
    pub bodies: Vec<Body>,
    /// Loads from the last force pass; part of the state (velocity Verlet's first half-kick uses them).
    pub loads: Vec<Load>,
    /// Stable identity of each disk, independent of its position in the arrays.
    pub ids: Vec<u32>,
    /// Mass of each disk (the fixed ones keep their disk mass for reference; they never move).
    pub mass: Vec<f64>,
    /// Number of mobile grains: indices `0..n_mobile` move, the rest are fixed.
    pub n_mobile: usize,
}

impl Particles {
    /// Number of disks, mobile and fixed.
    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    /// Whether there are no disks at all.
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    /// Whether the disk at array index `index` is fixed (`index >= n_mobile`).
    pub fn is_fixed(&self, index: usize) -> bool {
        index >= self.n_mobile
    }

    /// Builds the arrays from mobile and fixed disk lists; ids follow that order.
    pub fn from_disks(mobile: &[Disk], fixed: &[Disk], density: f64) -> Particles {
        let mut p = Particles::default();
        for d in mobile.iter().chain(fixed) {
            let m = density * std::f64::consts::PI * d.radius * d.radius;
            let is_fixed = p.bodies.len() >= mobile.len();
            let inertia = crate::material::Material::disk_inertia(m, d.radius);
            p.bodies.push(Body {
                pos: d.pos,
                vel: if is_fixed { DVec2::ZERO } else { d.vel },
                omega: if is_fixed { 0.0 } else { d.omega },
                radius: d.radius,
                inv_mass: if is_fixed { 0.0 } else { 1.0 / m },
                inv_inertia: if is_fixed { 0.0 } else { 1.0 / inertia },
            });
            p.ids.push(p.ids.len() as u32);
            p.mass.push(m);
        }
        p.loads = vec![Load::default(); p.bodies.len()];
        p.n_mobile = mobile.len();
        p
    }

    /// Total kinetic energy (translation + rotation) of the mobile disks, summed in index order.
    pub fn kinetic_energy(&self) -> f64 {
        let mut e = 0.0;
        for (b, &m) in self.bodies[..self.n_mobile].iter().zip(&self.mass) {
            let inertia = crate::material::Material::disk_inertia(m, b.radius);
            e += 0.5 * m * b.vel.length_squared() + 0.5 * inertia * b.omega * b.omega;
        }
        e
    }

    /// Total linear momentum of the mobile disks, summed in index order.
    pub fn momentum(&self) -> DVec2 {
        let mut p = DVec2::ZERO;
        for (b, &m) in self.bodies[..self.n_mobile].iter().zip(&self.mass) {
            p += m * b.vel;
        }
        p
    }

    /// The y range the disks occupy (every disk, fixed ones included, edge to edge).
    pub fn y_extent(&self) -> (f64, f64) {
        self.bodies
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), b| {
                (lo.min(b.pos.y - b.radius), hi.max(b.pos.y + b.radius))
            })
    }

    /// Mean velocity of the mobile disks (unweighted).
    pub fn mean_velocity(&self) -> DVec2 {
        if self.n_mobile == 0 {
            return DVec2::ZERO;
        }
        let mut s = DVec2::ZERO;
        for b in &self.bodies[..self.n_mobile] {
            s += b.vel;
        }
        s / self.n_mobile as f64
    }
}

/// A disk as given by a scene builder or an init file, before it becomes part of `Particles`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disk {
    /// Centre, in d.
    pub pos: DVec2,
    /// Velocity, in sqrt(g d) (ignored for a fixed disk).
    pub vel: DVec2,
    /// Angular velocity, in sqrt(g/d) (ignored for a fixed disk).
    pub omega: f64,
    /// Radius, in d.
    pub radius: f64,
}

impl Disk {
    /// A disk at `pos` with radius `radius` (in d), at rest.
    pub fn at_rest(pos: DVec2, radius: f64) -> Disk {
        Disk {
            pos,
            vel: DVec2::ZERO,
            omega: 0.0,
            radius,
        }
    }
}
