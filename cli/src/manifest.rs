//! manifest.json: what was run, with what, and what came out. Host-specific facts (command
//! line, threads, build profile) live here, never inside state or accumulator files.

use grains::{SceneSpec, World};
use serde_json::{json, Value};

pub fn build_profile() -> &'static str {
    if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    }
}

/// Which build made a result: engine version, commit (and whether the tree had uncommitted
/// changes to tracked files when it was built), rustc version, target triple, build profile.
/// Recorded by cli/build.rs; part of every manifest and of the report.
pub fn provenance() -> Value {
    json!({
        "engine_version": grains::checkpoint::ENGINE_VERSION,
        "commit": env!("GRAINS_COMMIT"),
        "dirty": env!("GRAINS_DIRTY"),
        "rustc": env!("GRAINS_RUSTC"),
        "target": env!("GRAINS_TARGET"),
        "build_profile": build_profile(),
    })
}

/// One line for a report: `grains ENGINE (commit C[, dirty]) rustc …, TARGET, PROFILE`.
pub fn provenance_line() -> String {
    let dirty = match env!("GRAINS_DIRTY") {
        "true" => ", uncommitted changes",
        "false" => "",
        _ => ", dirty flag unknown",
    };
    format!(
        "grains {} (commit {}{dirty}), {}, {}, {} build",
        grains::checkpoint::ENGINE_VERSION,
        env!("GRAINS_COMMIT"),
        env!("GRAINS_RUSTC"),
        env!("GRAINS_TARGET"),
        build_profile()
    )
}

/// The command line, each argument as text (bytes that are not UTF-8 shown as U+FFFD: an
/// argument need not be UTF-8, and reading it must not end the run).
pub fn command_line() -> String {
    std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Scene statistics of the current state plus the run's bookkeeping.
pub fn run_manifest(
    spec: &SceneSpec,
    world: &World,
    start_step: u64,
    start_discharged: u64,
    status: &str,
) -> Value {
    let p = &world.particles();
    let v = p.mean_velocity();
    let steps_run = world.step_number() - start_step;
    let time_run = steps_run as f64 * world.dt();
    let discharged = world.discharged() - start_discharged;
    let mut m = json!({
        "command": command_line(),
        "status": status,
        "scene": spec.kind().name(),
        "spec": serde_json::to_value(spec).expect("spec serialises"),
        "seed": spec.seed,
        "steps": world.step_number(),
        "steps_this_run": steps_run,
        "time": world.time(),
        "dt": world.dt(),
        "n_mobile": p.n_mobile,
        "n_fixed": p.len() - p.n_mobile,
        "kinetic_energy": p.kinetic_energy(),
        "mean_velocity": [v.x, v.y],
        "neighbor_rebuilds": world.nlist().rebuilds,
        "digest": world.digest(),
        "provenance": provenance(),
        "threads": rayon::current_num_threads(),
    });
    if world.domain().exit.is_some() {
        m["discharged"] = json!(discharged);
        m["discharged_total"] = json!(world.discharged());
        m["discharge_rate"] = json!(if time_run > 0.0 {
            discharged as f64 / time_run
        } else {
            0.0
        });
    }
    m
}
