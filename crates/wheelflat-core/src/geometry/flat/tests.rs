//! Tests of the flat geometry ([`super`]): the irregularity and the gap against closed forms and
//! brute-force minima, and the searches.

use super::search::golden;
use super::*;
use crate::geometry::shape::{circle_inverse, default_rounded_length, fresh_depth};

const R: f64 = 0.5;
const RR: f64 = 0.3;

/// Searches whose bracket reaches the ulps of its ends terminate (they used to alternate
/// between two states forever): the golden search itself, and the two flats where it hung,
/// an intermediate flat 1e-6 longer than its fresh chord and a lateral one on R = 0.46 m.
#[test]
fn golden_search_terminates_at_the_resolution_of_its_bracket() {
    let f = |x: f64| (x - 0.01).powi(2);
    let (v, x) = golden(&f, 0.01 - 1e-15, 0.01 + 3e-15);
    assert!(v <= 1e-29 && (x - 0.01).abs() < 1e-14, "{v} {x}");
    let d = 6.25e-4;
    let near_fresh = WheelFlat::new(
        FlatShape::Intermediate {
            depth: d,
            length: crate::geometry::fresh_length(d, R) * (1.0 + 1e-6),
        },
        R,
        RR,
        false,
    )
    .expect("valid");
    let r = near_fresh.irregularity(0.01);
    assert!(r.is_finite() && r > 0.0, "{r}");
    let lateral = WheelFlat::new(
        FlatShape::Intermediate {
            depth: 2.9175e-3,
            length: 0.1035,
        },
        0.46,
        RR,
        true,
    )
    .expect("valid");
    for k in 0..=24 {
        let s = -0.06 + 0.005 * k as f64;
        lateral.contact_window(s, 1e-4).expect("window");
    }
}

fn fresh() -> WheelFlat {
    WheelFlat::new(
        FlatShape::fresh_from_length(0.05, R).expect("valid"),
        R,
        RR,
        true,
    )
    .expect("valid")
}

#[test]
fn fresh_irregularity_closed_form() {
    let f = fresh();
    let lo = 0.05;
    for k in -80..=80 {
        let s = k as f64 * 0.0004;
        let exact = if s.abs() < lo / 2.0 {
            circle(R, lo / 2.0 - s.abs())
        } else {
            0.0
        };
        let r = f.irregularity(s);
        assert!((r - exact).abs() <= 1e-18, "s = {s}: {r} vs {exact}");
        let small = (lo / 2.0 - s.abs()).max(0.0).powi(2) / (2.0 * R);
        // c_R(x) - x^2 / (2R) grows with |x|: its value at the chord end bounds the difference.
        let bound = circle(R, lo / 2.0) - (lo / 2.0).powi(2) / (2.0 * R);
        assert!((r - small).abs() <= bound);
    }
    assert!((f.irregularity(0.0) - fresh_depth(lo, R)).abs() < 1e-18);
}

#[test]
fn sampled_fresh_matches_analytic() {
    let lo = 0.05;
    let d = fresh_depth(lo, R);
    // The chord ends are samples (k = 200, 2200), so only the concave chord-minus-circle is
    // interpolated.
    let xi: Vec<f64> = (0..=2400)
        .map(|k| -0.03 + 0.06 * k as f64 / 2400.0)
        .collect();
    let z: Vec<f64> = xi
        .iter()
        .map(|&x| if x.abs() < lo / 2.0 { d } else { circle(R, x) })
        .collect();
    let sf = WheelFlat::new(FlatShape::sampled(&xi, &z, R).expect("ok"), R, RR, false).expect("ok");
    let f = fresh();
    for k in -40..=40 {
        let s = k as f64 * 0.0007;
        // Linear interpolation of the chord-minus-circle: error <= h^2 / (8R).
        let tol = (0.06f64 / 2400.0).powi(2) / (8.0 * R) * 1.01 + 1e-18;
        assert!((sf.irregularity(s) - f.irregularity(s)).abs() <= tol);
    }
}

#[test]
fn rounded_is_brute_force_minimum_and_symmetric() {
    let d = 0.000625;
    let shape = FlatShape::Rounded {
        depth: d,
        length: default_rounded_length(d, R),
    };
    let f = WheelFlat::new(shape, R, RR, true).expect("ok");
    for k in -30..=30 {
        let s = k as f64 * 0.0013;
        let brute = (0..=200_000)
            .map(|i| {
                let x = -0.06 + 0.12 * i as f64 / 200_000.0;
                circle(R, x) + f.removed(x - s, 0.0)
            })
            .fold(f64::INFINITY, f64::min);
        let r = f.irregularity(s);
        assert!(
            r <= brute + 1e-15 && brute - r < 1e-12,
            "s={s}: {r} vs {brute}"
        );
        assert!((r - f.irregularity(-s)).abs() < 1e-15);
    }
    // Eq. 7 literally: centre depth L^2 / (2 pi^2 R) = 8 d / pi^2.
    let c0 = f.profile(0.0);
    assert!((c0 - 8.0 * d / std::f64::consts::PI.powi(2)).abs() < 1e-15);
}

