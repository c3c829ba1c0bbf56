//! Steady-state detection before averaging. A flow started from rest takes a time that depends
//! on the scene and the angle to become steady (an incline at 19° needs several hundred time
//! units), so a fixed settle time either wastes work or averages a transient. The criterion:
//!
//! the kinetic energy per mobile grain and the mean grain speed |⟨v⟩|, each averaged over
//! consecutive windows of `window` time units, are steady once, for both, the last `windows`
//! window means all lie within `tolerance` (relative) of their mean and the first and last of
//! them differ by less than `tolerance` (no drift). The energy alone passed a layer creeping
//! towards a stop slowly enough (its energy is dominated by fluctuations); the mean speed is the
//! flow's own test: constant velocity on an incline, constant discharge in the silo.
//!
//! It is checked only at window ends after the minimum settle time; a run that has not met it
//! by `max_settle` starts averaging anyway and its block is marked not steady, which the
//! reports show. With a reference (`bracket`: the same case approached from above) the flow is
//! steady only at a window end where the criterion holds and its mean speed also agrees with
//! the reference (`observe_against`). The detector's state travels in the averaging attachment of checkpoints, so a
//! resumed run detects steadiness at the same step as one that never stopped.

use super::bracket::{Agreement, Reference};
use crate::error::EngineError;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// The user's criterion, in simulated time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SteadyCriterion {
    /// Length of one window, in sqrt(d/g).
    pub window: f64,
    /// How many consecutive window means must agree (≥ 2).
    pub windows: u32,
    /// Relative tolerance of the agreement, in (0, 1).
    pub tolerance: f64,
    /// Time after which averaging starts anyway (the block is marked not steady), in sqrt(d/g)
    /// from the start of settling.
    pub max_settle: f64,
}

/// The detector's state (all in steps; plain sums in sampling order).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SteadyDetector {
    /// Length of one window, in steps.
    pub window_steps: u64,
    /// How many consecutive window means must agree.
    pub windows: u32,
    /// Relative tolerance of the agreement.
    pub tolerance: f64,
    /// The step the first window starts at.
    pub start_step: u64,
    /// Steps between samples of the kinetic energy (window ends are always sampled).
    pub sample_stride: u64,
    /// Steps at which detection may first succeed, and at which it gives up.
    pub earliest_step: u64,
    /// The window end nearest `max_settle` (not before the first test): the detector gives up there.
    pub deadline_step: u64,
    /// The window being filled: Σ kinetic energy per grain, Σ mean speed, the number of samples.
    pub window_sum: f64,
    /// Σ of the mean grain speed |⟨v⟩| over the window's samples.
    pub speed_sum: f64,
    /// Samples in the window being filled.
    pub window_samples: u64,
    /// Means of the finished windows, oldest first (only the last `windows` are kept).
    pub history: Vec<f64>,
    /// Means of the mean speed of the finished windows, oldest first, as `history`.
    pub speed_history: Vec<f64>,
}

/// Checkpoint attachment of a run's `--until-steady` detector (the averaging's own detector
/// travels inside the averaging attachment).
pub const ATTACHMENT: &str = "steady";

/// What the detector says after a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detection {
    /// The criterion is not met yet.
    Settling,
    /// The criterion (and the reference, if any) is met.
    Steady,
    /// The deadline passed without the criterion being met.
    GaveUp,
}

impl SteadyCriterion {
    /// Checks the ranges: window > 0, windows ≥ 2, tolerance in (0, 1), max_settle ≥ 0.
    pub fn validate(&self) -> Result<(), EngineError> {
        if !(self.window.is_finite() && self.window > 0.0) {
            return Err(EngineError::input("steady_window", self.window, "> 0"));
        }
        if self.windows < 2 {
            return Err(EngineError::input("steady_windows", self.windows, ">= 2"));
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(EngineError::input(
                "steady_tolerance",
                self.tolerance,
                "in (0, 1)",
            ));
        }
        if !(self.max_settle.is_finite() && self.max_settle >= 0.0) {
            return Err(EngineError::input(
                "max_settle",
                self.max_settle,
                "a finite time >= settle",
            ));
        }
        Ok(())
    }
}

