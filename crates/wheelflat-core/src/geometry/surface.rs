//! A sampled wheel surface: the material removed from the round wheel (m, >= 0) on a grid of arc
//! coordinate `xi` (from the defect centre) by lateral coordinate `eta`, as a measured wheel gives
//! it.
//!
//! Interpolation: bicubic Hermite patches on the grid cells, with the node slopes `dD/dxi`,
//! `dD/deta` and the twist `d2D/dxi deta` taken from natural cubic splines through the samples
//! (along xi for every eta column, along eta for every xi row, and along xi of the eta slopes).
//! The surface is C1 everywhere inside the grid, passes through every sample, and on every grid
//! line it is the natural cubic spline of that line's samples. Where the spline dips below zero
//! between two samples (overshoot next to a steep edge) the removal is cut at zero: material is
//! never added. Outside the grid the removal is zero, so a surface whose edge samples are not zero
//! has a step there.
//!
//! The irregularity, the minimum of `F(x, y) = c_R(x) + D(x - s, y) + c_Rr(y)` over `x, y`, is found
//! from `F` at the grid nodes that can hold it (where `c_R` and `c_Rr` stay below the best value
//! so far), then refined about the lowest few local minima of those samples by golden-section
//! searches along x and y in turn, over the cells next to each. The minimum of one lateral
//! section, `c_R(x) + D(x - s, eta)` over `x`, is sampled at the nodes and cell midpoints and
//! refined likewise. The lowest gap across the tread at one `x`, which the contact window's
//! sublevel sets need, is taken over the grid's lateral lines (where the surface is the spline of
//! its samples), and the round wheel beside the grid.

use super::flat::search::{bisect_edge, golden};
use super::lateral::RailTerm;
use super::shape::{circle, circle_inverse};
use crate::error::{check_finite_slice, Error, Result};

/// Most samples of a sampled surface (4 Mi: four arrays of 32 MiB).
pub const MAX_SURFACE_SAMPLES: usize = 1 << 22;

/// Local minima refined in each search (the lowest of the sampled ones).
const REFINED_MINIMA: usize = 4;

/// Alternating x and y golden searches in each 2-D refinement.
const REFINE_SWEEPS: usize = 4;

/// A removal surface on a grid, with the node data of its bicubic interpolant.
#[derive(Clone, Debug)]
pub struct SurfaceGrid {
    /// Identity of the data (clones share it), the key of the per-thread irregularity memo.
    id: u64,
    xi: Vec<f64>,
    eta: Vec<f64>,
    /// Removal, `k = i * eta.len() + j`.
    v: Vec<f64>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    fxy: Vec<f64>,
    max: f64,
    /// Whether grid and samples are mirror images about `eta = 0`, to the bit: the removal is
    /// then evaluated at `|eta|`, so that it is exactly symmetric (and the contact solver can
    /// solve half the grid).
    mirror: bool,
    /// The rail head's drop `c_Rr` at each lateral sample, and the rail head radius.
    crown: Vec<f64>,
    rail_radius: f64,
    /// Bounds of the region where the removal can be positive: `(xi_lo, xi_hi, eta_lo, eta_hi)`.
    support: (f64, f64, f64, f64),
}

impl PartialEq for SurfaceGrid {
    fn eq(&self, o: &SurfaceGrid) -> bool {
        self.xi == o.xi && self.eta == o.eta && self.v == o.v
    }
}

static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// A memoised irregularity: surface id, the bits of `(s, r, rr)`, and `(r(s), x, y)`.
type Memo = Option<(u64, [u64; 3], (f64, f64, f64))>;

thread_local! {
    /// The last irregularity computed on this thread: `(surface id, s, r, rr) -> (r(s), x, y)`.
    /// The contact solves ask for it several times at one position.
    static MEMO: std::cell::Cell<Memo> = const { std::cell::Cell::new(None) };
}

