//! Coarse-graining kernels φ (Goldhirsch, Granular Matter 12, 239 (2010); Weinhart et al.,
//! Granular Matter 14, 289 (2012)): the box, a Gaussian cut at 3 w and the Lucy polynomial,
//! each normalised to ∫ φ = 1 in the dimension it is used in (2D on a grid of several
//! columns, 1D in y on a layer's single column), and the line integral ∫₀¹ φ(a + t d) dt that
//! weighs a contact's branch vector.
//!
//! What w is: the box's side (the window is w × w); the Gaussian's standard deviation (before
//! its cut at c = 3 w); the Lucy polynomial's standard deviation per coordinate, so that its
//! support is c = w √(56/5) ≈ 3.35 w in 2D and c = w √(21/2) ≈ 3.24 w in 1D (a Lucy and a
//! Gaussian of the same w smooth alike). Line integrals of the smooth kernels use a fixed
//! Gauss–Legendre rule on the part of the segment inside the support (split into pieces no
//! longer than w), so every float operation has a fixed order.

use crate::error::EngineError;
use serde::{Deserialize, Serialize};

/// The kernel's functional form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum KernelShape {
    /// Heaviside window of side w (the grains' exact areas inside it; see `accumulator`).
    Box,
    /// exp(−r²/2w²), cut at 3 w and normalised over the cut.
    Gaussian,
    /// The Lucy polynomial (1 + 3 r/c)(1 − r/c)³ on r < c.
    Lucy,
}

impl KernelShape {
    /// Every shape, in the order the command line lists them.
    pub const ALL: [KernelShape; 3] = [KernelShape::Box, KernelShape::Gaussian, KernelShape::Lucy];

    /// The command-line name (`--kernel`).
    pub fn name(self) -> &'static str {
        match self {
            KernelShape::Box => "box",
            KernelShape::Gaussian => "gaussian",
            KernelShape::Lucy => "lucy",
        }
    }

    /// The shape named `name` (`box`, `gaussian`, `lucy`).
    pub fn parse(name: &str) -> Result<KernelShape, EngineError> {
        KernelShape::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| EngineError::input("kernel", name, "box, gaussian or lucy"))
    }
}

/// A kernel: its shape and width w, in d.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Kernel {
    /// The functional form.
    pub shape: KernelShape,
    /// The width w, in d (see the module docs for what it is per shape).
    pub width: f64,
}

/// Gaussian cut at this many w.
const GAUSS_CUT: f64 = 3.0;
/// Lucy support over w in 2D, √(56/5): the per-coordinate standard deviation is then w.
const LUCY_CUT_2D: f64 = 3.346_640_106_136_302;
/// Lucy support over w in 1D, √(21/2).
const LUCY_CUT_1D: f64 = 3.240_370_349_203_93;

/// 8-point Gauss–Legendre nodes on [−1, 1] (positive half) and their weights: exact for
/// polynomials of degree 15.
const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// The dimension a kernel is normalised in: 2D on a grid of several columns, 1D (in y) on a
/// layer's single column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dim {
    /// ∫ φ dx dy = 1.
    Two,
    /// ∫ φ dy = 1.
    One,
}

impl Kernel {
    /// The box of side `width`: what every accumulator before format 6 used, at spacing = w.
    pub fn box_of(width: f64) -> Kernel {
        Kernel {
            shape: KernelShape::Box,
            width,
        }
    }

    /// Refuses a width outside 0.5 to 5 d (the range of `--cg-width`); `what` prefixes the
    /// field (the file, for a stored kernel).
    pub fn validate(&self, what: &str) -> Result<(), EngineError> {
        if !(self.width.is_finite() && (0.5..=5.0).contains(&self.width)) {
            return Err(EngineError::input(
                &format!("{what}cg_width"),
                self.width,
                "0.5 <= w <= 5 d",
            ));
        }
        Ok(())
    }

    /// The support radius c of a smooth kernel (the box's half side for the box), in d.
    pub fn cutoff(&self, dim: Dim) -> f64 {
        match (self.shape, dim) {
            (KernelShape::Box, _) => 0.5 * self.width,
            (KernelShape::Gaussian, _) => GAUSS_CUT * self.width,
            (KernelShape::Lucy, Dim::Two) => LUCY_CUT_2D * self.width,
            (KernelShape::Lucy, Dim::One) => LUCY_CUT_1D * self.width,
        }
    }

