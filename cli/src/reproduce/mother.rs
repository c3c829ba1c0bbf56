//! The mother run of a branched case (`Start::Branched`): the case from its own preparation
//! until its flow meets the paper's steady criterion, in DIR/cases/NAME/mother/ (resumable:
//! the run driver checkpoints state.ckpt with the steady detector; a rerun goes on from it),
//! ending in mother.ckpt, from which every replica of the case branches. A layer's mother
//! (`Case::mother_reference_plan`) first runs from above on the same base, in mother/above/
//! (`reference.rs`, resumable), and is steady only once its mean speed also agrees with that
//! run's: the window criterion alone passes a layer from rest several per cent short, and
//! every branch would inherit the deficit. mother.ckpt carries the criterion and reference
//! plan it was run to, the reference, and whether the flow met them (attachment `mother`): a
//! file made to other settings is made anew, and a mother that never became steady is kept,
//! its replicas then counting as not steady (like prepared replicas that never met the
//! criterion).

use crate::error::{CliError, CliResult};
use crate::files;
use crate::runner::{self, RunPlan};
use grains::branch::{Mother, DEFAULT_KICK};
use grains::cg::bracket::Reference;
use grains::cg::steady::{self, SteadyCriterion, SteadyDetector};
use grains::reproduce::plan::ReferencePlan;
use grains::reproduce::{Case, Profile};
use grains::{SceneSpec, World};
use serde::{Deserialize, Serialize};
use std::path::Path;

const ATTACHMENT: &str = "mother";

/// What mother.ckpt records of its making.
#[derive(Serialize, Deserialize, PartialEq)]
struct Made {
    criterion: SteadyCriterion,
    /// The run from above it had to agree with (absent in a silo's mother, and in files made
    /// before layers branched).
    #[serde(default)]
    above: Option<ReferencePlan>,
    /// That run's reference speed and error, as f64 bits (JSON's decimals need not read back
    /// to the same bits).
    #[serde(default)]
    reference_bits: Option<[u64; 2]>,
    steady: bool,
}

impl Made {
    fn encode(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("encodes")
    }

    fn decode(bytes: &[u8]) -> Option<Made> {
        serde_json::from_slice(bytes).ok()
    }
}

/// The mother of `case` (made, resumed or reused from `case_dir/mother/`).
pub fn ensure(
    case: &Case,
    profile: Profile,
    spec: &SceneSpec,
    case_dir: &Path,
    checkpoint_every: f64,
) -> CliResult<Mother> {
    let criterion = case
        .mother_criterion(profile)
        .ok_or_else(|| CliError::Failure(format!("{}: not a branched case", case.name)))?;
    let above_plan = case.mother_reference_plan(profile);
    let dir = case_dir.join("mother");
    let done = dir.join("mother.ckpt");
    let hint = "rerun the same `grains reproduce` command: it resumes each case";
    if let Ok(ck) = files::read_checkpoint(&done) {
        let made = ck.attachment(ATTACHMENT).and_then(Made::decode);
        if let Some(made) = made.filter(|m| m.criterion == criterion && m.above == above_plan) {
            if ck.spec.same_identity(spec) {
                eprintln!("{}: mother state made before, kept", case.name);
                return Ok(Mother::new(
                    spec,
                    &ck.spec,
                    ck.body.state,
                    DEFAULT_KICK,
                    Some(made.steady),
                )?);
            }
        }
        eprintln!(
            "{}: {} was made for other settings: making the mother anew",
            case.name,
            done.display()
        );
    }
    let reference: Option<Reference> = match &above_plan {
        Some(plan) => {
            let above = super::reference::run_from_above(
                case,
                profile,
                plan,
                &dir.join("above"),
                checkpoint_every,
                false,
                hint,
            )?;
            eprintln!(
                "{}: from above at start speed {}: mean speed {:.4} ± {:.4}, drift {:+.2} %",
                case.name,
                plan.start_speed,
                above.reference.speed,
                above.reference.error,
                100.0 * above.drift
            );
            Some(above.reference)
        }
        None => None,
    };
    // A mother run of these settings in progress goes on; anything else starts from rest.
    let running = files::read_checkpoint(&dir.join("state.ckpt"))
        .ok()
        .filter(|ck| ck.spec.same_identity(spec));
    let (mut world, restored) = match running {
        Some(ck) => {
            let detector = ck
                .attachment(steady::ATTACHMENT)
                .map(SteadyDetector::decode)
                .transpose()?;
            let world = World::restore(&ck)?;
            eprintln!(
                "{}: mother run resumed at t = {:.1}",
                case.name,
                world.time()
            );
            (world, detector)
        }
        None => (spec.build()?, None),
    };
    let total = (criterion.max_settle / world.dt()).round() as u64;
    let plan = RunPlan {
        until_steady: Some(criterion),
        steady_restored: restored,
        steady_reference: reference,
        ..RunPlan::bare(
            total.saturating_sub(world.step),
            dir.clone(),
            format!("{} mother", case.name),
            checkpoint_every,
            hint,
        )
    };
    let steady = match runner::run(spec, &mut world, &plan, None) {
        Ok(()) => true,
        Err(e @ CliError::Interrupted { .. }) => return Err(e),
        Err(CliError::NotSteady(_)) => {
            eprintln!(
                "{}: the mother run is NOT steady (by the criterion, and a layer's also by its run \
                 from above) after {} time units: its replicas branch from \
                 it and count as not steady",
                case.name, criterion.max_settle
            );
            false
        }
        Err(e) => return Err(CliError::Failure(format!("{} mother: {e}", case.name))),
    };
    let made = Made {
        criterion,
        above: above_plan,
        reference_bits: reference.map(|r| [r.speed.to_bits(), r.error.to_bits()]),
        steady,
    };
    files::write_checkpoint(
        &done,
        spec,
        &world,
        vec![(ATTACHMENT.to_string(), made.encode())],
    )?;
    if steady {
        eprintln!(
            "{}: mother steady at t = {:.1}, replicas branch from it",
            case.name,
            world.time()
        );
    }
    Ok(Mother::new(
        spec,
        spec,
        world.state(),
        DEFAULT_KICK,
        Some(steady),
    )?)
}
