//! The rail's term `c_Rr(y)` of the gap `c_R(x) + Delta(x - s, y) + c_Rr(y)`: how far the rail
//! surface falls away from the wheel's lowest section at lateral offset `y` from the contact
//! point.
//!
//! - [`RailTerm::Crown`]: the paper's rail head, a circle of transverse radius `R_r` under a
//!   cylindrical wheel tread, `c_Rr(y) = R_r - sqrt(R_r^2 - y^2)`;
//! - [`RailTerm::Profiles`]: a measured or standard wheel on a rail profile, the undeformed
//!   lateral gap `g(y)` of the two profiles about their first contact point ([`LateralGap`]).
//!
//! A flat's removal is measured from the round wheel, so the profiles change only this term: the
//! rolling direction keeps the wheel's circle `c_R(x)`.

use std::sync::Arc;

use super::shape::{circle, circle_inverse};
use crate::error::{check_finite_slice, check_positive, Error, Result};

/// Most samples of a lateral gap.
pub const MAX_LATERAL_SAMPLES: usize = 1 << 20;

/// The undeformed lateral gap `g(y) >= 0` of a wheel and a rail profile (m), sampled at equal
/// steps of `y` (m, from the first contact point, where `g` is lowest), interpolated by the
/// natural cubic spline through the samples (C2), rising linearly past the ends.
#[derive(Clone, Debug, PartialEq)]
pub struct LateralGap {
    y0: f64,
    step: f64,
    g: Vec<f64>,
    slope: Vec<f64>,
    /// `min g` over the samples from `k` outwards: down to index 0 for `k < zero` (the side
    /// `y < 0`), up to the last for `k >= zero`.
    outer: Vec<f64>,
    /// Index of the first sample at `y >= 0`.
    zero: usize,
    /// Transverse radius of curvature of the gap at the contact point (m), for first estimates
    /// of the contact's width.
    lateral_radius: f64,
}

impl LateralGap {
    /// The gap of `g` (m) at `y = y0 + k * step` (m), with `y0 < 0 < y0 + (n - 1) step`, and the
    /// gap's transverse radius of curvature `lateral_radius` (m) at `y = 0`.
    pub fn new(y0: f64, step: f64, g: &[f64], lateral_radius: f64) -> Result<LateralGap> {
        check_positive("step", step)?;
        check_positive("lateral_radius", lateral_radius)?;
        if !y0.is_finite() {
            return Err(Error::invalid("y0", y0, "a finite lateral offset (m)"));
        }
        let n = g.len();
        if !(4..=MAX_LATERAL_SAMPLES).contains(&n) {
            return Err(Error::invalid(
                "g",
                format!("{n} samples"),
                format!("4 to {MAX_LATERAL_SAMPLES} samples"),
            ));
        }
        check_finite_slice("g", g)?;
        if let Some(k) = g.iter().position(|&v| v < 0.0) {
            return Err(Error::invalid(
                format!("g[{k}]"),
                g[k],
                "a gap >= 0 m (the first contact point has the lowest gap)",
            ));
        }
        let end = y0 + (n - 1) as f64 * step;
        if !(y0 < 0.0 && end > 0.0) {
            return Err(Error::invalid(
                "y0",
                y0,
                format!(
                    "a sampled range [y0, y0 + (n - 1) step] holding the contact point y = 0 \
                     inside (it ends at {end} m)"
                ),
            ));
        }
        let y: Vec<f64> = (0..n).map(|k| y0 + k as f64 * step).collect();
        // The contact point is a sample, and the gap is lowest (zero) there.
        let at = (-y0 / step).round() as usize;
        let lowest = g.iter().cloned().fold(f64::INFINITY, f64::min);
        if (y[at] / step).abs() > 1e-6 || g[at] > 1e-12 || g[at] > lowest {
            return Err(Error::invalid(
                "g",
                format!("{} m at y = {} m (lowest sample {lowest} m)", g[at], y[at]),
                "a sample at the contact point y = 0 (y0 a whole number of steps below it), where \
                 the gap is zero and lowest",
            ));
        }
        let mut slope = vec![0.0; n];
        super::surface::spline_slopes(&y, g, &mut slope);
        let zero = y.partition_point(|&v| v < 0.0);
        let mut outer = g.to_vec();
        for k in (zero..n - 1).rev() {
            outer[k] = outer[k].min(outer[k + 1]);
        }
        for k in 1..zero {
            outer[k] = outer[k].min(outer[k - 1]);
        }
        Ok(LateralGap {
            y0,
            step,
            g: g.to_vec(),
            slope,
            outer,
            zero,
            lateral_radius,
        })
    }

    /// The sampled range `(y_min, y_max)` (m).
    pub fn range(&self) -> (f64, f64) {
        (self.y0, self.y0 + (self.g.len() - 1) as f64 * self.step)
    }

