//! The static equilibrium of a vehicle on several wheelsets, or with defects of their own on
//! several wheels ([`CoupledModel::static_state`] then): the one-wheelset solve of `equilibrium.rs` with the track
//! condensed to its `n_w x n_w` static flexibility at all the contacts, where every wheel's
//! force deflects the rail under every other wheel.

use super::equilibrium::singular_static;
use super::CoupledModel;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

impl CoupledModel {
    /// Static modal state (rail, sleepers, vehicle; velocities zero) of a vehicle on several
    /// wheelsets at time `t`.
    ///
    /// With the contact flexibility `G` (`G_ij` the rail deflection under wheel `i` per unit
    /// force at wheel `j`, the residual flexibility of the truncated modes on the diagonal) and
    /// a reference contact spring `k_ref`, `F = k_ref delta + N(delta)`: the linear system
    /// `[K B^T; -k_ref B  I + k_ref G] [w; F] = [f; N - k_ref r]` gives `delta = delta_lin + H N`,
    /// and Newton's method settles `delta - delta_lin - H N(delta) = 0` in `n_w` unknowns.
    pub(super) fn static_state_axles(&mut self, t: f64) -> Result<Vec<f64>> {
        let (nr, nv, nw, na) = (self.nr, self.nv, self.nw, self.na);
        let (_, f_rigid) = self.vehicle.static_on_rigid_rails()?;
        let f_guess = (f_rigid.iter().sum::<f64>() / nw as f64).max(1.0);
        let x_lead = self.contact_position(t);
        let mut phi = vec![0.0; na * nr];
        let mut g_res = vec![0.0; na];
        let mut s_r = vec![f64::INFINITY; nw];
        let mut irr = vec![0.0; nw];
        for a in 0..na {
            let xc = x_lead - self.vehicle.axle_offsets[a];
            let p = &mut phi[a * nr..(a + 1) * nr];
            self.track.rail.shapes_at(xc, p);
            g_res[a] = self
                .track
                .rail
                .residual_flexibility(&self.track.params.rail, xc, p);
            for r in 0..2 {
                let w = 2 * a + r;
                if let (Some(ir), true) = (&self.irregularity, self.flat_wheels[w]) {
                    s_r[w] = self.x_flat - xc;
                    irr[w] = ir.eval(s_r[w]);
                } else if let Some((ir, x_defect)) = &self.defects[w] {
                    s_r[w] = x_defect - xc;
                    irr[w] = ir.eval(s_r[w]);
                }
                if let Some(z) = &self.rail[r] {
                    irr[w] += z.eval(xc);
                }
            }
        }
        let phi_at = |w: usize| &phi[(w / 2) * nr..(w / 2 + 1) * nr];
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        // Modal loads of the wheel forces on each rail.
        let loads = |f: &[f64]| -> [Vec<f64>; 2] {
            let mut l = [vec![0.0; nr], vec![0.0; nr]];
            for (w, fw) in f.iter().enumerate() {
                for (lm, pm) in l[w % 2].iter_mut().zip(phi_at(w)) {
                    *lm += pm * fw;
                }
            }
            l
        };
        let mut gmat = DMatrix::<f64>::zeros(nw, nw);
        for c in 0..nw {
            let mut f = vec![0.0; nw];
            f[c] = 1.0;
            let l = loads(&f);
            let (q, _) = self.track.static_response_loads([&l[0], &l[1]])?;
            for w in 0..nw {
                let r = w % 2;
                gmat[(w, c)] = dot(phi_at(w), &q[r * nr..(r + 1) * nr])
                    + if w == c { g_res[w / 2] } else { 0.0 };
            }
        }
        let d_guess = self.law.approach(f_guess, f64::INFINITY);
        let k_ref = (1.5 * f_guess / d_guess.max(1e-9)).clamp(1e6, 1e12);
        let veh = &self.vehicle;
        let mut a = DMatrix::<f64>::zeros(nv + nw, nv + nw);
        for i in 0..nv {
            for j in 0..nv {
                a[(i, j)] = veh.stiffness[(i, j)];
            }
            for w in 0..nw {
                a[(i, nv + w)] = veh.wheel_map[(w, i)];
                a[(nv + w, i)] = -k_ref * veh.wheel_map[(w, i)];
            }
        }
        for w in 0..nw {
            for c in 0..nw {
                a[(nv + w, nv + c)] = k_ref * gmat[(w, c)] + if w == c { 1.0 } else { 0.0 };
            }
        }
        let singular = || singular_static(t);
        let lu = a.lu();
        let wheel_map = veh.wheel_map.clone();
        let force = veh.force.clone();
        let solve_lin = |nn: &[f64]| -> Result<(DVector<f64>, DVector<f64>)> {
            let mut rhs = DVector::<f64>::zeros(nv + nw);
            for i in 0..nv {
                rhs[i] = force[i];
            }
            for w in 0..nw {
                rhs[nv + w] = nn[w] - k_ref * irr[w];
            }
            let sol = lu.solve(&rhs).ok_or_else(singular)?;
            let mut d = DVector::<f64>::zeros(nw);
            for w in 0..nw {
                let ww: f64 = (0..nv).map(|i| wheel_map[(w, i)] * sol[i]).sum();
                let rail: f64 = (0..nw).map(|c| gmat[(w, c)] * sol[nv + c]).sum();
                d[w] = ww - rail - irr[w];
            }
            Ok((sol, d))
        };
        let zero = vec![0.0; nw];
        let (_, d_lin) = solve_lin(&zero)?;
        let mut hm = DMatrix::<f64>::zeros(nw, nw);
        for c in 0..nw {
            let mut e = zero.clone();
            e[c] = 1.0;
            let (_, d_e) = solve_lin(&e)?;
            for w in 0..nw {
                hm[(w, c)] = d_e[w] - d_lin[w];
            }
        }
        let law = self.law.clone();
        let nfun = |w: usize, d: f64| law.force(d, s_r[w]) - k_ref * d;
        let mut d = d_lin.clone();
        let (mut converged, mut last) = (false, f64::INFINITY);
        for _ in 0..100 {
            let nvv = DVector::from_iterator(nw, (0..nw).map(|w| nfun(w, d[w])));
            let phi_res = &d - &d_lin - &hm * &nvv;
            let mut jac = DMatrix::<f64>::identity(nw, nw);
            for c in 0..nw {
                let h = 1e-7 * d[c].abs().max(1e-9);
                let dn = (nfun(c, d[c] + h) - nfun(c, d[c] - h)) / (2.0 * h);
                for w in 0..nw {
                    jac[(w, c)] -= hm[(w, c)] * dn;
                }
            }
            let Some(step) = jac.lu().solve(&phi_res) else {
                break;
            };
            if step.iter().any(|v| !v.is_finite()) {
                break;
            }
            d -= &step;
            last = step.amax();
            if last <= 1e-16 + 1e-13 * d.amax() {
                converged = true;
                break;
            }
        }
        if !converged || d.iter().any(|v| *v <= 0.0) {
            return Err(Error::NotConverged {
                solver: "static contact equilibrium".into(),
                iterations: 100,
                residual: last,
                tol: 1e-13,
            });
        }
        let nn: Vec<f64> = (0..nw).map(|w| nfun(w, d[w])).collect();
        let (sol, _) = solve_lin(&nn)?;
        let forces: Vec<f64> = (0..nw).map(|w| sol[nv + w]).collect();
        let l = loads(&forces);
        let (q, qsl) = self.track.static_response_loads([&l[0], &l[1]])?;
        let (ns, nm) = (self.ns, self.nm);
        let mut x = Vec::with_capacity(self.static_len());
        x.extend_from_slice(&q);
        x.extend((0..nm * ns).map(|i| qsl[(i % ns) * nm + i / ns]));
        x.extend(sol.iter().take(nv));
        self.finish_static(t, x)
    }
}
