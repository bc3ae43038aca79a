"""Benchmark :func:`ftc_core.simulate` against its floor and against the same loop in plain Python.

The default scenario (20 s at Ts = 1 ms, 20 001 samples), after JIT warm-up:

* floor: :func:`floor_loop`, the default scenario's closed loop written out in one numba
  function (plant (2), eq. (1), (10), (11), the Bezier (9), (13)-(15), saturation (5), the
  same noise draws), with none of ``simulate``'s options, recording what it returns in one
  ``(n, 20)`` array. It is checked to give ``simulate``'s trajectories to round-off (the
  formulas are the same, written differently) before any timing;
* ``simulate()``: the whole call (parameters, reference, faults, noise, loop, result), repeated
  on the same scenario as a page's slider does (the noise of a seed is drawn once);
* new seed: ``simulate()`` of the same scenario with another seed each time (the noise drawn);
* the compiled loop alone, ``ftc_core.simulation._closed_loop``, with the arguments that
  ``follow`` builds (captured from a real call);
* plain Python: the same loop, ``_closed_loop.py_func``, while every numba dispatcher it
  reaches is temporarily replaced by its ``.py_func`` in its module namespace (checked
  equal to the compiled loop).

The compiled ones are timed side by side, interleaved in rounds (the order rotating from round
to round), and compared by their medians.

Usage: ``python bench/bench_simulate.py [--runs N] [--py-runs M]``
"""
from __future__ import annotations

import argparse
import contextlib
import statistics
import time
from collections.abc import Callable, Iterator
from unittest import mock

import numpy as np
from numba import njit
from numba.core.registry import CPUDispatcher

import ftc_core
from ftc_core import control, fault_estimation, faults, flatness, plant, reference, saturation, simulation

MODULES = (simulation, control, fault_estimation, faults, flatness, plant, reference, saturation)
COLUMNS = {"x": slice(0, 3), "y": slice(3, 6), "u": slice(6, 8), "u_free": slice(8, 10),
           "u_nominal": slice(10, 12), "fault_estimate": slice(12, 14), "derivative_estimate": slice(14, 16),
           "fault": slice(16, 18), "reference": slice(18, 20)}
"""The columns of :func:`floor_loop`'s record, by the :class:`~ftc_core.Simulation` field they match."""
ROUND_OFF = 1e-8
"""Largest difference allowed between the floor and ``simulate``, relative to each field's largest value."""


