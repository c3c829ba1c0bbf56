//! The one step loop of the program (`run`, `resume`, every `ensemble` replica, every
//! `reproduce` case and `--make-steady`): averaging and steady-state detection as observers of
//! each step, series and frames on their strides, periodic checkpoints (so a kill loses at most
//! one interval), SIGINT/SIGTERM (a checkpoint, then how to continue), progress, and one fault
//! policy (the last good state is written before the error is reported).

pub mod observers;
mod progress;
pub mod replicas;

use crate::error::{CliError, CliResult};
use crate::files;
use crate::manifest;
use grains::cg::bracket::Reference;
use grains::cg::steady::{SteadyCriterion, SteadyDetector};
use grains::cg::Averaging;
use grains::checkpoint::Checkpoint;
use grains::observe::{start_observed, step_observed, StepError};
use grains::{SceneSpec, World, WorldState};
use observers::{
    AveragingObserver, Dump, Flow, Frames, Observer, Output, ReferenceAttachment, Series,
    SteadyWatch,
};
use progress::Progress;
pub use progress::{eta, log_every, set_log_every};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where a run's files go: a run's own DIR (`RunFiles::default()`: state.ckpt, cg.acc and
/// manifest.json), or a replica's two files in an ensemble's shared replicas/ folder.
#[derive(Clone, Debug)]
pub struct RunFiles {
    pub checkpoint: String,
    pub accumulator: String,
    /// Write DIR/manifest.json (run-level facts; replicas have their shard's manifest).
    pub manifest: bool,
    /// Write the checkpoint at the end too (a finished replica keeps only its accumulator).
    pub end_checkpoint: bool,
    /// What the progress lines off a terminal call this run (a case's name, or `run`).
    pub label: String,
}

impl Default for RunFiles {
    fn default() -> Self {
        RunFiles {
            checkpoint: "state.ckpt".into(),
            accumulator: "cg.acc".into(),
            manifest: true,
            end_checkpoint: true,
            label: "run".into(),
        }
    }
}

/// A progress observer that replaces the run's own bar or log lines (an ensemble's shared
/// display): called after every chunk with the steps just done and the world.
pub type ProgressHook<'a> = &'a (dyn Fn(u64, &World) + Sync);

pub struct RunPlan<'a> {
    pub steps: u64,
    pub out: PathBuf,
    pub files: RunFiles,
    pub progress: Option<ProgressHook<'a>>,
    /// Wall seconds between periodic checkpoints.
    pub checkpoint_every: f64,
    /// Write DIR/series.csv with one row every this many steps (0 = no series).
    pub series_stride: u64,
    /// Stop as soon as the flow meets this steady-state criterion (`steps` is then the most
    /// the run may take; not meeting it by then is a failure, after the state is written).
    pub until_steady: Option<SteadyCriterion>,
    /// The detector a resumed checkpoint carried (its windows so far), if any.
    pub steady_restored: Option<SteadyDetector>,
    /// The same case's mean speed approached from the other side: steady also needs agreement
    /// with it (`grains::cg::bracket`).
    pub steady_reference: Option<Reference>,
    /// Write DIR/frames/frame-STEP.png every this many steps (0 = none): an animation's frames.
    pub frame_stride: u64,
    /// The frames' colour scale (speed at the top of the ramp); None: DIR/frames/view.json's,
    /// or the first frame's maximum speed rounded up (then kept in view.json).
    pub frame_speed_max: Option<f64>,
    /// The per-particle dump series (`--dump`), if asked for.
    pub dump: Option<crate::dump::Dumper>,
    /// End the run as soon as the averaging window is complete (`steps` is then an upper
    /// bound: with steady-state detection the window's end is known only once it starts).
    pub stop_after_averaging: bool,
    /// How to continue after an interruption, when it is not `grains resume` (e.g. rerun the
    /// same `reproduce` command).
    pub rerun_hint: Option<String>,
}

impl<'a> RunPlan<'a> {
    /// A run of `steps` into `out` with none of the plan's own observers (a study brings its
    /// recorder to `drive`): DIR/state.ckpt every `checkpoint_every` wall seconds and at the
    /// end, no manifest; `rerun_hint` says how to continue after an interruption.
    pub fn bare(
        steps: u64,
        out: PathBuf,
        label: String,
        checkpoint_every: f64,
        rerun_hint: &str,
    ) -> RunPlan<'a> {
        RunPlan {
            steps,
            out,
            files: RunFiles {
                manifest: false,
                label,
                ..RunFiles::default()
            },
            progress: None,
            checkpoint_every,
            series_stride: 0,
            until_steady: None,
            steady_restored: None,
            steady_reference: None,
            frame_stride: 0,
            frame_speed_max: None,
            dump: None,
            stop_after_averaging: false,
            rerun_hint: Some(rerun_hint.into()),
        }
    }
}

