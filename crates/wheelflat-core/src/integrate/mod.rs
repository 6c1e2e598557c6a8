//! Explicit Runge-Kutta integrators: fixed-step RK4 and adaptive Dormand-Prince RK45.
//!
//! Both work on a first-order system `y' = f(t, y)` ([`OdeSystem`]) with caller-owned buffers:
//! the work vectors are allocated once per integration, never per step.
//!
//! - [`rk4`]: the classical 4-stage method with a fixed step; output times are hit exactly by
//!   shortening the step that would pass them (step clipping).
//! - [`rk45`]: Dormand & Prince RK5(4)7M (Hairer, Norsett & Wanner, Solving ODEs I, sec. II.5),
//!   FSAL, local extrapolation (the 5th-order solution is propagated). Error norm
//!   `sqrt(mean((e_i / (atol_i + rtol max(|y_i|, |y_new,i|)))^2))`, step accepted when <= 1,
//!   new step `h * clamp(0.9 err^(-1/5), 0.2, 5)` (no growth right after a rejection), a step
//!   ceiling `max_step`. Output at requested times comes from the 4th-order continuous
//!   extension of Shampine (1986) as given by Hairer et al. (dense output `contd5`), so output
//!   times never constrain the step.
//!
//! A state that becomes non-finite stops the integration with [`Error::Integration`].

// Index loops mirror the equations (several arrays per index); iterator chains would hide them.
#![allow(clippy::needless_range_loop)]

use crate::error::{check_positive, Error, Result};
use crate::simd::{lanes, vload, vstore};

/// A first-order system `y' = f(t, y)`.
pub trait OdeSystem {
    /// Size of the state.
    fn dim(&self) -> usize;
    /// Writes `f(t, y)` to `dydt`.
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]);
    /// The ranges of state components that the `observe` callbacks of [`rk45`] read. Dense
    /// output interpolates only these; the other components of the observed state are not
    /// meaningful (they hold the initial state). The default is the whole state.
    fn observed_components(&self) -> Vec<std::ops::Range<usize>> {
        #[allow(clippy::single_range_in_vec_init)] // one range: the whole state
        let all = vec![0..self.dim()];
        all
    }
}

/// Counters of one integration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IntegrationStats {
    /// Right-hand side evaluations.
    pub rhs_evaluations: usize,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps (RK45 only).
    pub rejected_steps: usize,
    /// Smallest accepted step (s).
    pub min_step: f64,
    /// Largest accepted step (s).
    pub max_step: f64,
}

fn check_times(t0: f64, t_out: &[f64]) -> Result<()> {
    if !t0.is_finite() {
        return Err(Error::invalid("t0", t0, "a finite time"));
    }
    let mut prev = t0;
    for (i, &t) in t_out.iter().enumerate() {
        if !t.is_finite() || t < prev {
            return Err(Error::invalid(
                format!("output_times[{i}]"),
                t,
                "finite, non-decreasing output times >= t0",
            ));
        }
        prev = t;
    }
    Ok(())
}

