//! `grains study plane-shear`: the μ(I) of homogeneous simple shear (the `plane-shear` scene,
//! da Cruz et al. 2005) at a sweep of wall speeds, measured in the bulk; plane-shear.csv, the
//! μ(I) fit (plane-shear-fit.json) and a chart (plane-shear.svg/png) in DIR. Resumable: each
//! finished speed leaves DIR/v{V}.csv and is not run again.
//!
//! Each speed runs the default scene (P = 100 m g/d, 400 grains, L = 20 d) under the fast
//! numerics, settles `--settle-strain` and averages `--average-strain` of nominal strain
//! V t / gap (gap `--gap`), but at least `--min-time` and twice that, sampling every 0.005 of
//! strain into 1 d bins in y and 10 time blocks.
//! The bulk is the occupied bins (φ above half its largest value) less 4 d at each wall; its
//! values are bin means, their errors the mean of the bins' time-block errors (conservative).

use crate::error::{CliError, CliResult};
use crate::figures::{
    self,
    chart::{Chart, Curve, Dash, Marker, Panel, Series},
};
use crate::files;
use clap::Args;
use grains::cg::averaging::{Averaging, AveragingPlan};
use grains::cg::fields::Fields;
use grains::scene::{NumericsPreset, Setting};
use grains::SceneSpec;
use grains_study::plane_shear::bulk;
use grains_study::rheology::{fit_mu_of_i, Point};
use plotters::style::RGBColor;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct PlaneShearArgs {
    /// Output directory (a row file per speed and settings, plane-shear.csv, plane-shear-fit.json, charts).
    #[arg(long)]
    out: PathBuf,
    /// Wall speeds V in √(g d) (default: I ≈ 1e-3 … 0.3 at P = 100 on the 19 d gap).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.168,0.5,1.68,5,16.8,50,70"
    )]
    speeds: Vec<f64>,
    /// Nominal strain of the transient before averaging.
    #[arg(long, default_value_t = 3.0)]
    settle_strain: f64,
    /// Nominal strain averaged over.
    #[arg(long, default_value_t = 8.0)]
    average_strain: f64,
    /// Nominal gap between the walls in d (sets the run times only).
    #[arg(long, default_value_t = 19.0)]
    gap: f64,
    /// Shortest transient in simulated time, and half the shortest averaging (the fast runs'
    /// strains pass in a few time units, shorter than the wall's and the bulk's fluctuations).
    #[arg(long, default_value_t = 20.0)]
    min_time: f64,
}

/// Bins cleared from each wall, in d.
const TRIM: usize = 4;
const HEADER: &str = "shear_speed,gamma_dot,I,I_err,mu,mu_err,phi,phi_err,sigma_yy,pressure_set";

/// One speed's bulk: the columns of `HEADER`.
fn measure(spec: &SceneSpec, v: f64, a: &PlaneShearArgs) -> CliResult<[f64; 10]> {
    let strain_time = a.gap / v;
    let plan = AveragingPlan {
        settle_time: (a.settle_strain * strain_time).max(a.min_time),
        average_time: (a.average_strain * strain_time).max(2.0 * a.min_time),
        sample_every: 0.005 * strain_time,
        cg_width: 1.0,
        kernel: grains::cg::kernel::KernelShape::Box,
        spacing: None,
        time_blocks: 10,
        steady: None,
        steady_reference: None,
    };
    let mut world = spec.build()?;
    let mut avg = Averaging::new(spec, &world, &plan)?;
    let steps = avg.remaining_steps(&world);
    avg.run(&mut world, steps)?;
    let density = spec.material.density;
    let fields = Fields::from_accumulator(&avg.acc, density);
    let b =
        bulk(&fields, density, TRIM).map_err(|e| CliError::BadInput(format!("V = {v}: {e}")))?;
    let pressure = spec
        .geometry
        .plane_shear()
        .map(|g| g.pressure)
        .unwrap_or(f64::NAN);
    Ok([
        v,
        b.gamma_dot,
        b.inertial.0,
        b.inertial.1,
        b.mu.0,
        b.mu.1,
        b.phi.0,
        b.phi.1,
        b.sigma_yy,
        pressure,
    ])
}

fn row_text(r: &[f64; 10]) -> String {
    r.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(",")
}

fn read_row(path: &Path) -> Option<[f64; 10]> {
    let text = std::fs::read_to_string(path).ok()?;
    let line = text.lines().nth(1)?;
    let v: Vec<f64> = line.split(',').filter_map(|s| s.parse().ok()).collect();
    v.try_into().ok()
}

