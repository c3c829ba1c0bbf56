//! `silo`: a planar silo of width W (periodic in x, as in the paper), a flat smooth base at
//! y = 0 with a centred orifice of width D_o, and reinsertion of discharged grains at the top.
//!
//! The base is one segment running from the orifice's right edge across the periodic boundary to
//! its left edge (x from (W + D_o)/2 to W + (W − D_o)/2), so its two ends are the orifice edges and
//! there is no seam. A grain whose centre falls 3 d below the base is reinserted at rest at height
//! `fill_height + 1`, at a free x drawn from the world's rng (see `exit`).
//! Preparation: a loose lattice over the base, released at t = 0 with the orifice open.

use crate::domain::{Domain, Exit, Wall};
use crate::error::EngineError;
use crate::particles::Disk;
use crate::rng::Rng;
use crate::scene::{packing, SceneSpec};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Depth below the base at which a grain counts as discharged.
const EXIT_DEPTH: f64 = 3.0;

/// The silo's parameters (`[silo]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiloGeometry {
    /// Width W (the period in x), in d.
    pub width: f64,
    /// Fill height H in d: reinserted grains are dropped just above it.
    pub fill_height: f64,
    /// Orifice width D_o in d.
    pub orifice: f64,
}

impl Default for SiloGeometry {
    fn default() -> Self {
        SiloGeometry {
            width: 60.0,
            fill_height: 46.0,
            orifice: 20.0,
        }
    }
}

impl SiloGeometry {
    /// Checks the ranges (20 ≤ width ≤ 1e5 d, 6 d < orifice < width − 2 cutoffs,
    /// 5 ≤ fill_height ≤ 1e5 d).
    pub fn validate(&self, spec: &SceneSpec) -> Result<(), EngineError> {
        let cutoff = 2.0 * spec.max_radius() + spec.numerics.skin;
        if !(self.width.is_finite() && self.width >= 20.0 && self.width <= 1.0e5) {
            return Err(EngineError::input(
                "width",
                self.width,
                "20 <= width <= 1e5 d",
            ));
        }
        if !(self.orifice.is_finite()
            && self.orifice > 6.0
            && self.orifice < self.width - 2.0 * cutoff)
        {
            return Err(EngineError::input(
                "orifice",
                self.orifice,
                &format!(
                    "6 < D_o < width - {:.1} = {:.1} d (D_o <= 6 d jams by arching; the base needs \
                     some length on each side)",
                    2.0 * cutoff,
                    self.width - 2.0 * cutoff
                ),
            ));
        }
        if !(self.fill_height.is_finite() && self.fill_height >= 5.0 && self.fill_height <= 1.0e5) {
            return Err(EngineError::input(
                "fill_height",
                self.fill_height,
                "5 <= fill_height <= 1e5 d",
            ));
        }
        Ok(())
    }

    fn lattice_top(&self, spec: &SceneSpec) -> f64 {
        packing::lattice_top(spec, self.width, 1.0, spec.n as usize)
    }

    /// The silo's domain: the base segment with the orifice, the exit 3 d below the base, and
    /// reinsertion at `fill_height + 1`.
    pub fn domain(&self, spec: &SceneSpec) -> Domain {
        let (w, o) = (self.width, self.orifice);
        Domain {
            length: w,
            y_low: -EXIT_DEPTH - 10.0,
            y_high: 2.0 * self.lattice_top(spec).max(self.fill_height) + 50.0,
            walls: vec![Wall::Segment {
                a: DVec2::new(0.5 * (w + o), 0.0),
                b: DVec2::new(w + 0.5 * (w - o), 0.0),
            }],
            exit: Some(Exit {
                below_y: -EXIT_DEPTH,
                insert_y: self.fill_height + 1.0,
            }),
        }
    }

    /// The initial disks (mobile, fixed): a loose lattice over the base, drawn from `rng`; no
    /// fixed disks.
    pub fn prepare(
        &self,
        spec: &SceneSpec,
        rng: &mut Rng,
    ) -> Result<(Vec<Disk>, Vec<Disk>), EngineError> {
        let top = self.lattice_top(spec) + 1.0;
        let mobile = packing::loose_lattice(spec, rng, self.width, 0.5, top, |_, _| true)?;
        Ok((mobile, Vec::new()))
    }
}
