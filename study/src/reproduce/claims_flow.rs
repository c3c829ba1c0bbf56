//! The paper's claims about the flow itself rather than its rheology: the flow type ψ above the
//! intruder and at the silo exit, rotational (ψ < 0) regions in the silo, no stagnant silo
//! region, comparable shear-rate ranges, a symmetric stress, a nearly isochoric and coaxial
//! flow. Each is a pure criterion on a few numbers (tested on data built to agree, disagree and
//! be undecidable) and an extraction of those numbers from the analysed cases.

use super::analysis::{CaseResult, CellPoint};
use super::collapse::{against, Comparison};
use super::verdict::{Claim, Verdict};
use grains::cg::fields::F;
use grains::scene::SceneKind;

/// ψ above which a flow counts as "extensional (ψ ≈ 1)"; ψ = 0 is simple shear.
pub const EXTENSIONAL_PSI: f64 = 0.5;
/// Width of the band above the intruder's surface, in d.
pub const INTRUDER_BAND: f64 = 3.0;
/// Half-width of the silo's exit centreline strip and its height above the base, in d.
pub const EXIT_HALF_WIDTH: f64 = 1.5;
pub const EXIT_HEIGHT: f64 = 5.0;
pub use super::stagnant::STAGNANT_FRACTION;
/// Cells with ψ below zero by 3σ that make "regions of ψ < 0".
pub const MIN_ROTATIONAL_CELLS: usize = 3;
/// |mean asymmetry| below which the stress is symmetric.
pub const SYMMETRY_TOLERANCE: f64 = 0.01;

/// Mean and error (mean of the cell errors: the cells are correlated) of (value, error) pairs.
pub fn mean_of(cells: &[(f64, f64)]) -> Option<(f64, f64, usize)> {
    let finite: Vec<(f64, f64)> = cells
        .iter()
        .copied()
        .filter(|(v, e)| v.is_finite() && e.is_finite())
        .collect();
    if finite.is_empty() {
        return None;
    }
    let n = finite.len() as f64;
    Some((
        finite.iter().map(|c| c.0).sum::<f64>() / n,
        finite.iter().map(|c| c.1).sum::<f64>() / n,
        finite.len(),
    ))
}

/// "Extensional (ψ ≈ 1)" in a band of cells: the band's mean ψ above `EXTENSIONAL_PSI` by 2σ
/// agrees, below it by 2σ disagrees.
pub fn extensional(
    id: &'static str,
    claim: &'static str,
    band: &str,
    cells: &[(f64, f64)],
) -> Claim {
    let criterion = format!(
        "mean ψ over {band} above {EXTENSIONAL_PSI} beyond 2σ (ψ = 1 extension, 0 shear, −1 rotation)"
    );
    let Some((mean, err, n)) = mean_of(cells) else {
        return Claim {
            id,
            claim,
            criterion,
            verdict: Verdict::Undecided,
            evidence: format!("no cell of {band} with a defined ψ"),
        };
    };
    Claim {
        id,
        claim,
        criterion,
        verdict: match against(mean, err, EXTENSIONAL_PSI) {
            Comparison::Above => Verdict::Agrees,
            Comparison::Below => Verdict::Disagrees,
            Comparison::Undecided => Verdict::Undecided,
        },
        evidence: format!("mean ψ = {mean:.3} ± {err:.3} over {n} cells"),
    }
}

/// One-sided tail probability of a normal variable beyond 3σ: the share of cells a 3σ test
/// calls negative when every ψ is ≥ 0.
pub const THREE_SIGMA_TAIL: f64 = 0.00135;

/// "Regions with ψ < 0": cells below 0 by 3σ, at least `MIN_ROTATIONAL_CELLS` of them and more
/// than chance gives (N · `THREE_SIGMA_TAIL` expected false positives, plus 3 Poisson σ),
/// agree; none below 0 at all, with every cell measured to ±0.1, disagrees.
pub fn rotational_regions(cells: &[(f64, f64)]) -> Claim {
    let finite: Vec<&(f64, f64)> = cells
        .iter()
        .filter(|(v, e)| v.is_finite() && e.is_finite())
        .collect();
    let significant = finite.iter().filter(|(v, e)| v + 3.0 * e < 0.0).count();
    let negative = finite.iter().filter(|(v, _)| *v < 0.0).count();
    let precise = finite.iter().all(|(_, e)| *e <= 0.1);
    let expected = THREE_SIGMA_TAIL * finite.len() as f64;
    let chance = expected + 3.0 * expected.sqrt();
    Claim {
        id: "silo_rotational",
        claim: "the silo has regions with ψ < 0 (more rotational than shear)",
        criterion: format!(
            "cells of silo D_o = 20 d with ψ below 0 by 3σ: at least {MIN_ROTATIONAL_CELLS} and \
             more than chance (N · {THREE_SIGMA_TAIL} + 3 Poisson σ) agrees; disagrees if no cell \
             has ψ < 0 and every ψ error is ≤ 0.1"
        ),
        verdict: if significant >= MIN_ROTATIONAL_CELLS && significant as f64 > chance {
            Verdict::Agrees
        } else if negative == 0 && precise && !finite.is_empty() {
            Verdict::Disagrees
        } else {
            Verdict::Undecided
        },
        evidence: format!(
            "{significant} of {} cells below 0 by 3σ (chance: {expected:.1}, bound {chance:.1}), \
             {negative} with ψ < 0",
            finite.len()
        ),
    }
}

