//! Sampled wheel irregularity `r(s)`: the drop of the wheel centre (m, >= 0) as a function of the
//! position `s` of the flat centre relative to the contact point (physics reference, section 3);
//! and the rail-top irregularity `z(x)` of each rail along the track ([`RailIrregularity`]).
//!
//! Samples on a strictly increasing grid, linearly interpolated (exact at the samples; the fresh
//! flat's kink at `s = 0` stays a kink), and `r = 0` outside the sampled support; a whole wheel's
//! samples cover one circumference and repeat with it.

use crate::error::{check_finite_slice, Error, Result};

/// `r(s)` from samples.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledIrregularity {
    s: Vec<f64>,
    r: Vec<f64>,
    /// A whole wheel: its circumference (the period of `r`) and the revolutions of its run.
    wheel: Option<(f64, usize)>,
}

impl SampledIrregularity {
    /// From samples; `wheel_radius` bounds the support (a flat longer than the wheel radius, or
    /// deeper than a tenth of it, is not a flat this model can take).
    pub fn new(s: Vec<f64>, r: Vec<f64>, wheel_radius: f64) -> Result<Self> {
        let out = Self::checked(s, r, wheel_radius)?;
        let (a, b) = out.support();
        if b - a > wheel_radius {
            return Err(Error::invalid(
                "flat.length",
                b - a,
                format!("a flat shorter than the wheel radius {wheel_radius} m"),
            ));
        }
        Ok(out)
    }

    /// A whole wheel (a wheel surface with its defects and out-of-round perimeter): samples over
    /// exactly one circumference `2 pi R`, with equal values at its two ends, repeated with that
    /// period at every `s`. Its run covers `revolutions` turns ending at the first sample:
    /// [`support`](Self::support) is `(s_last - revolutions 2 pi R, s_last)`.
    pub fn whole_wheel(
        s: Vec<f64>,
        r: Vec<f64>,
        wheel_radius: f64,
        revolutions: usize,
    ) -> Result<Self> {
        if revolutions == 0 || revolutions > MAX_REVOLUTIONS {
            return Err(Error::invalid(
                "revolutions",
                revolutions as f64,
                format!("a whole number of revolutions from 1 to {MAX_REVOLUTIONS}"),
            ));
        }
        let mut out = Self::checked(s, r, wheel_radius)?;
        let period = std::f64::consts::TAU * wheel_radius;
        let n = out.s.len();
        let extent = out.s[n - 1] - out.s[0];
        if (extent - period).abs() > 1e-9 * period {
            return Err(Error::invalid(
                "whole wheel irregularity samples",
                format!("{extent} m of positions"),
                format!("samples over one circumference, {period} m"),
            ));
        }
        if (out.r[n - 1] - out.r[0]).abs() > 1e-9 {
            return Err(Error::invalid(
                "whole wheel irregularity samples",
                format!(
                    "{} m at the first and {} m at the last",
                    out.r[0],
                    out.r[n - 1]
                ),
                "equal drops at the two ends of the circumference (to 1 nm)",
            ));
        }
        out.wheel = Some((period, revolutions));
        Ok(out)
    }

    fn checked(s: Vec<f64>, r: Vec<f64>, wheel_radius: f64) -> Result<Self> {
        check_samples("irregularity", &s, &r)?;
        if let Some(i) = r.iter().position(|v| *v < 0.0) {
            return Err(Error::invalid(
                format!("irregularity values[{i}]"),
                r[i],
                "a wheel-centre drop >= 0",
            ));
        }
        let rmax = r.iter().cloned().fold(0.0, f64::max);
        if rmax > 0.1 * wheel_radius {
            return Err(Error::invalid(
                "flat depth (max irregularity)",
                rmax,
                format!(
                    "a drop below a tenth of the wheel radius ({} m)",
                    0.1 * wheel_radius
                ),
            ));
        }
        Ok(SampledIrregularity { s, r, wheel: None })
    }

    /// Largest `r` (m): the deepest drop of the wheel centre.
    pub fn depth(&self) -> f64 {
        self.r.iter().cloned().fold(0.0, f64::max)
    }

    /// First and last sampled positions; for a whole wheel, the positions its run covers.
    pub fn support(&self) -> (f64, f64) {
        let last = self.s[self.s.len() - 1];
        match self.wheel {
            None => (self.s[0], last),
            Some((period, n)) => (last - n as f64 * period, last),
        }
    }

