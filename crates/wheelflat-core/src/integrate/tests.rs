//! Tests of the Runge-Kutta integrators ([`super`]) on systems with closed-form solutions.

use super::*;

/// Damped oscillator x'' + 2 z w x' + w^2 x = 0, x(0) = 1, x'(0) = 0: closed form.
struct Osc {
    w: f64,
    z: f64,
}
impl OdeSystem for Osc {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = y[1];
        d[1] = -self.w * self.w * y[0] - 2.0 * self.z * self.w * y[1];
    }
}
fn exact(o: &Osc, t: f64) -> f64 {
    let wd = o.w * (1.0 - o.z * o.z).sqrt();
    (-o.z * o.w * t).exp() * ((wd * t).cos() + o.z * o.w / wd * (wd * t).sin())
}

/// Two uncoupled oscillators; `partial` observes the first one only.
struct TwoOsc {
    partial: bool,
}
impl OdeSystem for TwoOsc {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = y[1];
        d[1] = -4.0 * y[0] - 0.2 * y[1];
        d[2] = y[3];
        d[3] = -9.0 * y[2];
    }
    fn observed_components(&self) -> Vec<std::ops::Range<usize>> {
        if self.partial {
            vec![0..1, 1..2]
        } else {
            vec![0..4]
        }
    }
}

/// Dense output on the observed components only: the same bits there as whole-state output,
/// the step's start elsewhere; ranges outside the state are refused.
#[test]
fn dense_output_on_observed_components() {
    let times: Vec<f64> = (1..=97).map(|i| 0.031 * i as f64).collect();
    let opts = Rk45Options {
        rtol: 1e-8,
        atol: vec![1e-10],
        ..Default::default()
    };
    let run = |partial: bool| {
        let mut out = Vec::new();
        rk45(
            &mut TwoOsc { partial },
            0.0,
            &[1.0, 0.0, 0.5, 0.0],
            &times,
            &opts,
            |_, _, _, y| out.push([y[0], y[1], y[2], y[3]]),
            |_, _, _| Ok(()),
        )
        .expect("rk45");
        out
    };
    let (full, part) = (run(false), run(true));
    assert_eq!(full.len(), times.len());
    for (f, p) in full.iter().zip(&part) {
        assert_eq!(f[..2], p[..2]);
    }
    // Unobserved: not interpolated (the initial state).
    let exact3 = |t: f64| 0.5 * (3.0 * t).cos();
    let interpolated = full
        .iter()
        .zip(&times)
        .filter(|(f, &t)| (f[2] - exact3(t)).abs() < 1e-6)
        .count();
    let stale = part
        .iter()
        .zip(&times)
        .filter(|(p, &t)| (p[2] - exact3(t)).abs() > 1e-3)
        .count();
    assert_eq!(interpolated, times.len());
    assert!(stale > times.len() / 2, "{stale}");
    struct Bad;
    impl OdeSystem for Bad {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, _y: &[f64], d: &mut [f64]) {
            d.fill(0.0);
        }
        fn observed_components(&self) -> Vec<std::ops::Range<usize>> {
            vec![1..3]
        }
    }
    let e = rk45(
        &mut Bad,
        0.0,
        &[0.0; 2],
        &[1.0],
        &opts,
        |_, _, _, _| {},
        |_, _, _| Ok(()),
    );
    assert!(matches!(e, Err(Error::InvalidInput { .. })), "{e:?}");
}

#[test]
fn rk4_is_fourth_order() {
    let mut o = Osc { w: 2.0, z: 0.05 };
    let mut errs = vec![];
    for h in [0.04, 0.02, 0.01] {
        let mut x = 0.0;
        rk4(
            &mut o,
            0.0,
            &[1.0, 0.0],
            h,
            &[4.0],
            |_, _, _, y| x = y[0],
            |_, _, _| Ok(()),
        )
        .expect("rk4");
        errs.push((x - exact(&Osc { w: 2.0, z: 0.05 }, 4.0)).abs());
    }
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 4.0).abs() < 0.15, "order {order}, {errs:?}");
    }
}

#[test]
fn rk45_meets_tolerance_and_dense_output_is_accurate() {
    let o0 = Osc { w: 2.0, z: 0.05 };
    let times: Vec<f64> = (1..=200).map(|i| 0.05 * i as f64).collect();
    for tol in [1e-5, 1e-8] {
        let mut o = Osc { w: 2.0, z: 0.05 };
        let opts = Rk45Options {
            rtol: tol,
            atol: vec![tol],
            ..Default::default()
        };
        let mut worst: f64 = 0.0;
        let stats = rk45(
            &mut o,
            0.0,
            &[1.0, 0.0],
            &times,
            &opts,
            |_, _, t, y| worst = worst.max((y[0] - exact(&o0, t)).abs()),
            |_, _, _| Ok(()),
        )
        .expect("rk45");
        // Global error stays within a small multiple of the local tolerance.
        assert!(worst < 20.0 * tol, "tol {tol}: error {worst}, {stats:?}");
        assert!(worst > 1e-3 * tol, "suspiciously exact: {worst}");
    }
}

