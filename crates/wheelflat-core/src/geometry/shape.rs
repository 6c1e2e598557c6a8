//! Flat shapes: the material removed from the round wheel, `Delta(u) >= 0`, at arc offset `u` from
//! the flat centre (paper, eqs. 5-7; physics reference, section 3).
//!
//! The perimeter height of the paper is `z(u) = c_R(u) + Delta(u)`, with `c_R(u) = R - sqrt(R^2 -
//! u^2)` the round wheel. Shapes:
//!
//! - fresh (eqs. 5, 6): `Delta = d - c_R(u)` on the chord `|u| < Lo/2`, `Lo = sqrt(8 R d - 4 d^2)`
//!   (so `Delta(+-Lo/2) = 0` exactly);
//! - rounded (eq. 7, literally): `Delta = L^2 / (4 pi^2 R) (1 + cos(2 pi u / L))` on `|u| <= L/2`,
//!   default `L = 4 sqrt(R d)`. Taken literally it removes `L^2 / (2 pi^2 R)` at the centre
//!   (`8 d / pi^2` for the default length), not `d`;
//! - intermediate: the mean of the fresh and rounded perimeters (paper, section 5);
//! - cosine: the "1 - cos" flat of the literature, `Delta = d/2 (1 + cos(2 pi u / L))`, depth `d`;
//! - sampled: a user's perimeter `z(xi)` at increasing `xi`, linear between samples, round outside.
//!
//! Lateral sections (paper, section 3): the flat took the shape of the crowned rail head, so the
//! section at lateral offset `eta` has depth `d(eta) = d0 - c_Rr(eta)`; a fresh section has its own
//! chord from eq. 5, rounded and cosine sections keep the length-to-depth law of the default rounded
//! flat, `L(eta) = L sqrt(d(eta) / d0)`.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use super::surface::SurfaceGrid;

use crate::error::{check_positive, Error, Result};

/// Height of a circle of radius `r` above its lowest point at horizontal offset `x`,
/// `r - sqrt(r^2 - x^2)`, in the cancellation-free form `x^2 / (r + sqrt(r^2 - x^2))`.
/// Callers keep `|x| < r` (checked at the API edges).
#[inline]
pub fn circle(r: f64, x: f64) -> f64 {
    let x2 = x * x;
    x2 / (r + (r * r - x2).max(0.0).sqrt())
}

/// Offset `x >= 0` at which the circle of radius `r` reaches height `t` (inverse of [`circle`]).
#[inline]
pub fn circle_inverse(r: f64, t: f64) -> f64 {
    let t = t.clamp(0.0, r);
    (2.0 * r * t - t * t).max(0.0).sqrt()
}

/// Chord length of a fresh flat of depth `d` on a wheel of radius `r` (eq. 5).
pub fn fresh_length(depth: f64, radius: f64) -> f64 {
    (8.0 * radius * depth - 4.0 * depth * depth).max(0.0).sqrt()
}

/// Depth of a fresh flat of chord length `lo` (eq. 5 solved for `d`, the root below `R`).
pub fn fresh_depth(length: f64, radius: f64) -> f64 {
    circle(radius, 0.5 * length)
}

/// Default length of the rounded flat of eq. 7, `4 sqrt(R d)`.
pub fn default_rounded_length(depth: f64, radius: f64) -> f64 {
    4.0 * (radius * depth).sqrt()
}

/// Largest flat depth accepted, as a fraction of the smaller radius: the flat must be small
/// against the wheel (the contact and irregularity models are small-angle models).
pub const MAX_DEPTH_FRACTION: f64 = 0.01;

