//! `grains render CKPT --out FILE.svg [--color speed|id|kind]`: a snapshot of the particles drawn
//! to scale (the paper's Fig. 1): mobile grains coloured, fixed disks and walls grey, the axes in
//! units of d and an arrow for the direction of gravity.

use crate::error::{CliError, CliResult};
use grains::domain::Wall;
use grains::World;
use plotters::prelude::*;
use std::path::Path;

fn err(e: impl std::fmt::Display) -> CliError {
    CliError::Failure(format!("render: {e}"))
}

/// A perceptually ordered blue → yellow ramp for t in [0, 1].
fn ramp(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    if t < 0.5 {
        let u = 2.0 * t;
        RGBColor(
            (68.0 + (33.0 - 68.0) * u) as u8,
            (1.0 + (145.0 - 1.0) * u) as u8,
            (84.0 + (140.0 - 84.0) * u) as u8,
        )
    } else {
        let u = 2.0 * t - 1.0;
        RGBColor(
            (33.0 + (253.0 - 33.0) * u) as u8,
            (145.0 + (231.0 - 145.0) * u) as u8,
            (140.0 + (37.0 - 140.0) * u) as u8,
        )
    }
}

pub fn render(world: &World, color: &str, out: &Path) -> CliResult<()> {
    if out.extension().and_then(|e| e.to_str()) != Some("svg") {
        return Err(CliError::BadInput(format!(
            "invalid --out = {}: allowed a .svg file",
            out.display()
        )));
    }
    let p = &world.particles;
    let length = world.domain.length;
    let (ymin, ymax) = p
        .bodies
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
            (a.min(q.pos.y - q.radius), b.max(q.pos.y + q.radius))
        });
    let (ymin, ymax) = (ymin.min(0.0) - 1.0, ymax + 1.0);
    let scale = (900.0 / length).min(900.0 / (ymax - ymin)).max(2.0);
    let (w, h) = (
        (length * scale) as u32 + 90,
        ((ymax - ymin) * scale) as u32 + 80,
    );
    let root = SVGBackend::new(out, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let speed_max = p.bodies[..p.n_mobile]
        .iter()
        .fold(1e-12f64, |m, b| m.max(b.vel.length()));
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{} at t = {:.2} (colour: {color}; max speed {speed_max:.3})",
                world.spec.kind.name(),
                world.time()
            ),
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..length, ymin..ymax)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x / d")
        .y_desc("y / d")
        .draw()
        .map_err(err)?;
    let px = |r: f64| ((r * scale).round() as i32).max(1);
    for k in 0..p.len() {
        let b = &p.bodies[k];
        let x = world.domain.wrap_x(b.pos.x);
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
            .map_err(err)?;
    }
    for wall in &world.domain.walls {
        match wall {
            Wall::Circle { center, radius } => {
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (center.x, center.y),
                        px(*radius),
                        RGBColor(80, 80, 80).filled(),
                    )))
                    .map_err(err)?;
            }
            Wall::Segment { a, b } => {
                for s in [-length, 0.0, length] {
                    chart
                        .draw_series(LineSeries::new(
                            vec![(a.x + s, a.y), (b.x + s, b.y)],
                            BLACK.stroke_width(3),
                        ))
                        .map_err(err)?;
                }
            }
            Wall::Line { point, .. } => {
                chart
                    .draw_series(LineSeries::new(
                        vec![(0.0, point.y), (length, point.y)],
                        BLACK.stroke_width(3),
                    ))
                    .map_err(err)?;
            }
        }
    }
    // Gravity arrow in the top-left corner, 4 d long.
    let g = world.gravity.normalize_or_zero();
    let start = (0.1 * length, ymax - 0.1 * (ymax - ymin));
    let end = (start.0 + 4.0 * g.x, start.1 + 4.0 * g.y);
    chart
        .draw_series(LineSeries::new(vec![start, end], RED.stroke_width(3)))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Circle::new(end, 4, RED.filled())))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Text::new(
            "g",
            (start.0 + 0.5, start.1 + 0.5),
            ("sans-serif", 14),
        )))
        .map_err(err)?;
    root.present().map_err(err)
}
