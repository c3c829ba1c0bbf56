//! `World` = particles + domain + material + neighbour list + rng + clock, and `step()`.
//! Everything the next step reads is either in `WorldState` (checkpointed) or in its
//! `WorldConfig` (numerics, material, domain, gravity: a pure function of the scene spec, which
//! the world does not keep) or a function of the state (the neighbour list, rebuilt from the
//! stored reference positions). The stages of a step: integrate, the exit (`exit.rs`),
//! neighbours, forces, integrate, health checks.

use crate::contact::ContactLaw;
use crate::domain::Domain;
use crate::error::EngineError;
use crate::exit;
use crate::forces::{self, OverlapWatch};
use crate::integrator::{self, HalfStep};
use crate::material::Material;
use crate::neighbors::NeighborList;
use crate::numerics::{self, Numerics, NumericsSpec};
use crate::particles::{Body, Particles};
use crate::rng::{Rng, RngState};
use crate::wall_drive::{self, WallDrive, WallState};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// The dynamic state: what a checkpoint stores besides the scene spec.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldState {
    /// Steps taken since step 0.
    pub step: u64,
    /// Every disk: hot data, loads of the last force pass, ids and masses.
    pub particles: Particles,
    /// The neighbour list's reference positions, in d (where each disk was at the last rebuild,
    /// or where a grain was put back since): the list is rebuilt from these on restore.
    pub ref_pos: Vec<DVec2>,
    /// Neighbour-list rebuilds since step 0 (bookkeeping, but part of the state and its digest).
    pub rebuilds: u64,
    /// The world's random stream (it draws where a discharged grain goes back in).
    pub rng: RngState,
    /// Grains that left through the exit and were reinserted, since step 0.
    pub discharged: u64,
    /// The moving wall (plane shear's top wall); None in every other scene, and then neither
    /// checkpointed in a new format nor hashed (`checkpoint.rs`, `digest.rs`).
    pub wall: Option<WallState>,
}

/// Phases of a step, in the order `step_phased` reports their ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// The passes before and after the force computation (reported twice per step).
    Integrate,
    /// The neighbour list: rebuilt, or grains put back by the exit stage.
    Neighbors,
    /// The force pass.
    Forces,
    /// The health checks (faults, overlap limit) that end a step.
    Other,
}

/// What a world is made of besides its state (`SceneSpec::world_config` makes it).
#[derive(Clone, Debug)]
pub struct WorldConfig {
    /// The numerical settings, resolved against the particles when the world is made.
    pub numerics: NumericsSpec,
    /// The contact-law parameters.
    pub material: Material,
    /// Periodic length, escape bounds, walls and exit.
    pub domain: Domain,
    /// Gravitational acceleration in g (tilted by θ on the incline).
    pub gravity: DVec2,
    /// The moving wall's drive, where the scene has one (`wall_drive.rs`).
    pub drive: Option<WallDrive>,
}

/// A running simulation: its configuration, its state and the scratch of a step. `step()`
/// advances it by one fixed timestep; `state()` is what a checkpoint keeps.
#[derive(Clone, Debug)]
pub struct World {
    /// The contact-law parameters.
    pub(crate) material: Material,
    /// The force-law constants derived from `material` (read once per force pass).
    pub(crate) law: ContactLaw,
    /// Periodic length, escape bounds, walls and exit.
    pub(crate) domain: Domain,
    /// Gravitational acceleration in g.
    pub(crate) gravity: DVec2,
    /// The resolved numerics: dt in sqrt(d/g), scheme, overlap limit, force path.
    pub(crate) numerics: Numerics,
    /// All disks: mobile in `0..n_mobile`, fixed after.
    pub(crate) particles: Particles,
    /// Verlet neighbour lists (a function of the state's reference positions).
    pub(crate) nlist: NeighborList,
    /// The world's random stream.
    pub(crate) rng: Rng,
    /// Steps taken since step 0.
    pub(crate) step: u64,
    /// Grains that left through the exit and were reinserted, since step 0.
    pub(crate) discharged: u64,
    /// The moving wall's drive (from the spec) and state, where the scene has one.
    pub(crate) drive: Option<WallDrive>,
    /// The moving wall's position and velocity (None without a moving wall).
    pub(crate) wall: Option<WallState>,
    /// Scratch: the wall's half-step velocity between the two passes of a step.
    wall_half: f64,
    half_step: Vec<HalfStep>,
    /// Scratch: the grains the exit stage put back in this step.
    reinserted: Vec<usize>,
    /// The largest overlap of the last force pass, in d.
    pub(crate) last_watch: OverlapWatch,
}

