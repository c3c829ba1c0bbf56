//! The reproduction's figures (SVG + PNG each) from the analysed cases: Fig. 1 snapshots,
//! Fig. 2 streamlines over ψ, Fig. 3 μ(I) and φ(I) with fits, Fig. 4 fluidity, S1/S2 maps of
//! ε and α, and the two charts beyond the paper (Beverloo, Bagnold profiles).

use crate::error::CliResult;
use crate::figures::chart::{Chart, Curve, Dash, Marker, Panel, Series};
use crate::figures::map::FieldMap;
use crate::figures::snapshot::Snapshot;
use crate::figures::{diverging, ramp, save};
use crate::files;
use grains::cg::fields::F;
use grains::cg::filters::{rheology_region, FilterOptions};
use grains::{SceneKind, World};
use grains_study::reproduce::analysis::{Beverloo, CaseResult, CellPoint, GeometryFits, Jackknife};
use grains_study::reproduce::streamlines;
use grains_study::reproduce::Profile;
use grains_study::rheology::FitResult;
use plotters::style::RGBColor;
use std::path::{Path, PathBuf};

/// One figure of the report: its name, caption and files.
pub struct FigureFile {
    pub name: String,
    pub caption: String,
    pub files: Vec<PathBuf>,
}

pub struct Inputs<'a> {
    pub profile: Profile,
    pub cases: &'a [CaseResult],
    pub fits: &'a [GeometryFits],
    pub beverloo: Option<Beverloo>,
    /// A state to draw per case (same order as `cases`).
    pub snapshots: &'a [Option<PathBuf>],
    /// The filters the kept cells passed.
    pub filters: FilterOptions,
}

/// How a case's points look: the geometry's marker, and a colour of the viridis-like ramp
/// spread over that geometry's cases (dark for the smallest θ or D_o, light for the largest):
/// one scheme that reads in grey and for colour-blind readers, the shape telling the
/// geometries apart.
fn case_style(cases: &[CaseResult], k: usize) -> (RGBColor, Marker) {
    let g = cases[k].case.geometry;
    let same: Vec<usize> = (0..cases.len())
        .filter(|&j| cases[j].case.geometry == g)
        .collect();
    let rank = same.iter().position(|&j| j == k).unwrap_or(0) as f64;
    // Up to 0.85: the ramp's last yellow is too pale on white.
    let t = if same.len() > 1 {
        0.85 * rank / (same.len() - 1) as f64
    } else {
        // A lone case per geometry (the tiny profile): a shade of its own each.
        match g {
            SceneKind::Incline => 0.1,
            SceneKind::Intruder => 0.45,
            _ => 0.75,
        }
    };
    (ramp(t), geometry_marker(g))
}

fn geometry_marker(g: SceneKind) -> Marker {
    match g {
        SceneKind::Incline => Marker::Circle,
        SceneKind::Intruder => Marker::Square,
        _ => Marker::Diamond,
    }
}

/// A geometry's fit line: black, its own dash (the band around it in grey, the same dash).
fn geometry_dash(g: SceneKind) -> Dash {
    match g {
        SceneKind::Incline => Dash::Dashed,
        SceneKind::Intruder => Dash::Dotted,
        _ => Dash::Solid,
    }
}

const FIT: RGBColor = RGBColor(0, 0, 0);
const BAND: RGBColor = RGBColor(150, 150, 150);

/// The case to show for a geometry: the preferred parameter, else the largest one.
fn pick(cases: &[CaseResult], g: SceneKind, preferred: f64) -> Option<usize> {
    let of: Vec<usize> = (0..cases.len())
        .filter(|&k| cases[k].case.geometry == g)
        .collect();
    of.iter()
        .copied()
        .find(|&k| cases[k].case.parameter == preferred)
        .or_else(|| of.last().copied())
}

