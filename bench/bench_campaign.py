"""Benchmark campaigns: a plain serial loop, local processes, a 2-worker Dask LocalCluster; memory at 1e5 cases.

Speed: one campaign (``--cases`` around the default scenario, fault amplitudes
over a grid that holds every class, two seeds per point) is run

* as the plain serial loop a user would write (``evaluate`` per case, the row
  function of the campaign, in this process with numba's and the BLAS's default threads);
* serially with one thread per case (``run_chunk`` over all cases, in this process);
* by ``Campaign.run()`` as a user calls it (2 local processes, their start-up included);
* on warm pools of 1 and 2 processes (the scaling);
* on a ``LocalCluster`` of 2 single-threaded worker processes (its start-up reported apart),

side by side, and the tables are checked identical. Memory: a campaign of
``--memory-cases`` short, cheap cases on the local processes; the resident
memory of this process and of the workers is sampled as the cases come in.

Usage: ``python bench/bench_campaign.py [--cases N] [--memory-cases M]``
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np
import pandas as pd
import psutil

from ftc_core import Scenario
from ftc_core.campaign import Campaign, local_pool
from ftc_core.campaign.cases import evaluate, run_chunk

MB = 2**20


def speed_campaign(n_cases: int) -> Campaign:
    """About ``n_cases`` cases: ``F_a1 x F_a2`` over the limits (all classes), two seeds each."""
    side = max(2, round(np.sqrt(n_cases / 2)))
    return Campaign(vary={"fa1": np.linspace(-1.0, 1.0, side), "fa2": np.linspace(-0.6, 0.6, side)}, seeds=(0, 1))


def timed(fn) -> tuple[float, object]:
    """Wall time of ``fn()`` [s] and its result."""
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def speed(n_cases: int) -> None:
    """Time the ways side by side and check that their tables agree."""
    from distributed import Client, LocalCluster

    campaign = speed_campaign(n_cases)
    n = len(campaign)
    evaluate(campaign.values(0))                                               # numba warm in this process
    print(f"speed: {n} cases ({campaign}); load average before: {os.getloadavg()[0]:.1f}")
    t_loop, rows = timed(lambda: [evaluate(campaign.values(i)) for i in range(n)])
    t_single, _ = timed(lambda: run_chunk(campaign.values(0), campaign.design, range(n)))   # every case sets its own values
    default = campaign.run(progress=False)                                     # what a user gets: pool start-up included
    warm = {}
    for workers in (1, 2):
        with local_pool(workers) as pool:
            campaign.run(client=pool, progress=False, workers=workers, chunk_size=1)   # start and warm the workers
            warm[workers] = campaign.run(client=pool, progress=False, workers=workers)
    t0 = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        t_cluster = time.perf_counter() - t0
        dask = campaign.run(client=client, progress=False)
    for other in (warm[1], warm[2], dask):
        pd.testing.assert_frame_equal(other.table, default.table, check_exact=True)
    assert [r["verdict"] for r in rows] == default.table["verdict"].tolist()
    print(f"  {'':48s} {'wall [s]':>9s} {'cases/s':>8s} {'vs loop':>8s}")
    for name, seconds in (("plain serial loop (this process, default threads)", t_loop),
                          ("serial, one thread per case (this process)", t_single),
                          ("Campaign.run(): 2 processes, start-up included", default.elapsed),
                          ("Campaign.run(): 1 warm process", warm[1].elapsed),
                          ("Campaign.run(): 2 warm processes", warm[2].elapsed),
                          ("Campaign.run(client=LocalCluster(2 workers))", dask.elapsed)):
        print(f"  {name:48s} {seconds:9.1f} {n / seconds:8.1f} {t_loop / seconds:7.2f}x")
    scaling = warm[1].elapsed / warm[2].elapsed
    print(f"  scaling 1 -> 2 warm processes: {scaling:.2f}x = {scaling / 2:.2f} x cores; LocalCluster start-up "
          f"{t_cluster:.1f} s (not counted); load average after: {os.getloadavg()[0]:.1f}")
    print("  tables identical: default = 1 = 2 warm processes = LocalCluster; the loop's verdicts equal")


def memory(n_cases: int) -> None:
    """Run ``n_cases`` short cases; print the resident memory of this process and the workers over time."""
    seeds = 100
    base = Scenario(T_end=8.0, t_start=0.5, ta1=2.0, ta2=5.0)            # 8 s runs, accommodable faults
    campaign = Campaign(base, vary={"fa1": np.linspace(-0.3, 0.3, max(1, n_cases // seeds))}, seeds=range(seeds))
    me = psutil.Process()
    samples, marks = [], iter(np.linspace(0.1, 1.0, 10))
    mark = next(marks)

    def sample(done: int, total: int) -> None:
        nonlocal mark
        if done >= mark * total:
            helpers = sorted(p.memory_info().rss for p in me.children(recursive=True))
            samples.append((done, me.memory_info().rss, helpers))
            mark = next(marks, 2.0)

    before = me.memory_info().rss
    result = campaign.run(progress=sample)
    print(f"memory: {len(campaign)} cases in {result.elapsed:.0f} s ({result.cases_per_second:.0f} cases/s); "
          f"this process {before / MB:.0f} MB before; table {result.table.memory_usage(deep=True).sum() / MB:.1f} MB")
    print(f"  {'cases done':>10s} {'this process [MB]':>18s}  child processes [MB] (fork server, workers, ...)")
    for done, rss, helpers in samples:
        print(f"  {done:10d} {rss / MB:18.0f}  {', '.join(f'{h / MB:.0f}' for h in helpers)}")


def main(argv: list[str] | None = None) -> None:
    """Run the speed comparison, then the memory run."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=400, help="cases of the speed comparison (default 400)")
    ap.add_argument("--memory-cases", type=int, default=100_000, help="cases of the memory run (default 1e5; 0: skip)")
    opts = ap.parse_args(argv)
    speed(opts.cases)
    if opts.memory_cases:
        memory(opts.memory_cases)


if __name__ == "__main__":
    main()
