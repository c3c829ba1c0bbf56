//! The report's "Model choices the paper leaves open": every setting the paper does not state,
//! the value used, how it was chosen, and how far the headline numbers move across the range
//! scanned (from the shipped calibration study made under the quick profile's own numerics,
//! docs/calibration/fast/calibrate.json: 5 settings × 3 angles, runs up to 2500 time units;
//! the older scans under the soft numerics stay in docs/calibration/ and docs/calibration/full/).

use super::report::Block;
use grains::material::DEFAULT_GAMMA_T;
use grains::SceneKind;
use grains_study::reproduce::analysis::{CaseResult, GeometryFits};
use grains_study::reproduce::calibrate::CalibrationScan;
use grains_study::reproduce::placement::{
    configuration_rows, ConfigScan, PlacementScan, CONFIGURATION_COLUMNS,
};
use grains_study::reproduce::plan::PAPER_BASE_SEED;
use grains_study::reproduce::{Profile, Start};

/// The calibration study behind the default γ_t (`grains study calibrate`, docs/calibration.md).
const SHIPPED_SCAN: &str = include_str!("../../../../docs/calibration/fast/calibrate.json");

pub fn shipped_scan() -> Option<CalibrationScan> {
    serde_json::from_str(SHIPPED_SCAN).ok()
}

/// The full study under the soft numerics (7 angles to 2500 time units, docs/calibration/full/):
/// the only scan with a μ(I) fit at more than one γ_t, so the row shows how far μ_s moves.
const SHIPPED_FULL_SCAN: &str = include_str!("../../../../docs/calibration/full/calibrate.json");

pub fn shipped_full_scan() -> Option<CalibrationScan> {
    serde_json::from_str(SHIPPED_FULL_SCAN).ok()
}

/// μ_s of each scanned γ_t that has an incline fit ("γ_t 100: 0.232 ± 0.004"), and the settings
/// without one: a range over a single fit would read as a measured insensitivity.
fn fitted_mu_s(scan: &CalibrationScan) -> String {
    let mut settings: Vec<_> = scan.settings.iter().collect();
    settings.sort_by(|a, b| a.gamma_t.total_cmp(&b.gamma_t));
    let fitted: Vec<String> = settings
        .iter()
        .filter_map(|x| {
            let f = x.fit.as_ref()?;
            Some(format!(
                "γ_t {}: {:.3} ± {:.3}",
                x.gamma_t, f.values[0], f.errors[0]
            ))
        })
        .collect();
    let unfitted: Vec<String> = settings
        .iter()
        .filter(|x| x.fit.is_none())
        .map(|x| x.gamma_t.to_string())
        .collect();
    let fitted = if fitted.is_empty() {
        "no setting with a fit".to_string()
    } else {
        fitted.join(", ")
    };
    if unfitted.is_empty() {
        fitted
    } else {
        format!(
            "{fitted} (no fit at γ_t {}: not steady at every scanned angle)",
            unfitted.join(", ")
        )
    }
}

/// The intruder height scan behind the default placement (`grains study intruder-placement`,
/// docs/intruder-placement.md).
const SHIPPED_PLACEMENT: &str = include_str!("../../../../docs/intruder-placement/placement.json");

pub fn shipped_placement() -> Option<PlacementScan> {
    serde_json::from_str(SHIPPED_PLACEMENT).ok()
}

fn placement_row(height: f64, x: f64, scan: Option<&PlacementScan>) -> Vec<String> {
    let (how, effect) = match scan {
        Some(s) => {
            let heights: Vec<String> = s.heights.iter().map(|p| p.height.to_string()).collect();
            let psi = range(s.heights.iter().filter_map(|p| p.psi_above.map(|x| x.0)), 2);
            let stagnant = range(s.heights.iter().map(|p| p.stagnant_area), 0);
            (
                format!(
                    "`grains study intruder-placement` at θ = {}°: centre heights {} d; chosen: {}",
                    s.theta,
                    heights.join(", "),
                    s.choice.reason
                ),
                format!(
                    "mean ψ in the band above it {psi} at every height (the paper: ψ ≈ 1); \
                     stagnant area {stagnant} d² (|V| below 1 %), growing with height (the gap \
                     below fills with stagnant grains). The scan ran on the 0.3 d base (resting: \
                     5.8 d); on the flat base the configuration scan chose, resting is 5.5 d"
                ),
            )
        }
        None => ("placement scan missing from this build".into(), "—".into()),
    };
    vec![
        "intruder placement".into(),
        "radius 5 d (height not stated)".into(),
        format!("centre {height} d above y = 0 (resting on the flat base), x = {x} d"),
        how,
        effect,
    ]
}

