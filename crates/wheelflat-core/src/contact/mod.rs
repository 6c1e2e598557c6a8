//! Elastic wheel-rail normal contact (physics reference, sections 1 and 2).
//!
//! Kalker's normal contact problem on a potential contact area (PCA) of `nx x ny` elements
//! (the paper's eq. 8, sign convention of the physics reference):
//!
//! ```text
//! g_J = h_J - delta + sum_I A_JI p_I          deformed gap (h: undeformed gap, delta: approach)
//! g_J >= 0,  p_J >= 0,  g_J p_J = 0           complementarity
//! F = S sum_J p_J                             force balance (S = dx dy)
//! ```
//!
//! with `A` Love's influence coefficients ([`influence_matrix`]). Either the force ([`Load::Force`])
//! or the approach ([`Load::Approach`]) is prescribed. Two solvers: Kalker's NORM active-set method
//! on dense Cholesky solves ([`Method::Norm`], module `norm`) and the conjugate-gradient method of
//! Polonsky & Keer (Wear 231, 1999) with FFT convolutions ([`Method::Cg`], module `cg`).
//!
//! A solution is accepted only when, with `g` recomputed from the final pressures,
//! `max(|g| on p > 0, max(-g, 0) on p = 0) <= tol (delta - min h)` and
//! `|S sum p - F| <= tol F`, and when no element on the PCA border carries pressure (else
//! [`Error::PcaTooSmall`]). Hertz's closed form for quadric gaps is in [`hertz()`].

mod batch;
mod cg;
mod hertz;
mod influence;
mod material;
mod mirror;
mod norm;

use std::sync::Arc;

pub use batch::{solve_normal_batch, solve_normal_batch_cancellable, BatchProblem};
pub use hertz::{carlson_rd, carlson_rf, ellipe, ellipk, hertz, HertzSolution};
pub use influence::{influence_matrix, love_coefficient};
pub use material::{check_grid_size, combined_modulus, Grid, MAX_ELEMENTS, STEEL_E, STEEL_NU};

use crate::error::{check_finite_slice, check_positive, Error, Result};
use influence::{ConvScratch, Kernel};

/// What is prescribed in a normal contact solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Load {
    /// Normal force F (N), > 0; the approach is computed.
    Force(f64),
    /// Rigid approach delta (m); the force is computed (0 if `delta <= min h`).
    Approach(f64),
}

/// Solver of the normal contact problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// The fastest correct method for the grid size: NORM for small grids, CG otherwise.
    Auto,
    /// Kalker's NORM active-set method on dense Cholesky solves.
    Norm,
    /// Polonsky-Keer conjugate gradients with FFT convolution.
    Cg,
}

impl Method {
    /// Grids up to this many elements go to NORM under [`Method::Auto`]: measured on Hertz gaps,
    /// NORM's dense factorisations only beat the preconditioned CG up to about 8 x 8 elements.
    pub const AUTO_NORM_MAX_ELEMENTS: usize = 64;

    /// Largest grid NORM takes: its active set's dense matrix has up to `n^2` entries
    /// (4096 elements: 128 MB and a Cholesky factorisation of about 2e10 operations per
    /// active-set step). Larger grids are for [`Method::Cg`].
    pub const NORM_MAX_ELEMENTS: usize = 4096;

    /// The method actually used for `grid`.
    pub fn resolve(self, grid: &Grid) -> Method {
        match self {
            Method::Auto if grid.len() <= Self::AUTO_NORM_MAX_ELEMENTS => Method::Norm,
            Method::Auto => Method::Cg,
            m => m,
        }
    }
}

/// Options of a normal contact solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveOptions {
    /// Solver.
    pub method: Method,
    /// Relative tolerance on complementarity and force balance, in `[1e-13, 0.1]`.
    pub tol: f64,
    /// Iteration limit (CG iterations or NORM active-set updates), >= 1.
    pub max_iter: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            method: Method::Auto,
            tol: 1e-10,
            max_iter: 2000,
        }
    }
}

