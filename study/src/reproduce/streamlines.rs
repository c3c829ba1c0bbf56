//! Streamlines of a coarse-grained velocity field: bilinear interpolation between cell
//! centres (periodic in x) over the neighbours that have a value, midpoint (RK2) steps of
//! fixed length along the unit direction. A line ends only for a reason it reports (`End`):
//! the edge of the material (most of the interpolation weight on cells without grains: a
//! wall, a body, the free surface), the grid's edge, a stagnation point (a velocity zero
//! within 2σ of its block error), one full crossing of the periodic domain (it would retrace
//! itself), or its step budget.

use grains::cg::fields::{Fields, F};
use grains::cg::CgGrid;
use grains::scene::Geometry;

/// Why a streamline ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum End {
    /// A neighbouring cell holds no grains: a wall, a fixed body or the free surface.
    Material,
    /// The band of cell centres ends: the floor or the top of the grid.
    GridEdge,
    /// The velocity is zero within 2σ of its error.
    Stagnation,
    /// It went once across the periodic domain: further on it would retrace itself.
    Period,
    /// Its step budget ran out (a line circling in a closed loop).
    Budget,
}

impl End {
    pub fn describe(self) -> &'static str {
        match self {
            End::Material => {
                "at the edge of the material (a wall, the intruder or the free surface)"
            }
            End::GridEdge => "at the edge of the grid",
            End::Stagnation => "at a stagnation point (velocity zero within 2σ)",
            End::Period => "after one crossing of the periodic domain",
            End::Budget => "at the step budget",
        }
    }
}

/// How a set of streamlines ends, for a caption: "Streamlines end: 7 after one crossing of the
/// periodic domain, 2 at the edge of the material (…)."
pub fn describe_ends(ends: &[End]) -> String {
    let mut kinds: Vec<End> = ends.to_vec();
    kinds.sort();
    kinds.dedup();
    let parts: Vec<String> = kinds
        .iter()
        .map(|k| {
            format!(
                "{} {}",
                ends.iter().filter(|e| *e == k).count(),
                k.describe()
            )
        })
        .collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!("Streamlines end: {}.", parts.join(", "))
    }
}

/// `value` of each cell with grains, NaN elsewhere (the maps and the streamlines show only
/// where there is material).
pub fn with_mass(fields: &Fields, value: impl Fn(usize) -> f64) -> Vec<f64> {
    (0..fields.grid.cells())
        .map(|i| {
            if fields.get(i, F::Rho) > 0.0 {
                value(i)
            } else {
                f64::NAN
            }
        })
        .collect()
}

/// A case's mean velocity and its block errors in the cells with grains (NaN elsewhere: a line
/// that reaches them has reached the edge of the material).
pub struct Velocity {
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    pub vx_err: Vec<f64>,
    pub vy_err: Vec<f64>,
}

impl Velocity {
    pub fn of(fields: &Fields) -> Velocity {
        let of = |f: F| with_mass(fields, |i| fields.get(i, f));
        let err = |f: F| with_mass(fields, |i| fields.err(i, f));
        Velocity {
            vx: of(F::Vx),
            vy: of(F::Vy),
            vx_err: err(F::Vx),
            vy_err: err(F::Vy),
        }
    }

    /// The field to trace on `grid` (the grid the velocity was measured on).
    pub fn on<'a>(&'a self, grid: &'a CgGrid) -> VelocityGrid<'a> {
        VelocityGrid {
            grid,
            vx: &self.vx,
            vy: &self.vy,
            vx_err: &self.vx_err,
            vy_err: &self.vy_err,
        }
    }
}

pub struct VelocityGrid<'a> {
    pub grid: &'a CgGrid,
    pub vx: &'a [f64],
    pub vy: &'a [f64],
    /// The block errors of vx and vy (NaN where unmeasured: counted as 0).
    pub vx_err: &'a [f64],
    pub vy_err: &'a [f64],
}

/// A velocity and its error, interpolated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub vx: f64,
    pub vy: f64,
    /// |(σ_vx, σ_vy)|.
    pub error: f64,
}