fn finite(y: &[f64]) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// Fixed-step RK4 from `t0`, reporting the state at every time of `t_out` (sorted, `>= t0`)
/// through `observe(sys, index, t, y)`, and after every step through `on_step(sys, t, y)` (an
/// error from it stops the integration with that error).
pub fn rk4<S: OdeSystem>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    step: f64,
    t_out: &[f64],
    mut observe: impl FnMut(&mut S, usize, f64, &[f64]),
    mut on_step: impl FnMut(&mut S, f64, &[f64]) -> Result<()>,
) -> Result<IntegrationStats> {
    check_positive("step", step)?;
    check_times(t0, t_out)?;
    let n = sys.dim();
    if y0.len() != n {
        return Err(Error::invalid(
            "y0",
            y0.len(),
            format!("a state of length {n}"),
        ));
    }
    let mut y = y0.to_vec();
    let (mut k1, mut k2, mut k3, mut k4, mut yt) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    let mut stats = IntegrationStats {
        min_step: f64::INFINITY,
        ..Default::default()
    };
    let mut t = t0;
    for (idx, &target) in t_out.iter().enumerate() {
        while target - t > 1e-12 * step {
            // Clip the last step onto the output time; a sliver below 1e-12 h is rounding.
            let h = step.min(target - t);
            sys.rhs(t, &y, &mut k1);
            for i in 0..n {
                yt[i] = y[i] + 0.5 * h * k1[i];
            }
            sys.rhs(t + 0.5 * h, &yt, &mut k2);
            for i in 0..n {
                yt[i] = y[i] + 0.5 * h * k2[i];
            }
            sys.rhs(t + 0.5 * h, &yt, &mut k3);
            for i in 0..n {
                yt[i] = y[i] + h * k3[i];
            }
            sys.rhs(t + h, &yt, &mut k4);
            for i in 0..n {
                y[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
            t = if target - (t + h) <= 1e-12 * step {
                target
            } else {
                t + h
            };
            stats.rhs_evaluations += 4;
            stats.accepted_steps += 1;
            stats.min_step = stats.min_step.min(h);
            stats.max_step = stats.max_step.max(h);
            if !finite(&y) {
                return Err(Error::Integration {
                    time: t,
                    detail: "the state became non-finite (NaN or infinity); the step may be \
                             too large for the stiffest mode"
                        .into(),
                });
            }
            on_step(sys, t, &y)?;
        }
        observe(sys, idx, target, &y);
    }
    Ok(stats)
}

/// Settings of the adaptive RK45.
#[derive(Clone, Debug, PartialEq)]
pub struct Rk45Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance of each state component (one value, or one per component).
    pub atol: Vec<f64>,
    /// Step ceiling (s).
    pub max_step: f64,
    /// First trial step (s).
    pub first_step: f64,
    /// Limit on the number of steps (accepted + rejected).
    pub max_steps: usize,
}

impl Default for Rk45Options {
    fn default() -> Self {
        Rk45Options {
            rtol: 1e-6,
            atol: vec![1e-9],
            max_step: f64::INFINITY,
            first_step: 1e-6,
            max_steps: 10_000_000,
        }
    }
}

// Dormand-Prince 5(4) coefficients.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order minus 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Continuous extension (Shampine 1986; Hairer et al. dense output).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// `out = y + h (a_1 k_1 + ... + a_K k_K)` elementwise, the sum taken left to right. A function
/// of its own so that the compiler knows `out` aliases none of the inputs and vectorises it, at
/// the widest instruction set the CPU has (run-time dispatch; the same bits on every one).
fn stage<const K: usize>(out: &mut [f64], y: &[f64], h: f64, a: [f64; K], k: [&[f64]; K]) {
    struct Op<'a, const K: usize> {
        out: &'a mut [f64],
        y: &'a [f64],
        h: f64,
        a: [f64; K],
        k: [&'a [f64]; K],
    }
    impl<const K: usize> pulp::WithSimd for Op<'_, K> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _simd: S) {
            let Op { out, y, h, a, k } = self;
            let n = out.len();
            let y = &y[..n];
            let k = k.map(|v| &v[..n]);
            for i in 0..n {
                let mut s = a[0] * k[0][i];
                for j in 1..K {
                    s += a[j] * k[j][i];
                }
                out[i] = y[i] + h * s;
            }
        }
    }
    crate::simd::arch().dispatch(Op { out, y, h, a, k });
}

/// Fixed number of partial sums of [`error_sum`]: lane `l` takes the elements `i = l mod 8` of
/// the whole blocks of eight (one AVX-512 vector, two AVX2 vectors or eight scalars), so the order
/// of the additions, and the bits, are the same whatever the vector width.
const ERROR_LANES: usize = 8;

/// `sum_i (e_i / (atol_i + rtol max(|y_i|, |y_new,i|)))^2` with `e = h (c . k)` (products and
/// sums left to right, no fused multiply-adds), in [`ERROR_LANES`] partial sums combined in a
/// fixed order, the elements after the last whole block added to the first: vectorised at the
/// widest instruction set the CPU has, with the same bits on every one.
fn error_sum(
    h: f64,
    c: [f64; 6],
    k: [&[f64]; 6],
    atol: &[f64],
    rtol: f64,
    y: &[f64],
    yn: &[f64],
) -> f64 {
    crate::simd::arch().dispatch(ErrorSum {
        h,
        c,
        k,
        atol,
        rtol,
        y,
        yn,
    })
}

/// The operation of [`error_sum`], for the run-time dispatch.
struct ErrorSum<'a> {
    h: f64,
    c: [f64; 6],
    k: [&'a [f64]; 6],
    atol: &'a [f64],
    rtol: f64,
    y: &'a [f64],
    yn: &'a [f64],
}