/// The shape of a wheel flat, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub enum FlatShape {
    /// Fresh flat of depth `depth` (eqs. 5, 6).
    Fresh {
        /// Depth d at the centre of the tread.
        depth: f64,
    },
    /// Rounded flat of eq. 7 taken literally, length `length`; `depth` is the depth of the fresh
    /// flat it wore from (it sets the lateral extent and the minimum length).
    Rounded {
        /// Depth d of the originating fresh flat.
        depth: f64,
        /// Length L of the rounded flat.
        length: f64,
    },
    /// Mean of the fresh flat of depth `depth` and the rounded flat of length `length`.
    Intermediate {
        /// Depth d of the fresh flat.
        depth: f64,
        /// Length L of the rounded flat.
        length: f64,
    },
    /// Cosine ("1 - cos") flat of depth `depth` and length `length`.
    Cosine {
        /// Depth at the centre.
        depth: f64,
        /// Length.
        length: f64,
    },
    /// Sampled perimeter: removed material `removed[k] = z(xi[k]) - c_R(xi[k])` at strictly
    /// increasing `xi[k]`, linear in between, zero outside `[xi[0], xi[n-1]]`.
    Sampled {
        /// Arc coordinates of the samples (m), strictly increasing.
        xi: Vec<f64>,
        /// Removed material at the samples (m), >= 0.
        removed: Vec<f64>,
    },
    /// Sampled surface: removed material on a grid of arc coordinate by lateral coordinate,
    /// bicubic in between ([`SurfaceGrid`]); it carries its own lateral variation.
    Surface(Arc<SurfaceGrid>),
}

impl FlatShape {
    /// Fresh flat given its chord length `Lo` (eq. 5 gives the depth).
    pub fn fresh_from_length(length: f64, wheel_radius: f64) -> Result<FlatShape> {
        check_positive("length", length)?;
        check_positive("wheel_radius", wheel_radius)?;
        let max_len = fresh_length(MAX_DEPTH_FRACTION * wheel_radius, wheel_radius);
        if length > max_len {
            return Err(Error::invalid(
                "length",
                length,
                format!(
                    "a chord length in (0, {max_len:.6}] m (depth at most {} of the wheel radius)",
                    MAX_DEPTH_FRACTION
                ),
            ));
        }
        Ok(FlatShape::Fresh {
            depth: fresh_depth(length, wheel_radius),
        })
    }

    /// Sampled perimeter from heights `z` above the lowest point of the round wheel.
    pub fn sampled(xi: &[f64], z: &[f64], wheel_radius: f64) -> Result<FlatShape> {
        check_positive("wheel_radius", wheel_radius)?;
        if xi.len() != z.len() {
            return Err(Error::invalid(
                "z",
                format!("{} values", z.len()),
                format!("as many values as xi ({})", xi.len()),
            ));
        }
        if xi.len() < 2 {
            return Err(Error::invalid(
                "xi",
                format!("{} samples", xi.len()),
                "at least 2 samples",
            ));
        }
        crate::error::check_finite_slice("xi", xi)?;
        crate::error::check_finite_slice("z", z)?;
        for k in 1..xi.len() {
            if xi[k] <= xi[k - 1] {
                return Err(Error::invalid(
                    format!("xi[{k}]"),
                    xi[k],
                    format!("strictly increasing values (xi[{}] = {})", k - 1, xi[k - 1]),
                ));
            }
        }
        let limit = 0.25 * wheel_radius;
        for (k, &x) in xi.iter().enumerate() {
            if x.abs() > limit {
                return Err(Error::invalid(
                    format!("xi[{k}]"),
                    x,
                    format!("|xi| <= {limit} m (a quarter of the wheel radius)"),
                ));
            }
        }
        // Tolerance for the round-off of a caller who computed z from the circle themselves.
        let tol = 1e-12 * wheel_radius;
        let mut removed = Vec::with_capacity(xi.len());
        for (k, (&x, &zk)) in xi.iter().zip(z).enumerate() {
            let r = zk - circle(wheel_radius, x);
            if r < -tol {
                return Err(Error::invalid(
                    format!("z[{k}]"),
                    zk,
                    format!(
                        "a height >= the round wheel's {:.6e} m at xi = {x} (a flat only removes \
                         material; measure z from the largest radius)",
                        circle(wheel_radius, x)
                    ),
                ));
            }
            // Within the round-off tolerance of the circle either way, nothing is removed (a
            // residue of 1e-19 m would otherwise stretch the flat's length to its samples).
            removed.push(if r > tol { r } else { 0.0 });
        }
        if removed.iter().all(|&r| r == 0.0) {
            return Err(Error::invalid(
                "z",
                "the round wheel",
                "a perimeter that removes material somewhere",
            ));
        }
        Ok(FlatShape::Sampled {
            xi: xi.to_vec(),
            removed,
        })
    }

