//! The paper's claims, each checked against the data with a stated, numeric criterion. A claim
//! is `Agrees`, `Disagrees`, or `Undecided` (too few points, overlapping errors, a failed fit);
//! the evidence string carries the numbers the verdict rests on.

use super::analysis::{CaseResult, CellPoint, GeometryFits};
use crate::scene::SceneKind;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Agrees,
    Disagrees,
    Undecided,
    /// The claim holds, but a model setting was chosen to make it hold (`grains study
    /// calibrate`): it is not a test of the model.
    Calibrated,
}

impl Verdict {
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Disagrees => "disagrees",
            Verdict::Undecided => "cannot decide",
            Verdict::Calibrated => "calibrated",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Claim {
    pub id: &'static str,
    pub claim: &'static str,
    pub criterion: String,
    pub verdict: Verdict,
    pub evidence: String,
}

/// Shared bins a collapse measure needs before it decides anything.
const MIN_BINS: usize = 3;

pub const GEOMETRIES: [SceneKind; 3] = [SceneKind::Incline, SceneKind::Intruder, SceneKind::Silo];

fn points_of(cases: &[CaseResult], g: SceneKind) -> Vec<&CellPoint> {
    cases
        .iter()
        .filter(|c| c.case.geometry == g && c.steady_blocks > 0)
        .flat_map(|c| c.points.iter())
        .collect()
}

/// Mean and standard error of `y` over points whose I lies within a factor 1.25 of `i`.
fn local_mean(
    points: &[&CellPoint],
    i: f64,
    y: impl Fn(&CellPoint) -> f64,
) -> Option<(f64, f64, usize)> {
    let vals: Vec<f64> = points
        .iter()
        .filter(|p| p.inertial.value >= i / 1.25 && p.inertial.value <= i * 1.25)
        .map(|p| y(p))
        .filter(|v| v.is_finite())
        .collect();
    if vals.len() < 3 {
        return None;
    }
    let n = vals.len() as f64;
    let mean = vals.iter().sum::<f64>() / n;
    let var = vals.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    Some((mean, (var / n).sqrt(), vals.len()))
}

/// The geometries' discrepancy in `y(x)`: over log-spaced bins of x shared by at least two
/// geometries (≥ 3 points each), the spread (max − min) of the per-geometry bin means, as a
/// fraction of the range of y over all points; the mean over bins, and the number of bins.
pub fn discrepancy(
    groups: &[Vec<&CellPoint>],
    x: impl Fn(&CellPoint) -> f64,
    y: impl Fn(&CellPoint) -> f64,
    log_x: bool,
) -> Option<(f64, usize)> {
    let all: Vec<(f64, f64)> = groups
        .iter()
        .flat_map(|g| g.iter().map(|p| (x(p), y(p))))
        .filter(|(a, b)| a.is_finite() && b.is_finite() && (!log_x || *a > 0.0))
        .collect();
    if all.is_empty() {
        return None;
    }
    let tx = |v: f64| if log_x { libm::log(v) } else { v };
    let (lo, hi) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(tx(p.0)), b.max(tx(p.0)))
        });
    let (ylo, yhi) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let range = yhi - ylo;
    if !(hi > lo && range > 0.0) {
        return None;
    }
    const BINS: usize = 12;
    let width = (hi - lo) / BINS as f64;
    let mut spreads = Vec::new();
    for b in 0..BINS {
        let (a, z) = (lo + b as f64 * width, lo + (b + 1) as f64 * width);
        let means: Vec<f64> = groups
            .iter()
            .filter_map(|g| {
                let v: Vec<f64> = g
                    .iter()
                    .filter(|p| {
                        let t = tx(x(p));
                        t >= a && (t < z || (b == BINS - 1 && t <= z)) && y(p).is_finite()
                    })
                    .map(|p| y(p))
                    .collect();
                (v.len() >= 3).then(|| v.iter().sum::<f64>() / v.len() as f64)
            })
            .collect();
        if means.len() >= 2 {
            let (mn, mx) = means
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), m| {
                    (a.min(*m), b.max(*m))
                });
            spreads.push((mx - mn) / range);
        }
    }
    (!spreads.is_empty()).then(|| {
        (
            spreads.iter().sum::<f64>() / spreads.len() as f64,
            spreads.len(),
        )
    })
}

fn pearson(xy: &[(f64, f64)]) -> Option<f64> {
    if xy.len() < 5 {
        return None;
    }
    let n = xy.len() as f64;
    let (mx, my) = xy
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (x, y) in xy {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx) * (x - mx);
        syy += (y - my) * (y - my);
    }
    let r = sxy / (sxx * syy).sqrt();
    r.is_finite().then_some(r)
}