/// A silo cell inside the material: its case, centre, speed |V| and the speed's error (from
/// the errors of V_x and V_y, √(σx² + σy²): an upper bound that stays finite at rest).
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedCell {
    pub case: String,
    pub x: f64,
    pub y: f64,
    pub speed: f64,
    pub error: f64,
}

/// "No stagnant regions": a cell is stagnant when even |V| + 2σ stays below
/// `STAGNANT_FRACTION` of its own case's speed scale — the case's fastest cell (the orifice
/// jet), so each D_o is judged by its own flow; under 1 % of the cells agrees, over 5 %
/// disagrees. The evidence says where the stagnant cells are.
pub fn no_stagnant(cells: &[SpeedCell]) -> Claim {
    let mut scales: Vec<(&str, f64)> = Vec::new();
    for c in cells {
        match scales.iter_mut().find(|s| s.0 == c.case) {
            Some(s) => s.1 = s.1.max(c.speed),
            None => scales.push((&c.case, c.speed)),
        }
    }
    let scale = |case: &str| scales.iter().find(|s| s.0 == case).map_or(0.0, |s| s.1);
    let stagnant: Vec<&SpeedCell> = cells
        .iter()
        .filter(|c| super::stagnant::at_rest(c.speed, c.error, scale(&c.case)))
        .collect();
    let fraction = stagnant.len() as f64 / cells.len().max(1) as f64;
    let mut by_case: Vec<String> = scales
        .iter()
        .filter_map(|(case, _)| {
            let here: Vec<&&SpeedCell> = stagnant.iter().filter(|c| c.case == *case).collect();
            (!here.is_empty()).then(|| {
                let ys: Vec<f64> = here.iter().map(|c| c.y).collect();
                let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                format!("{case} {} at y = {lo:.1}–{hi:.1} d", here.len())
            })
        })
        .collect();
    if by_case.is_empty() {
        by_case.push("none".into());
    }
    Claim {
        id: "silo_no_stagnant",
        claim: "no stagnant regions in the silo (smooth base)",
        criterion: format!(
            "cells of every silo inside the material (φ ≥ half the column's largest, above the \
             base) whose |V| + 2σ is below {}% of their own case's fastest cell: under 1% of the \
             cells agrees, over 5% disagrees",
            100.0 * STAGNANT_FRACTION
        ),
        verdict: if cells.is_empty() {
            Verdict::Undecided
        } else if fraction < 0.01 {
            Verdict::Agrees
        } else if fraction > 0.05 {
            Verdict::Disagrees
        } else {
            Verdict::Undecided
        },
        evidence: format!(
            "{} of {} cells ({:.1}%) stagnant; by case: {}",
            stagnant.len(),
            cells.len(),
            100.0 * fraction,
            by_case.join(", ")
        ),
    }
}

/// "The incline reaches roughly the silo's range of shear rates": the overlap of the two
/// γ̇ ranges (log scale) over their union; at least 1/2 agrees, under 1/5 disagrees.
pub fn shear_ranges(incline: &[f64], silo: &[f64]) -> Claim {
    let range = |v: &[f64]| {
        v.iter()
            .filter(|x| x.is_finite() && **x > 0.0)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(libm::log(*x)), b.max(libm::log(*x)))
            })
    };
    let (a, b) = (range(incline), range(silo));
    let criterion = "overlap of the incline's and the silo's γ̇ ranges (kept cells, log scale) \
                     over their union: ≥ 1/2 agrees, < 1/5 disagrees"
        .to_string();
    let claim = "the incline reaches roughly the silo's range of shear rates";
    if !(a.1 >= a.0 && b.1 >= b.0) {
        return Claim {
            id: "shear_ranges",
            claim,
            criterion,
            verdict: Verdict::Undecided,
            evidence: "no kept cells in one of the geometries".into(),
        };
    }
    let overlap = (a.1.min(b.1) - a.0.max(b.0)).max(0.0);
    let union = a.1.max(b.1) - a.0.min(b.0);
    let ratio = if union > 0.0 { overlap / union } else { 1.0 };
    Claim {
        id: "shear_ranges",
        claim,
        criterion,
        verdict: if ratio >= 0.5 {
            Verdict::Agrees
        } else if ratio < 0.2 {
            Verdict::Disagrees
        } else {
            Verdict::Undecided
        },
        evidence: format!(
            "γ̇ incline {:.3}–{:.3}, silo {:.3}–{:.3}: overlap {:.0}% of the union (log scale)",
            libm::exp(a.0),
            libm::exp(a.1),
            libm::exp(b.0),
            libm::exp(b.1),
            100.0 * ratio
        ),
    }
}

