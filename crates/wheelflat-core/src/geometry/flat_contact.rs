//! Normal contact of a flat wheel on the rail, on a potential contact area (PCA) fitted to the
//! contact area (paper, section 5: "a grid of 50 x 50 elements fitted to the contact area").
//!
//! For flat position `s` and force `F` the gap `h(x, y)` of [`WheelFlat`] is solved with Kalker's
//! normal contact problem ([`crate::contact`]); the approach is measured from the first contact
//! of the rigid bodies (`min h = 0`), so it adds to the irregularity `r(s)` in the dynamics.
//!
//! Sizing of the PCA, so that it contains the contact at the force asked for, never clipping it:
//!
//! 1. first guess: the window of `{h < delta}` with `delta` the round wheel's Hertz approach (in
//!    contact `h = delta - u` with the deflection `u > 0`, so the contact lies inside the window of
//!    `{h < delta}` at the true approach), or the previous force's contact area grown by the Hertz
//!    law `F^(1/3)` when the caller supplies it (tables, warm start along the force axis);
//! 2. solve; if the contact reaches the PCA border (`Error::PcaTooSmall`) the PCA grows by 1.6x and
//!    the solve is repeated; so does it when `{h < delta}` of the solved approach has a basin of
//!    its own outside the PCA (a flat shorter than its convexity limit can touch in two places);
//! 3. fit: the PCA is shrunk to the bounding box of the contact elements grown by `margin`
//!    (relative) plus `margin_elements` elements, and solved again, until the PCA fits;
//!    a refit that clips the contact doubles the margins.
//!
//! Influence kernels are cached by the element aspect ratio `dx / dy`, quantised to `2^(k/16)`
//! (the window is widened by at most 2.2 % in one direction to match): Love's coefficients are
//! homogeneous of degree one in the lengths, so a grid `lambda` times larger is the cached grid
//! solved for `F / lambda`, with pressures `p / lambda` and areas `lambda^2 A` (exact up to
//! round-off). All work buffers are reused: a solve allocates only its result.

use super::flat::{Pca, WheelFlat, Window};
use crate::contact::{hertz, Grid, Load, NormalSolver, SolveOptions};
use crate::error::{check_non_negative, check_positive, Error, Result};

/// Quantisation steps per octave of the element aspect ratio.
const ASPECT_STEPS: f64 = 16.0;
/// Element width of the cached base grids (m).
const BASE_DY: f64 = 1e-3;

/// Options of the flat contact solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatContactOptions {
    /// Elements along x.
    pub nx: usize,
    /// Elements along y.
    pub ny: usize,
    /// Combined modulus E* (Pa).
    pub e_star: f64,
    /// Options of each normal solve.
    pub solve: SolveOptions,
    /// Relative margin of the fitted PCA around the contact area.
    pub margin: f64,
    /// Extra margin in elements around the contact area (each side).
    pub margin_elements: f64,
    /// A PCA looser than this fraction of the fitted one (in x or y) is refitted.
    pub refit_slack: f64,
    /// Largest number of normal solves per call.
    pub max_solves: usize,
}

impl Default for FlatContactOptions {
    fn default() -> Self {
        FlatContactOptions {
            nx: 50,
            ny: 50,
            e_star: 210e9 / (2.0 * (1.0 - 0.09)),
            solve: SolveOptions::default(),
            margin: 0.04,
            margin_elements: 1.0,
            refit_slack: 0.12,
            max_solves: 12,
        }
    }
}

impl FlatContactOptions {
    fn validate(&self) -> Result<()> {
        if self.nx < 4 {
            return Err(Error::invalid("nx", self.nx, "at least 4 elements"));
        }
        if self.ny < 4 {
            return Err(Error::invalid("ny", self.ny, "at least 4 elements"));
        }
        crate::contact::check_grid_size(self.nx, self.ny)?;
        check_positive("e_star", self.e_star)?;
        check_non_negative("margin", self.margin)?;
        check_non_negative("margin_elements", self.margin_elements)?;
        if !(self.refit_slack.is_finite() && self.refit_slack > 0.0 && self.refit_slack < 1.0) {
            return Err(Error::invalid(
                "refit_slack",
                self.refit_slack,
                "a fraction in (0, 1)",
            ));
        }
        if self.max_solves < 2 {
            return Err(Error::invalid("max_solves", self.max_solves, "at least 2"));
        }
        Ok(())
    }
}

