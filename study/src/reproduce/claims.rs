//! The paper's claims, each checked against the data with a stated, numeric criterion that
//! compares a difference with its error. A claim is `Agrees`, `Disagrees`, `Undecided` (too few
//! points, overlapping errors, a failed fit) or `Calibrated` (it holds because a model setting
//! was chosen to make it hold); the evidence string carries the numbers the verdict rests on.
//! Each criterion is a pure function of a few inputs, tested on data built to agree, to
//! disagree and to be undecidable (`tests` below and in `claims_flow`).

use super::analysis::{
    determined, CaseResult, CellPoint, GeometryFits, WidthComparison, UNDETERMINED_RELATIVE_ERROR,
};
use super::claims_collapse::{self as collapses, Collapses};
use super::claims_flow as flow;
use super::claims_streamlines as lines;
use super::collapse::{against, Comparison, MIN_BINS};
pub use super::verdict::{Claim, Verdict};
use grains::scene::SceneKind;
use grains::validation::flow::Estimate;

pub const GEOMETRIES: [SceneKind; 3] = [SceneKind::Incline, SceneKind::Intruder, SceneKind::Silo];

fn points_of(cases: &[CaseResult], g: SceneKind) -> Vec<&CellPoint> {
    cases
        .iter()
        .filter(|c| c.case.geometry == g && c.steady_blocks > 0)
        .flat_map(|c| c.points.iter())
        .collect()
}

fn pearson(xy: &[(f64, f64)]) -> Option<f64> {
    flow::correlation(xy).map(|(r, _)| r)
}

/// Every claim, in the report's order; `held_out[k]` holds every case analysed again without
/// block k (the collapse statistic's jackknife).
pub fn check(
    cases: &[CaseResult],
    held_out: &[Vec<CaseResult>],
    fits: &[GeometryFits],
    widths: &[WidthComparison],
) -> Vec<Claim> {
    let groups: Vec<Vec<&CellPoint>> = GEOMETRIES.iter().map(|g| points_of(cases, *g)).collect();
    let fit_of = |g: SceneKind| fits.iter().find(|f| f.name == g.name());
    let c = Collapses::of(cases, held_out);
    let [incline, intruder, silo] = [0, 1, 2].map(|k| groups[k].as_slice());
    let streamlines = lines::measure(cases, held_out);
    vec![
        steady_window(&incline_cases(cases)),
        mu_of_i_per_geometry(&GEOMETRIES.map(fit_of)),
        phi_of_i_per_geometry(&GEOMETRIES.map(fit_of)),
        curves_differ(incline, silo),
        intruder_between(incline, intruder, silo),
        collapses::silo_collapse(&c),
        mu_not_psi(cases, fits),
        collapses::phi_collapses(&c),
        collapses::f_of_phi_collapses(&c),
        collapses::f_of_phi_shape(&groups.iter().flatten().copied().collect::<Vec<_>>()),
        collapses::small_orifice_departure(&c),
        collapses::f_of_i_better_than_phi(&c),
        collapses::f_better_than_mu(&c),
        flow::extensional_above_intruder(&flow::figure_sectors(cases)),
        flow::shear_elsewhere(&flow::intruder_kept_psi(cases)),
        lines::straight_near_surface(streamlines.as_ref()),
        lines::compressed_above_intruder(streamlines.as_ref()),
        flow::extensional(
            "silo_exit_extensional",
            "the silo flow is extensional (ψ ≈ 1) near the exit along the centreline",
            &format!(
                "the cells of silo D_o = 20 d within {} d of the centreline and {} d above the base",
                flow::EXIT_HALF_WIDTH,
                flow::EXIT_HEIGHT
            ),
            &flow::silo_exit(cases),
        ),
        flow::rotational_regions(&flow::silo_all(cases)),
        flow::psi_falls_from_centreline(&flow::silo_psi_by_offset(cases)),
        flow::psi_spans(&flow::psi_maps(cases)),
        flow::no_stagnant(&flow::silo_speeds(cases)),
        flow::shear_ranges(
            &flow::gamma_dots(cases, SceneKind::Incline),
            &flow::gamma_dots(cases, SceneKind::Silo),
        ),
        flow::symmetric_stress(
            &GEOMETRIES
                .iter()
                .map(|g| (g.name(), flow::asymmetries(cases, *g)))
                .collect::<Vec<_>>(),
        ),
        isochoric_coaxial(cases),
        bulk_incline(&incline_cases(cases)),
        kernel_width(widths, &uncompared(cases, widths)),
    ]
}

/// The paper's statements that get no criterion, each with the reason it cannot be tested
/// honestly here: the paper compares with published data without quoting a number, and a
/// criterion needs the reference values.
pub const UNTESTED: [(&str, &str); 2] = [
    (
        "the range of f in the 2D flows is close to Zhang & Kamrin's for 3D flows (Phys. Rev. \
         Lett. 118, 058001 (2017))",
        "the paper quotes no value of their range, only that it is close; a bar would have to be \
         read off their figure, which is not a value either paper states",
    ),
    (
        "the incline data follow previously reported results (Forterre & Pouliquen, Annu. Rev. \
         Fluid Mech. 40, 1 (2008); Jop, C. R. Physique 16, 62 (2015); for 2D disks da Cruz et \
         al., Phys. Rev. E 72, 021309 (2005), cited among the paper's general references)",
        "the paper quotes none of their μ(I) or φ(I) parameters, so there is no stated number to \
         compare the incline fit with; its fitted values are in 'Fitted laws' for a reader who \
         has them",
    ),
];

/// Kept cells a steady incline angle needs to count as fully developed here.
pub const MIN_KEPT_CELLS: usize = 10;

/// What the steady-window and bulk-incline criteria read of an incline case.
#[derive(Clone, Debug, PartialEq)]
pub struct InclineCase {
    pub name: String,
    pub theta: f64,
    pub blocks: usize,
    pub steady_blocks: usize,
    pub kept_cells: usize,
    pub stress_ratio: Estimate,
    pub mu: Estimate,
    /// The run's time-block trend (`study::drift`; None for an ensemble).
    pub drift: Option<crate::ensemble_stats::drift::Drift>,
}

