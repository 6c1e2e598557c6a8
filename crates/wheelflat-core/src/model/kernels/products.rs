//! Matrix products of the sleeper pass, in explicit vectors with fused multiply-adds.
//!
//! ```text
//! products2:     out_r[o] = sum_i m[i * stride + o] x_r[i]          (r = 0, 1; M^T x_r)
//! lane_product:  out[o * lanes + l] = sum_i m[i * rows + o] x[i * lanes + l]
//! ```
//!
//! Every output is one chain of multiply-adds over `i` in order, whatever the tiling, so the
//! bits do not depend on the vector width.

use crate::simd::{lanes, vload, vstore};

/// `out_r[o] = sum_i m[i * stride + o] x_r[i]` for two vectors `x_0`, `x_1` at once, in tiles of
/// up to six vectors of outputs held in registers (the rest of the vectors as one tile, so that
/// a short tile rarely stands alone with a single latency-bound chain), then single outputs.
#[inline(always)]
pub(crate) fn products2<S: pulp::Simd>(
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
pub(crate) fn lane_product<S: pulp::Simd>(
    simd: S,
    m: &[f64],
    rows: usize,
    x: &[f64],
    out: &mut [f64],
) {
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

#[cfg(test)]
mod tests {
    use super::super::testing::{assert_bits, values, width};
    use super::*;

    struct P2<'a> {
        m: &'a [f64],
        stride: usize,
        x: [&'a [f64]; 2],
        out: [&'a mut [f64]; 2],
    }
    impl pulp::WithSimd for P2<'_> {
        type Output = ();
        fn with_simd<S: pulp::Simd>(self, simd: S) {
            products2(simd, self.m, self.stride, self.x, self.out);
        }
    }

    struct Lp<'a> {
        m: &'a [f64],
        rows: usize,
        x: &'a [f64],
        out: &'a mut [f64],
    }
    impl pulp::WithSimd for Lp<'_> {
        type Output = ();
        fn with_simd<S: pulp::Simd>(self, simd: S) {
            lane_product(simd, self.m, self.rows, self.x, self.out);
        }
    }

    /// The same bits as one plain chain of multiply-adds per output, at every dispatch level,
    /// on output counts that leave every tile size and the single outputs (up to 9 vectors of
    /// 8 lanes and a part), with a stride wider than the outputs.
    #[test]
    fn products2_is_two_transposed_products() {
        for arch in crate::simd::dispatch_arches() {
            for n in (0..80).chain([95, 100]) {
                let k = 7 + n % 5;
                let stride = n + 3;
                let m = values(n as u64, k * stride, 2.0);
                let (x0, x1) = (values(100 + n as u64, k, 1.0), values(200, k, 1.0));
                let (mut o0, mut o1) = (vec![f64::NAN; n], vec![f64::NAN; n]);
                arch.dispatch(P2 {
                    m: &m,
                    stride,
                    x: [&x0, &x1],
                    out: [&mut o0, &mut o1],
                });
                let (mut w0, mut w1) = (vec![0.0; n], vec![0.0; n]);
                for o in 0..n {
                    for i in 0..k {
                        w0[o] = m[i * stride + o].mul_add(x0[i], w0[o]);
                        w1[o] = m[i * stride + o].mul_add(x1[i], w1[o]);
                    }
                }
                assert_bits(&o0, &w0, &format!("out_0, {arch:?}, n = {n}"));
                assert_bits(&o1, &w1, &format!("out_1, {arch:?}, n = {n}"));
            }
        }
    }

    /// The same bits as one plain chain of multiply-adds per output and lane, at every dispatch
    /// level, on row counts with every tile size.
    #[test]
    fn lane_product_is_the_matrix_on_every_lane() {
        for arch in crate::simd::dispatch_arches() {
            let w = width(arch);
            for rows in 1..30 {
                let cols = 1 + rows % 6;
                let m = values(rows as u64, rows * cols, 2.0);
                let x = values(300 + rows as u64, cols * w, 1.0);
                let mut out = vec![f64::NAN; rows * w];
                arch.dispatch(Lp {
                    m: &m,
                    rows,
                    x: &x,
                    out: &mut out,
                });
                let mut want = vec![0.0; rows * w];
                for o in 0..rows {
                    for l in 0..w {
                        for i in 0..cols {
                            want[o * w + l] =
                                m[i * rows + o].mul_add(x[i * w + l], want[o * w + l]);
                        }
                    }
                }
                assert_bits(&out, &want, &format!("{arch:?}, rows = {rows}"));
            }
        }
    }
}
