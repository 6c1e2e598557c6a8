"""The ``wheelflat`` argument parser: the subcommands and their options, each with its unit.

Private to :mod:`wheelflat_rs.cli`, whose ``build_parser`` passes the command handlers in (so
this module never imports the commands, and the parser can be built and shown without them).
"""

from __future__ import annotations

import argparse
import difflib
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

from ._cli_units import _DEFAULT_RADII
from ._cli_wheel import add_wheel_options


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
        "TOML case file laid out like 'wheelflat params case-a' writes (SI units inside; its "
        "[vehicle] table, if any, is the vehicle of 'simulate' and 'sweep')",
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
        "--lateral",
        default="scaled",
        choices=["scaled", "ground", "uniform"],
        help="how the flat's removal varies across the tread: scaled (each section a flat of its "
        "own depth d - c_Rr(eta), the default), ground (ground by the rail head: the centre "
        "section's removal minus the head's drop, cut at zero), uniform (the centre section "
        "everywhere)",
    )
    p.add_argument(
        "--surface",
        default=None,
        metavar="PATH",
        help="a measured wheel instead of --flat: its profile slices, a CONTACT .slcw slices file "
        "or a CSV of angles and slice files (or a directory holding one), offsets in mm from the "
        "nominal profile, positive outwards (see docs/profiles.md)",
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


def _add_profiles(p: argparse.ArgumentParser) -> None:
    """The wheel and rail profiles of the contact (simulate, sweep, table)."""
    p.add_argument(
        "--wheel-profile",
        default=None,
        metavar="PROFILE",
        help="the wheel's transverse profile: s1002, cylinder, cone, or a two-column y z file in "
        "mm (with --rail-profile). The flat's gap, irregularity, tables and in-loop contact then "
        "use the profiles' lateral gap; the Hertz contact their local curvatures",
    )
    p.add_argument(
        "--rail-profile",
        default=None,
        metavar="PROFILE",
        help="the rail's transverse profile: 60e1, crowned (radius 300 mm), or a y z file in mm",
    )
    p.add_argument(
        "--rail-inclination",
        default="1:40",
        metavar="SLOPE",
        help="rail inclination with --rail-profile: 1:20, 1:40 or none (default 1:40)",
    )
    p.add_argument(
        "--lateral-shift",
        default="0",
        metavar="MM",
        help="the wheelset's lateral position with --rail-profile: the wheel moved this far "
        "towards the field side from the centred position, in mm (negative: towards the gauge "
        "side; default 0)",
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
        "--static-load",
        default=None,
        metavar="KN",
        help="static wheel load in kN (default: the case file's [vehicle] static_load, else 100)",
    )
    _add_profiles(p)
    p.add_argument(
        "--vehicle",
        default=None,
        choices=["wheelset", "bogie", "full-car"],
        help="one wheelset under its sprung masses (the paper's), a two-axle bogie under its "
        "share of the car body, or a car on two bogies (wheelflat_rs.vehicles; a full car "
        "needs a track of about 60 bays); default: the case file's [vehicle] kind, else "
        "wheelset; --static-load sets every wheel's load",
    )
    p.add_argument(
        "--flat-wheelset",
        default="0",
        metavar="N",
        help="the wheelset with the flat, 0 the leading one (default 0)",
    )
    sides = p.add_mutually_exclusive_group()
    sides.add_argument(
        "--flat-wheel",
        default=None,
        choices=["left", "right", "both"],
        help="the wheel with the flat (default left), or both: the same flat on both wheels at "
        "the same angle (a locked wheelset's flats; the peak is the larger of the two wheels')",
    )
    sides.add_argument(
        "--flat-both",
        dest="flat_wheel",
        action="store_const",
        const="both",
        help="the same flat on both wheels of the wheelset at the same angle (--flat-wheel both)",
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


def _add_reproduce(sub: Any, func: Callable[[Any], int]) -> None:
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
    p.set_defaults(func=func)


def _add_table(sub: Any, func: Callable[[Any], int]) -> None:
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
    _add_profiles(p)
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
    p.set_defaults(func=func)


def _add_simulate(sub: Any, func: Callable[[Any], int]) -> None:
    """The ``simulate`` subcommand: one run through a flat."""
    p = sub.add_parser(
        "simulate",
        help="one run of the vehicle-track model through a flat",
        description="Run the coupled vehicle-track model from static equilibrium through the "
        "flat and write the contact force history (CSV, netCDF or NPZ); prints the peak force "
        "and its time from the start of the run and from the flat centre at the contact point.",
        formatter_class=_Fmt,
    )
    _add_case(p)
    _add_flat(p)
    add_wheel_options(p)
    p.add_argument(
        "--speed", required=True, metavar="KMH", help="vehicle speed in km/h (must be > 0)"
    )
    _add_sim(p)
    p.add_argument(
        "--out",
        default=None,
        metavar="FILE",
        help="write the history: .nc (netCDF, SI, units in the attributes; opens with "
        "xarray.open_dataset), .npz (SI) or any other name: CSV (time in s, from the start of the "
        "run in time_s and time_from_start_s, from the flat centre at the contact point in "
        "time_from_flat_s; forces in kN, displacements in mm)",
    )
    p.add_argument(
        "--outputs",
        default=None,
        metavar="NAMES",
        help="track and vehicle outputs to record too, a comma list of pad_force (every "
        "railpad's force), ballast_force (under every sleeper), sleeper_deflection, "
        "sleeper_moment (at each sleeper's seats and centre), rail_deflection, rail_moment, "
        "rail_shear (at --rail-positions), wheel_acceleration, axle_box_acceleration; SI units, "
        "written to a .nc or .npz --out",
    )
    p.add_argument(
        "--rail-positions",
        default=None,
        metavar="POSITIONS",
        help="where the rail outputs are read: a comma list of distances along the rail in m "
        "and/or sleeper, midspan (the sleeper and the bay middle nearest the track's middle; "
        "the default is both)",
    )
    p.add_argument("--plot", default=None, metavar="FILE.png", help="plot the contact force")
    p.set_defaults(func=func)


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


def _add_sweep(sub: Any, func: Callable[[Any], int]) -> None:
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
    add_wheel_options(p)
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
        help="speed sweep: file of the rows, CSV or, for a name ending in .parquet, Parquet "
        "(needs pyarrow), units in the column names as in the 'simulate' history "
        "(peak_force_kN, peak_time_s and peak_time_from_start_s from the start of the run, "
        "peak_time_from_flat_s from the flat centre at the contact point, lost_contact_ms, "
        "speed_kmh); with --study: directory of the resumable Parquet store (SI, the API's "
        "column names)",
    )
    _add_study_options(p)
    p.add_argument("--plot", default=None, metavar="FILE.png", help="plot peak force vs speed")
    p.set_defaults(func=func)


def _add_params(sub: Any, func: Callable[[Any], int]) -> None:
    """The ``params`` subcommand: a built-in track case file."""
    p = sub.add_parser(
        "params",
        help="write a built-in track case file or an example wheel file (TOML) to stdout, as a "
        "template to edit",
        description="Write the built-in TOML case file to stdout, e.g. 'wheelflat params case-a "
        "> mytrack.toml', then edit it and pass it with --case mytrack.toml. The values are "
        "reconstructions (the paper's Table 1 is lost); SI units. 'wheelflat params wheel > "
        "wheel.toml' writes an example whole wheel (two flats and a polygonised perimeter) for "
        "'wheelflat simulate --wheel wheel.toml'.",
        formatter_class=_Fmt,
    )
    p.add_argument(
        "which", choices=["case-a", "case-b", "wheel"], help="which case file, or the wheel"
    )
    p.set_defaults(func=func)


def build_parser(commands: Mapping[str, Callable[[Any], int]]) -> argparse.ArgumentParser:
    """The ``wheelflat`` argument parser; ``commands``: the handler of each subcommand by name
    (``args.func``)."""
    top = _Parser(
        prog="wheelflat",
        description="Wheel-flat impact forces with Hertzian and non-Hertzian (Kalker) contact "
        "(Baeza et al., Nonlinear Dynamics 45, 2006). Start with 'wheelflat reproduce'.",
        formatter_class=_Fmt,
    )
    from . import __version__

    top.add_argument("--version", action="version", version=f"wheelflat_rs {__version__}")
    sub = top.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _add_reproduce(sub, commands["reproduce"])
    _add_table(sub, commands["table"])
    _add_simulate(sub, commands["simulate"])
    _add_sweep(sub, commands["sweep"])
    _add_params(sub, commands["params"])
    return top
