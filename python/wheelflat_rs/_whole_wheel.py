"""A whole wheel in one run: ``simulate(track, vehicle, WheelSurface(...))`` rolls the wheel,
with every defect and its out-of-round perimeter, over whole revolutions.

The run's irregularity is the wheel's ``r(s)`` (:meth:`WheelSurface.irregularity`), periodic with
the circumference ``2 pi R``: the core takes samples over one circumference and repeats them. The
run starts at the wheel's largest radius ``s*`` (the point of least removal farthest from every
defect, where ``r`` is 0 or, on an out-of-round wheel, within a thousandth of its peak-to-peak),
so that it starts from the static equilibrium of an undisturbed stretch of the wheel; it rolls
``time_before`` (s), ``revolutions`` turns and ``time_after`` (s) from there, on the periodic wheel
throughout: every defect passes the contact once per turn, and once more if it lies within the
margins' arc of ``s*``. ``flat_position`` is where the wheel angle 0 (``s = 0``) meets the rail,
within the first turn from the start; a defect at angle ``theta_k`` meets the rail ``R theta_k``
before it (``s = R theta_k``; ``s`` falls as the wheel rolls on).

Samples: one every ``2 pi R / max(2000, 100 n)`` along the circumference (``n`` the highest
polygon order or measured harmonic: 100 samples a wavelength, linear between them, are within
``(2 pi / 100)^2 / 8 A / (1 - A n^2 / R) = 4.9e-4 A / (1 - A n^2 / R)`` of the drop under a
polygon of amplitude ``A`` flatter than the wheel, whose curvature at the troughs is the
polygon's raised by ``1 / (1 - A n^2 / R)``), and around each defect as many samples over its
length as a single flat's run takes (``irregularity_samples``). The turn's
samples are computed once per wheel and sample count (the last few are kept), and each run cuts
them where it starts."""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np

from .out_of_round import TWO_PI, WheelSurface

#: Most revolutions of one run (the core's limit).
MAX_REVOLUTIONS = 20


def is_wheel(flat: Any) -> bool:
    """Whether a run's ``flat`` is a whole wheel."""
    return isinstance(flat, WheelSurface)


def check_revolutions(revolutions: Any, flat: Any) -> int:
    """The ``Output.revolutions`` of a run, checked: a whole number from 1 to
    :data:`MAX_REVOLUTIONS`, other than 1 only for a whole wheel."""
    if (
        isinstance(revolutions, bool)
        or not isinstance(revolutions, int | np.integer)
        or not 1 <= revolutions <= MAX_REVOLUTIONS
    ):
        raise ValueError(
            f"invalid Output.revolutions: got {revolutions!r}, expected a whole number from 1 to "
            f"{MAX_REVOLUTIONS}"
        )
    if revolutions != 1 and not is_wheel(flat):
        raise ValueError(
            f"invalid Output.revolutions: got {revolutions!r} for a run with "
            f"{'no flat' if flat is None else type(flat).__name__}, expected 1: revolutions "
            "count the turns of a whole wheel (wheelflat_rs.out_of_round.WheelSurface)"
        )
    return int(revolutions)


def check_others(flat: Any, others: list) -> None:
    """Beside a whole wheel, the other wheels' defects are whole wheels too (a flat of
    wheelflat_rs.geometry would pass once, not once a turn), of the same radius."""
    for w, shape, _ in others:
        if is_wheel(shape) != is_wheel(flat):
            raise ValueError(
                f"invalid flats: the defect on wheel {w} is "
                f"{'a whole wheel' if is_wheel(shape) else 'a flat'} and the reference "
                f"{'a whole wheel' if is_wheel(flat) else 'a flat'}: beside a whole wheel "
                "(WheelSurface) every wheel's defects are a WheelSurface, e.g. "
                "WheelSurface(defects=[(flat, angle)])"
            )
        if is_wheel(shape) and abs(shape.wheel_radius - flat.wheel_radius) > 1e-12:
            raise ValueError(
                f"invalid flats: the WheelSurface on wheel {w} has a radius of "
                f"{shape.wheel_radius} m, the reference {flat.wheel_radius} m"
            )


