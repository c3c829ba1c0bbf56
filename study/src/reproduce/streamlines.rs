//! Streamlines of a coarse-grained velocity field: bilinear interpolation between cell
//! centres (periodic in x), midpoint (RK2) steps of fixed length along the unit direction,
//! stopping where the field is undefined, the flow stagnates or the line leaves the grid.

use grains::cg::CgGrid;
use grains::scene::Geometry;

pub struct VelocityGrid<'a> {
    pub grid: &'a CgGrid,
    pub vx: &'a [f64],
    pub vy: &'a [f64],
}

impl VelocityGrid<'_> {
    /// Velocity at (x, y), or None where a neighbouring cell is undefined or y is outside
    /// the band of cell centres.
    pub fn at(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let g = self.grid;
        let (nx, ny) = (g.nx as i64, g.ny as i64);
        let fx = x / g.dx() - 0.5;
        let fy = (y - g.y0) / g.dy - 0.5;
        let (ix, iy) = (libm::floor(fx), libm::floor(fy));
        let (u, v) = (fx - ix, fy - iy);
        let (ix, iy) = (ix as i64, iy as i64);
        if iy < 0 || iy + 1 >= ny {
            return None;
        }
        let idx = |i: i64, j: i64| (j * nx + i.rem_euclid(nx)) as usize;
        let mut out = (0.0, 0.0);
        for (i, j, w) in [
            (ix, iy, (1.0 - u) * (1.0 - v)),
            (ix + 1, iy, u * (1.0 - v)),
            (ix, iy + 1, (1.0 - u) * v),
            (ix + 1, iy + 1, u * v),
        ] {
            let (a, b) = (self.vx[idx(i, j)], self.vy[idx(i, j)]);
            if !(a.is_finite() && b.is_finite()) {
                return None;
            }
            out.0 += w * a;
            out.1 += w * b;
        }
        Some(out)
    }

    /// The streamline from `seed`, at most `max_steps` steps of length `h` (in d).
    pub fn trace(
        &self,
        seed: (f64, f64),
        h: f64,
        max_steps: usize,
        min_speed: f64,
    ) -> Vec<(f64, f64)> {
        let mut line = vec![seed];
        let (mut x, mut y) = seed;
        let dir = |p: (f64, f64)| -> Option<(f64, f64)> {
            let (a, b) = self.at(p.0, p.1)?;
            let s = libm::sqrt(a * a + b * b);
            (s > min_speed).then(|| (a / s, b / s))
        };
        for _ in 0..max_steps {
            let Some(d1) = dir((x, y)) else { break };
            let mid = (x + 0.5 * h * d1.0, y + 0.5 * h * d1.1);
            let Some(d2) = dir(mid) else { break };
            x += h * d2.0;
            y += h * d2.1;
            line.push((x, y));
        }
        line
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

/// Streamlines of (vx, vy) from each seed, in steps of 0.25 d; lines end where the flow
/// stagnates: below 2 % of the median speed.
pub fn trace_all(
    grid: &CgGrid,
    vx: &[f64],
    vy: &[f64],
    seeds: &[(f64, f64)],
) -> Vec<Vec<(f64, f64)>> {
    let field = VelocityGrid { grid, vx, vy };
    let mut speeds: Vec<f64> = vx
        .iter()
        .zip(vy)
        .map(|(a, b)| libm::hypot(*a, *b))
        .filter(|s| s.is_finite())
        .collect();
    speeds.sort_by(f64::total_cmp);
    let stagnant = 0.02 * speeds.get(speeds.len() / 2).copied().unwrap_or(0.0);
    seeds
        .iter()
        .map(|s| field.trace(*s, 0.25, 2 * (grid.period as usize + 80) * 4, stagnant))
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
        };
        let line = field.trace((0.3, 4.2), 0.25, 40, 1e-6);
        assert_eq!(line.len(), 41);
        assert!(line.iter().all(|p| (p.1 - 4.2).abs() < 1e-12));
        assert!(
            (line[40].0 - 10.3).abs() < 1e-9,
            "ten d along x, across the periodic edge"
        );
    }
}
