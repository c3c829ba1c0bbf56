//! From each case's accumulated fields to what the figures and the report use: the filtered
//! cells (the paper's filters), bulk values per case, the incline's velocity profile with its
//! Bagnold fit, the silo's discharge rate, and the per-geometry fits of μ(I) and φ(I).

use super::plan::Case;
use crate::rheology::linear::{fit_linear, LinearFit};
use crate::rheology::{fit_mu_of_i, fit_phi_of_i, FitResult, Point};
use grains::cg::fields::{Fields, F};
use grains::cg::filters::{keep_mask, surface_heights, FilterOptions, BASE_TOP};
use grains::cg::grid::CgGrid;
use grains::cg::Accumulator;
use grains::scene::{Geometry, SceneKind, SceneSpec, SiloGeometry};
use grains::validation::flow::{bulk, Estimate};

/// One kept cell: position and the rheological quantities with errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellPoint {
    pub x: f64,
    pub y: f64,
    pub inertial: Estimate,
    pub mu: Estimate,
    pub phi: Estimate,
    pub fluidity: Estimate,
    pub psi: f64,
    pub dilation: f64,
    pub alpha_deg: f64,
    pub gamma_dot: f64,
    /// (σxy − σyx)/P.
    pub asymmetry: Estimate,
}

/// Incline velocity profile v_x(y) and its Bagnold fit
/// v_x = v_b + A (H^{3/2} − (H − y')^{3/2}), y' = y − base, H = surface − base.
#[derive(Clone, Debug, PartialEq)]
pub struct VelocityProfile {
    pub y: Vec<f64>,
    pub vx: Vec<f64>,
    pub vx_err: Vec<f64>,
    pub surface: f64,
    pub fit: Option<LinearFit>,
    /// Depth-averaged over surface velocity of the data (Bagnold without slip: 3/5).
    pub mean_over_surface: f64,
}

/// What the report says about one case.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub case: Case,
    pub spec: SceneSpec,
    pub fields: Fields,
    pub keep: Vec<bool>,
    pub points: Vec<CellPoint>,
    pub mu: Estimate,
    pub phi: Estimate,
    pub inertial: Estimate,
    pub fluidity: Estimate,
    /// −σxy/σyy in the kept cells (incline: tan θ exactly in steady flow).
    pub stress_ratio: Estimate,
    /// Blocks (replicas or time blocks) and how many of them met the steady criterion.
    pub blocks: usize,
    pub steady_blocks: usize,
    /// Silo: grains discharged per unit time (from the mass flux through horizontal lines).
    pub discharge: Option<Estimate>,
    pub profile: Option<VelocityProfile>,
    /// Why the case keeps no cell (not steady, out of momentum balance), if it does not.
    pub exclusion: Option<String>,
    /// A single run's trend over its time blocks (`study::drift`; None for an ensemble): a run
    /// that drifts is averaged over no one state, and its errors from the blocks' spread
    /// understate its uncertainty. Said in the report, not an exclusion.
    pub drift: Option<crate::ensemble_stats::drift::Drift>,
    /// What the blocks are (correlated time blocks of one run, or replicas): what every error
    /// of this case is the spread of.
    pub errors: crate::ensemble_stats::fluctuation_split::BlockSource,
    /// Cells the other filters keep that lie within the boundary distance of a stagnant cell
    /// (`stagnant`), and so are left out.
    pub beside_stagnant: usize,
    /// The case's stagnant cells (`stagnant`; counted where the boundary filter is on).
    pub stagnant_cells: usize,
}

