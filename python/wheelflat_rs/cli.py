"""The ``wheelflat`` command line.

``wheelflat reproduce`` runs the paper's study end to end (:mod:`wheelflat_rs.reproduce`);
``wheelflat table``, ``simulate`` and ``sweep`` expose the building blocks; ``wheelflat params``
writes the built-in track case files. Values on the command line are in the unit named in each
option's help (mm, kN, km/h, ms) and may also carry an explicit unit (``--speed "13.9 m/s"``,
``--flat-length "0.05 m"``); inside the code everything is SI. Bad input gives one line on stderr
and exit status 2 (1 for a failed computation), never a traceback.
"""

from __future__ import annotations

import argparse
import difflib
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path
from typing import Any, NoReturn

__all__ = ["main", "build_parser", "parse_quantity", "parse_values"]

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


# ---------------------------------------------------------------------------------------------
# Parser


class _Parser(argparse.ArgumentParser):
    def __init__(self, *a: Any, **kw: Any) -> None:
        # no abbreviations: "--spee" is not "--speed", and a new option never changes what an
        # abbreviation meant
        kw.setdefault("allow_abbrev", False)
        super().__init__(*a, **kw)
        # values such as "-60:60:1" (mm) are values, not options
        self._negative_number_matcher = re.compile(r"^-\d|^-\.\d")

    def error(self, message: str) -> NoReturn:  # one line, no usage block
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")

    def check_unknown(self, argv: Sequence[str]) -> None:
        """Reports the first option of ``argv`` this parser does not know, before argparse
        would report anything else about the command line (such as a required option missing
        because its name was mistyped)."""
        known = self._option_string_actions
        for tok in argv:
            if tok == "--":
                return
            if tok == "-" or not tok.startswith("-") or self._negative_number_matcher.match(tok):
                continue
            name = tok.split("=", 1)[0]
            if name not in known:
                close = difflib.get_close_matches(name, list(known), n=1)
                hint = f" (did you mean {close[0]}?)" if close else ""
                self.error(f"unrecognized argument: {name}{hint}")