    /// Nominal depth: d for the analytic shapes, the largest removed material for a sampled one.
    pub fn depth(&self) -> f64 {
        match self {
            FlatShape::Fresh { depth }
            | FlatShape::Rounded { depth, .. }
            | FlatShape::Intermediate { depth, .. }
            | FlatShape::Cosine { depth, .. } => *depth,
            FlatShape::Sampled { removed, .. } => removed.iter().cloned().fold(0.0, f64::max),
            FlatShape::Surface(g) => g.max(),
        }
    }

    pub(crate) fn validate(&self, wheel_radius: f64, rail_radius: f64) -> Result<()> {
        check_positive("wheel_radius", wheel_radius)?;
        check_positive("rail_radius", rail_radius)?;
        let d = self.depth();
        let dmax = MAX_DEPTH_FRACTION * wheel_radius.min(rail_radius);
        if let FlatShape::Sampled { .. } | FlatShape::Surface(_) = self {
            // Its removal is checked at construction (>= 0, somewhere > 0); here its depth.
            if d > dmax {
                return Err(Error::invalid(
                    "removed",
                    d,
                    format!(
                        "a largest removal in [0, {dmax}] m ({MAX_DEPTH_FRACTION} of the smaller \
                         of the wheel and rail radii: the defect must be small against the \
                         wheel; check the units, m)"
                    ),
                ));
            }
            return Ok(());
        }
        check_positive("depth", d)?;
        if d > dmax {
            return Err(Error::invalid(
                "depth",
                d,
                format!(
                    "a depth in (0, {dmax}] m ({MAX_DEPTH_FRACTION} of the smaller of the wheel \
                     and rail radii: the flat must be small against the wheel)"
                ),
            ));
        }
        match self {
            FlatShape::Rounded { length, .. } | FlatShape::Intermediate { length, .. } => {
                check_positive("length", *length)?;
                let lo = fresh_length(d, wheel_radius);
                if *length < lo {
                    return Err(Error::invalid(
                        "length",
                        length,
                        format!(
                            "a rounded length >= the fresh chord Lo = {lo:.6} m of depth {d} m"
                        ),
                    ));
                }
                let lmax = 0.25 * wheel_radius;
                if *length > lmax {
                    return Err(Error::invalid(
                        "length",
                        length,
                        format!("a length <= {lmax} m (a quarter of the wheel radius)"),
                    ));
                }
            }
            FlatShape::Cosine { length, .. } => {
                check_positive("length", *length)?;
                let lmax = 0.25 * wheel_radius;
                if *length > lmax {
                    return Err(Error::invalid(
                        "length",
                        length,
                        format!("a length <= {lmax} m (a quarter of the wheel radius)"),
                    ));
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// One lateral section of an analytic flat: `Delta(u) = wf max(0, df - c_R(u)) [|u| < hf]
/// + wc amp (1 + cos(2 pi u / lc)) [|u| <= lc/2]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Section {
    pub wf: f64,
    pub df: f64,
    pub hf: f64,
    pub wc: f64,
    pub amp: f64,
    pub lc: f64,
}

impl Section {
    pub const NONE: Section = Section {
        wf: 0.0,
        df: 0.0,
        hf: 0.0,
        wc: 0.0,
        amp: 0.0,
        lc: 0.0,
    };

    /// Section of an analytic shape with local depth `d` (`d0` at the centre of the tread).
    pub fn new(shape: &FlatShape, d: f64, d0: f64, radius: f64) -> Section {
        if d <= 0.0 {
            return Section::NONE;
        }
        let scale = (d / d0).sqrt();
        let fresh = |w: f64| (w, d, 0.5 * fresh_length(d, radius));
        match *shape {
            FlatShape::Fresh { .. } => {
                let (wf, df, hf) = fresh(1.0);
                Section {
                    wf,
                    df,
                    hf,
                    ..Section::NONE
                }
            }
            FlatShape::Rounded { length, .. } => {
                let lc = length * scale;
                Section {
                    wc: 1.0,
                    amp: lc * lc / (4.0 * PI * PI * radius),
                    lc,
                    ..Section::NONE
                }
            }
            FlatShape::Intermediate { length, .. } => {
                let lc = length * scale;
                let (wf, df, hf) = fresh(0.5);
                Section {
                    wf,
                    df,
                    hf,
                    wc: 0.5,
                    amp: lc * lc / (4.0 * PI * PI * radius),
                    lc,
                }
            }
            FlatShape::Cosine { length, .. } => Section {
                wc: 1.0,
                amp: 0.5 * d,
                lc: length * scale,
                ..Section::NONE
            },
            FlatShape::Sampled { .. } | FlatShape::Surface(_) => Section::NONE,
        }
    }

    /// Removed material at arc offset `u`.
    #[inline]
    pub fn removed(&self, radius: f64, u: f64) -> f64 {
        let mut v = 0.0;
        if self.wf > 0.0 && u.abs() < self.hf {
            v += self.wf * (self.df - circle(radius, u)).max(0.0);
        }
        if self.wc > 0.0 && u.abs() <= 0.5 * self.lc {
            v += self.wc * self.amp * (1.0 + (TAU * u / self.lc).cos());
        }
        v
    }

    /// Half-length of the support of `Delta`.
    pub fn half_support(&self) -> f64 {
        let f = if self.wf > 0.0 { self.hf } else { 0.0 };
        let c = if self.wc > 0.0 { 0.5 * self.lc } else { 0.0 };
        f.max(c)
    }

    /// Points where `Delta` has a kink, sorted, within `[-h, h]` (h = half support).
    pub fn breakpoints(&self) -> ([f64; 6], usize) {
        let h = self.half_support();
        let mut pts = [0.0; 6];
        let mut n = 0;
        let mut push = |v: f64| {
            pts[n] = v;
            n += 1;
        };
        push(-h);
        if self.wf > 0.0 && self.wc > 0.0 {
            let a = self.hf.min(0.5 * self.lc);
            if a < h {
                push(-a);
                push(a);
            }
        }
        push(h);
        (pts, n)
    }
}

/// Sampled-perimeter removed material, linear between samples, zero outside.
pub(crate) fn sampled_removed(xi: &[f64], removed: &[f64], u: f64) -> f64 {
    let n = xi.len();
    if u < xi[0] || u > xi[n - 1] {
        return 0.0;
    }
    // First sample >= u.
    let k = xi.partition_point(|&x| x < u);
    if k == 0 {
        return removed[0];
    }
    let (x0, x1) = (xi[k - 1], xi[k]);
    let t = (u - x0) / (x1 - x0);
    removed[k - 1] + t * (removed[k] - removed[k - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq5_round_trip_and_edge_continuity() {
        let r = 0.5;
        let d = fresh_depth(0.05, r);
        assert!((fresh_length(d, r) - 0.05).abs() < 1e-15);
        // The chord meets the circle: Delta(Lo/2) = 0.
        assert!((circle(r, 0.025) - d).abs() < 1e-18);
        assert!((circle_inverse(r, d) - 0.025).abs() < 1e-14);
        assert!((default_rounded_length(0.000625, r) - 0.0707106781).abs() < 1e-9);
    }

    #[test]
    fn validation_messages() {
        let e = FlatShape::Rounded {
            depth: 0.000625,
            length: 0.03,
        }
        .validate(0.5, 0.3)
        .unwrap_err();
        assert!(e.to_string().contains("length"), "{e}");
        let e = FlatShape::Fresh { depth: 0.01 }
            .validate(0.5, 0.3)
            .unwrap_err();
        assert!(e.to_string().contains("depth"), "{e}");
        assert!(FlatShape::Fresh { depth: -1.0 }.validate(0.5, 0.3).is_err());
        assert!(FlatShape::Fresh { depth: 1e-3 }
            .validate(0.5, -0.3)
            .is_err());
        assert!(FlatShape::sampled(&[0.0, 0.0], &[1.0, 1.0], 0.5).is_err());
        assert!(FlatShape::sampled(&[0.0, 0.01], &[-1e-3, 0.0], 0.5).is_err());
    }

    /// The limits of the two user shapes, at and just past each: a fresh chord up to that of
    /// the deepest flat (1 % of the radius), a sampled perimeter of at least two samples within
    /// a quarter of the radius and a height tolerance of 1e-12 of it below the circle.
    #[test]
    fn fresh_and_sampled_shapes_take_their_limits_and_no_more() {
        let r = 0.46;
        let max_len = fresh_length(MAX_DEPTH_FRACTION * r, r);
        let at = FlatShape::fresh_from_length(max_len, r).expect("the deepest fresh flat");
        assert!(
            (at.depth() - MAX_DEPTH_FRACTION * r).abs() < 1e-15,
            "{}",
            at.depth()
        );
        let e = FlatShape::fresh_from_length(max_len * (1.0 + 1e-12), r).unwrap_err();
        assert!(e.to_string().contains("chord length in (0, "), "{e}");
        // Sampled: two samples are enough, one is not.
        let c = |x: f64| circle(r, x);
        assert!(FlatShape::sampled(&[-0.01, 0.01], &[c(0.01) + 1e-4, c(0.01)], r).is_ok());
        let e = FlatShape::sampled(&[0.0], &[1e-4], r).unwrap_err();
        assert!(e.to_string().contains("at least 2 samples"), "{e}");
        // |xi| up to a quarter of the radius.
        let q = 0.25 * r;
        assert!(FlatShape::sampled(&[-q, 0.0, q], &[c(q), 1e-4, c(q)], r).is_ok());
        let past = q * (1.0 + 1e-12);
        let e = FlatShape::sampled(&[-q, 0.0, past], &[c(q), 1e-4, c(past)], r).unwrap_err();
        assert!(
            e.to_string().contains("xi[2]") && e.to_string().contains("a quarter"),
            "{e}"
        );
        // Heights: 1e-12 R below the circle is round-off, more is inside the wheel.
        let tol = 1e-12 * r;
        let ok = FlatShape::sampled(&[0.0, 0.01], &[1e-4, c(0.01) - 0.9 * tol], r);
        assert!(ok.is_ok());
        let e = FlatShape::sampled(&[0.0, 0.01], &[1e-4, c(0.01) - 1.1 * tol], r).unwrap_err();
        assert!(e.to_string().contains("z[1]"), "{e}");
    }

    /// `validate`'s limits at and just past each: the depth (1 % of the smaller radius), a
    /// rounded length from the fresh chord to a quarter of the wheel radius, a cosine length to
    /// a quarter of it, a sampled flat's largest removal.
    #[test]
    fn validate_takes_each_limit_and_no_more() {
        let (r, rr) = (0.5, 0.3);
        let dmax = MAX_DEPTH_FRACTION * rr;
        let up = 1.0 + 1e-12;
        let ok = |s: FlatShape| s.validate(r, rr).is_ok();
        assert!(ok(FlatShape::Fresh { depth: dmax }));
        assert!(!ok(FlatShape::Fresh { depth: dmax * up }));
        let d = 6.25e-4;
        let lo = fresh_length(d, r);
        let q = 0.25 * r;
        for (length, want) in [(lo, true), (lo / up, false), (q, true), (q * up, false)] {
            for shape in [
                FlatShape::Rounded { depth: d, length },
                FlatShape::Intermediate { depth: d, length },
            ] {
                assert_eq!(ok(shape.clone()), want, "{shape:?}");
            }
        }
        assert!(ok(FlatShape::Cosine {
            depth: d,
            length: q
        }));
        assert!(!ok(FlatShape::Cosine {
            depth: d,
            length: q * up
        }));
        // A sampled flat: its largest removal up to the same limit.
        let c = |x: f64| circle(r, x);
        let peak = |e: f64| FlatShape::sampled(&[-0.01, 0.0, 0.01], &[c(0.01), e, c(0.01)], r);
        assert!(ok(peak(dmax).unwrap()));
        let e = peak(dmax * 1.001).unwrap().validate(r, rr).unwrap_err();
        assert!(e.to_string().contains("largest removal"), "{e}");
    }
}
