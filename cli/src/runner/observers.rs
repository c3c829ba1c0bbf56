//! What watches a run: each observer sees the world after every step, may end the run, carries
//! in every checkpoint what the next step needs of it, flushes its files when the driver
//! writes a checkpoint, and adds its facts to the manifest at the end (as HOOMD's writers and
//! analyzers hang off one loop). The driver (`runner::drive`) knows none of them by name.

use crate::dump::Dumper;
use crate::error::{CliError, CliResult};
use crate::files;
use grains::cg::averaging::ATTACHMENT;
use grains::cg::bracket::{self, Agreement, Reference};
use grains::cg::steady::{self, Detection, SteadyCriterion, SteadyDetector};
use grains::cg::Averaging;
use grains::{SceneSpec, World};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

pub use grains::observe::{Flow, Observer};

/// What a run's observer does besides watching (`grains::observe::Observer`): its files and
/// its facts. The driver calls these around the engine's pure stepping.
pub trait Output: Observer<CliError> {
    /// Writes its files so far (at every checkpoint, on a fault and an interruption, at the end).
    fn flush(&self) -> CliResult<()> {
        Ok(())
    }
    /// At the end of a run that did not fault: its last files and its facts in the manifest.
    fn finish(&self, _world: &World, _manifest: &mut Value) -> CliResult<()> {
        Ok(())
    }
    /// After the manifest is written: whether the run did what this observer asked of it.
    fn outcome(&self, _checkpoint: &Path) -> CliResult<()> {
        Ok(())
    }
    /// Added to the command that continues an interrupted run: the options that make the
    /// continuation the uninterrupted run's (`--until-steady` with its windows, the strides).
    fn resume_flag(&self, _dt: f64) -> String {
        String::new()
    }
}

/// The averaging schedule: samples after every step, carried in every checkpoint, written as
/// the accumulator at the end; with `stop_when_done`, the run ends with the window.
pub struct AveragingObserver {
    pub averaging: Averaging,
    pub stop_when_done: bool,
    pub path: PathBuf,
    pub file: String,
}

impl Observer<CliError> for AveragingObserver {
    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        self.averaging.observe(world);
        let done = self.stop_when_done && self.averaging.remaining_steps(world) == 0;
        Ok(if done { Flow::Stop } else { Flow::Continue })
    }

    fn attachment(&self) -> Option<(String, Vec<u8>)> {
        Some((ATTACHMENT.to_string(), self.averaging.encode()))
    }
}

impl Output for AveragingObserver {
    fn finish(&self, world: &World, manifest: &mut Value) -> CliResult<()> {
        let a = &self.averaging;
        files::write_atomic(&self.path, &a.acc.encode())?;
        let samples: u64 = a.acc.blocks.iter().map(|b| b.samples).sum();
        if world.step_number() < a.end_step && !self.stop_when_done {
            eprintln!(
                "warning: the run ended at step {} before its averaging window (to step {}): {} \
                 is a partial average; resume the state to complete it",
                world.step_number(),
                a.end_step,
                self.path.display()
            );
        }
        manifest["cg"] = json!({
            "file": self.file,
            "samples": samples,
            "blocks": a.acc.blocks.len(),
            "averaging_complete": world.step_number() >= a.end_step,
            "settle_time": a.acc.header.settle_time,
            "average_time": a.acc.header.average_time,
            "sample_every": a.acc.header.sample_every,
            "cg_width": a.acc.header.kernel.width,
            "cg_kernel": a.acc.header.kernel.shape.name(),
            "cg_spacing": a.acc.header.grid.dy,
        });
        Ok(())
    }
}

/// `--until-steady`: ends the run when the flow meets the criterion (and, with a reference,
/// agrees with the same case approached from the other side); not meeting it within the run
/// is a failure (after the state is written).
pub struct SteadyWatch {
    detector: SteadyDetector,
    reference: Option<Reference>,
    /// The last comparison with the reference (at a window end where the criterion held).
    agreement: Option<Agreement>,
    /// Whether the detector came from the checkpoint (its last window may be this step's).
    restored: bool,
    steady_at: Option<f64>,
}

impl SteadyWatch {
    /// The detector a resumed checkpoint carries if it follows the same criterion, else a new
    /// one sampling every 0.1 time units; it may run `steps`.
    pub fn new(
        c: &SteadyCriterion,
        restored: Option<SteadyDetector>,
        reference: Option<Reference>,
        world: &World,
        steps: u64,
    ) -> CliResult<SteadyWatch> {
        if let Some(r) = &reference {
            r.validate()?;
        }
        let deadline = world.step_number() + steps;
        let restored = restored.filter(|d| d.follows(c, world.dt()));
        let was_restored = restored.is_some();
        let detector = match restored {
            Some(mut d) => {
                d.deadline_step = deadline;
                d
            }
            None => {
                let criterion = SteadyCriterion {
                    max_settle: steps as f64 * world.dt(),
                    ..*c
                };
                let stride = ((0.1 / world.dt()).round() as u64).max(1);
                SteadyDetector::new(&criterion, world.dt(), world.step_number(), 0, stride)?
            }
        };
        Ok(SteadyWatch {
            detector,
            reference,
            agreement: None,
            restored: was_restored,
            steady_at: None,
        })
    }

