//! The two sampling distributions the ensemble comparison needs, for any number of replicas:
//! Student's t (a difference of means over its estimated error, Welch's degrees of freedom)
//! and Fisher's F (a ratio of two sample variances). Both through the regularised incomplete
//! beta function I_x(a, b), by its continued fraction (modified Lentz), with libm's lgamma:
//! the same bits on every machine, though none of this touches a simulation's state.

/// I_x(a, b) for a, b > 0 and x in [0, 1].
pub fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    // The continued fraction converges fast for x < (a + 1)/(a + b + 2); else use symmetry.
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - incomplete_beta(1.0 - x, b, a);
    }
    let ln_front = libm::lgamma(a + b) - libm::lgamma(a) - libm::lgamma(b)
        + a * libm::log(x)
        + b * libm::log(1.0 - x);
    let front = libm::exp(ln_front) / a;
    const TINY: f64 = 1e-300;
    let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut f = d;
    for m in 1..300 {
        let m = m as f64;
        // Even step d_{2m}, then odd step d_{2m+1} of the fraction.
        let even = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
        let odd = -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0));
        for coefficient in [even, odd] {
            d = 1.0 + coefficient * d;
            if d.abs() < TINY {
                d = TINY;
            }
            c = 1.0 + coefficient / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            f *= c * d;
        }
        if (c * d - 1.0).abs() < 1e-15 {
            break;
        }
    }
    front * f
}

/// P(|T| ≤ t) for Student's t with `dof` degrees of freedom (t ≥ 0).
pub fn t_two_sided_coverage(t: f64, dof: f64) -> f64 {
    1.0 - incomplete_beta(dof / (dof + t * t), 0.5 * dof, 0.5)
}

/// P(F ≤ x) for Fisher's F with (d1, d2) degrees of freedom.
pub fn f_cdf(x: f64, d1: f64, d2: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    incomplete_beta(d1 * x / (d1 * x + d2), 0.5 * d1, 0.5 * d2)
}

/// Welch–Satterthwaite degrees of freedom of a difference of two means with standard errors
/// `ea`, `eb` from `na`, `nb` replicas.
pub fn welch_dof(ea: f64, na: usize, eb: f64, nb: usize) -> f64 {
    let (va, vb) = (ea * ea, eb * eb);
    let (da, db) = ((na.max(2) - 1) as f64, (nb.max(2) - 1) as f64);
    (va + vb) * (va + vb) / (va * va / da + vb * vb / db)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn the_incomplete_beta_has_its_closed_forms() {
        for x in [0.01, 0.3, 0.5, 0.77, 0.99] {
            // I_x(1, 1) = x, I_x(a, 1) = x^a, I_x(1, b) = 1 − (1 − x)^b.
            assert!(close(incomplete_beta(x, 1.0, 1.0), x, 1e-13));
            assert!(close(incomplete_beta(x, 3.0, 1.0), x * x * x, 1e-13));
            let y = 1.0 - x;
            assert!(close(
                incomplete_beta(x, 1.0, 4.0),
                1.0 - y * y * y * y,
                1e-13
            ));
        }
        for a in [0.5, 2.0, 7.5, 30.0] {
            assert!(
                close(incomplete_beta(0.5, a, a), 0.5, 1e-12),
                "symmetry at a = {a}"
            );
        }
    }

    #[test]
    fn t_and_f_reproduce_their_tabulated_quantiles() {
        // Cauchy (1 dof): P(|T| ≤ 1) = 1/2; 2 dof: P(|T| ≤ t) = t / sqrt(2 + t²).
        assert!(close(t_two_sided_coverage(1.0, 1.0), 0.5, 1e-12));
        assert!(close(
            t_two_sided_coverage(2.0, 2.0),
            2.0 / 6f64.sqrt(),
            1e-12
        ));
        // Tabulated 97.5 % quantiles: 2.776 (4 dof), 2.145 (14), 1.960 (∞, here 1e6).
        assert!(close(t_two_sided_coverage(2.776445, 4.0), 0.95, 1e-5));
        assert!(close(t_two_sided_coverage(2.144787, 14.0), 0.95, 1e-5));
        assert!(close(t_two_sided_coverage(1.959964, 1e6), 0.95, 1e-5));
        // F(7, 7): 97.5 % quantile 4.99491; F(1, d) at t² is the two-sided t coverage.
        assert!(close(f_cdf(4.99491, 7.0, 7.0), 0.975, 1e-5));
        assert!(close(f_cdf(1.0 / 4.99491, 7.0, 7.0), 0.025, 1e-5));
        assert!(close(
            f_cdf(4.0, 1.0, 9.0),
            t_two_sided_coverage(2.0, 9.0),
            1e-12
        ));
    }

    #[test]
    fn welch_dof_lies_between_the_smaller_sample_and_the_pooled_count() {
        assert!(close(welch_dof(0.1, 8, 0.1, 8), 14.0, 1e-12));
        let d = welch_dof(0.1, 8, 0.3, 3);
        assert!((2.0..=9.0).contains(&d), "{d}");
    }
}
