//! `plane-shear`: homogeneous simple shear without gravity between two rough walls (da Cruz et
//! al. 2005, Phys. Rev. E 72, 021309), periodic in x with length L.
//!
//! Both walls are rows of fixed disks of diameter d laid by the incline's base rule
//! (`incline::base_disks`: spacings in [1.0, 1.5] d, heights jittered by 0.3 d): the bottom wall
//! from stream 1 of the seed at heights [0, 0.3] d, the top wall from stream 2, mirrored (its
//! disks jut down by the same jitter) above the loose lattice of grains. The bottom wall is
//! fixed; the top wall moves at `shear_speed` V in x and is held at the normal pressure
//! `pressure` P (force per length, m g / d) through a vertical degree of freedom of mass
//! `wall_mass` M (`wall_drive.rs`). No gravity: the grains' only load is the walls'.
//!
//! Preparation: the loose lattice between the walls with, on top of its random velocities, the
//! linear shear profile V (y − y_low) / (y_high − y_low) of its rows; at t = 0 the top wall
//! starts to press it to the packing that P holds. The inertial number of the steady flow is
//! I = γ̇ d / sqrt(P / ρ), γ̇ = V / gap, ρ = `density` (4/π: a grain of diameter d has mass 1).

use super::incline::{base_disks, InclineGeometry, BASE_TOP};
use crate::domain::Domain;
use crate::error::EngineError;
use crate::particles::Disk;
use crate::rng::Rng;
use crate::scene::{packing, SceneSpec};
use crate::wall_drive::WallDrive;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Height above which the loose lattice of grains starts (as on the incline).
const LAYER_START: f64 = BASE_TOP + 0.5;
/// Gap between the lattice's top and the lowest possible edge of the top wall.
const TOP_GAP: f64 = 0.2;
/// The base rule's height jitter (`incline.rs`).
const JITTER: f64 = 0.3;

/// The largest wall speed accepted, in √(g d) (far above I = 1 at the default pressure).
pub const MAX_SHEAR_SPEED: f64 = 1000.0;

/// The plane-shear cell's parameters (the `[plane_shear]` table of a scene file; its kind is
/// `plane-shear`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneShearGeometry {
    /// Period in x, in d.
    pub length: f64,
    /// The top wall's speed V in x, in √(g d).
    pub shear_speed: f64,
    /// The normal pressure P the top wall is held at, in m g / d (force per length).
    pub pressure: f64,
    /// The top wall's mass M, in m (the mass of a grain of diameter d).
    pub wall_mass: f64,
}

impl Default for PlaneShearGeometry {
    fn default() -> Self {
        // P = 100: k_n / P = 1e4 at the default k_n = 1e6, da Cruz et al.'s rigid limit
        // (overlaps ~1e-4 d). V = 2 on the default 20 d gap: I ≈ 0.01.
        PlaneShearGeometry {
            length: 20.0,
            shear_speed: 2.0,
            pressure: 100.0,
            wall_mass: 20.0,
        }
    }
}

impl PlaneShearGeometry {
    /// Checks each parameter against its allowed range.
    pub fn validate(&self, spec: &SceneSpec) -> Result<(), EngineError> {
        let min = (3.0 * (2.0 * spec.max_radius() + spec.numerics.skin)).max(5.0);
        if !(self.length.is_finite() && self.length >= min && self.length <= 1.0e4) {
            return Err(EngineError::input(
                "length",
                self.length,
                &format!("{min:.2} <= length <= 1e4 d"),
            ));
        }
        if !(self.shear_speed.is_finite() && (0.0..=MAX_SHEAR_SPEED).contains(&self.shear_speed)) {
            return Err(EngineError::input(
                "shear_speed",
                self.shear_speed,
                &format!("0 <= shear_speed <= {MAX_SHEAR_SPEED} sqrt(g d)"),
            ));
        }
        let p_max = spec.material.kn / 100.0;
        if !(self.pressure.is_finite() && self.pressure >= 1.0e-3 && self.pressure <= p_max) {
            return Err(EngineError::input(
                "pressure",
                self.pressure,
                &format!(
                    "1e-3 <= pressure <= kn / 100 = {p_max} m g / d (overlaps stay below 1 % of d)"
                ),
            ));
        }
        if !(self.wall_mass.is_finite() && self.wall_mass >= 0.1 && self.wall_mass <= 1.0e6) {
            return Err(EngineError::input(
                "wall_mass",
                self.wall_mass,
                "0.1 <= wall_mass <= 1e6 m (m: the mass of a grain of diameter d)",
            ));
        }
        Ok(())
    }

    fn lattice_top(&self, spec: &SceneSpec) -> f64 {
        packing::lattice_top(spec, self.length, LAYER_START, spec.n as usize)
    }

    /// The lowest centre height of the top wall's disks as laid (they lie in [y, y + 0.3] d).
    pub fn top_wall_low(&self, spec: &SceneSpec) -> f64 {
        self.lattice_top(spec) + TOP_GAP + 0.5
    }

    fn base(&self) -> InclineGeometry {
        InclineGeometry {
            length: self.length,
            ..InclineGeometry::default()
        }
    }

    /// Number of disks in each wall (the base rule's count for the period).
    pub fn wall_disks(&self) -> usize {
        libm::round(self.length / 1.25).max(3.0) as usize
    }

    /// The scene's domain: no wall objects (both walls are fixed disks), escape bounds well
    /// outside the walls.
    pub fn domain(&self, spec: &SceneSpec) -> Domain {
        Domain {
            length: self.length,
            y_low: -2.0,
            y_high: 2.0 * self.top_wall_low(spec) + 50.0,
            walls: Vec::new(),
            exit: None,
        }
    }

    /// The top wall's drive: its disks are the last `wall_disks()` of the arrays.
    pub fn drive(&self, spec: &SceneSpec) -> WallDrive {
        WallDrive {
            first: spec.n as usize + self.wall_disks(),
            speed: self.shear_speed,
            load: self.pressure * self.length,
            mass: self.wall_mass,
        }
    }

    /// The two walls' disks, bottom then top (stream 1 and 2 of the seed).
    pub fn wall_disks_of(&self, spec: &SceneSpec) -> Vec<Disk> {
        let mut disks = base_disks(&self.base(), &mut Rng::new(spec.seed, 1));
        let low = self.top_wall_low(spec);
        disks.extend(
            base_disks(&self.base(), &mut Rng::new(spec.seed, 2))
                .into_iter()
                .map(|d| Disk::at_rest(DVec2::new(d.pos.x, low + JITTER - d.pos.y), d.radius)),
        );
        disks
    }

    /// The loose lattice between the walls, with the linear shear profile added.
    pub fn prepare(
        &self,
        spec: &SceneSpec,
        rng: &mut Rng,
    ) -> Result<(Vec<Disk>, Vec<Disk>), EngineError> {
        let fixed = self.wall_disks_of(spec);
        let mut mobile = packing::loose_lattice(
            spec,
            rng,
            self.length,
            LAYER_START,
            self.lattice_top(spec) + 1.0,
            |_, _| true,
        )?;
        let (y0, y1) = (0.0, self.top_wall_low(spec));
        for d in &mut mobile {
            d.vel.x += self.shear_speed * (d.pos.y - y0) / (y1 - y0);
        }
        Ok((mobile, fixed))
    }
}
