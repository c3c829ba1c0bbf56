//! Scatter charts with error bars, fitted curves, a legend, an optional inset and a text box:
//! Figs. 3 and 4, the Beverloo and Bagnold charts. A log x axis is drawn as log10 of the data
//! with the tick labels written back in data units.

use super::{e, Figure};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

/// A chart context with f64 axes (log10 of the data on a log axis).
type XyChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

#[derive(Clone)]
pub struct Series {
    pub label: String,
    pub color: RGBColor,
    /// (x, y, y error; NaN for none)
    pub points: Vec<(f64, f64, f64)>,
    pub size: u32,
}

#[derive(Clone)]
pub struct Curve {
    pub label: String,
    pub color: RGBColor,
    pub points: Vec<(f64, f64)>,
    pub dashed: bool,
}

#[derive(Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    /// A log y axis (drawn as log10 like x).
    pub log_y: bool,
    pub series: Vec<Series>,
    pub curves: Vec<Curve>,
    /// Lines of a text box (fit parameters).
    pub notes: Vec<String>,
    pub legend: bool,
    pub legend_at: Corner,
}

#[derive(Clone, Copy, Default, PartialEq, Eq)]
pub enum Corner {
    #[default]
    UpperRight,
    LowerRight,
    LowerLeft,
    UpperLeft,
}

pub struct Chart {
    pub main: Panel,
    pub inset: Option<Panel>,
    /// Printed under the title of the main panel (the profile).
    pub caption: String,
    /// The inset in the upper right (default upper left).
    pub inset_right: bool,
}

impl Panel {
    fn tx(&self, x: f64) -> f64 {
        if self.log_x {
            x.log10()
        } else {
            x
        }
    }

    fn ty(&self, y: f64) -> f64 {
        if self.log_y {
            y.log10()
        } else {
            y
        }
    }