/// Analyses one case: its fields from the steady blocks, the kept cells, bulk values, the
/// incline's profile or the silo's discharge, and why (if at all) the case is excluded.
pub fn analyse_case(
    case: &Case,
    acc: &Accumulator,
    filters: &FilterOptions,
) -> Result<CaseResult, grains::EngineError> {
    let spec = SceneSpec::from_toml(&acc.header.spec_toml)?;
    let (fields, steady_blocks) = steady_fields(acc, &spec);
    let mut keep = if steady_blocks == 0 {
        vec![false; fields.grid.cells()]
    } else {
        keep_mask(&fields, &spec, filters)
    };
    // A stagnant zone bounds the flow as a wall does: the boundary distance applies to it too.
    let (mut beside_stagnant, mut stagnant_cells) = (0, 0);
    if let Some(distance) = filters.boundary_distance {
        let (near, still) = super::stagnant::near_stagnant(&fields, &spec, distance);
        stagnant_cells = still;
        for (k, n) in keep.iter_mut().zip(near) {
            if *k && n {
                *k = false;
                beside_stagnant += 1;
            }
        }
    }
    let points = kept_points(&fields, &keep);
    let ratio = stress_ratio(&fields, &keep);
    let profile = (case.geometry == SceneKind::Incline).then(|| incline_profile(&fields));
    let discharge = spec
        .geometry
        .silo()
        .map(|silo| discharge_rate(&fields, silo, spec.polydispersity));
    let (mu, phi, inertial, fluidity) = (
        bulk(&fields, &keep, F::Mu),
        bulk(&fields, &keep, F::Phi),
        bulk(&fields, &keep, F::Inertial),
        bulk(&fields, &keep, F::Fluidity),
    );
    let exclusion = exclusion_of(case, &spec, &fields, &keep, steady_blocks, ratio, inertial);
    let (points, keep, steady_blocks) = if exclusion.is_some() {
        (Vec::new(), vec![false; keep.len()], 0)
    } else {
        (points, keep, steady_blocks)
    };
    Ok(CaseResult {
        case: case.clone(),
        mu,
        phi,
        inertial,
        fluidity,
        stress_ratio: ratio,
        exclusion,
        drift: crate::ensemble_stats::drift::time_block_drift(acc),
        errors: crate::ensemble_stats::fluctuation_split::BlockSource::of(acc),
        blocks: acc.blocks.len(),
        steady_blocks,
        discharge,
        profile,
        spec,
        fields,
        keep,
        points,
        beside_stagnant,
        stagnant_cells,
    })
}

/// The case's fields and how many blocks met the steady criterion. Only blocks that met it
/// are averaged (a block of a fixed settle time, `steady: None`, counts as steady). With
/// none, the fields still come from every block (for the maps), but no cell is kept.
fn steady_fields(acc: &Accumulator, spec: &SceneSpec) -> (Fields, usize) {
    let (used, steady_blocks) = steady_blocks(acc);
    (
        Fields::from_accumulator(&used, spec.material.density),
        steady_blocks,
    )
}

/// The blocks the verdicts use: those that met the steady criterion (all of them when none
/// did, so that a case the analysis excludes still has fields to show), and how many met it.
pub fn steady_blocks(acc: &Accumulator) -> (Accumulator, usize) {
    let steady: Vec<_> = acc
        .blocks
        .iter()
        .filter(|b| b.steady.unwrap_or(true))
        .cloned()
        .collect();
    let count = steady.len();
    let used = Accumulator {
        header: acc.header.clone(),
        blocks: if steady.is_empty() {
            acc.blocks.clone()
        } else {
            steady
        },
    };
    (used, count)
}

/// The kept cells with finite I and μ, as points for the fits and the figures.
fn kept_points(fields: &Fields, keep: &[bool]) -> Vec<CellPoint> {
    let g = &fields.grid;
    let nx = g.nx as usize;
    (0..g.cells())
        .filter(|&c| keep[c])
        .map(|c| {
            let (x, y) = g.center((c % nx) as u32, (c / nx) as u32);
            let est = |f: F| Estimate {
                value: fields.get(c, f),
                error: fields.err(c, f),
            };
            CellPoint {
                x,
                y,
                inertial: est(F::Inertial),
                mu: est(F::Mu),
                phi: est(F::Phi),
                fluidity: est(F::Fluidity),
                psi: fields.get(c, F::Psi),
                dilation: fields.get(c, F::Dilation),
                alpha_deg: fields.get(c, F::AlphaDeg),
                gamma_dot: fields.get(c, F::GammaDot),
                asymmetry: est(F::Asymmetry),
            }
        })
        .filter(|p| p.inertial.value.is_finite() && p.mu.value.is_finite())
        .collect()
}