/// Contact of a flat at one position and force.
#[derive(Clone, Debug, PartialEq)]
pub struct FlatContact {
    /// Flat position s (m).
    pub position: f64,
    /// Rigid approach from the first contact, delta (m).
    pub approach: f64,
    /// Normal force (N).
    pub force: f64,
    /// Area of the elements in contact (m^2).
    pub contact_area: f64,
    /// Largest element pressure (Pa).
    pub peak_pressure: f64,
    /// The PCA of the accepted solve.
    pub pca: Pca,
    /// Pressure per element (Pa), `k = i * ny + j`.
    pub pressure: Vec<f64>,
    /// Bounding box of the elements in contact (their outer edges).
    pub contact: Window,
    /// Iterations of the accepted solve.
    pub iterations: usize,
    /// Normal solves spent (including refits and retries).
    pub solves: usize,
}

/// Reusable solver of flat contacts (kernels, gap and warm-start buffers kept between calls).
pub struct FlatContactSolver {
    opts: FlatContactOptions,
    kernels: Vec<(i64, NormalSolver)>,
    gap: Vec<f64>,
    warm: Vec<f64>,
}

fn contact_box(pca: &Pca, pressure: &[f64]) -> Option<Window> {
    let mut w: Option<Window> = None;
    for i in 0..pca.nx {
        for j in 0..pca.ny {
            if pressure[i * pca.ny + j] > 0.0 {
                let (x, y) = (pca.x(i), pca.y(j));
                let e = Window {
                    x_min: x - 0.5 * pca.dx,
                    x_max: x + 0.5 * pca.dx,
                    y_min: y - 0.5 * pca.dy,
                    y_max: y + 0.5 * pca.dy,
                };
                w = Some(w.map_or(e, |w| w.union(&e)));
            }
        }
    }
    w
}

/// Bilinear interpolation of `p` (on `from`) at the element centres of `to`, times `scale`;
/// zero outside `from`.
fn interpolate(from: &Pca, p: &[f64], to: &Pca, scale: f64, out: &mut [f64]) {
    let fx = |x: f64| (x - from.x0) / from.dx + 0.5 * (from.nx as f64 - 1.0);
    let fy = |y: f64| (y - from.y0) / from.dy + 0.5 * (from.ny as f64 - 1.0);
    for i in 0..to.nx {
        let u = fx(to.x(i));
        for j in 0..to.ny {
            let v = fy(to.y(j));
            let k = i * to.ny + j;
            out[k] = 0.0;
            if u < 0.0 || v < 0.0 || u > (from.nx - 1) as f64 || v > (from.ny - 1) as f64 {
                continue;
            }
            let (i0, j0) = (u.floor() as usize, v.floor() as usize);
            let (i1, j1) = ((i0 + 1).min(from.nx - 1), (j0 + 1).min(from.ny - 1));
            let (tu, tv) = (u - i0 as f64, v - j0 as f64);
            let at = |a: usize, b: usize| p[a * from.ny + b];
            let val = (1.0 - tu) * ((1.0 - tv) * at(i0, j0) + tv * at(i0, j1))
                + tu * ((1.0 - tv) * at(i1, j0) + tv * at(i1, j1));
            out[k] = scale * val.max(0.0);
        }
    }
}

impl FlatContactSolver {
    /// A solver for the given options.
    pub fn new(opts: FlatContactOptions) -> Result<Self> {
        opts.validate()?;
        let n = opts.nx * opts.ny;
        Ok(FlatContactSolver {
            opts,
            kernels: Vec::new(),
            gap: vec![0.0; n],
            warm: vec![0.0; n],
        })
    }

