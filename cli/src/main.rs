//! `grains`: the command-line front end. Commands, files, progress; no physics here.

mod args;
mod base64;
mod cmd;
mod dump;
mod error;
mod fields_out;
mod figures;
mod files;
mod interrupt;
mod lammps_data;
mod manifest;
mod runner;

use clap::{Parser, Subcommand};
use error::{CliError, CliResult};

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
    Scene(cmd::scene::SceneArgs),
    /// Run a scene from its preparation (or an init file) and write DIR/state.ckpt.
    Run(cmd::run::RunArgs),
    /// Continue a checkpoint bit for bit.
    Resume(cmd::run::ResumeArgs),
    /// Print the state digest of a checkpoint.
    Digest(cmd::checkpoint::DigestArgs),
    /// Run replicas in parallel (resumable, shardable); writes DIR/part-I-of-N.acc.
    Ensemble(cmd::ensemble::EnsembleArgs),
    /// Merge accumulator parts (any order, any shard layout, same bytes).
    Merge(cmd::merge::MergeArgs),
    /// Continuum fields (CSV + VTK) with errors from an accumulator file.
    Fields(cmd::fields::FieldsArgs),
    /// Determinism audit: every variant of the golden jobs this machine can run; exit 0 only
    /// if all match.
    Audit(cmd::audit::AuditArgs),
    /// Bounded fuzz run of a decoder: checkpoint | accumulator | scene.
    Fuzz(cmd::fuzz::FuzzArgs),
    /// Studies: the engine's accuracy and stability, the friction calibration, the intruder
    /// placement, numerics and ensemble comparisons, decorrelation times, plane shear.
    Study(cmd::study::StudyArgs),
    /// Fit mu(I) and phi(I) to the kept cells of fields files.
    ///
    /// The laws (the paper's Eqs. 2 and 3), with I the inertial number, mu = |tau|/P and phi
    /// the solid fraction of each cell:
    ///
    ///   mu(I)  = mu_s + (mu_m - mu_s) / (1 + I0/I)   Jop, Forterre & Pouliquen, Nature 441, 727 (2006)
    ///   phi(I) = phi_m - b I^n                       Hatano, Phys. Rev. E 75, 060301 (2007)
    ///
    /// Cells: the rows of each fields.csv with keep = 1 (past the filters of `grains fields`),
    /// all files pooled; a cell without an error takes the median error of the others, one
    /// with I <= 0 is dropped; each law needs at least 4 cells.
    ///
    /// Method: weighted Levenberg-Marquardt on the effective variance
    /// sigma^2 = sigma_y^2 + (dy/dI)^2 sigma_I^2 (a first fit gives the slope dy/dI). Errors
    /// are the formal ones scaled by sqrt(chi2_red); they count the cells as independent,
    /// which neighbouring cells of one run are not (`grains reproduce` adds jackknife errors
    /// over time blocks or replicas). A law whose parameter ends undetermined (error >= |value|)
    /// or outside its range (mu_s, mu_m in (0, 5), I0 in (0, 100); phi_m in (0, 1), b in
    /// (0, 100), n in (0.05, 10)) is reported as not fitted, with the reason.
    ///
    /// Output: one line per law on stdout, `mu(I): mu_s = V ± E, mu_m = ..., I0 = ...
    /// (chi2_red X, N points)`, and --out FILE.json: "sources", "note", and "mu_of_i" and
    /// "phi_of_i", each {model, names, values, errors, chi2_reduced, points} or {error}.
    /// Exit 0: both laws fitted; 2: too few cells (nothing written); 1: a law not fitted
    /// (after the JSON is written). The silo's Beverloo fit and the incline's Bagnold
    /// profiles are in `grains reproduce`'s fits.json, not here.
    #[command(verbatim_doc_comment)]
    Fit(cmd::fit::FitArgs),
    /// Timed steps on a flowing state; last line `particle-steps/s <number>`.
    Bench(cmd::bench::BenchArgs),
    /// Draw a checkpoint's particles to scale as SVG or PNG (the paper's Fig. 1).
    Render(cmd::checkpoint::RenderArgs),
    /// The paper's study end to end: runs, fields, fits, figures and report.md/html in DIR.
    Reproduce(cmd::reproduce::ReproduceArgs),
    /// Write a checkpoint's particles: CSV (id,x,y,vx,vy,omega,radius,fixed), a LAMMPS data
    /// file, extended XYZ or VTP.
    Export(cmd::checkpoint::ExportArgs),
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
    interrupt::end_on_closed_output();
    figures::register_font();
    if let Some(seconds) = cli.command.log_every() {
        runner::set_log_every(seconds);
    }
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = cli.command.threads() {
        if t == 0 {
            eprintln!("error: invalid --threads = 0: allowed an integer >= 1");
            std::process::exit(2);
        }
        pool = pool.num_threads(t);
    }
    let pool = match pool.build() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: the worker threads do not start ({e}): give fewer with --threads");
            std::process::exit(1);
        }
    };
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
            Command::Audit(a) => a.threads.threads,
            Command::Study(a) => a.threads,
            _ => None,
        }
    }

    /// The `--log-every` of the commands that print a run's progress.
    fn log_every(&self) -> Option<u64> {
        match self {
            Command::Run(a) => Some(a.log_every.log_every),
            Command::Resume(a) => Some(a.log_every.log_every),
            Command::Ensemble(a) => Some(a.log_every.log_every),
            Command::Reproduce(a) => Some(a.log_every.log_every),
            _ => None,
        }
    }
}

fn dispatch(command: Command) -> CliResult<()> {
    match command {
        Command::Scenes => cmd::scene::list(),
        Command::Scene(a) => cmd::scene::run(a),
        Command::Run(a) => cmd::run::run(a),
        Command::Resume(a) => cmd::run::resume(a),
        Command::Digest(a) => cmd::checkpoint::digest(a),
        Command::Ensemble(a) => cmd::ensemble::run(a),
        Command::Merge(a) => cmd::merge::run(a),
        Command::Fields(a) => cmd::fields::run(a),
        Command::Audit(a) => cmd::audit::run(a),
        Command::Fuzz(a) => cmd::fuzz::run(a),
        Command::Study(a) => cmd::study::run(a),
        Command::Fit(a) => cmd::fit::run(a),
        Command::Bench(a) => cmd::bench::run(a),
        Command::Render(a) => cmd::checkpoint::render(a),
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Export(a) => cmd::checkpoint::export(a),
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
