"""The paper's Sections 5 and 6 end to end: contact tables, simulations, figures, data, report.

:func:`reproduce` runs the whole study of Baeza et al. (2006) on the built-in defaults (the Lo = 50
mm fresh flat of depth 0.625 mm, its rounded (eq. 7, L = 4 sqrt(R d) = 70.7 mm) and intermediate
forms, on a 1000 mm wheel and a UIC60 rail, on the reconstructed track Cases A and B) and writes
into one output directory:

- ``figures/``: Figs. 2, 5, 6, 7, the fitted a(s) and K(s) of eq. 10, and Figs. 8 to 11 (PNG);
- ``data/``: the numbers behind every figure (CSV, SI-derived units named in each header);
- ``tables/``: the contact tables (``.npz``, named by a content hash of everything they depend
  on, so that the next run reuses them when nothing changed);
- ``summary.json``: the key numbers and the checks of the paper's qualitative findings;
- ``report.md``: the figures, the parameters (with which are reconstructions), the key numbers,
  where our results differ from the paper's description, and the time of every step.

Everything is written into a temporary directory beside the output (``.<out>.partial-*``) and
renamed into place at the end, so an interrupted run never leaves a directory that looks complete.
An existing output directory is replaced only if it is one this function wrote (it holds the
marker file ``.wheelflat-reproduce``). A run holds a lock on its temporary directory while it
works; the next run removes the temporaries of killed runs: those whose lock is free and that are
older than ten minutes (:func:`wheelflat_rs._files.remove_stale`), so a concurrent live run's
directory is never touched.

Cached contact tables are checked when they are read (a truncated, empty or otherwise invalid
file is reported on the progress output and recomputed) and written atomically, also into a
shared ``cache_dir``, where a damaged entry is replaced.

Peak forces are the largest contact force of the wheel with the flat in the run window (the
flat's passage and ``time_after`` seconds after it). The relative error is eq. 11,
``eps = (F_H - F_NH) / F_NH * 100`` with the table (non-Hertzian) peak as the reference.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import math
import os
import re
import shutil
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._files import atomic_open, lock_dir, remove_stale
from ._progress import Progress

__all__ = ["ReproduceConfig", "reproduce", "MARKER", "OutputError"]

#: File that marks a directory as written by :func:`reproduce` (so it may be replaced).
MARKER = ".wheelflat-reproduce"

FLAT_KINDS = ("fresh", "rounded", "intermediate")
CASES = ("A", "B")
#: Paper, Section 6: Fig. 8 at 50 km/h; Fig. 11 at 40 km/h (fresh) and 70 km/h (rounded).
FIG8_SPEED_KMH = 50.0
FIG11_SPEEDS_KMH = {"fresh": 40.0, "rounded": 70.0}


class OutputError(ValueError):
    """The output directory cannot be used (not writable, or not ours to replace)."""


@dataclass
class ReproduceConfig:
    """Settings of a reproduction run. Lengths in m, forces in N, speeds in km/h.

    ``quick`` selects the coarser defaults (speed step 10 km/h, smaller tables); any of
    ``speeds_kmh``, ``kalker_speeds_kmh`` (default: every 10 km/h, quick: every 40 km/h),
    ``positions``, ``forces`` given explicitly wins over both. ``with_kalker``:
    True adds the in-loop Kalker contact to Figs. 9 and 10 (an error if this build cannot), False
    leaves it out, None adds it when available. ``jobs``: parallel simulations (default: the
    number of CPUs). ``cache_dir``: where contact tables are looked up and stored (default: the
    ``tables/`` folder of the previous output in ``out``).
    """

    out: Path = Path("wheelflat-out")
    quick: bool = False
    with_kalker: bool | None = None
    jobs: int | None = None
    cache_dir: Path | None = None
    speeds_kmh: Sequence[float] | None = None
    kalker_speeds_kmh: Sequence[float] | None = None
    positions: Sequence[float] | None = None
    forces: Sequence[float] | None = None
    grid: tuple[int, int] = (50, 50)
    flat_length: float = 0.05
    wheel_radius: float = 0.5
    rail_radius: float = 0.3
    progress: bool | None = None
    verbose: bool = True

    def resolved(self) -> dict[str, Any]:
        """The effective settings (defaults filled in)."""
        step = 10.0 if self.quick else 5.0
        # the in-loop Kalker runs cost several Hertz runs each: a coarser speed step
        kstep = 40.0 if self.quick else 10.0
        speeds = (
            list(self.speeds_kmh)
            if self.speeds_kmh is not None
            else list(np.arange(10.0, 200.0 + 0.5 * step, step))
        )
        ksp = (
            list(self.kalker_speeds_kmh)
            if self.kalker_speeds_kmh is not None
            else [s for s in speeds if abs(s / kstep - round(s / kstep)) < 1e-9]
        )
        if self.positions is not None:
            positions = list(self.positions)
        else:
            n = 61 if self.quick else 121
            positions = list(np.linspace(-0.06, 0.06, n))
        if self.forces is not None:
            forces = list(self.forces)
        else:
            n = 10 if self.quick else 20
            forces = list(np.geomspace(10e3, 250e3, n))
        jobs = self.jobs if self.jobs is not None else (os.cpu_count() or 1)
        return {
            "speeds_kmh": [float(s) for s in speeds],
            "kalker_speeds_kmh": [float(s) for s in ksp],
            "positions": [float(p) for p in positions],
            "forces": [float(f) for f in forces],
            "grid": [int(self.grid[0]), int(self.grid[1])],
            "jobs": int(jobs),
        }

    def validate(self) -> None:
        r = self.resolved()
        for name in ("speeds_kmh", "kalker_speeds_kmh"):
            v = np.asarray(r[name])
            if name == "speeds_kmh" and v.size == 0:
                raise ValueError(f"invalid {name}: empty, expected at least one speed in km/h")
            if v.size and (not np.all(np.isfinite(v)) or np.any(v <= 0)):
                bad = v[~(np.isfinite(v) & (v > 0))][0]
                raise ValueError(f"invalid {name}: got {bad!r} km/h, expected speeds > 0")
            if v.size and np.any(v > _max_speed_kmh()):
                raise ValueError(
                    f"invalid {name}: got {float(np.max(v))!r} km/h, expected speeds in "
                    f"(0, {_max_speed_kmh():g}] km/h"
                )
        sp = np.asarray(r["speeds_kmh"])
        for v in r["kalker_speeds_kmh"]:
            if not np.any(np.isclose(sp, v, rtol=0, atol=1e-9)):
                raise ValueError(
                    f"invalid kalker_speeds_kmh: got {v!r} km/h, expected one of the sweep's "
                    "speeds (the Kalker peaks are compared with the Hertz and table ones there)"
                )
        f = np.asarray(r["forces"])
        if f.size < 2 or np.any(f <= 0) or np.any(np.diff(f) <= 0):
            raise ValueError(
                "invalid forces: expected at least 2 strictly increasing forces > 0 (N)"
            )
        p = np.asarray(r["positions"])
        if p.size < 3 or np.any(np.diff(p) <= 0):
            raise ValueError("invalid positions: expected at least 3 strictly increasing (m)")
        if r["jobs"] < 1:
            raise ValueError(f"invalid jobs: got {r['jobs']!r}, expected an integer >= 1")
        for name in ("flat_length", "wheel_radius", "rail_radius"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"invalid {name}: got {v!r}, expected a length > 0 (m)")


# ---------------------------------------------------------------------------------------------
# Output directory: write beside it, rename into place at the end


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


# ---------------------------------------------------------------------------------------------
# Small helpers


class _Log:
    def __init__(self, verbose: bool) -> None:
        self.verbose = verbose
        self.t0 = time.perf_counter()

    def __call__(self, msg: str) -> None:
        if self.verbose:
            t = time.perf_counter() - self.t0
            sys.stderr.write(f"[{t:6.1f} s] {msg}\n")
            sys.stderr.flush()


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


def table_key(flat, positions, forces, grid, material: dict[str, float], tol: float) -> str:
    """Content hash of everything a contact table depends on (16 hex digits)."""
    doc = {
        "flat": flat.params(),
        "positions": [repr(float(p)) for p in positions],
        "forces": [repr(float(f)) for f in forces],
        "grid": list(grid),
        "material": {k: repr(float(v)) for k, v in sorted(material.items())},
        "tol": repr(float(tol)),
        "version": _core.__version__,
    }
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def make_flats(length: float = 0.05, wheel_radius: float = 0.5, rail_radius: float = 0.3):
    """The paper's three flats: fresh (Lo), rounded (eq. 7) and intermediate, same depth."""
    from .geometry import FreshFlat, IntermediateFlat, RoundedFlat

    fresh = FreshFlat(length=length, wheel_radius=wheel_radius, rail_radius=rail_radius)
    return {
        "fresh": fresh,
        "rounded": RoundedFlat.from_fresh(fresh),
        "intermediate": IntermediateFlat.from_fresh(fresh),
    }


