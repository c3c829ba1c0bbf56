//! Scatter charts with error bars, fitted curves, a legend, an optional inset and a text box:
//! Figs. 3 and 4, the Beverloo and Bagnold charts. A log axis is drawn as log10 of the data
//! with the tick labels written back in data units.
//!
//! `Chart::layout` decides every pixel first (`layout::Layout`): the plotting areas, where the
//! inset goes (a corner it leaves every point, error bar and curve visible in, with the axes
//! lengthened if that is what it takes, else beside the chart), the legend strip (outside the
//! axes), each point's pixel and whether it lies beyond the axes (drawn as a triangle on the
//! edge and counted in the legend and the caption). The drawing follows the layout and checks
//! that plotters put the axes where the layout says.

use super::layout::{self, clear_corner, Axes, Rect, TickedAxis};
use super::{e, Figure};
use plotters::coord::Shift;
use plotters::prelude::*;

/// A chart context with f64 axes (log10 of the data on a log axis) and chosen ticks.
type XyChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<TickedAxis, TickedAxis>>;

/// A point's shape: one per geometry in the reproduction's charts, so that they read in grey.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Marker {
    #[default]
    Circle,
    Square,
    Diamond,
}

/// A curve's line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Dash {
    #[default]
    Solid,
    Dashed,
    Dotted,
}

#[derive(Clone)]
pub struct Series {
    pub label: String,
    pub color: RGBColor,
    pub marker: Marker,
    /// (x, y, y error; NaN for none)
    pub points: Vec<(f64, f64, f64)>,
    pub size: u32,
}

#[derive(Clone)]
pub struct Curve {
    pub label: String,
    pub color: RGBColor,
    pub points: Vec<(f64, f64)>,
    pub dash: Dash,
}

#[derive(Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    /// A log y axis (drawn as log10 like x).
    pub log_y: bool,
    /// A fixed x range in data units (a bounded quantity such as ψ); None: fitted to the data.
    pub x_range: Option<(f64, f64)>,
    pub series: Vec<Series>,
    pub curves: Vec<Curve>,
    /// Lines of a text box (fit parameters).
    pub notes: Vec<String>,
    /// The series and curves are listed in the legend strip right of the chart.
    pub legend: bool,
}

pub struct Chart {
    pub main: Panel,
    pub inset: Option<Panel>,
    /// Printed under the title of the main panel (the profile).
    pub caption: String,
}

/// Where the inset went.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InsetAt {
    /// In this corner of the main axes.
    Inside(layout::Corner),
    /// Right of the legend strip: no corner could be cleared without squeezing the data.
    Beside,
}

/// A data point as drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placed {
    /// Index of its series in the panel.
    pub series: usize,
    /// Its pixel (on the axes' edge when beyond them).
    pub at: (i32, i32),
    /// Inside the axes (else drawn as a triangle on the edge).
    pub inside: bool,
    /// Pixel rows of its error bar's ends (cut at the axes).
    pub bar: Option<(i32, i32)>,
}

/// One panel as drawn.
#[derive(Clone, Debug)]
pub struct PanelLayout {
    /// The whole panel: header, tick labels, axes.
    pub area: Rect,
    pub header: Vec<(String, u32)>,
    /// The area under the header, where plotters builds the chart.
    pub chart: Rect,
    pub axes: Axes,
    pub x_ticks: Vec<(f64, String)>,
    pub y_ticks: Vec<(f64, String)>,
    pub points: Vec<Placed>,
    /// Points that no axis can show (non-finite, or ≤ 0 on a log axis).
    pub undrawable: usize,
    pub font: u32,
}

impl PanelLayout {
    /// Points beyond the axes (drawn on their edge).
    pub fn beyond(&self) -> usize {
        self.points.iter().filter(|p| !p.inside).count()
    }
}

