//! `grains study calibrate`: the friction law's γ_t against the paper's statement that the
//! incline flows steadily for θ = 13.5–19.5°. Every (γ_t, θ) run is its own directory under
//! DIR/runs/ with its per-window record (`record.bin`: energy, velocity and the depth-band sums
//! of each window; `windows.csv`); runs in progress checkpoint every `--checkpoint-every` wall
//! seconds, finished ones are kept, so an interrupted study resumes where it stopped. The
//! analysis reads only the records (`grains study calibrate --analyse-only` re-applies it).

use crate::error::{CliError, CliResult};
use crate::figures::chart::{Chart, Curve, Dash, Marker, Panel, Series};
use crate::figures::{self, ramp};
use crate::files;
use crate::runner::observers::{Flow, Observer, Output};
use crate::runner::{self, RunPlan};
use grains::scene::{NumericsPreset, Setting};
use grains::{SceneSpec, World};
use grains_study::reproduce::calibrate::{
    assess, choose, next_bisection_angle, summarise, CalibrationPlan, CalibrationRun,
    CalibrationScan, RunAssessment, SettingSummary, ATTACHMENT, CRITERION,
};
use plotters::style::RGBColor;
use rayon::prelude::*;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct CalibrateArgs {
    /// 5 settings x 3 angles, runs up to 1000 time units (measured 19 minutes on 2 cores).
    #[arg(long)]
    pub quick: bool,
    /// gamma_t values, comma-separated (default 3,10,30,100,300,1000; quick 3,30,100,300,1000).
    #[arg(long, value_delimiter = ',')]
    pub gammas: Option<Vec<f64>>,
    /// Angles in degrees, comma-separated (default 13.5,...,19.5; quick 13.5,16.5,19.5).
    #[arg(long, value_delimiter = ',')]
    pub angles: Option<Vec<f64>>,
    /// Numerics of the runs: soft (k_n 1e5, t_c/20: the numerics of the shipped scans, default)
    /// | fast (the quick reproduction's) | paper.
    #[arg(long, default_value = "soft")]
    pub numerics: String,
    /// Bisection steps for the lowest steady angle (default 2; quick 0).
    #[arg(long)]
    pub bisect: Option<u32>,
    /// Longest run in time units (default 2500; quick 1000). Raising it continues the runs
    /// already in DIR from their last state, keeping their windows.
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Window of the steady criterion in time units (default 50).
    #[arg(long)]
    pub window: Option<f64>,
    /// Wall seconds between checkpoints of runs in progress.
    #[arg(long, default_value_t = 60.0)]
    pub checkpoint_every: f64,
    /// Re-apply the analysis to the finished records in DIR without running.
    #[arg(long)]
    pub analyse_only: bool,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// The scan of `--quick` and of the full study.
const QUICK_GAMMAS: [f64; 5] = [3.0, 30.0, 100.0, 300.0, 1000.0];
const FULL_GAMMAS: [f64; 6] = [3.0, 10.0, 30.0, 100.0, 300.0, 1000.0];
const QUICK_ANGLES: [f64; 3] = [13.5, 16.5, 19.5];
const FULL_ANGLES: [f64; 7] = grains_study::reproduce::plan::INCLINE_ANGLES;

/// One run: its setting, angle and directory.
#[derive(Clone)]
struct Job {
    gamma_t: f64,
    theta: f64,
    dir: PathBuf,
}

struct Done {
    job: Job,
    assessment: Result<RunAssessment, String>,
    fault: Option<String>,
}

pub fn run(a: &CalibrateArgs) -> CliResult<()> {
    let base = if a.quick {
        CalibrationPlan::QUICK
    } else {
        CalibrationPlan::FULL
    };
    let plan = CalibrationPlan {
        max_time: a.max_time.unwrap_or(base.max_time),
        window: a.window.unwrap_or(base.window),
        ..base
    };
    plan.validate()?;
    let gammas = a.gammas.clone().unwrap_or_else(|| {
        if a.quick {
            QUICK_GAMMAS.to_vec()
        } else {
            FULL_GAMMAS.to_vec()
        }
    });
    let angles = a.angles.clone().unwrap_or_else(|| {
        if a.quick {
            QUICK_ANGLES.to_vec()
        } else {
            FULL_ANGLES.to_vec()
        }
    });
    let bisect = a.bisect.unwrap_or(if a.quick { 0 } else { 2 });
    for &g in &gammas {
        // Refuse a setting the dt guard refuses before anything runs.
        spec_for(&a.numerics, g, angles[0])?.build()?;
    }
    files::create_dir(&a.out)?;
    let started = Instant::now();
    let jobs: Vec<Job> = gammas
        .iter()
        .flat_map(|&g| angles.iter().map(move |&t| (g, t)))
        .map(|(g, t)| job(&a.out, g, t))
        .collect();
    let mut done = run_jobs(&jobs, &a.numerics, &plan, a, started)?;
    // Bisection of the lowest steady angle, per setting, `bisect` steps (all settings at once).
    for _ in 0..bisect {
        let next: Vec<Job> = gammas
            .iter()
            .filter_map(|&g| {
                let runs = of_setting(&done, g);
                let tried: Vec<f64> = runs.iter().map(|r| r.0).collect();
                next_bisection_angle(&summarise(g, &runs), &tried).map(|t| job(&a.out, g, t))
            })
            .collect();
        if next.is_empty() {
            break;
        }
        done.extend(run_jobs(&next, &a.numerics, &plan, a, started)?);
    }
    report(&done, &gammas, &plan, &a.numerics, &a.out, started)
}

fn job(out: &Path, gamma_t: f64, theta: f64) -> Job {
    Job {
        gamma_t,
        theta,
        dir: out.join("runs").join(format!("g{gamma_t}-t{theta}")),
    }
}

fn spec_for(numerics: &str, gamma_t: f64, theta: f64) -> CliResult<SceneSpec> {
    let mut spec = SceneSpec::builtin("incline")?;
    spec.apply_numerics(NumericsPreset::parse(numerics)?)?;
    spec.apply(Setting::GammaT(gamma_t))?;
    spec.apply(Setting::Theta(theta))?;
    Ok(spec)
}

fn of_setting(done: &[Done], g: f64) -> Vec<(f64, RunAssessment)> {
    done.iter()
        .filter(|d| d.job.gamma_t == g)
        .filter_map(|d| d.assessment.as_ref().ok().map(|a| (d.job.theta, a.clone())))
        .collect()
}

fn run_jobs(
    jobs: &[Job],
    numerics: &str,
    plan: &CalibrationPlan,
    a: &CalibrateArgs,
    started: Instant,
) -> CliResult<Vec<Done>> {
    let total = jobs.len();
    let finished = std::sync::atomic::AtomicUsize::new(0);
    jobs.par_iter()
        .with_max_len(1)
        .map(|job| {
            let spec = spec_for(numerics, job.gamma_t, job.theta)?;
            let (record, fault) = if a.analyse_only {
                match read_record(&job.dir, &spec, plan) {
                    Some(r) => (r, None),
                    None => {
                        eprintln!(
                            "calibrate: gamma_t = {} theta = {}: no finished record in {} (not \
                             run yet; left out)",
                            job.gamma_t,
                            job.theta,
                            job.dir.display()
                        );
                        return Ok(None);
                    }
                }
            } else {
                run_one(job, &spec, plan, a.checkpoint_every)?
            };
            let assessment =
                assess(&record, &spec, spec.material.density).map_err(|e| e.to_string());
            let k = finished.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            eprintln!(
                "calibrate [{k}/{total}, {:.0} s]: gamma_t = {} theta = {}: {}",
                started.elapsed().as_secs_f64(),
                job.gamma_t,
                job.theta,
                match (&assessment, &fault) {
                    (_, Some(f)) => format!("fault: {f}"),
                    (Ok(x), _) if x.steady =>
                        format!("steady at t = {:.0}", x.steady_at.unwrap_or(f64::NAN)),
                    (Ok(x), _) if x.steady_in_time => format!(
                        "not steady: flat for {} windows but -sxy/syy = {:.4} ± {:.4} vs tan = {:.4}",
                        x.windows_averaged,
                        x.stress_ratio.value,
                        x.stress_ratio.error,
                        job.theta.to_radians().tan()
                    ),
                    (Ok(x), _) => format!(
                        "not steady by t = {:.0} (mean v_x {:.3})",
                        x.end_time, x.final_mean_vx
                    ),
                    (Err(e), _) => e.clone(),
                }
            );
            Ok(Some(Done {
                job: job.clone(),
                assessment,
                fault,
            }))
        })
        .collect::<CliResult<Vec<Option<Done>>>>()
        .map(|v| v.into_iter().flatten().collect())
}

/// A finished record of this spec and plan, if the directory has one.
fn read_record(dir: &Path, spec: &SceneSpec, plan: &CalibrationPlan) -> Option<CalibrationRun> {
    let r = CalibrationRun::decode(&std::fs::read(dir.join("record.bin")).ok()?).ok()?;
    let digest = grains::cg::accumulator::spec_digest(&spec.identity_toml());
    (r.plan == *plan && r.acc.header.spec_digest == digest).then_some(r)
}

/// Runs (or resumes, or keeps) one calibration run; a fault ends the run with its record so far.
fn run_one(
    job: &Job,
    spec: &SceneSpec,
    plan: &CalibrationPlan,
    checkpoint_every: f64,
) -> CliResult<(CalibrationRun, Option<String>)> {
    if let Some(r) = read_record(&job.dir, spec, plan) {
        return Ok((r, None));
    }
    files::create_dir(&job.dir)?;
    let ckpt = job.dir.join("state.ckpt");
    let resumed = std::fs::read(&ckpt)
        .ok()
        .and_then(|b| grains::Checkpoint::decode(&b).ok())
        .filter(|ck| ck.spec.same_identity(spec))
        .and_then(|ck| {
            let mut r = CalibrationRun::decode(ck.attachment(ATTACHMENT)?).ok()?;
            let world = World::restore(&ck).ok()?;
            // A finished run continues under a longer --max-time (its windows are kept).
            r.extend_to(plan, world.dt()).then_some((world, r))
        });
    let (mut world, record) = match resumed {
        Some(x) => x,
        None => {
            let w = spec.build()?;
            let r = CalibrationRun::new(spec, &w, plan)?;
            (w, r)
        }
    };
    let mut observer = Recording(record);
    let fault = if observer.0.finished(&world) {
        None
    } else {
        let run_plan = RunPlan {
            // The scan prints a line per finished run, not each run's progress.
            progress: Some(&|_, _| {}),
            ..RunPlan::bare(
                observer.0.steps_left(&world),
                job.dir.clone(),
                job.dir.display().to_string(),
                checkpoint_every,
                "rerun the same `grains study calibrate` command",
            )
        };
        match runner::drive(spec, &mut world, &run_plan, None, &mut [&mut observer]) {
            Ok(()) => None,
            Err(e @ CliError::Interrupted { .. }) => return Err(e),
            Err(e) => Some(e.to_string()),
        }
    };
    let record = observer.0;
    files::write_atomic(
        &job.dir.join("windows.csv"),
        windows_csv(&record).as_bytes(),
    )?;
    files::write_atomic(&job.dir.join("record.bin"), &record.encode())?;
    Ok((record, fault))
}

/// The calibration run's record as an observer of the run driver: it samples after every step,
/// rides in every checkpoint, and ends the run when it has what it needs.
struct Recording(CalibrationRun);

impl Observer<CliError> for Recording {
    fn after_step(&mut self, world: &World) -> CliResult<Flow> {
        let windows = self.0.windows.len();
        self.0.observe(world);
        // Only a closed window can make the run steady (the time limit is the driver's
        // `steps`): the criterion's scan of the windows runs once per window, not per step.
        let closed = self.0.windows.len() > windows;
        Ok(if closed && self.0.finished(world) {
            Flow::Stop
        } else {
            Flow::Continue
        })
    }

    fn attachment(&self) -> Option<(String, Vec<u8>)> {
        Some((ATTACHMENT.into(), self.0.encode()))
    }
}

impl Output for Recording {}

fn windows_csv(r: &CalibrationRun) -> String {
    let mut s = String::from("t_end,kinetic_energy_per_grain,mean_vx\n");
    for w in &r.windows {
        let _ = writeln!(s, "{:?},{:?},{:?}", w.t_end, w.kinetic_energy, w.mean_vx);
    }
    s
}

fn fmt(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        String::new()
    }
}