class _Fmt(argparse.RawDescriptionHelpFormatter):
    """Shows an option's default unless it has none or its help already states it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        d = action.default
        if (
            "default" in text
            or d is None
            or isinstance(d, bool)
            or d is argparse.SUPPRESS
            or not action.option_strings
        ):
            return text
        return text + " (default: %(default)s)"


def _add_case(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--case",
        default="case-a",
        metavar="CASE",
        help="track: 'case-a' (stiff, wooden sleepers), 'case-b' (soft, concrete sleepers) or a "
        "TOML case file laid out like 'wheelflat params case-a' writes (SI units inside)",
    )


def _add_flat(p: argparse.ArgumentParser, allow_none: bool = True) -> None:
    kinds = ["fresh", "rounded", "intermediate", "cosine"] + (["none"] if allow_none else [])
    p.add_argument(
        "--flat",
        default="fresh",
        choices=kinds,
        help="flat shape: fresh (eqs. 5-6), rounded (eq. 7), intermediate (their mean), cosine "
        "(1 - cos flat of the given depth)" + (", none (a perfect wheel)" if allow_none else ""),
    )
    p.add_argument(
        "--flat-length",
        default=None,
        metavar="MM",
        help="flat length in mm: Lo of a fresh flat (default 50 mm when no depth is given), L of "
        "a rounded/intermediate/cosine flat (default 4 sqrt(R d), cosine: pi sqrt(2 R d))",
    )
    p.add_argument(
        "--flat-depth",
        default=None,
        metavar="MM",
        help="flat depth d in mm (default: that of the 50 mm fresh flat, 0.625 mm on R = 500 mm)",
    )
    p.add_argument(
        "--wheel-radius",
        default=_DEFAULT_RADII["wheel_radius"],
        metavar="MM",
        help="nominal wheel rolling radius R in mm",
    )
    p.add_argument(
        "--rail-radius",
        default=_DEFAULT_RADII["rail_radius"],
        metavar="MM",
        help="transverse radius of the rail head in mm (the contact's lateral curvature)",
    )


# Defaults of the table grid options (also the table a simulation builds when given none).
_TABLE_DEFAULTS = {"positions": "-60:60:1", "forces": None, "grid": "50x50", "tol": 1e-8}
#: Where ``wheelflat reproduce`` keeps its contact tables by default (``--out``'s ``tables/``).
REPRODUCE_TABLES = Path("wheelflat-out") / "tables"


def _add_table_grid(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--positions",
        default=_TABLE_DEFAULTS["positions"],
        metavar="MM",
        help="flat positions s in mm (flat centre relative to the nominal contact point): "
        "START:STOP:STEP (inclusive) or a comma list",
    )
    p.add_argument(
        "--forces",
        default=_TABLE_DEFAULTS["forces"],
        metavar="KN",
        help="normal forces in kN: START:STOP:STEP or a comma list (default: 20 forces "
        "geometrically spaced from 10 to 250 kN)",
    )
    p.add_argument(
        "--grid",
        default=_TABLE_DEFAULTS["grid"],
        metavar="NXxNY",
        help="elements of the potential contact area along x (rolling) and y (lateral), fitted "
        "to the contact area of every solve",
    )
    p.add_argument(
        "--tol",
        type=float,
        default=_TABLE_DEFAULTS["tol"],
        help="relative tolerance of each normal contact solve",
    )


def _add_sim(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--contact",
        default="hertz",
        help="wheel-rail contact: hertz (eq. 1), table (the paper's non-Hertzian table and its "
        "eq. 10 fit) or kalker (in-loop Kalker solve, where the build supports it)"
        + "; sweep: a comma list",
    )
    p.add_argument(
        "--table",
        default=None,
        metavar="FILE.npz",
        help="contact table for --contact table (written by 'wheelflat table'); default: the "
        "table of the flat with the 'wheelflat table' defaults (those of 'wheelflat reproduce'), "
        "from --cache-dir or the tables of 'wheelflat reproduce' when they hold it, else computed",
    )
    p.add_argument(
        "--cache-dir",
        default=None,
        metavar="DIR",
        help="contact tables for --contact table without --table: looked up here, then in "
        f"{REPRODUCE_TABLES} (where 'wheelflat reproduce' keeps them), by the same content "
        "hash as 'wheelflat reproduce --cache-dir DIR'; a table computed is kept here "
        "(default: computed when not found, and not kept)",
    )
    p.add_argument(
        "--table-method",
        default="fit",
        choices=["fit", "interpolate"],
        help="use the table through its eq. 10 power-law fit (the paper's method; ln K and a "
        "interpolated between positions) or by direct interpolation of the tabulated approaches",
    )
    p.add_argument(
        "--integrator",
        default="rk45",
        choices=["rk45", "rk4"],
        help="adaptive Dormand-Prince RK45 or fixed-step RK4 (step 0.5 / highest mode in rad/s)",
    )
    p.add_argument(
        "--time-before",
        default="2",
        metavar="MS",
        help="simulated time in ms before the flat reaches the contact",
    )
    p.add_argument(
        "--time-after",
        default="25",
        metavar="MS",
        help="simulated time in ms after the flat has passed the contact",
    )
    p.add_argument(
        "--output-step", default="0.01", metavar="MS", help="output sample interval in ms"
    )


def _add_reproduce(sub: Any) -> None:
    """The ``reproduce`` subcommand: the paper's study end to end."""
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's Sections 5 and 6: figures, data and a report",
        description="Compute the contact tables (cached), run every simulation and write Figs. "
        "2, 5, 6, 7, the fitted a(s) and K(s), Figs. 8 to 11, the CSV data behind each, "
        "summary.json and report.md into --out. The directory is written under a temporary name "
        "and renamed when complete; an existing directory is replaced only if an earlier "
        "'wheelflat reproduce' wrote it.",
        formatter_class=_Fmt,
    )
    p.add_argument("--out", default="wheelflat-out", metavar="DIR", help="output directory")
    p.add_argument(
        "--quick",
        action="store_true",
        help="coarser run (speed step 10 km/h instead of 5 km/h, 61 x 10 instead of 121 x 20 "
        "table points), under a minute",
    )
    p.add_argument(
        "--with-kalker",
        dest="with_kalker",
        action="store_true",
        default=None,
        help="add the in-loop Kalker contact as a third curve in Figs. 9 and 10, at every "
        "10 km/h, every 40 km/h with --quick (default: on when this build has it)",
    )
    p.add_argument(
        "--no-kalker", dest="with_kalker", action="store_false", help="leave the Kalker curve out"
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        metavar="N",
        help="parallel simulations and contact-solve threads (default: number of CPUs)",
    )
    p.add_argument(
        "--cache-dir",
        default=None,
        metavar="DIR",
        help="directory of cached contact tables, shared between runs (default: the tables/ "
        "folder of the previous output in --out)",
    )
    p.add_argument(
        "--speeds",
        default=None,
        metavar="KMH",
        help="override the speeds of Figs. 9 and 10 in km/h (START:STOP:STEP or a comma list)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress messages or bars on stderr")
    p.set_defaults(func=cmd_reproduce)


