//! The friction-law calibration behind `grains study calibrate`: layers of the paper's incline
//! (N = 1500, L = 25 d, from the same loose preparation) flow at several angles for each value
//! of γ_t, and each run keeps a per-window record: the kinetic energy and mean velocity of the
//! grains and the coarse-graining sums of the window in depth bands. Steadiness is decided
//! afterwards from those records (`assess`), so a stricter criterion can be applied again
//! without rerunning.
//!
//! Steady here means: over the last `steady_windows` windows, the kinetic energy per grain
//! *and* the mean velocity each lie within `tolerance` of their mean, without drift between
//! the first and last (`steady::is_steady` on both), and the averaged layer satisfies the
//! momentum balance: bulk −σxy/σyy within 3 % + 2σ of tan θ (the bulk-incline claim's
//! tolerance). The kinetic energy alone passes a layer that creeps to a stop slowly enough;
//! the velocity and momentum tests catch it (measured: γ_t = 1000 at 13.5° held its velocity
//! within 3 % over 150 time units at ⟨v_x⟩ ≈ 1 while −σxy/σyy = 0.266 ± 0.004 against
//! tan θ = 0.240: a layer slowly stopping). The averages of a steady run are taken over the
//! windows from the first steady triple on; a run that never meets the criterion is reported
//! with its last windows, marked not steady, and left out of the fit.

use crate::rheology::fit::{FitResult, Point};
use grains::cg::accumulator::{spec_digest, Accumulator, Block, BlockKind, Header};
use grains::cg::fields::{Fields, F};
use grains::cg::filters::{keep_mask, FilterOptions};
use grains::cg::grid::CgGrid;
use grains::cg::steady::is_steady;
use grains::error::EngineError;
use grains::scene::SceneSpec;
use grains::validation::flow::{bulk, Estimate};
use grains::world::World;
use serde::{Deserialize, Serialize};

/// The schedule and criterion of the calibration runs, in simulated time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationPlan {
    /// Window length (the steady criterion's window).
    pub window: f64,
    /// Longest run.
    pub max_time: f64,
    /// Windows the criterion looks at.
    pub steady_windows: u32,
    /// Relative spread and drift allowed over them.
    pub tolerance: f64,
    /// Windows averaged after the first steady triple before a run stops.
    pub windows_after: u32,
    /// Depth-band height (the coarse-graining width) and the sampling interval of the sums.
    pub band: f64,
    pub sample_every: f64,
}

impl CalibrationPlan {
    /// The full study: the steady-state generation criterion of `grains reproduce`
    /// (3 windows of 50 within 3 %), runs up to 2500 time units.
    pub const FULL: CalibrationPlan = CalibrationPlan {
        window: 50.0,
        max_time: 2500.0,
        steady_windows: 3,
        tolerance: 0.03,
        windows_after: 3,
        band: 2.0,
        sample_every: 0.5,
    };

    /// `--quick`: the same criterion, runs up to 1000 time units.
    pub const QUICK: CalibrationPlan = CalibrationPlan {
        max_time: 1000.0,
        windows_after: 2,
        ..CalibrationPlan::FULL
    };

    pub fn validate(&self) -> Result<(), EngineError> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(EngineError::input(name, v, "a finite time > 0"))
            }
        };
        positive("window", self.window)?;
        positive("max_time", self.max_time)?;
        positive("sample_every", self.sample_every)?;
        if self.max_time < self.window * self.steady_windows as f64 {
            return Err(EngineError::input(
                "max_time",
                self.max_time,
                "at least steady_windows windows",
            ));
        }
        if self.steady_windows < 2 {
            return Err(EngineError::input(
                "steady_windows",
                self.steady_windows,
                ">= 2",
            ));
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(EngineError::input("tolerance", self.tolerance, "in (0, 1)"));
        }
        Ok(())
    }
}

/// What one window recorded besides its coarse-graining sums.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindowRecord {
    /// Simulated time at the window's end.
    pub t_end: f64,
    /// Kinetic energy per grain and mean grain velocity (x), averaged over the window.
    pub kinetic_energy: f64,
    pub mean_vx: f64,
}

/// A calibration run in progress: the per-window records so far, the window being filled and
/// the accumulator of finished windows (one block per window). It travels in checkpoints
/// (attachment `calibration`), so a resumed run records the same bits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationRun {
    pub plan: CalibrationPlan,
    pub start_step: u64,
    pub window_steps: u64,
    pub max_steps: u64,
    /// Steps between samples of the energy and velocity, and of the sums.
    pub scalar_stride: u64,
    pub sum_stride: u64,
    pub windows: Vec<WindowRecord>,
    pub acc: Accumulator,
    current: Block,
    energy_sum: f64,
    vx_sum: f64,
    scalar_samples: u64,
}

