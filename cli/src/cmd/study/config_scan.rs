//! `grains study intruder-config --scan DIR --plain THETA=ACC[,ACC] --out DIR`: analyses the
//! runs of `scripts/intruder-config-scan.sh` (DIR/NAME/sSEED/avg/cg.acc, DIR/NAME/sSEED/settle/
//! steady saying whether the settling met the criterion; DIR/queue the declared order) per
//! configuration and seed, picks the configuration by the rule fixed before the scan
//! (`grains_study::reproduce::placement::choose_configuration`) over the configurations of the
//! design (19.5°, 25 d, μ_w = μ_p), and reports the checks (another angle, period or μ_w) beside
//! it. The plain layer's bottom speed at each angle comes from `--plain` (the quick
//! reproduction's incline accumulators; several are averaged, as 17.5° and 18.5° for 18°).
//! Writes configurations.json, configurations.csv and configurations.md.

use crate::error::{CliError, CliResult};
use crate::files;
use grains::cg::Accumulator;
use grains::{SceneKind, SceneSpec};
use grains_study::reproduce::analysis::analyse_case;
use grains_study::reproduce::placement::{
    bottom_layer_speed, choose_configuration, configuration_rows, measure_config_run, ConfigScan,
    Configuration, MeasuredConfig, BOTTOM_LAYER, CONFIGURATION_COLUMNS,
};
use grains_study::reproduce::plan::Case;
use grains_study::reproduce::{cases, Profile};
use std::fmt::Write;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct ConfigScanArgs {
    /// The scan's directory (scripts/intruder-config-scan.sh BINARY DIR QUEUE).
    #[arg(long)]
    pub scan: PathBuf,
    /// The plain layer at an angle: THETA=ACC[,ACC...] (the mean of the files' bottom-layer
    /// speeds); repeat for each angle the scan runs.
    #[arg(long, required = true)]
    pub plain: Vec<String>,
    /// Output directory for configurations.json, configurations.csv and configurations.md.
    #[arg(long)]
    pub out: PathBuf,
}

fn read_acc(path: &Path) -> CliResult<Accumulator> {
    Ok(Accumulator::decode(&std::fs::read(path).map_err(|e| {
        CliError::BadInput(format!("{}: {e}", path.display()))
    })?)?)
}

/// The quick plan's case of `kind` nearest the angle `theta` (the analysis reads the spec from
/// the accumulator; the case gives the filters' and momentum check's parameters).
fn case_near(kind: SceneKind, theta: f64) -> Case {
    cases(Profile::Quick)
        .into_iter()
        .filter(|c| c.geometry == kind)
        .min_by(|a, b| {
            (a.parameter - theta)
                .abs()
                .total_cmp(&(b.parameter - theta).abs())
        })
        .expect("the quick plan has incline and intruder cases")
}

/// `--plain THETA=ACC[,ACC]` → (θ, the files' mean bottom-layer speed).
fn plain_speeds(args: &[String]) -> CliResult<Vec<(f64, f64)>> {
    let filters = Profile::Quick.filters();
    args.iter()
        .map(|a| {
            let bad = || {
                CliError::BadInput(format!(
                    "--plain {a}: expected THETA=ACC[,ACC] (an angle in degrees and incline \
                     accumulators)"
                ))
            };
            let (theta, paths) = a.split_once('=').ok_or_else(bad)?;
            let theta: f64 = theta.parse().map_err(|_| bad())?;
            let mut speeds = Vec::new();
            for p in paths.split(',') {
                let acc = read_acc(Path::new(p))?;
                let r = analyse_case(&case_near(SceneKind::Incline, theta), &acc, &filters)?;
                speeds.push(bottom_layer_speed(&r));
            }
            Ok((theta, speeds.iter().sum::<f64>() / speeds.len() as f64))
        })
        .collect()
}

/// The configurations' names in the queue's order (the rule's last tie-break), then any other
/// folder with runs, by name.
fn declared_order(scan: &Path) -> CliResult<Vec<String>> {
    let mut names: Vec<String> = Vec::new();
    if let Ok(queue) = std::fs::read_to_string(scan.join("queue")) {
        for line in queue.lines() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            if let Some(name) = line.split_whitespace().next() {
                if !names.iter().any(|n| n == name) {
                    names.push(name.to_string());
                }
            }
        }
    }
    let entries = std::fs::read_dir(scan)
        .map_err(|e| CliError::BadInput(format!("--scan {}: {e}", scan.display())))?;
    let mut others: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| !names.contains(n))
        .collect();
    others.sort();
    names.extend(others);
    Ok(names)
}

/// The finished seeds of one configuration: (seed, accumulator path, steady).
fn finished_seeds(dir: &Path) -> Vec<(u64, PathBuf, bool)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<(u64, PathBuf, bool)> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let seed = name.strip_prefix('s')?.parse().ok()?;
            let acc = e.path().join("avg").join("cg.acc");
            let steady = std::fs::read_to_string(e.path().join("settle").join("steady"))
                .is_ok_and(|s| s.trim() == "yes");
            acc.is_file().then_some((seed, acc, steady))
        })
        .collect();
    out.sort_by_key(|s| s.0);
    out
}

/// Whether `spec` is today's default intruder at 19.5° (the quick numerics aside).
fn is_default(spec: &SceneSpec) -> bool {
    let builtin = SceneSpec::builtin("intruder").expect("built-in intruder");
    spec.geometry == builtin.geometry && spec.material.wall_friction.is_none()
}