/// A chart as drawn: every rectangle and point in pixels.
#[derive(Clone, Debug)]
pub struct Layout {
    pub size: (u32, u32),
    pub main: PanelLayout,
    pub inset: Option<(InsetAt, PanelLayout)>,
    /// The legend's rows (right of the axes).
    pub legend: Option<Rect>,
    pub notes: Rect,
}

impl Layout {
    /// What the caption says of the points the axes do not show, with their counts (empty
    /// when every point is inside).
    pub fn outside_note(&self) -> String {
        let mut parts = Vec::new();
        let panels = std::iter::once(("the axes", &self.main))
            .chain(self.inset.iter().map(|(_, p)| ("the inset's axes", p)));
        for (axes, p) in panels {
            let total = p.points.len() + p.undrawable;
            if p.beyond() > 0 {
                parts.push(format!(
                    "{} of {total} points lie beyond {axes} and are drawn as triangles on the edge",
                    p.beyond()
                ));
            }
            if p.undrawable > 0 {
                parts.push(format!(
                    "{} of {total} points cannot be shown on {axes} (not finite, or ≤ 0 on a log axis)",
                    p.undrawable
                ));
            }
        }
        if parts.is_empty() {
            String::new()
        } else {
            format!("{}.", capitalise(&parts.join("; ")))
        }
    }
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// The main panel's size (the legend strip, the notes and an inset beside come on top).
const MAIN_W: u32 = 1000;
const MAIN_H: u32 = 720;
/// Width of the legend strip right of the main panel (the legend never covers data).
const LEGEND_W: u32 = 250;
const INSET_W: u32 = 360;
const INSET_H: u32 = 260;
/// Inset's distance from the axes' edges, in pixels.
const INSET_GAP: i32 = 6;
/// The most the main axes may be lengthened (in all, a fraction of the range) to clear a
/// corner for the inset; more and the inset goes beside the chart.
const MAX_STRETCH: f64 = 0.3;
const MAIN_FONT: u32 = 15;
const INSET_FONT: u32 = 12;
/// plotters' margin around each chart.
const MARGIN: u32 = 10;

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
        // A few measurements (not a cloud of cells) keep their error bars inside the axes.
        let bar_ends = |s: &Series| {
            let few = s.points.len() < FEW;
            s.points
                .iter()
                .filter(move |p| few && p.2.is_finite() && p.2 > 0.0)
                .flat_map(|&(x, y, err)| [(x, y - err), (x, y + err)])
                .collect::<Vec<_>>()
        };
        let points = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|&(x, y, _)| (x, y)).chain(bar_ends(s)))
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
        let x = match self.x_range {
            Some((a, b)) => (self.tx(a), self.tx(b)),
            None => span(&xs),
        };
        (x, span(&ys))
    }

    /// Height of the text strip under the axes that holds the notes.
    fn notes_height(&self, font: u32) -> u32 {
        if self.notes.is_empty() {
            0
        } else {
            (font + 5) * self.notes.len() as u32 + 8
        }
    }

    /// The header lines and the plotting rectangle of this panel on `area`.
    fn frame(&self, area: Rect, caption: &str, font: u32) -> (Vec<(String, u32)>, Rect, Rect) {
        let header = layout::header_lines(&self.title, caption, area.width() - 2 * MARGIN, font);
        let chart = area.inner(layout::header_height(&header), 0, 0, 0);
        let plot = chart.inner(MARGIN, MARGIN + font * 3, MARGIN + font * 5, MARGIN);
        (header, chart, plot)
    }

    /// The axes fitted to the data on `plot`.
    fn data_axes(&self, plot: Rect) -> Axes {
        let (x, y) = self.ranges();
        Axes { plot, x, y }
    }

    /// The ends of the error bar y ± err in axis units (a log axis clips the lower end).
    fn bar_ends(&self, y: f64, err: f64) -> (f64, f64) {
        let lo = if self.log_y {
            (y - err).max(y * 1e-3)
        } else {
            y - err
        };
        (self.ty(lo), self.ty(y + err))
    }

    /// A curve's drawable points in axis units.
    fn curve_points(&self, c: &Curve) -> Vec<(f64, f64)> {
        c.points
            .iter()
            .filter(|(x, y)| self.drawable(*x, *y))
            .map(|&(x, y)| (self.tx(x), self.ty(y)))
            .collect()
    }

    /// Each point on `axes`: its pixel, inside or on the edge, its error bar; and how many
    /// cannot be shown at all.
    fn place(&self, axes: &Axes) -> (Vec<Placed>, usize) {
        let mut placed = Vec::new();
        let mut undrawable = 0;
        for (k, s) in self.series.iter().enumerate() {
            for &(x, y, err) in &s.points {
                if !self.drawable(x, y) {
                    undrawable += 1;
                    continue;
                }
                let t = (self.tx(x), self.ty(y));
                let inside = axes.inside(t);
                let bar = (inside && err.is_finite() && err > 0.0).then(|| {
                    let (lo, hi) = self.bar_ends(y, err);
                    let row = |v: f64| axes.pixel(axes.clamp((t.0, v))).1;
                    (row(hi), row(lo))
                });
                placed.push(Placed {
                    series: k,
                    at: axes.pixel(axes.clamp(t)),
                    inside,
                    bar,
                });
            }
        }
        (placed, undrawable)
    }

    /// Where this panel draws on `axes`, in unit coordinates (`Axes::unit`): the points
    /// (those beyond on the edge), their error bars and the curves, sampled finely enough
    /// that a box between samples would be smaller than a point.
    fn occupied(&self, axes: &Axes) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        let mut segment = |a: (f64, f64), b: (f64, f64)| {
            for k in 0..=SAMPLES {
                let f = k as f64 / SAMPLES as f64;
                let p = (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f);
                if axes.inside(p) {
                    out.push(axes.unit(p));
                }
            }
        };
        for s in &self.series {
            for &(x, y, err) in &s.points {
                if !self.drawable(x, y) {
                    continue;
                }
                let t = axes.clamp((self.tx(x), self.ty(y)));
                segment(t, t);
                if err.is_finite() && err > 0.0 {
                    let (lo, hi) = self.bar_ends(y, err);
                    segment(axes.clamp((t.0, lo)), axes.clamp((t.0, hi)));
                }
            }
        }
        for c in &self.curves {
            for w in self.curve_points(c).windows(2) {
                segment(w[0], w[1]);
            }
        }
        out
    }

    fn panel_layout(
        &self,
        area: Rect,
        caption: &str,
        font: u32,
        axes: Option<Axes>,
    ) -> PanelLayout {
        let (header, chart, plot) = self.frame(area, caption, font);
        let axes = axes.unwrap_or_else(|| self.data_axes(plot));
        let (points, undrawable) = self.place(&axes);
        PanelLayout {
            area,
            header,
            chart,
            x_ticks: layout::ticks(axes.x, self.log_x, plot.width(), font, true),
            y_ticks: layout::ticks(axes.y, self.log_y, plot.height(), font, false),
            axes,
            points,
            undrawable,
            font,
        }
    }

    fn largest_marker(&self) -> u32 {
        self.series.iter().map(|s| s.size + 1).max().unwrap_or(0)
    }
}

