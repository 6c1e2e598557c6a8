"""Elastic wheel-rail normal contact: Hertz and Kalker's non-Hertzian problem on a grid.

Physics reference sections 1 and 2. Love's rectangle influence coefficients on a uniform grid of
``nx x ny`` elements (``dx`` along x, the rolling direction; ``dy`` along y, lateral), the Hertz
closed form for quadric gaps, and the normal contact solve

    g = h - delta + A p >= 0,   p >= 0,   g p = 0,   F = dx dy sum(p)

by Kalker's NORM active-set method (``method="norm"``) or Polonsky-Keer conjugate gradients with
FFT convolution (``method="cg"``); ``"auto"`` picks the fast one for the grid. Arrays are
``(nx, ny)``, C order, ``[i, j]`` with ``i`` along x. SI units.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import _core

__all__ = [
    "HertzSolution",
    "ContactSolution",
    "combined_modulus",
    "hertz",
    "influence_matrix",
    "solve_normal_contact",
    "solve_normal_contact_batch",
]

STEEL_E = 210e9
STEEL_NU = 0.3


@dataclass(frozen=True)
class HertzSolution:
    """Hertz contact of a quadric gap: ``a`` the semi-axis along x and ``b`` along y (m),
    ``approach`` (m), ``p0`` the peak pressure (Pa), ``stiffness_constant`` K_H of
    ``F = K_H approach^1.5`` (N/m^1.5), ``eccentricity`` of the contact ellipse (1)."""

    a: float
    b: float
    approach: float
    p0: float
    stiffness_constant: float
    eccentricity: float


@dataclass(frozen=True)
class ContactSolution:
    """Solution of the normal contact problem.

    ``approach`` (m), ``force`` (N), ``contact_area`` (m^2); ``pressure`` (Pa) and
    ``contact_mask`` are ``(nx, ny)`` arrays; ``iterations`` of the solver; ``residual`` holds the
    relative ``complementarity`` and ``force_balance`` residuals (1); ``method`` is ``"norm"`` or
    ``"cg"``.
    """

    approach: float
    force: float
    pressure: np.ndarray
    contact_mask: np.ndarray
    contact_area: float
    iterations: int
    residual: dict[str, float]
    method: str


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"invalid {name}: got {value!r}, expected a finite number > 0")
    return v


def combined_modulus(E1: float, nu1: float, E2: float, nu2: float) -> float:
    """Combined modulus E* (Pa) of moduli ``E1``, ``E2`` (Pa) and Poisson's ratios ``nu1``,
    ``nu2``: ``1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2``."""
    return _core.combined_modulus(float(E1), float(nu1), float(E2), float(nu2))


def _number(name: str, value) -> float:
    if isinstance(value, bool):
        raise ValueError(f"invalid {name}: got {value!r}, expected a number")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"invalid {name}: got {value!r}, expected a number") from None


def _material(
    E: float, nu: float, E_rail: float | None, nu_rail: float | None
) -> tuple[float, float, float, float]:
    """``(E, nu, E_rail, nu_rail)`` checked under the names the caller gave them (the rail's
    default to the wheel's): moduli finite and > 0 (Pa), Poisson's ratios in (-1, 0.5), the
    range of an isotropic elastic solid (at -1 and 0.5 the combined modulus degenerates)."""
    out = []
    for name, value in (("E", E), ("nu", nu), ("E_rail", E_rail), ("nu_rail", nu_rail)):
        if value is None:  # the rail's, not given: the wheel's
            out.append(out[-2])
            continue
        v = _number(name, value)
        if name.startswith("E") and not (math.isfinite(v) and v > 0):
            raise ValueError(f"invalid {name}: got {value!r}, expected a finite number > 0 (Pa)")
        if name.startswith("nu") and not (math.isfinite(v) and -1.0 < v < 0.5):
            raise ValueError(
                f"invalid {name}: got {value!r}, expected a Poisson's ratio in (-1, 0.5)"
            )
        out.append(v)
    return out[0], out[1], out[2], out[3]


def _e_star(E: float, nu: float, E_rail: float | None, nu_rail: float | None) -> float:
    return combined_modulus(*_material(E, nu, E_rail, nu_rail))


def hertz(
    force: float,
    wheel_radius: float = 0.5,
    rail_radius: float = 0.3,
    E: float = STEEL_E,
    nu: float = STEEL_NU,
    *,
    E_rail: float | None = None,
    nu_rail: float | None = None,
) -> HertzSolution:
    """Hertz contact under ``force`` (N) of a wheel (rolling radius ``wheel_radius``, m, along
    x) on a rail head of transverse radius ``rail_radius`` (m, along y): gap ``x^2/(2 R_wheel) +
    y^2/(2 R_rail)``. ``E`` (Pa) and ``nu`` are the wheel's (and the rail's unless ``E_rail``
    (Pa) and ``nu_rail`` are given)."""
    rw = _positive("wheel_radius", wheel_radius)
    rr = _positive("rail_radius", rail_radius)
    e_star = _e_star(E, nu, E_rail, nu_rail)
    a, b, approach, p0, k_h, ecc = _core.hertz(float(force), 0.5 / rw, 0.5 / rr, e_star)
    return HertzSolution(a, b, approach, p0, k_h, ecc)


def influence_matrix(
    nx: int, ny: int, dx: float, dy: float, E: float = STEEL_E, nu: float = STEEL_NU
) -> np.ndarray:
    """Dense influence matrix ``(nx*ny, nx*ny)`` (m/Pa: deflection per element pressure), flat
    index ``i*ny + j``, of ``nx x ny`` elements of ``dx x dy`` (m) on a half-space of modulus
    ``E`` (Pa) and Poisson's ratio ``nu`` (both bodies)."""
    nx_i, ny_i = _count("nx", nx), _count("ny", ny)
    return _core.influence_matrix(nx_i, ny_i, float(dx), float(dy), _e_star(E, nu, None, None))


