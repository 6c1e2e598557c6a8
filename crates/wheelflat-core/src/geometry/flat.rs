//! A flat on a wheel rolling on a crowned rail: irregularity function and 3-D undeformed gap.
//!
//! Irregularity (Tunna's improved model, physics reference section 3): with the flat centre at
//! `s` from the nominal contact point, the rigid wheel drops by
//!
//! ```text
//! r(s) = min over x, eta of [ c_R(x) + Delta_eta(x - s) + c_Rr(eta) ]     (>= 0, a drop)
//! ```
//!
//! the small-angle form of the reference (the wheel turns by s/R, so the perimeter point at arc
//! offset u from the flat centre sits at x = s + u), with the wheel circle kept exact, `c_R(x) = R -
//! sqrt(R^2 - x^2)`, rather than its parabola: the perimeter of eqs. 6, 7 is written with the exact
//! circle, so keeping it makes a centred fresh flat exactly flat (zero gap over the whole chord) and
//! gives `r(0) = d` exactly. The fresh flat then has the closed form `r(s) = c_R(Lo/2 - |s|)` for
//! `|s| < Lo/2` and 0 outside, whose small-angle form is `(Lo/2 - |s|)^2 / (2R)` (they differ by
//! less than `(Lo/2)^4 / (8 R^3)`, 0.4 um for Lo = 50 mm on R = 0.5 m).
//!
//! For the shapes and lateral law of [`super::shape`] the minimum over `eta` is at `eta = 0` (the
//! section depth falls at least as fast as the rail rises); when a long rounded flat breaks that
//! (L > pi sqrt(2 R d)), the sections are searched.
//!
//! Gap for the contact problem at flat position s (x along the rail, y lateral, origin at the
//! nominal contact point):
//!
//! ```text
//! h(x, y) = c_R(x) + Delta_y(x - s) + c_Rr(y) - r(s)      (h >= 0, min h = 0)
//! ```
//!
//! The rail is straight along x; the 1:40 conical tread is straight across, so only the rail head
//! (radius Rr) curves the gap laterally.
//!
//! The minimisation is exact for the sampled perimeter (on each linear segment the objective is
//! convex and its stationary point is explicit) and, for the analytic shapes, sampled at 64 points
//! per smooth piece (between the kinks of Delta) and refined by golden-section search in every
//! sampled local minimum; their features have length scales of the flat length, well resolved.
//! These one-dimensional searches, and those of the sublevel sets that bound the contact window,
//! are in `flat/search.rs`.

mod profiles;
mod sampled;
pub(crate) mod search;
mod windows;

use super::lateral::RailTerm;
use super::shape::{circle, sampled_removed, FlatShape, Section};
use crate::error::{check_positive, Error, Result};
use sampled::sampled_min;
use search::{basin_outside, golden, minimise_piece, sublevel_intervals, SUBLEVEL_SAMPLES};

/// The x-intervals of a sublevel set and its lateral bounds `(y_min, y_max)`.
type Sublevel = (Vec<(f64, f64)>, f64, f64);

/// How the removal of an analytic flat (or of a sampled perimeter) varies across the tread.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LateralLaw {
    /// Every lateral section carries the centre section's flat.
    Uniform,
    /// Each lateral section carries a flat of its own depth `d(eta) = d - c_Rr(eta)` (its own
    /// chord, and for the rounded shapes its own length), none where `d(eta) <= 0`.
    ScaledDepth,
    /// Ground flat by the crowned rail head while the wheel slides: the removal at `eta` is the
    /// centre section's removal minus the rail head's drop there, cut at zero,
    /// `Delta_eta(u) = max(0, Delta_0(u) - c_Rr(eta))`.
    GroundByRail,
}

impl LateralLaw {
    /// The law's name in the Python API: "uniform", "scaled", "ground".
    pub fn name(&self) -> &'static str {
        match self {
            LateralLaw::Uniform => "uniform",
            LateralLaw::ScaledDepth => "scaled",
            LateralLaw::GroundByRail => "ground",
        }
    }

    /// The law of a name of [`Self::name`].
    pub fn from_name(name: &str) -> Result<LateralLaw> {
        match name {
            "uniform" => Ok(LateralLaw::Uniform),
            "scaled" => Ok(LateralLaw::ScaledDepth),
            "ground" => Ok(LateralLaw::GroundByRail),
            other => Err(Error::invalid(
                "lateral",
                other,
                "one of \"uniform\", \"scaled\", \"ground\" (or True for \"scaled\", False \
                 for \"uniform\")",
            )),
        }
    }
}

