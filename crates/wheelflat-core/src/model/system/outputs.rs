//! Track and vehicle outputs of the coupled model ([`super::CoupledModel`]) at one instant, from
//! the full state: the railpad force at every rail seat, the ballast force under every sleeper,
//! each sleeper's deflection and bending moment at its rail seats and centre, the rail's
//! deflection, bending moment and shear force at chosen positions, and the vehicle's
//! accelerations.
//!
//! The rail quantities at a position `x` are the modal sums plus the quasi-static share of the
//! truncated modes under every point load on that rail (the mode-acceleration correction): for
//! a load `F` at `a`, `F [c(x, a) - sum_m c_m(x) phi_m(a) / w_m^2]` with `c` the closed form of
//! the simply supported Timoshenko rail (deflection, moment, shear) and `c_m` the mode's; the
//! loads are the contact forces (down) and the railpad forces (up). Without it the modal moment
//! under a point load converges only as `1 / N` in the mode count (`docs/dynamics.md`).

use super::CoupledModel;
use crate::error::{Error, Result};
use crate::model::kernels::dot2;
use crate::track::rail::{
    simply_supported_flexibility, simply_supported_moment, simply_supported_shear,
};

/// Outputs at one instant. Forces in N (compression positive for pads and ballast), moments in
/// N m (sagging positive), displacements in m (down positive), accelerations in the vehicle's
/// DOF units per s^2.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackOutputs {
    /// Railpad forces, `2 x n_sleepers`, rail-major (`[r * ns + j]`).
    pub pad: Vec<f64>,
    /// Ballast forces, one per sleeper.
    pub ballast: Vec<f64>,
    /// Sleeper deflection at its left seat, centre and right seat, `[j * 3 + p]`.
    pub sleeper_deflection: Vec<f64>,
    /// Sleeper bending moment at the same points (empty for rigid sleepers).
    pub sleeper_moment: Vec<f64>,
    /// Rail deflection, bending moment and shear force at the probe positions,
    /// `[((r * n_positions) + i) * 3 + k]` (`k`: 0 deflection, 1 moment, 2 shear).
    pub rail: Vec<f64>,
    /// The vehicle's accelerations `w''`, one per DOF.
    pub vehicle_acceleration: Vec<f64>,
}

/// The rail positions where outputs are read, with their mode values and the static
/// corrections of the railpad loads (fixed positions: computed once).
#[derive(Clone, Debug, Default)]
pub(crate) struct RailProbes {
    pub(crate) positions: Vec<f64>,
    /// Mode values per quantity `k` (deflection, moment, shear): `[k][i * nr + m]`.
    shapes: [Vec<f64>; 3],
    /// Static correction per unit load at sleeper `j`: `[k][i * ns + j]`.
    sleeper_corr: [Vec<f64>; 3],
}

impl CoupledModel {
    /// The closed form of quantity `k` at `x` under a unit load at `a`.
    fn closed_form(&self, k: usize, x: f64, a: f64) -> f64 {
        let section = &self.track.params.rail;
        let length = self.track.rail.length;
        match k {
            0 => simply_supported_flexibility(section, length, x, a),
            1 => simply_supported_moment(length, x, a),
            _ => simply_supported_shear(length, x, a),
        }
    }

    /// Sets the rail positions of the outputs (m along the rail, inside the span).
    pub fn set_rail_probes(&mut self, positions: &[f64]) -> Result<()> {
        let length = self.track.rail.length;
        let section = self.track.params.rail.clone();
        for &x in positions {
            if !(x > 0.0 && x < length) {
                return Err(Error::invalid(
                    "rail output position",
                    x,
                    format!("a position inside the rail span (0, {length}) m"),
                ));
            }
        }
        let (nr, ns, np) = (self.nr, self.ns, positions.len());
        let rail = &self.track.rail;
        let mut shapes = [vec![0.0; np * nr], vec![0.0; np * nr], vec![0.0; np * nr]];
        for (i, &x) in positions.iter().enumerate() {
            let o = i * nr..(i + 1) * nr;
            rail.shapes_at(x, &mut shapes[0][o.clone()]);
            rail.moment_shapes_at(&section, x, &mut shapes[1][o.clone()]);
            rail.shear_shapes_at(&section, x, &mut shapes[2][o]);
        }
        let inv_w2 = rail.inverse_omega2();
        let mut sleeper_corr = [vec![0.0; np * ns], vec![0.0; np * ns], vec![0.0; np * ns]];
        for (k, corr) in sleeper_corr.iter_mut().enumerate() {
            for (i, &x) in positions.iter().enumerate() {
                let c = &shapes[k][i * nr..(i + 1) * nr];
                for j in 0..ns {
                    let phi = &self.track.rail_at_sleepers[j * nr..(j + 1) * nr];
                    let modal: f64 = (0..nr).map(|m| c[m] * phi[m] * inv_w2[m]).sum();
                    let xj = self.track.params.sleeper_position(j);
                    corr[i * ns + j] = self.closed_form(k, x, xj) - modal;
                }
            }
        }
        self.probes = RailProbes {
            positions: positions.to_vec(),
            shapes,
            sleeper_corr,
        };
        Ok(())
    }

