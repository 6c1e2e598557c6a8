"""Hertz vs Kalker (non-Hertzian) contact of a wheel with a fresh flat.

A 50 mm fresh flat (depth 0.625 mm) on a 0.5 m wheel, a rail head of 0.3 m transverse radius,
steel on steel, 100 kN. Hertz's closed form knows only the round wheel; Kalker's normal contact
problem, solved on a grid fitted to the contact area, sees the flat's edges. At each flat position
``s`` (m, the flat centre ahead of the nominal contact point) the script prints the approach, the
contact area and the peak pressure of both; far from the flat (s = 50 mm) they agree. The
approach is measured from the first contact of the rigid bodies: the wheel centre drops by the
irregularity r(s) plus the approach. With the flat face on the rail (s = 0) the load spreads
over the whole face; near the flat's edges it concentrates at the edge, at several times
Hertz's peak pressure.

    python examples/hertz_vs_kalker.py [--force 100e3] [--quick]
"""

from __future__ import annotations

import argparse
import math
import os

import wheelflat_rs as wf


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--force", type=float, default=100e3, help="wheel load (N), default 100e3")
    p.add_argument("--quick", action="store_true", help="a coarser grid and fewer positions")
    args = p.parse_args(argv)
    quick = args.quick or os.environ.get("WHEELFLAT_EXAMPLES_QUICK") == "1"

    flat = wf.FreshFlat(length=0.05)  # chord 50 mm; depth from eq. 5
    grid = (24, 24) if quick else (50, 50)
    positions = [0.0, 0.02, 0.05] if quick else [0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.05]

    h = wf.hertz(args.force, wheel_radius=flat.wheel_radius, rail_radius=flat.rail_radius)
    print(f"flat: fresh, length {flat.length * 1e3:.1f} mm, depth {flat.depth * 1e3:.3f} mm")
    print(f"load: {args.force / 1e3:.0f} kN, Kalker grid {grid[0]} x {grid[1]}")
    print(
        f"Hertz (round wheel): approach {h.approach * 1e6:.1f} um, "
        f"area {math.pi * h.a * h.b * 1e6:.1f} mm^2, peak pressure {h.p0 / 1e6:.0f} MPa"
    )
    print(
        f"{'s (mm)':>7} {'r(s) (um)':>10} {'approach (um)':>14} {'area (mm^2)':>12} "
        f"{'peak p (MPa)':>13} {'p / p_Hertz':>12}"
    )
    for s in positions:
        c = wf.flat_contact(flat, s, args.force, grid=grid)
        print(
            f"{s * 1e3:7.1f} {flat.irregularity(s) * 1e6:10.1f} {c.approach * 1e6:14.1f} "
            f"{c.contact_area * 1e6:12.1f} {c.peak_pressure / 1e6:13.0f} "
            f"{c.peak_pressure / h.p0:12.2f}"
        )


if __name__ == "__main__":
    main()
