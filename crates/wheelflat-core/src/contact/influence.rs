//! Love's influence coefficients of a uniformly loaded rectangle and their fast application.
//!
//! Surface deflection at `(x, y)` of an elastic half-space under a uniform pressure `p` on the
//! rectangle `|x'| <= a, |y'| <= b` (Love 1929; Johnson, Contact Mechanics, eq. 3.25; physics
//! reference sec. 1, which corrects the paper's eq. 9):
//!
//! ```text
//! u(x, y) = p / (pi E*) [G(x+a, y+b) - G(x+a, y-b) - G(x-a, y+b) + G(x-a, y-b)]
//! G(X, Y) = X asinh(Y/|X|) + Y asinh(X/|Y|)      (each term 0 when its prefactor is 0)
//! ```
//!
//! Deflection is positive into the body (it closes the gap). The coefficient `A_JI` (deflection at
//! the centre of element J per unit pressure on element I) depends only on `|i_J - i_I|` and
//! `|j_J - j_I|`, so `A p` is a 2-D linear convolution with an even kernel. [`Kernel`] evaluates it
//! with zero-padded real FFTs of a period of at least `2nx x 2ny` (no periodic wrap-around; the
//! next power of two when that is at most 7 % more, see [`fast_period`]). Because the kernel is
//! even in both directions, its circulant embedding has a real spectrum, so one real multiply per
//! frequency suffices.

use std::sync::Arc;

use rayon::prelude::*;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

use super::material::Grid;
use super::mirror::{padded, MirrorConv, MirrorScratch, MIRROR_MAX_COLS, MIRROR_MAX_ROWS};
use crate::error::{check_positive, Result};

mod love;
use love::finite_coefficients;
pub use love::{influence_matrix, love_coefficient};

/// A 2-D circulant convolution of size `mx x my` applied to `nx x ny` fields (`mx >= nx`,
/// `my >= ny`): the input is zero-padded, the output cropped. The circulant is even in both
/// directions, so its spectrum is real. Real FFTs along y (the contiguous axis), then, per column
/// of the transposed spectrum, complex FFT along x, multiplication and inverse FFT; or, for a
/// zero-padded convolution of few rows, the x direction as a direct product on the row spectra
/// ([`Circulant::apply_direct_x`]).
///
/// Large transforms split their rows and columns over the rayon pool. Every row and column is
/// transformed by the same code whichever thread runs it, and nothing is summed across rows, so the
/// result has the same bits on any number of threads.
struct Circulant {
    nx: usize,
    ny: usize,
    mx: usize,
    my: usize,
    /// Real spectrum, column-major `(my/2+1) x mx`, including the 1/(mx my) of the inverse FFT.
    spectrum: Vec<f64>,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    parallel: bool,
    /// For small grids, the x direction as a direct product: row `d` (`d < nx`) holds the
    /// circulant's x-offset `d` at every y frequency, `[K(d, c) for c < nc, 0..., the same
    /// again]` over [`Circulant::planar_len`] values (see [`Circulant::apply_direct_x`]).
    direct_x: Option<(Vec<f64>, usize)>,
    /// Instruction set of the direct product (the widest the CPU has; tests choose others).
    arch: pulp::Arch,
}

/// Largest number of rows for which the zero-padded convolution does the x direction as a direct
/// product in the y-frequency domain instead of column transforms. Measured on one 24 x 24
/// padded product: 7.6 -> 5.5 us (one CG solve 178 -> 137 us); at 32 x 32 about even. The
/// unpadded preconditioner keeps its column transforms (length `nx` only: there the direct
/// product was slower, 3.6 -> 4.0 us).
const DIRECT_X_MAX_ROWS: usize = 32;

/// The period of a transform of at least `m` values: the next power of two when it is at most
/// [`POW2_SLACK`] larger (rustfft's power-of-two transforms are the fastest: 512 values take
/// 1.41 us against 2.14 us for 500 = 2^2 5^3, 128 take 0.19 against 0.26 us for 120), else `m`.
fn fast_period(m: usize) -> usize {
    let p = m.next_power_of_two();
    if (p as f64) <= POW2_SLACK * m as f64 {
        p
    } else {
        m
    }
}

