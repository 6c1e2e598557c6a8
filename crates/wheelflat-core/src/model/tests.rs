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
        speed: 50.0 / 3.6,
        ..Default::default()
    };
    let r = simulate(track, veh, hertz(), Some(fresh_flat(0.05, 0.5, 2001)), &st).expect("run");
    assert!(!r.lost_contact.is_empty(), "no loss of contact");
    assert!(r.peak_force > 150e3, "peak {}", r.peak_force);
    // The other wheel never loses contact.
    assert!(r.lost_contact.iter().all(|(w, _, _)| *w == 0));
}

#[test]
fn dbg_print() {
    let track = Arc::new(TrackModel::new(&TrackParams::case_a()).expect("track"));
    let veh = VehicleParams::default().build().expect("veh");
    for v in [10.0, 30.0, 50.0, 100.0] {
        let st = RunSettings {
            speed: v / 3.6,
            ..Default::default()
        };
        let t0 = std::time::Instant::now();
        let r = simulate(
            track.clone(),
            veh.clone(),
            hertz(),
            Some(fresh_flat(0.05, 0.5, 2001)),
            &st,
        )
        .expect("run");
        let fmin = r.contact_force[0].iter().cloned().fold(f64::MAX, f64::min);
        let rmax = r.irregularity.iter().cloned().fold(0.0, f64::max);
        eprintln!("v {v} peak {} min {fmin} rmax {rmax} lost {:?} stats {:?} modes {:?} static {:?} {:?} {:?}  {:?}", r.peak_force, r.lost_contact, r.stats, r.n_modes, r.static_force, r.static_rail_displacement, r.static_wheel_displacement, t0.elapsed());
    }
}
