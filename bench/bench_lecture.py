"""Lecture mode: how soon a lecturer's slider release reaches every following page (issue 31).

The script starts one ``ftc-classroom``-like server (``panel serve app/main.py`` with the options of
:func:`app.serve.classroom_args` and the lecture's environment of :func:`app.lecture.launch.lecture_env`,
bound to 127.0.0.1 on a free port; all traffic on loopback, every wait bounded). Then:

* **the lecturer** opens the lecturer's link (``/main?lecturer=KEY``: the server sets the browser's
  cookie and sends it on to ``/main``), then its page, as a browser does (GET, websocket with the
  page's cookies, PULL-DOC, ``document_ready``: :class:`bench_classroom_client.Student`);
* **followers**, protocol-level students (the same client, all in this process's one event loop,
  so they cost the server next to nothing but their sessions), open ``/main`` while the lecture is
  live: they follow the lecturer by default. First ``--sizes``' first number of them (30), then
  more up to the next (100), ``--at-once`` (10) opening at a time;
* for each class size, ``--changes`` (5) times, the lecturer moves *Fault amplitude F_a,1* to a new
  value (a ``PATCH-DOC`` setting the slider's ``value`` and ``value_throttled``, what a browser sends
  on a release). For each follower, the latency runs from that message to the arrival of the
  ``PATCH-DOC`` that replaces its ``outputs_source`` data with its slider at the new value (the
  new run drawn on that page). A follower that has not received it within ``UPDATE_TIMEOUT`` is
  counted as missed.

Prints, per class size, the p50 / p95 / max latency over every follower and change, the misses,
the lecturer's own latency, and the CPU time per change of the server (user + system of its
process), of the clients (this process) and of the machine's other processes (another user's load
takes the server's cores: the latency is then longer than the server's CPU), with the share of the
machine's cores in use meanwhile. Goal (issue 31): p95 <= 1 s for
30 followers on one process of a 2-core machine.

With ``--procs N`` (N > 1) the server is ``ftc-classroom --procs N`` itself (N processes behind HAProxy,
the lecture in its own Redis): the followers spread over the processes as HAProxy sends them, and the
CPU is that of every process (backends, HAProxy, Redis). Goal (issue 32): p95 <= 2 s for 100
followers over 2 processes.

Usage: ``python bench/bench_lecture.py [--sizes 30 100] [--changes 5] [--at-once 10] [--procs 1]``.
"""
from __future__ import annotations

import argparse
import asyncio
import os
import secrets
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from tornado.httpclient import AsyncHTTPClient, HTTPClientError

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from app.lecture import launch  # noqa: E402
from app.serve import wait_ready  # noqa: E402
from bench_classroom_client import (STARTUP_TIMEOUT, UPDATE_TIMEOUT, Student, cpu_seconds, free_port,  # noqa: E402
                             machine_jiffies, new_value, send_events, start_server, stop_server, updates_source)

GAP = 1.0                   # s of quiet between two changes (the pages' regions settle)
OPEN_TIMEOUT = 600.0        # a batch of pages opening at once on a busy server


