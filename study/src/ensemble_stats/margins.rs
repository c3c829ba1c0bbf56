//! Equivalence within stated margins, and what a design can detect: two one-sided tests
//! (TOST, Schuirmann 1987) on region means, and the minimum detectable difference of n
//! against n replicas at a level and a power.
//!
//! Why: the region tests (`region_means`, Holm) ask whether two ensembles differ; not
//! rejecting is no evidence that they agree, only that the design could not tell. A claim of
//! equivalence ("the fast numerics answer like the paper's") needs a margin said in advance
//! (e.g. 2 % of bulk v_x, μ and φ) and a test whose conclusion is equivalence: the 90 %
//! confidence interval of the difference inside ±margin (both one-sided tests at 5 %). Over
//! several fields, equivalence of all is an intersection–union test: each at 5 %, no
//! multiplicity correction (Berger 1982). Beside it, the design's minimum detectable
//! difference (two-sided test at α, power 1 − β: (t_{1−α/2} + t_{1−β}) × the difference's
//! standard error) says whether n against n could have seen a difference of the margin, and
//! how many replicas it takes.
//!
//! Every test assumes independent replicas (branches of one mother share its state).

use super::distributions::{t_two_sided_coverage, welch_dof};
use super::region_means::RegionComparison;
use grains::cg::fields::F;

/// The fields the margins are stated on: the bulk flow velocity, μ and φ.
pub const MARGIN_FIELDS: [F; 3] = [F::Vx, F::Mu, F::Phi];

/// The velocity component a scene flows along, whose region mean the margin is stated on:
/// v_y for the silo (its v_x averages to zero by symmetry, so a relative margin on it means
/// nothing), v_x for the layers and the intruder.
pub fn flow_component(spec: &grains::SceneSpec) -> F {
    if spec.kind() == grains::scene::SceneKind::Silo {
        F::Vy
    } else {
        F::Vx
    }
}

/// The relative margin accepted by default: 2 % of the reference ensemble's region mean.
pub const DEFAULT_MARGIN: f64 = 0.02;

/// The level of each one-sided test (the 90 % interval) and of the detection design.
pub const ALPHA: f64 = 0.05;

/// The power the design's minimum detectable difference is computed at.
pub const POWER: f64 = 0.8;

/// The p-quantile of Student's t with `dof` degrees of freedom (p in (0, 1)), by bisection
/// of the two-sided coverage.
pub fn t_quantile(p: f64, dof: f64) -> f64 {
    if p < 0.5 {
        return -t_quantile(1.0 - p, dof);
    }
    // P(T ≤ t) = (1 + coverage(t)) / 2 for t ≥ 0.
    let target = 2.0 * p - 1.0;
    let (mut lo, mut hi) = (0.0, 1.0);
    while t_two_sided_coverage(hi, dof) < target && hi < 1e12 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_two_sided_coverage(mid, dof) < target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// What the margin test concludes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarginVerdict {
    /// The 90 % interval of the difference lies inside ±margin: equivalent.
    Equivalent,
    /// The 90 % interval lies wholly beyond the margin: they differ by more than it.
    BeyondMargin,
    /// The interval straddles the margin: this design cannot decide.
    Undecided,
}

impl MarginVerdict {
    pub fn word(self) -> &'static str {
        match self {
            MarginVerdict::Equivalent => "equivalent",
            MarginVerdict::BeyondMargin => "differs beyond the margin",
            MarginVerdict::Undecided => "cannot decide",
        }
    }
}

/// One field's equivalence test within its margin, and its design's detection limits.
#[derive(Clone, Debug, PartialEq)]
pub struct MarginTest {
    pub name: &'static str,
    /// The margin, relative to the reference (b) and absolute.
    pub relative_margin: f64,
    pub margin: f64,
    /// mean_a − mean_b and its 90 % interval (Welch's degrees of freedom).
    pub difference: f64,
    pub low: f64,
    pub high: f64,
    pub verdict: MarginVerdict,
    /// The design: replicas per side and the minimum detectable difference, relative to the
    /// reference mean, of this design and of twice its replicas (same spreads).
    pub replicas: (usize, usize),
    pub detectable: f64,
    pub detectable_doubled: f64,
}

