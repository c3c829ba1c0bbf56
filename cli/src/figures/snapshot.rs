//! Fig. 1: a snapshot of the particles drawn to scale: mobile grains coloured (by speed, id or
//! kind), fixed disks and walls grey, the axes in units of d and an arrow for gravity.

use super::{e, ramp, Figure};
use grains::domain::Wall;
use grains::{SceneKind, World};
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct Snapshot<'a> {
    pub world: &'a World,
    /// The scene the world is of (named in the caption).
    pub scene: SceneKind,
    /// speed | id | kind
    pub color: String,
    /// Appended to the caption (e.g. the profile).
    pub note: String,
    /// A fixed y range and colour scale (animation frames); None: fitted to this state.
    pub view: Option<View>,
}

/// What keeps the frames of an animation comparable: one size (the y range; x is the period)
/// and one colour scale for the whole series.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct View {
    pub y_min: f64,
    pub y_max: f64,
    /// The speed at the top of the colour ramp (faster grains take the top colour).
    pub speed_max: f64,
}

impl View {
    /// A view for a series that starts at `world`: its y extent with 10 % headroom above, and
    /// `speed_max` if given, else the state's largest speed rounded up to 1, 2 or 5 × 10^k
    /// (at least 1 √(gd)).
    pub fn starting_at(world: &World, speed_max: Option<f64>) -> View {
        let (y_min, y_max) = extent(world);
        let fastest = max_speed(world);
        View {
            y_min,
            y_max: y_max + 0.1 * (y_max - y_min),
            speed_max: speed_max.unwrap_or_else(|| round_up_125(fastest.max(1.0))),
        }
    }
}

/// The smallest 1, 2 or 5 × 10^k at or above x > 0.
fn round_up_125(x: f64) -> f64 {
    let decade = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|v| *v >= x * (1.0 - 1e-12))
        .unwrap_or(10.0 * decade)
}

/// The y range the grains occupy, with a margin of 1 d (and y = 0 always in view).
fn extent(world: &World) -> (f64, f64) {
    let (lo, hi) = world.particles().y_extent();
    (lo.min(0.0) - 1.0, hi + 1.0)
}

fn max_speed(world: &World) -> f64 {
    let p = &world.particles();
    p.bodies[..p.n_mobile]
        .iter()
        .fold(1e-12f64, |m, b| m.max(b.vel.length()))
}

/// Width of the colour bar strip on the right of a speed-coloured snapshot.
const BAR: u32 = 110;

pub const COLORS: [&str; 3] = ["speed", "id", "kind"];

impl Snapshot<'_> {
    /// (scale in pixels per d, y range)
    fn layout(&self) -> (f64, f64, f64) {
        let length = self.world.domain().length;
        let (ymin, ymax) = match &self.view {
            Some(v) => (v.y_min, v.y_max),
            None => extent(self.world),
        };
        let scale = (900.0 / length).min(900.0 / (ymax - ymin)).max(2.0);
        (scale, ymin, ymax)
    }

    fn has_bar(&self) -> bool {
        self.color == "speed"
    }
}

impl Figure for Snapshot<'_> {
    fn size(&self) -> (u32, u32) {
        let (scale, ymin, ymax) = self.layout();
        let bar = if self.has_bar() { BAR } else { 0 };
        (
            (self.world.domain().length * scale) as u32 + 90 + bar,
            ((ymax - ymin) * scale) as u32 + 80,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(e)?;
        let (scale, ymin, ymax) = self.layout();
        let color = self.color.as_str();
        let p = &self.world.particles();
        let length = self.world.domain().length;
        let fastest = max_speed(self.world);
        let speed_max = self.view.map_or(fastest, |v| v.speed_max);
        let root = if self.has_bar() {
            let (w, _) = root.dim_in_pixel();
            let (left, bar) = root.split_horizontally(w - BAR);
            super::colour_bar(&bar, 0.0, speed_max, "speed / √(gd)", &ramp)?;
            left
        } else {
            root.clone()
        };
        let root = &root;
        let title = format!(
            "{} at t = {:.2} (colour: {color}; max speed {fastest:.3} √(gd)){}",
            self.scene.name(),
            self.world.time(),
            self.note
        );
        let size = super::fit_font(&title, root.dim_in_pixel().0, 16);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", size))
            .margin(10)
            .x_label_area_size(42)
            .y_label_area_size(48)
            .build_cartesian_2d(0.0..length, ymin..ymax)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x / d")
            .y_desc("y / d")
            .x_label_formatter(&|v| super::layout::tick(*v))
            .y_label_formatter(&|v| super::layout::tick(*v))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 15))
            .draw()
            .map_err(e)?;
        let px = |r: f64| ((r * scale).round() as i32).max(1);
        for k in 0..p.len() {
            let b = &p.bodies[k];
            let x = self.world.domain().wrap_x(b.pos.x);
            let fill = if p.is_fixed(k) {
                RGBColor(120, 120, 120)
            } else {
                match color {
                    "id" => ramp((p.ids[k] as f64 * 0.618_033_988_75).fract()),
                    "kind" => RGBColor(70, 130, 180),
                    _ => ramp(b.vel.length() / speed_max),
                }
            };
            chart
                .draw_series(std::iter::once(Circle::new(
                    (x, b.pos.y),
                    px(b.radius),
                    fill.filled(),
                )))
                .map_err(e)?;
        }
        for wall in &self.world.domain().walls {
            match wall {
                Wall::Circle { center, radius } => {
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            (center.x, center.y),
                            px(*radius),
                            RGBColor(80, 80, 80).filled(),
                        )))
                        .map_err(e)?;
                }
                Wall::Segment { a, b } => {
                    for s in [-length, 0.0, length] {
                        chart
                            .draw_series(LineSeries::new(
                                vec![(a.x + s, a.y), (b.x + s, b.y)],
                                BLACK.stroke_width(3),
                            ))
                            .map_err(e)?;
                    }
                }
                Wall::Line { point, .. } => {
                    chart
                        .draw_series(LineSeries::new(
                            vec![(0.0, point.y), (length, point.y)],
                            BLACK.stroke_width(3),
                        ))
                        .map_err(e)?;
                }
            }
        }
        // Gravity arrow in the top-left corner, 4 d long.
        let g = self.world.gravity().normalize_or_zero();
        let start = (0.1 * length, ymax - 0.1 * (ymax - ymin));
        let end = (start.0 + 4.0 * g.x, start.1 + 4.0 * g.y);
        chart
            .draw_series(LineSeries::new(vec![start, end], RED.stroke_width(3)))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(Circle::new(end, 4, RED.filled())))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(Text::new(
                "g",
                (start.0 + 0.5, start.1 + 0.5),
                ("sans-serif", 14),
            )))
            .map_err(e)?;
        Ok(())
    }
}
