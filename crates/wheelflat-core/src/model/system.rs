//! The coupled vehicle-track system as a first-order ODE, and its static equilibrium.
//!
//! State layout (`nr` rail modes per rail, `ns` sleepers with `nm` modes each, `nv` vehicle
//! DOFs), all modal coordinates in the phase-space form of eq. 3:
//!
//! ```text
//! [ q_rail (2 nr) | p_rail (2 nr) | q_sleeper (ns nm) | p_sleeper (ns nm) | w (nv) | w' (nv) ]
//! q' = -2 zeta w q + p,   p' = -w^2 q + f,   f_m = sum_k phi_m(x_k) F_k
//! ```
//!
//! Rail coordinates are rail-major (`[r * nr + m]`); sleeper coordinates mode-major with the
//! sleeper index fastest (`[k * ns + j]` for mode `k` of sleeper `j`), the layout in which the
//! support loads of all sleepers vectorise.
//!
//! Sleeper coordinates: with linear railpads and ballast and sleeper modes of mirror parity
//! (the defaults), the sleeper slots hold each sleeper's pair coordinates on its ballast
//! ([`crate::track::SleeperBlocks`]: pair `c`'s `a` in the `q` slot and its `b` in the `p` slot
//! of mode `c`), the same equations in the coordinates of the damped modes, with the ballast
//! inside the 2 x 2 blocks; otherwise they hold the modal `q`, `p` of eq. 3
//! ([`CoupledModel::sleeper_pairs`] tells which; [`CoupledModel::sleepers_to_modal`] changes a
//! state back).
//!
//! Forces (down positive displacements; a compressive element force `P` pushes the upper body up):
//! railpad `P = pad(u_rail(x_j) - u_seat, rate)`, on the rail `-P`, on the sleeper `+P`; ballast
//! point `B = ballast(u_point, rate)`, on the sleeper `-B`; contact on wheel `i`
//! `F_i = law(w_wheel,i - w_rail,i(x_c) - r_i(s), s)` (0 when negative), on the rail `+F_i`, on the
//! vehicle `-B^T F`. The contact point moves at constant speed, `x_c = x_0 + v t`, and the flat
//! centre meets the rail at `x_f`: `s = x_f - x_c` is the position of the flat centre relative to
//! the contact point (positive while the flat is still ahead of it).
//!
//! Truncated rail modes: the rail under the wheel also deflects by the quasi-static response of
//! the truncated modes, `g_res(x_c) F` (`RailModes::residual_flexibility`, the residual
//! flexibility at the moving contact point, with the closed-form simply supported Timoshenko
//! flexibility). It acts as a massless compliance in series with the contact law: with the
//! modal compression `d0 = w_wheel - w_rail,modal - r`, the contact compression solves
//! `delta + g_res F(delta) = d0`, and the reported rail displacement is `w_rail,modal + g_res F`.
//! The mutual residual terms between the contact and the railpads are left out (their share of
//! the static deflection is of the order of 0.1 % for the default track, estimated from the
//! residual flexibility between the contact and the nearest sleepers).
//!
//! The right-hand side allocates nothing: all work vectors live in the struct.

use super::contact::{ContactLaw, CONTEXT_SAMPLE, CONTEXT_STEP};
use super::irregularity::SampledIrregularity;
use crate::error::{Error, Result};
use crate::integrate::OdeSystem;
use crate::simd::{lanes, vload, vstore};
use crate::track::TrackModel;
use crate::vehicle::Vehicle;
use nalgebra::{DMatrix, DVector};
use std::sync::Arc;

/// Contact quantities of one wheel at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactPoint {
    /// Contact force (N).
    pub force: f64,
    /// Compression (m).
    pub approach: f64,
    /// Wheel displacement (m, down positive, including the drop into the flat).
    pub wheel: f64,
    /// Rail displacement under the wheel (m).
    pub rail: f64,
    /// Irregularity `r(s)` (m).
    pub irregularity: f64,
}

/// Last solution of the series contact of one wheel: compression, force, the local exponent
/// `k delta / F` of the law's tangent `k`, and the flat position where that tangent was measured.
#[derive(Clone, Copy, Debug, Default)]
struct SeriesMemo {
    delta: f64,
    force: f64,
    exponent: f64,
    slope_at: f64,
    /// Flat position of this solution, and `dF/ds` at fixed compression estimated from the
    /// previous solution (0 when unknown).
    s: f64,
    ds_slope: f64,
}

/// Distance in `s` (m) over which a measured tangent of an iterative law is reused for the
/// linearised correction (the local exponent changes over the flat's length, 50 mm for the fresh
/// flat of the benchmarks, and by a few per cent per millimetre at most).
const SLOPE_SPAN: f64 = 5e-4;

/// Contact law in series with the rail's residual flexibility `g >= 0` at the contact: solves
/// `delta + g F(delta) = d0` for the contact compression `delta` and returns `(F, delta)`.
///
/// Laws that solve the series problem themselves ([`ContactLaw::series_force`]: the in-loop
/// Kalker solve, one solve with the spring as a uniform influence term) answer directly; the
/// iteration below serves the others, and the Kalker law whenever its PCA must be refitted.
///
/// Predictor: the previous solution's tangent `F ~ F_p + k_p (delta - delta_p)` (the state moves
/// little between evaluations; `k_p` kept as the local exponent `k delta / F`, which varies less
/// than `k`), else the power-law slope `1.5 F / delta` at `d0`; then secant steps through the last
/// two evaluations, kept inside the bracket `[0, d0]` where the residual changes sign (bisection
/// when a step would leave it), so any monotone law converges.
///
/// Closed-form laws stop at `1e-13 d0` on the residual (rounding: the static solve differentiates
/// the contact numerically). For laws that are iterative solutions themselves (the in-loop Kalker
/// solve, each evaluation a solve; accuracy `eps`, 1e-8 by default) the last evaluation is
/// corrected by one linearised Newton step, `delta = d - r / (1 + g k)`, `F = F(d) + k (delta - d)`
/// (which satisfies the series equation exactly), and accepted once `|r| <= 1e4 eps d0` with a
/// tangent `k` measured within [`SLOPE_SPAN`] of `s`: the force error is then about
/// `a (dk / k) |r| / d0` plus the second-order term `(r / d0)^2`, below 1e-6 of the force for a
/// tangent within 1 %, so one solve per evaluation usually suffices.
fn series_contact(
    law: &dyn ContactLaw,
    d0: f64,
    s: f64,
    g: f64,
    memo: &mut SeriesMemo,
) -> (f64, f64) {
    if d0 <= 0.0 {
        return (0.0, d0);
    }
    if g <= 0.0 {
        return (law.force(d0, s), d0);
    }
    if let Some((f, d)) = law.series_force(d0, s, g) {
        // Solved directly; keep the memo as the predictor of a later iterated evaluation (its
        // tangent from the last two direct solutions, when they differ enough to measure one).
        let exponent = if memo.force > 0.0 && f > 0.0 && (d - memo.delta).abs() > 1e-6 * d {
            ((f - memo.force) / (d - memo.delta) * d / f).clamp(0.5, 3.0)
        } else {
            memo.exponent
        };
        *memo = if f > 0.0 && f.is_finite() {
            SeriesMemo {
                delta: d,
                force: f,
                exponent,
                slope_at: f64::NAN,
                s,
                ds_slope: 0.0,
            }
        } else {
            SeriesMemo::default()
        };
        return (f, d);
    }
    let (mut lo, mut hi) = (0.0, d0);
    let eps = law.accuracy(s);
    let iterative = eps > 0.0;
    let tol = if iterative {
        (1e4 * eps).max(1e-13)
    } else {
        1e-13
    } * d0;
    let from_memo = memo.force > 0.0 && memo.exponent > 0.0 && memo.delta > 0.0;
    let (mut d, mut k_prev) = if from_memo {
        let k = memo.exponent * memo.force / memo.delta;
        let fs = memo.force + memo.ds_slope * (s - memo.s);
        ((d0 - g * fs + g * k * memo.delta) / (1.0 + g * k), k)
    } else {
        let f0 = law.force(d0, s);
        if !f0.is_finite() || f0 <= 0.0 {
            return (f0, d0);
        }
        let k = 1.5 * f0 / d0;
        (d0 / (1.0 + g * k), k)
    };
    if !(d > lo && d < hi) {
        d = 0.5 * d0;
    }
    // Where the tangent in use was measured (NaN: never).
    let mut slope_at = if from_memo { memo.slope_at } else { f64::NAN };
    let mut prev: Option<(f64, f64)> = None;
    for it in 0..60 {
        let f = law.force(d, s);
        if !f.is_finite() {
            return (f, d);
        }
        let r = d + g * f - d0;
        let k = match prev {
            Some((dp, fp)) if (d - dp).abs() > 1e-13 * d0 => {
                slope_at = s;
                ((f - fp) / (d - dp)).max(0.0)
            }
            // The memorised exponent carried to the new point.
            _ if it == 0 && from_memo && d > 0.0 => memo.exponent * f / d,
            _ => k_prev,
        };
        let slope_near = (s - slope_at).abs() <= SLOPE_SPAN;
        if (!iterative && r.abs() <= tol) || (iterative && slope_near && r.abs() <= tol) {
            let (d, f) = if iterative {
                let dc = -r / (1.0 + g * k);
                (d + dc, f + k * dc)
            } else {
                (d, f)
            };
            *memo = if f > 0.0 && k > 0.0 {
                // dF/ds from the change since the last solution, net of the compression's part.
                let ds = s - memo.s;
                let ds_slope = if memo.force > 0.0 && ds.abs() > 1e-7 {
                    (f - memo.force - k * (d - memo.delta)) / ds
                } else {
                    0.0
                };
                SeriesMemo {
                    delta: d,
                    force: f,
                    exponent: k * d / f,
                    slope_at,
                    s,
                    ds_slope,
                }
            } else {
                SeriesMemo::default()
            };
            return (f, d);
        }
        if r > 0.0 {
            hi = d;
        } else {
            lo = d;
        }
        let mut dn = d - r / (1.0 + g * k);
        if !(dn > lo && dn < hi) {
            dn = 0.5 * (lo + hi);
        }
        prev = Some((d, f));
        k_prev = k;
        d = dn;
    }
    *memo = SeriesMemo::default();
    (law.force(d, s), d)
}

