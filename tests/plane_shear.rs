//! The plane-shear scene: its moving wall restarts bit for bit from a checkpoint at any step and
//! gives the same bits for any thread count and force path; the wall holds the set pressure
//! (the bottom wall carries P per length on time average) and the grains shear between the
//! walls with a roughly linear mean velocity profile.

mod common;
use common::{round_trip, with_threads};
use grains::{SceneSpec, World};

fn shear_spec(sets: &[(&str, &str)]) -> SceneSpec {
    let mut spec = SceneSpec::builtin("plane-shear").unwrap();
    spec.apply_numerics(grains::scene::NumericsPreset::Fast)
        .unwrap();
    spec.set("n", "200").unwrap();
    spec.set("length", "12").unwrap();
    for (k, v) in sets {
        spec.set(k, v).unwrap();
    }
    spec
}

/// The wall's disks are the last ones; the bottom wall's come right before them.
fn wall_ranges(spec: &SceneSpec, w: &World) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
    let first = spec.wall_drive().unwrap().first;
    (w.particles().n_mobile..first, first..w.particles().len())
}

#[test]
fn the_moving_wall_restarts_bit_for_bit_at_any_step() {
    let spec = shear_spec(&[]);
    let mut base = spec.build().unwrap();
    // Past the first compression: the wall rests on the grains and rebuilds are frequent.
    base.run(8000).unwrap();
    assert!(base.wall().unwrap().moved.x != 0.0 || base.wall().unwrap().x != 0.0);
    for n in [1u64, 2, 17, 250, 1001] {
        let mut straight = base.clone();
        straight.run(2 * n).unwrap();
        let mut restarted = base.clone();
        restarted.run(n).unwrap();
        let mut restarted = round_trip(&spec, &restarted);
        let mut again = base.clone();
        again.run(n).unwrap();
        assert_eq!(restarted.wall(), again.wall());
        restarted.run(n).unwrap();
        assert_eq!(
            straight.digest(),
            restarted.digest(),
            "restart after {n} steps"
        );
        assert_eq!(straight.wall(), restarted.wall());
    }
    // The state of a wall scene is written as checkpoint format 3, byte for byte again.
    let bytes = base.checkpoint(&spec, Vec::new()).encode();
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()), 3);
    let again = round_trip(&spec, &base)
        .checkpoint(&spec, Vec::new())
        .encode();
    assert_eq!(bytes, again);
}

#[test]
fn a_scene_without_a_moving_wall_still_writes_checkpoint_format_2() {
    let spec = SceneSpec::builtin("box").unwrap();
    let w = spec.build().unwrap();
    assert!(w.wall().is_none());
    let bytes = w.checkpoint(&spec, Vec::new()).encode();
    assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()), 2);
    assert_eq!(round_trip(&spec, &w).digest(), w.digest());
}

#[test]
fn the_moving_wall_gives_the_same_bits_for_any_thread_count_and_force_path() {
    let serial = shear_spec(&[]);
    let parallel = shear_spec(&[("parallel_threshold", "0"), ("parallel_min_threads", "1")]);
    let mut a = serial.build().unwrap();
    assert!(!a.numerics().parallel);
    a.run(6000).unwrap();
    for threads in [1, 2, 8] {
        let digest = with_threads(threads, || {
            let mut b = parallel.build().unwrap();
            assert!(b.numerics().parallel);
            b.run(6000).unwrap();
            b.digest()
        });
        assert_eq!(a.digest(), digest, "{threads} threads");
    }
}

#[test]
fn the_wall_disks_move_rigidly_at_the_wall_velocity() {
    let spec = shear_spec(&[]);
    let mut w = spec.build().unwrap();
    let (_, top) = wall_ranges(&spec, &w);
    let start: Vec<_> = w.particles().bodies[top.clone()]
        .iter()
        .map(|b| b.pos)
        .collect();
    w.run(3000).unwrap();
    let wall = w.wall().unwrap();
    let length = 12.0;
    for (b, p0) in w.particles().bodies[top].iter().zip(&start) {
        assert_eq!(b.vel, glam::DVec2::new(2.0, wall.vy));
        let dy = b.pos.y - p0.y;
        assert!((dy - wall.y).abs() < 1e-9, "{dy} against {}", wall.y);
        let dx = b.pos.x - p0.x - wall.x;
        let dx = dx - (dx / length).round() * length;
        assert!(dx.abs() < 1e-9, "x off by {dx}");
    }
}

/// With the top wall held at P and the grains sheared steadily, the bottom wall carries P per
/// length on time average (1 %), and the mean x velocity rises roughly linearly from 0 to V.
#[test]
fn the_bottom_wall_carries_the_set_pressure_and_the_profile_is_linear() {
    let (pressure, speed) = (100.0, 5.0);
    let spec = shear_spec(&[("shear_speed", "5")]);
    let mut w = spec.build().unwrap();
    let (bottom, top) = wall_ranges(&spec, &w);
    let length = 12.0;
    // Transient: the compression and a strain of about 2 (gap ~ 16 d, γ̇ ~ 0.3).
    w.run(60_000).unwrap();
    let (mut force, mut samples) = (0.0, 0u64);
    let bins = 8;
    let (mut vsum, mut count) = (vec![0.0; bins], vec![0u64; bins]);
    let y_bottom = 0.15;
    for step in 0..150_000u64 {
        w.step().unwrap();
        let mut f = 0.0;
        for l in &w.particles().loads[bottom.clone()] {
            f += l.force.y;
        }
        force += f;
        samples += 1;
        if step % 100 == 0 {
            let y_top = w.particles().bodies[top.clone()]
                .iter()
                .map(|b| b.pos.y)
                .sum::<f64>()
                / top.len() as f64;
            for b in &w.particles().bodies[..w.particles().n_mobile] {
                let s = (b.pos.y - y_bottom) / (y_top - y_bottom);
                let k = ((s * bins as f64) as usize).min(bins - 1);
                vsum[k] += b.vel.x;
                count[k] += 1;
            }
        }
    }
    let p_bottom = -force / samples as f64 / length;
    assert!(
        (p_bottom - pressure).abs() < 0.01 * pressure,
        "bottom wall pressure {p_bottom} against the set {pressure}"
    );
    let v: Vec<f64> = vsum
        .iter()
        .zip(&count)
        .map(|(s, &c)| s / c as f64)
        .collect();
    eprintln!("bottom wall pressure {p_bottom} (set {pressure}); v_x profile {v:?}");
    // Linear-ish: each bin within 0.15 V of the line from 0 to V (wall slip included), and
    // increasing from the bottom half to the top half.
    for (k, vk) in v.iter().enumerate() {
        let line = speed * (k as f64 + 0.5) / bins as f64;
        assert!(
            (vk - line).abs() < 0.15 * speed,
            "bin {k}: v_x = {vk} against the line's {line} (profile {v:?})"
        );
    }
    assert!(v[..bins / 2].iter().sum::<f64>() < v[bins / 2..].iter().sum::<f64>());
}
