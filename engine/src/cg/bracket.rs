//! A steady state certified from both sides. A flow that approaches its steady speed slowly
//! looks flat over a few windows long before it arrives: a layer started from rest at 19.5°
//! (fast numerics) passed the window criterion of `steady` at t = 1400 with a mean speed of
//! 29.7 and went on rising for another ~1600 time units, to ~32. Its approach takes 600–1000
//! time units, longer than any window one run can test. A run of the same case started faster
//! than steady (`start_speed`) approaches from above, so the steady speed lies between the
//! two: once they agree within the tolerance, each is within it of the steady speed.
//!
//! `Reference` is the other side's mean speed and its standard error (from block means). A run
//! agrees with it when the mean of its last window means is within max(tolerance · reference,
//! 2σ) of it, σ combining both errors. A flow whose window means wander by more than the
//! tolerance (13.5°: ±15–20 % over 50 time units) is thus certified only to its own noise,
//! and the agreement says how far (`allowance`).

use crate::error::EngineError;
use crate::stats::mean_and_standard_error;
use serde::{Deserialize, Serialize};

/// The mean speed of the same case approached from the other side, with its standard error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// Mean speed, in sqrt(g d) (> 0).
    pub speed: f64,
    /// Its standard error, in sqrt(g d) (≥ 0).
    pub error: f64,
}

/// What a run from above gives: the reference, and how much it still moved (`Reference::from_above`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FromAbove {
    /// The run's reference over its last span.
    pub reference: Reference,
    /// Relative change of the mean speed over the last span from the span before (negative
    /// while it comes down from above).
    pub drift: f64,
}

impl FromAbove {
    /// Twice the reference's standard error, relative to it: the noise a drift or a gap is
    /// judged against.
    pub fn noise(&self) -> f64 {
        2.0 * self.reference.error / self.reference.speed
    }

    /// Whether the run from above rose over its last span by more than `noise`: it was not
    /// coming down, so it may not bound the steady speed from above.
    pub fn rose(&self) -> bool {
        self.drift > self.noise()
    }
}

/// Checkpoint attachment of a run's reference (a resumed run keeps comparing with it).
pub const ATTACHMENT: &str = "steady-reference";

/// How a run's last window means compare with the reference (relative to the reference).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Agreement {
    /// Mean of the last window means, and its standard error.
    pub mean: f64,
    /// Standard error of `mean`.
    pub error: f64,
    /// (mean − reference) / reference.
    pub gap: f64,
    /// The largest |gap| accepted: max(tolerance, 2σ / reference).
    pub allowance: f64,
}

impl Agreement {
    /// Whether the gap is within the allowance.
    pub fn holds(&self) -> bool {
        self.gap.abs() <= self.allowance
    }
}