@njit(cache=True, error_model="numpy")
def floor_loop(rng, n, Ts, L, a, F1_start, F2_start, F1_end, F2_end, t_start, Tf, K1, K2, K3, S1, S2,
               fa1, ta1, fa2, ta2, M, C):
    """The default scenario's closed loop written out in one function, recording what ``simulate`` returns.

    Plant (2) by RK4 under zero-order hold, split at a fault time inside a step; measurements with
    uniform noise (the same draws as ``measurement_noise``, the pre-roll's first); eq. (1) and the
    kernel form of (10), (11) on running moment sums of each channel's window; the Bezier (9); the
    law (13)-(15) and the saturation (5). Returns the ``(n, 20)`` record: columns ``COLUMNS``.
    """
    out = np.empty((n, 20))
    M1, M2, M3, C1, C2, C3 = M[0], M[1], M[2], C[0], C[1], C[2]
    iM1, iM2, iM3 = 1.0 / M1, 1.0 / M2, 1.0 / M3
    KU1, KU2 = -C1 * M3 / C3, M2 * M3 / C3                    # (7), (8)
    iDw = 12.0 / (Ts * L * (L * L + 2.0))                     # eq. (1): w_j = -c_j (j - L/2) iDw, c_j trapezoid
    iSg = 6.0 / (L ** 3 - L)                                  # kernel g_j = j (L - j) iSg on the products
    cG = 6.0 / L ** 3                                         # G_j = cG (L j + L/2 - j^2 - j - 1/3) on u[k-1-j]
    Z = np.zeros((128, 7))                   # ring of the last samples of y1, y2, y3, y2 y3, y1 y3, u1, u2
    S = np.zeros((7, 3))                     # S_m = sum_j j^m z[k - j] over each channel's window
    r = rng.random((L + 1 + n, 3), dtype=np.float32)
    x1, x2, x3 = F1_start, 0.0, F2_start
    u1, u2 = 0.0, -C2 * F1_start * F2_start                   # at rest
    for k in range(-(L + 1), n):             # k < 0: the pre-roll, at rest before t = 0
        y1 = x1 + a * (2.0 * np.float64(r[k + L + 1, 0]) - 1.0)
        y2 = x2 + a * (2.0 * np.float64(r[k + L + 1, 1]) - 1.0)
        y3 = x3 + a * (2.0 * np.float64(r[k + L + 1, 2]) - 1.0)
        z = (y1, y2, y3, y2 * y3, y1 * y3, u1, u2)
        for c in range(7):                   # slide each window (L + 1 samples, the inputs' L) by one
            T = L + 1 if c < 5 else L
            old = Z[(k - T) & 127, c]
            S[c, 2] += 2.0 * S[c, 1] + S[c, 0] - T * T * old
            S[c, 1] += S[c, 0] - T * old
            S[c, 0] += z[c] - old
            Z[k & 127, c] = z[c]
        if k < 0:
            continue

        def eq1(c):
            return -(S[c, 1] - 0.5 * L * S[c, 0] + 0.25 * L * (z[c] - Z[(k - L) & 127, c])) * iDw

        d1, d2, d3 = eq1(0), eq1(1), eq1(2)
        p1, p2 = (L * S[3, 1] - S[3, 2]) * iSg, (L * S[4, 1] - S[4, 2]) * iSg
        w1 = cG * ((0.5 * L - 1.0 / 3.0) * S[5, 0] + (L - 1.0) * S[5, 1] - S[5, 2])
        w2 = cG * ((0.5 * L - 1.0 / 3.0) * S[6, 0] + (L - 1.0) * S[6, 1] - S[6, 2])
        f1 = M1 * d1 - C1 * p1 - w1                           # (10)
        f2 = M2 * d2 - C2 * p2 - w2                           # (11)
        t = k * Ts
        if t < t_start:                                       # Bezier (9)
            F1r, dF1r, F2r, dF2r, ddF2r = F1_start, 0.0, F2_start, 0.0, 0.0
        elif t <= t_start + Tf:
            tau = (t - t_start) / Tf
            p = tau * tau * (6.0 - 8.0 * tau + 3.0 * tau * tau)
            dp = 12.0 * tau * (1.0 - tau) ** 2 / Tf
            ddp = 12.0 * (1.0 - 4.0 * tau + 3.0 * tau * tau) / (Tf * Tf)
            F1r, dF1r = F1_start + (F1_end - F1_start) * p, (F1_end - F1_start) * dp
            F2r, dF2r = F2_start + (F2_end - F2_start) * p, (F2_end - F2_start) * dp
            ddF2r = (F2_end - F2_start) * ddp
        else:
            F1r, dF1r, F2r, dF2r, ddF2r = F1_end, 0.0, F2_end, 0.0, 0.0
        iy1, iF1r = 1.0 / y1, 1.0 / F1r
        v1 = dF1r + K1 * (F1r - y1)                                          # (13)
        v2 = ddF2r + K2 * (dF2r - d3) + K3 * (F2r - y3)                      # (14)
        u1f = M1 * v1 + KU1 * d3 * y3 * iy1 - f1                             # (15)
        u2f = KU2 * (v2 * y1 - d3 * d1) * iy1 * iy1 - C2 * y1 * y3 - f2
        u1, u2 = min(max(u1f, -S1), S1), min(max(u2f, -S2), S2)             # (5)
        o = out[k]
        o[0], o[1], o[2], o[3], o[4], o[5] = x1, x2, x3, y1, y2, y3
        o[6], o[7], o[8], o[9] = u1, u2, u1f, u2f
        o[10] = M1 * dF1r + KU1 * dF2r * F2r * iF1r                           # (7)
        o[11] = KU2 * (ddF2r * F1r - dF2r * dF1r) * iF1r * iF1r - C2 * F1r * F2r   # (8)
        o[12], o[13], o[14], o[15] = f1, f2, d1, d3
        o[16], o[17] = fa1 if t >= ta1 else 0.0, fa2 if t >= ta2 else 0.0
        o[18], o[19] = F1r, F2r
        t0, t1 = t, t + Ts
        while True:
            ts = t1
            if t0 < ta1 < ts:
                ts = ta1
            if t0 < ta2 < ts:
                ts = ta2
            g1, g2, h = u1 + (fa1 if ta1 <= t0 else 0.0), u2 + (fa2 if ta2 <= t0 else 0.0), ts - t0
            a1, a2, a3 = (C1 * x2 * x3 + g1) * iM1, (C2 * x1 * x3 + g2) * iM2, C3 * x1 * x2 * iM3
            b1, b2, b3 = x1 + 0.5 * h * a1, x2 + 0.5 * h * a2, x3 + 0.5 * h * a3
            b1, b2, b3 = (C1 * b2 * b3 + g1) * iM1, (C2 * b1 * b3 + g2) * iM2, C3 * b1 * b2 * iM3
            c1, c2, c3 = x1 + 0.5 * h * b1, x2 + 0.5 * h * b2, x3 + 0.5 * h * b3
            c1, c2, c3 = (C1 * c2 * c3 + g1) * iM1, (C2 * c1 * c3 + g2) * iM2, C3 * c1 * c2 * iM3
            e1, e2, e3 = x1 + h * c1, x2 + h * c2, x3 + h * c3
            e1, e2, e3 = (C1 * e2 * e3 + g1) * iM1, (C2 * e1 * e3 + g2) * iM2, C3 * e1 * e2 * iM3
            x1 += h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + e1)
            x2 += h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + e2)
            x3 += h / 6.0 * (a3 + 2.0 * b3 + 2.0 * c3 + e3)
            if ts >= t1:
                break
            t0 = ts
    return out