/// Why the case keeps no cell, if it does not: no steady block, or (incline, intruder) a
/// layer out of momentum balance or not flowing.
///
/// The incline's physical steadiness test: a layer in steady flow is in momentum balance,
/// −σxy/σyy = tan θ (within 3 % + 2σ, the bulk-incline claim's tolerance); one that is not
/// is accelerating or stopping, whatever its energy did, and is not averaged.
fn exclusion_of(
    case: &Case,
    spec: &SceneSpec,
    fields: &Fields,
    keep: &[bool],
    steady_blocks: usize,
    ratio: Estimate,
    inertial: Estimate,
) -> Option<String> {
    let mut exclusion = (steady_blocks == 0)
        .then(|| "no block met the steady criterion (energy and mean speed)".to_string());
    if steady_blocks > 0 {
        match &spec.geometry {
            Geometry::Incline(_) => {
                exclusion = exclusion
                    .or(momentum_exclusion(case.parameter, ratio))
                    .or(creep_exclusion(inertial));
            }
            // The intruder's layer obeys the incline's balance in the bands above it.
            Geometry::Intruder(_, i) => {
                let g = &fields.grid;
                let nx = g.nx as usize;
                let top = i.height + i.radius;
                let above: Vec<bool> = (0..keep.len())
                    .map(|c| keep[c] && g.center((c % nx) as u32, (c / nx) as u32).1 >= top + 5.0)
                    .collect();
                if above.iter().any(|&k| k) {
                    exclusion = exclusion.or(momentum_exclusion(
                        case.parameter,
                        stress_ratio(fields, &above),
                    ));
                }
                // An intruder low enough to dam the layer stops it (the placement scan's
                // 6.5 d): a stopped layer is steady and balanced, but it does not flow.
                exclusion = exclusion.or(creep_exclusion(inertial));
            }
            _ => {}
        }
    }
    exclusion
}

/// −σxy/σyy of one cell, with the symmetric part of the shear stress.
pub fn cell_stress_ratio(fields: &Fields, c: usize) -> f64 {
    -0.5 * (fields.get(c, F::Sxy) + fields.get(c, F::Syx)) / fields.get(c, F::Syy)
}

/// Mean of −σxy/σyy over the kept cells (error: the errors' mean, as `bulk`).
pub fn stress_ratio(fields: &Fields, keep: &[bool]) -> Estimate {
    let cells: Vec<usize> = (0..keep.len())
        .filter(|&c| keep[c] && fields.get(c, F::Syy) > 0.0)
        .collect();
    let n = cells.len().max(1) as f64;
    let mut value = 0.0;
    let mut error = 0.0;
    for &c in &cells {
        let (sxy, syy) = (
            0.5 * (fields.get(c, F::Sxy) + fields.get(c, F::Syx)),
            fields.get(c, F::Syy),
        );
        let r = cell_stress_ratio(fields, c);
        value += r;
        let (esxy, esyy) = (fields.err(c, F::Sxy), fields.err(c, F::Syy));
        let (a, b) = (esxy / sxy, esyy / syy);
        let e = r.abs() * (a * a + b * b).sqrt();
        if e.is_finite() {
            error += e;
        }
    }
    Estimate {
        value: value / n,
        error: error / n,
    }
}

/// H^{3/2} − (H − y')^{3/2} with y' = y − base and H = surface − base: the shape of Bagnold's
/// profile (the fit's second basis function).
fn bagnold_basis(surface: f64, y: f64) -> f64 {
    let h = surface - BASE_TOP;
    let depth = (h - (y - BASE_TOP)).max(0.0);
    h * libm::sqrt(h) - depth * libm::sqrt(depth)
}

impl VelocityProfile {
    /// The fitted Bagnold profile at height `y` (None without a fit).
    pub fn fitted_at(&self, y: f64) -> Option<f64> {
        self.fit
            .map(|f| f.values[0] + f.values[1] * bagnold_basis(self.surface, y))
    }
}

impl Beverloo {
    /// The fitted discharge rate at orifice `d` (grains per √(d/g)).
    pub fn rate(&self, d: f64) -> f64 {
        self.c.value * libm::pow((d - self.k.value).max(0.0), 1.5)
    }
}

fn incline_profile(fields: &Fields) -> VelocityProfile {
    let g = &fields.grid;
    // The incline's grid is one column of 1 d bins.
    let surface = surface_heights(fields)[0];
    let (mut y, mut vx, mut vx_err) = (Vec::new(), Vec::new(), Vec::new());
    for iy in 0..g.ny {
        let c = iy as usize * g.nx as usize;
        let yc = g.center(0, iy).1;
        if yc > BASE_TOP && yc <= surface && fields.get(c, F::Rho) > 0.0 {
            y.push(yc);
            vx.push(fields.get(c, F::Vx));
            vx_err.push(fields.err(c, F::Vx));
        }
    }
    // Bagnold: linear in (v_b, A) for the measured surface height; fitted away from the
    // surface layer (2 d), where the density falls and the profile is not Bagnold's.
    let rows: Vec<([f64; 2], f64, f64)> = y
        .iter()
        .zip(&vx)
        .zip(&vx_err)
        .filter(|((yc, _), _)| **yc < surface - 2.0)
        .map(|((yc, v), e)| {
            let sigma = if e.is_finite() && *e > 0.0 { *e } else { 1.0 };
            ([1.0, bagnold_basis(surface, *yc)], *v, sigma)
        })
        .collect();
    let fit = fit_linear(&rows).ok();
    let mean = vx.iter().sum::<f64>() / vx.len().max(1) as f64;
    let top = vx.last().copied().unwrap_or(f64::NAN);
    VelocityProfile {
        mean_over_surface: mean / top,
        y,
        vx,
        vx_err,
        surface,
        fit,
    }
}