    /// The gap's transverse radius of curvature at the contact point (m).
    pub fn lateral_radius(&self) -> f64 {
        self.lateral_radius
    }

    /// `g(y)` (m).
    #[inline]
    pub fn eval(&self, y: f64) -> f64 {
        let n = self.g.len();
        let u = (y - self.y0) / self.step;
        // Past the ends the gap rises from its end value at the end slope's magnitude: a PCA
        // reaching past the profiles sees no contact there.
        if u <= 0.0 {
            return self.g[0] + self.slope[0].abs() * (self.y0 - y);
        }
        if u >= (n - 1) as f64 {
            return self.g[n - 1] + self.slope[n - 1].abs() * (u - (n - 1) as f64) * self.step;
        }
        let k = (u as usize).min(n - 2);
        let t = u - k as f64;
        let (t2, t3) = (t * t, t * t * t);
        let h = self.step;
        (2.0 * t3 - 3.0 * t2 + 1.0) * self.g[k]
            + (-2.0 * t3 + 3.0 * t2) * self.g[k + 1]
            + h * ((t3 - 2.0 * t2 + t) * self.slope[k] + (t3 - t2) * self.slope[k + 1])
    }

    /// A half-width `w` with `g(y) >= t` for every sampled `|y| >= w`: one step beyond the
    /// outermost sample below `t` on either side (the spline may dip below its samples within a
    /// step). Infinite when a sample at either end is below `t`: the set `{g < t}` reaches the
    /// end of the profiles.
    pub fn extent(&self, t: f64) -> f64 {
        let (below, above) = self.extent_sides(t);
        below.max(above)
    }

    /// [`Self::extent`] on each side: distances `(below, above)` from the contact point.
    pub fn extent_sides(&self, t: f64) -> (f64, f64) {
        let n = self.g.len();
        if self.outer[0] < t || self.outer[n - 1] < t {
            return (f64::INFINITY, f64::INFINITY);
        }
        // Upper side: `outer` rises outward; the first index at or above `t`.
        let up = self.zero + self.outer[self.zero..].partition_point(|&v| v < t);
        // Lower side: `outer` falls with the index; the first index below `t` (or the sample
        // next to 0 when none is).
        let lo = self.outer[..self.zero]
            .partition_point(|&v| v >= t)
            .min(self.zero - 1);
        let y = |k: usize| self.y0 + k as f64 * self.step;
        let upper = (y(up) + self.step).max(0.0);
        let lower = (self.step - y(lo)).max(0.0);
        (lower, upper)
    }

    /// The lowest gap at `y <= lo` or `y >= hi` (`lo < 0 < hi`) over the samples and its `y`.
    pub fn lowest_outside(&self, lo: f64, hi: f64) -> (f64, f64) {
        let n = self.g.len();
        let y = |k: usize| self.y0 + k as f64 * self.step;
        let mut best = (f64::INFINITY, 0.0);
        for e in [lo, hi] {
            if e.is_finite() && self.eval(e) < best.0 {
                best = (self.eval(e), e);
            }
        }
        for k in 0..n {
            let yk = y(k);
            if (yk <= lo || yk >= hi) && self.g[k] < best.0 {
                best = (self.g[k], yk);
            }
        }
        best
    }
}

/// The rail's term of the gap.
#[derive(Clone, Debug, PartialEq)]
pub enum RailTerm {
    /// A rail head of this transverse radius (m) under a cylindrical tread.
    Crown(f64),
    /// The lateral gap of a wheel and a rail profile.
    Profiles(Arc<LateralGap>),
}

impl RailTerm {
    /// `c_Rr(y)` (m).
    #[inline]
    pub fn drop(&self, y: f64) -> f64 {
        match self {
            RailTerm::Crown(r) => circle(*r, y),
            RailTerm::Profiles(g) => g.eval(y),
        }
    }

    /// A half-width outside which `c_Rr >= t` (the crown's exact inverse; see
    /// [`LateralGap::extent`]).
    #[inline]
    pub fn extent(&self, t: f64) -> f64 {
        match self {
            RailTerm::Crown(r) => circle_inverse(*r, t),
            RailTerm::Profiles(g) => g.extent(t),
        }
    }

    /// The lowest `c_Rr` at `y <= lo` or `y >= hi` (`lo <= 0 <= hi`).
    pub fn lowest_outside(&self, lo: f64, hi: f64) -> f64 {
        match self {
            RailTerm::Crown(r) => circle(*r, lo.abs().min(hi)),
            RailTerm::Profiles(g) => g.lowest_outside(lo, hi).0,
        }
    }

    /// The lowest `c_Rr` at `y <= lo` and its `y`.
    pub fn lowest_below(&self, lo: f64) -> (f64, f64) {
        match self {
            RailTerm::Crown(r) => (circle(*r, lo), lo),
            RailTerm::Profiles(g) => g.lowest_outside(lo, f64::INFINITY),
        }
    }

