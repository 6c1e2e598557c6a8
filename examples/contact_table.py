"""A contact table of a fresh flat, its F = K delta^a fit (eq. 10), saved and loaded back.

The table holds the approach delta (m) for every (flat position s, force F) pair, each from
Kalker's normal contact problem; ``fit()`` gives the constant K(s) (N/m^a) and the exponent a(s)
of the power law F = K delta^a at every position, and ``force()`` is the law the dynamics uses.
The table is written as ``.npz`` (arrays plus a JSON record of the flat and material) and read
back with a check that it was computed for the same flat and material.

    python examples/contact_table.py [--out DIR] [--quick]
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import numpy as np
import wheelflat_rs as wf


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--out",
        type=Path,
        default=Path(tempfile.gettempdir()) / "wheelflat_examples",
        help="directory for the table file (default: a folder in the temp directory)",
    )
    p.add_argument("--quick", action="store_true", help="a coarser grid, fewer positions")
    args = p.parse_args(argv)
    quick = args.quick or os.environ.get("WHEELFLAT_EXAMPLES_QUICK") == "1"

    flat = wf.FreshFlat(length=0.05)
    # Positions s >= 0 only: the flat is symmetric, and the dynamics mirrors the table to s < 0.
    positions = np.linspace(0.0, 0.035, 8 if quick else 36)  # m
    forces = np.linspace(10e3, 250e3, 5 if quick else 13)  # N
    grid = (20, 20) if quick else (40, 40)

    table = wf.contact_table(flat, positions, forces, grid=grid, progress=False)
    print(
        f"{table!r}: {positions.size} positions 0-{positions[-1] * 1e3:.0f} mm, "
        f"{forces.size} forces {forces[0] / 1e3:.0f}-{forces[-1] / 1e3:.0f} kN"
    )

    fit = table.fit()
    print(f"{'s (mm)':>7} {'K (N/m^a)':>11} {'a':>6} {'rms (%)':>8} {'delta at 100 kN (um)':>21}")
    for s, k, a, rms in zip(fit.positions, fit.K, fit.a, fit.rms, strict=True):
        if round(s * 1e3) % 5:
            continue  # every 5 mm
        delta = (100e3 / k) ** (1.0 / a)
        print(f"{s * 1e3:7.1f} {k:11.3e} {a:6.3f} {rms * 100:8.2f} {delta * 1e6:21.1f}")
    print(f"Hertz: a = 1.5, K_H = {wf.hertz_constant():.3e} N/m^1.5")

    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "fresh_flat_table.npz"
    table.save(path)
    print(f"wrote {path}")

    loaded = wf.ContactTable.load(path, flat=flat)  # refuses a table of another flat
    s, delta = 0.01, 120e-6  # m
    f_saved = table.force(delta, s)
    f_loaded = loaded.force(delta, s)
    print(
        f"force at s = {s * 1e3:.0f} mm, delta = {delta * 1e6:.0f} um: "
        f"{f_saved / 1e3:.2f} kN (table), {f_loaded / 1e3:.2f} kN (loaded)"
    )
    if f_saved != f_loaded or not np.array_equal(table.approach, loaded.approach):
        raise SystemExit("the loaded table differs from the saved one")
    print("loaded table equals the saved one")


if __name__ == "__main__":
    main()