#[test]
fn gap_min_zero_and_window_contains_sublevel_set() {
    let f = fresh();
    for &s in &[0.0, 0.01, -0.02, 0.024, 0.03, 0.06] {
        let w = f.contact_window(s, 80e-6).expect("ok");
        let pca = Pca::from_window(&w.scaled(1.3), 101, 61).expect("ok");
        let mut h = vec![0.0; pca.len()];
        f.gap_into(s, &pca, &mut h).expect("ok");
        assert!(h.iter().all(|&v| v >= 0.0));
        let (r, x, eta) = f.first_contact(s);
        assert!(f.gap_at(s, x, eta).abs() < 1e-18, "r={r}");
        // Every element with h < approach lies inside the window.
        for i in 0..pca.nx {
            for j in 0..pca.ny {
                if h[i * pca.ny + j] < 80e-6 {
                    let (x, y) = (pca.x(i), pca.y(j));
                    assert!(x >= w.x_min && x <= w.x_max && y.abs() <= w.y_max);
                }
            }
        }
    }
    // Centred fresh flat: exactly flat over the chord.
    let (_, x, _) = f.first_contact(0.0);
    assert!(x.abs() <= 0.025);
    assert_eq!(f.gap_at(0.0, 0.01, 0.0), 0.0);
    assert_eq!(f.gap_at(0.0, -0.02, 0.005), 0.0);
}

#[test]
fn long_rounded_searches_sections() {
    let d = 0.000625;
    let shape = FlatShape::Rounded {
        depth: d,
        length: 0.1,
    };
    let f = WheelFlat::new(shape, R, RR, true).expect("ok");
    assert!(!f.centre_governs);
    for &s in &[0.0, 0.01, 0.03] {
        let (r, x, eta) = f.first_contact(s);
        let mut brute = f64::INFINITY;
        for i in 0..=400 {
            for j in 0..=200 {
                let xx = -0.06 + 0.12 * i as f64 / 400.0;
                let yy = 0.02 * j as f64 / 200.0;
                let v = circle(R, xx) + f.removed(xx - s, yy) + circle(RR, yy);
                brute = brute.min(v);
            }
        }
        assert!(r <= brute + 1e-12, "{r} {brute}");
        assert!(f.gap_at(s, x, eta) < 1e-15);
    }
}

/// The basin check of the in-loop contact gives the answer of the intervals it replaces
/// (some interval of `{min_y h < level}` clear of the window), on every shape (a rounded
/// flat whose centre does not govern, a two-basin sampled perimeter among them), flat
/// positions across the flat, levels from a graze to a deep contact, and windows inside,
/// across and clear of the sampled range; and both answers occur.
#[test]
fn basin_check_agrees_with_the_sublevel_intervals() {
    let d = 0.625e-3;
    let n = 200;
    let xi: Vec<f64> = (0..n)
        .map(|k| -0.03 + 0.06 * k as f64 / (n - 1) as f64)
        .collect();
    // Two dents 30 mm apart: two basins for a range of positions.
    let removed: Vec<f64> = xi
        .iter()
        .map(|&x| {
            let dent = |c: f64| (0.4e-3 - (x - c).powi(2) / 0.25).max(0.0);
            dent(-0.015) + dent(0.015)
        })
        .collect();
    let flat = |shape: FlatShape, lateral: bool| WheelFlat::new(shape, R, RR, lateral).unwrap();
    let flats = [
        fresh(),
        flat(
            FlatShape::Rounded {
                depth: d,
                length: 0.1,
            },
            true,
        ),
        flat(
            FlatShape::Intermediate {
                depth: d,
                length: 0.1,
            },
            true,
        ),
        flat(
            FlatShape::Cosine {
                depth: d,
                length: 0.06,
            },
            false,
        ),
        flat(FlatShape::Sampled { xi, removed }, false),
    ];
    assert!(!flats[1].centre_governs);
    let (mut yes, mut no) = (0, 0);
    for f in &flats {
        for ks in -12..=12 {
            let s = ks as f64 * 0.0025;
            let r = f.irregularity(s);
            for level in [1e-6, 2e-5, 1e-4, 4e-4] {
                let iv = f.sublevel_intervals(s, level).unwrap();
                for (c, w) in [
                    (0.0, 0.004),
                    (0.01, 0.003),
                    (-0.02, 0.01),
                    (0.05, 0.01),
                    (-0.05, 0.01),
                    (0.0, 0.2),
                    (0.012, 0.0),
                ] {
                    let (lo, hi) = (c - w, c + w);
                    let expect = iv.iter().any(|(a, b)| *b < lo || *a > hi);
                    let got = f.basin_outside_at(s, r, level, (lo, hi)).unwrap();
                    assert_eq!(got, expect, "s {s} level {level} window {lo}..{hi}: {iv:?}");
                    if got {
                        yes += 1;
                    } else {
                        no += 1;
                    }
                }
            }
        }
    }
    assert!(yes > 50 && no > 50, "{yes} {no}");
}

