//! Polonsky & Keer's constrained conjugate-gradient method (Wear 231, 1999, 206-219) with FFT
//! convolution.
//!
//! Minimises the complementary energy `1/2 p'Ap + p'(h - delta)` over `p >= 0`. On the current
//! contact set `C = {p > 0}` the gradient is the deformed gap shifted by the approach estimate
//! (for a prescribed force, `delta` is the mean of `h + Ap` over C, and the pressures are rescaled to
//! the force after each step). Conjugate directions are restarted whenever an element with negative
//! gap enters the contact set.
//!
//! Preconditioning (after Vollebregt's BCCG, J. Comput. Phys. 257, 2014): the gradient `r` on C is
//! replaced by `z = P_C C^-1 r` (minus its mean over C for a prescribed force, so that the step
//! keeps the force), with `C^-1` the FFT inverse of Strang's circulant approximation of the
//! influence operator; `P_C C^-1 P_C` is symmetric positive definite, so the conjugate-gradient
//! recurrences hold with `r'z` in place of `r'r`. It cuts the iterations several-fold (about 10
//! to 15 from 64 x 64 to 256 x 256 at tol 1e-8, against 40 to 70 without) for one extra
//! unpadded transform pair per iteration.
//!
//! One padded convolution per iteration, `w = A t` for the search direction `t`: the deflection
//! `u = A p` of the new iterate is updated as `s (u - tau w) + A d`, where `d` holds the few
//! elements changed by the projection onto `p >= 0` (summed directly when few, else `u` is
//! recomputed by FFT). `u` is recomputed exactly before convergence is accepted.
//!
//! A series compliance `c` (see [`super::NormalSolver::solve_series`]) adds `c sum p` to every
//! deflection: the operator becomes `A + c 1 1'`, still symmetric positive definite, and every
//! product with it is the convolution plus that uniform term.

use super::influence::{ConvScratch, Kernel};
use super::norm::hertz_level;
use super::{complementarity, Load, SolveOptions};
use crate::error::{Error, Result};

/// Work buffers of the CG solver (kept by [`super::NormalSolver`]).
pub(crate) struct CgBuffers {
    pub(crate) u: Vec<f64>,
    t: Vec<f64>,
    w: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    corr: Vec<(usize, f64)>,
}

impl CgBuffers {
    pub(crate) fn new(n: usize) -> Self {
        CgBuffers {
            u: vec![0.0; n],
            t: vec![0.0; n],
            w: vec![0.0; n],
            r: vec![0.0; n],
            z: vec![0.0; n],
            corr: Vec::new(),
        }
    }
}

/// Largest number of projection corrections applied by direct summation instead of an FFT.
fn direct_limit(n: usize) -> usize {
    // A direct column costs n multiply-adds; a padded convolution costs about as much as 40 to 70
    // of them from 64 x 64 to 256 x 256 (measured), roughly growing like log2(n).
    8 + 3 * (usize::BITS - n.leading_zeros()) as usize
}

/// Initial pressure shape `sqrt(level - h)` where `h < level` (1 at the minimum if that is empty).
fn shape_guess(h: &[f64], level: f64, p: &mut [f64]) {
    let mut any = false;
    for (pj, &hj) in p.iter_mut().zip(h) {
        *pj = if hj < level { (level - hj).sqrt() } else { 0.0 };
        any |= *pj > 0.0;
    }
    if !any {
        let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
        for (pj, &hj) in p.iter_mut().zip(h) {
            *pj = if hj <= h_min { 1.0 } else { 0.0 };
        }
    }
}

fn not_converged(iterations: usize, residual: f64, tol: f64) -> Error {
    Error::NotConverged {
        solver: "Polonsky-Keer conjugate gradients".into(),
        iterations,
        residual,
        tol,
    }
}

// The lane helpers stay in this module: moved to a module of their own they were no longer
// inlined into the dispatched solve (64 x 64 1.2 -> 1.7 ms).

