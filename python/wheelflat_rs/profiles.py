"""Transverse wheel-tread and rail-head profiles, and the undeformed gap between a pair of them.

Coordinates (SI, m). ``y`` is lateral, positive towards the field side (away from the track
centre), for the wheel and the rail alike. ``z`` is the profile's height, positive *away from the
other body*:

- wheel: ``z`` is the rise of the tread above the wheel's reference point (the taping line for
  S1002), i.e. the decrease of the radius, ``r(y) = R0 - z(y)``. The flange hangs down towards
  the rail (``z < 0``), the field side of a 1:40 cone rises (``z = y / 40``);
- rail: ``z`` is the depth below the rail's reference point (the top of the head on its axis),
  positive downwards. A crowned head is ``z = Rr - sqrt(Rr^2 - y^2)``.

With that sign both bodies are convex where ``z'' > 0``: the transverse curvature
``k = z'' / (1 + z'^2)^(3/2)`` is positive for a convex surface (a crowned rail, ``1/Rr``) and
negative for a concave one (a hollow tread, the flange root), and the vertical separation of the
two surfaces is the sum ``z_wheel + z_rail`` (see :class:`ProfilePair`).

Files carry two columns ``y z`` in mm (the API converts to m), in the same sign convention,
whitespace-, comma- or semicolon-separated, ``#`` or ``%`` starting a comment; ``y`` may be
increasing or decreasing. A :class:`Profile` interpolates its points with a cubic spline
(``scipy.interpolate.CubicSpline``, not-a-knot: C2 between and at the samples).

Built-in profiles (sources in :mod:`wheelflat_rs._standard_profiles`): :func:`s1002` (UIC 510-2 /
EN 13715), :func:`rail_60e1` (EN 13674-1), :func:`cone` (1:40 by default), :func:`cylinder` and
:func:`crowned_rail`.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

from . import _standard_profiles as _std
from ._files import atomic_open
from ._flat_on_profiles import FlatOnProfiles

__all__ = [
    "FlatOnProfiles",
    "Profile",
    "ProfilePair",
    "s1002",
    "rail_60e1",
    "cone",
    "cylinder",
    "crowned_rail",
    "s1002_height",
    "rail_60e1_depth",
    "incline_rail",
    "inclination_slope",
    "read_two_columns",
    "MIN_POINTS",
]

MIN_POINTS = 4
"""Fewest points of a profile (a cubic spline needs four)."""

_SPLIT = re.compile(r"[,;\s]+")


def _finite(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"invalid {name}: got {value!r}, expected a finite number") from None
    if not math.isfinite(v):
        raise ValueError(f"invalid {name}: got {value!r}, expected a finite number")
    return v


def _positive(name: str, value: Any) -> float:
    v = _finite(name, value)
    if v <= 0.0:
        raise ValueError(f"invalid {name}: got {value!r}, expected a finite number > 0")
    return v


def read_two_columns(path: str | os.PathLike[str], what: str = "profile") -> np.ndarray:
    """The rows of a two-column text file (``y z``, any unit) as an ``(n, 2)`` array, in file
    order. Blank lines and comments (from ``#`` or ``%`` to the end of the line) are skipped, and
    so is one header line before the first row if it holds no number (e.g. ``y_mm,z_mm``). Any
    other row that is not two numbers is a ``ValueError`` naming the file and the line."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise FileNotFoundError(f"{what} file {str(p)!r} does not exist") from None
    except UnicodeDecodeError:
        raise ValueError(
            f"invalid {what} file {str(p)!r}: not a text file, expected two columns 'y z' in mm"
        ) from None
    rows: list[tuple[float, float]] = []
    first = True
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = re.split(r"[#%]", raw, maxsplit=1)[0].strip()
        if not line:
            continue
        fields = [f for f in _SPLIT.split(line) if f]
        numeric = [_is_number(f) for f in fields]
        if first and not any(numeric):
            first = False
            continue  # one header line before the data
        first = False
        if len(fields) != 2 or not all(numeric):
            raise ValueError(
                f"invalid {what} file {str(p)!r}, line {lineno}: got {raw.strip()!r}, expected "
                "two numbers 'y z' (mm)"
            )
        y, z = float(fields[0]), float(fields[1])
        if not (math.isfinite(y) and math.isfinite(z)):
            raise ValueError(
                f"invalid {what} file {str(p)!r}, line {lineno}: got {raw.strip()!r}, expected "
                "finite numbers (no NaN or inf)"
            )
        rows.append((y, z))
    return np.asarray(rows, dtype=np.float64).reshape(-1, 2)


def _is_number(field: str) -> bool:
    try:
        float(field)
    except ValueError:
        return False
    return True


class Profile:
    """A transverse profile ``z(y)`` (m): points ``y`` strictly increasing (m) and ``z`` (m, the
    module's sign convention: positive away from the other body), at least :data:`MIN_POINTS`
    of them, all finite; a cubic spline in between. ``name`` labels it. Evaluation outside
    ``[y_min, y_max]`` is a ``ValueError``."""

    def __init__(self, y: Any, z: Any, *, name: str = "profile") -> None:
        ya = np.asarray(y, dtype=np.float64)
        za = np.asarray(z, dtype=np.float64)
        if ya.ndim != 1 or za.shape != ya.shape:
            raise ValueError(
                f"invalid y, z: got shapes {ya.shape} and {za.shape}, expected two 1-D arrays "
                "of the same length"
            )
        if ya.size < MIN_POINTS:
            raise ValueError(
                f"invalid {name}: got {ya.size} points, expected at least {MIN_POINTS}"
            )
        if not (np.all(np.isfinite(ya)) and np.all(np.isfinite(za))):
            bad = int(np.flatnonzero(~(np.isfinite(ya) & np.isfinite(za)))[0])
            raise ValueError(
                f"invalid {name}: point {bad} is ({ya[bad]!r}, {za[bad]!r}), expected finite "
                "numbers (no NaN or inf)"
            )
        dy = np.diff(ya)
        if np.any(dy <= 0.0):
            bad = int(np.flatnonzero(dy <= 0.0)[0])
            kind = "a duplicate" if dy[bad] == 0.0 else "a decreasing"
            raise ValueError(
                f"invalid {name}: y[{bad + 1}] = {ya[bad + 1]!r} m is {kind} y after "
                f"y[{bad}] = {ya[bad]!r} m, expected strictly increasing y"
            )
        self.name = str(name)
        self._y = ya.copy()
        self._z = za.copy()
        self._y.flags.writeable = False
        self._z.flags.writeable = False
        self._spline = CubicSpline(self._y, self._z, bc_type="not-a-knot", extrapolate=False)
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)

    # -- construction --------------------------------------------------------------------------

    @classmethod
    def from_file(cls, path: str | os.PathLike[str], *, name: str | None = None) -> Profile:
        """Reads a two-column ``y z`` file in mm (see the module docstring); ``y`` strictly
        increasing or strictly decreasing (reversed on reading)."""
        rows = read_two_columns(path)
        label = name if name is not None else Path(path).name
        if len(rows) < MIN_POINTS:
            raise ValueError(
                f"invalid profile file {str(path)!r}: got {len(rows)} rows, expected at least "
                f"{MIN_POINTS} rows 'y z' (mm)"
            )
        y, z = rows[:, 0] * 1e-3, rows[:, 1] * 1e-3
        if y[-1] < y[0]:
            y, z = y[::-1], z[::-1]
        try:
            return cls(y, z, name=label)
        except ValueError as e:
            raise ValueError(f"invalid profile file {str(path)!r}: {e}") from None

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the points as a two-column ``y z`` file in mm (atomically)."""
        with atomic_open(path, "w", encoding="utf-8") as fh:
            fh.write(f"# {self.name}: y (mm, lateral, + field side)  z (mm, + away from the ")
            fh.write("other body)\n")
            for yv, zv in zip(self._y, self._z, strict=True):
                fh.write(f"{yv * 1e3:.9f} {zv * 1e3:.9f}\n")

    @classmethod
    def from_function(
        cls, fn, y_min: float, y_max: float, spacing: float = 1e-4, *, extra=(), name="profile"
    ) -> Profile:
        """Samples ``z = fn(y)`` (vectorised, m) on ``[y_min, y_max]`` every ``spacing`` (m) at
        most, plus the points ``extra`` inside the range (e.g. the joints of a definition)."""
        lo, hi = _finite("y_min", y_min), _finite("y_max", y_max)
        if hi <= lo:
            raise ValueError(f"invalid y_max: got {y_max!r}, expected > y_min = {y_min!r}")
        h = _positive("spacing", spacing)
        n = max(MIN_POINTS, math.ceil((hi - lo) / h) + 1)
        y = np.linspace(lo, hi, n)
        extra = np.asarray([e for e in extra if lo < e < hi], dtype=np.float64)
        if extra.size:
            y = np.union1d(y, extra)
            keep = np.concatenate(([True], np.diff(y) > 1e-3 * h))
            y = y[keep]
        return cls(y, np.asarray(fn(y), dtype=np.float64), name=name)

    # -- evaluation ----------------------------------------------------------------------------

    @property
    def y(self) -> np.ndarray:
        """The points' lateral coordinates (m, read-only)."""
        return self._y

    @property
    def z(self) -> np.ndarray:
        """The points' heights (m, read-only)."""
        return self._z

    @property
    def y_min(self) -> float:
        return float(self._y[0])

    @property
    def y_max(self) -> float:
        return float(self._y[-1])

    def _eval(self, fn, y: Any) -> np.ndarray | float:
        ya = np.asarray(y, dtype=np.float64)
        if not np.all(np.isfinite(ya)):
            raise ValueError("invalid y: got non-finite values, expected finite numbers (m)")
        tol = 1e-12 * max(1.0, abs(self.y_min), abs(self.y_max))
        if np.any(ya < self.y_min - tol) or np.any(ya > self.y_max + tol):
            raise ValueError(
                f"invalid y: got values in [{ya.min():.6g}, {ya.max():.6g}] m, expected values "
                f"inside the profile {self.name!r}'s range [{self.y_min:.6g}, {self.y_max:.6g}] m"
            )
        out = fn(np.clip(ya, self.y_min, self.y_max))
        return float(out) if ya.ndim == 0 else out

    def __call__(self, y: Any) -> np.ndarray | float:
        """Height ``z(y)`` (m) at ``y`` (m), vectorised."""
        return self._eval(self._spline, y)

    def slope(self, y: Any) -> np.ndarray | float:
        """First derivative ``dz/dy`` (1) at ``y`` (m)."""
        return self._eval(self._d1, y)

    def second_derivative(self, y: Any) -> np.ndarray | float:
        """Second derivative ``d2z/dy2`` (1/m) at ``y`` (m)."""
        return self._eval(self._d2, y)

    def curvature(self, y: Any) -> np.ndarray | float:
        """Transverse curvature ``k = z'' / (1 + z'^2)^(3/2)`` (1/m) at ``y`` (m): positive for
        a convex surface, negative for a concave one."""
        d1 = np.asarray(self.slope(y))
        d2 = np.asarray(self.second_derivative(y))
        out = d2 / (1.0 + d1 * d1) ** 1.5
        return float(out) if out.ndim == 0 else out

    def curvature_radius(self, y: Any) -> np.ndarray | float:
        """Local radius of curvature ``1 / k`` (m) at ``y`` (m), signed like the curvature
        (``inf`` where the profile is straight)."""
        k = np.asarray(self.curvature(y), dtype=np.float64)
        with np.errstate(divide="ignore"):
            out = np.where(k == 0.0, np.inf, 1.0 / np.where(k == 0.0, 1.0, k))
        return float(out) if out.ndim == 0 else out

    # -- transformations -----------------------------------------------------------------------

    def shifted(self, dy: float) -> Profile:
        """The same profile moved laterally by ``dy`` (m, + towards the field side)."""
        d = _finite("dy", dy)
        return Profile(self._y + d, self._z, name=self.name)

    def __repr__(self) -> str:
        return (
            f"Profile({self.name!r}, {self._y.size} points, y in [{self.y_min:.6g}, "
            f"{self.y_max:.6g}] m)"
        )


