//! Continuum fields from accumulated sums (the coarse-graining of Goldhirsch, Granular Matter 12, 239 (2010) and Weinhart et al., Granular Matter 14, 289 (2012); ψ as in the paper), each with a standard error from
//! the spread of the per-block estimates (replicas, or time blocks of one run).
//!
//! Conventions: stress compressive positive; P = tr σ / 2; τ = |deviator| =
//! sqrt(((σxx − σyy)/2)² + σ̄xy²) with σ̄xy the symmetric part; μ = τ/P; L_ab = ∂V_a/∂x_b by
//! central differences; γ̇ = sqrt((Lxx − Lyy)² + (Lxy + Lyx)²); I = γ̇ d / sqrt(P/ρ_p);
//! ψ = (|D'| − |Ω|)/(|D'| + |Ω|) of the traceless gradient, masked (NaN) where |D'| + |Ω| is
//! below 5% of its median over the grid; ε = div V / γ̇; α = angle between the major principal
//! axes of the stress deviator and of −D' (compression positive), in [0°, 90°];
//! u = sqrt(tr σ_k / ρ) with both velocity components (the 2D convention; per component is
//! u/√2), fluctuations taken about the locally linear mean velocity at the grain (no spurious
//! box temperature); T = u/(γ̇ d); f = 1/(μ T); asymmetry = (σxy − σyx)/P.

use super::accumulator::{Accumulator, Block, Sum, SUMS};
use super::grid::CgGrid;
use super::kernel::Kernel;

/// Names of the fields, in output order (CSV columns, each followed by `_err`).
pub const FIELD_NAMES: [&str; 21] = [
    "rho",
    "phi",
    "vx",
    "vy",
    "sxx",
    "sxy",
    "syx",
    "syy",
    "p",
    "tau",
    "mu",
    "gamma_dot",
    "inertial",
    "psi",
    "dilation",
    "alpha_deg",
    "u",
    "t_scaled",
    "fluidity",
    "asymmetry",
    "number",
];
/// Number of fields per cell.
pub const NF: usize = FIELD_NAMES.len();

/// Index of each field in a cell's values (the order of `FIELD_NAMES`); conventions in the
/// module docs.
#[derive(Clone, Copy, Debug)]
#[repr(usize)]
pub enum F {
    /// Mass density ρ, in m / d².
    Rho,
    /// Area fraction φ.
    Phi,
    /// Mean velocity V_x at the cell centre, in sqrt(g d).
    Vx,
    /// Mean velocity V_y at the cell centre, in sqrt(g d).
    Vy,
    /// Stress σ_xx (kinetic + contact, compressive positive), in m g / d.
    Sxx,
    /// Stress σ_xy, in m g / d.
    Sxy,
    /// Stress σ_yx, in m g / d.
    Syx,
    /// Stress σ_yy, in m g / d.
    Syy,
    /// Pressure P = tr σ / 2, in m g / d.
    P,
    /// Shear stress τ = |deviator of the symmetric part|, in m g / d.
    Tau,
    /// Stress ratio μ = τ / P.
    Mu,
    /// Shear rate γ̇, in sqrt(g/d).
    GammaDot,
    /// Inertial number I = γ̇ d / sqrt(P / ρ_p), ρ_p the grains' areal density.
    Inertial,
    /// Flow-type parameter ψ in [−1, 1]: 0 in simple shear, −1 in pure rotation, 1 in pure
    /// strain (NaN where masked, see the module docs).
    Psi,
    /// Dilation ε = div V / γ̇.
    Dilation,
    /// Angle α between the principal axes of the stress deviator and of −D', in degrees, [0, 90].
    AlphaDeg,
    /// Velocity fluctuation u = sqrt(tr σ_k / ρ), both components, in sqrt(g d).
    U,
    /// Scaled temperature T = u / (γ̇ d).
    TScaled,
    /// Fluidity f = 1 / (μ T).
    Fluidity,
    /// Stress asymmetry (σ_xy − σ_yx) / P.
    Asymmetry,
    /// Number density, in grains / d².
    Number,
}