/// The intruder configuration scan behind the intruder's surface, gap and base (`grains study
/// intruder-config`, docs/intruder-placement.md, "The configuration scan").
const SHIPPED_CONFIGURATIONS: &str =
    include_str!("../../../../docs/intruder-placement/configurations.json");

pub fn shipped_configurations() -> Option<ConfigScan> {
    serde_json::from_str(SHIPPED_CONFIGURATIONS).ok()
}

/// The settings that make this build's built-in intruder the default the scan ran with
/// (scene format 3's: the 0.3 base, the intruder resting on it); a configuration's settings
/// are over that default.
const SCAN_DEFAULT: [(&str, &str); 1] = [("base_jitter", "0.3")];

/// Whether this build's built-in intruder is the configuration `name` of the scan: the scan's
/// default (`SCAN_DEFAULT`) with the configuration's settings applied has the built-in's
/// identity.
fn default_carries(scan: &ConfigScan, name: &str) -> Option<bool> {
    let chosen = scan.configurations.iter().find(|c| c.name == name)?;
    let builtin = grains::SceneSpec::builtin("intruder").ok()?;
    let mut spec = builtin.clone();
    for (key, value) in SCAN_DEFAULT.into_iter().chain(chosen.setting_pairs()) {
        spec.set(key, value).ok()?;
    }
    Some(spec.same_identity(&builtin))
}

/// The configuration scan: the rule fixed before it, its table, the choice and whether this
/// build's default intruder carries it.
fn configuration_blocks(scan: Option<&ConfigScan>) -> Vec<Block> {
    let Some(scan) = scan else {
        return vec![Block::Para(
            "Intruder configuration scan: missing from this build.".into(),
        )];
    };
    let chosen = scan.choice.name.as_deref();
    let carried = match chosen.and_then(|n| default_carries(scan, n)) {
        Some(true) => "this build's default intruder is that configuration".to_string(),
        Some(false) => "this build's default intruder is NOT that configuration (the scene \
                        default changes in a scene-format step)"
            .to_string(),
        None => "whether the default carries it cannot be told (no chosen configuration, or \
                 its settings are not scene keys)"
            .to_string(),
    };
    vec![
        Block::Para(
            "The intruder's configuration (its surface, the gap under it, the base's \
             roughness), chosen by a rule fixed before the scan (`grains study \
             intruder-config`, 19.5°, 2 seeds per configuration of the design where time \
             allowed, else 1: the seeds column): among the \
             configurations steady in every seed, the bottom layer's speed nearest the plain \
             layer's at the same angle (|1 − u_b/u_plain|, ties within 2σ), then the least \
             stagnant area (ties within 2σ or one cell), then today's default; ψ above the \
             intruder is the claim under test and does not choose. 'check' rows (18°, μ_w = 0, a 50 d period) \
             are sensitivity checks the rule does not read."
                .into(),
        ),
        Block::Table {
            head: CONFIGURATION_COLUMNS.map(String::from).to_vec(),
            rows: configuration_rows(scan),
        },
        Block::Para(format!(
            "Chosen: {} ({}); {carried}. Bottom layer: {}; stagnant: {}.",
            chosen.unwrap_or("none"),
            scan.choice.reason,
            scan.bottom_layer,
            scan.stagnant
        )),
    ]
}

