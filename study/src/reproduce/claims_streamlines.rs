//! The paper's two statements about the streamlines of the intruder flow (its Fig. 2b, θ =
//! 19.5°): "near the free surface [they] are straight lines as in the case of a uni-directional
//! shear flow" and "a two-dimensional flow is obtained with compression of the streamlines
//! above the intruder". Both are measured on streamlines traced through the case's mean
//! velocity (`streamlines`), from the column halfway between the intruder and its periodic
//! image; their errors are the delete-one-block jackknife's (the same lines traced through each
//! velocity field with one time block or replica left out).

use super::analysis::CaseResult;
use super::collapse::{against, jackknife_error, Comparison};
use super::streamlines::{End, Velocity};
use super::verdict::{Claim, Verdict};
use grains::cg::filters::surface_heights;

/// The case the paper's Fig. 2b shows.
pub const FIGURE_CASE: &str = "intruder-19.5";
/// Seed column: a quarter grain from the domain's edge, halfway between the intruder (x = L/2)
/// and its periodic image, where the flow is furthest from it (the figures' seeds too).
pub const SEED_X: f64 = 0.25;
/// Depths below the free surface of the lines "near the free surface" (d): below the surface
/// layer, whose density falls over its top ~2 d, and within the 10 d the paper's filter sets
/// apart as the surface region.
pub const SURFACE_DEPTHS: [f64; 4] = [4.0, 6.0, 8.0, 10.0];
/// Vertical excursion over one crossing of the period that still counts as a straight line:
/// half a grain, half the cell width.
pub const STRAIGHT: f64 = 0.5;
/// The band whose compression is measured: from the intruder's top height to one intruder
/// diameter above it, at the seed column.
pub const BAND_HEIGHT_IN_RADII: f64 = 2.0;
/// Step of the traced lines (d), as the figures'.
const STEP: f64 = 0.25;

/// One line near the free surface: its seed's depth below the surface, its largest vertical
/// departure from the seed height (d) and whether it crossed the whole period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceLine {
    pub depth: f64,
    pub excursion: f64,
    pub crossed: bool,
}

/// What the two claims read of one velocity field.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    pub lines: Vec<SurfaceLine>,
    /// The band's seed heights at the seed column and where its two lines pass straight above
    /// the intruder's centre (NaN where a line does not get there).
    pub band: (f64, f64),
    pub above: (f64, f64),
}

impl Shape {
    /// The band's width above the intruder over its width at the seed column (< 1: compressed).
    pub fn compression(&self) -> f64 {
        (self.above.1 - self.above.0) / (self.band.1 - self.band.0)
    }
}

/// The height at which `line` first reaches x = `at` (linear between steps), or NaN.
fn crossing(line: &[(f64, f64)], at: f64) -> f64 {
    line.windows(2)
        .find(|w| w[0].0 < at && w[1].0 >= at)
        .map_or(f64::NAN, |w| {
            let f = (at - w[0].0) / (w[1].0 - w[0].0);
            w[0].1 + f * (w[1].1 - w[0].1)
        })
}

/// The streamline measures of an intruder case's fields, or None for a case without an
/// intruder or without a free surface.
pub fn shape_of(c: &CaseResult) -> Option<Shape> {
    let i = c.spec.geometry.intruder()?;
    let grid = &c.fields.grid;
    let surfaces: Vec<f64> = surface_heights(&c.fields)
        .into_iter()
        .filter(|s| s.is_finite())
        .collect();
    if surfaces.is_empty() {
        return None;
    }
    // The lowest column's surface: every seed lies below the surface of every column.
    let surface = surfaces.iter().copied().fold(f64::INFINITY, f64::min);
    let velocity = Velocity::of(&c.fields);
    let field = velocity.on(grid);
    let budget = (2.0 * grid.period / STEP) as usize;
    let lines = SURFACE_DEPTHS
        .iter()
        .map(|&depth| {
            let y0 = surface - depth;
            let (line, end) = field.trace((SEED_X, y0), STEP, budget);
            let excursion = line.iter().map(|p| (p.1 - y0).abs()).fold(0.0, f64::max);
            SurfaceLine {
                depth,
                excursion,
                crossed: end == End::Period,
            }
        })
        .collect();
    let top = i.height + i.radius;
    let band = (top, top + BAND_HEIGHT_IN_RADII * i.radius);
    let above_of = |y0: f64| crossing(&field.trace((SEED_X, y0), STEP, budget).0, i.x);
    Some(Shape {
        lines,
        band,
        above: (above_of(band.0), above_of(band.1)),
    })
}

