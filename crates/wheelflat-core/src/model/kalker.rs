//! In-loop Kalker contact: the non-Hertzian normal problem of the flat solved inside the time
//! loop wherever the flat is near the contact, Hertz elsewhere.
//!
//! For `|s| <= near` (the flat's half support plus a margin covering the contact patch) and a
//! compression `delta > 0`, the force is that of Kalker's normal problem for the 3-D gap of the
//! flat at position `s` under the rigid approach `delta` (measured, like the dynamics' `delta`,
//! from the first contact of the rigid bodies: physics reference, sections 3 and 4), solved on a
//! PCA fitted to the contact by [`FlatContactSolver::solve_approach`]. Elsewhere the round wheel's
//! Hertz law with the same combined modulus applies.
//!
//! Warm start: consecutive evaluations (the Runge-Kutta stages and steps) are close in `s` and
//! `delta`, so the last fitted PCA and its pressure field are kept: the next evaluation builds the
//! gap on that PCA and solves from the previous pressures (extrapolated linearly in `s` from the
//! last two, clipped at zero, and scaled by `sqrt(delta/delta_prev)`, the Hertzian growth of the
//! peak pressure), which typically converges in a few iterations. The PCA
//! is refitted (a full [`FlatContactSolver::solve_approach`]) when the contact reaches its border,
//! when the contact fills less than half of it in either direction (resolution), or when the gap
//! has a basin below `delta` entirely outside it (the flat touching in a second place).
//!
//! The recorded output samples are evaluated at dense-output times that jump back within each
//! step: they keep their own pressures ([`ContactLaw::set_context`]) on the shared fitted PCA, so
//! the stepping's warm start is not disturbed and the samples, which advance monotonically,
//! warm-start from each other. The PCA itself is shared (a refit by either context serves both,
//! its pressures the start of both): separate PCAs would double the refits and solve the
//! recorded samples on a different discretisation from the steps around them.
//!
//! A failed solve makes the force NaN and is reported by [`ContactLaw::failure`], which the
//! driver returns as the run's error.

use super::contact::{hertz_constant, ContactLaw, Hertz};
use crate::contact::{Grid, Load, NormalSolver};
use crate::error::{check_non_negative, Error, Result};
use crate::geometry::{FlatContactOptions, FlatContactSolver, Pca, WheelFlat};
use std::sync::Mutex;

/// The fitted PCA shared by the evaluation contexts, with each context's last pressures.
struct Warm {
    pca: Pca,
    solver: NormalSolver,
    /// Last pressure field and approach per context (both set to the fitted solution at a refit).
    pressure: [Vec<f64>; 2],
    approach: [f64; 2],
    /// Flat position of those pressures, and the context's solution before (for extrapolation).
    position: [f64; 2],
    pressure_prev: [Vec<f64>; 2],
    position_prev: [f64; 2],
}

struct State {
    solver: FlatContactSolver,
    warm: Option<Warm>,
    context: usize,
    gap: Vec<f64>,
    init: Vec<f64>,
    solves: usize,
    refits: usize,
    error: Option<Error>,
}

