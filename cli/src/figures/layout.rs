//! The geometry of a chart in pixels, decided before anything is drawn: rectangles, the map
//! from axis values to pixels (plotters' own rounding), tick positions whose labels do not
//! collide, wrapped header lines, and where a box (an inset, an inner legend) goes so that it
//! covers no data. The drawing follows this model and the tests query it.

/// A pixel rectangle, `x0..x1` × `y0..y1` (y down, end exclusive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl Rect {
    pub fn new(x0: i32, y0: i32, w: u32, h: u32) -> Rect {
        Rect {
            x0,
            y0,
            x1: x0 + w as i32,
            y1: y0 + h as i32,
        }
    }

    pub fn width(&self) -> u32 {
        (self.x1 - self.x0).max(0) as u32
    }

    pub fn height(&self) -> u32 {
        (self.y1 - self.y0).max(0) as u32
    }

    #[cfg(test)]
    pub fn contains(&self, (x, y): (i32, i32)) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }

    #[cfg(test)]
    pub fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    /// This rectangle less `top`, `bottom`, `left`, `right` pixels.
    pub fn inner(&self, top: u32, bottom: u32, left: u32, right: u32) -> Rect {
        Rect {
            x0: self.x0 + left as i32,
            y0: self.y0 + top as i32,
            x1: self.x1 - right as i32,
            y1: self.y1 - bottom as i32,
        }
    }
}

/// Axes: the plotting rectangle and the value range each way (log10 of the data on a log
/// axis), mapped to pixels as plotters maps them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes {
    pub plot: Rect,
    pub x: (f64, f64),
    pub y: (f64, f64),
}

/// plotters' `Ranged::map` for f64: the value's fraction of the range, floored onto the
/// pixel span `limit` (which runs backwards for y).
fn map(v: f64, (lo, hi): (f64, f64), limit: (i32, i32)) -> i32 {
    if hi == lo {
        return (limit.1 - limit.0) / 2;
    }
    let t = (v - lo) / (hi - lo);
    let len = limit.1 - limit.0;
    if len > 0 {
        limit.0 + (len as f64 * t + 1e-3).floor() as i32
    } else {
        limit.0 + (len as f64 * t - 1e-3).ceil() as i32
    }
}

/// One axis for plotters: the range, mapped by `map` (so the drawing and the layout agree by
/// construction), with the ticks `ticks` chose as its key points.
pub struct TickedAxis {
    pub range: (f64, f64),
    pub ticks: Vec<f64>,
}

impl plotters::coord::ranged1d::Ranged for TickedAxis {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        map(*value, self.range, limit)
    }

    fn key_points<Hint: plotters::coord::ranged1d::KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        // The ticks carry the grid lines; there are no light lines between them.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.range.0..self.range.1
    }
}

impl Axes {
    /// The pixel of (x, y) in axis units.
    pub fn pixel(&self, (x, y): (f64, f64)) -> (i32, i32) {
        let p = &self.plot;
        (
            map(x, self.x, (p.x0, p.x1 - 1)),
            map(y, self.y, (p.y1 - 1, p.y0)),
        )
    }

    /// (x, y) as fractions of the ranges: (0, 0) lower left, (1, 1) upper right.
    pub fn unit(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (
            (x - self.x.0) / (self.x.1 - self.x.0),
            (y - self.y.0) / (self.y.1 - self.y.0),
        )
    }

    pub fn inside(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x.0 && x <= self.x.1 && y >= self.y.0 && y <= self.y.1
    }

    pub fn clamp(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (x.clamp(self.x.0, self.x.1), y.clamp(self.y.0, self.y.1))
    }
}

/// Estimated advance of a digit or common glyph in DejaVu Sans, in em (digits are 0.636).
const GLYPH_EM: f64 = 0.64;

/// Estimated width in pixels of `text` at `font` px.
pub fn text_width(text: &str, font: u32) -> f64 {
    text.chars().count() as f64 * GLYPH_EM * font as f64
}

/// Gap between neighbouring tick labels, in pixels.
const TICK_GAP: f64 = 10.0;
/// The most ticks on a linear and on a log axis (1-2-5 over four decades), and the least
/// spacing of a vertical axis's labels (in fonts): a mesh that guides without crowding.
const MAX_TICKS: usize = 11;
const MAX_LOG_TICKS: usize = 15;
const ROW_SPACING: f64 = 2.5;

