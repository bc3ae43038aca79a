"""Heavy neighbours: an ordinary student's update latency beside students at the page's heaviest settings.

Serves this tree and a git revision (``--before``, default ``main``, checked out with ``git
worktree`` into a temporary folder and removed after) one after the other, each with ``panel
serve`` and the classroom options on 127.0.0.1 (:func:`bench_classroom_client.start_server`). On each,
one protocol-level student (:class:`bench_classroom_client.Student`) moves *Fault amplitude F_a,1* every
``--period`` s for ``--seconds`` s, first alone, then beside ``--heavy`` students who opened
``/main?Ts=0.0003&T_end=60&T_win=0.6&estimator=savgol`` and move the same slider every
``--heavy-period`` s. Prints the ordinary student's p50/p95 per phase and tree, side by side, the
ratio with neighbours to alone, and the goal (p95 at most 1 s and 3 x alone + 300 ms, the
median alone). Every phase is bounded in time.

Usage: ``python bench/bench_neighbours.py [--before main] [--heavy 3] [--seconds 40] [--period 1]
[--heavy-period 0.3]``.
"""
from __future__ import annotations

import argparse
import asyncio
import subprocess
import tempfile
import time
from pathlib import Path

from bench_classroom_client import ROOT, Student, quantile, start_server, stop_server
from bench_dashboard import free_port

HEAVY_PAGE = "/main?Ts=0.0003&T_end=60&T_win=0.6&estimator=savgol"   # the heaviest the page allows
OPENED_TIMEOUT = 240.0           # until every heavy page shows its first (heavy) run


async def ordinary_beside(base: str, heavy: int, seconds: float, period: float, heavy_period: float) -> Student:
    """The ordinary student's run, once ``heavy`` heavy students have opened their pages and move."""
    heavies = [Student(page=HEAVY_PAGE) for _ in range(heavy)]
    tasks = [asyncio.ensure_future(h.run(base, 0.1 * k, seconds + OPENED_TIMEOUT, heavy_period))
             for k, h in enumerate(heavies)]
    deadline = time.monotonic() + OPENED_TIMEOUT
    while any(h.open_time is None and h.error is None for h in heavies) and time.monotonic() < deadline:
        await asyncio.sleep(0.5)
    student = Student()
    try:
        await student.run(base, 0.0, seconds, period)
    finally:
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
    errors = [h.error for h in heavies if h.error] + ([student.error] if student.error else [])
    if errors:
        print("  errors:", "; ".join(errors))
    if heavy:
        print(f"  heavy students: {sum(len(h.latencies) for h in heavies)} updates, p50 "
              f"{1000 * quantile([x for h in heavies for x in h.latencies], 0.5):.0f} ms")
    return student


def measure(tree: Path, opts) -> dict[str, list[float]]:
    """The ordinary student's latencies [s] alone and beside the heavy students, on ``tree``'s server."""
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    proc = start_server(port, root=tree)
    try:
        out = {}
        for phase, heavy in (("alone", 0), ("beside", opts.heavy)):
            print(f"{tree}: {phase} ...", flush=True)
            student = asyncio.run(ordinary_beside(base, heavy, opts.seconds, opts.period, opts.heavy_period))
            out[phase] = student.latencies
        return out
    finally:
        stop_server(proc)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", default="main", help="git revision to compare with (default main)")
    parser.add_argument("--heavy", type=int, default=3, help="students at the heaviest settings")
    parser.add_argument("--seconds", type=float, default=40.0, help="the ordinary student's slider activity [s]")
    parser.add_argument("--period", type=float, default=1.0, help="seconds between the ordinary student's moves")
    parser.add_argument("--heavy-period", type=float, default=0.3, help="seconds between a heavy student's moves")
    opts = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        before = Path(tmp) / "before"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(before), opts.before],
                       check=True)
        try:
            results = {opts.before: measure(before, opts), "this tree": measure(ROOT, opts)}
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(before)], check=True)
    print(f"an ordinary student moving a slider every {opts.period:g} s for {opts.seconds:g} s, alone and beside "
          f"{opts.heavy} students at {HEAVY_PAGE} moving every {opts.heavy_period:g} s")
    print(f"{'tree':<12} | {'alone p50':>9} {'p95':>6} | {'beside p50':>10} {'p95':>6} {'n':>3} | "
          f"{'p95 ratio':>9} | goal: p95 <= min(1 s, 3 x alone p50 + 300 ms)")
    for name, r in results.items():
        a50, a95 = (1000 * quantile(r["alone"], q) for q in (0.5, 0.95))
        b50, b95 = (1000 * quantile(r["beside"], q) for q in (0.5, 0.95))
        goal = min(1000.0, 3 * a50 + 300)
        print(f"{name:<12} | {a50:>9.0f} {a95:>6.0f} | {b50:>10.0f} {b95:>6.0f} {len(r['beside']):>3} | "
              f"{b95 / a95:>8.1f}x | {goal:.0f} ms: {'met' if b95 <= goal else 'missed'}")


if __name__ == "__main__":
    main()