fn incline_cases(cases: &[CaseResult]) -> Vec<InclineCase> {
    cases
        .iter()
        .filter(|c| c.case.geometry == SceneKind::Incline)
        .map(|c| InclineCase {
            name: c.case.name.clone(),
            theta: c.case.parameter,
            blocks: c.blocks,
            steady_blocks: c.steady_blocks,
            kept_cells: c.points.len(),
            stress_ratio: c.stress_ratio,
            mu: c.mu,
            drift: c.drift,
        })
        .collect()
}

/// The paper's θ = 13.5–19.5° window of steady, fully developed incline flow. The friction law's
/// γ_t was chosen to make it hold, so where it holds the verdict is `Calibrated`; where it does
/// not, the calibration failed and the verdict says so.
pub fn steady_window(inclines: &[InclineCase]) -> Claim {
    let holds = |c: &InclineCase| {
        c.blocks > 0 && c.steady_blocks == c.blocks && c.kept_cells >= MIN_KEPT_CELLS
    };
    let parts: Vec<String> = inclines
        .iter()
        .map(|c| {
            format!(
                "{}: {}/{} steady blocks, {} kept cells{}{}",
                c.name,
                c.steady_blocks,
                c.blocks,
                c.kept_cells,
                match c.drift.filter(|d| d.drifts()) {
                    Some(d) =>
                        format!(", but its time blocks' mean speed trends {}", d.described()),
                    None => String::new(),
                },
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
             (grains study calibrate), so a pass is 'calibrated', not a test. A trend of a single \
             run's time blocks (p < 0.01) is listed, not counted: the layers' speed wanders \
             slowly (13.5°: by 15-20 % over hundreds of time units), which a trend test of one \
             run cannot tell from a flow that is not steady"
        ),
        verdict: if inclines.is_empty() {
            Verdict::Undecided
        } else if inclines.iter().all(holds) {
            Verdict::Calibrated
        } else {
            Verdict::Disagrees
        },
        evidence: parts.join("; "),
    }
}

/// Which of a geometry's two fits a fit-quality claim reads.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Law {
    Mu,
    Phi,
}

fn mu_of_i_per_geometry(fits: &[Option<&GeometryFits>; 3]) -> Claim {
    fit_quality(
        fits,
        Law::Mu,
        "mu_of_i",
        "μ(I) (Jop et al.) describes each data set quite well",
    )
}

fn phi_of_i_per_geometry(fits: &[Option<&GeometryFits>; 3]) -> Claim {
    fit_quality(
        fits,
        Law::Phi,
        "phi_of_i_fits",
        "φ(I) fits the data of each geometry very well",
    )
}

/// The χ²_red above which a law does not describe its data.
pub const MAX_CHI2_RED: f64 = 5.0;

/// One fit against the fit-quality rule: χ²_red above `MAX_CHI2_RED` disagrees; otherwise every
/// parameter determined by `errors` (the jackknife's where measured) agrees, and a parameter
/// whose error reaches half its value — the law then describes nothing in particular — leaves
/// it undecided.
pub fn law_quality(r: &crate::rheology::FitResult, errors: &[f64]) -> Verdict {
    if r.chi2_reduced > MAX_CHI2_RED {
        Verdict::Disagrees
    } else if all_determined(r, errors) {
        Verdict::Agrees
    } else {
        Verdict::Undecided
    }
}

/// Whether every parameter of `r` is determined by `errors` (error below half its value).
fn all_determined(r: &crate::rheology::FitResult, errors: &[f64]) -> bool {
    r.values.iter().zip(errors).all(|(v, e)| determined(*v, *e))
}

/// A law "describes each data set": each geometry's weighted fit has χ²_red ≤ 5 and every
/// parameter determined (the jackknife's errors where measured); χ²_red > 5 anywhere disagrees.
fn fit_quality(
    fits: &[Option<&GeometryFits>; 3],
    law: Law,
    id: &'static str,
    claim: &'static str,
) -> Claim {
    let mut ok = 0;
    let mut bad = 0;
    let mut parts = Vec::new();
    for (g, f) in GEOMETRIES.iter().zip(fits) {
        let picked = f.map(|f| match law {
            Law::Mu => (&f.mu, f.jackknife.as_ref().map(|j| &j.mu_errors)),
            Law::Phi => (&f.phi, f.jackknife.as_ref().map(|j| &j.phi_errors)),
        });
        match picked {
            Some((Ok(r), jack)) => {
                let errors = jack.unwrap_or(&r.errors);
                let (quality, determined) = (law_quality(r, errors), all_determined(r, errors));
                parts.push(format!(
                    "{}: χ²_red = {:.2} over {} cells{}",
                    g.name(),
                    r.chi2_reduced,
                    r.points,
                    if determined {
                        ""
                    } else {
                        ", a parameter undetermined (error at least half its value)"
                    }
                ));
                match quality {
                    Verdict::Disagrees => bad += 1,
                    Verdict::Agrees => ok += 1,
                    _ => {}
                }
            }
            Some((Err(e), _)) => parts.push(format!("{}: no fit ({e})", g.name())),
            None => parts.push(format!("{}: no data", g.name())),
        }
    }
    Claim {
        id,
        claim,
        criterion: format!(
            "each geometry's weighted fit has χ²_red ≤ 5 and every parameter determined (its \
             jackknife error, or formal error, below {:.0} % of its value, the fits' own rule); \
             χ²_red > 5 anywhere disagrees",
            100.0 * UNDETERMINED_RELATIVE_ERROR
        ),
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

/// A difference of μ between geometries too small to call the curves different.
pub const MU_DIFFERENCE: f64 = 0.01;
/// Bins of the shared I range in which two geometries' μ curves are compared.
const PAIRED_BINS: usize = 10;
/// Cells a geometry needs in a bin before its mean μ there counts.
const PAIRED_MIN_CELLS: usize = 3;

/// (mean μ, error) of two groups in one shared bin of I.
type BinPair = ((f64, f64), (f64, f64));

/// Per bin of the I range two groups share (≥ 3 cells each): mean μ of each and its error.
fn paired_bins(a: &[&CellPoint], b: &[&CellPoint]) -> Vec<BinPair> {
    let range = |g: &[&CellPoint]| {
        g.iter()
            .map(|p| p.inertial.value)
            .filter(|i| i.is_finite() && *i > 0.0)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), i| {
                (l.min(i), h.max(i))
            })
    };
    let ((la, ha), (lb, hb)) = (range(a), range(b));
    let (lo, hi) = (la.max(lb), ha.min(hb));
    if !(lo > 0.0 && hi > lo) {
        return Vec::new();
    }
    let (llo, lhi) = (libm::log(lo), libm::log(hi));
    let bins = PAIRED_BINS;
    let width = (lhi - llo) / bins as f64;
    let mean = |g: &[&CellPoint], a: f64, z: f64, last: bool| -> Option<(f64, f64)> {
        let v: Vec<f64> = g
            .iter()
            .filter(|p| {
                let t = libm::log(p.inertial.value);
                p.inertial.value > 0.0 && t >= a && (t < z || (last && t <= z))
            })
            .map(|p| p.mu.value)
            .filter(|m| m.is_finite())
            .collect();
        if v.len() < PAIRED_MIN_CELLS {
            return None;
        }
        Some(grains::stats::mean_and_standard_error(&v))
    };
    (0..bins)
        .filter_map(|k| {
            let (a0, z0) = (llo + k as f64 * width, llo + (k + 1) as f64 * width);
            let last = k == bins - 1;
            Some((mean(a, a0, z0, last)?, mean(b, a0, z0, last)?))
        })
        .collect()
}