/// Share of a geometry's cells that must be symmetric (|a| + 2σ below the tolerance) for the
/// stress to count as symmetric there, and the share of asymmetric cells (|a| − 2σ above it)
/// that disagrees.
pub const SYMMETRIC_SHARE: f64 = 0.9;
pub const ASYMMETRIC_SHARE: f64 = 0.2;

/// "The stress tensor is symmetric", cell by cell (a mean over cells would let signs cancel):
/// a kept cell is symmetric when |(σxy − σyx)/P| + 2σ < `SYMMETRY_TOLERANCE`, asymmetric when
/// |…| − 2σ exceeds it. At least `SYMMETRIC_SHARE` symmetric cells in every geometry agrees;
/// more than `ASYMMETRIC_SHARE` asymmetric cells in any geometry disagrees.
pub fn symmetric_stress(per_geometry: &[(&str, Vec<(f64, f64)>)]) -> Claim {
    let mut parts = Vec::new();
    let (mut symmetric_everywhere, mut asymmetric_somewhere) = (!per_geometry.is_empty(), false);
    for (name, cells) in per_geometry {
        let finite: Vec<&(f64, f64)> = cells
            .iter()
            .filter(|(v, e)| v.is_finite() && e.is_finite())
            .collect();
        if finite.is_empty() {
            parts.push(format!("{name}: no cells"));
            symmetric_everywhere = false;
            continue;
        }
        let n = finite.len() as f64;
        let symmetric = finite
            .iter()
            .filter(|(v, e)| v.abs() + 2.0 * e < SYMMETRY_TOLERANCE)
            .count();
        let asymmetric = finite
            .iter()
            .filter(|(v, e)| v.abs() - 2.0 * e > SYMMETRY_TOLERANCE)
            .count();
        let largest = finite.iter().map(|(v, _)| v.abs()).fold(0.0, f64::max);
        parts.push(format!(
            "{name}: {symmetric} symmetric, {asymmetric} asymmetric of {} cells (largest |a| \
             {largest:.4})",
            finite.len()
        ));
        symmetric_everywhere &= symmetric as f64 >= SYMMETRIC_SHARE * n;
        asymmetric_somewhere |= asymmetric as f64 > ASYMMETRIC_SHARE * n;
    }
    Claim {
        id: "stress_symmetric",
        claim: "the stress tensor is symmetric (no Cosserat effects)",
        criterion: format!(
            "cell by cell over the kept cells, a = (σxy − σyx)/P: symmetric where |a| + 2σ < \
             {SYMMETRY_TOLERANCE}, asymmetric where |a| − 2σ > {SYMMETRY_TOLERANCE}; ≥ {:.0}% \
             symmetric in every geometry agrees, > {:.0}% asymmetric in any disagrees",
            100.0 * SYMMETRIC_SHARE,
            100.0 * ASYMMETRIC_SHARE
        ),
        verdict: if asymmetric_somewhere {
            Verdict::Disagrees
        } else if symmetric_everywhere {
            Verdict::Agrees
        } else {
            Verdict::Undecided
        },
        evidence: parts.join("; "),
    }
}

/// The intruder case of the paper's figures (19.5°), or the first one.
fn figure_case<'a>(cases: &'a [CaseResult], g: SceneKind, name: &str) -> Option<&'a CaseResult> {
    cases
        .iter()
        .find(|c| c.case.name == name)
        .or_else(|| cases.iter().find(|c| c.case.geometry == g))
}

/// (ψ, error) of every cell of `c` with centre where `inside` holds (the ψ map, unfiltered).
fn psi_cells(c: &CaseResult, inside: impl Fn(f64, f64) -> bool) -> Vec<(f64, f64)> {
    let g = &c.fields.grid;
    let nx = g.nx as usize;
    (0..g.cells())
        .filter(|&k| {
            let (x, y) = g.center((k % nx) as u32, (k / nx) as u32);
            inside(x, y) && c.fields.get(k, F::Rho) > 0.0
        })
        .map(|k| (c.fields.get(k, F::Psi), c.fields.err(k, F::Psi)))
        .collect()
}

