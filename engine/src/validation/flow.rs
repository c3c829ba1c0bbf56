//! Steady-flow observables of an incline state under given numerics: re-equilibrate, then
//! average with the coarse-graining (time blocks give the errors) and report the bulk mean
//! velocity, φ and μ (cells 5 d above the base to 10 d below the surface).

use crate::cg::averaging::{Averaging, AveragingPlan};
use crate::cg::fields::{Fields, F};
use crate::cg::filters::{keep_mask, FilterOptions};
use crate::error::EngineError;
use crate::scene::SceneSpec;
use crate::world::World;

/// A bulk value and its standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    /// The mean over the kept cells.
    pub value: f64,
    /// Its error (the cells' errors averaged: added linearly, an upper bound).
    pub error: f64,
}

/// Bulk steady-flow observables of an incline run, and what they cost.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlowMetrics {
    /// Bulk mean x velocity, in sqrt(g d).
    pub velocity: Estimate,
    /// Bulk area fraction φ.
    pub phi: Estimate,
    /// Bulk stress ratio μ.
    pub mu: Estimate,
    /// Bulk inertial number I.
    pub inertial: Estimate,
    /// Bulk fluidity f.
    pub fluidity: Estimate,
    /// Steps run (settling and averaging).
    pub steps: u64,
    /// Steps × mobile grains: the work, for cost comparisons.
    pub particle_steps: f64,
}

/// Mean of field `f` over the kept cells, with the mean error (errors added linearly).
pub fn bulk(fields: &Fields, keep: &[bool], f: F) -> Estimate {
    let cells: Vec<usize> = (0..keep.len())
        .filter(|&c| keep[c] && fields.get(c, f).is_finite())
        .collect();
    let n = cells.len().max(1) as f64;
    let value = cells.iter().map(|&c| fields.get(c, f)).sum::<f64>() / n;
    // Cells of one run are correlated through the shared time blocks: add errors linearly
    // (an upper bound) rather than in quadrature.
    let error = cells
        .iter()
        .map(|&c| fields.err(c, f))
        .filter(|e| e.is_finite())
        .sum::<f64>()
        / n;
    Estimate { value, error }
}

/// Runs `world` for `settle + average` time units and measures the bulk observables.
pub fn incline_metrics(
    spec: &SceneSpec,
    mut world: World,
    settle: f64,
    average: f64,
    sample_every: f64,
) -> Result<FlowMetrics, EngineError> {
    let plan = AveragingPlan {
        settle_time: settle,
        average_time: average,
        sample_every,
        cg_width: 1.0,
        kernel: crate::cg::kernel::KernelShape::Box,
        spacing: None,
        time_blocks: 5,
        steady: None,
        steady_reference: None,
    };
    let mut avg = Averaging::new(spec, &world, &plan)?;
    let start = world.step;
    let steps = avg.remaining_steps(&world);
    avg.run(&mut world, steps)?;
    let fields = Fields::from_accumulator(&avg.acc, world.material.density);
    let opts = FilterOptions {
        boundary_distance: Some(5.0),
        surface_distance: Some(10.0),
        max_relative_error: None,
    };
    let keep = keep_mask(&fields, spec, &opts);
    if !keep.iter().any(|&k| k) {
        return Err(EngineError::Analysis(
            "no bulk cells left after the filters".into(),
        ));
    }
    let done = world.step - start;
    Ok(FlowMetrics {
        velocity: bulk(&fields, &keep, F::Vx),
        phi: bulk(&fields, &keep, F::Phi),
        mu: bulk(&fields, &keep, F::Mu),
        inertial: bulk(&fields, &keep, F::Inertial),
        fluidity: bulk(&fields, &keep, F::Fluidity),
        steps: done,
        particle_steps: done as f64 * world.particles.n_mobile as f64,
    })
}
