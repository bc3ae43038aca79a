"""Benchmark :func:`ftc_core.min_transfer_time` on a 200 x 200 target grid.

Side by side in one run: the numba map (sampled tau plus golden-section
refinement of each maximum, parallel over targets) and a plain NumPy brute
force of the same grid (the ratios of Section 5 on a dense grid of 2001 tau
samples, vectorised over all targets). Both give T_min of the Fig. 4/5 set-up
(start (1, 2), u1 in [-1, 1], u2 in [-0.6, 0.6]); their agreement is printed.

Usage: ``python bench/bench_regions.py [--runs N]``
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from ftc_core import min_transfer_time
from ftc_core.reference import BEZIER_SHAPE

START, LO, HI = (1.0, 2.0), (-1.0, -0.6), (1.0, 0.6)


def brute_force(F1t: np.ndarray, F2t: np.ndarray, n_tau: int = 2001) -> np.ndarray:
    """T_min by the split u1* = C / Tf, u2* = A / Tf^2 + B on a dense tau grid (NumPy only)."""
    tau = np.linspace(0.0, 1.0, n_tau)
    P = np.polynomial.Polynomial(BEZIER_SHAPE)
    p, dp, ddp = P(tau), P.deriv()(tau), P.deriv(2)(tau)
    d1, d2 = (F1t.ravel() - START[0])[:, None], (F2t.ravel() - START[1])[:, None]
    F1, F2 = START[0] + d1 * p, START[1] + d2 * p
    with np.errstate(divide="ignore", invalid="ignore"):
        C = dp * (0.5 * d1 + 0.825 * d2 * F2 / F1)
        A = 2.2 * d2 * (ddp * F1 - dp**2 * d1) / F1**2
        B = -0.05 * F1 * F2
        r1 = np.where(C > 0, C / HI[0], np.where(C < 0, C / LO[0], 0.0))
        r2 = np.where(A > 0, A / (HI[1] - B), np.where(A < 0, A / (LO[1] - B), 0.0))
    bad = (np.any((B < LO[1]) | (B > HI[1]), axis=1) | (F1t.ravel() <= 0)
           | np.any((A > 0) & (B >= HI[1]), axis=1) | np.any((A < 0) & (B <= LO[1]), axis=1))
    T = np.maximum(r1.max(axis=1), np.sqrt(np.maximum(r2.max(axis=1), 0.0)))
    return np.where(bad, np.inf, T).reshape(F1t.shape)


def timed(fn, runs: int) -> list[float]:
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=30)
    args = ap.parse_args(argv)
    F1t, F2t = np.meshgrid(np.linspace(0.05, 4.0, 200), np.linspace(-1.0, 5.0, 200))
    fast = min_transfer_time(START, F1t, F2t, LO, HI)          # JIT warm-up
    slow = brute_force(F1t, F2t)
    both = np.isfinite(fast) & np.isfinite(slow)
    rel = np.abs(fast[both] - slow[both]) / slow[both]
    print(f"agreement: same finiteness in {np.mean(np.isfinite(fast) == np.isfinite(slow)):.4%} of cells, "
          f"max relative difference of T_min {rel.max():.2e} (median {np.median(rel):.1e})")
    t_fast = timed(lambda: min_transfer_time(START, F1t, F2t, LO, HI), args.runs)
    t_slow = timed(lambda: brute_force(F1t, F2t), max(3, args.runs // 10))
    mf, ms = statistics.median(t_fast), statistics.median(t_slow)
    print(f"min_transfer_time 200x200 (numba): median {mf * 1e3:7.2f} ms, min {min(t_fast) * 1e3:7.2f} ms")
    print(f"NumPy brute force 200x200 (2001 tau): median {ms * 1e3:7.2f} ms, min {min(t_slow) * 1e3:7.2f} ms")
    print(f"ratio (brute force / numba, medians): {ms / mf:.1f}x")


if __name__ == "__main__":
    main()
