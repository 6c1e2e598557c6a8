"""Benchmark: the full fresh-flat contact table, Rust core vs a plain numpy/scipy solve.

The table of the paper's figures: fresh flat Lo = 50 mm on a 1000 mm wheel, 121 positions over
-60..60 mm, 20 forces from 10 to 250 kN, 50 x 50 PCA fitted to each contact. The Rust table is
timed whole (median of ``--repeat`` runs). The baseline solves the same problems (the same gaps on
the same fitted PCAs, taken from the Rust table) with a plain numpy/scipy Polonsky-Keer conjugate
gradient loop (FFT convolution with Love's coefficients, one problem at a time, no warm start, no
PCA fitting), on every ``--stride``-th position, and is extrapolated to the 121 positions (said in
the output). Run: ``python benches/bench_tables.py`` (after ``maturin develop --release``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
import scipy.fft as sfft
import wheelflat_rs as wf


def love_kernel_fft(nx, ny, dx, dy, e_star):
    """rfft2 of Love's influence coefficients on the (2nx, 2ny) circulant embedding."""
    a, b = dx / 2, dy / 2
    m = np.concatenate([np.arange(nx), [0], -np.arange(nx - 1, 0, -1)]) * dx
    n = np.concatenate([np.arange(ny), [0], -np.arange(ny - 1, 0, -1)]) * dy
    X, Y = np.meshgrid(m, n, indexing="ij")

    def G(x, y):
        ax, ay = np.abs(x), np.abs(y)
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = np.where(ax > 0, x * np.arcsinh(y / np.where(ax > 0, ax, 1.0)), 0.0)
            t2 = np.where(ay > 0, y * np.arcsinh(x / np.where(ay > 0, ay, 1.0)), 0.0)
        return t1 + t2

    K = (G(X + a, Y + b) - G(X + a, Y - b) - G(X - a, Y + b) + G(X - a, Y - b)) / (np.pi * e_star)
    K[nx, :] = 0.0
    K[:, ny] = 0.0
    return sfft.rfft2(K)


def pk_solve(h, dx, dy, e_star, force, tol=1e-8, max_iter=2000):
    """Polonsky & Keer (Wear 231, 1999), force prescribed; returns the approach."""
    nx, ny = h.shape
    kf = love_kernel_fft(nx, ny, dx, dy, e_star)
    area = dx * dy

    def conv(p):
        return sfft.irfft2(sfft.rfft2(p, s=(2 * nx, 2 * ny)) * kf, s=(2 * nx, 2 * ny))[:nx, :ny]

    p = np.full(h.shape, force / (nx * ny * area))
    t = np.zeros_like(p)
    g_old, delta = 1.0, 0.0
    gbar = 0.0
    for _ in range(max_iter):
        g = conv(p) + h
        s = p > 0
        gbar = g[s].mean()
        g -= gbar
        G = np.sum(g[s] ** 2)
        t = np.where(s, g + delta * (G / g_old) * t, 0.0)
        g_old = G
        r = conv(t)
        r -= r[s].mean()
        tau = np.sum(g[s] * t[s]) / np.sum(r[s] * t[s])
        p_prev = p.copy()
        p[s] -= tau * t[s]
        p[p < 0] = 0.0
        overlap = (p == 0) & (g < 0)
        if overlap.any():
            delta = 0.0
            p[overlap] -= tau * g[overlap]
        else:
            delta = 1.0
        p *= force / (area * p.sum())
        if area * np.abs(p - p_prev).sum() / force < tol:
            break
    return gbar


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--stride", type=int, default=10, help="baseline: every n-th position")
    ap.add_argument("--tol", type=float, default=1e-7, help="the tables' default")
    args = ap.parse_args()

    flat = wf.FreshFlat(length=0.05)
    positions = np.linspace(-0.06, 0.06, 121)
    forces = np.linspace(10e3, 250e3, 20)
    print(
        f"threads: RAYON_NUM_THREADS={os.environ.get('RAYON_NUM_THREADS', 'all cores')}, "
        f"cpu_count={os.cpu_count()}"
    )
    times = []
    cpu = []
    table = None
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        table = wf.contact_table(
            flat, positions, forces, grid=(50, 50), tol=args.tol, progress=False
        )
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    rust = statistics.median(times)
    rust_cpu = statistics.median(cpu)
    n = positions.size * forces.size
    print(
        f"rust table {positions.size} x {forces.size} = {n} contacts, 50x50: "
        f"median {rust:.3f} s over {args.repeat} runs ({1e3 * rust / n:.2f} ms a contact, "
        f"{table.solves.sum() / n:.2f} normal solves a contact with the PCA fitting)"
    )

    e_star = table.metadata["material"]["e_star"]
    idx = np.arange(0, positions.size, args.stride)
    worst = 0.0
    t0, c0 = time.perf_counter(), time.process_time()
    for i in idx:
        for j, f in enumerate(forces):
            dx, dy, x0, y0 = (
                table.pca_dx[i, j],
                table.pca_dy[i, j],
                table.pca_x0[i, j],
                table.pca_y0[i, j],
            )
            window = (x0 - 25 * dx, x0 + 25 * dx, y0 - 25 * dy, y0 + 25 * dy)
            h = flat.gap(positions[i], 50, 50, window=window)[0]
            d = pk_solve(h, dx, dy, e_star, f, tol=args.tol)
            worst = max(worst, abs(d / table.approach[i, j] - 1.0))
    base_subset = time.perf_counter() - t0
    base_cpu = time.process_time() - c0
    base = base_subset * positions.size / idx.size
    print(
        f"numpy/scipy Polonsky-Keer: {idx.size} of {positions.size} positions x "
        f"{forces.size} forces in {base_subset:.2f} s, extrapolated to the full table: "
        f"{base:.1f} s ({1e3 * base_subset / (idx.size * forces.size):.1f} ms a solve); "
        f"largest approach difference to the Rust table {worst:.2e}"
    )
    print(f"ratio numpy/rust: {base / rust:.1f}x (wall clock)")
    # On a shared machine the wall clock depends on the other load: the CPU time of all threads
    # (process time) divided by the cores is what the table costs on dedicated cores.
    ncpu = os.cpu_count() or 1
    base_cpu_full = base_cpu * positions.size / idx.size
    print(
        f"rust table CPU time {rust_cpu:.2f} s (all threads), i.e. {rust_cpu / ncpu:.2f} s on "
        f"{ncpu} dedicated cores; numpy CPU time extrapolated {base_cpu_full:.1f} s (1 thread); "
        f"CPU-time ratio {base_cpu_full / rust_cpu:.1f}x"
    )


if __name__ == "__main__":
    main()
