//! Rail modes: a simply supported Timoshenko beam, lower branch, mass-normalised.
//!
//! Timoshenko beam (deflection `w`, section rotation `psi`, down positive):
//!
//! ```text
//! kappa G A (w'' - psi') + q = rho A  w_tt
//! E I psi'' + kappa G A (w' - psi) = rho I psi_tt
//! ```
//!
//! With simply supported ends at `x = 0` and `x = L`, `w = W sin(k x)`, `psi = Psi cos(k x)`,
//! `k = m pi / L` (m = 1, 2, ...) satisfy the boundary conditions exactly, and the frequencies are
//! the roots of
//!
//! ```text
//! rho A rho I w^4 - [rho A (E I k^2 + kappa G A) + rho I kappa G A k^2] w^2 + kappa G A E I k^4 = 0
//! ```
//!
//! The smaller root is the lower (flexural) branch kept by the model; the upper branch starts at
//! the shear cut-off `sqrt(kappa G A / rho I)` (about 5 kHz for UIC60) and is dominated by section
//! rotation. The amplitude ratio is `Psi / W = (kappa G A k^2 - rho A w^2) / (kappa G A k)`, and
//! the mode is mass-normalised with the kinetic energy of both fields,
//! `(L/2) (rho A W^2 + rho I Psi^2) = 1`, which reduces to the familiar `W = sqrt(2 / (rho A L))`
//! when rotary inertia is neglected. Modes are kept while their frequency does not exceed the
//! user's limit (the lower branch rises monotonically with `m`, so the kept set is m = 1..N).
//!
//! Residual flexibility (static correction of the truncation): the kept modes miss the static
//! share of the truncated ones (and of the whole upper branch), mostly the local shear
//! flexibility under a point load. At a point `x` it is
//! `g_res(x) = g(x, x) - sum_m phi_m(x)^2 / w_m^2`, with `g` the closed-form static flexibility of
//! the simply supported Timoshenko beam ([`simply_supported_flexibility`]). This is the
//! mode-acceleration / residual-flexibility correction of structural dynamics (e.g. Craig and
//! Kurdila, *Fundamentals of Structural Dynamics*, 2nd ed., 2006, section 11.4; Dickens, Nakagawa
//! and Wittbrodt, J. Sound Vib. 200 (1997) 451-466): the truncated modes, all far above the
//! excitation, respond quasi-statically. The model applies it at the moving contact point.

use crate::error::{check_non_negative, check_positive, Error, Result};

/// Most rail modes of a track (the defaults keep 127). The static problem holds three dense
/// `n x n` matrices, so the memory budget ([`crate::limits`]) usually binds first: at 8 GiB,
/// about 19,000 modes.
pub const MAX_RAIL_MODES: usize = 100_000;

/// Section and material of a rail (one rail; the track has two identical rails).
#[derive(Clone, Debug, PartialEq)]
pub struct RailSection {
    /// Young's modulus (Pa).
    pub young: f64,
    /// Shear modulus (Pa).
    pub shear_modulus: f64,
    /// Density (kg/m^3).
    pub density: f64,
    /// Cross-section area (m^2).
    pub area: f64,
    /// Second moment of area about the horizontal axis (m^4).
    pub inertia: f64,
    /// Timoshenko shear coefficient kappa (-).
    pub shear_coefficient: f64,
    /// Modal damping ratio of every rail mode (-).
    pub damping_ratio: f64,
}

impl RailSection {
    /// UIC60 rail in standard rail steel (parameters reference: standard values).
    pub fn uic60() -> Self {
        RailSection {
            young: 210e9,
            shear_modulus: 81e9,
            density: 7850.0,
            area: 76.86e-4,
            inertia: 3055e-8,
            shear_coefficient: 0.4,
            damping_ratio: 0.01,
        }
    }

