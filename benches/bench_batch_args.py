"""Benchmark: ``solve_normal_contact_batch`` given one ``(n, nx, ny)`` array vs a list of arrays.

The same ``n`` problems (a Hertz gap on 8 x 8 elements of 0.1 mm at 1 N, a cheap solve, so that the
cost of handing the arguments over shows) are passed once as a single 3-D array and once as a list
of ``n`` separate arrays, in the same process, at each ``--n``. Prints the median of ``--repeat``
runs of each path and their ratio (3-D / list); the two paths must cost about the same. Run:
``python benches/bench_batch_args.py`` (after ``maturin develop --release``).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import wheelflat_rs as wf

DX = 1e-4
NX = 8


def problems(n: int) -> np.ndarray:
    x = (np.arange(NX) - (NX - 1) / 2) * DX
    h = x[:, None] ** 2 / (2 * 0.5) + x[None, :] ** 2 / (2 * 0.3)
    return np.ascontiguousarray(np.broadcast_to(h, (n, NX, NX)))


def median_time(gaps, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        wf.solve_normal_contact_batch(gaps, DX, DX, forces=1.0)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[20_000, 80_000])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"{'n':>8} {'3-D array (s)':>14} {'list (s)':>10} {'ratio':>7}")
    for n in args.n:
        stacked = problems(n)
        listed = [np.array(g) for g in stacked]
        t3 = median_time(stacked, args.repeat)
        tl = median_time(listed, args.repeat)
        print(f"{n:>8} {t3:>14.3f} {tl:>10.3f} {t3 / tl:>7.2f}")


if __name__ == "__main__":
    main()
