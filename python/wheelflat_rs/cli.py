"""The ``wheelflat`` command line.

``wheelflat reproduce`` runs the paper's study end to end (:mod:`wheelflat_rs.reproduce`);
``wheelflat table``, ``simulate`` and ``sweep`` expose the building blocks; ``wheelflat params``
writes the built-in track case files. Values on the command line are in the unit named in each
option's help (mm, kN, km/h, ms) and may also carry an explicit unit (``--speed "13.9 m/s"``,
``--flat-length "0.05 m"``); inside the code everything is SI. Bad input gives one line on stderr
and exit status 2 (1 for a failed computation), never a traceback.

The commands are here; the parser and its options are in ``_cli_parser``, the reading of values
with units and the wording of errors in the options' terms in ``_cli_units``.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from . import _cli_parser
from ._cli_frames import _in_csv_units, _is_parquet, _parquet_engine, _write_frame
from ._cli_parser import REPRODUCE_TABLES, _Parser
from ._cli_profiles import on_profiles
from ._cli_units import (
    CliError,
    _as_typed,
    _positive,
    in_cli_units,
    parse_quantity,
    parse_values,
)
from ._cli_wheel import peak_line, wheel_name, wheel_tables, whole_wheel

__all__ = ["main", "build_parser", "parse_quantity", "parse_values"]


def build_parser() -> argparse.ArgumentParser:
    """The ``wheelflat`` argument parser (every option documented with its unit)."""
    return _cli_parser.build_parser(
        {
            "reproduce": cmd_reproduce,
            "table": cmd_table,
            "simulate": cmd_simulate,
            "sweep": cmd_sweep,
            "params": cmd_params,
        }
    )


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
    r = _mm(args, "wheel_radius", "--wheel-radius")
    rr = _mm(args, "rail_radius", "--rail-radius")
    surface = getattr(args, "surface", None)
    if surface is not None:
        from .wheel_scan import read_slices

        try:
            return read_slices(surface, wheel_radius=r, rail_radius=rr)
        except (OSError, ValueError) as e:
            raise CliError(f"invalid --surface: {e}") from None
    if kind == "none":
        return None
    length = _mm(args, "flat_length", "--flat-length")
    depth = _mm(args, "flat_depth", "--flat-depth")
    law = getattr(args, "lateral", "scaled")
    lateral = {"scaled": True, "uniform": False}.get(law, law)
    if kind == "fresh":
        if length is None and depth is None:
            length = 0.05
        return geometry.FreshFlat(
            length=length, depth=depth, wheel_radius=r, rail_radius=rr, lateral=lateral
        )
    if depth is None:
        depth = geometry.fresh_flat_depth(0.05, r)
    if kind == "cosine":
        if length is None:
            length = math.pi * math.sqrt(2 * r * depth)
        return geometry.CosineFlat(depth, length, wheel_radius=r, rail_radius=rr, lateral=lateral)
    cls = geometry.RoundedFlat if kind == "rounded" else geometry.IntermediateFlat
    return cls(depth, length, wheel_radius=r, rail_radius=rr, lateral=lateral)


def flat_name(args) -> str:
    """How the titles name the wheel: the flat's kind, or the measured wheel's file."""
    if getattr(args, "surface", None) is not None:
        return f"measured wheel {Path(args.surface).name}"
    return f"{args.flat} flat"


def make_vehicle(args) -> Any:
    """The vehicle of the case file's [vehicle] table (the default vehicle for the built-in
    cases and for files without one), with --static-load over it."""
    import dataclasses

    from . import vehicles
    from .dynamics import Vehicle

    case = args.case
    vehicle: Any = Vehicle.default()
    if case not in ("case-a", "case_a", "a", "A", "case-b", "case_b", "b", "B"):
        try:
            vehicle = vehicles.from_toml(case)
        except (OSError, ValueError) as e:
            raise CliError(str(e)) from None
    kind = getattr(args, "vehicle", None)
    if kind is not None:
        # --vehicle over the case file's kind (keeping its static load).
        target = Vehicle if kind == "wheelset" else vehicles.KINDS[kind]
        if type(vehicle) is not target:
            vehicle = target(static_load=vehicle.static_load)
    load = getattr(args, "static_load", None)
    if load is not None:
        q = parse_quantity(load, "force", "kN", "--static-load")
        try:
            vehicle = dataclasses.replace(vehicle, static_load=q)
        except ValueError as e:
            raise CliError(f"invalid --static-load: {e}") from None
    if not isinstance(vehicle, Vehicle):
        try:
            return vehicle.to_vehicle()
        except ValueError as e:
            raise CliError(f"invalid vehicle: {e}") from None
    return vehicle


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


def _top_force() -> float:
    """The default table's largest force (N)."""
    return float(max(_default_table_spec()["forces"]))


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
    side = getattr(args, "flat_wheel", None) or "left"
    axle = getattr(args, "flat_wheelset", "0")
    try:
        n = int(axle)
    except ValueError:
        raise CliError(
            f"invalid --flat-wheelset: got {axle!r}, expected a wheelset number (0 the leading)"
        ) from None
    if n < 0:
        raise CliError(f"invalid --flat-wheelset: got {n}, expected a number >= 0")
    if n != 0:
        kw["flat_wheel"] = (n, side)
    elif side != "left":
        kw["flat_wheel"] = side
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
    flat, _ = on_profiles(args, make_flat(args), _mm(args, "wheel_radius", "--wheel-radius"))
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


