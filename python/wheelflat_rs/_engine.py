"""The run engine behind :mod:`wheelflat_rs.distributed`: many independent runs, locally or on a
Dask cluster, with the same API.

This module knows runs, chunks, schedulers and stores, nothing of the vehicle-track model: sweeps
(:mod:`wheelflat_rs.sweeps`) and studies (:mod:`wheelflat_rs._study_runner`) are built on it. The
public names are documented, and re-exported, in :mod:`wheelflat_rs.distributed`.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import multiprocessing
import os
import pickle
import threading
import uuid
from collections import OrderedDict
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ._progress import Progress
from .study import Run, grid_runs

__all__ = [
    "Deferred",
    "ResultStore",
    "content_key",
    "execute",
    "run_grid",
    "worker_build_count",
]

_EXTRA = "pip install wheelflat_rs[distributed]"
RunFn = Callable[[dict[str, Any], Mapping[str, Any]], Mapping[str, Any]]


def _require(module: str, what: str):
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(
            f"{what} needs the optional package {module.split('.')[0]!r}: "
            f"install it with `{_EXTRA}`"
        ) from exc


# ---------------------------------------------------------------------------------------------
# Shared objects


@dataclass(frozen=True)
class Deferred:
    """A shared object built where it is used: ``builder(*args)``, cached per worker by ``key``.

    ``builder`` and ``args`` must be picklable; ``key`` must change whenever the result would
    (a content hash of ``args``, see :func:`content_key`).
    """

    key: str
    builder: Callable[..., Any]
    args: tuple = ()


def content_key(*parts: Any) -> str:
    """A content hash of picklable ``parts`` (for :class:`Deferred` keys and scatter names)."""
    return hashlib.sha256(pickle.dumps(parts, protocol=5)).hexdigest()[:24]


# One cache per worker process: deferred objects built here, by key, least recently used dropped.
_CACHE: OrderedDict[str, Any] = OrderedDict()
_CACHE_LOCK = threading.Lock()
_CACHE_SIZE = 32
_BUILD_COUNT = 0  # how many deferred objects this process has built (for tests and diagnostics)
# Shared values sent once to each worker process of a "processes" pool.
_PROCESS_SHARED: dict[str, Any] = {}


def _resolve(value: Any) -> Any:
    global _BUILD_COUNT
    if not isinstance(value, Deferred):
        return value
    with _CACHE_LOCK:
        if value.key in _CACHE:
            _CACHE.move_to_end(value.key)
            return _CACHE[value.key]
        # Built under the lock so that two threads of one worker never build the same object twice.
        obj = value.builder(*value.args)
        _BUILD_COUNT += 1
        _CACHE[value.key] = obj
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
        return obj


def worker_build_count() -> int:
    """Number of deferred shared objects built in this process so far."""
    return _BUILD_COUNT


def _init_process(shared: dict[str, Any]) -> None:
    _PROCESS_SHARED.clear()
    _PROCESS_SHARED.update(shared)


class _FromProcess:
    """Placeholder for a shared value already sent to the worker process at start-up."""

    __slots__ = ("key",)

    def __init__(self, key: str) -> None:
        self.key = key

    def __reduce__(self):
        return (_FromProcess, (self.key,))


# ---------------------------------------------------------------------------------------------
# The task


def _run_chunk(
    run_fn: RunFn,
    chunk: Sequence[tuple[str, int, dict[str, Any]]],
    shared: Mapping[str, Any],
    on_error: str,
) -> list[dict[str, Any]]:
    """Run one chunk; a row per run: id, index, parameters, outputs (or the error)."""
    resolved = {}
    for k, v in shared.items():
        if isinstance(v, _FromProcess):
            v = _PROCESS_SHARED[v.key]
        resolved[k] = _resolve(v)
    rows = []
    for rid, index, params in chunk:
        row: dict[str, Any] = {"run_id": rid, "run_index": index}
        row.update(params)
        try:
            out = run_fn(params, resolved)
        except Exception as exc:
            if on_error == "raise":
                raise
            row["error"] = f"{type(exc).__name__}: {exc}"
        else:
            clash = set(out) & set(row)
            if clash:
                raise ValueError(f"run outputs {sorted(clash)} clash with parameter names")
            row.update(out)
            if on_error == "record":
                row["error"] = None
        rows.append(row)
    return rows


def _chunks(runs: Sequence[Run], size: int) -> Iterator[list[Run]]:
    for i in range(0, len(runs), size):
        yield list(runs[i : i + size])


def _chunk_key(chunk: Sequence[Run]) -> str:
    h = hashlib.sha256()
    for r in chunk:
        h.update(r.run_id.encode())
    return h.hexdigest()[:16]


# ---------------------------------------------------------------------------------------------
# Storage


class ResultStore:
    """A directory of Parquet part files, one per finished chunk, rows keyed by ``run_id``.

    One writer at a time: a store is written by the process that drives the sweep.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        if self.path.exists() and not self.path.is_dir():
            raise ValueError(f"store={str(path)!r} exists and is not a directory")
        self.path.mkdir(parents=True, exist_ok=True)
        self._pq = _require("pyarrow.parquet", "a results store")
        self._pa = _require("pyarrow", "a results store")
        for tmp in self.path.glob(".part-*.tmp"):
            tmp.unlink()  # a write cut short by an interruption: its runs are not done

    def parts(self) -> list[Path]:
        return sorted(self.path.glob("part-*.parquet"))

    def done_ids(self) -> set[str]:
        """Ids of the runs already stored."""
        done: set[str] = set()
        for part in self.parts():
            col = self._pq.read_table(part, columns=["run_id"]).column("run_id")
            done.update(col.to_pylist())
        return done

    def write(self, table, key: str) -> Path:
        """Write one chunk's rows (a pyarrow Table) atomically as ``part-<key>.parquet``."""
        final = self.path / f"part-{key}.parquet"
        tmp = self.path / f".part-{key}-{uuid.uuid4().hex[:8]}.tmp"
        self._pq.write_table(table, tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, final)
        return final

    def tables(self) -> list:
        return [self._pq.read_table(p) for p in self.parts()]

    def load(self):
        """Every stored run as a DataFrame, one row per run id, in ``run_index`` order."""
        return _to_frame(self.tables(), None)

    def compact(self) -> Path | None:
        """Merge the part files into one (duplicates dropped); the new file is written before
        the old ones are removed, so an interruption leaves duplicates, never a loss."""
        parts = self.parts()
        if len(parts) < 2:
            return parts[0] if parts else None
        pa = self._pa
        table = pa.concat_tables(
            [self._pq.read_table(p) for p in parts], promote_options="permissive"
        )
        ids = table.column("run_id").to_pylist()
        first: dict[str, int] = {}
        for i, rid in enumerate(ids):
            first.setdefault(rid, i)
        table = table.take(pa.array(sorted(first.values()), type=pa.int64()))
        key = hashlib.sha256("".join(sorted(first)).encode()).hexdigest()[:16]
        out = self.write(table, f"compact-{key}")
        for p in parts:
            if p != out:
                p.unlink()
        return out