    /// The lowest `c_Rr` at `y >= hi` and its `y`.
    pub fn lowest_above(&self, hi: f64) -> (f64, f64) {
        match self {
            RailTerm::Crown(r) => (circle(*r, hi), hi),
            RailTerm::Profiles(g) => g.lowest_outside(f64::NEG_INFINITY, hi),
        }
    }

    /// Transverse radius (m) of the Hertz estimate of the contact's width.
    pub fn lateral_radius(&self) -> f64 {
        match self {
            RailTerm::Crown(r) => *r,
            RailTerm::Profiles(g) => g.lateral_radius(),
        }
    }

    /// Whether the term is the crowned rail's (symmetric in `y`).
    pub fn is_crown(&self) -> bool {
        matches!(self, RailTerm::Crown(_))
    }

    /// The lateral range the term is defined on (m): the crown's `|y| <= R_r / 4`, the profiles'
    /// sampled range.
    pub fn range(&self) -> (f64, f64) {
        match self {
            RailTerm::Crown(r) => (-0.25 * r, 0.25 * r),
            RailTerm::Profiles(g) => g.range(),
        }
    }

    /// Bits that tell two terms apart in a memo key.
    pub(crate) fn key(&self) -> u64 {
        match self {
            RailTerm::Crown(r) => r.to_bits(),
            RailTerm::Profiles(g) => Arc::as_ptr(g) as usize as u64 | 1 << 63,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parabola(radius: f64, lo: f64, hi: f64, step: f64) -> LateralGap {
        let n = ((hi - lo) / step).round() as usize + 1;
        let g: Vec<f64> = (0..n)
            .map(|k| {
                let y = lo + k as f64 * step;
                y * y / (2.0 * radius)
            })
            .collect();
        LateralGap::new(lo, step, &g, radius).expect("gap")
    }

    #[test]
    fn reproduces_a_parabola_between_samples() {
        let g = parabola(0.3, -0.02, 0.03, 1e-4);
        for &y in &[-0.0123, -1e-6, 0.0, 3.3e-5, 0.0177] {
            let want = y * y / 0.6;
            // A natural spline's end condition disturbs a few cells at each end only.
            assert!((g.eval(y) - want).abs() < 1e-12, "{y}");
        }
    }

    #[test]
    fn extent_bounds_the_sublevel_set_on_both_sides() {
        let g = parabola(0.3, -0.02, 0.03, 1e-4);
        let t = 2e-4;
        let w = g.extent(t);
        let exact = (2.0 * 0.3 * t).sqrt();
        assert!(w >= exact && w <= exact + 3e-4, "{w} {exact}");
        // Reaching the end of the samples is infinite.
        assert!(g.extent(1e-3).is_infinite());
    }

    #[test]
    fn an_asymmetric_gap_takes_the_wider_side() {
        let n = 401;
        let (lo, step) = (-0.02, 1e-4);
        let gs: Vec<f64> = (0..n)
            .map(|k| {
                let y: f64 = lo + k as f64 * step;
                if y < 0.0 {
                    y * y / 0.2
                } else {
                    y * y / 1.0
                }
            })
            .collect();
        let g = LateralGap::new(lo, step, &gs, 0.3).expect("gap");
        let t = 1e-4;
        let w = g.extent(t);
        assert!((0.01..=0.0103).contains(&w), "{w}");
        let (v, y) = g.lowest_outside(-0.005, 0.005);
        assert!(
            (v - 0.005f64.powi(2)).abs() < 1e-12 && y == 0.005,
            "{v} {y}"
        );
    }

    #[test]
    fn refuses_bad_samples() {
        assert!(LateralGap::new(0.001, 1e-4, &[0.0; 8], 0.3).is_err());
        assert!(LateralGap::new(-0.001, 1e-4, &[0.0, -1e-9, 0.0, 0.0], 0.3).is_err());
        assert!(LateralGap::new(-0.001, 0.0, &[0.0; 8], 0.3).is_err());
        assert!(LateralGap::new(-0.001, 1e-4, &[0.0, f64::NAN, 0.0, 0.0], 0.3).is_err());
        // The contact point must be a sample, with the lowest gap, zero.
        let flat = [0.0; 30];
        assert!(LateralGap::new(-0.001, 1e-4, &flat, 0.3).is_ok());
        assert!(LateralGap::new(-0.00105, 1e-4, &flat, 0.3).is_err());
        let mut raised = [1e-6; 30];
        raised[3] = 0.0;
        assert!(LateralGap::new(-0.001, 1e-4, &raised, 0.3).is_err());
    }

    #[test]
    fn crown_term_is_the_circle() {
        let c = RailTerm::Crown(0.3);
        assert_eq!(c.drop(0.01), circle(0.3, 0.01));
        assert_eq!(c.extent(1e-4), circle_inverse(0.3, 1e-4));
        assert_eq!(c.lowest_outside(-0.004, 0.006), circle(0.3, 0.004));
    }
}
