"""Defects of a whole wheel near enough for one contact patch to reach two of them: merged into
one sampled surface for the in-loop Kalker law (``WheelSurface.merged``,
``wheelflat_rs/_wheel_merge.py``), refused with contact tables."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs import _whole_wheel
from wheelflat_rs.dynamics import KalkerContact, TableContact, Track, hertz_constant, simulate

R, RR = 0.5, 0.3
FRESH = wf.FreshFlat(0.05)
ROUNDED = wf.RoundedFlat(5e-4)
#: The rounded flat's centre 10 mm past the fresh flat's edge and its own half length.
GAP = 0.01
OFFSET = 0.5 * FRESH.length + GAP + 0.5 * ROUNDED.length


def _pair(angle=1.0, far=True, **kw):
    defects = [(FRESH, angle), (ROUNDED, angle + OFFSET / R)]
    if far:
        defects.append((FRESH, angle + 3.0))
    return wf.WheelSurface(defects=defects, **kw)


def _circle(r, x):
    return r - np.sqrt(r * r - x * x)


def test_defects_whose_zones_overlap_become_one_surface_and_the_others_stay():
    wheel = _pair(out_of_round=wf.Polygon(4, 3e-5))
    m = wheel.merged()
    assert len(m.defects) == 2
    (surf, centre), (far, far_angle) = m.defects
    assert isinstance(surf, wf.SampledSurface)
    # Centred on the middle of the pair's joint extent.
    lo = 1.0 - 0.5 * FRESH.length / R
    hi = 1.0 + (OFFSET + 0.5 * ROUNDED.length) / R
    assert centre == pytest.approx(0.5 * (lo + hi), abs=1e-12)
    assert far is FRESH and far_angle == pytest.approx(4.0, abs=1e-12)
    assert m.out_of_round == wheel.out_of_round
    # The same wheel: its removal across the pair, on and off the contact line, and r(s).
    theta = np.linspace(lo - 0.03, hi + 0.03, 4001)
    np.testing.assert_allclose(m.removal(theta, 0.0), wheel.removal(theta, 0.0), atol=3e-7)
    # Between the 0.5 mm lateral lines, next to the fresh flat's kinked edge (which its
    # lateral law moves along the arc with eta), the bicubic patches are within 2 um.
    for eta in (0.004, -0.011):
        np.testing.assert_allclose(m.removal(theta, eta), wheel.removal(theta, eta), atol=2e-6)
    s = R * theta[::40]
    np.testing.assert_allclose(m.irregularity(s), wheel.irregularity(s), atol=2e-7)


def test_a_wheel_whose_zones_do_not_overlap_is_returned_itself():
    wheel = _pair()
    assert wheel.merged(margin=0.0) is wheel  # edges 10 mm apart, zones the defects alone
    assert len(wheel.merged(margin=0.006).defects) == 2  # zones 6 mm past each edge
    apart = wf.WheelSurface(defects=[(FRESH, 1.0), (ROUNDED, 1.0 + (OFFSET + 0.031) / R)])
    assert apart.merged(margin=0.015) is apart  # edges 41 mm apart, zones 2 x 15 mm
    assert len(apart.merged(margin=0.021).defects) == 1


def test_a_chain_of_overlaps_across_the_turns_wrap_is_one_group():
    # Three defects, each overlapping the next, the middle one on the wrap at 0 rad.
    step = OFFSET / R
    wheel = wf.WheelSurface(
        defects=[(ROUNDED, 2.0 * math.pi - step), (FRESH, 0.0), (ROUNDED, step), (FRESH, 3.0)]
    )
    m = wheel.merged()
    assert len(m.defects) == 2
    surf, centre = m.defects[0]
    assert math.remainder(centre, 2.0 * math.pi) == pytest.approx(0.0, abs=1e-9)
    theta = np.linspace(-2.0 * step, 2.0 * step, 2001)
    np.testing.assert_allclose(m.removal(theta), wheel.removal(theta), atol=3e-7)
    assert m.removal(np.array([-step, 0.0, step])).min() > 4e-4


def test_defects_covering_the_whole_circumference_are_refused():
    n = 40  # rounded flats of 63 mm every 78.5 mm around the wheel, zones overlapping
    wheel = wf.WheelSurface(defects=[(ROUNDED, 2.0 * math.pi * k / n) for k in range(n)])
    with pytest.raises(ValueError, match="cover the whole circumference"):
        wheel.merged()


@pytest.mark.parametrize("margin", [-0.01, math.nan, "2 cm", True])
def test_a_bad_margin_is_refused(margin):
    with pytest.raises(ValueError, match="invalid margin"):
        _pair().merged(margin=margin)


def test_the_merged_contact_sees_both_defects_where_one_patch_reaches_them():
    """Midway between the two edges (5 mm from each) at 100 kN the patch lies on both: the
    merged surface's contact is the one of the wheel's own gap, solved independently on a
    0.25 mm grid from ``WheelSurface.removal``; either defect's own law misses the other."""
    wheel = _pair(far=False)
    surf, centre = wheel.merged().defects[0]
    s = R * 1.0 + 0.5 * FRESH.length + 0.5 * GAP
    force = 100e3
    x = (np.arange(240) - 119.5) * 0.25e-3
    y = (np.arange(80) - 39.5) * 0.25e-3
    removal = np.stack([wheel.removal((s - x) / R, float(e)) for e in y], axis=1)
    gap = _circle(R, x)[:, None] + removal + _circle(RR, y)[None, :] - wheel.irregularity(s)
    assert gap.min() == pytest.approx(0.0, abs=1e-7)
    ref = wf.solve_normal_contact(gap, 0.25e-3, 0.25e-3, force=force).approach
    merged = wf.flat_contact(surf, s - R * centre, force).approach
    assert merged == pytest.approx(ref, rel=1e-3)
    alone = [
        wf.flat_contact(FRESH, s - R * 1.0, force).approach,
        wf.flat_contact(ROUNDED, s - R * 1.0 - OFFSET, force).approach,
    ]
    assert max(abs(a / ref - 1.0) for a in alone) > 5e-3


