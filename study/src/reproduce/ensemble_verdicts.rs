//! The quick report's second column: every claim's verdict again from a replica ensemble of
//! the same cases, beside the single runs' verdict, with the numbers of each.
//!
//! Why: a single run's errors are the spread of its adjacent time blocks, which are correlated
//! (and some runs trend over their average), so its 2σ calls are overconfident; an ensemble's
//! errors are the spread between independent replicas, the paper's. Its verdicts are the ones
//! to trust where the two differ.
//!
//! The filters: the ensemble is analysed twice, once with the single runs' own filters (so a
//! changed verdict there has one cause, the replicas) and once with the paper's (its 1.5 % cap on
//! the relative errors of μ, φ, I and f), with the cells each keeps per case: where the cap
//! leaves too few cells, its column says so through its own verdicts, and no gate decides which
//! column counts.

use super::claims::Claim;
use super::findings::{analyse_verdicts, CaseInput, Verdicts};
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

/// An ensemble analysed under the single runs' filters and under the paper's.
pub struct EnsembleFindings {
    /// Under the single runs' filters: what the replicas alone change.
    pub same_filters: Verdicts,
    /// Under the paper's filters (`FilterOptions::PAPER`, its 1.5 % cap).
    pub paper_filters: Verdicts,
    /// Per case (the profile's order): its name, the median relative error over its rheology
    /// region (`median_relative_error`) and the cells kept under each of the two filters.
    pub cases: Vec<EnsembleCase>,
}

/// One case of an analysed ensemble.
#[derive(Clone, Debug, PartialEq)]
pub struct EnsembleCase {
    pub name: String,
    pub median_relative_error: f64,
    pub kept_same_filters: usize,
    pub kept_paper_filters: usize,
}

/// The analysis of an ensemble of the profile's cases (`inputs`: their replica accumulators)
/// under `single_run_filters` (those the single runs beside it were analysed with) and under
/// the paper's.
pub fn analyse_ensemble(
    single_run_filters: FilterOptions,
    inputs: &[CaseInput],
) -> Result<EnsembleFindings, EngineError> {
    // The verdicts alone: the report shows no robustness table, u² split or numerics
    // comparison of the ensemble.
    let same_filters = analyse_verdicts(single_run_filters, inputs)?;
    let paper_filters = analyse_verdicts(FilterOptions::PAPER, inputs)?;
    let cases = same_filters
        .results
        .iter()
        .zip(&paper_filters.results)
        .map(|(a, b)| EnsembleCase {
            name: a.case.name.clone(),
            median_relative_error: median_relative_error(&a.fields, &a.spec),
            kept_same_filters: a.points.len(),
            kept_paper_filters: b.points.len(),
        })
        .collect();
    Ok(EnsembleFindings {
        same_filters,
        paper_filters,
        cases,
    })
}

/// One claim's two verdicts.
#[derive(Clone, Debug, PartialEq)]
pub struct VerdictPair {
    pub id: &'static str,
    pub claim: &'static str,
    pub single: Verdict,
    pub single_evidence: String,
    /// The ensemble's verdict under the single runs' filters; None: no ensemble shipped, or
    /// its analysis has no such claim.
    pub ensemble: Option<(Verdict, String)>,
    /// The ensemble's verdict under the paper's filters (None as for `ensemble`).
    pub ensemble_paper_filters: Option<(Verdict, String)>,
}

impl VerdictPair {
    /// Whether the ensemble's verdict under the single runs' filters differs from theirs: a
    /// change the replicas alone make.
    pub fn changed(&self) -> bool {
        self.ensemble
            .as_ref()
            .is_some_and(|(v, _)| *v != self.single)
    }

    /// Whether the paper's filters turn the ensemble's verdict: a change the filter makes.
    pub fn changed_by_filters(&self) -> bool {
        match (&self.ensemble, &self.ensemble_paper_filters) {
            (Some((a, _)), Some((b, _))) => a != b,
            _ => false,
        }
    }
}

/// Every single-run claim with the ensemble's verdicts on the same claim (by id) under the
/// single runs' filters (`same`) and the paper's (`paper`), in the single runs' order.
pub fn pair_verdicts(
    single: &[Claim],
    same: Option<&[Claim]>,
    paper: Option<&[Claim]>,
) -> Vec<VerdictPair> {
    let find = |set: Option<&[Claim]>, id: &str| {
        set.and_then(|e| e.iter().find(|o| o.id == id))
            .map(|o| (o.verdict, o.evidence.clone()))
    };
    single
        .iter()
        .map(|c| VerdictPair {
            id: c.id,
            claim: c.claim,
            single: c.verdict,
            single_evidence: c.evidence.clone(),
            ensemble: find(same, c.id),
            ensemble_paper_filters: find(paper, c.id),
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
        let capped = [
            claim("silo", Verdict::Undecided, "too few cells"),
            claim("collapse", Verdict::Agrees, "2.5σ"),
        ];
        let pairs = pair_verdicts(&single, Some(&ensemble), Some(&capped));
        assert_eq!(pairs.len(), 3);
        assert_eq!(pairs[0].ensemble, None, "no such claim in the ensemble");
        assert!(!pairs[0].changed() && !pairs[0].changed_by_filters());
        assert_eq!(
            pairs[1].ensemble,
            Some((Verdict::Agrees, "3.1σ".to_string()))
        );
        assert!(pairs[1].changed() && !pairs[1].changed_by_filters());
        assert!(!pairs[2].changed(), "the replicas keep it");
        assert!(pairs[2].changed_by_filters(), "the paper's cap turns it");
        assert_eq!(pairs[2].single_evidence, "3σ");
        let none = pair_verdicts(&single, None, None);
        assert!(none
            .iter()
            .all(|p| p.ensemble.is_none() && !p.changed() && !p.changed_by_filters()));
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
