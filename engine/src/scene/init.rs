//! Starting a scene from a packing made elsewhere (`grains run --init FILE.csv`). The CLI parses
//! the rows; this module validates the whole packing against the scene before anything runs.
//! If the file has no fixed disks, the scene's own base (if it has one) is used.

use super::Setting;
use crate::error::EngineError;
use crate::particles::Disk;
use crate::rng::Rng;
use crate::scene::SceneSpec;
use crate::world::World;
use glam::DVec2;

/// Overlap (in d) between two disks of an init file above which the file is refused.
pub const INIT_OVERLAP_TOLERANCE: f64 = 0.01;

/// One row of a particle CSV file (`id,x,y,vx,vy,omega,radius,fixed`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleRow {
    /// Line number in the file (for error messages).
    pub line: usize,
    /// The disk's id as files count it (unique, from 1, as LAMMPS and OVITO count atoms): the
    /// engine's id + 1.
    pub id: u32,
    /// The disk: position and radius in d, velocity in √(g d), angular velocity in √(g/d).
    pub disk: Disk,
    /// Whether the disk is fixed (part of a base) rather than mobile.
    pub fixed: bool,
}

impl SceneSpec {
    /// Validates `rows` against this scene and builds the world at step 0, with the spec it is
    /// a world of: this one with `n` taken from the file (the number of mobile rows).
    pub fn world_from_rows(&self, rows: &[ParticleRow]) -> Result<(SceneSpec, World), EngineError> {
        if self
            .geometry
            .incline()
            .is_some_and(|g| g.start_speed != 0.0)
        {
            return Err(EngineError::Scene(
                "start_speed gives the scene's own preparation a flowing start; an init file \
                 brings its own velocities: leave start_speed at 0 with --init"
                    .into(),
            ));
        }
        let mut spec = self.clone();
        let mobile: Vec<&ParticleRow> = rows.iter().filter(|r| !r.fixed).collect();
        if mobile.is_empty() {
            return Err(EngineError::Scene(
                "init file has no mobile grains (fixed = 0)".into(),
            ));
        }
        spec.n = mobile.len() as u32;
        spec.validate()?;
        let domain = spec.domain();
        let mut seen = std::collections::BTreeSet::new();
        for r in rows {
            let at = |m: String| {
                EngineError::Scene(format!("init file line {} (id {}): {m}", r.line, r.id))
            };
            if r.id == 0 {
                return Err(at(
                    "id 0: ids count from 1 (as in LAMMPS); a file written by a grains export \
                     that counted from 0 needs 1 added to every id"
                        .into(),
                ));
            }
            if !seen.insert(r.id) {
                return Err(at("duplicate id".into()));
            }
            let d = &r.disk;
            if let Some(m) = crate::particles::disk_problem(d.pos, d.vel, d.omega, d.radius) {
                return Err(at(m));
            }
            if d.pos.y < domain.y_low || d.pos.y > domain.y_high {
                return Err(at(format!(
                    "y = {} outside the domain {} <= y <= {}",
                    d.pos.y, domain.y_low, domain.y_high
                )));
            }
            // The silo's side walls bound x: a grain beyond them is not wrapped back in.
            if self.kind() == crate::scene::SceneKind::Silo
                && !(0.0..=domain.length).contains(&d.pos.x)
            {
                return Err(at(format!(
                    "x = {} outside the silo's walls 0 <= x <= {}",
                    d.pos.x, domain.length
                )));
            }
            for (k, w) in domain.walls.iter().enumerate() {
                let dist = [-domain.length, 0.0, domain.length]
                    .iter()
                    .map(|s| w.normal_and_distance(d.pos + DVec2::new(*s, 0.0)).1)
                    .fold(f64::INFINITY, f64::min);
                if !r.fixed && dist < d.radius - INIT_OVERLAP_TOLERANCE {
                    return Err(at(format!("overlaps wall {k} by {:.4} d", d.radius - dist)));
                }
            }
        }
        let mut fixed: Vec<Disk> = rows.iter().filter(|r| r.fixed).map(|r| r.disk).collect();
        if fixed.is_empty() {
            fixed = spec.fixed_disks();
        }
        let mobile_disks: Vec<Disk> = mobile.iter().map(|r| r.disk).collect();
        check_overlaps(rows, &mobile_disks, &fixed, domain.length)?;
        let mut world = spec.world_from_disks(&mobile_disks, &fixed, Rng::new(spec.seed, 0))?;
        // Keep the file's ids (mobile first, then fixed, in file order), counted from 0 inside.
        let ids: Vec<u32> = mobile
            .iter()
            .map(|r| r.id - 1)
            .chain(rows.iter().filter(|r| r.fixed).map(|r| r.id - 1))
            .collect();
        if ids.len() == world.particles.len() {
            world.particles.ids = ids;
        }
        Ok((spec, world))
    }
}

