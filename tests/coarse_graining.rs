//! Coarse-graining against exact results: the static virial identity of a settled pile, the
//! removal of the spurious box temperature in a uniform shear, the flow-type benchmarks and the
//! hydrostatic pressure profile.

mod common;
use common::*;
use glam::DVec2;
use grains::cg::accumulator::{spec_digest, Accumulator, Block, BlockKind, Header, Sum, SUMS};
use grains::cg::fields::{Fields, F};
use grains::cg::kernel::{Kernel, KernelShape};
use grains::cg::CgGrid;
use grains::particles::Disk;
use grains::SceneSpec;

fn header(spec: &SceneSpec, grid: CgGrid) -> Header {
    let toml = spec.identity_toml();
    Header {
        spec_digest: spec_digest(&toml),
        spec_toml: toml,
        ensemble_seed: spec.seed,
        kernel: grains::cg::kernel::Kernel::box_of(grid.dy),
        grid,
        kind: BlockKind::TimeBlock,
        settle_time: 0.0,
        average_time: 1.0,
        sample_every: 1.0,
        time_blocks: 1,
        steady: None,
        steady_reference: None,
        branch: None,
    }
}

/// The fields of one snapshot of `w` on `grid`.
fn one_snapshot_fields(spec: &SceneSpec, w: &grains::World, grid: &CgGrid) -> Fields {
    let mut block = Block::new(0, grid, 0.0, None);
    block.sample(w, grid);
    let acc = Accumulator {
        header: header(spec, grid.clone()),
        blocks: vec![block],
    };
    Fields::from_accumulator(&acc, spec.material.density)
}

