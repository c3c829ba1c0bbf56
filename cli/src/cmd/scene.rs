//! `grains scenes` (the built-in scenes) and `grains scene show` (a full spec).

use super::NumericsArg;
use crate::error::CliResult;
use clap::{Args, Subcommand};
use grains::scene::PARAMETERS;
use grains::SceneKind;

#[derive(Args)]
pub struct SceneArgs {
    #[command(subcommand)]
    action: SceneAction,
}

#[derive(Subcommand)]
enum SceneAction {
    /// Print a scene's full TOML with every default filled in (with --keys: its `--set` keys,
    /// their values and what each takes).
    Show {
        /// A built-in scene (`grains scenes` lists them) or a scene TOML file.
        name: String,
        /// Override a scene parameter (repeatable), e.g. --set theta=18.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        #[command(flatten)]
        numerics: NumericsArg,
        /// List the scene's `--set` keys (key, value, what it takes) instead of its TOML.
        #[arg(long)]
        keys: bool,
    },
}

/// `grains scenes`.
pub fn list() -> CliResult<()> {
    for k in SceneKind::ALL {
        println!("{:<11} {}", k.name(), k.description());
    }
    Ok(())
}

pub fn run(a: SceneArgs) -> CliResult<()> {
    match a.action {
        SceneAction::Show {
            name,
            set,
            numerics,
            keys,
        } => {
            let spec = super::load_spec(&name, numerics.numerics.as_deref(), &set, None)?;
            if keys {
                // The one table `--set` parses with (grains::scene::settings).
                for p in PARAMETERS {
                    if let Some(value) = p.current(&spec) {
                        println!("{:<22} {:<26} {}", p.key, value, p.allowed);
                    }
                }
            } else {
                print!("{}", spec.to_toml());
            }
            Ok(())
        }
    }
}