impl World {
    /// A world at step 0 from its configuration and initial particles (positions need not be
    /// wrapped).
    pub fn new(config: WorldConfig, particles: Particles, rng: Rng) -> Result<World, EngineError> {
        let wall = config.drive.map(|_| WallState::default());
        let mut w = World::assemble(config, particles, rng, 0, 0, wall)?;
        w.wrap_positions();
        w.nlist.set_reference(&w.particles.bodies);
        if let (Some(drive), Some(wall)) = (&w.drive, &w.wall) {
            wall_drive::place_disks(drive, wall, &mut w.particles.bodies, &w.nlist.ref_pos);
        }
        w.rebuild();
        w.compute_forces();
        w.check_overlap(0)?;
        Ok(w)
    }

    /// A world continuing exactly from a stored state, unchecked: `World::restore` (a checkpoint)
    /// and the branch of a replica validate the state against its spec first.
    pub(crate) fn from_state(config: WorldConfig, state: WorldState) -> Result<World, EngineError> {
        if state.ref_pos.len() != state.particles.len() {
            return Err(EngineError::File(
                "checkpoint state is inconsistent: reference positions do not match particles"
                    .into(),
            ));
        }
        if config.drive.is_some() != state.wall.is_some() {
            return Err(EngineError::File(format!(
                "checkpoint state is inconsistent: the scene {} a moving wall, the state {}",
                if config.drive.is_some() {
                    "has"
                } else {
                    "has no"
                },
                if state.wall.is_some() {
                    "holds one"
                } else {
                    "holds none"
                }
            )));
        }
        let mut w = World::assemble(
            config,
            state.particles,
            Rng::from_state(&state.rng),
            state.step,
            state.discharged,
            state.wall,
        )?;
        w.nlist.ref_pos = state.ref_pos;
        w.rebuild();
        w.nlist.rebuilds = state.rebuilds;
        Ok(w)
    }

    fn assemble(
        config: WorldConfig,
        particles: Particles,
        rng: Rng,
        step: u64,
        discharged: u64,
        wall: Option<WallState>,
    ) -> Result<World, EngineError> {
        let WorldConfig {
            numerics,
            material,
            domain,
            gravity,
            drive,
        } = config;
        if let Some(d) = &drive {
            if !(d.first >= particles.n_mobile && d.first <= particles.len()) {
                return Err(EngineError::Scene(format!(
                    "the moving wall's disks start at index {}, outside the fixed disks {}..{}",
                    d.first,
                    particles.n_mobile,
                    particles.len()
                )));
            }
        }
        material.validate()?;
        let skin = numerics.skin;
        if !(skin.is_finite() && skin > 0.0 && skin <= 1.0) {
            return Err(EngineError::input("skin", skin, "0 < skin <= 1 (in d)"));
        }
        domain.validate(NeighborList::cutoff(&particles.bodies, skin))?;
        let numerics = numerics::resolve(&numerics, &material, &particles)?;
        let reinserts = domain.exit.is_some();
        Ok(World {
            law: ContactLaw::new(&material),
            material,
            domain,
            gravity,
            numerics,
            nlist: NeighborList::new(skin, reinserts),
            particles,
            rng,
            step,
            discharged,
            drive,
            wall,
            wall_half: 0.0,
            half_step: Vec::new(),
            reinserted: Vec::new(),
            last_watch: OverlapWatch::default(),
        })
    }

    /// The dynamic state (a copy): what a checkpoint stores and the digest hashes.
    pub fn state(&self) -> WorldState {
        WorldState {
            step: self.step,
            particles: self.particles.clone(),
            ref_pos: self.nlist.ref_pos.clone(),
            rebuilds: self.nlist.rebuilds,
            rng: self.rng.state(),
            discharged: self.discharged,
            wall: self.wall,
        }
    }

