"""The option objects of :func:`wheelflat_rs.simulate`: the contact law with its settings, the
integrator with its tolerances, the output window and the material.

``simulate(..., contact=TableContact(table), integrator=Integrator(rtol=1e-8),
output=Output(time_after=0.05), material=Material(E=200e9))``. A plain name still selects a
contact law or an integrator with its defaults (``contact="kalker"``, ``integrator="rk4"``).

The flat keywords of earlier versions (``table=``, ``rtol=``, ``time_after=``, ``E=``, ...) map
onto these objects (:data:`KEYWORDS`); ``simulate`` still takes them for one release, with a
``DeprecationWarning``. Sweeps and study files keep them as their parameter names (a sweep's
``vary={"rtol": [...]}``, a study's ``simulate.time_after``), turned into the objects for each
run.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

__all__ = ["HertzContact", "TableContact", "KalkerContact", "Integrator", "Output", "Material"]


@dataclass(frozen=True)
class HertzContact:
    """Hertz's contact (eq. 1) with the constant ``k_hertz`` (N/m^1.5); None: computed from the
    wheel and rail radii and the :class:`Material`."""

    k_hertz: float | None = None
    kind: ClassVar[str] = "hertz"


@dataclass(frozen=True)
class TableContact:
    """A contact table (see :mod:`wheelflat_rs.dynamics` for what ``table`` may be), used through
    its eq. 10 fit (``method="fit"``, the paper's) or by interpolation of the tabulated approaches
    (``"interpolate"``); None: ``"fit"`` when the table has ``fit()``."""

    table: Any = None
    method: str | None = None
    kind: ClassVar[str] = "table"


@dataclass(frozen=True)
class KalkerContact:
    """Kalker's normal problem solved in the loop on a ``grid`` (nx, ny) PCA wherever
    ``|s| <= flat.length/2 + margin`` (m), Hertz elsewhere; ``tol``: the relative tolerance of
    each solve. Needs a flat of :mod:`wheelflat_rs.geometry`."""

    grid: tuple[int, int] = (24, 24)
    margin: float = 0.02
    tol: float = 1e-8
    kind: ClassVar[str] = "kalker"


@dataclass(frozen=True)
class Integrator:
    """``method`` "rk45" (adaptive Dormand-Prince: ``rtol``, ``atol`` in m of displacement, step
    ceiling ``max_step`` s) or "rk4" (fixed ``step`` s; None: ``0.5 / w_max``)."""

    method: str = "rk45"
    rtol: float = 1e-6
    atol: float = 1e-10
    max_step: float = 1e-4
    step: float | None = None


@dataclass(frozen=True)
class Output:
    """What a run covers and samples: ``time_before`` s before the flat reaches the contact, its
    passage, ``time_after`` s after it; one sample every ``output_step`` s. ``fields``: track
    and vehicle outputs to record besides the wheels' (each costs memory: values per sleeper or
    position per sample), of :data:`TRACK_FIELDS`:

    - ``"pad_force"`` (every rail seat's railpad force), ``"ballast_force"`` (the ballast force
      under every sleeper);
    - ``"sleeper_deflection"``, ``"sleeper_moment"``: each sleeper at its left seat, centre and
      right seat (the moment needs the flexible sleeper);
    - ``"rail_deflection"``, ``"rail_moment"``, ``"rail_shear"``: both rails at
      ``rail_positions`` (m along the rail, or "sleeper" / "midspan": the sleeper or bay middle
      nearest the middle of the track; default both of those);
    - ``"wheel_acceleration"``, ``"axle_box_acceleration"`` (every wheel; the axle box above it
      at the primary suspension, for the built-in vehicles or a user vehicle with an
      ``axle_box_map``).

    ``revolutions``: the whole turns a run of a whole wheel (a
    :class:`~wheelflat_rs.out_of_round.WheelSurface` as the flat) covers between its margins,
    1 to 20; other runs take 1.
    """

    time_before: float = 0.002
    time_after: float = 0.025
    output_step: float = 1e-5
    fields: tuple[str, ...] = ()
    rail_positions: tuple[float | str, ...] = ()
    revolutions: int = 1

    def __post_init__(self) -> None:
        fields = (self.fields,) if isinstance(self.fields, str) else tuple(self.fields)
        for f in fields:
            if f not in TRACK_FIELDS:
                raise ValueError(
                    f"invalid Output.fields: got {f!r}, expected some of {', '.join(TRACK_FIELDS)}"
                )
        object.__setattr__(self, "fields", fields)
        pos = self.rail_positions
        pos = (pos,) if isinstance(pos, str | float | int) else tuple(pos)
        object.__setattr__(self, "rail_positions", pos)


#: The track outputs a run can record (:class:`Output`'s ``fields``).
TRACK_FIELDS = (
    "pad_force",
    "ballast_force",
    "sleeper_deflection",
    "sleeper_moment",
    "rail_deflection",
    "rail_moment",
    "rail_shear",
    "wheel_acceleration",
    "axle_box_acceleration",
)

#: The fields read at the rail positions.
RAIL_FIELDS = ("rail_deflection", "rail_moment", "rail_shear")


@dataclass(frozen=True)
class Material:
    """Young's modulus ``E`` (Pa) and Poisson's ratio ``nu`` of wheel and rail (the Hertz
    constant and the in-loop Kalker solve)."""

    E: float = 210e9
    nu: float = 0.3


_LAWS = {c.kind: c for c in (HertzContact, TableContact, KalkerContact)}

#: The flat keywords of earlier versions: keyword -> (option, contact kind or None, field).
KEYWORDS: dict[str, tuple[str, str | None, str]] = {
    "k_hertz": ("contact", "hertz", "k_hertz"),
    "table": ("contact", "table", "table"),
    "table_method": ("contact", "table", "method"),
    "kalker_grid": ("contact", "kalker", "grid"),
    "kalker_margin": ("contact", "kalker", "margin"),
    "kalker_tol": ("contact", "kalker", "tol"),
    "rtol": ("integrator", None, "rtol"),
    "atol": ("integrator", None, "atol"),
    "max_step": ("integrator", None, "max_step"),
    "step": ("integrator", None, "step"),
    "time_before": ("output", None, "time_before"),
    "time_after": ("output", None, "time_after"),
    "output_step": ("output", None, "output_step"),
    "E": ("material", None, "E"),
    "nu": ("material", None, "nu"),
}

_CLASSES = {"integrator": Integrator, "output": Output, "material": Material}
_TYPES = {
    "contact": "'hertz', 'table', 'kalker' or a HertzContact, TableContact or KalkerContact",
    "integrator": "'rk45', 'rk4' or an Integrator",
    "output": "an Output",
    "material": "a Material",
}


def _build(option: str, value: Any, fields: dict[str, Any], merge: bool) -> Any:
    """The option object from ``value`` (a name, an object or None) and the old keywords'
    ``fields``."""
    if option == "contact":
        if isinstance(value, str):
            if value not in _LAWS:
                raise ValueError(
                    f"invalid contact: got {value!r}, expected 'hertz', 'table' or 'kalker'"
                )
            cls = _LAWS[value]
            return cls(**fields.get(value, {}))
        if not isinstance(value, tuple(_LAWS.values())):
            raise ValueError(f"invalid contact: got {value!r}, expected {_TYPES[option]}")
        mine = fields.get(value.kind, {})
    else:
        cls = _CLASSES[option]
        mine = fields
        if value is None or (option == "integrator" and isinstance(value, str)):
            base = {"method": value} if isinstance(value, str) else {}
            return cls(**base, **mine)
        if not isinstance(value, cls):
            raise ValueError(f"invalid {option}: got {value!r}, expected {_TYPES[option]}")
    if mine and not merge:
        names = ", ".join(sorted(f"{k}" for k in mine))
        raise ValueError(
            f"invalid {option}: {type(value).__name__} given together with the keywords of its "
            f"fields ({names}); give them in the object only"
        )
    return dataclasses.replace(value, **mine) if mine else value


def resolve(
    contact: Any = "hertz",
    integrator: Any = "rk45",
    output: Any = None,
    material: Any = None,
    old: dict[str, Any] | None = None,
    merge: bool = False,
) -> tuple[Any, Integrator, Output, Material]:
    """The contact law, integrator, output and material of a run from the options given and
    the old flat keywords ``old`` (those not None count). An old keyword of a contact law other
    than the run's is ignored, as it always was; one that sets a field of an object also given
    is an error unless ``merge`` (then the keyword wins: a sweep's ``vary``)."""
    per: dict[str, dict[str, Any]] = {"contact": {}, "integrator": {}, "output": {}, "material": {}}
    for key, value in (old or {}).items():
        if value is None:
            continue
        option, kind, field = KEYWORDS[key]
        if kind is None:
            per[option][field] = value
        else:
            per["contact"].setdefault(kind, {})[field] = value
    return (
        _build("contact", contact, per["contact"], merge),
        _build("integrator", integrator, per["integrator"], merge),
        _build("output", output, per["output"], merge),
        _build("material", material, per["material"], merge),
    )


def as_options(kwargs: dict[str, Any], contact: Any = "hertz") -> dict[str, Any]:
    """A sweep's or study's keywords for ``simulate`` (flat keywords of :data:`KEYWORDS`, and
    option objects) as ``simulate``'s options, without a warning: the flat keywords are their
    parameter names."""
    rest = dict(kwargs)
    old = {k: rest.pop(k) for k in list(rest) if k in KEYWORDS}
    law, integ, out, mat = resolve(
        contact,
        rest.pop("integrator", "rk45"),
        rest.pop("output", None),
        rest.pop("material", None),
        old,
        merge=True,
    )
    return {**rest, "contact": law, "integrator": integ, "output": out, "material": mat}