fn report(
    done: &[Done],
    gammas: &[f64],
    plan: &CalibrationPlan,
    numerics: &str,
    out: &Path,
    started: Instant,
) -> CliResult<()> {
    let summaries: Vec<SettingSummary> = gammas
        .iter()
        .map(|&g| summarise(g, &of_setting(done, g)))
        .collect();
    let csv = settings_csv(&summaries);
    files::write_atomic(&out.join("calibrate-runs.csv"), runs_csv(done).as_bytes())?;
    files::write_atomic(&out.join("calibrate.csv"), csv.as_bytes())?;
    let chosen = choose(&summaries);
    let scan = scan_record(&summaries, chosen, plan, numerics, started);
    files::write_atomic(
        &out.join("calibrate.json"),
        (serde_json::to_string_pretty(&scan).expect("json") + "\n").as_bytes(),
    )?;
    let chart = chart(&summaries, done, numerics);
    figures::save(&chart, &out.join("calibrate"))?;
    println!("{csv}");
    match chosen {
        Some(s) => println!(
            "chosen gamma_t = {} ({}); calibrate.csv, calibrate-runs.csv, calibrate.json, \
             calibrate.svg/png in {}",
            s.gamma_t,
            if s.window_steady() {
                "steady over the whole scanned window"
            } else {
                "NO setting is steady over the whole window: the closest"
            },
            out.display()
        ),
        None => {
            return Err(CliError::Failure(
                "no calibration run could be assessed".into(),
            ))
        }
    }
    Ok(())
}

