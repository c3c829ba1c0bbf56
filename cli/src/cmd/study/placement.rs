//! `grains study intruder-placement --scan DIR --out DIR`: analyses the runs of
//! `scripts/intruder-scan.sh` (DIR/hH/avg/cg.acc, with DIR/hH/settle/steady saying whether
//! the settling met the criterion) height by height, picks the default by the rule of
//! `grains_study::reproduce::placement::choose`, and writes placement.json (what the report's "Model
//! choices" reads when shipped in docs/intruder-placement/), placement.csv and placement.md.

use crate::error::{CliError, CliResult};
use crate::files;
use grains::cg::Accumulator;
use grains::SceneKind;
use grains_study::reproduce::claims_flow::{INTRUDER_BAND, STAGNANT_FRACTION};
use grains_study::reproduce::placement::{choose, measure, Placement, PlacementScan, SHEAR_PSI};
use grains_study::reproduce::{cases, Profile};
use std::fmt::Write;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct PlacementArgs {
    /// The scan's directory (scripts/intruder-scan.sh BINARY DIR): one hH/ per height.
    #[arg(long)]
    pub scan: PathBuf,
    /// Output directory for placement.json, placement.csv and placement.md.
    #[arg(long)]
    pub out: PathBuf,
}

/// The finished heights under `scan`, sorted by height.
fn finished(scan: &Path) -> CliResult<Vec<(f64, PathBuf, bool)>> {
    let entries = std::fs::read_dir(scan)
        .map_err(|e| CliError::BadInput(format!("--scan {}: {e}", scan.display())))?;
    let mut out = Vec::new();
    for e in entries.filter_map(|e| e.ok()) {
        let name = e.file_name().to_string_lossy().to_string();
        let Some(h) = name.strip_prefix('h').and_then(|h| h.parse::<f64>().ok()) else {
            continue;
        };
        let acc = e.path().join("avg").join("cg.acc");
        if !acc.is_file() {
            continue;
        }
        let steady = std::fs::read_to_string(e.path().join("settle").join("steady"))
            .is_ok_and(|s| s.trim() == "yes");
        out.push((h, acc, steady));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("—".into(), |v| format!("{v:.digits$}"))
}

/// One markdown table row per height.
pub fn table(scan: &PlacementScan) -> String {
    let mut md = String::from(
        "| centre height (d) | gap below (d) | steady | ψ above (band) | median ψ kept | \
         kept \\|ψ\\| ≤ 0.25 | stagnant area (d²) | kept cells | I span | I0 ± jackknife |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for p in &scan.heights {
        let gap = (p.height - 5.0 - p.base_top).max(0.0);
        let _ = writeln!(
            md,
            "| {} | {:.1} | {} | {} | {:.2} | {:.0} % | {:.0} | {} | {:.3}–{:.3} | {} |",
            p.height,
            gap,
            if p.steady { "yes" } else { "no" },
            p.psi_above
                .map_or("—".into(), |(m, e, n)| format!("{m:+.2} ± {e:.2} ({n})")),
            p.psi_median_kept,
            100.0 * p.shear_fraction,
            p.stagnant_area,
            p.kept,
            p.inertial_min,
            p.inertial_max,
            match (p.i0, &p.fit_note) {
                (Some((v, e)), _) => format!("{v:.3} ± {e:.3} ({:.0} %)", 100.0 * (e / v).abs()),
                (_, Some(note)) => note.clone(),
                _ => "—".into(),
            },
        );
    }
    md
}

pub fn run(a: &PlacementArgs) -> CliResult<()> {
    let heights = finished(&a.scan)?;
    if heights.is_empty() {
        return Err(CliError::BadInput(format!(
            "--scan {}: no finished height (hH/avg/cg.acc); run scripts/intruder-scan.sh first",
            a.scan.display()
        )));
    }
    let case = cases(Profile::Quick)
        .into_iter()
        .find(|c| c.geometry == SceneKind::Intruder && c.parameter == 19.5)
        .expect("the quick plan has intruder 19.5");
    let filters = Profile::Quick.filters();
    let mut measured: Vec<Placement> = Vec::new();
    let mut cell_area = 1.0;
    for (h, path, steady) in &heights {
        let acc = Accumulator::decode(
            &std::fs::read(path)
                .map_err(|e| CliError::Failure(format!("{}: {e}", path.display())))?,
        )?;
        cell_area = acc.header.grid.cell_area();
        let p = measure(&case, &acc, &filters, *steady)?;
        eprintln!(
            "h = {h}: ψ above {:?}, stagnant {:.0} d²",
            p.psi_above, p.stagnant_area
        );
        measured.push(p);
    }
    let choice = choose(&measured, cell_area);
    let scan = PlacementScan {
        theta: 19.5,
        schedule: "intruder scene, quick numerics, one run per height from its own preparation; \
                   settled until steady (3 windows of 50, 3 %, at most 2500), then 500 time \
                   units averaged in 10 time blocks, w = 1 d, the quick profile's filters"
            .into(),
        band: format!(
            "cells above the intruder's centre within {INTRUDER_BAND} d of its surface (the ψ \
             map, unfiltered)"
        ),
        stagnant: format!(
            "cells inside the material (above the base, below the free surface, φ ≥ half the \
             column's largest, outside the intruder) whose speed |V| + 2σ stays below {}% of the surface speed (median over columns of the surface cell's speed); 'close \
             to shear': |ψ| ≤ {SHEAR_PSI}",
            100.0 * STAGNANT_FRACTION
        ),
        heights: measured,
        choice,
    };
    files::create_dir(&a.out)?;
    let mut csv = String::from(
        "height,steady,psi_above,psi_above_err,psi_above_cells,psi_median_kept,shear_fraction,\
         stagnant_area,kept,inertial_min,inertial_max,i0,i0_err\n",
    );
    for p in &scan.heights {
        let (m, e, n) = p.psi_above.unwrap_or((f64::NAN, f64::NAN, 0));
        let _ = writeln!(
            csv,
            "{},{},{m},{e},{n},{},{},{},{},{},{},{},{}",
            p.height,
            p.steady,
            p.psi_median_kept,
            p.shear_fraction,
            p.stagnant_area,
            p.kept,
            p.inertial_min,
            p.inertial_max,
            opt(p.i0.map(|x| x.0), 6),
            opt(p.i0.map(|x| x.1), 6),
        );
    }
    files::write_atomic(&a.out.join("placement.csv"), csv.as_bytes())?;
    files::write_atomic(
        &a.out.join("placement.json"),
        (serde_json::to_string_pretty(&scan).expect("json") + "\n").as_bytes(),
    )?;
    let md = format!(
        "{}\nChosen: {} ({})\n",
        table(&scan),
        scan.choice.height.map_or("none".into(), |h| format!(
            "centre {h} d above the base line"
        )),
        scan.choice.reason
    );
    files::write_atomic(&a.out.join("placement.md"), md.as_bytes())?;
    print!("{md}");
    Ok(())
}
