//! The coupled vehicle-track model (physics reference, section 4) and its simulation driver.
//!
//! - [`contact`]: contact laws (Hertz eq. 1, the power-law table of eq. 10, direct tables);
//! - [`irregularity`]: the sampled wheel-centre drop `r(s)`;
//! - [`system`]: the coupled ODE (eq. 3 for rails and sleepers, eq. 4 for the vehicle) and its
//!   static equilibrium;
//! - `kernels` (private): the vector kernels of the ODE's right-hand side, the sums in fixed
//!   lanes that give the same bits on every instruction set, each tested against a plain loop;
//! - [`simulate`]: one run from static equilibrium through the flat impact.
//!
//! A run: the wheelset moves at constant speed `v`; the flat (on `flat_wheel`) meets the rail at
//! `x_f` (default: in the bay containing the middle of the track, `1/sqrt(2)` of a bay after its
//! first sleeper). The run starts `time_before` before the flat's leading sample reaches the
//! contact, from the static equilibrium at that position, and ends `time_after` after its last
//! sample has passed.

// Index loops mirror the equations (several arrays per index); iterator chains would hide them.
#![allow(clippy::needless_range_loop)]

mod bounds;
pub mod contact;
mod irregularity;
pub mod kalker;
mod kernels;
mod regions;
pub mod system;

use crate::error::{check_positive, Error, Result};
use crate::integrate::OdeSystem;
use crate::integrate::{rk4, rk45, IntegrationStats, Rk45Options};
use crate::track::TrackModel;
use crate::vehicle::Vehicle;
use bounds::{defects_passage, lost_contact_intervals, WheelBound};
pub use bounds::{wheel_name, WheelDefect};
pub use contact::{ContactLaw, ForceTable, Hertz, PowerLawTable};
pub use irregularity::{RailIrregularity, SampledIrregularity, MAX_RAIL_IRREGULARITY};
pub use kalker::{KalkerContact, IN_LOOP_PCA_MARGIN};
pub use regions::PeriodicRegions;
use std::sync::Arc;
pub use system::{ContactPoint, CoupledModel, TrackOutputs};

/// Time integrator of a run.
#[derive(Clone, Debug, PartialEq)]
pub enum Integrator {
    /// Fixed-step RK4 with this step (s); it must resolve the highest kept mode (`h w_max <= 1`).
    Rk4 {
        /// Step (s).
        step: f64,
    },
    /// Adaptive Dormand-Prince RK45.
    Rk45 {
        /// Relative tolerance.
        rtol: f64,
        /// Displacement tolerance (m), scaled per state component.
        atol: f64,
        /// Step ceiling (s).
        max_step: f64,
    },
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Rk45 {
            rtol: 1e-6,
            atol: 1e-10,
            max_step: 1e-4,
        }
    }
}

/// Relative tolerances of RK45 in which the coupled model's results are known to converge: the
/// peak force of the paper's runs (fresh 50 mm flat, tracks A and B, 20-150 km/h) stays within
/// 0.05 % of a run at `rtol = 1e-9, atol = 1e-13` up to `rtol = 1e-3`; at 1e-2 it is 0.4 % off,
/// at 0.05 twice the force (docs/dynamics.md). Below 1e-12 the tolerance is under the rounding
/// of the state.
pub const RTOL_RANGE: (f64, f64) = (1e-12, 1e-3);

/// Absolute tolerances of RK45 (m of displacement, see [`CoupledModel::atol_vector`]) in which
/// the results are known to converge: within 0.5 % up to 1e-9 m; at 1e-8 m the peak is 4 % off,
/// at 1e-6 m it is 3.6 times the force (docs/dynamics.md).
pub const ATOL_RANGE: (f64, f64) = (1e-16, 1e-9);