/// A series with fewer points is a handful of measurements: its error bars set the range.
const FEW: usize = 20;

/// Samples per segment of a curve or error bar when finding where a panel draws.
const SAMPLES: usize = 40;

/// The values inside Tukey's far-out fences (3 interquartile ranges beyond the quartiles) when
/// there are enough to judge (20 or more): a few outlying cells do not set the axes; they are
/// drawn on the edge as triangles (and counted).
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

impl Chart {
    /// Every pixel of the chart, decided before drawing.
    pub fn layout(&self) -> Layout {
        let main_area = Rect::new(0, 0, MAIN_W, MAIN_H);
        let (_, _, plot) = self.main.frame(main_area, &self.caption, MAIN_FONT);
        let data = self.main.data_axes(plot);
        let mut axes = data;
        let legend_w = if self.main.legend { LEGEND_W } else { 0 };
        let mut width = MAIN_W + legend_w;
        let inset = self.inset.as_ref().map(|inset| {
            let pad = INSET_GAP as u32 + self.main.largest_marker() + 2;
            let bw = (INSET_W + pad) as f64 / plot.width() as f64;
            let bh = (INSET_H + pad) as f64 / plot.height() as f64;
            let mut at = InsetAt::Beside;
            let mut grown = 1.0;
            // Lengthening an axis can bring points that were beyond it into view; look again
            // until a corner is clear as it stands.
            for _ in 0..4 {
                match clear_corner(&self.main.occupied(&axes), bw, bh) {
                    Some(s) if s.amount == 0.0 => {
                        at = InsetAt::Inside(s.corner);
                        break;
                    }
                    Some(s) if grown * (1.0 + s.amount) <= 1.0 + MAX_STRETCH => {
                        grown *= 1.0 + s.amount;
                        axes = s.apply(&axes);
                    }
                    _ => break,
                }
            }
            let rect = match at {
                InsetAt::Inside(corner) => corner.place(&plot, INSET_W, INSET_H, INSET_GAP),
                InsetAt::Beside => {
                    axes = data;
                    // Under the legend when its rows leave room (the strip widened to the
                    // inset), else right of it.
                    let below = legend_height(self.legend_rows_estimate(inset), LEGEND_FONT) + 10;
                    if self.main.legend && below + INSET_H + 10 <= MAIN_H {
                        width = MAIN_W + INSET_W + 20;
                        Rect::new(MAIN_W as i32 + 10, below as i32, INSET_W, INSET_H)
                    } else {
                        let r = Rect::new(width as i32 + 10, 40, INSET_W, INSET_H);
                        width += INSET_W + 20;
                        r
                    }
                }
            };
            (at, inset.panel_layout(rect, "", INSET_FONT, None))
        });
        let main = self
            .main
            .panel_layout(main_area, &self.caption, MAIN_FONT, Some(axes));
        let notes_h = self.main.notes_height(MAIN_FONT);
        Layout {
            size: (width, MAIN_H + notes_h),
            main,
            inset,
            legend: self.main.legend.then(|| {
                let rows = match &self.inset {
                    Some(inset) => self.legend_rows_estimate(inset),
                    None => panel_rows(&self.main).len() + 2,
                };
                Rect::new(
                    MAIN_W as i32,
                    0,
                    LEGEND_W,
                    legend_height(rows, LEGEND_FONT).min(MAIN_H),
                )
            }),
            notes: Rect::new(0, MAIN_H as i32, MAIN_W, notes_h),
        }
    }

