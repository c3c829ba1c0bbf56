//! `grains study equivalence --a A.acc --b B.acc --out DIR`: whether two ensembles of one case
//! (e.g. replicas branched from a mother state, or started flowing, against replicas each from
//! its own preparation at rest)
//! give the same fields, means and errors, within their 95 % bands (≈ 2σ) on the rheology region
//! (`grains_study::ensemble_stats::joint`), and how unusual each field's agreement is among random splits
//! of the pooled replicas (grains_study::ensemble_stats::splits). Writes DIR/equivalence.csv (per field) and
//! DIR/splits.json (the family split p-value) and DIR/region.csv (each field's region mean,
//! one value per replica: grains_study::ensemble_stats::region_means), and prints a line per field and the
//! verdict; exits 0 either way (a "not equivalent" is a result).

use crate::args;
use crate::error::{CliError, CliResult};
use crate::files;
use grains::cg::{Accumulator, BlockKind};
use grains::SceneSpec;
use grains_study::ensemble_stats::equivalence::MIN_AGREEING;
use grains_study::ensemble_stats::joint::{compare_ensembles, incomparable, JointVerdict};
use grains_study::ensemble_stats::margins::{self, MarginTest};
use grains_study::ensemble_stats::multiple_tests::JointTest;
use grains_study::ensemble_stats::region_means::{RegionComparison, REGION_LEVEL};
use grains_study::ensemble_stats::settle_times;
use grains_study::ensemble_stats::splits::{self, SPLITS, SPLIT_LEVEL, SPLIT_SEED};
use std::fmt::Write;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct EquivalenceArgs {
    /// An ensemble's merged accumulator (its replicas are the blocks).
    #[arg(long)]
    pub a: PathBuf,
    /// The other ensemble of the same case and grid.
    #[arg(long)]
    pub b: PathBuf,
    /// Output directory (equivalence.csv per field, splits.json for the whole comparison,
    /// region.csv the region means, margins.csv the equivalence within the margin).
    #[arg(long)]
    pub out: PathBuf,
    /// The margin within which the region means of v_x, μ and φ must agree to be called
    /// equivalent, relative to --b's (the reference): two one-sided tests at 5 %.
    #[arg(value_parser = args::relative_margin, long, default_value_t = margins::DEFAULT_MARGIN)]
    pub margin: f64,
    /// The two may differ in their numerics (step, scheme, skin) as well: the numerics
    /// validation (one case's ensembles under the fast and the paper numerics).
    #[arg(long)]
    pub numerics_differ: bool,
}

fn load(path: &Path) -> CliResult<(Accumulator, SceneSpec)> {
    let acc = files::read_accumulator(path)?;
    if !matches!(acc.header.kind, BlockKind::Replica { .. }) || acc.blocks.len() < 2 {
        return Err(CliError::BadInput(format!(
            "{}: not an ensemble of at least 2 replicas (its errors must come from replicas)",
            path.display()
        )));
    }
    let spec = SceneSpec::from_toml(&acc.header.spec_toml)
        .map_err(|e| CliError::BadInput(format!("{}: {e}", path.display())))?;
    Ok((acc, spec))
}