    /// `r(s)`: 0 outside the support of a flat, periodic for a whole wheel.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.s.len();
        let x = match self.wheel {
            Some((period, _)) if x.is_finite() => {
                // Into [s_0, s_0 + period]: the samples' one circumference.
                let u = self.s[0] + (x - self.s[0]).rem_euclid(period);
                u.min(self.s[n - 1])
            }
            _ => x,
        };
        if x.is_nan() || x < self.s[0] || x > self.s[n - 1] {
            return 0.0;
        }
        let i = (self.s.partition_point(|v| *v <= x)).clamp(1, n - 1) - 1;
        let w = (x - self.s[i]) / (self.s[i + 1] - self.s[i]);
        (1.0 - w) * self.r[i] + w * self.r[i + 1]
    }
}

/// Most revolutions of a whole wheel in one run.
pub const MAX_REVOLUTIONS: usize = 20;

/// Checks the samples of `what`: equally many (>= 2) finite positions and values, the
/// positions strictly increasing.
fn check_samples(what: &str, x: &[f64], v: &[f64]) -> Result<()> {
    if x.len() < 2 || v.len() != x.len() {
        return Err(Error::invalid(
            what,
            format!("{} positions and {} values", x.len(), v.len()),
            "equally many (>= 2) positions and values",
        ));
    }
    check_finite_slice(&format!("{what} positions"), x)?;
    check_finite_slice(&format!("{what} values"), v)?;
    if let Some(i) = (1..x.len()).find(|&i| x[i] <= x[i - 1]) {
        return Err(Error::invalid(
            format!("{what} positions[{i}]"),
            x[i],
            "strictly increasing positions",
        ));
    }
    Ok(())
}

/// Largest rail-top irregularity accepted (m): a dip or bump of more than 20 mm is a units slip.
pub const MAX_RAIL_IRREGULARITY: f64 = 0.02;

/// A rail-top irregularity along one rail: `z(x)` (m, positive down: a dip, by which the wheel
/// drops, as it drops by a wheel's `r(s)`), at rail positions `x` (m along the rail, as the
/// flat's meeting point), the natural cubic spline of the samples between them (C2: a sampled
/// rail top has no kinks, whose impulses a wheel rolling slowly over them would feel as a ripple
/// of the force at the sample spacing), zero outside them. In the contact it adds to the
/// wheel's irregularity.
#[derive(Clone, Debug, PartialEq)]
pub struct RailIrregularity {
    x: Vec<f64>,
    z: Vec<f64>,
    /// The spline's slopes at the samples.
    dz: Vec<f64>,
}

impl RailIrregularity {
    /// From samples (`x` strictly increasing, `|z| <= 20 mm`).
    pub fn new(x: Vec<f64>, z: Vec<f64>) -> Result<Self> {
        check_samples("rail irregularity", &x, &z)?;
        if let Some(i) = z.iter().position(|v| v.abs() > MAX_RAIL_IRREGULARITY) {
            return Err(Error::invalid(
                format!("rail irregularity values[{i}]"),
                z[i],
                format!(
                    "a rail-top irregularity within +-{MAX_RAIL_IRREGULARITY} m (check the units, m)"
                ),
            ));
        }
        let mut dz = vec![0.0; x.len()];
        crate::geometry::surface::spline_slopes(&x, &z, &mut dz);
        Ok(RailIrregularity { x, z, dz })
    }

    /// First and last sampled rail positions (m).
    pub fn support(&self) -> (f64, f64) {
        (self.x[0], self.x[self.x.len() - 1])
    }

