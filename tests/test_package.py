"""The package imports and exposes its error hierarchy."""

import wheelflat_rs as wf


def test_version_and_errors():
    assert isinstance(wf.__version__, str) and wf.__version__.count(".") == 2
    assert issubclass(wf.ConvergenceError, wf.WheelflatError)
    assert issubclass(wf.PcaTooSmallError, wf.WheelflatError)
    assert issubclass(wf.IntegrationError, wf.WheelflatError)
    assert issubclass(wf.WheelflatError, Exception)


def _import_with_simd(value):
    import os
    import subprocess
    import sys

    env = dict(os.environ, WHEELFLAT_SIMD=value)
    code = "import wheelflat_rs._core as c; print(c.SIMD_LEVEL)"
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)


def test_simd_level_can_be_forced_to_every_level_the_cpu_has():
    from wheelflat_rs import _core

    assert _core.SIMD_LEVELS[0] == "scalar"
    assert set(_core.SIMD_LEVELS) <= {"scalar", "avx2", "avx512"}
    for level in _core.SIMD_LEVELS:
        out = _import_with_simd(level)
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip() == level
    # auto picks the widest level
    assert _import_with_simd("auto").stdout.strip() == _core.SIMD_LEVELS[-1]


def test_unknown_or_missing_simd_level_stops_the_import():
    from wheelflat_rs import _core

    out = _import_with_simd("sse9")
    assert out.returncode != 0
    assert "ImportError" in out.stderr and "WHEELFLAT_SIMD" in out.stderr and "avx2" in out.stderr
    missing = [lv for lv in ("avx2", "avx512") if lv not in _core.SIMD_LEVELS]
    for level in missing:
        out = _import_with_simd(level)
        assert out.returncode != 0 and "does not have" in out.stderr
