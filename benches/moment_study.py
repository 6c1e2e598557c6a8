"""The numbers behind docs/dynamics.md's section on the track outputs: rail and sleeper bending
moments, rail shear and the wheel and axle-box accelerations under a wheel flat
(run: python benches/moment_study.py [--quick]).

Case A (``Track()``), the default wheelset, Hertz contact, RK45 with the default tolerances:

a. statics (perfect wheel at the default flat position): the rail moment and shear near the
   wheel against the elastic-foundation estimate ``Q / (4 beta) e^(-beta x) (cos - sin)``, the
   sleeper moment at its seats and centre, and the static moment under the wheel against a
   modal sum alone (the Euler-Bernoulli sine series of the same loads cut at as many terms as
   the model keeps rail modes: what the rail moment would be without the static correction);
b. a fresh 50 mm flat at 50 and 100 km/h: the peak sagging and hogging rail moment (rail 0,
   the flat wheel's) under the impact point, at the sleepers before and after it and the bay
   middle, the peak rail shear, the peak sleeper moments at the seat and centre (over all
   sleepers), the peak wheel and axle-box accelerations, against the rail modes kept
   (``rail_max_frequency`` 2, 3, 5, 8, 12 kHz, sleepers at their default 3 kHz) and the
   sleeper modes kept (``Sleeper(max_frequency=...)`` 1.5, 3, 6, 12 kHz, rail at its default
   5 kHz), with the relative change from the finest of each series;
c. the output-step sensitivity of the peaks (1e-5 s, the default, against 5e-6 s).

Full run about 17 s on 2 cores (``--quick``: fewer mode counts, 50 km/h only, about 4 s).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import wheelflat_rs as wf
from wheelflat_rs.dynamics import Output, Sleeper, Track, simulate

FLAT = wf.FreshFlat(0.05)
FIELDS = (
    "rail_moment",
    "rail_shear",
    "sleeper_moment",
    "wheel_acceleration",
    "axle_box_acceleration",
)
RAIL_FREQS = (2000.0, 3000.0, 5000.0, 8000.0, 12000.0)
SLEEPER_FREQS = (1500.0, 3000.0, 6000.0, 12000.0)
DEFAULT_RAIL, DEFAULT_SLEEPER = 5000.0, 3000.0


def track(f_rail: float, f_sleeper: float) -> Track:
    return Track(rail_max_frequency=f_rail, sleeper=Sleeper(max_frequency=f_sleeper))


def probe_positions(tr: Track) -> dict[str, float]:
    """The rail positions read: the flat's meeting point, the sleepers before and after it, the
    bay middle between them and the next bay middle (m)."""
    xf = tr.default_flat_position()
    sleepers = (np.arange(tr.n_bays) + 0.5) * tr.sleeper_spacing
    before = float(sleepers[sleepers <= xf].max())
    after = float(sleepers[sleepers > xf].min())
    return {
        "sleeper before": before,
        "bay middle": 0.5 * (before + after),
        "impact point": xf,
        "sleeper after": after,
        "next middle": after + 0.5 * tr.sleeper_spacing,
    }


def sine_series_moment(length: float, x: float, loads: list[tuple[float, float]], n: int):
    """Bending moment (N m, sagging positive) at ``x`` of the simply supported Euler-Bernoulli
    beam under point loads ``(position, force down)``, from its first ``n`` sine terms."""
    k = np.arange(1, n + 1) * np.pi / length
    q = sum(f * np.sin(k * a) for a, f in loads) * 2.0 / length
    return float(np.sum(q / k**2 * np.sin(k * x)))


def static_study() -> None:
    print("a. Statics, Case A, perfect wheel at the default flat position")
    base = Track()
    pos = probe_positions(base)
    xw = pos["impact point"]
    names = list(pos)
    extra = {"0.12 m before the wheel": xw - 0.12, "0.3 m after the wheel": xw + 0.3}
    xs = [pos[k] for k in names] + list(extra.values())
    labels = names + list(extra)
    out = Output(
        time_before=0.0,
        time_after=0.0002,
        fields=("rail_moment", "rail_shear", "rail_deflection", "sleeper_moment", "pad_force"),
        rail_positions=tuple(xs),
    )
    r = simulate(base, None, None, speed_kmh=50, output=out)
    q = float(r.static_force[0])
    ei = base.rail.young * base.rail.inertia
    w0 = float(r.static_rail_displacement[0])
    # beta from the model's static deflection under the wheel (w0 = Q / (8 EI beta^3)), and
    # from the supports smeared over the spacing (railpad in series with the ballast).
    beta_w = (q / (8.0 * ei * w0)) ** (1.0 / 3.0)
    k_seat = 1.0 / (1.0 / base.railpad.stiffness + 1.0 / base.ballast.stiffness)
    beta_s = (k_seat / base.sleeper_spacing / (4.0 * ei)) ** 0.25
    print(
        f"   wheel at {r.settings['start_position']:.3f} m, Q = {q / 1e3:.2f} kN, rail "
        f"deflection under it {w0 * 1e3:.4f} mm; beta = {beta_w:.3f} /m from that deflection "
        f"(Q / (8 EI beta^3)), {beta_s:.3f} /m from the pad and ballast smeared over the spacing"
    )
    print(
        f"   {'position':>24} {'x (m)':>7} {'from wheel':>10} {'M (kN m)':>9} "
        f"{'EF est.':>8} {'V (kN)':>8} {'u (mm)':>7}"
    )
    for i, (lab, x) in enumerate(zip(labels, xs, strict=True)):
        d = abs(x - xw)
        ef = q / (4 * beta_w) * np.exp(-beta_w * d) * (np.cos(beta_w * d) - np.sin(beta_w * d))
        print(
            f"   {lab:>24} {x:7.3f} {x - xw:+10.3f} {r.rail_moment[0, i, 0] / 1e3:9.2f} "
            f"{ef / 1e3:8.2f} {r.rail_shear[0, i, 0] / 1e3:8.2f} "
            f"{r.rail_deflection[0, i, 0] * 1e3:7.4f}"
        )
    j = int(np.argmax(r.pad_force[0, :, 0]))
    sm = r.sleeper_moment[j, :, 0] / 1e3
    print(
        f"   most loaded sleeper at {r.sleeper_position[j]:.2f} m "
        f"(pad {r.pad_force[0, j, 0] / 1e3:.2f} kN): moment {sm[0]:.2f} / {sm[1]:.2f} / "
        f"{sm[2]:.2f} kN m at left seat / centre / right seat"
    )
    print()
    print("   Static moment under the wheel: the model (modal + static correction) against the")
    print("   Euler-Bernoulli sine series of the same loads (wheel and pads) cut at N terms,")
    print("   N the model's rail mode count; reference: the 12 kHz model")
    rows = []
    for f in RAIL_FREQS:
        tr = track(f, DEFAULT_SLEEPER)
        o = Output(
            time_before=0.0,
            time_after=0.0002,
            fields=("rail_moment", "pad_force"),
            rail_positions=(xw,),
        )
        s = simulate(tr, None, None, speed_kmh=50, output=o)
        loads = [(xw, float(s.static_force[0]))]
        pads = zip(s.sleeper_position, s.pad_force[0, :, 0], strict=True)
        loads += [(float(a), -float(p)) for a, p in pads]
        n = int(s.settings["n_rail_modes"])
        rows.append((f, n, s.rail_moment[0, 0, 0], sine_series_moment(tr.length, xw, loads, n)))
    ref = rows[-1][2]
    print(
        f"   {'rail modes':>10} {'N':>4} {'model (kN m)':>12} {'vs ref':>8} "
        f"{'sine series':>11} {'vs ref':>8}"
    )
    for f, n, m, ss in rows:
        print(
            f"   {f / 1e3:7.0f} kHz {n:4d} {m / 1e3:12.3f} {(m / ref - 1) * 100:+7.2f}% "
            f"{ss / 1e3:11.3f} {(ss / ref - 1) * 100:+7.2f}%"
        )
    print()


def peaks(r, names: list[str]) -> dict[str, float]:
    """The peaks of one run: rail 0 (the flat wheel's) and the wheel with the flat."""
    m = r.rail_moment[0]
    p = {}
    for i, n in enumerate(names):
        p[f"M+ {n}"] = float(m[i].max())
        p[f"M- {n}"] = float(m[i].min())
    p["|V| max"] = float(np.abs(r.rail_shear[0]).max())
    p["sleeper seat M+"] = float(r.sleeper_moment[:, 0, :].max())
    p["sleeper centre M-"] = float(r.sleeper_moment[:, 1, :].min())
    p["sleeper centre M+"] = float(r.sleeper_moment[:, 1, :].max())
    p["wheel |a|"] = float(np.abs(r.wheel_acceleration[0]).max())
    p["axle box |a|"] = float(np.abs(r.axle_box_acceleration[0]).max())
    return p


def run(f_rail: float, f_sleeper: float, kmh: float, pos: dict[str, float], step: float = 1e-5):
    out = Output(output_step=step, fields=FIELDS, rail_positions=tuple(pos.values()))
    t0 = time.perf_counter()
    r = simulate(track(f_rail, f_sleeper), None, FLAT, speed_kmh=kmh, output=out)
    return r, time.perf_counter() - t0


# Columns: (key, header, scale, unit)
MOMENT_COLS = [
    ("M+ impact point", "M+ impact", 1e-3),
    ("M+ bay middle", "M+ mid", 1e-3),
    ("M+ sleeper after", "M+ slp aft", 1e-3),
    ("M- sleeper after", "M- slp aft", 1e-3),
    ("M- sleeper before", "M- slp bef", 1e-3),
    ("M- next middle", "M- next mid", 1e-3),
    ("|V| max", "|V| kN", 1e-3),
    ("sleeper seat M+", "slp seat", 1e-3),
    ("sleeper centre M-", "slp ctr -", 1e-3),
    ("wheel |a|", "wheel a", 1.0),
    ("axle box |a|", "axlebox a", 1.0),
]


def table(title: str, rows: list[tuple[str, dict[str, float], float]]) -> None:
    print(title)
    print(
        "   moments in kN m (rail 0; M+ sagging peak, M- hogging peak), shear in kN, "
        "accelerations in m/s^2"
    )
    head = f"   {'modes (rail / sleeper)':>26}" + "".join(f" {h:>11}" for _, h, _ in MOMENT_COLS)
    print(head + f" {'time s':>7}")
    for lab, p, dt in rows:
        vals = "".join(f" {p[k] * s:11.2f}" for k, _, s in MOMENT_COLS)
        print(f"   {lab:>26}{vals} {dt:7.2f}")
    ref = rows[-1][1]
    print("   relative change from the finest (last row), %:")
    for lab, p, _ in rows[:-1]:
        vals = "".join(f" {(p[k] / ref[k] - 1) * 100:+11.2f}" for k, _, _ in MOMENT_COLS)
        print(f"   {lab:>26}{vals}")
    print()


def label(r, f_rail: float, f_sleeper: float) -> str:
    st = r.settings
    return (
        f"{f_rail / 1e3:g} kHz ({st['n_rail_modes']}) / {f_sleeper / 1e3:g} kHz "
        f"({st['n_sleeper_modes']})"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer mode counts, 50 km/h only")
    args = ap.parse_args()
    rail_freqs = (3000.0, 5000.0, 8000.0) if args.quick else RAIL_FREQS
    sleeper_freqs = (1500.0, 3000.0) if args.quick else SLEEPER_FREQS
    speeds = (50.0,) if args.quick else (50.0, 100.0)
    t_start = time.perf_counter()

    static_study()

    pos = probe_positions(Track())
    names = list(pos)
    print(
        "   rail positions read (m): "
        + ", ".join(f"{k} {v:.3f}" for k, v in pos.items())
        + "; the flat meets the rail at the impact point"
    )
    print()
    cache: dict[tuple[float, float, float], tuple] = {}

    def cached(f_rail, f_sleeper, kmh):
        key = (f_rail, f_sleeper, kmh)
        if key not in cache:
            cache[key] = run(f_rail, f_sleeper, kmh, pos)
        return cache[key]

    for kmh in speeds:
        rows = []
        for f in rail_freqs:
            r, dt = cached(f, DEFAULT_SLEEPER, kmh)
            rows.append((label(r, f, DEFAULT_SLEEPER), peaks(r, names), dt))
        r0 = cached(DEFAULT_RAIL, DEFAULT_SLEEPER, kmh)[0]
        x0 = r0.settings["start_position"]
        x1 = x0 + r0.settings["speed"] * float(r0.time[-1])
        table(
            f"b. Fresh 50 mm flat, {kmh:g} km/h: rail modes (count) / sleeper modes (count); "
            f"peak contact force {r0.peak_force / 1e3:.1f} kN at the defaults; the wheel runs "
            f"from {x0:.3f} to {x1:.3f} m",
            rows,
        )
        m0, m1 = r0.rail_moment[0], r0.rail_moment[1]
        print("   default modes, both rails: peak sagging / hogging rail moment (kN m)")
        for i, n in enumerate(names):
            print(
                f"   {n:>16} {pos[n]:7.3f} m: rail 0 (flat wheel) {m0[i].max() / 1e3:6.2f} / "
                f"{m0[i].min() / 1e3:6.2f}, rail 1 (round wheel) {m1[i].max() / 1e3:6.2f} / "
                f"{m1[i].min() / 1e3:6.2f}"
            )
        print()
        rows = []
        for f in sleeper_freqs:
            r, dt = cached(DEFAULT_RAIL, f, kmh)
            rows.append((label(r, DEFAULT_RAIL, f), peaks(r, names), dt))
        table(f"b. Fresh 50 mm flat, {kmh:g} km/h: sleeper modes at the default rail", rows)

    print("c. Output step, default modes: peaks at 1e-5 s against 5e-6 s")
    for kmh in speeds:
        coarse = peaks(cached(DEFAULT_RAIL, DEFAULT_SLEEPER, kmh)[0], names)
        fine = peaks(run(DEFAULT_RAIL, DEFAULT_SLEEPER, kmh, pos, step=5e-6)[0], names)
        print(f"   {kmh:g} km/h: {'quantity':>20} {'1e-5 s':>10} {'5e-6 s':>10} {'change':>8}")
        for k, _, s in MOMENT_COLS:
            print(
                f"   {'':>9} {k:>20} {coarse[k] * s:10.2f} {fine[k] * s:10.2f} "
                f"{(coarse[k] / fine[k] - 1) * 100:+7.2f}%"
            )
    print()
    print(f"total wall time {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    main()
