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
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from collections.abc import Iterable, Sequence
from dataclasses import InitVar, dataclass, field
from importlib import resources
from typing import Any

import numpy as np
import tomli_w

from . import _core

__all__ = [
    "Rail",
    "Sleeper",
    "Support",
    "Track",
    "Vehicle",
    "SimulationResult",
    "simulate",
    "hertz_constant",
]


def _check(name: str, value: Any, *, positive: bool = False, nonneg: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"invalid {name}: got {value!r}, expected a number")
    if not math.isfinite(value):
        raise ValueError(f"invalid {name}: got {value!r}, expected a finite number")
    if positive and not value > 0:
        raise ValueError(f"invalid {name}: got {value!r}, expected a finite number > 0")
    if nonneg and not value >= 0:
        raise ValueError(f"invalid {name}: got {value!r}, expected a finite number >= 0")


def _check_fields(obj: Any, prefix: str, positive: Iterable[str], nonneg: Iterable[str]) -> None:
    for n in positive:
        _check(f"{prefix}{n}", getattr(obj, n), positive=True)
    for n in nonneg:
        _check(f"{prefix}{n}", getattr(obj, n), nonneg=True)


@dataclass
class Rail:
    """Rail section and material (UIC60 by default); modal damping ratio of every rail mode.

    ``young`` and ``shear_modulus`` (Pa), ``density`` (kg/m^3), ``area`` (m^2), ``inertia``
    (second moment of area, m^4), ``shear_coefficient`` (Timoshenko's, 1), ``damping_ratio``
    (1).
    """

    young: float = 210e9
    shear_modulus: float = 81e9
    density: float = 7850.0
    area: float = 76.86e-4
    inertia: float = 3055e-8
    shear_coefficient: float = 0.4
    damping_ratio: float = 0.01

    def __post_init__(self) -> None:
        _check_fields(
            self,
            "rail.",
            ("young", "shear_modulus", "density", "area", "inertia", "shear_coefficient"),
            ("damping_ratio",),
        )

    @property
    def mass_per_length(self) -> float:
        """kg/m."""
        return self.density * self.area


@dataclass
class Sleeper:
    """Sleeper: ``model="flexible"`` (free-free Timoshenko modes up to ``max_frequency`` Hz, plus
    two static-correction modes for the rail-seat loads unless ``static_correction=False``) or
    ``"rigid"`` (heave and pitch only).

    ``length`` (m), ``young`` and ``shear_modulus`` (Pa), ``density`` (kg/m^3), ``area``
    (m^2), ``inertia`` (m^4), ``shear_coefficient`` (1), ``damping_ratio`` (1),
    ``n_elements``: finite elements along the sleeper for its modes.
    """

    model: str = "flexible"
    length: float = 2.6
    young: float = 10e9
    shear_modulus: float = 0.7e9
    density: float = 800.0
    area: float = 0.0375
    inertia: float = 7.03125e-5
    shear_coefficient: float = 5.0 / 6.0
    damping_ratio: float = 0.03
    max_frequency: float = 3000.0
    n_elements: int = 160
    static_correction: bool = True

    def __post_init__(self) -> None:
        if self.model not in ("flexible", "rigid"):
            raise ValueError(
                f"invalid sleeper.model: got {self.model!r}, expected 'flexible' or 'rigid'"
            )
        _check_fields(
            self,
            "sleeper.",
            (
                "length",
                "young",
                "shear_modulus",
                "density",
                "area",
                "inertia",
                "shear_coefficient",
                "max_frequency",
            ),
            ("damping_ratio",),
        )
        if not isinstance(self.static_correction, bool):
            raise ValueError(
                f"invalid sleeper.static_correction: got {self.static_correction!r}, "
                "expected true or false"
            )
        if not isinstance(self.n_elements, int) or not 8 <= self.n_elements <= 2000:
            raise ValueError(
                f"invalid sleeper.n_elements: got {self.n_elements!r}, expected an int in [8, 2000]"
            )

    @property
    def mass(self) -> float:
        """kg."""
        return self.density * self.area * self.length