#[test]
fn rk45_respects_step_ceiling_and_rejects() {
    let mut o = Osc { w: 50.0, z: 0.0 };
    let opts = Rk45Options {
        rtol: 1e-9,
        atol: vec![1e-9],
        max_step: 1e-3,
        first_step: 0.5,
        ..Default::default()
    };
    let s = rk45(
        &mut o,
        0.0,
        &[1.0, 0.0],
        &[0.1],
        &opts,
        |_, _, _, _| {},
        |_, _, _| Ok(()),
    )
    .expect("rk45");
    assert!(s.max_step <= 1e-3 + 1e-15);
    let opts = Rk45Options {
        first_step: 0.5,
        max_step: 1.0,
        ..opts
    };
    let s = rk45(
        &mut o,
        0.0,
        &[1.0, 0.0],
        &[0.1],
        &opts,
        |_, _, _, _| {},
        |_, _, _| Ok(()),
    )
    .expect("rk45");
    assert!(s.rejected_steps > 0);
}

#[test]
fn nan_is_an_error() {
    let mut o = Osc { w: 1.0, z: 0.0 };
    let e = rk4(
        &mut o,
        0.0,
        &[f64::NAN, 0.0],
        0.1,
        &[1.0],
        |_, _, _, _| {},
        |_, _, _| Ok(()),
    );
    assert!(matches!(e, Err(Error::Integration { .. })));
}

/// The error norm's sum: the same bits on the scalar, AVX2 and AVX-512 paths (those the CPU
/// has), equal to a plain loop over eight partial sums taken by index (to rounding of the
/// same operations: exactly), for lengths with and without a partial last block.
#[test]
fn error_sum_same_bits_on_every_instruction_set() {
    let arches = crate::simd::dispatch_arches();
    for n in [1usize, 7, 8, 9, 64, 2276, 2283] {
        let f = |a: f64, i: usize| ((i as f64 * a).sin() + 0.1 * a) * 1e-3;
        let ks: Vec<Vec<f64>> = (1..=6)
            .map(|j| (0..n).map(|i| f(j as f64, i)).collect())
            .collect();
        let y: Vec<f64> = (0..n).map(|i| f(7.0, i)).collect();
        let yn: Vec<f64> = (0..n).map(|i| f(7.5, i)).collect();
        let atol: Vec<f64> = (0..n).map(|i| 1e-9 * (1.0 + (i % 5) as f64)).collect();
        let c = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6];
        let (h, rtol) = (1e-5, 1e-6);
        let k: [&[f64]; 6] = std::array::from_fn(|j| ks[j].as_slice());
        // Reference: lane i % 8 over the whole blocks, the rest into lane 0.
        let whole = n / 8 * 8;
        let mut part = [0.0f64; 8];
        for i in 0..n {
            let mut s = c[0] * k[0][i];
            for j in 1..6 {
                s += c[j] * k[j][i];
            }
            let r = h * s / (atol[i] + rtol * y[i].abs().max(yn[i].abs()));
            part[if i < whole { i % 8 } else { 0 }] += r * r;
        }
        let expect = ((part[0] + part[1]) + (part[2] + part[3]))
            + ((part[4] + part[5]) + (part[6] + part[7]));
        for &arch in &arches {
            let got = arch.dispatch(ErrorSum {
                h,
                c,
                k,
                atol: &atol,
                rtol,
                y: &y,
                yn: &yn,
            });
            assert_eq!(got.to_bits(), expect.to_bits(), "n {n}: {got} vs {expect}");
        }
    }
}

#[test]
fn output_times_must_be_finite_and_non_decreasing_from_t0() {
    let opts = Rk45Options {
        rtol: 1e-6,
        atol: vec![1e-9],
        ..Default::default()
    };
    let bad: [(f64, &[f64], &str); 5] = [
        (f64::INFINITY, &[1.0], "t0"),
        (f64::NAN, &[1.0], "t0"),
        (0.0, &[0.1, 0.05], "output_times[1]"),
        (0.5, &[0.2], "output_times[0]"),
        (0.0, &[0.1, f64::NAN], "output_times[1]"),
    ];
    for (t0, times, name) in bad {
        let mut o = Osc { w: 2.0, z: 0.05 };
        let e = rk4(
            &mut o,
            t0,
            &[1.0, 0.0],
            1e-3,
            times,
            |_, _, _, _| {},
            |_, _, _| Ok(()),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(name), "rk4 {t0} {times:?}: {e}");
        let e = rk45(
            &mut o,
            t0,
            &[1.0, 0.0],
            times,
            &opts,
            |_, _, _, _| {},
            |_, _, _| Ok(()),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(name), "rk45 {t0} {times:?}: {e}");
    }
    // Equal times and a first time at t0 are taken: each is sampled.
    let mut o = Osc { w: 2.0, z: 0.05 };
    let mut seen = vec![];
    rk45(
        &mut o,
        0.0,
        &[1.0, 0.0],
        &[0.0, 0.1, 0.1, 0.3],
        &opts,
        |_, i, t, _| seen.push((i, t)),
        |_, _, _| Ok(()),
    )
    .expect("rk45");
    assert_eq!(seen, vec![(0, 0.0), (1, 0.1), (2, 0.1), (3, 0.3)]);
}
