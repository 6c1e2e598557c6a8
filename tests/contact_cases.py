"""Shared builders of the contact tests (not a test module)."""

import numpy as np
import wheelflat_rs as wf

E_STAR = wf.combined_modulus(210e9, 0.3, 210e9, 0.3)


def quadric_gap(n, a, b, curv_x, curv_y, margin=1.3, ny=None):
    """Gap curv_x x^2 + curv_y y^2 on a PCA of margin times the half-widths (a, b)."""
    ny = n if ny is None else ny
    dx, dy = 2 * margin * a / n, 2 * margin * b / ny
    x = (np.arange(n) - (n - 1) / 2) * dx
    y = (np.arange(ny) - (ny - 1) / 2) * dy
    return curv_x * x[:, None] ** 2 + curv_y * y[None, :] ** 2, dx, dy


def hertz_case(n=50, force=1e5, wheel_radius=0.5, rail_radius=0.3, margin=1.3):
    h = wf.hertz(force, wheel_radius, rail_radius)
    gap, dx, dy = quadric_gap(n, h.a, h.b, 0.5 / wheel_radius, 0.5 / rail_radius, margin=margin)
    return gap, dx, dy, h