def _to_frame(tables: list, order: Sequence[str] | None):
    """Concatenate chunk tables into a DataFrame: deduplicated by run id, in study order."""
    pa = _require("pyarrow", "sweep results")
    pd = _require("pandas", "sweep results")
    if not tables:
        return pd.DataFrame({"run_id": pd.Series([], dtype=object)})
    table = pa.concat_tables(tables, promote_options="permissive")
    df = table.to_pandas()
    df = df.drop_duplicates(subset="run_id", keep="first")
    if order is not None:
        pos = {rid: i for i, rid in enumerate(order)}
        df = df[df["run_id"].isin(pos)]
        df = df.assign(_pos=df["run_id"].map(pos)).sort_values("_pos", kind="stable")
        df = df.drop(columns="_pos")
    else:
        df = df.sort_values("run_index", kind="stable")
    return df.reset_index(drop=True)


def _rows_to_table(rows: list[dict[str, Any]]):
    pa = _require("pyarrow", "sweep results")
    return pa.Table.from_pylist(rows)


# ---------------------------------------------------------------------------------------------
# Backends: each yields (chunk, rows) as chunks finish.


def _is_dask_client(obj: Any) -> bool:
    return all(hasattr(obj, a) for a in ("submit", "scatter", "gather", "scheduler_info"))