impl VelocityGrid<'_> {
    /// Velocity at (x, y), interpolated over the neighbouring cells that hold a value (their
    /// weights renormalised); or why there is none: y outside the band of cell centres
    /// (`GridEdge`), half or more of the weight on cells without a value (`Material`: the
    /// line has reached the edge of the cells with grains).
    pub fn at(&self, x: f64, y: f64) -> Result<Sample, End> {
        let g = self.grid;
        let (nx, ny) = (g.nx as i64, g.ny as i64);
        let fx = x / g.dx() - 0.5;
        let fy = (y - g.y0) / g.dy - 0.5;
        let (ix, iy) = (libm::floor(fx), libm::floor(fy));
        let (u, v) = (fx - ix, fy - iy);
        let (ix, iy) = (ix as i64, iy as i64);
        if iy < 0 || iy + 1 >= ny {
            return Err(End::GridEdge);
        }
        let idx = |i: i64, j: i64| (j * nx + i.rem_euclid(nx)) as usize;
        let (mut weight, mut vx, mut vy, mut ex, mut ey) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (i, j, w) in [
            (ix, iy, (1.0 - u) * (1.0 - v)),
            (ix + 1, iy, u * (1.0 - v)),
            (ix, iy + 1, (1.0 - u) * v),
            (ix + 1, iy + 1, u * v),
        ] {
            let c = idx(i, j);
            let (a, b) = (self.vx[c], self.vy[c]);
            if !(a.is_finite() && b.is_finite()) {
                continue;
            }
            let err = |e: f64| if e.is_finite() { e } else { 0.0 };
            weight += w;
            vx += w * a;
            vy += w * b;
            ex += w * err(self.vx_err[c]);
            ey += w * err(self.vy_err[c]);
        }
        if weight < 0.5 {
            return Err(End::Material);
        }
        Ok(Sample {
            vx: vx / weight,
            vy: vy / weight,
            error: libm::hypot(ex, ey) / weight,
        })
    }

    /// The streamline from `seed` in steps of length `h` (in d), at most `max_steps`, and
    /// why it ends. It ends at a stagnation point, where the speed is at most twice its
    /// error (or zero), and after one crossing of the periodic domain: its x has moved a
    /// period from the seed.
    pub fn trace(&self, seed: (f64, f64), h: f64, max_steps: usize) -> (Vec<(f64, f64)>, End) {
        let mut line = vec![seed];
        let (mut x, mut y) = seed;
        let dir = |p: (f64, f64)| -> Result<(f64, f64), End> {
            let v = self.at(p.0, p.1)?;
            let s = libm::hypot(v.vx, v.vy);
            if s > 2.0 * v.error && s > 0.0 {
                Ok((v.vx / s, v.vy / s))
            } else {
                Err(End::Stagnation)
            }
        };
        let period = self.grid.period;
        for _ in 0..max_steps {
            let step = dir((x, y)).and_then(|d1| {
                let mid = (x + 0.5 * h * d1.0, y + 0.5 * h * d1.1);
                dir(mid)
            });
            let d2 = match step {
                Ok(d) => d,
                Err(end) => return (line, end),
            };
            let next = (x + h * d2.0, y + h * d2.1);
            if (next.0 - seed.0).abs() >= period {
                // Stop on the seed's column, one period on.
                let f = (period - (x - seed.0).abs()) / (next.0 - x).abs();
                line.push((x + f * (next.0 - x), y + f * (next.1 - y)));
                return (line, End::Period);
            }
            (x, y) = next;
            line.push((x, y));
        }
        (line, End::Budget)
    }
}

/// The rows a case's maps show and the streamlines' seeds: the silo from its floor to just
/// above the fill, seeded along a line 6 d under the fill's top, every 3 d; an incline or
/// intruder layer up to 20 d, seeded up the left edge every 1.5 d.
pub fn seeds(geometry: &Geometry, grid: &CgGrid) -> ((f64, f64), Vec<(f64, f64)>) {
    match geometry {
        Geometry::Silo(s) => {
            let top = s.fill_height;
            let seeds = (0..)
                .map(|j| 1.5 + 3.0 * j as f64)
                .take_while(|x| *x < grid.period)
                .map(|x| (x, top - 6.0))
                .collect();
            ((grid.y0, top + 2.0), seeds)
        }
        _ => {
            let seeds = (0..)
                .map(|j| 1.0 + 1.5 * j as f64)
                .take_while(|y| *y < 20.0)
                .map(|y| (0.25, y))
                .collect();
            (
                (0.0, 20.0_f64.min(grid.y0 + grid.ny as f64 * grid.dy)),
                seeds,
            )
        }
    }
}

