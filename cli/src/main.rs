//! `grains`: the command-line front end. Commands, files, progress; no physics here.

mod args;
mod audit;
mod base64;
mod bench;
mod calibrate;
mod dump;
mod ensemble;
mod error;
mod fields_out;
mod figures;
mod files;
mod fit_cmd;
mod fuzz;
mod interrupt;
mod lammps_data;
mod manifest;
mod numerics_cmd;
mod placement;
mod render;
mod reproduce;
mod runner;
mod study;

use clap::{Args, Parser, Subcommand};
use error::{CliError, CliResult};
use grains::cg::averaging::{AveragingPlan, ATTACHMENT};
use grains::cg::filters::FilterOptions;
use grains::cg::steady::{SteadyCriterion, SteadyDetector};
use grains::cg::Averaging;
use grains::{SceneKind, SceneSpec, World};
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "grains",
    version,
    about = "Deterministic 2D DEM of frictional disks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// `--threads`, on the commands that compute.
#[derive(Args, Clone, Copy)]
struct ThreadsArg {
    /// Worker threads (default: all cores). Never changes a bit of the results.
    #[arg(long)]
    threads: Option<usize>,
}

/// `--numerics`, on the commands that build a scene.
#[derive(Args)]
struct NumericsArg {
    /// Numerics applied before any --set: paper (k_n 1e6, dt t_c/50: the paper's, the
    /// default) | fast (k_n 1e6, t_c/10: the quick reproduction's) | soft (k_n 1e5, t_c/20).
    /// See docs/numerics-comparison.md.
    #[arg(long, value_name = "paper|fast|soft")]
    numerics: Option<String>,
}

