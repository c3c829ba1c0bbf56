//! The intruder's placement, measured: the paper gives the intruder's radius (5 d) but not its
//! height. For each height of a scan (intruder scene at 19.5°, one run per height from its
//! own preparation, settled until steady, averaged like the quick reproduction), the numbers
//! the paper's description speaks of: ψ in the band just above the intruder ("extensional,
//! ψ ≈ 1"), how much of the kept region is close to shear ("ψ = 0 in most of the region"), the
//! stagnant area, and what the μ(I) fit of the kept cells can determine (the span of I and
//! the jackknife error of I0). `choose` picks the default height from them by a stated rule.

use crate::reproduce::analysis::{analyse_case, fit_points, jackknife_errors, CaseResult};
use crate::reproduce::claims_flow::{
    intruder_band_of, mean_of, EXTENSIONAL_PSI, INTRUDER_BAND, STAGNANT_FRACTION,
};
use crate::reproduce::collapse::{against, Comparison};
use crate::reproduce::plan::Case;
use grains::cg::fields::F;
use grains::cg::filters::{surface_heights, FilterOptions, BASE_TOP};
use grains::cg::Accumulator;
use grains::error::EngineError;
use serde::{Deserialize, Serialize};

/// |ψ| up to which a kept cell counts as "close to shear".
pub const SHEAR_PSI: f64 = 0.25;

/// What one height of the scan shows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// Centre height above y = 0, in d.
    pub height: f64,
    /// The top of the run's base (`InclineGeometry::base_top`): the gap under the intruder is
    /// `height − R − base_top`. A file without it was measured on the 0.3 d base (top 0.8 d).
    #[serde(default = "scan_base_top")]
    pub base_top: f64,
    /// Whether the run met the steady criterion before averaging.
    pub steady: bool,
    /// Mean ψ over the band (upper half, within `INTRUDER_BAND` of the surface), its error
    /// (mean of the cells' errors) and the number of cells with a defined ψ.
    pub psi_above: Option<(f64, f64, usize)>,
    /// Median ψ of the kept cells.
    pub psi_median_kept: f64,
    /// Fraction of the kept cells with |ψ| ≤ `SHEAR_PSI`.
    pub shear_fraction: f64,
    /// Area (d²) of the stagnant cells (`stagnant_area`: |V| + 2σ below `STAGNANT_FRACTION`
    /// of the surface speed; the shipped height scan's file says it was measured with |V|
    /// alone, its `PlacementScan::stagnant`).
    pub stagnant_area: f64,
    /// Kept cells (the quick profile's filters) and the span of I over them.
    pub kept: usize,
    pub inertial_min: f64,
    pub inertial_max: f64,
    /// The μ(I) fit's I0 and its delete-one-block jackknife error, when the fit converges.
    pub i0: Option<(f64, f64)>,
    /// Why there is no I0 or no error of it, if not.
    pub fit_note: Option<String>,
    /// Why the run keeps no cell, if it does not.
    pub exclusion: Option<String>,
}

impl Placement {
    /// Whether the band above the intruder is extensional: mean ψ above `EXTENSIONAL_PSI`
    /// beyond 2σ.
    pub fn extensional_above(&self) -> bool {
        self.psi_above
            .is_some_and(|(m, e, _)| against(m, e, EXTENSIONAL_PSI) == Comparison::Above)
    }

    /// I0's relative jackknife error.
    pub fn i0_relative_error(&self) -> Option<f64> {
        self.i0.map(|(v, e)| (e / v).abs())
    }
}

/// The base the height scan's shipped runs stood on (jitter 0.3: top 0.8 d).
fn scan_base_top() -> f64 {
    BASE_TOP
}