/// `(a . b, a . c)` in one pass over `a`.
#[inline(always)]
fn dot2(a: &[f64], b: &[f64], c: &[f64]) -> (f64, f64) {
    let (ca, cb, cc) = (a.chunks_exact(4), b.chunks_exact(4), c.chunks_exact(4));
    let (ra, rb, rc) = (ca.remainder(), cb.remainder(), cc.remainder());
    let mut s1 = [0.0f64; 4];
    let mut s2 = [0.0f64; 4];
    for ((x, y), z) in ca.zip(cb).zip(cc) {
        for k in 0..4 {
            s1[k] += x[k] * y[k];
            s2[k] += x[k] * z[k];
        }
    }
    let mut u = (s1[0] + s1[1]) + (s1[2] + s1[3]);
    let mut v = (s2[0] + s2[1]) + (s2[2] + s2[3]);
    for ((x, y), z) in ra.iter().zip(rb).zip(rc) {
        u += x * y;
        v += x * z;
    }
    (u, v)
}

#[inline(always)]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Phase-space modal terms of eq. 3 without the loads: `q' = -2 zeta w q + p` (the modal
/// velocities, which the support forces then read from `dq`) and `p' = -w^2 q`. A function of
/// its own so that the compiler sees the output slices alias nothing and vectorises the loop
/// (at the widest instruction set the CPU has: run-time dispatch).
fn modal_terms(
    arch: pulp::Arch,
    q: &[f64],
    p: &[f64],
    two_zw: &[f64],
    w2: &[f64],
    dq: &mut [f64],
    dp: &mut [f64],
) {
    struct Op<'a> {
        q: &'a [f64],
        p: &'a [f64],
        two_zw: &'a [f64],
        w2: &'a [f64],
        dq: &'a mut [f64],
        dp: &'a mut [f64],
    }
    impl pulp::WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _simd: S) {
            let n = self.q.len();
            let (q, p, two_zw, w2) = (self.q, &self.p[..n], &self.two_zw[..n], &self.w2[..n]);
            let (dq, dp) = (&mut self.dq[..n], &mut self.dp[..n]);
            for i in 0..n {
                dq[i] = -two_zw[i] * q[i] + p[i];
                dp[i] = -w2[i] * q[i];
            }
        }
    }
    arch.dispatch(Op {
        q,
        p,
        two_zw,
        w2,
        dq,
        dp,
    });
}

/// Widest vector of `f64` of the dispatched instruction sets (AVX-512): the size of the block
/// work arrays (grown at the first call should a wider one come).
const MAX_LANES: usize = 8;

/// Work arrays of [`SleeperPass`].
#[derive(Clone, Debug)]
struct LaneBuffers {
    /// Pad forces `[r][j]`: first the rail side `k_p u_rail + c_p v_rail` at every seat, then
    /// the forces themselves.
    pad: [Vec<f64>; 2],
    /// One block's `k_b q + c_b q'` per mode (`[k * lanes + l]`), its ballast point forces
    /// (`[b * lanes + l]`) and their modal loads (`[k * lanes + l]`).
    zb: Vec<f64>,
    fb: Vec<f64>,
    lb: Vec<f64>,
    /// The last, partial block gathered into full lanes: `q`, `p`, `q'`, `p'` (`[k * lanes +
    /// l]`) and the two pad forces (`[r * lanes + l]`).
    tail: [Vec<f64>; 4],
    tail_pad: Vec<f64>,
}

impl LaneBuffers {
    fn new(ns: usize, nm: usize, nb: usize) -> Self {
        let lanes = |n: usize| vec![0.0; n * MAX_LANES];
        LaneBuffers {
            pad: [vec![0.0; ns], vec![0.0; ns]],
            zb: lanes(nm),
            fb: lanes(nb),
            lb: lanes(nm),
            tail: [lanes(nm), lanes(nm), lanes(nm), lanes(nm)],
            tail_pad: lanes(2),
        }
    }
}

