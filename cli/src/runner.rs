//! The one step loop of the program (`run`, `resume`, every `ensemble` replica, every
//! `reproduce` case and `--make-steady`): averaging and steady-state detection as observers of
//! each step, series and frames on their strides, periodic checkpoints (so a kill loses at most
//! one interval), SIGINT/SIGTERM (a checkpoint, then how to continue), progress, and one fault
//! policy (the last good state is written before the error is reported).

use crate::error::{CliError, CliResult};
use crate::files;
use crate::manifest;
use grains::cg::averaging::ATTACHMENT;
use grains::cg::steady::{self, Detection, SteadyCriterion, SteadyDetector};
use grains::cg::Averaging;
use grains::checkpoint::{Body, Checkpoint, ENGINE_VERSION};
use grains::{World, WorldState};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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

/// The `--until-steady` detector of a run, sampling every 0.1 time units: the one a resumed
/// checkpoint carries if it follows the same criterion, else a new one; it may run `steps`.
fn steady_watch(
    c: &SteadyCriterion,
    restored: Option<SteadyDetector>,
    world: &World,
    steps: u64,
) -> CliResult<SteadyDetector> {
    let deadline = world.step + steps;
    if let Some(mut d) = restored.filter(|d| d.follows(c, world.dt())) {
        d.deadline_step = deadline;
        return Ok(d);
    }
    let criterion = SteadyCriterion {
        max_settle: steps as f64 * world.dt(),
        ..*c
    };
    let stride = ((0.1 / world.dt()).round() as u64).max(1);
    Ok(SteadyDetector::new(
        &criterion,
        world.dt(),
        world.step,
        0,
        stride,
    )?)
}

const SERIES_HEADER: &str = "step,time,kinetic_energy,mean_vx,mean_vy,discharged";

fn series_row(world: &World) -> String {
    let v = world.particles.mean_velocity();
    format!(
        "{},{:?},{:?},{:?},{:?},{}\n",
        world.step,
        world.time(),
        world.particles.kinetic_energy(),
        v.x,
        v.y,
        world.discharged
    )
}

