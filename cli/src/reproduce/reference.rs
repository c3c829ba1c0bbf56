//! The run from above of a layer case (`Case::steady_state_reference_plan`): the case started
//! flowing faster than steady (`start_speed`), whose mean speed over the end of the run is the
//! reference its run from rest must agree with before its quick steady state counts as steady
//! (`grains::cg::bracket`; `--make-steady`). The reference comes from the mean speeds sampled
//! in process, the very numbers its series.csv holds.
//!
//! Not used for the paper profile's replicas: each lays its own bumpy base and has its own
//! steady speed, so one run from above per case is no reference for the others
//! (docs/performance.md, "One reference per case is not enough").

use crate::error::{CliError, CliResult};
use crate::runner::observers::{Flow, Observer};
use crate::runner::{self, RunPlan};
use grains::cg::bracket::{FromAbove, Reference};
use grains::reproduce::plan::ReferencePlan;
use grains::reproduce::{Case, Profile};
use grains::World;
use std::path::Path;

/// |mean velocity| of the mobile grains every `stride` steps (the rows `--series-every` writes,
/// without the first).
struct SpeedSamples {
    stride: u64,
    samples: Vec<f64>,
}

impl Observer for SpeedSamples {
    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        if world.step.is_multiple_of(self.stride) {
            // The steady detector's mean speed; the same bits as sqrt(vx² + vy²) of the
            // series row's mean_vx and mean_vy (the test reads them back).
            self.samples.push(world.particles.mean_velocity().length());
        }
        Ok(Flow::Continue)
    }
}

/// Runs `case`'s run from above into `dir` (from the start: a rerun makes it over), with
/// DIR/series.csv (one row per sample: the quick states' manifests name the command).
pub fn run_from_above(
    case: &Case,
    profile: Profile,
    plan: &ReferencePlan,
    dir: &Path,
    checkpoint_every: f64,
    rerun_hint: &str,
) -> CliResult<FromAbove> {
    let mut spec = case.spec(profile)?;
    spec.set("start_speed", &plan.start_speed.to_string())?;
    let label = format!("{} from above", case.name);
    let mut world = spec.build()?;
    let stride = ((plan.sample_every / world.dt()).round() as u64).max(1);
    let run = RunPlan {
        files: runner::RunFiles {
            label: label.clone(),
            ..Default::default()
        },
        series_stride: stride,
        ..RunPlan::bare(
            (plan.time / world.dt()).round() as u64,
            dir.to_path_buf(),
            label.clone(),
            checkpoint_every,
            rerun_hint,
        )
    };
    let mut recorder = SpeedSamples {
        stride,
        samples: Vec::new(),
    };
    runner::drive(&spec, &mut world, &run, None, &mut [&mut recorder]).map_err(|e| match e {
        e @ CliError::Interrupted { .. } => e,
        e => CliError::Failure(format!("{label}: {e}")),
    })?;
    Reference::from_above(&recorder.samples, plan.span, plan.blocks)
        .map_err(|e| CliError::Failure(format!("{label}: no reference: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains::reproduce::plan;

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("grains-above-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    /// The tiny profile's incline (300 grains) and a run from above of 3 time units, its
    /// reference over the last 1.2 (12 samples) in 6 blocks.
    fn tiny_layer() -> (Case, ReferencePlan) {
        let case = plan::cases(Profile::Tiny)
            .into_iter()
            .find(|c| c.name == "incline-19.5")
            .expect("a tiny layer");
        let plan = ReferencePlan {
            start_speed: 5.0,
            time: 3.0,
            span: 12,
            blocks: 6,
            sample_every: 0.1,
        };
        (case, plan)
    }

    /// |mean velocity| of every row of a series.csv after the first.
    fn series_speeds(path: &Path) -> Vec<f64> {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (ix, iy) = (col("mean_vx"), col("mean_vy"));
        lines
            .skip(1)
            .map(|l| {
                let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
                (f[ix] * f[ix] + f[iy] * f[iy]).sqrt()
            })
            .collect()
    }

    /// The reference is the series' numbers to the last bit (what the quick manifests' commands
    /// write and a user reads back).
    #[test]
    fn a_run_from_above_gives_the_reference_its_series_gives() {
        let (case, plan) = tiny_layer();
        let dir = tmp("whole");
        let above = run_from_above(&case, Profile::Tiny, &plan, &dir, 60.0, "-").unwrap();
        let speeds = series_speeds(&dir.join("series.csv"));
        assert!(speeds.len() >= 2 * plan.span, "{} samples", speeds.len());
        let from_series = Reference::from_above(&speeds, plan.span, plan.blocks).unwrap();
        assert_eq!(above, from_series);
        let _ = std::fs::remove_dir_all(dir);
    }
}