/// At a small approach on the edge of the fresh flat the set `{h < approach}` is a few
/// micrometres wide, narrower than the sublevel samples: the contact window still holds it,
/// about the first contact point, instead of spanning the whole range (where a 50 x 50 PCA
/// cannot resolve the contact). Checked against the set found by dense sampling.
#[test]
fn contact_window_resolves_a_set_narrower_than_the_samples() {
    let f = fresh();
    for (s, approach) in [
        (0.005, 7.5e-8),
        (0.005, 3e-7),
        (0.01, 5e-8),
        (-0.005, 7.5e-8),
    ] {
        let (r, x0, _) = f.first_contact(s);
        let w = f.contact_window(s, approach).unwrap();
        // The set, sampled every 10 nm over +-1 mm about the first contact point.
        let below: Vec<f64> = (-100_000..=100_000)
            .map(|k| x0 + k as f64 * 1e-8)
            .filter(|&x| f.gap_at(s, x, 0.0) < approach)
            .collect();
        assert!(
            !below.is_empty(),
            "s {s}: the first contact point is in the set"
        );
        let (lo, hi) = (below[0], below[below.len() - 1]);
        assert!(
            lo > x0 - 1e-3 + 1e-8 && hi < x0 + 1e-3 - 1e-8,
            "s {s}: set within the scan"
        );
        assert!(
            w.x_min <= lo && w.x_max >= hi,
            "s {s}: {w:?} holds {lo}..{hi}"
        );
        // Tight: wider than the set by at most a bisection tolerance at each end.
        assert!(
            lo - w.x_min < 2e-8 && w.x_max - hi < 2e-8,
            "s {s} r {r}: {w:?} vs {lo}..{hi}"
        );
    }
}

