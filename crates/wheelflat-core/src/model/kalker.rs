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
//! The recorded output samples (dense-output times, which jump back within each step) are
//! solved on a law of their own ([`ContactLaw::sampler`]): their own fitted PCAs and warm
//! starts, advancing monotonically from sample to sample, so that a run can solve them on a
//! second thread while the stepping goes on. The price is that a sample and the steps around it
//! may sit on different PCAs: at 24 x 24 their forces differ by the grid's discretisation error
//! (up to about 1 % at the impact against a 48 x 48 run, for the stepping and the samples alike).
//! Within one law, the two contexts of [`ContactLaw::set_context`] keep separate pressures on a
//! shared PCA (a caller that evaluates samples on the stepping law itself gets that).
//!
//! In the dynamics the rail's residual flexibility is a spring in series with the contact: the
//! law answers that series problem directly ([`ContactLaw::series_force`]) by one solve on the
//! kept PCA with the spring as a uniform term of the influence coefficients
//! ([`crate::contact::NormalSolver::solve_series`]). When the kept PCA no longer fits, the law
//! refits it at the contact's own approach estimated from the last force, and solves the series
//! problem on the new PCA; only if that does not fit either does it decline, and the caller
//! iterates on the plain law (which refits).
//!
//! The solves run on the fit's cached kernels (one per quantised aspect ratio of the PCA, on a
//! base grid: [`FlatContactSolver`] scales pressures, forces and the series compliance), so a
//! refit builds no new influence kernel.
//!
//! A failed solve makes the force NaN and is reported by [`ContactLaw::failure`], which the
//! driver returns as the run's error.

use super::contact::{hertz_constant, ContactLaw, Hertz};
use crate::contact::Load;
use crate::error::{check_non_negative, Error, Result};
use crate::geometry::{FlatContact, FlatContactOptions, FlatContactSolver, Pca, WheelFlat};
use std::sync::{Arc, Mutex};

/// Relative margin of the in-loop PCA around the contact ([`FlatContactOptions::margin`] of the
/// runs' law; the tables keep the tighter default). Growth of the contact to the PCA border is
/// what makes most refits (a full solve wasted on the old PCA, then the fit), so room to grow
/// pays; the resolution lost is small. Measured on the 50 km/h Case A run of the fresh flat,
/// 24 x 24, against the same run on 48 x 48: margin 0.04 gives 117 refits and a largest force
/// difference of 0.75 % (rms 68 N), 0.2 gives 58 refits and 0.74 % (rms 63 N), 0.3 gives 43
/// refits but 0.93 % (rms 93 N).
pub const IN_LOOP_PCA_MARGIN: f64 = 0.2;

