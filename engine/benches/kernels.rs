//! Micro-benchmarks of the hot kernels on the shipped steady 19° incline (1500 grains): one
//! step, the force pass, the neighbour-list rebuild and the integration passes. `cargo bench -p grains`; not part of the tests.
//! `GRAINS_BENCH_STATE=PATH.ckpt` measures on another state (e.g. a dense silo).

use grains::{Checkpoint, World};

fn steady() -> World {
    // GRAINS_BENCH_STATE: another checkpoint to measure on (default the shipped 19° state); a
    // relative path is taken from the workspace root (cargo runs benches in engine/).
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let path = std::env::var("GRAINS_BENCH_STATE")
        .map(|p| root.join(p))
        .unwrap_or_else(|_| root.join("golden/steady/incline19.ckpt"));
    let bytes = std::fs::read(&path).expect("readable checkpoint");
    World::restore(&Checkpoint::decode(&bytes).expect("valid checkpoint")).expect("restores")
}

fn main() {
    divan::main();
}

/// One full step (integration, skin test, forces) on the steady state.
#[divan::bench]
fn step(bencher: divan::Bencher) {
    let mut w = steady();
    bencher
        .counter(divan::counter::ItemsCount::new(w.particles().n_mobile))
        .bench_local(|| w.step().unwrap());
}

/// The force pass alone (serial path).
#[divan::bench]
fn force_pass(bencher: divan::Bencher) {
    let w = steady();
    let mut loads = w.particles().loads.clone();
    bencher
        .counter(divan::counter::ItemsCount::new(w.particles().n_mobile))
        .bench_local(|| {
            grains::forces::compute_serial(
                &w.particles().bodies,
                &mut loads,
                w.nlist(),
                w.domain(),
                w.law(),
            )
        });
}

/// A neighbour-list rebuild from the current reference positions.
#[divan::bench]
fn neighbour_rebuild(bencher: divan::Bencher) {
    let w = steady();
    let mut nl = w.nlist().clone();
    bencher
        .counter(divan::counter::ItemsCount::new(w.particles().n_mobile))
        .bench_local(|| {
            nl.build(
                &w.particles().bodies,
                w.particles().n_mobile,
                w.domain(),
                false,
            )
        });
}

/// The two velocity-Verlet passes around the force computation (no forces in between).
#[divan::bench]
fn integration_passes(bencher: divan::Bencher) {
    let w = steady();
    let n = w.particles().n_mobile;
    let mut bodies = w.particles().bodies.clone();
    let mut loads = w.particles().loads.clone();
    let mut half = vec![grains::integrator::HalfStep::default(); n];
    let refs = w.nlist().ref_pos.clone();
    let scheme = grains::integrator::Scheme::VelocityVerlet;
    bencher
        .counter(divan::counter::ItemsCount::new(n))
        .bench_local(|| {
            let far = grains::integrator::before_forces(
                scheme,
                &mut bodies[..n],
                &mut loads[..n],
                &mut half,
                &refs[..n],
                1e9,
                w.gravity(),
                w.dt(),
                false,
            );
            let ok = grains::integrator::after_forces(
                scheme,
                &mut bodies[..n],
                &loads[..n],
                &half,
                (-1e9, 1e9),
                w.gravity(),
                w.dt(),
                false,
            );
            (far, ok)
        });
}