/// A measure with its jackknife error over the delete-one-block samples (NaN where a sample
/// lacks it or there are fewer than 2 samples).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measured {
    pub value: f64,
    pub error: f64,
}

fn measured(value: f64, samples: &[f64]) -> Measured {
    let error = if samples.iter().all(|s| s.is_finite()) {
        jackknife_error(samples)
    } else {
        f64::NAN
    };
    Measured { value, error }
}

/// The figure case's shape and its samples' (each with one block left out): the lines'
/// excursions and the band's compression, each with its jackknife error.
#[derive(Clone, Debug, PartialEq)]
pub struct Streamlines {
    pub shape: Shape,
    pub excursions: Vec<Measured>,
    pub compression: Measured,
}

pub fn measure(cases: &[CaseResult], held_out: &[Vec<CaseResult>]) -> Option<Streamlines> {
    let find = |cases: &[CaseResult]| {
        cases
            .iter()
            .find(|c| c.case.name == FIGURE_CASE && c.steady_blocks > 0)
            .and_then(shape_of)
    };
    let shape = find(cases)?;
    let samples: Vec<Option<Shape>> = held_out.iter().map(|h| find(h)).collect();
    let of = |f: &dyn Fn(&Shape) -> f64| -> Vec<f64> {
        samples
            .iter()
            .map(|s| s.as_ref().map_or(f64::NAN, f))
            .collect()
    };
    let excursions = (0..shape.lines.len())
        .map(|k| {
            measured(
                shape.lines[k].excursion,
                &of(&|s: &Shape| s.lines.get(k).map_or(f64::NAN, |l| l.excursion)),
            )
        })
        .collect();
    let compression = measured(shape.compression(), &of(&|s: &Shape| s.compression()));
    Some(Streamlines {
        shape,
        excursions,
        compression,
    })
}

fn not_measured() -> String {
    format!(
        "{FIGURE_CASE} is not analysed here: excluded (no cell kept), not steady, or without a \
         free surface"
    )
}

/// "Near the free surface the streamlines are straight lines": every line seeded
/// `SURFACE_DEPTHS` below the surface crosses the period with a vertical excursion below
/// `STRAIGHT` beyond 2σ agrees; one above it beyond 2σ disagrees.
pub fn straight_near_surface(s: Option<&Streamlines>) -> Claim {
    let claim = "near the free surface the intruder flow's streamlines are straight, as in \
                 simple shear (Fig. 2b)";
    let criterion = format!(
        "intruder 19.5°: streamlines seeded {} d below the free surface (its lowest column) at \
         the column halfway between the intruder and its periodic image, traced once across the \
         period: every one with its largest vertical excursion below {STRAIGHT} d beyond 2σ \
         agrees, any above it beyond 2σ disagrees (σ: delete-one-block jackknife)",
        SURFACE_DEPTHS.map(|d| format!("{d}")).join(", ")
    );
    let Some(s) = s else {
        return Claim {
            id: "streamlines_straight_surface",
            claim,
            criterion,
            verdict: Verdict::Undecided,
            evidence: not_measured(),
        };
    };
    let judged: Vec<Comparison> = s
        .shape
        .lines
        .iter()
        .zip(&s.excursions)
        .map(|(l, m)| match against(m.value, m.error, STRAIGHT) {
            // A line that ended before crossing is straight only as far as it went.
            Comparison::Below if !l.crossed => Comparison::Undecided,
            c => c,
        })
        .collect();
    let words: Vec<String> = s
        .shape
        .lines
        .iter()
        .zip(&s.excursions)
        .map(|(l, m)| {
            format!(
                "{} d below: {:.3} ± {:.3} d{}",
                l.depth,
                m.value,
                m.error,
                if l.crossed {
                    ""
                } else {
                    " (ended before crossing)"
                }
            )
        })
        .collect();
    Claim {
        id: "streamlines_straight_surface",
        claim,
        criterion,
        verdict: if judged.contains(&Comparison::Above) {
            Verdict::Disagrees
        } else if !judged.is_empty() && judged.iter().all(|c| *c == Comparison::Below) {
            Verdict::Agrees
        } else {
            Verdict::Undecided
        },
        evidence: format!("largest vertical excursion: {}", words.join("; ")),
    }
}

