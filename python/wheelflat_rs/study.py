"""Parameter studies: a description of many runs, its TOML form, and its expansion into runs.

A study is a set of *parameters*, each with a dotted name, combined three ways:

- ``fixed``: one value for every run;
- ``grid``: a list of values per parameter, all combinations taken (cartesian product, the first
  parameter in the file varying slowest);
- ``monte_carlo``: ``samples`` random draws per grid point from a distribution per parameter,
  reproducible from ``seed``.

Parameter names: ``speed_kmh``, ``contact``, ``integrator``, ``track.preset`` (``"case_a"``,
``"case_b"`` or a track TOML path, relative to the study file), ``vehicle.preset``
(``"default"``), ``flat.type`` (``"fresh"``, ``"rounded"``, ``"cosine"``, ...),
``flat.<argument>`` (e.g. ``flat.length``, ``flat.depth``), ``track.<field>``,
``track.<section>.<field>`` and ``vehicle.<field>`` (overrides of the chosen track's and
vehicle's fields), ``simulate.<argument>`` (extra keyword arguments of
:func:`wheelflat_rs.simulate`), and ``table.<argument>`` (settings of the contact table used by
``contact = "table"``). In TOML the groups are sub-tables::

    [study]
    name = "fresh flat, case A"
    chunk_size = 8

    [fixed]
    contact = "hertz"
    track.preset = "case_a"
    flat.type = "fresh"

    [grid]
    speed_kmh = [30.0, 50.0, 80.0]
    flat.length = [0.04, 0.06]

    [grid.track.railpad]
    stiffness = [1.0e8, 5.0e8]

    [monte_carlo]
    samples = 20
    seed = 7
    vehicle.static_load = { dist = "normal", mean = 1.0e5, std = 2.0e3 }

Every run gets a stable id: the first 16 hex digits of the SHA-256 of its parameters in a
canonical JSON form (sorted names, numbers as exact float reprs), so the same run has the same id
in any later expansion, on any machine; results stores use it to skip finished runs on resume.

Monte Carlo draws use one numpy ``Generator`` per parameter, seeded from ``(seed, crc32(name))``:
adding a parameter does not change the others' draws, and raising ``samples`` keeps the earlier
samples.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Run", "Study", "load_study", "run_id"]

#: Parameter names that stand alone.
SCALAR_PARAMETERS = ("speed_kmh", "contact", "integrator")
#: Parameter groups whose members are free-form names (validated where they are used).
GROUPS = ("flat", "track", "vehicle", "simulate", "table")
NESTED_GROUPS = ("track", "vehicle")
#: Values every run gets unless the study says otherwise.
DEFAULTS: dict[str, Any] = {
    "track.preset": "case_a",
    "vehicle.preset": "default",
    "flat.type": "fresh",
    "contact": "hertz",
    "integrator": "rk45",
}

_SECTIONS = ("study", "fixed", "grid", "monte_carlo")
_STUDY_KEYS = ("name", "description", "chunk_size")
_DISTRIBUTIONS = {
    "normal": ("mean", "std"),
    "lognormal": ("median", "sigma"),
    "uniform": ("low", "high"),
    "choice": ("values",),
}


def _canonical(value: Any) -> Any:
    """A JSON-ready form of ``value`` whose serialisation is the same for equal parameters."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, int | float):
        # 50 and 50.0 are the same speed: hash every number as a float, exactly (repr round-trips).
        f = float(value)
        if not math.isfinite(f):
            return repr(f)
        return f
    if isinstance(value, Mapping):
        return {str(k): _canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, list | tuple | np.ndarray):
        return [_canonical(v) for v in value]
    raise TypeError(f"cannot hash a run parameter of type {type(value).__name__}: {value!r}")


