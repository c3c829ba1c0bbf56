//! Contact parameters of the linear spring–dashpot law and everything derived from them:
//! the damping ratio from the restitution, the collision time of a pair, the stable timestep.
//!
//! Conventions (see also `contact.rs`):
//! - Normal force `F_n = k_n δ − c_n v_n` with `c_n = 2 ζ sqrt(m_eff k_n)`, i.e. the dashpot scales
//!   with the pair's reduced mass (LAMMPS `gran/hooke` form `m_eff γ_n v_n`), so that every pair —
//!   grain–grain of any sizes, grain–fixed-disk, grain–wall (`m_eff = m_grain`) — has the same
//!   restitution `e`.
//! - `ζ = −ln e / sqrt(π² + ln² e)` makes `e` exact when the contact ends at zero overlap, which is
//!   the default (`clamp_attractive = false`: `F_n` may turn slightly attractive at the end of a
//!   collision). With `clamp_attractive = true`, `F_n` is cut at zero and the measured restitution
//!   is a little higher (0.9020 for nominal 0.9; Schwager & Pöschel 2007).
//! - Tangential: no spring; a dashpot `c_t = tangential_damping · c_n` capped by `μ_p |F_n|`.
//!   Default `tangential_damping = 20`: the paper's "Coulomb friction with k_t = 0" is sliding
//!   friction, and a stiff dashpot reaches the Coulomb cap at small slip speeds. With LAMMPS's
//!   customary γ_t = γ_n/2 most contacts stay in the viscous regime: measured here, a 56 d layer
//!   then still flows at 10° after 260 time units (mean speed ≈ 0.5) and still accelerates at 19°
//!   after 1000; with 20 the 10° layer stops to a creep of ≈ 0.02 and 19° decelerates towards a
//!   steady state. Without a tangential spring there is no true static friction: slow creep
//!   below the angle of repose is a property of this contact model.

use crate::error::EngineError;
use serde::{Deserialize, Serialize};

/// Material and contact-law parameters shared by every contact of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Normal spring stiffness k_n in m g / d.
    pub kn: f64,
    /// Normal coefficient of restitution e, in (0, 1].
    pub restitution: f64,
    /// Coulomb friction coefficient μ_p (≥ 0).
    pub friction: f64,
    /// Tangential dashpot coefficient as a fraction of the normal one, γ_t / γ_n (≥ 0).
    pub tangential_damping: f64,
    /// Cut the normal force at zero when the dashpot would make it attractive.
    pub clamp_attractive: bool,
    /// Areal density of the grains: the mass of a disk of diameter d = 1 is `density · π/4`.
    pub density: f64,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            kn: 1.0e6,
            restitution: 0.9,
            friction: 0.4,
            tangential_damping: 20.0,
            clamp_attractive: false,
            density: 4.0 / std::f64::consts::PI,
        }
    }
}

impl Material {
    pub fn validate(&self) -> Result<(), EngineError> {
        let bad =
            |field: &str, value: f64, allowed: &str| Err(EngineError::input(field, value, allowed));
        if !(self.kn.is_finite() && self.kn > 0.0) {
            return bad("kn", self.kn, "a finite stiffness > 0");
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return bad("restitution", self.restitution, "0 < e <= 1");
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", self.friction, "a finite mu_p >= 0");
        }
        if !(self.tangential_damping.is_finite() && self.tangential_damping >= 0.0) {
            return bad(
                "tangential_damping",
                self.tangential_damping,
                "a finite ratio >= 0",
            );
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return bad("density", self.density, "a finite areal density > 0");
        }
        Ok(())
    }

    /// Damping ratio ζ that gives restitution `e` for a contact ending at zero overlap.
    pub fn damping_ratio(&self) -> f64 {
        let ln_e = libm::log(self.restitution);
        -ln_e / libm::sqrt(std::f64::consts::PI * std::f64::consts::PI + ln_e * ln_e)
    }

    /// Normal dashpot coefficient c_n (mass/time) of a pair with reduced mass `m_eff`.
    pub fn normal_damping(&self, m_eff: f64) -> f64 {
        self.dashpot().coefficient(m_eff)
    }

    /// The damping law with ζ evaluated once (the neighbour rebuild's per-pair form).
    pub fn dashpot(&self) -> Dashpot {
        Dashpot {
            two_zeta: 2.0 * self.damping_ratio(),
            kn: self.kn,
        }
    }

    /// Duration of a binary collision (contact ending at zero overlap) for reduced mass `m_eff`.
    pub fn collision_time(&self, m_eff: f64) -> f64 {
        let zeta = self.damping_ratio();
        let omega0 = libm::sqrt(self.kn / m_eff);
        std::f64::consts::PI / (omega0 * libm::sqrt(1.0 - zeta * zeta))
    }

    /// Mass of a disk of radius `r`.
    pub fn disk_mass(&self, r: f64) -> f64 {
        self.density * std::f64::consts::PI * r * r
    }

    /// Moment of inertia of a disk of mass `m` and radius `r` about its centre.
    pub fn disk_inertia(m: f64, r: f64) -> f64 {
        0.5 * m * r * r
    }
}

/// c_n = 2 ζ sqrt(m_eff k_n) with 2 ζ precomputed (the same bits: the product was always
/// evaluated as (2 ζ) · sqrt).
#[derive(Clone, Copy, Debug)]
pub struct Dashpot {
    two_zeta: f64,
    kn: f64,
}

impl Dashpot {
    #[inline(always)]
    pub fn coefficient(&self, m_eff: f64) -> f64 {
        // IEEE sqrt is exactly rounded: std and libm give the same bits.
        self.two_zeta * (m_eff * self.kn).sqrt()
    }
}

/// Largest dt/t_c the engine accepts. Measured (`grains study stability`, default material with
/// the stiff tangential dashpot): velocity Verlet is stable up to 0.40 t_c on a dense settled
/// pile and 0.38 t_c for an impact at 20 sqrt(gd); symplectic Euler 0.44 and 0.37. The guard
/// keeps a factor of about 2 below the smallest of these.
pub const MAX_DT_OVER_TC: f64 = 0.2;