/// calibrate-runs.csv: one row per run (setting × angle), sorted by setting then angle.
fn runs_csv(done: &[Done]) -> String {
    let mut runs_csv = String::from(
        "gamma_t,theta,steady,steady_in_time,momentum_balanced,steady_at,end_time,final_mean_vx,windows_averaged,kept_bands,\
         mu,mu_err,phi,phi_err,inertial,inertial_err,stress_ratio,stress_ratio_err,tan_theta,fault\n",
    );
    let mut sorted: Vec<&Done> = done.iter().collect();
    sorted.sort_by(|a, b| {
        (a.job.gamma_t, a.job.theta)
            .partial_cmp(&(b.job.gamma_t, b.job.theta))
            .expect("finite settings")
    });
    for d in &sorted {
        let tan = d.job.theta.to_radians().tan();
        let fault = d.fault.clone().unwrap_or_default().replace(',', ";");
        match &d.assessment {
            Ok(x) => {
                let _ = writeln!(
                    runs_csv,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    d.job.gamma_t,
                    d.job.theta,
                    x.steady,
                    x.steady_in_time,
                    x.momentum_balanced,
                    x.steady_at.map(fmt).unwrap_or_default(),
                    fmt(x.end_time),
                    fmt(x.final_mean_vx),
                    x.windows_averaged,
                    x.kept_bands,
                    fmt(x.mu.value),
                    fmt(x.mu.error),
                    fmt(x.phi.value),
                    fmt(x.phi.error),
                    fmt(x.inertial.value),
                    fmt(x.inertial.error),
                    fmt(x.stress_ratio.value),
                    fmt(x.stress_ratio.error),
                    fmt(tan),
                    fault
                );
            }
            Err(e) => {
                let _ = writeln!(
                    runs_csv,
                    "{},{},false,,,,,,,,,,,,,,,,{},{}",
                    d.job.gamma_t,
                    d.job.theta,
                    fmt(tan),
                    if fault.is_empty() {
                        e.replace(',', ";")
                    } else {
                        fault
                    }
                );
            }
        }
    }
    runs_csv
}

