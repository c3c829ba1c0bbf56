//! Figures as SVG and PNG from one drawing routine: each figure implements `Figure` (drawing on
//! any plotters backend), `save` writes both files. Text in the PNGs uses DejaVu Sans, embedded
//! in the binary, so a fresh machine without fonts draws the same labels.

pub mod chart;
pub mod layout;
pub mod map;
pub mod particles;
pub mod snapshot;

use crate::error::{CliError, CliResult};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

pub trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Any plotters error as text (the backends' error types differ).
pub fn e<T: std::fmt::Display>(x: T) -> String {
    x.to_string()
}

/// Registers the embedded font for plotters' text (every chart needs it, SVG ones too, for
/// text metrics). Called once at start-up and before every figure.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ] {
            let bytes = match style {
                FontStyle::Bold => dejavu::sans::bold(),
                FontStyle::Italic | FontStyle::Oblique => dejavu::sans::oblique(),
                FontStyle::Normal => dejavu::sans::regular(),
            };
            // The embedded font always parses; if it ever did not, text would be missing
            // from the PNGs only (the SVGs name the font family instead).
            let _ = plotters::style::register_font("sans-serif", style, bytes);
        }
    });
}

/// A font size at most `max` at which `text` fits in `width` pixels (about 0.53 em a glyph):
/// a one-line title whose height must not change (animation frames share one size).
pub fn fit_font(text: &str, width: u32, max: u32) -> u32 {
    max.min((1.9 * width as f64 / text.chars().count().max(1) as f64) as u32)
        .max(8)
}

/// Draws header lines (`layout::header_lines`) centred on `width` pixels from the top left
/// (`x`, `y`); returns the height used.
pub fn draw_header<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    lines: &[(String, u32)],
    (x, y): (i32, i32),
    width: u32,
) -> Result<u32, String> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let mut row = y + 4;
    for (line, size) in lines {
        root.draw(&Text::new(
            line.clone(),
            (x + width as i32 / 2, row),
            ("sans-serif", *size)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(e)?;
        row += *size as i32 + 5;
    }
    Ok(layout::header_height(lines))
}

/// Writes the figure to `path` (.svg or .png): drawn in memory, then written with
/// `files::write_atomic` (never through a link planted at the path).
pub fn save_as(fig: &impl Figure, path: &Path) -> CliResult<()> {
    register_font();
    let fail = |m: String| CliError::Failure(format!("{}: {m}", path.display()));
    let bytes = match path.extension().and_then(|x| x.to_str()) {
        Some("svg") => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, fig.size()).into_drawing_area();
                fig.draw(&root).map_err(fail)?;
                root.present().map_err(|x| fail(x.to_string()))?;
            }
            text.into_bytes()
        }
        Some("png") => {
            let (w, h) = fig.size();
            let mut rgb = vec![0u8; 3 * w as usize * h as usize];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                fig.draw(&root).map_err(fail)?;
                root.present().map_err(|x| fail(x.to_string()))?;
            }
            let image = image::RgbImage::from_raw(w, h, rgb)
                .ok_or_else(|| fail("the drawing buffer has the wrong size".into()))?;
            let mut png = std::io::Cursor::new(Vec::new());
            image
                .write_to(&mut png, image::ImageOutputFormat::Png)
                .map_err(|x| fail(x.to_string()))?;
            png.into_inner()
        }
        _ => {
            return Err(CliError::BadInput(format!(
                "invalid --out = {}: allowed a .svg or .png file",
                path.display()
            )))
        }
    };
    crate::files::write_atomic(path, &bytes)
}

/// Writes `base.svg` and `base.png`.
pub fn save(fig: &impl Figure, base: &Path) -> CliResult<Vec<PathBuf>> {
    // Not `with_extension`: names such as `fig1a-incline-19.5` hold a dot of their own.
    let out: Vec<PathBuf> = ["svg", "png"]
        .iter()
        .map(|x| PathBuf::from(format!("{}.{x}", base.display())))
        .collect();
    for p in &out {
        save_as(fig, p)?;
    }
    Ok(out)
}

/// A vertical colour bar filling `area`: the colour map from `lo` (bottom) to `hi` (top), with
/// its axis and label (every map and every coloured snapshot carries one).
pub fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    lo: f64,
    hi: f64,
    label: &str,
    colormap: &dyn Fn(f64) -> RGBColor,
) -> Result<(), String> {
    let (_, h) = area.dim_in_pixel();
    let ticks = layout::ticks((lo, hi), false, h.saturating_sub(120), 12, false);
    let mut cb = ChartBuilder::on(area)
        .margin_top(60)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(60)
        .build_cartesian_2d(
            layout::TickedAxis {
                range: (0.0, 1.0),
                ticks: Vec::new(),
            },
            layout::TickedAxis {
                range: (lo, hi),
                ticks: ticks.iter().map(|t| t.0).collect(),
            },
        )
        .map_err(e)?;
    // The bar first: its fill must not cover the tick labels beside it.
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let (a, b) = (
            lo + (hi - lo) * k as f64 / steps as f64,
            lo + (hi - lo) * (k + 1) as f64 / steps as f64,
        );
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colormap((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))
    .map_err(e)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_label_formatter(&|v| layout::tick(*v))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(e)?;
    Ok(())
}

/// A perceptually ordered blue → yellow ramp (viridis-like) for t in [0, 1].
pub fn ramp(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let stops = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let s = t * (stops.len() - 1) as f64;
    let k = (s as usize).min(stops.len() - 2);
    let u = s - k as f64;
    let (a, b) = (stops[k], stops[k + 1]);
    RGBColor(
        (a.0 + (b.0 - a.0) * u) as u8,
        (a.1 + (b.1 - a.1) * u) as u8,
        (a.2 + (b.2 - a.2) * u) as u8,
    )
}

/// Blue → white → red for t in [0, 1] (0.5 white): signed quantities such as ψ.
pub fn diverging(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.5
    };
    if t < 0.5 {
        let u = t / 0.5;
        RGBColor((40.0 + 215.0 * u) as u8, (80.0 + 175.0 * u) as u8, 255)
    } else {
        let u = (t - 0.5) / 0.5;
        RGBColor(255, (255.0 - 175.0 * u) as u8, (255.0 - 215.0 * u) as u8)
    }
}
