"""Inputs that used to abort the process are exceptions naming the limit, raised before any large
allocation. Each case runs in a child process with a 4 GiB address-space limit, so that a
regression shows as a failed test (a crashed child) instead of a machine brought to its knees."""

import subprocess
import sys
import textwrap

import pytest

PRELUDE = """
import resource, numpy as np, wheelflat_rs as wf
from wheelflat_rs import geometry as g
resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
def expect(exc, words, fn, *a, **kw):
    try:
        fn(*a, **kw)
    except exc as e:
        msg = str(e)
        missing = [w for w in words if w not in msg]
        assert not missing, (missing, msg)
        print("OK", type(e).__name__, msg[:200])
        return
    raise AssertionError("accepted")
"""

CASES = {
    "even-ny gap of few rows and many columns is solved without a dense cosine table": """
        h = np.full((2, 65536), 1e-3)
        s = wf.solve_normal_contact(h, 1e-4, 1e-4, approach=1e-4)
        assert s.force == 0
        h[:, 32767:32769] = 0.0
        expect(wf.PcaTooSmallError, ["border"], wf.solve_normal_contact, h, 1e-4, 1e-4,
               force=1.0)
    """,
    "huge gap array is refused before it is copied": """
        big = np.lib.stride_tricks.as_strided(np.zeros(1), shape=(20000, 20000), strides=(0, 0))
        expect(ValueError, ["nx*ny", "16777216"], wf.solve_normal_contact, big, 1e-4, 1e-4,
               force=1.0)
    """,
    "norm on a large grid is a ValueError, not a PanicException": """
        x = np.linspace(-1, 1, 400)
        h = 1e-4 * (x[:, None] ** 2 + x[None, :] ** 2)
        expect(ValueError, ["norm", "4096"], wf.solve_normal_contact, h, 1e-5, 1e-5,
               force=100.0, method="norm")
    """,
    "a flat's gap on a grid whose size overflows": """
        f = g.FreshFlat(length=0.05)
        w = (-0.01, 0.01, -0.01, 0.01)
        for n in (100000, 2**31, 2**32):
            expect(ValueError, ["nx*ny"], f.gap, 0.0, n, n, window=w)
    """,
    "flat_contact and simulate on an oversized kalker grid": """
        f = g.FreshFlat(length=0.05)
        expect(ValueError, ["nx*ny"], wf.flat_contact, f, 0.0, 1e5, grid=(100000, 100000))
        expect(ValueError, ["nx*ny"], wf.simulate, wf.Track.case_a(), None, f,
               speed_kmh=50, contact=wf.KalkerContact(grid=(100000, 100000)))
    """,
    "a table of 1e5 positions by 1e5 forces": """
        f = g.FreshFlat(length=0.05)
        expect(ValueError, ["positions x forces", "WHEELFLAT_MAX_MEMORY"], wf.contact_table,
               f, np.linspace(-0.03, 0.03, 100000), np.linspace(1.0, 2e5, 100000), grid=(8, 8))
    """,
    "track TOML in millimetres or with absurd mode limits": """
        import dataclasses
        t = wf.Track.case_a()
        expect(ValueError, ["sleeper_spacing", "0.6, not 600"],
               lambda: dataclasses.replace(t, sleeper_spacing=600.0).model())
        expect(ValueError, ["rail_max_frequency", "100000 rail modes"],
               lambda: dataclasses.replace(t, rail_max_frequency=1e9).model())
        toml = t.to_toml().replace("sleeper_spacing = 0.6", "sleeper_spacing = 600")
        assert "sleeper_spacing = 600" in toml
        expect(ValueError, ["sleeper_spacing"], lambda: wf.Track.from_toml_string(toml).model())
    """,
    "sample counts that would wrap": """
        t = wf.Track.case_a()
        f = g.FreshFlat(length=0.05)
        expect(ValueError, ["output_step"], wf.simulate, t, None, f, speed_kmh=50,
               output=wf.Output(output_step=1e-300))
        expect(ValueError, ["speed"], wf.simulate, t, None, f, speed_ms=1e-20)
    """,
}