/// calibrate.csv: one row per setting, its steady angles and its μ(I) fit.
fn settings_csv(summaries: &[SettingSummary]) -> String {
    let mut csv = String::from(
        "gamma_t,steady_angles,unsteady_angles,window_steady,lowest_steady,highest_unsteady_below,\
         mu_s,mu_s_err,mu_m,mu_m_err,i0,i0_err,chi2_red,phi\n",
    );
    for s in summaries {
        let list = |steady: bool| {
            s.angles
                .iter()
                .filter(|a| a.1 == steady)
                .map(|a| a.0.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        };
        let p = |k: usize| {
            s.fit
                .as_ref()
                .map(|f| (fmt(f.values[k]), fmt(f.errors[k])))
                .unwrap_or_default()
        };
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            s.gamma_t,
            list(true),
            list(false),
            s.window_steady(),
            s.lowest_steady.map(|x| x.to_string()).unwrap_or_default(),
            s.highest_unsteady_below
                .map(|x| x.to_string())
                .unwrap_or_default(),
            p(0).0,
            p(0).1,
            p(1).0,
            p(1).1,
            p(2).0,
            p(2).1,
            s.fit
                .as_ref()
                .map(|f| fmt(f.chi2_reduced))
                .unwrap_or_default(),
            s.phi.map(fmt).unwrap_or_default()
        );
    }
    csv
}

