//! The run from above of a layer case (`ReferencePlan`): the case started flowing faster than
//! steady (`start_speed`), whose mean speed over the end of the run is the reference its run
//! from rest must agree with before it counts as steady (`grains::cg::bracket`). `--make-steady`
//! runs it for each quick layer state (with a series, from the start); the paper profile runs it
//! for each branched layer case's mother, in DIR/cases/NAME/mother/above/ (no series,
//! resumable: the run driver checkpoints state.ckpt with the mean-speed samples so far,
//! attachment `speed-samples`, and a rerun goes on from it; a finished run gives its reference
//! again without a step). The reference comes from the mean speeds sampled in process, the
//! very numbers a series.csv holds.
//!
//! Valid for a case whose runs share one bumpy base (`base_seed`): replicas on their own bases
//! have their own steady speeds, so one run from above is no reference for them
//! (docs/history.md, "One reference per case is not enough").

use crate::error::{CliError, CliResult};
use crate::files;
use crate::runner::observers::{Flow, Observer, Output};
use crate::runner::{self, RunPlan};
use grains::cg::bracket::{FromAbove, Reference};
use grains::scene::Setting;
use grains::World;
use grains_study::reproduce::plan::ReferencePlan;
use grains_study::reproduce::{Case, Profile};
use std::path::Path;

const ATTACHMENT: &str = "speed-samples";

/// |mean velocity| of the mobile grains every `stride` steps (the rows `--series-every` writes,
/// without the first), carried in checkpoints (little-endian f64s) so a resumed run keeps
/// every sample.
struct SpeedSamples {
    stride: u64,
    samples: Vec<f64>,
}

impl Observer<CliError> for SpeedSamples {
    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        if world.step_number().is_multiple_of(self.stride) {
            // The steady detector's mean speed; the same bits as sqrt(vx² + vy²) of the
            // series row's mean_vx and mean_vy (the test reads them back).
            self.samples
                .push(world.particles().mean_velocity().length());
        }
        Ok(Flow::Continue)
    }

    fn attachment(&self) -> Option<(String, Vec<u8>)> {
        let bytes = self.samples.iter().flat_map(|x| x.to_le_bytes()).collect();
        Some((ATTACHMENT.to_string(), bytes))
    }
}

impl Output for SpeedSamples {}

/// Runs `case`'s run from above into `dir`. With `series`, DIR/series.csv too (one row per
/// sample: the quick states' manifests name the command), from the start; without, a run of
/// this plan in progress in `dir` goes on from its checkpoint.
pub fn run_from_above(
    case: &Case,
    profile: Profile,
    plan: &ReferencePlan,
    dir: &Path,
    checkpoint_every: f64,
    series: bool,
    rerun_hint: &str,
) -> CliResult<FromAbove> {
    let mut spec = case.spec(profile)?;
    spec.apply(Setting::StartSpeed(plan.start_speed))?;
    let label = format!("{} from above", case.name);
    let mut world = spec.build()?;
    let stride = ((plan.sample_every / world.dt()).round() as u64).max(1);
    let total = (plan.time / world.dt()).round() as u64;
    // Its samples must be this plan's: one every `stride` steps so far, and no further along.
    let running = (!series)
        .then(|| files::read_checkpoint(&dir.join("state.ckpt")).ok())
        .flatten()
        .filter(|ck| ck.spec.same_identity(&spec))
        .and_then(|ck| {
            let bytes = ck.attachment(ATTACHMENT)?;
            (bytes.len() % 8 == 0).then_some(())?;
            let samples: Vec<f64> = bytes
                .chunks_exact(8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
                .collect();
            // Speeds no run samples (a resealed file's): start the run over.
            samples
                .iter()
                .all(|x| x.is_finite() && (0.0..=grains::particles::MAX_SPEED).contains(x))
                .then_some(())?;
            let w = World::restore(&ck).ok()?;
            (w.step_number() <= total && samples.len() as u64 == w.step_number() / stride)
                .then_some((w, samples))
        });
    let samples = match running {
        Some((w, samples)) => {
            eprintln!("{label}: resumed at t = {:.1}", w.time());
            world = w;
            samples
        }
        None => Vec::new(),
    };
    let run = RunPlan {
        files: runner::RunFiles {
            label: label.clone(),
            ..Default::default()
        },
        series_stride: if series { stride } else { 0 },
        ..RunPlan::bare(
            total.saturating_sub(world.step_number()),
            dir.to_path_buf(),
            label.clone(),
            checkpoint_every,
            rerun_hint,
        )
    };
    let mut recorder = SpeedSamples { stride, samples };
    runner::drive(&spec, &mut world, &run, None, &mut [&mut recorder]).map_err(|e| match e {
        e @ CliError::Interrupted { .. } => e,
        e => CliError::Failure(format!("{label}: {e}")),
    })?;
    let above = Reference::from_above(&recorder.samples, plan.span, plan.blocks)
        .map_err(|e| CliError::Failure(format!("{label}: no reference: {e}")))?;
    eprintln!(
        "{}: from above at start speed {}: mean speed {:.4} ± {:.4}, drift {:+.2} %",
        case.name,
        plan.start_speed,
        above.reference.speed,
        above.reference.error,
        100.0 * above.drift
    );
    Ok(above)
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains_study::reproduce::plan;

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
        let above = run_from_above(&case, Profile::Tiny, &plan, &dir, 60.0, true, "-").unwrap();
        let speeds = series_speeds(&dir.join("series.csv"));
        assert!(speeds.len() >= 2 * plan.span, "{} samples", speeds.len());
        let from_series = Reference::from_above(&speeds, plan.span, plan.blocks).unwrap();
        assert_eq!(above, from_series);
        // Stopped half way and run on from its checkpoint, it gives the same reference; run
        // again once finished, it gives it without a step.
        let parted = tmp("parted");
        let half = ReferencePlan {
            time: 0.5 * plan.time,
            ..plan
        };
        // Too short for two spans: no reference yet, but its state and samples are kept.
        assert!(run_from_above(&case, Profile::Tiny, &half, &parted, 60.0, false, "-").is_err());
        let again = run_from_above(&case, Profile::Tiny, &plan, &parted, 60.0, false, "-").unwrap();
        assert_eq!(again, above);
        let finished = std::fs::read(parted.join("state.ckpt")).unwrap();
        let once_more =
            run_from_above(&case, Profile::Tiny, &plan, &parted, 60.0, false, "-").unwrap();
        assert_eq!(once_more, above);
        assert_eq!(std::fs::read(parted.join("state.ckpt")).unwrap(), finished);
        for d in [dir, parted] {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}