    /// The options.
    pub fn options(&self) -> &FlatContactOptions {
        &self.opts
    }

    /// The window widened in one direction so that `dx / dy` is a cached ratio; its key.
    fn quantise(&self, w: &Window) -> (Window, i64) {
        let (nx, ny) = (self.opts.nx as f64, self.opts.ny as f64);
        let (lx, ly) = (w.x_max - w.x_min, w.y_max - w.y_min);
        let rho = (lx / nx) / (ly / ny);
        let k = (rho.log2() * ASPECT_STEPS).round() as i64;
        let rho_q = (k as f64 / ASPECT_STEPS).exp2();
        let (cx, cy) = (0.5 * (w.x_min + w.x_max), 0.5 * (w.y_min + w.y_max));
        // Never narrow (that could clip the contact): widen x when the cached ratio is larger,
        // y when it is smaller.
        let (hx, hy) = if rho_q >= rho {
            (0.5 * lx * rho_q / rho, 0.5 * ly)
        } else {
            (0.5 * lx, 0.5 * ly * rho / rho_q)
        };
        (
            Window {
                x_min: cx - hx,
                x_max: cx + hx,
                y_min: cy - hy,
                y_max: cy + hy,
            },
            k,
        )
    }

    /// The cached solver for the aspect ratio of `pca` (a PCA this solver fitted: its
    /// `dx / dy` is one of the quantised ratios), on the base grid of that ratio, and the scale
    /// `lambda = pca.dy / base dy`. Influence coefficients grow with the element size, so on the
    /// base grid the same gap and approach are met by pressures `lambda` times those on `pca`,
    /// forces `1 / lambda` times, and a series compliance (m/N) enters `lambda` times.
    pub(crate) fn base_solver(&mut self, pca: &Pca) -> Result<(&mut NormalSolver, f64)> {
        let key = ((pca.dx / pca.dy).log2() * ASPECT_STEPS).round() as i64;
        let lambda = pca.dy / BASE_DY;
        Ok((self.solver(key)?, lambda))
    }

    fn solver(&mut self, key: i64) -> Result<&mut NormalSolver> {
        let pos = match self.kernels.iter().position(|(k, _)| *k == key) {
            Some(p) => p,
            None => {
                let dx = (key as f64 / ASPECT_STEPS).exp2() * BASE_DY;
                let grid = Grid::new(self.opts.nx, self.opts.ny, dx, BASE_DY)?;
                self.kernels
                    .push((key, NormalSolver::new(grid, self.opts.e_star)?));
                self.kernels.len() - 1
            }
        };
        Ok(&mut self.kernels[pos].1)
    }

