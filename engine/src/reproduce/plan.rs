//! What `grains reproduce` runs: the paper's cases (incline 13.5–19.5°, intruder 18/19/19.5°,
//! silo D_o = 10–30 d) and, per profile, how many replicas, how long they settle (with
//! steady-state detection) and how long they average.
//!
//! - `paper`: the paper's replica counts (20, 100, 200) and numerics (k_n = 1e6, t_c/50); an
//!   ensemble per case (resumable, shardable). Where the scene's equivalence test holds
//!   (`BRANCH_TIMES`), one mother run per case settles from rest until steady and every replica
//!   branches from it (`grains::branch`); elsewhere every replica from its own loose preparation,
//!   the layers' (incline, intruder) given a flowing start (`FLOWING_STARTS`): the Bagnold profile
//!   of the case's measured surface speed, so that they settle in hundreds of time units
//!   instead of accelerating from rest for thousands.
//! - `quick`: the fast numerics (k_n = 1e6, t_c/10; docs/numerics-comparison.md), one long run per case
//!   from a steady checkpoint that ships in `golden/steady/quick/` (made by
//!   `grains reproduce --profile quick --make-steady`), errors from time blocks, 2 d cells for
//!   the silo and the paper's filters with the error cap at 5% instead of 1.5%.
//! - `tiny`: small scenes and a few time units, for the pipeline's tests; its numbers mean
//!   nothing physically and every output says so.

use crate::cg::averaging::AveragingPlan;
use crate::cg::steady::SteadyCriterion;
use crate::error::EngineError;
use crate::scene::{SceneKind, SceneSpec};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Profile {
    Tiny,
    Quick,
    Paper,
}

impl Profile {
    pub fn parse(s: &str) -> Result<Profile, EngineError> {
        match s {
            "tiny" => Ok(Profile::Tiny),
            "quick" => Ok(Profile::Quick),
            "paper" => Ok(Profile::Paper),
            other => Err(EngineError::input(
                "--profile",
                other,
                "quick | paper (tiny: the pipeline test)",
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Profile::Tiny => "tiny",
            Profile::Quick => "quick",
            Profile::Paper => "paper",
        }
    }

    /// The numerics of `SceneSpec::apply_numerics` (`--numerics`).
    pub fn numerics(self) -> &'static str {
        match self {
            Profile::Paper => "paper",
            Profile::Quick => "fast",
            // The tiny pipeline test keeps the cheaper soft numerics: its numbers mean nothing,
            // and its snapshots and CI time stay as they were.
            Profile::Tiny => "soft",
        }
    }

    /// A short tag for narrow figures.
    pub fn tag(self) -> &'static str {
        match self {
            Profile::Paper => "paper profile",
            Profile::Quick => "QUICK profile",
            Profile::Tiny => "TINY test profile",
        }
    }

    /// A one-line caption every figure and the report carry.
    pub fn caption(self) -> &'static str {
        match self {
            Profile::Paper => "paper profile (k_n = 1e6, dt = t_c/50, the paper's replica counts)",
            Profile::Quick => {
                "QUICK profile (k_n = 1e6, dt = t_c/10, one time-blocked run per case, 2 d silo \
                 cells, relative errors up to 5%)"
            }
            Profile::Tiny => "TINY test profile: tiny scenes, meaningless numbers",
        }
    }
}

/// How a case's runs begin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// Every replica from its own preparation (an ensemble).
    Scratch,
    /// One run from the shipped steady checkpoint of the case (time blocks give the errors).
    Steady,
    /// A mother run from rest until steady (`Case::mother_criterion`), then every replica
    /// branched from its end state; `averaging.settle_time` is the branch time.
    Branched,
}

/// The paper profile's branch time per scene, where an ensemble branched from a mother state
/// was shown to give the same means and errors as one from separate preparations on the
/// scene's slowest-decorrelating case (`grains study equivalence`, docs/performance.md): three
/// times the slowest decorrelation time measured there. A scene not listed starts every
/// replica from its own preparation.
pub const BRANCH_TIMES: [(SceneKind, f64); 1] = [
    // Silo, D_o = 10 d: the grains' heights below 1/e at 16.6, τ_int(v_x) 11.6.
    (SceneKind::Silo, 50.0),
    // Not the incline (nor the intruder, whose bulk times are the incline's): branched at
    // 3 × 39.4 from a 14.5° mother, 8 replicas had half the v_x scatter of 8 preparations.
];