def floor_arguments(scenario: ftc_core.Scenario) -> tuple:
    """:func:`floor_loop`'s arguments after its generator, as plain numbers; only for the scenarios
    it covers (the default's options: kernel estimator, Bezier, two steps, compensation on)."""
    s = scenario
    if (s.estimator, s.family, s.loss1, s.loss2, s.replan, s.ftc) != ("kernel", "bezier", 0.0, 0.0, False, True):
        raise ValueError("the floor runs the default options only")
    body = ftc_core.PAPER_BODY
    return (int(round(s.T_end / s.Ts)) + 1, s.Ts, int(round(s.T_win / s.Ts)), s.noise, s.F1_start, s.F2_start,
            s.F1_target, s.F2_target, s.t_start, s.Tf, s.K1, s.K2, s.K3, s.S1, s.S2, s.fa1, s.ta1, s.fa2, s.ta2,
            np.array(body.M), np.array(body.C))


def check_floor(scenario: ftc_core.Scenario, args: tuple) -> float:
    """Largest difference between the floor's record and ``simulate(scenario)``, relative to each
    field's largest value; ``AssertionError`` above :data:`ROUND_OFF`."""
    out = floor_loop(np.random.default_rng(scenario.seed), *args)
    sim = ftc_core.simulate(scenario)
    worst = 0.0
    for name, cols in COLUMNS.items():
        ref = getattr(sim, name)
        assert out[:, cols].shape == ref.shape, name
        worst = max(worst, float(np.max(np.abs(out[:, cols] - ref)) / np.max(np.abs(ref))))
        assert worst <= ROUND_OFF, f"the floor's {name} differs from simulate's by {worst:.1e} (relative)"
    return worst


@contextlib.contextmanager
def plain_python() -> Iterator[None]:
    """Replace every numba dispatcher in the ftc_core modules by its ``.py_func``; restore on exit."""
    with contextlib.ExitStack() as stack:
        for module in MODULES:
            for name, obj in list(vars(module).items()):
                if isinstance(obj, CPUDispatcher):
                    stack.enter_context(mock.patch.object(module, name, obj.py_func))
        assert not any(isinstance(obj, CPUDispatcher) for module in MODULES for obj in vars(module).values())
        yield


def closed_loop_arguments(scenario: ftc_core.Scenario) -> tuple:
    """The positional arguments ``follow`` passes to ``_closed_loop`` for ``scenario``."""
    captured = []
    compiled = simulation._closed_loop

    def record(*args):
        captured.append(args)
        return compiled(*args)

    with mock.patch.object(simulation, "_closed_loop", record):
        simulation.follow(scenario, simulation.scenario_reference(scenario))
    return captured[0]


def timed(fn: Callable[[], object], runs: int, clock: Callable[[], float] = time.perf_counter) -> list[float]:
    """Seconds of ``runs`` calls of ``fn`` on ``clock``."""
    times = []
    for _ in range(runs):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return times


