//! Bindings of the core's geometry: the class `FlatGeometry` wrapping `WheelFlat`, and the flat
//! contact solves on fitted PCAs (`flat_contact`, `flat_contact_table`).

use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use wheelflat_core::contact::{Load, SolveOptions};
use wheelflat_core::geometry::flat_contact::{
    contact_table_cancellable, FlatContact, FlatContactOptions, FlatContactSolver,
};
use wheelflat_core::geometry::{FlatShape, LateralGap, LateralLaw, SurfaceGrid, WheelFlat, Window};
use wheelflat_core::Error;

use crate::errors::{interruptible, py_result, without_gil};

/// A wheel flat on a crowned rail (the compiled core of the Python flat classes).
#[pyclass(module = "wheelflat_rs._core", frozen)]
pub struct FlatGeometry {
    pub(crate) inner: WheelFlat,
}

fn need(name: &str, v: Option<f64>) -> PyResult<f64> {
    v.ok_or_else(|| {
        PyErr::from(crate::errors::CoreError(Error::invalid(
            name, "None", "a number",
        )))
    })
}

fn slice<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice().map_err(|_| {
        PyErr::from(crate::errors::CoreError(Error::invalid(
            name,
            "a non-contiguous array",
            "a C-contiguous float64 array",
        )))
    })
}

/// The lateral law of a `lateral` argument: True ("scaled"), False ("uniform") or a law's name.
fn lateral_law(lateral: &Bound<'_, PyAny>) -> PyResult<LateralLaw> {
    if let Ok(b) = lateral.cast::<pyo3::types::PyBool>() {
        return Ok(if b.is_true() {
            LateralLaw::ScaledDepth
        } else {
            LateralLaw::Uniform
        });
    }
    match lateral.extract::<String>() {
        Ok(name) => py_result(LateralLaw::from_name(&name)),
        Err(_) => py_result(Err(Error::invalid(
            "lateral",
            lateral
                .repr()
                .map_or_else(|_| "?".into(), |r| r.to_string()),
            "True, False or one of \"uniform\", \"scaled\", \"ground\"",
        ))),
    }
}

