//! Tests of Love's influence coefficients and their application ([`super`]): closed forms, the
//! dense matrix, and the same bits on every thread count and instruction set.

use super::*;

#[test]
fn centre_of_a_square() {
    // physics reference check: u = p 8 a asinh(1) / (pi E*) at the centre of a square of side 2a.
    let (a, e) = (1e-3, 1e11);
    let u = love_coefficient(0.0, 0.0, 2.0 * a, 2.0 * a, e);
    let expect = 8.0 * a * 1f64.asinh() / (std::f64::consts::PI * e);
    assert!((u - expect).abs() < 1e-14 * expect, "{u} {expect}");
}

#[test]
fn far_field_is_a_point_load() {
    // Far away the rectangle acts as a point force P = p dx dy: u = P / (pi E* r).
    let (dx, dy, e) = (1e-3, 2e-3, 1e11);
    let r = 0.5;
    let u = love_coefficient(r * 0.6, r * 0.8, dx, dy, e);
    let point = dx * dy / (std::f64::consts::PI * e * r);
    assert!((u - point).abs() < 1e-5 * point, "{u} {point}");
}

#[test]
fn fft_matches_dense() {
    // Up to DIRECT_X_MAX_ROWS rows the x direction is the direct product, above it the
    // column transforms: both against the dense matrix.
    assert!(Kernel::new(Grid::new(8, 6, 1e-3, 0.7e-3).unwrap(), 1e11)
        .unwrap()
        .conv
        .direct_x
        .is_some());
    assert!(Kernel::new(Grid::new(40, 3, 1e-3, 0.7e-3).unwrap(), 1e11)
        .unwrap()
        .conv
        .direct_x
        .is_none());
    // 16 x 31 and 30 x 60 pad to powers of two (64 for 62, 64 and 128 for 60 and 120) past
    // the 2n of the others, and their preconditioners to 32 and 64.
    let padded = Kernel::new(Grid::new(30, 60, 1e-3, 0.7e-3).unwrap(), 1e11).unwrap();
    assert_eq!((padded.conv.mx, padded.conv.my), (64, 128));
    assert_eq!((padded.precond.mx, padded.precond.my), (32, 64));
    // 40 x 30: the column transforms on a padded grid.
    let cases = [
        (1, 1),
        (1, 5),
        (4, 1),
        (5, 7),
        (8, 6),
        (40, 3),
        (16, 31),
        (30, 60),
        (70, 12),
        (40, 30),
    ];
    for &(nx, ny) in &cases {
        let grid = Grid::new(nx, ny, 1e-3, 0.7e-3).unwrap();
        let a = influence_matrix(&grid, 1e11).unwrap();
        // The entries against Love's closed form on the small grids (far from the element its
        // four terms nearly cancel, and the two evaluations part by more than 1e-12).
        let entries = if grid.len() <= 120 { grid.len() } else { 0 };
        for r in 0..entries {
            for q in 0..entries {
                let (di, dj) = ((r / ny).abs_diff(q / ny), (r % ny).abs_diff(q % ny));
                let direct =
                    love_coefficient(di as f64 * 1e-3, dj as f64 * 0.7e-3, 1e-3, 0.7e-3, 1e11);
                assert!((a[(r, q)] - direct).abs() < 1e-12 * direct);
            }
        }
        let k = Kernel::new(grid, 1e11).unwrap();
        let mut s = k.scratch();
        // Pressures with the first and last rows empty (the direct product skips them).
        let p: Vec<f64> = (0..grid.len())
            .map(|i| {
                let row = i / ny;
                if nx > 2 && (row == 0 || row == nx - 1) {
                    0.0
                } else {
                    ((i * 7919) % 13) as f64 * 1e6
                }
            })
            .collect();
        let mut out = vec![0.0; grid.len()];
        k.apply(&p, &mut out, &mut s);
        let mut sparse = vec![0.0; grid.len()];
        let pairs: Vec<(usize, f64)> = p.iter().copied().enumerate().collect();
        k.add_sparse(&pairs, &mut sparse);
        for r in 0..grid.len() {
            let dense: f64 = (0..grid.len()).map(|c| a[(r, c)] * p[c]).sum();
            assert!(
                (out[r] - dense).abs() < 1e-12 * dense.abs().max(1e-9),
                "{nx}x{ny}"
            );
            assert!((sparse[r] - dense).abs() < 1e-12 * dense.abs().max(1e-9));
        }
    }
}

#[test]
fn threaded_transforms_match_serial_bits_and_direct_sums() {
    threaded_case(100, 90);
    // Periods padded to powers of two (1024 x 128 for 500 x 60), threaded.
    threaded_case(500, 60);
}

fn threaded_case(nx: usize, ny: usize) {
    let grid = Grid::new(nx, ny, 1e-4, 1.3e-4).unwrap();
    let k = Kernel::new(grid, 1e11).unwrap();
    assert!(k.conv.parallel);
    let p: Vec<f64> = (0..grid.len())
        .map(|i| {
            if (i / ny) % 7 == 3 {
                0.0
            } else {
                ((i * 31) % 17) as f64
            }
        })
        .collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut s = k.scratch();
            let (mut a, mut b) = (vec![0.0; grid.len()], vec![0.0; grid.len()]);
            k.apply(&p, &mut a, &mut s);
            k.precondition(&p, &mut b, &mut s);
            (a, b)
        })
    };
    let (a1, b1) = run(1);
    let (a2, b2) = run(2);
    assert!(a1.iter().zip(&a2).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(b1.iter().zip(&b2).all(|(x, y)| x.to_bits() == y.to_bits()));
    let pairs: Vec<(usize, f64)> = p
        .iter()
        .copied()
        .enumerate()
        .filter(|e| e.1 != 0.0)
        .collect();
    let mut direct = vec![0.0; grid.len()];
    k.add_sparse(&pairs, &mut direct);
    for (x, y) in a1.iter().zip(&direct) {
        assert!((x - y).abs() < 1e-11 * y.abs());
    }
}

