"""Ctrl-C stops the long parallel calls (contact batches, contact tables, sweeps on threads)
inside the call.

The child process times the work once uninterrupted, then runs it again and sends itself
SIGINT at a tenth of that time. The second call must raise KeyboardInterrupt itself, well
before the work would have ended: a call that ignores the signal until it returns (the
interpreter then raises it right after the call) takes the whole time again. The comparison
is between two runs of the same work in the same process, not against a fixed time.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

CHILD = """
import os, signal, sys, threading, time
# A process started in the background of a non-interactive shell inherits SIGINT ignored;
# Ctrl-C at a terminal reaches Python's own handler, which this restores.
signal.signal(signal.SIGINT, signal.default_int_handler)
import numpy as np
import wheelflat_rs as wf

def batch():
    h = wf.hertz(100e3, 0.5, 0.3)
    n = 96
    dx, dy = 2.6 * h.a / n, 2.6 * h.b / n
    x = (np.arange(n) - (n - 1) / 2) * dx
    y = (np.arange(n) - (n - 1) / 2) * dy
    gap = x[:, None] ** 2 / 1.0 + y[None, :] ** 2 / 0.6
    count = 300
    gaps = np.broadcast_to(gap, (count, n, n))
    wf.solve_normal_contact_batch(gaps, dx, dy, forces=np.linspace(50e3, 150e3, count), tol=1e-12)

def table():
    flat = wf.FreshFlat(length=0.05)
    positions = np.linspace(-0.06, 0.06, 240)
    forces = np.linspace(10e3, 250e3, 20)
    # One chunk: the whole table is one call into the core.
    wf.contact_table(flat, positions, forces, progress=False, chunk_size=positions.size)

def sweep():
    # Runs on Python threads (each releases the GIL in the core): Ctrl-C reaches the main
    # thread, which waits for them.
    speeds = np.arange(10.0, 200.0, 1.0)
    wf.sweep(wf.Track.case_a(), None, wf.FreshFlat(0.05), speeds, workers=2, progress=False)

def scheduled():
    # The same on the run engine's thread scheduler.
    speeds = np.arange(10.0, 200.0, 1.0)
    wf.sweep(
        wf.Track.case_a(), None, wf.FreshFlat(0.05), speeds, workers=2, progress=False,
        scheduler="threads",
    )

work = {"batch": batch, "table": table, "sweep": sweep, "scheduled": scheduled}[sys.argv[1]]
t0 = time.perf_counter()
work()
full = time.perf_counter() - t0
timer = threading.Timer(0.1 * full, os.kill, (os.getpid(), signal.SIGINT))
t0 = time.perf_counter()
timer.start()
try:
    work()
except KeyboardInterrupt:
    print(f"interrupted {(time.perf_counter() - t0) / full:.4f}", flush=True)
    sys.exit(3)
print("finished", flush=True)
"""


@pytest.mark.slow
@pytest.mark.parametrize("work", ["batch", "table", "sweep", "scheduled"])
def test_ctrl_c_interrupts_parallel_work_inside_the_call(work):
    p = subprocess.run(
        [sys.executable, "-c", CHILD, work], capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 3, (p.stdout, p.stderr)
    word, fraction = p.stdout.split()
    assert word == "interrupted"
    # Signal at 0.1 of the work; one task per thread more, then the call returns.
    assert float(fraction) < 0.6, f"the call stopped at {fraction} of the uninterrupted time"


def test_uninterrupted_batch_and_table_are_unchanged():
    """The cancellable paths give the same results as before when nobody interrupts."""
    import numpy as np
    import wheelflat_rs as wf

    h = wf.hertz(100e3, 0.5, 0.3)
    n = 32
    dx, dy = 2.6 * h.a / n, 2.6 * h.b / n
    x = (np.arange(n) - (n - 1) / 2) * dx
    y = (np.arange(n) - (n - 1) / 2) * dy
    gap = x[:, None] ** 2 / 1.0 + y[None, :] ** 2 / 0.6
    forces = [60e3, 100e3, 140e3]
    batch = wf.solve_normal_contact_batch(np.stack([gap] * 3), dx, dy, forces=forces, tol=1e-10)
    for f, b in zip(forces, batch, strict=True):
        one = wf.solve_normal_contact(gap, dx, dy, force=f, tol=1e-10)
        assert np.array_equal(one.pressure, b.pressure)
        # Force balance of each solution.
        assert b.pressure.sum() * dx * dy == pytest.approx(f, rel=1e-9)
