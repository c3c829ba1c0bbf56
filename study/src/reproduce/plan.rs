//! What `grains reproduce` runs: the paper's cases (incline 13.5–19.5°, intruder 18/19/19.5°,
//! silo D_o = 10–30 d) and, per profile, how many replicas, how long they settle (with
//! steady-state detection) and how long they average.
//!
//! - `paper`: the paper's replica counts (20, 100, 200) and numerics (k_n = 1e6, t_c/50); an
//!   ensemble per case (resumable, shardable); every run of a layer case on one bumpy base
//!   (`PAPER_BASE_SEED`). Where the scene's equivalence test holds (`BRANCH_TIMES`,
//!   `BRANCH_LAYERS_FROM`), one mother run per case settles from rest until steady (a layer's
//!   also until it agrees with a run from above on its base) and every replica branches from
//!   it (`grains::branch`); elsewhere every replica from its own loose preparation.
//! - `ensemble`: the paper profile's protocol — the same cases, bases, branching, settle
//!   rules, averaging and filters — on the fast numerics of the quick profile (k_n = 1e6,
//!   t_c/10), with replica counts per geometry as options (`ReplicaCounts`, `--replicas`),
//!   by default the paper's.
//! - `quick`: the fast numerics (k_n = 1e6, t_c/10; docs/numerics-comparison.md), one long run per case
//!   from a steady checkpoint that ships in `golden/steady/quick/` (made by
//!   `grains reproduce --profile quick --make-steady`), errors from time blocks, 2 d cells for
//!   the silo and the paper's filters with the error cap at 5% instead of 1.5%.
//! - `tiny`: small scenes and a few time units, for the pipeline's tests; its numbers mean
//!   nothing physically and every output says so.

use grains::cg::averaging::AveragingPlan;
use grains::cg::steady::SteadyCriterion;
use grains::error::EngineError;
use grains::scene::{NumericsPreset, SceneKind, SceneSpec, Setting};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Profile {
    Tiny,
    Quick,
    Paper,
    Ensemble,
}

impl Profile {
    pub fn parse(s: &str) -> Result<Profile, EngineError> {
        match s {
            "tiny" => Ok(Profile::Tiny),
            "quick" => Ok(Profile::Quick),
            "paper" => Ok(Profile::Paper),
            "ensemble" => Ok(Profile::Ensemble),
            other => Err(EngineError::input(
                "--profile",
                other,
                "quick | paper | ensemble (tiny: the pipeline test)",
            )),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Profile::Tiny => "tiny",
            Profile::Quick => "quick",
            Profile::Paper => "paper",
            Profile::Ensemble => "ensemble",
        }
    }

    /// The numerics of `SceneSpec::apply_numerics` (`--numerics`).
    pub fn numerics(self) -> NumericsPreset {
        match self {
            Profile::Paper => NumericsPreset::Paper,
            Profile::Quick | Profile::Ensemble => NumericsPreset::Fast,
            // The tiny pipeline test keeps the cheaper soft numerics: its numbers mean nothing,
            // and its snapshots and CI time stay as they were.
            Profile::Tiny => NumericsPreset::Soft,
        }
    }

    /// Whether the profile runs the paper's protocol (an ensemble per case on one base per
    /// layer case, branched where licensed, settled by the paper profile's rules): the paper
    /// profile, and the ensemble profile on the fast numerics.
    pub fn paper_protocol(self) -> bool {
        matches!(self, Profile::Paper | Profile::Ensemble)
    }

