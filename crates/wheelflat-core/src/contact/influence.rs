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
//! with zero-padded real FFTs of size `2nx x 2ny` (no periodic wrap-around). Because the kernel is
//! even in both directions, its circulant embedding has a real spectrum, so one real multiply per
//! frequency suffices.

use std::sync::Arc;

use faer::Mat;
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

use super::material::Grid;
use crate::error::{check_positive, Error, Result};

/// Largest grid for which the dense matrix is built (its size is `(nx*ny)^2` doubles).
const MAX_DENSE: usize = 8192;

fn g_term(x: f64, y: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        x * (y / x.abs()).asinh()
    }
}

fn love_g(x: f64, y: f64) -> f64 {
    g_term(x, y) + g_term(y, x)
}

/// Deflection at offset `(x, y)` from the centre of a `dx x dy` element carrying unit pressure,
/// for combined modulus `e_star`.
pub fn love_coefficient(x: f64, y: f64, dx: f64, dy: f64, e_star: f64) -> f64 {
    let (a, b) = (0.5 * dx, 0.5 * dy);
    (love_g(x + a, y + b) - love_g(x + a, y - b) - love_g(x - a, y + b) + love_g(x - a, y - b))
        / (std::f64::consts::PI * e_star)
}

/// Coefficients for the index offsets `(di, dj)`, `0 <= di < nx`, `0 <= dj < ny`, at `di * ny + dj`.
pub(crate) fn kernel_coefficients(grid: &Grid, e_star: f64) -> Vec<f64> {
    let mut c = Vec::with_capacity(grid.len());
    for di in 0..grid.nx {
        for dj in 0..grid.ny {
            c.push(love_coefficient(
                di as f64 * grid.dx,
                dj as f64 * grid.dy,
                grid.dx,
                grid.dy,
                e_star,
            ));
        }
    }
    c
}

/// Dense influence matrix `A` (`nx*ny` square, symmetric positive definite), flat index
/// `k = i * ny + j`: deflection at element J per unit pressure (Pa) on element I, in m/Pa.
pub fn influence_matrix(grid: &Grid, e_star: f64) -> Result<Mat<f64>> {
    grid.validate()?;
    check_positive("e_star", e_star)?;
    let n = grid.len();
    if n > MAX_DENSE {
        return Err(Error::invalid(
            "nx*ny",
            n,
            format!("at most {MAX_DENSE} elements for the dense influence matrix"),
        ));
    }
    let c = kernel_coefficients(grid, e_star);
    let ny = grid.ny;
    Ok(Mat::from_fn(n, n, |r, s| {
        let di = (r / ny).abs_diff(s / ny);
        let dj = (r % ny).abs_diff(s % ny);
        c[di * ny + dj]
    }))
}

/// The influence operator of one grid and modulus: coefficients, FFT plans and the kernel spectrum.
/// Immutable once built, so it is shared between threads; the mutable buffers are in [`ConvScratch`].
pub(crate) struct Kernel {
    pub(crate) grid: Grid,
    pub(crate) e_star: f64,
    /// Love coefficients by offset, `di * ny + dj`.
    pub(crate) coeff: Vec<f64>,
    /// Real spectrum of the circulant embedding, column-major `(ny+1) x 2nx`, scaled by 1/(4 nx ny).
    spectrum: Vec<f64>,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
}

/// Work buffers of one [`Kernel`] convolution.
pub(crate) struct ConvScratch {
    row_real: Vec<f64>,
    row_cplx: Vec<Complex<f64>>,
    spec: Vec<Complex<f64>>,
    rscratch: Vec<Complex<f64>>,
    cscratch: Vec<Complex<f64>>,
}

impl Kernel {
    pub(crate) fn new(grid: Grid, e_star: f64) -> Result<Kernel> {
        grid.validate()?;
        check_positive("e_star", e_star)?;
        let (nx, ny) = (grid.nx, grid.ny);
        let coeff = kernel_coefficients(&grid, e_star);
        let mut rp = RealFftPlanner::<f64>::new();
        let mut cp = FftPlanner::<f64>::new();
        let mut k = Kernel {
            grid,
            e_star,
            coeff,
            spectrum: Vec::new(),
            r2c: rp.plan_fft_forward(2 * ny),
            c2r: rp.plan_fft_inverse(2 * ny),
            fwd: cp.plan_fft_forward(2 * nx),
            inv: cp.plan_fft_inverse(2 * nx),
        };
        // Circulant embedding of the even kernel: c[i][j] = K(|i'|, |j'|) with i' the signed
        // offset (i or i - 2nx); the Nyquist row and column (offset nx, ny) do not occur: 0.
        let mut s = k.scratch();
        let fold = |i: usize, n: usize| -> Option<usize> {
            if i < n {
                Some(i)
            } else if i == n {
                None
            } else {
                Some(2 * n - i)
            }
        };
        for i in 0..2 * nx {
            for j in 0..2 * ny {
                s.row_real[j] = match (fold(i, nx), fold(j, ny)) {
                    (Some(a), Some(b)) => k.coeff[a * ny + b],
                    _ => 0.0,
                };
            }
            k.row_forward(i, &mut s);
        }
        k.fwd.process_with_scratch(&mut s.spec, &mut s.cscratch);
        let scale = 1.0 / (4.0 * nx as f64 * ny as f64);
        k.spectrum = s.spec.iter().map(|z| z.re * scale).collect();
        Ok(k)
    }