/// The fields on the grid: values and errors, `cells × NF` each, cell-major.
#[derive(Clone, Debug)]
pub struct Fields {
    /// The grid the fields are on.
    pub grid: CgGrid,
    /// Snapshots summed over all blocks.
    pub samples: u64,
    /// Number of blocks (errors need 2 or more).
    pub blocks: usize,
    /// Values, `cells × NF`, cell-major (NaN where undefined, e.g. in a cell without grains).
    pub value: Vec<f64>,
    /// Standard errors from the spread of the per-block values, as `value` (NaN with fewer than
    /// 2 finite blocks).
    pub error: Vec<f64>,
    /// Per cell and field, how many blocks gave a finite value (the error's sample size).
    pub finite_blocks: Vec<u32>,
}

impl Fields {
    /// Value of field `f` in cell `cell` (index `iy · nx + ix`).
    pub fn get(&self, cell: usize, f: F) -> f64 {
        self.value[cell * NF + f as usize]
    }

    /// Standard error of field `f` in cell `cell`.
    pub fn err(&self, cell: usize, f: F) -> f64 {
        self.error[cell * NF + f as usize]
    }

    /// Fields from an accumulator: values from the summed blocks, errors from the block spread.
    pub fn from_accumulator(acc: &Accumulator, density: f64) -> Fields {
        let per_block = if acc.blocks.len() >= 2 {
            Fields::per_block(acc, density)
        } else {
            Vec::new()
        };
        let blocks: Vec<&Block> = acc.blocks.iter().collect();
        let own: Vec<&[f64]> = per_block.iter().map(Vec::as_slice).collect();
        Fields::from_blocks(&acc.header.grid, &acc.header.kernel, &blocks, &own, density)
    }

    /// Fields of `blocks` on `grid`, given each block's own fields (`per_block`, in the same
    /// order; read only with 2 blocks or more): what `from_accumulator` computes, for callers
    /// that derive every block once and group them many ways (`grains_study::ensemble_stats::splits`).
    pub fn from_blocks(
        grid: &CgGrid,
        kernel: &Kernel,
        blocks: &[&Block],
        per_block: &[&[f64]],
        density: f64,
    ) -> Fields {
        let cells = grid.cells();
        let mut total = vec![0.0; cells * SUMS];
        let mut samples = 0;
        for b in blocks {
            samples += b.samples;
            for (t, s) in total.iter_mut().zip(&b.sums) {
                *t += s;
            }
        }
        let value = derive(grid, kernel, &total, samples, density);
        let nb = blocks.len();
        let mut error = vec![f64::NAN; cells * NF];
        let mut finite_blocks = vec![if nb == 1 { 1 } else { 0 }; cells * NF];
        if nb >= 2 {
            for k in 0..cells * NF {
                let vals: Vec<f64> = per_block
                    .iter()
                    .map(|v| v[k])
                    .filter(|x| x.is_finite())
                    .collect();
                finite_blocks[k] = vals.len() as u32;
                if vals.len() >= 2 {
                    error[k] = crate::stats::mean_and_standard_error(&vals).1;
                }
            }
        }
        Fields {
            grid: grid.clone(),
            samples,
            blocks: nb,
            value,
            error,
            finite_blocks,
        }
    }
}

impl Fields {
    /// Every block's own fields (value per cell and field, as `value`): what the errors are
    /// the spread of, and what a comparison of two ensembles' spreads reads.
    pub fn per_block(acc: &Accumulator, density: f64) -> Vec<Vec<f64>> {
        acc.blocks
            .iter()
            .map(|b| {
                derive(
                    &acc.header.grid,
                    &acc.header.kernel,
                    &b.sums,
                    b.samples,
                    density,
                )
            })
            .collect()
    }
}

/// Principal-axis angle of a symmetric 2×2 tensor (radians, in (−π/2, π/2]).
fn principal_angle(xx: f64, xy: f64, yy: f64) -> f64 {
    0.5 * libm::atan2(2.0 * xy, xx - yy)
}