/// Measures one height's averaged run (`steady`: whether its settling met the criterion).
pub fn measure(
    case: &Case,
    acc: &Accumulator,
    filters: &FilterOptions,
    steady: bool,
) -> Result<Placement, EngineError> {
    let r = analyse_case(case, acc, filters)?;
    let intruder = r
        .spec
        .geometry
        .intruder()
        .cloned()
        .ok_or_else(|| EngineError::Scene("the placement scan needs intruder runs".into()))?;
    let mut psi: Vec<f64> = r
        .points
        .iter()
        .map(|p| p.psi)
        .filter(|v| v.is_finite())
        .collect();
    psi.sort_by(f64::total_cmp);
    let shear = psi.iter().filter(|v| v.abs() <= SHEAR_PSI).count();
    let inertial = r.points.iter().map(|p| p.inertial.value);
    let points: Vec<_> = r.points.iter().collect();
    let fit = fit_points("intruder", &points).mu;
    let jackknife = fit
        .as_ref()
        .ok()
        .and_then(|_| jackknife_errors("intruder", &[(case, acc)], filters));
    // I0 with its jackknife error only when both exist (a JSON file cannot hold a NaN).
    let i0 = fit
        .as_ref()
        .ok()
        .zip(jackknife.as_ref())
        .map(|(f, j)| (f.values[2], j.mu_errors[2]))
        .filter(|(v, e)| v.is_finite() && e.is_finite());
    let fit_note = match (&fit, &jackknife) {
        // The fit's message up to its numbers: "leaves mu_s undetermined or unphysical".
        (Err(e), _) => Some(format!(
            "no μ(I) fit: {}",
            e.split(" (")
                .next()
                .unwrap_or(e)
                .trim_start_matches("mu(I) fit ")
        )),
        (Ok(f), None) => Some(format!(
            "the fit converges (I0 = {:.3}) but a leave-one-block-out fit fails: no error",
            f.values[2]
        )),
        _ => None,
    };
    let base_top = r.spec.geometry.incline().map_or(BASE_TOP, |i| i.base_top());
    Ok(Placement {
        height: intruder.height,
        base_top,
        steady,
        psi_above: mean_of(&intruder_band_of(&r)),
        psi_median_kept: psi.get(psi.len() / 2).copied().unwrap_or(f64::NAN),
        shear_fraction: shear as f64 / psi.len().max(1) as f64,
        stagnant_area: stagnant_area(&r),
        kept: r.points.len(),
        inertial_min: inertial.clone().fold(f64::INFINITY, f64::min),
        inertial_max: inertial.fold(f64::NEG_INFINITY, f64::max),
        i0,
        fit_note,
        exclusion: if steady {
            r.exclusion
        } else {
            Some("not steady by the end of settling".into())
        },
    })
}

/// The default height and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Choice {
    pub height: Option<f64>,
    pub reason: String,
}

/// The rule: among the heights that flow steadily and whose band above the intruder is
/// extensional (mean ψ above 0.5 beyond 2σ), the smallest stagnant area; within one cell's
/// area of it, the largest fraction of kept cells close to shear; then the lowest. With no
/// extensional height, the same two criteria over every height that flows steadily, and the
/// reason says that none matched the first part of the description.
pub fn choose(scan: &[Placement], cell_area: f64) -> Choice {
    let steady: Vec<&Placement> = scan.iter().filter(|p| p.exclusion.is_none()).collect();
    let candidates: Vec<&Placement> = steady
        .iter()
        .copied()
        .filter(|p| p.extensional_above())
        .collect();
    let (pool, matched) = if candidates.is_empty() {
        (steady, false)
    } else {
        (candidates, true)
    };
    let least = pool
        .iter()
        .map(|p| p.stagnant_area)
        .fold(f64::INFINITY, f64::min);
    let mut near: Vec<&Placement> = pool
        .iter()
        .copied()
        .filter(|p| p.stagnant_area <= least + cell_area)
        .collect();
    near.sort_by(|a, b| {
        b.shear_fraction
            .total_cmp(&a.shear_fraction)
            .then(a.height.total_cmp(&b.height))
    });
    let Some(p) = near.first() else {
        return Choice {
            height: None,
            reason: "no height flows steadily".into(),
        };
    };
    let first = if matched {
        format!(
            "{} of {} heights extensional above the intruder (band within {INTRUDER_BAND} d, \
             ψ > {EXTENSIONAL_PSI} beyond 2σ); of those",
            pool.len(),
            scan.len()
        )
    } else {
        format!(
            "none of the {} heights makes the band above the intruder extensional (ψ > \
             {EXTENSIONAL_PSI} beyond 2σ); of the {} that flow steadily",
            scan.len(),
            pool.len()
        )
    };
    Choice {
        height: Some(p.height),
        reason: format!(
            "{first}, the least stagnant area ({:.0} d²), then the most kept cells close to \
             shear ({:.0} % with |ψ| ≤ {SHEAR_PSI})",
            p.stagnant_area,
            100.0 * p.shear_fraction
        ),
    }
}

