"""bench_classroom's arrivals (the default, ``--hall``, ``--reuse``): a class arriving, against the classroom
options of one process and of two behind HAProxy; page open, server CPU per page, in-class updates."""
from __future__ import annotations

import asyncio
import collections
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from bench_classroom_client import (OPEN_TIMEOUT, ROOT, STARTUP_TIMEOUT, Student, classroom_env, cpu_seconds,
                                     free_port, machine_jiffies, quantile, rss_mb, stop_server)


# -- a class arriving (issue 19): 1 student; 30 over 30 s; 30 at once, beside 5 already in ----------

ARRIVALS = (("1 student", 1, 0.0), ("30 over 30 s", 30, 30.0), ("30 at once", 30, 0.0))
HALL = (("100 over 60 s", 100, 60.0),    # --hall: a lecture hall arriving (issue 32) ...
        ("100 again", 100, 60.0))        # ... and the next lecture's, once the pool has grown to the first's
# --reuse: 30 at once, then 60 more 10 s later (issue 34), against Panel's own --reuse-sessions warm --warm
REUSE = (("30, 60 at 10 s", 90, (0.0,) * 30 + (10.0,) * 60),)
REUSE_SERVINGS = (("pool", {}, ()),
                  ("reuse warm, stock", {"FTC_STOCK": "1"}, ("--reuse-sessions", "warm", "--warm")))
"""--reuse's configurations: (label, environment, panel serve options). The pool is the classroom's default; Panel's
reuse is measured in stock mode (app/stock.py), since the classroom's build order wraps the same ``DocHandler.get``."""
IN_CLASS = 5                     # students already in, moving their sliders while the others arrive
IN_CLASS_PERIOD = 1.0            # s between an in-class student's slider moves
POOL_REFILL = 20.0               # s between the in-class students' arrival and the class's
QUIET_AFTER = 3.0                # s before the server's idleness is checked
QUIET_CPU = 0.05                 # server CPU [s] per second below which the server is idle
CLASS_OPEN_TIMEOUT = 600.0       # one page open while a class arrives (a busy shared machine)


@dataclass
class Serving:
    """The processes serving one configuration: ``tree``'s app, ``procs`` processes (behind HAProxy
    when more than one)."""

    label: str
    base: str
    servers: list[subprocess.Popen]
    proxy: subprocess.Popen | None = None

    def cpu(self) -> float:
        return sum(cpu_seconds(p.pid) for p in self.servers)

    def rss(self) -> list[float]:
        """Resident memory [MB] of each serving process."""
        return [rss_mb(p.pid) for p in self.servers]

    def stop(self) -> None:
        for p in ([self.proxy] if self.proxy else []) + self.servers:
            stop_server(p)


def start_serving(label: str, tree: Path, procs: int, tmp: Path, pool: int | None = None,
                  environ: Mapping[str, str] | None = None, options: Sequence[str] = ()) -> Serving:
    """``procs`` ``panel serve`` processes of ``tree``'s app with the classroom options on 127.0.0.1
    (at least ``pool`` pages built ahead, default ``app.serve.default_pool(procs)``, where ``tree`` has one, within the
    default memory budget ``app.serve.default_pool_memory(procs)``), behind
    HAProxy when ``procs`` > 1; ``environ`` added to their environment, ``options`` to their command line."""
    from app.serve import backend_args, default_pool, default_pool_memory, pool_env, proxy_config, wait_ready

    port = free_port()
    env = classroom_env(os.environ)
    backends = [port] if procs == 1 else [free_port() for _ in range(procs)]
    servers = []
    try:
        for b in backends:
            args = backend_args("127.0.0.1", port, b)
            args = [str(tree / "app" / "main.py"), *args[1:], *options]
            servers.append(subprocess.Popen([sys.executable, "-m", "panel", "serve", *args], cwd=tree,
                                            env={**pool_env(env, b, default_pool(procs) if pool is None else pool,
                                                            public_port=port, budget_mb=default_pool_memory(procs)),
                                                 "PYTHONPATH": str(tree), **(environ or {})},
                                            stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT))
        wait_ready(backends, servers, STARTUP_TIMEOUT)
        proxy = None
        if procs > 1:
            config = tmp / f"haproxy-{port}.cfg"
            config.write_text(proxy_config(port, backends, "127.0.0.1"))
            proxy = subprocess.Popen(["haproxy", "-db", "-f", str(config)], stdout=subprocess.DEVNULL,
                                     stderr=subprocess.STDOUT)
            wait_ready([port], [*servers, proxy], STARTUP_TIMEOUT)
    except BaseException:
        for proc in servers:
            stop_server(proc)
        raise
    return Serving(label, f"http://127.0.0.1:{port}", servers, proxy)


async def wait_quiet(serving: Serving, limit: float = 60.0) -> None:
    """Wait (at most ``limit`` s) until the server uses less than QUIET_CPU s of CPU per second, from
    QUIET_AFTER s on (a pool of pages built ahead starts building after 2 s without a page request)."""
    await asyncio.sleep(QUIET_AFTER)
    end = time.monotonic() + limit
    before = serving.cpu()
    while time.monotonic() < end:
        await asyncio.sleep(1.0)
        now = serving.cpu()
        if now - before < QUIET_CPU:
            return
        before = now