    /// The most rows the legend can have with `inset` (two for points beyond the axes).
    fn legend_rows_estimate(&self, inset: &Panel) -> usize {
        let own = panel_rows(inset).len();
        panel_rows(&self.main).len() + if inset.legend && own > 0 { own + 1 } else { 0 } + 2
    }

    /// The legend strip's rows: the main panel's series and curves, the inset's, and the
    /// triangles of points beyond the axes with their count.
    fn legend_rows(&self, l: &Layout) -> Vec<Row> {
        let mut rows = panel_rows(&self.main);
        if let Some((inset, pl)) = self.inset.as_ref().zip(l.inset.as_ref().map(|i| &i.1)) {
            let own = panel_rows(inset);
            if inset.legend && !own.is_empty() {
                rows.push(Row::Heading(inset.title.clone()));
                rows.extend(own);
            }
            if pl.beyond() > 0 {
                rows.push(Row::Beyond(format!(
                    "{} beyond the inset's axes",
                    pl.beyond()
                )));
            }
        }
        if l.main.beyond() > 0 {
            rows.push(Row::Beyond(format!(
                "{} beyond the axes (on the edge)",
                l.main.beyond()
            )));
        }
        rows
    }
}

/// A row of the legend.
enum Row {
    Marker(Marker, RGBColor, String),
    Line(Dash, RGBColor, String),
    Heading(String),
    /// Triangles: points drawn on the edge.
    Beyond(String),
}

