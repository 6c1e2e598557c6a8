"""Defects on several wheels of one run (``simulate(..., flats=...)``): which wheel carries the
run's reference flat, and the other wheels' defects with where each meets the rail."""

from __future__ import annotations

from typing import Any

import numpy as np


def split(
    flats: Any, flat: Any, flat_wheel: Any, n_wheels: int, wheel_of: Any
) -> tuple[Any, Any, list[tuple[int, Any, float]]]:
    """``(flat, flat_wheel, others)`` of a ``flats`` argument: the reference flat is ``flat`` on
    ``flat_wheel`` when given, else the entry of ``flats`` with the smallest angle; ``others``
    are ``(wheel index, flat, angle)`` of the rest. ``wheel_of(key)`` resolves a key to a wheel
    index (as ``flat_wheel`` is resolved)."""
    if not isinstance(flats, dict) or not flats:
        raise ValueError(
            f"invalid flats: got {flats!r}, expected a dict of wheel -> flat or (flat, angle in "
            "rad), e.g. {'left': FreshFlat(0.05), 'right': (FreshFlat(0.05), 0.3)}"
        )
    entries = []
    for key, value in flats.items():
        shape, angle = value if isinstance(value, tuple) else (value, 0.0)
        try:
            angle = float(angle)
        except (TypeError, ValueError):
            raise ValueError(f"invalid flats[{key!r}] angle: got {angle!r}, expected rad") from None
        if not np.isfinite(angle) or not 0.0 <= angle < 2 * np.pi:
            raise ValueError(
                f"invalid flats[{key!r}] angle: got {angle!r}, expected an angle in [0, 2 pi) "
                "rad behind the reference flat"
            )
        if shape is None:
            raise ValueError(f"invalid flats[{key!r}]: got None, expected a flat")
        if key == "both" or (isinstance(key, tuple | list) and len(key) == 2 and key[1] == "both"):
            raise ValueError(
                f"invalid flats key {key!r}: name each wheel ('left', 'right' or (wheelset, "
                "side)); flats gives one defect per wheel"
            )
        entries.append((wheel_of(key), shape, angle))
    wheels = [w for w, _, _ in entries]
    if len(set(wheels)) != len(wheels):
        raise ValueError(f"invalid flats: two entries name the same wheel ({flats!r})")
    if flat is None:
        entries.sort(key=lambda e: e[2])
        ref_wheel, flat, ref_angle = entries.pop(0)
        if flat_wheel not in (0, "left"):
            raise ValueError(
                "invalid flat_wheel: give the wheels in flats (the reference flat is the one with "
                "the smallest angle), or the reference as flat= on flat_wheel="
            )
        flat_wheel = ref_wheel
    else:
        ref_angle = 0.0
    others = [(w, f, a - ref_angle) for w, f, a in entries]
    return flat, flat_wheel, others


def core_defects(
    others: list[tuple[int, Any, float]],
    flat: Any,
    fw: int,
    contact_kind: str,
    wheel_radius: float,
    axle_offsets: list[float],
    sample: Any,
) -> list[tuple[int, list[float], list[float], float]]:
    """The core's ``wheel_defects``: ``(wheel, s, r, delay)``, ``delay`` the distance beyond the
    reference flat's meeting point where each defect meets the rail: a defect at ``angle`` behind
    the reference reaches the rail ``R angle`` later, and a wheelset ``d`` behind the reference
    one reaches any rail point ``d`` later. ``sample(shape, angle)`` gives a defect's ``(s,
    r)``."""
    out = []
    for w, shape, angle in others:
        if w == fw:
            raise ValueError(
                f"invalid flats: wheel {w} carries the reference flat already (one defect per "
                "wheel; combine several on one wheel with wheelflat_rs.out_of_round.WheelSurface)"
            )
        if contact_kind != "hertz" and shape != flat:
            raise ValueError(
                f"invalid flats: contact {contact_kind!r} uses the reference flat's contact on "
                "every wheel, so all flats must be that flat (here a different one on wheel "
                f"{w}); use contact='hertz' for flats of different shapes"
            )
        radius = getattr(shape, "wheel_radius", wheel_radius)
        if radius is not None and abs(float(radius) - wheel_radius) > 1e-12:
            raise ValueError(
                f"invalid flats: the flat on wheel {w} is on a wheel of radius {radius} m, the "
                f"run's wheels have {wheel_radius} m"
            )
        s, r = sample(shape, angle)
        delay = wheel_radius * angle - (axle_offsets[w // 2] - axle_offsets[fw // 2])
        out.append((int(w), s.tolist(), r.tolist(), float(delay)))
    return out


def describe(others: list[tuple[int, Any, float]], names: list[str]) -> str:
    """The other wheels' defects in words, for the result's settings."""
    return "; ".join(f"{names[w]}: {f!r} at {a:.4f} rad" for w, f, a in others)