    /// Checks every field.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        check_positive(&format!("{prefix}young"), self.young)?;
        check_positive(&format!("{prefix}shear_modulus"), self.shear_modulus)?;
        check_positive(&format!("{prefix}density"), self.density)?;
        check_positive(&format!("{prefix}area"), self.area)?;
        check_positive(&format!("{prefix}inertia"), self.inertia)?;
        check_positive(
            &format!("{prefix}shear_coefficient"),
            self.shear_coefficient,
        )?;
        check_non_negative(&format!("{prefix}damping_ratio"), self.damping_ratio)?;
        if self.damping_ratio >= 1.0 {
            return Err(Error::invalid(
                format!("{prefix}damping_ratio"),
                self.damping_ratio,
                "a damping ratio in [0, 1)",
            ));
        }
        Ok(())
    }

    /// Lower-branch angular frequency (rad/s) of the simply supported mode of wavenumber `k`.
    pub fn lower_branch_omega(&self, k: f64) -> f64 {
        let (ra, ri) = (self.density * self.area, self.density * self.inertia);
        let kga = self.shear_coefficient * self.shear_modulus * self.area;
        let ei = self.young * self.inertia;
        let a = ra * ri;
        let b = ra * (ei * k * k + kga) + ri * kga * k * k;
        let c = kga * ei * k.powi(4);
        // Smaller root of a x^2 - b x + c = 0 in the cancellation-free form 2c / (b + sqrt(D)).
        let disc = (b * b - 4.0 * a * c).max(0.0);
        let w2 = 2.0 * c / (b + disc.sqrt());
        w2.sqrt()
    }

    /// Euler-Bernoulli angular frequency of wavenumber `k` (for comparisons).
    pub fn euler_omega(&self, k: f64) -> f64 {
        k * k * (self.young * self.inertia / (self.density * self.area)).sqrt()
    }
}

/// Exact static flexibility of the simply supported Timoshenko beam (m/N): deflection at `x`
/// under a unit load at `a`, bending plus shear,
/// `g = b' a' (L^2 - b'^2 - a'^2) / (6 E I L) + a' b' / (kappa G A L)` with `a' = min(x, a)` and
/// `b' = L - max(x, a)` (the static Timoshenko equations split into `E I w_b'''' = q` and
/// `kappa G A w_s'' = -q`, both simply supported).
pub fn simply_supported_flexibility(section: &RailSection, length: f64, x: f64, a: f64) -> f64 {
    let (lo, hi) = (x.min(a), x.max(a));
    let b = length - hi;
    let ei = section.young * section.inertia;
    let kga = section.shear_coefficient * section.shear_modulus * section.area;
    b * lo * (length * length - b * b - lo * lo) / (6.0 * ei * length) + lo * b / (kga * length)
}

/// Bending moment (sagging positive, N m per N) of the simply supported beam at `x` under a unit
/// load at `a`: `a' b' / L` with `a' = min(x, a)`, `b' = L - max(x, a)` (statics; the same for
/// Timoshenko and Euler-Bernoulli beams).
pub fn simply_supported_moment(length: f64, x: f64, a: f64) -> f64 {
    let (lo, hi) = (x.min(a), x.max(a));
    lo * (length - hi) / length
}

/// Shear force `dM/dx` (N per N) of the simply supported beam at `x` under a unit load at `a`:
/// `(L - a) / L` for `x < a`, `-a / L` for `x > a` (the mean of the two at `x = a`).
pub fn simply_supported_shear(length: f64, x: f64, a: f64) -> f64 {
    if x < a {
        (length - a) / length
    } else if x > a {
        -a / length
    } else {
        0.5 * (length - 2.0 * a) / length
    }
}

/// The kept modes of one simply supported rail of length `length`.
#[derive(Clone, Debug)]
pub struct RailModes {
    /// Span between the simple supports (m).
    pub length: f64,
    /// Wavenumbers `m pi / L` (1/m), m = 1..N.
    pub wavenumber: Vec<f64>,
    /// Angular frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Mass-normalised deflection amplitudes `W_m` (the mode is `W_m sin(k_m x)`).
    pub amplitude: Vec<f64>,
    /// Section rotation amplitudes `Psi_m` (the mode's rotation is `Psi_m cos(k_m x)`).
    pub rotation: Vec<f64>,
    /// Modal damping ratio.
    pub damping_ratio: f64,
    /// `1 / w_m^2` (the residual flexibility runs at every contact evaluation: no division
    /// there).
    inv_omega2: Vec<f64>,
}

