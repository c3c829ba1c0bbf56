//! The simulation domain: periodic in x with length `length`, escape bounds in y, rigid walls
//! (infinite lines, segments with proper end contacts, and fixed circular obstacles such as the
//! intruder), and an optional exit through which grains leave and are reinserted (silo).

use crate::error::EngineError;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// A rigid boundary of infinite mass. Its surface is where grains touch it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Wall {
    /// An infinite straight line through `point`; grains live on the side `normal` points to.
    Line {
        /// A point on the line, in d.
        point: DVec2,
        /// Unit normal, towards the grains' side.
        normal: DVec2,
    },
    /// A finite segment, contacted from either side and at its two ends.
    Segment {
        /// One end, in d.
        a: DVec2,
        /// The other end, in d.
        b: DVec2,
    },
    /// A fixed disk contacted from outside (the intruder).
    Circle {
        /// Centre, in d.
        center: DVec2,
        /// Radius, in d.
        radius: f64,
    },
}

impl Wall {
    /// For a grain centred at `p`: the unit normal from the wall surface towards `p` and the
    /// distance from the surface to `p` (negative inside a circle or behind a line).
    #[inline(always)]
    pub fn normal_and_distance(&self, p: DVec2) -> (DVec2, f64) {
        match *self {
            Wall::Line { point, normal } => (normal, (p - point).dot(normal)),
            Wall::Segment { a, b } => {
                let ab = b - a;
                let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
                let q = a + ab * t;
                let d = p - q;
                let dist = d.length();
                (d / dist, dist)
            }
            Wall::Circle { center, radius } => {
                let d = p - center;
                let dist = d.length();
                (d / dist, dist - radius)
            }
        }
    }

    /// Whether periodic images of this wall must be considered (a line is its own image).
    pub fn needs_images(&self) -> bool {
        !matches!(self, Wall::Line { .. })
    }

    /// Horizontal extent of the wall (for the periodic-image sanity check).
    fn x_extent(&self) -> f64 {
        match *self {
            Wall::Line { .. } => 0.0,
            Wall::Segment { a, b } => (a.x - b.x).abs(),
            Wall::Circle { radius, .. } => 2.0 * radius,
        }
    }
}

/// Where grains leave the domain and where they are put back (the silo's orifice).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Exit {
    /// A grain whose centre falls below this height has left and is reinserted.
    pub below_y: f64,
    /// Lowest height at which a reinserted grain's centre may be placed.
    pub insert_y: f64,
}

/// Where the grains live: periodic in x, escape bounds in y, walls and an optional exit.
/// Lengths in d.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// Period in x; positions are wrapped into [0, length) at every neighbour-list rebuild.
    pub length: f64,
    /// A grain below `y_low` or above `y_high` has escaped: the run stops with a fault.
    pub y_low: f64,
    /// Upper escape bound (see `y_low`).
    pub y_high: f64,
    /// The rigid walls, in the order their contacts are summed.
    pub walls: Vec<Wall>,
    /// Where grains leave and are put back (the silo), if anywhere.
    pub exit: Option<Exit>,
}

impl Domain {
    /// Wraps an x coordinate into [0, length).
    #[inline]
    pub fn wrap_x(&self, x: f64) -> f64 {
        let w = x - libm::floor(x / self.length) * self.length;
        if w >= self.length {
            0.0
        } else {
            w
        }
    }

    /// Checks the domain can be simulated with interaction range `cutoff` (2 r_max + skin).
    pub fn validate(&self, cutoff: f64) -> Result<(), EngineError> {
        if !(self.length.is_finite() && self.length >= 3.0 * cutoff) {
            return Err(EngineError::input(
                "length",
                self.length,
                &format!(
                    ">= {:.3} (three interaction ranges 2 r_max + skin)",
                    3.0 * cutoff
                ),
            ));
        }
        if self.y_low.partial_cmp(&self.y_high) != Some(std::cmp::Ordering::Less) {
            return Err(EngineError::Scene(format!(
                "escape bounds y_low = {} must lie below y_high = {}",
                self.y_low, self.y_high
            )));
        }
        for (k, w) in self.walls.iter().enumerate() {
            if w.x_extent() > self.length - 2.0 * cutoff {
                return Err(EngineError::Scene(format!(
                    "wall {k} spans {:.3} d in x; at most length - 2 cutoff = {:.3} d is allowed \
                     (use a Line for a wall across the whole period)",
                    w.x_extent(),
                    self.length - 2.0 * cutoff
                )));
            }
            if let Wall::Line { normal, .. } = w {
                if (normal.length() - 1.0).abs() > 1e-12 {
                    return Err(EngineError::Scene(format!(
                        "wall {k}: line normal must be a unit vector"
                    )));
                }
            }
        }
        Ok(())
    }
}
