"""The ``wheelflat`` command line: help, parameters, units, bad input, small runs."""

from __future__ import annotations

import argparse
import csv
import io
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from wheelflat_rs import FreshFlat, Track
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
        ("stiffness = 120e6", "stiffness = -120e6", "invalid railpad.stiffness: got -120000000.0"),
        ("stiffness = 180e6", "stiffness = -180e6", "invalid ballast.stiffness: got -180000000.0"),
        ('law = "linear"', 'law = "springy"', "invalid railpad.law: got 'springy'"),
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


def test_simulate_rail_radius_reaches_the_hertz_constant(capsys):
    # A 150 mm rail crown: the Hertz constant of that radius, as the API gives it.
    from wheelflat_rs.dynamics import Track, simulate

    rc, stdout, err = run(capsys, "simulate", "--speed", "50", "--rail-radius", "150mm")
    assert rc == 0, err
    peak = float(stdout.split("peak contact force ")[1].split(" kN")[0])
    api = simulate(Track.case_a(), None, FreshFlat(0.05, rail_radius=0.15), speed_kmh=50)
    crown = simulate(Track.case_a(), None, FreshFlat(0.05), speed_kmh=50)
    assert peak == pytest.approx(api.peak_force / 1e3, abs=0.05)
    assert abs(peak - crown.peak_force / 1e3) > 1.0


def test_sweep_hertz_csv(capsys, tmp_path):
    out = tmp_path / "sweep.csv"
    rc, stdout, err = run(capsys, "sweep", "--speeds", "30,60", "--out", str(out), "--jobs", "2")
    assert rc == 0, err
    rows = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert list(rows["speed_kmh"]) == [30.0, 60.0]
    assert np.all(rows["peak_force_kN"] > 100.0)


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
    direct = {float(r["speed_kmh"]): float(r["peak_force_kN"]) for r in _read_csv(out)}
    for r in rows:
        assert float(r["peak_force_kN"]) == direct[float(r["speed_kmh"])]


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
    assert len(rows) == 1 and float(rows[0]["peak_force_kN"]) > 100.0