fn strictly_increasing(name: &str, t: &[f64]) -> Result<()> {
    if t.len() < 2 {
        return Err(Error::invalid(
            name,
            format!("{} samples", t.len()),
            "at least 2 samples",
        ));
    }
    check_finite_slice(name, t)?;
    for k in 1..t.len() {
        if t[k] <= t[k - 1] {
            return Err(Error::invalid(
                format!("{name}[{k}]"),
                t[k],
                format!(
                    "strictly increasing values ({name}[{}] = {})",
                    k - 1,
                    t[k - 1]
                ),
            ));
        }
    }
    Ok(())
}

/// Slopes at the knots of the natural cubic spline through `(t[k], y[k])`.
pub(crate) fn spline_slopes(t: &[f64], y: &[f64], out: &mut [f64]) {
    let n = t.len();
    if n == 2 {
        let m = (y[1] - y[0]) / (t[1] - t[0]);
        out[0] = m;
        out[1] = m;
        return;
    }
    // Second derivatives M (M[0] = M[n-1] = 0): tridiagonal system, Thomas algorithm.
    let h: Vec<f64> = (0..n - 1).map(|k| t[k + 1] - t[k]).collect();
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    for k in 1..n - 1 {
        let a = h[k - 1];
        let b = 2.0 * (h[k - 1] + h[k]);
        let cc = h[k];
        let r = 6.0 * ((y[k + 1] - y[k]) / h[k] - (y[k] - y[k - 1]) / h[k - 1]);
        let den = b - a * c[k - 1];
        c[k] = cc / den;
        d[k] = (r - a * d[k - 1]) / den;
    }
    let mut m = vec![0.0; n];
    for k in (1..n - 1).rev() {
        m[k] = d[k] - c[k] * m[k + 1];
    }
    for k in 0..n - 1 {
        out[k] = (y[k + 1] - y[k]) / h[k] - h[k] * (2.0 * m[k] + m[k + 1]) / 6.0;
    }
    let k = n - 2;
    out[n - 1] = (y[k + 1] - y[k]) / h[k] + h[k] * (m[k] + 2.0 * m[k + 1]) / 6.0;
}

/// Cubic Hermite basis at `t` in [0, 1]: values `(h00, h01)` and slope weights `(h10, h11)`.
#[inline]
fn hermite(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        2.0 * t3 - 3.0 * t2 + 1.0,
        -2.0 * t3 + 3.0 * t2,
        t3 - 2.0 * t2 + t,
        t3 - t2,
    ]
}

/// Index `i` of the cell `[t[i], t[i+1]]` holding `u` (`t[0] <= u <= t[n-1]`).
#[inline]
fn cell(t: &[f64], u: f64) -> usize {
    t.partition_point(|&x| x <= u).clamp(1, t.len() - 1) - 1
}