/// Every claim, in the report's order.
pub fn check(cases: &[CaseResult], fits: &[GeometryFits]) -> Vec<Claim> {
    let groups: Vec<Vec<&CellPoint>> = GEOMETRIES.iter().map(|g| points_of(cases, *g)).collect();
    let fit_of = |g: SceneKind| fits.iter().find(|f| f.name == g.name());
    vec![
        steady_window(cases),
        mu_of_i_per_geometry(&GEOMETRIES.map(fit_of)),
        curves_differ(&groups),
        mu_not_psi(cases, fits),
        phi_collapses(&groups),
        fluidity_collapses(&groups),
        isochoric_coaxial(cases),
        bulk_incline(cases),
    ]
}

/// Kept cells a steady incline angle needs to count as fully developed here.
pub const MIN_KEPT_CELLS: usize = 10;

/// The paper's θ = 13.5–19.5° window of steady, fully developed incline flow. The friction law's
/// γ_t was chosen to make it hold, so where it holds the verdict is `Calibrated`; where it does
/// not, the calibration failed and the verdict says so.
fn steady_window(cases: &[CaseResult]) -> Claim {
    let inclines: Vec<&CaseResult> = cases
        .iter()
        .filter(|c| c.case.geometry == SceneKind::Incline)
        .collect();
    let holds = |c: &CaseResult| {
        c.blocks > 0 && c.steady_blocks == c.blocks && c.points.len() >= MIN_KEPT_CELLS
    };
    let parts: Vec<String> = inclines
        .iter()
        .map(|c| {
            format!(
                "{}: {}/{} steady blocks, {} kept cells{}",
                c.case.name,
                c.steady_blocks,
                c.blocks,
                c.points.len(),
                if holds(c) { "" } else { " (fails)" }
            )
        })
        .collect();
    Claim {
        id: "steady_window",
        claim: "the incline flows steadily and fully developed for θ = 13.5–19.5°",
        criterion: format!(
            "every incline angle: all blocks steady (kinetic energy and mean speed) and at least \
             {MIN_KEPT_CELLS} cells kept by the paper's filters; gamma_t was chosen for this \
             (grains study calibrate), so a pass is 'calibrated', not a test"
        ),
        verdict: if inclines.is_empty() {
            Verdict::Undecided
        } else if inclines.iter().all(|c| holds(c)) {
            Verdict::Calibrated
        } else {
            Verdict::Disagrees
        },
        evidence: parts.join("; "),
    }
}

fn mu_of_i_per_geometry(fits: &[Option<&GeometryFits>; 3]) -> Claim {
    let mut ok = 0;
    let mut bad = 0;
    let mut parts = Vec::new();
    for (g, f) in GEOMETRIES.iter().zip(fits) {
        match f.map(|f| &f.mu) {
            Some(Ok(r)) => {
                parts.push(format!(
                    "{}: χ²_red = {:.2} over {} cells",
                    g.name(),
                    r.chi2_reduced,
                    r.points
                ));
                if r.chi2_reduced <= 5.0 {
                    ok += 1;
                } else {
                    bad += 1;
                }
            }
            Some(Err(e)) => parts.push(format!("{}: no fit ({e})", g.name())),
            None => parts.push(format!("{}: no data", g.name())),
        }
    }
    Claim {
        id: "mu_of_i",
        claim: "μ(I) (Jop et al.) describes each geometry",
        criterion: "each geometry's weighted fit has χ²_red ≤ 5".into(),
        verdict: if bad > 0 {
            Verdict::Disagrees
        } else if ok == 3 {
            Verdict::Agrees
        } else {
            Verdict::Undecided
        },
        evidence: parts.join("; "),
    }
}

