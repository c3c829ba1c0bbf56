//! The intruder's placement, measured: the paper gives the intruder's radius (5 d) but not its
//! height. For each height of a scan (intruder scene at 19.5°, one run per height from its
//! own preparation, settled until steady, averaged like the quick reproduction), the numbers
//! the paper's description speaks of: ψ in the band just above the intruder ("extensional,
//! ψ ≈ 1"), how much of the kept region is close to shear ("ψ = 0 in most of the region"), the
//! stagnant area, and what the μ(I) fit of the kept cells can determine (the span of I and
//! the jackknife error of I0). `choose` picks the default height from them by a stated rule.

use crate::reproduce::analysis::{analyse_case, fit_points, jackknife_errors};
use crate::reproduce::claims_flow::{
    intruder_band_of, mean_of, EXTENSIONAL_PSI, INTRUDER_BAND, STAGNANT_FRACTION,
};
use crate::reproduce::collapse::{against, Comparison};
use crate::reproduce::plan::Case;
use grains::cg::fields::F;
use grains::cg::filters::{surface_heights, FilterOptions, BASE_TOP};
use grains::cg::Accumulator;
use grains::error::EngineError;
use serde::{Deserialize, Serialize};

/// |ψ| up to which a kept cell counts as "close to shear".
pub const SHEAR_PSI: f64 = 0.25;

/// What one height of the scan shows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// Centre height above y = 0 (the base disks' centres lie in [0, 0.3] d), in d.
    pub height: f64,
    /// Whether the run met the steady criterion before averaging.
    pub steady: bool,
    /// Mean ψ over the band (upper half, within `INTRUDER_BAND` of the surface), its error
    /// (mean of the cells' errors) and the number of cells with a defined ψ.
    pub psi_above: Option<(f64, f64, usize)>,
    /// Median ψ of the kept cells.
    pub psi_median_kept: f64,
    /// Fraction of the kept cells with |ψ| ≤ `SHEAR_PSI`.
    pub shear_fraction: f64,
    /// Area (d²) of the cells inside the material slower than `STAGNANT_FRACTION` of the
    /// surface speed.
    pub stagnant_area: f64,
    /// Kept cells (the quick profile's filters) and the span of I over them.
    pub kept: usize,
    pub inertial_min: f64,
    pub inertial_max: f64,
    /// The μ(I) fit's I0 and its delete-one-block jackknife error, when the fit converges.
    pub i0: Option<(f64, f64)>,
    /// Why there is no I0 or no error of it, if not.
    pub fit_note: Option<String>,
    /// Why the run keeps no cell, if it does not.
    pub exclusion: Option<String>,
}

impl Placement {
    /// Whether the band above the intruder is extensional: mean ψ above `EXTENSIONAL_PSI`
    /// beyond 2σ.
    pub fn extensional_above(&self) -> bool {
        self.psi_above
            .is_some_and(|(m, e, _)| against(m, e, EXTENSIONAL_PSI) == Comparison::Above)
    }

    /// I0's relative jackknife error.
    pub fn i0_relative_error(&self) -> Option<f64> {
        self.i0.map(|(v, e)| (e / v).abs())
    }
}

