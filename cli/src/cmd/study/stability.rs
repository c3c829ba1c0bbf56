//! `grains study stability`: the largest stable dt/t_c per scheme for a dense pile and a
//! high-speed impact; stability.csv and a chart.

use crate::error::CliResult;
use crate::figures::{
    self,
    chart::{Chart, Marker, Panel, Series},
};
use crate::files;
use clap::Args;
use grains::integrator::Scheme;
use grains::validation::stability::{self, Scenario};
use plotters::style::RGBColor;
use rayon::prelude::*;
use std::fmt::Write;
use std::path::PathBuf;

#[derive(Args)]
pub struct StabilityArgs {
    /// Coarse bisection (30 %): checks the pipeline.
    #[arg(long)]
    quick: bool,
    /// Output directory (stability.csv, stability.svg, stability.png).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(a: StabilityArgs) -> CliResult<()> {
    let (quick, out) = (a.quick, a.out.as_path());
    files::create_dir(out)?;
    let pile = stability::settled_pile()?;
    let cases: Vec<(Scheme, Scenario)> = Scheme::ALL
        .iter()
        .flat_map(|&s| [(s, Scenario::DensePile), (s, Scenario::Impact)])
        .collect();
    let tolerance = if quick { 1.3 } else { 1.01 };
    let limits: Vec<f64> = cases
        .par_iter()
        .map(|&(s, c)| stability::limit(&pile, s, c, tolerance))
        .collect();
    let mut csv = String::from("scheme,scenario,max_stable_dt_over_tc,max_stable_tc_over_dt\n");
    for ((s, c), l) in cases.iter().zip(&limits) {
        let _ = writeln!(csv, "{},{},{:.4},{:.2}", s.name(), c.name(), l, 1.0 / l);
        println!(
            "{:<18} {:<24} dt/t_c <= {:.4}  (t_c/dt >= {:.1})",
            s.name(),
            c.name(),
            l,
            1.0 / l
        );
    }
    files::write_atomic(&out.join("stability.csv"), csv.as_bytes())?;
    // One column per scheme (x = 1, 2, ...), one series per scenario.
    let x_of =
        |scheme: Scheme| 1.0 + Scheme::ALL.iter().position(|&s| s == scheme).unwrap_or(0) as f64;
    let series = [
        (Scenario::DensePile, "dense pile", RGBColor(40, 80, 200)),
        (Scenario::Impact, "high-speed impact", RGBColor(200, 40, 40)),
    ]
    .into_iter()
    .map(|(scenario, label, color)| Series {
        label: label.into(),
        color,
        marker: Marker::Circle,
        points: cases
            .iter()
            .zip(&limits)
            .filter(|((_, c), _)| *c == scenario)
            .map(|((s, _), &l)| (x_of(*s), l, f64::NAN))
            .collect(),
        size: 7,
    })
    .collect();
    let chart = Chart {
        main: Panel {
            title: "Largest stable dt / t_c per scheme and scenario".into(),
            x_label: "scheme (see below)".into(),
            y_label: "largest stable dt / t_c".into(),
            log_x: false,
            log_y: false,
            x_range: None,
            series,
            curves: Vec::new(),
            notes: Scheme::ALL
                .iter()
                .map(|&s| format!("{} = {}", x_of(s), s.name()))
                .collect(),
            legend: true,
        },
        inset: None,
        caption: String::new(),
    };
    figures::save(&chart, &out.join("stability"))?;
    Ok(())
}