/// Steps the world, writing DIR/state.ckpt and DIR/manifest.json at the end (and on faults);
/// with an averaging schedule, samples after every step, carries the accumulator in every
/// checkpoint, and writes DIR/cg.acc at the end.
pub fn run(
    spec: &SceneSpec,
    world: &mut World,
    plan: &RunPlan,
    averaging: Option<Averaging>,
) -> CliResult<()> {
    drive(spec, world, plan, averaging, &mut [])
}

/// The observers a plan asks for, in the order they see each step.
fn plan_observers<'a>(
    spec: &'a SceneSpec,
    world: &World,
    plan: &'a RunPlan,
    averaging: Option<Averaging>,
) -> CliResult<Vec<Box<dyn Output + 'a>>> {
    let mut list: Vec<Box<dyn Output + 'a>> = Vec::new();
    if let Some(averaging) = averaging {
        list.push(Box::new(AveragingObserver {
            averaging,
            stop_when_done: plan.stop_after_averaging,
            path: plan.out.join(&plan.files.accumulator),
            file: plan.files.accumulator.clone(),
        }));
    }
    if plan.series_stride > 0 {
        list.push(Box::new(Series::new(&plan.out, plan.series_stride, world)));
    }
    if plan.frame_stride > 0 {
        list.push(Box::new(Frames {
            stride: plan.frame_stride,
            out: plan.out.clone(),
            spec,
            speed_max: plan.frame_speed_max,
        }));
    }
    if let Some(d) = &plan.dump {
        list.push(Box::new(Dump(d)));
    }
    if let Some(c) = &plan.until_steady {
        let restored = plan.steady_restored.clone();
        list.push(Box::new(SteadyWatch::new(
            c,
            restored,
            plan.steady_reference,
            world,
            plan.steps,
        )?));
        if let Some(r) = plan.steady_reference {
            list.push(Box::new(ReferenceAttachment(r)));
        }
    }
    Ok(list)
}

/// Everything the run's next step reads besides the world: each observer's attachment.
fn attachments(observers: &[&mut dyn Output]) -> Vec<(String, Vec<u8>)> {
    observers.iter().filter_map(|o| o.attachment()).collect()
}

fn flush(observers: &[&mut dyn Output]) -> CliResult<()> {
    observers.iter().try_for_each(|o| o.flush())
}

/// The observers as the engine's stepping sees them (their watching half).
fn watching<'b>(observers: &'b mut [&mut dyn Output]) -> Vec<&'b mut dyn Observer<CliError>> {
    observers
        .iter_mut()
        .map(|o| &mut **o as &mut dyn Observer<CliError>)
        .collect()
}

/// The one step loop: `run`'s observers from the plan, then `extra` (a calibration's record),
/// each seeing every step; chunks of steps between progress, signal and checkpoint checks.
pub fn drive(
    spec: &SceneSpec,
    world: &mut World,
    plan: &RunPlan,
    averaging: Option<Averaging>,
    extra: &mut [&mut dyn Output],
) -> CliResult<()> {
    files::create_dir(&plan.out)?;
    let mut own = plan_observers(spec, world, plan, averaging)?;
    let mut observers: Vec<&mut dyn Output> = own.iter_mut().map(|b| &mut **b as _).collect();
    observers.extend(extra.iter_mut().map(|o| &mut **o as _));
    let ctx = Context {
        spec,
        plan,
        ckpt: plan.out.join(&plan.files.checkpoint),
        start_step: world.step_number(),
        start_discharged: world.discharged(),
    };
    let progress = Progress::new(
        plan.steps,
        world.dt(),
        world.particles().n_mobile,
        plan.files.label.clone(),
        plan.progress.is_none(),
    );
    let chunk = (2_000_000 / world.particles().len().max(1)).clamp(1, 2000) as u64;
    let mut last_good = (world.state(), attachments(&observers));
    let mut last_write = Instant::now();
    let mut done = 0u64;
    let stop_at_start = start_observed(world, &mut watching(&mut observers))? == Flow::Stop;
    while done < plan.steps && !stop_at_start {
        let n = chunk.min(plan.steps - done);
        match step_observed(world, n, &mut watching(&mut observers)) {
            Ok(stepped) if stepped.stopped => break,
            Ok(_) => {}
            Err(StepError::Fault(e)) => {
                progress.finish();
                flush(&observers)?;
                return Err(ctx.fault(&e.to_string(), &last_good.0, last_good.1.clone())?);
            }
            Err(StepError::Observer(e)) => return Err(e),
        }
        done += n;
        last_good = (world.state(), attachments(&observers));
        progress.update(done, world);
        if let Some(hook) = plan.progress {
            hook(n, world);
        }
        if let Some(signal) = crate::interrupt::received() {
            progress.finish();
            flush(&observers)?;
            let resume = observers
                .iter()
                .map(|o| o.resume_flag(world.dt()))
                .collect::<String>();
            return Err(ctx.interrupted(signal, world, last_good.1.clone(), done, &resume)?);
        }
        if last_write.elapsed().as_secs_f64() >= plan.checkpoint_every && done < plan.steps {
            files::write_checkpoint(&ctx.ckpt, spec, world, last_good.1.clone())?;
            flush(&observers)?;
            last_write = Instant::now();
        }
    }
    progress.finish();
    flush(&observers)?;
    if plan.files.end_checkpoint {
        files::write_checkpoint(&ctx.ckpt, spec, world, attachments(&observers))?;
    }
    let mut m = ctx.manifest(world, "ok");
    for o in &observers {
        o.finish(world, &mut m)?;
    }
    if plan.files.manifest {
        write_manifest(&plan.out, &m)?;
    }
    observers.iter().try_for_each(|o| o.outcome(&ctx.ckpt))
}