    /// Whether a point can be drawn on these axes (finite, and positive on a log axis).
    fn drawable(&self, x: f64, y: f64) -> bool {
        x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0) && (!self.log_y || y > 0.0)
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        let points = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|&(x, y, _)| (x, y)))
            .chain(self.curves.iter().flat_map(|c| c.points.iter().copied()));
        for (x, y) in points {
            if self.drawable(x, y) {
                xs.push(self.tx(x));
                ys.push(self.ty(y));
            }
        }
        let span = |v: &[f64]| {
            let v = robust(v);
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(*x), b.max(*x))
                });
            if !(lo.is_finite() && hi.is_finite()) {
                (0.0, 1.0)
            } else if hi - lo < 1e-12 {
                (lo - 0.5, hi + 0.5)
            } else {
                let pad = 0.06 * (hi - lo);
                (lo - pad, hi + pad)
            }
        };
        (span(&xs), span(&ys))
    }

    /// Height of the text strip under the axes that holds the notes.
    fn notes_height(&self, font: u32) -> u32 {
        if self.notes.is_empty() {
            0
        } else {
            (font + 5) * self.notes.len() as u32 + 8
        }
    }

    fn draw_notes<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        font: u32,
    ) -> Result<(), String> {
        for (k, text) in self.notes.iter().enumerate() {
            area.draw(&Text::new(
                text.clone(),
                ((font * 4) as i32, 4 + k as i32 * (font + 5) as i32),
                ("sans-serif", font).into_font().color(&BLACK),
            ))
            .map_err(e)?;
        }
        Ok(())
    }

    /// Draws the panel on `area`: axes and mesh, each series and curve, and the legend when it
    /// goes inside the axes.
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        font: u32,
        legend_inside: bool,
    ) -> Result<(), String> {
        let (x_range, y_range) = self.ranges();
        let mut chart = self.axes(area, caption, font, x_range, y_range)?;
        for s in &self.series {
            self.draw_points(&mut chart, s, x_range, y_range)?;
        }
        for c in &self.curves {
            self.draw_curve(&mut chart, c)?;
        }
        if self.legend && legend_inside {
            self.draw_inner_legend(&mut chart, font)?;
        }
        Ok(())
    }

    /// The chart on `area` with its title (and the caption, shrunk to fit), axes and mesh; a
    /// log axis's ticks are labelled in data units.
    fn axes<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
        caption: &str,
        font: u32,
        (x0, x1): (f64, f64),
        (y0, y1): (f64, f64),
    ) -> Result<XyChart<'a, DB>, String> {
        let title = if caption.is_empty() {
            self.title.clone()
        } else {
            format!("{} — {caption}", self.title)
        };
        // Long titles (the profile caption) shrink to fit the width.
        let size = super::fit_font(&title, area.dim_in_pixel().0, font + 2);
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", size))
            .margin(10)
            .x_label_area_size(font * 3)
            .y_label_area_size(font * 5)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        let (log_x, log_y) = (self.log_x, self.log_y);
        let fmt_x = move |v: &f64| {
            if log_x {
                log_tick(*v, x1 - x0)
            } else {
                tick(*v)
            }
        };
        let fmt_y = move |v: &f64| {
            if log_y {
                log_tick(*v, y1 - y0)
            } else {
                tick(*v)
            }
        };
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&fmt_x)
            .y_label_formatter(&fmt_y)
            .label_style(("sans-serif", font))
            .axis_desc_style(("sans-serif", font + 1))
            .draw()
            .map_err(e)?;
        Ok(chart)
    }

    /// One series: the points beyond the axes' ranges as triangles on their edge, then the
    /// error bars, then the markers (with the series' legend entry).
    fn draw_points<DB: DrawingBackend>(
        &self,
        chart: &mut XyChart<'_, DB>,
        s: &Series,
        (x0, x1): (f64, f64),
        (y0, y1): (f64, f64),
    ) -> Result<(), String> {
        // Points beyond the robust range are drawn on its edge as triangles.
        let clamp = |x: f64, y: f64| -> ((f64, f64), bool) {
            let (cx, cy) = (x.clamp(x0, x1), y.clamp(y0, y1));
            ((cx, cy), cx != x || cy != y)
        };
        let log_y = self.log_y;
        let color = s.color;
        let pts: Vec<(f64, f64, f64)> = s
            .points
            .iter()
            .filter(|(x, y, _)| self.drawable(*x, *y))
            .map(|&(x, y, err)| (self.tx(x), y, err))
            .collect();
        let (pts, outside): (Vec<_>, Vec<_>) = pts
            .into_iter()
            .partition(|&(x, y, _)| !clamp(x, self.ty(y)).1);
        chart
            .draw_series(
                outside.into_iter().map(|(x, y, _)| {
                    TriangleMarker::new(clamp(x, self.ty(y)).0, 5, color.filled())
                }),
            )
            .map_err(e)?;
        // Error bars in data units, mapped onto the axis (a log axis clips the lower end).
        chart
            .draw_series(
                pts.iter()
                    .filter(|p| p.2.is_finite() && p.2 > 0.0)
                    .map(|&(x, y, err)| {
                        let lo = if log_y {
                            (y - err).max(y * 1e-3)
                        } else {
                            y - err
                        };
                        ErrorBar::new_vertical(
                            x,
                            self.ty(lo).max(y0),
                            self.ty(y),
                            self.ty(y + err).min(y1),
                            color.mix(0.5),
                            3,
                        )
                    }),
            )
            .map_err(e)?;
        let pts: Vec<(f64, f64, f64)> = pts
            .into_iter()
            .map(|(x, y, err)| (x, self.ty(y), err))
            .collect();
        let size = s.size;
        let drawn = chart
            .draw_series(
                pts.iter()
                    .map(|&(x, y, _)| Circle::new((x, y), size, color.filled())),
            )
            .map_err(e)?;
        if !s.label.is_empty() {
            drawn
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
        }
        Ok(())
    }

    /// One curve, solid or dashed, with its legend entry.
    fn draw_curve<DB: DrawingBackend>(
        &self,
        chart: &mut XyChart<'_, DB>,
        c: &Curve,
    ) -> Result<(), String> {
        let color = c.color;
        let pts: Vec<(f64, f64)> = c
            .points
            .iter()
            .filter(|(x, y)| self.drawable(*x, *y))
            .map(|&(x, y)| (self.tx(x), self.ty(y)))
            .collect();
        let style = color.stroke_width(2);
        let drawn = if c.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, style))
                .map_err(e)?
        } else {
            chart.draw_series(LineSeries::new(pts, style)).map_err(e)?
        };
        if !c.label.is_empty() {
            drawn.label(c.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
        }
        Ok(())
    }

    /// The legend inside the axes, in the panel's corner.
    fn draw_inner_legend<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut XyChart<'a, DB>,
        font: u32,
    ) -> Result<(), String> {
        chart
            .configure_series_labels()
            .position(match self.legend_at {
                Corner::UpperRight => SeriesLabelPosition::UpperRight,
                Corner::LowerRight => SeriesLabelPosition::LowerRight,
                Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
                Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            })
            .label_font(("sans-serif", font))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
        Ok(())
    }
}

