//! Hertz's solution for the quadric gap `h = A x^2 + B y^2` (physics reference sec. 2; Johnson,
//! Contact Mechanics, sec. 4.2).
//!
//! With `m = e^2` the squared eccentricity of the contact ellipse (long semi-axis along the smaller
//! curvature), `K(m)`, `E(m)` the complete elliptic integrals and `D(m) = (K - E)/m`:
//!
//! ```text
//! B_max/B_min = [E/(1-m) - K] / (K - E) = (K - D) / ((1 - m) D)
//! a_long^3 = 3 F D / (2 pi B_min E*),   a_short = a_long sqrt(1 - m)
//! delta = 3 F K / (2 pi a_long E*),     p0 = 3 F / (2 pi a b),   F = K_H delta^1.5 (paper eq. 1)
//! ```
//!
//! `K` and `D` come from Carlson's symmetric integrals (`K = R_F(0, 1-m, 1)`,
//! `D = R_D(0, 1-m, 1)/3`), which stay accurate for a circle (m -> 0, no cancellation in K - E) and
//! for very elongated ellipses (m -> 1). The curvature ratio is inverted for `m` by bisection on
//! `ln(1 - m)`, where it is monotonic, so it works for any ratio, `B > A` or `B < A`.
//!
//! In [`HertzSolution`], `a` is always the semi-axis along x and `b` along y.

use std::f64::consts::PI;

use crate::error::{check_positive, Error, Result};

/// Hertz contact of a quadric gap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzSolution {
    /// Semi-axis along x (rolling direction), m.
    pub a: f64,
    /// Semi-axis along y (lateral), m.
    pub b: f64,
    /// Rigid approach delta, m.
    pub approach: f64,
    /// Peak pressure, Pa.
    pub p0: f64,
    /// Hertz constant `K_H = F / delta^1.5`, N/m^1.5.
    pub stiffness_constant: f64,
    /// Eccentricity `e = sqrt(1 - (short/long)^2)` of the contact ellipse.
    pub eccentricity: f64,
}

/// Carlson's `R_F(x, y, z)` (duplication theorem, series to fifth order).
pub fn carlson_rf(x: f64, y: f64, z: f64) -> f64 {
    let (mut x, mut y, mut z) = (x, y, z);
    // Each duplication divides the spread by 4: 200 steps reach the series range from any finite
    // input with at most one zero argument; a cap keeps NaN or divergent input from looping.
    for _ in 0..200 {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lam = sx * (sy + sz) + sy * sz;
        x = 0.25 * (x + lam);
        y = 0.25 * (y + lam);
        z = 0.25 * (z + lam);
        let ave = (x + y + z) / 3.0;
        let (dx, dy, dz) = ((ave - x) / ave, (ave - y) / ave, (ave - z) / ave);
        if dx.abs().max(dy.abs()).max(dz.abs()) < 1e-3 {
            let e2 = dx * dy - dz * dz;
            let e3 = dx * dy * dz;
            return (1.0 + (e2 / 24.0 - 0.1 - 3.0 / 44.0 * e3) * e2 + e3 / 14.0) / ave.sqrt();
        }
    }
    f64::NAN
}

/// Carlson's `R_D(x, y, z)` (duplication theorem, series to fifth order).
pub fn carlson_rd(x: f64, y: f64, z: f64) -> f64 {
    let (mut x, mut y, mut z) = (x, y, z);
    let (mut sum, mut fac) = (0.0, 1.0);
    for _ in 0..200 {
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lam = sx * (sy + sz) + sy * sz;
        sum += fac / (sz * (z + lam));
        fac *= 0.25;
        x = 0.25 * (x + lam);
        y = 0.25 * (y + lam);
        z = 0.25 * (z + lam);
        let ave = 0.2 * (x + y + 3.0 * z);
        let (dx, dy, dz) = ((ave - x) / ave, (ave - y) / ave, (ave - z) / ave);
        if dx.abs().max(dy.abs()).max(dz.abs()) < 1e-3 {
            let (c1, c2, c3, c4) = (3.0 / 14.0, 1.0 / 6.0, 9.0 / 22.0, 3.0 / 26.0);
            let (c5, c6) = (0.25 * c3, 1.5 * c4);
            let ea = dx * dy;
            let eb = dz * dz;
            let ec = ea - eb;
            let ed = ea - 6.0 * eb;
            let ee = ed + ec + ec;
            return 3.0 * sum
                + fac
                    * (1.0
                        + ed * (-c1 + c5 * ed - c6 * dz * ee)
                        + dz * (c2 * ee + dz * (-c3 * ec + dz * c4 * ea)))
                    / (ave * ave.sqrt());
        }
    }
    f64::NAN
}

/// Complete elliptic integral of the first kind `K(m)`, parameter `m = k^2 < 1` (NaN at m = 1).
pub fn ellipk(m: f64) -> f64 {
    carlson_rf(0.0, 1.0 - m, 1.0)
}