pub fn run(a: &EquivalenceArgs) -> CliResult<()> {
    let ((acc_a, spec_a), (acc_b, spec_b)) = (load(&a.a)?, load(&a.b)?);
    if let Some(why) = incomparable((&acc_a, &spec_a), (&acc_b, &spec_b), a.numerics_differ) {
        return Err(CliError::BadInput(format!(
            "--a and --b are not two ensembles of one case averaged alike: {why}"
        )));
    }
    let c = compare_ensembles((&acc_a, &spec_a), (&acc_b, &spec_b));
    let (rows, calibration) = (&c.rows, &c.calibration);
    let (na, nb) = c.replicas;
    let ha = &acc_a.header;
    let mut csv = String::from(
        "field,cells,means_agree,errors_agree,errors_agree_brown_forsythe,median_error_ratio,\
         split_p_means,split_p_errors\n",
    );
    println!("ensembles: a = {na} replicas, b = {nb} replicas");
    println!(
        "field       cells  means agree  errors agree (F, BF)  median e_a/e_b  split p (means, errors)"
    );
    let split_p = &calibration.fields;
    for (r, p) in rows.iter().zip(split_p) {
        writeln!(
            csv,
            "{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
            r.name,
            r.cells,
            r.means_agree,
            r.errors_agree,
            r.errors_agree_robust,
            r.median_error_ratio,
            p.means,
            p.errors
        )
        .expect("string");
        println!(
            "{:<10} {:>6}  {:>11.3}  {:>12.3} {:>7.3}  {:>14.3}  {:>7.3} {:>7.3}{}{}",
            r.name,
            r.cells,
            r.means_agree,
            r.errors_agree,
            r.errors_agree_robust,
            r.median_error_ratio,
            p.means,
            p.errors,
            if r.passes() { "" } else { "  FAILS" },
            if p.differs() { "  DIFFERS" } else { "" }
        );
    }
    if ha.grid.nx == 1 {
        println!("psi: not compared (a one-column grid: zero by symmetry up to its noise squared)");
    }
    files::create_dir(&a.out)?;
    files::write_atomic(&a.out.join("equivalence.csv"), csv.as_bytes())?;
    let family = serde_json::json!({
        "splits": SPLITS,
        "seed": SPLIT_SEED,
        "family_p": calibration.family,
        "differs": calibration.differs(),
    });
    files::write_atomic(
        &a.out.join("splits.json"),
        serde_json::to_string_pretty(&family)
            .expect("json")
            .as_bytes(),
    )?;
    report_region_means(&c.region, &c.joint, &c.tests, &a.out)?;
    report_margins(
        &margins::margin_tests(
            &c.region,
            c.replicas,
            a.margin,
            margins::flow_component(&spec_a),
        ),
        &c.region,
        &a.out,
    )?;
    report_settle_times(&acc_a, &acc_b, &a.out)?;
    let region_differs = c.region_differs();
    let untested = c.region_untested();
    let rule = format!(
        "every field needs at least {:.0}% of its cells inside their 95% bands: Welch's t for \
         the means, F for the replicas' variances; BF, the Brown-Forsythe test, for comparison",
        MIN_AGREEING * 100.0
    );
    match c.verdict() {
        JointVerdict::Equivalent => println!(
            "equivalent: yes (the cells' rule holds: {rule}; no region test differs, Holm at \
             {REGION_LEVEL})"
        ),
        JointVerdict::CellsDiffer => println!("equivalent: no (the cells' rule fails: {rule})"),
        JointVerdict::RegionDiffers => println!(
            "equivalent: no (the cells' rule holds, but the region tests {} differ for the \
             comparison as a whole, Holm at {REGION_LEVEL}: the observable itself differs)",
            region_differs.join(", ")
        ),
    }
    if !untested.is_empty() {
        println!(
            "  region means untested (no cell every replica resolves, or under 2 replicas): {}",
            untested.join(", ")
        );
    }
    let (differing, within) = (c.split_differs(), c.fail_within_splits());
    println!(
        "random splits of the {} pooled replicas ({SPLITS}): all fields together, p = {:.3}: {} \
         (the share of rows, the observed pair and every split, whose smallest per-test p over \
         every field's means and errors is at most the observed pair's: the correlation of cells \
         and of fields included). Per field, split p under {SPLIT_LEVEL} is marked DIFFERS (one \
         test of {}: were the tests independent, some field would fall under it by chance in \
         1 - 0.95^{} of the comparisons of agreeing ensembles)",
        na + nb,
        calibration.family,
        if calibration.differs() {
            "they differ"
        } else {
            "not inconsistent with one distribution"
        },
        2 * rows.len(),
        2 * rows.len()
    );
    let floor = splits::smallest_p(na, nb, SPLITS);
    if floor >= SPLIT_LEVEL {
        println!(
            "  with {na} against {nb} replicas no split p can fall under {SPLIT_LEVEL} (the \
             smallest attainable is {floor:.3}): the splits cannot show a difference here"
        );
    }
    if !differing.is_empty() {
        println!("  differ beyond the splits: {}", differing.join(", "));
    }
    if !within.is_empty() {
        println!(
            "  fail the 90% rule, but agree no worse than splits of the pooled replicas often \
             do (split p >= {SPLIT_LEVEL}): {}",
            within.join(", ")
        );
    }
    Ok(())
}