pub const ATTACHMENT: &str = "calibration";

impl CalibrationRun {
    pub fn new(
        spec: &SceneSpec,
        world: &World,
        plan: &CalibrationPlan,
    ) -> Result<CalibrationRun, EngineError> {
        plan.validate()?;
        let dt = world.dt();
        let steps = |t: f64| (libm::round(t / dt) as u64).max(1);
        let grid = CgGrid::for_scene(spec, plan.band)?;
        let spec_toml = spec.identity_toml();
        let current = Block::new(0, &grid, world.time(), None);
        Ok(CalibrationRun {
            plan: *plan,
            start_step: world.step_number(),
            window_steps: steps(plan.window),
            max_steps: steps(plan.max_time),
            scalar_stride: steps(0.1),
            sum_stride: steps(plan.sample_every),
            windows: Vec::new(),
            acc: Accumulator {
                header: Header {
                    spec_digest: spec_digest(&spec_toml),
                    spec_toml,
                    ensemble_seed: spec.seed,
                    kernel: grains::cg::kernel::Kernel::box_of(grid.dy),
                    grid,
                    kind: BlockKind::TimeBlock,
                    settle_time: 0.0,
                    average_time: plan.max_time,
                    sample_every: plan.sample_every,
                    time_blocks: (plan.max_time / plan.window).ceil() as u64,
                    steady: None,
                    steady_reference: None,
                    branch: None,
                },
                blocks: Vec::new(),
            },
            current,
            energy_sum: 0.0,
            vx_sum: 0.0,
            scalar_samples: 0,
        })
    }

    /// Lets a run continue to `plan`'s longer `max_time` when the plan is otherwise the same
    /// (the windows so far stay valid: the criterion reads them in order, whatever the limit).
    /// Returns whether the run now follows `plan`; a shorter limit or any other difference is
    /// refused (false), and the caller starts the run over.
    pub fn extend_to(&mut self, plan: &CalibrationPlan, dt: f64) -> bool {
        let same_otherwise = CalibrationPlan {
            max_time: self.plan.max_time,
            ..*plan
        } == self.plan;
        if !same_otherwise || plan.max_time < self.plan.max_time {
            return false;
        }
        self.plan = *plan;
        self.max_steps = (libm::round(plan.max_time / dt) as u64).max(1);
        self.acc.header.average_time = plan.max_time;
        self.acc.header.time_blocks = (plan.max_time / plan.window).ceil() as u64;
        true
    }

    /// Call after every step: samples on schedule and closes windows.
    pub fn observe(&mut self, world: &World) {
        let since = world.step_number() - self.start_step;
        if since.is_multiple_of(self.scalar_stride) {
            let n = world.particles().n_mobile.max(1) as f64;
            self.energy_sum += world.particles().kinetic_energy() / n;
            self.vx_sum += world.particles().mean_velocity().x;
            self.scalar_samples += 1;
        }
        if since.is_multiple_of(self.sum_stride) {
            let grid = self.acc.header.grid.clone();
            self.current.sample(world, &grid);
        }
        if since.is_multiple_of(self.window_steps) {
            let samples = self.scalar_samples.max(1) as f64;
            self.windows.push(WindowRecord {
                t_end: world.time(),
                kinetic_energy: self.energy_sum / samples,
                mean_vx: self.vx_sum / samples,
            });
            let next = Block::new(
                self.windows.len() as u64,
                &self.acc.header.grid,
                world.time(),
                None,
            );
            self.acc
                .blocks
                .push(std::mem::replace(&mut self.current, next));
            (self.energy_sum, self.vx_sum, self.scalar_samples) = (0.0, 0.0, 0);
        }
    }

    /// Whether the run has what it needs: steady plus the windows after it, or its time limit.
    pub fn finished(&self, world: &World) -> bool {
        if world.step_number() - self.start_step >= self.max_steps {
            return true;
        }
        let k = self.plan.steady_windows as usize;
        first_steady(&self.windows, k, self.plan.tolerance)
            .is_some_and(|s| self.windows.len() >= s + 1 + self.plan.windows_after as usize)
    }