impl SolveOptions {
    fn validate(&self) -> Result<()> {
        if !(self.tol.is_finite() && (1e-13..=0.1).contains(&self.tol)) {
            return Err(Error::invalid("tol", self.tol, "a number in [1e-13, 0.1]"));
        }
        if self.max_iter == 0 {
            return Err(Error::invalid("max_iter", self.max_iter, "at least 1"));
        }
        Ok(())
    }
}

/// Final residuals of a solve (both relative).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual {
    /// `max(|g| on p > 0, max(-g, 0) on p = 0) / (delta - min h)`.
    pub complementarity: f64,
    /// `|S sum p - F| / F` (0 for a prescribed approach, where F is computed).
    pub force_balance: f64,
}

/// Solution of the normal contact problem.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalSolution {
    /// Pressure per element (Pa), flat index `i * ny + j`.
    pub pressure: Vec<f64>,
    /// Rigid approach delta (m).
    pub approach: f64,
    /// Normal force `S sum p` (N).
    pub force: f64,
    /// `p > 0` per element.
    pub contact_mask: Vec<bool>,
    /// Area of the elements in contact (m^2).
    pub contact_area: f64,
    /// Iterations used (CG iterations or NORM active-set updates).
    pub iterations: usize,
    /// Final residuals.
    pub residual: Residual,
    /// The method used (never [`Method::Auto`]).
    pub method: Method,
}

/// Reusable solver for one grid and modulus: the kernel and FFT plans are built once, and the work
/// buffers are kept between solves (they never influence the result).
pub struct NormalSolver {
    kernel: Arc<Kernel>,
    conv: ConvScratch,
    cg: cg::CgBuffers,
    /// The buffers of the half-grid solves of symmetric gaps (made at the first one).
    half: Option<HalfBuffers>,
    /// Whether symmetric gaps are solved on the half grid (the tests compare both ways).
    use_mirror: bool,
}

/// Work buffers of a solve on the half grid: the CG's, the half gap and the half warm start.
struct HalfBuffers {
    cg: cg::CgBuffers,
    gap: Vec<f64>,
    init: Vec<f64>,
}

/// Whether every row of the `ny`-column field `h` is its own mirror image, `h(i, j) = h(i, ny -
/// 1 - j)` exactly (`ny` even).
fn mirror_symmetric(h: &[f64], ny: usize) -> bool {
    ny % 2 == 0
        && h.chunks_exact(ny)
            .all(|row| row.iter().zip(row.iter().rev()).all(|(a, b)| a == b))
}

/// The half `j >= ny/2` of each row of `full` into `half` (`ny/2` per row); with `average`, the
/// mean of each element and its mirror image.
fn fold_half(full: &[f64], ny: usize, average: bool, half: &mut Vec<f64>) {
    let nh = ny / 2;
    half.clear();
    for row in full.chunks_exact(ny) {
        let (lo, hi) = row.split_at(nh);
        if average {
            half.extend(hi.iter().zip(lo.iter().rev()).map(|(a, b)| 0.5 * (a + b)));
        } else {
            half.extend_from_slice(hi);
        }
    }
}

/// The mirrored field of the half `half` (`ny/2` per row) into `full` (`ny` per row).
fn unfold_half(half: &[f64], ny: usize, full: &mut [f64]) {
    let nh = ny / 2;
    for (row, h) in full.chunks_exact_mut(ny).zip(half.chunks_exact(nh)) {
        let (lo, hi) = row.split_at_mut(nh);
        hi.copy_from_slice(h);
        lo.iter_mut().rev().zip(h).for_each(|(l, &v)| *l = v);
    }
}

impl NormalSolver {
    /// Solver for `grid` and combined modulus `e_star` (Pa).
    pub fn new(grid: Grid, e_star: f64) -> Result<Self> {
        Ok(Self::from_kernel(Arc::new(Kernel::new(grid, e_star)?)))
    }

    pub(crate) fn from_kernel(kernel: Arc<Kernel>) -> Self {
        let conv = kernel.scratch();
        Self::with_scratch(kernel, conv)
    }

