"""Where :func:`wheelflat_rs.reproduce.reproduce` writes: the output directory and its files.

Private to :mod:`wheelflat_rs.reproduce` (which re-exports ``MARKER``, ``OutputError`` and
``write_csv``): the directory is written under a temporary name beside ``out`` and renamed into
place at the end, replacing only a directory that holds the marker; the CSV and JSON writers
give numbers at full precision (NaN as null in JSON).
"""

from __future__ import annotations

import csv
import math
import os
import re
import shutil
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._files import atomic_open, remove_stale
from ._reproduce_findings import CASES, _Sweep, relative_error

#: File that marks a directory as written by :func:`reproduce` (so it may be replaced).
MARKER = ".wheelflat-reproduce"


class OutputError(ValueError):
    """The output directory cannot be used (not writable, or not ours to replace)."""


def _check_out(out: Path) -> None:
    if out.exists():
        if not out.is_dir():
            raise OutputError(f"cannot write output to {str(out)!r}: it exists and is a file")
        if any(out.iterdir()) and not (out / MARKER).exists():
            raise OutputError(
                f"cannot write output to {str(out)!r}: the directory is not empty and was not "
                "written by 'wheelflat reproduce' (choose another --out)"
            )


def _partial_prefix(out: Path) -> str:
    return f".{out.name}.partial-"


def _remove_stale_runs(out: Path, log: Callable[[str], None]) -> None:
    """Removes the temporary directories killed runs left beside ``out`` (lock free, old)."""
    # mkdtemp's names: the prefix and 8 characters of [a-z0-9_]
    for p in remove_stale(out.parent, re.escape(_partial_prefix(out)) + r"[a-z0-9_]{8}"):
        log(f"removed {str(p)!r}, left behind by an interrupted run")


def _make_tmp(out: Path) -> Path:
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=_partial_prefix(out), dir=out.parent))
        umask = os.umask(0)
        os.umask(umask)
        tmp.chmod(0o777 & ~umask)  # mkdtemp makes it private; the output is not
    except OSError as e:
        raise OutputError(
            f"cannot write output to {str(out)!r}: {e.strerror or e} ({e.filename or out.parent})"
        ) from None
    return tmp


def _swap_into_place(tmp: Path, out: Path) -> None:
    old = None
    if out.exists():
        old = out.parent / f".{out.name}.old-{os.getpid()}"
        os.rename(out, old)
    os.rename(tmp, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    """Writes a CSV file (numbers with full precision)."""
    with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow([_fmt(x) for x in r])


def _fmt(x: Any) -> Any:
    if isinstance(x, float | np.floating):
        return repr(float(x))
    if isinstance(x, np.integer | np.bool_):
        return x.item()
    return x


def _save(fig, path: Path, dpi: int = 130) -> None:
    fig.savefig(path, dpi=dpi)


def _finite(o: Any) -> Any:
    """``o`` with NaN and infinities as None (strict JSON has no NaN; a failed run is null)."""
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_finite(v) for v in o]
    if isinstance(o, float | np.floating) and not math.isfinite(float(o)):
        return None
    return o


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.floating | np.integer | np.bool_):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o)}")


def _write_fig09_csv(path: Path, sweep: _Sweep) -> None:
    rows = []
    for (c, k, m), v in sweep.peaks.items():
        sp = sweep.kalker_speeds if m == "kalker" else sweep.speeds
        ls = sweep.lost[(c, k, m)]
        sk = sweep.s_peak[(c, k, m)]
        for i, (sv, pv) in enumerate(zip(sp, v, strict=True)):
            rows.append((c, k, m, sv, pv / 1e3, ls[i] * 1e3, sk[i] * 1e3))
    write_csv(
        path,
        [
            "case",
            "flat",
            "contact",
            "speed_kmh",
            "peak_force_kN",
            "lost_contact_ms",
            "flat_position_at_peak_mm",
        ],
        rows,
    )


def _write_fig10_csv(path: Path, sweep: _Sweep, use_kalker: bool) -> None:
    speeds, kalker_speeds, peaks = sweep.speeds, sweep.kalker_speeds, sweep.peaks
    rows = []
    for c in CASES:
        for k in ("fresh", "rounded"):
            eps = relative_error(peaks[(c, k, "hertz")], peaks[(c, k, "table")])
            kal = peaks.get((c, k, "kalker"))
            for i, v in enumerate(speeds):
                row = [
                    c,
                    k,
                    v,
                    peaks[(c, k, "hertz")][i] / 1e3,
                    peaks[(c, k, "table")][i] / 1e3,
                    eps[i],
                ]
                if kal is not None:
                    j = np.nonzero(np.isclose(kalker_speeds, v))[0]
                    if j.size:
                        fk = kal[j[0]]
                        row += [
                            fk / 1e3,
                            float(relative_error(peaks[(c, k, "hertz")][i], fk)),
                            float(relative_error(peaks[(c, k, "table")][i], fk)),
                        ]
                    else:
                        row += ["", "", ""]
                rows.append(row)
    header = ["case", "flat", "speed_kmh", "peak_hertz_kN", "peak_table_kN", "error_pct"]
    if use_kalker:
        header += ["peak_kalker_kN", "error_hertz_vs_kalker_pct", "error_table_vs_kalker_pct"]
    write_csv(path, header, rows)
