//! The lumped vehicle of eq. 4: `M w'' + D w' + K w = F_ext`.
//!
//! Down positive. The default vehicle (parameters reference) has four degrees of freedom,
//! `w = [z_w, theta_w, z_s0, z_s1]`: wheelset bounce and roll, and one sprung mass above each
//! wheel's primary suspension. Wheel `i` (0 left, 1 right) sits at lateral offset
//! `y_0 = +a`, `y_1 = -a` (`a` half the distance between the contact points), so its vertical
//! displacement is `z_w + y_i theta_w`; the primary springs sit at `+-a_s`. External forces are
//! gravity on every mass, a constant force on each sprung mass that makes up the static wheel
//! load `Q` (`P = Q - (m_w / 2 + m_s) g`), and the contact forces, which push the wheels up
//! (`F_ext = f - B^T F`, `B` the 2 x n map from `w` to the wheel displacements).
//!
//! A user vehicle is any `(M, D, K, f, B)` with `M` symmetric positive definite; the static
//! contact forces follow from its own equilibrium. It may have several wheelsets (a bogie, a car):
//! then `B` has two rows per wheelset, wheelset `a`'s left wheel in row `2 a` and its right wheel
//! in row `2 a + 1`, and each wheelset runs at its own distance behind the first
//! ([`Vehicle::axle_offsets`]).

// Index loops mirror the equations (several arrays per index); iterator chains would hide them.
#![allow(clippy::needless_range_loop)]

use crate::error::{check_finite_slice, check_positive, Error, Result};
use nalgebra::{DMatrix, DVector};

/// Parameters of the default vehicle (per wheel unless stated).
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleParams {
    /// Wheelset mass (kg, whole wheelset).
    pub wheelset_mass: f64,
    /// Wheelset roll inertia (kg m^2).
    pub roll_inertia: f64,
    /// Sprung mass above each wheel's primary suspension (kg).
    pub sprung_mass: f64,
    /// Primary suspension stiffness per wheel (N/m).
    pub primary_stiffness: f64,
    /// Primary suspension damping per wheel (N s/m).
    pub primary_damping: f64,
    /// Static wheel load (N, per wheel).
    pub static_load: f64,
    /// Half the lateral distance between the two contact points (m).
    pub contact_half_spacing: f64,
    /// Half the lateral distance between the two primary suspensions (m).
    pub suspension_half_spacing: f64,
    /// Gravitational acceleration (m/s^2).
    pub gravity: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams {
            wheelset_mass: 1600.0,
            roll_inertia: 800.0,
            sprung_mass: 650.0,
            primary_stiffness: 1.2e6,
            primary_damping: 10e3,
            static_load: 100e3,
            contact_half_spacing: 0.75,
            suspension_half_spacing: 1.0,
            gravity: 9.81,
        }
    }
}

impl VehicleParams {
    /// Builds the matrices of eq. 4.
    pub fn build(&self) -> Result<Vehicle> {
        check_positive("vehicle.wheelset_mass", self.wheelset_mass)?;
        check_positive("vehicle.roll_inertia", self.roll_inertia)?;
        check_positive("vehicle.sprung_mass", self.sprung_mass)?;
        check_positive("vehicle.primary_stiffness", self.primary_stiffness)?;
        crate::error::check_non_negative("vehicle.primary_damping", self.primary_damping)?;
        check_positive("vehicle.static_load", self.static_load)?;
        check_positive("vehicle.contact_half_spacing", self.contact_half_spacing)?;
        check_positive(
            "vehicle.suspension_half_spacing",
            self.suspension_half_spacing,
        )?;
        crate::error::check_non_negative("vehicle.gravity", self.gravity)?;
        let g = self.gravity;
        let p = self.static_load - (0.5 * self.wheelset_mass + self.sprung_mass) * g;
        if p < 0.0 {
            return Err(Error::invalid(
                "vehicle.static_load",
                self.static_load,
                format!(
                    "at least the weight carried by one wheel, {} N",
                    (0.5 * self.wheelset_mass + self.sprung_mass) * g
                ),
            ));
        }
        let m = DMatrix::from_diagonal(&DVector::from_vec(vec![
            self.wheelset_mass,
            self.roll_inertia,
            self.sprung_mass,
            self.sprung_mass,
        ]));
        // Primary spring i between the wheelset point z_w + y_i theta (y = +-a_s) and z_si.
        let mut k = DMatrix::<f64>::zeros(4, 4);
        let mut c = DMatrix::<f64>::zeros(4, 4);
        for (i, y) in [self.suspension_half_spacing, -self.suspension_half_spacing]
            .iter()
            .enumerate()
        {
            let e = [
                1.0,
                *y,
                if i == 0 { -1.0 } else { 0.0 },
                if i == 1 { -1.0 } else { 0.0 },
            ];
            for a in 0..4 {
                for b in 0..4 {
                    k[(a, b)] += self.primary_stiffness * e[a] * e[b];
                    c[(a, b)] += self.primary_damping * e[a] * e[b];
                }
            }
        }
        let f = DVector::from_vec(vec![
            self.wheelset_mass * g,
            0.0,
            self.sprung_mass * g + p,
            self.sprung_mass * g + p,
        ]);
        let a = self.contact_half_spacing;
        let b = DMatrix::from_row_slice(2, 4, &[1.0, a, 0.0, 0.0, 1.0, -a, 0.0, 0.0]);
        Vehicle::from_matrices(m, c, k, f, b)
    }
}

