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
//! - Tangential (scene format 2): no spring (the paper's k_t = 0); a dashpot `c_t = γ_t m_eff`
//!   capped by Coulomb `μ_p |F_n|`, γ_t an absolute rate in sqrt(g/d). It does not depend on k_n
//!   or dt, so the `fast` and `paper` numerics share one friction law (a law
//!   `c_t ∝ c_n ∝ sqrt(k_n)` would make the friction of softer or faster numerics weaker: 3.2x
//!   at k_n = 1e5 against 1e6; docs/history.md has scene format 1's). The law is a regularised Coulomb friction: a contact slides at the cap once its
//!   slip speed exceeds `μ_p |F_n| / c_t`. For disks (I = m r²/2) the slip velocity of any pair
//!   relaxes under the dashpot at exactly `λ = 3 γ_t` (1/m_slip = 1/m_i + 1/m_j + r_i²/I_i +
//!   r_j²/I_j = 3/m_eff; grain–wall: 3/m), whatever the sizes. γ_t is chosen by
//!   `grains study calibrate` (docs/calibration.md). Without a tangential spring there is no
//!   true static friction: slow creep below the angle of repose is a property of this model.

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
    /// Tangential dashpot per unit reduced mass γ_t in sqrt(g/d): c_t = γ_t m_eff (≥ 0).
    pub gamma_t: f64,
    /// Cut the normal force at zero when the dashpot would make it attractive.
    pub clamp_attractive: bool,
    /// Areal density of the grains: the mass of a disk of diameter d = 1 is `density · π/4`.
    pub density: f64,
    /// Coulomb friction μ_w of grain–wall contacts (rigid walls: the intruder's circle, the
    /// silo's walls); absent (the default, left out of the file and so of every digest), μ_p.
    /// Fixed disks (the base, an intruder ring) meet grains with μ_p.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_friction: Option<f64>,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            kn: 1.0e6,
            restitution: 0.9,
            friction: 0.4,
            gamma_t: DEFAULT_GAMMA_T,
            clamp_attractive: false,
            density: 4.0 / std::f64::consts::PI,
            wall_friction: None,
        }
    }
}

/// The softest normal stiffness accepted, in m g / d: a grain's own weight then overlaps it by
/// 1 d (any softer and grains sink into each other; the paper's is 1e6).
pub const MIN_KN: f64 = 1.0;
/// The stiffest accepted, in m g / d (t_c ~ 3e-6 sqrt(d/g): a run of one time unit is then
/// some 1e7 steps).
pub const MAX_KN: f64 = 1.0e12;

impl Material {
    /// Checks every parameter is in its allowed range (the error names the first that is not).
    pub fn validate(&self) -> Result<(), EngineError> {
        let bad =
            |field: &str, value: f64, allowed: &str| Err(EngineError::input(field, value, allowed));
        if !(self.kn.is_finite() && (MIN_KN..=MAX_KN).contains(&self.kn)) {
            return bad(
                "kn",
                self.kn,
                &format!("a stiffness {MIN_KN:e} <= kn <= {MAX_KN:e} m g / d"),
            );
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return bad("restitution", self.restitution, "0 < e <= 1");
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", self.friction, "a finite mu_p >= 0");
        }
        if let Some(w) = self.wall_friction {
            if !(w.is_finite() && w >= 0.0) {
                return bad("wall_friction", w, "a finite mu_w >= 0 (absent: mu_p)");
            }
        }
        if !(self.gamma_t.is_finite() && self.gamma_t >= 0.0) {
            return bad(
                "gamma_t",
                self.gamma_t,
                "a finite rate >= 0 in sqrt(g/d) (c_t = gamma_t m_eff)",
            );
        }
        if !(self.density.is_finite() && self.density > 0.0 && self.density <= 1.0e6) {
            return bad(
                "density",
                self.density,
                "0 < density <= 1e6 (areal, m per d^2)",
            );
        }
        Ok(())
    }

    /// Damping ratio ζ that gives restitution `e` for a contact ending at zero overlap.
    pub fn damping_ratio(&self) -> f64 {
        let ln_e = libm::log(self.restitution);
        -ln_e / libm::sqrt(std::f64::consts::PI * std::f64::consts::PI + ln_e * ln_e)
    }

    /// Normal dashpot coefficient c_n (mass/time) of a pair with reduced mass `m_eff`, evaluated
    /// as the force pass does: (2 ζ sqrt(k_n)) · sqrt(m_eff).
    pub fn normal_damping(&self, m_eff: f64) -> f64 {
        self.normal_damping_per_root_mass() * m_eff.sqrt()
    }

    /// 2 ζ sqrt(k_n): c_n per sqrt(m_eff) (the neighbour lists store sqrt(m_eff) per pair).
    pub fn normal_damping_per_root_mass(&self) -> f64 {
        2.0 * self.damping_ratio() * self.kn.sqrt()
    }

    /// Tangential dashpot coefficient c_t = γ_t m_eff of a pair with reduced mass `m_eff`.
    pub fn tangential_damping(&self, m_eff: f64) -> f64 {
        self.gamma_t * m_eff
    }

