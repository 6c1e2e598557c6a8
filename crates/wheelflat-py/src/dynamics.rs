//! Bindings of the core's dynamics: the modal track, the vehicle, contact laws and runs.
//!
//! Parameters arrive as plain dicts built by `wheelflat_rs.dynamics` (which owns the names,
//! defaults and TOML files); this module only converts them, releases the GIL for the heavy
//! work and maps core errors.

use crate::errors::{py_result, without_gil};
use crate::geometry::FlatGeometry;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::Arc;
use wheelflat_core::geometry::FlatContactOptions;
use wheelflat_core::integrate::IntegrationStats;
use wheelflat_core::model::contact::{combined_modulus, hertz_constant};
use wheelflat_core::model::{
    simulate_checked, ContactLaw, ForceTable, Hertz, Integrator, KalkerContact, PeriodicRegions,
    PowerLawTable, RunSettings, SampledIrregularity, WheelDefect, IN_LOOP_PCA_MARGIN,
};
use wheelflat_core::track::{
    RailSection, SleeperModel, SleeperParams, Support, SupportLaw, TrackModel, TrackParams,
};
use wheelflat_core::vehicle::{Vehicle, VehicleParams};

fn item<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| PyValueError::new_err(format!("missing parameter {key:?}")))
}

fn f(d: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
    item(d, key)?
        .extract::<f64>()
        .map_err(|_| PyValueError::new_err(format!("parameter {key:?} must be a number")))
}

fn u(d: &Bound<'_, PyDict>, key: &str) -> PyResult<usize> {
    item(d, key)?.extract::<usize>().map_err(|_| {
        PyValueError::new_err(format!("parameter {key:?} must be a non-negative integer"))
    })
}

fn s(d: &Bound<'_, PyDict>, key: &str) -> PyResult<String> {
    item(d, key)?
        .extract::<String>()
        .map_err(|_| PyValueError::new_err(format!("parameter {key:?} must be a string")))
}