@dataclass
class Arrival:
    """One arrival phase of one configuration."""

    serving: str
    arrival: str
    students: list[Student]
    inside: list[Student]
    cpu: float                       # the server's CPU time [s] from the first GET until it is idle again
    window: tuple[float, float]      # perf_counter() of the first GET and of the last page open
    busy: float = float("nan")       # share of the machine's cores in use during that window
    others: float = float("nan")     # CPU [s] of that window used by neither the server nor this script
    rss: tuple[list[float], list[float]] = ([], [])   # MB per serving process before the arrival, at its last page

    def opens(self) -> list[float]:
        return [c.open_time for c in self.students if c.open_time is not None]

    def in_class(self) -> list[float]:
        """Update latencies [s] of the students already in, for changes sent while the class arrived."""
        return [lat for c in self.inside for lat, t in zip(c.latencies, c.sent) if self.window[0] <= t <= self.window[1]]


async def arrive(serving: Serving, arrival: str, n: int, spread: float | Sequence[float], inside: int) -> Arrival:
    """``inside`` students open their pages; then ``n`` arrive, evenly over ``spread`` s (0: at once; a
    sequence: each student's delay [s]),
    while those already in move their sliders every IN_CLASS_PERIOD s; each page stays open until
    every page is open."""
    base, hold = serving.base, time.perf_counter() + 10 * OPEN_TIMEOUT
    in_class = [Student(stay_until=hold) for _ in range(inside)]
    tasks = [asyncio.ensure_future(s.run(base, 0.0, 10 * OPEN_TIMEOUT, IN_CLASS_PERIOD)) for s in in_class]
    while any(s.open_time is None and s.error is None for s in in_class):
        await asyncio.sleep(0.2)
    if inside:
        await asyncio.sleep(POOL_REFILL)                # the pages taken by those inside are built again
    cpu0, t0, (busy0, total0), own0 = serving.cpu(), time.perf_counter(), machine_jiffies(), time.process_time()
    rss0 = serving.rss()
    students = [Student(stay_until=hold, open_timeout=CLASS_OPEN_TIMEOUT) for _ in range(n)]
    delays = spread if isinstance(spread, Sequence) else [spread * k / n for k in range(n)]
    tasks += [asyncio.ensure_future(s.run(base, delay, 0.0, 1.0)) for delay, s in zip(delays, students)]
    while any(s.open_time is None and s.error is None for s in students):
        await asyncio.sleep(0.1)
    t1, (busy1, total1), own1, window_cpu = (time.perf_counter(), machine_jiffies(), time.process_time(),
                                             serving.cpu() - cpu0)
    rss1 = serving.rss()
    for s in in_class + students:
        s.stay_until = 0.0
    for task in tasks:
        task.cancel()
    await asyncio.gather(*tasks, return_exceptions=True)
    await wait_quiet(serving, limit=180.0)           # the pool built again
    others = (busy1 - busy0) / os.sysconf("SC_CLK_TCK") - window_cpu - (own1 - own0)
    return Arrival(serving.label, arrival, students, in_class, serving.cpu() - cpu0, (t0, t1),
                   (busy1 - busy0) / max(total1 - total0, 1), others, (rss0, rss1))


def class_report(rows: list[Arrival]) -> None:
    """The table of page-open times, CPU per page and in-class update latency, then the ratios of
    each configuration to the first ("before") one with the same number of processes."""
    print(f"{'serving':<22} | {'arrival':<13} | {'page open [s]':^20} | lost | ahead | {'server CPU':^10} | "
          f"{'in-class update [ms]':^20} | {'meanwhile':^12}")
    print(f"{'':<22} | {'':<13} | {'p50':>6} {'p95':>6} {'max':>6} |      |       | {'per page':>10} | "
          f"{'p50':>6} {'p95':>6} {'n':>6} {'t/o':>4} | busy  others")
    for r in rows:
        opens, lat = r.opens(), [1000 * x for x in r.in_class()]
        lost = sum(s.open_time is None for s in r.students)
        print(f"{r.serving:<22} | {r.arrival:<13} | {quantile(opens, 0.5):>6.2f} {quantile(opens, 0.95):>6.2f} "
              f"{max(opens, default=float('nan')):>6.2f} | {lost:>4} | {sum(s.built_ahead for s in r.students):>5} | "
              f"{r.cpu / len(r.students):>9.2f}s | "
              f"{quantile(lat, 0.5):>6.0f} {quantile(lat, 0.95):>6.0f} {len(lat):>6} "
              f"{sum(c.timeouts for c in r.inside):>4} | {100 * r.busy:>3.0f}% {r.others:>6.1f}s")
    print("meanwhile: from the first GET to the last page open, the share of the machine's cores in use, and the CPU "
          "of processes other than the server and this script (another user's, Chromium left over)")
    for r in rows:
        (before, after), n = r.rss, len(r.students) + len(r.inside)
        if before:
            print(f"  {r.serving}, {r.arrival}: RSS per process {' / '.join(f'{b:.0f}' for b in before)} MB before, "
                  f"{' / '.join(f'{a:.0f}' for a in after)} MB at the last page open: "
                  f"{(sum(after) - sum(before)) / max(len(r.students), 1):.1f} MB per page arrived "
                  f"({n} pages open, pool pages counted before)")
    for r in rows:
        errors = collections.Counter(c.error for c in r.students + r.inside if c.error)
        for error, count in errors.items():
            print(f"  {r.serving}, {r.arrival}: {count} x {error}")
    by_key = {(r.serving, r.arrival): r for r in rows}
    for r in rows:
        before = by_key.get((r.serving.replace("after", "before"), r.arrival))
        if before is None or before is r or not before.opens() or not r.opens():
            continue
        print(f"{r.serving}, {r.arrival}: page open p95 {quantile(r.opens(), 0.95) / quantile(before.opens(), 0.95):.2f}"
              f" x before, p50 {quantile(r.opens(), 0.5) / quantile(before.opens(), 0.5):.2f} x, server CPU per page "
              f"{r.cpu / before.cpu:.2f} x")


