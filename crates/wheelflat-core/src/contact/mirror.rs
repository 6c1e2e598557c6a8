//! The influence operator on pressure fields that are mirror-symmetric across the rolling
//! direction, `p(i, j) = p(i, ny - 1 - j)`, solved on the half grid `j >= ny/2`.
//!
//! The gap of a wheel flat on a crowned rail depends on `|y|` only, so on a PCA centred at
//! `y = 0` its gap, and the solution, are symmetric. A symmetric row of the grid has a DFT
//! along y that is a known phase times a real cosine sum over its half: for a row of `ny`
//! values (`ny` even) padded to a period `m`,
//!
//! `Y_c = exp(-i pi c (ny - 1) / m) A_c`, with `A_c = 2 sum_{k < ny/2} q_k cos(2 pi c (k + 1/2) / m)`
//!
//! (`q_k = p(ny/2 + k)`), and the even kernel's x product keeps that phase. The convolution is
//! then, per row, a cosine transform of the half row (a small matrix product), the x direction
//! as the same direct product of row spectra as the full grid's ([`super::influence`]), and the
//! inverse cosine transform. Against the full grid's real FFTs of every row this is a quarter of
//! the y-transform work and half of the x product (real spectra instead of complex), on half the
//! unknowns; the conjugate-gradient iterates are those of the full problem (up to rounding),
//! as every product and preconditioning of a symmetric field stays symmetric.
//!
//! The Nyquist frequency `c = m/2` does not enter: its cosine `cos(pi (k + 1/2))` vanishes.

use super::influence::{aligned_zeros, DirectX};

/// Most rows of a mirrored operator: its x direction is a direct product (`nx^2` row products)
/// and its y transforms matrix products (`ny^2 / 2` per row), against the whole grid's FFTs.
/// Measured per product and preconditioning (full -> mirrored, us): 24 x 24 4.67 -> 2.15 and
/// 3.08 -> 1.30; 50 x 50 49.4 -> 16.7 and 17.8 -> 7.8; 64 x 64 43.9 -> 27.5 and 16.2 -> 13.0;
/// from 80 x 80 the mirrored preconditioner is the slower (34 -> 36 us).
pub(crate) const MIRROR_MAX_ROWS: usize = 64;

/// Most columns of a mirrored operator: its cosine tables hold `ny/2` by `period/2` values and
/// each row's transform costs `ny^2 / 2` products, against `period log period` for the FFT of
/// the whole row; from 128 columns on the FFT is cheaper (and a 2 x 65536 grid would need a
/// 17 GB table).
pub(crate) const MIRROR_MAX_COLS: usize = 128;

/// `n` rounded up to whole vectors of every instruction set (8 lanes).
pub(crate) fn padded(n: usize) -> usize {
    n.next_multiple_of(8)
}

/// One circulant convolution (padded or periodic) restricted to symmetric fields.
pub(crate) struct MirrorConv {
    nx: usize,
    /// Columns of the half grid (`ny / 2`).
    nh: usize,
    /// Frequencies kept (`m / 2`: 0 to below the Nyquist frequency) and their padded count.
    nc: usize,
    ncp: usize,
    /// `cos(2 pi c (k + 1/2) / m)`: `nh` rows of `ncp` values (zero beyond `nc`), 64-byte aligned
    /// from `fwd.1`.
    fwd: (Vec<f64>, usize),
    /// The inverse: `w_c cos(2 pi c (k + 1/2) / m)` with `w_0 = 2` and `w_c = 4` (the `1` and
    /// `2` of the Hermitian sum, times the `2` of `A_c`): `nc` rows of `padded(nh)` values.
    inv: (Vec<f64>, usize),
    /// The circulant's x direction per kept frequency, `K(d, c)` for `d < nx`: `nx` rows of
    /// `ncp` values (see [`DirectX`]).
    table: (Vec<f64>, usize),
}

impl MirrorConv {
    /// For `nx x ny` fields (`ny` even) and a circulant of period `period` along y whose x
    /// direction is `table(d, c)` (`d < nx`, `c < period / 2`).
    pub(crate) fn new(
        nx: usize,
        ny: usize,
        period: usize,
        table: impl Fn(usize, usize) -> f64,
    ) -> MirrorConv {
        let nh = ny / 2;
        let nc = period / 2;
        let ncp = padded(nc);
        let nhp = padded(nh);
        let angle = |c: usize, k: usize| {
            std::f64::consts::TAU * c as f64 * (k as f64 + 0.5) / period as f64
        };
        let mut fwd = aligned_zeros(nh * ncp);
        let mut inv = aligned_zeros(nc * nhp);
        let mut tab = aligned_zeros(nx * ncp);
        {
            let f = &mut fwd.0[fwd.1..];
            let g = &mut inv.0[inv.1..];
            for k in 0..nh {
                for c in 0..nc {
                    let v = angle(c, k).cos();
                    f[k * ncp + c] = v;
                    g[c * nhp + k] = if c == 0 { 2.0 } else { 4.0 } * v;
                }
            }
            let t = &mut tab.0[tab.1..];
            for d in 0..nx {
                for c in 0..nc {
                    t[d * ncp + c] = table(d, c);
                }
            }
        }
        MirrorConv {
            nx,
            nh,
            nc,
            ncp,
            fwd,
            inv,
            table: tab,
        }
    }