/// "The silo data do not fall on the incline data": over the shared I range, in every bin, the
/// silo's mean μ minus the incline's, against its error, in either direction.
pub fn curves_differ(incline: &[&CellPoint], silo: &[&CellPoint]) -> Claim {
    let bins = paired_bins(incline, silo);
    let criterion = format!(
        "in bins of the shared I range (≥ 3 cells each), |μ_silo − μ_incline| beyond 2σ and above \
         {MU_DIFFERENCE} in at least half of at least {MIN_BINS} bins agrees (either sign); all \
         within 2σ with σ < {MU_DIFFERENCE} disagrees"
    );
    let claim = "the silo's μ(I) does not fall on the incline's";
    if bins.len() < MIN_BINS {
        return Claim {
            id: "curves_differ",
            claim,
            criterion,
            verdict: Verdict::Undecided,
            evidence: format!("{} shared I bins (need {MIN_BINS})", bins.len()),
        };
    }
    let diffs: Vec<(f64, f64)> = bins
        .iter()
        .map(|((mi, ei), (ms, es))| (ms - mi, (ei * ei + es * es).sqrt()))
        .collect();
    let apart = diffs
        .iter()
        .filter(|(d, e)| d.abs() > 2.0 * e && d.abs() > MU_DIFFERENCE)
        .count();
    let together = diffs
        .iter()
        .all(|(d, e)| d.abs() <= 2.0 * e && *e < MU_DIFFERENCE);
    Claim {
        id: "curves_differ",
        claim,
        criterion,
        verdict: if 2 * apart >= diffs.len() {
            Verdict::Agrees
        } else if together {
            Verdict::Disagrees
        } else {
            Verdict::Undecided
        },
        evidence: format!(
            "μ_silo − μ_incline per bin: {} ({apart} of {} bins apart)",
            diffs
                .iter()
                .map(|(d, e)| format!("{d:+.3} ± {e:.3}"))
                .collect::<Vec<_>>()
                .join(", "),
            diffs.len()
        ),
    }
}

/// "The intruder's data lie between the two": its mean offset in μ from the incline (over the
/// I bins the two share) and from the silo (over theirs) have opposite signs, both beyond 2σ;
/// of one sign it lies outside; on top of either curve within errors it is neither.
pub fn intruder_between(
    incline: &[&CellPoint],
    intruder: &[&CellPoint],
    silo: &[&CellPoint],
) -> Claim {
    let a = paired_bins(intruder, incline);
    let b = paired_bins(intruder, silo);
    let criterion = format!(
        "mean offset d_inc = μ_intruder − μ_incline over their shared I bins and d_silo = \
         μ_intruder − μ_silo over theirs (≥ {MIN_BINS} bins each), both beyond 2σ of 0: \
         opposite signs agrees, the same sign disagrees; either within 2σ of 0 cannot decide"
    );
    let claim = "the intruder's μ(I) lies between the incline's and the silo's";
    if a.len() < MIN_BINS || b.len() < MIN_BINS {
        return Claim {
            id: "intruder_between",
            claim,
            criterion,
            verdict: Verdict::Undecided,
            evidence: format!(
                "shared I bins: {} with the incline, {} with the silo (need {MIN_BINS} each)",
                a.len(),
                b.len()
            ),
        };
    }
    let offset = |bins: &[BinPair]| {
        let n = bins.len() as f64;
        let d = bins.iter().map(|((m, _), (o, _))| m - o).sum::<f64>() / n;
        let var = bins
            .iter()
            .map(|((_, e), (_, f))| e * e + f * f)
            .sum::<f64>();
        (d, var.sqrt() / n)
    };
    let (d_inc, e_inc) = offset(&a);
    let (d_silo, e_silo) = offset(&b);
    let clear = |d: f64, e: f64| d.abs() > 2.0 * e;
    let verdict = if !(clear(d_inc, e_inc) && clear(d_silo, e_silo)) {
        // On top of one of the two curves within errors: neither between nor outside.
        Verdict::Undecided
    } else if d_inc * d_silo < 0.0 {
        Verdict::Agrees
    } else {
        Verdict::Disagrees
    };
    Claim {
        id: "intruder_between",
        claim,
        criterion,
        verdict,
        evidence: format!(
            "d_inc = {d_inc:+.4} ± {e_inc:.4} ({} bins), d_silo = {d_silo:+.4} ± {e_silo:.4} ({} bins)",
            a.len(),
            b.len()
        ),
    }
}

/// The cases with kept cells and no comparison: no wider grid within 5 d divides their columns,
/// or no wider cell lies wholly inside their kept cells. Named in the kernel-width evidence,
/// never dropped silently.
fn uncompared(cases: &[CaseResult], widths: &[WidthComparison]) -> Vec<String> {
    cases
        .iter()
        .filter(|c| !c.points.is_empty() && !widths.iter().any(|w| w.case == c.case.name))
        .map(|c| c.case.name.clone())
        .collect()
}