/// The fitted PCA shared by the evaluation contexts, with each context's last pressures.
struct Warm {
    pca: Pca,
    /// Last pressure field, approach and force per context (all set to the fitted solution at a
    /// refit).
    pressure: [Vec<f64>; 2],
    approach: [f64; 2],
    force: [f64; 2],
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

/// The contact's own approach under the total compression `d0` in series with a spring of
/// compliance `g`, estimated from context `c`'s last force; `d0` itself (an upper bound) when
/// that estimate is not positive (after a loss of contact the last force says nothing).
fn own_approach(w: &Warm, c: usize, d0: f64, g: f64) -> f64 {
    let own = d0 - g * w.force[c];
    if own > 0.0 {
        own
    } else {
        d0
    }
}

impl State {
    /// The solve on the kept PCA, warm-started: for the compression `delta`, or with `series =
    /// Some(g)` for the total compression `delta` shared with a series spring of compliance `g`.
    /// `Ok(None)` when the PCA no longer fits (a refit is needed).
    fn warm_solve(
        &mut self,
        flat: &WheelFlat,
        s: f64,
        delta: f64,
        series: Option<f64>,
        opts: &FlatContactOptions,
    ) -> Result<Option<(f64, f64)>> {
        let c = self.context;
        let Some(w) = self.warm.as_mut() else {
            return Ok(None);
        };
        let pw = w.pca.window();
        // r(s), shared by the checks and the gap.
        let r = flat.irregularity(s);
        // A basin of the gap below the contact's approach outside the PCA would carry contact
        // the PCA cannot see. In series the approach is known after the solve only: checked
        // at the estimate first (no solve wasted), and at the solution's approach after.
        let elsewhere = |level: f64| -> Result<bool> {
            flat.basin_outside_at(s, r, level, (pw.x_min, pw.x_max))
        };
        // The contact's own approach: given, or estimated through the spring.
        let own = match series {
            Some(g) => own_approach(w, c, delta, g),
            None => delta,
        };
        if elsewhere(own)? {
            return Ok(None);
        }
        let n = w.pca.len();
        self.gap.resize(n, 0.0);
        self.init.resize(n, 0.0);
        flat.gap_into_at(s, r, &w.pca, &mut self.gap)?;
        let scale = (own / w.approach[c]).max(0.0).sqrt();
        // Linear extrapolation in s from the context's last two solutions (the field shifts as
        // the flat passes), limited to twice their spacing.
        let span = w.position[c] - w.position_prev[c];
        let x = if span.abs() > 1e-9 {
            ((s - w.position[c]) / span).clamp(0.0, 2.0)
        } else {
            0.0
        };
        // The solve runs on the fit's cached kernel of this aspect ratio (base units: see
        // FlatContactSolver::base_solver): pressures times lambda, compliance times lambda.
        let (solver, lambda) = self.solver.base_solver(&w.pca)?;
        for ((i, p), q) in self
            .init
            .iter_mut()
            .zip(&w.pressure[c])
            .zip(&w.pressure_prev[c])
        {
            *i = (p + x * (p - q)).max(0.0) * scale * lambda;
        }
        let res = match series {
            Some(g) => {
                solver.solve_series(&self.gap, delta, g * lambda, &opts.solve, Some(&self.init))
            }
            None => solver.solve(
                &self.gap,
                Load::Approach(delta),
                &opts.solve,
                Some(&self.init),
            ),
        };
        let mut sol = match res {
            Ok(sol) => sol,
            Err(Error::PcaTooSmall { .. }) => return Ok(None),
            Err(e) => return Err(e),
        };
        sol.pressure.iter_mut().for_each(|p| *p /= lambda);
        sol.force *= lambda;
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
        let filled = i1 >= i0 && j1 >= j0 && 2 * (i1 - i0 + 1) >= nx && 2 * (j1 - j0 + 1) >= ny;
        if !filled || (series.is_some() && sol.approach > own && elsewhere(sol.approach)?) {
            return Ok(None);
        }
        w.pressure_prev[c] = std::mem::replace(&mut w.pressure[c], sol.pressure);
        w.position_prev[c] = w.position[c];
        w.position[c] = s;
        w.approach[c] = sol.approach;
        w.force[c] = sol.force;
        Ok(Some((sol.force, sol.approach)))
    }

    fn force(
        &mut self,
        flat: &WheelFlat,
        s: f64,
        delta: f64,
        opts: &FlatContactOptions,
    ) -> Result<f64> {
        if let Some((f, _)) = self.warm_solve(flat, s, delta, None, opts)? {
            return Ok(f);
        }
        self.refit(flat, s, delta)
    }

