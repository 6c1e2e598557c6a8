"""The reproduction pipeline on a reduced study: outputs, the paper's findings, caching, atomicity.

The paper's qualitative findings are checked on the data the pipeline generates (fewer speeds and
a coarser contact table than the full run, same 50 x 50 contact grid and the same models).
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from wheelflat_rs import reproduce as rp
from wheelflat_rs.reproduce import MARKER, ReproduceConfig, reproduce

pytestmark = pytest.mark.slow

SPEEDS = [20.0, 40.0, 70.0, 100.0, 140.0, 180.0]
FIGURES = [
    "fig02_irregularity.png",
    "fig05_approach_100kN.png",
    "fig06_table_fresh.png",
    "fig07_table_rounded.png",
    "fit_a_K.png",
    "fig08_force_50kmh.png",
    "fig09_peak_force.png",
    "fig10_relative_error.png",
    "fig11_force_histories.png",
]
DATA = [f.replace(".png", ".csv") for f in FIGURES]
# Figures drawn from the data of another figure (no CSV of their own).
MAPS = ["fig06_map_fresh.png", "fig07_map_rounded.png"]


def _config(out, **kw):
    base = dict(
        out=out,
        quick=True,
        with_kalker=None,
        kalker_speeds_kmh=[40.0],
        jobs=2,
        speeds_kmh=SPEEDS,
        positions=np.linspace(-0.06, 0.06, 41),
        forces=np.geomspace(10e3, 250e3, 6),
        verbose=False,
        progress=False,
    )
    base.update(kw)
    return ReproduceConfig(**base)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("repro")
    out = root / "out"
    summary = reproduce(_config(out))
    return root, out, summary


def _rows(path):
    with open(path, encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_every_figure_and_its_data_is_written(run):
    root, out, summary = run
    for f in FIGURES + MAPS:
        assert (out / "figures" / f).stat().st_size > 5000, f
    for f in DATA:
        rows = _rows(out / "data" / f)
        assert len(rows) > 5, f
    assert (out / MARKER).is_file()
    assert json.loads((out / "summary.json").read_text())["checks"] == summary["checks"]
    # nothing half-written is left beside the output
    assert sorted(p.name for p in root.iterdir()) == ["out"]


def test_report_shows_figures_parameters_key_numbers_and_timings(run):
    _, out, summary = run
    text = (out / "report.md").read_text()
    for f in FIGURES + MAPS:
        assert f"(figures/{f})" in text
    for section in (
        "## Where this run differs from the paper",
        "## The paper's findings, checked",
        "## Key numbers",
        "## Parameters used",
        "## Time of each step",
    ):
        assert section in text
    assert "Reconstructions" in text and "estimate" in text and "standard" in text
    # the key numbers: the largest relative error and its speed, for each flat and case
    for key in ("fresh/A", "rounded/A", "fresh/B", "rounded/B"):
        v = summary["sweep_findings"][key]
        assert f"| {key} | {v['max_abs_error_pct']:+.1f} % | " in text
        assert v["speed_max_abs_error_kmh"] in SPEEDS
    for step in summary["steps"]:
        assert step["name"] in text


def test_relative_error_csv_is_eq11_of_the_peak_csv(run):
    _, out, _ = run
    peaks = {}
    for r in _rows(out / "data" / "fig09_peak_force.csv"):
        peaks[(r["case"], r["flat"], r["contact"], float(r["speed_kmh"]))] = float(
            r["peak_force_kN"]
        )
    rows = _rows(out / "data" / "fig10_relative_error.csv")
    assert len(rows) == 2 * 2 * len(SPEEDS)
    for r in rows:
        key = (r["case"], r["flat"])
        v = float(r["speed_kmh"])
        h, nh = peaks[(*key, "hertz", v)], peaks[(*key, "table", v)]
        assert float(r["error_pct"]) == pytest.approx((h - nh) / nh * 100, rel=1e-9)


def test_fitted_exponent_is_hertz_away_from_the_flat_and_near_one_on_the_fresh_flat(run):
    _, out, summary = run
    tf = summary["table_findings"]
    for kind in ("fresh", "rounded", "intermediate"):
        assert abs(tf[kind]["a_far_min"] - 1.5) < 0.01, kind
        assert abs(tf[kind]["a_far_max"] - 1.5) < 0.01, kind
    # the centred fresh flat is in complete contact: a close to 1, far below Hertz
    assert tf["fresh"]["a_centre"] < 1.2
    # independently of the summary: from the written fit data
    rows = _rows(out / "data" / "fit_a_K.csv")
    s = np.array([float(r["s_mm"]) for r in rows])
    a = np.array([float(r["a_fresh"]) for r in rows])
    assert a[np.argmin(np.abs(s))] == pytest.approx(tf["fresh"]["a_centre"])
    # beyond the flat's support plus the largest contact half-length (about 10 mm at 250 kN)
    assert np.all(np.abs(a[np.abs(s) >= 25.0 + 12.0] - 1.5) < 0.01)


def test_flat_edge_contact_is_softer_than_hertz(run):
    _, out, summary = run
    rows = _rows(out / "data" / "fig05_approach_100kN.csv")
    s = np.array([float(r["s_mm"]) for r in rows])
    hz = float(rows[0]["approach_hertz_um"])
    for kind in ("fresh", "rounded"):
        d = np.array([float(r[f"approach_{kind}_um"]) for r in rows])
        # far from the flat the table is Hertz
        assert np.allclose(d[np.abs(s) >= 50.0], hz, rtol=5e-3), kind
        # somewhere on the flat, off its centre, the contact is softer than Hertz
        on = (np.abs(s) > 3.0) & (np.abs(s) < 45.0)
        assert d[on].max() > 1.01 * hz, kind


def test_hertz_overestimates_the_peak_for_most_speeds(run):
    _, _, summary = run
    sf = summary["sweep_findings"]
    assert sf["overall_fraction_hertz_higher"] > 0.5
    assert summary["checks"]["hertz_overestimates_most_speeds"]["holds"]


def test_models_agree_away_from_the_impact(run):
    _, out, summary = run
    ha = summary["history_agreement"]
    for key, v in ha.items():
        assert v["outside_diff"] < 0.05, key
        assert v["outside_diff"] < v["impact_diff"], key
    # and before the flat reaches the contact the histories are those of the static load
    rows = _rows(out / "data" / "fig11_force_histories.csv")
    first = {}
    for r in rows:
        first.setdefault((r["case"], r["flat"], r["contact"]), float(r["force_flat_wheel_kN"]))
    for v in first.values():
        assert v == pytest.approx(100.0, rel=2e-3)


def test_second_run_reuses_tables_and_gives_the_same_numbers(run):
    root, out, summary = run
    again = reproduce(_config(out))
    assert all(t["reused"] for t in again["tables"].values())
    assert again["peaks_kN"] == summary["peaks_kN"]
    assert again["table_findings"] == summary["table_findings"]
    assert sorted(p.name for p in root.iterdir()) == ["out"]


def test_failure_leaves_the_previous_output_untouched(run, monkeypatch):
    root, out, _ = run
    before = (out / "report.md").read_text()
    calls = {"n": 0}
    real = rp._run_parallel

    def failing(jobs, fn, workers, desc, progress):
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("simulated failure in the speed sweep")
        return real(jobs, fn, workers, desc, progress)

    monkeypatch.setattr(rp, "_run_parallel", failing)
    with pytest.raises(RuntimeError, match="simulated failure"):
        reproduce(_config(out))
    assert (out / "report.md").read_text() == before
    assert sorted(p.name for p in root.iterdir()) == ["out"]


def test_bad_settings_fail_before_anything_is_written(tmp_path):
    with pytest.raises(ValueError, match="speeds_kmh"):
        reproduce(_config(tmp_path / "o", speeds_kmh=[50.0, -10.0]))
    with pytest.raises(ValueError, match="forces"):
        reproduce(_config(tmp_path / "o", forces=[1e5]))
    assert list(tmp_path.iterdir()) == []


def test_kalker_curve_when_the_build_has_it(run):
    _, out, summary = run
    if not rp.kalker_available():
        assert not summary["settings"]["kalker"]
        assert "not available in this build" in (out / "report.md").read_text()
        return
    rows = _rows(out / "data" / "fig10_relative_error.csv")
    at40 = [r for r in rows if float(r["speed_kmh"]) == 40.0]
    assert len(at40) == 4
    failed = {(f["case"], f["flat"]) for f in summary["kalker_failures"]}
    for r in at40:
        fk, ft = float(r["peak_kalker_kN"]), float(r["peak_table_kN"])
        if (r["case"], r["flat"]) in failed:
            assert np.isnan(fk)
            continue
        assert float(r["error_table_vs_kalker_pct"]) == pytest.approx((ft - fk) / fk * 100)
        # the table-and-fit shortcut and the exact in-loop solve: the same physics
        assert abs(ft - fk) / fk < 0.2
    assert "in-loop Kalker" in (out / "report.md").read_text()


def test_table_cache_by_content_hash(tmp_path):
    from wheelflat_rs import FreshFlat

    flat = FreshFlat(length=0.05)
    pos, forces = [-0.04, 0.0, 0.04], [50e3, 100e3]
    cache = tmp_path / "cache"
    t1, name, reused = rp.get_table(
        flat, pos, forces, (50, 50), cache_dirs=[cache], store_dir=cache
    )
    assert not reused and (cache / name).is_file()
    t2, name2, reused = rp.get_table(
        flat, pos, forces, (50, 50), cache_dirs=[cache], store_dir=None
    )
    assert reused and name2 == name
    assert np.array_equal(t1.approach, t2.approach)
    # anything that changes the table changes its name
    _, other, _ = rp.get_table(
        flat, pos, [50e3, 120e3], (50, 50), cache_dirs=[cache], store_dir=None
    )
    assert other != name
    _, other, _ = rp.get_table(
        FreshFlat(length=0.04), pos, forces, (50, 50), cache_dirs=[cache], store_dir=None
    )
    assert other != name
    # a damaged file under the right name is recomputed, not used
    (cache / name).write_bytes(b"not a table")
    with pytest.warns(UserWarning, match="not a .npz archive"):
        t3, _, reused = rp.get_table(
            flat, pos, forces, (50, 50), cache_dirs=[cache], store_dir=None
        )
    assert not reused and np.array_equal(t3.approach, t1.approach)


def test_reproduce_command_end_to_end(tmp_path, capsys):
    from wheelflat_rs.cli import main

    out = tmp_path / "wheelflat-out"
    argv = ["reproduce", "--quick", "--speeds", "50,100", "--no-kalker", "--out", str(out)]
    assert main([*argv, "--jobs", "2"]) == 0
    captured = capsys.readouterr()
    assert captured.out.strip() == str(out / "report.md")
    # progress and step times on stderr
    assert "contact tables" in captured.err and "done in" in captured.err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["speeds_kmh"] == [50.0, 100.0]
    assert summary["settings"]["quick"] and not summary["settings"]["kalker"]
    assert not any(t["reused"] for t in summary["tables"].values())
    # the same command again reuses the tables from the previous output
    assert main([*argv, "--quiet"]) == 0
    again = json.loads((out / "summary.json").read_text())
    assert all(t["reused"] for t in again["tables"].values())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["wheelflat-out"]