/// The ground-by-rail law: the removal at `eta` is the centre section's minus the rail head's
/// drop, cut at zero; the gap is `c_R(x) + max(Delta_0, c_Rr(y)) - r(s)` with `r(s)` that of
/// the uniform flat (the centre section is the lowest), and a sampled perimeter takes it too.
#[test]
fn ground_by_rail_law() {
    let shape = FlatShape::fresh_from_length(0.05, R).expect("valid");
    let ground = WheelFlat::with_law(shape.clone(), R, RR, LateralLaw::GroundByRail).expect("ok");
    let uniform = WheelFlat::with_law(shape, R, RR, LateralLaw::Uniform).expect("ok");
    assert_eq!(ground.law(), LateralLaw::GroundByRail);
    assert!(ground.lateral());
    let d = ground.depth();
    for k in 0..40 {
        let u = -0.03 + 0.0015 * k as f64;
        for eta in [0.0, 0.004, -0.011, 0.019, 0.025] {
            let want = (uniform.removed(u, 0.0) - circle(RR, eta)).max(0.0);
            assert_eq!(ground.removed(u, eta), want);
        }
    }
    // Laterally it reaches as far as the scaled flat: where the rail has dropped by d.
    assert!((ground.lateral_half_width() - circle_inverse(RR, d)).abs() < 1e-15);
    for k in 0..25 {
        let s = -0.03 + 0.0025 * k as f64;
        assert_eq!(ground.irregularity(s), uniform.irregularity(s));
        let (r, x0, y0) = ground.first_contact(s);
        assert_eq!(y0, 0.0);
        for (x, y) in [
            (x0, 0.0),
            (x0 + 1e-3, 0.003),
            (-0.004, -0.008),
            (0.01, 0.017),
        ] {
            let want = circle(R, x) + uniform.removed(x - s, 0.0).max(circle(RR, y)) - r;
            assert!((ground.gap_at(s, x, y) - want.max(0.0)).abs() < 1e-18);
        }
    }
    // A lateral section's lowest point: brute force over x on 0.5 um steps. The minimum sits in
    // the V of the flat's edge, where the slopes are below 0.06, so the samples overshoot it by
    // less than 0.06 x 0.25 um = 1.5e-8 m.
    for (s, eta) in [(0.004, 0.01), (-0.012, 0.016), (0.02, 0.005)] {
        let (v, _) = ground.section_irregularity(s, eta);
        let brute = (0..=200_000)
            .map(|k| -0.05 + 1e-7 * k as f64 * 5.0)
            .map(|x| circle(R, x) + ground.removed(x - s, eta))
            .fold(f64::INFINITY, f64::min);
        assert!(
            v <= brute + 1e-12 && v > brute - 1.5e-8,
            "{s} {eta}: {v} {brute}"
        );
    }
    let xi = [-0.02, -0.01, 0.0, 0.01, 0.02];
    let z: Vec<f64> = xi
        .iter()
        .map(|&x| circle(R, x) + if x == 0.0 { 3e-4 } else { 0.0 })
        .collect();
    let sampled = FlatShape::sampled(&xi, &z, R).expect("valid");
    let p = WheelFlat::with_law(sampled.clone(), R, RR, LateralLaw::GroundByRail).expect("ok");
    let at = |eta: f64| p.removed(0.0, eta);
    assert_eq!(at(0.0), 3e-4);
    assert!((at(0.01) - (3e-4 - circle(RR, 0.01))).abs() < 1e-18);
    assert_eq!(at(0.02), 0.0);
    let e = WheelFlat::with_law(sampled, R, RR, LateralLaw::ScaledDepth).unwrap_err();
    assert!(e.to_string().contains("sampled perimeter"), "{e}");
    assert_eq!(
        LateralLaw::from_name("ground").expect("ok"),
        LateralLaw::GroundByRail
    );
    assert!(LateralLaw::from_name("crowned").is_err());
}

/// The lateral laws by name, both ways; a window scaled about its own centre; a PCA of at
/// least two elements each way, on the window's edges.
#[test]
fn laws_windows_and_pcas_keep_their_definitions() {
    for law in [
        LateralLaw::Uniform,
        LateralLaw::ScaledDepth,
        LateralLaw::GroundByRail,
    ] {
        assert_eq!(
            LateralLaw::from_name(law.name()).expect("its own name"),
            law
        );
    }
    assert_eq!(
        [
            LateralLaw::Uniform.name(),
            LateralLaw::ScaledDepth.name(),
            LateralLaw::GroundByRail.name()
        ],
        ["uniform", "scaled", "ground"]
    );
    assert!(LateralLaw::from_name("sideways").is_err());
    // A window off the origin, scaled by 3 about (2, -1).
    let w = Window {
        x_min: 1.0,
        x_max: 3.0,
        y_min: -1.5,
        y_max: -0.5,
    };
    let s = w.scaled(3.0);
    assert_eq!((s.x_min, s.x_max, s.y_min, s.y_max), (-1.0, 5.0, -2.5, 0.5));
    let u = w.union(&Window {
        x_min: 2.0,
        x_max: 4.0,
        y_min: -3.0,
        y_max: -1.0,
    });
    assert_eq!((u.x_min, u.x_max, u.y_min, u.y_max), (1.0, 4.0, -3.0, -0.5));
    let p = Pca::from_window(&w, 2, 2).expect("2 x 2");
    assert_eq!((p.dx, p.dy, p.x0, p.y0), (1.0, 0.5, 2.0, -1.0));
    for (nx, ny, name) in [(1, 2, "nx"), (2, 1, "ny"), (0, 5, "nx")] {
        let e = Pca::from_window(&w, nx, ny).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("at least 2"), "{e}");
    }
}

/// Element centres on a PCA off the origin, its outer edges and its size.
#[test]
fn a_pca_places_its_elements_and_edges() {
    let p = Pca {
        nx: 4,
        ny: 3,
        dx: 0.5,
        dy: 2.0,
        x0: 10.0,
        y0: -4.0,
    };
    let xs: Vec<f64> = (0..4).map(|i| p.x(i)).collect();
    let ys: Vec<f64> = (0..3).map(|j| p.y(j)).collect();
    assert_eq!(xs, [9.25, 9.75, 10.25, 10.75]);
    assert_eq!(ys, [-6.0, -4.0, -2.0]);
    let w = p.window();
    assert_eq!(
        (w.x_min, w.x_max, w.y_min, w.y_max),
        (9.0, 11.0, -7.0, -1.0)
    );
    assert_eq!((p.len(), p.is_empty()), (12, false));
    assert!(Pca { nx: 0, ..p }.is_empty());
    // From its own window: the same PCA.
    let q = Pca::from_window(&w, 4, 3).expect("valid");
    assert_eq!((q.dx, q.dy, q.x0, q.y0), (0.5, 2.0, 10.0, -4.0));
}

