"""``simulate()`` with each fault estimator, side by side in one process, as ratios to ``"kernel"``.

Every estimator runs the default scenario (20 s at Ts = 1 ms, 20 001 samples) in
the same compiled closed loop; only ``Scenario.estimator`` changes. After a JIT
warm-up the estimators take turns for ``--rounds`` rounds (the order rotates each
round, so the machine's load hits all alike); a round times ``--runs`` calls of
each. Printed: the median time per run (of the rounds' medians), per step, and
the ratio to ``"kernel"``, also the extra cost per step over ``"kernel"``; and
the ratio of the fastest runs, steadier on a loaded machine.

Usage: ``python bench/bench_estimators.py [--rounds N] [--runs M] [--estimators NAME ...] [--scenario k=v ...]``
"""
from __future__ import annotations

import argparse
import statistics
import time

from bench_revisions import parse_value           # bench/ is on the path of a script run from it

import ftc_core
from ftc_core.fault_estimation import ESTIMATORS


def timed_runs(scenario: ftc_core.Scenario, runs: int) -> list[float]:
    """Seconds of each of ``runs`` calls of ``simulate(scenario)``."""
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        ftc_core.simulate(scenario)
        times.append(time.perf_counter() - t0)
    return times


def main(argv: list[str] | None = None) -> dict[str, float]:
    """Time every estimator; print the table; return the median seconds per run by estimator."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--estimators", nargs="*", default=list(ESTIMATORS), choices=list(ESTIMATORS))
    parser.add_argument("--scenario", nargs="*", default=[], metavar="NAME=VALUE")
    opts = parser.parse_args(argv)
    overrides = {k: parse_value(v) for k, v in (item.split("=", 1) for item in opts.scenario)}
    names = list(dict.fromkeys(["kernel", *opts.estimators]))
    scenarios = {n: ftc_core.Scenario(**overrides, estimator=n) for n in names}
    for s in scenarios.values():                          # compile (or load numba's cache) before timing
        ftc_core.simulate(s)
    rounds = {n: [] for n in names}
    fastest = {n: float("inf") for n in names}
    for r in range(opts.rounds):
        for n in names[r % len(names):] + names[: r % len(names)]:
            times = timed_runs(scenarios[n], opts.runs)
            rounds[n].append(statistics.median(times))
            fastest[n] = min(fastest[n], *times)
    s0 = scenarios["kernel"]
    steps = int(round(s0.T_end / s0.Ts)) + 1
    med = {n: statistics.median(v) for n, v in rounds.items()}
    print(f"simulate({overrides or 'default'}), {steps} steps; {opts.rounds} rotating rounds of {opts.runs} runs")
    print(f"{'estimator':<10} {'median':>9} {'per step':>10} {'/ kernel':>9} {'extra per step':>15} "
          f"{'fastest':>9} {'/ kernel':>9}   rounds [ms]")
    for n in names:
        extra = (med[n] - med["kernel"]) / steps * 1e6
        print(f"{n:<10} {med[n] * 1e3:7.2f} ms {med[n] / steps * 1e6:7.3f} us {med[n] / med['kernel']:9.2f} "
              f"{extra:+12.3f} us {fastest[n] * 1e3:6.2f} ms {fastest[n] / fastest['kernel']:9.2f}   "
              f"{' '.join(f'{x * 1e3:.2f}' for x in rounds[n])}")
    return med


if __name__ == "__main__":
    main()