    /// Largest `|z|` (m).
    pub fn max_abs(&self) -> f64 {
        self.z.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// `z(x)`, the natural cubic spline of the samples; 0 outside them.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.x.len();
        if x.is_nan() || x < self.x[0] || x > self.x[n - 1] {
            return 0.0;
        }
        let i = (self.x.partition_point(|v| *v <= x)).clamp(1, n - 1) - 1;
        let h = self.x[i + 1] - self.x[i];
        let t = (x - self.x[i]) / h;
        let (t2, t3) = (t * t, t * t * t);
        (2.0 * t3 - 3.0 * t2 + 1.0) * self.z[i]
            + (-2.0 * t3 + 3.0 * t2) * self.z[i + 1]
            + h * ((t3 - 2.0 * t2 + t) * self.dz[i] + (t3 - t2) * self.dz[i + 1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rail_irregularity_is_the_natural_spline_of_its_samples() {
        // A natural spline reproduces a straight line, passes through its samples and is zero
        // outside them.
        let x: Vec<f64> = (0..11).map(|k| 10.0 + 0.1 * k as f64).collect();
        let line: Vec<f64> = x.iter().map(|v| 1e-4 * (v - 10.0)).collect();
        let z = RailIrregularity::new(x.clone(), line).expect("valid");
        for k in 0..100 {
            let p = 10.0 + 0.01 * k as f64;
            assert!((z.eval(p) - 1e-4 * (p - 10.0)).abs() < 1e-18, "{p}");
        }
        assert_eq!(z.eval(9.99), 0.0);
        assert_eq!(z.eval(11.01), 0.0);
        let bump: Vec<f64> = x.iter().map(|v| 1e-3 * (v - 10.5).powi(2)).collect();
        let b = RailIrregularity::new(x.clone(), bump.clone()).expect("valid");
        for (p, v) in x.iter().zip(&bump) {
            assert!((b.eval(*p) - v).abs() < 1e-18);
        }
        assert_eq!(b.support(), (10.0, 11.0));
        assert!((b.max_abs() - 2.5e-4).abs() < 1e-18);
        let e = RailIrregularity::new(vec![0.0, 1.0], vec![0.0, 0.05]).unwrap_err();
        assert!(e.to_string().contains("check the units"), "{e}");
        let e = RailIrregularity::new(vec![1.0, 1.0], vec![0.0, 0.0]).unwrap_err();
        assert!(e.to_string().contains("positions[1]"), "{e}");
    }

    #[test]
    fn a_whole_wheel_is_periodic_over_its_circumference() {
        let radius = 0.5;
        let turn = std::f64::consts::TAU * radius;
        // One circumference from -1 m, r = 1e-4 (1 - cos(3 theta)) sampled finely, equal ends.
        let s: Vec<f64> = (0..=3000)
            .map(|k| -1.0 + turn * k as f64 / 3000.0)
            .collect();
        let drop = |x: f64| 1e-4 * (1.0 - (3.0 * (x + 1.0) / radius).cos());
        let mut r: Vec<f64> = s.iter().map(|&x| drop(x)).collect();
        r[3000] = r[0];
        let w = SampledIrregularity::whole_wheel(s.clone(), r.clone(), radius, 2).expect("wheel");
        let last = s[3000];
        assert_eq!(w.support(), (last - 2.0 * turn, last));
        // The same drop one, two or minus three turns away; linear between samples.
        for k in 0..50 {
            let x = -1.0 + 0.0617 * k as f64;
            for j in [-3.0, 1.0, 2.0] {
                assert!((w.eval(x + j * turn) - w.eval(x)).abs() < 1e-15, "{x} {j}");
            }
            assert!((w.eval(x) - drop(x)).abs() < 1e-9, "{x}");
        }
        // A flat's support stops at the wheel radius and its r is zero outside.
        let f = SampledIrregularity::new(vec![0.0, 0.1], vec![1e-4, 1e-4], radius).expect("flat");
        assert_eq!(
            (f.eval(-1e-9), f.eval(0.05), f.eval(0.1 + 1e-9)),
            (0.0, 1e-4, 0.0)
        );
        let e = SampledIrregularity::new(s.clone(), r.clone(), radius).unwrap_err();
        assert!(e.to_string().contains("flat.length"), "{e}");
        // Not one circumference, unequal ends, no revolutions or too many.
        let e = SampledIrregularity::whole_wheel(s[..2999].to_vec(), r[..2999].to_vec(), radius, 1)
            .unwrap_err();
        assert!(e.to_string().contains("one circumference"), "{e}");
        let mut bad = r.clone();
        bad[3000] += 1e-6;
        let e = SampledIrregularity::whole_wheel(s.clone(), bad, radius, 1).unwrap_err();
        assert!(e.to_string().contains("equal drops"), "{e}");
        for n in [0, MAX_REVOLUTIONS + 1] {
            let e = SampledIrregularity::whole_wheel(s.clone(), r.clone(), radius, n).unwrap_err();
            assert!(e.to_string().contains("revolutions"), "{e}");
        }
    }
}
