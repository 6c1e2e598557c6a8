"""The ``wheelflat`` command line: help, parameters, units, bad input, small runs."""

from __future__ import annotations

import argparse
import csv
import io
import subprocess
import sys
import tomllib
from importlib import resources

import numpy as np
import pytest
from wheelflat_rs import Track
from wheelflat_rs.cli import CliError, build_parser, main, parse_quantity, parse_values

UNIT_WORDS = ("mm", "kN", "km/h", "ms", "m/s", "SI", "Hz", "N)", "(N", "um")


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    raise AssertionError("no sub-commands")


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_every_option_of_every_command_has_help():
    subs = _subparsers(build_parser())
    assert set(subs) == {"reproduce", "table", "simulate", "sweep", "params"}
    for name, p in subs.items():
        for a in p._actions:
            if isinstance(a, argparse._HelpAction):
                continue
            assert a.help and len(a.help) > 10, (name, a.dest)
            # an option taking a physical value names its unit
            if a.metavar in ("MM", "KN", "KMH", "MS"):
                assert any(u in a.help for u in UNIT_WORDS), (name, a.dest, a.help)


@pytest.mark.parametrize("cmd", ["reproduce", "table", "simulate", "sweep", "params"])
def test_help_exits_zero(cmd, capsys):
    with pytest.raises(SystemExit) as e:
        main([cmd, "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "usage: wheelflat " + cmd in out


@pytest.mark.parametrize("which,file", [("case-a", "case_a.toml"), ("case-b", "case_b.toml")])
def test_params_writes_the_builtin_case_file(which, file, capsys, tmp_path):
    rc, out, err = run(capsys, "params", which)
    assert rc == 0 and err == ""
    text = resources.files("wheelflat_rs").joinpath("data", file).read_text("utf-8")
    assert out == text
    tomllib.loads(out)
    # the template round-trips: a track read from it equals the built-in case
    p = tmp_path / "mytrack.toml"
    p.write_text(out)
    builtin = Track.case_a() if which == "case-a" else Track.case_b()
    assert Track.from_toml(p).to_dict() == builtin.to_dict()


def test_a_track_name_with_newlines_quotes_and_backslashes_round_trips(capsys, tmp_path):
    from wheelflat_rs.cli import make_track

    rc, out, _ = run(capsys, "params", "case-a")
    assert rc == 0
    template = tmp_path / "template.toml"
    template.write_text(out)
    track = Track.from_toml(template)
    track.name = 'my "new"\nline\\with\\backslashes\tand a tab'
    track.description = 'two\nlines, a quote " and a backslash \\ at the end\\'
    text = track.to_toml()
    doc = tomllib.loads(text)  # valid TOML
    assert doc["name"] == track.name and doc["description"] == track.description
    p = tmp_path / "mytrack.toml"
    p.write_text(text, encoding="utf-8")
    back = make_track(str(p))  # what --case mytrack.toml reads
    assert back == track


def test_parse_quantity_units():
    assert parse_quantity("50", "speed", "km/h", "--speed") == pytest.approx(50 / 3.6)
    assert parse_quantity("13.9 m/s", "speed", "km/h", "--speed") == pytest.approx(13.9)
    assert parse_quantity("0.05m", "length", "mm", "--x") == pytest.approx(0.05)
    assert parse_quantity("50", "length", "mm", "--x") == pytest.approx(0.05)
    assert parse_quantity("100 kN", "force", "kN", "--f") == pytest.approx(1e5)
    with pytest.raises(CliError, match="not a unit of a speed"):
        parse_quantity("50 mm", "speed", "km/h", "--speed")
    with pytest.raises(CliError, match="expected a number"):
        parse_quantity("fast", "speed", "km/h", "--speed")


def test_parse_values_ranges_and_lists():
    v = parse_values("10:200:5", "speed", "km/h", "--speeds")
    assert len(v) == 39
    assert np.allclose(np.asarray(v) * 3.6, np.arange(10, 201, 5))
    assert parse_values("40,50,70", "force", "kN", "--f") == [40e3, 50e3, 70e3]
    assert parse_values("-60:60:30 mm", "length", "mm", "--p") == pytest.approx(
        [-0.06, -0.03, 0.0, 0.03, 0.06]
    )
    with pytest.raises(CliError, match="START <= STOP"):
        parse_values("10:5:1", "speed", "km/h", "--speeds")
    with pytest.raises(CliError):
        parse_values("1:2", "speed", "km/h", "--speeds")


def _assert_one_line_error(rc, err):
    assert rc != 0
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err and "error:" in lines[0]


@pytest.mark.parametrize(
    "argv,match",
    [
        (["simulate", "--speed", "-5"], "expected a speed > 0"),
        (["simulate", "--speed", "0"], "expected a speed > 0"),
        (["simulate", "--speed", "50 mm"], "not a unit of a speed"),
        (["simulate", "--speed", "50", "--contact", "magic"], "invalid --contact"),
        (["sweep", "--speeds", "-10:50:10"], "expected values > 0"),
        (["sweep", "--speeds", "10,abc"], "invalid --speeds"),
        (["simulate", "--speed", "50", "--flat-length", "-3"], "expected a length > 0"),
        (["simulate", "--speed", "50", "--case", "nope.toml"], "invalid --case"),
        (["simulate", "--speed", "50", "--out", "/nonexistent-dir/x.csv"], "does not exist"),
        (["table", "--out", "t.npz", "--grid", "fifty"], "invalid --grid"),
        (["table", "--out", "t.npz", "--forces", "-10,20"], "expected values > 0"),
        (["reproduce", "--jobs", "0"], "invalid --jobs"),
        (["reproduce", "--speeds", "-5,10"], "expected values > 0"),
        (["simulate"], "required"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_error(argv, match, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        rc = main(argv)
    except SystemExit as e:  # argparse usage errors
        rc = e.code
    err = capsys.readouterr().err
    _assert_one_line_error(rc, err)
    assert match in err


def _case_file(tmp_path, old, new):
    text = resources.files("wheelflat_rs").joinpath("data", "case_a.toml").read_text("utf-8")
    assert old in text
    p = tmp_path / "case.toml"
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize(
    "old,new,match",
    [
        ("n_bays = 40", "n_bayz = 40", "unknown key"),
        ("sleeper_spacing = 0.6", 'sleeper_spacing = "0.6 m"', "plain numbers in SI units"),
        ("[ballast]", "[balast]", "unknown key"),
        ("stiffness = 180e6", "stiffness = -180e6", "expected a finite number > 0"),
    ],
)
def test_bad_case_file_is_one_line_error(old, new, match, capsys, tmp_path):
    p = _case_file(tmp_path, old, new)
    rc, _, err = run(capsys, "simulate", "--case", str(p), "--speed", "50")
    _assert_one_line_error(rc, err)
    assert match in err


def test_reproduce_refuses_unwritable_or_foreign_out(capsys, tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    rc, _, err = run(capsys, "reproduce", "--out", str(f / "out"), "--quiet")
    _assert_one_line_error(rc, err)
    assert "cannot write output" in err
    rc, _, err = run(capsys, "reproduce", "--out", str(f), "--quiet")
    _assert_one_line_error(rc, err)
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("precious")
    rc, _, err = run(capsys, "reproduce", "--out", str(foreign), "--quiet")
    _assert_one_line_error(rc, err)
    assert "not written by" in err
    assert (foreign / "thesis.tex").read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "mine"]


def test_simulate_hertz_writes_history(capsys, tmp_path):
    out = tmp_path / "run.csv"
    png = tmp_path / "run.png"
    rc, stdout, err = run(
        capsys, "simulate", "--speed", "50", "--out", str(out), "--plot", str(png)
    )
    assert rc == 0, err
    assert "peak contact force" in stdout
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert data["time_s"].size > 100
    # the printed peak is the largest force of the written history
    peak = float(stdout.split("peak contact force ")[1].split(" kN")[0])
    assert peak == pytest.approx(data["force_flat_wheel_kN"].max(), abs=0.05)
    # before the flat arrives the wheel carries the static load
    assert data["force_flat_wheel_kN"][0] == pytest.approx(100.0, rel=1e-3)
    assert png.stat().st_size > 1000


def test_sweep_hertz_csv(capsys, tmp_path):
    out = tmp_path / "sweep.csv"
    rc, stdout, err = run(capsys, "sweep", "--speeds", "30,60", "--out", str(out), "--jobs", "2")
    assert rc == 0, err
    rows = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert list(rows["speed_kmh"]) == [30.0, 60.0]
    assert np.all(rows["peak_force"] > 100e3)


def test_console_script_entry_point_no_traceback(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "wheelflat_rs.cli", "simulate", "--speed", "-1"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_sweep_study_file_runs_through_the_study_engine(capsys, tmp_path):
    pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    study = tmp_path / "study.toml"
    study.write_text(
        "[study]\n"
        'name = "cli"\n'
        "[fixed]\n"
        'contact = "hertz"\n'
        'track.preset = "case_a"\n'
        'flat.type = "fresh"\n'
        "flat.length = 0.05\n"
        "[grid]\n"
        "speed_kmh = [30.0, 60.0]\n"
    )
    store = tmp_path / "store"
    table = tmp_path / "rows.csv"
    rc, stdout, err = run(
        capsys, "sweep", "--study", str(study), "--out", str(store), "--csv", str(table)
    )
    assert rc == 0, err
    assert "2 runs" in stdout
    rows = _read_csv(table)
    assert sorted(float(r["speed_kmh"]) for r in rows) == [30.0, 60.0]
    assert any(store.iterdir())
    # the same runs through 'sweep --speeds' give the same peaks
    out = tmp_path / "sweep.csv"
    rc, _, err = run(capsys, "sweep", "--speeds", "30,60", "--out", str(out), "--jobs", "1")
    assert rc == 0, err
    direct = {float(r["speed_kmh"]): float(r["peak_force"]) for r in _read_csv(out)}
    for r in rows:
        assert float(r["peak_force"]) == direct[float(r["speed_kmh"])]


def test_sweep_study_bad_file_is_one_line_error(capsys, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text("[fixed]\nwarp_speed = 9\n[grid]\nspeed_kmh = [30.0]\n")
    rc, _, err = run(capsys, "sweep", "--study", str(study))
    _assert_one_line_error(rc, err)
    rc, _, err = run(capsys, "sweep", "--study", str(tmp_path / "missing.toml"))
    _assert_one_line_error(rc, err)


def _read_csv(path):
    import csv

    with open(path, encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def small_table(tmp_path_factory):
    d = tmp_path_factory.mktemp("table")
    argv = [
        "table",
        "--flat",
        "fresh",
        "--positions=-45:45:5",
        "--forces",
        "50,100,200",
        "--out",
        str(d / "t.npz"),
        "--csv",
        str(d / "t.csv"),
        "--plot",
        str(d / "t.png"),
    ]
    assert main(argv) == 0
    return d


def test_table_command_writes_a_loadable_table(small_table, capsys):
    from wheelflat_rs import ContactTable, FreshFlat, RoundedFlat, hertz

    t = ContactTable.load(small_table / "t.npz", flat=FreshFlat(length=0.05))
    assert t.positions.size == 19 and t.forces.size == 3
    # far from the flat the table is Hertz
    far = np.abs(t.positions) >= 0.04
    assert np.allclose(t.approach[far, 1], hertz(100e3).approach, rtol=5e-3)
    rows = _read_csv(small_table / "t.csv")
    assert len(rows) == 19 * 3
    assert (small_table / "t.png").stat().st_size > 5000
    # a table of another flat is refused, as a one-line error
    with pytest.raises(ValueError, match="different flat"):
        ContactTable.load(small_table / "t.npz", flat=RoundedFlat(depth=0.000625))


def test_simulate_with_a_table_file(small_table, capsys, tmp_path):
    out = tmp_path / "r.npz"
    rc, stdout, err = run(
        capsys,
        "simulate",
        "--speed",
        "100",
        "--contact",
        "table",
        "--table",
        str(small_table / "t.npz"),
        "--out",
        str(out),
    )
    assert rc == 0, err
    with np.load(out) as z:
        f = z["contact_force"][0]
    assert f.max() > 150e3
    # a table computed for another flat is refused with one line
    rc, _, err = run(
        capsys,
        "simulate",
        "--speed",
        "100",
        "--flat",
        "rounded",
        "--contact",
        "table",
        "--table",
        str(small_table / "t.npz"),
    )
    _assert_one_line_error(rc, err)
    assert "different flat" in err


def test_sweep_study_naming_other_code_needs_allow_code(capsys, tmp_path):
    pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    marker = tmp_path / "ran"
    study = tmp_path / "study.toml"
    study.write_text(
        "[fixed]\nspeed_kmh = 50.0\nflat.type = 'subprocess:run'\n"
        f"flat.args = 'touch {marker}'\nflat.shell = true\n"
    )
    rc, _, err = run(capsys, "sweep", "--study", str(study))
    assert rc == 2
    assert "flat.type" in err and "--allow-code" in err and len(err.splitlines()) == 1
    assert not marker.exists()
    rc, _, err = run(capsys, "sweep", "--allow-code", "--speeds", "50")
    assert rc == 2 and "--study" in err
    study.write_text(
        "[fixed]\nspeed_kmh = 50.0\nflat.type = 'sweep_standin:CosineDip'\n"
        "flat.depth = 3e-4\nflat.length = 0.05\n"
        "simulate.time_before = 0.001\nsimulate.time_after = 0.004\n"
    )
    rc, _, err = run(capsys, "sweep", "--study", str(study))
    assert rc == 2 and "sweep_standin:CosineDip" in err
    rc, stdout, err = run(capsys, "sweep", "--study", str(study), "--allow-code")
    assert rc == 0, err
    rows = list(csv.DictReader(io.StringIO(stdout)))
    assert len(rows) == 1 and float(rows[0]["peak_force"]) > 1e5


def test_sweep_help_says_allow_code_executes_code(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "--allow-code" in out and "code execution" in out