fn v(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Vec<f64>> {
    item(d, key)?.extract::<Vec<f64>>().map_err(|_| {
        PyValueError::new_err(format!("parameter {key:?} must be a 1-D array of numbers"))
    })
}

fn v2(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Vec<Vec<f64>>> {
    item(d, key)?.extract::<Vec<Vec<f64>>>().map_err(|_| {
        PyValueError::new_err(format!("parameter {key:?} must be a 2-D array of numbers"))
    })
}

fn dict<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyDict>> {
    item(d, key)?
        .cast_into::<PyDict>()
        .map_err(|_| PyValueError::new_err(format!("parameter {key:?} must be a dict")))
}

fn support(d: &Bound<'_, PyDict>, name: &str) -> PyResult<Support> {
    let law = match s(d, "law")?.as_str() {
        "linear" => SupportLaw::Linear,
        "tensionless" => SupportLaw::Tensionless,
        "cubic" => SupportLaw::Cubic { k3: f(d, "k3")? },
        other => {
            return Err(PyValueError::new_err(format!(
            "invalid {name}.law: got {other:?}, expected \"linear\", \"tensionless\" or \"cubic\""
        )))
        }
    };
    Ok(Support {
        stiffness: f(d, "stiffness")?,
        damping: f(d, "damping")?,
        law,
    })
}

fn track_params(d: &Bound<'_, PyDict>) -> PyResult<TrackParams> {
    let r = dict(d, "rail")?;
    let sl = dict(d, "sleeper")?;
    let model = match s(&sl, "model")?.as_str() {
        "flexible" => SleeperModel::Flexible,
        "rigid" => SleeperModel::Rigid,
        other => {
            return Err(PyValueError::new_err(format!(
                "invalid sleeper.model: got {other:?}, expected \"flexible\" or \"rigid\""
            )))
        }
    };
    let ballast = dict(d, "ballast")?;
    Ok(TrackParams {
        rail: RailSection {
            young: f(&r, "young")?,
            shear_modulus: f(&r, "shear_modulus")?,
            density: f(&r, "density")?,
            area: f(&r, "area")?,
            inertia: f(&r, "inertia")?,
            shear_coefficient: f(&r, "shear_coefficient")?,
            damping_ratio: f(&r, "damping_ratio")?,
        },
        sleeper: SleeperParams {
            model,
            length: f(&sl, "length")?,
            young: f(&sl, "young")?,
            shear_modulus: f(&sl, "shear_modulus")?,
            density: f(&sl, "density")?,
            area: f(&sl, "area")?,
            inertia: f(&sl, "inertia")?,
            shear_coefficient: f(&sl, "shear_coefficient")?,
            damping_ratio: f(&sl, "damping_ratio")?,
            max_frequency: f(&sl, "max_frequency")?,
            n_elements: u(&sl, "n_elements")?,
            static_correction: item(&sl, "static_correction")?
                .extract::<bool>()
                .map_err(|_| {
                    PyValueError::new_err("parameter \"static_correction\" must be a bool")
                })?,
        },
        railpad: support(&dict(d, "railpad")?, "railpad")?,
        ballast: support(&ballast, "ballast")?,
        ballast_points: u(&ballast, "n_points")?,
        n_bays: u(d, "n_bays")?,
        sleeper_spacing: f(d, "sleeper_spacing")?,
        gauge: f(d, "gauge")?,
        rail_max_frequency: f(d, "rail_max_frequency")?,
    })
}

fn vehicle(d: &Bound<'_, PyDict>) -> PyResult<Vehicle> {
    if let Some(m) = d.get_item("matrices")? {
        if !m.is_none() {
            let m = m
                .cast_into::<PyDict>()
                .map_err(|_| PyValueError::new_err("vehicle matrices must be a dict"))?;
            let mat = |key: &str| -> PyResult<nalgebra::DMatrix<f64>> {
                let rows = v2(&m, key)?;
                let nr = rows.len();
                let nc = rows.first().map(|r| r.len()).unwrap_or(0);
                if rows.iter().any(|r| r.len() != nc) {
                    return Err(PyValueError::new_err(format!(
                        "vehicle matrix {key:?} must be rectangular"
                    )));
                }
                Ok(nalgebra::DMatrix::from_fn(nr, nc, |i, j| rows[i][j]))
            };
            let force = nalgebra::DVector::from_vec(v(&m, "force")?);
            let offsets = match m.get_item("axle_offsets")? {
                Some(o) if !o.is_none() => v(&m, "axle_offsets")?,
                _ => vec![0.0],
            };
            return py_result(Vehicle::with_axles(
                mat("mass")?,
                mat("damping")?,
                mat("stiffness")?,
                force,
                mat("wheel_map")?,
                offsets,
            ));
        }
    }
    py_result(
        VehicleParams {
            wheelset_mass: f(d, "wheelset_mass")?,
            roll_inertia: f(d, "roll_inertia")?,
            sprung_mass: f(d, "sprung_mass")?,
            primary_stiffness: f(d, "primary_stiffness")?,
            primary_damping: f(d, "primary_damping")?,
            static_load: f(d, "static_load")?,
            contact_half_spacing: f(d, "contact_half_spacing")?,
            suspension_half_spacing: f(d, "suspension_half_spacing")?,
            gravity: f(d, "gravity")?,
        }
        .build(),
    )
}

/// The contact law a run spec names; `flat` is the geometry the in-loop Kalker law needs.
fn contact_law(
    d: &Bound<'_, PyDict>,
    flat: Option<&FlatGeometry>,
) -> PyResult<Arc<dyn ContactLaw>> {
    Ok(match s(d, "kind")?.as_str() {
        "kalker" => kalker_law(d, flat)?,
        "hertz" => Arc::new(py_result(Hertz::new(f(d, "k_hertz")?))?),
        "power_law" => Arc::new(py_result(PowerLawTable::new(
            v(d, "positions")?,
            v(d, "K")?,
            v(d, "a")?,
        ))?),
        "force_table" => Arc::new(py_result(ForceTable::new(
            v(d, "positions")?,
            v(d, "forces")?,
            v2(d, "approach")?,
        ))?),
        "regions" => regions_law(d)?,
        other => {
            return Err(PyValueError::new_err(format!(
            "invalid contact: got {other:?}, expected \"hertz\", \"power_law\", \"force_table\" or \"kalker\""
        )))
        }
    })
}

/// A whole wheel's law of tables: each defect's law (`regions`: `(centre, half length, zone,
/// spec)`, m, and a contact spec of its own) around its centre, once a turn (`period`, m),
/// Hertz elsewhere.
fn regions_law(d: &Bound<'_, PyDict>) -> PyResult<Arc<dyn ContactLaw>> {
    let bad = || {
        PyValueError::new_err(
            "parameter \"regions\" must be a list of (centre, half length, zone, spec)",
        )
    };
    let items: Vec<(f64, f64, f64, Bound<'_, PyDict>)> = d
        .get_item("regions")?
        .ok_or_else(bad)?
        .extract()
        .map_err(|_| bad())?;
    let mut laws: Vec<(f64, f64, f64, Arc<dyn ContactLaw>)> = Vec::with_capacity(items.len());
    for (centre, half, zone, spec) in items {
        if s(&spec, "kind")? == "regions" {
            return Err(bad());
        }
        laws.push((centre, half, zone, contact_law(&spec, None)?));
    }
    periodic_law(d, laws)
}

/// A whole wheel's law of its defects' `laws`, once a turn (`period`, m), and Hertz's
/// (`k_hertz`) away from them.
fn periodic_law(
    d: &Bound<'_, PyDict>,
    laws: Vec<(f64, f64, f64, Arc<dyn ContactLaw>)>,
) -> PyResult<Arc<dyn ContactLaw>> {
    let far = Arc::new(py_result(Hertz::new(f(d, "k_hertz")?))?);
    Ok(Arc::new(py_result(PeriodicRegions::new(
        f(d, "period")?,
        laws,
        far,
    ))?))
}

/// The rail irregularity under `key` of a run's settings: None or `(x, z)` lists (m).
fn rail_irregularity(
    d: &Bound<'_, PyDict>,
    key: &str,
) -> PyResult<Option<Arc<wheelflat_core::model::RailIrregularity>>> {
    match d.get_item(key)? {
        Some(v) if !v.is_none() => {
            let (x, z): (Vec<f64>, Vec<f64>) = v.extract()?;
            Ok(Some(Arc::new(py_result(
                wheelflat_core::model::RailIrregularity::new(x, z),
            )?)))
        }
        _ => Ok(None),
    }
}

fn run_settings(d: &Bound<'_, PyDict>) -> PyResult<RunSettings> {
    let integrator = match s(d, "integrator")?.as_str() {
        "rk4" => Integrator::Rk4 {
            step: f(d, "step")?,
        },
        "rk45" => Integrator::Rk45 {
            rtol: f(d, "rtol")?,
            atol: f(d, "atol")?,
            max_step: f(d, "max_step")?,
        },
        other => {
            return Err(PyValueError::new_err(format!(
                "invalid integrator: got {other:?}, expected \"rk45\" or \"rk4\""
            )))
        }
    };
    let fp = item(d, "flat_position")?;
    Ok(RunSettings {
        speed: f(d, "speed")?,
        flat_wheel: u(d, "flat_wheel")?,
        flat_both: match d.get_item("flat_both")? {
            Some(v) => v.extract::<bool>()?,
            None => false,
        },
        wheel_defects: vec![],
        rail: [
            rail_irregularity(d, "rail_left")?,
            rail_irregularity(d, "rail_right")?,
        ],
        track_outputs: match d.get_item("track_outputs")? {
            Some(v) => v.extract::<bool>()?,
            None => false,
        },
        rail_positions: match d.get_item("rail_positions")? {
            Some(v) if !v.is_none() => v.extract::<Vec<f64>>().map_err(|_| {
                PyValueError::new_err("parameter \"rail_positions\" must be a list of floats")
            })?,
            _ => vec![],
        },
        flat_position: if fp.is_none() {
            None
        } else {
            Some(f(d, "flat_position")?)
        },
        time_before: f(d, "time_before")?,
        time_after: f(d, "time_after")?,
        output_step: f(d, "output_step")?,
        integrator,
    })
}

/// Real and imaginary parts of a complex array.
type ComplexParts<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// The modal track (rail and sleeper modes, factorised statics), shared by many runs.
#[pyclass(frozen, name = "DynTrackModel", module = "wheelflat_rs._core")]
pub struct DynTrackModel {
    inner: Arc<TrackModel>,
}

#[pymethods]
impl DynTrackModel {
    #[new]
    fn new(py: Python<'_>, params: &Bound<'_, PyDict>) -> PyResult<Self> {
        let p = track_params(params)?;
        let m = without_gil(py, move || TrackModel::new(&p));
        Ok(DynTrackModel {
            inner: Arc::new(py_result(m)?),
        })
    }

    /// Rail mode frequencies (Hz).
    fn rail_frequencies<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .inner
            .rail
            .omega
            .iter()
            .map(|w| w / (2.0 * std::f64::consts::PI))
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Sleeper mode frequencies (Hz), rigid modes first.
    fn sleeper_frequencies<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .inner
            .sleeper
            .omega
            .iter()
            .map(|w| w / (2.0 * std::f64::consts::PI))
            .collect();
        PyArray1::from_vec(py, v)
    }

    /// Named rail position ("sleeper" or "midspan") in m.
    fn named_position(&self, name: &str) -> PyResult<f64> {
        py_result(self.inner.named_position(name))
    }

    /// Default meeting point of the flat (m).
    fn default_flat_position(&self) -> f64 {
        wheelflat_core::model::default_flat_position(&self.inner)
    }

    /// The modal data the time model uses, as plain arrays (for inspection and for
    /// independent re-implementations such as the benchmark's numpy baseline). With linear
    /// supports `sleeper_pairs` holds the sleepers' pair coordinates of the state (`n_sym`, and
    /// per pair the block `m = [m11, m12, m21, m22]`, the input gains `g`, the left-seat
    /// displacement and velocity weights `disp`, `vel`); otherwise it is `None` and the sleeper
    /// slots hold the modal `q`, `p`.
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = &self.inner;
        let d = PyDict::new(py);
        d.set_item("rail_omega", t.rail.omega.clone())?;
        d.set_item("rail_amplitude", t.rail.amplitude.clone())?;
        d.set_item("rail_wavenumber", t.rail.wavenumber.clone())?;
        d.set_item("rail_damping_ratio", t.rail.damping_ratio)?;
        d.set_item("rail_length", t.rail.length)?;
        d.set_item("rail_at_sleepers", t.rail_at_sleepers.clone())?;
        d.set_item(
            "sleeper_positions",
            (0..t.n_sleepers())
                .map(|j| t.params.sleeper_position(j))
                .collect::<Vec<f64>>(),
        )?;
        d.set_item("sleeper_omega", t.sleeper.omega.clone())?;
        d.set_item("sleeper_damping_ratio", t.sleeper.damping_ratio.clone())?;
        d.set_item("sleeper_seat", t.sleeper.seat.to_vec())?;
        d.set_item("sleeper_ballast", t.sleeper.ballast.clone())?;
        d.set_item(
            "railpad",
            (t.params.railpad.stiffness, t.params.railpad.damping),
        )?;
        d.set_item(
            "ballast_point",
            (t.ballast_point.stiffness, t.ballast_point.damping),
        )?;
        // The sleepers' pair coordinates of the time model's state, when it uses them.
        match t.pair_blocks() {
            Some(b) => {
                let p = PyDict::new(py);
                fn rows<const N: usize>(v: &[[f64; N]]) -> Vec<Vec<f64>> {
                    v.iter().map(|r| r.to_vec()).collect()
                }
                p.set_item("n_sym", b.n_sym())?;
                p.set_item("m", rows(&b.m))?;
                p.set_item("g", rows(&b.g))?;
                p.set_item("disp", rows(&b.disp))?;
                p.set_item("vel", rows(&b.vel))?;
                d.set_item("sleeper_pairs", p)?;
            }
            None => d.set_item("sleeper_pairs", py.None())?,
        }
        Ok(d)
    }

    /// Receptance (m/N) at rail position `x` (m) for frequencies in Hz: returns (real, imag)
    /// arrays.
    fn receptance<'py>(
        &self,
        py: Python<'py>,
        frequencies: Vec<f64>,
        x: f64,
    ) -> PyResult<ComplexParts<'py>> {
        let inner = self.inner.clone();
        let r = py_result(without_gil(py, move || inner.receptance(&frequencies, x)))?;
        Ok((
            PyArray1::from_vec(py, r.iter().map(|c| c.re).collect()),
            PyArray1::from_vec(py, r.iter().map(|c| c.im).collect()),
        ))
    }
}