/// "Compression of the streamlines above the intruder": the band from the intruder's top height
/// to one diameter above it, seeded at the column halfway to its periodic image, is narrower
/// where it passes straight above the intruder's centre: width ratio below 1 beyond 2σ agrees,
/// above 1 beyond 2σ (the lines spread) disagrees.
pub fn compressed_above_intruder(s: Option<&Streamlines>) -> Claim {
    let claim = "the streamlines are compressed above the intruder (Fig. 2b)";
    let criterion = format!(
        "intruder 19.5°: two streamlines seeded at the intruder's top height and {BAND_HEIGHT_IN_RADII} \
         radii above it, at the column halfway between the intruder and its periodic image; \
         their separation straight above the intruder's centre over their separation at the \
         seeds below 1 beyond 2σ agrees, above 1 beyond 2σ disagrees (σ: delete-one-block \
         jackknife)"
    );
    let Some(s) = s else {
        return Claim {
            id: "streamlines_compressed",
            claim,
            criterion,
            verdict: Verdict::Undecided,
            evidence: not_measured(),
        };
    };
    let c = s.compression;
    Claim {
        id: "streamlines_compressed",
        claim,
        criterion,
        verdict: match against(c.value, c.error, 1.0) {
            Comparison::Below => Verdict::Agrees,
            Comparison::Above => Verdict::Disagrees,
            Comparison::Undecided => Verdict::Undecided,
        },
        evidence: format!(
            "lines seeded at y = {:.1} and {:.1} d pass above the intruder's centre at y = \
             {:.2} and {:.2} d: width ratio {:.3} ± {:.3}",
            s.shape.band.0, s.shape.band.1, s.shape.above.0, s.shape.above.1, c.value, c.error
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(excursions: &[(f64, f64, bool)], compression: (f64, f64)) -> Streamlines {
        Streamlines {
            shape: Shape {
                lines: excursions
                    .iter()
                    .zip(SURFACE_DEPTHS)
                    .map(|(&(excursion, _, crossed), depth)| SurfaceLine {
                        depth,
                        excursion,
                        crossed,
                    })
                    .collect(),
                band: (10.8, 20.8),
                above: (12.0, 12.0 + 10.0 * compression.0),
            },
            excursions: excursions
                .iter()
                .map(|&(value, error, _)| Measured { value, error })
                .collect(),
            compression: Measured {
                value: compression.0,
                error: compression.1,
            },
        }
    }

    #[test]
    fn claim_streamlines_straight_near_the_surface() {
        let v = |e: &[(f64, f64, bool)]| straight_near_surface(Some(&with(e, (0.8, 0.01)))).verdict;
        let flat = (0.05, 0.02, true);
        assert_eq!(v(&[flat; 4]), Verdict::Agrees);
        assert_eq!(v(&[flat, flat, (1.4, 0.1, true), flat]), Verdict::Disagrees);
        // 0.45 ± 0.05: within 2σ of the bar.
        assert_eq!(
            v(&[flat, (0.45, 0.05, true), flat, flat]),
            Verdict::Undecided
        );
        // Flat as far as it went, but it never crossed the period.
        assert_eq!(
            v(&[flat, flat, flat, (0.05, 0.02, false)]),
            Verdict::Undecided
        );
        // A sample that lost the line leaves no error.
        assert_eq!(
            v(&[flat, (0.05, f64::NAN, true), flat, flat]),
            Verdict::Undecided
        );
        assert_eq!(straight_near_surface(None).verdict, Verdict::Undecided);
    }

    #[test]
    fn claim_streamlines_compressed_above_the_intruder() {
        let v = |c: (f64, f64)| compressed_above_intruder(Some(&with(&[], c))).verdict;
        assert_eq!(v((0.7, 0.05)), Verdict::Agrees);
        assert_eq!(v((1.3, 0.05)), Verdict::Disagrees);
        assert_eq!(v((0.95, 0.05)), Verdict::Undecided);
        assert_eq!(v((f64::NAN, 0.05)), Verdict::Undecided);
        assert_eq!(compressed_above_intruder(None).verdict, Verdict::Undecided);
    }

    #[test]
    fn a_line_crossing_a_column_is_read_between_its_steps() {
        let line = [(0.0, 1.0), (1.0, 2.0), (2.0, 4.0)];
        assert!((crossing(&line, 1.5) - 3.0).abs() < 1e-12);
        assert!(crossing(&line, 3.0).is_nan());
    }
}
