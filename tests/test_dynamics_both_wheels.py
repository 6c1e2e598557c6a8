"""A flat on both wheels of the wheelset at the same angle (flat_wheel="both")."""

from __future__ import annotations

import csv

import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs.cli import main


@pytest.fixture(scope="module")
def track():
    return wf.Track.case_a()


def test_both_wheels_of_a_symmetric_wheelset_respond_alike(track):
    flat = wf.FreshFlat(length=0.05)
    both = wf.simulate(track, None, flat, speed_kmh=50, flat_wheel="both")
    left = wf.simulate(track, None, flat, speed_kmh=50, flat_wheel="left")
    f0, f1 = both.contact_force
    assert np.abs(f0 - f1).max() < 1e-9 * both.peak_force
    np.testing.assert_array_equal(both.static_force, left.static_force)
    assert both.peak_force == pytest.approx(max(f0.max(), f1.max()), rel=2e-3)
    # The flat wheel's own impact dominates; the wheelset's roll changes it a little.
    assert both.peak_force == pytest.approx(left.peak_force, rel=0.02)
    assert both.peak_force != left.peak_force
    assert both.settings["flat_both"] and not left.settings["flat_both"]
    assert both.to_xarray().attrs["flat_wheel_name"] == "both"


def test_small_flats_superpose(track):
    # In the small-amplitude limit the model is linear: the left wheel's force change with the
    # flat on both wheels is the sum of its changes with the flat on each wheel alone (each
    # measured from a run with a vanishing flat, which holds the sleeper-passing response).
    def left_force(depth, wheel):
        flat = wf.CosineFlat(depth, 0.08)
        return wf.simulate(track, None, flat, speed_kmh=30, flat_wheel=wheel).contact_force[0]

    base = left_force(1e-9, "left")
    d = {w: left_force(1e-5, w) - base for w in ("both", "left", "right")}
    scale = np.abs(d["both"]).max()
    assert scale > 500.0  # a 10 um flat changes the force by about 1 kN
    # The other wheel's flat matters: through the wheelset's roll, 19 % of the own one's.
    assert 0.1 < np.abs(d["right"]).max() / np.abs(d["left"]).max() < 0.3
    assert np.abs(d["both"] - d["left"] - d["right"]).max() < 1e-3 * scale


def test_flat_wheel_is_checked(track):
    with pytest.raises(ValueError, match=r"flat_wheel: got 'all', expected 0/'left', 1/'right'"):
        wf.simulate(track, None, wf.FreshFlat(length=0.05), speed_kmh=50, flat_wheel="all")


@pytest.mark.parametrize("flag", [["--flat-wheel", "both"], ["--flat-both"]])
def test_command_line_flat_on_both_wheels(tmp_path, capsys, flag):
    out = tmp_path / "run.csv"
    rc = main(["simulate", *flag, "--speed", "50", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    left = np.array([float(r["force_left_kN"]) for r in rows])
    right = np.array([float(r["force_right_kN"]) for r in rows])
    np.testing.assert_allclose(left, right, rtol=1e-9)
    assert left.max() > 200.0