/// The sleepers' whole right-hand side for linear railpads and ballast (see
/// [`CoupledModel::supports_linear`]): modal velocities and restoring terms, pad and ballast
/// loads, and the pads' folded loads on the rails, in one operation for the run-time SIMD
/// dispatch. Written with explicit vectors (`S::f64s`, fused multiply-adds), so that every
/// accumulator stays in a register; `mul_add` is exactly rounded on every instruction set, so
/// the bits are the same on all of them.
///
/// Three passes: the rail side of the pad forces (`S Q`, tiles of sleepers), then blocks of
/// one vector of sleepers that read their modal state once and write their derivatives once,
/// then the pads' loads on the rails (`S^T P`, tiles of harmonics).
struct SleeperPass<'a> {
    ns: usize,
    consts: SleeperConsts<'a>,
    /// The folded map `S` row-major (`[j * nf + i]`) and transposed (`[i * ns + j]`).
    s: &'a [f64],
    st: &'a [f64],
    /// Folded combined rail coordinates of both rails (`nf` each).
    fq: [&'a [f64]; 2],
    /// Sleeper modal displacements and momenta, `[k * ns + j]`.
    q: &'a [f64],
    p: &'a [f64],
    buf: &'a mut LaneBuffers,
    /// Folded pad loads on both rails (`nf` each), overwritten.
    fg: [&'a mut [f64]; 2],
    /// Sleeper derivatives `q'` and `p'`, `[k * ns + j]`, overwritten.
    dq: &'a mut [f64],
    dp: &'a mut [f64],
}

/// The sleeper data every block of [`SleeperPass`] reads.
#[derive(Clone, Copy)]
struct SleeperConsts<'a> {
    nm: usize,
    /// `[k_pad, c_pad, k_ballast, c_ballast]` (ballast per point).
    laws: [f64; 4],
    /// `2 zeta w` and `w^2` of each mode.
    two_zw: &'a [f64],
    w2: &'a [f64],
    /// Mode values at the two rail seats (`nm` each) and at the ballast points (`[b * nm +
    /// k]`, and transposed `[k * nb + b]`).
    seat: [&'a [f64]; 2],
    ballast: &'a [f64],
    ballast_t: &'a [f64],
    /// The ballast products split by the modes' mirror parity, when they have one.
    mirror: Option<&'a MirrorBallast>,
    /// The sleepers in pair coordinates (the state's sleeper slots hold `(a, b)`), when so.
    pairs: Option<&'a PairConsts>,
}

/// The constants of [`sleeper_block_pairs`]: a sleeper on its ballast in the coordinates of its
/// damped modes ([`crate::track::SleeperBlocks`]), pair `c` in the state's mode slot `c` (`a` in
/// the `q` block, `b` in the `p` block), with the pad law folded into the seat weights.
#[derive(Clone, Debug)]
struct PairConsts {
    /// Pairs `0..n_sym` are symmetric (loaded by `P_0 + P_1`), the others antisymmetric
    /// (`P_0 - P_1`).
    n_sym: usize,
    /// The 2 x 2 blocks `[[m11, m12], [m21, m22]]` and the input gains, per pair.
    m11: Vec<f64>,
    m12: Vec<f64>,
    m21: Vec<f64>,
    m22: Vec<f64>,
    ga: Vec<f64>,
    gb: Vec<f64>,
    /// The sleeper side of the left pad force per unit of `a` and `b`, `k_p d + c_p v`.
    ha: Vec<f64>,
    hb: Vec<f64>,
}

impl PairConsts {
    fn new(b: &crate::track::SleeperBlocks, kp: f64, cp: f64) -> Self {
        let col = |f: &dyn Fn(usize) -> f64| (0..b.len()).map(f).collect::<Vec<f64>>();
        PairConsts {
            n_sym: b.n_sym(),
            m11: col(&|c| b.m[c][0]),
            m12: col(&|c| b.m[c][1]),
            m21: col(&|c| b.m[c][2]),
            m22: col(&|c| b.m[c][3]),
            ga: col(&|c| b.g[c][0]),
            gb: col(&|c| b.g[c][1]),
            ha: col(&|c| kp * b.disp[c][0] + cp * b.vel[c][0]),
            hb: col(&|c| kp * b.disp[c][1] + cp * b.vel[c][1]),
        }
    }
}

/// [`sleeper_block`] in pair coordinates ([`PairConsts`]): the sleeper side of the pad forces
/// from the seat weights (four chains per parity), the pad forces, then per pair `a' = m11 a +
/// m12 b + g_a u` and `b' = m21 a + m22 b + g_b u` with `u = P_0 +- P_1`. The ballast is inside
/// the blocks: no point products.
#[inline(always)]
fn sleeper_block_pairs<S: pulp::Simd>(
    simd: S,
    pc: &PairConsts,
    (stride, j0): (usize, usize),
    (a, b): (&[f64], &[f64]),
    (da, db): (&mut [f64], &mut [f64]),
    pad: [&mut [f64]; 2],
) {
    let nm = pc.m11.len();
    let n_sym = pc.n_sym;
    let zero = simd.splat_f64s(0.0);
    let (ha, hb) = (&pc.ha[..nm], &pc.hb[..nm]);
    let mut parts = [zero; 2];
    for (part, range) in parts.iter_mut().zip([0..n_sym, n_sym..nm]) {
        let mut acc = [zero; 4];
        for c in range {
            let o = c * stride + j0;
            let (ac, bc) = (vload::<S>(a, o), vload::<S>(b, o));
            acc = [
                acc[2],
                acc[3],
                simd.mul_add_f64s(simd.splat_f64s(ha[c]), ac, acc[0]),
                simd.mul_add_f64s(simd.splat_f64s(hb[c]), bc, acc[1]),
            ];
        }
        *part = simd.add_f64s(simd.add_f64s(acc[0], acc[1]), simd.add_f64s(acc[2], acc[3]));
    }
    let [zs, za] = parts;
    let [pad0, pad1] = pad;
    let f0 = simd.sub_f64s(vload::<S>(pad0, j0), simd.add_f64s(zs, za));
    let f1 = simd.sub_f64s(vload::<S>(pad1, j0), simd.sub_f64s(zs, za));
    vstore::<S>(pad0, j0, f0);
    vstore::<S>(pad1, j0, f1);
    let (us, ua) = (simd.add_f64s(f0, f1), simd.sub_f64s(f0, f1));
    let (m11, m12, m21, m22) = (&pc.m11[..nm], &pc.m12[..nm], &pc.m21[..nm], &pc.m22[..nm]);
    let (ga, gb) = (&pc.ga[..nm], &pc.gb[..nm]);
    for c in 0..nm {
        let u = if c < n_sym { us } else { ua };
        let o = c * stride + j0;
        let (ac, bc) = (vload::<S>(a, o), vload::<S>(b, o));
        let splat = |v: f64| simd.splat_f64s(v);
        let dac = simd.mul_add_f64s(
            splat(m11[c]),
            ac,
            simd.mul_add_f64s(splat(m12[c]), bc, simd.mul_f64s(splat(ga[c]), u)),
        );
        let dbc = simd.mul_add_f64s(
            splat(m21[c]),
            ac,
            simd.mul_add_f64s(splat(m22[c]), bc, simd.mul_f64s(splat(gb[c]), u)),
        );
        vstore::<S>(da, o, dac);
        vstore::<S>(db, o, dbc);
    }
}

/// The ballast products of sleeper modes that are each symmetric or antisymmetric about the
/// sleeper's centre. The ballast points come in mirrored pairs `b`, `nb - 1 - b` (and a middle
/// point when `nb` is odd). With `C` the point values of the modes (`C[nb-1-b][k] = sign_k
/// C[b][k]`) and `z` one sleeper's `k_b q + c_b q'`, the point forces are `B_b = U_b + D_b`,
/// `B_{nb-1-b} = U_b - D_b` with `U = C_sym z_sym` (the pairs and the middle point) and `D =
/// C_anti z_anti` (the pairs), and the modal loads `C^T B` are `2 C_sym^T U` (the middle point
/// once) and `2 C_anti^T D`: half the multiply-adds of the full products, exactly.
#[derive(Clone, Debug)]
struct MirrorBallast {
    /// The modes in the products' order: the `n_sym` symmetric ones, then the antisymmetric.
    order: Vec<usize>,
    n_sym: usize,
    /// Mirrored pairs of points, and rows of `U` (the pairs and the middle point).
    pairs: usize,
    rows_sym: usize,
    /// `C_sym` (`[i * rows_sym + b]`) and `C_anti` (`[i * pairs + b]`) column-major, and the
    /// weighted transposes `w_b C_sym^T` (`[b * n_sym + i]`, `w_b` 2 for a pair, 1 for the
    /// middle point) and `2 C_anti^T` (`[b * n_anti + i]`), `i` counting modes in `order`.
    fwd_sym: Vec<f64>,
    fwd_anti: Vec<f64>,
    back_sym: Vec<f64>,
    back_anti: Vec<f64>,
}

impl MirrorBallast {
    /// From the point values `ballast[b][k]` and the parity `sign[k]` of each mode; `None`
    /// without a pair of points or a mode of either parity.
    fn new(ballast: &[Vec<f64>], sign: &[f64]) -> Option<Self> {
        let nb = ballast.len();
        let mut order: Vec<usize> = (0..sign.len()).filter(|&k| sign[k] > 0.0).collect();
        let n_sym = order.len();
        order.extend((0..sign.len()).filter(|&k| sign[k] < 0.0));
        let (pairs, rows_sym) = (nb / 2, nb.div_ceil(2));
        let n_anti = order.len() - n_sym;
        if pairs == 0 || n_sym == 0 || n_anti == 0 {
            return None;
        }
        let weight = |b: usize| if b < pairs { 2.0 } else { 1.0 };
        let mut fwd_sym = vec![0.0; n_sym * rows_sym];
        let mut back_sym = vec![0.0; n_sym * rows_sym];
        for (i, &k) in order[..n_sym].iter().enumerate() {
            for b in 0..rows_sym {
                fwd_sym[i * rows_sym + b] = ballast[b][k];
                back_sym[b * n_sym + i] = weight(b) * ballast[b][k];
            }
        }
        let mut fwd_anti = vec![0.0; n_anti * pairs];
        let mut back_anti = vec![0.0; n_anti * pairs];
        for (i, &k) in order[n_sym..].iter().enumerate() {
            for b in 0..pairs {
                fwd_anti[i * pairs + b] = ballast[b][k];
                back_anti[b * n_anti + i] = 2.0 * ballast[b][k];
            }
        }
        Some(MirrorBallast {
            order,
            n_sym,
            pairs,
            rows_sym,
            fwd_sym,
            fwd_anti,
            back_sym,
            back_anti,
        })
    }
}

/// `out_r[o] = sum_i m[i * stride + o] x_r[i]` for two vectors `x_0`, `x_1` at once, in tiles of
/// up to six vectors of outputs held in registers (the rest of the vectors as one tile, so that
/// a short tile rarely stands alone with a single latency-bound chain), then single outputs.
/// Every output is one chain over `i` in order, whatever the tiling, so the bits do not depend
/// on the vector width.
#[inline(always)]
fn products2<S: pulp::Simd>(
    simd: S,
    m: &[f64],
    stride: usize,
    x: [&[f64]; 2],
    out: [&mut [f64]; 2],
) {
    let [out0, out1] = out;
    let (n, w) = (out0.len(), lanes::<S>());
    let mut o0 = 0;
    macro_rules! tiles {
        ($($t:literal),*) => {$(
            while o0 + $t * w <= n {
                let mut a = [simd.splat_f64s(0.0); $t];
                let mut b = a;
                for (i, (&x0, &x1)) in x[0].iter().zip(x[1]).enumerate() {
                    let (x0, x1) = (simd.splat_f64s(x0), simd.splat_f64s(x1));
                    for t in 0..$t {
                        let row = vload::<S>(m, i * stride + o0 + t * w);
                        a[t] = simd.mul_add_f64s(row, x0, a[t]);
                        b[t] = simd.mul_add_f64s(row, x1, b[t]);
                    }
                }
                for t in 0..$t {
                    vstore::<S>(out0, o0 + t * w, a[t]);
                    vstore::<S>(out1, o0 + t * w, b[t]);
                }
                o0 += $t * w;
            }
        )*};
    }
    tiles!(6, 5, 4, 3, 2, 1);
    for o in o0..n {
        let (mut a, mut b) = (0.0f64, 0.0f64);
        for (i, (&x0, &x1)) in x[0].iter().zip(x[1]).enumerate() {
            let v = m[i * stride + o];
            a = v.mul_add(x0, a);
            b = v.mul_add(x1, b);
        }
        out0[o] = a;
        out1[o] = b;
    }
}

/// `out[o * lanes + l] = sum_i m[i * rows + o] x[i * lanes + l]`: a column-major matrix `m`
/// (`rows` rows) times one vector of lanes per column, in tiles of 8 output rows whose
/// accumulators stay in registers, the rest as one tile of its own size.
// (`tiles!(1)` reads `o0 + 1 <= rows`.)
#[allow(clippy::int_plus_one)]
#[inline(always)]
fn lane_product<S: pulp::Simd>(simd: S, m: &[f64], rows: usize, x: &[f64], out: &mut [f64]) {
    let (xv, _) = S::as_simd_f64s(x);
    let (ov, _) = S::as_mut_simd_f64s(out);
    let ov = &mut ov[..rows];
    let mut o0 = 0;
    macro_rules! tiles {
        ($($r:literal),*) => {$(
            while o0 + $r <= rows {
                let mut acc = [simd.splat_f64s(0.0); $r];
                for (&xi, col) in xv.iter().zip(m.chunks_exact(rows)) {
                    let col = &col[o0..o0 + $r];
                    for r in 0..$r {
                        acc[r] = simd.mul_add_f64s(simd.splat_f64s(col[r]), xi, acc[r]);
                    }
                }
                ov[o0..o0 + $r].copy_from_slice(&acc);
                o0 += $r;
            }
        )*};
    }
    tiles!(8, 7, 6, 5, 4, 3, 2, 1);
}

/// One vector of sleepers, `j0..j0 + lanes` of arrays with sleeper stride `stride`:
/// `q' = -2 zeta w q + p`, the pad forces (the rail side in `pad` in, the forces out), the
/// ballast point forces, and `p' = -w^2 q + sum_r s_r P_r - sum_b c_b B_b`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn sleeper_block<S: pulp::Simd>(
    simd: S,
    c: SleeperConsts<'_>,
    (stride, j0): (usize, usize),
    q: &[f64],
    p: &[f64],
    dq: &mut [f64],
    dp: &mut [f64],
    pad: [&mut [f64]; 2],
    (zb, fb, lb): (&mut [f64], &mut [f64], &mut [f64]),
) {
    if let Some(pc) = c.pairs {
        return sleeper_block_pairs(simd, pc, (stride, j0), (q, p), (dq, dp), pad);
    }
    if let Some(mb) = c.mirror {
        return sleeper_block_mirror(simd, c, mb, (stride, j0), q, p, dq, dp, pad, (zb, fb, lb));
    }
    let w = lanes::<S>();
    let nm = c.nm;
    let nb = c.ballast.len() / nm.max(1);
    let [kp, cp, kb, cb] = c.laws.map(|v| simd.splat_f64s(v));
    let [seat0, seat1] = c.seat;
    // Modal velocities, the sleeper side of the pad forces (`s_r . (k_p q + c_p q')`, even
    // and odd modes in separate accumulators to halve the chains of dependent additions)
    // and the ballast combinations.
    let zero = simd.splat_f64s(0.0);
    let (mut u0, mut u1) = ([zero; 2], [zero; 2]);
    let modes = c
        .two_zw
        .iter()
        .zip(seat0.iter().zip(seat1))
        .zip(q[j0..].chunks(stride).zip(p[j0..].chunks(stride)))
        .zip(dq[j0..].chunks_mut(stride).zip(zb.chunks_exact_mut(w)));
    for (((&zw, (&s0, &s1)), (qk, pk)), (dqk, zbk)) in modes {
        let (qk, pk) = (vload::<S>(qk, 0), vload::<S>(pk, 0));
        let v = simd.mul_add_f64s(simd.splat_f64s(-zw), qk, pk);
        vstore::<S>(dqk, 0, v);
        let zs = simd.mul_add_f64s(kp, qk, simd.mul_f64s(cp, v));
        vstore::<S>(zbk, 0, simd.mul_add_f64s(kb, qk, simd.mul_f64s(cb, v)));
        // Alternating accumulators: each chain of dependent additions advances every other
        // mode.
        u0 = [u0[1], simd.mul_add_f64s(simd.splat_f64s(s0), zs, u0[0])];
        u1 = [u1[1], simd.mul_add_f64s(simd.splat_f64s(s1), zs, u1[0])];
    }
    let [pad0, pad1] = pad;
    let f0 = simd.sub_f64s(vload::<S>(pad0, j0), simd.add_f64s(u0[0], u0[1]));
    let f1 = simd.sub_f64s(vload::<S>(pad1, j0), simd.add_f64s(u1[0], u1[1]));
    vstore::<S>(pad0, j0, f0);
    vstore::<S>(pad1, j0, f1);
    // Ballast point forces `B = C zb`, then their modal loads `C^T B`.
    lane_product(simd, c.ballast_t, nb, zb, fb);
    lane_product(simd, c.ballast, nm, fb, lb);
    // Modal loads: pads push up (+P), ballast holds down (-B).
    let modes =
        c.w2.iter()
            .zip(seat0.iter().zip(seat1))
            .zip(q[j0..].chunks(stride).zip(dp[j0..].chunks_mut(stride)))
            .zip(lb.chunks_exact(w));
    for (((&w2, (&s0, &s1)), (qk, dpk)), lbk) in modes {
        let pads = simd.mul_add_f64s(
            simd.splat_f64s(s0),
            f0,
            simd.mul_f64s(simd.splat_f64s(s1), f1),
        );
        let a = simd.mul_add_f64s(simd.splat_f64s(-w2), vload::<S>(qk, 0), pads);
        vstore::<S>(dpk, 0, simd.sub_f64s(a, vload::<S>(lbk, 0)));
    }
}

