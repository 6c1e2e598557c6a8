//! The static equilibrium of the coupled model: the state at rest under the vehicle's weight at a
//! given contact position ([`CoupledModel::static_state`]), solved on the track condensed to its
//! static flexibility at the contacts and checked against the equations of motion themselves.

use super::CoupledModel;
use crate::error::{Error, Result};
use crate::integrate::OdeSystem;
use nalgebra::{DMatrix, DVector};

/// The error of a singular static problem at time `t`.
pub(super) fn singular_static(t: f64) -> Error {
    Error::Integration {
        time: t,
        detail: "the static problem of the track and vehicle is singular (is the vehicle held \
                 by its suspension?)"
            .into(),
    }
}

impl CoupledModel {
    pub(super) fn static_len(&self) -> usize {
        2 * self.nr + self.ns * self.nm + self.nv
    }

    fn x_to_y(&self, x: &[f64], y: &mut [f64]) {
        let (_, rp, sq, sp, vw, vv) = self.offsets();
        let (nr2, s) = (2 * self.nr, self.ns * self.nm);
        for i in 0..nr2 {
            y[i] = x[i];
            // p = 2 zeta w q makes q' = 0: no damper sees a velocity.
            y[rp + i] = self.rail_2zw[i] * x[i];
        }
        for i in 0..s {
            y[sq + i] = x[nr2 + i];
            y[sp + i] = self.sl_2zw[i / self.ns] * x[nr2 + i];
        }
        for i in 0..self.nv {
            y[vw + i] = x[nr2 + s + i];
            y[vv + i] = 0.0;
        }
    }

    fn static_residual(&mut self, t: f64, x: &[f64], y: &mut [f64], dy: &mut [f64], r: &mut [f64]) {
        let (_, rp, _, sp, _, vv) = self.offsets();
        let (nr2, s) = (2 * self.nr, self.ns * self.nm);
        self.x_to_y(x, y);
        self.rhs(t, y, dy);
        r[..nr2].copy_from_slice(&dy[rp..rp + nr2]);
        r[nr2..nr2 + s].copy_from_slice(&dy[sp..sp + s]);
        r[nr2 + s..].copy_from_slice(&dy[vv..vv + self.nv]);
    }