def _add_table(sub: Any) -> None:
    """The ``table`` subcommand: one non-Hertzian contact table."""
    p = sub.add_parser(
        "table",
        help="compute a non-Hertzian contact table (approach vs force and flat position)",
        description="Solve Kalker's normal contact problem for every (position, force) pair, fit "
        "eq. 10 per position, and write the table (.npz), optionally as CSV and a plot.",
        formatter_class=_Fmt,
    )
    _add_flat(p, allow_none=False)
    _add_table_grid(p)
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE.npz",
        help="table file to write; its name must end in .npz (a NumPy archive: use --csv for CSV)",
    )
    p.add_argument(
        "--csv",
        default=None,
        metavar="FILE.csv",
        help="also write the table as CSV (s in mm, force in kN, approach in um, fit a and K)",
    )
    p.add_argument(
        "--plot", default=None, metavar="FILE.png", help="also plot approach vs force and position"
    )
    p.set_defaults(func=cmd_table)


def _add_simulate(sub: Any) -> None:
    """The ``simulate`` subcommand: one run through a flat."""
    p = sub.add_parser(
        "simulate",
        help="one run of the vehicle-track model through a flat",
        description="Run the coupled vehicle-track model from static equilibrium through the "
        "flat and write the contact force history (CSV or NPZ); prints the peak force.",
        formatter_class=_Fmt,
    )
    _add_case(p)
    _add_flat(p)
    p.add_argument(
        "--speed", required=True, metavar="KMH", help="vehicle speed in km/h (must be > 0)"
    )
    _add_sim(p)
    p.add_argument(
        "--out",
        default=None,
        metavar="FILE",
        help="write the history: .csv (time in s, forces in kN, displacements in mm) or .npz (SI)",
    )
    p.add_argument("--plot", default=None, metavar="FILE.png", help="plot the contact force")
    p.set_defaults(func=cmd_simulate)


def _add_study_options(p: argparse.ArgumentParser) -> None:
    """The options of ``sweep --study``."""
    p.add_argument(
        "--study",
        default=None,
        metavar="FILE.toml",
        help="run the study described in this TOML file instead (see docs/distributed.md)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDR",
        help="with --study: 'threads' (default), 'processes' or a Dask scheduler address "
        "such as tcp://host:8786",
    )
    p.add_argument(
        "--csv",
        default=None,
        metavar="FILE.csv",
        help="with --study: also write all result rows as CSV (the outputs in the units of the "
        "speed sweep's CSV: peak_force_kN, peak_time_s, lost_contact_ms, ...)",
    )
    p.add_argument(
        "--allow-code",
        action="store_true",
        help="with --study: let the study's flat.type = 'module:Class' and table.builder = "
        "'module:function' name code outside wheelflat_rs. This is code execution: the named "
        "module is imported and the object called with the study's arguments (here and on every "
        "worker), so use it only for a study file you trust. Without it such a study is refused",
    )


def _add_sweep(sub: Any) -> None:
    """The ``sweep`` subcommand: a speed sweep, or a study file."""
    p = sub.add_parser(
        "sweep",
        help="peak contact force over speeds (or a study file, locally or on Dask)",
        description="Either a speed sweep of one track and flat (--speeds) written as CSV, or a "
        "parameter study described by a TOML file (--study), run on threads, processes or a "
        "Dask cluster (--scheduler) into a resumable Parquet store (--out DIR).",
        formatter_class=_Fmt,
    )
    _add_case(p)
    _add_flat(p)
    p.add_argument(
        "--speeds",
        default="10:200:10",
        metavar="KMH",
        help="speeds in km/h: START:STOP:STEP (inclusive) or a comma list",
    )
    _add_sim(p)
    p.add_argument(
        "--jobs", type=int, default=None, metavar="N", help="parallel runs (default: CPUs)"
    )
    p.add_argument(
        "--out",
        default=None,
        metavar="PATH",
        help="speed sweep: CSV file of the rows, units in the column names as in the "
        "'simulate' history (peak_force_kN, peak_time_s, lost_contact_ms, speed_kmh); with "
        "--study: directory of the resumable Parquet store (SI, the API's column names)",
    )
    _add_study_options(p)
    p.add_argument("--plot", default=None, metavar="FILE.png", help="plot peak force vs speed")
    p.set_defaults(func=cmd_sweep)