impl SteadyDetector {
    /// A detector whose windows start at `start_step`.
    pub fn new(
        c: &SteadyCriterion,
        dt: f64,
        start_step: u64,
        min_settle_steps: u64,
        sample_stride: u64,
    ) -> Result<SteadyDetector, EngineError> {
        c.validate()?;
        let window_steps = (libm::round(c.window / dt) as u64).max(1);
        let max_steps = libm::round(c.max_settle / dt) as u64;
        if max_steps < min_settle_steps {
            return Err(EngineError::input(
                "max_settle",
                c.max_settle,
                "a time >= settle",
            ));
        }
        // The criterion is tested at window ends only, so the deadline is one: the window end
        // nearest max_settle (a deadline a few rounded steps past an end would let a run go on
        // settling for almost a whole window more), and not before the first test.
        let nearest_end = libm::round(max_steps as f64 / window_steps as f64) as u64;
        let first_test = min_settle_steps.div_ceil(window_steps);
        Ok(SteadyDetector {
            window_steps,
            windows: c.windows,
            tolerance: c.tolerance,
            start_step,
            sample_stride: sample_stride.max(1),
            earliest_step: start_step + min_settle_steps,
            deadline_step: start_step + nearest_end.max(first_test) * window_steps,
            window_sum: 0.0,
            speed_sum: 0.0,
            window_samples: 0,
            history: Vec::new(),
            speed_history: Vec::new(),
        })
    }

    /// Whether this detector applies `c` (window, count and tolerance; `max_settle` aside).
    pub fn follows(&self, c: &SteadyCriterion, dt: f64) -> bool {
        self.window_steps == (libm::round(c.window / dt) as u64).max(1)
            && self.windows == c.windows
            && self.tolerance == c.tolerance
    }

    /// Bytes of the detector's state (bincode), for checkpoint attachments.
    pub fn encode(&self) -> Vec<u8> {
        bincode::serde::encode_to_vec(self, bincode::config::standard()).expect("encodes")
    }

    /// Reads the bytes `encode` writes, and refuses a detector no run writes (`validate`).
    pub fn decode(bytes: &[u8]) -> Result<SteadyDetector, EngineError> {
        let d: SteadyDetector = crate::checkpoint::decode_bounded(bytes)
            .map(|(d, _)| d)
            .map_err(|e| {
                EngineError::File(format!("checkpoint steady-state detector is corrupt: {e}"))
            })?;
        d.validate()?;
        Ok(d)
    }

    /// Refuses a detector no run writes (a resealed checkpoint's): a window or stride of 0
    /// steps, fewer than 2 windows, a tolerance outside (0, 1), steps out of order (start <=
    /// earliest, start <= deadline <= 2^53), sums or means that are not finite, more window
    /// means than it keeps.
    pub fn validate(&self) -> Result<(), EngineError> {
        let field = |f: &str| format!("checkpoint steady detector {f}");
        let max = crate::state_check::MAX_STEP;
        if self.window_steps == 0 || self.window_steps > max || self.sample_stride == 0 {
            return Err(EngineError::input(
                &field("window/stride"),
                format!("{} / {} steps", self.window_steps, self.sample_stride),
                "1 <= steps <= 2^53",
            ));
        }
        if !(2..=1_000_000).contains(&self.windows) {
            return Err(EngineError::input(
                &field("windows"),
                self.windows,
                "2..=1000000",
            ));
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(EngineError::input(
                &field("tolerance"),
                self.tolerance,
                "in (0, 1)",
            ));
        }
        if !(self.start_step <= self.earliest_step
            && self.start_step <= self.deadline_step
            && self.deadline_step <= max
            && self.earliest_step <= max)
        {
            return Err(EngineError::input(
                &field("steps"),
                format!(
                    "start {}, earliest {}, deadline {}",
                    self.start_step, self.earliest_step, self.deadline_step
                ),
                "start <= earliest, start <= deadline, all <= 2^53",
            ));
        }
        let keep = self.windows as usize;
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(self.window_sum.is_finite()
            && self.speed_sum.is_finite()
            && self.window_samples <= max
            && self.history.len() <= keep
            && self.speed_history.len() <= keep
            && finite(&self.history)
            && finite(&self.speed_history))
        {
            return Err(EngineError::input(
                &field("sums"),
                format!(
                    "{} and {} over {} samples, {} and {} window means",
                    self.window_sum,
                    self.speed_sum,
                    self.window_samples,
                    self.history.len(),
                    self.speed_history.len()
                ),
                &format!("finite sums and means, at most {keep} means kept"),
            ));
        }
        Ok(())
    }