/// Steps the world, writing DIR/state.ckpt and DIR/manifest.json at the end (and on faults);
/// with an averaging schedule, samples after every step, carries the accumulator in every
/// checkpoint, and writes DIR/cg.acc at the end.
pub fn run(world: &mut World, plan: &RunPlan, mut averaging: Option<Averaging>) -> CliResult<()> {
    files::create_dir(&plan.out)?;
    let ckpt = plan.out.join(&plan.files.checkpoint);
    let start_step = world.step;
    let start_discharged = world.discharged;
    let progress = Progress::new(
        plan.steps,
        world.dt(),
        world.particles.n_mobile,
        plan.files.label.clone(),
        plan.progress.is_none(),
    );
    let chunk = (2_000_000 / world.particles.len().max(1)).clamp(1, 2000) as u64;
    let mut watch = plan
        .until_steady
        .as_ref()
        .map(|c| steady_watch(c, plan.steady_restored.clone(), world, plan.steps))
        .transpose()?;
    // Everything the run's next step reads besides the world: the averaging and the detector.
    let attachments =
        |a: &Option<Averaging>, w: &Option<SteadyDetector>| -> Vec<(String, Vec<u8>)> {
            let averaging = a.iter().map(|a| (ATTACHMENT.to_string(), a.encode()));
            let steady = w
                .iter()
                .map(|d| (steady::ATTACHMENT.to_string(), d.encode()));
            averaging.chain(steady).collect()
        };
    let mut last_good = (world.state(), attachments(&averaging, &watch));
    let mut last_write = Instant::now();
    let mut done = 0u64;
    let mut series = Series::new(plan, world);
    let mut steady_at = None;
    'outer: while done < plan.steps {
        let n = chunk.min(plan.steps - done);
        for _ in 0..n {
            if let Err(e) = world.step() {
                progress.finish();
                series.write()?;
                let good = write_state(&ckpt, world, &last_good.0, last_good.1.clone())?;
                if plan.files.manifest {
                    let mut m =
                        manifest::run_manifest(&good, start_step, start_discharged, "fault");
                    m["fault"] = serde_json::json!(e.to_string());
                    write_manifest(&plan.out, &m)?;
                }
                return Err(CliError::Failure(format!(
                    "{e}; the last good state (step {}) is in {}",
                    last_good.0.step,
                    ckpt.display()
                )));
            }
            if let Some(a) = averaging.as_mut() {
                a.observe(world);
                if plan.stop_after_averaging && a.remaining_steps(world) == 0 {
                    series.observe(world);
                    break 'outer;
                }
            }
            series.observe(world);
            if plan.frame_stride > 0 && world.step.is_multiple_of(plan.frame_stride) {
                write_frame(&plan.out, world, plan.frame_speed_max)?;
            }
            if let Some(d) = &plan.dump {
                d.observe(world)?;
            }
            if let Some(w) = watch.as_mut() {
                if w.observe(world) == Detection::Steady {
                    steady_at = Some(world.time());
                    break 'outer;
                }
            }
        }
        done += n;
        last_good = (world.state(), attachments(&averaging, &watch));
        progress.update(done, world);
        if let Some(hook) = plan.progress {
            hook(n, world);
        }
        if let Some(signal) = crate::interrupt::received() {
            progress.finish();
            series.write()?;
            files::write_checkpoint(&ckpt, world, last_good.1.clone())?;
            if plan.files.manifest {
                let m = manifest::run_manifest(world, start_step, start_discharged, "interrupted");
                write_manifest(&plan.out, &m)?;
            }
            let how = match &plan.rerun_hint {
                Some(h) => h.clone(),
                None => format!(
                    "continue with `grains resume {} --steps {}{} --out DIR`",
                    ckpt.display(),
                    plan.steps - done,
                    if watch.is_some() {
                        " --until-steady"
                    } else {
                        ""
                    }
                ),
            };
            return Err(CliError::Interrupted {
                signal,
                message: format!(
                    "interrupted by {} at step {} (t = {:.3}): the state is in {}; {how}",
                    crate::interrupt::name(signal),
                    world.step,
                    world.time(),
                    ckpt.display()
                ),
            });
        }
        if last_write.elapsed().as_secs_f64() >= plan.checkpoint_every && done < plan.steps {
            files::write_checkpoint(&ckpt, world, last_good.1.clone())?;
            series.write()?;
            last_write = Instant::now();
        }
    }
    progress.finish();
    series.write()?;
    if plan.files.end_checkpoint {
        files::write_checkpoint(&ckpt, world, attachments(&averaging, &watch))?;
    }
    let mut m = manifest::run_manifest(world, start_step, start_discharged, "ok");
    if let Some(a) = &averaging {
        let acc_path = plan.out.join(&plan.files.accumulator);
        files::write_atomic(&acc_path, &a.acc.encode())?;
        let samples: u64 = a.acc.blocks.iter().map(|b| b.samples).sum();
        m["cg"] = serde_json::json!({
            "file": plan.files.accumulator,
            "samples": samples,
            "blocks": a.acc.blocks.len(),
            "averaging_complete": world.step >= a.end_step,
            "settle_time": a.acc.header.settle_time,
            "average_time": a.acc.header.average_time,
            "sample_every": a.acc.header.sample_every,
            "cg_width": a.acc.header.grid.dy,
        });
    }
    if let Some(w) = &watch {
        m["steady"] = serde_json::json!({
            "criterion": "kinetic energy per grain and mean speed, window means: for both, the \
                          last K within tolerance of their mean and first-to-last drift within \
                          tolerance",
            "window": w.window_steps as f64 * world.dt(),
            "windows": w.windows,
            "tolerance": w.tolerance,
            "steady_at_time": steady_at,
            "last_window_means": w.history,
            "last_window_mean_speeds": w.speed_history,
        });
    }
    if plan.files.manifest {
        write_manifest(&plan.out, &m)?;
    }
    match (&watch, steady_at) {
        (Some(w), None) => Err(CliError::Failure(format!(
            "the flow did not become steady within the run (last window means of the kinetic \
             energy per grain: {:?}, of the mean speed: {:?}); the state is in {}: resume it \
             with --until-steady, or loosen --steady-tolerance",
            w.history,
            w.speed_history,
            ckpt.display()
        ))),
        (Some(_), Some(t)) => {
            eprintln!("steady at t = {t:.2}");
            Ok(())
        }
        _ => Ok(()),
    }
}

/// One animation frame: the snapshot figure of the current state, named by its step so that
/// a resumed run continues the numbering, drawn in the series' view (DIR/frames/view.json,
/// made at the first frame): every frame has the same size and colour scale.
fn write_frame(dir: &Path, world: &World, speed_max: Option<f64>) -> CliResult<()> {
    use crate::figures::snapshot::{Snapshot, View};
    let frames = dir.join("frames");
    files::create_dir(&frames)?;
    let view_path = frames.join("view.json");
    let kept: Option<View> = std::fs::read(&view_path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok());
    let view = match kept {
        Some(k) => View {
            speed_max: speed_max.unwrap_or(k.speed_max),
            ..k
        },
        None => View::starting_at(world, speed_max),
    };
    if kept != Some(view) {
        let text = serde_json::to_string_pretty(&view).expect("json") + "\n";
        files::write_atomic(&view_path, text.as_bytes())?;
    }
    let fig = Snapshot {
        world,
        color: "speed".into(),
        note: String::new(),
        view: Some(view),
    };
    crate::figures::save_as(&fig, &frames.join(format!("frame-{:010}.png", world.step)))
}