# -- built-in profiles ---------------------------------------------------------------------------


def s1002_height(y: Any) -> np.ndarray:
    """The S1002 standard's ``F(s)`` in SI: the radius increase (m) over the taping line at
    ``y`` (m from the taping line, + field side), exact (no spline); the flange is ``F > 0``."""
    return _std.evaluate(_std.S1002_SECTIONS, np.asarray(y, dtype=np.float64))


def rail_60e1_depth(y: Any, depth: float = 0.02) -> np.ndarray:
    """Depth (m, + down) of the 60E1 head below its top at ``y`` (m from the rail axis), exact
    (no spline), over the head down to ``depth`` (m)."""
    return _std.evaluate(_std.rail_60e1_sections(depth), np.asarray(y, dtype=np.float64))


def s1002(y_min: float = -0.069, y_max: float = 0.060, spacing: float = 1e-4) -> Profile:
    """The S1002 wheel profile (UIC 510-2 / EN 13715; definition and source in
    :mod:`wheelflat_rs._standard_profiles`) in this module's convention, ``z = -F``: ``y`` from
    the taping line (m, + field side), sampled every ``spacing`` (m) and at the section joints on
    ``[y_min, y_max]``, within the definition's ``[-0.070, 0.060]`` m. The default stops 1 mm
    short of the flange back, where the flange is vertical."""
    secs = _std.S1002_SECTIONS
    if not (secs[0].lo < _finite("y_min", y_min) and _finite("y_max", y_max) <= secs[-1].hi):
        raise ValueError(
            f"invalid y_min, y_max: got {y_min!r}, {y_max!r}, expected -0.070 < y_min < y_max "
            "<= 0.060 m (the S1002 definition)"
        )
    return Profile.from_function(
        lambda y: -s1002_height(y),
        y_min,
        y_max,
        spacing,
        extra=[s.lo for s in secs[1:]],
        name="S1002",
    )


