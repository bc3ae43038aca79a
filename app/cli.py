"""``ftc-dashboard`` (``make dashboard``): the dashboard for the person at this machine.

Runs ``panel serve app/main.py --warm`` (numba compiled before the first visitor) on
``localhost:5006``, accepting websockets from that page only, answering only the hosts it serves,
with each session bound to its browser and no header or cookie in the session token
(:func:`.serve.guard_args`); ``make classroom``
(``ftc-classroom``, :mod:`.serve`) is the one for a class on the network. Options that this
command does not know are passed to ``panel serve``.
"""
from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from .serve import APP, DEFAULT_PORT, guard_args, port_number


def dashboard_args(port: int = DEFAULT_PORT, address: str = "localhost",
                   origins: Sequence[str] = ()) -> list[str]:
    """Arguments of ``panel serve`` (after ``serve``) for the dashboard on ``address:port``.

    Parameters
    ----------
    port : int
        Port to listen on.
    address : str
        Interface to bind (``localhost``: this machine only).
    origins : sequence of str
        Hosts (``host:port``) whose pages may open a websocket; default ``localhost:<port>``.
    """
    return [str(APP), "--warm", "--port", str(port), "--address", address,
            *(f"--allow-websocket-origin={origin}" for origin in (origins or [f"localhost:{port}"])), *guard_args()]


def parser() -> argparse.ArgumentParser:
    """The command line's arguments."""
    ap = argparse.ArgumentParser(
        prog="ftc-dashboard", description="Serve the dashboard on this machine (make dashboard).",
        epilog="Runs panel serve app/main.py --warm (numba compiled before the first visitor). "
               "Options not listed here go to panel serve. For a class on the network: ftc-classroom.")
    ap.add_argument("--port", type=port_number, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT})")
    ap.add_argument("--address", default="localhost", help="interface to bind (default localhost)")
    ap.add_argument("--allow-websocket-origin", action="append", default=[], metavar="HOST:PORT",
                    help="page origin allowed to connect (default localhost:PORT); repeatable")
    return ap


def main(argv: Sequence[str] | None = None) -> None:
    """Replace this process by ``panel serve`` with the dashboard's options."""
    args, extra = parser().parse_known_args(argv)
    cmd = [sys.executable, "-m", "panel", "serve",
           *dashboard_args(args.port, args.address, args.allow_websocket_origin), *extra]
    print(f"Dashboard:  http://{args.address}:{args.port}/main", flush=True)
    os.execv(sys.executable, cmd)


if __name__ == "__main__":
    main()