fn panel_rows(p: &Panel) -> Vec<Row> {
    let series = p
        .series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| Row::Marker(s.marker, s.color, s.label.clone()));
    let curves = p
        .curves
        .iter()
        .filter(|c| !c.label.is_empty())
        .map(|c| Row::Line(c.dash, c.color, c.label.clone()));
    series.chain(curves).collect()
}

/// Draws a marker of `size` px centred on pixel `at`.
fn draw_marker<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    marker: Marker,
    (x, y): (i32, i32),
    size: u32,
    color: RGBColor,
) -> Result<(), String> {
    let s = size as i32;
    match marker {
        Marker::Circle => root.draw(&Circle::new((x, y), size, color.filled())),
        Marker::Square => root.draw(&Rectangle::new(
            [(x - s, y - s), (x + s, y + s)],
            color.filled(),
        )),
        Marker::Diamond => {
            let s = s + 1;
            root.draw(&Polygon::new(
                vec![(x, y - s), (x + s, y), (x, y + s), (x - s, y)],
                color.filled(),
            ))
        }
    }
    .map_err(e)
}

/// A horizontal legend sample of `dash` from x to x + 22 at row y.
fn draw_dash<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    dash: Dash,
    (x, y): (i32, i32),
    color: RGBColor,
) -> Result<(), String> {
    let pieces: &[(i32, i32)] = match dash {
        Dash::Solid => &[(0, 22)],
        Dash::Dashed => &[(0, 8), (13, 21)],
        Dash::Dotted => &[(0, 2), (6, 8), (12, 14), (18, 20)],
    };
    for &(a, b) in pieces {
        root.draw(&PathElement::new(
            vec![(x + a, y), (x + b, y)],
            color.stroke_width(2),
        ))
        .map_err(e)?;
    }
    Ok(())
}

