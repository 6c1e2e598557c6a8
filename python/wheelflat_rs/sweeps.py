"""Speed and parameter sweeps of the vehicle-track model.

:func:`sweep` runs :func:`wheelflat_rs.simulate` over speeds (x contacts, x any other keyword
values) and returns a pandas DataFrame, one row per run, whichever way the runs go: locally on a
thread pool, or, with a ``scheduler`` or a ``store``, on the run engine of
:mod:`wheelflat_rs.distributed` (see :func:`distributed_sweep`, which is
``wheelflat_rs.distributed.sweep``). The frame's ``attrs["units"]`` gives each column's unit.
The ``SweepTable`` that local sweeps returned before is deprecated (see
:class:`wheelflat_rs._sweep_frame.SweepFrame` for the old calls that still work).

This module sits above the model (:mod:`wheelflat_rs.dynamics`) and the run engine: neither of
them imports it.
"""

from __future__ import annotations

import csv
import inspect
import io
import itertools
import os
import pickle
import time as _time
import uuid
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._dynamics_options import as_options
from ._engine import content_key, execute
from ._files import atomic_open
from ._progress import Progress
from .dynamics import Track, Vehicle, _sample_flat, _speed, simulate
from .study import Run, grid_runs

__all__ = ["SweepTable", "sweep", "distributed_sweep", "SampledFlat"]


class SweepTable:
    """Deprecated (:func:`sweep` returns a pandas DataFrame): rows of a sweep, one per run (its
    parameters and outputs), with column access and CSV; :meth:`to_dataframe` gives the frame.

    Columns: ``track``, ``contact``, the ``vary`` parameters, ``speed_kmh`` (km/h),
    ``vehicle``, ``speed`` (m/s), ``peak_force`` (N) and ``peak_time`` (s from the start of the
    run) of the flat wheel, ``peak_time_from_flat`` (s from the flat centre at the contact
    point), its
    ``static_force`` and ``min_force`` (N), ``lost_contact`` (bool) and
    ``lost_contact_duration`` (s), ``rhs_evaluations`` of the integrator and ``wall_time`` (s)
    of the run.
    """

    def __init__(self, rows: list[dict[str, Any]]):
        warnings.warn(
            "SweepTable is deprecated: sweep() returns a pandas DataFrame "
            "(SweepTable(rows).to_dataframe() converts old rows)",
            DeprecationWarning,
            stacklevel=2,
        )
        self.rows = rows

    def to_dataframe(self):
        """The rows as the pandas DataFrame :func:`sweep` returns (units in ``attrs``)."""
        from ._sweep_frame import sweep_frame

        return sweep_frame(self.rows)

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __getitem__(self, i: int) -> dict[str, Any]:
        return self.rows[i]

    @property
    def columns(self) -> list[str]:
        """Column names, in order of first appearance."""
        cols: list[str] = []
        for r in self.rows:
            for k in r:
                if k not in cols:
                    cols.append(k)
        return cols

    def column(self, name: str) -> np.ndarray:
        """One column as an array (numbers as float, others as object)."""
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns are {self.columns}")
        vals = [r.get(name) for r in self.rows]
        if all(isinstance(x, int | float) and not isinstance(x, bool) for x in vals):
            return np.asarray(vals, dtype=float)
        return np.asarray(vals, dtype=object)

    def where(self, **conds: Any) -> SweepTable:
        """Rows whose columns equal the given values."""
        rows = [r for r in self.rows if all(r.get(k) == v for k, v in conds.items())]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            return SweepTable(rows)

    def to_csv(self, path: str | os.PathLike[str] | None = None) -> str:
        """Writes (and returns) the table as CSV."""
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=self.columns, lineterminator="\n")
        w.writeheader()
        for r in self.rows:
            w.writerow(r)
        text = buf.getvalue()
        if path is not None:
            with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
                fh.write(text)
        return text

    def __repr__(self) -> str:
        return f"SweepTable({len(self.rows)} rows, columns={self.columns})"