/// The direct product gives the same bits on the scalar, AVX2 and AVX-512 paths (those the
/// CPU has), on row lengths of 16 to 144 values (tiles of every width on some path).
#[test]
fn direct_product_same_bits_on_every_instruction_set() {
    let arches = crate::simd::dispatch_arches();
    for &(nx, ny) in &[(3, 2), (7, 9), (24, 24), (13, 64), (32, 30)] {
        let grid = Grid::new(nx, ny, 1e-4, 1.3e-4).unwrap();
        let mut k = Kernel::new(grid, 1e11).unwrap();
        let p: Vec<f64> = (0..grid.len())
            .map(|i| ((i * 7919) % 17) as f64 * 1e6 - 3e6)
            .collect();
        let mut results = Vec::new();
        for &arch in &arches {
            k.conv.arch = arch;
            let mut s = k.scratch();
            let mut out = vec![0.0; grid.len()];
            k.apply(&p, &mut out, &mut s);
            results.push(out);
        }
        for r in &results[1..] {
            let same = r
                .iter()
                .zip(&results[0])
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "{nx} x {ny}");
        }
    }
}

/// A symmetric field `p(i, j) = p(i, ny - 1 - j)` of the grid from its half `q`, with rows
/// of zeros (some of them skipped in the products).
fn mirror_pair(nx: usize, ny: usize) -> (Vec<f64>, Vec<f64>) {
    let nh = ny / 2;
    let q: Vec<f64> = (0..nx * nh)
        .map(|k| {
            if (k / nh) % 5 == 2 {
                0.0
            } else {
                ((k * 7919) % 23) as f64 * 1e6 - 4e6
            }
        })
        .collect();
    let mut p = vec![0.0; nx * ny];
    for i in 0..nx {
        for m in 0..nh {
            p[i * ny + nh + m] = q[i * nh + m];
            p[i * ny + nh - 1 - m] = q[i * nh + m];
        }
    }
    (p, q)
}

/// On symmetric fields the mirrored product, preconditioner and direct sums are the
/// whole grid's (cropped to the half) up to rounding, on grids with and without zero-padded
/// tails of every vector tile; grids with odd `ny` or too many rows have none.
#[test]
fn mirrored_operators_match_the_whole_grid_on_symmetric_fields() {
    for &(nx, ny) in &[
        (1, 2),
        (3, 4),
        (7, 10),
        (24, 24),
        (13, 30),
        (32, 64),
        (20, 6),
    ] {
        let grid = Grid::new(nx, ny, 1e-4, 1.3e-4).unwrap();
        let k = Kernel::new(grid, 1e11).unwrap();
        let half = k.mirrored().unwrap();
        let (p, q) = mirror_pair(nx, ny);
        let nh = ny / 2;
        let mut s = k.scratch();
        let crop = |full: &[f64]| -> Vec<f64> {
            full.chunks_exact(ny)
                .flat_map(|r| r[nh..].to_vec())
                .collect()
        };
        let close = |a: &[f64], b: &[f64], what: &str| {
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 0.0, "{what}");
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() <= 1e-12 * scale, "{what} {nx}x{ny}: {x} {y}");
            }
        };
        let mut full = vec![0.0; grid.len()];
        let mut out = vec![0.0; q.len()];
        k.apply(&p, &mut full, &mut s);
        Influence::apply(&half, &q, &mut out, &mut s);
        close(&out, &crop(&full), "product");
        k.precondition(&p, &mut full, &mut s);
        Influence::precondition(&half, &q, &mut out, &mut s);
        close(&out, &crop(&full), "preconditioner");
        let pairs: Vec<(usize, f64)> = q
            .iter()
            .copied()
            .enumerate()
            .filter(|e| e.1 != 0.0)
            .collect();
        let mut direct = vec![0.0; q.len()];
        half.add_sparse(&pairs, &mut direct);
        k.apply(&p, &mut full, &mut s);
        close(&direct, &crop(&full), "direct sums");
        assert_eq!(half.unknown_area(), 2.0 * grid.element_area());
    }
    for &(nx, ny) in &[(4, 5), (65, 8)] {
        let k = Kernel::new(Grid::new(nx, ny, 1e-4, 1e-4).unwrap(), 1e11).unwrap();
        assert!(k.mirrored().is_none(), "{nx} x {ny}");
    }
}

/// The mirrored product and preconditioner give the same bits on every instruction set.
#[test]
fn mirrored_operators_same_bits_on_every_instruction_set() {
    let arches = crate::simd::dispatch_arches();
    for &(nx, ny) in &[(3, 4), (24, 24), (13, 30), (32, 64)] {
        let grid = Grid::new(nx, ny, 1e-4, 1.3e-4).unwrap();
        let mut k = Kernel::new(grid, 1e11).unwrap();
        let (_, q) = mirror_pair(nx, ny);
        let mut results = Vec::new();
        for &arch in &arches {
            k.conv.arch = arch;
            let half = k.mirrored().unwrap();
            let mut s = k.scratch();
            let (mut a, mut b) = (vec![0.0; q.len()], vec![0.0; q.len()]);
            Influence::apply(&half, &q, &mut a, &mut s);
            Influence::precondition(&half, &q, &mut b, &mut s);
            results.push((a, b));
        }
        for r in &results[1..] {
            let same =
                |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(
                same(&r.0, &results[0].0) && same(&r.1, &results[0].1),
                "{nx} x {ny}"
            );
        }
    }
}