impl pulp::WithSimd for SleeperPass<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let SleeperPass {
            ns,
            consts,
            s,
            st,
            fq,
            q,
            p,
            buf,
            fg: [fg0, fg1],
            dq,
            dp,
        } = self;
        let nm = consts.nm;
        let LaneBuffers {
            pad: [pad0, pad1],
            zb,
            fb,
            lb,
            tail,
            tail_pad,
        } = buf;
        let (pad0, pad1) = (&mut pad0[..ns], &mut pad1[..ns]);
        products2(simd, st, ns, fq, [&mut *pad0, &mut *pad1]);
        let w = lanes::<S>();
        let nb = consts.ballast.len() / nm.max(1);
        if w > MAX_LANES {
            // An instruction set wider than the buffers were sized for: grow them (once).
            for (v, n) in [
                (&mut *zb, nm),
                (&mut *fb, nb),
                (&mut *lb, nm),
                (&mut *tail_pad, 2),
            ] {
                v.resize(n * w, 0.0);
            }
            tail.iter_mut().for_each(|v| v.resize(nm * w, 0.0));
        }
        let scratch = (&mut zb[..nm * w], &mut fb[..nb * w], &mut lb[..nm * w]);
        let mut j0 = 0;
        while j0 + w <= ns {
            let pad = [&mut *pad0, &mut *pad1];
            let scratch = (&mut *scratch.0, &mut *scratch.1, &mut *scratch.2);
            sleeper_block(simd, consts, (ns, j0), q, p, dq, dp, pad, scratch);
            j0 += w;
        }
        if j0 < ns {
            // The last sleepers, gathered into one full vector (zero lanes beyond them).
            let n = ns - j0;
            let [tq, tp, tdq, tdp] = tail;
            let (tq, tp, tdq, tdp) = (
                &mut tq[..nm * w],
                &mut tp[..nm * w],
                &mut tdq[..nm * w],
                &mut tdp[..nm * w],
            );
            tq.fill(0.0);
            tp.fill(0.0);
            let tail_pad = &mut tail_pad[..2 * w];
            tail_pad.fill(0.0);
            for k in 0..nm {
                tq[k * w..k * w + n].copy_from_slice(&q[k * ns + j0..(k + 1) * ns]);
                tp[k * w..k * w + n].copy_from_slice(&p[k * ns + j0..(k + 1) * ns]);
            }
            let (tpad0, tpad1) = tail_pad.split_at_mut(w);
            tpad0[..n].copy_from_slice(&pad0[j0..]);
            tpad1[..n].copy_from_slice(&pad1[j0..]);
            sleeper_block(
                simd,
                consts,
                (w, 0),
                tq,
                tp,
                tdq,
                tdp,
                [&mut *tpad0, &mut *tpad1],
                scratch,
            );
            for k in 0..nm {
                dq[k * ns + j0..(k + 1) * ns].copy_from_slice(&tdq[k * w..k * w + n]);
                dp[k * ns + j0..(k + 1) * ns].copy_from_slice(&tdp[k * w..k * w + n]);
            }
            pad0[j0..].copy_from_slice(&tpad0[..n]);
            pad1[j0..].copy_from_slice(&tpad1[..n]);
        }
        let nf = fq[0].len();
        products2(
            simd,
            s,
            nf,
            [&*pad0, &*pad1],
            [&mut fg0[..nf], &mut fg1[..nf]],
        );
    }
}

/// [`sleeper_block`] for modes of mirror parity ([`MirrorBallast`]): the seat values of a
/// symmetric mode are equal and those of an antisymmetric one opposite, so the sleeper side of
/// the pad forces is `U_s + U_a` and `U_s - U_a` (`U` the sums over each parity), a mode's pad
/// load is `s_0 (P_0 + P_1)` or `s_0 (P_0 - P_1)`, and the ballast runs on the split products.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn sleeper_block_mirror<S: pulp::Simd>(
    simd: S,
    c: SleeperConsts<'_>,
    mb: &MirrorBallast,
    (stride, j0): (usize, usize),
    q: &[f64],
    p: &[f64],
    dq: &mut [f64],
    dp: &mut [f64],
    pad: [&mut [f64]; 2],
    (zb, fb, lb): (&mut [f64], &mut [f64], &mut [f64]),
) {
    let w = lanes::<S>();
    let (nm, n_sym) = (c.nm, mb.n_sym);
    let [kp, cp, kb, cb] = c.laws.map(|v| simd.splat_f64s(v));
    let seat = &c.seat[0][..nm];
    let (two_zw, w2) = (&c.two_zw[..nm], &c.w2[..nm]);
    let zero = simd.splat_f64s(0.0);
    // Modal velocities, the ballast combinations and the seat sums of each parity (two
    // alternating chains each, as in `sleeper_block`).
    let (mut us, mut ua) = ([zero; 2], [zero; 2]);
    macro_rules! velocities {
        ($modes:expr, $acc:ident) => {
            for (i, &k) in $modes {
                let o = k * stride + j0;
                let (qk, pk) = (vload::<S>(q, o), vload::<S>(p, o));
                let v = simd.mul_add_f64s(simd.splat_f64s(-two_zw[k]), qk, pk);
                vstore::<S>(dq, o, v);
                let zs = simd.mul_add_f64s(kp, qk, simd.mul_f64s(cp, v));
                vstore::<S>(zb, i * w, simd.mul_add_f64s(kb, qk, simd.mul_f64s(cb, v)));
                $acc = [
                    $acc[1],
                    simd.mul_add_f64s(simd.splat_f64s(seat[k]), zs, $acc[0]),
                ];
            }
        };
    }
    let (sym, anti) = mb.order.split_at(n_sym);
    velocities!(sym.iter().enumerate(), us);
    velocities!(anti.iter().enumerate().map(|(i, k)| (i + n_sym, k)), ua);
    let (us, ua) = (simd.add_f64s(us[0], us[1]), simd.add_f64s(ua[0], ua[1]));
    let [pad0, pad1] = pad;
    let f0 = simd.sub_f64s(vload::<S>(pad0, j0), simd.add_f64s(us, ua));
    let f1 = simd.sub_f64s(vload::<S>(pad1, j0), simd.sub_f64s(us, ua));
    vstore::<S>(pad0, j0, f0);
    vstore::<S>(pad1, j0, f1);
    // Ballast: `U`, `D`, then the modal loads of each parity.
    let (zs, za) = zb[..nm * w].split_at(n_sym * w);
    let (fs, fa) = fb[..(mb.rows_sym + mb.pairs) * w].split_at_mut(mb.rows_sym * w);
    lane_product(simd, &mb.fwd_sym, mb.rows_sym, zs, fs);
    lane_product(simd, &mb.fwd_anti, mb.pairs, za, fa);
    let (ls, la) = lb[..nm * w].split_at_mut(n_sym * w);
    lane_product(simd, &mb.back_sym, n_sym, fs, ls);
    lane_product(simd, &mb.back_anti, nm - n_sym, fa, la);
    // Modal loads: pads push up (+P), ballast holds down (-B).
    let (sum, diff) = (simd.add_f64s(f0, f1), simd.sub_f64s(f0, f1));
    macro_rules! loads {
        ($modes:expr, $f:expr) => {
            for (i, &k) in $modes {
                let o = k * stride + j0;
                let pads = simd.mul_f64s(simd.splat_f64s(seat[k]), $f);
                let a = simd.mul_add_f64s(simd.splat_f64s(-w2[k]), vload::<S>(q, o), pads);
                vstore::<S>(dp, o, simd.sub_f64s(a, vload::<S>(lb, i * w)));
            }
        };
    }
    loads!(sym.iter().enumerate(), sum);
    loads!(anti.iter().enumerate().map(|(i, k)| (i + n_sym, k)), diff);
}

/// The rail mode values at the sleepers, folded onto the first `n_bays` sine harmonics.
///
/// Sleeper `j` sits at `x_j = (j + 1/2) L / N` (`N = n_bays`), so with `theta_j = pi (j + 1/2) / N`
/// the mode values are `W_m sin(m theta_j)`, and `2 N theta_j = (2 j + 1) pi` gives the aliasing
/// identities `sin((m + 2N) theta_j) = -sin(m theta_j)` and `sin((2N - m) theta_j) =
/// sin(m theta_j)`. Every mode therefore samples as `sign_m sin(i_m theta_j)` with
/// `i_m in 1..=N`: `u(x_j) = sum_i S_ji Q_i`, `Q_i = sum_{m: i_m = i} sign_m W_m q_m`, and the
/// modal pad loads are `f_m = sign_m W_m (S^T P)_{i_m}`. With 127 modes on 40 bays this replaces
/// the 40 x 127 products by 40 x 40 ones (the physics is unchanged: an exact identity).
#[derive(Clone, Debug)]
struct SleeperFold {
    /// Folded index `i_m - 1` of each mode (the right-hand side reads it through `runs`).
    #[cfg_attr(not(test), allow(dead_code))]
    index: Vec<usize>,
    /// `sign_m W_m`.
    weight: Vec<f64>,
    /// Number of folded harmonics used (`max i_m`).
    nf: usize,
    /// `S_ji = sin((i + 1) theta_j)`, row-major `[j * nf + i]`.
    s: Vec<f64>,
    /// `S` transposed, `[i * ns + j]`.
    st: Vec<f64>,
    /// The modes as runs of consecutive `m` whose folded index steps by one (up or down), so
    /// that folding and unfolding run over contiguous slices (zero-weight modes left out).
    runs: Vec<FoldRun>,
}

/// Modes `m0..m0 + len` with folded indices `i0, i0 + 1, ...` (or `i0, i0 - 1, ...` when
/// `descending`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct FoldRun {
    m0: usize,
    i0: usize,
    len: usize,
    descending: bool,
}

impl FoldRun {
    /// The folded indices of the run, as a range (iterated backwards when `descending`).
    fn targets(&self) -> std::ops::Range<usize> {
        if self.descending {
            self.i0 + 1 - self.len..self.i0 + 1
        } else {
            self.i0..self.i0 + self.len
        }
    }
}

