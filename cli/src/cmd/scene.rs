//! `grains scenes` (the built-in scenes) and `grains scene show` (a full spec).

use super::NumericsArg;
use crate::error::CliResult;
use clap::{Args, Subcommand};
use grains::SceneKind;

#[derive(Args)]
pub struct SceneArgs {
    #[command(subcommand)]
    action: SceneAction,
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
        } => {
            let spec = super::load_spec(&name, numerics.numerics.as_deref(), &set, None)?;
            print!("{}", spec.to_toml());
            Ok(())
        }
    }
}
