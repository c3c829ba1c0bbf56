//! Two ensembles of one case compared the three ways `grains study equivalence` reports, and
//! the verdict drawn from them: the cells' rule (every field has at least `MIN_AGREEING` of its
//! region cells inside their 95 % bands, `equivalence`), the region means (one value per
//! replica, Welch's t and F, all tests together by Holm's step-down, `region_means`), and the
//! calibration by random splits of the pooled replicas (`splits`). The one verdict
//! (`EnsembleComparison::verdict`): the cells' rule licenses, and a region test Holm keeps
//! withdraws the licence (the observable itself differs, as the branched silo's pressure did);
//! the splits calibrate the rule and are printed beside it, outside the verdict.

use super::equivalence::{compare, equivalent, Ensemble, FieldComparison};
use super::multiple_tests::JointTest;
use super::region_means::{compare_region_means, joint_test, tests, RegionComparison};
use super::splits::{self, Calibration, SPLITS, SPLIT_SEED};
use grains::cg::filters::rheology_region;
use grains::cg::Accumulator;
use grains::SceneSpec;

/// The one verdict of a comparison: the cells' rule is the licence, and the region means may
/// withdraw it (Holm keeps a region test: the observable itself differs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointVerdict {
    /// The cells' rule holds and no region test differs (Holm).
    Equivalent,
    /// The cells' rule holds, but region tests differ for the comparison as a whole.
    RegionDiffers,
    /// The cells' rule fails.
    CellsDiffer,
}

impl JointVerdict {
    /// From the cells' rule and the number of region tests Holm rejects.
    pub fn of(cells_pass: bool, region_rejected: usize) -> JointVerdict {
        match (cells_pass, region_rejected) {
            (false, _) => JointVerdict::CellsDiffer,
            (true, 0) => JointVerdict::Equivalent,
            (true, _) => JointVerdict::RegionDiffers,
        }
    }
}

/// Everything one comparison of two ensembles finds.
pub struct EnsembleComparison {
    /// Replicas of a and of b.
    pub replicas: (usize, usize),
    /// The cells' rule, per field.
    pub rows: Vec<FieldComparison>,
    /// The split calibration: per field and for the whole family.
    pub calibration: Calibration,
    /// Each field's region mean in the two ensembles.
    pub region: Vec<RegionComparison>,
    /// Holm's step-down over every region test.
    pub joint: JointTest,
    /// The region tests in Holm's order: (field, "means" | "spread", p).
    pub tests: Vec<(&'static str, &'static str, f64)>,
}

/// Why `a` and `b` cannot be compared as two ensembles of one case averaged alike, if they
/// cannot. How the replicas start (at rest, flowing, branched; on their own bases or one
/// shared) is what such a comparison tests, so those settings may differ; with
/// `numerics_may_differ`, so may the numerics (step, scheme, skin: the numerics validation
/// compares one case's ensembles under two numerics profiles).
pub fn incomparable(
    a: (&Accumulator, &SceneSpec),
    b: (&Accumulator, &SceneSpec),
    numerics_may_differ: bool,
) -> Option<String> {
    let ((acc_a, spec_a), (acc_b, spec_b)) = (a, b);
    let (ha, hb) = (&acc_a.header, &acc_b.header);
    let mut spec_b = spec_b.clone();
    if numerics_may_differ {
        spec_b.numerics = spec_a.numerics.clone();
    }
    if !spec_a
        .at_rest()
        .on_own_base()
        .same_case(&spec_b.at_rest().on_own_base())
    {
        return Some(format!(
            "their scene specs differ (seed, start speed and base seed aside{})",
            if numerics_may_differ {
                ", and the numerics"
            } else {
                ""
            }
        ));
    }
    if ha.grid != hb.grid {
        return Some("their coarse-graining grids differ".into());
    }
    if ha.average_time != hb.average_time || ha.sample_every != hb.sample_every {
        return Some(format!(
            "averaged {} every {} against {} every {} (errors scale with the averaging)",
            ha.average_time, ha.sample_every, hb.average_time, hb.sample_every
        ));
    }
    if ha == hb {
        return Some("they are the same ensemble (same header: seed, start and settings)".into());
    }
    None
}