    /// The unnormalised profile at distance² `r2` (0 outside the support), for a smooth
    /// shape; `norm` makes it integrate to 1. The box is handled by exact geometry, not here.
    fn profile(&self, r2: f64, dim: Dim) -> f64 {
        let w = self.width;
        let c = self.cutoff(dim);
        if r2 >= c * c {
            return 0.0;
        }
        match self.shape {
            KernelShape::Gaussian => libm::exp(-r2 / (2.0 * w * w)),
            KernelShape::Lucy => {
                let q = r2.sqrt() / c;
                let one_minus = 1.0 - q;
                (1.0 + 3.0 * q) * one_minus * one_minus * one_minus
            }
            KernelShape::Box => unreachable!("the box is exact geometry"),
        }
    }

    /// 1 / ∫ profile: the factor that makes ∫ φ = 1 over the support.
    fn norm(&self, dim: Dim) -> f64 {
        let w = self.width;
        let c = self.cutoff(dim);
        match (self.shape, dim) {
            // ∫₀^{3w} 2πr e^{−r²/2w²} dr = 2π w² (1 − e^{−9/2}).
            (KernelShape::Gaussian, Dim::Two) => {
                1.0 / (2.0 * std::f64::consts::PI * w * w * (1.0 - libm::exp(-4.5)))
            }
            // ∫_{−3w}^{3w} e^{−y²/2w²} dy = w √(2π) erf(3/√2).
            (KernelShape::Gaussian, Dim::One) => {
                1.0 / (w
                    * (2.0 * std::f64::consts::PI).sqrt()
                    * libm::erf(GAUSS_CUT / std::f64::consts::SQRT_2))
            }
            // 2π c² ∫₀¹ q (1 + 3q)(1 − q)³ dq = π c² / 5.
            (KernelShape::Lucy, Dim::Two) => 5.0 / (std::f64::consts::PI * c * c),
            // 2 c ∫₀¹ (1 + 3q)(1 − q)³ dq = 4 c / 5.
            (KernelShape::Lucy, Dim::One) => 5.0 / (4.0 * c),
            (KernelShape::Box, _) => unreachable!("the box is exact geometry"),
        }
    }

    /// φ at the offset (x, y) from the kernel's centre, in 1/d² (2D) — a smooth shape only.
    pub fn density_2d(&self, x: f64, y: f64) -> f64 {
        self.profile(x * x + y * y, Dim::Two) * self.norm(Dim::Two)
    }

    /// φ at the offset y, in 1/d (1D) — a smooth shape only.
    pub fn density_1d(&self, y: f64) -> f64 {
        self.profile(y * y, Dim::One) * self.norm(Dim::One)
    }

    /// ∫₀¹ φ(a + t d) dt in 2D (1/d²): the weight of a branch vector from `a` (relative to the
    /// kernel's centre) along `d` — a smooth shape only.
    pub fn line_integral_2d(&self, a: (f64, f64), d: (f64, f64)) -> f64 {
        let c = self.cutoff(Dim::Two);
        let dd = d.0 * d.0 + d.1 * d.1;
        let ad = a.0 * d.0 + a.1 * d.1;
        let aa = a.0 * a.0 + a.1 * a.1;
        if dd == 0.0 {
            return self.density_2d(a.0, a.1);
        }
        // |a + t d|² < c² between the roots of dd t² + 2 ad t + aa − c².
        let disc = ad * ad - dd * (aa - c * c);
        if disc <= 0.0 {
            return 0.0;
        }
        let root = disc.sqrt();
        let (t0, t1) = (((-ad - root) / dd).max(0.0), ((-ad + root) / dd).min(1.0));
        if t1 <= t0 {
            return 0.0;
        }
        let length = dd.sqrt();
        if self.shape == KernelShape::Lucy {
            // Its r³ term is not smooth in t where the segment passes near the centre: exact.
            let h2 = (aa - ad * ad / dd).max(0.0);
            let t_near = -ad / dd;
            let (u0, u1) = ((t0 - t_near) * length, (t1 - t_near) * length);
            return self.norm(Dim::Two) * lucy_along_line(h2, u0, u1, c) / length;
        }
        self.norm(Dim::Two)
            * gauss_legendre(t0, t1, self.pieces((t1 - t0) * length), |t| {
                let (x, y) = (a.0 + t * d.0, a.1 + t * d.1);
                self.profile(x * x + y * y, Dim::Two)
            })
    }

