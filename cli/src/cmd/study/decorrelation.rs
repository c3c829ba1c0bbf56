//! `grains study decorrelation`: how long a steady state takes to forget its configuration
//! (the branch time of replicas started from a "mother" state, issue 18). Runs the state on
//! through the run driver with a recorder observing every 0.1 time units, writes
//! decorrelation.csv (t, kinetic energy per grain, mean v_x, correlation of the grains'
//! heights with their starting heights) and decorrelation.json with the times
//! (grains_study::ensemble_stats::decorrelation). A blocking curve still rising at its largest blocks marks
//! the run as not converged: its times are then lower bounds and no branch time is offered.

use crate::error::{CliError, CliResult};
use crate::files;
use crate::runner::observers::{Flow, Observer, Output};
use crate::runner::{self, RunPlan};
use clap::Args;
use grains::World;
use grains_study::ensemble_stats::decorrelation::{
    autocorrelation, blocking_plateau, blocking_times, decay_time, height_correlation,
    integrated_time, MIN_BLOCKS, PLATEAU_RATIO,
};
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
        let p = &world.particles();
        let heights: Vec<f64> = p.bodies[..p.n_mobile].iter().map(|b| b.pos.y).collect();
        self.rows.push([
            world.time(),
            p.kinetic_energy() / p.n_mobile.max(1) as f64,
            p.mean_velocity().x,
            height_correlation(&self.start_heights, &heights),
        ]);
    }
}

impl Observer<CliError> for Recorder {
    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        if world.step_number().is_multiple_of(self.stride) {
            self.sample(world);
        }
        Ok(Flow::Continue)
    }
}

impl Output for Recorder {}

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
    let p = &world.particles();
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
    let blocking_energy = blocking_times(&column(1), dt);
    let blocking_vx = blocking_times(&column(2), dt);
    let last = |c: &[(f64, f64)]| c.last().map_or(f64::INFINITY, |p| p.1);
    // A curve still rising means a mode slower than the run: its times are lower bounds.
    let converged = blocking_plateau(&blocking_energy) && blocking_plateau(&blocking_vx);
    let slowest = heights
        .unwrap_or(f64::INFINITY)
        .max(tau_energy)
        .max(tau_vx)
        .max(last(&blocking_energy))
        .max(last(&blocking_vx));
    let branch = (converged && slowest.is_finite()).then_some(3.0 * slowest);
    let curve = |c: &[(f64, f64)]| c.iter().map(|&(b, t)| [b, t]).collect::<Vec<_>>();
    let summary = serde_json::json!({
        "from": a.from.display().to_string(),
        "recorded_time": times.last(),
        "sample_every": dt,
        "integrated_time_kinetic_energy": tau_energy,
        "integrated_time_mean_vx": tau_vx,
        "blocking_kinetic_energy": curve(&blocking_energy),
        "blocking_mean_vx": curve(&blocking_vx),
        "converged": converged,
        "height_correlation_1_over_e_time": heights,
        "branch_time_3x": branch,
    });
    let text = serde_json::to_string_pretty(&summary).expect("json") + "\n";
    files::write_atomic(&a.out.join("decorrelation.json"), text.as_bytes())?;
    let blocking = match blocking_vx.last() {
        Some(&(b, _)) => format!(
            "blocking estimate at the largest block ({b:.2} time units): {:.2}, {:.2}",
            last(&blocking_energy),
            last(&blocking_vx)
        ),
        None => format!(
            "no blocking estimate ({} samples: it needs {})",
            rows.len(),
            2 * MIN_BLOCKS
        ),
    };
    println!(
        "integrated autocorrelation time: kinetic energy {tau_energy:.2}, mean v_x {tau_vx:.2}; \
         {blocking}; heights decorrelate (1/e) at {}; a branch time of 3x the slowest: {}",
        heights.map_or("— (not within the run: run longer)".into(), |t| format!(
            "{t:.1}"
        )),
        match branch {
            Some(t) => format!("{t:.0}"),
            None => "— (run longer)".into(),
        }
    );
    if !converged {
        println!(
            "NOT CONVERGED: the blocking estimate still rises at its largest blocks (more than \
             {PLATEAU_RATIO}x over a fourfold block), so the run is too short to see its slowest \
             mode and every time above is a lower bound; rerun with a longer --time"
        );
    }
    println!(
        "a branch time from this study is necessary, not sufficient: one run cannot show \
         whether runs from other preparations hold other levels; only `grains study \
         equivalence` against prepared replicas licenses branching"
    );
    Ok(())
}