impl Panel {
    /// Draws the panel as `pl` lays it out: header, axes and mesh at the chosen ticks, the
    /// curves, then error bars and markers at their pixels and the triangles on the edge.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        pl: &PanelLayout,
    ) -> Result<(), String> {
        let font = pl.font;
        super::draw_header(root, &pl.header, (pl.area.x0, pl.area.y0), pl.area.width())?;
        let c = pl.chart;
        let area = root.clone().shrink((c.x0, c.y0), (c.width(), c.height()));
        let ax = &pl.axes;
        let xs: Vec<f64> = pl.x_ticks.iter().map(|t| t.0).collect();
        let ys: Vec<f64> = pl.y_ticks.iter().map(|t| t.0).collect();
        let mut chart: XyChart<'_, DB> = ChartBuilder::on(&area)
            .margin(MARGIN)
            .x_label_area_size(font * 3)
            .y_label_area_size(font * 5)
            .build_cartesian_2d(
                TickedAxis {
                    range: ax.x,
                    ticks: xs,
                },
                TickedAxis {
                    range: ax.y,
                    ticks: ys,
                },
            )
            .map_err(e)?;
        let (px, py) = chart.plotting_area().get_pixel_range();
        let p = ax.plot;
        if (px.start, py.start, px.end, py.end) != (p.x0, p.y0, p.x1, p.y1) {
            return Err(format!(
                "the chart's axes are at {px:?} × {py:?}, its layout says {p:?}"
            ));
        }
        let label = |ticks: &[(f64, String)], v: f64| {
            ticks
                .iter()
                .find(|t| (t.0 - v).abs() <= 1e-9 * (1.0 + v.abs()))
                .map(|t| t.1.clone())
                .unwrap_or_default()
        };
        let fmt_x = |v: &f64| label(&pl.x_ticks, *v);
        let fmt_y = |v: &f64| label(&pl.y_ticks, *v);
        chart
            .configure_mesh()
            .bold_line_style(RGBColor(215, 215, 215))
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_label_formatter(&fmt_x)
            .y_label_formatter(&fmt_y)
            .label_style(("sans-serif", font))
            .axis_desc_style(("sans-serif", font + 1))
            .draw()
            .map_err(e)?;
        for c in &self.curves {
            self.draw_curve(&mut chart, c)?;
        }
        for p in &pl.points {
            let s = &self.series[p.series];
            if !p.inside {
                root.draw(&TriangleMarker::new(p.at, 5, s.color.filled()))
                    .map_err(e)?;
                continue;
            }
            if let Some((top, bottom)) = p.bar {
                let x = p.at.0;
                let thin = s.color.mix(0.55).stroke_width(1);
                for path in [
                    vec![(x, top), (x, bottom)],
                    vec![(x - 3, top), (x + 3, top)],
                    vec![(x - 3, bottom), (x + 3, bottom)],
                ] {
                    root.draw(&PathElement::new(path, thin)).map_err(e)?;
                }
            }
        }
        for p in pl.points.iter().filter(|p| p.inside) {
            let s = &self.series[p.series];
            draw_marker(root, s.marker, p.at, s.size, s.color)?;
        }
        Ok(())
    }

    /// One curve, solid, dashed or dotted.
    fn draw_curve<DB: DrawingBackend>(
        &self,
        chart: &mut XyChart<'_, DB>,
        c: &Curve,
    ) -> Result<(), String> {
        let pts = self.curve_points(c);
        let style = c.color.stroke_width(2);
        match c.dash {
            Dash::Solid => chart.draw_series(LineSeries::new(pts, style)).map(|_| ()),
            Dash::Dashed => chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, style))
                .map(|_| ()),
            Dash::Dotted => chart
                .draw_series(DashedLineSeries::new(pts, 2, 4, style))
                .map(|_| ()),
        }
        .map_err(e)
    }

    fn draw_notes<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        at: Rect,
        font: u32,
    ) -> Result<(), String> {
        for (k, text) in self.notes.iter().enumerate() {
            root.draw(&Text::new(
                text.clone(),
                (
                    at.x0 + (font * 4) as i32,
                    at.y0 + 4 + k as i32 * (font + 5) as i32,
                ),
                ("sans-serif", font).into_font().color(&BLACK),
            ))
            .map_err(e)?;
        }
        Ok(())
    }
}

/// The legend's font for `rows` rows: `font`, shrunk (down to 11 px) before any row falls
/// off the strip.
fn legend_font(rows: usize, font: u32) -> u32 {
    (font as i32)
        .min(((MAIN_H as i32 - 60) / rows.max(1) as i32) - 4)
        .max(11) as u32
}

/// Height of the legend's rows from the strip's top.
fn legend_height(rows: usize, font: u32) -> u32 {
    LEGEND_TOP + rows as u32 * (legend_font(rows, font) + 5)
}

/// The first legend row's centre below the strip's top.
const LEGEND_TOP: u32 = 50;
const LEGEND_FONT: u32 = 14;

fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: Rect,
    rows: &[Row],
    font: u32,
) -> Result<(), String> {
    let font = legend_font(rows.len(), font);
    let step = font as i32 + 5;
    for (k, row) in rows.iter().enumerate() {
        let y = at.y0 + LEGEND_TOP as i32 + k as i32 * step;
        let x = at.x0 + 4;
        let text = match row {
            Row::Marker(m, color, label) => {
                draw_marker(root, *m, (x + 10, y), 4, *color)?;
                label
            }
            Row::Line(dash, color, label) => {
                draw_dash(root, *dash, (x, y), *color)?;
                label
            }
            Row::Beyond(label) => {
                root.draw(&TriangleMarker::new((x + 10, y), 5, BLACK.filled()))
                    .map_err(e)?;
                label
            }
            Row::Heading(label) => label,
        };
        let indent = if matches!(row, Row::Heading(_)) {
            0
        } else {
            28
        };
        root.draw(&Text::new(
            text.clone(),
            (x + indent, y - font as i32 / 2),
            ("sans-serif", font).into_font().color(&BLACK),
        ))
        .map_err(e)?;
    }
    Ok(())
}

