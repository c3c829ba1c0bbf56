//! Quick against paper numerics, side by side: the same case averaged under the quick
//! profile's numerics (k_n = 1e5 mg/d, dt = t_c/20) and under the paper's (k_n = 1e6,
//! t_c/50), with the same kernel width, filters and averaging; bulk μ, φ, I, f and −σxy/σyy
//! over the cells both keep (and the silo's discharge rate), each with a delete-one-block
//! jackknife error; and one joint test over all rows (Holm's step-down at 5 %, valid whatever
//! the correlation between rows: five quantities of one case share its noise, so a χ² of
//! independent rows would not be).

use super::analysis::{analyse_case, cell_stress_ratio, discharge_rate};
use super::plan::Case;
use crate::ensemble_stats::multiple_tests::{holm, JointTest};
use grains::cg::fields::{Fields, F};
use grains::cg::filters::FilterOptions;
use grains::cg::Accumulator;
use grains::scene::SceneSpec;
use grains::validation::flow::Estimate;

/// Family-wise error rate of the joint test.
pub const JOINT_ALPHA: f64 = 0.05;

/// One compared quantity of one case.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub case: String,
    pub quantity: &'static str,
    pub quick: Estimate,
    pub paper: Estimate,
}

impl Row {
    /// The difference in units of the combined error.
    pub fn z(&self) -> f64 {
        let e =
            libm::sqrt(self.quick.error * self.quick.error + self.paper.error * self.paper.error);
        (self.quick.value - self.paper.value) / e
    }

    /// Two-sided normal p-value of `z`.
    pub fn p_value(&self) -> f64 {
        libm::erfc(self.z().abs() / std::f64::consts::SQRT_2)
    }
}

/// Bulk means over `cells`: μ, φ, I, f, −σxy/σyy (symmetric shear stress), and the silo's
/// discharge rate.
fn bulk_values(fields: &Fields, spec: &SceneSpec, cells: &[usize]) -> Vec<f64> {
    let n = cells.len().max(1) as f64;
    let mean = |f: &dyn Fn(usize) -> f64| cells.iter().map(|&c| f(c)).sum::<f64>() / n;
    let mut out = vec![
        mean(&|c| fields.get(c, F::Mu)),
        mean(&|c| fields.get(c, F::Phi)),
        mean(&|c| fields.get(c, F::Inertial)),
        mean(&|c| fields.get(c, F::Fluidity)),
        mean(&|c| cell_stress_ratio(fields, c)),
    ];
    if let Some(silo) = spec.geometry.silo() {
        out.push(discharge_rate(fields, silo, spec.polydispersity).value);
    }
    out
}

const NAMES: [&str; 6] = ["mu", "phi", "I", "f", "-sxy/syy", "discharge"];

/// The bulk values of `acc` over `cells` with their delete-one-block jackknife errors (the
/// blocks that met the steady criterion only).
fn jackknifed(acc: &Accumulator, spec: &SceneSpec, cells: &[usize]) -> Vec<Estimate> {
    let steady = Accumulator {
        header: acc.header.clone(),
        blocks: acc
            .blocks
            .iter()
            .filter(|b| b.steady.unwrap_or(true))
            .cloned()
            .collect(),
    };
    let density = spec.material.density;
    let full = bulk_values(&Fields::from_accumulator(&steady, density), spec, cells);
    let b = steady.blocks.len();
    let samples: Vec<Vec<f64>> = (0..b)
        .map(|k| {
            let mut held_out = steady.clone();
            held_out.blocks.remove(k);
            bulk_values(&Fields::from_accumulator(&held_out, density), spec, cells)
        })
        .collect();
    (0..full.len())
        .map(|j| {
            let mean = samples.iter().map(|s| s[j]).sum::<f64>() / b.max(1) as f64;
            let ss: f64 = samples.iter().map(|s| (s[j] - mean) * (s[j] - mean)).sum();
            Estimate {
                value: full[j],
                error: if b >= 3 {
                    libm::sqrt((b as f64 - 1.0) / b as f64 * ss)
                } else {
                    f64::NAN
                },
            }
        })
        .collect()
}