impl Reference {
    /// Checks the speed is finite and > 0 and the error finite and ≥ 0.
    pub fn validate(&self) -> Result<(), EngineError> {
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(EngineError::input(
                "steady_reference",
                self.speed,
                "a mean speed > 0",
            ));
        }
        if !(self.error.is_finite() && self.error >= 0.0) {
            return Err(EngineError::input(
                "steady_reference_error",
                self.error,
                "a standard error >= 0",
            ));
        }
        Ok(())
    }

    /// The reference from a run's samples of its mean speed (oldest first): their mean, and
    /// the standard error of the means of `blocks` equal consecutive blocks (a remainder at
    /// the front is left out of both).
    pub fn from_samples(samples: &[f64], blocks: usize) -> Result<Reference, EngineError> {
        if blocks < 2 || samples.len() < blocks {
            return Err(EngineError::input(
                "reference samples",
                samples.len(),
                &format!("at least {} (2 or more blocks of one)", blocks.max(2)),
            ));
        }
        let per = samples.len() / blocks;
        let used = &samples[samples.len() - per * blocks..];
        let block_means: Vec<f64> = used
            .chunks(per)
            .map(|b| b.iter().sum::<f64>() / per as f64)
            .collect();
        let (mean, error) = mean_and_standard_error(&block_means);
        let r = Reference { speed: mean, error };
        r.validate()?;
        Ok(r)
    }

    /// The reference of a run from above from its mean-speed samples (oldest first): over the
    /// last `span` samples, in `blocks` blocks, and the run's drift, the relative change of
    /// that mean from the `span` samples before (negative while it comes down from above).
    pub fn from_above(
        samples: &[f64],
        span: usize,
        blocks: usize,
    ) -> Result<FromAbove, EngineError> {
        let n = samples.len();
        if n < 2 * span {
            return Err(EngineError::input(
                "reference samples",
                n,
                &format!("at least two spans ({})", 2 * span),
            ));
        }
        let last = Reference::from_samples(&samples[n.saturating_sub(span)..], blocks)?;
        let before = Reference::from_samples(
            &samples[n.saturating_sub(2 * span)..n.saturating_sub(span)],
            blocks,
        )?;
        Ok(FromAbove {
            reference: last,
            drift: (last.speed - before.speed) / last.speed,
        })
    }

    /// The agreement of the last `windows` of `window_means` with this reference; None while
    /// there are fewer than two.
    pub fn agreement(
        &self,
        window_means: &[f64],
        windows: usize,
        tolerance: f64,
    ) -> Option<Agreement> {
        let k = windows.min(window_means.len());
        if k < 2 {
            return None;
        }
        let (mean, error) = mean_and_standard_error(&window_means[window_means.len() - k..]);
        let sigma = libm::sqrt(error * error + self.error * self.error);
        Some(Agreement {
            mean,
            error,
            gap: (mean - self.speed) / self.speed,
            allowance: tolerance.max(2.0 * sigma / self.speed),
        })
    }

    /// Bytes of the reference (bincode), for the checkpoint attachment `ATTACHMENT`.
    pub fn encode(&self) -> Vec<u8> {
        bincode::serde::encode_to_vec(self, bincode::config::standard()).expect("encodes")
    }

    /// Reads the bytes `encode` writes.
    /// A reference out of range (`validate`) is refused, whatever its checksum says.
    pub fn decode(bytes: &[u8]) -> Result<Reference, EngineError> {
        let r: Reference = crate::checkpoint::decode_bounded(bytes)
            .map(|(r, _)| r)
            .map_err(|e| {
                EngineError::File(format!("checkpoint steady reference is corrupt: {e}"))
            })?;
        r.validate()?;
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_still_short_of_the_reference_by_more_than_the_tolerance_does_not_agree() {
        // The shipped 19.5° layer: window means 29.6–29.8 against ~32.4 from above.
        let r = Reference {
            speed: 32.4,
            error: 0.05,
        };
        let a = r.agreement(&[29.6, 29.7, 29.8], 3, 0.03).unwrap();
        assert!((a.gap - (29.7 - 32.4) / 32.4).abs() < 1e-12);
        assert_eq!(a.allowance, 0.03, "precise means: the tolerance binds");
        assert!(!a.holds());
        // The same run 1600 time units on, within 3 % of the reference.
        assert!(r.agreement(&[31.5, 31.6, 31.7], 3, 0.03).unwrap().holds());
    }

    #[test]
    fn a_noisy_flow_is_certified_only_to_its_own_noise() {
        // Window means wandering by ±15 %: 8 % below the reference is inside 2σ, and the
        // allowance (not the tolerance) says so.
        let r = Reference {
            speed: 2.0,
            error: 0.1,
        };
        let a = r.agreement(&[1.6, 1.85, 2.07], 3, 0.03).unwrap();
        assert!(a.holds());
        assert!(a.allowance > 0.1, "allowance {}", a.allowance);
        // A gap far outside that noise still fails.
        assert!(!r.agreement(&[1.0, 1.1, 1.2], 3, 0.03).unwrap().holds());
        assert_eq!(r.agreement(&[1.0], 3, 0.03), None, "one window is no mean");
    }

    #[test]
    fn the_reference_is_the_mean_of_its_blocks_with_their_standard_error() {
        // Two leading samples fall outside 3 blocks of 2; block means 1, 2, 3.
        let s = [100.0, 100.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0];
        let r = Reference::from_samples(&s, 3).unwrap();
        assert_eq!(r.speed, 2.0);
        assert!((r.error - libm::sqrt(1.0 / 3.0)).abs() < 1e-15);
        assert!(Reference::from_samples(&s[..2], 3).is_err());
        assert!(Reference::from_samples(&[0.0, 0.0], 2).is_err(), "no flow");
    }

    /// A run coming down from above: the reference is the last span's mean, and the drift
    /// says by how much that span sits below the one before.
    #[test]
    fn a_run_from_above_gives_the_last_span_and_its_drift_from_the_span_before() {
        // Spans of 4 samples: 1.1 then 1.0 (blocks of 2).
        let s = [9.0, 1.1, 1.1, 1.1, 1.1, 1.0, 1.0, 1.0, 1.0];
        let a = Reference::from_above(&s, 4, 2).unwrap();
        assert_eq!(a.reference.speed, 1.0);
        assert_eq!(a.reference.error, 0.0);
        assert!((a.drift - (1.0 - 1.1) / 1.0).abs() < 1e-15, "{}", a.drift);
        assert!(
            Reference::from_above(&s[..5], 4, 2).is_err(),
            "no span before"
        );
    }

    #[test]
    fn a_reference_survives_a_checkpoint_round_trip() {
        let r = Reference {
            speed: 32.438_172_1,
            error: 0.021,
        };
        assert_eq!(Reference::decode(&r.encode()).unwrap(), r);
        assert!(Reference::decode(&[0xff]).is_err());
    }
}
