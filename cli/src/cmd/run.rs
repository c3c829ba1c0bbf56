//! `grains run` and `grains resume`: a scene (or a checkpoint) through the run driver, with the
//! output options both share (checkpoints, series, frames, dumps, averaging, steady stop).

use super::{load_spec, LogEveryArg, NumericsArg, ThreadsArg};
use crate::error::{CliError, CliResult};
use crate::{args, dump, files, runner};
use clap::Args;
use grains::cg::averaging::{AveragingPlan, ATTACHMENT};
use grains::cg::bracket::Reference;
use grains::cg::steady::{SteadyCriterion, SteadyDetector};
use grains::cg::Averaging;
use grains::{SceneSpec, World};
use std::path::PathBuf;

#[derive(Args)]
pub struct Duration {
    /// Number of steps to run (0 to 2^53).
    #[arg(value_parser = args::steps, long, conflicts_with = "time")]
    pub steps: Option<u64>,
    /// Simulated time to run (rounded to whole steps).
    #[arg(long)]
    pub time: Option<f64>,
}

impl Duration {
    pub fn steps(&self, dt: f64) -> CliResult<u64> {
        match (self.steps, self.time) {
            (Some(s), None) => Ok(s),
            (None, Some(t)) if t.is_finite() && t >= 0.0 => {
                let steps = t / dt;
                if steps.is_nan() || steps > args::MAX_STEPS as f64 {
                    return Err(CliError::BadInput(format!(
                        "invalid --time = {t:e}: allowed at most 2^53 steps of dt = {dt:e} ({:e} \
                         steps asked)",
                        steps
                    )));
                }
                Ok(libm_round(steps))
            }
            (None, Some(t)) => Err(CliError::BadInput(format!(
                "invalid --time = {t}: allowed a finite time >= 0"
            ))),
            _ => Err(CliError::BadInput("give --steps N or --time T".into())),
        }
    }
}

pub fn libm_round(x: f64) -> u64 {
    x.round() as u64
}

#[derive(Args)]
pub struct RunArgs {
    /// Built-in scene name or a scene TOML file.
    #[arg(long)]
    pub scene: String,
    /// Override a scene parameter (repeatable), e.g. --set theta=18.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Seed of the scene's preparation (default: the scene's own, 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Start from a particle file instead of the scene's preparation: the CSV of `grains
    /// export` (id,x,y,vx,vy,omega,radius,fixed; ids from 1), or a LAMMPS data file (atom
    /// style sphere: `id type diameter density x y z`, optional Velocities section; the density
    /// as read_data takes it or as given to `set density/disc`, whichever the rows follow).
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// With a LAMMPS data file for --init: the atom types whose grains are fixed (repeatable;
    /// default none).
    #[arg(long, requires = "init")]
    pub init_fixed_type: Vec<u32>,
    #[command(flatten)]
    pub duration: Duration,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Remove a previous run's outputs in --out (state.ckpt, manifest.json, cg.acc,
    /// series.csv, dump/, frames/) before starting; without it such a folder is refused.
    #[arg(long)]
    pub overwrite: bool,
    #[command(flatten)]
    pub threads: ThreadsArg,
    #[command(flatten)]
    pub log_every: LogEveryArg,
    #[command(flatten)]
    pub numerics: NumericsArg,
}

