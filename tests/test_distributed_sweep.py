"""wheelflat_rs.sweep and study files on the sweep engine, with the real simulation."""

import textwrap
import threading

import numpy as np
import pytest
import wheelflat_rs as wf
from sweep_standin import TABLE_STUDY, CosineDip
from wheelflat_rs import distributed as wd
from wheelflat_rs.distributed import ResultStore, run_study_file
from wheelflat_rs.dynamics import hertz_constant

pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")

# Short runs: the impact and a little of its decay.
FAST = {"time_before": 0.001, "time_after": 0.004}
SPEEDS = [40.0, 80.0, 120.0]


class UnpicklableDip(CosineDip):
    """A flat that cannot be pickled (it holds a lock), like flats backed by compiled objects."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.lock = threading.Lock()


@pytest.fixture(scope="module")
def local(track, vehicle):
    """The local sweep (a DataFrame)."""
    return wf.sweep(track, vehicle, CosineDip(3e-4, 0.05), SPEEDS, **FAST)


def deterministic(df):
    """Every column but the wall-clock time of each run."""
    return df.drop(columns=["wall_time", "run_id", "run_index"], errors="ignore")


def test_threads_sweep_equals_the_local_sweep(track, vehicle, local):
    df = wf.sweep(track, vehicle, CosineDip(3e-4, 0.05), SPEEDS, scheduler="threads", **FAST)
    assert list(df["speed_kmh"]) == SPEEDS
    assert df["run_id"].is_unique
    pd.testing.assert_frame_equal(deterministic(df), deterministic(local), check_exact=True)
    # the runs are real: the impact grows with speed in this range, above the static load
    assert np.all(df["peak_force"] > df["static_force"])


@pytest.mark.slow
def test_processes_sweep_of_an_unpicklable_flat_equals_the_local_sweep(track, vehicle, local):
    flat = UnpicklableDip(3e-4, 0.05)
    df = wf.sweep(track, vehicle, flat, SPEEDS, scheduler="processes", workers=2, **FAST)
    pd.testing.assert_frame_equal(deterministic(df), deterministic(local), check_exact=True)


def test_sampled_flat_gives_the_flats_values():
    flat = CosineDip(3e-4, 0.05)
    sampled = wd._portable_flat(UnpicklableDip(3e-4, 0.05), {})
    assert isinstance(sampled, wd.SampledFlat)
    assert sampled.length == flat.length and sampled.wheel_radius == flat.wheel_radius
    s = sampled.s
    assert np.array_equal(sampled.irregularity(s), flat.irregularity(s))
    x = np.linspace(-0.03, 0.03, 7)
    np.testing.assert_allclose(sampled.irregularity(x), flat.irregularity(x), atol=1e-9)
    assert sampled.irregularity(np.array([0.1]))[0] == 0.0


def test_sampled_flat_keeps_the_rail_radius_of_the_hertz_constant(track, vehicle):
    # A flat on a 150 mm crown: its stand-in gives the run of the flat itself, bit for bit.
    flat = UnpicklableDip(3e-4, 0.05)
    flat.rail_radius = 0.15
    sampled = wd._portable_flat(flat, {})
    assert sampled.rail_radius == 0.15
    a = wf.simulate(track, vehicle, flat, speed_kmh=80, output=wf.Output(0.001, 0.004))
    b = wf.simulate(track, vehicle, sampled, speed_kmh=80, output=wf.Output(0.001, 0.004))
    assert a.settings["k_hertz"] == b.settings["k_hertz"] == hertz_constant(0.5, 0.15)
    np.testing.assert_array_equal(a.contact_force, b.contact_force)


def test_sweep_vary_and_contacts_keep_the_local_order(track, vehicle):
    kw = dict(vary={"rail_radius": [0.3, 0.25]}, **FAST)
    ref = wf.sweep(track, vehicle, CosineDip(3e-4, 0.05), [50.0, 90.0], **kw)
    df = wf.sweep(track, vehicle, CosineDip(3e-4, 0.05), [50.0, 90.0], scheduler="threads", **kw)
    assert list(df["rail_radius"]) == [0.3, 0.3, 0.25, 0.25]
    pd.testing.assert_frame_equal(deterministic(df), deterministic(ref), check_exact=True)
    assert df["peak_force"][0] != df["peak_force"][2]  # the varied parameter reached the runs


def test_stored_sweep_is_resumed(track, vehicle, local, tmp_path):
    flat = CosineDip(3e-4, 0.05)

    class Stop(Exception):
        pass

    def stop(n, rows):
        raise Stop

    with pytest.raises(Stop):
        wd.sweep(track, vehicle, flat, SPEEDS, store=tmp_path, chunk_size=1, on_chunk=stop, **FAST)
    first = ResultStore(tmp_path).load()
    assert len(first) == 1
    df = wf.sweep(track, vehicle, flat, SPEEDS, store=tmp_path, **FAST)
    pd.testing.assert_frame_equal(deterministic(df), deterministic(local), check_exact=True)
    # the run stored before the stop was not run again: its wall time is the stored one
    again = df[df["run_id"] == first["run_id"][0]]
    assert list(again["wall_time"]) == list(first["wall_time"])
    stored = ResultStore(tmp_path).load()
    assert len(stored) == 3 and set(stored["run_id"]) == set(df["run_id"])
    # another track is another sweep: nothing reused
    other = wf.sweep(wf.Track.case_b(), vehicle, flat, SPEEDS[:1], store=tmp_path, **FAST)
    assert other["run_id"][0] not in set(df["run_id"])
    assert other["track"][0] == "Case B"


STUDY = """
    [study]
    name = "cosine dips on case A"
    chunk_size = 2

    [fixed]
    flat.type = "sweep_standin:CosineDip"
    flat.length = 0.05
    simulate.time_before = 0.001
    simulate.time_after = 0.004

    [grid]
    flat.depth = [1e-4, 3e-4]
    speed_kmh = [40.0, 80.0]

    [grid.track.railpad]
    stiffness = [1.0e8, 3.0e8]
