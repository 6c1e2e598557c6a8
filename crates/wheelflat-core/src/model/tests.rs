use super::*;
use crate::model::contact::{combined_modulus, hertz_constant};
use crate::track::TrackParams;
use crate::vehicle::VehicleParams;

fn fresh_flat(lo: f64, radius: f64, n: usize) -> SampledIrregularity {
    let s: Vec<f64> = (0..n)
        .map(|i| -0.5 * lo + lo * i as f64 / (n - 1) as f64)
        .collect();
    let r: Vec<f64> = s
        .iter()
        .map(|x| (0.5 * lo - x.abs()).max(0.0).powi(2) / (2.0 * radius))
        .collect();
    SampledIrregularity::new(s, r, radius).expect("flat")
}

fn hertz() -> Arc<dyn ContactLaw> {
    let es = combined_modulus(210e9, 0.3, 210e9, 0.3).expect("E*");
    Arc::new(Hertz::new(hertz_constant(0.5, 0.3, es).expect("kh")).expect("law"))
}

#[test]
fn perfect_wheel_stays_at_static_equilibrium() {
    let track = Arc::new(TrackModel::new(&TrackParams::case_a()).expect("track"));
    let veh = VehicleParams::default().build().expect("veh");
    let st = RunSettings {
        time_before: 0.0,
        time_after: 0.02,
        ..Default::default()
    };
    let r = simulate(track, veh, hertz(), None, &st).expect("run");
    assert!(
        (r.static_force[0] / 100e3 - 1.0).abs() < 1e-9,
        "{:?}",
        r.static_force
    );
    let fmax = r.contact_force[0].iter().cloned().fold(f64::MIN, f64::max);
    let fmin = r.contact_force[0].iter().cloned().fold(f64::MAX, f64::min);
    // Only the sleeper-passing ripple: a few per cent at 50 km/h.
    assert!(fmax < 103e3 && fmin > 97e3, "{fmin} {fmax}");
    assert!(r.lost_contact.is_empty());
}

#[test]
fn fresh_flat_loses_contact_and_impacts() {
    let track = Arc::new(TrackModel::new(&TrackParams::case_a()).expect("track"));
    let veh = VehicleParams::default().build().expect("veh");
    let st = RunSettings {
        speed: 100.0 / 3.6,
        ..Default::default()
    };
    let r = simulate(track, veh, hertz(), Some(fresh_flat(0.05, 0.5, 2001)), &st).expect("run");
    assert!(!r.lost_contact.is_empty(), "no loss of contact");
    assert!(r.peak_force > 150e3, "peak {}", r.peak_force);
    // The other wheel never loses contact.
    assert!(r.lost_contact.iter().all(|(w, _, _)| *w == 0));
}

#[test]
fn rk4_and_rk45_agree_on_a_flat_run() {
    let track = Arc::new(TrackModel::new(&TrackParams::case_a()).expect("track"));
    let veh = VehicleParams::default().build().expect("veh");
    let a = RunSettings {
        speed: 80.0 / 3.6,
        time_after: 0.01,
        ..Default::default()
    };
    let b = RunSettings {
        integrator: Integrator::Rk4 { step: 5e-6 },
        ..a.clone()
    };
    let flat = Some(fresh_flat(0.05, 0.5, 2001));
    let ra = simulate(track.clone(), veh.clone(), hertz(), flat.clone(), &a).expect("rk45");
    let rb = simulate(track, veh, hertz(), flat, &b).expect("rk4");
    assert!((ra.peak_force / rb.peak_force - 1.0).abs() < 5e-3);
    let worst = ra.contact_force[0]
        .iter()
        .zip(&rb.contact_force[0])
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.01 * ra.peak_force, "{worst}");
}

#[test]
fn rk4_rejects_an_unresolving_step() {
    let track = Arc::new(TrackModel::new(&TrackParams::case_a()).expect("track"));
    let veh = VehicleParams::default().build().expect("veh");
    let st = RunSettings {
        integrator: Integrator::Rk4 { step: 1e-4 },
        ..Default::default()
    };
    let e = simulate(track, veh, hertz(), None, &st).unwrap_err();
    assert!(e.to_string().contains("step"), "{e}");
}

