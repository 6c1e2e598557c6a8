//! The sleeper on its ballast in the real coordinates of its damped modes.
//!
//! With linear ballast, one sleeper's modal equations (eq. 3 with the ballast forces) are a
//! linear system `x' = A x + G u` in `x = [q; p]`, driven by the pad forces `u` and read at the
//! rail seats. When the free-free modes have a mirror parity and the ballast points are
//! mirrored ([`SleeperModes::parity`]), the ballast couples only modes of the same parity, and
//! the pads load the symmetric modes by `P_0 + P_1` and the antisymmetric ones by `P_0 - P_1`:
//! `A` splits into one block per parity, each with one input.
//!
//! Each block is diagonalised, `A = T M T^-1`, with the real form of its eigenvectors (a
//! complex pair `lambda = sigma +- i w` gives the columns `Re v`, `Im v`; real eigenvalues are
//! paired in order), so that `M` is block diagonal with 2 x 2 blocks. In the coordinates
//! `z = T^-1 x` a pair `(a, b)` obeys
//!
//! ```text
//! a' = m11 a + m12 b + g_a u,   b' = m21 a + m22 b + g_b u
//! ```
//!
//! and the seat's displacement and velocity are `sum d_a a + d_b b` and `sum v_a a + v_b b`
//! (the seat of the left rail; the right one sees the symmetric part plus, the antisymmetric
//! part minus). This is an exact change of coordinates of the same equations (to rounding): the
//! ballast's point products drop out of the right-hand side, which leaves about 14 operations
//! per pair and sleeper against about 25 per mode in the modal coordinates.
//!
//! Each pair is scaled so that its largest modal displacement, weighted by the mode's seat
//! amplitude, is one: `a` and `b` are then displacements of the order of the seat's.

use super::sleeper::SleeperModes;
use super::support::Support;
use nalgebra::DMatrix;

/// Largest `|T M T^-1 - A|` accepted, relative to the largest entry of `A` (the eigenvectors'
/// conditioning times rounding; a defective or nearly defective block fails it and the model
/// keeps the modal coordinates).
const RECONSTRUCTION_TOL: f64 = 1e-9;

/// Imaginary parts below this fraction of `|lambda|` count as real eigenvalues.
const REAL_TOL: f64 = 1e-12;

/// One sleeper's damped-mode coordinates (see the module documentation).
#[derive(Clone, Debug)]
pub struct SleeperBlocks {
    /// `[m11, m12, m21, m22]` of each pair.
    pub m: Vec<[f64; 4]>,
    /// Input gains `[g_a, g_b]` of each pair (per unit of `P_0 +- P_1`).
    pub g: Vec<[f64; 2]>,
    /// Left-seat displacement weights `[d_a, d_b]` of each pair.
    pub disp: Vec<[f64; 2]>,
    /// Left-seat velocity weights `[v_a, v_b]` of each pair.
    pub vel: Vec<[f64; 2]>,
    /// The free-free modes of each parity (symmetric, antisymmetric).
    modes: [Vec<usize>; 2],
    /// Per parity, `T` (`x_P = [q_P; p_P]` from `z_P = [a_0, b_0, a_1, b_1, ...]`) and `T^-1`.
    t: [DMatrix<f64>; 2],
    t_inv: [DMatrix<f64>; 2],
    /// Largest `kappa_inf(T) = |T|_inf |T^-1|_inf` of the parities.
    condition: f64,
    /// Largest `kappa_inf(T) |A|_inf` of the parities (see [`SleeperBlocks::rounding_gain`]).
    gain: f64,
}

