//! Criterion benchmarks of the contact kernels on the Hertz gap of the physics reference
//! (R_wheel = 0.5 m, R_rail = 0.3 m, steel, F = 100 kN, PCA of 1.3 Hertz half-widths).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use wheelflat_core::contact::{
    combined_modulus, hertz, influence_matrix, solve_normal_batch, BatchProblem, Grid, Load,
    Method, NormalSolver, SolveOptions, STEEL_E, STEEL_NU,
};

fn e_star() -> f64 {
    combined_modulus(STEEL_E, STEEL_NU, STEEL_E, STEEL_NU).expect("steel")
}

fn hertz_gap(n: usize, force: f64) -> (Vec<f64>, Grid) {
    let h = hertz(force, 1.0, 1.0 / 0.6, e_star()).expect("hertz");
    let grid = Grid::new(n, n, 2.6 * h.a / n as f64, 2.6 * h.b / n as f64).expect("grid");
    let c = (n as f64 - 1.0) / 2.0;
    let mut gap = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            let (x, y) = ((i as f64 - c) * grid.dx, (j as f64 - c) * grid.dy);
            gap.push(x * x + y * y / 0.6);
        }
    }
    (gap, grid)
}

fn opts(method: Method) -> SolveOptions {
    SolveOptions {
        method,
        tol: 1e-8,
        ..Default::default()
    }
}

fn single(c: &mut Criterion) {
    let mut g = c.benchmark_group("hertz_100kN");
    for &n in &[24usize, 32, 64, 128, 256] {
        let (gap, grid) = hertz_gap(n, 1e5);
        let mut solver = NormalSolver::new(grid, e_star()).expect("solver");
        g.bench_with_input(BenchmarkId::new("cg", n), &n, |b, _| {
            b.iter(|| {
                solver
                    .solve(black_box(&gap), Load::Force(1e5), &opts(Method::Cg), None)
                    .expect("solve")
            })
        });
    }
    let (gap, grid) = hertz_gap(24, 1e5);
    let mut solver = NormalSolver::new(grid, e_star()).expect("solver");
    g.bench_function("norm/24", |b| {
        b.iter(|| {
            solver
                .solve(black_box(&gap), Load::Force(1e5), &opts(Method::Norm), None)
                .expect("solve")
        })
    });
    g.bench_function("solver_setup/64", |b| {
        let (_, grid) = hertz_gap(64, 1e5);
        b.iter(|| NormalSolver::new(black_box(grid), e_star()).expect("solver"))
    });
    g.bench_function("influence_matrix/24", |b| {
        let (_, grid) = hertz_gap(24, 1e5);
        b.iter(|| influence_matrix(black_box(&grid), e_star()).expect("matrix"))
    });
    g.finish();
}

fn batch(c: &mut Criterion) {
    let (gap, grid) = hertz_gap(50, 1.5e5);
    let problems: Vec<BatchProblem> = (0..2000)
        .map(|k| BatchProblem {
            gap: gap.clone(),
            grid,
            load: Load::Force(2e4 + 1.3e5 * k as f64 / 1999.0),
            initial_pressure: None,
        })
        .collect();
    let mut g = c.benchmark_group("batch");
    g.sample_size(10);
    g.bench_function("2000x50x50", |b| {
        b.iter(|| solve_normal_batch(black_box(&problems), e_star(), &opts(Method::Auto)))
    });
    g.finish();
}

criterion_group!(benches, single, batch);
criterion_main!(benches);