/// Calls `f(lane, j)` for every `j < n` in order: lane `j % 4` in the whole groups of four, lane
/// 0 for the tail. Accumulating per lane gives four independent chains (no add-latency chain)
/// combined in a fixed order by the caller: the same bits on every run.
#[inline(always)]
fn for_lanes(n: usize, mut f: impl FnMut(usize, usize)) {
    let mut j = 0;
    while j + 4 <= n {
        for l in 0..4 {
            f(l, j + l);
        }
        j += 4;
    }
    while j < n {
        f(0, j);
        j += 1;
    }
}

/// `K` sums of `f(j)` over `j < n` in four interleaved lanes, combined in a fixed order: the same
/// bits on every run and thread count, without the latency chain of one running sum (the loops of
/// an iteration are otherwise bound by floating-point add latency).
#[inline(always)]
fn sums<const K: usize>(n: usize, mut f: impl FnMut(usize) -> [f64; K]) -> [f64; K] {
    let mut acc = [[0.0; K]; 4];
    for_lanes(n, |l, j| {
        let v = f(j);
        for k in 0..K {
            acc[l][k] += v[k];
        }
    });
    let mut out = [0.0; K];
    for (k, o) in out.iter_mut().enumerate() {
        *o = (acc[0][k] + acc[1][k]) + (acc[2][k] + acc[3][k]);
    }
    out
}

/// Approach estimate: given for a prescribed approach, else the mean of `h + u` over the contact.
fn approach_of(load: Load, h: &[f64], u: &[f64], p: &[f64]) -> f64 {
    match load {
        Load::Approach(d) => d,
        Load::Force(_) => {
            let (mut s, mut c) = (0.0, 0usize);
            for ((&hj, &uj), &pj) in h.iter().zip(u).zip(p) {
                if pj > 0.0 {
                    s += hj + uj;
                    c += 1;
                }
            }
            if c > 0 {
                s / c as f64
            } else {
                f64::NAN
            }
        }
    }
}

/// One pass over the deformed gap `h + u`: its sum, extremes on the contact set `p > 0` and its
/// minimum off the set, from which the approach estimate and the complementarity residual
/// (`max(|g|)` on the set, `max(-g, 0)` off it, `g = h + u - delta`) follow without another pass.
struct GapStats {
    sum: f64,
    count: usize,
    max_in: f64,
    min_in: f64,
    min_out: f64,
}

impl GapStats {
    #[inline(always)]
    fn of(h: &[f64], u: &[f64], p: &[f64]) -> GapStats {
        let n = h.len();
        let (u, p) = (&u[..n], &p[..n]);
        // Four lanes of every accumulator, branch-free (selects), combined in a fixed order.
        let mut sum = [0.0f64; 4];
        let mut count = [0.0f64; 4];
        let mut max_in = [f64::NEG_INFINITY; 4];
        let mut min_in = [f64::INFINITY; 4];
        let mut min_out = [f64::INFINITY; 4];
        let lane = |l: usize, j: usize| {
            let v = h[j] + u[j];
            let inside = p[j] > 0.0;
            sum[l] += if inside { v } else { 0.0 };
            count[l] += if inside { 1.0 } else { 0.0 };
            max_in[l] = max_in[l].max(if inside { v } else { f64::NEG_INFINITY });
            min_in[l] = min_in[l].min(if inside { v } else { f64::INFINITY });
            min_out[l] = min_out[l].min(if inside { f64::INFINITY } else { v });
        };
        for_lanes(n, lane);
        let fold_max = |a: [f64; 4]| a[0].max(a[1]).max(a[2].max(a[3]));
        let fold_min = |a: [f64; 4]| a[0].min(a[1]).min(a[2].min(a[3]));
        GapStats {
            sum: (sum[0] + sum[1]) + (sum[2] + sum[3]),
            count: ((count[0] + count[1]) + (count[2] + count[3])) as usize,
            max_in: fold_max(max_in),
            min_in: fold_min(min_in),
            min_out: fold_min(min_out),
        }
    }

    /// As [`approach_of`].
    fn approach(&self, load: Load) -> f64 {
        match load {
            Load::Approach(d) => d,
            Load::Force(_) if self.count > 0 => self.sum / self.count as f64,
            Load::Force(_) => f64::NAN,
        }
    }