/// A vehicle as the matrices of eq. 4 with precomputed `M^-1` products for the right-hand side.
#[derive(Clone, Debug)]
pub struct Vehicle {
    /// Mass matrix.
    pub mass: DMatrix<f64>,
    /// Damping matrix.
    pub damping: DMatrix<f64>,
    /// Stiffness matrix.
    pub stiffness: DMatrix<f64>,
    /// Constant external force (gravity and static load).
    pub force: DVector<f64>,
    /// Map from `w` to the wheel displacements (`2 n_axles x n`, wheelset-major: left, right).
    pub wheel_map: DMatrix<f64>,
    /// Distance of each wheelset behind the first along the track (m; `[0]` for one wheelset,
    /// non-decreasing).
    pub axle_offsets: Vec<f64>,
    /// `M^-1 D`, row-major.
    pub(crate) minv_d: Vec<f64>,
    /// `M^-1 K`, row-major.
    pub(crate) minv_k: Vec<f64>,
    /// `M^-1 f`.
    pub(crate) minv_f: Vec<f64>,
    /// `M^-1 B^T`, row-major `n x n_wheels`.
    pub(crate) minv_bt: Vec<f64>,
}

impl Vehicle {
    /// A vehicle from user matrices (validated: shapes, finiteness, `M` symmetric positive
    /// definite, `D` and `K` symmetric) on one wheelset.
    pub fn from_matrices(
        mass: DMatrix<f64>,
        damping: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        force: DVector<f64>,
        wheel_map: DMatrix<f64>,
    ) -> Result<Self> {
        Self::with_axles(mass, damping, stiffness, force, wheel_map, vec![0.0])
    }

    /// Most wheelsets of one vehicle.
    pub const MAX_AXLES: usize = 8;

