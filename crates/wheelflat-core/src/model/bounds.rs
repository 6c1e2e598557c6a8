//! Checks and summaries of a run: the other wheels' own defects and the time they need, the
//! physical bound on the wheels' displacement and the intervals without contact.

use super::{ContactPoint, RunSettings, SampledIrregularity};
use crate::error::{Error, Result};
use crate::vehicle::Vehicle;

/// A defect of a wheel's own, besides the run's flat (on another wheel; the same contact law):
/// its irregularity and where its centre meets the rail, `delay` (m) beyond the flat's meeting
/// point (`R phi` for a defect at angle `phi` behind the flat's on a wheel of radius `R`
/// turning with it).
#[derive(Clone, Debug, PartialEq)]
pub struct WheelDefect {
    /// The wheel (as `RunSettings::flat_wheel`).
    pub wheel: usize,
    /// Its irregularity `r(s)`.
    pub irregularity: SampledIrregularity,
    /// Where its centre meets the rail, beyond the flat's meeting point (m).
    pub delay: f64,
}

/// The run time the other wheels' defects need (s from the start, `time_after` included; 0
/// without any): the run starts with the first wheelset's contact at `x0`, and each defect must
/// still be ahead of its contact then.
pub(super) fn defects_passage(
    st: &RunSettings,
    vehicle: &Vehicle,
    x0: f64,
    x_flat: f64,
) -> Result<f64> {
    let mut end = 0.0f64;
    for (k, d) in st.wheel_defects.iter().enumerate() {
        let name = format!("wheel_defects (wheel {})", d.wheel);
        // The flat's wheels: the flat wheel, and its partner with `flat_both`.
        let flat_wheel =
            d.wheel == st.flat_wheel || (st.flat_both && d.wheel / 2 == st.flat_wheel / 2);
        let repeated = st.wheel_defects[..k].iter().any(|e| e.wheel == d.wheel);
        if d.wheel >= vehicle.n_wheels() || flat_wheel || repeated {
            return Err(Error::invalid(
                name,
                d.wheel,
                format!(
                    "a wheel 0 to {} that carries neither the flat (wheel {}{}) nor another \
                     defect",
                    vehicle.n_wheels() - 1,
                    st.flat_wheel,
                    if st.flat_both { " and its partner" } else { "" }
                ),
            ));
        }
        if !d.delay.is_finite() || d.delay.abs() > 1e3 {
            return Err(Error::invalid(
                name,
                d.delay,
                "a finite distance (m) within 1 km",
            ));
        }
        let (s_lo, s_hi) = d.irregularity.support();
        let x_wheel = x0 - vehicle.axle_offsets[d.wheel / 2];
        let x_defect = x_flat + d.delay;
        // s = x_defect - x_wheel(t): the defect starts at s_hi and ends at s_lo.
        if x_defect - x_wheel < s_hi {
            return Err(Error::invalid(
                name,
                format!("a defect meeting the rail at {x_defect:.4} m"),
                format!(
                    "a defect still ahead of its contact when the run starts (its wheel is at \
                     {x_wheel:.4} m then): give it a larger angle or lengthen time_before"
                ),
            ));
        }
        end = end.max((x_defect - s_lo - x_wheel) / st.speed + st.time_after);
    }
    Ok(end)
}

/// The physical bound of a run: no wheel moves further than [`WheelBound::REACH`] plus ten
/// times the depth of the irregularity from its static position. A flat of depth `d` lets the
/// wheel drop by `d` and the impact drive it a few times the static deflection (about 1 mm)
/// further; a wheel 20 mm away is an integration that has gone unstable (tolerances too loose
/// for the contact stiffness), not a result.
pub(super) struct WheelBound {
    static_position: Vec<f64>,
    limit: f64,
}

impl WheelBound {
    /// Fixed part of the bound (m).
    const REACH: f64 = 0.02;

    pub(super) fn new(static_position: &[f64], depth: f64) -> Self {
        WheelBound {
            static_position: static_position.to_vec(),
            limit: Self::REACH + 10.0 * depth.abs(),
        }
    }

    pub(super) fn check(&self, t: f64, c: &[ContactPoint]) -> Result<()> {
        for (w, p) in c.iter().enumerate() {
            let moved = p.wheel - self.static_position[w];
            if moved.is_nan() || moved.abs() > self.limit {
                return Err(Error::Integration {
                    time: t,
                    detail: format!(
                        "the {} wheel moved {:.3e} m from its static position, beyond the \
                         physical bound of {:.3e} m (20 mm + 10 x the irregularity's depth): \
                         the integration is unstable; tighten rtol / atol",
                        wheel_name(w, c.len()),
                        moved,
                        self.limit
                    ),
                });
            }
        }
        Ok(())
    }
}

/// A wheel's name in messages: "left" / "right" for one wheelset, else with its wheelset.
pub fn wheel_name(w: usize, n_wheels: usize) -> String {
    let side = if w % 2 == 0 { "left" } else { "right" };
    if n_wheels <= 2 {
        side.to_string()
    } else {
        format!("wheelset {} {side}", w / 2)
    }
}

/// Intervals `(t_start, t_end)` in which the compression `d` sampled at `t` is not positive,
/// the zero crossings interpolated linearly between samples.
pub(super) fn lost_contact_intervals(t: &[f64], d: &[f64]) -> Vec<(f64, f64)> {
    let mut out = vec![];
    let cross = |i: usize| {
        // Zero of the compression between samples i-1 and i.
        let (a, b) = (d[i - 1], d[i]);
        t[i - 1] + (t[i] - t[i - 1]) * a / (a - b)
    };
    let mut start: Option<f64> = if d[0] <= 0.0 { Some(t[0]) } else { None };
    for i in 1..d.len() {
        match (start, d[i] <= 0.0) {
            (None, true) => start = Some(cross(i)),
            (Some(t0), false) => {
                out.push((t0, cross(i)));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(t0) = start {
        out.push((t0, t[t.len() - 1]));
    }
    out
}