/// The minimum detectable difference of `n_a` against `n_b` replicas whose values spread by
/// standard deviations `sd_a`, `sd_b`: (t_{1−α/2} + t_{power}) × sqrt(sd_a²/n_a + sd_b²/n_b),
/// Welch's degrees of freedom (infinite: under 2 replicas on a side).
pub fn minimum_detectable_difference(
    (sd_a, n_a): (f64, usize),
    (sd_b, n_b): (f64, usize),
    alpha: f64,
    power: f64,
) -> f64 {
    if n_a < 2 || n_b < 2 {
        return f64::INFINITY;
    }
    let (ea, eb) = (sd_a / libm::sqrt(n_a as f64), sd_b / libm::sqrt(n_b as f64));
    let se = libm::sqrt(ea * ea + eb * eb);
    if se == 0.0 {
        return 0.0;
    }
    let dof = welch_dof(ea, n_a, eb, n_b);
    (t_quantile(1.0 - alpha / 2.0, dof) + t_quantile(power, dof)) * se
}

/// The fewest replicas per side (n against n, up to `max`) whose minimum detectable
/// difference is at most `target`; None if even `max` cannot.
pub fn replicas_to_detect(sd_a: f64, sd_b: f64, target: f64, max: usize) -> Option<usize> {
    (2..=max).find(|&n| minimum_detectable_difference((sd_a, n), (sd_b, n), ALPHA, POWER) <= target)
}

/// The fewest replicas per side (n against n, up to `max`) with which the equivalence test
/// concludes "equivalent" with probability `POWER` when the two truly agree: the 90 %
/// interval's half width plus the spread of the estimate inside the margin,
/// (t_{1−α} + t_{(1+power)/2}) × SE ≤ margin. This, not `replicas_to_detect` (which sizes a
/// test for a difference), is the size of a design meant to show equivalence: at the MDD an
/// equivalence test passes only about three times in four even when nothing differs.
pub fn replicas_to_show_equivalence(
    sd_a: f64,
    sd_b: f64,
    margin: f64,
    max: usize,
) -> Option<usize> {
    (2..=max).find(|&n| {
        let nf = n as f64;
        let (ea, eb) = (sd_a / libm::sqrt(nf), sd_b / libm::sqrt(nf));
        let se = libm::sqrt(ea * ea + eb * eb);
        let dof = welch_dof(ea, n, eb, n);
        (t_quantile(1.0 - ALPHA, dof) + t_quantile(0.5 * (1.0 + POWER), dof)) * se <= margin
    })
}

/// The equivalence test of a region comparison within `relative_margin` of b's mean (b: the
/// reference, e.g. the paper's numerics), with the design's detection limits.
pub fn margin_test(
    row: &RegionComparison,
    replicas: (usize, usize),
    relative_margin: f64,
) -> MarginTest {
    let (n_a, n_b) = replicas;
    let margin = relative_margin * row.mean_b.abs();
    let difference = row.mean_a - row.mean_b;
    let se = libm::sqrt(row.error_a * row.error_a + row.error_b * row.error_b);
    let dof = welch_dof(row.error_a, n_a, row.error_b, n_b);
    let half = t_quantile(1.0 - ALPHA, dof) * se;
    let (low, high) = (difference - half, difference + half);
    let verdict = if !(low.is_finite() && high.is_finite() && margin.is_finite()) {
        MarginVerdict::Undecided
    } else if -margin < low && high < margin {
        MarginVerdict::Equivalent
    } else if low > margin || high < -margin {
        MarginVerdict::BeyondMargin
    } else {
        MarginVerdict::Undecided
    };
    let sd = |e: f64, n: usize| e * libm::sqrt(n as f64);
    let (sd_a, sd_b) = (sd(row.error_a, n_a), sd(row.error_b, n_b));
    let relative = |x: f64| x / row.mean_b.abs();
    MarginTest {
        name: row.name,
        relative_margin,
        margin,
        difference,
        low,
        high,
        verdict,
        replicas,
        detectable: relative(minimum_detectable_difference(
            (sd_a, n_a),
            (sd_b, n_b),
            ALPHA,
            POWER,
        )),
        detectable_doubled: relative(minimum_detectable_difference(
            (sd_a, 2 * n_a),
            (sd_b, 2 * n_b),
            ALPHA,
            POWER,
        )),
    }
}

