//! Numerical core of wheelflat_rs.
//!
//! The method is that of Baeza, Roda, Carballeira and Giner, "Railway train-track dynamics for
//! wheelflats with improved contact models", Nonlinear Dynamics 45 (2006) 385-397, with the
//! corrected equations and sign conventions of the project's physics reference. SI units
//! throughout (m, N, Pa, s, kg).
//!
//! - [`contact`]: Love's rectangle influence coefficients, the Hertz solution and Kalker's normal
//!   contact problem (NORM active set and FFT-accelerated conjugate gradients).
//! - [`geometry`]: wheel-flat shapes, the irregularity function and the 3-D undeformed gap.
//! - [`simd`]: the run-time instruction-set dispatch of the vector kernels (`WHEELFLAT_SIMD`).
//! - [`track`], [`vehicle`], [`integrate`], [`model`]: the coupled vehicle-track model and its
//!   Runge-Kutta integrators.
//!
//! Everything a caller can get wrong is reported as an [`Error`]; nothing here panics on user input.

pub mod cancel;
pub mod contact;
pub mod error;
pub mod geometry;
pub mod integrate;
pub mod limits;
pub mod model;
pub mod simd;
pub mod track;
pub mod vehicle;

pub use error::{Error, Result};