def rail_60e1(depth: float = 0.02, spacing: float = 1e-4) -> Profile:
    """The 60E1 (UIC 60) rail head (EN 13674-1; definition and source in
    :mod:`wheelflat_rs._standard_profiles`), upright (see :func:`incline_rail`): ``z`` the depth
    below the top (m), ``y`` from the rail axis (m, + field side), down to ``depth`` (m) on the
    sides, sampled every ``spacing`` (m) and at the joints."""
    secs = _std.rail_60e1_sections(_positive("depth", depth))
    return Profile.from_function(
        lambda y: _std.evaluate(secs, y),
        secs[0].lo,
        secs[-1].hi,
        spacing,
        extra=[s.lo for s in secs[1:]],
        name="60E1",
    )


def cone(slope: float = 1.0 / 40.0, half_width: float = 0.035) -> Profile:
    """A conical tread, ``z = slope * y`` (the radius falls towards the field side), on
    ``|y| <= half_width`` (m): the paper's 1:40 cone by default."""
    k = _finite("slope", slope)
    w = _positive("half_width", half_width)
    y = np.linspace(-w, w, 141)
    return Profile(y, k * y, name=f"cone 1:{1 / k:g}" if k else "cylinder")


def cylinder(half_width: float = 0.035) -> Profile:
    """A cylindrical tread, ``z = 0``, on ``|y| <= half_width`` (m)."""
    return cone(0.0, half_width)


