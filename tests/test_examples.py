"""The scripts of examples/ and the Python code blocks of README.md and docs/index.md run and do
what they say.

Every ``examples/*.py`` is found by glob (a new example is tested without touching this file) and
run in a subprocess with ``--quick``, its working and temp directory a fresh folder. Each must
exit 0, have a docstring, print something, and every file it reports with a ``wrote PATH`` line
must exist (a ``.png`` must be a PNG). The examples listed in ``CHECKS`` are checked further on
what they promise.
"""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _run(args: list[str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {
        **os.environ,
        "MPLBACKEND": "Agg",
        "TMPDIR": str(cwd),
        "WHEELFLAT_EXAMPLES_QUICK": "1",
    }
    env.pop("PYTHONPATH", None)
    return subprocess.run(
        [sys.executable, *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def _written(stdout: str) -> list[Path]:
    return [Path(m) for m in re.findall(r"^wrote (\S+)", stdout, flags=re.MULTILINE)]


def _check_hertz_vs_kalker(out: str, files: list[Path]) -> None:
    assert re.search(r"Hertz \(round wheel\): approach [\d.]+ um", out)
    rows = re.findall(r"^\s+(-?[\d.]+)\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+[\d.]+\s+[\d.]+$", out, re.M)
    assert len(rows) >= 2, out


def _check_contact_table(out: str, files: list[Path]) -> None:
    assert [f.suffix for f in files] == [".npz"]
    assert "loaded table equals the saved one" in out
    assert re.search(r"K_H = [\d.e+]+ N/m\^1.5", out)


def _check_single_run(out: str, files: list[Path]) -> None:
    assert [f.suffix for f in files] == [".png"]
    peak = re.search(r"peak contact force:\s+([\d.]+) kN", out)
    assert peak and 100.0 < float(peak.group(1)) < 1000.0, out


def _check_speed_sweep(out: str, files: list[Path]) -> None:
    (csv,) = files
    df = pd.read_csv(csv)
    speeds = [30.0, 60.0, 90.0]  # the --quick speeds (km/h)
    assert df["speed_kmh"].tolist() == speeds  # one row per speed
    assert {"peak_hertz_kN", "peak_table_kN", "relative_error"} <= set(df.columns)
    assert (df["peak_hertz_kN"] > 100.0).all() and (df["peak_table_kN"] > 100.0).all()


def _check_dask_study(out: str, files: list[Path]) -> None:
    assert re.search(r"^4 runs on 2 Dask workers", out, re.M), out
    store = re.search(r"^results stored in (\S+)", out, re.M)
    assert store
    df = pd.read_parquet(store.group(1))
    assert len(df) == 4 and df["peak_force"].gt(100e3).all()


CHECKS = {
    "hertz_vs_kalker": _check_hertz_vs_kalker,
    "contact_table": _check_contact_table,
    "single_run": _check_single_run,
    "speed_sweep": _check_speed_sweep,
    "dask_study": _check_dask_study,
}


def test_examples_found():
    assert {p.stem for p in EXAMPLES} >= set(CHECKS)


@pytest.mark.slow
@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example(script: Path, tmp_path: Path):
    doc = ast.get_docstring(ast.parse(script.read_text(encoding="utf-8")))
    assert doc and len(doc.split()) >= 10, f"{script.name} needs a docstring saying what it shows"
    res = _run([str(script), "--quick"], tmp_path)
    assert res.returncode == 0, f"{script.name} failed:\n{res.stdout}\n{res.stderr}"
    assert res.stdout.strip(), f"{script.name} printed nothing"
    files = _written(res.stdout)
    for f in files:
        assert f.is_file() and f.stat().st_size > 0, f"{script.name}: {f} not written"
        assert tmp_path in f.resolve().parents, f"{script.name} wrote {f} outside its folder"
        if f.suffix == ".png":
            assert f.read_bytes()[:8] == PNG_MAGIC, f"{f} is not a PNG"
    check = CHECKS.get(script.stem)
    if check is not None:
        check(res.stdout, files)


DOC_PAGES = ("README.md", "docs/index.md")


def _blocks(page: str) -> list[str]:
    text = (ROOT / page).read_text(encoding="utf-8")
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL)


BLOCKS = [(page, k) for page in DOC_PAGES for k in range(len(_blocks(page)))]


def test_readme_has_python_example():
    assert _blocks("README.md"), "README.md has no ```python block"


@pytest.mark.slow
@pytest.mark.parametrize(("page", "k"), BLOCKS, ids=[f"{p}-{k}" for p, k in BLOCKS])
def test_doc_block(page: str, k: int, tmp_path: Path):
    code = _blocks(page)[k]
    (tmp_path / "block.py").write_text(code, encoding="utf-8")
    res = _run(["block.py"], tmp_path)
    assert res.returncode == 0, f"{page} block {k} failed:\n{code}\n{res.stderr}"
    assert res.stdout.strip(), f"{page} block {k} printed nothing"
    for name in re.findall(r"savefig\(\"([^\"]+)\"\)", code):
        assert (tmp_path / name).read_bytes()[:8] == PNG_MAGIC, f"{page} block {k}: {name}"


def _shell_blocks(page: str) -> list[str]:
    text = (ROOT / page).read_text(encoding="utf-8")
    return re.findall(r"^```sh\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL)


@pytest.mark.slow
def test_readme_command_line_example(tmp_path: Path):
    """The README's ```sh block, line by line as a user types it, with this Python's
    ``wheelflat``; every file it names with --out or --plot is written."""
    blocks = _shell_blocks("README.md")
    assert blocks, "README.md has no ```sh block"
    bindir = Path(sys.executable).parent
    env = {**os.environ, "MPLBACKEND": "Agg", "PATH": f"{bindir}{os.pathsep}{os.environ['PATH']}"}
    env.pop("PYTHONPATH", None)
    for block in blocks:
        for line in block.splitlines():
            cmd = line.split("#", 1)[0].strip()
            if not cmd:
                continue
            assert cmd.startswith("wheelflat "), cmd
            res = subprocess.run(
                ["bash", "-c", cmd],
                cwd=tmp_path,
                env=env,
                capture_output=True,
                text=True,
                timeout=600,
            )
            assert res.returncode == 0, f"{cmd}\n{res.stderr}"
            for name in re.findall(r"--(?:out|plot) (\S+)", cmd):
                assert (tmp_path / name).stat().st_size > 0, f"{cmd}: {name}"
                if name.endswith(".png"):
                    assert (tmp_path / name).read_bytes()[:8] == PNG_MAGIC, name
                if name.endswith(".csv"):
                    assert len(pd.read_csv(tmp_path / name)) > 1, name