def _track_fields(args) -> tuple[str, ...]:
    """The --outputs of 'simulate', checked against what the run records and --out can hold."""
    from ._dynamics_options import TRACK_FIELDS

    text = getattr(args, "outputs", None)
    if not text:
        return ()
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    for n in names:
        if n not in TRACK_FIELDS:
            raise CliError(
                f"invalid --outputs: got {n!r}, expected some of {','.join(TRACK_FIELDS)}"
            )
    if not (args.out and args.out.endswith((".nc", ".npz"))):
        raise CliError(
            f"invalid --outputs: got {text!r} with --out {args.out!r}, expected a .nc or .npz "
            "--out to hold them (a CSV history holds the wheels' values only)"
        )
    return names


def _k_hertz(pair) -> float:
    """Hertz's constant of the profiles' local curvatures at their contact point."""
    try:
        return pair.k_hertz()
    except ValueError as e:
        raise CliError(f"invalid --contact hertz on these profiles: {e}") from None


def _rail_positions(args) -> tuple[float | str, ...]:
    """The --rail-positions of 'simulate': distances along the rail (m, or with a unit) or the
    names "sleeper" / "midspan"."""
    text = getattr(args, "rail_positions", None)
    if not text:
        return ()
    out: list[float | str] = []
    for item in (n.strip() for n in text.split(",") if n.strip()):
        if item in ("sleeper", "midspan"):
            out.append(item)
        else:
            out.append(parse_quantity(item, "length", "m", "--rail-positions"))
    return tuple(out)


def _wheel_or_flat(args, contact: str) -> tuple[Any, Any, Any]:
    """``(whole wheel and revolutions or None, flat, profile pair)``: the --wheel file's wheel,
    else the --flat options' flat on the command line's profiles."""
    wheel = whole_wheel(args, contact)
    if wheel is not None:
        return wheel, wheel[0], None
    flat, pair = on_profiles(args, make_flat(args), _mm(args, "wheel_radius", "--wheel-radius"))
    return None, flat, pair


