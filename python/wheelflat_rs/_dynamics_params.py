"""The parameters of the coupled model: rails, sleepers, supports, tracks and vehicles.

Private: the classes are documented, imported and re-exported by :mod:`wheelflat_rs.dynamics`
(and the package); this module holds their values, checks and TOML reading and writing, and the
cache of the modal tracks the core builds from them. It imports nothing of the package but the
core. Units and conventions are those of :mod:`wheelflat_rs.dynamics`.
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


_SECTIONS = {"track", "rail", "sleeper", "railpad", "ballast", "vehicle"}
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
        return cls.from_toml_string(_read_text(path), source=str(path))

    @classmethod
    def from_toml_string(cls, text: str, source: str = "<string>") -> Track:
        """Same as :meth:`from_toml` from the file's text."""
        data = _parse_toml(text, source)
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

        # A case file may also hold the vehicle (Vehicle.from_toml reads it): checked here too,
        # so that a misspelt vehicle key is an error whichever of the two reads the file (a
        # table with a kind, a bogie or a car, is checked by wheelflat_rs.vehicles).
        veh = data.get("vehicle", {})
        if not (isinstance(veh, dict) and veh.get("kind", "wheelset") != "wheelset"):
            section("vehicle", (*_VEHICLE_KEYS, "kind"))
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
    def from_toml(cls, path: str | os.PathLike[str]) -> Vehicle:
        """The vehicle of a case file's ``[vehicle]`` table (SI units, the keys of this class
        but ``matrices``); missing keys, or a file without the table, take the defaults; unknown
        keys are an error naming the key."""
        return cls.from_toml_string(_read_text(path), source=str(path))

    @classmethod
    def from_toml_string(cls, text: str, source: str = "<string>") -> Vehicle:
        """Same as :meth:`from_toml` from the file's text."""
        data = _parse_toml(text, source)
        sec = data.get("vehicle", {})
        if not isinstance(sec, dict):
            raise ValueError(f"{source}: [vehicle] must be a table")
        for k in sec:
            if k not in _VEHICLE_KEYS:
                raise ValueError(
                    f"{source}: unknown key vehicle.{k!r} (expected one of {sorted(_VEHICLE_KEYS)})"
                )
        try:
            return cls(**sec)
        except ValueError as e:
            raise ValueError(f"{source}: {e}") from None

    def to_toml(self) -> str:
        """The vehicle as a TOML ``[vehicle]`` table that :meth:`from_toml` reads back (a
        vehicle given by its matrices has none)."""
        if self.matrices is not None:
            raise ValueError(
                "invalid vehicle: got a vehicle given by its matrices, expected one given by its "
                "parameters (a case file holds parameters)"
            )
        return tomli_w.dumps({"vehicle": {k: float(getattr(self, k)) for k in _VEHICLE_KEYS}})

    @classmethod
    def from_matrices(
        cls, mass, damping, stiffness, force, wheel_map, axle_offsets=None, axle_box_map=None
    ) -> Vehicle:
        """A user vehicle from the matrices of eq. 4 (validated by the core): ``mass`` (kg, or
        kg m^2 for rotations), ``damping`` (N s/m), ``stiffness`` (N/m), both n x n in the same
        DOF units, ``force`` (N, n, constant, gravity included, down positive) and ``wheel_map``
        (2 x n: wheel displacement per unit DOF; m/rad for a rotation).

        A vehicle on several wheelsets gives ``axle_offsets``, each wheelset's distance behind
        the first along the track (m: the first 0, non-decreasing; at most 8 wheelsets), and
        two rows of ``wheel_map`` per wheelset (row ``2 a`` its left wheel, on rail 0, row
        ``2 a + 1`` its right); see :mod:`wheelflat_rs.vehicles` for built-in ones.
        ``axle_box_map`` (n_wheels x n): the displacement of the axle box above each wheel per
        unit DOF, for the ``"axle_box_acceleration"`` output."""
        m = {
            "mass": np.asarray(mass, dtype=float).tolist(),
            "damping": np.asarray(damping, dtype=float).tolist(),
            "stiffness": np.asarray(stiffness, dtype=float).tolist(),
            "force": np.asarray(force, dtype=float).ravel().tolist(),
            "wheel_map": np.asarray(wheel_map, dtype=float).tolist(),
        }
        if axle_offsets is not None:
            m["axle_offsets"] = np.asarray(axle_offsets, dtype=float).ravel().tolist()
        if axle_box_map is not None:
            boxes = np.asarray(axle_box_map, dtype=float)
            rows = np.asarray(wheel_map).shape[0]
            if boxes.shape != (rows, np.asarray(mass).shape[0]) or not np.isfinite(boxes).all():
                raise ValueError(
                    f"invalid axle_box_map: got shape {boxes.shape}, expected finite values of "
                    f"shape {(rows, np.asarray(mass).shape[0])} (one row per wheel)"
                )
            m["axle_box_map"] = boxes.tolist()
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
            "axle_offsets": np.array(self.axle_offsets),
        }

    @property
    def axle_offsets(self) -> list[float]:
        """Each wheelset's distance behind the first (m; ``[0.0]`` for one wheelset)."""
        if self.matrices is not None and self.matrices.get("axle_offsets") is not None:
            return [float(x) for x in self.matrices["axle_offsets"]]
        return [0.0]

    @property
    def n_wheels(self) -> int:
        """Wheels of the vehicle (two per wheelset)."""
        return 2 * len(self.axle_offsets)


def _parse_toml(text: str, source: str) -> dict[str, Any]:
    """A case file's TOML, or a ValueError naming ``source``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{source}: not valid TOML: {e}") from None


def _read_text(path: str | os.PathLike[str]) -> str:
    with open(path, encoding="utf-8") as fh:
        return fh.read()


#: The keys of a case file's ``[vehicle]`` table.
_VEHICLE_KEYS = tuple(f.name for f in dataclasses.fields(Vehicle) if f.name != "matrices")

# The classes are public as ``wheelflat_rs.dynamics.<name>``: pickles (and so the content hashes
# that identify sweep runs in a store) name that module, as they did before this one existed.
for _cls in (Rail, Sleeper, Support, Track, Vehicle):
    _cls.__module__ = "wheelflat_rs.dynamics"
del _cls