/// Ticks of an axis over `range` (log10 units on a log axis) spanning `pixels`: the densest
/// set of round values (1, 2 or 5 × 10^k steps; on a log axis 1…9, 1-2-5 or 1 × 10^k, or
/// linear steps within a decade) whose labels at `font` px leave a gap between neighbours.
/// Each is (position in axis units, label in data units).
pub fn ticks(
    range: (f64, f64),
    log: bool,
    pixels: u32,
    font: u32,
    horizontal: bool,
) -> Vec<(f64, String)> {
    let (lo, hi) = (range.0.min(range.1), range.0.max(range.1));
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return Vec::new();
    }
    let mut candidates: Vec<Vec<f64>> = Vec::new();
    if log {
        let (a, b) = (10f64.powf(lo), 10f64.powf(hi));
        let decades = |mantissas: &[f64], every: i32| -> Vec<f64> {
            let mut v = Vec::new();
            for k in (lo.floor() as i32 - 1)..=(hi.ceil() as i32) {
                if k.rem_euclid(every) != 0 {
                    continue;
                }
                for m in mantissas {
                    let x = m * 10f64.powi(k);
                    if x >= a * (1.0 - 1e-9) && x <= b * (1.0 + 1e-9) {
                        v.push(x);
                    }
                }
            }
            v
        };
        if hi - lo < 1.0 {
            candidates.extend(linear_candidates(a, b));
        }
        candidates.push(decades(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0], 1));
        candidates.push(decades(&[1.0, 2.0, 5.0], 1));
        for every in 1..=4 {
            candidates.push(decades(&[1.0], every));
        }
    } else {
        candidates.extend(linear_candidates(lo, hi));
    }
    let position = |v: f64| if log { v.log10() } else { v };
    let most = if log { MAX_LOG_TICKS } else { MAX_TICKS };
    let scale = pixels as f64 / (hi - lo);
    let fits = |values: &[f64]| -> bool {
        let labels: Vec<String> = values.iter().map(|v| tick(*v)).collect();
        values.windows(2).zip(labels.windows(2)).all(|(v, l)| {
            let apart = (position(v[1]) - position(v[0])) * scale;
            let need = if horizontal {
                0.5 * (text_width(&l[0], font) + text_width(&l[1], font)) + TICK_GAP
            } else {
                ROW_SPACING * font as f64
            };
            apart >= need && l[0] != l[1]
        })
    };
    let chosen = candidates
        .iter()
        .find(|c| c.len() >= 2 && c.len() <= most && fits(c))
        .or_else(|| candidates.iter().rev().find(|c| !c.is_empty() && fits(c)))
        .cloned()
        .unwrap_or_default();
    chosen.into_iter().map(|v| (position(v), tick(v))).collect()
}

/// Multiples of 1, 2 and 5 × 10^k within [lo, hi], finest step first (at most 30 ticks).
fn linear_candidates(lo: f64, hi: f64) -> Vec<Vec<f64>> {
    let top = (hi - lo).log10().floor() as i32;
    let mut out = Vec::new();
    for k in (top - 3)..=(top + 1) {
        for m in [1.0, 2.0, 5.0] {
            let step = m * 10f64.powi(k);
            let (first, last) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
            if last < first || last - first > 30 {
                continue;
            }
            // Multiples, computed as n × step and cleaned of rounding (0.30000000000000004).
            out.push(
                (first..=last)
                    .map(|n| {
                        let v = n as f64 * step;
                        if n == 0 {
                            0.0
                        } else {
                            (v / step).round() * step
                        }
                    })
                    .collect(),
            );
        }
    }
    out
}

