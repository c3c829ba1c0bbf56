//! Scene invariants that are cheap to check: the silo keeps its grains and reinserts them at
//! free spots; nothing enters the intruder; the bumpy base holds the layer.

use grains::domain::Wall;
use grains::SceneSpec;

fn scene(name: &str, sets: &[(&str, &str)]) -> grains::World {
    let mut spec = SceneSpec::builtin(name).unwrap();
    for (k, v) in sets {
        spec.set(k, v).unwrap();
    }
    spec.build().unwrap()
}

#[test]
fn silo_keeps_its_grains_and_reinserts_them_where_nothing_overlaps() {
    let mut w = scene(
        "silo",
        &[
            ("n", "400"),
            ("fill_height", "8"),
            ("orifice", "10"),
            ("width", "30"),
        ],
    );
    let n = w.particles().n_mobile;
    let insert_y = w.domain().exit.as_ref().unwrap().insert_y;
    let mut seen = 0;
    // 6 time units: the first grains fall 4 d through the orifice after about 3.
    for _ in 0..150_000 {
        let before = w.discharged();
        let heights: Vec<f64> = w.particles().bodies[..n].iter().map(|b| b.pos.y).collect();
        w.step().unwrap();
        assert_eq!(w.particles().n_mobile, n);
        if w.discharged() > before {
            for (i, b) in w.particles().bodies[..n].iter().enumerate() {
                // The reinserted grain jumped from below the base to the insertion height.
                if heights[i] < 0.0 && b.pos.y >= insert_y - 0.01 {
                    seen += 1;
                    for (k, o) in w.particles().bodies[..n].iter().enumerate() {
                        if k != i {
                            let mut dx = b.pos.x - o.pos.x;
                            dx -= w.domain().length * (dx / w.domain().length).round();
                            let d = (dx * dx + (b.pos.y - o.pos.y).powi(2)).sqrt();
                            assert!(
                                d >= b.radius + o.radius,
                                "reinserted grain {i} overlaps {k}"
                            );
                        }
                    }
                }
            }
        }
    }
    assert!(
        w.discharged() > 20,
        "the silo must discharge: {} grains",
        w.discharged()
    );
    assert!(seen > 0, "no reinsertion was observed");
}

#[test]
fn no_grain_enters_the_intruder_and_none_falls_through_the_base() {
    let mut w = scene("intruder", &[("n", "600")]);
    let Wall::Circle { center, radius } = w.domain().walls[0].clone() else {
        panic!("the intruder is a circle wall")
    };
    for _ in 0..40 {
        w.run(2000).unwrap();
        for b in &w.particles().bodies[..w.particles().n_mobile] {
            let mut d = b.pos - center;
            d.x -= w.domain().length * (d.x / w.domain().length).round();
            assert!(
                d.length() > radius + b.radius - 0.01,
                "a grain is inside the intruder"
            );
            assert!(b.pos.y > 0.0, "a grain fell through the bumpy base");
        }
    }
}
