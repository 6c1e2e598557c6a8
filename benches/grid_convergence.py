"""Grid convergence of the contact table: approach at 100 kN on 50 x 50 and finer PCAs.

Prints the markdown table of docs/contact-tables.md. Each PCA is fitted to its own contact area
(the table's procedure), so a finer grid means smaller elements on the same contact.
Run: ``python benches/grid_convergence.py``.
"""

from __future__ import annotations

import numpy as np
import wheelflat_rs as wf


def main():
    fresh = wf.FreshFlat(length=0.05)
    flats = {"fresh": fresh, "rounded": wf.RoundedFlat.from_fresh(fresh)}
    positions = [0.0, 0.01, 0.02, 0.024, 0.03, 0.06]
    grids = [(50, 50), (100, 100), (150, 150)]
    hz = wf.hertz(100e3, 0.5, 0.3).approach
    print(f"Hertz approach at 100 kN: {hz * 1e6:.3f} um\n")
    head = " | ".join(f"{g[0]}x{g[1]} (um)" for g in grids)
    print(f"| flat | s (mm) | {head} | 50x50 vs {grids[-1][0]}x{grids[-1][1]} |")
    print("|---|---|" + "---|" * (len(grids) + 1))
    for name, flat in flats.items():
        for s in positions:
            d = [wf.flat_contact(flat, s, 100e3, grid=g, tol=1e-9).approach for g in grids]
            rel = d[0] / d[-1] - 1.0
            cells = " | ".join(f"{v * 1e6:.3f}" for v in d)
            print(f"| {name} | {s * 1e3:g} | {cells} | {100 * rel:+.2f} % |")
    np.set_printoptions(precision=4)


if __name__ == "__main__":
    main()