    /// The most steps the run may still take (its time limit).
    pub fn steps_left(&self, world: &World) -> u64 {
        self.max_steps
            .saturating_sub(world.step_number() - self.start_step)
    }

    pub fn encode(&self) -> Vec<u8> {
        bincode::serde::encode_to_vec(self, bincode::config::standard()).expect("encodes")
    }

    pub fn decode(bytes: &[u8]) -> Result<CalibrationRun, EngineError> {
        // Bounded by the input's size: a resealed length field is an error, not an abort.
        grains::checkpoint::decode_bounded(bytes)
            .map(|(r, _)| r)
            .map_err(|e| EngineError::File(format!("calibration record is corrupt: {e}")))
    }
}

/// Index of the first window that closes `k` consecutive windows steady in both the kinetic
/// energy and the mean velocity.
pub fn first_steady(windows: &[WindowRecord], k: usize, tolerance: f64) -> Option<usize> {
    (k.saturating_sub(1)..windows.len()).find(|&i| {
        let w = &windows[i + 1 - k..=i];
        let energy: Vec<f64> = w.iter().map(|r| r.kinetic_energy).collect();
        let velocity: Vec<f64> = w.iter().map(|r| r.mean_vx).collect();
        is_steady(&energy, k, tolerance) && is_steady(&velocity, k, tolerance)
    })
}

/// The verdict on one run, from its records alone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunAssessment {
    pub steady: bool,
    /// The energy-and-velocity part of the criterion alone, and the momentum balance alone.
    pub steady_in_time: bool,
    pub momentum_balanced: bool,
    /// End of the first steady window triple.
    pub steady_at: Option<f64>,
    pub end_time: f64,
    /// Mean velocity of the last window.
    pub final_mean_vx: f64,
    /// Windows averaged (from the first steady triple on; the last triple if not steady).
    pub windows_averaged: usize,
    /// Bulk values over the bands 5 d above the base to 10 d below the surface.
    pub kept_bands: usize,
    pub mu: Estimate,
    pub phi: Estimate,
    pub inertial: Estimate,
    /// −σxy/σyy, which the momentum balance sets to tan θ in a steady layer.
    pub stress_ratio: Estimate,
    /// (I, μ) of every kept band, for the μ(I) fit.
    pub points: Vec<(f64, f64, f64)>,
}

/// Relative tolerance of the momentum-balance test (plus twice the measured error).
pub const MOMENTUM_TOLERANCE: f64 = 0.03;

/// Applies the criterion to a run's records and averages the windows it selects.
pub fn assess(
    run: &CalibrationRun,
    spec: &SceneSpec,
    density: f64,
) -> Result<RunAssessment, EngineError> {
    let k = run.plan.steady_windows as usize;
    let n = run.windows.len();
    if n < k {
        return Err(EngineError::Analysis(format!(
            "a calibration run needs at least {k} windows, this one has {n}"
        )));
    }
    let steady = first_steady(&run.windows, k, run.plan.tolerance);
    let from = steady.map_or(n - k, |s| s + 1 - k);
    let acc = Accumulator {
        header: run.acc.header.clone(),
        blocks: run.acc.blocks[from..n].to_vec(),
    };
    let fields = Fields::from_accumulator(&acc, density);
    let opts = FilterOptions {
        boundary_distance: Some(5.0),
        surface_distance: Some(10.0),
        max_relative_error: None,
    };
    let keep = keep_mask(&fields, spec, &opts);
    let kept: Vec<usize> = (0..keep.len()).filter(|&c| keep[c]).collect();
    let stress_ratio = crate::reproduce::analysis::stress_ratio(&fields, &keep);
    let points = kept
        .iter()
        .map(|&c| {
            (
                fields.get(c, F::Inertial),
                fields.get(c, F::Mu),
                fields.err(c, F::Mu),
            )
        })
        .filter(|(i, m, e)| i.is_finite() && m.is_finite() && e.is_finite() && *e > 0.0)
        .collect();
    let last = run.windows[n - 1];
    let tan = spec.incline_angle().map(|t| libm::tan(t.to_radians()));
    let momentum_balanced = tan.is_some_and(|tan| {
        (stress_ratio.value - tan).abs() <= MOMENTUM_TOLERANCE * tan + 2.0 * stress_ratio.error
    });
    Ok(RunAssessment {
        steady: steady.is_some() && momentum_balanced,
        steady_in_time: steady.is_some(),
        momentum_balanced,
        steady_at: steady.map(|s| run.windows[s].t_end),
        end_time: last.t_end,
        final_mean_vx: last.mean_vx,
        windows_averaged: n - from,
        kept_bands: kept.len(),
        mu: bulk(&fields, &keep, F::Mu),
        phi: bulk(&fields, &keep, F::Phi),
        inertial: bulk(&fields, &keep, F::Inertial),
        stress_ratio,
        points,
    })
}

