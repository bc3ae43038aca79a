"""A whole class on one server: update latency, page-open time and memory for N students.

The script starts ``panel serve app/main.py`` itself, with the options of
``make classroom`` (:func:`app.serve.classroom_args`) but bound to
127.0.0.1 on a free port. All traffic stays on the loopback interface, and
every phase is bounded in time.

By default, **a class arriving** (issue 19): for one process and for two behind HAProxy (``--procs``),
each with its pool of pages built ahead, 1 student; 30 evenly over 30 s; 30 at once, the last two
beside 5 students already in who move a slider every second. Per arrival: page open p50 / p95 /
max, the pages lost, how many came from the pool (*ahead*), the server's CPU per page, the in-class
update p50 / p95, and meanwhile the share of the machine's cores in use and the CPU of other
processes (another user's load, which spreads the runs). ``--before DIR`` runs a checkout of the
code before side by side. ``--hall`` arrives as a lecture hall instead (issue 32): 100 students evenly
over 60 s beside the 5 already in, then, once the pool has grown to the size that class needed and the
first hundred have left, the next lecture's hundred the same way; with each process's RSS before and at the
last page open (the memory per page arrived). ``--phases`` runs the phases below instead.

* **Protocol-level students** (``--students``, default 1, 10, 30), all in
  one asyncio loop of this process so that they cost the server's CPU next
  to nothing. Each fetches the page (HTTP GET: the server builds the
  session), opens the websocket with the page's token, pulls the document
  and says ``document_ready``, like Bokeh's JavaScript client; the page
  then sends its plots one by one. Page-open time runs from the GET to the
  outputs plot's data. Then, every ``--period``
  seconds, the student moves its own session's slider *Fault amplitude
  F_a,1*: a ``PATCH-DOC`` setting the widget model's ``value`` and
  ``value_throttled``, what the browser sends on a release. Update latency
  runs from sending it to the arrival of the ``PATCH-DOC`` that replaces the
  data of ``outputs_source``. A student has at most one change in flight; a
  tick that falls while it waits is skipped (and counted).
* **Chromium pages** (``--chromium-pages``, default 1, 5), opened at once in
  headless Chromium, each a separate session: page-open time runs from
  ``goto`` to the outputs plot having data; update latency from the
  ``pointerup`` of a slider drag to the animation frame after the new data
  arrived (as in ``bench/bench_dashboard.py``).

Prints p50/p95/max update latency and page-open time per phase, the
server's RSS (``VmRSS`` of the server and its children) before and after
each phase (the server drops the sessions of closed pages only later, so the
growth is about what the phase's sessions hold) and its CPU time; then the
ratio of each p95 to the median of the first phase of its kind, and what
one page costs to send (HTML, pulled document and its models, Chromium's
scripts and style sheets). A one-client phase after others waits until
the server has dropped their sessions. The defaults take about 5 minutes.

The CPU columns give the server's time and the rest of the machine's (the clients: this
script, Playwright and Chromium, which share the machine's cores with the server); *busy* is
the share of the machine's cores in use during the phase. ``--cycles 3 --students 10``
runs the phase three times, each once the server has dropped the sessions of the one
before: memory that grows from cycle to cycle would be a leak. ``--server-args`` adds
options to ``panel serve``, to compare them side by side. ``--heavy 1`` (the default)
puts one student beside another who asks for the heaviest run the page allows (the
longest simulated time and estimator window): the first's update latency, against its
median alone.

``--build-phases [5]`` opens 5 pages one after another from an in-process server of this tree
(and of ``--before``'s) and prints the thread CPU of each phase of a page: its build (``Dashboard()``,
the first run, Panel's ``servable``, the rest) in the build thread, its pull and HTML on the loop.

``--reuse [ROUNDS]`` measures Panel's own ``--reuse-sessions warm --warm`` (in stock mode, ``FTC_STOCK=1``)
against the pool (the classroom's default) on one process (``--procs``): 30 students at once, then 60 more
10 s later, beside 5 already in, side by side in one run, the two configurations taking turns.

``--soak [300]`` runs a day of class instead: 300 protocol students, ``--at-once``
(10) at a time, each moving its slider for ``--seconds``; it prints the server's
RSS and what it holds (sessions, documents, states, from the loopback count of
``app/diagnostics.py``) once the first 30 are gone and at the end.

The code is split by what it measures: ``bench_classroom_client.py`` (the server, the students, Chromium),
``bench_classroom_arrivals.py`` (a class arriving; ``--reuse``), ``bench_classroom_phases.py``
(``--phases``), ``bench_classroom_build.py`` (``--build-phases``), ``bench_classroom_soak.py`` (``--soak``);
this file is the command line.

Usage: ``python bench/bench_classroom.py [--students 1 10 30] [--seconds 20]
[--period 3] [--chromium-pages 1 5] [--heavy 1] [--cycles 1] [--server-args "--num-procs 2"]``, or ``--soak [300] [--at-once 10]``.
"""
from __future__ import annotations

