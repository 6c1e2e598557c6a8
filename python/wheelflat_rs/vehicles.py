"""Vehicles on several wheelsets: a bogie under its share of the car body, and a full car.

Each builds the matrices of eq. 4 (``M w'' + D w' + K w = f - B^T F``, down positive) and
returns them as a :class:`wheelflat_rs.dynamics.Vehicle` whose wheelsets run at their own
distances behind the first (``axle_offsets``), every wheel on the same modal track.

Degrees of freedom, in this order:

- per wheelset ``a`` (leading first): bounce ``z_a`` and roll ``theta_a``; its left wheel
  (rail 0) is at lateral ``+contact_half_spacing`` and moves by ``z_a + y theta_a``;
- per bogie: frame bounce ``z_b``, pitch ``beta_b`` and roll ``phi_b``; the frame's point at
  ``(xi, y)`` (``xi`` forward of the frame centre, ``y`` to the left) moves by
  ``z_b + xi beta_b + y phi_b``;
- the car body: bounce ``z_c`` (a bogie under its share of the body) and, for a full car, pitch
  ``beta_c`` about the body centre (the bogie centres at ``xi = +-bogie_spacing / 2``).

Primary springs and dampers act per axle box, between wheelset ``a`` at ``y = +-a_p``
(``primary_half_spacing``) and the frame point above it; secondary ones per side of each bogie,
between the frame at ``(0, +-a_s)`` and the body above the bogie centre (the body does not roll:
its roll is left out, as the vertical wheel-rail problem needs). Gravity acts on every mass,
and a constant force on the body makes up the static wheel load ``Q`` of every wheel:
``P = n_wheels Q - g (sum of the masses)``.

The default values are reconstructions of a passenger bogie of the kind the default wheelset
belongs to (1600 kg wheelset, 1.2 MN/m primary spring per axle box as the default vehicle's):
a 2.5 m wheelbase, a 2600 kg frame, a 20 t body share per bogie; they are typical values, not
those of a particular vehicle.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._dynamics_params import Vehicle

__all__ = ["Bogie", "FullCar"]


def _positive(name: str, value: Any, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"invalid {name}: got {value!r}, expected a number") from None
    ok = np.isfinite(v) and (v >= 0.0 if allow_zero else v > 0.0)
    if not ok:
        rng = "a finite number >= 0" if allow_zero else "a finite number > 0"
        raise ValueError(f"invalid {name}: got {value!r}, expected {rng}")
    return v


@dataclass
class _RailVehicle:
    """Parameters shared by :class:`Bogie` and :class:`FullCar` (SI units)."""

    #: Wheelsets per bogie, and the distance between neighbouring ones (m).
    axles_per_bogie: int = 2
    axle_spacing: float = 2.5
    wheelset_mass: float = 1600.0
    wheelset_roll_inertia: float = 800.0
    frame_mass: float = 2600.0
    frame_pitch_inertia: float = 1500.0
    frame_roll_inertia: float = 1200.0
    #: Primary suspension per axle box (N/m, N s/m) and half its lateral spacing (m).
    primary_stiffness: float = 1.2e6
    primary_damping: float = 10e3
    primary_half_spacing: float = 1.0
    #: Secondary suspension per side of a bogie (N/m, N s/m) and half its lateral spacing (m).
    secondary_stiffness: float = 0.4e6
    secondary_damping: float = 20e3
    secondary_half_spacing: float = 1.0
    #: Static load of every wheel (N).
    static_load: float = 100e3
    contact_half_spacing: float = 0.75
    gravity: float = 9.81

    _POSITIVE = (
        "axle_spacing",
        "wheelset_mass",
        "wheelset_roll_inertia",
        "frame_mass",
        "frame_pitch_inertia",
        "frame_roll_inertia",
        "primary_stiffness",
        "primary_half_spacing",
        "secondary_stiffness",
        "secondary_half_spacing",
        "static_load",
        "contact_half_spacing",
    )
    _NON_NEGATIVE = ("primary_damping", "secondary_damping", "gravity")

    def _check(self) -> None:
        n = self.axles_per_bogie
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 2 <= n <= 4:
            # One wheelset under a frame would leave the frame's pitch without a spring.
            raise ValueError(f"invalid axles_per_bogie: got {n!r}, expected an int from 2 to 4")
        for name in self._POSITIVE:
            _positive(name, getattr(self, name))
        for name in self._NON_NEGATIVE:
            _positive(name, getattr(self, name), allow_zero=True)

    # The body: (masses, inertias) of its DOFs and the longitudinal positions of the bogie
    # centres on it; filled in by the subclasses.
    def _body(self) -> tuple[list[float], list[float]]:
        raise NotImplementedError

    def to_vehicle(self) -> Vehicle:
        """The vehicle's matrices as a :class:`~wheelflat_rs.dynamics.Vehicle` (with its
        wheelsets' ``axle_offsets``)."""
        self._check()
        body_masses, centres = self._body()
        nb = len(centres)
        na_b = int(self.axles_per_bogie)
        na = nb * na_b
        nbody = len(body_masses)
        n = 2 * na + 3 * nb + nbody
        m = np.zeros(n)
        k = np.zeros((n, n))
        c = np.zeros((n, n))
        f = np.zeros(n)
        b = np.zeros((2 * na, n))
        boxes = np.zeros((2 * na, n))
        g = float(self.gravity)
        frame0 = 2 * na
        body0 = frame0 + 3 * nb
        # Wheelset positions forward of their bogie's centre, leading first.
        xi_axle = [(0.5 * (na_b - 1) - i) * self.axle_spacing for i in range(na_b)]
        offsets = []

        def spring(e: np.ndarray, stiffness: float, damping: float) -> None:
            k[:, :] += stiffness * np.outer(e, e)
            c[:, :] += damping * np.outer(e, e)

        for bi, xc in enumerate(centres):
            fz = frame0 + 3 * bi
            m[fz : fz + 3] = (self.frame_mass, self.frame_pitch_inertia, self.frame_roll_inertia)
            f[fz] = self.frame_mass * g
            for i, xi in enumerate(xi_axle):
                a = bi * na_b + i
                offsets.append(centres[0] + xi_axle[0] - (xc + xi))
                m[2 * a : 2 * a + 2] = (self.wheelset_mass, self.wheelset_roll_inertia)
                f[2 * a] = self.wheelset_mass * g
                ac = self.contact_half_spacing
                b[2 * a, 2 * a : 2 * a + 2] = (1.0, ac)
                b[2 * a + 1, 2 * a : 2 * a + 2] = (1.0, -ac)
                # The axle boxes above the wheels, at the primary springs.
                boxes[2 * a, 2 * a : 2 * a + 2] = (1.0, self.primary_half_spacing)
                boxes[2 * a + 1, 2 * a : 2 * a + 2] = (1.0, -self.primary_half_spacing)
                for y in (self.primary_half_spacing, -self.primary_half_spacing):
                    e = np.zeros(n)
                    e[2 * a], e[2 * a + 1] = 1.0, y
                    e[fz], e[fz + 1], e[fz + 2] = -1.0, -xi, -y
                    spring(e, self.primary_stiffness, self.primary_damping)
            for y in (self.secondary_half_spacing, -self.secondary_half_spacing):
                e = np.zeros(n)
                e[fz], e[fz + 2] = 1.0, y
                e[body0] = -1.0
                if nbody > 1:
                    e[body0 + 1] = -xc
                spring(e, self.secondary_stiffness, self.secondary_damping)
        m[body0:] = body_masses
        f[body0] = body_masses[0] * g
        total = float(np.sum(m[0 : 2 * na : 2])) + nb * self.frame_mass + body_masses[0]
        p = 2 * na * self.static_load - g * total
        if p < 0.0:
            raise ValueError(
                f"invalid static_load: got {self.static_load!r}, expected at least the weight "
                f"each wheel carries, {g * total / (2 * na):.6g} N"
            )
        f[body0] += p
        offsets = np.asarray(offsets, dtype=float)
        offsets -= offsets[0]
        return Vehicle.from_matrices(
            np.diag(m), c, k, f, b, axle_offsets=offsets, axle_box_map=boxes
        )

    @property
    def n_wheels(self) -> int:
        """Wheels of the vehicle (two per wheelset)."""
        return 2 * int(self.axles_per_bogie) * len(self._body()[1])

    def params(self) -> dict[str, Any]:
        """The parameters as a plain dict."""
        return dataclasses.asdict(self)


