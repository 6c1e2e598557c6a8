//! Sleeper modes: a free-free Timoshenko beam (rigid heave and pitch plus flexural modes).
//!
//! The free-free Timoshenko frequency equation has no closed form with simple mode shapes (it
//! changes form above the shear cut-off and its modes mix hyperbolic and trigonometric terms with
//! ill-conditioned coefficients), so the modes are computed numerically from a fine finite-element
//! model of the same beam, which is robust and converges to the Timoshenko solution:
//!
//! - two-node elements with independent linear interpolation of deflection `w` and rotation
//!   `psi`; bending energy `E I psi'^2`, shear energy `kappa G A (w' - psi)^2` integrated at the
//!   element midpoint (one-point "reduced" integration, which removes shear locking and makes the
//!   rigid modes exact: `w = a + b x, psi = b` has zero strain energy);
//! - lumped (diagonal) mass: `rho A l / 2` and `rho I l / 2` at each element end, so that the
//!   generalised eigenproblem `K phi = w^2 M phi` becomes the symmetric standard problem of
//!   `M^-1/2 K M^-1/2`, solved by nalgebra's symmetric eigensolver;
//! - eigenvectors are mass-normalised (`phi^T M phi = 1`), the two zero-frequency modes span the
//!   rigid heave and pitch, and modes are kept up to the user's frequency limit.
//!
//! The element is first-order accurate per element in strain, so frequencies converge as
//! `O(h^2)`; with the default 160 elements on a 2.6 m sleeper the modes up to 3 kHz are within
//! about 0.1 % (checked in the tests against the closed-form simply supported Timoshenko beam and
//! the free-free Euler-Bernoulli roots `beta L = 4.7300, 7.8532`). Mode shapes between nodes are
//! linearly interpolated, consistent with the elements.

use crate::error::{check_non_negative, check_positive, Error, Result};
use faer::Mat;

/// How the sleepers are modelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SleeperModel {
    /// Free-free Timoshenko beam: rigid heave and pitch plus flexural modes up to the limit.
    Flexible,
    /// Rigid beam: heave and pitch only (a rigid mass with its pitch inertia).
    Rigid,
}

/// Sleeper properties.
#[derive(Clone, Debug, PartialEq)]
pub struct SleeperParams {
    /// Beam model.
    pub model: SleeperModel,
    /// Length (m).
    pub length: f64,
    /// Young's modulus (Pa).
    pub young: f64,
    /// Shear modulus (Pa).
    pub shear_modulus: f64,
    /// Density (kg/m^3).
    pub density: f64,
    /// Cross-section area (m^2).
    pub area: f64,
    /// Second moment of area for vertical bending (m^4).
    pub inertia: f64,
    /// Timoshenko shear coefficient (-).
    pub shear_coefficient: f64,
    /// Modal damping ratio of the flexural modes (-).
    pub damping_ratio: f64,
    /// Frequency limit of the kept flexural modes (Hz).
    pub max_frequency: f64,
    /// Number of finite elements of the modal computation.
    pub n_elements: usize,
    /// Add the two static-correction (residual attachment) modes for the rail-seat loads.
    pub static_correction: bool,
}

impl SleeperParams {
    /// Hardwood sleeper of Case A (reconstruction, parameters reference).
    pub fn wooden() -> Self {
        SleeperParams {
            model: SleeperModel::Flexible,
            length: 2.6,
            young: 10e9,
            shear_modulus: 0.7e9,
            density: 800.0,
            area: 0.25 * 0.15,
            inertia: 0.25 * 0.15f64.powi(3) / 12.0,
            shear_coefficient: 5.0 / 6.0,
            damping_ratio: 0.03,
            max_frequency: 3000.0,
            n_elements: 160,
            static_correction: true,
        }
    }

