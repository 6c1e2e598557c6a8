"""One whole wheel: several defects at their angular positions and an out-of-round perimeter.

A wheel is described over its whole circumference by its wheel angle ``theta`` (rad). The
combination (:class:`WheelSurface`) is made in two steps:

1. The out-of-round perimeter is a radius deviation ``rho(theta)`` (m, + outwards), the sum of
   every :class:`Polygon` (``A cos(n theta + phase)``) and :class:`MeasuredRoundness` given. It is
   turned into material removed from the circle through the wheel's largest radius,
   ``E_oor(theta) = max rho - rho(theta)``: ``>= 0``, with minimum 0 at the largest radius. The
   wheel radius ``R`` is that largest radius.
2. Every defect (any flat of :mod:`wheelflat_rs.geometry`, with its own lateral law) is material
   removed from that out-of-round wheel, measured from its local surface: its removal is added
   to ``E_oor``. Where defects overlap, the larger removal counts (a flat ground over another
   removes the deeper of the two, not their sum):
   ``E(theta, eta) = E_oor(theta) + max_k Delta_k(R (theta_k - theta), eta)``.

Positions. ``s`` is a flat position as elsewhere in the package: the material at wheel angle
``theta`` lies at ``x = s - R theta`` along the rail from the nominal contact point, so ``s / R``
is the wheel angle at the contact point, a defect at angle ``theta_k`` is centred on the contact
at ``s = R theta_k``, and its own arc coordinate ``xi = R (theta_k - theta)`` runs along the rail,
as a flat's does. A single defect at angle 0 therefore gives exactly its own irregularity.

The irregularity is the package's (the physics reference, Tunna's improved model), with the exact
wheel circle ``c(x) = R - sqrt(R^2 - x^2)`` and the removal at arc ``x`` from the contact point:
``r(s) = min_x [c(x) + E((s - x) / R, eta) + c_Rr(eta)]``, periodic in ``s`` with period
``2 pi R``. It is taken on the contact line ``eta = 0`` (where the analytic flats' lateral laws put
the minimum) and, for a :class:`~wheelflat_rs.geometry.SampledSurface` defect, also on its
lateral samples.

The contact solvers, tables and dynamics take a region of the wheel as a sampled surface:
:meth:`WheelSurface.to_surface` (a ``SampledSurface``, bicubic) or
:meth:`WheelSurface.to_perimeter` (a ``SampledPerimeter``, linear). SI units throughout.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from .geometry import SampledPerimeter, SampledSurface, _Flat

__all__ = ["Polygon", "MeasuredRoundness", "WheelSurface", "MAX_DEVIATION_FRACTION"]

#: The largest out-of-round peak-to-peak radius deviation a wheel takes, as a fraction of its
#: radius (5 mm on a 0.5 m wheel), the same bound the package puts on a flat's depth.
MAX_DEVIATION_FRACTION = 0.01

# Largest amplitude of one polygon (m): the fraction above of the default 0.5 m wheel; the wheel
# checks the whole deviation against its own radius.
_MAX_AMPLITUDE = MAX_DEVIATION_FRACTION * 0.5
TWO_PI = 2.0 * math.pi


def _finite(name: str, value: Any, expected: str) -> float:
    if isinstance(value, bool | np.bool_):
        raise ValueError(f"invalid {name}: got {value!r}, expected {expected}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"invalid {name}: got {value!r}, expected {expected}") from None
    if not math.isfinite(v):
        raise ValueError(f"invalid {name}: got {value!r}, expected {expected}")
    return v


def _circle(radius: float, x: np.ndarray) -> np.ndarray:
    """``radius - sqrt(radius^2 - x^2)``, written to keep its precision near 0."""
    x = np.asarray(x, dtype=np.float64)
    return x * x / (radius + np.sqrt(np.maximum(radius * radius - x * x, 0.0)))


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles reduced to [-pi, pi)."""
    return np.mod(angle + math.pi, TWO_PI) - math.pi