def sweep(
    track: Track,
    vehicle: Vehicle | None,
    flat: Any,
    speeds_kmh: Sequence[float],
    *,
    contact: str | Sequence[str] = "hertz",
    vary: dict[str, Sequence[Any]] | None = None,
    workers: int | None = None,
    progress: bool | None = None,
    scheduler: Any = None,
    store: str | os.PathLike[str] | None = None,
    **kwargs: Any,
):
    """Runs :func:`simulate` over ``speeds_kmh`` (km/h) (x every ``contact`` given, x every
    combination of the keyword values in ``vary``) on a thread pool (each run releases the GIL),
    with a progress bar on a terminal. Other keywords go to every run: ``simulate``'s (option
    objects such as ``output=Output(...)``, or the flat names of their fields, ``table=``,
    ``rtol=``, ``time_after=``, ..., which here are parameter names, also in ``vary``, and give
    no warning). Returns a
    ``pandas.DataFrame``, one row per run in the order of the arguments whatever the number of
    workers (contact slowest, then ``vary``, speed fastest).

    Columns: ``track``, ``contact``, the ``vary`` parameters, ``speed_kmh`` (km/h),
    ``vehicle`` ("wheelset", "bogie", "full-car", or "matrices" for a Vehicle of the user's
    matrices), ``speed`` (m/s), ``peak_force`` (N) of the flat wheel and its ``peak_time`` (s
    from the start of the run) and ``peak_time_from_flat`` (s from the flat centre at the
    contact point, ``s = 0``), its ``static_force`` and ``min_force`` (N), ``lost_contact``
    (bool) and ``lost_contact_duration`` (s), ``rhs_evaluations`` of the integrator and
    ``wall_time`` (s) of the run. ``df.attrs["units"]`` maps each column to its unit, ``df.attrs
    ["time_reference"]`` each time column to what it counts from. The frame also answers the
    deprecated calls of the ``SweepTable`` returned before (``.rows``, ``.column(name)``,
    ``[i]``, ``.where(column=value)``; see :class:`wheelflat_rs._sweep_frame.SweepFrame`).

    With ``scheduler`` (``"threads"``, ``"processes"``, a ``dask.distributed.Client`` or a
    scheduler address ``"tcp://host:8786"``) or ``store`` (a directory: results written as they
    finish, an interrupted sweep resumed), the runs go through :func:`distributed_sweep`
    (``wheelflat_rs.distributed.sweep``) instead: the same rows and columns, plus ``run_id`` and
    ``run_index``; ``pip install wheelflat_rs[distributed]``."""
    speeds = [float(s) for s in np.asarray(speeds_kmh, dtype=float).ravel()]
    if not speeds:
        raise ValueError("invalid speeds_kmh: empty")
    for s in speeds:
        _speed(None, s)
    contacts = _contact_names(contact)
    vary = dict(vary or {})
    names = list(vary)
    combos = list(itertools.product(*(list(vary[n]) for n in names))) or [()]
    jobs = []
    for c in contacts:
        for combo in combos:
            extra = dict(zip(names, combo, strict=True))
            for s in speeds:
                jobs.append((c, extra, s))
    if workers is None:
        workers = min(len(jobs), os.cpu_count() or 1)
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"invalid workers: got {workers!r}, expected an int >= 1")
    if scheduler is not None or store is not None:
        return distributed_sweep(
            track,
            vehicle,
            flat,
            speeds,
            contact=contacts,
            vary=vary,
            workers=workers,
            progress=progress,
            scheduler=scheduler,
            store=store,
            **kwargs,
        )
    track.model()  # build the shared modes once, before the threads start

    def run(job):
        c, extra, s = job
        return _sweep_row(track, vehicle, flat, c, extra, s, kwargs)

    rows: list[dict[str, Any]] = [None] * len(jobs)  # type: ignore[list-item]
    with Progress(len(jobs), desc="sweep", enabled=progress) as bar:
        if workers == 1:
            for i, j in enumerate(jobs):
                rows[i] = run(j)
                bar.update()
        else:
            ex = ThreadPoolExecutor(max_workers=workers)
            try:
                futs = {ex.submit(run, j): i for i, j in enumerate(jobs)}
                for fut in as_completed(futs):
                    rows[futs[fut]] = fut.result()
                    bar.update()
            except BaseException:
                # Ctrl-C (or a failed run): the queued runs are dropped, the running ones (one
                # per worker) end, and the exception goes on; leaving the pool as a context
                # manager would run every queued run first.
                ex.shutdown(wait=True, cancel_futures=True)
                raise
            ex.shutdown(wait=True)
    from ._sweep_frame import sweep_frame

    return sweep_frame(rows)


def _contact_names(contact: Any) -> list[str]:
    """The contact laws of a sweep, by name (a column of its rows): their settings are keywords
    of the sweep (``table=``, ``k_hertz=``, ``kalker_grid=``, ...)."""
    single = isinstance(contact, str) or not hasattr(contact, "__iter__")
    names = [contact] if single else list(contact)
    for c in names:
        if not isinstance(c, str):
            raise ValueError(
                f"invalid contact: got {c!r}; a sweep takes the names 'hertz', 'table', 'kalker' "
                "(the settings as keywords: table=..., k_hertz=..., kalker_grid=...)"
            )
    return names


