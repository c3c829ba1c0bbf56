//! The per-cell sums an accumulator block holds (`Sum`), and how one grain's or one contact's
//! weighted share is added to a cell's sums (the same for every kernel).

use crate::forces::{visit_contacts, ContactRecord};
use crate::world::World;

/// Index of each per-cell sum.
#[derive(Clone, Copy, Debug)]
#[repr(usize)]
pub enum Sum {
    /// Σ area of grains inside the cell.
    Area,
    /// Σ w (number).
    Number,
    /// Σ m w.
    Mass,
    /// Σ m w v (x, y).
    MomX,
    /// Σ m w v_y.
    MomY,
    /// Σ m w v⊗v (xx, xy, yy).
    VvXX,
    /// Σ m w v_x v_y.
    VvXY,
    /// Σ m w v_y v_y.
    VvYY,
    /// Σ m w v⊗δr, δr = position − cell centre (v_x δx, v_x δy, v_y δx, v_y δy).
    VrXX,
    /// Σ m w v_x δy.
    VrXY,
    /// Σ m w v_y δx.
    VrYX,
    /// Σ m w v_y δy.
    VrYY,
    /// Σ m w δr (x, y).
    RX,
    /// Σ m w δy.
    RY,
    /// Σ m w δr⊗δr (xx, xy, yy).
    RrXX,
    /// Σ m w δx δy.
    RrXY,
    /// Σ m w δy δy.
    RrYY,
    /// Σ f ⊗ r_ij × (fraction of the branch in the cell): (f_x r_x, f_x r_y, f_y r_x, f_y r_y).
    FrXX,
    /// Σ f_x r_y × (fraction of the branch in the cell).
    FrXY,
    /// Σ f_y r_x × (fraction of the branch in the cell).
    FrYX,
    /// Σ f_y r_y × (fraction of the branch in the cell).
    FrYY,
}

/// Number of per-cell sums (the variants of `Sum`).
pub const SUMS: usize = 21;

/// Calls `f` for every active contact of the snapshot `world` (pair order, then walls).
pub fn each_contact(world: &World, f: impl FnMut(ContactRecord)) {
    let p = &world.particles;
    visit_contacts(
        &p.bodies,
        p.n_mobile,
        &world.nlist,
        &world.domain,
        &world.law,
        f,
    );
}

/// Adds a grain's share to a cell's sums: `mw` = m × its weight `w` there, `area` its area
/// share (φ's area fraction), `v` its velocity, `r` its offset from the cell centre.
pub fn add_point(s: &mut [f64], mw: f64, area: f64, v: (f64, f64), w: f64, r: (f64, f64)) {
    let ((vx, vy), (rx, ry)) = (v, r);
    s[Sum::Area as usize] += area;
    s[Sum::Number as usize] += w;
    s[Sum::Mass as usize] += mw;
    s[Sum::MomX as usize] += mw * vx;
    s[Sum::MomY as usize] += mw * vy;
    s[Sum::VvXX as usize] += mw * vx * vx;
    s[Sum::VvXY as usize] += mw * vx * vy;
    s[Sum::VvYY as usize] += mw * vy * vy;
    s[Sum::VrXX as usize] += mw * vx * rx;
    s[Sum::VrXY as usize] += mw * vx * ry;
    s[Sum::VrYX as usize] += mw * vy * rx;
    s[Sum::VrYY as usize] += mw * vy * ry;
    s[Sum::RX as usize] += mw * rx;
    s[Sum::RY as usize] += mw * ry;
    s[Sum::RrXX as usize] += mw * rx * rx;
    s[Sum::RrXY as usize] += mw * rx * ry;
    s[Sum::RrYY as usize] += mw * ry * ry;
}

/// Adds a contact's share to a cell's sums: force `f`, branch vector `r`, weight `frac` (the
/// box's fraction of the branch in the cell; a smooth kernel's line integral × cell area).
pub fn add_contact(s: &mut [f64], f: (f64, f64), r: (f64, f64), frac: f64) {
    let ((fx, fy), (rx, ry)) = (f, r);
    s[Sum::FrXX as usize] += fx * rx * frac;
    s[Sum::FrXY as usize] += fx * ry * frac;
    s[Sum::FrYX as usize] += fy * rx * frac;
    s[Sum::FrYY as usize] += fy * ry * frac;
}