    /// Concrete monoblock sleeper of Case B (reconstruction, parameters reference).
    pub fn concrete() -> Self {
        SleeperParams {
            model: SleeperModel::Flexible,
            length: 2.6,
            young: 38e9,
            shear_modulus: 16e9,
            density: 2500.0,
            area: 0.0385,
            inertia: 1.1e-4,
            shear_coefficient: 5.0 / 6.0,
            damping_ratio: 0.02,
            max_frequency: 3000.0,
            n_elements: 160,
            static_correction: true,
        }
    }

    /// Mass of one sleeper (kg).
    pub fn mass(&self) -> f64 {
        self.density * self.area * self.length
    }

    /// The element model of this sleeper's beam.
    pub(crate) fn beam_fe(&self) -> BeamFe {
        beam_fe(
            self.length,
            self.n_elements,
            self.young * self.inertia,
            self.shear_coefficient * self.shear_modulus * self.area,
            self.density * self.area,
            self.density * self.inertia,
        )
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        check_positive("sleeper.length", self.length)?;
        check_positive("sleeper.young", self.young)?;
        check_positive("sleeper.shear_modulus", self.shear_modulus)?;
        check_positive("sleeper.density", self.density)?;
        check_positive("sleeper.area", self.area)?;
        check_positive("sleeper.inertia", self.inertia)?;
        check_positive("sleeper.shear_coefficient", self.shear_coefficient)?;
        check_non_negative("sleeper.damping_ratio", self.damping_ratio)?;
        if self.damping_ratio >= 1.0 {
            return Err(Error::invalid(
                "sleeper.damping_ratio",
                self.damping_ratio,
                "a damping ratio in [0, 1)",
            ));
        }
        check_positive("sleeper.max_frequency", self.max_frequency)?;
        if !(8..=2000).contains(&self.n_elements) {
            return Err(Error::invalid(
                "sleeper.n_elements",
                self.n_elements,
                "an integer in [8, 2000]",
            ));
        }
        Ok(())
    }
}

/// Finite-element stiffness and lumped mass of a Timoshenko beam (DOFs `w_i, psi_i` per node).
pub(crate) struct BeamFe {
    pub n_nodes: usize,
    pub stiffness: Mat<f64>,
    pub mass: Vec<f64>,
    pub h: f64,
}

pub(crate) fn beam_fe(
    length: f64,
    n_el: usize,
    ei: f64,
    kga: f64,
    rho_a: f64,
    rho_i: f64,
) -> BeamFe {
    let n_nodes = n_el + 1;
    let n = 2 * n_nodes;
    let h = length / n_el as f64;
    let mut k = Mat::<f64>::zeros(n, n);
    let mut m = vec![0.0; n];
    // Shear strain at the midpoint: gamma = (w2 - w1)/h - (psi1 + psi2)/2.
    let b = [-1.0 / h, -0.5, 1.0 / h, -0.5];
    for e in 0..n_el {
        let dofs = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3];
        for i in 0..4 {
            for j in 0..4 {
                k[(dofs[i], dofs[j])] += kga * h * b[i] * b[j];
            }
        }
        let kb = ei / h;
        k[(dofs[1], dofs[1])] += kb;
        k[(dofs[3], dofs[3])] += kb;
        k[(dofs[1], dofs[3])] -= kb;
        k[(dofs[3], dofs[1])] -= kb;
        m[dofs[0]] += rho_a * h / 2.0;
        m[dofs[2]] += rho_a * h / 2.0;
        m[dofs[1]] += rho_i * h / 2.0;
        m[dofs[3]] += rho_i * h / 2.0;
    }
    BeamFe {
        n_nodes,
        stiffness: k,
        mass: m,
        h,
    }
}