    /// Simulated time, step × dt, in sqrt(d/g).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.numerics.dt
    }

    /// The timestep, in sqrt(d/g).
    pub fn dt(&self) -> f64 {
        self.numerics.dt
    }

    /// Advances one timestep. On a fault the state is left as it was found faulty; callers
    /// that must keep the last good state keep a copy (see the CLI's run loop).
    pub fn step(&mut self) -> Result<(), EngineError> {
        self.step_phased(&mut |_| {})
    }

    /// `step()` that reports the end of each phase to `observe` (the CLI's bench takes wall
    /// clock readings there; nothing it does can reach the state).
    #[inline(always)]
    pub fn step_phased(&mut self, observe: &mut impl FnMut(Phase)) -> Result<(), EngineError> {
        let n_mobile = self.particles.n_mobile;
        let dt = self.numerics.dt;
        let scheme = self.numerics.scheme;
        let parallel = self.numerics.parallel;
        self.half_step.resize(n_mobile, HalfStep::default());
        let half_skin = 0.5 * self.nlist.skin;
        let moved_far = integrator::before_forces(
            scheme,
            &mut self.particles.bodies[..n_mobile],
            &mut self.particles.loads[..n_mobile],
            &mut self.half_step,
            &self.nlist.ref_pos[..n_mobile],
            half_skin * half_skin,
            self.gravity,
            dt,
            parallel,
        );
        let mut moved_far = moved_far;
        if let (Some(drive), Some(wall)) = (&self.drive, &mut self.wall) {
            let (half, far) = wall_drive::before_forces(
                scheme,
                drive,
                wall,
                &mut self.particles.bodies,
                &self.particles.loads,
                &self.nlist.ref_pos,
                half_skin * half_skin,
                self.domain.length,
                dt,
            );
            self.wall_half = half;
            moved_far |= far;
        }
        let mut moved = std::mem::take(&mut self.reinserted);
        moved.clear();
        self.discharged += exit::reinsert_exited(
            &mut self.particles,
            &mut self.half_step,
            &self.domain,
            &mut self.rng,
            &mut moved,
        );
        observe(Phase::Integrate);
        if moved_far {
            self.wrap_positions();
            self.nlist.set_reference(&self.particles.bodies);
            if let Some(wall) = &mut self.wall {
                wall.moved = DVec2::ZERO;
            }
            self.rebuild();
            self.nlist.rebuilds += 1;
        } else {
            // A reinserted grain is at rest at a free spot above the pile: its pairs are
            // replaced, the other grains keep their references (the list a rebuild from the
            // same references gives: `NeighborList::reinsert`).
            for &g in &moved {
                self.nlist.reinsert(
                    g,
                    self.particles.bodies[g].pos,
                    &self.particles.bodies,
                    n_mobile,
                    &self.domain,
                );
            }
            if parallel && !moved.is_empty() {
                // Once per step, not per grain put back.
                self.nlist.build_gather(self.particles.len());
            }
        }
        self.reinserted = moved;
        observe(Phase::Neighbors);
        self.compute_forces();
        observe(Phase::Forces);
        let health = integrator::after_forces(
            scheme,
            &mut self.particles.bodies[..n_mobile],
            &self.particles.loads[..n_mobile],
            &self.half_step,
            (self.domain.y_low, self.domain.y_high),
            self.gravity,
            dt,
            parallel,
        );
        if let (Some(drive), Some(wall)) = (&self.drive, &mut self.wall) {
            wall_drive::after_forces(
                scheme,
                drive,
                wall,
                &mut self.particles.bodies,
                &self.particles.loads,
                self.wall_half,
                dt,
            );
        }
        let health = health && self.wall.is_none_or(|w| (w.y + w.vy) * 0.0 == 0.0);
        observe(Phase::Integrate);
        self.step += 1;
        let checked = if health {
            self.check_overlap(self.step)
        } else {
            self.check_faults()
        };
        observe(Phase::Other);
        checked
    }

    /// Elastic energy stored in the normal springs of all current contacts, ½ k_n δ².
    pub fn elastic_energy(&self) -> f64 {
        let b = &self.particles.bodies;
        let nl = &self.nlist;
        let mut e = 0.0;
        for i in 0..self.particles.n_mobile {
            for p in &nl.pairs[nl.pair_start[i] as usize..nl.pair_start[i + 1] as usize] {
                let d = b[i].pos - (b[p.j as usize].pos + DVec2::new(p.shift, 0.0));
                let overlap = b[i].radius + b[p.j as usize].radius - d.length();
                if overlap > 0.0 {
                    e += 0.5 * self.material.kn * overlap * overlap;
                }
            }
            for w in &nl.wall_pairs[nl.wall_start[i] as usize..nl.wall_start[i + 1] as usize] {
                let wall = &self.domain.walls[w.wall as usize];
                let (_, dist) = wall.normal_and_distance(b[i].pos + DVec2::new(w.shift, 0.0));
                let overlap = b[i].radius - dist;
                if overlap > 0.0 {
                    e += 0.5 * self.material.kn * overlap * overlap;
                }
            }
        }
        e
    }

    /// Runs `steps` steps, stopping at the first fault.
    pub fn run(&mut self, steps: u64) -> Result<(), EngineError> {
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
    }

    /// Rebuilds the neighbour lists from the stored reference positions.
    fn rebuild(&mut self) {
        let n_mobile = self.particles.n_mobile;
        self.nlist.build(
            &self.particles.bodies,
            n_mobile,
            &self.domain,
            self.numerics.parallel,
        );
    }

    fn wrap_positions(&mut self) {
        let n_mobile = self.particles.n_mobile;
        for b in &mut self.particles.bodies[..n_mobile] {
            b.pos.x = self.domain.wrap_x(b.pos.x);
        }
        // The moving wall's disks too (they are wrapped only here, like the grains, so the
        // periodic shifts the list stores stay right between rebuilds).
        if let Some(drive) = &self.drive {
            for b in &mut self.particles.bodies[drive.first..] {
                b.pos.x = self.domain.wrap_x(b.pos.x);
            }
        }
    }

    fn compute_forces(&mut self) {
        let p = &mut self.particles;
        self.last_watch = if self.numerics.parallel {
            forces::compute_parallel(
                &p.bodies,
                &mut p.loads,
                &self.nlist,
                &self.domain,
                &self.law,
            )
        } else {
            forces::compute_serial(
                &p.bodies,
                &mut p.loads,
                &self.nlist,
                &self.domain,
                &self.law,
            )
        };
    }

    /// Finds and names the body that failed the health check (slow path).
    fn check_faults(&self) -> Result<(), EngineError> {
        if let (Some(drive), Some(w)) = (&self.drive, &self.wall) {
            if (w.y + w.vy) * 0.0 != 0.0 {
                return Err(EngineError::Fault {
                    step: self.step,
                    particle: self.particles.ids[drive.first.min(self.particles.len() - 1)],
                    cause: "the moving wall's height or velocity is not finite: the timestep is                             too large or its mass too small"
                        .into(),
                });
            }
        }
        let fault = |particle: usize, cause: String| EngineError::Fault {
            step: self.step,
            particle: self.particles.ids[particle],
            cause,
        };
        for (i, b) in self.particles.bodies[..self.particles.n_mobile]
            .iter()
            .enumerate()
        {
            if !body_is_finite(b) {
                return Err(fault(
                    i,
                    "position or velocity is not finite (NaN/inf): the timestep is too large or the \
                     packing is broken"
                        .into(),
                ));
            }
            if b.pos.y < self.domain.y_low || b.pos.y > self.domain.y_high {
                return Err(fault(
                    i,
                    format!(
                        "escaped the domain at y = {:.4} (allowed {} <= y <= {})",
                        b.pos.y, self.domain.y_low, self.domain.y_high
                    ),
                ));
            }
        }
        self.check_overlap(self.step)
    }

    fn check_overlap(&self, step: u64) -> Result<(), EngineError> {
        let w = self.last_watch;
        if w.max_overlap > self.numerics.max_overlap {
            let (k, overlap) =
                forces::worst_overlap_particle(&self.particles.bodies, &self.nlist, &self.domain);
            return Err(EngineError::Fault {
                step,
                particle: self.particles.ids[k],
                cause: format!(
                    "overlap {overlap:.4} d exceeds the limit {} d (max_overlap): stiffness too low, \
                     timestep too large, or grains placed inside each other",
                    self.numerics.max_overlap
                ),
            });
        }
        Ok(())
    }
}