/// Largest relative growth of a transform's period to reach a power of two.
const POW2_SLACK: f64 = 1.07;

/// Block size of the transpositions (complex values: two cache lines).
const TILE: usize = 8;

/// Padded sizes from which a transform is split over threads (below, the split costs more).
const PARALLEL_MIN_POINTS: usize = 1 << 15;

/// A zeroed buffer of `len` doubles whose data starts on a 64-byte boundary (whole vectors
/// never straddle a cache line): the vector and the offset of its aligned part.
pub(super) fn aligned_zeros(len: usize) -> (Vec<f64>, usize) {
    let v = vec![0.0; len + 8];
    let off = v.as_ptr().align_offset(64).min(8);
    (v, off)
}

/// Work buffers of one [`Circulant`].
struct CircScratch {
    row_real: Vec<f64>,
    /// Row spectra, row-major `nx x (my/2+1)`.
    rows: Vec<Complex<f64>>,
    /// Transposed spectra, column-major `(my/2+1) x mx`.
    spec: Vec<Complex<f64>>,
    rscratch: Vec<Complex<f64>>,
    cscratch: Vec<Complex<f64>>,
    /// Row spectra split into real and imaginary parts, `nx` rows of
    /// [`Circulant::planar_len`] (direct x product only), and the product; each with the
    /// offset of its 64-byte aligned start.
    planar_in: (Vec<f64>, usize),
    planar_out: (Vec<f64>, usize),
    /// Never split the transforms over threads (set inside parallel batches: the problems are
    /// the parallel work there, and nested splitting only adds synchronisation).
    serial: bool,
}

impl Circulant {
    /// `entry(i, j)` gives the circulant's first column at `0 <= i < mx`, `0 <= j < my`;
    /// `invert` makes it apply the inverse circulant instead (non-positive eigenvalues are raised
    /// to a small fraction of the largest: only used as a preconditioner then).
    fn new(
        (nx, ny, mx, my): (usize, usize, usize, usize),
        entry: impl Fn(usize, usize) -> f64,
        invert: bool,
    ) -> Circulant {
        let mut rp = RealFftPlanner::<f64>::new();
        let mut cp = FftPlanner::<f64>::new();
        let mut c = Circulant {
            nx: mx,
            ny: my,
            mx,
            my,
            spectrum: vec![1.0; (my / 2 + 1) * mx],
            r2c: rp.plan_fft_forward(my),
            c2r: rp.plan_fft_inverse(my),
            fwd: cp.plan_fft_forward(mx),
            inv: cp.plan_fft_inverse(mx),
            parallel: false,
            direct_x: None,
            arch: crate::simd::arch(),
        };
        // The spectrum of the first column: transform it with a unit "spectrum" and no inverse.
        let mut s = c.scratch();
        let mut first = vec![0.0; mx * my];
        for i in 0..mx {
            for j in 0..my {
                first[i * my + j] = entry(i, j);
            }
        }
        c.forward(&first, &mut s);
        for col in s.spec.chunks_mut(mx) {
            c.fwd.process_with_scratch(col, &mut s.cscratch);
        }
        let scale = 1.0 / (mx as f64 * my as f64);
        c.spectrum = if invert {
            let top = s.spec.iter().map(|z| z.re).fold(0.0, f64::max);
            s.spec
                .iter()
                .map(|z| scale / z.re.max(1e-6 * top))
                .collect()
        } else {
            s.spec.iter().map(|z| z.re * scale).collect()
        };
        c.nx = nx;
        c.ny = ny;
        c.parallel = mx * my >= PARALLEL_MIN_POINTS;
        if nx <= DIRECT_X_MAX_ROWS && mx >= 2 * nx {
            c.direct_x = Some(c.x_offsets(&mut s));
        }
        c
    }

    /// Values per row of the planar spectra: the `nc` real parts padded to a multiple of 8
    /// (whole vectors on every instruction set), then as many imaginary parts.
    fn planar_len(&self) -> usize {
        2 * padded(self.my / 2 + 1)
    }