/// Eigen-solution of the FE beam restricted to `dofs` (others clamped to zero): returns the
/// angular frequencies and the mass-normalised shapes (full DOF vectors), ascending.
pub(crate) fn beam_modes(fe: &BeamFe, dofs: &[usize]) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let n = dofs.len();
    let inv_sqrt_m: Vec<f64> = dofs.iter().map(|&d| 1.0 / fe.mass[d].sqrt()).collect();
    let a = nalgebra::DMatrix::<f64>::from_fn(n, n, |i, j| {
        fe.stiffness[(dofs[i], dofs[j])] * inv_sqrt_m[i] * inv_sqrt_m[j]
    });
    // nalgebra's symmetric QR iteration: serial, deterministic, and accurate for the small
    // eigenvalues of this widely spread spectrum.
    let evd =
        nalgebra::SymmetricEigen::try_new(a, 1e-14, 100_000).ok_or_else(|| Error::Integration {
            time: 0.0,
            detail: "sleeper eigenproblem did not converge".into(),
        })?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&x, &y| evd.eigenvalues[x].total_cmp(&evd.eigenvalues[y]));
    let mut omegas = Vec::with_capacity(n);
    let mut shapes = Vec::with_capacity(n);
    for &c in &order {
        omegas.push(evd.eigenvalues[c].max(0.0).sqrt());
        let mut full = vec![0.0; fe.mass.len()];
        for (i, &d) in dofs.iter().enumerate() {
            full[d] = evd.eigenvectors[(i, c)] * inv_sqrt_m[i];
        }
        shapes.push(full);
    }
    Ok((omegas, shapes))
}

/// The rigid modes of the element model, mass-normalised with its lumped mass: heave `w = c`,
/// `psi = 0`, and pitch about the centre `w = (x - L/2) c'`, `psi = c'` (no shear strain, no
/// bending: both in the null space of the stiffness exactly). They are mass-orthogonal to each
/// other (the lumped mass is symmetric about the centre) and to every flexural mode; heave is
/// symmetric and pitch antisymmetric about the centre.
fn rigid_fe_modes(fe: &BeamFe) -> [Vec<f64>; 2] {
    let n = fe.n_nodes;
    let centre = 0.5 * fe.h * (n - 1) as f64;
    let arm = |i: usize| i as f64 * fe.h - centre;
    let mass: f64 = (0..n).map(|i| fe.mass[2 * i]).sum();
    let inertia: f64 = (0..n)
        .map(|i| fe.mass[2 * i] * arm(i).powi(2) + fe.mass[2 * i + 1])
        .sum();
    let (ch, cp) = (1.0 / mass.sqrt(), 1.0 / inertia.sqrt());
    let mut heave = vec![0.0; 2 * n];
    let mut pitch = vec![0.0; 2 * n];
    for i in 0..n {
        heave[2 * i] = ch;
        pitch[2 * i] = arm(i) * cp;
        pitch[2 * i + 1] = cp;
    }
    [heave, pitch]
}

