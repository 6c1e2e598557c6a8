"""The numbers behind docs/dynamics.md's section on vehicles on several wheelsets
(run: python benches/bogie_study.py [--quick] [--figure PATH]).

A fresh 50 mm flat (``FreshFlat(0.05)``) on the leading left wheel of the default two-axle
``Bogie`` on Case A, Hertz contact, RK45 with the default tolerances:

a. static check: each wheel's static force against the static wheel load;
b. the run at 30, 50 and 80 km/h: the peak of each wheel, the trailing left wheel's extremes and
   their times after the leading wheel's peak, against the single wheelset's peak;
c. the rail-borne part: the same with two independent wheelsets 2.5 m apart (no bogie frame:
   block-diagonal matrices), on the default and on a 48 m track, and the railpad forces 2-3 m
   from the impact in a single-wheelset run;
d. the delay of the trailing wheel's response against the distance (1, 2.5, 5, 8 m), two
   independent wheelsets;
e. convergence of the trailing extremes with the rail modes kept (``rail_max_frequency``) and
   the output step;
f. the cost: a bogie run against a single-wheelset run (medians of 5 interleaved pairs, the
   installed build);

and the figure (``--figure``, default docs/figures/bogie_trailing_wheel.png). The force change
of a wheel is its force minus that of the same run with perfect wheels from the same start.
About 6 s on 2 cores (``--quick``: about 3 s).
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass

import numpy as np
import wheelflat_rs as wf
from scipy.linalg import block_diag
from wheelflat_rs.dynamics import Output, Track, Vehicle, simulate
from wheelflat_rs.vehicles import Bogie, FullCar

FLAT = wf.FreshFlat(0.05)
WINDOW = Output(time_before=0.002, time_after=0.02)
SHORT = Output(time_before=0.0, time_after=0.001)


def two_wheelsets(d: float) -> Vehicle:
    """Two default wheelsets with nothing between them, the second ``d`` (m) behind."""
    a = Vehicle().system_matrices()
    mats = [block_diag(a[k], a[k]) for k in ("mass", "damping", "stiffness", "wheel_map")]
    force = np.concatenate([a["force"], a["force"]])
    return Vehicle.from_matrices(*mats[:3], force, mats[3], axle_offsets=[0.0, d])


@dataclass
class Pair:
    """A run with the flat and the same run with perfect wheels from the same start."""

    run: wf.dynamics.SimulationResult
    ref: wf.dynamics.SimulationResult
    n: int

    @property
    def t_ms(self) -> np.ndarray:
        """Time from the flat centre at the leading contact (ms), on the common samples."""
        return self.run.time_from_flat[: self.n] * 1e3

    def change(self, wheel: int) -> np.ndarray:
        """Force change of ``wheel`` against the perfect-wheel run (N)."""
        return self.run.contact_force[wheel, : self.n] - self.ref.contact_force[wheel, : self.n]

    def lead_peak(self) -> tuple[float, float]:
        """The leading left wheel's peak (N) and its time from the flat (ms)."""
        f = self.run.contact_force[0, : self.n]
        i = int(np.argmax(f))
        return float(f[i]), float(self.t_ms[i])

    def trailing(self, wheel: int = 2) -> dict[str, float]:
        """The trailing wheel's extremes after the leading peak: force (N) and change (N), and
        their delays after the leading peak (ms)."""
        _, t0 = self.lead_peak()
        after = self.t_ms >= t0
        t = self.t_ms[after]
        f = self.run.contact_force[wheel, : self.n][after]
        dev = self.change(wheel)[after]
        return {
            "max": float(f.max()),
            "t_max": float(t[np.argmax(f)] - t0),
            "min": float(f.min()),
            "t_min": float(t[np.argmin(f)] - t0),
            "dev_max": float(dev.max()),
            "dev_min": float(dev.min()),
            "t_dev_max": float(t[np.argmax(dev)] - t0),
            "dev_abs": float(dev[np.argmax(np.abs(dev))]),
            "t_dev_abs": float(t[np.argmax(np.abs(dev))] - t0),
        }