def test_sweep_help_says_allow_code_executes_code(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "--allow-code" in out and "code execution" in out


# ---------------------------------------------------------------------------------------------
# Messages in the command line's terms


@pytest.mark.parametrize(
    "argv,says,not_says",
    [
        (
            ["simulate", "--speed", "1000"],
            "--speed 1000 km/h is out of range: expected a speed in (0, 720] km/h",
            "m/s",
        ),
        (
            ["simulate", "--speed", "300 m/s"],
            "--speed 300 m/s is out of range: expected a speed in (0, 720] km/h",
            "277",
        ),
        (["sweep", "--speeds", "800"], "--speeds: 800 km/h is out of range", "222"),
        (
            ["reproduce", "--speeds", "10,1000", "--out", "o", "--quiet"],
            "invalid --speeds: got 1000.0 km/h, expected speeds in (0, 720] km/h",
            "speeds_kmh",
        ),
        (
            ["simulate", "--speed", "80", "--flat", "rounded", "--flat-length", "30"],
            "--flat-length 30 mm is out of range: expected a rounded length >= the fresh chord "
            "Lo = 50 mm",
            "0.03",
        ),
        (
            ["simulate", "--speed", "80", "--flat-depth", "30"],
            "--flat-depth 30 mm is out of range: expected a depth in (0, 3] mm",
            "0.003",
        ),
        (
            ["simulate", "--speed", "80", "--flat-length", "600"],
            "the flat depth 100 mm (from --flat-length 600 mm) is out of range",
            "0.0999",
        ),
        (
            ["simulate", "--speed", "80", "--wheel-radius", "1"],
            "the flat length 50 mm (from --wheel-radius 1 mm) is out of range: expected a chord "
            "shorter than the diameter 2 mm",
            "0.002",
        ),
        (
            ["simulate", "--speed", "80", "--output-step", "100"],
            "--output-step 100 ms is out of range: expected a step no longer than the run, "
            "29.25 ms",
            "0.1,",
        ),
        (
            ["simulate", "--speed", "80", "--time-after", "200000"],
            "--speed 80 km/h is out of range: expected a speed at which the run (--time-before "
            "+ flat passage + --time-after",
            "time_after",
        ),
        (["simulate", "--speed", "-5"], "invalid --speed: got -5 km/h", "'-5'"),
        (["simulate", "--speed", "5", "--time-before", "-1"], "got -1 ms", "'-1'"),
        (["table", "--out", "t.npz", "--tol", "10"], "invalid --tol: got 10", "invalid tol"),
        (["table", "--out", "t.npz", "--grid", "2x2"], "invalid --grid: got (2, 2)", "id grid"),
        (
            ["table", "--out", "t.npz", "--forces", "100,50"],
            "invalid --forces: got '100,50', expected strictly increasing forces",
            "array",
        ),
        (
            ["table", "--out", "t.npz", "--positions", "5,-5"],
            "invalid --positions: got '5,-5', expected strictly increasing positions",
            "0.005",
        ),
    ],
)
def test_errors_speak_the_options_and_units_typed(
    argv, says, not_says, capsys, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    rc, _, err = run(capsys, *argv)
    _assert_one_line_error(rc, err)
    assert says in err
    assert not_says not in err


def test_the_speed_limit_in_km_h_is_the_core_s():
    # 720 km/h is the core's 200 m/s: a run just below it is accepted by the checks
    from wheelflat_rs.cli import in_cli_units

    msg = "invalid speed: got 277.77777777777777, expected a speed in (0, 200] m/s"
    args = argparse.Namespace(speed="1000")
    assert in_cli_units(msg, args) == (
        "--speed 1000 km/h is out of range: expected a speed in (0, 720] km/h"
    )


@pytest.mark.parametrize(
    "argv,name",
    [
        (["simulate", "--speeed", "80"], "--speeed (did you mean --speed?)"),
        (["simulate", "--spee", "80"], "--spee (did you mean --speed?)"),  # no abbreviations
        (["sweep", "--speeds", "30", "--job", "2"], "--job (did you mean --jobs?)"),
        (["table", "--out", "t.npz", "--grd", "8x8"], "--grd (did you mean --grid?)"),
        (["--verbose", "params", "case-a"], "--verbose"),
        (["simulate", "--speed", "80", "--flat-lenght=30"], "--flat-lenght"),
    ],
)
def test_an_unknown_option_is_named_before_anything_else(argv, name, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    _assert_one_line_error(e.value.code, err)
    assert f"unrecognized argument: {name}" in err
    assert "required" not in err


def test_values_that_look_like_options_are_values(capsys, tmp_path):
    # negative numbers and ranges are values, not unknown options
    with pytest.raises(SystemExit):
        main(["table", "--positions", "-5:5:5", "--forces", "-10,20", "--out", "t.npz", "-h"])
    assert "unrecognized" not in capsys.readouterr().err


def test_loss_of_contact_none_or_its_duration(capsys):
    rc, out, err = run(capsys, "simulate", "--speed", "80", "--flat-length", "30")
    assert rc == 0, err
    assert out.strip().endswith("loss of contact: none")
    rc, out, err = run(capsys, "simulate", "--speed", "80")
    assert rc == 0, err
    tail = out.split("loss of contact: ")[1]
    assert tail.split(" ms")[0].replace(".", "").isdigit() and "from t = " in tail


def test_table_with_one_force_writes_nothing(capsys, tmp_path):
    t, c, png = tmp_path / "t.npz", tmp_path / "t.csv", tmp_path / "t.png"
    argv = ["table", "--forces", "100", "--out", str(t), "--csv", str(c), "--plot", str(png)]
    rc, _, err = run(capsys, *argv)
    _assert_one_line_error(rc, err)
    assert "invalid --forces: got '100', expected at least 2 forces" in err
    assert list(tmp_path.iterdir()) == []


def test_table_out_must_end_in_npz(capsys, tmp_path):
    rc, _, err = run(capsys, "table", "--out", str(tmp_path / "x.csv"), "--forces", "50,100")
    _assert_one_line_error(rc, err)
    assert "does not end in .npz" in err and "--csv" in err
    assert list(tmp_path.iterdir()) == []
    subs = _subparsers(build_parser())
    out = next(a for a in subs["table"]._actions if a.dest == "out")
    assert "must end in .npz" in out.help


def test_simulate_table_reuses_the_cached_tables(capsys, tmp_path, monkeypatch):
    from wheelflat_rs import cli
    from wheelflat_rs import reproduce as rp

    spec = {"positions": [-0.03, 0.0, 0.03], "forces": [50e3, 150e3], "grid": [16, 16]}
    monkeypatch.setattr(cli, "_default_table_spec", lambda: spec)
    monkeypatch.chdir(tmp_path)
    argv = ["simulate", "--speed", "80", "--contact", "table"]
    rc, first, err = run(capsys, *argv, "--cache-dir", "cache")
    assert rc == 0, err
    assert "computing the contact table" in err and "kept as cache/fresh-" in err
    (kept,) = (tmp_path / "cache").iterdir()
    # the name is the content hash 'wheelflat reproduce' gives the same table
    flat = rp.make_flats()["fresh"]
    _, name, _ = rp.get_table(flat, **spec, cache_dirs=[tmp_path / "cache"], store_dir=None)
    assert kept.name == name
    rc, again, err = run(capsys, *argv, "--cache-dir", "cache")
    assert rc == 0 and again == first
    assert f"contact table {Path('cache') / name} (3 x 2 positions x forces, cached)" in err
    assert "computing" not in err
    # the tables 'wheelflat reproduce' left in its default output
    (tmp_path / "wheelflat-out" / "tables").mkdir(parents=True)
    kept.rename(tmp_path / "wheelflat-out" / "tables" / name)
    rc, again, err = run(capsys, *argv)
    assert rc == 0 and again == first
    assert f"contact table {Path('wheelflat-out') / 'tables' / name}" in err
    assert not any((tmp_path / "cache").iterdir())  # nothing written without --cache-dir


def test_simulate_and_sweep_csv_agree_in_names_and_units(capsys, tmp_path):
    hist, rows = tmp_path / "run.csv", tmp_path / "sweep.csv"
    assert run(capsys, "simulate", "--speed", "50", "--out", str(hist))[0] == 0
    assert run(capsys, "sweep", "--speeds", "50", "--out", str(rows), "--jobs", "1")[0] == 0
    h = np.genfromtxt(hist, delimiter=",", names=True)
    (row,) = _read_csv(rows)
    assert set(row) >= {"speed_kmh", "peak_force_kN", "peak_time_s", "static_force_kN"}
    assert "speed" not in row and "peak_force" not in row  # no column without its unit
    i = int(np.argmax(h["force_flat_wheel_kN"]))
    assert float(row["peak_force_kN"]) == pytest.approx(h["force_flat_wheel_kN"][i], abs=0.05)
    assert float(row["peak_time_s"]) == pytest.approx(h["time_s"][i], abs=2e-5)
    assert float(row["static_force_kN"]) == pytest.approx(h["force_flat_wheel_kN"][0], rel=1e-3)


def test_an_exponent_is_no_unit():
    assert parse_values("0.5,1e3", "force", "kN", "--forces") == [500.0, 1e6]
    assert parse_values("1e2,2e2 N", "force", "kN", "--forces") == [100.0, 200.0]


def test_a_study_names_the_support_of_a_bad_value(capsys, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(
        "[fixed]\nspeed_kmh = 50.0\ntrack.railpad.stiffness = -1.0\n"
        "[grid]\ntrack.ballast.damping = [1e4]\n"
    )
    rc, _, err = run(capsys, "sweep", "--study", str(study))
    _assert_one_line_error(rc, err)
    assert "invalid track.railpad.stiffness: got -1.0" in err