/// The rows of one case, or why it cannot be compared (other grids or averaging, a case that
/// keeps no cell on either side).
pub fn compare_case(
    case: &Case,
    quick: &Accumulator,
    paper: &Accumulator,
    filters: &FilterOptions,
) -> Result<Vec<Row>, String> {
    let (hq, hp) = (&quick.header, &paper.header);
    if hq.grid != hp.grid
        || hq.average_time != hp.average_time
        || hq.sample_every != hp.sample_every
        || hq.time_blocks != hp.time_blocks
    {
        return Err(format!(
            "averaged differently (grid, time, sample interval or blocks): quick {} tu in {} \
             blocks, paper {} tu in {} blocks",
            hq.average_time, hq.time_blocks, hp.average_time, hp.time_blocks
        ));
    }
    let analysed = |acc: &Accumulator, side: &str| {
        let r = analyse_case(case, acc, filters).map_err(|e| format!("{side}: {e}"))?;
        match &r.exclusion {
            Some(why) => Err(format!("{side} numerics: {why}")),
            None => Ok(r),
        }
    };
    let (rq, rp) = (analysed(quick, "quick")?, analysed(paper, "paper")?);
    let cells: Vec<usize> = (0..rq.keep.len())
        .filter(|&c| rq.keep[c] && rp.keep[c])
        .collect();
    if cells.is_empty() {
        return Err("no cell kept by both".into());
    }
    let spec_q = SceneSpec::from_toml(&hq.spec_toml).map_err(|e| e.to_string())?;
    let spec_p = SceneSpec::from_toml(&hp.spec_toml).map_err(|e| e.to_string())?;
    let q = jackknifed(quick, &spec_q, &cells);
    let p = jackknifed(paper, &spec_p, &cells);
    Ok(q.into_iter()
        .zip(p)
        .zip(NAMES)
        .map(|((quick, paper), quantity)| Row {
            case: case.name.clone(),
            quantity,
            quick,
            paper,
        })
        .collect())
}

/// Every compared case: the rows, the cases that could not be compared and why, and the
/// joint test over all rows.
#[derive(Clone, Debug, PartialEq)]
pub struct NumericsComparison {
    pub rows: Vec<Row>,
    pub skipped: Vec<(String, String)>,
    pub joint: JointTest,
}

impl NumericsComparison {
    /// One line for the report: how many rows, how many rejected, the largest |z|.
    pub fn summary(&self) -> String {
        let worst = self
            .rows
            .iter()
            .zip(&self.joint.adjusted)
            .max_by(|a, b| a.0.z().abs().total_cmp(&b.0.z().abs()));
        let worst = worst.map_or(String::new(), |(r, adj)| {
            format!(
                "; largest |z| = {:.2} ({} {}, Holm-adjusted p = {:.3})",
                r.z().abs(),
                r.case,
                r.quantity,
                adj
            )
        });
        let rejected: Vec<String> = self
            .joint
            .rejected
            .iter()
            .map(|&i| format!("{} {}", self.rows[i].case, self.rows[i].quantity))
            .collect();
        if rejected.is_empty() {
            format!(
                "Holm's test at {:.0} % over {} rows rejects none: the quick profile's numerics \
                 answer like the paper's within the errors{worst}",
                100.0 * self.joint.alpha,
                self.rows.len()
            )
        } else {
            format!(
                "Holm's test at {:.0} % over {} rows REJECTS {}: {}{worst}",
                100.0 * self.joint.alpha,
                self.rows.len(),
                rejected.len(),
                rejected.join(", ")
            )
        }
    }
}