    /// A full fitted solve at the compression `delta`; its PCA and pressures become the warm
    /// start of both contexts. Returns the force.
    fn refit(&mut self, flat: &WheelFlat, s: f64, delta: f64) -> Result<f64> {
        self.refits += 1;
        let fit = self.solver.solve_approach(flat, s, delta, None)?;
        self.warm = Some(Warm {
            pca: fit.pca,
            pressure: [fit.pressure.clone(), fit.pressure.clone()],
            approach: [delta; 2],
            force: [fit.force; 2],
            position: [s; 2],
            pressure_prev: [fit.pressure.clone(), fit.pressure],
            position_prev: [s; 2],
        });
        Ok(fit.force)
    }
}

/// Forces (N) of the round wheel's law on real profiles: geometrically spaced from the first to
/// the last, this many.
const ROUND_WHEEL_FORCES: (f64, f64, usize) = (100.0, 2e6, 29);

/// Above this force (N) a failed solve of the round wheel's law ends its table instead of the
/// run.
const ROUND_WHEEL_TRUNCATE: f64 = 500e3;

/// The round wheel's law away from the flat on real profiles: Kalker's contact of the round
/// wheel (real profiles are not Hertzian: on S1002 / 60E1 at 1:40, `F = K delta^1.5` through
/// the 100 kN solution is 1.4 % off at 50 kN and 4.3 % at 200 kN) at
/// [`ROUND_WHEEL_FORCES`], `ln delta` linear in `ln F` between them (a local power law), the
/// end segments' power laws beyond. The force is then continuous where the flat's zone begins,
/// to the solver's tolerance.
#[derive(Clone, Debug)]
struct RoundWheelLaw {
    ln_f: Vec<f64>,
    ln_d: Vec<f64>,
}

impl RoundWheelLaw {
    fn new(flat: &WheelFlat, opts: &FlatContactOptions, away: f64) -> Result<Self> {
        let (lo, hi, n) = ROUND_WHEEL_FORCES;
        let mut solver = FlatContactSolver::new(*opts)?;
        let mut history: Vec<FlatContact> = Vec::with_capacity(n);
        let (mut ln_f, mut ln_d) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for k in 0..n {
            let f = lo * (hi / lo).powf(k as f64 / (n - 1) as f64);
            let from = history.len().saturating_sub(2);
            let c = match solver.solve_with_history(flat, away, f, &history[from..]) {
                Ok(c) => c,
                // A force far above any wheel load that the profiles cannot carry (the contact
                // reaching their ends): the table stops there and its last segment extends.
                Err(_) if f > ROUND_WHEEL_TRUNCATE && ln_f.len() >= 2 => break,
                Err(e) => return Err(e),
            };
            let d = c.approach.ln();
            if ln_d.last().is_some_and(|&prev| d <= prev) || !d.is_finite() {
                return Err(Error::NotConverged {
                    solver: "the round wheel's law on the profiles (approach not increasing \
                             with the force)"
                        .into(),
                    iterations: k,
                    residual: c.approach,
                    tol: opts.solve.tol,
                });
            }
            ln_f.push(f.ln());
            ln_d.push(d);
            history.push(c);
        }
        Ok(RoundWheelLaw { ln_f, ln_d })
    }

    fn force(&self, delta: f64) -> f64 {
        if delta > 0.0 {
            log_linear(&self.ln_d, &self.ln_f, delta.ln()).exp()
        } else {
            0.0
        }
    }

    fn approach(&self, f: f64) -> f64 {
        if f > 0.0 {
            log_linear(&self.ln_f, &self.ln_d, f.ln()).exp()
        } else {
            0.0
        }
    }
}

/// `y(x)` linear between the samples of increasing `xs`, the end segments extended.
fn log_linear(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    let i = xs.partition_point(|&v| v <= x).clamp(1, n - 1) - 1;
    let w = (x - xs[i]) / (xs[i + 1] - xs[i]);
    ys[i] + w * (ys[i + 1] - ys[i])
}

/// The law away from the flat.
#[derive(Clone, Debug)]
enum FarField {
    /// Hertz's law of the wheel and rail radii (the crowned rail).
    Hertz(Hertz),
    /// The round wheel on real profiles.
    Round(RoundWheelLaw),
}

impl FarField {
    fn force(&self, delta: f64, s: f64) -> f64 {
        match self {
            FarField::Hertz(h) => h.force(delta, s),
            FarField::Round(r) => r.force(delta),
        }
    }

    fn approach(&self, f: f64, s: f64) -> f64 {
        match self {
            FarField::Hertz(h) => h.approach(f, s),
            FarField::Round(r) => r.approach(f),
        }
    }
}

/// The in-loop Kalker contact of one run (its solver state is per run: do not share it between
/// concurrent runs).
pub struct KalkerContact {
    flat: WheelFlat,
    opts: FlatContactOptions,
    far: FarField,
    near: f64,
    /// The zone margin given to [`KalkerContact::new`].
    zone_margin: f64,
    state: Mutex<State>,
}

impl KalkerContact {
    /// `margin` (m) widens the Kalker zone beyond the flat's half length.
    pub fn new(flat: WheelFlat, opts: FlatContactOptions, margin: f64) -> Result<Self> {
        check_non_negative("kalker_margin", margin)?;
        let near = 0.5 * flat.length() + margin;
        let far = if flat.rail_term().is_crown() {
            let k_h = hertz_constant(flat.wheel_radius(), flat.rail_radius(), opts.e_star)?;
            FarField::Hertz(Hertz::new(k_h)?)
        } else {
            // Where the flat is well away from the contact point.
            let away = near + flat.length() + 0.05;
            FarField::Round(RoundWheelLaw::new(&flat, &opts, away)?)
        };
        Self::with_far(flat, opts, margin, far)
    }

