//! The coupled vehicle-track system as a first-order ODE, and its static equilibrium.
//!
//! State layout (`nr` rail modes per rail, `ns` sleepers with `nm` modes each, `nv` vehicle
//! DOFs), all modal coordinates in the phase-space form of eq. 3:
//!
//! ```text
//! [ q_rail (2 nr) | p_rail (2 nr) | q_sleeper (ns nm) | p_sleeper (ns nm) | w (nv) | w' (nv) ]
//! q' = -2 zeta w q + p,   p' = -w^2 q + f,   f_m = sum_k phi_m(x_k) F_k
//! ```
//!
//! Rail coordinates are rail-major (`[r * nr + m]`); sleeper coordinates mode-major with the
//! sleeper index fastest (`[k * ns + j]` for mode `k` of sleeper `j`), the layout in which the
//! support loads of all sleepers vectorise.
//!
//! Sleeper coordinates: with linear railpads and ballast and sleeper modes of mirror parity
//! (the defaults), the sleeper slots hold each sleeper's pair coordinates on its ballast
//! ([`crate::track::SleeperBlocks`]: pair `c`'s `a` in the `q` slot and its `b` in the `p` slot
//! of mode `c`), the same equations in the coordinates of the damped modes, with the ballast
//! inside the 2 x 2 blocks; otherwise they hold the modal `q`, `p` of eq. 3
//! ([`CoupledModel::sleeper_pairs`] tells which; [`CoupledModel::sleepers_to_modal`] changes a
//! state back).
//!
//! Forces (down positive displacements; a compressive element force `P` pushes the upper body up):
//! railpad `P = pad(u_rail(x_j) - u_seat, rate)`, on the rail `-P`, on the sleeper `+P`; ballast
//! point `B = ballast(u_point, rate)`, on the sleeper `-B`; contact on wheel `i`
//! `F_i = law(w_wheel,i - w_rail,i(x_c) - r_i(s), s)` (0 when negative), on the rail `+F_i`, on the
//! vehicle `-B^T F`. The contact point moves at constant speed, `x_c = x_0 + v t`, and the flat
//! centre meets the rail at `x_f`: `s = x_f - x_c` is the position of the flat centre relative to
//! the contact point (positive while the flat is still ahead of it).
//!
//! Truncated rail modes: the rail under the wheel also deflects by the quasi-static response of
//! the truncated modes, `g_res(x_c) F` (`RailModes::residual_flexibility`, the residual
//! flexibility at the moving contact point, with the closed-form simply supported Timoshenko
//! flexibility). It acts as a massless compliance in series with the contact law: with the
//! modal compression `d0 = w_wheel - w_rail,modal - r`, the contact compression solves
//! `delta + g_res F(delta) = d0`, and the reported rail displacement is `w_rail,modal + g_res F`.
//! The mutual residual terms between the contact and the railpads are left out (their share of
//! the static deflection is of the order of 0.1 % for the default track, estimated from the
//! residual flexibility between the contact and the nearest sleepers).
//!
//! The right-hand side allocates nothing: all work vectors live in the struct. Its sums and
//! products are the vector kernels of `model/kernels` (the equations of each in its module
//! documentation); the series contact solve is in `system/series.rs`, the static equilibrium in
//! `system/equilibrium.rs`.

mod equilibrium;
mod equilibrium_axles;
mod outputs;
mod series;
#[cfg(test)]
mod tests;

use super::contact::{ContactLaw, CONTEXT_SAMPLE, CONTEXT_STEP};
use super::irregularity::{RailIrregularity, SampledIrregularity};
use super::kernels::fold::SleeperFold;
use super::kernels::mirror::MirrorBallast;
use super::kernels::pairs::PairConsts;
use super::kernels::sleeper::{LaneBuffers, SleeperConsts, SleeperPass};
use super::kernels::{axpy, contact_terms, dot2, modal_terms};
use crate::error::{Error, Result};
use crate::integrate::OdeSystem;
use crate::track::TrackModel;
use crate::vehicle::Vehicle;
use outputs::RailProbes;
pub use outputs::TrackOutputs;
use series::{series_contact, SeriesMemo};
use std::sync::Arc;