    /// Compares with the reference the window the detector last closed (a restored
    /// checkpoint's); true if they agree (or there is no reference).
    fn agrees(&mut self) -> bool {
        let Some(r) = &self.reference else {
            return true;
        };
        self.agreement = self.detector.agreement(r);
        self.agreement.is_some_and(|a| a.holds())
    }
}

impl Observer<CliError> for SteadyWatch {
    /// A checkpoint written where the criterion alone stopped a run (a shipped steady state)
    /// ends on the window its uninterrupted twin would test against the reference: test it
    /// here, so resuming with a reference stops where running from rest with it does.
    fn at_start(&mut self, world: &World) -> CliResult<Flow> {
        let decided_here = self.restored && self.detector.steady_at_window_end(world.step_number());
        if self.reference.is_some() && decided_here && self.agrees() {
            self.steady_at = Some(world.time());
            return Ok(Flow::Stop);
        }
        Ok(Flow::Continue)
    }

    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        let (verdict, agreement) = self
            .detector
            .observe_against(world, self.reference.as_ref());
        if agreement.is_some() {
            self.agreement = agreement;
        }
        // Giving up is the run's end (its length is the deadline): not steady.
        if verdict != Detection::Steady {
            return Ok(Flow::Continue);
        }
        self.steady_at = Some(world.time());
        Ok(Flow::Stop)
    }

    fn attachment(&self) -> Option<(String, Vec<u8>)> {
        Some((steady::ATTACHMENT.to_string(), self.detector.encode()))
    }
}

impl Output for SteadyWatch {
    fn finish(&self, world: &World, manifest: &mut Value) -> CliResult<()> {
        let w = &self.detector;
        manifest["steady"] = json!({
            "criterion": "kinetic energy per grain and mean speed, window means: for both, the \
                          last K within tolerance of their mean and first-to-last drift within \
                          tolerance; with a reference, the mean speed of the last K within \
                          max(tolerance, 2 sigma) of it",
            "window": w.window_steps as f64 * world.dt(),
            "windows": w.windows,
            "tolerance": w.tolerance,
            "steady_at_time": self.steady_at,
            "last_window_means": w.history,
            "last_window_mean_speeds": w.speed_history,
        });
        if let Some(r) = &self.reference {
            manifest["steady"]["reference"] = json!({
                "speed": r.speed,
                "error": r.error,
                "last_gap": self.agreement.map(|a| a.gap),
                "last_allowance": self.agreement.map(|a| a.allowance),
            });
        }
        Ok(())
    }

    fn outcome(&self, checkpoint: &Path) -> CliResult<()> {
        let w = &self.detector;
        match self.steady_at {
            None => Err(CliError::NotSteady(format!(
                "the flow did not become steady within the run (last window means of the kinetic \
                 energy per grain: {:?}, of the mean speed: {:?}{}); the state is in {}: resume it \
                 with --until-steady, or loosen --steady-tolerance",
                w.history,
                w.speed_history,
                self.agreement.map_or(String::new(), |a| format!(
                    "; {:+.2} % from the reference, {:.2} % allowed",
                    100.0 * a.gap,
                    100.0 * a.allowance
                )),
                checkpoint.display()
            ))),
            Some(t) => {
                match self.agreement {
                    Some(a) => eprintln!(
                        "steady at t = {t:.2}: mean speed {:.4} is {:+.2} % from the reference \
                         ({:.2} % allowed)",
                        a.mean,
                        100.0 * a.gap,
                        100.0 * a.allowance
                    ),
                    None => eprintln!("steady at t = {t:.2}"),
                }
                Ok(())
            }
        }
    }

    fn resume_flag(&self, dt: f64) -> String {
        let w = &self.detector;
        let mut flags = format!(
            " --until-steady --steady-window {:?} --steady-windows {} --steady-tolerance {:?}",
            w.window_steps as f64 * dt,
            w.windows,
            w.tolerance
        );
        if let Some(r) = &self.reference {
            flags += &format!(
                " --steady-reference {:?} --steady-reference-error {:?}",
                r.speed, r.error
            );
        }
        flags
    }
}

/// A run's reference, carried in its checkpoints so a resumed run keeps comparing with it.
pub struct ReferenceAttachment(pub Reference);