/// The scan as shipped in docs/intruder-placement/placement.json.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacementScan {
    pub theta: f64,
    pub schedule: String,
    pub band: String,
    pub stagnant: String,
    pub heights: Vec<Placement>,
    pub choice: Choice,
}

/// The cells inside the material of an incline or intruder case: above the base's top, below
/// the column's free surface, φ at least half the column's largest, outside the intruder.
fn material_cells(r: &CaseResult) -> Vec<usize> {
    let g = &r.fields.grid;
    let nx = g.nx as usize;
    let base_top = r.spec.geometry.incline().map_or(BASE_TOP, |i| i.base_top());
    let intruder = r.spec.geometry.intruder();
    let surface = surface_heights(&r.fields);
    let column_max: Vec<f64> = (0..nx)
        .map(|ix| {
            (0..g.ny as usize)
                .map(|k| r.fields.get(k * nx + ix, F::Phi))
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max)
        })
        .collect();
    (0..g.cells())
        .filter(|&c| {
            let (ix, iy) = (c % nx, c / nx);
            let (x, y) = g.center(ix as u32, iy as u32);
            let outside = intruder.is_none_or(|i| libm::hypot(x - i.x, y - i.height) > i.radius);
            let phi = r.fields.get(c, F::Phi);
            y > base_top
                && y <= surface[ix]
                && outside
                && phi.is_finite()
                && phi >= 0.5 * column_max[ix]
        })
        .collect()
}

/// The case's speed scale: the median over columns of the speed of the column's surface cell
/// (robust to a fast, nearly empty cell, which the fastest cell need not be).
pub fn surface_speed(r: &CaseResult) -> f64 {
    let g = &r.fields.grid;
    let nx = g.nx as usize;
    let surface = surface_heights(&r.fields);
    let speed = |c: usize| libm::hypot(r.fields.get(c, F::Vx), r.fields.get(c, F::Vy));
    let mut speeds: Vec<f64> = (0..nx)
        .filter_map(|ix| {
            let iy = (0..g.ny)
                .rev()
                .find(|&iy| g.center(ix as u32, iy).1 <= surface[ix])?;
            Some(speed(iy as usize * nx + ix))
        })
        .filter(|v| v.is_finite())
        .collect();
    speeds.sort_by(f64::total_cmp);
    speeds.get(speeds.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The area (d²) of the stagnant cells: cells inside the material (`material_cells`) whose
/// speed |V| + 2σ (σ = √(σx² + σy²) from the time blocks) stays below `STAGNANT_FRACTION` of the
/// case's own speed scale, its surface speed (`surface_speed`).
pub fn stagnant_area(r: &CaseResult) -> f64 {
    let scale = surface_speed(r);
    let f = &r.fields;
    let stagnant = material_cells(r)
        .into_iter()
        .filter(|&c| {
            let speed = libm::hypot(f.get(c, F::Vx), f.get(c, F::Vy));
            let error = libm::hypot(f.err(c, F::Vx), f.err(c, F::Vy));
            speed + 2.0 * error < STAGNANT_FRACTION * scale
        })
        .count();
    stagnant as f64 * f.grid.cell_area()
}

/// How thick the bottom layer is, in d above the base's top.
pub const BOTTOM_LAYER: f64 = 2.0;

/// The bottom layer's speed: the mean over the rows of cells whose centre lies within
/// `BOTTOM_LAYER` above the base's top (`InclineGeometry::base_top`) of each row's mean v_x
/// over its cells that hold grains (ρ > 0) and lie outside the intruder — the row means over
/// the whole period, as the plain layer's one column is. NaN where no such cell exists.
pub fn bottom_layer_speed(c: &CaseResult) -> f64 {
    let Some(g) = c.spec.geometry.incline() else {
        return f64::NAN;
    };
    let top = g.base_top();
    let intruder = c.spec.geometry.intruder();
    let grid = &c.fields.grid;
    let nx = grid.nx as usize;
    let mut rows = Vec::new();
    for iy in 0..grid.ny {
        let y = grid.center(0, iy).1;
        if !(y > top && y <= top + BOTTOM_LAYER) {
            continue;
        }
        let speeds: Vec<f64> = (0..nx)
            .filter_map(|ix| {
                let (x, y) = grid.center(ix as u32, iy);
                let outside =
                    intruder.is_none_or(|i| libm::hypot(x - i.x, y - i.height) > i.radius);
                let cell = iy as usize * nx + ix;
                let vx = c.fields.get(cell, F::Vx);
                (outside && c.fields.get(cell, F::Rho) > 0.0 && vx.is_finite()).then_some(vx)
            })
            .collect();
        if !speeds.is_empty() {
            rows.push(speeds.iter().sum::<f64>() / speeds.len() as f64);
        }
    }
    if rows.is_empty() {
        return f64::NAN;
    }
    rows.iter().sum::<f64>() / rows.len() as f64
}

/// One seed's run of one configuration, as the rule reads it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedRun {
    pub seed: u64,
    /// Whether the settling met the steady criterion before averaging.
    pub steady: bool,
    /// `bottom_layer_speed`, in √(g d).
    pub bottom_speed: f64,
    /// Area (d²) of the stagnant cells (`stagnant_cells`).
    pub stagnant_area: f64,
}

/// A value over a configuration's seeds: their mean, and half the difference of two seeds (the
/// standard error of the mean of two); with one seed, no error (NaN: the rule then ties on the
/// value alone and the table says so).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OverSeeds {
    pub mean: f64,
    pub error: f64,
}

