"""A flat on real wheel and rail profiles: the rail's term of the gap is the profiles' lateral gap.

Checks: a cylinder on a crowned rail given as profiles is the paper's flat on the crowned rail
(irregularity, gap, contacts, tables); on S1002 / 60E1 the gap is the sum the physics reference
writes (composed here from the profiles and the flat's removal), the irregularity is the minimum
of that gap over a fine grid, far from the flat the contact is the round wheel's on the profiles,
and the table and in-loop contact agree in the dynamics.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from wheelflat_rs import geometry as G
from wheelflat_rs import profiles as P
from wheelflat_rs import tables as T
from wheelflat_rs.cli import main
from wheelflat_rs.dynamics import HertzContact, KalkerContact, TableContact, Track, simulate

R = 0.46


def _crowned_pair(radius: float = 0.3) -> P.ProfilePair:
    return P.ProfilePair(
        P.cylinder(0.035), P.crowned_rail(radius), inclination=None, wheel_radius=R
    )


def _s1002_pair() -> P.ProfilePair:
    return P.ProfilePair(P.s1002(), P.rail_60e1(), inclination="1:40", wheel_radius=R)


FLATS = {
    "fresh, scaled": G.FreshFlat(depth=0.9e-3, wheel_radius=R, lateral=True),
    "fresh, uniform": G.FreshFlat(depth=0.9e-3, wheel_radius=R, lateral=False),
    # longer than 4 sqrt(R d): its centre section does not govern, the search goes across
    "long rounded, scaled": G.RoundedFlat(
        depth=0.6e-3, length=6.0 * math.sqrt(R * 0.6e-3), wheel_radius=R, lateral=True
    ),
    "cosine, ground": G.CosineFlat(depth=0.5e-3, length=0.05, wheel_radius=R, lateral="ground"),
}


@pytest.mark.parametrize("name", list(FLATS))
def test_a_cylinder_on_a_crowned_rail_as_profiles_is_the_crowned_flat(name):
    flat = FLATS[name]
    on = _crowned_pair().with_flat(flat)
    s = np.linspace(-0.04, 0.04, 41)
    np.testing.assert_allclose(on.irregularity(s), flat.irregularity(s), rtol=0, atol=1e-10)
    for pos in (0.0, 0.012, 0.2):
        window = (-0.035, 0.035, -0.02, 0.02)
        h_on = on.gap(pos, 40, 30, window=window)[0]
        h_flat = flat.gap(pos, 40, 30, window=window)[0]
        np.testing.assert_allclose(h_on, h_flat, rtol=0, atol=1e-11)


@pytest.mark.parametrize("name", ["fresh, scaled", "fresh, uniform", "cosine, ground"])
def test_contacts_on_crowned_profiles_are_the_crowned_contacts(name):
    # The windows are found by a two-sided search on profiles, by the symmetric one on the
    # crown: the fitted PCAs can differ by an aspect step, and the contacts by the grid's
    # discretisation, which 48 x 48 holds to a few parts in 1e3 (1.6 % at 24 x 24 for the
    # conformal contact of a fresh flat ground by the rail, centred).
    flat = FLATS[name]
    on = _crowned_pair().with_flat(flat)
    for pos in (0.0, 0.012, 0.2):
        a = T.flat_contact(flat, pos, 100e3, grid=(48, 48))
        b = T.flat_contact(on, pos, 100e3, grid=(48, 48))
        assert b.approach == pytest.approx(a.approach, rel=5e-3), pos
        assert b.contact_area == pytest.approx(a.contact_area, rel=3e-2), pos


@pytest.mark.parametrize("lateral", [False, "ground"])
def test_the_gap_on_s1002_60e1_is_the_sum_of_the_physics_reference(lateral):
    # h = c_R(x) + Delta(x - s, y) + g(y) - r(s), with g the profiles' gap about the contact
    # point and, ground by the rail, Delta = max(Delta_0 - g, 0).
    pair = _s1002_pair()
    flat = G.FreshFlat(depth=0.9e-3, wheel_radius=R, lateral=lateral)
    on = pair.with_flat(flat)
    s, nx, ny = 0.006, 40, 30
    window = (-0.03, 0.03, -0.015, 0.02)
    h, dx, dy, x0, y0 = on.gap(s, nx, ny, window=window)
    x = x0 + (np.arange(nx) - (nx - 1) / 2) * dx
    y = y0 + (np.arange(ny) - (ny - 1) / 2) * dy
    g = pair.gap(pair.contact_y + y)
    d0 = np.array([flat.removed(xi - s, 0.0) for xi in x])
    c_r = R - np.sqrt(R * R - x * x)
    removal = d0[:, None] if lateral is False else np.maximum(d0[:, None] - g[None, :], 0.0)
    raw = c_r[:, None] + removal + g[None, :]
    r = float(on.irregularity(s))
    np.testing.assert_allclose(h, np.maximum(raw - r, 0.0), rtol=0, atol=1e-10)
    # g >= 0 is 0 at the contact point and Delta_0 does not depend on y: r(s) is the centre
    # line's minimum, brute force on 0.1 um steps (the flat's edge is a kink)
    xs = np.linspace(-0.04, 0.04, 800_001)
    line = R - np.sqrt(R * R - xs * xs) + np.asarray(flat.removed(xs - s, 0.0))
    assert r == pytest.approx(line.min(), abs=1e-8)


def _brute_irregularity(on, pair, x, y, s):
    """min over the grid ``x`` by ``y`` of ``c_R(x) + Delta(x - s, y) + g(y)``."""
    g = pair.gap(pair.contact_y + y)
    c_r = R - np.sqrt(R * R - x * x)
    rem = np.stack([np.asarray(on.removed(x - s, yj)) for yj in y], axis=1)
    return (c_r[:, None] + rem + g[None, :]).min()


def test_the_irregularity_across_the_tread_is_the_gaps_minimum():
    # the depth-scaled law on the profiles: each section's depth is d0 - g(eta); the minimum
    # over x and y of c_R + Delta + g, brute force on a fine grid
    pair = _s1002_pair()
    flat = FLATS["long rounded, scaled"]
    on = pair.with_flat(flat)
    x = np.linspace(-0.06, 0.06, 2401)
    y = np.linspace(-0.02, 0.035, 5501)
    for s in (0.0, 0.015, 0.03):
        brute = _brute_irregularity(on, pair, x, y, s)
        r = float(on.irregularity(s))
        assert r <= brute + 1e-12, s
        # 50 um x 10 um steps; next to the flat's lateral edge the total rises like its depth
        assert r == pytest.approx(brute, abs=2e-6), s
        # the round wheel beside the flat, where the profiles' gap is d0, bounds it
        assert r <= flat.depth + 1e-12


def test_far_from_the_flat_is_the_round_wheel_on_the_profiles():
    pair = _s1002_pair()
    on = pair.with_flat(FLATS["fresh, scaled"])
    far = T.flat_contact(on, 0.2, 100e3, grid=(64, 64))
    sol, (dx, dy), _ = pair.contact(100e3, grid=(100, 100))
    assert far.approach == pytest.approx(sol.approach, rel=3e-3)
    assert far.contact_area == pytest.approx(sol.contact_area, rel=2e-2)
    # and not the crowned rail's: the profiles change the contact by several per cent
    crowned = T.flat_contact(FLATS["fresh, scaled"], 0.2, 100e3, grid=(64, 64))
    assert abs(far.approach / crowned.approach - 1.0) > 0.05


def test_the_flat_on_profiles_pickles_and_names_its_profiles():
    on = _s1002_pair().with_flat(FLATS["fresh, uniform"])
    back = pickle.loads(pickle.dumps(on))
    assert back == on and back.params() == on.params()
    p = on.params()["profiles"]
    assert p["wheel"] == "S1002" and p["rail"] == "60E1" and len(p["gap_digest"]) == 16
    np.testing.assert_array_equal(back.irregularity([0.0, 0.01]), on.irregularity([0.0, 0.01]))


def test_bad_inputs_are_named():
    with pytest.raises(ValueError, match="wheel_radius"):
        P.ProfilePair(P.s1002(), P.rail_60e1(), wheel_radius=0.5).with_flat(FLATS["fresh, uniform"])
    with pytest.raises(ValueError, match="invalid profiles"):
        P.FlatOnProfiles(FLATS["fresh, uniform"], object())
    with pytest.raises(ValueError, match="g\\[1\\]"):
        FLATS["fresh, uniform"]._core.on_profiles(-1e-3, 1e-4, np.array([0, -1e-9, 0, 0.0]), 0.3)
    # a contact that would leave the profiles' range is refused, not clipped
    narrow = P.ProfilePair(
        P.cylinder(0.035), P.crowned_rail(0.3, half_width=0.004), inclination=None, wheel_radius=R
    ).with_flat(FLATS["fresh, uniform"])
    with pytest.raises(ValueError, match="profiles' range"):
        T.flat_contact(narrow, 0.2, 100e3, grid=(24, 24))


@pytest.mark.slow
def test_table_and_in_loop_kalker_agree_on_the_profiles():
    pair = _s1002_pair()
    flat = G.FreshFlat(depth=0.9e-3, wheel_radius=R)
    on = pair.with_flat(flat)
    track = Track.case_a()
    # 1 mm between positions at 32 x 32: the table's fit and the in-loop solves differ by 1.9 %
    # here, 2.9 % for the same flat on the crowned rail (the table's resolution)
    table = T.contact_table(
        on, np.linspace(-0.04, 0.04, 81), np.geomspace(5e3, 500e3, 12), grid=(32, 32)
    )
    kw = dict(speed_kmh=50.0)
    tab = simulate(track, None, on, contact=TableContact(table=table), **kw)
    kal = simulate(track, None, on, contact=KalkerContact(grid=(24, 24)), **kw)
    crowned = simulate(track, None, flat, contact=KalkerContact(grid=(24, 24)), **kw)
    assert tab.peak_force == pytest.approx(kal.peak_force, rel=0.03)
    # the static load rests on the round wheel's law on the profiles in both
    assert tab.static_force[0] == pytest.approx(kal.static_force[0], rel=1e-9)
    assert abs(kal.peak_force / crowned.peak_force - 1.0) > 0.01


def test_the_command_line_takes_profiles_for_tables(tmp_path, capsys):
    out = tmp_path / "t.npz"
    argv = [
        "table", "--flat", "fresh", "--flat-depth", "0.9mm", "--wheel-radius", "460mm",
        "--wheel-profile", "s1002", "--rail-profile", "60e1", "--positions=-20,0,20",
        "--forces", "20,100", "--grid", "24x24", "--out", str(out),
    ]  # fmt: skip
    assert main(argv) == 0
    assert "profiles S1002 on 60E1" in capsys.readouterr().out
    t = T.ContactTable.load(out)
    assert t.flat_params["profiles"]["rail"] == "60E1"
    on = _s1002_pair().with_flat(G.FreshFlat(depth=0.9e-3, wheel_radius=R))
    direct = T.contact_table(on, [-0.02, 0.0, 0.02], [20e3, 100e3], grid=(24, 24), tol=1e-8)
    np.testing.assert_allclose(t.approach, direct.approach, rtol=1e-12)
    one = [a for a in argv if a not in ("--rail-profile", "60e1")]
    assert main(one) == 2
    err = capsys.readouterr().err
    assert "give both" in err and "Traceback" not in err


@given(
    shift=st.floats(-0.004, 0.004),
    inclination=st.sampled_from([None, "1:40", "1:20"]),
    depth=st.floats(0.1e-3, 1.5e-3),
    lateral=st.sampled_from([False, True, "ground"]),
    kind=st.sampled_from(["fresh", "cosine"]),
    s=st.floats(-0.04, 0.04),
)
def test_any_flat_on_s1002_60e1_has_a_gap_with_zero_minimum(
    shift, inclination, depth, lateral, kind, s
):
    # Whatever the wheel's position and the flat: h >= 0, min h = 0 at the first contact point,
    # 0 <= r(s) <= the flat's depth (the round wheel beside it), and an increasing approach with
    # the force; an error, if any, is a ValueError naming the profiles' range.
    pair = P.ProfilePair(P.s1002(), P.rail_60e1(), inclination, lateral_shift=shift, wheel_radius=R)
    # the flat on the wheel's radius where it rolls (the shift can move the contact 14 mm up
    # the flange root)
    r0 = pair.rolling_radius
    flat = (
        G.FreshFlat(depth=depth, wheel_radius=r0, lateral=lateral)
        if kind == "fresh"
        else G.CosineFlat(depth=depth, length=0.06, wheel_radius=r0, lateral=lateral)
    )
    on = pair.with_flat(flat)
    r, x0, y0 = on.first_contact(s)
    assert 0.0 <= r <= flat.depth * (1 + 1e-12)
    assert float(on.irregularity(s)) == r
    window = (x0 - 0.004, x0 + 0.004, y0 - 0.004, y0 + 0.004)
    h = on.gap(s, 33, 33, window=window)[0]
    # the window's centre element sits on the first contact point: its gap is 0 up to round-off
    assert h.min() >= 0.0 and h[16, 16] <= 1e-12
    try:
        a = T.flat_contact(on, s, 50e3, grid=(24, 24))
        b = T.flat_contact(on, s, 150e3, grid=(24, 24))
    except ValueError as e:
        assert "profiles' range" in str(e)
        return
    assert 0.0 < a.approach < b.approach


def test_profiles_narrower_than_the_flat_are_searched_to_their_ends():
    # A rail head only 30 mm wide: its gap at the ends (0.375 mm) stays below the flat's depth,
    # so the flat's lateral reach is unbounded on these profiles; the sections are searched
    # across their whole range (the centre section alone would give 1.094 mm at s = 0).
    flat = FLATS["long rounded, scaled"]
    pair = P.ProfilePair(
        P.cylinder(0.035), P.crowned_rail(0.3, half_width=0.015), inclination=None, wheel_radius=R
    )
    on = pair.with_flat(flat)
    assert math.isinf(on.lateral_half_width)
    lo, hi = pair.y_range
    x = np.linspace(-0.06, 0.06, 2401)
    y = np.linspace(0.98 * lo, 0.98 * hi, 2001)
    for s in (0.0, 0.015, 0.03):
        brute = _brute_irregularity(on, pair, x, y, s)
        assert float(on.irregularity(s)) == pytest.approx(brute, abs=1e-9), s


def test_hertz_on_profiles_takes_their_local_constant():
    pair = _s1002_pair()
    on = pair.with_flat(FLATS["fresh, uniform"])
    kw = dict(speed_kmh=50.0)
    run = simulate(Track.case_a(), None, on, **kw)
    given = simulate(Track.case_a(), None, on, contact=HertzContact(k_hertz=pair.k_hertz()), **kw)
    crowned = simulate(Track.case_a(), None, FLATS["fresh, uniform"], **kw)
    assert run.peak_force == given.peak_force
    assert run.peak_force != crowned.peak_force
    # The result names the contact point and the local geometry its Hertz constant takes.
    st = run.settings
    assert st["k_hertz"] == pair.k_hertz()
    assert st["profile_contact_y"] == pair.contact_y
    assert st["profile_rolling_radius"] == pair.rolling_radius
    assert st["profile_contact_angle"] == pair.contact_angle
    assert (st["profile_R_x"], st["profile_R_y"]) == pair.equivalent_radii
    assert st["profiles"] == repr(pair) and "S1002" in st["profiles"]
    assert "profile_R_y" not in crowned.settings
    attrs = run.to_xarray().attrs
    assert attrs["profile_R_y"] == pair.equivalent_radii[1]


def test_the_command_line_places_the_wheelset_laterally(tmp_path, capsys):
    argv = [
        "simulate", "--flat", "fresh", "--flat-depth", "0.9mm", "--wheel-radius", "460mm",
        "--speed", "50", "--wheel-profile", "s1002", "--rail-profile", "60e1",
    ]  # fmt: skip
    pair = P.ProfilePair(
        P.s1002(), P.rail_60e1(), inclination="1:40", lateral_shift=-0.002, wheel_radius=R
    )
    assert pair.contact_y != _s1002_pair().contact_y
    assert main([*argv, "--lateral-shift", "-2"]) == 0
    out = capsys.readouterr().out
    assert f"contact at y = {pair.contact_y * 1e3:.2f} mm" in out
    on = pair.with_flat(G.FreshFlat(depth=0.9e-3, wheel_radius=R))
    api = simulate(Track(), None, on, speed_kmh=50.0)
    assert f"peak contact force {api.peak_force / 1e3:.1f} kN" in out
    # In other units, and refused without the profiles it places the wheel on.
    assert main([*argv, "--lateral-shift=-0.2cm"]) == 0
    assert f"contact at y = {pair.contact_y * 1e3:.2f} mm" in capsys.readouterr().out
    for command in (
        ["simulate", "--speed", "50"],
        ["table", "--positions", "0", "--forces", "100", "--out", str(tmp_path / "t.npz")],
        ["sweep", "--speeds", "50", "--out", str(tmp_path / "s.csv")],
    ):
        for option in (["--lateral-shift", "3"], ["--rail-inclination", "1:20"]):
            assert main([*command, *option]) == 2
            err = capsys.readouterr().err
            assert f"invalid {option[0]}: it places the wheel on the rail profiles" in err
            assert len(err.strip().splitlines()) == 1
    assert not list(tmp_path.iterdir())


def test_the_command_line_round_wheel_and_both_wheels(tmp_path, capsys):
    base = ["simulate", "--speed", "50", "--flat", "none"]
    assert main(base) == 0
    capsys.readouterr()
    assert main([*base, "--wheel-profile", "s1002", "--rail-profile", "60e1"]) == 0
    assert "profiles S1002 on 60E1" in capsys.readouterr().out
    # the two ways of naming the flat wheel exclude each other
    with pytest.raises(SystemExit) as stop:
        main(["simulate", "--speed", "50", "--flat-both", "--flat-wheel", "left"])
    assert stop.value.code == 2 and "not allowed with" in capsys.readouterr().err


def test_a_sweep_on_the_command_line_takes_the_profiles(tmp_path, capsys):
    out = tmp_path / "peaks.csv"
    argv = ["sweep", "--speeds", "40,60", "--contact", "hertz", "--out", str(out)]
    assert main(argv) == 0
    crowned = out.read_text()
    assert main([*argv, "--wheel-profile", "s1002", "--rail-profile", "60e1"]) == 0
    assert "profiles S1002 on 60E1" in capsys.readouterr().out
    on = out.read_text()
    assert on.count("\n") == crowned.count("\n") == 3 and on != crowned