    /// One normal solve of flat position `s` at `force` on the PCA covering `window`.
    fn solve_on(
        &mut self,
        flat: &WheelFlat,
        s: f64,
        load: Load,
        window: &Window,
        warm: Option<&FlatContact>,
    ) -> Result<FlatContact> {
        let (w, key) = self.quantise(window);
        let pca = Pca::from_window(&w, self.opts.nx, self.opts.ny)?;
        let mut gap = std::mem::take(&mut self.gap);
        let mut init = std::mem::take(&mut self.warm);
        let res = (|| {
            flat.gap_into(s, &pca, &mut gap)?;
            let lambda = pca.dy / BASE_DY;
            let has_warm = if let Some(p) = warm {
                // Base-grid pressures are lambda p; scale the previous field to the new load.
                let ratio = match load {
                    Load::Force(f) => f / p.force,
                    Load::Approach(d) => (d / p.approach).max(0.0).powf(1.5),
                };
                interpolate(&p.pca, &p.pressure, &pca, lambda * ratio, &mut init);
                init.iter().any(|&v| v > 0.0)
            } else {
                false
            };
            let opts = self.opts.solve;
            let solver = self.solver(key)?;
            let base_load = match load {
                Load::Force(f) => Load::Force(f / lambda),
                approach => approach,
            };
            let sol = solver.solve(
                &gap,
                base_load,
                &opts,
                if has_warm { Some(&init) } else { None },
            )?;
            let mut pressure = sol.pressure;
            pressure.iter_mut().for_each(|p| *p /= lambda);
            let contact = match (contact_box(&pca, &pressure), load) {
                (Some(c), _) => c,
                // A prescribed approach below the gap at every element centre: at this PCA's
                // resolution the bodies do not touch, and the force is zero (the solver's own
                // answer, not a failure).
                (None, Load::Approach(_)) if sol.force == 0.0 => pca.window(),
                (None, _) => {
                    return Err(Error::NotConverged {
                        solver: "flat contact (no element in contact)".into(),
                        iterations: sol.iterations,
                        residual: f64::INFINITY,
                        tol: opts.tol,
                    })
                }
            };
            Ok(FlatContact {
                position: s,
                approach: sol.approach,
                force: sol.force * lambda,
                contact_area: sol.contact_area * lambda * lambda,
                peak_pressure: pressure.iter().cloned().fold(0.0, f64::max),
                pca,
                pressure,
                contact,
                iterations: sol.iterations,
                solves: 1,
            })
        })();
        self.gap = gap;
        self.warm = init;
        res
    }

    /// The contact of `flat` at position `s` under `force` on a fitted PCA. `previous`, a solution
    /// at the same position and a nearby force, seeds the PCA and warm-starts the solve.
    pub fn solve(
        &mut self,
        flat: &WheelFlat,
        s: f64,
        force: f64,
        previous: Option<&FlatContact>,
    ) -> Result<FlatContact> {
        match previous {
            Some(p) => self.solve_with_history(flat, s, force, std::slice::from_ref(p)),
            None => self.solve_with_history(flat, s, force, &[]),
        }
    }

    /// As [`FlatContactSolver::solve`], with the solutions at the same position and lower forces
    /// in ascending force order (the last two are used): each edge of the contact area is
    /// extrapolated in `log F` to predict the PCA, so that a table needs about one solve per entry.
    pub fn solve_with_history(
        &mut self,
        flat: &WheelFlat,
        s: f64,
        force: f64,
        history: &[FlatContact],
    ) -> Result<FlatContact> {
        check_positive("force", force)?;
        if !s.is_finite() {
            return Err(Error::invalid("s", s, "a finite flat position"));
        }
        let opts = self.opts;
        let load = Load::Force(force);
        let usable = |p: &&FlatContact| p.position == s && p.force > 0.0;
        let previous = history.last().filter(usable);
        let before = if history.len() >= 2 {
            history.get(history.len() - 2).filter(usable)
        } else {
            None
        };
        let window = match previous {
            Some(p) => {
                // Hertz growth F^(1/3) about the contact centre, at least the previous contact.
                let g = (force / p.force).powf(1.0 / 3.0).max(1.0);
                let mut pred = p.contact.scaled(g);
                if let Some(q) = before.filter(|q| q.force < p.force) {
                    // Each edge extrapolated linearly in log F (the contact grows unevenly near
                    // the flat's edges, where the wheel rolls onto the flat).
                    let t = (force / p.force).ln() / (p.force / q.force).ln();
                    if t > 0.0 {
                        let ext = |e1: f64, e0: f64| e1 + (e1 - e0) * t;
                        let (a, b) = (&p.contact, &q.contact);
                        pred.x_min = pred.x_min.min(ext(a.x_min, b.x_min));
                        pred.x_max = pred.x_max.max(ext(a.x_max, b.x_max));
                        pred.y_min = pred.y_min.min(ext(a.y_min, b.y_min));
                        pred.y_max = pred.y_max.max(ext(a.y_max, b.y_max));
                    }
                }
                // A contact that no longer grows (a level, conformal one) can be predicted
                // past the contact plane: kept inside it.
                flat.clamp_window(self.fitted(&pred, &p.pca, 1.0))
            }
            None => {
                let hz = hertz(
                    force,
                    0.5 / flat.wheel_radius(),
                    0.5 / flat.rail_term().lateral_radius(),
                    opts.e_star,
                )?;
                flat.contact_window(s, hz.approach)?
                    .scaled(1.0 + opts.margin)
            }
        };
        self.fit_loop(flat, s, load, window, previous.cloned())
    }