/// Static-correction modes: the static shapes of the sleeper on its ballast under equal and
/// opposite unit loads at the two rail seats, made mass-orthogonal to the kept modes and
/// mass-normalised. Kept modes are exact eigenvectors, so the new vectors are also
/// stiffness-orthogonal to them; the symmetric and the antisymmetric shape are mass- and
/// stiffness-orthogonal to each other by the mirror symmetry of the sleeper (seats and ballast
/// points placed symmetrically), so the two are the Rayleigh-Ritz modes of their span and the
/// modal equations stay uncoupled. With them in the basis the static response of the sleeper
/// to any rail-seat loads is exact, which restores the local flexibility under the seats that
/// the truncated modes leave out.
fn static_correction_modes(
    fe: &BeamFe,
    kept: &[Vec<f64>],
    seats: &[f64; 2],
    ballast: &[f64],
    kb: f64,
    locate: &dyn Fn(f64) -> (usize, f64),
) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    use nalgebra::DMatrix;
    let n = fe.mass.len();
    let k_fe = DMatrix::<f64>::from_fn(n, n, |i, j| fe.stiffness[(i, j)]);
    let mut kt = k_fe.clone();
    for &x in ballast {
        let (i, f) = locate(x);
        let (a, b) = (2 * i, 2 * i + 2);
        let wts = [(a, 1.0 - f), (b, f)];
        for &(p, wp) in &wts {
            for &(q, wq) in &wts {
                kt[(p, q)] += kb * wp * wq;
            }
        }
    }
    // Column 0: both seats pushed down; column 1: the seats pushed in opposite directions.
    let mut f = DMatrix::<f64>::zeros(n, 2);
    for (c, sign) in [(0, 1.0), (1, -1.0)] {
        for (r, &x) in seats.iter().enumerate() {
            let (i, w) = locate(x);
            let s = if r == 0 { 1.0 } else { sign };
            f[(2 * i, c)] += s * (1.0 - w);
            f[(2 * i + 2, c)] += s * w;
        }
    }
    let fail = || Error::Integration {
        time: 0.0,
        detail: "sleeper static correction: singular sleeper-on-ballast stiffness".into(),
    };
    let mut x = kt.lu().solve(&f).ok_or_else(fail)?;
    for c in 0..2 {
        for phi in kept {
            let proj: f64 = (0..n).map(|i| phi[i] * fe.mass[i] * x[(i, c)]).sum();
            for i in 0..n {
                x[(i, c)] -= proj * phi[i];
            }
        }
    }
    let kx = &k_fe * &x;
    let mut modes = Vec::with_capacity(2);
    for c in 0..2 {
        let m: f64 = (0..n).map(|i| x[(i, c)] * fe.mass[i] * x[(i, c)]).sum();
        let k: f64 = (0..n).map(|i| x[(i, c)] * kx[(i, c)]).sum();
        if !(m > 0.0 && m.is_finite() && k.is_finite()) {
            return Err(fail());
        }
        let scale = 1.0 / m.sqrt();
        let shape: Vec<f64> = (0..n).map(|i| x[(i, c)] * scale).collect();
        modes.push(((k / m).max(0.0).sqrt(), shape));
    }
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(modes.into_iter().unzip())
}

/// The kept modes of one sleeper, evaluated where forces act.
#[derive(Clone, Debug)]
pub struct SleeperModes {
    /// Angular frequencies (rad/s); the two rigid modes have exactly 0.
    pub omega: Vec<f64>,
    /// Modal damping ratio of each mode (0 for the rigid modes: their damping is the ballast's).
    pub damping_ratio: Vec<f64>,
    /// Deflection of each mode at the two rail seats: `seat[r][mode]`.
    pub seat: [Vec<f64>; 2],
    /// Deflection of each mode at the ballast points: `ballast[point][mode]`.
    pub ballast: Vec<Vec<f64>>,
    /// Positions of the ballast points along the sleeper (m from its left end).
    pub ballast_positions: Vec<f64>,
    /// Positions of the rail seats along the sleeper (m from its left end).
    pub seat_positions: [f64; 2],
    /// Where the track outputs read the sleeper: left seat, centre, right seat (m from its
    /// left end).
    pub output_positions: [f64; 3],
    /// Deflection of each mode at the output positions: `output_deflection[point][mode]`.
    pub output_deflection: [Vec<f64>; 3],
    /// Bending moment of each mode at the output positions (sagging positive, `-E I psi'`, from
    /// the element rotations, extrapolated linearly to the point from the two elements on each
    /// side and the two averaged), for the flexible sleeper; `None` for the rigid one (it does
    /// not bend).
    pub output_moment: Option<[Vec<f64>; 3]>,
    /// The mirror parity of each mode about the sleeper's centre (`1` symmetric, `-1`
    /// antisymmetric), when every mode has one; the seat and ballast values are then mirrored
    /// exactly (see `mirror_parity`).
    pub parity: Option<Vec<f64>>,
}

/// Relative tolerance of [`mirror_parity`]: far above the rounding of the element model's
/// modes (about `1e-11` of their largest value) and far below any real asymmetry.
const PARITY_TOL: f64 = 1e-8;