class Polygon:
    """A polygonised wheel of order ``order`` (an integer >= 1, the number of lobes around the
    circumference): the radius deviation ``amplitude * cos(order * theta + phase)`` (m, + outwards)
    at wheel angle ``theta`` (rad). ``amplitude`` (m) is in ``[0, 0.005]`` (1 % of a 0.5 m wheel;
    :class:`WheelSurface` checks the whole deviation against its own radius), ``phase`` (rad)
    any finite number. Its peak-to-peak radius deviation is ``2 * amplitude``; order 1 is an
    eccentric wheel."""

    def __init__(self, order: int, amplitude: float, phase: float = 0.0) -> None:
        if (
            isinstance(order, bool | np.bool_)
            or not isinstance(order, int | np.integer)
            or order < 1
        ):
            raise ValueError(f"invalid order: got {order!r}, expected an integer >= 1")
        a = _finite("amplitude", amplitude, f"a finite amplitude in [0, {_MAX_AMPLITUDE}] m")
        if not 0.0 <= a <= _MAX_AMPLITUDE:
            raise ValueError(
                f"invalid amplitude: got {amplitude!r}, expected a finite amplitude in "
                f"[0, {_MAX_AMPLITUDE}] m (small compared with the wheel radius)"
            )
        self.order = int(order)
        self.amplitude = a
        self.phase = _finite("phase", phase, "a finite phase (rad)")

    @property
    def shortest_wavelength_angle(self) -> float:
        """The angular wavelength ``2 pi / order`` (rad)."""
        return TWO_PI / self.order

    def deviation(self, theta: Any) -> np.ndarray:
        """Radius deviation (m, + outwards) at wheel angles ``theta`` (rad), vectorised."""
        t = np.asarray(theta, dtype=np.float64)
        return self.amplitude * np.cos(self.order * t + self.phase)

    def params(self) -> dict[str, Any]:
        """The parameters that define the polygon (JSON-serialisable)."""
        return {
            "kind": "polygon",
            "order": self.order,
            "amplitude": self.amplitude,
            "phase": self.phase,
        }

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Polygon) and self.params() == other.params()

    def __hash__(self) -> int:
        return hash((self.order, self.amplitude, self.phase))

    def __repr__(self) -> str:
        return f"Polygon(order={self.order}, amplitude={self.amplitude:.6g}, phase={self.phase})"