def pair(track: Track, vehicle, speed: float = 50.0, output: Output = WINDOW, **kw) -> Pair:
    run = simulate(track, vehicle, FLAT, speed_kmh=speed, output=output, **kw)
    x_ref = run.settings["start_position"] + run.settings["speed"] * output.time_before
    ref = simulate(track, vehicle, None, speed_kmh=speed, output=output, flat_position=x_ref)
    return Pair(run, ref, min(run.time.size, ref.time.size))


def kn(x: float) -> str:
    return f"{x / 1e3:8.1f}"


def static_check() -> None:
    print("(a) static forces of the wheels against the static wheel load")
    print(
        "  vehicle                    track     load kN   static forces kN"
        "                max rel err"
    )
    cases = [
        ("Bogie()", Bogie(), Track(), 12.3, 100e3),
        ("Bogie(static_load=90 kN)", Bogie(static_load=90e3), Track(), 12.3, 90e3),
        ("two wheelsets 2.5 m", two_wheelsets(2.5), Track(), 12.3, 100e3),
        ("FullCar()", FullCar(), Track(n_bays=60), 24.0, 100e3),
    ]
    for name, vehicle, track, x, q in cases:
        r = simulate(track, vehicle, None, speed_kmh=50, flat_position=x, output=SHORT)
        f = r.static_force
        err = float(np.max(np.abs(f / q - 1.0)))
        forces = " ".join(f"{v / 1e3:.2f}" for v in f)
        print(f"  {name:26s} {track.n_bays:3d} bays {q / 1e3:8.1f}   {forces:31s} {err:9.1e}")
    print()


def speeds(values: list[float]) -> None:
    print("(b) fresh 50 mm flat on the leading left wheel of the bogie, Case A")
    print("  peaks of each wheel (kN): w0 left, w0 right, w1 left, w1 right; single wheelset")
    print("  speed km/h   w0L     w0R     w1L     w1R    single   bogie/single")
    rows = []
    for v in values:
        p = pair(Track(), Bogie(), v)
        single = simulate(Track(), None, FLAT, speed_kmh=v, output=WINDOW)
        peaks = p.run.contact_force[:, : p.n].max(axis=1)
        ratio = peaks[0] / single.peak_force
        print(
            f"  {v:6.0f}   " + "".join(kn(x) for x in peaks) + f" {kn(single.peak_force)}"
            f"   {ratio:8.4f}"
        )
        rows.append((v, p))
    print()
    print("  trailing left wheel (2.5 m behind), after the leading wheel's peak:")
    print(
        "  speed km/h  lead peak kN at ms   trail min kN after ms   trail max kN after ms"
        "   change min/max kN"
    )
    for v, p in rows:
        f0, t0 = p.lead_peak()
        tr = p.trailing()
        print(
            f"  {v:6.0f}      {kn(f0)}  {t0:6.2f}      {kn(tr['min'])}  {tr['t_min']:6.2f}"
            f"          {kn(tr['max'])}  {tr['t_max']:6.2f}     {kn(tr['dev_min'])} /"
            f"{kn(tr['dev_max'])}"
        )
    print()