/// Streamlines of `field` from each seed, in steps of 0.25 d, each with why it ends; the
/// budget is twice the domain's width plus height in length (a line that goes round a closed
/// loop).
pub fn trace_all(field: &VelocityGrid, seeds: &[(f64, f64)]) -> Vec<(Vec<(f64, f64)>, End)> {
    let g = field.grid;
    let budget = (2.0 * (g.period + g.ny as f64 * g.dy) / 0.25) as usize;
    seeds
        .iter()
        .map(|s| field.trace(*s, 0.25, budget))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_shear_gives_straight_horizontal_lines() {
        let grid = CgGrid {
            period: 10.0,
            nx: 10,
            y0: 0.0,
            ny: 10,
            dy: 1.0,
        };
        let vx: Vec<f64> = (0..100).map(|c| 1.0 + (c / 10) as f64).collect();
        let vy = vec![0.0; 100];
        let field = VelocityGrid {
            grid: &grid,
            vx: &vx,
            vy: &vy,
            vx_err: &vy,
            vy_err: &vy,
        };
        let (line, end) = field.trace((0.3, 4.2), 0.25, 30);
        assert_eq!((line.len(), end), (31, End::Budget));
        assert!(line.iter().all(|p| (p.1 - 4.2).abs() < 1e-12));
        assert!((line[30].0 - 7.8).abs() < 1e-9);
        // With budget to spare it goes once across the period and stops on its column.
        let (line, end) = field.trace((0.3, 4.2), 0.25, 1000);
        assert_eq!(end, End::Period);
        assert!(
            (line.last().unwrap().0 - 10.3).abs() < 1e-9,
            "ten d along x, across the periodic edge: {:?}",
            line.last()
        );
    }

    fn grid() -> CgGrid {
        CgGrid {
            period: 10.0,
            nx: 10,
            y0: 0.0,
            ny: 10,
            dy: 1.0,
        }
    }

    #[test]
    fn a_line_says_where_it_ends() {
        let g = grid();
        let zero = vec![0.0; 100];
        // Flow straight down onto a row without grains (a wall filling y < 3).
        let mut vx = vec![0.0; 100];
        let mut vy = vec![-1.0; 100];
        for c in 0..30 {
            vx[c] = f64::NAN;
            vy[c] = f64::NAN;
        }
        let field = VelocityGrid {
            grid: &g,
            vx: &vx,
            vy: &vy,
            vx_err: &zero,
            vy_err: &zero,
        };
        let (line, end) = field.trace((5.0, 8.0), 0.25, 1000);
        assert_eq!(end, End::Material);
        let last = line.last().unwrap().1;
        assert!(
            (3.0..3.25).contains(&last),
            "stops at the wall's face, within a step: {last}"
        );
        // Flow up and out of the grid.
        let up = vec![1.0; 100];
        let field = VelocityGrid {
            grid: &g,
            vx: &zero,
            vy: &up,
            vx_err: &zero,
            vy_err: &zero,
        };
        let (line, end) = field.trace((5.0, 2.0), 0.25, 1000);
        assert_eq!(end, End::GridEdge);
        assert!(line.last().unwrap().1 > 9.0);
        // A speed falling to zero at x = 8.5 (0.0625 at 7.5) with an error of 0.01: the line
        // stops where the speed is 2σ = 0.02, at x = 8.5 − 0.32, within half a step.
        let vx: Vec<f64> = (0..100)
            .map(|c| (8.0 - (c % 10) as f64 - 0.5).max(0.0) / 8.0)
            .collect();
        let err = vec![0.01; 100];
        let field = VelocityGrid {
            grid: &g,
            vx: &vx,
            vy: &zero,
            vx_err: &err,
            vy_err: &zero,
        };
        let (line, end) = field.trace((1.0, 5.0), 0.25, 1000);
        assert_eq!(end, End::Stagnation);
        let last = line.last().unwrap().0;
        assert!((8.18 - 0.125..8.18 + 0.125).contains(&last), "{last}");
        assert_eq!(
            describe_ends(&[End::Period, End::Material, End::Period]),
            "Streamlines end: 1 at the edge of the material (a wall, the intruder or the free \
             surface), 2 after one crossing of the periodic domain."
        );
    }
}