    /// Whether the window that closed at `step`, the step of the world the detector last saw
    /// (a restored checkpoint's), met the criterion: a checkpoint written where a run stopped
    /// on it. A resumed run that adds a condition to the criterion must test it here
    /// first, or it would skip the window its uninterrupted twin tested.
    pub fn steady_at_window_end(&self, step: u64) -> bool {
        let since = step.saturating_sub(self.start_step);
        step > self.start_step
            && since.is_multiple_of(self.window_steps)
            && self.window_samples == 0
            && self.criterion_met(step)
    }

    /// The criterion on the finished windows, at a window end `step`.
    fn criterion_met(&self, step: u64) -> bool {
        let keep = self.windows as usize;
        step >= self.earliest_step
            && is_steady(&self.history, keep, self.tolerance)
            && is_steady(&self.speed_history, keep, self.tolerance)
    }

    /// How the mean speeds of the last windows agree with `r` (None before two windows).
    pub fn agreement(&self, r: &Reference) -> Option<Agreement> {
        r.agreement(&self.speed_history, self.windows as usize, self.tolerance)
    }

    /// `observe`, and with a reference, steady only where the mean speed also agrees with it;
    /// a run that meets the criterion but not the reference by the deadline gives up. Also
    /// returns the comparison, made at each window end where the criterion held.
    pub fn observe_against(
        &mut self,
        world: &World,
        reference: Option<&Reference>,
    ) -> (Detection, Option<Agreement>) {
        let d = self.observe(world);
        self.checked(world.step, d, reference)
    }

    /// `sample` with the reference check of `observe_against`.
    pub fn sample_against(
        &mut self,
        step: u64,
        energy_per_grain: f64,
        mean_speed: f64,
        window_end: bool,
        reference: Option<&Reference>,
    ) -> (Detection, Option<Agreement>) {
        let d = self.sample(step, energy_per_grain, mean_speed, window_end);
        self.checked(step, d, reference)
    }

    fn checked(
        &self,
        step: u64,
        d: Detection,
        reference: Option<&Reference>,
    ) -> (Detection, Option<Agreement>) {
        let (Detection::Steady, Some(r)) = (d, reference) else {
            return (d, None);
        };
        let agreement = self.agreement(r);
        let verdict = match agreement {
            Some(a) if a.holds() => Detection::Steady,
            _ if step >= self.deadline_step => Detection::GaveUp,
            _ => Detection::Settling,
        };
        (verdict, agreement)
    }

    /// Call after every step: samples the world's kinetic energy per mobile grain and mean
    /// speed on the detector's schedule and says whether the flow is steady yet.
    pub fn observe(&mut self, world: &World) -> Detection {
        let since = world.step - self.start_step;
        let window_end = since.is_multiple_of(self.window_steps);
        if !(since.is_multiple_of(self.sample_stride) || window_end) {
            return Detection::Settling;
        }
        let n = world.particles.n_mobile.max(1) as f64;
        let speed = world.particles.mean_velocity().length();
        self.sample(
            world.step,
            world.particles.kinetic_energy() / n,
            speed,
            window_end,
        )
    }

