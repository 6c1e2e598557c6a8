//! Vertical point receptance of the modal track (rail force and rail response at one point).
//!
//! Frequency domain, `e^{i w t}`, down positive, linear track (nonlinear support laws enter with
//! their linear part `k`, `c`). Every sleeper, with its railpads and ballast, acts on the two rail
//! points above it through the same 2x2 dynamic stiffness (rail seats left, right):
//!
//! ```text
//! D_s = diag(w_k^2 - w^2 + 2 i zeta_k w_k w) + sum_b kb* psi_b psi_b^T + kp* (psi_0 psi_0^T + psi_1 psi_1^T)
//! Z   = kp* I - kp*^2 Psi^T D_s^-1 Psi,      kp* = k_p + i w c_p,  kb* = k_b + i w c_b
//! ```
//!
//! (`Psi = [psi_0 psi_1]` the sleeper modes at the seats, `psi_b` at the ballast points). With
//! `S = sum_j phi(x_j) phi(x_j)^T` over the sleepers (the same for both rails), the rail modal
//! equations split into the in-phase and anti-phase motions of the two rails,
//! `[diag(w_m^2 - w^2 + 2 i zeta w_m w) + (Z_00 +- Z_01) S] q = phi(x) F / 2`, and the receptance
//! of rail 0 at `x` is the sum of the two responses. These are exactly the equations of motion of
//! the time-domain model, linearised, so the receptance is "from the same modes".
//! Like the time model, it adds the rail's residual flexibility at `x`
//! ([`super::RailModes::residual_flexibility`]): the quasi-static response of the truncated
//! modes, frequency-independent.

use super::TrackModel;
use crate::error::{check_finite_slice, check_non_negative, Error, Result};
use nalgebra::{Complex, DMatrix, DVector};

type C64 = Complex<f64>;

impl TrackModel {
    /// Receptance `w(x) / F(x)` (m/N, complex) of rail 0 at `x` for each frequency (Hz, >= 0).
    pub fn receptance(&self, frequencies: &[f64], x: f64) -> Result<Vec<C64>> {
        check_finite_slice("frequencies", frequencies)?;
        let f_max = self.params.rail_max_frequency;
        if let Some(f) = frequencies.iter().find(|f| **f < 0.0 || **f > f_max) {
            return Err(Error::invalid(
                "frequencies",
                format!("{f} Hz"),
                format!(
                    "frequencies in [0, {f_max}] Hz (up to rail_max_frequency: the model has no \
                     rail modes above it)"
                ),
            ));
        }
        check_non_negative("position", x)?;
        let l = self.params.length();
        if x > l {
            return Err(Error::invalid(
                "position",
                x,
                format!("a rail position in [0, {l}] m"),
            ));
        }
        let nr = self.rail.len();
        let ns = self.n_sleepers();
        let mut s = DMatrix::<f64>::zeros(nr, nr);
        for j in 0..ns {
            let phi = &self.rail_at_sleepers[j * nr..(j + 1) * nr];
            for a in 0..nr {
                for b in 0..nr {
                    s[(a, b)] += phi[a] * phi[b];
                }
            }
        }
        let mut phi_x = vec![0.0; nr];
        self.rail.shapes_at(x, &mut phi_x);
        let g_res = self.rail.residual_flexibility(&self.params.rail, x, &phi_x);
        let sl = &self.sleeper;
        let nm = sl.len();
        let pad = &self.params.railpad;
        let bp = &self.ballast_point;
        let mut out = Vec::with_capacity(frequencies.len());
        for &f in frequencies {
            let w = 2.0 * std::f64::consts::PI * f;
            let kp = C64::new(pad.stiffness, w * pad.damping);
            let kb = C64::new(bp.stiffness, w * bp.damping);
            let mut ds = DMatrix::<C64>::zeros(nm, nm);
            for k in 0..nm {
                let wk = sl.omega[k];
                ds[(k, k)] += C64::new(wk * wk - w * w, 2.0 * sl.damping_ratio[k] * wk * w);
            }
            for a in 0..nm {
                for b in 0..nm {
                    let mut kb_sum = 0.0;
                    for psi in &sl.ballast {
                        kb_sum += psi[a] * psi[b];
                    }
                    let seat = sl.seat[0][a] * sl.seat[0][b] + sl.seat[1][a] * sl.seat[1][b];
                    ds[(a, b)] += kb * kb_sum + kp * seat;
                }
            }
            let mut psi = DMatrix::<C64>::zeros(nm, 2);
            for k in 0..nm {
                psi[(k, 0)] = C64::new(sl.seat[0][k], 0.0);
                psi[(k, 1)] = C64::new(sl.seat[1][k], 0.0);
            }
            let sol = ds.lu().solve(&psi).ok_or_else(|| Error::Integration {
                time: 0.0,
                detail: format!("singular sleeper dynamic stiffness at {f} Hz"),
            })?;
            let g = psi.transpose() * sol;
            let z00 = kp - kp * kp * g[(0, 0)];
            let z01 = -kp * kp * g[(0, 1)];
            let mut total = C64::new(0.0, 0.0);
            for zc in [z00 + z01, z00 - z01] {
                let mut a = DMatrix::<C64>::zeros(nr, nr);
                for p in 0..nr {
                    for q in 0..nr {
                        a[(p, q)] = zc * s[(p, q)];
                    }
                    let wm = self.rail.omega[p];
                    a[(p, p)] += C64::new(wm * wm - w * w, 2.0 * self.rail.damping_ratio * wm * w);
                }
                let rhs =
                    DVector::<C64>::from_iterator(nr, phi_x.iter().map(|v| C64::new(0.5 * v, 0.0)));
                let q = a.lu().solve(&rhs).ok_or_else(|| Error::Integration {
                    time: 0.0,
                    detail: format!("singular track dynamic stiffness at {f} Hz"),
                })?;
                for p in 0..nr {
                    total += q[p] * phi_x[p];
                }
            }
            // Quasi-static share of the truncated rail modes (same correction as the time model).
            let h = total + C64::new(g_res, 0.0);
            if !(h.re.is_finite() && h.im.is_finite()) {
                return Err(Error::Integration {
                    time: 0.0,
                    detail: format!("the receptance at {f} Hz is not finite"),
                });
            }
            out.push(h);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use crate::track::{TrackModel, TrackParams};

    #[test]
    fn pinned_pinned_peak_near_timoshenko_value() {
        let t = TrackModel::new(&TrackParams::case_a()).expect("track");
        let x = t.named_position("midspan").expect("pos");
        let freqs: Vec<f64> = (0..=120).map(|i| 800.0 + 5.0 * i as f64).collect();
        let r = t.receptance(&freqs, x).expect("rec");
        // At midspan the pinned-pinned mode (wavelength twice the spacing, nodes at the
        // sleepers) is a resonance near the free rail's pinned-pinned frequency.
        let (imax, _) =
            r.iter().enumerate().fold(
                (0, 0.0),
                |acc, (i, v)| if v.norm() > acc.1 { (i, v.norm()) } else { acc },
            );
        let fpk = freqs[imax];
        assert!((fpk - 1070.0).abs() < 80.0, "peak at {fpk} Hz");
    }
}
