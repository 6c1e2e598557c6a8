"""The README's performance table, measured in one run: our figure, the baseline, the ratio.

Each row times wheelflat_rs and a baseline on the same problem in this process, one after the
other, and prints the medians and their ratio as a Markdown table headed by the machine (CPU
model, cores) and the date:

- one 64 x 64 Hertz normal-contact solve (100 kN, tol 1e-8) against a plain numpy
  Polonsky-Keer conjugate gradient (`bench_contact.numpy_pk`);
- 2,000 independent 50 x 50 solves (batch API) against the same numpy loop (timed on 10 of the
  problems and scaled to 2,000);
- the fresh-flat contact table of the paper's figures (121 positions x 20 forces, 50 x 50 fitted
  PCAs) against a numpy/scipy solve of the same gaps (`bench_tables.pk_solve`, on every 10th
  position, scaled to 121);
- one Case A fresh-flat run at 50 km/h, Hertz contact, RK45, against scipy's `solve_ivp` RK45 on
  the same model written in numpy (`bench_dynamics.numpy_model`);
- the same run with the in-loop Kalker contact, against the Hertz run;
- `wheelflat reproduce` in full and with `--quick` (no baseline), from an empty directory.

The ratios of the dynamics rows are medians of interleaved pairs (each pair measured back to
back), so that a shared machine's load drifts hit both sides alike.

Run (release build: `pip install .` or `maturin develop --release`):
    python benches/summary.py [--rounds N] [--no-reproduce]
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import wheelflat_rs as wf

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_contact  # noqa: E402
import bench_dynamics  # noqa: E402
import bench_tables  # noqa: E402

# Median wall time of `repeat` calls after one warm-up call, and the last result.
timed = bench_contact.median_time


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, SIMD level {wf._core.SIMD_LEVEL}"


def fmt(t: float) -> str:
    if t < 1e-3:
        return f"{t * 1e6:.0f} us"
    if t < 1.0:
        return f"{t * 1e3:.3g} ms"
    return f"{t:.3g} s"


def row_solve(rounds: int) -> tuple[str, float, str, float]:
    gap, dx, dy, _ = bench_contact.hertz_gap(64)
    kh = bench_contact.love_kernel(64, 64, dx, dy, bench_contact.E_STAR)
    ours, base = [], []
    for _ in range(rounds):
        ours.append(
            timed(lambda: wf.solve_normal_contact(gap, dx, dy, force=100e3, tol=1e-8), 20)[0]
        )
        base.append(timed(lambda: bench_contact.numpy_pk(gap, dx, dy, 100e3, 1e-8, kh), 2)[0])
    return (
        "one 64 x 64 Hertz contact solve",
        statistics.median(ours),
        "numpy Polonsky-Keer",
        statistics.median(base),
    )


def row_batch() -> tuple[str, float, str, float]:
    n, count = 50, 2000
    gap, dx, dy, _ = bench_contact.hertz_gap(n, force=150e3)
    forces = np.linspace(20e3, 150e3, count)
    gaps = np.broadcast_to(gap, (count, n, n))
    t, _ = timed(lambda: wf.solve_normal_contact_batch(gaps, dx, dy, forces=forces, tol=1e-8), 3)
    kh = bench_contact.love_kernel(n, n, dx, dy, bench_contact.E_STAR)
    per = []
    for f in forces[:: count // 10]:
        t0 = time.perf_counter()
        bench_contact.numpy_pk(gap, dx, dy, f, 1e-8, kh)
        per.append(time.perf_counter() - t0)
    return (
        "2,000 independent 50 x 50 solves (batch)",
        t,
        "numpy Polonsky-Keer (10 timed, x 200)",
        statistics.median(per) * count,
    )


def row_table() -> tuple[str, float, str, float]:
    flat = wf.FreshFlat(length=0.05)
    positions = np.linspace(-0.06, 0.06, 121)
    forces = np.linspace(10e3, 250e3, 20)
    t, table = timed(
        lambda: wf.contact_table(flat, positions, forces, grid=(50, 50), tol=1e-7, progress=False),
        1,
    )
    e_star = table.metadata["material"]["e_star"]
    idx = np.arange(0, positions.size, 10)
    t0 = time.perf_counter()
    for i in idx:
        for j, f in enumerate(forces):
            dx, dy = table.pca_dx[i, j], table.pca_dy[i, j]
            x0, y0 = table.pca_x0[i, j], table.pca_y0[i, j]
            window = (x0 - 25 * dx, x0 + 25 * dx, y0 - 25 * dy, y0 + 25 * dy)
            h = flat.gap(positions[i], 50, 50, window=window)[0]
            bench_tables.pk_solve(h, dx, dy, e_star, f, tol=1e-7)
    base = (time.perf_counter() - t0) * positions.size / idx.size
    return (
        "fresh-flat contact table, 121 positions x 20 forces, 50 x 50",
        t,
        "numpy/scipy same solves (13 positions timed, x 121/13)",
        base,
    )


def rows_dynamics(rounds: int) -> list[tuple[str, float, str, float]]:
    track, vehicle = wf.Track.case_a(), wf.Vehicle.default()
    flat = bench_dynamics.FreshFlat()
    run = bench_dynamics.RUN
    rhs, _, y0, times, atol = bench_dynamics.numpy_model(track, vehicle, flat)

    def ours():
        return wf.simulate(track, vehicle, flat, **run)

    def baseline():
        return bench_dynamics.scipy_run(rhs, y0, times, atol)

    geo = wf.FreshFlat(length=0.05)
    kal = {**run, "contact": "kalker"}

    def hertz_geo():
        return wf.simulate(track, vehicle, geo, **run)

    def kalker():
        return wf.simulate(track, vehicle, geo, **kal)

    t_o, t_b, r_b, t_h, t_k, r_k = [], [], [], [], [], []
    ours()
    kalker()
    for _ in range(rounds):
        a = timed(ours, 3)[0]
        b = bench_dynamics.median_time(baseline, 1)[0]  # one call, no warm-up
        t_o.append(a)
        t_b.append(b)
        r_b.append(b / a)
        h = timed(hertz_geo, 3)[0]
        k = bench_dynamics.median_time(kalker, 1)[0]
        t_h.append(h)
        t_k.append(k)
        r_k.append(h / k)
    return [
        (
            "one Case A run, 50 km/h, Hertz, RK45",
            statistics.median(t_o),
            "scipy solve_ivp RK45, numpy right-hand side",
            statistics.median(t_b),
            statistics.median(r_b),
        ),
        (
            "the same run, in-loop Kalker contact",
            statistics.median(t_k),
            "the Hertz run",
            statistics.median(t_h),
            statistics.median(r_k),
        ),
    ]


def row_reproduce(quick: bool) -> tuple[str, float, str, float]:
    exe = Path(sys.executable).with_name("wheelflat")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "wheelflat_rs.cli"]
    with tempfile.TemporaryDirectory() as d:
        args = [*cmd, "reproduce", "--out", str(Path(d) / "out")]
        if quick:
            args.append("--quick")
        t0 = time.perf_counter()
        subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t = time.perf_counter() - t0
    name = "`wheelflat reproduce --quick`" if quick else "`wheelflat reproduce` (all figures)"
    return (name, t, "-", float("nan"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds of the timed pairs")
    ap.add_argument("--no-reproduce", action="store_true", help="skip the reproduce rows")
    args = ap.parse_args()

    rows = []
    for make in (
        lambda: row_solve(args.rounds),
        row_batch,
        row_table,
    ):
        rows.append(make())
        print(f"measured: {rows[-1][0]}", file=sys.stderr, flush=True)
    rows += rows_dynamics(args.rounds)
    print("measured: dynamics", file=sys.stderr, flush=True)
    if not args.no_reproduce:
        rows.append(row_reproduce(quick=False))
        rows.append(row_reproduce(quick=True))

    print(f"Machine: {machine()}; {datetime.date.today().isoformat()}; medians.\n")
    print("| job | wheelflat_rs | baseline (same run) | baseline time | ratio |")
    print("|---|---|---|---|---|")
    for r in rows:
        name, ours, bname, base = r[:4]
        ratio = r[4] if len(r) > 4 else base / ours
        if bname == "-":
            print(f"| {name} | {fmt(ours)} | - | - | - |")
        elif bname == "the Hertz run":
            # A cost, not a speed-up: how many Hertz runs one Kalker run takes.
            print(f"| {name} | {fmt(ours)} | {bname} | {fmt(base)} | costs {1 / ratio:.1f}x |")
        else:
            print(f"| {name} | {fmt(ours)} | {bname} | {fmt(base)} | {ratio:.1f}x faster |")


if __name__ == "__main__":
    main()