def cmd_simulate(args) -> int:
    from ._dynamics_options import as_options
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
    wheel, flat, pair = _wheel_or_flat(args, contact)
    kw = _sim_kwargs(args)
    if contact == "table":
        kw.update(
            wheel_tables(flat, args, _default_table, _top_force())
            if wheel
            else _table_kwargs(flat, args)
        )
    if pair is not None and flat is None and contact == "hertz":
        # a round wheel on the profiles (a flat on them brings their K_H to simulate itself)
        kw["k_hertz"] = _k_hertz(pair)
    opts = as_options(kw, contact)
    fields = _track_fields(args)
    if fields or wheel:
        import dataclasses

        more = {"revolutions": wheel[1]} if wheel else {}
        if fields:
            more.update(fields=fields, rail_positions=_rail_positions(args))
        opts["output"] = dataclasses.replace(opts["output"], **more)
    r = simulate(track, make_vehicle(args), flat, speed_ms=speed, **opts)
    if args.out:
        _write_history(r, args.out)
    if args.plot:
        from .plotting_dynamics import history_figure

        name = wheel_name(args) if wheel else flat_name(args)
        history_figure(
            {f"{contact}": r}, title=f"{track.name}, {name}, {speed * 3.6:g} km/h"
        ).savefig(args.plot, dpi=130)
    if wheel:
        print(peak_line(r, flat))
        return 0
    print(
        f"peak contact force {r.peak_force / 1e3:.1f} kN at t = {r.peak_time * 1e3:.2f} ms from "
        f"the start of the run ({_from_flat(r.peak_time_from_flat)}) "
        f"(static {r.static_force[r.settings['flat_wheel']] / 1e3:.1f} kN); "
        f"loss of contact: {_lost_contact(r)}"
    )
    return 0


def _from_flat(t: float) -> str:
    """A time from the flat centre at the contact point, in words."""
    return f"{t * 1e3:+.2f} ms from the flat centre at the contact point"


#: The columns of the 'simulate' CSV history: name, and the values of a result in its unit.
_HISTORY_COLUMNS: list[tuple[str, Callable[[Any, int], Any]]] = [
    ("time_s", lambda r, fw: r.time),
    ("flat_position_mm", lambda r, fw: r.flat_position * 1e3),
    ("irregularity_mm", lambda r, fw: r.irregularity * 1e3),
    ("force_flat_wheel_kN", lambda r, fw: r.contact_force[fw] / 1e3),
    ("force_other_wheel_kN", lambda r, fw: r.contact_force[fw ^ 1] / 1e3),
    ("approach_flat_wheel_um", lambda r, fw: r.approach[fw] * 1e6),
    ("wheel_displacement_mm", lambda r, fw: r.wheel_displacement[fw] * 1e3),
    ("rail_displacement_mm", lambda r, fw: r.rail_displacement[fw] * 1e3),
    # the time twice more, each named with what it counts from (time_s: from the start)
    ("time_from_start_s", lambda r, fw: r.time),
    ("time_from_flat_s", lambda r, fw: r.time_from_flat),
]


def _write_history(r, out: str) -> None:
    """The history of a run as netCDF (.nc), NumPy (.npz, SI) or CSV (any other name)."""
    import numpy as np

    from ._files import atomic_open

    fw = r.settings["flat_wheel"]
    if out.endswith(".nc"):
        # netCDF3 through scipy (a core dependency): no HDF5 library needed, and the history
        # (float64 arrays, short strings, scalar attributes) needs nothing netCDF4 adds
        data = r.to_xarray().to_netcdf(engine="scipy", format="NETCDF3_64BIT")
        with atomic_open(out, "wb") as fh:
            fh.write(bytes(data))
    elif out.endswith(".npz"):
        with atomic_open(out, "wb") as fh:
            np.savez(
                fh,
                time=r.time,
                time_from_flat=r.time_from_flat,
                contact_force=r.contact_force,
                approach=r.approach,
                wheel_displacement=r.wheel_displacement,
                rail_displacement=r.rail_displacement,
                flat_position=r.flat_position,
                irregularity=r.irregularity,
                **{
                    k: v
                    for k in ("pad_force", "ballast_force", "sleeper_position")
                    if (v := getattr(r, k)) is not None
                },
            )
    else:
        from .reproduce import write_csv

        names = [name for name, _ in _HISTORY_COLUMNS]
        if r.settings.get("flat_both"):
            # Both wheels carry the flat: the two force columns name their wheel.
            names = [
                {
                    "force_flat_wheel_kN": "force_left_kN",
                    "force_other_wheel_kN": "force_right_kN",
                }.get(n, n).replace("flat_wheel", "left")
                for n in names
            ]
        cols = [f(r, fw) for _, f in _HISTORY_COLUMNS]
        if r.contact_force.shape[0] > 2:
            # A vehicle on several wheelsets: every wheel's force, named by wheelset and side.
            from ._results import wheel_names

            for w, name in enumerate(wheel_names(r.contact_force.shape[0])):
                names.append(f"force_{name}_kN")
                cols.append(r.contact_force[w] / 1e3)
        write_csv(Path(out), names, zip(*cols, strict=True))


