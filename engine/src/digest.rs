//! Canonical digest of the dynamic state: blake3 over an explicit little-endian encoding
//! (independent of serde/bincode layout), printed as 64 hex characters.
//!
//! Encoding v1, in order: b"grains/state/v1"; step u64; discharged u64; n u64; n_mobile u64;
//! per particle in array order: id u32, x, y, vx, vy, omega, radius, inv_mass, inv_inertia,
//! mass, fx, fy, torque (f64 bit patterns); per particle the reference position x, y;
//! rebuilds u64; rng key `[u8; 32]`, stream u64, word_pos u128; then, only where the state has a
//! moving wall (plane shear; every other scene's digest is unchanged): b"wall", y, v_y, x,
//! moved x, moved y.

use crate::world::WorldState;

/// The canonical digest of a state, as 64 hex characters (encoding v1 above).
pub fn state_digest(s: &WorldState) -> String {
    let mut h = blake3::Hasher::new();
    h.update(b"grains/state/v1");
    let p = &s.particles;
    for v in [s.step, s.discharged, p.len() as u64, p.n_mobile as u64] {
        h.update(&v.to_le_bytes());
    }
    let mut buf = Vec::with_capacity(p.len() * 100);
    for k in 0..p.len() {
        let b = &p.bodies[k];
        let l = &p.loads[k];
        buf.extend_from_slice(&p.ids[k].to_le_bytes());
        for x in [
            b.pos.x,
            b.pos.y,
            b.vel.x,
            b.vel.y,
            b.omega,
            b.radius,
            b.inv_mass,
            b.inv_inertia,
            p.mass[k],
            l.force.x,
            l.force.y,
            l.torque,
        ] {
            buf.extend_from_slice(&x.to_le_bytes());
        }
    }
    for r in &s.ref_pos {
        buf.extend_from_slice(&r.x.to_le_bytes());
        buf.extend_from_slice(&r.y.to_le_bytes());
    }
    h.update(&buf);
    h.update(&s.rebuilds.to_le_bytes());
    h.update(&s.rng.key);
    h.update(&s.rng.stream.to_le_bytes());
    h.update(&s.rng.word_pos.to_le_bytes());
    if let Some(w) = &s.wall {
        h.update(b"wall");
        for x in [w.y, w.vy, w.x, w.moved.x, w.moved.y] {
            h.update(&x.to_le_bytes());
        }
    }
    h.finalize().to_hex().to_string()
}
