//! Wheel-rail contact laws of the time model: `F = law(delta, s)`, zero for `delta <= 0`.
//!
//! `delta` is the compression (physics reference, section 4): `w_wheel - w_rail(x_c) - r(s)`,
//! down positive, and `s` the position of the flat centre relative to the contact point
//! (`f64::INFINITY` for a wheel without a flat). The contact never pulls: every law returns 0
//! for `delta <= 0`, which is the loss of contact.
//!
//! - [`Hertz`]: eq. 1, `F = K_H delta^1.5`, with `K_H` given or computed by [`hertz_constant`]
//!   from the wheel radius, the transverse rail-head radius and the combined modulus;
//! - [`PowerLawTable`]: the paper's eq. 10, `F = K(s) delta^a(s)`, with `ln K` and `a` linearly
//!   interpolated between table positions (end values outside the table). Interpolating `K`
//!   itself would be wrong: `K` changes units with `a` (N/m^a) and by orders of magnitude where
//!   `a` changes (1 on a fresh flat, 1.5 off it), so a linear mix of two neighbouring laws would
//!   overshoot both by up to `delta^(-da/2)` (about 10x); with `ln K` the force is the geometric
//!   mean of the two neighbouring laws' forces at the same `delta`, always between them;
//! - [`ForceTable`]: direct interpolation of a table `delta(F_i, s_j)`: at each table position the
//!   force-approach curve is interpolated log-log (exact for power laws, so Hertz-like curves
//!   are reproduced between grid forces and extrapolated with the end segments' local
//!   exponents), then `ln F` is linear in `s` between the two bracketing positions (the same
//!   geometric mean of neighbouring laws as for [`PowerLawTable`]).

use crate::error::{check_finite_slice, check_positive, Error, Result};

/// Evaluation context of the integrator's stages (see [`ContactLaw::set_context`]).
pub const CONTEXT_STEP: usize = 0;
/// Evaluation context of the recorded output samples (see [`ContactLaw::set_context`]).
pub const CONTEXT_SAMPLE: usize = 1;