/// Contact quantities of one wheel at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactPoint {
    /// Contact force (N).
    pub force: f64,
    /// Compression (m).
    pub approach: f64,
    /// Wheel displacement (m, down positive, including the drop into the flat).
    pub wheel: f64,
    /// Rail displacement under the wheel (m).
    pub rail: f64,
    /// Irregularity `r(s)` (m).
    pub irregularity: f64,
}

/// A contact evaluation: its inputs `(d0, s, g_res)` bitwise, force, compression.
type LastEval = ([u64; 3], f64, f64);

/// The coupled vehicle-track ODE.
pub struct CoupledModel {
    pub(crate) track: Arc<TrackModel>,
    pub(crate) vehicle: Vehicle,
    pub(crate) law: Arc<dyn ContactLaw>,
    pub(crate) irregularity: Option<SampledIrregularity>,
    /// The wheels that carry the flat (wheelset-major: left, right).
    pub(crate) flat_wheels: Vec<bool>,
    /// Distance of the flat wheel's wheelset behind the first (m): the flat position `s` is
    /// measured at its contact.
    pub(crate) flat_offset: f64,
    /// A defect of its own on a wheel without the flat: its irregularity and the rail position
    /// where its centre meets the rail (m); the same contact law.
    pub(crate) defects: Vec<Option<(SampledIrregularity, f64)>>,
    /// Rail-top irregularity of each rail (none: a perfect rail).
    pub(crate) rail: [Option<Arc<RailIrregularity>>; 2],
    /// Whether the recorded samples include the track outputs ([`TrackOutputs`]).
    pub(crate) record_track: bool,
    /// The rail positions of the track outputs.
    pub(crate) probes: RailProbes,
    pub(crate) x0: f64,
    pub(crate) speed: f64,
    pub(crate) x_flat: f64,
    nr: usize,
    ns: usize,
    nm: usize,
    nv: usize,
    /// Wheelsets and wheels (two per wheelset).
    na: usize,
    nw: usize,
    rail_w2: Vec<f64>,
    rail_2zw: Vec<f64>,
    sl_2zw: Vec<f64>,
    sl_w2: Vec<f64>,
    /// Squared sleeper mode frequencies and `2 zeta w`, one value per sleeper state (in the
    /// state's layout: each mode's value repeated for every sleeper).
    sl_w2_all: Vec<f64>,
    sl_2zw_all: Vec<f64>,
    /// Flattened sleeper shapes: seats `[r * nm + k]`, ballast `[b * nm + k]`.
    seat: Vec<f64>,
    ballast: Vec<f64>,
    /// `ballast` transposed, `[k * nb + b]`.
    ballast_t: Vec<f64>,
    /// The split ballast products when the modes have a mirror parity (the fused path).
    mirror: Option<MirrorBallast>,
    /// The sleepers' pair coordinates when they apply (linear supports and the track's
    /// [`crate::track::SleeperBlocks`]), and whether the state holds them (`sleeper_pairs`;
    /// otherwise the sleeper slots hold the modal `q`, `p`).
    pairs: Option<PairConsts>,
    sleeper_pairs: bool,
    n_ballast: usize,
    // Work vectors.
    /// Rail mode values at each wheelset's contact, `[a * nr + m]`.
    phi_c: Vec<f64>,
    /// Contact quantities of every wheel at the last evaluation.
    pub(crate) points: Vec<ContactPoint>,
    /// Folded rail-at-sleeper map (see [`SleeperFold`]).
    fold: SleeperFold,
    /// Both support laws linear: the fused right-hand side applies.
    linear_supports: bool,
    /// The instruction set of the vectorised kernels (detected once).
    arch: pulp::Arch,
    /// Work vectors of the fused path: folded rail coordinates `[rail][i]`, their transposed
    /// products, and the sleeper-lane arrays.
    fq: Vec<f64>,
    fg: Vec<f64>,
    lanes: LaneBuffers,
    /// One sleeper's coordinates, velocities and loads (the point-wise path).
    one_sleeper: [Vec<f64>; 3],
    /// Evaluation context (stepping or sampling, see [`ContactLaw::set_context`]).
    context: usize,
    /// Last series-contact solution per context and wheel (predictor of the next one).
    memo: [Vec<SeriesMemo>; 2],
    /// Last contact evaluation per context and wheel: inputs `(d0, s, g_res)` bitwise, force,
    /// compression.
    last: [Vec<Option<LastEval>>; 2],
    /// Linear contact `k_ref delta` in place of the law (static solve only).
    static_k_ref: Option<f64>,
}