/// Where a run writes and what it records, shared by `run` and `resume`.
#[derive(Args)]
pub struct OutputArgs {
    /// Output directory (state.ckpt, manifest.json, and series/frames/cg.acc when asked for).
    #[arg(long)]
    pub out: PathBuf,
    /// Wall seconds between periodic checkpoints.
    #[arg(value_parser = args::non_negative, long, default_value_t = 60.0)]
    pub checkpoint_every: f64,
    /// Write DIR/series.csv (time, kinetic energy, mean velocity, discharged) every this much
    /// simulated time.
    #[arg(value_parser = args::positive, long)]
    pub series_every: Option<f64>,
    /// Write DIR/frames/frame-STEP.png (a snapshot coloured by speed) every this much simulated
    /// time: the frames of an animation (e.g. `ffmpeg -pattern_type glob -i 'frames/*.png'`).
    #[arg(value_parser = args::positive, long)]
    pub frames: Option<f64>,
    /// The frames' colour scale: the speed (in √(gd)) at the top of the ramp, the same for
    /// every frame (default: kept in DIR/frames/view.json from the first frame, whose largest
    /// speed it rounds up).
    #[arg(value_parser = args::positive, long, requires = "frames")]
    pub frame_speed_max: Option<f64>,
    /// Write every grain's id, radius, position, velocity, ω, fixed flag and speed to
    /// DIR/dump/particles-STEP.EXT every this much simulated time (for ParaView or OVITO).
    #[arg(value_parser = args::positive, long)]
    pub dump: Option<f64>,
    /// Format of --dump: vtp (ParaView, OVITO; with DIR/dump/particles.pvd, the time series) | xyz
    /// (extended XYZ, OVITO) | lammps (LAMMPS dump text, OVITO).
    #[arg(long, value_enum, default_value = "vtp", requires = "dump")]
    pub dump_format: dump::DumpFormat,
    /// Encoding of the --dump VTP arrays: binary (base64 of the exact bits; ParaView and OVITO
    /// read it) | zlib (compressed; ParaView only) | ascii (text). Default: binary.
    #[arg(long, value_enum, requires = "dump")]
    pub vtp_encoding: Option<dump::VtpEncoding>,
    /// Write more than 10 000 frames or dumps in one run (refused without it: a --frames or
    /// --dump interval near dt writes a file every step).
    #[arg(long)]
    pub force: bool,
    /// Averaging (for `resume`: only if the checkpoint carries none).
    #[command(flatten)]
    pub averaging: AveragingArgs,
    #[command(flatten)]
    pub steady: SteadyArgs,
}

#[derive(Args)]
pub struct SteadyArgs {
    /// Stop as soon as the flow is steady (the duration is then the most it may run; exit 1
    /// if it is not steady by then): the kinetic energy per grain and the mean speed, averaged
    /// over windows, each have their last --steady-windows means within --steady-tolerance of
    /// their mean and no drift.
    #[arg(long)]
    pub until_steady: bool,
    #[command(flatten)]
    pub window: SteadyWindowArgs,
    #[command(flatten)]
    pub reference: SteadyReferenceArgs,
}

/// The reference a flow must agree with to be steady (`run`, `ensemble`, with --until-steady).
#[derive(Args)]
pub struct SteadyReferenceArgs {
    /// With --until-steady: the same case's mean speed approached from the other side (e.g. a
    /// run started faster than steady with `--set start_speed=U`); steady then also needs the
    /// mean speed of the last windows within max(tolerance, 2 sigma) of it.
    #[arg(long, requires = "until_steady")]
    pub steady_reference: Option<f64>,
    /// The reference's standard error.
    #[arg(long, requires = "steady_reference", default_value_t = 0.0)]
    pub steady_reference_error: f64,
}

impl SteadyReferenceArgs {
    pub fn reference(&self) -> Option<Reference> {
        self.steady_reference.map(|speed| Reference {
            speed,
            error: self.steady_reference_error,
        })
    }
}

/// The steady criterion's windows (`run --until-steady`, `ensemble --until-steady`).
#[derive(Args)]
pub struct SteadyWindowArgs {
    /// Window length in simulated time.
    #[arg(long, default_value_t = 50.0)]
    pub steady_window: f64,
    /// Number of consecutive windows that must agree.
    #[arg(long, default_value_t = 3)]
    pub steady_windows: u32,
    /// Relative tolerance.
    #[arg(long, default_value_t = 0.03)]
    pub steady_tolerance: f64,
}

impl SteadyWindowArgs {
    /// The criterion, allowed to settle at most `max_settle`.
    pub fn criterion(&self, max_settle: f64) -> SteadyCriterion {
        SteadyCriterion {
            window: self.steady_window,
            windows: self.steady_windows,
            tolerance: self.steady_tolerance,
            max_settle,
        }
    }
}

impl SteadyArgs {
    pub fn criterion(&self) -> Option<SteadyCriterion> {
        self.until_steady.then(|| self.window.criterion(0.0))
    }

    pub fn reference(&self) -> Option<Reference> {
        self.reference.reference()
    }
}