impl SurfaceGrid {
    /// The surface of `removal` (`xi.len() x eta.len()`, row `i` at `xi[i]`, flattened
    /// row-major) on a wheel of radius `wheel_radius` and a rail head of transverse radius
    /// `rail_radius` (m).
    pub fn new(
        xi: &[f64],
        eta: &[f64],
        removal: &[f64],
        wheel_radius: f64,
        rail_radius: f64,
    ) -> Result<SurfaceGrid> {
        crate::error::check_positive("wheel_radius", wheel_radius)?;
        crate::error::check_positive("rail_radius", rail_radius)?;
        strictly_increasing("xi", xi)?;
        strictly_increasing("eta", eta)?;
        let (n, m) = (xi.len(), eta.len());
        let total = n.checked_mul(m).filter(|&t| t <= MAX_SURFACE_SAMPLES);
        let Some(total) = total else {
            return Err(Error::invalid(
                "removal",
                format!("{n} x {m} samples"),
                format!("at most {MAX_SURFACE_SAMPLES} samples"),
            ));
        };
        if removal.len() != total {
            return Err(Error::invalid(
                "removal",
                format!("{} values", removal.len()),
                format!("len(xi) x len(eta) = {n} x {m} values"),
            ));
        }
        for (name, t, lim) in [("xi", xi, wheel_radius), ("eta", eta, rail_radius)] {
            let lim = 0.25 * lim;
            if let Some(k) = t.iter().position(|v| v.abs() > lim) {
                return Err(Error::invalid(
                    format!("{name}[{k}]"),
                    t[k],
                    format!("|{name}| <= {lim} m (a quarter of the radius)"),
                ));
            }
        }
        check_finite_slice("removal", removal)?;
        if let Some(k) = removal.iter().position(|&v| v < 0.0) {
            return Err(Error::invalid(
                format!("removal[{}, {}]", k / m, k % m),
                removal[k],
                "a removal >= 0 m (material removed from the round wheel)",
            ));
        }
        let max = removal.iter().cloned().fold(0.0, f64::max);
        if max == 0.0 {
            return Err(Error::invalid(
                "removal",
                "zero everywhere",
                "a surface that removes material somewhere",
            ));
        }
        // Slopes along xi of every eta column of a row-major `n x m` array.
        let along_xi = |a: &[f64]| {
            let mut out = vec![0.0; total];
            let (mut col, mut slope) = (vec![0.0; n], vec![0.0; n]);
            for j in 0..m {
                for i in 0..n {
                    col[i] = a[i * m + j];
                }
                spline_slopes(xi, &col, &mut slope);
                for i in 0..n {
                    out[i * m + j] = slope[i];
                }
            }
            out
        };
        let fx = along_xi(removal);
        let mut fy = vec![0.0; total];
        for i in 0..n {
            let row = &removal[i * m..(i + 1) * m];
            spline_slopes(eta, row, &mut fy[i * m..(i + 1) * m]);
        }
        let fxy = along_xi(&fy);
        // The interpolant can be positive only in cells touching a positive sample.
        let rows: Vec<usize> = (0..n)
            .filter(|&i| removal[i * m..(i + 1) * m].iter().any(|&v| v > 0.0))
            .collect();
        let cols: Vec<usize> = (0..m)
            .filter(|&j| (0..n).any(|i| removal[i * m + j] > 0.0))
            .collect();
        let (i0, i1) = (
            rows[0].saturating_sub(1),
            (rows[rows.len() - 1] + 1).min(n - 1),
        );
        let (j0, j1) = (
            cols[0].saturating_sub(1),
            (cols[cols.len() - 1] + 1).min(m - 1),
        );
        let mirror = (0..m).all(|j| eta[j] == -eta[m - 1 - j])
            && (0..n).all(|i| (0..m).all(|j| removal[i * m + j] == removal[i * m + m - 1 - j]));
        Ok(SurfaceGrid {
            mirror,
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            xi: xi.to_vec(),
            eta: eta.to_vec(),
            v: removal.to_vec(),
            fx,
            fy,
            fxy,
            max,
            crown: eta.iter().map(|&y| circle(rail_radius, y)).collect(),
            rail_radius,
            support: (xi[i0], xi[i1], eta[j0], eta[j1]),
        })
    }

    /// The surface with the rail's term `rail` (real profiles' lateral gap instead of the crown):
    /// a new identity, so memoised minima of the crowned one are not reused.
    pub fn with_rail(&self, rail: &RailTerm) -> SurfaceGrid {
        let mut g = self.clone();
        g.id = NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        g.crown = self.eta.iter().map(|&y| rail.drop(y)).collect();
        g
    }

    /// Arc coordinates of the samples (m).
    pub fn xi(&self) -> &[f64] {
        &self.xi
    }

    /// Lateral coordinates of the samples (m).
    pub fn eta(&self) -> &[f64] {
        &self.eta
    }

    /// The samples, row-major (`xi` rows, `eta` columns).
    pub fn removal(&self) -> &[f64] {
        &self.v
    }

    /// The rail head's transverse radius the surface was built for (m).
    pub fn rail_radius(&self) -> f64 {
        self.rail_radius
    }