fn body_is_finite(b: &Body) -> bool {
    b.pos.is_finite() && b.vel.is_finite() && b.omega.is_finite()
}

/// Read access to a world's state and configuration. The fields are the engine's own: a world
/// changes only by stepping (`step`, `run`, `grains::observe::step_observed`) or by being
/// restored, so what its state means (the step count matching the clock, the neighbour lists
/// matching the reference positions) cannot be broken from outside.
impl World {
    /// The contact-law parameters.
    pub fn material(&self) -> &Material {
        &self.material
    }
    /// The force-law constants derived from the material.
    pub fn law(&self) -> &ContactLaw {
        &self.law
    }
    /// Periodic length, escape bounds, walls and exit.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }
    /// Gravitational acceleration in g.
    pub fn gravity(&self) -> DVec2 {
        self.gravity
    }
    /// The resolved numerics: dt in sqrt(d/g), scheme, overlap limit, force path.
    pub fn numerics(&self) -> &Numerics {
        &self.numerics
    }
    /// All disks: mobile in `0..n_mobile`, fixed after.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }
    /// The Verlet neighbour lists.
    pub fn nlist(&self) -> &NeighborList {
        &self.nlist
    }
    /// The world's random stream.
    pub fn rng(&self) -> &Rng {
        &self.rng
    }
    /// Steps taken since step 0.
    pub fn step_number(&self) -> u64 {
        self.step
    }
    /// Grains that left through the exit and were reinserted, since step 0.
    pub fn discharged(&self) -> u64 {
        self.discharged
    }
    /// The moving wall's drive, where the scene has one (plane shear).
    pub fn drive(&self) -> Option<&WallDrive> {
        self.drive.as_ref()
    }
    /// The moving wall's position and velocity, where the scene has one.
    pub fn wall(&self) -> Option<&WallState> {
        self.wall.as_ref()
    }
    /// The largest overlap of the last force pass, in d.
    pub fn last_watch(&self) -> &OverlapWatch {
        &self.last_watch
    }
}