def crowned_rail(radius: float = 0.3, half_width: float = 0.036, spacing: float = 1e-4) -> Profile:
    """A rail head crowned by one transverse ``radius`` (m): ``z = R - sqrt(R^2 - y^2)`` on
    ``|y| <= half_width`` (m), today's rail (R = 0.3 m)."""
    r = _positive("radius", radius)
    w = _positive("half_width", half_width)
    if w >= r:
        raise ValueError(f"invalid half_width: got {half_width!r}, expected < radius = {r!r}")
    return Profile.from_function(
        lambda y: y * y / (r + np.sqrt(r * r - y * y)), -w, w, spacing, name=f"crown R{r:g}"
    )


# -- rail inclination ----------------------------------------------------------------------------


def inclination_slope(inclination: Any) -> float:
    """The tangent of a rail inclination: ``None``, ``"none"`` or 0 for an upright rail,
    ``"1:20"``/``"1:40"`` (any ``"1:N"``), or the slope itself as a number in ``[0, 0.2]``."""
    if inclination is None:
        return 0.0
    if isinstance(inclination, str):
        s = inclination.strip().lower()
        if s in ("none", "0", ""):
            return 0.0
        m = re.fullmatch(r"1\s*:\s*([0-9]+(?:\.[0-9]*)?)", s)
        if m and float(m.group(1)) >= 5.0:
            return 1.0 / float(m.group(1))
        raise ValueError(
            f"invalid inclination: got {inclination!r}, expected '1:20', '1:40' (any '1:N', N >= "
            "5), 'none' or a slope in [0, 0.2]"
        )
    if isinstance(inclination, bool):
        raise ValueError(f"invalid inclination: got {inclination!r}, expected '1:20' or a slope")
    v = _finite("inclination", inclination)
    if not 0.0 <= v <= 0.2:
        raise ValueError(
            f"invalid inclination: got {inclination!r}, expected a slope in [0, 0.2] (e.g. "
            "0.05, or the string '1:20')"
        )
    return v


