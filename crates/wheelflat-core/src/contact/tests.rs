//! Tests of the normal contact solvers against Hertz and against each other.

use super::*;

fn steel() -> f64 {
    combined_modulus(STEEL_E, STEEL_NU, STEEL_E, STEEL_NU).unwrap()
}

/// Hertz gap `A x^2 + B y^2` on a PCA of `margin` times the Hertz half-widths.
fn hertz_problem(
    n: usize,
    force: f64,
    ca: f64,
    cb: f64,
    margin: f64,
) -> (Vec<f64>, Grid, HertzSolution) {
    let h = hertz(force, ca, cb, steel()).unwrap();
    let grid = Grid::new(
        n,
        n,
        2.0 * margin * h.a / n as f64,
        2.0 * margin * h.b / n as f64,
    )
    .unwrap();
    let c = (n as f64 - 1.0) / 2.0;
    let mut gap = Vec::with_capacity(grid.len());
    for i in 0..n {
        for j in 0..n {
            let (x, y) = ((i as f64 - c) * grid.dx, (j as f64 - c) * grid.dy);
            gap.push(ca * x * x + cb * y * y);
        }
    }
    (gap, grid, h)
}

fn opts(method: Method) -> SolveOptions {
    SolveOptions {
        method,
        ..Default::default()
    }
}

#[test]
fn hertz_physics_case_both_methods() {
    let (gap, grid, h) = hertz_problem(50, 1e5, 1.0, 1.0 / 0.6, 1.3);
    for m in [Method::Cg, Method::Norm] {
        let s = solve_normal(&gap, grid, steel(), Load::Force(1e5), &opts(m), None).unwrap();
        let pmax = s.pressure.iter().copied().fold(0.0, f64::max);
        let ea = (s.approach - h.approach).abs() / h.approach;
        let ep = (pmax - h.p0).abs() / h.p0;
        assert!(ea < 1e-3, "{m:?}: approach error {ea}");
        assert!(ep < 1e-2, "{m:?}: p0 error {ep}");
        assert!(s.residual.complementarity <= 1e-10 && s.residual.force_balance <= 1e-10);
        assert!((s.force - 1e5).abs() < 1e-9 * 1e5);
        assert_eq!(s.method, m);
    }
}

#[test]
fn other_curvature_ratios_including_b_below_a() {
    for &(ca, cb) in &[
        (1.0, 1.0 / 0.6),
        (1.0 / 0.6, 1.0),
        (1.0, 1.0),
        (1.0, 8.0),
        (8.0, 1.0),
    ] {
        let (gap, grid, h) = hertz_problem(40, 5e4, ca, cb, 1.3);
        let s = solve_normal(
            &gap,
            grid,
            steel(),
            Load::Force(5e4),
            &opts(Method::Cg),
            None,
        )
        .unwrap();
        let ea = (s.approach - h.approach).abs() / h.approach;
        assert!(ea < 1e-3, "A={ca} B={cb}: {ea}");
    }
}

#[test]
fn bad_input_is_reported() {
    let (gap, grid, _) = hertz_problem(10, 1e4, 1.0, 1.0, 1.3);
    let e = steel();
    let o = SolveOptions::default();
    let msg = |r: Result<NormalSolution>| r.unwrap_err().to_string();
    assert!(msg(solve_normal(&gap[1..], grid, e, Load::Force(1e4), &o, None)).contains("gap"));
    assert!(msg(solve_normal(&gap, grid, e, Load::Force(0.0), &o, None)).contains("force"));
    assert!(msg(solve_normal(&gap, grid, -e, Load::Force(1.0), &o, None)).contains("e_star"));
    let mut nan = gap.clone();
    nan[3] = f64::NAN;
    assert!(msg(solve_normal(&nan, grid, e, Load::Force(1e4), &o, None)).contains("gap[3]"));
    let bad_grid = Grid { dx: -1.0, ..grid };
    assert!(msg(solve_normal(&gap, bad_grid, e, Load::Force(1e4), &o, None)).contains("dx"));
    let neg = vec![-1.0; gap.len()];
    assert!(msg(solve_normal(
        &gap,
        grid,
        e,
        Load::Force(1e4),
        &o,
        Some(&neg)
    ))
    .contains("initial_pressure"));
    let few = SolveOptions {
        max_iter: 1,
        method: Method::Cg,
        ..o
    };
    assert!(matches!(
        solve_normal(&gap, grid, e, Load::Force(1e4), &few, None),
        Err(Error::NotConverged { .. })
    ));
    let (small, sgrid, _) = hertz_problem(12, 1e4, 1.0, 1.0, 0.8);
    for m in [Method::Norm, Method::Cg] {
        assert!(matches!(
            solve_normal(&small, sgrid, e, Load::Force(1e4), &opts(m), None),
            Err(Error::PcaTooSmall { .. })
        ));
    }
}