    /// ∫₀¹ φ(a + t d) dt in 1D (1/d), a and d the y offset and extent — a smooth shape only.
    pub fn line_integral_1d(&self, a: f64, d: f64) -> f64 {
        let c = self.cutoff(Dim::One);
        if d == 0.0 {
            return self.density_1d(a);
        }
        let (p, q) = ((-c - a) / d, (c - a) / d);
        let (t0, t1) = (p.min(q).max(0.0), p.max(q).min(1.0));
        if t1 <= t0 {
            return 0.0;
        }
        let f = |t: f64| {
            let y = a + t * d;
            self.profile(y * y, Dim::One)
        };
        // Split where y crosses 0: on each side the Lucy polynomial is a polynomial in t of
        // degree 4 (integrated exactly), the Gaussian smooth anyway.
        let t_zero = -a / d;
        let mut total = 0.0;
        for (p, q) in [(t0, t_zero.clamp(t0, t1)), (t_zero.clamp(t0, t1), t1)] {
            if q > p {
                total += gauss_legendre(p, q, self.pieces((q - p) * d.abs()), f);
            }
        }
        self.norm(Dim::One) * total
    }

    /// Pieces of the Gauss–Legendre rule over a stretch of `length` d: none longer than w (on
    /// which the 8-point rule integrates the smooth kernels to round-off), at most 64.
    fn pieces(&self, length: f64) -> u32 {
        libm::ceil(length / self.width).clamp(1.0, 64.0) as u32
    }
}

/// ∫_{u0}^{u1} (1 + 3q)(1 − q)³ du with q = √(h² + u²)/c (r < c on the whole range): the
/// Lucy profile along a line at distance² `h2` from its centre, u the distance along it from
/// the closest point. Its terms 1 − 6q² + 8q³ − 3q⁴ integrate in closed form, the cubic by
/// ∫ (u² + h²)^{3/2} du = [u (2u² + 5h²) √(u² + h²) + 3h⁴ asinh(u/h)] / 8.
fn lucy_along_line(h2: f64, u0: f64, u1: f64, c: f64) -> f64 {
    let h = h2.sqrt();
    let cubic = |u: f64| {
        let tail = if h > 0.0 {
            3.0 * h2 * h2 * libm::asinh(u / h)
        } else {
            0.0
        };
        (u * (2.0 * u * u + 5.0 * h2) * (u * u + h2).sqrt() + tail) / 8.0
    };
    let du = u1 - u0;
    let (du3, du5) = (
        (u1 * u1 * u1 - u0 * u0 * u0) / 3.0,
        (libm::pow(u1, 5.0) - libm::pow(u0, 5.0)) / 5.0,
    );
    let square = h2 * du + du3;
    let fourth = h2 * h2 * du + 2.0 * h2 * du3 + du5;
    let (c2, c3) = (c * c, c * c * c);
    du - 6.0 * square / c2 + 8.0 * (cubic(u1) - cubic(u0)) / c3 - 3.0 * fourth / (c2 * c2)
}

