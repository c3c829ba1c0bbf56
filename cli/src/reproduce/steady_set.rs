//! The steady checkpoints the quick profile starts from: made by
//! `grains reproduce --profile quick --make-steady [--out DIR]` (each one is exactly
//! `grains run --numerics fast --scene S --set K=V --until-steady …`, the command recorded next
//! to it), and verified by state digest against the manifest compiled into this binary before
//! use, so a stale or edited file is refused rather than silently averaged.

use crate::error::{CliError, CliResult};
use crate::files;
use crate::runner::{self, RunPlan};
use grains::reproduce::plan::steady_file;
use grains::reproduce::{Case, Profile};
use grains::{SceneSpec, World};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The shipped manifest (`golden/steady/quick/manifest.toml`), compiled in.
const SHIPPED: &str = include_str!("../../../golden/steady/quick/manifest.toml");

/// Where the shipped checkpoints live in a checkout.
pub fn default_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../golden/steady/quick")
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Entry {
    pub case: String,
    pub file: String,
    /// State digest of the checkpoint.
    pub digest: String,
    /// Simulated time of the checkpoint, and when the criterion was met (None: not met by the
    /// longest allowed run; the case is then reported as not steady).
    pub time: f64,
    pub steady_at: Option<f64>,
    pub command: String,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Manifest {
    #[serde(default)]
    pub checkpoint: Vec<Entry>,
}

pub fn shipped() -> CliResult<Manifest> {
    toml::from_str(SHIPPED)
        .map_err(|e| CliError::Failure(format!("the compiled-in steady manifest is corrupt: {e}")))
}

/// The command that makes one case's checkpoint (what `--make-steady` runs in-process).
fn command(case: &Case) -> String {
    let c = case.steady_generation();
    let sets: String = case
        .sets
        .iter()
        .map(|(k, v)| format!(" --set {k}={v}"))
        .collect();
    format!(
        "grains run --numerics fast --scene {}{sets} --until-steady --time {} --steady-window {} \
         --steady-windows {} --steady-tolerance {} --out DIR",
        case.geometry.name(),
        c.max_settle,
        c.window,
        c.windows,
        c.tolerance
    )
}

/// Makes every given quick case's steady checkpoint in `out` (cases in parallel), and its
/// manifest; with `keep_others`, the entries of `out`'s manifest for other cases stay.
pub fn make(cases: &[Case], out: &Path, keep_others: bool) -> CliResult<()> {
    files::create_dir(out)?;
    let entries: Vec<CliResult<Entry>> = cases
        .par_iter()
        .with_max_len(1)
        .map(|case| {
            let spec = case.spec(Profile::Quick)?;
            let mut world = spec.build()?;
            let c = case.steady_generation();
            let work = out.join(format!("{}.run", case.name));
            let plan = RunPlan {
                files: runner::RunFiles {
                    label: case.name.clone(),
                    ..Default::default()
                },
                series_stride: ((1.0 / world.dt()).round() as u64).max(1),
                until_steady: Some(c),
                ..RunPlan::bare(
                    (c.max_settle / world.dt()).round() as u64,
                    work.clone(),
                    case.name.clone(),
                    60.0,
                    "rerun `--make-steady`: it makes this case over",
                )
            };
            let outcome = runner::run(&spec, &mut world, &plan, None);
            let steady_at = match outcome {
                Ok(()) => Some(world.time()),
                Err(CliError::NotSteady(m)) => {
                    eprintln!("{}: {m}", case.name);
                    None
                }
                Err(e) => return Err(e),
            };
            let file = steady_file(case);
            let bytes = std::fs::read(work.join("state.ckpt"))
                .map_err(|e| crate::error::io_failure(&work, e))?;
            files::write_atomic(&out.join(&file), &bytes)?;
            eprintln!(
                "{}: t = {:.1}, {}",
                case.name,
                world.time(),
                if steady_at.is_some() {
                    "steady"
                } else {
                    "NOT steady"
                }
            );
            Ok(Entry {
                case: case.name.clone(),
                file,
                digest: world.digest(),
                time: world.time(),
                steady_at,
                command: command(case),
            })
        })
        .collect();
    let mut made: Vec<Entry> = entries.into_iter().collect::<CliResult<_>>()?;
    if keep_others {
        let text = std::fs::read_to_string(out.join("manifest.toml")).unwrap_or_default();
        let old: Manifest = toml::from_str(&text).unwrap_or_default();
        let mut merged: Vec<Entry> = old
            .checkpoint
            .into_iter()
            .filter(|e| !made.iter().any(|m| m.case == e.case))
            .collect();
        merged.append(&mut made);
        // Report order (the plan's).
        let order: Vec<String> = super::cases(Profile::Quick)
            .into_iter()
            .map(|c| c.name)
            .collect();
        merged.sort_by_key(|e| {
            order
                .iter()
                .position(|n| *n == e.case)
                .unwrap_or(usize::MAX)
        });
        made = merged;
    }
    let manifest = Manifest { checkpoint: made };
    let text = format!(
        "# Steady checkpoints of the quick profile. Made by\n#   grains reproduce --profile quick \
         --make-steady --steady-dir golden/steady/quick [--only PREFIX]\n# (each entry's `command` makes that one \
         alone; the run directories *.run/ hold their series.csv and are not kept).\n\n{}",
        toml::to_string(&manifest).expect("manifest serialises")
    );
    files::write_atomic(&out.join("manifest.toml"), text.as_bytes())?;
    println!(
        "wrote {} checkpoints and manifest.toml to {}",
        manifest.checkpoint.len(),
        out.display()
    );
    Ok(())
}

/// The shipped steady state of `case` (its spec and world), verified against the compiled-in
/// digest.
pub fn load(case: &Case, dir: &Path, manifest: &Manifest) -> CliResult<(SceneSpec, World, Entry)> {
    let entry = manifest
        .checkpoint
        .iter()
        .find(|e| e.case == case.name)
        .ok_or_else(|| {
            CliError::Failure(format!(
                "no shipped steady checkpoint for {} in this build: make them with `grains \
                 reproduce --profile quick --make-steady` and rebuild",
                case.name
            ))
        })?;
    let path = dir.join(&entry.file);
    let ck = files::read_checkpoint(&path)?;
    let world = World::restore(&ck)?;
    let digest = world.digest();
    if digest != entry.digest {
        return Err(CliError::Failure(format!(
            "{}: state digest {digest} differs from the shipped manifest's {} (the file was \
             changed or is from another build): restore it from the repository or regenerate \
             with `grains reproduce --profile quick --make-steady`",
            path.display(),
            entry.digest
        )));
    }
    let expected = case.spec(Profile::Quick)?;
    if !ck.spec.same_identity(&expected) {
        return Err(CliError::Failure(format!(
            "{}: its scene spec is not the quick profile's {} case",
            path.display(),
            case.name
        )));
    }
    Ok((ck.spec, world, entry.clone()))
}