def run_id(params: Mapping[str, Any], context: str = "") -> str:
    """The stable id of a run: a content hash of its parameters (and of a context fingerprint)."""
    text = json.dumps(
        {"params": _canonical(params), "context": context},
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Run:
    """One simulation: its id, its position in the study and its parameters (plain values).

    ``needs`` names the shared objects (e.g. contact tables, by content hash) the run uses.
    """

    run_id: str
    index: int
    params: dict[str, Any]
    needs: tuple[str, ...] = ()


@dataclass(frozen=True)
class Distribution:
    """A parameter's scatter for Monte Carlo sampling."""

    name: str
    dist: str
    args: dict[str, Any]

    def draw(self, seed: int, samples: int) -> list[Any]:
        rng = np.random.default_rng([seed, zlib.crc32(self.name.encode())])
        a = self.args
        if self.dist == "normal":
            out = rng.normal(a["mean"], a["std"], samples)
        elif self.dist == "lognormal":
            out = a["median"] * np.exp(rng.normal(0.0, a["sigma"], samples))
        elif self.dist == "uniform":
            out = rng.uniform(a["low"], a["high"], samples)
        else:
            idx = rng.integers(0, len(a["values"]), samples)
            return [a["values"][i] for i in idx]
        return [float(v) for v in out]


@dataclass
class Study:
    """A parameter study: fixed values, a grid and Monte Carlo scatter (see the module docs)."""

    fixed: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list[Any]] = field(default_factory=dict)
    monte_carlo: dict[str, Distribution] = field(default_factory=dict)
    samples: int = 0
    seed: int = 0
    name: str = ""
    description: str = ""
    chunk_size: int | None = None
    base_dir: Path | None = None

    def __post_init__(self) -> None:
        for section in ("fixed", "grid", "monte_carlo"):
            for key in getattr(self, section):
                _check_name(key, section)
        seen: dict[str, str] = {}
        for section in ("fixed", "grid", "monte_carlo"):
            for key in getattr(self, section):
                if key in seen:
                    raise ValueError(
                        f"parameter {key!r} is given in both [{seen[key]}] and [{section}]"
                    )
                seen[key] = section
        for key, values in self.grid.items():
            if not isinstance(values, list) or not values:
                raise ValueError(f"grid.{key} must be a non-empty list of values, got {values!r}")
        if self.monte_carlo and self.samples < 1:
            raise ValueError(
                f"monte_carlo.samples must be a positive integer, got {self.samples!r}"
            )
        if self.chunk_size is not None and (
            not isinstance(self.chunk_size, int) or self.chunk_size < 1
        ):
            raise ValueError(
                f"study.chunk_size must be a positive integer, got {self.chunk_size!r}"
            )

    def __len__(self) -> int:
        n = math.prod(len(v) for v in self.grid.values())
        return n * (self.samples if self.monte_carlo else 1)

    def points(self) -> Iterable[dict[str, Any]]:
        """The parameters of every run, in study order (defaults, fixed, grid point, sample)."""
        names = list(self.grid)
        draws = {
            name: d.draw(self.seed, self.samples) for name, d in sorted(self.monte_carlo.items())
        }
        n_samples = self.samples if self.monte_carlo else 1
        for combo in itertools.product(*(self.grid[n] for n in names)):
            for s in range(n_samples):
                p = dict(DEFAULTS)
                p.update(self.fixed)
                p.update(zip(names, combo, strict=True))
                if self.monte_carlo:
                    p["sample"] = s
                    for name, values in draws.items():
                        p[name] = values[s]
                if self.base_dir is not None and _is_path(p.get("track.preset")):
                    p["track.preset"] = str((self.base_dir / p["track.preset"]).resolve())
                yield p

    def runs(self, context: str = "") -> list[Run]:
        """The study expanded into runs with stable ids (``context`` is hashed into every id)."""
        out = []
        for i, p in enumerate(self.points()):
            out.append(Run(run_id(p, context), i, p))
        ids = [r.run_id for r in out]
        if len(set(ids)) != len(ids):
            raise ValueError("the study has repeated runs (the same parameters twice)")
        return out


def _is_path(value: Any) -> bool:
    return isinstance(value, str) and value.endswith(".toml")


def _check_name(key: str, section: str) -> None:
    head, _, rest = key.partition(".")
    if key == "sample":
        raise ValueError(f"{section}.sample: 'sample' is reserved for the Monte Carlo index")
    if rest:
        # Track and vehicle parameters are nested (track.railpad.stiffness); the others are flat.
        if head not in GROUPS or ("." in rest and head not in NESTED_GROUPS):
            raise ValueError(
                f"unknown parameter '{section}.{key}': a dotted name must be "
                f"<group>.<name> with group one of {', '.join(GROUPS)} "
                f"(<group>.<section>.<name> for {', '.join(NESTED_GROUPS)})"
            )
    elif key not in SCALAR_PARAMETERS:
        raise ValueError(
            f"unknown parameter '{section}.{key}': expected one of "
            f"{', '.join(SCALAR_PARAMETERS)} or <group>.<name> with group one of "
            f"{', '.join(GROUPS)}"
        )


def _is_leaf(value: Any, leaf_tables: bool) -> bool:
    return not isinstance(value, dict) or (leaf_tables and "dist" in value)