@dataclass
class Support:
    """A spring-damper per rail seat: ``law`` is "linear" (``k d + c v``), "tensionless" (no
    tension: 0 when ``d <= 0`` or the force would pull) or "cubic" (``k d + k3 d^3 + c v``).

    ``stiffness`` k (N/m), ``damping`` c (N s/m), ``k3`` (N/m^3), for the compression ``d``
    (m) and its rate ``v`` (m/s); ``n_points`` (ballast only): the equal spring-dampers under
    each sleeper that share the rail seat's values.
    """

    stiffness: float
    damping: float
    law: str = "linear"
    k3: float = 0.0
    n_points: int | None = None

    #: Which support this is in error messages (``"railpad"``, ``"ballast"``); not a parameter.
    where: InitVar[str] = ""

    def __post_init__(self, where: str = "") -> None:
        self._validate(f"{where}." if where else "")

    def _validate(self, prefix: str) -> None:
        """Checks the values; errors name them with ``prefix`` (``"railpad."``, ...)."""
        if self.law not in ("linear", "tensionless", "cubic"):
            raise ValueError(
                f"invalid {prefix or 'support '}law: got {self.law!r}, "
                "expected 'linear', 'tensionless' or 'cubic'"
            )
        _check(f"{prefix}stiffness", self.stiffness, positive=True)
        _check(f"{prefix}damping", self.damping, nonneg=True)
        _check(f"{prefix}k3", self.k3)


_SECTIONS = {"track", "rail", "sleeper", "railpad", "ballast"}
_TOP = {"name", "description"}
_TRACK_KEYS_ORDER = ("n_bays", "sleeper_spacing", "gauge", "rail_max_frequency")
_TRACK_KEYS = set(_TRACK_KEYS_ORDER)