/// The values inside Tukey's far-out fences (3 interquartile ranges beyond the quartiles) when
/// there are enough to judge (20 or more): a few outlying cells do not set the axes; they are
/// drawn on the edge as triangles.
fn robust(v: &[f64]) -> Vec<f64> {
    if v.len() < 20 {
        return v.to_vec();
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let q = |p: f64| s[((s.len() - 1) as f64 * p).round() as usize];
    let (q1, q3) = (q(0.25), q(0.75));
    let iqr = q3 - q1;
    if iqr <= 0.0 {
        return s;
    }
    s.into_iter()
        .filter(|x| *x >= q1 - 3.0 * iqr && *x <= q3 + 3.0 * iqr)
        .collect()
}

/// Width of the legend strip right of the main panel (the legend never covers data).
const LEGEND_W: u32 = 250;

impl Panel {
    /// The legend's rows: (label, colour, a marker or a line, dashed).
    fn legend_rows(&self) -> Vec<(String, RGBColor, bool, bool)> {
        let series = self
            .series
            .iter()
            .filter(|s| !s.label.is_empty())
            .map(|s| (s.label.clone(), s.color, true, false));
        let curves = self
            .curves
            .iter()
            .filter(|c| !c.label.is_empty())
            .map(|c| (c.label.clone(), c.color, false, c.dashed));
        series.chain(curves).collect()
    }

    fn draw_legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        font: u32,
    ) -> Result<(), String> {
        let rows = self.legend_rows();
        let (_, h) = area.dim_in_pixel();
        // Shrink the rows (down to 11 px) before any falls off the strip.
        let font = (font as i32)
            .min(((h as i32 - 60) / rows.len().max(1) as i32) - 4)
            .max(11) as u32;
        let step = font as i32 + 5;
        for (k, (label, color, marker, dashed)) in rows.iter().enumerate() {
            let y = 50 + k as i32 * step;
            if *marker {
                area.draw(&Circle::new((14, y), 4, color.filled()))
                    .map_err(e)?;
            } else if *dashed {
                for x in [4, 16] {
                    area.draw(&PathElement::new(
                        vec![(x, y), (x + 8, y)],
                        color.stroke_width(2),
                    ))
                    .map_err(e)?;
                }
            } else {
                area.draw(&PathElement::new(
                    vec![(4, y), (26, y)],
                    color.stroke_width(2),
                ))
                .map_err(e)?;
            }
            area.draw(&Text::new(
                label.clone(),
                (32, y - font as i32 / 2),
                ("sans-serif", font).into_font().color(&BLACK),
            ))
            .map_err(e)?;
        }
        Ok(())
    }
}

/// The label of a tick at log10 position `v` on an axis spanning `span` decades: over a decade
/// or more, only 1, 2 and 5 × 10^k are labelled (a tick at 10^-1.5 stays unlabelled rather
/// than reading 0.0316); within one decade every tick is.
pub fn log_tick(v: f64, span: f64) -> String {
    let frac = v - v.floor();
    let near = |x: f64| (frac - x).abs() < 2e-3;
    if span < 1.0 || near(0.0) || near(1.0) || near(2f64.log10()) || near(5f64.log10()) {
        tick(10f64.powf(v))
    } else {
        String::new()
    }
}

/// A tick label without spurious decimals: three significant digits, trailing zeros cut
/// ("10", "0.25", "1.5e-4").
pub fn tick(v: f64) -> String {
    // A tick a rounding error away from zero (−2.2e-16) is zero.
    if v.abs() < 1e-12 || !v.is_finite() {
        return if v.is_finite() {
            "0".into()
        } else {
            String::new()
        };
    }
    let magnitude = v.abs().log10().floor();
    if !(-3.0..5.0).contains(&magnitude) {
        let text = format!("{v:.2e}");
        let (m, ex) = text.split_once('e').unwrap_or((&text, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        return format!("{m}e{ex}");
    }
    let decimals = (2.0 - magnitude).max(0.0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

impl Figure for Chart {
    fn size(&self) -> (u32, u32) {
        let legend = if self.main.legend { LEGEND_W } else { 0 };
        (1000 + legend, 720 + self.main.notes_height(15))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e)?;
        let (w, h) = root.dim_in_pixel();
        let (left, legend) = if self.main.legend {
            root.split_horizontally(w - LEGEND_W)
        } else {
            root.split_horizontally(w)
        };
        let (plot, notes) = left.split_vertically(h - self.main.notes_height(15));
        self.main.draw(&plot, &self.caption, 15, false)?;
        self.main.draw_notes(&notes, 15)?;
        if self.main.legend {
            self.main.draw_legend(&legend, 14)?;
        }
        if let Some(inset) = &self.inset {
            // Upper-left corner, inside the main axes.
            let x = if self.inset_right {
                1000 - 360 - 25
            } else {
                95
            };
            let area = root.clone().shrink((x, 45), (360, 260));
            area.fill(&WHITE.mix(0.95)).map_err(e)?;
            inset.draw(&area, "", 12, true)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn tick_labels_carry_no_spurious_decimals() {
        assert_eq!(tick(10.0), "10");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(0.016), "0.016");
        assert_eq!(tick(2.5), "2.5");
        assert_eq!(tick(123.456), "123");
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(-2.22e-16), "0");
        assert_eq!(tick(-0.5), "-0.5");
        assert_eq!(tick(1.5e-4), "1.5e-4");
        assert_eq!(tick(2.0e6), "2e6");
    }

    #[test]
    fn log_ticks_label_only_one_two_and_five_over_a_decade() {
        use super::log_tick;
        assert_eq!(log_tick(-2.0, 3.0), "0.01");
        assert_eq!(log_tick(-2.0 + 2f64.log10(), 3.0), "0.02");
        assert_eq!(log_tick(-1.0 + 5f64.log10(), 3.0), "0.5");
        assert_eq!(log_tick(-1.5, 3.0), "");
        assert_eq!(log_tick(-1.5, 0.6), "0.0316");
    }
}