def _count(name: str, value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"invalid {name}: got {value!r}, expected an integer >= 1")
    return int(value)


def _field(name: str, value, shape: tuple[int, int] | None = None) -> np.ndarray:
    arr = np.ascontiguousarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.size == 0:
        raise ValueError(
            f"invalid {name}: got an array of shape {arr.shape}, "
            "expected a non-empty (nx, ny) array"
        )
    if shape is not None and arr.shape != shape:
        raise ValueError(f"invalid {name}: got shape {arr.shape}, expected {shape}")
    return arr


def _solution(d: dict) -> ContactSolution:
    return ContactSolution(
        approach=d["approach"],
        force=d["force"],
        pressure=d["pressure"],
        contact_mask=d["contact_mask"],
        contact_area=d["contact_area"],
        iterations=d["iterations"],
        residual={"complementarity": d["complementarity"], "force_balance": d["force_balance"]},
        method=d["method"],
    )


def _opt_float(name: str, value) -> float | None:
    if value is None:
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"invalid {name}: got {value!r}, expected a number") from None


def solve_normal_contact(
    gap,
    dx: float,
    dy: float,
    force: float | None = None,
    approach: float | None = None,
    E: float = STEEL_E,
    nu: float = STEEL_NU,
    method: str = "auto",
    tol: float = 1e-10,
    max_iter: int = 2000,
    initial_pressure=None,
    *,
    E_rail: float | None = None,
    nu_rail: float | None = None,
) -> ContactSolution:
    """Solves Kalker's normal contact problem for the undeformed gap ``gap`` (m, ``(nx, ny)``).

    Element size ``dx`` x ``dy`` (m); ``E`` (Pa) and ``nu`` the wheel's (and the rail's unless
    ``E_rail`` (Pa) and ``nu_rail`` are given); ``tol`` the relative tolerance. Give exactly one
    of ``force`` (N) or ``approach`` (m). ``initial_pressure`` (Pa, ``(nx, ny)``)
    warm-starts the solver. Raises ``ValueError`` for bad input, ``PcaTooSmallError`` when the
    contact reaches the grid border, ``ConvergenceError`` at the iteration limit.

    A gap that is exactly symmetric across the rolling direction, ``gap[:, j] == gap[:, ny - 1 -
    j]`` (even ``ny``, up to 64 rows and 128 columns), is solved by the "cg" method on the half
    grid, at about half the cost; the result is the whole grid's up to rounding. NORM takes grids
    of at most 4096 elements; grids of more than 2**24 elements, or whose solve would need more
    than the memory budget (8 GiB, ``WHEELFLAT_MAX_MEMORY``), are refused before allocation.
    """
    h = _field("gap", gap)
    p0 = None if initial_pressure is None else _field("initial_pressure", initial_pressure, h.shape)
    d = _core.solve_normal(
        h,
        float(dx),
        float(dy),
        _e_star(E, nu, E_rail, nu_rail),
        force=_opt_float("force", force),
        approach=_opt_float("approach", approach),
        method=method,
        tol=float(tol),
        max_iter=_count("max_iter", max_iter),
        initial_pressure=p0,
    )
    return _solution(d)