    /// As [`complementarity`] at [`Self::approach`] (up to rounding of `h + u - delta`).
    fn complementarity(&self, load: Load, h_min: f64) -> f64 {
        let delta = self.approach(load);
        let mut worst = 0.0_f64;
        if self.count > 0 {
            worst = worst.max(self.max_in - delta).max(delta - self.min_in);
        }
        if self.min_out.is_finite() {
            worst = worst.max(delta - self.min_out);
        }
        let scale = delta - h_min;
        if scale > 0.0 && worst.is_finite() {
            worst / scale
        } else {
            f64::INFINITY
        }
    }
}

/// `r = h + u - delta` on the contact set `p > 0`, 0 off it.
#[inline(always)]
fn masked_gap(r: &mut [f64], p: &[f64], h: &[f64], u: &[f64], delta: f64) {
    let n = r.len();
    let (p, h, u) = (&p[..n], &h[..n], &u[..n]);
    for j in 0..n {
        r[j] = if p[j] > 0.0 { h[j] + u[j] - delta } else { 0.0 };
    }
}

/// `z -= zbar` on the contact set, and `(r'z, r't)` over it, in four fixed lanes.
#[inline(always)]
fn centre_and_dots(z: &mut [f64], r: &[f64], t: &[f64], p: &[f64], zbar: f64) -> [f64; 2] {
    let n = z.len();
    let (r, t, p) = (&r[..n], &t[..n], &p[..n]);
    let mut a = [[0.0f64; 4]; 2];
    let lane = |l: usize, j: usize| {
        let inside = p[j] > 0.0;
        let zj = if inside { z[j] - zbar } else { z[j] };
        z[j] = zj;
        a[0][l] += if inside { r[j] * zj } else { 0.0 };
        a[1][l] += if inside { r[j] * t[j] } else { 0.0 };
    };
    for_lanes(n, lane);
    a.map(|v| (v[0] + v[1]) + (v[2] + v[3]))
}

/// The new conjugate direction `t = z + beta t` on the contact set, 0 off it.
#[inline(always)]
fn new_direction(t: &mut [f64], z: &[f64], p: &[f64], beta: f64) {
    let n = t.len();
    let (z, p) = (&z[..n], &p[..n]);
    for j in 0..n {
        t[j] = if p[j] > 0.0 { z[j] + beta * t[j] } else { 0.0 };
    }
}

/// `u = s u - st w` and `p = s p` (the deflection update of a step, rescaled to the force).
#[inline(always)]
fn rescaled_update(u: &mut [f64], p: &mut [f64], w: &[f64], s: f64, st: f64) {
    let n = u.len();
    let (p, w) = (&mut p[..n], &w[..n]);
    for j in 0..n {
        u[j] = s * u[j] - st * w[j];
        p[j] *= s;
    }
}

/// The operator of the solve: Love's coefficients plus the uniform series term `c`.
struct Operator<'a> {
    kernel: &'a Kernel,
    c: f64,
}

impl Operator<'_> {
    /// `out = (A + c 1 1') p`.
    fn apply(&self, p: &[f64], out: &mut [f64], conv: &mut ConvScratch) {
        self.kernel.apply(p, out, conv);
        if self.c != 0.0 {
            let [sp] = sums(p.len(), |j| [p[j]]);
            let add = self.c * sp;
            out.iter_mut().for_each(|v| *v += add);
        }
    }

    /// `out += (A + c 1 1') d` for sparse `d`.
    fn add_sparse(&self, d: &[(usize, f64)], out: &mut [f64]) {
        self.kernel.add_sparse(d, out);
        if self.c != 0.0 {
            let add = self.c * d.iter().map(|e| e.1).sum::<f64>();
            out.iter_mut().for_each(|v| *v += add);
        }
    }
}

