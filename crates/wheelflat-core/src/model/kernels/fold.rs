//! The rail mode values at the sleepers, folded onto the first `n_bays` sine harmonics.
//!
//! Sleeper `j` sits at `x_j = (j + 1/2) L / N` (`N = n_bays`), so with `theta_j = pi (j + 1/2) / N`
//! the mode values are `W_m sin(m theta_j)`, and `2 N theta_j = (2 j + 1) pi` gives the aliasing
//! identities `sin((m + 2N) theta_j) = -sin(m theta_j)` and `sin((2N - m) theta_j) =
//! sin(m theta_j)`. Every mode therefore samples as `sign_m sin(i_m theta_j)` with
//! `i_m in 1..=N`:
//!
//! ```text
//! u(x_j) = sum_i S_ji Q_i,   S_ji = sin(i theta_j),   Q_i = sum_{m: i_m = i} sign_m W_m q_m
//! f_m = sign_m W_m (S^T P)_{i_m}                      (the modal pad loads)
//! ```
//!
//! With 127 modes on 40 bays this replaces the 40 x 127 products by 40 x 40 ones (the physics
//! is unchanged: an exact identity). [`SleeperFold::fold`] forms `Q` (of the pads' rail-side
//! combination `k_p q + c_p q'`) and [`SleeperFold::unfold_sub`] takes the loads `f` off the
//! rail's modal accelerations; `S` and `S^T` are the sleeper pass's
//! ([`super::sleeper::SleeperPass`]).

/// The folded map of the rail modes at the sleepers (see the module documentation).
#[derive(Clone, Debug)]
pub(crate) struct SleeperFold {
    /// Folded index `i_m - 1` of each mode (the right-hand side reads it through `runs`).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) index: Vec<usize>,
    /// `sign_m W_m`.
    pub(crate) weight: Vec<f64>,
    /// Number of folded harmonics used (`max i_m`).
    pub(crate) nf: usize,
    /// `S_ji = sin((i + 1) theta_j)`, row-major `[j * nf + i]`.
    pub(crate) s: Vec<f64>,
    /// `S` transposed, `[i * ns + j]`.
    pub(crate) st: Vec<f64>,
    /// The modes as runs of consecutive `m` whose folded index steps by one (up or down), so
    /// that folding and unfolding run over contiguous slices (zero-weight modes left out).
    pub(crate) runs: Vec<FoldRun>,
}

/// Modes `m0..m0 + len` with folded indices `i0, i0 + 1, ...` (or `i0, i0 - 1, ...` when
/// `descending`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FoldRun {
    pub(crate) m0: usize,
    pub(crate) i0: usize,
    pub(crate) len: usize,
    pub(crate) descending: bool,
}

impl FoldRun {
    /// The folded indices of the run, as a range (iterated backwards when `descending`).
    fn targets(&self) -> std::ops::Range<usize> {
        if self.descending {
            self.i0 + 1 - self.len..self.i0 + 1
        } else {
            self.i0..self.i0 + self.len
        }
    }
}

impl SleeperFold {
    /// The fold of the rail modes `rail` at `ns` sleepers.
    pub(crate) fn new(rail: &crate::track::RailModes, ns: usize) -> Self {
        let n2 = 2 * ns;
        let mut index = Vec::with_capacity(rail.len());
        let mut weight = Vec::with_capacity(rail.len());
        for (k, a) in rail.amplitude.iter().enumerate() {
            let m = k + 1;
            let mut r = m % (2 * n2);
            let mut sign = 1.0;
            if r >= n2 {
                r -= n2;
                sign = -1.0;
            }
            if r > ns {
                r = n2 - r;
            }
            if r == 0 {
                // m a multiple of 2N: the mode vanishes at every sleeper.
                index.push(0);
                weight.push(0.0);
            } else {
                index.push(r - 1);
                weight.push(sign * a);
            }
        }
        let nf = index.iter().map(|i| i + 1).max().unwrap_or(0);
        let mut s = vec![0.0; ns * nf];
        for j in 0..ns {
            let th = std::f64::consts::PI * (j as f64 + 0.5) / ns as f64;
            for i in 0..nf {
                s[j * nf + i] = ((i + 1) as f64 * th).sin();
            }
        }
        let mut st = vec![0.0; ns * nf];
        for j in 0..ns {
            for i in 0..nf {
                st[i * ns + j] = s[j * nf + i];
            }
        }
        let mut runs: Vec<FoldRun> = Vec::new();
        for (m, (&i, &w)) in index.iter().zip(&weight).enumerate() {
            if w == 0.0 {
                continue;
            }
            if let Some(r) = runs.last_mut() {
                if r.m0 + r.len == m {
                    let last = if r.descending {
                        r.i0 - (r.len - 1)
                    } else {
                        r.i0 + r.len - 1
                    };
                    let up = i == last + 1 && (r.len == 1 || !r.descending);
                    let down = i + 1 == last && (r.len == 1 || r.descending);
                    if up || down {
                        r.descending = down;
                        r.len += 1;
                        continue;
                    }
                }
            }
            runs.push(FoldRun {
                m0: m,
                i0: i,
                len: 1,
                descending: false,
            });
        }
        SleeperFold {
            index,
            weight,
            nf,
            s,
            st,
            runs,
        }
    }