/// The coarse-graining kernel and grid of an averaging run (`grains run`, `grains ensemble`).
#[derive(Args)]
pub struct KernelArgs {
    /// Coarse-graining kernel width w in d, 0.5 to 5: the box's side, the Gaussian's standard
    /// deviation (cut at 3 w), the Lucy polynomial's standard deviation per coordinate (support
    /// 3.35 w in 2D, 3.24 w on a layer's 1D grid). See docs/fields.md.
    #[arg(value_parser = args::positive, long, default_value_t = 1.0)]
    pub cg_width: f64,
    /// Coarse-graining kernel: box | gaussian | lucy.
    #[arg(value_parser = args::kernel, long, default_value = "box")]
    pub kernel: grains::cg::kernel::KernelShape,
    /// Grid spacing in d, 0.25 to w (default w; with the box, w / k for a whole k). The silo
    /// takes only the box at spacing = w.
    #[arg(value_parser = args::positive, long)]
    pub spacing: Option<f64>,
}

#[derive(Args)]
pub struct AveragingArgs {
    /// Simulated time to run before coarse-grained averaging starts.
    #[arg(value_parser = args::non_negative, long, requires = "average")]
    pub settle: Option<f64>,
    /// Simulated time to average over; writes DIR/cg.acc.
    #[arg(value_parser = args::positive, long)]
    pub average: Option<f64>,
    /// Simulated time between snapshots.
    #[arg(value_parser = args::positive, long, default_value_t = 0.1)]
    pub sample_every: f64,
    #[command(flatten)]
    pub kernel: KernelArgs,
    /// Time blocks for the error estimate of a single run.
    #[arg(value_parser = args::time_blocks, long, default_value_t = 10)]
    pub time_blocks: u64,
}

impl AveragingArgs {
    pub fn plan(&self) -> Option<AveragingPlan> {
        self.average.map(|average| AveragingPlan {
            settle_time: self.settle.unwrap_or(0.0),
            average_time: average,
            sample_every: self.sample_every,
            cg_width: self.kernel.cg_width,
            kernel: self.kernel.kernel,
            spacing: self.kernel.spacing,
            time_blocks: self.time_blocks,
            steady: None,
            steady_reference: None,
        })
    }
}

#[derive(Args)]
pub struct ResumeArgs {
    /// The checkpoint to continue (state.ckpt of a run, or a shipped steady state).
    pub checkpoint: PathBuf,
    #[command(flatten)]
    pub duration: Duration,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub threads: ThreadsArg,
    #[command(flatten)]
    pub log_every: LogEveryArg,
}

/// The reference a run compares with: the command's, or the one its checkpoint carries (a
/// resumed run keeps it; giving another is refused rather than silently replacing it).
fn steady_reference(
    given: Option<Reference>,
    restored: Option<Reference>,
) -> CliResult<Option<Reference>> {
    match (given, restored) {
        (Some(g), Some(r)) if g != r => Err(CliError::BadInput(format!(
            "--steady-reference {} (error {}) differs from the checkpoint's {} (error {}): \
             resume without it",
            g.speed, g.error, r.speed, r.error
        ))),
        (g, r) => Ok(g.or(r)),
    }
}

/// What a run writes besides its state, carried in its checkpoints (the steps between series
/// rows, frames and dumps; the frames' scale, the dump format): a resumed run writes the same
/// files as the uninterrupted one, and giving it other settings is refused, naming them.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OutputSettings {
    pub series_stride: u64,
    pub frame_stride: u64,
    pub frame_speed_max: Option<f64>,
    pub dump_stride: u64,
    pub dump_format: Option<String>,
    /// The VTP dumps' encoding (absent in the checkpoints of runs that wrote ASCII only).
    pub vtp_encoding: Option<String>,
}

impl OutputArgs {
    /// The VTP dumps' encoding: as given, else binary.
    pub fn vtp_encoding(&self) -> dump::VtpEncoding {
        self.vtp_encoding.unwrap_or(dump::VtpEncoding::Binary)
    }
}

/// The checkpoint attachment of `OutputSettings` (JSON).
pub const OUTPUT_SETTINGS: &str = "grains-cli.outputs";

impl OutputSettings {
    fn of(output: &OutputArgs, dt: f64) -> CliResult<OutputSettings> {
        Ok(OutputSettings {
            series_stride: series_stride(output.series_every, dt, "--series-every")?,
            frame_stride: series_stride(output.frames, dt, "--frames")?,
            frame_speed_max: output.frame_speed_max,
            dump_stride: series_stride(output.dump, dt, "--dump")?,
            dump_format: output.dump.map(|_| output.dump_format.name().to_string()),
            vtp_encoding: match (output.dump, output.dump_format) {
                (Some(_), dump::DumpFormat::Vtp) => Some(output.vtp_encoding().name().to_string()),
                _ => None,
            },
        })
    }