    /// The table of [`Circulant::direct_x`]: the unnormalised inverse x transform of each
    /// spectrum column, `K(d, c) = sum_k S(k, c) exp(2 pi i k d / mx)`, real because the
    /// circulant is even in x (so `K(d) = K(mx - d)`, and an output row `i` sees input row `k`
    /// through `K(|i - k|)`).
    fn x_offsets(&self, s: &mut CircScratch) -> (Vec<f64>, usize) {
        let nc = self.my / 2 + 1;
        let k = self.x_kernel(self.nx, nc, s);
        let len = self.planar_len();
        let half = len / 2;
        let (mut buf, off) = aligned_zeros(self.nx * len);
        let table = &mut buf[off..off + self.nx * len];
        for (d, row) in k.chunks_exact(nc).enumerate() {
            table[d * len..d * len + nc].copy_from_slice(row);
            table[d * len + half..d * len + half + nc].copy_from_slice(row);
        }
        (buf, off)
    }

    /// `K(d, c) = sum_k S(k, c) exp(2 pi i k d / mx)` for `d < rows` and `c < cols` (row-major,
    /// `cols` per row): the circulant's x direction at each y frequency, real because the
    /// circulant is even in x.
    fn x_kernel(&self, rows: usize, cols: usize, s: &mut CircScratch) -> Vec<f64> {
        let mx = self.mx;
        let mut out = vec![0.0; rows * cols];
        let mut col = vec![Complex::default(); mx];
        for c in 0..cols {
            for (z, &k) in col.iter_mut().zip(&self.spectrum[c * mx..(c + 1) * mx]) {
                *z = Complex::new(k, 0.0);
            }
            self.inv.process_with_scratch(&mut col, &mut s.cscratch);
            for (d, z) in col.iter().take(rows).enumerate() {
                out[d * cols + c] = z.re;
            }
        }
        out
    }

    /// The restriction of this circulant to fields symmetric in y (see [`MirrorConv`]), for
    /// even `ny`, at most [`MIRROR_MAX_ROWS`] rows and [`MIRROR_MAX_COLS`] columns.
    fn mirrored(&self) -> Option<MirrorConv> {
        if self.ny % 2 != 0 || self.nx > MIRROR_MAX_ROWS || self.ny > MIRROR_MAX_COLS {
            return None;
        }
        let nc = self.my / 2;
        let mut s = self.scratch();
        let k = self.x_kernel(self.nx, nc, &mut s);
        Some(MirrorConv::new(self.nx, self.ny, self.my, |d, c| {
            k[d * nc + c]
        }))
    }

    fn scratch(&self) -> CircScratch {
        let nc = self.my / 2 + 1;
        let planar = if self.direct_x.is_some() {
            self.nx * self.planar_len()
        } else {
            0
        };
        CircScratch {
            row_real: vec![0.0; self.my],
            rows: vec![Complex::default(); self.mx * nc],
            spec: vec![Complex::default(); nc * self.mx],
            rscratch: vec![Complex::default(); self.rscratch_len()],
            cscratch: vec![Complex::default(); self.cscratch_len()],
            planar_in: aligned_zeros(planar),
            planar_out: aligned_zeros(planar),
            serial: false,
        }
    }

    fn rscratch_len(&self) -> usize {
        self.r2c.get_scratch_len().max(self.c2r.get_scratch_len())
    }

    fn cscratch_len(&self) -> usize {
        self.fwd
            .get_inplace_scratch_len()
            .max(self.inv.get_inplace_scratch_len())
    }

    fn threads(&self, s: &CircScratch) -> bool {
        self.parallel && !s.serial && rayon::current_num_threads() > 1
    }