@dataclass
class Track:
    """A track: rails, sleepers, railpads, ballast and the modelled extent.

    ``Track.case_a()`` / ``Track.case_b()`` are the paper's two cases (reconstructed values, see
    the TOML files in ``wheelflat_rs/data``); every field can be changed, or a case loaded from a
    user's TOML file with ``Track.from_toml(path)``.

    ``n_bays`` sleeper bays modelled, ``sleeper_spacing`` and ``gauge`` (m),
    ``rail_max_frequency``: the highest rail mode kept (Hz).
    """

    rail: Rail = field(default_factory=Rail)
    sleeper: Sleeper = field(default_factory=Sleeper)
    railpad: Support = field(default_factory=lambda: Support(120e6, 20e3))
    ballast: Support = field(default_factory=lambda: Support(180e6, 60e3, n_points=8))
    n_bays: int = 40
    sleeper_spacing: float = 0.6
    gauge: float = 1.5
    rail_max_frequency: float = 5000.0
    name: str = "custom"
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.n_bays, int) or not 4 <= self.n_bays <= 2000:
            raise ValueError(f"invalid n_bays: got {self.n_bays!r}, expected an int in [4, 2000]")
        _check("sleeper_spacing", self.sleeper_spacing, positive=True)
        _check("gauge", self.gauge, positive=True)
        _check("rail_max_frequency", self.rail_max_frequency, positive=True)
        if self.ballast.n_points is None:
            self.ballast.n_points = 8

    # ---- construction ------------------------------------------------------------------
    @classmethod
    def case_a(cls) -> Track:
        """Case A: stiff track with hardwood sleepers (reconstruction)."""
        return cls._from_resource("case_a.toml")

    @classmethod
    def case_b(cls) -> Track:
        """Case B: soft track with concrete sleepers (reconstruction)."""
        return cls._from_resource("case_b.toml")

    @classmethod
    def _from_resource(cls, name: str) -> Track:
        text = resources.files("wheelflat_rs").joinpath("data", name).read_text("utf-8")
        return cls.from_toml_string(text, source=name)

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> Track:
        """Loads a track from a TOML file laid out like the built-in case files. Missing keys
        take the defaults of this class; unknown keys are an error naming the key."""
        with open(path, encoding="utf-8") as fh:
            return cls.from_toml_string(fh.read(), source=str(path))

    @classmethod
    def from_toml_string(cls, text: str, source: str = "<string>") -> Track:
        """Same as :meth:`from_toml` from the file's text."""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"{source}: not valid TOML: {e}") from None
        for key in data:
            if key not in _SECTIONS | _TOP:
                raise ValueError(
                    f"{source}: unknown key {key!r} (expected one of {sorted(_SECTIONS | _TOP)})"
                )

        def section(name: str, allowed: Iterable[str]) -> dict[str, Any]:
            sec = data.get(name, {})
            if not isinstance(sec, dict):
                raise ValueError(f"{source}: [{name}] must be a table")
            allowed = set(allowed)
            for k in sec:
                if k not in allowed:
                    raise ValueError(
                        f"{source}: unknown key {name}.{k!r} (expected one of {sorted(allowed)})"
                    )
            return dict(sec)

        rail_keys = [f.name for f in dataclasses.fields(Rail)]
        sleeper_keys = [f.name for f in dataclasses.fields(Sleeper)]
        sup_keys = ["stiffness", "damping", "law", "k3"]
        tr = section("track", _TRACK_KEYS)
        pad = section("railpad", sup_keys)
        bal = section("ballast", [*sup_keys, "n_points"])
        defaults = cls()
        pad = {**dataclasses.asdict(defaults.railpad), **pad}
        bal = {**dataclasses.asdict(defaults.ballast), **bal}
        pad.pop("n_points", None)
        return cls(
            rail=Rail(**section("rail", rail_keys)),
            sleeper=Sleeper(**section("sleeper", sleeper_keys)),
            railpad=Support(**pad, where="railpad"),
            ballast=Support(**bal, where="ballast"),
            name=str(data.get("name", "custom")),
            description=str(data.get("description", "")),
            **tr,
        )

    def to_toml(self) -> str:
        """The track as a TOML document that :meth:`from_toml` reads back."""
        doc: dict[str, Any] = {
            "name": str(self.name),
            "description": str(self.description),
            "track": {k: _toml_plain(getattr(self, k)) for k in _TRACK_KEYS_ORDER},
        }
        for name in ("rail", "sleeper", "railpad", "ballast"):
            doc[name] = {
                k: _toml_plain(v)
                for k, v in dataclasses.asdict(getattr(self, name)).items()
                if v is not None and not (name == "railpad" and k == "n_points")
            }
        return tomli_w.dumps(doc)

    # ---- the modal model ---------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain parameters as the core reads them."""
        d = {
            "rail": dataclasses.asdict(self.rail),
            "sleeper": dataclasses.asdict(self.sleeper),
            "railpad": dataclasses.asdict(self.railpad),
            "ballast": dataclasses.asdict(self.ballast),
            "n_bays": self.n_bays,
            "sleeper_spacing": float(self.sleeper_spacing),
            "gauge": float(self.gauge),
            "rail_max_frequency": float(self.rail_max_frequency),
        }
        return d

    def model(self) -> Any:
        """The built modal track (cached on the parameter values)."""
        self.__post_init__()
        for s in (self.rail, self.sleeper):
            s.__post_init__()
        self.railpad._validate("railpad.")
        self.ballast._validate("ballast.")
        key = repr(self.to_dict())
        m = _MODEL_CACHE.get(key)
        if m is None:
            m = _core.DynTrackModel(self.to_dict())
            if len(_MODEL_CACHE) >= 8:
                _MODEL_CACHE.pop(next(iter(_MODEL_CACHE)))
            _MODEL_CACHE[key] = m
        return m

    @property
    def length(self) -> float:
        """Length of the simply supported rail span (m)."""
        return self.n_bays * self.sleeper_spacing

    def rail_frequencies(self) -> np.ndarray:
        """Kept rail mode frequencies (Hz)."""
        return np.asarray(self.model().rail_frequencies())

    def sleeper_frequencies(self) -> np.ndarray:
        """Kept sleeper mode frequencies (Hz), the two rigid modes (0 Hz) first."""
        return np.asarray(self.model().sleeper_frequencies())

    def position(self, position: float | str) -> float:
        """A rail position (m) from a distance or "sleeper" / "midspan" (near the middle)."""
        if isinstance(position, str):
            return float(self.model().named_position(position))
        _check("position", position, nonneg=True)
        return float(position)

    def default_flat_position(self) -> float:
        """Where the flat centre meets the rail by default (m): 1/sqrt(2) of the bay containing
        the middle of the track after its first sleeper."""
        return float(self.model().default_flat_position())

    def receptance(
        self, frequencies: Sequence[float] | np.ndarray, position: float | str = "midspan"
    ) -> np.ndarray:
        """Complex vertical point receptance (m/N) of rail 0 at ``position`` for frequencies in Hz,
        from the same modes as the time model (linear parts of the support laws)."""
        f = np.asarray(frequencies, dtype=float).ravel()
        re, im = self.model().receptance(f.tolist(), self.position(position))
        return np.asarray(re) + 1j * np.asarray(im)