    /// [`Self::from_matrices`] on several wheelsets: `axle_offsets[a]` is wheelset `a`'s
    /// distance behind the first (m; the first 0, non-decreasing, at most 100 m), and
    /// `wheel_map` has the two rows of each wheelset.
    pub fn with_axles(
        mass: DMatrix<f64>,
        damping: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        force: DVector<f64>,
        wheel_map: DMatrix<f64>,
        axle_offsets: Vec<f64>,
    ) -> Result<Self> {
        let na = axle_offsets.len();
        if na == 0 || na > Self::MAX_AXLES {
            return Err(Error::invalid(
                "vehicle.axle_offsets",
                format!("{na} wheelsets"),
                format!("1 to {} wheelsets", Self::MAX_AXLES),
            ));
        }
        check_finite_slice("vehicle.axle_offsets", &axle_offsets)?;
        if axle_offsets[0] != 0.0
            || axle_offsets.windows(2).any(|w| w[1] < w[0])
            || axle_offsets[na - 1] > 100.0
        {
            return Err(Error::invalid(
                "vehicle.axle_offsets",
                format!("{axle_offsets:?}"),
                "distances behind the first wheelset (m): the first 0, non-decreasing, at most 100",
            ));
        }
        let n = mass.nrows();
        if n == 0 || n > 200 {
            return Err(Error::invalid(
                "vehicle.mass",
                n,
                "an n x n matrix, 1 <= n <= 200",
            ));
        }
        for (name, m) in [
            ("mass", &mass),
            ("damping", &damping),
            ("stiffness", &stiffness),
        ] {
            if m.nrows() != n || m.ncols() != n {
                return Err(Error::invalid(
                    format!("vehicle.{name}"),
                    format!("shape ({}, {})", m.nrows(), m.ncols()),
                    format!("shape ({n}, {n})"),
                ));
            }
            check_finite_slice(&format!("vehicle.{name}"), m.as_slice())?;
            let asym = (m - m.transpose()).abs().max();
            if asym > 1e-9 * m.abs().max().max(1e-300) {
                return Err(Error::invalid(
                    format!("vehicle.{name}"),
                    "a non-symmetric matrix",
                    "a symmetric matrix",
                ));
            }
        }
        if force.len() != n {
            return Err(Error::invalid(
                "vehicle.force",
                format!("length {}", force.len()),
                format!("length {n}"),
            ));
        }
        check_finite_slice("vehicle.force", force.as_slice())?;
        if wheel_map.nrows() != 2 * na || wheel_map.ncols() != n {
            return Err(Error::invalid(
                "vehicle.wheel_map",
                format!("shape ({}, {})", wheel_map.nrows(), wheel_map.ncols()),
                format!("shape ({}, {n}): two wheels per wheelset", 2 * na),
            ));
        }
        check_finite_slice("vehicle.wheel_map", wheel_map.as_slice())?;
        let chol = mass.clone().cholesky().ok_or_else(|| {
            Error::invalid(
                "vehicle.mass",
                "a matrix that is not positive definite",
                "a symmetric positive definite mass matrix (all masses > 0)",
            )
        })?;
        let minv = chol.inverse();
        let row_major = |m: DMatrix<f64>| -> Vec<f64> {
            let mut v = Vec::with_capacity(m.nrows() * m.ncols());
            for i in 0..m.nrows() {
                for j in 0..m.ncols() {
                    v.push(m[(i, j)]);
                }
            }
            v
        };
        Ok(Vehicle {
            minv_d: row_major(&minv * &damping),
            minv_k: row_major(&minv * &stiffness),
            minv_f: (&minv * &force).as_slice().to_vec(),
            minv_bt: row_major(&minv * wheel_map.transpose()),
            mass,
            damping,
            stiffness,
            force,
            wheel_map,
            axle_offsets,
        })
    }

    /// Number of wheels (two per wheelset).
    pub fn n_wheels(&self) -> usize {
        self.wheel_map.nrows()
    }

    /// Number of wheelsets.
    pub fn n_axles(&self) -> usize {
        self.axle_offsets.len()
    }

    /// Number of degrees of freedom.
    pub fn dof(&self) -> usize {
        self.mass.nrows()
    }