impl SleeperFold {
    fn new(rail: &crate::track::RailModes, ns: usize) -> Self {
        let n2 = 2 * ns;
        let mut index = Vec::with_capacity(rail.len());
        let mut weight = Vec::with_capacity(rail.len());
        for (k, a) in rail.amplitude.iter().enumerate() {
            let m = k + 1;
            let mut r = m % (2 * n2);
            let mut sign = 1.0;
            if r >= n2 {
                r -= n2;
                sign = -1.0;
            }
            if r > ns {
                r = n2 - r;
            }
            if r == 0 {
                // m a multiple of 2N: the mode vanishes at every sleeper.
                index.push(0);
                weight.push(0.0);
            } else {
                index.push(r - 1);
                weight.push(sign * a);
            }
        }
        let nf = index.iter().map(|i| i + 1).max().unwrap_or(0);
        let mut s = vec![0.0; ns * nf];
        for j in 0..ns {
            let th = std::f64::consts::PI * (j as f64 + 0.5) / ns as f64;
            for i in 0..nf {
                s[j * nf + i] = ((i + 1) as f64 * th).sin();
            }
        }
        let mut st = vec![0.0; ns * nf];
        for j in 0..ns {
            for i in 0..nf {
                st[i * ns + j] = s[j * nf + i];
            }
        }
        let mut runs: Vec<FoldRun> = Vec::new();
        for (m, (&i, &w)) in index.iter().zip(&weight).enumerate() {
            if w == 0.0 {
                continue;
            }
            if let Some(r) = runs.last_mut() {
                if r.m0 + r.len == m {
                    let last = if r.descending {
                        r.i0 - (r.len - 1)
                    } else {
                        r.i0 + r.len - 1
                    };
                    let up = i == last + 1 && (r.len == 1 || !r.descending);
                    let down = i + 1 == last && (r.len == 1 || r.descending);
                    if up || down {
                        r.descending = down;
                        r.len += 1;
                        continue;
                    }
                }
            }
            runs.push(FoldRun {
                m0: m,
                i0: i,
                len: 1,
                descending: false,
            });
        }
        SleeperFold {
            index,
            weight,
            nf,
            s,
            st,
            runs,
        }
    }
}

/// [`crate::track::RailModes::contact_terms`] for the run-time SIMD dispatch.
struct ContactTerms<'a> {
    rail: &'a crate::track::RailModes,
    section: &'a crate::track::RailSection,
    x: f64,
    q: [&'a [f64]; 2],
    out: &'a mut [f64],
}

impl pulp::WithSimd for ContactTerms<'_> {
    type Output = (f64, [f64; 2]);

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        self.rail
            .contact_terms(self.section, self.x, self.q, self.out)
    }
}

/// A contact evaluation: its inputs `(d0, s, g_res)` bitwise, force, compression.
type LastEval = ([u64; 3], f64, f64);

/// The coupled vehicle-track ODE.
pub struct CoupledModel {
    pub(crate) track: Arc<TrackModel>,
    pub(crate) vehicle: Vehicle,
    pub(crate) law: Arc<dyn ContactLaw>,
    pub(crate) irregularity: Option<SampledIrregularity>,
    pub(crate) flat_wheel: usize,
    pub(crate) x0: f64,
    pub(crate) speed: f64,
    pub(crate) x_flat: f64,
    nr: usize,
    ns: usize,
    nm: usize,
    nv: usize,
    rail_w2: Vec<f64>,
    rail_2zw: Vec<f64>,
    sl_2zw: Vec<f64>,
    sl_w2: Vec<f64>,
    /// Squared sleeper mode frequencies and `2 zeta w`, one value per sleeper state (in the
    /// state's layout: each mode's value repeated for every sleeper).
    sl_w2_all: Vec<f64>,
    sl_2zw_all: Vec<f64>,
    /// Flattened sleeper shapes: seats `[r * nm + k]`, ballast `[b * nm + k]`.
    seat: Vec<f64>,
    ballast: Vec<f64>,
    /// `ballast` transposed, `[k * nb + b]`.
    ballast_t: Vec<f64>,
    /// The split ballast products when the modes have a mirror parity (the fused path).
    mirror: Option<MirrorBallast>,
    /// The sleepers' pair coordinates when they apply (linear supports and the track's
    /// [`crate::track::SleeperBlocks`]), and whether the state holds them (`sleeper_pairs`;
    /// otherwise the sleeper slots hold the modal `q`, `p`).
    pairs: Option<PairConsts>,
    sleeper_pairs: bool,
    n_ballast: usize,
    // Work vectors.
    phi_c: Vec<f64>,
    /// Folded rail-at-sleeper map (see [`SleeperFold`]).
    fold: SleeperFold,
    /// Both support laws linear: the fused right-hand side applies.
    linear_supports: bool,
    /// The instruction set of the vectorised kernels (detected once).
    arch: pulp::Arch,
    /// Work vectors of the fused path: folded rail coordinates `[rail][i]`, their transposed
    /// products, and the sleeper-lane arrays.
    fq: Vec<f64>,
    fg: Vec<f64>,
    lanes: LaneBuffers,
    /// One sleeper's coordinates, velocities and loads (the point-wise path).
    one_sleeper: [Vec<f64>; 3],
    /// Evaluation context (stepping or sampling, see [`ContactLaw::set_context`]).
    context: usize,
    /// Last series-contact solution per context and wheel (predictor of the next one).
    memo: [[SeriesMemo; 2]; 2],
    /// Last contact evaluation per context and wheel: inputs `(d0, s, g_res)` bitwise, force,
    /// compression.
    last: [[Option<LastEval>; 2]; 2],
    /// Linear contact `k_ref delta` in place of the law (static solve only).
    static_k_ref: Option<f64>,
}

