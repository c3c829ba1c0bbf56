//! Stability limits of dt/t_c for each scheme, by bisection between a stable and an unstable
//! value, in two scenarios: a dense settled pile (energy must not grow, no fault) and a
//! high-speed impact on the floor (no fault, no energy gain, the disk stays above the floor).

use super::{floor, strip_world};
use crate::error::EngineError;
use crate::integrator::Scheme;
use crate::particles::Disk;
use crate::scene::SceneSpec;
use crate::scene::Setting;
use crate::world::World;
use glam::DVec2;

/// A scenario in which a step's stability is tested.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scenario {
    /// A dense settled pile: energy must not grow, no fault.
    DensePile,
    /// A disk hitting the floor at high speed: no fault, no energy gain, stays above the floor.
    Impact,
}

impl Scenario {
    /// The scenario's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::DensePile => "dense settled pile",
            Scenario::Impact => "impact at 20 sqrt(gd)",
        }
    }
}

/// A settled pile of 300 grains (made once with default numerics), as init rows.
pub fn settled_pile() -> Result<(SceneSpec, Vec<crate::scene::init::ParticleRow>), EngineError> {
    let mut spec = SceneSpec::builtin("box")?;
    spec.apply(Setting::N(300))?;
    spec.apply(Setting::Length(20.0))?;
    let mut w = spec.build()?;
    w.run(libm::round(12.0 / w.dt()) as u64)?;
    Ok((spec, w.rows()))
}

fn with_numerics(
    spec: &SceneSpec,
    scheme: Scheme,
    dt_over_tc: f64,
) -> Result<SceneSpec, EngineError> {
    let mut s = spec.clone();
    s.apply(Setting::Scheme(scheme))?;
    s.apply(Setting::DtGuard(false))?;
    s.apply(Setting::DtOverTc(dt_over_tc))?;
    Ok(s)
}

/// Whether `scheme` at `dt_over_tc` survives the scenario.
pub fn is_stable(
    pile: &(SceneSpec, Vec<crate::scene::init::ParticleRow>),
    scheme: Scheme,
    dt_over_tc: f64,
    scenario: Scenario,
) -> bool {
    let run = || -> Result<bool, EngineError> {
        match scenario {
            Scenario::DensePile => {
                let spec = with_numerics(&pile.0, scheme, dt_over_tc)?;
                let (_, mut w) = spec.world_from_rows(&pile.1)?;
                let e0 = w.particles.kinetic_energy() + w.elastic_energy();
                let weight: f64 = w.particles.mass.iter().sum();
                w.run(libm::round(2.0 / w.dt()) as u64)?;
                let e1 = w.particles.kinetic_energy() + w.elastic_energy();
                // A settled pile holds ~1e-3 m g d per grain of kinetic+spring energy; a blow-up
                // multiplies it. Allow the pile to shake a little more, not to heat up.
                Ok(e1 <= 2.0 * e0 + 1e-3 * weight)
            }
            Scenario::Impact => {
                let spec = with_numerics(&pile.0, scheme, dt_over_tc)?;
                let v0 = 20.0;
                let d = Disk {
                    pos: DVec2::new(10.0, 0.6),
                    vel: DVec2::new(0.0, -v0),
                    omega: 0.0,
                    radius: 0.5,
                };
                let mut w: World = strip_world(&spec, &[d], vec![floor()], DVec2::ZERO)?;
                w.run(libm::round(0.2 / w.dt()) as u64)?;
                let b = w.particles.bodies[0];
                Ok(b.pos.y > 0.5 && b.vel.y > 0.0 && b.vel.y <= v0)
            }
        }
    };
    matches!(run(), Ok(true))
}

/// Largest stable dt/t_c in [0.01, 2], to within the factor `tolerance` (e.g. 1.01).
pub fn limit(
    pile: &(SceneSpec, Vec<crate::scene::init::ParticleRow>),
    scheme: Scheme,
    scenario: Scenario,
    tolerance: f64,
) -> f64 {
    let (mut lo, mut hi) = (0.01f64, 2.0f64);
    if !is_stable(pile, scheme, lo, scenario) {
        return 0.0;
    }
    if is_stable(pile, scheme, hi, scenario) {
        return hi;
    }
    while hi / lo > tolerance {
        let mid = libm::sqrt(lo * hi);
        if is_stable(pile, scheme, mid, scenario) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}