    /// The outputs of state `y` at time `t` (the stored layout: sleepers in pair coordinates
    /// when the model uses them), by the support laws of the right-hand side, with the modal
    /// velocities `q' = p - 2 zeta omega q`. The contact quantities of the same state must have
    /// been evaluated on this model just before ([`Self::sample_contact`]).
    pub fn track_outputs(&self, t: f64, y: &[f64]) -> TrackOutputs {
        let (_, rp, sq, sp, _, _) = self.offsets();
        let (nr, nm, ns) = (self.nr, self.nm, self.ns);
        let modal;
        let y = if self.sleeper_pairs() {
            let mut m = y.to_vec();
            self.sleepers_to_modal(&mut m);
            modal = m;
            &modal[..]
        } else {
            y
        };
        let pad = self.track.params.railpad;
        let bp = self.track.ballast_point;
        let sl = &self.track.sleeper;
        // The rails' modal velocities.
        let rail_v: Vec<f64> = (0..2 * nr)
            .map(|k| y[rp + k] - self.rail_2zw[k] * y[k])
            .collect();
        let mut out = TrackOutputs {
            pad: vec![0.0; 2 * ns],
            ballast: vec![0.0; ns],
            sleeper_deflection: vec![0.0; 3 * ns],
            sleeper_moment: if sl.output_moment.is_some() {
                vec![0.0; 3 * ns]
            } else {
                vec![]
            },
            ..Default::default()
        };
        let (mut qs, mut qds) = (vec![0.0; nm], vec![0.0; nm]);
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        for j in 0..ns {
            let phi = &self.track.rail_at_sleepers[j * nr..(j + 1) * nr];
            for k in 0..nm {
                let i = k * ns + j;
                qs[k] = y[sq + i];
                qds[k] = y[sp + i] - self.sl_2zw_all[i] * y[sq + i];
            }
            for r in 0..2 {
                let (ur, vr) = dot2(phi, &y[r * nr..(r + 1) * nr], &rail_v[r * nr..(r + 1) * nr]);
                let (us, vs) = dot2(&self.seat[r * nm..(r + 1) * nm], &qs, &qds);
                out.pad[r * ns + j] = pad.force(ur - us, vr - vs);
            }
            for b in 0..self.n_ballast {
                let (ub, vb) = dot2(&self.ballast[b * nm..(b + 1) * nm], &qs, &qds);
                out.ballast[j] += bp.force(ub, vb);
            }
            for p in 0..3 {
                out.sleeper_deflection[j * 3 + p] = dot(&sl.output_deflection[p], &qs);
                if let Some(mom) = &sl.output_moment {
                    out.sleeper_moment[j * 3 + p] = dot(&mom[p], &qs);
                }
            }
        }
        out.rail = self.rail_probe_values(t, y, &out.pad);
        // The vehicle's accelerations, as in the right-hand side.
        out.vehicle_acceleration = (0..self.nv)
            .map(|i| self.vehicle_acceleration(i, y))
            .collect();
        out
    }

    /// Rail deflection, moment and shear at the probes: modal sums with the static correction
    /// of the contact forces (at the wheels' positions at `t`) and of the railpad forces `pad`.
    fn rail_probe_values(&self, t: f64, y: &[f64], pad: &[f64]) -> Vec<f64> {
        let pr = &self.probes;
        let (nr, ns, np) = (self.nr, self.ns, pr.positions.len());
        let inv_w2 = self.track.rail.inverse_omega2();
        let mut vals = vec![0.0; 2 * np * 3];
        let x_lead = self.contact_position(t);
        for r in 0..2 {
            let q = &y[r * nr..(r + 1) * nr];
            for (i, &x) in pr.positions.iter().enumerate() {
                for k in 0..3 {
                    let c = &pr.shapes[k][i * nr..(i + 1) * nr];
                    let mut v: f64 = c.iter().zip(q).map(|(a, b)| a * b).sum();
                    for a in 0..self.na {
                        let f = self.points[2 * a + r].force;
                        if f == 0.0 {
                            continue;
                        }
                        let xa = x_lead - self.vehicle.axle_offsets[a];
                        let phi = &self.phi_c[a * nr..(a + 1) * nr];
                        let modal: f64 = (0..nr).map(|m| c[m] * phi[m] * inv_w2[m]).sum();
                        v += f * (self.closed_form(k, x, xa) - modal);
                    }
                    let corr = &pr.sleeper_corr[k][i * ns..(i + 1) * ns];
                    v -= (0..ns).map(|j| pad[r * ns + j] * corr[j]).sum::<f64>();
                    vals[((r * np) + i) * 3 + k] = v;
                }
            }
        }
        vals
    }
}
