//! Kalker's NORM active-set method (Kalker, Three-dimensional elastic bodies in rolling contact,
//! 1990, ch. 3; the paper's Section 4).
//!
//! On the current contact set C the deformed gap vanishes, `A_CC p_C = delta - h_C`, solved with a
//! dense Cholesky factorisation of `A_CC` (faer, sequential so that batch solves on rayon do not
//! oversubscribe and give the same bits on any thread count). For a prescribed force the approach
//! follows from the force balance: with `A_CC u = 1` and `A_CC w = h_C`,
//! `delta = (F/S + 1'w) / (1'u)` and `p_C = delta u - w`. Then elements of C with `p < 0` leave the
//! set; if none, elements outside with `g < -tol (delta - min h)` enter it; the set is final when
//! neither happens.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::{factor, solve as llt_solve};
use faer::{Conj, Mat, Par};

use super::influence::Kernel;
use super::{Load, SolveOptions};
use crate::error::{Error, Result};

/// Gap level `L` of the expected contact edge under the force `force`, from the Hertz contact of
/// the equivalent circle: a gap whose level set `{h < L}` has area `S_L` behaves like a sphere of
/// radius `R_e = S_L / (2 pi L)`, whose Hertz contact (`a^3 = 3 F R_e / (4 E*)`, edge at
/// `h = a^2 / (2 R_e)`) gives `a = 3 F / (8 L E*)`; `L` solves `S_L = pi a^2`. Exact for a
/// paraboloid, a good start for any smooth gap. Levels are measured from `min h`.
pub(crate) fn hertz_level(h: &[f64], force: f64, e_star: f64, element_area: f64) -> f64 {
    let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
    let h_max = h.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let range = h_max - h_min;
    if range.is_nan() || range <= 0.0 {
        return h_max;
    }
    // Reached once the area of {h < level} (k elements) covers the equivalent Hertz circle.
    let reached = |k: usize, level: f64| {
        let l = level - h_min;
        l > 0.0 && {
            let a = 3.0 * force / (8.0 * l * e_star);
            k as f64 * element_area >= std::f64::consts::PI * a * a
        }
    };
    // The condition is monotonic in the level: find its bin in a histogram (one pass), then sort
    // only that bin's values.
    const BINS: usize = 256;
    let bin = |x: f64| (((x - h_min) / range * BINS as f64) as usize).min(BINS - 1);
    let mut counts = [0usize; BINS];
    for &x in h {
        counts[bin(x)] += 1;
    }
    let mut below = 0;
    for (b, &c) in counts.iter().enumerate() {
        let top = h_min + range * (b + 1) as f64 / BINS as f64;
        if reached(below + c, top) {
            let mut vals: Vec<f64> = h.iter().copied().filter(|&x| bin(x) == b).collect();
            vals.sort_unstable_by(f64::total_cmp);
            for (k, &level) in vals.iter().enumerate() {
                if reached(below + k, level) {
                    return level;
                }
            }
            return top;
        }
        below += c;
    }
    h_max
}

/// Initial contact set: the warm start's support, or the region where the gap is small.
fn initial_set(kernel: &Kernel, h: &[f64], load: Load, init: Option<&[f64]>) -> Vec<bool> {
    if let Some(p0) = init {
        if p0.iter().any(|&p| p > 0.0) {
            return p0.iter().map(|&p| p > 0.0).collect();
        }
    }
    let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
    let level = match load {
        // Hertz: the contact edge lies near h = delta / 2.
        Load::Approach(d) => h_min + 0.5 * (d - h_min),
        Load::Force(f) => hertz_level(h, f, kernel.e_star, kernel.grid.element_area()),
    };
    h.iter().map(|&x| x <= level).collect()
}

fn not_converged(iterations: usize, residual: f64, tol: f64) -> Error {
    Error::NotConverged {
        solver: "NORM active set".into(),
        iterations,
        residual,
        tol,
    }
}

