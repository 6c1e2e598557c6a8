//! The sleepers' whole right-hand side for linear railpads and ballast, in explicit vectors of
//! sleepers ([`SleeperPass`]).
//!
//! For sleeper `j` with modal coordinates `q_k`, `p_k` (mode-major state, `[k * ns + j]`), seat
//! values `s_r,k` of its modes at the two rail seats, point values `C_bk` at the ballast points,
//! the folded rail coordinates `Q_r` and the folded map `S` ([`super::fold`]):
//!
//! ```text
//! q'_k  = -2 zeta_k w_k q_k + p_k
//! z_k   = k_p q_k + c_p q'_k,        zb_k = k_b q_k + c_b q'_k
//! P_r   = (S Q_r)_j - sum_k s_r,k z_k                 (pad force of rail r)
//! B_b   = sum_k C_bk zb_k                             (ballast point force)
//! p'_k  = -w_k^2 q_k + sum_r s_r,k P_r - sum_b C_bk B_b
//! G_r   = S^T P_r                                     (the pads' folded loads on rail r)
//! ```
//!
//! the pad force `P = k_p (u_rail - u_seat) + c_p (v_rail - v_seat)` written as a linear
//! functional of `z` (one product per point instead of two). [`super::mirror`] and
//! [`super::pairs`] compute the same with fewer operations when the modes have a mirror parity
//! or the sleepers are in pair coordinates.

use super::mirror::{sleeper_block_mirror, MirrorBallast};
use super::pairs::{sleeper_block_pairs, PairConsts};
use super::products::{lane_product, products2};
use crate::simd::{lanes, vload, vstore};

/// Widest vector of `f64` of the dispatched instruction sets (AVX-512): the size of the block
/// work arrays (grown at the first call should a wider one come).
const MAX_LANES: usize = 8;