/// A pile settled on the floor: Σ over cells of σ_c,yy × cell area equals Σ m g y (the static
/// virial identity, kernel-independent), and σ_yy follows the weight of the grains above.
#[test]
fn settled_pile_satisfies_the_virial_identity_and_hydrostatics() {
    let mut spec = SceneSpec::builtin("box").unwrap();
    spec.set("n", "400").unwrap();
    spec.set("length", "20").unwrap();
    // Low restitution so that the pile comes to rest quickly.
    spec.set("restitution", "0.3").unwrap();
    let mut w = spec.build().unwrap();
    // Settle: 30 time units, then check the pile is nearly at rest. (Format 2's friction,
    // γ_t = 100, is far weaker at e = 0.3 than format 1's 20 c_n was, so the pile takes longer
    // to come to rest: after 15 time units σ_yy still exceeded the weight above by 1.03 %.)
    w.run((30.0 / w.dt()) as u64).unwrap();
    let ke = w.particles().kinetic_energy();
    let wh: f64 = (0..w.particles().n_mobile)
        .map(|k| w.particles().mass[k] * w.particles().bodies[k].pos.y)
        .sum();
    assert!(ke < 1e-4 * wh, "pile not settled: KE {ke}");
    let grid = CgGrid::for_scene(&spec, 1.0).unwrap();
    let mut block = Block::new(0, &grid, 0.0, None);
    // The other kernels on nodes 0.5 d apart (on this layer's single column, 1D in y).
    let fine = CgGrid::for_scene(&spec, 0.5).unwrap();
    let mut others: Vec<(Kernel, Block)> =
        [KernelShape::Box, KernelShape::Gaussian, KernelShape::Lucy]
            .into_iter()
            .map(|shape| {
                (
                    Kernel { shape, width: 1.0 },
                    Block::new(0, &fine, 0.0, None),
                )
            })
            .collect();
    let mut direct = 0.0;
    let mut weight_height = 0.0;
    let snapshots = 20;
    for _ in 0..snapshots {
        w.run((0.05 / w.dt()) as u64).unwrap();
        block.sample(&w, &grid);
        for (kernel, b) in &mut others {
            b.sample_with(&w, &fine, kernel);
        }
        grains::forces::visit_contacts(
            &w.particles().bodies,
            w.particles().n_mobile,
            w.nlist(),
            w.domain(),
            w.law(),
            |c| {
                direct += c.force.y * (c.to.y - c.from.y);
            },
        );
        weight_height += (0..w.particles().n_mobile)
            .map(|k| w.particles().mass[k] * w.particles().bodies[k].pos.y)
            .sum::<f64>();
    }
    let contact_virial: f64 = (0..grid.cells())
        .map(|c| block.sums[c * SUMS + Sum::FrYY as usize])
        .sum();
    // Splitting branch vectors between cells loses nothing.
    assert!(
        (contact_virial - direct).abs() < 1e-11 * direct,
        "split {contact_virial} vs direct {direct}"
    );
    // Static equilibrium: sum over contacts of f_y r_y = sum of m g y (time-averaged residual
    // vibration of the pile leaves a few 1e-4).
    let rel = (contact_virial - weight_height).abs() / weight_height;
    assert!(
        rel < 2e-3,
        "virial {contact_virial} vs sum m g y {weight_height} (rel {rel:.2e})"
    );
    // Hydrostatics: sigma_yy at height y = weight per length of everything above.
    let acc = Accumulator {
        header: header(&spec, grid.clone()),
        blocks: vec![block],
    };
    let f = Fields::from_accumulator(&acc, spec.material.density);
    for iy in 3..10u32 {
        let c = iy as usize;
        let y = grid.center(0, iy).1;
        let above: f64 = (0..w.particles().n_mobile)
            .filter(|&k| w.particles().bodies[k].pos.y > y)
            .map(|k| w.particles().mass[k])
            .sum::<f64>()
            / grid.period;
        let syy = f.get(c, F::Syy);
        eprintln!(
            "y = {y}: sigma_yy {syy:.4} vs weight above {above:.4} ({:+.3} %)",
            100.0 * (syy / above - 1.0)
        );
        // Twenty snapshots of one settled pile (the bits are fixed, so this is not a flaky bound):
        // measured within 0.94 % in the bulk cells 3..9 (format 2), the 1 % bar.
        assert!(
            (syy - above).abs() < 0.01 * above,
            "y = {y}: sigma_yy {syy} vs weight above {above}"
        );
        assert!(
            f.get(c, F::Sxy).abs() < 0.03 * above,
            "a pile at rest has no shear stress"
        );
    }
    // Every kernel: σ_yy is the weight above within 0.1 % (the bar: 1 %; measured
    // within 0.032 %, these bits) in the bulk, 3.5 to 10 d up (clear of
    // the base by more than the smooth kernels' reach, 3.2 d in 1D; the pile is 20 d high).
    // At a node the weight above is the kernel's: static balance ∂σ_yy/∂y = −ρ g with ρ the
    // kernel's density makes σ_yy(y) = Σ_i m_i g Φ(y_i − y) / L, Φ the kernel's mass on the
    // far side of y (on nodes 0.5 d apart the grains' layers, 0.87 d apart, would otherwise
    // show as ±1.3 % steps of the bare weight above).
    for (kernel, b) in others {
        let far_side = |offset: f64| match kernel.shape {
            KernelShape::Box => (offset / kernel.width + 0.5).clamp(0.0, 1.0),
            _ => 100.0 * kernel.line_integral_1d(-offset, 100.0),
        };
        let mut h = header(&spec, fine.clone());
        h.kernel = kernel;
        let acc = Accumulator {
            header: h,
            blocks: vec![b],
        };
        let f = Fields::from_accumulator(&acc, spec.material.density);
        for iy in 7..20u32 {
            let y = fine.center(0, iy).1;
            let above: f64 = (0..w.particles().n_mobile)
                .map(|k| w.particles().mass[k] * far_side(w.particles().bodies[k].pos.y - y))
                .sum::<f64>()
                / fine.period;
            let syy = f.get(iy as usize, F::Syy);
            eprintln!(
                "{:?} y = {y}: sigma_yy {syy:.4} vs weight above {above:.4} ({:+.3} %)",
                kernel.shape,
                100.0 * (syy / above - 1.0)
            );
            assert!(
                (syy - above).abs() < 1e-3 * above,
                "{kernel:?} y = {y}: sigma_yy {syy} vs weight above {above}"
            );
        }
    }
}