/// The mean of `values` and their standard error (sd / √n; half the difference for two).
pub fn over_seeds(values: &[f64]) -> OverSeeds {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let error = if values.len() < 2 {
        f64::NAN
    } else {
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
        (var / n).sqrt()
    };
    OverSeeds { mean, error }
}

/// One configuration of the intruder scan: its name, whether it is today's default, and its
/// seeds' runs (in the scan's declared order, which is the rule's last tie-break).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Configuration {
    pub name: String,
    pub is_default: bool,
    pub seeds: Vec<SeedRun>,
}

impl Configuration {
    /// The bottom layer's speed over the seeds.
    pub fn bottom_speed(&self) -> OverSeeds {
        over_seeds(
            &self
                .seeds
                .iter()
                .map(|s| s.bottom_speed)
                .collect::<Vec<_>>(),
        )
    }

    /// The stagnant area over the seeds.
    pub fn stagnant_area(&self) -> OverSeeds {
        over_seeds(
            &self
                .seeds
                .iter()
                .map(|s| s.stagnant_area)
                .collect::<Vec<_>>(),
        )
    }

    /// |1 − u_b / u_plain|, the bottom layer's departure from the plain layer's at the same
    /// angle, and its error (the seeds' error of u_b over u_plain; u_plain's own is far smaller:
    /// one column averaged over the whole period).
    pub fn departure(&self, plain_bottom: f64) -> OverSeeds {
        let u = self.bottom_speed();
        OverSeeds {
            mean: (1.0 - u.mean / plain_bottom).abs(),
            error: u.error / plain_bottom.abs(),
        }
    }
}

/// The configuration the rule chooses, and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfigChoice {
    pub name: Option<String>,
    pub reason: String,
}

/// Whether `b` lies within 2σ of `a` (σ from both errors; a NaN error counts as 0).
fn within_two_sigma(a: OverSeeds, b: OverSeeds, floor: f64) -> bool {
    let e = |x: f64| if x.is_finite() { x } else { 0.0 };
    (a.mean - b.mean).abs() <= (2.0 * libm::hypot(e(a.error), e(b.error))).max(floor)
}

