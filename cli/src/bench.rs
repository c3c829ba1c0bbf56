//! `grains bench`: timed steps on a flowing state, with a per-phase breakdown. Reports rates
//! (particle-steps/s, simulated time per wall second), never a lone absolute time.

use crate::error::CliResult;
use grains::world::Phase;
use grains::{SceneKind, World};
use std::time::Instant;

pub struct BenchPlan {
    pub warmup_time: f64,
    pub steps: u64,
}

pub fn run(scene: SceneKind, world: &mut World, plan: &BenchPlan) -> CliResult<()> {
    let warmup_steps = (plan.warmup_time / world.dt()).round() as u64;
    if warmup_steps > 0 {
        eprintln!(
            "warm-up: {warmup_steps} steps ({} time units)",
            plan.warmup_time
        );
        world.run(warmup_steps)?;
    }
    let mut spent = [0.0f64; 4];
    let mut last = Instant::now();
    let start = last;
    let rebuilds0 = world.nlist.rebuilds;
    let mut observe = |phase: Phase| {
        let now = Instant::now();
        spent[phase as usize] += (now - last).as_secs_f64();
        last = now;
    };
    for _ in 0..plan.steps {
        world.step_observed(&mut observe)?;
    }
    let total = start.elapsed().as_secs_f64();
    let n = world.particles.n_mobile as f64;
    let pairs = world.nlist.pairs.len() as f64;
    println!("scene            {}", scene.name());
    println!("mobile grains    {}", world.particles.n_mobile);
    println!("threads          {}", rayon::current_num_threads());
    println!("parallel path    {}", world.numerics.parallel);
    let mut contacts = 0usize;
    grains::forces::visit_contacts(
        &world.particles.bodies,
        world.particles.n_mobile,
        &world.nlist,
        &world.domain,
        &world.law,
        |_| contacts += 1,
    );
    println!("listed pairs     {:.2} per grain", pairs / n);
    println!(
        "contacts         {:.2} per grain (last step)",
        contacts as f64 / n
    );
    println!(
        "rebuild every    {:.1} steps",
        plan.steps as f64 / (world.nlist.rebuilds - rebuilds0).max(1) as f64
    );
    for (name, k) in [
        ("integrate", Phase::Integrate),
        ("neighbour", Phase::Neighbors),
        ("force", Phase::Forces),
        ("other", Phase::Other),
    ] {
        println!("{name:<16} {:5.1} %", 100.0 * spent[k as usize] / total);
    }
    println!(
        "sim time per wall second {:.4}",
        plan.steps as f64 * world.dt() / total
    );
    if let Some(kib) = resident_kib() {
        println!("resident memory  {:.1} MB", kib as f64 * 1024.0 / 1e6);
    }
    println!("particle-steps/s {:.4e}", plan.steps as f64 * n / total);
    Ok(())
}

/// The process's resident set now (Linux `/proc/self/status` VmRSS, in KiB), None elsewhere.
fn resident_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
