//! A flat on real wheel and rail profiles: the rail's term of the gap is the profiles' lateral
//! gap about their first contact point instead of the crowned rail's circle.
//!
//! The flat's removal is unchanged (its lateral law still uses the rail head radius the flat was
//! ground by, or the profiles' gap with the ground-by-rail and depth-scaled laws, see
//! [`WheelFlat::on_profiles`]); the contact plane's lateral limits become the sampled range of
//! the profiles.

use std::sync::Arc;

use super::super::lateral::{LateralGap, RailTerm};
use super::super::shape::{circle, circle_inverse, FlatShape};
use super::search::{minimise_piece, sublevel_intervals};
use super::{WheelFlat, Window};
use crate::error::{check_positive, Error, Result};

impl WheelFlat {
    /// The flat with the rail's term of its gap taken from real profiles: `gap` is the lateral
    /// gap `g(y)` of the wheel and rail profiles about their first contact point, `y` from the
    /// flat's centre line. The depth-scaled and ground-by-rail lateral laws then follow the
    /// profiles' gap too (the flat takes the shape of the rail surface that ground it); a sampled
    /// surface keeps its own removal.
    pub fn on_profiles(mut self, gap: LateralGap) -> Result<WheelFlat> {
        let rail = RailTerm::Profiles(Arc::new(gap));
        if let FlatShape::Surface(g) = &self.shape {
            self.shape = FlatShape::Surface(Arc::new(g.with_rail(&rail)));
        }
        self.rail = rail;
        // The ground-by-rail law's raw gap `c_R + max(Delta_0, g)` is still lowest where `g`
        // is (y = 0); the depth-scaled law's sections are searched across the tread.
        Ok(self)
    }

    /// The rail's term of the gap.
    pub fn rail_term(&self) -> &RailTerm {
        &self.rail
    }

    fn profile_limits(&self) -> (f64, f64, f64) {
        let (lo, hi) = self.rail.range();
        (0.25 * self.wheel_radius, lo, hi)
    }

    pub(super) fn clamp_window_profiles(&self, w: Window) -> Window {
        // Within the limits of `check_window_profiles` (a quarter of the range past its ends),
        // so that a contact near the ends of the profiles keeps a window around it.
        let (lx, lo, hi) = self.profile_limits();
        let reach = 0.2 * (hi - lo);
        let (lo, hi) = (lo - reach / 0.95, hi + reach / 0.95);
        let pull = |v: f64, lo: f64, hi: f64| {
            if v < lo {
                0.95 * lo
            } else if v > hi {
                0.95 * hi
            } else {
                v
            }
        };
        Window {
            x_min: pull(w.x_min, -lx, lx),
            x_max: pull(w.x_max, -lx, lx),
            y_min: pull(w.y_min, lo, hi),
            y_max: pull(w.y_max, lo, hi),
        }
    }

    /// The lowest gap over the tread at `x` on real profiles: the sections at `|y| <= w` on
    /// both sides (within the profiles' range). `r = r(s)`.
    pub(super) fn lowest_gap_profiles(&self, s: f64, r: f64, x: f64, w: f64) -> f64 {
        let (lo, hi) = self.lateral_bounds();
        let (a, b) = ((-w).max(lo), w.min(hi));
        let mut m = f64::INFINITY;
        for k in 0..=64 {
            let y = a + (b - a) * k as f64 / 64.0;
            m = m.min(self.raw_gap(&self.section(y), s, x, y) - r);
        }
        m
    }