/// (ψ, error) of the cells of an intruder case whose centre lies above the intruder's centre
/// and within `INTRUDER_BAND` of its surface (the ψ map, unfiltered: the paper's 5 d boundary
/// filter removes this band from the μ(I) data, not from its Fig. 2 map).
pub fn intruder_band_of(c: &CaseResult) -> Vec<(f64, f64)> {
    let Some(i) = c.spec.geometry.intruder() else {
        return Vec::new();
    };
    let (xc, yc, r) = (i.x, i.height, i.radius);
    psi_cells(c, |x, y| {
        let d = ((x - xc) * (x - xc) + (y - yc) * (y - yc)).sqrt();
        y > yc && d >= r && d <= r + INTRUDER_BAND
    })
}

/// The sectors of the band above the intruder, by the polar angle of a cell centre about the
/// intruder's centre in degrees (0° downstream, along the flow +x; 90° straight above).
pub const SECTORS: [(&str, f64, f64); 3] = [
    ("upstream", 120.0, 180.0),
    ("top", 60.0, 120.0),
    ("downstream", 0.0, 60.0),
];

/// ψ in one sector of the band above the intruder: the mean (error: the mean cell error) and
/// the cells with the lowest and the highest ψ, each with its error.
#[derive(Clone, Debug, PartialEq)]
pub struct Sector {
    pub name: &'static str,
    pub cells: usize,
    pub mean: f64,
    pub error: f64,
    pub lowest: (f64, f64),
    pub highest: (f64, f64),
}

/// The mean ψ of `cells` (error: the mean cell error) and its lowest and highest cells.
pub fn sector_of(name: &'static str, cells: Vec<(f64, f64)>) -> Option<Sector> {
    let finite: Vec<(f64, f64)> = cells
        .into_iter()
        .filter(|(v, e)| v.is_finite() && e.is_finite())
        .collect();
    let (mean, error, n) = mean_of(&finite)?;
    let by = |better: fn(f64, f64) -> bool| {
        finite
            .iter()
            .copied()
            .reduce(|a, b| if better(b.0, a.0) { b } else { a })
            .unwrap_or((f64::NAN, f64::NAN))
    };
    Some(Sector {
        name,
        cells: n,
        mean,
        error,
        lowest: by(|a, b| a < b),
        highest: by(|a, b| a > b),
    })
}

/// The band above the intruder (`intruder_band_of`'s cells) split into `SECTORS`.
pub fn intruder_sectors(c: &CaseResult) -> Vec<Sector> {
    let Some(i) = c.spec.geometry.intruder() else {
        return Vec::new();
    };
    let (xc, yc, r) = (i.x, i.height, i.radius);
    SECTORS
        .iter()
        .filter_map(|&(name, from, to)| {
            let cells = psi_cells(c, |x, y| {
                let d = ((x - xc) * (x - xc) + (y - yc) * (y - yc)).sqrt();
                let angle = libm::atan2(y - yc, x - xc).to_degrees();
                y > yc && d >= r && d <= r + INTRUDER_BAND && angle >= from && angle < to
            });
            sector_of(name, cells)
        })
        .collect()
}

/// The intruder case of the paper's figures' sectors (`intruder_sectors`).
pub fn figure_sectors(cases: &[CaseResult]) -> Vec<Sector> {
    figure_case(cases, SceneKind::Intruder, "intruder-19.5")
        .map(intruder_sectors)
        .unwrap_or_default()
}

/// "The flow just above the intruder is extensional (ψ ≈ 1)": decided on the top sector's mean
/// ψ (above `EXTENSIONAL_PSI` beyond 2σ agrees, below beyond 2σ disagrees); the evidence gives
/// every sector with its extremes, so opposite-sign sectors cannot hide in one band mean.
pub fn extensional_above_intruder(sectors: &[Sector]) -> Claim {
    let criterion = format!(
        "mean ψ of the cells straight above the intruder (polar angle 60–120° about its centre, \
         within {INTRUDER_BAND} d of its surface) above {EXTENSIONAL_PSI} beyond 2σ; upstream \
         (120–180°) and downstream (0–60°) sectors shown beside"
    );
    let words: Vec<String> = sectors
        .iter()
        .map(|s| {
            format!(
                "{}: {:+.3} ± {:.3} over {} cells (lowest {:+.2} ± {:.2}, highest {:+.2} ± {:.2})",
                s.name, s.mean, s.error, s.cells, s.lowest.0, s.lowest.1, s.highest.0, s.highest.1
            )
        })
        .collect();
    let top = sectors.iter().find(|s| s.name == "top");
    Claim {
        id: "intruder_extensional",
        claim: "the flow just above the intruder is extensional (ψ ≈ 1)",
        criterion,
        verdict: match top.map(|t| against(t.mean, t.error, EXTENSIONAL_PSI)) {
            Some(Comparison::Above) => Verdict::Agrees,
            Some(Comparison::Below) => Verdict::Disagrees,
            _ => Verdict::Undecided,
        },
        evidence: if words.is_empty() {
            "no cell above the intruder with a defined ψ".into()
        } else {
            words.join("; ")
        },
    }
}