/// Grains in a uniform shear v = (γ̇ y, 0) without fluctuations: the fluctuation velocity u must
/// vanish (the box-mean would give the spurious γ̇ w / sqrt(12) per grain).
#[test]
fn uniform_shear_has_no_spurious_box_temperature() {
    let spec = spec_with(&[("n", "1")]);
    let rate = 0.5;
    let mut disks = Vec::new();
    for row in 0..24 {
        for col in 0..26 {
            let y = 2.0 + row as f64 * 0.55 + (col % 3) as f64 * 0.13;
            disks.push(Disk {
                pos: DVec2::new(0.25 + col as f64 * 1.5 + (row % 2) as f64 * 0.4, y),
                vel: DVec2::new(rate * y, 0.0),
                omega: 0.0,
                radius: 0.12,
            });
        }
    }
    let w = world(&spec, &disks, Vec::new(), DVec2::ZERO);
    let grid = CgGrid {
        period: 40.0,
        nx: 1,
        y0: 0.0,
        ny: 20,
        dy: 1.0,
    };
    let f = one_snapshot_fields(&spec, &w, &grid);
    for iy in 4..12 {
        let (u, gd) = (f.get(iy, F::U), f.get(iy, F::GammaDot));
        assert!((gd - rate).abs() < 1e-9, "cell {iy}: shear rate {gd}");
        // u is the square root of a difference of large sums: rounding (~1e-15 of m v^2) leaves
        // ~1e-7, six orders of magnitude below the box-mean artefact.
        assert!(
            u < 1e-6,
            "cell {iy}: spurious fluctuation velocity {u} (box mean gives {:.3})",
            rate / 12f64.sqrt()
        );
        assert!(f.get(iy, F::Psi).abs() < 1e-9, "simple shear has psi = 0");
    }
}

/// Synthetic mean-velocity fields: shear ψ = 0, planar extension ψ = 1, rotation ψ = −1.
#[test]
fn flow_type_benchmarks() {
    let spec = SceneSpec::builtin("silo").unwrap();
    let grid = CgGrid {
        period: 20.0,
        nx: 20,
        y0: 0.0,
        ny: 20,
        dy: 1.0,
    };
    for (field, expected) in [
        (
            (|_x: f64, y: f64| (y, 0.0)) as fn(f64, f64) -> (f64, f64),
            0.0,
        ),
        (|x, y| (x, -y), 1.0),
        (|x, y| (y, -x), -1.0),
    ] {
        let mut block = Block::new(0, &grid, 0.0, None);
        block.samples = 1;
        for iy in 0..20u32 {
            for ix in 0..20u32 {
                let (x, y) = grid.center(ix, iy);
                let (vx, vy) = field(x - 10.0, y - 10.0);
                let s = &mut block.sums[((iy * 20 + ix) as usize) * SUMS..];
                s[Sum::Mass as usize] = 1.0;
                s[Sum::Area as usize] = 0.8;
                s[Sum::MomX as usize] = vx;
                s[Sum::MomY as usize] = vy;
                s[Sum::VvXX as usize] = vx * vx;
                s[Sum::VvXY as usize] = vx * vy;
                s[Sum::VvYY as usize] = vy * vy;
                s[Sum::FrXX as usize] = 1.0;
                s[Sum::FrYY as usize] = 1.0;
            }
        }
        let acc = Accumulator {
            header: header(&spec, grid.clone()),
            blocks: vec![block],
        };
        let f = Fields::from_accumulator(&acc, 1.0);
        for (ix, iy) in [(5usize, 5usize), (10, 10), (14, 7)] {
            let psi = f.get(iy * 20 + ix, F::Psi);
            assert!(
                (psi - expected).abs() < 1e-12,
                "psi {psi}, expected {expected}"
            );
        }
    }
}

/// A gas at rest (no contacts): the kinetic pressure of one cell covering the box is exactly the
/// 2D ideal-gas value, P A = Σ m |v − V|² / 2 (kT per grain with two degrees of freedom).
#[test]
fn kinetic_pressure_of_a_gas_is_the_ideal_gas_value() {
    let spec = spec_with(&[("n", "1")]);
    let mut rng = grains::rng::Rng::new(11, 0);
    let mut disks = Vec::new();
    for row in 0..20 {
        for col in 0..26 {
            disks.push(Disk {
                pos: DVec2::new(0.7 + col as f64 * 1.5, 0.5 + row as f64 * 1.0),
                vel: DVec2::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)),
                omega: 0.0,
                radius: 0.1,
            });
        }
    }
    let w = world(&spec, &disks, Vec::new(), DVec2::ZERO);
    let grid = CgGrid {
        period: 40.0,
        nx: 1,
        y0: 0.0,
        ny: 1,
        dy: 20.0,
    };
    let f = one_snapshot_fields(&spec, &w, &grid);
    let p = &w.particles();
    let m_total: f64 = p.mass[..p.n_mobile].iter().sum();
    let mom = p.momentum();
    let ke_trans: f64 = (0..p.n_mobile)
        .map(|k| 0.5 * p.mass[k] * p.bodies[k].vel.length_squared())
        .sum();
    let ideal = (ke_trans - 0.5 * mom.length_squared() / m_total) / (40.0 * 20.0);
    let pressure = f.get(0, F::P);
    assert!(
        (pressure - ideal).abs() < 1e-12 * ideal,
        "kinetic pressure {pressure} vs ideal gas {ideal}"
    );
    assert!(
        f.get(0, F::Sxy).abs() < 0.2 * ideal,
        "a random gas has a small shear stress"
    );
}

