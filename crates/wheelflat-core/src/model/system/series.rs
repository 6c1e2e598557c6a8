//! The contact law in series with the rail's residual flexibility at the contact (the
//! massless compliance of the truncated rail modes, see [`super`]): with the modal compression
//! `d0 = w_wheel - w_rail,modal - r`, the contact compression `delta` solves
//!
//! ```text
//! delta + g_res F(delta, s) = d0          (F = 0 for d0 <= 0)
//! ```
//!
//! iterated from the previous solution of the same wheel ([`SeriesMemo`]).

use crate::model::contact::ContactLaw;

/// Last solution of the series contact of one wheel: compression, force, the local exponent
/// `k delta / F` of the law's tangent `k`, and the flat position where that tangent was measured.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct SeriesMemo {
    delta: f64,
    force: f64,
    exponent: f64,
    slope_at: f64,
    /// Flat position of this solution, and `dF/ds` at fixed compression estimated from the
    /// previous solution (0 when unknown).
    s: f64,
    ds_slope: f64,
}

/// Distance in `s` (m) over which a measured tangent of an iterative law is reused for the
/// linearised correction (the local exponent changes over the flat's length, 50 mm for the fresh
/// flat of the benchmarks, and by a few per cent per millimetre at most).
const SLOPE_SPAN: f64 = 5e-4;

/// Contact law in series with the rail's residual flexibility `g >= 0` at the contact: solves
/// `delta + g F(delta) = d0` for the contact compression `delta` and returns `(F, delta)`.
///
/// Laws that solve the series problem themselves ([`ContactLaw::series_force`]: the in-loop
/// Kalker solve, one solve with the spring as a uniform influence term) answer directly; the
/// iteration below serves the others, and the Kalker law whenever its PCA must be refitted.
///
/// Predictor: the previous solution's tangent `F ~ F_p + k_p (delta - delta_p)` (the state moves
/// little between evaluations; `k_p` kept as the local exponent `k delta / F`, which varies less
/// than `k`), else the power-law slope `1.5 F / delta` at `d0`; then secant steps through the last
/// two evaluations, kept inside the bracket `[0, d0]` where the residual changes sign (bisection
/// when a step would leave it), so any monotone law converges.
///
/// Closed-form laws stop at `1e-13 d0` on the residual (rounding: the static solve differentiates
/// the contact numerically). For laws that are iterative solutions themselves (the in-loop Kalker
/// solve, each evaluation a solve; accuracy `eps`, 1e-8 by default) the last evaluation is
/// corrected by one linearised Newton step, `delta = d - r / (1 + g k)`, `F = F(d) + k (delta - d)`
/// (which satisfies the series equation exactly), and accepted once `|r| <= 1e4 eps d0` with a
/// tangent `k` measured within [`SLOPE_SPAN`] of `s`: the force error is then about
/// `a (dk / k) |r| / d0` plus the second-order term `(r / d0)^2`, below 1e-6 of the force for a
/// tangent within 1 %, so one solve per evaluation usually suffices.
pub(super) fn series_contact(
    law: &dyn ContactLaw,
    d0: f64,
    s: f64,
    g: f64,
    memo: &mut SeriesMemo,
) -> (f64, f64) {
    if d0 <= 0.0 {
        return (0.0, d0);
    }
    if g <= 0.0 {
        return (law.force(d0, s), d0);
    }
    if let Some((f, d)) = law.series_force(d0, s, g) {
        // Solved directly; keep the memo as the predictor of a later iterated evaluation (its
        // tangent from the last two direct solutions, when they differ enough to measure one).
        let exponent = if memo.force > 0.0 && f > 0.0 && (d - memo.delta).abs() > 1e-6 * d {
            ((f - memo.force) / (d - memo.delta) * d / f).clamp(0.5, 3.0)
        } else {
            memo.exponent
        };
        *memo = if f > 0.0 && f.is_finite() {
            SeriesMemo {
                delta: d,
                force: f,
                exponent,
                slope_at: f64::NAN,
                s,
                ds_slope: 0.0,
            }
        } else {
            SeriesMemo::default()
        };
        return (f, d);
    }
    let (mut lo, mut hi) = (0.0, d0);
    let eps = law.accuracy(s);
    let iterative = eps > 0.0;
    let tol = if iterative {
        (1e4 * eps).max(1e-13)
    } else {
        1e-13
    } * d0;
    let from_memo = memo.force > 0.0 && memo.exponent > 0.0 && memo.delta > 0.0;
    let (mut d, mut k_prev) = if from_memo {
        let k = memo.exponent * memo.force / memo.delta;
        let fs = memo.force + memo.ds_slope * (s - memo.s);
        ((d0 - g * fs + g * k * memo.delta) / (1.0 + g * k), k)
    } else {
        let f0 = law.force(d0, s);
        if !f0.is_finite() || f0 <= 0.0 {
            return (f0, d0);
        }
        let k = 1.5 * f0 / d0;
        (d0 / (1.0 + g * k), k)
    };
    if !(d > lo && d < hi) {
        d = 0.5 * d0;
    }
    // Where the tangent in use was measured (NaN: never).
    let mut slope_at = if from_memo { memo.slope_at } else { f64::NAN };
    let mut prev: Option<(f64, f64)> = None;
    for it in 0..60 {
        let f = law.force(d, s);
        if !f.is_finite() {
            return (f, d);
        }
        let r = d + g * f - d0;
        let k = match prev {
            Some((dp, fp)) if (d - dp).abs() > 1e-13 * d0 => {
                slope_at = s;
                ((f - fp) / (d - dp)).max(0.0)
            }
            // The memorised exponent carried to the new point.
            _ if it == 0 && from_memo && d > 0.0 => memo.exponent * f / d,
            _ => k_prev,
        };
        let slope_near = (s - slope_at).abs() <= SLOPE_SPAN;
        if (!iterative && r.abs() <= tol) || (iterative && slope_near && r.abs() <= tol) {
            let (d, f) = if iterative {
                let dc = -r / (1.0 + g * k);
                (d + dc, f + k * dc)
            } else {
                (d, f)
            };
            *memo = if f > 0.0 && k > 0.0 {
                // dF/ds from the change since the last solution, net of the compression's part.
                let ds = s - memo.s;
                let ds_slope = if memo.force > 0.0 && ds.abs() > 1e-7 {
                    (f - memo.force - k * (d - memo.delta)) / ds
                } else {
                    0.0
                };
                SeriesMemo {
                    delta: d,
                    force: f,
                    exponent: k * d / f,
                    slope_at,
                    s,
                    ds_slope,
                }
            } else {
                SeriesMemo::default()
            };
            return (f, d);
        }
        if r > 0.0 {
            hi = d;
        } else {
            lo = d;
        }
        let mut dn = d - r / (1.0 + g * k);
        if !(dn > lo && dn < hi) {
            dn = 0.5 * (lo + hi);
        }
        prev = Some((d, f));
        k_prev = k;
        d = dn;
    }
    *memo = SeriesMemo::default();
    (law.force(d, s), d)
}
