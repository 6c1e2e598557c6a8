"""A whole wheel in a TOML file: its defects at their angles and its out-of-round perimeter.

:func:`read_wheel` builds a :class:`wheelflat_rs.out_of_round.WheelSurface` from the file
(``wheelflat simulate --wheel FILE``); :func:`write_wheel` writes one back. SI units inside, as
in the case files (m, rad), except where a measured file says its own units::

    # a whole wheel: SI units (m, rad)
    wheel_radius = 0.46        # m, the wheel's largest radius (default 0.5)
    rail_radius = 0.3          # m, the rail head's transverse radius (default 0.3)

    [[defect]]                 # any number of defects, each at its wheel angle
    type = "rounded"           # fresh, rounded, intermediate, cosine (wheelflat_rs.geometry)
    depth = 0.0009             # m; a fresh flat takes length (Lo) or depth
    length = 0.08              # m; rounded and intermediate: default 4 sqrt(R d)
    lateral = "scaled"         # scaled (default), ground or uniform
    angle = 2.0                # rad, where the defect's centre is on the wheel

    [[defect]]
    type = "slices"            # a measured defect: profile slices (wheelflat_rs.wheel_scan)
    file = "scan.slcw"         # .slcw or CSV index, relative to this file; slice angles are
                               # wheel angles, as the defects' (the material of a slice at
                               # theta is at wheel angle theta)
    # angle: default the slices' own angle of the defect centre; theta_centre (rad, default the
    # slice with the largest removal), y_contact (m), z_positive ("outward") as read_slices

    [[defect]]
    type = "perimeter"         # a sampled perimeter (SampledPerimeter), linear between samples
    xi = [-0.02, 0.0, 0.02]    # m, arc from the defect centre
    z = [4.36e-4, 3e-4, 4.36e-4]   # m, height above the round wheel's lowest point (>= its own)
    lateral = "uniform"        # uniform (default) or ground
    angle = 4.0

    [[polygon]]                # any number: radius deviation amplitude cos(order theta + phase)
    order = 10
    amplitude = 5e-5           # m
    phase = 0.0                # rad (default 0)

    [[roundness]]              # a measured roundness: inline, or a two-column text file
    file = "roundness.csv"     # angle and radius deviation per row (',' or blanks; '#' comments)
    angle_unit = "deg"         # rad (default) or deg, of the file or the inline angles
    deviation_unit = "um"      # m (default), mm or um, likewise; + outwards
    # or inline: angles = [...] and radius_deviation = [...], in those units

An unknown key, a missing file, a value the classes refuse: a ``ValueError`` naming the file
and the entry (``wheel.toml: defect[2].depth: ...``).
"""

from __future__ import annotations

import math
import os
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from . import geometry
from ._files import atomic_open
from .out_of_round import MeasuredRoundness, Polygon, WheelSurface

__all__ = ["read_wheel", "wheel_from_toml_string", "write_wheel"]

#: The analytic ``defect.type`` values and their classes.
_ANALYTIC = {
    "fresh": geometry.FreshFlat,
    "rounded": geometry.RoundedFlat,
    "intermediate": geometry.IntermediateFlat,
    "cosine": geometry.CosineFlat,
}
_KEYS = {
    "fresh": {"type", "angle", "length", "depth", "lateral"},
    "rounded": {"type", "angle", "length", "depth", "lateral"},
    "intermediate": {"type", "angle", "length", "depth", "lateral"},
    "cosine": {"type", "angle", "length", "depth", "lateral"},
    "slices": {"type", "angle", "file", "theta_centre", "y_contact", "z_positive"},
    "perimeter": {"type", "angle", "xi", "z", "lateral"},
}
_TOP = {"wheel_radius", "rail_radius", "defect", "polygon", "roundness"}
_ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
_DEVIATION_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6}


