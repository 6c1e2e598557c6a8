"""Wheel-flat geometry: flat shapes, the irregularity function and the 3-D contact gap.

Shapes (paper, eqs. 5-7; the project's physics reference, section 3), as the perimeter height
``z(xi)`` above the lowest point of the round wheel of radius ``R``, ``xi`` the arc coordinate from
the flat centre:

- :class:`FreshFlat` (eqs. 5, 6): ``z = d`` on the chord ``|xi| < Lo/2``,
  ``Lo = sqrt(8 R d - 4 d^2)``;
- :class:`RoundedFlat` (eq. 7, literally): ``z = c(xi) + L^2 / (4 pi^2 R) (1 + cos(2 pi xi / L))``
  on ``|xi| <= L/2``, default ``L = 4 sqrt(R d)``. Taken literally it removes ``8 d / pi^2`` at the
  centre (0.507 mm for d = 0.625 mm), not ``d``;
- :class:`IntermediateFlat`: the mean of the fresh and rounded perimeters;
- :class:`CosineFlat`: the "1 - cos" flat of the literature, of depth ``d`` and length ``L``;
- :class:`SampledPerimeter`: a user's perimeter ``z(xi)`` (e.g. measured), linear between samples.

``c(x) = R - sqrt(R^2 - x^2)`` is the round wheel. On the crowned rail (transverse radius ``Rr``,
1:40 conical tread) the flat's depth falls off laterally, ``d(eta) = d - (Rr - sqrt(Rr^2 -
eta^2))``, each section carrying its own flat (``lateral=True``, the default).

The irregularity ``r(s) >= 0`` is the drop of the wheel centre with the flat centre at ``s`` from
the nominal contact point (Tunna's improved model), ``r(s) = min_x [c(x) + Delta(x - s)]`` with
``Delta = z - c`` the removed material (small-angle form with the exact wheel circle; for the fresh
flat exactly ``r(s) = c(Lo/2 - |s|)`` for ``|s| < Lo/2``, whose small-angle form is ``(Lo/2 -
|s|)^2 / (2R)``). The contact gap at flat position ``s`` is ``h(x, y) = c(x) + Delta_y(x - s) +
(Rr - sqrt(Rr^2 - y^2)) - r(s)``, ``h >= 0`` with ``min h = 0``. SI units throughout.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import _core

__all__ = [
    "FreshFlat",
    "RoundedFlat",
    "IntermediateFlat",
    "CosineFlat",
    "SampledPerimeter",
    "fresh_flat_depth",
    "fresh_flat_length",
]


def _real(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"invalid {name}: got {value!r}, expected a finite number > 0") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"invalid {name}: got {value!r}, expected a finite number > 0")
    return v


def fresh_flat_length(depth: float, wheel_radius: float = 0.5) -> float:
    """Chord length ``Lo = sqrt(8 R d - 4 d^2)`` (m) of a fresh flat of depth ``d`` (m) on a
    wheel of radius ``wheel_radius`` R (m) (eq. 5)."""
    d = _real("depth", depth)
    r = _real("wheel_radius", wheel_radius)
    if d >= r:
        raise ValueError(f"invalid depth: got {depth!r}, expected a depth < wheel_radius = {r}")
    return math.sqrt(8.0 * r * d - 4.0 * d * d)


def fresh_flat_depth(length: float, wheel_radius: float = 0.5) -> float:
    """Depth ``d = R - sqrt(R^2 - Lo^2 / 4)`` (m) of a fresh flat of chord length ``Lo`` (m) on
    a wheel of radius ``wheel_radius`` R (m) (eq. 5)."""
    lo = _real("length", length)
    r = _real("wheel_radius", wheel_radius)
    if lo >= 2.0 * r:
        raise ValueError(
            f"invalid length: got {length!r}, expected a chord shorter than the diameter {2 * r}"
        )
    x2 = 0.25 * lo * lo
    return x2 / (r + math.sqrt(r * r - x2))


class _Flat:
    """Common behaviour of the flat shapes (not instantiated directly)."""

    _core: _core.FlatGeometry
    kind: str

    @property
    def depth(self) -> float:
        """Nominal depth ``d`` (m). For fresh, rounded and intermediate flats the fresh flat's
        depth, for the cosine flat its depth, for a sampled perimeter the largest removed
        material."""
        return self._core.depth

    @property
    def length(self) -> float:
        """Length along the perimeter (m); ``r(s) = 0`` for ``|s| >= length / 2``."""
        return self._core.length

    @property
    def wheel_radius(self) -> float:
        """Rolling radius R of the round wheel (m)."""
        return self._core.wheel_radius

    @property
    def rail_radius(self) -> float:
        """Transverse radius Rr of the crowned rail head (m)."""
        return self._core.rail_radius

    @property
    def lateral(self) -> bool:
        """Whether the flat's depth falls off across the tread on the crowned rail."""
        return self._core.lateral

    @property
    def lateral_half_width(self) -> float:
        """Half-width of the flat across the tread (m); ``inf`` without the lateral law."""
        return self._core.lateral_half_width

    def params(self) -> dict[str, Any]:
        """The parameters that define the flat (for provenance; JSON-serialisable)."""
        return {
            "kind": self.kind,
            "depth": self.depth,
            "length": self.length,
            "wheel_radius": self.wheel_radius,
            "rail_radius": self.rail_radius,
            "lateral": self.lateral,
        }

    # Constructor arguments that rebuild the flat exactly (pickling, worker processes).
    _rebuild_args: tuple[str, ...] = ("depth", "length", "wheel_radius", "rail_radius", "lateral")

    def __reduce__(self):
        p = self.params()
        return (_rebuild_flat, (type(self), {k: p[k] for k in self._rebuild_args}))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Flat) and self.params() == other.params()

    def __hash__(self) -> int:
        return hash(repr(sorted(self.params().items())))

    def __repr__(self) -> str:
        p = self.params()
        return (
            f"{type(self).__name__}(depth={p['depth']:.6g}, length={p['length']:.6g}, "
            f"wheel_radius={p['wheel_radius']}, rail_radius={p['rail_radius']}, "
            f"lateral={p['lateral']})"
        )

    @staticmethod
    def _array(name: str, value: Any) -> tuple[np.ndarray, tuple[int, ...]]:
        a = np.asarray(value, dtype=np.float64)
        if not np.all(np.isfinite(a)):
            raise ValueError(f"invalid {name}: got non-finite values, expected finite numbers")
        return np.ascontiguousarray(a.ravel()), a.shape

    def profile(self, xi: Any) -> np.ndarray | float:
        """Perimeter height ``z(xi)`` (m) at the centre of the tread (eqs. 6, 7) at arc
        coordinates ``xi`` (m, from the flat centre), vectorised."""
        a, shape = self._array("xi", xi)
        out = self._core.profile(a).reshape(shape)
        return float(out) if shape == () else out

    def removed(self, u: Any, eta: float = 0.0) -> np.ndarray | float:
        """Removed material ``Delta_eta(u) = z - c`` (m) at arc coordinates ``u`` (m) of the
        lateral section ``eta`` (m across the tread), vectorised over ``u``."""
        a, shape = self._array("u", u)
        out = self._core.removed(a, float(eta)).reshape(shape)
        return float(out) if shape == () else out

    def depth_distribution(self, eta: Any) -> np.ndarray | float:
        """Flat depth (m) of the lateral section ``eta`` (m across the tread), ``d(eta) = d -
        (Rr - sqrt(Rr^2 - eta^2))``, clipped at 0 where the section has no flat."""
        a, shape = self._array("eta", eta)
        out = np.maximum(self._core.depth_at(a), 0.0).reshape(shape)
        return float(out) if shape == () else out

    def irregularity(self, s: Any) -> np.ndarray | float:
        """Irregularity ``r(s) >= 0`` (m, drop of the wheel centre) with the flat centre at ``s``
        (m from the nominal contact point), vectorised."""
        a, shape = self._array("s", s)
        out = self._core.irregularity(a).reshape(shape)
        return float(out) if shape == () else out

    def first_contact(self, s: float) -> tuple[float, float, float]:
        """``(r(s), x, y)`` (m): the drop and the first point of contact at flat position ``s``
        (m)."""
        return self._core.first_contact(float(s))

    def contact_window(self, s: float, approach: float) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` (m), the smallest rectangle holding ``{h <
        approach}`` at flat position ``s`` (m) and ``approach`` (m): the contact area at that
        approach lies inside it (the deformed gap only closes where the undeformed gap is below
        the approach)."""
        return self._core.contact_window(float(s), _real("approach", approach))

    def gap(
        self,
        s: float,
        nx: int = 50,
        ny: int = 50,
        force: float | None = 100e3,
        *,
        approach: float | None = None,
        window: tuple[float, float, float, float] | None = None,
        margin: float = 0.05,
        E: float = 210e9,
        nu: float = 0.3,
    ) -> tuple[np.ndarray, float, float, float, float]:
        """Undeformed gap at flat position ``s`` (m) on an ``nx x ny`` PCA: ``(h, dx, dy, x0,
        y0)``, all in m.

        ``h`` has shape ``(nx, ny)`` (i along the rail), element centres at ``x0 + (i - (nx-1)/2)
        dx``, ``y0 + (j - (ny-1)/2) dy``, ``h >= 0`` with ``min h = 0`` at the first contact
        point (on the grid, h is 0 there only when an element centre falls on it). The PCA is, in
        order of precedence: ``window`` (x_min, x_max, y_min, y_max; m) as given; the window of
        ``{h < approach}`` (``approach`` in m) grown by the fraction ``margin`` of its size (it
        contains the contact at that approach); or the PCA fitted to the contact area under
        ``force`` (N) for steel of modulus ``E`` (Pa) and Poisson's ratio ``nu`` (the contact
        problem is solved to fit it; see
        :func:`wheelflat_rs.flat_contact`).
        """
        nx = _count("nx", nx)
        ny = _count("ny", ny)
        s = float(s)
        if not math.isfinite(s):
            raise ValueError(f"invalid s: got {s!r}, expected a finite flat position")
        if window is None and approach is None:
            if force is None:
                raise ValueError("invalid force: got None, expected a force, approach or window")
            from .tables import flat_contact

            c = flat_contact(self, s, _real("force", force), grid=(nx, ny), E=E, nu=nu)
            return c.gap, c.dx, c.dy, c.x0, c.y0
        if window is None:
            m = float(margin)
            if not (math.isfinite(m) and m >= 0.0):
                raise ValueError(f"invalid margin: got {margin!r}, expected a number >= 0")
            x_min, x_max, y_min, y_max = self.contact_window(s, approach)
            cx, hx = 0.5 * (x_min + x_max), 0.5 * (x_max - x_min) * (1.0 + m)
            cy, hy = 0.5 * (y_min + y_max), 0.5 * (y_max - y_min) * (1.0 + m)
            window = (cx - hx, cx + hx, cy - hy, cy + hy)
        if len(window) != 4:
            raise ValueError(
                f"invalid window: got {window!r}, expected (x_min, x_max, y_min, y_max)"
            )
        x_min, x_max, y_min, y_max = (float(v) for v in window)
        return self._core.gap(s, nx, ny, x_min, x_max, y_min, y_max)


def _count(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 2:
        raise ValueError(f"invalid {name}: got {value!r}, expected an integer >= 2")
    return int(value)


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"invalid {name}: got {value!r}, expected True or False")
    return bool(value)


def _rebuild_flat(cls: type, kwargs: dict[str, Any]) -> _Flat:
    """Unpickles a flat: calls its constructor with the arguments it was built from."""
    if kwargs.get("xi") is not None:
        kwargs = {**kwargs, "xi": np.asarray(kwargs["xi"]), "z": np.asarray(kwargs["z"])}
    return cls(**kwargs)


class FreshFlat(_Flat):
    """Fresh flat (eqs. 5, 6): give its chord ``length`` Lo (m) or its ``depth`` d (m); the other
    follows from ``Lo = sqrt(8 R d - 4 d^2)``. ``wheel_radius`` R and ``rail_radius`` (the rail
    head's transverse radius) in m; ``lateral``: the depth falls off across the tread on the
    crowned rail. ``FreshFlat(length=0.05)`` is the paper's flat (d = 0.625 mm on R = 0.5 m)."""

    kind = "fresh"
    _rebuild_args = ("depth", "wheel_radius", "rail_radius", "lateral")

    def __init__(
        self,
        length: float | None = None,
        depth: float | None = None,
        wheel_radius: float = 0.5,
        rail_radius: float = 0.3,
        lateral: bool = True,
    ) -> None:
        r = _real("wheel_radius", wheel_radius)
        if length is None and depth is None:
            raise ValueError("invalid length, depth: got None, None, expected one of them")
        if length is not None:
            d = fresh_flat_depth(length, r)
            if depth is not None:
                d_given = _real("depth", depth)
                if abs(d_given - d) > 1e-9 * d:
                    raise ValueError(
                        f"invalid depth: got {depth!r}, expected {d!r} (eq. 5 for length "
                        f"{length!r}), or give only one of length and depth"
                    )
        else:
            d = _real("depth", depth)
        self._core = _core.FlatGeometry(
            "fresh",
            depth=d,
            wheel_radius=r,
            rail_radius=_real("rail_radius", rail_radius),
            lateral=_flag("lateral", lateral),
        )


class _RoundedBase(_Flat):
    def __init__(
        self,
        depth: float,
        length: float | None = None,
        wheel_radius: float = 0.5,
        rail_radius: float = 0.3,
        lateral: bool = True,
    ) -> None:
        d = _real("depth", depth)
        r = _real("wheel_radius", wheel_radius)
        ln = 4.0 * math.sqrt(r * d) if length is None else _real("length", length)
        self._core = _core.FlatGeometry(
            self.kind,
            depth=d,
            length=ln,
            wheel_radius=r,
            rail_radius=_real("rail_radius", rail_radius),
            lateral=_flag("lateral", lateral),
        )

    @classmethod
    def from_fresh(cls, fresh: FreshFlat, length: float | None = None):
        """The rounded form of ``fresh`` (same depth, wheel, rail and lateral law)."""
        return cls(
            fresh.depth,
            length,
            wheel_radius=fresh.wheel_radius,
            rail_radius=fresh.rail_radius,
            lateral=fresh.lateral,
        )

    @property
    def central_depth(self) -> float:
        """Material removed at the centre of the flat (m); ``8 d / pi^2`` for eq. 7 with its
        default length."""
        return float(self.removed(0.0))


class RoundedFlat(_RoundedBase):
    """Rounded flat of eq. 7, taken literally, of length ``length`` (m; default ``4 sqrt(R d)``,
    70.7 mm for d = 0.625 mm on R = 0.5 m); ``depth`` (m) is the depth d of the fresh flat it
    wore from and must give ``length >= Lo(d)``. ``wheel_radius`` and ``rail_radius`` in m, as
    for :class:`FreshFlat`."""

    kind = "rounded"


class IntermediateFlat(_RoundedBase):
    """Mean of the fresh flat of depth ``depth`` (m) and the eq. 7 rounded flat of length
    ``length`` (m; default ``4 sqrt(R d)``) (paper, section 5). ``wheel_radius`` and
    ``rail_radius`` in m, as for :class:`FreshFlat`."""

    kind = "intermediate"


class CosineFlat(_Flat):
    """The "1 - cos" flat of the literature: ``Delta = d/2 (1 + cos(2 pi xi / L))`` on ``|xi| <=
    L/2``, of depth ``depth`` (m, at the centre) and length ``length`` (m). Unlike eq. 7 it keeps
    the depth d; it stays convex only for ``L >= pi sqrt(2 R d)``. ``wheel_radius`` and
    ``rail_radius`` in m, as for :class:`FreshFlat`."""

    kind = "cosine"

    def __init__(
        self,
        depth: float,
        length: float,
        wheel_radius: float = 0.5,
        rail_radius: float = 0.3,
        lateral: bool = True,
    ) -> None:
        self._core = _core.FlatGeometry(
            "cosine",
            depth=_real("depth", depth),
            length=_real("length", length),
            wheel_radius=_real("wheel_radius", wheel_radius),
            rail_radius=_real("rail_radius", rail_radius),
            lateral=_flag("lateral", lateral),
        )


class SampledPerimeter(_Flat):
    """A user's wheel perimeter: heights ``z`` (m) above the lowest point of the round wheel at
    strictly increasing arc coordinates ``xi`` (m, from the defect centre), linear in between,
    round outside. ``z`` must not lie inside the round wheel (a flat only removes material:
    measure from the largest radius). Every lateral section carries the same perimeter.
    ``wheel_radius`` and ``rail_radius`` in m."""

    kind = "sampled"
    _rebuild_args = ("xi", "z", "wheel_radius", "rail_radius")

    def __init__(
        self, xi: Any, z: Any, wheel_radius: float = 0.5, rail_radius: float = 0.3
    ) -> None:
        xi_a = np.asarray(xi, dtype=np.float64)
        z_a = np.asarray(z, dtype=np.float64)
        if xi_a.ndim != 1 or z_a.ndim != 1:
            raise ValueError(
                f"invalid xi, z: got shapes {xi_a.shape} and {z_a.shape}, expected 1-D arrays"
            )
        self._xi = np.ascontiguousarray(xi_a)
        self._z = np.ascontiguousarray(z_a)
        self._core = _core.FlatGeometry(
            "sampled",
            wheel_radius=_real("wheel_radius", wheel_radius),
            rail_radius=_real("rail_radius", rail_radius),
            lateral=False,
            xi=self._xi,
            z=self._z,
        )

    def params(self) -> dict[str, Any]:
        p = super().params()
        p["xi"] = self._xi.tolist()
        p["z"] = self._z.tolist()
        return p