fn series_of(
    cases: &[CaseResult],
    x: impl Fn(&CellPoint) -> f64,
    y: impl Fn(&CellPoint) -> (f64, f64),
) -> Vec<Series> {
    (0..cases.len())
        .map(|k| {
            // Every shade decoded: one legend row per case.
            let label = format!(
                "{} {}",
                cases[k].case.geometry.name(),
                cases[k].case.label()
            );
            let (color, marker) = case_style(cases, k);
            Series {
                label,
                color,
                marker,
                points: cases[k]
                    .points
                    .iter()
                    .map(|p| {
                        let (v, err) = y(p);
                        (x(p), v, err)
                    })
                    .collect(),
                size: 3,
            }
        })
        .collect()
}

fn i_range(cases: &[CaseResult], g: SceneKind) -> Option<(f64, f64)> {
    let (lo, hi) = cases
        .iter()
        .filter(|c| c.case.geometry == g)
        .flat_map(|c| c.points.iter())
        .map(|p| p.inertial.value)
        .filter(|i| i.is_finite() && *i > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(a, b), i| (a.min(i), b.max(i)));
    (lo.is_finite() && hi > lo).then_some((lo, hi))
}

/// The fitted law over `range` (log-spaced).
fn model_curve(fit: &FitResult, (lo, hi): (f64, f64)) -> Vec<(f64, f64)> {
    (0..=60)
        .map(|k| {
            let i = lo * (hi / lo).powf(k as f64 / 60.0);
            (i, fit.value_at(i))
        })
        .collect()
}

fn fit_note(g: &str, fit: &Result<FitResult, String>) -> String {
    match fit {
        Ok(f) => {
            let params: Vec<String> = f
                .names
                .iter()
                .zip(f.values.iter().zip(&f.errors))
                .map(|(n, (v, e))| format!("{n} = {v:.4} ± {e:.4}"))
                .collect();
            format!("{g}: {}  (χ²_red {:.2})", params.join(", "), f.chi2_reduced)
        }
        Err(e) => format!("{g}: no fit ({})", e.chars().take(60).collect::<String>()),
    }
}

fn fit_curves(inputs: &Inputs, mu: bool) -> (Vec<Curve>, Vec<String>) {
    let mut curves = Vec::new();
    let mut notes = Vec::new();
    for f in inputs.fits.iter().filter(|f| f.name != "all") {
        let g = match f.name.as_str() {
            "incline" => SceneKind::Incline,
            "intruder" => SceneKind::Intruder,
            _ => SceneKind::Silo,
        };
        let fit = if mu { &f.mu } else { &f.phi };
        notes.push(fit_note(&f.name, fit));
        if let (Ok(r), Some(range)) = (fit, i_range(inputs.cases, g)) {
            let line = model_curve(r, range);
            // The fit's ±1σ confidence band from the jackknife over blocks, as two thin lines.
            if let Some(j) = &f.jackknife {
                let samples = if mu { &j.mu_samples } else { &j.phi_samples };
                for sign in [-1.0, 1.0] {
                    curves.push(Curve {
                        label: if sign > 0.0 {
                            format!("{} ±1σ (jackknife)", f.name)
                        } else {
                            String::new()
                        },
                        color: BAND,
                        points: line
                            .iter()
                            .map(|&(i, y)| (i, y + sign * Jackknife::band(r, samples, i)))
                            .collect(),
                        dash: geometry_dash(g),
                    });
                }
            }
            curves.push(Curve {
                label: format!("{} fit", f.name),
                color: FIT,
                points: line,
                dash: geometry_dash(g),
            });
        }
    }
    (curves, notes)
}

/// Records a written figure with its caption.
fn push(out: &mut Vec<FigureFile>, name: &str, caption: String, files: Vec<PathBuf>) {
    out.push(FigureFile {
        name: name.to_string(),
        caption,
        files,
    });
}

