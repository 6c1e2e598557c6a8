//! Rails, sleepers, railpads and ballast (physics reference, section 4).
//!
//! Two identical rails (left, index 0, and right, index 1), simply supported over `n_bays`
//! sleeper bays; sleeper `j` lies at `x_j = (j + 1/2) spacing`, so the rail ends are half a bay
//! beyond the first and last sleepers. Each sleeper carries both rails at its two rail seats
//! (`gauge` apart, centred) through railpads, and rests on `ballast.n_points` equal ballast
//! spring-dampers spread along its length; the ballast values are given per rail seat (the
//! usual way of quoting them), so the points under one sleeper share twice those values.
//! Displacements are down positive.
//!
//! - [`rail`]: Timoshenko rail modes (closed form, lower branch);
//! - [`sleeper`]: free-free Timoshenko sleeper modes (finite elements) or a rigid sleeper;
//! - [`sleeper_blocks`]: a sleeper on linear ballast in the coordinates of its damped modes;
//! - [`support`]: spring-damper laws;
//! - [`receptance`]: the point receptance of the linear(ised) track from the same modes.

// Index loops mirror the equations (several arrays per index); iterator chains would hide them.
#![allow(clippy::needless_range_loop)]

pub mod rail;
pub mod receptance;
pub mod sleeper;
pub mod sleeper_blocks;
pub mod support;

use crate::error::{check_positive, Error, Result};
pub use rail::{RailModes, RailSection};
pub use sleeper::{SleeperModel, SleeperModes, SleeperParams};
pub use sleeper_blocks::SleeperBlocks;
pub use support::{Support, SupportLaw};

/// Everything that defines a track.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackParams {
    /// Rail section and material.
    pub rail: RailSection,
    /// Sleeper.
    pub sleeper: SleeperParams,
    /// Railpad, per rail seat.
    pub railpad: Support,
    /// Ballast, per rail seat (spread over `ballast_points` points under each sleeper).
    pub ballast: Support,
    /// Number of ballast points under each sleeper.
    pub ballast_points: usize,
    /// Number of sleeper bays of the modelled rail span.
    pub n_bays: usize,
    /// Sleeper spacing (m).
    pub sleeper_spacing: f64,
    /// Distance between the two rail seats on a sleeper (m).
    pub gauge: f64,
    /// Frequency limit of the kept rail modes (Hz).
    pub rail_max_frequency: f64,
}

impl TrackParams {
    /// Case A of the paper (stiff track, wooden sleepers): reconstruction, parameters reference.
    pub fn case_a() -> Self {
        TrackParams {
            rail: RailSection::uic60(),
            sleeper: SleeperParams::wooden(),
            railpad: Support::linear(120e6, 20e3),
            ballast: Support::linear(180e6, 60e3),
            ballast_points: 8,
            n_bays: 40,
            sleeper_spacing: 0.6,
            gauge: 1.5,
            rail_max_frequency: 5000.0,
        }
    }

    /// Case B of the paper (soft track, concrete sleepers): reconstruction, parameters reference.
    pub fn case_b() -> Self {
        TrackParams {
            sleeper: SleeperParams::concrete(),
            ballast: Support::linear(70e6, 50e3),
            ..Self::case_a()
        }
    }

    /// Length of the simply supported rail span (m).
    pub fn length(&self) -> f64 {
        self.n_bays as f64 * self.sleeper_spacing
    }

