//! Weighted nonlinear least squares (Levenberg–Marquardt) of the paper's two laws:
//!   μ(I) = μ_s + (μ_m − μ_s) / (1 + I₀/I)        (Jop, Forterre & Pouliquen 2006)
//!   φ(I) = φ_m − b Iⁿ                            (Hatano 2007)
//! Residuals are weighted by the effective variance σ² = σ_y² + (dy/dx)² σ_x² (the error in I
//! matters where the curve is steep): a first fit on σ_y gives the slope at each point, a second
//! fit uses the effective errors. Parameter standard errors are sqrt(diag((JᵀJ)⁻¹) · χ²_red),
//! i.e. scaled by the reduced chi-square (the convention of scipy's curve_fit with
//! absolute_sigma = False); they treat the cells as independent, which neighbouring cells of
//! one run are not (the reproduction's jackknife over blocks measures that).

use grains::error::EngineError;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{storage::Owned, Dyn, OMatrix, OVector, Vector3, U3};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub sigma: f64,
    /// Error of x (0: exact).
    pub sigma_x: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitResult {
    pub model: String,
    pub names: Vec<String>,
    pub values: Vec<f64>,
    pub errors: Vec<f64>,
    pub chi2_reduced: f64,
    pub points: usize,
}

impl FitResult {
    /// The fitted law at `x` (NaN for a model this module does not define).
    pub fn value_at(&self, x: f64) -> f64 {
        let model: Model = match self.model.as_str() {
            MU_OF_I => mu_model,
            PHI_OF_I => phi_model,
            _ => return f64::NAN,
        };
        let p = Vector3::new(self.values[0], self.values[1], self.values[2]);
        model(x, &p).0
    }
}

const MU_OF_I: &str = "mu(I)";
const PHI_OF_I: &str = "phi(I)";

/// A 3-parameter model: value and gradient with respect to the parameters.
type Model = fn(f64, &Vector3<f64>) -> (f64, [f64; 3]);

fn mu_model(i: f64, p: &Vector3<f64>) -> (f64, [f64; 3]) {
    let (ms, mm, i0) = (p[0], p[1], p[2]);
    let s = i / (i + i0);
    (
        ms + (mm - ms) * s,
        [1.0 - s, s, -(mm - ms) * i / ((i + i0) * (i + i0))],
    )
}

fn phi_model(i: f64, p: &Vector3<f64>) -> (f64, [f64; 3]) {
    let (pm, b, n) = (p[0], p[1], p[2]);
    let power = libm::pow(i, n);
    (pm - b * power, [1.0, -power, -b * power * libm::log(i)])
}

struct Problem<'a> {
    points: &'a [Point],
    model: Model,
    p: Vector3<f64>,
}

impl LeastSquaresProblem<f64, Dyn, U3> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, U3>;
    type ParameterStorage = Owned<f64, U3>;

    fn set_params(&mut self, x: &Vector3<f64>) {
        self.p = *x;
    }

    fn params(&self) -> Vector3<f64> {
        self.p
    }

    fn residuals(&self) -> Option<OVector<f64, Dyn>> {
        Some(OVector::<f64, Dyn>::from_iterator(
            self.points.len(),
            self.points
                .iter()
                .map(|q| (q.y - (self.model)(q.x, &self.p).0) / q.sigma),
        ))
    }

    fn jacobian(&self) -> Option<OMatrix<f64, Dyn, U3>> {
        let mut j = OMatrix::<f64, Dyn, U3>::zeros(self.points.len());
        for (r, q) in self.points.iter().enumerate() {
            let (_, g) = (self.model)(q.x, &self.p);
            for c in 0..3 {
                j[(r, c)] = -g[c] / q.sigma;
            }
        }
        Some(j)
    }
}

/// Physical range of each parameter: a fit that ends outside it has not found the law.
type Ranges = [(f64, f64); 3];