/// `(M, D, K, f, B)` of [`dyn_vehicle_matrices`].
type Matrices = (
    Vec<Vec<f64>>,
    Vec<Vec<f64>>,
    Vec<Vec<f64>>,
    Vec<f64>,
    Vec<Vec<f64>>,
);

/// Matrices of eq. 4 of a vehicle dict: (M, D, K, f, B) as nested lists.
#[pyfunction]
fn dyn_vehicle_matrices(params: &Bound<'_, PyDict>) -> PyResult<Matrices> {
    let veh = vehicle(params)?;
    let rows = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
            .collect()
    };
    Ok((
        rows(&veh.mass),
        rows(&veh.damping),
        rows(&veh.stiffness),
        veh.force.as_slice().to_vec(),
        rows(&veh.wheel_map),
    ))
}

/// Hertz constant K_H (N/m^1.5) from the wheel and rail radii (m) and the two materials (moduli
/// in Pa, Poisson's ratios).
#[pyfunction]
#[pyo3(signature = (wheel_radius, rail_radius, young, poisson, young_rail, poisson_rail))]
fn dyn_hertz_constant(
    wheel_radius: f64,
    rail_radius: f64,
    young: f64,
    poisson: f64,
    young_rail: f64,
    poisson_rail: f64,
) -> PyResult<f64> {
    let es = py_result(combined_modulus(young, poisson, young_rail, poisson_rail))?;
    py_result(hertz_constant(wheel_radius, rail_radius, es))
}