/// The branch time of `geometry` under `profile`, if its replicas branch. The tiny profile
/// branches its silo too (half a time unit), so the pipeline test runs the branched path:
/// mother run, branched replicas, shards.
pub fn branch_time(profile: Profile, geometry: SceneKind) -> Option<f64> {
    match profile {
        Profile::Quick => None,
        Profile::Tiny => (geometry == SceneKind::Silo).then_some(0.5),
        Profile::Paper => BRANCH_TIMES
            .iter()
            .find(|(g, _)| *g == geometry)
            .map(|&(_, t)| t),
    }
}

/// How a layer case's replicas start flowing in the paper profile (`start_speed`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowingStart {
    pub geometry: SceneKind,
    /// θ in degrees.
    pub angle: f64,
    /// Surface speed U (√(g d)) of the Bagnold profile given to the preparation
    /// (`scene::bagnold_shape`).
    pub speed: f64,
    /// The longest settle before a replica averages anyway and counts as not steady.
    pub max_settle: f64,
}

const fn flowing(geometry: SceneKind, angle: f64, speed: f64) -> FlowingStart {
    FlowingStart {
        geometry,
        angle,
        speed,
        max_settle: FLOWING_MAX_SETTLE,
    }
}

/// The paper profile's flowing starts, per scene and angle. Each speed is the U fitted
/// (`grains study start-speed`) to the end state of a run of the case under the fast numerics
/// started flowing at 1.1 × the U fitted to its shipped quick steady state and run 600 time
/// units (`scripts/start-speeds.sh`; docs/performance.md, "Flowing starts"). A start speed is
/// an initial condition, not a result: a wrong one costs settling time (the steady criterion
/// decides when averaging begins), never the steady state. Every case so started met the
/// criterion by 550 except 13.5°, whose window means wander by ±10–15 % and meet a 3 %
/// tolerance only by chance: it keeps the settle limit of a start from rest, so that it has
/// the chances it had.
pub const FLOWING_STARTS: [FlowingStart; 10] = [
    FlowingStart {
        max_settle: PAPER_MAX_SETTLE,
        ..flowing(SceneKind::Incline, 13.5, 2.99)
    },
    flowing(SceneKind::Incline, 14.5, 7.15),
    flowing(SceneKind::Incline, 15.5, 12.29),
    flowing(SceneKind::Incline, 16.5, 20.68),
    flowing(SceneKind::Incline, 17.5, 28.74),
    flowing(SceneKind::Incline, 18.5, 39.99),
    flowing(SceneKind::Incline, 19.5, 53.44),
    flowing(SceneKind::Intruder, 18.0, 21.95),
    flowing(SceneKind::Intruder, 19.0, 30.99),
    flowing(SceneKind::Intruder, 19.5, 35.97),
];

/// The shortest settle of a layer replica started flowing, and the usual longest (about twice
/// the longest measured; the steady criterion of the paper profile decides between).
pub const FLOWING_MIN_SETTLE: f64 = 300.0;
pub const FLOWING_MAX_SETTLE: f64 = 1000.0;
/// The longest settle of a paper-profile layer replica started from rest.
pub const PAPER_MAX_SETTLE: f64 = 2500.0;

/// The flowing start of a case under `profile`, if its replicas start flowing (the paper
/// profile's layers; the quick profile starts from shipped steady states, the tiny one from rest).
pub fn flowing_start(
    profile: Profile,
    geometry: SceneKind,
    parameter: f64,
) -> Option<FlowingStart> {
    (profile == Profile::Paper)
        .then(|| {
            FLOWING_STARTS
                .iter()
                .find(|f| f.geometry == geometry && f.angle == parameter)
                .copied()
        })
        .flatten()
}

#[derive(Clone, Debug)]
pub struct Case {
    /// `incline-19.5`, `intruder-18`, `silo-20`: file and directory names.
    pub name: String,
    pub geometry: SceneKind,
    /// θ in degrees (incline, intruder) or D_o in d (silo).
    pub parameter: f64,
    /// `--set` overrides on the built-in scene after the numerics profile.
    pub sets: Vec<(String, String)>,
    pub replicas: u64,
    pub start: Start,
    pub averaging: AveragingPlan,
}

impl Case {
    pub fn spec(&self, profile: Profile) -> Result<SceneSpec, EngineError> {
        let mut spec = SceneSpec::builtin(self.geometry.name())?;
        spec.apply_numerics(profile.numerics())?;
        for (k, v) in &self.sets {
            spec.set(k, v)?;
        }
        Ok(spec)
    }

    /// Whether the case's replicas start flowing (its spec sets a `start_speed`).
    pub fn starts_flowing(&self) -> bool {
        self.sets.iter().any(|(k, _)| k == "start_speed")
    }