def run_class(before: Path | None, procs: Sequence[int], pool: int | None = None, arrivals=ARRIVALS) -> None:
    """Every arrival against each configuration: the code of ``before`` (if given) and this tree,
    for each number of processes; the configurations take turns, so that both see the same machine; ``pool``
    pages built ahead per process (default ``app.serve.default_pool``)."""
    rows: list[Arrival] = []
    trees = [("before", before)] * (before is not None) + [("after", ROOT)]
    with tempfile.TemporaryDirectory(prefix="bench-class-") as tmp:
        for n_procs in procs:
            for name, tree in trees:
                label = f"{name}, {n_procs} proc" + "s" * (n_procs > 1)
                serving = start_serving(label, tree, n_procs, Path(tmp), pool)
                try:
                    asyncio.run(wait_quiet(serving, limit=120.0 + 5.0 * (pool or 0)))   # the pool filled
                    for arrival, n, spread in arrivals:
                        rows.append(asyncio.run(arrive(serving, arrival, n, spread, IN_CLASS if n > 1 else 0)))
                        print(f"  {label}, {arrival}: p95 {quantile(rows[-1].opens(), 0.95):.2f} s", flush=True)
                finally:
                    serving.stop()
    print(f"arrivals against the classroom options on 127.0.0.1 ({IN_CLASS} students already in move a slider "
          f"every {IN_CLASS_PERIOD:g} s while the class arrives; CPU per page: the server's from the first GET until idle)")
    class_report(rows)


def run_reuse(procs: Sequence[int], pool: int | None = None, rounds: int = 1) -> None:
    """:data:`REUSE` against each of :data:`REUSE_SERVINGS`, ``rounds`` times, taking turns so that both see the
    same machine; prints the table and the ratios of Panel's reuse to the pool."""
    rows: list[Arrival] = []
    with tempfile.TemporaryDirectory(prefix="bench-reuse-") as tmp:
        for n_procs in procs:
            for k in range(rounds):
                for name, environ, options in REUSE_SERVINGS:
                    label = f"{name}, {n_procs} proc" + "s" * (n_procs > 1) + f" #{k + 1}" * (rounds > 1)
                    serving = start_serving(label, ROOT, n_procs, Path(tmp), pool if name == "pool" else 0,
                                            environ, options)
                    try:
                        asyncio.run(wait_quiet(serving, limit=120.0 + 5.0 * (pool or 30)))   # the pool filled
                        for arrival, n, spread in REUSE:
                            rows.append(asyncio.run(arrive(serving, arrival, n, spread, IN_CLASS)))
                            print(f"  {label}, {arrival}: p95 {quantile(rows[-1].opens(), 0.95):.2f} s", flush=True)
                    finally:
                        serving.stop()
    print(f"30 students at once, 60 more 10 s later, {IN_CLASS} already in moving a slider every {IN_CLASS_PERIOD:g} s "
          f"(load average {os.getloadavg()[0]:.1f}): the pool against Panel's --reuse-sessions warm --warm")
    class_report(rows)
    for p, r in zip(rows[0::2], rows[1::2]):           # each round: the pool's row, then Panel's reuse
        if r.opens() and p.opens():
            print(f"{r.serving} / {p.serving}: page open p50 {quantile(r.opens(), 0.5) / quantile(p.opens(), 0.5):.2f} x, "
                  f"p95 {quantile(r.opens(), 0.95) / quantile(p.opens(), 0.95):.2f} x, server CPU per page "
                  f"{r.cpu / p.cpu:.2f} x, in-class update p95 "
                  f"{quantile(r.in_class(), 0.95) / quantile(p.in_class(), 0.95):.2f} x")