#[pymethods]
impl FlatGeometry {
    /// `kind` is one of "fresh", "rounded", "intermediate", "cosine", "sampled", "surface";
    /// `lateral` is True ("scaled"), False ("uniform"), "scaled", "uniform" or "ground". A
    /// "surface" takes `xi`, `eta` and the 2-D `removal` (m).
    #[new]
    #[pyo3(signature = (kind, depth=None, length=None, wheel_radius=0.5, rail_radius=0.3,
                        lateral=None, xi=None, z=None, eta=None, removal=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        kind: &str,
        depth: Option<f64>,
        length: Option<f64>,
        wheel_radius: f64,
        rail_radius: f64,
        lateral: Option<&Bound<'_, PyAny>>,
        xi: Option<PyReadonlyArray1<'_, f64>>,
        z: Option<PyReadonlyArray1<'_, f64>>,
        eta: Option<PyReadonlyArray1<'_, f64>>,
        removal: Option<PyReadonlyArray2<'_, f64>>,
    ) -> PyResult<Self> {
        let law = match lateral {
            Some(l) => lateral_law(l)?,
            None if matches!(kind, "sampled" | "surface") => LateralLaw::Uniform,
            None => LateralLaw::ScaledDepth,
        };
        let shape = match kind {
            "fresh" => FlatShape::Fresh {
                depth: need("depth", depth)?,
            },
            "rounded" => FlatShape::Rounded {
                depth: need("depth", depth)?,
                length: need("length", length)?,
            },
            "intermediate" => FlatShape::Intermediate {
                depth: need("depth", depth)?,
                length: need("length", length)?,
            },
            "cosine" => FlatShape::Cosine {
                depth: need("depth", depth)?,
                length: need("length", length)?,
            },
            "sampled" => {
                let (Some(xi), Some(z)) = (xi, z) else {
                    return py_result(Err(Error::invalid(
                        "xi, z",
                        "None",
                        "both arrays for a sampled perimeter",
                    )));
                };
                py_result(FlatShape::sampled(
                    slice("xi", &xi)?,
                    slice("z", &z)?,
                    wheel_radius,
                ))?
            }
            "surface" => {
                let (Some(xi), Some(eta), Some(removal)) = (xi, eta, removal) else {
                    return py_result(Err(Error::invalid(
                        "xi, eta, removal",
                        "None",
                        "the three arrays of a sampled surface",
                    )));
                };
                let shape = removal.shape().to_vec();
                let (n, m) = (slice("xi", &xi)?.len(), slice("eta", &eta)?.len());
                if shape != [n, m] {
                    return py_result(Err(Error::invalid(
                        "removal",
                        format!("an array of shape ({}, {})", shape[0], shape[1]),
                        format!("shape (len(xi), len(eta)) = ({n}, {m})"),
                    )));
                }
                let values = removal.as_slice().map_err(|_| {
                    PyErr::from(crate::errors::CoreError(Error::invalid(
                        "removal",
                        "a non-contiguous array",
                        "a C-contiguous float64 array",
                    )))
                })?;
                let grid = py_result(SurfaceGrid::new(
                    slice("xi", &xi)?,
                    slice("eta", &eta)?,
                    values,
                    wheel_radius,
                    rail_radius,
                ))?;
                FlatShape::Surface(std::sync::Arc::new(grid))
            }
            other => {
                return py_result(Err(Error::invalid(
                    "kind",
                    other,
                    "one of fresh, rounded, intermediate, cosine, sampled, surface",
                )))
            }
        };
        let inner = py_result(WheelFlat::with_law(shape, wheel_radius, rail_radius, law))?;
        Ok(FlatGeometry { inner })
    }

    /// The flat on real profiles: the rail's term of its gap is the lateral gap `g` (m) sampled
    /// at `y = y0 + k * step` (m, from the contact point), of transverse radius of curvature
    /// `lateral_radius` (m) at the contact point.
    fn on_profiles(
        &self,
        y0: f64,
        step: f64,
        g: PyReadonlyArray1<'_, f64>,
        lateral_radius: f64,
    ) -> PyResult<FlatGeometry> {
        let gap = py_result(LateralGap::new(y0, step, slice("g", &g)?, lateral_radius))?;
        let inner = py_result(self.inner.clone().on_profiles(gap))?;
        Ok(FlatGeometry { inner })
    }

    /// Whether the gap's rail term is real profiles' (else the crowned rail head's).
    #[getter]
    fn on_real_profiles(&self) -> bool {
        !self.inner.rail_term().is_crown()
    }

    #[getter]
    fn depth(&self) -> f64 {
        self.inner.depth()
    }

    #[getter]
    fn length(&self) -> f64 {
        self.inner.length()
    }

    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.inner.wheel_radius()
    }

    #[getter]
    fn rail_radius(&self) -> f64 {
        self.inner.rail_radius()
    }

    #[getter]
    fn lateral(&self) -> bool {
        self.inner.lateral()
    }

    /// The lateral law: "uniform", "scaled" or "ground".
    #[getter]
    fn lateral_law(&self) -> &'static str {
        self.inner.law().name()
    }

    /// A sampled surface's `(xi, eta, removal)` (m); None for other shapes.
    #[allow(clippy::type_complexity)]
    fn surface_arrays<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<
        Option<(
            Bound<'py, PyArray1<f64>>,
            Bound<'py, PyArray1<f64>>,
            Bound<'py, PyArray2<f64>>,
        )>,
    > {
        let FlatShape::Surface(g) = self.inner.shape() else {
            return Ok(None);
        };
        let (n, m) = (g.xi().len(), g.eta().len());
        let removal = PyArray1::from_slice(py, g.removal()).reshape([n, m])?;
        Ok(Some((
            PyArray1::from_slice(py, g.xi()),
            PyArray1::from_slice(py, g.eta()),
            removal,
        )))
    }

    #[getter]
    fn lateral_half_width(&self) -> f64 {
        self.inner.lateral_half_width()
    }

    /// r(s) for each s (m).
    fn irregularity<'py>(
        &self,
        py: Python<'py>,
        s: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = slice("s", &s)?;
        py_result(wheelflat_core::error::check_finite_slice("s", s))?;
        let flat = &self.inner;
        let out: Vec<f64> = without_gil(py, || s.iter().map(|&v| flat.irregularity(v)).collect());
        Ok(out.into_pyarray(py))
    }

    /// (r, x, eta) (m) of the first contact point at flat position s (m).
    fn first_contact(&self, s: f64) -> PyResult<(f64, f64, f64)> {
        py_result(wheelflat_core::error::check_finite_slice("s", &[s]))?;
        Ok(self.inner.first_contact(s))
    }

    /// Perimeter height z(xi) (m) at the centre of the tread, for arc coordinates xi (m).
    fn profile<'py>(
        &self,
        py: Python<'py>,
        xi: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let xi = slice("xi", &xi)?;
        py_result(wheelflat_core::error::check_finite_slice("xi", xi))?;
        let lim = 0.5 * self.inner.wheel_radius();
        if let Some(v) = xi.iter().find(|v| v.abs() >= lim) {
            return py_result(Err(Error::invalid(
                "xi",
                v,
                format!("|xi| < {lim} m (half the wheel radius)"),
            )));
        }
        Ok(xi
            .iter()
            .map(|&v| self.inner.profile(v))
            .collect::<Vec<_>>()
            .into_pyarray(py))
    }

    /// Removed material Delta_eta(u) (m) at arc coordinates u (m) of the lateral section eta (m).
    fn removed<'py>(
        &self,
        py: Python<'py>,
        u: PyReadonlyArray1<'py, f64>,
        eta: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = slice("u", &u)?;
        py_result(wheelflat_core::error::check_finite_slice("u", u))?;
        py_result(wheelflat_core::error::check_finite_slice("eta", &[eta]))?;
        Ok(u.iter()
            .map(|&v| self.inner.removed(v, eta))
            .collect::<Vec<_>>()
            .into_pyarray(py))
    }

    /// d(eta) (m), <= 0 where there is no flat.
    fn depth_at<'py>(
        &self,
        py: Python<'py>,
        eta: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let eta = slice("eta", &eta)?;
        py_result(wheelflat_core::error::check_finite_slice("eta", eta))?;
        Ok(eta
            .iter()
            .map(|&v| self.inner.depth_at(v))
            .collect::<Vec<_>>()
            .into_pyarray(py))
    }

    /// Window (x_min, x_max, y_min, y_max) (m) holding {h < approach} at flat position s (m),
    /// approach in m.
    fn contact_window(&self, s: f64, approach: f64) -> PyResult<(f64, f64, f64, f64)> {
        let w = py_result(self.inner.contact_window(s, approach))?;
        Ok((w.x_min, w.x_max, w.y_min, w.y_max))
    }

    /// Gap on the nx x ny PCA spanning the window (m): (h (nx, ny), dx, dy, x0, y0), all in m.
    #[allow(clippy::too_many_arguments)]
    #[allow(clippy::type_complexity)]
    fn gap<'py>(
        &self,
        py: Python<'py>,
        s: f64,
        nx: usize,
        ny: usize,
        x_min: f64,
        x_max: f64,
        y_min: f64,
        y_max: f64,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, f64, f64, f64, f64)> {
        let w = Window {
            x_min,
            x_max,
            y_min,
            y_max,
        };
        let g = py_result(self.inner.gap(s, nx, ny, &w))?;
        let h = g.h.into_pyarray(py).reshape([nx, ny])?;
        Ok((h, g.pca.dx, g.pca.dy, g.pca.x0, g.pca.y0))
    }

    fn __repr__(&self) -> String {
        match self.inner.shape() {
            FlatShape::Surface(g) => format!(
                "FlatGeometry(Surface {} x {} samples, largest removal {:e} m)",
                g.xi().len(),
                g.eta().len(),
                g.max()
            ),
            other => format!("FlatGeometry({other:?})"),
        }
    }
}