/// calibrate.json: the scan, its criterion and the setting it chooses (read by the report).
fn scan_record(
    summaries: &[SettingSummary],
    chosen: Option<&SettingSummary>,
    plan: &CalibrationPlan,
    numerics: &str,
    started: Instant,
) -> CalibrationScan {
    CalibrationScan {
        numerics: numerics.to_string(),
        plan: *plan,
        criterion: CRITERION.to_string(),
        settings: summaries.to_vec(),
        chosen_gamma_t: chosen.map(|s| s.gamma_t),
        chosen_reason: chosen.map(|s| {
            if s.window_steady() {
                "every scanned angle of 13.5-19.5 steady; the largest gamma_t among those (closest \
                 to the paper's Coulomb friction)"
                    .to_string()
            } else {
                "no setting is steady at every scanned angle of 13.5-19.5: the lowest steady \
                 angle, then the most steady angles"
                    .to_string()
            }
        }),
        wall_seconds: started.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    }
}

fn chart(summaries: &[SettingSummary], done: &[Done], numerics: &str) -> Chart {
    let mu_s: Vec<(f64, f64, f64)> = summaries
        .iter()
        .filter_map(|s| {
            s.fit
                .as_ref()
                .map(|f| (s.gamma_t, f.values[0], f.errors[0]))
        })
        .collect();
    let xs: Vec<f64> = summaries.iter().map(|s| s.gamma_t).collect();
    let (lo, hi) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let tan = |t: f64| t.to_radians().tan();
    let main = Panel {
        title: "friction law calibration: mu_s of the incline vs gamma_t".into(),
        x_label: "gamma_t (sqrt(g/d)), c_t = gamma_t m_eff".into(),
        y_label: "mu_s (fit over steady angles)".into(),
        log_x: true,
        log_y: false,
        x_range: None,
        series: vec![Series {
            label: "mu_s".into(),
            color: RGBColor(200, 40, 40),
            marker: Marker::Circle,
            points: mu_s,
            size: 5,
        }],
        curves: [13.5, 19.5]
            .iter()
            .map(|&t| Curve {
                label: format!("tan {t}°"),
                color: RGBColor(90, 90, 90),
                points: vec![(lo, tan(t)), (hi, tan(t))],
                dash: Dash::Dashed,
            })
            .collect(),
        notes: summaries
            .iter()
            .map(|s| {
                let steady: Vec<String> = s
                    .angles
                    .iter()
                    .map(|a| format!("{}{}", a.0, if a.1 { "" } else { "✗" }))
                    .collect();
                format!(
                    "gamma_t = {}: {} (✗ = not steady)",
                    s.gamma_t,
                    steady.join(", ")
                )
            })
            .collect(),
        legend: true,
    };
    let mut angles: Vec<f64> = done.iter().map(|d| d.job.theta).collect();
    angles.sort_by(f64::total_cmp);
    angles.dedup();
    let n = angles.len().max(2) as f64 - 1.0;
    let inset = Panel {
        title: "mean velocity at the end".into(),
        x_label: "gamma_t".into(),
        y_label: "<v_x>".into(),
        log_x: true,
        log_y: false,
        x_range: None,
        series: angles
            .iter()
            .enumerate()
            .map(|(k, &t)| Series {
                label: format!("{t}°"),
                color: ramp(k as f64 / n),
                marker: Marker::Circle,
                points: done
                    .iter()
                    .filter(|d| d.job.theta == t)
                    .filter_map(|d| {
                        d.assessment
                            .as_ref()
                            .ok()
                            .map(|a| (d.job.gamma_t, a.final_mean_vx, f64::NAN))
                    })
                    .collect(),
                size: 3,
            })
            .collect(),
        curves: Vec::new(),
        notes: Vec::new(),
        legend: true,
    };
    Chart {
        main,
        inset: Some(inset),
        caption: format!("incline N = 1500, L = 25 d, numerics {numerics}"),
    }
}