impl CoupledModel {
    /// Assembles the model; `x0` is the contact position at `t = 0`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        track: Arc<TrackModel>,
        vehicle: Vehicle,
        law: Arc<dyn ContactLaw>,
        irregularity: Option<SampledIrregularity>,
        flat_wheel: usize,
        x0: f64,
        speed: f64,
        x_flat: f64,
    ) -> Result<Self> {
        let na = vehicle.n_axles();
        let nw = vehicle.n_wheels();
        if flat_wheel >= nw {
            return Err(Error::invalid(
                "flat_wheel",
                flat_wheel,
                if nw == 2 {
                    "0 (left) or 1 (right)".to_string()
                } else {
                    format!(
                        "a wheel index 0 to {} (2 per wheelset: left, right)",
                        nw - 1
                    )
                },
            ));
        }
        let nr = track.rail.len();
        let ns = track.n_sleepers();
        let nm = track.sleeper.len();
        let nv = vehicle.dof();
        let rail_w2: Vec<f64> = (0..2 * nr)
            .map(|i| track.rail.omega[i % nr].powi(2))
            .collect();
        let rail_2zw: Vec<f64> = (0..2 * nr)
            .map(|i| 2.0 * track.rail.damping_ratio * track.rail.omega[i % nr])
            .collect();
        let sl = &track.sleeper;
        let sl_w2: Vec<f64> = sl.omega.iter().map(|w| w * w).collect();
        let sl_2zw: Vec<f64> = sl
            .omega
            .iter()
            .zip(&sl.damping_ratio)
            .map(|(w, z)| 2.0 * z * w)
            .collect();
        let seat: Vec<f64> = sl.seat[0]
            .iter()
            .chain(sl.seat[1].iter())
            .copied()
            .collect();
        let ballast: Vec<f64> = sl.ballast.iter().flatten().copied().collect();
        let n_ballast = sl.ballast.len();
        let ballast_t: Vec<f64> = (0..nm)
            .flat_map(|k| sl.ballast.iter().map(move |b| b[k]))
            .collect();
        let mirror = sl
            .parity
            .as_ref()
            .and_then(|sign| MirrorBallast::new(&sl.ballast, sign));
        let fold = SleeperFold::new(&track.rail, ns);
        let linear_supports = track.params.railpad.is_linear() && track.params.ballast.is_linear();
        let pad = track.params.railpad;
        // The track's blocks need linear ballast, and the pair kernel linear pads.
        let pairs = track
            .pair_blocks()
            .map(|b| PairConsts::new(b, pad.stiffness, pad.damping));
        let sleeper_pairs = pairs.is_some();
        Ok(CoupledModel {
            track,
            vehicle,
            law,
            irregularity,
            flat_wheels: (0..nw).map(|w| w == flat_wheel).collect(),
            flat_offset: 0.0,
            defects: vec![None; nw],
            rail: [None, None],
            record_track: false,
            probes: RailProbes::default(),
            x0,
            speed,
            x_flat,
            nr,
            ns,
            nm,
            nv,
            na,
            nw,
            rail_w2,
            rail_2zw,
            sl_w2_all: sl_w2
                .iter()
                .flat_map(|&v| std::iter::repeat_n(v, ns))
                .collect(),
            sl_2zw_all: sl_2zw
                .iter()
                .flat_map(|&v| std::iter::repeat_n(v, ns))
                .collect(),
            sl_2zw,
            sl_w2,
            seat,
            ballast,
            ballast_t,
            mirror,
            pairs,
            sleeper_pairs,
            n_ballast,
            phi_c: vec![0.0; na * nr],
            points: vec![ContactPoint::default(); nw],
            fold,
            linear_supports,
            arch: crate::simd::arch(),
            fq: vec![0.0; 2 * ns],
            fg: vec![0.0; 2 * ns],
            lanes: LaneBuffers::new(ns, nm, n_ballast),
            one_sleeper: [vec![0.0; nm], vec![0.0; nm], vec![0.0; nm]],
            context: CONTEXT_STEP,
            memo: [
                vec![SeriesMemo::default(); nw],
                vec![SeriesMemo::default(); nw],
            ],
            last: [vec![None; nw], vec![None; nw]],
            static_k_ref: None,
        })
    }

    fn offsets(&self) -> (usize, usize, usize, usize, usize, usize) {
        let (nr2, s) = (2 * self.nr, self.ns * self.nm);
        (
            0,
            nr2,
            2 * nr2,
            2 * nr2 + s,
            2 * nr2 + 2 * s,
            2 * nr2 + 2 * s + self.nv,
        )
    }

    /// The same run's model with another contact law (a law's sampling law): the same track,
    /// vehicle, defects, rails and outputs, at the start of the run.
    pub fn with_law(&self, law: Arc<dyn ContactLaw>) -> Result<Self> {
        let flat_wheel = self.flat_wheels.iter().position(|&f| f).unwrap_or(0);
        let mut m = CoupledModel::new(
            self.track.clone(),
            self.vehicle.clone(),
            law,
            self.irregularity.clone(),
            flat_wheel,
            self.x0,
            self.speed,
            self.x_flat,
        )?;
        m.flat_wheels = self.flat_wheels.clone();
        m.flat_offset = self.flat_offset;
        m.defects = self.defects.clone();
        m.rail = self.rail.clone();
        m.record_track = self.record_track;
        m.probes = self.probes.clone();
        Ok(m)
    }

    /// Contact position of the first wheelset at time `t`.
    pub fn contact_position(&self, t: f64) -> f64 {
        self.x0 + self.speed * t
    }

    /// Flat position `s` at time `t` (at the flat wheel's contact).
    pub fn flat_position(&self, t: f64) -> f64 {
        self.x_flat - (self.contact_position(t) - self.flat_offset)
    }

    /// Number of wheels (two per wheelset).
    pub fn n_wheels(&self) -> usize {
        self.nw
    }

    /// Contact quantities of every wheel for state `y` at time `t` (updates the shape buffer).
    pub fn contact(&mut self, t: f64, y: &[f64]) -> Vec<ContactPoint> {
        self.update_contact(t, y);
        self.points.clone()
    }

    /// [`Self::contact`] into [`Self::points`] (allocates nothing).
    pub(crate) fn update_contact(&mut self, t: f64, y: &[f64]) {
        for a in 0..self.na {
            self.update_axle(t, y, a);
        }
    }

    /// The two contacts of wheelset `a`.
    fn update_axle(&mut self, t: f64, y: &[f64], a: usize) {
        let (_, _, _, _, vw, _) = self.offsets();
        let nr = self.nr;
        let xc = self.contact_position(t) - self.vehicle.axle_offsets[a];
        let (q0, q1) = y[..2 * nr].split_at(nr);
        let (g_res, w_rail) = contact_terms(
            self.arch,
            &self.track.rail,
            &self.track.params.rail,
            xc,
            [q0, q1],
            &mut self.phi_c[a * nr..(a + 1) * nr],
        );
        let s = self.x_flat - xc;
        for r in 0..2 {
            let w = 2 * a + r;
            let wr = w_rail[r];
            let mut ww = 0.0;
            for j in 0..self.nv {
                ww += self.vehicle.wheel_map[(w, j)] * y[vw + j];
            }
            let (irr, s_r) = match (&self.irregularity, self.flat_wheels[w], &self.defects[w]) {
                (Some(ir), true, _) => (ir.eval(s), s),
                (_, false, Some((ir, x_defect))) => {
                    let s_w = x_defect - xc;
                    (ir.eval(s_w), s_w)
                }
                _ => (0.0, f64::INFINITY),
            };
            // The rail's irregularity adds to the wheel's (only where there is one: a perfect
            // rail keeps the sum of a wheel-only run).
            let (d0, irr) = match &self.rail[r] {
                Some(z) => {
                    let zr = z.eval(xc);
                    (ww - wr - irr - zr, irr + zr)
                }
                None => (ww - wr - irr, irr),
            };
            let (force, delta) = match self.static_k_ref {
                Some(k) => (k * d0 / (1.0 + k * g_res), d0 / (1.0 + k * g_res)),
                None => {
                    // The same inputs recur (the FSAL stage is the accepted state the run
                    // records): reuse the last result rather than solve again (exact).
                    let key = [d0.to_bits(), s_r.to_bits(), g_res.to_bits()];
                    match self.last[self.context][w] {
                        Some((k, f, d)) if k == key => (f, d),
                        _ => {
                            let (f, d) = series_contact(
                                self.law.as_ref(),
                                d0,
                                s_r,
                                g_res,
                                &mut self.memo[self.context][w],
                            );
                            self.last[self.context][w] = Some((key, f, d));
                            (f, d)
                        }
                    }
                }
            };
            self.points[w] = ContactPoint {
                force,
                approach: delta,
                wheel: ww,
                // The modal deflection plus the quasi-static one of the truncated modes.
                rail: wr + g_res * force,
                irregularity: irr,
            };
        }
    }

    /// [`Self::contact`] for a recorded output sample: evaluated in the sampling context, so
    /// that the warm starts of the stepping (contact law and series predictor) are untouched.
    pub fn sample_contact(&mut self, t: f64, y: &[f64]) -> Vec<ContactPoint> {
        self.context = CONTEXT_SAMPLE;
        self.law.set_context(CONTEXT_SAMPLE);
        let c = self.contact(t, y);
        self.law.set_context(CONTEXT_STEP);
        self.context = CONTEXT_STEP;
        c
    }

    /// The acceleration of vehicle DOF `i` in state `y` under the contact forces of
    /// [`Self::points`]: `(M^-1 (f - D w' - K w - B^T F))_i`.
    #[inline]
    pub(crate) fn vehicle_acceleration(&self, i: usize, y: &[f64]) -> f64 {
        let (_, _, _, _, vw, vv) = self.offsets();
        let (nv, nw) = (self.nv, self.nw);
        let veh = &self.vehicle;
        let mut a = veh.minv_f[i];
        for j in 0..nv {
            a -= veh.minv_d[i * nv + j] * y[vv + j] + veh.minv_k[i * nv + j] * y[vw + j];
        }
        // Summed from 0 in wheel order (for one wheelset the same bits as `b0 F0 + b1 F1`).
        let mut fb = 0.0;
        for (w, c) in self.points.iter().enumerate() {
            fb += veh.minv_bt[i * nw + w] * c.force;
        }
        a - fb
    }

    /// Highest kept angular frequency (rad/s).
    pub fn max_omega(&self) -> f64 {
        let r = self.track.rail.omega.iter().cloned().fold(0.0, f64::max);
        let s = self.track.sleeper.omega.iter().cloned().fold(0.0, f64::max);
        r.max(s)
    }

    /// Absolute tolerances per state component for a displacement tolerance `atol` (m):
    /// modal coordinates are scaled by their mode amplitude, velocity-like components by
    /// `max(w, 2 pi 100 Hz)`; sleeper pair coordinates, scaled to the seat displacement, take
    /// `atol` itself.
    pub fn atol_vector(&self, atol: f64) -> Vec<f64> {
        let (_, rp, sq, sp, vw, vv) = self.offsets();
        let n = self.dim();
        let mut a = vec![atol; n];
        let w_floor = 2.0 * std::f64::consts::PI * 100.0;
        let sl = &self.track.sleeper;
        let sl_amp = sl.seat_amplitude();
        for i in 0..2 * self.nr {
            let m = i % self.nr;
            let aq = atol / self.track.rail.amplitude[m];
            a[i] = aq;
            a[rp + i] = aq * self.track.rail.omega[m].max(w_floor);
        }
        for j in 0..self.ns {
            for k in 0..self.nm {
                if self.sleeper_pairs {
                    // Pair coordinates are scaled to the seat displacement (both of them).
                    a[sq + k * self.ns + j] = atol;
                    a[sp + k * self.ns + j] = atol;
                    continue;
                }
                let aq = atol / sl_amp[k];
                a[sq + k * self.ns + j] = aq;
                a[sp + k * self.ns + j] = aq * sl.omega[k].max(w_floor);
            }
        }
        for i in 0..self.nv {
            a[vw + i] = atol;
            a[vv + i] = atol * w_floor;
        }
        a
    }

    /// Deepest drop of the wheel centre over the flat and the wheels' own defects (m; 0 for
    /// perfect wheels).
    pub fn irregularity_depth(&self) -> f64 {
        let own = self.defects.iter().flatten();
        own.fold(
            self.irregularity.as_ref().map_or(0.0, |i| i.depth()),
            |m, (i, _)| m.max(i.depth()),
        )
    }

    /// Whether the state's sleeper slots hold pair coordinates ([`crate::track::SleeperBlocks`])
    /// rather than the modal `q`, `p`.
    pub fn sleeper_pairs(&self) -> bool {
        self.sleeper_pairs
    }

    /// Changes the sleeper part of a state (or of a derivative: the map is linear) from modal
    /// to pair coordinates, in place (nothing without pairs).
    pub fn sleepers_to_pairs(&self, y: &mut [f64]) {
        self.map_sleepers(y, false);
    }

    /// Changes the sleeper part of a state (or of a derivative) from pair to modal coordinates,
    /// in place (nothing without pairs).
    pub fn sleepers_to_modal(&self, y: &mut [f64]) {
        self.map_sleepers(y, true);
    }

    fn map_sleepers(&self, y: &mut [f64], to_modal: bool) {
        let Some(b) = self.track.pair_blocks() else {
            return;
        };
        let (_, _, sq, sp, _, _) = self.offsets();
        let (ns, nm) = (self.ns, self.nm);
        let (mut x0, mut x1, mut z0, mut z1) =
            (vec![0.0; nm], vec![0.0; nm], vec![0.0; nm], vec![0.0; nm]);
        for j in 0..ns {
            for k in 0..nm {
                x0[k] = y[sq + k * ns + j];
                x1[k] = y[sp + k * ns + j];
            }
            if to_modal {
                b.to_modal(&x0, &x1, &mut z0, &mut z1);
            } else {
                b.to_pairs(&x0, &x1, &mut z0, &mut z1);
            }
            for k in 0..nm {
                y[sq + k * ns + j] = z0[k];
                y[sp + k * ns + j] = z1[k];
            }
        }
    }

    /// Railpad and ballast forces point by point (any force law), the modal velocities read
    /// from the `q'` blocks of `dy` (written before).
    fn supports_pointwise(&mut self, y: &[f64], dy: &mut [f64]) {
        let (_, rp, sq, sp, _, _) = self.offsets();
        let (nr, nm, ns) = (self.nr, self.nm, self.ns);
        let pad = self.track.params.railpad;
        let bp = self.track.ballast_point;
        let (qd_rail, rest) = dy.split_at_mut(rp);
        let (rail_dp, sleepers) = rest.split_at_mut(sq - rp);
        let (qd_sl, sl_dp) = sleepers.split_at_mut(sp - sq);
        // One sleeper's modal coordinates, velocities and loads, gathered from the state's
        // mode-major layout (work vectors of the model: nothing is allocated here).
        let [qs, qds, acc] = &mut self.one_sleeper;
        for j in 0..ns {
            let phi = &self.track.rail_at_sleepers[j * nr..(j + 1) * nr];
            for k in 0..nm {
                qs[k] = y[sq + k * ns + j];
                qds[k] = qd_sl[k * ns + j];
            }
            acc.fill(0.0);
            for r in 0..2 {
                let (ur, vr) = dot2(
                    phi,
                    &y[r * nr..(r + 1) * nr],
                    &qd_rail[r * nr..(r + 1) * nr],
                );
                let seat = &self.seat[r * nm..(r + 1) * nm];
                let (us, vs) = dot2(seat, qs, qds);
                let p = pad.force(ur - us, vr - vs);
                axpy(-p, phi, &mut rail_dp[r * nr..(r + 1) * nr]);
                axpy(p, seat, acc);
            }
            for b in 0..self.n_ballast {
                let psi = &self.ballast[b * nm..(b + 1) * nm];
                let (ub, vb) = dot2(psi, qs, qds);
                let f = bp.force(ub, vb);
                axpy(-f, psi, acc);
            }
            for k in 0..nm {
                sl_dp[k * ns + j] += acc[k];
            }
        }
    }

    /// The sleepers' right-hand side and the pads' loads on the rails for linear laws: the
    /// sleeper modal terms with an exact rewrite of [`Self::supports_pointwise`] (`P = k_p (u_r -
    /// u_s) + c_p (v_r - v_s)` is a linear functional of `z = k_p q + c_p q'`, one product per
    /// point instead of two), the rail side on the folded harmonics; the rail's modal
    /// velocities read from the `q'` block of `dy` (written before).
    fn supports_linear(&mut self, y: &[f64], dy: &mut [f64]) {
        let (_, rp, sq, sp, _, _) = self.offsets();
        let (nr, nm, ns) = (self.nr, self.nm, self.ns);
        let (qd_rail, rest) = dy.split_at_mut(rp);
        let (rail_dp, sleepers) = rest.split_at_mut(sq - rp);
        let (dq, dp) = sleepers[..sp - sq + ns * nm].split_at_mut(sp - sq);
        let pad = self.track.params.railpad;
        let bp = self.track.ballast_point;
        let (kp, cp, kb, cb) = (pad.stiffness, pad.damping, bp.stiffness, bp.damping);
        let fold = &self.fold;
        let nf = fold.nf;
        // The pads' rail side `k_p u + c_p v` at the sleepers, folded: `Q_r`.
        for r in 0..2 {
            let q = &y[r * nr..(r + 1) * nr];
            let qd = &qd_rail[r * nr..(r + 1) * nr];
            fold.fold((kp, cp), q, qd, &mut self.fq[r * nf..(r + 1) * nf]);
        }
        let (fq0, fq1) = self.fq[..2 * nf].split_at(nf);
        let (fg0, fg1) = self.fg[..2 * nf].split_at_mut(nf);
        let (seat0, seat1) = self.seat.split_at(nm);
        self.arch.dispatch(SleeperPass {
            ns,
            consts: SleeperConsts {
                nm,
                laws: [kp, cp, kb, cb],
                two_zw: &self.sl_2zw,
                w2: &self.sl_w2,
                seat: [seat0, seat1],
                ballast: &self.ballast,
                ballast_t: &self.ballast_t,
                mirror: self.mirror.as_ref(),
                pairs: if self.sleeper_pairs {
                    self.pairs.as_ref()
                } else {
                    None
                },
            },
            s: &fold.s,
            st: &fold.st,
            fq: [fq0, fq1],
            q: &y[sq..sq + ns * nm],
            p: &y[sp..sp + ns * nm],
            buf: &mut self.lanes,
            fg: [fg0, fg1],
            dq,
            dp,
        });
        // The pads' loads on the rail modes: f_m = -sign_m W_m (S^T P)_{i_m}.
        for r in 0..2 {
            let fg = &self.fg[r * nf..(r + 1) * nf];
            fold.unfold_sub(fg, &mut rail_dp[r * nr..(r + 1) * nr]);
        }
    }
}

