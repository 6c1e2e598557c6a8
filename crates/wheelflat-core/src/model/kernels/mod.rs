//! The vector kernels of the coupled model's right-hand side ([`super::system`]), apart from the
//! equations that use them. Each computes one sum or product the equations name, in a fixed
//! order of floating-point operations: the explicit-vector ones sum in fixed lanes with fused
//! multiply-adds (exactly rounded on every instruction set), so their results have the same bits
//! at every level of the run-time dispatch ([`crate::simd`]). Each is tested against a plain loop
//! that computes the same thing: bit for bit where the loop can keep the kernel's order, within
//! the rounding bound of both otherwise.
//!
//! Here, the small ones:
//!
//! ```text
//! dot2(a, b, c)      = (a . b, a . c)                  four lanes, then the remainder
//! axpy(alpha, x, y):   y_i += alpha x_i
//! modal_terms:         q'_i = -2 zeta_i w_i q_i + p_i,   p'_i = -w_i^2 q_i
//! contact_terms:       the rail terms at the contact (RailModes::contact_terms), dispatched
//! ```
//!
//! and in their own files:
//!
//! - [`products`]: `out_r = M^T x_r` for two vectors at once ([`products::products2`]) and a
//!   column-major matrix times one vector of lanes per column ([`products::lane_product`]);
//! - [`fold`]: the rail mode values at the sleepers folded onto `n_bays` sine harmonics, and the
//!   folding and unfolding of the rail coordinates and pad loads;
//! - [`sleeper`]: the sleepers' whole right-hand side for linear railpads and ballast
//!   ([`sleeper::SleeperPass`]), one vector of sleepers at a time;
//! - [`mirror`]: the same for sleeper modes of mirror parity, on ballast products split by parity;
//! - [`pairs`]: the same in the pair coordinates of the sleepers' damped modes.

pub(crate) mod fold;
pub(crate) mod mirror;
pub(crate) mod pairs;
pub(crate) mod products;
pub(crate) mod sleeper;

/// `(a . b, a . c)` in one pass over `a`: four lanes summed as `(l0 + l1) + (l2 + l3)`, then the
/// remainder in order.
#[inline(always)]
pub(crate) fn dot2(a: &[f64], b: &[f64], c: &[f64]) -> (f64, f64) {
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

/// `y_i += alpha x_i`.
#[inline(always)]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Phase-space modal terms of eq. 3 without the loads: `q' = -2 zeta w q + p` (the modal
/// velocities, which the support forces then read from `dq`) and `p' = -w^2 q`. A function of
/// its own so that the compiler sees the output slices alias nothing and vectorises the loop
/// (at the widest instruction set the CPU has: run-time dispatch).
pub(crate) fn modal_terms(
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

/// [`crate::track::RailModes::contact_terms`] under the run-time SIMD dispatch: the mode values
/// at `x` into `out`, and the residual flexibility there with the modal rail displacements of
/// both rails, `(g_res, [phi . q_0, phi . q_1])`.
pub(crate) fn contact_terms(
    arch: pulp::Arch,
    rail: &crate::track::RailModes,
    section: &crate::track::RailSection,
    x: f64,
    q: [&[f64]; 2],
    out: &mut [f64],
) -> (f64, [f64; 2]) {
    struct Op<'a> {
        rail: &'a crate::track::RailModes,
        section: &'a crate::track::RailSection,
        x: f64,
        q: [&'a [f64]; 2],
        out: &'a mut [f64],
    }
    impl pulp::WithSimd for Op<'_> {
        type Output = (f64, [f64; 2]);
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
            self.rail
                .contact_terms(self.section, self.x, self.q, self.out)
        }
    }
    arch.dispatch(Op {
        rail,
        section,
        x,
        q,
        out,
    })
}