impl CoupledModel {
    /// Assembles the model; `x0` is the contact position at `t = 0`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        track: Arc<TrackModel>,
        vehicle: Vehicle,
        law: Arc<dyn ContactLaw>,
        irregularity: Option<SampledIrregularity>,
        flat_wheel: usize,
        x0: f64,
        speed: f64,
        x_flat: f64,
    ) -> Result<Self> {
        if flat_wheel > 1 {
            return Err(Error::invalid(
                "flat_wheel",
                flat_wheel,
                "0 (left) or 1 (right)",
            ));
        }
        let nr = track.rail.len();
        let ns = track.n_sleepers();
        let nm = track.sleeper.len();
        let nv = vehicle.dof();
        let rail_w2: Vec<f64> = (0..2 * nr)
            .map(|i| track.rail.omega[i % nr].powi(2))
            .collect();
        let rail_2zw: Vec<f64> = (0..2 * nr)
            .map(|i| 2.0 * track.rail.damping_ratio * track.rail.omega[i % nr])
            .collect();
        let sl = &track.sleeper;
        let sl_w2: Vec<f64> = sl.omega.iter().map(|w| w * w).collect();
        let sl_2zw: Vec<f64> = sl
            .omega
            .iter()
            .zip(&sl.damping_ratio)
            .map(|(w, z)| 2.0 * z * w)
            .collect();
        let seat: Vec<f64> = sl.seat[0]
            .iter()
            .chain(sl.seat[1].iter())
            .copied()
            .collect();
        let ballast: Vec<f64> = sl.ballast.iter().flatten().copied().collect();
        let n_ballast = sl.ballast.len();
        let ballast_t: Vec<f64> = (0..nm)
            .flat_map(|k| sl.ballast.iter().map(move |b| b[k]))
            .collect();
        let mirror = sl
            .parity
            .as_ref()
            .and_then(|sign| MirrorBallast::new(&sl.ballast, sign));
        let fold = SleeperFold::new(&track.rail, ns);
        let linear_supports = track.params.railpad.is_linear() && track.params.ballast.is_linear();
        let pad = track.params.railpad;
        // The track's blocks need linear ballast, and the pair kernel linear pads.
        let pairs = track
            .pair_blocks()
            .map(|b| PairConsts::new(b, pad.stiffness, pad.damping));
        let sleeper_pairs = pairs.is_some();
        Ok(CoupledModel {
            track,
            vehicle,
            law,
            irregularity,
            flat_wheel,
            x0,
            speed,
            x_flat,
            nr,
            ns,
            nm,
            nv,
            rail_w2,
            rail_2zw,
            sl_w2_all: sl_w2
                .iter()
                .flat_map(|&v| std::iter::repeat_n(v, ns))
                .collect(),
            sl_2zw_all: sl_2zw
                .iter()
                .flat_map(|&v| std::iter::repeat_n(v, ns))
                .collect(),
            sl_2zw,
            sl_w2,
            seat,
            ballast,
            ballast_t,
            mirror,
            pairs,
            sleeper_pairs,
            n_ballast,
            phi_c: vec![0.0; nr],
            fold,
            linear_supports,
            arch: crate::simd::arch(),
            fq: vec![0.0; 2 * ns],
            fg: vec![0.0; 2 * ns],
            lanes: LaneBuffers::new(ns, nm, n_ballast),
            one_sleeper: [vec![0.0; nm], vec![0.0; nm], vec![0.0; nm]],
            context: CONTEXT_STEP,
            memo: [[SeriesMemo::default(); 2]; 2],
            last: [[None; 2]; 2],
            static_k_ref: None,
        })
    }

    fn offsets(&self) -> (usize, usize, usize, usize, usize, usize) {
        let (nr2, s) = (2 * self.nr, self.ns * self.nm);
        (
            0,
            nr2,
            2 * nr2,
            2 * nr2 + s,
            2 * nr2 + 2 * s,
            2 * nr2 + 2 * s + self.nv,
        )
    }

    /// Contact position at time `t`.
    pub fn contact_position(&self, t: f64) -> f64 {
        self.x0 + self.speed * t
    }

    /// Flat position `s` at time `t`.
    pub fn flat_position(&self, t: f64) -> f64 {
        self.x_flat - self.contact_position(t)
    }

    /// Contact quantities of both wheels for state `y` at time `t` (updates the shape buffer).
    pub fn contact(&mut self, t: f64, y: &[f64]) -> [ContactPoint; 2] {
        let (_, _, _, _, vw, _) = self.offsets();
        let xc = self.contact_position(t);
        let (q0, q1) = y[..2 * self.nr].split_at(self.nr);
        let (g_res, w_rail) = self.arch.dispatch(ContactTerms {
            rail: &self.track.rail,
            section: &self.track.params.rail,
            x: xc,
            q: [q0, q1],
            out: &mut self.phi_c,
        });
        let s = self.x_flat - xc;
        let mut out = [ContactPoint::default(); 2];
        for (r, o) in out.iter_mut().enumerate() {
            let wr = w_rail[r];
            let mut ww = 0.0;
            for j in 0..self.nv {
                ww += self.vehicle.wheel_map[(r, j)] * y[vw + j];
            }
            let (irr, s_r) = match (&self.irregularity, r == self.flat_wheel) {
                (Some(ir), true) => (ir.eval(s), s),
                _ => (0.0, f64::INFINITY),
            };
            let d0 = ww - wr - irr;
            let (force, delta) = match self.static_k_ref {
                Some(k) => (k * d0 / (1.0 + k * g_res), d0 / (1.0 + k * g_res)),
                None => {
                    // The same inputs recur (the FSAL stage is the accepted state the run
                    // records): reuse the last result rather than solve again (exact).
                    let key = [d0.to_bits(), s_r.to_bits(), g_res.to_bits()];
                    match self.last[self.context][r] {
                        Some((k, f, d)) if k == key => (f, d),
                        _ => {
                            let (f, d) = series_contact(
                                self.law.as_ref(),
                                d0,
                                s_r,
                                g_res,
                                &mut self.memo[self.context][r],
                            );
                            self.last[self.context][r] = Some((key, f, d));
                            (f, d)
                        }
                    }
                }
            };
            *o = ContactPoint {
                force,
                approach: delta,
                wheel: ww,
                // The modal deflection plus the quasi-static one of the truncated modes.
                rail: wr + g_res * force,
                irregularity: irr,
            };
        }
        out
    }

    /// [`Self::contact`] for a recorded output sample: evaluated in the sampling context, so
    /// that the warm starts of the stepping (contact law and series predictor) are untouched.
    pub fn sample_contact(&mut self, t: f64, y: &[f64]) -> [ContactPoint; 2] {
        self.context = CONTEXT_SAMPLE;
        self.law.set_context(CONTEXT_SAMPLE);
        let c = self.contact(t, y);
        self.law.set_context(CONTEXT_STEP);
        self.context = CONTEXT_STEP;
        c
    }

    /// Highest kept angular frequency (rad/s).
    pub fn max_omega(&self) -> f64 {
        let r = self.track.rail.omega.iter().cloned().fold(0.0, f64::max);
        let s = self.track.sleeper.omega.iter().cloned().fold(0.0, f64::max);
        r.max(s)
    }

    /// Absolute tolerances per state component for a displacement tolerance `atol` (m):
    /// modal coordinates are scaled by their mode amplitude, velocity-like components by
    /// `max(w, 2 pi 100 Hz)`; sleeper pair coordinates, scaled to the seat displacement, take
    /// `atol` itself.
    pub fn atol_vector(&self, atol: f64) -> Vec<f64> {
        let (_, rp, sq, sp, vw, vv) = self.offsets();
        let n = self.dim();
        let mut a = vec![atol; n];
        let w_floor = 2.0 * std::f64::consts::PI * 100.0;
        let sl = &self.track.sleeper;
        let sl_amp = sl.seat_amplitude();
        for i in 0..2 * self.nr {
            let m = i % self.nr;
            let aq = atol / self.track.rail.amplitude[m];
            a[i] = aq;
            a[rp + i] = aq * self.track.rail.omega[m].max(w_floor);
        }
        for j in 0..self.ns {
            for k in 0..self.nm {
                if self.sleeper_pairs {
                    // Pair coordinates are scaled to the seat displacement (both of them).
                    a[sq + k * self.ns + j] = atol;
                    a[sp + k * self.ns + j] = atol;
                    continue;
                }
                let aq = atol / sl_amp[k];
                a[sq + k * self.ns + j] = aq;
                a[sp + k * self.ns + j] = aq * sl.omega[k].max(w_floor);
            }
        }
        for i in 0..self.nv {
            a[vw + i] = atol;
            a[vv + i] = atol * w_floor;
        }
        a
    }

    // ---- static equilibrium -------------------------------------------------------------

    fn static_len(&self) -> usize {
        2 * self.nr + self.ns * self.nm + self.nv
    }

    fn x_to_y(&self, x: &[f64], y: &mut [f64]) {
        let (_, rp, sq, sp, vw, vv) = self.offsets();
        let (nr2, s) = (2 * self.nr, self.ns * self.nm);
        for i in 0..nr2 {
            y[i] = x[i];
            // p = 2 zeta w q makes q' = 0: no damper sees a velocity.
            y[rp + i] = self.rail_2zw[i] * x[i];
        }
        for i in 0..s {
            y[sq + i] = x[nr2 + i];
            y[sp + i] = self.sl_2zw[i / self.ns] * x[nr2 + i];
        }
        for i in 0..self.nv {
            y[vw + i] = x[nr2 + s + i];
            y[vv + i] = 0.0;
        }
    }

    fn static_residual(&mut self, t: f64, x: &[f64], y: &mut [f64], dy: &mut [f64], r: &mut [f64]) {
        let (_, rp, _, sp, _, vv) = self.offsets();
        let (nr2, s) = (2 * self.nr, self.ns * self.nm);
        self.x_to_y(x, y);
        self.rhs(t, y, dy);
        r[..nr2].copy_from_slice(&dy[rp..rp + nr2]);
        r[nr2..nr2 + s].copy_from_slice(&dy[sp..sp + s]);
        r[nr2 + s..].copy_from_slice(&dy[vv..vv + self.nv]);
    }

    fn jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        r0: &[f64],
        y: &mut [f64],
        dy: &mut [f64],
    ) -> DMatrix<f64> {
        let n = x.len();
        let mut jac = DMatrix::<f64>::zeros(n, n);
        let mut xp = x.to_vec();
        let mut rp = vec![0.0; n];
        for j in 0..n {
            let h = 1e-7 * x[j].abs().max(1e-6);
            xp[j] = x[j] + h;
            self.static_residual(t, &xp, y, dy, &mut rp);
            for i in 0..n {
                jac[(i, j)] = (rp[i] - r0[i]) / h;
            }
            xp[j] = x[j];
        }
        jac
    }

    /// Static equilibrium at time `t` (contact position `x_c(t)`): the full state with all
    /// velocities zero.
    ///
    /// The track and the vehicle are linear and meet only at the two contacts, so the track is
    /// condensed to its 2x2 static flexibility `G` at the contact points (from the factorised
    /// static track), and the vehicle with the contacts is solved for the two compressions:
    /// with a reference contact spring `k_ref`, `F = k_ref delta + N(delta)`, the linear
    /// system `[K B^T; -k_ref B  I + k_ref G] [w; F] = [f; N - k_ref r]` gives `delta` affine in
    /// `N`, and a 2x2 Newton iteration settles `delta = delta_lin + H N(delta)`. Nonlinear
    /// supports then get full Newton iterations from that start.
    pub fn static_state(&mut self, t: f64) -> Result<Vec<f64>> {
        // Solved and checked in modal coordinates, then changed to pairs if the state has them.
        let pairs = std::mem::replace(&mut self.sleeper_pairs, false);
        let r = self.static_state_modal(t);
        self.sleeper_pairs = pairs;
        let mut y = r?;
        if pairs {
            self.sleepers_to_pairs(&mut y);
        }
        Ok(y)
    }

    /// Deepest drop of the wheel centre over the flat (m; 0 for a perfect wheel).
    pub fn irregularity_depth(&self) -> f64 {
        self.irregularity.as_ref().map_or(0.0, |i| i.depth())
    }

    /// Whether the state's sleeper slots hold pair coordinates ([`crate::track::SleeperBlocks`])
    /// rather than the modal `q`, `p`.
    pub fn sleeper_pairs(&self) -> bool {
        self.sleeper_pairs
    }

    /// Changes the sleeper part of a state (or of a derivative: the map is linear) from modal
    /// to pair coordinates, in place (nothing without pairs).
    pub fn sleepers_to_pairs(&self, y: &mut [f64]) {
        self.map_sleepers(y, false);
    }

    /// Changes the sleeper part of a state (or of a derivative) from pair to modal coordinates,
    /// in place (nothing without pairs).
    pub fn sleepers_to_modal(&self, y: &mut [f64]) {
        self.map_sleepers(y, true);
    }

    fn map_sleepers(&self, y: &mut [f64], to_modal: bool) {
        let Some(b) = self.track.pair_blocks() else {
            return;
        };
        let (_, _, sq, sp, _, _) = self.offsets();
        let (ns, nm) = (self.ns, self.nm);
        let (mut x0, mut x1, mut z0, mut z1) =
            (vec![0.0; nm], vec![0.0; nm], vec![0.0; nm], vec![0.0; nm]);
        for j in 0..ns {
            for k in 0..nm {
                x0[k] = y[sq + k * ns + j];
                x1[k] = y[sp + k * ns + j];
            }
            if to_modal {
                b.to_modal(&x0, &x1, &mut z0, &mut z1);
            } else {
                b.to_pairs(&x0, &x1, &mut z0, &mut z1);
            }
            for k in 0..nm {
                y[sq + k * ns + j] = z0[k];
                y[sp + k * ns + j] = z1[k];
            }
        }
    }

    fn static_state_modal(&mut self, t: f64) -> Result<Vec<f64>> {
        let n = self.static_len();
        let dim = self.dim();
        let (mut y, mut dy) = (vec![0.0; dim], vec![0.0; dim]);
        let (nr2, s) = (2 * self.nr, self.ns * self.nm);
        let nv = self.nv;
        let (_, f_rigid) = self.vehicle.static_on_rigid_rails()?;
        let f_guess = 0.5 * (f_rigid[0] + f_rigid[1]).max(1.0);
        let xc = self.contact_position(t);
        let s_flat = self.x_flat - xc;
        let mut s_r = [f64::INFINITY; 2];
        let mut irr = [0.0; 2];
        if let Some(ir) = &self.irregularity {
            s_r[self.flat_wheel] = s_flat;
            irr[self.flat_wheel] = ir.eval(s_flat);
        }
        let d_guess = self.law.approach(f_guess, f64::INFINITY);
        let k_ref = (1.5 * f_guess / d_guess.max(1e-9)).clamp(1e6, 1e12);
        self.track.rail.shapes_at(xc, &mut self.phi_c);
        let phi_c = self.phi_c.clone();
        let nr = self.nr;
        let rail_at = |q: &[f64], r: usize| -> f64 {
            phi_c
                .iter()
                .zip(&q[r * nr..(r + 1) * nr])
                .map(|(a, b)| a * b)
                .sum()
        };
        // Residual flexibility of the truncated rail modes under each wheel (its own rail only).
        let g_res = self
            .track
            .rail
            .residual_flexibility(&self.track.params.rail, xc, &phi_c);
        let mut gmat = [[0.0; 2]; 2];
        for c in 0..2 {
            let mut f = [0.0; 2];
            f[c] = 1.0;
            let (q, _) = self.track.static_response(&phi_c, f)?;
            for (r, row) in gmat.iter_mut().enumerate() {
                row[c] = rail_at(&q, r) + if r == c { g_res } else { 0.0 };
            }
        }
        let veh = &self.vehicle;
        let mut a = DMatrix::<f64>::zeros(nv + 2, nv + 2);
        for i in 0..nv {
            for j in 0..nv {
                a[(i, j)] = veh.stiffness[(i, j)];
            }
            for r in 0..2 {
                a[(i, nv + r)] = veh.wheel_map[(r, i)];
                a[(nv + r, i)] = -k_ref * veh.wheel_map[(r, i)];
            }
        }
        for r in 0..2 {
            for c in 0..2 {
                a[(nv + r, nv + c)] = k_ref * gmat[r][c] + if r == c { 1.0 } else { 0.0 };
            }
        }
        let singular = || Error::Integration {
            time: t,
            detail: "the static problem of the track and vehicle is singular (is the vehicle \
                     held by its suspension?)"
                .into(),
        };
        let lu = a.lu();
        let wheel_map = veh.wheel_map.clone();
        let force = veh.force.clone();
        // delta and (w, F) for a given N.
        let solve_lin = |nn: [f64; 2]| -> Result<(DVector<f64>, [f64; 2])> {
            let mut rhs = DVector::<f64>::zeros(nv + 2);
            for i in 0..nv {
                rhs[i] = force[i];
            }
            for r in 0..2 {
                rhs[nv + r] = nn[r] - k_ref * irr[r];
            }
            let sol = lu.solve(&rhs).ok_or_else(singular)?;
            let mut d = [0.0; 2];
            for r in 0..2 {
                let mut ww = 0.0;
                for i in 0..nv {
                    ww += wheel_map[(r, i)] * sol[i];
                }
                d[r] = ww - gmat[r][0] * sol[nv] - gmat[r][1] * sol[nv + 1] - irr[r];
            }
            Ok((sol, d))
        };
        let (_, d_lin) = solve_lin([0.0, 0.0])?;
        let (_, d_e0) = solve_lin([1.0, 0.0])?;
        let (_, d_e1) = solve_lin([0.0, 1.0])?;
        let hm = [
            [d_e0[0] - d_lin[0], d_e1[0] - d_lin[0]],
            [d_e0[1] - d_lin[1], d_e1[1] - d_lin[1]],
        ];
        let law = self.law.clone();
        let nfun = |r: usize, d: f64| law.force(d, s_r[r]) - k_ref * d;
        let mut d = d_lin;
        let mut converged = false;
        let mut last = f64::INFINITY;
        for _ in 0..100 {
            let nvv = [nfun(0, d[0]), nfun(1, d[1])];
            let phi = [
                d[0] - d_lin[0] - hm[0][0] * nvv[0] - hm[0][1] * nvv[1],
                d[1] - d_lin[1] - hm[1][0] * nvv[0] - hm[1][1] * nvv[1],
            ];
            let mut dn = [0.0; 2];
            for r in 0..2 {
                let h = 1e-7 * d[r].abs().max(1e-9);
                dn[r] = (nfun(r, d[r] + h) - nfun(r, d[r] - h)) / (2.0 * h);
            }
            let j = [
                [1.0 - hm[0][0] * dn[0], -hm[0][1] * dn[1]],
                [-hm[1][0] * dn[0], 1.0 - hm[1][1] * dn[1]],
            ];
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            if det == 0.0 || !det.is_finite() {
                break;
            }
            let step = [
                (j[1][1] * phi[0] - j[0][1] * phi[1]) / det,
                (-j[1][0] * phi[0] + j[0][0] * phi[1]) / det,
            ];
            d = [d[0] - step[0], d[1] - step[1]];
            last = step[0].abs().max(step[1].abs());
            if last <= 1e-16 + 1e-13 * d[0].abs().max(d[1].abs()) {
                converged = true;
                break;
            }
        }
        if !converged || d[0] <= 0.0 || d[1] <= 0.0 {
            return Err(Error::NotConverged {
                solver: "static contact equilibrium".into(),
                iterations: 100,
                residual: last,
                tol: 1e-13,
            });
        }
        let (sol, _) = solve_lin([nfun(0, d[0]), nfun(1, d[1])])?;
        let forces = [sol[nv], sol[nv + 1]];
        let (q, qsl) = self.track.static_response(&phi_c, forces)?;
        let mut x = Vec::with_capacity(n);
        x.extend_from_slice(&q);
        // The track's static sleeper coordinates are sleeper-major: to the state's layout.
        let (ns, nm) = (self.ns, self.nm);
        x.extend((0..nm * ns).map(|i| qsl[(i % ns) * nm + i / ns]));
        x.extend(sol.iter().take(nv));
        // Verify against the equations of motion themselves (same code as the time loop).
        let mut r = vec![0.0; n];
        self.static_residual(t, &x, &mut y, &mut dy, &mut r);
        let linear = self.track.params.railpad.is_linear() && self.track.params.ballast.is_linear();
        let scale_modal = (0..nr2)
            .map(|i| (self.rail_w2[i] * x[i]).abs())
            .fold(0.0f64, f64::max);
        let res_modal = r[..nr2 + s].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let res_veh = r[nr2 + s..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let g_scale = self
            .vehicle
            .minv_f
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(1.0);
        if res_modal <= 1e-7 * scale_modal && res_veh <= 1e-7 * g_scale {
            self.x_to_y(&x, &mut y);
            return Ok(y);
        }
        if linear {
            return Err(Error::NotConverged {
                solver: "static equilibrium check".into(),
                iterations: 1,
                residual: res_modal / scale_modal.max(1e-300),
                tol: 1e-7,
            });
        }
        // Nonlinear supports: full Newton from the linear solution.
        for it in 0..40 {
            self.static_residual(t, &x, &mut y, &mut dy, &mut r);
            let jac = self.jacobian(t, &x, &r.clone(), &mut y, &mut dy);
            let step = jac
                .lu()
                .solve(&DVector::from_column_slice(&r))
                .ok_or_else(singular)?;
            for i in 0..n {
                x[i] -= step[i];
            }
            let smax = step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let xmax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if smax <= 1e-10 * xmax {
                self.x_to_y(&x, &mut y);
                return Ok(y);
            }
            if it == 39 {
                return Err(Error::NotConverged {
                    solver: "static equilibrium with nonlinear supports".into(),
                    iterations: 40,
                    residual: smax / xmax.max(1e-300),
                    tol: 1e-10,
                });
            }
        }
        unreachable!("loop returns")
    }
    /// Railpad and ballast forces point by point (any force law), the modal velocities read
    /// from the `q'` blocks of `dy` (written before).
    fn supports_pointwise(&mut self, y: &[f64], dy: &mut [f64]) {
        let (_, rp, sq, sp, _, _) = self.offsets();
        let (nr, nm, ns) = (self.nr, self.nm, self.ns);
        let pad = self.track.params.railpad;
        let bp = self.track.ballast_point;
        let (qd_rail, rest) = dy.split_at_mut(rp);
        let (rail_dp, sleepers) = rest.split_at_mut(sq - rp);
        let (qd_sl, sl_dp) = sleepers.split_at_mut(sp - sq);
        // One sleeper's modal coordinates, velocities and loads, gathered from the state's
        // mode-major layout (work vectors of the model: nothing is allocated here).
        let [qs, qds, acc] = &mut self.one_sleeper;
        for j in 0..ns {
            let phi = &self.track.rail_at_sleepers[j * nr..(j + 1) * nr];
            for k in 0..nm {
                qs[k] = y[sq + k * ns + j];
                qds[k] = qd_sl[k * ns + j];
            }
            acc.fill(0.0);
            for r in 0..2 {
                let (ur, vr) = dot2(
                    phi,
                    &y[r * nr..(r + 1) * nr],
                    &qd_rail[r * nr..(r + 1) * nr],
                );
                let seat = &self.seat[r * nm..(r + 1) * nm];
                let (us, vs) = dot2(seat, qs, qds);
                let p = pad.force(ur - us, vr - vs);
                axpy(-p, phi, &mut rail_dp[r * nr..(r + 1) * nr]);
                axpy(p, seat, acc);
            }
            for b in 0..self.n_ballast {
                let psi = &self.ballast[b * nm..(b + 1) * nm];
                let (ub, vb) = dot2(psi, qs, qds);
                let f = bp.force(ub, vb);
                axpy(-f, psi, acc);
            }
            for k in 0..nm {
                sl_dp[k * ns + j] += acc[k];
            }
        }
    }

    /// The sleepers' right-hand side and the pads' loads on the rails for linear laws: the
    /// sleeper modal terms with an exact rewrite of [`Self::supports_pointwise`] (`P = k_p (u_r -
    /// u_s) + c_p (v_r - v_s)` is a linear functional of `z = k_p q + c_p q'`, one product per
    /// point instead of two), the rail side on the folded harmonics; the rail's modal
    /// velocities read from the `q'` block of `dy` (written before).
    fn supports_linear(&mut self, y: &[f64], dy: &mut [f64]) {
        let (_, rp, sq, sp, _, _) = self.offsets();
        let (nr, nm, ns) = (self.nr, self.nm, self.ns);
        let (qd_rail, rest) = dy.split_at_mut(rp);
        let (rail_dp, sleepers) = rest.split_at_mut(sq - rp);
        let (dq, dp) = sleepers[..sp - sq + ns * nm].split_at_mut(sp - sq);
        let pad = self.track.params.railpad;
        let bp = self.track.ballast_point;
        let (kp, cp, kb, cb) = (pad.stiffness, pad.damping, bp.stiffness, bp.damping);
        let fold = &self.fold;
        let nf = fold.nf;
        // Folded combined rail coordinates.
        self.fq.fill(0.0);
        for r in 0..2 {
            let fq = &mut self.fq[r * nf..(r + 1) * nf];
            let q = &y[r * nr..(r + 1) * nr];
            let qd = &qd_rail[r * nr..(r + 1) * nr];
            for run in &fold.runs {
                let m = run.m0..run.m0 + run.len;
                let dst = &mut fq[run.targets()];
                let n = dst.len();
                let (w, a, b) = (&fold.weight[m.clone()], &q[m.clone()], &qd[m]);
                let (w, a, b) = (&w[..n], &a[..n], &b[..n]);
                // Indexed loops over slices of one length: both directions vectorise.
                if run.descending {
                    for t in 0..n {
                        dst[n - 1 - t] += w[t] * (kp * a[t] + cp * b[t]);
                    }
                } else {
                    for t in 0..n {
                        dst[t] += w[t] * (kp * a[t] + cp * b[t]);
                    }
                }
            }
        }
        let (fq0, fq1) = self.fq[..2 * nf].split_at(nf);
        let (fg0, fg1) = self.fg[..2 * nf].split_at_mut(nf);
        let (seat0, seat1) = self.seat.split_at(nm);
        self.arch.dispatch(SleeperPass {
            ns,
            consts: SleeperConsts {
                nm,
                laws: [kp, cp, kb, cb],
                two_zw: &self.sl_2zw,
                w2: &self.sl_w2,
                seat: [seat0, seat1],
                ballast: &self.ballast,
                ballast_t: &self.ballast_t,
                mirror: self.mirror.as_ref(),
                pairs: if self.sleeper_pairs {
                    self.pairs.as_ref()
                } else {
                    None
                },
            },
            s: &fold.s,
            st: &fold.st,
            fq: [fq0, fq1],
            q: &y[sq..sq + ns * nm],
            p: &y[sp..sp + ns * nm],
            buf: &mut self.lanes,
            fg: [fg0, fg1],
            dq,
            dp,
        });
        // Unfold the pad loads onto the rail modes: f_m = -sign_m W_m (S^T P)_{i_m}.
        for r in 0..2 {
            let fg = &self.fg[r * nf..(r + 1) * nf];
            let out = &mut rail_dp[r * nr..(r + 1) * nr];
            for run in &fold.runs {
                let m = run.m0..run.m0 + run.len;
                let src = &fg[run.targets()];
                let n = src.len();
                let (dst, w) = (&mut out[m.clone()], &fold.weight[m]);
                let (dst, w) = (&mut dst[..n], &w[..n]);
                if run.descending {
                    for t in 0..n {
                        dst[t] -= w[t] * src[n - 1 - t];
                    }
                } else {
                    for t in 0..n {
                        dst[t] -= w[t] * src[t];
                    }
                }
            }
        }
    }
}