    /// Whether grid and samples are mirror images about `eta = 0` (to the bit).
    pub fn is_mirror_symmetric(&self) -> bool {
        self.mirror
    }

    /// Largest sampled removal (m).
    pub fn max(&self) -> f64 {
        self.max
    }

    /// Bounds `(xi_lo, xi_hi, eta_lo, eta_hi)` of the region where the removal can be positive.
    pub fn support(&self) -> (f64, f64, f64, f64) {
        self.support
    }

    /// Removal at arc offset `u`, lateral `eta` (m): the bicubic interpolant, cut at zero; zero
    /// outside the grid.
    pub fn eval(&self, u: f64, eta: f64) -> f64 {
        let eta = if self.mirror { eta.abs() } else { eta };
        let (n, m) = (self.xi.len(), self.eta.len());
        if !(u >= self.xi[0] && u <= self.xi[n - 1] && eta >= self.eta[0] && eta <= self.eta[m - 1])
        {
            return 0.0;
        }
        let i = cell(&self.xi, u);
        let j = cell(&self.eta, eta);
        let hx = self.xi[i + 1] - self.xi[i];
        let hy = self.eta[j + 1] - self.eta[j];
        let bx = hermite((u - self.xi[i]) / hx);
        let by = hermite((eta - self.eta[j]) / hy);
        let mut acc = 0.0;
        for (a, ia) in [(0, i), (1, i + 1)] {
            for (b, jb) in [(0, j), (1, j + 1)] {
                let k = ia * m + jb;
                acc += bx[a] * by[b] * self.v[k]
                    + bx[2 + a] * hx * by[b] * self.fx[k]
                    + bx[a] * by[2 + b] * hy * self.fy[k]
                    + bx[2 + a] * by[2 + b] * hx * hy * self.fxy[k];
            }
        }
        acc.max(0.0)
    }

    /// Largest removal of the lateral section `eta` over the xi samples (m).
    pub fn depth_at(&self, eta: f64) -> f64 {
        self.xi
            .iter()
            .map(|&u| self.eval(u, eta))
            .fold(0.0, f64::max)
    }

    /// The sample points of `t` (nodes and cell midpoints) inside `[lo, hi]`, shifted by `shift`.
    fn samples(t: &[f64], shift: f64, lo: f64, hi: f64, out: &mut Vec<f64>) {
        out.clear();
        let a = t.partition_point(|&v| v + shift < lo);
        let b = t.partition_point(|&v| v + shift <= hi);
        let (a, b) = (a.saturating_sub(1), (b + 1).min(t.len()));
        for k in a..b {
            let p = t[k] + shift;
            if p >= lo && p <= hi {
                out.push(p);
            }
            if k + 1 < t.len() {
                let q = 0.5 * (t[k] + t[k + 1]) + shift;
                if q >= lo && q <= hi {
                    out.push(q);
                }
            }
        }
    }

    /// Sampled minimum of `f` over the points `p`, refined by golden search between the
    /// neighbours of the lowest few sampled local minima; `best` is the caller's candidate to
    /// beat.
    fn refine<F: Fn(f64) -> f64>(f: &F, p: &[f64], mut best: (f64, f64)) -> (f64, f64) {
        let vals: Vec<f64> = p.iter().map(|&x| f(x)).collect();
        let n = p.len();
        let mut minima: Vec<usize> = (0..n)
            .filter(|&k| {
                (k == 0 || vals[k] < vals[k - 1]) && (k + 1 == n || vals[k] <= vals[k + 1])
            })
            .collect();
        minima.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        for &k in minima.iter().take(REFINED_MINIMA) {
            if vals[k] < best.0 {
                best = (vals[k], p[k]);
            }
            if n < 2 {
                continue;
            }
            let cand = golden(f, p[k.saturating_sub(1)], p[(k + 1).min(n - 1)]);
            if cand.0 < best.0 {
                best = cand;
            }
        }
        best
    }

