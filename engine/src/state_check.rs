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

/// How far outside [0, length) a mobile disk's x may lie, in d (twice the largest skin).
pub const X_MARGIN: f64 = 2.0;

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
        let load = &p.loads[k];
        if !(load.force.is_finite() && load.torque.is_finite()) {
            return Err(at(format!(
                "load ({}, {}; torque {}) must be finite numbers",
                load.force.x, load.force.y, load.torque
            )));
        }
        // Positions are wrapped into [0, length) at every neighbour rebuild and move less
        // than the skin (<= 1 d) between two: a disk farther out is not of this scene's period.
        if !p.is_fixed(k) && (b.pos.x < -X_MARGIN || b.pos.x > domain.length + X_MARGIN) {
            return Err(at(format!(
                "x = {} outside the scene's period: allowed -{X_MARGIN} <= x <= length + \
                 {X_MARGIN} = {} d",
                b.pos.x,
                domain.length + X_MARGIN
            )));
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
    if spec.geometry.incline().is_some() && p.n_mobile == n {
        return Err(bad(format!(
            "the scene is a {} on a bumpy base of fixed disks, the state holds no fixed disk",
            spec.kind().name()
        )));
    }
    check_contacts(spec, state, &domain, &bad)?;
    Ok(())
}

/// Refuses disks that overlap each other (not two fixed ones) or a wall by more than twice
/// the run's fault threshold `max_overlap` (a step faults past it; the stored positions may
/// have moved on a little since the force pass): grains placed inside each other.
fn check_contacts(
    spec: &SceneSpec,
    state: &WorldState,
    domain: &crate::domain::Domain,
    bad: &dyn Fn(String) -> EngineError,
) -> Result<(), EngineError> {
    let p = &state.particles;
    let limit = 2.0 * spec.numerics.max_overlap;
    let length = domain.length;
    let name = |k: usize| format!("disk {k} (id {})", p.ids[k]);
    for (k, b) in p.bodies[..p.n_mobile].iter().enumerate() {
        for (j, w) in domain.walls.iter().enumerate() {
            let dist = [-length, 0.0, length]
                .iter()
                .map(|s| w.normal_and_distance(b.pos + DVec2::new(*s, 0.0)).1)
                .fold(f64::INFINITY, f64::min);
            if b.radius - dist > limit {
                return Err(bad(format!(
                    "{} overlaps wall {j} by {:.4} d: allowed at most 2 max_overlap = {limit} d",
                    name(k),
                    b.radius - dist
                )));
            }
        }
    }
    // Pairs, by a cell grid of side 2 r_max (x periodic over the domain's length).
    let r_max = p.bodies.iter().fold(0.0f64, |m, b| m.max(b.radius));
    let cell = (2.0 * r_max).max(1e-9);
    let nx = ((length / cell) as i64).clamp(1, 1 << 40);
    let key = |q: DVec2| {
        let x = q.x - libm::floor(q.x / length) * length;
        (
            ((x / cell) as i64).clamp(0, nx - 1),
            libm::floor(q.y / cell) as i64,
        )
    };
    let mut cells: std::collections::BTreeMap<(i64, i64), Vec<usize>> = Default::default();
    for (k, b) in p.bodies.iter().enumerate() {
        cells.entry(key(b.pos)).or_default().push(k);
    }
    let mobile = p.n_mobile;
    for (k, b) in p.bodies.iter().enumerate() {
        let (cx, cy) = key(b.pos);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let c = ((cx + dx).rem_euclid(nx), cy + dy);
                for &m in cells.get(&c).map(|v| v.as_slice()).unwrap_or(&[]) {
                    if m <= k || (k >= mobile && m >= mobile) {
                        continue;
                    }
                    let o = &p.bodies[m];
                    let mut ddx = b.pos.x - o.pos.x;
                    ddx -= length * libm::round(ddx / length);
                    let dist = DVec2::new(ddx, b.pos.y - o.pos.y).length();
                    let overlap = b.radius + o.radius - dist;
                    if overlap > limit {
                        return Err(bad(format!(
                            "{} overlaps {} by {overlap:.4} d: allowed at most 2 max_overlap = \
                             {limit} d",
                            name(k),
                            name(m)
                        )));
                    }
                }
            }
        }
    }
    Ok(())
}