def _flatten(section: str, table: Mapping[str, Any], *, leaf_tables: bool) -> dict[str, Any]:
    """``{"track": {"railpad": {"stiffness": x}}}`` -> ``{"track.railpad.stiffness": x}``.

    With ``leaf_tables`` a table holding ``dist`` is a value (a Monte Carlo distribution).
    """
    out: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if _is_leaf(value, leaf_tables):
            out[prefix] = value
            return
        head = prefix.partition(".")[0]
        if head not in GROUPS:
            raise ValueError(
                f"unknown parameter group '{section}.{prefix}' "
                f"(expected one of {', '.join(GROUPS)})"
            )
        for sub, v in value.items():
            walk(f"{prefix}.{sub}", v)

    for key, value in table.items():
        walk(key, value)
    return out


def _parse_distribution(name: str, spec: Any) -> Distribution:
    where = f"monte_carlo.{name}"
    if not isinstance(spec, dict) or "dist" not in spec:
        raise ValueError(
            f"{where} must be a table with a 'dist' key ({', '.join(_DISTRIBUTIONS)}), got {spec!r}"
        )
    dist = spec["dist"]
    if dist not in _DISTRIBUTIONS:
        raise ValueError(f"{where}.dist = {dist!r}: expected one of {', '.join(_DISTRIBUTIONS)}")
    needed = _DISTRIBUTIONS[dist]
    for key in spec:
        if key != "dist" and key not in needed:
            raise ValueError(
                f"unknown key {where}.{key!r} for dist = {dist!r} (expected {', '.join(needed)})"
            )
    args = {}
    for key in needed:
        if key not in spec:
            raise ValueError(f"{where}: dist = {dist!r} needs {key!r}")
        args[key] = spec[key]
    if dist == "choice":
        if not isinstance(args["values"], list) or not args["values"]:
            raise ValueError(f"{where}.values must be a non-empty list, got {args['values']!r}")
    else:
        for key, v in args.items():
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"{where}.{key} must be a finite number, got {v!r}")
        scale = {"normal": "std", "lognormal": "sigma"}.get(dist)
        if scale and args[scale] < 0:
            raise ValueError(f"{where}.{scale} must be >= 0, got {args[scale]!r}")
        if dist == "lognormal" and args["median"] <= 0:
            raise ValueError(f"{where}.median must be > 0, got {args['median']!r}")
        if dist == "uniform" and not args["low"] <= args["high"]:
            raise ValueError(
                f"{where}: low must be <= high, got low={args['low']!r}, high={args['high']!r}"
            )
    return Distribution(name, dist, args)


def study_from_dict(doc: Mapping[str, Any], base_dir: Path | None = None) -> Study:
    """Build a :class:`Study` from a parsed TOML document (see the module docs for the layout)."""
    for key in doc:
        if key not in _SECTIONS:
            raise ValueError(
                f"unknown section {key!r} in the study (expected {', '.join(_SECTIONS)})"
            )
    head = dict(doc.get("study", {}))
    for key in head:
        if key not in _STUDY_KEYS:
            raise ValueError(f"unknown key study.{key!r} (expected {', '.join(_STUDY_KEYS)})")
    fixed = _flatten("fixed", doc.get("fixed", {}), leaf_tables=False)
    grid = _flatten("grid", doc.get("grid", {}), leaf_tables=False)
    mc_doc = dict(doc.get("monte_carlo", {}))
    samples = mc_doc.pop("samples", None)
    seed = mc_doc.pop("seed", 0)
    mc = {
        name: _parse_distribution(name, spec)
        for name, spec in _flatten("monte_carlo", mc_doc, leaf_tables=True).items()
    }
    if mc and samples is None:
        raise ValueError("monte_carlo.samples is required when parameters are scattered")
    if samples is not None and (isinstance(samples, bool) or not isinstance(samples, int)):
        raise ValueError(f"monte_carlo.samples must be a positive integer, got {samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"monte_carlo.seed must be a non-negative integer, got {seed!r}")
    return Study(
        fixed=fixed,
        grid=grid,
        monte_carlo=mc,
        samples=samples or 0,
        seed=seed,
        name=head.get("name", ""),
        description=head.get("description", ""),
        chunk_size=head.get("chunk_size"),
        base_dir=base_dir,
    )


def load_study(path: str | Path) -> Study:
    """Read a study TOML file; unknown sections, keys and parameters raise ``ValueError``."""
    path = Path(path)
    with path.open("rb") as f:
        doc = tomllib.load(f)
    return study_from_dict(doc, base_dir=path.parent)


def grid_runs(
    fixed: Mapping[str, Any], grid: Mapping[str, Sequence[Any]], context: str = ""
) -> list[Run]:
    """Runs of a plain grid (no name checks): ``fixed`` merged with every grid combination."""
    names = list(grid)
    out = []
    for i, combo in enumerate(itertools.product(*(grid[n] for n in names))):
        p = dict(fixed)
        p.update(zip(names, combo, strict=True))
        out.append(Run(run_id(p, context), i, p))
    return out
