//! `grains study accuracy`: what each choice of stiffness, timestep and scheme costs and what
//! it breaks. Writes accuracy.csv and a chart (SVG and PNG, error against cost on log axes)
//! through the shared figure path.

use crate::error::{CliError, CliResult};
use crate::figures::{
    self,
    chart::{Chart, Curve, Dash, Marker, Panel, Series},
};
use crate::files;
use clap::Args;
use grains::integrator::Scheme;
use grains::scene::Setting as Param;
use grains::validation::accuracy::{self, Setting, DEFAULT, REFERENCE};
use grains::validation::flow::{incline_metrics, FlowMetrics};
use grains::{SceneSpec, World};
use plotters::style::RGBColor;
use rayon::prelude::*;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub struct AccuracyArgs {
    /// A steady incline checkpoint to start every setting from (default: the shipped
    /// golden/steady/incline19.ckpt, digest-checked).
    #[arg(long)]
    from: Option<PathBuf>,
    /// Two settings on a small incline: checks the pipeline, not the numbers.
    #[arg(long)]
    quick: bool,
    /// Output directory (accuracy.csv, accuracy.svg, accuracy.png).
    #[arg(long)]
    out: PathBuf,
}

struct Outcome {
    setting: Setting,
    status: String,
    wall_per_time: f64,
    rate: f64,
    restitution_err: f64,
    contact_time_err: f64,
    gas_err_per_time: f64,
    flow: Option<FlowMetrics>,
}

/// The shipped steady 19° incline (golden/README.md) and its digest.
const STEADY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../golden/steady/incline19.ckpt"
);
const STEADY_DIGEST: &str = "fdd57c7d0a4687b7612f68403401ebf86f4cbb962dd379a622fe30099a1c9177";

/// `grains study accuracy`: every setting from one steady incline state; writes accuracy.csv
/// and the chart and prints the reference run's values.
pub fn run(a: AccuracyArgs) -> CliResult<()> {
    let (from, quick, out) = (a.from.as_deref(), a.quick, a.out.as_path());
    files::create_dir(out)?;
    let (start_spec, start) = starting_state(from, quick)?;
    let rows = start.rows();
    let (settle, average, sample) = if quick {
        (0.2, 0.3, 0.05)
    } else {
        (10.0, 20.0, 0.2)
    };
    let settings = accuracy::settings(quick);
    eprintln!(
        "accuracy study: {} settings, settle {settle} + average {average} time units each",
        settings.len()
    );
    let outcomes: Vec<Outcome> = settings
        .par_iter()
        .map(|s| evaluate(*s, &start_spec, &rows, settle, average, sample))
        .collect();
    let reference = outcomes[0].flow.ok_or_else(|| {
        CliError::Failure(format!("the reference run failed: {}", outcomes[0].status))
    })?;
    let csv = accuracy_csv(&outcomes, &reference);
    files::write_atomic(&out.join("accuracy.csv"), csv.as_bytes())?;
    accuracy_chart(&outcomes, &reference, &out.join("accuracy"))?;
    println!("reference (VV, kn 1e6, t_c/200): v = {:.4} ± {:.4}, phi = {:.4} ± {:.4}, mu = {:.4} ± {:.4}, I = {:.4} ± {:.4}, f = {:.3} ± {:.3}",
        reference.velocity.value, reference.velocity.error, reference.phi.value, reference.phi.error, reference.mu.value, reference.mu.error, reference.inertial.value, reference.inertial.error, reference.fluidity.value, reference.fluidity.error);
    println!(
        "wrote {} and accuracy.svg/png",
        out.join("accuracy.csv").display()
    );
    Ok(())
}

/// The steady incline the accuracy sweep starts from, its spec and world: `--from`, else the
/// shipped steady incline (digest checked), else with `--quick` a small incline run for 2
/// time units.
fn starting_state(from: Option<&Path>, quick: bool) -> CliResult<(SceneSpec, World)> {
    let shipped = Path::new(STEADY);
    let from = from.or((!quick && shipped.exists()).then_some(shipped));
    Ok(match from {
        Some(p) => {
            let ck = files::read_checkpoint(p)?;
            let digest = grains::digest::state_digest(&ck.body.state);
            if p == shipped && digest != STEADY_DIGEST {
                return Err(CliError::Failure(format!(
                    "{}: digest {digest} is not the shipped steady state {STEADY_DIGEST}; regenerate it (golden/README.md)",
                    p.display()
                )));
            }
            (ck.spec.clone(), World::restore(&ck)?)
        }
        None if quick => {
            let mut spec = SceneSpec::builtin("incline")?;
            spec.apply(Param::N(300))?;
            let mut w = spec.build()?;
            w.run((2.0 / w.dt()).round() as u64)?;
            (spec, w)
        }
        None => {
            return Err(CliError::BadInput(
                "give --from STEADY.ckpt (a steady incline, e.g. `grains run --scene incline --time 700 --out DIR`), or --quick".into(),
            ))
        }
    })
}

/// accuracy.csv: one row per setting, its cost and errors, and its flow against the reference.
fn accuracy_csv(outcomes: &[Outcome], reference: &FlowMetrics) -> String {
    let mut csv = String::from(
        "scheme,kn,tc_over_dt,status,wall_s_per_time,particle_steps_per_s,restitution_err,contact_time_err,\
         gas_energy_err_per_time,v_flow,v_flow_err,phi,phi_err,mu,mu_err,inertial,inertial_err,fluidity,fluidity_err,\
         v_rel_err,phi_abs_err,mu_abs_err,inertial_rel_err,fluidity_rel_err,within_noise\n",
    );
    for o in outcomes {
        let s = o.setting;
        let _ = write!(
            csv,
            "{},{:?},{:?},{},{:?},{:?},{:?},{:?},{:?}",
            s.scheme.name(),
            s.kn,
            s.ratio,
            o.status,
            o.wall_per_time,
            o.rate,
            o.restitution_err,
            o.contact_time_err,
            o.gas_err_per_time
        );
        match &o.flow {
            Some(f) => flow_columns(&mut csv, f, reference),
            None => csv.push_str(",,,,,,,,,,,,,,,,false\n"),
        }
    }
    csv
}