def _per_problem(name: str, value, n: int) -> np.ndarray | None:
    if value is None:
        return None
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(
            f"invalid {name}: got shape {arr.shape}, "
            f"expected a scalar or one value per problem ({n},)"
        )
    return np.ascontiguousarray(arr)


def _base(arr: np.ndarray):
    while isinstance(arr.base, np.ndarray):
        arr = arr.base
    return arr if arr.base is None else arr.base


def _own_bases(arrays: list[np.ndarray]) -> list[np.ndarray]:
    """The arrays, each view of a base already in the list replaced by a copy of its own.

    rust-numpy checks each array it borrows against every live borrow of the same base, so ``n``
    views of one ``(n, nx, ny)`` array cost O(n^2) to hand over (12.5 s for 80,000 problems); a
    copy per view is linear (``benches/bench_batch_args.py``)."""
    seen: set[int] = set()
    out = []
    for arr in arrays:
        key = id(_base(arr))
        if key in seen:
            arr = arr.copy()
        else:
            seen.add(key)
        out.append(arr)
    return out


def solve_normal_contact_batch(
    gaps,
    dx: float | None = None,
    dy: float | None = None,
    forces=None,
    approaches=None,
    E: float = STEEL_E,
    nu: float = STEEL_NU,
    method: str = "auto",
    tol: float = 1e-10,
    max_iter: int = 2000,
    initial_pressures: Sequence | None = None,
    dxs=None,
    dys=None,
    *,
    E_rail: float | None = None,
    nu_rail: float | None = None,
    on_error: str = "raise",
) -> list:
    """Solves many independent problems in parallel (GIL released, same bits as one by one).

    ``gaps`` (m) is an ``(n, nx, ny)`` array or a list of ``(nx_k, ny_k)`` arrays. Spacings (m):
    ``dx``/``dy`` for all, or per problem ``dxs``/``dys``. Exactly one of ``forces`` (N) or
    ``approaches`` (m) (a scalar or one per problem); ``initial_pressures`` (Pa), material and
    tolerance as for :func:`solve_normal_contact`. Returns a list of :class:`ContactSolution`.
    ``on_error="raise"`` raises the first failure (its message names the problem);
    ``"return"`` puts the exception object in the list.
    """
    if on_error not in ("raise", "return"):
        raise ValueError(f"invalid on_error: got {on_error!r}, expected 'raise' or 'return'")
    if isinstance(gaps, np.ndarray) and gaps.ndim != 3:
        raise ValueError(f"invalid gaps: got an array of shape {gaps.shape}, expected (n, nx, ny)")
    glist = _own_bases([_field(f"gaps[{k}]", g) for k, g in enumerate(gaps)])
    n = len(glist)
    if n == 0:
        return []
    spacing = []
    for name, single, many in (("dx", dx, dxs), ("dy", dy, dys)):
        if (single is None) == (many is None):
            raise ValueError(
                f"invalid {name}: got both or neither of {name} and {name}s, expected exactly one"
            )
        vals = np.asarray(single if many is None else many, dtype=np.float64)
        if many is not None and vals.shape != (n,):
            raise ValueError(
                f"invalid {name}s: got shape {vals.shape}, expected one value per problem ({n},)"
            )
        spacing.append(np.ascontiguousarray(np.broadcast_to(vals, (n,))))
    f = _per_problem("forces", forces, n)
    a = _per_problem("approaches", approaches, n)
    ip = None
    if initial_pressures is not None:
        if len(initial_pressures) != n:
            raise ValueError(
                f"invalid initial_pressures: got {len(initial_pressures)}, expected {n} entries"
            )
        given = [
            (k, _field(f"initial_pressures[{k}]", p, glist[k].shape))
            for k, p in enumerate(initial_pressures)
            if p is not None
        ]
        ip = [None] * n
        for (k, _), p in zip(given, _own_bases([p for _, p in given]), strict=True):
            ip[k] = p
    out = _core.solve_normal_batch(
        glist,
        spacing[0],
        spacing[1],
        _e_star(E, nu, E_rail, nu_rail),
        forces=f,
        approaches=a,
        method=method,
        tol=float(tol),
        max_iter=_count("max_iter", max_iter),
        initial_pressures=ip,
    )
    results: list = []
    for k, r in enumerate(out):
        if isinstance(r, BaseException):
            if on_error == "raise":
                raise type(r)(f"problem {k}: {r}") from r
            results.append(r)
        else:
            results.append(_solution(r))
    return results