def _is_address(obj: Any) -> bool:
    return isinstance(obj, str) and "://" in obj


def _iter_executor(
    executor: cf.Executor,
    run_fn: RunFn,
    chunks: list[list[Run]],
    shared_for: Callable[[list[Run]], dict[str, Any]],
    on_error: str,
    window: int,
) -> Iterator[tuple[list[Run], list[dict[str, Any]]]]:
    pending: dict[cf.Future, list[Run]] = {}
    it = iter(chunks)

    def submit_next() -> bool:
        chunk = next(it, None)
        if chunk is None:
            return False
        payload = [(r.run_id, r.index, r.params) for r in chunk]
        fut = executor.submit(_run_chunk, run_fn, payload, shared_for(chunk), on_error)
        pending[fut] = chunk
        return True

    try:
        for _ in range(window):
            if not submit_next():
                break
        while pending:
            done, _ = cf.wait(list(pending), return_when=cf.FIRST_COMPLETED)
            for fut in done:
                chunk = pending.pop(fut)
                rows = fut.result()
                submit_next()
                yield chunk, rows
    finally:
        for fut in pending:
            fut.cancel()


def _iter_dask(
    client,
    run_fn: RunFn,
    chunks: list[list[Run]],
    shared: Mapping[str, Any],
    on_error: str,
    window: int | None,
) -> Iterator[tuple[list[Run], list[dict[str, Any]]]]:
    distributed = _require("distributed", "a Dask scheduler")
    # Plain shared values go to every worker once (hash=True names them by content, so the same
    # table scattered twice is one object); deferred ones travel as their small description.
    plain = {k: v for k, v in shared.items() if not isinstance(v, Deferred)}
    futures_shared: dict[str, Any] = {}
    if plain:
        futures_shared = client.scatter(plain, broadcast=True, hash=True)
    resolved = dict(shared)
    resolved.update(futures_shared)
    if window is None:
        window = _default_window(sum(client.nthreads().values()) or 1)

    nonce = uuid.uuid4().hex[:8]

    def submit(chunk: list[Run]):
        payload = [(r.run_id, r.index, r.params) for r in chunk]
        needs = {k: resolved[k] for r in chunk for k in r.needs}
        # The key names the chunk by content and this sweep by a nonce: a sweep started again
        # right after a failure must not be handed the failed task the scheduler still holds.
        return client.submit(
            _run_chunk,
            run_fn,
            payload,
            needs,
            on_error,
            key=f"wheelflat-chunk-{_chunk_key(chunk)}-{nonce}",
            pure=False,
        )

    it = iter(chunks)
    by_key: dict[str, list[Run]] = {}
    first = []
    for chunk in it:
        fut = submit(chunk)
        by_key[fut.key] = chunk
        first.append(fut)
        if len(first) >= window:
            break
    ac = distributed.as_completed(first, with_results=True)
    try:
        for fut, rows in ac:
            chunk = by_key.pop(fut.key)
            nxt = next(it, None)
            if nxt is not None:
                f2 = submit(nxt)
                by_key[f2.key] = nxt
                ac.add(f2)
            fut.release()
            yield chunk, rows
    finally:
        for f in list(ac.futures):
            f.cancel()
        for f in futures_shared.values():
            f.release()


# ---------------------------------------------------------------------------------------------
# The engine