fn stats_dict<'py>(py: Python<'py>, s: &IntegrationStats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("rhs_evaluations", s.rhs_evaluations)?;
    d.set_item("accepted_steps", s.accepted_steps)?;
    d.set_item("rejected_steps", s.rejected_steps)?;
    d.set_item("min_step", s.min_step)?;
    d.set_item("max_step", s.max_step)?;
    Ok(d)
}

/// The in-loop Kalker law of a run on the flat's geometry.
fn kalker_law(d: &Bound<'_, PyDict>, flat: Option<&FlatGeometry>) -> PyResult<Arc<dyn ContactLaw>> {
    let mut opts = FlatContactOptions {
        nx: u(d, "nx")?,
        ny: u(d, "ny")?,
        e_star: f(d, "e_star")?,
        margin: IN_LOOP_PCA_MARGIN,
        ..FlatContactOptions::default()
    };
    opts.solve.tol = f(d, "tol")?;
    if let Some(regions) = d.get_item("regions")? {
        return whole_wheel_kalker(d, &regions, opts);
    }
    let flat = flat.ok_or_else(|| {
        PyValueError::new_err(
            "contact='kalker' needs a flat from wheelflat_rs.geometry (FreshFlat, RoundedFlat, ...): \
             the in-loop solve uses its 3-D gap",
        )
    })?;
    Ok(Arc::new(py_result(KalkerContact::new(
        flat.inner.clone(),
        opts,
        f(d, "margin")?,
    ))?))
}