/// The mirror parity of every mode from its values at the two seats and the ballast points
/// (`values[point][mode]` with the points in mirrored pairs `b`, `n - 1 - b`), or `None` when a
/// mode is neither symmetric nor antisymmetric to [`PARITY_TOL`] of its largest value. With a
/// parity found, the values are replaced by their exactly mirrored parts (a change of the
/// order of the rounding error), so that a model may use the symmetry exactly.
fn mirror_parity(seat: &mut [Vec<f64>; 2], ballast: &mut [Vec<f64>]) -> Option<Vec<f64>> {
    let nm = seat[0].len();
    let nb = ballast.len();
    let mut signs = Vec::with_capacity(nm);
    for k in 0..nm {
        let scale = ballast
            .iter()
            .map(|b| b[k])
            .chain([seat[0][k], seat[1][k]])
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let fits = |sign: f64| {
            (seat[1][k] - sign * seat[0][k]).abs() <= PARITY_TOL * scale
                && (0..nb).all(|b| {
                    (ballast[nb - 1 - b][k] - sign * ballast[b][k]).abs() <= PARITY_TOL * scale
                })
        };
        signs.push(if fits(1.0) {
            1.0
        } else if fits(-1.0) {
            -1.0
        } else {
            return None;
        });
    }
    for (k, &sign) in signs.iter().enumerate() {
        let s0 = 0.5 * (seat[0][k] + sign * seat[1][k]);
        seat[0][k] = s0;
        seat[1][k] = sign * s0;
        for b in 0..nb.div_ceil(2) {
            let v = 0.5 * (ballast[b][k] + sign * ballast[nb - 1 - b][k]);
            ballast[b][k] = v;
            // The middle point of an odd count mirrors onto itself: 0 for an odd mode.
            ballast[nb - 1 - b][k] = sign * v;
        }
    }
    Some(signs)
}

/// The sleeper's output positions: left seat, centre, right seat (the seats are centred, so the
/// centre is half the sleeper length `length`).
fn output_positions(seats: &[f64; 2], length: f64) -> [f64; 3] {
    [seats[0], 0.5 * length, seats[1]]
}