    /// A short tag for narrow figures.
    pub fn tag(self) -> &'static str {
        match self {
            Profile::Paper => "paper profile",
            Profile::Ensemble => "ENSEMBLE profile",
            Profile::Quick => "QUICK profile",
            Profile::Tiny => "TINY test profile",
        }
    }

    /// A one-line caption every figure and the report carry.
    pub fn caption(self) -> &'static str {
        match self {
            Profile::Paper => "paper profile (k_n = 1e6, dt = t_c/50, the paper's replica counts)",
            Profile::Ensemble => {
                "ENSEMBLE profile (k_n = 1e6, dt = t_c/10, the paper profile's replicas, settling \
                 and filters; replica counts per case in the report)"
            }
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
/// scene's slowest-decorrelating case (`grains study equivalence`, docs/performance.md, "Replicas"):
/// three times the slowest decorrelation time measured there. A scene not listed starts every
/// replica from its own preparation.
pub const BRANCH_TIMES: [(SceneKind, f64); 1] = [
    // 3 × τ_int(v_x) = 3 × 39.4 (measured at 13.5°); 8 branched against 8 prepared on seed 1's
    // base are equivalent. The silo and the intruder are not listed: their branched replicas
    // failed the test (docs/history.md, "Branch licences").
    (SceneKind::Incline, 120.0),
];

/// Layer cases below this angle keep their preparations: the equivalence test ran at 14.5°,
/// and 13.5° relaxes more slowly than it.
pub const BRANCH_LAYERS_FROM: f64 = 14.5;

/// The one bumpy base every run of a paper-profile layer case stands on (`base_seed`): the
/// paper's "bumpy base, consisting of randomly placed immovable particles", with runs that
/// each begin "with a different initial configuration". The seed of the mother run (and of
/// the builtin scene), so a mother's branches and prepared replicas share it.
pub const PAPER_BASE_SEED: u64 = 1;

/// The Verlet skin of the ensemble profile's layers (incline, intruder), in d. At the fast
/// numerics a layer rebuilds its list every 20–26 steps at the default 0.4 d; 0.6 d was the
/// fastest of 0.2–1.0 d on the quick states of incline and intruder 19.5° (1.30x and 1.15x the
/// default by medians of alternating rounds; the silo is flat, so it keeps 0.4 d:
/// docs/performance.md, "The Verlet skin"). The skin is in the spec identity (positions wrap
/// at a rebuild), so it is a setting of the profile's cases, not of the fast preset, whose
/// shipped quick states were made at 0.4 d.
pub const ENSEMBLE_LAYER_SKIN: f64 = 0.6;

/// The branch time of a case of `geometry` at `parameter` (θ or D_o) under `profile`, if its
/// replicas branch. The tiny profile branches its silo only (half a time unit), so the
/// pipeline test runs the branched path: mother run, branched replicas, shards.
pub fn branch_time(profile: Profile, geometry: SceneKind, parameter: f64) -> Option<f64> {
    match profile {
        Profile::Quick => None,
        Profile::Tiny => (geometry == SceneKind::Silo).then_some(0.5),
        Profile::Paper | Profile::Ensemble
            if geometry == SceneKind::Incline && parameter < BRANCH_LAYERS_FROM =>
        {
            None
        }
        Profile::Paper | Profile::Ensemble => BRANCH_TIMES
            .iter()
            .find(|(g, _)| *g == geometry)
            .map(|&(_, t)| t),
    }
}

#[derive(Clone, Debug)]
pub struct Case {
    /// `incline-19.5`, `intruder-18`, `silo-20`: file and directory names.
    pub name: String,
    pub geometry: SceneKind,
    /// θ in degrees (incline, intruder) or D_o in d (silo).
    pub parameter: f64,
    /// Settings of the built-in scene after the numerics profile, in order.
    pub sets: Vec<Setting>,
    pub replicas: u64,
    pub start: Start,
    pub averaging: AveragingPlan,
}

impl Case {
    pub fn spec(&self, profile: Profile) -> Result<SceneSpec, EngineError> {
        let mut spec = SceneSpec::builtin(self.geometry.name())?;
        spec.apply_numerics(profile.numerics())?;
        for &s in &self.sets {
            spec.apply(s)?;
        }
        Ok(spec)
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
    /// A layer's mother, held also to its run from above, may take as long as the quick
    /// states made so (`STEADY_GENERATION_MAX`: 19.5° needs ~3000 from rest).
    pub fn mother_criterion(&self, profile: Profile) -> Option<SteadyCriterion> {
        let c = (self.start == Start::Branched)
            .then(|| averaging(profile, self.geometry, self.parameter).steady)
            .flatten()?;
        Some(match self.mother_reference_plan(profile) {
            Some(_) => SteadyCriterion {
                max_settle: STEADY_GENERATION_MAX,
                ..c
            },
            None => c,
        })
    }

    /// The run from above a branched layer case's mother must agree with before it counts as
    /// steady (the mother and the run share one base, so its speed is theirs); None for other
    /// cases and profiles.
    pub fn mother_reference_plan(&self, profile: Profile) -> Option<ReferencePlan> {
        (self.start == Start::Branched && profile.paper_protocol())
            .then(|| self.steady_state_reference_plan())
            .flatten()
    }

    /// The simulated time of a branched case's mother, shortest to longest: its run from
    /// above, if it has one, and its run from rest until steady.
    pub fn mother_time(&self, profile: Profile) -> Option<(f64, f64)> {
        let c = self.mother_criterion(profile)?;
        let above = self.mother_reference_plan(profile).map_or(0.0, |p| p.time);
        Some((above + c.window * c.windows as f64, above + c.max_settle))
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
    /// averaging, and a branched case's mother (`mother_time`, once).
    pub fn simulated_time(&self, profile: Profile) -> (f64, f64) {
        let (lo, hi) = self.settle_range();
        let per = |settle: f64| self.replicas as f64 * (settle + self.averaging.average_time);
        let (m_lo, m_hi) = self.mother_time(profile).unwrap_or((0.0, 0.0));
        (per(lo) + m_lo, per(hi) + m_hi)
    }

    /// The run from above a quick layer state from rest must agree with when it is made
    /// (`--make-steady`); None for the silo.
    pub fn steady_state_reference_plan(&self) -> Option<ReferencePlan> {
        self.reference_start_speed().map(ReferencePlan::standard)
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
                max_settle: STEADY_GENERATION_MAX,
            },
        }
    }

    /// The flowing start (`start_speed`) of the run that approaches this layer case's steady
    /// speed from above when its steady checkpoint is made: the run from rest is steady only
    /// once it agrees with that one (`grains::cg::bracket`). None for the silo, whose discharge
    /// settles in tens of time units from either side.
    pub fn reference_start_speed(&self) -> Option<f64> {
        REFERENCE_START_SPEEDS
            .iter()
            .find(|(name, _)| *name == self.name)
            .map(|&(_, u)| u)
    }
}

/// The run from above of `Case::steady_state_reference_plan`: started at `start_speed` (the
/// scene's flowing start), run for `time`; its mean speed, sampled every `sample_every`, over the last `span`
/// samples in `blocks` blocks is the reference (`grains::cg::bracket::Reference::from_above`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferencePlan {
    pub start_speed: f64,
    pub time: f64,
    /// Samples (not time units) at the end whose mean is the reference.
    pub span: usize,
    pub blocks: usize,
    pub sample_every: f64,
}