    /// Row FFTs of the `nx x ny` field `p` and transposition into `s.spec` (zero-padded to mx).
    fn forward(&self, p: &[f64], s: &mut CircScratch) {
        let (nx, ny, mx, my) = (self.nx, self.ny, self.mx, self.my);
        let nc = my / 2 + 1;
        let row_fft =
            |i: usize, dst: &mut [Complex<f64>], rr: &mut [f64], rs: &mut [Complex<f64>]| {
                let row = &p[i * ny..(i + 1) * ny];
                if row.iter().all(|&v| v == 0.0) {
                    dst.fill(Complex::default());
                    return;
                }
                self.row_forward(row, dst, rr, rs);
            };
        let threads = self.threads(s);
        let rows = &mut s.rows[..nx * nc];
        if threads {
            let rlen = self.rscratch_len();
            rows.par_chunks_mut(nc).enumerate().for_each_init(
                || (vec![0.0; my], vec![Complex::default(); rlen]),
                |(rr, rs), (i, dst)| row_fft(i, dst, rr, rs),
            );
        } else {
            for (i, dst) in rows.chunks_mut(nc).enumerate() {
                row_fft(i, dst, &mut s.row_real, &mut s.rscratch);
            }
        }
        // Transpose in blocks of TILE columns: one cache line of a row feeds TILE columns.
        let rows = &s.rows;
        let gather = |b: usize, cols: &mut [Complex<f64>]| {
            let c0 = b * TILE;
            let width = cols.len() / mx;
            for i in 0..nx {
                let src = &rows[i * nc + c0..i * nc + c0 + width];
                for (k, z) in src.iter().enumerate() {
                    cols[k * mx + i] = *z;
                }
            }
            for k in 0..width {
                cols[k * mx + nx..(k + 1) * mx].fill(Complex::default());
            }
        };
        if threads {
            s.spec
                .par_chunks_mut(TILE * mx)
                .enumerate()
                .for_each(|(b, cols)| gather(b, cols));
        } else {
            for (b, cols) in s.spec.chunks_mut(TILE * mx).enumerate() {
                gather(b, cols);
            }
        }
    }

    /// The real FFT of one row of `ny` values, zero-padded to `my` in `rr`, into `dst` (`my/2 + 1`
    /// bins).
    fn row_forward(
        &self,
        row: &[f64],
        dst: &mut [Complex<f64>],
        rr: &mut [f64],
        rs: &mut [Complex<f64>],
    ) {
        let ny = row.len();
        rr[..ny].copy_from_slice(row);
        rr[ny..].fill(0.0);
        // Lengths are fixed by construction, so the transform cannot fail.
        let _ = self.r2c.process_with_scratch(rr, dst, rs);
    }

    /// The inverse real FFT of one row spectrum (`my/2 + 1` bins, overwritten), cropped to
    /// `out_row` (`ny` values), through `rr`.
    fn row_inverse(
        &self,
        spec: &mut [Complex<f64>],
        out_row: &mut [f64],
        rr: &mut [f64],
        rs: &mut [Complex<f64>],
    ) {
        // The result is real: the DC (and Nyquist) bins have zero imaginary part up to rounding.
        let nc = spec.len();
        spec[0].im = 0.0;
        if self.my % 2 == 0 {
            spec[nc - 1].im = 0.0;
        }
        let _ = self.c2r.process_with_scratch(spec, rr, rs);
        out_row.copy_from_slice(&rr[..out_row.len()]);
    }