fn check_in(name: &str, value: f64, (lo, hi): (f64, f64), unit: &str) -> Result<()> {
    if value.is_nan() || value < lo || value > hi {
        return Err(Error::invalid(
            name,
            value,
            format!(
                "a tolerance in [{lo:e}, {hi:e}]{unit}, the range in which the results are known \
                 to converge (docs/dynamics.md)"
            ),
        ));
    }
    Ok(())
}

/// Refuses integrator settings outside their ranges for a run of `duration` s (before the
/// model of the run is built): tolerances outside [`RTOL_RANGE`], [`ATOL_RANGE`], and a step
/// (RK4) or step ceiling (RK45) that needs more than [`MAX_STEPS`] steps.
fn check_integrator(integrator: &Integrator, duration: f64) -> Result<()> {
    let (name, step) = match *integrator {
        Integrator::Rk4 { step } => ("step", step),
        Integrator::Rk45 {
            rtol,
            atol,
            max_step,
        } => {
            check_in("rtol", rtol, RTOL_RANGE, "")?;
            check_in("atol", atol, ATOL_RANGE, " m")?;
            ("max_step", max_step)
        }
    };
    check_positive(name, step)?;
    if duration / step > MAX_STEPS as f64 {
        return Err(Error::invalid(
            name,
            format!("{step:e} s"),
            format!(
                "a step that needs at most {MAX_STEPS} steps over the {duration:.4} s run (this \
                 one needs at least {:.3e})",
                duration / step
            ),
        ));
    }
    Ok(())
}

/// Most output samples of one run (5e6: 160 MB of per-wheel arrays).
pub const MAX_SAMPLES: usize = 5_000_000;

/// Longest run (s): at the lowest speeds a run this long would take days of integration.
pub const MAX_DURATION: f64 = 100.0;

/// Settings of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSettings {
    /// Speed (m/s).
    pub speed: f64,
    /// Wheel carrying the flat (`2 a` the left and `2 a + 1` the right wheel of wheelset `a`: 0
    /// left, 1 right for one wheelset); with `flat_both` the wheel whose irregularity the
    /// result reports.
    pub flat_wheel: usize,
    /// The same flat on both wheels of the flat wheel's wheelset at the same angle (a locked
    /// wheelset's flats).
    pub flat_both: bool,
    /// Defects of their own on other wheels than the flat wheel (the same contact law).
    pub wheel_defects: Vec<WheelDefect>,
    /// Rail-top irregularity of the left and the right rail (none: a perfect rail).
    pub rail: [Option<Arc<RailIrregularity>>; 2],
    /// Record the track outputs ([`TrackOutputs`]) at every output sample.
    pub track_outputs: bool,
    /// Rail positions of the rail deflection, moment and shear outputs (m; with
    /// `track_outputs`).
    pub rail_positions: Vec<f64>,
    /// Rail position where the flat centre meets the rail (m); `None` for the default.
    pub flat_position: Option<f64>,
    /// Time simulated before the flat reaches the contact (s).
    pub time_before: f64,
    /// Time simulated after the flat has passed (s).
    pub time_after: f64,
    /// Spacing of the output samples (s).
    pub output_step: f64,
    /// Integrator.
    pub integrator: Integrator,
}

impl Default for RunSettings {
    fn default() -> Self {
        RunSettings {
            speed: 50.0 / 3.6,
            flat_wheel: 0,
            flat_both: false,
            wheel_defects: vec![],
            rail: [None, None],
            track_outputs: false,
            rail_positions: vec![],
            flat_position: None,
            time_before: 0.002,
            time_after: 0.025,
            output_step: 1e-5,
            integrator: Integrator::default(),
        }
    }
}