class _Where:
    """Error messages that name the file and the entry."""

    def __init__(self, source: str) -> None:
        self.source = source

    def error(self, entry: str, msg: str) -> ValueError:
        return ValueError(f"{self.source}: {entry}: {msg}" if entry else f"{self.source}: {msg}")

    def keys(self, entry: str, table: dict[str, Any], allowed: set[str]) -> None:
        unknown = sorted(set(table) - allowed)
        if unknown:
            raise self.error(
                entry, f"unknown key {unknown[0]!r}, expected some of {', '.join(sorted(allowed))}"
            )

    def number(self, entry: str, table: dict[str, Any], key: str, default: Any = None) -> Any:
        if key not in table:
            if default is None:
                raise self.error(entry, f"missing {key!r}")
            return default
        v = table[key]
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise self.error(f"{entry}.{key}" if entry else key, f"got {v!r}, expected a number")
        return float(v)

    def choice(self, entry: str, table: dict[str, Any], key: str, choices, default: str) -> str:
        v = table.get(key, default)
        if v not in choices:
            raise self.error(
                f"{entry}.{key}", f"got {v!r}, expected one of {', '.join(map(repr, choices))}"
            )
        return v

    def file(self, entry: str, table: dict[str, Any], base: Path) -> Path:
        v = table.get("file")
        if not isinstance(v, str) or not v:
            raise self.error(entry, f"got file = {v!r}, expected a file name")
        path = Path(v) if Path(v).is_absolute() else base / v
        if not path.exists():
            raise self.error(f"{entry}.file", f"{str(path)!r} does not exist")
        return path

    def tables(self, doc: dict[str, Any], key: str) -> list[dict[str, Any]]:
        items = doc.get(key, [])
        if isinstance(items, dict):
            items = [items]
        if not isinstance(items, list) or not all(isinstance(t, dict) for t in items):
            raise self.error(key, f"expected [[{key}]] tables")
        return items


def _lateral(value: str) -> bool | str:
    return {"scaled": True, "uniform": False}.get(value, value)


def _defect(w: _Where, k: int, t: dict[str, Any], r: float, rr: float, base: Path):
    entry = f"defect[{k}]"
    kind = t.get("type")
    if kind not in _KEYS:
        raise w.error(
            f"{entry}.type", f"got {kind!r}, expected one of {', '.join(map(repr, _KEYS))}"
        )
    w.keys(entry, t, _KEYS[kind])
    radii = {"wheel_radius": r, "rail_radius": rr}
    angle = w.number(entry, t, "angle", default=math.nan) if "angle" in t else None
    try:
        if kind in _ANALYTIC:
            law = _lateral(w.choice(entry, t, "lateral", ("scaled", "ground", "uniform"), "scaled"))
            kw = {n: w.number(entry, t, n) for n in ("length", "depth") if n in t}
            if kind != "fresh" and "depth" not in kw:
                raise w.error(entry, "missing 'depth'")
            if kind == "cosine" and "length" not in kw:
                raise w.error(entry, "missing 'length'")
            flat = _ANALYTIC[kind](**kw, **radii, lateral=law)
        elif kind == "perimeter":
            law = _lateral(w.choice(entry, t, "lateral", ("uniform", "ground"), "uniform"))
            arrays = []
            for n in ("xi", "z"):
                v = t.get(n)
                if not isinstance(v, list) or not all(
                    isinstance(x, int | float) and not isinstance(x, bool) for x in v
                ):
                    raise w.error(f"{entry}.{n}", f"got {v!r}, expected a list of numbers (m)")
                arrays.append(np.array(v, dtype=np.float64))
            flat = geometry.SampledPerimeter(*arrays, **radii, lateral=law)
        else:
            from .wheel_scan import read_slices_centred

            path = w.file(entry, t, base)
            opts: dict[str, Any] = {
                "z_positive": w.choice(entry, t, "z_positive", ("outward", "inward"), "outward"),
                "y_contact": w.number(entry, t, "y_contact", default=0.0),
            }
            if "theta_centre" in t:
                opts["theta_centre"] = w.number(entry, t, "theta_centre")
            scan, centre = read_slices_centred(path, **radii, **opts)
            if angle is None:  # the slices' own angle of the defect centre
                angle = opts.get("theta_centre", centre)
            flat = _at_wheel_angles(scan)
    except (ValueError, OSError) as e:
        if isinstance(e, ValueError) and str(e).startswith(w.source):
            raise
        raise w.error(entry, str(e)) from None
    if angle is None:
        raise w.error(entry, "missing 'angle' (rad, where the defect's centre is on the wheel)")
    return flat, angle


