//! The quick report's second column: every claim's verdict again from a replica ensemble of
//! the same cases, beside the single runs' verdict, with the numbers of each.
//!
//! Why: a single run's errors are the spread of its adjacent time blocks, which are correlated
//! (and some runs trend over their average), so its 2σ calls are overconfident; an ensemble's
//! errors are the spread between independent replicas, the paper's. Its verdicts are the ones
//! to trust where the two differ.
//!
//! The filters: an ensemble whose replicas reach the paper's 1.5 % relative errors (in every
//! case, the median over its rheology region of the largest relative error of μ, φ, I and f)
//! is filtered as the paper filters; one that does not keeps the profile's cap, and says so.

use super::analysis::CaseResult;
use super::claims::Claim;
use super::findings::{analyse_input, analyse_with, CaseInput, Findings};
use super::verdict::Verdict;
use grains::cg::fields::{Fields, F};
use grains::cg::filters::{rheology_region, FilterOptions};
use grains::error::EngineError;
use grains::scene::SceneSpec;

/// The median over the rheology region of each cell's largest relative error of μ, φ, I and f
/// (the quantities the paper's cap filters on); infinite where a cell lacks one of them, NaN
/// for a region without cells.
pub fn median_relative_error(fields: &Fields, spec: &SceneSpec) -> f64 {
    let region = rheology_region(fields, spec);
    let mut worst: Vec<f64> = (0..fields.grid.cells())
        .filter(|&c| region[c])
        .map(|c| {
            [F::Mu, F::Phi, F::Inertial, F::Fluidity]
                .iter()
                .map(|&f| (fields.err(c, f) / fields.get(c, f)).abs())
                .map(|r| if r.is_finite() { r } else { f64::INFINITY })
                .fold(0.0, f64::max)
        })
        .collect();
    if worst.is_empty() {
        return f64::NAN;
    }
    worst.sort_by(f64::total_cmp);
    worst[worst.len() / 2]
}

/// The filters an ensemble is analysed with, and why: the paper's where every case's median
/// relative error reaches the paper's cap, else `profile` (the single runs' filters).
pub fn ensemble_filters(profile: FilterOptions, results: &[CaseResult]) -> (FilterOptions, String) {
    let cap = FilterOptions::PAPER
        .max_relative_error
        .expect("the paper caps errors");
    let medians: Vec<(&str, f64)> = results
        .iter()
        .map(|r| {
            (
                r.case.name.as_str(),
                median_relative_error(&r.fields, &r.spec),
            )
        })
        .collect();
    let short: Vec<String> = medians
        .iter()
        .filter(|(_, m)| m.is_nan() || *m > cap)
        .map(|(name, m)| format!("{name} {:.1} %", 100.0 * m))
        .collect();
    if !results.is_empty() && short.is_empty() {
        let why = format!(
            "the paper's filters (relative errors ≤ {:.1} %): every case's median relative \
             error reaches it",
            100.0 * cap
        );
        return (FilterOptions::PAPER, why);
    }
    let why = format!(
        "the single runs' filters (relative errors ≤ {}): median relative errors above the \
         paper's {:.1} % in {}",
        profile
            .max_relative_error
            .map_or("uncapped".to_string(), |c| format!("{:.1} %", 100.0 * c)),
        100.0 * cap,
        if short.is_empty() {
            "every case (none analysed)".to_string()
        } else {
            short.join(", ")
        }
    );
    (profile, why)
}

/// The analysis of an ensemble of the profile's cases (`inputs`: their replica accumulators),
/// under `ensemble_filters`, with the reason for its filters.
pub fn analyse_ensemble(
    profile_filters: FilterOptions,
    inputs: &[CaseInput],
) -> Result<(Findings, String), EngineError> {
    let first: Vec<CaseResult> = inputs
        .iter()
        .map(|i| analyse_input(i, &profile_filters))
        .collect::<Result<_, _>>()?;
    let (filters, why) = ensemble_filters(profile_filters, &first);
    Ok((analyse_with(filters, inputs, &[])?, why))
}

