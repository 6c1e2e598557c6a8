"""The coupled vehicle-track model: tracks, vehicles and runs (sweeps: :mod:`wheelflat_rs.sweeps`).

Rails and sleepers are Timoshenko beams handled by modal superposition, railpads and ballast are
spring-dampers, the vehicle is the lumped system of eq. 4, and the wheel meets the rail through a
Hertzian or tabulated (non-Hertzian) contact that can lose contact. The equations, conventions and
model choices are in ``docs/dynamics.md``; the numerics run in the Rust core with the GIL released.

Conventions: SI units (m, N, s, kg, Pa) except where a name says otherwise (``speed_kmh``);
displacements down positive; wheel 0 is the left wheel on rail 0 and carries the flat unless told
otherwise; ``s`` is the position of the flat centre relative to the contact point (positive while
the flat is still ahead).

A flat is any object with ``flat.irregularity(s_array) -> r_array`` (the drop of the wheel centre,
m, >= 0, vectorised) and ``flat.length`` (m, the support beyond which r = 0); an optional
``flat.wheel_radius`` (m) is used for the Hertz constant.

A contact table for ``contact="table"`` is any object (or dict) with ``positions`` (m, flat
positions ``s``) and either

- ``fit()`` returning the fitted eq. 10 coefficients, as an object with attributes ``K`` (N/m^a)
  and ``a`` or a ``(K, a)`` pair, one value per position (``table_method="fit"``, the paper's
  method), or
- ``forces`` (N, increasing) and ``approach`` (m, shape ``(n_positions, n_forces)``) for direct
  interpolation (``table_method="interpolate"``).

A table given only for ``s >= 0`` is taken as symmetric and mirrored to ``s < 0``.

The runs are here; the parameter classes (:class:`Rail`, :class:`Sleeper`, :class:`Support`,
:class:`Track`, :class:`Vehicle`) are defined in ``_dynamics_params`` and imported from there.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core, _wheel_flats, _whole_wheel
from . import _dynamics_options as _options
from . import _track_outputs as _outputs
from ._dynamics_options import (
    HertzContact,
    Integrator,
    KalkerContact,
    Material,
    Output,
    TableContact,
)
from ._dynamics_params import Rail, Sleeper, Support, Track, Vehicle, _check
from ._results import TIME_FROM_FLAT, TIME_FROM_START

__all__ = [
    "Rail",
    "Sleeper",
    "Support",
    "Track",
    "Vehicle",
    "SimulationResult",
    "simulate",
    "HertzContact",
    "TableContact",
    "KalkerContact",
    "Integrator",
    "Output",
    "Material",
    "hertz_constant",
    "TIME_FROM_START",
    "TIME_FROM_FLAT",
]


def hertz_constant(
    wheel_radius: float = 0.5,
    rail_radius: float = 0.3,
    E: float = 210e9,
    nu: float = 0.3,
    *,
    E_rail: float | None = None,
    nu_rail: float | None = None,
) -> float:
    """K_H of eq. 1 (N/m^1.5) for a wheel of rolling radius ``wheel_radius`` (m) on a rail head of
    transverse radius ``rail_radius`` (m) (elliptic-integral Hertz solution); ``E`` (Pa) and
    ``nu`` the wheel's, and the rail's unless ``E_rail`` (Pa) and ``nu_rail`` are given."""
    from .contact import _material

    return float(
        _core.dyn_hertz_constant(
            float(wheel_radius), float(rail_radius), *_material(E, nu, E_rail, nu_rail)
        )
    )


@dataclass
class SimulationResult:
    """One run. Per-wheel arrays have shape ``(n_wheels, n)``: ``(2, n)`` for one wheelset (row 0
    the left wheel, on rail 0), wheelset-major for a vehicle on several (row ``2 a`` the left,
    ``2 a + 1`` the right wheel of wheelset ``a``, leading first).

    ``time`` (s, shape ``(n,)``) counts from the start of the run (the static equilibrium,
    ``time_before`` before the flat reaches the contact); :attr:`time_from_flat` is the same
    axis counted from the moment the flat centre is at the contact point (``s = 0``, at
    :attr:`flat_time` after the start). Per wheel ``contact_force`` (N), ``approach`` (m),
    ``wheel_displacement`` and ``rail_displacement`` (m, down positive; the rail under the
    wheel); ``flat_position`` s and ``irregularity`` r(s) (m, shape ``(n,)``); ``peak_force``
    (N) and ``peak_time`` (s from the start; :attr:`peak_time_from_flat` from the flat centre)
    of the flat wheel; ``static_force`` (N), and ``static_rail_displacement`` and
    ``static_wheel_displacement`` (m) of each wheel; ``lost_contact``: ``(wheel, start, end)``
    intervals (s from the start) without contact; ``stats`` of the integrator; ``settings`` of
    the run (``speed`` in m/s, ``speed_kmh`` in km/h, ``start_position`` and
    ``flat_rail_position`` in m along the rail, ...). :meth:`to_xarray` gives it all as an
    ``xarray.Dataset`` with named dimensions and units.
    """

    time: np.ndarray
    contact_force: np.ndarray
    approach: np.ndarray
    wheel_displacement: np.ndarray
    rail_displacement: np.ndarray
    flat_position: np.ndarray
    irregularity: np.ndarray
    peak_force: float
    peak_time: float
    static_force: np.ndarray
    static_rail_displacement: np.ndarray
    static_wheel_displacement: np.ndarray
    lost_contact: list[tuple[int, float, float]]
    stats: dict[str, Any]
    settings: dict[str, Any]
    #: Railpad forces (N, compression positive), shape ``(2, n_sleepers, n)`` (rail, sleeper,
    #: time), when the run's :class:`Output` asked for ``"pad_force"``; else None.
    pad_force: np.ndarray | None = None
    #: Ballast forces under each sleeper (N), shape ``(n_sleepers, n)``, when asked for
    #: (``"ballast_force"``); else None.
    ballast_force: np.ndarray | None = None
    #: Rail positions of the sleepers (m), with the track outputs; else None.
    sleeper_position: np.ndarray | None = None
    #: Sleeper deflection (m, down positive) and bending moment (N m, sagging positive) at each
    #: sleeper's left seat, centre and right seat, shape ``(n_sleepers, 3, n)``, when asked for.
    sleeper_deflection: np.ndarray | None = None
    sleeper_moment: np.ndarray | None = None
    #: Rail deflection (m, down positive), bending moment (N m, sagging positive) and shear
    #: force (N, ``dM/dx``) of both rails at ``rail_position`` (m), shape
    #: ``(2, n_positions, n)``, when asked for.
    rail_deflection: np.ndarray | None = None
    rail_moment: np.ndarray | None = None
    rail_shear: np.ndarray | None = None
    rail_position: np.ndarray | None = None
    #: Vertical acceleration of every wheel and of the axle box above it (m/s^2, down
    #: positive), shape ``(n_wheels, n)``, when asked for.
    wheel_acceleration: np.ndarray | None = None
    axle_box_acceleration: np.ndarray | None = None

    @property
    def force(self) -> np.ndarray:
        """Contact force of the wheel with the flat (N; the left wheel's when both have it)."""
        return self.contact_force[self.settings["flat_wheel"]]

    @property
    def lost_contact_duration(self) -> float:
        """Total time without contact of the flat wheel (s)."""
        w = self.settings["flat_wheel"]
        return float(sum(b - a for (i, a, b) in self.lost_contact if i == w))

    @property
    def flat_time(self) -> float:
        """Time from the start of the run (s) at which the flat centre is at the contact point
        (``s = 0``): the distance the contact travels from its start position to the flat's
        meeting point on the rail, over the speed (``settings``); for a perfect wheel, the
        moment its meeting point passes."""
        st = self.settings
        # The flat's wheelset runs flat_axle_offset behind the first (vehicles on several).
        behind = st.get("flat_axle_offset", 0.0)
        return float((st["flat_rail_position"] - st["start_position"] + behind) / st["speed"])

    @property
    def time_from_flat(self) -> np.ndarray:
        """``time`` counted from the flat centre at the contact point (s; negative before)."""
        return np.asarray(self.time) - self.flat_time

    @property
    def peak_time_from_flat(self) -> float:
        """``peak_time`` counted from the flat centre at the contact point (s)."""
        return float(self.peak_time - self.flat_time)

    def to_xarray(self):
        """The run as an ``xarray.Dataset``.

        Dimensions ``time`` (coordinates ``time``, s from the start of the run, and
        ``time_from_flat``, s from the flat centre at the contact point), ``wheel``
        (``"left"``, ``"right"``) and ``interval`` (the spans without contact). Every array of
        the result is a variable with its ``units`` and ``long_name`` in its attributes; the
        peak and the flat's time are 0-d variables; the settings (those that are not None) and
        the integrator's ``stats`` (prefixed ``stats_``) are the dataset's attributes, as
        numbers and strings only (the speed as ``speed_ms`` and ``speed_kmh``), so that
        ``ds.to_netcdf(...)`` writes it as it is.
        """
        from ._results import result_dataset

        return result_dataset(self)


def _as_array(x: Any, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"invalid {name}: contains NaN or infinity")
    return a


def _get(obj: Any, name: str) -> Any:
    if isinstance(obj, dict):
        return obj.get(name)
    return getattr(obj, name, None)


def _mirror(pos: np.ndarray, *cols: np.ndarray) -> tuple[np.ndarray, ...]:
    """Mirrors a table given for s >= 0 to s < 0 (symmetric flat)."""
    if pos.size > 1 and pos[0] >= 0.0:
        keep = pos > 0.0
        p = np.concatenate([-pos[keep][::-1], pos])
        out = [np.concatenate([c[keep][::-1], c], axis=0) for c in cols]
        return (p, *out)
    return (pos, *cols)


def _contact_spec(
    contact: str,
    table: Any,
    table_method: str | None,
    k_hertz: float | None,
    wheel_radius: float,
    rail_radius: float,
    E: float,
    nu: float,
) -> dict[str, Any]:
    if contact == "hertz":
        if k_hertz is None:
            k_hertz = hertz_constant(wheel_radius, rail_radius, E, nu)
        _check("k_hertz", k_hertz, positive=True)
        return {"kind": "hertz", "k_hertz": float(k_hertz)}
    if contact == "table":
        if table is None:
            raise ValueError(
                "contact='table' needs a table: contact=TableContact(table) (an object with "
                "positions and fit())"
            )
        pos = _get(table, "positions")
        if pos is None:
            raise ValueError("invalid table: it has no 'positions' (m)")
        pos = _as_array(pos, "table.positions").ravel()
        method = table_method
        if method is None:
            method = "fit" if callable(_get(table, "fit")) else "interpolate"
        if method == "fit":
            fit = _get(table, "fit")
            if not callable(fit):
                raise ValueError("invalid table: table_method='fit' needs a fit() method")
            res = fit()
            if isinstance(res, tuple) and len(res) == 2:
                k, a = res
            else:
                k, a = _get(res, "K"), _get(res, "a")
                p2 = _get(res, "positions")
                if p2 is not None:
                    pos = _as_array(p2, "fit.positions").ravel()
            if k is None or a is None:
                raise ValueError("invalid table.fit() result: expected K and a arrays")
            k = _as_array(k, "table K").ravel()
            a = _as_array(a, "table a").ravel()
            pos, k, a = _mirror(pos, k, a)
            return {"kind": "power_law", "positions": pos, "K": k, "a": a}
        if method == "interpolate":
            forces, approach = _get(table, "forces"), _get(table, "approach")
            if forces is None or approach is None:
                raise ValueError(
                    "invalid table: table_method='interpolate' needs 'forces' (N) and "
                    "'approach' (m, shape (n_positions, n_forces))"
                )
            forces = _as_array(forces, "table.forces").ravel()
            approach = _as_array(approach, "table.approach")
            if approach.shape != (pos.size, forces.size):
                raise ValueError(
                    f"invalid table.approach: shape {approach.shape}, expected "
                    f"(n_positions, n_forces) = ({pos.size}, {forces.size})"
                )
            pos, approach = _mirror(pos, approach)
            return {
                "kind": "force_table",
                "positions": pos,
                "forces": forces,
                "approach": approach.tolist(),
            }
        raise ValueError(
            f"invalid table_method: got {table_method!r}, expected 'fit' or 'interpolate'"
        )
    if contact == "kalker":
        from .tables import _e_star

        e_star = _e_star(E, nu, None, None)
        return {"kind": "kalker", "nx": 24, "ny": 24, "e_star": e_star, "margin": 0.02, "tol": 1e-8}
    raise ValueError(f"invalid contact: got {contact!r}, expected 'hertz', 'table' or 'kalker'")


def _sample_flat(flat: Any, n: int, wheel_radius: float) -> tuple[np.ndarray, np.ndarray]:
    length = _get(flat, "length")
    if length is None:
        raise ValueError("invalid flat: it has no 'length' (m)")
    _check("flat.length", float(length), positive=True)
    if length >= wheel_radius:
        raise ValueError(
            f"invalid flat.length: got {length!r}, expected a flat shorter than the wheel "
            f"radius {wheel_radius} m"
        )
    if not isinstance(n, int) or n < 11:
        raise ValueError(f"invalid irregularity_samples: got {n!r}, expected an int >= 11")
    s = np.linspace(-0.5 * length, 0.5 * length, n)
    r = np.asarray(flat.irregularity(s), dtype=float).ravel()
    if r.shape != s.shape:
        raise ValueError(f"invalid flat.irregularity: returned shape {r.shape}, expected {s.shape}")
    if not np.all(np.isfinite(r)):
        raise ValueError("invalid flat.irregularity: returned NaN or infinity")
    return s, r


#: The highest speed of a run (m/s, 720 km/h): the core's limit, checked here before any work.
MAX_SPEED = 200.0


def _as_vehicle(vehicle: Any) -> Vehicle:
    """The :class:`Vehicle` of a ``vehicle`` argument: None (the default wheelset), a Vehicle,
    or a :class:`wheelflat_rs.vehicles.Bogie` / ``FullCar`` (their matrices)."""
    if vehicle is None:
        return Vehicle.default()
    if not isinstance(vehicle, Vehicle) and hasattr(vehicle, "to_vehicle"):
        vehicle = vehicle.to_vehicle()
    if not isinstance(vehicle, Vehicle):
        raise ValueError(
            f"invalid vehicle: got {type(vehicle).__name__}, expected a Vehicle, a "
            "wheelflat_rs.vehicles.Bogie / FullCar, or None for the default wheelset"
        )
    return vehicle


def _flat_wheel(flat_wheel: Any, n_wheels: int) -> tuple[int, bool]:
    """``(wheel index, both wheels of its wheelset)`` of a ``flat_wheel`` argument: "left",
    "right", "both" (of the first wheelset), a wheel index, or ``(wheelset, side)`` with side
    "left", "right" or "both"."""
    sides = {"left": (0, False), "right": (1, False), "both": (0, True)}
    n_axles = n_wheels // 2
    expected = (
        "0/'left', 1/'right' or 'both'"
        if n_axles == 1
        else f"'left', 'right', 'both', a wheel index 0 to {n_wheels - 1}, or (wheelset, side) "
        f"with wheelset 0 to {n_axles - 1} and side 'left', 'right' or 'both'"
    )
    axle, side = 0, flat_wheel
    if isinstance(flat_wheel, tuple | list) and len(flat_wheel) == 2:
        axle, side = flat_wheel
        if isinstance(axle, bool) or not isinstance(axle, int | np.integer):
            raise ValueError(f"invalid flat_wheel: got {flat_wheel!r}, expected {expected}")
    if isinstance(side, str) and side in sides:
        r, both = sides[side]
        w = 2 * int(axle) + r
    elif isinstance(side, int | np.integer) and not isinstance(side, bool) and axle == 0:
        w, both = int(side), False
    else:
        raise ValueError(f"invalid flat_wheel: got {flat_wheel!r}, expected {expected}")
    if not 0 <= w < n_wheels:
        raise ValueError(f"invalid flat_wheel: got {flat_wheel!r}, expected {expected}")
    return w, both


def _speed(speed_ms: float | None, speed_kmh: float | None) -> float:
    """The speed of a run in m/s from exactly one of ``speed_ms`` (m/s) and ``speed_kmh``."""
    if (speed_ms is None) == (speed_kmh is None):
        raise ValueError("give exactly one of speed_ms (m/s) and speed_kmh (km/h)")
    v = float(speed_ms) if speed_ms is not None else float(speed_kmh) / 3.6
    if not math.isfinite(v) or v <= 0:
        raise ValueError(
            f"invalid speed: got {speed_ms if speed_ms is not None else speed_kmh!r}"
            f"{' m/s' if speed_ms is not None else ' km/h'}, expected a finite speed > 0"
        )
    if v > MAX_SPEED:
        raise ValueError(f"invalid speed: got {v!r}, expected a speed in (0, {MAX_SPEED:g}] m/s")
    return v


def _deprecated_speed(
    speed: float | None, speed_ms: float | None, speed_kmh: float | None
) -> float | None:
    """``speed_ms``, or the deprecated unit-less ``speed`` (m/s) with a DeprecationWarning."""
    if speed is None:
        return speed_ms
    if speed_ms is not None or speed_kmh is not None:
        raise ValueError("give exactly one of speed_ms (m/s) and speed_kmh (km/h), not speed too")
    warnings.warn(
        "simulate(..., speed) is deprecated: its unit (m/s) is easily mistaken for the km/h of "
        "the command line and sweep; pass speed_ms= (m/s) or speed_kmh= (km/h)",
        DeprecationWarning,
        stacklevel=3,
    )
    return speed


def _rails(rail: Any) -> tuple[Any, Any]:
    """The (left, right) rail irregularities of a ``rail`` argument: None, one
    :class:`~wheelflat_rs.rail.RailIrregularity` for both rails, or a dict with "left" and/or
    "right"."""
    from .rail import RailIrregularity

    if rail is None:
        return None, None
    if isinstance(rail, RailIrregularity):
        return rail, rail
    if isinstance(rail, dict):
        unknown = set(rail) - {"left", "right"}
        if unknown:
            raise ValueError(
                f"invalid rail: got the keys {sorted(unknown)}, expected 'left' and/or 'right'"
            )
        pair = (rail.get("left"), rail.get("right"))
        if all(v is None or isinstance(v, RailIrregularity) for v in pair):
            return pair
    raise ValueError(
        f"invalid rail: got {type(rail).__name__}, expected a RailIrregularity (both rails) or "
        "a dict {'left': ..., 'right': ...} of them"
    )


def _prepare(
    track: Track,
    vehicle: Vehicle | None,
    flat: Any,
    *,
    speed_ms: float | None = None,
    speed_kmh: float | None = None,
    contact: str = "hertz",
    table: Any = None,
    table_method: str | None = None,
    integrator: str = "rk45",
    rtol: float = 1e-6,
    atol: float = 1e-10,
    max_step: float = 1e-4,
    step: float | None = None,
    flat_wheel: int | str = 0,
    flat_position: float | None = None,
    rail: Any = None,
    time_before: float = 0.002,
    time_after: float = 0.025,
    track_outputs: bool = False,
    output_step: float = 1e-5,
    irregularity_samples: int = 2001,
    k_hertz: float | None = None,
    wheel_radius: float | None = None,
    rail_radius: float | None = None,
    E: float = 210e9,
    nu: float = 0.3,
    revolutions: int = 1,
) -> tuple:
    """Validated inputs of a run: (model, vehicle, contact spec, irregularity, wheel radius,
    settings). Shared by :func:`simulate` and the benchmark's independent baseline."""
    v = _speed(speed_ms, speed_kmh)
    vehicle = _as_vehicle(vehicle)
    fw, both = _flat_wheel(flat_wheel, vehicle.n_wheels)
    if wheel_radius is None:
        wr = _get(flat, "wheel_radius") if flat is not None else None
        wheel_radius = float(wr) if wr is not None else 0.5
    _check("wheel_radius", wheel_radius, positive=True)
    if rail_radius is None:
        rr = _get(flat, "rail_radius") if flat is not None else None
        rail_radius = float(rr) if rr is not None else 0.3
    pair = getattr(flat, "profiles", None)
    if contact == "hertz" and k_hertz is None and pair is not None:
        # a flat on real profiles: Hertz of their local curvatures at the contact point
        k_hertz = pair.k_hertz(E, nu)
    if contact == "table" and _whole_wheel.is_wheel(flat):
        from . import tables as _tables

        spec = _whole_wheel.table_regions(
            flat,
            table,
            lambda t: _contact_spec(contact, t, table_method, None, 0.5, 0.3, E, nu),
            hertz_constant(wheel_radius, rail_radius, E, nu),
            _tables._e_star(E, nu, None, None),
        )
    else:
        spec = _contact_spec(
            contact, table, table_method, k_hertz, wheel_radius, rail_radius, E, nu
        )
    model = track.model()
    if integrator == "rk4" and step is None:
        wmax = (
            2
            * math.pi
            * max(
                float(np.max(model.rail_frequencies())), float(np.max(model.sleeper_frequencies()))
            )
        )
        step = 0.5 / wmax
    for name, val in (
        ("rtol", rtol),
        ("atol", atol),
        ("max_step", max_step),
        ("output_step", output_step),
    ):
        _check(name, val, positive=True)
    _check("time_before", time_before, nonneg=True)
    _check("time_after", time_after, nonneg=True)
    if flat_position is not None:
        _check("flat_position", flat_position)
    settings = {
        "speed": v,
        "speed_kmh": v * 3.6,
        "flat_wheel": fw,
        "flat_both": both,
        "flat_position": None if flat_position is None else float(flat_position),
        "time_before": float(time_before),
        "time_after": float(time_after),
        "output_step": float(output_step),
        "track_outputs": bool(track_outputs),
        "integrator": integrator,
        "rtol": float(rtol),
        "atol": float(atol),
        "max_step": float(max_step),
        "step": float(step) if step is not None else 0.0,
    }
    if vehicle.n_wheels > 2:
        offsets = vehicle.axle_offsets
        settings["axle_offsets"] = offsets
        settings["flat_axle_offset"] = offsets[fw // 2]
    for side, z in zip(("rail_left", "rail_right"), _rails(rail), strict=True):
        settings[side] = None if z is None else (z.x.tolist(), z.z.tolist())
    if pair is not None:
        # the profiles' contact point and its local geometry (what their Hertz constant takes)
        rep = pair.report()
        settings["profiles"] = repr(pair)
        for key in ("contact_y", "rolling_radius", "contact_angle", "R_x", "R_y"):
            settings[f"profile_{key}"] = float(rep[key])
    wheel = _whole_wheel.is_wheel(flat)
    settings["whole_wheel_revolutions"] = int(revolutions) if wheel else None
    if flat is None:
        irr = None
    elif wheel:
        if abs(wheel_radius - flat.wheel_radius) > 1e-12 * flat.wheel_radius:
            raise ValueError(
                f"invalid wheel_radius: got {wheel_radius!r}, expected the WheelSurface's "
                f"{flat.wheel_radius!r} m (or None)"
            )
        irr = _whole_wheel.samples(flat, irregularity_samples, v * float(time_before))
    else:
        irr = _sample_flat(flat, irregularity_samples, wheel_radius)
    irr_arg = None if irr is None else (irr[0].tolist(), irr[1].tolist())
    return model, vehicle, spec, irr_arg, wheel_radius, settings


def simulate(
    track: Track,
    vehicle: Vehicle | None,
    flat: Any,
    speed: float | None = None,
    *,
    speed_ms: float | None = None,
    speed_kmh: float | None = None,
    contact: str | HertzContact | TableContact | KalkerContact = "hertz",
    integrator: str | Integrator = "rk45",
    output: Output | None = None,
    material: Material | None = None,
    flat_wheel: int | str = 0,
    flat_position: float | None = None,
    rail: Any = None,
    irregularity_samples: int = 2001,
    wheel_radius: float | None = None,
    rail_radius: float | None = None,
    table: Any = None,
    table_method: str | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    max_step: float | None = None,
    step: float | None = None,
    time_before: float | None = None,
    time_after: float | None = None,
    output_step: float | None = None,
    k_hertz: float | None = None,
    E: float | None = None,
    nu: float | None = None,
    kalker_grid: tuple[int, int] | None = None,
    kalker_margin: float | None = None,
    kalker_tol: float | None = None,
    flats: dict[Any, Any] | None = None,
) -> SimulationResult:
    """One run of the coupled model from static equilibrium through the flat.

    The speed is ``speed_kmh`` (km/h, as on the command line and in :func:`sweep`) or
    ``speed_ms`` (m/s), keyword-only; the positional ``speed`` (m/s) still works but is
    deprecated (a ``DeprecationWarning``) and goes in the next release. ``flat=None`` is a
    perfect wheel.

    ``contact``: "hertz" or :class:`HertzContact` (eq. 1, its ``k_hertz`` (N/m^1.5) or the one
    computed from ``wheel_radius`` (m; default: the flat's, else 0.5 m), ``rail_radius`` (m;
    default: the flat's, else 0.3 m) and the ``material``), :class:`TableContact` (a contact
    table, see the module doc) or "kalker" or :class:`KalkerContact` (Kalker's normal problem
    solved in the loop; needs a flat from :mod:`wheelflat_rs.geometry`). ``integrator``: "rk45",
    "rk4" or an :class:`Integrator` with its tolerances. ``output``: an :class:`Output`, the
    window of the run (``time_before`` s before the flat reaches the contact, its passage,
    ``time_after`` s after it) and its sample step. ``material``: a :class:`Material` (``E`` in
    Pa, ``nu``). The flat meets the rail at ``flat_position`` (m along the rail; default
    :meth:`Track.default_flat_position`), on the ``flat_wheel`` (0 or "left", 1 or "right", or
    "both": the same flat on both wheels at the same angle, as a locked wheelset's wheels wear
    it; the peak is then the larger of the two wheels', and ``force`` the left wheel's);
    ``irregularity_samples`` points sample it. ``rail``: the rail tops' irregularity, a
    :class:`wheelflat_rs.rail.RailIrregularity` under both wheels or ``{"left": ..., "right":
    ...}`` (see :mod:`wheelflat_rs.rail`); it adds to the wheel's in the contact, and the
    ``irregularity`` of the result is their sum. With ``flat=None`` the run covers
    ``time_before`` before ``flat_position`` and ``time_after`` after it.

    ``flats``: defects on several wheels, ``{wheel: flat}`` or ``{wheel: (flat, angle)}`` with
    the wheels named as ``flat_wheel`` ("left", "right", ``(wheelset, side)``) and ``angle``
    (rad, in [0, 2 pi)) each defect's angular position behind the reference flat, which is
    ``flat`` on ``flat_wheel`` when given, else the entry with the smallest angle (the result's
    ``force``, ``peak_force`` and ``irregularity`` are the reference flat's; every wheel's force
    is in ``contact_force``). A defect at ``angle`` meets the rail ``R angle`` after the
    reference one. With ``contact="table"`` or ``"kalker"`` all flats must be the reference flat
    (its contact serves every wheel); with Hertz contact they may differ.

    ``flat`` may be a whole wheel, a :class:`~wheelflat_rs.out_of_round.WheelSurface` (every
    defect and the out-of-round perimeter), with Hertz contact, or each defect's own in its zone
    and Hertz elsewhere: the in-loop Kalker solve or ``TableContact([table_0, ...])``, a table
    per defect in ``wheel.defects``'s order. The run rolls it over
    ``Output(revolutions=n)`` turns from its largest radius (docs/profiles.md, "A whole wheel in
    a run").

    The keywords of earlier versions, ``table``, ``table_method``, ``k_hertz``, ``kalker_grid``,
    ``kalker_margin``, ``kalker_tol`` (the contact law's), ``rtol``, ``atol``, ``max_step``,
    ``step`` (the integrator's), ``time_before``, ``time_after``, ``output_step`` (the output's)
    and ``E``, ``nu`` (the material's) still work for this release, with a
    ``DeprecationWarning``; with ``contact="table"``, ``table=`` is the table.
    """
    old = {
        "table": table,
        "table_method": table_method,
        "rtol": rtol,
        "atol": atol,
        "max_step": max_step,
        "step": step,
        "time_before": time_before,
        "time_after": time_after,
        "output_step": output_step,
        "k_hertz": k_hertz,
        "E": E,
        "nu": nu,
        "kalker_grid": kalker_grid,
        "kalker_margin": kalker_margin,
        "kalker_tol": kalker_tol,
    }
    given = sorted(k for k, v in old.items() if v is not None)
    if given:
        warnings.warn(
            f"simulate's keywords {', '.join(given)} are deprecated: give them in the option "
            "objects (contact=HertzContact/TableContact/KalkerContact(...), "
            "integrator=Integrator(...), output=Output(...), material=Material(...))",
            DeprecationWarning,
            stacklevel=2,
        )
    law, integ, window, mat = _options.resolve(contact, integrator, output, material, old)
    others = []
    vehicle = _as_vehicle(vehicle)
    if flats is not None:
        n_wheels = vehicle.n_wheels
        flat, flat_wheel, others = _wheel_flats.split(
            flats, flat, flat_wheel, n_wheels, lambda k: _flat_wheel(k, n_wheels)[0]
        )
    revolutions = _whole_wheel.check_revolutions(window.revolutions, flat)
    _whole_wheel.check_others(flat, others)
    model, vehicle, spec, irr_arg, wheel_radius, settings = _prepare(
        track,
        vehicle,
        flat,
        speed_ms=_deprecated_speed(speed, speed_ms, speed_kmh),
        speed_kmh=speed_kmh,
        contact=law.kind,
        table=getattr(law, "table", None),
        table_method=getattr(law, "method", None),
        integrator=integ.method,
        rtol=integ.rtol,
        atol=integ.atol,
        max_step=integ.max_step,
        step=integ.step,
        flat_wheel=flat_wheel,
        flat_position=flat_position,
        rail=rail,
        time_before=window.time_before,
        time_after=window.time_after,
        output_step=window.output_step,
        track_outputs=bool(window.fields),
        irregularity_samples=irregularity_samples,
        k_hertz=getattr(law, "k_hertz", None),
        wheel_radius=wheel_radius,
        rail_radius=rail_radius,
        E=mat.E,
        nu=mat.nu,
        revolutions=revolutions,
    )
    settings.update(_outputs.run_settings(window, track))
    if others:
        settings["wheel_defects"] = _wheel_flats.core_defects(
            others,
            flat,
            settings["flat_wheel"],
            law.kind,
            wheel_radius,
            vehicle.axle_offsets,
            _whole_wheel.other_wheels(irr_arg, irregularity_samples)
            if _whole_wheel.is_wheel(flat)
            else lambda f, _: _sample_flat(f, irregularity_samples, wheel_radius),
        )
    geom = None
    if spec["kind"] == "kalker":
        spec["nx"], spec["ny"] = law.grid
        _check("kalker_margin", law.margin, nonneg=True)
        spec["margin"] = float(law.margin)
        _check("kalker_tol", law.tol, positive=True)
        spec["tol"] = float(law.tol)
        geom = getattr(flat, "_core", None)
        if _whole_wheel.is_wheel(flat):
            k_h = hertz_constant(flat.wheel_radius, flat.rail_radius, mat.E, mat.nu)
            spec.update(_whole_wheel.kalker_regions(flat, k_h, spec["margin"]))
        elif flat is None or not isinstance(geom, _core.FlatGeometry):
            raise ValueError(
                "contact='kalker' needs a flat from wheelflat_rs.geometry (FreshFlat, "
                "RoundedFlat, ...): the in-loop solve uses its 3-D gap"
            )
    out = _core.dyn_simulate(model, vehicle.to_dict(), spec, irr_arg, wheel_radius, settings, geom)
    wheel = _whole_wheel.is_wheel(flat)
    # The rail arrays went to the core; the result's settings name what each rail had.
    rails = [settings.pop("rail_left"), settings.pop("rail_right")]
    if others:
        from ._results import wheel_names

        settings["wheel_defects"] = _wheel_flats.describe(others, wheel_names(vehicle.n_wheels))
    settings.update(
        rail=", ".join(
            f"{side}: {'none' if z is None else repr(r)}"
            for side, z, r in zip(("left", "right"), rails, _rails(rail), strict=True)
        ),
        contact=law.kind,
        k_hertz=spec.get("k_hertz"),
        track=track.name,
        n_rail_modes=out["n_rail_modes"],
        n_sleeper_modes=out["n_sleeper_modes"],
        start_position=out["start_position"],
        flat_rail_position=out["flat_rail_position"],
        flat_length=None if flat is None or wheel else float(_get(flat, "length")),
    )
    del settings["whole_wheel_revolutions"]
    if wheel:
        settings.update(wheel_surface=json.dumps(flat.params()), revolutions=revolutions)
    return SimulationResult(
        time=np.asarray(out["time"]),
        contact_force=np.vstack(out["contact_force"]),
        approach=np.vstack(out["approach"]),
        wheel_displacement=np.vstack(out["wheel_displacement"]),
        rail_displacement=np.vstack(out["rail_displacement"]),
        flat_position=np.asarray(out["flat_position"]),
        irregularity=np.asarray(out["irregularity"]),
        peak_force=float(out["peak_force"]),
        peak_time=float(out["peak_time"]),
        static_force=np.asarray(out["static_force"]),
        static_rail_displacement=np.asarray(out["static_rail_displacement"]),
        static_wheel_displacement=np.asarray(out["static_wheel_displacement"]),
        lost_contact=[(int(w), float(a), float(b)) for (w, a, b) in out["lost_contact"]],
        stats=dict(out["stats"]),
        settings=settings,
        **_outputs.shape(out, window, vehicle, settings),
    )
