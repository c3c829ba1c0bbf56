//! `incline` and `intruder`: a layer on a bumpy base of fixed disks, gravity tilted by theta.
//!
//! Base rule (drawn from stream 1 of the seed, so it does not depend on the grains): m =
//! round(length / 1.25) fixed disks of diameter d; centre spacings drawn uniform in [1.05, 1.45] d
//! and rescaled to sum to the period, redrawn until every rescaled spacing lies in [1.0, 1.5] d;
//! heights uniform in [0, 0.3] d. So base disks never overlap, and every gap between neighbours
//! (< sqrt(1.5² + 0.3²) − 1 = 0.53 d) is narrower than the smallest grain (0.9 d): nothing slips
//! through, and the random heights and spacings leave no regular pockets.
//!
//! Preparation: a loose lattice above the base (skipping the intruder), released under the
//! tilted gravity at t = 0; the layer collapses and starts to flow (no separate settling phase).

use crate::domain::{Domain, Wall};
use crate::error::EngineError;
use crate::particles::Disk;
use crate::rng::Rng;
use crate::scene::{packing, SceneSpec};
use glam::DVec2;
use serde::{Deserialize, Serialize};

const BASE_RADIUS: f64 = 0.5;
const BASE_MEAN_SPACING: f64 = 1.25;
const BASE_HEIGHT_JITTER: f64 = 0.3;
/// The highest point of any base disk.
pub const BASE_TOP: f64 = BASE_HEIGHT_JITTER + BASE_RADIUS;
/// Height above which the loose lattice of mobile grains starts.
const LAYER_START: f64 = BASE_HEIGHT_JITTER + 2.0 * BASE_RADIUS + 0.2;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InclineGeometry {
    /// Inclination in degrees.
    pub theta: f64,
    /// Period (base length) in x, in d.
    pub length: f64,
}

impl Default for InclineGeometry {
    fn default() -> Self {
        InclineGeometry {
            theta: 19.0,
            length: 25.0,
        }
    }
}

/// The intruder: a fixed disk (a rigid circular wall) above the base.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntruderGeometry {
    pub radius: f64,
    /// Height of the centre above y = 0 (the base disks' centres lie in [0, 0.3] d).
    pub height: f64,
    /// x of the centre.
    pub x: f64,
}

impl Default for IntruderGeometry {
    fn default() -> Self {
        // Resting on the base: of the heights scanned (5.8–15 d at 19.5°), the one with the
        // least stagnant area; none makes the flow just above it extensional
        // (docs/intruder-placement.md).
        IntruderGeometry {
            radius: 5.0,
            height: 5.0 + BASE_TOP,
            x: 12.5,
        }
    }
}

impl InclineGeometry {
    pub fn validate(&self, spec: &SceneSpec) -> Result<(), EngineError> {
        if !(self.theta.is_finite() && (0.0..90.0).contains(&self.theta)) {
            return Err(EngineError::input(
                "theta",
                self.theta,
                "0 <= theta < 90 degrees (the paper flows steadily for 13.5..19.5)",
            ));
        }
        let min = 3.0 * (2.0 * spec.max_radius() + spec.numerics.skin);
        if !(self.length.is_finite() && self.length >= min.max(5.0) && self.length <= 1.0e6) {
            return Err(EngineError::input(
                "length",
                self.length,
                &format!("{:.2} <= length <= 1e6 d", min.max(5.0)),
            ));
        }
        Ok(())
    }
}

impl IntruderGeometry {
    /// The lowest centre height: the intruder rests on the highest possible base disk (no
    /// grain passes below it). Heights up to `radius + 0.8 + 1.1` leave a gap narrower than the
    /// largest grain; the placement scan (docs/intruder-placement.md) covers the whole range.
    pub fn lowest_height(&self) -> f64 {
        self.radius + BASE_TOP
    }