def table_regions(
    wheel: WheelSurface, tables: Any, spec_of: Any, k_hertz: float, e_star: float
) -> dict[str, Any]:
    """A whole wheel's contact spec of tables: one table per defect, in ``wheel.defects``'s
    order (a single table for a wheel of one defect), each the law of its defect in its zone
    (the table's positions, ``|s_k| <= min(-positions[0], positions[-1])``, at least half the
    defect's length), once a turn, and Hertz's ``k_hertz`` (N/m^1.5) elsewhere, of the combined
    modulus ``e_star`` (Pa) the tables must have been computed with; ``spec_of(table)`` is a
    table's own contact spec."""
    _on_crown(wheel, "table")
    n = len(wheel.defects)
    if tables is None:
        raise ValueError(
            "contact='table' for a WheelSurface needs one table per defect: "
            "TableContact([contact_table(flat, positions, forces) for flat, _ in wheel.defects])"
        )
    items = list(tables) if isinstance(tables, list | tuple) else [tables]
    if len(items) != n:
        raise ValueError(
            f"invalid table for a WheelSurface: got {len(items)} tables, expected one per defect "
            f"({n}), in wheel.defects's order"
        )
    radius = wheel.wheel_radius
    regions = []
    for k, ((flat, angle), table) in enumerate(zip(wheel.defects, items, strict=True)):
        own = getattr(table, "flat_params", None)
        if own is not None and own != flat.params():
            brief = ", ".join(
                f"{key} {own[key]!r}" for key in ("depth", "length", "wheel_radius") if key in own
            )
            raise ValueError(
                f"invalid table[{k}]: it is the table of a {own.get('kind')!r} flat ({brief}), "
                f"expected that of defect {k}, {flat!r}"
            )
        mat = (getattr(table, "metadata", None) or {}).get("material") or {}
        if "e_star" in mat and abs(mat["e_star"] - e_star) > 1e-9 * e_star:
            raise ValueError(
                f"invalid table[{k}]: computed with a combined modulus of {mat['e_star']:.6g} Pa, "
                f"the run's material gives {e_star:.6g} Pa (Hertz's law away from the defects "
                "would not meet the table's at its zone's edges)"
            )
        spec = spec_of(table)
        pos = np.asarray(spec["positions"], dtype=np.float64)
        zone = float(min(-pos[0], pos[-1]))
        half = 0.5 * float(flat.length)
        if not zone >= half:
            raise ValueError(
                f"invalid table[{k}]: its positions run from {pos[0]!r} to {pos[-1]!r} m, "
                f"expected them to cover the defect, +-{half:.6g} m at least (and the contact "
                "patch beyond its edges: beyond the table Hertz's law of the round wheel answers)"
            )
        regions.append((radius * angle, half, zone, spec))
    tables_apart(wheel, [float(np.max(getattr(t, "forces", [0.0]))) for t in items], e_star)
    return {
        "kind": "regions",
        "regions": regions,
        "period": wheel.circumference,
        "k_hertz": float(k_hertz),
    }


#: How the API's user merges defects too near for tables.
MERGE_REMEDY = (
    "Merge them: wheel = wheel.merged(), one table per defect of it (or contact='kalker', "
    "which merges them itself)"
)


def tables_apart(
    wheel: WheelSurface, top: list[float], e_star: float, remedy: str = MERGE_REMEDY
) -> None:
    """Refuse defects near enough for one contact patch to reach two of them: a table knows
    its own defect only. Near enough: removal less than ``2 a`` apart along the circumference,
    ``a`` the Hertz half-length along the rail (combined modulus ``e_star``, Pa) at the larger
    of the two defects' tables' largest forces ``top`` (N; a patch leaving one defect runs onto
    the round wheel, whose gap grows as Hertz's does). ``remedy`` ends the message."""
    from ._core import hertz as _hertz
    from ._wheel_merge import edge_gap

    n = len(wheel.defects)
    r, rr = wheel.wheel_radius, wheel.rail_radius
    for j in range(n):
        for k in range(j + 1, n):
            apart = edge_gap(wheel, j, k)
            force = max(top[j], top[k])
            if force <= 0.0:
                continue
            reach = 2.0 * _hertz(force, 0.5 / r, 0.5 / rr, e_star)[0]
            if apart < reach:
                raise ValueError(
                    f"invalid defects {j} and {k} for contact tables: {max(apart, 0.0) * 1e3:.1f} "
                    f"mm apart along the circumference, less than the {reach * 1e3:.1f} mm of a "
                    f"contact patch at {force / 1e3:.4g} kN, so that one patch can reach both "
                    f"and each table knows its own defect only. {remedy}"
                )