    /// As [`KalkerContact::new`] with the law away from the flat given.
    fn with_far(
        flat: WheelFlat,
        opts: FlatContactOptions,
        margin: f64,
        far: FarField,
    ) -> Result<Self> {
        let near = 0.5 * flat.length() + margin;
        Ok(KalkerContact {
            flat,
            opts,
            far,
            near,
            zone_margin: margin,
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

    /// Half width (m) of the zone around the flat centre where the law solves Kalker's
    /// problem: half the flat's length plus the zone margin.
    pub fn zone(&self) -> f64 {
        self.near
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
            return self.far.force(delta, s);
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
        self.far.approach(f, s)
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

    /// One solve of the series problem on the kept PCA (the spring as a uniform influence
    /// term), or, when the PCA no longer fits, on one refitted at the estimated approach; `None`
    /// (the caller iterates on [`ContactLaw::force`], which refits the PCA) when the refitted PCA
    /// does not fit the series solution either.
    fn series_force(&self, d0: f64, s: f64, g: f64) -> Option<(f64, f64)> {
        if d0 <= 0.0 || s.is_nan() || s.abs() > self.near {
            return None;
        }
        let Ok(mut st) = self.state.lock() else {
            return Some((f64::NAN, d0));
        };
        if st.error.is_some() {
            return Some((f64::NAN, d0));
        }
        let attempt = |st: &mut State| match st.warm_solve(&self.flat, s, d0, Some(g), &self.opts) {
            Ok(Some(r)) => {
                st.solves += 1;
                Some(r)
            }
            Ok(None) => None,
            Err(e) => {
                st.solves += 1;
                st.error = Some(e);
                Some((f64::NAN, d0))
            }
        };
        if let Some(r) = attempt(&mut st) {
            return Some(r);
        }
        // The kept PCA no longer fits: refit it at the contact's own approach estimated through
        // the spring, then solve the series problem on it. Should the new PCA not fit the
        // series solution either, the caller iterates on the plain law.
        let own = match st.warm.as_ref() {
            Some(w) => own_approach(w, st.context, d0, g),
            None => d0,
        };
        st.solves += 1;
        if let Err(e) = st.refit(&self.flat, s, own) {
            st.error = Some(e);
            return Some((f64::NAN, d0));
        }
        attempt(&mut st)
    }

    /// A law of its own for the recorded samples (its own fitted PCAs and warm starts), so that
    /// they can be solved on another thread while the stepping goes on.
    fn sampler(&self) -> Option<Arc<dyn ContactLaw>> {
        // The same law away from the flat (on profiles its table is not solved again).
        let law = KalkerContact::with_far(
            self.flat.clone(),
            self.opts,
            self.zone_margin,
            self.far.clone(),
        )
        .ok()?;
        Some(Arc::new(law))
    }

    fn failure(&self) -> Option<Error> {
        self.state.lock().ok().and_then(|s| s.error.clone())
    }

    fn evaluations(&self) -> (usize, usize) {
        (self.solves(), self.refits())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::FlatShape;

    fn law() -> KalkerContact {
        let flat = WheelFlat::new(
            FlatShape::fresh_from_length(0.05, 0.5).expect("shape"),
            0.5,
            0.3,
            true,
        )
        .expect("flat");
        let opts = FlatContactOptions {
            nx: 24,
            ny: 24,
            ..FlatContactOptions::default()
        };
        KalkerContact::new(flat, opts, 0.01).expect("law")
    }

    /// The series split `delta + G F(delta) = d0` by bisection on the plain law in `bracket`.
    const G: f64 = 2e-10; // m/N, the size of the rail's residual flexibility at the contact

    fn split(law: &KalkerContact, s: f64, d0: f64, bracket: (f64, f64), steps: usize) -> f64 {
        let (mut lo, mut hi) = bracket;
        for _ in 0..steps {
            let mid = 0.5 * (lo + hi);
            if mid + G * law.force(mid, s) > d0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The one-solve series answer (spring folded into the influence coefficients) against the
    /// series equation solved by bisection on the law's own force, on the flat and off it.
    #[test]
    fn series_solve_matches_the_iterated_split() {
        let g = G;
        for s in [0.02, 0.012, 0.004, 0.0, -0.009] {
            let law = law();
            // Fit the PCA first (the direct path needs one), then walk d0 up a little.
            let d_fit = 60e-6;
            assert!(law.force(d_fit, s) > 0.0);
            for d0 in [62e-6, 66e-6, 70e-6] {
                // None when the contact outgrew the kept PCA (near the flat's edges): the
                // caller's plain evaluation refits it, after which the direct path serves.
                let (f, d) = match law.series_force(d0, s, g) {
                    Some(r) => r,
                    None => {
                        // As the dynamics' fallback: iterate on the plain law (refitting).
                        split(&law, s, d0, (0.0, d0), 50);
                        let Some(r) = law.series_force(d0, s, g) else {
                            panic!("s {s} d0 {d0}: the refitted PCA does not fit");
                        };
                        r
                    }
                };
                assert!((d + g * f - d0).abs() <= 1e-12 * d0, "{s} {d0}");
                // Independent: bisection on delta + g F(delta) = d0 with the plain solves, on
                // the same PCA (bracketed closely enough that it is never refitted).
                let refits = law.refits();
                let db = split(&law, s, d0, (0.95 * d, d0.min(1.05 * d)), 60);
                assert_eq!(law.refits(), refits, "s {s}: the PCA was refitted");
                assert!((db - d).abs() < 1e-8 * d0, "s {s} d0 {d0}: {d} vs {db}");
                let fb = law.force(db, s);
                assert!((fb - f).abs() < 1e-7 * f, "s {s} d0 {d0}: {f} vs {fb}");
            }
        }
        // A small total compression right after a large force (the wheel lifting off): the
        // spring estimate from the last force would be negative; the answer stays valid.
        let lift = law();
        assert!(lift.force(70e-6, 0.004) > 0.0);
        let g_big = 1e-9;
        if let Some((f, d)) = lift.series_force(2e-6, 0.004, g_big) {
            assert!(f.is_finite() && f >= 0.0 && d > 0.0, "{f} {d}");
            assert!((d + g_big * f - 2e-6).abs() < 1e-12 * 2e-6);
        }
        assert!(lift.failure().is_none(), "{:?}", lift.failure());
        // Far from the flat the law leaves the series split to the caller (closed-form Hertz).
        assert!(law().series_force(60e-6, 0.5, g).is_none());
    }

    /// On real profiles the law away from the flat is Kalker's round wheel: the force is
    /// continuous where the flat's zone begins (there the flat is the margin away from the
    /// contact, so the in-zone solve is the round wheel's too), at every force, although the
    /// profiles are far from Hertzian.
    #[test]
    fn round_wheel_law_on_profiles_is_continuous_at_the_zone() {
        use crate::geometry::LateralGap;
        // An asymmetric, non-quadratic lateral gap: y^2 / (2 R) on one side, a quartic added on
        // the other.
        let (y0, step, n) = (-0.02, 5e-5, 1001);
        let g: Vec<f64> = (0..n)
            .map(|k| {
                let y: f64 = y0 + k as f64 * step;
                y * y / 0.3 + if y > 0.0 { 3e5 * y.powi(4) } else { 0.0 }
            })
            .collect();
        let gap = LateralGap::new(y0, step, &g, 0.15).expect("gap");
        let flat = WheelFlat::new(
            FlatShape::fresh_from_length(0.05, 0.5).expect("shape"),
            0.5,
            0.3,
            false,
        )
        .and_then(|f| f.on_profiles(gap))
        .expect("flat");
        let opts = FlatContactOptions {
            nx: 24,
            ny: 24,
            ..FlatContactOptions::default()
        };
        let law = KalkerContact::new(flat, opts, 0.01).expect("law");
        let edge = law.near;
        let mut exponents = vec![];
        for d in [20e-6, 60e-6, 120e-6] {
            let (inside, outside) = (law.force(d, edge - 1e-9), law.force(d, edge + 1e-9));
            assert!(
                (inside / outside - 1.0).abs() < 2e-3,
                "{d}: {inside} {outside}"
            );
            let back = law.approach(outside, edge + 1e-9);
            assert!((back / d - 1.0).abs() < 1e-12, "{d}: {back}");
            exponents.push(outside);
        }
        // Not Hertz's 1.5 between 20 and 120 um: the law carries the profiles' own exponent.
        let a = (exponents[2] / exponents[0]).ln() / 6.0f64.ln();
        assert!((a - 1.5).abs() > 0.01, "{a}");
        assert!(law.failure().is_none(), "{:?}", law.failure());
    }
}