/// What `with_law` refuses, and what a flat reports of itself.
#[test]
fn with_law_refuses_laws_a_shape_cannot_take() {
    use crate::geometry::surface::SurfaceGrid;
    use std::sync::Arc;

    let xi = [-0.02, -0.01, 0.0, 0.01, 0.02];
    let eta = [-0.01, 0.0, 0.01];
    let removal: Vec<f64> = xi
        .iter()
        .flat_map(|&x| {
            eta.iter()
                .map(move |&y| 1e-4 * (1.0 - (x / 0.02_f64).powi(2)) * (1.0 - y * y / 1e-4))
        })
        .collect();
    let grid = Arc::new(SurfaceGrid::new(&xi, &eta, &removal, R, RR).expect("surface"));
    let surface = FlatShape::Surface(grid);
    let ok = WheelFlat::with_law(surface.clone(), R, RR, LateralLaw::Uniform).expect("uniform");
    assert_eq!(
        (ok.rail_radius(), ok.lateral(), ok.law()),
        (RR, false, LateralLaw::Uniform)
    );
    for law in [LateralLaw::ScaledDepth, LateralLaw::GroundByRail] {
        let e = WheelFlat::with_law(surface.clone(), R, RR, law)
            .unwrap_err()
            .to_string();
        assert!(e.contains("\"uniform\" for a sampled surface"), "{e}");
    }
    let e = WheelFlat::with_law(surface, R, 0.25, LateralLaw::Uniform)
        .unwrap_err()
        .to_string();
    assert!(e.contains("rail_radius") && e.contains("0.3 m"), "{e}");
    // A sampled perimeter: uniform or ground, not scaled.
    let c = |x: f64| R - (R * R - x * x).sqrt();
    let sampled =
        FlatShape::sampled(&[-0.02, 0.0, 0.02], &[c(0.02), 2e-4, c(0.02)], R).expect("perimeter");
    let e = WheelFlat::with_law(sampled.clone(), R, RR, LateralLaw::ScaledDepth).unwrap_err();
    assert!(e.to_string().contains("sampled perimeter"), "{e}");
    let g = WheelFlat::with_law(sampled, R, RR, LateralLaw::GroundByRail).expect("ground");
    assert!(g.lateral() && g.law() == LateralLaw::GroundByRail);
    // The analytic flats: the scaled law is lateral, the uniform one not.
    let fresh = FlatShape::fresh_from_length(0.05, R).expect("fresh");
    assert!(WheelFlat::new(fresh.clone(), R, RR, true)
        .expect("scaled")
        .lateral());
    assert!(!WheelFlat::new(fresh, R, RR, false)
        .expect("uniform")
        .lateral());
}

/// The centre section governs a depth-scaled rounded flat while its removal falls no faster
/// than the rail rises: `L^2 <= 2 pi^2 R d` (L = 78.54 mm for d = 0.625 mm on R = 0.5 m).
#[test]
fn the_centre_governs_a_scaled_rounded_flat_up_to_its_critical_length() {
    let d = 6.25e-4;
    let critical = std::f64::consts::PI * (2.0 * R * d).sqrt();
    for (length, governs) in [(0.999 * critical, true), (1.001 * critical, false)] {
        for shape in [
            FlatShape::Rounded { depth: d, length },
            FlatShape::Intermediate { depth: d, length },
        ] {
            let scaled = WheelFlat::new(shape.clone(), R, RR, true).expect("valid");
            assert_eq!(scaled.centre_governs, governs, "{shape:?}");
            // Without the lateral law the centre section always governs.
            assert!(
                WheelFlat::new(shape, R, RR, false)
                    .expect("valid")
                    .centre_governs
            );
        }
    }
}