/// ∫_{t0}^{t1} f on `pieces` equal pieces, each by the 8-point Gauss–Legendre rule, summed in a
/// fixed order.
fn gauss_legendre(t0: f64, t1: f64, pieces: u32, f: impl Fn(f64) -> f64) -> f64 {
    let h = (t1 - t0) / pieces as f64;
    let mut total = 0.0;
    for k in 0..pieces {
        let mid = t0 + (k as f64 + 0.5) * h;
        let half = 0.5 * h;
        let mut piece = 0.0;
        for (x, w) in GL_X.iter().zip(GL_W) {
            piece += w * (f(mid - half * x) + f(mid + half * x));
        }
        total += half * piece;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const SMOOTH: [KernelShape; 2] = [KernelShape::Gaussian, KernelShape::Lucy];

    fn kernel(shape: KernelShape, width: f64) -> Kernel {
        Kernel { shape, width }
    }

    /// ∫ φ = 1 and, for the Lucy polynomial, the per-coordinate variance is w² (what w means),
    /// both by a composite Gauss–Legendre rule in r (2D) or y (1D) to round-off.
    #[test]
    fn kernels_are_normalised_and_lucy_has_standard_deviation_w() {
        for shape in SMOOTH {
            for width in [0.5, 1.0, 2.5] {
                let k = kernel(shape, width);
                let c2 = k.cutoff(Dim::Two);
                let mass_2d = gauss_legendre(0.0, c2, 64, |r| 2.0 * PI * r * k.density_2d(r, 0.0));
                let var_2d = gauss_legendre(0.0, c2, 64, |r| PI * r * r * r * k.density_2d(r, 0.0));
                let c1 = k.cutoff(Dim::One);
                let mass_1d = gauss_legendre(-c1, c1, 64, |y| k.density_1d(y));
                let var_1d = gauss_legendre(-c1, c1, 64, |y| y * y * k.density_1d(y));
                assert!(
                    (mass_2d - 1.0).abs() < 1e-13,
                    "{shape:?} w {width}: {mass_2d}"
                );
                assert!(
                    (mass_1d - 1.0).abs() < 1e-13,
                    "{shape:?} w {width}: {mass_1d}"
                );
                if shape == KernelShape::Lucy {
                    assert!((var_2d / (width * width) - 1.0).abs() < 1e-13, "{var_2d}");
                    assert!((var_1d / (width * width) - 1.0).abs() < 1e-13, "{var_1d}");
                }
                assert_eq!(k.density_2d(c2, 0.0), 0.0, "nothing at the cutoff");
                assert_eq!(k.density_1d(-c1), 0.0);
            }
        }
        assert!((LUCY_CUT_2D * LUCY_CUT_2D - 56.0 / 5.0).abs() < 1e-14);
        assert!((LUCY_CUT_1D * LUCY_CUT_1D - 21.0 / 2.0).abs() < 1e-14);
    }

    /// The Gaussian's line integral has a closed form: along a segment at distance h from the
    /// centre, e^{−h²/2w²} × the 1D Gaussian integral (erf) over the part inside the cut.
    #[test]
    fn the_gaussian_line_integral_matches_its_closed_form() {
        let k = kernel(KernelShape::Gaussian, 0.8);
        let w = k.width;
        let c = k.cutoff(Dim::Two);
        let cases: [((f64, f64), (f64, f64)); 4] = [
            ((-0.6, 0.3), (1.1, 0.2)),
            ((0.1, -0.2), (0.0, 1.0)),
            ((-2.0, 0.5), (2.5, -0.7)),
            ((1.9, 1.2), (-0.9, -0.3)),
        ];
        for (a, d) in cases {
            let len = (d.0 * d.0 + d.1 * d.1).sqrt();
            let (ux, uy) = (d.0 / len, d.1 / len);
            // Coordinates along the segment: s = a·u (start), h = perpendicular distance.
            let s0 = a.0 * ux + a.1 * uy;
            let h = (a.0 * uy - a.1 * ux).abs();
            let half = (c * c - h * h).max(0.0).sqrt();
            let (lo, hi) = (s0.max(-half), (s0 + len).min(half));
            let erf = |s: f64| libm::erf(s / (w * std::f64::consts::SQRT_2));
            let exact = if hi > lo {
                k.norm(Dim::Two)
                    * libm::exp(-h * h / (2.0 * w * w))
                    * w
                    * (PI / 2.0).sqrt()
                    * (erf(hi) - erf(lo))
                    / len
            } else {
                0.0
            };
            let got = k.line_integral_2d(a, d);
            assert!(
                (got - exact).abs() < 1e-13 * exact.max(1e-3),
                "a {a:?} d {d:?}: {got} vs {exact}"
            );
        }
    }

    /// A segment that crosses a kernel's whole support weighs ∫ φ along a line: split in
    /// pieces at any points, the pieces' integrals (each × its length) add up to it.
    #[test]
    fn line_integrals_add_over_pieces_of_a_segment() {
        for shape in SMOOTH {
            let k = kernel(shape, 0.7);
            let (a, d) = ((-3.0, 0.4), (6.0, -0.5));
            let whole = k.line_integral_2d(a, d);
            let mut parts = 0.0;
            let cuts = [0.0, 0.13, 0.4, 0.52, 0.81, 1.0];
            for w in cuts.windows(2) {
                let start = (a.0 + w[0] * d.0, a.1 + w[0] * d.1);
                let span = w[1] - w[0];
                parts += span * k.line_integral_2d(start, (span * d.0, span * d.1));
            }
            assert!(
                (parts - whole).abs() < 1e-12 * whole,
                "{shape:?}: {parts} vs {whole}"
            );
            // And the Lucy polynomial's closed form is the integral itself (here by 4000
            // Gauss–Legendre pieces over the whole segment: the Lucy polynomial is continuous
            // at its cutoff, so they converge; the Gaussian's closed form is checked above).
            if shape == KernelShape::Lucy {
                let fine = gauss_legendre(0.0, 1.0, 4000, |t| {
                    k.density_2d(a.0 + t * d.0, a.1 + t * d.1)
                });
                assert!((fine - whole).abs() < 1e-10 * whole, "{fine} vs {whole}");
            }
            let whole_1d = k.line_integral_1d(-3.0, 6.0);
            assert!(
                (whole_1d * 6.0 - 1.0).abs() < 1e-13,
                "∫ φ dy = 1: {whole_1d}"
            );
        }
    }

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for k in KernelShape::ALL {
            assert_eq!(KernelShape::parse(k.name()).unwrap(), k);
        }
        let e = KernelShape::parse("epanechnikov").unwrap_err().to_string();
        assert!(
            e.contains("kernel") && e.contains("box, gaussian or lucy"),
            "{e}"
        );
        assert!(Kernel::box_of(0.2).validate("").is_err());
    }
}