impl RailModes {
    /// Lower-branch modes with frequency up to `max_frequency_hz`.
    pub fn new(section: &RailSection, length: f64, max_frequency_hz: f64) -> Result<Self> {
        section.validate("rail.")?;
        check_positive("track length", length)?;
        check_positive("rail_max_frequency", max_frequency_hz)?;
        let w_max = 2.0 * std::f64::consts::PI * max_frequency_hz;
        let (ra, ri) = (
            section.density * section.area,
            section.density * section.inertia,
        );
        let kga = section.shear_coefficient * section.shear_modulus * section.area;
        let mut modes = RailModes {
            length,
            wavenumber: vec![],
            omega: vec![],
            amplitude: vec![],
            rotation: vec![],
            damping_ratio: section.damping_ratio,
            inv_omega2: vec![],
        };
        for m in 1.. {
            let k = m as f64 * std::f64::consts::PI / length;
            let w = section.lower_branch_omega(k);
            if w > w_max {
                break;
            }
            if m > MAX_RAIL_MODES {
                return Err(Error::invalid(
                    "rail_max_frequency",
                    max_frequency_hz,
                    format!(
                        "a limit that keeps at most {MAX_RAIL_MODES} rail modes on the {length} \
                         m track (check the units of rail_max_frequency, Hz, and \
                         sleeper_spacing, m)"
                    ),
                ));
            }
            let ratio = (kga * k * k - ra * w * w) / (kga * k);
            let amp = (2.0 / (length * (ra + ri * ratio * ratio))).sqrt();
            modes.wavenumber.push(k);
            modes.omega.push(w);
            modes.amplitude.push(amp);
            modes.rotation.push(ratio * amp);
            modes.inv_omega2.push(1.0 / (w * w));
        }
        if modes.omega.is_empty() {
            return Err(Error::invalid(
                "rail_max_frequency",
                max_frequency_hz,
                format!(
                    "a limit above the first rail mode ({:.3} Hz)",
                    section.lower_branch_omega(std::f64::consts::PI / length)
                        / (2.0 * std::f64::consts::PI)
                ),
            ));
        }
        Ok(modes)
    }

    /// Bending moment of each mode at `x` (sagging positive, N m per unit modal coordinate):
    /// `M = -E I psi' = E I Psi_m k_m sin(k_m x)`.
    pub fn moment_shapes_at(&self, section: &RailSection, x: f64, out: &mut [f64]) {
        let ei = section.young * section.inertia;
        for (m, o) in out.iter_mut().enumerate().take(self.len()) {
            let k = self.wavenumber[m];
            *o = ei * self.rotation[m] * k * (k * x).sin();
        }
    }

    /// Shear force of each mode at `x` (N per unit modal coordinate): `V = kappa G A (w' -
    /// psi) = kappa G A (W_m k_m - Psi_m) cos(k_m x)`, which equals `dM/dx` in statics.
    pub fn shear_shapes_at(&self, section: &RailSection, x: f64, out: &mut [f64]) {
        let kga = section.shear_coefficient * section.shear_modulus * section.area;
        for (m, o) in out.iter_mut().enumerate().take(self.len()) {
            let k = self.wavenumber[m];
            *o = kga * (self.amplitude[m] * k - self.rotation[m]) * (k * x).cos();
        }
    }

    /// `1 / w_m^2` of each mode.
    pub fn inverse_omega2(&self) -> &[f64] {
        &self.inv_omega2
    }

    /// Residual (static) flexibility of the truncated modes at `x` (m/N): the exact static
    /// flexibility of the simply supported beam minus that of the kept modes,
    /// `g_res(x) = g(x, x) - sum_m phi_m(x)^2 / w_m^2`; `phi_x` are the kept mode values at `x`.
    /// It also holds the static share of the upper (rotation) branch, which the modes leave out.
    pub fn residual_flexibility(&self, section: &RailSection, x: f64, phi_x: &[f64]) -> f64 {
        // Four interleaved partial sums (no latency chain; fixed order, so deterministic).
        let mut acc = [0.0f64; 4];
        let (pc, wc) = (phi_x.chunks_exact(4), self.inv_omega2.chunks_exact(4));
        let (pr, wr) = (pc.remainder(), wc.remainder());
        for (p, w) in pc.zip(wc) {
            for l in 0..4 {
                acc[l] += p[l] * p[l] * w[l];
            }
        }
        for (p, w) in pr.iter().zip(wr) {
            acc[0] += p * p * w;
        }
        let kept = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        (simply_supported_flexibility(section, self.length, x, x) - kept).max(0.0)
    }

    /// Number of kept modes.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// True when no mode is kept (never after a successful `new`).
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// Start of the four interleaved recurrences of [`Self::shapes_at`] at `x`: chain `l` runs
    /// over `m = l + 1 + 4 i` as `(sin(m t), sin((m - 4) t))`, from `m = l + 1`, with the step
    /// factor `2 cos(4 t)` (`t = pi x / L`).
    #[inline(always)]
    fn chains(&self, x: f64) -> ([f64; 4], [f64; 4], f64) {
        let t = std::f64::consts::PI * x / self.length;
        let (s1, c1) = t.sin_cos();
        // sin(m t) for m = 0..=4 by the single-step recurrence.
        let mut head = [0.0f64; 5];
        head[1] = s1;
        for m in 2..5 {
            head[m] = 2.0 * c1 * head[m - 1] - head[m - 2];
        }
        (
            [head[1], head[2], head[3], head[4]],
            [-head[3], -head[2], -head[1], 0.0],
            2.0 * (4.0 * t).cos(),
        )
    }

