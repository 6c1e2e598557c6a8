//! Material and grid of the contact problem.
//!
//! Combined modulus of two elastic half-spaces (physics reference, sec. 1; Johnson, Contact
//! Mechanics, eq. 4.22): `1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2`. Steel on steel (210 GPa, 0.3)
//! gives E* = 115.4 GPa.
//!
//! The potential contact area (PCA) is a rectangle of `nx x ny` equal elements of size `dx x dy`;
//! element `(i, j)` (i along x, the rolling direction; j along y, lateral) is stored at the flat index
//! `k = i * ny + j`.

use crate::error::{check_positive, Error, Result};

/// Young's modulus of wheel and rail steel (Pa).
pub const STEEL_E: f64 = 210e9;
/// Poisson's ratio of wheel and rail steel.
pub const STEEL_NU: f64 = 0.3;

/// Largest number of elements of a grid (keeps every buffer size far from overflow).
pub const MAX_ELEMENTS: usize = 1 << 24;

/// Largest element aspect ratio `dx / dy` (and its inverse).
const MAX_ASPECT: f64 = 1e6;

/// Memory of a normal solve per grid element (bytes): the field buffers of the conjugate-
/// gradient solve and the zero-padded transforms (four times the grid, complex).
const BYTES_PER_ELEMENT: f64 = 320.0;

/// Refuses an `nx x ny` grid of more than [`MAX_ELEMENTS`] elements or of a solve above the
/// memory budget ([`crate::limits`]), before anything of its size is allocated (the product is
/// formed without overflow).
pub fn check_grid_size(nx: usize, ny: usize) -> Result<()> {
    let n = nx.checked_mul(ny).filter(|&n| n <= MAX_ELEMENTS);
    let Some(n) = n else {
        return Err(Error::invalid(
            "nx*ny",
            format!("{nx} x {ny} = {} elements", nx as f64 * ny as f64),
            format!("at most {MAX_ELEMENTS} elements"),
        ));
    };
    crate::limits::check_memory(
        "nx*ny",
        &format!("{nx} x {ny} elements"),
        n as f64 * BYTES_PER_ELEMENT,
        "use a coarser grid",
    )
}

fn check_poisson(param: &str, nu: f64) -> Result<()> {
    if nu.is_finite() && nu > -1.0 && nu < 0.5 {
        Ok(())
    } else {
        Err(Error::invalid(param, nu, "a Poisson's ratio in (-1, 0.5)"))
    }
}

/// Combined (plane-strain) modulus E* of two elastic bodies, in Pa.
pub fn combined_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> Result<f64> {
    check_positive("E1", e1)?;
    check_poisson("nu1", nu1)?;
    check_positive("E2", e2)?;
    check_poisson("nu2", nu2)?;
    Ok(1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2))
}

/// A uniform grid of `nx x ny` rectangular elements of size `dx x dy` (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// Number of elements along x (rolling direction).
    pub nx: usize,
    /// Number of elements along y (lateral direction).
    pub ny: usize,
    /// Element size along x (m).
    pub dx: f64,
    /// Element size along y (m).
    pub dy: f64,
}

impl Grid {
    /// Checked constructor: at least one element each way, positive finite spacings.
    pub fn new(nx: usize, ny: usize, dx: f64, dy: f64) -> Result<Grid> {
        if nx == 0 {
            return Err(Error::invalid("nx", nx, "at least 1 element"));
        }
        if ny == 0 {
            return Err(Error::invalid("ny", ny, "at least 1 element"));
        }
        check_grid_size(nx, ny)?;
        check_positive("dx", dx)?;
        check_positive("dy", dy)?;
        let aspect = dx / dy;
        if !(1.0 / MAX_ASPECT..=MAX_ASPECT).contains(&aspect) {
            return Err(Error::invalid(
                "dx/dy",
                format!("{dx:e} m / {dy:e} m = {aspect:e}"),
                format!(
                    "an element aspect ratio in [1/{MAX_ASPECT:e}, {MAX_ASPECT:e}] (Love's \
                     coefficients lose their digits beyond)"
                ),
            ));
        }
        Ok(Grid { nx, ny, dx, dy })
    }

    /// Re-checks a grid built by struct literal (its fields are public).
    pub(crate) fn validate(&self) -> Result<()> {
        Grid::new(self.nx, self.ny, self.dx, self.dy).map(|_| ())
    }

    /// Number of elements `nx * ny`.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Always false: a valid grid has at least one element.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Area of one element `dx * dy` (m^2).
    pub fn element_area(&self) -> f64 {
        self.dx * self.dy
    }

    /// True when element `k` lies on the border of the PCA.
    pub(crate) fn on_border(&self, k: usize) -> bool {
        let (i, j) = (k / self.ny, k % self.ny);
        i == 0 || j == 0 || i + 1 == self.nx || j + 1 == self.ny
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steel_on_steel() {
        let e = combined_modulus(STEEL_E, STEEL_NU, STEEL_E, STEEL_NU).unwrap();
        assert!((e - 115.384_615_384_615_38e9).abs() < 1e-3 * 1e9, "{e}");
        assert!(combined_modulus(-1.0, 0.3, 1.0, 0.3).is_err());
        assert!(combined_modulus(1.0, 0.5, 1.0, 0.3).is_err());
        assert!(combined_modulus(1.0, 0.3, 1.0, f64::NAN).is_err());
        // The open range (-1, 0.5) of Poisson's ratio, for either body, and a dissimilar pair
        // from the formula's own terms.
        for nu in [-1.0, 0.5, -1.5] {
            assert!(combined_modulus(1.0, nu, 1.0, 0.3).is_err(), "{nu}");
            assert!(combined_modulus(1.0, 0.3, 1.0, nu).is_err(), "{nu}");
        }
        assert!(combined_modulus(1.0, -0.999, 1.0, 0.499).is_ok());
        let e = combined_modulus(210e9, 0.3, 70e9, 0.33).unwrap();
        let want = 1.0 / (0.91 / 210e9 + (1.0 - 0.33 * 0.33) / 70e9);
        assert!((e - want).abs() < 1e-12 * want, "{e}");
    }

    #[test]
    fn grid_checks() {
        assert!(Grid::new(0, 3, 1.0, 1.0).is_err());
        assert!(Grid::new(3, 3, 0.0, 1.0).is_err());
        assert!(Grid::new(3, 3, 1.0, f64::INFINITY).is_err());
        let g = Grid::new(3, 4, 2.0, 0.5).unwrap();
        assert_eq!(g.len(), 12);
        assert_eq!(g.element_area(), 1.0);
        assert!(g.on_border(0) && g.on_border(11) && !g.on_border(5) && g.on_border(4));
        assert!(!g.is_empty());
        // Every element of two grids, from its row and column: the first and last of each.
        for (nx, ny) in [(3, 4), (5, 7), (1, 6)] {
            let g = Grid::new(nx, ny, 1.0, 1.0).unwrap();
            for i in 0..nx {
                for j in 0..ny {
                    let edge = i == 0 || j == 0 || i == nx - 1 || j == ny - 1;
                    assert_eq!(g.on_border(i * ny + j), edge, "{nx} x {ny}: ({i}, {j})");
                }
            }
        }
    }
}