def interleaved(fns: dict[str, Callable[[], object]], rounds: int) -> tuple[dict, dict]:
    """Wall-clock and CPU seconds (this thread's) of each of ``fns``, one call of each per round, the
    order rotating. CPU time leaves out the waits for a core on a shared machine; wall time does not."""
    names = list(fns)
    wall, cpu = {name: [] for name in fns}, {name: [] for name in fns}
    for r in range(rounds):
        for name in names[r % len(names):] + names[: r % len(names)]:
            t0, c0 = time.perf_counter(), time.thread_time()
            fns[name]()
            wall[name].append(time.perf_counter() - t0)
            cpu[name].append(time.thread_time() - c0)
    return wall, cpu


def main(argv: list[str] | None = None) -> None:
    """Check the floor and the plain-Python loop against ``simulate``, then time them and print the ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=60, help="interleaved rounds of the compiled runs")
    parser.add_argument("--py-runs", type=int, default=3, help="timed runs of the plain-Python loop (0: none)")
    opts = parser.parse_args(argv)

    scenario = ftc_core.Scenario()
    n = int(round(scenario.T_end / scenario.Ts)) + 1
    t0 = time.perf_counter()
    ftc_core.simulate(scenario)                                      # JIT compile or load from cache
    fargs = floor_arguments(scenario)
    worst = check_floor(scenario, fargs)
    print(f"warm-up (JIT compile / cache load): {time.perf_counter() - t0:.2f} s")
    print(f"floor and simulate() agree on all {len(COLUMNS)} fields ({n} samples): "
          f"max relative difference {worst:.1e}")

    args = closed_loop_arguments(scenario)
    loop_jit, loop_py = simulation._closed_loop, simulation._closed_loop.py_func
    jit_out = loop_jit(*args)
    with plain_python():
        py_out = loop_py(*args)
    for a, b in zip(jit_out[:-1], py_out[:-1]):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    assert jit_out[-1] == py_out[-1]
    diff = max(float(np.max(np.abs(a - b))) for a, b in zip(jit_out[:-1], py_out[:-1]))
    print(f"numba and plain-Python loops agree on all {len(jit_out) - 1} arrays: max |difference| = {diff:.1e}")

    fresh = iter([scenario.copy(seed=seed) for seed in range(1, opts.runs + 1)])   # made before the timing
    times, cpu = interleaved({"floor": lambda: floor_loop(np.random.default_rng(scenario.seed), *fargs),
                              "simulate()": lambda: ftc_core.simulate(scenario),
                              "new seed": lambda: ftc_core.simulate(next(fresh)),
                              "loop": lambda: loop_jit(*args)}, opts.runs)
    if opts.py_runs:
        with plain_python():
            times["plain Python"] = timed(lambda: loop_py(*args), opts.py_runs)
    med = {name: statistics.median(ts) for name, ts in times.items()}
    cpu_med = {name: statistics.median(ts) for name, ts in cpu.items()}

    print(f"\ndefault scenario: T_end = {scenario.T_end:g} s, Ts = {scenario.Ts:g} s, {n} samples")
    for name, ts in times.items():
        cpu_part = f"   CPU median {cpu_med[name] * 1e3:7.2f} ms" if name in cpu else ""
        print(f"{name:<14s} median {med[name] * 1e3:9.2f} ms   min {min(ts) * 1e3:9.2f} ms   "
              f"({med[name] / n * 1e6:8.3f} us/step, {len(ts)} runs){cpu_part}")
    print("per-run times [ms]:")
    for name, ts in times.items():
        print(f"  {name:<13s}", " ".join(f"{x * 1e3:.{0 if name == 'plain Python' else 2}f}" for x in ts))
    print("against the floor, wall-clock medians:  "
          + "   ".join(f"{name} {med[name] / med['floor']:.2f}x" for name in times if name != "floor"))
    print("against the floor, CPU medians:         "
          + "   ".join(f"{name} {cpu_med[name] / cpu_med['floor']:.2f}x" for name in cpu if name != "floor"))
    if opts.py_runs:
        print(f"plain Python / simulate(): {med['plain Python'] / med['simulate()']:.0f}x (medians), "
              f"{min(times['plain Python']) / min(times['simulate()']):.0f}x (minima)")

if __name__ == "__main__":
    main()