impl OdeSystem for CoupledModel {
    fn dim(&self) -> usize {
        4 * self.nr + 2 * self.ns * self.nm + 2 * self.nv
    }

    /// The recorded samples ([`CoupledModel::contact`]) read the rail modal displacements and
    /// the vehicle displacements only.
    fn observed_components(&self) -> Vec<std::ops::Range<usize>> {
        let (_, rp, _, _, vw, vv) = self.offsets();
        vec![0..rp, vw..vv]
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (_, rp, sq, sp, vw, vv) = self.offsets();
        let (nr, nm, nr2) = (self.nr, self.nm, 2 * self.nr);
        // Modal velocities and the undamped modal restoring terms.
        let nsm = self.ns * nm;
        {
            let (dq, rest) = dy.split_at_mut(rp);
            modal_terms(
                self.arch,
                &y[..nr2],
                &y[rp..rp + nr2],
                &self.rail_2zw,
                &self.rail_w2,
                dq,
                &mut rest[..nr2],
            );
        }
        if self.linear_supports {
            self.supports_linear(y, dy);
        } else {
            let (dq, dp) = dy[sq..sp + nsm].split_at_mut(nsm);
            modal_terms(
                self.arch,
                &y[sq..sq + nsm],
                &y[sp..sp + nsm],
                &self.sl_2zw_all,
                &self.sl_w2_all,
                dq,
                dp,
            );
            self.supports_pointwise(y, dy);
        }
        let cp = self.contact(t, y);
        let forces = [cp[0].force, cp[1].force];
        for (r, f) in forces.iter().enumerate() {
            axpy(*f, &self.phi_c, &mut dy[rp + r * nr..rp + (r + 1) * nr]);
        }
        let nv = self.nv;
        let veh = &self.vehicle;
        for i in 0..nv {
            let mut a = veh.minv_f[i];
            for j in 0..nv {
                a -= veh.minv_d[i * nv + j] * y[vv + j] + veh.minv_k[i * nv + j] * y[vw + j];
            }
            a -= veh.minv_bt[i * 2] * forces[0] + veh.minv_bt[i * 2 + 1] * forces[1];
            dy[vw + i] = y[vv + i];
            dy[vv + i] = a;
        }
    }
}