/// A contact law `F(delta, s)`.
pub trait ContactLaw: Send + Sync {
    /// Contact force (N) for compression `delta` (m) at flat position `s` (m).
    fn force(&self, delta: f64, s: f64) -> f64;
    /// A failure recorded during the run (laws that can fail return NaN and report here).
    fn failure(&self) -> Option<crate::error::Error> {
        None
    }
    /// Numbers of expensive evaluations made (in-loop solves, and of those the full refits),
    /// for the run's statistics.
    fn evaluations(&self) -> (usize, usize) {
        (0, 0)
    }
    /// Relative accuracy of the force returned at `s` (0 for closed forms; the solver tolerance
    /// where the law solves a contact problem). Iterations on the law stop near this level.
    fn accuracy(&self, _s: f64) -> f64 {
        0.0
    }
    /// Selects the evaluation context of the following calls: [`CONTEXT_STEP`] for the
    /// integrator's stages, [`CONTEXT_SAMPLE`] for the recorded output samples (dense output,
    /// which jumps back in time within each step). Laws that keep a warm start keep one per
    /// context, so that sampling neither disturbs the stepping one nor starts from far away.
    fn set_context(&self, _context: usize) {}
    /// A fresh law of the same kind and settings for the recorded output samples, offered by
    /// laws whose evaluations are expensive (the in-loop Kalker solve): the run then evaluates
    /// its samples on that law, in order, on a thread of its own while the stepping goes on
    /// (inline when the run is itself a task of a rayon pool; the results are the same).
    /// `None` (the default): the samples use this law's [`CONTEXT_SAMPLE`].
    fn sampler(&self) -> Option<std::sync::Arc<dyn ContactLaw>> {
        None
    }
    /// The law in series with a massless spring of compliance `g` (m/N, > 0) under the total
    /// compression `d0 > 0` (m): `(F, delta)` with `delta + g F = d0` and `F = F(delta, s)`, for
    /// laws that solve the series problem directly (the in-loop Kalker solve, where the spring
    /// is one more term of the influence coefficients). `None`: the caller iterates on
    /// [`ContactLaw::force`] instead.
    fn series_force(&self, _d0: f64, _s: f64, _g: f64) -> Option<(f64, f64)> {
        None
    }
    /// Compression for a force `f > 0` at `s` (used for initial guesses).
    fn approach(&self, f: f64, s: f64) -> f64 {
        // Bisection on the monotone law: robust for every implementation.
        let (mut lo, mut hi) = (0.0, 1e-3);
        while self.force(hi, s) < f && hi < 1.0 {
            hi *= 2.0;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if self.force(mid, s) < f {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

/// Complete elliptic integrals `K(e)`, `E(e)` of modulus `e` (arithmetic-geometric mean).
pub fn elliptic_ke(e: f64) -> (f64, f64) {
    let (mut a, mut b) = (1.0f64, (1.0 - e * e).sqrt());
    let mut c = e;
    let mut sum = 0.5 * c * c;
    let mut pow = 0.5;
    for _ in 0..60 {
        if c.abs() < 1e-17 {
            break;
        }
        let an = 0.5 * (a + b);
        let bn = (a * b).sqrt();
        c = 0.5 * (a - b);
        a = an;
        b = bn;
        pow *= 2.0;
        sum += pow * c * c;
    }
    let k = std::f64::consts::PI / (2.0 * a);
    (k, k * (1.0 - sum))
}

/// Hertz constant `K_H` (N/m^1.5) of eq. 1 for the gap `A x^2 + B y^2`, `A = 1/(2 R_wheel)`,
/// `B = 1/(2 R_rail)`, combined modulus `e_star` (physics reference, section 2).
pub fn hertz_constant(wheel_radius: f64, rail_radius: f64, e_star: f64) -> Result<f64> {
    check_positive("wheel_radius", wheel_radius)?;
    check_positive("rail_radius", rail_radius)?;
    check_positive("E_star", e_star)?;
    let (a1, b1) = (0.5 / wheel_radius, 0.5 / rail_radius);
    let (small, large) = (a1.min(b1), a1.max(b1));
    let ratio = large / small;
    let f = 1.0;
    if ratio - 1.0 < 1e-12 {
        // Sphere-like: delta = (9 F^2 / (16 R E*^2))^(1/3), R = 1 / (2 A).
        let r = 0.5 / small;
        let delta = (9.0 * f * f / (16.0 * r * e_star * e_star)).cbrt();
        return Ok(f / delta.powf(1.5));
    }
    // Eccentricity from B/A = [(a/b)^2 E - K] / (K - E), monotone increasing in e.
    let g = |e: f64| {
        let (k, ee) = elliptic_ke(e);
        (ee / (1.0 - e * e) - k) / (k - ee)
    };
    let (mut lo, mut hi) = (1e-6f64, 1.0 - 1e-15);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let e = 0.5 * (lo + hi);
    let (k, ee) = elliptic_ke(e);
    let a = (3.0 * f * (k - ee) / (2.0 * std::f64::consts::PI * small * e_star * e * e)).cbrt();
    let delta = 3.0 * f * k / (2.0 * std::f64::consts::PI * a * e_star);
    Ok(f / delta.powf(1.5))
}

/// Combined modulus `1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2`.
pub fn combined_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> Result<f64> {
    check_positive("E", e1)?;
    check_positive("E_rail", e2)?;
    for (n, v) in [("nu", nu1), ("nu_rail", nu2)] {
        if !(v.is_finite() && (-1.0..0.5).contains(&v)) {
            return Err(Error::invalid(n, v, "a Poisson ratio in [-1, 0.5)"));
        }
    }
    Ok(1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2))
}

/// Eq. 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hertz {
    /// `K_H` (N/m^1.5).
    pub k_h: f64,
}

impl Hertz {
    /// A Hertz law with a given constant.
    pub fn new(k_h: f64) -> Result<Self> {
        check_positive("k_hertz", k_h)?;
        Ok(Hertz { k_h })
    }
}

impl ContactLaw for Hertz {
    #[inline]
    fn force(&self, delta: f64, _s: f64) -> f64 {
        if delta > 0.0 {
            self.k_h * delta * delta.sqrt()
        } else {
            0.0
        }
    }
    fn approach(&self, f: f64, _s: f64) -> f64 {
        (f / self.k_h).powf(2.0 / 3.0)
    }
}

/// Locates `x` in the increasing grid `g`: `(i, w)` with `x = (1-w) g[i] + w g[i+1]`, clamped.
#[inline]
fn locate(g: &[f64], x: f64) -> (usize, f64) {
    let n = g.len();
    if n == 1 || x.is_nan() || x <= g[0] {
        return (0, 0.0);
    }
    if x >= g[n - 1] {
        return (n - 2, 1.0);
    }
    let i = g.partition_point(|v| *v <= x) - 1;
    (i, (x - g[i]) / (g[i + 1] - g[i]))
}

fn check_increasing(name: &str, v: &[f64]) -> Result<()> {
    check_finite_slice(name, v)?;
    for i in 1..v.len() {
        if v[i] <= v[i - 1] {
            return Err(Error::invalid(
                format!("{name}[{i}]"),
                v[i],
                format!("strictly increasing values (previous {})", v[i - 1]),
            ));
        }
    }
    Ok(())
}

/// Eq. 10 with position-dependent `K(s)`, `a(s)`.
#[derive(Clone, Debug, PartialEq)]
pub struct PowerLawTable {
    positions: Vec<f64>,
    ln_k: Vec<f64>,
    a: Vec<f64>,
}

impl PowerLawTable {
    /// `positions` strictly increasing (m), `k > 0` (N/m^a), `0 < a <= 3`.
    pub fn new(positions: Vec<f64>, k: Vec<f64>, a: Vec<f64>) -> Result<Self> {
        if positions.is_empty() || k.len() != positions.len() || a.len() != positions.len() {
            return Err(Error::invalid(
                "table",
                format!(
                    "{} positions, {} K, {} a",
                    positions.len(),
                    k.len(),
                    a.len()
                ),
                "equally many (>= 1) positions, K and a values",
            ));
        }
        check_increasing("table.positions", &positions)?;
        for (i, v) in k.iter().enumerate() {
            check_positive(&format!("table.K[{i}]"), *v)?;
        }
        for (i, v) in a.iter().enumerate() {
            if !(v.is_finite() && *v > 0.0 && *v <= 3.0) {
                return Err(Error::invalid(
                    format!("table.a[{i}]"),
                    v,
                    "an exponent in (0, 3]",
                ));
            }
        }
        Ok(PowerLawTable {
            positions,
            ln_k: k.iter().map(|v| v.ln()).collect(),
            a,
        })
    }
}

impl ContactLaw for PowerLawTable {
    #[inline]
    fn force(&self, delta: f64, s: f64) -> f64 {
        if delta <= 0.0 {
            return 0.0;
        }
        let (i, w) = locate(&self.positions, s);
        let j = (i + 1).min(self.positions.len() - 1);
        let ln_k = (1.0 - w) * self.ln_k[i] + w * self.ln_k[j];
        let a = (1.0 - w) * self.a[i] + w * self.a[j];
        (ln_k + a * delta.ln()).exp()
    }
}

/// Direct interpolation of a table of approaches `delta(F_i, s_j)`.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceTable {
    positions: Vec<f64>,
    log_f: Vec<f64>,
    /// `log delta`, row-major `[j * n_forces + i]`.
    log_d: Vec<f64>,
}

impl ForceTable {
    /// `positions` (m, strictly increasing), `forces` (N, > 0, strictly increasing), and
    /// `approach[j][i]` = approach (m) at position `j` under force `i`, increasing in `i`.
    pub fn new(positions: Vec<f64>, forces: Vec<f64>, approach: Vec<Vec<f64>>) -> Result<Self> {
        if positions.is_empty() || forces.len() < 2 {
            return Err(Error::invalid(
                "table",
                format!("{} positions, {} forces", positions.len(), forces.len()),
                ">= 1 position and >= 2 forces",
            ));
        }
        check_increasing("table.positions", &positions)?;
        check_increasing("table.forces", &forces)?;
        check_positive("table.forces[0]", forces[0])?;
        if approach.len() != positions.len() {
            return Err(Error::invalid(
                "table.approach",
                format!("{} rows", approach.len()),
                format!(
                    "shape (n_positions, n_forces) = ({}, {})",
                    positions.len(),
                    forces.len()
                ),
            ));
        }
        let mut log_d = Vec::with_capacity(positions.len() * forces.len());
        for (j, row) in approach.iter().enumerate() {
            if row.len() != forces.len() {
                return Err(Error::invalid(
                    format!("table.approach[{j}]"),
                    format!("{} values", row.len()),
                    format!("{} values (one per force)", forces.len()),
                ));
            }
            check_increasing(&format!("table.approach[{j}]"), row)?;
            check_positive(&format!("table.approach[{j}][0]"), row[0])?;
            log_d.extend(row.iter().map(|v| v.ln()));
        }
        Ok(ForceTable {
            log_f: forces.iter().map(|f| f.ln()).collect(),
            positions,
            log_d,
        })
    }