class MeasuredRoundness:
    """A measured roundness: the radius deviation ``radius_deviation`` (m, + outwards, any
    reference: only its variation counts) at wheel ``angles`` (rad, strictly increasing, within
    one revolution: ``angles[-1] - angles[0] < 2 pi``), at least 4 samples.

    Interpolation: a periodic cubic spline (``scipy.interpolate.CubicSpline`` with
    ``bc_type="periodic"``) through the samples and, one revolution on, the first sample again:
    C2 all round the wheel, through every sample; angles outside the samples' range are taken
    modulo ``2 pi``."""

    def __init__(self, angles: Any, radius_deviation: Any) -> None:
        arrays = []
        for name, value in (("angles", angles), ("radius_deviation", radius_deviation)):
            try:
                a = np.array(value, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(
                    f"invalid {name}: got {type(value).__name__}, expected a 1-D array of numbers"
                ) from None
            if a.ndim != 1:
                raise ValueError(
                    f"invalid {name}: got an array of shape {a.shape}, expected a 1-D array"
                )
            if not np.all(np.isfinite(a)):
                k = int(np.flatnonzero(~np.isfinite(a))[0])
                raise ValueError(
                    f"invalid {name}[{k}]: got {float(a[k])!r}, expected a finite number"
                )
            arrays.append(a)
        th, dev = arrays
        if th.size != dev.size:
            raise ValueError(
                f"invalid radius_deviation: got {dev.size} values, expected one per angle "
                f"({th.size})"
            )
        if th.size < 4:
            raise ValueError(f"invalid angles: got {th.size} samples, expected at least 4")
        steps = np.diff(th)
        if np.any(steps <= 0.0):
            k = int(np.flatnonzero(steps <= 0.0)[0]) + 1
            raise ValueError(
                f"invalid angles[{k}]: got {float(th[k])!r} after {float(th[k - 1])!r}, "
                "expected strictly "
                "increasing angles (rad)"
            )
        if th[-1] - th[0] >= TWO_PI:
            raise ValueError(
                f"invalid angles: got a span of {float(th[-1] - th[0])!r} rad, expected "
                "angles within one revolution (span < 2 pi)"
            )
        for a in (th, dev):
            a.setflags(write=False)
        self._angles, self._dev = th, dev
        self._spline = CubicSpline(
            np.append(th, th[0] + TWO_PI), np.append(dev, dev[0]), bc_type="periodic"
        )

    @property
    def angles(self) -> np.ndarray:
        """The measured angles (rad, read-only)."""
        return self._angles

    @property
    def radius_deviation(self) -> np.ndarray:
        """The measured radius deviations (m, read-only)."""
        return self._dev

    @property
    def shortest_wavelength_angle(self) -> float:
        """Twice the largest angular step between samples (rad): the shortest wavelength the
        samples resolve."""
        steps = np.diff(np.append(self._angles, self._angles[0] + TWO_PI))
        return 2.0 * float(steps.max())

    def deviation(self, theta: Any) -> np.ndarray:
        """Radius deviation (m, + outwards) at wheel angles ``theta`` (rad), vectorised."""
        t = np.asarray(theta, dtype=np.float64)
        t0 = self._angles[0]
        return np.asarray(self._spline(t0 + np.mod(t - t0, TWO_PI)))

    def params(self) -> dict[str, Any]:
        """The samples that define the roundness (JSON-serialisable)."""
        return {
            "kind": "measured",
            "angles": self._angles.tolist(),
            "radius_deviation": self._dev.tolist(),
        }

    def __eq__(self, other: object) -> bool:
        return isinstance(other, MeasuredRoundness) and self.params() == other.params()

    def __hash__(self) -> int:
        return hash((self._angles.tobytes(), self._dev.tobytes()))

    def __repr__(self) -> str:
        span = float(self._dev.max() - self._dev.min())
        return f"MeasuredRoundness({self._angles.size} samples, peak-to-peak {span:.6g} m)"


def _extremum(f, sign: float, lobes: int) -> float:
    """``max`` (sign 1) or ``min`` (sign -1) of ``sign * f`` over a revolution, ``f`` periodic
    with at most ``lobes`` oscillations: a dense sample, then golden-section search on the
    brackets of the best local maxima."""
    n = max(4096, 64 * lobes)
    t = np.linspace(0.0, TWO_PI, n, endpoint=False)
    v = sign * f(t)
    is_max = (v >= np.roll(v, 1)) & (v >= np.roll(v, -1))
    idx = np.flatnonzero(is_max)
    idx = idx[np.argsort(-v[idx])[:8]]
    h = TWO_PI / n
    lo, hi = t[idx] - h, t[idx] + h
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    for _ in range(60):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        left = sign * f(a) > sign * f(b)
        hi = np.where(left, b, hi)
        lo = np.where(left, lo, a)
    best = max(float(v.max()), float((sign * f(0.5 * (lo + hi))).max()))
    return sign * best


class WheelSurface:
    """One wheel of radius ``wheel_radius`` (m, its largest radius) on a rail head of transverse
    radius ``rail_radius`` (m), with several ``defects`` and an out-of-round perimeter.

    ``defects``: pairs ``(flat, angle)``, any flat of :mod:`wheelflat_rs.geometry` (analytic,
    sampled perimeter or sampled surface, on the same wheel and rail radii) centred at wheel angle
    ``angle`` (rad; any finite value, taken modulo ``2 pi``). Overlapping defects are allowed.
    ``out_of_round``: :class:`Polygon` and :class:`MeasuredRoundness` items (or one of them),
    whose radius deviations add up; their peak-to-peak total is at most
    ``MAX_DEVIATION_FRACTION * wheel_radius``.

    Combination (the module doc): ``E(theta, eta) = (max rho - rho(theta)) + max_k Delta_k(R
    (theta_k - theta), eta)``, the out-of-round deviation as removal from the circle of the
    largest radius (>= 0, minimum 0) plus, where defects overlap, the larger defect's removal.
    A defect at angle ``theta_k`` is centred on the contact at ``s = R theta_k``.
    """

    def __init__(
        self,
        wheel_radius: float = 0.5,
        rail_radius: float = 0.3,
        defects: Iterable[tuple[_Flat, float]] = (),
        out_of_round: Iterable[Polygon | MeasuredRoundness] | Polygon | MeasuredRoundness = (),
    ) -> None:
        r = _finite("wheel_radius", wheel_radius, "a finite number > 0")
        rr = _finite("rail_radius", rail_radius, "a finite number > 0")
        for name, v, given in (("wheel_radius", r, wheel_radius), ("rail_radius", rr, rail_radius)):
            if v <= 0.0:
                raise ValueError(f"invalid {name}: got {given!r}, expected a finite number > 0")
        self._r, self._rr = r, rr
        self._defects: list[tuple[_Flat, float]] = []
        for k, item in enumerate(list(defects)):
            if not (isinstance(item, tuple | list) and len(item) == 2):
                raise ValueError(
                    f"invalid defects[{k}]: got {item!r}, expected a pair (flat, angle in rad)"
                )
            flat, angle = item
            if not isinstance(flat, _Flat):
                raise ValueError(
                    f"invalid defects[{k}]: got {type(flat).__name__}, expected a flat of "
                    "wheelflat_rs.geometry (FreshFlat, RoundedFlat, ..., SampledSurface)"
                )
            for name, mine, its in (
                ("wheel_radius", r, flat.wheel_radius),
                ("rail_radius", rr, flat.rail_radius),
            ):
                if abs(its - mine) > 1e-12 * mine:
                    raise ValueError(
                        f"invalid defects[{k}]: got a flat with {name} {its!r}, expected the "
                        f"wheel's {name} {mine!r}"
                    )
            a = _finite(f"defects[{k}] angle", angle, "a finite angle (rad)")
            self._defects.append((flat, float(np.mod(a, TWO_PI))))
        if isinstance(out_of_round, Polygon | MeasuredRoundness):
            out_of_round = [out_of_round]
        self._oor: list[Polygon | MeasuredRoundness] = []
        for k, item in enumerate(list(out_of_round)):
            if not isinstance(item, Polygon | MeasuredRoundness):
                raise ValueError(
                    f"invalid out_of_round[{k}]: got {type(item).__name__}, expected a Polygon "
                    "or a MeasuredRoundness"
                )
            self._oor.append(item)
        lobes = max([1] + [int(math.ceil(TWO_PI / p.shortest_wavelength_angle)) for p in self._oor])
        if self._oor:
            self._rho_max = _extremum(self.radius_deviation, 1.0, lobes)
            rho_min = _extremum(self.radius_deviation, -1.0, lobes)
        else:
            self._rho_max = rho_min = 0.0
        self._oor_range = self._rho_max - rho_min
        limit = MAX_DEVIATION_FRACTION * r
        if self._oor_range > limit:
            raise ValueError(
                f"invalid out_of_round: got a peak-to-peak radius deviation of "
                f"{self._oor_range:.6g} m, expected at most {limit:.6g} m "
                f"({MAX_DEVIATION_FRACTION} of the wheel radius)"
            )
        self._lobes = lobes
        # The lateral sections the irregularity is taken on: the contact line and every
        # sampled surface defect's lateral samples on the rail head.
        etas = {0.0}
        for flat, _ in self._defects:
            if isinstance(flat, SampledSurface):
                # A merged defect names the sections its members need (wheel.merged()).
                own = getattr(flat, "_irregularity_etas", flat.eta)
                etas.update(float(e) for e in own if abs(e) < 0.99 * rr)
        self._etas = np.array(sorted(etas))
        # An upper bound on the removal (a sampled surface may overshoot its samples a little).
        depth = max([0.0] + [f.depth for f, _ in self._defects])
        self._bound = 1.1 * (self._oor_range + depth)

    # -- the wheel ---------------------------------------------------------------------------

    @property
    def wheel_radius(self) -> float:
        """The wheel's largest radius R (m)."""
        return self._r

    @property
    def rail_radius(self) -> float:
        """The rail head's transverse radius (m)."""
        return self._rr

    @property
    def circumference(self) -> float:
        """``2 pi R`` (m): the period of :meth:`irregularity`."""
        return TWO_PI * self._r

    @property
    def defects(self) -> list[tuple[_Flat, float]]:
        """The defects as ``(flat, angle)`` pairs, angles in ``[0, 2 pi)`` (a copy)."""
        return list(self._defects)

    @property
    def out_of_round(self) -> list[Polygon | MeasuredRoundness]:
        """The out-of-round components (a copy)."""
        return list(self._oor)

    @property
    def out_of_round_peak_to_peak(self) -> float:
        """Peak-to-peak radius deviation of the out-of-round perimeter (m)."""
        return self._oor_range

    @property
    def contact_reach(self) -> float:
        """``sqrt(2 R D)`` (m), ``D`` the largest removal (an upper bound): the farthest from the
        point under the wheel centre that the wheel can touch the rail. A sampled region gives
        the wheel's irregularity at ``s`` only if it covers ``s`` +- this reach (outside the
        region the sampled wheel is round)."""
        return math.sqrt(2.0 * self._r * self._bound / 1.1)

    @property
    def lateral_reach(self) -> float:
        """``sqrt(2 Rr D)`` (m), ``D`` as in :attr:`contact_reach`: the farthest across the tread
        from the contact line that the wheel can touch the crowned rail head. A sampled region
        whose ``eta`` stops short of it lets the wheel rest on the round (unworn) tread beyond
        the grid's lateral edges, where the out-of-round removal does not reach."""
        return math.sqrt(2.0 * self._rr * self._bound / 1.1)

    def radius_deviation(self, theta: Any) -> np.ndarray:
        """The out-of-round radius deviation ``rho(theta)`` (m, + outwards; defects excluded) at
        wheel angles ``theta`` (rad), vectorised."""
        t = np.asarray(theta, dtype=np.float64)
        out = np.zeros(t.shape)
        for item in self._oor:
            out = out + item.deviation(t)
        return out

    def removal(self, theta: Any, eta: float = 0.0) -> np.ndarray:
        """The combined removal ``E(theta, eta)`` (m, >= 0) at wheel angles ``theta`` (rad) on the
        lateral section ``eta`` (m across the tread), vectorised over ``theta``."""
        t = np.asarray(theta, dtype=np.float64)
        out = np.zeros(t.shape)
        if self._oor:
            out = np.maximum(self._rho_max - self.radius_deviation(t), 0.0)
        if self._defects:
            flat_t = t.ravel()
            worst = np.zeros(flat_t.shape)
            for flat, angle in self._defects:
                u = self._r * _wrap(angle - flat_t)
                # Every flat's removal is zero beyond half its length from its centre.
                near = np.abs(u) <= 0.5 * flat.length
                if near.any():
                    d = np.zeros(flat_t.shape)
                    d[near] = np.asarray(flat.removed(u[near], float(eta)))
                    worst = np.maximum(worst, d)
            out = out + worst.reshape(t.shape)
        return out

    # -- the irregularity --------------------------------------------------------------------

    def _x_grid(self) -> tuple[float, int]:
        reach = math.sqrt(2.0 * self._r * self._bound)
        h = reach / 1000.0
        # Resolve the shortest out-of-round wavelength and every defect's extent.
        h = min(h, self._r * TWO_PI / self._lobes / 32.0)
        for flat, _ in self._defects:
            h = min(h, flat.length / 200.0)
        n = int(min(20001, 2 * math.ceil(reach / h) + 1))
        return reach, n

    def _section(self, x: np.ndarray, s: np.ndarray, eta: float) -> np.ndarray:
        """``c(x) + E((s - x) / R, eta) + c_Rr(eta)`` for broadcast ``x`` and ``s``."""
        theta = (s - x) / self._r
        return _circle(self._r, x) + self.removal(theta, eta) + _circle(self._rr, eta)

    def irregularity(self, s: Any) -> np.ndarray | float:
        """Irregularity ``r(s) >= 0`` (m, drop of the wheel centre below its height on the round
        wheel of the largest radius) at wheel positions ``s`` (m; ``s / R`` is the wheel angle at
        the contact point), vectorised, periodic with period ``2 pi R``.

        The minimum over ``x`` is found on a grid of at least 2001 points over the contact reach
        (finer for short polygon wavelengths and short defects), then refined three times by a
        factor of 10 around the four lowest local minima."""
        a = np.asarray(s, dtype=np.float64)
        if not np.all(np.isfinite(a)):
            raise ValueError("invalid s: got non-finite values, expected finite wheel positions")
        flat_s = a.ravel()
        out = np.zeros(flat_s.shape)
        if self._bound > 0.0 and flat_s.size:
            reach, n = self._x_grid()
            x = np.linspace(-reach, reach, n)
            chunk = max(1, 2_000_000 // n)
            for i in range(0, flat_s.size, chunk):
                part = flat_s[i : i + chunk]
                out[i : i + chunk] = np.min(
                    [self._min_over_x(x, part, e) for e in self._etas], axis=0
                )
        out = np.maximum(out, 0.0).reshape(a.shape)
        return float(out) if a.shape == () else out

    def _min_over_x(self, x: np.ndarray, s: np.ndarray, eta: float) -> np.ndarray:
        f = self._section(x[None, :], s[:, None], eta)
        # Local minima of the grid samples (the ends count), the four lowest per row.
        inner = np.ones(f.shape, dtype=bool)
        inner[:, 1:] &= f[:, 1:] <= f[:, :-1]
        inner[:, :-1] &= f[:, :-1] <= f[:, 1:]
        masked = np.where(inner, f, np.inf)
        k = min(4, x.size)
        idx = np.argpartition(masked, k - 1, axis=1)[:, :k]
        centre = x[idx]  # (m, k)
        best = np.take_along_axis(f, idx, axis=1)
        h = x[1] - x[0]
        steps = np.linspace(-1.0, 1.0, 21)
        for _ in range(3):
            xs = np.clip(centre[..., None] + h * steps, x[0], x[-1])  # (m, k, 21)
            v = self._section(xs, s[:, None, None], eta)
            j = np.argmin(v, axis=2)
            centre = np.take_along_axis(xs, j[..., None], axis=2)[..., 0]
            best = np.minimum(best, np.take_along_axis(v, j[..., None], axis=2)[..., 0])
            h /= 10.0
        return best.min(axis=1)

    # -- regions for the contact -------------------------------------------------------------

    def _region_theta(self, xi: Any, angle: float) -> tuple[np.ndarray, np.ndarray]:
        a = _finite("angle", angle, "a finite wheel angle (rad)")
        xi_a = np.asarray(xi, dtype=np.float64)
        if xi_a.ndim != 1:
            raise ValueError(f"invalid xi: got an array of shape {xi_a.shape}, expected 1-D")
        return xi_a, a - xi_a / self._r

    def to_surface(self, xi: Any, eta: Any, angle: float = 0.0) -> SampledSurface:
        """The region of the wheel centred at wheel angle ``angle`` (rad) as a
        :class:`~wheelflat_rs.geometry.SampledSurface` on the grid ``xi`` (m, arc from the region
        centre, along the rail: wheel angle ``angle - xi / R``) by ``eta`` (m across the tread).

        Its flat position ``s'`` is the wheel position ``s = s' + R angle``; it gives the
        wheel's irregularity and contact at ``s`` while the grid covers ``s'`` +-
        :attr:`contact_reach` (outside the grid the sampled wheel is round, and the
        out-of-round removal, not zero at the grid's edges, steps there) and ``eta`` covers the
        contact's width (:attr:`lateral_reach` on either side of the contact line). Bicubic
        between samples; for ``r(s)`` to 1 um and the approach table to 0.5 % a fresh flat's
        kinked edge needs about 10 um along the arc, rounded and cosine flats 0.3 mm, 0.5 mm
        across the tread (finer across for a fresh flat on an out-of-round wheel); a polygon a
        tenth of its wavelength ``2 pi R / n`` (2 mm gives order 150 to 0.02 um)
        (docs/profiles.md)."""
        xi_a, theta = self._region_theta(xi, angle)
        eta_a = np.asarray(eta, dtype=np.float64)
        if eta_a.ndim != 1:
            raise ValueError(f"invalid eta: got an array of shape {eta_a.shape}, expected 1-D")
        if eta_a.size and np.allclose(
            eta_a, -eta_a[::-1], rtol=0.0, atol=1e-12 * np.abs(eta_a).max()
        ):
            eta_a = 0.5 * (eta_a - eta_a[::-1])
        removal = np.stack([self.removal(theta, float(e)) for e in eta_a], axis=1)
        return SampledSurface(xi_a, eta_a, removal, self._r, self._rr)

    def to_perimeter(
        self, xi: Any, angle: float = 0.0, lateral: bool | str = False
    ) -> SampledPerimeter:
        """The region of the wheel centred at wheel angle ``angle`` (rad) as a
        :class:`~wheelflat_rs.geometry.SampledPerimeter`: the contact line's removal (``eta =
        0``) at ``xi`` (m, as in :meth:`to_surface`), linear between samples, the same across
        the tread (``lateral=False``) or ground by the rail head (``lateral="ground"``). The
        coverage rule of :meth:`to_surface` holds. Linear between samples, a polygon of
        amplitude ``A`` and wavelength ``lambda`` is off by about ``A (2 pi h / lambda)^2 / 8``
        at spacing ``h`` (0.8 um at 1 mm for 1 mm of order 40): finer than the bicubic
        surface."""
        xi_a, theta = self._region_theta(xi, angle)
        z = _circle(self._r, xi_a) + self.removal(theta, 0.0)
        return SampledPerimeter(xi_a, z, self._r, self._rr, lateral=lateral)

    def merged(self, margin: float = 0.02) -> WheelSurface:
        """This wheel with the defects whose contact zones overlap merged: a zone is half a
        defect's length plus ``margin`` (m; the in-loop Kalker law's ``margin``, 0.02 by
        default) on either side of its centre, and defects whose zones overlap, where one
        contact patch could reach more than one of them, become one
        :class:`~wheelflat_rs.geometry.SampledSurface` defect of their combined removal (10 um
        along the arc, 0.5 mm across the tread, over their extent and the contact reach),
        centred on the middle of their extent. Defects apart from the others are kept as they
        are; the out-of-round perimeter is kept. A wheel whose zones do not overlap is returned
        itself. ``simulate(..., contact="kalker")`` merges a wheel by its ``kalker_margin``; a
        whole wheel's contact tables are those of the merged wheel's defects."""
        from ._wheel_merge import merged

        return merged(self, margin)

    # -- provenance --------------------------------------------------------------------------

    def params(self) -> dict[str, Any]:
        """The parameters that define the wheel (JSON-serialisable)."""
        return {
            "kind": "wheel",
            "wheel_radius": self._r,
            "rail_radius": self._rr,
            "defects": [{"flat": f.params(), "angle": a} for f, a in self._defects],
            "out_of_round": [item.params() for item in self._oor],
        }

    def __eq__(self, other: object) -> bool:
        return isinstance(other, WheelSurface) and self.params() == other.params()

    def __hash__(self) -> int:
        return hash(repr(self.params()))

    def __repr__(self) -> str:
        return (
            f"WheelSurface(wheel_radius={self._r}, rail_radius={self._rr}, "
            f"{len(self._defects)} defects, {len(self._oor)} out-of-round components, "
            f"peak-to-peak deviation {self._oor_range:.6g} m)"
        )
