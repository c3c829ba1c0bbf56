//! The coarse-graining grid: cells of size w (Heaviside box kernel of width w on a grid of the
//! same spacing), periodic in x over the scene's period; a single column for the incline (1D
//! bins in y), 2D cells otherwise.

use crate::error::EngineError;
use crate::scene::SceneSpec;
use serde::{Deserialize, Serialize};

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
    /// Cell height (= kernel width w); the cell width is period / nx.
    pub dy: f64,
}

impl CgGrid {
    /// The default grid of a scene for kernel width `w` (in d, 0.5 to 5).
    pub fn for_scene(spec: &SceneSpec, w: f64) -> Result<CgGrid, EngineError> {
        if !(w.is_finite() && (0.5..=5.0).contains(&w)) {
            return Err(EngineError::input("cg_width", w, "0.5 <= w <= 5 d"));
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

    /// Number of cells, nx · ny.
    pub fn cells(&self) -> usize {
        (self.nx * self.ny) as usize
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