@dataclass
class Page(Student):
    """A page that stays open: it notes when its outputs were redrawn and when its slider moved."""

    drawn: list[float] = field(default_factory=list)                 # perf_counter() of each new outputs' data
    moved: list[tuple[float, float]] = field(default_factory=list)   # (perf_counter(), the slider's new value)
    ws: object = None
    slider: dict | None = None
    value: float = float("nan")
    _reader: asyncio.Task | None = None

    async def join(self, base: str) -> None:
        """Open the page and read on in the background."""
        ws, receiver, models = await asyncio.wait_for(self._open(base), OPEN_TIMEOUT)
        self.slider, source = await asyncio.wait_for(self._plots(ws, receiver, models), OPEN_TIMEOUT)
        self.ws, self.value = ws, self.slider["attributes"]["value"]
        self._reader = asyncio.ensure_future(self._listen(receiver, source["id"]))

    async def _listen(self, receiver, source: str) -> None:
        while True:
            message = await self._next(self.ws, receiver)
            if message.msgtype != "PATCH-DOC":
                continue
            now = time.perf_counter()
            for event in message.content.get("events", []):
                if (event.get("model") or {}).get("id") == self.slider["id"] and event.get("attr") == "value":
                    self.value = event["new"]
                    self.moved.append((now, event["new"]))
            if updates_source(message, source):
                self.drawn.append(now)

    def latency(self, sent: float, value: float) -> float | None:
        """Seconds from ``sent`` until the page had both its slider at ``value`` and new outputs (one
        change in flight at a time: the first outputs after ``sent`` are its run); None: not yet."""
        drawn = next((t for t in self.drawn if t >= sent), None)
        moved = next((t for t, v in self.moved if t >= sent and v == value), None)
        return None if drawn is None or moved is None else max(drawn, moved) - sent

    def move(self, value: float) -> list[dict]:
        """The events of a release of the slider at ``value`` (the page's own change comes back as no
        event: it is noted as moved now)."""
        self.value = value
        self.moved.append((time.perf_counter(), value))
        return [{"kind": "ModelChanged", "model": {"id": self.slider["id"]}, "attr": a, "new": value}
                for a in ("value", "value_throttled")]

    def close(self) -> None:
        if self._reader is not None:
            self._reader.cancel()
        if self.ws is not None:
            self.ws.close()


async def lecturer_cookie(base: str, key: str) -> str:
    """Open the lecturer's link as a browser does: the cookie the redirect sets (the lecturer's browser)."""
    http = AsyncHTTPClient(force_instance=True)
    try:
        try:
            response = await http.fetch(f"{base}/main?lecturer={key}", follow_redirects=False, request_timeout=60)
        except HTTPClientError as redirect:          # tornado raises on a 302 not followed
            response = redirect.response
    finally:
        http.close()
    if response is None or response.code != 302 or response.headers.get("Location") != "/main":
        raise RuntimeError(f"the lecturer's link was not redirected to /main: {response and response.code}")
    return "; ".join(c.split(";", 1)[0] for c in response.headers.get_list("Set-Cookie"))


async def open_pages(base: str, pages: list[Page], at_once: int) -> None:
    """Open ``pages``, ``at_once`` at a time."""
    for k in range(0, len(pages), at_once):
        await asyncio.gather(*(p.join(base) for p in pages[k:k + at_once]))


@dataclass
class Figures:
    """What one class size measured."""

    followers: int
    latencies: list[float] = field(default_factory=list)
    lecturer: list[float] = field(default_factory=list)
    missed: int = 0
    cpu_s: float = 0.0
    clients_cpu_s: float = 0.0
    others_cpu_s: float = 0.0
    busy: float = 0.0
    changes: int = 0


async def lead(lecturer: Page, followers: list[Page], changes: int, pid: int) -> Figures:
    """``changes`` slider releases of the lecturer, each waited for on every follower."""
    figures = Figures(len(followers), changes=changes)
    cpu0, mine0, (busy0, total0) = cpu_seconds(pid), time.process_time(), machine_jiffies()
    for _ in range(changes):
        value = new_value(lecturer.value)
        sent = time.perf_counter()
        await send_events(lecturer.ws, lecturer.move(value))
        deadline = sent + UPDATE_TIMEOUT
        while time.perf_counter() < deadline and any(p.latency(sent, value) is None for p in [lecturer, *followers]):
            await asyncio.sleep(0.005)
        for p in followers:
            latency = p.latency(sent, value)
            if latency is None:
                figures.missed += 1
            else:
                figures.latencies.append(latency)
        if (own := lecturer.latency(sent, value)) is not None:
            figures.lecturer.append(own)
        await asyncio.sleep(GAP)
    busy1, total1 = machine_jiffies()
    figures.cpu_s = cpu_seconds(pid) - cpu0
    figures.clients_cpu_s = time.process_time() - mine0
    figures.busy = (busy1 - busy0) / max(1, total1 - total0)
    tick = os.sysconf("SC_CLK_TCK")
    figures.others_cpu_s = max(0.0, (busy1 - busy0) / tick - figures.cpu_s - figures.clients_cpu_s)
    return figures


def quantile(values: list[float], q: float) -> float:
    """The ``q`` quantile of ``values`` (inclusive method; NaN for none)."""
    if len(values) < 2:
        return values[0] if values else float("nan")
    return statistics.quantiles(values, n=100, method="inclusive")[round(q * 100) - 1]