    /// θ or D_o with its unit, for legends.
    pub fn label(&self) -> String {
        match self.geometry {
            SceneKind::Silo => format!("D_o = {} d", self.parameter),
            _ => format!("θ = {}°", self.parameter),
        }
    }

    /// The steady criterion of a branched case's mother run (the one its prepared replicas
    /// would each have met), with its longest allowed run; None for other starts.
    pub fn mother_criterion(&self, profile: Profile) -> Option<SteadyCriterion> {
        (self.start == Start::Branched)
            .then(|| averaging(profile, self.geometry, self.parameter).steady)
            .flatten()
    }

    /// The settle before averaging, shortest to longest (steady-state detection decides
    /// between): a replica's (a branched one's: its branch time), or a quick run's re-check.
    pub fn settle_range(&self) -> (f64, f64) {
        let a = &self.averaging;
        match (self.start, a.steady) {
            (Start::Steady, Some(s)) => (s.window * s.windows as f64, s.max_settle),
            (_, Some(s)) => (a.settle_time.max(s.window * s.windows as f64), s.max_settle),
            (_, None) => (a.settle_time, a.settle_time),
        }
    }

    /// The simulated time of the whole case, shortest to longest: every replica's settle and
    /// averaging, and a branched case's mother run (from rest until steady, once).
    pub fn simulated_time(&self, profile: Profile) -> (f64, f64) {
        let (lo, hi) = self.settle_range();
        let per = |settle: f64| self.replicas as f64 * (settle + self.averaging.average_time);
        let (m_lo, m_hi) = self
            .mother_criterion(profile)
            .map_or((0.0, 0.0), |c| (c.window * c.windows as f64, c.max_settle));
        (per(lo) + m_lo, per(hi) + m_hi)
    }

    /// The steady criterion used when the steady checkpoints are made (`--make-steady`), with
    /// its longest allowed run.
    pub fn steady_generation(&self) -> SteadyCriterion {
        match self.geometry {
            SceneKind::Silo => SteadyCriterion {
                window: 10.0,
                windows: 3,
                tolerance: 0.03,
                max_settle: 300.0,
            },
            _ => SteadyCriterion {
                window: 50.0,
                windows: 3,
                tolerance: 0.03,
                max_settle: 2500.0,
            },
        }
    }
}

pub const INCLINE_ANGLES: [f64; 7] = [13.5, 14.5, 15.5, 16.5, 17.5, 18.5, 19.5];
pub const INTRUDER_ANGLES: [f64; 3] = [18.0, 19.0, 19.5];
pub const ORIFICES: [f64; 5] = [10.0, 15.0, 20.0, 25.0, 30.0];

fn fmt(x: f64) -> String {
    // 19.5 → "19.5", 18 → "18"
    format!("{x}")
}

/// The cases of a profile, in report order (incline, intruder, silo).
pub fn cases(profile: Profile) -> Vec<Case> {
    let mut out = Vec::new();
    let geometries: [(SceneKind, &[f64], &str); 3] = [
        (SceneKind::Incline, &INCLINE_ANGLES, "theta"),
        (SceneKind::Intruder, &INTRUDER_ANGLES, "theta"),
        (SceneKind::Silo, &ORIFICES, "orifice"),
    ];
    for (geometry, params, key) in geometries {
        // The tiny silo is 20 d wide: its one orifice is 8 d.
        let tiny = [if geometry == SceneKind::Silo {
            8.0
        } else {
            params[params.len() - 1]
        }];
        let params: &[f64] = if profile == Profile::Tiny {
            &tiny
        } else {
            params
        };
        for &p in params {
            let mut sets = if profile == Profile::Tiny {
                tiny_scene(geometry)
            } else {
                Vec::new()
            };
            sets.push((key.to_string(), fmt(p)));
            let flowing = flowing_start(profile, geometry, p);
            if let Some(f) = flowing {
                sets.push(("start_speed".to_string(), fmt(f.speed)));
            }
            out.push(Case {
                name: format!("{}-{}", geometry.name(), fmt(p)),
                geometry,
                parameter: p,
                sets,
                replicas: replicas(profile, geometry),
                start: match (profile, branch_time(profile, geometry)) {
                    (Profile::Quick, _) => Start::Steady,
                    (_, Some(_)) => Start::Branched,
                    _ => Start::Scratch,
                },
                averaging: match branch_time(profile, geometry) {
                    // The mother was steady: a fixed branch time, no detection.
                    Some(t) => AveragingPlan {
                        settle_time: t,
                        steady: None,
                        ..averaging(profile, geometry, p)
                    },
                    None => match flowing {
                        Some(f) => flowing_averaging(profile, geometry, p, f.max_settle),
                        None => averaging(profile, geometry, p),
                    },
                },
            });
        }
    }
    out
}

