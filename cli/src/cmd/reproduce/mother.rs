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
use grains::branch::{BranchOrigin, Mother, DEFAULT_KICK};
use grains::cg::bracket::{FromAbove, Reference};
use grains::cg::steady::{self, SteadyCriterion, SteadyDetector};
use grains::{SceneSpec, World};
use grains_study::reproduce::plan::ReferencePlan;
use grains_study::reproduce::{Case, Profile};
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
    /// That run's reference speed and error and its drift, as f64 bits (JSON's decimals need
    /// not read back to the same bits).
    #[serde(default)]
    reference_bits: Option<[u64; 3]>,
    steady: bool,
}

impl Made {
    fn encode(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("encodes")
    }

    /// None for a record no run writes (a criterion out of its ranges): the mother is made anew.
    fn decode(bytes: &[u8]) -> Option<Made> {
        serde_json::from_slice::<Made>(bytes)
            .ok()
            .filter(|m| m.criterion.validate().is_ok())
    }
}

/// A case's mother, and whether it replaced one made for other settings (said in the log;
/// the replicas and parts of the old one are removed by their origin, `runs.rs`).
pub struct Ensured {
    pub mother: Mother,
    pub replaced: bool,
}

/// The mother of `case` (made, resumed or reused from `case_dir/mother/`).
pub fn ensure(
    case: &Case,
    profile: Profile,
    spec: &SceneSpec,
    case_dir: &Path,
    checkpoint_every: f64,
) -> CliResult<Ensured> {
    let settings = MotherSettings::of(case, profile)?;
    ensure_with(case, profile, &settings, spec, case_dir, checkpoint_every)
}

/// Whether a complete set of parts branched from `origin` is of the mother `case` has under
/// this version's settings: the one in `case_dir/mother/` if it was made for them (a mother
/// made for other settings, or of another origin, is not), or, with no mother there, any
/// (parts copied in from the shards' machines are taken as they are).
pub fn parts_are_current(
    case: &Case,
    profile: Profile,
    spec: &SceneSpec,
    case_dir: &Path,
    origin: Option<&BranchOrigin>,
) -> CliResult<bool> {
    let settings = MotherSettings::of(case, profile)?;
    let done = case_dir.join("mother").join("mother.ckpt");
    Ok(match stored(&done, &settings, spec)? {
        Stored::Absent => true,
        Stored::Current(mother) => origin == Some(&mother.origin),
        Stored::Other => false,
    })
}

/// A mother checkpoint file, read against the settings asked.
enum Stored {
    /// None there (or unreadable).
    Absent,
    /// Made for these settings and spec.
    Current(Box<Mother>),
    /// Made for others.
    Other,
}

fn stored(done: &Path, settings: &MotherSettings, spec: &SceneSpec) -> CliResult<Stored> {
    let Ok(ck) = files::read_checkpoint(done) else {
        return Ok(Stored::Absent);
    };
    let made = ck.attachment(ATTACHMENT).and_then(Made::decode);
    Ok(
        match made.filter(|m| m.criterion == settings.criterion && m.above == settings.above) {
            Some(made) if ck.spec.same_identity(spec) => Stored::Current(Box::new(Mother::new(
                spec,
                &ck.spec,
                ck.body.state,
                DEFAULT_KICK,
                Some(made.steady),
            )?)),
            _ => Stored::Other,
        },
    )
}

/// What a mother is run to: the steady criterion and, for a layer, the run from above.
pub(super) struct MotherSettings {
    pub(super) criterion: SteadyCriterion,
    pub(super) above: Option<ReferencePlan>,
}

impl MotherSettings {
    /// The settings this version's plan gives `case`'s mother.
    fn of(case: &Case, profile: Profile) -> CliResult<MotherSettings> {
        let criterion = case
            .mother_criterion(profile)
            .ok_or_else(|| CliError::Failure(format!("{}: not a branched case", case.name)))?;
        Ok(MotherSettings {
            criterion,
            above: case.mother_reference_plan(profile),
        })
    }
}