def make_tracks():
    from .dynamics import Track

    return {"A": Track.case_a(), "B": Track.case_b()}


def get_table(
    flat,
    positions,
    forces,
    grid,
    *,
    cache_dirs: Sequence[Path],
    store_dir: Path | None,
    progress: bool | None = None,
    tol: float = 1e-8,
    fill_dirs: Sequence[Path] = (),
    log: Callable[[str], None] | None = None,
    on_reuse: Callable[[Path], None] | None = None,
) -> tuple[Any, str, bool]:
    """The contact table of ``flat``: loaded from the first cache directory that has a valid
    copy (by content hash), else computed. Stored in ``store_dir`` and in every ``fill_dirs``
    directory (a shared cache) that does not hold a valid copy yet, atomically, replacing a
    damaged one. Returns (table, file name, reused).

    A file under the table's name that cannot be used (truncated, empty, invalid, or computed for
    something else) is never used: it is reported through ``log`` (a ``UserWarning`` without
    one) and the table recomputed. ``on_reuse(path)`` is told the file a reused table was read
    from."""
    from .tables import contact_table

    mat = _mat()
    key = table_key(flat, positions, forces, grid, mat, tol)
    name = f"{flat.kind}-{key}.npz"
    say = log if log is not None else (lambda msg: warnings.warn(msg, stacklevel=3))
    checked: dict[Path, bool] = {}  # cache file -> holds this table
    table = None
    for d in cache_dirs:
        p = Path(d) / name
        if not os.path.lexists(p):
            continue
        t, problem = _cached_table(p, flat, mat, positions, forces)
        checked[p] = t is not None
        if t is not None:
            table = t
            if on_reuse is not None:
                on_reuse(p)
            break
        say(f"cached contact table {str(p)!r} is unusable ({problem}); recomputing it")
    reused = table is not None
    if table is None:
        table = contact_table(flat, positions, forces, grid=tuple(grid), tol=tol, progress=progress)
    for d in [*([store_dir] if store_dir is not None else []), *fill_dirs]:
        d = Path(d)
        target = d / name
        remove_stale(d)  # temporaries of killed writers (see _files)
        good = checked.get(target)
        if good is None and os.path.lexists(target):
            good = _cached_table(target, flat, mat, positions, forces)[0] is not None
        if not good:
            d.mkdir(parents=True, exist_ok=True)
            table.save(target)  # written whole or not at all, replacing a damaged file
    return table, name, reused


