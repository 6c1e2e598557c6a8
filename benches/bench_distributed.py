"""Throughput of the sweep engine: local threads against a two-process Dask LocalCluster.

Runs the same study (a speed sweep of one flat) both ways, several times, and prints the median
runs per second of each, then the per-run overhead of the distributed path measured with a run
that does nothing (so all that is left is chunking, pickling, scheduling and collecting).

    python benches/bench_distributed.py [--runs 16] [--repeats 3] [--workers 2]

The study: Case A, a 50 mm flat (``FreshFlat`` where the package has it, else a cosine dip of
the same depth), Hertz contact, RK45, speeds 20-120 km/h. The local baseline is
``wheelflat_rs.sweep`` on threads; the cluster runs the same rows (checked equal in the tests).
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np
import wheelflat_rs as wf
from wheelflat_rs import distributed as wd
from wheelflat_rs import study as st
from wheelflat_rs.distributed import execute


def noop_run(params, shared):
    return {"peak_force": float(params["speed_kmh"])}


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16, help="runs in the study (speeds)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--noop-runs", type=int, default=2000)
    ap.add_argument("--time-after", type=float, default=0.025, help="s simulated after the flat")
    args = ap.parse_args()

    import distributed

    track, vehicle = wf.Track.case_a(), wf.Vehicle.default()
    flat, what = wf.FreshFlat(length=0.05), "fresh flat Lo = 50 mm"
    speeds = [float(v) for v in np.linspace(20.0, 120.0, args.runs)]
    kw = {"time_after": args.time_after}
    noop = st.grid_runs({}, {"speed_kmh": [float(i) for i in range(args.noop_runs)]})
    print(f"study: Case A, {what}, Hertz, RK45, {len(speeds)} speeds 20-120 km/h")
    print(f"{args.workers} workers; median of {args.repeats} repeats")

    def local():
        wf.sweep(track, vehicle, flat, speeds, workers=args.workers, **kw)

    def engine_threads():
        wf.sweep(track, vehicle, flat, speeds, scheduler="threads", workers=args.workers, **kw)

    local()  # build the track modes once, outside the timing
    t_local = median_time(local, args.repeats)
    t_threads = median_time(engine_threads, args.repeats)
    t0_local = median_time(lambda: execute(noop, noop_run), args.repeats)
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

        def on_cluster(chunk_size=None):
            wd.sweep(track, vehicle, flat, speeds, scheduler=client, chunk_size=chunk_size, **kw)

        on_cluster()  # warm the workers: imports and the track modes
        t_dask = median_time(on_cluster, args.repeats)
        t_dask_1 = median_time(lambda: on_cluster(1), args.repeats)
        t0_dask = median_time(lambda: execute(noop, noop_run, scheduler=client), args.repeats)
        t0_dask_1 = median_time(
            lambda: execute(noop[:200], noop_run, scheduler=client, chunk_size=1), args.repeats
        )

    n = len(speeds)
    print(f"local sweep (threads)         : {n / t_local:8.2f} runs/s  ({t_local:.3f} s)")
    print(f"engine, scheduler='threads'   : {n / t_threads:8.2f} runs/s  ({t_threads:.3f} s)")
    print(f"LocalCluster, default chunks  : {n / t_dask:8.2f} runs/s  ({t_dask:.3f} s)")
    print(f"LocalCluster, one run a chunk : {n / t_dask_1:8.2f} runs/s  ({t_dask_1:.3f} s)")
    print(f"time ratio LocalCluster/local : {t_dask / t_local:8.2f}")
    print(f"distributed overhead per run  : {1e3 * (t_dask - t_local) / n:8.2f} ms (study above)")
    m = len(noop)
    print(
        f"no-op runs, per run           : local {1e6 * t0_local / m:.1f} us, "
        f"LocalCluster default chunks {1e6 * t0_dask / m:.1f} us, "
        f"LocalCluster one run a chunk {1e6 * t0_dask_1 / 200:.1f} us"
    )


if __name__ == "__main__":
    main()