def _on_crown(wheel: WheelSurface, contact: str) -> None:
    """A whole wheel's defect laws meet Hertz's law of the crowned rail at their zones' edges:
    a defect on real profiles (whose round wheel is not Hertz's) is refused."""
    for k, (flat, _) in enumerate(wheel.defects):
        if getattr(flat, "profiles", None) is not None:
            raise ValueError(
                f"invalid defects[{k}] for contact {contact!r} on a whole wheel: a flat on real "
                "profiles; a whole wheel's defects take their own contact on the crowned rail of "
                "the wheel's rail_radius (Hertz away from them)"
            )


def kalker_regions(wheel: WheelSurface, k_hertz: float, margin: float) -> dict[str, Any]:
    """The in-loop Kalker law's part of a whole wheel's contact spec: each defect's own
    geometry at its centre ``R theta_k`` on the circumference (the core solves Kalker's problem
    on it within its zone, half its length plus ``margin`` on either side, once a turn),
    Hertz's ``k_hertz`` (N/m^1.5) elsewhere. Defects whose zones overlap are solved as one
    (:meth:`WheelSurface.merged`)."""
    _on_crown(wheel, "kalker")
    radius = wheel.wheel_radius
    return {
        "regions": [(radius * angle, flat._core) for flat, angle in wheel.merged(margin).defects],
        "period": wheel.circumference,
        "k_hertz": float(k_hertz),
    }


def largest_radius_angle(wheel: WheelSurface) -> float:
    """A wheel angle (rad, in ``[0, 2 pi)``) at the wheel's largest radius: of the angles whose
    removal on the contact line is within a thousandth of the out-of-round peak-to-peak (or 1 nm)
    of the least, the one farthest from every defect."""
    lobes = wheel._lobes  # the most oscillations of its out-of-round perimeter a turn
    n = max(8192, 64 * lobes)
    theta = np.linspace(0.0, TWO_PI, n, endpoint=False)
    e = np.asarray(wheel.removal(theta, 0.0))
    near = e <= e.min() + max(1e-9, 1e-3 * wheel.out_of_round_peak_to_peak)
    gap = np.full(n, np.inf)
    for _, angle in wheel.defects:
        d = np.abs(np.angle(np.exp(1j * (theta - angle))))
        gap = np.minimum(gap, d)
    return float(theta[int(np.argmax(np.where(near, gap, -1.0)))])


_TURNS: dict[tuple[str, int], tuple[np.ndarray, np.ndarray]] = {}
_TURN_LOCKS: dict[tuple[str, int], threading.Lock] = {}
_CACHE_LOCK = threading.Lock()


def _turn(wheel: WheelSurface, per_defect: int) -> tuple[np.ndarray, np.ndarray]:
    """``(s, r)`` over one circumference ``[s* - 2 pi R, s*]``, ``s*`` the wheel's largest
    radius, with equal values at the two ends (cached: the last 8 wheels; the threads of a sweep
    wait for the one that samples a wheel)."""
    key = (repr(wheel.params()), per_defect)
    with _CACHE_LOCK:
        lock = _TURN_LOCKS.setdefault(key, threading.Lock())
    with lock:
        with _CACHE_LOCK:
            if key in _TURNS:
                return _TURNS[key]
        out = _sample_turn(wheel, per_defect)
        with _CACHE_LOCK:
            while len(_TURNS) >= 8:
                old = next(iter(_TURNS))
                del _TURNS[old]
                _TURN_LOCKS.pop(old, None)
            _TURNS[key] = out
        return out


