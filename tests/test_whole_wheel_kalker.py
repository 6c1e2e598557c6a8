"""A whole wheel with the in-loop Kalker contact: each defect's own 3-D contact in its zone,
once a turn, Hertz elsewhere (``wheelflat_rs/_whole_wheel.py``, ``model/regions.rs``)."""

from __future__ import annotations

import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs.dynamics import KalkerContact, Output, Track, hertz_constant, simulate

FLAT = wf.FreshFlat(0.05)
R = FLAT.wheel_radius


def test_a_defect_on_a_whole_wheel_is_that_flats_kalker_run_from_the_same_start():
    track = Track()
    x_f = track.default_flat_position()
    angle = 2.0
    wheel = wf.WheelSurface(defects=[(FLAT, angle)])
    r = simulate(track, None, wheel, speed_kmh=50, flat_position=x_f + R * angle, contact="kalker")
    assert r.settings["contact"] == "kalker"
    assert r.settings["k_hertz"] == pytest.approx(hertz_constant(0.5, 0.3), rel=1e-12)
    v = r.settings["speed"]
    x0 = r.settings["start_position"]
    tb = (x_f - 0.5 * FLAT.length - x0) / v
    one = simulate(track, None, FLAT, speed_kmh=50, output=Output(time_before=tb), contact="kalker")
    # The same law on the same flat: equal to the 24 x 24 grid's discretisation, which the
    # steps' slightly different positions (the wheel's irregularity is sampled over the turn)
    # move by where the PCA is refitted (up to about 1 % of the impact, the module doc of
    # model/kalker.rs).
    assert r.peak_force == pytest.approx(one.peak_force, rel=5e-3)
    n = min(r.time.size, one.time.size)
    np.testing.assert_allclose(
        r.contact_force[:, :n], one.contact_force[:, :n], atol=1e-2 * one.peak_force
    )
    # Kalker's contact of the fresh flat's edge, not Hertz's: about 18 % lower here.
    hertz = simulate(track, None, wheel, speed_kmh=50, flat_position=x_f + R * angle)
    assert r.peak_force < 0.9 * hertz.peak_force
    assert r.stats["contact_solves"] > 100


def test_kalker_solves_in_each_zone_once_a_turn_and_hertz_elsewhere():
    # Defects on either side of the turn's wrap (6.2 and 0.1 rad) and half a turn away.
    wheel = wf.WheelSurface(
        defects=[(FLAT, 6.2), (wf.CosineFlat(4e-4, 0.06), 0.1), (wf.RoundedFlat(5e-4), 3.0)],
        out_of_round=wf.Polygon(5, 4e-5),
    )
    out = Output(revolutions=2, output_step=2e-5)
    k = simulate(Track(), None, wheel, speed_kmh=70, contact="kalker", output=out)
    h = simulate(Track(), None, wheel, speed_kmh=70, output=out)
    s = k.flat_position
    zones = [0.5 * f.length + KalkerContact().margin for f, _ in wheel.defects]
    # The defect's own position of every sample, and whether it lies in the defect's zone.
    own = [(s - R * a + np.pi * R) % (2 * np.pi * R) - np.pi * R for _, a in wheel.defects]
    inside = np.zeros(s.size, bool)
    for o, z in zip(own, zones, strict=True):
        inside |= np.abs(o) <= z
    first = int(np.argmax(inside))
    assert first > 100
    # Until the first zone, the far law is the Hertz run's, and so is the whole run (but for
    # the last step before it, whose stages reach into the zone: steps are at most 0.1 ms).
    before = first - 10
    np.testing.assert_allclose(k.contact_force[:, :before], h.contact_force[:, :before], rtol=1e-9)
    # In every zone, on each of the two turns, Kalker's contact differs from Hertz's.
    for o, z in zip(own, zones, strict=True):
        here = np.abs(o) <= 0.5 * z
        turns = np.split(
            np.flatnonzero(here), np.flatnonzero(np.diff(np.flatnonzero(here)) > 1) + 1
        )
        assert len(turns) >= 2
        for t in turns:
            diff = np.abs(k.contact_force[0, t] - h.contact_force[0, t]).max()
            assert diff > 1e-3 * h.static_force[0], (z, diff)
    # The fresh flat's edge, across the wrap, on both turns: Kalker's peak well below Hertz's.
    here = np.abs(own[0]) <= zones[0]
    turns = np.split(np.flatnonzero(here), np.flatnonzero(np.diff(np.flatnonzero(here)) > 1) + 1)
    assert len(turns) == 2
    for t in turns:
        assert k.contact_force[0, t].max() < 0.92 * h.contact_force[0, t].max()


def test_a_wheel_without_defects_takes_hertz_everywhere():
    wheel = wf.WheelSurface(out_of_round=[wf.Polygon(8, 6e-5), wf.Polygon(2, 1e-4, 0.3)])
    k = simulate(Track(), None, wheel, speed_kmh=90, contact="kalker")
    h = simulate(Track(), None, wheel, speed_kmh=90)
    np.testing.assert_allclose(k.contact_force, h.contact_force, rtol=1e-12)
    assert k.stats["contact_solves"] == 0


def test_both_wheels_of_a_locked_wheelset_with_kalker():
    wheel = wf.WheelSurface(defects=[(FLAT, 1.0)])
    r = simulate(Track(), None, wheel, speed_kmh=60, contact="kalker", flat_wheel="both")
    np.testing.assert_allclose(r.contact_force[0], r.contact_force[1], rtol=1e-6, atol=1.0)
    one = simulate(Track(), None, wheel, speed_kmh=60, contact="kalker")
    assert r.peak_force != pytest.approx(one.peak_force, rel=1e-4)
