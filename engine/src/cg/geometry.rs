//! Exact geometry for box-kernel coarse-graining: the area of a disk inside an axis-aligned
//! rectangle, and the split of a segment between the cells of a grid.

/// ∫ sqrt(r² − x²) dx, the antiderivative used for circle areas.
fn half_chord_integral(x: f64, r: f64) -> f64 {
    let x = x.clamp(-r, r);
    0.5 * (x * (r * r - x * x).max(0.0).sqrt() + r * r * libm::asin(x / r))
}

/// Exact area of the disk of radius `r` centred at the origin inside [x0, x1] × [y0, y1].
pub fn disk_rect_area(r: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let (a, b) = (x0.max(-r), x1.min(r));
    if a >= b || y0 >= r || y1 <= -r || y0 >= y1 {
        return 0.0;
    }
    // Break the x range where the circle crosses y0 or y1, so that on every piece the top is
    // either the circle or y1 and the bottom either the circle or y0.
    let mut cuts = [a, b, a, a, a, a];
    let mut n = 2;
    for y in [y0, y1] {
        if y.abs() < r {
            let c = (r * r - y * y).sqrt();
            for x in [-c, c] {
                if x > a && x < b {
                    cuts[n] = x;
                    n += 1;
                }
            }
        }
    }
    let cuts = &mut cuts[..n];
    cuts.sort_by(|p, q| p.partial_cmp(q).expect("finite"));
    let mut area = 0.0;
    for w in cuts.windows(2) {
        let (p, q) = (w[0], w[1]);
        if q <= p {
            continue;
        }
        let m = 0.5 * (p + q);
        let h = (r * r - m * m).max(0.0).sqrt();
        let top_is_circle = h < y1;
        let bottom_is_circle = -h > y0;
        let top = if top_is_circle { h } else { y1 };
        let bottom = if bottom_is_circle { -h } else { y0 };
        if top <= bottom {
            continue;
        }
        let chord = half_chord_integral(q, r) - half_chord_integral(p, r);
        let top_int = if top_is_circle { chord } else { y1 * (q - p) };
        let bottom_int = if bottom_is_circle {
            -chord
        } else {
            y0 * (q - p)
        };
        area += top_int - bottom_int;
    }
    area
}

/// Splits the segment a→b at every grid line `x0 + k dx` (if `dx` is finite) and `y0 + k dy`,
/// calling `f(midpoint, fraction of the length)` for each piece.
pub fn split_segment(
    a: (f64, f64),
    b: (f64, f64),
    grid: (f64, f64, f64, f64),
    mut f: impl FnMut((f64, f64), f64),
) {
    let (x0, dx, y0, dy) = grid;
    let mut ts = [0.0f64; 16];
    let mut n = 0;
    let add_crossings =
        |p: f64, q: f64, origin: f64, step: f64, ts: &mut [f64; 16], n: &mut usize| {
            if !step.is_finite() || p == q {
                return;
            }
            let (lo, hi) = if p < q { (p, q) } else { (q, p) };
            let mut k = libm::ceil((lo - origin) / step);
            loop {
                let line = origin + k * step;
                if line >= hi || *n >= ts.len() {
                    break;
                }
                if line > lo {
                    ts[*n] = (line - p) / (q - p);
                    *n += 1;
                }
                k += 1.0;
            }
        };
    add_crossings(a.0, b.0, x0, dx, &mut ts, &mut n);
    add_crossings(a.1, b.1, y0, dy, &mut ts, &mut n);
    let ts = &mut ts[..n];
    ts.sort_by(|p, q| p.partial_cmp(q).expect("finite"));
    let mut last = 0.0;
    for &t in ts.iter().chain(std::iter::once(&1.0)) {
        if t > last {
            let m = 0.5 * (last + t);
            f((a.0 + m * (b.0 - a.0), a.1 + m * (b.1 - a.1)), t - last);
            last = t;
        }
    }
}

/// The fraction of the segment a→b inside the rectangle [x0, x1] × [y0, y1] (bounds may be
/// infinite), by clipping its parameter range against each slab (Liang–Barsky).
pub fn segment_rect_fraction(a: (f64, f64), b: (f64, f64), x: (f64, f64), y: (f64, f64)) -> f64 {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q, (lo, hi)) in [(a.0, b.0, x), (a.1, b.1, y)] {
        let d = q - p;
        if d == 0.0 {
            if p < lo || p > hi {
                return 0.0;
            }
            continue;
        }
        let (s, e) = ((lo - p) / d, (hi - p) / d);
        t0 = t0.max(s.min(e));
        t1 = t1.min(s.max(e));
    }
    (t1 - t0).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn disk_areas_are_exact() {
        let r = 0.5;
        assert!((disk_rect_area(r, -1.0, 1.0, -1.0, 1.0) - PI * r * r).abs() < 1e-14);
        assert!((disk_rect_area(r, 0.0, 1.0, -1.0, 1.0) - 0.5 * PI * r * r).abs() < 1e-14);
        assert!((disk_rect_area(r, 0.0, 1.0, 0.0, 1.0) - 0.25 * PI * r * r).abs() < 1e-14);
        // A strip through the centre of half-width h: 2 (h sqrt(r²-h²) + r² asin(h/r)).
        let h = 0.2;
        let exact = 2.0 * (h * (r * r - h * h).sqrt() + r * r * libm::asin(h / r));
        assert!((disk_rect_area(r, -1.0, 1.0, -h, h) - exact).abs() < 1e-14);
        // Pieces of a grid add up to the whole disk.
        let mut total = 0.0;
        for i in -3..3 {
            for j in -3..3 {
                let (x, y) = (0.37 * i as f64 + 0.05, 0.37 * j as f64 - 0.11);
                total += disk_rect_area(r, x, x + 0.37, y, y + 0.37);
            }
        }
        assert!((total - PI * r * r).abs() < 1e-13, "{total}");
    }

    #[test]
    fn segment_fractions_add_up_and_fall_in_the_right_cells() {
        let mut pieces = Vec::new();
        split_segment((0.2, 0.1), (2.7, 1.4), (0.0, 1.0, 0.0, 1.0), |m, f| {
            pieces.push((m, f))
        });
        let total: f64 = pieces.iter().map(|p| p.1).sum();
        assert!((total - 1.0).abs() < 1e-14);
        for w in pieces.windows(2) {
            assert!(w[0].0 .0 <= w[1].0 .0);
        }
        // Crossings at x = 1, 2 and y = 1: four pieces.
        assert_eq!(pieces.len(), 4);
        // The pieces in each cell are the segment's clipped fractions.
        for (cx, cy) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (2.0, 1.0), (0.0, 1.0)] {
            let split: f64 = pieces
                .iter()
                .filter(|(m, _)| m.0.floor() == cx && m.1.floor() == cy)
                .map(|p| p.1)
                .sum();
            let clipped =
                segment_rect_fraction((0.2, 0.1), (2.7, 1.4), (cx, cx + 1.0), (cy, cy + 1.0));
            assert!(
                (split - clipped).abs() < 1e-14,
                "cell ({cx}, {cy}): {split} vs {clipped}"
            );
        }
        let slab = segment_rect_fraction(
            (0.0, 0.0),
            (0.0, 2.0),
            (f64::NEG_INFINITY, f64::INFINITY),
            (0.5, 1.0),
        );
        assert!((slab - 0.25).abs() < 1e-15);
    }
}