/// |ψ| a cell may have and still count as simple shear ("ψ ≈ 0").
pub const SHEAR_PSI: f64 = 0.2;
/// Share of the cells that "most of the flow" needs, and the share under which it fails.
pub const MOST: f64 = 0.8;
pub const FEW: f64 = 0.5;

/// (ψ, error) of the kept cells of the paper's intruder case (the rheology region: the paper's
/// filters keep 5 d away from the intruder, the base and the surface).
pub fn intruder_kept_psi(cases: &[CaseResult]) -> Vec<(f64, f64)> {
    let Some(c) = figure_case(cases, SceneKind::Intruder, "intruder-19.5") else {
        return Vec::new();
    };
    (0..c.fields.grid.cells())
        .filter(|&k| c.keep.get(k).copied().unwrap_or(false))
        .map(|k| (c.fields.get(k, F::Psi), c.fields.err(k, F::Psi)))
        .collect()
}

/// "ψ ≈ 0 in most of the intruder flow": the share of kept cells whose |ψ| is within
/// `SHEAR_PSI` of 0 within 2σ (|ψ| − 2σ ≤ `SHEAR_PSI`); at least `MOST` agrees, under `FEW`
/// disagrees. The cells with |ψ| beyond it by 2σ are counted in the evidence.
pub fn shear_elsewhere(cells: &[(f64, f64)]) -> Claim {
    let finite: Vec<&(f64, f64)> = cells
        .iter()
        .filter(|(v, e)| v.is_finite() && e.is_finite())
        .collect();
    let near = finite
        .iter()
        .filter(|(v, e)| v.abs() - 2.0 * e <= SHEAR_PSI)
        .count();
    let share = near as f64 / finite.len().max(1) as f64;
    let mean_abs = finite.iter().map(|(v, _)| v.abs()).sum::<f64>() / finite.len().max(1) as f64;
    Claim {
        id: "intruder_shear_elsewhere",
        claim: "away from the intruder the flow is close to simple shear (ψ ≈ 0 in most of it)",
        criterion: format!(
            "kept cells of intruder 19.5° (≥ 5 d from the intruder, base and surface) with |ψ| \
             within {SHEAR_PSI} of 0 within 2σ: at least {:.0}% agrees, under {:.0}% disagrees",
            100.0 * MOST,
            100.0 * FEW
        ),
        verdict: if finite.is_empty() {
            Verdict::Undecided
        } else if share >= MOST {
            Verdict::Agrees
        } else if share < FEW {
            Verdict::Disagrees
        } else {
            Verdict::Undecided
        },
        evidence: format!(
            "{near} of {} kept cells ({:.0}%) within |ψ| ≤ {SHEAR_PSI} + 2σ; mean |ψ| {mean_abs:.3}",
            finite.len(),
            100.0 * share
        ),
    }
}

/// (|x − centreline|, |ψ|) of the ψ map cells of silo D_o = 20 d, above the base.
pub fn silo_psi_by_offset(cases: &[CaseResult]) -> Vec<(f64, f64)> {
    let Some(c) = figure_case(cases, SceneKind::Silo, "silo-20") else {
        return Vec::new();
    };
    let Some(s) = c.spec.geometry.silo() else {
        return Vec::new();
    };
    let centre = 0.5 * s.width;
    let g = &c.fields.grid;
    let nx = g.nx as usize;
    (0..g.cells())
        .filter_map(|k| {
            let (x, y) = g.center((k % nx) as u32, (k / nx) as u32);
            let psi = c.fields.get(k, F::Psi);
            (y > 0.0 && c.fields.get(k, F::Rho) > 0.0 && psi.is_finite())
                .then(|| ((x - centre).abs(), psi.abs()))
        })
        .collect()
}

/// Pearson's r of the pairs and its error (1 − r²)/√(n − 1); None with fewer than 5 pairs.
pub fn correlation(xy: &[(f64, f64)]) -> Option<(f64, f64)> {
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
    r.is_finite().then(|| (r, (1.0 - r * r) / (n - 1.0).sqrt()))
}

/// "|ψ| decreases away from the silo's centreline": Pearson r of |ψ| with the distance from the
/// centreline over the ψ map of silo D_o = 20 d below zero beyond 2σ agrees, above zero beyond
/// 2σ disagrees.
pub fn psi_falls_from_centreline(pairs: &[(f64, f64)]) -> Claim {
    let c = correlation(pairs);
    Claim {
        id: "silo_psi_centreline",
        claim: "in the silo |ψ| decreases with distance from the centreline",
        criterion: "Pearson r of |ψ| with |x − centreline| over the cells of silo D_o = 20 d: \
                    below 0 beyond 2σ agrees, above 0 beyond 2σ disagrees (σ = (1 − r²)/√(n − 1))"
            .into(),
        verdict: match c.map(|(r, e)| against(r, e, 0.0)) {
            Some(Comparison::Below) => Verdict::Agrees,
            Some(Comparison::Above) => Verdict::Disagrees,
            _ => Verdict::Undecided,
        },
        evidence: match c {
            Some((r, e)) => format!("r = {r:.3} ± {e:.3} over {} cells", pairs.len()),
            None => format!("only {} cells with a defined ψ", pairs.len()),
        },
    }
}

