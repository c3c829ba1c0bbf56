//! Exact coarsening of an accumulator: the box kernel's sums over a k × k patch of cells are the
//! sums of the cell of width k w with the same origin (areas, masses, momenta, v⊗v and contact
//! branch fractions add; the centre-relative moments shift to the new centre:
//! Σ m δr' = Σ m δr + s Σ m, Σ m v⊗δr' = Σ m v⊗δr + (Σ m v)⊗s,
//! Σ m δr'⊗δr' = Σ m δr⊗δr + s⊗Σ m δr + Σ m δr⊗s + s⊗s Σ m, with s = c − c'). So one run
//! gives the fields at several kernel widths, which the kernel-width claim compares.

use super::accumulator::{Accumulator, Block, Sum, SUMS};
use super::grid::CgGrid;
use super::kernel::Kernel;

/// The grid of cells `k` times wider (`k` in x too when the grid has several columns), or None
/// where `k` does not divide the columns or leaves fewer than one row.
pub fn coarse_grid(grid: &CgGrid, k: u32) -> Option<CgGrid> {
    let kx = if grid.nx == 1 { 1 } else { k };
    if k == 0 || !grid.nx.is_multiple_of(kx) || grid.ny / k == 0 {
        return None;
    }
    Some(CgGrid {
        period: grid.period,
        nx: grid.nx / kx,
        y0: grid.y0,
        ny: grid.ny / k,
        dy: grid.dy * k as f64,
    })
}

/// The accumulator on the grid `k` times wider (rows above the last whole coarse row dropped),
/// or None where the sums are not the box kernel's at spacing = w (a smooth kernel's or a finer
/// grid's sums do not add up to a wider kernel's).
pub fn coarsen(acc: &Accumulator, k: u32) -> Option<Accumulator> {
    let fine = &acc.header.grid;
    if acc.header.kernel != Kernel::box_of(fine.dy) {
        return None;
    }
    let coarse = coarse_grid(fine, k)?;
    let kx = fine.nx / coarse.nx;
    let blocks = acc
        .blocks
        .iter()
        .map(|b| {
            let mut out = Block {
                sums: vec![0.0; coarse.cells() * SUMS],
                ..b.clone()
            };
            for iy in 0..coarse.ny * k {
                for ix in 0..fine.nx {
                    let (cx, cy) = (ix / kx, iy / k);
                    let (fx, fy) = fine.center(ix, iy);
                    let (gx, gy) = coarse.center(cx, cy);
                    let (sx, sy) = (fx - gx, fy - gy);
                    let f = &b.sums[((iy * fine.nx + ix) as usize) * SUMS..][..SUMS];
                    let c = &mut out.sums[((cy * coarse.nx + cx) as usize) * SUMS..][..SUMS];
                    let m = f[Sum::Mass as usize];
                    let (rx, ry) = (f[Sum::RX as usize], f[Sum::RY as usize]);
                    let (px, py) = (f[Sum::MomX as usize], f[Sum::MomY as usize]);
                    for s in 0..SUMS {
                        c[s] += f[s];
                    }
                    c[Sum::RX as usize] += sx * m;
                    c[Sum::RY as usize] += sy * m;
                    c[Sum::VrXX as usize] += px * sx;
                    c[Sum::VrXY as usize] += px * sy;
                    c[Sum::VrYX as usize] += py * sx;
                    c[Sum::VrYY as usize] += py * sy;
                    c[Sum::RrXX as usize] += 2.0 * sx * rx + sx * sx * m;
                    c[Sum::RrXY as usize] += sx * ry + sy * rx + sx * sy * m;
                    c[Sum::RrYY as usize] += 2.0 * sy * ry + sy * sy * m;
                }
            }
            out
        })
        .collect();
    let mut header = acc.header.clone();
    header.kernel = Kernel::box_of(coarse.dy);
    header.grid = coarse;
    Some(Accumulator { header, blocks })
}
