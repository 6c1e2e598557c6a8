use super::*;

fn grid(n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

fn surface_of(f: impl Fn(f64, f64) -> f64, xi: &[f64], eta: &[f64]) -> SurfaceGrid {
    let v: Vec<f64> = xi
        .iter()
        .flat_map(|&x| eta.iter().map(move |&y| (x, y)))
        .map(|(x, y)| f(x, y))
        .collect();
    SurfaceGrid::new(xi, eta, &v, 0.5, 0.3).expect("valid surface")
}

#[test]
fn passes_through_samples_and_reproduces_bilinear() {
    let xi = [-0.02, -0.011, -0.004, 0.0, 0.007, 0.02];
    let eta = [-0.01, -0.002, 0.003, 0.01];
    let f = |x: f64, y: f64| 2e-4 + 2e-3 * x + 1e-3 * y + 0.5 * x * y;
    let s = surface_of(f, &xi, &eta);
    for &x in &xi {
        for &y in &eta {
            assert!((s.eval(x, y) - f(x, y)).abs() < 1e-17);
        }
    }
    // A natural spline reproduces lines, so the patches reproduce a bilinear function.
    for k in 0..50 {
        let x = -0.02 + 0.04 * k as f64 / 49.0;
        let y = -0.01 + 0.02 * ((k * 7) % 50) as f64 / 49.0;
        assert!((s.eval(x, y) - f(x, y)).abs() < 1e-15, "{x} {y}");
    }
    assert_eq!(s.eval(0.021, 0.0), 0.0);
    assert_eq!(s.eval(0.0, -0.0101), 0.0);
}

#[test]
fn is_c1_across_cell_edges() {
    let xi = grid(9, -0.02, 0.02);
    let eta = grid(7, -0.012, 0.012);
    let f = |x: f64, y: f64| 1e-3 * (1.0 + (150.0 * x).cos()) * (1.0 - (y / 0.013).powi(2));
    let s = surface_of(f, &xi, &eta);
    let e = 1e-9;
    // Slopes from the left and the right of an interior node line agree (C1) while the
    // second derivative may jump: the one-sided differences sit 3e apart, so they may differ
    // by 3e |D''| (< 1.4e-7 here); a kink of the patches would show at the 1e-3 level.
    for &x in &xi[1..8] {
        for y in [-0.007, 0.0013, 0.0049] {
            let left = (s.eval(x - e, y) - s.eval(x - 2.0 * e, y)) / e;
            let right = (s.eval(x + 2.0 * e, y) - s.eval(x + e, y)) / e;
            assert!((left - right).abs() < 1e-6 + 1e-5 * left.abs(), "{x} {y}");
        }
    }
    for &y in &eta[1..6] {
        for x in [-0.013, 0.0021] {
            let lo = (s.eval(x, y - e) - s.eval(x, y - 2.0 * e)) / e;
            let hi = (s.eval(x, y + 2.0 * e) - s.eval(x, y + e)) / e;
            assert!((lo - hi).abs() < 1e-6 + 1e-5 * lo.abs(), "{x} {y}");
        }
    }
}

#[test]
fn converges_at_fourth_order_inside() {
    // Interior error of a natural-spline interpolant falls as h^4 away from the ends.
    let f = |x: f64, y: f64| 1e-3 * (80.0 * x).sin().powi(2) * (60.0 * y).cos().powi(2);
    let err = |n: usize| {
        let s = surface_of(f, &grid(n, -0.04, 0.04), &grid(n, -0.04, 0.04));
        let mut e: f64 = 0.0;
        for a in 0..40 {
            for b in 0..40 {
                let (x, y) = (
                    -0.01 + 0.02 * a as f64 / 39.0,
                    -0.01 + 0.02 * b as f64 / 39.0,
                );
                e = e.max((s.eval(x, y) - f(x, y)).abs());
            }
        }
        e
    };
    let (e1, e2) = (err(41), err(81));
    let order = (e1 / e2).log2();
    assert!(order > 3.5, "order {order}: {e1:e} -> {e2:e}");
}

#[test]
fn minimum_of_a_bowl() {
    // A paraboloid pit D = d - x^2/(2a) - y^2/(2b) (cut at zero) on the round wheel and
    // crowned rail: c_R + c_Rr + D is flat-bottomed where the curvatures cancel; with a > R
    // the sum curves up along x, so the minimum at s = 0 is at x = 0, y = 0 with value d.
    let (d, a, b) = (4e-4, 2.0, 1.5);
    let xi = grid(161, -0.04, 0.04);
    let eta = grid(61, -0.03, 0.03);
    let pit = |x: f64, y: f64| (d - x * x / (2.0 * a) - y * y / (2.0 * b)).max(0.0);
    let s = surface_of(pit, &xi, &eta);
    let (v, x, y) = s.surface_min(0.5, &RailTerm::Crown(0.3), 0.0);
    assert!((v - d).abs() < 1e-7, "{v}");
    assert!(x.abs() < 1e-3 && y.abs() < 1e-3, "{x} {y}");
    // Far away the wheel is round: no drop.
    assert_eq!(
        s.surface_min(0.5, &RailTerm::Crown(0.3), 0.2),
        (0.0, 0.0, 0.0)
    );
}

#[test]
fn mirror_symmetric_data_gives_a_bitwise_symmetric_surface() {
    let xi = grid(31, -0.03, 0.03);
    let half: Vec<f64> = (0..=10).map(|k| 0.0017 * k as f64).collect();
    let eta: Vec<f64> = half
        .iter()
        .rev()
        .map(|v| -v)
        .chain(half[1..].iter().cloned())
        .collect();
    let f = |x: f64, y: f64| 1e-4 * (1.0 + (100.0 * x).cos()) * (1.0 + (90.0 * y).cos());
    let s = surface_of(f, &xi, &eta);
    assert!(s.is_mirror_symmetric());
    for k in 0..200 {
        let (x, y) = (
            -0.03 + 0.0003 * k as f64,
            0.017 * ((k * 37) % 200) as f64 / 200.0,
        );
        assert_eq!(s.eval(x, y).to_bits(), s.eval(x, -y).to_bits());
    }
    // An asymmetric one is not folded.
    let g = |x: f64, y: f64| f(x, y) * (1.0 + 10.0 * y);
    assert!(!surface_of(g, &xi, &eta).is_mirror_symmetric());
}

#[test]
fn refuses_bad_input() {
    let xi = [0.0, 0.01];
    let eta = [0.0, 0.01];
    let msg = |r: Result<SurfaceGrid>| r.unwrap_err().to_string();
    assert!(msg(SurfaceGrid::new(&xi, &eta, &[0.0; 3], 0.5, 0.3)).contains("2 x 2"));
    assert!(msg(SurfaceGrid::new(&xi, &eta, &[0.0; 4], 0.5, 0.3)).contains("somewhere"));
    assert!(msg(SurfaceGrid::new(
        &xi,
        &eta,
        &[0.0, -1e-6, 0.0, 1e-6],
        0.5,
        0.3
    ))
    .contains("removal[0, 1]"));
    assert!(msg(SurfaceGrid::new(&[0.01, 0.0], &eta, &[1e-6; 4], 0.5, 0.3)).contains("xi[1]"));
    assert!(msg(SurfaceGrid::new(&xi, &[0.0, 0.2], &[1e-6; 4], 0.5, 0.3)).contains("eta[1]"));
    assert!(msg(SurfaceGrid::new(&xi, &eta, &[f64::NAN; 4], 0.5, 0.3)).contains("removal"));
}