    /// `out = K q` for the half field `q` (`nx x nh`, row-major), as the full circulant on the
    /// mirrored field, cropped to the half.
    pub(crate) fn apply(
        &self,
        arch: pulp::Arch,
        q: &[f64],
        out: &mut [f64],
        s: &mut MirrorScratch,
    ) {
        let (nx, nh, ncp) = (self.nx, self.nh, self.ncp);
        let nhp = padded(nh);
        let spec = &mut s.spec.0[s.spec.1..s.spec.1 + nx * ncp];
        let prod = &mut s.prod.0[s.prod.1..s.prod.1 + nx * ncp];
        let half = &mut s.half.0[s.half.1..s.half.1 + nx * nhp];
        let mut live = [0usize; MIRROR_MAX_ROWS];
        let mut n_live = 0;
        for (i, row) in q.chunks_exact(nh).take(nx).enumerate() {
            if row.iter().any(|&v| v != 0.0) {
                live[n_live] = i;
                n_live += 1;
            }
        }
        arch.dispatch(RowsTimes {
            input: q,
            stride: nh,
            k: nh,
            rows: &live[..n_live],
            mat: &self.fwd.0[self.fwd.1..],
            width: ncp,
            out: spec,
        });
        arch.dispatch(DirectX {
            table: &self.table.0[self.table.1..],
            input: spec,
            rows: &live[..n_live],
            out: prod,
            len: ncp,
        });
        let all: [usize; MIRROR_MAX_ROWS] = std::array::from_fn(|i| i);
        arch.dispatch(RowsTimes {
            input: prod,
            stride: ncp,
            k: self.nc,
            rows: &all[..nx],
            mat: &self.inv.0[self.inv.1..],
            width: nhp,
            out: half,
        });
        for (o, h) in out.chunks_exact_mut(nh).zip(half.chunks_exact(nhp)) {
            o.copy_from_slice(&h[..nh]);
        }
    }
}

/// Work buffers of the mirrored convolutions (sized for the widest of them).
pub(crate) struct MirrorScratch {
    spec: (Vec<f64>, usize),
    prod: (Vec<f64>, usize),
    half: (Vec<f64>, usize),
}

impl MirrorScratch {
    pub(crate) fn new(ops: &[&MirrorConv]) -> MirrorScratch {
        let rows = ops.iter().map(|o| o.nx).max().unwrap_or(0);
        let width = ops.iter().map(|o| o.ncp).max().unwrap_or(0);
        let nhp = ops.iter().map(|o| padded(o.nh)).max().unwrap_or(0);
        MirrorScratch {
            spec: aligned_zeros(rows * width),
            prod: aligned_zeros(rows * width),
            half: aligned_zeros(rows * nhp),
        }
    }
}

/// `out[r] = sum_k input[r][k] mat[k]` for the rows `r` in `rows` (other rows of `out` are
/// left as they are): rows of `k` scalars at `stride` in `input`, `mat` of `k` rows of `width`
/// values (a multiple of 8), `out` rows of `width`. Each output value is one chain of fused
/// multiply-adds over `k` in order, whatever the vector width: the same bits everywhere.
struct RowsTimes<'a> {
    input: &'a [f64],
    stride: usize,
    k: usize,
    rows: &'a [usize],
    mat: &'a [f64],
    width: usize,
    out: &'a mut [f64],
}

impl pulp::WithSimd for RowsTimes<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let RowsTimes {
            input,
            stride,
            k,
            rows,
            mat,
            width,
            out,
        } = self;
        let nv = width / crate::simd::lanes::<S>();
        for &r in rows {
            let x = &input[r * stride..][..k];
            let o = S::as_mut_simd_f64s(&mut out[r * width..][..width]).0;
            let mut v0 = 0;
            macro_rules! tile {
                ($w:expr) => {
                    while nv - v0 >= $w {
                        let mut acc = [simd.splat_f64s(0.0); $w];
                        for (m, &xm) in x.iter().enumerate() {
                            let xv = simd.splat_f64s(xm);
                            let row: &[S::f64s; $w] = S::as_simd_f64s(&mat[m * width..][..width]).0
                                [v0..v0 + $w]
                                .try_into()
                                .unwrap();
                            for v in 0..$w {
                                acc[v] = simd.mul_add_f64s(xv, row[v], acc[v]);
                            }
                        }
                        o[v0..v0 + $w].copy_from_slice(&acc);
                        v0 += $w;
                    }
                };
            }
            tile!(4);
            tile!(2);
            tile!(1);
        }
    }
}
