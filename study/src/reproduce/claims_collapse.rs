//! The claims decided by the collapse statistic (`collapse`): φ(I) and f(φ) collapse across the
//! geometries, the silo's μ(I) across orifice sizes, and the comparisons "f against I collapses
//! better than against φ" and "f collapses better than μ(I)". Each is decided under the
//! statistic's `RULE` and re-decided under every `ALTERNATIVE_RULES`: a verdict that an
//! alternative reverses is undecided, and the evidence gives the range over the rules.

use super::analysis::{CaseResult, CellPoint};
use super::collapse::{
    against, below_bar, collapse, describe, tighter, Axes, Collapse, Comparison, ALTERNATIVE_RULES,
    MIN_BINS, RULE,
};
use super::verdict::{Claim, Verdict};
use grains::scene::SceneKind;

/// Bars on the excess X (ln units: a relative departure between the groups' curves).
/// φ: 1 % — φ moves only 0.77–0.82 over the whole range of I, so 1 % is a fifth of its range
/// and would show as separate curves in the paper's Fig. 3b.
pub const PHI_COLLAPSE: f64 = 0.01;
/// f: 10 % — f spans about two decades over the data; "collapses reasonably well" allows a
/// tenth, the size of a symbol on the paper's log axis.
pub const F_COLLAPSE: f64 = 0.10;
/// The silo's μ across D_o: 5 % — μ moves about 70 % (in ln) over the silo's I range; a
/// twentieth of that is the scatter the paper shows as collapsed in its Fig. 3a.
pub const SILO_MU_COLLAPSE: f64 = 0.05;
/// The smallest departure of a group from the common f(φ) that the paper's Fig. 4 shows as
/// "seen": 2 %, a fifth of the 10 % within which f still "collapses reasonably well".
pub const DEPARTURE_SEEN: f64 = 0.02;
/// The paper's "smaller orifice sizes": the two smallest of its five, D_o = 10 and 15 d.
pub const SMALL_ORIFICES: [&str; 2] = ["silo-10", "silo-15"];

/// One collapse under the main rule and each alternative.
#[derive(Clone, Debug)]
pub struct RuledCollapse {
    pub main: Option<Collapse>,
    pub alternatives: Vec<Option<Collapse>>,
}

/// The collapses the claims read, from the cases and each delete-one-block sample of them.
#[derive(Clone, Debug)]
pub struct Collapses {
    pub mu_i: RuledCollapse,
    pub phi_i: RuledCollapse,
    pub f_phi: RuledCollapse,
    pub f_i: RuledCollapse,
    /// μ(I) across the silo's orifice sizes.
    pub silo_mu: RuledCollapse,
    /// f(φ) below the median φ of every kept cell: the small orifices against all other cells.
    pub small_orifices: RuledCollapse,
    /// That median φ, and the small orifices' cells below it.
    pub low_phi: f64,
    pub small_low_cells: usize,
    /// The group names of the geometry collapses and of the silo's.
    pub geometry_names: Vec<String>,
    pub silo_names: Vec<String>,
}

fn steady_points(cases: &[CaseResult], keep: impl Fn(&CaseResult) -> bool) -> Vec<&CellPoint> {
    cases
        .iter()
        .filter(|c| c.steady_blocks > 0 && keep(c))
        .flat_map(|c| c.points.iter())
        .collect()
}

const GEOMETRIES: [SceneKind; 3] = [SceneKind::Incline, SceneKind::Intruder, SceneKind::Silo];

/// The steady cells of each geometry.
fn by_geometry(cases: &[CaseResult]) -> Vec<Vec<&CellPoint>> {
    GEOMETRIES
        .iter()
        .map(|g| steady_points(cases, |c| c.case.geometry == *g))
        .collect()
}

/// The steady cells of each named case.
fn by_name<'a>(cases: &'a [CaseResult], names: &[String]) -> Vec<Vec<&'a CellPoint>> {
    names
        .iter()
        .map(|n| steady_points(cases, |c| c.case.name == *n))
        .collect()
}

