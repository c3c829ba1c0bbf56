//! Stagnant cells and the rheology data beside them. A cell inside the material (above the
//! base line, φ at least half the case's largest) is stagnant when even |V| + 2σ stays below
//! `STAGNANT_FRACTION` of its case's speed scale, the case's fastest such cell (the surface of
//! a layer, the orifice jet of a silo). A stagnant zone bounds the flowing material as a wall
//! does, so the cells whose centre lies within the paper's boundary distance of one (of its
//! square, as the boundary filter measures from a wall's surface) are left out of the rheology
//! data as the paper leaves out those within it of a wall (its boundary filter in spirit: the
//! same 5 d, no new number).

use grains::cg::fields::{Fields, F};
use grains::scene::SceneSpec;

/// The share of a case's speed scale below which a cell, with 2σ, is at rest.
pub const STAGNANT_FRACTION: f64 = 0.01;

/// A cell inside the material: its index, centre, speed |V| and the speed's error (from the
/// errors of V_x and V_y, √(σx² + σy²): an upper bound that stays finite at rest).
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedCell {
    pub cell: usize,
    pub x: f64,
    pub y: f64,
    pub speed: f64,
    pub error: f64,
}

/// The cells of `fields` inside the material: above the base line, φ at least half the
/// largest φ of the case.
pub fn speed_cells(fields: &Fields, spec: &SceneSpec) -> Vec<SpeedCell> {
    let g = &fields.grid;
    let nx = g.nx as usize;
    let base = spec.geometry.base_line();
    let phi_max = (0..g.cells())
        .map(|k| fields.get(k, F::Phi))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    (0..g.cells())
        .filter_map(|k| {
            let (x, y) = g.center((k % nx) as u32, (k / nx) as u32);
            let phi = fields.get(k, F::Phi);
            let (vx, vy) = (fields.get(k, F::Vx), fields.get(k, F::Vy));
            let (ex, ey) = (fields.err(k, F::Vx), fields.err(k, F::Vy));
            (y > base && phi.is_finite() && phi >= 0.5 * phi_max).then(|| SpeedCell {
                cell: k,
                x,
                y,
                speed: (vx * vx + vy * vy).sqrt(),
                error: (ex * ex + ey * ey).sqrt(),
            })
        })
        .collect()
}

/// The fastest cell's speed: the case's speed scale.
pub fn speed_scale(cells: &[SpeedCell]) -> f64 {
    cells
        .iter()
        .map(|c| c.speed)
        .filter(|s| s.is_finite())
        .fold(0.0, f64::max)
}

/// Whether a cell of speed ± error is at rest against the speed scale `scale`: |V| + 2σ below
/// `STAGNANT_FRACTION` of it.
pub fn at_rest(speed: f64, error: f64, scale: f64) -> bool {
    speed + 2.0 * error < STAGNANT_FRACTION * scale
}

/// Per cell of `fields`, whether its centre lies within `distance` of a stagnant cell of the
/// case (of the cell's square, not its centre: as the boundary filter measures from a wall's
/// surface; periodic in x); and how many cells are stagnant.
pub fn near_stagnant(fields: &Fields, spec: &SceneSpec, distance: f64) -> (Vec<bool>, usize) {
    let g = &fields.grid;
    let nx = g.nx as usize;
    let cells = speed_cells(fields, spec);
    let scale = speed_scale(&cells);
    let still: Vec<&SpeedCell> = cells
        .iter()
        .filter(|c| at_rest(c.speed, c.error, scale))
        .collect();
    let (half_w, half_h) = (0.5 * g.dx(), 0.5 * g.dy);
    let near = (0..g.cells())
        .map(|k| {
            let (x, y) = g.center((k % nx) as u32, (k / nx) as u32);
            still.iter().any(|s| {
                let dx = (x - s.x).abs();
                let dx = (dx.min(g.period - dx) - half_w).max(0.0);
                let dy = ((y - s.y).abs() - half_h).max(0.0);
                dx * dx + dy * dy < distance * distance
            })
        })
        .collect();
    (near, still.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains::cg::CgGrid;

    /// A 10 × 10 field of 1 d cells, φ = 0.8 everywhere, v_x = 1 except a stagnant block of
    /// cells with v_x = 0 (errors 0.001).
    fn field(still: &[usize]) -> Fields {
        let grid = CgGrid {
            period: 10.0,
            nx: 10,
            y0: 0.0,
            ny: 10,
            dy: 1.0,
        };
        let nf = grains::cg::fields::NF;
        let mut value = vec![0.0; 100 * nf];
        let mut error = vec![0.001; 100 * nf];
        for k in 0..100 {
            value[k * nf + F::Phi as usize] = 0.8;
            value[k * nf + F::Rho as usize] = 0.8;
            value[k * nf + F::Vx as usize] = if still.contains(&k) { 0.0 } else { 1.0 };
            error[k * nf + F::Vy as usize] = 0.001;
        }
        Fields {
            finite_blocks: vec![5; value.len()],
            grid,
            samples: 10,
            blocks: 5,
            value,
            error,
        }
    }

    #[test]
    fn cells_within_the_distance_of_a_stagnant_cell_are_near_it_periodically() {
        let spec = SceneSpec::builtin("silo").unwrap();
        // One still cell at column 0, row 5 (centre (0.5, 5.5)).
        let f = field(&[50]);
        // Its square spans x in [0, 1], y in [5, 6]: distances are from its edges, so at
        // 1.8 d a cell whose centre is 2 d from the still cell's centre (1.5 d from its edge)
        // is near it, as a cell 1.5 d from a wall is within 1.8 d of the wall.
        let (near, still) = near_stagnant(&f, &spec, 1.8);
        assert_eq!(still, 1);
        let at = |ix: usize, iy: usize| near[iy * 10 + ix];
        assert!(at(0, 5) && at(1, 5) && at(0, 6) && at(1, 6) && at(1, 4));
        assert!(at(2, 5) && at(0, 7) && at(0, 3), "1.5 d from an edge");
        // Across the periodic edge: column 8 (x = 8.5) is 1.5 d from the square's edge at
        // x = 0 (10), column 7 (7.5) 2.5 d.
        assert!(at(9, 5) && at(8, 5) && !at(7, 5));
        // 2.5 d from an edge is not within 1.8 d; nor is the diagonal (2.5, 7.5), 1.5 √2 ≈
        // 2.12 d from the corner (1, 6).
        assert!(!at(3, 5) && !at(0, 8) && !at(2, 7));
        // A flow without a still cell leaves everything.
        let (near, still) = near_stagnant(&field(&[]), &spec, 1.8);
        assert_eq!(still, 0);
        assert!(near.iter().all(|n| !n));
    }

    #[test]
    fn a_slow_cell_with_a_large_error_is_not_stagnant() {
        assert!(at_rest(0.002, 0.001, 1.0));
        assert!(!at_rest(0.002, 0.005, 1.0));
        assert!(!at_rest(0.02, 0.0, 1.0));
    }
}
