"""A whole wheel in a TOML file (``wheelflat_rs.wheel_file``) and on the command line
(``wheelflat simulate --wheel FILE --revolutions N``)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs.cli import main
from wheelflat_rs.dynamics import Output, Track, simulate
from wheelflat_rs.wheel_file import read_wheel, wheel_from_toml_string, write_wheel
from wheelflat_rs.wheel_scan import write_slices

R, RR = 0.46, 0.28
R_DEFAULT = 0.5  # the wheel radius of a WheelSurface by default


def _scan() -> wf.SampledSurface:
    """A smooth measured-like defect: a cosine flat sampled on a grid."""
    flat = wf.CosineFlat(4e-4, 0.05, wheel_radius=R, rail_radius=RR)
    return wf.SampledSurface.from_flat(
        flat, np.linspace(-0.03, 0.03, 61), np.linspace(-0.02, 0.02, 9)
    )


def _roundness() -> wf.MeasuredRoundness:
    th = np.linspace(0.0, 2 * np.pi, 36, endpoint=False)
    return wf.MeasuredRoundness(th, 3e-5 * np.cos(2 * th) + 1e-5 * np.sin(5 * th + 0.3))


def _wheel() -> wf.WheelSurface:
    xi = np.array([-0.01, -0.004, 0.0, 0.005, 0.012])
    z = R - np.sqrt(R**2 - xi**2) + np.array([0.0, 1e-4, 1.5e-4, 0.6e-4, 0.0])
    return wf.WheelSurface(
        R,
        RR,
        defects=[
            (wf.FreshFlat(0.04, wheel_radius=R, rail_radius=RR), 0.3),
            (wf.RoundedFlat(6e-4, wheel_radius=R, rail_radius=RR, lateral="ground"), 1.7),
            (wf.IntermediateFlat(5e-4, 0.07, wheel_radius=R, rail_radius=RR, lateral=False), 2.6),
            (wf.CosineFlat(3e-4, 0.06, wheel_radius=R, rail_radius=RR), 3.9),
            (wf.SampledPerimeter(xi, z, R, RR, lateral="ground"), 4.4),
            (_scan(), 5.5),
        ],
        out_of_round=[wf.Polygon(7, 4e-5, 0.25), wf.Polygon(1, 2e-5), _roundness()],
    )


def test_a_written_wheel_reads_back_the_same(tmp_path):
    wheel = _wheel()
    files = write_wheel(wheel, tmp_path / "w.toml")
    assert files[-1] == tmp_path / "w.toml"
    assert (tmp_path / "w_defect5.slcw").exists()
    back = read_wheel(tmp_path / "w.toml")
    assert back.wheel_radius == R and back.rail_radius == RR
    assert back.out_of_round == wheel.out_of_round
    assert len(back.defects) == len(wheel.defects)
    for (f0, a0), (f1, a1) in zip(wheel.defects, back.defects, strict=True):
        assert type(f1) is type(f0)
        assert a1 == pytest.approx(a0, abs=1e-15)
        p0, p1 = f0.params(), f1.params()
        if isinstance(f0, wf.SampledSurface):
            # the slices' text files: mm to 12 decimals
            np.testing.assert_allclose(p1["xi"], p0["xi"], atol=1e-12)
            np.testing.assert_allclose(p1["eta"], p0["eta"], atol=1e-12)
            np.testing.assert_allclose(p1["removal"], p0["removal"], atol=1e-9)
        else:
            assert p1 == p0
    s = np.linspace(-0.5, 3.0, 4001)
    np.testing.assert_allclose(back.irregularity(s), wheel.irregularity(s), atol=1e-9)


def test_the_documented_layout_builds_the_wheel_it_describes(tmp_path):
    write_slices(_scan(), tmp_path / "scan.slcw", theta_centre=4.0)
    th = np.linspace(0.0, 360.0, 24, endpoint=False)
    dev_um = 25.0 * np.cos(np.radians(3 * th))
    rows = "\n".join(f"{a:.6f}, {d:.9f}" for a, d in zip(th, dev_um, strict=True))
    (tmp_path / "round.csv").write_text(f"# a roundness trace\nangle_deg, dev_um\n{rows}\n")
    text = f"""