def _cached_table(path: Path, flat, mat, positions, forces) -> tuple[Any, str]:
    """The table in ``path`` if it is a valid table of exactly this flat, material, positions
    and forces, else (None, what is wrong)."""
    from .tables import ContactTable

    try:
        t = ContactTable.load(path, flat=flat, E=mat["E"], nu=mat["nu"])
    except (ValueError, OSError) as e:
        # the path is in the message that reports the problem
        return None, _one_line(e).removeprefix(f"invalid table file {str(path)!r}: ")
    if not (
        np.array_equal(t.positions, np.asarray(positions))
        and np.array_equal(t.forces, np.asarray(forces))
    ):
        return None, "it holds other positions or forces"
    return t, ""


def _run_parallel(
    jobs: list[tuple[Any, ...]], fn: Callable[..., Any], workers: int, desc: str, progress
) -> list[Any]:
    """``fn(*job)`` for every job on a thread pool (the core releases the GIL), in job order."""
    out: list[Any] = [None] * len(jobs)
    with Progress(len(jobs), desc=desc, enabled=progress) as bar:
        if workers == 1 or len(jobs) <= 1:
            for i, j in enumerate(jobs):
                out[i] = fn(*j)
                bar.update()
        else:
            with ThreadPoolExecutor(max_workers=workers) as ex:
                futs = {ex.submit(fn, *j): i for i, j in enumerate(jobs)}
                try:
                    for fut in as_completed(futs):
                        out[futs[fut]] = fut.result()
                        bar.update()
                except BaseException:
                    for f in futs:
                        f.cancel()
                    raise
    return out


def _collect(jobs, results, peaks: dict, lost: dict, s_peak: dict) -> None:
    """Adds each curve of ``(case, flat, contact, speed)`` jobs to the peak force, lost-contact
    and peak-position arrays (NaN for a run that failed)."""
    new: dict[tuple[str, str, str], list[tuple[float, float, float]]] = {}
    for (c, k, m, _v), r in zip(jobs, results, strict=True):
        if isinstance(r, Exception):
            row = (float("nan"),) * 3
        else:
            row = (r.peak_force, r.lost_contact_duration, position_at(r, r.peak_time))
        new.setdefault((c, k, m), []).append(row)
    for key, rows in new.items():
        a = np.asarray(rows, dtype=float).reshape(-1, 3)
        peaks[key], lost[key], s_peak[key] = a[:, 0], a[:, 1], a[:, 2]


def kalker_available() -> bool:
    """Whether this build's :func:`wheelflat_rs.simulate` offers ``contact="kalker"`` (the
    in-loop Kalker solve, configured by its ``kalker_*`` keywords)."""
    import inspect

    from . import dynamics

    params = inspect.signature(dynamics.simulate).parameters
    return any(name.startswith("kalker") for name in params)


def position_at(result: Any, t: float) -> float:
    """Flat position ``s`` (m) at time ``t`` of a run."""
    return float(np.interp(t, np.asarray(result.time), np.asarray(result.flat_position)))


# ---------------------------------------------------------------------------------------------
# Analysis of the results (the paper's qualitative findings, as numbers)


def relative_error(f_hertz: np.ndarray, f_ref: np.ndarray) -> np.ndarray:
    """Eq. 11: ``(F_H - F_NH) / F_NH * 100`` (percent)."""
    f_hertz = np.asarray(f_hertz, dtype=float)
    f_ref = np.asarray(f_ref, dtype=float)
    return (f_hertz - f_ref) / f_ref * 100.0


def history_agreement(
    t: np.ndarray,
    s: np.ndarray,
    f_h: np.ndarray,
    f_nh: np.ndarray,
    support: float,
    static: float,
    settle: float = 0.01,
    margin: float = 0.01,
) -> dict[str, float]:
    """How closely two force histories of the same run agree away from the impact.

    The impact window is from when the flat's support, grown by ``margin`` (m) for the size of
    the contact patch (``|s| <= support/2 + margin``), reaches the contact until ``settle`` s
    after it has left; outside it the largest difference is compared
    with the largest difference inside it, both relative to the static load."""
    t = np.asarray(t)
    s = np.asarray(s)
    # the flat changes the contact from about one contact half-length before its support
    on = np.abs(s) <= 0.5 * support + margin
    if not np.any(on):
        return {"impact_diff": 0.0, "outside_diff": 0.0, "outside_rms_diff": 0.0}
    t_in, t_out = float(t[on][0]), float(t[on][-1])
    impact = (t >= t_in) & (t <= t_out + settle)
    d = np.abs(np.asarray(f_h) - np.asarray(f_nh)) / static
    outside = ~impact
    return {
        "impact_diff": float(np.max(d[impact])),
        "outside_diff": float(np.max(d[outside])) if np.any(outside) else 0.0,
        "outside_rms_diff": float(np.sqrt(np.mean(d[outside] ** 2))) if np.any(outside) else 0.0,
    }