/// (ψ, error) of every cell of the ψ maps of the paper's figures (silo D_o = 20 d and intruder
/// 19.5°), inside the material.
pub fn psi_maps(cases: &[CaseResult]) -> Vec<(f64, f64)> {
    let mut out = silo_all(cases);
    if let Some(c) = figure_case(cases, SceneKind::Intruder, "intruder-19.5") {
        out.extend(psi_cells(c, |_, y| y > 0.0));
    }
    out
}

/// How far beyond simple shear ψ must reach to count as "rotational" or "extensional" in the
/// claim that ψ spans both (±1 exactly is pure rotation and pure extension, which a cell average
/// of a real flow does not reach).
pub const PSI_REACH: f64 = 0.5;

/// "ψ spans from pure rotation to pure extension": at least `MIN_ROTATIONAL_CELLS` cells below
/// −`PSI_REACH` beyond 2σ and as many above +`PSI_REACH` (a single cell is no region) agrees;
/// no cell able to reach one of them within 2σ disagrees.
pub fn psi_spans(cells: &[(f64, f64)]) -> Claim {
    let finite: Vec<&(f64, f64)> = cells
        .iter()
        .filter(|(v, e)| v.is_finite() && e.is_finite())
        .collect();
    let rotational = finite
        .iter()
        .filter(|(v, e)| v + 2.0 * e < -PSI_REACH)
        .count();
    let extensional = finite
        .iter()
        .filter(|(v, e)| v - 2.0 * e > PSI_REACH)
        .count();
    let could_rotate = finite.iter().any(|(v, e)| v - 2.0 * e < -PSI_REACH);
    let could_extend = finite.iter().any(|(v, e)| v + 2.0 * e > PSI_REACH);
    let lowest = finite.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
    let highest = finite.iter().map(|c| c.0).fold(f64::NEG_INFINITY, f64::max);
    Claim {
        id: "psi_spans",
        claim: "ψ spans the flow types from rotational to extensional",
        criterion: format!(
            "over the ψ maps of silo D_o = 20 d and intruder 19.5°: at least \
             {MIN_ROTATIONAL_CELLS} cells below −{PSI_REACH} and as many above +{PSI_REACH}, each \
             beyond 2σ, agrees; no cell that reaches one of them within 2σ disagrees"
        ),
        verdict: if finite.is_empty() {
            Verdict::Undecided
        } else if rotational >= MIN_ROTATIONAL_CELLS && extensional >= MIN_ROTATIONAL_CELLS {
            Verdict::Agrees
        } else if !could_rotate || !could_extend {
            Verdict::Disagrees
        } else {
            Verdict::Undecided
        },
        evidence: format!(
            "{} cells: ψ from {lowest:.2} to {highest:.2}; {rotational} below −{PSI_REACH} and \
             {extensional} above +{PSI_REACH} beyond 2σ",
            finite.len()
        ),
    }
}

pub fn silo_exit(cases: &[CaseResult]) -> Vec<(f64, f64)> {
    let Some(c) = figure_case(cases, SceneKind::Silo, "silo-20") else {
        return Vec::new();
    };
    let Some(s) = c.spec.geometry.silo() else {
        return Vec::new();
    };
    let centre = 0.5 * s.width;
    psi_cells(c, |x, y| {
        (x - centre).abs() <= EXIT_HALF_WIDTH && (0.0..=EXIT_HEIGHT).contains(&y)
    })
}

pub fn silo_all(cases: &[CaseResult]) -> Vec<(f64, f64)> {
    figure_case(cases, SceneKind::Silo, "silo-20")
        .map(|c| psi_cells(c, |_, y| y > 0.0))
        .unwrap_or_default()
}

/// The silo cells inside the material: above the base, φ at least half the column's largest.
pub fn silo_speeds(cases: &[CaseResult]) -> Vec<SpeedCell> {
    cases
        .iter()
        .filter(|c| c.case.geometry == SceneKind::Silo)
        .flat_map(|c| {
            super::stagnant::speed_cells(&c.fields, &c.spec)
                .into_iter()
                .map(|s| SpeedCell {
                    case: c.case.name.clone(),
                    x: s.x,
                    y: s.y,
                    speed: s.speed,
                    error: s.error,
                })
        })
        .collect()
}

pub fn gamma_dots(cases: &[CaseResult], g: SceneKind) -> Vec<f64> {
    cases
        .iter()
        .filter(|c| c.case.geometry == g && c.steady_blocks > 0)
        .flat_map(|c| c.points.iter().map(|p| p.gamma_dot))
        .collect()
}