/// One setting's summary over its angles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SettingSummary {
    pub gamma_t: f64,
    /// (θ, steady) of every angle run, ascending θ.
    pub angles: Vec<(f64, bool)>,
    /// Every scanned angle steady.
    pub all_steady: bool,
    /// Lowest steady angle, and the highest non-steady angle below it (the bracket).
    pub lowest_steady: Option<f64>,
    pub highest_unsteady_below: Option<f64>,
    /// μ(I) over the kept bands of every steady angle (None with fewer than 2 steady angles).
    pub fit: Option<FitResult>,
    /// Bulk φ, mean over the steady angles.
    pub phi: Option<f64>,
}

/// Summarises the runs of one setting (θ and its assessment).
pub fn summarise(gamma_t: f64, runs: &[(f64, RunAssessment)]) -> SettingSummary {
    let mut angles: Vec<(f64, bool)> = runs.iter().map(|(t, a)| (*t, a.steady)).collect();
    angles.sort_by(|a, b| a.0.total_cmp(&b.0));
    let lowest_steady = angles.iter().find(|a| a.1).map(|a| a.0);
    let highest_unsteady_below =
        lowest_steady.and_then(|lo| angles.iter().rev().find(|a| !a.1 && a.0 < lo).map(|a| a.0));
    let steady: Vec<&RunAssessment> = runs.iter().filter(|r| r.1.steady).map(|r| &r.1).collect();
    let points: Vec<Point> = steady
        .iter()
        .flat_map(|a| a.points.iter())
        .map(|&(x, y, sigma)| Point {
            x,
            y,
            sigma,
            sigma_x: 0.0,
        })
        .collect();
    let fit = (steady.len() >= 2)
        .then(|| crate::reproduce::analysis::fit_mu_law(points).ok())
        .flatten();
    let phi = (!steady.is_empty())
        .then(|| steady.iter().map(|a| a.phi.value).sum::<f64>() / steady.len() as f64);
    SettingSummary {
        gamma_t,
        all_steady: angles.iter().all(|a| a.1),
        angles,
        lowest_steady,
        highest_unsteady_below,
        fit,
        phi,
    }
}

/// What a calibration study concludes (`calibrate.json`; the report's "Model choices" reads
/// the shipped one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationScan {
    pub numerics: String,
    pub plan: CalibrationPlan,
    pub criterion: String,
    pub settings: Vec<SettingSummary>,
    pub chosen_gamma_t: Option<f64>,
    pub chosen_reason: Option<String>,
    /// Wall and CPU seconds of the study as run (CPU = wall x threads, an upper bound).
    pub wall_seconds: f64,
    pub threads: usize,
}

/// The paper's window of steady incline flow, in degrees.
pub const PAPER_WINDOW: (f64, f64) = (13.5, 19.5);

impl SettingSummary {
    /// Every scanned angle inside the paper's window is steady (and at least one was run).
    pub fn window_steady(&self) -> bool {
        let inside: Vec<bool> = self
            .angles
            .iter()
            .filter(|a| (PAPER_WINDOW.0..=PAPER_WINDOW.1).contains(&a.0))
            .map(|a| a.1)
            .collect();
        !inside.is_empty() && inside.iter().all(|&s| s)
    }
}

pub const CRITERION: &str = "kinetic energy per grain and mean velocity: the last steady_windows \
     window means each within tolerance of their mean, first-to-last drift within tolerance";

/// The default the study recommends: among settings with every scanned angle of the paper's
/// window steady, the largest γ_t — the paper's law is Coulomb friction, which the dashpot
/// regularises and approaches as γ_t grows, so the stiffest setting that keeps the window
/// steady is the closest to it (a rule on the law, not on a result the verdicts test). If none
/// is steady everywhere: the lowest steady angle, then the most steady angles.
pub fn choose(summaries: &[SettingSummary]) -> Option<&SettingSummary> {
    let all: Vec<&SettingSummary> = summaries.iter().filter(|s| s.window_steady()).collect();
    if !all.is_empty() {
        return all
            .into_iter()
            .max_by(|a, b| a.gamma_t.total_cmp(&b.gamma_t));
    }
    summaries.iter().min_by(|a, b| {
        let lo = |s: &SettingSummary| s.lowest_steady.unwrap_or(f64::INFINITY);
        let count = |s: &SettingSummary| s.angles.iter().filter(|x| x.1).count();
        lo(a).total_cmp(&lo(b)).then(count(b).cmp(&count(a)))
    })
}