def table_findings(tables: dict[str, Any], hertz_approach_100kn: float) -> dict[str, Any]:
    """Fitted exponents and softness of the tables: the paper's Section 5 statements."""
    from .contact import hertz as hertz_solution
    from .plotting import approach_at_force

    out: dict[str, Any] = {}
    for kind, t in tables.items():
        ft = t.fit()
        support = float(t.flat_params.get("length") or 0.0)
        # far from the flat: its support stays out of the largest Hertz contact of the table
        # (semi-axis along x at the largest force, with a 20 % margin)
        fp = t.flat_params
        a_max = hertz_solution(float(t.forces[-1]), fp["wheel_radius"], fp["rail_radius"]).a
        far = np.abs(t.positions) >= 0.5 * support + 1.2 * a_max
        i0 = int(np.argmin(np.abs(t.positions)))
        d100 = approach_at_force(t, 100e3)
        ratio = d100 / hertz_approach_100kn
        imax = int(np.argmax(ratio))
        out[kind] = {
            "a_far_min": float(np.min(ft.a[far])) if np.any(far) else float("nan"),
            "a_far_max": float(np.max(ft.a[far])) if np.any(far) else float("nan"),
            "a_centre": float(ft.a[i0]),
            "a_min": float(np.min(ft.a)),
            "position_a_min": float(t.positions[int(np.argmin(ft.a))]),
            "fit_rms_max": float(np.max(ft.rms)),
            "approach_ratio_max": float(ratio[imax]),
            "position_approach_ratio_max": float(t.positions[imax]),
            "approach_ratio_centre": float(ratio[i0]),
            "approach_ratio_far": float(np.median(ratio[far])) if np.any(far) else float("nan"),
        }
    return out


