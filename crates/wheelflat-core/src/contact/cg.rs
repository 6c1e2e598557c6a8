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
//!
//! The solve is generic over the operator ([`Influence`]): the whole grid's, or the same
//! operator on fields symmetric across the rolling direction with the half grid as unknowns
//! ([`super::influence::Mirrored`]); each unknown then carries twice an element's area, in the
//! force and in the series term.

use super::influence::{ConvScratch, Influence};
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

/// Lanes of the fixed-order sums and extremes (see [`for_lanes`]).
const LANES: usize = 8;

/// Calls `f(lane, j)` for every `j < n` in order: lane `j % 8` in the whole groups of eight,
/// lanes `0, 1, ...` for the tail. Accumulating per lane gives eight independent chains (no
/// add-latency chain, and plain per-lane arithmetic that the compiler may vectorise but not
/// reorder) combined in a fixed order by the caller: the same bits on every run and
/// instruction set.
#[inline(always)]
fn for_lanes(n: usize, mut f: impl FnMut(usize, usize)) {
    let full = n - n % LANES;
    let mut j = 0;
    while j < full {
        for l in 0..LANES {
            f(l, j + l);
        }
        j += LANES;
    }
    for (l, jj) in (full..n).enumerate() {
        f(l, jj);
    }
}

/// The eight lanes of a sum, combined in a fixed order.
#[inline(always)]
fn fold_lanes(a: [f64; LANES], f: impl Fn(f64, f64) -> f64) -> f64 {
    f(
        f(f(a[0], a[1]), f(a[2], a[3])),
        f(f(a[4], a[5]), f(a[6], a[7])),
    )
}

