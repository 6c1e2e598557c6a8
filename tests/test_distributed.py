"""Study descriptions, run ids, and the sweep engine on local threads and processes."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest
from sweep_standin import build_table, failing_run, oscillator_run
from wheelflat_rs import study as st
from wheelflat_rs.distributed import Deferred, ResultStore, execute, run_study

pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")


def write(tmp_path, text, name="study.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


STUDY = """
    [study]
    name = "demo"
    chunk_size = 3

    [fixed]
    contact = "hertz"
    flat.depth = 1e-4

    [grid]
    speed_kmh = [30.0, 50.0, 80.0]
    flat.length = [0.04, 0.06]

    [grid.track]
    stiffness = [1.0e8, 2.0e8]

    [fixed.track.railpad]
    damping = 2.0e4
"""


# --- study descriptions ------------------------------------------------------------------------


def test_grid_expansion_order_and_values(tmp_path):
    study = st.load_study(write(tmp_path, STUDY))
    assert len(study) == 12
    pts = list(study.points())
    assert len(pts) == 12
    # first grid parameter varies slowest, the last fastest
    assert [p["speed_kmh"] for p in pts[:4]] == [30.0] * 4
    assert [p["track.stiffness"] for p in pts[:4]] == [1e8, 2e8, 1e8, 2e8]
    assert [p["flat.length"] for p in pts[:4]] == [0.04, 0.04, 0.06, 0.06]
    combos = {(p["speed_kmh"], p["flat.length"], p["track.stiffness"]) for p in pts}
    assert len(combos) == 12
    p = pts[0]
    assert p["flat.depth"] == 1e-4 and p["contact"] == "hertz"
    assert p["track.preset"] == "case_a" and p["flat.type"] == "fresh"
    assert p["track.railpad.damping"] == 2e4
    assert study.chunk_size == 3 and study.name == "demo"


def test_run_ids_are_content_hashes():
    a = st.run_id({"speed_kmh": 50, "flat.length": 0.05})
    # same parameters in another order, and the int 50 as the float 50.0: the same run
    assert a == st.run_id({"flat.length": 0.05, "speed_kmh": 50.0})
    assert a == st.run_id({"speed_kmh": np.float64(50.0), "flat.length": np.float64(0.05)})
    assert len(a) == 16 and int(a, 16) >= 0
    # any change of a value, of a name, or of the context is another run
    assert a != st.run_id({"speed_kmh": 50.000000001, "flat.length": 0.05})
    assert a != st.run_id({"speed_kmh": 50, "flat.lengths": 0.05})
    assert a != st.run_id({"speed_kmh": 50, "flat.length": 0.05}, context="x")
    # a fixed, independently computed value: the id must not change between versions
    import hashlib
    import json

    text = json.dumps(
        {"context": "", "params": {"flat.length": 0.05, "speed_kmh": 50.0}},
        sort_keys=True,
        separators=(",", ":"),
    )
    assert a == hashlib.sha256(text.encode()).hexdigest()[:16]


def test_run_ids_stable_across_expansions(tmp_path):
    a = st.load_study(write(tmp_path, STUDY)).runs()
    b = st.load_study(write(tmp_path, STUDY)).runs()
    assert [r.run_id for r in a] == [r.run_id for r in b]
    assert len({r.run_id for r in a}) == len(a)


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[studdy]\nname='x'", "studdy"),
        ("[study]\nchunksize=3", "chunksize"),
        ("[grid]\nspeed=[1.0]", "speed"),
        ("[fixed]\nflat.depth.x=1.0", "flat.depth.x"),
        ("[grid.flat.shape]\nx=[1.0]", "flat.shape.x"),
        ("[grid.wheel]\nradius=[0.4]", "grid.wheel"),
        ("[monte_carlo]\nsamples=3\nspeed_kmh={dist='normal', mean=1.0, sd=1.0}", "sd"),
        ("[monte_carlo]\nsamples=3\nspeed_kmh={dist='gauss', mean=1.0}", "gauss"),
        ("[monte_carlo]\nsamples=3\nspeed_kmh={dist='normal', mean=1.0}", "std"),
        ("[monte_carlo]\nspeed_kmh={dist='uniform', low=1.0, high=2.0}", "samples"),
        ("[monte_carlo]\nsamples=3\nspeed_kmh={dist='uniform', low=3.0, high=2.0}", "low"),
        ("[monte_carlo]\nsamples=0\nspeed_kmh={dist='uniform', low=1.0, high=2.0}", "samples"),
        ("[grid]\nspeed_kmh=50.0", "speed_kmh"),
        ("[grid]\nspeed_kmh=[]", "speed_kmh"),
        ("[fixed]\nspeed_kmh=50.0\n[grid]\nspeed_kmh=[40.0]", "speed_kmh"),
        ("[study]\nchunk_size=0", "chunk_size"),
        ("[fixed]\nsample=1", "sample"),
    ],
)
def test_bad_study_names_the_key(tmp_path, text, key):
    with pytest.raises(ValueError, match=key.replace(".", r"\.")):
        st.load_study(write(tmp_path, text))


MC = """
    [grid]
    speed_kmh = [40.0, 60.0]

    [monte_carlo]
    samples = 2000
    seed = 11
    track.stiffness = { dist = "normal", mean = 1.0e8, std = 5.0e6 }
    flat.depth = { dist = "uniform", low = 1e-4, high = 3e-4 }
    vehicle.mass = { dist = "lognormal", median = 600.0, sigma = 0.1 }
    flat.type = { dist = "choice", values = ["fresh", "rounded"] }
