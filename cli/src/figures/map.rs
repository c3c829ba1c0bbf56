//! Maps of a field on the coarse-graining grid (ψ, ε, α), with optional streamlines, the
//! intruder drawn in dark grey, cells without data in light grey (never the colour of 0),
//! values beyond the colour range in the end colour with a dot, and a colour bar: Figs. 2, S1,
//! S2.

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
    /// Said under the title after the key (how the streamlines end).
    pub note: String,
}

/// The fill of a cell without data (masked or NaN): no colour of the ramps.
pub const NO_DATA: RGBColor = RGBColor(205, 205, 205);

/// Width of the colour bar strip.
const BAR: u32 = 130;

impl FieldMap {
    /// The map's size without its header.
    fn body(&self) -> (u32, u32) {
        let (w, h) = (self.grid.period, self.y_window.1 - self.y_window.0);
        let scale = (820.0 / w).min(820.0 / h);
        ((w * scale) as u32 + 220, (h * scale) as u32 + 80)
    }

    /// The title at 17 px; under it the profile, the key and the note at 13 px, wrapped.
    fn header(&self) -> Vec<(String, u32)> {
        let mut sub = format!(
            "{}. Light grey: no data; black dot: beyond the colour range.",
            self.caption
        );
        if !self.note.is_empty() {
            sub = format!("{sub} {}", self.note);
        }
        super::layout::header_lines(&self.title, &sub, self.body().0 - BAR - 20, 15)
    }
}

impl Figure for FieldMap {
    fn size(&self) -> (u32, u32) {
        let (w, h) = self.body();
        (w, h + super::layout::header_height(&self.header()))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e)?;
        let (w, _) = root.dim_in_pixel();
        let top = super::draw_header(root, &self.header(), (10, 0), w - BAR - 20)?;
        let (_, body) = root.split_vertically(top);
        let (left, bar) = body.split_horizontally(w - BAR);
        let g = &self.grid;
        let mut chart = ChartBuilder::on(&left)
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
            .x_label_formatter(&|v| super::layout::tick(*v))
            .y_label_formatter(&|v| super::layout::tick(*v))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(e)?;
        let (lo, hi) = self.range;
        let nx = g.nx as usize;
        let (dx, dy) = (g.dx(), g.dy);
        let visible = |c: usize| {
            let (_, y) = g.center((c % nx) as u32, (c / nx) as u32);
            y - 0.5 * dy >= self.y_window.0 - 1e-9 && y + 0.5 * dy <= self.y_window.1 + 1e-9
        };
        let cell = |c: usize| {
            let (x, y) = g.center((c % nx) as u32, (c / nx) as u32);
            [(x - 0.5 * dx, y - 0.5 * dy), (x + 0.5 * dx, y + 0.5 * dy)]
        };
        chart
            .draw_series((0..g.cells()).filter(|&c| visible(c)).map(|c| {
                let v = self.values[c];
                let fill = if v.is_finite() {
                    (self.colormap)((v - lo) / (hi - lo))
                } else {
                    NO_DATA
                };
                Rectangle::new(cell(c), fill.filled())
            }))
            .map_err(e)?;
        // Values the colour range clips get a dot, so a saturated cell is never mistaken for
        // one at the end of the range.
        chart
            .draw_series(
                (0..g.cells())
                    .filter(|&c| visible(c) && (self.values[c] < lo || self.values[c] > hi))
                    .map(|c| {
                        let (x, y) = g.center((c % nx) as u32, (c / nx) as u32);
                        Circle::new((x, y), 2, BLACK.filled())
                    }),
            )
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