/// Output of one run (per-wheel arrays are indexed `[wheel][sample]`, wheels wheelset-major:
/// left, right).
#[derive(Clone, Debug)]
pub struct SimulationResult {
    /// Sample times (s), `t = 0` at the start of the run.
    pub time: Vec<f64>,
    /// Contact force (N).
    pub contact_force: Vec<Vec<f64>>,
    /// Contact compression (m).
    pub approach: Vec<Vec<f64>>,
    /// Wheel displacement (m, down positive).
    pub wheel_displacement: Vec<Vec<f64>>,
    /// Rail displacement under the wheel (m, down positive).
    pub rail_displacement: Vec<Vec<f64>>,
    /// Flat position `s` relative to the contact point (m).
    pub flat_position: Vec<f64>,
    /// Irregularity `r(s)` seen by the flat wheel (m; both wheels see it with `flat_both`).
    pub irregularity: Vec<f64>,
    /// Largest contact force of the flat wheel (N; of both with `flat_both`), over the samples
    /// and every accepted step.
    pub peak_force: f64,
    /// Time of `peak_force` (s).
    pub peak_time: f64,
    /// Static contact forces (N).
    pub static_force: Vec<f64>,
    /// Static rail displacement under the wheels (m).
    pub static_rail_displacement: Vec<f64>,
    /// Static wheel displacement (m).
    pub static_wheel_displacement: Vec<f64>,
    /// Intervals of lost contact `(wheel, t_start, t_end)`, zero crossings of the compression
    /// interpolated between samples.
    pub lost_contact: Vec<(usize, f64, f64)>,
    /// Integrator counters.
    pub stats: IntegrationStats,
    /// In-loop contact solves and, of those, full PCA refits (Kalker contact only).
    pub contact_solves: (usize, usize),
    /// Rail modes per rail, sleeper modes per sleeper.
    pub n_modes: (usize, usize),
    /// Contact position of the first wheelset at `t = 0` and the flat's meeting point (m).
    pub positions: (f64, f64),
    /// Railpad forces (N, compression positive) with `track_outputs`, `[r * n_sleepers + j]`
    /// for rail `r` at sleeper `j`, each over the samples; empty otherwise.
    pub pad_force: Vec<Vec<f64>>,
    /// Ballast forces under each sleeper (N) with `track_outputs`, over the samples.
    pub ballast_force: Vec<Vec<f64>>,
    /// With `track_outputs`, one series per value of [`TrackOutputs::sleeper_deflection`] (in
    /// its layout), over the samples; empty otherwise. The same for the three below.
    pub sleeper_deflection: Vec<Vec<f64>>,
    /// Series of [`TrackOutputs::sleeper_moment`].
    pub sleeper_moment: Vec<Vec<f64>>,
    /// Series of [`TrackOutputs::rail`] (the rail probes).
    pub rail_probes: Vec<Vec<f64>>,
    /// Series of [`TrackOutputs::vehicle_acceleration`].
    pub vehicle_acceleration: Vec<Vec<f64>>,
}

/// Default meeting point of the flat: the bay containing the middle of the track, at `1/sqrt 2`
/// of the bay after its first sleeper.
pub fn default_flat_position(track: &TrackModel) -> f64 {
    let p = &track.params;
    let j = (p.n_bays / 2).saturating_sub(1);
    p.sleeper_position(j) + p.sleeper_spacing * std::f64::consts::FRAC_1_SQRT_2
}