fn contact_options(
    nx: usize,
    ny: usize,
    e_star: f64,
    tol: f64,
    method: &str,
    max_iter: usize,
    margin: f64,
) -> PyResult<FlatContactOptions> {
    let method = crate::contact::parse_method(method)?;
    Ok(FlatContactOptions {
        nx,
        ny,
        e_star,
        solve: SolveOptions {
            method,
            tol,
            max_iter,
        },
        margin,
        ..FlatContactOptions::default()
    })
}

/// A failed table row's error, with its flat position.
fn row_error(e: Error, s: f64) -> PyErr {
    let msg = format!("at flat position s = {s} m: {e}");
    let e = match e {
        Error::PcaTooSmall { .. } => Error::PcaTooSmall { detail: msg },
        Error::NotConverged {
            solver,
            iterations,
            residual,
            tol,
        } => Error::NotConverged {
            solver: format!("{solver} at s = {s} m"),
            iterations,
            residual,
            tol,
        },
        other => other,
    };
    PyErr::from(crate::errors::CoreError(e))
}

/// The contact table for `positions` (m) and `forces` (N) on `e_star` (Pa): dict of
/// (n_positions, n_forces) arrays (approach in m, contact_area in m^2, peak_pressure in Pa, the
/// PCA's pca_dx, pca_dy, pca_x0, pca_y0 in m, iterations, solves).
#[pyfunction]
#[pyo3(signature = (flat, positions, forces, nx, ny, e_star, tol, method, max_iter, margin))]
#[allow(clippy::too_many_arguments)]
fn flat_contact_table<'py>(
    py: Python<'py>,
    flat: &FlatGeometry,
    positions: PyReadonlyArray1<'py, f64>,
    forces: PyReadonlyArray1<'py, f64>,
    nx: usize,
    ny: usize,
    e_star: f64,
    tol: f64,
    method: &str,
    max_iter: usize,
    margin: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = contact_options(nx, ny, e_star, tol, method, max_iter, margin)?;
    let pos = slice("positions", &positions)?;
    let frc = slice("forces", &forces)?;
    let inner = &flat.inner;
    let rows = py_result(interruptible(py, |cancel| {
        contact_table_cancellable(inner, pos, frc, &opts, cancel)
    })?)?;
    // The first failed row is the error, before the columns are allocated.
    let rows: Vec<Vec<FlatContact>> = rows
        .into_iter()
        .zip(pos)
        .map(|(row, &s)| row.map_err(|e| row_error(e, s)))
        .collect::<PyResult<_>>()?;
    let (np_, nf) = (pos.len(), frc.len());
    let mut cols: Vec<Vec<f64>> = (0..TABLE_COLUMNS.len())
        .map(|_| Vec::with_capacity(np_ * nf))
        .collect();
    for row in rows {
        for c in row {
            let vals = [
                c.approach,
                c.contact_area,
                c.peak_pressure,
                c.pca.dx,
                c.pca.dy,
                c.pca.x0,
                c.pca.y0,
                c.iterations as f64,
                c.solves as f64,
            ];
            for (col, v) in cols.iter_mut().zip(vals) {
                col.push(v);
            }
        }
    }
    let d = PyDict::new(py);
    for (name, col) in TABLE_COLUMNS.iter().zip(cols) {
        d.set_item(*name, col.into_pyarray(py).reshape([np_, nf])?)?;
    }
    Ok(d)
}

