//! `grains study`: accuracy, stability, the friction calibration, the intruder placement
//! scan, the quick-against-paper numerics comparison, decorrelation times, ensemble
//! equivalence and the plane shear's mu(I).

pub mod accuracy;
pub mod calibrate;
pub mod config_scan;
pub mod decorrelation;
pub mod equivalence;
pub mod numerics;
pub mod placement;
pub mod plane_shear;
pub mod stability;
pub mod start_speed;

use crate::error::CliResult;
use clap::{Args, Subcommand};

#[derive(Args)]
pub struct StudyArgs {
    /// Worker threads of every study (default: all cores). Never changes a bit.
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    #[command(subcommand)]
    which: StudyKind,
}

#[derive(Subcommand)]
enum StudyKind {
    /// Scan the friction law's gamma_t on the incline at several angles: steady or not, time to
    /// steady, lowest steady angle, mu_s and phi per setting; calibrate.csv + chart in DIR
    /// (resumable: finished runs are kept).
    Calibrate(calibrate::CalibrateArgs),
    /// Analyse an intruder height scan (scripts/intruder-scan.sh): psi just above the
    /// intruder, stagnant area, span of I and the mu(I) fit's I0 per height, and the default
    /// height by the stated rule; placement.json/csv/md in --out.
    IntruderPlacement(placement::PlacementArgs),
    /// Analyse an intruder configuration scan (scripts/intruder-config-scan.sh): the bottom
    /// layer's speed against the plain layer's, the stagnant area, psi per sector above the
    /// intruder, kept cells and I span per configuration and seed, and the configuration by
    /// the rule fixed before the scan; configurations.json/csv/md in --out.
    IntruderConfig(config_scan::ConfigScanArgs),
    /// Compare two accumulators of one quick-plan case averaged alike under two numerics (the
    /// report's quick-against-paper table and Holm's test, for any pair).
    NumericsCompare(numerics::NumericsArgs),
    /// How long a steady state takes to forget its configuration: integrated autocorrelation
    /// times of the bulk observables and the 1/e time of the grains' height correlation
    /// (decorrelation.csv/json in --out); the branch time of replicas from a mother state.
    Decorrelation(decorrelation::DecorrelationArgs),
    /// Whether two ensembles of one case give the same fields, means and errors inside their
    /// 95 % bands (e.g. branched replicas against prepared ones); equivalence.csv in --out.
    Equivalence(equivalence::EquivalenceArgs),
    /// The surface speed of the Bagnold profile fitted to a layer's state: the `start_speed`
    /// that starts a run of the case flowing near it (prints `... start_speed U` per file).
    StartSpeed(start_speed::StartSpeedArgs),
    /// Sweep t_c/dt, kn and scheme; cost and errors (collision, gas, steady incline flow).
    Accuracy(accuracy::AccuracyArgs),
    /// Largest stable dt/t_c per scheme for a dense pile and a high-speed impact.
    Stability(stability::StabilityArgs),
    /// mu(I) of simple shear between rough walls (the plane-shear scene) at a sweep of wall
    /// speeds, in the bulk; plane-shear.csv, the mu(I) fit and a chart in DIR (resumable:
    /// finished speeds are kept).
    PlaneShear(plane_shear::PlaneShearArgs),
}

pub fn run(a: StudyArgs) -> CliResult<()> {
    match a.which {
        StudyKind::Accuracy(a) => accuracy::run(a),
        StudyKind::Stability(a) => stability::run(a),
        StudyKind::Calibrate(a) => calibrate::run(&a),
        StudyKind::IntruderPlacement(a) => placement::run(&a),
        StudyKind::IntruderConfig(a) => config_scan::run(&a),
        StudyKind::NumericsCompare(a) => numerics::run(&a),
        StudyKind::Decorrelation(a) => decorrelation::run(&a),
        StudyKind::Equivalence(a) => equivalence::run(&a),
        StudyKind::StartSpeed(a) => start_speed::run(&a),
        StudyKind::PlaneShear(a) => plane_shear::run(&a),
    }
}
