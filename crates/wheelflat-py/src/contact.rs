//! Bindings of the core's contact functions (`wheelflat_core::contact`).
//!
//! Arrays come in as read-only C-contiguous float64 views; shapes are checked here (the core checks
//! values), and every heavy call runs with the GIL released.

use numpy::{IntoPyArray, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::Mutex;
use wheelflat_core::contact::{
    self, BatchProblem, Grid, Load, Method, NormalSolution, NormalSolver, SolveOptions,
};

use crate::errors::{interruptible, py_result, without_gil, CoreError};

/// Solvers of recent grids, so that repeated single solves on one grid build the kernel once.
/// A solver is taken out while it is used (threads never share one) and put back afterwards;
/// reusing a solver never changes a result.
static SOLVERS: Mutex<Vec<(SolverKey, NormalSolver)>> = Mutex::new(Vec::new());
const CACHED_SOLVERS: usize = 8;
type SolverKey = (usize, usize, u64, u64, u64);

fn solver_key(g: &Grid, e_star: f64) -> SolverKey {
    (g.nx, g.ny, g.dx.to_bits(), g.dy.to_bits(), e_star.to_bits())
}

fn take_solver(grid: Grid, e_star: f64) -> wheelflat_core::Result<NormalSolver> {
    let key = solver_key(&grid, e_star);
    if let Ok(mut cache) = SOLVERS.lock() {
        if let Some(pos) = cache.iter().position(|(k, _)| *k == key) {
            return Ok(cache.swap_remove(pos).1);
        }
    }
    NormalSolver::new(grid, e_star)
}

fn return_solver(solver: NormalSolver) {
    let key = solver_key(&solver.grid(), solver.e_star());
    if let Ok(mut cache) = SOLVERS.lock() {
        if cache.len() >= CACHED_SOLVERS {
            cache.remove(0);
        }
        cache.push((key, solver));
    }
}

pub(crate) fn parse_method(method: &str) -> PyResult<Method> {
    match method {
        "auto" => Ok(Method::Auto),
        "norm" => Ok(Method::Norm),
        "cg" => Ok(Method::Cg),
        other => Err(PyValueError::new_err(format!(
            "invalid method: got {other:?}, expected one of \"auto\", \"norm\", \"cg\""
        ))),
    }
}

fn method_name(m: Method) -> &'static str {
    match m {
        Method::Auto => "auto",
        Method::Norm => "norm",
        Method::Cg => "cg",
    }
}

pub(crate) fn load_of(force: Option<f64>, approach: Option<f64>, what: &str) -> PyResult<Load> {
    match (force, approach) {
        (Some(f), None) => Ok(Load::Force(f)),
        (None, Some(d)) => Ok(Load::Approach(d)),
        _ => Err(PyValueError::new_err(format!(
            "invalid {what}: got both or neither, expected exactly one of force or approach"
        ))),
    }
}

fn as_vec2(a: &PyReadonlyArray2<'_, f64>, name: &str) -> PyResult<(Vec<f64>, usize, usize)> {
    let view = a.as_array();
    let (nx, ny) = view.dim();
    if nx == 0 || ny == 0 {
        return Err(PyValueError::new_err(format!(
            "invalid {name}: got shape ({nx}, {ny}), expected a non-empty (nx, ny) array"
        )));
    }
    // The size limit before the copy.
    py_result(wheelflat_core::contact::check_grid_size(nx, ny))?;
    Ok((view.iter().copied().collect(), nx, ny))
}

fn solution_dict<'py>(
    py: Python<'py>,
    s: NormalSolution,
    nx: usize,
    ny: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let shape = [nx, ny];
    let p = numpy::ndarray::Array1::from(s.pressure).into_shape_with_order(shape);
    let m = numpy::ndarray::Array1::from(s.contact_mask).into_shape_with_order(shape);
    let (p, m) = match (p, m) {
        (Ok(p), Ok(m)) => (p, m),
        _ => return Err(PyValueError::new_err("internal shape mismatch")),
    };
    d.set_item("pressure", p.into_pyarray(py))?;
    d.set_item("contact_mask", m.into_pyarray(py))?;
    d.set_item("approach", s.approach)?;
    d.set_item("force", s.force)?;
    d.set_item("contact_area", s.contact_area)?;
    d.set_item("iterations", s.iterations)?;
    d.set_item("complementarity", s.residual.complementarity)?;
    d.set_item("force_balance", s.residual.force_balance)?;
    d.set_item("method", method_name(s.method))?;
    Ok(d)
}