/// Work arrays of [`SleeperPass`].
#[derive(Clone, Debug)]
pub(crate) struct LaneBuffers {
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
    /// Buffers for `ns` sleepers of `nm` modes on `nb` ballast points.
    pub(crate) fn new(ns: usize, nm: usize, nb: usize) -> Self {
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

    /// The pad forces of the last pass, `[r][j]`.
    #[cfg(test)]
    pub(crate) fn pad_forces(&self) -> &[Vec<f64>; 2] {
        &self.pad
    }
}

/// The sleepers' whole right-hand side for linear railpads and ballast (module documentation):
/// modal velocities and restoring terms, pad and ballast loads, and the pads' folded loads on
/// the rails, in one operation for the run-time SIMD dispatch. Written with explicit vectors
/// (`S::f64s`, fused multiply-adds), so that every accumulator stays in a register; `mul_add`
/// is exactly rounded on every instruction set, so the bits are the same on all of them.
///
/// Three passes: the rail side of the pad forces (`S Q`, tiles of sleepers), then blocks of
/// one vector of sleepers that read their modal state once and write their derivatives once,
/// then the pads' loads on the rails (`S^T P`, tiles of harmonics).
pub(crate) struct SleeperPass<'a> {
    pub(crate) ns: usize,
    pub(crate) consts: SleeperConsts<'a>,
    /// The folded map `S` row-major (`[j * nf + i]`) and transposed (`[i * ns + j]`).
    pub(crate) s: &'a [f64],
    pub(crate) st: &'a [f64],
    /// Folded combined rail coordinates of both rails (`nf` each).
    pub(crate) fq: [&'a [f64]; 2],
    /// Sleeper modal displacements and momenta, `[k * ns + j]`.
    pub(crate) q: &'a [f64],
    pub(crate) p: &'a [f64],
    pub(crate) buf: &'a mut LaneBuffers,
    /// Folded pad loads on both rails (`nf` each), overwritten.
    pub(crate) fg: [&'a mut [f64]; 2],
    /// Sleeper derivatives `q'` and `p'`, `[k * ns + j]`, overwritten.
    pub(crate) dq: &'a mut [f64],
    pub(crate) dp: &'a mut [f64],
}

/// The sleeper data every block of [`SleeperPass`] reads.
#[derive(Clone, Copy)]
pub(crate) struct SleeperConsts<'a> {
    pub(crate) nm: usize,
    /// `[k_pad, c_pad, k_ballast, c_ballast]` (ballast per point).
    pub(crate) laws: [f64; 4],
    /// `2 zeta w` and `w^2` of each mode.
    pub(crate) two_zw: &'a [f64],
    pub(crate) w2: &'a [f64],
    /// Mode values at the two rail seats (`nm` each) and at the ballast points (`[b * nm +
    /// k]`, and transposed `[k * nb + b]`).
    pub(crate) seat: [&'a [f64]; 2],
    pub(crate) ballast: &'a [f64],
    pub(crate) ballast_t: &'a [f64],
    /// The ballast products split by the modes' mirror parity, when they have one.
    pub(crate) mirror: Option<&'a MirrorBallast>,
    /// The sleepers in pair coordinates (the state's sleeper slots hold `(a, b)`), when so.
    pub(crate) pairs: Option<&'a PairConsts>,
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

/// A sleeper pass on made-up data, its plain-loop reference and their comparison; shared with
/// the tests of [`super::mirror`] and [`super::pairs`].
#[cfg(test)]
pub(crate) mod testing {
    use super::super::testing::{assert_bits, assert_close, values};
    use super::*;

    /// The inputs of a pass: `ns` sleepers of `nm` modes on `nb` ballast points, `nf` folded
    /// harmonics (values of the magnitudes of a loaded track).
    pub(crate) struct Setup {
        pub(crate) ns: usize,
        pub(crate) nm: usize,
        pub(crate) nf: usize,
        pub(crate) laws: [f64; 4],
        pub(crate) two_zw: Vec<f64>,
        pub(crate) w2: Vec<f64>,
        pub(crate) seat: [Vec<f64>; 2],
        pub(crate) ballast: Vec<f64>,
        pub(crate) ballast_t: Vec<f64>,
        pub(crate) s: Vec<f64>,
        pub(crate) st: Vec<f64>,
        pub(crate) fq: [Vec<f64>; 2],
        pub(crate) q: Vec<f64>,
        pub(crate) p: Vec<f64>,
    }

    /// The outputs of a pass: `q'`, `p'` (`[k * ns + j]`), the pad forces `[r][j]` and the
    /// folded loads `[r][i]`.
    #[derive(Clone, Debug)]
    pub(crate) struct Out {
        pub(crate) dq: Vec<f64>,
        pub(crate) dp: Vec<f64>,
        pub(crate) pad: [Vec<f64>; 2],
        pub(crate) fg: [Vec<f64>; 2],
    }

    impl Out {
        /// Zero derivatives and pad forces of `ns` sleepers with `nm` modes, no ballast forces.
        pub(crate) fn zeros(ns: usize, nm: usize) -> Out {
            Out {
                dq: vec![0.0; ns * nm],
                dp: vec![0.0; ns * nm],
                pad: [vec![0.0; ns], vec![0.0; ns]],
                fg: [vec![], vec![]],
            }
        }

        fn all(&self) -> Vec<f64> {
            let mut v = self.dq.clone();
            v.extend(&self.dp);
            self.pad.iter().chain(&self.fg).for_each(|x| v.extend(x));
            v
        }
    }

    impl Setup {
        /// Made-up data; with `parity`, modes of that mirror parity (seat and ballast values
        /// mirrored about the sleeper's centre, antisymmetric modes 0 at a middle point).
        pub(crate) fn new(
            (ns, nm, nb, nf): (usize, usize, usize, usize),
            parity: Option<&[f64]>,
        ) -> Self {
            let seed = (ns * 1000 + nm * 100 + nb * 10 + nf) as u64;
            let seat0 = values(seed, nm, 2.0);
            let seat1 = match parity {
                Some(sign) => (0..nm).map(|k| sign[k] * seat0[k]).collect(),
                None => values(seed + 1, nm, 2.0),
            };
            let mut ballast = values(seed + 2, nb * nm, 2.0);
            if let Some(sign) = parity {
                for b in nb.div_ceil(2)..nb {
                    for k in 0..nm {
                        ballast[b * nm + k] = sign[k] * ballast[(nb - 1 - b) * nm + k];
                    }
                }
                if nb % 2 == 1 {
                    for k in (0..nm).filter(|&k| sign[k] < 0.0) {
                        ballast[(nb / 2) * nm + k] = 0.0;
                    }
                }
            }
            let ballast_t = (0..nm)
                .flat_map(|k| (0..nb).map(move |b| (b, k)))
                .map(|(b, k)| ballast[b * nm + k])
                .collect();
            let s = values(seed + 3, ns * nf, 2.0);
            let st = (0..nf)
                .flat_map(|i| (0..ns).map(move |j| (i, j)))
                .map(|(i, j)| s[j * nf + i])
                .collect();
            Setup {
                ns,
                nm,
                nf,
                laws: [1.2e8, 3.1e4, 2.3e7, 1.7e4],
                two_zw: values(seed + 4, nm, 2e3).iter().map(|v| v.abs()).collect(),
                w2: values(seed + 5, nm, 2e8).iter().map(|v| v.abs()).collect(),
                seat: [seat0, seat1],
                ballast,
                ballast_t,
                s,
                st,
                fq: [values(seed + 6, nf, 2e4), values(seed + 7, nf, 2e4)],
                q: values(seed + 8, nm * ns, 2e-4),
                p: values(seed + 9, nm * ns, 2e-1),
            }
        }

        /// The pass at the dispatch level `arch`.
        pub(crate) fn run(
            &self,
            arch: pulp::Arch,
            mirror: Option<&MirrorBallast>,
            pairs: Option<&PairConsts>,
        ) -> Out {
            let (ns, nm, nf) = (self.ns, self.nm, self.nf);
            let nb = self.ballast.len() / nm;
            let mut buf = LaneBuffers::new(ns, nm, nb);
            let (mut fg0, mut fg1) = (vec![f64::NAN; nf], vec![f64::NAN; nf]);
            let (mut dq, mut dp) = (vec![f64::NAN; ns * nm], vec![f64::NAN; ns * nm]);
            arch.dispatch(SleeperPass {
                ns,
                consts: SleeperConsts {
                    nm,
                    laws: self.laws,
                    two_zw: &self.two_zw,
                    w2: &self.w2,
                    seat: [&self.seat[0], &self.seat[1]],
                    ballast: &self.ballast,
                    ballast_t: &self.ballast_t,
                    mirror,
                    pairs,
                },
                s: &self.s,
                st: &self.st,
                fq: [&self.fq[0], &self.fq[1]],
                q: &self.q,
                p: &self.p,
                buf: &mut buf,
                fg: [&mut fg0, &mut fg1],
                dq: &mut dq,
                dp: &mut dp,
            });
            Out {
                dq,
                dp,
                pad: buf.pad_forces().clone(),
                fg: [fg0, fg1],
            }
        }

        /// The rail side of the pad forces, `(S Q_r)_j`, as plain sums (on magnitudes when
        /// `mag`).
        pub(crate) fn rail_side(&self, mag: bool) -> [Vec<f64>; 2] {
            let a = |v: f64| if mag { v.abs() } else { v };
            let (ns, nf) = (self.ns, self.nf);
            [0, 1].map(|r| {
                (0..ns)
                    .map(|j| {
                        (0..nf)
                            .map(|i| a(self.s[j * nf + i]) * a(self.fq[r][i]))
                            .sum::<f64>()
                    })
                    .collect()
            })
        }

        /// The folded loads `S^T P_r` of pad forces `pad`, as plain sums (on magnitudes when
        /// `mag`).
        pub(crate) fn folded(&self, pad: &[Vec<f64>; 2], mag: bool) -> [Vec<f64>; 2] {
            let a = |v: f64| if mag { v.abs() } else { v };
            let (ns, nf) = (self.ns, self.nf);
            [0, 1].map(|r| {
                (0..nf)
                    .map(|i| {
                        (0..ns)
                            .map(|j| a(self.s[j * nf + i]) * pad[r][j])
                            .sum::<f64>()
                    })
                    .collect()
            })
        }

        /// The equations of the module documentation as plain loops, in modal coordinates; on
        /// the inputs' magnitudes, every subtraction an addition, when `mag` (the scale of the
        /// rounding bound).
        pub(crate) fn plain(&self, mag: bool) -> Out {
            let a = |v: f64| if mag { v.abs() } else { v };
            let sub = |x: f64, y: f64| if mag { x + y } else { x - y };
            let (ns, nm) = (self.ns, self.nm);
            let nb = self.ballast.len() / nm;
            let [kp, cp, kb, cb] = self.laws.map(a);
            let c = |b: usize, k: usize| a(self.ballast[b * nm + k]);
            let rail = self.rail_side(mag);
            let mut out = Out::zeros(ns, nm);
            for j in 0..ns {
                let (mut z, mut zb) = (vec![0.0; nm], vec![0.0; nm]);
                for k in 0..nm {
                    let (q, p) = (a(self.q[k * ns + j]), a(self.p[k * ns + j]));
                    let v = sub(p, a(self.two_zw[k]) * q);
                    out.dq[k * ns + j] = v;
                    z[k] = kp * q + cp * v;
                    zb[k] = kb * q + cb * v;
                }
                let mut f = [0.0; 2];
                for r in 0..2 {
                    let u: f64 = (0..nm).map(|k| a(self.seat[r][k]) * z[k]).sum();
                    f[r] = sub(rail[r][j], u);
                    out.pad[r][j] = f[r];
                }
                let fb: Vec<f64> = (0..nb)
                    .map(|b| (0..nm).map(|k| c(b, k) * zb[k]).sum::<f64>())
                    .collect();
                for k in 0..nm {
                    let lb: f64 = (0..nb).map(|b| c(b, k) * fb[b]).sum();
                    let pads = a(self.seat[0][k]) * f[0] + a(self.seat[1][k]) * f[1];
                    let restoring = a(self.w2[k]) * a(self.q[k * ns + j]);
                    out.dp[k * ns + j] = sub(sub(pads, restoring), lb);
                }
            }
            out.fg = self.folded(&out.pad, mag);
            out
        }

        /// Rounded operations on the longest path from an input to an output of the pass,
        /// in the kernels or in the plain loops (two per term of a plain sum): the rail side,
        /// the seat sums and the ballast products, then the folded loads.
        pub(crate) fn depth(&self) -> usize {
            let nb = self.ballast.len() / self.nm;
            2 * (self.nf + 2 * self.nm + nb + self.ns) + 16
        }

        /// Checks the pass at every dispatch level against `want` within the rounding bound
        /// of scale `mag`, and that every level gives the same bits.
        pub(crate) fn check(
            &self,
            mirror: Option<&MirrorBallast>,
            pairs: Option<&PairConsts>,
            (want, mag): (&Out, &Out),
            what: &str,
        ) {
            let mut first: Option<Vec<f64>> = None;
            for arch in crate::simd::dispatch_arches() {
                let got = self.run(arch, mirror, pairs).all();
                let what = format!("{what}, ns = {}, {arch:?}", self.ns);
                assert_close(&got, &want.all(), &mag.all(), self.depth(), &what);
                match &first {
                    None => first = Some(got),
                    Some(f) => assert_bits(&got, f, &what),
                }
            }
        }
    }

    /// Sleeper counts with full vectors of every width and a gathered last block.
    pub(crate) const SLEEPERS: [usize; 5] = [1, 5, 8, 16, 23];
}

#[cfg(test)]
mod tests {
    use super::testing::{Setup, SLEEPERS};

    /// The general pass (no mirror parity, no pairs) is the plain loops of its equations.
    #[test]
    fn pass_is_the_sleeper_equations() {
        for ns in SLEEPERS {
            for (nm, nb, nf) in [(6, 5, 9), (1, 1, 3), (11, 2, 40)] {
                let s = Setup::new((ns, nm, nb, nf), None);
                s.check(None, None, (&s.plain(false), &s.plain(true)), "general");
            }
        }
    }
}
