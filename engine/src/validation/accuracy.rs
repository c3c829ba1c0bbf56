//! The accuracy sweep's analysis: the settings (scheme × k_n × t_c/dt, the reference first),
//! each setting's kernel errors (one binary collision, an elastic gas), its steady-flow
//! observables against the reference's with the within-noise verdict, and the Pareto front of
//! error against cost. Pure: the CLI times each setting's flow run (the engine keeps no clock)
//! and writes the table and the chart.

use super::flow::FlowMetrics;
use super::{collision, gas};
use crate::error::EngineError;
use crate::integrator::Scheme;
use crate::scene::SceneSpec;
use crate::scene::Setting as Param;

/// One point of the accuracy sweep: scheme, stiffness and step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    /// The integration scheme.
    pub scheme: Scheme,
    /// Normal stiffness k_n, in m g / d.
    pub kn: f64,
    /// t_c / dt.
    pub ratio: f64,
}

/// The engine's default numerics (the paper's).
pub const DEFAULT: Setting = Setting {
    scheme: Scheme::VelocityVerlet,
    kn: 1.0e6,
    ratio: 50.0,
};

/// What every setting is compared with: the paper's stiffness at a 4 times shorter step.
pub const REFERENCE: Setting = Setting {
    scheme: Scheme::VelocityVerlet,
    kn: 1.0e6,
    ratio: 200.0,
};

impl Setting {
    /// `base` with this setting's scheme, stiffness and step, the dt guard off (the sweep
    /// looks for failures: the faults, not the guard, say where they are).
    pub fn spec(&self, base: &SceneSpec) -> Result<SceneSpec, EngineError> {
        let mut s = base.clone();
        s.apply(Param::Scheme(self.scheme))?;
        s.apply(Param::Kn(self.kn))?;
        s.apply(Param::Dt(0.0))?;
        s.apply(Param::DtOverTc(1.0 / self.ratio))?;
        s.apply(Param::DtGuard(false))?;
        Ok(s)
    }
}

/// The reference first, then every scheme × kn × t_c/dt of the sweep (two with `quick`).
pub fn settings(quick: bool) -> Vec<Setting> {
    let (kns, ratios): (Vec<f64>, Vec<f64>) = if quick {
        (vec![1.0e6], vec![20.0, 50.0])
    } else {
        (
            vec![1.0e4, 1.0e5, 1.0e6],
            vec![5.0, 10.0, 20.0, 50.0, 100.0, 200.0],
        )
    };
    let mut settings = vec![REFERENCE];
    for scheme in Scheme::ALL {
        for &kn in &kns {
            for &ratio in &ratios {
                let s = Setting { scheme, kn, ratio };
                if s != REFERENCE {
                    settings.push(s);
                }
            }
        }
    }
    settings
}

/// A setting's errors on the analytic tests (NaN where a test could not run).
#[derive(Clone, Copy, Debug)]
pub struct KernelErrors {
    /// |e − e_exact| / e_exact of a head-on collision of two grains.
    pub restitution: f64,
    /// |t_c − t_c,exact| / t_c,exact of the same collision.
    pub contact_time: f64,
    /// Worst relative energy drift of an elastic gas, per time unit.
    pub gas_per_time: f64,
}

/// The setting's errors on the analytic tests (a head-on collision, an elastic gas) for the
/// numerics of `spec`.
pub fn kernel_errors(spec: &SceneSpec) -> KernelErrors {
    let mut k = KernelErrors {
        restitution: f64::NAN,
        contact_time: f64::NAN,
        gas_per_time: f64::NAN,
    };
    if let Ok(c) = collision::disk_disk(spec, 1.0, 0.5) {
        let (tc, e) = collision::exact(spec, c.m_eff);
        k.restitution = (c.restitution - e).abs() / e;
        k.contact_time = (c.contact_time - tc).abs() / tc;
    }
    if let Ok(mut g) = gas::elastic_gas(spec) {
        if let Ok(err) = gas::worst_energy_error(&mut g, 2.0) {
            k.gas_per_time = err / 2.0;
        }
    }
    k
}