/// Measures one height's averaged run (`steady`: whether its settling met the criterion).
pub fn measure(
    case: &Case,
    acc: &Accumulator,
    filters: &FilterOptions,
    steady: bool,
) -> Result<Placement, EngineError> {
    let r = analyse_case(case, acc, filters)?;
    let intruder = r
        .spec
        .geometry
        .intruder()
        .cloned()
        .ok_or_else(|| EngineError::Scene("the placement scan needs intruder runs".into()))?;
    let g = &r.fields.grid;
    let nx = g.nx as usize;
    let surface = surface_heights(&r.fields);
    let column_max: Vec<f64> = (0..nx)
        .map(|ix| {
            (0..g.ny as usize)
                .map(|k| r.fields.get(k * nx + ix, F::Phi))
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max)
        })
        .collect();
    let inside: Vec<usize> = (0..g.cells())
        .filter(|&c| {
            let (ix, iy) = (c % nx, c / nx);
            let (x, y) = g.center(ix as u32, iy as u32);
            let (dx, dy) = (x - intruder.x, y - intruder.height);
            let column_max = column_max[ix];
            let phi = r.fields.get(c, F::Phi);
            y > BASE_TOP
                && y <= surface[ix]
                && dx * dx + dy * dy > intruder.radius * intruder.radius
                && phi.is_finite()
                && phi >= 0.5 * column_max
        })
        .collect();
    let speed = |c: usize| libm::hypot(r.fields.get(c, F::Vx), r.fields.get(c, F::Vy));
    // The surface speed: the median over columns of the speed of the column's surface cell
    // (robust to a fast, nearly empty cell, which the fastest cell need not be).
    let mut surface_speeds: Vec<f64> = (0..nx)
        .filter_map(|ix| {
            let iy = (0..g.ny)
                .rev()
                .find(|&iy| g.center(ix as u32, iy).1 <= surface[ix])?;
            Some(speed(iy as usize * nx + ix))
        })
        .filter(|v| v.is_finite())
        .collect();
    surface_speeds.sort_by(f64::total_cmp);
    let surface_speed = surface_speeds
        .get(surface_speeds.len() / 2)
        .copied()
        .unwrap_or(f64::NAN);
    let stagnant = inside
        .iter()
        .filter(|&&c| speed(c) < STAGNANT_FRACTION * surface_speed)
        .count();
    let mut psi: Vec<f64> = r
        .points
        .iter()
        .map(|p| p.psi)
        .filter(|v| v.is_finite())
        .collect();
    psi.sort_by(f64::total_cmp);
    let shear = psi.iter().filter(|v| v.abs() <= SHEAR_PSI).count();
    let inertial = r.points.iter().map(|p| p.inertial.value);
    let points: Vec<_> = r.points.iter().collect();
    let fit = fit_points("intruder", &points).mu;
    let jackknife = fit
        .as_ref()
        .ok()
        .and_then(|_| jackknife_errors("intruder", &[(case, acc)], filters));
    // I0 with its jackknife error only when both exist (a JSON file cannot hold a NaN).
    let i0 = fit
        .as_ref()
        .ok()
        .zip(jackknife.as_ref())
        .map(|(f, j)| (f.values[2], j.mu_errors[2]))
        .filter(|(v, e)| v.is_finite() && e.is_finite());
    let fit_note = match (&fit, &jackknife) {
        // The fit's message up to its numbers: "leaves mu_s undetermined or unphysical".
        (Err(e), _) => Some(format!(
            "no μ(I) fit: {}",
            e.split(" (")
                .next()
                .unwrap_or(e)
                .trim_start_matches("mu(I) fit ")
        )),
        (Ok(f), None) => Some(format!(
            "the fit converges (I0 = {:.3}) but a leave-one-block-out fit fails: no error",
            f.values[2]
        )),
        _ => None,
    };
    Ok(Placement {
        height: intruder.height,
        steady,
        psi_above: mean_of(&intruder_band_of(&r)),
        psi_median_kept: psi.get(psi.len() / 2).copied().unwrap_or(f64::NAN),
        shear_fraction: shear as f64 / psi.len().max(1) as f64,
        stagnant_area: stagnant as f64 * g.cell_area(),
        kept: r.points.len(),
        inertial_min: inertial.clone().fold(f64::INFINITY, f64::min),
        inertial_max: inertial.fold(f64::NEG_INFINITY, f64::max),
        i0,
        fit_note,
        exclusion: if steady {
            r.exclusion
        } else {
            Some("not steady by the end of settling".into())
        },
    })
}

/// The default height and why.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Choice {
    pub height: Option<f64>,
    pub reason: String,
}