def report(f: Figures) -> str:
    ms = [1000 * x for x in f.latencies]
    own = [1000 * x for x in f.lecturer]
    return (f"{f.followers:>4} followers: p50 {quantile(ms, 0.5):7.1f} ms  p95 {quantile(ms, 0.95):7.1f} ms  "
            f"max {max(ms, default=float('nan')):7.1f} ms  missed {f.missed}/{f.followers * f.changes}  "
            f"lecturer p50 {quantile(own, 0.5):6.1f} ms\n      CPU per change: server {f.cpu_s / f.changes:5.2f} s, "
            f"clients {f.clients_cpu_s / f.changes:5.2f} s, other processes {f.others_cpu_s / f.changes:5.2f} s; "
            f"machine busy {100 * f.busy:3.0f} %")


async def run(base: str, key: str, sizes: list[int], changes: int, at_once: int, pid: int) -> list[Figures]:
    lecturer = Page(cookie=await lecturer_cookie(base, key), open_timeout=OPEN_TIMEOUT)
    followers: list[Page] = []
    results = []
    try:
        await lecturer.join(base)
        for size in sizes:
            more = [Page(open_timeout=OPEN_TIMEOUT) for _ in range(size - len(followers))]
            await open_pages(base, more, at_once)
            followers += more
            await asyncio.sleep(3 * GAP)              # the last pages' first runs and regions are in
            print(f"{len(followers)} followers open; the lecturer leads", flush=True)
            results.append(await lead(lecturer, followers, changes, pid))
            print(report(results[-1]), flush=True)
    finally:
        for p in [lecturer, *followers]:
            p.close()
    return results


def start_hall(port: int, procs: int, key: str, folder: str) -> subprocess.Popen:
    """``ftc-classroom --procs procs`` on 127.0.0.1:``port`` with the lecturer's ``key``, returned once
    HAProxy answers (stopped by :func:`stop_hall`)."""
    cmd = [sys.executable, "-m", "app.serve", "--port", str(port), "--address", "127.0.0.1", "--procs", str(procs),
           "--lecturer-key", key, "--lecture-dir", folder]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        wait_ready([port], [proc], STARTUP_TIMEOUT)
    except BaseException:
        stop_hall(proc)
        raise
    return proc


def stop_hall(proc: subprocess.Popen) -> None:
    """Ctrl-C to ``ftc-classroom``: it stops every process of the class."""
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[30, 100], help="followers, in growing numbers")
    parser.add_argument("--changes", type=int, default=5, help="lecturer's slider releases per class size")
    parser.add_argument("--at-once", type=int, default=10, help="followers opening their pages at a time")
    parser.add_argument("--procs", type=int, default=1,
                        help="processes: more than one is ftc-classroom --procs N (HAProxy, the lecture in Redis)")
    args = parser.parse_args()
    if args.sizes != sorted(args.sizes) or args.sizes[0] < 1:
        parser.error(f"--sizes must grow and start at 1 or more, not {args.sizes}")
    key, port = secrets.token_urlsafe(32), free_port()
    with tempfile.TemporaryDirectory(prefix="ftc-lecture-bench-") as folder:
        if args.procs > 1:
            proc, stop = start_hall(port, args.procs, key, folder), stop_hall
        else:
            settings = launch.LectureSettings(key=key, lesson=None, lesson_title="", folder=Path(folder))
            env = launch.lecture_env(os.environ, settings, f"http://127.0.0.1:{port}/main")
            proc, stop = start_server(port, environ=env), stop_server
        try:
            where = "one process" if args.procs == 1 else f"{args.procs} processes behind HAProxy, the lecture in Redis"
            print(f"one lecturer, {' then '.join(map(str, args.sizes))} protocol-level followers, "
                  f"{args.changes} slider releases each, on {where} (cores: {os.cpu_count()})", flush=True)
            asyncio.run(run(f"http://127.0.0.1:{port}", key, args.sizes, args.changes, args.at_once, proc.pid))
        finally:
            stop(proc)


if __name__ == "__main__":
    main()
