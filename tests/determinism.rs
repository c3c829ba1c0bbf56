//! Bits that must not change: restart at any step, thread count, serial vs parallel force path,
//! checkpoint re-serialisation.

mod common;
use common::{round_trip, with_threads};
use grains::{SceneSpec, World};

/// The spec of the test box pile.
fn box_spec(sets: &[(&str, &str)]) -> SceneSpec {
    let mut spec = SceneSpec::builtin("box").unwrap();
    spec.set("n", "300").unwrap();
    for (k, v) in sets {
        spec.set(k, v).unwrap();
    }
    spec
}

/// A box pile whose bottom rows are already on the floor and colliding.
fn settled_box(sets: &[(&str, &str)]) -> World {
    let mut w = box_spec(sets).build().unwrap();
    w.run(50_000).unwrap();
    run_until_contact(&mut w);
    w
}

/// Steps until some contact is active (collisions in a loose pile are intermittent).
fn run_until_contact(w: &mut World) {
    for _ in 0..5000 {
        if w.elastic_energy() > 0.0 {
            return;
        }
        w.step().unwrap();
    }
    panic!("the test system must be in contact");
}

#[test]
fn restart_at_any_step_continues_bit_for_bit() {
    let base = settled_box(&[]);
    for n in [1u64, 2, 17, 250, 1001] {
        let mut straight = base.clone();
        straight.run(2 * n).unwrap();
        let mut restarted = base.clone();
        restarted.run(n).unwrap();
        let mut restarted = round_trip(&box_spec(&[]), &restarted);
        restarted.run(n).unwrap();
        assert_eq!(
            straight.digest(),
            restarted.digest(),
            "restart after {n} steps"
        );
    }
}

#[test]
fn checkpoint_reserialises_byte_for_byte_at_every_step() {
    let mut w = settled_box(&[]);
    for _ in 0..40 {
        w.step().unwrap();
        let spec = box_spec(&[]);
        let bytes = w.checkpoint(&spec, Vec::new()).encode();
        let again = round_trip(&spec, &w).checkpoint(&spec, Vec::new()).encode();
        assert_eq!(bytes, again, "step {}", w.step_number());
    }
}

#[test]
fn serial_and_parallel_force_paths_give_the_same_bits() {
    let serial = settled_box(&[]);
    let parallel = settled_box(&[("parallel_threshold", "0"), ("parallel_min_threads", "1")]);
    assert!(!serial.numerics().parallel && parallel.numerics().parallel);
    let mut a = serial.clone();
    a.run(3000).unwrap();
    for threads in [1, 2, 8] {
        let mut b = parallel.clone();
        with_threads(threads, || b.run(3000).unwrap());
        assert_eq!(a.particles(), b.particles(), "{threads} threads");
    }
}

#[test]
fn thread_count_does_not_change_a_large_run() {
    let mut spec = SceneSpec::builtin("box").unwrap();
    spec.set("n", "20000").unwrap();
    spec.set("length", "400").unwrap();
    // Take the parallel path whatever the thread count (by default it needs 2 threads and
    // 50 000 grains).
    spec.set("parallel_min_threads", "1").unwrap();
    spec.set("parallel_threshold", "20000").unwrap();
    let digests: Vec<String> = [1, 2, 8]
        .into_iter()
        .map(|threads| {
            with_threads(threads, || {
                let mut w = spec.build().unwrap();
                assert!(w.numerics().parallel, "20000 disks take the parallel path");
                w.run(2500).unwrap();
                run_until_contact(&mut w);
                w.run(100).unwrap();
                w.digest()
            })
        })
        .collect();
    assert_eq!(digests[0], digests[1]);
    assert_eq!(digests[0], digests[2]);
}