impl Figure for Chart {
    fn size(&self) -> (u32, u32) {
        self.layout().size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let l = self.layout();
        root.fill(&WHITE).map_err(e)?;
        self.main.draw(root, &l.main)?;
        self.main.draw_notes(root, l.notes, MAIN_FONT)?;
        if let Some(((_, pl), inset)) = l.inset.as_ref().zip(self.inset.as_ref()) {
            let r = pl.area;
            root.clone()
                .shrink((r.x0, r.y0), (r.width(), r.height()))
                .fill(&WHITE)
                .map_err(e)?;
            root.draw(&Rectangle::new(
                [(r.x0, r.y0), (r.x1 - 1, r.y1 - 1)],
                RGBColor(150, 150, 150).stroke_width(1),
            ))
            .map_err(e)?;
            inset.draw(root, pl)?;
        }
        if let Some(at) = l.legend {
            draw_legend(root, at, &self.legend_rows(&l), LEGEND_FONT)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(n: usize, seed: u64, x: (f64, f64), y: (f64, f64)) -> Vec<(f64, f64, f64)> {
        // A small LCG: the same synthetic cloud every run.
        let mut s = seed;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| (x.0 + (x.1 - x.0) * next(), y.0 + (y.1 - y.0) * next(), 0.02))
            .collect()
    }

    fn series(points: Vec<(f64, f64, f64)>) -> Series {
        Series {
            label: "cells".into(),
            color: RGBColor(60, 60, 160),
            marker: Marker::Circle,
            points,
            size: 3,
        }
    }

    fn chart(main: Vec<(f64, f64, f64)>, log_x: bool) -> Chart {
        Chart {
            main: Panel {
                title: "main".into(),
                log_x,
                series: vec![series(main)],
                legend: true,
                ..Panel::default()
            },
            inset: Some(Panel {
                title: "inset".into(),
                series: vec![series(cloud(50, 9, (0.0, 1.0), (0.0, 1.0)))],
                ..Panel::default()
            }),
            caption: "synthetic".into(),
        }
    }

    /// No main-panel point's marker touches the inset or the legend strip, and the legend
    /// strip lies outside the axes.
    fn assert_nothing_covered(c: &Chart) -> Layout {
        let l = c.layout();
        let plot = l.main.axes.plot;
        let legend = l.legend.expect("a legend strip");
        assert!(
            !legend.intersects(&plot),
            "the legend strip overlaps the axes"
        );
        let (_, inset) = l.inset.as_ref().expect("an inset");
        for p in &l.main.points {
            let r = 4;
            let marker = Rect::new(p.at.0 - r, p.at.1 - r, 2 * r as u32, 2 * r as u32);
            assert!(
                !marker.intersects(&inset.area),
                "{p:?} under the inset {:?}",
                inset.area
            );
            assert!(!marker.intersects(&legend), "{p:?} under the legend");
            if let Some((top, bottom)) = p.bar {
                let bar = Rect::new(p.at.0, top, 1, (bottom - top + 1) as u32);
                assert!(!bar.intersects(&inset.area), "{p:?}'s bar under the inset");
            }
        }
        l
    }

    #[test]
    fn an_inset_goes_to_the_empty_corner() {
        // Data along a rising band (Fig. 4's f against φ): the upper left is empty.
        let pts: Vec<(f64, f64, f64)> = cloud(600, 1, (0.0, 1.0), (0.0, 0.3))
            .into_iter()
            .map(|(x, y, e)| (0.75 + 0.1 * x, 0.2 + 2.0 * x + y, e))
            .collect();
        let l = assert_nothing_covered(&chart(pts, false));
        assert!(matches!(l.inset.unwrap().0, InsetAt::Inside(_)));
    }

    #[test]
    fn an_inset_over_data_makes_room_or_moves_beside() {
        // Fig. 4's case: one high point on the left sets the range; the empty upper right is
        // a little short of the inset's height, and the axes lengthen by what it lacks.
        let mut pts = cloud(800, 2, (0.77, 0.84), (0.0, 1.4));
        pts.push((0.78, 2.4, 0.1));
        let c = chart(pts, false);
        let l = assert_nothing_covered(&c);
        assert_eq!(
            l.inset.as_ref().unwrap().0,
            InsetAt::Inside(layout::Corner::UpperRight)
        );
        let data = c.main.ranges().1;
        let grown = (l.main.axes.y.1 - l.main.axes.y.0) / (data.1 - data.0) - 1.0;
        assert!(grown > 0.0 && grown <= MAX_STRETCH, "{grown}");
        // Data filling everything: the inset goes beside, under the legend's few rows, and
        // the figure widens to hold it.
        let l = assert_nothing_covered(&chart(cloud(3000, 3, (0.01, 1.0), (0.0, 1.0)), true));
        let (at, inset) = l.inset.as_ref().unwrap();
        assert_eq!(*at, InsetAt::Beside);
        assert!(!inset.area.intersects(&l.main.axes.plot));
        assert!(!inset.area.intersects(&l.legend.unwrap()));
        assert_eq!(l.size.0, MAIN_W + INSET_W + 20);
    }

    #[test]
    fn every_point_is_inside_the_axes_or_counted_in_the_caption() {
        let mut pts = cloud(300, 4, (0.05, 0.5), (0.2, 0.6));
        // Far outliers the robust range leaves out, a NaN and one I ≤ 0 on the log axis.
        pts.extend([
            (0.1, 40.0, 0.1),
            (0.2, -30.0, 0.1),
            (f64::NAN, 0.3, 0.0),
            (0.0, 0.4, 0.0),
        ]);
        let c = chart(pts.clone(), true);
        let l = c.layout();
        let plot = l.main.axes.plot;
        for p in &l.main.points {
            if p.inside {
                assert!(plot.contains(p.at), "{p:?} outside {plot:?}");
            } else {
                // On the edge, where the triangle is drawn.
                assert!(p.at.1 == plot.y0 || p.at.1 == plot.y1 - 1, "{p:?}");
            }
        }
        assert_eq!(l.main.beyond(), 2);
        assert_eq!(l.main.undrawable, 2);
        let inside = l.main.points.iter().filter(|p| p.inside).count();
        assert_eq!(inside + l.main.beyond() + l.main.undrawable, pts.len());
        let note = l.outside_note();
        let total = pts.len();
        assert!(
            note.contains(&format!("2 of {total} points lie beyond the axes"))
                && note.contains(&format!("2 of {total} points cannot be shown on the axes")),
            "{note}"
        );
        let rows = c.legend_rows(&l);
        assert!(rows
            .iter()
            .any(|r| matches!(r, Row::Beyond(t) if t.starts_with("2 beyond"))));
        // Every point inside: nothing to say.
        let l = chart(cloud(30, 5, (0.1, 0.9), (0.1, 0.9)), false).layout();
        assert_eq!((l.main.beyond(), l.main.undrawable), (0, 0));
        assert_eq!(l.outside_note(), "");
    }

    #[test]
    fn the_drawing_puts_the_axes_where_the_layout_says() {
        // `Panel::draw` refuses to draw when plotters' plotting area differs from the layout.
        let c = chart(cloud(200, 6, (0.77, 0.84), (0.0, 2.0)), false);
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, c.size()).into_drawing_area();
            c.draw(&root).unwrap();
        }
        assert!(svg.contains("synthetic"));
    }
}