/// A flat on a wheel of radius `wheel_radius` rolling on a rail head of transverse radius
/// `rail_radius`.
#[derive(Clone, Debug, PartialEq)]
pub struct WheelFlat {
    shape: FlatShape,
    wheel_radius: f64,
    rail_radius: f64,
    /// The rail's term `c_Rr(y)` of the gap: the crown of `rail_radius`, or real profiles'.
    rail: RailTerm,
    law: LateralLaw,
    centre_governs: bool,
    centre: Section,
}

/// A rectangle of the contact plane, `x` along the rail, `y` lateral (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// Lower x bound.
    pub x_min: f64,
    /// Upper x bound.
    pub x_max: f64,
    /// Lower y bound.
    pub y_min: f64,
    /// Upper y bound.
    pub y_max: f64,
}

impl Window {
    /// The window scaled by `factor` about its centre.
    pub fn scaled(&self, factor: f64) -> Window {
        let (cx, cy) = (
            0.5 * (self.x_min + self.x_max),
            0.5 * (self.y_min + self.y_max),
        );
        let (hx, hy) = (
            0.5 * (self.x_max - self.x_min) * factor,
            0.5 * (self.y_max - self.y_min) * factor,
        );
        Window {
            x_min: cx - hx,
            x_max: cx + hx,
            y_min: cy - hy,
            y_max: cy + hy,
        }
    }

    /// Smallest window holding both.
    pub fn union(&self, o: &Window) -> Window {
        Window {
            x_min: self.x_min.min(o.x_min),
            x_max: self.x_max.max(o.x_max),
            y_min: self.y_min.min(o.y_min),
            y_max: self.y_max.max(o.y_max),
        }
    }
}

/// A potential contact area: `nx x ny` elements of `dx x dy`, centred at `(x0, y0)`; element
/// `(i, j)` has its centre at `x0 + (i - (nx-1)/2) dx`, `y0 + (j - (ny-1)/2) dy`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pca {
    /// Elements along x.
    pub nx: usize,
    /// Elements along y.
    pub ny: usize,
    /// Element length along x (m).
    pub dx: f64,
    /// Element width along y (m).
    pub dy: f64,
    /// Centre x (m).
    pub x0: f64,
    /// Centre y (m).
    pub y0: f64,
}

impl Pca {
    /// The PCA whose outer edges are the window's edges.
    pub fn from_window(window: &Window, nx: usize, ny: usize) -> Result<Pca> {
        if nx < 2 {
            return Err(Error::invalid("nx", nx, "at least 2 elements"));
        }
        if ny < 2 {
            return Err(Error::invalid("ny", ny, "at least 2 elements"));
        }
        crate::contact::check_grid_size(nx, ny)?;
        let lx = window.x_max - window.x_min;
        let ly = window.y_max - window.y_min;
        check_positive("window x extent", lx)?;
        check_positive("window y extent", ly)?;
        Ok(Pca {
            nx,
            ny,
            dx: lx / nx as f64,
            dy: ly / ny as f64,
            x0: 0.5 * (window.x_min + window.x_max),
            y0: 0.5 * (window.y_min + window.y_max),
        })
    }

    /// Centre x of element row `i`.
    #[inline]
    pub fn x(&self, i: usize) -> f64 {
        self.x0 + (i as f64 - 0.5 * (self.nx as f64 - 1.0)) * self.dx
    }

    /// Centre y of element column `j`.
    #[inline]
    pub fn y(&self, j: usize) -> f64 {
        self.y0 + (j as f64 - 0.5 * (self.ny as f64 - 1.0)) * self.dy
    }

