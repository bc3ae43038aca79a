"""Benchmark :func:`ftc_core.simulate` (numba) against the identical loop in plain Python.

The compiled run is the default scenario (20 s at Ts = 1 ms, 20 001 samples),
timed after JIT warm-up. The plain-Python run calls the *same* loop,
``ftc_core.simulation._closed_loop.py_func``, with the arguments that
``follow`` builds (captured from a real call), while every numba
dispatcher it reaches (tracking law, fault equations, reference evaluation,
RK4, fault model, saturation and their own helpers) is temporarily replaced by its
``.py_func`` in its module namespace. Both loops run the full 20 s; the arrays
are checked equal before any timing.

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
from numba.core.registry import CPUDispatcher

import ftc_core
from ftc_core import control, fault_estimation, faults, flatness, plant, reference, saturation, simulation

MODULES = (simulation, control, fault_estimation, faults, flatness, plant, reference, saturation)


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


def timed(fn: Callable[[], object], runs: int) -> list[float]:
    """Wall-clock seconds of ``runs`` calls of ``fn``."""
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


def main(argv: list[str] | None = None) -> None:
    """Check that both loops agree, then time them and print the ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30, help="timed runs of the compiled simulate()")
    parser.add_argument("--py-runs", type=int, default=3, help="timed runs of the plain-Python loop")
    opts = parser.parse_args(argv)

    scenario = ftc_core.Scenario()
    n = int(round(scenario.T_end / scenario.Ts)) + 1
    t0 = time.perf_counter()
    ftc_core.simulate(scenario)                                      # JIT compile or load from cache
    print(f"warm-up (JIT compile / cache load): {time.perf_counter() - t0:.2f} s")

    args = closed_loop_arguments(scenario)
    loop_jit, loop_py = simulation._closed_loop, simulation._closed_loop.py_func
    jit_out = loop_jit(*args)
    with plain_python():
        py_out = loop_py(*args)
    for a, b in zip(jit_out[:-1], py_out[:-1]):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    assert jit_out[-1] == py_out[-1]
    worst = max(float(np.max(np.abs(a - b))) for a, b in zip(jit_out[:-1], py_out[:-1]))
    print(f"numba and plain-Python loops agree on all {len(jit_out) - 1} arrays ({n} samples): "
          f"max |difference| = {worst:.1e}")

    jit = timed(lambda: ftc_core.simulate(scenario), opts.runs)
    jit_loop = timed(lambda: loop_jit(*args), opts.runs)
    with plain_python():
        py = timed(lambda: loop_py(*args), opts.py_runs)

    def line(label, ts):
        per_step = statistics.median(ts) / n * 1e6
        print(f"{label:<36s} median {statistics.median(ts) * 1e3:10.2f} ms   min {min(ts) * 1e3:10.2f} ms"
              f"   ({per_step:8.3f} us/step, {len(ts)} runs)")

    print(f"\ndefault scenario: T_end = {scenario.T_end:g} s, Ts = {scenario.Ts:g} s, {n} samples")
    line("simulate() [numba]", jit)
    line("_closed_loop [numba, loop only]", jit_loop)
    line("_closed_loop.py_func [plain Python]", py)
    print("per-run times [ms]:")
    print("  simulate()   ", " ".join(f"{x * 1e3:.2f}" for x in jit))
    print("  numba loop   ", " ".join(f"{x * 1e3:.2f}" for x in jit_loop))
    print("  Python loop  ", " ".join(f"{x * 1e3:.0f}" for x in py))
    for label, ref in (("simulate()", jit), ("numba loop", jit_loop)):
        print(f"speed-up plain-Python loop / {label}: {statistics.median(py) / statistics.median(ref):.0f}x "
              f"(medians), {min(py) / min(ref):.0f}x (minima)")


if __name__ == "__main__":
    main()