/// A whole wheel's in-loop Kalker law: each defect's own law around its centre, once a turn
/// (`regions`: `(centre, geometry)` pairs, `period` the circumference, m), Hertz elsewhere.
fn whole_wheel_kalker(
    d: &Bound<'_, PyDict>,
    regions: &Bound<'_, PyAny>,
    opts: FlatContactOptions,
) -> PyResult<Arc<dyn ContactLaw>> {
    let items: Vec<(f64, Bound<'_, PyAny>)> = regions.extract().map_err(|_| {
        PyValueError::new_err("parameter \"regions\" must be a list of (centre, FlatGeometry)")
    })?;
    let margin = f(d, "margin")?;
    let mut laws: Vec<(f64, f64, f64, Arc<dyn ContactLaw>)> = Vec::with_capacity(items.len());
    for (centre, geom) in items {
        let geom: PyRef<'_, FlatGeometry> = geom.extract().map_err(|_| {
            PyValueError::new_err("parameter \"regions\" must be a list of (centre, FlatGeometry)")
        })?;
        let half = 0.5 * geom.inner.length();
        let law = py_result(KalkerContact::new(geom.inner.clone(), opts, margin))?;
        laws.push((centre, half, law.zone(), Arc::new(law)));
    }
    periodic_law(d, laws)
}

/// The inputs of a run: vehicle, contact law, settings and the sampled irregularity.
type RunInputs = (
    Vehicle,
    Arc<dyn ContactLaw>,
    RunSettings,
    Option<SampledIrregularity>,
);

