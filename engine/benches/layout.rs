//! What a structure-of-arrays hot state would buy the integration passes (issue 18, item 3):
//! the two velocity-Verlet passes as the engine runs them (64-byte `Body`, `Load`, `HalfStep`)
//! against the same arithmetic, in the same order, over separate arrays (position, velocity,
//! ω, 1/m, 1/I; force, torque; half-step velocity and ω): pass 1 no longer drags the radius
//! along, pass 2 reads only what the final kick and the health check need. The bodies are
//! the shipped steady 19° incline's (1500 grains) and, for the size the memory bound rules,
//! the same repeated to 1e6. Setup checks that both layouts give the same bits.
//! `cargo bench -p grains --bench layout`; a prototype, not part of the tests.

use glam::DVec2;
use grains::integrator::{after_forces, before_forces, HalfStep, Scheme};
use grains::particles::{Body, Load};
use grains::{Checkpoint, World};

fn main() {
    divan::main();
}

const SIZES: [usize; 2] = [1, 667];

fn steady() -> World {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let bytes = std::fs::read(root.join("golden/steady/incline19.ckpt")).expect("checkpoint");
    World::restore(&Checkpoint::decode(&bytes).expect("valid")).expect("restores")
}

/// The engine's arrays, the mobile grains repeated `copies` times.
struct Aos {
    bodies: Vec<Body>,
    loads: Vec<Load>,
    half: Vec<HalfStep>,
    refs: Vec<DVec2>,
    gravity: DVec2,
    dt: f64,
}

fn aos(copies: usize) -> Aos {
    let w = steady();
    let n = w.particles().n_mobile;
    let rep = |k: usize| k % n;
    let m = n * copies;
    Aos {
        bodies: (0..m).map(|k| w.particles().bodies[rep(k)]).collect(),
        loads: (0..m).map(|k| w.particles().loads[rep(k)]).collect(),
        half: vec![HalfStep::default(); m],
        refs: (0..m).map(|k| w.nlist().ref_pos[rep(k)]).collect(),
        gravity: w.gravity(),
        dt: w.dt(),
    }
}

/// The same state split into one array per field.
struct Soa {
    pos: Vec<DVec2>,
    vel: Vec<DVec2>,
    omega: Vec<f64>,
    inv_mass: Vec<f64>,
    inv_inertia: Vec<f64>,
    force: Vec<DVec2>,
    torque: Vec<f64>,
    half_vel: Vec<DVec2>,
    half_omega: Vec<f64>,
    refs: Vec<DVec2>,
}

fn soa(a: &Aos) -> Soa {
    Soa {
        pos: a.bodies.iter().map(|b| b.pos).collect(),
        vel: a.bodies.iter().map(|b| b.vel).collect(),
        omega: a.bodies.iter().map(|b| b.omega).collect(),
        inv_mass: a.bodies.iter().map(|b| b.inv_mass).collect(),
        inv_inertia: a.bodies.iter().map(|b| b.inv_inertia).collect(),
        force: a.loads.iter().map(|l| l.force).collect(),
        torque: a.loads.iter().map(|l| l.torque).collect(),
        half_vel: vec![DVec2::ZERO; a.bodies.len()],
        half_omega: vec![0.0; a.bodies.len()],
        refs: a.refs.clone(),
    }
}

fn aos_passes(a: &mut Aos) -> (bool, bool) {
    let far = before_forces(
        Scheme::VelocityVerlet,
        &mut a.bodies,
        &mut a.loads,
        &mut a.half,
        &a.refs,
        1e9,
        a.gravity,
        a.dt,
        false,
    );
    let ok = after_forces(
        Scheme::VelocityVerlet,
        &mut a.bodies,
        &a.loads,
        &a.half,
        (-1e9, 1e9),
        a.gravity,
        a.dt,
        false,
    );
    (far, ok)
}

/// `before_forces` and `after_forces` of velocity Verlet, field by field, same operations.
fn soa_passes(s: &mut Soa, gravity: DVec2, dt: f64) -> (bool, bool) {
    let (h, limit_sq) = (0.5 * dt, 1e9);
    let mut far = false;
    let n = s.pos.len();
    // Every slice cut to n up front: the compiler drops the bounds checks.
    let (pos, vel, omega) = (&mut s.pos[..n], &mut s.vel[..n], &mut s.omega[..n]);
    let (inv_mass, inv_inertia) = (&s.inv_mass[..n], &s.inv_inertia[..n]);
    let (force, torque) = (&mut s.force[..n], &mut s.torque[..n]);
    let (half_vel, half_omega, refs) = (&mut s.half_vel[..n], &mut s.half_omega[..n], &s.refs[..n]);
    for k in 0..n {
        let a = force[k] * inv_mass[k] + gravity;
        let alpha = torque[k] * inv_inertia[k];
        force[k] = DVec2::ZERO;
        torque[k] = 0.0;
        let hv = vel[k] + h * a;
        let ho = omega[k] + h * alpha;
        half_vel[k] = hv;
        half_omega[k] = ho;
        pos[k] += dt * hv;
        vel[k] = hv + h * a;
        omega[k] = ho + h * alpha;
        far |= (pos[k] - refs[k]).length_squared() > limit_sq;
    }
    let mut bad = false;
    for k in 0..n {
        vel[k] = half_vel[k] + h * (force[k] * inv_mass[k] + gravity);
        omega[k] = half_omega[k] + h * (torque[k] * inv_inertia[k]);
        let (p, v) = (pos[k], vel[k]);
        bad |= !(p.y >= -1e9 && p.y <= 1e9 && (p.x + v.x + v.y + omega[k]) * 0.0 == 0.0);
    }
    (far, !bad)
}

#[divan::bench(args = SIZES)]
fn passes_array_of_bodies(bencher: divan::Bencher, copies: usize) {
    let mut a = aos(copies);
    bencher
        .counter(divan::counter::ItemsCount::new(a.bodies.len()))
        .bench_local(|| aos_passes(&mut a));
}

#[divan::bench(args = SIZES)]
fn passes_array_per_field(bencher: divan::Bencher, copies: usize) {
    let mut a = aos(copies);
    let mut s = soa(&a);
    // Same bits after a few steps (loads kept between them: the passes' own zeroing).
    for _ in 0..3 {
        aos_passes(&mut a);
        soa_passes(&mut s, a.gravity, a.dt);
    }
    for (k, b) in a.bodies.iter().enumerate() {
        assert!(b.pos == s.pos[k] && b.vel == s.vel[k] && b.omega == s.omega[k]);
    }
    let (g, dt) = (a.gravity, a.dt);
    bencher
        .counter(divan::counter::ItemsCount::new(s.pos.len()))
        .bench_local(|| soa_passes(&mut s, g, dt));
}