    /// The x direction as a direct product in the y-frequency domain: real FFTs of the rows,
    /// then for every output row `i` the sum over input rows `k` of `K(|i - k|, c)` times row
    /// `k`'s spectrum (real times complex, on planar real and imaginary parts: whole vectors
    /// across the frequencies, no transposition), then inverse real FFTs of the rows. The same
    /// linear convolution as the column transforms, at `nx^2` row products instead of
    /// `2 nc` transforms of length `mx` and two transpositions: cheaper for few rows.
    fn apply_direct_x(&self, table: &[f64], p: &[f64], out: &mut [f64], s: &mut CircScratch) {
        let (nx, ny, my) = (self.nx, self.ny, self.my);
        let nc = my / 2 + 1;
        let len = self.planar_len();
        let half = len / 2;
        let (planar_in, planar_out) = (&mut s.planar_in, &mut s.planar_out);
        let planar_in = &mut planar_in.0[planar_in.1..planar_in.1 + nx * len];
        let planar_out = &mut planar_out.0[planar_out.1..planar_out.1 + nx * len];
        // Input rows with a nonzero spectrum (a row of zeros is skipped in the product).
        let mut live = [0usize; DIRECT_X_MAX_ROWS];
        let mut n_live = 0;
        for (i, row) in p.chunks_exact(ny).take(nx).enumerate() {
            if row.iter().all(|&v| v == 0.0) {
                continue;
            }
            live[n_live] = i;
            n_live += 1;
            let spec = &mut s.rows[..nc];
            self.row_forward(row, spec, &mut s.row_real, &mut s.rscratch);
            let (re, im) = planar_in[i * len..(i + 1) * len].split_at_mut(half);
            for ((r, m), z) in re.iter_mut().zip(im.iter_mut()).zip(spec.iter()) {
                *r = z.re;
                *m = z.im;
            }
        }
        self.arch.dispatch(DirectX {
            table,
            input: planar_in,
            rows: &live[..n_live],
            out: planar_out,
            len,
        });
        for (src, out_row) in planar_out.chunks_exact(len).zip(out.chunks_exact_mut(ny)) {
            let spec = &mut s.rows[..nc];
            let (re, im) = src.split_at(half);
            for ((z, &r), &m) in spec.iter_mut().zip(re).zip(im) {
                *z = Complex::new(r, m);
            }
            self.row_inverse(spec, out_row, &mut s.row_real, &mut s.rscratch);
        }
    }

    fn apply(&self, p: &[f64], out: &mut [f64], s: &mut CircScratch) {
        if let Some((table, off)) = &self.direct_x {
            self.apply_direct_x(&table[*off..], p, out, s);
            return;
        }
        let (nx, ny, mx, my) = (self.nx, self.ny, self.mx, self.my);
        let nc = my / 2 + 1;
        self.forward(p, s);
        let threads = self.threads(s);
        let column = |c: usize, col: &mut [Complex<f64>], cs: &mut [Complex<f64>]| {
            self.fwd.process_with_scratch(col, cs);
            for (z, &k) in col.iter_mut().zip(&self.spectrum[c * mx..(c + 1) * mx]) {
                *z *= k;
            }
            self.inv.process_with_scratch(col, cs);
        };
        if threads {
            let clen = self.cscratch_len();
            s.spec.par_chunks_mut(mx).enumerate().for_each_init(
                || vec![Complex::default(); clen],
                |cs, (c, col)| column(c, col, cs),
            );
        } else {
            for (c, col) in s.spec.chunks_mut(mx).enumerate() {
                column(c, col, &mut s.cscratch);
            }
        }
        // Rows back from the transposed spectra, TILE rows at a time (one cache line of a
        // column feeds TILE rows), then the inverse real FFT of each row.
        let spec = &s.spec;
        let rows_ifft = |b: usize,
                         src: &mut [Complex<f64>],
                         dst: &mut [f64],
                         rr: &mut [f64],
                         rs: &mut [Complex<f64>]| {
            let i0 = b * TILE;
            let height = src.len() / nc;
            for c in 0..nc {
                let col = &spec[c * mx + i0..c * mx + i0 + height];
                for (k, z) in col.iter().enumerate() {
                    src[k * nc + c] = *z;
                }
            }
            for (row, out_row) in src.chunks_mut(nc).zip(dst.chunks_mut(ny)) {
                self.row_inverse(row, out_row, rr, rs);
            }
        };
        let rows = &mut s.rows[..nx * nc];
        if threads {
            let rlen = self.rscratch_len();
            rows.par_chunks_mut(TILE * nc)
                .zip(out.par_chunks_mut(TILE * ny))
                .enumerate()
                .for_each_init(
                    || (vec![0.0; my], vec![Complex::default(); rlen]),
                    |(rr, rs), (b, (src, dst))| rows_ifft(b, src, dst, rr, rs),
                );
        } else {
            for (b, (src, dst)) in rows
                .chunks_mut(TILE * nc)
                .zip(out.chunks_mut(TILE * ny))
                .enumerate()
            {
                rows_ifft(b, src, dst, &mut s.row_real, &mut s.rscratch);
            }
        }
    }
}