fn curves_differ(groups: &[Vec<&CellPoint>]) -> Claim {
    let criterion =
        "at an I inside every geometry's range, local means of μ ordered silo > intruder > \
                     incline, silo − incline beyond 2σ"
            .to_string();
    let claim = "the three μ(I) curves differ: silo above incline, intruder between";
    // I*: the geometric middle of the overlap of the three I ranges.
    let range = |g: &Vec<&CellPoint>| {
        g.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.inertial.value), b.max(p.inertial.value))
            })
    };
    let (lo, hi) = groups
        .iter()
        .map(range)
        .fold((0.0f64, f64::INFINITY), |(a, b), (l, h)| {
            (a.max(l), b.min(h))
        });
    let undecided = |evidence: String| Claim {
        id: "curves_differ",
        claim,
        criterion: criterion.clone(),
        verdict: Verdict::Undecided,
        evidence,
    };
    if !(lo > 0.0 && hi > lo) {
        return undecided(format!(
            "the geometries' I ranges do not overlap (common range {lo:.4}..{hi:.4})"
        ));
    }
    let i_star = libm::sqrt(lo * hi);
    let m: Vec<Option<(f64, f64, usize)>> = groups
        .iter()
        .map(|g| local_mean(g, i_star, |p| p.mu.value))
        .collect();
    let [Some(inc), Some(intr), Some(silo)] = [m[0], m[1], m[2]] else {
        return undecided(format!(
            "fewer than 3 cells of some geometry near I = {i_star:.4}"
        ));
    };
    let evidence = format!(
        "at I = {i_star:.4}: μ incline {:.4} ± {:.4} ({} cells), intruder {:.4} ± {:.4} ({}), silo {:.4} ± {:.4} ({})",
        inc.0, inc.1, inc.2, intr.0, intr.1, intr.2, silo.0, silo.1, silo.2
    );
    let gap = silo.0 - inc.0;
    let sigma = (silo.1 * silo.1 + inc.1 * inc.1).sqrt();
    let between =
        intr.0 >= inc.0.min(silo.0) - 2.0 * intr.1 && intr.0 <= inc.0.max(silo.0) + 2.0 * intr.1;
    let verdict = if gap > 2.0 * sigma && between {
        Verdict::Agrees
    } else if gap < -2.0 * sigma || (gap.abs() <= 2.0 * sigma && sigma < 0.01) {
        Verdict::Disagrees
    } else {
        Verdict::Undecided
    };
    Claim {
        id: "curves_differ",
        claim,
        criterion,
        verdict,
        evidence,
    }
}

fn mu_not_psi(cases: &[CaseResult], fits: &[GeometryFits]) -> Claim {
    // Residual of μ about its own geometry's μ(I) fit against ψ, silo and intruder cells.
    let mut xy = Vec::new();
    let mut raw = Vec::new();
    for c in cases
        .iter()
        .filter(|c| c.case.geometry != SceneKind::Incline)
    {
        let Some(Ok(fit)) = fits
            .iter()
            .find(|f| f.name == c.case.geometry.name())
            .map(|f| &f.mu)
        else {
            continue;
        };
        for p in &c.points {
            if p.psi.is_finite() {
                xy.push((p.psi, p.mu.value - fit.value_at(p.inertial.value)));
                raw.push((p.psi, p.mu.value));
            }
        }
    }
    let (r, r_raw) = (pearson(&xy), pearson(&raw));
    let evidence = match (r, r_raw) {
        (Some(r), Some(rr)) => format!(
            "Pearson r(ψ, μ − μ_fit(I)) = {r:.3}, r(ψ, μ) = {rr:.3} over {} silo and intruder cells",
            xy.len()
        ),
        _ => format!("only {} silo/intruder cells with a defined ψ and a μ(I) fit", xy.len()),
    };
    Claim {
        id: "mu_not_psi",
        claim: "μ does not correlate with the flow-type parameter ψ",
        criterion: "|Pearson r| of ψ with the μ(I) residual below 0.3".into(),
        verdict: match r {
            Some(r) if r.abs() < 0.3 => Verdict::Agrees,
            Some(_) => Verdict::Disagrees,
            None => Verdict::Undecided,
        },
        evidence,
    }
}

fn phi_collapses(groups: &[Vec<&CellPoint>]) -> Claim {
    let d = discrepancy(groups, |p| p.inertial.value, |p| p.phi.value, true);
    let dmu = discrepancy(groups, |p| p.inertial.value, |p| p.mu.value, true);
    let evidence = match (d, dmu) {
        (Some((d, n)), Some((dm, _))) => format!(
            "between-geometry spread of φ at equal I: {:.1}% of φ's range ({n} shared bins); of μ: {:.1}% of μ's range",
            100.0 * d,
            100.0 * dm
        ),
        _ => "no I bin is shared by two geometries".into(),
    };
    Claim {
        id: "phi_collapses",
        claim: "φ(I) collapses onto one curve for all geometries",
        criterion: "between-geometry spread of φ at equal I ≤ 10% of φ's range".into(),
        verdict: match d {
            Some((d, n)) if n >= MIN_BINS && d <= 0.10 => Verdict::Agrees,
            Some((_, n)) if n >= MIN_BINS => Verdict::Disagrees,
            _ => Verdict::Undecided,
        },
        evidence,
    }
}