impl Observer<CliError> for ReferenceAttachment {
    fn after_step(&mut self, _world: &World) -> CliResult<Flow> {
        Ok(Flow::Continue)
    }

    fn attachment(&self) -> Option<(String, Vec<u8>)> {
        Some((bracket::ATTACHMENT.to_string(), self.0.encode()))
    }
}

impl Output for ReferenceAttachment {}

const SERIES_HEADER: &str = "step,time,kinetic_energy,mean_vx,mean_vy,discharged";

fn series_row(world: &World) -> String {
    let v = world.particles().mean_velocity();
    format!(
        "{},{:?},{:?},{:?},{:?},{}\n",
        world.step_number(),
        world.time(),
        world.particles().kinetic_energy(),
        v.x,
        v.y,
        world.discharged()
    )
}

/// DIR/series.csv: one row every `stride` steps, the starting state first. A resumed run
/// continues the series already in DIR (its rows up to the resumed step), so the file is the
/// uninterrupted run's.
pub struct Series {
    stride: u64,
    text: String,
    path: PathBuf,
}

impl Series {
    pub fn new(out: &Path, stride: u64, world: &World) -> Series {
        let path = out.join("series.csv");
        let text = earlier_rows(&path, world.step_number())
            .unwrap_or_else(|| format!("{SERIES_HEADER}\n{}", series_row(world)));
        Series { stride, text, path }
    }
}

/// The header and rows up to `step` of the series at `path`, if it has a row at or before
/// `step` (a run resumed at `step` continues it).
fn earlier_rows(path: &Path, step: u64) -> Option<String> {
    if step == 0 {
        return None;
    }
    let old = std::fs::read_to_string(path).ok()?;
    let mut lines = old.lines();
    if lines.next()? != SERIES_HEADER {
        return None;
    }
    let mut text = format!("{SERIES_HEADER}\n");
    let mut kept = 0;
    for line in lines {
        let row_step: u64 = line.split(',').next()?.parse().ok()?;
        if row_step > step {
            break;
        }
        text.push_str(line);
        text.push('\n');
        kept += 1;
    }
    (kept > 0).then_some(text)
}

impl Observer<CliError> for Series {
    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        if world.step_number().is_multiple_of(self.stride) {
            self.text.push_str(&series_row(world));
        }
        Ok(Flow::Continue)
    }
}

impl Output for Series {
    fn flush(&self) -> CliResult<()> {
        files::write_atomic(&self.path, self.text.as_bytes())
    }

    fn resume_flag(&self, dt: f64) -> String {
        format!(" --series-every {:?}", self.stride as f64 * dt)
    }
}

/// DIR/frames/frame-STEP.png every `stride` steps: an animation's frames, all in one view.
pub struct Frames<'a> {
    pub stride: u64,
    pub out: PathBuf,
    pub spec: &'a SceneSpec,
    pub speed_max: Option<f64>,
}

impl Observer<CliError> for Frames<'_> {
    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        if world.step_number().is_multiple_of(self.stride) {
            write_frame(&self.out, self.spec, world, self.speed_max)?;
        }
        Ok(Flow::Continue)
    }
}

impl Output for Frames<'_> {
    fn resume_flag(&self, dt: f64) -> String {
        let mut flags = format!(" --frames {:?}", self.stride as f64 * dt);
        if let Some(s) = self.speed_max {
            flags += &format!(" --frame-speed-max {s:?}");
        }
        flags
    }
}

/// The per-particle dump series (`--dump`).
pub struct Dump<'a>(pub &'a Dumper);

impl Observer<CliError> for Dump<'_> {
    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        self.0.observe(world)?;
        Ok(Flow::Continue)
    }
}

impl Output for Dump<'_> {
    fn resume_flag(&self, dt: f64) -> String {
        let encoding = match self.0.format {
            crate::dump::DumpFormat::Vtp => {
                format!(" --vtp-encoding {}", self.0.vtp_encoding.name())
            }
            _ => String::new(),
        };
        format!(
            " --dump {:?} --dump-format {}{encoding}",
            self.0.stride as f64 * dt,
            self.0.format.name()
        )
    }
}

/// One animation frame: the snapshot figure of the current state, named by its step so that
/// a resumed run continues the numbering, drawn in the series' view (DIR/frames/view.json,
/// made at the first frame): every frame has the same size and colour scale.
fn write_frame(
    dir: &Path,
    spec: &SceneSpec,
    world: &World,
    speed_max: Option<f64>,
) -> CliResult<()> {
    use crate::figures::snapshot::{Snapshot, View};
    let frames = files::create_subdir(dir, "frames")?;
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
        scene: spec.kind(),
        color: "speed".into(),
        note: String::new(),
        view: Some(view),
    };
    crate::figures::save_as(
        &fig,
        &frames.join(format!("frame-{:010}.png", world.step_number())),
    )
}