@dataclass
class Bogie(_RailVehicle):
    """A bogie under its share of the car body (a half car): ``axles_per_bogie`` wheelsets
    ``axle_spacing`` apart, frame bounce, pitch and roll, primary suspension per axle box,
    secondary suspension per side to ``body_mass`` (kg, bounce only). See the module text for
    the degrees of freedom and the defaults (reconstructions)."""

    body_mass: float = 20000.0

    def _check(self) -> None:
        super()._check()
        _positive("body_mass", self.body_mass)

    def _body(self) -> tuple[list[float], list[float]]:
        return [float(self.body_mass)], [0.0]


@dataclass
class FullCar(_RailVehicle):
    """A car on two bogies ``bogie_spacing`` apart (m, between their centres): each bogie as in
    :class:`Bogie`, the body with bounce (``body_mass``, kg) and pitch
    (``body_pitch_inertia``, kg m^2). The wheelsets span ``bogie_spacing + axle_spacing``: the
    track must be that much longer than for one wheelset (``Track(n_bays=...)``)."""

    bogie_spacing: float = 17.5
    body_mass: float = 40000.0
    body_pitch_inertia: float = 1.2e6

    def _check(self) -> None:
        super()._check()
        for name in ("bogie_spacing", "body_mass", "body_pitch_inertia"):
            _positive(name, getattr(self, name))
        if self.bogie_spacing <= (self.axles_per_bogie - 1) * self.axle_spacing:
            raise ValueError(
                f"invalid bogie_spacing: got {self.bogie_spacing!r}, expected more than one "
                f"bogie's wheelbase, {(self.axles_per_bogie - 1) * self.axle_spacing} m"
            )

    def _body(self) -> tuple[list[float], list[float]]:
        half = 0.5 * float(self.bogie_spacing)
        return [float(self.body_mass), float(self.body_pitch_inertia)], [half, -half]


