"""Cost of a contact table of a sampled surface against the analytic flat it samples
(run: python benches/bench_surface.py).

The rounded 50 mm flat of the paper (eq. 7 from the fresh flat of depth 0.625 mm) on the paper's
table points (50 positions from -60 to 60 mm by 50 forces from 10 to 250 kN, 50 x 50 PCAs), and
two surfaces sampled from it at 0.3 mm along the arc by 0.5 mm across the tread:

- ``surface``: the grid and the samples are mirror images about the centre of the tread, so its
  contact problems are solved on half the grid, as the analytic flat's are;
- ``asymmetric``: the same samples tilted by 0.1 % across the tread, so that they are not
  mirror images (a measured wheel's case): every problem is solved on the whole grid;
- ``whole grid``: the analytic flat itself on a cylinder and a 300 mm crowned rail given as
  profiles (``ProfilePair.with_flat``): the same gap to 1e-11 m, but its windows are searched on
  both sides of the contact point and are not mirror images to the bit, so every problem is
  solved on the whole grid. Against it the asymmetric surface's ratio is the surface's own cost.

The three tables run in interleaved rounds in one process; the script prints each one's median
wall time and CPU time (the process's, both threads: steadier than the wall time when the machine
is shared) with their ratios to the analytic table's, and the largest relative difference of the
approaches.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
import wheelflat_rs as wf

POSITIONS = np.linspace(-0.06, 0.06, 50)
FORCES = np.geomspace(10e3, 250e3, 50)


def cases():
    flat = wf.RoundedFlat.from_fresh(wf.FreshFlat(length=0.05))
    half = 0.5 * flat.length + 0.002
    xi = np.linspace(-half, half, int(round(2 * half / 3e-4)) + 1)
    eta = np.linspace(-0.022, 0.022, 89)
    surface = wf.SampledSurface.from_flat(flat, xi, eta)
    tilt = 1.0 + 1e-3 * surface.eta / surface.eta.max()
    asymmetric = wf.SampledSurface(surface.xi, surface.eta, surface.removal * tilt[None, :])
    from wheelflat_rs import profiles as pr

    pair = pr.ProfilePair(pr.cylinder(0.035), pr.crowned_rail(0.3), inclination=None)
    return {
        "analytic": flat,
        "surface": surface,
        "asymmetric": asymmetric,
        "whole grid": pair.with_flat(flat),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    args = ap.parse_args()
    flats = cases()
    times: dict[str, list[float]] = {k: [] for k in flats}
    cpu: dict[str, list[float]] = {k: [] for k in flats}
    approach: dict[str, np.ndarray] = {}
    for _ in range(args.rounds):
        for name, flat in flats.items():
            c0, t0 = os.times(), time.perf_counter()
            table = wf.contact_table(flat, POSITIONS, FORCES, progress=False)
            times[name].append(time.perf_counter() - t0)
            c1 = os.times()
            cpu[name].append(c1.user - c0.user + c1.system - c0.system)
            approach[name] = table.approach
    base = statistics.median(times["analytic"])
    base_cpu = statistics.median(cpu["analytic"])
    print(f"contact table, {POSITIONS.size} x {FORCES.size} points, median of {args.rounds}")
    for name, t in times.items():
        med, med_cpu = statistics.median(t), statistics.median(cpu[name])
        diff = np.abs(approach[name] / approach["analytic"] - 1).max()
        print(
            f"  {name:>10}: wall {med:6.2f} s (ratio {med / base:4.2f}), CPU {med_cpu:6.2f} s "
            f"(ratio {med_cpu / base_cpu:4.2f}); approach max rel. difference {diff:.1e}"
        )


if __name__ == "__main__":
    main()