def test_the_kalker_law_of_a_whole_wheel_takes_the_merged_defects():
    wheel = _pair()
    k_h = hertz_constant(R, RR)
    spec = _whole_wheel.kalker_regions(wheel, k_h, 0.02)
    m = wheel.merged(0.02)
    assert [c for c, _ in spec["regions"]] == pytest.approx([R * a for _, a in m.defects])
    assert len(spec["regions"]) == 2
    # Without a margin the zones of the edges 10 mm apart do not meet: each its own.
    spec0 = _whole_wheel.kalker_regions(wheel, k_h, 0.0)
    assert [c for c, _ in spec0["regions"]] == pytest.approx([R * a for _, a in wheel.defects])


def test_a_kalker_run_over_near_defects_merges_them_by_its_margin(monkeypatch):
    track = Track()
    wheel = _pair(angle=2.0, far=False)
    x_f = track.default_flat_position()
    asked = []
    merge = wf.WheelSurface.merged

    def spy(self, margin=0.02):
        asked.append(margin)
        return merge(self, margin)

    monkeypatch.setattr(wf.WheelSurface, "merged", spy)
    law = KalkerContact(margin=0.017)
    r = simulate(track, None, wheel, speed_kmh=50, flat_position=x_f + R * 2.0, contact=law)
    assert asked == [0.017]
    h = simulate(track, None, wheel, speed_kmh=50, flat_position=x_f + R * 2.0)
    assert r.stats["contact_solves"] > 100
    # The fresh flat's edge strikes below Hertz's, as for the flat alone.
    assert r.peak_force < 0.9 * h.peak_force
    # Between the two edges the merged law serves: a force on the round wheel there
    # differs from Hertz's (the patch rests on both edges).
    own = np.remainder(r.flat_position - R * 2.0 + math.pi * R, 2.0 * math.pi * R) - math.pi * R
    between = np.abs(own - 0.5 * FRESH.length - 0.5 * GAP) < 0.5 * GAP
    assert between.any()
    diff = np.abs(r.contact_force[0, between] - h.contact_force[0, between]).max()
    assert diff > 1e-2 * h.static_force[0]


def _table(flat, reach=0.06, lo=0.0):
    return wf.contact_table(
        flat, np.arange(lo, reach + 1e-4, 0.004), np.linspace(10e3, 300e3, 6), grid=(24, 24)
    )


def test_tables_of_defects_one_patch_can_reach_are_refused_with_the_remedy():
    wheel = _pair(far=False)
    with pytest.raises(ValueError) as refused:
        simulate(
            Track(),
            None,
            wheel,
            speed_kmh=50,
            contact=TableContact([_table(FRESH), _table(ROUNDED)]),
        )
    assert re.search(r"defects 0 and 1 for contact tables: 10\.0 mm apart", str(refused.value))
    assert re.search(r"wheel\.merged\(\)", str(refused.value))
    # The patch at 300 kN is 21.5 mm long (Hertz): 25 mm apart is allowed.
    a = wf.hertz(300e3, R, RR).a
    assert 2.0 * a == pytest.approx(0.0215, abs=5e-4)
    far = wf.WheelSurface(
        defects=[(FRESH, 1.0), (ROUNDED, 1.0 + (OFFSET - GAP + 2.0 * a + 5e-4) / R)]
    )
    tables = TableContact([_table(FRESH), _table(ROUNDED)])
    r = simulate(Track(), None, far, speed_kmh=50, contact=tables)
    assert r.peak_force > r.static_force[0]