/// The median φ of the steady kept cells (NaN without any).
fn median_phi(cases: &[CaseResult]) -> f64 {
    let mut phis: Vec<f64> = steady_points(cases, |_| true)
        .iter()
        .map(|p| p.phi.value)
        .filter(|v| v.is_finite())
        .collect();
    phis.sort_by(f64::total_cmp);
    phis.get(phis.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The small orifices' cells below `phi` and every other case's cells below it.
fn small_and_rest(cases: &[CaseResult], phi: f64) -> Vec<Vec<&CellPoint>> {
    let small = |c: &CaseResult| SMALL_ORIFICES.contains(&c.case.name.as_str());
    [
        steady_points(cases, small),
        steady_points(cases, |c| !small(c)),
    ]
    .into_iter()
    .map(|g| g.into_iter().filter(|p| p.phi.value < phi).collect())
    .collect()
}

fn ruled(groups: &[Vec<&CellPoint>], held: &[Vec<Vec<&CellPoint>>], axes: Axes) -> RuledCollapse {
    RuledCollapse {
        main: collapse(groups, held, axes, RULE),
        alternatives: ALTERNATIVE_RULES
            .iter()
            .map(|r| collapse(groups, held, axes, *r))
            .collect(),
    }
}

impl Collapses {
    /// `held_out[k]` holds every case analysed without block k (the same cases in the same
    /// order; at least 3 samples for a floor and an error).
    pub fn of(cases: &[CaseResult], held_out: &[Vec<CaseResult>]) -> Collapses {
        let silo_names: Vec<String> = cases
            .iter()
            .filter(|c| c.case.geometry == SceneKind::Silo)
            .map(|c| c.case.name.clone())
            .collect();
        let groups = by_geometry(cases);
        let held: Vec<Vec<Vec<&CellPoint>>> = held_out.iter().map(|h| by_geometry(h)).collect();
        let silos = by_name(cases, &silo_names);
        let held_silos: Vec<Vec<Vec<&CellPoint>>> =
            held_out.iter().map(|h| by_name(h, &silo_names)).collect();
        let axes =
            |x: fn(&CellPoint) -> f64, y: fn(&CellPoint) -> f64, log_x: bool| Axes { x, y, log_x };
        let mu_i = axes(|p| p.inertial.value, |p| p.mu.value, true);
        let f_phi = axes(|p| p.phi.value, |p| p.fluidity.value, false);
        let low_phi = median_phi(cases);
        let small = small_and_rest(cases, low_phi);
        let held_small: Vec<Vec<Vec<&CellPoint>>> = held_out
            .iter()
            .map(|h| small_and_rest(h, low_phi))
            .collect();
        Collapses {
            small_orifices: ruled(&small, &held_small, f_phi),
            low_phi,
            small_low_cells: small[0].len(),
            mu_i: ruled(&groups, &held, mu_i),
            phi_i: ruled(
                &groups,
                &held,
                axes(|p| p.inertial.value, |p| p.phi.value, true),
            ),
            f_phi: ruled(&groups, &held, f_phi),
            f_i: ruled(
                &groups,
                &held,
                axes(|p| p.inertial.value, |p| p.fluidity.value, true),
            ),
            silo_mu: ruled(&silos, &held_silos, mu_i),
            geometry_names: GEOMETRIES.iter().map(|g| g.name().to_string()).collect(),
            silo_names,
        }
    }
}

impl Collapses {
    /// The same collapses decided under alternative rule `k` alone (`ALTERNATIVE_RULES[k]` as
    /// the main rule, no further alternatives): the robustness table's bin-rule columns.
    pub fn under_rule(&self, k: usize) -> Collapses {
        let one = |r: &RuledCollapse| RuledCollapse {
            main: r.alternatives.get(k).cloned().flatten(),
            alternatives: Vec::new(),
        };
        Collapses {
            mu_i: one(&self.mu_i),
            phi_i: one(&self.phi_i),
            f_phi: one(&self.f_phi),
            f_i: one(&self.f_i),
            silo_mu: one(&self.silo_mu),
            small_orifices: one(&self.small_orifices),
            ..self.clone()
        }
    }
}

/// Every claim the collapse statistic decides, in the report's order.
pub fn collapse_claims(c: &Collapses) -> Vec<Claim> {
    vec![
        silo_collapse(c),
        phi_collapses(c),
        f_of_phi_collapses(c),
        small_orifice_departure(c),
        f_of_i_better_than_phi(c),
        f_better_than_mu(c),
    ]
}

fn verdict_of(c: Comparison) -> Verdict {
    match c {
        Comparison::Below => Verdict::Agrees,
        Comparison::Above => Verdict::Disagrees,
        Comparison::Undecided => Verdict::Undecided,
    }
}

/// The main rule's verdict unless an alternative rule decides the opposite.
fn surviving(main: Verdict, alternatives: &[Verdict]) -> Verdict {
    let reversed = |v: &Verdict| {
        matches!(
            (main, v),
            (Verdict::Agrees, Verdict::Disagrees) | (Verdict::Disagrees, Verdict::Agrees)
        )
    };
    if alternatives.iter().any(reversed) {
        Verdict::Undecided
    } else {
        main
    }
}

fn short(v: Verdict) -> &'static str {
    match v {
        Verdict::Agrees => "agrees",
        Verdict::Disagrees => "disagrees",
        Verdict::Undecided => "undecided",
        Verdict::Calibrated => "calibrated",
    }
}

/// "X over the alternative rules 2.1–3.4 %; verdicts agrees ×5, undecided ×1".
fn rule_range(collapses: &[Option<&Collapse>], verdicts: &[Verdict]) -> String {
    let x: Vec<f64> = collapses.iter().flatten().map(|c| c.excess).collect();
    let range = if x.is_empty() {
        "no collapse".to_string()
    } else {
        let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        format!("X {:.1}–{:.1} %", 100.0 * lo, 100.0 * hi)
    };
    let mut counts: Vec<(&str, usize)> = Vec::new();
    for v in verdicts {
        match counts.iter_mut().find(|c| c.0 == short(*v)) {
            Some(c) => c.1 += 1,
            None => counts.push((short(*v), 1)),
        }
    }
    let counts: Vec<String> = counts.iter().map(|(v, n)| format!("{v} ×{n}")).collect();
    format!(
        "over the {} alternative rules (bins 5/12, ≥ 5/20 cells, degree 2/4): {range}; {}",
        ALTERNATIVE_RULES.len(),
        counts.join(", ")
    )
}

fn absent_groups(c: Option<&Collapse>, names: &[String]) -> String {
    match c {
        Some(c) if !c.absent.is_empty() => format!(
            "; not in any shared bin (fewer than {} cells per bin): {}",
            RULE.min_cells,
            c.absent
                .iter()
                .map(|&g| names.get(g).map_or("?", |n| n.as_str()))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        _ => String::new(),
    }
}

/// The statistic's rule in words, for criteria.
fn rule_words() -> String {
    format!(
        "excess X = √(E² − F²) of the RMS departure E of the groups' mean ln y (per bin, ≥ {} \
         cells a group, {} bins of the shared range) from one common degree-{} curve, above the \
         blocks' noise floor F (delete-one-block jackknife)",
        RULE.min_cells, RULE.bins, RULE.degree
    )
}

/// A collapse against its bar: X below it beyond 2σ agrees, above beyond 2σ disagrees;
/// reversed by an alternative rule, undecided.
pub fn collapse_claim(
    id: &'static str,
    claim: &'static str,
    what: &str,
    c: &RuledCollapse,
    bar: f64,
    names: &[String],
) -> Claim {
    let main = verdict_of(below_bar(c.main.as_ref(), bar));
    let alternatives: Vec<Verdict> = c
        .alternatives
        .iter()
        .map(|a| verdict_of(below_bar(a.as_ref(), bar)))
        .collect();
    let verdict = surviving(main, &alternatives);
    let all: Vec<Option<&Collapse>> = c.alternatives.iter().map(|a| a.as_ref()).collect();
    Claim {
        id,
        claim,
        criterion: format!(
            "{what}: {}, below {:.0} % beyond 2σ agrees, above beyond 2σ disagrees (≥ 3 shared \
             bins); a verdict an alternative bin rule reverses is undecided",
            rule_words(),
            100.0 * bar
        ),
        verdict,
        evidence: format!(
            "{}{}; {}{}",
            describe(c.main.as_ref()),
            absent_groups(c.main.as_ref(), names),
            rule_range(&all, &alternatives),
            if verdict != main {
                format!(" (the main rule alone: {})", short(main))
            } else {
                String::new()
            }
        ),
    }
}

/// "A collapses better than B": X smaller beyond 2σ of the jackknifed difference and, where
/// the y quantities differ (`by_unexplained`), the unexplained fraction U smaller too.
fn tighter_verdict(
    a: &RuledCollapse,
    b: &RuledCollapse,
    by_unexplained: bool,
) -> (Verdict, Vec<Verdict>) {
    let main = verdict_of(tighter(a.main.as_ref(), b.main.as_ref(), by_unexplained));
    let alternatives = a
        .alternatives
        .iter()
        .zip(&b.alternatives)
        .map(|(x, y)| verdict_of(tighter(x.as_ref(), y.as_ref(), by_unexplained)))
        .collect();
    (main, alternatives)
}

pub fn phi_collapses(c: &Collapses) -> Claim {
    collapse_claim(
        "phi_collapses",
        "φ(I) collapses onto one curve for all geometries",
        "ln φ against ln I across the geometries",
        &c.phi_i,
        PHI_COLLAPSE,
        &c.geometry_names,
    )
}

pub fn f_of_phi_collapses(c: &Collapses) -> Claim {
    collapse_claim(
        "f_of_phi_collapses",
        "f = 1/(μT) against φ collapses reasonably well for all geometries",
        "ln f against φ across the geometries",
        &c.f_phi,
        F_COLLAPSE,
        &c.geometry_names,
    )
}

pub fn silo_collapse(c: &Collapses) -> Claim {
    collapse_claim(
        "silo_collapse",
        "the silo's μ(I) collapses across orifice sizes",
        "ln μ against ln I across the orifice sizes",
        &c.silo_mu,
        SILO_MU_COLLAPSE,
        &c.silo_names,
    )
}

/// A departure "seen" and "minor": X above `DEPARTURE_SEEN` beyond 2σ and below `F_COLLAPSE`
/// beyond 2σ agrees; X below `DEPARTURE_SEEN` beyond 2σ (none to see) or above `F_COLLAPSE`
/// beyond 2σ (not minor) disagrees.
fn minor_departure(c: Option<&Collapse>) -> Verdict {
    let Some(c) = c.filter(|c| c.bins >= MIN_BINS) else {
        return Verdict::Undecided;
    };
    let seen = against(c.excess, c.error, DEPARTURE_SEEN);
    let minor = against(c.excess, c.error, F_COLLAPSE);
    if seen == Comparison::Above && minor == Comparison::Below {
        Verdict::Agrees
    } else if seen == Comparison::Below || minor == Comparison::Above {
        Verdict::Disagrees
    } else {
        Verdict::Undecided
    }
}

/// "A minor departure is seen for smaller orifice sizes at low φ" (the paper's Fig. 4): below
/// the median φ of every kept cell, the collapse of the small orifices' f(φ) against every
/// other cell's.
pub fn small_orifice_departure(c: &Collapses) -> Claim {
    let r = &c.small_orifices;
    let main = minor_departure(r.main.as_ref());
    let alternatives: Vec<Verdict> = r
        .alternatives
        .iter()
        .map(|a| minor_departure(a.as_ref()))
        .collect();
    let verdict = surviving(main, &alternatives);
    let all: Vec<Option<&Collapse>> = r.alternatives.iter().map(|a| a.as_ref()).collect();
    let names = [SMALL_ORIFICES.join(" and "), "every other case".to_string()];
    Claim {
        id: "small_orifice_departure",
        claim: "f(φ) of the smaller orifices departs slightly from the others' at low φ",
        criterion: format!(
            "ln f against φ below the median φ of every kept cell, {} against every other case: \
         {}, above {:.0} % beyond 2σ (a departure to see) and below {:.0} % beyond 2σ (minor) \
         agrees; below {:.0} % or above {:.0} % beyond 2σ disagrees (≥ {MIN_BINS} shared \
         bins); a verdict an alternative bin rule reverses is undecided",
            SMALL_ORIFICES.join(" and "),
            rule_words(),
            100.0 * DEPARTURE_SEEN,
            100.0 * F_COLLAPSE,
            100.0 * DEPARTURE_SEEN,
            100.0 * F_COLLAPSE
        ),
        verdict,
        evidence: format!(
            "{} cells of {} below φ = {:.3}; {}{}; {}",
            c.small_low_cells,
            SMALL_ORIFICES.join(" and "),
            c.low_phi,
            describe(r.main.as_ref()),
            absent_groups(r.main.as_ref(), &names),
            rule_range(&all, &alternatives)
        ),
    }
}

pub fn f_of_i_better_than_phi(c: &Collapses) -> Claim {
    let (main, alternatives) = tighter_verdict(&c.f_i, &c.f_phi, false);
    let verdict = surviving(main, &alternatives);
    Claim {
        id: "f_of_i_better",
        claim: "the collapse of f against I appears better than against φ",
        criterion: format!(
            "{} of ln f against ln I smaller than against φ beyond 2σ of the difference \
             (jackknifed over the same blocks; larger beyond 2σ disagrees); a verdict an \
             alternative bin rule reverses is undecided",
            rule_words()
        ),
        verdict,
        evidence: format!(
            "f vs I: {}; f vs φ: {}; alternative rules: {}",
            describe(c.f_i.main.as_ref()),
            describe(c.f_phi.main.as_ref()),
            alternatives
                .iter()
                .map(|v| short(*v))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The conclusion's "the scaled granular fluidity yields a better collapse" names neither φ
/// nor I: it agrees if f against either collapses better than μ(I) — in X and in the
/// unexplained fraction U, since ln f spans a wider range than ln μ — and disagrees if f
/// against both collapses worse in both.
pub fn f_better_than_mu(c: &Collapses) -> Claim {
    let (phi, phi_alt) = tighter_verdict(&c.f_phi, &c.mu_i, true);
    let (i, i_alt) = tighter_verdict(&c.f_i, &c.mu_i, true);
    let either = |a: Verdict, b: Verdict| {
        if a == Verdict::Agrees || b == Verdict::Agrees {
            Verdict::Agrees
        } else if a == Verdict::Disagrees && b == Verdict::Disagrees {
            Verdict::Disagrees
        } else {
            Verdict::Undecided
        }
    };
    let main = either(phi, i);
    let alternatives: Vec<Verdict> = phi_alt
        .iter()
        .zip(&i_alt)
        .map(|(a, b)| either(*a, *b))
        .collect();
    let verdict = surviving(main, &alternatives);
    Claim {
        id: "f_better_than_mu",
        claim: "the scaled granular fluidity yields a better collapse than μ(I) (conclusion)",
        criterion: format!(
            "{} and the unexplained fraction U of ln f (against φ or against ln I) both smaller \
             than those of ln μ against ln I beyond 2σ of the jackknifed differences; f worse \
             against both, in both, disagrees; a verdict an alternative bin rule reverses is \
             undecided",
            rule_words()
        ),
        verdict,
        evidence: format!(
            "f vs φ: {}; f vs I: {}; μ vs I: {}; alternative rules: {}",
            describe(c.f_phi.main.as_ref()),
            describe(c.f_i.main.as_ref()),
            describe(c.mu_i.main.as_ref()),
            alternatives
                .iter()
                .map(|v| short(*v))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The slope df/dφ of a straight line through the cells with φ in [lo, hi) (weighted by f's
/// errors; its error scaled by √χ²_red, a lower bound: neighbouring cells are correlated).
fn slope(cells: &[&CellPoint], lo: f64, hi: f64) -> Option<(f64, f64, usize)> {
    let rows: Vec<([f64; 2], f64, f64)> = cells
        .iter()
        .filter(|p| p.phi.value >= lo && p.phi.value < hi && p.fluidity.value.is_finite())
        .map(|p| {
            let sigma = if p.fluidity.error > 0.0 {
                p.fluidity.error
            } else {
                1.0
            };
            ([1.0, p.phi.value], p.fluidity.value, sigma)
        })
        .collect();
    let fit = crate::rheology::linear::fit_linear(&rows).ok()?;
    Some((fit.values[1], fit.errors[1], rows.len()))
}

/// "f(φ) is nearly constant at low φ and falls nearly linearly at high φ": over every geometry's
/// kept cells, split at the median φ, the high half's slope df/dφ below 0 beyond 2σ and the
/// low half's |slope| under half of it beyond 2σ of their difference agrees; a high half that
/// does not fall (slope above 0 beyond 2σ), or a low half steeper than half the high half's
/// slope beyond 2σ (not nearly constant), disagrees.
pub fn f_of_phi_shape(cells: &[&CellPoint]) -> Claim {
    let mut phis: Vec<f64> = cells
        .iter()
        .map(|p| p.phi.value)
        .filter(|v| v.is_finite())
        .collect();
    phis.sort_by(f64::total_cmp);
    let criterion = "over the kept cells of every geometry split at the median φ: the high \
                     half's df/dφ below 0 beyond 2σ and the low half's |df/dφ| under half of \
                     it beyond 2σ agrees; a high half that does not fall, or a low half steeper \
                     than half of it, beyond 2σ disagrees (errors of the fits, correlated cells: \
                     lower bounds)"
        .to_string();
    let claim = "f(φ) is nearly constant at low φ and decreases nearly linearly at high φ";
    let halves = (phis.len() >= 10).then(|| {
        let (lo, mid, hi) = (phis[0], phis[phis.len() / 2], phis[phis.len() - 1] + 1e-12);
        (slope(cells, lo, mid), slope(cells, mid, hi))
    });
    let Some((Some(low), Some(high))) = halves else {
        return Claim {
            id: "f_of_phi_shape",
            claim,
            criterion,
            verdict: Verdict::Undecided,
            evidence: format!("{} cells: too few for two slopes", phis.len()),
        };
    };
    let falls = against(high.0, high.1, 0.0);
    let flatter = against(
        low.0.abs() - 0.5 * high.0.abs(),
        (low.1 * low.1 + 0.25 * high.1 * high.1).sqrt(),
        0.0,
    );
    Claim {
        id: "f_of_phi_shape",
        claim,
        criterion,
        verdict: if falls == Comparison::Below && flatter == Comparison::Below {
            Verdict::Agrees
        } else if falls == Comparison::Above || flatter == Comparison::Above {
            Verdict::Disagrees
        } else {
            Verdict::Undecided
        },
        evidence: format!(
            "df/dφ = {:+.1} ± {:.1} over {} cells below φ = {:.3}, {:+.1} ± {:.1} over {} above",
            low.0,
            low.1,
            low.2,
            phis[phis.len() / 2],
            high.0,
            high.1,
            high.2
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::collapse::CollapseRule;

    /// A collapse with excess `x` ± `error` and unexplained fraction `u`, its 10
    /// delete-one-block samples at ± error/3 (jackknife error √(9/10 · 10 (e/3)²) ≈ e) in a
    /// sign pattern drawn from `x`, so that two collapses' samples are not in step.
    fn fake(x: f64, error: f64, u: f64, rule: CollapseRule) -> Option<Collapse> {
        let seed = (x * 1e4) as u64;
        let samples = |v: f64| -> Vec<f64> {
            (0..10u64)
                .map(|k| {
                    let bit = (seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15))
                        .wrapping_mul(0xBF58_476D_1CE4_E5B9)
                        >> 63;
                    v + if bit == 0 { error / 3.0 } else { -error / 3.0 }
                })
                .collect()
        };
        Some(Collapse {
            rule,
            effect: x,
            floor: 0.0,
            excess: x,
            error,
            unexplained: u,
            unexplained_error: error,
            bins: 8,
            cells: 400,
            absent: Vec::new(),
            excess_samples: samples(x),
            unexplained_samples: samples(u),
        })
    }

    fn ruled(x: f64, error: f64, u: f64, alternative_x: f64) -> RuledCollapse {
        RuledCollapse {
            main: fake(x, error, u, RULE),
            alternatives: ALTERNATIVE_RULES
                .iter()
                .map(|r| fake(alternative_x, error, u, *r))
                .collect(),
        }
    }

    fn names() -> Vec<String> {
        vec!["incline".into(), "intruder".into(), "silo".into()]
    }

    #[test]
    fn a_collapse_claim_agrees_disagrees_and_cannot_decide() {
        let v = |c: RuledCollapse| collapse_claim("t", "t", "ln y", &c, 0.05, &names()).verdict;
        assert_eq!(v(ruled(0.01, 0.005, 0.01, 0.012)), Verdict::Agrees);
        assert_eq!(v(ruled(0.15, 0.01, 0.2, 0.14)), Verdict::Disagrees);
        assert_eq!(v(ruled(0.05, 0.01, 0.1, 0.05)), Verdict::Undecided);
        // Reversed by the bin rule: the main rule agrees, the alternatives disagree.
        let turned = ruled(0.01, 0.005, 0.01, 0.15);
        let claim = collapse_claim("t", "t", "ln y", &turned, 0.05, &names());
        assert_eq!(claim.verdict, Verdict::Undecided);
        assert!(
            claim.evidence.contains("the main rule alone: agrees"),
            "{}",
            claim.evidence
        );
        assert!(
            claim.evidence.contains("X 15.0–15.0 %"),
            "{}",
            claim.evidence
        );
        // No shared bin: undecided.
        let none = RuledCollapse {
            main: None,
            alternatives: vec![None; ALTERNATIVE_RULES.len()],
        };
        assert_eq!(v(none), Verdict::Undecided);
    }

    /// Collapses a test does not read.
    fn unused() -> Collapses {
        let zero = || ruled(0.0, 0.001, 0.0, 0.0);
        Collapses {
            mu_i: zero(),
            phi_i: zero(),
            f_phi: zero(),
            f_i: zero(),
            silo_mu: zero(),
            small_orifices: zero(),
            low_phi: 0.8,
            small_low_cells: 0,
            geometry_names: names(),
            silo_names: Vec::new(),
        }
    }

    #[test]
    fn a_small_orifice_departure_is_seen_and_minor() {
        let v = |x: f64, error: f64, alternative: f64| {
            small_orifice_departure(&Collapses {
                small_orifices: ruled(x, error, 0.1, alternative),
                ..unused()
            })
            .verdict
        };
        assert_eq!(v(0.05, 0.005, 0.05), Verdict::Agrees);
        // None to see (on the others' curve within 2 %), or more than minor.
        assert_eq!(v(0.005, 0.004, 0.005), Verdict::Disagrees);
        assert_eq!(v(0.25, 0.02, 0.25), Verdict::Disagrees);
        // Within 2σ of the 2 % bar.
        assert_eq!(v(0.025, 0.005, 0.025), Verdict::Undecided);
        // An alternative rule finds none: reversed, undecided.
        assert_eq!(v(0.05, 0.005, 0.005), Verdict::Undecided);
        let none = RuledCollapse {
            main: None,
            alternatives: vec![None; ALTERNATIVE_RULES.len()],
        };
        let claim = small_orifice_departure(&Collapses {
            small_orifices: none,
            ..unused()
        });
        assert_eq!(claim.verdict, Verdict::Undecided);
    }

    #[test]
    fn f_better_than_mu_needs_both_the_excess_and_the_unexplained_fraction() {
        let collapses = |f_phi: RuledCollapse, f_i: RuledCollapse, mu_i: RuledCollapse| Collapses {
            mu_i,
            phi_i: ruled(0.0, 0.001, 0.0, 0.0),
            f_phi,
            f_i,
            silo_mu: ruled(0.0, 0.001, 0.0, 0.0),
            ..unused()
        };
        let v = |c: Collapses| f_better_than_mu(&c).verdict;
        // f tighter in X and in U against φ: agrees.
        assert_eq!(
            v(collapses(
                ruled(0.02, 0.005, 0.01, 0.02),
                ruled(0.2, 0.005, 0.5, 0.2),
                ruled(0.08, 0.005, 0.3, 0.08)
            )),
            Verdict::Agrees
        );
        // f wider in both against both: disagrees.
        assert_eq!(
            v(collapses(
                ruled(0.2, 0.005, 0.5, 0.2),
                ruled(0.2, 0.005, 0.5, 0.2),
                ruled(0.08, 0.005, 0.3, 0.08)
            )),
            Verdict::Disagrees
        );
        // f's X larger but its U smaller (ln f spans a wider range): undecided.
        assert_eq!(
            v(collapses(
                ruled(0.15, 0.005, 0.05, 0.15),
                ruled(0.15, 0.005, 0.05, 0.15),
                ruled(0.08, 0.005, 0.3, 0.08)
            )),
            Verdict::Undecided
        );
    }

    #[test]
    fn f_of_i_better_than_phi_compares_the_excess() {
        let c = |f_i: f64, f_phi: f64| Collapses {
            mu_i: ruled(0.0, 0.001, 0.0, 0.0),
            phi_i: ruled(0.0, 0.001, 0.0, 0.0),
            f_phi: ruled(f_phi, 0.005, 0.1, f_phi),
            f_i: ruled(f_i, 0.005, 0.1, f_i),
            silo_mu: ruled(0.0, 0.001, 0.0, 0.0),
            ..unused()
        };
        assert_eq!(
            f_of_i_better_than_phi(&c(0.02, 0.1)).verdict,
            Verdict::Agrees
        );
        assert_eq!(
            f_of_i_better_than_phi(&c(0.1, 0.02)).verdict,
            Verdict::Disagrees
        );
        assert_eq!(
            f_of_i_better_than_phi(&c(0.05, 0.051)).verdict,
            Verdict::Undecided
        );
    }

    #[test]
    fn the_shape_of_f_of_phi_needs_a_flat_low_half_and_a_falling_high_half() {
        let cells = |f: fn(f64) -> f64| -> Vec<CellPoint> {
            (0..200)
                .map(|k| {
                    let phi = 0.77 + 0.06 * k as f64 / 199.0;
                    let jitter = 0.01 * (((k * 7919) % 101) as f64 / 101.0 - 0.5);
                    let e = |value: f64, error: f64| grains::validation::flow::Estimate {
                        value,
                        error,
                    };
                    CellPoint {
                        x: 0.0,
                        y: 0.0,
                        inertial: e(0.1, 0.001),
                        mu: e(0.3, 0.003),
                        phi: e(phi, 0.001),
                        fluidity: e(f(phi) + jitter, 0.01),
                        psi: 0.0,
                        dilation: 0.0,
                        alpha_deg: 0.0,
                        gamma_dot: 0.1,
                        asymmetry: e(0.0, 0.001),
                    }
                })
                .collect()
        };
        let v = |c: &[CellPoint]| f_of_phi_shape(&c.iter().collect::<Vec<_>>()).verdict;
        // Flat, then falling (the paper's shape).
        let knee = cells(|phi| {
            if phi < 0.8 {
                1.8
            } else {
                1.8 - 40.0 * (phi - 0.8)
            }
        });
        assert_eq!(v(&knee), Verdict::Agrees);
        // Rising at high φ.
        let rising = cells(|phi| 1.0 + 20.0 * (phi - 0.77));
        assert_eq!(v(&rising), Verdict::Disagrees);
        // One straight falling line: the low half as steep as the high.
        let straight = cells(|phi| 3.0 - 30.0 * (phi - 0.77));
        assert_eq!(v(&straight), Verdict::Disagrees);
        assert_eq!(v(&knee[..5]), Verdict::Undecided);
    }

    #[test]
    fn a_verdict_an_alternative_rule_reverses_is_undecided() {
        use Verdict::*;
        assert_eq!(surviving(Agrees, &[Agrees, Undecided]), Agrees);
        assert_eq!(surviving(Agrees, &[Agrees, Disagrees]), Undecided);
        assert_eq!(surviving(Disagrees, &[Agrees]), Undecided);
        assert_eq!(surviving(Undecided, &[Agrees, Agrees]), Undecided);
    }
}