/// A sampled perimeter's length spans the samples around its removed material (the first and
/// last removal > 0, and one sample beyond each), as twice the farther of the two from the
/// centre; past half of it the irregularity is zero.
#[test]
fn a_sampled_flats_length_spans_its_removed_material() {
    let c = |x: f64| crate::geometry::shape::circle(R, x);
    let xi = [-0.03, -0.02, -0.01, 0.0, 0.01, 0.02, 0.03];
    let flat_of = |removal: [f64; 7]| {
        let z: Vec<f64> = xi.iter().zip(removal).map(|(&x, r)| c(x) + r).collect();
        let shape = FlatShape::sampled(&xi, &z, R).expect("perimeter");
        WheelFlat::new(shape, R, RR, false).expect("flat")
    };
    // Removal on the middle three samples: from -0.02 to 0.02.
    let middle = flat_of([0.0, 0.0, 1e-4, 2e-4, 1e-4, 0.0, 0.0]);
    assert!(
        (middle.length() - 0.04).abs() < 1e-15,
        "{}",
        middle.length()
    );
    // Off centre, from -0.03 to 0.01: the farther edge, 0.03, sets it.
    let early = flat_of([0.0, 1e-4, 2e-4, 1e-4, 0.0, 0.0, 0.0]);
    assert!((early.length() - 0.06).abs() < 1e-15, "{}", early.length());
    // Removal up to the last sample: the grid's end.
    let late = flat_of([0.0, 0.0, 0.0, 0.0, 1e-4, 2e-4, 1e-4]);
    assert!((late.length() - 0.06).abs() < 1e-15, "{}", late.length());
    for f in [&middle, &early, &late] {
        let h = 0.5 * f.length();
        for k in 0..20 {
            let s = h + 1e-3 * k as f64;
            assert_eq!(f.irregularity(s), 0.0, "at {s}");
            assert_eq!(f.irregularity(-s), 0.0, "at {}", -s);
        }
    }
    assert!(middle.irregularity(0.0) > 1e-4);
    // Heights from the textbook circle R - sqrt(R^2 - x^2) differ from the package's by
    // round-off: the same length.
    let z: Vec<f64> = xi
        .iter()
        .zip([0.0, 0.0, 1e-4, 2e-4, 1e-4, 0.0, 0.0])
        .map(|(&x, r)| R - (R * R - x * x).sqrt() + r)
        .collect();
    let shape = FlatShape::sampled(&xi, &z, R).expect("perimeter");
    let textbook = WheelFlat::new(shape, R, RR, false).expect("flat");
    assert!(
        (textbook.length() - 0.04).abs() < 1e-15,
        "{}",
        textbook.length()
    );
}

/// A depth-scaled section beyond the rail head's edge has no flat (depth `-Rr`, below zero);
/// a sampled surface's removal is its own interpolant, at every `(u, eta)`.
#[test]
fn depths_beyond_the_rail_edge_and_a_surfaces_own_removal() {
    let fresh = FlatShape::fresh_from_length(0.05, R).expect("fresh");
    let scaled = WheelFlat::new(fresh.clone(), R, RR, true).expect("scaled");
    assert_eq!(scaled.depth_at(RR), -RR);
    assert_eq!(scaled.depth_at(-1.5 * RR), -RR);
    assert!(scaled.depth_at(0.0) == scaled.depth());
    let uniform = WheelFlat::new(fresh, R, RR, false).expect("uniform");
    assert_eq!(uniform.depth_at(2.0 * RR), uniform.depth());

    let grid = tilted_surface();
    let flat =
        WheelFlat::with_law(FlatShape::Surface(grid.clone()), R, RR, LateralLaw::Uniform).unwrap();
    for &(u, e) in &[(0.0, 0.0), (-0.01, 0.01), (0.013, -0.004), (0.005, 0.007)] {
        assert_eq!(flat.removed(u, e), grid.eval(u, e), "at {u}, {e}");
    }
    // Not the same on both sides across the tread: its own lateral variation, no law's.
    assert!(flat.removed(0.0, 0.01) > 1.1 * flat.removed(0.0, -0.01));
}