def sweep_findings(
    peaks: dict[tuple[str, str, str], np.ndarray],
    speeds: np.ndarray,
    s_peak: dict[tuple[str, str, str], np.ndarray] | None = None,
    tables: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Largest errors per flat and case and where Hertz under- or overestimates (eq. 11)."""
    out: dict[str, Any] = {}
    n_over = n_all = 0
    for case in CASES:
        for kind in ("fresh", "rounded"):
            h = peaks.get((case, kind, "hertz"))
            nh = peaks.get((case, kind, "table"))
            if h is None or nh is None:
                continue
            eps = relative_error(h, nh)
            i = int(np.argmax(np.abs(eps)))
            under = speeds[eps < 0]
            n_over += int(np.sum(eps > 0))
            n_all += eps.size
            out[f"{kind}/{case}"] = {
                "max_abs_error_pct": float(eps[i]),
                "speed_max_abs_error_kmh": float(speeds[i]),
                "max_error_pct": float(np.max(eps)),
                "speed_max_error_kmh": float(speeds[int(np.argmax(eps))]),
                "min_error_pct": float(np.min(eps)),
                "speed_min_error_kmh": float(speeds[int(np.argmin(eps))]),
                "fraction_hertz_higher": float(np.mean(eps > 0)),
                "speeds_hertz_lower_kmh": [float(v) for v in under],
                "peak_table_max_kn": float(np.max(nh) / 1e3),
                "peak_hertz_max_kn": float(np.max(h) / 1e3),
            }
            if s_peak is not None and (case, kind, "table") in s_peak:
                sp = s_peak[(case, kind, "table")]
                entry = out[f"{kind}/{case}"]
                entry["flat_position_at_peak_mm"] = [float(x * 1e3) for x in sp]
                if under.size:
                    sel = sp[eps < 0]
                    entry["hertz_lower_position_mm"] = [
                        float(np.min(sel) * 1e3),
                        float(np.max(sel) * 1e3),
                    ]
                    if tables is not None and kind in tables:
                        from .plotting import approach_at_force

                        t = tables[kind]
                        d = approach_at_force(t, 100e3)
                        far = d[np.argmax(np.abs(t.positions))]
                        ratio = np.interp(sel, t.positions, d) / far
                        entry["hertz_lower_approach_ratio"] = [
                            float(np.min(ratio)),
                            float(np.max(ratio)),
                        ]
    out["overall_fraction_hertz_higher"] = n_over / n_all if n_all else float("nan")
    return out


# ---------------------------------------------------------------------------------------------
# The pipeline


@dataclass
class _Step:
    name: str
    seconds: float
    detail: str = ""


@dataclass
class _State:
    cfg: ReproduceConfig
    res: dict[str, Any]
    root: Path
    log: _Log
    steps: list[_Step] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)

    @property
    def fig(self) -> Path:
        return self.root / "figures"

    @property
    def data(self) -> Path:
        return self.root / "data"

    @contextlib.contextmanager
    def step(self, name: str):
        self.log(f"{name} ...")
        t0 = time.perf_counter()
        holder = {"detail": ""}
        yield holder
        dt = time.perf_counter() - t0
        self.steps.append(_Step(name, dt, holder["detail"]))
        extra = f" ({holder['detail']})" if holder["detail"] else ""
        self.log(f"{name}: done in {dt:.1f} s{extra}")


def reproduce(config: ReproduceConfig | None = None) -> dict[str, Any]:
    """Runs the whole reproduction into ``config.out``; returns the summary (also written as
    ``summary.json``). Raises ``ValueError`` (``OutputError``) for bad settings or an output
    directory that cannot be written, before any computation."""
    cfg = config or ReproduceConfig()
    cfg.validate()
    out = Path(cfg.out).absolute()
    _check_out(out)
    res = cfg.resolved()
    want_kalker = cfg.with_kalker
    have_kalker = kalker_available()
    if want_kalker and not have_kalker:
        raise ValueError(
            "invalid --with-kalker: this build has no in-loop Kalker contact (use --no-kalker)"
        )
    use_kalker = have_kalker if want_kalker is None else bool(want_kalker)
    log = _Log(cfg.verbose)
    _remove_stale_runs(out, log)
    tmp = _make_tmp(out)
    lock = lock_dir(tmp)  # held until the directory is in place or gone (see _files)
    t_start = time.perf_counter()
    try:
        st = _State(cfg, res, tmp, log)
        for d in (st.fig, st.data, tmp / "tables"):
            d.mkdir()
        st.log(f"writing into {out} (quick={cfg.quick}, jobs={res['jobs']}, kalker={use_kalker})")
        _run_pipeline(st, out, use_kalker, have_kalker)
        total = time.perf_counter() - t_start
        st.summary["total_seconds"] = total
        st.summary["steps"] = [asdict(s) for s in st.steps]
        with open(tmp / "summary.json", "w", encoding="utf-8") as fh:
            json.dump(_finite(st.summary), fh, indent=2, sort_keys=True, default=_json_default)
        from .report import write_report

        # the report is the last file: a directory with a report.md is complete
        write_report(tmp / "report.md", st.summary)
        (tmp / MARKER).write_text(f"wheelflat_rs {_core.__version__}\n", encoding="utf-8")
        _swap_into_place(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        if lock is not None:
            os.close(lock)
    st.log(f"done in {total:.1f} s: {out / 'report.md'}")
    return st.summary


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


def _run_pipeline(st: _State, out: Path, use_kalker: bool, have_kalker: bool) -> None:
    """Every step of the study in turn, each writing its figures and data and filling the
    summary; the steps are those of the progress output and the report's timings."""
    st.summary["settings"] = {
        **st.res,
        "quick": st.cfg.quick,
        "kalker": use_kalker,
        "kalker_available": have_kalker,
        "flat_length": st.cfg.flat_length,
        "wheel_radius": st.cfg.wheel_radius,
        "rail_radius": st.cfg.rail_radius,
        "version": _core.__version__,
    }
    flats = _step_geometry(st)
    tables = _step_tables(st, flats, out)
    _step_contact_figures(st, tables)
    runner = _Runner.build(st, flats, tables)
    _step_histories(st, runner)
    sweep = _step_speed_sweep(st, runner)
    if use_kalker and sweep.kalker_speeds.size:
        _step_kalker_sweep(st, runner, sweep)
    _step_sweep_figures(st, sweep, tables, use_kalker)
    st.summary["checks"] = checks(st.summary)


def _step_geometry(st: _State) -> dict[str, Any]:
    """Fig. 2: the three flats' irregularities."""
    from . import plotting

    cfg, summary = st.cfg, st.summary
    with st.step("geometry (Fig. 2)") as h:
        flats = make_flats(cfg.flat_length, cfg.wheel_radius, cfg.rail_radius)
        fig = plotting.irregularity_figure(
            {
                f"fresh, Lo = {flats['fresh'].length * 1e3:.1f} mm": flats["fresh"],
                f"rounded, L = {flats['rounded'].length * 1e3:.1f} mm": flats["rounded"],
                f"intermediate, L = {flats['intermediate'].length * 1e3:.1f} mm": flats[
                    "intermediate"
                ],
            }
        )
        _save(fig, st.fig / "fig02_irregularity.png")
        half = 0.75 * max(f.length for f in flats.values())
        s = np.linspace(-half, half, 1201)
        r = {k: np.asarray(f.irregularity(s)) for k, f in flats.items()}
        write_csv(
            st.data / "fig02_irregularity.csv",
            ["s_mm", *[f"r_{k}_mm" for k in flats]],
            zip(s * 1e3, *[r[k] * 1e3 for k in flats], strict=True),
        )
        summary["flats"] = {k: f.params() for k, f in flats.items()}
        summary["flats_derived"] = {
            k: {"depth_mm": f.depth * 1e3, "length_mm": f.length * 1e3} for k, f in flats.items()
        }
        h["detail"] = "3 flats"
    return flats


def _table_caches(cache_dir: Path | None, out: Path) -> list[Path]:
    """Where the contact tables are looked up, in order: the shared cache, then the tables of
    the previous output in ``out``."""
    return [*([Path(cache_dir)] if cache_dir is not None else []), out / "tables"]


def _step_tables(st: _State, flats: dict[str, Any], out: Path) -> dict[str, Any]:
    """The three contact tables: reused from a cache or computed (Kalker's normal problem)."""
    cfg, res = st.cfg, st.res
    with st.step("contact tables (Kalker, 3 flats)") as h:
        caches = _table_caches(cfg.cache_dir, out)
        tables: dict[str, Any] = {}
        reused: list[bool] = []
        names: list[str] = []
        for kind, flat in flats.items():
            t0 = time.perf_counter()
            table, name, was_reused = get_table(
                flat,
                res["positions"],
                res["forces"],
                res["grid"],
                cache_dirs=caches,
                store_dir=st.root / "tables",
                progress=cfg.progress,
                # keep the shared cache filled too
                fill_dirs=[Path(cfg.cache_dir)] if cfg.cache_dir is not None else [],
                log=lambda msg: st.log(f"  {msg}"),
            )
            tables[kind] = table
            reused.append(was_reused)
            names.append(name)
            st.log(
                f"  {kind} table {len(res['positions'])} x {len(res['forces'])}: "
                f"{'reused ' + name if was_reused else 'computed'} "
                f"({time.perf_counter() - t0:.1f} s)"
            )
        st.summary["tables"] = {
            k: {"file": f"tables/{n}", "reused": r}
            for k, n, r in zip(tables, names, reused, strict=True)
        }
        h["detail"] = f"{sum(reused)} reused, {len(reused) - sum(reused)} computed"
    return tables


def _step_contact_figures(st: _State, tables: dict[str, Any]) -> None:
    """Figs. 5, 6, 7 and the eq. 10 fit, with the Hertz reference and the table findings."""
    from . import plotting
    from .contact import hertz as hertz_solution

    cfg, summary = st.cfg, st.summary
    with st.step("contact figures (Figs. 5, 6, 7, fit)") as h:
        hz = hertz_solution(100e3, cfg.wheel_radius, cfg.rail_radius)
        fig = plotting.approach_position_figure(tables, 100e3)
        _save(fig, st.fig / "fig05_approach_100kN.png")
        d100 = {k: plotting.approach_at_force(t, 100e3) for k, t in tables.items()}
        pos = tables["fresh"].positions
        write_csv(
            st.data / "fig05_approach_100kN.csv",
            ["s_mm", *[f"approach_{k}_um" for k in tables], "approach_hertz_um"],
            zip(
                pos * 1e3,
                *[d100[k] * 1e6 for k in tables],
                np.full(pos.shape, hz.approach * 1e6),
                strict=True,
            ),
        )
        for num, kind in (("06", "fresh"), ("07", "rounded")):
            t = tables[kind]
            fig = plotting.table_figure(t, title=f"Fig. {int(num)}: approach of the {kind} flat")
            _save(fig, st.fig / f"fig{num}_table_{kind}.png")
            fig = plotting.table_map_figure(
                t, title=f"Fig. {int(num)}: approach of the {kind} flat (map)"
            )
            _save(fig, st.fig / f"fig{num}_map_{kind}.png")
            rows = []
            for i, p in enumerate(t.positions):
                for j, f in enumerate(t.forces):
                    rows.append(
                        (
                            p * 1e3,
                            f / 1e3,
                            t.approach[i, j] * 1e6,
                            t.contact_area[i, j] * 1e6,
                            t.peak_pressure[i, j] / 1e6,
                        )
                    )
            write_csv(
                st.data / f"fig{num}_table_{kind}.csv",
                ["s_mm", "force_kN", "approach_um", "contact_area_mm2", "peak_pressure_MPa"],
                rows,
            )
        fig = plotting.fit_figure(tables)
        _save(fig, st.fig / "fit_a_K.png")
        fits = {k: t.fit() for k, t in tables.items()}
        write_csv(
            st.data / "fit_a_K.csv",
            [
                "s_mm",
                *[c for k in tables for c in (f"a_{k}", f"K_{k}_N_per_m^a", f"rms_{k}")],
            ],
            zip(
                pos * 1e3,
                *[c for k in tables for c in (fits[k].a, fits[k].K, fits[k].rms)],
                strict=True,
            ),
        )
        summary["hertz"] = {
            "approach_100kN_um": hz.approach * 1e6,
            "stiffness_constant": hz.stiffness_constant,
            "a_mm": hz.a * 1e3,
            "b_mm": hz.b * 1e3,
            "p0_MPa": hz.p0 / 1e6,
        }
        summary["table_findings"] = table_findings(tables, hz.approach)
        h["detail"] = "7 figures"


@dataclass
class _Runner:
    """One simulation of the study: ``runner(case, flat kind, contact, speed in km/h)``."""

    tracks: dict[str, Any]
    vehicle: Any
    flats: dict[str, Any]
    tables: dict[str, Any]
    workers: int
    progress: bool | None

    @classmethod
    def build(cls, st: _State, flats: dict[str, Any], tables: dict[str, Any]) -> _Runner:
        """The tracks (modes built once, before the threads) and vehicle, recorded in the
        summary."""
        from .dynamics import Vehicle

        tracks = make_tracks()
        vehicle = Vehicle.default()
        st.summary["tracks"] = {c: t.to_toml() for c, t in tracks.items()}
        st.summary["vehicle"] = vehicle.to_dict()
        st.summary["flat_rail_position"] = {c: t.default_flat_position() for c, t in tracks.items()}
        for t in tracks.values():
            t.model()
        return cls(tracks, vehicle, flats, tables, st.res["jobs"], st.cfg.progress)

    def __call__(self, case: str, kind: str, contact: str, v: float):
        from .dynamics import simulate

        t0 = time.perf_counter()
        kw: dict[str, Any] = {}
        if contact == "table":
            kw["table"] = self.tables[kind]
        r = simulate(
            self.tracks[case], self.vehicle, self.flats[kind], speed_kmh=v, contact=contact, **kw
        )
        r.wall_time = time.perf_counter() - t0  # type: ignore[attr-defined]
        return r

    def or_error(self, case: str, kind: str, contact: str, v: float):
        """The run, or its error: a failed in-loop solve loses one point of the third curve,
        not the study."""
        try:
            return self(case, kind, contact, v)
        except _core.WheelflatError as e:
            return e

    def parallel(self, jobs: list[tuple[Any, ...]], desc: str, fn=None) -> list[Any]:
        return _run_parallel(jobs, fn or self, self.workers, desc, self.progress)


def _step_histories(st: _State, runner: _Runner) -> None:
    """Figs. 8 and 11: force histories, and how Hertz and the table agree away from the impact."""
    from . import plotting_dynamics

    summary = st.summary
    with st.step("simulations: force histories (Figs. 8, 11)") as h:
        jobs = [(c, k, "table", FIG8_SPEED_KMH) for c in CASES for k in FLAT_KINDS]
        jobs += [
            (c, k, m, v)
            for c in CASES
            for k, v in FIG11_SPEEDS_KMH.items()
            for m in ("hertz", "table")
        ]
        results = runner.parallel(jobs, "histories")
        hist = dict(zip(jobs, results, strict=True))
        fig8 = {(c, k): hist[(c, k, "table", FIG8_SPEED_KMH)] for c in CASES for k in FLAT_KINDS}
        fig11 = {
            (c, k, m): hist[(c, k, m, v)]
            for c in CASES
            for k, v in FIG11_SPEEDS_KMH.items()
            for m in ("hertz", "table")
        }
        _save(plotting_dynamics.fig8_figure(fig8, FIG8_SPEED_KMH), st.fig / "fig08_force_50kmh.png")
        _save(
            plotting_dynamics.fig11_figure(fig11, FIG11_SPEEDS_KMH),
            st.fig / "fig11_force_histories.png",
        )
        plotting_dynamics.write_histories_csv(
            st.data / "fig08_force_50kmh.csv",
            [((c, k, "table", FIG8_SPEED_KMH), r) for (c, k), r in fig8.items()],
        )
        plotting_dynamics.write_histories_csv(
            st.data / "fig11_force_histories.csv",
            [((c, k, m, FIG11_SPEEDS_KMH[k]), r) for (c, k, m), r in fig11.items()],
        )
        agree: dict[str, Any] = {}
        for c in CASES:
            for k, v in FIG11_SPEEDS_KMH.items():
                rh, rt = fig11[(c, k, "hertz")], fig11[(c, k, "table")]
                agree[f"{k}/{c}"] = {
                    "speed_kmh": v,
                    **history_agreement(
                        rh.time,
                        rh.flat_position,
                        rh.force,
                        rt.force,
                        runner.flats[k].length,
                        float(rh.static_force[rh.settings["flat_wheel"]]),
                    ),
                    "peak_hertz_kN": rh.peak_force / 1e3,
                    "peak_table_kN": rt.peak_force / 1e3,
                }
        summary["history_agreement"] = agree
        summary["fig8_peaks_kN"] = {f"{k}/{c}": r.peak_force / 1e3 for (c, k), r in fig8.items()}
        summary["static_force_kN"] = {
            c: float(fig8[(c, "fresh")].static_force[0]) / 1e3 for c in CASES
        }
        h["detail"] = f"{len(jobs)} runs"


@dataclass
class _Sweep:
    """Peak force, loss of contact and flat position at the peak per (case, flat, contact)
    curve, over ``speeds`` (``kalker_speeds`` for the Kalker curves)."""

    speeds: np.ndarray
    kalker_speeds: np.ndarray
    peaks: dict[tuple[str, str, str], Any] = field(default_factory=dict)
    lost: dict[tuple[str, str, str], Any] = field(default_factory=dict)
    s_peak: dict[tuple[str, str, str], Any] = field(default_factory=dict)

    def collect(self, jobs, results) -> None:
        _collect(jobs, results, self.peaks, self.lost, self.s_peak)


def _step_speed_sweep(st: _State, runner: _Runner) -> _Sweep:
    """The Hertz and table runs of Figs. 9 and 10 at every speed."""
    sweep = _Sweep(np.asarray(st.res["speeds_kmh"]), np.asarray(st.res["kalker_speeds_kmh"]))
    with st.step("simulations: peak force vs speed (Figs. 9, 10)") as h:
        jobs = [
            (c, k, m, float(v))
            for c in CASES
            for k in ("fresh", "rounded")
            for m in ("hertz", "table")
            for v in sweep.speeds
        ]
        results = runner.parallel(jobs, "speed sweep")
        sweep.collect(jobs, results)
        st.summary["sim_wall_time_median_s"] = float(np.median([r.wall_time for r in results]))
        h["detail"] = f"{len(jobs)} runs"
    return sweep


def _step_kalker_sweep(st: _State, runner: _Runner, sweep: _Sweep) -> None:
    """The in-loop Kalker runs of Figs. 9 and 10 (a third curve, at ``kalker_speeds``)."""
    with st.step("simulations: in-loop Kalker contact (Figs. 9, 10)") as h:
        jobs = [
            (c, k, "kalker", float(v))
            for c in CASES
            for k in ("fresh", "rounded")
            for v in sweep.kalker_speeds
        ]
        results = runner.parallel(jobs, "kalker sweep", runner.or_error)
        failures = [
            {"case": c, "flat": k, "speed_kmh": v, "error": _one_line(r)}
            for (c, k, _m, v), r in zip(jobs, results, strict=True)
            if isinstance(r, Exception)
        ]
        sweep.collect(jobs, results)
        st.summary["kalker_failures"] = failures
        h["detail"] = f"{len(jobs)} runs" + (f", {len(failures)} failed" if failures else "")


def _step_sweep_figures(
    st: _State, sweep: _Sweep, tables: dict[str, Any], use_kalker: bool
) -> None:
    """Figs. 9 and 10, their data, and the sweep's findings."""
    from . import plotting_dynamics

    summary = st.summary
    speeds, kalker_speeds, peaks = sweep.speeds, sweep.kalker_speeds, sweep.peaks
    with st.step("sweep figures (Figs. 9, 10)") as h:
        _save(
            plotting_dynamics.fig9_figure(speeds, peaks, kalker_speeds if use_kalker else None),
            st.fig / "fig09_peak_force.png",
        )
        _save(
            plotting_dynamics.fig10_figure(speeds, peaks, kalker_speeds if use_kalker else None),
            st.fig / "fig10_relative_error.png",
        )
        _write_fig09_csv(st.data / "fig09_peak_force.csv", sweep)
        _write_fig10_csv(st.data / "fig10_relative_error.csv", sweep, use_kalker)
        summary["sweep_findings"] = sweep_findings(peaks, speeds, sweep.s_peak, tables)
        if use_kalker:
            summary["kalker_findings"] = _kalker_findings(sweep)
        summary["peaks_kN"] = {f"{k}/{c}/{m}": (v / 1e3).tolist() for (c, k, m), v in peaks.items()}
        h["detail"] = "2 figures"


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


def _kalker_findings(sweep: _Sweep) -> dict[str, Any]:
    """Largest differences of the table and Hertz peaks from the in-loop Kalker ones."""
    speeds, kalker_speeds, peaks = sweep.speeds, sweep.kalker_speeds, sweep.peaks
    kd = {}
    for c in CASES:
        for k in ("fresh", "rounded"):
            kal = peaks.get((c, k, "kalker"))
            if kal is None:
                continue
            idx = [int(np.argmin(np.abs(speeds - v))) for v in kalker_speeds]
            e = relative_error(peaks[(c, k, "table")][idx], kal)
            eh = relative_error(peaks[(c, k, "hertz")][idx], kal)
            ok = np.isfinite(e)
            if not np.any(ok):
                continue
            i = int(np.nanargmax(np.abs(e)))
            j = int(np.nanargmax(np.abs(eh)))
            kd[f"{k}/{c}"] = {
                "max_abs_table_vs_kalker_pct": float(e[i]),
                "speed_kmh": float(kalker_speeds[i]),
                "max_abs_hertz_vs_kalker_pct": float(eh[j]),
                "speed_hertz_kmh": float(kalker_speeds[j]),
                "runs": int(np.sum(ok)),
            }
    return kd


def _max_speed_kmh() -> float:
    from .dynamics import MAX_SPEED

    return MAX_SPEED * 3.6


def _one_line(e: BaseException) -> str:
    return " ".join((str(e) or e.__class__.__name__).split())


def _mat() -> dict[str, float]:
    """The built-in material (steel on steel), as the tables record it."""
    from .tables import _material

    return _material(210e9, 0.3, None, None)


def checks(summary: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The paper's qualitative findings, each as (holds, what was measured)."""
    tf = summary["table_findings"]
    sf = summary["sweep_findings"]
    ha = summary["history_agreement"]
    out: dict[str, dict[str, Any]] = {}
    far = [(k, v["a_far_min"], v["a_far_max"]) for k, v in tf.items()]
    out["a_far_is_1.5"] = {
        "holds": all(abs(lo - 1.5) <= 0.01 and abs(hi - 1.5) <= 0.01 for _, lo, hi in far),
        "measured": "; ".join(f"{k}: a in [{lo:.4f}, {hi:.4f}]" for k, lo, hi in far),
        "paper": "a = 1.5 where the flat is out of contact (Hertz)",
    }
    ac = tf["fresh"]["a_centre"]
    out["a_centre_fresh_near_1"] = {
        "holds": bool(ac < 1.2),
        "measured": f"fresh flat centred: a = {ac:.3f}",
        "paper": "a tends to 1 with the flat on the rail, especially for fresh flats",
    }
    soft = {k: v["approach_ratio_max"] for k, v in tf.items()}
    out["edge_softer_than_hertz"] = {
        "holds": all(r > 1.0 for r in soft.values()),
        "measured": "; ".join(
            f"{k}: approach at 100 kN up to {100 * (r - 1):+.1f} % vs Hertz at s = "
            f"{1e3 * tf[k]['position_approach_ratio_max']:+.1f} mm"
            for k, r in soft.items()
        ),
        "paper": "reduced stiffness of the real contact at the flat vertex",
    }
    frac = sf["overall_fraction_hertz_higher"]
    out["hertz_overestimates_most_speeds"] = {
        "holds": bool(frac > 0.5),
        "measured": f"Hertz peak higher at {100 * frac:.0f} % of (speed, flat, case) points; "
        + "; ".join(
            f"{key}: {100 * v['fraction_hertz_higher']:.0f} %"
            for key, v in sf.items()
            if isinstance(v, dict)
        ),
        "paper": "the peak force is overestimated in most of the calculations by Hertz",
    }
    worst = max(v["outside_diff"] for v in ha.values())
    worst_in = min(v["impact_diff"] for v in ha.values())
    out["agree_away_from_impact"] = {
        "holds": bool(worst < 0.05 and worst < worst_in),
        "measured": "; ".join(
            f"{k}: away {100 * v['outside_diff']:.2f} %, at the impact "
            f"{100 * v['impact_diff']:.1f} % of the static load"
            for k, v in ha.items()
        ),
        "paper": "outside the impact the response hardly depends on the contact model",
    }
    return out
