//! The paper's data filters: distance from boundaries (walls, the bumpy base, the intruder),
//! distance below the free surface, and a cap on relative errors.

use super::fields::{Fields, F};
use crate::scene::SceneSpec;
use glam::DVec2;

/// Height of the top of the bumpy base (base centres lie in [0, 0.3] d, radius 0.5 d).
pub use crate::scene::BASE_TOP;

/// Which of the paper's data filters to apply (None: that filter is off).
#[derive(Clone, Copy, Debug, Default)]
pub struct FilterOptions {
    /// Drop cells whose centre is closer than this to a boundary (paper: 5 d).
    pub boundary_distance: Option<f64>,
    /// Drop cells closer than this below the free surface (paper: 10 d).
    pub surface_distance: Option<f64>,
    /// Drop cells where the relative error of mu, phi, I or f exceeds this (paper: 0.015).
    pub max_relative_error: Option<f64>,
}

impl FilterOptions {
    /// The filters as Bhateja & Khakhar apply them: 5 d from boundaries, 10 d below the free
    /// surface, relative errors up to 0.015.
    pub const PAPER: FilterOptions = FilterOptions {
        boundary_distance: Some(5.0),
        surface_distance: Some(10.0),
        max_relative_error: Some(0.015),
    };
}

/// Distance from (x, y) to the nearest solid boundary of the scene.
pub fn boundary_distance(spec: &SceneSpec, x: f64, y: f64) -> f64 {
    let domain = spec.domain();
    let p = DVec2::new(x, y);
    let mut d = f64::INFINITY;
    for w in &domain.walls {
        for s in [-domain.length, 0.0, domain.length] {
            d = d.min(w.normal_and_distance(p + DVec2::new(s, 0.0)).1);
        }
    }
    // Distance above the base line, everywhere: the paper drops every point within 5 d of the
    // base (for the silo, over the orifice too, where the distance to the base *segment* alone
    // kept the fast, low-pressure cells of the opening and below it).
    d.min(y - spec.geometry.base_line())
}

/// The free surface per column: the highest cell centre whose φ is at least half the column's
/// largest φ (a free surface exists for the incline, intruder and silo tops); +∞ for an
/// empty column.
pub fn surface_heights(fields: &Fields) -> Vec<f64> {
    let g = &fields.grid;
    let (nx, ny) = (g.nx as usize, g.ny as usize);
    (0..nx)
        .map(|ix| {
            let phis: Vec<f64> = (0..ny).map(|iy| fields.get(iy * nx + ix, F::Phi)).collect();
            let max = phis
                .iter()
                .copied()
                .filter(|x| x.is_finite())
                .fold(0.0, f64::max);
            (0..ny)
                .rev()
                .find(|&iy| phis[iy] >= 0.5 * max)
                .map_or(f64::INFINITY, |iy| g.center(ix as u32, iy as u32).1)
        })
        .collect()
}

/// The region the rheology uses, without the error cap (the paper's Figs. S1 and S2 show it):
/// 5 d from every boundary, 10 d below the free surface, where there are grains.
pub fn rheology_region(fields: &Fields, spec: &SceneSpec) -> Vec<bool> {
    let opts = FilterOptions {
        max_relative_error: None,
        ..FilterOptions::PAPER
    };
    keep_mask(fields, spec, &opts)
}

