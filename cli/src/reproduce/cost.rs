//! The plan and its cost, printed before anything runs: per case the replicas, settle window
//! (minimum to maximum: steady-state detection decides), averaging time and grains, and the
//! core-hours these take at the particle-step rate measured here and now on a flowing state.

use crate::error::CliResult;
use grains::reproduce::{Case, Profile, Start};
use grains::World;
use std::path::Path;
use std::time::Instant;

/// Particle-steps per second of one core on a flowing incline of this profile's numerics.
fn measured_rate(profile: Profile, steady_dir: &Path) -> CliResult<f64> {
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("../golden/steady/incline19.ckpt");
    let quick = steady_dir.join("incline-19.5.ckpt");
    let from = match profile {
        Profile::Paper => golden,
        _ => quick,
    };
    let mut world = match crate::files::read_checkpoint(&from) {
        Ok(ck) => World::restore(&ck)?,
        Err(_) => {
            // No flowing state at hand: a fresh incline after a short settle (dilute, so the
            // estimate is optimistic; said below).
            let mut spec = grains::SceneSpec::builtin("incline")?;
            spec.apply_profile(profile.numerics())?;
            let mut w = spec.build()?;
            for _ in 0..2000 {
                w.step()?;
            }
            w
        }
    };
    let steps = 3000;
    let t = Instant::now();
    for _ in 0..steps {
        world.step()?;
    }
    Ok(steps as f64 * world.particles.n_mobile as f64 / t.elapsed().as_secs_f64().max(1e-9))
}

pub fn print_plan(cases: &[Case], profile: Profile, steady_dir: &Path) -> CliResult<()> {
    let rate = measured_rate(profile, steady_dir)?;
    let threads = rayon::current_num_threads() as f64;
    println!("measured rate {rate:.3e} particle-steps/s per core ({threads} threads)");
    println!(
        "{:<16} {:>8} {:>16} {:>9} {:>6} {:>14}",
        "case", "replicas", "settle (min-max)", "average", "grains", "core-hours"
    );
    let (mut lo_total, mut hi_total) = (0.0, 0.0);
    let mut per_scene: Vec<(String, f64, f64)> = Vec::new();
    for c in cases {
        let spec = c.spec(profile)?;
        let dt = spec.build()?.dt();
        let a = &c.averaging;
        let (min, max) = match (c.start, a.steady) {
            (Start::Steady, Some(s)) => (s.window * s.windows as f64, s.max_settle),
            (_, Some(s)) => (a.settle_time.max(s.window * s.windows as f64), s.max_settle),
            (_, None) => (a.settle_time, a.settle_time),
        };
        let core_h = |settle: f64| {
            c.replicas as f64 * (settle + a.average_time) / dt * spec.n as f64 / rate / 3600.0
        };
        let (lo, hi) = (core_h(min), core_h(max));
        lo_total += lo;
        hi_total += hi;
        let scene = c.geometry.name().to_string();
        match per_scene.iter_mut().find(|s| s.0 == scene) {
            Some(s) => {
                s.1 += lo;
                s.2 += hi;
            }
            None => per_scene.push((scene, lo, hi)),
        }
        println!(
            "{:<16} {:>8} {:>16} {:>9} {:>6} {:>6.2}-{:<7.2}",
            c.name,
            c.replicas,
            format!("{min}-{max}"),
            a.average_time,
            spec.n,
            lo,
            hi
        );
    }
    for (scene, lo, hi) in &per_scene {
        println!("  {scene:<10} {lo:.2}-{hi:.2} core-hours");
    }
    println!(
        "estimated cost: {lo_total:.2}-{hi_total:.2} core-hours, {:.2}-{:.2} hours on {threads} threads",
        lo_total / threads,
        hi_total / threads
    );
    Ok(())
}