pub(super) fn ensure_with(
    case: &Case,
    profile: Profile,
    settings: &MotherSettings,
    spec: &SceneSpec,
    case_dir: &Path,
    checkpoint_every: f64,
) -> CliResult<Ensured> {
    let (criterion, above_plan) = (settings.criterion, settings.above);
    let dir = case_dir.join("mother");
    let done = dir.join("mother.ckpt");
    let hint = "rerun the same `grains reproduce` command: it resumes each case";
    let replaced = match stored(&done, settings, spec)? {
        Stored::Current(mother) => {
            eprintln!("{}: mother state made before, kept", case.name);
            return Ok(Ensured {
                mother: *mother,
                replaced: false,
            });
        }
        Stored::Other => {
            eprintln!(
                "{}: {} was made for other settings: making the mother anew",
                case.name,
                done.display()
            );
            // Its run's last state is no start for another: the new mother runs from rest.
            files::remove_if_present(&dir.join("state.ckpt"))?;
            true
        }
        Stored::Absent => false,
    };
    let above: Option<FromAbove> = match &above_plan {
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
            if above.rose() {
                eprintln!(
                    "{}: the run from above rose over its last span ({:+.2} %): it may not bound \
                     the steady speed from above, and the mother's agreement with it proves less",
                    case.name,
                    100.0 * above.drift
                );
            }
            Some(above)
        }
        None => None,
    };
    let reference = above.map(|a| a.reference);
    // A mother run of these settings in progress goes on: the same spec, a detector of this
    // criterion, and this reference to the bit (or none); anything else starts from rest, so
    // a mother's bits never depend on what its directory held before.
    let same_reference = |ck: &grains::checkpoint::Checkpoint| {
        let theirs = ck
            .attachment(grains::cg::bracket::ATTACHMENT)
            .map(|b| Reference::decode(b).map(|r| r.encode()).ok());
        theirs.flatten() == reference.map(|r| r.encode())
    };
    let running = files::read_checkpoint(&dir.join("state.ckpt"))
        .ok()
        .filter(|ck| ck.spec.same_identity(spec) && same_reference(ck))
        .and_then(|ck| {
            let detector = SteadyDetector::decode(ck.attachment(steady::ATTACHMENT)?).ok()?;
            let world = World::restore(&ck).ok()?;
            detector
                .follows(&criterion, world.dt())
                .then_some((world, detector))
        });
    let (mut world, restored) = match running {
        Some((world, detector)) => {
            eprintln!(
                "{}: mother run resumed at t = {:.1}",
                case.name,
                world.time()
            );
            (world, Some(detector))
        }
        None => (spec.build()?, None),
    };
    let total = (criterion.max_settle / world.dt()).round() as u64;
    let plan = RunPlan {
        until_steady: Some(criterion),
        steady_restored: restored,
        steady_reference: reference,
        ..RunPlan::bare(
            total.saturating_sub(world.step_number()),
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
        reference_bits: above.map(|a| {
            let r = a.reference;
            [r.speed.to_bits(), r.error.to_bits(), a.drift.to_bits()]
        }),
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
    let mother = Mother::new(spec, spec, world.state(), DEFAULT_KICK, Some(steady))?;
    Ok(Ensured { mother, replaced })
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains_study::reproduce::plan;

    /// The tiny incline as a branched layer: a criterion it meets in a few time units, and a
    /// run from above of 3 (its reference over the last 1.2, in 6 blocks).
    fn tiny_layer(start_speed: f64, tolerance: f64) -> (Case, MotherSettings, SceneSpec) {
        let case = plan::cases(Profile::Tiny)
            .into_iter()
            .find(|c| c.name == "incline-19.5")
            .expect("a tiny layer");
        let settings = MotherSettings {
            criterion: SteadyCriterion {
                window: 0.5,
                windows: 2,
                tolerance,
                max_settle: 3.0,
            },
            above: Some(ReferencePlan {
                start_speed,
                time: 3.0,
                span: 12,
                blocks: 6,
                sample_every: 0.1,
            }),
        };
        let spec = case.spec(Profile::Tiny).unwrap();
        (case, settings, spec)
    }

    fn made(dir: &Path) -> Made {
        let ck = files::read_checkpoint(&dir.join("mother/mother.ckpt")).unwrap();
        Made::decode(ck.attachment(ATTACHMENT).unwrap()).unwrap()
    }

    /// A layer's mother records the run from above it was held to and that run's reference to
    /// the bit; asked again it is kept, and for another run from above it is made anew (and says
    /// it replaced one, so that the replicas of the old one start over).
    #[test]
    fn a_layers_mother_is_held_to_its_run_from_above_and_remade_for_another() {
        let dir = std::env::temp_dir().join(format!("grains-mother-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (case, settings, spec) = tiny_layer(5.0, 0.9);
        let first = ensure_with(&case, Profile::Tiny, &settings, &spec, &dir, 60.0).unwrap();
        assert!(!first.replaced, "nothing to replace in a new directory");
        let record = made(&dir);
        assert_eq!(record.above, settings.above);
        let alone = dir.join("alone");
        let plan = settings.above.unwrap();
        let a = super::super::reference::run_from_above(
            &case,
            Profile::Tiny,
            &plan,
            &alone,
            60.0,
            false,
            "-",
        )
        .unwrap();
        let r = a.reference;
        assert_eq!(
            record.reference_bits,
            Some([r.speed.to_bits(), r.error.to_bits(), a.drift.to_bits()])
        );
        assert!(record.steady);
        let mother_bytes = std::fs::read(dir.join("mother/mother.ckpt")).unwrap();
        let again = ensure_with(&case, Profile::Tiny, &settings, &spec, &dir, 60.0).unwrap();
        assert!(!again.replaced, "kept, so its replicas stay");
        assert_eq!(again.mother.origin, first.mother.origin);
        assert_eq!(
            std::fs::read(dir.join("mother/mother.ckpt")).unwrap(),
            mother_bytes
        );
        // Made for a criterion it never meets, it runs to its longest and is kept not steady.
        let (_, never, _) = tiny_layer(6.0, 1e-12);
        let never_steady = ensure_with(&case, Profile::Tiny, &never, &spec, &dir, 60.0).unwrap();
        assert!(
            never_steady.replaced,
            "the first mother's replicas must start over"
        );
        assert!(!made(&dir).steady);
        // Asked for other settings again, it is made anew from rest: the mother a fresh
        // directory gives for them (one steady at an early window), not the last run's state.
        let (_, other, _) = tiny_layer(7.0, 0.9);
        let remade = ensure_with(&case, Profile::Tiny, &other, &spec, &dir, 60.0).unwrap();
        assert_eq!(made(&dir).above, other.above);
        let fresh_dir = dir.join("fresh");
        let fresh = ensure_with(&case, Profile::Tiny, &other, &spec, &fresh_dir, 60.0).unwrap();
        assert!(remade.replaced && !fresh.replaced);
        assert_eq!(remade.mother.origin, fresh.mother.origin);
        assert_eq!(
            std::fs::read(dir.join("mother/mother.ckpt")).unwrap(),
            std::fs::read(fresh_dir.join("mother/mother.ckpt")).unwrap()
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
