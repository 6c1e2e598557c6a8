"""A whole wheel with the in-loop Kalker contact or with tables: each defect's own 3-D contact
(its Kalker solve, its table) in its zone, once a turn, Hertz elsewhere
(``wheelflat_rs/_whole_wheel.py``, ``model/regions.rs``)."""

from __future__ import annotations

import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs.dynamics import (
    KalkerContact,
    Output,
    TableContact,
    Track,
    hertz_constant,
    simulate,
)

FLAT = wf.FreshFlat(0.05)
R = FLAT.wheel_radius


def _wheel_and_flat_alone(contact):
    """One fresh flat at 2 rad on a round wheel at 50 km/h with ``contact``: the whole wheel's
    run, the flat's own run started where the wheel's starts, and the wheel's Hertz run."""
    track = Track()
    x_f = track.default_flat_position()
    angle = 2.0
    wheel = wf.WheelSurface(defects=[(FLAT, angle)])
    r = simulate(track, None, wheel, speed_kmh=50, flat_position=x_f + R * angle, contact=contact)
    assert r.settings["k_hertz"] == pytest.approx(hertz_constant(0.5, 0.3), rel=1e-12)
    tb = (x_f - 0.5 * FLAT.length - r.settings["start_position"]) / r.settings["speed"]
    one = simulate(track, None, FLAT, speed_kmh=50, output=Output(time_before=tb), contact=contact)
    hertz = simulate(track, None, wheel, speed_kmh=50, flat_position=x_f + R * angle)
    return r, one, hertz


def test_a_defect_on_a_whole_wheel_is_that_flats_kalker_run_from_the_same_start():
    r, one, hertz = _wheel_and_flat_alone("kalker")
    assert r.settings["contact"] == "kalker"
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
    assert r.peak_force < 0.9 * hertz.peak_force
    assert r.stats["contact_solves"] > 100


def _table(flat):
    """A small table of ``flat``: 2 mm steps to 60 mm, 8 forces, 32 x 32 (0.2 s)."""
    return wf.contact_table(
        flat, np.arange(0.0, 0.0601, 0.002), np.linspace(10e3, 300e3, 8), grid=(32, 32)
    )


#: Defects on either side of the turn's wrap (6.2 and 0.1 rad) and half a turn away.
DEFECTS = [(FLAT, 6.2), (wf.CosineFlat(4e-4, 0.06), 0.1), (wf.RoundedFlat(5e-4), 3.0)]


@pytest.mark.parametrize("kind", ["kalker", "table"])
def test_each_defects_law_serves_its_zone_once_a_turn_and_hertz_elsewhere(kind):
    wheel = wf.WheelSurface(defects=DEFECTS, out_of_round=wf.Polygon(5, 4e-5))
    out = Output(revolutions=2, output_step=2e-5)
    if kind == "kalker":
        contact = "kalker"
        zones = [0.5 * f.length + KalkerContact().margin for f, _ in wheel.defects]
    else:
        contact = TableContact([_table(f) for f, _ in DEFECTS])
        zones = [0.06] * 3
    k = simulate(Track(), None, wheel, speed_kmh=70, contact=contact, output=out)
    h = simulate(Track(), None, wheel, speed_kmh=70, output=out)
    s = k.flat_position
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
    # In every zone, on each of the two turns, the defect's contact differs from Hertz's.
    for o, z in zip(own, zones, strict=True):
        here = np.abs(o) <= 0.5 * z
        turns = np.split(
            np.flatnonzero(here), np.flatnonzero(np.diff(np.flatnonzero(here)) > 1) + 1
        )
        assert len(turns) >= 2
        for t in turns:
            diff = np.abs(k.contact_force[0, t] - h.contact_force[0, t]).max()
            assert diff > 1e-3 * h.static_force[0], (z, diff)
    # The fresh flat's edge, across the wrap, on both turns: the peak well below Hertz's.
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


def test_a_defect_on_a_whole_wheel_is_that_flats_table_run_from_the_same_start():
    r, one, hertz = _wheel_and_flat_alone(TableContact(_table(FLAT)))
    # The same table; away from the flat, Hertz's law instead of the table's end values (the
    # static approach 0.02 um apart at 100 kN): measured 2e-5 of the peak, 26 N at most.
    assert r.peak_force == pytest.approx(one.peak_force, rel=2e-4)
    n = min(r.time.size, one.time.size)
    np.testing.assert_allclose(
        r.contact_force[:, :n], one.contact_force[:, :n], atol=1e-3 * one.peak_force
    )
    assert r.peak_force < 0.9 * hertz.peak_force


@pytest.mark.parametrize(
    ("tables", "match"),
    [
        (None, "needs one table per defect"),
        ([], "got 0 tables, expected one per defect \\(2\\)"),
        ("one", "got 1 tables"),
        ("swapped", "invalid table\\[0\\]: it is the table of a 'cosine' flat \\(depth 0.0004"),
    ],
)
def test_a_whole_wheels_tables_are_one_per_defect_in_order(tables, match):
    wheel = wf.WheelSurface(defects=DEFECTS[:2])
    t0, t1 = _table(DEFECTS[0][0]), _table(DEFECTS[1][0])
    given = {"one": t0, "swapped": [t1, t0]}[tables] if isinstance(tables, str) else tables
    with pytest.raises(ValueError, match=match):
        simulate(Track(), None, wheel, speed_kmh=50, contact=TableContact(given))
    # In order, they are taken, and a wheel of one defect takes its table alone.
    simulate(Track(), None, wheel, speed_kmh=50, contact=TableContact([t0, t1]))
    one = wf.WheelSurface(defects=DEFECTS[:1])
    simulate(Track(), None, one, speed_kmh=50, contact=TableContact(t0))


def test_a_whole_wheels_tables_cover_their_defects_in_the_runs_material():
    wheel = wf.WheelSurface(defects=[(FLAT, 1.0)])
    short = wf.contact_table(FLAT, np.arange(0.0, 0.0201, 0.002), [1e4, 1e5, 3e5], grid=(16, 16))
    with pytest.raises(ValueError, match=r"expected them to cover the defect, \+-0.025 m"):
        simulate(Track(), None, wheel, speed_kmh=50, contact=TableContact(short))
    soft = wf.contact_table(
        FLAT, np.arange(0.0, 0.0601, 0.005), [1e4, 1e5, 3e5], grid=(16, 16), E=200e9
    )
    with pytest.raises(ValueError, match=r"combined modulus of 1.0989e\+11 Pa"):
        simulate(Track(), None, wheel, speed_kmh=50, contact=TableContact(soft))
    # The table's material is the run's: taken.
    r = simulate(
        Track(),
        None,
        wheel,
        speed_kmh=50,
        contact=TableContact(soft),
        material=wf.Material(E=200e9),
    )
    assert r.peak_force > r.static_force[0]


@pytest.mark.parametrize("contact", ["kalker", "table"])
def test_a_whole_wheels_defect_on_real_profiles_is_refused_with_its_own_contact(contact):
    from wheelflat_rs import profiles as P

    pair = P.ProfilePair(P.s1002(), P.rail_60e1(), inclination="1:40", wheel_radius=0.5)
    flat = pair.with_flat(FLAT)
    wheel = wf.WheelSurface(defects=[(flat, 1.0)])
    law = TableContact([_table(FLAT)]) if contact == "table" else contact
    with pytest.raises(ValueError, match=r"defects\[0\] for contact .* a flat on real profiles"):
        simulate(Track(), None, wheel, speed_kmh=50, contact=law)