    /// `fq_i = sum_{m: i_m = i} sign_m W_m (k q_m + c q'_m)` (`nf` values; `fq` overwritten), the
    /// modes added in the order of `m`.
    pub(crate) fn fold(&self, (k, c): (f64, f64), q: &[f64], qd: &[f64], fq: &mut [f64]) {
        fq.fill(0.0);
        for run in &self.runs {
            let m = run.m0..run.m0 + run.len;
            let dst = &mut fq[run.targets()];
            let n = dst.len();
            let (w, a, b) = (&self.weight[m.clone()], &q[m.clone()], &qd[m]);
            let (w, a, b) = (&w[..n], &a[..n], &b[..n]);
            // Indexed loops over slices of one length: both directions vectorise.
            if run.descending {
                for t in 0..n {
                    dst[n - 1 - t] += w[t] * (k * a[t] + c * b[t]);
                }
            } else {
                for t in 0..n {
                    dst[t] += w[t] * (k * a[t] + c * b[t]);
                }
            }
        }
    }

    /// `out_m -= sign_m W_m fg_{i_m}`: the folded loads `fg` (`nf` values) taken off the modal
    /// accelerations `out` of the rail.
    pub(crate) fn unfold_sub(&self, fg: &[f64], out: &mut [f64]) {
        for run in &self.runs {
            let m = run.m0..run.m0 + run.len;
            let src = &fg[run.targets()];
            let n = src.len();
            let (dst, w) = (&mut out[m.clone()], &self.weight[m]);
            let (dst, w) = (&mut dst[..n], &w[..n]);
            if run.descending {
                for t in 0..n {
                    dst[t] -= w[t] * src[n - 1 - t];
                }
            } else {
                for t in 0..n {
                    dst[t] -= w[t] * src[t];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{assert_bits, values};
    use super::*;
    use crate::track::{TrackModel, TrackParams};

    /// Tracks with more modes than twice the bays (every aliasing branch), fewer modes than
    /// bays, and an odd number of bays.
    fn tracks() -> Vec<TrackModel> {
        let mut short = TrackParams::case_a();
        short.n_bays = 8;
        let mut coarse = TrackParams::case_b();
        coarse.rail_max_frequency = 300.0;
        let mut odd = TrackParams::case_a();
        odd.n_bays = 23;
        [
            TrackParams::case_a(),
            TrackParams::case_b(),
            short,
            coarse,
            odd,
        ]
        .iter()
        .map(|p| TrackModel::new(p).expect("track"))
        .collect()
    }

    /// The folded map reproduces the rail mode values at the sleepers, and the runs cover every
    /// mode of nonzero weight once, with its folded index.
    #[test]
    fn fold_reproduces_the_modes_at_the_sleepers() {
        for track in tracks() {
            let ns = track.n_sleepers();
            let f = SleeperFold::new(&track.rail, ns);
            let (nr, nf) = (track.rail.len(), f.nf);
            for j in 0..ns {
                for k in 0..nr {
                    let v = f.weight[k] * f.s[j * nf + f.index[k]];
                    let e = track.rail_at_sleepers[j * nr + k];
                    assert!((v - e).abs() < 1e-12 * track.rail.amplitude[k], "{j} {k}");
                    assert_eq!(f.st[f.index[k] * ns + j], f.s[j * nf + f.index[k]]);
                }
            }
            let mut covered = vec![false; nr];
            for run in &f.runs {
                for t in 0..run.len {
                    let k = run.m0 + t;
                    let i = if run.descending {
                        run.i0 - t
                    } else {
                        run.i0 + t
                    };
                    assert_eq!(f.index[k], i, "mode {k}");
                    assert!(!covered[k], "mode {k} twice");
                    covered[k] = true;
                }
            }
            for k in 0..nr {
                assert_eq!(covered[k], f.weight[k] != 0.0, "mode {k}");
            }
            assert!(f.runs.len() < nr, "runs of one mode each");
        }
    }

    /// Folding and unfolding have the bits of the plain loops over the modes in order (each
    /// folded value receives its modes in the order of `m`, as in the runs).
    #[test]
    fn fold_and_unfold_are_the_plain_sums() {
        for track in tracks() {
            let f = SleeperFold::new(&track.rail, track.n_sleepers());
            let (nr, nf) = (track.rail.len(), f.nf);
            let (q, qd) = (values(1, nr, 1e-4), values(2, nr, 1e-2));
            let (k, c) = (1.2e8, 3.4e4);
            let mut fq = vec![f64::NAN; nf];
            f.fold((k, c), &q, &qd, &mut fq);
            let mut want = vec![0.0; nf];
            for m in 0..nr {
                if f.weight[m] != 0.0 {
                    want[f.index[m]] += f.weight[m] * (k * q[m] + c * qd[m]);
                }
            }
            assert_bits(&fq, &want, "fold");
            let fg = values(3, nf, 1e4);
            let out0 = values(4, nr, 1e6);
            let mut out = out0.clone();
            f.unfold_sub(&fg, &mut out);
            let mut want = out0;
            for m in 0..nr {
                if f.weight[m] != 0.0 {
                    want[m] -= f.weight[m] * fg[f.index[m]];
                }
            }
            assert_bits(&out, &want, "unfold");
        }
    }
}