    /// The lowest raw gap `c_R(x) + D(x - s, y) + c_Rr(y)` over `|y| <= yl` at `x`: over the
    /// lateral grid lines (on each the natural spline of its samples) and the round wheel beside
    /// the grid's lateral support (wheel radius `r`, rail's term `rail`).
    pub(crate) fn lowest_raw_gap(&self, r: f64, rail: &RailTerm, s: f64, x: f64, yl: f64) -> f64 {
        let (_, _, ea, eb) = self.support;
        let mut m = if ea >= 0.0 || eb <= 0.0 {
            0.0
        } else {
            rail.lowest_outside(ea, eb)
        };
        let u = x - s;
        let n = self.xi.len();
        if u >= self.xi[0] && u <= self.xi[n - 1] && m > 0.0 {
            let ne = self.eta.len();
            let i = cell(&self.xi, u);
            let hx = self.xi[i + 1] - self.xi[i];
            let b = hermite((u - self.xi[i]) / hx);
            let (w0, w1, w2, w3) = (b[0], b[1], hx * b[2], hx * b[3]);
            let lo = self.eta.partition_point(|&y| y < (-yl).max(ea));
            let hi = self.eta.partition_point(|&y| y <= yl.min(eb));
            let (r0, r1) = (i * ne, (i + 1) * ne);
            for j in lo..hi {
                let line = w0 * self.v[r0 + j]
                    + w1 * self.v[r1 + j]
                    + w2 * self.fx[r0 + j]
                    + w3 * self.fx[r1 + j];
                m = m.min(line.max(0.0) + self.crown[j]);
            }
        } else {
            m = 0.0f64.min(m);
        }
        circle(r, x) + m
    }

    /// `min over x of c_R(x) + D(x - s, eta)` and its `x`, wheel radius `r`.
    pub(crate) fn section_min(&self, r: f64, s: f64, eta: f64) -> (f64, f64) {
        let (xa, xb, ea, eb) = self.support;
        if !(eta > ea && eta < eb && s + xa < 0.0 && s + xb > 0.0) {
            return (0.0, 0.0);
        }
        // The round wheel just outside the support, then the support itself where c_R(x) does
        // not already exceed the best value.
        let (a, b) = (s + xa, s + xb);
        let mut best = if -a <= b {
            (circle(r, a), a)
        } else {
            (circle(r, b), b)
        };
        let reach = circle_inverse(r, best.0.min(self.max));
        let mut p = Vec::new();
        Self::samples(&self.xi, s, (-reach).max(a), reach.min(b), &mut p);
        let f = |x: f64| circle(r, x) + self.eval(x - s, eta);
        best = Self::refine(&f, &p, best);
        best
    }

    /// The lowest raw gap along x at lateral `y`, over the xi grid lines (on each the natural
    /// spline of its samples across the tread) and the round wheel beside the support along x;
    /// `beside` is that round wheel's lowest `c_R`.
    fn lowest_across(&self, r: f64, rail: &RailTerm, s: f64, y: f64, beside: f64) -> f64 {
        let m = self.eta.len();
        let mut low = beside;
        if y >= self.eta[0] && y <= self.eta[m - 1] {
            let j = cell(&self.eta, y);
            let hy = self.eta[j + 1] - self.eta[j];
            let b = hermite((y - self.eta[j]) / hy);
            let (w0, w1, w2, w3) = (b[0], b[1], hy * b[2], hy * b[3]);
            for (i, &u) in self.xi.iter().enumerate() {
                let k = i * m + j;
                let v = w0 * self.v[k] + w1 * self.v[k + 1] + w2 * self.fy[k] + w3 * self.fy[k + 1];
                low = low.min(circle(r, u + s) + v.max(0.0));
            }
        } else {
            low = 0.0;
        }
        low + rail.drop(y)
    }