impl ReferencePlan {
    /// `REFERENCE_TIME` from `start_speed`, the reference over its last `REFERENCE_SPAN` time
    /// units (one sample each) in `REFERENCE_BLOCKS` blocks.
    pub fn standard(start_speed: f64) -> ReferencePlan {
        ReferencePlan {
            start_speed,
            time: REFERENCE_TIME,
            span: REFERENCE_SPAN,
            blocks: REFERENCE_BLOCKS,
            sample_every: 1.0,
        }
    }
}

/// The longest a layer's steady checkpoint may take from rest under the bracket (the 19.5°
/// layer needs ~3000 time units; 2500 before the bracket).
pub const STEADY_GENERATION_MAX: f64 = 5000.0;

/// How long the run from above flows, and the span at its end whose mean speed (in blocks of
/// 50 time units, one sample per time unit) is the reference. After 600 time units the runs
/// from above were still up to 4 % above their speed after 1200 (16.5°: 12.65 against 12.18;
/// the run from rest sat at 12.1–12.2 over 1300–2000), too high a bound for the run from rest to meet; 1200 lets them come
/// down.
pub const REFERENCE_TIME: f64 = 1200.0;
/// Samples, one per time unit: 300 time units.
pub const REFERENCE_SPAN: usize = 300;
pub const REFERENCE_BLOCKS: usize = 6;

/// Start speeds from above: 1.1 × the Bagnold surface speed fitted to each case's state made
/// from rest under the window criterion alone (`grains study start-speed`, docs/history.md,
/// "Flowing starts"), so each case's flow approaches its steady speed from above.
pub const REFERENCE_START_SPEEDS: [(&str, f64); 10] = [
    ("incline-13.5", 3.97),
    ("incline-14.5", 7.64),
    ("incline-15.5", 12.66),
    ("incline-16.5", 21.48),
    ("incline-17.5", 29.79),
    ("incline-18.5", 38.93),
    ("incline-19.5", 53.44),
    ("intruder-18", 23.48),
    ("intruder-19", 32.91),
    ("intruder-19.5", 37.11),
];

pub const INCLINE_ANGLES: [f64; 7] = [13.5, 14.5, 15.5, 16.5, 17.5, 18.5, 19.5];
pub const INTRUDER_ANGLES: [f64; 3] = [18.0, 19.0, 19.5];
pub const ORIFICES: [f64; 5] = [10.0, 15.0, 20.0, 25.0, 30.0];

fn fmt(x: f64) -> String {
    // 19.5 → "19.5", 18 → "18"
    format!("{x}")
}

/// The cases of a profile at its own replica counts (`ReplicaCounts::of`), in report order
/// (incline, intruder, silo).
pub fn cases(profile: Profile) -> Vec<Case> {
    cases_with(profile, ReplicaCounts::of(profile), AverageTimes::default())
}

/// The cases of a profile with `counts` replicas per case of each geometry, each averaging
/// for `average`'s time where it gives one for its geometry.
pub fn cases_with(profile: Profile, counts: ReplicaCounts, average: AverageTimes) -> Vec<Case> {
    let mut out = Vec::new();
    // Each geometry, its case parameters and the setting each parameter is.
    type ParameterSetting = fn(f64) -> Setting;
    let geometries: [(SceneKind, &[f64], ParameterSetting); 3] = [
        (SceneKind::Incline, &INCLINE_ANGLES, Setting::Theta),
        (SceneKind::Intruder, &INTRUDER_ANGLES, Setting::Theta),
        (SceneKind::Silo, &ORIFICES, Setting::Orifice),
    ];
    for (geometry, params, setting) in geometries {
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
            sets.push(setting(p));
            if profile.paper_protocol() && geometry != SceneKind::Silo {
                sets.push(Setting::BaseSeed(Some(PAPER_BASE_SEED)));
            }
            if profile == Profile::Ensemble && geometry != SceneKind::Silo {
                sets.push(Setting::Skin(ENSEMBLE_LAYER_SKIN));
            }
            let branch = branch_time(profile, geometry, p);
            let own = averaging(profile, geometry, p);
            let plan = AveragingPlan {
                average_time: average.of_geometry(geometry).unwrap_or(own.average_time),
                ..own
            };
            out.push(Case {
                name: format!("{}-{}", geometry.name(), fmt(p)),
                geometry,
                parameter: p,
                sets,
                replicas: counts.of_geometry(geometry),
                start: match (profile, branch) {
                    (Profile::Quick, _) => Start::Steady,
                    (_, Some(_)) => Start::Branched,
                    _ => Start::Scratch,
                },
                averaging: match branch {
                    // The mother was steady: a fixed branch time, no detection.
                    Some(t) => AveragingPlan {
                        settle_time: t,
                        steady: None,
                        ..plan
                    },
                    None => plan,
                },
            });
        }
    }
    out
}

/// `cases` with every branched case started the other way: each replica from its own
/// preparation, settling as the profile's prepared replicas do (`reproduce --from-rest`).
pub fn from_rest(cases: Vec<Case>, profile: Profile) -> Vec<Case> {
    cases
        .into_iter()
        .map(|c| match c.start {
            Start::Branched => Case {
                start: Start::Scratch,
                averaging: AveragingPlan {
                    average_time: c.averaging.average_time,
                    ..averaging(profile, c.geometry, c.parameter)
                },
                ..c
            },
            _ => c,
        })
        .collect()
}

