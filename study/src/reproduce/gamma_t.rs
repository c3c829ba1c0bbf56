//! The incline-only verdicts at each γ_t of a shipped calibration scan (`grains study
//! calibrate`, docs/calibration.md): the scans keep per-angle bulk values (calibrate-runs.csv)
//! and the μ(I) fit of the steady angles (calibrate.json), not fields, so the claims that read
//! only the incline's bulk values and its fit can be decided at every γ_t — the steady window,
//! the momentum balance over the angles that are steady, and μ(I) describing the incline data —
//! with the same criteria as the reproduction's (`claims`).

use super::claims::{bulk_incline, law_quality, steady_window, InclineCase};
use super::verdict::{Claim, Verdict};
use crate::rheology::FitResult;
use grains::validation::flow::Estimate;

/// One run of a scan: (γ_t, θ) and what calibrate-runs.csv records of it.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanRun {
    pub gamma_t: f64,
    pub theta: f64,
    pub steady: bool,
    pub kept_bands: usize,
    pub mu: Estimate,
    pub stress_ratio: Estimate,
}

/// The rows of a calibrate-runs.csv (columns found by their header names).
pub fn parse_runs(csv: &str) -> Result<Vec<ScanRun>, String> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().ok_or("empty file")?.split(',').collect();
    let column = |name: &str| {
        head.iter()
            .position(|h| *h == name)
            .ok_or(format!("no column '{name}'"))
    };
    let idx = [
        "gamma_t",
        "theta",
        "steady",
        "kept_bands",
        "mu",
        "mu_err",
        "stress_ratio",
        "stress_ratio_err",
    ]
    .map(column);
    let idx: Vec<usize> = idx.into_iter().collect::<Result<_, _>>()?;
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            let num = |k: usize| -> Result<f64, String> {
                let s = cells.get(idx[k]).copied().unwrap_or("");
                s.parse::<f64>()
                    .map_err(|_| format!("'{s}' in column '{}' is not a number", head[idx[k]]))
            };
            Ok(ScanRun {
                gamma_t: num(0)?,
                theta: num(1)?,
                steady: cells.get(idx[2]) == Some(&"true"),
                kept_bands: num(3)? as usize,
                mu: Estimate {
                    value: num(4)?,
                    error: num(5)?,
                },
                stress_ratio: Estimate {
                    value: num(6)?,
                    error: num(7)?,
                },
            })
        })
        .collect()
}

/// The incline-only verdicts at one γ_t.
#[derive(Clone, Debug)]
pub struct GammaTVerdicts {
    pub gamma_t: f64,
    pub steady_window: Claim,
    /// Over the steady angles only (None where none is steady).
    pub bulk_incline: Option<Claim>,
    /// μ(I) describes the incline data (the fit over the steady angles; None without one).
    pub mu_of_i: Option<Verdict>,
}

fn incline_case(r: &ScanRun) -> InclineCase {
    InclineCase {
        name: format!("incline-{}", r.theta),
        theta: r.theta,
        blocks: 1,
        steady_blocks: usize::from(r.steady),
        kept_cells: r.kept_bands,
        stress_ratio: r.stress_ratio,
        mu: r.mu,
        drift: None,
    }
}

/// The verdicts at `gamma_t` from its runs and its scan's fit.
pub fn verdicts_at(gamma_t: f64, runs: &[ScanRun], fit: Option<&FitResult>) -> GammaTVerdicts {
    let here: Vec<InclineCase> = runs
        .iter()
        .filter(|r| r.gamma_t == gamma_t)
        .map(incline_case)
        .collect();
    let steady: Vec<InclineCase> = here
        .iter()
        .filter(|c| c.steady_blocks == c.blocks)
        .cloned()
        .collect();
    GammaTVerdicts {
        gamma_t,
        steady_window: steady_window(&here),
        bulk_incline: (!steady.is_empty()).then(|| bulk_incline(&steady)),
        mu_of_i: fit.map(|f| law_quality(f, &f.errors)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RUNS: &str = "gamma_t,theta,steady,steady_in_time,momentum_balanced,steady_at,end_time,final_mean_vx,windows_averaged,kept_bands,mu,mu_err,phi,phi_err,inertial,inertial_err,stress_ratio,stress_ratio_err,tan_theta,fault
30,13.5,true,true,true,499.9,649.9,5.40,6,21,0.2446,0.0047,0.8249,0.0011,0.0291,0.0014,0.2402,0.0020,0.2401,
30,19.5,true,true,true,699.9,849.9,8.39,6,21,0.3649,0.0046,0.8198,0.0009,0.0452,0.0015,0.3540,0.0030,0.3541,
300,13.5,false,false,true,,2500,51.5,3,26,0.2789,0.0229,0.7210,0.0018,0.2222,0.0061,0.2779,0.0276,0.2401,
300,19.5,true,true,true,699.9,849.9,8.39,6,21,0.3649,0.0046,0.8198,0.0009,0.0452,0.0015,0.3800,0.0030,0.3541,
";

    #[test]
    fn the_runs_parse_by_their_column_names() {
        let runs = parse_runs(RUNS).unwrap();
        assert_eq!(runs.len(), 4);
        assert_eq!(
            (runs[2].gamma_t, runs[2].theta, runs[2].steady),
            (300.0, 13.5, false)
        );
        assert_eq!(runs[0].kept_bands, 21);
        assert_eq!(runs[3].stress_ratio.value, 0.38);
        let err = parse_runs("gamma_t,theta\n1,2\n").unwrap_err();
        assert!(err.contains("no column 'steady'"), "{err}");
        let bad = RUNS.replace("0.2446", "x");
        assert!(parse_runs(&bad).unwrap_err().contains("column 'mu'"));
    }

    #[test]
    fn each_gamma_t_gets_the_incline_claims_over_its_steady_angles() {
        let runs = parse_runs(RUNS).unwrap();
        let steady = verdicts_at(30.0, &runs, None);
        assert_eq!(steady.steady_window.verdict, Verdict::Calibrated);
        assert_eq!(
            steady.bulk_incline.map(|c| c.verdict),
            Some(Verdict::Agrees)
        );
        assert_eq!(steady.mu_of_i, None);
        // 13.5° not steady: the window fails; the balance reads 19.5° alone, which is 7 % off.
        let partial = verdicts_at(300.0, &runs, None);
        assert_eq!(partial.steady_window.verdict, Verdict::Disagrees);
        let bulk = partial.bulk_incline.unwrap();
        assert_eq!(bulk.verdict, Verdict::Disagrees);
        assert!(!bulk.evidence.contains("13.5°"), "{}", bulk.evidence);
        let none = verdicts_at(1000.0, &runs, None);
        assert_eq!(none.steady_window.verdict, Verdict::Undecided);
        assert!(none.bulk_incline.is_none());
    }
}