impl SleeperBlocks {
    /// The blocks of the sleeper modes `sl` on the ballast points `ballast` (one point's
    /// spring-damper), or `None` when the ballast is nonlinear, the modes have no mirror
    /// parity, or a block is not diagonalisable to 1e-9 of its largest entry (for instance a
    /// sleeper free to pitch on a single ballast point).
    pub fn new(sl: &SleeperModes, ballast: &Support) -> Option<Self> {
        if !ballast.is_linear() {
            return None;
        }
        let sign = sl.parity.as_ref()?;
        let nm = sl.omega.len();
        let modes: [Vec<usize>; 2] = [
            (0..nm).filter(|&k| sign[k] > 0.0).collect(),
            (0..nm).filter(|&k| sign[k] < 0.0).collect(),
        ];
        let amp = sl.seat_amplitude();
        let mut out = SleeperBlocks {
            m: Vec::with_capacity(nm),
            g: Vec::with_capacity(nm),
            disp: Vec::with_capacity(nm),
            vel: Vec::with_capacity(nm),
            modes: [vec![], vec![]],
            t: [DMatrix::zeros(0, 0), DMatrix::zeros(0, 0)],
            t_inv: [DMatrix::zeros(0, 0), DMatrix::zeros(0, 0)],
            condition: 0.0,
            gain: 0.0,
        };
        for (par, ks) in modes.iter().enumerate() {
            let n = ks.len();
            if n == 0 {
                // No mode of this parity: its maps stay empty.
                continue;
            }
            let two_zw: Vec<f64> = ks
                .iter()
                .map(|&k| 2.0 * sl.damping_ratio[k] * sl.omega[k])
                .collect();
            // Ballast matrix of the parity's modes, sum_b c_b c_b^T.
            let btb = DMatrix::<f64>::from_fn(n, n, |i, j| {
                sl.ballast.iter().map(|c| c[ks[i]] * c[ks[j]]).sum::<f64>()
            });
            let (kb, cb) = (ballast.stiffness, ballast.damping);
            // q' = -2 zeta w q + p; p' = -w^2 q - B^T (k_b B q + c_b B q') + s u.
            let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
            for i in 0..n {
                a[(i, i)] = -two_zw[i];
                a[(i, n + i)] = 1.0;
                a[(n + i, i)] -= sl.omega[ks[i]].powi(2);
                for j in 0..n {
                    a[(n + i, j)] += -kb * btb[(i, j)] + cb * btb[(i, j)] * two_zw[j];
                    a[(n + i, n + j)] = -cb * btb[(i, j)];
                }
            }
            let t = real_eigenbasis(&a, ks, &amp)?;
            let t_inv = t.clone().try_inverse()?;
            let mblk = &t_inv * &a * &t;
            let scale = a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            for i in 0..2 * n {
                for j in 0..2 * n {
                    if i / 2 != j / 2 && mblk[(i, j)].abs() > RECONSTRUCTION_TOL * scale {
                        return None;
                    }
                }
            }
            let back = &t * &mblk * &t_inv;
            if (&back - &a)
                .iter()
                .any(|v| v.abs() > RECONSTRUCTION_TOL * scale)
            {
                return None;
            }
            for c in 0..n {
                let (i, j) = (2 * c, 2 * c + 1);
                out.m
                    .push([mblk[(i, i)], mblk[(i, j)], mblk[(j, i)], mblk[(j, j)]]);
                // Input: p'_i += s_0,k u for the parity's modes.
                let g = |col: usize| -> f64 {
                    (0..n)
                        .map(|r| t_inv[(col, n + r)] * sl.seat[0][ks[r]])
                        .sum()
                };
                out.g.push([g(i), g(j)]);
                // Left seat: u = sum s_0,k q_k, u' = sum s_0,k (-2 zeta w q_k + p_k).
                let d =
                    |col: usize| -> f64 { (0..n).map(|r| sl.seat[0][ks[r]] * t[(r, col)]).sum() };
                let v = |col: usize| -> f64 {
                    (0..n)
                        .map(|r| sl.seat[0][ks[r]] * (-two_zw[r] * t[(r, col)] + t[(n + r, col)]))
                        .sum()
                };
                out.disp.push([d(i), d(j)]);
                out.vel.push([v(i), v(j)]);
            }
            let kappa = inf_norm(&t) * inf_norm(&t_inv);
            out.condition = out.condition.max(kappa);
            out.gain = out.gain.max(kappa * inf_norm(&a));
            out.t[par] = t;
            out.t_inv[par] = t_inv;
        }
        out.modes = modes;
        Some(out)
    }

    /// Condition number `|T|_inf |T^-1|_inf` of the change to pair coordinates (the largest of
    /// the two parities). A state taken to pair coordinates, advanced and taken back carries
    /// rounding errors up to about this factor times the machine epsilon, relative to the
    /// state's size: about 1e5 for the default sleepers, so about 1e-11 relative.
    pub fn condition(&self) -> f64 {
        self.condition
    }

    /// `kappa_inf(T) |A|_inf` (1/s, the largest of the parities): a bound of the rounding error
    /// of the right-hand side `T M T^-1 x` against `A x` is about `2n eps` times this times
    /// `|x|_inf`, for blocks of `n` pairs.
    pub fn rounding_gain(&self) -> f64 {
        self.gain
    }

