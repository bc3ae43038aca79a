"""Serve the dashboard to a whole class on the local network (``make classroom``).

``python -m app.serve [--port 5006]`` runs ``panel serve app/main.py`` with
the options of :func:`classroom_args`: bound to every interface, websocket
origins limited to this machine's LAN address and localhost, signed session
ids (a secret is generated unless ``BOKEH_SECRET_KEY`` is set), requests
for other hosts refused and each session bound to the browser that opened it
(:mod:`app.guard`), and neither cookies nor headers copied into the session
token. It prints the URL that students open. The LAN address is read from the local interface table; no
packet is sent to find it.
"""
from __future__ import annotations

import argparse
import ipaddress
import os
import re
import shlex
import socket
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from bokeh.util.token import generate_secret_key

APP = Path(__file__).resolve().parent / "main.py"
GUARD = Path(__file__).resolve().parent / "guard.py"
DEFAULT_PORT = 5006
# No request header can have this name (tornado takes only token characters) and no
# cookie either (its name ends at the first '='): as the only name "included" in the
# session token it lets none through, where --exclude-* would need every name.
NO_NAME = ":="
# One process, callbacks on its event loop: each session computes in app.state's worker
# pool (one thread per core; the compiled kernels release the GIL) and publishes back on
# the loop, so a heavy run never blocks another student's updates or page build. Panel's
# --num-threads is not used: it would run one session's callbacks concurrently (an older
# result could overtake a newer one) and split their batched patches. --num-procs neither:
# its workers share one socket, a page and its websocket often reach different workers,
# and the second builds the session again (bench/bench_classroom.py --server-args
# "--num-procs 2": 30 students' p95 238 against 313 ms, for 18 % more CPU and 37 % more
# memory, and 10 pages open slower).


def _output(cmd: list[str]) -> str:
    """Standard output of ``cmd`` ("" when it is missing or fails)."""
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=5, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return ""


def _usable(text: str) -> bool:
    """Whether ``text`` is an IPv4 address other machines may reach (not loopback, not link-local)."""
    try:
        address = ipaddress.ip_address(text)
    except ValueError:
        return False
    return address.version == 4 and not (address.is_loopback or address.is_link_local)


def lan_address() -> str | None:
    """This machine's IPv4 address on the local network, or None if none is found.

    The address of the interface of the default route comes first (so not a
    container bridge), else the first global one (``ip -4 -o addr``), else
    the first of ``hostname -I``. These read the kernel's tables; nothing is
    sent on the network.
    """
    route = re.search(r"\bdev (\S+)", _output(["ip", "-4", "route", "show", "default"]))
    found = [(dev, text) for dev, text in re.findall(r"^\d+:\s+(\S+)\s+inet (\S+?)/",
                                                     _output(["ip", "-4", "-o", "addr", "show", "scope", "global"]),
                                                     re.MULTILINE) if _usable(text)]
    if found:
        return next((text for dev, text in found if route and dev == route.group(1)), found[0][1])
    return next((text for text in _output(["hostname", "-I"]).split() if _usable(text)), None)


def classroom_host() -> str:
    """The host name students type: the LAN address, else this machine's host name."""
    return lan_address() or socket.gethostname()


def classroom_args(host: str, port: int = DEFAULT_PORT, address: str = "0.0.0.0") -> list[str]:
    """Arguments of ``panel serve`` (after ``serve``) for a class reaching ``host:port``.

    Parameters
    ----------
    host : str
        Address or name in the students' URL; the websocket is accepted from
        pages loaded from ``host:port`` and ``localhost:port`` only.
    port : int
        Port to listen on.
    address : str
        Interface to bind: every one for a class, ``127.0.0.1`` in tests and benchmarks.
    """
    origins = list(dict.fromkeys([f"{host}:{port}", f"localhost:{port}"]))
    return [str(APP), "--warm", "--address", address, "--port", str(port),
            *(f"--allow-websocket-origin={origin}" for origin in origins),
            "--session-ids", "signed", *guard_args()]


def guard_args() -> list[str]:
    """Options of ``panel serve`` that keep a session to the browser that opened it: only the
    served hosts are answered and sessions are bound to a browser's cookie (:mod:`app.guard`),
    and neither cookies nor headers are copied into the session token (it is in the page)."""
    return ["--auth-module", str(GUARD), "--include-headers", NO_NAME, "--include-cookies", NO_NAME]


def classroom_env(environ: Mapping[str, str]) -> dict[str, str]:
    """``environ`` with a ``BOKEH_SECRET_KEY`` to sign session ids (a fresh random one if unset)."""
    env = dict(environ)
    if not env.get("BOKEH_SECRET_KEY"):
        env["BOKEH_SECRET_KEY"] = generate_secret_key()
    return env


def port_number(text: str) -> int:
    """``text`` as a TCP port (1-65535), for argparse."""
    try:
        port = int(text)
    except ValueError:
        port = 0
    if not 0 < port < 65536:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}")
    return port


def main(argv: Sequence[str] | None = None) -> None:
    """Print the students' URL, then replace this process by ``panel serve``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=port_number, default=DEFAULT_PORT)
    args = parser.parse_args(argv)
    host = classroom_host()
    cmd = [sys.executable, "-m", "panel", "serve", *classroom_args(host, args.port)]
    print(f"Students open:  http://{host}:{args.port}/main   (on this machine: http://localhost:{args.port}/main)",
          flush=True)
    print("Serving with:   panel", shlex.join(cmd[3:]), flush=True)
    os.execve(sys.executable, cmd, classroom_env(os.environ))


if __name__ == "__main__":
    main()