impl SleeperModes {
    /// Modes of a sleeper carrying rail seats `gauge` apart (centred) and resting on
    /// `n_ballast` equally spaced ballast points (at the centres of equal cells).
    /// `ballast_point_stiffness` (N/m, each point) is only used by the static correction.
    pub fn new(
        p: &SleeperParams,
        gauge: f64,
        n_ballast: usize,
        ballast_point_stiffness: f64,
    ) -> Result<Self> {
        p.validate()?;
        check_positive("gauge", gauge)?;
        if gauge >= p.length {
            return Err(Error::invalid(
                "gauge",
                gauge,
                format!("a rail-seat spacing below the sleeper length {}", p.length),
            ));
        }
        if !(1..=200).contains(&n_ballast) {
            return Err(Error::invalid(
                "ballast.n_points",
                n_ballast,
                "an integer in [1, 200]",
            ));
        }
        let seat_positions = [0.5 * (p.length - gauge), 0.5 * (p.length + gauge)];
        let ballast_positions: Vec<f64> = (0..n_ballast)
            .map(|b| (b as f64 + 0.5) * p.length / n_ballast as f64)
            .collect();
        match p.model {
            SleeperModel::Rigid => {
                // Rigid beam: heave w = 1/sqrt(m); pitch w = (x - L/2) theta, psi = theta with
                // J = rho A L^3 / 12 + rho I L.
                let m = p.mass();
                let j = p.density * (p.area * p.length.powi(3) / 12.0 + p.inertia * p.length);
                let heave = move |_x: f64| 1.0 / m.sqrt();
                let pitch_l = p.length;
                let pitch = move |x: f64| (x - 0.5 * pitch_l) / j.sqrt();
                let eval = |x: f64| vec![heave(x), pitch(x)];
                Ok(Self::assemble(
                    vec![0.0, 0.0],
                    vec![0.0, 0.0],
                    &eval,
                    seat_positions,
                    ballast_positions,
                ))
            }
            SleeperModel::Flexible => {
                let fe = p.beam_fe();
                let dofs: Vec<usize> = (0..2 * fe.n_nodes).collect();
                let (om, sh) = beam_modes(&fe, &dofs)?;
                let w_max = 2.0 * std::f64::consts::PI * p.max_frequency;
                // The eigensolver returns some basis of the two-dimensional null space; the
                // exact heave and pitch of the element span the same space and keep the
                // mirror symmetry of the beam (see `rigid_fe_modes`).
                let mut keep_w = vec![0.0, 0.0];
                let mut keep_s = rigid_fe_modes(&fe).to_vec();
                for (i, (w, s)) in om.into_iter().zip(sh).enumerate() {
                    if i < 2 {
                        continue;
                    } else if w <= w_max {
                        keep_w.push(w);
                        keep_s.push(s);
                    }
                }
                let h = fe.h;
                let nn = fe.n_nodes;
                let ei = p.young * p.inertia;
                let locate = move |x: f64| {
                    let pos = (x / h).clamp(0.0, (nn - 1) as f64);
                    let i = (pos.floor() as usize).min(nn - 2);
                    (i, pos - i as f64)
                };
                if p.static_correction {
                    if n_ballast < 2 {
                        // One point at the centre leaves the sleeper on its ballast free to
                        // pitch: its static shape under opposite seat loads does not exist.
                        return Err(Error::invalid(
                            "ballast.n_points",
                            n_ballast,
                            "at least 2 with sleeper.static_correction (a single point leaves \
                             the sleeper free to pitch on the ballast)",
                        ));
                    }
                    let (w, s) = static_correction_modes(
                        &fe,
                        &keep_s,
                        &seat_positions,
                        &ballast_positions,
                        ballast_point_stiffness,
                        &locate,
                    )?;
                    keep_w.extend(w);
                    keep_s.extend(s);
                }
                let out_pos = output_positions(&seat_positions, p.length);
                // Element moments -E I (psi_{i+1} - psi_i) / h (exact at the element middles
                // for loads at the nodes), extrapolated linearly to `x` from the two elements on
                // each side of the element holding it, and the two extrapolations averaged: the
                // moment is linear between point loads, so each side is exact up to a kink at
                // `x` itself (a rail seat carries a point load).
                let moment_at = |s: &[f64], x: f64| -> f64 {
                    let elem = |e: usize| -ei * (s[2 * e + 3] - s[2 * e + 1]) / h;
                    let mid = |e: usize| (e as f64 + 0.5) * h;
                    let (e, _) = locate(x);
                    let line = |a: usize, b: usize| {
                        elem(b) + (elem(b) - elem(a)) * (x - mid(b)) / (mid(b) - mid(a))
                    };
                    let left = (e >= 2).then(|| line(e - 2, e - 1));
                    let right = (e + 3 < nn).then(|| line(e + 2, e + 1));
                    match (left, right) {
                        (Some(l), Some(r)) => 0.5 * (l + r),
                        (Some(v), None) | (None, Some(v)) => v,
                        (None, None) => elem(e),
                    }
                };
                let moments = out_pos.map(|x| keep_s.iter().map(|s| moment_at(s, x)).collect());
                // Linear interpolation of the nodal deflections, consistent with the elements.
                let eval = move |x: f64| {
                    let (i, f) = locate(x);
                    keep_s
                        .iter()
                        .map(|s| (1.0 - f) * s[2 * i] + f * s[2 * i + 2])
                        .collect::<Vec<f64>>()
                };
                let zeta: Vec<f64> = keep_w
                    .iter()
                    .map(|&w| if w > 0.0 { p.damping_ratio } else { 0.0 })
                    .collect();
                let mut modes =
                    Self::assemble(keep_w, zeta, &eval, seat_positions, ballast_positions);
                modes.output_moment = Some(moments);
                Ok(modes)
            }
        }
    }