/// The rule (fixed before the scan, docs/intruder-placement.md, "The rule"): the intruder flow
/// should be "a small deviation from a shear flow", so
/// 1. the pool: configurations every seed of which met the steady criterion (none: all);
/// 2. the least departure of the bottom layer's speed from the plain layer's at the same angle,
///    |1 − u_b / u_plain| (seeds combined by `over_seeds`); every configuration within 2σ of
///    that least (σ from both errors) ties with it;
/// 3. among those, the least stagnant area; within 2σ or one cell's area (`cell_area`) of it
///    ties;
/// 4. among those, today's default if it is one, else the first in the scan's declared order.
///
/// ψ above the intruder is the claim under test and does not enter.
pub fn choose_configuration(
    configs: &[Configuration],
    plain_bottom: f64,
    cell_area: f64,
) -> ConfigChoice {
    if !(plain_bottom.is_finite() && plain_bottom != 0.0) {
        return ConfigChoice {
            name: None,
            reason: format!("the plain layer's bottom speed ({plain_bottom}) is no scale"),
        };
    }
    let measured: Vec<&Configuration> = configs
        .iter()
        .filter(|c| !c.seeds.is_empty() && c.bottom_speed().mean.is_finite())
        .collect();
    let steady: Vec<&Configuration> = measured
        .iter()
        .copied()
        .filter(|c| c.seeds.iter().all(|s| s.steady))
        .collect();
    let (pool, all_steady) = if steady.is_empty() {
        (measured, false)
    } else {
        (steady, true)
    };
    let least = |pool: &[&Configuration], key: &dyn Fn(&Configuration) -> OverSeeds| {
        pool.iter()
            .map(|c| key(c))
            .min_by(|a, b| a.mean.total_cmp(&b.mean))
    };
    let departure = |c: &Configuration| c.departure(plain_bottom);
    let Some(best) = least(&pool, &departure) else {
        return ConfigChoice {
            name: None,
            reason: "no configuration was measured".into(),
        };
    };
    let near: Vec<&Configuration> = pool
        .iter()
        .copied()
        .filter(|c| within_two_sigma(best, departure(c), 0.0))
        .collect();
    let stagnant = |c: &Configuration| c.stagnant_area();
    let fewest = least(&near, &stagnant).expect("the best is near itself");
    let tied: Vec<&Configuration> = near
        .iter()
        .copied()
        .filter(|c| within_two_sigma(fewest, stagnant(c), cell_area))
        .collect();
    let chosen = tied
        .iter()
        .find(|c| c.is_default)
        .or(tied.first())
        .expect("the least stagnant is tied with itself");
    let d = departure(chosen);
    ConfigChoice {
        name: Some(chosen.name.clone()),
        reason: format!(
            "{} of {} configurations {}; {} within 2σ of the least bottom-layer departure \
             |1 − u_b/u_plain| ({:.2}); of those {} within 2σ (or one cell) of the least \
             stagnant area ({:.0} d²); {}: departure {:.2} ± {:.2}, stagnant {:.0} d²",
            pool.len(),
            configs.len(),
            if all_steady {
                "steady in every seed"
            } else {
                "measured (none steady in every seed)"
            },
            near.len(),
            best.mean,
            tied.len(),
            fewest.mean,
            if chosen.is_default && tied.len() > 1 {
                "today's default among them"
            } else if tied.len() > 1 {
                "the first of them in the scan's order"
            } else {
                "that one"
            },
            d.mean,
            d.error,
            chosen.stagnant_area().mean,
        ),
    }
}

/// One configuration of a scan as `grains study intruder-config` writes it
/// (docs/intruder-placement/configurations.json): its scene settings over the default, whether
/// the rule reads it (the design's angle, period and μ_w) and whether it was the default when
/// the scan ran, the plain layer's bottom speed at its angle, and its seeds' runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeasuredConfig {
    pub name: String,
    pub settings: String,
    pub in_design: bool,
    pub is_default: bool,
    pub plain_bottom: f64,
    pub runs: Vec<ConfigRun>,
}

impl MeasuredConfig {
    /// The seeds' rule inputs, as the rule reads them.
    pub fn configuration(&self) -> Configuration {
        Configuration {
            name: self.name.clone(),
            is_default: self.is_default,
            seeds: self.runs.iter().map(|r| r.run.clone()).collect(),
        }
    }

    /// The settings as (key, value) pairs ("base_jitter=0 intruder_surface=ring").
    pub fn setting_pairs(&self) -> Vec<(&str, &str)> {
        self.settings
            .split_whitespace()
            .filter_map(|kv| kv.split_once('='))
            .collect()
    }
}