    fn any(&self) -> bool {
        self.series_stride > 0 || self.frame_stride > 0 || self.dump_stride > 0
    }

    /// The stored settings a resumed run's options must match: those not given are taken from
    /// the checkpoint; one given otherwise is refused, naming both.
    fn continue_with(stored: &OutputSettings, output: &mut OutputArgs, dt: f64) -> CliResult<()> {
        let given = OutputSettings::of(output, dt)?;
        let time = |stride: u64| stride as f64 * dt;
        let refuse = |flag: &str, given: String, stored: String| {
            CliError::BadInput(format!(
                "{flag} {given} differs from the checkpoint's run ({stored}): resume with \
                 its settings (as the interrupted run printed), or start a new run"
            ))
        };
        let strides = [
            ("--series-every", given.series_stride, stored.series_stride),
            ("--frames", given.frame_stride, stored.frame_stride),
            ("--dump", given.dump_stride, stored.dump_stride),
        ];
        for (flag, g, s) in strides {
            if g != 0 && g != s {
                let had = if s == 0 {
                    format!("no {flag}")
                } else {
                    format!("{flag} {:?}, every {s} steps", time(s))
                };
                return Err(refuse(
                    flag,
                    format!("{:?} (every {g} steps)", time(g)),
                    had,
                ));
            }
        }
        if given.frame_speed_max.is_some() && given.frame_speed_max != stored.frame_speed_max {
            return Err(refuse(
                "--frame-speed-max",
                format!("{:?}", given.frame_speed_max.unwrap_or(0.0)),
                format!("--frame-speed-max {:?}", stored.frame_speed_max),
            ));
        }
        if given.dump_stride != 0 && given.dump_format != stored.dump_format {
            return Err(refuse(
                "--dump-format",
                output.dump_format.name().into(),
                format!(
                    "--dump-format {}",
                    stored.dump_format.as_deref().unwrap_or("none")
                ),
            ));
        }
        let vtp = output.dump_format == dump::DumpFormat::Vtp;
        let stored_encoding = stored.vtp_encoding.as_deref().unwrap_or("ascii");
        if vtp
            && output
                .vtp_encoding
                .is_some_and(|e| e.name() != stored_encoding)
        {
            return Err(refuse(
                "--vtp-encoding",
                output.vtp_encoding().name().into(),
                format!("--vtp-encoding {stored_encoding}"),
            ));
        }
        if stored.series_stride > 0 {
            output.series_every = Some(time(stored.series_stride));
        }
        if stored.frame_stride > 0 {
            output.frames = Some(time(stored.frame_stride));
            output.frame_speed_max = stored.frame_speed_max;
        }
        if stored.dump_stride > 0 {
            output.dump = Some(time(stored.dump_stride));
            output.dump_format = match stored.dump_format.as_deref() {
                Some("xyz") => dump::DumpFormat::Xyz,
                Some("lammps") => dump::DumpFormat::Lammps,
                _ => dump::DumpFormat::Vtp,
            };
            output.vtp_encoding =
                <dump::VtpEncoding as clap::ValueEnum>::from_str(stored_encoding, false).ok();
        }
        Ok(())
    }
}

/// Carries the run's `OutputSettings` in its checkpoints.
struct SettingsAttachment(Vec<u8>);

impl grains::observe::Observer<CliError> for SettingsAttachment {
    fn after_step(&mut self, _world: &World) -> CliResult<runner::observers::Flow> {
        Ok(runner::observers::Flow::Continue)
    }

    fn attachment(&self) -> Option<(String, Vec<u8>)> {
        Some((OUTPUT_SETTINGS.to_string(), self.0.clone()))
    }
}

impl runner::observers::Output for SettingsAttachment {}

/// What a run leaves in its folder: a new run into a folder holding them would mix its files
/// with the old ones.
const RUN_OUTPUTS: [&str; 6] = [
    "state.ckpt",
    "manifest.json",
    "cg.acc",
    "series.csv",
    "dump",
    "frames",
];

