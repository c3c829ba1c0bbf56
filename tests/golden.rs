//! Golden digests of short runs of every built-in scene (golden/digests.toml) and an insta
//! snapshot of a readable run summary (snapshots/). Both are checked in debug and in release;
//! neither is ever rewritten by CI.
//!
//! Regenerate golden digests (only for a deliberate change of the bits, said in the commit):
//!     GRAINS_BLESS_GOLDEN=1 cargo test --release --test golden
//! Review snapshot changes:  cargo insta review  (or INSTA_UPDATE=always, then inspect the diff)

use grains::{SceneSpec, World};
use serde::{Deserialize, Serialize};

#[derive(Serialize, Deserialize)]
struct Golden {
    case: Vec<Case>,
}

#[derive(Serialize, Deserialize)]
struct Case {
    scene: String,
    set: Vec<String>,
    steps: u64,
    digest: String,
}

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/golden/digests.toml");

fn run_case(scene: &str, set: &[String], steps: u64) -> World {
    let mut spec = SceneSpec::builtin(scene).unwrap();
    for kv in set {
        let (k, v) = kv.split_once('=').unwrap();
        spec.set(k, v).unwrap();
    }
    let mut w = spec.build().unwrap();
    w.run(steps).unwrap();
    w
}

/// The cases, when blessing from scratch.
fn default_cases() -> Vec<Case> {
    let c = |scene: &str, set: &[&str], steps| Case {
        scene: scene.into(),
        set: set.iter().map(|s| s.to_string()).collect(),
        steps,
        digest: String::new(),
    };
    // Each case runs long enough for contacts (with the floor, the base, the intruder, the silo
    // base and orifice edges, and between grains) to shape the bits.
    vec![
        c("box", &["n=300"], 60_000),
        c("box", &["n=20000", "length=400"], 2500),
        c("incline", &["n=200"], 40_000),
        c("intruder", &["n=300"], 40_000),
        c(
            "silo",
            &["n=400", "fill_height=8", "orifice=10", "width=30"],
            30_000,
        ),
        c("incline", &["n=200", "scheme=symplectic-euler"], 40_000),
        // A soft silo discharging 61 grains: reinsertion and the silo's sorted pair rows.
        c(
            "silo",
            &[
                "n=200",
                "fill_height=6",
                "orifice=8",
                "width=20",
                "kn=1e5",
                "dt_over_tc=0.05",
            ],
            20_000,
        ),
        // Simple shear: the moving top wall (compressed onto the grains, then sheared).
        c(
            "plane-shear",
            &["n=200", "length=12", "shear_speed=5"],
            40_000,
        ),
    ]
}

#[test]
fn golden_digests_match() {
    if std::env::var("GRAINS_BLESS_GOLDEN").as_deref() == Ok("1") {
        let mut cases = default_cases();
        for c in &mut cases {
            c.digest = run_case(&c.scene, &c.set, c.steps).digest();
        }
        let text = format!(
            "# Golden state digests of short runs. Regenerate ONLY for a deliberate change of the bits:\n\
             #   GRAINS_BLESS_GOLDEN=1 cargo test --release --test golden\n{}",
            toml::to_string(&Golden { case: cases }).unwrap()
        );
        std::fs::write(GOLDEN, text).unwrap();
        return;
    }
    let text = std::fs::read_to_string(GOLDEN).expect("golden/digests.toml exists");
    let golden: Golden = toml::from_str(&text).unwrap();
    assert!(!golden.case.is_empty());
    let mut failures = Vec::new();
    for c in &golden.case {
        let got = run_case(&c.scene, &c.set, c.steps).digest();
        if got != c.digest {
            failures.push(format!(
                "{} {:?} {} steps: golden {} got {}",
                c.scene, c.set, c.steps, c.digest, got
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "golden digest mismatch:\n{}",
        failures.join("\n")
    );
}

#[test]
fn short_run_summary_snapshot() {
    let w = run_case("box", &["n=100".into()], 30_000);
    let p = &w.particles();
    let v = p.mean_velocity();
    let summary = format!(
        "scene: {}\nsteps: {}\ntime: {:?}\ndt: {:?}\nn_mobile: {}\nkinetic_energy: {:?}\nmean_velocity: ({:?}, {:?})\n\
         elastic_energy: {:?}\nneighbor_rebuilds: {}\nfirst_grain: x = {:?}, y = {:?}, omega = {:?}\ndigest: {}\n",
        "box",
        w.step_number(),
        w.time(),
        w.dt(),
        p.n_mobile,
        p.kinetic_energy(),
        v.x,
        v.y,
        w.elastic_energy(),
        w.nlist().rebuilds,
        p.bodies[0].pos.x,
        p.bodies[0].pos.y,
        p.bodies[0].omega,
        w.digest()
    );
    insta::with_settings!({snapshot_path => "../snapshots", prepend_module_to_snapshot => false}, {
        insta::assert_snapshot!("box_short_run", summary);
    });
}