/// L_ab = ∂V_a/∂x_b at cell (ix, iy): periodic central differences in x (zero on a single
/// column), central in y with one-sided differences at the top and bottom rows.
fn gradient(grid: &CgGrid, vel: &[(f64, f64)], ix: usize, iy: usize) -> [[f64; 2]; 2] {
    let (nx, ny) = (grid.nx as usize, grid.ny as usize);
    let at = |ix: usize, iy: usize| vel[iy * nx + ix];
    let (ddx_x, ddx_y) = if nx == 1 {
        (0.0, 0.0)
    } else {
        let (l, r) = (at((ix + nx - 1) % nx, iy), at((ix + 1) % nx, iy));
        let h = 2.0 * grid.dx();
        ((r.0 - l.0) / h, (r.1 - l.1) / h)
    };
    // In y: central where both neighbours have grains, one-sided next to an empty cell or the
    // grid's edge (free surface, base), NaN where neither neighbour has any.
    let here = at(ix, iy);
    let below = if iy > 0 {
        at(ix, iy - 1)
    } else {
        (f64::NAN, f64::NAN)
    };
    let above = if iy + 1 < ny {
        at(ix, iy + 1)
    } else {
        (f64::NAN, f64::NAN)
    };
    let (lo, hi, h) = match (below.0.is_finite(), above.0.is_finite()) {
        (true, true) => (below, above, 2.0 * grid.dy),
        (true, false) => (below, here, grid.dy),
        (false, true) => (here, above, grid.dy),
        (false, false) => ((f64::NAN, f64::NAN), (f64::NAN, f64::NAN), grid.dy),
    };
    let (ddy_x, ddy_y) = ((hi.0 - lo.0) / h, (hi.1 - lo.1) / h);
    [[ddx_x, ddy_x], [ddx_y, ddy_y]]
}

fn derive(grid: &CgGrid, kernel: &Kernel, sums: &[f64], samples: u64, density: f64) -> Vec<f64> {
    let cells = grid.cells();
    let mut out = vec![f64::NAN; cells * NF];
    if samples == 0 {
        return out;
    }
    let norm = 1.0 / (samples as f64 * grid.cell_area());
    let s = |c: usize, k: Sum| sums[c * SUMS + k as usize];
    let (vel, grads) = cell_velocities(grid, sums, *kernel == Kernel::box_of(grid.dy));
    let floor = psi_floor(grid, &grads);
    for c in 0..cells {
        let o = &mut out[c * NF..(c + 1) * NF];
        let mass = s(c, Sum::Mass);
        o[F::Number as usize] = s(c, Sum::Number) * norm;
        o[F::Phi as usize] = s(c, Sum::Area) * norm;
        o[F::Rho as usize] = mass * norm;
        if mass.is_nan() || mass <= 0.0 {
            continue;
        }
        let (vx, vy) = vel[c];
        o[F::Vx as usize] = vx;
        o[F::Vy as usize] = vy;
        let g = grads[c];
        // Σ m w v'v'ᵀ with v' = v − V − G δr (about the locally linear mean at the grain).
        let q = [
            [s(c, Sum::VvXX), s(c, Sum::VvXY)],
            [s(c, Sum::VvXY), s(c, Sum::VvYY)],
        ];
        let p = [s(c, Sum::MomX), s(c, Sum::MomY)];
        let rv = [
            [s(c, Sum::VrXX), s(c, Sum::VrXY)],
            [s(c, Sum::VrYX), s(c, Sum::VrYY)],
        ];
        let m1 = [s(c, Sum::RX), s(c, Sum::RY)];
        let m2 = [
            [s(c, Sum::RrXX), s(c, Sum::RrXY)],
            [s(c, Sum::RrXY), s(c, Sum::RrYY)],
        ];
        let v = [vx, vy];
        let gf = if g.iter().flatten().all(|x| x.is_finite()) {
            g
        } else {
            [[0.0; 2]; 2]
        };
        let mut kin = [[0.0; 2]; 2];
        for a in 0..2 {
            for b in 0..2 {
                // Σ m w (v_a − V_a)(v_b − V_b)
                let mut t = q[a][b] - p[a] * v[b] - v[a] * p[b] + mass * v[a] * v[b];
                // − Σ m w (v_a − V_a)(G δr)_b − Σ m w (G δr)_a (v_b − V_b)
                for k in 0..2 {
                    t -= gf[b][k] * (rv[a][k] - v[a] * m1[k]);
                    t -= gf[a][k] * (rv[b][k] - v[b] * m1[k]);
                }
                // + Σ m w (G δr)_a (G δr)_b
                for k in 0..2 {
                    for l in 0..2 {
                        t += gf[a][k] * gf[b][l] * m2[k][l];
                    }
                }
                kin[a][b] = t * norm;
            }
        }
        let sxx = kin[0][0] + s(c, Sum::FrXX) * norm;
        let sxy = kin[0][1] + s(c, Sum::FrXY) * norm;
        let syx = kin[1][0] + s(c, Sum::FrYX) * norm;
        let syy = kin[1][1] + s(c, Sum::FrYY) * norm;
        o[F::Sxx as usize] = sxx;
        o[F::Sxy as usize] = sxy;
        o[F::Syx as usize] = syx;
        o[F::Syy as usize] = syy;
        let pressure = 0.5 * (sxx + syy);
        let sym_xy = 0.5 * (sxy + syx);
        let tau = (0.25 * (sxx - syy) * (sxx - syy) + sym_xy * sym_xy).sqrt();
        o[F::P as usize] = pressure;
        o[F::Tau as usize] = tau;
        o[F::Mu as usize] = tau / pressure;
        o[F::Asymmetry as usize] = (sxy - syx) / pressure;
        let gamma_dot = {
            let (a, b) = (g[0][0] - g[1][1], g[0][1] + g[1][0]);
            (a * a + b * b).sqrt()
        };
        o[F::GammaDot as usize] = gamma_dot;
        o[F::Inertial as usize] = gamma_dot / (pressure / density).sqrt();
        o[F::Dilation as usize] = (g[0][0] + g[1][1]) / gamma_dot;
        let tr = 0.5 * (g[0][0] + g[1][1]);
        let (gxx, gyy) = (g[0][0] - tr, g[1][1] - tr);
        let dxy = 0.5 * (g[0][1] + g[1][0]);
        let w = 0.5 * (g[0][1] - g[1][0]);
        let d_norm = (0.5 * (gxx * gxx + gyy * gyy + 2.0 * dxy * dxy)).sqrt();
        let o_norm = w.abs();
        if d_norm + o_norm >= floor {
            o[F::Psi as usize] = (d_norm - o_norm) / (d_norm + o_norm);
        }
        // Coaxiality: stress deviator vs −D'.
        let a_s = principal_angle(0.5 * (sxx - syy), sym_xy, -0.5 * (sxx - syy));
        let a_d = principal_angle(-gxx, -dxy, -gyy);
        let mut alpha = (a_s - a_d).abs().to_degrees() % 180.0;
        if alpha > 90.0 {
            alpha = 180.0 - alpha;
        }
        o[F::AlphaDeg as usize] = alpha;
        let u = ((kin[0][0] + kin[1][1]) / (mass * norm)).max(0.0).sqrt();
        o[F::U as usize] = u;
        let t_scaled = u / gamma_dot;
        o[F::TScaled as usize] = t_scaled;
        o[F::Fluidity as usize] = 1.0 / (tau / pressure * t_scaled);
    }
    out
}