fn fit(
    points: &[Point],
    model: Model,
    start: Vector3<f64>,
    name: &str,
    names: [&str; 3],
    ranges: Ranges,
) -> Result<FitResult, EngineError> {
    let usable: Vec<Point> = points
        .iter()
        .copied()
        .filter(|p| {
            p.x.is_finite() && p.x > 0.0 && p.y.is_finite() && p.sigma.is_finite() && p.sigma > 0.0
        })
        .collect();
    if usable.len() < 4 {
        return Err(EngineError::input(
            &format!("{name} fit points"),
            usable.len(),
            "at least 4 cells with finite I > 0, value and error (loosen the filters or average longer)",
        ));
    }
    let solve = |pts: &[Point], start: Vector3<f64>| -> Result<Vector3<f64>, EngineError> {
        let (problem, report) = LevenbergMarquardt::new()
            .with_patience(2000)
            .minimize(Problem {
                points: pts,
                model,
                p: start,
            });
        if !report.termination.was_successful() {
            return Err(EngineError::Analysis(format!(
                "{name} fit did not converge ({:?}): the points do not constrain the model (one \
                 flow condition only?) — fit several cases together",
                report.termination
            )));
        }
        Ok(problem.p)
    };
    let first = solve(&usable, start)?;
    // Effective variance from the first fit's slope at each point.
    let effective: Vec<Point> = usable
        .iter()
        .map(|q| {
            if !(q.sigma_x.is_finite() && q.sigma_x > 0.0) {
                return *q;
            }
            let h = 1e-6 * q.x;
            let slope = (model(q.x + h, &first).0 - model(q.x - h, &first).0) / (2.0 * h);
            let extra = slope * q.sigma_x;
            Point {
                sigma: (q.sigma * q.sigma + extra * extra).sqrt(),
                ..*q
            }
        })
        .collect();
    let usable = effective;
    let p = solve(&usable, first)?;
    let problem = Problem {
        points: &usable,
        model,
        p,
    };
    let jac = problem.jacobian().expect("jacobian");
    let r = problem.residuals().expect("residuals");
    let dof = (usable.len() - 3).max(1) as f64;
    let chi2_red = r.norm_squared() / dof;
    let cov = (jac.transpose() * &jac).try_inverse().ok_or_else(|| {
        EngineError::Analysis(format!("{name} fit is degenerate (singular normal matrix)"))
    })?;
    let result = FitResult {
        model: name.to_string(),
        names: names.iter().map(|s| s.to_string()).collect(),
        values: problem.p.iter().copied().collect(),
        errors: (0..3).map(|k| (cov[(k, k)] * chi2_red).sqrt()).collect(),
        chi2_reduced: chi2_red,
        points: usable.len(),
    };
    // A converged minimum can still leave a parameter undetermined (e.g. φ(I) over a narrow
    // range of I: the exponent runs to 0 while φ_m and b diverge together). Say so.
    if let Some(k) = (0..3).find(|&k| {
        let v = result.values[k];
        !(result.errors[k].is_finite()
            && result.errors[k] < v.abs()
            && v > ranges[k].0
            && v < ranges[k].1)
    }) {
        return Err(EngineError::Analysis(format!(
            "{name} fit leaves {} undetermined or unphysical ({} ± {}): the data span too little \
             of the curve — fit several cases together",
            names[k], result.values[k], result.errors[k]
        )));
    }
    Ok(result)
}

/// Fits μ(I) to points (x = I, y = μ, sigma = error of μ).
pub fn fit_mu_of_i(points: &[Point]) -> Result<FitResult, EngineError> {
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let mut xs: Vec<f64> = points
        .iter()
        .map(|p| p.x)
        .filter(|x| x.is_finite())
        .collect();
    xs.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    let median = xs.get(xs.len() / 2).copied().unwrap_or(0.1);
    fit(
        points,
        mu_model,
        Vector3::new(lo, hi + 0.1, median.max(1e-3)),
        MU_OF_I,
        ["mu_s", "mu_m", "I0"],
        [(0.0, 5.0), (0.0, 5.0), (0.0, 100.0)],
    )
}