/// A setting's steady flow against the reference's.
#[derive(Clone, Copy, Debug)]
pub struct FlowComparison {
    /// Relative error of the bulk flow velocity.
    pub velocity_rel: f64,
    /// Absolute errors of φ and μ.
    pub phi_abs: f64,
    /// Absolute error of μ.
    pub mu_abs: f64,
    /// Relative errors of I and f.
    pub inertial_rel: f64,
    /// Relative error of f.
    pub fluidity_rel: f64,
    /// Every difference within twice the combined noise of the two runs.
    pub within_noise: bool,
}

/// `f` against `reference`: the errors and whether every difference is within twice the
/// combined noise.
pub fn compare(f: &FlowMetrics, reference: &FlowMetrics) -> FlowComparison {
    let noise = |a: f64, b: f64| 2.0 * (a * a + b * b).sqrt();
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let velocity_rel =
        (f.velocity.value - reference.velocity.value).abs() / reference.velocity.value.abs();
    let phi_abs = (f.phi.value - reference.phi.value).abs();
    let mu_abs = (f.mu.value - reference.mu.value).abs();
    let within_noise = (f.velocity.value - reference.velocity.value).abs()
        <= noise(f.velocity.error, reference.velocity.error)
        && phi_abs <= noise(f.phi.error, reference.phi.error)
        && mu_abs <= noise(f.mu.error, reference.mu.error)
        && (f.inertial.value - reference.inertial.value).abs()
            <= noise(f.inertial.error, reference.inertial.error)
        && (f.fluidity.value - reference.fluidity.value).abs()
            <= noise(f.fluidity.error, reference.fluidity.error);
    FlowComparison {
        velocity_rel,
        phi_abs,
        mu_abs,
        inertial_rel: rel(f.inertial.value, reference.inertial.value),
        fluidity_rel: rel(f.fluidity.value, reference.fluidity.value),
        within_noise,
    }
}

/// The points (cost, error) no other point beats on both, sorted by cost.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut front: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|a| !points.iter().any(|b| b.0 < a.0 && b.1 < a.1))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    front
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::flow::Estimate;

    fn flow(v: f64, dv: f64) -> FlowMetrics {
        let e = |value: f64, error: f64| Estimate { value, error };
        FlowMetrics {
            velocity: e(v, dv),
            phi: e(0.8, 0.001),
            mu: e(0.35, 0.005),
            inertial: e(0.1, 0.002),
            fluidity: e(2.0, 0.05),
            steps: 0,
            particle_steps: 0.0,
        }
    }

    #[test]
    fn a_flow_within_twice_the_combined_noise_agrees_and_one_beyond_does_not() {
        let reference = flow(10.0, 0.1);
        // 2 sqrt(0.1² + 0.1²) = 0.283: 0.25 away is within, 0.35 is not.
        assert!(compare(&flow(10.25, 0.1), &reference).within_noise);
        let off = compare(&flow(10.35, 0.1), &reference);
        assert!(!off.within_noise);
        assert!((off.velocity_rel - 0.035).abs() < 1e-12);
    }

    #[test]
    fn the_pareto_front_keeps_only_the_unbeaten_points() {
        let pts = [(1.0, 0.5), (2.0, 0.1), (3.0, 0.2), (0.5, 0.9), (2.5, 0.05)];
        assert_eq!(
            pareto_front(&pts),
            vec![(0.5, 0.9), (1.0, 0.5), (2.0, 0.1), (2.5, 0.05)]
        );
    }

    #[test]
    fn the_sweep_starts_with_the_reference_and_lists_it_once() {
        let s = settings(false);
        assert_eq!(s[0], REFERENCE);
        assert_eq!(s.iter().filter(|x| **x == REFERENCE).count(), 1);
        assert_eq!(s.len(), Scheme::ALL.len() * 3 * 6);
        assert!(s.contains(&DEFAULT));
    }
}