/// ∂v_a/∂x_b of a cell, `[a][b]`.
type Gradient = [[f64; 2]; 2];

/// Mean velocity at the cell centres and its gradient, solved together: the mass-weighted
/// mean of a cell sits at its mass centroid, not its centre, so V_c = P/M − G (Σ m w δr)/M,
/// with G from central differences of V_c. Fixed-point sweeps until nothing changes (a linear
/// field is then reproduced exactly); capped, since a noisy field near an edge may converge
/// slowly. The box's cells (`box_cells`: the box kernel at spacing = w) hold their centroids
/// within half a cell; with any other kernel or spacing a node's centroid may lie several
/// spacings off (near a free surface, a wall), where the sweep would diverge, so only nodes
/// whose offset o keeps it a contraction, 2 (|o_x|/dx + |o_y|/dy) <= 1, are corrected, the
/// others keep V_c = P/M (MercuryCG's estimate).
fn cell_velocities(
    grid: &CgGrid,
    sums: &[f64],
    box_cells: bool,
) -> (Vec<(f64, f64)>, Vec<Gradient>) {
    let cells = grid.cells();
    let (nx, ny) = (grid.nx as usize, grid.ny as usize);
    let s = |c: usize, k: Sum| sums[c * SUMS + k as usize];
    let mean: Vec<(f64, f64)> = (0..cells)
        .map(|c| {
            let m = s(c, Sum::Mass);
            if m > 0.0 {
                (s(c, Sum::MomX) / m, s(c, Sum::MomY) / m)
            } else {
                (f64::NAN, f64::NAN)
            }
        })
        .collect();
    let (dx, dy) = (grid.dx(), grid.dy);
    let contracts = |m: f64, c: usize| {
        let ox = if nx == 1 {
            0.0
        } else {
            s(c, Sum::RX).abs() / m / dx
        };
        box_cells || 2.0 * (ox + s(c, Sum::RY).abs() / m / dy) <= 1.0
    };
    let mut vel = mean.clone();
    let mut grads = vec![[[f64::NAN; 2]; 2]; cells];
    for _sweep in 0..200 {
        let mut change = 0.0f64;
        for iy in 0..ny {
            for ix in 0..nx {
                grads[iy * nx + ix] = gradient(grid, &vel, ix, iy);
            }
        }
        for c in 0..cells {
            let m = s(c, Sum::Mass);
            let g = grads[c];
            if m > 0.0 && g.iter().flatten().all(|x| x.is_finite()) && contracts(m, c) {
                let (cx, cy) = (s(c, Sum::RX) / m, s(c, Sum::RY) / m);
                let next = (
                    mean[c].0 - g[0][0] * cx - g[0][1] * cy,
                    mean[c].1 - g[1][0] * cx - g[1][1] * cy,
                );
                change = change.max((next.0 - vel[c].0).abs() + (next.1 - vel[c].1).abs());
                vel[c] = next;
            }
        }
        if change == 0.0 {
            break;
        }
    }
    for iy in 0..ny {
        for ix in 0..nx {
            grads[iy * nx + ix] = gradient(grid, &vel, ix, iy);
        }
    }
    (vel, grads)
}

