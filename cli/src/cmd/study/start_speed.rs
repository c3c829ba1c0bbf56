//! `grains study start-speed`: the surface speed of the Bagnold profile that fits a layer's
//! state (`grains::scene::fitted_start_speed`), i.e. the `start_speed` that starts a run of the
//! case near that state's flow (the speeds of docs/history.md, "Flowing starts").

use crate::error::{CliError, CliResult};
use crate::files;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct StartSpeedArgs {
    /// Checkpoints of incline or intruder runs (e.g. a run's state.ckpt after it is steady).
    #[arg(required = true)]
    checkpoints: Vec<PathBuf>,
}

pub fn run(a: &StartSpeedArgs) -> CliResult<()> {
    for path in &a.checkpoints {
        let ck = files::read_checkpoint(path)?;
        if ck.spec.geometry.incline().is_none() {
            return Err(CliError::BadInput(format!(
                "{}: a {} scene; a start speed is the incline's and the intruder's",
                path.display(),
                ck.spec.kind().name()
            )));
        }
        let p = &ck.body.state.particles;
        let mobile = &p.bodies[..p.n_mobile];
        let fitted = grains::scene::fitted_start_speed(mobile).ok_or_else(|| {
            CliError::BadInput(format!("{}: no layer to fit (no height)", path.display()))
        })?;
        let mean_vx = mobile.iter().map(|b| b.vel.x).sum::<f64>() / mobile.len() as f64;
        println!(
            "{} step {} mean_vx {mean_vx:.3} start_speed {fitted:.3}",
            path.display(),
            ck.body.state.step
        );
    }
    Ok(())
}