/// Fits φ(I) to points (x = I, y = φ, sigma = error of φ).
pub fn fit_phi_of_i(points: &[Point]) -> Result<FitResult, EngineError> {
    let hi = points.iter().fold(f64::NEG_INFINITY, |a, p| a.max(p.y));
    fit(
        points,
        phi_model,
        Vector3::new(hi + 0.01, 0.3, 1.0),
        PHI_OF_I,
        ["phi_m", "b", "n"],
        [(0.0, 1.0), (0.0, 100.0), (0.05, 10.0)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic(model: Model, p: Vector3<f64>, noise: f64) -> Vec<Point> {
        let mut rng = grains::rng::Rng::new(3, 0);
        (1..=40)
            .map(|k| {
                let x = 0.005 * k as f64;
                let y = model(x, &p).0 + noise * (rng.uniform() - 0.5) * 2.0;
                Point {
                    x,
                    y,
                    sigma: noise.max(1e-9),
                    sigma_x: 0.0,
                }
            })
            .collect()
    }

    fn assert_recovers(f: &FitResult, truth: Vector3<f64>) {
        for k in 0..3 {
            let (v, e) = (f.values[k], f.errors[k]);
            assert!(
                (v - truth[k]).abs() < 4.0 * e + 1e-9,
                "{} = {v} ± {e}",
                f.names[k]
            );
        }
        assert!(f.chi2_reduced < 2.0);
    }

    #[test]
    fn recovers_known_mu_parameters() {
        let truth = Vector3::new(0.26, 0.6, 0.3);
        assert_recovers(
            &fit_mu_of_i(&synthetic(mu_model, truth, 0.002)).unwrap(),
            truth,
        );
    }

    #[test]
    fn recovers_known_phi_parameters() {
        let truth = Vector3::new(0.82, 0.35, 0.9);
        assert_recovers(
            &fit_phi_of_i(&synthetic(phi_model, truth, 0.001)).unwrap(),
            truth,
        );
    }

    /// Points scattered only in x (y exact at the true x): weighting by σ_y alone makes χ²_red
    /// huge; the effective variance σ_y² + (dμ/dI)² σ_I² brings it to about 1.
    #[test]
    fn errors_in_i_enter_through_the_effective_variance() {
        let truth = Vector3::new(0.25, 0.65, 0.3);
        let points = |with_x: bool| -> Vec<Point> {
            let mut rng = grains::rng::Rng::new(5, 0);
            (1..=60)
                .map(|k| {
                    let x_true = 0.005 * k as f64;
                    let sigma_x = 0.1 * x_true;
                    // Uniform noise of variance sigma_x² (half-width sqrt(3) sigma_x).
                    let x = x_true + sigma_x * 3f64.sqrt() * (2.0 * rng.uniform() - 1.0);
                    Point {
                        x,
                        y: mu_model(x_true, &truth).0,
                        sigma: 1e-4,
                        sigma_x: if with_x { sigma_x } else { 0.0 },
                    }
                })
                .collect()
        };
        let naive = fit_mu_of_i(&points(false)).unwrap();
        let effective = fit_mu_of_i(&points(true)).unwrap();
        assert!(
            naive.chi2_reduced > 20.0,
            "naive χ²_red {}",
            naive.chi2_reduced
        );
        assert!(
            (0.4..2.5).contains(&effective.chi2_reduced),
            "effective χ²_red {}",
            effective.chi2_reduced
        );
    }

    #[test]
    fn too_few_points_is_a_clear_error() {
        let pts = vec![
            Point {
                x: 0.1,
                y: 0.3,
                sigma: 0.01,
                sigma_x: 0.0,
            };
            3
        ];
        let e = fit_mu_of_i(&pts).unwrap_err().to_string();
        assert!(e.contains("at least 4"), "{e}");
    }
}
