//! `grains`: the command-line front end. Commands, files, progress; no physics here.

mod args;
mod audit;
mod base64;
mod bench;
mod calibrate;
mod cmd;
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

use clap::{Parser, Subcommand};
use error::{CliError, CliResult};
use grains::{SceneKind, World};
use std::path::PathBuf;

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
    Run(cmd::run::RunArgs),
    /// Continue a checkpoint bit for bit.
    Resume(cmd::run::ResumeArgs),
    /// Print the state digest of a checkpoint.
    Digest {
        /// A checkpoint file (state.ckpt of a run).
        checkpoint: PathBuf,
    },
    /// Run replicas in parallel (resumable, shardable); writes DIR/part-I-of-N.acc.
    Ensemble(cmd::ensemble::EnsembleArgs),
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
    Fields(cmd::fields::FieldsArgs),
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
        threads: cmd::ThreadsArg,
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
    Bench(cmd::bench::BenchArgs),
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
    Reproduce(cmd::reproduce::ReproduceArgs),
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
        numerics: cmd::NumericsArg,
    },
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
            let spec = cmd::load_spec(&name, numerics.numerics.as_deref(), &set, None)?;
            print!("{}", spec.to_toml());
            Ok(())
        }
        Command::Run(a) => cmd::run::run(a),
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Resume(a) => cmd::run::resume(a),
        Command::Ensemble(a) => cmd::ensemble::run(a),
        Command::Merge {
            parts,
            out,
            allow_missing,
        } => ensemble::merge(&parts, &out, allow_missing),
        Command::Fields(a) => cmd::fields::run(a),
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
        Command::Bench(a) => cmd::bench::run(a),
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
            let ck = files::read_checkpoint(&checkpoint)?;
            render::render(ck.spec.kind(), &World::restore(&ck)?, &color, &out)
        }
        Command::Export { checkpoint, out } => {
            let ck = files::read_checkpoint(&checkpoint)?;
            let world = World::restore(&ck)?;
            files::write_atomic(&out, files::particles_csv(&world).as_bytes())
        }
    }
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