def rail_borne(full: bool) -> tuple[Pair, Pair]:
    print("(c) the rail's part: the bogie against two independent wheelsets 2.5 m apart, 50 km/h")
    print(
        "  vehicle                   track       lead peak kN  trail min kN  trail max kN"
        "  change min/max kN   delay of max ms"
    )
    bogie = pair(Track(), Bogie())
    indep = pair(Track(), two_wheelsets(2.5))
    cases = [("bogie", "24 m", bogie), ("two wheelsets (no frame)", "24 m", indep)]
    if full:
        cases += [
            ("bogie", "48 m", pair(Track(n_bays=80), Bogie())),
            ("two wheelsets (no frame)", "48 m", pair(Track(n_bays=80), two_wheelsets(2.5))),
        ]
    for name, length, p in cases:
        f0, _ = p.lead_peak()
        tr = p.trailing()
        print(
            f"  {name:25s} {length:6s}      {kn(f0)}      {kn(tr['min'])}      {kn(tr['max'])}"
            f"    {kn(tr['dev_min'])} /{kn(tr['dev_max'])}   {tr['t_max']:6.2f}"
        )
    # The frame's share: the trailing wheel's force change with the frame minus without it.
    frame = bogie.change(2) - indep.change(2)[: bogie.n]
    rail = indep.change(2)
    print(
        f"  trailing wheel's change: largest |rail-borne| {np.abs(rail).max() / 1e3:.1f} kN "
        f"(no frame), largest |bogie - no frame| {np.abs(frame).max():.0f} N "
        f"(the frame's share), over the {WINDOW.time_after * 1e3:.0f} ms after the flat"
    )
    # What the trailing wheel's contact sees: the rail under it moves, the wheel barely does.
    print("  trailing wheel (no frame), change against perfect wheels, min / max (um):")
    for name in ("rail_displacement", "wheel_displacement", "approach"):
        dz = (getattr(indep.run, name)[2, : indep.n] - getattr(indep.ref, name)[2, : indep.n]) * 1e6
        print(f"    {name:20s} {dz.min():8.2f} / {dz.max():8.2f}")
    # Railpad forces near the impact in a single-wheelset run.
    out = Output(
        time_before=WINDOW.time_before, time_after=WINDOW.time_after, fields=("pad_force",)
    )
    p = pair(Track(), None, output=out)
    x0 = p.run.settings["flat_rail_position"]
    xs = p.run.sleeper_position - x0
    near = np.flatnonzero((np.abs(xs) >= 1.9) & (np.abs(xs) <= 3.1))
    dev = p.run.pad_force[0, :, : p.n] - p.ref.pad_force[0, :, : p.n]
    print("  single wheelset: railpad force change at the sleepers 2-3 m from the impact (rail 0)")
    print("    sleeper m from impact (- behind)   change min kN   change max kN")
    for i in near:
        print(
            f"    {xs[i]:+10.2f}                       {kn(dev[i].min())}        {kn(dev[i].max())}"
        )
    print()
    return bogie, indep


def delays(distances: list[float]) -> None:
    print("(d) delay of the trailing wheel's response, two independent wheelsets, 50 km/h")
    print("  the delay: from the leading wheel's peak to the trailing wheel's largest |change|")
    print(
        "  distance m  largest change kN  delay ms   d/delay km/s   incremental km/s"
        "   largest rise kN  delay ms"
    )
    prev = None
    for d in distances:
        # 8 m behind, the trailing wheel's window starts near the end of the 24 m track.
        track = Track() if d <= 5.0 else Track(n_bays=60)
        p = pair(track, two_wheelsets(d))
        tr = p.trailing()
        delay = tr["t_dev_abs"]
        inc = "" if prev is None else f"{(d - prev[0]) / (delay - prev[1]):8.2f}"
        print(
            f"  {d:6.1f}        {kn(tr['dev_abs'])}        {delay:6.2f}      {d / delay:6.2f}"
            f"         {inc:8s}         {kn(tr['dev_max'])}    {tr['t_dev_max']:6.2f}"
        )
        prev = (d, delay)
    print()