#: The vehicle kinds a case file's ``[vehicle]`` table may name (``kind = "..."``).
KINDS = {"bogie": Bogie, "full-car": FullCar}


def from_toml_string(text: str, source: str = "<string>") -> Vehicle | Bogie | FullCar:
    """The vehicle of a case file's ``[vehicle]`` table: with ``kind = "bogie"`` or
    ``"full-car"`` a :class:`Bogie` / :class:`FullCar` of the table's other keys (this class's
    fields, SI units), else (``kind = "wheelset"`` or no kind) the one-wheelset
    :class:`~wheelflat_rs.dynamics.Vehicle` (``Vehicle.from_toml``). Unknown keys are an error
    naming the key."""
    import tomli_w

    from ._dynamics_params import _parse_toml

    sec = _parse_toml(text, source).get("vehicle", {})
    if not isinstance(sec, dict):
        raise ValueError(f"{source}: [vehicle] must be a table")
    kind = sec.get("kind", "wheelset")
    rest = {k: v for k, v in sec.items() if k != "kind"}
    if kind == "wheelset":
        return Vehicle.from_toml_string(tomli_w.dumps({"vehicle": rest}), source)
    cls = KINDS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise ValueError(
            f"{source}: invalid vehicle.kind: got {kind!r}, expected 'wheelset', 'bogie' or "
            "'full-car'"
        )
    names = {f.name for f in dataclasses.fields(cls)}
    for k in rest:
        if k not in names:
            raise ValueError(
                f"{source}: unknown key vehicle.{k!r} for kind {kind!r} (expected one of "
                f"{sorted(names)})"
            )
    try:
        return cls(**rest)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{source}: {e}") from None


def from_toml(path: Any) -> Vehicle | Bogie | FullCar:
    """:func:`from_toml_string` of a case file."""
    with open(path, encoding="utf-8") as fh:
        return from_toml_string(fh.read(), source=str(path))


def to_toml(vehicle: Bogie | FullCar) -> str:
    """A :class:`Bogie` or :class:`FullCar` as a case file's ``[vehicle]`` table that
    :func:`from_toml_string` reads back."""
    import tomli_w

    kind = {Bogie: "bogie", FullCar: "full-car"}[type(vehicle)]
    return tomli_w.dumps({"vehicle": {"kind": kind, **dataclasses.asdict(vehicle)}})
