//! Sampled wheel irregularity `r(s)`: the drop of the wheel centre (m, >= 0) as a function of the
//! position `s` of the flat centre relative to the contact point (physics reference, section 3).
//!
//! Samples on a strictly increasing grid, linearly interpolated (exact at the samples; the fresh
//! flat's kink at `s = 0` stays a kink), and `r = 0` outside the sampled support.

use crate::error::{check_finite_slice, Error, Result};

/// `r(s)` from samples.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledIrregularity {
    s: Vec<f64>,
    r: Vec<f64>,
}

impl SampledIrregularity {
    /// From samples; `wheel_radius` bounds the support (a flat longer than the wheel radius, or
    /// deeper than a tenth of it, is not a flat this model can take).
    pub fn new(s: Vec<f64>, r: Vec<f64>, wheel_radius: f64) -> Result<Self> {
        if s.len() < 2 || r.len() != s.len() {
            return Err(Error::invalid(
                "irregularity",
                format!("{} positions and {} values", s.len(), r.len()),
                "equally many (>= 2) positions and values",
            ));
        }
        check_finite_slice("irregularity positions", &s)?;
        check_finite_slice("irregularity values", &r)?;
        for i in 1..s.len() {
            if s[i] <= s[i - 1] {
                return Err(Error::invalid(
                    format!("irregularity positions[{i}]"),
                    s[i],
                    "strictly increasing positions",
                ));
            }
        }
        if let Some(i) = r.iter().position(|v| *v < 0.0) {
            return Err(Error::invalid(
                format!("irregularity values[{i}]"),
                r[i],
                "a wheel-centre drop >= 0",
            ));
        }
        let extent = s[s.len() - 1] - s[0];
        if extent > wheel_radius {
            return Err(Error::invalid(
                "flat.length",
                extent,
                format!("a flat shorter than the wheel radius {wheel_radius} m"),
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
        Ok(SampledIrregularity { s, r })
    }

    /// Largest `r` (m): the deepest drop of the wheel centre.
    pub fn depth(&self) -> f64 {
        self.r.iter().cloned().fold(0.0, f64::max)
    }

    /// First and last sampled positions.
    pub fn support(&self) -> (f64, f64) {
        (self.s[0], self.s[self.s.len() - 1])
    }

    /// `r(s)`, 0 outside the support.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.s.len();
        if x.is_nan() || x < self.s[0] || x > self.s[n - 1] {
            return 0.0;
        }
        let i = (self.s.partition_point(|v| *v <= x)).clamp(1, n - 1) - 1;
        let w = (x - self.s[i]) / (self.s[i + 1] - self.s[i]);
        (1.0 - w) * self.r[i] + w * self.r[i + 1]
    }
}