impl pulp::WithSimd for ErrorSum<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) -> f64 {
        let ErrorSum {
            h,
            c,
            k,
            atol,
            rtol,
            y,
            yn,
        } = self;
        let n = y.len();
        let lanes = lanes::<S>();
        // Whole vectors per block of ERROR_LANES elements (a width that does not divide it
        // falls back to the scalar loop below: no such instruction set is dispatched).
        let per = if ERROR_LANES % lanes == 0 {
            ERROR_LANES / lanes
        } else {
            0
        };
        let whole = if per > 0 {
            n / ERROR_LANES * ERROR_LANES
        } else {
            0
        };
        let (atol, yn) = (&atol[..n], &yn[..n]);
        let k = k.map(|v| &v[..n]);
        let vh = simd.splat_f64s(h);
        let vr = simd.splat_f64s(rtol);
        let vc = c.map(|v| simd.splat_f64s(v));
        let load = vload::<S>;
        let mut acc = [simd.splat_f64s(0.0); ERROR_LANES];
        let mut b = 0;
        while b < whole {
            for (v, a) in acc.iter_mut().enumerate().take(per) {
                let o = b + v * lanes;
                let mut s = simd.mul_f64s(vc[0], load(k[0], o));
                for j in 1..6 {
                    s = simd.add_f64s(s, simd.mul_f64s(vc[j], load(k[j], o)));
                }
                let e = simd.mul_f64s(vh, s);
                let m = simd.max_f64s(simd.abs_f64s(load(y, o)), simd.abs_f64s(load(yn, o)));
                let sc = simd.add_f64s(load(atol, o), simd.mul_f64s(vr, m));
                let r = simd.div_f64s(e, sc);
                *a = simd.add_f64s(*a, simd.mul_f64s(r, r));
            }
            b += ERROR_LANES;
        }
        let mut part = [0.0f64; ERROR_LANES];
        for (v, a) in acc.iter().enumerate().take(per) {
            vstore::<S>(&mut part, v * lanes, *a);
        }
        for i in whole..n {
            let mut s = c[0] * k[0][i];
            for j in 1..6 {
                s += c[j] * k[j][i];
            }
            let e = h * s;
            let sc = atol[i] + rtol * y[i].abs().max(yn[i].abs());
            let r = e / sc;
            part[0] += r * r;
        }
        ((part[0] + part[1]) + (part[2] + part[3])) + ((part[4] + part[5]) + (part[6] + part[7]))
    }
}

/// Coefficients of the continuous extension over one step, from `y`, `y_new` and the stages
/// `k = [k1, k3, k4, k5, k6, k7]` (vectorised at the widest instruction set the CPU has, like
/// [`stage`]: the same bits on every one).
fn continuous_coeffs(c: [&mut [f64]; 4], y: &[f64], yn: &[f64], h: f64, k: [&[f64]; 6]) {
    struct Op<'a> {
        c: [&'a mut [f64]; 4],
        y: &'a [f64],
        yn: &'a [f64],
        h: f64,
        k: [&'a [f64]; 6],
    }
    impl pulp::WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _simd: S) {
            let Op { c, y, yn, h, k } = self;
            let [c1, c2, c3, c4] = c;
            let n = c1.len();
            let (c2, c3, c4, y, yn) = (&mut c2[..n], &mut c3[..n], &mut c4[..n], &y[..n], &yn[..n]);
            let k = k.map(|v| &v[..n]);
            for i in 0..n {
                let ydiff = yn[i] - y[i];
                let bspl = h * k[0][i] - ydiff;
                c1[i] = ydiff;
                c2[i] = bspl;
                c3[i] = ydiff - h * k[5][i] - bspl;
                c4[i] = h
                    * (D1 * k[0][i]
                        + D3 * k[1][i]
                        + D4 * k[2][i]
                        + D5 * k[3][i]
                        + D6 * k[4][i]
                        + D7 * k[5][i]);
            }
        }
    }
    crate::simd::arch().dispatch(Op { c, y, yn, h, k });
}

/// The continuous extension at the fraction `th` of the step (vectorised as [`stage`]).
fn dense_eval(out: &mut [f64], y: &[f64], c: [&[f64]; 4], th: f64) {
    struct Op<'a> {
        out: &'a mut [f64],
        y: &'a [f64],
        c: [&'a [f64]; 4],
        th: f64,
    }
    impl pulp::WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _simd: S) {
            let Op { out, y, c, th } = self;
            let n = out.len();
            let y = &y[..n];
            let [c1, c2, c3, c4] = c.map(|v| &v[..n]);
            let th1 = 1.0 - th;
            for i in 0..n {
                out[i] = y[i] + th * (c1[i] + th1 * (c2[i] + th * (c3[i] + th1 * c4[i])));
            }
        }
    }
    crate::simd::arch().dispatch(Op { out, y, c, th });
}