    pub fn validate(&self, spec: &SceneSpec, incline: &InclineGeometry) -> Result<(), EngineError> {
        if !(self.radius.is_finite()
            && self.radius >= 0.5
            && 2.0 * self.radius <= incline.length - 4.0)
        {
            return Err(EngineError::input(
                "intruder_radius",
                self.radius,
                &format!(
                    "0.5 <= radius <= (length - 4) / 2 = {} d",
                    (incline.length - 4.0) / 2.0
                ),
            ));
        }
        let lowest = self.lowest_height();
        // The intruder must lie inside the settled layer (a loose lattice of the same grains
        // stands taller than the flowing layer, so this bound is generous, never too tight).
        let highest =
            packing::lattice_top(spec, incline.length, LAYER_START, spec.n as usize) - self.radius;
        if !(self.height.is_finite() && self.height >= lowest && self.height <= highest) {
            return Err(EngineError::input(
                "intruder_height",
                self.height,
                &format!(
                    "radius + 0.8 = {lowest} <= height <= {highest:.1} d (on the base's highest \
                     disk up to inside the layer of n grains)"
                ),
            ));
        }
        if !(self.x.is_finite() && (0.0..incline.length).contains(&self.x)) {
            return Err(EngineError::input(
                "intruder_x",
                self.x,
                &format!("0 <= x < length = {}", incline.length),
            ));
        }
        Ok(())
    }
}

fn layer_top(spec: &SceneSpec, g: &InclineGeometry, intruder: Option<&IntruderGeometry>) -> f64 {
    // Room for the lattice plus the rows skipped around an intruder.
    let extra = intruder.map_or(0.0, |i| 2.0 * i.radius + 2.0);
    packing::lattice_top(spec, g.length, LAYER_START, spec.n as usize) + extra
}

pub fn domain(
    spec: &SceneSpec,
    g: &InclineGeometry,
    intruder: Option<&IntruderGeometry>,
) -> Domain {
    let walls = intruder
        .iter()
        .map(|i| Wall::Circle {
            center: DVec2::new(i.x, i.height),
            radius: i.radius,
        })
        .collect();
    Domain {
        length: g.length,
        y_low: -2.0,
        y_high: 2.0 * layer_top(spec, g, intruder) + 50.0,
        walls,
        exit: None,
    }
}

pub fn base_disks(g: &InclineGeometry, rng: &mut Rng) -> Vec<Disk> {
    let length = g.length;
    let m = libm::round(length / BASE_MEAN_SPACING).max(3.0) as usize;
    let spacings = loop {
        let raw: Vec<f64> = (0..m).map(|_| rng.range(1.05, 1.45)).collect();
        let scale = length / raw.iter().sum::<f64>();
        let s: Vec<f64> = raw.iter().map(|x| x * scale).collect();
        if s.iter().all(|&x| (1.0..=1.5).contains(&x)) {
            break s;
        }
    };
    let mut x = 0.0;
    spacings
        .iter()
        .map(|s| {
            let d = Disk::at_rest(
                DVec2::new(x, rng.range(0.0, BASE_HEIGHT_JITTER)),
                BASE_RADIUS,
            );
            x += s;
            d
        })
        .collect()
}

pub fn prepare(
    spec: &SceneSpec,
    g: &InclineGeometry,
    intruder: Option<&IntruderGeometry>,
    rng: &mut Rng,
) -> Result<(Vec<Disk>, Vec<Disk>), EngineError> {
    let base = base_disks(g, &mut Rng::new(spec.seed, 1));
    let obstacle = intruder.cloned();
    let clear_of_intruder = move |p: DVec2, r: f64| {
        obstacle
            .as_ref()
            .is_none_or(|i| (p - DVec2::new(i.x, i.height)).length() > i.radius + r + 0.1)
    };
    let mobile = packing::loose_lattice(
        spec,
        rng,
        g.length,
        LAYER_START,
        layer_top(spec, g, intruder) + 1.0,
        clear_of_intruder,
    )?;
    Ok((mobile, base))
}