/// `text` broken into lines no wider than `width` pixels at `font` px (at spaces; a word
/// longer than the width stands on its own line).
pub fn wrap(text: &str, width: u32, font: u32) -> Vec<String> {
    // Running text averages narrower glyphs than digits.
    let per_line = ((width as f64 / (0.56 * font as f64)) as usize).max(8);
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > per_line {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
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

/// A figure's header: the title at `font` + 2 px and the subtitle (the profile, a key) at
/// `font` − 2 px (at least 12), each wrapped to `width`: (line, font size) per line.
pub fn header_lines(title: &str, subtitle: &str, width: u32, font: u32) -> Vec<(String, u32)> {
    let (big, small) = (font + 2, font.saturating_sub(2).max(12));
    let mut out: Vec<(String, u32)> = wrap(title, width, big)
        .into_iter()
        .map(|l| (l, big))
        .collect();
    out.extend(wrap(subtitle, width, small).into_iter().map(|l| (l, small)));
    out
}

/// Height in pixels of header lines (each its font size plus 5, and 6 below).
pub fn header_height(lines: &[(String, u32)]) -> u32 {
    lines.iter().map(|(_, f)| f + 5).sum::<u32>() + 6
}

/// A corner of a plotting area.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corner {
    UpperLeft,
    UpperRight,
    LowerRight,
    LowerLeft,
}

pub const CORNERS: [Corner; 4] = [
    Corner::UpperLeft,
    Corner::UpperRight,
    Corner::LowerRight,
    Corner::LowerLeft,
];

impl Corner {
    fn upper(self) -> bool {
        matches!(self, Corner::UpperLeft | Corner::UpperRight)
    }

    fn left(self) -> bool {
        matches!(self, Corner::UpperLeft | Corner::LowerLeft)
    }

    /// A `w` × `h` box in this corner of `plot`, `gap` pixels in from its edges.
    pub fn place(self, plot: &Rect, w: u32, h: u32, gap: i32) -> Rect {
        let x = if self.left() {
            plot.x0 + gap
        } else {
            plot.x1 - gap - w as i32
        };
        let y = if self.upper() {
            plot.y0 + gap
        } else {
            plot.y1 - gap - h as i32
        };
        Rect::new(x, y, w, h)
    }
}

/// Room made for a box: one axis's range lengthened by `amount` (a fraction of it) on the
/// side of the box's corner.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stretch {
    pub corner: Corner,
    /// true: the y range; false: the x range.
    pub along_y: bool,
    pub amount: f64,
}

impl Stretch {
    /// `axes` with the range lengthened on the corner's side.
    pub fn apply(&self, axes: &Axes) -> Axes {
        let grow = |(lo, hi): (f64, f64), at_high: bool| {
            let d = self.amount * (hi - lo);
            if at_high {
                (lo, hi + d)
            } else {
                (lo - d, hi)
            }
        };
        let mut out = *axes;
        if self.along_y {
            out.y = grow(axes.y, self.corner.upper());
        } else {
            out.x = grow(axes.x, !self.corner.left());
        }
        out
    }
}