/// One claim's two verdicts.
#[derive(Clone, Debug, PartialEq)]
pub struct VerdictPair {
    pub id: &'static str,
    pub claim: &'static str,
    pub single: Verdict,
    pub single_evidence: String,
    /// None: no ensemble shipped, or the ensemble's analysis has no such claim.
    pub ensemble: Option<(Verdict, String)>,
}

impl VerdictPair {
    /// Whether the ensemble's verdict differs from the single runs'.
    pub fn changed(&self) -> bool {
        self.ensemble
            .as_ref()
            .is_some_and(|(v, _)| *v != self.single)
    }
}

/// Every single-run claim with the ensemble's verdict on the same claim (by id), in the
/// single runs' order.
pub fn pair_verdicts(single: &[Claim], ensemble: Option<&[Claim]>) -> Vec<VerdictPair> {
    single
        .iter()
        .map(|c| VerdictPair {
            id: c.id,
            claim: c.claim,
            single: c.verdict,
            single_evidence: c.evidence.clone(),
            ensemble: ensemble
                .and_then(|e| e.iter().find(|o| o.id == c.id))
                .map(|o| (o.verdict, o.evidence.clone())),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains::cg::fields::NF;
    use grains::cg::grid::CgGrid;

    fn claim(id: &'static str, verdict: Verdict, evidence: &str) -> Claim {
        Claim {
            id,
            claim: "a claim",
            criterion: String::new(),
            verdict,
            evidence: evidence.into(),
        }
    }

    #[test]
    fn each_claim_gets_the_ensembles_verdict_on_the_same_claim() {
        let single = [
            claim("mu_of_i", Verdict::Agrees, "μ_s = 0.26 ± 0.01"),
            claim("collapse", Verdict::Undecided, "1.2σ"),
            claim("silo", Verdict::Disagrees, "3σ"),
        ];
        let ensemble = [
            claim("silo", Verdict::Disagrees, "5σ"),
            claim("collapse", Verdict::Agrees, "3.1σ"),
        ];
        let pairs = pair_verdicts(&single, Some(&ensemble));
        assert_eq!(pairs.len(), 3);
        assert_eq!(pairs[0].ensemble, None, "no such claim in the ensemble");
        assert!(!pairs[0].changed());
        assert_eq!(
            pairs[1].ensemble,
            Some((Verdict::Agrees, "3.1σ".to_string()))
        );
        assert!(pairs[1].changed());
        assert!(!pairs[2].changed());
        assert_eq!(pairs[2].single_evidence, "3σ");
        let none = pair_verdicts(&single, None);
        assert!(none.iter().all(|p| p.ensemble.is_none() && !p.changed()));
    }

    /// A box of `ny` 1 d rows, 30 d wide, full of grains, with every μ, φ, I and f at relative
    /// error `rel` (one cell: `worst`).
    fn box_fields(rel: f64, worst: f64) -> (Fields, SceneSpec) {
        let spec = SceneSpec::builtin("incline").unwrap();
        let grid = CgGrid {
            period: spec.domain().length,
            nx: 1,
            y0: 0.0,
            ny: 60,
            dy: 1.0,
        };
        let cells = grid.cells();
        let mut value = vec![1.0; cells * NF];
        let mut error = vec![rel; cells * NF];
        for f in [F::Mu, F::Phi, F::Inertial, F::Fluidity] {
            error[20 * NF + f as usize] = worst;
        }
        value
            .iter_mut()
            .skip(F::Rho as usize)
            .step_by(NF)
            .for_each(|v| *v = 1.0);
        let fields = Fields {
            grid,
            samples: 1,
            blocks: 20,
            value,
            error,
            finite_blocks: vec![20; cells * NF],
        };
        (fields, spec)
    }

    #[test]
    fn the_median_relative_error_is_over_the_region_and_ignores_one_bad_cell() {
        let (fields, spec) = box_fields(0.01, 0.5);
        assert_eq!(median_relative_error(&fields, &spec), 0.01);
        let (fields, spec) = box_fields(0.03, 0.0);
        assert_eq!(median_relative_error(&fields, &spec), 0.03);
    }
}