    /// `ln F` at position row `j` for `ld = ln delta`.
    #[inline]
    fn ln_force_at(&self, j: usize, ld: f64) -> f64 {
        let nf = self.log_f.len();
        let row = &self.log_d[j * nf..(j + 1) * nf];
        // Extrapolate with the end segments (clamped locate gives w outside [0, 1] here).
        let i = if ld <= row[0] {
            0
        } else if ld >= row[nf - 1] {
            nf - 2
        } else {
            row.partition_point(|v| *v <= ld) - 1
        };
        let w = (ld - row[i]) / (row[i + 1] - row[i]);
        (1.0 - w) * self.log_f[i] + w * self.log_f[i + 1]
    }
}

impl ContactLaw for ForceTable {
    fn force(&self, delta: f64, s: f64) -> f64 {
        if delta <= 0.0 {
            return 0.0;
        }
        let ld = delta.ln();
        let (i, w) = locate(&self.positions, s);
        if self.positions.len() == 1 || w == 0.0 {
            return self.ln_force_at(i, ld).exp();
        }
        ((1.0 - w) * self.ln_force_at(i, ld) + w * self.ln_force_at(i + 1, ld)).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hertz_constant_reference_value() {
        let es = combined_modulus(210e9, 0.3, 210e9, 0.3).expect("E*");
        let kh = hertz_constant(0.5, 0.3, es).expect("kh");
        assert!((kh / 9.626e10 - 1.0).abs() < 1e-3, "{kh}");
        // delta at 100 kN: 102.57 um.
        let d = Hertz::new(kh).expect("law").approach(100e3, 0.0);
        assert!((d / 102.57e-6 - 1.0).abs() < 1e-3, "{d}");
    }

    #[test]
    fn elliptic_integrals() {
        let (k, e) = elliptic_ke(0.0);
        assert!((k - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((e - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        // K(1/sqrt 2) = 1.854074677301372, E(1/sqrt 2) = 1.350643881047675.
        let (k, e) = elliptic_ke(std::f64::consts::FRAC_1_SQRT_2);
        assert!((k - 1.854_074_677_301_372).abs() < 1e-13);
        assert!((e - 1.350_643_881_047_675).abs() < 1e-13);
    }

    #[test]
    fn tables_reproduce_power_laws() {
        let kh = 9.6e10;
        let forces: Vec<f64> = (1..=10).map(|i| 20e3 * i as f64).collect();
        let row: Vec<f64> = forces.iter().map(|f| (f / kh).powf(2.0 / 3.0)).collect();
        let t = ForceTable::new(vec![-0.01, 0.01], forces, vec![row.clone(), row]).expect("t");
        let h = Hertz::new(kh).expect("h");
        for d in [1e-6, 3e-5, 1e-4, 3e-4] {
            let (a, b) = (t.force(d, 0.0), h.force(d, 0.0));
            assert!((a / b - 1.0).abs() < 1e-9, "{d}: {a} {b}");
        }
        assert_eq!(t.force(-1e-6, 0.0), 0.0);
        let p = PowerLawTable::new(vec![0.0, 1.0], vec![kh, kh], vec![1.5, 1.5]).expect("p");
        assert!((p.force(1e-4, 0.3) / h.force(1e-4, 0.3) - 1.0).abs() < 1e-12);
        assert!(PowerLawTable::new(vec![1.0, 0.0], vec![kh, kh], vec![1.5, 1.5]).is_err());
        // Between a fresh-flat law (a = 1) and a Hertz-like one the force stays between the two.
        let (k1, k2) = (5e9, 9.6e10);
        let t = PowerLawTable::new(vec![0.0, 1.0], vec![k1, k2], vec![1.0, 1.5]).expect("t");
        for d in [1e-5, 1e-4, 3e-4] {
            let (f1, f2, fm) = (k1 * d, k2 * d.powf(1.5), t.force(d, 0.5));
            assert!(fm >= f1.min(f2) && fm <= f1.max(f2), "{d}: {f1} {fm} {f2}");
            assert!((fm / (f1 * f2).sqrt() - 1.0).abs() < 1e-12);
        }
    }
}