@pytest.mark.parametrize("name", list(CASES))
def test_refused_before_allocation(name):
    code = PRELUDE + textwrap.dedent(CASES[name])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, f"{name}: rc {out.returncode}\n{out.stdout}\n{out.stderr[-3000:]}"
    assert "OK" in out.stdout


def test_memory_budget_is_read_from_the_environment():
    code = PRELUDE + textwrap.dedent("""
        expect(ValueError, ["nx*ny", "WHEELFLAT_MAX_MEMORY"], wf.solve_normal_contact,
               np.zeros((64, 64)) + 1e-4, 1e-4, 1e-4, force=1.0)
    """)
    import os

    env = dict(os.environ, WHEELFLAT_MAX_MEMORY="1M")
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env
    )
    assert out.returncode == 0, out.stderr[-3000:]
    env["WHEELFLAT_MAX_MEMORY"] = "lots"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env
    )
    assert out.returncode != 0 and "WHEELFLAT_MAX_MEMORY" in out.stderr


def test_run_time_budget_refuses_a_run_projected_past_it():
    # A run of at least 30,000 steps of at least 6 right-hand sides takes far more than 10 ms:
    # with that budget it is refused before it starts, with the budget named; without, it runs.
    code = PRELUDE + textwrap.dedent("""
        import time
        t = wf.Track.case_a()
        f = g.FreshFlat(length=0.05)
        slow = wf.Integrator(max_step=1e-6)
        start = time.perf_counter()
        expect(ValueError, ["run time", "projected", "before the run", "WHEELFLAT_MAX_RUN_TIME",
                            "max_step"],
               wf.simulate, t, None, f, speed_kmh=50, integrator=slow)
        assert time.perf_counter() - start < 5.0
    """)
    import os

    env = dict(os.environ, WHEELFLAT_MAX_RUN_TIME="0.01s")
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env
    )
    assert out.returncode == 0, out.stderr[-3000:]
    env.pop("WHEELFLAT_MAX_RUN_TIME")
    plain = PRELUDE + textwrap.dedent("""
        r = wf.simulate(wf.Track.case_a(), None, g.FreshFlat(length=0.05), speed_kmh=50,
                        integrator=wf.Integrator(max_step=1e-6))
        assert r.stats["accepted_steps"] > 20000
    """)
    out = subprocess.run(
        [sys.executable, "-c", plain], capture_output=True, text=True, timeout=300, env=env
    )
    assert out.returncode == 0, out.stderr[-3000:]
    # An in-loop Kalker run spends most of its time at the impact, early in the run: a budget
    # of 2.5 times its wall time lets it finish (the rest is projected at the cheapest rate);
    # one of 0.4 times stops it while it runs.
    kalker = PRELUDE + textwrap.dedent("""
        import sys, time
        t = wf.Track.case_a()
        t.model()
        start = time.perf_counter()
        r = wf.simulate(t, None, g.FreshFlat(length=0.05), speed_kmh=50,
                        contact=wf.KalkerContact(grid=(32, 32)),
                        integrator=wf.Integrator(max_step=1e-5))
        print("WALL", time.perf_counter() - start)
    """)
    out = subprocess.run(
        [sys.executable, "-c", kalker], capture_output=True, text=True, timeout=300, env=env
    )
    assert out.returncode == 0, out.stderr[-3000:]
    wall = float(out.stdout.split("WALL")[1])
    env["WHEELFLAT_MAX_RUN_TIME"] = f"{2.5 * max(wall, 0.2)}s"
    out = subprocess.run(
        [sys.executable, "-c", kalker], capture_output=True, text=True, timeout=300, env=env
    )
    assert out.returncode == 0, out.stderr[-3000:]
    env["WHEELFLAT_MAX_RUN_TIME"] = f"{0.4 * wall}s"
    out = subprocess.run(
        [sys.executable, "-c", kalker], capture_output=True, text=True, timeout=300, env=env
    )
    assert out.returncode != 0 and "for the first" in out.stderr, out.stderr[-3000:]
    env["WHEELFLAT_MAX_RUN_TIME"] = "soon"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env
    )
    assert out.returncode != 0 and "WHEELFLAT_MAX_RUN_TIME" in out.stderr