fn wavy_gap(nx: usize, ny: usize, amp: f64, phase: f64) -> (Vec<f64>, Grid) {
    let h = hertz(5e4, 1.0, 1.0 / 0.6, steel()).unwrap();
    let grid = Grid::new(nx, ny, 3.4 * h.a / nx as f64, 3.4 * h.b / ny as f64).unwrap();
    let (cx, cy) = ((nx as f64 - 1.0) / 2.0, (ny as f64 - 1.0) / 2.0);
    let mut gap = Vec::new();
    for i in 0..nx {
        for j in 0..ny {
            let (x, y) = ((i as f64 - cx) * grid.dx, (j as f64 - cy) * grid.dy);
            let w = (3.0 * x / h.a + phase).cos() * (2.0 * y / h.b).cos();
            gap.push(x * x + y * y / 0.6 + amp * h.approach * w);
        }
    }
    let m = gap.iter().copied().fold(f64::INFINITY, f64::min);
    gap.iter_mut().for_each(|g| *g -= m);
    (gap, grid)
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 12, ..Default::default() })]

    #[test]
    fn norm_and_cg_agree(nx in 8usize..24, ny in 8usize..24, amp in 0.0f64..0.2, phase in 0.0f64..6.0,
                         f in 1e4f64..5e4) {
        let (gap, grid) = wavy_gap(nx, ny, amp, phase);
        let a = solve_normal(&gap, grid, steel(), Load::Force(f), &opts(Method::Norm), None).unwrap();
        let b = solve_normal(&gap, grid, steel(), Load::Force(f), &opts(Method::Cg), None).unwrap();
        let pmax = a.pressure.iter().copied().fold(0.0, f64::max);
        proptest::prop_assert!((a.approach - b.approach).abs() < 1e-8 * a.approach);
        for (x, y) in a.pressure.iter().zip(&b.pressure) {
            proptest::prop_assert!(*x >= 0.0 && *y >= 0.0);
            proptest::prop_assert!((x - y).abs() < 1e-6 * pmax);
        }
        // Prescribing the approach found gives the force back.
        let c = solve_normal(&gap, grid, steel(), Load::Approach(a.approach), &opts(Method::Cg), None).unwrap();
        proptest::prop_assert!((c.force - f).abs() < 1e-8 * f);
    }

    #[test]
    fn influence_matrix_is_spd(nx in 1usize..8, ny in 1usize..8, dx in 1e-4f64..1e-2, aspect in 0.2f64..5.0) {
        let grid = Grid::new(nx, ny, dx, aspect * dx).unwrap();
        let a = influence_matrix(&grid, steel()).unwrap();
        for r in 0..grid.len() {
            for c in 0..grid.len() {
                proptest::prop_assert_eq!(a[(r, c)], a[(c, r)]);
            }
        }
        proptest::prop_assert!(a.llt(faer::Side::Lower).is_ok());
    }
}

#[test]
fn approach_grows_with_force() {
    let (gap, grid) = wavy_gap(20, 18, 0.1, 0.3);
    let mut solver = NormalSolver::new(grid, steel()).unwrap();
    let mut last = 0.0;
    for k in 1..=8 {
        let s = solver
            .solve(&gap, Load::Force(k as f64 * 6e3), &opts(Method::Cg), None)
            .unwrap();
        assert!(s.approach > last);
        last = s.approach;
    }
}

#[test]
fn batch_is_bitwise_one_by_one_on_any_thread_count() {
    let mut problems = Vec::new();
    for k in 0..24 {
        let (gap, grid) = wavy_gap(12 + k % 5, 14, 0.05 * (k % 3) as f64, k as f64);
        let load = if k % 4 == 3 {
            Load::Approach(5e-5)
        } else {
            Load::Force(1e4 + 1e3 * k as f64)
        };
        problems.push(BatchProblem {
            gap,
            grid,
            load,
            initial_pressure: None,
        });
    }
    // One invalid problem: its error stays in its slot.
    problems[5].load = Load::Force(-1.0);
    let o = SolveOptions::default();
    let one: Vec<_> = problems
        .iter()
        .map(|p| solve_normal(&p.gap, p.grid, steel(), p.load, &o, None))
        .collect();
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let batch = pool.install(|| solve_normal_batch(&problems, steel(), &o));
        assert_eq!(batch.len(), one.len());
        for (b, s) in batch.iter().zip(&one) {
            match (b, s) {
                (Ok(b), Ok(s)) => {
                    assert_eq!(b, s);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&b.pressure), bits(&s.pressure));
                }
                (Err(b), Err(s)) => assert_eq!(b, s),
                _ => panic!("batch and one-by-one disagree"),
            }
        }
    }
    assert!(one[5].is_err());
}