/// Refuses a folder holding a previous run's outputs, or (with `--overwrite`) removes them.
fn clear_previous(out: &std::path::Path, overwrite: bool) -> CliResult<()> {
    let present: Vec<&str> = RUN_OUTPUTS
        .into_iter()
        .filter(|name| std::fs::symlink_metadata(out.join(name)).is_ok())
        .collect();
    if present.is_empty() {
        return Ok(());
    }
    if !overwrite {
        return Err(CliError::BadInput(format!(
            "{} holds a previous run's outputs ({}): use another --out, add --overwrite to \
             remove them, or continue it with `grains resume`",
            out.display(),
            present.join(", ")
        )));
    }
    for name in present {
        let path = out.join(name);
        let is_dir = std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir());
        let removed = if is_dir {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        removed.map_err(|e| crate::error::io_failure(&path, e))?;
    }
    Ok(())
}

/// Steps between records of an `--every`-style option (0 = none).
pub fn series_stride(every: Option<f64>, dt: f64, flag: &str) -> CliResult<u64> {
    match every {
        None => Ok(0),
        Some(t) if t.is_finite() && t > 0.0 => Ok(((t / dt).round() as u64).max(1)),
        Some(t) => Err(CliError::BadInput(format!(
            "invalid {flag} = {t}: allowed a time > 0"
        ))),
    }
}

/// Refuses a run past the step bound (2^53, from the world's step) and, without `--force`,
/// one whose `--frames` or `--dump` would write more than `MAX_OUTPUT_FILES` files.
fn check_limits(world: &World, steps: u64, output: &OutputArgs) -> CliResult<()> {
    let from = world.step_number();
    if from
        .checked_add(steps)
        .is_none_or(|end| end > args::MAX_STEPS)
    {
        return Err(CliError::BadInput(format!(
            "invalid steps = {steps} from step {from}: allowed a run ending at step 2^53 ({}) \
             or before",
            args::MAX_STEPS
        )));
    }
    let dt = world.dt();
    for (flag, every) in [("--frames", output.frames), ("--dump", output.dump)] {
        let stride = series_stride(every, dt, flag)?;
        if stride == 0 || output.force {
            continue;
        }
        let t = every.unwrap_or_default();
        if t < 0.5 * dt {
            return Err(CliError::BadInput(format!(
                "invalid {flag} = {t:e}: shorter than one step (dt = {dt:e}), a file every step; \
                 allowed an interval >= dt / 2, or give --force"
            )));
        }
        let files = steps / stride;
        if files > args::MAX_OUTPUT_FILES {
            return Err(CliError::BadInput(format!(
                "invalid {flag} = {}: {files} files over {steps} steps (one every {stride} steps \
                 of dt = {dt:e}); allowed at most {} without --force",
                every.unwrap_or_default(),
                args::MAX_OUTPUT_FILES
            )));
        }
    }
    Ok(())
}

/// The shared tail of `run` and `resume`: how many steps (the given duration, or to the end of
/// averaging), the step loop with its files, and the `digest` line. `lock`: the output
/// folder's, held until the run ends.
#[allow(clippy::too_many_arguments)]
fn execute(
    spec: &SceneSpec,
    mut world: World,
    averaging: Option<Averaging>,
    steady_restored: Option<SteadyDetector>,
    reference_restored: Option<Reference>,
    duration: &Duration,
    output: OutputArgs,
    lock: files::WriterLock,
) -> CliResult<()> {
    let settings = OutputSettings::of(&output, world.dt())?;
    let steps = match (
        &averaging,
        duration.steps.is_none() && duration.time.is_none(),
    ) {
        (Some(avg), true) => avg.remaining_steps(&world),
        _ => duration.steps(world.dt())?,
    };
    // A run refused for its size writes nothing: the limits before any folder.
    check_limits(&world, steps, &output)?;
    // The folders the run writes into are checked (no links) before it steps.
    if settings.dump_stride > 0 {
        files::create_subdir(&output.out, "dump")?;
    }
    if settings.frame_stride > 0 {
        files::create_subdir(&output.out, "frames")?;
    }
    let plan = runner::RunPlan {
        steps,
        files: runner::RunFiles::default(),
        progress: None,
        series_stride: series_stride(output.series_every, world.dt(), "--series-every")?,
        frame_stride: series_stride(output.frames, world.dt(), "--frames")?,
        frame_speed_max: output.frame_speed_max,
        dump: match output.dump {
            Some(_) => Some(dump::Dumper::new(
                &output.out,
                series_stride(output.dump, world.dt(), "--dump")?,
                output.dump_format,
                output.vtp_encoding(),
            )),
            None => None,
        },
        until_steady: output.steady.criterion(),
        steady_restored,
        steady_reference: steady_reference(output.steady.reference(), reference_restored)?,
        stop_after_averaging: false,
        rerun_hint: None,
        out: output.out,
        checkpoint_every: output.checkpoint_every,
    };
    let mut attach = SettingsAttachment(serde_json::to_vec(&settings).expect("json"));
    let mut extra: Vec<&mut dyn runner::observers::Output> = Vec::new();
    if settings.any() {
        extra.push(&mut attach);
    }
    runner::drive(spec, &mut world, &plan, averaging, &mut extra)?;
    drop(lock);
    println!("digest {}", world.digest());
    Ok(())
}

