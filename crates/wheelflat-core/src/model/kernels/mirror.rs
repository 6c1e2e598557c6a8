//! The sleeper block of [`super::sleeper`] for sleeper modes that are each symmetric or
//! antisymmetric about the sleeper's centre (`sign_k = +1` or `-1`).
//!
//! The ballast points come in mirrored pairs `b`, `nb - 1 - b` (and a middle point when `nb` is
//! odd). With `C` the point values of the modes (`C[nb-1-b][k] = sign_k C[b][k]`) and `zb` one
//! sleeper's `k_b q + c_b q'`:
//!
//! ```text
//! U = C_sym zb_sym     (the pairs and the middle point)     D = C_anti zb_anti   (the pairs)
//! B_b = U_b + D_b,     B_{nb-1-b} = U_b - D_b
//! (C^T B)_sym = 2 C_sym^T U   (the middle point once),      (C^T B)_anti = 2 C_anti^T D
//! ```
//!
//! half the multiply-adds of the full products, exactly. The seat values of a symmetric mode are
//! equal and those of an antisymmetric one opposite, so with `U_s`, `U_a` the seat sums of
//! `s_0,k z_k` over each parity the pad forces are `P_0 = R_0 - (U_s + U_a)`, `P_1 = R_1 - (U_s -
//! U_a)` (`R_r` the rail side), and a mode's pad load is `s_0,k (P_0 + P_1)` or `s_0,k (P_0 -
//! P_1)`.

use super::products::lane_product;
use super::sleeper::SleeperConsts;
use crate::simd::{lanes, vload, vstore};

/// The ballast products of sleeper modes of mirror parity (module documentation).
#[derive(Clone, Debug)]
pub(crate) struct MirrorBallast {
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
    pub(crate) fn new(ballast: &[Vec<f64>], sign: &[f64]) -> Option<Self> {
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

/// The sleeper block for modes of mirror parity (module documentation): the seat sums of each
/// parity, the pad forces, then the ballast on the split products.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn sleeper_block_mirror<S: pulp::Simd>(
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

#[cfg(test)]
mod tests {
    use super::super::sleeper::testing::{Setup, SLEEPERS};
    use super::*;

    /// The point values `[b][k]` of a set-up.
    fn points(s: &Setup) -> Vec<Vec<f64>> {
        s.ballast.chunks(s.nm).map(<[f64]>::to_vec).collect()
    }

    /// The split products are the full ones: the pass on them is the plain loops of the sleeper
    /// equations, with the modes of either parity interleaved, and an even and odd number of
    /// ballast points.
    #[test]
    fn mirror_pass_is_the_sleeper_equations() {
        let signs: [&[f64]; 3] = [
            &[1.0, -1.0, 1.0, -1.0, 1.0, 1.0, -1.0],
            &[-1.0, 1.0],
            &[1.0, 1.0, 1.0, -1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, 1.0],
        ];
        for ns in SLEEPERS {
            for sign in signs {
                for nb in [2, 5, 6] {
                    let s = Setup::new((ns, sign.len(), nb, 11), Some(sign));
                    let mb = MirrorBallast::new(&points(&s), sign).expect("mirror parity");
                    let what = format!("mirror, {} modes, {nb} points", sign.len());
                    s.check(Some(&mb), None, (&s.plain(false), &s.plain(true)), &what);
                }
            }
        }
    }

    /// No split without a pair of points or without a mode of either parity.
    #[test]
    fn mirror_needs_pairs_and_both_parities() {
        let one = vec![vec![1.0, 2.0]];
        assert!(MirrorBallast::new(&one, &[1.0, -1.0]).is_none());
        let two = vec![vec![1.0, 2.0], vec![1.0, 2.0]];
        assert!(MirrorBallast::new(&two, &[1.0, 1.0]).is_none());
        assert!(MirrorBallast::new(&two, &[-1.0, -1.0]).is_none());
        let mb = MirrorBallast::new(&two, &[-1.0, 1.0]).expect("split");
        assert_eq!((mb.order.clone(), mb.n_sym), (vec![1, 0], 1));
    }
}