"""


def test_monte_carlo_draws(tmp_path):
    study = st.load_study(write(tmp_path, MC))
    assert len(study) == 4000
    pts = list(study.points())
    first = [p for p in pts if p["speed_kmh"] == 40.0]
    second = [p for p in pts if p["speed_kmh"] == 60.0]
    assert [p["sample"] for p in first] == list(range(2000))
    # the same draws for every grid point: a sample is one vehicle-track realisation
    assert [p["track.stiffness"] for p in first] == [p["track.stiffness"] for p in second]
    k = np.array([p["track.stiffness"] for p in first])
    # sample mean within 4 standard errors, sample std within 10 %
    assert abs(k.mean() - 1e8) < 4 * 5e6 / np.sqrt(2000)
    assert abs(k.std() / 5e6 - 1) < 0.1
    d = np.array([p["flat.depth"] for p in first])
    assert d.min() >= 1e-4 and d.max() < 3e-4
    m = np.log([p["vehicle.mass"] for p in first])
    assert abs(np.median(m) - np.log(600.0)) < 0.01 and abs(m.std() / 0.1 - 1) < 0.1
    assert {p["flat.type"] for p in first} == {"fresh", "rounded"}


def test_monte_carlo_reproducible_and_prefix_stable(tmp_path):
    a = list(st.load_study(write(tmp_path, MC)).points())
    b = list(st.load_study(write(tmp_path, MC)).points())
    assert a == b
    more = st.load_study(write(tmp_path, MC.replace("2000", "2500")))
    c = [p for p in more.points() if p["speed_kmh"] == 40.0]
    assert [p["track.stiffness"] for p in c[:2000]] == [
        p["track.stiffness"] for p in a if p["speed_kmh"] == 40.0
    ]
    # dropping one scattered parameter does not change another's draws
    fewer = st.load_study(
        write(
            tmp_path, MC.replace('flat.depth = { dist = "uniform", low = 1e-4, high = 3e-4 }', "")
        )
    )
    assert [p["track.stiffness"] for p in fewer.points()][:2000] == [
        p["track.stiffness"] for p in a[:2000]
    ]
    other = st.load_study(write(tmp_path, MC.replace("seed = 11", "seed = 12")))
    assert [p["track.stiffness"] for p in other.points()] != [p["track.stiffness"] for p in a]


# --- the engine, locally -----------------------------------------------------------------------


def standin_runs():
    return st.grid_runs(
        {"flat.depth": 2e-4},
        {"speed_kmh": [20.0, 40.0, 60.0, 80.0, 100.0], "track.stiffness": [1e8, 2e8, 4e8]},
    )


def reference_rows(runs):
    """The stand-in called directly, one run after the other."""
    return [oscillator_run(r.params, {}) for r in runs]


def test_threads_equal_direct_calls():
    runs = standin_runs()
    df = execute(runs, oscillator_run, chunk_size=2, max_workers=3)
    assert list(df["run_id"]) == [r.run_id for r in runs]
    assert list(df["run_index"]) == list(range(len(runs)))
    ref = reference_rows(runs)
    assert list(df["peak_force"]) == [r["peak_force"] for r in ref]  # bit for bit
    assert list(df["final_velocity"]) == [r["final_velocity"] for r in ref]
    assert list(df["speed_kmh"]) == [r.params["speed_kmh"] for r in runs]
    assert set(df.columns) == {
        "run_id",
        "run_index",
        "flat.depth",
        "speed_kmh",
        "track.stiffness",
        "peak_force",
        "final_velocity",
    }


@pytest.mark.slow
def test_processes_equal_threads():
    runs = standin_runs()
    a = execute(runs, oscillator_run, chunk_size=4, max_workers=2)
    b = execute(runs, oscillator_run, scheduler="processes", chunk_size=4, max_workers=2)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_chunk_size_does_not_change_results():
    runs = standin_runs()
    a = execute(runs, oscillator_run, chunk_size=1)
    b = execute(runs, oscillator_run, chunk_size=7, max_workers=2)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_shared_and_deferred_objects():
    base = standin_runs()[:6]
    runs = [st.Run(r.run_id, r.index, r.params, ("table",)) for r in base]
    plain = execute(runs, oscillator_run, shared={"table": {"scale": 1.5}}, chunk_size=2)
    key = "scale-1.5"
    deferred = execute(
        runs, oscillator_run, shared={"table": Deferred(key, build_table, (1.5,))}, chunk_size=2
    )
    pd.testing.assert_frame_equal(plain, deferred, check_exact=True)
    scaled = [oscillator_run(r.params, {"table": {"scale": 1.5}})["peak_force"] for r in runs]
    assert list(plain["peak_force"]) == scaled
    assert scaled != [oscillator_run(r.params, {})["peak_force"] for r in runs]
    with pytest.raises(ValueError, match="table"):
        execute(runs, oscillator_run)


def test_deferred_built_once_per_process():
    from wheelflat_rs import distributed

    before = distributed.worker_build_count()
    base = standin_runs()
    runs = [st.Run(r.run_id, r.index, r.params, ("table",)) for r in base]
    d = Deferred("unique-key-for-this-test", build_table, (2.0,))
    execute(runs, oscillator_run, shared={"table": d}, chunk_size=1, max_workers=4)
    execute(runs, oscillator_run, shared={"table": d}, chunk_size=1, max_workers=4)
    assert distributed.worker_build_count() - before == 1


def test_errors_raise_or_are_recorded():
    runs = st.grid_runs({}, {"speed_kmh": [20.0, 40.0, 60.0]})
    with pytest.raises(ValueError, match="speed 40"):
        execute(runs, failing_run, chunk_size=1)
    df = execute(runs, failing_run, chunk_size=1, on_error="record")
    assert list(df["error"].isna()) == [True, False, True]
    assert "speed 40 is not allowed" in df["error"][1]
    assert df["peak_force"][0] == 40.0 and np.isnan(df["peak_force"][1])
    with pytest.raises(ValueError, match="on_error"):
        execute(runs, failing_run, on_error="ignore")


def test_bad_scheduler_and_arguments():
    runs = st.grid_runs({}, {"speed_kmh": [20.0]})
    for bad in ("gpu", "dask", 3):
        with pytest.raises(ValueError, match="scheduler"):
            execute(runs, oscillator_run, scheduler=bad)
    with pytest.raises(ValueError, match="chunk_size"):
        execute(runs, oscillator_run, chunk_size=0)
    dup = runs + runs
    with pytest.raises(ValueError, match="distinct"):
        execute(dup, oscillator_run)


# --- storage and resume ------------------------------------------------------------------------


class Stop(Exception):
    pass


def stop_after(k):
    def cb(n, rows):
        if n >= k:
            raise Stop

    return cb


@pytest.mark.parametrize(
    "scheduler", ["threads", pytest.param("processes", marks=pytest.mark.slow)]
)
def test_interrupted_store_resumes_to_the_same_dataset(tmp_path, scheduler):
    runs = standin_runs()
    full = execute(runs, oscillator_run, chunk_size=2, store=tmp_path / "full")
    with pytest.raises(Stop):
        execute(
            runs,
            oscillator_run,
            scheduler=scheduler,
            chunk_size=2,
            max_workers=2,
            store=tmp_path / "cut",
            on_chunk=stop_after(3),
        )
    store = ResultStore(tmp_path / "cut")
    done = store.done_ids()
    assert len(store.parts()) == 3  # the chunks collected before the stop, no more
    assert 5 <= len(done) <= 6 < len(runs)  # chunks of two runs, the last chunk of one
    partial = store.load()
    assert len(partial) == len(done)

    calls = []

    def counting(params, shared):
        calls.append(params["speed_kmh"])
        return oscillator_run(params, shared)

    resumed = execute(runs, counting, chunk_size=2, store=tmp_path / "cut")
    assert len(calls) == len(runs) - len(done)  # only the missing runs were computed
    pd.testing.assert_frame_equal(resumed, full, check_exact=True)
    pd.testing.assert_frame_equal(ResultStore(tmp_path / "cut").load(), full, check_exact=True)
    # a completed store runs nothing on a third call
    calls.clear()
    again = execute(runs, counting, store=tmp_path / "cut")
    assert calls == []
    pd.testing.assert_frame_equal(again, full, check_exact=True)


def test_store_ignores_partial_writes_and_duplicates(tmp_path):
    runs = standin_runs()
    full = execute(runs, oscillator_run, store=tmp_path / "s", chunk_size=5)
    store = ResultStore(tmp_path / "s")
    parts = store.parts()
    assert len(parts) == 3
    # a half-written temporary file left by a crash is not a result and is cleaned up
    (tmp_path / "s" / ".part-deadbeef-0000.tmp").write_bytes(b"PAR1 garbage")
    # the same chunk stored twice (e.g. computed twice): each run is still returned once
    (tmp_path / "s" / "part-copy.parquet").write_bytes(parts[0].read_bytes())
    store = ResultStore(tmp_path / "s")
    assert not list((tmp_path / "s").glob("*.tmp"))
    pd.testing.assert_frame_equal(store.load(), full, check_exact=True)
    pd.testing.assert_frame_equal(
        execute(runs, oscillator_run, store=tmp_path / "s"), full, check_exact=True
    )


def test_store_keeps_other_runs_but_returns_this_sweeps(tmp_path):
    runs = standin_runs()
    execute(runs[:5], oscillator_run, store=tmp_path / "s")
    df = execute(runs[3:9], oscillator_run, store=tmp_path / "s")
    assert list(df["run_id"]) == [r.run_id for r in runs[3:9]]
    assert len(ResultStore(tmp_path / "s").load()) == 9


def test_run_study_with_a_custom_run_function(tmp_path):
    path = write(tmp_path, STUDY)
    study = st.load_study(path)
    df = run_study(study, run_fn=oscillator_run, store=tmp_path / "out")
    assert len(df) == 12
    assert list(df["peak_force"]) == [
        oscillator_run(r.params, {})["peak_force"] for r in study.runs()
    ]


def test_core_imports_without_the_optional_packages(tmp_path):
    """Without dask/pandas/pyarrow the package imports; asking for them names the extra."""
    code = textwrap.dedent(
        """
        import sys
        for name in ("dask", "distributed", "pandas", "pyarrow"):
            sys.modules[name] = None  # makes `import name` raise ImportError
        import wheelflat_rs
        import wheelflat_rs.distributed as d
        from wheelflat_rs.study import grid_runs
        runs = grid_runs({}, {"speed_kmh": [1.0]})
        for kw in ({"scheduler": "tcp://127.0.0.1:1"}, {}):
            try:
                d.execute(runs, print, **kw)
            except ImportError as e:
                assert "pip install wheelflat_rs[distributed]" in str(e), e
            else:
                raise AssertionError("no ImportError")
        print("ok")
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_run_grid_hashes_the_shared_objects_into_the_ids(tmp_path):
    from wheelflat_rs.distributed import run_grid

    grid = {"speed_kmh": [20.0, 60.0]}
    a = run_grid(oscillator_run, {}, grid, shared={"table": {"scale": 1.0}}, store=tmp_path)
    b = run_grid(oscillator_run, {}, grid, shared={"table": {"scale": 2.0}}, store=tmp_path)
    assert set(a["run_id"]).isdisjoint(b["run_id"])  # another table: other runs, not reused
    assert list(b["peak_force"]) != list(a["peak_force"])
    again = run_grid(oscillator_run, {}, grid, shared={"table": {"scale": 1.0}})
    pd.testing.assert_frame_equal(again, a, check_exact=True)
    assert len(ResultStore(tmp_path).load()) == 4