#[derive(Subcommand)]
enum Command {
    /// List the built-in scenes.
    Scenes,
    /// Scene specs.
    Scene {
        #[command(subcommand)]
        action: SceneAction,
    },
    /// Run a scene from its preparation (or an init file) and write DIR/state.ckpt.
    Run(RunArgs),
    /// Continue a checkpoint bit for bit.
    Resume(ResumeArgs),
    /// Print the state digest of a checkpoint.
    Digest {
        /// A checkpoint file (state.ckpt of a run).
        checkpoint: PathBuf,
    },
    /// Run replicas in parallel (resumable, shardable); writes DIR/part-I-of-N.acc.
    Ensemble(EnsembleArgs),
    /// Merge accumulator parts (any order, any shard layout, same bytes).
    Merge {
        /// The parts (part-I-of-N.acc of each shard), in any order.
        parts: Vec<PathBuf>,
        /// The merged accumulator (its manifest goes beside it, extension .manifest.json).
        #[arg(long)]
        out: PathBuf,
        /// Accept an ensemble with missing replicas (they are listed in the output).
        #[arg(long)]
        allow_missing: bool,
    },
    /// Continuum fields (CSV + VTK) with errors from an accumulator file.
    Fields(FieldsArgs),
    /// Determinism audit: every variant of the golden jobs this machine can run; exit 0 only
    /// if all match.
    Audit {
        /// Only these scenes (repeatable; default all).
        #[arg(long)]
        scene: Vec<String>,
        /// Fewer restart rows.
        #[arg(long)]
        quick: bool,
        #[command(flatten)]
        threads: ThreadsArg,
    },
    /// Bounded fuzz run of a decoder: checkpoint | accumulator | scene.
    Fuzz {
        /// checkpoint | checkpoint-resealed (mutants get a fresh checksum, so the decoding and
        /// validation behind it are fuzzed) | accumulator | scene.
        #[arg(long)]
        target: String,
        /// Wall seconds to fuzz for.
        #[arg(value_parser = args::non_negative, long, default_value_t = 60.0)]
        seconds: f64,
        /// Seed of the mutations (a run is reproducible from it).
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Accuracy against cost, and stability limits of the timestep.
    Study {
        /// Worker threads of every study (default: all cores). Never changes a bit.
        #[arg(long, global = true)]
        threads: Option<usize>,
        #[command(subcommand)]
        which: StudyKind,
    },
    /// Fit mu(I) and phi(I) to the kept cells of fields files.
    Fit {
        /// fields.csv files (from `grains fields`); only their kept cells are fitted.
        fields: Vec<PathBuf>,
        /// Output JSON with the fitted parameters, errors and reduced chi-square.
        #[arg(long)]
        out: PathBuf,
    },
    /// Timed steps on a flowing state; last line `particle-steps/s <number>`.
    Bench(BenchArgs),
    /// Draw a checkpoint's particles to scale as SVG or PNG (the paper's Fig. 1).
    Render {
        /// The checkpoint to draw.
        checkpoint: PathBuf,
        /// Output image (.svg or .png).
        #[arg(long)]
        out: PathBuf,
        /// speed | id | kind
        #[arg(long, default_value = "speed")]
        color: String,
    },
    /// The paper's study end to end: runs, fields, fits, figures and report.md/html in DIR.
    Reproduce(ReproduceArgs),
    /// Write a checkpoint's particles as CSV (id,x,y,vx,vy,omega,radius,fixed).
    Export {
        /// The checkpoint to export.
        checkpoint: PathBuf,
        /// Output CSV file (readable by `grains run --init`).
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum StudyKind {
    /// Scan the friction law's gamma_t on the incline at several angles: steady or not, time to
    /// steady, lowest steady angle, mu_s and phi per setting; calibrate.csv + chart in DIR
    /// (resumable: finished runs are kept).
    Calibrate(calibrate::CalibrateArgs),
    /// Analyse an intruder height scan (scripts/intruder-scan.sh): psi just above the
    /// intruder, stagnant area, span of I and the mu(I) fit's I0 per height, and the default
    /// height by the stated rule; placement.json/csv/md in --out.
    IntruderPlacement(placement::PlacementArgs),
    /// Compare two accumulators of one quick-plan case averaged alike under two numerics (the
    /// report's quick-against-paper table and Holm's test, for any pair).
    NumericsCompare(numerics_cmd::NumericsArgs),
    /// Sweep t_c/dt, kn and scheme; cost and errors (collision, gas, steady incline flow).
    Accuracy {
        /// A steady incline checkpoint to start every setting from (default: the shipped
        /// golden/steady/incline19.ckpt, digest-checked).
        #[arg(long)]
        from: Option<PathBuf>,
        /// Two settings on a small incline: checks the pipeline, not the numbers.
        #[arg(long)]
        quick: bool,
        /// Output directory (accuracy.csv, accuracy.svg).
        #[arg(long)]
        out: PathBuf,
    },
    /// Largest stable dt/t_c per scheme for a dense pile and a high-speed impact.
    Stability {
        /// Coarse bisection (30 %): checks the pipeline.
        #[arg(long)]
        quick: bool,
        /// Output directory (stability.csv, stability.svg).
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum SceneAction {
    /// Print a scene's full TOML with every default filled in.
    Show {
        /// A built-in scene (box | incline | intruder | silo) or a scene TOML file.
        name: String,
        /// Override a scene parameter (repeatable), e.g. --set theta=18.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        #[command(flatten)]
        numerics: NumericsArg,
    },
}

#[derive(Args)]
struct Duration {
    /// Number of steps to run.
    #[arg(long, conflicts_with = "time")]
    steps: Option<u64>,
    /// Simulated time to run (rounded to whole steps).
    #[arg(long)]
    time: Option<f64>,
}

impl Duration {
    fn steps(&self, dt: f64) -> CliResult<u64> {
        match (self.steps, self.time) {
            (Some(s), None) => Ok(s),
            (None, Some(t)) if t.is_finite() && t >= 0.0 => Ok(libm_round(t / dt)),
            (None, Some(t)) => Err(CliError::BadInput(format!(
                "invalid --time = {t}: allowed a finite time >= 0"
            ))),
            _ => Err(CliError::BadInput("give --steps N or --time T".into())),
        }
    }
}

fn libm_round(x: f64) -> u64 {
    x.round() as u64
}

#[derive(Args)]
struct RunArgs {
    /// Built-in scene name or a scene TOML file.
    #[arg(long)]
    scene: String,
    /// Override a scene parameter (repeatable), e.g. --set theta=18.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Seed of the scene's preparation (default: the scene's own, 1).
    #[arg(long)]
    seed: Option<u64>,
    /// Start from a particle file instead of the scene's preparation: the CSV of `grains
    /// export` (id,x,y,vx,vy,omega,radius,fixed), or a LAMMPS data file (atom style sphere:
    /// `id type diameter density x y z`, optional Velocities section).
    #[arg(long)]
    init: Option<PathBuf>,
    /// With a LAMMPS data file for --init: the atom types whose grains are fixed (repeatable;
    /// default none).
    #[arg(long, requires = "init")]
    init_fixed_type: Vec<u32>,
    #[command(flatten)]
    duration: Duration,
    #[command(flatten)]
    output: OutputArgs,
    #[command(flatten)]
    threads: ThreadsArg,
    #[command(flatten)]
    numerics: NumericsArg,
}

/// Where a run writes and what it records, shared by `run` and `resume`.
#[derive(Args)]
struct OutputArgs {
    /// Output directory (state.ckpt, manifest.json, and series/frames/cg.acc when asked for).
    #[arg(long)]
    out: PathBuf,
    /// Wall seconds between periodic checkpoints.
    #[arg(value_parser = args::non_negative, long, default_value_t = 60.0)]
    checkpoint_every: f64,
    /// Write DIR/series.csv (time, kinetic energy, mean velocity, discharged) every this much
    /// simulated time.
    #[arg(value_parser = args::positive, long)]
    series_every: Option<f64>,
    /// Write DIR/frames/frame-STEP.png (a snapshot coloured by speed) every this much simulated
    /// time: the frames of an animation (e.g. `ffmpeg -pattern_type glob -i 'frames/*.png'`).
    #[arg(value_parser = args::positive, long)]
    frames: Option<f64>,
    /// The frames' colour scale: the speed (in √(gd)) at the top of the ramp, the same for
    /// every frame (default: kept in DIR/frames/view.json from the first frame, whose largest
    /// speed it rounds up).
    #[arg(value_parser = args::positive, long, requires = "frames")]
    frame_speed_max: Option<f64>,
    /// Write every grain's id, radius, position, velocity, ω, fixed flag and speed to
    /// DIR/dump/particles-STEP.EXT every this much simulated time (for ParaView or OVITO).
    #[arg(value_parser = args::positive, long)]
    dump: Option<f64>,
    /// Format of --dump: vtp (ParaView; with DIR/dump/particles.pvd, the time series) | xyz
    /// (extended XYZ, OVITO) | lammps (LAMMPS dump text, OVITO).
    #[arg(long, value_enum, default_value = "vtp", requires = "dump")]
    dump_format: dump::DumpFormat,
    /// Averaging (for `resume`: only if the checkpoint carries none).
    #[command(flatten)]
    averaging: AveragingArgs,
    #[command(flatten)]
    steady: SteadyArgs,
}

#[derive(Args)]
struct SteadyArgs {
    /// Stop as soon as the flow is steady (the duration is then the most it may run; exit 1
    /// if it is not steady by then): the kinetic energy per grain and the mean speed, averaged
    /// over windows, each have their last --steady-windows means within --steady-tolerance of
    /// their mean and no drift.
    #[arg(long)]
    until_steady: bool,
    /// Window length in simulated time.
    #[arg(long, default_value_t = 50.0)]
    steady_window: f64,
    /// Number of consecutive windows that must agree.
    #[arg(long, default_value_t = 3)]
    steady_windows: u32,
    /// Relative tolerance.
    #[arg(long, default_value_t = 0.03)]
    steady_tolerance: f64,
}

impl SteadyArgs {
    fn criterion(&self) -> Option<SteadyCriterion> {
        self.until_steady.then_some(SteadyCriterion {
            window: self.steady_window,
            windows: self.steady_windows,
            tolerance: self.steady_tolerance,
            max_settle: 0.0,
        })
    }
}

#[derive(Args)]
struct AveragingArgs {
    /// Simulated time to run before coarse-grained averaging starts.
    #[arg(value_parser = args::non_negative, long, requires = "average")]
    settle: Option<f64>,
    /// Simulated time to average over; writes DIR/cg.acc.
    #[arg(value_parser = args::positive, long)]
    average: Option<f64>,
    /// Simulated time between snapshots.
    #[arg(value_parser = args::positive, long, default_value_t = 0.1)]
    sample_every: f64,
    /// Coarse-graining (box kernel) width w in d.
    #[arg(value_parser = args::positive, long, default_value_t = 1.0)]
    cg_width: f64,
    /// Time blocks for the error estimate of a single run.
    #[arg(value_parser = args::count, long, default_value_t = 10)]
    time_blocks: u64,
}

impl AveragingArgs {
    fn plan(&self) -> Option<AveragingPlan> {
        self.average.map(|average| AveragingPlan {
            settle_time: self.settle.unwrap_or(0.0),
            average_time: average,
            sample_every: self.sample_every,
            cg_width: self.cg_width,
            time_blocks: self.time_blocks,
            steady: None,
        })
    }
}

#[derive(Args)]
struct EnsembleArgs {
    /// Built-in scene name or a scene TOML file.
    #[arg(long)]
    scene: String,
    /// Override a scene parameter (repeatable), e.g. --set theta=18.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Number of replicas, each from its own preparation.
    #[arg(value_parser = args::replicas, long)]
    replicas: u64,
    /// Ensemble seed; replica k uses a seed derived from (seed, k).
    #[arg(long)]
    seed: Option<u64>,
    /// Shard I/N of the replicas (default 1/1).
    #[arg(long, default_value = "1/1")]
    shard: String,
    /// Output directory (replicas/, part-I-of-N.acc, manifest-I-of-N.json).
    #[arg(long)]
    out: PathBuf,
    /// Wall seconds between a running replica's checkpoints.
    #[arg(value_parser = args::non_negative, long, default_value_t = 60.0)]
    checkpoint_every: f64,
    /// Simulated time each replica runs before averaging.
    #[arg(value_parser = args::non_negative, long, default_value_t = 0.0)]
    settle: f64,
    /// Simulated time each replica averages over.
    #[arg(value_parser = args::positive, long)]
    average: f64,
    /// Simulated time between snapshots.
    #[arg(value_parser = args::positive, long, default_value_t = 0.1)]
    sample_every: f64,
    /// Coarse-graining (box kernel) width w in d.
    #[arg(value_parser = args::positive, long, default_value_t = 1.0)]
    cg_width: f64,
    /// Discard this shard's replicas made with other settings and start them over (without
    /// it, such replicas are refused, naming the setting that differs).
    #[arg(long)]
    restart: bool,
    #[command(flatten)]
    threads: ThreadsArg,
    #[command(flatten)]
    numerics: NumericsArg,
}

#[derive(Args)]
struct FieldsArgs {
    /// Accumulator file (cg.acc of a run, or a merged ensemble).
    acc: PathBuf,
    /// Output directory (fields.csv, fields.vti).
    #[arg(long)]
    out: PathBuf,
    /// Apply the paper's filters (5 d from boundaries, 10 d below the surface, 1.5% error).
    #[arg(long)]
    paper_filters: bool,
    /// Keep only cells at least this far from a boundary (d).
    #[arg(long)]
    boundary_distance: Option<f64>,
    /// Keep only cells at least this far below the free surface (d).
    #[arg(long)]
    surface_distance: Option<f64>,
    /// Keep only cells whose relative errors of mu, phi, I, f are at most this.
    #[arg(long)]
    max_relative_error: Option<f64>,
}

#[derive(Args)]
struct BenchArgs {
    /// Built-in scene name or a scene TOML file (ignored with --from).
    #[arg(long, default_value = "incline")]
    scene: String,
    /// Override a scene parameter (repeatable); with --from only skin, parallel_threshold and
    /// parallel_min_threads.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Start from this checkpoint instead of preparing the scene.
    #[arg(long)]
    from: Option<PathBuf>,
    /// Simulated time to run before timing (default 20 from a fresh scene, 0 with --from).
    #[arg(value_parser = args::non_negative, long)]
    warmup_time: Option<f64>,
    /// Timed steps.
    #[arg(value_parser = args::count, long, default_value_t = 100_000)]
    steps: u64,
    /// Replicate the starting state this many times along x (incline/box), for size scaling.
    #[arg(value_parser = args::tile, long, default_value_t = 1)]
    tile: u32,
    #[command(flatten)]
    threads: ThreadsArg,
    #[command(flatten)]
    numerics: NumericsArg,
}

#[derive(Args)]
struct ReproduceArgs {
    /// quick (default: one time-blocked run per case from the shipped steady states, about 20
    /// minutes on 2 cores) | paper (the paper's numerics and replica counts; prints its cost
    /// first) | tiny (small scenes for the pipeline's tests; meaningless numbers).
    #[arg(long, default_value = "quick", value_name = "quick|paper|tiny")]
    profile: String,
    /// Output directory (cases/, fields/, figures/, fits.json, report.md/html).
    #[arg(long, default_value = "runs/reproduce")]
    out: PathBuf,
    /// Run only shard I/N of every case's replicas (paper profile); merge by running again
    /// without --shard once every part is in DIR.
    #[arg(long)]
    shard: Option<String>,
    /// Make the quick profile's steady checkpoints (in --steady-dir) instead of reproducing.
    #[arg(long)]
    make_steady: bool,
    /// With --make-steady: only the cases whose name starts with this (e.g. `intruder`); the
    /// other entries of the directory's manifest are kept.
    #[arg(long, requires = "make_steady")]
    only: Option<String>,
    /// Directory of the quick profile's steady checkpoints (default: golden/steady/quick of
    /// the checkout this binary was built from).
    #[arg(long)]
    steady_dir: Option<PathBuf>,
    /// Analyse the finished runs in DIR again (fields, fits, figures, report) without running.
    #[arg(long)]
    analyse_only: bool,
    /// Print the plan and its cost (measured here on a flowing state per scene), then stop.
    #[arg(long)]
    plan_only: bool,
    /// Wall seconds between a running case's checkpoints.
    #[arg(value_parser = args::non_negative, long, default_value_t = 60.0)]
    checkpoint_every: f64,
    /// Compare the verdicts with those of a stored fits.json (e.g. golden/expected/quick/fits.json)
    /// and exit 1 naming every claim whose verdict changed (for a lab's CI).
    #[arg(long)]
    check: Option<PathBuf>,
    #[command(flatten)]
    threads: ThreadsArg,
}

#[derive(Args)]
struct ResumeArgs {
    /// The checkpoint to continue (state.ckpt of a run, or a shipped steady state).
    checkpoint: PathBuf,
    #[command(flatten)]
    duration: Duration,
    #[command(flatten)]
    output: OutputArgs,
    #[command(flatten)]
    threads: ThreadsArg,
}

/// Steps between records of an `--every`-style option (0 = none).
fn series_stride(every: Option<f64>, dt: f64, flag: &str) -> CliResult<u64> {
    match every {
        None => Ok(0),
        Some(t) if t.is_finite() && t > 0.0 => Ok(((t / dt).round() as u64).max(1)),
        Some(t) => Err(CliError::BadInput(format!(
            "invalid {flag} = {t}: allowed a time > 0"
        ))),
    }
}

fn main() {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // Bad input is one line (the contract of exit code 2): clap's first line names
            // the option, the value and, from `args`, the allowed range.
            // Its first paragraph (a list of missing arguments spans several lines) is
            // joined into one line.
            let text = e.to_string();
            let first: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            eprintln!(
                "{}",
                if first.is_empty() {
                    "error: invalid arguments".to_string()
                } else {
                    first.join(" ")
                }
            );
            std::process::exit(2);
        }
    };
    interrupt::install();
    figures::register_font();
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = cli.command.threads() {
        if t == 0 {
            eprintln!("error: invalid --threads = 0: allowed an integer >= 1");
            std::process::exit(2);
        }
        pool = pool.num_threads(t);
    }
    let pool = pool.build().expect("thread pool starts");
    let result = pool.install(|| dispatch(cli.command));
    match result {
        Err(e @ CliError::Interrupted { .. }) => {
            eprintln!("{e}");
            std::process::exit(e.exit_code());
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(e.exit_code());
        }
        Ok(()) => {}
    }
}

impl Command {
    /// The `--threads` of the commands that take it.
    fn threads(&self) -> Option<usize> {
        match self {
            Command::Run(a) => a.threads.threads,
            Command::Resume(a) => a.threads.threads,
            Command::Ensemble(a) => a.threads.threads,
            Command::Reproduce(a) => a.threads.threads,
            Command::Bench(a) => a.threads.threads,
            Command::Audit { threads, .. } => threads.threads,
            Command::Study { threads, .. } => *threads,
            _ => None,
        }
    }
}

fn dispatch(command: Command) -> CliResult<()> {
    match command {
        Command::Scenes => {
            for k in SceneKind::ALL {
                println!("{:<10} {}", k.name(), k.description());
            }
            Ok(())
        }
        Command::Scene {
            action:
                SceneAction::Show {
                    name,
                    set,
                    numerics,
                },
        } => {
            let spec = load_spec(&name, numerics.numerics.as_deref(), &set, None)?;
            print!("{}", spec.to_toml());
            Ok(())
        }
        Command::Run(a) => run(a),
        Command::Reproduce(a) => reproduce::run(&reproduce::ReproducePlan {
            profile: grains::reproduce::Profile::parse(&a.profile)?,
            out: a.out,
            shard: a.shard,
            make_steady: a.make_steady,
            only: a.only,
            steady_dir: a.steady_dir,
            analyse_only: a.analyse_only,
            plan_only: a.plan_only,
            checkpoint_every: a.checkpoint_every,
            check: a.check,
        }),
        Command::Resume(a) => resume(a),
        Command::Ensemble(a) => {
            let spec = load_spec(&a.scene, a.numerics.numerics.as_deref(), &a.set, a.seed)?;
            ensemble::run(&ensemble::EnsemblePlan {
                spec,
                replicas: a.replicas,
                shard: grains::ensemble::Shard::parse(&a.shard)?,
                averaging: AveragingPlan {
                    settle_time: a.settle,
                    average_time: a.average,
                    sample_every: a.sample_every,
                    cg_width: a.cg_width,
                    time_blocks: 1,
                    steady: None,
                },
                out: a.out,
                checkpoint_every: a.checkpoint_every,
                keep_end_state: false,
                restart: a.restart,
            })
        }
        Command::Merge {
            parts,
            out,
            allow_missing,
        } => ensemble::merge(&parts, &out, allow_missing),
        Command::Fields(a) => {
            let bytes = std::fs::read(&a.acc)
                .map_err(|e| CliError::BadInput(format!("{}: {e}", a.acc.display())))?;
            let acc = grains::cg::Accumulator::decode(&bytes)
                .map_err(|e| CliError::BadInput(format!("{}: {e}", a.acc.display())))?;
            let base = if a.paper_filters {
                FilterOptions::PAPER
            } else {
                FilterOptions::default()
            };
            let opts = FilterOptions {
                boundary_distance: a.boundary_distance.or(base.boundary_distance),
                surface_distance: a.surface_distance.or(base.surface_distance),
                max_relative_error: a.max_relative_error.or(base.max_relative_error),
            };
            let f = fields_out::write(&acc, &opts, &a.out)?;
            println!(
                "fields {} cells, {} samples in {} blocks -> {}",
                f.grid.cells(),
                f.samples,
                f.blocks,
                a.out.display()
            );
            Ok(())
        }
        Command::Fit { fields, out } => fit_cmd::run(&fields, &out),
        Command::Study {
            which: StudyKind::Accuracy { from, quick, out },
            ..
        } => study::accuracy(from.as_deref(), quick, &out),
        Command::Study {
            which: StudyKind::Stability { quick, out },
            ..
        } => study::stability(quick, &out),
        Command::Study {
            which: StudyKind::Calibrate(a),
            ..
        } => calibrate::run(&a),
        Command::Study {
            which: StudyKind::IntruderPlacement(a),
            ..
        } => placement::run(&a),
        Command::Study {
            which: StudyKind::NumericsCompare(a),
            ..
        } => numerics_cmd::run(&a),
        Command::Audit { scene, quick, .. } => audit::run(&scene, quick),
        Command::Fuzz {
            target,
            seconds,
            seed,
        } => fuzz::run(&target, seconds, seed),
        Command::Bench(a) => {
            let (mut world, default_warmup) = match &a.from {
                Some(path) => {
                    let mut ck = files::read_checkpoint(path)?;
                    if a.numerics.numerics.is_some() {
                        return Err(CliError::BadInput(
                            "--numerics cannot change a restored state (--from): the checkpoint \
                             carries its numerics"
                                .into(),
                        ));
                    }
                    for kv in &a.set {
                        let (k, v) = split_set(kv)?;
                        if !BENCH_FROM_KEYS.contains(&k) {
                            return Err(CliError::BadInput(format!(
                                "--set {k} cannot change a restored state (--from); allowed \
                                 there: {}",
                                BENCH_FROM_KEYS.join(", ")
                            )));
                        }
                        ck.spec.set(k, v)?;
                    }
                    (World::restore(&ck)?, 0.0)
                }
                None => (
                    load_spec(&a.scene, a.numerics.numerics.as_deref(), &a.set, None)?.build()?,
                    20.0,
                ),
            };
            if a.tile > 1 {
                world = world.tiled(a.tile)?;
            }
            let plan = bench::BenchPlan {
                warmup_time: a.warmup_time.unwrap_or(default_warmup),
                steps: a.steps,
            };
            bench::run(&mut world, &plan)
        }
        Command::Digest { checkpoint } => {
            let ck = files::read_checkpoint(&checkpoint)?;
            println!("{}", grains::digest::state_digest(&ck.body.state));
            Ok(())
        }
        Command::Render {
            checkpoint,
            out,
            color,
        } => {
            let world = World::restore(&files::read_checkpoint(&checkpoint)?)?;
            render::render(&world, &color, &out)
        }
        Command::Export { checkpoint, out } => {
            let ck = files::read_checkpoint(&checkpoint)?;
            let world = World::restore(&ck)?;
            files::write_atomic(&out, files::particles_csv(&world).as_bytes())
        }
    }
}

/// The settings `bench --from` may change on a restored state: the neighbour skin and the
/// force-path choice (the state stays valid; the path choice changes no bit).
const BENCH_FROM_KEYS: [&str; 3] = ["skin", "parallel_threshold", "parallel_min_threads"];

/// One `--set KEY=VALUE`, trimmed.
fn split_set(kv: &str) -> CliResult<(&str, &str)> {
    kv.split_once('=')
        .map(|(k, v)| (k.trim(), v.trim()))
        .ok_or_else(|| CliError::BadInput(format!("invalid --set {kv}: allowed KEY=VALUE")))
}

/// A built-in scene by name, or a TOML file, with `--set` and `--seed` applied in order.
fn load_spec(
    scene: &str,
    profile: Option<&str>,
    set: &[String],
    seed: Option<u64>,
) -> CliResult<SceneSpec> {
    let mut spec = if SceneKind::ALL.iter().any(|k| k.name() == scene) {
        SceneSpec::builtin(scene)?
    } else if Path::new(scene).is_file() {
        let text = std::fs::read_to_string(scene)
            .map_err(|e| CliError::BadInput(format!("{scene}: {e}")))?;
        SceneSpec::from_toml(&text).map_err(|e| CliError::BadInput(format!("{scene}: {e}")))?
    } else {
        return Err(CliError::BadInput(format!(
            "invalid --scene = {scene}: allowed box | incline | intruder | silo or a TOML file"
        )));
    };
    if let Some(p) = profile {
        spec.apply_numerics(p)?;
    }
    for kv in set {
        let (k, v) = split_set(kv)?;
        spec.set(k, v)?;
    }
    if let Some(s) = seed {
        spec.seed = s;
    }
    Ok(spec)
}

/// The shared tail of `run` and `resume`: how many steps (the given duration, or to the end of
/// averaging), the step loop with its files, and the `digest` line.
fn execute(
    mut world: World,
    averaging: Option<Averaging>,
    steady_restored: Option<SteadyDetector>,
    duration: &Duration,
    output: OutputArgs,
) -> CliResult<()> {
    let steps = match (
        &averaging,
        duration.steps.is_none() && duration.time.is_none(),
    ) {
        (Some(avg), true) => avg.remaining_steps(&world),
        _ => duration.steps(world.dt())?,
    };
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
            )),
            None => None,
        },
        until_steady: output.steady.criterion(),
        steady_restored,
        stop_after_averaging: false,
        rerun_hint: None,
        out: output.out,
        checkpoint_every: output.checkpoint_every,
    };
    runner::run(&mut world, &plan, averaging)?;
    println!("digest {}", world.digest());
    Ok(())
}