/// Grains per unit time through horizontal lines of the silo's bulk (from 5 d above the base
/// to 10 d below the fill): in steady discharge with reinsertion every line carries the same
/// flux, so their mean is the discharge rate; the error is the median of the lines' errors
/// (robust to a line crossing a nearly empty cell, whose velocity error is meaningless).
pub fn discharge_rate(fields: &Fields, silo: &SiloGeometry, polydispersity: f64) -> Estimate {
    let g = &fields.grid;
    let delta = polydispersity;
    // Mass of a grain of mean size (diameters uniform in [1 − δ, 1 + δ]): ⟨D²⟩ = 1 + δ²/3.
    let grain_mass = 1.0 + delta * delta / 3.0;
    let nx = g.nx as usize;
    let (mut sum, mut errs) = (0.0, Vec::new());
    for iy in 0..g.ny {
        let yc = g.center(0, iy).1;
        if yc < 5.0 || yc > silo.fill_height - 10.0 {
            continue;
        }
        let (mut flux, mut var) = (0.0, 0.0);
        for ix in 0..nx {
            let c = iy as usize * nx + ix;
            let rho = fields.get(c, F::Rho);
            if rho > 0.0 {
                flux += -rho * fields.get(c, F::Vy) * g.dx();
                let e = rho * fields.err(c, F::Vy) * g.dx();
                if e.is_finite() {
                    var += e * e;
                }
            }
        }
        sum += flux / grain_mass;
        errs.push(var.sqrt() / grain_mass);
    }
    let n = errs.len().max(1) as f64;
    errs.sort_by(f64::total_cmp);
    Estimate {
        value: sum / n,
        error: errs.get(errs.len() / 2).copied().unwrap_or(f64::NAN),
    }
}

/// The fits of one geometry (or of all data pooled).
#[derive(Clone, Debug)]
pub struct GeometryFits {
    pub name: String,
    pub points: usize,
    pub mu: Result<FitResult, String>,
    pub phi: Result<FitResult, String>,
    /// Jackknife over blocks, when measured.
    pub jackknife: Option<Jackknife>,
}

/// The delete-one-block jackknife of a geometry's two fits: each leave-one-out parameter set
/// and the resulting standard errors.
#[derive(Clone, Debug, PartialEq)]
pub struct Jackknife {
    pub mu_samples: Vec<Vec<f64>>,
    pub phi_samples: Vec<Vec<f64>>,
    pub mu_errors: Vec<f64>,
    pub phi_errors: Vec<f64>,
}

/// σ² = (B − 1)/B Σ (θ_k − θ̄)² of each of `samples`' columns.
fn jackknife_spread(samples: &[Vec<f64>], columns: usize) -> Vec<f64> {
    let n = samples.len() as f64;
    (0..columns)
        .map(|j| {
            let mean = samples.iter().map(|s| s[j]).sum::<f64>() / n;
            let ss = samples
                .iter()
                .map(|s| (s[j] - mean) * (s[j] - mean))
                .sum::<f64>();
            ((n - 1.0) / n * ss).sqrt()
        })
        .collect()
}

impl Jackknife {
    /// The jackknife standard error of the fitted curve `fit` at `x` (a confidence band).
    pub fn band(fit: &FitResult, samples: &[Vec<f64>], x: f64) -> f64 {
        let values: Vec<Vec<f64>> = samples
            .iter()
            .map(|p| {
                let mut f = fit.clone();
                f.values = p.clone();
                vec![f.value_at(x)]
            })
            .collect();
        jackknife_spread(&values, 1)[0]
    }
}

pub fn fit_points(name: &str, points: &[&CellPoint]) -> GeometryFits {
    // (x = I, y = the quantity, sigma = its error)
    let against_i = |y: fn(&CellPoint) -> Estimate| -> Vec<Point> {
        points
            .iter()
            .map(|p| Point {
                x: p.inertial.value,
                y: y(p).value,
                sigma: y(p).error,
                sigma_x: p.inertial.error,
            })
            .collect()
    };
    let (mu, phi) = fit_laws(against_i(|p| p.mu), against_i(|p| p.phi));
    GeometryFits {
        name: name.to_string(),
        points: points.len(),
        mu: mu.map_err(|e| e.to_string()),
        phi: phi.map_err(|e| e.to_string()),
        jackknife: None,
    }
}