_MODEL_CACHE: dict[str, Any] = {}


def _toml_plain(v: Any) -> Any:
    """A value as the TOML writer takes it (a NumPy scalar as the Python number it holds)."""
    if isinstance(v, bool | str):
        return v
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        return float(v)
    return v


@dataclass
class Vehicle:
    """The lumped vehicle of eq. 4 (per-wheel values unless stated; reconstruction values).

    Degrees of freedom ``[z_wheelset, roll, z_sprung_left, z_sprung_right]``; set ``matrices`` to
    a dict with ``mass``, ``damping``, ``stiffness`` (n x n), ``force`` (n, constant external force
    including gravity, down positive) and ``wheel_map`` (2 x n, wheel displacements from the DOFs)
    to use your own vehicle instead.

    ``wheelset_mass`` and ``sprung_mass`` (kg; the sprung mass above each wheel),
    ``roll_inertia`` of the wheelset (kg m^2), ``primary_stiffness`` (N/m) and
    ``primary_damping`` (N s/m) per wheel, ``static_load`` the static wheel load (N),
    ``contact_half_spacing`` and ``suspension_half_spacing`` (m, from the track centre line),
    ``gravity`` (m/s^2).
    """

    wheelset_mass: float = 1600.0
    roll_inertia: float = 800.0
    sprung_mass: float = 650.0
    primary_stiffness: float = 1.2e6
    primary_damping: float = 10e3
    static_load: float = 100e3
    contact_half_spacing: float = 0.75
    suspension_half_spacing: float = 1.0
    gravity: float = 9.81
    matrices: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        _check_fields(
            self,
            "vehicle.",
            (
                "wheelset_mass",
                "roll_inertia",
                "sprung_mass",
                "primary_stiffness",
                "static_load",
                "contact_half_spacing",
                "suspension_half_spacing",
            ),
            ("primary_damping", "gravity"),
        )

    @classmethod
    def default(cls) -> Vehicle:
        """The default wheelset with primary suspension and sprung masses."""
        return cls()

    @classmethod
    def from_matrices(cls, mass, damping, stiffness, force, wheel_map) -> Vehicle:
        """A user vehicle from the matrices of eq. 4 (validated by the core): ``mass`` (kg, or
        kg m^2 for rotations), ``damping`` (N s/m), ``stiffness`` (N/m), both n x n in the same
        DOF units, ``force`` (N, n, constant, gravity included, down positive) and ``wheel_map``
        (2 x n: wheel displacement per unit DOF; m/rad for a rotation)."""
        m = {
            "mass": np.asarray(mass, dtype=float).tolist(),
            "damping": np.asarray(damping, dtype=float).tolist(),
            "stiffness": np.asarray(stiffness, dtype=float).tolist(),
            "force": np.asarray(force, dtype=float).ravel().tolist(),
            "wheel_map": np.asarray(wheel_map, dtype=float).tolist(),
        }
        v = cls(matrices=m)
        v.system_matrices()  # validate now
        return v

    def to_dict(self) -> dict[str, Any]:
        """Plain parameters as the core reads them."""
        self.__post_init__()
        return dataclasses.asdict(self)

    def system_matrices(self) -> dict[str, np.ndarray]:
        """The matrices of eq. 4: ``mass``, ``damping``, ``stiffness``, ``force``, ``wheel_map``."""
        m, d, k, f, b = _core.dyn_vehicle_matrices(self.to_dict())
        return {
            "mass": np.array(m),
            "damping": np.array(d),
            "stiffness": np.array(k),
            "force": np.array(f),
            "wheel_map": np.array(b),
        }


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
    """One run. Per-wheel arrays have shape ``(2, n)`` (row 0 the left wheel, on rail 0).

    ``time`` (s, shape ``(n,)``); per wheel ``contact_force`` (N), ``approach`` (m),
    ``wheel_displacement`` and ``rail_displacement`` (m, down positive; the rail under the
    wheel); ``flat_position`` s and ``irregularity`` r(s) (m, shape ``(n,)``); ``peak_force``
    (N) and ``peak_time`` (s) of the flat wheel; ``static_force`` (N), and
    ``static_rail_displacement`` and ``static_wheel_displacement`` (m) of each wheel;
    ``lost_contact``: ``(wheel, start, end)`` intervals (s) without contact; ``stats`` of the
    integrator; ``settings`` of the run (``speed`` in m/s, ``speed_kmh`` in km/h, ...).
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

    @property
    def force(self) -> np.ndarray:
        """Contact force of the wheel with the flat (N)."""
        return self.contact_force[self.settings["flat_wheel"]]

    @property
    def lost_contact_duration(self) -> float:
        """Total time without contact of the flat wheel (s)."""
        w = self.settings["flat_wheel"]
        return float(sum(b - a for (i, a, b) in self.lost_contact if i == w))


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
            raise ValueError("contact='table' needs table=... (an object with positions and fit())")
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


def _speed(speed: float | None, speed_kmh: float | None) -> float:
    if (speed is None) == (speed_kmh is None):
        raise ValueError("give exactly one of speed (m/s) and speed_kmh (km/h)")
    v = float(speed) if speed is not None else float(speed_kmh) / 3.6
    if not math.isfinite(v) or v <= 0:
        raise ValueError(
            f"invalid speed: got {speed if speed is not None else speed_kmh!r}"
            f"{' m/s' if speed is not None else ' km/h'}, expected a finite speed > 0"
        )
    if v > MAX_SPEED:
        raise ValueError(f"invalid speed: got {v!r}, expected a speed in (0, {MAX_SPEED:g}] m/s")
    return v


def _prepare(
    track: Track,
    vehicle: Vehicle | None,
    flat: Any,
    speed: float | None = None,
    *,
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
    time_before: float = 0.002,
    time_after: float = 0.025,
    output_step: float = 1e-5,
    irregularity_samples: int = 2001,
    k_hertz: float | None = None,
    wheel_radius: float | None = None,
    rail_radius: float = 0.3,
    E: float = 210e9,
    nu: float = 0.3,
) -> tuple:
    """Validated inputs of a run: (model, vehicle, contact spec, irregularity, wheel radius,
    settings). Shared by :func:`simulate` and the benchmark's independent baseline."""
    v = _speed(speed, speed_kmh)
    if vehicle is None:
        vehicle = Vehicle.default()
    if flat_wheel in ("left", 0):
        fw = 0
    elif flat_wheel in ("right", 1):
        fw = 1
    else:
        raise ValueError(f"invalid flat_wheel: got {flat_wheel!r}, expected 0/'left' or 1/'right'")
    if wheel_radius is None:
        wr = _get(flat, "wheel_radius") if flat is not None else None
        wheel_radius = float(wr) if wr is not None else 0.5
    _check("wheel_radius", wheel_radius, positive=True)
    spec = _contact_spec(contact, table, table_method, k_hertz, wheel_radius, rail_radius, E, nu)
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
        "flat_position": None if flat_position is None else float(flat_position),
        "time_before": float(time_before),
        "time_after": float(time_after),
        "output_step": float(output_step),
        "integrator": integrator,
        "rtol": float(rtol),
        "atol": float(atol),
        "max_step": float(max_step),
        "step": float(step) if step is not None else 0.0,
    }
    irr = None if flat is None else _sample_flat(flat, irregularity_samples, wheel_radius)
    irr_arg = None if irr is None else (irr[0].tolist(), irr[1].tolist())
    return model, vehicle, spec, irr_arg, wheel_radius, settings


