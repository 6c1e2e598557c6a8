//! Criterion benchmarks of the coupled vehicle-track model: one right-hand side evaluation and
//! one full 50 km/h Case A fresh-flat run (Hertz, RK45, rail modes to 5 kHz).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::sync::Arc;
use wheelflat_core::integrate::OdeSystem;
use wheelflat_core::model::contact::{combined_modulus, hertz_constant};
use wheelflat_core::model::{setup, simulate, ContactLaw, Hertz, RunSettings, SampledIrregularity};
use wheelflat_core::track::{TrackModel, TrackParams};
use wheelflat_core::vehicle::VehicleParams;

fn inputs() -> (Arc<TrackModel>, Arc<dyn ContactLaw>, SampledIrregularity) {
    let track = Arc::new(TrackModel::new(&TrackParams::case_a()).expect("track"));
    let es = combined_modulus(210e9, 0.3, 210e9, 0.3).expect("E*");
    let law: Arc<dyn ContactLaw> =
        Arc::new(Hertz::new(hertz_constant(0.5, 0.3, es).expect("K_H")).expect("law"));
    let (lo, r) = (0.05, 0.5);
    let s: Vec<f64> = (0..2001)
        .map(|i| -0.5 * lo + lo * i as f64 / 2000.0)
        .collect();
    let z: Vec<f64> = s
        .iter()
        .map(|x| (0.5 * lo - x.abs()).max(0.0).powi(2) / (2.0 * r))
        .collect();
    (track, law, SampledIrregularity::new(s, z, r).expect("flat"))
}

fn bench(c: &mut Criterion) {
    let (track, law, flat) = inputs();
    let veh = VehicleParams::default().build().expect("vehicle");
    let st = RunSettings::default();
    let (mut model, y0, _) = setup(
        track.clone(),
        veh.clone(),
        law.clone(),
        Some(flat.clone()),
        &st,
    )
    .expect("setup");
    let mut dy = vec![0.0; y0.len()];
    c.bench_function("dynamics/rhs_case_a_5khz", |b| {
        b.iter(|| model.rhs(black_box(0.001), black_box(&y0), &mut dy))
    });
    let mut g = c.benchmark_group("dynamics/run");
    g.sample_size(10);
    g.bench_function("case_a_fresh_flat_50kmh_hertz_rk45", |b| {
        b.iter(|| {
            simulate(
                track.clone(),
                veh.clone(),
                law.clone(),
                Some(flat.clone()),
                &st,
            )
            .expect("run")
            .peak_force
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