    pub(crate) fn scratch(&self) -> ConvScratch {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        ConvScratch {
            row_real: vec![0.0; 2 * ny],
            row_cplx: vec![Complex::default(); ny + 1],
            spec: vec![Complex::default(); (ny + 1) * 2 * nx],
            rscratch: vec![
                Complex::default();
                self.r2c.get_scratch_len().max(self.c2r.get_scratch_len())
            ],
            cscratch: vec![
                Complex::default();
                self.fwd
                    .get_inplace_scratch_len()
                    .max(self.inv.get_inplace_scratch_len())
            ],
        }
    }

    /// Real FFT of `s.row_real` into column-major row `i` of `s.spec`.
    fn row_forward(&self, i: usize, s: &mut ConvScratch) {
        let nx2 = 2 * self.grid.nx;
        // Lengths are fixed by construction, so the transform cannot fail.
        let _ = self
            .r2c
            .process_with_scratch(&mut s.row_real, &mut s.row_cplx, &mut s.rscratch);
        for (c, z) in s.row_cplx.iter().enumerate() {
            s.spec[c * nx2 + i] = *z;
        }
    }

    /// `out = A p` (deflections in m for pressures in Pa), both of length `nx * ny`.
    pub(crate) fn apply(&self, p: &[f64], out: &mut [f64], s: &mut ConvScratch) {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        let nx2 = 2 * nx;
        for i in 0..nx {
            let row = &p[i * ny..(i + 1) * ny];
            if row.iter().all(|&v| v == 0.0) {
                for c in 0..=ny {
                    s.spec[c * nx2 + i] = Complex::default();
                }
                continue;
            }
            s.row_real[..ny].copy_from_slice(row);
            s.row_real[ny..].fill(0.0);
            self.row_forward(i, s);
        }
        for c in 0..=ny {
            s.spec[c * nx2 + nx..(c + 1) * nx2].fill(Complex::default());
        }
        self.fwd.process_with_scratch(&mut s.spec, &mut s.cscratch);
        for (z, &k) in s.spec.iter_mut().zip(&self.spectrum) {
            *z *= k;
        }
        self.inv.process_with_scratch(&mut s.spec, &mut s.cscratch);
        for i in 0..nx {
            for (c, z) in s.row_cplx.iter_mut().enumerate() {
                *z = s.spec[c * nx2 + i];
            }
            // The result is real: the DC and Nyquist bins have zero imaginary part up to rounding.
            s.row_cplx[0].im = 0.0;
            s.row_cplx[ny].im = 0.0;
            let _ =
                self.c2r
                    .process_with_scratch(&mut s.row_cplx, &mut s.row_real, &mut s.rscratch);
            out[i * ny..(i + 1) * ny].copy_from_slice(&s.row_real[..ny]);
        }
    }

    /// `out += A d` for a sparse `d` given as `(index, value)` pairs, by direct summation.
    pub(crate) fn add_sparse(&self, d: &[(usize, f64)], out: &mut [f64]) {
        let (nx, ny) = (self.grid.nx, self.grid.ny);
        for &(k, v) in d {
            let (ki, kj) = (k / ny, k % ny);
            for i in 0..nx {
                let base = ki.abs_diff(i) * ny;
                let o = &mut out[i * ny..(i + 1) * ny];
                for (j, oj) in o.iter_mut().enumerate() {
                    *oj += v * self.coeff[base + kj.abs_diff(j)];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_of_a_square() {
        // physics reference check: u = p 8 a asinh(1) / (pi E*) at the centre of a square of side 2a.
        let (a, e) = (1e-3, 1e11);
        let u = love_coefficient(0.0, 0.0, 2.0 * a, 2.0 * a, e);
        let expect = 8.0 * a * 1f64.asinh() / (std::f64::consts::PI * e);
        assert!((u - expect).abs() < 1e-14 * expect, "{u} {expect}");
    }

    #[test]
    fn far_field_is_a_point_load() {
        // Far away the rectangle acts as a point force P = p dx dy: u = P / (pi E* r).
        let (dx, dy, e) = (1e-3, 2e-3, 1e11);
        let r = 0.5;
        let u = love_coefficient(r * 0.6, r * 0.8, dx, dy, e);
        let point = dx * dy / (std::f64::consts::PI * e * r);
        assert!((u - point).abs() < 1e-5 * point, "{u} {point}");
    }

    #[test]
    fn fft_matches_dense() {
        for &(nx, ny) in &[(1, 1), (1, 5), (4, 1), (5, 7), (8, 6)] {
            let grid = Grid::new(nx, ny, 1e-3, 0.7e-3).unwrap();
            let a = influence_matrix(&grid, 1e11).unwrap();
            let k = Kernel::new(grid, 1e11).unwrap();
            let mut s = k.scratch();
            let p: Vec<f64> = (0..grid.len())
                .map(|i| ((i * 7919) % 13) as f64 * 1e6)
                .collect();
            let mut out = vec![0.0; grid.len()];
            k.apply(&p, &mut out, &mut s);
            let mut sparse = vec![0.0; grid.len()];
            let pairs: Vec<(usize, f64)> = p.iter().copied().enumerate().collect();
            k.add_sparse(&pairs, &mut sparse);
            for r in 0..grid.len() {
                let dense: f64 = (0..grid.len()).map(|c| a[(r, c)] * p[c]).sum();
                assert!(
                    (out[r] - dense).abs() < 1e-12 * dense.abs().max(1e-9),
                    "{nx}x{ny}"
                );
                assert!((sparse[r] - dense).abs() < 1e-12 * dense.abs().max(1e-9));
            }
        }
    }
}