/// `cases` with their single runs' averages stored in time blocks of `length` time units
/// instead of the profile's (`reproduce --block-time`: finer blocks for the within/between
/// split of u², `ensemble_stats::fluctuation_split`; the analysis merges them back into the
/// profile's blocks for the verdicts, `findings::analyse`). Refused for a profile whose cases
/// are ensembles (their replicas are the blocks), and where `length` does not divide a case's
/// profile block into a whole number of blocks.
pub fn with_block_length(cases: Vec<Case>, length: f64) -> Result<Vec<Case>, EngineError> {
    cases
        .into_iter()
        .map(|c| {
            let a = &c.averaging;
            if c.replicas > 1 {
                return Err(EngineError::input(
                    "--block-time",
                    length,
                    &format!(
                        "only for single runs: {} is an ensemble of {} replicas (its replicas are \
                         its blocks)",
                        c.name, c.replicas
                    ),
                ));
            }
            let profile_block = a.average_time / a.time_blocks as f64;
            let per = profile_block / length;
            let whole = libm::round(per);
            let blocks = whole * a.time_blocks as f64;
            if !(length > 0.0 && whole >= 1.0 && (per - whole).abs() <= 1e-9 * per)
                || blocks > MAX_BLOCK_SPLIT as f64
            {
                return Err(EngineError::input(
                    "--block-time",
                    length,
                    &format!(
                        "a time that divides every case's block into at most {MAX_BLOCK_SPLIT} \
                         blocks in all: {} stores blocks of {profile_block}",
                        c.name
                    ),
                ));
            }
            Ok(Case {
                averaging: AveragingPlan {
                    time_blocks: blocks as u64,
                    ..c.averaging
                },
                ..c
            })
        })
        .collect()
}

/// The most time blocks `with_block_length` gives a case (the 2000-unit layers in blocks of
/// 10 are 200).
pub const MAX_BLOCK_SPLIT: u64 = 10_000;

/// Small versions of the scenes for the tiny profile.
fn tiny_scene(geometry: SceneKind) -> Vec<Setting> {
    match geometry {
        SceneKind::Silo => vec![
            Setting::Orifice(8.0),
            Setting::N(260),
            Setting::Width(20.0),
            Setting::FillHeight(14.0),
        ],
        SceneKind::Intruder => vec![
            Setting::N(360),
            Setting::Length(18.0),
            Setting::IntruderRadius(2.0),
            Setting::IntruderHeight(4.0),
            Setting::IntruderX(9.0),
        ],
        _ => vec![Setting::N(300), Setting::Length(10.0)],
    }
}

/// The paper's replica counts: 20 incline, 100 intruder and 200 silo runs (none for the box).
pub fn paper_replicas(geometry: SceneKind) -> Option<u64> {
    match geometry {
        SceneKind::Incline => Some(20),
        SceneKind::Intruder => Some(100),
        SceneKind::Silo => Some(200),
        SceneKind::Box | SceneKind::PlaneShear => None,
    }
}

/// One value per geometry of the paper's cases (incline, intruder, silo).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PerGeometry<T> {
    pub incline: T,
    pub intruder: T,
    pub silo: T,
}

impl<T: Copy> PerGeometry<T> {
    pub fn of_geometry(&self, geometry: SceneKind) -> T {
        match geometry {
            SceneKind::Intruder => self.intruder,
            SceneKind::Silo => self.silo,
            _ => self.incline,
        }
    }

    fn set(&mut self, geometry: SceneKind, value: T) {
        match geometry {
            SceneKind::Intruder => self.intruder = value,
            SceneKind::Silo => self.silo = value,
            _ => self.incline = value,
        }
    }
}

/// Replicas per case of each geometry: the profile's own, or `--replicas` (ensemble and
/// tiny profiles).
pub type ReplicaCounts = PerGeometry<u64>;

/// The items of a per-geometry option (`KEY=VALUE,...`, KEY one of incline, intruder, silo):
/// each geometry, the item's field name for errors (`--replicas silo`) and its value text.
fn per_geometry_items<'a>(
    option: &str,
    text: &'a str,
) -> Result<Vec<(SceneKind, String, &'a str)>, EngineError> {
    let allowed = "KEY=VALUE[,KEY=VALUE...] with KEY one of incline, intruder, silo";
    text.split(',')
        .map(|item| {
            let item = item.trim();
            let Some((key, value)) = item.split_once('=') else {
                return Err(EngineError::input(option, item, allowed));
            };
            let geometry = match key.trim() {
                "incline" => SceneKind::Incline,
                "intruder" => SceneKind::Intruder,
                "silo" => SceneKind::Silo,
                other => return Err(EngineError::input(option, other, allowed)),
            };
            Ok((
                geometry,
                format!("{option} {}", geometry.name()),
                value.trim(),
            ))
        })
        .collect()
}

/// The averaging time of every case of a geometry, where `--average` gives one (the profile's
/// own elsewhere): e.g. the intruder's 1000 time units instead of 200, five times the samples
/// of each replica for the cost of its settling once.
pub type AverageTimes = PerGeometry<Option<f64>>;

/// `--average` accepts from this many time units…
pub const MIN_AVERAGE: f64 = 1.0;
/// …to this many.
pub const MAX_AVERAGE: f64 = 10_000.0;