    /// Static equilibrium with the wheels held at zero displacement: `(w, F)` with
    /// `K w + B^T F = f`, `B w = 0` (the reaction forces are the static wheel loads).
    pub fn static_on_rigid_rails(&self) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = self.dof();
        let nw = self.n_wheels();
        let mut a = DMatrix::<f64>::zeros(n + nw, n + nw);
        let mut rhs = DVector::<f64>::zeros(n + nw);
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = self.stiffness[(i, j)];
            }
            for r in 0..nw {
                a[(i, n + r)] = self.wheel_map[(r, i)];
                a[(n + r, i)] = self.wheel_map[(r, i)];
            }
            rhs[i] = self.force[i];
        }
        let sol = a.lu().solve(&rhs).ok_or_else(|| {
            Error::invalid(
                "vehicle.stiffness",
                "a vehicle with no static equilibrium on rigid rails",
                "a stiffness matrix that holds every mass once the wheels are supported",
            )
        })?;
        Ok((sol.as_slice()[..n].to_vec(), sol.as_slice()[n..].to_vec()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_vehicle_carries_the_static_load() {
        let v = VehicleParams::default().build().expect("vehicle");
        let (_, f) = v.static_on_rigid_rails().expect("static");
        assert!(
            (f[0] - 100e3).abs() < 1e-6 && (f[1] - 100e3).abs() < 1e-6,
            "{f:?}"
        );
    }

    #[test]
    fn build_assembles_the_suspension_energy_and_the_mass_products() {
        // Primary spring i joins the wheelset point z_w + y_i theta (y = +-a_s) to z_si: the
        // energy's Hessian, written out, for stiffness k and (the same form) damping c.
        let p = VehicleParams {
            primary_stiffness: 3.0e6,
            primary_damping: 7.0e3,
            suspension_half_spacing: 0.9,
            contact_half_spacing: 0.7,
            ..Default::default()
        };
        let v = p.build().expect("vehicle");
        let a = 0.9;
        let form = [
            [2.0, 0.0, -1.0, -1.0],
            [0.0, 2.0 * a * a, -a, a],
            [-1.0, -a, 1.0, 0.0],
            [-1.0, a, 0.0, 1.0],
        ];
        let masses = [
            p.wheelset_mass,
            p.roll_inertia,
            p.sprung_mass,
            p.sprung_mass,
        ];
        for i in 0..4 {
            for j in 0..4 {
                let (k, c) = (3.0e6 * form[i][j], 7.0e3 * form[i][j]);
                assert!(
                    (v.stiffness[(i, j)] - k).abs() <= 1e-9 * 3.0e6,
                    "K[{i},{j}]"
                );
                assert!((v.damping[(i, j)] - c).abs() <= 1e-9 * 7.0e3, "D[{i},{j}]");
                // M is diagonal: M^-1 D and M^-1 K are the rows divided by the masses.
                assert!((v.minv_k[4 * i + j] - k / masses[i]).abs() <= 1e-9 * 3.0e6 / masses[i]);
                assert!((v.minv_d[4 * i + j] - c / masses[i]).abs() <= 1e-9 * 7.0e3 / masses[i]);
            }
        }
        // The wheels at z_w +- a_c theta; M^-1 B^T and M^-1 f likewise.
        let b = [[1.0, 0.7, 0.0, 0.0], [1.0, -0.7, 0.0, 0.0]];
        for r in 0..2 {
            for i in 0..4 {
                assert_eq!(v.wheel_map[(r, i)], b[r][i]);
                assert!((v.minv_bt[2 * i + r] - b[r][i] / masses[i]).abs() < 1e-15);
            }
        }
        for i in 0..4 {
            assert!((v.minv_f[i] - v.force[i] / masses[i]).abs() <= 1e-12 * v.force[i].abs());
        }
        assert_eq!((v.n_axles(), v.n_wheels(), v.dof()), (1, 2, 4));
    }

    #[test]
    fn the_static_load_carries_at_least_the_weight_on_the_wheel() {
        let p = VehicleParams::default();
        let weight = (0.5 * p.wheelset_mass + p.sprung_mass) * p.gravity;
        let at = |static_load: f64| {
            VehicleParams {
                static_load,
                ..p.clone()
            }
            .build()
        };
        // Exactly the weight: no extra load on the sprung masses, taken.
        let v = at(weight).expect("the weight alone");
        assert_eq!(v.force[2], p.sprung_mass * p.gravity);
        let e = at(weight * (1.0 - 1e-12)).unwrap_err().to_string();
        assert!(
            e.contains("static_load") && e.contains("at least the weight"),
            "{e}"
        );
        assert!(at(2.0 * weight).is_ok());
    }

    /// A vehicle of `na` wheelsets, each a mass on the wheels, with `n` masses in all.
    fn axles(n: usize, na: usize, offsets: Vec<f64>) -> Result<Vehicle> {
        let m = DMatrix::<f64>::identity(n, n);
        let mut b = DMatrix::<f64>::zeros(2 * na, n);
        for r in 0..2 * na {
            b[(r, (r / 2) % n)] = 1.0;
        }
        Vehicle::with_axles(
            m,
            DMatrix::zeros(n, n),
            DMatrix::zeros(n, n),
            DVector::zeros(n),
            b,
            offsets,
        )
    }

    #[test]
    fn with_axles_takes_its_documented_limits_and_no_more() {
        let e = |r: Result<Vehicle>| r.map(|_| ()).unwrap_err().to_string();
        // 1 to 8 wheelsets.
        assert!(e(axles(1, 0, vec![])).contains("1 to 8 wheelsets"));
        let eight: Vec<f64> = (0..8).map(|k| 2.0 * k as f64).collect();
        assert_eq!(
            axles(8, 8, eight.clone()).expect("8 wheelsets").n_axles(),
            8
        );
        let mut nine = eight.clone();
        nine.push(20.0);
        assert!(e(axles(9, 9, nine)).contains("1 to 8 wheelsets"));
        // Offsets: the first 0, non-decreasing (equal ones taken), at most 100 m.
        assert_eq!(
            axles(3, 3, vec![0.0, 2.5, 2.5]).expect("equal").n_axles(),
            3
        );
        assert!(axles(2, 2, vec![0.0, 100.0]).is_ok());
        for bad in [vec![0.1, 2.0], vec![0.0, 3.0, 2.9], vec![0.0, 100.000001]] {
            assert!(
                e(axles(3, bad.len(), bad.clone())).contains("non-decreasing"),
                "{bad:?}"
            );
        }
        // 1 to 200 degrees of freedom.
        assert!(axles(200, 1, vec![0.0]).is_ok());
        assert!(e(axles(201, 1, vec![0.0])).contains("1 <= n <= 200"));
        let z = |r: usize, c: usize| DMatrix::<f64>::zeros(r, c);
        let i3 = DMatrix::<f64>::identity(3, 3);
        let ok_b = {
            let mut b = z(2, 3);
            b[(0, 0)] = 1.0;
            b[(1, 0)] = 1.0;
            b
        };
        let with =
            |m: DMatrix<f64>, d: DMatrix<f64>, k: DMatrix<f64>, f: usize, b: DMatrix<f64>| {
                e(Vehicle::with_axles(
                    m,
                    d,
                    k,
                    DVector::zeros(f),
                    b,
                    vec![0.0],
                ))
            };
        assert!(e(Vehicle::with_axles(
            z(0, 0),
            z(0, 0),
            z(0, 0),
            DVector::zeros(0),
            z(2, 0),
            vec![0.0]
        ))
        .contains("1 <= n <= 200"));
        // Every matrix n x n, in rows and in columns.
        assert!(with(i3.clone(), z(3, 2), z(3, 3), 3, ok_b.clone()).contains("vehicle.damping"));
        assert!(with(i3.clone(), z(2, 3), z(3, 3), 3, ok_b.clone()).contains("vehicle.damping"));
        assert!(with(i3.clone(), z(3, 3), z(2, 3), 3, ok_b.clone()).contains("vehicle.stiffness"));
        // Symmetric to 1e-9 of the largest entry.
        let mut k = DMatrix::<f64>::from_element(3, 3, 1e6);
        k[(0, 1)] += 1e-4;
        assert!(Vehicle::with_axles(
            i3.clone(),
            z(3, 3),
            k.clone(),
            DVector::zeros(3),
            ok_b.clone(),
            vec![0.0]
        )
        .is_ok());
        k[(0, 1)] += 1e-2;
        assert!(with(i3.clone(), z(3, 3), k, 3, ok_b.clone()).contains("a non-symmetric matrix"));
        assert!(with(i3.clone(), z(3, 3), z(3, 3), 2, ok_b.clone()).contains("vehicle.force"));
        // Two wheel rows per wheelset, one column per degree of freedom.
        let e3 = e(Vehicle::with_axles(
            i3.clone(),
            z(3, 3),
            z(3, 3),
            DVector::zeros(3),
            z(5, 3),
            vec![0.0, 1.0, 2.0],
        ));
        assert!(
            e3.contains("shape (5, 3)") && e3.contains("shape (6, 3)"),
            "{e3}"
        );
        assert!(with(i3.clone(), z(3, 3), z(3, 3), 3, z(2, 2)).contains("vehicle.wheel_map"));
    }

    #[test]
    fn rejects_bad_vehicles() {
        let p = VehicleParams {
            sprung_mass: -1.0,
            ..Default::default()
        };
        assert!(p.build().unwrap_err().to_string().contains("sprung_mass"));
        let m = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, -1.0]));
        let z = DMatrix::zeros(2, 2);
        let e = Vehicle::from_matrices(m, z.clone(), z, DVector::zeros(2), DMatrix::zeros(2, 2));
        assert!(e.unwrap_err().to_string().contains("positive definite"));
    }
}