#[cfg(test)]
mod fused_tests {
    use super::*;
    use crate::model::contact::{combined_modulus, hertz_constant, Hertz};
    use crate::track::TrackParams;
    use crate::vehicle::VehicleParams;

    fn model(params: &TrackParams) -> CoupledModel {
        let track = Arc::new(TrackModel::new(params).expect("track"));
        let es = combined_modulus(210e9, 0.3, 210e9, 0.3).expect("E*");
        let law: Arc<dyn ContactLaw> =
            Arc::new(Hertz::new(hertz_constant(0.5, 0.3, es).expect("kh")).expect("law"));
        let veh = VehicleParams::default().build().expect("veh");
        let x0 = 0.5 * params.length() + 0.1;
        CoupledModel::new(track, veh, law, None, 0, x0, 10.0, x0 + 0.2).expect("model")
    }

    /// The folded map reproduces the rail mode values at the sleepers, and the fused linear
    /// right-hand side equals the point-by-point one on an arbitrary state; with more modes than
    /// twice the bays (every aliasing branch) and fewer modes than bays, with the ballast
    /// products split by the modes' parity (an odd number of ballast points, rigid sleepers)
    /// and without (a single ballast point).
    #[test]
    fn fused_supports_equal_pointwise() {
        let mut short = TrackParams::case_a();
        short.n_bays = 8;
        let mut coarse = TrackParams::case_b();
        coarse.rail_max_frequency = 300.0;
        // 23 sleepers: full vectors of sleepers and a gathered last block at every width.
        let mut odd = TrackParams::case_a();
        odd.n_bays = 23;
        let mut seven = TrackParams::case_a();
        seven.ballast_points = 7;
        let mut rigid = TrackParams::case_b();
        rigid.sleeper.model = crate::track::SleeperModel::Rigid;
        let mut single = TrackParams::case_a();
        single.ballast_points = 1;
        single.sleeper.static_correction = false;
        let cases = [
            (TrackParams::case_a(), true),
            (short, true),
            (coarse, true),
            (odd, true),
            (seven, true),
            (rigid, true),
            (single, false),
        ];
        for (p, split) in cases {
            let mut m = model(&p);
            assert_eq!(m.mirror.is_some(), split, "split ballast products");
            let (nr, ns, nf) = (m.nr, m.ns, m.fold.nf);
            for j in 0..ns {
                for k in 0..nr {
                    let v = m.fold.weight[k] * m.fold.s[j * nf + m.fold.index[k]];
                    let e = m.track.rail_at_sleepers[j * nr + k];
                    assert!((v - e).abs() < 1e-12 * m.track.rail.amplitude[k], "{j} {k}");
                }
            }
            // The runs cover every mode of nonzero weight once, with its folded index.
            let mut covered = vec![false; nr];
            for run in &m.fold.runs {
                for t in 0..run.len {
                    let k = run.m0 + t;
                    let i = if run.descending {
                        run.i0 - t
                    } else {
                        run.i0 + t
                    };
                    assert_eq!(m.fold.index[k], i, "mode {k}");
                    assert!(!covered[k], "mode {k} twice");
                    covered[k] = true;
                }
            }
            for k in 0..nr {
                assert_eq!(covered[k], m.fold.weight[k] != 0.0, "mode {k}");
            }
            assert!(m.fold.runs.len() < nr, "runs of one mode each");
            let n = m.dim();
            // Deterministic pseudo-random state scaled like a loaded track.
            let mut seed = 12345u64;
            let y: Vec<f64> = (0..n)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e-3
                })
                .collect();
            // Pair coordinates wherever the ballast products split (not on one point).
            assert_eq!(m.sleeper_pairs(), split, "pair coordinates");
            let pairs = m.sleeper_pairs;
            let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            m.sleeper_pairs = false;
            m.rhs(0.001, &y, &mut a);
            m.linear_supports = false;
            m.rhs(0.001, &y, &mut b);
            let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            let close = |x: &[f64], tol: f64, what: &str| {
                for i in 0..n {
                    let (xi, bi) = (x[i], b[i]);
                    assert!((xi - bi).abs() <= tol * scale, "{what}, {i}: {xi} {bi}");
                }
            };
            close(&a, 1e-11, "fused");
            // The same state in pair coordinates: the same derivative after the change back.
            let mut yp = y.clone();
            m.sleepers_to_pairs(&mut yp);
            m.linear_supports = true;
            m.sleeper_pairs = pairs;
            m.rhs(0.001, &yp, &mut c);
            m.sleepers_to_modal(&mut c);
            // The round trip through the pairs multiplies rounding by the transform's
            // conditioning: |T| |M| |T^-1| |y| <= kappa(T) |A| |y|, summed over rows of 2 n_p
            // terms in three products (n_p pairs of a parity). The bound, not a chosen number.
            if let Some(bl) = m.track.pair_blocks().filter(|_| pairs) {
                let ymax = y.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                let terms = 3.0 * 2.0 * bl.len() as f64;
                let tol = terms * f64::EPSILON * bl.rounding_gain() * ymax / scale;
                assert!(
                    tol < 1e-6,
                    "pair transform conditioning {:.3e}",
                    bl.condition()
                );
                close(&c, tol, "pairs");
            }
        }
    }

    /// The right-hand side has the same bits on every instruction set the dispatch can pick
    /// (scalar, AVX2, AVX-512, as far as this CPU has them), on sleeper counts that exercise
    /// every tile width and the gathered last block.
    #[test]
    fn rhs_same_bits_on_every_instruction_set() {
        let arches = crate::simd::dispatch_arches();
        let mut odd = TrackParams::case_a();
        odd.n_bays = 23;
        let mut short = TrackParams::case_a();
        short.n_bays = 5;
        for p in [TrackParams::case_a(), odd, short] {
            let mut m = model(&p);
            let n = m.dim();
            let y: Vec<f64> = (0..n)
                .map(|i| (((i * 7919) % 1009) as f64 / 1009.0 - 0.5) * 1e-3)
                .collect();
            let mut reference: Option<Vec<f64>> = None;
            for &arch in &arches {
                m.arch = arch;
                let mut d = vec![0.0; n];
                m.rhs(0.0013, &y, &mut d);
                match &reference {
                    None => reference = Some(d),
                    Some(r) => {
                        for i in 0..n {
                            assert_eq!(d[i].to_bits(), r[i].to_bits(), "{arch:?}, component {i}");
                        }
                    }
                }
            }
        }
    }
}