fn run(a: RunArgs) -> CliResult<()> {
    let spec = load_spec(&a.scene, a.numerics.numerics.as_deref(), &a.set, a.seed)?;
    let world = match &a.init {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))?;
            let rows = if lammps_data::is_lammps_data(&text) {
                lammps_data::parse(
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
        None => spec.build()?,
    };
    let averaging = match a.output.averaging.plan() {
        Some(p) => Some(Averaging::new(&world, &p)?),
        None => None,
    };
    execute(world, averaging, None, &a.duration, a.output)
}

fn resume(a: ResumeArgs) -> CliResult<()> {
    let ck = files::read_checkpoint(&a.checkpoint)?;
    let world = World::restore(&ck)?;
    let averaging = match (ck.attachment(ATTACHMENT), a.output.averaging.plan()) {
        (Some(bytes), None) => Some(Averaging::decode(bytes)?),
        (None, Some(p)) => Some(Averaging::new(&world, &p)?),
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
    execute(world, averaging, restored, &a.duration, a.output)
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    /// `grains <cmd> --help` lists no argument without a description, on any command or
    /// subcommand.
    #[test]
    fn every_argument_of_every_command_has_a_help_text() {
        fn walk(cmd: &clap::Command, path: String, missing: &mut Vec<String>) {
            for arg in cmd.get_arguments() {
                let id = arg.get_id().as_str();
                if id != "help" && id != "version" && arg.get_help().is_none() {
                    missing.push(format!("{path} {id}"));
                }
            }
            for sub in cmd.get_subcommands() {
                if sub.get_about().is_none() {
                    missing.push(format!("{path} {} (the command itself)", sub.get_name()));
                }
                walk(sub, format!("{path} {}", sub.get_name()), missing);
            }
        }
        let mut missing = Vec::new();
        walk(&Cli::command(), "grains".into(), &mut missing);
        assert!(missing.is_empty(), "no help text: {missing:#?}");
    }
}
