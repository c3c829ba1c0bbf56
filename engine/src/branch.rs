//! Replicas branched from a mother state. The paper asks only that each run of an ensemble
//! begin from a different configuration; a replica made by preparing a loose packing and
//! letting it settle pays the whole settle (300–2500 time units on the incline) every time.
//! A branched replica starts from a steady state of the same case (the mother), with every
//! mobile grain's velocity kicked by an independent Gaussian from the replica's own stream,
//! and runs a branch time before it averages: the kicks grow (contact dynamics are chaotic)
//! and the branch time, set from the measured decorrelation time of the scene
//! (`grains_study::ensemble_stats::decorrelation`), lets the replicas drift apart. Two continuations of one state
//! after a lag T are correlated about as C(T)² (C the autocorrelation of one run), so a branch
//! time of 3 decorrelation times leaves e⁻⁶ of the variance shared.

use crate::error::EngineError;
use crate::rng::Rng;
use crate::scene::SceneSpec;
use crate::state_check;
use crate::world::{World, WorldState};
use serde::{Deserialize, Serialize};

/// The random stream of the branch kicks (purpose of `Rng::new`; 0 is the world's own stream,
/// 1 the incline's base, 3 is used by tests).
const KICK_STREAM: u64 = 4;

/// The default kick, in √(g d): small against the grains' velocity fluctuations in every
/// scene's steady flow (≈ 0.05–0.3 √(g d)), so the mother's steady state is barely disturbed
/// while the kicks still make every replica's trajectory its own within a few collisions.
pub const DEFAULT_KICK: f64 = 0.01;

/// What a branched ensemble records of its mother: every replica's accumulator carries it, so
/// replicas of another mother (or kick) are never merged or resumed as this ensemble's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BranchOrigin {
    /// State digest of the mother (`World::digest`).
    pub mother_digest: String,
    /// The mother's simulated time.
    pub mother_time: f64,
    /// Standard deviation of each velocity component's kick, in √(g d).
    pub kick: f64,
}

/// A mother state with the kick its replicas get.
#[derive(Clone, Debug)]
pub struct Mother {
    /// The mother's state, which every replica starts from (kicked).
    pub state: WorldState,
    /// What the replicas record of the mother and the kick.
    pub origin: BranchOrigin,
    /// Whether the mother met a steady criterion (reproduce's mother runs); None: not checked
    /// (a checkpoint given to `ensemble --start-from`, steady by its maker's word). Every
    /// replica's block records it: one of a mother that was not steady counts as not steady,
    /// like a prepared replica that never met the criterion. (Not in the header: the mother's
    /// digest already fixes it.)
    pub steady: Option<bool>,
}

impl Mother {
    /// The mother of an ensemble of `ensemble` from a state of `mother_spec` (a checkpoint's):
    /// refused unless the two specs describe the same case apart from the seed (a mother of
    /// another angle, orifice, size or numerics would make every replica a run of that case).
    pub fn new(
        ensemble: &SceneSpec,
        mother_spec: &SceneSpec,
        state: WorldState,
        kick: f64,
        mother_steady: Option<bool>,
    ) -> Result<Mother, EngineError> {
        if !(kick.is_finite() && kick > 0.0 && kick <= 1.0) {
            return Err(EngineError::input(
                "--branch-kick",
                kick,
                "0 < kick <= 1 (in sqrt(g d))",
            ));
        }
        if !ensemble.same_case(mother_spec) {
            let mut reseeded = mother_spec.clone();
            reseeded.seed = ensemble.seed;
            let (theirs, ours) = (reseeded.identity_toml(), ensemble.identity_toml());
            let differing: Vec<&str> = theirs
                .lines()
                .filter(|l| !ours.lines().any(|o| o == *l))
                .collect();
            let what = if differing.is_empty() {
                "its scene spec differs".to_string()
            } else {
                format!("the mother's `{}`", differing.join("; "))
            };
            return Err(EngineError::Scene(format!(
                "the mother state is of another case than the ensemble ({what}): branch from a \
                 steady state of the same scene, parameters and numerics"
            )));
        }
        state_check::validate_state(ensemble, &state, "mother state")?;
        let dt =
            crate::numerics::resolve(&ensemble.numerics, &ensemble.material, &state.particles)?.dt;
        Ok(Mother {
            origin: BranchOrigin {
                mother_digest: crate::digest::state_digest(&state),
                mother_time: state.step as f64 * dt,
                kick,
            },
            steady: mother_steady,
            state,
        })
    }