/// The ψ floor: 5 % of the median flow-rate norm |D'| + |Ω|; cells below it get no ψ (their
/// flow type is noise).
fn psi_floor(grid: &CgGrid, grads: &[Gradient]) -> f64 {
    let cells = grid.cells();
    let (nx, ny) = (grid.nx as usize, grid.ny as usize);
    let mut flow_norm = vec![f64::NAN; cells];
    for iy in 0..ny {
        for ix in 0..nx {
            let c = iy * nx + ix;
            let g = grads[c];
            let tr = 0.5 * (g[0][0] + g[1][1]);
            let (gxx, gyy) = (g[0][0] - tr, g[1][1] - tr);
            let sxy = 0.5 * (g[0][1] + g[1][0]);
            let w = 0.5 * (g[0][1] - g[1][0]);
            let d_norm = (0.5 * (gxx * gxx + gyy * gyy + 2.0 * sxy * sxy)).sqrt();
            let o_norm = (w * w).sqrt();
            flow_norm[c] = d_norm + o_norm;
        }
    }
    let mut finite: Vec<f64> = flow_norm
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    finite.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    if finite.is_empty() {
        f64::INFINITY
    } else {
        0.05 * finite[finite.len() / 2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cg::accumulator::Block;
    use crate::particles::Disk;
    use crate::scene::SceneSpec;
    use glam::DVec2;

    /// Fields of one sample of non-touching disks on a unit lattice (40 × 20 d, radius 0.4)
    /// moving with the linear field v = L·(x − c), on 2 d cells: every disk lies inside one
    /// cell, so each cell's velocity is the field at its centre, and the gradient is L.
    fn lattice_fields(l: [[f64; 2]; 2]) -> (CgGrid, Vec<f64>) {
        let spec = SceneSpec::builtin("box").unwrap();
        let c = DVec2::new(20.0, 10.0);
        let disks: Vec<Disk> = (0..40 * 20)
            .map(|k| {
                let pos = DVec2::new((k % 40) as f64 + 0.5, (k / 40) as f64 + 0.5);
                let r = pos - c;
                Disk {
                    vel: DVec2::new(l[0][0] * r.x + l[0][1] * r.y, l[1][0] * r.x + l[1][1] * r.y),
                    ..Disk::at_rest(pos, 0.4)
                }
            })
            .collect();
        let world = crate::validation::strip_world(&spec, &disks, Vec::new(), DVec2::ZERO).unwrap();
        let grid = CgGrid {
            period: 40.0,
            nx: 20,
            y0: 0.0,
            ny: 10,
            dy: 2.0,
        };
        let mut block = Block::new(0, &grid, 0.0, None);
        block.sample(&world, &grid);
        let values = derive(
            &grid,
            &Kernel::box_of(grid.dy),
            &block.sums,
            1,
            spec.material.density,
        );
        (grid, values)
    }

    /// The kernels the tests run: the box at spacing = w (today's cells), the box of w = 2 on a
    /// grid twice finer, the Gaussian and the Lucy polynomial of w = 1 on 0.5 d nodes.
    fn kernels() -> [(Kernel, f64); 4] {
        use crate::cg::kernel::KernelShape::{Gaussian, Lucy};
        [
            (Kernel::box_of(2.0), 2.0),
            (Kernel::box_of(2.0), 1.0),
            (
                Kernel {
                    shape: Gaussian,
                    width: 1.0,
                },
                0.5,
            ),
            (
                Kernel {
                    shape: Lucy,
                    width: 1.0,
                },
                0.5,
            ),
        ]
    }

    /// One snapshot of `disks` (in a 40 d periodic strip) on nodes of `spacing` over 40 × 20 d,
    /// coarse-grained with `kernel`: the grid and the block.
    fn snapshot(disks: &[Disk], kernel: &Kernel, spacing: f64) -> (CgGrid, Block) {
        let spec = SceneSpec::builtin("box").unwrap();
        let world = crate::validation::strip_world(&spec, disks, Vec::new(), DVec2::ZERO).unwrap();
        let grid = CgGrid {
            period: 40.0,
            nx: (40.0 / spacing) as u32,
            y0: 0.0,
            ny: (20.0 / spacing) as u32,
            dy: spacing,
        };
        let mut block = Block::new(0, &grid, 0.0, None);
        block.sample_with(&world, &grid, kernel);
        (grid, block)
    }

    /// A linear velocity field v = a + B r on a lattice is recovered at every node of the bulk
    /// (farther than the kernel's reach and two spacings from the lattice's edges) to
    /// round-off, by every kernel: the kernel-weighted mean sits at the weighted centroid,
    /// which the gradient correction moves back to the node.
    #[test]
    fn every_kernel_recovers_a_linear_velocity_field_in_the_bulk() {
        let (a, b) = ([0.2, -0.1], [[0.3, 0.7], [-0.2, 0.1]]);
        let disks: Vec<Disk> = (0..40 * 20)
            .map(|k| {
                let pos = DVec2::new((k % 40) as f64 + 0.5, (k / 40) as f64 + 0.5);
                let v = |i: usize| a[i] + b[i][0] * pos.x + b[i][1] * pos.y;
                Disk {
                    vel: DVec2::new(v(0), v(1)),
                    ..Disk::at_rest(pos, 0.4)
                }
            })
            .collect();
        for (kernel, spacing) in kernels() {
            let (grid, block) = snapshot(&disks, &kernel, spacing);
            let v = derive(&grid, &kernel, &block.sums, 1, 1.0);
            let margin = kernel.cutoff(crate::cg::kernel::Dim::Two) + 2.0 * spacing + 0.5;
            let mut checked = 0;
            for iy in 0..grid.ny {
                for ix in 0..grid.nx {
                    let (x, y) = grid.center(ix, iy);
                    if x < margin || x > 40.0 - margin || y < margin || y > 20.0 - margin {
                        continue;
                    }
                    let c = (iy * grid.nx + ix) as usize;
                    for (i, f) in [F::Vx, F::Vy].into_iter().enumerate() {
                        let exact = a[i] + b[i][0] * x + b[i][1] * y;
                        let got = v[c * NF + f as usize];
                        assert!(
                            (got - exact).abs() < 1e-12,
                            "{kernel:?} at {spacing}: V{i}({x}, {y}) = {got}, exact {exact}"
                        );
                    }
                    checked += 1;
                }
            }
            assert!(checked >= 50, "{kernel:?}: {checked} bulk nodes");
        }
    }

    /// Mass is conserved: over a periodic strip, Σ_c ρ_c × cell area = the grains' mass, for
    /// grains anywhere (here on a sheared, jittered lattice well inside the rows). The box's
    /// windows tile the plane k² times, so it holds to round-off. For the smooth kernels
    /// ∫ ρ dA = M exactly (each φ integrates to 1: `kernel`'s tests), and the node sum is the
    /// grid's quadrature of that integral: its error falls with the spacing, slowly for the
    /// Gaussian, whose cut at 3 w is a step of e^{−4.5} in φ (these bits: Lucy 5.3e-6 at
    /// w / 2 and 2.2e-7 at w / 4, Gaussian 4.3e-4 and 1.1e-4).
    #[test]
    fn every_kernel_conserves_mass_over_a_periodic_strip() {
        let disks: Vec<Disk> = (0..40 * 8)
            .map(|k| {
                let (i, j) = ((k % 40) as f64, (k / 40) as f64);
                let jitter = 0.05 * libm::sin(1.7 * i + 2.3 * j);
                let pos = DVec2::new(i + 0.37 * j + jitter, 6.0 + j + 0.5 * jitter);
                Disk::at_rest(pos, 0.35 + 0.1 * libm::cos(i))
            })
            .collect();
        let spec = SceneSpec::builtin("box").unwrap();
        let world = crate::validation::strip_world(&spec, &disks, Vec::new(), DVec2::ZERO).unwrap();
        let mass: f64 = world.particles.mass[..world.particles.n_mobile]
            .iter()
            .sum();
        let bounds = [1e-14, 1e-14, 5e-4, 1e-5, 1.5e-4, 3e-7];
        let cases = kernels()
            .into_iter()
            .chain([(kernels()[2].0, 0.25), (kernels()[3].0, 0.25)]);
        for ((kernel, spacing), bound) in cases.zip(bounds) {
            let (grid, block) = snapshot(&disks, &kernel, spacing);
            let v = derive(&grid, &kernel, &block.sums, 1, 1.0);
            let total: f64 = (0..grid.cells())
                .map(|c| v[c * NF + F::Rho as usize] * grid.cell_area())
                .sum();
            let rel = (total / mass - 1.0).abs();
            assert!(
                rel < bound,
                "{kernel:?} at {spacing}: mass off by {rel:.1e}"
            );
        }
    }

    /// Cells whose x neighbours are not across the period (the linear field is not periodic)
    /// and whose y neighbours hold grains.
    fn interior(grid: &CgGrid) -> impl Iterator<Item = usize> + '_ {
        (2..8).flat_map(move |iy| (2..18).map(move |ix| iy * grid.nx as usize + ix))
    }

    #[test]
    fn a_linear_velocity_field_is_recovered_at_every_cell_centre() {
        let (grid, v) = lattice_fields([[0.3, 0.7], [-0.2, 0.1]]);
        for c in interior(&grid) {
            let (x, y) = grid.center((c % 20) as u32, (c / 20) as u32);
            let (rx, ry) = (x - 20.0, y - 10.0);
            assert!((v[c * NF + F::Vx as usize] - (0.3 * rx + 0.7 * ry)).abs() < 1e-12);
            assert!((v[c * NF + F::Vy as usize] - (-0.2 * rx + 0.1 * ry)).abs() < 1e-12);
            let phi = std::f64::consts::PI * 0.16;
            assert!(
                (v[c * NF + F::Phi as usize] - phi).abs() < 1e-12,
                "φ = π r² per d²"
            );
        }
    }

    /// ψ = (|D'| − |Ω|)/(|D'| + |Ω|): +1 for pure shear, 0 for simple shear, −1 for rotation;
    /// γ̇ of simple shear is its rate; the dilation of these isochoric fields is 0 where they shear.
    #[test]
    fn the_flow_type_parameter_tells_extension_shear_and_rotation_apart() {
        let cases = [
            ([[0.5, 0.0], [0.0, -0.5]], 1.0),
            ([[0.0, 0.4], [0.0, 0.0]], 0.0),
            ([[0.0, -0.3], [0.3, 0.0]], -1.0),
        ];
        for (l, psi) in cases {
            let (grid, v) = lattice_fields(l);
            for c in interior(&grid) {
                let got = v[c * NF + F::Psi as usize];
                assert!(
                    (got - psi).abs() < 1e-9,
                    "L = {l:?}: ψ = {got}, expected {psi}"
                );
                // ε = div V / γ̇: 0 where there is shear; a rigid rotation has no shear rate
                // (and ε is rounding over rounding there).
                let dilation = v[c * NF + F::Dilation as usize];
                if psi > -1.0 {
                    assert!(dilation.abs() < 1e-9, "L = {l:?}: ε = {dilation}");
                } else {
                    assert!(v[c * NF + F::GammaDot as usize] < 1e-12);
                }
            }
        }
        let (grid, v) = lattice_fields([[0.0, 0.4], [0.0, 0.0]]);
        for c in interior(&grid) {
            assert!((v[c * NF + F::GammaDot as usize] - 0.4).abs() < 1e-12);
        }
    }
}
