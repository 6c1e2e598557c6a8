//! In-loop Kalker contact: the non-Hertzian normal problem of the flat solved inside the time
//! loop wherever the flat is near the contact, Hertz elsewhere.
//!
//! For `|s| <= near` (the flat's half support plus a margin covering the contact patch) and a
//! compression `delta > 0`, the force is that of Kalker's normal problem for the 3-D gap of the
//! flat at position `s` under the rigid approach `delta` (measured, like the dynamics' `delta`,
//! from the first contact of the rigid bodies: physics reference, sections 3 and 4), solved on a
//! PCA fitted to the contact by [`FlatContactSolver::solve_approach`]. Elsewhere the round wheel's
//! Hertz law with the same combined modulus applies. A failed solve (PCA too small, no
//! convergence) makes the force NaN and is reported by [`ContactLaw::failure`], which the driver
//! returns as the run's error.

use super::contact::{hertz_constant, ContactLaw, Hertz};
use crate::error::{check_non_negative, Error, Result};
use crate::geometry::{FlatContactOptions, FlatContactSolver, WheelFlat};
use std::sync::Mutex;

struct State {
    solver: FlatContactSolver,
    solves: usize,
    error: Option<Error>,
}

/// The in-loop Kalker contact of one run (its solver state is per run: do not share it between
/// concurrent runs).
pub struct KalkerContact {
    flat: WheelFlat,
    hertz: Hertz,
    near: f64,
    state: Mutex<State>,
}

impl KalkerContact {
    /// `margin` (m) widens the Kalker zone beyond the flat's half length.
    pub fn new(flat: WheelFlat, opts: FlatContactOptions, margin: f64) -> Result<Self> {
        check_non_negative("kalker_margin", margin)?;
        let k_h = hertz_constant(flat.wheel_radius(), flat.rail_radius(), opts.e_star)?;
        let near = 0.5 * flat.length() + margin;
        Ok(KalkerContact {
            flat,
            hertz: Hertz::new(k_h)?,
            near,
            state: Mutex::new(State {
                solver: FlatContactSolver::new(opts)?,
                solves: 0,
                error: None,
            }),
        })
    }

    /// Number of Kalker solves made so far.
    pub fn solves(&self) -> usize {
        self.state.lock().map(|s| s.solves).unwrap_or(0)
    }
}

impl ContactLaw for KalkerContact {
    fn force(&self, delta: f64, s: f64) -> f64 {
        if delta <= 0.0 {
            return 0.0;
        }
        if s.is_nan() || s.abs() > self.near {
            return self.hertz.force(delta, s);
        }
        let Ok(mut st) = self.state.lock() else {
            return f64::NAN;
        };
        if st.error.is_some() {
            return f64::NAN;
        }
        st.solves += 1;
        match st.solver.solve_approach(&self.flat, s, delta, None) {
            Ok(c) => c.force,
            Err(e) => {
                st.error = Some(e);
                f64::NAN
            }
        }
    }

    fn approach(&self, f: f64, s: f64) -> f64 {
        self.hertz.approach(f, s)
    }

    fn failure(&self) -> Option<Error> {
        self.state.lock().ok().and_then(|s| s.error.clone())
    }

    fn evaluations(&self) -> usize {
        self.solves()
    }
}