fn run_inputs(
    vehicle_params: &Bound<'_, PyDict>,
    contact: &Bound<'_, PyDict>,
    irregularity: Option<(Vec<f64>, Vec<f64>)>,
    wheel_radius: f64,
    settings: &Bound<'_, PyDict>,
    flat: Option<&FlatGeometry>,
) -> PyResult<RunInputs> {
    let veh = vehicle(vehicle_params)?;
    let law = contact_law(contact, flat)?;
    let mut st = run_settings(settings)?;
    // A whole wheel (a wheel surface over some revolutions) spans more than a flat's length,
    // and so do the other wheels' whole wheels beside it.
    let revolutions = match settings.get_item("whole_wheel_revolutions")? {
        Some(v) if !v.is_none() => Some(v.extract::<usize>().map_err(|_| {
            PyValueError::new_err("parameter \"whole_wheel_revolutions\" must be an int >= 1")
        })?),
        _ => None,
    };
    let sampled = |sv: Vec<f64>, rv: Vec<f64>| match revolutions {
        None => SampledIrregularity::new(sv, rv, wheel_radius),
        Some(n) => SampledIrregularity::whole_wheel(sv, rv, wheel_radius, n),
    };
    // Other wheels' own defects: (wheel, s, r, delay) each, with the flat's wheel radius.
    if let Some(list) = settings.get_item("wheel_defects")? {
        if !list.is_none() {
            let items: Vec<(usize, Vec<f64>, Vec<f64>, f64)> = list.extract().map_err(|_| {
                PyValueError::new_err(
                    "parameter \"wheel_defects\" must be a list of (wheel, s, r, delay)",
                )
            })?;
            for (wheel, sv, rv, delay) in items {
                st.wheel_defects.push(WheelDefect {
                    wheel,
                    irregularity: py_result(sampled(sv, rv))?,
                    delay,
                });
            }
        }
    }
    let irr = match irregularity {
        None => None,
        Some((sv, rv)) => Some(py_result(sampled(sv, rv))?),
    };
    Ok((veh, law, st, irr))
}

/// One run. `irregularity` is None or (s, r) arrays (m), `wheel_radius` in m; returns a dict of
/// outputs in SI units (times in s, forces in N, displacements and positions in m).
#[pyfunction]
#[pyo3(signature = (track, vehicle_params, contact, irregularity, wheel_radius, settings, flat_geometry=None))]
#[allow(clippy::too_many_arguments)]
fn dyn_simulate<'py>(
    py: Python<'py>,
    track: &DynTrackModel,
    vehicle_params: &Bound<'py, PyDict>,
    contact: &Bound<'py, PyDict>,
    irregularity: Option<(Vec<f64>, Vec<f64>)>,
    wheel_radius: f64,
    settings: &Bound<'py, PyDict>,
    flat_geometry: Option<PyRef<'py, FlatGeometry>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (veh, law, st, irr) = run_inputs(
        vehicle_params,
        contact,
        irregularity,
        wheel_radius,
        settings,
        flat_geometry.as_deref(),
    )?;
    let tm = track.inner.clone();
    // Ctrl-C reaches the run: every few milliseconds of stepping it takes the GIL to let
    // Python look at its signals, and a KeyboardInterrupt stops the run and is raised as itself.
    let raised: std::sync::Mutex<Option<PyErr>> = std::sync::Mutex::new(None);
    let check = || -> wheelflat_core::Result<()> {
        Python::attach(|py| py.check_signals()).map_err(|e| {
            if let Ok(mut slot) = raised.lock() {
                *slot = Some(e);
            }
            wheelflat_core::Error::Integration {
                time: f64::NAN,
                detail: "interrupted".into(),
            }
        })
    };
    let r = without_gil(py, || simulate_checked(tm, veh, law, irr, &st, &check));
    if let Some(e) = raised.into_inner().ok().flatten() {
        return Err(e);
    }
    let r = py_result(r)?;
    let d = PyDict::new(py);
    // One array per wheel (wheelset-major: left, right).
    let pair = |a: &[Vec<f64>]| -> PyResult<Bound<'_, PyTuple>> {
        PyTuple::new(py, a.iter().map(|w| PyArray1::from_vec(py, w.clone())))
    };
    let n_samples = r.time.len();
    d.set_item("time", PyArray1::from_vec(py, r.time))?;
    d.set_item("contact_force", pair(&r.contact_force)?)?;
    d.set_item("approach", pair(&r.approach)?)?;
    d.set_item("wheel_displacement", pair(&r.wheel_displacement)?)?;
    d.set_item("rail_displacement", pair(&r.rail_displacement)?)?;
    d.set_item("flat_position", PyArray1::from_vec(py, r.flat_position))?;
    d.set_item("irregularity", PyArray1::from_vec(py, r.irregularity))?;
    if !r.pad_force.is_empty() {
        let p = &track.inner.params;
        let sleepers: Vec<f64> = (0..r.ballast_force.len())
            .map(|j| p.sleeper_position(j))
            .collect();
        d.set_item("sleeper_position", PyArray1::from_vec(py, sleepers))?;
        d.set_item("pad_force", PyArray2::from_vec2(py, &r.pad_force)?)?;
        d.set_item("ballast_force", PyArray2::from_vec2(py, &r.ballast_force)?)?;
        let rows = |v: &Vec<Vec<f64>>| -> PyResult<Bound<'_, PyArray2<f64>>> {
            if v.is_empty() {
                Ok(PyArray2::zeros(py, [0, n_samples], false))
            } else {
                Ok(PyArray2::from_vec2(py, v)?)
            }
        };
        d.set_item("sleeper_deflection", rows(&r.sleeper_deflection)?)?;
        d.set_item("sleeper_moment", rows(&r.sleeper_moment)?)?;
        d.set_item("rail_probes", rows(&r.rail_probes)?)?;
        d.set_item("vehicle_acceleration", rows(&r.vehicle_acceleration)?)?;
    }
    d.set_item("peak_force", r.peak_force)?;
    d.set_item("peak_time", r.peak_time)?;
    d.set_item("static_force", r.static_force.to_vec())?;
    d.set_item(
        "static_rail_displacement",
        r.static_rail_displacement.to_vec(),
    )?;
    d.set_item(
        "static_wheel_displacement",
        r.static_wheel_displacement.to_vec(),
    )?;
    d.set_item("lost_contact", r.lost_contact)?;
    let stats = stats_dict(py, &r.stats)?;
    stats.set_item("contact_solves", r.contact_solves.0)?;
    stats.set_item("contact_refits", r.contact_solves.1)?;
    d.set_item("stats", stats)?;
    d.set_item("n_rail_modes", r.n_modes.0)?;
    d.set_item("n_sleeper_modes", r.n_modes.1)?;
    d.set_item("start_position", r.positions.0)?;
    d.set_item("flat_rail_position", r.positions.1)?;
    Ok(d)
}

