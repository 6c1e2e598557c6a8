//! The coupled model's right-hand side assembled from its kernels: the fused path for linear
//! supports against the point-by-point one, and the same bits on every instruction set.

use super::*;
use crate::model::contact::{combined_modulus, hertz_constant, Hertz};
use crate::track::TrackParams;
use crate::vehicle::VehicleParams;

fn model(params: &TrackParams) -> CoupledModel {
    let track = Arc::new(TrackModel::new(params).expect("track"));
    let es = combined_modulus(210e9, 0.3, 210e9, 0.3).expect("E*");
    let law: Arc<dyn ContactLaw> =
        Arc::new(Hertz::new(hertz_constant(0.5, 0.3, es).expect("kh")).expect("law"));
    let veh = VehicleParams::default().build().expect("veh");
    let x0 = 0.5 * params.length() + 0.1;
    CoupledModel::new(track, veh, law, None, 0, x0, 10.0, x0 + 0.2).expect("model")
}

/// The fused linear right-hand side equals the point-by-point one on an arbitrary state; with
/// more modes than twice the bays (every aliasing branch of the fold) and fewer modes than
/// bays, with the ballast products split by the modes' parity (an odd number of ballast
/// points, rigid sleepers) and without (a single ballast point), in modal and in pair
/// coordinates.
#[test]
fn fused_supports_equal_pointwise() {
    let mut short = TrackParams::case_a();
    short.n_bays = 8;
    let mut coarse = TrackParams::case_b();
    coarse.rail_max_frequency = 300.0;
    // 23 sleepers: full vectors of sleepers and a gathered last block at every width.
    let mut odd = TrackParams::case_a();
    odd.n_bays = 23;
    let mut seven = TrackParams::case_a();
    seven.ballast_points = 7;
    let mut rigid = TrackParams::case_b();
    rigid.sleeper.model = crate::track::SleeperModel::Rigid;
    let mut single = TrackParams::case_a();
    single.ballast_points = 1;
    single.sleeper.static_correction = false;
    let cases = [
        (TrackParams::case_a(), true),
        (short, true),
        (coarse, true),
        (odd, true),
        (seven, true),
        (rigid, true),
        (single, false),
    ];
    for (p, split) in cases {
        let mut m = model(&p);
        assert_eq!(m.mirror.is_some(), split, "split ballast products");
        let n = m.dim();
        // Deterministic pseudo-random state scaled like a loaded track.
        let mut seed = 12345u64;
        let y: Vec<f64> = (0..n)
            .map(|_| {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e-3
            })
            .collect();
        // Pair coordinates wherever the ballast products split (not on one point).
        assert_eq!(m.sleeper_pairs(), split, "pair coordinates");
        let pairs = m.sleeper_pairs;
        let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        m.sleeper_pairs = false;
        m.rhs(0.001, &y, &mut a);
        m.linear_supports = false;
        m.rhs(0.001, &y, &mut b);
        let scale = b.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let close = |x: &[f64], tol: f64, what: &str| {
            for i in 0..n {
                let (xi, bi) = (x[i], b[i]);
                assert!((xi - bi).abs() <= tol * scale, "{what}, {i}: {xi} {bi}");
            }
        };
        close(&a, 1e-11, "fused");
        // The same state in pair coordinates: the same derivative after the change back.
        let mut yp = y.clone();
        m.sleepers_to_pairs(&mut yp);
        m.linear_supports = true;
        m.sleeper_pairs = pairs;
        m.rhs(0.001, &yp, &mut c);
        m.sleepers_to_modal(&mut c);
        // The round trip through the pairs multiplies rounding by the transform's
        // conditioning: |T| |M| |T^-1| |y| <= kappa(T) |A| |y|, summed over rows of 2 n_p
        // terms in three products (n_p pairs of a parity). The bound, not a chosen number.
        if let Some(bl) = m.track.pair_blocks().filter(|_| pairs) {
            let ymax = y.iter().fold(0.0f64, |s, v| s.max(v.abs()));
            let terms = 3.0 * 2.0 * bl.len() as f64;
            let tol = terms * f64::EPSILON * bl.rounding_gain() * ymax / scale;
            assert!(
                tol < 1e-6,
                "pair transform conditioning {:.3e}",
                bl.condition()
            );
            close(&c, tol, "pairs");
        }
    }
}

/// The right-hand side has the same bits on every instruction set the dispatch can pick
/// (scalar, AVX2, AVX-512, as far as this CPU has them), on sleeper counts that exercise
/// every tile width and the gathered last block.
#[test]
fn rhs_same_bits_on_every_instruction_set() {
    let arches = crate::simd::dispatch_arches();
    let mut odd = TrackParams::case_a();
    odd.n_bays = 23;
    let mut short = TrackParams::case_a();
    short.n_bays = 5;
    for p in [TrackParams::case_a(), odd, short] {
        let mut m = model(&p);
        let n = m.dim();
        let y: Vec<f64> = (0..n)
            .map(|i| (((i * 7919) % 1009) as f64 / 1009.0 - 0.5) * 1e-3)
            .collect();
        let mut reference: Option<Vec<f64>> = None;
        for &arch in &arches {
            m.arch = arch;
            let mut d = vec![0.0; n];
            m.rhs(0.0013, &y, &mut d);
            match &reference {
                None => reference = Some(d),
                Some(r) => {
                    for i in 0..n {
                        assert_eq!(d[i].to_bits(), r[i].to_bits(), "{arch:?}, component {i}");
                    }
                }
            }
        }
    }
}