import argparse
import json
import shlex
from pathlib import Path

from bench_classroom_arrivals import ARRIVALS, HALL, run_class, run_reuse
from bench_classroom_build import build_phases, build_phases_here
from bench_classroom_phases import run_phases
from bench_classroom_soak import soak


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--students", type=int, nargs="*", default=[1, 10, 30],
                        help="numbers of protocol-level students, one phase each")
    parser.add_argument("--seconds", type=float, default=20.0, help="slider activity per phase [s]")
    parser.add_argument("--period", type=float, default=3.0, help="seconds between a student's slider moves")
    parser.add_argument("--chromium-pages", type=int, nargs="*", default=[1, 5],
                        help="numbers of Chromium pages, one phase each (none: no Chromium)")
    parser.add_argument("--heavy", type=int, nargs="*", default=[1],
                        help="numbers of students beside one who asks for the heaviest allowed runs, one phase each")
    parser.add_argument("--cycles", type=int, default=1,
                        help="run the protocol phases this many times, each on a server that has dropped the "
                             "sessions of the one before (memory growth across cycles is a leak)")
    parser.add_argument("--server-args", default="",
                        help="more options for panel serve, to compare (e.g. \"--num-procs 2\")")
    parser.add_argument("--phases", action="store_true",
                        help="the phases above (update latency, memory, Chromium) instead of the arrivals")
    parser.add_argument("--pool", type=int, default=None,
                        help="arrivals: pages each process keeps built ahead (default: app.serve.default_pool, 30 in all)")
    parser.add_argument("--procs", type=int, nargs="*", default=[1, 2],
                        help="arrivals: numbers of processes (more than one: behind HAProxy)")
    parser.add_argument("--hall", action="store_true",
                        help="arrivals: a lecture hall instead, 100 students evenly over 60 s beside 5 already in, "
                             "then the next lecture's 100 once the pool has grown")
    parser.add_argument("--reuse", type=int, nargs="?", const=1, default=None, metavar="ROUNDS",
                        help="arrivals: 30 at once then 60 more 10 s later, the pool against Panel's "
                             "--reuse-sessions warm --warm (stock mode), ROUNDS (1) times each, taking turns")
    parser.add_argument("--before", type=Path, default=None,
                        help="arrivals: a checkout of the code before (git worktree add /tmp/class-old main), "
                             "measured side by side")
    parser.add_argument("--soak", type=int, nargs="?", const=300, default=None, metavar="SESSIONS",
                        help="instead: a day of class, SESSIONS (300) students --at-once at a time, "
                             "--seconds each; RSS after the first 30 and at the end")
    parser.add_argument("--at-once", type=int, default=10, help="--soak: students at a time")
    parser.add_argument("--build-phases", type=int, nargs="?", const=5, default=None, metavar="PAGES",
                        help="instead: thread CPU per phase of a page, the mean of PAGES (5) pages opened one "
                             "after another (this tree, and --before's)")
    parser.add_argument("--build-phases-child", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.build_phases_child is not None:
        print(json.dumps(build_phases_here(args.build_phases_child)))
        return
    if args.build_phases is not None:
        build_phases(args.before, args.build_phases)
        return
    extra = shlex.split(args.server_args)
    if args.soak is not None:
        soak(args.soak, args.at_once, args.seconds, args.period, extra)
        return
    if args.reuse is not None:
        run_reuse([1] if args.procs == [1, 2] else args.procs, args.pool, args.reuse)
        return
    if not args.phases:
        run_class(args.before, args.procs, args.pool, HALL if args.hall else ARRIVALS)
        return
    run_phases(args)


if __name__ == "__main__":
    main()