def _at_wheel_angles(surface: geometry.SampledSurface) -> geometry.SampledSurface:
    """A surface's arc coordinate turned about its centre: slices give ``xi = R (theta -
    theta_c)``, a wheel's defect has the material of its ``xi`` at wheel angle ``theta_k - xi /
    R``; the same turn takes a defect back to its slices."""
    return geometry.SampledSurface(
        -surface.xi[::-1],
        surface.eta,
        surface.removal[::-1],
        wheel_radius=surface.wheel_radius,
        rail_radius=surface.rail_radius,
    )


def _roundness(w: _Where, k: int, t: dict[str, Any], base: Path) -> MeasuredRoundness:
    entry = f"roundness[{k}]"
    w.keys(entry, t, {"file", "angles", "radius_deviation", "angle_unit", "deviation_unit"})
    a_unit = _ANGLE_UNITS[w.choice(entry, t, "angle_unit", tuple(_ANGLE_UNITS), "rad")]
    d_unit = _DEVIATION_UNITS[w.choice(entry, t, "deviation_unit", tuple(_DEVIATION_UNITS), "m")]
    if ("file" in t) == ("angles" in t or "radius_deviation" in t):
        raise w.error(entry, "give either file or angles and radius_deviation")
    if "file" in t:
        path = w.file(entry, t, base)
        rows = []
        with open(path, encoding="utf-8") as fh:
            for n, line in enumerate(fh, 1):
                text = line.split("#", 1)[0].replace(",", " ").split()
                if not text:
                    continue
                try:
                    if len(text) != 2:
                        raise ValueError
                    rows.append((float(text[0]), float(text[1])))
                except ValueError:
                    if not rows and not any(c.isdigit() for c in line.split("#", 1)[0]):
                        continue  # a header line of column names
                    raise w.error(
                        f"{entry}.file",
                        f"{path.name} line {n}: got {line.strip()!r}, expected two numbers "
                        "(angle, radius deviation)",
                    ) from None
        if not rows:
            raise w.error(f"{entry}.file", f"{path.name} holds no rows")
        angles, dev = np.array(rows).T
    else:
        for n in ("angles", "radius_deviation"):
            v = t.get(n)
            if not isinstance(v, list):
                raise w.error(f"{entry}.{n}", f"got {v!r}, expected a list of numbers")
        angles, dev = t["angles"], t["radius_deviation"]
    try:
        return MeasuredRoundness(
            np.asarray(angles, float) * a_unit, np.asarray(dev, float) * d_unit
        )
    except (ValueError, TypeError) as e:
        raise w.error(entry, str(e)) from None


def wheel_from_toml_string(
    text: str, source: str = "<string>", base: str | os.PathLike[str] = "."
) -> WheelSurface:
    """The wheel of a TOML text (the module doc's layout); files named in it are relative to
    ``base``; errors name ``source``."""
    w = _Where(source)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise w.error("", f"not valid TOML: {e}") from None
    w.keys("", doc, _TOP)
    r = w.number("", doc, "wheel_radius", default=0.5)
    rr = w.number("", doc, "rail_radius", default=0.3)
    base_p = Path(base)
    defects = [_defect(w, k, t, r, rr, base_p) for k, t in enumerate(w.tables(doc, "defect"))]
    oor: list[Polygon | MeasuredRoundness] = []
    for k, t in enumerate(w.tables(doc, "polygon")):
        entry = f"polygon[{k}]"
        w.keys(entry, t, {"order", "amplitude", "phase"})
        order = t.get("order")
        try:
            oor.append(
                Polygon(order, w.number(entry, t, "amplitude"), w.number(entry, t, "phase", 0.0))
            )
        except ValueError as e:
            raise w.error(entry, str(e)) from None
    oor += [_roundness(w, k, t, base_p) for k, t in enumerate(w.tables(doc, "roundness"))]
    if not defects and not oor:
        raise w.error("", "no [[defect]], [[polygon]] or [[roundness]]: the wheel is round")
    try:
        return WheelSurface(r, rr, defects, oor)
    except ValueError as e:
        raise w.error("", str(e)) from None