/// Compares every (case, quick accumulator, paper accumulator) triple and runs the joint test.
pub fn compare_all(
    pairs: &[(&Case, &Accumulator, &Accumulator)],
    filters: &FilterOptions,
) -> NumericsComparison {
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for (case, quick, paper) in pairs {
        match compare_case(case, quick, paper, filters) {
            Ok(r) => rows.extend(r),
            Err(why) => skipped.push((case.name.clone(), why)),
        }
    }
    let p: Vec<f64> = rows.iter().map(Row::p_value).collect();
    NumericsComparison {
        joint: holm(&p, JOINT_ALPHA),
        rows,
        skipped,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::plan::Start;
    use grains::cg::averaging::{Averaging, AveragingPlan};
    use grains::scene::SceneKind;

    /// A box of grains settling under gravity, averaged in 4 time blocks.
    fn box_case() -> (Case, Accumulator) {
        let averaging = AveragingPlan {
            settle_time: 0.5,
            average_time: 2.0,
            sample_every: 0.05,
            cg_width: 2.0,
            kernel: grains::cg::kernel::KernelShape::Box,
            spacing: None,
            time_blocks: 4,
            steady: None,
            steady_reference: None,
        };
        let case = Case {
            name: "box".into(),
            geometry: SceneKind::Box,
            parameter: 0.0,
            sets: Vec::new(),
            replicas: 1,
            start: Start::Steady,
            averaging,
        };
        let mut spec = SceneSpec::builtin("box").unwrap();
        spec.apply_numerics(grains::scene::NumericsPreset::Fast)
            .unwrap();
        spec.set("n", "200").unwrap();
        let mut world = spec.build().unwrap();
        let mut avg = Averaging::new(&spec, &world, &averaging).unwrap();
        let steps = avg.remaining_steps(&world);
        avg.run(&mut world, steps).unwrap();
        (case, avg.acc)
    }

    /// The same accumulator on both sides agrees exactly; one whose sums are all doubled
    /// (twice the mass and stress in every cell: φ doubles, while μ and −σxy/σyy, ratios of
    /// stresses, do not move) is rejected on φ and never on the ratios. (I falls by √2, but
    /// the shear rate of a settling box is noise.)
    #[test]
    fn the_comparison_agrees_with_itself_and_rejects_what_was_changed() {
        let (case, acc) = box_case();
        let none = FilterOptions::default();
        let same = compare_case(&case, &acc, &acc, &none).unwrap();
        assert_eq!(same.len(), 5);
        assert!(same.iter().all(|r| r.z() == 0.0 || r.z().is_nan()));
        let p: Vec<f64> = same.iter().map(Row::p_value).collect();
        assert!(holm(&p, JOINT_ALPHA).rejected.is_empty());
        let mut doubled = acc.clone();
        for b in &mut doubled.blocks {
            b.sums.iter_mut().for_each(|s| *s *= 2.0);
        }
        let rows = compare_case(&case, &acc, &doubled, &none).unwrap();
        let p: Vec<f64> = rows.iter().map(Row::p_value).collect();
        let rejected: Vec<&str> = holm(&p, JOINT_ALPHA)
            .rejected
            .iter()
            .map(|&i| rows[i].quantity)
            .collect();
        assert!(rejected.contains(&"phi"), "{rejected:?}");
        assert!(
            !rejected.contains(&"mu") && !rejected.contains(&"-sxy/syy"),
            "{rejected:?}"
        );
        let mu = &rows[0];
        assert!((mu.quick.value - mu.paper.value).abs() <= 1e-12 * mu.quick.value.abs());
    }

    #[test]
    fn differently_averaged_runs_are_not_compared() {
        let (case, acc) = box_case();
        let mut other = acc.clone();
        other.header.average_time = 4.0;
        let why = compare_case(&case, &acc, &other, &FilterOptions::default()).unwrap_err();
        assert!(why.contains("averaged differently"), "{why}");
    }

    #[test]
    fn twenty_rows_at_two_sigma_each_are_not_a_joint_rejection() {
        // One row at z = 2.2 among 20 (p = 0.028): significant alone, not after Holm.
        let mut p = vec![0.5; 19];
        p.push(0.028);
        assert!(holm(&p, JOINT_ALPHA).rejected.is_empty());
        // A real difference (z = 5, p = 5.7e-7) is rejected even among 20.
        p[0] = 5.7e-7;
        assert_eq!(holm(&p, JOINT_ALPHA).rejected, vec![0]);
    }

    #[test]
    fn a_row_s_z_combines_both_errors() {
        let row = Row {
            case: "c".into(),
            quantity: "mu",
            quick: Estimate {
                value: 0.33,
                error: 0.003,
            },
            paper: Estimate {
                value: 0.325,
                error: 0.004,
            },
        };
        assert!((row.z() - 1.0).abs() < 1e-12);
        assert!((row.p_value() - 0.317_310_507_862_914).abs() < 1e-9);
    }
}