MAX_MOUNTED_SLOPE = 30.0
"""Steepest ``|dz/dy|`` an inclined rail profile keeps (88 degrees): rotating a head whose sides
are inclined 1:20 by 1:20 makes the gauge side vertical, which is no function ``z(y)``."""


def incline_rail(rail: Profile, inclination: Any, spacing: float = 2e-5) -> Profile:
    """The rail profile ``rail`` tilted by ``inclination`` (see :func:`inclination_slope`) about
    its point on ``y = 0`` (the top of the head on the rail's axis), the head leaning towards
    the track centre as rails are laid: the gauge side (``y < 0``) goes down, so that the
    surface at ``y = 0`` falls at the inclination towards the gauge side (``z'(0) = -slope``)
    and a crown's highest point moves towards the field side (``y = Rr sin(alpha)``).

    The tilted curve is resampled every ``spacing`` (m); where it turns steeper than
    :data:`MAX_MOUNTED_SLOPE` (or back on itself) it is cut, keeping the part about the axis."""
    t = inclination_slope(inclination)
    if t == 0.0:
        return rail
    if not rail.y_min < 0.0 < rail.y_max:
        raise ValueError(
            f"invalid rail: profile {rail.name!r} spans [{rail.y_min:.6g}, {rail.y_max:.6g}] m, "
            "expected y = 0 (the rail axis) inside it to incline it about"
        )
    h = _positive("spacing", spacing)
    n = max(MIN_POINTS, math.ceil((rail.y_max - rail.y_min) / h) + 1)
    y0 = np.linspace(rail.y_min, rail.y_max, n)
    z0 = np.asarray(rail(y0)) - float(rail(0.0))
    a = math.atan(t)
    ca, sa = math.cos(a), math.sin(a)
    # Rotate counter-clockwise in the (y, up) plane, up = -z: the field side rises.
    y1 = y0 * ca + z0 * sa
    z1 = -(y0 * sa - z0 * ca) + float(rail(0.0))
    dy, dz = np.diff(y1), np.diff(z1)
    ok = (dy > 0.0) & (np.abs(dz) <= MAX_MOUNTED_SLOPE * dy)
    i0 = int(np.searchsorted(y0, 0.0))
    lo = i0
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    hi = i0
    while hi < ok.size and ok[hi]:
        hi += 1
    label = f"{rail.name} inclined 1:{1 / t:g}"
    return Profile(y1[lo : hi + 1], z1[lo : hi + 1], name=label)