def simulate(
    track: Track,
    vehicle: Vehicle | None,
    flat: Any,
    speed: float | None = None,
    *,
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
    time_before: float = 0.002,
    time_after: float = 0.025,
    output_step: float = 1e-5,
    irregularity_samples: int = 2001,
    k_hertz: float | None = None,
    wheel_radius: float | None = None,
    rail_radius: float = 0.3,
    E: float = 210e9,
    nu: float = 0.3,
    kalker_grid: tuple[int, int] = (24, 24),
    kalker_margin: float = 0.02,
    kalker_tol: float = 1e-8,
) -> SimulationResult:
    """One run of the coupled model from static equilibrium through the flat.

    ``speed`` (m/s) or ``speed_kmh`` (km/h); ``flat=None`` is a perfect wheel. ``contact``:
    "hertz" (eq. 1; ``k_hertz`` (N/m^1.5) or computed from ``wheel_radius`` (m; default: the
    flat's, else 0.5 m), ``rail_radius`` (m), ``E`` (Pa), ``nu``), "table" (see the module doc;
    ``table=``) or "kalker" (Kalker's normal
    problem solved in the loop on a ``kalker_grid`` PCA fitted to the contact wherever
    ``|s| <= flat.length/2 + kalker_margin`` (m), Hertz elsewhere; needs a flat from
    :mod:`wheelflat_rs.geometry`; ``kalker_tol`` is the relative tolerance of each solve).
    ``integrator``: "rk45"
    (``rtol``, ``atol`` in m of displacement, step ceiling ``max_step`` s) or "rk4" (fixed
    ``step`` s, default ``0.5 / w_max``). The run covers ``time_before`` s before the flat
    reaches the contact, its passage and ``time_after`` s after it; output every
    ``output_step`` s. The flat meets the rail at ``flat_position`` (m along the rail; default
    :meth:`Track.default_flat_position`).
    """
    model, vehicle, spec, irr_arg, wheel_radius, settings = _prepare(
        track,
        vehicle,
        flat,
        speed,
        speed_kmh=speed_kmh,
        contact=contact,
        table=table,
        table_method=table_method,
        integrator=integrator,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
        step=step,
        flat_wheel=flat_wheel,
        flat_position=flat_position,
        time_before=time_before,
        time_after=time_after,
        output_step=output_step,
        irregularity_samples=irregularity_samples,
        k_hertz=k_hertz,
        wheel_radius=wheel_radius,
        rail_radius=rail_radius,
        E=E,
        nu=nu,
    )
    geom = None
    if spec["kind"] == "kalker":
        spec["nx"], spec["ny"] = kalker_grid
        _check("kalker_margin", kalker_margin, nonneg=True)
        spec["margin"] = float(kalker_margin)
        _check("kalker_tol", kalker_tol, positive=True)
        spec["tol"] = float(kalker_tol)
        geom = getattr(flat, "_core", None)
        if flat is None or not isinstance(geom, _core.FlatGeometry):
            raise ValueError(
                "contact='kalker' needs a flat from wheelflat_rs.geometry (FreshFlat, "
                "RoundedFlat, ...): the in-loop solve uses its 3-D gap"
            )
    out = _core.dyn_simulate(model, vehicle.to_dict(), spec, irr_arg, wheel_radius, settings, geom)
    settings.update(
        contact=contact,
        k_hertz=spec.get("k_hertz"),
        track=track.name,
        n_rail_modes=out["n_rail_modes"],
        n_sleeper_modes=out["n_sleeper_modes"],
        start_position=out["start_position"],
        flat_rail_position=out["flat_rail_position"],
        flat_length=None if flat is None else float(_get(flat, "length")),
    )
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
    )