impl OdeSystem for CoupledModel {
    fn dim(&self) -> usize {
        4 * self.nr + 2 * self.ns * self.nm + 2 * self.nv
    }

    /// The recorded samples ([`CoupledModel::contact`]) read the rail modal displacements and
    /// the vehicle displacements only.
    fn observed_components(&self) -> Vec<std::ops::Range<usize>> {
        let (_, rp, _, _, vw, vv) = self.offsets();
        if self.record_track {
            // The track outputs read the whole state (one range: a Vec of it, as the others).
            let all = 0..self.dim();
            return std::iter::once(all).collect();
        }
        vec![0..rp, vw..vv]
    }

    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (_, rp, sq, sp, vw, vv) = self.offsets();
        let (nr, nm, nr2) = (self.nr, self.nm, 2 * self.nr);
        // Modal velocities and the undamped modal restoring terms.
        let nsm = self.ns * nm;
        {
            let (dq, rest) = dy.split_at_mut(rp);
            modal_terms(
                self.arch,
                &y[..nr2],
                &y[rp..rp + nr2],
                &self.rail_2zw,
                &self.rail_w2,
                dq,
                &mut rest[..nr2],
            );
        }
        if self.linear_supports {
            self.supports_linear(y, dy);
        } else {
            let (dq, dp) = dy[sq..sp + nsm].split_at_mut(nsm);
            modal_terms(
                self.arch,
                &y[sq..sq + nsm],
                &y[sp..sp + nsm],
                &self.sl_2zw_all,
                &self.sl_w2_all,
                dq,
                dp,
            );
            self.supports_pointwise(y, dy);
        }
        self.update_contact(t, y);
        for (w, c) in self.points.iter().enumerate() {
            let (a, r) = (w / 2, w % 2);
            axpy(
                c.force,
                &self.phi_c[a * nr..(a + 1) * nr],
                &mut dy[rp + r * nr..rp + (r + 1) * nr],
            );
        }
        for i in 0..self.nv {
            dy[vw + i] = y[vv + i];
            dy[vv + i] = self.vehicle_acceleration(i, y);
        }
    }
}
