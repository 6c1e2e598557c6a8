"""A parameter study on a Dask cluster: peak force over flat lengths x speeds, stored, resumable.

The study (a TOML file, as ``wheelflat sweep --study`` reads) is a grid of fresh-flat lengths
(m) and speeds (km/h) on Case A with Hertz contact. It runs on a small
``dask.distributed.LocalCluster`` (two worker processes of one thread each; a real cluster is a
``Client("tcp://host:8786")`` in its place) and stores every finished chunk of runs in a Parquet
directory: running the study again on the same store computes nothing and returns the same
DataFrame, which is how an interrupted study resumes. See docs/distributed.md.

    python examples/dask_study.py [--out DIR] [--workers 2] [--quick]

Needs the distributed extra: ``pip install wheelflat_rs[distributed]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from dask.distributed import Client, LocalCluster
from wheelflat_rs.distributed import run_study_file

STUDY = """\
[study]
name = "fresh flat lengths x speeds, case A"

[fixed]
contact = "hertz"
track.preset = "case_a"
vehicle.preset = "default"
flat.type = "fresh"

[grid]
flat.length = {lengths}
speed_kmh = {speeds}
"""


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--out",
        type=Path,
        default=Path(tempfile.gettempdir()) / "wheelflat_examples",
        help="directory for the study file and its result store (default: in the temp directory)",
    )
    p.add_argument("--workers", type=int, default=2, help="worker processes of the LocalCluster")
    p.add_argument("--quick", action="store_true", help="a 2 x 2 grid instead of 4 x 4")
    args = p.parse_args(argv)
    quick = args.quick or os.environ.get("WHEELFLAT_EXAMPLES_QUICK") == "1"

    lengths = [0.03, 0.06] if quick else [0.03, 0.04, 0.05, 0.06]  # m
    speeds = [40.0, 80.0] if quick else [30.0, 60.0, 90.0, 120.0]  # km/h
    args.out.mkdir(parents=True, exist_ok=True)
    study = args.out / "dask_study.toml"
    study.write_text(STUDY.format(lengths=lengths, speeds=speeds), encoding="utf-8")
    store = args.out / ("dask_study_quick" if quick else "dask_study")
    shutil.rmtree(store, ignore_errors=True)  # start afresh: the first call computes every run
    print(f"wrote {study}")

    with (
        LocalCluster(n_workers=args.workers, threads_per_worker=1, dashboard_address=None) as cl,
        Client(cl) as client,
    ):
        t0 = time.perf_counter()
        df = run_study_file(study, scheduler=client, out=store, progress=False)
        t1 = time.perf_counter()
        again = run_study_file(study, scheduler=client, out=store, progress=False)
        t2 = time.perf_counter()
    print(
        f"{len(df)} runs on {args.workers} Dask workers in {t1 - t0:.1f} s; "
        f"again from the store in {t2 - t1:.2f} s"
    )
    if not again[["run_id", "peak_force"]].equals(df[["run_id", "peak_force"]]):
        raise SystemExit("the stored study differs from the computed one")

    peaks = df.pivot(index="flat.length", columns="speed_kmh", values="peak_force") / 1e3
    peaks.index = [f"{v * 1e3:.0f} mm" for v in peaks.index]
    peaks.columns = [f"{v:g} km/h" for v in peaks.columns]
    print("peak contact force (kN), flat length x speed:")
    print(peaks.to_string(float_format=lambda x: f"{x:.1f}"))
    print(f"results stored in {store} (pandas.read_parquet reads it)")


if __name__ == "__main__":
    main()