    /// Outer edges.
    pub fn window(&self) -> Window {
        let hx = 0.5 * self.nx as f64 * self.dx;
        let hy = 0.5 * self.ny as f64 * self.dy;
        Window {
            x_min: self.x0 - hx,
            x_max: self.x0 + hx,
            y_min: self.y0 - hy,
            y_max: self.y0 + hy,
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the PCA has no element (never, for a constructed PCA).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// An undeformed gap on its PCA, flattened `k = i * ny + j`.
#[derive(Clone, Debug, PartialEq)]
pub struct FlatGap {
    /// The PCA.
    pub pca: Pca,
    /// Gap at the element centres (m).
    pub h: Vec<f64>,
}

impl WheelFlat {
    /// A flat of `shape` on a wheel of radius `wheel_radius` and a rail head of transverse radius
    /// `rail_radius`; `lateral` applies the depth distribution `d(eta)` of the crowned rail
    /// (otherwise every lateral section carries the centre section's flat). A sampled perimeter
    /// has no lateral law (`lateral` must be false).
    pub fn new(
        shape: FlatShape,
        wheel_radius: f64,
        rail_radius: f64,
        lateral: bool,
    ) -> Result<WheelFlat> {
        let law = if lateral {
            LateralLaw::ScaledDepth
        } else {
            LateralLaw::Uniform
        };
        Self::with_law(shape, wheel_radius, rail_radius, law)
    }

    /// A flat whose removal varies across the tread by `law`. A sampled perimeter takes the
    /// uniform or the ground-by-rail law; a sampled surface carries its own lateral variation
    /// (uniform law only).
    pub fn with_law(
        shape: FlatShape,
        wheel_radius: f64,
        rail_radius: f64,
        law: LateralLaw,
    ) -> Result<WheelFlat> {
        shape.validate(wheel_radius, rail_radius)?;
        match (&shape, law) {
            (FlatShape::Sampled { .. }, LateralLaw::ScaledDepth) => {
                return Err(Error::invalid(
                    "lateral",
                    law.name(),
                    "\"uniform\" or \"ground\" for a sampled perimeter (it has no depth-scaled \
                     sections)",
                ))
            }
            (FlatShape::Surface(g), _) if g.rail_radius() != rail_radius => {
                return Err(Error::invalid(
                    "rail_radius",
                    rail_radius,
                    format!(
                        "the radius the surface was built for, {} m",
                        g.rail_radius()
                    ),
                ))
            }
            (FlatShape::Surface(_), LateralLaw::ScaledDepth | LateralLaw::GroundByRail) => {
                return Err(Error::invalid(
                    "lateral",
                    law.name(),
                    "\"uniform\" for a sampled surface (it carries its own lateral variation)",
                ))
            }
            _ => {}
        }
        let lateral = law == LateralLaw::ScaledDepth;
        let d0 = shape.depth();
        let centre = Section::new(&shape, d0, d0, wheel_radius);
        // The centre section governs when the removed material falls at most as fast as the rail
        // rises (dDelta/dd <= 1): always for fresh and cosine sections, for the eq. 7 cosine when
        // its centre depth L^2 / (2 pi^2 R) does not exceed d.
        // With the ground-by-rail law the raw gap is `c_R(x) + max(Delta_0, c_Rr(y))`, lowest at
        // y = 0. A sampled surface is searched in both directions.
        let centre_governs = match shape {
            FlatShape::Surface(_) => false,
            FlatShape::Rounded { length, .. } | FlatShape::Intermediate { length, .. }
                if lateral =>
            {
                length * length <= 2.0 * std::f64::consts::PI.powi(2) * wheel_radius * d0
            }
            _ => true,
        };
        Ok(WheelFlat {
            shape,
            wheel_radius,
            rail_radius,
            rail: RailTerm::Crown(rail_radius),
            law,
            centre_governs,
            centre,
        })
    }

    /// The shape.
    pub fn shape(&self) -> &FlatShape {
        &self.shape
    }

    /// Wheel radius R (m).
    pub fn wheel_radius(&self) -> f64 {
        self.wheel_radius
    }

    /// Rail head transverse radius (m).
    pub fn rail_radius(&self) -> f64 {
        self.rail_radius
    }

    /// Whether the removal varies across the tread by a lateral law (scaled depth or ground by
    /// the rail).
    pub fn lateral(&self) -> bool {
        self.law != LateralLaw::Uniform
    }

    /// The lateral law.
    pub fn law(&self) -> LateralLaw {
        self.law
    }

    /// Nominal depth d (m).
    pub fn depth(&self) -> f64 {
        self.shape.depth()
    }

    /// Length of the flat along the perimeter at the centre of the tread: `r(s) = 0` for
    /// `|s| >= length / 2`.
    pub fn length(&self) -> f64 {
        match &self.shape {
            FlatShape::Sampled { xi, removed } => {
                let n = xi.len();
                let first = removed.iter().position(|&r| r > 0.0).unwrap_or(0);
                let last = removed.iter().rposition(|&r| r > 0.0).unwrap_or(n - 1);
                let a = xi[first.saturating_sub(1)];
                let b = xi[(last + 1).min(n - 1)];
                2.0 * a.abs().max(b.abs())
            }
            FlatShape::Surface(g) => {
                let (a, b, _, _) = g.support();
                2.0 * a.abs().max(b.abs())
            }
            _ => 2.0 * self.centre.half_support(),
        }
    }

    /// Flat depth of the lateral section at `eta`, `d(eta) = d0 - c_Rr(eta)` (not clipped: <= 0
    /// means no flat there); `d0` everywhere with the uniform law; for a sampled surface the
    /// largest removal of the section over the xi samples.
    pub fn depth_at(&self, eta: f64) -> f64 {
        let d0 = self.depth();
        if let FlatShape::Surface(g) = &self.shape {
            return g.depth_at(eta);
        }
        if self.lateral() {
            if self.rail.is_crown() && eta.abs() >= self.rail_radius {
                return -self.rail_radius;
            }
            d0 - self.rail.drop(eta)
        } else {
            d0
        }
    }

    /// Half-width of the flat across the tread (m); infinite with the uniform law; for a sampled
    /// surface the larger distance of the edges of its removal from the centre of the tread.
    pub fn lateral_half_width(&self) -> f64 {
        if let FlatShape::Surface(g) = &self.shape {
            let (_, _, a, b) = g.support();
            return a.abs().max(b.abs());
        }
        if self.lateral() {
            self.rail.extent(self.depth())
        } else {
            f64::INFINITY
        }
    }

    pub(super) fn section(&self, eta: f64) -> Section {
        if self.law != LateralLaw::ScaledDepth {
            return self.centre;
        }
        let d = self.depth_at(eta);
        Section::new(&self.shape, d, self.depth(), self.wheel_radius)
    }

    /// Removed material `Delta_eta(u)` at arc offset `u` from the flat centre, lateral `eta`.
    pub fn removed(&self, u: f64, eta: f64) -> f64 {
        let v = match &self.shape {
            FlatShape::Sampled { xi, removed } => sampled_removed(xi, removed, u),
            FlatShape::Surface(g) => return g.eval(u, eta),
            _ => self.section(eta).removed(self.wheel_radius, u),
        };
        self.ground(v, eta)
    }

    /// The ground-by-rail law applied to a centre-section removal `v` at lateral `eta`.
    #[inline]
    fn ground(&self, v: f64, eta: f64) -> f64 {
        if self.law == LateralLaw::GroundByRail {
            (v - self.rail.drop(eta)).max(0.0)
        } else {
            v
        }
    }

    /// Perimeter height `z(xi) = c_R(xi) + Delta_0(xi)` above the lowest point of the round wheel
    /// (eqs. 6, 7), at the centre of the tread.
    pub fn profile(&self, xi: f64) -> f64 {
        circle(self.wheel_radius, xi) + self.removed(xi, 0.0)
    }

    /// Irregularity of one lateral section (without the rail term): `min_x c_R(x) +
    /// Delta_eta(x - s)`, with the minimising `x`.
    pub fn section_irregularity(&self, s: f64, eta: f64) -> (f64, f64) {
        let r = self.wheel_radius;
        let ground = self.law == LateralLaw::GroundByRail && eta != 0.0;
        match &self.shape {
            FlatShape::Surface(g) => g.section_min(r, s, eta),
            FlatShape::Sampled { xi, removed } if ground => {
                // max(c_R + linear, c_R) is convex on each segment: golden search is exact there.
                let n = xi.len();
                let (a, b) = (s + xi[0], s + xi[n - 1]);
                if a > 0.0 || b < 0.0 {
                    return (0.0, 0.0);
                }
                let f =
                    |x: f64| circle(r, x) + self.ground(sampled_removed(xi, removed, x - s), eta);
                let mut best = if -a <= b {
                    (circle(r, a), a)
                } else {
                    (circle(r, b), b)
                };
                for k in 0..n - 1 {
                    let v = golden(&f, s + xi[k], s + xi[k + 1]);
                    if v.0 < best.0 {
                        best = v;
                    }
                }
                best
            }
            FlatShape::Sampled { xi, removed } => sampled_min(r, xi, removed, s),
            _ => {
                let sec = self.section(eta);
                let h = sec.half_support();
                if h <= 0.0 {
                    return (0.0, 0.0);
                }
                // Outside the support the wheel is round: its lowest point is x = 0 unless the
                // flat covers it, then the nearer end of the flat.
                let mut best = if s.abs() >= h {
                    (0.0, 0.0)
                } else {
                    let x = s - h.copysign(s);
                    (circle(r, x), x)
                };
                let f = |u: f64| circle(r, s + u) + self.ground(sec.removed(r, u), eta);
                let (pts, n) = sec.breakpoints();
                for w in pts[..n].windows(2) {
                    let (v, u) = minimise_piece(&f, w[0], w[1]);
                    if v < best.0 {
                        best = (v, s + u);
                    }
                }
                best
            }
        }
    }

    /// The irregularity `r(s) >= 0` (drop of the wheel centre, m) and the first contact point
    /// `(x, eta)`.
    pub fn first_contact(&self, s: f64) -> (f64, f64, f64) {
        if let FlatShape::Surface(g) = &self.shape {
            return g.surface_min(self.wheel_radius, &self.rail, s);
        }
        let (r0, x0) = self.section_irregularity(s, 0.0);
        if self.centre_governs {
            return (r0, x0, 0.0);
        }
        if !self.rail.is_crown() {
            return self.first_contact_profiles(s, (r0, x0));
        }
        let g = |eta: f64| self.section_irregularity(s, eta).0 + self.rail.drop(eta);
        let (v, eta) = minimise_piece(&g, 0.0, self.lateral_half_width());
        if v < r0 {
            (v, self.section_irregularity(s, eta).1, eta)
        } else {
            (r0, x0, 0.0)
        }
    }

    /// The irregularity function `r(s)` (m): drop of the wheel centre with the flat centre at `s`.
    pub fn irregularity(&self, s: f64) -> f64 {
        self.first_contact(s).0
    }

    /// Gap before subtracting `r(s)`.
    #[inline]
    pub(super) fn raw_gap(&self, sec: &Section, s: f64, x: f64, y: f64) -> f64 {
        let r = self.wheel_radius;
        let c = self.rail.drop(y);
        let removed = match &self.shape {
            FlatShape::Sampled { xi, removed } => sampled_removed(xi, removed, x - s),
            FlatShape::Surface(g) => g.eval(x - s, y),
            _ => sec.removed(r, x - s),
        };
        // Ground by the rail: c_R + max(0, Delta_0 - c) + c = c_R + max(Delta_0, c). The other
        // laws keep the order of the sum (c_R + Delta) + c, which the stored results were
        // computed with.
        if self.law == LateralLaw::GroundByRail {
            circle(r, x) + removed.max(c)
        } else {
            circle(r, x) + removed + c
        }
    }

    /// Undeformed gap `h(x, y)` at flat position `s` (m).
    pub fn gap_at(&self, s: f64, x: f64, y: f64) -> f64 {
        let sec = self.section(y);
        (self.raw_gap(&sec, s, x, y) - self.irregularity(s)).max(0.0)
    }

    /// Writes the gap of flat position `s` on `pca` into `out` (length `nx * ny`, `k = i * ny +
    /// j`), without allocating; returns `r(s)`.
    pub fn gap_into(&self, s: f64, pca: &Pca, out: &mut [f64]) -> Result<f64> {
        self.check_gap_args(s, pca, out)?;
        let r = self.irregularity(s);
        self.fill_gap(s, r, pca, out);
        Ok(r)
    }

    fn check_gap_args(&self, s: f64, pca: &Pca, out: &[f64]) -> Result<()> {
        if !s.is_finite() {
            return Err(Error::invalid("s", s, "a finite flat position"));
        }
        if out.len() != pca.len() {
            return Err(Error::invalid(
                "out",
                format!("{} values", out.len()),
                format!("nx * ny = {} values", pca.len()),
            ));
        }
        self.check_window(&pca.window())
    }

    /// As [`Self::gap_into`] with `r = r(s)` given (computed once by a caller that needs it
    /// more than once at the same `s`); `s` finite and `out` of the PCA's length.
    pub(crate) fn gap_into_at(&self, s: f64, r: f64, pca: &Pca, out: &mut [f64]) -> Result<()> {
        self.check_gap_args(s, pca, out)?;
        self.fill_gap(s, r, pca, out);
        Ok(())
    }

    fn fill_gap(&self, s: f64, r: f64, pca: &Pca, out: &mut [f64]) {
        for j in 0..pca.ny {
            let y = pca.y(j);
            let sec = self.section(y);
            for i in 0..pca.nx {
                // Round-off below zero would be a (tiny) penetration of the undeformed bodies.
                out[i * pca.ny + j] = (self.raw_gap(&sec, s, pca.x(i), y) - r).max(0.0);
            }
        }
    }

    /// The gap of flat position `s` on the PCA spanning `window` with `nx x ny` elements.
    pub fn gap(&self, s: f64, nx: usize, ny: usize, window: &Window) -> Result<FlatGap> {
        let pca = Pca::from_window(window, nx, ny)?;
        let mut h = vec![0.0; pca.len()];
        self.gap_into(s, &pca, &mut h)?;
        Ok(FlatGap { pca, h })
    }

    /// The smallest window holding the set `{h(x, y) < approach}` at flat position `s`.
    ///
    /// In contact the deformed gap closes, `h = approach - u` with the surface deflection `u > 0`,
    /// so the contact area at that approach lies inside this window: a PCA covering it cannot clip
    /// the contact.
    ///
    /// A set narrower than the sublevel samples (at small approaches on the edge of a fresh
    /// flat it is micrometres wide) is found about the first contact point, which lies in it.
    pub fn contact_window(&self, s: f64, approach: f64) -> Result<Window> {
        self.window_of(s, approach, true)
    }

    /// [`Self::contact_window`] from the sublevel samples alone: a set that no sample falls in
    /// gives the whole range `|x| < xl` (which holds the contact, but a PCA over it does not
    /// resolve the contact). The in-loop contact of the dynamics sizes its first PCA with it.
    pub fn contact_window_sampled(&self, s: f64, approach: f64) -> Result<Window> {
        self.window_of(s, approach, false)
    }

    fn window_of(&self, s: f64, approach: f64, from_first_contact: bool) -> Result<Window> {
        let (iv, y_min, y_max) = self.sublevel(s, approach, true, from_first_contact)?;
        let x_min = iv.iter().map(|v| v.0).fold(f64::INFINITY, f64::min);
        let x_max = iv.iter().map(|v| v.1).fold(f64::NEG_INFINITY, f64::max);
        Ok(Window {
            x_min,
            x_max,
            y_min,
            y_max,
        })
    }

    /// The x-intervals of `{x : min_y h(x, y) < approach}` (one per basin of the gap).
    pub fn sublevel_intervals(&self, s: f64, approach: f64) -> Result<Vec<(f64, f64)>> {
        Ok(self.sublevel(s, approach, false, false)?.0)
    }

    /// Whether the set `{x : min_y h(x, y) < approach}` at flat position `s` has a basin
    /// entirely outside `[x_lo, x_hi]`: the answer of [`Self::sublevel_intervals`] (some
    /// interval ending left of `x_lo` or starting right of `x_hi`), from the same samples, but
    /// with only those outside the window evaluated and the edges refined only where they decide
    /// it. `r = r(s)`.
    pub(crate) fn basin_outside_at(
        &self,
        s: f64,
        r: f64,
        approach: f64,
        (x_lo, x_hi): (f64, f64),
    ) -> Result<bool> {
        let (xl, yl) = self.sublevel_range(s, r, approach)?;
        let gx = self.lowest_gap(s, r, yl);
        Ok(basin_outside(
            &gx,
            -xl,
            xl,
            approach,
            SUBLEVEL_SAMPLES,
            x_lo,
            x_hi,
        ))
    }

    /// The half-ranges `(xl, yl)` outside which the gap is at least `approach` (`r = r(s)`).
    fn sublevel_range(&self, s: f64, r: f64, approach: f64) -> Result<(f64, f64)> {
        check_positive("approach", approach)?;
        if !s.is_finite() {
            return Err(Error::invalid("s", s, "a finite flat position"));
        }
        if !self.rail.is_crown() {
            return self.sublevel_range_profiles(r, approach);
        }
        let rw = self.wheel_radius;
        // Delta >= 0 and c_Rr >= 0: h < approach needs c_R(x) < approach + r and
        // c_Rr(y) < approach + r.
        let t = approach + r;
        let lim = 0.25 * rw.min(self.rail_radius);
        if t >= circle(rw, lim) || t >= circle(self.rail_radius, lim) {
            return Err(Error::invalid(
                "approach",
                approach,
                "an approach small against the radii (the contact must stay small)",
            ));
        }
        Ok((super::shape::circle_inverse(rw, t), self.rail.extent(t)))
    }

    /// The lowest gap over y at each x (up to `|y| <= yl`): the centre section's, or (when it
    /// does not govern) a scan over the sections. `r = r(s)`.
    fn lowest_gap(&self, s: f64, r: f64, yl: f64) -> impl Fn(f64) -> f64 + '_ {
        move |x: f64| -> f64 {
            if self.centre_governs {
                self.raw_gap(&self.centre, s, x, 0.0) - r
            } else if let FlatShape::Surface(g) = &self.shape {
                g.lowest_raw_gap(self.wheel_radius, &self.rail, s, x, yl) - r
            } else {
                let mut m = f64::INFINITY;
                let w = self.lateral_half_width().min(yl);
                if !self.rail.is_crown() {
                    return self.lowest_gap_profiles(s, r, x, w);
                }
                for k in 0..=32 {
                    let y = w * k as f64 / 32.0;
                    m = m.min(self.raw_gap(&self.section(y), s, x, y) - r);
                }
                m
            }
        }
    }

    fn sublevel(
        &self,
        s: f64,
        approach: f64,
        with_y: bool,
        from_first_contact: bool,
    ) -> Result<Sublevel> {
        if !s.is_finite() {
            return Err(Error::invalid("s", s, "a finite flat position"));
        }
        // `from_first_contact`: the first contact point, which lies in the set (its gap is
        // zero), finds a set too narrow for the samples. Without it such a set is the whole
        // range: the answer the basin intervals keep, the one `basin_outside_at` (which samples
        // only outside a window) agrees with.
        let (r, x0, y0) = self.first_contact(s);
        let (xl, yl) = self.sublevel_range(s, r, approach)?;
        let gx = self.lowest_gap(s, r, yl);
        let hint = from_first_contact.then_some(x0);
        let iv = sublevel_intervals(&gx, -xl, xl, approach, SUBLEVEL_SAMPLES, hint);
        if !with_y {
            return Ok((iv, 0.0, 0.0));
        }
        if !self.rail.is_crown() {
            let (y_min, y_max) = self.lateral_sublevel_profiles(s, (r, y0), approach, yl)?;
            return Ok((iv, y_min, y_max));
        }
        let y_max = if let FlatShape::Surface(g) = &self.shape {
            g.lateral_extent(self.wheel_radius, &self.rail, s, (r, y0), approach)
                .min(yl)
        } else {
            let gy = |y: f64| -> f64 { self.section_irregularity(s, y).0 + self.rail.drop(y) - r };
            // The lowest gap of a section rises with |y| for the shapes of this module.
            sublevel_intervals(&gy, 0.0, yl, approach, 16, None)
                .last()
                .map_or(yl, |v| v.1)
        };
        Ok((iv, -y_max, y_max))
    }
}

#[cfg(test)]
mod tests;
