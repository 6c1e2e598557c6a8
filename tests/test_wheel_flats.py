"""Defects on several wheels of one run: ``simulate(..., flats={wheel: (flat, angle)})``."""

from __future__ import annotations

import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs.dynamics import Output, TableContact, Track, simulate
from wheelflat_rs.vehicles import Bogie

FLAT = wf.FreshFlat(0.05)


def test_the_same_angle_on_both_wheels_is_the_locked_wheelset():
    both = simulate(Track(), None, FLAT, speed_kmh=50, flat_wheel="both")
    r = simulate(Track(), None, None, speed_kmh=50, flats={"left": FLAT, "right": (FLAT, 0.0)})
    assert r.contact_force.shape == both.contact_force.shape
    scale = both.contact_force.max()
    np.testing.assert_allclose(r.contact_force, both.contact_force, rtol=0, atol=1e-6 * scale)
    assert r.peak_force == pytest.approx(both.peak_force, rel=1e-6)


def test_a_later_defect_leaves_the_run_as_it_was_until_it_arrives():
    angle = 0.6
    one = simulate(Track(), None, FLAT, speed_kmh=50)
    r = simulate(Track(), None, None, speed_kmh=50, flats={"left": FLAT, "right": (FLAT, angle)})
    v = r.settings["speed"]
    # The right wheel's defect meets the rail R angle after the left one: its force peaks that
    # much later, near the left's own delay after its flat centre.
    delay = FLAT.wheel_radius * angle / v
    t_left = r.time[np.argmax(r.contact_force[0])]
    t_right = r.time[np.argmax(r.contact_force[1])]
    assert t_right - t_left == pytest.approx(delay, abs=2e-4)
    # Until the right wheel's defect reaches its contact nothing differs from the one-flat run.
    arrives = r.flat_time + (0.5 * (-FLAT.length) + FLAT.wheel_radius * angle) / v
    before = r.time < arrives - 1e-4
    n = min(one.time.size, r.time.size)
    sel = before[:n]
    assert sel.sum() > 100
    np.testing.assert_allclose(
        r.contact_force[:, :n][:, sel], one.contact_force[:, :n][:, sel], rtol=1e-6, atol=1e-3
    )
    # The run lasts until the later defect has passed, time_after included.
    assert r.time[-1] >= t_right + 0.02


def test_different_flats_with_hertz_and_the_reference_is_the_first():
    cos = wf.CosineFlat(5e-4, 0.1)
    r = simulate(Track(), None, None, speed_kmh=50, flats={"right": FLAT, "left": (cos, 0.4)})
    assert r.settings["flat_wheel"] == 1
    assert "CosineFlat" in r.settings["wheel_defects"]
    single = simulate(Track(), None, FLAT, speed_kmh=50, flat_wheel="right")
    assert r.peak_force == pytest.approx(single.peak_force, rel=1e-6)
    assert r.contact_force[0].max() > 1.2e5


def test_flats_on_two_wheelsets_of_a_bogie_at_the_same_angle_strike_together():
    r = simulate(
        Track(), Bogie(), None, speed_kmh=50, flats={(0, "left"): FLAT, (1, "left"): (FLAT, 0.0)}
    )
    t = r.time[np.argmax(r.contact_force, axis=1)]
    assert abs(t[0] - t[2]) < 5e-5
    assert r.contact_force[2].max() > 2e5


def test_table_contact_needs_the_same_flat_on_every_wheel():
    positions = np.linspace(0.0, 0.04, 9)
    table = wf.contact_table(FLAT, positions, np.geomspace(1e4, 4e5, 6), grid=(20, 20))
    contact = TableContact(table=table)
    out = Output(time_after=0.005)
    r = simulate(
        Track(),
        None,
        None,
        speed_kmh=50,
        contact=contact,
        output=out,
        flats={"left": FLAT, "right": (FLAT, 0.5)},
    )
    assert r.contact_force[1].max() > 1.5e5
    with pytest.raises(ValueError, match="must be that flat"):
        simulate(
            Track(),
            None,
            None,
            speed_kmh=50,
            contact=contact,
            flats={"left": FLAT, "right": (wf.CosineFlat(5e-4, 0.1), 0.5)},
        )


@pytest.mark.parametrize(
    "flats, match",
    [
        ({}, "expected a dict"),
        ({"left": (FLAT, -0.1)}, r"angle in \[0, 2 pi\)"),
        ({"left": (FLAT, 7.0)}, r"angle in \[0, 2 pi\)"),
        ({"left": FLAT, 0: FLAT}, "same wheel"),
        ({"left": FLAT, "middle": FLAT}, "flat_wheel"),
        ({"left": FLAT, "right": (wf.FreshFlat(0.05, wheel_radius=0.45), 0.1)}, "radius"),
        ({"both": FLAT}, "name each wheel"),
        ({"left": FLAT, (0, "both"): (FLAT, 0.2)}, "name each wheel"),
    ],
)
def test_bad_flats_are_named(flats, match):
    with pytest.raises(ValueError, match=match):
        simulate(Track(), None, None, speed_kmh=50, flats=flats)


def test_the_reference_flat_and_flats_together():
    r = simulate(Track(), None, FLAT, speed_kmh=50, flats={"right": (FLAT, 0.3)})
    assert r.settings["flat_wheel"] == 0 and r.contact_force[1].max() > 2e5
    with pytest.raises(ValueError, match="carries the reference flat"):
        simulate(Track(), None, FLAT, speed_kmh=50, flats={"left": (FLAT, 0.3)})
    # The partner of a flat on both wheels carries the flat already.
    with pytest.raises(ValueError, match="carries neither the flat"):
        simulate(Track(), None, FLAT, speed_kmh=50, flat_wheel="both", flats={"right": (FLAT, 1.0)})