def _sample_turn(wheel: WheelSurface, per_defect: int) -> tuple[np.ndarray, np.ndarray]:
    radius = wheel.wheel_radius
    period = wheel.circumference
    top = radius * largest_radius_angle(wheel)
    lo = top - period
    lobes = wheel._lobes  # the most oscillations of its out-of-round perimeter a turn
    parts = [np.linspace(lo, top, max(2000, 100 * lobes) + 1)]
    for flat, angle in wheel.defects:
        centre = radius * angle
        half = 0.5 * flat.length
        # every copy of the defect (one circumference apart) that reaches into the range
        for k in range(-2, 3):
            c = centre + k * period
            if c + half > lo and c - half < top:
                parts.append(np.linspace(c - half, c + half, per_defect))
    s = np.concatenate(parts)
    s = np.unique(s[(s >= lo) & (s <= top)])
    # drop samples closer than 1e-12 of the circumference to a neighbour (repeated edges)
    keep = np.concatenate([[True], np.diff(s) > 1e-12 * period])
    s = s[keep]
    s[0], s[-1] = lo, top
    r = np.asarray(wheel.irregularity(s), dtype=float)
    r[0] = r[-1]  # the same point of the wheel
    s.flags.writeable = False
    r.flags.writeable = False
    return s, r


def samples(wheel: WheelSurface, per_defect: int, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """``(s, r)``: the wheel's ``r(s)`` over one circumference ending ``margin`` (m, the arc the
    run rolls before its first turn, ``v time_before``) before the largest radius ``s*``, so
    that a run, which starts ``margin`` beyond the samples' end, starts at ``s*``."""
    top = float(_turn(wheel, _checked_count(per_defect))[0][-1])
    return samples_ending(wheel, per_defect, top - margin)


def samples_ending(
    wheel: WheelSurface, per_defect: int, end: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(s, r)``: the wheel's ``r(s)`` over the circumference ``[end - 2 pi R, end]``: the
    turn's samples (the same linear interpolant), cut at ``end`` and moved by whole
    circumferences."""
    s, r = _turn(wheel, _checked_count(per_defect))
    period = wheel.circumference
    lo, top = float(s[0]), float(s[-1])
    cut = lo + math.fmod(end - lo, period)
    if cut < lo:
        cut += period
    shift = end - cut
    # A cut within 1e-12 of the circumference of a sample is that sample (the turn's samples are
    # at least that far apart), so that no two samples of the result coincide.
    near = int(np.argmin(np.abs(s - cut)))
    if abs(s[near] - cut) <= 1e-12 * period:
        cut = float(s[near])
    if cut in (lo, top):  # the turn's own cut, whole circumferences away
        return s + (end - top), r.copy()
    # Samples above the cut move one circumference down; the cut's own value is the interpolant.
    r_cut = float(np.interp(cut, s, r))
    below = s < cut
    above = s > cut
    s_new = np.concatenate([[cut - period], s[above][:-1] - period, s[below][1:], [cut]])
    r_new = np.concatenate([[r_cut], r[above][:-1], r[below][1:], [r_cut]])
    # the old ends (the same point) become one interior sample
    s_new = np.insert(s_new, np.count_nonzero(above), top - period)
    r_new = np.insert(r_new, np.count_nonzero(above), r[-1])
    s_new = s_new + shift
    if not np.all(np.diff(s_new) > 0.0):  # the snap above rules this out
        raise RuntimeError("whole-wheel samples not strictly increasing after the cut")
    return s_new, r_new


def _checked_count(per_defect: Any) -> int:
    if not isinstance(per_defect, int) or per_defect < 11:
        raise ValueError(f"invalid irregularity_samples: got {per_defect!r}, expected an int >= 11")
    return per_defect


def other_wheels(reference: Any, per_defect: int) -> Any:
    """``sample(wheel, angle)`` of the other wheels' whole wheels: each one's circumference
    ending ``R angle`` beyond the reference's samples' end (its angle 0 meets the rail ``R
    angle`` after the reference's), so that it rolls the reference's turns, less 1e-9 of the
    circumference (3 nm: the core requires a defect's samples to end at or before where its run
    starts, which rounding would otherwise miss half the time; the wheel repeats, so the
    samples' end is free)."""
    end = float(reference[0][-1])

    def sample(wheel: WheelSurface, angle: float) -> tuple[np.ndarray, np.ndarray]:
        slack = 1e-9 * wheel.circumference
        return samples_ending(wheel, per_defect, end + wheel.wheel_radius * angle - slack)

    return sample