impl State {
    fn force(
        &mut self,
        flat: &WheelFlat,
        s: f64,
        delta: f64,
        opts: &FlatContactOptions,
    ) -> Result<f64> {
        let c = self.context;
        if let Some(w) = self.warm.as_mut() {
            let pw = w.pca.window();
            let elsewhere = flat
                .sublevel_intervals(s, delta)?
                .iter()
                .any(|(a, b)| *b < pw.x_min || *a > pw.x_max);
            if !elsewhere {
                let n = w.pca.len();
                self.gap.resize(n, 0.0);
                self.init.resize(n, 0.0);
                flat.gap_into(s, &w.pca, &mut self.gap)?;
                let scale = (delta / w.approach[c]).max(0.0).sqrt();
                // Linear extrapolation in s from the context's last two solutions (the field
                // shifts as the flat passes), limited to twice their spacing.
                let span = w.position[c] - w.position_prev[c];
                let x = if span.abs() > 1e-9 {
                    ((s - w.position[c]) / span).clamp(0.0, 2.0)
                } else {
                    0.0
                };
                for ((i, p), q) in self
                    .init
                    .iter_mut()
                    .zip(&w.pressure[c])
                    .zip(&w.pressure_prev[c])
                {
                    *i = (p + x * (p - q)).max(0.0) * scale;
                }
                match w.solver.solve(
                    &self.gap,
                    Load::Approach(delta),
                    &opts.solve,
                    Some(&self.init),
                ) {
                    Ok(sol) => {
                        let (nx, ny) = (w.pca.nx, w.pca.ny);
                        let (mut i0, mut i1, mut j0, mut j1) = (nx, 0, ny, 0);
                        for (k, p) in sol.pressure.iter().enumerate() {
                            if *p > 0.0 {
                                let (i, j) = (k / ny, k % ny);
                                i0 = i0.min(i);
                                i1 = i1.max(i);
                                j0 = j0.min(j);
                                j1 = j1.max(j);
                            }
                        }
                        let filled = i1 >= i0
                            && j1 >= j0
                            && 2 * (i1 - i0 + 1) >= nx
                            && 2 * (j1 - j0 + 1) >= ny;
                        if filled {
                            w.pressure_prev[c] =
                                std::mem::replace(&mut w.pressure[c], sol.pressure);
                            w.position_prev[c] = w.position[c];
                            w.position[c] = s;
                            w.approach[c] = delta;
                            return Ok(sol.force);
                        }
                    }
                    Err(Error::PcaTooSmall { .. }) => {}
                    Err(e) => return Err(e),
                }
            }
        }
        self.refits += 1;
        let fit = self.solver.solve_approach(flat, s, delta, None)?;
        let grid = Grid::new(fit.pca.nx, fit.pca.ny, fit.pca.dx, fit.pca.dy)?;
        self.warm = Some(Warm {
            pca: fit.pca,
            solver: NormalSolver::new(grid, opts.e_star)?,
            pressure: [fit.pressure.clone(), fit.pressure.clone()],
            approach: [delta; 2],
            position: [s; 2],
            pressure_prev: [fit.pressure.clone(), fit.pressure],
            position_prev: [s; 2],
        });
        Ok(fit.force)
    }
}

/// The in-loop Kalker contact of one run (its solver state is per run: do not share it between
/// concurrent runs).
pub struct KalkerContact {
    flat: WheelFlat,
    opts: FlatContactOptions,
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
            opts,
            hertz: Hertz::new(k_h)?,
            near,
            state: Mutex::new(State {
                solver: FlatContactSolver::new(opts)?,
                warm: None,
                context: 0,
                gap: vec![],
                init: vec![],
                solves: 0,
                refits: 0,
                error: None,
            }),
        })
    }

    /// Number of PCA refits (full fitted solves) made so far.
    pub fn refits(&self) -> usize {
        self.state.lock().map(|s| s.refits).unwrap_or(0)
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
        match st.force(&self.flat, s, delta, &self.opts) {
            Ok(f) => f,
            Err(e) => {
                st.error = Some(e);
                f64::NAN
            }
        }
    }

    fn approach(&self, f: f64, s: f64) -> f64 {
        self.hertz.approach(f, s)
    }

    fn accuracy(&self, s: f64) -> f64 {
        if s.is_nan() || s.abs() > self.near {
            0.0
        } else {
            self.opts.solve.tol
        }
    }

    fn set_context(&self, context: usize) {
        if let Ok(mut st) = self.state.lock() {
            st.context = context.min(1);
        }
    }

    fn failure(&self) -> Option<Error> {
        self.state.lock().ok().and_then(|s| s.error.clone())
    }

    fn evaluations(&self) -> (usize, usize) {
        (self.solves(), self.refits())
    }
}