/// The configuration scan as shipped in docs/intruder-placement/configurations.json.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfigScan {
    pub bottom_layer: String,
    pub stagnant: String,
    pub seeds: String,
    pub configurations: Vec<MeasuredConfig>,
    pub choice: ConfigChoice,
}

/// The columns of `configuration_rows`.
pub const CONFIGURATION_COLUMNS: [&str; 13] = [
    "configuration",
    "settings",
    "θ",
    "seeds (steady)",
    "u_b (√(g d))",
    "u_b / u_plain",
    "stagnant (d²)",
    "ψ top",
    "ψ upstream",
    "ψ downstream",
    "kept cells",
    "I span",
    "rule",
];

fn pm(v: OverSeeds, digits: usize) -> String {
    if v.error.is_finite() {
        format!("{:.digits$} ± {:.digits$}", v.mean, v.error)
    } else {
        format!("{:.digits$}", v.mean)
    }
}

/// ψ of a sector over the seeds: the mean of the seeds' means with the seeds' error, or with
/// the cells' mean error for one seed.
fn sector_over_seeds(runs: &[ConfigRun], name: &str) -> Option<OverSeeds> {
    let seeds: Vec<_> = runs
        .iter()
        .filter_map(|r| r.sectors.iter().find(|s| s.name == name))
        .collect();
    if seeds.is_empty() {
        return None;
    }
    let v = over_seeds(&seeds.iter().map(|s| s.mean).collect::<Vec<_>>());
    Some(if seeds.len() == 1 {
        OverSeeds {
            error: seeds[0].error,
            ..v
        }
    } else {
        v
    })
}

/// One row per configuration (`CONFIGURATION_COLUMNS`): the rule's inputs over the seeds
/// beside what it does not read; "(default)" marks the configuration that was the default
/// when the scan ran; the last column says whether the rule read it and which it chose.
pub fn configuration_rows(scan: &ConfigScan) -> Vec<Vec<String>> {
    scan.configurations
        .iter()
        .map(|m| {
            let c = m.configuration();
            let u = c.bottom_speed();
            let rel = OverSeeds {
                mean: u.mean / m.plain_bottom,
                error: u.error / m.plain_bottom,
            };
            let sector =
                |name: &str| sector_over_seeds(&m.runs, name).map_or("—".into(), |v| pm(v, 2));
            let kept = over_seeds(&m.runs.iter().map(|r| r.kept as f64).collect::<Vec<_>>());
            let (lo, hi) = m
                .runs
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| {
                    (l.min(r.inertial_min), h.max(r.inertial_max))
                });
            let steady = m.runs.iter().filter(|r| r.run.steady).count();
            vec![
                format!("{}{}", m.name, if m.is_default { " (default)" } else { "" }),
                if m.settings.is_empty() {
                    "—".into()
                } else {
                    m.settings.clone()
                },
                m.runs.first().map_or("—".into(), |r| r.theta.to_string()),
                format!("{} ({steady})", m.runs.len()),
                pm(u, 2),
                pm(rel, 2),
                pm(c.stagnant_area(), 0),
                sector("top"),
                sector("upstream"),
                sector("downstream"),
                format!("{:.0}", kept.mean),
                if lo.is_finite() {
                    format!("{lo:.3}–{hi:.3}")
                } else {
                    "—".into()
                },
                if !m.in_design {
                    "check".into()
                } else if scan.choice.name.as_deref() == Some(m.name.as_str()) {
                    "chosen".into()
                } else {
                    "design".into()
                },
            ]
        })
        .collect()
}

/// ψ of one sector of the band above the intruder (`claims_flow::SECTORS`) in one run: mean,
/// mean cell error, cells.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SectorPsi {
    pub name: String,
    pub mean: f64,
    pub error: f64,
    pub cells: usize,
}

/// What one seed's run of a configuration shows: the rule's inputs (`run`) and, beside them,
/// what the rule does not read: ψ per sector above the intruder, kept cells, the span of I.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfigRun {
    pub run: SeedRun,
    pub theta: f64,
    pub surface_speed: f64,
    pub sectors: Vec<SectorPsi>,
    pub kept: usize,
    pub inertial_min: f64,
    pub inertial_max: f64,
    /// Why the run keeps no cell, if it does not.
    pub exclusion: Option<String>,
}