    /// The contact of `flat` at position `s` at the rigid `approach` (m, > 0) on a fitted PCA,
    /// for a displacement-driven caller (the dynamics knows the approach, not the force). The
    /// first PCA covers `{h < approach}`, which holds the contact; it is then fitted as for a
    /// prescribed force. `previous` warm-starts the solve.
    pub fn solve_approach(
        &mut self,
        flat: &WheelFlat,
        s: f64,
        approach: f64,
        previous: Option<&FlatContact>,
    ) -> Result<FlatContact> {
        check_positive("approach", approach)?;
        if !s.is_finite() {
            return Err(Error::invalid("s", s, "a finite flat position"));
        }
        // The sampled window, with which `wheelflat reproduce`'s in-loop Kalker runs were
        // computed: at an approach too small for the samples (the first instants of a landing)
        // its first PCA spans the whole range. Three of those 80 runs meet one; the window about
        // the first contact point moves their peaks by 1.7e-7 at most.
        let window = flat
            .contact_window_sampled(s, approach)?
            .scaled(1.0 + self.opts.margin);
        let previous = previous.filter(|p| p.position == s && p.approach > 0.0);
        self.fit_loop(flat, s, Load::Approach(approach), window, previous.cloned())
    }

    fn fit_loop(
        &mut self,
        flat: &WheelFlat,
        s: f64,
        load: Load,
        mut window: Window,
        mut warm: Option<FlatContact>,
    ) -> Result<FlatContact> {
        let opts = self.opts;
        let mut boost = 1.0;
        let mut solves = 0;
        let mut basins: Option<(f64, f64)> = None;
        let mut last_err = None;
        // The valid solution on the finest PCA so far: when the refits do not settle (a
        // non-convex contact whose box changes with the resolution), it is the answer. Its PCA
        // holds the whole contact; only its resolution is below the fit's target.
        let mut finest: Option<FlatContact> = None;
        while solves < opts.max_solves {
            solves += 1;
            match self.solve_on(flat, s, load, &window, warm.as_ref()) {
                Err(Error::PcaTooSmall { detail }) => {
                    // Grown in both directions, but never past the contact plane's limit.
                    window = flat.clamp_window(window.scaled(1.6));
                    boost *= 2.0;
                    last_err = Some(Error::PcaTooSmall { detail });
                }
                Err(e) => return Err(e),
                Ok(mut sol) if sol.force == 0.0 => {
                    // No contact at this approach: nothing to fit the PCA to.
                    sol.solves = solves;
                    return Ok(sol);
                }
                Ok(mut sol) => {
                    let pca_w = sol.pca.window();
                    let mut target = self.fitted(&sol.contact, &sol.pca, boost);
                    // A basin of {h < delta} apart from the contact could carry contact of its
                    // own: it stays in the PCA (also when fitting, else the fit would drop it),
                    // and once seen it stays for good: near the threshold a coarser PCA's
                    // slightly lower approach would hide it and the fit would oscillate.
                    for (a, b) in flat.sublevel_intervals(s, sol.approach)? {
                        if b < sol.contact.x_min || a > sol.contact.x_max {
                            basins = Some(basins.map_or((a, b), |(lo, hi)| (lo.min(a), hi.max(b))));
                        }
                    }
                    if let Some((lo, hi)) = basins {
                        target.x_min = target.x_min.min(lo);
                        target.x_max = target.x_max.max(hi);
                        if lo < pca_w.x_min || hi > pca_w.x_max {
                            window = target.union(&pca_w);
                            warm = Some(sol);
                            continue;
                        }
                    }
                    let loose = |t: f64, p: f64| t < (1.0 - opts.refit_slack) * p;
                    let (tx, ty) = (target.x_max - target.x_min, target.y_max - target.y_min);
                    let (px, py) = (pca_w.x_max - pca_w.x_min, pca_w.y_max - pca_w.y_min);
                    if (loose(tx, px) || loose(ty, py)) && solves < opts.max_solves {
                        let area = |c: &FlatContact| c.pca.dx * c.pca.dy;
                        if finest.as_ref().is_none_or(|f| area(&sol) < area(f)) {
                            finest = Some(sol.clone());
                        }
                        window = target;
                        warm = Some(sol);
                        continue;
                    }
                    sol.solves = solves;
                    return Ok(sol);
                }
            }
        }
        if let Some(mut sol) = finest {
            sol.solves = solves;
            return Ok(sol);
        }
        Err(last_err.unwrap_or(Error::NotConverged {
            solver: "flat contact PCA fit".into(),
            iterations: solves,
            residual: f64::NAN,
            tol: opts.refit_slack,
        }))
    }