/// Scales the pressure shape `p` (with `u = A p`) to the multiple that minimises the energy
/// along it under the approach `d`; a shape with no overlap becomes the first point of contact.
fn scale_to_approach(
    op: &Operator<'_>,
    conv: &mut ConvScratch,
    h: &[f64],
    d: f64,
    p: &mut [f64],
    u: &mut [f64],
) {
    let num: f64 = p.iter().zip(h).map(|(&pj, &hj)| pj * (d - hj)).sum();
    let den: f64 = p.iter().zip(u.iter()).map(|(&pj, &uj)| pj * uj).sum();
    let s = (num / den).max(0.0);
    p.iter_mut().for_each(|v| *v *= s);
    u.iter_mut().for_each(|v| *v *= s);
    if num <= 0.0 {
        let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
        shape_guess(h, h_min, p);
        op.apply(p, u, conv);
    }
}

/// One normal problem for [`solve`]: the operator, the work buffers, the gap, the load, the
/// series compliance (m/Pa, added to every influence coefficient; 0 for the plain problem), the
/// options and the warm start.
pub(crate) struct Problem<'a> {
    pub(crate) kernel: &'a Kernel,
    pub(crate) conv: &'a mut ConvScratch,
    pub(crate) buf: &'a mut CgBuffers,
    pub(crate) h: &'a [f64],
    pub(crate) load: Load,
    pub(crate) compliance: f64,
    pub(crate) opts: &'a SolveOptions,
    pub(crate) init: Option<&'a [f64]>,
}

impl pulp::WithSimd for Problem<'_> {
    type Output = Result<(Vec<f64>, f64, usize)>;
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        solve_impl(self)
    }
}

/// Solves the normal problem; returns `(pressure, approach, iterations)`.
///
/// The element-wise passes are compiled once more for AVX2 and for AVX-512 and chosen at run time
/// (the same operations in the same order on every instruction set: the same bits).
pub(crate) fn solve(problem: Problem<'_>) -> Result<(Vec<f64>, f64, usize)> {
    pulp::Arch::new().dispatch(problem)
}