/// Compares two ensembles of one case (check `incomparable` first) on the cells both
/// ensembles' rheology filters keep (each finds its own free surface).
pub fn compare_ensembles(
    a: (&Accumulator, &SceneSpec),
    b: (&Accumulator, &SceneSpec),
) -> EnsembleComparison {
    let ((acc_a, spec_a), (acc_b, spec_b)) = (a, b);
    let density = spec_a.material.density;
    let (ea, eb) = (
        Ensemble::from_accumulator(acc_a, density),
        Ensemble::from_accumulator(acc_b, density),
    );
    let region: Vec<bool> = rheology_region(&ea.fields, spec_a)
        .into_iter()
        .zip(rheology_region(&eb.fields, spec_b))
        .map(|(x, y)| x && y)
        .collect();
    let replicas = (acc_a.blocks.len(), acc_b.blocks.len());
    let rows = compare(&ea, &eb, &region);
    // The same comparison among random splits of the pooled replicas: how unusual the
    // observed agreement is, the cells' correlation included.
    let calibration = splits::split_p_values(
        &rows,
        replicas,
        &region,
        (SPLITS, SPLIT_SEED),
        splits::accumulator_split(acc_a, acc_b, density),
    );
    let region = compare_region_means(&ea, &eb, &region);
    let (joint, tests) = (joint_test(&region), tests(&region));
    EnsembleComparison {
        replicas,
        rows,
        calibration,
        region,
        joint,
        tests,
    }
}

impl EnsembleComparison {
    /// The licence: the cells' rule holds for every field.
    pub fn cells_pass(&self) -> bool {
        equivalent(&self.rows)
    }

    /// The comparison's one verdict.
    pub fn verdict(&self) -> JointVerdict {
        JointVerdict::of(self.cells_pass(), self.joint.rejected.len())
    }

    /// The region tests Holm rejects for the comparison as a whole ("field means|spread"),
    /// not any single test under the level: agreeing ensembles fail one of sixteen that way
    /// in about half the comparisons.
    pub fn region_differs(&self) -> Vec<String> {
        self.joint
            .rejected
            .iter()
            .map(|&k| format!("{} {}", self.tests[k].0, self.tests[k].1))
            .collect()
    }

    /// Fields whose region means could not be tested (no cell every replica resolves, or
    /// under 2 replicas).
    pub fn region_untested(&self) -> Vec<&'static str> {
        self.region
            .iter()
            .filter(|r| r.means_p.is_nan())
            .map(|r| r.name)
            .collect()
    }

    /// Fields whose split p is under the split level (they differ beyond the splits).
    pub fn split_differs(&self) -> Vec<&'static str> {
        self.calibration
            .fields
            .iter()
            .filter(|p| p.differs())
            .map(|p| p.name)
            .collect()
    }

    /// Fields that fail the cells' rule but agree no worse than splits of the pooled
    /// replicas often do.
    pub fn fail_within_splits(&self) -> Vec<&'static str> {
        self.rows
            .iter()
            .zip(&self.calibration.fields)
            .filter(|(r, p)| !r.passes() && !p.differs())
            .map(|(r, _)| r.name)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::JointVerdict;

    #[test]
    fn the_cells_rule_licenses_and_a_region_difference_withdraws_the_licence() {
        assert_eq!(JointVerdict::of(true, 0), JointVerdict::Equivalent);
        assert_eq!(JointVerdict::of(true, 1), JointVerdict::RegionDiffers);
        assert_eq!(JointVerdict::of(false, 0), JointVerdict::CellsDiffer);
        assert_eq!(JointVerdict::of(false, 3), JointVerdict::CellsDiffer);
    }
}