def _vehicle_name(vehicle: Any) -> str:
    """How a sweep row names its vehicle: "wheelset" (the paper's, or a Vehicle of its
    parameters), "bogie", "full-car", or "matrices" (a Vehicle of the user's matrices)."""
    if vehicle is None:
        return "wheelset"
    from . import vehicles

    for name, cls in vehicles.KINDS.items():
        if isinstance(vehicle, cls):
            return name
    return "matrices" if getattr(vehicle, "matrices", None) is not None else "wheelset"


def _sweep_row(
    track: Track,
    vehicle: Vehicle | None,
    flat: Any,
    contact: str,
    extra: dict[str, Any],
    speed_kmh: float,
    kwargs: dict[str, Any],
) -> dict[str, Any]:
    """One sweep run: its parameters and outputs (shared by the local and distributed sweeps)."""
    t0 = _time.perf_counter()
    options = as_options({**kwargs, **extra}, contact)
    r = simulate(track, vehicle, flat, speed_kmh=speed_kmh, **options)
    dt = _time.perf_counter() - t0
    fw = r.settings["flat_wheel"]
    row = {"track": track.name, "contact": contact, **extra, "speed_kmh": speed_kmh}
    row["vehicle"] = _vehicle_name(vehicle)
    row.update(
        speed=r.settings["speed"],
        peak_force=r.peak_force,
        peak_time=r.peak_time,
        peak_time_from_flat=r.peak_time_from_flat,
        static_force=float(r.static_force[fw]),
        min_force=float(np.min(r.contact_force[fw])),
        lost_contact=bool(any(w == fw for (w, _, _) in r.lost_contact)),
        lost_contact_duration=r.lost_contact_duration,
        rhs_evaluations=int(r.stats["rhs_evaluations"]),
        wall_time=dt,
    )
    return row


# ---------------------------------------------------------------------------------------------
# Sweeps on the run engine


def _is_plain(value: Any) -> bool:
    return value is None or isinstance(value, bool | int | float | str | np.generic)


class SampledFlat:
    """A flat given by its irregularity sampled on the grid that ``simulate`` evaluates.

    Stands in, on other processes, for a flat object that cannot be pickled: at the sampled
    positions it returns the very values the original flat gave (so results are identical);
    elsewhere it interpolates linearly. ``s`` (flat positions), ``r`` (irregularity),
    ``length`` and ``wheel_radius`` in m.
    """

    def __init__(
        self,
        s: np.ndarray,
        r: np.ndarray,
        length: float,
        wheel_radius: Any,
        rail_radius: Any = None,
    ) -> None:
        self.s, self.r = np.asarray(s, dtype=float), np.asarray(r, dtype=float)
        self.length = length
        if wheel_radius is not None:
            self.wheel_radius = wheel_radius
        if rail_radius is not None:
            # simulate's Hertz constant takes the flat's rail radius
            self.rail_radius = rail_radius

    def irregularity(self, s: Any) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        if s.shape == self.s.shape and np.array_equal(s, self.s):
            return self.r.copy()
        return np.interp(s, self.s, self.r, left=0.0, right=0.0)


def _portable_flat(flat: Any, kwargs: Mapping[str, Any]) -> Any:
    """``flat`` if it pickles (every flat of wheelflat_rs.geometry does), else its sampled
    irregularity."""
    if flat is None:
        return None
    try:
        pickle.dumps(flat, protocol=5)
        return flat
    except Exception:
        pass
    n = kwargs.get(
        "irregularity_samples",
        inspect.signature(simulate).parameters["irregularity_samples"].default,
    )
    wr = kwargs.get("wheel_radius")
    flat_wr = getattr(flat, "wheel_radius", None)
    if wr is None:
        wr = float(flat_wr) if flat_wr is not None else 0.5
    s, r = _sample_flat(flat, n, float(wr))
    return SampledFlat(s, r, float(flat.length), flat_wr, getattr(flat, "rail_radius", None))


@dataclass(frozen=True)
class _SweepSpec:
    """What every run of a sweep shares: sent once to each worker."""

    track: Any
    vehicle: Any
    flat: Any
    kwargs: dict[str, Any]
    objects: dict[str, Any]  # non-scalar values of ``vary``, by a content-hash name