impl PerGeometry<Option<f64>> {
    /// `--average incline=T,intruder=T,silo=T` (a key left out keeps the profile's own).
    pub fn parse(text: &str) -> Result<AverageTimes, EngineError> {
        let mut out = AverageTimes::default();
        for (geometry, field, value) in per_geometry_items("--average", text)? {
            let range = format!("a number of time units from {MIN_AVERAGE} to {MAX_AVERAGE}");
            let t: f64 = value
                .parse()
                .map_err(|_| EngineError::input(&field, value, &range))?;
            if !(MIN_AVERAGE..=MAX_AVERAGE).contains(&t) {
                return Err(EngineError::input(&field, t, &range));
            }
            out.set(geometry, Some(t));
        }
        Ok(out)
    }

    /// `intruder=1000`: the option that gives these times (empty: none given).
    pub fn option_text(&self) -> String {
        [
            ("incline", self.incline),
            ("intruder", self.intruder),
            ("silo", self.silo),
        ]
        .iter()
        .filter_map(|(k, t)| t.map(|t| format!("{k}={t}")))
        .collect::<Vec<_>>()
        .join(",")
    }
}

/// `--replicas` accepts at least 2 per case (the errors are the spread between replicas) and
/// at most this multiple of the paper's count.
pub const MAX_REPLICAS_FACTOR: u64 = 10;

impl PerGeometry<u64> {
    /// The paper's 20 incline, 100 intruder and 200 silo runs per case.
    pub const PAPER: ReplicaCounts = PerGeometry {
        incline: 20,
        intruder: 100,
        silo: 200,
    };

    /// A profile's own counts: the paper's (paper, ensemble), one run (quick), two (tiny).
    pub fn of(profile: Profile) -> ReplicaCounts {
        let all = |n| PerGeometry {
            incline: n,
            intruder: n,
            silo: n,
        };
        match profile {
            Profile::Paper | Profile::Ensemble => ReplicaCounts::PAPER,
            Profile::Quick => all(1),
            Profile::Tiny => all(2),
        }
    }

    /// The counts `--replicas incline=N,intruder=N,silo=N` gives over `self` (a key left out
    /// keeps its count); each in 2 ..= MAX_REPLICAS_FACTOR × the paper's.
    pub fn with_options(self, text: &str) -> Result<ReplicaCounts, EngineError> {
        let mut out = self;
        for (geometry, field, value) in per_geometry_items("--replicas", text)? {
            let most = MAX_REPLICAS_FACTOR * paper_replicas(geometry).unwrap_or(1);
            let range = format!("an integer from 2 to {most}");
            let n: u64 = value
                .parse()
                .map_err(|_| EngineError::input(&field, value, &range))?;
            if !(2..=most).contains(&n) {
                return Err(EngineError::input(&field, n, &range));
            }
            out.set(geometry, n);
        }
        Ok(out)
    }

    /// `incline=20,intruder=100,silo=200`: the option that gives these counts.
    pub fn option_text(&self) -> String {
        format!(
            "incline={},intruder={},silo={}",
            self.incline, self.intruder, self.silo
        )
    }
}

/// Below this angle the quick profile averages `SLOW_LAYER_AVERAGE` instead of 500 time units:
/// the slowest layers' I and f fluctuate most (measured at 13.5°: 4–10 % relative errors of I
/// and f per 1 d cell over 500 time units, 7 cells under the 5 % cap), and errors fall as the
/// square root of the averaging time.
pub const SLOW_LAYER_ANGLE: f64 = 15.0;
pub const SLOW_LAYER_AVERAGE: f64 = 2000.0;

/// How long the shipped quick intruder states took from rest to agree with their runs from
/// above (golden/steady/quick/manifest.toml, `steady_at`; same k_n as the paper profile), by θ.
pub const INTRUDER_CERTIFIED_FROM_REST: [(f64, f64); 3] =
    [(18.0, 1100.0), (19.0, 1850.0), (19.5, 1500.0)];

/// A paper-profile intruder replica settles at least this multiple of its case's certified
/// time from rest before the window criterion may stop it, and at most 1000 more. Measured at
/// 18° on one base (docs/history.md, "The intruder from rest"): replicas the criterion
/// alone stopped at 750–1050 sat 3.8 % below the same replicas settled 2500 in bulk v_x;
/// settled at least 1500 (1.5 × 1000) they are equivalent to those.
pub const INTRUDER_SETTLE_FACTOR: f64 = 1.5;

/// The longest a prepared incline replica of the paper and ensemble profiles settles before
/// it averages anyway (and counts as not steady): 13.5° is the one case that prepares its
/// layers (`BRANCH_LAYERS_FROM`), and its flow wanders by ±15–20 % over hundreds of time
/// units, so a longer limit gives the criterion more windows to pass.
pub const LAYER_MAX_SETTLE: f64 = 2500.0;

/// The paper profile's steady window (time units) for the layers and the intruder.
const PAPER_WINDOW: f64 = 50.0;

/// (minimum, maximum) settle of a paper-profile intruder replica at θ: the factor times the
/// certified time, up to whole steady windows.
fn intruder_settle(theta: f64) -> (f64, f64) {
    // An angle not in the table (none of the paper's): the slowest one's.
    let certified = INTRUDER_CERTIFIED_FROM_REST
        .iter()
        .find(|(t, _)| *t == theta)
        .map_or_else(
            || {
                INTRUDER_CERTIFIED_FROM_REST
                    .iter()
                    .fold(0.0, |m: f64, &(_, c)| m.max(c))
            },
            |&(_, c)| c,
        );
    let min = PAPER_WINDOW * libm::ceil(INTRUDER_SETTLE_FACTOR * certified / PAPER_WINDOW);
    (min, min + 1000.0)
}