def _add_params(sub: Any) -> None:
    """The ``params`` subcommand: a built-in track case file."""
    p = sub.add_parser(
        "params",
        help="write a built-in track case file (TOML) to stdout, as a template to edit",
        description="Write the built-in TOML case file to stdout, e.g. 'wheelflat params case-a "
        "> mytrack.toml', then edit it and pass it with --case mytrack.toml. The values are "
        "reconstructions (the paper's Table 1 is lost); SI units.",
        formatter_class=_Fmt,
    )
    p.add_argument("which", choices=["case-a", "case-b"], help="which case file")
    p.set_defaults(func=cmd_params)


def build_parser() -> argparse.ArgumentParser:
    """The ``wheelflat`` argument parser (every option documented with its unit)."""
    top = _Parser(
        prog="wheelflat",
        description="Wheel-flat impact forces with Hertzian and non-Hertzian (Kalker) contact "
        "(Baeza et al., Nonlinear Dynamics 45, 2006). Start with 'wheelflat reproduce'.",
        formatter_class=_Fmt,
    )
    from . import __version__

    top.add_argument("--version", action="version", version=f"wheelflat_rs {__version__}")
    sub = top.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _add_reproduce(sub)
    _add_table(sub)
    _add_simulate(sub)
    _add_sweep(sub)
    _add_params(sub)
    return top


# ---------------------------------------------------------------------------------------------
# Building objects from the options


def _mm(args, name: str, option: str) -> float | None:
    v = getattr(args, name)
    if v is None:
        return None
    x = parse_quantity(v, "length", "mm", option)
    if not x > 0:
        raise CliError(f"invalid {option}: got {_as_typed(v, 'mm')}, expected a length > 0")
    return x


def make_flat(args) -> Any:
    """The flat described by the --flat* options (None for 'none')."""
    from . import geometry

    kind = args.flat
    if kind == "none":
        return None
    length = _mm(args, "flat_length", "--flat-length")
    depth = _mm(args, "flat_depth", "--flat-depth")
    r = _mm(args, "wheel_radius", "--wheel-radius")
    rr = _mm(args, "rail_radius", "--rail-radius")
    if kind == "fresh":
        if length is None and depth is None:
            length = 0.05
        return geometry.FreshFlat(length=length, depth=depth, wheel_radius=r, rail_radius=rr)
    if depth is None:
        depth = geometry.fresh_flat_depth(0.05, r)
    if kind == "cosine":
        if length is None:
            length = math.pi * math.sqrt(2 * r * depth)
        return geometry.CosineFlat(depth, length, wheel_radius=r, rail_radius=rr)
    cls = geometry.RoundedFlat if kind == "rounded" else geometry.IntermediateFlat
    return cls(depth, length, wheel_radius=r, rail_radius=rr)


def make_track(case: str) -> Any:
    """A track from 'case-a', 'case-b' or a TOML case file."""
    from .dynamics import Track

    if case in ("case-a", "case_a", "a", "A"):
        return Track.case_a()
    if case in ("case-b", "case_b", "b", "B"):
        return Track.case_b()
    p = Path(case)
    if not p.is_file():
        raise CliError(
            f"invalid --case: got {case!r}, expected 'case-a', 'case-b' or an existing TOML file"
        )
    try:
        return Track.from_toml(p)
    except ValueError as e:
        msg = str(e)
        if "expected a number" in msg and "got '" in msg:
            msg += " (case files take plain numbers in SI units: m, kg, N, Pa, s)"
        if not msg.startswith(str(p)):
            msg = f"{p}: {msg}"  # which file, as for an unknown key
        raise CliError(msg) from None


def _grid(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX,]\s*(\d+)\s*", text)
    if not m:
        raise CliError(f"invalid --grid: got {text!r}, expected NXxNY such as 50x50")
    return int(m.group(1)), int(m.group(2))