pub fn run(a: RunArgs) -> CliResult<()> {
    let spec = load_spec(&a.scene, a.numerics.numerics.as_deref(), &a.set, a.seed)?;
    let lock = files::WriterLock::take(&a.output.out, files::LOCK)?;
    clear_previous(&a.output.out, a.overwrite)?;
    let (spec, world) = match &a.init {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))?;
            let lammps = crate::lammps_data::is_lammps_data(&text);
            if !lammps && !a.init_fixed_type.is_empty() {
                return Err(CliError::BadInput(format!(
                    "invalid --init-fixed-type with {}: it applies to a LAMMPS data file; a CSV \
                     file says which grains are fixed in its `fixed` column",
                    path.display()
                )));
            }
            let rows = if lammps {
                crate::lammps_data::parse(
                    path,
                    &text,
                    &a.init_fixed_type,
                    spec.domain().length,
                    spec.material.density,
                )?
            } else {
                files::parse_particles_csv(path, &text)?
            };
            spec.world_from_rows(&rows)?
        }
        None => {
            let world = spec.build()?;
            (spec, world)
        }
    };
    let averaging = match a.output.averaging.plan() {
        Some(p) => Some(Averaging::new(&spec, &world, &p)?),
        None => None,
    };
    execute(
        &spec,
        world,
        averaging,
        None,
        None,
        &a.duration,
        a.output,
        lock,
    )
}

pub fn resume(mut a: ResumeArgs) -> CliResult<()> {
    let lock = files::WriterLock::take(&a.output.out, files::LOCK)?;
    let ck = files::read_checkpoint(&a.checkpoint)?;
    let world = World::restore(&ck)?;
    let averaging = match (ck.attachment(ATTACHMENT), a.output.averaging.plan()) {
        (Some(bytes), None) => {
            let avg = Averaging::decode(bytes)
                .map_err(|e| CliError::BadInput(format!("{}: {e}", a.checkpoint.display())))?;
            avg.validate_for(&ck.spec)?;
            Some(avg)
        }
        (None, Some(p)) => Some(Averaging::new(&ck.spec, &world, &p)?),
        (None, None) => None,
        (Some(_), Some(_)) => {
            return Err(CliError::BadInput(
                "the checkpoint is already averaging: resume it without --settle/--average".into(),
            ))
        }
    };
    // A run stopped before its `--until-steady` detector decided continues its windows.
    let restored = ck
        .attachment(grains::cg::steady::ATTACHMENT)
        .map(SteadyDetector::decode)
        .transpose()?;
    if let (Some(d), Some(c)) = (&restored, a.output.steady.criterion()) {
        if !d.follows(&c, world.dt()) {
            return Err(CliError::BadInput(format!(
                "--steady-window {:?} --steady-windows {} --steady-tolerance {:?} differ from \
                 the checkpoint's steady detector (--steady-window {:?} --steady-windows {} \
                 --steady-tolerance {:?}): resume with its settings to continue its windows",
                c.window,
                c.windows,
                c.tolerance,
                d.window_steps as f64 * world.dt(),
                d.windows,
                d.tolerance
            )));
        }
    }
    let reference = ck
        .attachment(grains::cg::bracket::ATTACHMENT)
        .map(Reference::decode)
        .transpose()?;
    if let Some(bytes) = ck.attachment(OUTPUT_SETTINGS) {
        let stored: OutputSettings = serde_json::from_slice(bytes).map_err(|e| {
            CliError::BadInput(format!(
                "{}: its output settings cannot be read ({e})",
                a.checkpoint.display()
            ))
        })?;
        OutputSettings::continue_with(&stored, &mut a.output, world.dt())?;
    }
    execute(
        &ck.spec,
        world,
        averaging,
        restored,
        reference,
        &a.duration,
        a.output,
        lock,
    )
}