/// The model of a run, its static initial state and its output times (what [`simulate`]
/// integrates; exposed for comparisons with other integrators).
pub fn setup(
    track: Arc<TrackModel>,
    vehicle: Vehicle,
    law: Arc<dyn ContactLaw>,
    irregularity: Option<SampledIrregularity>,
    settings: &RunSettings,
) -> Result<(CoupledModel, Vec<f64>, Vec<f64>)> {
    let st = settings;
    check_positive("speed", st.speed)?;
    if st.speed > 200.0 {
        return Err(Error::invalid("speed", st.speed, "a speed in (0, 200] m/s"));
    }
    crate::error::check_non_negative("time_before", st.time_before)?;
    crate::error::check_non_negative("time_after", st.time_after)?;
    check_positive("output_step", st.output_step)?;
    let x_flat = st
        .flat_position
        .unwrap_or_else(|| default_flat_position(&track));
    if !x_flat.is_finite() {
        return Err(Error::invalid(
            "flat_position",
            x_flat,
            "a finite rail position (m)",
        ));
    }
    let (s_lo, s_hi) = irregularity
        .as_ref()
        .map(|i| i.support())
        .unwrap_or((0.0, 0.0));
    // s = x_f - x_c decreases as the wheel rolls on: the run starts with the flat ahead.
    let s_start = s_hi + st.speed * st.time_before;
    let passage = st.time_before + (s_hi - s_lo) / st.speed + st.time_after;
    let flat_offset = vehicle
        .axle_offsets
        .get(st.flat_wheel / 2)
        .copied()
        .unwrap_or(0.0);
    // The run also covers the other wheels' own defects.
    let passage = passage.max(defects_passage(
        st,
        &vehicle,
        x_flat - s_start + flat_offset,
        x_flat,
    )?);
    if !passage.is_finite() || passage > MAX_DURATION {
        return Err(Error::invalid(
            "speed",
            st.speed,
            format!(
                "a speed at which the run (time_before + flat passage + time_after, \
                 {passage:.3e} s) lasts at most {MAX_DURATION} s"
            ),
        ));
    }
    if st.output_step > passage {
        return Err(Error::invalid(
            "output_step",
            st.output_step,
            format!("a step no longer than the run, {passage:.6} s"),
        ));
    }
    // The output times are multiples of the step up to the first one at or after the end of the
    // passage: the run is never cut short (it ends less than one step later).
    let intervals = (passage / st.output_step * (1.0 - 4.0 * f64::EPSILON)).ceil();
    // The cap is on the samples of all wheels (MAX_SAMPLES for one wheelset's two).
    let max_samples = MAX_SAMPLES / vehicle.n_axles().max(1);
    if intervals + 1.0 > max_samples as f64 {
        return Err(Error::invalid(
            "output_step",
            st.output_step,
            format!(
                "a step giving at most {max_samples} samples over {passage:.4} s ({MAX_SAMPLES} \
                 per wheelset pair of wheels)"
            ),
        ));
    }
    let n_out = intervals as usize + 1;
    let duration = intervals * st.output_step;
    check_integrator(&st.integrator, duration)?;
    // The flat is measured at its own wheelset's contact, `flat_offset` behind the first's.
    let last_offset = vehicle.axle_offsets.last().copied().unwrap_or(0.0);
    let x0 = x_flat - s_start + flat_offset;
    let x_end = x0 + st.speed * duration;
    let x_rear = x0 - last_offset;
    let p = &track.params;
    let (lo, hi) = (
        2.0 * p.sleeper_spacing,
        p.length() - 2.0 * p.sleeper_spacing,
    );
    if x_rear < lo || x_end > hi {
        return Err(Error::invalid(
            "run window",
            if last_offset > 0.0 {
                format!("contacts from {x_rear:.3} m (last wheelset) to {x_end:.3} m (first)")
            } else {
                format!("contact from {x0:.3} m to {x_end:.3} m")
            },
            format!(
                "a window inside [{lo:.3}, {hi:.3}] m of the rail span (shorten time_before / \
                 time_after, lower the speed or lengthen the track)"
            ),
        ));
    }
    let times: Vec<f64> = (0..n_out).map(|i| i as f64 * st.output_step).collect();
    let mut model = CoupledModel::new(
        track.clone(),
        vehicle,
        law,
        irregularity,
        st.flat_wheel,
        x0,
        st.speed,
        x_flat,
    )?;
    if st.flat_both {
        let a = st.flat_wheel / 2;
        model.flat_wheels[2 * a] = true;
        model.flat_wheels[2 * a + 1] = true;
    }
    model.flat_offset = flat_offset;
    for d in &st.wheel_defects {
        model.defects[d.wheel] = Some((d.irregularity.clone(), x_flat + d.delay));
    }
    for (w, rail) in st.rail.iter().enumerate() {
        if let Some(z) = rail {
            let (a, b) = z.support();
            if b < x_rear || a > x_end {
                return Err(Error::invalid(
                    if w == 0 {
                        "rail irregularity (left)"
                    } else {
                        "rail irregularity (right)"
                    },
                    format!("samples from {a:.3} m to {b:.3} m"),
                    format!(
                        "an irregularity the run's contact path crosses, from {x_rear:.3} m \
                         to {x_end:.3} m (move it, or lengthen time_before / time_after)"
                    ),
                ));
            }
        }
    }
    model.rail = st.rail.clone();
    model.record_track = st.track_outputs;
    if st.track_outputs {
        model.set_rail_probes(&st.rail_positions)?;
        // Values per sample: pads, ballast, sleeper points, rail probes, vehicle DOFs.
        let per_sample = 3 * track.n_sleepers()
            + 6 * track.n_sleepers()
            + 6 * st.rail_positions.len()
            + model.vehicle.dof();
        crate::limits::check_memory(
            "track outputs",
            &format!("{n_out} samples of {per_sample} values"),
            crate::limits::doubles(n_out as f64 * per_sample as f64),
            "lengthen output_step, shorten the run or record fewer outputs",
        )?;
    }
    let y0 = model.static_state(0.0)?;
    Ok((model, y0, times))
}