/// Measures one seed's averaged run of a configuration.
pub fn measure_config_run(
    case: &Case,
    acc: &Accumulator,
    filters: &FilterOptions,
    seed: u64,
    steady: bool,
) -> Result<ConfigRun, EngineError> {
    let r = analyse_case(case, acc, filters)?;
    let theta =
        r.spec.geometry.incline().map(|g| g.theta).ok_or_else(|| {
            EngineError::Scene("the configuration scan needs intruder runs".into())
        })?;
    let inertial = r.points.iter().map(|p| p.inertial.value);
    Ok(ConfigRun {
        run: SeedRun {
            seed,
            steady,
            bottom_speed: bottom_layer_speed(&r),
            stagnant_area: stagnant_area(&r),
        },
        theta,
        surface_speed: surface_speed(&r),
        sectors: crate::reproduce::claims_flow::intruder_sectors(&r)
            .into_iter()
            .map(|s| SectorPsi {
                name: s.name.into(),
                mean: s.mean,
                error: s.error,
                cells: s.cells,
            })
            .collect(),
        kept: r.points.len(),
        inertial_min: inertial.clone().fold(f64::INFINITY, f64::min),
        inertial_max: inertial.fold(f64::NEG_INFINITY, f64::max),
        exclusion: r.exclusion,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(height: f64, psi: f64, stagnant: f64, shear: f64) -> Placement {
        Placement {
            height,
            base_top: BASE_TOP,
            steady: true,
            psi_above: Some((psi, 0.05, 20)),
            psi_median_kept: 0.0,
            shear_fraction: shear,
            stagnant_area: stagnant,
            kept: 100,
            inertial_min: 0.05,
            inertial_max: 0.2,
            i0: None,
            fit_note: None,
            exclusion: None,
        }
    }

    #[test]
    fn the_choice_is_the_least_stagnant_of_the_extensional_heights() {
        let scan = [
            at(5.8, 0.8, 40.0, 0.6),
            at(7.0, 0.7, 3.0, 0.5),
            at(8.0, -0.2, 0.0, 0.9),
            at(10.0, 0.9, 3.5, 0.7),
        ];
        // 8 d has no stagnant cell but is not extensional; 7 and 10 are within one cell
        // (1 d²) of each other: 10 has more shear-like kept cells.
        assert_eq!(choose(&scan, 1.0).height, Some(10.0));
        assert_eq!(choose(&scan, 0.25).height, Some(7.0));
    }

    #[test]
    fn without_an_extensional_height_the_choice_says_so() {
        let scan = [at(7.0, 0.3, 5.0, 0.9), at(8.0, -0.2, 0.0, 0.8)];
        let c = choose(&scan, 1.0);
        assert_eq!(c.height, Some(8.0), "the least stagnant");
        assert!(c.reason.starts_with("none of the"), "{}", c.reason);
        let mut unsteady = at(7.0, 0.9, 0.0, 0.9);
        unsteady.exclusion = Some("not steady".into());
        assert_eq!(choose(&[unsteady], 1.0).height, None);
    }

    #[test]
    fn extensional_needs_two_sigma_above_one_half() {
        assert!(at(7.0, 0.65, 0.0, 0.0).extensional_above());
        assert!(!at(7.0, 0.55, 0.0, 0.0).extensional_above());
    }

    fn config(name: &str, default: bool, runs: &[(f64, f64)]) -> Configuration {
        Configuration {
            name: name.into(),
            is_default: default,
            seeds: runs
                .iter()
                .enumerate()
                .map(|(k, &(u, a))| SeedRun {
                    seed: k as u64 + 1,
                    steady: true,
                    bottom_speed: u,
                    stagnant_area: a,
                })
                .collect(),
        }
    }

    #[test]
    fn two_seeds_give_their_mean_and_half_their_difference() {
        let two = over_seeds(&[1.0, 2.0]);
        assert_eq!((two.mean, two.error), (1.5, 0.5));
        let one = over_seeds(&[3.0]);
        assert_eq!(one.mean, 3.0);
        assert!(one.error.is_nan());
    }

    #[test]
    fn the_rule_takes_the_bottom_layer_nearest_the_plain_layers_then_the_least_stagnant() {
        let plain = 2.75;
        // The default's bottom is dead; a raised ring slips at 80 % of the plain layer's, a
        // wall on a smoother base at 95 %: the smoother base wins on the departure alone.
        let scan = [
            config("wall 5.8", true, &[(0.01, 110.0), (0.02, 120.0)]),
            config("ring 7.5", false, &[(2.1, 10.0), (2.3, 12.0)]),
            config("wall 7.5 j0.1", false, &[(2.6, 30.0), (2.62, 32.0)]),
        ];
        let c = choose_configuration(&scan, plain, 1.0);
        assert_eq!(c.name.as_deref(), Some("wall 7.5 j0.1"), "{}", c.reason);
        // A bottom faster than the plain layer's departs as much as one as much slower.
        let fast = config("fast", false, &[(3.3, 0.0), (3.3, 0.0)]);
        let slow = config("slow", false, &[(2.2, 0.0), (2.2, 0.0)]);
        assert_eq!(fast.departure(plain).mean, slow.departure(plain).mean);
    }

    #[test]
    fn departures_within_two_sigma_tie_and_the_stagnant_area_then_decides() {
        let plain = 2.0;
        // 0.90 ± 0.10 and 0.80 ± 0.05 (in u_b): departures 0.55 ± 0.05 and 0.60 ± 0.025 tie.
        let scan = [
            config("a", false, &[(0.8, 50.0), (1.0, 50.0)]),
            config("b", false, &[(0.75, 20.0), (0.85, 22.0)]),
            config("c", false, &[(0.1, 0.0), (0.1, 0.0)]),
        ];
        let c = choose_configuration(&scan, plain, 1.0);
        assert_eq!(c.name.as_deref(), Some("b"), "{}", c.reason);
        // With errors too small to tie, the least departure wins whatever its stagnant area.
        let sharp = [
            config("a", false, &[(0.9, 50.0), (0.9, 50.0)]),
            config("b", false, &[(0.8, 20.0), (0.8, 22.0)]),
        ];
        assert_eq!(
            choose_configuration(&sharp, plain, 1.0).name.as_deref(),
            Some("a")
        );
    }

    #[test]
    fn a_full_tie_keeps_todays_default_else_the_first_declared() {
        let scan = [
            config("first", false, &[(1.0, 10.0), (1.2, 10.5)]),
            config("default", true, &[(1.1, 10.2), (1.1, 10.4)]),
        ];
        let c = choose_configuration(&scan, 2.0, 1.0);
        assert_eq!(c.name.as_deref(), Some("default"), "{}", c.reason);
        assert!(c.reason.contains("today's default"), "{}", c.reason);
        let no_default = [
            config("first", false, &[(1.0, 10.0), (1.2, 10.5)]),
            config("second", false, &[(1.1, 10.2), (1.1, 10.4)]),
        ];
        assert_eq!(
            choose_configuration(&no_default, 2.0, 1.0).name.as_deref(),
            Some("first")
        );
    }

    #[test]
    fn an_unsteady_seed_leaves_the_pool_unless_no_configuration_is_steady() {
        let mut near = config("near", false, &[(1.95, 0.0), (1.95, 0.0)]);
        near.seeds[1].steady = false;
        let far = config("far", false, &[(1.0, 0.0), (1.0, 0.0)]);
        let c = choose_configuration(&[near.clone(), far], 2.0, 1.0);
        assert_eq!(c.name.as_deref(), Some("far"), "{}", c.reason);
        let alone = choose_configuration(&[near], 2.0, 1.0);
        assert_eq!(alone.name.as_deref(), Some("near"));
        assert!(alone.reason.contains("none steady"), "{}", alone.reason);
        assert_eq!(choose_configuration(&[], 2.0, 1.0).name, None);
        assert_eq!(
            choose_configuration(&[config("x", true, &[(1.0, 0.0)])], f64::NAN, 1.0).name,
            None
        );
    }
}