    /// The largest `|y|` of the set `{h < approach}` at flat position `s` (`rs = r(s)`, first
    /// contact at lateral `y0`): on each side the outermost lateral grid line whose lowest node
    /// sample lies in the set (or the first contact point when none does), its edge refined by
    /// bisection toward the next line out on [`Self::lowest_across`]; and the round wheel
    /// beside the lateral support.
    pub(crate) fn lateral_extent(
        &self,
        r: f64,
        rail: &RailTerm,
        s: f64,
        first: (f64, f64),
        approach: f64,
    ) -> f64 {
        // Only minima, maxima and negations: the same bits as the largest of the round
        // wheel's reach and the two edges' distances.
        let (lo, hi) = self.lateral_bounds(r, rail, s, first, approach);
        (-lo).max(hi)
    }

    /// [`Self::lateral_extent`] side by side, for a rail term that is not symmetric: the
    /// bounds `(y_min, y_max)` of the set, from the upper and lower edges of the set on the grid
    /// and the round wheel's reach beside the support on each side.
    pub(crate) fn lateral_bounds(
        &self,
        r: f64,
        rail: &RailTerm,
        s: f64,
        (rs, y0): (f64, f64),
        approach: f64,
    ) -> (f64, f64) {
        let (xa, xb, ea, eb) = self.support;
        let t = approach + rs;
        let m = self.eta.len();
        let round = match rail {
            RailTerm::Crown(rr) => {
                let e = circle_inverse(*rr, t.min(0.999 * rr));
                (e, e)
            }
            RailTerm::Profiles(g) => g.extent_sides(t),
        };
        let beyond = !(ea < 0.0 && eb > 0.0) || round.0.max(round.1) > ea.abs().min(eb);
        let round = if beyond { round } else { (0.0, 0.0) };
        let beside = if s + xa < 0.0 && s + xb > 0.0 {
            circle(r, s + xa).min(circle(r, s + xb))
        } else {
            0.0
        };
        let inside = |j: usize| {
            let c = self.crown[j];
            c < t && {
                let mut low = beside;
                for (i, &u) in self.xi.iter().enumerate() {
                    low = low.min(circle(r, u + s) + self.v[i * m + j]);
                }
                low + c < t
            }
        };
        let g = |y: f64| self.lowest_across(r, rail, s, y, beside);
        let bisect = |inside: f64, outside: f64| bisect_edge(&g, t, inside, outside);
        let y0 = y0.clamp(self.eta[0], self.eta[m - 1]);
        let j_up = (0..m).rev().find(|&j| inside(j));
        let j_lo = (0..m).find(|&j| inside(j));
        // Upper side: from the outermost line inside (or y0) toward the next line out.
        let (from, k) = match j_up {
            Some(j) if self.eta[j] >= y0 => (self.eta[j], j + 1),
            _ => (y0, self.eta.partition_point(|&e| e <= y0)),
        };
        let upper = if k < m {
            bisect(from, self.eta[k])
        } else {
            self.eta[m - 1]
        };
        let (from, k) = match j_lo {
            Some(j) if self.eta[j] <= y0 => (self.eta[j], j.checked_sub(1)),
            _ => (y0, self.eta.partition_point(|&e| e < y0).checked_sub(1)),
        };
        let lower = match k {
            Some(k) => bisect(from, self.eta[k]),
            None => self.eta[0],
        };
        let (below, above) = round;
        (lower.min(upper).min(-below), upper.max(lower).max(above))
    }

    /// The irregularity `min over x, y of c_R(x) + D(x - s, y) + c_Rr(y)` and its `(x, y)`,
    /// wheel radius `r`, rail head radius `rr`.
    pub(crate) fn surface_min(&self, r: f64, rail: &RailTerm, s: f64) -> (f64, f64, f64) {
        let key = [s.to_bits(), r.to_bits(), rail.key()];
        if let Some((id, k, v)) = MEMO.get() {
            if id == self.id && k == key {
                return v;
            }
        }
        let v = self.surface_min_uncached(r, rail, s);
        MEMO.set(Some((self.id, key, v)));
        v
    }