def test_unpicklable_objects_are_named_before_anything_runs():
    import threading

    runs = [st.Run(r.run_id, r.index, r.params, ("lock",)) for r in standin_runs()[:2]]
    shared = {"lock": threading.Lock()}
    # threads share memory: nothing to pickle
    assert len(execute(runs, oscillator_run, shared=shared)) == 2
    with pytest.raises(TypeError, match=r"shared\['lock'\].*cannot be pickled"):
        execute(runs, oscillator_run, shared=shared, scheduler="processes")
    with pytest.raises(TypeError, match="run_fn"):
        execute(runs, lambda p, s: {}, shared={"lock": 1}, scheduler="processes")


def test_progress_bar_counts_every_run_including_stored_ones(tmp_path, capsys):
    runs = standin_runs()
    execute(runs[:4], oscillator_run, store=tmp_path, chunk_size=2)
    capsys.readouterr()
    execute(runs, oscillator_run, store=tmp_path, chunk_size=2, progress=True, desc="demo")
    err = capsys.readouterr().err
    # 11 runs computed: the bar reaches 15/15 only if the 4 stored ones are counted as done
    last = err.strip().split("\r")[-1]
    assert last.startswith("demo [") and f" {len(runs)}/{len(runs)} " in last


def test_store_compaction_keeps_every_run_once(tmp_path):
    runs = standin_runs()
    full = execute(runs, oscillator_run, store=tmp_path, chunk_size=2)
    store = ResultStore(tmp_path)
    (tmp_path / "part-copy.parquet").write_bytes(store.parts()[0].read_bytes())  # a duplicate
    assert len(store.parts()) == 9
    out = store.compact()
    assert store.parts() == [out]
    pd.testing.assert_frame_equal(store.load(), full, check_exact=True)
    assert len(pd.read_parquet(out)) == len(runs)
    # a compacted store resumes like any other
    pd.testing.assert_frame_equal(
        execute(runs, failing_run, store=tmp_path), full, check_exact=True
    )
    assert store.compact() == out