/// Two disks pressed together at rest: the contact stress in each cell is f ⊗ r_ij times the
/// fraction of the branch vector inside that cell, computed here by hand.
#[test]
fn contact_stress_of_a_hand_built_pair_is_split_between_cells_exactly() {
    let spec = spec_with(&[]);
    let (a, b) = (DVec2::new(1.5, 2.3), DVec2::new(2.45, 2.6));
    let disks = [Disk::at_rest(a, 0.5), Disk::at_rest(b, 0.5)];
    let w = world(&spec, &disks, Vec::new(), DVec2::ZERO);
    let grid = CgGrid {
        period: 40.0,
        nx: 40,
        y0: 0.0,
        ny: 5,
        dy: 1.0,
    };
    let mut block = Block::new(0, &grid, 0.0, None);
    block.sample(&w, &grid);
    // Force on disk 0 (at a) from disk 1: k_n δ along n = (a − b)/|a − b| (at rest: no dashpot).
    let d = a - b;
    let r = d.length();
    let fvec = d / r * (spec.material.kn * (1.0 - r));
    // Branch from b to a crosses x = 2 at t = 0.45/0.95; y stays in row 2.
    let t = 0.45 / 0.95;
    let expected = [((2usize, 2usize), t), ((1, 2), 1.0 - t)];
    let total = |c: usize, k: Sum| block.sums[c * SUMS + k as usize];
    for ((ix, iy), frac) in expected {
        let c = iy * 40 + ix;
        for (k, want) in [
            (Sum::FrXX, fvec.x * d.x * frac),
            (Sum::FrXY, fvec.x * d.y * frac),
            (Sum::FrYX, fvec.y * d.x * frac),
            (Sum::FrYY, fvec.y * d.y * frac),
        ] {
            let got = total(c, k);
            assert!(
                (got - want).abs() < 1e-9 * want.abs().max(1e-12),
                "cell ({ix},{iy}) {k:?}: {got} vs {want}"
            );
        }
    }
    let elsewhere: f64 = (0..grid.cells())
        .filter(|&c| c != 2 * 40 + 2 && c != 2 * 40 + 1)
        .map(|c| total(c, Sum::FrXX).abs() + total(c, Sum::FrYY).abs())
        .sum();
    assert_eq!(elsewhere, 0.0);
}

/// Coarsening is exact: the sums of k × k cells, moments shifted to the coarse centre, equal the
/// sums accumulated directly on the grid k times wider (up to rounding), for k = 2, 3, 5, on a
/// flowing silo (2D cells, contacts crossing cell edges, grains straddling them).
#[test]
fn coarsened_sums_equal_sums_accumulated_on_the_wider_grid() {
    use grains::cg::coarsen::{coarse_grid, coarsen};
    let mut spec = SceneSpec::builtin("silo").unwrap();
    spec.set("n", "600").unwrap();
    spec.set("fill_height", "14").unwrap();
    let mut w = spec.build().unwrap();
    w.run(3000).unwrap();
    let fine = CgGrid::for_scene(&spec, 1.0).unwrap();
    let sample = |grid: &CgGrid| {
        let mut b = Block::new(0, grid, 0.0, None);
        b.sample(&w, grid);
        Accumulator {
            header: header(&spec, grid.clone()),
            blocks: vec![b],
        }
    };
    let fine_acc = sample(&fine);
    for k in [2u32, 3, 5] {
        let grid = coarse_grid(&fine, k).unwrap();
        let direct = sample(&grid);
        let coarse = coarsen(&fine_acc, k).unwrap();
        assert_eq!(coarse.header.grid, grid);
        let (a, b) = (&coarse.blocks[0].sums, &direct.blocks[0].sums);
        let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= 1e-9 * scale,
                "k = {k}, sum {i}: coarsened {x} vs direct {y}"
            );
        }
    }
}