/// Whether the rule reads a configuration: the design's angle, period and wall friction.
fn in_design(spec: &SceneSpec) -> bool {
    spec.geometry
        .incline()
        .is_some_and(|g| g.theta == 19.5 && g.length == 25.0)
        && spec.material.wall_friction.is_none()
}

/// The scan's table as markdown.
fn table(scan: &ConfigScan) -> String {
    let row = |cells: &[String]| format!("| {} |\n", cells.join(" | "));
    let head: Vec<String> = CONFIGURATION_COLUMNS
        .iter()
        .map(|c| c.to_string())
        .collect();
    let mut md = row(&head);
    md += &row(&vec!["---".to_string(); head.len()]);
    for r in configuration_rows(scan) {
        md += &row(&r);
    }
    md
}

pub fn run(a: &ConfigScanArgs) -> CliResult<()> {
    let plain = plain_speeds(&a.plain)?;
    let filters = Profile::Quick.filters();
    let mut configurations = Vec::new();
    for name in declared_order(&a.scan)? {
        let dir = a.scan.join(&name);
        let seeds = finished_seeds(&dir);
        if seeds.is_empty() {
            continue;
        }
        let mut runs = Vec::new();
        let mut spec = None;
        for (seed, path, steady) in &seeds {
            let acc = read_acc(path)?;
            let s = SceneSpec::from_toml(&acc.header.spec_toml)?;
            let theta = s.geometry.incline().map_or(f64::NAN, |g| g.theta);
            let run = measure_config_run(
                &case_near(SceneKind::Intruder, theta),
                &acc,
                &filters,
                *seed,
                *steady,
            )?;
            eprintln!(
                "{name} s{seed}: u_b {:.3}, stagnant {:.0} d²",
                run.run.bottom_speed, run.run.stagnant_area
            );
            runs.push(run);
            spec = Some(s);
        }
        let spec = spec.expect("at least one seed");
        let theta = runs[0].theta;
        let plain_bottom = plain
            .iter()
            .find(|(t, _)| *t == theta)
            .map(|p| p.1)
            .ok_or_else(|| {
                CliError::BadInput(format!(
                    "{name}: runs at θ = {theta}° but no --plain {theta}=ACC was given"
                ))
            })?;
        let settings =
            std::fs::read_to_string(dir.join(format!("s{}", seeds[0].0)).join("settings"))
                .unwrap_or_default()
                .trim()
                .to_string();
        configurations.push(MeasuredConfig {
            name,
            settings,
            in_design: in_design(&spec),
            is_default: is_default(&spec),
            plain_bottom,
            runs,
        });
    }
    if configurations.is_empty() {
        return Err(CliError::BadInput(format!(
            "--scan {}: no finished run (NAME/sSEED/avg/cg.acc); run \
             scripts/intruder-config-scan.sh first",
            a.scan.display()
        )));
    }
    let design: Vec<Configuration> = configurations
        .iter()
        .filter(|m| m.in_design)
        .map(MeasuredConfig::configuration)
        .collect();
    let plain_19 = plain
        .iter()
        .find(|(t, _)| *t == 19.5)
        .map_or(f64::NAN, |p| p.1);
    let choice = choose_configuration(&design, plain_19, 1.0);
    let scan = ConfigScan {
        bottom_layer: format!(
            "rows of cells centred within {BOTTOM_LAYER} d above the base's top; the mean over \
             them of each row's mean v_x over its cells with grains outside the intruder"
        ),
        stagnant: "cells inside the material with |V| + 2σ below 1 % of the case's surface \
                   speed (median over columns of the surface cell's speed)"
            .into(),
        seeds: "mean of the seeds; error: half the difference of two (none for one)".into(),
        configurations,
        choice,
    };
    files::create_dir(&a.out)?;
    let mut csv = String::from(
        "configuration,seed,theta,steady,bottom_speed,plain_bottom,stagnant_area,surface_speed,\
         psi_top,psi_top_err,psi_upstream,psi_upstream_err,psi_downstream,psi_downstream_err,\
         kept,inertial_min,inertial_max\n",
    );
    for m in &scan.configurations {
        for r in &m.runs {
            let sector = |n: &str| {
                r.sectors
                    .iter()
                    .find(|s| s.name == n)
                    .map_or((f64::NAN, f64::NAN), |s| (s.mean, s.error))
            };
            let (t, u, d) = (sector("top"), sector("upstream"), sector("downstream"));
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                m.name,
                r.run.seed,
                r.theta,
                r.run.steady,
                r.run.bottom_speed,
                m.plain_bottom,
                r.run.stagnant_area,
                r.surface_speed,
                t.0,
                t.1,
                u.0,
                u.1,
                d.0,
                d.1,
                r.kept,
                r.inertial_min,
                r.inertial_max
            );
        }
    }
    files::write_atomic(&a.out.join("configurations.csv"), csv.as_bytes())?;
    files::write_atomic(
        &a.out.join("configurations.json"),
        (serde_json::to_string_pretty(&scan).expect("json") + "\n").as_bytes(),
    )?;
    let plain_line: Vec<String> = plain
        .iter()
        .map(|(t, u)| format!("{t}°: {u:.2} √(g d)"))
        .collect();
    let md = format!(
        "{}\nPlain layer's bottom speed u_plain: {}.\n\nChosen: {} ({})\n",
        table(&scan),
        plain_line.join(", "),
        scan.choice.name.as_deref().unwrap_or("none"),
        scan.choice.reason
    );
    files::write_atomic(&a.out.join("configurations.md"), md.as_bytes())?;
    print!("{md}");
    Ok(())
}