    /// Number of pairs (the number of sleeper modes).
    pub fn len(&self) -> usize {
        self.m.len()
    }

    /// True without any pair (never after a successful `new`).
    pub fn is_empty(&self) -> bool {
        self.m.is_empty()
    }

    /// Number of pairs of the symmetric modes: they come first, the antisymmetric ones after.
    pub fn n_sym(&self) -> usize {
        self.modes[0].len()
    }

    /// Parity of pair `c`: 1 symmetric, -1 antisymmetric.
    pub fn sign(&self, c: usize) -> f64 {
        if c < self.n_sym() {
            1.0
        } else {
            -1.0
        }
    }

    /// One sleeper's modal coordinates `(q, p)` (`nm` each) to its pair coordinates `(a, b)`.
    pub fn to_pairs(&self, q: &[f64], p: &[f64], a: &mut [f64], b: &mut [f64]) {
        self.map(false, (q, p), (a, b));
    }

    /// One sleeper's pair coordinates `(a, b)` to its modal coordinates `(q, p)`.
    pub fn to_modal(&self, a: &[f64], b: &[f64], q: &mut [f64], p: &mut [f64]) {
        self.map(true, (a, b), (q, p));
    }

    fn map(&self, to_modal: bool, x: (&[f64], &[f64]), y: (&mut [f64], &mut [f64])) {
        let mut c0 = 0;
        for (par, ks) in self.modes.iter().enumerate() {
            let n = ks.len();
            // Where entry `i` of the parity's vector lives, as (0 for q or a, 1 for p or b,
            // index): in the modal layout `[q_P; p_P]` or in the pair layout `[a_0, b_0, ...]`.
            let slot = |modal: bool, i: usize| {
                if modal {
                    (i / n, ks[i % n])
                } else {
                    (i % 2, c0 + i / 2)
                }
            };
            let src = DMatrix::from_fn(2 * n, 1, |i, _| match slot(!to_modal, i) {
                (0, k) => x.0[k],
                (_, k) => x.1[k],
            });
            let map = if to_modal {
                &self.t[par]
            } else {
                &self.t_inv[par]
            };
            let dst = map * src;
            for i in 0..2 * n {
                match slot(to_modal, i) {
                    (0, k) => y.0[k] = dst[i],
                    (_, k) => y.1[k] = dst[i],
                }
            }
            c0 += n;
        }
    }
}