/// Solves the normal problem on the kernel's grid, with the series compliance `compliance`
/// (m/Pa) added to every influence coefficient (0 for the plain problem); returns
/// `(pressure, approach, iterations)`.
pub(crate) fn solve(
    kernel: &Kernel,
    h: &[f64],
    load: Load,
    compliance: f64,
    opts: &SolveOptions,
    init: Option<&[f64]>,
) -> Result<(Vec<f64>, f64, usize)> {
    let grid = kernel.grid;
    let (n, ny) = (grid.len(), grid.ny);
    let area = grid.element_area();
    let h_min = h.iter().copied().fold(f64::INFINITY, f64::min);
    let mut active = initial_set(kernel, h, load, init);
    let coeff = |r: usize, s: usize| -> f64 {
        kernel.coeff[(r / ny).abs_diff(s / ny) * ny + (r % ny).abs_diff(s % ny)] + compliance
    };
    let mut p = vec![0.0; n];
    let mut last_violation = f64::INFINITY;
    for it in 1..=opts.max_iter {
        let idx: Vec<usize> = (0..n).filter(|&k| active[k]).collect();
        if idx.is_empty() {
            // Everything was released: restart from the first point of contact.
            let k0 = (0..n).min_by(|&a, &b| h[a].total_cmp(&h[b])).unwrap_or(0);
            active[k0] = true;
            continue;
        }
        let m = idx.len();
        let mut l = Mat::from_fn(m, m, |r, s| coeff(idx[r], idx[s]));
        let req = factor::cholesky_in_place_scratch::<f64>(m, Par::Seq, Default::default());
        factor::cholesky_in_place(
            l.as_mut(),
            Default::default(),
            Par::Seq,
            MemStack::new(&mut MemBuffer::new(req)),
            Default::default(),
        )
        .map_err(|_| not_converged(it, f64::NAN, opts.tol))?;
        let delta;
        let mut rhs = match load {
            Load::Force(_) => Mat::from_fn(m, 2, |r, c| if c == 0 { 1.0 } else { h[idx[r]] }),
            Load::Approach(d) => Mat::from_fn(m, 1, |r, _| d - h[idx[r]]),
        };
        let sreq = llt_solve::solve_in_place_scratch::<f64>(m, rhs.ncols(), Par::Seq);
        llt_solve::solve_in_place_with_conj(
            l.as_ref(),
            Conj::No,
            rhs.as_mut(),
            Par::Seq,
            MemStack::new(&mut MemBuffer::new(sreq)),
        );
        p.fill(0.0);
        match load {
            Load::Force(f) => {
                let (mut su, mut sw) = (0.0, 0.0);
                for r in 0..m {
                    su += rhs[(r, 0)];
                    sw += rhs[(r, 1)];
                }
                delta = (f / area + sw) / su;
                for (r, &k) in idx.iter().enumerate() {
                    p[k] = delta * rhs[(r, 0)] - rhs[(r, 1)];
                }
            }
            Load::Approach(d) => {
                delta = d;
                for (r, &k) in idx.iter().enumerate() {
                    p[k] = rhs[(r, 0)];
                }
            }
        }
        if !delta.is_finite() || idx.iter().any(|&k| !p[k].is_finite()) {
            return Err(not_converged(it, f64::NAN, opts.tol));
        }
        let mut released = false;
        for &k in &idx {
            if p[k] < 0.0 {
                active[k] = false;
                p[k] = 0.0;
                released = true;
            }
        }
        if released {
            continue;
        }
        // Deformed gap outside the set, from the set's pressures.
        let limit = opts.tol * (delta - h_min);
        let mut added = false;
        let mut worst = 0.0_f64;
        for k in 0..n {
            if active[k] {
                continue;
            }
            let g = h[k] - delta + idx.iter().map(|&s| coeff(k, s) * p[s]).sum::<f64>();
            if g < -limit {
                active[k] = true;
                added = true;
                worst = worst.max(-g / (delta - h_min));
            }
        }
        if !added {
            return Ok((p, delta, it));
        }
        last_violation = worst;
    }
    Err(not_converged(opts.max_iter, last_violation, opts.tol))
}