/// `K` sums of `f(x_0[j], ..., x_{M-1}[j])` over the elements `j` of the slices `xs` (of the
/// first one's length) in eight interleaved lanes, combined in a fixed order: the same bits on
/// every run, thread count and instruction set, without the latency chain of one running sum
/// (the loops of an iteration are otherwise bound by floating-point add latency).
#[inline(always)]
fn sums<const M: usize, const K: usize>(
    xs: [&[f64]; M],
    f: impl Fn([f64; M]) -> [f64; K],
) -> [f64; K] {
    let n = xs[0].len();
    let xs = xs.map(|x| &x[..n]);
    let mut acc = [[0.0; LANES]; K];
    let mut add = |l: usize, j: usize| {
        let v = f(std::array::from_fn(|m| xs[m][j]));
        for k in 0..K {
            acc[k][l] += v[k];
        }
    };
    for_lanes(n, &mut add);
    acc.map(|a| fold_lanes(a, |x, y| x + y))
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
        // Eight lanes of every accumulator (as `for_lanes`), branch-free, combined in a fixed
        // order; written over whole chunks of the slices, which the compiler vectorises (at
        // 24 x 24 on AVX-512 1.65 -> 0.17 us against four lanes by index).
        let mut sum = [0.0f64; LANES];
        let mut count = [0.0f64; LANES];
        let mut max_in = [f64::NEG_INFINITY; LANES];
        let mut min_in = [f64::INFINITY; LANES];
        let mut min_out = [f64::INFINITY; LANES];
        let mut lanes = |hh: &[f64], uu: &[f64], pp: &[f64]| {
            for l in 0..hh.len() {
                let v = hh[l] + uu[l];
                let inside = pp[l] > 0.0;
                sum[l] += if inside { v } else { 0.0 };
                count[l] += if inside { 1.0 } else { 0.0 };
                let hi = if inside { v } else { f64::NEG_INFINITY };
                max_in[l] = if hi > max_in[l] { hi } else { max_in[l] };
                let lo = if inside { v } else { f64::INFINITY };
                min_in[l] = if lo < min_in[l] { lo } else { min_in[l] };
                let out = if inside { f64::INFINITY } else { v };
                min_out[l] = if out < min_out[l] { out } else { min_out[l] };
            }
        };
        let (hc, uc, pc) = (
            h.chunks_exact(LANES),
            u.chunks_exact(LANES),
            p.chunks_exact(LANES),
        );
        let (ht, ut, pt) = (hc.remainder(), uc.remainder(), pc.remainder());
        for ((hh, uu), pp) in hc.zip(uc).zip(pc) {
            lanes(hh, uu, pp);
        }
        lanes(ht, ut, pt);
        GapStats {
            sum: fold_lanes(sum, |a, b| a + b),
            count: fold_lanes(count, |a, b| a + b) as usize,
            max_in: fold_lanes(max_in, f64::max),
            min_in: fold_lanes(min_in, f64::min),
            min_out: fold_lanes(min_out, f64::min),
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
    let mut a = [[0.0f64; LANES]; 2];
    let lane = |l: usize, j: usize| {
        let inside = p[j] > 0.0;
        let zj = if inside { z[j] - zbar } else { z[j] };
        z[j] = zj;
        a[0][l] += if inside { r[j] * zj } else { 0.0 };
        a[1][l] += if inside { r[j] * t[j] } else { 0.0 };
    };
    for_lanes(n, lane);
    a.map(|v| fold_lanes(v, |x, y| x + y))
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
struct Operator<'a, K> {
    kernel: &'a K,
    c: f64,
}

impl<K: Influence> Operator<'_, K> {
    /// `out = (A + c 1 1') p`.
    fn apply(&self, p: &[f64], out: &mut [f64], conv: &mut ConvScratch) {
        self.kernel.apply(p, out, conv);
        if self.c != 0.0 {
            let [sp] = sums([p], |[v]| [v]);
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
fn scale_to_approach<K: Influence>(
    op: &Operator<'_, K>,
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
pub(crate) struct Problem<'a, K> {
    pub(crate) kernel: &'a K,
    pub(crate) conv: &'a mut ConvScratch,
    pub(crate) buf: &'a mut CgBuffers,
    pub(crate) h: &'a [f64],
    pub(crate) load: Load,
    pub(crate) compliance: f64,
    pub(crate) opts: &'a SolveOptions,
    pub(crate) init: Option<&'a [f64]>,
}

impl<K: Influence> pulp::WithSimd for Problem<'_, K> {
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
pub(crate) fn solve<K: Influence>(problem: Problem<'_, K>) -> Result<(Vec<f64>, f64, usize)> {
    crate::simd::arch().dispatch(problem)
}

#[inline(always)]
fn solve_impl<K: Influence>(problem: Problem<'_, K>) -> Result<(Vec<f64>, f64, usize)> {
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
    let area = kernel.unknown_area();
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
        (Load::Force(f), None) => shape_guess(h, hertz_level(h, f, kernel.e_star(), area), &mut p),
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
            let [s] = sums([&p, z], |[pj, zj]| [if pj > 0.0 { zj } else { 0.0 }]);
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
        let [sw, swt, st] = sums([&p, w, t], |[pj, wj, tj]| {
            if pj > 0.0 {
                [wj, wj * tj, tj]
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
        let [psum] = sums([&p], |[v]| [v]);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The initial pressure is `sqrt(level - h)` below the level and zero above it; a level
    /// below every gap gives 1 at the lowest elements only.
    #[test]
    fn the_initial_pressure_is_the_overlaps_square_root_or_the_lowest_elements() {
        let h = [3e-6, 0.0, 1e-6, 2.5e-6, 4e-6, 0.0];
        let mut p = [f64::NAN; 6];
        shape_guess(&h, 2.5e-6, &mut p);
        let want = [
            0.0,
            2.5e-6f64.sqrt(),
            1.5e-6f64.sqrt(),
            0.0,
            0.0,
            2.5e-6f64.sqrt(),
        ];
        for (j, (a, b)) in p.iter().zip(&want).enumerate() {
            assert!((a - b).abs() <= 1e-15 * b.max(1e-3), "{j}: {a} {b}");
        }
        let h = [5e-6, 2e-6, 3e-6, 2e-6];
        shape_guess(&h, 1e-6, &mut p[..4]);
        assert_eq!(&p[..4], &[0.0, 1.0, 0.0, 1.0]);
    }

    /// Deterministic pseudo-random fields: a gap, a deflection, and a pressure that is zero on
    /// about a third of the elements (`empty`: everywhere).
    fn fields(n: usize, empty: bool) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let r = |j: usize, a: usize, m: usize| ((j * a + 7) % m) as f64 / m as f64;
        let h: Vec<f64> = (0..n).map(|j| 1e-5 * r(j, 37, 101)).collect();
        let u: Vec<f64> = (0..n).map(|j| 2e-5 * r(j, 53, 89)).collect();
        let p: Vec<f64> = (0..n)
            .map(|j| {
                if empty || j % 3 == 1 {
                    0.0
                } else {
                    1e8 * (0.1 + r(j, 29, 97))
                }
            })
            .collect();
        (h, u, p)
    }

    /// The one-pass statistics give the approach of `approach_of` and the complementarity
    /// residual of `complementarity` at it (the stopping test's estimate, checked exactly only
    /// when it passes), for a prescribed force and approach, with and without a contact set.
    #[test]
    fn the_gap_statistics_give_the_approach_and_the_residual_of_their_definitions() {
        let mut largest: f64 = 0.0;
        for n in [1, 7, 8, 9, 100, 577] {
            for empty in [false, true] {
                let (h, u, p) = fields(n, empty);
                let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
                let st = GapStats::of(&h, &u, &p);
                for load in [
                    Load::Force(1e4),
                    Load::Approach(2.2e-5),
                    Load::Approach(-1.0),
                ] {
                    let d = approach_of(load, &h, &u, &p);
                    let a = st.approach(load);
                    if d.is_nan() {
                        assert!(a.is_nan() && empty, "{n}");
                        continue;
                    }
                    assert!((a - d).abs() <= 1e-13 * d.abs(), "{n} {load:?}: {a} {d}");
                    let want = crate::contact::complementarity(&h, &u, &p, d, h_min);
                    let got = st.complementarity(load, h_min);
                    if want.is_infinite() {
                        assert!(got.is_infinite(), "{n} {load:?}: {got}");
                    } else {
                        // (relative to the approach's scale: 1e-14 is rounding)
                        let tol = 1e-9 * want + 1e-14;
                        assert!((got - want).abs() <= tol, "{n} {load:?}: {got} {want}");
                        largest = largest.max(want);
                    }
                }
            }
        }
        assert!(largest > 0.1, "{largest}");
    }

    /// `centre_and_dots` takes the mean off the direction on the contact set only and returns
    /// `(r'z, r't)` over the set.
    #[test]
    fn centring_and_dot_products_are_over_the_contact_set() {
        for n in [5, 8, 13, 300] {
            let (h, u, p) = fields(n, false);
            let r: Vec<f64> = h.iter().zip(&u).map(|(a, b)| a - b).collect();
            let t: Vec<f64> = u.iter().map(|v| 3.0 * v - 1e-5).collect();
            let z0: Vec<f64> = h.iter().map(|v| 2.0 * v + 1e-6).collect();
            let zbar = 4e-6;
            let mut z = z0.clone();
            let [rz, rt] = centre_and_dots(&mut z, &r, &t, &p, zbar);
            let (mut want_rz, mut want_rt) = (0.0, 0.0);
            for j in 0..n {
                let inside = p[j] > 0.0;
                let zj = if inside { z0[j] - zbar } else { z0[j] };
                assert_eq!(z[j], zj, "{n} {j}");
                if inside {
                    want_rz += r[j] * zj;
                    want_rt += r[j] * t[j];
                }
            }
            assert!(
                (rz - want_rz).abs() <= 1e-12 * want_rz.abs().max(1e-20),
                "{n}"
            );
            assert!(
                (rt - want_rt).abs() <= 1e-12 * want_rt.abs().max(1e-20),
                "{n}"
            );
            assert!(want_rz != 0.0 && want_rt != 0.0);
        }
    }

    /// Under a prescribed approach `d`, the initial shape is scaled to the multiple that makes
    /// the gap's mean on it zero, `p'(h + s A p - d) = 0` (the energy's minimum along it), with
    /// `u = A p` kept; a shape with no overlap becomes the first point of contact.
    #[test]
    fn an_initial_shape_is_scaled_to_the_prescribed_approach() {
        use crate::contact::influence::Kernel;
        use crate::contact::Grid;
        let grid = Grid::new(12, 10, 1e-3, 1.2e-3).unwrap();
        let kernel = Kernel::new(grid, 1.15e11).unwrap();
        let op = Operator {
            kernel: &kernel,
            c: 0.0,
        };
        let mut conv = kernel.scratch();
        let n = 120;
        let h: Vec<f64> = (0..n)
            .map(|k| {
                let (x, y) = ((k / 10) as f64 - 5.5, (k % 10) as f64 - 4.5);
                1e-6 * (x * x + 0.7 * y * y)
            })
            .collect();
        let d = 8e-6;
        let (mut p, mut u) = (vec![0.0; n], vec![0.0; n]);
        shape_guess(&h, d, &mut p);
        let p0 = p.clone();
        op.apply(&p, &mut u, &mut conv);
        scale_to_approach(&op, &mut conv, &h, d, &mut p, &mut u);
        let mut au = vec![0.0; n];
        op.apply(&p, &mut au, &mut conv);
        let scale = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..n {
            assert!((u[k] - au[k]).abs() <= 1e-12 * scale, "{k}");
        }
        let c = 5 * 10 + 4; // an element next to the centre, inside the overlap
        let s = p[c] / p0[c];
        assert!(s > 0.0 && (0..n).all(|k| (p[k] - s * p0[k]).abs() <= 1e-12 * p[c]));
        let mean: f64 = (0..n).map(|k| p0[k] * (h[k] + u[k] - d)).sum();
        let size: f64 = (0..n).map(|k| p0[k] * (h[k] + d)).sum();
        assert!(mean.abs() <= 1e-12 * size, "{mean} {size}");
        // An approach below the lowest gap: the lowest elements alone, and their deflection.
        let mut q = vec![1.0; n];
        op.apply(&q.clone(), &mut u, &mut conv);
        scale_to_approach(&op, &mut conv, &h, -1e-6, &mut q, &mut u);
        let lowest = h.iter().copied().fold(f64::INFINITY, f64::min);
        for k in 0..n {
            assert_eq!(q[k], if h[k] <= lowest { 1.0 } else { 0.0 }, "{k}");
        }
        op.apply(&q, &mut au, &mut conv);
        assert_eq!(u, au);
    }

    /// The direct corrections' limit follows the measured cost of one padded convolution
    /// against one direct column (the comment of `direct_limit`): about 40 columns at 64 x 64,
    /// 60 to 70 at 256 x 256, and never fewer on a larger grid.
    #[test]
    fn the_direct_correction_limit_grows_with_the_grid_as_measured() {
        assert!(
            (40..=50).contains(&direct_limit(64 * 64)),
            "{}",
            direct_limit(64 * 64)
        );
        assert!(
            (55..=70).contains(&direct_limit(256 * 256)),
            "{}",
            direct_limit(256 * 256)
        );
        assert!(direct_limit(1) >= 8);
        let mut last = 0;
        for k in 0..30 {
            let d = direct_limit(1 << k);
            assert!(d >= last, "{k}");
            last = d;
        }
    }

    /// The lane sums and the gap statistics take every element once, the tail included, for
    /// lengths around the lane count.
    #[test]
    fn lane_sums_and_gap_statistics_cover_every_element() {
        for n in (0..20).chain([575, 576, 577]) {
            let h: Vec<f64> = (0..n).map(|j| ((j * 37) % 11) as f64 * 1e-6).collect();
            let u: Vec<f64> = (0..n).map(|j| ((j * 13) % 5) as f64 * 1e-7).collect();
            let p: Vec<f64> = (0..n)
                .map(|j| if j % 3 == 1 { 0.0 } else { 1.0 + j as f64 })
                .collect();
            let [sp, sh] = sums([&p, &h], |[pj, hj]| [pj, if pj > 0.0 { hj } else { 0.0 }]);
            let plain_p: f64 = p.iter().sum();
            let plain_h: f64 = h.iter().zip(&p).filter(|e| *e.1 > 0.0).map(|e| e.0).sum();
            assert!((sp - plain_p).abs() <= 1e-14 * plain_p.max(1.0), "{n}");
            assert!((sh - plain_h).abs() <= 1e-14 * plain_h.max(1e-6), "{n}");
            let st = GapStats::of(&h, &u, &p);
            let g: Vec<(f64, bool)> = (0..n).map(|j| (h[j] + u[j], p[j] > 0.0)).collect();
            let inside: Vec<f64> = g.iter().filter(|e| e.1).map(|e| e.0).collect();
            let outside: Vec<f64> = g.iter().filter(|e| !e.1).map(|e| e.0).collect();
            assert_eq!(st.count, inside.len(), "{n}");
            let s: f64 = inside.iter().sum();
            assert!((st.sum - s).abs() <= 1e-14 * s.max(1e-6), "{n}");
            let fold =
                |v: &[f64], init: f64, f: fn(f64, f64) -> f64| v.iter().copied().fold(init, f);
            assert_eq!(st.max_in, fold(&inside, f64::NEG_INFINITY, f64::max), "{n}");
            assert_eq!(st.min_in, fold(&inside, f64::INFINITY, f64::min), "{n}");
            assert_eq!(st.min_out, fold(&outside, f64::INFINITY, f64::min), "{n}");
        }
    }
}