wheel_radius = {R}
rail_radius = {RR}

[[defect]]
type = "rounded"
depth = 0.0009
length = 0.08
angle = 2.0

[[defect]]
type = "slices"
file = "scan.slcw"

[[polygon]]
order = 10
amplitude = 5e-5

[[roundness]]
file = "round.csv"
angle_unit = "deg"
deviation_unit = "um"
"""
    (tmp_path / "w.toml").write_text(text)
    wheel = read_wheel(tmp_path / "w.toml")
    (f0, a0), (f1, a1) = wheel.defects
    assert f0 == wf.RoundedFlat(9e-4, 0.08, wheel_radius=R, rail_radius=RR)
    assert a0 == 2.0
    # the slices' own angles place the scan: its deepest slice at 4 rad
    assert a1 == pytest.approx(4.0, abs=1e-12)
    np.testing.assert_allclose(f1.removal, _scan().removal, atol=1e-9)
    polygon, roundness = wheel.out_of_round
    assert polygon == wf.Polygon(10, 5e-5)
    # degrees and micrometres, as the file says
    np.testing.assert_allclose(roundness.angles, np.radians(th), rtol=1e-9)
    np.testing.assert_allclose(roundness.radius_deviation, dev_um * 1e-6, rtol=1e-9, atol=1e-15)
    assert wheel.out_of_round_peak_to_peak > 2 * 5e-5


@pytest.mark.parametrize(
    "text, match",
    [
        (
            "wheel_radius = 0.5\n[[defect]]\ntype = 'fresh'\nlength = 0.05\n",
            r"defect\[0\]: missing 'angle'",
        ),
        ("[[defect]]\ntype = 'square'\nangle = 1\n", r"defect\[0\]\.type: got 'square'"),
        ("[[defect]]\ntype = 'cosine'\ndepth = 1e-4\nangle = 1\n", r"missing 'length'"),
        ("[[defect]]\ntype = 'rounded'\nangle = 1\n", r"missing 'depth'"),
        ("[[defect]]\ntype = 'fresh'\nlength = 0.05\nangel = 1\n", r"unknown key 'angel'"),
        (
            "[[defect]]\ntype = 'fresh'\nlength = 'long'\nangle = 1\n",
            r"defect\[0\]\.length: got 'long'",
        ),
        (
            "[[defect]]\ntype = 'fresh'\nlength = 0.05\nangle = 1\nlateral = 'sideways'\n",
            r"^w.toml: defect\[0\].lateral: got 'sideways'",
        ),
        ("[[defect]]\ntype = 'fresh'\nlength = 5.0\nangle = 1\n", r"defect\[0\]: invalid"),
        (
            "[[defect]]\ntype = 'slices'\nfile = 'none.slcw'\n",
            r"defect\[0\]\.file: .*none\.slcw' does not exist",
        ),
        (
            "[[defect]]\ntype = 'perimeter'\nxi = [0, 1]\nz = 'flat'\nangle = 0\n",
            r"defect\[0\]\.z: got 'flat'",
        ),
        ("[[polygon]]\norder = 3\n", r"polygon\[0\]: missing 'amplitude'"),
        ("[[polygon]]\norder = 3\namplitude = 0.1\n", r"polygon\[0\]: invalid amplitude"),
        ("[[polygon]]\norder = 0\namplitude = 1e-4\n", r"polygon\[0\]: invalid order"),
        ("[[roundness]]\nangles = [0, 1, 2, 3]\n", r"roundness\[0\]\.radius_deviation: got None"),
        (
            "[[roundness]]\nangles = [0, 1, 2]\nradius_deviation = [0, 1e-5, 0]\n",
            r"roundness\[0\]: invalid angles",
        ),
        ("[[roundness]]\nfile = 'r.csv'\nangles = [0, 1]\n", r"either file or angles"),
        (
            "[[roundness]]\nangles = [0, 1, 2, 3]\nradius_deviation = [0, 0, 0, 0]\n"
            "angle_unit = 'grad'\n",
            r"^w.toml: roundness\[0\].angle_unit: got 'grad'",
        ),
        ("wheel_radius = 0.5\n", r"the wheel is round"),
        (
            "wheel_radius = -0.5\n[[polygon]]\norder = 3\namplitude = 1e-4\n",
            r"invalid wheel_radius",
        ),
        ("colour = 'red'\n", r"unknown key 'colour'"),
        ("wheel_radius = \n", r"not valid TOML"),
        ("defect = 3\n", r"defect: expected \[\[defect\]\] tables"),
    ],
)
def test_bad_wheel_files_name_the_file_and_the_entry(text, match):
    with pytest.raises(ValueError, match=match) as info:
        wheel_from_toml_string(text, source="w.toml")
    assert str(info.value).startswith("w.toml: ")


def test_a_bad_roundness_row_is_named_by_its_line(tmp_path):
    (tmp_path / "r.csv").write_text("angle dev\n0 0\n1 1e-5\n2 oops\n3 0\n")
    (tmp_path / "w.toml").write_text("[[roundness]]\nfile = 'r.csv'\n")
    with pytest.raises(ValueError, match=r"roundness\[0\]\.file: r\.csv line 4: got '2 oops'"):
        read_wheel(tmp_path / "w.toml")


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_simulate_rolls_the_wheel_file_as_the_api_does(capsys, tmp_path):
    wheel = wf.WheelSurface(
        defects=[(wf.FreshFlat(0.05), 2.0), (wf.CosineFlat(4e-4, 0.06), 4.5)],
        out_of_round=wf.Polygon(10, 5e-5),
    )
    write_wheel(wheel, tmp_path / "w.toml")
    csv = tmp_path / "h.csv"
    rc, out, err = run(
        capsys, "simulate", "--wheel", str(tmp_path / "w.toml"), "--revolutions", "2",
        "--speed", "80", "--out", str(csv), "--plot", str(tmp_path / "h.png"),
    )  # fmt: skip
    assert rc == 0, err
    api = simulate(Track.case_a(), None, wheel, speed_kmh=80, output=Output(revolutions=2))
    assert api.settings["revolutions"] == 2
    peak = float(out.split("peak contact force ")[1].split(" kN")[0])
    assert peak == pytest.approx(api.peak_force / 1e3, abs=0.05)
    data = np.genfromtxt(csv, delimiter=",", names=True)
    np.testing.assert_allclose(data["force_flat_wheel_kN"], api.contact_force[0] / 1e3, rtol=1e-12)
    # where the peak fell: the wheel angle at the contact, and the defect nearest it
    k = int(np.argmax(api.contact_force[0]))
    angle = math.fmod(api.flat_position[k] / wheel.wheel_radius, 2 * math.pi) % (2 * math.pi)
    assert f"wheel angle {angle:.4f} rad" in out
    near = 0 if abs(math.remainder(angle - 2.0, 2 * math.pi)) < 0.1 else 1
    assert f"from defect {near} (" in out
    assert (tmp_path / "h.png").stat().st_size > 1000


def test_simulate_puts_the_wheel_on_both_wheels(capsys, tmp_path):
    wheel = wf.WheelSurface(defects=[(wf.FreshFlat(0.05), 1.0)])
    write_wheel(wheel, tmp_path / "w.toml")
    rc, out, err = run(capsys, "simulate", "--wheel", str(tmp_path / "w.toml"), "--speed", "60",
                       "--flat-both", "--out", str(tmp_path / "h.csv"))  # fmt: skip
    assert rc == 0, err
    api = simulate(Track.case_a(), None, wheel, speed_kmh=60, flat_wheel="both")
    peak = float(out.split("peak contact force ")[1].split(" kN")[0])
    assert peak == pytest.approx(api.peak_force / 1e3, abs=0.05)
    data = np.genfromtxt(tmp_path / "h.csv", delimiter=",", names=True)
    np.testing.assert_allclose(data["force_right_kN"], data["force_left_kN"], rtol=1e-6)


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--revolutions", "0"], r"--revolutions: got '0', expected a whole number from 1 to 20"),
        (["--revolutions", "2.5"], r"--revolutions: got '2.5'"),
        (["--revolutions", "21"], r"--revolutions: got '21'"),
        (["--flat", "rounded"], r"--flat with --wheel"),
        (["--flat-depth", "0.5"], r"--flat-depth with --wheel"),
        (["--wheel-radius", "460"], r"--wheel-radius with --wheel"),
        (["--rail-radius=150"], r"--rail-radius with --wheel"),
        (["--contact", "table", "--table", "t.npz"], r"--table with --wheel: each defect"),
        (["--wheel-profile", "s1002", "--rail-profile", "60e1"], r"--wheel-profile with --wheel"),
    ],
)
def test_simulate_refuses_what_a_wheel_file_cannot_take(extra, match, capsys, tmp_path):
    write_wheel(wf.WheelSurface(out_of_round=wf.Polygon(3, 1e-4)), tmp_path / "w.toml")
    rc, _, err = run(
        capsys, "simulate", "--wheel", str(tmp_path / "w.toml"), "--speed", "50", *extra
    )
    assert rc == 2
    assert len(err.strip().splitlines()) == 1
    assert re.search(match, err), err


def test_simulate_names_a_bad_wheel_file_in_one_line(capsys, tmp_path):
    (tmp_path / "w.toml").write_text("[[defect]]\ntype = 'fresh'\nlength = 0.05\n")
    rc, _, err = run(capsys, "simulate", "--wheel", str(tmp_path / "w.toml"), "--speed", "50")
    assert rc == 2
    assert "invalid --wheel: " in err and "defect[0]: missing 'angle'" in err
    rc, _, err = run(capsys, "simulate", "--wheel", str(tmp_path / "none.toml"), "--speed", "50")
    assert rc == 2 and "invalid --wheel" in err and "none.toml" in err
    rc, _, err = run(capsys, "simulate", "--revolutions", "2", "--speed", "50")
    assert rc == 2 and "--revolutions: it counts the turns of a whole wheel" in err


def test_the_example_wheel_file_is_the_readmes_wheel(capsys, tmp_path):
    rc, out, err = run(capsys, "params", "wheel")
    assert rc == 0 and err == ""
    (tmp_path / "wheel.toml").write_text(out)
    readme = wf.WheelSurface(
        defects=[(wf.FreshFlat(0.05), 0.0), (wf.CosineFlat(4e-4, 0.06), np.pi)],
        out_of_round=[wf.Polygon(order=3, amplitude=2e-4), wf.Polygon(order=18, amplitude=5e-5)],
    )
    assert read_wheel(tmp_path / "wheel.toml") == readme


def test_simulate_rolls_the_wheel_file_with_kalker(capsys, tmp_path):
    wheel = wf.WheelSurface(defects=[(wf.FreshFlat(0.05), 1.0)], out_of_round=wf.Polygon(4, 5e-5))
    write_wheel(wheel, tmp_path / "w.toml")
    rc, out, err = run(capsys, "simulate", "--wheel", str(tmp_path / "w.toml"), "--speed", "70",
                       "--contact", "kalker")  # fmt: skip
    assert rc == 0, err
    api = simulate(Track.case_a(), None, wheel, speed_kmh=70, contact="kalker")
    hertz = simulate(Track.case_a(), None, wheel, speed_kmh=70)
    peak = float(out.split("peak contact force ")[1].split(" kN")[0])
    assert peak == pytest.approx(api.peak_force / 1e3, abs=0.05)
    assert abs(peak - hertz.peak_force / 1e3) > 5.0


def test_simulate_rolls_the_wheel_file_with_a_table_per_defect(capsys, tmp_path):
    from wheelflat_rs.dynamics import TableContact
    from wheelflat_rs.tables import ContactTable

    wheel = wf.WheelSurface(defects=[(wf.FreshFlat(0.05), 1.0), (wf.CosineFlat(4e-4, 0.06), 4.0)])
    write_wheel(wheel, tmp_path / "w.toml")
    cache = tmp_path / "cache"
    cache.mkdir()
    rc, out, err = run(capsys, "simulate", "--wheel", str(tmp_path / "w.toml"), "--speed", "70",
                       "--contact", "table", "--cache-dir", str(cache))  # fmt: skip
    assert rc == 0, err
    assert err.count("computing the contact table") == 2
    # The two tables kept, the fresh flat's and the cosine flat's, in the wheel's order.
    tables = [ContactTable.load(next(cache.glob(f"{k}-*.npz"))) for k in ("fresh", "cosine")]
    api = simulate(Track.case_a(), None, wheel, speed_kmh=70, contact=TableContact(tables))
    peak = float(out.split("peak contact force ")[1].split(" kN")[0])
    assert peak == pytest.approx(api.peak_force / 1e3, abs=0.05)
    hertz = simulate(Track.case_a(), None, wheel, speed_kmh=70)
    assert abs(peak - hertz.peak_force / 1e3) > 5.0
    # A second run finds both tables.
    rc, out2, err = run(capsys, "simulate", "--wheel", str(tmp_path / "w.toml"), "--speed", "70",
                        "--contact", "table", "--cache-dir", str(cache))  # fmt: skip
    assert rc == 0 and "computing" not in err and out2 == out


def test_a_slices_defect_keeps_its_material_at_the_slices_wheel_angles(tmp_path):
    # An asymmetric scan: material removed only on the slices after its centre angle.
    theta = 4.0 + np.linspace(-0.05, 0.05, 41)
    y = np.linspace(-0.02, 0.02, 9)
    bump = np.clip(theta - 4.0, 0.0, None) * 2e-3  # up to 0.1 mm, at larger angles only
    offsets = -np.outer(bump, 1.0 - (y / 0.04) ** 2)
    from wheelflat_rs.wheel_scan import write_slice_arrays

    write_slice_arrays(tmp_path / "scan.slcw", theta, y, offsets)
    (tmp_path / "w.toml").write_text(
        f"wheel_radius = {R}\nrail_radius = {RR}\n[[defect]]\ntype = 'slices'\n"
        "file = 'scan.slcw'\ntheta_centre = 4.0\n"
    )
    wheel = read_wheel(tmp_path / "w.toml")
    assert wheel.defects[0][1] == 4.0
    # The wheel's removal on the contact line at each slice's angle is that slice's.
    got = wheel.removal(theta, 0.0)
    np.testing.assert_allclose(got, bump, atol=1e-9)
    assert got[-1] > 9e-5 and got[0] == 0.0
    # Written and read again: the same slices, at the same angles.
    write_wheel(wheel, tmp_path / "again.toml")
    back = read_wheel(tmp_path / "again.toml")
    np.testing.assert_allclose(back.removal(theta, 0.0), bump, atol=1e-9)


def test_a_flat_on_real_profiles_is_not_written_to_a_wheel_file(tmp_path):
    from wheelflat_rs import profiles as P

    pair = P.ProfilePair(P.s1002(), P.rail_60e1(), inclination="1:40", wheel_radius=0.5)
    wheel = wf.WheelSurface(defects=[(pair.with_flat(wf.FreshFlat(0.05)), 1.0)])
    with pytest.raises(ValueError, match=r"defects\[0\] is a flat on real profiles"):
        write_wheel(wheel, tmp_path / "w.toml")
    assert not (tmp_path / "w.toml").exists()


def test_sweep_rolls_the_wheel_file_at_each_speed(capsys, tmp_path):
    wheel = wf.WheelSurface(defects=[(wf.FreshFlat(0.05), 1.0)], out_of_round=wf.Polygon(6, 4e-5))
    write_wheel(wheel, tmp_path / "w.toml")
    out = tmp_path / "s.csv"
    rc, stdout, err = run(capsys, "sweep", "--wheel", str(tmp_path / "w.toml"), "--revolutions",
                          "2", "--speeds", "50,90", "--out", str(out), "--jobs", "1")  # fmt: skip
    assert rc == 0, err
    rows = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    for row in rows:
        api = simulate(
            Track.case_a(), None, wheel, speed_kmh=float(row["speed_kmh"]),
            output=Output(revolutions=2),
        )  # fmt: skip
        assert row["peak_force_kN"] == pytest.approx(api.peak_force / 1e3, rel=1e-12)
    rc, _, err = run(capsys, "sweep", "--revolutions", "2", "--speeds", "50")
    assert rc == 2 and "--revolutions: it counts the turns of a whole wheel" in err


def test_the_peak_line_names_the_defect_loss_of_contact_and_turns(capsys, tmp_path):
    # Two fresh flats at 80 km/h, one just short of a full turn: the wheel loses contact.
    wheel = wf.WheelSurface(defects=[(wf.FreshFlat(0.06), 6.2), (wf.FreshFlat(0.04), 3.0)])
    write_wheel(wheel, tmp_path / "w.toml")
    rc, out, err = run(capsys, "simulate", "--wheel", str(tmp_path / "w.toml"), "--speed", "80",
                       "--revolutions", "1")  # fmt: skip
    assert rc == 0, err
    api = simulate(Track.case_a(), None, wheel, speed_kmh=80)
    k = int(np.argmax(api.contact_force[0]))
    angle = float(np.mod(api.flat_position[k] / R_DEFAULT, 2 * np.pi))
    gaps = [abs(math.remainder(angle - a, 2 * np.pi)) for _, a in wheel.defects]
    j = int(np.argmin(gaps))
    assert (
        f"{gaps[j] * 1e3:.1f} mrad from defect {j} (fresh at {wheel.defects[j][1]:.4g} rad)" in out
    )
    spans = [b - a for w, a, b in api.lost_contact if w == 0]
    assert spans, "the run loses contact"
    n = len(spans)
    assert (
        f"loss of contact: {sum(spans) * 1e3:.2f} ms in {n} interval{'s' if n > 1 else ''}" in out
    )
    assert sum(spans) == pytest.approx(api.lost_contact_duration)
    least = float(api.contact_force[0].min()) / 1e3
    assert f"least {least:.1f} kN" in out
    # A wheel without defects names none.
    write_wheel(wf.WheelSurface(out_of_round=wf.Polygon(3, 1e-4)), tmp_path / "round.toml")
    rc, out, err = run(capsys, "simulate", "--wheel", str(tmp_path / "round.toml"), "--speed", "50")
    assert rc == 0 and "defect" not in out and "None" not in out and "loss of contact: none" in out


def test_the_wheel_options_are_named_in_the_help_and_titles(capsys):
    import argparse

    from wheelflat_rs._cli_wheel import wheel_name

    for cmd in ("simulate", "sweep"):
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "--wheel FILE.toml" in text and "--revolutions N" in text
        assert "1 to 20 (default 1)" in text
    one = argparse.Namespace(wheel="/x/w.toml", revolutions=None)
    assert wheel_name(one) == "whole wheel w.toml, 1 turn"
    assert wheel_name(argparse.Namespace(wheel="w.toml", revolutions="3")) == (
        "whole wheel w.toml, 3 turns"
    )


@pytest.mark.parametrize(
    "text, match",
    [
        (
            "type = 'perimeter'\nxi = [0, 1]\nz = [0, 1]\nlateral = 'scaled'\nangle = 0\n",
            r"^w.toml: defect\[1\].lateral: got 'scaled', expected one of 'uniform', 'ground'",
        ),
        (
            "type = 'perimeter'\nxi = [0, true]\nz = [0, 1]\nangle = 0\n",
            r"^w.toml: defect\[1\].xi: got \[0, True\], expected a list of numbers",
        ),
        (
            "type = 'perimeter'\nxi = 'a'\nz = [0, 1]\nangle = 0\n",
            r"^w.toml: defect\[1\].xi: got 'a'",
        ),
        ("type = 'slices'\nfile = ''\n", r"^w.toml: defect\[1\]: got file = '', expected a file"),
        ("type = 'slices'\nfile = 3\n", r"^w.toml: defect\[1\]: got file = 3, expected a file"),
        (
            "type = 'slices'\nfile = 'scan.slcw'\nz_positive = 'up'\n",
            r"^w.toml: defect\[1\].z_positive: got 'up'",
        ),
        (
            "type = 'slices'\nfile = 'scan.slcw'\ny_contact = 'mid'\n",
            r"^w.toml: defect\[1\].y_contact: got 'mid', expected a number",
        ),
        ("type = 'cosine'\ndepth = 1e-4\nangle = 1\n", r"^w.toml: defect\[1\]: missing 'length'"),
        ("type = 'rounded'\nangle = 1\n", r"^w.toml: defect\[1\]: missing 'depth'"),
        (
            "type = 'fresh'\nlength = 0.05\nangle = 1\nfile = 'x'\n",
            r"^w.toml: defect\[1\]: unknown key 'file'",
        ),
        (
            "type = 'fresh'\nlength = 0.05\nangle = 'north'\n",
            r"^w.toml: defect\[1\].angle: got 'north', expected a number",
        ),
    ],
)
def test_every_entry_error_names_its_entry(text, match, tmp_path):
    write_slices(_scan(), tmp_path / "scan.slcw")
    first = "[[defect]]\ntype = 'fresh'\nlength = 0.05\nangle = 3\n\n[[defect]]\n"
    with pytest.raises(ValueError, match=match):
        wheel_from_toml_string(first + text, source="w.toml", base=tmp_path)


@pytest.mark.parametrize(
    "text, match",
    [
        (
            "deviation_unit = 'inch'\nangles = [0, 1, 2, 3]\nradius_deviation = [0, 1, 0, 1]\n",
            r"^w.toml: roundness\[1\].deviation_unit: got 'inch'",
        ),
        ("file = 'r.csv'\nangles = [0, 1]\n", r"^w.toml: roundness\[1\]: give either file"),
        ("file = 'none.csv'\n", r"^w.toml: roundness\[1\].file: .*none.csv' does not exist"),
        ("file = 'empty.csv'\n", r"^w.toml: roundness\[1\].file: empty.csv holds no rows"),
        (
            "angles = [0, 1, 2, 3]\nradius_deviation = [0, 1e-5, 0, 1e-5]\nkind = 'x'\n",
            r"^w.toml: roundness\[1\]: unknown key 'kind'",
        ),
    ],
)
def test_every_roundness_error_names_its_entry(text, match, tmp_path):
    (tmp_path / "empty.csv").write_text("# nothing measured\nangle, dev\n")
    (tmp_path / "r.csv").write_text("0 0\n1 1e-5\n2 0\n3 1e-5\n")
    first = "[[roundness]]\nangles = [0, 1, 2, 3]\nradius_deviation = [0, 1e-5, 0, 1e-5]\n\n"
    with pytest.raises(ValueError, match=match):
        wheel_from_toml_string(first + "[[roundness]]\n" + text, source="w.toml", base=tmp_path)


def test_roundness_files_take_comments_headers_and_absolute_paths(tmp_path):
    th = np.linspace(0.0, 330.0, 12)
    body = "\n".join(f"{a:g}  {0.5 * np.cos(np.radians(2 * a)):.9f}  # deg, mm" for a in th)
    (tmp_path / "r.txt").write_text(f"# measured\nangle (deg)  deviation (mm)\n{body}\n")
    text = (
        f"[[roundness]]\nfile = '{tmp_path / 'r.txt'}'\nangle_unit = 'deg'\ndeviation_unit = 'mm'\n"
    )
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "w.toml").write_text(text)
    wheel = read_wheel(tmp_path / "sub" / "w.toml")  # the absolute path, not under sub/
    (roundness,) = wheel.out_of_round
    np.testing.assert_allclose(roundness.angles, np.radians(th), rtol=1e-12)
    np.testing.assert_allclose(
        roundness.radius_deviation, 5e-4 * np.cos(np.radians(2 * th)), rtol=1e-8, atol=1e-14
    )
    # A header after the data is a bad row, named by its line.
    (tmp_path / "late.txt").write_text(f"{body}\nangle deviation\n")
    (tmp_path / "w2.toml").write_text("[[roundness]]\nfile = 'late.txt'\n")
    with pytest.raises(ValueError, match=r"w2.toml: roundness\[0\].file: late.txt line 13"):
        read_wheel(tmp_path / "w2.toml")
    # A bad file names the file it is.
    (tmp_path / "bad.toml").write_text("[[polygon]]\norder = 3\n")
    with pytest.raises(ValueError, match=r"^" + str(tmp_path / "bad.toml").replace(".", r"\.")):
        read_wheel(tmp_path / "bad.toml")


def test_the_peak_line_across_the_turns_wrap_and_its_values(capsys, tmp_path):
    # The example wheel at 80 km/h peaks just before a turn's end, beside the flat at 0 rad.
    rc, out, _ = run(capsys, "params", "wheel")
    (tmp_path / "wheel.toml").write_text(out)
    wheel = read_wheel(tmp_path / "wheel.toml")
    rc, out, err = run(capsys, "simulate", "--wheel", str(tmp_path / "wheel.toml"), "--speed",
                       "80", "--revolutions", "2")  # fmt: skip
    assert rc == 0, err
    api = simulate(Track.case_a(), None, wheel, speed_kmh=80, output=Output(revolutions=2))
    k = int(np.argmax(api.contact_force[0]))
    angle = float(np.mod(api.flat_position[k] / R_DEFAULT, 2 * np.pi))
    assert angle > 6.0  # across the wrap from the defect at 0
    gap = abs(math.remainder(angle, 2 * np.pi))
    assert f"wheel angle {angle:.4f} rad at the contact, {gap * 1e3:.1f} mrad from defect 0" in out
    assert f"at t = {api.peak_time * 1e3:.2f} ms from the start of the run" in out
    assert f"(static {api.static_force[0] / 1e3:.1f} kN)" in out
    spans = [b - a for w, a, b in api.lost_contact if w == 0]
    n = len(spans)
    assert f"loss of contact: {sum(spans) * 1e3:.2f} ms in {n} interval" in out
    assert (f"{n} intervals" in out) == (n > 1)
    # Without loss of contact the least force is the run's least.
    rc, out, _ = run(capsys, "simulate", "--wheel", str(tmp_path / "wheel.toml"), "--speed", "30")
    slow = simulate(Track.case_a(), None, wheel, speed_kmh=30)
    assert f"least {slow.contact_force[0].min() / 1e3:.1f} kN" in out
    assert slow.contact_force[0].min() > 10e3
    from argparse import Namespace

    from wheelflat_rs._cli_wheel import wheel_name

    assert wheel_name(Namespace(wheel="w.toml", revolutions="2")).endswith("2 turns")
