"""The command line's whole wheel (``wheelflat simulate --wheel FILE --revolutions N``): the
wheel read from its TOML file (:mod:`wheelflat_rs.wheel_file`), the options it cannot take with,
and the line that reports where on the wheel the peak fell."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from ._cli_units import CliError

#: Options that describe the wheel another way; the file describes the whole wheel.
_OTHER_WHEEL = (
    "--flat",
    "--flat-length",
    "--flat-depth",
    "--lateral",
    "--surface",
    "--wheel-radius",
    "--rail-radius",
    "--wheel-profile",
    "--rail-profile",
    "--rail-inclination",
    "--lateral-shift",
)


def add_wheel_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--wheel",
        default=None,
        metavar="FILE.toml",
        help="a whole wheel instead of --flat: its defects at their wheel angles and its "
        "out-of-round perimeter (polygons, measured roundness), a TOML file laid out as "
        "wheelflat_rs.wheel_file describes (SI units inside; its radii are the wheel's); rolled "
        "over --revolutions turns from its largest radius, with any --contact (a table per "
        "defect)",
    )
    p.add_argument(
        "--revolutions",
        default=None,
        metavar="N",
        help="with --wheel: the wheel's turns in the run, 1 to 20 (default 1)",
    )


def whole_wheel(args, contact: str) -> tuple[Any, int] | None:
    """``(wheel, revolutions)`` of ``--wheel`` and ``--revolutions``, or None without
    ``--wheel``; every conflicting option is an error naming it (``--table``: a table per
    defect is built with ``contact`` "table")."""
    from . import _whole_wheel

    path, text = getattr(args, "wheel", None), getattr(args, "revolutions", None)
    if path is None:
        if text is not None:
            raise CliError(
                "invalid --revolutions: it counts the turns of a whole wheel, given by --wheel"
            )
        return None
    given = getattr(args, "given_options", frozenset())
    for option in _OTHER_WHEEL:
        if option in given:
            raise CliError(
                f"invalid {option} with --wheel: the wheel file describes the whole wheel "
                "(its defects, radii and roundness)"
            )
    if contact == "table" and "--table" in given:
        raise CliError(
            "invalid --table with --wheel: each defect of the wheel takes its own table, built "
            "(or found in --cache-dir and the tables of 'wheelflat reproduce') for it"
        )
    n = 1
    if text is not None:
        try:
            n = int(text)
        except ValueError:
            n = 0
        if not (str(n) == text.strip() and 1 <= n <= _whole_wheel.MAX_REVOLUTIONS):
            raise CliError(
                f"invalid --revolutions: got {text!r}, expected a whole number from 1 to "
                f"{_whole_wheel.MAX_REVOLUTIONS}"
            )
    from .wheel_file import read_wheel

    try:
        return read_wheel(path), n
    except (OSError, ValueError) as e:
        raise CliError(f"invalid --wheel: {e}") from None


def wheel_tables(wheel, args, default_table, top_force: float) -> dict[str, Any]:
    """The tables of a whole wheel's defects for ``--contact table``: each defect's default
    table (``default_table(flat, cache_dir)``: found in ``--cache-dir`` or the tables of
    ``wheelflat reproduce``, else computed), in the wheel's order, whose largest force is
    ``top_force`` (N). Defects one contact patch can reach together are refused first."""
    from . import _whole_wheel
    from ._reproduce_tables import _mat

    try:
        _whole_wheel.tables_apart(
            wheel,
            [top_force] * len(wheel.defects),
            _mat()["e_star"],
            remedy="--contact kalker merges them into one defect's contact",
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None
    made: dict[str, Any] = {}  # equal defects share one table
    for flat, _ in wheel.defects:
        key = repr(flat.params())
        if key not in made:
            made[key] = default_table(flat, args.cache_dir)
    tables = [made[repr(flat.params())] for flat, _ in wheel.defects]
    return {"table": tables, "table_method": args.table_method}


def wheel_name(args) -> str:
    """How the titles name a whole wheel."""
    n = int(args.revolutions or 1)
    return f"whole wheel {Path(args.wheel).name}, {n} turn{'s' if n > 1 else ''}"


def peak_line(r, wheel) -> str:
    """Where the peak fell: the time, the wheel angle at the contact and the defect nearest."""
    fw = r.settings["flat_wheel"]
    k = int(np.argmax(r.contact_force[fw]))
    angle = float(np.mod(r.flat_position[k] / wheel.wheel_radius, 2.0 * math.pi))
    near = ""
    if wheel.defects:

        def gap(a: float) -> float:
            return abs(math.remainder(angle - a, 2.0 * math.pi))

        j = min(range(len(wheel.defects)), key=lambda i: gap(wheel.defects[i][1]))
        flat, a = wheel.defects[j]
        near = f", {gap(a) * 1e3:.1f} mrad from defect {j} ({flat.kind} at {a:.4g} rad)"
    least = float(np.min(r.contact_force[fw]))
    spans = [b - a for (w, a, b) in r.lost_contact if w == fw]
    n = len(spans)
    lost = f"{sum(spans) * 1e3:.2f} ms in {n} interval{'s' if n > 1 else ''}" if spans else "none"
    return (
        f"peak contact force {r.peak_force / 1e3:.1f} kN at t = {r.peak_time * 1e3:.2f} ms from "
        f"the start of the run, wheel angle {angle:.4f} rad at the contact{near}; least "
        f"{least / 1e3:.1f} kN (static {r.static_force[fw] / 1e3:.1f} kN); loss of contact: "
        f"{lost}"
    )