/// The largest row sum of `|m|`.
fn inf_norm(m: &DMatrix<f64>) -> f64 {
    m.row_iter()
        .map(|r| r.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The real eigenbasis of `a` (`2n x 2n`): per complex pair `sigma + i w` (`w > 0`) the columns
/// `Re v`, `Im v`; real eigenvalues paired in ascending order; pairs ordered by `|lambda|`.
/// Each pair is scaled so that its largest modal displacement entry (rows `0..n`, weighted by
/// `amp[ks[row]]`, the complex modulus for a complex pair) is one. `None` if the eigensolver
/// fails or the real eigenvalues are odd in number.
fn real_eigenbasis(a: &DMatrix<f64>, ks: &[usize], amp: &[f64]) -> Option<DMatrix<f64>> {
    let n2 = a.nrows();
    let n = n2 / 2;
    let fa = faer::Mat::<f64>::from_fn(n2, n2, |i, j| a[(i, j)]);
    let evd = fa.eigen().ok()?;
    let s = evd.S().column_vector();
    let u = evd.U();
    let mut complex: Vec<usize> = vec![];
    let mut real: Vec<usize> = vec![];
    for i in 0..n2 {
        let l = s[i];
        let m = l.re.hypot(l.im);
        if !m.is_finite() {
            return None;
        }
        if l.im.abs() <= REAL_TOL * m {
            real.push(i);
        } else if l.im > 0.0 {
            complex.push(i);
        }
    }
    if real.len() % 2 != 0 || complex.len() + real.len() / 2 != n {
        return None;
    }
    real.sort_by(|&x, &y| s[x].re.total_cmp(&s[y].re));
    // Columns of each pair, with a sort key.
    let mut pairs: Vec<(f64, [Vec<f64>; 2])> = vec![];
    for &i in &complex {
        let re: Vec<f64> = (0..n2).map(|r| u[(r, i)].re).collect();
        let im: Vec<f64> = (0..n2).map(|r| u[(r, i)].im).collect();
        let big = (0..n)
            .map(|r| re[r].hypot(im[r]) * amp[ks[r]])
            .fold(0.0f64, f64::max);
        if big.is_nan() || big <= 0.0 {
            return None;
        }
        let l = s[i];
        pairs.push((
            l.re.hypot(l.im),
            [
                re.iter().map(|v| v / big).collect(),
                im.iter().map(|v| v / big).collect(),
            ],
        ));
    }
    for w in real.chunks_exact(2) {
        let cols: Vec<Vec<f64>> = w
            .iter()
            .map(|&i| {
                let c: Vec<f64> = (0..n2).map(|r| u[(r, i)].re).collect();
                let big = (0..n)
                    .map(|r| c[r].abs() * amp[ks[r]])
                    .fold(0.0f64, f64::max);
                c.iter().map(|v| v / big).collect()
            })
            .collect();
        if cols.iter().any(|c| c.iter().any(|v| !v.is_finite())) {
            return None;
        }
        pairs.push((s[w[0]].re.abs(), [cols[0].clone(), cols[1].clone()]));
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut t = DMatrix::<f64>::zeros(n2, n2);
    for (c, (_, cols)) in pairs.iter().enumerate() {
        for r in 0..n2 {
            t[(r, 2 * c)] = cols[0][r];
            t[(r, 2 * c + 1)] = cols[1][r];
        }
    }
    Some(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::{SleeperModel, TrackModel, TrackParams};

    fn blocks(p: &TrackParams) -> (TrackModel, Option<SleeperBlocks>) {
        let t = TrackModel::new(p).expect("track");
        let b = SleeperBlocks::new(&t.sleeper, &t.ballast_point);
        (t, b)
    }

    /// Integrates one sleeper on its ballast under a pad-force history in both coordinates
    /// (fine fixed-step RK4 on each) and compares the seat displacements: the same system.
    #[test]
    fn pair_coordinates_are_the_same_sleeper() {
        let mut rigid = TrackParams::case_b();
        rigid.sleeper.model = SleeperModel::Rigid;
        let mut seven = TrackParams::case_a();
        seven.ballast_points = 7;
        for p in [TrackParams::case_a(), TrackParams::case_b(), rigid, seven] {
            let (t, b) = blocks(&p);
            let b = b.expect("blocks");
            let sl = &t.sleeper;
            let nm = sl.omega.len();
            assert_eq!(b.len(), nm);
            assert!(!b.is_empty());
            // A condition number is at least 1; the change to pairs is well conditioned enough
            // for its rounding (documented: about 1e5 for the default sleepers).
            assert!(
                b.condition() >= 1.0 && b.condition() < 1e8,
                "{}",
                b.condition()
            );
            assert!(b.rounding_gain() > b.condition(), "{}", b.rounding_gain());
            if p == TrackParams::case_a() {
                assert!((1e4..1e6).contains(&b.condition()), "{}", b.condition());
            }
            let bp = t.ballast_point;
            let force = |time: f64| -> [f64; 2] {
                [1e4 * (2e3 * time).sin(), 5e3 * (3.1e3 * time).cos() - 5e3]
            };
            // Modal form, point by point.
            let modal = |time: f64, x: &[f64], d: &mut [f64]| {
                let (q, pm) = x.split_at(nm);
                let mut v = vec![0.0; nm];
                for k in 0..nm {
                    v[k] = -2.0 * sl.damping_ratio[k] * sl.omega[k] * q[k] + pm[k];
                    d[k] = v[k];
                }
                let f = force(time);
                for k in 0..nm {
                    d[nm + k] =
                        -sl.omega[k].powi(2) * q[k] + sl.seat[0][k] * f[0] + sl.seat[1][k] * f[1];
                }
                for c in &sl.ballast {
                    let u: f64 = (0..nm).map(|k| c[k] * q[k]).sum();
                    let ud: f64 = (0..nm).map(|k| c[k] * v[k]).sum();
                    let fb = bp.stiffness * u + bp.damping * ud;
                    for k in 0..nm {
                        d[nm + k] -= c[k] * fb;
                    }
                }
            };
            let pairs = |time: f64, z: &[f64], d: &mut [f64]| {
                let f = force(time);
                for c in 0..nm {
                    let u = f[0] + b.sign(c) * f[1];
                    let [m11, m12, m21, m22] = b.m[c];
                    let (a, bb) = (z[c], z[nm + c]);
                    d[c] = m11 * a + m12 * bb + b.g[c][0] * u;
                    d[nm + c] = m21 * a + m22 * bb + b.g[c][1] * u;
                }
            };
            type Rhs<'a> = &'a dyn Fn(f64, &[f64], &mut [f64]);
            let rk4 = |f: Rhs<'_>, x: &mut Vec<f64>, h: f64, steps: usize| {
                let n = x.len();
                let (mut k1, mut k2, mut k3, mut k4) =
                    (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                let mut tmp = vec![0.0; n];
                let mut out = vec![];
                for s in 0..steps {
                    let t0 = s as f64 * h;
                    f(t0, x, &mut k1);
                    for i in 0..n {
                        tmp[i] = x[i] + 0.5 * h * k1[i];
                    }
                    f(t0 + 0.5 * h, &tmp, &mut k2);
                    for i in 0..n {
                        tmp[i] = x[i] + 0.5 * h * k2[i];
                    }
                    f(t0 + 0.5 * h, &tmp, &mut k3);
                    for i in 0..n {
                        tmp[i] = x[i] + h * k3[i];
                    }
                    f(t0 + h, &tmp, &mut k4);
                    for i in 0..n {
                        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                    }
                    out.push(x.clone());
                }
                out
            };
            let (h, steps) = (2e-6, 2000);
            let mut x = vec![0.0; 2 * nm];
            let xs = rk4(&modal, &mut x, h, steps);
            let mut z = vec![0.0; 2 * nm];
            let zs = rk4(&pairs, &mut z, h, steps);
            let mut worst = 0.0f64;
            let mut big = 0.0f64;
            for (x, z) in xs.iter().zip(&zs) {
                let (mut q, mut pm) = (vec![0.0; nm], vec![0.0; nm]);
                b.to_modal(&z[..nm], &z[nm..], &mut q, &mut pm);
                for r in 0..2 {
                    let ux: f64 = (0..nm).map(|k| sl.seat[r][k] * x[k]).sum();
                    let uz: f64 = (0..nm).map(|k| sl.seat[r][k] * q[k]).sum();
                    // The pair weights give the same seat displacement directly.
                    let uw: f64 = (0..nm)
                        .map(|c| {
                            let s = if r == 0 { 1.0 } else { b.sign(c) };
                            s * (b.disp[c][0] * z[c] + b.disp[c][1] * z[nm + c])
                        })
                        .sum();
                    worst = worst.max((ux - uz).abs()).max((ux - uw).abs());
                    big = big.max(ux.abs());
                }
            }
            assert!(big > 1e-9, "{big}");
            assert!(worst <= 1e-8 * big, "{worst} of {big}");
            // The maps are inverse to each other.
            let q0: Vec<f64> = (0..nm).map(|k| (k as f64 * 0.37).sin()).collect();
            let p0: Vec<f64> = (0..nm).map(|k| (k as f64 * 0.91).cos() * 100.0).collect();
            let (mut a, mut bb, mut q1, mut p1) =
                (vec![0.0; nm], vec![0.0; nm], vec![0.0; nm], vec![0.0; nm]);
            b.to_pairs(&q0, &p0, &mut a, &mut bb);
            b.to_modal(&a, &bb, &mut q1, &mut p1);
            for k in 0..nm {
                assert!((q1[k] - q0[k]).abs() < 1e-9 * (1.0 + q0[k].abs()), "{k}");
                assert!((p1[k] - p0[k]).abs() < 1e-9 * (1.0 + p0[k].abs()), "{k}");
            }
        }
    }

    /// Without a mirror parity, with nonlinear ballast or with a sleeper free to pitch (one
    /// ballast point, no static correction: a double zero eigenvalue) there are no blocks.
    #[test]
    fn no_blocks_where_they_do_not_apply() {
        let mut single = TrackParams::case_a();
        single.ballast_points = 1;
        single.sleeper.static_correction = false;
        assert!(blocks(&single).1.is_none());
        let mut cubic = TrackParams::case_a();
        cubic.ballast.law = crate::track::SupportLaw::Cubic { k3: 1e12 };
        assert!(blocks(&cubic).1.is_none());
    }
}