/// The optional DIR/series.csv time series.
struct Series {
    stride: u64,
    text: String,
    path: PathBuf,
}

impl Series {
    fn new(plan: &RunPlan, world: &World) -> Series {
        let mut text = String::new();
        if plan.series_stride > 0 {
            text.push_str(SERIES_HEADER);
            text.push('\n');
            text.push_str(&series_row(world));
        }
        Series {
            stride: plan.series_stride,
            text,
            path: plan.out.join("series.csv"),
        }
    }

    fn observe(&mut self, world: &World) {
        if self.stride > 0 && world.step.is_multiple_of(self.stride) {
            self.text.push_str(&series_row(world));
        }
    }

    fn write(&self) -> CliResult<()> {
        if self.stride == 0 {
            return Ok(());
        }
        files::write_atomic(&self.path, self.text.as_bytes())
    }
}

/// Writes `state` as the checkpoint at `path` and returns the world it describes.
fn write_state(
    path: &Path,
    world: &World,
    state: &WorldState,
    attachments: Vec<(String, Vec<u8>)>,
) -> CliResult<World> {
    let ck = Checkpoint {
        engine_version: ENGINE_VERSION.to_string(),
        spec: world.spec.clone(),
        body: Body {
            state: state.clone(),
            attachments,
        },
    };
    files::write_atomic(path, &ck.encode())?;
    Ok(World::restore(&ck)?)
}

pub fn write_manifest(dir: &Path, m: &serde_json::Value) -> CliResult<()> {
    let text = serde_json::to_string_pretty(m).expect("json serialises") + "\n";
    files::write_atomic(&dir.join("manifest.json"), text.as_bytes())
}

/// A progress bar on a terminal; otherwise a labelled line every `LOG_EVERY` seconds with the
/// rate and the time left (what a batch log needs: which run, how fast, when it ends).
struct Progress {
    bar: Option<ProgressBar>,
    start: Instant,
    last_log: std::cell::Cell<Instant>,
    total: u64,
    dt: f64,
    n_mobile: usize,
    label: String,
    /// False when a `ProgressHook` shows the progress instead.
    shown: bool,
}

/// Seconds between progress lines off a terminal.
pub const LOG_EVERY: u64 = 60;

/// "1h05m", "4m10s", "12s".
pub fn eta(seconds: f64) -> String {
    if !seconds.is_finite() || seconds < 0.0 {
        return "?".into();
    }
    let s = seconds.round() as u64;
    match (s / 3600, (s % 3600) / 60, s % 60) {
        (0, 0, sec) => format!("{sec}s"),
        (0, m, sec) => format!("{m}m{sec:02}s"),
        (h, m, _) => format!("{h}h{m:02}m"),
    }
}

impl Progress {
    fn new(total: u64, dt: f64, n_mobile: usize, label: String, shown: bool) -> Progress {
        let bar = (shown && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template(
                    "{bar:30} {pos}/{len} steps  t = {msg}  [{elapsed} elapsed, ETA {eta}]",
                )
                .expect("valid template"),
            );
            b.enable_steady_tick(Duration::from_millis(250));
            b
        });
        Progress {
            bar,
            start: Instant::now(),
            last_log: std::cell::Cell::new(Instant::now()),
            total,
            dt,
            n_mobile,
            label,
            shown,
        }
    }

    fn update(&self, done: u64, world: &World) {
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        let rate = done as f64 / secs;
        let msg = format!(
            "{:.3}  {:.0} steps/s  {:.3e} particle-steps/s",
            world.time(),
            rate,
            rate * self.n_mobile as f64
        );
        if let Some(b) = &self.bar {
            b.set_position(done);
            b.set_message(msg);
        } else if self.shown && self.last_log.get().elapsed().as_secs() >= LOG_EVERY {
            self.last_log.set(Instant::now());
            let left = self.total.saturating_sub(done) as f64 / rate;
            eprintln!(
                "{}: {:.1}% ({done}/{} steps), t = {msg}, sim time per wall s {:.3}, ETA {}",
                self.label,
                100.0 * done as f64 / self.total.max(1) as f64,
                self.total,
                done as f64 * self.dt / secs,
                eta(left)
            );
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