/// Prints and writes (DIR/settle.csv) the two ensembles' settle times and their Welch test.
fn report_settle_times(a: &Accumulator, b: &Accumulator, out: &Path) -> CliResult<()> {
    let Some(c) = settle_times::compare(a, b) else {
        return Ok(());
    };
    let mut csv = String::from("ensemble,replicas,steady,mean,error,median,min,max\n");
    println!(
        "settle times (each replica's start of averaging; a replica not steady by the maximum \
         counts at the maximum, so its side's mean is understated):"
    );
    for (name, s) in [("a", &c.a), ("b", &c.b)] {
        println!(
            "  {name}: {} replicas ({} steady), mean {:.1} ± {:.1}, median {:.1}, range {:.1}–{:.1}",
            s.replicas, s.steady, s.mean, s.error, s.median, s.min, s.max
        );
        writeln!(
            csv,
            "{name},{},{},{},{},{},{},{}",
            s.replicas, s.steady, s.mean, s.error, s.median, s.min, s.max
        )
        .expect("string");
    }
    println!(
        "  a - b = {:+.1} ± {:.1} ({:+.1} %), Welch p = {:.3}",
        c.difference,
        c.error,
        100.0 * c.difference / c.b.mean,
        c.p
    );
    files::write_atomic(&out.join("settle.csv"), csv.as_bytes())
}

/// Prints and writes (DIR/margins.csv) the equivalence of v_x, μ and φ within the margin
/// (TOST: the 90 % interval of the difference inside ±margin) and the design's minimum
/// detectable difference (two-sided 5 %, power 0.8) at these replica counts and at twice them.
fn report_margins(tests: &[MarginTest], rows: &[RegionComparison], out: &Path) -> CliResult<()> {
    println!(
        "within a margin (relative to b; the 90% interval of a - b inside ±margin, two one-sided \
         tests at {}; minimum detectable difference of the design at two-sided {} and power {}):",
        margins::ALPHA,
        margins::ALPHA,
        margins::POWER
    );
    println!(
        "field      margin  a-b relative to b (90% interval)  verdict                     MDD here  MDD at 2n  n to detect the margin  n to show equivalence"
    );
    let mut csv = String::from(
        "field,relative_margin,difference,low,high,verdict,replicas_a,replicas_b,\
         detectable_relative,detectable_relative_doubled,replicas_for_margin,\
         replicas_for_equivalence\n",
    );
    for t in tests {
        let b = rows
            .iter()
            .find(|r| r.name == t.name)
            .expect("a region row");
        if !(t.difference.is_finite() && t.detectable.is_finite()) {
            println!(
                "{:<10} untested: no region cell every replica of both resolves, or under 2 \
                 replicas (cannot decide)",
                t.name
            );
            writeln!(
                csv,
                "{},{},,,,{},{},{},,,,",
                t.name,
                t.relative_margin,
                t.verdict.word(),
                t.replicas.0,
                t.replicas.1
            )
            .expect("string");
            continue;
        }
        let rel = |x: f64| 100.0 * x / b.mean_b.abs();
        let sd = |e: f64, n: usize| e * (n as f64).sqrt();
        let need = margins::replicas_to_detect(
            sd(b.error_a, t.replicas.0),
            sd(b.error_b, t.replicas.1),
            t.margin,
            10_000,
        );
        let show = margins::replicas_to_show_equivalence(
            sd(b.error_a, t.replicas.0),
            sd(b.error_b, t.replicas.1),
            t.margin,
            10_000,
        );
        let count = |n: Option<usize>| n.map_or("over 10000".to_string(), |n| n.to_string());
        println!(
            "{:<10} {:>5.1}%  {:<32}  {:<26} {:>7.2}%  {:>8.2}%  {:<22}  {}",
            t.name,
            100.0 * t.relative_margin,
            format!(
                "{:+.2}% ({:+.2}%, {:+.2}%)",
                rel(t.difference),
                rel(t.low),
                rel(t.high)
            ),
            t.verdict.word(),
            100.0 * t.detectable,
            100.0 * t.detectable_doubled,
            count(need),
            count(show)
        );
        writeln!(
            csv,
            "{},{},{:e},{:e},{:e},{},{},{},{:.6},{:.6},{},{}",
            t.name,
            t.relative_margin,
            t.difference,
            t.low,
            t.high,
            t.verdict.word(),
            t.replicas.0,
            t.replicas.1,
            t.detectable,
            t.detectable_doubled,
            need.map_or(String::new(), |n| n.to_string()),
            show.map_or(String::new(), |n| n.to_string())
        )
        .expect("string");
    }
    println!(
        "  equivalent within the margin in every one (intersection-union test, no correction): {}",
        if margins::all_equivalent(tests) {
            "yes"
        } else {
            "no"
        }
    );
    files::write_atomic(&out.join("margins.csv"), csv.as_bytes())
}