    /// As [`Self::from_kernel`], with every transform on the calling thread (for solvers that
    /// are themselves run in parallel; the result has the same bits either way).
    pub(crate) fn from_kernel_serial(kernel: Arc<Kernel>) -> Self {
        let conv = kernel.serial_scratch();
        Self::with_scratch(kernel, conv)
    }

    fn with_scratch(kernel: Arc<Kernel>, conv: ConvScratch) -> Self {
        let cg = cg::CgBuffers::new(kernel.grid.len());
        NormalSolver {
            kernel,
            conv,
            cg,
            half: None,
            use_mirror: true,
        }
    }

    /// The same solver, with every CG solve on the whole grid (symmetric gaps included).
    #[cfg(test)]
    pub(crate) fn whole_grid_only(mut self) -> Self {
        self.use_mirror = false;
        self
    }

    /// Whether the kernel has operators for the half grid.
    #[cfg(test)]
    pub(crate) fn has_mirror(&self) -> bool {
        self.kernel.mirrored().is_some()
    }

    /// Whether any solve so far ran on the half grid.
    #[cfg(test)]
    pub(crate) fn solved_on_half(&self) -> bool {
        self.half.is_some()
    }

    /// The grid of this solver.
    pub fn grid(&self) -> Grid {
        self.kernel.grid
    }

    /// The combined modulus of this solver (Pa).
    pub fn e_star(&self) -> f64 {
        self.kernel.e_star
    }

    /// Solves for the gap `gap` (m, `nx * ny` values, flat index `i * ny + j`) under `load`.
    /// `initial_pressure` (Pa, >= 0) is a warm start: the previous solution of a nearby problem.
    pub fn solve(
        &mut self,
        gap: &[f64],
        load: Load,
        opts: &SolveOptions,
        initial_pressure: Option<&[f64]>,
    ) -> Result<NormalSolution> {
        self.solve_with_compliance(gap, load, 0.0, opts, initial_pressure)
    }

    /// The contact in series with a massless spring of compliance `compliance` (m/N, >= 0):
    /// the bodies are pressed together by `total_approach` (m), shared between the spring,
    /// `compliance F`, and the contact's own approach `delta = total_approach - compliance F`.
    /// On the contact set `h - total_approach + A p + compliance S sum p = 0`: the spring is a
    /// uniform term `compliance S` added to every influence coefficient, so one solve gives the
    /// series equilibrium (no iteration on the split). The solution's `approach` is the
    /// contact's own `delta`, and it satisfies the plain problem at that approach.
    pub fn solve_series(
        &mut self,
        gap: &[f64],
        total_approach: f64,
        compliance: f64,
        opts: &SolveOptions,
        initial_pressure: Option<&[f64]>,
    ) -> Result<NormalSolution> {
        if !(compliance.is_finite() && compliance >= 0.0) {
            return Err(Error::invalid(
                "compliance",
                compliance,
                "a finite series compliance >= 0 (m/N)",
            ));
        }
        self.solve_with_compliance(
            gap,
            Load::Approach(total_approach),
            compliance,
            opts,
            initial_pressure,
        )
    }

    /// The CG solve of a gap symmetric across the rolling direction on the half grid `j >=
    /// ny/2` (see [`influence::Mirrored`]): the same iterates as on the whole grid up to
    /// rounding, at about half the cost. A warm start is folded by averaging each element with
    /// its mirror image. Leaves the whole-grid `(A + c 1 1') p` in `self.cg.u`, as the
    /// whole-grid solve does.
    fn solve_half(
        &mut self,
        op: &influence::Mirrored<'_>,
        gap: &[f64],
        load: Load,
        compliance: f64,
        opts: &SolveOptions,
        initial_pressure: Option<&[f64]>,
    ) -> Result<(Vec<f64>, f64, usize)> {
        let ny = self.kernel.grid.ny;
        let n = self.kernel.grid.len();
        let hb = self.half.get_or_insert_with(|| HalfBuffers {
            cg: cg::CgBuffers::new(n / 2),
            gap: Vec::with_capacity(n / 2),
            init: Vec::with_capacity(n / 2),
        });
        fold_half(gap, ny, false, &mut hb.gap);
        if let Some(p0) = initial_pressure {
            fold_half(p0, ny, true, &mut hb.init);
        }
        let c = compliance * influence::Influence::unknown_area(op);
        let (ph, approach, iterations) = cg::solve(cg::Problem {
            kernel: op,
            conv: &mut self.conv,
            buf: &mut hb.cg,
            h: &hb.gap,
            load,
            compliance: c,
            opts,
            init: initial_pressure.map(|_| hb.init.as_slice()),
        })?;
        let mut pressure = vec![0.0; n];
        unfold_half(&ph, ny, &mut pressure);
        unfold_half(&hb.cg.u, ny, &mut self.cg.u);
        Ok((pressure, approach, iterations))
    }

