"""A wheel flat on real wheel and rail profiles (:class:`FlatOnProfiles`).

The gap of a flat is ``c_R(x) + Delta(x - s, y) + c_Rr(y)``: the round wheel along the rail, the
material the flat removed, and the rail's term across the tread. On the paper's crowned rail
``c_Rr`` is a circle of the rail head radius under a cylindrical tread; on real profiles it is the
profiles' undeformed lateral gap ``g(y)`` about their first contact point
(:meth:`wheelflat_rs.profiles.ProfilePair.gap`). Everything that takes a flat (``irregularity``,
``gap``, ``contact_window``, :func:`wheelflat_rs.tables.flat_contact`,
:func:`wheelflat_rs.tables.contact_table`, ``simulate(contact="table" | "kalker" | "hertz")``)
takes the flat on profiles too.
"""

from __future__ import annotations

import hashlib
import math
from typing import Any

import numpy as np

from .geometry import _Flat

#: Spacing (m) of the samples of the profiles' lateral gap handed to the core (natural cubic
#: spline between them).
GAP_SPACING = 5e-5

#: Largest relative difference of the flat's wheel radius and the profiles' rolling radius at
#: their contact point.
RADIUS_TOLERANCE = 0.01

_PAIR_ATTRIBUTES = ("gap", "y_range", "contact_y", "rolling_radius", "equivalent_radii", "report")


class FlatOnProfiles(_Flat):
    """``flat`` (any flat of :mod:`wheelflat_rs.geometry`) on the wheel and rail profiles of
    ``profiles`` (a :class:`wheelflat_rs.profiles.ProfilePair`).

    The flat's centre line runs through the profiles' first contact point, so its lateral
    coordinate ``eta`` is ``y - contact_y``. Across the tread the rail's term of the gap is the
    profiles' gap ``g(contact_y + eta)``, sampled every :data:`GAP_SPACING` over their shared range
    and interpolated by a natural cubic spline; along the rail the wheel is the flat's circle
    ``c_R(x)`` of radius ``flat.wheel_radius``, which must match the profiles' rolling radius at
    the contact point to :data:`RADIUS_TOLERANCE` (build the pair with ``wheel_radius=`` the
    flat's). With the depth-scaled and ground-by-rail lateral laws the flat follows the profiles'
    gap (the surface that ground it); a :class:`~wheelflat_rs.geometry.SampledSurface` keeps its
    own removal. Windows and contact areas must stay inside the profiles' range.
    """

    def __init__(self, flat: _Flat, profiles: Any) -> None:
        if not isinstance(flat, _Flat) or isinstance(flat, FlatOnProfiles):
            raise ValueError(
                f"invalid flat: got {flat!r}, expected a wheelflat_rs flat on the crowned rail"
            )
        # Duck-typed: the profiles module imports this one.
        if not all(hasattr(profiles, k) for k in _PAIR_ATTRIBUTES):
            raise ValueError(
                f"invalid profiles: got {type(profiles).__name__}, expected a "
                "wheelflat_rs.profiles.ProfilePair"
            )
        rolling = profiles.rolling_radius
        if abs(flat.wheel_radius - rolling) > RADIUS_TOLERANCE * rolling:
            raise ValueError(
                f"invalid flat: its wheel_radius {flat.wheel_radius!r} m differs from the "
                f"profiles' rolling radius at their contact point, {rolling:.6g} m, by more than "
                f"{RADIUS_TOLERANCE:.0%}: build the ProfilePair with wheel_radius="
                f"{flat.wheel_radius!r}"
            )
        self.flat = flat
        self.profiles = profiles
        self.kind = flat.kind
        lo, hi = profiles.y_range
        yc = profiles.contact_y
        n_lo = math.floor((yc - lo) / GAP_SPACING)
        n_hi = math.floor((hi - yc) / GAP_SPACING)
        eta = (np.arange(-n_lo, n_hi + 1) * GAP_SPACING).astype(np.float64)
        g = np.ascontiguousarray(profiles.gap(yc + eta), dtype=np.float64)
        try:
            lateral_radius = profiles.equivalent_radii[1]
        except ValueError:
            # A conformal contact point: the radius only sizes the first window estimate.
            lateral_radius = 1.0
        self._core = flat._core.on_profiles(float(eta[0]), GAP_SPACING, g, float(lateral_radius))
        # Profiles read from files can share a name: the samples themselves identify the gap.
        self._gap_digest = hashlib.sha256(g.tobytes()).hexdigest()[:16]

    def params(self) -> dict[str, Any]:
        """The flat's parameters and the profiles' (for provenance; JSON-serialisable)."""
        p = dict(self.flat.params())
        rep = self.profiles.report()
        p["profiles"] = {
            "wheel": self.profiles.wheel.name,
            "rail": self.profiles.rail.name,
            "inclination": self.profiles.inclination,
            "lateral_shift": self.profiles.lateral_shift,
            "gap_digest": self._gap_digest,
            **{k: float(v) if math.isfinite(v) else None for k, v in rep.items()},
        }
        return p

    def __reduce__(self):
        return (FlatOnProfiles, (self.flat, self.profiles))

    def __repr__(self) -> str:
        return (
            f"FlatOnProfiles({self.flat!r}, wheel={self.profiles.wheel.name!r}, "
            f"rail={self.profiles.rail.name!r})"
        )