    /// Adds one sample (kinetic energy per grain, mean speed) taken at `step`; `window_end`
    /// says whether this step closes a window.
    pub fn sample(
        &mut self,
        step: u64,
        energy_per_grain: f64,
        mean_speed: f64,
        window_end: bool,
    ) -> Detection {
        self.window_sum += energy_per_grain;
        self.speed_sum += mean_speed;
        self.window_samples += 1;
        if !window_end {
            return Detection::Settling;
        }
        let samples = self.window_samples as f64;
        self.history.push(self.window_sum / samples);
        self.speed_history.push(self.speed_sum / samples);
        self.window_sum = 0.0;
        self.speed_sum = 0.0;
        self.window_samples = 0;
        let keep = self.windows as usize;
        for h in [&mut self.history, &mut self.speed_history] {
            if h.len() > keep {
                h.remove(0);
            }
        }
        if self.criterion_met(step) {
            Detection::Steady
        } else if step >= self.deadline_step {
            Detection::GaveUp
        } else {
            Detection::Settling
        }
    }
}

/// The criterion on the last `windows` window means.
pub fn is_steady(history: &[f64], windows: usize, tolerance: f64) -> bool {
    if history.len() < windows || windows < 2 {
        return false;
    }
    let last = &history[history.len() - windows..];
    let mean = last.iter().sum::<f64>() / windows as f64;
    if !(mean.is_finite() && mean > 0.0) {
        return false;
    }
    let spread_ok = last.iter().all(|m| (m - mean).abs() <= tolerance * mean);
    let drift_ok = (last[windows - 1] - last[0]).abs() <= tolerance * mean;
    spread_ok && drift_ok
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_drifting_series_is_not_steady_and_a_flat_one_is() {
        assert!(!is_steady(&[1.0, 1.05, 1.10], 3, 0.03));
        assert!(is_steady(&[1.0, 1.01, 0.995], 3, 0.03));
        assert!(!is_steady(&[1.0, 1.0], 3, 0.03), "too few windows");
        assert!(
            !is_steady(&[0.0, 0.0, 0.0], 3, 0.03),
            "a heap at rest has no steady flow"
        );
    }

    #[test]
    fn detector_waits_for_the_minimum_and_gives_up_at_the_deadline() {
        let c = SteadyCriterion {
            window: 1.0,
            windows: 2,
            tolerance: 0.05,
            max_settle: 5.0,
        };
        let mut d = SteadyDetector::new(&c, 1.0, 0, 3, 1).unwrap();
        // Flat from the start, but steadiness may not be declared before step 3.
        assert_eq!(d.sample(1, 1.0, 1.0, true), Detection::Settling);
        assert_eq!(d.sample(2, 1.0, 1.0, true), Detection::Settling);
        assert_eq!(d.sample(3, 1.0, 1.0, true), Detection::Steady);
        let mut d = SteadyDetector::new(&c, 1.0, 0, 0, 1).unwrap();
        let verdicts: Vec<Detection> = (1..=5).map(|s| d.sample(s, s as f64, 1.0, true)).collect();
        assert_eq!(verdicts[4], Detection::GaveUp);
        assert!(verdicts[..4].iter().all(|v| *v == Detection::Settling));
    }

    /// Windows of 50 time units, max_settle 250, dt 2.9: windows of 17 steps, and 250 is 86
    /// steps, one past the 5th window end. Tested at window ends only, a deadline of 86 would
    /// give up at the 6th end, 50 time units late; it gives up at the 5th. It never gives up
    /// before the first window end of the minimum settle.
    #[test]
    fn a_drifting_run_gives_up_at_the_window_end_nearest_max_settle() {
        let c = SteadyCriterion {
            window: 50.0,
            windows: 2,
            tolerance: 0.01,
            max_settle: 250.0,
        };
        let dt = 2.9;
        let mut d = SteadyDetector::new(&c, dt, 0, 0, 1).unwrap();
        assert_eq!((d.window_steps, libm::round(250.0 / dt) as u64), (17, 86));
        let ends: Vec<(u64, Detection)> = (1..=10)
            .map(|k| (k * 17, d.sample(k * 17, 1.0, k as f64, true)))
            .collect();
        let gave_up = ends.iter().find(|(_, v)| *v != Detection::Settling);
        assert_eq!(gave_up, Some(&(85, Detection::GaveUp)));
        // A minimum settle past the nearest end: the deadline is the first end after it.
        let late = SteadyDetector::new(&c, dt, 0, 86, 1).unwrap();
        assert_eq!(late.deadline_step, 102);
    }

    #[test]
    fn the_window_a_run_stopped_on_is_known_as_steady_at_its_end_and_not_after() {
        let c = SteadyCriterion {
            window: 1.0,
            windows: 2,
            tolerance: 0.05,
            max_settle: 10.0,
        };
        let mut d = SteadyDetector::new(&c, 1.0, 0, 0, 1).unwrap();
        assert!(!d.steady_at_window_end(0), "nothing sampled yet");
        assert_eq!(d.sample(1, 1.0, 1.0, true), Detection::Settling);
        assert!(!d.steady_at_window_end(1), "one window is not enough");
        assert_eq!(d.sample(2, 1.0, 1.0, true), Detection::Steady);
        assert!(d.steady_at_window_end(2));
        // Windows of two steps, sampled every step: mid-window is not a window end.
        let mut d = SteadyDetector::new(&c, 0.5, 0, 0, 1).unwrap();
        for step in 1..=4 {
            d.sample(step, 1.0, 1.0, step % 2 == 0);
        }
        assert!(d.steady_at_window_end(4));
        d.sample(5, 1.0, 1.0, false);
        assert!(!d.steady_at_window_end(5), "a window half filled");
    }

    /// A layer still rising towards its steady speed passes the window criterion where its
    /// window means flatten; with the reference of the run from above it is steady only once
    /// it has come within the tolerance of it, and one that never does gives up.
    #[test]
    fn with_a_reference_a_flow_is_steady_only_once_it_agrees_and_gives_up_if_it_never_does() {
        let c = SteadyCriterion {
            window: 1.0,
            windows: 3,
            tolerance: 0.03,
            max_settle: 30.0,
        };
        // Rising towards 1 from 0.82 by 10 % of the remaining gap a window.
        let speed = |s: u64| 1.0 - 0.2 * libm::pow(0.9, s as f64);
        let first = |reference: Option<&Reference>| {
            let mut d = SteadyDetector::new(&c, 1.0, 0, 0, 1).unwrap();
            (1..=30).find_map(
                |s| match d.sample_against(s, 1.0, speed(s), true, reference).0 {
                    Detection::Settling => None,
                    v => Some((s, v)),
                },
            )
        };
        let (alone, verdict) = first(None).unwrap();
        assert_eq!(verdict, Detection::Steady);
        assert!(
            speed(alone) < 0.9,
            "the criterion alone passes it short: {alone}"
        );
        let above = Reference {
            speed: 1.0,
            error: 0.001,
        };
        let (at, verdict) = first(Some(&above)).unwrap();
        assert_eq!(verdict, Detection::Steady);
        // Steady at the first window end where the last three means are within 3 % of 1.
        let mean = |s: u64| (speed(s - 2) + speed(s - 1) + speed(s)) / 3.0;
        assert!(mean(at) >= 0.97 && mean(at - 1) < 0.97, "at {at}");
        assert!(at > alone, "{at} after {alone}");
        // A reference the flow never reaches: settling to the deadline, then giving up.
        let far = Reference {
            speed: 1.2,
            error: 0.001,
        };
        assert_eq!(first(Some(&far)), Some((30, Detection::GaveUp)));
    }

    #[test]
    fn a_layer_slowing_down_at_constant_energy_is_not_steady() {
        let c = SteadyCriterion {
            window: 1.0,
            windows: 3,
            tolerance: 0.03,
            max_settle: 10.0,
        };
        let mut d = SteadyDetector::new(&c, 1.0, 0, 0, 1).unwrap();
        // Flat energy, mean speed falling 10 % a window: settling until the deadline.
        let verdicts: Vec<Detection> = (1..=10)
            .map(|s| d.sample(s, 1.0, libm::pow(0.9, s as f64), true))
            .collect();
        assert!(verdicts[..9].iter().all(|v| *v == Detection::Settling));
        assert_eq!(verdicts[9], Detection::GaveUp);
    }
}
