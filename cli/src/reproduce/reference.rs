//! The run from above of a layer case (`Case::replica_reference_plan`): the case started flowing faster
//! than steady (`start_speed`), whose mean speed over the end of the run is the reference its
//! flow from rest must agree with before it counts as steady (`grains::cg::bracket`). Under
//! the paper profile it runs once per prepared layer case, in DIR/cases/NAME/reference/, before
//! the replicas (each shard makes the same bits, or takes a reference.json copied there);
//! `--make-steady` runs it for each quick layer state. Resumable: the run driver checkpoints
//! state.ckpt with the mean-speed samples so far (attachment `speed-samples`), and a rerun goes
//! on from it; reference.json records the result with the plan and spec it was made for, the
//! numbers as their bits (JSON's decimal floats need not read back to the same bits).

use crate::error::{CliError, CliResult};
use crate::files;
use crate::runner::observers::{Flow, Observer};
use crate::runner::{self, RunPlan};
use grains::cg::bracket::{FromAbove, Reference};
use grains::reproduce::plan::ReferencePlan;
use grains::reproduce::{Case, Profile};
use grains::{SceneSpec, World};
use serde::{Deserialize, Serialize};
use std::path::Path;

const ATTACHMENT: &str = "speed-samples";

/// |mean velocity| of the mobile grains every `stride` steps (the rows `--series-every` writes,
/// without the first), carried in checkpoints (little-endian f64s) so a resumed run keeps
/// every sample.
struct SpeedSamples {
    stride: u64,
    samples: Vec<f64>,
}

/// The mean speed a series row gives (`series_row`'s mean_vx and mean_vy, in the same
/// operations as the series read back: the reference is the same bits either way).
fn mean_speed(world: &World) -> f64 {
    let v = world.particles.mean_velocity();
    (v.x * v.x + v.y * v.y).sqrt()
}

impl Observer for SpeedSamples {
    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        if world.step.is_multiple_of(self.stride) {
            self.samples.push(mean_speed(world));
        }
        Ok(Flow::Continue)
    }

    fn attachment(&self) -> Option<(String, Vec<u8>)> {
        let bytes = self.samples.iter().flat_map(|x| x.to_le_bytes()).collect();
        Some((ATTACHMENT.to_string(), bytes))
    }
}

/// What reference.json holds: what the run was made for (`made_for`, every value in Rust's
/// round-trip notation), the result as f64 bits, and the same numbers readable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Made {
    made_for: String,
    bits: [u64; 3],
    speed: f64,
    error: f64,
    drift: f64,
}

impl Made {
    fn of(spec: &SceneSpec, plan: &ReferencePlan, above: &FromAbove) -> Made {
        let r = above.reference;
        Made {
            made_for: made_for(spec, plan),
            bits: [r.speed.to_bits(), r.error.to_bits(), above.drift.to_bits()],
            speed: r.speed,
            error: r.error,
            drift: above.drift,
        }
    }

    fn result(&self) -> FromAbove {
        let [speed, error, drift] = self.bits.map(f64::from_bits);
        FromAbove {
            reference: Reference { speed, error },
            drift,
        }
    }
}

/// The run's identity: its spec's digest and its plan.
fn made_for(spec: &SceneSpec, plan: &ReferencePlan) -> String {
    format!(
        "spec {} start_speed {:?} time {:?} span {} blocks {} sample_every {:?}",
        grains::cg::accumulator::spec_digest(&spec.identity_toml()),
        plan.start_speed,
        plan.time,
        plan.span,
        plan.blocks,
        plan.sample_every
    )
}

/// The spec of `case`'s run from above under `profile`.
pub fn spec_from_above(
    case: &Case,
    profile: Profile,
    plan: &ReferencePlan,
) -> CliResult<SceneSpec> {
    let mut spec = case.spec(profile)?;
    spec.set("start_speed", &plan.start_speed.to_string())?;
    Ok(spec)
}

/// Runs (or resumes, from `dir`/state.ckpt) `case`'s run from above into `dir`; with
/// `series`, DIR/series.csv too (one row per sample: the quick states' manifests name it).
pub fn run_from_above(
    case: &Case,
    profile: Profile,
    plan: &ReferencePlan,
    dir: &Path,
    checkpoint_every: f64,
    series: bool,
    rerun_hint: &str,
) -> CliResult<FromAbove> {
    let spec = spec_from_above(case, profile, plan)?;
    let label = format!("{} from above", case.name);
    let mut world = spec.build()?;
    let stride = ((plan.sample_every / world.dt()).round() as u64).max(1);
    let total = (plan.time / world.dt()).round() as u64;
    // Without a series to continue, a run in progress goes on (a series would start over),
    // if its samples are this plan's: one every `stride` steps so far, and no further along.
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
            let w = World::restore(&ck).ok()?;
            (w.step <= total && samples.len() as u64 == w.step / stride).then_some((w, samples))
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
            total.saturating_sub(world.step),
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
    Reference::from_above(&recorder.samples, plan.span, plan.blocks)
        .map_err(|e| CliError::Failure(format!("{label}: no reference: {e}")))
}