/// For each cell, whether it passes the filters.
pub fn keep_mask(fields: &Fields, spec: &SceneSpec, opts: &FilterOptions) -> Vec<bool> {
    let g = &fields.grid;
    let nx = g.nx as usize;
    let surface = surface_heights(fields);
    (0..g.cells())
        .map(|c| {
            let (ix, iy) = ((c % nx) as u32, (c / nx) as u32);
            let (x, y) = g.center(ix, iy);
            if let Some(b) = opts.boundary_distance {
                if boundary_distance(spec, x, y) < b {
                    return false;
                }
            }
            if let Some(s) = opts.surface_distance {
                if surface[ix as usize] - y < s {
                    return false;
                }
            }
            if let Some(cap) = opts.max_relative_error {
                for f in [F::Mu, F::Phi, F::Inertial, F::Fluidity] {
                    let (v, e) = (fields.get(c, f), fields.err(c, f));
                    if !(v.is_finite() && e.is_finite() && (e / v).abs() <= cap) {
                        return false;
                    }
                }
            }
            fields.get(c, F::Rho) > 0.0
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_silo_cell_over_the_orifice_or_below_the_base_is_within_the_boundary_band() {
        let spec = SceneSpec::builtin("silo").unwrap();
        let s = spec.geometry.silo().unwrap();
        let centre = s.width / 2.0;
        // Over the middle of the orifice, 3 d above the base line: far from the segment's ends
        // for the big orifices, yet within 5 d of the base line.
        assert!(boundary_distance(&spec, centre, 3.0) < 5.0);
        // Below the base line (the grid starts at -2 d): negative distance, dropped.
        assert!(boundary_distance(&spec, centre, -1.0) < 0.0);
        // 8 d above the base, over the orifice: kept by the boundary filter.
        assert!(boundary_distance(&spec, centre, 8.0) >= 5.0);
    }

    /// A single column of 12 cells of 1 d: φ = 0.8 up to y = 6, 0.3 in the next cell, empty
    /// above; μ, I, f with 1 % errors except one cell at 3 %.
    fn column() -> Fields {
        let grid = crate::cg::CgGrid {
            period: 25.0,
            nx: 1,
            y0: 0.0,
            ny: 12,
            dy: 1.0,
        };
        let nf = crate::cg::fields::NF;
        let mut value = vec![0.0; 12 * nf];
        let mut error = vec![0.0; 12 * nf];
        for iy in 0..12 {
            let phi = match iy {
                0..=5 => 0.8,
                6 => 0.3,
                _ => 0.0,
            };
            let rho = phi;
            for (f, v) in [
                (F::Phi, phi),
                (F::Rho, rho),
                (F::Mu, 0.4),
                (F::Inertial, 0.1),
            ] {
                value[iy * nf + f as usize] = v;
                error[iy * nf + f as usize] = 0.01 * v;
            }
            value[iy * nf + F::Fluidity as usize] = 1.0;
            error[iy * nf + F::Fluidity as usize] = if iy == 3 { 0.03 } else { 0.01 };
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
    fn the_surface_is_the_highest_cell_at_half_the_columns_densest() {
        // 0.3 < 0.8 / 2: the cell at y = 6.5 is above the surface; y = 5.5 is the last below.
        assert_eq!(surface_heights(&column()), vec![5.5]);
    }

    #[test]
    fn each_filter_drops_what_it_names_and_only_that() {
        let spec = SceneSpec::builtin("incline").unwrap();
        let fields = column();
        let kept = |opts: FilterOptions| -> Vec<usize> {
            let mask = keep_mask(&fields, &spec, &opts);
            (0..mask.len()).filter(|&c| mask[c]).collect()
        };
        // No filter: every cell with grains (the empty ones above the layer go).
        assert_eq!(kept(FilterOptions::default()), (0..7).collect::<Vec<_>>());
        // 2 d below the surface at 5.5: centres up to 3.5.
        let surface = FilterOptions {
            surface_distance: Some(2.0),
            ..FilterOptions::default()
        };
        assert_eq!(kept(surface), vec![0, 1, 2, 3]);
        // 2 d above the bumpy base's top (0.8): centres from 2.8.
        let base = FilterOptions {
            boundary_distance: Some(2.0),
            ..FilterOptions::default()
        };
        assert_eq!(kept(base), vec![3, 4, 5, 6]);
        // A 2 % error cap drops the 3 % cell (and the empty cells, whose errors are 0/0).
        let capped = FilterOptions {
            max_relative_error: Some(0.02),
            ..FilterOptions::default()
        };
        assert_eq!(kept(capped), vec![0, 1, 2, 4, 5, 6]);
    }
}