/// A sampled perimeter ground by the rail: each lateral section's lowest point against brute
/// force over x on 0.5 um steps (within the overshoot of the samples, as for the analytic flat
/// above), flat positions on both sides and off the flat, where the wheel is round.
#[test]
fn a_ground_sampled_perimeters_sections_against_brute_force() {
    let xi = [-0.024, -0.012, -0.004, 0.0, 0.006, 0.015, 0.026];
    let extra = [0.0, 1.5e-4, 3.2e-4, 4.0e-4, 2.9e-4, 1.1e-4, 0.0];
    let z: Vec<f64> = xi
        .iter()
        .zip(extra)
        .map(|(&x, e)| circle(R, x) + e)
        .collect();
    let shape = FlatShape::sampled(&xi, &z, R).expect("perimeter");
    let flat = WheelFlat::with_law(shape, R, RR, LateralLaw::GroundByRail).expect("ground");
    for (s, eta) in [
        (0.0, 0.004),
        (0.007, 0.009),
        (-0.013, 0.002),
        (0.02, 0.012),
        (-0.021, -0.006),
        (0.03, 0.003),
        (-0.03, 0.003),
    ] {
        let (v, x) = flat.section_irregularity(s, eta);
        let f = |x: f64| circle(R, x) + flat.removed(x - s, eta);
        let brute = (0..=200_000)
            .map(|k| -0.05 + 5e-7 * k as f64)
            .map(f)
            .fold(f64::INFINITY, f64::min);
        assert!(
            v <= brute + 1e-12 && v > brute - 1.5e-8,
            "{s} {eta}: {v} {brute}"
        );
        // The minimiser is where the value is.
        assert!(
            (f(x) - v).abs() < 1e-15,
            "{s} {eta}: f({x}) = {} != {v}",
            f(x)
        );
    }
    // Off the flat altogether the wheel is round: its lowest point, at x = 0.
    assert_eq!(flat.section_irregularity(0.06, 0.004), (0.0, 0.0));
    assert_eq!(flat.section_irregularity(-0.06, 0.004), (0.0, 0.0));
}

/// The gap of a sampled perimeter (uniform and ground by the rail) and of a sampled surface:
/// `c_R(x) + Delta(x - s, y) + c_Rr(y) - r(s)` (with the ground law `c_R + max(Delta_0, c_Rr)`),
/// at points on and off the flat, and on a PCA's elements.
#[test]
fn sampled_flats_gaps_are_their_removal_on_the_two_circles() {
    let xi = [-0.02, -0.01, 0.0, 0.01, 0.02];
    let z: Vec<f64> = xi
        .iter()
        .zip([0.0, 2e-4, 3e-4, 1e-4, 0.0])
        .map(|(&x, e)| circle(R, x) + e)
        .collect();
    let shape = FlatShape::sampled(&xi, &z, R).expect("perimeter");
    let grid = tilted_surface();
    let flats = [
        WheelFlat::with_law(shape.clone(), R, RR, LateralLaw::Uniform).unwrap(),
        WheelFlat::with_law(shape, R, RR, LateralLaw::GroundByRail).unwrap(),
        WheelFlat::with_law(FlatShape::Surface(grid), R, RR, LateralLaw::Uniform).unwrap(),
    ];
    let s = 0.004;
    for flat in &flats {
        let r = flat.irregularity(s);
        assert!(r > 0.0);
        for (x, y) in [
            (0.0, 0.0),
            (0.003, 0.002),
            (-0.011, -0.004),
            (0.02, 0.006),
            (0.05, 0.0),
        ] {
            let d = flat.removed(x - s, y);
            let want = if flat.law() == LateralLaw::GroundByRail {
                // The centre section's removal against the crown: c_R + max(Delta_0, c_Rr).
                circle(R, x) + flat.removed(x - s, 0.0).max(circle(RR, y))
            } else {
                circle(R, x) + d + circle(RR, y)
            };
            let got = flat.gap_at(s, x, y);
            assert!(
                (got - (want - r).max(0.0)).abs() < 1e-18,
                "{:?} {x} {y}",
                flat.law()
            );
        }
        let pca = Pca::from_window(
            &Window {
                x_min: -0.012,
                x_max: 0.012,
                y_min: -0.008,
                y_max: 0.008,
            },
            12,
            8,
        )
        .unwrap();
        let mut out = vec![0.0; pca.len()];
        assert_eq!(flat.gap_into(s, &pca, &mut out).unwrap(), r);
        for i in 0..pca.nx {
            for j in 0..pca.ny {
                let want = flat.gap_at(s, pca.x(i), pca.y(j));
                assert!((out[i * pca.ny + j] - want).abs() < 1e-15, "{i} {j}");
            }
        }
    }
}