/// The output samples of an in-loop Kalker run, solved on a law of their own, are the same
/// whether they are evaluated on a second thread (a run on its own) or inline (a run that is a
/// task of a rayon pool).
#[test]
fn kalker_samples_same_on_a_thread_and_inline() {
    use crate::geometry::{FlatContactOptions, FlatShape, WheelFlat};
    let track = Arc::new(TrackModel::new(&TrackParams::case_a()).expect("track"));
    let veh = VehicleParams::default().build().expect("veh");
    let st = RunSettings {
        time_after: 0.003,
        ..Default::default()
    };
    let shape = FlatShape::fresh_from_length(0.05, 0.5).expect("shape");
    let geo = WheelFlat::new(shape, 0.5, 0.3, true).expect("flat");
    let opts = FlatContactOptions {
        nx: 16,
        ny: 16,
        e_star: combined_modulus(210e9, 0.3, 210e9, 0.3).expect("E*"),
        margin: IN_LOOP_PCA_MARGIN,
        ..FlatContactOptions::default()
    };
    let law = || -> Arc<dyn ContactLaw> {
        Arc::new(KalkerContact::new(geo.clone(), opts, 0.01).expect("law"))
    };
    let irr = Some(fresh_flat(0.05, 0.5, 2001));
    let threaded = simulate(track.clone(), veh.clone(), law(), irr.clone(), &st).expect("run");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let inline = pool
        .install(|| simulate(track, veh, law(), irr, &st))
        .expect("run in a pool");
    assert!(
        threaded.contact_solves.0 > 100,
        "{:?}",
        threaded.contact_solves
    );
    assert_eq!(threaded.contact_solves, inline.contact_solves);
    let bits = |r: &SimulationResult| -> Vec<u64> {
        [&r.contact_force, &r.approach, &r.rail_displacement]
            .iter()
            .flat_map(|a| a.iter().flatten().map(|v| v.to_bits()))
            .collect()
    };
    assert_eq!(bits(&threaded), bits(&inline));
    assert_eq!(threaded.peak_force.to_bits(), inline.peak_force.to_bits());
}

/// The output times reach the end of the run whatever the step, a step longer than the run or
/// one giving too many samples is refused, and so is a speed at which the run would last days
/// (the sample count must not saturate or wrap).
#[test]
fn output_times_cover_the_run_or_are_refused() {
    let track = Arc::new(TrackModel::new(&TrackParams::case_a()).expect("track"));
    let veh = VehicleParams::default().build().expect("veh");
    let flat = Some(fresh_flat(0.05, 0.5, 201));
    let base = RunSettings::default();
    let passage = base.time_before + 0.05 / base.speed + base.time_after;
    for step in [1e-5, 3e-4, 0.02, passage] {
        let st = RunSettings {
            output_step: step,
            ..base.clone()
        };
        let (_, _, times) = setup(track.clone(), veh.clone(), hertz(), flat.clone(), &st)
            .unwrap_or_else(|e| panic!("{step}: {e}"));
        let end = *times.last().unwrap();
        assert!(
            end >= passage * (1.0 - 1e-12),
            "{step}: ends at {end} < {passage}"
        );
        assert!(end < passage + step, "{step}: ends at {end}");
        assert!(times
            .windows(2)
            .all(|w| (w[1] - w[0] - step).abs() < 1e-12 * step.max(end)));
    }
    for (step, speed) in [
        (1.5 * passage, base.speed),
        (1e-300, base.speed),
        (1e-5, 1e-20),
    ] {
        let st = RunSettings {
            output_step: step,
            speed,
            ..base.clone()
        };
        let Err(e) = setup(track.clone(), veh.clone(), hertz(), flat.clone(), &st) else {
            panic!("{step} {speed}: accepted");
        };
        let what = if speed < 1.0 { "speed" } else { "output_step" };
        assert!(e.to_string().contains(what), "{step} {speed}: {e}");
    }
}

/// Tolerances outside the range in which the results converge are refused, and a wheel that
/// leaves its physical bound stops the run as an integration error.
#[test]
fn loose_tolerances_refused_and_runaway_wheel_stopped() {
    let track = Arc::new(TrackModel::new(&TrackParams::case_a()).expect("track"));
    let veh = VehicleParams::default().build().expect("veh");
    let flat = Some(fresh_flat(0.05, 0.5, 201));
    let run = |rtol: f64, atol: f64| {
        let st = RunSettings {
            integrator: Integrator::Rk45 {
                rtol,
                atol,
                max_step: 1e-4,
            },
            ..Default::default()
        };
        simulate(track.clone(), veh.clone(), hertz(), flat.clone(), &st)
    };
    for (rtol, atol, what) in [
        (0.05, 1e-10, "rtol"),
        (1.0, 1e-10, "rtol"),
        (1e-13, 1e-10, "rtol"),
        (f64::NAN, 1e-10, "rtol"),
        (1e-6, 1e-8, "atol"),
        (1e-6, 1e-6, "atol"),
    ] {
        let msg = run(rtol, atol).unwrap_err().to_string();
        assert!(
            msg.contains(what) && msg.contains("converge"),
            "{rtol} {atol}: {msg}"
        );
    }
    // The edges of the ranges are accepted.
    for (rtol, atol) in [(RTOL_RANGE.1, ATOL_RANGE.1), (1e-6, 1e-10)] {
        run(rtol, atol).expect("in range");
    }
    let bound = WheelBound::new(&[1e-3, 1e-3], 0.6e-3);
    let at = |left: f64| {
        let p = |w: f64| ContactPoint {
            force: 1e5,
            approach: 1e-4,
            wheel: w,
            rail: 1e-3,
            irregularity: 0.0,
        };
        [p(left), p(1e-3)]
    };
    assert!(bound.check(0.0, &at(1e-3 + 0.026)).is_ok());
    assert!(bound.check(0.0, &at(1e-3 - 0.026)).is_ok());
    for bad in [1e-3 + 0.0261, 1e-3 - 0.0261, f64::NAN, f64::INFINITY] {
        let e = bound.check(0.01, &at(bad)).unwrap_err();
        assert!(matches!(e, Error::Integration { .. }), "{e}");
        assert!(e.to_string().contains("left wheel"), "{e}");
    }
}
