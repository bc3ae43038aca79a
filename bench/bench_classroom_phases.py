"""bench_classroom's phases (``--phases``): update latency, page open, memory and CPU of N protocol-level
students, of one beside the heaviest runs, and of Chromium pages, against one server."""
from __future__ import annotations

import asyncio
import collections
import os
import shlex
import time
from dataclasses import dataclass

from bench_classroom_client import (Client, SETTLE, classroom_args, cpu_seconds, free_port, machine_jiffies,
                                     quantile, rss_mb, run_chromium, run_students, start_server, stop_server)


# -- the report ------------------------------------------------------------------------------------

@dataclass
class Phase:
    """Results of one phase (a client kind and a number of sessions)."""

    kind: str
    n: int
    clients: list[Client]
    rss_before: float
    rss_after: float
    cpu: float                       # the server's CPU time [s]
    machine_cpu: float               # CPU time [s] of every process on the machine during the phase
    wall: float
    busy: float                      # share of the machine's cores busy during the phase

    @property
    def client_cpu(self) -> float:
        """CPU time [s] of everything but the server: the clients (this script, Playwright,
        Chromium) and whatever else ran on the machine meanwhile."""
        return self.machine_cpu - self.cpu

    def latencies(self) -> list[float]:
        """Every update latency [s] of the phase (a heavy student's apart)."""
        return [x for c in self.clients if not getattr(c, "heavy", False) for x in c.latencies]

    def opens(self) -> list[float]:
        """Every page-open time [s] of the phase."""
        return [c.open_time for c in self.clients if c.open_time is not None]


def report(phases: list[Phase]) -> None:
    """Print the table, the ratios to N = 1 and the size of the initial document."""
    print(f"{'':<12} | {'update latency [ms]':<31} | {'page open [s]':<20} | {'RSS [MB]':<20} | "
          f"{'CPU [s]':<12} | {'':<6} | {'':<4} |")
    print(f"{'clients':<9}{'N':>3} | {'p50':>5} {'p95':>5} {'max':>5} {'n':>4} {'skip':>4} {'t/o':>3} | "
          f"{'p50':>6} {'p95':>6} {'max':>6} | {'before':>6} {'after':>6} {'growth':>6} | {'server':>6} "
          f"{'client':>6} | {'wall s':>6} | busy | errors")
    for ph in phases:
        lat = [1000 * x for x in ph.latencies()]
        opens = ph.opens()
        errors = sum(c.error is not None for c in ph.clients)
        print(f"{ph.kind:<9}{ph.n:>3} | {quantile(lat, 0.5):>5.0f} {quantile(lat, 0.95):>5.0f} "
              f"{max(lat, default=float('nan')):>5.0f} {len(lat):>4} {sum(c.skipped for c in ph.clients):>4} "
              f"{sum(c.timeouts for c in ph.clients):>3} | {quantile(opens, 0.5):>6.2f} {quantile(opens, 0.95):>6.2f} "
              f"{max(opens, default=float('nan')):>6.2f} | {ph.rss_before:>6.0f} {ph.rss_after:>6.0f} "
              f"{ph.rss_after - ph.rss_before:>+6.0f} | {ph.cpu:>6.1f} {ph.client_cpu:>6.1f} | {ph.wall:>6.1f} | "
              f"{100 * ph.busy:>3.0f}% | {errors}")
    for kind in dict.fromkeys(ph.kind for ph in phases):
        runs = [ph for ph in phases if ph.kind == kind]
        base = quantile(runs[0].latencies(), 0.5)
        base_open = quantile(runs[0].opens(), 0.5)
        ratios = ", ".join(f"N={ph.n}: update {quantile(ph.latencies(), 0.95) / base:.1f}x, "
                           f"open {quantile(ph.opens(), 0.95) / base_open:.1f}x" for ph in runs)
        print(f"{kind}: p95 at N / median at N={runs[0].n}: {ratios}")
    alone = next((ph for ph in phases if ph.kind == "protocol" and ph.n == 1), None)
    for ph in (ph for ph in phases if ph.kind == "heavy" and alone is not None):
        median = 1000 * quantile(alone.latencies(), 0.5)
        print(f"heavy neighbour: {ph.n} student(s) beside the heaviest allowed runs: p95 "
              f"{1000 * quantile(ph.latencies(), 0.95):.0f} ms against 3 x {median:.0f} ms (median alone) + 300 ms "
              f"= {3 * median + 300:.0f} ms")
    for ph in phases:
        errors = collections.Counter(c.error for c in ph.clients if c.error)
        for error, count in errors.items():
            print(f"  {ph.kind} N={ph.n}: {count} x {error}")
        if ph.n > 1:
            print(f"  {ph.kind} N={ph.n}: {(ph.rss_after - ph.rss_before) / ph.n:.1f} MB more per session")
    student = next((c for ph in phases for c in ph.clients if getattr(c, "n_models", 0)), None)
    if student is not None:
        print(f"a page until its outputs are drawn: HTML {student.html_bytes / 1024:.0f} kB, then over the websocket "
              f"{student.doc_bytes / 1024:.0f} kB (the document, then the plots sent after it) with "
              f"{student.n_models} models")
    page = next((c for ph in phases for c in ph.clients if getattr(c, "resource_bytes", 0)), None)
    if page is not None:
        print(f"Chromium: page, scripts and style sheets {page.resource_bytes / 1024:.0f} kB as transferred")


def run_phases(args) -> None:
    """The phases of ``args`` (:func:`bench_classroom.main`'s options) against one server; print the report."""
    extra = shlex.split(args.server_args)
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    t_start = time.perf_counter()
    proc = start_server(port, extra)
    phases: list[Phase] = []
    try:
        rss_start = rss_mb(proc.pid)
        plan = ([("protocol", n) for n in args.students] * args.cycles + [("heavy", n) for n in args.heavy]
                + [("chromium", n) for n in args.chromium_pages])
        for kind, n in plan:
            time.sleep(SETTLE if phases and (n == 1 or args.cycles > 1) else 2.0)
            rss0, cpu0, t0 = rss_mb(proc.pid), cpu_seconds(proc.pid), time.perf_counter()
            busy0, total0 = machine_jiffies()
            if kind in ("protocol", "heavy"):
                clients = asyncio.run(run_students(base, n, args.seconds, args.period, heavy=kind == "heavy"))
            else:
                clients = asyncio.run(run_chromium(f"{base}/main", n, args.seconds, args.period))
            busy1, total1 = machine_jiffies()
            phases.append(Phase(kind, n, clients, rss0, rss_mb(proc.pid), cpu_seconds(proc.pid) - cpu0,
                                (busy1 - busy0) / os.sysconf("SC_CLK_TCK"), time.perf_counter() - t0,
                                (busy1 - busy0) / max(total1 - total0, 1)))
        rss_end = rss_mb(proc.pid)
    finally:
        stop_server(proc)
    print(f"{len(phases)} phases against panel serve with the classroom options "
          f"({' '.join([*classroom_args('127.0.0.1', port, address='127.0.0.1')[1:], *extra])}); "
          f"a slider move every {args.period:g} s for {args.seconds:g} s per phase")
    report(phases)
    print(f"server RSS: {rss_start:.0f} MB after start, {rss_end:.0f} MB at the end "
          f"({rss_end - rss_start:+.0f} MB over the run); total time {time.perf_counter() - t_start:.0f} s")