/// Prints and writes (DIR/region.csv) each field's region mean in the two ensembles: the
/// mean over replicas of each replica's average over the region cells every replica resolves.
fn report_region_means(
    rows: &[RegionComparison],
    joint: &JointTest,
    all: &[(&str, &str, f64)],
    out: &Path,
) -> CliResult<()> {
    println!(
        "region means (each replica's average over the region cells every replica of both \
         resolves; one value per replica, so the tests keep their level):"
    );
    println!(
        "field       cells          mean a ± se          mean b ± se   (a-b)/σ  p(means)  sd a/sd b  p(spread)"
    );
    let mut csv = String::from(
        "field,cells,mean_a,error_a,mean_b,error_b,sigmas,means_p,spread_ratio,spread_p\n",
    );
    for r in rows {
        println!(
            "{:<10} {:>6}  {:>11.5} ± {:<8.5} {:>11.5} ± {:<8.5} {:>7.2}  {:>8.3}  {:>9.3}  {:>9.3}{}{}",
            r.name,
            r.cells,
            r.mean_a,
            r.error_a,
            r.mean_b,
            r.error_b,
            r.sigmas,
            r.means_p,
            r.spread_ratio,
            r.spread_p,
            if r.means_differ() { "  MEANS DIFFER" } else { "" },
            if r.spreads_differ() { "  SPREADS DIFFER" } else { "" }
        );
        writeln!(
            csv,
            "{},{},{:e},{:e},{:e},{:e},{:.4},{:.4},{:.4},{:.4}",
            r.name,
            r.cells,
            r.mean_a,
            r.error_a,
            r.mean_b,
            r.error_b,
            r.sigmas,
            r.means_p,
            r.spread_ratio,
            r.spread_p
        )
        .expect("string");
    }
    println!(
        "  differ: two-sided p under {REGION_LEVEL} (Welch's t for the means, F for the \
         replicas' variances; each test alone: agreeing ensembles fail one of {} by chance far \
         more often than 5%)",
        2 * rows.len()
    );
    let named = |k: usize| format!("{} {}", all[k].0, all[k].1);
    let smallest = (0..all.len()).min_by(|&x, &y| joint.adjusted[x].total_cmp(&joint.adjusted[y]));
    if joint.rejected.is_empty() {
        println!(
            "  all {} tests together (Holm at {REGION_LEVEL}): none differs{}",
            all.len(),
            smallest.map_or(String::new(), |k| format!(
                " (smallest adjusted p {:.3}: {})",
                joint.adjusted[k],
                named(k)
            ))
        );
    } else {
        let list: Vec<String> = joint
            .rejected
            .iter()
            .map(|&k| format!("{} (adjusted p {:.3})", named(k), joint.adjusted[k]))
            .collect();
        println!(
            "  all {} tests together (Holm at {REGION_LEVEL}): differ: {}",
            all.len(),
            list.join(", ")
        );
    }
    files::write_atomic(&out.join("region.csv"), csv.as_bytes())
}