/// A check of the caller's, run every [`CHECK_EVERY`] accepted steps of [`simulate_checked`]
/// (the Python binding checks for Ctrl-C); an error stops the run with that error.
pub type RunCheck<'a> = dyn Fn() -> Result<()> + Sync + 'a;

/// Accepted steps between two calls of the run's [`RunCheck`] (a few milliseconds of stepping).
pub const CHECK_EVERY: usize = 256;

/// Most steps of one run (accepted and rejected): a run needs about 1e4; a step ceiling or an
/// RK4 step that would need more is refused before the run starts.
pub const MAX_STEPS: usize = 10_000_000;

/// What to change when a run would take longer than the run-time budget.
const RUN_TIME_HINT: &str = "lengthen max_step (RK45) or step (RK4), shorten the run, or (in-loop \
                             Kalker) use a coarser contact grid";

/// Refuses, before it starts, a run that needs more wall time than `limit` (s) whatever its
/// contact law: its fewest steps (`duration / max_step` for RK45, `duration / step` for RK4)
/// times their right-hand side evaluations (6 and 4), each at least as long as one of the same
/// model with Hertz's law, which costs no contact solve (timed here on its own copy of the
/// model, so that the run's own law and its state are not touched).
fn check_run_time_up_front(
    model: &CoupledModel,
    y0: &[f64],
    integrator: &Integrator,
    duration: f64,
    limit: f64,
) -> Result<()> {
    let (steps, evals) = match *integrator {
        Integrator::Rk4 { step } => (duration / step, 4.0),
        Integrator::Rk45 { max_step, .. } => (duration / max_step, 6.0),
    };
    let mut probe = model.with_law(Arc::new(Hertz::new(1e11)?))?;
    let mut dy = vec![0.0; y0.len()];
    // The fastest of a few evaluations (the first may pay for caches and first touches).
    let per_eval = (0..8)
        .map(|_| {
            let started = std::time::Instant::now();
            probe.rhs(0.0, y0, &mut dy);
            started.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    crate::limits::check_run_time(
        steps * evals * per_eval,
        &format!(
            "before the run: at least {steps:.3e} steps of {evals} evaluations of {per_eval:.2e} s"
        ),
        limit,
        RUN_TIME_HINT,
    )
}

/// One run from static equilibrium.
pub fn simulate(
    track: Arc<TrackModel>,
    vehicle: Vehicle,
    law: Arc<dyn ContactLaw>,
    irregularity: Option<SampledIrregularity>,
    settings: &RunSettings,
) -> Result<SimulationResult> {
    simulate_checked(track, vehicle, law, irregularity, settings, &|| Ok(()))
}

/// [`simulate`] with `check` run every [`CHECK_EVERY`] accepted steps.
pub fn simulate_checked(
    track: Arc<TrackModel>,
    vehicle: Vehicle,
    law: Arc<dyn ContactLaw>,
    irregularity: Option<SampledIrregularity>,
    settings: &RunSettings,
    check: &RunCheck<'_>,
) -> Result<SimulationResult> {
    let st = settings;
    let law_ref = law.clone();
    let sampler = law.sampler();
    let (mut model, y0, times) = setup(track.clone(), vehicle, law, irregularity, settings)?;
    // The recorded samples' own model, when the law offers a sampling law of its own.
    let sample_model = sampler.map(|l| model.with_law(l)).transpose()?;
    let sample_law = sample_model.as_ref().map(|m| m.law.clone());
    let n_out = times.len();
    let (x0, x_flat) = (model.x0, model.x_flat);
    let c0 = model.contact(0.0, &y0);
    let nw = c0.len();
    let empty = || vec![Vec::with_capacity(n_out); nw];
    let mut res = SimulationResult {
        time: times.clone(),
        contact_force: empty(),
        approach: empty(),
        wheel_displacement: empty(),
        rail_displacement: empty(),
        flat_position: Vec::with_capacity(n_out),
        irregularity: Vec::with_capacity(n_out),
        peak_force: 0.0,
        peak_time: 0.0,
        static_force: c0.iter().map(|c| c.force).collect(),
        static_rail_displacement: c0.iter().map(|c| c.rail).collect(),
        static_wheel_displacement: c0.iter().map(|c| c.wheel).collect(),
        lost_contact: vec![],
        stats: IntegrationStats::default(),
        contact_solves: (0, 0),
        n_modes: (track.rail.len(), track.sleeper.len()),
        positions: (x0, x_flat),
        pad_force: vec![],
        ballast_force: vec![],
        sleeper_deflection: vec![],
        sleeper_moment: vec![],
        rail_probes: vec![],
        vehicle_acceleration: vec![],
    };
    let fw = st.flat_wheel;
    // The wheels whose peak the result reports: the flat wheel, or both of its wheelset.
    let both = [fw & !1, fw | 1];
    let peak_wheels: &[usize] = if st.flat_both { &both } else { &[fw] };
    let mut peak = (f64::NEG_INFINITY, 0.0);
    let peak_ref = &mut peak;
    let rail_depth = st
        .rail
        .iter()
        .flatten()
        .fold(0.0, |m: f64, z| m.max(z.max_abs()));
    let bound = WheelBound::new(
        &res.static_wheel_displacement,
        model.irregularity_depth() + rail_depth,
    );
    let mut steps = 0usize;
    // The run-time budget, before the run and while it goes.
    let duration = times.last().copied().unwrap_or(0.0);
    let max_run_time = crate::limits::max_run_time()?;
    check_run_time_up_front(&model, &y0, &st.integrator, duration, max_run_time)?;
    let mut clock = crate::limits::RunClock::default();
    let mut on_step = |m: &mut CoupledModel, t: f64, y: &[f64]| {
        m.update_contact(t, y);
        let c = &m.points;
        for &w in peak_wheels {
            if c[w].force > peak_ref.0 {
                *peak_ref = (c[w].force, t);
            }
        }
        steps += 1;
        if steps % CHECK_EVERY == 0 {
            check()?;
            let (wall, projected) = clock.lap(t, duration);
            // Past the budget, or projected past it at the cheapest rate yet once half of
            // the run has gone (and 50 ms: sooner is too noisy to extrapolate).
            let projected = match projected {
                Some(p) if wall > 0.05 => p,
                _ => wall,
            };
            crate::limits::check_run_time(
                projected,
                &format!("{wall:.3} s for the first {t:.3e} s of {duration:.4} s"),
                max_run_time,
                RUN_TIME_HINT,
            )?;
        }
        bound.check(t, c)
    };
    let mut samples: Vec<Vec<ContactPoint>> = Vec::with_capacity(n_out);
    let mut supports: Vec<TrackOutputs> = Vec::new();
    let stats = match sample_model {
        Some(sm) if rayon::current_thread_index().is_none() => sample_in_parallel(
            sm,
            &mut model,
            &y0,
            &times,
            st,
            &mut on_step,
            (&mut samples, &mut supports),
        ),
        // Inline: on the sampling law's own model if there is one (inside a rayon pool its
        // threads are busy already), else in the stepping model's sampling context.
        mut own => integrate(
            &mut model,
            &y0,
            &times,
            st,
            &mut |m, t, y| {
                // The outputs on the model that evaluated the sample's contacts.
                let sm = match own.as_mut() {
                    Some(sm) => sm,
                    None => m,
                };
                samples.push(sm.sample_contact(t, y));
                if st.track_outputs {
                    supports.push(sm.track_outputs(t, y));
                }
            },
            &mut on_step,
        ),
    };
    let failure = law_ref
        .failure()
        .or_else(|| sample_law.as_ref().and_then(|l| l.failure()));
    let stats = match (stats, failure) {
        (_, Some(e)) => return Err(e),
        (r, None) => r?,
    };
    for (c, &t) in samples.iter().zip(&times) {
        for w in 0..nw {
            res.contact_force[w].push(c[w].force);
            res.approach[w].push(c[w].approach);
            res.wheel_displacement[w].push(c[w].wheel);
            res.rail_displacement[w].push(c[w].rail);
        }
        res.flat_position.push(model.flat_position(t));
        res.irregularity.push(c[fw].irregularity);
    }
    if let Some(first) = supports.first() {
        let series = |pick: &dyn Fn(&TrackOutputs) -> &Vec<f64>, n: usize| -> Vec<Vec<f64>> {
            (0..n)
                .map(|k| supports.iter().map(|s| pick(s)[k]).collect())
                .collect()
        };
        res.pad_force = series(&|s| &s.pad, first.pad.len());
        res.ballast_force = series(&|s| &s.ballast, first.ballast.len());
        res.sleeper_deflection = series(&|s| &s.sleeper_deflection, first.sleeper_deflection.len());
        res.sleeper_moment = series(&|s| &s.sleeper_moment, first.sleeper_moment.len());
        res.rail_probes = series(&|s| &s.rail, first.rail.len());
        res.vehicle_acceleration = series(
            &|s| &s.vehicle_acceleration,
            first.vehicle_acceleration.len(),
        );
    }
    res.stats = stats;
    res.contact_solves = law_ref.evaluations();
    if let Some(l) = &sample_law {
        let (a, b) = l.evaluations();
        res.contact_solves.0 += a;
        res.contact_solves.1 += b;
    }
    for &w in peak_wheels {
        for (i, f) in res.contact_force[w].iter().enumerate() {
            if *f > peak.0 {
                peak = (*f, res.time[i]);
            }
        }
    }
    res.peak_force = peak.0.max(0.0);
    res.peak_time = peak.1;
    // Lost-contact intervals from the sampled compression.
    for w in 0..nw {
        for (a, b) in lost_contact_intervals(&res.time, &res.approach[w]) {
            res.lost_contact.push((w, a, b));
        }
    }
    Ok(res)
}

/// What runs after every accepted step: records the peak and checks the physical bounds (an
/// error stops the run).
type StepCheck<'a> = dyn FnMut(&mut CoupledModel, f64, &[f64]) -> Result<()> + 'a;

/// Integrates the run with the settings' integrator, reporting every output sample to
/// `record(model, t, y)` (`y` valid on the observed components) and every accepted step to
/// `on_step`.
fn integrate(
    model: &mut CoupledModel,
    y0: &[f64],
    times: &[f64],
    st: &RunSettings,
    record: &mut dyn FnMut(&mut CoupledModel, f64, &[f64]),
    on_step: &mut StepCheck<'_>,
) -> Result<IntegrationStats> {
    // The settings' ranges were checked by `setup`; here what needs the model.
    match st.integrator {
        Integrator::Rk4 { step } => {
            let wmax = model.max_omega();
            if step * wmax > 1.0 {
                return Err(Error::invalid(
                    "step",
                    step,
                    format!(
                        "a step <= 1/w_max = {:.3e} s to resolve the highest kept mode \
                         ({:.0} Hz) with RK4",
                        1.0 / wmax,
                        wmax / (2.0 * std::f64::consts::PI)
                    ),
                ));
            }
            rk4(
                model,
                0.0,
                y0,
                step,
                times,
                |m, _, t, y| record(m, t, y),
                on_step,
            )
        }
        Integrator::Rk45 {
            rtol,
            atol,
            max_step,
        } => {
            let opts = Rk45Options {
                rtol,
                atol: model.atol_vector(atol),
                max_step,
                first_step: (0.1 / model.max_omega()).min(max_step),
                max_steps: MAX_STEPS,
            };
            rk45(
                model,
                0.0,
                y0,
                times,
                &opts,
                |m, _, t, y| record(m, t, y),
                on_step,
            )
        }
    }
}

/// Output samples handed to the sampling thread at a time (one wake-up per batch, not per
/// sample).
const SAMPLE_BATCH: usize = 32;

/// [`integrate`] with the output samples evaluated on `sample_model` by a second thread, in
/// order, while the stepping goes on: the stepping thread only copies the observed components
/// of each dense-output state (into buffers handed back for reuse), in batches.
fn sample_in_parallel(
    mut sample_model: CoupledModel,
    model: &mut CoupledModel,
    y0: &[f64],
    times: &[f64],
    st: &RunSettings,
    on_step: &mut StepCheck<'_>,
    (samples, supports): (&mut Vec<Vec<ContactPoint>>, &mut Vec<TrackOutputs>),
) -> Result<IntegrationStats> {
    let record = st.track_outputs;
    use std::sync::mpsc;
    let n = y0.len();
    let observed = model.observed_components();
    std::thread::scope(|scope| {
        let (to_worker, inbox) = mpsc::channel::<Vec<(f64, Vec<f64>)>>();
        let (give_back, spare) = mpsc::channel::<Vec<f64>>();
        let worker = scope.spawn(move || {
            let mut out = Vec::with_capacity(times.len());
            let mut sup = Vec::new();
            for batch in inbox {
                for (t, y) in batch {
                    out.push(sample_model.sample_contact(t, &y));
                    if record {
                        sup.push(sample_model.track_outputs(t, &y));
                    }
                    // The stepping thread may have finished: then the buffer is simply dropped.
                    let _ = give_back.send(y);
                }
            }
            (out, sup)
        });
        let mut batch = Vec::with_capacity(SAMPLE_BATCH);
        let stats = integrate(
            model,
            y0,
            times,
            st,
            &mut |_, t, y| {
                let mut buf = spare.try_recv().unwrap_or_else(|_| vec![0.0; n]);
                for r in &observed {
                    buf[r.clone()].copy_from_slice(&y[r.clone()]);
                }
                batch.push((t, buf));
                if batch.len() == SAMPLE_BATCH {
                    // The worker ends only when this sender is dropped: the send cannot fail.
                    let full = std::mem::replace(&mut batch, Vec::with_capacity(SAMPLE_BATCH));
                    let _ = to_worker.send(full);
                }
            },
            on_step,
        );
        if !batch.is_empty() {
            let _ = to_worker.send(batch);
        }
        drop(to_worker);
        match worker.join() {
            Ok((out, sup)) => {
                *samples = out;
                *supports = sup;
            }
            Err(_) => {
                return Err(Error::Integration {
                    time: f64::NAN,
                    detail: "the evaluation of the output samples stopped (a panic)".into(),
                })
            }
        }
        stats
    })
}

#[cfg(test)]
mod tests;
