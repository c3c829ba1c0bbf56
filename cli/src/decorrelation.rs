//! `grains study decorrelation`: how long a steady state takes to forget its configuration
//! (the branch time of replicas started from a "mother" state, issue 18). Runs the state on
//! through the run driver with a recorder observing every 0.1 time units, writes
//! decorrelation.csv (t, kinetic energy per grain, mean v_x, correlation of the grains'
//! heights with their starting heights) and decorrelation.json with the times
//! (grains::study::decorrelation).

use crate::error::{CliError, CliResult};
use crate::files;
use crate::runner::observers::{Flow, Observer};
use crate::runner::{self, RunPlan};
use clap::Args;
use grains::study::decorrelation::{
    autocorrelation, decay_time, height_correlation, integrated_time,
};
use grains::World;
use std::fmt::Write;
use std::path::PathBuf;

#[derive(Args)]
pub struct DecorrelationArgs {
    /// A steady state to start from (e.g. golden/steady/quick/incline-13.5.ckpt).
    #[arg(long)]
    from: PathBuf,
    /// Simulated time to run and record, in √(d/g).
    #[arg(value_parser = crate::args::positive, long, default_value_t = 100.0)]
    time: f64,
    /// Output directory (decorrelation.csv, decorrelation.json, the run's state.ckpt).
    #[arg(long)]
    out: PathBuf,
}

/// Samples of the run every `stride` steps.
struct Recorder {
    stride: u64,
    start_heights: Vec<f64>,
    rows: Vec<[f64; 4]>,
}

impl Recorder {
    fn sample(&mut self, world: &World) {
        let p = &world.particles;
        let heights: Vec<f64> = p.bodies[..p.n_mobile].iter().map(|b| b.pos.y).collect();
        self.rows.push([
            world.time(),
            p.kinetic_energy() / p.n_mobile.max(1) as f64,
            p.mean_velocity().x,
            height_correlation(&self.start_heights, &heights),
        ]);
    }
}

impl Observer for Recorder {
    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        if world.step.is_multiple_of(self.stride) {
            self.sample(world);
        }
        Ok(Flow::Continue)
    }
}

pub fn run(a: &DecorrelationArgs) -> CliResult<()> {
    if a.time < 2.0 {
        return Err(CliError::BadInput(format!(
            "invalid --time = {}: allowed at least 2 time units (20 samples)",
            a.time
        )));
    }
    let ck = files::read_checkpoint(&a.from)?;
    let mut world = World::restore(&ck)?;
    let every = 0.1;
    let stride = ((every / world.dt()).round() as u64).max(1);
    let p = &world.particles;
    let mut recorder = Recorder {
        stride,
        start_heights: p.bodies[..p.n_mobile].iter().map(|b| b.pos.y).collect(),
        rows: Vec::new(),
    };
    recorder.sample(&world);
    let plan = RunPlan::bare(
        (a.time / world.dt()).round() as u64,
        a.out.clone(),
        "decorrelation".into(),
        600.0,
        "rerun the same command (the recording starts over)",
    );
    runner::drive(&ck.spec, &mut world, &plan, None, &mut [&mut recorder])?;
    report(a, &recorder.rows, stride as f64 * world.dt())
}

fn report(a: &DecorrelationArgs, rows: &[[f64; 4]], dt: f64) -> CliResult<()> {
    let mut csv = String::from("t,kinetic_energy_per_grain,mean_vx,height_correlation\n");
    for r in rows {
        let _ = writeln!(csv, "{:?},{:?},{:?},{:?}", r[0], r[1], r[2], r[3]);
    }
    files::write_atomic(&a.out.join("decorrelation.csv"), csv.as_bytes())?;
    let column = |k: usize| rows.iter().map(|r| r[k]).collect::<Vec<f64>>();
    let max_lag = rows.len() / 4;
    let tau_energy = integrated_time(&autocorrelation(&column(1), max_lag), dt);
    let tau_vx = integrated_time(&autocorrelation(&column(2), max_lag), dt);
    let t0 = rows[0][0];
    let times: Vec<f64> = column(0).iter().map(|t| t - t0).collect();
    let heights = decay_time(&times, &column(3));
    let slowest = heights.unwrap_or(f64::INFINITY).max(tau_energy).max(tau_vx);
    let summary = serde_json::json!({
        "from": a.from.display().to_string(),
        "recorded_time": times.last(),
        "sample_every": dt,
        "integrated_time_kinetic_energy": tau_energy,
        "integrated_time_mean_vx": tau_vx,
        "height_correlation_1_over_e_time": heights,
        "branch_time_3x": (slowest.is_finite()).then_some(3.0 * slowest),
    });
    let text = serde_json::to_string_pretty(&summary).expect("json") + "\n";
    files::write_atomic(&a.out.join("decorrelation.json"), text.as_bytes())?;
    println!(
        "integrated autocorrelation time: kinetic energy {tau_energy:.2}, mean v_x {tau_vx:.2}; \
         heights decorrelate (1/e) at {}; a branch time of 3x the slowest: {}",
        heights.map_or("— (not within the run: run longer)".into(), |t| format!(
            "{t:.1}"
        )),
        if slowest.is_finite() {
            format!("{:.0}", 3.0 * slowest)
        } else {
            "— (run longer)".into()
        }
    );
    Ok(())
}