/// `cases` with every branched or flowing case started the other way: each replica from its
/// own preparation at rest, settling as the profile's prepared replicas from rest do
/// (`reproduce --from-rest`).
pub fn from_rest(cases: Vec<Case>, profile: Profile) -> Vec<Case> {
    cases
        .into_iter()
        .map(|c| {
            if c.start != Start::Branched && !c.starts_flowing() {
                return c;
            }
            Case {
                start: Start::Scratch,
                averaging: averaging(profile, c.geometry, c.parameter),
                sets: c
                    .sets
                    .into_iter()
                    .filter(|(k, _)| k != "start_speed")
                    .collect(),
                ..c
            }
        })
        .collect()
}

/// The paper profile's averaging of a layer started flowing: as from rest, but settling at
/// least `FLOWING_MIN_SETTLE` and at most `max_settle` (the steady criterion decides between;
/// a replica not steady by then counts as not steady).
fn flowing_averaging(
    profile: Profile,
    geometry: SceneKind,
    parameter: f64,
    max_settle: f64,
) -> AveragingPlan {
    let base = averaging(profile, geometry, parameter);
    AveragingPlan {
        settle_time: FLOWING_MIN_SETTLE,
        steady: base.steady.map(|s| SteadyCriterion { max_settle, ..s }),
        ..base
    }
}

/// Small versions of the scenes for the tiny profile.
fn tiny_scene(geometry: SceneKind) -> Vec<(String, String)> {
    let kv = |k: &str, v: &str| (k.to_string(), v.to_string());
    match geometry {
        SceneKind::Silo => vec![
            kv("orifice", "8"),
            kv("n", "260"),
            kv("width", "20"),
            kv("fill_height", "14"),
        ],
        SceneKind::Intruder => vec![
            kv("n", "360"),
            kv("length", "18"),
            kv("intruder_radius", "2"),
            kv("intruder_height", "4"),
            kv("intruder_x", "9"),
        ],
        _ => vec![kv("n", "300"), kv("length", "10")],
    }
}

/// The paper's replica counts: 20 incline, 100 intruder and 200 silo runs (none for the box).
pub fn paper_replicas(geometry: SceneKind) -> Option<u64> {
    match geometry {
        SceneKind::Incline => Some(20),
        SceneKind::Intruder => Some(100),
        SceneKind::Silo => Some(200),
        SceneKind::Box => None,
    }
}

fn replicas(profile: Profile, geometry: SceneKind) -> u64 {
    match profile {
        Profile::Quick => 1,
        Profile::Tiny => 2,
        Profile::Paper => paper_replicas(geometry).unwrap_or(1),
    }
}

/// Below this angle the quick profile averages `SLOW_LAYER_AVERAGE` instead of 500 time units:
/// the slowest layers' I and f fluctuate most (measured at 13.5°: 4–10 % relative errors of I
/// and f per 1 d cell over 500 time units, 7 cells under the 5 % cap), and errors fall as the
/// square root of the averaging time.
pub const SLOW_LAYER_ANGLE: f64 = 15.0;
pub const SLOW_LAYER_AVERAGE: f64 = 2000.0;

fn averaging(profile: Profile, geometry: SceneKind, parameter: f64) -> AveragingPlan {
    let silo = geometry == SceneKind::Silo;
    let slow = geometry == SceneKind::Incline && parameter < SLOW_LAYER_ANGLE;
    // (minimum settle, steady window, windows, tolerance, maximum settle, average, blocks)
    let (settle, window, windows, tolerance, max_settle, average, blocks) = match profile {
        // From a steady checkpoint: the detector re-checks steadiness on short windows.
        Profile::Quick if silo => (0.0, 10.0, 3, 0.05, 100.0, 250.0, 10),
        Profile::Quick if slow => (0.0, 20.0, 3, 0.05, 200.0, SLOW_LAYER_AVERAGE, 10),
        Profile::Quick => (0.0, 20.0, 3, 0.05, 200.0, 500.0, 10),
        Profile::Paper if silo => (20.0, 10.0, 3, 0.03, 300.0, 100.0, 1),
        Profile::Paper => (300.0, 50.0, 3, 0.03, PAPER_MAX_SETTLE, 200.0, 1),
        Profile::Tiny => (1.0, 0.5, 2, 0.9, 3.0, 2.0, 1),
    };
    // The paper's kernel width is w = d (its results do not change for w in 1..5 d). The quick
    // profile's single silo runs leave 1 d cells at 6–12% errors in μ (measured), so it uses
    // w = 2 d for the silo; the intruder's 1 d cells mostly pass the 5% cap.
    let cg_width = if profile == Profile::Quick && silo {
        2.0
    } else {
        1.0
    };
    AveragingPlan {
        settle_time: settle,
        average_time: average,
        sample_every: 0.1,
        cg_width,
        time_blocks: blocks,
        steady: Some(SteadyCriterion {
            window,
            windows,
            tolerance,
            max_settle,
        }),
    }
}

