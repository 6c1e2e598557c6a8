//! Many independent normal contact problems in parallel (rayon).
//!
//! One [`Kernel`] (Love coefficients, FFT plans, kernel spectrum) is built per distinct grid and
//! shared read-only; each worker task keeps its own solver (work buffers) per grid, reused for every
//! problem of that grid it runs, and its transforms stay on its own thread (the problems are the
//! parallel work; no nested splitting of large transforms). A problem's result
//! depends only on its own data (buffers are fully overwritten before they are read, and every
//! reduction runs in a fixed order inside one thread), so the output is bit-for-bit that of solving
//! the problems one by one, whatever the number of threads.

use std::collections::HashMap;
use std::sync::Arc;

use rayon::prelude::*;

use super::influence::Kernel;
use super::{Grid, Load, NormalSolution, NormalSolver, SolveOptions};
use crate::error::{check_positive, Result};

/// One problem of a batch.
#[derive(Clone, Debug, PartialEq)]
pub struct BatchProblem {
    /// Undeformed gap (m), `grid.nx * grid.ny` values.
    pub gap: Vec<f64>,
    /// The PCA of this problem.
    pub grid: Grid,
    /// Prescribed force or approach.
    pub load: Load,
    /// Optional warm start (Pa).
    pub initial_pressure: Option<Vec<f64>>,
}

fn grid_key(g: &Grid) -> (usize, usize, u64, u64) {
    (g.nx, g.ny, g.dx.to_bits(), g.dy.to_bits())
}

/// Solves every problem (in parallel on the current rayon pool); results in input order.
pub fn solve_normal_batch(
    problems: &[BatchProblem],
    e_star: f64,
    opts: &SolveOptions,
) -> Vec<Result<NormalSolution>> {
    solve_normal_batch_cancellable(problems, e_star, opts, &crate::cancel::NEVER)
}

/// [`solve_normal_batch`], stopping early when `cancel` is set: every problem not yet started
/// then gets [`crate::Error::Interrupted`].
pub fn solve_normal_batch_cancellable(
    problems: &[BatchProblem],
    e_star: f64,
    opts: &SolveOptions,
    cancel: &crate::cancel::Cancel,
) -> Vec<Result<NormalSolution>> {
    if let Err(e) = check_positive("e_star", e_star) {
        return problems.iter().map(|_| Err(e.clone())).collect();
    }
    let mut grids: Vec<Grid> = problems.iter().map(|p| p.grid).collect();
    grids.sort_unstable_by_key(grid_key);
    grids.dedup_by_key(|g| grid_key(g));
    let kernels: HashMap<_, Result<Arc<Kernel>>> = grids
        .par_iter()
        .map(|g| (grid_key(g), Kernel::new(*g, e_star).map(Arc::new)))
        .collect();
    problems
        .par_iter()
        .map_init(
            HashMap::new,
            |solvers: &mut HashMap<_, NormalSolver>, prob| {
                cancel.check("contact batch")?;
                let key = grid_key(&prob.grid);
                let kernel = match kernels.get(&key) {
                    Some(Ok(k)) => k,
                    Some(Err(e)) => return Err(e.clone()),
                    None => unreachable!("every grid has a kernel"),
                };
                let solver = solvers
                    .entry(key)
                    .or_insert_with(|| NormalSolver::from_kernel_serial(Arc::clone(kernel)));
                solver.solve(&prob.gap, prob.load, opts, prob.initial_pressure.as_deref())
            },
        )
        .collect()
}
