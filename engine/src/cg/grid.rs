//! The coarse-graining grid: nodes at the centres of cells of side s (the spacing; by default
//! the kernel width w, where the box kernel's windows are the cells), periodic in x over the
//! scene's period; a single column for the layers (1D bins in y), 2D cells otherwise.

use crate::error::EngineError;
use crate::scene::SceneSpec;
use serde::{Deserialize, Serialize};

/// The smallest cell side a stored grid may have, in d (`for_scene` makes cells of about the
/// kernel width, 0.5 to 5 d): a grain then touches a few cells per snapshot, never millions.
pub const MIN_CELL: f64 = 0.25;
/// The largest cell side a stored grid may have, in d.
pub const MAX_CELL: f64 = 1.0e4;
/// The longest period (and the farthest grid bottom) a stored grid may have, in d.
pub const MAX_PERIOD: f64 = 1.0e7;
/// The most cells a stored grid may have (a block is 21 sums per cell: 176 MB at this bound).
pub const MAX_CELLS: usize = 1 << 20;

/// The coarse-graining grid: `nx × ny` cells from height `y0` up, periodic in x. Lengths in d.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CgGrid {
    /// Period in x (the scene's), in d.
    pub period: f64,
    /// Number of columns (1 for the incline's 1D bins).
    pub nx: u32,
    /// Bottom of the lowest row, in d.
    pub y0: f64,
    /// Number of rows.
    pub ny: u32,
    /// Cell height, the spacing s (by default the kernel width w); the cell width is period / nx.
    pub dy: f64,
}

impl CgGrid {
    /// The default grid of a scene at spacing `w` (in d, `MIN_CELL` to 5): rows of height w,
    /// columns of the period over the nearest whole number of w (one column for a layer).
    /// (`averaging::kernel_grid` checks the spacing against a kernel.)
    pub fn for_scene(spec: &SceneSpec, w: f64) -> Result<CgGrid, EngineError> {
        if !(w.is_finite() && (MIN_CELL..=5.0).contains(&w)) {
            return Err(EngineError::input(
                "spacing",
                w,
                &format!("{MIN_CELL} <= spacing <= 5 d"),
            ));
        }
        let area = spec.n as f64
            * std::f64::consts::FRAC_PI_4
            * (1.0 + spec.polydispersity * spec.polydispersity / 3.0);
        let geometry = &spec.geometry;
        let (period, one_d) = (geometry.period(), geometry.is_layer());
        let (y0, top) = geometry.cg_span(area);
        let nx = if one_d {
            1
        } else {
            libm::round(period / w).max(1.0) as u32
        };
        let ny = libm::ceil((top - y0) / w).max(1.0) as u32;
        Ok(CgGrid {
            period,
            nx,
            y0,
            ny,
            dy: w,
        })
    }

    /// Cell width, period / nx, in d.
    pub fn dx(&self) -> f64 {
        self.period / self.nx as f64
    }

    /// Number of cells, nx · ny (in usize: no u32 product to wrap).
    pub fn cells(&self) -> usize {
        self.nx as usize * self.ny as usize
    }

    /// Refuses a grid no scene gives (a stored one: an accumulator's header, a checkpoint's
    /// averaging state, whose checksum proves only that the bytes are the ones written): a
    /// period that is not finite and > 0, a cell width or height below `MIN_CELL` d or above
    /// `MAX_CELL` d, a bottom that is not finite, no cells or more than `MAX_CELLS`. Each
    /// refusal names the field and its allowed range (`what` prefixes it: the file).
    pub fn validate(&self, what: &str) -> Result<(), EngineError> {
        let field = |f: &str| format!("{what} grid {f}");
        if !(self.period.is_finite() && self.period > 0.0 && self.period <= MAX_PERIOD) {
            return Err(EngineError::input(
                &field("period"),
                self.period,
                &format!("0 < period <= {MAX_PERIOD:e} d"),
            ));
        }
        if !(self.dy.is_finite() && (MIN_CELL..=MAX_CELL).contains(&self.dy)) {
            return Err(EngineError::input(
                &field("dy"),
                self.dy,
                &format!("{MIN_CELL} <= dy <= {MAX_CELL} d"),
            ));
        }
        if !(self.y0.is_finite() && self.y0.abs() <= MAX_PERIOD) {
            return Err(EngineError::input(
                &field("y0"),
                self.y0,
                &format!("a finite height, |y0| <= {MAX_PERIOD:e} d"),
            ));
        }
        if self.nx == 0 || self.ny == 0 || self.cells() > MAX_CELLS {
            return Err(EngineError::input(
                &field("nx × ny"),
                format!("{} × {}", self.nx, self.ny),
                &format!("nx, ny >= 1 and nx · ny <= {MAX_CELLS} cells"),
            ));
        }
        if !(MIN_CELL..=MAX_CELL).contains(&self.dx()) {
            return Err(EngineError::input(
                &field("cell width period / nx"),
                self.dx(),
                &format!("{MIN_CELL} <= period / nx <= {MAX_CELL} d"),
            ));
        }
        Ok(())
    }

    /// Area of one cell, in d².
    pub fn cell_area(&self) -> f64 {
        self.dx() * self.dy
    }

    /// Centre of cell (ix, iy).
    pub fn center(&self, ix: u32, iy: u32) -> (f64, f64) {
        (
            (ix as f64 + 0.5) * self.dx(),
            self.y0 + (iy as f64 + 0.5) * self.dy,
        )
    }

    /// Cell holding the point (x any real, wrapped into the period), or None outside in y.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(u32, u32)> {
        let iy = libm::floor((y - self.y0) / self.dy);
        if iy < 0.0 || iy >= self.ny as f64 {
            return None;
        }
        let xw = x - libm::floor(x / self.period) * self.period;
        let ix = ((xw / self.dx()) as u32).min(self.nx - 1);
        Some((ix, iy as u32))
    }
}