/// File name of a case's shipped steady checkpoint.
pub fn steady_file(case: &Case) -> String {
    format!("{}.ckpt", case.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_builds_a_valid_spec() {
        for profile in [Profile::Tiny, Profile::Quick, Profile::Paper] {
            for case in cases(profile) {
                case.spec(profile)
                    .unwrap_or_else(|e| panic!("{} {}: {e}", profile.name(), case.name));
            }
        }
        assert_eq!(cases(Profile::Paper).len(), 15);
        assert_eq!(cases(Profile::Tiny).len(), 3);
    }

    #[test]
    fn branched_cases_count_their_mother_once_and_from_rest_undoes_the_branching() {
        let paper = cases(Profile::Paper);
        let silo = paper.iter().find(|c| c.name == "silo-10").unwrap();
        assert_eq!(silo.start, Start::Branched);
        assert_eq!(silo.settle_range(), (50.0, 50.0));
        // 200 replicas of 50 + 100, and one mother run of 30 to 300 time units.
        assert_eq!(silo.simulated_time(Profile::Paper), (30_030.0, 30_300.0));
        let rest = from_rest(paper.clone(), Profile::Paper);
        assert!(rest.iter().all(|c| c.start == Start::Scratch));
        let silo = rest.iter().find(|c| c.name == "silo-10").unwrap();
        assert_eq!(silo.mother_criterion(Profile::Paper), None);
        assert_eq!(silo.settle_range(), (30.0, 300.0));
        assert_eq!(silo.simulated_time(Profile::Paper), (26_000.0, 80_000.0));
        // The layers start flowing; from rest they settle as prepared replicas from rest do.
        let incline = |cs: &[Case]| {
            cs.iter()
                .find(|c| c.name == "incline-13.5")
                .unwrap()
                .clone()
        };
        let flowing = incline(&paper);
        // 13.5° keeps the limit of a start from rest (its criterion is noise-limited).
        assert_eq!(
            flowing.settle_range(),
            (FLOWING_MIN_SETTLE, PAPER_MAX_SETTLE)
        );
        let faster = paper.iter().find(|c| c.name == "incline-19.5").unwrap();
        assert_eq!(
            faster.settle_range(),
            (FLOWING_MIN_SETTLE, FLOWING_MAX_SETTLE)
        );
        let at_rest = incline(&rest);
        assert_eq!(at_rest.settle_range(), (300.0, 2500.0));
        assert!(flowing.starts_flowing() && !at_rest.starts_flowing());
        assert_eq!(
            at_rest
                .spec(Profile::Paper)
                .unwrap()
                .geometry
                .incline()
                .unwrap()
                .start_speed,
            0.0
        );
    }

    #[test]
    fn the_paper_profiles_layer_replicas_start_flowing_at_their_cases_speed_and_no_other_does() {
        for case in cases(Profile::Paper) {
            let spec = case.spec(Profile::Paper).unwrap();
            let speed = spec.geometry.incline().map(|g| g.start_speed);
            match case.geometry {
                SceneKind::Incline | SceneKind::Intruder => {
                    let f = flowing_start(Profile::Paper, case.geometry, case.parameter)
                        .unwrap_or_else(|| panic!("{}: no start speed", case.name));
                    assert_eq!(speed, Some(f.speed), "{}", case.name);
                    assert!(f.speed > 0.0);
                    assert_eq!(case.settle_range(), (FLOWING_MIN_SETTLE, f.max_settle));
                    assert_eq!(case.start, Start::Scratch);
                }
                _ => assert_eq!(speed, None),
            }
        }
        // Faster layers start faster (the table is per angle, not shuffled).
        let inclines: Vec<f64> = INCLINE_ANGLES
            .iter()
            .map(|&a| {
                flowing_start(Profile::Paper, SceneKind::Incline, a)
                    .unwrap()
                    .speed
            })
            .collect();
        assert!(inclines.windows(2).all(|w| w[0] < w[1]), "{inclines:?}");
        for profile in [Profile::Quick, Profile::Tiny] {
            for case in cases(profile) {
                let spec = case.spec(profile).unwrap();
                assert!(spec.geometry.incline().is_none_or(|g| g.start_speed == 0.0));
            }
        }
    }
}
