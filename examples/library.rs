//! The engine as a library: build the paper's incline (smaller), let it flow, average its
//! fields while stepping with an observer of one's own, checkpoint and restore bit for bit, and
//! print the coarse-grained velocity profile. Run: `cargo run --release --example library`.

use grains::cg::averaging::{Averaging, AveragingPlan, ATTACHMENT};
use grains::cg::fields::{Fields, F};
use grains::observe::{step_observed, Flow, Observer};
use grains::scene::Setting;
use grains::{Checkpoint, EngineError, SceneSpec, World};

/// Counts the steps on which some grain moves faster than `limit` (in sqrt(g d)).
struct FastGrains {
    limit: f64,
    steps: u64,
}

impl Observer for FastGrains {
    fn after_step(&mut self, w: &World) -> Result<Flow, EngineError> {
        let mobile = &w.particles().bodies[..w.particles().n_mobile];
        if mobile.iter().any(|b| b.vel.length() > self.limit) {
            self.steps += 1;
        }
        Ok(Flow::Continue)
    }
}

fn main() -> Result<(), EngineError> {
    // The incline at 21°, 400 grains on a 20 d period, the fast numerics, started flowing.
    let mut spec = SceneSpec::builtin("incline")?;
    spec.apply_numerics(grains::scene::NumericsPreset::Fast)?;
    for s in [
        Setting::N(400),
        Setting::Length(20.0),
        Setting::Theta(21.0),
        Setting::StartSpeed(3.0),
    ] {
        spec.apply(s)?;
    }
    let mut world = spec.build()?;
    println!(
        "{} grains, dt = {:.3e} sqrt(d/g)",
        world.particles().n_mobile,
        world.dt()
    );

    // Average 20 time units after 10 of settling, one snapshot every 0.5, 4 time blocks.
    let plan = AveragingPlan {
        settle_time: 10.0,
        average_time: 20.0,
        sample_every: 0.5,
        cg_width: 1.0,
        kernel: grains::cg::kernel::KernelShape::Box,
        spacing: None,
        time_blocks: 4,
        steady: None,
        steady_reference: None,
    };
    let mut averaging = Averaging::new(&spec, &world, &plan)?;
    let mut fast = FastGrains {
        limit: 8.0,
        steps: 0,
    };
    let half = averaging.remaining_steps(&world) / 2;
    step_observed(&mut world, half, &mut [&mut averaging, &mut fast])?;

    // A checkpoint holds everything the next step reads, the averaging included: both the
    // world and its averaging come back from the bytes alone.
    let bytes = world
        .checkpoint(
            &spec,
            vec![Observer::<EngineError>::attachment(&averaging).unwrap()],
        )
        .encode();
    let ck = Checkpoint::decode(&bytes)?;
    let mut restored = World::restore(&ck)?;
    let mut twin = Averaging::decode(
        ck.attachment(ATTACHMENT)
            .expect("the averaging rides along"),
    )?;
    let rest = averaging.remaining_steps(&world);
    step_observed(&mut world, rest, &mut [&mut averaging, &mut fast])?;
    step_observed(&mut restored, rest, &mut [&mut twin])?;
    assert_eq!(
        world.digest(),
        restored.digest(),
        "a restart changes no bit"
    );
    assert_eq!(averaging.acc.encode(), twin.acc.encode());
    println!(
        "restarted at step {half}: the same digest {}",
        &world.digest()[..16]
    );
    println!(
        "steps with a grain faster than {}: {}",
        fast.limit, fast.steps
    );

    // The coarse-grained profile: mean v_x and φ per row, errors from the time blocks.
    let fields = Fields::from_accumulator(&averaging.acc, spec.material.density);
    let grid = &fields.grid;
    // The incline's grid is one column of bins across the layer (nx = 1).
    println!("  y/d     v_x (sqrt(g d))     phi");
    for row in 0..grid.ny {
        let cell = (row * grid.nx) as usize;
        if fields.get(cell, F::Number) <= 0.0 {
            continue;
        }
        println!(
            "{:5.1}  {:7.3} ± {:.3}   {:.3}",
            grid.y0 + (row as f64 + 0.5) * grid.dy,
            fields.get(cell, F::Vx),
            fields.err(cell, F::Vx),
            fields.get(cell, F::Phi)
        );
    }
    Ok(())
}