def convergence(freqs: list[float], steps: list[float]) -> None:
    print("(e) convergence of the bogie's trailing extremes, 50 km/h")
    print("  rail modes to kHz  modes  lead peak kN  trail min kN  trail max kN  delay ms")
    for fmax in freqs:
        p = pair(Track(rail_max_frequency=fmax), Bogie())
        f0, _ = p.lead_peak()
        tr = p.trailing()
        print(
            f"  {fmax / 1e3:8.0f}          {p.run.settings['n_rail_modes']:5d}   {kn(f0)}      "
            f"{kn(tr['min'])}      {kn(tr['max'])}    {tr['t_max']:6.2f}"
        )
    print("  output step us     lead peak kN  trail min kN  trail max kN  delay ms")
    for dt in steps:
        out = Output(time_before=WINDOW.time_before, time_after=WINDOW.time_after, output_step=dt)
        p = pair(Track(), Bogie(), output=out)
        f0, _ = p.lead_peak()
        tr = p.trailing()
        print(
            f"  {dt * 1e6:8.1f}             {kn(f0)}      {kn(tr['min'])}      {kn(tr['max'])}"
            f"    {tr['t_max']:6.3f}"
        )
    print()


def cost(repeat: int) -> None:
    print(
        f"(f) cost of a run (default window, 50 km/h), median of {repeat} interleaved pairs, "
        "the installed build"
    )
    vehicles = {"single wheelset": None, "bogie, 4 wheels": Bogie().to_vehicle()}
    times: dict[str, list[float]] = {name: [] for name in vehicles}
    stats = {}
    for _ in range(repeat):
        # Each pair back to back: a shared machine's load drift hits both alike.
        for name, vehicle in vehicles.items():
            t = time.perf_counter()
            r = simulate(Track(), vehicle, FLAT, speed_kmh=50)
            times[name].append(time.perf_counter() - t)
            stats[name] = r.stats
    print("  vehicle           median ms   rhs evaluations   accepted steps")
    for name in vehicles:
        st = stats[name]
        print(
            f"  {name:16s}  {statistics.median(times[name]) * 1e3:8.1f}     "
            f"{st['rhs_evaluations']:8d}          {st['accepted_steps']:6d}"
        )
    b, w = times["bogie, 4 wheels"], times["single wheelset"]
    ratio = statistics.median(b) / statistics.median(w)
    pairs = statistics.median(x / y for x, y in zip(b, w, strict=True))
    print(f"  bogie / single wheelset: {ratio:.2f}x (medians), {pairs:.2f}x (median of the pairs)")
    print()


def figure(path: str, bogie: Pair, indep: Pair) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True)
    t = bogie.t_ms
    top.plot(t, bogie.run.contact_force[0, : bogie.n] / 1e3, label="leading left wheel (flat)")
    top.plot(t, bogie.run.contact_force[2, : bogie.n] / 1e3, label="trailing left wheel, 2.5 m")
    top.set_ylabel("contact force (kN)")
    top.set_title("Bogie, fresh 50 mm flat on the leading left wheel, 50 km/h, Case A")
    top.legend(loc="upper right")
    top.grid(alpha=0.3)
    bottom.plot(t, bogie.change(2) / 1e3, label="bogie")
    bottom.plot(
        indep.t_ms, indep.change(2) / 1e3, "--", label="two independent wheelsets (no frame)"
    )
    bottom.set_xlabel("time from the flat centre at the leading contact (ms)")
    bottom.set_ylabel("trailing wheel: change\nagainst perfect wheels (kN)")
    bottom.legend(loc="upper right")
    bottom.grid(alpha=0.3)
    bottom.set_xlim(-2.0, 12.0)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"figure: {path}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer speeds, distances and steps")
    ap.add_argument(
        "--figure",
        default="docs/figures/bogie_trailing_wheel.png",
        help="where to write the figure (PNG)",
    )
    args = ap.parse_args()
    full = not args.quick
    start = time.perf_counter()
    static_check()
    speeds([30.0, 50.0, 80.0] if full else [50.0])
    bogie, indep = rail_borne(full)
    delays([1.0, 2.5, 5.0, 8.0] if full else [1.0, 2.5])
    convergence(
        [3e3, 5e3, 8e3, 12e3] if full else [3e3, 5e3],
        [1e-5, 5e-6, 2e-6] if full else [1e-5, 5e-6],
    )
    cost(5 if full else 2)
    figure(args.figure, bogie, indep)
    print(f"total {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
