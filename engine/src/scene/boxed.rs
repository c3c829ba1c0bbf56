//! `box`: a pile settling on a flat smooth floor (an infinite line at y = 0), periodic in x.

use crate::domain::{Domain, Wall};
use crate::error::EngineError;
use crate::particles::Disk;
use crate::rng::Rng;
use crate::scene::{packing, SceneSpec};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// The box's parameters (`[box]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxGeometry {
    /// Period in x, in d.
    pub length: f64,
}

impl Default for BoxGeometry {
    fn default() -> Self {
        BoxGeometry { length: 30.0 }
    }
}

impl BoxGeometry {
    /// Checks the period: at least three interaction ranges, at most 1e6 d.
    pub fn validate(&self, spec: &SceneSpec) -> Result<(), EngineError> {
        let min = 3.0 * (2.0 * spec.max_radius() + spec.numerics.skin);
        if !(self.length.is_finite() && self.length >= min && self.length <= 1.0e6) {
            return Err(EngineError::input(
                "length",
                self.length,
                &format!("{min:.2} <= length <= 1e6 d"),
            ));
        }
        Ok(())
    }

    fn top(&self, spec: &SceneSpec) -> f64 {
        packing::lattice_top(spec, self.length, 0.0, spec.n as usize)
    }

    /// The box's domain: a smooth floor line at y = 0, periodic in x.
    pub fn domain(&self, spec: &SceneSpec) -> Domain {
        Domain {
            length: self.length,
            y_low: -1.0,
            y_high: 2.0 * self.top(spec) + 50.0,
            walls: vec![Wall::Line {
                point: DVec2::ZERO,
                normal: DVec2::Y,
            }],
            exit: None,
        }
    }

    /// The initial disks (mobile, fixed): a loose lattice above the floor, drawn from `rng`; no
    /// fixed disks.
    pub fn prepare(
        &self,
        spec: &SceneSpec,
        rng: &mut Rng,
    ) -> Result<(Vec<Disk>, Vec<Disk>), EngineError> {
        let mobile =
            packing::loose_lattice(spec, rng, self.length, 0.0, f64::INFINITY, |_, _| true)?;
        Ok((mobile, Vec::new()))
    }
}
