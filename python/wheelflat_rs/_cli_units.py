"""The command line's values: numbers with units, lists and ranges, errors in the options' terms.

Private to :mod:`wheelflat_rs.cli` (which re-exports ``CliError``, ``parse_quantity``,
``parse_values`` and ``in_cli_units``): an option's value is read in the unit its help names
unless it carries one (``"13.9 m/s"``), and a library error about a value an option set (SI,
the library's parameter names) is told back in the option's unit and name.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Sequence

_UNITS: dict[str, dict[str, float]] = {
    "length": {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "cm": 1e-2},
    "speed": {"km/h": 1 / 3.6, "kmh": 1 / 3.6, "kph": 1 / 3.6, "m/s": 1.0},
    "force": {"N": 1.0, "kN": 1e3, "MN": 1e6},
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6},
}
_NAMES = {"length": "a length", "speed": "a speed", "force": "a force", "time": "a time"}
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


class CliError(ValueError):
    """A bad command-line value (reported as one line, exit status 2)."""


def parse_quantity(text: str, dim: str, default_unit: str, option: str) -> float:
    """``"50"`` (in ``default_unit``), or ``"50 mm"`` / ``"0.05m"``: the value in SI units."""
    m = re.fullmatch(rf"\s*({_NUM})\s*([^\s\d].*?)?\s*", str(text))
    if not m:
        raise CliError(
            f"invalid {option}: got {text!r}, expected a number (in {default_unit}) "
            f"optionally followed by a unit ({', '.join(_UNITS[dim])})"
        )
    unit = m.group(2) or default_unit
    units = _UNITS[dim]
    factor = units.get(unit)
    if factor is None:
        low = {k.lower(): v for k, v in units.items()}
        factor = low.get(unit.lower())
    if factor is None:
        raise CliError(
            f"invalid {option}: got {text!r}: {unit!r} is not a unit of {_NAMES[dim]} "
            f"(use {', '.join(units)})"
        )
    v = float(m.group(1)) * factor
    if not math.isfinite(v):
        raise CliError(f"invalid {option}: got {text!r}, expected a finite number")
    return v


def parse_values(text: str, dim: str, default_unit: str, option: str) -> list[float]:
    """A comma list (``"40,50,70"``) or an inclusive range ``START:STOP:STEP``, all in
    ``default_unit`` unless a unit follows (``"10:200:5 km/h"``); values in SI units."""
    text = str(text).strip()
    unit = ""
    # a unit after the last number ("10:200:5 km/h"); not the exponent of "1e9"
    m = re.fullmatch(rf"(.*?{_NUM})\s*(?![eE][-+]?\d)([^\s\d,:.+-][^,:]*)", text)
    if m:
        text, unit = m.group(1), m.group(2)

    def q(x: str) -> float:
        return parse_quantity(f"{x} {unit}" if unit else x, dim, default_unit, option)

    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise CliError(f"invalid {option}: got {text!r}, expected START:STOP:STEP")
        a, b, step = (q(p) for p in parts)
        if step <= 0 or b < a:
            raise CliError(f"invalid {option}: got {text!r}, expected START <= STOP and STEP > 0")
        n = int(math.floor((b - a) / step + 1e-9)) + 1
        if n > 100000:
            raise CliError(f"invalid {option}: got {text!r}, which gives {n} values (too many)")
        return [float(f"{a + i * step:.12g}") for i in range(n)]
    vals = [q(p) for p in text.split(",") if p.strip()]
    if not vals:
        raise CliError(f"invalid {option}: got {text!r}, expected at least one value")
    return vals


# The library's parameters that options set in other units: (option, dimension, unit, dest).
_OPTION_OF = {
    "speed": ("--speed", "speed", "km/h", "speed"),
    "length": ("--flat-length", "length", "mm", "flat_length"),
    "depth": ("--flat-depth", "length", "mm", "flat_depth"),
    "wheel_radius": ("--wheel-radius", "length", "mm", "wheel_radius"),
    "rail_radius": ("--rail-radius", "length", "mm", "rail_radius"),
    "time_before": ("--time-before", "time", "ms", "time_before"),
    "time_after": ("--time-after", "time", "ms", "time_after"),
    "output_step": ("--output-step", "time", "ms", "output_step"),
}
# ... and those it names as they are
_PLAIN_OPTION_OF = {
    "grid": "--grid",
    "tol": "--tol",
    "positions": "--positions",
    "speeds_kmh": "--speeds",
    "jobs": "--jobs",
}
_SI_UNIT = {"speed": "m/s", "length": "m", "time": "s"}
_INVALID = re.compile(rf"invalid ([\w.]+): got ({_NUM}), expected (.+)")
_DEFAULT_RADII = {"wheel_radius": "500", "rail_radius": "300"}  # mm


def _si_to(text: str, dim: str, unit: str) -> str:
    """``text`` with its quantities in SI units of ``dim`` given in ``unit`` instead."""
    factor = _UNITS[dim][unit]
    si = re.escape(_SI_UNIT[dim])

    def num(x: str) -> str:
        return f"{float(x) / factor:.6g}"

    text = re.sub(
        rf"([(\[])\s*({_NUM})\s*,\s*({_NUM})\s*([)\]])\s*{si}(?![\w/])",
        lambda m: f"{m[1]}{num(m[2])}, {num(m[3])}{m[4]} {unit}",
        text,
    )
    text = re.sub(rf"(?<![\w.])({_NUM})\s*{si}(?![\w/])", lambda m: f"{num(m[1])} {unit}", text)
    if dim == "length":  # lengths the geometry gives without their unit
        text = re.sub(
            rf"(^|\b(?:diameter|length|depth) )({_NUM})(?![\w.]|\s*(?:{si}|{unit})\b)",
            lambda m: f"{m[1]}{num(m[2])} {unit}",
            text,
        )
    return text


def in_cli_units(message: str, args: argparse.Namespace) -> str:
    """A library error about a value the options set, told in the options' units and names:
    ``invalid speed: got 277.8, expected a speed in (0, 200] m/s`` for ``--speed 1000`` becomes
    ``--speed 1000 km/h is out of range: expected a speed in (0, 720] km/h``."""
    plain = re.fullmatch(r"invalid (\w+): (.+)", message)
    if plain and plain[1] in _PLAIN_OPTION_OF:
        return f"invalid {_PLAIN_OPTION_OF[plain[1]]}: {plain[2]}"
    m = _INVALID.fullmatch(message)
    if m is None:
        return message
    name, got, rest = m[1], m[2], m[3]
    if name not in _OPTION_OF:
        return message
    option, dim, unit, dest = _OPTION_OF[name]
    for other, (opt, *_rest) in _OPTION_OF.items():
        if "_" in other:  # names that are no plain words
            rest = re.sub(rf"\b{other}\b", opt, rest)
    rest = _si_to(rest, dim, unit)
    value = f"{float(got) / _UNITS[dim][unit]:.6g} {unit}"
    if dest == "speed" and getattr(args, "speeds", None) is not None:
        option, typed = "--speeds", None  # one of the list's speeds
    else:
        typed = getattr(args, dest, None)
    if typed is None and option == "--speeds":
        return f"--speeds: {value} is out of range: expected {rest}"
    if typed is None:
        # the flat options given (the radii only when not the defaults)
        given = [
            f"{opt} {_as_typed(getattr(args, d), u)}"
            for opt, _dim, u, d in _OPTION_OF.values()
            if (d.startswith("flat_") and getattr(args, d, None) is not None)
            or (d in _DEFAULT_RADII and getattr(args, d, None) not in (None, _DEFAULT_RADII[d]))
        ]
        origin = f"from {', '.join(given)}" if given else "the default"
        return f"the {dest.replace('_', ' ')} {value} ({origin}) is out of range: expected {rest}"
    return f"{option} {_as_typed(typed, unit)} is out of range: expected {rest}"


def _as_typed(text: str, unit: str) -> str:
    """An option's value as typed, with the option's unit when it was typed without one."""
    text = str(text).strip()
    return f"{text} {unit}" if re.fullmatch(_NUM, text) else text


def _positive(values: Sequence[float], option: str, unit: str, factor: float) -> None:
    for v in values:
        if not v > 0:
            raise CliError(f"invalid {option}: got {v / factor:g} {unit}, expected values > 0")
