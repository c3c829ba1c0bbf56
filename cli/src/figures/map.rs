//! Maps of a field on the coarse-graining grid (ψ, ε, α), with optional streamlines, the
//! intruder drawn in grey, masked cells left white, and a colour bar: Figs. 2, S1, S2.

use super::{e, Figure};
use grains::cg::CgGrid;
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct FieldMap {
    pub title: String,
    pub caption: String,
    pub grid: CgGrid,
    /// One value per cell (cell-major, row iy then column ix); NaN = not shown.
    pub values: Vec<f64>,
    pub range: (f64, f64),
    pub colormap: fn(f64) -> RGBColor,
    pub colorbar_label: String,
    pub streamlines: Vec<Vec<(f64, f64)>>,
    /// Solid bodies to draw (x, y, radius).
    pub circles: Vec<(f64, f64, f64)>,
    /// Rows shown: y in [y_lo, y_hi].
    pub y_window: (f64, f64),
}

impl Figure for FieldMap {
    fn size(&self) -> (u32, u32) {
        let (w, h) = (self.grid.period, self.y_window.1 - self.y_window.0);
        let scale = (820.0 / w).min(820.0 / h);
        ((w * scale) as u32 + 220, (h * scale) as u32 + 110)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e)?;
        let (w, _) = root.dim_in_pixel();
        let (left, bar) = root.split_horizontally(w - 130);
        let g = &self.grid;
        let title = format!("{} — {}", self.title, self.caption);
        let size = super::fit_font(&title, left.dim_in_pixel().0, 15);
        let mut chart = ChartBuilder::on(&left)
            .caption(title, ("sans-serif", size))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..g.period, self.y_window.0..self.y_window.1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x / d")
            .y_desc("y / d")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(e)?;
        let (lo, hi) = self.range;
        let nx = g.nx as usize;
        let (dx, dy) = (g.dx(), g.dy);
        chart
            .draw_series((0..g.cells()).filter_map(|c| {
                let v = self.values[c];
                let (x, y) = g.center((c % nx) as u32, (c / nx) as u32);
                let visible = y - 0.5 * dy >= self.y_window.0 - 1e-9
                    && y + 0.5 * dy <= self.y_window.1 + 1e-9;
                (v.is_finite() && visible).then(|| {
                    let t = (v - lo) / (hi - lo);
                    Rectangle::new(
                        [(x - 0.5 * dx, y - 0.5 * dy), (x + 0.5 * dx, y + 0.5 * dy)],
                        (self.colormap)(t).filled(),
                    )
                })
            }))
            .map_err(e)?;
        for line in &self.streamlines {
            // Split where the line wraps across the periodic boundary.
            let mut piece: Vec<(f64, f64)> = Vec::new();
            for &(x, y) in line {
                let xw = x.rem_euclid(g.period);
                if let Some(&(px, _)) = piece.last() {
                    if (xw - px).abs() > 0.5 * g.period {
                        chart
                            .draw_series(LineSeries::new(
                                std::mem::take(&mut piece),
                                BLACK.stroke_width(1),
                            ))
                            .map_err(e)?;
                    }
                }
                piece.push((xw, y));
            }
            chart
                .draw_series(LineSeries::new(piece, BLACK.stroke_width(1)))
                .map_err(e)?;
        }
        for &(x, y, r) in &self.circles {
            let pts: Vec<(f64, f64)> = (0..=64)
                .map(|k| {
                    let a = k as f64 * std::f64::consts::TAU / 64.0;
                    (x + r * a.cos(), y + r * a.sin())
                })
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    pts,
                    RGBColor(110, 110, 110).filled(),
                )))
                .map_err(e)?;
        }
        super::colour_bar(&bar, lo, hi, &self.colorbar_label, &self.colormap)?;
        Ok(())
    }
}
