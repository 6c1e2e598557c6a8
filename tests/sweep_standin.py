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
