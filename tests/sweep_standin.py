"""A cheap, deterministic stand-in for one simulation, to exercise the sweep engine.

A single-degree-of-freedom oscillator (wheel on a contact spring) driven through a cosine dip,
integrated by fixed-step RK4 in numpy: enough floating-point work that a change of operation order
would change the bits, and cheap enough for many runs.
"""

import time

import numpy as np


def oscillator_run(params, shared):
    speed = float(params["speed_kmh"]) / 3.6
    depth = float(params.get("flat.depth", 1e-4))
    length = float(params.get("flat.length", 0.05))
    stiffness = float(params.get("track.stiffness", 1e8))
    scale = 1.0
    if "table" in shared:
        scale = float(shared["table"]["scale"])
    if params.get("sleep"):
        time.sleep(float(params["sleep"]))
    m, c = 600.0, 2e4
    dt = 2e-5
    n = 400
    y = np.zeros(2)

    def rhs(t, y):
        s = speed * t - 0.002
        r = np.where(abs(s) < length / 2, 0.5 * depth * (1 + np.cos(2 * np.pi * s / length)), 0.0)
        f = stiffness * scale * (y[0] + r)
        return np.array([y[1], (-f - c * y[1]) / m])

    peak = 0.0
    for k in range(n):
        t = k * dt
        k1 = rhs(t, y)
        k2 = rhs(t + dt / 2, y + dt / 2 * k1)
        k3 = rhs(t + dt / 2, y + dt / 2 * k2)
        k4 = rhs(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        peak = max(peak, abs(stiffness * y[0]))
    return {"peak_force": float(peak), "final_velocity": float(y[1])}


def failing_run(params, shared):
    if params["speed_kmh"] == 40.0:
        raise ValueError("speed 40 is not allowed")
    return {"peak_force": float(params["speed_kmh"]) * 2.0}


def build_table(scale):
    return {"scale": scale}


class CosineDip:
    """A picklable flat for the dynamics: a cosine dip of ``depth`` over ``length``."""

    def __init__(self, depth, length, wheel_radius=0.5):
        self.depth, self.length, self.wheel_radius = depth, length, wheel_radius

    def irregularity(self, s):
        s = np.asarray(s, dtype=float)
        inside = np.abs(s) < self.length / 2
        return np.where(inside, 0.5 * self.depth * (1 + np.cos(2 * np.pi * s / self.length)), 0.0)


class PowerLawTable:
    """A contact table in the form the dynamics reads: positions and an eq. 10 fit per position
    (here K grows a little away from the flat centre, so the table is not Hertz)."""

    def __init__(self, k_hertz, n=41, half_width=0.04):
        self.positions = np.linspace(0.0, half_width, n)
        self.k = k_hertz * (0.8 + 0.2 * self.positions / half_width)

    def fit(self):
        return self.k, np.full_like(self.k, 1.5)


BUILT_TABLES = []  # (pid, args) of every table built by make_table in this process


def make_table(flat, positions, forces, scale=1.0):
    """A table builder with the signature of wheelflat_rs.contact_table (for study files)."""
    import os

    BUILT_TABLES.append((os.getpid(), flat.depth, scale))
    from wheelflat_rs import hertz_constant

    return PowerLawTable(scale * hertz_constant(), n=len(positions), half_width=max(positions))


def built_tables():
    return list(BUILT_TABLES)


def oscillator_run_with_pid(params, shared):
    import os

    return {**oscillator_run(params, shared), "pid": os.getpid()}


# A study of contact-table runs: 4 distinct (flat, table) pairs x 3 speeds.
TABLE_STUDY = """
    [fixed]
    flat.type = "sweep_standin:CosineDip"
    flat.length = 0.05
    contact = "table"
    table.builder = "sweep_standin:make_table"
    table.positions = [0.0, 0.01, 0.02, 0.03]
    table.forces = [5e4, 1e5, 2e5]
    simulate.time_before = 0.001
    simulate.time_after = 0.004

    [grid]
    flat.depth = [1e-4, 3e-4]
    table.scale = [1.0, 1.2]
    speed_kmh = [40.0, 80.0, 120.0]
"""