/// The product of [`Circulant::apply_direct_x`]: `out[i] = sum over k in rows of T[|i - k|] *
/// in[k]` for every row `i` of `out`, on rows of `len` values (a multiple of 8), dispatched to the
/// widest instruction set. Each
/// output value is one chain of fused multiply-adds over `k` in order, whatever the vector width
/// and tiling: the same bits everywhere.
pub(super) struct DirectX<'a> {
    pub(super) table: &'a [f64],
    pub(super) input: &'a [f64],
    /// The input rows taken (ascending).
    pub(super) rows: &'a [usize],
    pub(super) out: &'a mut [f64],
    pub(super) len: usize,
}

/// Row `r` of `len` values of `x`, as vectors.
#[inline(always)]
fn vrow<S: pulp::Simd>(x: &[f64], r: usize, len: usize) -> &[S::f64s] {
    S::as_simd_f64s(&x[r * len..][..len]).0
}

impl pulp::WithSimd for DirectX<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let DirectX {
            table,
            input,
            rows,
            out,
            len,
        } = self;
        let nv = len / crate::simd::lanes::<S>();
        let nx = out.len() / len;
        // Output rows in pairs (each input row's vectors loaded once for both), in tiles of 8,
        // 4, 2 and 1 vectors held in registers over the whole sum.
        let mut i = 0;
        while i < nx {
            let pair = i + 1 < nx;
            let mut v0 = 0;
            macro_rules! tile {
                ($w:expr) => {
                    while nv - v0 >= $w {
                        let mut a0 = [simd.splat_f64s(0.0); $w];
                        let mut a1 = [simd.splat_f64s(0.0); $w];
                        for &k in rows {
                            let x: &[S::f64s; $w] =
                                vrow::<S>(input, k, len)[v0..v0 + $w].try_into().unwrap();
                            let t0: &[S::f64s; $w] = vrow::<S>(table, i.abs_diff(k), len)
                                [v0..v0 + $w]
                                .try_into()
                                .unwrap();
                            for v in 0..$w {
                                a0[v] = simd.mul_add_f64s(t0[v], x[v], a0[v]);
                            }
                            if pair {
                                let t1: &[S::f64s; $w] = vrow::<S>(table, (i + 1).abs_diff(k), len)
                                    [v0..v0 + $w]
                                    .try_into()
                                    .unwrap();
                                for v in 0..$w {
                                    a1[v] = simd.mul_add_f64s(t1[v], x[v], a1[v]);
                                }
                            }
                        }
                        let o0 = S::as_mut_simd_f64s(&mut out[i * len..][..len]).0;
                        o0[v0..v0 + $w].copy_from_slice(&a0);
                        if pair {
                            let o1 = S::as_mut_simd_f64s(&mut out[(i + 1) * len..][..len]).0;
                            o1[v0..v0 + $w].copy_from_slice(&a1);
                        }
                        v0 += $w;
                    }
                };
            }
            tile!(8);
            tile!(4);
            tile!(2);
            tile!(1);
            i += 2;
        }
    }
}

/// The influence operator of one grid and modulus: coefficients, the zero-padded FFT convolution
/// (a period of at least `2nx x 2ny`, exact linear convolution) and a preconditioner. Immutable once built, so it is
/// shared between threads; the mutable buffers are in [`ConvScratch`].
///
/// The preconditioner is the inverse of Strang's circulant approximation of the block-Toeplitz
/// matrix (the kernel folded periodically onto `nx x ny`, or onto the power of two just above
/// it, the field zero-padded), an FFT-based approximate inverse of
/// the influence operator in the spirit of Vollebregt's BCCG (J. Comput. Phys. 257, 2014).
pub(crate) struct Kernel {
    pub(crate) grid: Grid,
    pub(crate) e_star: f64,
    /// Love coefficients by offset, `di * ny + dj`.
    pub(crate) coeff: Vec<f64>,
    conv: Circulant,
    precond: Circulant,
    /// The product and the preconditioner on symmetric fields (even `ny`, at most
    /// [`MIRROR_MAX_ROWS`] rows and [`MIRROR_MAX_COLS`] columns): see [`Mirrored`].
    mirror: Option<(MirrorConv, MirrorConv)>,
}