/// What the driver's ways out of a run share: where its state goes and what it started from.
struct Context<'a> {
    spec: &'a SceneSpec,
    plan: &'a RunPlan<'a>,
    ckpt: PathBuf,
    start_step: u64,
    start_discharged: u64,
}

impl Context<'_> {
    fn manifest(&self, world: &World, status: &str) -> serde_json::Value {
        manifest::run_manifest(
            self.spec,
            world,
            self.start_step,
            self.start_discharged,
            status,
        )
    }

    /// The one fault policy: the last good state is written (and its manifest), then the
    /// fault is reported with where that state is.
    fn fault(
        &self,
        cause: &str,
        last_good: &WorldState,
        attachments: Vec<(String, Vec<u8>)>,
    ) -> CliResult<CliError> {
        let good = write_state(&self.ckpt, self.spec, last_good, attachments)?;
        if self.plan.files.manifest {
            let mut m = self.manifest(&good, "fault");
            m["fault"] = serde_json::json!(cause);
            write_manifest(&self.plan.out, &m)?;
        }
        Ok(CliError::Failure(format!(
            "{cause}; the last good state (step {}) is in {}",
            last_good.step,
            self.ckpt.display()
        )))
    }

    /// SIGINT/SIGTERM: the state of the last whole chunk is written, then how to continue.
    fn interrupted(
        &self,
        signal: i32,
        world: &World,
        attachments: Vec<(String, Vec<u8>)>,
        done: u64,
        resume_flag: &str,
    ) -> CliResult<CliError> {
        files::write_checkpoint(&self.ckpt, self.spec, world, attachments)?;
        if self.plan.files.manifest {
            write_manifest(&self.plan.out, &self.manifest(world, "interrupted"))?;
        }
        let how = match &self.plan.rerun_hint {
            Some(h) => h.clone(),
            None => format!(
                "continue with `grains resume {} --steps {}{resume_flag} --out {}`",
                self.ckpt.display(),
                self.plan.steps - done,
                self.plan.out.display(),
            ),
        };
        Ok(CliError::Interrupted {
            signal,
            message: format!(
                "interrupted by {} at step {} (t = {:.3}): the state is in {}; {how}",
                crate::interrupt::name(signal),
                world.step_number(),
                world.time(),
                self.ckpt.display()
            ),
        })
    }
}

/// Writes `state` as the checkpoint at `path` and returns the world it describes.
fn write_state(
    path: &Path,
    spec: &SceneSpec,
    state: &WorldState,
    attachments: Vec<(String, Vec<u8>)>,
) -> CliResult<World> {
    let ck = Checkpoint::new(spec, state.clone(), attachments);
    files::write_atomic(path, &ck.encode())?;
    Ok(World::restore(&ck)?)
}

pub fn write_manifest(dir: &Path, m: &serde_json::Value) -> CliResult<()> {
    let text = serde_json::to_string_pretty(m).expect("json serialises") + "\n";
    files::write_atomic(&dir.join("manifest.json"), text.as_bytes())
}