fn averaging(profile: Profile, geometry: SceneKind, parameter: f64) -> AveragingPlan {
    let silo = geometry == SceneKind::Silo;
    let slow = geometry == SceneKind::Incline && parameter < SLOW_LAYER_ANGLE;
    // (minimum settle, steady window, windows, tolerance, maximum settle, average, blocks)
    let (settle, window, windows, tolerance, max_settle, average, blocks) = match profile {
        // From a steady checkpoint: the detector re-checks steadiness on short windows.
        Profile::Quick if silo => (0.0, 10.0, 3, 0.05, 100.0, 250.0, 10),
        Profile::Quick if slow => (0.0, 20.0, 3, 0.05, 200.0, SLOW_LAYER_AVERAGE, 10),
        Profile::Quick => (0.0, 20.0, 3, 0.05, 200.0, 500.0, 10),
        // The ensemble profile settles and averages as the paper profile does.
        Profile::Paper | Profile::Ensemble if silo => (20.0, 10.0, 3, 0.03, 300.0, 100.0, 1),
        Profile::Paper | Profile::Ensemble if geometry == SceneKind::Intruder => {
            let (min, max) = intruder_settle(parameter);
            (min, PAPER_WINDOW, 3, 0.03, max, 200.0, 1)
        }
        Profile::Paper | Profile::Ensemble => {
            (300.0, PAPER_WINDOW, 3, 0.03, LAYER_MAX_SETTLE, 200.0, 1)
        }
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
        kernel: grains::cg::kernel::KernelShape::Box,
        spacing: None,
        time_blocks: blocks,
        steady: Some(SteadyCriterion {
            window,
            windows,
            tolerance,
            max_settle,
        }),
        // The window criterion alone: one reference per case would select the replicas
        // whose bases are like its seed's (docs/history.md, "One reference per case is not enough").
        steady_reference: None,
    }
}