    /// Mode values `W_m sin(k_m x)` at `x`, written to `out` (len N), by the Chebyshev recurrence
    /// `sin((m+4) t) = 2 cos(4t) sin(m t) - sin((m-4) t)`, four interleaved chains started from
    /// the first four values (few trigonometric calls: this runs in the right-hand side at every
    /// contact evaluation; four chains rather than one step of `sin((m+1) t)` keep the
    /// multiply-add latency off the critical path).
    pub fn shapes_at(&self, x: f64, out: &mut [f64]) {
        let n = out.len().min(self.amplitude.len());
        let (mut cur, mut prev, two_c4) = self.chains(x);
        let mut m = 0;
        while m + 4 <= n {
            for l in 0..4 {
                out[m + l] = self.amplitude[m + l] * cur[l];
                let next = two_c4 * cur[l] - prev[l];
                prev[l] = cur[l];
                cur[l] = next;
            }
            m += 4;
        }
        for l in 0..n - m {
            out[m + l] = self.amplitude[m + l] * cur[l];
        }
    }

    /// The contact evaluation's rail terms in one pass: the mode values at `x` into `out`
    /// ([`Self::shapes_at`]), the residual flexibility there ([`Self::residual_flexibility`]) and
    /// the modal rail displacements `phi . q_r` of both rails (`q` of the kept modes each). The
    /// lanes and the order of every sum are those of the separate functions (and of a four-lane
    /// dot product), so the results have the same bits.
    #[inline(always)]
    pub fn contact_terms(
        &self,
        section: &RailSection,
        x: f64,
        q: [&[f64]; 2],
        out: &mut [f64],
    ) -> (f64, [f64; 2]) {
        let n = out.len().min(self.amplitude.len());
        let (out, amp, inv) = (&mut out[..n], &self.amplitude[..n], &self.inv_omega2[..n]);
        let (q0, q1) = (&q[0][..n], &q[1][..n]);
        let (mut cur, mut prev, two_c4) = self.chains(x);
        let (mut kept, mut d0, mut d1) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
        let mut m = 0;
        while m + 4 <= n {
            for l in 0..4 {
                let phi = amp[m + l] * cur[l];
                out[m + l] = phi;
                kept[l] += phi * phi * inv[m + l];
                d0[l] += phi * q0[m + l];
                d1[l] += phi * q1[m + l];
                let next = two_c4 * cur[l] - prev[l];
                prev[l] = cur[l];
                cur[l] = next;
            }
            m += 4;
        }
        let mut w0 = (d0[0] + d0[1]) + (d0[2] + d0[3]);
        let mut w1 = (d1[0] + d1[1]) + (d1[2] + d1[3]);
        for l in 0..n - m {
            let phi = amp[m + l] * cur[l];
            out[m + l] = phi;
            kept[0] += phi * phi * inv[m + l];
            w0 += phi * q0[m + l];
            w1 += phi * q1[m + l];
        }
        let kept = (kept[0] + kept[1]) + (kept[2] + kept[3]);
        let g = (simply_supported_flexibility(section, self.length, x, x) - kept).max(0.0);
        (g, [w0, w1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slender_limit_is_euler_and_shear_lowers_frequency() {
        let s = RailSection::uic60();
        let k = 0.1;
        let (wt, we) = (s.lower_branch_omega(k), s.euler_omega(k));
        assert!((wt / we - 1.0).abs() < 2e-3, "{wt} {we}");
        let k = std::f64::consts::PI / 0.6;
        assert!(s.lower_branch_omega(k) < 0.85 * s.euler_omega(k));
    }

    #[test]
    fn pinned_pinned_frequency_of_uic60() {
        // Wavelength twice the sleeper spacing (0.6 m): about 1.07 kHz as Timoshenko, 1.42 kHz as
        // Euler (parameters reference).
        let s = RailSection::uic60();
        let k = std::f64::consts::PI / 0.6;
        let f = s.lower_branch_omega(k) / (2.0 * std::f64::consts::PI);
        let fe = s.euler_omega(k) / (2.0 * std::f64::consts::PI);
        assert!((f - 1070.0).abs() < 40.0, "{f}");
        assert!((fe - 1420.0).abs() < 30.0, "{fe}");
    }

    #[test]
    fn recurrence_matches_direct_sine() {
        // Mode counts of every residue mod 4 (the four interleaved chains and their tail), and
        // positions near the ends, the middle and in between.
        let mut residues = std::collections::BTreeSet::new();
        for hz in [
            300.0, 900.0, 1500.0, 2000.0, 2600.0, 3100.0, 4200.0, 5000.0, 7000.0,
        ] {
            let modes = RailModes::new(&RailSection::uic60(), 24.0, hz).expect("modes");
            assert!(!modes.is_empty());
            residues.insert(modes.len() % 4);
            let mut v = vec![0.0; modes.len()];
            for x in [0.013, 3.3, 12.0, 12.124, 20.71, 23.99] {
                modes.shapes_at(x, &mut v);
                for (m, val) in v.iter().enumerate() {
                    let d = modes.amplitude[m] * (modes.wavenumber[m] * x).sin();
                    assert!(
                        (val - d).abs() < 1e-12 * modes.amplitude[m],
                        "{hz} Hz, x {x}, mode {m}: {val} vs {d}"
                    );
                }
            }
        }
        assert_eq!(residues.len(), 4, "{residues:?}");
    }

    /// The fused contact terms give the bits of the separate functions and of four-lane dot
    /// products, for mode counts of every residue mod 4.
    #[test]
    fn contact_terms_equal_the_separate_functions() {
        let s = RailSection::uic60();
        let dot = |a: &[f64], b: &[f64]| {
            let mut acc = [0.0f64; 4];
            let n4 = a.len() / 4 * 4;
            for i in 0..n4 {
                acc[i % 4] += a[i] * b[i];
            }
            let mut t = (acc[0] + acc[1]) + (acc[2] + acc[3]);
            for i in n4..a.len() {
                t += a[i] * b[i];
            }
            t
        };
        let mut residues = std::collections::BTreeSet::new();
        for hz in [
            300.0, 900.0, 1500.0, 2000.0, 2600.0, 3100.0, 4200.0, 5000.0, 7000.0,
        ] {
            let modes = RailModes::new(&s, 24.0, hz).expect("modes");
            let n = modes.len();
            residues.insert(n % 4);
            let q0: Vec<f64> = (0..n).map(|m| ((m * 37) % 11) as f64 - 5.0).collect();
            let q1: Vec<f64> = (0..n).map(|m| ((m * 13) % 7) as f64 * 0.3).collect();
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            for x in [0.013, 7.7, 12.124, 23.99] {
                let (g, w) = modes.contact_terms(&s, x, [&q0, &q1], &mut a);
                modes.shapes_at(x, &mut b);
                assert!(a.iter().zip(&b).all(|(u, v)| u.to_bits() == v.to_bits()));
                let g_ref = modes.residual_flexibility(&s, x, &b);
                assert_eq!(g.to_bits(), g_ref.to_bits(), "{hz} Hz, x {x}");
                assert_eq!(w[0].to_bits(), dot(&b, &q0).to_bits());
                assert_eq!(w[1].to_bits(), dot(&b, &q1).to_bits());
            }
        }
        assert_eq!(residues.len(), 4, "{residues:?}");
    }

    /// The statics of the simply supported beam under a unit load at `a`: the shear is the left
    /// reaction `(L - a) / L` left of the load and that minus the load right of it, the mean of
    /// the two under the load; the moment is the shear's integral from the left support, 0 at
    /// both supports.
    #[test]
    fn simply_supported_moment_and_shear_are_the_beams_statics() {
        let (len, a) = (24.0, 9.3);
        let left = (len - a) / len;
        for x in [0.0, 2.0, 9.299, 9.301, 15.0, 24.0] {
            let want = if x < a { left } else { left - 1.0 };
            let v = simply_supported_shear(len, x, a);
            assert!((v - want).abs() < 1e-14, "{x}: {v} {want}");
        }
        let under = simply_supported_shear(len, a, a);
        assert!((under - (left - 0.5)).abs() < 1e-14, "{under}");
        let n = 24000;
        let dx = len / n as f64;
        let mut integral = 0.0;
        for k in 0..n {
            let x0 = k as f64 * dx;
            integral += simply_supported_shear(len, x0 + 0.5 * dx, a) * dx;
            let x1 = x0 + dx;
            let m = simply_supported_moment(len, x1, a);
            assert!((m - integral).abs() < 1e-9, "{x1}: {m} {integral}");
        }
        assert!(simply_supported_moment(len, 0.0, a).abs() < 1e-15);
        assert!(simply_supported_moment(len, len, a).abs() < 1e-12);
    }

    /// The modal static moment and shear under a point load, `sum_m c_m(x) phi_m(a) / w_m^2`,
    /// tend to the statics of the simply supported beam (the signs of the mode shapes: sagging
    /// moment, `V = dM/dx`), with the error falling as modes are added.
    #[test]
    fn modal_moment_and_shear_tend_to_statics() {
        let s = RailSection::uic60();
        let (len, a) = (24.0, 11.1);
        let series = |fmax: f64, x: f64| -> (f64, f64) {
            let m = RailModes::new(&s, len, fmax).unwrap();
            let n = m.len();
            let (mut phi, mut cm, mut cv) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            m.shapes_at(a, &mut phi);
            m.moment_shapes_at(&s, x, &mut cm);
            m.shear_shapes_at(&s, x, &mut cv);
            let w2 = m.inverse_omega2();
            let dot = |c: &[f64]| (0..n).map(|k| c[k] * phi[k] * w2[k]).sum::<f64>();
            (dot(&cm), dot(&cv))
        };
        // Far from the load (metres) the lower branch alone converges; near it the upper
        // branch's static share is missing (what the outputs' static correction adds), so
        // there only the signs and the rough size are the beam's.
        for (x, tol) in [(5.0, 2e-3), (17.0, 2e-3), (10.8, 0.1), (11.5, 0.1)] {
            let (m_ref, v_ref) = (
                simply_supported_moment(len, x, a),
                simply_supported_shear(len, x, a),
            );
            let (m2, v2) = series(20000.0, x);
            assert!((m2 - m_ref).abs() < tol * m_ref.abs(), "{x}: {m2} {m_ref}");
            assert!(
                (v2 - v_ref).abs() < 10.0 * tol * v_ref.abs(),
                "{x}: {v2} {v_ref}"
            );
            if tol < 1e-2 {
                let (m1, _) = series(2000.0, x);
                assert!((m2 - m_ref).abs() < (m1 - m_ref).abs(), "{x}");
            }
        }
        // Off the load the shear is the slope of the moment.
        let h = 1e-3;
        let (ml, _) = series(20000.0, 5.0 - h);
        let (mr, _) = series(20000.0, 5.0 + h);
        let (_, v) = series(20000.0, 5.0);
        assert!(((mr - ml) / (2.0 * h) - v).abs() < 1e-3 * v.abs());
    }

    /// The kept modes' static flexibility tends to the closed form as modes are added (so the
    /// residual falls), and the modal series of `g(x, a)` off the diagonal matches it too.
    #[test]
    fn residual_flexibility_falls_with_modes() {
        let s = RailSection::uic60();
        let (x, a) = (12.124, 11.8);
        let mut last = f64::INFINITY;
        for hz in [2000.0, 5000.0, 20000.0, 80000.0] {
            let m = RailModes::new(&s, 24.0, hz).expect("modes");
            let mut v = vec![0.0; m.len()];
            m.shapes_at(x, &mut v);
            let g = m.residual_flexibility(&s, x, &v);
            assert!(g > 0.0 && g < last, "{hz}: {g}");
            last = g;
        }
        // Independent check of the closed form: its sine series (2/L) sum sin sin c_k with
        // c_k = 1/(EI k^4) + 1/(kGA k^2), summed far out.
        let (l, ei) = (24.0, s.young * s.inertia);
        let kga = s.shear_coefficient * s.shear_modulus * s.area;
        let series: f64 = (1..400_000)
            .map(|m| {
                let k = m as f64 * std::f64::consts::PI / l;
                (2.0 / l)
                    * (k * x).sin()
                    * (k * a).sin()
                    * (1.0 / (ei * k.powi(4)) + 1.0 / (kga * k * k))
            })
            .sum();
        let g = simply_supported_flexibility(&s, l, x, a);
        assert!((series / g - 1.0).abs() < 1e-6, "{series} {g}");
    }

    #[test]
    fn rejects_bad_section() {
        let mut s = RailSection::uic60();
        s.area = -1.0;
        let e = RailModes::new(&s, 24.0, 5000.0).unwrap_err();
        assert!(e.to_string().contains("rail.area"));
    }
}
