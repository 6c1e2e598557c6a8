"""Kalker's contact of a round wheel on real profiles (``ProfilePair.contact``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from wheelflat_rs import profiles as P


def test_cylinder_on_a_crowned_rail_is_hertz():
    pair = P.ProfilePair(P.cylinder(), P.crowned_rail(0.3))
    h = pair.hertz(100e3)
    sol, (dx, dy), _ = pair.contact(100e3, grid=(100, 100))
    assert sol.approach == pytest.approx(h.approach, rel=1e-3)
    assert sol.contact_area == pytest.approx(np.pi * h.a * h.b, rel=1e-2)
    assert sol.pressure.max() == pytest.approx(h.p0, rel=5e-3)
    assert sol.force == pytest.approx(100e3, rel=1e-8)


def test_s1002_on_60e1_converges_under_grid_refinement():
    pair = P.ProfilePair(P.s1002(), P.rail_60e1(), inclination="1:40")
    window = (0.04, 0.018)
    approach, area = [], []
    for n in (50, 100, 200):
        sol, _, (x, y) = pair.contact(100e3, grid=(n, n), window=window)
        approach.append(sol.approach)
        area.append(sol.contact_area)
        # The pressure lies inside the window, on the rail's side of the contact point.
        assert sol.pressure[0].max() == 0.0 and sol.pressure[:, 0].max() == 0.0
    da = np.abs(np.diff(approach))
    dA = np.abs(np.diff(area))
    assert da[1] < da[0] and dA[1] < dA[0]
    assert da[1] < 1e-4 * approach[-1]
    assert dA[1] < 1e-2 * area[-1]
    # Not Hertz: the real lateral gap is not a parabola (the area differs by several %).
    h = pair.hertz(100e3)
    assert abs(area[-1] / (np.pi * h.a * h.b) - 1.0) > 0.03
    assert approach[-1] == pytest.approx(h.approach, rel=0.05)


def test_contact_window_errors_are_named():
    pair = P.ProfilePair(P.s1002(), P.rail_60e1(), inclination="1:40")
    with pytest.raises(ValueError, match="shared range"):
        pair.contact(100e3, window=(0.04, 0.5))
    with pytest.raises(ValueError, match="force"):
        pair.contact(-1.0)


def test_command_line_takes_the_profiles_for_hertz(capsys):
    from wheelflat_rs.cli import main

    argv = ["simulate", "--speed", "50", "--wheel-profile", "s1002", "--rail-profile", "60e1"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    k = P.ProfilePair(P.s1002(), P.rail_60e1(), inclination="1:40").k_hertz()
    assert f"K_H {k:.4g}" in out
    # the in-loop Kalker contact takes the flat on the profiles (tests/test_flat_on_profiles.py)
    assert main([*argv, "--contact", "kalker"]) == 0
    assert "profiles S1002 on 60E1" in capsys.readouterr().out
    assert main(["simulate", "--speed", "50", "--wheel-profile", "s1002"]) != 0
    assert "give both" in capsys.readouterr().err


def test_the_pairs_hertz_takes_the_local_radii_and_every_material_constant():
    # R_x and R_y from the profiles' own functions at the contact point, and a material that
    # differs from steel's defaults in all four constants.
    import wheelflat_rs as wf

    pair = P.ProfilePair(P.s1002(), P.rail_60e1(), inclination="1:40", wheel_radius=0.46)
    yw = pair.contact_y - pair.lateral_shift
    angle = math.atan(float(pair.wheel.slope(yw)))
    rx = (0.46 - float(pair.wheel(yw))) / math.cos(angle)
    ky = float(pair.wheel.curvature(yw)) + float(pair.mounted_rail.curvature(pair.contact_y))
    mat = {"E_rail": 205e9, "nu_rail": 0.31}
    want = wf.hertz(120e3, rx, 1.0 / ky, 190e9, 0.27, **mat)
    got = pair.hertz(120e3, 190e9, 0.27, **mat)
    for name in ("approach", "a", "b", "p0", "stiffness_constant"):
        assert getattr(got, name) == pytest.approx(getattr(want, name), rel=1e-12), name
    assert pair.k_hertz(190e9, 0.27, **mat) == pytest.approx(want.stiffness_constant, rel=1e-12)