/// Shared inputs of the kernel tests.
#[cfg(test)]
pub(crate) mod testing {
    /// Deterministic values in `[-scale / 2, scale / 2)` (a linear congruential generator).
    pub(crate) fn values(seed: u64, n: usize, scale: f64) -> Vec<f64> {
        let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * scale
            })
            .collect()
    }

    /// The number of `f64` lanes of the instruction set `arch` dispatches to.
    pub(crate) fn width(arch: pulp::Arch) -> usize {
        struct Width;
        impl pulp::WithSimd for Width {
            type Output = usize;
            fn with_simd<S: pulp::Simd>(self, _simd: S) -> usize {
                crate::simd::lanes::<S>()
            }
        }
        arch.dispatch(Width)
    }

    /// The rounding bound of the difference of two evaluations of one expression, each with at
    /// most `depth` rounded operations on any path from an input to the result: each is within
    /// `gamma_depth = depth u / (1 - depth u)` (`u = eps / 2`) of the exact value relative to
    /// `mag`, the expression evaluated on the inputs' magnitudes with every subtraction an
    /// addition (Higham, Accuracy and Stability of Numerical Algorithms, sec. 3.1).
    pub(crate) fn bound(depth: usize, mag: f64) -> f64 {
        let du = depth as f64 * 0.5 * f64::EPSILON;
        2.0 * du / (1.0 - du) * mag
    }

    /// Asserts `|got - want| <= bound(depth, mag)` element-wise.
    #[track_caller]
    pub(crate) fn assert_close(got: &[f64], want: &[f64], mag: &[f64], depth: usize, what: &str) {
        assert_eq!(got.len(), want.len(), "{what}: lengths");
        for i in 0..got.len() {
            let tol = bound(depth, mag[i]);
            assert!(
                (got[i] - want[i]).abs() <= tol,
                "{what}[{i}]: {:e} vs {:e} (tolerance {tol:e})",
                got[i],
                want[i]
            );
        }
    }

    /// Asserts the same bits element-wise.
    #[track_caller]
    pub(crate) fn assert_bits(got: &[f64], want: &[f64], what: &str) {
        assert_eq!(got.len(), want.len(), "{what}: lengths");
        for i in 0..got.len() {
            assert_eq!(
                got[i].to_bits(),
                want[i].to_bits(),
                "{what}[{i}]: {:e} vs {:e}",
                got[i],
                want[i]
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testing::{assert_bits, assert_close, values};
    use super::*;

    /// `dot2` against the plain sums, within their rounding bound (the kernel's lanes reorder
    /// the sum), on lengths with every remainder.
    #[test]
    fn dot2_is_the_two_dot_products() {
        for n in 0..19 {
            let (a, b, c) = (values(1, n, 2.0), values(2, n, 2.0), values(3, n, 2.0));
            let (u, v) = dot2(&a, &b, &c);
            let (mut pu, mut pv, mut mu, mut mv) = (0.0, 0.0, 0.0, 0.0);
            for i in 0..n {
                pu += a[i] * b[i];
                pv += a[i] * c[i];
                mu += (a[i] * b[i]).abs();
                mv += (a[i] * c[i]).abs();
            }
            assert_close(&[u, v], &[pu, pv], &[mu, mv], n + 1, &format!("n = {n}"));
        }
        // Exact on integers (no rounding): any mix-up of the operands shows.
        let a: Vec<f64> = (0..11).map(|i| i as f64 + 1.0).collect();
        let b: Vec<f64> = (0..11).map(|i| (i * i) as f64).collect();
        let c: Vec<f64> = (0..11).map(|i| 3.0 - i as f64).collect();
        assert_eq!(dot2(&a, &b, &c), (3410.0, -242.0));
    }

    #[test]
    fn axpy_adds_the_scaled_vector() {
        let (x, y0) = (values(4, 13, 1.0), values(5, 13, 1.0));
        let mut y = y0.clone();
        axpy(-0.37, &x, &mut y);
        let want: Vec<f64> = (0..13).map(|i| y0[i] + -0.37 * x[i]).collect();
        assert_bits(&y, &want, "axpy");
    }

    /// The same bits as the plain loop of the same operations, at every dispatch level.
    #[test]
    fn modal_terms_are_eq_3_without_loads() {
        let n = 37;
        let (q, p) = (values(6, n, 1e-3), values(7, n, 1.0));
        let (tzw, w2) = (values(8, n, 1e3), values(9, n, 1e8));
        let want_dq: Vec<f64> = (0..n).map(|i| -tzw[i] * q[i] + p[i]).collect();
        let want_dp: Vec<f64> = (0..n).map(|i| -w2[i] * q[i]).collect();
        for arch in crate::simd::dispatch_arches() {
            let (mut dq, mut dp) = (vec![0.0; n], vec![0.0; n]);
            modal_terms(arch, &q, &p, &tzw, &w2, &mut dq, &mut dp);
            assert_bits(&dq, &want_dq, &format!("q' {arch:?}"));
            assert_bits(&dp, &want_dp, &format!("p' {arch:?}"));
        }
    }

    /// The dispatched rail terms are those of the direct call, bit for bit, at every level.
    #[test]
    fn contact_terms_same_as_the_direct_call() {
        let track =
            crate::track::TrackModel::new(&crate::track::TrackParams::case_a()).expect("track");
        let nr = track.rail.len();
        let (q0, q1) = (values(10, nr, 1e-4), values(11, nr, 1e-4));
        let x = 0.5 * track.params.length() + 0.123;
        let mut want_out = vec![0.0; nr];
        let (g, w) = track
            .rail
            .contact_terms(&track.params.rail, x, [&q0, &q1], &mut want_out);
        for arch in crate::simd::dispatch_arches() {
            let mut out = vec![0.0; nr];
            let (ga, wa) = contact_terms(
                arch,
                &track.rail,
                &track.params.rail,
                x,
                [&q0, &q1],
                &mut out,
            );
            assert_bits(&out, &want_out, "mode values");
            assert_bits(&[ga, wa[0], wa[1]], &[g, w[0], w[1]], "terms");
        }
    }
}
