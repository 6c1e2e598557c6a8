"""Throughput of the sweep engine: local threads against a two-process Dask LocalCluster.

Runs the same study (a speed sweep of one flat) both ways, several times, and prints the median
runs per second of each, then the per-run overhead of the distributed path measured with a run
that does nothing (so all that is left is chunking, pickling, scheduling and collecting).

    python benches/bench_distributed.py [--runs 16] [--repeats 3] [--workers 2]

The workload is ``wheelflat_rs.simulate`` (Case A, fresh flat, Hertz contact, RK45) when the
package has it, otherwise a numpy stand-in of similar shape; the script says which it used.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np

from wheelflat_rs import study as st
from wheelflat_rs.distributed import execute


def noop_run(params, shared):
    return {"peak_force": float(params["speed_kmh"])}


def numpy_run(params, shared):
    """A stand-in: an oscillator through a cosine dip, RK4 in numpy (a few ms per run)."""
    v = float(params["speed_kmh"]) / 3.6
    m, c, k, depth, length = 600.0, 2e4, 1e8, 2e-4, 0.05
    dt, y, peak = 2e-5, np.zeros(2), 0.0

    def rhs(t, y):
        s = v * t - 0.002
        r = 0.5 * depth * (1 + np.cos(2 * np.pi * s / length)) if abs(s) < length / 2 else 0.0
        return np.array([y[1], (-k * (y[0] + r) - c * y[1]) / m])

    for i in range(2000):
        t = i * dt
        k1 = rhs(t, y)
        k2 = rhs(t + dt / 2, y + dt / 2 * k1)
        k3 = rhs(t + dt / 2, y + dt / 2 * k2)
        k4 = rhs(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        peak = max(peak, abs(k * y[0]))
    return {"peak_force": peak}


def workload():
    """The run function and a description of it."""
    try:
        from wheelflat_rs import _study_runner

        _study_runner.simulate_run(
            {"speed_kmh": 50.0, "flat.type": "fresh", "flat.length": 0.05, **_BASE}, {}
        )
    except Exception as exc:  # noqa: BLE001 - any failure means: use the stand-in
        return numpy_run, f"numpy stand-in (simulate unavailable: {type(exc).__name__}: {exc})"
    return _study_runner.simulate_run, "wheelflat_rs.simulate, Case A, fresh flat, Hertz, RK45"


_BASE = {
    "track.preset": "case_a",
    "vehicle.preset": "default",
    "contact": "hertz",
    "integrator": "rk45",
}


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16, help="runs in the study")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--noop-runs", type=int, default=2000)
    args = ap.parse_args()

    import distributed

    run_fn, what = workload()
    speeds = list(np.linspace(20.0, 120.0, args.runs))
    fixed = {"flat.type": "fresh", "flat.length": 0.05, **_BASE}
    runs = st.grid_runs(fixed, {"speed_kmh": speeds})
    noop = st.grid_runs({}, {"speed_kmh": [float(i) for i in range(args.noop_runs)]})
    print(f"workload: {what}")
    print(f"study: {len(runs)} runs; {args.workers} workers; median of {args.repeats} repeats")

    t_local = median_time(
        lambda: execute(runs, run_fn, max_workers=args.workers, chunk_size=1), args.repeats
    )
    warnings.simplefilter("ignore", ResourceWarning)
    with (
        distributed.LocalCluster(
            n_workers=args.workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=50,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        client.wait_for_workers(args.workers)
        execute(runs[:2], run_fn, scheduler=client)  # warm the workers (imports)
        t_dask = median_time(
            lambda: execute(runs, run_fn, scheduler=client, chunk_size=1), args.repeats
        )
        t_dask_auto = median_time(lambda: execute(runs, run_fn, scheduler=client), args.repeats)
        t0_local = median_time(lambda: execute(noop, noop_run), args.repeats)
        t0_dask = median_time(lambda: execute(noop, noop_run, scheduler=client), args.repeats)
        t0_dask_1 = median_time(
            lambda: execute(noop[:200], noop_run, scheduler=client, chunk_size=1), args.repeats
        )

    n = len(runs)
    print(f"local threads         : {n / t_local:8.2f} runs/s  ({t_local:.3f} s)")
    print(f"LocalCluster, chunk 1 : {n / t_dask:8.2f} runs/s  ({t_dask:.3f} s)")
    print(f"LocalCluster, auto    : {n / t_dask_auto:8.2f} runs/s  ({t_dask_auto:.3f} s)")
    print(f"cluster / local time  : {t_dask_auto / t_local:8.2f}")
    m = len(noop)
    print(
        f"per-run overhead (no-op run): local {1e6 * t0_local / m:8.1f} us, "
        f"LocalCluster auto chunks {1e6 * t0_dask / m:8.1f} us, "
        f"LocalCluster one run a task {1e6 * t0_dask_1 / 200:8.1f} us"
    )


if __name__ == "__main__":
    main()
