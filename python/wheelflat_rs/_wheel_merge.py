"""Defects of a whole wheel as the contact sees them (:meth:`WheelSurface.merged`).

A whole wheel's contact law solves each defect's own geometry in a zone around it (half its
length plus a margin, ``|s_k| <= L_k / 2 + margin``). Where two zones overlap, a contact patch
in the overlap can reach both defects, and a law that knows one of them would miss the other's
removal. Such defects are merged here into one sampled surface of their combined removal (the
larger removal where they overlap, as :class:`WheelSurface` combines them), centred on the
middle of their joint extent, so that the law of the merged defect sees all of them.

Groups: two zones overlap when the defects' centres, ``R theta_k`` on the circumference, are
less than ``z_j + z_k`` apart around the wheel (``z = L / 2 + margin``); a group is every defect
joined to another of it by such an overlap.

The irregularity of a merged wheel is taken on the lateral sections its members need (the
contact line for analytic flats), not on every lateral sample of the merged surface.

A group the surface cannot hold (its extent and the contact reach on either side longer than
half the wheel radius, a sampled surface's limit) is an error, as is one whose zones go round
the whole wheel.

The surface: ``xi`` every :data:`MERGE_STEP` (10 um: a fresh flat's kinked edge needs it for
the approach to 0.5 %, docs/profiles.md) over the group's extent and the contact reach on
either side, or coarser where that would pass :data:`MAX_MERGED_SAMPLES`; ``eta`` every 0.5 mm
over the lateral reach on either side of the contact line, symmetric. The removal is that of the
group's defects on the round wheel: the out-of-round perimeter enters through the irregularity,
not through the defects' own geometry, here as for a single defect.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

#: Spacing of a merged surface's samples along the arc (m).
MERGE_STEP = 1e-5

#: Spacing of a merged surface's samples across the tread (m).
MERGE_LATERAL_STEP = 5e-4

#: Most samples of one merged surface (the core's limit of a sampled surface).
MAX_MERGED_SAMPLES = 1 << 22


def _wrap(x: float, period: float) -> float:
    """``x`` brought into ``[-period / 2, period / 2)``."""
    return (x + 0.5 * period) % period - 0.5 * period


def groups(wheel: Any, margin: float) -> list[list[int]]:
    """The defects of ``wheel`` (indices into ``wheel.defects``) in groups whose zones overlap,
    each group ascending, the groups in the order of their first defect."""
    n = len(wheel.defects)
    parent = list(range(n))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for j in range(n):
        for k in range(j + 1, n):
            if _overlap(wheel, j, k, margin):
                parent[root(k)] = root(j)
    out: dict[int, list[int]] = {}
    for k in range(n):
        out.setdefault(root(k), []).append(k)
    return sorted(out.values())


def edge_gap(wheel: Any, j: int, k: int) -> float:
    """How far apart (m, around the circumference) the removal of defects ``j`` and ``k`` is:
    their centres' distance less their half lengths (negative where they overlap)."""
    (fj, aj), (fk, ak) = wheel.defects[j], wheel.defects[k]
    apart = abs(_wrap(wheel.wheel_radius * (ak - aj), wheel.circumference))
    return apart - 0.5 * (float(fj.length) + float(fk.length))


def _overlap(wheel: Any, j: int, k: int, margin: float) -> bool:
    """Whether the zones of defects ``j`` and ``k`` overlap."""
    return edge_gap(wheel, j, k) < 2.0 * margin


def _unwrapped(wheel: Any, group: list[int], margin: float) -> dict[int, float]:
    """The group's defect angles (rad) unwrapped along its chain of overlaps from its first
    defect: each from a defect it overlaps, less than half a turn away, so that a chain longer
    than half the circumference keeps its order."""
    defects = wheel.defects
    two_pi = 2.0 * math.pi
    angle = {group[0]: defects[group[0]][1]}
    todo = [group[0]]
    while todo:
        j = todo.pop()
        for k in group:
            if k not in angle and _overlap(wheel, j, k, margin):
                angle[k] = angle[j] + _wrap(defects[k][1] - defects[j][1], two_pi)
                todo.append(k)
    return angle


def merged_defect(wheel: Any, group: list[int], margin: float) -> tuple[Any, float]:
    """One group of overlapping defects as ``(SampledSurface, angle)``: the surface of their
    combined removal and the wheel angle (rad) of its centre (module doc)."""
    wheel_type = type(wheel)  # WheelSurface (not imported: out_of_round imports this module)
    r = wheel.wheel_radius
    defects = wheel.defects
    angle = _unwrapped(wheel, group, margin)
    lo = min(angle[k] - 0.5 * defects[k][0].length / r for k in group)
    hi = max(angle[k] + 0.5 * defects[k][0].length / r for k in group)
    if r * (hi - lo) + 2.0 * margin >= wheel.circumference:
        raise ValueError(
            f"invalid defects {group}: with the contact margin of {margin} m their zones cover "
            "the whole circumference; a whole wheel's contact needs a stretch of round wheel "
            "between its defects' zones (a smaller kalker_margin, or contact='hertz')"
        )
    centre = 0.5 * (lo + hi)
    sub = wheel_type(r, wheel.rail_radius, defects=[(defects[k][0], angle[k]) for k in group])
    half = 0.5 * r * (hi - lo) + sub.contact_reach
    if half > 0.25 * r:
        raise ValueError(
            f"invalid defects {group}: their zones overlap (with the contact margin of {margin} "
            f"m) and with the contact reach they span {2.0 * half:.4g} m, more than a sampled "
            f"surface takes (half the wheel radius, {0.5 * r:.4g} m), so the contact cannot "
            "solve them as one; a smaller kalker_margin, or contact='hertz'"
        )
    n_eta = 2 * math.ceil(sub.lateral_reach / MERGE_LATERAL_STEP) + 1
    eta = np.linspace(-sub.lateral_reach, sub.lateral_reach, n_eta)
    n_xi = 2 * math.ceil(half / MERGE_STEP) + 1
    n_xi = min(n_xi, 2 * ((MAX_MERGED_SAMPLES // n_eta - 1) // 2) + 1)
    xi = np.linspace(-half, half, n_xi)
    surface = sub.to_surface(xi, eta, centre)
    # The lateral sections the irregularity needs: those of its members (the contact line for
    # an analytic flat, whose section plus the rail head's drop grows away from it, and so does
    # the larger of several such), not every sample of the merged grid.
    surface._irregularity_etas = sorted(set(float(e) for e in sub._etas))
    return surface, float(np.mod(centre, 2.0 * math.pi))


def merged(wheel: Any, margin: float) -> Any:
    """``wheel`` with every group of overlapping defects merged (module doc), the groups in
    the order of their first defect; the wheel itself when no zones overlap."""
    if (
        isinstance(margin, bool)
        or not isinstance(margin, int | float)
        or not (math.isfinite(margin) and margin >= 0.0)
    ):
        raise ValueError(f"invalid margin: got {margin!r}, expected a finite length >= 0 (m)")
    parts = groups(wheel, float(margin))
    if all(len(g) == 1 for g in parts):
        return wheel
    defects = [
        wheel.defects[g[0]] if len(g) == 1 else merged_defect(wheel, g, float(margin))
        for g in parts
    ]
    return type(wheel)(
        wheel.wheel_radius, wheel.rail_radius, defects=defects, out_of_round=wheel.out_of_round
    )
