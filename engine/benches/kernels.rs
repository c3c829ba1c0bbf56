//! Micro-benchmarks of the two hot kernels on the shipped steady 19° incline (1500 grains):
//! the force pass and the neighbour-list rebuild. `cargo bench -p grains`; not part of the tests.

use grains::{Checkpoint, World};

fn steady() -> World {
    let bytes = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../golden/steady/incline19.ckpt"
    ))
    .expect("shipped checkpoint");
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
        .counter(divan::counter::ItemsCount::new(w.particles.n_mobile))
        .bench_local(|| w.step().unwrap());
}

/// The force pass alone (serial path).
#[divan::bench]
fn force_pass(bencher: divan::Bencher) {
    let w = steady();
    let mut loads = w.particles.loads.clone();
    bencher
        .counter(divan::counter::ItemsCount::new(w.particles.n_mobile))
        .bench_local(|| {
            grains::forces::compute_serial(
                &w.particles.bodies,
                &mut loads,
                &w.nlist,
                &w.domain,
                &w.law,
            )
        });
}

/// A neighbour-list rebuild from the current reference positions.
#[divan::bench]
fn neighbour_rebuild(bencher: divan::Bencher) {
    let w = steady();
    let mut nl = w.nlist.clone();
    bencher
        .counter(divan::counter::ItemsCount::new(w.particles.n_mobile))
        .bench_local(|| {
            nl.build(
                &w.particles.bodies,
                w.particles.n_mobile,
                &w.domain,
                &w.material,
                false,
            )
        });
}