/// The series solve splits the total approach exactly between the spring and the contact, and
/// its contact is the plain solve's at the contact's own approach (an independent solve), for
/// both methods; zero compliance is the plain approach-driven solve.
#[test]
fn series_compliance_splits_the_approach() {
    let (gap, grid, h) = hertz_problem(24, 1e5, 1.0, 1.0 / 0.6, 1.4);
    let d0 = 1.2 * h.approach;
    // The residual rail flexibility of the dynamics is of the order of 1e-9 m/N: the spring
    // takes a sizeable share of the approach.
    let g = 0.3 * h.approach / 1e5;
    for m in [Method::Cg, Method::Norm] {
        let o = SolveOptions {
            tol: 1e-11,
            ..opts(m)
        };
        let mut solver = NormalSolver::new(grid, steel()).unwrap();
        let s = solver.solve_series(&gap, d0, g, &o, None).unwrap();
        assert!(s.force > 0.0 && s.approach < d0);
        assert!(
            (s.approach + g * s.force - d0).abs() < 1e-12 * d0,
            "{m:?}: split {} + {} != {d0}",
            s.approach,
            g * s.force
        );
        let plain = solver
            .solve(&gap, Load::Approach(s.approach), &o, None)
            .unwrap();
        assert!(
            (plain.force - s.force).abs() < 1e-8 * s.force,
            "{m:?}: {} vs {}",
            plain.force,
            s.force
        );
        let zero = solver.solve_series(&gap, d0, 0.0, &o, None).unwrap();
        let direct = solver.solve(&gap, Load::Approach(d0), &o, None).unwrap();
        assert_eq!(zero.pressure, direct.pressure, "{m:?}");
        assert_eq!(zero.approach, direct.approach);
        // A warm start from the solution converges at once to the same answer.
        let again = solver
            .solve_series(&gap, d0, g, &o, Some(&s.pressure))
            .unwrap();
        assert!((again.force - s.force).abs() < 1e-9 * s.force);
        assert!(again.iterations <= 2, "{m:?}: {}", again.iterations);
    }
    let mut solver = NormalSolver::new(grid, steel()).unwrap();
    for bad in [-1e-9, f64::NAN, f64::INFINITY] {
        match solver.solve_series(&gap, d0, bad, &SolveOptions::default(), None) {
            Err(Error::InvalidInput { param, .. }) => assert_eq!(param, "compliance"),
            other => panic!("compliance {bad}: {other:?}"),
        }
    }
}

/// One solve of a test problem, cold or from a warm start.
type Solve<'a> = dyn Fn(&mut NormalSolver, Option<&[f64]>) -> NormalSolution + 'a;