    fn jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        r0: &[f64],
        y: &mut [f64],
        dy: &mut [f64],
    ) -> DMatrix<f64> {
        let n = x.len();
        let mut jac = DMatrix::<f64>::zeros(n, n);
        let mut xp = x.to_vec();
        let mut rp = vec![0.0; n];
        for j in 0..n {
            let h = 1e-7 * x[j].abs().max(1e-6);
            xp[j] = x[j] + h;
            self.static_residual(t, &xp, y, dy, &mut rp);
            for i in 0..n {
                jac[(i, j)] = (rp[i] - r0[i]) / h;
            }
            xp[j] = x[j];
        }
        jac
    }

    /// Static equilibrium at time `t` (contact position `x_c(t)`): the full state with all
    /// velocities zero.
    ///
    /// The track and the vehicle are linear and meet only at the two contacts, so the track is
    /// condensed to its 2x2 static flexibility `G` at the contact points (from the factorised
    /// static track), and the vehicle with the contacts is solved for the two compressions:
    /// with a reference contact spring `k_ref`, `F = k_ref delta + N(delta)`, the linear
    /// system `[K B^T; -k_ref B  I + k_ref G] [w; F] = [f; N - k_ref r]` gives `delta` affine in
    /// `N`, and a 2x2 Newton iteration settles `delta = delta_lin + H N(delta)`. Nonlinear
    /// supports then get full Newton iterations from that start.
    pub fn static_state(&mut self, t: f64) -> Result<Vec<f64>> {
        // Solved and checked in modal coordinates, then changed to pairs if the state has them.
        let pairs = std::mem::replace(&mut self.sleeper_pairs, false);
        let r = self.static_state_modal(t);
        self.sleeper_pairs = pairs;
        let mut y = r?;
        if pairs {
            self.sleepers_to_pairs(&mut y);
        }
        Ok(y)
    }

    fn static_state_modal(&mut self, t: f64) -> Result<Vec<f64>> {
        if self.na > 1 || self.defects.iter().any(Option::is_some) {
            return self.static_state_axles(t);
        }
        let n = self.static_len();
        let nv = self.nv;
        let (_, f_rigid) = self.vehicle.static_on_rigid_rails()?;
        let f_guess = 0.5 * (f_rigid[0] + f_rigid[1]).max(1.0);
        let xc = self.contact_position(t);
        let s_flat = self.x_flat - xc;
        let mut s_r = [f64::INFINITY; 2];
        let mut irr = [0.0; 2];
        if let Some(ir) = &self.irregularity {
            for w in 0..2 {
                if self.flat_wheels[w] {
                    s_r[w] = s_flat;
                    irr[w] = ir.eval(s_flat);
                }
            }
        }
        for w in 0..2 {
            if let Some(z) = &self.rail[w] {
                irr[w] += z.eval(xc);
            }
        }
        let d_guess = self.law.approach(f_guess, f64::INFINITY);
        let k_ref = (1.5 * f_guess / d_guess.max(1e-9)).clamp(1e6, 1e12);
        let nr = self.nr;
        self.track.rail.shapes_at(xc, &mut self.phi_c[..nr]);
        let phi_c = self.phi_c[..nr].to_vec();
        let rail_at = |q: &[f64], r: usize| -> f64 {
            phi_c
                .iter()
                .zip(&q[r * nr..(r + 1) * nr])
                .map(|(a, b)| a * b)
                .sum()
        };
        // Residual flexibility of the truncated rail modes under each wheel (its own rail only).
        let g_res = self
            .track
            .rail
            .residual_flexibility(&self.track.params.rail, xc, &phi_c);
        let mut gmat = [[0.0; 2]; 2];
        for c in 0..2 {
            let mut f = [0.0; 2];
            f[c] = 1.0;
            let (q, _) = self.track.static_response(&phi_c, f)?;
            for (r, row) in gmat.iter_mut().enumerate() {
                row[c] = rail_at(&q, r) + if r == c { g_res } else { 0.0 };
            }
        }
        let veh = &self.vehicle;
        let mut a = DMatrix::<f64>::zeros(nv + 2, nv + 2);
        for i in 0..nv {
            for j in 0..nv {
                a[(i, j)] = veh.stiffness[(i, j)];
            }
            for r in 0..2 {
                a[(i, nv + r)] = veh.wheel_map[(r, i)];
                a[(nv + r, i)] = -k_ref * veh.wheel_map[(r, i)];
            }
        }
        for r in 0..2 {
            for c in 0..2 {
                a[(nv + r, nv + c)] = k_ref * gmat[r][c] + if r == c { 1.0 } else { 0.0 };
            }
        }
        let singular = || singular_static(t);
        let lu = a.lu();
        let wheel_map = veh.wheel_map.clone();
        let force = veh.force.clone();
        // delta and (w, F) for a given N.
        let solve_lin = |nn: [f64; 2]| -> Result<(DVector<f64>, [f64; 2])> {
            let mut rhs = DVector::<f64>::zeros(nv + 2);
            for i in 0..nv {
                rhs[i] = force[i];
            }
            for r in 0..2 {
                rhs[nv + r] = nn[r] - k_ref * irr[r];
            }
            let sol = lu.solve(&rhs).ok_or_else(singular)?;
            let mut d = [0.0; 2];
            for r in 0..2 {
                let mut ww = 0.0;
                for i in 0..nv {
                    ww += wheel_map[(r, i)] * sol[i];
                }
                d[r] = ww - gmat[r][0] * sol[nv] - gmat[r][1] * sol[nv + 1] - irr[r];
            }
            Ok((sol, d))
        };
        let (_, d_lin) = solve_lin([0.0, 0.0])?;
        let (_, d_e0) = solve_lin([1.0, 0.0])?;
        let (_, d_e1) = solve_lin([0.0, 1.0])?;
        let hm = [
            [d_e0[0] - d_lin[0], d_e1[0] - d_lin[0]],
            [d_e0[1] - d_lin[1], d_e1[1] - d_lin[1]],
        ];
        let law = self.law.clone();
        let nfun = |r: usize, d: f64| law.force(d, s_r[r]) - k_ref * d;
        let mut d = d_lin;
        let mut converged = false;
        let mut last = f64::INFINITY;
        for _ in 0..100 {
            let nvv = [nfun(0, d[0]), nfun(1, d[1])];
            let phi = [
                d[0] - d_lin[0] - hm[0][0] * nvv[0] - hm[0][1] * nvv[1],
                d[1] - d_lin[1] - hm[1][0] * nvv[0] - hm[1][1] * nvv[1],
            ];
            let mut dn = [0.0; 2];
            for r in 0..2 {
                let h = 1e-7 * d[r].abs().max(1e-9);
                dn[r] = (nfun(r, d[r] + h) - nfun(r, d[r] - h)) / (2.0 * h);
            }
            let j = [
                [1.0 - hm[0][0] * dn[0], -hm[0][1] * dn[1]],
                [-hm[1][0] * dn[0], 1.0 - hm[1][1] * dn[1]],
            ];
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            if det == 0.0 || !det.is_finite() {
                break;
            }
            let step = [
                (j[1][1] * phi[0] - j[0][1] * phi[1]) / det,
                (-j[1][0] * phi[0] + j[0][0] * phi[1]) / det,
            ];
            d = [d[0] - step[0], d[1] - step[1]];
            last = step[0].abs().max(step[1].abs());
            if last <= 1e-16 + 1e-13 * d[0].abs().max(d[1].abs()) {
                converged = true;
                break;
            }
        }
        if !converged || d[0] <= 0.0 || d[1] <= 0.0 {
            return Err(Error::NotConverged {
                solver: "static contact equilibrium".into(),
                iterations: 100,
                residual: last,
                tol: 1e-13,
            });
        }
        let (sol, _) = solve_lin([nfun(0, d[0]), nfun(1, d[1])])?;
        let forces = [sol[nv], sol[nv + 1]];
        let (q, qsl) = self.track.static_response(&phi_c, forces)?;
        let mut x = Vec::with_capacity(n);
        x.extend_from_slice(&q);
        // The track's static sleeper coordinates are sleeper-major: to the state's layout.
        let (ns, nm) = (self.ns, self.nm);
        x.extend((0..nm * ns).map(|i| qsl[(i % ns) * nm + i / ns]));
        x.extend(sol.iter().take(nv));
        self.finish_static(t, x)
    }

    /// Checks a static solution `x` against the equations of motion themselves (same code as
    /// the time loop), and with nonlinear supports refines it by full Newton iterations.
    pub(super) fn finish_static(&mut self, t: f64, mut x: Vec<f64>) -> Result<Vec<f64>> {
        let n = self.static_len();
        let dim = self.dim();
        let (mut y, mut dy) = (vec![0.0; dim], vec![0.0; dim]);
        let (nr2, s) = (2 * self.nr, self.ns * self.nm);
        let singular = || singular_static(t);
        let mut r = vec![0.0; n];
        self.static_residual(t, &x, &mut y, &mut dy, &mut r);
        let linear = self.track.params.railpad.is_linear() && self.track.params.ballast.is_linear();
        let scale_modal = (0..nr2)
            .map(|i| (self.rail_w2[i] * x[i]).abs())
            .fold(0.0f64, f64::max);
        let res_modal = r[..nr2 + s].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let res_veh = r[nr2 + s..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let g_scale = self
            .vehicle
            .minv_f
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(1.0);
        if res_modal <= 1e-7 * scale_modal && res_veh <= 1e-7 * g_scale {
            self.x_to_y(&x, &mut y);
            return Ok(y);
        }
        if linear {
            return Err(Error::NotConverged {
                solver: "static equilibrium check".into(),
                iterations: 1,
                residual: res_modal / scale_modal.max(1e-300),
                tol: 1e-7,
            });
        }
        // Nonlinear supports: full Newton from the linear solution.
        for it in 0..40 {
            self.static_residual(t, &x, &mut y, &mut dy, &mut r);
            let jac = self.jacobian(t, &x, &r.clone(), &mut y, &mut dy);
            let step = jac
                .lu()
                .solve(&DVector::from_column_slice(&r))
                .ok_or_else(singular)?;
            for i in 0..n {
                x[i] -= step[i];
            }
            let smax = step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let xmax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if smax <= 1e-10 * xmax {
                self.x_to_y(&x, &mut y);
                return Ok(y);
            }
            if it == 39 {
                return Err(Error::NotConverged {
                    solver: "static equilibrium with nonlinear supports".into(),
                    iterations: 40,
                    residual: smax / xmax.max(1e-300),
                    tol: 1e-10,
                });
            }
        }
        unreachable!("loop returns")
    }
}
