//! The numerical settings of a run (`[numerics]` of a scene file) and what they resolve to for
//! one world: dt from t_c of its lightest pair, refused above the stable limits, and whether
//! the block-parallel force path is taken.

use crate::error::EngineError;
use crate::integrator::Scheme;
use crate::material::{Material, MAX_DT_OVER_TC, MAX_SLIP_RELAXATION_DT};
use crate::particles::Particles;
use serde::{Deserialize, Serialize};

/// Numerical settings shared by all scenes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NumericsSpec {
    /// Absolute timestep; 0 means "derive from dt_over_tc".
    pub dt: f64,
    /// dt / t_c, t_c the collision time of the lightest mobile pair (default 0.02 = t_c/50).
    pub dt_over_tc: f64,
    /// The integration scheme (velocity Verlet by default).
    pub scheme: Scheme,
    /// Verlet skin in d.
    pub skin: f64,
    /// Overlap (in d) above which the run stops with a fault.
    pub max_overlap: f64,
    /// Worlds with at least this many disks use the parallel force path when the thread pool
    /// has at least `parallel_min_threads` threads (same bits either way: a speed choice only).
    pub parallel_threshold: u32,
    /// Measured on 2 cores, the block-parallel path with 2 threads is 0.7x serial at 1e4 grains,
    /// even at 2e4 and 1.2–1.8x at 1e5–1e6 (docs/performance.md): hence 2 threads from 5e4
    /// grains. Speed only: outside the spec identity (`SceneSpec::identity`).
    #[serde(default = "default_parallel_min_threads")]
    pub parallel_min_threads: u32,
    /// Refuse a dt above the stable limit (turned off only by `grains study stability`, which
    /// measures that limit; the fault checks still stop a run that blows up).
    #[serde(default = "default_true")]
    pub dt_guard: bool,
}

fn default_true() -> bool {
    true
}

fn default_parallel_min_threads() -> u32 {
    2
}

impl Default for NumericsSpec {
    fn default() -> Self {
        NumericsSpec {
            dt: 0.0,
            dt_over_tc: 0.02,
            scheme: Scheme::VelocityVerlet,
            skin: 0.4,
            max_overlap: 0.1,
            parallel_threshold: 50_000,
            parallel_min_threads: default_parallel_min_threads(),
            dt_guard: true,
        }
    }
}

/// Derived, immutable numerics of a world.
#[derive(Clone, Debug)]
pub struct Numerics {
    /// The timestep, in sqrt(d/g).
    pub dt: f64,
    /// Collision time of the smallest mobile pair (the dt reference).
    pub tc_min: f64,
    /// The integration scheme.
    pub scheme: Scheme,
    /// Overlap (in d) above which the run stops with a fault.
    pub max_overlap: f64,
    /// Whether the block-parallel force path is taken (same bits as the serial one).
    pub parallel: bool,
}

/// The numerics a world runs with: the collision time of the lightest mobile pair, dt from the
/// settings (refused above the stable limits), the force path.
pub fn resolve(
    n: &NumericsSpec,
    material: &Material,
    particles: &Particles,
) -> Result<Numerics, EngineError> {
    let n_mobile = particles.n_mobile;
    let m_min = particles.mass[..n_mobile]
        .iter()
        .fold(f64::INFINITY, |a, &m| a.min(m));
    let m_eff = if n_mobile >= 2 { 0.5 * m_min } else { m_min };
    let tc_min = material.collision_time(m_eff);
    let dt = if n.dt > 0.0 {
        n.dt
    } else {
        n.dt_over_tc * tc_min
    };
    if !(dt.is_finite() && dt > 0.0) {
        return Err(EngineError::input("dt", dt, "a finite timestep > 0"));
    }
    if n.dt_guard && dt > MAX_DT_OVER_TC * tc_min {
        return Err(EngineError::input(
            if n.dt > 0.0 { "dt" } else { "dt_over_tc" },
            if n.dt > 0.0 { dt } else { n.dt_over_tc },
            &format!(
                "dt <= {MAX_DT_OVER_TC} t_c = {:.4e} (t_c = {:.4e} for the lightest pair at kn = {}; \
                 measured stability limit about 0.37 t_c, `grains study stability`); lower dt or \
                 dt_over_tc",
                MAX_DT_OVER_TC * tc_min,
                tc_min,
                material.kn
            ),
        ));
    }
    let slip = material.slip_relaxation_rate() * dt;
    if n.dt_guard && slip > MAX_SLIP_RELAXATION_DT {
        return Err(EngineError::input(
            "gamma_t",
            material.gamma_t,
            &format!(
                "gamma_t <= {:.4e} at dt = {dt:.4e}: the tangential dashpot relaxes the slip at \
                 rate 3 gamma_t, and the explicit step needs 3 gamma_t dt <= {MAX_SLIP_RELAXATION_DT} \
                 (it overshoots above 1, diverges above 2; here {slip:.3}); lower gamma_t or dt",
                MAX_SLIP_RELAXATION_DT / (3.0 * dt)
            ),
        ));
    }
    if !(n.max_overlap > 0.0 && n.max_overlap < 1.0) {
        return Err(EngineError::input(
            "max_overlap",
            n.max_overlap,
            "0 < max_overlap < 1 (in d)",
        ));
    }
    Ok(Numerics {
        dt,
        tc_min,
        scheme: n.scheme,
        max_overlap: n.max_overlap,
        parallel: particles.len() >= n.parallel_threshold as usize
            && rayon::current_num_threads() >= n.parallel_min_threads as usize,
    })
}