/// One contact on a fitted PCA at flat position `s` (m) under `force` (N) or at `approach` (m),
/// on `e_star` (Pa): dict with approach (m), force (N), contact_area (m^2), peak_pressure (Pa),
/// pressure (Pa, (nx, ny)), gap (m, (nx, ny)), dx, dy, x0, y0 (m), iterations, solves.
#[pyfunction]
#[pyo3(signature = (flat, s, force, approach, nx, ny, e_star, tol, method, max_iter, margin))]
#[allow(clippy::too_many_arguments)]
fn flat_contact<'py>(
    py: Python<'py>,
    flat: &FlatGeometry,
    s: f64,
    force: Option<f64>,
    approach: Option<f64>,
    nx: usize,
    ny: usize,
    e_star: f64,
    tol: f64,
    method: &str,
    max_iter: usize,
    margin: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = contact_options(nx, ny, e_star, tol, method, max_iter, margin)?;
    let load = crate::contact::load_of(force, approach, "force, approach")?;
    let inner = &flat.inner;
    let (c, gap) = py_result(without_gil(py, || {
        let mut solver = FlatContactSolver::new(opts)?;
        let c = match load {
            Load::Force(f) => solver.solve(inner, s, f, None)?,
            Load::Approach(d) => solver.solve_approach(inner, s, d, None)?,
        };
        let mut gap = vec![0.0; c.pca.len()];
        inner.gap_into(s, &c.pca, &mut gap)?;
        Ok((c, gap))
    }))?;
    let d = PyDict::new(py);
    d.set_item("approach", c.approach)?;
    d.set_item("force", c.force)?;
    d.set_item("contact_area", c.contact_area)?;
    d.set_item("peak_pressure", c.peak_pressure)?;
    d.set_item("dx", c.pca.dx)?;
    d.set_item("dy", c.pca.dy)?;
    d.set_item("x0", c.pca.x0)?;
    d.set_item("y0", c.pca.y0)?;
    d.set_item("iterations", c.iterations)?;
    d.set_item("solves", c.solves)?;
    d.set_item("pressure", c.pressure.into_pyarray(py).reshape([nx, ny])?)?;
    d.set_item("gap", gap.into_pyarray(py).reshape([nx, ny])?)?;
    Ok(d)
}

/// The per-entry arrays of a contact table, in the order of [`flat_contact_table`]'s values
/// (exported to Python as `TABLE_COLUMNS`: the table files store the same set).
const TABLE_COLUMNS: [&str; 9] = [
    "approach",
    "contact_area",
    "peak_pressure",
    "pca_dx",
    "pca_dy",
    "pca_x0",
    "pca_y0",
    "iterations",
    "solves",
];

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("TABLE_COLUMNS", TABLE_COLUMNS.to_vec())?;
    m.add_class::<FlatGeometry>()?;
    m.add_function(wrap_pyfunction!(flat_contact_table, m)?)?;
    m.add_function(wrap_pyfunction!(flat_contact, m)?)?;
    Ok(())
}