/// `(y0, times, atol, x0, x_flat)` of [`dyn_initial_state`].
type InitialState = (Vec<f64>, Vec<f64>, Vec<f64>, f64, f64);

/// The static initial state, the output times and the absolute-tolerance vector of a run
/// (what `dyn_simulate` integrates), plus the contact start position and the flat's meeting
/// point: `(y0, times, atol, x0, x_flat)`.
#[pyfunction]
#[pyo3(signature = (track, vehicle_params, contact, irregularity, wheel_radius, settings))]
#[allow(clippy::type_complexity)]
fn dyn_initial_state(
    py: Python<'_>,
    track: &DynTrackModel,
    vehicle_params: &Bound<'_, PyDict>,
    contact: &Bound<'_, PyDict>,
    irregularity: Option<(Vec<f64>, Vec<f64>)>,
    wheel_radius: f64,
    settings: &Bound<'_, PyDict>,
) -> PyResult<InitialState> {
    let (veh, law, st, irr) = run_inputs(
        vehicle_params,
        contact,
        irregularity,
        wheel_radius,
        settings,
        None,
    )?;
    let atol = f(settings, "atol")?;
    let tm = track.inner.clone();
    let (model, y0, times) = py_result(without_gil(py, move || {
        wheelflat_core::model::setup(tm, veh, law, irr, &st)
    }))?;
    let a = model.atol_vector(atol);
    let (x0, xf) = (
        model.contact_position(0.0),
        model.contact_position(0.0) + model.flat_position(0.0),
    );
    Ok((y0, times, a, x0, xf))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dyn_initial_state, m)?)?;
    m.add_class::<DynTrackModel>()?;
    m.add_function(wrap_pyfunction!(dyn_vehicle_matrices, m)?)?;
    m.add_function(wrap_pyfunction!(dyn_hertz_constant, m)?)?;
    m.add_function(wrap_pyfunction!(dyn_simulate, m)?)?;
    Ok(())
}