    /// Position of sleeper `j` (m).
    pub fn sleeper_position(&self, j: usize) -> f64 {
        (j as f64 + 0.5) * self.sleeper_spacing
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<()> {
        self.rail.validate("rail.")?;
        self.sleeper.validate()?;
        self.railpad.validate("railpad")?;
        self.ballast.validate("ballast")?;
        if !(4..=2000).contains(&self.n_bays) {
            return Err(Error::invalid(
                "n_bays",
                self.n_bays,
                "an integer in [4, 2000]",
            ));
        }
        if !(self.sleeper_spacing >= 0.1 && self.sleeper_spacing <= 3.0) {
            return Err(Error::invalid(
                "sleeper_spacing",
                self.sleeper_spacing,
                "a spacing in [0.1, 3] m (in metres: 0.6, not 600)",
            ));
        }
        check_positive("gauge", self.gauge)?;
        check_positive("rail_max_frequency", self.rail_max_frequency)?;
        Ok(())
    }
}

/// The modal track: kept modes and their values where the forces act.
#[derive(Clone, Debug)]
pub struct TrackModel {
    /// The parameters it was built from.
    pub params: TrackParams,
    /// Rail modes (same for both rails).
    pub rail: RailModes,
    /// Sleeper modes (same for every sleeper).
    pub sleeper: SleeperModes,
    /// Rail mode values at the sleepers, row-major `[j * n_rail_modes + m]`.
    pub rail_at_sleepers: Vec<f64>,
    /// One ballast point's spring-damper.
    pub ballast_point: Support,
    /// One sleeper on its ballast in the coordinates of its damped modes, when they apply
    /// (linear ballast, modes of mirror parity).
    pub sleeper_blocks: Option<SleeperBlocks>,
    /// Factorised static problem of the linear(ised) track.
    pub(crate) statics: StaticTrack,
}

/// The static track problem, factorised once: the sleepers are condensed onto the rail seats
/// (`Z_0`, the `w = 0` case of the receptance's dynamic stiffness), and the rail modal
/// equations split into in-phase and anti-phase motions of the two rails.
#[derive(Clone, Debug)]
pub(crate) struct StaticTrack {
    /// LU of `diag(w_m^2) + (Z_00 + Z_01) S` and `diag(w_m^2) + (Z_00 - Z_01) S`.
    lu: [nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>; 2],
    /// LU of the sleeper's static stiffness `D_s` (modes, ballast and both pads).
    sleeper_lu: nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
}

impl StaticTrack {
    fn new(
        rail: &RailModes,
        sl: &SleeperModes,
        phi: &[f64],
        ns: usize,
        pad: &Support,
        bp: &Support,
    ) -> Result<Self> {
        use nalgebra::DMatrix;
        let (nr, nm) = (rail.len(), sl.len());
        let mut ds = DMatrix::<f64>::zeros(nm, nm);
        for a in 0..nm {
            ds[(a, a)] += sl.omega[a] * sl.omega[a];
            for b in 0..nm {
                let kb: f64 = sl.ballast.iter().map(|p| p[a] * p[b]).sum();
                let seat = sl.seat[0][a] * sl.seat[0][b] + sl.seat[1][a] * sl.seat[1][b];
                ds[(a, b)] += bp.stiffness * kb + pad.stiffness * seat;
            }
        }
        let mut psi = DMatrix::<f64>::zeros(nm, 2);
        for k in 0..nm {
            psi[(k, 0)] = sl.seat[0][k];
            psi[(k, 1)] = sl.seat[1][k];
        }
        let sleeper_lu = ds.lu();
        let singular = || Error::invalid("ballast.stiffness", bp.stiffness, "a supported track");
        let g = psi.transpose() * sleeper_lu.solve(&psi).ok_or_else(singular)?;
        let kp = pad.stiffness;
        let (z00, z01) = (kp - kp * kp * g[(0, 0)], -kp * kp * g[(0, 1)]);
        let mut smat = DMatrix::<f64>::zeros(nr, nr);
        for j in 0..ns {
            let p = &phi[j * nr..(j + 1) * nr];
            for a in 0..nr {
                for b in 0..nr {
                    smat[(a, b)] += p[a] * p[b];
                }
            }
        }
        let build = |z: f64| {
            let mut a = &smat * z;
            for m in 0..nr {
                a[(m, m)] += rail.omega[m] * rail.omega[m];
            }
            a.lu()
        };
        Ok(StaticTrack {
            lu: [build(z00 + z01), build(z00 - z01)],
            sleeper_lu,
        })
    }
}

/// The error of a singular static track problem.
fn singular_track() -> Error {
    Error::Integration {
        time: 0.0,
        detail: "singular static track problem".into(),
    }
}

impl TrackModel {
    /// Static modal response of the linear(ised) track to forces `forces[r]` (N, down) on
    /// rail `r` at the point whose rail mode values are `phi_c`: rail coordinates
    /// `[rail 0 | rail 1]` and sleeper coordinates `[sleeper j][mode k]`.
    pub fn static_response(&self, phi_c: &[f64], forces: [f64; 2]) -> Result<(Vec<f64>, Vec<f64>)> {
        use nalgebra::DVector;
        let nr = self.rail.len();
        let (fs, fa) = (0.5 * (forces[0] + forces[1]), 0.5 * (forces[0] - forces[1]));
        self.static_rails(
            DVector::from_iterator(nr, phi_c.iter().map(|p| p * fs)),
            DVector::from_iterator(nr, phi_c.iter().map(|p| p * fa)),
        )
    }

    /// Static modal response of the linear(ised) track to the modal loads `loads[r]` on rail
    /// `r` (`sum_k phi_m(x_k) F_k` over the forces on that rail): as [`Self::static_response`]
    /// for forces at several points.
    pub fn static_response_loads(&self, loads: [&[f64]; 2]) -> Result<(Vec<f64>, Vec<f64>)> {
        use nalgebra::DVector;
        let nr = self.rail.len();
        let (l0, l1) = (loads[0], loads[1]);
        self.static_rails(
            DVector::from_iterator(nr, (0..nr).map(|m| 0.5 * (l0[m] + l1[m]))),
            DVector::from_iterator(nr, (0..nr).map(|m| 0.5 * (l0[m] - l1[m]))),
        )
    }

