//! Love's influence coefficients of a uniformly loaded rectangle ([`super`]): the deflection at
//! an offset from the centre of an element carrying unit pressure,
//!
//! ```text
//! A(x, y) = [G(x+a, y+b) - G(x+a, y-b) - G(x-a, y+b) + G(x-a, y-b)] / (pi E*)
//! G(X, Y) = X asinh(Y/|X|) + Y asinh(X/|Y|)      (each term 0 when its prefactor is 0)
//! ```
//!
//! one coefficient at a time, for every index offset of a grid (the convolution kernel), and as
//! the dense matrix.

use crate::contact::material::Grid;
use crate::error::{check_positive, Error, Result};
use faer::Mat;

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
///
/// The corners of the offset elements lie on the lattice `((i + 1/2) dx, (j + 1/2) dy)`, and `G` is
/// odd in each argument, so `G` is evaluated once per lattice point (`(nx+1)(ny+1)` evaluations
/// instead of `4 nx ny`); each coefficient is the same four-corner sum as [`love_coefficient`].
pub(crate) fn kernel_coefficients(grid: &Grid, e_star: f64) -> Vec<f64> {
    let (nx, ny) = (grid.nx, grid.ny);
    // gl[(i+1) * (ny+1) + (j+1)] = G((i + 1/2) dx, (j + 1/2) dy) for i, j in -1..n.
    let w = ny + 1;
    let mut gl = vec![0.0; (nx + 1) * w];
    for i in 0..=nx {
        for j in 0..=ny {
            let x = (i as f64 - 0.5) * grid.dx;
            let y = (j as f64 - 0.5) * grid.dy;
            gl[i * w + j] = love_g(x, y);
        }
    }
    let scale = 1.0 / (std::f64::consts::PI * e_star);
    let mut c = Vec::with_capacity(grid.len());
    for di in 0..nx {
        for dj in 0..ny {
            // Corners x + a = (di + 1/2) dx -> lattice di + 1, x - a -> di; same in y.
            let v = gl[(di + 1) * w + dj + 1] - gl[(di + 1) * w + dj] - gl[di * w + dj + 1]
                + gl[di * w + dj];
            c.push(v * scale);
        }
    }
    c
}

/// [`kernel_coefficients`], refused when any is not finite (elements so thin that Love's
/// formulas overflow).
pub(super) fn finite_coefficients(grid: &Grid, e_star: f64) -> Result<Vec<f64>> {
    let c = kernel_coefficients(grid, e_star);
    if c.iter().all(|v| v.is_finite()) {
        Ok(c)
    } else {
        Err(Error::invalid(
            "dx, dy",
            format!("{:e} m, {:e} m", grid.dx, grid.dy),
            "element sizes whose influence coefficients are finite",
        ))
    }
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
    let c = finite_coefficients(grid, e_star)?;
    let ny = grid.ny;
    Ok(Mat::from_fn(n, n, |r, s| {
        let di = (r / ny).abs_diff(s / ny);
        let dj = (r % ny).abs_diff(s % ny);
        c[di * ny + dj]
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_dense_matrix_is_refused_above_its_limit_before_allocation() {
        // 91 x 91 = 8281 elements: 549 MB dense, above the 8192-element limit.
        let grid = Grid::new(91, 91, 1e-4, 1e-4).unwrap();
        let e = influence_matrix(&grid, 1e11).unwrap_err().to_string();
        assert!(e.contains("at most 8192 elements"), "{e}");
        let small = Grid::new(3, 2, 1e-4, 2e-4).unwrap();
        assert_eq!(influence_matrix(&small, 1e11).unwrap().nrows(), 6);
    }
}