/// Combined modulus E* (Pa) of two bodies of moduli `e1`, `e2` (Pa) and Poisson's ratios `nu1`,
/// `nu2`.
#[pyfunction]
fn combined_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> PyResult<f64> {
    py_result(contact::combined_modulus(e1, nu1, e2, nu2))
}

/// Hertz solution under `force` (N) for the gap curvatures `curvature_x`, `curvature_y` (1/m,
/// the gap is `curvature_x x^2 + curvature_y y^2`) and `e_star` (Pa): (a, b, approach) in m, p0
/// in Pa, stiffness_constant in N/m^1.5, eccentricity.
#[pyfunction]
fn hertz(
    force: f64,
    curvature_x: f64,
    curvature_y: f64,
    e_star: f64,
) -> PyResult<(f64, f64, f64, f64, f64, f64)> {
    let h = py_result(contact::hertz(force, curvature_x, curvature_y, e_star))?;
    Ok((
        h.a,
        h.b,
        h.approach,
        h.p0,
        h.stiffness_constant,
        h.eccentricity,
    ))
}

/// Dense influence matrix (nx*ny, nx*ny) in m/Pa of `nx` x `ny` elements of `dx` x `dy` (m) for
/// `e_star` (Pa).
#[pyfunction]
fn influence_matrix<'py>(
    py: Python<'py>,
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    e_star: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let grid = py_result(Grid::new(nx, ny, dx, dy))?;
    let a = without_gil(py, || contact::influence_matrix(&grid, e_star)).map_err(CoreError)?;
    let n = a.nrows();
    let arr = numpy::ndarray::Array2::from_shape_fn((n, n), |(r, c)| a[(r, c)]);
    Ok(arr.into_pyarray(py))
}

/// One normal contact solve of the gap `gap` (m, (nx, ny)) on elements `dx` x `dy` (m) for
/// `e_star` (Pa), under `force` (N) or at `approach` (m), warm-started from `initial_pressure`
/// (Pa); returns a dict of the solution fields: approach (m), force (N), pressure (Pa),
/// contact_mask, contact_area (m^2), iterations, the relative residuals, method.
#[pyfunction]
#[pyo3(signature = (gap, dx, dy, e_star, force=None, approach=None, method="auto", tol=1e-10, max_iter=2000, initial_pressure=None))]
#[allow(clippy::too_many_arguments)]
fn solve_normal<'py>(
    py: Python<'py>,
    gap: PyReadonlyArray2<'py, f64>,
    dx: f64,
    dy: f64,
    e_star: f64,
    force: Option<f64>,
    approach: Option<f64>,
    method: &str,
    tol: f64,
    max_iter: usize,
    initial_pressure: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (h, nx, ny) = as_vec2(&gap, "gap")?;
    let init = match &initial_pressure {
        Some(a) => {
            let (v, ix, iy) = as_vec2(a, "initial_pressure")?;
            if (ix, iy) != (nx, ny) {
                return Err(PyValueError::new_err(format!(
                    "invalid initial_pressure: got shape ({ix}, {iy}), expected the gap's shape ({nx}, {ny})"
                )));
            }
            Some(v)
        }
        None => None,
    };
    let load = load_of(force, approach, "load")?;
    let opts = SolveOptions {
        method: parse_method(method)?,
        tol,
        max_iter,
    };
    let grid = py_result(Grid::new(nx, ny, dx, dy))?;
    let sol = without_gil(py, || {
        let mut solver = take_solver(grid, e_star)?;
        let r = solver.solve(&h, load, &opts, init.as_deref());
        return_solver(solver);
        r
    })
    .map_err(CoreError)?;
    solution_dict(py, sol, nx, ny)
}