    /// The static response to the in-phase (`sym`) and anti-phase (`anti`) halves of the rails'
    /// modal loads: the two rails' coordinates and the sleepers'.
    fn static_rails(
        &self,
        sym: nalgebra::DVector<f64>,
        anti: nalgebra::DVector<f64>,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let nr = self.rail.len();
        let qs = self.statics.lu[0].solve(&sym).ok_or_else(singular_track)?;
        let qa = self.statics.lu[1].solve(&anti).ok_or_else(singular_track)?;
        let mut q = vec![0.0; 2 * nr];
        for m in 0..nr {
            q[m] = qs[m] + qa[m];
            q[nr + m] = qs[m] - qa[m];
        }
        self.static_sleepers(q)
    }

    /// The sleepers' static modal coordinates under the rail coordinates `q`.
    fn static_sleepers(&self, q: Vec<f64>) -> Result<(Vec<f64>, Vec<f64>)> {
        use nalgebra::DVector;
        let nr = self.rail.len();
        let nm = self.sleeper.len();
        let mut qsl = vec![0.0; self.n_sleepers() * nm];
        let kp = self.params.railpad.stiffness;
        for j in 0..self.n_sleepers() {
            let p = &self.rail_at_sleepers[j * nr..(j + 1) * nr];
            let u: [f64; 2] = [
                p.iter().zip(&q[..nr]).map(|(a, b)| a * b).sum(),
                p.iter().zip(&q[nr..]).map(|(a, b)| a * b).sum(),
            ];
            let rhs = DVector::from_iterator(
                nm,
                (0..nm).map(|k| {
                    kp * (self.sleeper.seat[0][k] * u[0] + self.sleeper.seat[1][k] * u[1])
                }),
            );
            let x = self
                .statics
                .sleeper_lu
                .solve(&rhs)
                .ok_or_else(singular_track)?;
            qsl[j * nm..(j + 1) * nm].copy_from_slice(x.as_slice());
        }
        Ok((q, qsl))
    }
}

impl TrackModel {
    /// Builds the modes.
    pub fn new(params: &TrackParams) -> Result<Self> {
        params.validate()?;
        let rail = RailModes::new(&params.rail, params.length(), params.rail_max_frequency)?;
        // The static problem's three dense n x n matrices and the modes at the sleepers.
        let nr = rail.len() as f64;
        crate::limits::check_memory(
            "rail modes",
            &format!("{nr} rail modes on {} sleepers", params.n_bays),
            crate::limits::doubles(3.0 * nr * nr + params.n_bays as f64 * nr),
            "lower rail_max_frequency or shorten the track",
        )?;
        let ballast_point = params.ballast.scaled(2.0 / params.ballast_points as f64);
        let sleeper = SleeperModes::new(
            &params.sleeper,
            params.gauge,
            params.ballast_points,
            ballast_point.stiffness,
        )?;
        let nr = rail.len();
        let mut phi = vec![0.0; params.n_bays * nr];
        for j in 0..params.n_bays {
            rail.shapes_at(params.sleeper_position(j), &mut phi[j * nr..(j + 1) * nr]);
        }
        let statics = StaticTrack::new(
            &rail,
            &sleeper,
            &phi,
            params.n_bays,
            &params.railpad,
            &ballast_point,
        )?;
        let sleeper_blocks = SleeperBlocks::new(&sleeper, &ballast_point);
        Ok(TrackModel {
            ballast_point,
            sleeper_blocks,
            statics,
            params: params.clone(),
            rail,
            sleeper,
            rail_at_sleepers: phi,
        })
    }

    /// The sleeper blocks a time model integrates in (its state then holds the sleepers' pair
    /// coordinates): the track's [`SleeperBlocks`] when the railpads are linear too.
    pub fn pair_blocks(&self) -> Option<&SleeperBlocks> {
        self.sleeper_blocks
            .as_ref()
            .filter(|_| self.params.railpad.is_linear())
    }

    /// Number of sleepers (one per bay).
    pub fn n_sleepers(&self) -> usize {
        self.params.n_bays
    }

    /// Resolves a named rail position: the sleeper or the bay midpoint nearest the middle.
    pub fn named_position(&self, name: &str) -> Result<f64> {
        let j = self.n_sleepers() / 2;
        match name {
            "sleeper" => Ok(self.params.sleeper_position(j)),
            "midspan" => Ok(self.params.sleeper_position(j) - 0.5 * self.params.sleeper_spacing),
            _ => Err(Error::invalid(
                "position",
                name,
                "a distance along the rail (m), \"sleeper\" or \"midspan\"",
            )),
        }
    }
}