/// Where a box covering fractions (`bw`, `bh`) of the plotting area (its gap and a point's
/// radius included) goes so that none of `occupied` (unit coordinates, see `Axes::unit`) lies
/// under it: the corner, and the least lengthening of one range that clears it (0 where a
/// corner is already empty; corners tried upper left, upper right, lower right, lower left).
/// None when the box is as large as the area.
pub fn clear_corner(occupied: &[(f64, f64)], bw: f64, bh: f64) -> Option<Stretch> {
    if !(bw < 1.0 && bh < 1.0) {
        return None;
    }
    let mut best: Option<Stretch> = None;
    for corner in CORNERS {
        let in_columns = |u: f64| if corner.left() { u < bw } else { u > 1.0 - bw };
        let in_rows = |v: f64| if corner.upper() { v > 1.0 - bh } else { v < bh };
        // Lengthening y moves every point away from the box's rows (x unchanged); the
        // points in the box's columns decide how far: for an upper corner v/(1+e) < 1 − bh.
        let col: Vec<f64> = occupied
            .iter()
            .filter(|p| in_columns(p.0))
            .map(|p| p.1)
            .collect();
        let along_y = if corner.upper() {
            let top = col.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (top / (1.0 - bh) - 1.0).max(0.0)
        } else {
            let bottom = col.iter().copied().fold(f64::INFINITY, f64::min);
            ((bh - bottom) / (1.0 - bh)).max(0.0)
        };
        let row: Vec<f64> = occupied
            .iter()
            .filter(|p| in_rows(p.1))
            .map(|p| p.0)
            .collect();
        let along_x = if corner.left() {
            let first = row.iter().copied().fold(f64::INFINITY, f64::min);
            ((bw - first) / (1.0 - bw)).max(0.0)
        } else {
            let last = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (last / (1.0 - bw) - 1.0).max(0.0)
        };
        for (along_y, amount) in [(true, along_y), (false, along_x)] {
            // A hair more than the bound, so a point on it ends outside.
            let amount = if amount > 0.0 { amount + 1e-3 } else { 0.0 };
            if best.is_none_or(|b| amount < b.amount) {
                best = Some(Stretch {
                    corner,
                    along_y,
                    amount,
                });
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_empty_corner_is_chosen_without_stretching() {
        // Points everywhere but the lower-right quarter.
        let mut pts = Vec::new();
        for i in 0..20 {
            for j in 0..20 {
                let (u, v) = (i as f64 / 19.0, j as f64 / 19.0);
                if !(u > 0.5 && v < 0.5) {
                    pts.push((u, v));
                }
            }
        }
        let s = clear_corner(&pts, 0.4, 0.4).unwrap();
        assert_eq!((s.corner, s.amount), (Corner::LowerRight, 0.0));
    }

    #[test]
    fn a_full_area_is_stretched_just_enough() {
        // A uniform cloud: every corner is taken; the least room is the box's own fraction.
        let pts: Vec<(f64, f64)> = (0..400)
            .map(|k| ((k % 20) as f64 / 19.0, (k / 20) as f64 / 19.0))
            .collect();
        let s = clear_corner(&pts, 0.3, 0.4).unwrap();
        // Along x: (0.3 − 0)/(1 − 0.3) = 0.43 beats along y: 0.4/0.6 = 0.67.
        assert!(!s.along_y && (s.amount - 0.3 / 0.7).abs() < 2e-3, "{s:?}");
        let axes = Axes {
            plot: Rect::new(0, 0, 100, 100),
            x: (0.0, 1.0),
            y: (0.0, 1.0),
        };
        let stretched = s.apply(&axes);
        let under = pts.iter().filter(|&&p| {
            let (u, v) = stretched.unit(p);
            let cols = if s.corner.left() { u < 0.3 } else { u > 0.7 };
            let rows = if s.corner.upper() { v > 0.6 } else { v < 0.4 };
            cols && rows
        });
        assert_eq!(under.count(), 0);
    }

    #[test]
    fn the_pixel_map_is_where_plotters_draws() {
        use plotters::prelude::{ChartBuilder, IntoDrawingArea, SVGBackend};
        let mut svg = String::new();
        let root = SVGBackend::with_string(&mut svg, (400, 300)).into_drawing_area();
        let area = root.margin(10, 20, 30, 40);
        let chart = ChartBuilder::on(&area)
            .x_label_area_size(33)
            .y_label_area_size(47)
            .build_cartesian_2d(
                TickedAxis {
                    range: (-1.0, 3.0),
                    ticks: vec![0.0, 1.0],
                },
                TickedAxis {
                    range: (0.5, 0.9),
                    ticks: vec![0.6],
                },
            )
            .unwrap();
        let (px, py) = chart.plotting_area().get_pixel_range();
        assert_eq!((px.start, py.start, px.end, py.end), (77, 10, 360, 247));
        let axes = Axes {
            plot: Rect {
                x0: 30 + 47,
                y0: 10,
                x1: 400 - 40,
                y1: 300 - 20 - 33,
            },
            x: (-1.0, 3.0),
            y: (0.5, 0.9),
        };
        for p in [(-1.0, 0.5), (3.0, 0.9), (0.123, 0.777), (2.9, 0.51)] {
            assert_eq!(axes.pixel(p), chart.backend_coord(&p), "{p:?}");
        }
    }

    #[test]
    fn log_ticks_within_a_decade_are_round_and_do_not_collide() {
        // The inset of Fig. 4: I from 0.045 to 0.11 over 230 px at 12 px.
        let t = ticks((0.045f64.log10(), 0.11f64.log10()), true, 230, 12, true);
        let labels: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert!(labels.len() >= 2, "{labels:?}");
        for l in &labels {
            assert!(
                l.trim_start_matches("0.").trim_start_matches('0').len() <= 2,
                "{l}"
            );
        }
        let scale = 230.0 / (0.11f64.log10() - 0.045f64.log10());
        for w in t.windows(2) {
            let apart = (w[1].0 - w[0].0) * scale;
            assert!(
                apart >= 0.5 * (text_width(&w[0].1, 12) + text_width(&w[1].1, 12)) + TICK_GAP,
                "{labels:?}"
            );
        }
    }

    #[test]
    fn linear_ticks_are_round_multiples() {
        let t = ticks((0.7712, 0.8391), false, 880, 15, true);
        let labels: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        // 0.005 apart would fit the labels but make 13 ticks: 0.01 apart.
        assert_eq!(labels, ["0.78", "0.79", "0.8", "0.81", "0.82", "0.83"]);
        let decades = ticks((-3.0, 1.0), true, 880, 15, true);
        let labels: Vec<&str> = decades.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(labels[..4], ["0.001", "0.002", "0.005", "0.01"]);
    }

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
    fn long_text_wraps_at_spaces() {
        let lines = wrap("one two three four five six seven eight nine ten", 100, 10);
        assert!(lines.len() > 1);
        assert!(lines.iter().all(|l| l.chars().count() <= 17), "{lines:?}");
        assert_eq!(
            lines.join(" "),
            "one two three four five six seven eight nine ten"
        );
    }
}
