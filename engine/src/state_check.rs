//! One validator for a state, whatever its source: a scene's preparation, an `--init` file, a
//! checkpoint (whose checksum only proves the bytes are the ones written, not that whoever wrote
//! them wrote a valid state: blake3 is not a MAC, anyone can reseal a file). Each refusal is one
//! line, worded the same for every source; only the location prefix differs ("init file line
//! 12 (id 3)", "checkpoint disk 7 (id 7)").

use crate::error::EngineError;
pub use crate::particles::{disk_problem, MAX_RADIUS, MIN_RADIUS};
use crate::scene::SceneSpec;
use crate::world::WorldState;
use glam::DVec2;

/// The largest step a state may be at: simulated time `step · dt` stays exact in f64 and the
/// step counter cannot wrap within any run.
pub const MAX_STEP: u64 = 1 << 53;

/// Refuses a state that no run of `spec` could have produced: arrays of different lengths, a
/// grain count other than the spec's, duplicate ids, a bad disk, masses that do not match the
/// radii and density, a moving fixed disk, a disk outside the domain, non-finite reference
/// positions or a step counter near overflow.
pub fn validate_state(
    spec: &SceneSpec,
    state: &WorldState,
    source: &str,
) -> Result<(), EngineError> {
    let bad = |m: String| EngineError::Scene(format!("{source}: {m}"));
    let p = &state.particles;
    let n = p.bodies.len();
    if p.loads.len() != n || p.ids.len() != n || p.mass.len() != n || state.ref_pos.len() != n {
        return Err(bad(format!(
            "inconsistent arrays ({n} disks, {} loads, {} ids, {} masses, {} reference positions)",
            p.loads.len(),
            p.ids.len(),
            p.mass.len(),
            state.ref_pos.len()
        )));
    }
    if p.n_mobile != spec.n as usize || p.n_mobile > n {
        return Err(bad(format!(
            "the scene spec says n = {} grains, the state holds {} mobile of {n} disks",
            spec.n, p.n_mobile
        )));
    }
    if state.step > MAX_STEP {
        return Err(bad(format!(
            "step {} beyond the largest allowed 2^53",
            state.step
        )));
    }
    let mut ids = p.ids.clone();
    ids.sort_unstable();
    if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
        return Err(bad(format!("duplicate id {}", w[0])));
    }
    let drive = spec.wall_drive();
    if drive.is_some() != state.wall.is_some() {
        return Err(bad(format!(
            "the scene {} a moving wall, the state {}",
            if drive.is_some() { "has" } else { "has no" },
            if state.wall.is_some() {
                "holds one"
            } else {
                "holds none"
            }
        )));
    }
    // The moving wall's disks move at (V, v_w); every other fixed disk is at rest.
    let (wall_first, wall_vel) = match (&drive, &state.wall) {
        (Some(d), Some(w)) => {
            let finite = w.y.is_finite() && w.vy.is_finite() && w.x.is_finite();
            if !(finite && w.moved.is_finite() && d.first >= p.n_mobile && d.first <= n) {
                return Err(bad(format!(
                    "the moving wall's state is not finite or its disks ({}..{n}) are not fixed \
                     disks",
                    d.first
                )));
            }
            (d.first, DVec2::new(d.speed, w.vy))
        }
        _ => (n, DVec2::ZERO),
    };
    let domain = spec.domain();
    let density = spec.material.density;
    for (k, b) in p.bodies.iter().enumerate() {
        let at = |m: String| bad(format!("disk {k} (id {}): {m}", p.ids[k]));
        if let Some(m) = disk_problem(b.pos, b.vel, b.omega, b.radius) {
            return Err(at(m));
        }
        if !state.ref_pos[k].is_finite() {
            return Err(at("reference position must be finite".into()));
        }
        if b.pos.y < domain.y_low || b.pos.y > domain.y_high {
            return Err(at(format!(
                "y = {} outside the domain {} <= y <= {}",
                b.pos.y, domain.y_low, domain.y_high
            )));
        }
        let mass = density * std::f64::consts::PI * b.radius * b.radius;
        let consistent =
            |x: f64, want: f64| x.is_finite() && (x - want).abs() <= 1e-12 * want.abs();
        if !consistent(p.mass[k], mass) {
            return Err(at(format!(
                "mass {} is not density · π r² = {mass} of its radius",
                p.mass[k]
            )));
        }
        if p.is_fixed(k) {
            let vel = if k >= wall_first {
                wall_vel
            } else {
                DVec2::ZERO
            };
            if b.inv_mass != 0.0 || b.inv_inertia != 0.0 || b.vel != vel || b.omega != 0.0 {
                return Err(at(
                    "a fixed disk must have zero inverse mass, inverse inertia and velocity (the \
                     moving wall's: its velocity)"
                        .into(),
                ));
            }
        } else {
            let inertia = crate::material::Material::disk_inertia(mass, b.radius);
            if !(consistent(b.inv_mass, 1.0 / mass) && consistent(b.inv_inertia, 1.0 / inertia)) {
                return Err(at(format!(
                    "inverse mass {} and inverse inertia {} are not those of its radius and \
                     density ({} and {})",
                    b.inv_mass,
                    b.inv_inertia,
                    1.0 / mass,
                    1.0 / inertia
                )));
            }
        }
    }
    Ok(())
}