    fn assemble(
        omega: Vec<f64>,
        damping_ratio: Vec<f64>,
        eval: &dyn Fn(f64) -> Vec<f64>,
        seat_positions: [f64; 2],
        ballast_positions: Vec<f64>,
    ) -> Self {
        let output_positions =
            output_positions(&seat_positions, seat_positions[0] + seat_positions[1]);
        let output_deflection = output_positions.map(eval);
        let mut seat = [eval(seat_positions[0]), eval(seat_positions[1])];
        let mut ballast: Vec<Vec<f64>> = ballast_positions.iter().map(|&x| eval(x)).collect();
        let parity = mirror_parity(&mut seat, &mut ballast);
        SleeperModes {
            seat,
            ballast,
            omega,
            damping_ratio,
            ballast_positions,
            seat_positions,
            output_positions,
            output_deflection,
            output_moment: None,
            parity,
        }
    }

    /// Typical amplitude of each mode at the rail seats: the larger of its two seat values, at
    /// least the heave mode's (the scale of the model's tolerances).
    pub fn seat_amplitude(&self) -> Vec<f64> {
        (0..self.omega.len())
            .map(|k| {
                self.seat[0][k]
                    .abs()
                    .max(self.seat[1][k].abs())
                    .max(self.seat[0][0].abs())
            })
            .collect()
    }

    /// Number of kept modes.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// True when no mode is kept (never: the rigid modes are always there).
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::rail::RailSection;