    fn solve_with_compliance(
        &mut self,
        gap: &[f64],
        load: Load,
        compliance: f64,
        opts: &SolveOptions,
        initial_pressure: Option<&[f64]>,
    ) -> Result<NormalSolution> {
        let grid = self.kernel.grid;
        // Per unit pressure of every element (F = S sum p).
        let c = compliance * grid.element_area();
        let n = grid.len();
        if gap.len() != n {
            return Err(Error::invalid(
                "gap",
                format!("{} values", gap.len()),
                format!("nx*ny = {n} values"),
            ));
        }
        check_finite_slice("gap", gap)?;
        opts.validate()?;
        match load {
            Load::Force(f) => check_positive("force", f)?,
            Load::Approach(d) if !d.is_finite() => {
                return Err(Error::invalid("approach", d, "a finite number"))
            }
            Load::Approach(_) => {}
        }
        if let Some(p0) = initial_pressure {
            if p0.len() != n {
                return Err(Error::invalid(
                    "initial_pressure",
                    format!("{} values", p0.len()),
                    format!("nx*ny = {n} values"),
                ));
            }
            check_finite_slice("initial_pressure", p0)?;
            if let Some(i) = p0.iter().position(|&v| v < 0.0) {
                return Err(Error::invalid(
                    format!("initial_pressure[{i}]"),
                    p0[i],
                    "pressures >= 0",
                ));
            }
        }
        let mut method = opts.method.resolve(&grid);
        if method == Method::Norm && n > Method::NORM_MAX_ELEMENTS {
            return Err(Error::invalid(
                "method",
                format!("\"norm\" on {} x {} = {n} elements", grid.nx, grid.ny),
                format!(
                    "a grid of at most {} elements for NORM's dense solves (use \"cg\" or \
                     \"auto\")",
                    Method::NORM_MAX_ELEMENTS
                ),
            ));
        }
        let h_min = gap.iter().copied().fold(f64::INFINITY, f64::min);
        if let Load::Approach(d) = load {
            if d <= h_min {
                // The bodies do not touch: no pressure anywhere.
                return Ok(NormalSolution {
                    pressure: vec![0.0; n],
                    approach: d,
                    force: 0.0,
                    contact_mask: vec![false; n],
                    contact_area: 0.0,
                    iterations: 0,
                    residual: Residual {
                        complementarity: 0.0,
                        force_balance: 0.0,
                    },
                    method,
                });
            }
        }
        let (pressure, approach, iterations) = match method {
            Method::Norm => norm::solve(&self.kernel, gap, load, c, opts, initial_pressure)?,
            _ => {
                let kernel = Arc::clone(&self.kernel);
                let half = kernel.mirrored().filter(|_| self.use_mirror);
                let cg = match half.filter(|_| mirror_symmetric(gap, grid.ny)) {
                    Some(op) => self.solve_half(&op, gap, load, compliance, opts, initial_pressure),
                    None => cg::solve(cg::Problem {
                        kernel: &*kernel,
                        conv: &mut self.conv,
                        buf: &mut self.cg,
                        h: gap,
                        load,
                        compliance: c,
                        opts,
                        init: initial_pressure,
                    }),
                };
                match cg {
                    // CG can stall on contacts of a few elements, where NORM's active set is
                    // small and exact: under `Auto`, NORM takes over (at most its grid size).
                    Err(Error::NotConverged { .. })
                        if opts.method == Method::Auto && n <= Method::NORM_MAX_ELEMENTS =>
                    {
                        method = Method::Norm;
                        norm::solve(&self.kernel, gap, load, c, opts, initial_pressure)?
                    }
                    r => r?,
                }
            }
        };
        let u = &mut self.cg.u;
        if method == Method::Norm {
            self.kernel.apply(&pressure, u, &mut self.conv);
            if c != 0.0 {
                let add = c * pressure.iter().sum::<f64>();
                u.iter_mut().for_each(|v| *v += add);
            }
        } // else CG has left u = (A + c 1 1') p freshly computed from its final pressures.
        let complementarity = complementarity(gap, u, &pressure, approach, h_min);
        let force = grid.element_area() * pressure.iter().sum::<f64>();
        // The contact's own approach (the spring takes `compliance F` of the total).
        let approach = approach - compliance * force;
        let force_balance = match load {
            Load::Force(f) => (force - f).abs() / f,
            Load::Approach(_) => 0.0,
        };
        let residual = Residual {
            complementarity,
            force_balance,
        };
        // Every returned number is finite: a NaN must not pass the checks below by comparing
        // false (or vanish in a max).
        if !(force.is_finite() && approach.is_finite() && pressure.iter().all(|p| p.is_finite())) {
            let h_max = gap.iter().copied().fold(0.0, f64::max);
            return Err(Error::NotConverged {
                solver: format!(
                    "{method:?} normal contact solve (its solution is not finite; the gap \
                     reaches {h_max:.3e} m: is it in metres?)"
                ),
                iterations,
                residual: f64::NAN,
                tol: opts.tol,
            });
        }
        if !(complementarity <= opts.tol && force_balance <= opts.tol) {
            let residual = if complementarity.is_nan() || force_balance.is_nan() {
                f64::NAN
            } else {
                complementarity.max(force_balance)
            };
            return Err(Error::NotConverged {
                solver: format!("{method:?} normal contact solve (final check)"),
                iterations,
                residual,
                tol: opts.tol,
            });
        }
        if let Some(k) = (0..n).find(|&k| pressure[k] > 0.0 && grid.on_border(k)) {
            return Err(Error::PcaTooSmall {
                detail: format!(
                    "the contact reaches the PCA border at element (i={}, j={}) of {}x{} \
                     (pressure {:.3e} Pa); the PCA is too small: enlarge it",
                    k / grid.ny,
                    k % grid.ny,
                    grid.nx,
                    grid.ny,
                    pressure[k]
                ),
            });
        }
        let contact_mask: Vec<bool> = pressure.iter().map(|&p| p > 0.0).collect();
        let contact_area = contact_mask.iter().filter(|&&c| c).count() as f64 * grid.element_area();
        Ok(NormalSolution {
            pressure,
            approach,
            force,
            contact_mask,
            contact_area,
            iterations,
            residual,
            method,
        })
    }
}

/// Relative complementarity residual of `(p, delta)` with deflections `u = A p`.
pub(crate) fn complementarity(h: &[f64], u: &[f64], p: &[f64], delta: f64, h_min: f64) -> f64 {
    let mut worst = 0.0_f64;
    for ((&hj, &uj), &pj) in h.iter().zip(u).zip(p) {
        let g = hj - delta + uj;
        let v = if pj > 0.0 { g.abs() } else { (-g).max(0.0) };
        worst = worst.max(v);
    }
    let scale = delta - h_min;
    if scale > 0.0 {
        worst / scale
    } else {
        f64::INFINITY
    }
}

/// One-shot solve: builds a [`NormalSolver`] for `grid` and solves once.
pub fn solve_normal(
    gap: &[f64],
    grid: Grid,
    e_star: f64,
    load: Load,
    opts: &SolveOptions,
    initial_pressure: Option<&[f64]>,
) -> Result<NormalSolution> {
    NormalSolver::new(grid, e_star)?.solve(gap, load, opts, initial_pressure)
}

#[cfg(test)]
mod tests;