def _check_picklable(run_fn: RunFn, shared: Mapping[str, Any], dumps: Callable) -> None:
    """Fail early, naming the culprit, when something cannot travel to another process."""
    for name, obj in [("run_fn", run_fn), *((f"shared[{k!r}]", v) for k, v in shared.items())]:
        try:
            dumps(obj)
        except Exception as exc:
            raise TypeError(
                f"{name} ({type(obj).__name__}) cannot be pickled, so it cannot be sent to "
                f"another process: {exc}. Use scheduler='threads', or a picklable object"
            ) from exc


def _default_window(n_workers: int) -> int:
    # Enough chunks in flight that no worker waits for a round trip to this process (measured:
    # a window of 4 tasks on 2 workers costs ~3x the per-task latency of a window of 32), few
    # enough that a study of millions of runs never holds more than a handful of chunks at once.
    return max(32, 4 * n_workers)


def execute(
    runs: Sequence[Run],
    run_fn: RunFn,
    *,
    scheduler: Any = None,
    store: str | os.PathLike | ResultStore | None = None,
    shared: Mapping[str, Any] | None = None,
    chunk_size: int | None = None,
    max_workers: int | None = None,
    window: int | None = None,
    on_error: str = "raise",
    on_chunk: Callable[[int, list[dict[str, Any]]], None] | None = None,
    progress: bool | None = None,
    desc: str = "sweep",
):
    """Run ``runs`` through ``run_fn`` on ``scheduler``; a DataFrame, one row per run.

    ``run_fn(params, shared)`` must be picklable (a module-level function) for ``"processes"`` and
    Dask; it returns a mapping of outputs (scalars, or arrays stored as lists). ``shared`` maps
    names (those a run lists in ``Run.needs``) to objects passed once per worker (see the module
    docs). ``chunk_size`` runs make one task (default: about sixteen tasks per worker, at most
    64 runs a task). ``window`` bounds the chunks in flight (default ``max(32, 4 * workers)``).
    ``on_error="raise"`` stops at the first failing run; ``"record"`` stores the error message in
    an ``error`` column and goes on. ``on_chunk(n_done_chunks, rows)`` is called on this process
    after every chunk is collected (and stored): an exception there stops the sweep, keeping
    what was stored. ``progress`` shows a bar (default: when stderr is a terminal).
    """
    if on_error not in ("raise", "record"):
        raise ValueError(f"on_error must be 'raise' or 'record', got {on_error!r}")
    if chunk_size is not None and (isinstance(chunk_size, bool) or int(chunk_size) < 1):
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    if max_workers is not None and int(max_workers) < 1:
        raise ValueError(f"max_workers must be a positive integer, got {max_workers!r}")
    shared = dict(shared or {})
    for r in runs:
        for k in r.needs:
            if k not in shared:
                raise ValueError(f"run {r.run_id} needs shared object {k!r}, not given in shared")
    ids = [r.run_id for r in runs]
    if len(set(ids)) != len(ids):
        raise ValueError("runs must have distinct run ids")

    _require("pandas", "sweep results")
    _require("pyarrow", "sweep results")
    st = store if isinstance(store, ResultStore) or store is None else ResultStore(store)
    done = st.done_ids() if st is not None else set()
    todo = [r for r in runs if r.run_id not in done]

    client, own_client, own_executor, executor = None, False, False, None
    if _is_dask_client(scheduler):
        client = scheduler
    elif _is_address(scheduler) or isinstance(getattr(scheduler, "scheduler_address", None), str):
        # an address, or a cluster object (LocalCluster, a dask-jobqueue cluster, ...)
        distributed = _require("distributed", f"scheduler={scheduler!r}")
        client = distributed.Client(scheduler)
        own_client = True
    elif scheduler in (None, "threads"):
        executor = cf.ThreadPoolExecutor(max_workers or os.cpu_count() or 1)
        own_executor = True
    elif scheduler == "processes":
        executor = cf.ProcessPoolExecutor(
            max_workers or os.cpu_count() or 1,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_process,
            initargs=({k: v for k, v in shared.items() if not isinstance(v, Deferred)},),
        )
        own_executor = True
    elif isinstance(scheduler, cf.Executor):
        executor = scheduler
    elif scheduler == "dask" or (isinstance(scheduler, str) and scheduler.startswith("dask")):
        raise ValueError(
            f"scheduler={scheduler!r}: give a dask.distributed.Client or a scheduler address "
            "such as 'tcp://host:8786'"
        )
    else:
        raise ValueError(
            f"scheduler={scheduler!r}: expected None, 'threads', 'processes', a "
            "dask.distributed.Client, a scheduler address ('tcp://host:8786') or an Executor"
        )

    if client is not None:
        # Dask falls back to cloudpickle (lambdas, functions of __main__), processes do not.
        _check_picklable(run_fn, shared, _require("distributed.protocol.pickle", "Dask").dumps)
    elif scheduler == "processes":
        _check_picklable(run_fn, shared, pickle.dumps)
    if client is not None:
        n_workers = max(sum(client.nthreads().values()), 1)
    else:
        n_workers = getattr(executor, "_max_workers", None) or os.cpu_count() or 1
    if chunk_size is None:
        # Sixteen chunks a worker keep the load balanced when run times differ (slow speeds
        # take longer); 64 runs a chunk bound the loss when a worker dies, and the task count
        # of huge studies. With the window, a chunk of one costs a few ms (see the benchmark).
        chunk_size = max(1, min(64, -(-len(todo) // (16 * n_workers))))
    chunks = list(_chunks(todo, int(chunk_size)))

    tables = st.tables() if st is not None else []
    n_chunks = 0
    stream: Iterator | None = None
    try:
        if client is not None:
            stream = _iter_dask(client, run_fn, chunks, shared, on_error, window)
        else:
            if scheduler == "processes":
                per_chunk = {
                    k: (v if isinstance(v, Deferred) else _FromProcess(k))
                    for k, v in shared.items()
                }
            else:
                per_chunk = shared

            def shared_for(chunk: list[Run]) -> dict[str, Any]:
                return {k: per_chunk[k] for r in chunk for k in r.needs}

            stream = _iter_executor(
                executor, run_fn, chunks, shared_for, on_error, window or _default_window(n_workers)
            )
        with Progress(len(runs), desc=desc, enabled=progress) as bar:
            bar.update(len(runs) - len(todo))
            seen: set[str] = set(done)
            for chunk, rows in stream:
                rows = [row for row in rows if row["run_id"] not in seen]
                if not rows:
                    continue  # the same chunk finished twice: keep the first
                seen.update(row["run_id"] for row in rows)
                table = _rows_to_table(rows)
                if st is not None:
                    st.write(table, _chunk_key(chunk))
                tables.append(table)
                n_chunks += 1
                bar.update(len(rows))
                if on_chunk is not None:
                    on_chunk(n_chunks, rows)
    finally:
        if stream is not None:
            stream.close()  # cancels the chunks still in flight, now rather than at collection
        if own_executor:
            executor.shutdown(wait=True, cancel_futures=True)
        if own_client:
            client.close()
    return _to_frame(tables, ids)


def run_grid(
    run_fn: RunFn,
    fixed: Mapping[str, Any],
    grid: Mapping[str, Sequence[Any]],
    *,
    shared: Mapping[str, Any] | None = None,
    scheduler: Any = None,
    store: str | os.PathLike | None = None,
    **kwargs: Any,
):
    """Every combination of ``grid`` (with ``fixed``) through ``run_fn``; a DataFrame.

    ``shared`` objects (e.g. the track, vehicle and flat of a sweep) go to every run and are
    hashed into the run ids, so a store is only resumed by the same sweep of the same objects.
    """
    shared = dict(shared or {})
    context = content_key(sorted(shared.items())) if shared else ""
    runs = [
        Run(r.run_id, r.index, r.params, tuple(shared))
        for r in grid_runs(fixed, grid, context=context)
    ]
    return execute(runs, run_fn, scheduler=scheduler, store=store, shared=shared, **kwargs)
