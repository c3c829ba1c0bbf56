//! Loose initial placement shared by the scene preparations: a square lattice of spacing
//! `2 r_max + 0.2 d`, filled row by row from the bottom, each disk jittered by at most 0.08 d
//! (so no two ever touch) and given a small random velocity; lattice spots rejected by `keep`
//! (inside an obstacle) are skipped. Everything is drawn from the scene's rng in a fixed order.

use crate::error::EngineError;
use crate::particles::Disk;
use crate::rng::Rng;
use crate::scene::SceneSpec;
use glam::DVec2;

/// Gap added to the largest diameter to get the lattice spacing.
const LATTICE_GAP: f64 = 0.2;
/// Largest jitter of a lattice spot in each direction (< LATTICE_GAP / 2).
const JITTER: f64 = 0.08;
/// Scale of the random initial velocity components, in sqrt(g d).
const VELOCITY_SCALE: f64 = 0.5;

/// Spacing of the loose lattice, in d: the largest diameter plus a gap of 0.2 d.
pub fn lattice_spacing(spec: &SceneSpec) -> f64 {
    2.0 * spec.max_radius() + LATTICE_GAP
}

/// Height the lattice needs for `n` disks across a period `length` starting at `y0`.
pub fn lattice_top(spec: &SceneSpec, length: f64, y0: f64, n: usize) -> f64 {
    let s = lattice_spacing(spec);
    let columns = ((length / s) as usize).max(1);
    let rows = n.div_ceil(columns);
    y0 + rows as f64 * s
}

/// Places `n` mobile disks above `y0` over x in [0, length).
pub fn loose_lattice(
    spec: &SceneSpec,
    rng: &mut Rng,
    length: f64,
    y0: f64,
    y_max: f64,
    keep: impl Fn(DVec2, f64) -> bool,
) -> Result<Vec<Disk>, EngineError> {
    let n = spec.n as usize;
    let s = lattice_spacing(spec);
    let columns = (length / s) as usize;
    if columns == 0 {
        return Err(EngineError::input(
            "length",
            length,
            &format!(">= {s} d (one lattice spacing)"),
        ));
    }
    let dx = length / columns as f64;
    let mut disks = Vec::with_capacity(n);
    let mut row = 0usize;
    while disks.len() < n {
        let y = y0 + (row as f64 + 0.5) * s;
        if y + s > y_max {
            return Err(EngineError::input(
                "n",
                spec.n,
                &format!(
                    "at most {} grains fit in the loose initial lattice of this scene",
                    disks.len()
                ),
            ));
        }
        for c in 0..columns {
            if disks.len() == n {
                break;
            }
            let radius = spec.draw_radius(rng);
            let jx = rng.range(-JITTER, JITTER);
            let jy = rng.range(-JITTER, JITTER);
            let vx = rng.range(-VELOCITY_SCALE, VELOCITY_SCALE);
            let vy = rng.range(-VELOCITY_SCALE, VELOCITY_SCALE);
            let pos = DVec2::new((c as f64 + 0.5) * dx + jx, y + jy);
            if keep(pos, radius) {
                disks.push(Disk {
                    pos,
                    vel: DVec2::new(vx, vy),
                    omega: 0.0,
                    radius,
                });
            }
        }
        row += 1;
    }
    Ok(disks)
}