/// What the incline's μ(I) fit must give for a friction law that lets 13.5–19.5° flow
/// steadily: μ_s below the bulk μ = |τ|/P of a 13.5° layer (≈ 1.04 tan 13.5° = 0.250) and μ_m
/// above tan 19.5° less 0.02. The report's Model-choices row checks the fit against it.
pub mod steady_window {
    use crate::rheology::fit::FitResult;

    pub const MU_S_MAX: f64 = 0.250;

    pub fn mu_m_min() -> f64 {
        libm::tan(19.5f64.to_radians()) - 0.02
    }

    /// Whether μ_s and μ_m (the fit's first two values) lie on the window's side of each bound.
    pub fn holds(fit: &FitResult) -> (bool, bool) {
        (fit.values[0] <= MU_S_MAX, fit.values[1] >= mu_m_min())
    }
}

/// The next angle of the bisection for the lowest steady angle of one setting: halfway (on a
/// 0.25° grid) between its lowest steady angle and the highest unsteady angle below it (3°
/// below when none was run), unless that angle was tried already or the bracket is closed.
/// None also when the setting has no steady angle.
pub fn next_bisection_angle(summary: &SettingSummary, tried: &[f64]) -> Option<f64> {
    let lo = summary.lowest_steady?;
    let below = summary.highest_unsteady_below.unwrap_or(lo - 3.0);
    let mid = ((lo + below) * 0.5 * 4.0).round() / 4.0;
    (mid > below && mid < lo && !tried.contains(&mid)).then_some(mid)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run stopped at a short limit and extended to a longer one ends in the same bits
    /// (world, windows, sums) as a run planned with the longer limit from the start; any other
    /// change of plan, or a shorter limit, is refused.
    #[test]
    fn a_run_extended_to_a_longer_limit_equals_one_planned_that_long() {
        let spec = {
            let mut s = grains::SceneSpec::builtin("incline").unwrap();
            s.set("n", "120").unwrap();
            s.set("length", "8").unwrap();
            s
        };
        let long = CalibrationPlan {
            window: 0.05,
            max_time: 0.4,
            steady_windows: 3,
            tolerance: 1e-9,
            windows_after: 1,
            band: 2.0,
            sample_every: 0.01,
        };
        let short = CalibrationPlan {
            max_time: 0.2,
            ..long
        };
        // What `grains study calibrate` does through the run driver: step, record, until done.
        let finish = |world: &mut World, run: &mut CalibrationRun| {
            while !run.finished(world) {
                world.step().unwrap();
                run.observe(world);
            }
        };
        let (mut a, mut b) = (spec.build().unwrap(), spec.build().unwrap());
        let mut straight = CalibrationRun::new(&spec, &a, &long).unwrap();
        finish(&mut a, &mut straight);
        let mut extended = CalibrationRun::new(&spec, &b, &short).unwrap();
        finish(&mut b, &mut extended);
        assert!(extended.windows.len() < straight.windows.len());
        assert!(!extended
            .clone()
            .extend_to(&CalibrationPlan { band: 3.0, ..long }, b.dt()));
        assert!(
            !straight.clone().extend_to(&short, a.dt()),
            "a shorter limit"
        );
        assert!(extended.extend_to(&long, b.dt()));
        finish(&mut b, &mut extended);
        assert_eq!(a.digest(), b.digest());
        assert_eq!(extended.encode(), straight.encode());
    }

    fn windows(energy: &[f64], velocity: &[f64]) -> Vec<WindowRecord> {
        energy
            .iter()
            .zip(velocity)
            .enumerate()
            .map(|(k, (&e, &v))| WindowRecord {
                t_end: 50.0 * (k + 1) as f64,
                kinetic_energy: e,
                mean_vx: v,
            })
            .collect()
    }

    #[test]
    fn a_layer_creeping_to_a_stop_is_not_steady_even_with_flat_energy() {
        // Energy flat within 3 % (fluctuation-dominated) but the mean velocity falls 10 % per
        // window: a decelerating layer.
        let w = windows(&[1.0, 1.01, 0.99, 1.0], &[1.0, 0.9, 0.81, 0.73]);
        assert_eq!(first_steady(&w, 3, 0.03), None);
        // Both flat from the second window on: steady at the fourth.
        let w = windows(&[2.0, 1.0, 1.01, 0.995], &[3.0, 1.0, 1.01, 1.0]);
        assert_eq!(first_steady(&w, 3, 0.03), Some(3));
    }

    fn assessed(steady: bool, mu_s: f64) -> (f64, RunAssessment) {
        let points = (1..=6)
            .map(|k| {
                let i = 0.02 * k as f64;
                (i, mu_s + 0.4 * i / (i + 0.1), 0.003)
            })
            .collect();
        let e = Estimate {
            value: 0.8,
            error: 0.001,
        };
        (
            0.0,
            RunAssessment {
                steady,
                steady_in_time: steady,
                momentum_balanced: true,
                steady_at: steady.then_some(500.0),
                end_time: 600.0,
                final_mean_vx: 1.0,
                windows_averaged: 3,
                kept_bands: 6,
                mu: e,
                phi: e,
                inertial: e,
                stress_ratio: e,
                points,
            },
        )
    }

    #[test]
    fn choose_prefers_a_setting_steady_at_every_angle_then_the_stiffest() {
        let with = |g: f64, steady: [bool; 3], mu_s: f64| {
            let runs: Vec<(f64, RunAssessment)> = [13.5, 16.5, 19.5]
                .iter()
                .zip(steady)
                .map(|(&t, s)| (t, assessed(s, mu_s).1))
                .collect();
            summarise(g, &runs)
        };
        let partial = with(10.0, [false, true, true], 0.20);
        let strong = with(100.0, [true, true, true], 0.26);
        let medium = with(30.0, [true, true, true], 0.23);
        assert_eq!(partial.lowest_steady, Some(16.5));
        assert_eq!(partial.highest_unsteady_below, Some(13.5));
        assert!(medium.all_steady && !partial.all_steady);
        let fit = medium.fit.as_ref().expect("two steady angles fit");
        assert!(
            (fit.values[0] - 0.23).abs() < 1e-3,
            "mu_s = {}",
            fit.values[0]
        );
        let summaries = vec![partial.clone(), strong, medium];
        assert_eq!(choose(&summaries).map(|s| s.gamma_t), Some(100.0));
        // Nothing steady everywhere: the lowest steady angle wins.
        let none_all = vec![partial, with(300.0, [false, false, true], 0.3)];
        assert_eq!(choose(&none_all).map(|s| s.gamma_t), Some(10.0));
        // A setting with no finished run is not "steady everywhere".
        assert!(!summarise(1.0, &[]).window_steady());
    }

    #[test]
    fn the_bisection_halves_the_bracket_on_a_quarter_degree_grid_and_stops_when_closed() {
        let summary = |angles: &[(f64, bool)]| {
            let lowest_steady = angles.iter().find(|a| a.1).map(|a| a.0);
            SettingSummary {
                gamma_t: 100.0,
                angles: angles.to_vec(),
                all_steady: angles.iter().all(|a| a.1),
                lowest_steady,
                highest_unsteady_below: lowest_steady
                    .and_then(|lo| angles.iter().rev().find(|a| !a.1 && a.0 < lo).map(|a| a.0)),
                fit: None,
                phi: None,
            }
        };
        // 13.5 unsteady, 16.5 steady: halfway is 15.0.
        let s = summary(&[(13.5, false), (16.5, true), (19.5, true)]);
        assert_eq!(next_bisection_angle(&s, &[13.5, 16.5, 19.5]), Some(15.0));
        // 15.0 tried already: nothing new.
        assert_eq!(next_bisection_angle(&s, &[13.5, 15.0, 16.5, 19.5]), None);
        // No unsteady angle below: 3° below the lowest steady one bounds the bracket.
        let s = summary(&[(13.5, true), (19.5, true)]);
        assert_eq!(next_bisection_angle(&s, &[13.5, 19.5]), Some(12.0));
        // A bracket narrower than the grid is closed: 15.0 | 15.25 rounds onto an end.
        let s = summary(&[(15.0, false), (15.25, true)]);
        assert_eq!(next_bisection_angle(&s, &[15.0, 15.25]), None);
        // No steady angle: no bisection.
        let s = summary(&[(13.5, false), (16.5, false)]);
        assert_eq!(next_bisection_angle(&s, &[13.5, 16.5]), None);
    }
}
