//! The plan and its cost, printed before anything runs: per case the replicas, settle window
//! (minimum to maximum: steady-state detection decides), averaging time and grains, and the
//! core-hours these take at the particle-step rate measured here and now on a flowing state.

use crate::error::CliResult;
use grains::World;
use grains_study::reproduce::plan::steady_file;
use grains_study::reproduce::{Case, Profile};
use std::path::Path;
use std::time::Instant;

/// Particle-steps per second of one core on a flowing state of `case`'s geometry under its
/// profile's numerics: the case's quick steady state (its grains, placed into the profile's
/// spec), else its fresh preparation after a short settle (dilute, so optimistic: said).
fn measured_rate(case: &Case, profile: Profile, steady_dir: &Path) -> CliResult<(f64, bool)> {
    let spec = case.spec(profile)?;
    let steady = crate::files::read_checkpoint(&steady_dir.join(steady_file(case)))
        .ok()
        .and_then(|ck| World::restore(&ck).ok())
        .and_then(|w| spec.world_from_rows(&w.rows()).ok())
        .map(|(_, w)| w);
    let flowing = steady.is_some();
    let mut world = match steady {
        Some(w) => w,
        None => spec.build()?,
    };
    // Let the state adapt to the profile's stiffness before timing.
    for _ in 0..if flowing { 500 } else { 3000 } {
        world.step()?;
    }
    // At least 2 wall seconds of steps: a 60 ms sample sits inside the machine's drift.
    let t = Instant::now();
    let mut steps = 0u64;
    // (The tiny pipeline test's plan only needs to run: a tenth of that.)
    let seconds = if profile == Profile::Tiny {
        0.1 * MIN_TIMING_SECONDS
    } else {
        MIN_TIMING_SECONDS
    };
    while t.elapsed().as_secs_f64() < seconds {
        for _ in 0..200 {
            world.step()?;
        }
        steps += 200;
    }
    let rate =
        steps as f64 * world.particles().n_mobile as f64 / t.elapsed().as_secs_f64().max(1e-9);
    Ok((rate, flowing))
}

/// Wall seconds each scene's rate is timed for.
const MIN_TIMING_SECONDS: f64 = 2.0;

pub fn print_plan(cases: &[Case], profile: Profile, steady_dir: &Path) -> CliResult<()> {
    let threads = rayon::current_num_threads() as f64;
    println!(
        "{:<16} {:>8} {:>20} {:>9} {:>6} {:>10} {:>14}",
        "case", "replicas", "settle (min-max)", "average", "grains", "rate/core", "core-hours"
    );
    // One measured rate per geometry (on its first case).
    let mut rates: Vec<(grains::SceneKind, f64, bool)> = Vec::new();
    let (mut lo_total, mut hi_total) = (0.0, 0.0);
    let mut per_scene: Vec<(String, f64, f64)> = Vec::new();
    for c in cases {
        let spec = c.spec(profile)?;
        let rate = match rates.iter().find(|r| r.0 == c.geometry) {
            Some(r) => r.1,
            None => {
                let (rate, flowing) = measured_rate(c, profile, steady_dir)?;
                rates.push((c.geometry, rate, flowing));
                rate
            }
        };
        let dt = spec.build()?.dt();
        let (min, max) = c.settle_range();
        let core_h = |time: f64| time / dt * spec.n as f64 / rate / 3600.0;
        let (time_lo, time_hi) = c.simulated_time(profile);
        let (lo, hi) = (core_h(time_lo), core_h(time_hi));
        let settle = match c.mother_time(profile) {
            Some((m_lo, m_hi)) => format!("{min} +mother {m_lo}-{m_hi}"),
            None => format!("{min}-{max}"),
        };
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
            "{:<16} {:>8} {:>20} {:>9} {:>6} {:>10.3e} {:>6.2}-{:<7.2}",
            c.name, c.replicas, settle, c.averaging.average_time, spec.n, rate, lo, hi
        );
    }
    for (scene, lo, hi) in &per_scene {
        println!("  {scene:<10} {lo:.2}-{hi:.2} core-hours");
    }
    for (g, _, flowing) in &rates {
        if !flowing {
            println!(
                "  ({}: rate measured on a fresh, dilute preparation: optimistic)",
                g.name()
            );
        }
    }
    println!(
        "estimated cost: {lo_total:.2}-{hi_total:.2} core-hours, {:.2}-{:.2} hours on {threads} threads",
        lo_total / threads,
        hi_total / threads
    );
    // The figure to compare between builds, last on its own line.
    println!("upper-end core-hours {hi_total:.2}");
    Ok(())
}
