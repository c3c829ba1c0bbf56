//! The mother run of a branched case (`Start::Branched`): the case from its own preparation
//! until its flow meets the paper's steady criterion, in DIR/cases/NAME/mother/ (resumable:
//! the run driver checkpoints state.ckpt with the steady detector; a rerun goes on from it),
//! ending in mother.ckpt, from which every replica of the case branches.

use crate::error::{CliError, CliResult};
use crate::files;
use crate::runner::{self, RunPlan};
use grains::branch::{Mother, DEFAULT_KICK};
use grains::cg::steady::{self, SteadyDetector};
use grains::reproduce::{Case, Profile};
use grains::{SceneSpec, World};
use std::path::Path;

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
    let dir = case_dir.join("mother");
    let done = dir.join("mother.ckpt");
    if let Ok(ck) = files::read_checkpoint(&done) {
        if ck.spec.same_identity(spec) {
            eprintln!("{}: mother state made before, kept", case.name);
            return Ok(Mother::new(spec, &ck.spec, ck.body.state, DEFAULT_KICK)?);
        }
    }
    // A mother run of these settings in progress goes on; anything else starts from rest.
    let running = files::read_checkpoint(&dir.join("state.ckpt"))
        .ok()
        .filter(|ck| ck.spec.same_identity(spec));
    let (mut world, restored) = match running {
        Some(ck) => {
            let detector = ck
                .attachment(steady::ATTACHMENT)
                .and_then(|b| SteadyDetector::decode(b).ok());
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
        ..RunPlan::bare(
            total.saturating_sub(world.step),
            dir.clone(),
            format!("{} mother", case.name),
            checkpoint_every,
            "rerun the same `grains reproduce` command: it resumes each case",
        )
    };
    match runner::run(spec, &mut world, &plan, None) {
        Ok(()) => {}
        Err(e @ CliError::Interrupted { .. }) => return Err(e),
        Err(CliError::NotSteady(m)) => {
            return Err(CliError::NotSteady(format!(
                "{}: the mother run is not steady within {} time units, so no replica can \
                 branch from it ({m})",
                case.name, criterion.max_settle
            )))
        }
        Err(e) => return Err(CliError::Failure(format!("{} mother: {e}", case.name))),
    }
    files::write_checkpoint(&done, spec, &world, Vec::new())?;
    eprintln!(
        "{}: mother steady at t = {:.1}, replicas branch from it",
        case.name,
        world.time()
    );
    Ok(Mother::new(spec, spec, world.state(), DEFAULT_KICK)?)
}