    /// The lateral bounds `(y_min, y_max)` of the set `{h < approach}` at flat position `s`
    /// (`(rs, y0)`: `r(s)` and the first contact's `y`; `yl` the search half-width), each side
    /// on its own: real profiles are not symmetric about the contact point.
    pub(super) fn lateral_sublevel_profiles(
        &self,
        s: f64,
        (r, y0): (f64, f64),
        approach: f64,
        yl: f64,
    ) -> Result<(f64, f64)> {
        let (lo, hi) = self.lateral_bounds();
        let (a, b) = ((-yl).max(lo), yl.min(hi));
        let (y_min, y_max) = if let FlatShape::Surface(g) = &self.shape {
            g.lateral_bounds(self.wheel_radius, &self.rail, s, (r, y0), approach)
        } else {
            let gy = |y: f64| -> f64 { self.section_irregularity(s, y).0 + self.rail.drop(y) - r };
            let yv = sublevel_intervals(&gy, a, b, approach, 64, None);
            (yv.first().map_or(a, |v| v.0), yv.last().map_or(b, |v| v.1))
        };
        let (rlo, rhi) = self.rail.range();
        if y_min <= lo || y_max >= hi {
            return Err(Error::invalid(
                "approach",
                approach,
                format!(
                    "an approach whose contact stays inside the profiles' range [{rlo}, {rhi}] \
                     m about the contact point (the set h < approach reaches [{y_min}, {y_max}] \
                     m)"
                ),
            ));
        }
        Ok((y_min.max(a), y_max.min(b)))
    }

    /// [`WheelFlat::first_contact`] when the centre section does not govern, on real
    /// profiles: the sections searched on both sides of the contact point, within the
    /// profiles' range (`(r0, x0)`: the centre section's irregularity and its `x`).
    pub(super) fn first_contact_profiles(&self, s: f64, (r0, x0): (f64, f64)) -> (f64, f64, f64) {
        let g = |eta: f64| self.section_irregularity(s, eta).0 + self.rail.drop(eta);
        let (lo, hi) = self.lateral_bounds();
        let w = self.lateral_half_width();
        let mut best = (r0, 0.0);
        for (a, b) in [(0.0, w.min(hi)), ((-w).max(lo), 0.0)] {
            if b > a {
                let (v, eta) = minimise_piece(&g, a, b);
                if v < best.0 {
                    best = (v, eta);
                }
            }
        }
        if best.0 < r0 {
            (best.0, self.section_irregularity(s, best.1).1, best.1)
        } else {
            (r0, x0, 0.0)
        }
    }

    /// The lateral search range on real profiles: their range less 2 %.
    fn lateral_bounds(&self) -> (f64, f64) {
        let (lo, hi) = self.rail.range();
        (0.98 * lo, 0.98 * hi)
    }

    pub(super) fn check_window_profiles(&self, w: &Window) -> Result<()> {
        let (lx, lo, hi) = self.profile_limits();
        for (name, v) in [("window x_min", w.x_min), ("window x_max", w.x_max)] {
            if !(v.is_finite() && v.abs() <= lx) {
                return Err(Error::invalid(
                    name,
                    v,
                    format!("a finite offset with |value| <= {lx} m"),
                ));
            }
        }
        // A PCA may reach past the profiles by a quarter of their range (the fitted windows'
        // margins): the gap rises there from its end value (`LateralGap::eval`), and a contact
        // that reaches the end is refused by the sublevel sets.
        let reach = 0.25 * (hi - lo);
        let (lo, hi) = (lo - reach, hi + reach);
        for (name, v) in [("window y_min", w.y_min), ("window y_max", w.y_max)] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(Error::invalid(
                    name,
                    v,
                    format!(
                        "a lateral offset inside [{lo}, {hi}] m about the contact point (the \
                         profiles' range and a quarter of it on either side)"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// [`WheelFlat::sublevel_range`] on real profiles: the lateral half-range from the samples of
    /// the profiles' gap, an error when the set reaches the end of the profiles.
    pub(super) fn sublevel_range_profiles(&self, r: f64, approach: f64) -> Result<(f64, f64)> {
        check_positive("approach", approach)?;
        let rw = self.wheel_radius;
        let t = approach + r;
        let (lx, _, _) = self.profile_limits();
        if t >= circle(rw, lx) {
            return Err(Error::invalid(
                "approach",
                approach,
                "an approach small against the wheel radius (the contact must stay small)",
            ));
        }
        // `g < approach + r(s)` bounds the set loosely (by the flat's depth): cut at the
        // farther end of the profiles; each side is checked against its own end by
        // `lateral_sublevel_profiles`.
        let (lo, hi) = self.lateral_bounds();
        Ok((
            circle_inverse(rw, t),
            self.rail.extent(t).min(lo.abs().max(hi)),
        ))
    }
}