pub fn run(a: &PlaneShearArgs) -> CliResult<()> {
    let out = a.out.as_path();
    files::create_dir(out)?;
    if a.speeds.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(CliError::BadInput("--speeds: every V must be > 0".into()));
    }
    let mut rows = Vec::new();
    for &v in &a.speeds {
        // A finished speed is kept under the settings that made it (another settle, average,
        // gap or shortest time is another run).
        let path = out.join(format!(
            "v{v}-settle{}-average{}-gap{}-min{}.csv",
            a.settle_strain, a.average_strain, a.gap, a.min_time
        ));
        let row = match read_row(&path) {
            Some(r) => r,
            None => {
                let mut spec = SceneSpec::builtin("plane-shear")?;
                spec.apply_numerics(NumericsPreset::Fast)?;
                spec.apply(Setting::ShearSpeed(v))?;
                let r = measure(&spec, v, a)?;
                files::write_atomic(&path, format!("{HEADER}\n{}\n", row_text(&r)).as_bytes())?;
                r
            }
        };
        eprintln!(
            "V = {v}: I = {:.4e}, mu = {:.4} ± {:.4}, phi = {:.4}, sigma_yy = {:.3} (set {})",
            row[2], row[4], row[5], row[6], row[8], row[9]
        );
        rows.push(row);
    }
    let mut text = format!("{HEADER}\n");
    for r in &rows {
        text.push_str(&row_text(r));
        text.push('\n');
    }
    files::write_atomic(&out.join("plane-shear.csv"), text.as_bytes())?;
    let points: Vec<Point> = rows
        .iter()
        .map(|r| Point {
            x: r[2],
            y: r[4],
            sigma: r[5],
            sigma_x: r[3],
        })
        .collect();
    let fit = fit_mu_of_i(&points).ok();
    let mut notes = Vec::new();
    let mut curves = Vec::new();
    if let Some(f) = &fit {
        for k in 0..3 {
            notes.push(format!(
                "{} = {:.4} ± {:.4}",
                f.names[k], f.values[k], f.errors[k]
            ));
        }
        let (lo, hi) = rows.iter().fold((f64::MAX, f64::MIN), |(lo, hi), r| {
            (lo.min(r[2]), hi.max(r[2]))
        });
        curves.push(Curve {
            label: "plane-shear fit".into(),
            color: RGBColor(200, 40, 40),
            points: (0..=60)
                .map(|k| {
                    let x = lo * (hi / lo).powf(k as f64 / 60.0);
                    (x, f.value_at(x))
                })
                .collect(),
            dash: Dash::Solid,
        });
        let json = serde_json::to_string_pretty(f).expect("json");
        files::write_atomic(&out.join("plane-shear-fit.json"), json.as_bytes())?;
        println!("{}", notes.join(", "));
    }
    let incline = shipped_incline()?;
    curves.push(incline.curve);
    notes.push(incline.note);
    let chart = Chart {
        main: Panel {
            title:
                "Plane shear: mu(I) in the bulk (P = 100 m g/d, fast numerics), beside the incline"
                    .into(),
            x_label: "I".into(),
            y_label: "mu = -sigma_xy / sigma_yy".into(),
            log_x: true,
            log_y: false,
            x_range: None,
            series: vec![
                Series {
                    label: "plane shear".into(),
                    color: RGBColor(40, 80, 200),
                    marker: Marker::Circle,
                    points: rows.iter().map(|r| (r[2], r[4], r[5])).collect(),
                    size: 6,
                },
                Series {
                    label: "incline (quick, per angle)".into(),
                    color: RGBColor(30, 150, 90),
                    marker: Marker::Circle,
                    points: incline.points,
                    size: 5,
                },
            ],
            curves,
            notes,
            legend: true,
        },
        inset: None,
        caption: String::new(),
    };
    figures::save(&chart, &out.join("plane-shear"))?;
    Ok(())
}

/// The shipped quick reproduction's fits (the incline's bulk μ and I per angle, its μ(I) fit).
const SHIPPED_FITS: &str = include_str!("../../../../golden/expected/quick/fits.json");

/// The incline as the shipped quick reproduction measured it (golden/expected/quick/fits.json):
/// its bulk (I, μ, σ_μ) per angle, its fitted μ(I) over their span, and the fit's values.
struct ShippedIncline {
    points: Vec<(f64, f64, f64)>,
    curve: Curve,
    note: String,
}

fn shipped_incline() -> CliResult<ShippedIncline> {
    let bad = || CliError::Failure("golden/expected/quick/fits.json: no incline μ(I)".into());
    let fits: serde_json::Value = serde_json::from_str(SHIPPED_FITS).map_err(|_| bad())?;
    let points: Vec<(f64, f64, f64)> = fits["cases"]
        .as_array()
        .ok_or_else(bad)?
        .iter()
        .filter(|c| {
            c["case"]
                .as_str()
                .is_some_and(|n| n.starts_with("incline-"))
        })
        .filter_map(|c| {
            Some((
                c["inertial"]["value"].as_f64()?,
                c["mu"]["value"].as_f64()?,
                c["mu"]["error"].as_f64()?,
            ))
        })
        .collect();
    let values: Vec<f64> = fits["geometries"]
        .as_array()
        .ok_or_else(bad)?
        .iter()
        .find(|g| g["name"] == "incline")
        .and_then(|g| g["mu_of_i"]["values"].as_array())
        .ok_or_else(bad)?
        .iter()
        .filter_map(|v| v.as_f64())
        .collect();
    let [mu_s, mu_m, i0] = values[..] else {
        return Err(bad());
    };
    let (lo, hi) = points.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    let curve = Curve {
        label: "incline mu(I) fit".into(),
        color: RGBColor(30, 150, 90),
        points: (0..=40)
            .map(|k| {
                let x = lo * (hi / lo).powf(k as f64 / 40.0);
                (x, mu_s + (mu_m - mu_s) / (1.0 + i0 / x))
            })
            .collect(),
        dash: Dash::Dashed,
    };
    let note =
        format!("incline (golden quick fits.json): mu_s {mu_s:.4}, mu_m {mu_m:.4}, I0 {i0:.4}");
    Ok(ShippedIncline {
        points,
        curve,
        note,
    })
}