def _forces(text: str | None) -> list[float]:
    import numpy as np

    if text is None:
        return list(np.geomspace(10e3, 250e3, 20))
    f = parse_values(text, "force", "kN", "--forces")
    _positive(f, "--forces", "kN", 1e3)
    _increasing(f, text, "--forces", "forces")
    return f


def _positions(text: str) -> list[float]:
    p = parse_values(text, "length", "mm", "--positions")
    _increasing(p, text, "--positions", "positions")
    return p


def _increasing(values: Sequence[float], text: str, option: str, what: str) -> None:
    if any(b <= a for a, b in zip(values, values[1:], strict=False)):
        raise CliError(f"invalid {option}: got {text!r}, expected strictly increasing {what}")


def _load_or_build_table(flat, args) -> Any:
    from .tables import ContactTable

    if args.table is not None:
        if not Path(args.table).is_file():
            raise CliError(f"invalid --table: {args.table!r} is not a file")
        return ContactTable.load(args.table, flat=flat)
    if flat is None:
        raise CliError("invalid --contact table: a table needs a flat (not --flat none)")
    return _default_table(flat, args.cache_dir)


def _default_table_spec() -> dict[str, Any]:
    """The default table: that of a full ``wheelflat reproduce`` run (121 positions from -60 to
    60 mm, 20 forces from 10 to 250 kN, a 50 x 50 grid), which the 'wheelflat table' defaults
    also describe."""
    from .reproduce import ReproduceConfig

    res = ReproduceConfig().resolved()
    return {"positions": res["positions"], "forces": res["forces"], "grid": res["grid"]}


def _default_table(flat, cache_dir: str | None) -> Any:
    """The default contact table of ``flat``: read from ``cache_dir`` or the tables of
    ``wheelflat reproduce`` (by the same content hash), else computed (and kept in
    ``cache_dir``). Says which on stderr."""
    from .reproduce import _mat, get_table, table_key

    spec = _default_table_spec()
    size = f"{len(spec['positions'])} x {len(spec['forces'])}"
    lookup = [
        d for d in ([Path(cache_dir)] if cache_dir else []) + [REPRODUCE_TABLES] if d.is_dir()
    ]
    key = table_key(flat, spec["positions"], spec["forces"], spec["grid"], _mat(), 1e-8)
    name = f"{flat.kind}-{key}.npz"
    if not any((d / name).is_file() for d in lookup):
        keep = f"it is kept in {cache_dir}" if cache_dir else "--cache-dir DIR keeps it"
        _say(f"computing the contact table for this flat ({size} solves; {keep}) ...")
    found: list[Path] = []
    table, name, reused = get_table(
        flat,
        spec["positions"],
        spec["forces"],
        spec["grid"],
        cache_dirs=lookup,
        store_dir=None,
        fill_dirs=[Path(cache_dir)] if cache_dir else [],
        log=_say,
        on_reuse=found.append,
        progress=None,
    )
    if reused:
        _say(f"contact table {found[0]} ({size} positions x forces, cached)")
    elif cache_dir:
        _say(f"contact table kept as {Path(cache_dir) / name}")
    return table


def _table_kwargs(flat, args) -> dict[str, Any]:
    return {"table": _load_or_build_table(flat, args), "table_method": args.table_method}


def _say(msg: str) -> None:
    sys.stderr.write(f"wheelflat: {msg}\n")
    sys.stderr.flush()