/// The one fit policy of μ(I) and φ(I) (`reproduce` and `grains fit`): effective variance with
/// the points' I errors, a missing y error replaced by the median of the others, points with
/// I ≤ 0 or a non-finite value left out.
pub fn fit_laws(
    mu: Vec<Point>,
    phi: Vec<Point>,
) -> (
    Result<FitResult, grains::EngineError>,
    Result<FitResult, grains::EngineError>,
) {
    (fit_mu_law(mu), fit_phi_of_i(&sanitize(phi)))
}

/// The μ(I) fit of the one fit policy (`fit_laws`, the calibration's per-run bulk points too):
/// a point without an error gets the median error of the others, points without a positive,
/// finite I are dropped.
pub fn fit_mu_law(points: Vec<Point>) -> Result<FitResult, grains::EngineError> {
    fit_mu_of_i(&sanitize(points))
}

/// A fitted parameter whose relative (jackknife) error reaches this is reported as not
/// determined (the intruder's pooled I₀ in the report).
pub const UNDETERMINED_RELATIVE_ERROR: f64 = 0.5;

/// A fitted parameter is determined by the data when its error is below
/// `UNDETERMINED_RELATIVE_ERROR` of its value: the one rule of the fits, the claims and the report.
pub fn determined(value: f64, error: f64) -> bool {
    value != 0.0 && (error / value).abs() < UNDETERMINED_RELATIVE_ERROR
}

/// Relative tolerance of the incline's momentum-balance test (plus twice the measured error).
pub const MOMENTUM_TOLERANCE: f64 = 0.03;

/// Bulk I below which a layer counts as creeping, not flowing (the slowest steady layer of the
/// quick profile, 13.5°, has I ≈ 0.010).
pub const MIN_INERTIAL: f64 = 1e-3;

/// A layer whose bulk I is below `MIN_INERTIAL` creeps: it is not the dense flow the paper
/// averages.
pub fn creep_exclusion(inertial: Estimate) -> Option<String> {
    (inertial.value.is_finite() && inertial.value < MIN_INERTIAL).then(|| {
        format!(
            "creeping, not flowing: bulk I = {:.2e} below {MIN_INERTIAL:.0e}",
            inertial.value
        )
    })
}

/// Why an incline at `theta` with bulk −σxy/σyy = `ratio` is not in steady flow, if it is not.
pub fn momentum_exclusion(theta: f64, ratio: Estimate) -> Option<String> {
    let tan = libm::tan(theta.to_radians());
    let off = (ratio.value - tan).abs() > MOMENTUM_TOLERANCE * tan + 2.0 * ratio.error;
    (ratio.value.is_finite() && off).then(|| {
        format!(
            "not in momentum balance: bulk −σxy/σyy = {:.4} ± {:.4} against tan θ = {tan:.4}",
            ratio.value, ratio.error
        )
    })
}

/// One bulk quantity of a case at a wider kernel against the case's own width.
#[derive(Clone, Debug, PartialEq)]
pub struct WidthComparison {
    pub case: String,
    pub quantity: &'static str,
    pub width: f64,
    pub value: Estimate,
    pub base_width: f64,
    pub reference: Estimate,
}

/// Widths the paper says leave the results unchanged (w = 1–5 d): each case's fields again on
/// grids 2, 3 and 5 times wider than its own (exact coarsening of its sums, `cg::coarsen`), up
/// to 5 d. Each width is compared over one fixed area, so that only the kernel changes: the
/// wide cells whose whole footprint is kept at the case's own width (`common_region`), against
/// the case's own cells inside those footprints. Bulk μ, φ, I, f and the fluctuation velocity u
/// (which a wider cell raises by the mean flow's variation across it) are compared.
pub fn width_comparisons(
    case: &Case,
    acc: &Accumulator,
    filters: &FilterOptions,
) -> Vec<WidthComparison> {
    let Ok(base) = analyse_case(case, acc, filters) else {
        return Vec::new();
    };
    if base.points.is_empty() {
        return Vec::new();
    }
    let w0 = acc.header.grid.dy;
    let mut out = Vec::new();
    for k in [2u32, 3, 5] {
        let width = w0 * k as f64;
        if width > 5.0 + 1e-9 {
            continue;
        }
        let Some(coarse) = grains::cg::coarsen::coarsen(acc, k) else {
            continue;
        };
        let Ok(wide) = analyse_case(case, &coarse, filters) else {
            continue;
        };
        let (wide_cells, own_cells) = common_region(&acc.header.grid, k, &base.keep);
        if !wide_cells.iter().any(|&c| c) {
            continue;
        }
        for (quantity, f) in [
            ("mu", F::Mu),
            ("phi", F::Phi),
            ("I", F::Inertial),
            ("f", F::Fluidity),
            ("u", F::U),
        ] {
            out.push(WidthComparison {
                case: case.name.clone(),
                quantity,
                width,
                value: bulk(&wide.fields, &wide_cells, f),
                base_width: w0,
                reference: bulk(&base.fields, &own_cells, f),
            });
        }
    }
    out
}