/// Refuses pairs overlapping by more than the tolerance (cell-sorted, O(N)).
fn check_overlaps(
    rows: &[ParticleRow],
    mobile: &[Disk],
    fixed: &[Disk],
    length: f64,
) -> Result<(), EngineError> {
    let all: Vec<&Disk> = mobile.iter().chain(fixed).collect();
    let r_max = all.iter().fold(0.0f64, |m, d| m.max(d.radius));
    let cell = (2.0 * r_max).max(1e-9);
    let nx = ((length / cell) as i64).max(1);
    let key = |p: DVec2| {
        let x = p.x - libm::floor(p.x / length) * length;
        (
            ((x / cell) as i64).min(nx - 1),
            libm::floor(p.y / cell) as i64,
        )
    };
    let mut cells: std::collections::BTreeMap<(i64, i64), Vec<usize>> = Default::default();
    for (k, d) in all.iter().enumerate() {
        cells.entry(key(d.pos)).or_default().push(k);
    }
    let line_of = |k: usize| -> String {
        if k < mobile.len() {
            let r = rows.iter().filter(|r| !r.fixed).nth(k).expect("mobile row");
            format!("line {} (id {})", r.line, r.id)
        } else {
            rows.iter()
                .filter(|r| r.fixed)
                .nth(k - mobile.len())
                .map_or_else(
                    || format!("base disk {}", k - mobile.len()),
                    |r| format!("line {} (id {})", r.line, r.id),
                )
        }
    };
    for (k, d) in all.iter().enumerate() {
        let (cx, cy) = key(d.pos);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let c = ((cx + dx).rem_euclid(nx), cy + dy);
                for &m in cells.get(&c).map(|v| v.as_slice()).unwrap_or(&[]) {
                    if m <= k || (k >= mobile.len() && m >= mobile.len()) {
                        continue;
                    }
                    let mut ddx = d.pos.x - all[m].pos.x;
                    ddx -= length * libm::round(ddx / length);
                    let dist = DVec2::new(ddx, d.pos.y - all[m].pos.y).length();
                    let overlap = d.radius + all[m].radius - dist;
                    if overlap > INIT_OVERLAP_TOLERANCE {
                        return Err(EngineError::Scene(format!(
                            "init file {} overlaps {} by {:.4} d (tolerance {} d)",
                            line_of(k),
                            line_of(m),
                            overlap,
                            INIT_OVERLAP_TOLERANCE
                        )));
                    }
                }
            }
        }
    }
    Ok(())
}

impl World {
    /// This world's particles as init rows (mobile first, then fixed), the `--init` format.
    pub fn rows(&self) -> Vec<ParticleRow> {
        let p = &self.particles;
        (0..p.len())
            .map(|k| {
                let b = &p.bodies[k];
                ParticleRow {
                    line: k + 2,
                    id: p.ids[k] + 1,
                    disk: Disk {
                        pos: DVec2::new(self.domain.wrap_x(b.pos.x), b.pos.y),
                        vel: b.vel,
                        omega: b.omega,
                        radius: b.radius,
                    },
                    fixed: p.is_fixed(k),
                }
            })
            .collect()
    }

    /// A world `copies` times as wide, made of side-by-side copies of this one (a periodic state
    /// tiles seamlessly): the benchmark's way to a large flowing system without a long warm-up.
    /// Returns the wider world with its spec.
    pub fn tiled(&self, spec: &SceneSpec, copies: u32) -> Result<(SceneSpec, World), EngineError> {
        let mut spec = spec.clone();
        let length = self.domain.length;
        spec.apply(Setting::Length(length * copies as f64))?;
        let rows = self.rows();
        let n = rows.len() as u32;
        let mut tiled = Vec::with_capacity(rows.len() * copies as usize);
        for c in 0..copies {
            for r in &rows {
                let mut t = *r;
                t.id = r.id + c * n;
                t.disk.pos.x += c as f64 * length;
                tiled.push(t);
            }
        }
        spec.world_from_rows(&tiled)
    }
}