/// A gap symmetric across the rolling direction is solved on the half grid, with the whole
/// grid's answer (an independent solve of the same problem on every element): for a prescribed
/// force and approach, in series with a spring, from a warm start, on grids with padded vector
/// tails. A gap off by one part in 1e15 in one element is solved on the whole grid.
#[test]
fn symmetric_gaps_solve_on_the_half_grid_as_on_the_whole() {
    for &(n, ratio) in &[(24usize, 1.0 / 0.6), (26, 0.4), (32, 3.0), (50, 1.0)] {
        let (gap, grid, h) = hertz_problem(n, 1e5, 1.0, ratio, 1.4);
        let o = SolveOptions {
            tol: 1e-10,
            ..opts(Method::Cg)
        };
        let g = 0.3 * h.approach / 1e5;
        let mut half = NormalSolver::new(grid, steel()).unwrap();
        let mut whole = NormalSolver::new(grid, steel()).unwrap().whole_grid_only();
        let cases: [(&str, Box<Solve<'_>>); 3] = [
            (
                "force",
                Box::new(|s, p0| s.solve(&gap, Load::Force(1e5), &o, p0).unwrap()),
            ),
            (
                "approach",
                Box::new(|s, p0| s.solve(&gap, Load::Approach(h.approach), &o, p0).unwrap()),
            ),
            (
                "series",
                Box::new(|s, p0| s.solve_series(&gap, 1.2 * h.approach, g, &o, p0).unwrap()),
            ),
        ];
        for (what, solve) in &cases {
            let a = solve(&mut half, None);
            let b = solve(&mut whole, None);
            assert!(half.solved_on_half() && !whole.solved_on_half());
            let pmax = b.pressure.iter().copied().fold(0.0, f64::max);
            for (x, y) in a.pressure.iter().zip(&b.pressure) {
                assert!((x - y).abs() < 1e-8 * pmax, "{n} {what}: {x} vs {y}");
            }
            assert!((a.force - b.force).abs() < 1e-9 * b.force, "{n} {what}");
            assert!(
                (a.approach - b.approach).abs() < 1e-9 * b.approach,
                "{n} {what}"
            );
            assert_eq!(a.contact_mask, b.contact_mask, "{n} {what}");
            // The symmetric answer really is symmetric, element by element.
            for row in a.pressure.chunks_exact(n) {
                assert!(row.iter().zip(row.iter().rev()).all(|(l, r)| l == r));
            }
            let warm = solve(&mut half, Some(&a.pressure));
            assert!((warm.force - a.force).abs() < 1e-9 * a.force, "{n} {what}");
            assert!(warm.iterations <= 2, "{n} {what}: {}", warm.iterations);
        }
    }
    let (mut gap, grid, _) = hertz_problem(24, 1e5, 1.0, 1.0, 1.4);
    gap[5 * 24 + 3] *= 1.0 + 1e-15;
    let mut solver = NormalSolver::new(grid, steel()).unwrap();
    solver
        .solve(&gap, Load::Force(1e5), &opts(Method::Cg), None)
        .unwrap();
    assert!(!solver.solved_on_half());
}

/// The preconditioned solve's speed (docs/performance.md): Hertz gaps (solved on the half grid)
/// and wavy ones (on the whole grid), under a prescribed force and the approach it gives,
/// converge at tol 1e-8 in at most the iterations measured when this test was written (the
/// count is the same on every instruction set: the sums have a fixed order). A weaker initial
/// pressure, restart rule or direction takes more.
#[test]
fn solves_converge_in_the_measured_number_of_iterations() {
    let o = SolveOptions {
        tol: 1e-8,
        ..opts(Method::Cg)
    };
    let hertz = |n| {
        let (gap, grid, _) = hertz_problem(n, 1e5, 1.0, 1.0 / 0.6, 1.3);
        (gap, grid)
    };
    // (name, problem, at most the iterations under the force, then under its approach)
    let problems = [
        ("hertz 24", hertz(24), [9, 10]),
        ("hertz 64", hertz(64), [10, 12]),
        ("wavy 33 x 31", wavy_gap(33, 31, 0.1, 0.3), [9, 12]),
        ("wavy 80 x 40", wavy_gap(80, 40, 0.15, 1.1), [11, 13]),
    ];
    for (name, (gap, grid), [most_f, most_d]) in &problems {
        let f = solve_normal(gap, *grid, steel(), Load::Force(5e4), &o, None).unwrap();
        let d = solve_normal(gap, *grid, steel(), Load::Approach(f.approach), &o, None).unwrap();
        assert!(
            f.iterations <= *most_f,
            "{name}, force: {} iterations",
            f.iterations
        );
        assert!(
            d.iterations <= *most_d,
            "{name}, approach: {} iterations",
            d.iterations
        );
        assert!((d.force - 5e4).abs() < 1e-6 * 5e4, "{name}: {}", d.force);
    }
}

/// The initial level of a force-driven solve is the Hertz contact's edge for a sphere,
/// `h = a^2 / (2 R)` with `a^3 = 3 F R / (4 E*)`, to the grid's resolution; a flat gap (no
/// level set to grow) gives its own height.
#[test]
fn the_hertz_level_of_a_sphere_is_its_contact_edge() {
    let e_star = steel();
    for (radius, force) in [(0.3, 1e4), (0.5, 1e5), (0.1, 2e3)] {
        let a = (3.0 * force * radius / (4.0 * e_star)).cbrt();
        let edge = a * a / (2.0 * radius);
        let n = 240;
        let dx = 4.0 * a / n as f64;
        let c = (n as f64 - 1.0) / 2.0;
        let h: Vec<f64> = (0..n * n)
            .map(|k| {
                let (x, y) = (((k / n) as f64 - c) * dx, ((k % n) as f64 - c) * dx);
                (x * x + y * y) / (2.0 * radius) + 1e-6
            })
            .collect();
        let level = super::norm::hertz_level(&h, force, e_star, dx * dx) - 1e-6;
        assert!(
            (level - edge).abs() < 0.02 * edge,
            "{radius} {force}: {level} {edge}"
        );
    }
    let flat = vec![3e-6; 50];
    assert_eq!(super::norm::hertz_level(&flat, 1e4, e_star, 1e-8), 3e-6);
}