def test_the_merged_wheel_runs_with_one_table_per_merged_defect():
    wheel = _pair(far=False)
    m = wheel.merged()
    ((surf, _),) = m.defects
    reach = 0.004 * math.ceil((0.5 * surf.length + 0.02) / 0.004)
    table = _table(surf, reach=reach, lo=-reach)  # not symmetric: both sides
    r = simulate(Track(), None, m, speed_kmh=50, contact=TableContact([table]))
    assert r.peak_force > 1.2 * r.static_force[0]


def test_the_command_line_refuses_tables_of_near_defects_before_computing_them(capsys, tmp_path):
    from wheelflat_rs.cli import main
    from wheelflat_rs.wheel_file import write_wheel

    write_wheel(_pair(far=False), tmp_path / "w.toml")
    argv = ["simulate", "--wheel", str(tmp_path / "w.toml"), "--speed", "50"]
    cache = tmp_path / "cache"
    rc = main(
        [*argv, "--contact", "table", "--cache-dir", str(cache), "--out", str(tmp_path / "o")]
    )
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1
    assert "defects 0 and 1 for contact tables: 10.0 mm apart" in err
    assert "--contact kalker merges them" in err
    assert not cache.exists() and not (tmp_path / "o").exists()


def test_a_group_longer_than_a_sampled_surface_takes_is_refused_and_the_limit_holds():
    from wheelflat_rs import _wheel_merge

    # Rounded flats 68 mm apart, each overlapping its neighbours: three fit in a surface
    # (+-125 mm on a 0.5 m wheel) with the contact reach on either side, four do not.
    step = 0.068 / R
    three = wf.WheelSurface(defects=[(ROUNDED, 0.2 + k * step) for k in range(3)])
    surf, centre = three.merged().defects[0]
    assert centre == pytest.approx(0.2 + step, abs=1e-9)
    assert surf.xi.size * surf.eta.size <= _wheel_merge.MAX_MERGED_SAMPLES
    assert surf.xi.size % 2 == 1 and surf.xi[0] == -surf.xi[-1]
    assert surf.length == pytest.approx(2 * 0.068 + ROUNDED.length, rel=2e-3)
    four = wf.WheelSurface(defects=[(ROUNDED, 0.2 + k * step) for k in range(4)])
    with pytest.raises(ValueError, match=r"defects \[0, 1, 2, 3\]: .* more than a sampled"):
        four.merged()
    with pytest.raises(ValueError, match="more than a sampled surface takes"):
        simulate(Track(), None, four, speed_kmh=50, contact="kalker")
    # A sample limit below the grid's size coarsens the arc, keeping the grid symmetric.
    old = _wheel_merge.MAX_MERGED_SAMPLES
    try:
        _wheel_merge.MAX_MERGED_SAMPLES = 200_000
        coarse, _ = three.merged().defects[0]
    finally:
        _wheel_merge.MAX_MERGED_SAMPLES = old
    assert coarse.xi.size * coarse.eta.size <= 200_000 < surf.xi.size * surf.eta.size
    assert coarse.xi.size % 2 == 1 and coarse.xi[0] == -coarse.xi[-1]
    theta = np.linspace(0.2 - 0.05 / R, 0.2 + 2 * step + 0.05 / R, 3001)
    np.testing.assert_allclose(three.merged().removal(theta), three.removal(theta), atol=1e-8)


def test_the_merged_wheel_keeps_the_rail_radius():
    f = wf.FreshFlat(0.05, rail_radius=0.25)
    g = wf.RoundedFlat(5e-4, rail_radius=0.25)
    wheel = wf.WheelSurface(rail_radius=0.25, defects=[(f, 1.0), (g, 1.0 + OFFSET / R)])
    m = wheel.merged()
    surf, _ = m.defects[0]
    assert m.rail_radius == surf.rail_radius == 0.25
    theta = np.linspace(1.0 - 0.04 / R, 1.0 + (OFFSET + 0.04) / R, 2001)
    for eta in (0.0, 0.006):
        np.testing.assert_allclose(m.removal(theta, eta), wheel.removal(theta, eta), atol=2e-6)