/// Saves a chart as `name` and records it: `text`, then what its layout says of the points
/// beyond its axes (with their count), then the profile's caption.
fn push_chart(
    dir: &Path,
    out: &mut Vec<FigureFile>,
    name: &str,
    fig: &Chart,
    text: String,
    profile: &str,
) -> CliResult<()> {
    let beyond = fig.layout().outside_note();
    let caption = [text, beyond, profile.to_string()]
        .into_iter()
        .filter(|t| !t.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    let files = save(fig, &dir.join(name))?;
    push(out, name, caption, files);
    Ok(())
}

pub fn make_all(dir: &Path, inputs: &Inputs) -> CliResult<Vec<FigureFile>> {
    files::create_dir(dir)?;
    let mut out = Vec::new();
    for figure in [
        snapshots,
        maps,
        fig3a,
        fig3b,
        fig4,
        beverloo,
        incline_profiles,
    ] {
        figure(dir, inputs, &mut out)?;
    }
    Ok(out)
}

/// Fig. 1: a snapshot of each geometry's reference case.
fn snapshots(dir: &Path, inputs: &Inputs, out: &mut Vec<FigureFile>) -> CliResult<()> {
    let caption = inputs.profile.caption().to_string();
    let cases = inputs.cases;
    // Fig. 1: snapshots.
    for (g, preferred, tag) in [
        (SceneKind::Incline, 19.5, "a"),
        (SceneKind::Intruder, 19.5, "b"),
        (SceneKind::Silo, 20.0, "c"),
    ] {
        let Some(k) = pick(cases, g, preferred) else {
            continue;
        };
        let Some(path) = inputs.snapshots[k].as_ref().filter(|p| p.exists()) else {
            continue;
        };
        let ck = files::read_checkpoint(path)?;
        let world = World::restore(&ck)?;
        let fig = Snapshot {
            world: &world,
            scene: ck.spec.kind(),
            color: "speed".into(),
            note: format!(" — {}", inputs.profile.tag()),
            view: None,
        };
        let name = format!("fig1{tag}-{}", cases[k].case.name);
        let files = save(&fig, &dir.join(&name))?;
        push(out, &name, format!("Fig. 1{tag}: snapshot of {} ({}), coloured by speed; fixed bodies grey; the arrow is gravity. {caption}", cases[k].case.name, cases[k].case.label()), files);
    }
    Ok(())
}

/// Fig. 2 and S1/S2: ψ with streamlines, ε and α maps of the silo and the intruder.
fn maps(dir: &Path, inputs: &Inputs, out: &mut Vec<FigureFile>) -> CliResult<()> {
    let caption = inputs.profile.caption().to_string();
    let cases = inputs.cases;
    // Fig. 2 and S1/S2: maps for the silo (D_o = 20 d) and the intruder (19.5°).
    for (g, preferred, tag) in [
        (SceneKind::Silo, 20.0, "a"),
        (SceneKind::Intruder, 19.5, "b"),
    ] {
        let Some(k) = pick(cases, g, preferred) else {
            continue;
        };
        case_maps(dir, &cases[k], tag, &caption, out)?;
    }
    Ok(())
}

/// The three maps of one case: ψ with streamlines over the whole flow, ε and α in the region
/// the rheology uses; each saved and listed with its caption.
fn case_maps(
    dir: &Path,
    c: &CaseResult,
    tag: &str,
    caption: &str,
    out: &mut Vec<FigureFile>,
) -> CliResult<()> {
    let grid = c.fields.grid.clone();
    let (y_window, seeds) = streamlines::seeds(&c.spec.geometry, &grid);
    let velocity = streamlines::Velocity::of(&c.fields);
    let traced = streamlines::trace_all(&velocity.on(&grid), &seeds);
    let ends: Vec<streamlines::End> = traced.iter().map(|t| t.1).collect();
    let ends = streamlines::describe_ends(&ends);
    let streamlines: Vec<Vec<(f64, f64)>> = traced.into_iter().map(|t| t.0).collect();
    let circles: Vec<(f64, f64, f64)> = c
        .spec
        .geometry
        .intruder()
        .map(|i| (i.x, i.height, i.radius))
        .into_iter()
        .collect();
    let region = rheology_region(&c.fields, &c.spec);
    let maps = [
        ("fig2", "ψ", flowing(c, F::Psi), (-1.0, 1.0), diverging as fn(f64) -> RGBColor, streamlines.clone(), "Fig. 2: streamlines over the flow-type parameter ψ (1 extension, 0 shear, −1 rotation)"),
        ("figS1", "ε = ∇·v/γ̇", in_region(c, &region, F::Dilation), (-0.1, 0.1), diverging, Vec::new(), "Fig. S1: scaled dilation rate ε = ∇·v/γ̇ in the rheology region"),
        ("figS2", "α (degrees)", in_region(c, &region, F::AlphaDeg), (0.0, 20.0), ramp, Vec::new(), "Fig. S2: angle α between the principal directions of σ and D in the rheology region"),
    ];
    for (fig, bar, values, range, colormap, lines, text) in maps {
        let name = format!("{fig}{tag}-{}", c.case.name);
        let note = if lines.is_empty() {
            String::new()
        } else {
            ends.clone()
        };
        let map = FieldMap {
            title: format!("{}: {}", c.case.name, bar),
            caption: caption.to_string(),
            grid: grid.clone(),
            values,
            range,
            colormap,
            colorbar_label: bar.to_string(),
            streamlines: lines,
            circles: circles.clone(),
            y_window,
            note: note.clone(),
        };
        let files = save(&map, &dir.join(&name))?;
        let note = if note.is_empty() {
            note
        } else {
            format!(" {note}")
        };
        push(
            out,
            &name,
            format!(
                "{text}; {} ({}).{note} {caption}",
                c.case.name,
                c.case.label()
            ),
            files,
        );
    }
    Ok(())
}

/// Field `f` per cell where there is mass (NaN elsewhere).
fn flowing(c: &CaseResult, f: F) -> Vec<f64> {
    streamlines::with_mass(&c.fields, |i| c.fields.get(i, f))
}

/// Field `f` per cell of `region` (NaN elsewhere).
fn in_region(c: &CaseResult, region: &[bool], f: F) -> Vec<f64> {
    let n = c.fields.grid.cells();
    (0..n)
        .map(|i| {
            if region[i] {
                c.fields.get(i, f)
            } else {
                f64::NAN
            }
        })
        .collect()
}

/// Fig. 3a: μ against I with the fits; inset μ against ψ.
fn fig3a(dir: &Path, inputs: &Inputs, out: &mut Vec<FigureFile>) -> CliResult<()> {
    let caption = inputs.profile.caption().to_string();
    let cases = inputs.cases;
    let (curves, notes) = fit_curves(inputs, true);
    let mu_psi: Vec<CaseResult> = cases
        .iter()
        .filter(|c| c.case.geometry != SceneKind::Incline)
        .cloned()
        .collect();
    let fig = Chart {
        main: Panel {
            title: "Fig. 3a: μ vs I".into(),
            x_label: "inertial number I (log scale)".into(),
            y_label: "μ = |τ|/P".into(),
            log_x: true,
            series: series_of(cases, |p| p.inertial.value, |p| (p.mu.value, p.mu.error)),
            curves,
            notes,
            legend: true,
            ..Panel::default()
        },
        inset: Some(Panel {
            title: "inset: μ vs ψ".into(),
            x_label: "ψ".into(),
            y_label: "μ".into(),
            // ψ is bounded: the whole range, so the silo's extensional exit (ψ → 1) shows.
            x_range: Some((-1.05, 1.05)),
            series: series_of(&mu_psi, |p| p.psi, |p| (p.mu.value, f64::NAN)),
            ..Panel::default()
        }),
        caption: caption.clone(),
    };
    let text = format!("Fig. 3a: μ against I in the kept cells of every case ({}), error bars ±1σ over blocks, with the μ(I) fit per geometry (black; its jackknife ±1σ band grey); marker shape: geometry, shade: θ or D_o; inset: μ against ψ over ψ ∈ [−1, 1] (silo and intruder).", super::filter_words(&inputs.filters));
    push_chart(dir, out, "fig3a-mu-I", &fig, text, &caption)
}

/// Fig. 3b: φ against I with the fits.
fn fig3b(dir: &Path, inputs: &Inputs, out: &mut Vec<FigureFile>) -> CliResult<()> {
    let caption = inputs.profile.caption().to_string();
    let cases = inputs.cases;
    let (curves, notes) = fit_curves(inputs, false);
    let fig = Chart {
        main: Panel {
            title: "Fig. 3b: φ vs I".into(),
            x_label: "inertial number I (log scale)".into(),
            y_label: "solid fraction φ".into(),
            log_x: true,
            series: series_of(cases, |p| p.inertial.value, |p| (p.phi.value, p.phi.error)),
            curves,
            notes,
            legend: true,
            ..Panel::default()
        },
        inset: None,
        caption: caption.clone(),
    };
    let text = "Fig. 3b: φ against I, error bars ±1σ over blocks, with the φ(I) = φ_m − b Iⁿ fit per geometry (black; its jackknife ±1σ band grey).".to_string();
    push_chart(dir, out, "fig3b-phi-I", &fig, text, &caption)
}

/// Fig. 4: the fluidity against φ; inset against I.
fn fig4(dir: &Path, inputs: &Inputs, out: &mut Vec<FigureFile>) -> CliResult<()> {
    let caption = inputs.profile.caption().to_string();
    let cases = inputs.cases;
    let fig = Chart {
        main: Panel {
            title: "Fig. 4: f = 1/(μT) vs φ".into(),
            x_label: "solid fraction φ".into(),
            y_label: "scaled fluidity f = 1/(μT), T = u/(γ̇d)".into(),
            series: series_of(
                cases,
                |p| p.phi.value,
                |p| (p.fluidity.value, p.fluidity.error),
            ),
            legend: true,
            ..Panel::default()
        },
        inset: Some(Panel {
            title: "inset: f vs I".into(),
            x_label: "I (log)".into(),
            y_label: "f".into(),
            log_x: true,
            series: series_of(
                cases,
                |p| p.inertial.value,
                |p| (p.fluidity.value, f64::NAN),
            ),
            ..Panel::default()
        }),
        caption: caption.clone(),
    };
    let text = "Fig. 4: scaled granular fluidity f = 1/(μT) against φ, error bars ±1σ over blocks; inset: against I.".to_string();
    push_chart(dir, out, "fig4-fluidity", &fig, text, &caption)
}

/// Beyond the paper: the silo discharge rate with Beverloo's law; inset: the residuals from
/// the law, where the ±1σ error bars (too small to see beside rates of tens to hundreds)
/// can be read.
fn beverloo(dir: &Path, inputs: &Inputs, out: &mut Vec<FigureFile>) -> CliResult<()> {
    let caption = inputs.profile.caption().to_string();
    let silo: Vec<&CaseResult> = inputs
        .cases
        .iter()
        .filter(|c| c.case.geometry == SceneKind::Silo)
        .collect();
    if !silo.iter().any(|c| c.discharge.is_some()) {
        return Ok(());
    }
    let points: Vec<(f64, f64, f64)> = silo
        .iter()
        .filter_map(|c| c.discharge.map(|w| (c.case.parameter, w.value, w.error)))
        .collect();
    let color = ramp(0.45);
    let rates = |points: Vec<(f64, f64, f64)>, label: &str| Series {
        label: label.into(),
        color,
        marker: Marker::Diamond,
        points,
        size: 5,
    };
    let mut curves = Vec::new();
    let mut notes = Vec::new();
    let mut inset = None;
    if let Some(b) = inputs.beverloo {
        let (lo, hi) = points.iter().fold((f64::INFINITY, 0.0f64), |(a, z), p| {
            (a.min(p.0), z.max(p.0))
        });
        curves.push(Curve {
            label: "Beverloo C (D_o − k d)^(3/2)".into(),
            color: FIT,
            points: (0..=40)
                .map(|j| {
                    let d = lo + (hi - lo) * j as f64 / 40.0;
                    (d, b.rate(d))
                })
                .collect(),
            dash: Dash::Dashed,
        });
        notes.push(format!(
            "k = {:.2} ± {:.2} d, C = {:.3} ± {:.3} grains/(√(d/g) d^1.5), χ²_red {:.2}",
            b.k.value, b.k.error, b.c.value, b.c.error, b.chi2_reduced
        ));
        let residuals = points
            .iter()
            .map(|&(d, w, err)| (d, w - b.rate(d), err))
            .collect();
        inset = Some(Panel {
            title: "inset: rate − Beverloo, ±1σ".into(),
            x_label: "D_o / d".into(),
            y_label: "residual".into(),
            series: vec![rates(residuals, "")],
            curves: vec![Curve {
                label: String::new(),
                color: FIT,
                points: vec![(lo, 0.0), (hi, 0.0)],
                dash: Dash::Dashed,
            }],
            ..Panel::default()
        });
    }
    let fig = Chart {
        main: Panel {
            title: "Silo discharge rate vs orifice".into(),
            x_label: "orifice D_o / d".into(),
            y_label: "discharge rate (grains per √(d/g))".into(),
            series: vec![rates(points.clone(), "mass flux through the bulk, ±1σ")],
            curves,
            notes,
            legend: true,
            ..Panel::default()
        },
        inset,
        caption: caption.clone(),
    };
    let errors: Vec<String> = points
        .iter()
        .filter(|p| p.2.is_finite())
        .map(|p| format!("{:.2}", p.2))
        .collect();
    let bars = if errors.is_empty() {
        "No rate has an error (a single block).".to_string()
    } else {
        // Whether the drawn bars are shorter than the markers (diameter 10 px).
        let hidden = fig
            .layout()
            .main
            .points
            .iter()
            .all(|p| p.bar.is_none_or(|(top, bottom)| bottom - top < 10));
        format!(
            "Error bars ±1σ (the median of the lines' flux errors: {}){}{}.",
            errors.join(", "),
            if hidden {
                ", shorter than the markers in the main panel"
            } else {
                ""
            },
            if fig.inset.is_some() {
                "; the inset shows the residuals from the law with them"
            } else {
                ""
            }
        )
    };
    let text = format!("Beyond the paper: silo discharge rate (the steady mass flux through horizontal lines of the bulk, in grains per √(d/g)) against D_o with Beverloo's law. {bars}");
    push_chart(dir, out, "beverloo", &fig, text, &caption)
}

/// Beyond the paper: incline velocity profiles with Bagnold fits.
fn incline_profiles(dir: &Path, inputs: &Inputs, out: &mut Vec<FigureFile>) -> CliResult<()> {
    let caption = inputs.profile.caption().to_string();
    let cases = inputs.cases;
    let incline: Vec<usize> = (0..cases.len())
        .filter(|&k| cases[k].case.geometry == SceneKind::Incline)
        .collect();
    if incline.is_empty() {
        return Ok(());
    }
    let mut series = Vec::new();
    let mut curves = Vec::new();
    let mut notes = Vec::new();
    for &k in &incline {
        let c = &cases[k];
        let Some(p) = &c.profile else { continue };
        let (color, marker) = case_style(cases, k);
        series.push(Series {
            label: c.case.label(),
            color,
            marker,
            points: p
                .y
                .iter()
                .zip(&p.vx)
                .map(|(y, v)| (*v, *y, f64::NAN))
                .collect(),
            size: 3,
        });
        if let Some(fit) = &p.fit {
            curves.push(Curve {
                label: format!("{} Bagnold fit", c.case.label()),
                color,
                points: p
                    .y
                    .iter()
                    .filter_map(|y| p.fitted_at(*y).map(|v| (v, *y)))
                    .collect(),
                dash: Dash::Dashed,
            });
            notes.push(format!(
                "{}°: v_base = {:.2}, A = {:.4}, ⟨v⟩/v_surface = {:.3}",
                c.case.parameter, fit.values[0], fit.values[1], p.mean_over_surface
            ));
        }
    }
    let fig = Chart {
        main: Panel {
            title: "Incline velocity profiles".into(),
            x_label: "v_x / √(gd)".into(),
            y_label: "height y / d".into(),
            series,
            curves,
            notes,
            legend: true,
            ..Panel::default()
        },
        inset: None,
        caption: caption.clone(),
    };
    let text = "Beyond the paper: incline velocity profiles v_x(y) (points, shade: θ) with Bagnold fits v_b + A (H^{3/2} − (H − y)^{3/2}) (dashed, the shade of their θ; Bagnold without slip has ⟨v⟩/v_surface = 3/5).".to_string();
    push_chart(dir, out, "incline-profiles", &fig, text, &caption)
}