def _sweep_run(params: dict[str, Any], shared: Mapping[str, Any]) -> dict[str, Any]:
    spec: _SweepSpec = shared["sweep"]
    extra = {
        k: (spec.objects[v] if isinstance(v, str) and v in spec.objects else v)
        for k, v in params.items()
        if k not in ("contact", "speed_kmh")
    }
    row = _sweep_row(
        spec.track,
        spec.vehicle,
        spec.flat,
        params["contact"],
        extra,
        params["speed_kmh"],
        spec.kwargs,
    )
    return {k: v for k, v in row.items() if k not in params}


def distributed_sweep(
    track: Any,
    vehicle: Any,
    flat: Any,
    speeds_kmh: Sequence[float],
    *,
    contact: str | Sequence[str] = "hertz",
    vary: Mapping[str, Sequence[Any]] | None = None,
    scheduler: Any = "threads",
    store: str | os.PathLike | None = None,
    workers: int | None = None,
    progress: bool | None = None,
    chunk_size: int | None = None,
    on_error: str = "raise",
    on_chunk: Callable[[int, list[dict[str, Any]]], None] | None = None,
    **kwargs: Any,
):
    """:func:`sweep` on the run engine (``wheelflat_rs.distributed.sweep``): the same runs and
    rows, as a DataFrame.

    The rows are in the order of the local sweep (contact slowest, then ``vary``, speed
    fastest; ``speeds_kmh`` in km/h), with the local sweep's columns (units as there, in
    ``attrs["units"]``) plus ``run_id`` and ``run_index``. The track,
    vehicle, flat and keywords (a contact ``table=`` among them) are sent to each worker once.
    A flat of :mod:`wheelflat_rs.geometry` (a compiled object, not picklable) is rebuilt on each
    worker from its parameters; any other flat that cannot be pickled is sent as its
    irregularity sampled where ``simulate`` samples it (:class:`SampledFlat`; not for
    ``contact="kalker"``, which needs the geometry's 3-D gap). See
    :func:`wheelflat_rs.distributed.execute` for the other arguments (``workers`` is its
    ``max_workers``).
    """
    contacts = _contact_names(contact)
    vary = dict(vary or {})
    objects: dict[str, Any] = {}
    grid: dict[str, list[Any]] = {"contact": contacts}
    for name, values in vary.items():
        if name in ("contact", "speed_kmh"):
            raise ValueError(f"invalid vary: {name!r} has its own argument")
        col = []
        for v in values:
            if _is_plain(v):
                col.append(v)
            else:
                key = f"{name}:{_identify(v, f'vary[{name!r}]', store)}"
                objects[key] = v
                col.append(key)
        grid[name] = col
    grid["speed_kmh"] = [float(v) for v in speeds_kmh]
    local = scheduler in (None, "threads")
    portable = _portable_flat(flat, kwargs)
    spec = _SweepSpec(track, vehicle, flat if local else portable, dict(kwargs), objects)
    fp = _SweepSpec(track, vehicle, portable, dict(kwargs), {})
    context = _identify(fp, "the track, vehicle, flat and keywords", store)
    runs = [
        Run(r.run_id, r.index, r.params, ("sweep",)) for r in grid_runs({}, grid, context=context)
    ]
    if hasattr(track, "model"):
        track.model()  # build the modes once here (threads share them; checks the track early)
    df = execute(
        runs,
        _sweep_run,
        scheduler=scheduler,
        store=store,
        shared={"sweep": spec},
        chunk_size=chunk_size,
        max_workers=workers,
        on_error=on_error,
        on_chunk=on_chunk,
        progress=progress,
    )
    # The local sweep's column order: the track's name first, then the parameters, the outputs.
    first = ["run_id", "run_index", "track", *grid]
    df = df[[c for c in first if c in df.columns] + [c for c in df.columns if c not in first]]
    from ._sweep_frame import sweep_frame

    return sweep_frame(df)


def _identify(obj: Any, what: str, store: Any) -> str:
    """A content hash of ``obj``; without a store (nothing to resume) any unique name will do."""
    try:
        return content_key(_fingerprint(obj))
    except Exception as exc:
        if store is not None:
            raise TypeError(
                f"{what} cannot be pickled, so runs cannot be identified for a store: {exc}"
            ) from exc
        return uuid.uuid4().hex


def _fingerprint(obj: Any) -> Any:
    """A picklable stand-in of ``obj`` whose pickle identifies its content."""
    params = getattr(obj, "params", None)
    if callable(params):
        return (type(obj).__qualname__, params())
    return obj