/// The margin tests of the `MARGIN_FIELDS` among `rows`, the flow velocity taken along `flow`
/// (`flow_component`).
pub fn margin_tests(
    rows: &[RegionComparison],
    replicas: (usize, usize),
    relative_margin: f64,
    flow: F,
) -> Vec<MarginTest> {
    let names: Vec<&str> = MARGIN_FIELDS
        .iter()
        .map(|&f| if matches!(f, F::Vx) { flow } else { f })
        .map(|f| grains::cg::fields::FIELD_NAMES[f as usize])
        .collect();
    rows.iter()
        .filter(|r| names.contains(&r.name))
        .map(|r| margin_test(r, replicas, relative_margin))
        .collect()
}

/// Equivalent in every field (the intersection–union test), and no field undecided.
pub fn all_equivalent(tests: &[MarginTest]) -> bool {
    !tests.is_empty() && tests.iter().all(|t| t.verdict == MarginVerdict::Equivalent)
}

#[cfg(test)]
mod tests {
    use super::super::equivalence::ensemble_of_values;
    use super::super::region_means::compare_region_means;
    use super::*;
    use grains::rng::Rng;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn t_quantiles_are_the_tabulated_ones() {
        // 97.5 %: 2.776 (4 dof), 2.145 (14), 1.960 (∞); 95 %: 1.761 (14); 80 %: 0.868 (14).
        assert!(close(t_quantile(0.975, 4.0), 2.776445, 1e-5));
        assert!(close(t_quantile(0.975, 14.0), 2.144787, 1e-5));
        assert!(close(t_quantile(0.975, 1e7), 1.959964, 1e-5));
        assert!(close(t_quantile(0.95, 14.0), 1.761310, 1e-5));
        assert!(close(t_quantile(0.8, 14.0), 0.868, 5e-4));
        assert!(close(t_quantile(0.2, 14.0), -t_quantile(0.8, 14.0), 1e-12));
    }

    /// 8 replicas per side, one cell, b = 1 + s z and a = 1 + shift + s z with z = ±1 in turn
    /// (sample sd s √(8/7), so each mean's error is s/√7 and the difference's s √(2/7)).
    fn test_of(shift: f64, s: f64) -> MarginTest {
        let z: Vec<f64> = (0..8)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let side =
            |shift: f64| -> Vec<Vec<f64>> { z.iter().map(|z| vec![1.0 + shift + s * z]).collect() };
        let (a, b) = (side(shift), side(0.0));
        let rows = compare_region_means(
            &ensemble_of_values(1, &refs(&a)),
            &ensemble_of_values(1, &refs(&b)),
            &[true],
        );
        let tests = margin_tests(&rows, (8, 8), DEFAULT_MARGIN, F::Vx);
        assert_eq!(
            tests.iter().map(|t| t.name).collect::<Vec<_>>(),
            ["phi", "vx", "mu"],
            "the margin fields, in the region rows' order"
        );
        let silo = margin_tests(&rows, (8, 8), DEFAULT_MARGIN, F::Vy);
        assert_eq!(
            silo.iter().map(|t| t.name).collect::<Vec<_>>(),
            ["phi", "vy", "mu"],
            "a silo's margin is on its discharge velocity"
        );
        tests[0].clone()
    }

    #[test]
    fn the_silo_flows_along_y_and_the_layers_along_x() {
        let flow = |kind: &str| flow_component(&grains::SceneSpec::builtin(kind).unwrap());
        assert!(matches!(flow("silo"), F::Vy));
        assert!(matches!(flow("incline"), F::Vx) && matches!(flow("intruder"), F::Vx));
    }

    #[test]
    fn equivalent_different_and_undecidable_designs_are_told_apart() {
        // 0.5 % apart with 1 % spreads: the 90 % interval (−0.44 %, 1.44 %) is inside ±2 %.
        let t = test_of(0.005, 0.01);
        assert_eq!(t.verdict, MarginVerdict::Equivalent, "{t:?}");
        let half = 1.761310 * 0.01 * libm::sqrt(2.0 / 7.0);
        assert!(close(t.low, 0.005 - half, 1e-5) && close(t.high, 0.005 + half, 1e-5));
        // 5 % apart: the whole interval beyond the margin.
        let t = test_of(0.05, 0.01);
        assert_eq!(t.verdict, MarginVerdict::BeyondMargin, "{t:?}");
        // Equal means with 3 % spreads: the interval ±2.8 % straddles the margin: this design
        // cannot show equivalence, and could not have detected 2 % (its MDD is 4.8 %);
        // doubling the replicas still cannot (3.3 %).
        let t = test_of(0.0, 0.03);
        assert_eq!(t.verdict, MarginVerdict::Undecided, "{t:?}");
        let se = 0.03 * libm::sqrt(2.0 / 7.0);
        let mdd = (t_quantile(0.975, 14.0) + t_quantile(0.8, 14.0)) * se;
        assert!(
            close(t.detectable, mdd, 1e-9),
            "{} against {mdd}",
            t.detectable
        );
        assert!((0.047..0.049).contains(&t.detectable), "{}", t.detectable);
        assert!(
            (0.032..0.034).contains(&t.detectable_doubled),
            "{}",
            t.detectable_doubled
        );
        assert!(!all_equivalent(&[t, test_of(0.005, 0.01)]));
        assert!(all_equivalent(&[test_of(0.005, 0.01)]));
    }