    fn surface_min_uncached(&self, r: f64, rail: &RailTerm, s: f64) -> (f64, f64, f64) {
        let (xa, xb, ea, eb) = self.support;
        if !(ea < 0.0 && eb > 0.0 && s + xa < 0.0 && s + xb > 0.0) {
            return (0.0, 0.0, 0.0);
        }
        // Just outside the support: the nearest edge to the origin in x or in y.
        let mut best = (f64::INFINITY, 0.0, 0.0);
        let (below, above) = (rail.lowest_below(ea), rail.lowest_above(eb));
        for (v, x, y) in [
            (circle(r, s + xa), s + xa, 0.0),
            (circle(r, s + xb), s + xb, 0.0),
            (below.0, 0.0, below.1),
            (above.0, 0.0, above.1),
        ] {
            if v < best.0 {
                best = (v, x, y);
            }
        }
        // The nodes that can beat it: c_R(x) and c_Rr(y) each below min(best, largest removal).
        let bound = best.0.min(self.max);
        let (rx, ry) = (circle_inverse(r, bound), rail.extent(bound));
        let m = self.eta.len();
        let i0 = self.xi.partition_point(|&u| u + s < -rx);
        let i1 = self.xi.partition_point(|&u| u + s <= rx);
        let j0 = self.eta.partition_point(|&y| y < -ry);
        let j1 = self.eta.partition_point(|&y| y <= ry);
        if i1 <= i0 || j1 <= j0 {
            return best;
        }
        let (nw, nh) = (i1 - i0, j1 - j0);
        let cy: Vec<f64> = self.eta[j0..j1].iter().map(|&y| rail.drop(y)).collect();
        let mut f = vec![0.0; nw * nh];
        for a in 0..nw {
            let i = i0 + a;
            let cx = circle(r, self.xi[i] + s);
            let row = &self.v[i * m + j0..i * m + j1];
            for b in 0..nh {
                f[a * nh + b] = cx + row[b] + cy[b];
            }
        }
        // Local minima of the node samples (4-neighbourhood), lowest first.
        let at = |a: usize, b: usize| f[a * nh + b];
        let mut minima: Vec<(usize, usize)> = Vec::new();
        for a in 0..nw {
            for b in 0..nh {
                let v = at(a, b);
                let lower = (a > 0 && at(a - 1, b) < v)
                    || (a + 1 < nw && at(a + 1, b) < v)
                    || (b > 0 && at(a, b - 1) < v)
                    || (b + 1 < nh && at(a, b + 1) < v);
                if !lower {
                    minima.push((a, b));
                }
            }
        }
        minima.sort_by(|p, q| at(p.0, p.1).total_cmp(&at(q.0, q.1)));
        let full = |x: f64, y: f64| circle(r, x) + self.eval(x - s, y) + rail.drop(y);
        for &(a, b) in minima.iter().take(REFINED_MINIMA) {
            let (i, j) = (i0 + a, j0 + b);
            let (mut x, mut y) = (self.xi[i] + s, self.eta[j]);
            let mut v = full(x, y);
            let (xl, xh) = (
                self.xi[i.saturating_sub(1)] + s,
                self.xi[(i + 1).min(self.xi.len() - 1)] + s,
            );
            let (yl, yh) = (self.eta[j.saturating_sub(1)], self.eta[(j + 1).min(m - 1)]);
            for _ in 0..REFINE_SWEEPS {
                let (vx, nx) = golden(&|t: f64| full(t, y), xl, xh);
                if vx < v {
                    (v, x) = (vx, nx);
                }
                let (vy, ny) = golden(&|t: f64| full(x, t), yl, yh);
                if vy < v {
                    (v, y) = (vy, ny);
                }
            }
            if v < best.0 {
                best = (v, x, y);
            }
        }
        best
    }
}

#[cfg(test)]
mod tests;