/// Relative difference of a bulk quantity between kernel widths allowed on top of 2σ.
pub const WIDTH_TOLERANCE: f64 = 0.03;

/// "The quantities of interest do not change upon varying w in the range 1d–5d": every
/// comparison of a wider kernel's bulk value with the case's own within `WIDTH_TOLERANCE`
/// (relative) + 2σ; at least 95 % of them agrees, under 80 % disagrees (with ~100 comparisons
/// a few fall outside by chance).
pub fn kernel_width(all: &[WidthComparison], uncompared: &[String]) -> Claim {
    let pass = |c: &WidthComparison| {
        let sigma = (c.value.error * c.value.error + c.reference.error * c.reference.error).sqrt();
        (c.value.value - c.reference.value).abs()
            <= WIDTH_TOLERANCE * c.reference.value.abs() + 2.0 * sigma
    };
    let rel = |c: &WidthComparison| ((c.value.value - c.reference.value) / c.reference.value).abs();
    // The paper's claim names μ, φ, I and f; u is shown beside them (f = 1/(μT) carries it).
    let (widths, u): (Vec<&WidthComparison>, Vec<&WidthComparison>) =
        all.iter().partition(|c| c.quantity != "u");
    let ok = widths.iter().filter(|c| pass(c)).count();
    let fraction = ok as f64 / widths.len().max(1) as f64;
    let mut worst: Vec<&WidthComparison> = widths.iter().copied().filter(|c| !pass(c)).collect();
    worst.sort_by(|a, b| rel(b).total_cmp(&rel(a)));
    let describe = |c: &&WidthComparison| {
        format!(
            "{} {} at w = {} d: {:.4} vs {:.4} at {} d",
            c.case, c.quantity, c.width, c.value.value, c.reference.value, c.base_width
        )
    };
    let listed: Vec<String> = worst.iter().take(4).map(describe).collect();
    let u_moved = u.iter().copied().max_by(|a, b| rel(a).total_cmp(&rel(b)));
    // A case whose own cells are wider than 1 d cannot be coarsened down to w = 1 d.
    let mut coarse_cases: Vec<String> = all
        .iter()
        .filter(|c| c.base_width > 1.0 + 1e-9)
        .map(|c| format!("{} ({} d cells)", c.case, c.base_width))
        .collect();
    coarse_cases.dedup();
    let mut notes = Vec::new();
    if !listed.is_empty() {
        notes.push(format!("largest departures: {}", listed.join("; ")));
    }
    if let Some(c) = u_moved {
        notes.push(format!(
            "u (not in the verdict) moves most in {}: {:+.1} %",
            c.case,
            100.0 * (c.value.value - c.reference.value) / c.reference.value
        ));
    }
    if !coarse_cases.is_empty() {
        notes.push(format!(
            "w below the own cells untested for {}",
            coarse_cases.join(", ")
        ));
    }
    if !uncompared.is_empty() {
        notes.push(format!(
            "not compared (no wider grid within 5 d divides the columns, or no wider cell lies \
             wholly in the kept cells): {}",
            uncompared.join(", ")
        ));
    }
    Claim {
        id: "kernel_width",
        claim: "μ, φ, I and f do not change for kernel widths w = 1–5 d",
        criterion: format!(
            "each case's bulk μ, φ, I, f at w = 2, 3, 5 times its own width (up to 5 d; exact \
             coarsening of its sums), averaged over one fixed area (the wide cells whose whole \
             footprint is kept at the own width, against the own cells inside them), within \
             {:.0}% + 2σ of its own; ≥ 95% of the comparisons agrees, < 80% disagrees",
            100.0 * WIDTH_TOLERANCE
        ),
        verdict: if widths.is_empty() {
            Verdict::Undecided
        } else if fraction >= 0.95 {
            Verdict::Agrees
        } else if fraction < 0.80 {
            Verdict::Disagrees
        } else {
            Verdict::Undecided
        },
        evidence: format!(
            "{ok} of {} comparisons within tolerance{}",
            widths.len(),
            if notes.is_empty() {
                String::new()
            } else {
                format!("; {}", notes.join("; "))
            }
        ),
    }
}

fn mu_not_psi(cases: &[CaseResult], fits: &[GeometryFits]) -> Claim {
    let groups = [SceneKind::Intruder, SceneKind::Silo].map(|g| (g, points_of(cases, g)));
    psi_independence(&psi_samples(&groups, fits))
}

/// The verdict reads μ itself against ψ over every silo and intruder cell; the residual about a
/// geometry's μ(I) fit is evidence beside it, so a failed fit drops that geometry from the
/// residual only (named in the evidence), never from the verdict.
pub fn psi_samples(groups: &[(SceneKind, Vec<&CellPoint>)], fits: &[GeometryFits]) -> PsiSamples {
    let mut samples = PsiSamples::default();
    for (g, points) in groups {
        let cells: Vec<&CellPoint> = points
            .iter()
            .copied()
            .filter(|p| p.psi.is_finite())
            .collect();
        samples.counts.push((g.name(), cells.len()));
        match fits.iter().find(|f| f.name == g.name()).map(|f| &f.mu) {
            Some(Ok(fit)) => samples.residual.extend(
                cells
                    .iter()
                    .map(|p| (p.psi, p.mu.value - fit.value_at(p.inertial.value))),
            ),
            _ if !cells.is_empty() => samples.without_fit.push(g.name()),
            _ => {}
        }
        samples
            .raw
            .extend(cells.iter().map(|p| (p.psi, p.mu.value)));
    }
    samples
}