/// The named numerics of `--numerics` (`SceneSpec::apply_numerics`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NumericsPreset {
    /// The paper's: k_n = 1e6 m g/d, dt = t_c/50, velocity Verlet.
    Paper,
    /// The paper's stiffness at a 5 times longer step (k_n = 1e6, dt = t_c/10).
    Fast,
    /// k_n = 1e5, dt = t_c/20.
    Soft,
}

impl NumericsPreset {
    /// The preset called `name` (`paper | fast | soft`).
    pub fn parse(name: &str) -> Result<NumericsPreset, EngineError> {
        match name {
            "paper" => Ok(NumericsPreset::Paper),
            "fast" => Ok(NumericsPreset::Fast),
            "soft" => Ok(NumericsPreset::Soft),
            other => Err(EngineError::input(
                "--numerics",
                other,
                "paper | fast | soft",
            )),
        }
    }

    /// Its `--numerics` name.
    pub fn name(self) -> &'static str {
        match self {
            NumericsPreset::Paper => "paper",
            NumericsPreset::Fast => "fast",
            NumericsPreset::Soft => "soft",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::Disk;
    use glam::DVec2;

    /// Two grains of radius 0.45 and 0.55: the lightest pair (m_eff = m_min / 2) sets t_c.
    fn pair() -> Particles {
        let disks = [
            Disk::at_rest(DVec2::new(0.0, 0.0), 0.45),
            Disk::at_rest(DVec2::new(2.0, 0.0), 0.55),
        ];
        Particles::from_disks(&disks, &[], Material::default().density)
    }

    #[test]
    fn dt_is_the_fraction_of_the_lightest_pairs_collision_time_or_the_given_step() {
        let material = Material::default();
        let p = pair();
        let tc = material.collision_time(0.5 * p.mass[0]);
        let derived = resolve(&NumericsSpec::default(), &material, &p).unwrap();
        assert_eq!(derived.tc_min, tc);
        assert_eq!(derived.dt, 0.02 * tc);
        let given = NumericsSpec {
            dt: 1e-4,
            ..NumericsSpec::default()
        };
        assert_eq!(resolve(&given, &material, &p).unwrap().dt, 1e-4);
    }

    #[test]
    fn a_step_above_the_stable_limit_is_refused_naming_the_setting() {
        let material = Material::default();
        let long = NumericsSpec {
            dt_over_tc: 0.25,
            ..NumericsSpec::default()
        };
        let e = resolve(&long, &material, &pair()).unwrap_err().to_string();
        assert!(e.contains("dt_over_tc") && e.contains("0.2 t_c"), "{e}");
        // The guard off (the stability study), the same step resolves.
        let unguarded = NumericsSpec {
            dt_guard: false,
            ..long
        };
        assert!(resolve(&unguarded, &material, &pair()).is_ok());
        let bad_overlap = NumericsSpec {
            max_overlap: 1.5,
            ..NumericsSpec::default()
        };
        let e = resolve(&bad_overlap, &material, &pair())
            .unwrap_err()
            .to_string();
        assert!(e.contains("max_overlap"), "{e}");
    }

    #[test]
    fn the_parallel_path_needs_both_the_grain_count_and_the_threads() {
        let material = Material::default();
        let p = pair();
        let by_count = |threshold: u32, threads: u32| {
            let n = NumericsSpec {
                parallel_threshold: threshold,
                parallel_min_threads: threads,
                ..NumericsSpec::default()
            };
            resolve(&n, &material, &p).unwrap().parallel
        };
        assert!(!by_count(3, 1), "2 grains are below a threshold of 3");
        assert!(by_count(2, 1));
        let pool = rayon::current_num_threads() as u32;
        assert!(
            !by_count(2, pool + 1),
            "more threads asked than the pool has"
        );
    }
}