/// The area a kernel-width comparison averages over: the cells of the grid `k` times wider
/// (`cg::coarsen::coarse_grid`) whose every fine cell is in `keep`, and the fine cells they
/// cover. Masks on the coarse and the fine grid, cell-major.
pub fn common_region(fine: &CgGrid, k: u32, keep: &[bool]) -> (Vec<bool>, Vec<bool>) {
    let Some(coarse) = grains::cg::coarsen::coarse_grid(fine, k) else {
        return (Vec::new(), vec![false; keep.len()]);
    };
    let kx = fine.nx / coarse.nx;
    let fine_of = |cx: u32, cy: u32| {
        (cy * k..(cy + 1) * k).flat_map(move |iy| {
            (cx * kx..(cx + 1) * kx).map(move |ix| (iy * fine.nx + ix) as usize)
        })
    };
    let mut wide = vec![false; coarse.cells()];
    let mut own = vec![false; keep.len()];
    for cy in 0..coarse.ny {
        for cx in 0..coarse.nx {
            if fine_of(cx, cy).all(|c| keep[c]) {
                wide[(cy * coarse.nx + cx) as usize] = true;
                fine_of(cx, cy).for_each(|c| own[c] = true);
            }
        }
    }
    (wide, own)
}

/// Parameter errors of the μ(I) and φ(I) fits of `cases` (one geometry, or all pooled) from a
/// delete-one-block jackknife: block k of every case (a time block of a single run, or replica
/// k) is left out together, the fields, filters and fits redone, and the spread of the
/// parameters gives σ² = (B − 1)/B Σ (θ_k − θ̄)². Neighbouring cells of one run are correlated,
/// so the formal errors (cells independent) are too small; this one is not (blocks are
/// independent to the extent that they are longer than the flow's correlation time). None with
/// fewer than 3 blocks or when any leave-one-out fit fails.
pub fn jackknife_errors(
    name: &str,
    cases: &[(&Case, &Accumulator)],
    filters: &FilterOptions,
) -> Option<Jackknife> {
    let blocks = cases.iter().map(|(_, a)| a.blocks.len()).min()?;
    if blocks < 3 {
        return None;
    }
    let mut mu = Vec::new();
    let mut phi = Vec::new();
    for k in 0..blocks {
        let mut results = Vec::new();
        for (case, acc) in cases {
            let mut held_out = (*acc).clone();
            held_out.blocks.remove(k);
            let r = analyse_case(case, &held_out, filters).ok()?;
            if r.steady_blocks > 0 {
                results.push(r);
            }
        }
        let points: Vec<&CellPoint> = results.iter().flat_map(|r| r.points.iter()).collect();
        let fits = fit_points(name, &points);
        mu.push(fits.mu.ok()?.values);
        phi.push(fits.phi.ok()?.values);
    }
    Some(Jackknife {
        mu_errors: jackknife_spread(&mu, 3),
        phi_errors: jackknife_spread(&phi, 3),
        mu_samples: mu,
        phi_samples: phi,
    })
}

/// Points with a missing error (a single block) get the median error of the others, so one
/// bad cell cannot dominate a weighted fit.
fn sanitize(mut pts: Vec<Point>) -> Vec<Point> {
    let mut errs: Vec<f64> = pts
        .iter()
        .map(|p| p.sigma)
        .filter(|s| s.is_finite() && *s > 0.0)
        .collect();
    errs.sort_by(f64::total_cmp);
    let fallback = errs.get(errs.len() / 2).copied().unwrap_or(1.0);
    for p in &mut pts {
        if !(p.sigma.is_finite() && p.sigma > 0.0) {
            p.sigma = fallback;
        }
    }
    pts.retain(|p| p.x.is_finite() && p.x > 0.0 && p.y.is_finite());
    pts
}

/// Beverloo's law W = C (D − k)^{3/2}: k by golden-section search on the weighted residual,
/// C linear for each k; errors from the linearised fit at the optimum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beverloo {
    pub c: Estimate,
    pub k: Estimate,
    pub chi2_reduced: f64,
}