pub fn asymmetries(cases: &[CaseResult], g: SceneKind) -> Vec<(f64, f64)> {
    cases
        .iter()
        .filter(|c| c.case.geometry == g)
        .flat_map(|c| {
            c.points
                .iter()
                .map(|p: &CellPoint| (p.asymmetry.value, p.asymmetry.error))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(v: f64, e: f64, n: usize) -> Vec<(f64, f64)> {
        (0..n).map(|k| (v + 0.001 * (k % 3) as f64, e)).collect()
    }

    #[test]
    fn claim_extensional_band_agrees_disagrees_and_cannot_decide() {
        let v = |c: &[(f64, f64)]| extensional("x", "x", "a band", c).verdict;
        assert_eq!(v(&cells(0.9, 0.05, 8)), Verdict::Agrees);
        assert_eq!(v(&cells(-0.2, 0.05, 8)), Verdict::Disagrees);
        assert_eq!(v(&cells(0.55, 0.2, 8)), Verdict::Undecided);
        assert_eq!(v(&[]), Verdict::Undecided);
    }

    fn sector(name: &'static str, mean: f64, error: f64) -> Sector {
        Sector {
            name,
            cells: 10,
            mean,
            error,
            lowest: (mean - 0.1, error),
            highest: (mean + 0.1, error),
        }
    }

    #[test]
    fn claim_extensional_above_the_intruder_reads_the_top_sector() {
        let v = |top: f64| {
            extensional_above_intruder(&[
                sector("upstream", 0.9, 0.02),
                sector("top", top, 0.02),
                sector("downstream", 0.9, 0.02),
            ])
        };
        // Extensional flanks do not make an extensional top (a band mean would agree here).
        let claim = v(-0.17);
        assert_eq!(claim.verdict, Verdict::Disagrees);
        assert!(
            claim.evidence.contains("top: -0.170 ± 0.020"),
            "{}",
            claim.evidence
        );
        assert_eq!(v(0.8).verdict, Verdict::Agrees);
        assert_eq!(v(0.5).verdict, Verdict::Undecided);
        assert_eq!(extensional_above_intruder(&[]).verdict, Verdict::Undecided);
    }

    #[test]
    fn claim_psi_falls_from_the_centreline_by_the_sign_of_r() {
        let line = |slope: f64| -> Vec<(f64, f64)> {
            (0..200)
                .map(|k| {
                    let x = k as f64 * 0.1;
                    let noise = (((k * 7919) % 101) as f64 / 101.0 - 0.5) * 0.1;
                    (x, (0.5 + slope * x + noise).abs())
                })
                .collect()
        };
        assert_eq!(
            psi_falls_from_centreline(&line(-0.02)).verdict,
            Verdict::Agrees
        );
        assert_eq!(
            psi_falls_from_centreline(&line(0.02)).verdict,
            Verdict::Disagrees
        );
        assert_eq!(
            psi_falls_from_centreline(&line(0.0)[..6]).verdict,
            Verdict::Undecided
        );
        assert_eq!(psi_falls_from_centreline(&[]).verdict, Verdict::Undecided);
    }

    #[test]
    fn claim_psi_spans_needs_both_ends_beyond_their_error() {
        let mut both = cells(0.0, 0.05, 50);
        both.extend(cells(-0.8, 0.05, 3));
        both.extend(cells(0.9, 0.05, 3));
        assert_eq!(psi_spans(&both).verdict, Verdict::Agrees);
        let mut one = cells(0.0, 0.05, 50);
        one.extend(cells(0.9, 0.05, 3));
        assert_eq!(psi_spans(&one).verdict, Verdict::Disagrees);
        let mut vague = cells(0.0, 0.05, 50);
        vague.extend(cells(-0.5, 0.2, 3));
        vague.extend(cells(0.9, 0.05, 3));
        assert_eq!(psi_spans(&vague).verdict, Verdict::Undecided);
        assert_eq!(psi_spans(&[]).verdict, Verdict::Undecided);
    }

    #[test]
    fn claim_shear_elsewhere_counts_cells_near_simple_shear() {
        assert_eq!(
            shear_elsewhere(&cells(0.05, 0.02, 100)).verdict,
            Verdict::Agrees
        );
        assert_eq!(
            shear_elsewhere(&cells(0.6, 0.05, 100)).verdict,
            Verdict::Disagrees
        );
        let mut mixed = cells(0.05, 0.02, 60);
        mixed.extend(cells(0.6, 0.05, 40));
        assert_eq!(shear_elsewhere(&mixed).verdict, Verdict::Undecided);
        // Far from 0 but not known to be (large errors): counts as near.
        assert_eq!(
            shear_elsewhere(&cells(0.5, 0.2, 100)).verdict,
            Verdict::Agrees
        );
        assert_eq!(shear_elsewhere(&[]).verdict, Verdict::Undecided);
    }

    #[test]
    fn claim_rotational_regions_needs_significant_negative_cells() {
        let mut c = cells(0.3, 0.02, 20);
        assert_eq!(rotational_regions(&c).verdict, Verdict::Disagrees);
        c.extend(cells(-0.4, 0.05, 4));
        assert_eq!(rotational_regions(&c).verdict, Verdict::Agrees);
        let vague = cells(-0.05, 0.2, 10);
        assert_eq!(rotational_regions(&vague).verdict, Verdict::Undecided);
        // Over 3000 cells, 5 below 0 by 3σ is what chance gives (4.1 expected): undecided.
        let mut many = cells(0.3, 0.05, 3000);
        many.extend(cells(-0.2, 0.05, 5));
        assert_eq!(rotational_regions(&many).verdict, Verdict::Undecided);
        many.extend(cells(-0.2, 0.05, 20));
        assert_eq!(rotational_regions(&many).verdict, Verdict::Agrees);
        // 2σ is not enough any more: −0.15 ± 0.06 is 2.5σ below 0.
        let mut two_sigma = cells(0.3, 0.02, 20);
        two_sigma.extend(cells(-0.15, 0.06, 4));
        assert_eq!(rotational_regions(&two_sigma).verdict, Verdict::Undecided);
    }

    #[test]
    fn claim_no_stagnant_counts_cells_slower_than_one_percent_of_their_case() {
        let cell = |case: &str, speed: f64, error: f64| SpeedCell {
            case: case.into(),
            x: 0.0,
            y: 1.0,
            speed,
            error,
        };
        let flowing: Vec<SpeedCell> = (1..=200)
            .map(|k| cell("a", 1.0 + k as f64 * 0.1, 0.01))
            .collect();
        assert_eq!(no_stagnant(&flowing).verdict, Verdict::Agrees);
        let mut dead = flowing.clone();
        dead.extend(std::iter::repeat_n(cell("a", 0.001, 0.001), 30));
        let claim = no_stagnant(&dead);
        assert_eq!(claim.verdict, Verdict::Disagrees);
        assert!(
            claim.evidence.contains("a 30 at y = 1.0–1.0 d"),
            "{}",
            claim.evidence
        );
        let mut some = flowing.clone();
        some.extend(std::iter::repeat_n(cell("a", 0.001, 0.001), 5));
        assert_eq!(no_stagnant(&some).verdict, Verdict::Undecided);
        // Slow but not known to be slow (at rest within 2σ of 1 % of the jet): not stagnant.
        let mut unsure = flowing.clone();
        unsure.extend(std::iter::repeat_n(cell("a", 0.001, 0.2), 30));
        assert_eq!(no_stagnant(&unsure).verdict, Verdict::Agrees);
        // Each case by its own scale: a slow case's cells are not stagnant against a fast one's.
        let mut two = flowing;
        two.extend((1..=200).map(|k| cell("slow", 0.01 + k as f64 * 0.001, 0.0001)));
        assert_eq!(no_stagnant(&two).verdict, Verdict::Agrees);
    }

    #[test]
    fn claim_shear_ranges_overlap_on_a_log_scale() {
        let same = shear_ranges(&[0.1, 0.5], &[0.12, 0.6]).verdict;
        assert_eq!(same, Verdict::Agrees);
        let apart = shear_ranges(&[0.01, 0.02], &[0.5, 2.0]).verdict;
        assert_eq!(apart, Verdict::Disagrees);
        let partly = shear_ranges(&[0.1, 1.0], &[0.4, 4.0]).verdict;
        assert_eq!(partly, Verdict::Undecided);
        assert_eq!(shear_ranges(&[], &[1.0]).verdict, Verdict::Undecided);
    }

    #[test]
    fn claim_symmetric_stress_per_geometry() {
        let sym = vec![
            ("a", cells(0.001, 0.001, 10)),
            ("b", cells(-0.002, 0.001, 10)),
        ];
        assert_eq!(symmetric_stress(&sym).verdict, Verdict::Agrees);
        let skew = vec![
            ("a", cells(0.001, 0.001, 10)),
            ("b", cells(0.05, 0.002, 10)),
        ];
        assert_eq!(symmetric_stress(&skew).verdict, Verdict::Disagrees);
        let vague = vec![("a", cells(0.008, 0.01, 10))];
        assert_eq!(symmetric_stress(&vague).verdict, Verdict::Undecided);
        // Opposite signs cancel in a mean, not cell by cell.
        let mut signed = cells(0.05, 0.002, 10);
        signed.extend(cells(-0.05, 0.002, 10));
        let cancelling = vec![("a", signed)];
        assert_eq!(symmetric_stress(&cancelling).verdict, Verdict::Disagrees);
    }
}