/// Range "a – b" of the finite values, or "—".
fn range(values: impl Iterator<Item = f64>, digits: usize) -> String {
    let v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return "—".into();
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!("{lo:.digits$} – {hi:.digits$}")
}

fn friction_row(scan: Option<&CalibrationScan>, full: Option<&CalibrationScan>) -> Vec<String> {
    let (how, effect) = match scan {
        Some(s) => {
            let steady: Vec<String> = s
                .settings
                .iter()
                .map(|x| {
                    let n = x.angles.iter().filter(|a| a.1).count();
                    format!("{}: {n}/{} steady", x.gamma_t, x.angles.len())
                })
                .collect();
            let phi = range(s.settings.iter().filter_map(|x| x.phi), 3);
            let soft = full.map_or(String::new(), |f| {
                format!(
                    "; under the {} numerics (docs/calibration/full, {} angles to {} t) incline \
                     μ_s per γ_t: {}",
                    f.numerics,
                    f.settings.first().map_or(0, |x| x.angles.len()),
                    f.plan.max_time,
                    fitted_mu_s(f)
                )
            });
            (
                format!(
                    "`grains study calibrate` ({} numerics, runs up to {} t): scanned γ_t = {} \
                     ({}); chosen: {}",
                    s.numerics,
                    s.plan.max_time,
                    s.settings
                        .iter()
                        .map(|x| x.gamma_t.to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    steady.join("; "),
                    s.chosen_reason.clone().unwrap_or_default()
                ),
                format!(
                    "incline μ_s per γ_t under these numerics: {}; bulk φ {phi} over the scanned \
                     settings{soft}",
                    fitted_mu_s(s)
                ),
            )
        }
        None => (
            "calibration scan missing from this build".into(),
            "—".into(),
        ),
    };
    vec![
        "tangential (friction) law".into(),
        "\"Coulomb friction\", k_t = 0".into(),
        format!(
            "dashpot c_t = γ_t m_eff capped by μ_p |F_n|, γ_t = {DEFAULT_GAMMA_T} √(g/d), the same \
             for every k_n and dt"
        ),
        how,
        effect,
    ]
}

/// The incline fit against what a friction law that lets 13.5–19.5° flow steadily must give
/// (`grains_study::reproduce::calibrate::steady_window`).
fn window_check(fits: &[GeometryFits]) -> String {
    use grains_study::reproduce::calibrate::steady_window;
    let bound_m = steady_window::mu_m_min();
    match fits.iter().find(|f| f.name == "incline").map(|f| &f.mu) {
        Some(Ok(r)) => {
            let (ms, mm) = (r.values[0], r.values[1]);
            let (s_ok, m_ok) = steady_window::holds(r);
            format!(
                "Incline fit against the window: μ_s = {ms:.4} ± {:.4} ({} the 0.250 a layer \
                 flowing at 13.5° needs) and μ_m = {mm:.4} ± {:.4} ({} tan 19.5° − 0.02 = \
                 {bound_m:.4}).",
                r.errors[0],
                if s_ok { "at or below" } else { "ABOVE" },
                r.errors[1],
                if m_ok { "at or above" } else { "BELOW" },
            )
        }
        Some(Err(e)) => format!("Incline fit against the window: no fit ({e})."),
        None => "Incline fit against the window: no incline data.".into(),
    }
}

pub fn blocks(profile: Profile, fits: &[GeometryFits]) -> Vec<Block> {
    let (scan, full) = (shipped_scan(), shipped_full_scan());
    let i = &grains::scene::IntruderGeometry::default();
    let silo_width = if profile == Profile::Quick { 2 } else { 1 };
    let rows = vec![
        friction_row(scan.as_ref(), full.as_ref()),
        vec![
            "bumpy base".into(),
            "randomly placed immovable particles of size d".into(),
            "round(L/1.25) fixed disks of d, spacings U[1.05, 1.45] d rescaled to the period \
             (each within [1.0, 1.5] d), heights U[0, 0.3] d (the incline); the intruder \
             scene's base is flat (heights 0)"
                .into(),
            "by hand: no gap a grain fits through, no regular pockets; the intruder's by the \
             configuration scan below (base_jitter 0 against 0.3)"
                .into(),
            "the incline's not scanned; the intruder's: the least stagnant area of the \
             configuration scan (below)"
                .into(),
        ],
        placement_row(i.height, i.x, shipped_placement().as_ref()),
        vec![
            "layer height".into(),
            "56 d, N = 1500, L = 25 d".into(),
            "N = 1500 on L = 25 d (≈ 56–60 d after dilation)".into(),
            "from the paper's N and L".into(),
            "—".into(),
        ],
        vec![
            "preparation".into(),
            "each run from a different initial configuration".into(),
            match profile {
                Profile::Quick => quick_preparation_words(super::steady_set::shipped().ok()),
                _ => preparation_words(profile),
            },
            "by hand".into(),
            "—".into(),
        ],
        vec![
            "kernel width w".into(),
            "w = d; results unchanged for w = 1–5 d".into(),
            format!("incline and intruder 1 d; silo {silo_width} d"),
            "the paper's w; the quick silo 2 d so single runs reach 5 % errors".into(),
            "not scanned here".into(),
        ],
        vec![
            "steady criterion".into(),
            "not stated".into(),
            "kinetic energy per grain and mean speed over 3 windows each within the tolerance \
             and without drift"
                .into(),
            "by hand; the speed test added because energy alone passed a creeping layer".into(),
            "not scanned; alone it cannot see a relaxation slower than its windows (a layer \
             from rest passed it 5–9 % short of its steady speed), so the quick layer states \
             are certified from both sides as well (the preparation row; docs/history.md, \
             \"Certified from both sides\"); under the paper profile the branched layers' \
             mothers are certified against a run from above on their shared base, and its \
             13.5° replicas and the silo's replicas have the window criterion only"
                .into(),
        ],
    ];
    let mut blocks = vec![
        Block::Heading("Model choices the paper leaves open".into()),
        Block::Para(
            "Each setting the paper does not state, the value these runs use, how it was chosen, \
             and how far the headline numbers move across the range scanned. A claim whose \
             quantity chose a setting is marked 'calibrated' in the verdict table."
                .into(),
        ),
        Block::Table {
            head: [
                "choice",
                "paper",
                "used here",
                "how chosen",
                "effect across the scan",
            ]
            .map(String::from)
            .to_vec(),
            rows,
        },
    ];
    blocks.extend(configuration_blocks(shipped_configurations().as_ref()));
    blocks.extend([
        Block::Para(window_check(fits)),
        Block::Para(gamma_t_reading(profile)),
        Block::Table {
            head: [
                "γ_t (√(g/d))",
                "numerics",
                "steady angles",
                "not steady",
                "incline μ_s",
                "μ_m",
                "I₀",
                "steady window (13.5–19.5°)",
                "momentum balance (steady angles)",
                "μ(I) describes the incline",
            ]
            .map(String::from)
            .to_vec(),
            rows: gamma_t_rows(&[
                (scan.as_ref(), SHIPPED_SCAN_RUNS),
                (full.as_ref(), SHIPPED_FULL_SCAN_RUNS),
            ]),
        },
    ]);
    blocks
}

/// ψ around the intruder of the paper's figures (19.5°), the flow the placement row chose for:
/// the sectors of the band above it and the kept cells away from it (the rest of the flow).
pub fn intruder_sector_blocks(results: &[CaseResult]) -> Vec<Block> {
    use grains_study::reproduce::claims_flow::{
        figure_sectors, intruder_kept_psi, sector_of, INTRUDER_BAND, SHEAR_PSI,
    };
    let mut sectors = figure_sectors(results);
    let kept = intruder_kept_psi(results);
    let near_shear = kept
        .iter()
        .filter(|(v, e)| v.is_finite() && e.is_finite() && v.abs() - 2.0 * e <= SHEAR_PSI)
        .count();
    sectors.extend(sector_of("rest", kept));
    if sectors.is_empty() {
        return Vec::new();
    }
    let pm = |(v, e): (f64, f64)| format!("{v:+.3} ± {e:.3}");
    let region = |name: &str| match name {
        "upstream" => {
            format!("upstream: 120–180° about its centre, within {INTRUDER_BAND} d of its surface")
        }
        "top" => format!("top: 60–120°, within {INTRUDER_BAND} d"),
        "downstream" => format!("downstream: 0–60°, within {INTRUDER_BAND} d"),
        _ => "the rest: kept cells (≥ 5 d from the intruder, base and surface)".into(),
    };
    let rows = sectors
        .iter()
        .map(|s| {
            vec![
                region(s.name),
                s.cells.to_string(),
                pm((s.mean, s.error)),
                pm(s.lowest),
                pm(s.highest),
                if s.name == "rest" {
                    format!("{near_shear} of {} within |ψ| ≤ {SHEAR_PSI} + 2σ", s.cells)
                } else {
                    "—".into()
                },
            ]
        })
        .collect();
    vec![
        Block::Para(
            "ψ around the intruder (θ = 19.5°, the paper's Fig. 2b; the ψ map unfiltered in the \
             sectors, the kept cells in the rest; errors: mean cell error for the means, each \
             cell's own for the extremes):"
                .into(),
        ),
        Block::Table {
            head: [
                "region",
                "cells",
                "mean ψ",
                "lowest ψ",
                "highest ψ",
                "ψ ≈ 0",
            ]
            .map(String::from)
            .to_vec(),
            rows,
        },
    ]
}

/// The a-priori reading of γ_t: the normal dashpot's rate γ_n = 2ζ √(k_n/m_eff) of two mean
/// grains (d) at the profile's numerics, beside the default.
fn gamma_t_reading(profile: Profile) -> String {
    let spec = grains_study::reproduce::cases(profile)
        .into_iter()
        .find(|c| c.geometry == SceneKind::Incline)
        .and_then(|c| c.spec(profile).ok());
    let Some(spec) = spec else {
        return "γ_t: no incline case in this profile.".into();
    };
    let m = &spec.material;
    let mean_mass = m.density * std::f64::consts::PI * 0.25;
    let m_eff = 0.5 * mean_mass;
    let gamma_n = m.normal_damping(m_eff) / m_eff;
    format!(
        "γ_t reads a priori as the normal dashpot's rate: γ_n = 2ζ√(k_n/m_eff) = {gamma_n:.1} √(g/d) \
         for two grains of the mean size d at e = {} and k_n = {:.0e} (this profile's numerics), \
         so γ_t = {DEFAULT_GAMMA_T} is within {:.0} % of γ_n. The table gives the shipped \
         calibration scans at the other γ_t (the default unchanged): which angles are steady, \
         the incline μ(I) fit where two or more are (the scans fit only where every angle is, \
         and the soft scan's 300 over 14.5–19.5°), and the incline-only claims decided at each \
         γ_t by the report's own criteria from the scans' per-angle bulk values: the steady \
         window ('calibrated': it holds, as at the γ_t it chose), the momentum balance over \
         the angles that are steady (every one within 3 % + 2σ of tan θ, but the scans' short \
         averages, 3–6 windows of 50 t, leave 2σ above the criterion's 5 % of tan θ at some \
         angle of every γ_t, so it cannot decide), and μ(I) describing the incline (the \
         fit-quality rule on the scan's fit, formal errors).",
        m.restitution,
        m.kn,
        100.0 * (DEFAULT_GAMMA_T - gamma_n).abs() / gamma_n
    )
}

/// One row per scanned γ_t of each shipped calibration scan.
/// The runs of the two shipped scans (per angle: steadiness, kept bands, μ, −σxy/σyy), for
/// the incline-only verdicts at each γ_t.
const SHIPPED_SCAN_RUNS: &str =
    include_str!("../../../../docs/calibration/fast/calibrate-runs.csv");
const SHIPPED_FULL_SCAN_RUNS: &str =
    include_str!("../../../../docs/calibration/full/calibrate-runs.csv");

fn gamma_t_rows(scans: &[(Option<&CalibrationScan>, &str)]) -> Vec<Vec<String>> {
    use grains_study::reproduce::gamma_t::{parse_runs, verdicts_at};
    let mut rows = Vec::new();
    for (scan, runs) in scans.iter().filter_map(|(s, r)| s.map(|s| (s, r))) {
        let runs = parse_runs(runs).unwrap_or_default();
        let mut settings: Vec<_> = scan.settings.iter().collect();
        settings.sort_by(|a, b| a.gamma_t.total_cmp(&b.gamma_t));
        for x in settings {
            let list = |steady: bool| -> String {
                let a: Vec<String> = x
                    .angles
                    .iter()
                    .filter(|a| a.1 == steady)
                    .map(|a| format!("{}°", a.0))
                    .collect();
                if a.is_empty() {
                    "—".into()
                } else {
                    a.join(", ")
                }
            };
            let value = |k: usize| {
                x.fit.as_ref().map_or("no fit".to_string(), |f| {
                    format!("{:.3} ± {:.3}", f.values[k], f.errors[k])
                })
            };
            rows.push(vec![
                x.gamma_t.to_string(),
                format!("{} (to {} t)", scan.numerics, scan.plan.max_time),
                list(true),
                list(false),
                value(0),
                value(1),
                value(2),
            ]);
            let v = verdicts_at(x.gamma_t, &runs, x.fit.as_ref());
            let row = rows.last_mut().expect("pushed above");
            row.push(v.steady_window.verdict.word().into());
            row.push(
                v.bulk_incline
                    .map_or("no steady angle".into(), |c| c.verdict.word().to_string()),
            );
            row.push(v.mu_of_i.map_or("no fit".into(), |m| m.word().to_string()));
        }
    }
    rows
}

/// How the quick profile's shipped states were made, with each layer's certification from
/// both sides as the compiled-in manifest records it.
fn quick_preparation_words(manifest: Option<super::steady_set::Manifest>) -> String {
    let Some(m) = manifest else {
        return "one run per case from a steady state shipped in golden/steady/quick (its \
                manifest is missing from this build)"
            .into();
    };
    let gaps: Vec<String> = m
        .checkpoint
        .iter()
        .filter_map(|e| {
            let b = e.bracket.as_ref()?;
            let side = b
                .not_bracketed()
                .map_or(String::new(), |why| format!("; NOT bracketed: {why}"));
            Some(match (b.gap, b.allowance) {
                (Some(g), Some(a)) => format!(
                    "{} {:+.1} % (allowed {:.1} %{side})",
                    e.case,
                    100.0 * g,
                    100.0 * a
                ),
                _ => format!("{} not compared", e.case),
            })
        })
        .collect();
    if gaps.is_empty() {
        return "one run per case from a steady state shipped in golden/steady/quick, made from \
                a loose lattice released at rest and run until the steady criterion alone \
                holds (not certified from both sides)"
            .into();
    }
    let uncertified: Vec<&str> = m
        .checkpoint
        .iter()
        .filter(|e| e.steady_at.is_none())
        .map(|e| e.case.as_str())
        .collect();
    let mut words = "one run per case from a steady state shipped in golden/steady/quick, made \
                     from a loose lattice released at rest and run until the steady criterion \
                     holds and, for the layers, its mean speed agrees within max(3 %, 2σ) with \
                     a run of the same case started faster than steady (its gap to that run"
        .to_string();
    words += &format!(": {})", gaps.join(", "));
    if !uncertified.is_empty() {
        words += &format!(
            "; NOT steady by the longest run: {}",
            uncertified.join(", ")
        );
    }
    words
}

/// How the ensembles' replicas begin, per scene, or per case where a scene's cases differ
/// (`reproduce::plan::branch_time`).
fn preparation_words(profile: Profile) -> String {
    let cases = grains_study::reproduce::plan::cases(profile);
    let kinds = [SceneKind::Incline, SceneKind::Intruder, SceneKind::Silo];
    // The scene's name if all its cases start so, else the names of those that do.
    let named = |kind: SceneKind, branched: bool| -> Option<String> {
        let of_kind: Vec<&grains_study::reproduce::Case> =
            cases.iter().filter(|c| c.geometry == kind).collect();
        let these: Vec<&str> = of_kind
            .iter()
            .filter(|c| (c.start == Start::Branched) == branched)
            .map(|c| c.name.as_str())
            .collect();
        match these.len() {
            0 => None,
            n if n == of_kind.len() => Some(kind.name().to_string()),
            _ => Some(these.join(", ")),
        }
    };
    let mut words = Vec::new();
    if profile.paper_protocol() {
        words.push(format!(
            "every run of a layer case on one bumpy base (base_seed = {PAPER_BASE_SEED}), \
             varying only its grains"
        ));
    }
    let prepared: Vec<String> = kinds.iter().filter_map(|&k| named(k, false)).collect();
    if !prepared.is_empty() {
        words.push(format!(
            "{}: every replica from its own loose lattice released under gravity",
            prepared.join(", ")
        ));
    }
    for kind in kinds {
        let (Some(names), Some(first)) = (
            named(kind, true),
            cases
                .iter()
                .find(|c| c.geometry == kind && c.start == Start::Branched),
        ) else {
            continue;
        };
        let t = first.averaging.settle_time;
        let above = if first.mother_reference_plan(profile).is_some() {
            " and in agreement with a run from above on its base"
        } else {
            ""
        };
        words.push(format!(
            "{names}: one mother run per case from a loose lattice until steady{above}, every \
             replica branched from it (velocities kicked from the replica's seed) and run {t} \
             time units before averaging (unless --from-rest)"
        ));
    }
    words.join("; ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The studies compiled into the report parse: a file the report cannot read would turn
    /// its rows into "missing from this build".
    #[test]
    fn the_shipped_scans_parse() {
        assert!(
            shipped_scan().is_some(),
            "docs/calibration/fast/calibrate.json"
        );
        assert_eq!(
            shipped_scan().unwrap().chosen_gamma_t,
            Some(DEFAULT_GAMMA_T)
        );
        assert!(
            shipped_full_scan().is_some(),
            "docs/calibration/full/calibrate.json"
        );
        let p = shipped_placement().expect("docs/intruder-placement/placement.json");
        assert_eq!(p.choice.height, Some(5.8));
        assert_eq!(p.heights.len(), 7);
    }

    /// The configuration scan's section names the rule's choice, has a row per configuration
    /// with its bottom-layer speed, and says whether this build's default carries the choice.
    #[test]
    fn the_configuration_section_names_the_chosen_configuration() {
        let scan = shipped_configurations().expect("docs/intruder-placement/configurations.json");
        assert_eq!(scan.choice.name.as_deref(), Some("wall-5.8-j0"));
        let blocks = configuration_blocks(Some(&scan));
        let Block::Table { head, rows } = &blocks[1] else {
            panic!("the second block is the table")
        };
        assert_eq!(head.len(), CONFIGURATION_COLUMNS.len());
        assert_eq!(rows.len(), scan.configurations.len());
        // The scan was made again with this build: its default is the chosen configuration.
        let chosen = rows
            .iter()
            .find(|r| r[0] == "wall-5.8-j0 (default)")
            .unwrap();
        assert_eq!(chosen[12], "chosen");
        assert_eq!(chosen[6], "104 ± 0", "{chosen:?}");
        let Block::Para(words) = &blocks[2] else {
            panic!("the third block says the choice")
        };
        assert!(words.starts_with("Chosen: wall-5.8-j0 ("), "{words}");
        assert!(
            words.contains("this build's default intruder is that configuration"),
            "{words}"
        );
        assert_eq!(default_carries(&scan, "wall-5.8-j0"), Some(true));
        assert_eq!(default_carries(&scan, "wall-5.8"), Some(false));
        assert_eq!(default_carries(&scan, "ring-5.8"), Some(false));
        assert!(matches!(
            &configuration_blocks(None)[0],
            Block::Para(p) if p.contains("missing")
        ));
    }

    /// The friction row gives μ_s per fitted γ_t and names the settings without a fit: the fast
    /// scan has one fit (a "0.232–0.232" range would read as no sensitivity), the soft scan
    /// three (0.202, 0.234, 0.258 at γ_t = 30, 100, 300).
    #[test]
    fn the_friction_row_gives_mu_s_per_fitted_gamma_t() {
        let row = friction_row(shipped_scan().as_ref(), shipped_full_scan().as_ref());
        let effect = &row[4];
        assert!(effect.contains("γ_t 100: 0.232 ± 0.002"), "{effect}");
        assert!(
            effect.contains("no fit at γ_t 3, 30, 300, 1000"),
            "{effect}"
        );
        for soft in ["γ_t 30: 0.202", "γ_t 100: 0.234", "γ_t 300: 0.258"] {
            assert!(effect.contains(soft), "{soft} in {effect}");
        }
        assert!(!effect.contains("0.232 – 0.232"), "{effect}");
    }

    /// The γ_t table has a row per setting of both shipped scans, with its steady angles, and
    /// the a-priori reading names γ_n.
    #[test]
    fn the_gamma_t_table_covers_both_scans() {
        let rows = gamma_t_rows(&[
            (shipped_scan().as_ref(), SHIPPED_SCAN_RUNS),
            (shipped_full_scan().as_ref(), SHIPPED_FULL_SCAN_RUNS),
        ]);
        assert_eq!(rows.len(), 5 + 3);
        let row = |g: &str, numerics: &str| {
            rows.iter()
                .find(|r| r[0] == g && r[1].starts_with(numerics))
                .unwrap()
        };
        let soft_300 = row("300", "soft");
        assert_eq!(soft_300[3], "13.5°");
        assert!(soft_300[4].starts_with("0.258"), "{soft_300:?}");
        // The incline-only verdicts: the window fails at 300 and is the calibration at 100.
        assert_eq!(soft_300[7], "disagrees");
        assert_eq!(row("100", "soft")[7], "calibrated");
        assert_eq!(row("100", "fast")[7], "calibrated");
        assert_eq!(row("300", "fast")[9], "no fit");
        assert!(rows.iter().all(|r| r.len() == 10), "{rows:?}");
        let words = gamma_t_reading(Profile::Quick);
        assert!(words.contains("γ_n = 2ζ√(k_n/m_eff) = "), "{words}");
    }

    /// The preparation row states each layer's gap to its run from above, and names a case
    /// the longest run left unsteady.
    #[test]
    fn the_quick_preparation_row_gives_each_gap_and_names_an_unsteady_case() {
        use super::super::steady_set::{Bracket, Entry, Manifest};
        let entry = |case: &str, steady: bool, gap: Option<f64>| Entry {
            case: case.into(),
            file: format!("{case}.ckpt"),
            digest: String::new(),
            time: 1.0,
            steady_at: steady.then_some(1.0),
            command: String::new(),
            bracket: gap.map(|g| Bracket {
                command: String::new(),
                speed: 1.0,
                error: 0.0,
                drift: -0.01,
                gap: Some(g),
                allowance: Some(0.03),
            }),
        };
        let words = quick_preparation_words(Some(Manifest {
            checkpoint: vec![
                entry("incline-19.5", true, Some(-0.029)),
                entry("incline-13.5", false, Some(0.2)),
                entry("silo-20", true, None),
            ],
        }));
        assert!(
            words.contains("incline-19.5 -2.9 % (allowed 3.0 %)"),
            "{words}"
        );
        assert!(
            words.contains("NOT steady by the longest run: incline-13.5"),
            "{words}"
        );
        assert!(!words.contains("silo-20"), "{words}");
        assert!(quick_preparation_words(None).contains("missing"));
        let plain = quick_preparation_words(Some(Manifest {
            checkpoint: vec![entry("incline-19.5", true, None)],
        }));
        assert!(plain.contains("not certified from both sides"), "{plain}");
    }
}