def _writable_file(path: str, option: str) -> Path:
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise CliError(f"invalid {option}: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise CliError(f"invalid {option}: cannot write to directory {str(parent)!r}")
    if p.is_dir():
        raise CliError(f"invalid {option}: {path!r} is a directory, expected a file name")
    from ._files import check_target

    try:
        check_target(p)  # a FIFO, socket or device is never replaced by an output file
    except OSError as e:
        raise CliError(f"invalid {option}: {e}") from None
    return p


def _sim_kwargs(args) -> dict[str, Any]:
    kw: dict[str, Any] = {"integrator": args.integrator}
    for name, opt in (
        ("time_before", "--time-before"),
        ("time_after", "--time-after"),
        ("output_step", "--output-step"),
    ):
        v = parse_quantity(getattr(args, name), "time", "ms", opt)
        if v < 0 or (name == "output_step" and v == 0):
            bound = "> 0" if name == "output_step" else ">= 0"
            got = _as_typed(getattr(args, name), "ms")
            raise CliError(f"invalid {opt}: got {got}, expected a time {bound}")
        kw[name] = v
    return kw


def _contacts(text: str, allow_many: bool) -> list[str]:
    items = [c.strip() for c in text.split(",") if c.strip()]
    for c in items:
        if c not in ("hertz", "table", "kalker"):
            raise CliError(f"invalid --contact: got {c!r}, expected hertz, table or kalker")
    if not items or (len(items) > 1 and not allow_many):
        raise CliError(f"invalid --contact: got {text!r}, expected one of hertz, table, kalker")
    return items


# ---------------------------------------------------------------------------------------------
# Commands


def cmd_reproduce(args) -> int:
    from .reproduce import ReproduceConfig, reproduce

    if args.jobs is not None and args.jobs < 1:
        raise CliError(f"invalid --jobs: got {args.jobs}, expected an integer >= 1")
    speeds = None
    if args.speeds is not None:
        speeds = [round(v * 3.6, 9) for v in parse_values(args.speeds, "speed", "km/h", "--speeds")]
        _positive(speeds, "--speeds", "km/h", 1.0)
    cfg = ReproduceConfig(
        out=Path(args.out),
        quick=args.quick,
        with_kalker=args.with_kalker,
        jobs=args.jobs,
        cache_dir=Path(args.cache_dir) if args.cache_dir else None,
        speeds_kmh=speeds,
        verbose=not args.quiet,
        progress=False if args.quiet else None,  # no bars either
    )
    summary = reproduce(cfg)
    failed = [k for k, c in summary["checks"].items() if not c["holds"]]
    print(f"{Path(args.out) / 'report.md'}")
    if failed:
        _say("findings of the paper not reproduced: " + ", ".join(failed) + " (see the report)")
    return 0


def cmd_table(args) -> int:
    import numpy as np

    from .tables import contact_table

    # everything is checked before the solves start and before any file is written
    path = _writable_file(args.out, "--out")
    if path.suffix != ".npz":
        raise CliError(
            f"invalid --out: {args.out!r} does not end in .npz (the table is a NumPy .npz file; "
            "--csv FILE.csv writes it as CSV too)"
        )
    if args.csv:
        _writable_file(args.csv, "--csv")
    if args.plot:
        _writable_file(args.plot, "--plot")
    flat = make_flat(args)
    positions, forces, grid = _positions(args.positions), _forces(args.forces), _grid(args.grid)
    if len(forces) < 2:
        raise CliError(
            f"invalid --forces: got {args.forces!r}, expected at least 2 forces to fit eq. 10"
        )
    table = contact_table(flat, positions, forces, grid=grid, tol=args.tol)
    fit = table.fit()
    table.save(path)
    if args.csv:
        from .reproduce import write_csv

        rows = []
        for i, p in enumerate(table.positions):
            for j, f in enumerate(table.forces):
                rows.append((p * 1e3, f / 1e3, table.approach[i, j] * 1e6, fit.a[i], fit.K[i]))
        write_csv(
            Path(args.csv), ["s_mm", "force_kN", "approach_um", "fit_a", "fit_K_N_per_m^a"], rows
        )
    if args.plot:
        from .plotting import table_figure

        table_figure(table).savefig(args.plot, dpi=130)
    i0 = int(np.argmin(np.abs(table.positions)))
    print(
        f"{path}: {table.positions.size} positions x {table.forces.size} forces; fitted a from "
        f"{fit.a.min():.3f} to {fit.a.max():.3f} (a = {fit.a[i0]:.3f} at s = "
        f"{table.positions[i0] * 1e3:g} mm)"
    )
    return 0


def cmd_simulate(args) -> int:
    import numpy as np

    from .dynamics import simulate

    speed = parse_quantity(args.speed, "speed", "km/h", "--speed")
    if not speed > 0:
        raise CliError(
            f"invalid --speed: got {_as_typed(args.speed, 'km/h')}, expected a speed > 0"
        )
    if args.out:
        _writable_file(args.out, "--out")
    if args.plot:
        _writable_file(args.plot, "--plot")
    contact = _contacts(args.contact, allow_many=False)[0]
    track = make_track(args.case)
    flat = make_flat(args)
    kw = _sim_kwargs(args)
    if contact == "table":
        kw.update(_table_kwargs(flat, args))
    r = simulate(track, None, flat, speed=speed, contact=contact, **kw)
    if args.out:
        fw = r.settings["flat_wheel"]
        if args.out.endswith(".npz"):
            from ._files import atomic_open

            with atomic_open(args.out, "wb") as fh:
                np.savez(
                    fh,
                    time=r.time,
                    contact_force=r.contact_force,
                    approach=r.approach,
                    wheel_displacement=r.wheel_displacement,
                    rail_displacement=r.rail_displacement,
                    flat_position=r.flat_position,
                    irregularity=r.irregularity,
                )
        else:
            from .reproduce import write_csv

            write_csv(
                Path(args.out),
                [
                    "time_s",
                    "flat_position_mm",
                    "irregularity_mm",
                    "force_flat_wheel_kN",
                    "force_other_wheel_kN",
                    "approach_flat_wheel_um",
                    "wheel_displacement_mm",
                    "rail_displacement_mm",
                ],
                zip(
                    r.time,
                    r.flat_position * 1e3,
                    r.irregularity * 1e3,
                    r.contact_force[fw] / 1e3,
                    r.contact_force[1 - fw] / 1e3,
                    r.approach[fw] * 1e6,
                    r.wheel_displacement[fw] * 1e3,
                    r.rail_displacement[fw] * 1e3,
                    strict=True,
                ),
            )
    if args.plot:
        from .plotting_dynamics import history_figure

        history_figure(
            {f"{contact}": r}, title=f"{track.name}, {args.flat} flat, {speed * 3.6:g} km/h"
        ).savefig(args.plot, dpi=130)
    print(
        f"peak contact force {r.peak_force / 1e3:.1f} kN at t = {r.peak_time * 1e3:.2f} ms "
        f"(static {r.static_force[r.settings['flat_wheel']] / 1e3:.1f} kN); "
        f"loss of contact: {_lost_contact(r)}"
    )
    return 0


def _lost_contact(r) -> str:
    """The flat wheel's loss of contact in words: "none", or its duration."""
    fw = r.settings["flat_wheel"]
    spans = [(a, b) for (w, a, b) in r.lost_contact if w == fw]
    if not spans:
        return "none"
    total = f"{r.lost_contact_duration * 1e3:.2f} ms"
    if len(spans) == 1:
        return f"{total} (from t = {spans[0][0] * 1e3:.2f} ms)"
    return f"{total} in {len(spans)} intervals (the first from t = {spans[0][0] * 1e3:.2f} ms)"


def cmd_sweep(args) -> int:
    if args.study is not None:
        return _sweep_study(args)
    if args.allow_code:
        raise CliError("invalid --allow-code: it applies to a study file (--study) only")
    from .sweeps import SweepTable, sweep

    if args.jobs is not None and args.jobs < 1:
        raise CliError(f"invalid --jobs: got {args.jobs}, expected an integer >= 1")
    speeds = [round(v * 3.6, 9) for v in parse_values(args.speeds, "speed", "km/h", "--speeds")]
    _positive(speeds, "--speeds", "km/h", 1.0)
    if args.out:
        _writable_file(args.out, "--out")
    if args.plot:
        _writable_file(args.plot, "--plot")
    contacts = _contacts(args.contact, allow_many=True)
    track = make_track(args.case)
    flat = make_flat(args)
    kw = _sim_kwargs(args)
    if "table" in contacts:
        kw.update(_table_kwargs(flat, args))
    rows = sweep(track, None, flat, speeds, contact=contacts, workers=args.jobs, **kw)
    table = SweepTable([_in_csv_units(r) for r in rows])
    text = table.to_csv(args.out) if args.out else table.to_csv()
    if not args.out:
        sys.stdout.write(text)
    if args.plot:
        from .plotting_dynamics import peak_figure

        peak_figure(list(rows), title=f"{track.name}, {args.flat} flat").savefig(args.plot, dpi=130)
    if args.out:
        best = max(rows, key=lambda r: r["peak_force"])
        print(
            f"{args.out}: {len(rows)} runs; largest peak {best['peak_force'] / 1e3:.1f} kN "
            f"({best['contact']}, {best['speed_kmh']:g} km/h)"
        )
    return 0


# The outputs of a sweep row (SI) as the CSV files give them: units in the column names, in the
# units of the 'simulate' history (forces in kN, times in s) and of 'reproduce' (loss of contact
# in ms); the speed once, in km/h (speed_kmh).
_CSV_UNITS: dict[str, tuple[str, Callable[[float], float]]] = {
    "peak_force": ("peak_force_kN", lambda v: v / 1e3),
    "static_force": ("static_force_kN", lambda v: v / 1e3),
    "min_force": ("min_force_kN", lambda v: v / 1e3),
    "peak_time": ("peak_time_s", lambda v: v),
    "lost_contact_duration": ("lost_contact_ms", lambda v: v * 1e3),
    "wall_time": ("wall_time_s", lambda v: v),
}
_CSV_DROPPED = ["speed"]  # m/s, the same as speed_kmh
_CSV_NAMES = {k: name for k, (name, _) in _CSV_UNITS.items()}
_CSV_SCALES = {name: f for name, f in _CSV_UNITS.values()}


def _in_csv_units(row: dict[str, Any]) -> dict[str, Any]:
    """One sweep row with its outputs in the CSV files' units and names."""
    out = {}
    for k, v in row.items():
        if k in _CSV_DROPPED:
            continue
        if k in _CSV_UNITS and isinstance(v, int | float) and not isinstance(v, bool):
            name, f = _CSV_UNITS[k]
            out[name] = f(v)
        else:
            out[_CSV_NAMES.get(k, k)] = v
    return out


def _sweep_study(args) -> int:
    from .distributed import run_study_file

    if not Path(args.study).is_file():
        raise CliError(f"invalid --study: {args.study!r} is not a file")
    if args.csv:
        _writable_file(args.csv, "--csv")
    if args.out:
        p = Path(args.out)
        if p.exists() and not p.is_dir():
            raise CliError(f"invalid --out: {args.out!r} exists and is not a directory")
    frame = run_study_file(
        args.study, scheduler=args.scheduler, out=args.out, allow_code=args.allow_code
    )
    n = len(frame)
    frame = frame.rename(columns=_CSV_NAMES).drop(columns=_CSV_DROPPED, errors="ignore")
    for col, scale in _CSV_SCALES.items():
        if col in frame.columns:
            frame[col] = frame[col].map(scale)
    if args.csv:
        frame.to_csv(args.csv, index=False)
    if args.out or args.csv:
        print(
            f"{n} runs"
            + (f"; store {args.out}" if args.out else "")
            + (f"; CSV {args.csv}" if args.csv else "")
        )
    else:
        sys.stdout.write(frame.to_csv(index=False))
    return 0


def cmd_params(args) -> int:
    name = {"case-a": "case_a.toml", "case-b": "case_b.toml"}[args.which]
    sys.stdout.write(resources.files("wheelflat_rs").joinpath("data", name).read_text("utf-8"))
    return 0


# ---------------------------------------------------------------------------------------------


def _check_unknown(parser: _Parser, argv: list[str]) -> None:
    """An unknown option is reported as such, naming it, before any other error."""
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for i, tok in enumerate(argv):
        if tok in subs.choices:
            parser.check_unknown(argv[:i])
            subs.choices[tok].check_unknown(argv[i + 1 :])
            return
        if not tok.startswith("-"):
            return  # an unknown command: argparse names it
    parser.check_unknown(argv)


def _one_line(e: BaseException) -> str:
    msg = str(e) or e.__class__.__name__
    if isinstance(e, OSError) and e.filename and str(e.filename) not in msg:
        msg = f"{msg}: {e.filename}"
    return " ".join(msg.split())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``wheelflat`` console script; returns the exit status."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    _check_unknown(parser, argv)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    jobs = getattr(args, "jobs", None)
    if isinstance(jobs, int) and jobs >= 1 and "RAYON_NUM_THREADS" not in os.environ:
        os.environ["RAYON_NUM_THREADS"] = str(jobs)
    prog = f"wheelflat {args.command}"
    from ._core import WheelflatError

    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        sys.stderr.write(f"{prog}: interrupted\n")
        return 130
    except BrokenPipeError:
        return 0
    except (ValueError, OSError, ImportError) as e:
        hint = ""
        if isinstance(e, ImportError):
            hint = " (pip install wheelflat_rs[distributed])"
        msg = _one_line(e)
        if isinstance(e, ValueError) and not isinstance(e, CliError):
            msg = in_cli_units(msg, args)
        sys.stderr.write(f"{prog}: error: {msg}{hint}\n")
        return 2
    except (WheelflatError, NotImplementedError, RuntimeError) as e:
        sys.stderr.write(f"{prog}: error: {e.__class__.__name__}: {_one_line(e)}\n")
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