/// The parallel pass's blocks reproduce the serial bits however the particles are numbered:
/// here the grains are shuffled, so most pairs cross blocks in both directions, and the block
/// size runs from one particle to all of them.
#[test]
fn parallel_blocks_give_the_serial_bits_for_any_block_size() {
    use grains::forces::{compute_parallel_blocks, compute_serial, visit_contacts};
    use grains::particles::Load;
    let mut spec = SceneSpec::builtin("incline").unwrap();
    // The soft numerics (k_n 1e5): softer grains overlap more, so the packed layer has more
    // contacts at any instant than under k_n 1e6.
    spec.apply_numerics(grains::scene::NumericsPreset::Soft)
        .unwrap();
    spec.set("n", "400").unwrap();
    let mut w = spec.build().unwrap();
    // Ten time units: the layer has fallen onto the base and packed.
    w.run((10.0 / w.dt()) as u64).unwrap();
    // Shuffle the mobile grains (a fixed LCG: the test is deterministic).
    let n = w.particles().n_mobile;
    let mut order: Vec<usize> = (0..n).collect();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    for k in (1..n).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1);
        order.swap(k, (state >> 33) as usize % (k + 1));
    }
    // The shuffled copy of the world's disks and its own neighbour lists.
    let mut p = w.particles().clone();
    let bodies: Vec<_> = order.iter().map(|&o| p.bodies[o]).collect();
    p.bodies[..n].copy_from_slice(&bodies);
    let mut nlist = w.nlist().clone();
    nlist.set_reference(&p.bodies);
    nlist.build(&p.bodies, n, w.domain(), true);
    let mut contacts = 0;
    visit_contacts(&p.bodies, n, &nlist, w.domain(), w.law(), |_| contacts += 1);
    assert!(contacts > n / 2, "a packed layer: {contacts} contacts");
    let bits = |l: &[Load]| -> Vec<[u64; 3]> {
        l.iter()
            .map(|l| [l.force.x.to_bits(), l.force.y.to_bits(), l.torque.to_bits()])
            .collect()
    };
    let len = p.len();
    let mut serial = vec![Load::default(); len];
    let serial_watch = compute_serial(&p.bodies, &mut serial, &nlist, w.domain(), w.law());
    for block in [1, 7, 64, 100, 4096] {
        for threads in [1, 2] {
            let mut parallel = vec![Load::default(); len];
            let watch = with_threads(threads, || {
                compute_parallel_blocks(
                    &p.bodies,
                    &mut parallel,
                    &nlist,
                    w.domain(),
                    w.law(),
                    block,
                )
            });
            assert_eq!(
                bits(&serial),
                bits(&parallel),
                "block {block}, {threads} threads"
            );
            assert_eq!(serial_watch, watch);
        }
    }
}

/// A small silo that discharges within a few thousand steps (soft numerics).
fn discharging_silo(sets: &[(&str, &str)]) -> (SceneSpec, World) {
    let mut spec = SceneSpec::builtin("silo").unwrap();
    for (k, v) in [
        ("n", "200"),
        ("fill_height", "6"),
        ("orifice", "8"),
        ("width", "20"),
        ("kn", "1e5"),
        ("dt_over_tc", "0.05"),
    ]
    .iter()
    .chain(sets)
    {
        spec.set(k, v).unwrap();
    }
    let mut w = spec.build().unwrap();
    // About 6000 steps; bounded so that a jammed orifice fails instead of hanging.
    for _ in 0..100 {
        if w.discharged() >= 20 {
            return (spec, w);
        }
        w.run(500).unwrap();
    }
    panic!("the test silo discharged only {} grains", w.discharged())
}

/// Reinserted grains update the neighbour list in place (`NeighborList::reinsert`); a restored
/// world rebuilds it from the stored references. Both must give the same list, so a restart
/// across reinsertions — and at the very step of one — continues bit for bit, and the
/// parallel path (which reads the gather lists reinsert rebuilds) gives the serial bits.
#[test]
fn a_discharging_silo_restarted_at_any_step_continues_bit_for_bit() {
    let (spec, base) = discharging_silo(&[]);
    let mut straight = base.clone();
    let (mut at_reinsertion, mut without_rebuild) = (0, 0);
    for _ in 0..3000 {
        let before = straight.discharged();
        let rebuilds = straight.nlist().rebuilds;
        straight.step().unwrap();
        if straight.discharged() > before {
            at_reinsertion += 1;
            // The skin test may rebuild in the same step; the reinsertion alone never does.
            without_rebuild += usize::from(straight.nlist().rebuilds == rebuilds);
            let mut restored = round_trip(&spec, &straight);
            let (r, s) = (&restored.nlist(), &straight.nlist());
            assert_eq!((&r.pairs, &r.pair_start), (&s.pairs, &s.pair_start));
            assert_eq!(
                (&r.wall_pairs, &r.wall_start),
                (&s.wall_pairs, &s.wall_start)
            );
            assert_eq!(r.ref_pos, s.ref_pos);
            // Restored at the very step of a reinsertion, it goes on in the same bits.
            let mut ahead = straight.clone();
            ahead.run(50).unwrap();
            restored.run(50).unwrap();
            assert_eq!(
                restored.digest(),
                ahead.digest(),
                "50 steps after a reinsertion"
            );
        }
    }
    assert!(
        at_reinsertion >= 3 && without_rebuild >= 1,
        "the test silo must discharge between rebuilds: {at_reinsertion} reinsertions, \
         {without_rebuild} without a rebuild"
    );
    for n in [1u64, 333, 1500] {
        let mut a = base.clone();
        a.run(2 * n).unwrap();
        let mut b = base.clone();
        b.run(n).unwrap();
        let mut b = round_trip(&spec, &b);
        b.run(n).unwrap();
        assert_eq!(a.digest(), b.digest(), "restart after {n} steps");
    }
    let (_, parallel) =
        discharging_silo(&[("parallel_threshold", "0"), ("parallel_min_threads", "1")]);
    let (mut a, mut b) = (base.clone(), parallel);
    a.run(3000).unwrap();
    with_threads(2, || b.run(3000).unwrap());
    assert_eq!(
        a.particles(),
        b.particles(),
        "parallel path through reinsertions"
    );
}