    fn refs(r: &[Vec<f64>]) -> Vec<&[f64]> {
        r.iter().map(Vec::as_slice).collect()
    }

    fn normal(rng: &mut Rng) -> f64 {
        (0..12).map(|_| rng.uniform()).sum::<f64>() - 6.0
    }

    /// The minimum detectable difference is what it says: 8 against 8 replicas of sd 1 whose
    /// means lie that far apart are told apart by Welch's t at 5 % in 80 % of draws (2000
    /// draws: binomial sd 0.9 %), and a design twice smaller in difference in far fewer.
    #[test]
    fn a_difference_of_the_mdd_is_detected_at_the_stated_power() {
        let mdd = minimum_detectable_difference((1.0, 8), (1.0, 8), ALPHA, POWER);
        let mut rng = Rng::new(35, 0);
        let detected = |shift: f64, rng: &mut Rng| {
            let draws = 2000;
            let hits = (0..draws)
                .filter(|_| {
                    let a: Vec<f64> = (0..8).map(|_| shift + normal(rng)).collect();
                    let b: Vec<f64> = (0..8).map(|_| normal(rng)).collect();
                    let (ma, ea) = grains::stats::mean_and_standard_error(&a);
                    let (mb, eb) = grains::stats::mean_and_standard_error(&b);
                    let se = libm::sqrt(ea * ea + eb * eb);
                    let t = (ma - mb).abs() / se;
                    1.0 - t_two_sided_coverage(t, welch_dof(ea, 8, eb, 8)) < ALPHA
                })
                .count();
            hits as f64 / draws as f64
        };
        let power = detected(mdd, &mut rng);
        assert!(
            (0.77..0.83).contains(&power),
            "power {power} at the MDD {mdd}"
        );
        assert!(detected(0.5 * mdd, &mut rng) < 0.4);
        // The replicas it takes to detect a difference of 0.5 sd: about 64 per side.
        let n = replicas_to_detect(1.0, 1.0, 0.5, 500).unwrap();
        assert!((60..70).contains(&n), "{n}");
        assert_eq!(replicas_to_detect(1.0, 1.0, 0.01, 50), None);
    }

    /// A design sized by `replicas_to_show_equivalence` concludes "equivalent" in about 80 %
    /// of draws when the two ensembles truly agree (2000 draws), more than one sized by the
    /// MDD alone, which passes about three times in four.
    #[test]
    fn an_equivalence_design_shows_equivalence_at_the_stated_power() {
        let margin = 1.0;
        let n = replicas_to_show_equivalence(1.0, 1.0, margin, 500).unwrap();
        let by_mdd = replicas_to_detect(1.0, 1.0, margin, 500).unwrap();
        assert!(n > by_mdd, "{n} against {by_mdd}");
        let mut rng = Rng::new(36, 0);
        let mut passes = |n: usize| {
            let draws = 2000;
            (0..draws)
                .filter(|_| {
                    let a: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
                    let b: Vec<f64> = (0..n).map(|_| normal(&mut rng)).collect();
                    let (ma, ea) = grains::stats::mean_and_standard_error(&a);
                    let (mb, eb) = grains::stats::mean_and_standard_error(&b);
                    let se = libm::sqrt(ea * ea + eb * eb);
                    let half = t_quantile(1.0 - ALPHA, welch_dof(ea, n, eb, n)) * se;
                    (ma - mb).abs() + half < margin
                })
                .count() as f64
                / draws as f64
        };
        let power = passes(n);
        assert!((0.77..0.85).contains(&power), "power {power} at n = {n}");
        assert!(passes(by_mdd) < power, "the MDD's design passes less often");
    }
}