/// The reference of a prepared layer case (made, resumed or reused from `case_dir/reference/`).
pub fn ensure(
    case: &Case,
    profile: Profile,
    plan: &ReferencePlan,
    case_dir: &Path,
    checkpoint_every: f64,
) -> CliResult<FromAbove> {
    if let Some(above) = existing(case, profile, plan, case_dir)? {
        eprintln!("{}: reference made before, kept", case.name);
        return Ok(above);
    }
    let dir = case_dir.join("reference");
    let done = dir.join("reference.json");
    if done.exists() {
        eprintln!(
            "{}: {} was made for other settings: making the reference anew",
            case.name,
            done.display()
        );
    }
    let above = run_from_above(
        case,
        profile,
        plan,
        &dir,
        checkpoint_every,
        false,
        "rerun the same `grains reproduce` command: it resumes each case",
    )?;
    let spec = spec_from_above(case, profile, plan)?;
    let text = serde_json::to_string_pretty(&Made::of(&spec, plan, &above)).expect("serialises");
    files::write_atomic(&done, (text + "\n").as_bytes())?;
    eprintln!(
        "{}: from above at start speed {}: mean speed {:.4} ± {:.4}, drift {:+.2} %{}",
        case.name,
        plan.start_speed,
        above.reference.speed,
        above.reference.error,
        100.0 * above.drift,
        if above.rose() {
            " (it rose: the two runs may not bracket the steady speed)"
        } else {
            ""
        }
    );
    Ok(above)
}

/// A finished reference of `case` in `case_dir` made for these settings, if there is one
/// (what `--analyse-only` reads).
pub fn existing(
    case: &Case,
    profile: Profile,
    plan: &ReferencePlan,
    case_dir: &Path,
) -> CliResult<Option<FromAbove>> {
    let spec = spec_from_above(case, profile, plan)?;
    let path = case_dir.join("reference").join("reference.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None);
    };
    Ok(serde_json::from_str::<Made>(&text)
        .ok()
        .filter(|m| m.made_for == made_for(&spec, plan))
        .map(|m| m.result()))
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

    fn tiny_layer() -> (Case, ReferencePlan) {
        let case = plan::cases(Profile::Tiny)
            .into_iter()
            .find(|c| c.name == "incline-19.5")
            .expect("a tiny layer");
        let plan = case
            .replica_reference_plan(Profile::Tiny)
            .expect("a reference");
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
    /// write), and a run from above stopped half way and run on from its checkpoint gives the
    /// reference of one that never stopped.
    #[test]
    fn a_run_from_above_gives_its_series_reference_and_the_same_one_when_resumed() {
        let (case, plan) = tiny_layer();
        let whole = tmp("whole");
        let above = run_from_above(&case, Profile::Tiny, &plan, &whole, 60.0, true, "-").unwrap();
        let speeds = series_speeds(&whole.join("series.csv"));
        assert!(speeds.len() >= 2 * plan.span, "{} samples", speeds.len());
        let from_series = Reference::from_above(&speeds, plan.span, plan.blocks).unwrap();
        assert_eq!(above, from_series);
        let parted = tmp("parted");
        let half = ReferencePlan {
            time: 0.5 * plan.time,
            ..plan
        };
        // Too short for two spans: no reference yet, but its state and samples are kept.
        assert!(run_from_above(&case, Profile::Tiny, &half, &parted, 60.0, false, "-").is_err());
        let again = run_from_above(&case, Profile::Tiny, &plan, &parted, 60.0, false, "-").unwrap();
        assert_eq!(again, above);
        for d in [whole, parted] {
            let _ = std::fs::remove_dir_all(d);
        }
    }

    /// reference.json gives back the very bits of the reference it was written with, also for
    /// numbers whose shortest decimal form a JSON reader may round off by one bit.
    #[test]
    fn a_stored_reference_reads_back_to_the_bit_and_only_for_its_own_plan() {
        let (case, plan) = tiny_layer();
        let dir = tmp("stored");
        let above = FromAbove {
            reference: Reference {
                speed: 0.09144338512092887,
                error: 1.0 / 3.0,
            },
            drift: -0.1 - 0.2,
        };
        let spec = spec_from_above(&case, Profile::Tiny, &plan).unwrap();
        let text = serde_json::to_string_pretty(&Made::of(&spec, &plan, &above)).unwrap();
        std::fs::create_dir_all(dir.join("reference")).unwrap();
        std::fs::write(dir.join("reference/reference.json"), text).unwrap();
        let back = existing(&case, Profile::Tiny, &plan, &dir).unwrap();
        assert_eq!(back, Some(above));
        let other = ReferencePlan {
            start_speed: plan.start_speed + 1.0,
            ..plan
        };
        assert_eq!(existing(&case, Profile::Tiny, &other, &dir).unwrap(), None);
        let _ = std::fs::remove_dir_all(dir);
    }
}