/// Work buffers of one [`Kernel`].
pub(crate) struct ConvScratch {
    conv: CircScratch,
    precond: CircScratch,
    /// Empty without mirrored operators.
    mirror: MirrorScratch,
}

/// What the conjugate-gradient solve needs of an influence operator: the product, the
/// preconditioner and direct sums of a few columns, on its unknowns.
pub(crate) trait Influence {
    /// `out = A p`.
    fn apply(&self, p: &[f64], out: &mut [f64], s: &mut ConvScratch);
    /// `out = C^-1 r`.
    fn precondition(&self, r: &[f64], out: &mut [f64], s: &mut ConvScratch);
    /// `out += A d` for a sparse `d` of `(index, value)` pairs.
    fn add_sparse(&self, d: &[(usize, f64)], out: &mut [f64]);
    /// Contact area of one unknown (m^2): the force is this times the sum of the pressures.
    fn unknown_area(&self) -> f64;
    /// Combined modulus (Pa).
    fn e_star(&self) -> f64;
}

/// A [`Kernel`] on fields symmetric across the rolling direction, `p(i, j) = p(i, ny - 1 - j)`:
/// the unknowns are the half `j >= ny/2` (`nx x ny/2`, row-major), each standing for itself and
/// its mirror image (see [`super::mirror`]).
pub(crate) struct Mirrored<'a> {
    kernel: &'a Kernel,
    conv: &'a MirrorConv,
    precond: &'a MirrorConv,
}

impl Kernel {
    pub(crate) fn new(grid: Grid, e_star: f64) -> Result<Kernel> {
        grid.validate()?;
        check_positive("e_star", e_star)?;
        let (nx, ny) = (grid.nx, grid.ny);
        let coeff = finite_coefficients(&grid, e_star)?;
        // Circulant embedding of the even kernel on a period m >= 2n: offset i or m - i; the
        // offsets n to m - n never occur in the linear convolution: 0.
        let fold_pad = |i: usize, n: usize, m: usize| -> Option<usize> {
            if i < n {
                Some(i)
            } else if i > m - n {
                Some(m - i)
            } else {
                None
            }
        };
        let (mx, my) = (fast_period(2 * nx), fast_period(2 * ny));
        let padded_entry = |i: usize, j: usize| match (fold_pad(i, nx, mx), fold_pad(j, ny, my)) {
            (Some(a), Some(b)) => coeff[a * ny + b],
            _ => 0.0,
        };
        let conv = Circulant::new((nx, ny, mx, my), padded_entry, false);
        // The preconditioner: the inverse of the periodic kernel on a period q >= n (the field
        // zero-padded to it; any such q gives a symmetric positive definite preconditioner).
        let (qx, qy) = (fast_period(nx), fast_period(ny));
        let fold_per = |i: usize, q: usize| i.min(q - i);
        let precond = Circulant::new(
            (nx, ny, qx, qy),
            |i, j| coeff[fold_per(i, qx) * ny + fold_per(j, qy)],
            true,
        );
        let mirror = conv.mirrored().zip(precond.mirrored());
        Ok(Kernel {
            grid,
            e_star,
            coeff,
            conv,
            precond,
            mirror,
        })
    }

    pub(crate) fn scratch(&self) -> ConvScratch {
        ConvScratch {
            conv: self.conv.scratch(),
            precond: self.precond.scratch(),
            mirror: match &self.mirror {
                Some((c, p)) => MirrorScratch::new(&[c, p]),
                None => MirrorScratch::new(&[]),
            },
        }
    }