fn fluidity_collapses(groups: &[Vec<&CellPoint>]) -> Claim {
    let mu_i = discrepancy(groups, |p| p.inertial.value, |p| p.mu.value, true);
    let f_phi = discrepancy(groups, |p| p.phi.value, |p| p.fluidity.value, false);
    let f_i = discrepancy(groups, |p| p.inertial.value, |p| p.fluidity.value, true);
    let pct = |d: Option<(f64, usize)>| {
        d.map_or("n/a".to_string(), |(v, n)| {
            format!("{:.1}% ({n} bins)", 100.0 * v)
        })
    };
    let evidence = format!(
        "between-geometry spread as a fraction of each quantity's range: μ vs I {}, f vs φ {}, f vs I {}",
        pct(mu_i),
        pct(f_phi),
        pct(f_i)
    );
    // A spread over fewer than 3 shared bins says little: no verdict from it.
    let enough = |d: Option<(f64, usize)>| d.filter(|(_, n)| *n >= MIN_BINS).map(|(v, _)| v);
    let verdict = match (enough(mu_i), enough(f_phi), enough(f_i)) {
        (Some(m), Some(a), Some(b)) if a < m && b < m => Verdict::Agrees,
        (Some(m), Some(a), Some(b)) if a >= m && b >= m => Verdict::Disagrees,
        _ => Verdict::Undecided,
    };
    Claim {
        id: "fluidity_collapses",
        claim: "f = 1/(μT) collapses better than μ(I), both against φ and against I",
        criterion:
            "the spread of f vs φ and of f vs I both below that of μ vs I (same measure, each \
                    over at least 3 shared bins)"
                .into(),
        verdict,
        evidence,
    }
}

fn isochoric_coaxial(cases: &[CaseResult]) -> Claim {
    let mut parts = Vec::new();
    let mut fractions = Vec::new();
    for name in ["silo-20", "intruder-19.5"] {
        let Some(c) = cases.iter().find(|c| c.case.name == name) else {
            continue;
        };
        let finite = |f: fn(&CellPoint) -> f64| -> Vec<f64> {
            c.points.iter().map(f).filter(|v| v.is_finite()).collect()
        };
        let (eps, alpha) = (finite(|p| p.dilation), finite(|p| p.alpha_deg));
        if eps.is_empty() || alpha.is_empty() {
            continue;
        }
        let fe = eps.iter().filter(|e| e.abs() < 0.05).count() as f64 / eps.len() as f64;
        let fa = alpha.iter().filter(|a| **a < 5.0).count() as f64 / alpha.len() as f64;
        parts.push(format!(
            "{name}: |ε| < 5% in {:.0}% of {} kept cells, α < 5° in {:.0}%",
            100.0 * fe,
            eps.len(),
            100.0 * fa
        ));
        fractions.push(fe.min(fa));
    }
    Claim {
        id: "isochoric_coaxial",
        claim: "ε < 5% and α < 5° over most of the domain (silo D_o = 20 d, intruder 19.5°)",
        criterion: "in both cases more than half of the kept cells have |ε| < 0.05 and α < 5°"
            .into(),
        verdict: if fractions.len() < 2 {
            Verdict::Undecided
        } else if fractions.iter().all(|f| *f > 0.5) {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        evidence: if parts.is_empty() {
            "no silo-20 / intruder-19.5 cells".into()
        } else {
            parts.join("; ")
        },
    }
}

fn bulk_incline(cases: &[CaseResult]) -> Claim {
    let mut parts = Vec::new();
    let (mut ok, mut bad, mut vague) = (0, 0, 0);
    for c in cases
        .iter()
        .filter(|c| c.case.geometry == SceneKind::Incline)
    {
        let tan = libm::tan(c.case.parameter.to_radians());
        if !c.stress_ratio.value.is_finite() || c.points.is_empty() {
            parts.push(format!("{}°: no kept cells", c.case.parameter));
            continue;
        }
        let dev = c.stress_ratio.value - tan;
        let tol = 0.03 * tan + 2.0 * c.stress_ratio.error;
        let steady = if c.steady_blocks == c.blocks {
            ""
        } else {
            " (not steady)"
        };
        parts.push(format!(
            "{}°: −σxy/σyy = {:.4} ± {:.4}, μ = {:.4}, tan θ = {:.4}{steady}",
            c.case.parameter, c.stress_ratio.value, c.stress_ratio.error, c.mu.value, tan
        ));
        if 2.0 * c.stress_ratio.error > 0.05 * tan {
            vague += 1;
        } else if dev.abs() <= tol {
            ok += 1;
        } else {
            bad += 1;
        }
    }
    Claim {
        id: "bulk_incline",
        claim: "in the bulk of the incline, μ = tan θ",
        criterion: "bulk −σxy/σyy within 3% + 2σ of tan θ at every angle, each measured to better \
                    than 5% (μ = |τ|/P is listed beside it)"
            .into(),
        verdict: if bad > 0 {
            Verdict::Disagrees
        } else if ok > 0 && vague == 0 {
            Verdict::Agrees
        } else {
            Verdict::Undecided
        },
        evidence: parts.join("; "),
    }
}