    /// Rate λ = 3 γ_t at which the tangential dashpot relaxes the slip velocity of any disk pair
    /// (or grain–wall contact) below the Coulomb cap; an explicit step needs λ dt below 2.
    pub fn slip_relaxation_rate(&self) -> f64 {
        3.0 * self.gamma_t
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

/// Largest dt/t_c the engine accepts. Measured (`grains study stability`, default material with
/// the stiff tangential dashpot): velocity Verlet is stable up to 0.40 t_c on a dense settled
/// pile and 0.38 t_c for an impact at 20 sqrt(gd); symplectic Euler 0.44 and 0.37. The guard
/// keeps a factor of about 2 below the smallest of these.
pub const MAX_DT_OVER_TC: f64 = 0.2;

/// Largest λ dt the engine accepts for the tangential dashpot (λ = 3 γ_t). The explicit update
/// of a slip relaxing at rate λ multiplies it by (1 − λ dt) per step: it overshoots (the friction
/// force flips sign every step) above 1 and diverges above 2. The guard keeps it below 1 and
/// names gamma_t and dt when it binds: with the fast numerics (dt = t_c/20 = 3.16e-4 at k_n =
/// 1e5) it allows γ_t up to 1054, with the paper's (dt = t_c/50 = 4.0e-5) up to 8300.
pub const MAX_SLIP_RELAXATION_DT: f64 = 1.0;

/// The default γ_t (sqrt(g/d)): the stiffest setting of `grains study calibrate` for which
/// θ = 13.5–19.5° flows steadily, as the paper states (30 and 100 both do, 300 does not;
/// docs/calibration.md).
pub const DEFAULT_GAMMA_T: f64 = 100.0;

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-13 * b.abs().max(1e-300)
    }

    /// The pair constants against a reference table computed independently (30-digit
    /// arithmetic of ζ = −ln e / √(π² + ln² e), c_n = 2ζ√(k_n m_eff), c_t = γ_t m_eff,
    /// t_c = π / (√(k_n/m_eff) √(1 − ζ²))), per pair type and stiffness, e = 0.9, γ_t = 100,
    /// areal density 4/π.
    #[test]
    // The reference values carry the digits of their 30-digit computation.
    #[allow(clippy::excessive_precision)]
    fn pair_constants_match_the_closed_form_table() {
        // (k_n, r_i, r_j (0 = a wall or fixed disk: m_eff = m_i), m_eff, c_n, c_t, t_c)
        let table: [(f64, f64, f64, f64, f64, f64, f64); 6] = [
            (
                1e5,
                0.5,
                0.5,
                0.5,
                14.98990614013188,
                50.0,
                0.0070287642012479838,
            ),
            (
                1e5,
                0.45,
                0.55,
                0.4851980198019802,
                14.766358946316407,
                48.51980198019802,
                0.0069239429636437689,
            ),
            (
                1e5,
                0.5,
                0.0,
                1.0,
                21.198928562074237,
                100.0,
                0.0099401736601273932,
            ),
            (
                1e6,
                0.5,
                0.5,
                0.5,
                47.402245314959864,
                50.0,
                0.0022226904012197742,
            ),
            (
                1e6,
                0.45,
                0.55,
                0.4851980198019802,
                46.695327017963861,
                48.51980198019802,
                0.0021895430154210732,
            ),
            (
                1e6,
                0.5,
                0.0,
                1.0,
                67.036898211352744,
                100.0,
                0.0031433589103615008,
            ),
        ];
        for (kn, ri, rj, m_eff, cn, ct, tc) in table {
            let m = Material {
                kn,
                ..Material::default()
            };
            let (mi, mj) = (m.disk_mass(ri), m.disk_mass(rj));
            let reduced = if rj == 0.0 { mi } else { mi * mj / (mi + mj) };
            assert!(close(reduced, m_eff), "m_eff {reduced} vs {m_eff}");
            assert!(
                close(m.normal_damping(m_eff), cn),
                "c_n at k_n {kn}, m_eff {m_eff}"
            );
            assert!(
                close(m.tangential_damping(m_eff), ct),
                "c_t at m_eff {m_eff}"
            );
            assert!(
                close(m.collision_time(m_eff), tc),
                "t_c at k_n {kn}, m_eff {m_eff}"
            );
        }
        assert!(close(
            Material::default().damping_ratio(),
            0.033518449105676372
        ));
    }

    /// ζ gives back the restitution it was made from: e = exp(−ζπ/√(1 − ζ²)) for any e.
    #[test]
    fn the_damping_ratio_inverts_to_the_restitution() {
        for e in [0.1, 0.5, 0.9, 0.99, 1.0] {
            let m = Material {
                restitution: e,
                ..Material::default()
            };
            let z = m.damping_ratio();
            let back = libm::exp(-z * std::f64::consts::PI / libm::sqrt(1.0 - z * z));
            assert!((back - e).abs() < 1e-14, "e = {e}: {back}");
        }
        assert_eq!(Material::default().slip_relaxation_rate(), 300.0);
        assert_eq!(Material::disk_inertia(2.0, 0.5), 0.25);
    }
}