    /// This operator on symmetric fields, when the grid allows it.
    pub(crate) fn mirrored(&self) -> Option<Mirrored<'_>> {
        self.mirror.as_ref().map(|(conv, precond)| Mirrored {
            kernel: self,
            conv,
            precond,
        })
    }

    /// Work buffers whose transforms always run on the calling thread.
    pub(crate) fn serial_scratch(&self) -> ConvScratch {
        let mut s = self.scratch();
        s.conv.serial = true;
        s.precond.serial = true;
        s
    }

    /// `out = A p` (deflections in m for pressures in Pa), both of length `nx * ny`.
    pub(crate) fn apply(&self, p: &[f64], out: &mut [f64], s: &mut ConvScratch) {
        self.conv.apply(p, out, &mut s.conv);
    }

    /// `out = C^-1 r`, the approximate inverse of the influence operator (Pa for m).
    pub(crate) fn precondition(&self, r: &[f64], out: &mut [f64], s: &mut ConvScratch) {
        self.precond.apply(r, out, &mut s.precond);
    }

    /// `out += A d` for a sparse `d` given as `(index, value)` pairs, by direct summation.
    pub(crate) fn add_sparse(&self, d: &[(usize, f64)], out: &mut [f64]) {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        for &(k, v) in d {
            let (ki, kj) = (k / ny, k % ny);
            for i in 0..nx {
                let krow = &self.coeff[ki.abs_diff(i) * ny..(ki.abs_diff(i) + 1) * ny];
                let o = &mut out[i * ny..(i + 1) * ny];
                // Columns left of kj see the kernel row reversed, the others see it in order.
                let (left, right) = o.split_at_mut(kj);
                for (oj, &c) in left.iter_mut().rev().zip(&krow[1..]) {
                    *oj += v * c;
                }
                for (oj, &c) in right.iter_mut().zip(krow) {
                    *oj += v * c;
                }
            }
        }
    }
}

impl Influence for Kernel {
    fn apply(&self, p: &[f64], out: &mut [f64], s: &mut ConvScratch) {
        Kernel::apply(self, p, out, s);
    }

    fn precondition(&self, r: &[f64], out: &mut [f64], s: &mut ConvScratch) {
        Kernel::precondition(self, r, out, s);
    }

    fn add_sparse(&self, d: &[(usize, f64)], out: &mut [f64]) {
        Kernel::add_sparse(self, d, out);
    }

    fn unknown_area(&self) -> f64 {
        self.grid.element_area()
    }

    fn e_star(&self) -> f64 {
        self.e_star
    }
}

impl Influence for Mirrored<'_> {
    fn apply(&self, p: &[f64], out: &mut [f64], s: &mut ConvScratch) {
        let arch = self.kernel.conv.arch;
        self.conv.apply(arch, p, out, &mut s.mirror);
    }

    fn precondition(&self, r: &[f64], out: &mut [f64], s: &mut ConvScratch) {
        let arch = self.kernel.conv.arch;
        self.precond.apply(arch, r, out, &mut s.mirror);
    }

    /// Each unknown `(i, k)` stands for the elements `(i, ny/2 + k)` and `(i, ny/2 - 1 - k)`: at
    /// `(i', k')` the first is `|k' - k|` columns away and the second `k' + k + 1`. Contiguous
    /// runs of the kernel row each (the mirror image's in order), and inlined into the
    /// dispatched solve, so that they are vectorised at its width.
    #[inline(always)]
    fn add_sparse(&self, d: &[(usize, f64)], out: &mut [f64]) {
        let Grid { nx, ny, .. } = self.kernel.grid;
        let nh = ny / 2;
        for &(k, v) in d {
            let (ki, kk) = (k / nh, k % nh);
            for i in 0..nx {
                let krow = &self.kernel.coeff[ki.abs_diff(i) * ny..(ki.abs_diff(i) + 1) * ny];
                let o = &mut out[i * nh..(i + 1) * nh];
                for (om, &c) in o.iter_mut().zip(&krow[kk + 1..kk + 1 + nh]) {
                    *om += v * c;
                }
                let (left, right) = o.split_at_mut(kk);
                for (om, &c) in left.iter_mut().rev().zip(&krow[1..]) {
                    *om += v * c;
                }
                for (om, &c) in right.iter_mut().zip(krow) {
                    *om += v * c;
                }
            }
        }
    }

    fn unknown_area(&self) -> f64 {
        2.0 * self.kernel.grid.element_area()
    }

    fn e_star(&self) -> f64 {
        self.kernel.e_star
    }
}

#[cfg(test)]
mod tests;