#[inline(always)]
fn solve_impl(problem: Problem<'_>) -> Result<(Vec<f64>, f64, usize)> {
    let Problem {
        kernel,
        conv,
        buf,
        h,
        load,
        compliance,
        opts,
        init,
    } = problem;
    let op = Operator {
        kernel,
        c: compliance,
    };
    let n = h.len();
    let area = kernel.grid.element_area();
    let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
    let CgBuffers {
        u,
        t,
        w,
        r,
        z,
        corr,
    } = buf;
    let mut p = vec![0.0; n];
    let warm = init.filter(|p0| p0.iter().any(|&v| v > 0.0));
    match (load, warm) {
        (_, Some(p0)) => p.copy_from_slice(p0),
        (Load::Force(f), None) => shape_guess(
            h,
            hertz_level(h, f, kernel.e_star, kernel.grid.element_area()),
            &mut p,
        ),
        (Load::Approach(d), None) => shape_guess(h, h_min + 0.5 * (d - h_min), &mut p),
    }
    op.apply(&p, u, conv);
    let rescale = |p: &mut [f64], u: &mut [f64], s: f64| {
        p.iter_mut().for_each(|v| *v *= s);
        u.iter_mut().for_each(|v| *v *= s);
    };
    match load {
        Load::Force(f) => {
            let s = f / (area * p.iter().sum::<f64>());
            rescale(&mut p, u, s);
        }
        Load::Approach(d) if warm.is_none() => scale_to_approach(&op, conv, h, d, &mut p, u),
        Load::Approach(_) => {}
    }
    let dlimit = direct_limit(n);
    let force = matches!(load, Load::Force(_));
    let mut g_old: f64 = 1.0;
    let mut restart = true;
    t.fill(0.0);
    let mut last = f64::INFINITY;
    let mut stats = GapStats::of(h, u, &p);
    let mut reseeded = false;
    for it in 1..=opts.max_iter {
        if stats.count == 0 {
            // Every pressure was projected out (a warm start far from the solution can do that
            // under a prescribed approach): with an empty set the step is zero and nothing can
            // enter again, so start once more from the shape of the overlap.
            let Load::Approach(d) = load else {
                return Err(not_converged(it, last, opts.tol));
            };
            if reseeded {
                return Err(not_converged(it, last, opts.tol));
            }
            reseeded = true;
            shape_guess(h, h_min + 0.5 * (d - h_min), &mut p);
            op.apply(&p, u, conv);
            scale_to_approach(&op, conv, h, d, &mut p, u);
            t.fill(0.0);
            restart = true;
            stats = GapStats::of(h, u, &p);
            continue;
        }
        let delta = stats.approach(load);
        // Gradient on the contact set, preconditioned, and the new conjugate direction.
        masked_gap(r, &p, h, u, delta);
        kernel.precondition(r, z, conv);
        // For a prescribed force the direction keeps the total force: zero mean on the set.
        let zbar = if force {
            let [s] = sums(n, |j| [if p[j] > 0.0 { z[j] } else { 0.0 }]);
            s / stats.count.max(1) as f64
        } else {
            0.0
        };
        // r'z and r't_old in one pass; r't of the new direction follows from them.
        let [rz, rto] = centre_and_dots(z, r, t, &p, zbar);
        let beta = if restart || g_old.is_nan() || g_old <= 0.0 {
            0.0
        } else {
            rz / g_old
        };
        g_old = rz;
        let gg = rz;
        let rt = rz + beta * rto;
        new_direction(t, z, &p, beta);
        op.apply(t, w, conv);
        // t'(w - wbar) over the set, wbar the mean of w there (force kept), in one pass.
        let [sw, swt, st] = sums(n, |j| {
            if p[j] > 0.0 {
                [w[j], w[j] * t[j], t[j]]
            } else {
                [0.0, 0.0, 0.0]
            }
        });
        let wbar = if force {
            sw / stats.count.max(1) as f64
        } else {
            0.0
        };
        let mut den = swt - wbar * st;
        if !(den > 0.0 && rt.is_finite()) {
            if gg == 0.0 {
                // Exact solution on the set already; let the check below decide.
                den = 1.0;
            } else if !restart {
                restart = true;
                continue;
            } else {
                return Err(not_converged(it, last, opts.tol));
            }
        }
        let tau = rt / den;
        // Step, projection onto p >= 0, and entry of elements with negative gap.
        corr.clear();
        let mut entered = false;
        for j in 0..n {
            if p[j] > 0.0 {
                let v = p[j] - tau * t[j];
                if v < 0.0 {
                    corr.push((j, -v));
                    p[j] = 0.0;
                } else {
                    p[j] = v;
                }
            } else {
                let g = h[j] + u[j] - delta;
                if g < 0.0 {
                    p[j] = -tau * g;
                    if p[j] > 0.0 {
                        corr.push((j, p[j]));
                        entered = true;
                    } else {
                        p[j] = 0.0;
                    }
                }
            }
        }
        let [psum] = sums(n, |j| [p[j]]);
        restart = entered;
        // Scale to the prescribed force: u_new = s (u - tau w + A d) = s u - s tau w + A (s d).
        let s = match load {
            Load::Force(f) => {
                if psum.is_nan() || psum <= 0.0 {
                    return Err(not_converged(it, last, opts.tol));
                }
                f / (area * psum)
            }
            Load::Approach(_) => 1.0,
        };
        if corr.len() <= dlimit {
            rescaled_update(u, &mut p, w, s, s * tau);
            corr.iter_mut().for_each(|c| c.1 *= s);
            op.add_sparse(corr, u);
        } else {
            p.iter_mut().for_each(|v| *v *= s);
            op.apply(&p, u, conv);
        }
        stats = GapStats::of(h, u, &p);
        last = stats.complementarity(load, h_min);
        if last <= opts.tol {
            op.apply(&p, u, conv);
            let delta = approach_of(load, h, u, &p);
            last = complementarity(h, u, &p, delta, h_min);
            if last <= opts.tol {
                return Ok((p, delta, it));
            }
            stats = GapStats::of(h, u, &p);
        }
    }
    Err(not_converged(opts.max_iter, last, opts.tol))
}