/// Complete elliptic integral of the second kind `E(m)`, parameter `m = k^2 <= 1`.
pub fn ellipe(m: f64) -> f64 {
    if m == 1.0 {
        return 1.0;
    }
    ellipk(m) - m * carlson_rd(0.0, 1.0 - m, 1.0) / 3.0
}

/// `(K, D)` with `D = (K - E)/m`, for `q = 1 - m`.
fn k_and_d(q: f64) -> (f64, f64) {
    (carlson_rf(0.0, q, 1.0), carlson_rd(0.0, q, 1.0) / 3.0)
}

/// Curvature ratio `B_max/B_min >= 1` of the ellipse with `q = 1 - e^2 = (short/long)^2`.
fn curvature_ratio(q: f64) -> f64 {
    let (k, d) = k_and_d(q);
    (k - d) / (q * d)
}

/// `q = 1 - e^2` for a curvature ratio `ratio >= 1` (bisection on `ln q`, where the ratio falls).
fn solve_q(ratio: f64) -> Result<f64> {
    let (mut lo, mut hi) = (-600.0_f64, 0.0_f64);
    if curvature_ratio(lo.exp()) < ratio {
        return Err(Error::invalid(
            "curvature ratio",
            ratio,
            format!("at most {:.3e}", curvature_ratio(lo.exp())),
        ));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if curvature_ratio(mid.exp()) > ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((0.5 * (lo + hi)).exp())
}

/// Hertz solution for the normal force `force` (N) and the gap `curvature_x x^2 + curvature_y y^2`
/// (curvatures in 1/m, i.e. `1/(2 R)`), combined modulus `e_star` (Pa).
pub fn hertz(force: f64, curvature_x: f64, curvature_y: f64, e_star: f64) -> Result<HertzSolution> {
    check_positive("force", force)?;
    check_positive("curvature_x", curvature_x)?;
    check_positive("curvature_y", curvature_y)?;
    check_positive("e_star", e_star)?;
    let (c_min, c_max) = if curvature_x <= curvature_y {
        (curvature_x, curvature_y)
    } else {
        (curvature_y, curvature_x)
    };
    let q = if c_max == c_min {
        1.0
    } else {
        solve_q(c_max / c_min)?
    };
    let (k, d) = k_and_d(q);
    let long = (3.0 * force * d / (2.0 * PI * c_min * e_star)).cbrt();
    let short = long * q.sqrt();
    let approach = 3.0 * force * k / (2.0 * PI * long * e_star);
    let (a, b) = if curvature_x <= curvature_y {
        (long, short)
    } else {
        (short, long)
    };
    Ok(HertzSolution {
        a,
        b,
        approach,
        p0: 3.0 * force / (2.0 * PI * a * b),
        stiffness_constant: force / approach.powf(1.5),
        eccentricity: (1.0 - q).max(0.0).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{combined_modulus, STEEL_E, STEEL_NU};

    /// Independent check: K and E by the arithmetic-geometric mean.
    fn agm_k_e(m: f64) -> (f64, f64) {
        let (mut a, mut g) = (1.0_f64, (1.0 - m).sqrt());
        let mut c = m.sqrt();
        let mut sum = 0.5 * c * c;
        let mut pow = 0.5;
        for _ in 0..60 {
            let an = 0.5 * (a + g);
            c = 0.5 * (a - g);
            g = (a * g).sqrt();
            a = an;
            pow *= 2.0;
            sum += pow * c * c;
            if c.abs() < 1e-17 {
                break;
            }
        }
        let k = PI / (2.0 * a);
        (k, k * (1.0 - sum))
    }

    #[test]
    fn elliptic_integrals() {
        assert!((ellipk(0.0) - PI / 2.0).abs() < 1e-15);
        assert!((ellipe(0.0) - PI / 2.0).abs() < 1e-15);
        assert!((ellipk(0.5) - 1.854_074_677_301_372).abs() < 1e-14);
        assert!((ellipe(0.5) - 1.350_643_881_047_675_5).abs() < 1e-14);
        assert!((ellipe(1.0) - 1.0).abs() < 1e-14);
        for &m in &[1e-12, 1e-3, 0.1, 0.3, 0.7, 0.9, 0.99, 0.999_999] {
            let (k, e) = agm_k_e(m);
            assert!((ellipk(m) - k).abs() < 1e-13 * k, "K({m})");
            assert!((ellipe(m) - e).abs() < 1e-13 * e, "E({m})");
        }
    }

    #[test]
    fn carlson_integrals_match_published_values() {
        // Carlson (1995), "Numerical computation of real or complex elliptic integrals", the
        // test values of R_F and R_D (13-14 digits, here SciPy's elliprf / elliprd to the last
        // bit, which agree with them), and SciPy's at three further points (its own
        // implementation). To 2e-15 (9 ulps): the series' truncation is below 1e-17 once the
        // spread is under 1e-3, and the duplication's rounding a few ulps.
        let rf = [
            ((1.0, 2.0, 0.0), 1.311_028_777_146_059_8),
            ((2.0, 3.0, 4.0), 0.584_082_841_677_151_7),
            ((0.5, 1.0, 1e-3), 1.810_660_748_107_389_3),
            ((1e-3, 0.3, 2.0), 1.649_762_402_182_996_4),
            // Nearly equal arguments: the series after one duplication, at a spread near its
            // 1e-3 threshold, where its higher terms count most.
            ((1.0, 1.004, 0.997), 0.999_834_607_010_243_1),
            ((1.0, 1.0038, 0.9961), 1.000_018_149_584_665_8),
            ((2.0, 2.009, 1.994), 0.706_931_076_776_662),
        ];
        let rd = [
            ((0.0, 2.0, 1.0), 1.797_210_352_103_388_4),
            ((2.0, 3.0, 4.0), 0.165_105_272_942_610_54),
            ((0.5, 1.0, 1e-3), 126.444_771_543_918_42),
            ((1e-3, 0.3, 2.0), 1.495_407_719_777_392),
            ((1e-6, 1.0, 3.0), 0.664_334_179_084_809_7),
            ((1.0, 1.004, 0.997), 1.001_505_957_243_790_8),
            ((1.0, 1.0038, 0.9961), 1.002_379_809_618_000_8),
            ((2.0, 2.009, 1.994), 0.354_032_864_251_267_4),
        ];
        type Integral = fn(f64, f64, f64) -> f64;
        let cases: [(&str, Integral, &[_]); 2] =
            [("R_F", carlson_rf, &rf), ("R_D", carlson_rd, &rd)];
        for (name, f, values) in cases {
            for &((x, y, z), want) in values {
                let got = f(x, y, z);
                let close = (got - want).abs() < 2e-15 * want;
                assert!(close, "{name}({x}, {y}, {z}) = {got}, expected {want}");
            }
        }
    }

    #[test]
    fn a_curvature_ratio_beyond_the_largest_ellipse_is_an_error() {
        let largest = curvature_ratio((-600.0_f64).exp());
        assert!(solve_q(0.5 * largest).is_ok());
        let e = solve_q(2.0 * largest).unwrap_err().to_string();
        assert!(
            e.contains("curvature ratio") && e.contains("at most"),
            "{e}"
        );
        let e = combined_modulus(STEEL_E, STEEL_NU, STEEL_E, STEEL_NU).unwrap();
        assert!(hertz(1e3, 1.0, 1e-300, e).is_err());
    }

    #[test]
    fn physics_reference_case() {
        let e = combined_modulus(STEEL_E, STEEL_NU, STEEL_E, STEEL_NU).unwrap();
        let h = hertz(1e5, 1.0 / (2.0 * 0.5), 1.0 / (2.0 * 0.3), e).unwrap();
        let close = |x: f64, y: f64, t: f64| (x - y).abs() < t * y.abs();
        assert!(close(h.stiffness_constant, 9.626e10, 1e-3), "{h:?}");
        assert!(close(h.approach, 102.57e-6, 1e-4), "{h:?}");
        assert!(close(h.a, 7.458e-3, 1e-3), "{h:?}");
        assert!(close(h.b, 5.308e-3, 1e-3), "{h:?}");
        assert!(close(h.p0, 1.206e9, 1e-3), "{h:?}");
        // Swapping the curvatures swaps the axes and nothing else.
        let s = hertz(1e5, 1.0 / 0.6, 1.0, e).unwrap();
        assert!(close(s.a, h.b, 1e-14) && close(s.b, h.a, 1e-14));
        assert!(close(s.approach, h.approach, 1e-14) && close(s.p0, h.p0, 1e-14));
    }

    #[test]
    fn circle_and_ratio_inversion() {
        // Circular contact (Johnson eq. 4.22): a^3 = 3 F R / (4 E*), delta = a^2 / R.
        let (f, r, e) = (1e3, 0.02, 1e11);
        let h = hertz(f, 1.0 / (2.0 * r), 1.0 / (2.0 * r), e).unwrap();
        let a = (3.0 * f * r / (4.0 * e)).cbrt();
        assert!((h.a - a).abs() < 1e-14 * a && (h.b - a).abs() < 1e-14 * a);
        assert!((h.approach - a * a / r).abs() < 1e-13 * h.approach);
        assert_eq!(h.eccentricity, 0.0);
        // Nearly circular: continuous with the circle.
        let n = hertz(f, 1.0 / (2.0 * r), 1.0 / (2.0 * r) * (1.0 + 1e-9), e).unwrap();
        assert!((n.approach - h.approach).abs() < 1e-8 * h.approach);
        for &ratio in &[1.0 + 1e-6, 1.5, 3.0, 10.0, 1e3, 1e6] {
            let q = solve_q(ratio).unwrap();
            assert!(
                (curvature_ratio(q) - ratio).abs() < 1e-10 * ratio,
                "{ratio}"
            );
        }
        assert!(hertz(0.0, 1.0, 1.0, e).is_err());
        assert!(hertz(1.0, -1.0, 1.0, e).is_err());
        assert!(hertz(1.0, 1.0, 1.0, f64::NAN).is_err());
    }
}