/// The flow columns of a row: the values with errors, the errors against the reference, and
/// whether every difference is within twice the combined noise.
fn flow_columns(csv: &mut String, f: &FlowMetrics, reference: &FlowMetrics) {
    let c = accuracy::compare(f, reference);
    let values = [
        f.velocity.value,
        f.velocity.error,
        f.phi.value,
        f.phi.error,
        f.mu.value,
        f.mu.error,
        f.inertial.value,
        f.inertial.error,
        f.fluidity.value,
        f.fluidity.error,
        c.velocity_rel,
        c.phi_abs,
        c.mu_abs,
        c.inertial_rel,
        c.fluidity_rel,
    ];
    for v in values {
        let _ = write!(csv, ",{v:?}");
    }
    let _ = writeln!(csv, ",{}", c.within_noise);
}

fn evaluate(
    s: Setting,
    base: &SceneSpec,
    rows: &[grains::scene::init::ParticleRow],
    settle: f64,
    average: f64,
    sample: f64,
) -> Outcome {
    let mut o = Outcome {
        setting: s,
        status: "ok".into(),
        wall_per_time: f64::NAN,
        rate: f64::NAN,
        restitution_err: f64::NAN,
        contact_time_err: f64::NAN,
        gas_err_per_time: f64::NAN,
        flow: None,
    };
    let spec = match s.spec(base) {
        Ok(spec) => spec,
        Err(e) => {
            o.status = format!("refused: {e}").replace(',', ";");
            return o;
        }
    };
    let k = accuracy::kernel_errors(&spec);
    (o.restitution_err, o.contact_time_err, o.gas_err_per_time) =
        (k.restitution, k.contact_time, k.gas_per_time);
    let t0 = Instant::now();
    let result = spec
        .world_from_rows(rows)
        .and_then(|(spec, w)| incline_metrics(&spec, w, settle, average, sample));
    let wall = t0.elapsed().as_secs_f64();
    match result {
        Ok(f) => {
            o.wall_per_time = wall / (settle + average);
            o.rate = f.particle_steps / wall;
            o.flow = Some(f);
        }
        Err(e) => o.status = format!("fails: {e}").replace(',', ";"),
    }
    o
}

/// Error against cost on log axes, one series per scheme and stiffness, the Pareto front and
/// the default marked; accuracy.svg and accuracy.png through the shared chart path.
fn accuracy_chart(outcomes: &[Outcome], reference: &FlowMetrics, base: &Path) -> CliResult<()> {
    let pts: Vec<(Setting, f64, f64)> = outcomes
        .iter()
        .filter_map(|o| {
            o.flow.map(|f| {
                (
                    o.setting,
                    o.wall_per_time,
                    accuracy::compare(&f, reference).velocity_rel.max(1e-4),
                )
            })
        })
        .filter(|p| p.0 != REFERENCE)
        .collect();
    if pts.is_empty() {
        return Ok(());
    }
    let palette = [
        RGBColor(200, 40, 40),
        RGBColor(40, 80, 200),
        RGBColor(30, 150, 60),
        RGBColor(170, 50, 170),
        RGBColor(20, 160, 170),
        RGBColor(60, 60, 60),
    ];
    let mut series = Vec::new();
    let mut curves = Vec::new();
    for scheme in Scheme::ALL {
        for kn in [1.0e4, 1.0e5, 1.0e6] {
            let mut line: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.0.scheme == scheme && p.0.kn == kn)
                .map(|p| (p.1, p.2))
                .collect();
            if line.is_empty() {
                continue;
            }
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
            let color = palette[series.len() % palette.len()];
            series.push(Series {
                label: format!("{} k_n = {kn:e}", scheme.name()),
                color,
                marker: Marker::Circle,
                points: line.iter().map(|&(x, y)| (x, y, f64::NAN)).collect(),
                size: 4,
            });
            curves.push(Curve {
                label: String::new(),
                color,
                points: line,
                dash: Dash::Solid,
            });
        }
    }
    // Pareto front: no other point is both cheaper and more accurate.
    let costs: Vec<(f64, f64)> = pts.iter().map(|p| (p.1, p.2)).collect();
    let front = accuracy::pareto_front(&costs);
    curves.push(Curve {
        label: "Pareto front".into(),
        color: RGBColor(0, 0, 0),
        points: front,
        dash: Dash::Dashed,
    });
    if let Some(d) = pts.iter().find(|p| p.0 == DEFAULT) {
        series.push(Series {
            label: "default (VV, k_n 1e6, t_c/50)".into(),
            color: RGBColor(0, 0, 0),
            marker: Marker::Circle,
            points: vec![(d.1, d.2, f64::NAN)],
            size: 8,
        });
    }
    let chart = Chart {
        main: Panel {
            title: "Accuracy against cost: steady incline flow velocity against the reference \
                    (VV, k_n 1e6, t_c/200)"
                .into(),
            x_label: "wall seconds per simulated time unit (incline, 1500 grains)".into(),
            y_label: "relative error of the bulk flow velocity".into(),
            log_x: true,
            log_y: true,
            x_range: None,
            series,
            curves,
            notes: Vec::new(),
            legend: true,
        },
        inset: None,
        caption: String::new(),
    };
    figures::save(&chart, base)?;
    Ok(())
}
