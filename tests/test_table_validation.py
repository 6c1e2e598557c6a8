"""A table file is checked as a table when it is read, and the inverse ``force()`` never returns
inf or NaN; ``wheelflat simulate --table`` reports a bad file in one line."""

import json
import re

import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs.cli import main

POSITIONS = [-0.06, -0.02, 0.0, 0.06]
FORCES = [50e3, 100e3, 200e3]


@pytest.fixture(scope="module")
def table():
    return wf.contact_table(wf.FreshFlat(length=0.05), POSITIONS, FORCES)


@pytest.fixture(scope="module")
def contents(table, tmp_path_factory):
    path = tmp_path_factory.mktemp("valid") / "t.npz"
    table.save(path)
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _write(path, contents, **changes):
    arrays = {**contents, **changes}
    np.savez(path, **{k: v for k, v in arrays.items() if v is not None})
    return path


def _meta(contents, **changes):
    meta = {**json.loads(str(contents["metadata"][()])), **changes}
    return np.array(json.dumps({k: v for k, v in meta.items() if v is not None}))


def test_a_valid_table_loads_unchanged(table, contents, tmp_path):
    t = wf.ContactTable.load(_write(tmp_path / "t.npz", contents))
    for k in ("positions", "forces", "approach", "contact_area", "iterations", "solves"):
        np.testing.assert_array_equal(getattr(t, k), getattr(table, k))
    assert t.metadata == table.metadata


def _mutations(c):
    a = c["approach"]
    nan = a.copy()
    nan[1, 1] = np.nan
    neg = a.copy()
    neg[0, 0] = -1e-5
    flat_row = a.copy()
    flat_row[2, 2] = flat_row[2, 1]
    return {
        "nan approach": ({"approach": nan}, "approach"),
        "negative approach": ({"approach": neg}, "approach"),
        "transposed approach": ({"approach": a.T.copy()}, "approach.*transposed"),
        "approach not increasing in force": ({"approach": flat_row}, "approach.*increasing"),
        "approach of another size": ({"approach": a[:, :2].copy()}, "approach.*shape"),
        "inf peak pressure": (
            {"peak_pressure": np.where(a > 0, np.inf, 0.0)},
            "peak_pressure",
        ),
        "zero pca_dx": ({"pca_dx": np.zeros_like(a)}, "pca_dx"),
        "contact_area 1-D": ({"contact_area": c["contact_area"].ravel()}, "contact_area"),
        "fractional iterations": ({"iterations": c["iterations"] + 0.5}, "iterations"),
        "text solves": ({"solves": np.full(a.shape, "x")}, "solves"),
        "positions decreasing": ({"positions": c["positions"][::-1].copy()}, "positions"),
        "positions nan": ({"positions": np.array([-0.06, np.nan, 0.0, 0.06])}, "positions"),
        "positions 2-D": ({"positions": c["positions"][None, :]}, "positions"),
        "negative forces": ({"forces": -c["forces"][::-1]}, "forces"),
        "forces decreasing": ({"forces": c["forces"][::-1].copy()}, "forces"),
        "no forces": ({"forces": None}, "forces"),
        "no approach": ({"approach": None}, "approach"),
        "metadata a list": ({"metadata": np.array(json.dumps([1, 2]))}, "metadata"),
        "metadata not JSON": ({"metadata": np.array("{format")}, "metadata"),
        "metadata an array of texts": ({"metadata": np.array(["{}", "{}"])}, "metadata"),
        "no flat": ({"metadata": _meta(c, flat=None)}, "flat"),
        "no material": ({"metadata": _meta(c, material=None)}, "material"),
        "grid of three": ({"metadata": _meta(c, grid=[50, 50, 1])}, "grid"),
        "grid of floats": ({"metadata": _meta(c, grid=[50.5, 50])}, "grid"),
        "another format": ({"metadata": _meta(c, format="other/9")}, "format"),
    }


CASES = [
    "nan approach",
    "negative approach",
    "transposed approach",
    "approach not increasing in force",
    "approach of another size",
    "inf peak pressure",
    "zero pca_dx",
    "contact_area 1-D",
    "fractional iterations",
    "text solves",
    "positions decreasing",
    "positions nan",
    "positions 2-D",
    "negative forces",
    "forces decreasing",
    "no forces",
    "no approach",
    "metadata a list",
    "metadata not JSON",
    "metadata an array of texts",
    "no flat",
    "no material",
    "grid of three",
    "grid of floats",
    "another format",
]


def test_every_case_is_listed(contents):
    assert sorted(_mutations(contents)) == sorted(CASES)


@pytest.mark.parametrize("case", CASES)
def test_an_invalid_array_or_record_is_a_value_error_naming_it(contents, tmp_path, case):
    changes, field = _mutations(contents)[case]
    path = _write(tmp_path / "bad.npz", contents, **changes)
    with pytest.raises(ValueError, match=field) as info:
        wf.ContactTable.load(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    ("kind", "reason"),
    [
        ("truncated", "truncated"),
        ("empty", "empty"),
        ("npy", r"\.npy"),
        ("text", "not a .npz"),
        ("list metadata", "metadata"),
        ("no arrays", "approach"),
        ("no flat", "flat"),
    ],
)
def test_simulate_reports_a_bad_table_file_in_one_line(contents, tmp_path, capsys, kind, reason):
    path = tmp_path / "bad.npz"
    good = tmp_path / "good.npz"
    _write(good, contents)
    if kind == "truncated":
        raw = good.read_bytes()
        path.write_bytes(raw[: len(raw) // 2])
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "npy":
        path = tmp_path / "bad.npy"
        np.save(path, contents["approach"])
    elif kind == "text":
        path.write_text("s,F,approach\n0,1,2\n")
    elif kind == "list metadata":
        _write(path, contents, metadata=np.array(json.dumps([contents["forces"].tolist()])))
    elif kind == "no arrays":
        np.savez(path, metadata=contents["metadata"])
    else:
        _write(path, contents, metadata=_meta(contents, flat=None))
    capsys.readouterr()
    argv = ["simulate", "--speed", "100", "--contact", "table", "--table", str(path)]
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert str(path) in err
    assert re.search(reason, err)


# -- force(): finite or an error ------------------------------------------------------------


@pytest.mark.parametrize("method", ["fit", "interp"])
def test_force_beyond_the_float_range_is_an_error_not_inf_or_nan(table, method):
    for s in (0.0, -0.02, 0.03, 0.06):
        with pytest.raises(ValueError, match="approach"):
            table.force(1e300, s, method=method)
        with pytest.raises(ValueError, match="approach"):
            table.force([1e-4, 1e300], [s, s], method=method)


@pytest.mark.parametrize("method", ["fit", "interp"])
def test_force_far_beyond_the_table_is_extrapolated_finitely(table, method):
    # Far beyond the tabulated approaches but inside the float range: the power law, finite
    # and growing. At a table position the overflowing neighbour column does not count.
    d = np.array([1e-3, 1e-1, 1e1, 1e50, 1e150])
    for s in POSITIONS:
        f = np.asarray(table.force(d, s, method=method, outside="nearest"))
        assert np.all(np.isfinite(f)) and np.all(np.diff(f) > 0), (s, f)
    # the node at s = 0 beside the Hertz column at 0.06 m, which overflows first
    assert np.isfinite(table.force(1e200, 0.0, method="interp"))
    # tiny approaches: tiny, finite forces
    tiny = np.asarray(table.force([5e-324, 1e-300], 0.01, method=method))
    assert np.all(np.isfinite(tiny)) and np.all(tiny >= 0)