    /// The world of a replica with spec `replica` (its own seed): the mother's state, every
    /// mobile grain's velocity kicked by N(0, kick²) per component from the replica's kick
    /// stream, and the world's own stream (the silo's reinsertion spots) rekeyed from the
    /// replica's seed. The step count goes on from the mother's. The stored loads keep the
    /// mother's (their damping from the unkicked velocities): velocity Verlet's first half-kick
    /// reads them, a deterministic difference of order kick·γ·dt that the branch time forgets.
    pub fn branch(&self, replica: &SceneSpec) -> Result<World, EngineError> {
        let mut state = self.state.clone();
        let mut kicks = Rng::new(replica.seed, KICK_STREAM);
        let n_mobile = state.particles.n_mobile;
        for body in &mut state.particles.bodies[..n_mobile] {
            body.vel.x += self.origin.kick * gaussian(&mut kicks);
            body.vel.y += self.origin.kick * gaussian(&mut kicks);
        }
        state.rng = Rng::new(replica.seed, 0).state();
        World::from_state(replica.world_config(), state)
    }
}

/// A standard normal deviate (Box–Muller, libm: the same bits on every machine).
fn gaussian(rng: &mut Rng) -> f64 {
    // 1 − u lies in (0, 1]: the logarithm stays finite.
    let u = 1.0 - rng.uniform();
    let v = rng.uniform();
    libm::sqrt(-2.0 * libm::log(u)) * libm::cos(2.0 * std::f64::consts::PI * v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small incline: mobile grains over a base of fixed disks.
    fn tiny_incline() -> (SceneSpec, World) {
        let mut spec = SceneSpec::builtin("incline").unwrap();
        spec.set("n", "60").unwrap();
        spec.set("length", "10").unwrap();
        let mut world = spec.build().unwrap();
        for _ in 0..200 {
            world.step().unwrap();
        }
        (spec, world)
    }

    #[test]
    fn a_branch_keeps_the_mothers_positions_and_kicks_only_velocities() {
        let (spec, mother_world) = tiny_incline();
        let mother = Mother::new(&spec, &spec, mother_world.state(), 0.01, None).unwrap();
        let mut replica = spec.clone();
        replica.seed = 99;
        let world = mother.branch(&replica).unwrap();
        let (a, b) = (&mother_world.particles, &world.particles);
        assert_eq!(world.step, mother_world.step);
        let mut sum_sq = 0.0;
        for (m, r) in a.bodies.iter().zip(&b.bodies).take(a.n_mobile) {
            assert_eq!(m.pos, r.pos);
            assert_eq!(m.omega, r.omega);
            sum_sq += (r.vel - m.vel).length_squared();
        }
        // 2n squared N(0, 0.01²) deviates: their mean is 1e-4 to within a few 1/sqrt(n).
        let mean = sum_sq / (2 * a.n_mobile) as f64;
        assert!((0.5e-4..2.0e-4).contains(&mean), "mean square kick {mean}");
        assert!(
            a.bodies.len() > a.n_mobile,
            "the test scene has fixed disks"
        );
        for (m, r) in a.bodies.iter().zip(&b.bodies).skip(a.n_mobile) {
            assert_eq!(m, r, "fixed disks are not kicked");
        }
    }

    #[test]
    fn replicas_of_one_seed_are_the_same_bits_and_of_two_seeds_differ() {
        let (spec, mother_world) = tiny_incline();
        let mother = Mother::new(&spec, &spec, mother_world.state(), 0.01, None).unwrap();
        let mut one = spec.clone();
        one.seed = 5;
        let mut two = spec.clone();
        two.seed = 6;
        let d = |s: &SceneSpec| mother.branch(s).unwrap().digest();
        assert_eq!(d(&one), d(&one));
        assert_ne!(d(&one), d(&two));
        assert_ne!(d(&one), mother_world.digest());
    }

    #[test]
    fn a_mother_of_another_case_or_a_bad_kick_is_refused() {
        let (spec, mother_world) = tiny_incline();
        let mut other = spec.clone();
        other.set("n", "61").unwrap();
        let e = Mother::new(&other, &spec, mother_world.state(), 0.01, None).unwrap_err();
        assert!(e.to_string().contains("another case"), "{e}");
        let mut reseeded = spec.clone();
        reseeded.seed = 1234;
        assert!(Mother::new(&reseeded, &spec, mother_world.state(), 0.01, None).is_ok());
        for kick in [0.0, -1.0, f64::NAN, 2.0] {
            let e = Mother::new(&spec, &spec, mother_world.state(), kick, None).unwrap_err();
            assert!(e.to_string().contains("--branch-kick"), "{e}");
        }
    }
}