/// Adaptive Dormand-Prince RK45 from `t0` to the last of `t_out`, reporting the dense-output
/// state at each time of `t_out` through `observe(sys, index, t, y)` (interpolated on
/// [`OdeSystem::observed_components`] only), and the state after each accepted step through
/// `on_step(sys, t, y)` (an error from it stops the integration with that error).
pub fn rk45<S: OdeSystem>(
    sys: &mut S,
    t0: f64,
    y0: &[f64],
    t_out: &[f64],
    opts: &Rk45Options,
    mut observe: impl FnMut(&mut S, usize, f64, &[f64]),
    mut on_step: impl FnMut(&mut S, f64, &[f64]) -> Result<()>,
) -> Result<IntegrationStats> {
    check_times(t0, t_out)?;
    let n = sys.dim();
    if y0.len() != n {
        return Err(Error::invalid(
            "y0",
            y0.len(),
            format!("a state of length {n}"),
        ));
    }
    check_positive("rtol", opts.rtol)?;
    if opts.max_step.is_nan() || opts.max_step <= 0.0 {
        return Err(Error::invalid(
            "max_step",
            opts.max_step,
            "a step ceiling > 0 (s)",
        ));
    }
    check_positive("first_step", opts.first_step)?;
    if opts.atol.len() != 1 && opts.atol.len() != n {
        return Err(Error::invalid(
            "atol",
            format!("length {}", opts.atol.len()),
            format!("one value or {n} values"),
        ));
    }
    for (i, a) in opts.atol.iter().enumerate() {
        check_positive(&format!("atol[{i}]"), *a)?;
    }
    // One tolerance per component (no per-component branch in the error norm).
    let atol: Vec<f64> = if opts.atol.len() == 1 {
        vec![opts.atol[0]; n]
    } else {
        opts.atol.clone()
    };
    let mut stats = IntegrationStats {
        min_step: f64::INFINITY,
        ..Default::default()
    };
    let Some(&t_end) = t_out.last() else {
        return Ok(stats);
    };
    let mut y = y0.to_vec();
    let mut k: Vec<Vec<f64>> = (0..7).map(|_| vec![0.0; n]).collect();
    let mut yt = vec![0.0; n];
    let mut ynew = vec![0.0; n];
    // Outside the observed components the dense state keeps the initial values (not read).
    let mut dense = y0.to_vec();
    let mut cont = vec![0.0; 4 * n];
    let observed = sys.observed_components();
    if let Some(r) = observed.iter().find(|r| r.start > r.end || r.end > n) {
        return Err(Error::invalid(
            "observed_components",
            format!("{r:?}"),
            format!("ranges inside 0..{n}"),
        ));
    }
    let mut t = t0;
    let mut next_out = 0usize;
    while next_out < t_out.len() && t_out[next_out] <= t0 {
        observe(sys, next_out, t_out[next_out], &y);
        next_out += 1;
    }
    sys.rhs(t, &y, &mut k[0]);
    stats.rhs_evaluations += 1;
    let mut h = opts.first_step.min(opts.max_step);
    let mut rejected_last = false;
    let mut steps = 0usize;
    while next_out < t_out.len() {
        steps += 1;
        if steps > opts.max_steps {
            return Err(Error::Integration {
                time: t,
                detail: format!("step limit {} reached", opts.max_steps),
            });
        }
        let last = t + h >= t_end;
        if last {
            h = t_end - t;
        }
        if h <= 1e-14 * t.abs().max(1e-300) {
            return Err(Error::Integration {
                time: t,
                detail: format!("step size underflow (h = {h:.3e} s)"),
            });
        }
        // Stages 2..7.
        let (k1, rest) = k.split_at_mut(1);
        let k1 = &k1[0];
        let [k2, k3, k4, k5, k6, k7] = rest else {
            unreachable!("seven stage buffers")
        };
        // Slices of the known length n: the bounds checks leave the stage loops, which then
        // vectorise (the vectors are re-read through their slices, not through the Vec headers).
        let (k1, k2, k3, k4, k5, k6, k7) = (
            &k1[..n],
            &mut k2[..n],
            &mut k3[..n],
            &mut k4[..n],
            &mut k5[..n],
            &mut k6[..n],
            &mut k7[..n],
        );
        let (yv, yt, yn) = (&y[..n], &mut yt[..n], &mut ynew[..n]);
        stage(yt, yv, h, [A21], [k1]);
        sys.rhs(t + C2 * h, yt, k2);
        stage(yt, yv, h, [A31, A32], [k1, k2]);
        sys.rhs(t + C3 * h, yt, k3);
        stage(yt, yv, h, [A41, A42, A43], [k1, k2, k3]);
        sys.rhs(t + C4 * h, yt, k4);
        stage(yt, yv, h, [A51, A52, A53, A54], [k1, k2, k3, k4]);
        sys.rhs(t + C5 * h, yt, k5);
        stage(yt, yv, h, [A61, A62, A63, A64, A65], [k1, k2, k3, k4, k5]);
        sys.rhs(t + h, yt, k6);
        stage(yn, yv, h, [A71, A73, A74, A75, A76], [k1, k3, k4, k5, k6]);
        let t_new = if last { t_end } else { t + h };
        sys.rhs(t_new, yn, k7);
        stats.rhs_evaluations += 6;
        let err2 = error_sum(
            h,
            [E1, E3, E4, E5, E6, E7],
            [k1, k3, k4, k5, k6, k7],
            &atol,
            opts.rtol,
            yv,
            yn,
        );
        let err = (err2 / n as f64).sqrt();
        if !err.is_finite() {
            if !finite(yn) && h < 1e-12 {
                return Err(Error::Integration {
                    time: t,
                    detail: "the state became non-finite (NaN or infinity)".into(),
                });
            }
            h *= 0.2;
            rejected_last = true;
            stats.rejected_steps += 1;
            continue;
        }
        if err > 1.0 {
            h *= (0.9 * err.powf(-0.2)).max(0.2);
            rejected_last = true;
            stats.rejected_steps += 1;
            continue;
        }
        // Accepted: dense output for every requested time inside (t, t_new], on the observed
        // components (the others keep the step's start values).
        if next_out < t_out.len() && t_out[next_out] <= t_new {
            // The continuous extension's coefficients do not depend on the output time: form
            // them once per step (several output times usually fall in one step).
            let (c1, rest) = cont.split_at_mut(n);
            let (c2, rest) = rest.split_at_mut(n);
            let (c3, c4) = rest.split_at_mut(n);
            for r in &observed {
                let r = r.clone();
                let ks = [k1, &*k3, &*k4, &*k5, &*k6, &*k7].map(|v| &v[r.clone()]);
                continuous_coeffs(
                    [
                        &mut c1[r.clone()],
                        &mut c2[r.clone()],
                        &mut c3[r.clone()],
                        &mut c4[r.clone()],
                    ],
                    &yv[r.clone()],
                    &yn[r.clone()],
                    h,
                    ks,
                );
            }
        }
        while next_out < t_out.len() && t_out[next_out] <= t_new {
            let to = t_out[next_out];
            let th = ((to - t) / h).clamp(0.0, 1.0);
            let (c1, rest) = cont.split_at(n);
            let (c2, rest) = rest.split_at(n);
            let (c3, c4) = rest.split_at(n);
            let dense = &mut dense[..n];
            for r in &observed {
                let r = r.clone();
                dense_eval(
                    &mut dense[r.clone()],
                    &yv[r.clone()],
                    [&c1[r.clone()], &c2[r.clone()], &c3[r.clone()], &c4[r]],
                    th,
                );
            }
            observe(sys, next_out, to, dense);
            next_out += 1;
        }
        stats.accepted_steps += 1;
        stats.min_step = stats.min_step.min(h);
        stats.max_step = stats.max_step.max(h);
        std::mem::swap(&mut y, &mut ynew);
        t = t_new;
        // FSAL: the last stage is the first stage of the next step.
        k.swap(0, 6);
        on_step(sys, t, &y)?;
        let mut fac = if err > 0.0 { 0.9 * err.powf(-0.2) } else { 5.0 };
        fac = fac.clamp(0.2, 5.0);
        if rejected_last {
            fac = fac.min(1.0);
        }
        rejected_last = false;
        h = (h * fac).min(opts.max_step);
    }
    Ok(stats)
}

#[cfg(test)]
#[allow(clippy::single_range_in_vec_init)] // whole-state and one-component ranges
mod tests;
