//! The sleeper block of [`super::sleeper`] in pair coordinates: a sleeper on its ballast in the
//! coordinates of its damped modes ([`crate::track::SleeperBlocks`]), pair `c` in the state's
//! mode slot `c` (`a_c` in the `q` block, `b_c` in the `p` block), with the pad law folded into
//! the seat weights `h` and the ballast inside the 2 x 2 blocks (no point products):
//!
//! ```text
//! Z_s = sum_{c <  n_sym} h_a,c a_c + h_b,c b_c,     Z_a = the same over c >= n_sym
//! P_0 = R_0 - (Z_s + Z_a),                         P_1 = R_1 - (Z_s - Z_a)
//! u_c = P_0 + P_1  (c < n_sym, symmetric),         P_0 - P_1  (antisymmetric)
//! a'_c = m11_c a_c + m12_c b_c + g_a,c u_c,        b'_c = m21_c a_c + m22_c b_c + g_b,c u_c
//! ```
//!
//! (`R_r` the rail side of the pad forces).

use crate::simd::{vload, vstore};

/// The constants of [`sleeper_block_pairs`] (module documentation).
#[derive(Clone, Debug)]
pub(crate) struct PairConsts {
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
    /// The constants of the track's blocks `b` with the pad law `k_p`, `c_p`.
    pub(crate) fn new(b: &crate::track::SleeperBlocks, kp: f64, cp: f64) -> Self {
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

/// One vector of sleepers in pair coordinates (module documentation): the sleeper side of the
/// pad forces from the seat weights (four chains per parity), the pad forces (the rail side in
/// `pad` in, the forces out), then each pair's derivatives.
#[inline(always)]
pub(crate) fn sleeper_block_pairs<S: pulp::Simd>(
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

#[cfg(test)]
mod tests {
    use super::super::sleeper::testing::{Out, Setup, SLEEPERS};
    use super::super::testing::values;
    use super::*;

    /// Made-up blocks of `nm` pairs, `n_sym` of them symmetric (magnitudes of a sleeper on
    /// its ballast: rates of 1e2 to 1e4 per second, seat weights of a pad law).
    fn consts(nm: usize, n_sym: usize) -> PairConsts {
        let v = |seed: u64, scale: f64| values(seed + 50 * nm as u64, nm, scale);
        PairConsts {
            n_sym,
            m11: v(1, 2e3),
            m12: v(2, 2e4),
            m21: v(3, 2e4),
            m22: v(4, 2e3),
            ga: v(5, 2e-2),
            gb: v(6, 2e-2),
            ha: v(7, 2e8),
            hb: v(8, 2e8),
        }
    }

    /// The equations of the module documentation as plain loops, the state's `q`, `p` slots
    /// holding `a`, `b`; on magnitudes with every subtraction an addition when `mag`.
    fn plain(s: &Setup, pc: &PairConsts, mag: bool) -> Out {
        let x = |v: f64| if mag { v.abs() } else { v };
        let sub = |l: f64, r: f64| if mag { l + r } else { l - r };
        let (ns, nm) = (s.ns, s.nm);
        let rail = s.rail_side(mag);
        let mut out = Out::zeros(ns, nm);
        for j in 0..ns {
            let (a, b) = (|c: usize| x(s.q[c * ns + j]), |c: usize| x(s.p[c * ns + j]));
            let z = |c: usize| x(pc.ha[c]) * a(c) + x(pc.hb[c]) * b(c);
            let zs: f64 = (0..pc.n_sym).map(z).sum();
            let za: f64 = (pc.n_sym..nm).map(z).sum();
            let f0 = sub(rail[0][j], zs + za);
            let f1 = sub(rail[1][j], sub(zs, za));
            out.pad[0][j] = f0;
            out.pad[1][j] = f1;
            for c in 0..nm {
                let u = if c < pc.n_sym { f0 + f1 } else { sub(f0, f1) };
                out.dq[c * ns + j] = x(pc.m11[c]) * a(c) + x(pc.m12[c]) * b(c) + x(pc.ga[c]) * u;
                out.dp[c * ns + j] = x(pc.m21[c]) * a(c) + x(pc.m22[c]) * b(c) + x(pc.gb[c]) * u;
            }
        }
        out.fg = s.folded(&out.pad, mag);
        out
    }

    /// The pass in pair coordinates is the plain loops of its equations, with pairs of both
    /// parities, and of one only.
    #[test]
    fn pair_pass_is_the_pair_equations() {
        for ns in SLEEPERS {
            for (nm, n_sym) in [(7, 4), (10, 5), (3, 3), (2, 0), (1, 1)] {
                let s = Setup::new((ns, nm, 3, 13), None);
                let pc = consts(nm, n_sym);
                let what = format!("pairs, {nm} pairs, {n_sym} symmetric");
                s.check(
                    None,
                    Some(&pc),
                    (&plain(&s, &pc, false), &plain(&s, &pc, true)),
                    &what,
                );
            }
        }
    }

    /// The seat weights are the pad law on the blocks' seat displacement and velocity.
    #[test]
    fn seat_weights_are_the_pad_law() {
        let track =
            crate::track::TrackModel::new(&crate::track::TrackParams::case_a()).expect("track");
        let b = track.pair_blocks().expect("blocks");
        let (kp, cp) = (1.5e8, 2.5e4);
        let pc = PairConsts::new(b, kp, cp);
        assert_eq!(pc.n_sym, b.n_sym());
        for c in 0..b.len() {
            assert_eq!(pc.ha[c], kp * b.disp[c][0] + cp * b.vel[c][0]);
            assert_eq!(pc.hb[c], kp * b.disp[c][1] + cp * b.vel[c][1]);
            assert_eq!([pc.m11[c], pc.m12[c], pc.m21[c], pc.m22[c]], b.m[c]);
            assert_eq!([pc.ga[c], pc.gb[c]], b.g[c]);
        }
    }
}