/// File name of a case's shipped steady checkpoint.
pub fn steady_file(case: &Case) -> String {
    format!("{}.ckpt", case.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blocks of 5 split every quick case's block whole (the layers' 50, the slow layers'
    /// 200, the silo's 25), so the split at 10, 50 and 200 reads every case; 10 and 50 do not
    /// split the silo's 25, 7 splits none, and an ensemble profile's replicas are its blocks.
    #[test]
    fn a_block_length_splits_the_single_runs_blocks_only_into_whole_blocks() {
        let fine = with_block_length(cases(Profile::Quick), 5.0).unwrap();
        let blocks = |name: &str| {
            fine.iter()
                .find(|c| c.name == name)
                .unwrap()
                .averaging
                .time_blocks
        };
        assert_eq!(
            [
                blocks("incline-13.5"),
                blocks("incline-17.5"),
                blocks("silo-10")
            ],
            [400, 100, 50]
        );
        for (c, f) in cases(Profile::Quick).iter().zip(&fine) {
            assert_eq!(c.averaging.average_time, f.averaging.average_time);
        }
        for length in [10.0, 50.0] {
            let e = with_block_length(cases(Profile::Quick), length)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("--block-time") && e.contains("silo-10 stores blocks of 25"),
                "{e}"
            );
        }
        assert!(with_block_length(cases(Profile::Quick), 7.0).is_err());
        let e = with_block_length(cases(Profile::Paper), 5.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("only for single runs"), "{e}");
    }

    #[test]
    fn every_case_builds_a_valid_spec() {
        for profile in [
            Profile::Tiny,
            Profile::Quick,
            Profile::Paper,
            Profile::Ensemble,
        ] {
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
        let layer = paper.iter().find(|c| c.name == "incline-14.5").unwrap();
        assert_eq!(layer.start, Start::Branched);
        assert_eq!(layer.settle_range(), (120.0, 120.0));
        // 20 replicas of 120 + 200, and one mother run (1200 from above, 150 to 5000 from rest).
        assert_eq!(layer.simulated_time(Profile::Paper), (7750.0, 12_600.0));
        let rest = from_rest(paper.clone(), Profile::Paper);
        assert!(rest.iter().all(|c| c.start == Start::Scratch));
        let layer = rest.iter().find(|c| c.name == "incline-14.5").unwrap();
        assert_eq!(layer.mother_criterion(Profile::Paper), None);
        assert_eq!(layer.settle_range(), (300.0, 2500.0));
        assert_eq!(layer.simulated_time(Profile::Paper), (10_000.0, 54_000.0));
        // The silo does not branch (its branches fail the equivalence test): 200 replicas of 30
        // to 300 + 100.
        let silo = paper.iter().find(|c| c.name == "silo-10").unwrap();
        assert_eq!(silo.start, Start::Scratch);
        assert_eq!(silo.settle_range(), (30.0, 300.0));
        assert_eq!(silo.simulated_time(Profile::Paper), (26_000.0, 80_000.0));
        // Cases that never branched are left as they were.
        let incline = |cs: &[Case]| {
            cs.iter()
                .find(|c| c.name == "incline-13.5")
                .unwrap()
                .clone()
        };
        assert_eq!(
            incline(&paper).settle_range(),
            incline(&rest).settle_range()
        );
    }

    #[test]
    fn paper_layers_share_one_base_and_branch_from_a_mother_certified_from_above() {
        let paper = cases(Profile::Paper);
        let find = |name: &str| paper.iter().find(|c| c.name == name).unwrap();
        for c in paper.iter().filter(|c| c.geometry != SceneKind::Silo) {
            let spec = c.spec(Profile::Paper).unwrap();
            assert_eq!(
                spec.geometry.incline().unwrap().base_seed,
                Some(PAPER_BASE_SEED),
                "{}",
                c.name
            );
        }
        // 13.5°, slower than the tested 14.5°, and the intruder, which failed the test, keep
        // their preparations (on the shared base).
        for name in ["incline-13.5", "intruder-18", "intruder-19.5"] {
            assert_eq!(find(name).start, Start::Scratch, "{name}");
            assert_eq!(find(name).mother_time(Profile::Paper), None, "{name}");
        }
        // An intruder replica settles 1.5 times its case's certified time from rest (up to
        // whole windows of 50) before the criterion may stop it, and at most 1000 more.
        for (name, range) in [
            ("intruder-18", (1650.0, 2650.0)),
            ("intruder-19", (2800.0, 3800.0)),
            ("intruder-19.5", (2250.0, 3250.0)),
        ] {
            assert_eq!(find(name).settle_range(), range, "{name}");
        }
        assert_eq!(find("incline-13.5").settle_range(), (300.0, 2500.0));
        for name in ["incline-14.5", "incline-19.5"] {
            let c = find(name);
            assert_eq!(c.start, Start::Branched, "{name}");
            assert_eq!(c.settle_range(), (120.0, 120.0), "{name}");
            let above = c.mother_reference_plan(Profile::Paper).expect("from above");
            assert_eq!(above.time, REFERENCE_TIME);
            // The run from above (1200), then from rest until steady: 150 to 5000.
            assert_eq!(
                c.mother_time(Profile::Paper),
                Some((1350.0, 6200.0)),
                "{name}"
            );
        }
        // 20 replicas of 120 + 200 and the mother, once.
        let c = find("incline-14.5");
        assert_eq!(c.simulated_time(Profile::Paper), (7750.0, 12_600.0));
        // The silo has no mother; no other profile's layers branch.
        assert_eq!(find("silo-10").mother_reference_plan(Profile::Paper), None);
        for profile in [Profile::Quick, Profile::Tiny] {
            assert!(cases(profile)
                .iter()
                .filter(|c| c.geometry != SceneKind::Silo)
                .all(|c| c.start != Start::Branched
                    && c.spec(profile)
                        .unwrap()
                        .geometry
                        .incline()
                        .unwrap()
                        .base_seed
                        .is_none()));
        }
    }

    /// The ensemble profile is the paper profile's protocol case by case — the same starts,
    /// bases, settle ranges, mothers, averaging and simulated times — on the fast numerics
    /// (its layers at the skin measured fastest there).
    #[test]
    fn the_ensemble_profile_is_the_paper_protocol_on_the_fast_numerics() {
        let (paper, ensemble) = (cases(Profile::Paper), cases(Profile::Ensemble));
        assert_eq!(ensemble.len(), 15);
        for (p, e) in paper.iter().zip(&ensemble) {
            assert_eq!(p.name, e.name);
            assert_eq!(p.replicas, e.replicas, "{}", e.name);
            assert_eq!(p.start, e.start, "{}", e.name);
            // (AveragingPlan has no PartialEq: every field, through Debug)
            assert_eq!(
                format!("{:?}", p.averaging),
                format!("{:?}", e.averaging),
                "{}",
                e.name
            );
            assert_eq!(p.settle_range(), e.settle_range(), "{}", e.name);
            assert_eq!(
                p.mother_time(Profile::Paper),
                e.mother_time(Profile::Ensemble),
                "{}",
                e.name
            );
            assert_eq!(
                p.simulated_time(Profile::Paper),
                e.simulated_time(Profile::Ensemble),
                "{}",
                e.name
            );
            let (ps, es) = (
                p.spec(Profile::Paper).unwrap(),
                e.spec(Profile::Ensemble).unwrap(),
            );
            assert_eq!((ps.material.kn, es.material.kn), (1e6, 1e6));
            let dt = |s: &SceneSpec| s.build().unwrap().dt();
            assert!(
                (dt(&es) / dt(&ps) - 5.0).abs() < 1e-9,
                "t_c/10 against t_c/50"
            );
            if e.geometry != SceneKind::Silo {
                assert_eq!(
                    es.geometry.incline().unwrap().base_seed,
                    Some(PAPER_BASE_SEED)
                );
            }
            // A speed choice of the layers only: the skin (which changes no physics).
            let skin = if e.geometry == SceneKind::Silo {
                ps.numerics.skin
            } else {
                ENSEMBLE_LAYER_SKIN
            };
            assert_eq!(es.numerics.skin, skin, "{}", e.name);
        }
        let find = |name: &str| ensemble.iter().find(|c| c.name == name).unwrap();
        // The paper's counts; 13.5° prepared (300 to LAYER_MAX_SETTLE), the faster layers
        // branched after their mother (from above 1200, then 150 to 5000 from rest).
        assert_eq!(
            [find("incline-13.5"), find("intruder-18"), find("silo-30")].map(|c| c.replicas),
            [20, 100, 200]
        );
        assert_eq!(find("incline-13.5").settle_range(), (300.0, 2500.0));
        assert_eq!(
            find("incline-13.5").simulated_time(Profile::Ensemble),
            (10_000.0, 54_000.0)
        );
        assert_eq!(find("incline-16.5").start, Start::Branched);
        assert_eq!(
            find("incline-16.5").simulated_time(Profile::Ensemble),
            (7750.0, 12_600.0)
        );
        assert_eq!(find("intruder-19.5").settle_range(), (2250.0, 3250.0));
        assert_eq!(
            find("intruder-19.5").simulated_time(Profile::Ensemble),
            (245_000.0, 345_000.0)
        );
        assert_eq!(
            find("silo-10").simulated_time(Profile::Ensemble),
            (26_000.0, 80_000.0)
        );
        assert_eq!(
            format!("{:?}", Profile::Ensemble.filters()),
            format!("{:?}", Profile::Paper.filters())
        );
        // --from-rest prepares the branched layers as the paper profile's.
        let rest = from_rest(ensemble.clone(), Profile::Ensemble);
        let layer = rest.iter().find(|c| c.name == "incline-14.5").unwrap();
        assert_eq!(layer.start, Start::Scratch);
        assert_eq!(layer.mother_criterion(Profile::Ensemble), None);
        assert_eq!(
            layer.simulated_time(Profile::Ensemble),
            (10_000.0, 54_000.0)
        );
    }

    /// Fewer replicas scale every replica's part of a case and leave its mother alone.
    #[test]
    fn replica_counts_scale_the_replicas_and_not_the_mother() {
        let counts = ReplicaCounts::PAPER
            .with_options("incline=20,intruder=8,silo=16")
            .unwrap();
        assert_eq!(counts.option_text(), "incline=20,intruder=8,silo=16");
        let reduced = cases_with(Profile::Ensemble, counts, AverageTimes::default());
        let find = |name: &str| reduced.iter().find(|c| c.name == name).unwrap();
        assert_eq!(find("intruder-18").replicas, 8);
        // 8 × (1650 + 200) to 8 × (2650 + 200).
        assert_eq!(
            find("intruder-18").simulated_time(Profile::Ensemble),
            (14_800.0, 22_800.0)
        );
        // 16 × (30 + 100) to 16 × (300 + 100).
        assert_eq!(
            find("silo-25").simulated_time(Profile::Ensemble),
            (2080.0, 6400.0)
        );
        // The mother once, as at the paper's count.
        assert_eq!(
            find("incline-19.5").simulated_time(Profile::Ensemble),
            (7750.0, 12_600.0)
        );
        // The intruder averaging 1000 instead of 200: 800 more per replica, no other case.
        let longer = AverageTimes::parse("intruder=1000").unwrap();
        assert_eq!(longer.option_text(), "intruder=1000");
        let long = cases_with(Profile::Ensemble, counts, longer);
        let find_long = |name: &str| long.iter().find(|c| c.name == name).unwrap();
        assert_eq!(
            find_long("intruder-18").simulated_time(Profile::Ensemble),
            (21_200.0, 29_200.0)
        );
        assert_eq!(find_long("intruder-18").averaging.average_time, 1000.0);
        for name in ["incline-13.5", "incline-19.5", "silo-25"] {
            assert_eq!(
                find_long(name).simulated_time(Profile::Ensemble),
                find(name).simulated_time(Profile::Ensemble),
                "{name}"
            );
        }
        // --from-rest keeps the averaging time it was given.
        let rest = from_rest(
            cases_with(
                Profile::Ensemble,
                counts,
                AverageTimes::parse("incline=400").unwrap(),
            ),
            Profile::Ensemble,
        );
        let layer = rest.iter().find(|c| c.name == "incline-14.5").unwrap();
        assert_eq!(layer.averaging.average_time, 400.0);
        assert_eq!(
            AverageTimes::parse("silo=0.5").unwrap_err().to_string(),
            "invalid --average silo = 0.5: allowed a number of time units from 1 to 10000"
        );
        assert!(AverageTimes::parse("walls=5")
            .unwrap_err()
            .to_string()
            .starts_with("invalid --average = walls: allowed KEY=VALUE"));
        // A key left out keeps its count.
        let only_silo = ReplicaCounts::PAPER.with_options("silo=8").unwrap();
        assert_eq!(
            (only_silo.incline, only_silo.intruder, only_silo.silo),
            (20, 100, 8)
        );
    }

    #[test]
    fn replica_counts_out_of_range_or_malformed_are_refused_naming_the_key_and_range() {
        let refused = |text: &str| {
            ReplicaCounts::PAPER
                .with_options(text)
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            refused("silo=1"),
            "invalid --replicas silo = 1: allowed an integer from 2 to 2000"
        );
        assert_eq!(
            refused("incline=201"),
            "invalid --replicas incline = 201: allowed an integer from 2 to 200"
        );
        assert_eq!(
            refused("intruder=many"),
            "invalid --replicas intruder = many: allowed an integer from 2 to 1000"
        );
        assert_eq!(
            refused("intruder=-3"),
            "invalid --replicas intruder = -3: allowed an integer from 2 to 1000"
        );
        for bad in ["box=4", "silo", ""] {
            assert!(
                refused(bad).starts_with("invalid --replicas = ")
                    && refused(bad).contains("with KEY one of incline, intruder, silo"),
                "{bad}: {}",
                refused(bad)
            );
        }
        // The upper ends themselves are accepted.
        let most = ReplicaCounts::PAPER
            .with_options("incline=200,intruder=1000,silo=2000")
            .unwrap();
        assert_eq!((most.incline, most.intruder, most.silo), (200, 1000, 2000));
    }
}