# -- a wheel on a rail ---------------------------------------------------------------------------


#: The rail's material keywords of the contact functions.
_RAIL = ("E_rail", "nu_rail")


class ProfilePair:
    """A wheel profile on a rail profile: the undeformed gap, the first contact point, the
    local curvatures there and the Hertz contact that follows.

    ``wheel`` and ``rail`` are :class:`Profile` s in the module's convention. The rail is tilted
    by ``inclination`` (:func:`incline_rail`: ``"1:20"``, ``"1:40"``, ``None``); the wheel is
    moved by ``lateral_shift`` (m, + towards the field side): the wheel's ``y = 0`` (the taping
    line) sits above the rail's ``y = s``. ``wheel_radius`` (m) is the rolling radius at the
    wheel's ``y = 0``; the radius at ``y`` is ``wheel_radius - z_wheel``. All lateral positions
    reported are in the rail's frame.

    The vertical separation of the two surfaces is ``d(y) = z_wheel(y - s) + z_rail(y)`` on the
    lateral range the two profiles share; the wheel drops until it touches, so the undeformed gap
    is ``g(y) = d(y) - min d >= 0``, 0 at the first contact point (found on a 0.02 mm grid and
    refined by Brent's method on the splines). A contact at the edge of the shared range is an
    error (the profiles are too narrow for the position); with two equal minima (two-point
    contact) the lower one wins, to round-off.
    """

    def __init__(
        self,
        wheel: Profile,
        rail: Profile,
        inclination: Any = None,
        lateral_shift: float = 0.0,
        wheel_radius: float = 0.5,
    ) -> None:
        if not isinstance(wheel, Profile) or not isinstance(rail, Profile):
            raise ValueError(
                f"invalid wheel, rail: got {type(wheel).__name__} and {type(rail).__name__}, "
                "expected two wheelflat_rs.profiles.Profile"
            )
        self.wheel = wheel
        self.rail = rail
        self.inclination = inclination_slope(inclination)
        self.lateral_shift = _finite("lateral_shift", lateral_shift)
        self.wheel_radius = _positive("wheel_radius", wheel_radius)
        self.mounted_rail = incline_rail(rail, self.inclination)
        s = self.lateral_shift
        lo = max(wheel.y_min + s, self.mounted_rail.y_min)
        hi = min(wheel.y_max + s, self.mounted_rail.y_max)
        if not hi - lo > 1e-4:
            raise ValueError(
                f"invalid lateral_shift: got {lateral_shift!r} m, the wheel [{wheel.y_min + s:.6g}"
                f", {wheel.y_max + s:.6g}] m and the rail [{self.mounted_rail.y_min:.6g}, "
                f"{self.mounted_rail.y_max:.6g}] m share less than 0.1 mm laterally"
            )
        self.y_range = (lo, hi)
        self._offset = 0.0
        self.contact_y = self._first_contact()
        yc, yw = self.contact_y, self.contact_y - s
        self.rolling_radius = self.wheel_radius - float(wheel(yw))
        slope = float(wheel.slope(yw))
        self.contact_angle = math.atan(slope)
        self.wheel_curvature = float(wheel.curvature(yw))
        self.rail_curvature = float(self.mounted_rail.curvature(yc))

    def separation(self, y: Any) -> np.ndarray | float:
        """``z_wheel(y - s) + z_rail(y)`` (m) at ``y`` (m, the rail's frame), before the wheel
        drops into contact."""
        ya = np.asarray(y, dtype=np.float64)
        out = np.asarray(self.wheel(ya - self.lateral_shift)) + np.asarray(self.mounted_rail(ya))
        return float(out) if ya.ndim == 0 else out

    def gap(self, y: Any) -> np.ndarray | float:
        """The undeformed lateral gap ``g(y) >= 0`` (m) at ``y`` (m, the rail's frame), 0 at the
        first contact point (clipped at 0 against round-off)."""
        out = np.maximum(np.asarray(self.separation(y)) - self._offset, 0.0)
        return float(out) if out.ndim == 0 else out

    def _first_contact(self) -> float:
        lo, hi = self.y_range
        n = max(MIN_POINTS, math.ceil((hi - lo) / 2e-5) + 1)
        y = np.linspace(lo, hi, n)
        d = np.asarray(self.separation(y))
        i = int(np.argmin(d))
        if i == 0 or i == n - 1:
            raise ValueError(
                f"invalid profile pair: the wheel {self.wheel.name!r} first touches the rail "
                f"{self.mounted_rail.name!r} at the edge of their shared range (y = {y[i]:.6g} m,"
                f" range [{lo:.6g}, {hi:.6g}] m), expected an interior contact: widen the "
                "profiles or change lateral_shift"
            )
        res = minimize_scalar(
            lambda v: float(self.separation(v)),
            bounds=(y[i - 1], y[i + 1]),
            method="bounded",
            options={"xatol": 1e-13},
        )
        yc, dc = (float(res.x), float(res.fun)) if res.fun <= d[i] else (float(y[i]), float(d[i]))
        self._offset = dc
        return yc

    @property
    def equivalent_radii(self) -> tuple[float, float]:
        """``(R_x, R_y)`` (m) of the Hertz gap ``x^2 / (2 R_x) + y^2 / (2 R_y)`` at the contact:
        ``R_x = r / cos(gamma)`` the wheel's radius of curvature in the rolling direction (the
        rail is straight; ``r`` the rolling radius, ``gamma`` the contact angle), ``1 / R_y =
        k_wheel + k_rail`` the sum of the transverse curvatures."""
        rx = self.rolling_radius / math.cos(self.contact_angle)
        ky = self.wheel_curvature + self.rail_curvature
        if not ky > 0.0:
            raise ValueError(
                f"invalid profile pair for Hertz: the transverse curvatures at the contact sum to"
                f" {ky:.6g} 1/m (wheel {self.wheel_curvature:.6g}, rail {self.rail_curvature:.6g}"
                "), expected a positive sum (a non-conformal contact)"
            )
        return rx, 1.0 / ky

    def hertz(self, force: float, E: float = 210e9, nu: float = 0.3, **material: Any):
        """The Hertz contact (:func:`wheelflat_rs.contact.hertz`) under ``force`` (N) of the
        local curvatures at the first contact point (:attr:`equivalent_radii`); ``E`` (Pa),
        ``nu`` and ``E_rail``, ``nu_rail`` as there."""
        from .contact import hertz

        rx, ry = self.equivalent_radii
        return hertz(force, wheel_radius=rx, rail_radius=ry, E=E, nu=nu, **material)

    def k_hertz(self, E: float = 210e9, nu: float = 0.3, **material: Any) -> float:
        """Hertz's ``K_H`` (N/m^1.5) of ``F = K_H delta^1.5`` at the contact point (it does not
        depend on the force)."""
        return self.hertz(100e3, E, nu, **material).stiffness_constant

    def surface_gap(self, x: Any, y: Any) -> np.ndarray:
        """The undeformed 3-D gap (m) of the round wheel on the rail at ``x`` (m, rolling
        direction, from the contact point) and ``y`` (m, the rail's frame): ``x^2 / (2 R_x) +
        g(y)``, the real lateral gap :meth:`gap` and the wheel's rolling curvature (``R_x`` of
        :attr:`equivalent_radii`, the rail straight along ``x``). Measured vertically, as the
        profiles are: for a tread contact (angle of a few degrees) the normal gap differs by
        ``1 - cos(angle)``, below 0.3 % up to 4 degrees."""
        rx = self.rolling_radius / math.cos(self.contact_angle)
        xa, ya = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return xa**2 / (2.0 * rx) + np.asarray(self.gap(ya))

    def contact(
        self,
        force: float,
        grid: tuple[int, int] = (64, 64),
        window: tuple[float, float] | None = None,
        E: float = 210e9,
        nu: float = 0.3,
        **options: Any,
    ):
        """Kalker's normal contact (:func:`wheelflat_rs.contact.solve_normal_contact`) of the
        round wheel on the rail under ``force`` (N), on the real profiles' gap
        (:meth:`surface_gap`): a ``grid`` of ``(nx, ny)`` elements over ``window = (length,
        width)`` (m) centred on the first contact point (default: 1.5 times the Hertz ellipse
        of the local curvatures in each direction, widened by half while the contact reaches
        the window's edge). ``E`` (Pa), ``nu`` and the solver's ``options`` (``E_rail``,
        ``method``, ``tol``, ...) as there. Returns ``(solution, (dx, dy), (x, y))`` with the
        element centres ``x`` (m, from the contact point) and ``y`` (m, the rail's frame)."""
        from ._core import PcaTooSmallError
        from .contact import solve_normal_contact

        f = _positive("force", force)
        nx, ny = (int(grid[0]), int(grid[1]))
        if window is None:
            try:
                h = self.hertz(f, E, nu, **{k: v for k, v in options.items() if k in _RAIL})
                length, width = 3.0 * h.a, 3.0 * h.b
            except ValueError:
                length = width = 0.02
        else:
            length, width = _positive("window[0]", window[0]), _positive("window[1]", window[1])
        for _ in range(8):
            dx, dy = length / nx, width / ny
            x = (np.arange(nx) + 0.5) * dx - 0.5 * length
            y = self.contact_y + (np.arange(ny) + 0.5) * dy - 0.5 * width
            lo, hi = self.y_range
            if y[0] < lo or y[-1] > hi:
                raise ValueError(
                    f"invalid window: the contact window [{y[0]:.6g}, {y[-1]:.6g}] m leaves the "
                    f"profiles' shared range [{lo:.6g}, {hi:.6g}] m"
                )
            gap = self.surface_gap(x[:, None], y[None, :])
            try:
                sol = solve_normal_contact(gap, dx, dy, force=f, E=E, nu=nu, **options)
                return sol, (dx, dy), (x, y)
            except PcaTooSmallError:
                if window is not None:
                    raise
                length, width = 1.5 * length, 1.5 * width
        raise ValueError(f"invalid force: got {force!r}, the contact does not fit any window")

    def with_flat(self, flat: Any) -> FlatOnProfiles:
        """``flat`` on these profiles (:class:`FlatOnProfiles`): its gap, irregularity, contact
        tables and in-loop contact on the profiles' lateral gap instead of the crowned rail's."""
        return FlatOnProfiles(flat, self)

    def report(self) -> dict[str, float]:
        """The contact point and its local geometry, for printing or provenance (SI)."""
        out = {
            "contact_y": self.contact_y,
            "wheel_contact_y": self.contact_y - self.lateral_shift,
            "rolling_radius": self.rolling_radius,
            "contact_angle": self.contact_angle,
            "wheel_curvature": self.wheel_curvature,
            "rail_curvature": self.rail_curvature,
        }
        try:
            out["R_x"], out["R_y"] = self.equivalent_radii
        except ValueError:
            out["R_x"] = out["R_y"] = math.nan
        return out

    def __repr__(self) -> str:
        return (
            f"ProfilePair(wheel={self.wheel.name!r}, rail={self.rail.name!r}, inclination="
            f"{self.inclination:g}, lateral_shift={self.lateral_shift:g}, contact_y="
            f"{self.contact_y:.6g})"
        )