def read_wheel(path: str | os.PathLike[str]) -> WheelSurface:
    """The wheel of the TOML file ``path`` (the module doc's layout); the files it names are
    relative to its directory."""
    p = Path(path)
    with open(p, encoding="utf-8") as fh:
        text = fh.read()
    return wheel_from_toml_string(text, source=str(p), base=p.parent)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, int):
        return str(v)
    if isinstance(v, list | tuple | np.ndarray):
        return "[" + ", ".join(_value(x) for x in np.asarray(v).tolist()) + "]"
    return repr(float(v))


def _law(lateral: bool | str) -> str:
    return {True: "scaled", False: "uniform"}.get(lateral, lateral)  # type: ignore[arg-type]


def write_wheel(wheel: WheelSurface, path: str | os.PathLike[str]) -> list[Path]:
    """Writes ``wheel`` as the TOML file ``path``: analytic defects, sampled perimeters,
    polygons and roundness inline, every sampled-surface defect as slices beside it
    (``<stem>_defect<k>.slcw`` and its folder of slice files). ``read_wheel(path)`` gives the
    same wheel (the slices to their text files' 1e-12 mm). Returns the files written, the TOML
    last; each is written atomically."""
    from .wheel_scan import write_slices

    if not isinstance(wheel, WheelSurface):
        raise ValueError(f"invalid wheel: got {type(wheel).__name__}, expected a WheelSurface")
    for k, (flat, _) in enumerate(wheel.defects):
        if getattr(flat, "profiles", None) is not None:
            raise ValueError(
                f"invalid wheel: defects[{k}] is a flat on real profiles, which a wheel file "
                "does not hold (its defects are on the crowned rail of the wheel's rail_radius)"
            )
    p = Path(path)
    lines = [
        "# a whole wheel: SI units (m, rad); read by wheelflat_rs.wheel_file.read_wheel",
        f"wheel_radius = {_value(wheel.wheel_radius)}",
        f"rail_radius = {_value(wheel.rail_radius)}",
    ]
    written: list[Path] = []
    for k, (flat, angle) in enumerate(wheel.defects):
        lines += ["", "[[defect]]"]
        prm = flat.params()
        if isinstance(flat, geometry.SampledSurface):
            name = f"{p.stem}_defect{k}.slcw"
            written += write_slices(_at_wheel_angles(flat), p.parent / name, theta_centre=angle)
            lines += ['type = "slices"', f'file = "{name}"', f"theta_centre = {_value(angle)}"]
        elif isinstance(flat, geometry.SampledPerimeter):
            lines += ['type = "perimeter"', f"xi = {_value(prm['xi'])}", f"z = {_value(prm['z'])}"]
            lines.append(f'lateral = "{_law(prm["lateral"])}"')
        else:
            lines.append(f'type = "{prm["kind"]}"')
            lines.append(f"depth = {_value(prm['depth'])}")
            if prm["kind"] != "fresh":
                lines.append(f"length = {_value(prm['length'])}")
            lines.append(f'lateral = "{_law(prm["lateral"])}"')
        lines.append(f"angle = {_value(angle)}")
    for item in wheel.out_of_round:
        if isinstance(item, Polygon):
            lines += ["", "[[polygon]]", f"order = {item.order}"]
            lines += [f"amplitude = {_value(item.amplitude)}", f"phase = {_value(item.phase)}"]
        else:
            lines += ["", "[[roundness]]", f"angles = {_value(item.angles)}"]
            lines.append(f"radius_deviation = {_value(item.radius_deviation)}")
    with atomic_open(p, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines) + "\n")
    written.append(p)
    return written
