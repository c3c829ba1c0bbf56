//! The bulk of a plane-shear cell (`grains::scene::PlaneShearGeometry`): the rows between the
//! walls, less `trim` rows at each, reduced to one μ, I, φ and σ_yy with errors — the numbers
//! `grains study plane-shear` tabulates and fits μ(I) to.

use grains::cg::fields::{Fields, F};
use grains::EngineError;

/// A row is in the layer where its area fraction passes half the largest one.
pub const OCCUPIED: f64 = 0.5;

/// One shear rate's bulk (compressive stress positive; errors from the time blocks).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShearBulk {
    /// The bulk's measured shear rate γ̇, in √(g/d).
    pub gamma_dot: f64,
    /// Inertial number I = γ̇ d / sqrt(σ_yy / ρ) and its error.
    pub inertial: (f64, f64),
    /// Friction coefficient μ = −σ_xy / σ_yy and its error.
    pub mu: (f64, f64),
    /// Area fraction and its error.
    pub phi: (f64, f64),
    /// Normal stress σ_yy, in m g / d.
    pub sigma_yy: f64,
}

/// The bulk of `fields` (a one-column grid across the gap): the occupied rows less `trim` at
/// each wall; every field is the rows' mean, every error the mean of the rows' errors (the rows
/// are correlated, so no 1/√rows), μ's and I's propagated from their parts.
pub fn bulk(fields: &Fields, density: f64, trim: usize) -> Result<ShearBulk, EngineError> {
    let cells = fields.grid.cells();
    let phi: Vec<f64> = (0..cells).map(|c| fields.get(c, F::Phi)).collect();
    let top = phi
        .iter()
        .copied()
        .filter(|p| p.is_finite())
        .fold(0.0, f64::max);
    let occupied: Vec<usize> = (0..cells).filter(|&c| phi[c] > OCCUPIED * top).collect();
    let (lo, hi) = match (occupied.first(), occupied.last()) {
        (Some(&lo), Some(&hi)) if hi >= lo + 2 * trim => (lo + trim, hi - trim),
        _ => {
            return Err(EngineError::Analysis(format!(
                "no bulk {trim} rows clear of both walls"
            )))
        }
    };
    let rows = (hi - lo + 1) as f64;
    let mean = |f: F| (lo..=hi).map(|c| fields.get(c, f)).sum::<f64>() / rows;
    let mean_err = |f: F| (lo..=hi).map(|c| fields.err(c, f)).sum::<f64>() / rows;
    let (sxy, syy, gd) = (mean(F::Sxy), mean(F::Syy), mean(F::GammaDot));
    let (sxy_e, syy_e, gd_e) = (mean_err(F::Sxy), mean_err(F::Syy), mean_err(F::GammaDot));
    let mu = -sxy / syy;
    let i = gd / libm::sqrt(syy / density);
    Ok(ShearBulk {
        gamma_dot: gd,
        inertial: (i, i * libm::hypot(gd_e / gd, 0.5 * syy_e / syy)),
        mu: (mu, mu.abs() * libm::hypot(sxy_e / sxy, syy_e / syy)),
        phi: (mean(F::Phi), mean_err(F::Phi)),
        sigma_yy: syy,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use grains::cg::fields::NF;
    use grains::cg::grid::CgGrid;

    /// A one-column grid of `ny` rows with the given per-row values of φ, σ_xy, σ_yy, γ̇.
    fn fields(rows: &[[f64; 4]]) -> Fields {
        let ny = rows.len();
        let mut value = vec![f64::NAN; ny * NF];
        let mut error = vec![f64::NAN; ny * NF];
        for (c, r) in rows.iter().enumerate() {
            for (f, v) in [F::Phi, F::Sxy, F::Syy, F::GammaDot].into_iter().zip(r) {
                value[c * NF + f as usize] = *v;
                error[c * NF + f as usize] = 0.01 * v.abs();
            }
        }
        Fields {
            grid: CgGrid {
                period: 20.0,
                nx: 1,
                y0: 0.0,
                ny: ny as u32,
                dy: 1.0,
            },
            samples: 10,
            blocks: 2,
            value,
            error,
            finite_blocks: vec![2; ny * NF],
        }
    }

    #[test]
    fn the_bulk_leaves_out_the_walls_and_reduces_uniform_rows_exactly() {
        // Rows: 1 empty, 2 wall rows of garbage, 6 bulk rows, 2 wall rows, 1 empty.
        let wall = [0.8, -99.0, 1.0, 50.0];
        let bulk_row = [0.8, -30.0, 100.0, 0.5];
        let mut rows = vec![[0.0, 0.0, 0.0, 0.0], wall, wall];
        rows.extend([bulk_row; 6]);
        rows.extend([wall, wall, [0.0, 0.0, 0.0, 0.0]]);
        let b = bulk(&fields(&rows), 4.0 / std::f64::consts::PI, 2).unwrap();
        assert_eq!(b.mu.0, 0.3);
        assert_eq!(b.sigma_yy, 100.0);
        assert_eq!(b.gamma_dot, 0.5);
        let i = 0.5 / (100.0 / (4.0 / std::f64::consts::PI)).sqrt();
        assert!((b.inertial.0 - i).abs() < 1e-15);
        // 1 % errors on σ_xy and σ_yy: μ's relative error √2 %.
        assert!((b.mu.1 / b.mu.0 - 0.01 * 2f64.sqrt()).abs() < 1e-12);
        assert!((b.phi.0 - 0.8).abs() < 1e-15);
    }

    #[test]
    fn a_layer_thinner_than_both_trims_has_no_bulk() {
        let rows = vec![[0.8, -30.0, 100.0, 0.5]; 5];
        let e = bulk(&fields(&rows), 1.0, 3).unwrap_err().to_string();
        assert!(e.contains("no bulk"), "{e}");
    }
}