pub fn fit_beverloo(data: &[(f64, Estimate)]) -> Option<Beverloo> {
    if data.len() < 3 {
        return None;
    }
    let d_min = data.iter().map(|(d, _)| *d).fold(f64::INFINITY, f64::min);
    let sigma = |e: &Estimate| {
        if e.error.is_finite() && e.error > 0.0 {
            e.error
        } else {
            1.0
        }
    };
    let solve_c = |k: f64| -> (f64, f64) {
        let (mut num, mut den) = (0.0, 0.0);
        for (d, w) in data {
            let g = libm::pow(d - k, 1.5);
            let s2 = sigma(w) * sigma(w);
            num += g * w.value / s2;
            den += g * g / s2;
        }
        let c = num / den;
        let chi2: f64 = data
            .iter()
            .map(|(d, w)| {
                let r = (w.value - c * libm::pow(d - k, 1.5)) / sigma(w);
                r * r
            })
            .sum();
        (c, chi2)
    };
    let (mut a, mut b) = (-5.0f64, d_min - 0.5);
    let phi = 0.5 * (libm::sqrt(5.0) - 1.0);
    for _ in 0..100 {
        let (x1, x2) = (b - phi * (b - a), a + phi * (b - a));
        if solve_c(x1).1 < solve_c(x2).1 {
            b = x2;
        } else {
            a = x1;
        }
    }
    let k = 0.5 * (a + b);
    let (c, chi2) = solve_c(k);
    let dof = (data.len() - 2) as f64;
    // Linearised errors: Jacobian of the model in (C, k) at the optimum.
    let rows: Vec<([f64; 2], f64, f64)> = data
        .iter()
        .map(|(d, w)| {
            let g = libm::pow(d - k, 1.5);
            let dg = -1.5 * libm::sqrt(d - k) * c;
            ([g, dg], w.value, sigma(w))
        })
        .collect();
    let lin = fit_linear(&rows).ok()?;
    let scale = (chi2 / dof).max(1e-300).sqrt();
    Some(Beverloo {
        c: Estimate {
            value: c,
            error: lin.errors_unscaled[0] * scale,
        },
        k: Estimate {
            value: k,
            error: lin.errors_unscaled[1] * scale,
        },
        chi2_reduced: chi2 / dof,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::plan::{cases, Profile};
    use grains::cg::accumulator::Block;
    use grains::cg::averaging::{Averaging, AveragingPlan};
    use grains::world::World;

    /// The blocks the verdicts use are the steady ones, and so are those the u² split reads:
    /// a replica that never became steady (here flowing 5 √(g d) faster than the others) is
    /// left out, and the between-replica share is the steady replicas' alone; with no steady
    /// replica every block is kept.
    #[test]
    fn only_steady_blocks_are_used_and_the_split_ignores_a_transient_replica() {
        use crate::ensemble_stats::fluctuation_split::{fluctuation_split, tests::wandering};
        use grains::cg::accumulator::BlockKind;
        let kind = BlockKind::Replica { total: 4 };
        let steady_only = wandering(&[0.1, -0.1, 0.1], 200.0, kind);
        let mut with_transient = wandering(&[0.1, -0.1, 0.1, 5.0], 200.0, kind);
        with_transient.blocks[3].steady = Some(false);
        let (used, count) = steady_blocks(&with_transient);
        assert_eq!((used.blocks.len(), count), (3, 3));
        let region = [true; 8];
        let share = |acc: &Accumulator| fluctuation_split(acc, 1.0, &region).replicas.unwrap();
        assert_eq!(share(&used).u2_between, share(&steady_only).u2_between);
        let (all, kept) = (share(&with_transient).u2_between, share(&used).u2_between);
        assert!(all > 0.9 && kept < 0.2, "{all} against {kept}");
        for b in &mut with_transient.blocks {
            b.steady = Some(false);
        }
        assert_eq!(steady_blocks(&with_transient), (with_transient.clone(), 0));
    }

    #[test]
    fn an_incline_out_of_momentum_balance_is_excluded() {
        let tan = libm::tan(13.5f64.to_radians());
        let e = |value: f64, error: f64| Estimate { value, error };
        assert!(momentum_exclusion(13.5, e(tan, 0.001)).is_none());
        assert!(
            momentum_exclusion(13.5, e(1.02 * tan, 0.001)).is_none(),
            "within 3 %"
        );
        // The slowly stopping layer of the calibration scan (γ_t = 1000 at 13.5°).
        let stopping = momentum_exclusion(13.5, e(0.2657, 0.0039)).unwrap();
        assert!(stopping.contains("momentum balance"), "{stopping}");
        assert!(
            momentum_exclusion(13.5, e(0.2657, 0.02)).is_none(),
            "within 2σ"
        );
    }

    /// The tiny profile's incline case, its built world and a one-block averaging header.
    fn tiny_incline() -> (Case, World, grains::cg::Header) {
        let case = cases(Profile::Tiny)
            .into_iter()
            .find(|c| c.geometry == SceneKind::Incline)
            .unwrap();
        let spec = case.spec(Profile::Tiny).unwrap();
        let world = spec.build().unwrap();
        let plan = AveragingPlan {
            settle_time: 0.0,
            average_time: 1.0,
            sample_every: 0.1,
            cg_width: 1.0,
            kernel: grains::cg::kernel::KernelShape::Box,
            spacing: None,
            time_blocks: 1,
            steady: None,
            steady_reference: None,
        };
        let header = Averaging::new(&spec, &world, &plan).unwrap().acc.header;
        (case, world, header)
    }

    /// A block that did not meet the steady criterion is not averaged: the case's fields are
    /// those of its steady blocks alone, and a case with no steady block keeps no cell.
    #[test]
    fn a_non_steady_block_is_not_averaged() {
        let (case, mut world, header) = tiny_incline();
        let grid = header.grid.clone();
        let block = |index: u64, steady: bool, world: &mut World| {
            world.run(2000).unwrap();
            let mut b = Block::new(index, &grid, 0.0, Some(steady));
            b.sample(world, &grid);
            b
        };
        let a = block(0, true, &mut world);
        let b = block(1, true, &mut world);
        let transient = block(2, false, &mut world);
        let acc = |blocks: Vec<Block>| Accumulator {
            header: header.clone(),
            blocks,
        };
        let opts = FilterOptions::default();
        let steady_only = analyse_case(&case, &acc(vec![a.clone(), b.clone()]), &opts).unwrap();
        let with_transient =
            analyse_case(&case, &acc(vec![a.clone(), b, transient.clone()]), &opts).unwrap();
        assert_eq!(with_transient.steady_blocks, 2);
        assert_eq!(with_transient.blocks, 3);
        assert_eq!(
            with_transient
                .fields
                .value
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>(),
            steady_only
                .fields
                .value
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        );
        let none = analyse_case(&case, &acc(vec![transient]), &opts).unwrap();
        assert_eq!(none.steady_blocks, 0);
        assert!(none.points.is_empty() && !none.keep.iter().any(|&k| k));
    }

    /// A wide cell enters the comparison only when its whole footprint is kept, and brings
    /// exactly that footprint with it.
    #[test]
    fn the_width_comparison_area_is_whole_footprints_of_kept_cells() {
        let fine = CgGrid {
            period: 4.0,
            nx: 4,
            y0: 0.0,
            ny: 4,
            dy: 1.0,
        };
        // Rows 0–1 fully kept, row 2 kept but for one cell, row 3 not kept.
        let mut keep = vec![true; 16];
        keep[9] = false;
        keep[12..].iter_mut().for_each(|k| *k = false);
        let (wide, own) = common_region(&fine, 2, &keep);
        assert_eq!(wide, vec![true, true, false, false]);
        let expected: Vec<bool> = (0..16).map(|c| c < 8).collect();
        assert_eq!(own, expected);
        // Too wide for the grid: nothing to compare.
        let (wide, own) = common_region(&fine, 5, &keep);
        assert!(wide.is_empty() && !own.iter().any(|&c| c));
    }

    /// Over one fixed area the area fraction is additive, so φ at every wider kernel equals
    /// the case's own to round-off; the old comparison (bulk over each width's own kept cells)
    /// mixed a change of area into the change of kernel.
    #[test]
    fn the_kernel_width_comparison_holds_the_area_fixed() {
        let (case, mut world, header) = tiny_incline();
        let blocks = (0..3)
            .map(|k| {
                world.run(1000).unwrap();
                let mut b = Block::new(k, &header.grid, 0.0, Some(true));
                b.sample(&world, &header.grid);
                b
            })
            .collect();
        let acc = Accumulator { header, blocks };
        let widths = width_comparisons(&case, &acc, &FilterOptions::default());
        let phi: Vec<&WidthComparison> = widths.iter().filter(|c| c.quantity == "phi").collect();
        assert!(!phi.is_empty(), "no width compared");
        for c in &phi {
            let rel = (c.value.value - c.reference.value).abs() / c.reference.value;
            assert!(rel < 1e-12, "φ at w = {}: {rel:e}", c.width);
        }
        assert!(widths.iter().any(|c| c.quantity == "u"));
    }
}
