//! Every command's arguments (clap) and its `run`: a file per command (`checkpoint` holds the
//! three small ones on a checkpoint: digest, render, export), a folder for the two with
//! subcommands or parts (`study/`, `reproduce/`); main.rs parses and dispatches.
//! Shared here: the `--threads` and `--numerics` options and how a scene is loaded.

pub mod audit;
pub mod bench;
pub mod checkpoint;
pub mod ensemble;
pub mod fields;
pub mod fit;
pub mod fuzz;
pub mod merge;
pub mod reproduce;
pub mod run;
pub mod scene;
pub mod study;

use crate::error::{CliError, CliResult};
use clap::Args;
use grains::{SceneKind, SceneSpec};
use std::path::Path;

/// `--threads`, on the commands that compute.
#[derive(Args, Clone, Copy)]
pub struct ThreadsArg {
    /// Worker threads, 1 to 1024 (default: all cores). Never changes a bit of the results.
    #[arg(long, value_parser = crate::args::threads)]
    pub threads: Option<usize>,
}

/// `--log-every`, on the commands that print a run's progress.
#[derive(Args)]
pub struct LogEveryArg {
    /// Seconds between progress lines when standard error is not a terminal (a batch log;
    /// a terminal gets a bar instead), 1 to 86400.
    #[arg(long, value_name = "SECONDS", value_parser = crate::args::log_every, default_value_t = 60)]
    pub log_every: u64,
}

/// `--numerics`, on the commands that build a scene.
#[derive(Args)]
pub struct NumericsArg {
    /// Numerics applied before any --set: paper (k_n 1e6, dt t_c/50: the paper's, the
    /// default) | fast (k_n 1e6, t_c/10: the quick reproduction's) | soft (k_n 1e5, t_c/20).
    /// See docs/numerics-comparison.md.
    #[arg(long, value_name = "paper|fast|soft")]
    pub numerics: Option<String>,
}

/// One `--set KEY=VALUE`, trimmed.
pub fn split_set(kv: &str) -> CliResult<(&str, &str)> {
    kv.split_once('=')
        .map(|(k, v)| (k.trim(), v.trim()))
        .ok_or_else(|| CliError::BadInput(format!("invalid --set {kv}: allowed KEY=VALUE")))
}

/// A built-in scene by name, or a TOML file, with `--set` and `--seed` applied in order.
pub fn load_spec(
    scene: &str,
    profile: Option<&str>,
    set: &[String],
    seed: Option<u64>,
) -> CliResult<SceneSpec> {
    let mut spec = if SceneKind::ALL.iter().any(|k| k.name() == scene) {
        SceneSpec::builtin(scene)?
    } else if (scene.ends_with(".toml") || scene.contains('/')) && !Path::new(scene).exists() {
        return Err(CliError::BadInput(format!(
            "scene {scene}: no such file (a scene is box | incline | intruder | silo or a TOML file)"
        )));
    } else if Path::new(scene).is_file() {
        let text = std::fs::read_to_string(scene)
            .map_err(|e| CliError::BadInput(format!("{scene}: {e}")))?;
        SceneSpec::from_toml(&text).map_err(|e| CliError::BadInput(format!("{scene}: {e}")))?
    } else {
        return Err(CliError::BadInput(format!(
            "invalid --scene = {scene}: allowed {} or a TOML file",
            SceneKind::names()
        )));
    };
    if let Some(p) = profile {
        spec.apply_numerics(grains::scene::NumericsPreset::parse(p)?)?;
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