def _lost_contact(r) -> str:
    """The flat wheel's loss of contact in words: "none", or its duration."""
    fw = r.settings["flat_wheel"]
    spans = [(a, b) for (w, a, b) in r.lost_contact if w == fw]
    if not spans:
        return "none"
    total = f"{r.lost_contact_duration * 1e3:.2f} ms"
    a = spans[0][0]
    when = f"t = {a * 1e3:.2f} ms from the start, {_from_flat(a - r.flat_time)}"
    if len(spans) == 1:
        return f"{total} (from {when})"
    return f"{total} in {len(spans)} intervals (the first from {when})"


def cmd_sweep(args) -> int:
    if args.study is not None:
        return _sweep_study(args)
    if args.allow_code:
        raise CliError("invalid --allow-code: it applies to a study file (--study) only")
    from .sweeps import sweep

    if args.jobs is not None and args.jobs < 1:
        raise CliError(f"invalid --jobs: got {args.jobs}, expected an integer >= 1")
    speeds = [round(v * 3.6, 9) for v in parse_values(args.speeds, "speed", "km/h", "--speeds")]
    _positive(speeds, "--speeds", "km/h", 1.0)
    if args.out:
        _writable_file(args.out, "--out")
        if _is_parquet(args.out):
            _parquet_engine("--out")
    if args.plot:
        _writable_file(args.plot, "--plot")
    contacts = _contacts(args.contact, allow_many=True)
    track = make_track(args.case)
    wheel, flat, pair = _wheel_or_flat(args, "table" if "table" in contacts else contacts[0])
    kw = _sim_kwargs(args)
    if wheel:
        from ._dynamics_options import Output

        kw["output"] = Output(revolutions=wheel[1])
    if "table" in contacts:
        kw.update(
            wheel_tables(flat, args, _default_table, _top_force())
            if wheel
            else _table_kwargs(flat, args)
        )
    if pair is not None and flat is None and "hertz" in contacts:
        kw["k_hertz"] = _k_hertz(pair)
    frame = sweep(
        track, make_vehicle(args), flat, speeds, contact=contacts, workers=args.jobs, **kw
    )
    table = _in_csv_units(frame)
    if args.out:
        _write_frame(table, args.out)
    else:
        sys.stdout.write(table.to_csv(index=False, lineterminator="\n"))
    if args.plot:
        from .plotting_dynamics import peak_figure

        name = wheel_name(args) if wheel else flat_name(args)
        peak_figure(frame, title=f"{track.name}, {name}").savefig(args.plot, dpi=130)
    if args.out:
        best = frame.loc[frame["peak_force"].idxmax()]
        print(
            f"{args.out}: {len(frame)} runs; largest peak {best['peak_force'] / 1e3:.1f} kN "
            f"({best['contact']}, {best['speed_kmh']:g} km/h)"
        )
    return 0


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
    frame = _in_csv_units(frame)
    if args.csv:
        _write_frame(frame, args.csv)
    if args.out or args.csv:
        print(
            f"{n} runs"
            + (f"; store {args.out}" if args.out else "")
            + (f"; CSV {args.csv}" if args.csv else "")
        )
    else:
        sys.stdout.write(frame.to_csv(index=False, lineterminator="\n"))
    return 0


def cmd_params(args) -> int:
    name = {"case-a": "case_a.toml", "case-b": "case_b.toml", "wheel": "wheel.toml"}[args.which]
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
    args.given_options = frozenset(t.split("=", 1)[0] for t in argv if t.startswith("--"))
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
