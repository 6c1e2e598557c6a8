//! The contact plane's limits of a flat's windows on the crowned rail (real profiles: see
//! `profiles`).

use super::{WheelFlat, Window};
use crate::error::{Error, Result};

impl WheelFlat {
    /// `w` with every edge beyond the contact plane's limit (`|v| <= R / 4`, the smaller radius)
    /// pulled in to 95 % of it (room for the widening that matches a cached element aspect
    /// ratio); a window inside the limit is returned unchanged.
    pub(crate) fn clamp_window(&self, w: Window) -> Window {
        if !self.rail.is_crown() {
            return self.clamp_window_profiles(w);
        }
        let lim = 0.25 * self.wheel_radius.min(self.rail_radius);
        let pull = |v: f64| {
            if v.abs() > lim {
                (0.95 * lim).copysign(v)
            } else {
                v
            }
        };
        Window {
            x_min: pull(w.x_min),
            x_max: pull(w.x_max),
            y_min: pull(w.y_min),
            y_max: pull(w.y_max),
        }
    }

    pub(super) fn check_window(&self, w: &Window) -> Result<()> {
        if !self.rail.is_crown() {
            return self.check_window_profiles(w);
        }
        let lim = 0.25 * self.wheel_radius.min(self.rail_radius);
        for (name, v) in [
            ("window x_min", w.x_min),
            ("window x_max", w.x_max),
            ("window y_min", w.y_min),
            ("window y_max", w.y_max),
        ] {
            if !(v.is_finite() && v.abs() <= lim) {
                return Err(Error::invalid(
                    name,
                    v,
                    format!("a finite offset with |value| <= {lim} m"),
                ));
            }
        }
        Ok(())
    }
}