/// The rule: among the heights that flow steadily and whose band above the intruder is
/// extensional (mean ψ above 0.5 beyond 2σ), the smallest stagnant area; within one cell's
/// area of it, the largest fraction of kept cells close to shear; then the lowest. With no
/// extensional height, the same two criteria over every height that flows steadily, and the
/// reason says that none matched the first part of the description.
pub fn choose(scan: &[Placement], cell_area: f64) -> Choice {
    let steady: Vec<&Placement> = scan.iter().filter(|p| p.exclusion.is_none()).collect();
    let candidates: Vec<&Placement> = steady
        .iter()
        .copied()
        .filter(|p| p.extensional_above())
        .collect();
    let (pool, matched) = if candidates.is_empty() {
        (steady, false)
    } else {
        (candidates, true)
    };
    let least = pool
        .iter()
        .map(|p| p.stagnant_area)
        .fold(f64::INFINITY, f64::min);
    let mut near: Vec<&Placement> = pool
        .iter()
        .copied()
        .filter(|p| p.stagnant_area <= least + cell_area)
        .collect();
    near.sort_by(|a, b| {
        b.shear_fraction
            .total_cmp(&a.shear_fraction)
            .then(a.height.total_cmp(&b.height))
    });
    let Some(p) = near.first() else {
        return Choice {
            height: None,
            reason: "no height flows steadily".into(),
        };
    };
    let first = if matched {
        format!(
            "{} of {} heights extensional above the intruder (band within {INTRUDER_BAND} d, \
             ψ > {EXTENSIONAL_PSI} beyond 2σ); of those",
            pool.len(),
            scan.len()
        )
    } else {
        format!(
            "none of the {} heights makes the band above the intruder extensional (ψ > \
             {EXTENSIONAL_PSI} beyond 2σ); of the {} that flow steadily",
            scan.len(),
            pool.len()
        )
    };
    Choice {
        height: Some(p.height),
        reason: format!(
            "{first}, the least stagnant area ({:.0} d²), then the most kept cells close to \
             shear ({:.0} % with |ψ| ≤ {SHEAR_PSI})",
            p.stagnant_area,
            100.0 * p.shear_fraction
        ),
    }
}

/// The scan as shipped in docs/intruder-placement/placement.json.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacementScan {
    pub theta: f64,
    pub schedule: String,
    pub band: String,
    pub stagnant: String,
    pub heights: Vec<Placement>,
    pub choice: Choice,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(height: f64, psi: f64, stagnant: f64, shear: f64) -> Placement {
        Placement {
            height,
            steady: true,
            psi_above: Some((psi, 0.05, 20)),
            psi_median_kept: 0.0,
            shear_fraction: shear,
            stagnant_area: stagnant,
            kept: 100,
            inertial_min: 0.05,
            inertial_max: 0.2,
            i0: None,
            fit_note: None,
            exclusion: None,
        }
    }

    #[test]
    fn the_choice_is_the_least_stagnant_of_the_extensional_heights() {
        let scan = [
            at(5.8, 0.8, 40.0, 0.6),
            at(7.0, 0.7, 3.0, 0.5),
            at(8.0, -0.2, 0.0, 0.9),
            at(10.0, 0.9, 3.5, 0.7),
        ];
        // 8 d has no stagnant cell but is not extensional; 7 and 10 are within one cell
        // (1 d²) of each other: 10 has more shear-like kept cells.
        assert_eq!(choose(&scan, 1.0).height, Some(10.0));
        assert_eq!(choose(&scan, 0.25).height, Some(7.0));
    }

    #[test]
    fn without_an_extensional_height_the_choice_says_so() {
        let scan = [at(7.0, 0.3, 5.0, 0.9), at(8.0, -0.2, 0.0, 0.8)];
        let c = choose(&scan, 1.0);
        assert_eq!(c.height, Some(8.0), "the least stagnant");
        assert!(c.reason.starts_with("none of the"), "{}", c.reason);
        let mut unsteady = at(7.0, 0.9, 0.0, 0.9);
        unsteady.exclusion = Some("not steady".into());
        assert_eq!(choose(&[unsteady], 1.0).height, None);
    }

    #[test]
    fn extensional_needs_two_sigma_above_one_half() {
        assert!(at(7.0, 0.65, 0.0, 0.0).extensional_above());
        assert!(!at(7.0, 0.55, 0.0, 0.0).extensional_above());
    }
}