/// The contact window of flats whose centre section does not govern (a depth-scaled rounded
/// flat past its critical length, a sampled surface) holds the brute-force sublevel set
/// `{h < approach}` of a fine grid and is not much larger; the set's bounds refuse what they
/// cannot size, and the gap's arguments are checked.
#[test]
fn contact_windows_hold_the_brute_force_sublevel_set() {
    use crate::geometry::surface::SurfaceGrid;
    use std::sync::Arc;

    let d = 6.25e-4;
    let length = 1.2 * std::f64::consts::PI * (2.0 * R * d).sqrt();
    let rounded = WheelFlat::new(FlatShape::Rounded { depth: d, length }, R, RR, true).unwrap();
    assert!(!rounded.centre_governs);
    let xi: Vec<f64> = (0..41).map(|k| -0.04 + 0.002 * k as f64).collect();
    let eta: Vec<f64> = (0..21).map(|k| -0.02 + 0.002 * k as f64).collect();
    let removal: Vec<f64> = xi
        .iter()
        .flat_map(|&x| {
            eta.iter().map(move |&y| {
                (2e-4 * (1.0 - (x / 0.03).powi(2)) - 0.1 * (y - 0.004).powi(2)).max(0.0)
            })
        })
        .collect();
    let grid = Arc::new(SurfaceGrid::new(&xi, &eta, &removal, R, RR).unwrap());
    let surface =
        WheelFlat::with_law(FlatShape::Surface(grid), R, RR, LateralLaw::Uniform).unwrap();
    for (flat, s, approach) in [
        (&rounded, 0.012, 4e-5),
        (&rounded, -0.03, 2e-5),
        (&surface, 0.01, 3e-5),
    ] {
        let w = flat.contact_window(s, approach).unwrap();
        let (mut lo_x, mut hi_x, mut lo_y, mut hi_y) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        let fine = Pca::from_window(
            &Window {
                x_min: -0.04,
                x_max: 0.04,
                y_min: -0.02,
                y_max: 0.02,
            },
            800,
            400,
        )
        .unwrap();
        let mut h = vec![0.0; fine.len()];
        flat.gap_into(s, &fine, &mut h).unwrap();
        for i in 0..fine.nx {
            for j in 0..fine.ny {
                if h[i * fine.ny + j] < approach {
                    let (x, y) = (fine.x(i), fine.y(j));
                    (lo_x, hi_x) = (lo_x.min(x), hi_x.max(x));
                    (lo_y, hi_y) = (lo_y.min(y), hi_y.max(y));
                }
            }
        }
        assert!(lo_x < hi_x, "a set at {s}");
        let tol = 2e-4; // two steps of the brute-force grid
        assert!(
            w.x_min <= lo_x + tol && w.x_max >= hi_x - tol,
            "{s}: {w:?} vs x {lo_x} {hi_x}"
        );
        assert!(
            w.y_min <= lo_y + tol && w.y_max >= hi_y - tol,
            "{s}: {w:?} vs y {lo_y} {hi_y}"
        );
        let (wx, wy) = (w.x_max - w.x_min, w.y_max - w.y_min);
        assert!(
            wx <= 1.1 * (hi_x - lo_x) + 2.0 * tol,
            "{s}: x {wx} vs {}",
            hi_x - lo_x
        );
        assert!(
            wy <= 1.1 * (hi_y - lo_y) + 2.0 * tol,
            "{s}: y {wy} vs {}",
            hi_y - lo_y
        );
    }
    // An approach comparable with the radii cannot be sized; a finite one can.
    assert!(rounded.contact_window(0.0, 6e-3).is_err());
    assert!(rounded.contact_window(0.0, 1e-4).is_ok());
    assert!(rounded.contact_window(f64::NAN, 1e-4).is_err());
    // The gap's arguments: a finite position, an output of the PCA's length.
    let pca = Pca::from_window(&rounded.contact_window(0.0, 1e-4).unwrap(), 8, 6).unwrap();
    assert!(rounded
        .gap_into(f64::NAN, &pca, &mut vec![0.0; 48])
        .is_err());
    assert!(rounded.gap_into(0.0, &pca, &mut vec![0.0; 47]).is_err());
    assert!(rounded.gap_into(0.0, &pca, &mut vec![0.0; 48]).is_ok());
}

/// A sampled surface of 5 x 3 samples over 40 x 20 mm, a parabola along the arc tilted across
/// the tread (more removed at +eta), 0.1 mm deep at the centre.
fn tilted_surface() -> std::sync::Arc<crate::geometry::surface::SurfaceGrid> {
    let xi = [-0.02, -0.01, 0.0, 0.01, 0.02];
    let eta = [-0.01, 0.0, 0.01];
    let f = |x: f64, y: f64| 1e-4 * (1.0 - (x / 0.02).powi(2)) * (1.0 + 20.0 * y);
    let removal: Vec<f64> = xi
        .iter()
        .flat_map(|&x| eta.iter().map(move |&y| f(x, y)))
        .collect();
    let grid = crate::geometry::surface::SurfaceGrid::new(&xi, &eta, &removal, R, RR);
    std::sync::Arc::new(grid.expect("surface"))
}