    #[test]
    fn simply_supported_fe_matches_closed_form_timoshenko() {
        // Same element, pinned ends, against the closed-form lower branch: a check of the FE
        // method used for the free-free sleeper.
        let s = RailSection::uic60();
        let l = 1.2;
        let fe = beam_fe(
            l,
            400,
            s.young * s.inertia,
            s.shear_coefficient * s.shear_modulus * s.area,
            s.density * s.area,
            s.density * s.inertia,
        );
        let n = 2 * fe.n_nodes;
        let dofs: Vec<usize> = (0..n).filter(|&d| d != 0 && d != n - 2).collect();
        let (om, _) = beam_modes(&fe, &dofs).expect("eig");
        // Lower branch values for m = 1, 2, 3 must appear among the FE frequencies.
        for m in 1..=3 {
            let exact = s.lower_branch_omega(m as f64 * std::f64::consts::PI / l);
            let best = om
                .iter()
                .map(|w| (w / exact - 1.0).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(
                best < 2e-3,
                "mode {m}: rel err {best} {exact} {:?}",
                &om[..6]
            );
        }
    }

    #[test]
    fn free_free_slender_limit_matches_euler_roots() {
        let mut p = SleeperParams::wooden();
        // Very stiff in shear and negligible rotary inertia: Euler-Bernoulli limit.
        p.shear_modulus = 1e13;
        p.inertia = 1e-7;
        p.n_elements = 400;
        p.max_frequency = 1e6;
        let modes = SleeperModes::new(&p, 1.5, 4, 1e7).expect("modes");
        let c = (p.young * p.inertia / (p.density * p.area)).sqrt();
        for (i, bl) in [4.730_040_7, 7.853_204_6].iter().enumerate() {
            let exact = bl * bl / (p.length * p.length) * c;
            let w = modes.omega[2 + i];
            assert!((w / exact - 1.0).abs() < 2e-3, "mode {i}: {w} vs {exact}");
        }
        assert_eq!(modes.omega[0], 0.0);
        assert_eq!(modes.omega[1], 0.0);
    }

    #[test]
    fn rigid_modes_are_mass_normalised() {
        // Heave mode deflection is 1/sqrt(m) everywhere in the rigid subspace: project a unit
        // deflection (sum over both rigid modes of phi(x)^2 at the centre equals 1/m).
        let p = SleeperParams::wooden();
        let m = p.mass();
        let r = SleeperModes::new(
            &SleeperParams {
                model: SleeperModel::Rigid,
                ..p.clone()
            },
            1.5,
            1,
            1e7,
        )
        .expect("rigid");
        let centre: f64 = r.ballast[0].iter().map(|v| v * v).sum();
        assert!((centre * m - 1.0).abs() < 1e-12);
        let f = SleeperModes::new(
            &SleeperParams {
                static_correction: false,
                ..p.clone()
            },
            1.5,
            1,
            1e7,
        )
        .expect("flex");
        let err = SleeperModes::new(&p, 1.5, 1, 1e7).expect_err("one point, corrected");
        assert!(err.to_string().contains("ballast.n_points"), "{err}");
        let centre_rigid: f64 = f.ballast[0][..2].iter().map(|v| v * v).sum();
        assert!(
            (centre_rigid * m - 1.0).abs() < 1e-5,
            "{}",
            centre_rigid * m
        );
    }

    /// Every kept mode of the symmetric sleeper is symmetric or antisymmetric about its centre
    /// (the rigid pair as heave and pitch, the flexural and static-correction modes by the
    /// symmetry of the beam), with or without a middle ballast point, and the rigid pair is
    /// stiffness-free and mass-orthonormal.
    #[test]
    fn modes_are_symmetric_or_antisymmetric() {
        for p in [SleeperParams::wooden(), SleeperParams::concrete()] {
            for nb in [2, 7, 8] {
                for model in [SleeperModel::Flexible, SleeperModel::Rigid] {
                    let p = SleeperParams { model, ..p.clone() };
                    let m = SleeperModes::new(&p, 1.5, nb, 1e7).expect("modes");
                    let signs = m.parity.as_ref().expect("a parity for every mode");
                    // Heave is symmetric, pitch antisymmetric.
                    assert_eq!(&signs[..2], &[1.0, -1.0]);
                    if model == SleeperModel::Flexible {
                        // Alternating flexural modes, then one of each correction.
                        let nf = m.len() - 4;
                        for (i, s) in signs[2..2 + nf].iter().enumerate() {
                            assert_eq!(*s, if i % 2 == 0 { 1.0 } else { -1.0 }, "mode {i}");
                        }
                        assert_eq!(signs[2 + nf] * signs[3 + nf], -1.0);
                    }
                    for (k, &sign) in signs.iter().enumerate() {
                        assert_eq!(m.seat[1][k], sign * m.seat[0][k]);
                        for b in 0..nb {
                            assert_eq!(m.ballast[nb - 1 - b][k], sign * m.ballast[b][k]);
                        }
                    }
                }
            }
        }
        // An asymmetric set of values has no parity and is left as it is.
        let mut seat = [vec![1.0, 1.0], vec![1.0, 0.5]];
        let mut ballast = vec![vec![1.0, 1.0], vec![1.0, -1.0]];
        assert!(mirror_parity(&mut seat, &mut ballast).is_none());
        assert_eq!(seat[1][1], 0.5);
        let p = SleeperParams::wooden();
        let fe = p.beam_fe();
        let rigid = rigid_fe_modes(&fe);
        let n = fe.mass.len();
        for a in 0..2 {
            let ka: f64 = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| fe.stiffness[(i, j)] * rigid[a][j])
                        .sum::<f64>()
                        .abs()
                })
                .fold(0.0, f64::max);
            let kscale: f64 = (0..n).map(|i| fe.stiffness[(i, i)]).fold(0.0, f64::max);
            let amp = rigid[a].iter().fold(0.0f64, |s, v| s.max(v.abs()));
            assert!(ka < 1e-10 * kscale * amp, "rigid mode {a} strained: {ka}");
            for b in 0..2 {
                let mab: f64 = (0..n).map(|i| rigid[a][i] * fe.mass[i] * rigid[b][i]).sum();
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((mab - want).abs() < 1e-12, "{a} {b}: {mab}");
            }
        }
    }
}

/// Tests of the sleeper's checks and of its beam modes' normalisation.
#[cfg(test)]
mod checks;