/// Many independent solves in parallel, in the units of `solve_normal` (gaps in m, spacings
/// `dxs`, `dys` in m, `forces` in N or `approaches` in m, `e_star` in Pa). Returns, per problem,
/// a solution dict or the exception.
#[pyfunction]
#[pyo3(signature = (gaps, dxs, dys, e_star, forces=None, approaches=None, method="auto", tol=1e-10, max_iter=2000, initial_pressures=None))]
#[allow(clippy::too_many_arguments)]
fn solve_normal_batch<'py>(
    py: Python<'py>,
    gaps: Vec<PyReadonlyArray2<'py, f64>>,
    dxs: PyReadonlyArray1<'py, f64>,
    dys: PyReadonlyArray1<'py, f64>,
    e_star: f64,
    forces: Option<PyReadonlyArray1<'py, f64>>,
    approaches: Option<PyReadonlyArray1<'py, f64>>,
    method: &str,
    tol: f64,
    max_iter: usize,
    initial_pressures: Option<Vec<Option<PyReadonlyArray2<'py, f64>>>>,
) -> PyResult<Vec<Py<PyAny>>> {
    let n = gaps.len();
    let check_len = |name: &str, len: usize| -> PyResult<()> {
        if len == n {
            Ok(())
        } else {
            Err(PyValueError::new_err(format!(
                "invalid {name}: got {len} values, expected one per problem ({n})"
            )))
        }
    };
    let dxs = dxs.as_array();
    let dys = dys.as_array();
    check_len("dxs", dxs.len())?;
    check_len("dys", dys.len())?;
    let loads: Vec<Load> =
        match (&forces, &approaches) {
            (Some(f), None) => {
                let f = f.as_array();
                check_len("forces", f.len())?;
                f.iter().map(|&v| Load::Force(v)).collect()
            }
            (None, Some(a)) => {
                let a = a.as_array();
                check_len("approaches", a.len())?;
                a.iter().map(|&v| Load::Approach(v)).collect()
            }
            _ => return Err(PyValueError::new_err(
                "invalid load: got both or neither, expected exactly one of forces or approaches",
            )),
        };
    if let Some(ip) = &initial_pressures {
        check_len("initial_pressures", ip.len())?;
    }
    let opts = SolveOptions {
        method: parse_method(method)?,
        tol,
        max_iter,
    };
    let mut problems = Vec::with_capacity(n);
    let mut shapes = Vec::with_capacity(n);
    for k in 0..n {
        let (gap, nx, ny) = as_vec2(&gaps[k], &format!("gaps[{k}]"))?;
        let grid = Grid::new(nx, ny, dxs[k], dys[k]).map_err(|e| {
            PyValueError::new_err(format!("problem {k}: {}", PyErr::from(CoreError(e))))
        })?;
        let initial_pressure = match initial_pressures.as_ref().and_then(|v| v[k].as_ref()) {
            Some(a) => {
                let (v, ix, iy) = as_vec2(a, &format!("initial_pressures[{k}]"))?;
                if (ix, iy) != (nx, ny) {
                    return Err(PyValueError::new_err(format!(
                        "invalid initial_pressures[{k}]: got shape ({ix}, {iy}), expected ({nx}, {ny})"
                    )));
                }
                Some(v)
            }
            None => None,
        };
        shapes.push((nx, ny));
        problems.push(BatchProblem {
            gap,
            grid,
            load: loads[k],
            initial_pressure,
        });
    }
    let results = interruptible(py, |cancel| {
        contact::solve_normal_batch_cancellable(&problems, e_star, &opts, cancel)
    })?;
    results
        .into_iter()
        .zip(shapes)
        .map(|(r, (nx, ny))| match r {
            Ok(s) => Ok(solution_dict(py, s, nx, ny)?.into_any().unbind()),
            Err(e) => Ok(PyErr::from(CoreError(e)).into_value(py).into_any()),
        })
        .collect()
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(combined_modulus, m)?)?;
    m.add_function(wrap_pyfunction!(hertz, m)?)?;
    m.add_function(wrap_pyfunction!(influence_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(solve_normal, m)?)?;
    m.add_function(wrap_pyfunction!(solve_normal_batch, m)?)?;
    Ok(())
}