    /// The contact box grown by the margins (times `boost`), in elements of `pca`.
    fn fitted(&self, contact: &Window, pca: &Pca, boost: f64) -> Window {
        let m = 1.0 + self.opts.margin * boost;
        let e = self.opts.margin_elements * boost;
        let (cx, cy) = (
            0.5 * (contact.x_min + contact.x_max),
            0.5 * (contact.y_min + contact.y_max),
        );
        let hx = 0.5 * (contact.x_max - contact.x_min) * m + e * pca.dx;
        let hy = 0.5 * (contact.y_max - contact.y_min) * m + e * pca.dy;
        Window {
            x_min: cx - hx,
            x_max: cx + hx,
            y_min: cy - hy,
            y_max: cy + hy,
        }
    }
}

/// The contact table of `flat`: for every position, the contacts at every force (ascending),
/// each warm-started from the previous force. Positions run in parallel on rayon; every
/// position's results depend only on its own inputs, so they are the same whatever the number
/// of threads. An error at one force ends that position's row (its `Err`).
pub fn contact_table(
    flat: &WheelFlat,
    positions: &[f64],
    forces: &[f64],
    opts: &FlatContactOptions,
) -> Result<Vec<Result<Vec<FlatContact>>>> {
    contact_table_cancellable(flat, positions, forces, opts, &crate::cancel::NEVER)
}