"""


def test_study_file_runs_the_real_model(tmp_path, track, vehicle):
    path = tmp_path / "study.toml"
    path.write_text(textwrap.dedent(STUDY))
    df = run_study_file(path, out=tmp_path / "out", allow_code=True)
    assert len(df) == 8 and df["run_id"].is_unique
    # each row equals a direct simulate call with the same parameters
    for i in (0, 5):
        row = df.iloc[i]
        tr = wf.Track.case_a()
        tr.railpad.stiffness = row["track.railpad.stiffness"]
        r = wf.simulate(
            tr,
            vehicle,
            CosineDip(row["flat.depth"], 0.05),
            speed_kmh=row["speed_kmh"],
            output=wf.Output(**FAST),
        )
        assert row["peak_force"] == r.peak_force
    # the railpad stiffness reached the model
    assert df["peak_force"][0] != df["peak_force"][1]
    again = run_study_file(path, out=tmp_path / "out", allow_code=True)
    pd.testing.assert_frame_equal(again, df, check_exact=True)  # all read back from the store


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[fixed]\nspeed_kmh = 50.0\ntrack.railpad.stifness = 1e8", "track.railpad.stifness"),
        ("[fixed]\nspeed_kmh = 50.0\ntrack.nbays = 40", "track.nbays"),
        ("[fixed]\nspeed_kmh = 50.0\nvehicle.mass = 1.0", "vehicle.mass"),
        ("[fixed]\nspeed_kmh = 50.0\nsimulate.tend = 1.0", "simulate.tend"),
        ("[fixed]\nspeed_kmh = 50.0\nflat.type = 'square'", "flat.type"),
        ("[fixed]\nspeed_kmh = 50.0\ntrack.preset = 'case_c'", "track.preset"),
        ("[fixed]\nflat.type = 'none'", "speed_kmh"),
        (
            "[fixed]\nspeed_kmh = 50.0\ncontact = 'table'\ntable.forces = [1.0]\n"
            "flat.type = 'sweep_standin:CosineDip'\nflat.depth = 1e-4\nflat.length = 0.05",
            "table.positions",
        ),
        ("[fixed]\nspeed_kmh = 50.0\nflat.type = 'nomodule:Flat'", "flat.type"),
    ],
)
def test_bad_study_parameters_fail_before_running(tmp_path, text, key):
    path = tmp_path / "study.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        run_study_file(path, allow_code=True)


def _command_study(tmp_path, marker, section="[fixed]"):
    # A study whose flat "class" is subprocess.run: built, it would run a shell command that
    # creates the marker file.
    path = tmp_path / "study.toml"
    path.write_text(
        f"{section}\nspeed_kmh = 50.0\nflat.type = 'subprocess:run'\n"
        f"flat.args = 'touch {marker}'\nflat.shell = true\n"
    )
    return path


@pytest.mark.parametrize("section", ["[fixed]", "[grid]\nflat.depth = [1e-4]\n[fixed]"])
def test_study_naming_other_code_is_refused_and_runs_nothing(tmp_path, section):
    marker = tmp_path / "ran"
    path = _command_study(tmp_path, marker, section)
    for call in (
        lambda: run_study_file(path),
        lambda: run_study_file(path, scheduler="processes", max_workers=1),
        lambda: wd.run_study(wd.load_study(path), allow_code=False),
    ):
        with pytest.raises(ValueError, match=r"flat\.type.*'subprocess:run'.*allow_code=True"):
            call()
        assert not marker.exists()
    # the builders the workers call refuse it too, whatever reaches them
    from wheelflat_rs import _study_runner

    params = dict(wd.load_study(path).runs()[0].params)
    with pytest.raises(ValueError, match="allow-code"):
        _study_runner.build_flat(params)
    with pytest.raises(ValueError, match="allow-code"):
        _study_runner.simulate_run(params, {})
    assert not marker.exists()


def test_study_table_builder_of_other_code_is_refused(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(
        "[fixed]\nspeed_kmh = 50.0\nflat.length = 0.05\ncontact = 'table'\n"
        "table.builder = 'os:system'\ntable.positions = [0.0]\ntable.forces = [1e5]\n"
    )
    with pytest.raises(ValueError, match=r"table\.builder.*'os:system'.*allow_code=True"):
        run_study_file(path)
    path.write_text(textwrap.dedent(TABLE_STUDY).replace("sweep_standin:CosineDip", "cosine"))
    with pytest.raises(ValueError, match=r"table\.builder.*'sweep_standin:make_table'"):
        run_study_file(path)


def test_study_of_the_packages_own_flats_needs_no_opt_in(tmp_path):
    from wheelflat_rs import _study_runner

    for kind in ("wheelflat_rs:CosineFlat", "wheelflat_rs.geometry:CosineFlat", "cosine"):
        path = tmp_path / "study.toml"
        path.write_text(
            f"[fixed]\nspeed_kmh = 50.0\nflat.type = '{kind}'\n"
            "flat.depth = 1e-4\nflat.length = 0.05\n"
        )
        study = wd.load_study(path)
        _study_runner.check_study(study)
        flat = _study_runner.build_flat(study.runs()[0].params)
        assert type(flat) is wf.CosineFlat and flat.params()["depth"] == 1e-4
    # a name of the package that is not a flat class is other code all the same
    path.write_text("[fixed]\nspeed_kmh = 50.0\nflat.type = 'wheelflat_rs.cli:main'\n")
    with pytest.raises(ValueError, match="not one of the package's own"):
        run_study_file(path)


def test_study_with_a_user_flat_class_runs_only_when_code_is_allowed(tmp_path, vehicle):
    path = tmp_path / "study.toml"
    path.write_text(
        "[fixed]\nspeed_kmh = 50.0\nflat.type = 'sweep_standin:CosineDip'\n"
        "flat.depth = 3e-4\nflat.length = 0.05\n"
        "simulate.time_before = 0.001\nsimulate.time_after = 0.004\n"
    )
    with pytest.raises(ValueError, match="sweep_standin:CosineDip"):
        run_study_file(path)
    df = run_study_file(path, scheduler="processes", max_workers=1, allow_code=True)
    r = wf.simulate(
        wf.Track.case_a(), vehicle, CosineDip(3e-4, 0.05), speed_kmh=50.0, output=wf.Output(**FAST)
    )
    assert df["peak_force"][0] == r.peak_force


def test_bad_scheduler_is_a_value_error(track, vehicle):
    with pytest.raises(ValueError, match="scheduler"):
        wf.sweep(track, vehicle, None, [50.0], scheduler="gpu", **FAST)


def test_study_contact_tables_built_once_each_and_shared(tmp_path, vehicle):
    import sweep_standin

    path = tmp_path / "study.toml"
    path.write_text(textwrap.dedent(TABLE_STUDY))
    wd._CACHE.clear()  # tables an earlier test left in this process's cache
    before = len(sweep_standin.built_tables())
    df = run_study_file(path, scheduler="threads", allow_code=True)
    built = sweep_standin.built_tables()[before:]
    # 12 runs, 4 distinct (flat, table) pairs: each table built once, in this process
    assert sorted((d, s) for _, d, s in built) == [
        (1e-4, 1.0),
        (1e-4, 1.2),
        (3e-4, 1.0),
        (3e-4, 1.2),
    ]
    assert len(df) == 12
    # a second run finds them in the cache
    pd.testing.assert_frame_equal(
        run_study_file(path, scheduler="threads", allow_code=True).drop(columns="wall_time"),
        df.drop(columns="wall_time"),
        check_exact=True,
    )
    assert len(sweep_standin.built_tables()) == before + 4
    # each row equals a direct simulate call with its table
    row = df.iloc[7]
    flat = CosineDip(row["flat.depth"], 0.05)
    table = sweep_standin.make_table(
        flat, [0.0, 0.01, 0.02, 0.03], [5e4, 1e5, 2e5], row["table.scale"]
    )
    r = wf.simulate(
        wf.Track.case_a(),
        vehicle,
        flat,
        speed_kmh=row["speed_kmh"],
        contact=wf.TableContact(table),
        output=wf.Output(**FAST),
    )
    assert row["peak_force"] == r.peak_force


def test_study_track_file_relative_to_the_study(tmp_path, vehicle):
    tr = wf.Track.case_a()
    tr.railpad.stiffness = 3.0e8
    (tmp_path / "tracks").mkdir()
    (tmp_path / "tracks" / "stiff.toml").write_text(tr.to_toml())
    study = tmp_path / "study.toml"
    study.write_text(
        textwrap.dedent(
            """
            [fixed]
            track.preset = "tracks/stiff.toml"
            flat.type = "sweep_standin:CosineDip"
            flat.length = 0.05
            flat.depth = 3e-4
            speed_kmh = 60.0
            simulate.time_before = 0.001
            simulate.time_after = 0.004
            """
        )
    )
    df = run_study_file(study, allow_code=True)
    assert df["track.preset"][0] == str((tmp_path / "tracks" / "stiff.toml").resolve())
    r = wf.simulate(tr, vehicle, CosineDip(3e-4, 0.05), speed_kmh=60.0, output=wf.Output(**FAST))
    assert df["peak_force"][0] == r.peak_force
    r_a = wf.simulate(
        wf.Track.case_a(), vehicle, CosineDip(3e-4, 0.05), speed_kmh=60.0, output=wf.Output(**FAST)
    )
    assert df["peak_force"][0] != r_a.peak_force


def _toml_blocks(text):
    import re

    return re.findall(r"```toml\n(.*?)```", text, flags=re.S)


@pytest.mark.parametrize("source", ["docs", "module"])
def test_documented_example_studies_are_valid(tmp_path, source):
    """The example studies of the docs and of the module docstring name real parameters."""
    from pathlib import Path

    from wheelflat_rs import _study_runner
    from wheelflat_rs import study as st

    if source == "docs":
        text = (Path(__file__).parent.parent / "docs" / "distributed.md").read_text()
        blocks = _toml_blocks(text)
    else:
        doc = st.__doc__
        blocks = [textwrap.dedent(doc[doc.index("    [study]") : doc.index("Every run gets")])]
    assert blocks
    for block in blocks:
        path = tmp_path / "example.toml"
        path.write_text(block)
        study = st.load_study(path)
        assert len(study) > 1
        _study_runner.check_study(study)


def test_geometry_flats_travel_as_themselves():
    import pickle

    xi = np.linspace(-0.02, 0.02, 41)
    flats = [
        wf.FreshFlat(length=0.05),
        wf.FreshFlat(depth=3e-4, wheel_radius=0.46, lateral=False),
        wf.RoundedFlat(depth=6.25e-4),
        wf.IntermediateFlat(depth=6.25e-4, length=0.06),
        wf.CosineFlat(3e-4, 0.05, rail_radius=0.25),
        wf.SampledPerimeter(xi, 0.5 - np.sqrt(0.25 - xi**2) + 1e-5),
    ]
    for flat in flats:
        assert wd._portable_flat(flat, {}) is flat
        rebuilt = pickle.loads(pickle.dumps(flat))
        assert type(rebuilt) is type(flat) and rebuilt.params() == flat.params()
        s = np.linspace(-flat.length / 2, flat.length / 2, 2001)
        assert np.array_equal(rebuilt.irregularity(s), flat.irregularity(s))


def test_monte_carlo_study_with_the_real_model(tmp_path, vehicle):
    path = tmp_path / "mc.toml"
    path.write_text(
        textwrap.dedent(
            """
            [fixed]
            flat.type = "fresh"
            flat.length = 0.05
            speed_kmh = 60.0
            simulate.time_before = 0.001
            simulate.time_after = 0.004

            [monte_carlo]
            samples = 3
            seed = 5
            track.railpad.stiffness = { dist = "lognormal", median = 1.2e8, sigma = 0.3 }
            vehicle.static_load = { dist = "uniform", low = 8e4, high = 1.2e5 }
            """
        )
    )
    df = run_study_file(path, scheduler="processes", max_workers=2)
    assert list(df["sample"]) == [0, 1, 2]
    assert df["track.railpad.stiffness"].nunique() == 3
    for _, row in df.iterrows():
        tr = wf.Track.case_a()
        tr.railpad.stiffness = row["track.railpad.stiffness"]
        ve = wf.Vehicle(static_load=row["vehicle.static_load"])
        r = wf.simulate(tr, ve, wf.FreshFlat(length=0.05), speed_kmh=60.0, output=wf.Output(**FAST))
        assert row["peak_force"] == r.peak_force
        assert row["static_force"] == pytest.approx(row["vehicle.static_load"], rel=1e-6)


def test_vary_over_objects_sends_each_once_and_names_it(track, vehicle):
    from sweep_standin import PowerLawTable

    tables = [PowerLawTable(wf.hertz_constant()), PowerLawTable(1.3 * wf.hertz_constant())]
    kw = dict(contact="table", vary={"table": tables}, **FAST)
    ref = wf.sweep(track, vehicle, CosineDip(3e-4, 0.05), [50.0, 90.0], **kw)
    df = wd.sweep(track, vehicle, CosineDip(3e-4, 0.05), [50.0, 90.0], scheduler="processes", **kw)
    # an object parameter is named by a content hash in the table, the same for equal objects
    names = list(df["table"])
    assert names[0] == names[1] != names[2] == names[3] and names[0].startswith("table:")
    pd.testing.assert_frame_equal(
        deterministic(df).drop(columns="table"),
        deterministic(ref).drop(columns="table"),
        check_exact=True,
    )
    assert df["peak_force"][0] != df["peak_force"][2]


def test_an_executor_of_the_callers_is_used_and_left_open(track, vehicle, local):
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as ex:
        df = wd.sweep(track, vehicle, CosineDip(3e-4, 0.05), SPEEDS, scheduler=ex, **FAST)
        pd.testing.assert_frame_equal(deterministic(df), deterministic(local), check_exact=True)
        assert ex.submit(lambda: 1).result() == 1  # still usable