/// The cells the μ–ψ claim reads: (ψ, μ) of every silo and intruder cell with a defined ψ,
/// (ψ, μ − μ(I)) of those whose geometry has a μ(I) fit, cells per geometry, and the
/// geometries left out of the residual for want of a fit.
#[derive(Clone, Debug, Default)]
pub struct PsiSamples {
    pub raw: Vec<(f64, f64)>,
    pub residual: Vec<(f64, f64)>,
    pub counts: Vec<(&'static str, usize)>,
    pub without_fit: Vec<&'static str>,
}

/// |r| of ψ with the μ(I) residual below `PSI_CORRELATION` beyond 2σ agrees, above it beyond
/// 2σ disagrees; σ of r = (1 − r²)/sqrt(n − 1).
pub const PSI_CORRELATION: f64 = 0.3;

pub fn psi_independence(samples: &PsiSamples) -> Claim {
    // The paper's statement is about the inset of its Fig. 3a: μ itself against ψ.
    let (r_res, r) = (pearson(&samples.residual), pearson(&samples.raw));
    let n = samples.raw.len();
    let sigma = r.map(|r| (1.0 - r * r) / ((n as f64 - 1.0).max(1.0)).sqrt());
    let counts: Vec<String> = samples
        .counts
        .iter()
        .map(|(g, k)| format!("{g} {k}"))
        .collect();
    let residual = match r_res {
        Some(rr) => format!(
            "of ψ with the residual about μ(I): {rr:.3} over {} cells",
            samples.residual.len()
        ),
        None => "no residual about μ(I)".to_string(),
    };
    let dropped = if samples.without_fit.is_empty() {
        String::new()
    } else {
        format!(
            "; {} left out of the residual only (no μ(I) fit)",
            samples.without_fit.join(", ")
        )
    };
    let evidence = match (r, sigma) {
        (Some(r), Some(s)) => format!(
            "Pearson r(ψ, μ) = {r:.3} ± {s:.3} over {n} cells ({}; {residual}{dropped})",
            counts.join(", ")
        ),
        _ => format!(
            "only {n} silo/intruder cells with a defined ψ ({})",
            counts.join(", ")
        ),
    };
    Claim {
        id: "mu_not_psi",
        claim: "μ does not appear to correlate with the flow parameter ψ (Fig. 3a inset)",
        criterion: format!(
            "|Pearson r(ψ, μ)| over the silo and intruder cells below {PSI_CORRELATION} beyond 2σ \
             (above beyond 2σ disagrees); r of ψ with the μ(I) residual is listed beside it"
        ),
        verdict: match (r, sigma) {
            (Some(r), Some(s)) => match against(r.abs(), s, PSI_CORRELATION) {
                Comparison::Below => Verdict::Agrees,
                Comparison::Above => Verdict::Disagrees,
                Comparison::Undecided => Verdict::Undecided,
            },
            _ => Verdict::Undecided,
        },
        evidence,
    }
}

/// Height of the intruder's figure region (the paper's Figs. 2b, S1b, S2b: base to 20 d).
pub const INTRUDER_FIGURE_TOP: f64 = 20.0;
/// Distance from the intruder's surface within which an exception counts as "at the intruder".
pub const NEAR_INTRUDER: f64 = 5.0;

fn isochoric_coaxial(cases: &[CaseResult]) -> Claim {
    let mut notes = Vec::new();
    let per_case: Vec<(String, Vec<f64>, Vec<f64>)> = ["silo-20", "intruder-19.5"]
        .iter()
        .filter_map(|name| cases.iter().find(|c| c.case.name == *name))
        .map(|c| {
            let (eps, alpha) = match c.spec.geometry.intruder() {
                // The intruder over the region its figures show, where the paper places the
                // exceptions (the kept cells leave out 5 d around it).
                Some(i) => {
                    let cells = intruder_figure_cells(c, i);
                    let off: Vec<&FigureCell> = cells
                        .iter()
                        .filter(|v| v.eps.abs() >= 0.05 || v.alpha >= 5.0)
                        .collect();
                    let near = off.iter().filter(|v| v.gap <= NEAR_INTRUDER).count();
                    let low = off
                        .iter()
                        .filter(|v| v.gap > NEAR_INTRUDER && v.y <= LOW_LAYER)
                        .count();
                    notes.push(format!(
                        "{}: of its {} cells with |ε| ≥ 5% or α ≥ 5°, {near} lie within \
                         {NEAR_INTRUDER} d of the intruder, {low} more in the lowest {LOW_LAYER} d, \
                         {} elsewhere",
                        c.case.name,
                        off.len(),
                        off.len() - near - low
                    ));
                    (
                        cells.iter().map(|v| v.eps).collect(),
                        cells.iter().map(|v| v.alpha).collect(),
                    )
                }
                None => {
                    if let Some(note) = silo_exceptions(c) {
                        notes.push(note);
                    }
                    let finite = |f: fn(&CellPoint) -> f64| -> Vec<f64> {
                        c.points.iter().map(f).filter(|v| v.is_finite()).collect()
                    };
                    (finite(|p| p.dilation), finite(|p| p.alpha_deg))
                }
            };
            (c.case.name.clone(), eps, alpha)
        })
        .collect();
    let mut claim = isochoric_coaxial_of(&per_case);
    if !notes.is_empty() {
        claim.evidence = format!("{}; {}", claim.evidence, notes.join("; "));
    }
    claim
}

/// Where a silo's kept cells with |ε| ≥ 5 % or α ≥ 5° lie: how many, their heights above the
/// base and their distances from the centre line over the orifice (x = W/2). None for a case
/// that is no silo.
fn silo_exceptions(c: &CaseResult) -> Option<String> {
    let centre = 0.5 * c.spec.geometry.silo()?.width;
    let off: Vec<&CellPoint> = c
        .points
        .iter()
        .filter(|p| p.dilation.abs() >= 0.05 || p.alpha_deg >= 5.0)
        .collect();
    if off.is_empty() {
        return Some(format!(
            "{}: no kept cell with |ε| ≥ 5% or α ≥ 5°",
            c.case.name
        ));
    }
    let span = |f: &dyn Fn(&CellPoint) -> f64| {
        off.iter()
            .map(|p| f(p))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let (y0, y1) = span(&|p| p.y);
    let (x0, x1) = span(&|p| (p.x - centre).abs());
    Some(format!(
        "{}: its {} kept cells with |ε| ≥ 5% or α ≥ 5° lie at y = {y0:.1}–{y1:.1} d, \
         {x0:.1}–{x1:.1} d from the centre line",
        c.case.name,
        off.len()
    ))
}

/// The layer above the base in which exceptions are located separately (the intruder layer's
/// lowest cells barely move in the quick configuration).
pub const LOW_LAYER: f64 = 5.5;

/// A cell of an intruder's figure region: its distance from the intruder's surface, its
/// height, ε and α.
struct FigureCell {
    gap: f64,
    y: f64,
    eps: f64,
    alpha: f64,
}

/// The cells of an intruder case from the base to `INTRUDER_FIGURE_TOP` that hold material, lie
/// outside the intruder and have both ε and α.
fn intruder_figure_cells(c: &CaseResult, i: &grains::scene::IntruderGeometry) -> Vec<FigureCell> {
    use grains::cg::fields::F;
    let g = &c.fields.grid;
    let nx = g.nx as usize;
    (0..g.cells())
        .filter_map(|k| {
            let (x, y) = g.center((k % nx) as u32, (k / nx) as u32);
            let gap = ((x - i.x) * (x - i.x) + (y - i.height) * (y - i.height)).sqrt() - i.radius;
            let (eps, alpha) = (c.fields.get(k, F::Dilation), c.fields.get(k, F::AlphaDeg));
            (y > 0.0
                && y <= INTRUDER_FIGURE_TOP
                && gap >= 0.0
                && c.fields.get(k, F::Rho) > 0.0
                && eps.is_finite()
                && alpha.is_finite())
            .then_some(FigureCell { gap, y, eps, alpha })
        })
        .collect()
}

/// ε = div v / γ̇ and α (the angle between the principal axes of σ and D) small "except in
/// small regions": in both figure cases at least `MOST_OF_THE_DOMAIN` of the kept cells have
/// |ε| < 0.05, and as many α < 5°
/// α < 5°.
pub fn isochoric_coaxial_of(per_case: &[(String, Vec<f64>, Vec<f64>)]) -> Claim {
    let mut parts = Vec::new();
    let mut fractions = Vec::new();
    for (name, eps, alpha) in per_case {
        if eps.is_empty() || alpha.is_empty() {
            continue;
        }
        let fe = eps.iter().filter(|e| e.abs() < 0.05).count() as f64 / eps.len() as f64;
        let fa = alpha.iter().filter(|a| **a < 5.0).count() as f64 / alpha.len() as f64;
        parts.push(format!(
            "{name}: |ε| < 5% in {:.0}% of {} cells, α < 5° in {:.0}%",
            100.0 * fe,
            eps.len(),
            100.0 * fa
        ));
        fractions.push(fe.min(fa));
    }
    Claim {
        id: "isochoric_coaxial",
        claim:
            "ε < 5% except in small regions, α mostly below 5° (silo D_o = 20 d, intruder 19.5°)",
        criterion: format!(
            "in both cases at least {:.0}% of the cells have |ε| < 0.05, and as many α < 5° \
             (silo: the kept cells; intruder: every cell with material from the base to \
             {INTRUDER_FIGURE_TOP} d outside the intruder, the region of the paper's figures)",
            100.0 * MOST_OF_THE_DOMAIN
        ),
        verdict: if fractions.len() < 2 {
            Verdict::Undecided
        } else if fractions.iter().all(|f| *f >= MOST_OF_THE_DOMAIN) {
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

/// "Except in small regions": the share of the kept cells that must meet a bound.
pub const MOST_OF_THE_DOMAIN: f64 = 0.8;

/// In the bulk of a steady layer the momentum balance sets −σxy/σyy = tan θ.
pub fn bulk_incline(inclines: &[InclineCase]) -> Claim {
    let mut parts = Vec::new();
    let (mut ok, mut bad, mut vague) = (0, 0, 0);
    for c in inclines {
        let tan = libm::tan(c.theta.to_radians());
        if !c.stress_ratio.value.is_finite() || c.kept_cells == 0 {
            parts.push(format!(
                "{}°: no kept cells (counted as undecided)",
                c.theta
            ));
            vague += 1;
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
            c.theta, c.stress_ratio.value, c.stress_ratio.error, c.mu.value, tan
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
        claim: "consistency check (not a claim of the paper): steady incline flow obeys the \
                momentum balance −σxy/σyy = tan θ",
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rheology::FitResult;

    fn est(value: f64, error: f64) -> Estimate {
        Estimate { value, error }
    }

    /// Cells along I in [0.01, 0.3] (log-spaced), with μ, φ, f from the given laws and a small
    /// deterministic jitter (so bin means have a finite error).
    fn cells(
        n: usize,
        mu: impl Fn(f64) -> f64,
        phi: impl Fn(f64) -> f64,
        f: impl Fn(f64) -> f64,
    ) -> Vec<CellPoint> {
        (0..n)
            .map(|k| {
                let i = 0.01 * libm::pow(30.0, k as f64 / (n - 1) as f64);
                let jitter = 1.0 + 0.002 * ((k % 5) as f64 - 2.0);
                CellPoint {
                    x: 0.0,
                    y: 0.0,
                    inertial: est(i, 0.01 * i),
                    mu: est(mu(i) * jitter, 0.003),
                    phi: est(phi(i) * jitter, 0.001),
                    fluidity: est(f(i) * jitter, 0.01),
                    psi: 0.0,
                    dilation: 0.0,
                    alpha_deg: 0.0,
                    gamma_dot: 0.1,
                    asymmetry: est(0.0, 0.001),
                }
            })
            .collect()
    }

    fn mu_law(offset: f64) -> impl Fn(f64) -> f64 {
        move |i| 0.25 + offset + 0.4 * i / (i + 0.1)
    }
    fn phi_law(scale: f64) -> impl Fn(f64) -> f64 {
        move |i| scale * (0.82 - 0.3 * i)
    }
    fn f_law(scale: f64) -> impl Fn(f64) -> f64 {
        move |i| scale * (0.2 + 5.0 * i)
    }
    fn refs(v: &[CellPoint]) -> Vec<&CellPoint> {
        v.iter().collect()
    }

    #[test]
    fn claim_curves_differ_in_either_direction_and_not_when_equal() {
        let inc = cells(60, mu_law(0.0), phi_law(1.0), f_law(1.0));
        let above = cells(60, mu_law(0.06), phi_law(1.0), f_law(1.0));
        let below = cells(60, mu_law(-0.06), phi_law(1.0), f_law(1.0));
        let same = cells(60, mu_law(0.0), phi_law(1.0), f_law(1.0));
        let v = |a: &[CellPoint], b: &[CellPoint]| curves_differ(&refs(a), &refs(b)).verdict;
        assert_eq!(v(&inc, &above), Verdict::Agrees);
        assert_eq!(v(&inc, &below), Verdict::Agrees, "no direction is claimed");
        assert_eq!(v(&inc, &same), Verdict::Disagrees);
        assert_eq!(v(&inc[..2], &same[..2]), Verdict::Undecided);
    }

    #[test]
    fn claim_intruder_between_incline_and_silo() {
        let inc = cells(60, mu_law(0.0), phi_law(1.0), f_law(1.0));
        let silo = cells(60, mu_law(0.06), phi_law(1.0), f_law(1.0));
        let mid = cells(60, mu_law(0.03), phi_law(1.0), f_law(1.0));
        let out = cells(60, mu_law(0.12), phi_law(1.0), f_law(1.0));
        let on_incline = cells(60, mu_law(0.0), phi_law(1.0), f_law(1.0));
        let v = |i: &[CellPoint]| intruder_between(&refs(&inc), &refs(i), &refs(&silo)).verdict;
        assert_eq!(v(&mid), Verdict::Agrees);
        assert_eq!(v(&out), Verdict::Disagrees);
        assert_eq!(
            v(&on_incline),
            Verdict::Undecided,
            "on one curve is not between"
        );
        assert_eq!(v(&mid[..4]), Verdict::Undecided);
    }

    #[test]
    fn claim_mu_not_psi_compares_the_correlation_with_its_error() {
        let line = |slope: f64, n: usize| -> Vec<(f64, f64)> {
            (0..n)
                .map(|k| {
                    let x = k as f64 / n as f64;
                    // A pseudo-random scatter around the line.
                    let noise = (((k * 7919) % 101) as f64 / 101.0 - 0.5) * 0.1;
                    (x, slope * x + noise)
                })
                .collect()
        };
        let both = |xy: Vec<(f64, f64)>| PsiSamples {
            raw: xy.clone(),
            residual: xy,
            ..PsiSamples::default()
        };
        let v = |xy: Vec<(f64, f64)>| psi_independence(&both(xy)).verdict;
        assert_eq!(v(line(0.0, 400)), Verdict::Agrees);
        assert_eq!(v(line(1.0, 400)), Verdict::Disagrees);
        assert_eq!(v(line(0.05, 12)), Verdict::Undecided);
        assert_eq!(v(Vec::new()), Verdict::Undecided);
    }

    #[test]
    fn claim_mu_not_psi_keeps_a_geometry_whose_mu_of_i_fit_failed() {
        // The intruder's μ rises with ψ, the silo's is flat. With the intruder's fit failed, its
        // cells must still enter the verdict (the old claim dropped them and agreed).
        let with_psi = |slope: f64| -> Vec<CellPoint> {
            let mut v = cells(300, mu_law(0.0), phi_law(1.0), f_law(1.0));
            for (k, p) in v.iter_mut().enumerate() {
                p.psi = (k % 21) as f64 / 10.0 - 1.0;
                p.mu.value = 0.3 + slope * p.psi;
            }
            v
        };
        let (intruder, silo) = (with_psi(0.2), with_psi(0.0));
        let groups = [
            (SceneKind::Intruder, refs(&intruder)),
            (SceneKind::Silo, refs(&silo)),
        ];
        let fit = FitResult {
            model: "mu(I)".into(),
            names: vec!["mu_s".into(), "mu_m".into(), "I0".into()],
            values: vec![0.3, 0.3, 0.1],
            errors: vec![0.01; 3],
            chi2_reduced: 1.0,
            points: 300,
        };
        let fits = |intruder: Result<FitResult, String>| {
            [("intruder", intruder), ("silo", Ok(fit.clone()))].map(|(name, mu)| GeometryFits {
                name: name.into(),
                points: 300,
                mu,
                phi: Err("not fitted".into()),
                jackknife: None,
            })
        };
        let failed = psi_independence(&psi_samples(&groups, &fits(Err("no fit".into()))));
        assert_eq!(failed.verdict, Verdict::Disagrees, "{}", failed.evidence);
        assert!(
            failed.evidence.contains("over 600 cells"),
            "{}",
            failed.evidence
        );
        assert!(
            failed
                .evidence
                .contains("intruder left out of the residual only"),
            "{}",
            failed.evidence
        );
        let fitted = psi_samples(&groups, &fits(Ok(fit.clone())));
        assert_eq!((fitted.raw.len(), fitted.residual.len()), (600, 600));
        assert!(fitted.without_fit.is_empty());
    }

    fn incline(theta: f64, steady: usize, kept: usize, ratio: f64) -> InclineCase {
        InclineCase {
            name: format!("incline-{theta}"),
            theta,
            blocks: 10,
            steady_blocks: steady,
            kept_cells: kept,
            stress_ratio: est(ratio, 0.002),
            mu: est(ratio * 1.04, 0.003),
            drift: None,
        }
    }

    #[test]
    fn claim_steady_window_is_calibrated_when_it_holds_and_a_failure_when_not() {
        let tan = |t: f64| libm::tan(t.to_radians());
        let good: Vec<InclineCase> = [13.5, 16.5, 19.5]
            .iter()
            .map(|&t| incline(t, 10, 40, tan(t)))
            .collect();
        assert_eq!(steady_window(&good).verdict, Verdict::Calibrated);
        // A trending run is said in the evidence and does not change the verdict.
        let mut trending = good.clone();
        trending[0].drift = crate::ensemble_stats::drift::trend(&[2.2, 2.1, 1.9, 1.8, 1.8, 1.7]);
        let claim = steady_window(&trending);
        assert_eq!(claim.verdict, Verdict::Calibrated);
        assert!(claim.evidence.contains("incline-13.5: 10/10 steady blocks, 40 kept cells, but its time blocks' mean speed trends -"), "{}", claim.evidence);
        let mut creeping = good.clone();
        creeping[0].steady_blocks = 0;
        assert_eq!(steady_window(&creeping).verdict, Verdict::Disagrees);
        let mut thin = good.clone();
        thin[1].kept_cells = MIN_KEPT_CELLS - 1;
        assert_eq!(steady_window(&thin).verdict, Verdict::Disagrees);
        assert_eq!(steady_window(&[]).verdict, Verdict::Undecided);
    }

    #[test]
    fn claim_bulk_incline_checks_the_momentum_balance() {
        let tan = |t: f64| libm::tan(t.to_radians());
        let balanced = vec![
            incline(14.5, 10, 40, tan(14.5)),
            incline(18.5, 10, 40, tan(18.5)),
        ];
        assert_eq!(bulk_incline(&balanced).verdict, Verdict::Agrees);
        let off = vec![incline(14.5, 10, 40, 1.1 * tan(14.5))];
        assert_eq!(bulk_incline(&off).verdict, Verdict::Disagrees);
        let missing = vec![
            incline(14.5, 10, 40, tan(14.5)),
            incline(13.5, 0, 0, f64::NAN),
        ];
        assert_eq!(bulk_incline(&missing).verdict, Verdict::Undecided);
    }

    fn fits(chi2: [f64; 3]) -> Vec<GeometryFits> {
        GEOMETRIES
            .iter()
            .zip(chi2)
            .map(|(g, c)| GeometryFits {
                name: g.name().into(),
                points: 50,
                mu: Ok(FitResult {
                    model: "mu(I)".into(),
                    names: vec!["mu_s".into(), "mu_m".into(), "I0".into()],
                    values: vec![0.25, 0.6, 0.3],
                    errors: vec![0.01, 0.05, 0.05],
                    chi2_reduced: c,
                    points: 50,
                }),
                phi: Err("not needed".into()),
                jackknife: None,
            })
            .collect()
    }

    #[test]
    fn claim_mu_of_i_describes_each_geometry_by_its_fit_quality() {
        let of = |f: &[GeometryFits]| {
            let by = |k: usize| f.get(k);
            mu_of_i_per_geometry(&[by(0), by(1), by(2)]).verdict
        };
        assert_eq!(of(&fits([1.0, 2.0, 1.5])), Verdict::Agrees);
        assert_eq!(of(&fits([1.0, 20.0, 1.5])), Verdict::Disagrees);
        assert_eq!(of(&fits([1.0, 2.0, 1.5])[..2]), Verdict::Undecided);
        // The silo's I₀ = 0.32 ± 0.20 of the quick reproduction: 62 % relative error is not
        // determined by the fits' rule (the old claim's "error below its value" passed it).
        let mut loose = fits([1.0, 2.0, 1.5]);
        if let Ok(r) = &mut loose[2].mu {
            r.values[2] = 0.32;
            r.errors[2] = 0.20;
        }
        assert_eq!(of(&loose), Verdict::Undecided);
    }

    #[test]
    fn claim_phi_of_i_reads_the_phi_fits() {
        let mut f = fits([1.0, 2.0, 1.5]);
        for g in &mut f {
            g.phi = g.mu.clone();
        }
        let of = |f: &[GeometryFits]| {
            let by = |k: usize| f.get(k);
            phi_of_i_per_geometry(&[by(0), by(1), by(2)]).verdict
        };
        assert_eq!(of(&f), Verdict::Agrees);
        if let Ok(r) = &mut f[1].phi {
            r.chi2_reduced = 12.0;
        }
        assert_eq!(of(&f), Verdict::Disagrees);
        // The μ fits stay good: the claim reads φ's.
        assert_eq!(
            mu_of_i_per_geometry(&[f.first(), f.get(1), f.get(2)]).verdict,
            Verdict::Agrees
        );
        f[2].phi = Err("no fit".into());
        if let Ok(r) = &mut f[1].phi {
            r.chi2_reduced = 1.0;
        }
        assert_eq!(of(&f), Verdict::Undecided);
    }

    #[test]
    fn claim_kernel_width_counts_comparisons_within_tolerance() {
        let cmp = |value: f64| WidthComparison {
            case: "c".into(),
            quantity: "mu",
            width: 2.0,
            value: est(value, 0.001),
            base_width: 1.0,
            reference: est(0.30, 0.001),
        };
        let same: Vec<_> = (0..40).map(|_| cmp(0.301)).collect();
        assert_eq!(kernel_width(&same, &[]).verdict, Verdict::Agrees);
        let moved: Vec<_> = (0..40)
            .map(|k| cmp(if k < 20 { 0.301 } else { 0.36 }))
            .collect();
        assert_eq!(kernel_width(&moved, &[]).verdict, Verdict::Disagrees);
        let few_off: Vec<_> = (0..40)
            .map(|k| cmp(if k < 36 { 0.301 } else { 0.36 }))
            .collect();
        assert_eq!(kernel_width(&few_off, &[]).verdict, Verdict::Undecided);
        assert_eq!(kernel_width(&[], &[]).verdict, Verdict::Undecided);
        // u is shown, not judged: a moved u beside agreeing μ leaves the verdict.
        let mut with_u = same.clone();
        with_u.extend((0..40).map(|_| WidthComparison {
            quantity: "u",
            ..cmp(0.36)
        }));
        let claim = kernel_width(&with_u, &["silo-10".to_string()]);
        assert!(
            claim.evidence.contains("kept cells): silo-10"),
            "{}",
            claim.evidence
        );
        assert_eq!(claim.verdict, Verdict::Agrees);
        assert!(claim.evidence.contains("40 of 40"), "{}", claim.evidence);
        assert!(
            claim.evidence.contains("u (not in the verdict)"),
            "{}",
            claim.evidence
        );
    }

    #[test]
    fn claim_isochoric_coaxial_needs_both_figure_cases() {
        let small = |n: usize| vec![0.01; n];
        let large = |n: usize| vec![20.0; n];
        let case = |eps: Vec<f64>, alpha: Vec<f64>| ("c".to_string(), eps, alpha);
        let both = [case(small(10), small(10)), case(small(10), small(10))];
        assert_eq!(isochoric_coaxial_of(&both).verdict, Verdict::Agrees);
        // 70 % of the cells is more than half, but not "except in small regions".
        let mut mostly = small(7);
        mostly.extend(large(3));
        let seventy = [case(small(10), small(10)), case(mostly, small(10))];
        assert_eq!(isochoric_coaxial_of(&seventy).verdict, Verdict::Disagrees);
        let twisted = [case(small(10), small(10)), case(small(10), large(10))];
        assert_eq!(isochoric_coaxial_of(&twisted).verdict, Verdict::Disagrees);
        assert_eq!(
            isochoric_coaxial_of(&[case(small(10), small(10))]).verdict,
            Verdict::Undecided
        );
    }
}