/// [`contact_table`], stopping early when `cancel` is set: every row not yet started then
/// gets [`Error::Interrupted`].
pub fn contact_table_cancellable(
    flat: &WheelFlat,
    positions: &[f64],
    forces: &[f64],
    opts: &FlatContactOptions,
    cancel: &crate::cancel::Cancel,
) -> Result<Vec<Result<Vec<FlatContact>>>> {
    use rayon::prelude::*;
    opts.validate()?;
    crate::error::check_finite_slice("positions", positions)?;
    if forces.is_empty() {
        return Err(Error::invalid(
            "forces",
            "an empty array",
            "at least one force",
        ));
    }
    for (k, &f) in forces.iter().enumerate() {
        check_positive(&format!("forces[{k}]"), f)?;
        if k > 0 && f <= forces[k - 1] {
            return Err(Error::invalid(
                format!("forces[{k}]"),
                f,
                "strictly increasing forces",
            ));
        }
    }
    // The rows are kept whole until the last one is done.
    crate::limits::check_memory(
        "positions x forces",
        &format!("{} x {} contacts", positions.len(), forces.len()),
        positions.len() as f64 * forces.len() as f64 * std::mem::size_of::<FlatContact>() as f64,
        "compute the table in chunks of positions",
    )?;
    Ok(positions
        .par_iter()
        .map_init(
            || FlatContactSolver::new(*opts),
            |solver, &s| {
                cancel.check("contact table")?;
                let solver = solver.as_mut().map_err(|e| e.clone())?;
                let mut row: Vec<FlatContact> = Vec::with_capacity(forces.len());
                for &f in forces {
                    let from = row.len().saturating_sub(2);
                    let c = solver.solve_with_history(flat, s, f, &row[from..])?;
                    row.push(c);
                }
                Ok(row)
            },
        )
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::FlatShape;

    /// The fresh flat of the benchmarks (Lo = 50 mm on R = 0.5 m, crowned rail 0.3 m).
    fn fresh() -> WheelFlat {
        WheelFlat::new(
            FlatShape::fresh_from_length(0.05, 0.5).expect("ok"),
            0.5,
            0.3,
            true,
        )
        .expect("ok")
    }

    fn opts() -> FlatContactOptions {
        FlatContactOptions {
            solve: SolveOptions {
                tol: 1e-9,
                ..SolveOptions::default()
            },
            ..FlatContactOptions::default()
        }
    }

    #[test]
    fn far_from_the_flat_is_hertz() {
        let flat = fresh();
        let mut solver = FlatContactSolver::new(opts()).expect("ok");
        let c = solver.solve(&flat, 0.06, 100e3, None).expect("solves");
        let h = hertz(100e3, 1.0, 0.5 / 0.3, opts().e_star).expect("ok");
        assert!(
            (c.approach / h.approach - 1.0).abs() < 1e-3,
            "{} vs {}",
            c.approach,
            h.approach
        );
        // The fitted PCA hugs the contact: half-widths near a, b (plus the margins).
        let w = c.pca.window();
        assert!(w.x_max < 1.25 * h.a && w.x_max > h.a, "{:?} a={}", w, h.a);
        assert!(w.y_max < 1.25 * h.b && w.y_max > h.b, "{:?} b={}", w, h.b);
        assert!((c.force - 100e3).abs() < 1e-6 * 100e3);
    }

    #[test]
    fn approach_driven_solve_inverts_the_force_driven_one() {
        let flat = fresh();
        let mut solver = FlatContactSolver::new(opts()).expect("ok");
        for &s in &[0.0, 0.012, 0.024, 0.06] {
            let c = solver.solve(&flat, s, 100e3, None).expect("solves");
            let d = solver
                .solve_approach(&flat, s, c.approach, None)
                .expect("solves");
            // Both fit their PCA to the same contact; the discretisations differ by the fit.
            assert!((d.force / 100e3 - 1.0).abs() < 2e-3, "s={s}: {}", d.force);
        }
    }

    #[test]
    fn two_basins_near_the_threshold_do_not_make_the_fit_oscillate() {
        // A cosine flat shorter than its convexity limit touches in two places; at this position
        // and force the second basin is just at the approach, seen on a fine PCA, not a coarse one.
        let d = crate::geometry::fresh_depth(0.05, 0.5);
        let flat = WheelFlat::new(
            FlatShape::Cosine {
                depth: d,
                length: 0.05,
            },
            0.5,
            0.3,
            true,
        )
        .expect("ok");
        let mut solver = FlatContactSolver::new(opts()).expect("ok");
        let c = solver
            .solve(&flat, 0.001953125, 156167.0, None)
            .expect("fits");
        assert!(c.solves <= 4, "{} solves", c.solves);
        // The PCA keeps the second basin (x > 0) although it carries no contact.
        assert!(c.pca.window().x_max > 0.015);
    }

    #[test]
    fn table_rows_warm_started_and_monotone() {
        let flat = fresh();
        let forces = [20e3, 60e3, 100e3, 200e3];
        let rows = contact_table(&flat, &[-0.02, 0.0, 0.015], &forces, &opts()).expect("ok");
        for row in rows {
            let row = row.expect("solves");
            for w in row.windows(2) {
                assert!(w[1].approach > w[0].approach);
            }
        }
    }
}
