//! The steady checkpoints the quick profile starts from: made by
//! `grains reproduce --profile quick --make-steady [--out DIR]` (each one is exactly
//! `grains run --numerics fast --scene S --set K=V --until-steady …`, the command recorded next
//! to it), and verified by state digest against the manifest compiled into this binary before
//! use, so a stale or edited file is refused rather than silently averaged.

use crate::error::{CliError, CliResult};
use crate::files;
use crate::runner::{self, RunPlan};
use grains::cg::bracket::{Agreement, FromAbove, Reference};
use grains::cg::steady::{self, SteadyDetector};
use grains::{SceneSpec, World};
use grains_study::reproduce::plan::{steady_file, ReferencePlan};
use grains_study::reproduce::{Case, Profile};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The shipped manifest (`golden/steady/quick/manifest.toml`), compiled in.
const SHIPPED: &str = include_str!("../../../../golden/steady/quick/manifest.toml");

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
    /// A layer's certification from both sides (absent for the silo).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bracket: Option<Bracket>,
}

/// The run from above that a layer's state from rest was compared with (its reference speed
/// and error, and its drift over its last two spans: negative while it comes down), and how
/// the state's last window means agreed with it (relative gap, and the allowance: max(tolerance,
/// 2σ)). The steady speed lies between the two runs only if the one from above was falling
/// (or flat) and the one from rest is below it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Bracket {
    pub command: String,
    pub speed: f64,
    pub error: f64,
    pub drift: f64,
    pub gap: Option<f64>,
    pub allowance: Option<f64>,
}

impl Bracket {
    /// Why the two runs may not bracket the steady speed, if they may not: the one from above
    /// rising by more than twice its error over its last span, or the one from rest above it
    /// by more than that.
    pub fn not_bracketed(&self) -> Option<String> {
        let above = FromAbove {
            reference: Reference {
                speed: self.speed,
                error: self.error,
            },
            drift: self.drift,
        };
        let noise = above.noise();
        if above.rose() {
            return Some(format!(
                "the run from above rose {:.1} % over its last span",
                100.0 * self.drift
            ));
        }
        match self.gap {
            Some(g) if g > noise => Some("the run from rest is above the one from above".into()),
            Some(_) => None,
            None => Some("not compared".into()),
        }
    }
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
fn command(case: &Case, reference: Option<Reference>) -> String {
    let c = case.steady_generation();
    let bracket = reference.map_or(String::new(), |r| {
        format!(
            " --steady-reference {:?} --steady-reference-error {:?}",
            r.speed, r.error
        )
    });
    format!(
        "grains run --numerics fast --scene {}{} --until-steady --time {} --steady-window {} \
         --steady-windows {} --steady-tolerance {}{bracket} --out DIR",
        case.geometry.name(),
        sets(case),
        c.max_settle,
        c.window,
        c.windows,
        c.tolerance
    )
}

fn sets(case: &Case) -> String {
    case.sets
        .iter()
        .map(|s| format!(" --set {}={}", s.key(), s.value_text()))
        .collect()
}

/// The command of a layer case's run from above (its series gives the reference).
fn reference_command(case: &Case, plan: &ReferencePlan) -> String {
    format!(
        "grains run --numerics fast --scene {}{} --set start_speed={} --time {} \
         --series-every {} --out DIR",
        case.geometry.name(),
        sets(case),
        plan.start_speed,
        plan.time,
        plan.sample_every
    )
}

/// Makes one case's steady checkpoint in `out`: for a layer, first the run from above that
/// gives its reference, then the run from rest until steady and in agreement with it.
fn make_case(case: &Case, out: &Path) -> CliResult<Entry> {
    let reference = match case.steady_state_reference_plan() {
        Some(plan) => {
            let work = out.join(format!("{}.above.run", case.name));
            let above = super::reference::run_from_above(
                case,
                Profile::Quick,
                &plan,
                &work,
                60.0,
                true,
                "rerun `--make-steady`: it makes this case over",
            )?;
            Some((plan, above.reference, above.drift))
        }
        None => None,
    };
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
        steady_reference: reference.map(|(_, r, _)| r),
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
    let bytes =
        std::fs::read(work.join("state.ckpt")).map_err(|e| crate::error::io_failure(&work, e))?;
    let agreement = match &reference {
        Some((_, r, _)) => agreement_of(&bytes, r)?,
        None => None,
    };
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
        command: command(case, reference.map(|(_, r, _)| r)),
        bracket: reference.map(|(plan, r, drift)| Bracket {
            command: reference_command(case, &plan),
            speed: r.speed,
            error: r.error,
            drift,
            gap: agreement.map(|a| a.gap),
            allowance: agreement.map(|a| a.allowance),
        }),
    })
}

/// How the checkpoint's last window means agree with the reference.
fn agreement_of(checkpoint: &[u8], r: &Reference) -> CliResult<Option<Agreement>> {
    let ck = grains::checkpoint::Checkpoint::decode(checkpoint)?;
    let Some(bytes) = ck.attachment(steady::ATTACHMENT) else {
        return Ok(None);
    };
    Ok(SteadyDetector::decode(bytes)?.agreement(r))
}

/// Makes every given quick case's steady checkpoint in `out` (cases in parallel), and its
/// manifest; with `keep_others`, the entries of `out`'s manifest for other cases stay.
pub fn make(cases: &[Case], out: &Path, keep_others: bool) -> CliResult<()> {
    files::create_dir(out)?;
    let entries: Vec<CliResult<Entry>> = cases
        .par_iter()
        .with_max_len(1)
        .map(|case| make_case(case, out))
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
        let order: Vec<String> = grains_study::reproduce::cases(Profile::Quick)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper profile's intruder settle (`plan::INTRUDER_CERTIFIED_FROM_REST`) is read off
    /// the shipped quick states: each time there is its state's `steady_at`, to the step.
    #[test]
    fn the_intruder_settle_table_is_the_shipped_states_certified_times() {
        let manifest = shipped().unwrap();
        for (theta, certified) in grains_study::reproduce::plan::INTRUDER_CERTIFIED_FROM_REST {
            let name = format!("intruder-{theta}");
            let entry = manifest
                .checkpoint
                .iter()
                .find(|e| e.case == name)
                .unwrap_or_else(|| panic!("{name} ships"));
            let at = entry.steady_at.expect("certified");
            assert!((at - certified).abs() < 0.01, "{name}: {at} shipped");
        }
    }

    #[test]
    fn a_bracket_says_why_its_runs_may_not_enclose_the_steady_speed() {
        let b = |drift: f64, gap: f64| Bracket {
            command: String::new(),
            speed: 10.0,
            error: 0.05,
            drift,
            gap: Some(gap),
            allowance: Some(0.03),
        };
        // Noise: 2 × 0.05 / 10 = 1 %.
        assert_eq!(b(-0.02, -0.02).not_bracketed(), None);
        assert_eq!(b(0.005, 0.005).not_bracketed(), None, "within the noise");
        assert!(b(0.02, -0.01)
            .not_bracketed()
            .unwrap()
            .contains("rose 2.0 %"));
        assert!(b(-0.01, 0.02)
            .not_bracketed()
            .unwrap()
            .contains("from rest is above"));
    }

    #[test]
    fn every_layer_case_has_a_start_from_above_and_the_silo_none() {
        for case in grains_study::reproduce::cases(Profile::Quick) {
            let layer = case.geometry != grains::SceneKind::Silo;
            assert_eq!(
                case.reference_start_speed().is_some(),
                layer,
                "{}",
                case.name
            );
        }
    }
}
