//! One snapshot spread onto the grid's nodes (cell centres) with a kernel other than the box
//! of the cells: the Gaussian or Lucy kernel (`kernel`), or the box of side w on a grid k = w / s
//! times finer. Per node c, grain i adds with weight `w_ic` = φ(r_c − r_i) × cell area (the
//! box: its exact area inside the node's w × w window over its area, over k² so that the
//! overlapping windows count each grain once), and a contact adds with the weight
//! ∫₀¹ φ(r_c − r_j − t r_ij) dt × cell area (the box: the fraction of the branch inside the
//! window, over k²). On a single column (a layer's 1D grid) the kernel is 1D in y and the
//! window spans the period. x is periodic over the grid's period; nodes outside the rows get
//! nothing (the grid covers the grains with 5 d to spare).

use super::geometry::{disk_rect_area, segment_rect_fraction};
use super::grid::{CgGrid, MIN_CELL};
use super::kernel::{Dim, Kernel, KernelShape};
use super::sums::{add_contact, add_point, each_contact, SUMS};
use crate::error::EngineError;
use crate::world::World;

/// Refuses a spacing `s` (the grid's row height) that `kernel` cannot use: outside
/// `MIN_CELL` ≤ s ≤ w, or for the box one that does not divide w a whole number of times
/// (the windows must tile the plane an equal number of times to conserve mass). `what`
/// prefixes the field.
pub fn validate_spacing(kernel: &Kernel, s: f64, what: &str) -> Result<(), EngineError> {
    kernel.validate(what)?;
    let w = kernel.width;
    if !(s.is_finite() && s >= MIN_CELL && s <= w) {
        return Err(EngineError::input(
            &format!("{what}spacing"),
            s,
            &format!("{MIN_CELL} <= spacing <= w = {w} d"),
        ));
    }
    if kernel.shape == KernelShape::Box {
        let k = libm::round(w / s);
        if (k * s - w).abs() > 1e-9 * w {
            return Err(EngineError::input(
                &format!("{what}spacing"),
                s,
                &format!(
                    "w / k for a whole k with the box kernel (w = {w} d: {w}, {}, {}, …)",
                    w / 2.0,
                    w / 3.0
                ),
            ));
        }
    }
    Ok(())
}

/// The node columns (unwrapped: the cell is `ix mod nx`) and rows whose centres lie within
/// `reach` of [lo, hi] in x and y: each as (ix, iy, cell, centre x, centre y). A single column
/// gives its one node, centred on the period.
fn nodes(
    grid: &CgGrid,
    x: (f64, f64),
    y: (f64, f64),
    reach: (f64, f64),
    mut f: impl FnMut(usize, f64, f64),
) {
    let (dx, dy, nx) = (grid.dx(), grid.dy, grid.nx as i64);
    let iy0 = (libm::ceil((y.0 - reach.1 - grid.y0) / dy - 0.5) as i64).max(0);
    let iy1 = (libm::floor((y.1 + reach.1 - grid.y0) / dy - 0.5) as i64).min(grid.ny as i64 - 1);
    let (ix0, ix1) = if nx == 1 {
        (0, 0)
    } else {
        (
            libm::ceil((x.0 - reach.0) / dx - 0.5) as i64,
            libm::floor((x.1 + reach.0) / dx - 0.5) as i64,
        )
    };
    for iy in iy0..=iy1 {
        let cy = grid.y0 + (iy as f64 + 0.5) * dy;
        for ix in ix0..=ix1 {
            let cx = (ix as f64 + 0.5) * dx;
            f((iy * nx + ix.rem_euclid(nx)) as usize, cx, cy);
        }
    }
}

/// The box window's half sides (x, y) and its area over the cell's, k_x k_y (k = w / s; k_x =
/// 1 on a single column, whose window spans the period).
fn box_window(grid: &CgGrid, kernel: &Kernel) -> ((f64, f64), f64) {
    let k = libm::round(kernel.width / grid.dy);
    if grid.nx == 1 {
        ((f64::INFINITY, 0.5 * k * grid.dy), k)
    } else {
        ((0.5 * k * grid.dx(), 0.5 * k * grid.dy), k * k)
    }
}

/// Adds one snapshot of `world` to a block's `sums` with `kernel` on `grid` (see the module
/// docs).
pub(super) fn sample(sums: &mut [f64], world: &World, grid: &CgGrid, kernel: &Kernel) {
    let one_d = grid.nx == 1;
    let dim = if one_d { Dim::One } else { Dim::Two };
    let cell_measure = if one_d { grid.dy } else { grid.dx() * grid.dy };
    let is_box = kernel.shape == KernelShape::Box;
    let (half, overlap) = box_window(grid, kernel);
    let c = kernel.cutoff(dim);
    let p = &world.particles;
    for (k, b) in p.bodies[..p.n_mobile].iter().enumerate() {
        let (x, y, r) = (b.pos.x, b.pos.y, b.radius);
        let m = p.mass[k];
        let disk_area = std::f64::consts::PI * r * r;
        let reach = if is_box {
            (half.0 + r, half.1 + r)
        } else {
            (c, c)
        };
        nodes(grid, (x, x), (y, y), reach, |cell, cx, cy| {
            let (rx, ry) = (x - cx, y - cy);
            let (w, area) = if is_box {
                // The window relative to the grain's centre (on a single column: all of x).
                let (x0, x1) = if one_d {
                    (-r, r)
                } else {
                    (-half.0 - rx, half.0 - rx)
                };
                let inside = disk_rect_area(r, x0, x1, -half.1 - ry, half.1 - ry);
                (inside / disk_area / overlap, inside / overlap)
            } else {
                let phi = if one_d {
                    kernel.density_1d(ry)
                } else {
                    kernel.density_2d(rx, ry)
                };
                let w = phi * cell_measure;
                (w, disk_area * w)
            };
            if w > 0.0 {
                let s = &mut sums[cell * SUMS..(cell + 1) * SUMS];
                add_point(s, m * w, area, (b.vel.x, b.vel.y), w, (rx, ry));
            }
        });
    }
    each_contact(world, |ct| {
        let (a, e) = ((ct.from.x, ct.from.y), (ct.to.x, ct.to.y));
        let branch = (e.0 - a.0, e.1 - a.1);
        let force = (ct.force.x, ct.force.y);
        let reach = if is_box { half } else { (c, c) };
        nodes(
            grid,
            (a.0.min(e.0), a.0.max(e.0)),
            (a.1.min(e.1), a.1.max(e.1)),
            reach,
            |cell, cx, cy| {
                let w = if is_box {
                    let (x0, x1) = if one_d {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    } else {
                        (cx - half.0, cx + half.0)
                    };
                    segment_rect_fraction(a, e, (x0, x1), (cy - half.1, cy + half.1)) / overlap
                } else if one_d {
                    kernel.line_integral_1d(a.1 - cy, branch.1) * cell_measure
                } else {
                    kernel.line_integral_2d((a.0 - cx, a.1 - cy), branch) * cell_measure
                };
                if w > 0.0 {
                    let s = &mut sums[cell * SUMS..(cell + 1) * SUMS];
                    add_contact(s, force, branch, w);
                }
            },
        );
    });
}
